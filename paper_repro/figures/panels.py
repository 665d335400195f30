r"""Display helpers shared by the result figures (Figs. 6-11): how photographs, renderings and
maps are turned into the panels of an image grid.

* :func:`exposure_for`, :func:`srgb`: one exposure for a whole row of linear images (a
  photograph and the rendering it is compared with must be shown alike), sRGB-encoded
  (Figs. 6, 8, 9, 10, 11).
* :func:`orient`: a sample-grid image turned the way the camera of a view sees it (the
  relighting views are rotated by 90 or 180 degrees about the sample normal, Figs. 6, 9, 10, 11).
* :func:`exaggerate_normals`, :func:`normal_rgb`: the normal map "exaggerated by a factor of
  two for display purposes" (Fig. 7's caption), RGB-encoded (Figs. 7, 8).
* :func:`error_maps`: per-pixel errors of fitted maps against the simulator's ground truth
  (normal angle in degrees, relative albedo error; Figs. 7, 8).
* :func:`map_row`, :func:`error_row`: one row of Fig. 7 (diffuse albedo, specular albedo,
  glossiness :math:`1/\sigma`, kurtosis :math:`\gamma`, normals) and its error row.
* :func:`psnr_note`: the PSNR label of a rendering against its photograph (Figs. 8-11), and
  :func:`median_error`, a robust companion of it (Fig. 10).
* :class:`Panel`, :func:`grid`: the image-grid layout with titles, row labels, corner notes
  and colour bars (all figures 6-11).

The module only arranges pictures; the numbers come from :mod:`paper_repro.render` and
:mod:`paper_repro.evaluate`.
"""

from __future__ import annotations

from dataclasses import dataclass

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import LogNorm, Normalize

from .. import evaluate
from ..render import psnr, to_srgb

MAP_KEYS = ("a_d", "a_s", "sigma", "gamma", "normal")
"""The fitted maps of Fig. 7, in its column order."""


# --- exposure and sRGB ------------------------------------------------------------------------


def exposure_for(images, percentile: float = 99.0, white: float = 0.9) -> float:
    """The exposure that maps the ``percentile``-th percentile of all values of ``images`` (one
    linear image or a sequence of them, any shapes) to ``white``: the brightest 1% (highlights)
    clip, as in a photograph. Used to give a row of panels one common exposure (Figs. 6, 8-11).
    Raises ``ValueError`` for empty input, non-finite values, or images without positive values."""
    if not 0 < percentile <= 100 or not white > 0:
        raise ValueError(f"need 0 < percentile <= 100 and white > 0, got {percentile}, {white}")
    arrays = [np.asarray(images, np.float64)] if isinstance(images, np.ndarray) else [np.asarray(a, np.float64) for a in images]
    if not arrays or sum(a.size for a in arrays) == 0:
        raise ValueError("no image values to choose an exposure from")
    values = np.concatenate([a.ravel() for a in arrays])
    if not np.all(np.isfinite(values)):
        raise ValueError("images contain NaN or infinite values")
    level = float(np.percentile(values, percentile))
    if not level > 0:
        level = float(values.max())
    if not level > 0:
        raise ValueError("images have no positive values (all black): no exposure can be chosen")
    return white / level


def srgb(images, exposure: float | None = None, percentile: float = 99.0) -> tuple[list[np.ndarray], float]:
    """sRGB display versions (:func:`paper_repro.render.to_srgb`) of a row of linear images with
    one common exposure (``exposure``, or :func:`exposure_for` of all of them); returns the
    encoded images and the exposure used (Figs. 6, 8-11)."""

    images = [np.asarray(a, np.float64) for a in images]
    if exposure is None:
        exposure = exposure_for(images, percentile)
    elif not (np.isfinite(exposure) and exposure > 0):
        raise ValueError(f"exposure must be positive and finite, got {exposure}")
    return [to_srgb(a, exposure) for a in images], float(exposure)


# --- orientation of the relighting views ------------------------------------------------------


def quarter_turns(E, reference_azimuth_deg: float = -90.0) -> int:
    """Quarter turns (0-3) about the sample normal between the capture camera (azimuth
    ``reference_azimuth_deg``, -90: on the -y side, as in :func:`paper_repro.capture.setup.desktop`) and a
    camera at world position ``E`` (the view's ``E``): 1 for the ``rotated90`` view."""
    E = np.asarray(E, np.float64)
    if E.shape != (3,) or not np.all(np.isfinite(E)):
        raise ValueError(f"a camera position must be 3 finite numbers, got {E}")
    if np.hypot(E[0], E[1]) < 1e-9:
        return 0  # overhead camera: no azimuth
    az = np.degrees(np.arctan2(E[1], E[0]))
    return int(np.round((az - reference_azimuth_deg) / 90.0)) % 4


def orient(image, E) -> np.ndarray:
    """A sample-grid image (rows: +y at the top, columns: -x at the left, the capture camera's
    way up) turned to the way up of a camera at ``E``: the far side of the sample at the top. The
    stores keep every view on the sample grid; the figures show photographs as the camera took
    them (Figs. 6, 9, 10, 11)."""
    a = np.asarray(image)
    if a.ndim < 2:
        raise ValueError(f"an image needs at least 2 dimensions, got {a.shape}")
    return np.rot90(a, -quarter_turns(E), axes=(0, 1))


# --- normal maps ------------------------------------------------------------------------------


def _check_normals(normal) -> np.ndarray:
    n = np.asarray(normal, np.float64)
    if n.ndim == 0 or n.shape[-1] != 3:
        raise ValueError(f"normals must have shape (..., 3), got {n.shape}")
    if not np.all(np.isfinite(n)):
        raise ValueError("normals contain NaN or infinite values")
    if np.any(n[..., 2] <= 0):
        raise ValueError("normals must point out of the sample plane (n_z > 0)")
    return n


def exaggerate_normals(normal, factor: float = 2.0) -> np.ndarray:
    r"""Unit normals with their tilt exaggerated: the slopes :math:`(n_x/n_z, n_y/n_z)` (the
    fit's tangent form, Sec. 7) multiplied by ``factor``, renormalised. Fig. 7's normal maps are
    "exaggerated by a factor of two for display purposes"."""
    if not (np.isfinite(factor) and factor > 0):
        raise ValueError(f"the exaggeration factor must be positive, got {factor}")
    n = _check_normals(normal)
    v = np.concatenate([factor * n[..., :2] / n[..., 2:3], np.ones_like(n[..., 2:3])], axis=-1)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def normal_rgb(normal, exaggerate: float = 2.0) -> np.ndarray:
    """The usual RGB encoding :math:`(n + 1) / 2` of (exaggerated, :func:`exaggerate_normals`)
    normals: a flat normal is (0.5, 0.5, 1), a tilt towards +x is redder (Figs. 7, 8)."""
    return np.clip(0.5 * (exaggerate_normals(normal, exaggerate) + 1.0), 0.0, 1.0)


# --- error maps -------------------------------------------------------------------------------


def error_maps(maps: dict, truth) -> dict:
    r"""Per-pixel errors of fitted ``maps`` (a_d, a_s, sigma, gamma, normal) against ``truth``
    (a simulated capture or a dict): ``normal_deg`` (angle), ``a_d_rel`` and ``a_s_rel``
    (:math:`\|a - a^*\|/\|a^*\|`), ``log_sigma_abs`` and ``gamma_abs``; the specular ones are NaN
    where the truth has no visible lobe (:data:`paper_repro.evaluate.SPECULAR_VISIBLE`), as in
    :func:`paper_repro.evaluate.map_metrics` (Figs. 7, 8)."""

    get = lambda d, k: np.asarray(d[k], np.float64)
    if get(maps, "a_d").shape != get(truth, "a_d").shape:
        raise ValueError(f"maps {get(maps, 'a_d').shape} and truth {get(truth, 'a_d').shape} differ in shape")
    visible = get(truth, "a_s").mean(-1) >= evaluate.SPECULAR_VISIBLE
    mask = lambda e: np.where(visible, e, np.nan)
    return {
        "normal_deg": evaluate.normal_errors(get(maps, "normal"), get(truth, "normal")),
        "a_d_rel": evaluate.relative_errors(get(maps, "a_d"), get(truth, "a_d")),
        "a_s_rel": mask(evaluate.relative_errors(get(maps, "a_s"), get(truth, "a_s"))),
        "log_sigma_abs": mask(np.abs(np.log(get(maps, "sigma")) - np.log(get(truth, "sigma")))),
        "gamma_abs": mask(np.abs(get(maps, "gamma") - get(truth, "gamma"))),
    }


def psnr_note(rendered, photo) -> tuple[float, str]:
    """PSNR (:func:`paper_repro.render.psnr`, peak = the photo's maximum) of a rendering against
    its photograph, and its panel label ``"27.3 dB"`` (Figs. 8-11)."""

    value = psnr(rendered, photo)
    return value, f"{value:.1f} dB"


def median_error(rendered, photo) -> float:
    """Median over pixels and channels of ``|rendered - photo|``, relative to the photo's peak:
    a robust companion of the PSNR, which a few mis-fitted pixels (spurious highlights) can
    dominate (Fig. 10)."""
    r, g = np.asarray(rendered, np.float64), np.asarray(photo, np.float64)
    if r.shape != g.shape:
        raise ValueError(f"rendered {r.shape} and photo {g.shape} must have the same shape")
    peak = float(g.max()) if g.size else 0.0
    if not peak > 0:
        raise ValueError("the photo has no positive values")
    return float(np.median(np.abs(r - g))) / peak


# --- the grid ---------------------------------------------------------------------------------


@dataclass
class Panel:
    """One image of a grid: ``image`` (H, W, 3) display RGB in [0, 1], or (H, W) values shown
    with ``cmap`` between ``vmin`` and ``vmax`` (``log``: logarithmic colour scale; NaN drawn
    grey) and, if ``colorbar``, a colour bar labelled ``label``. ``note`` is written in the
    lower left corner (a PSNR)."""

    image: np.ndarray
    title: str = ""
    cmap: str = "viridis"
    vmin: float | None = None
    vmax: float | None = None
    log: bool = False
    colorbar: bool = True
    label: str = ""
    note: str = ""

    def __post_init__(self):
        a = np.asarray(self.image, np.float64)
        if not (a.ndim == 2 or (a.ndim == 3 and a.shape[-1] == 3)):
            raise ValueError(f"a panel image must be (H, W) or (H, W, 3), got {a.shape}")
        if a.ndim == 3 and (not np.all(np.isfinite(a)) or a.min() < 0 or a.max() > 1):
            raise ValueError("an RGB panel must be display values in [0, 1] (use srgb or normal_rgb)")
        self.image = a

    @property
    def scalar(self) -> bool:
        return self.image.ndim == 2


def value_range(*images, percentile: float = 99.0, floor: float | None = None) -> tuple[float, float]:
    """A common colour range for scalar maps shown side by side (a fit and its truth): from the
    smallest finite value (or ``floor``) to the ``percentile``-th percentile of all of them."""
    v = np.concatenate([np.asarray(a, np.float64).ravel() for a in images])
    v = v[np.isfinite(v)]
    if v.size == 0:
        raise ValueError("no finite values to choose a colour range from")
    lo = float(v.min()) if floor is None else float(floor)
    hi = float(np.percentile(v, percentile))
    return lo, hi if hi > lo else lo + max(abs(lo), 1.0) * 1e-3


def grid(rows, row_labels=None, size: float = 1.9, title: str | None = None, colorbar_shrink: float = 0.8,
         column_colorbars: bool = False):
    """The figure of an image grid: ``rows`` is a list of rows, each a list of :class:`Panel`
    (or ``None`` for an empty cell); ``row_labels`` go on the left. Scalar panels get their own
    colour bar, or with ``column_colorbars`` one per column under it (the panels of a column
    then share the colour range of its last scalar panel). Returns the matplotlib figure (all
    figures 6-11)."""

    rows = [list(r) for r in rows]
    if not rows or not any(rows):
        raise ValueError("a grid needs at least one panel")
    if row_labels is not None and len(row_labels) != len(rows):
        raise ValueError(f"{len(row_labels)} row labels for {len(rows)} rows")
    ncols = max(len(r) for r in rows)
    has_bar = any(p is not None and p.scalar and p.colorbar for r in rows for p in r)
    wide = 1.25 if has_bar and not column_colorbars else 1.0
    tall = 0.5 if has_bar and column_colorbars else 0.0
    fig, axes = plt.subplots(len(rows), ncols, figsize=(ncols * size * wide, len(rows) * size + tall + (0.4 if title else 0)),
                             squeeze=False, constrained_layout=True)
    column_bar = {}
    # columns in which some panel has its own colour bar: the others get an invisible one, so
    # that the images of a column keep one width
    barred = {j for r in rows for j, p in enumerate(r) if p is not None and p.scalar and p.colorbar} if not column_colorbars else set()
    for i, row in enumerate(rows):
        for j in range(ncols):
            ax = axes[i, j]
            ax.set_xticks([])
            ax.set_yticks([])
            p = row[j] if j < len(row) else None
            if p is None:
                ax.axis("off")
                continue
            if p.scalar:
                cmap = plt.get_cmap(p.cmap).with_extremes(bad="0.6")
                img = np.ma.masked_invalid(p.image)
                norm = (LogNorm(p.vmin, p.vmax) if p.log else Normalize(p.vmin, p.vmax))
                im = ax.imshow(img, cmap=cmap, norm=norm, interpolation="nearest")
                if p.colorbar and column_colorbars:
                    column_bar[j] = (im, p.label)
                elif p.colorbar:
                    cb = fig.colorbar(im, ax=ax, shrink=colorbar_shrink, pad=0.02)
                    cb.ax.tick_params(which="both", labelsize=7)
                    if p.label:
                        cb.set_label(p.label, fontsize=7)
            else:
                ax.imshow(p.image, interpolation="nearest")
            if j in barred and not (p.scalar and p.colorbar):

                fig.colorbar(ScalarMappable(), ax=ax, shrink=colorbar_shrink, pad=0.02).ax.set_visible(False)
            if p.title:
                ax.set_title(p.title, fontsize=9)
            if p.note:
                ax.text(0.03, 0.04, p.note, transform=ax.transAxes, fontsize=8, color="w", va="bottom",
                        bbox=dict(boxstyle="round,pad=0.15", fc="k", alpha=0.55, lw=0))
            if j == 0 and row_labels is not None:
                ax.set_ylabel(row_labels[i], fontsize=9)
    for j, (im, label) in column_bar.items():
        cb = fig.colorbar(im, ax=axes[:, j], location="bottom", shrink=colorbar_shrink, aspect=25, pad=0.01)
        cb.ax.tick_params(which="both", labelsize=7)
        if label:
            cb.set_label(label, fontsize=8)
    if title:
        fig.suptitle(title, fontsize=11)
    return fig


# --- Fig. 7's rows ----------------------------------------------------------------------------


def maps_of(ds) -> dict:
    """The five maps of :data:`MAP_KEYS` of a result or capture store (or dict) as numpy arrays."""
    missing = [k for k in MAP_KEYS if k not in ds]
    if missing:
        raise ValueError(f"missing maps {missing}")
    return {k: np.asarray(ds[k], np.float64) for k in MAP_KEYS}


def map_ranges(*maps: dict) -> dict:
    """Common colour ranges of glossiness :math:`1/\\sigma` and kurtosis :math:`\\gamma` over several
    sets of maps (fit and truth share their colour bars in Fig. 7)."""
    inv = [1.0 / m["sigma"] for m in maps]
    g = [m["gamma"] for m in maps]
    lo, hi = value_range(*inv, percentile=99.5)
    return {"inv_sigma": (max(lo, 1e-3), hi), "gamma": (1.0, max(value_range(*g, percentile=99.5)[1], 1.05))}


def map_row(maps: dict, ranges: dict | None = None, exaggerate: float = 2.0, titles: bool = True) -> list[Panel]:
    """Fig. 7's row of a set of maps: diffuse albedo and specular albedo (sRGB, exposure 1:
    albedo 1 is white), glossiness :math:`1/\\sigma` (log colour scale), kurtosis :math:`\\gamma`
    and the normal map exaggerated by ``exaggerate`` (:func:`normal_rgb`)."""

    ranges = map_ranges(maps) if ranges is None else ranges
    t = (lambda s: s) if titles else (lambda s: "")
    return [
        Panel(to_srgb(maps["a_d"]), t("diffuse albedo $a_d$")),
        Panel(to_srgb(maps["a_s"]), t("specular albedo $a_s$")),
        Panel(1.0 / maps["sigma"], t(r"glossiness $1/\sigma$"), cmap="gray", vmin=ranges["inv_sigma"][0], vmax=ranges["inv_sigma"][1],
              log=True, label=r"$1/\sigma$"),
        Panel(maps["gamma"], t(r"kurtosis $\gamma$"), cmap="gray", vmin=ranges["gamma"][0], vmax=ranges["gamma"][1], label=r"$\gamma$"),
        Panel(normal_rgb(maps["normal"], exaggerate), t(f"normals (x{exaggerate:g})")),
    ]


def error_row(errors: dict, normal_max_deg: float | None = None) -> list[Panel]:
    """Fig. 7's error row (:func:`error_maps`), aligned with :func:`map_row`: relative albedo
    errors (0 to 1), :math:`|\\Delta\\log\\sigma|`, :math:`|\\Delta\\gamma|` (grey: no visible lobe)
    and the normal angle error in degrees (0 to ``normal_max_deg``, default its 99th percentile,
    at least 5)."""
    nmax = normal_max_deg if normal_max_deg is not None else max(5.0, value_range(errors["normal_deg"])[1])
    return [
        Panel(errors["a_d_rel"], r"error $a_d$", cmap="magma", vmin=0, vmax=1, label="relative"),
        Panel(errors["a_s_rel"], r"error $a_s$", cmap="magma", vmin=0, vmax=1, label="relative"),
        Panel(errors["log_sigma_abs"], r"error $\log\sigma$", cmap="magma", vmin=0, vmax=1.5, label="absolute"),
        Panel(errors["gamma_abs"], r"error $\gamma$", cmap="magma", vmin=0, vmax=1.0, label="absolute"),
        Panel(errors["normal_deg"], "normal error", cmap="magma", vmin=0, vmax=nmax, label="degrees"),
    ]
