r"""The fitted maps as textures in the conventions renderers expect (README.md, "Using the maps
in a renderer").

:func:`export_textures` writes linear float32 EXR files, one per map (:data:`TEXTURES`), all of
the result's resolution and orientation (row 0 = the sample's +y edge, column 0 its -x edge,
docs/conventions.md):

* ``diffuse.exr`` (RGB): the base colour, the Lambertian albedo :math:`a_d` (BRDF
  :math:`a_d/\pi`), relative to the calibration sheet;
* ``specular.exr`` (RGB): the specular albedo :math:`a_s` at normal incidence (the capture's
  Fresnel factor cancelled relative to :math:`F_0 = 0.06`, Sec. 5.2);
* ``sigma.exr``, ``gamma.exr`` (Y): App. C's lobe width :math:`\sigma` (the std of the
  half-vector slope, per axis: larger is rougher) and kurtosis :math:`\gamma \ge 1`;
* ``alpha_beckmann.exr`` (Y): :math:`\sqrt2\,\sigma`, the Beckmann roughness of one lobe with the
  mixture's slope variance (:func:`beckmann_alpha`);
* ``alpha_ggx.exr`` (Y): the GGX (Trowbridge-Reitz) alpha fitted to the two-Gaussian lobe
  (:func:`ggx_alpha`; a renderer's "perceptual roughness" is its square root); of a result fitted
  with the GGX lobe (``FitConfig.lobe = "ggx"``), the geometric mean :math:`\sqrt2\,c\sigma` of its
  two GGX lobes' alphas :math:`\sqrt2\,c\sigma/\gamma`, :math:`\sqrt2\,c\sigma\gamma`
  (:func:`result_ggx_alpha`; exact at :math:`\gamma = 1`);
* ``normal.exr`` (RGB): the unit normal's x, y, z in the sample frame (z up), signed, not remapped;
* ``normal_tangent.exr`` (RGB): the tangent-space normal map :math:`(n + 1)/2`; tangent = +x
  (along a row, towards higher columns), bitangent = +y (up the image, towards row 0): the
  OpenGL convention ("Y+", green up). For DirectX's ("Y-") use :math:`1 - G`;
* ``valid.exr`` (Y): 1 where the data support the maps, 0 where most measurements were clipped.
* where the result holds them, its uncertainty maps (:data:`UNCERTAINTY_TEXTURES`,
  :mod:`paper_repro.fit.uncertainty`): ``a_d_std.exr``, ``a_s_std.exr``, ``a_d_a_s_corr.exr`` (RGB),
  ``log_sigma_std.exr``, ``normal_std_deg.exr`` (Y).

Every file's header carries ``chromaticities`` (Rec. 709 / sRGB primaries, D65 white point) on
the colour maps, and on all of them the sample's physical size: ``sampleSizeMeters`` (the side of
the square, :func:`sample_size_m`) and the standard ``xDensity`` (pixels per inch), plus a
``comments`` line saying what the map holds. The colour maps are in the camera's linear RGB,
which these tags declare Rec. 709: true for the simulator and for photos decoded to linear sRGB
primaries.

**GGX fit** (:func:`ggx_fit_table`): the slope-space densities of App. C's lobe,
:math:`\tfrac12[\mathcal N(y; 0, \sigma_1^2 I) + \mathcal N(y; 0, \sigma_2^2 I)]`, and of GGX,
:math:`\alpha^2 / (\pi(\alpha^2 + |y|^2)^2)`, both normalised over the half-vector plane
(:math:`|y| = \tan\theta_h`; GGX's is :math:`D(h)\cos^4\theta_h`). :math:`\alpha` minimises the
:math:`L_2` distance between them over the plane. Both scale with :math:`\sigma`, so
:math:`\alpha = k(\gamma)\,\sigma`, tabulated over :math:`\gamma \in [1, 100]` (log-spaced,
interpolated in :math:`\log\gamma`; beyond, the narrow lobe alone: :math:`k \propto \gamma^{-2}`).
The fit's relative :math:`L_2` error (:func:`ggx_fit_error`) is 21 % at :math:`\gamma = 1` (one
Gaussian against GGX's :math:`|y|^{-4}` tails), 7 % at 1.5 (GGX's own kurtosis), 14 % at 2,
28-33 % at 3-6: the GGX alpha is a one-lobe summary, the two Beckmann lobes of the Mitsuba
export (:mod:`.mitsuba`) are exact in slope space.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np

from ..capture.store import StoreError
from ..fit.results import fit_lobe, valid_map
from ..model.specular import kurtosis_widths

TEXTURES = {
    "diffuse": "diffuse albedo a_d (base colour), linear RGB; Lambert BRDF a_d / pi",
    "specular": "specular albedo a_s at normal incidence (Fresnel F0 = 0.06 cancelled), linear RGB",
    "sigma": "lobe width sigma (std of the half-vector slope, per axis; larger = rougher)",
    "gamma": "lobe kurtosis gamma >= 1 (App. C: two Gaussians of widths c sigma / gamma and c sigma gamma)",
    "alpha_beckmann": "Beckmann roughness alpha = sqrt(2) sigma (one lobe of the same slope variance)",
    "alpha_ggx": "GGX alpha fitted (least squares in slope space) to the two-Gaussian lobe; perceptual roughness = sqrt",
    "normal": "unit normal x, y, z in the sample frame (z up), signed",
    "normal_tangent": "tangent-space normal (n + 1) / 2; tangent +x (columns), bitangent +y (up the image): OpenGL Y+",
    "valid": "1 where most measurements were unclipped, else 0",
}
"""EXR file stem -> what it holds (:func:`export_textures`)."""

UNCERTAINTY_TEXTURES = {
    "a_d_std": "standard deviation of a_d per channel (Laplace approximation, paper_repro.fit.uncertainty)",
    "a_s_std": "standard deviation of a_s per channel (Laplace approximation)",
    "log_sigma_std": "standard deviation of log sigma (Laplace approximation)",
    "normal_std_deg": "standard deviation of the normal's direction in degrees (Laplace approximation)",
    "a_d_a_s_corr": "correlation of a_d and a_s per channel (Laplace approximation)",
}
"""The result's uncertainty maps, written as they are where the result holds them."""

COLOUR_TEXTURES = ("diffuse", "specular")
REC709_D65 = (0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290)
"""EXR ``chromaticities``: red, green, blue and white (x, y): Rec. 709 / sRGB primaries, D65."""

GGX_GAMMA_MAX = 100.0


def sample_size_units(ds) -> float:
    """Side of the sample square in world units: the result's recorded ``sample_size_units``
    (top level or in its ``capture`` attributes) if any, else from the pixel centres (exact for
    the grid of docs/conventions.md: centres ``(k + 1/2) size / N - size / 2``)."""
    for attrs in (ds.attrs, ds.attrs.get("capture") or {}):
        if attrs.get("sample_size_units") is not None:
            return float(attrs["sample_size_units"])
    N = ds.sizes["x"]
    x = np.asarray(ds.x.values, np.float64)
    return float(abs(x[-1] - x[0]) * N / (N - 1)) if N > 1 else float(2 * abs(x[0]))


def sample_size_m(ds) -> float | None:
    """Side of the sample square in metres (``sample_size_units * setup.meters_per_unit``), or None
    when the result's setup does not record ``meters_per_unit``."""
    mpu = (ds.attrs.get("setup") or {}).get("meters_per_unit")
    return None if mpu is None else sample_size_units(ds) * float(mpu)


def beckmann_alpha(sigma):
    r"""Beckmann roughness of one lobe with the mixture's slope variance: :math:`\sqrt2\,\sigma`
    (a Beckmann slope density of roughness alpha is a normal density of std alpha / sqrt 2)."""
    return math.sqrt(2.0) * np.asarray(sigma, np.float64)


def lobe_widths(sigma, gamma):
    """App. C's two lobe widths (c sigma / gamma, c sigma gamma) of maps, float64 numpy
    (:func:`paper_repro.model.specular.kurtosis_widths`)."""
    return kurtosis_widths(np.asarray(sigma, np.float64), np.asarray(gamma, np.float64))


def _mixture(r, gamma):
    s1, s2 = lobe_widths(1.0, gamma)
    return 0.5 * (np.exp(-0.5 * (r / s1) ** 2) / (2 * np.pi * s1**2) + np.exp(-0.5 * (r / s2) ** 2) / (2 * np.pi * s2**2))


def _ggx(r, alpha):
    return alpha**2 / (np.pi * (alpha**2 + r**2) ** 2)


def _fit(gammas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(k, relative L2 error) of the GGX fit at sigma = 1 (module doc) for each gamma: the cost on a
    grid of log k, then golden-section search around its minimum (all gammas at once)."""
    t = np.linspace(math.log(1e-7), math.log(1e3), 2001)  # radial grid, uniform in log r
    r = np.exp(t)
    w = 2 * np.pi * r**2 * (t[1] - t[0])  # d^2 y = 2 pi r dr = 2 pi r^2 d(log r)
    m = np.stack([_mixture(r, float(g)) for g in gammas])  # (G, R)
    cost = lambda logk: np.sum(w * (_ggx(r, np.exp(logk)[:, None]) - m) ** 2, -1)
    grid = np.linspace(math.log(1e-5), math.log(10.0), 61)
    i = np.argmin(np.stack([cost(np.full(len(gammas), g)) for g in grid], -1), -1)
    lo, hi = grid[np.maximum(i - 1, 0)], grid[np.minimum(i + 1, len(grid) - 1)]
    phi = (math.sqrt(5) - 1) / 2
    for _ in range(60):
        a, b = hi - phi * (hi - lo), lo + phi * (hi - lo)
        left = cost(a) < cost(b)
        lo, hi = np.where(left, lo, a), np.where(left, b, hi)
    logk = (lo + hi) / 2
    return np.exp(logk), np.sqrt(cost(logk) / np.sum(w * m**2, -1))


@functools.lru_cache(maxsize=1)
def ggx_fit_table() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(gamma (G,), k = alpha_ggx / sigma (G,), relative L2 error (G,)) of the GGX fit over
    gamma in [1, 100] (module doc), computed once per process."""
    gammas = np.geomspace(1.0, GGX_GAMMA_MAX, 81)
    k, err = _fit(gammas)
    return gammas, k, err


def ggx_ratio(gamma) -> np.ndarray:
    """:math:`k(\\gamma) = \\alpha_{GGX} / \\sigma` (module doc)."""
    gammas, k, _ = ggx_fit_table()
    g = np.asarray(gamma, np.float64)
    if np.any(g < 1) or not np.all(np.isfinite(g)):
        raise ValueError("gamma must be finite and >= 1")
    inside = np.exp(np.interp(np.log(np.minimum(g, GGX_GAMMA_MAX)), np.log(gammas), np.log(k)))
    return np.where(g > GGX_GAMMA_MAX, k[-1] * (GGX_GAMMA_MAX / np.maximum(g, 1.0)) ** 2, inside)


def ggx_alpha(sigma, gamma) -> np.ndarray:
    """GGX alpha fitted to App. C's lobe of width ``sigma`` and kurtosis ``gamma`` (module doc)."""
    return ggx_ratio(gamma) * np.asarray(sigma, np.float64)


def result_ggx_alpha(ds) -> np.ndarray:
    """One GGX alpha per pixel of a result (``alpha_ggx.exr``, the glTF roughness): :func:`ggx_alpha`
    of its Gaussian lobe, or for a result fitted with the GGX lobe the geometric mean of its two GGX
    lobes' alphas (module doc)."""
    sigma, gamma = ds.sigma.values, ds.gamma.values
    if fit_lobe(ds) == "ggx":
        return beckmann_alpha(np.sqrt(np.prod(lobe_widths(sigma, gamma), axis=0)))
    return ggx_alpha(sigma, gamma)


def ggx_fit_error(gamma) -> np.ndarray:
    """Relative L2 distance (slope space) between the fitted GGX lobe and App. C's lobe."""
    gammas, _, err = ggx_fit_table()
    return np.interp(np.log(np.clip(np.asarray(gamma, np.float64), 1.0, GGX_GAMMA_MAX)), np.log(gammas), err)


def tangent_normal(normal) -> np.ndarray:
    """The tangent-space normal map (n + 1) / 2 of unit normals (..., 3) of the flat sample
    (tangent +x, bitangent +y, normal +z: the OpenGL convention); DirectX's flips G to 1 - G."""
    n = np.asarray(normal, np.float64)
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    return (n + 1.0) / 2.0


def texture_maps(ds) -> dict:
    """Stem -> array (N, N[, 3]) float32 of every texture of :data:`TEXTURES`."""

    sigma, gamma = ds.sigma.values, ds.gamma.values
    maps = {
        "diffuse": ds.a_d.values,
        "specular": ds.a_s.values,
        "sigma": sigma,
        "gamma": gamma,
        "alpha_beckmann": beckmann_alpha(sigma),
        "alpha_ggx": result_ggx_alpha(ds),
        "normal": ds.normal.values,
        "normal_tangent": tangent_normal(ds.normal.values),
        "valid": valid_map(ds).astype(np.float32),
    }
    return {k: np.asarray(v, np.float32) for k, v in maps.items()}


def header(ds, comment: str, colour: bool) -> dict:
    """EXR header attributes: ``comments``, ``chromaticities`` (colour maps), the sample's size."""
    h = {"comments": comment, "software": "paper-repro export"}
    if colour:
        h["chromaticities"] = REC709_D65
    size_m = sample_size_m(ds)
    if size_m is not None:
        h["sampleSizeMeters"] = float(size_m)
        h["xDensity"] = float(ds.sizes["x"] / (size_m / 0.0254))
    h["sampleSizeUnits"] = float(sample_size_units(ds))
    return h


def write_exr(path, image, attrs: dict | None = None) -> None:
    """A linear float32 EXR (RGB for (H, W, 3), Y for (H, W)), ZIP-compressed, with extra header
    ``attrs`` (str, float or the 8-float ``chromaticities``)."""
    import OpenEXR  # lazy: only EXR files need it

    a = np.ascontiguousarray(np.asarray(image, dtype=np.float32))
    if a.ndim not in (2, 3) or (a.ndim == 3 and a.shape[-1] != 3):
        raise ValueError(f"an EXR texture must be (H, W) or (H, W, 3), got {a.shape}")
    h = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage, **(attrs or {})}
    OpenEXR.File(h, {"RGB": a} if a.ndim == 3 else {"Y": a}).write(str(path))


def refuse_clash(paths, out_dir, overwrite: bool) -> None:
    """:class:`~paper_repro.capture.store.StoreError` if any of ``paths`` exists and not ``overwrite``."""
    clash = [str(Path(p).relative_to(out_dir)) for p in paths if Path(p).exists()]
    if clash and not overwrite:
        raise StoreError(f"{out_dir} already holds {', '.join(clash)}; pass overwrite=True (--overwrite) to replace them")


def export_textures(ds, out_dir, overwrite: bool = False) -> list[Path]:
    """Write every texture of :data:`TEXTURES` (module doc) into ``out_dir`` (made if missing).
    Existing files of these names are kept unless ``overwrite``. Returns the paths."""
    out_dir = Path(out_dir)
    comments = {**TEXTURES, **{k: v for k, v in UNCERTAINTY_TEXTURES.items() if k in ds}}
    paths = [out_dir / f"{stem}.exr" for stem in comments]
    refuse_clash(paths, out_dir, overwrite)
    out_dir.mkdir(parents=True, exist_ok=True)
    maps = {**texture_maps(ds), **{k: np.asarray(ds[k].values, np.float32) for k in UNCERTAINTY_TEXTURES if k in ds}}
    for p, stem in zip(paths, comments):
        write_exr(p, maps[stem], header(ds, comments[stem], stem in COLOUR_TEXTURES))
    return paths
