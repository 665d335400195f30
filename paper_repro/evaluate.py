r"""Accuracy of a reconstruction against the simulator's ground truth.

* normal angular error (degrees): median and 95th percentile;
* diffuse and specular albedo relative error :math:`\|a - a^*\| / \|a^*\|` (RGB norms), median;
  the specular one over pixels with a visible specular lobe (:math:`\bar a_s^* \ge 0.05`);
* :math:`|\log\sigma - \log\sigma^*|` median over the same pixels;
* held-out frequency prediction error: the RMS of :math:`|\hat Z - Z|` over the held-out
  frequencies (never fitted) and channels, relative to the pixel's DC measurement (the
  held-out spectra of diffuse pixels are noise, so they are not a scale of their own); median
  over pixels;
* PSNR of renderings of the maps under the held-out disk lights against the simulated
  photographs, per view (:mod:`paper_repro.render`).

Two floors say how much of an error the data and the model leave to any fit:
:func:`truth_result` (the ground-truth maps as a result, whose relit PSNR is the renderer's own
gap to the simulator at each view) and :func:`from_truth` (the per-pixel stage started at the
truth: the error at the estimator's own minimum, which camera noise sets).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import xarray as xr
import yaml

from . import model, render
from .capture.photo_io import read_photo
from .capture.readers import measurements, sample_points, setup_of
from .capture.store import open_capture, store_kind
from .errors import UserError
from .fit import FitConfig, fit_pixels, maps, placements, results
from .fit.results import render_lobe, valid_map
from .model.emission import MonitorEmission
from .capture.setup import Setup
from .simulate import brdf

SPECULAR_VISIBLE = 0.05
"""Mean specular albedo above which a pixel's lobe is scored (a_s and log sigma errors)."""


def normal_errors(n, n_true) -> np.ndarray:
    """Angles (degrees) between unit normals (..., 3)."""
    c = np.clip(np.sum(np.asarray(n) * np.asarray(n_true), -1), -1.0, 1.0)
    return np.degrees(np.arccos(c))


def relative_errors(a, a_true) -> np.ndarray:
    """:math:`\\|a - a^*\\| / \\|a^*\\|` over the last axis."""
    a, a_true = np.asarray(a, np.float64), np.asarray(a_true, np.float64)
    return np.linalg.norm(a - a_true, axis=-1) / np.maximum(np.linalg.norm(a_true, axis=-1), 1e-6)


def map_metrics(result: xr.Dataset | dict, truth: xr.Dataset, valid=None) -> dict:
    """Map errors of a result (maps a_d, a_s, sigma, normal at the truth's resolution) over the
    pixels ``valid`` (y, x) (all by default)."""
    valid = np.ones(truth.normal.shape[:2], bool) if valid is None else np.asarray(valid, bool)
    get = lambda k: np.asarray(result[k])[valid]
    ang = normal_errors(get("normal"), truth.normal.values[valid])
    e_d = relative_errors(get("a_d"), truth.a_d.values[valid])
    visible = truth.a_s.values[valid].mean(-1) >= SPECULAR_VISIBLE
    out = {
        "normal_median_deg": float(np.median(ang)),
        "normal_p95_deg": float(np.percentile(ang, 95)),
        "a_d_median_rel": float(np.median(e_d)),
        "specular_pixels": float(visible.mean()),
    }
    if visible.any():
        e_s = relative_errors(get("a_s"), truth.a_s.values[valid])[visible]
        e_l = np.abs(np.log(get("sigma")) - np.log(truth.sigma.values[valid]))[visible]
        out.update({"a_s_median_rel": float(np.median(e_s)), "log_sigma_median_abs": float(np.median(e_l))})
    return out


def held_out_error(theta, ds: xr.Dataset, emission) -> float:
    """Median over pixels of the held-out frequencies' prediction error relative to the DC (see module doc)."""


    held = np.flatnonzero(ds.held_out.values == 1)
    if len(held) == 0:
        raise ValueError("the capture has no held-out frequencies")
    freqs = np.stack([ds.freq_x.values[held], ds.freq_y.values[held]], -1)
    N = ds.sizes["y"]
    points = sample_points(ds).reshape(-1, 3)
    errs = []
    theta = np.asarray(theta).reshape(N * N, -1)
    sp = ds.spectrum.isel(frequency=held).values  # (F, N, N, 3, 2)
    Z = (sp[..., 0] + 1j * sp[..., 1]).reshape(len(held), N * N, 3).transpose(1, 0, 2)
    dc = np.linalg.norm(ds.spectrum.isel(frequency=0, part=0).values.reshape(N * N, 3), axis=-1)
    for i in range(0, N * N, 16384):
        sl = slice(i, min(i + 16384, N * N))
        pre = model.precompute(setup_of(ds), points[sl], emission, freqs, dtype=jnp.float32)
        pred = np.asarray(model.spectrum(jnp.asarray(theta[sl], jnp.float32), pre))
        errs.append(np.linalg.norm(pred - Z[sl], axis=(1, 2)) / np.sqrt(len(held)) / np.maximum(dc[sl], 1e-12))
    return float(np.median(np.concatenate(errs)))


def check_pair(result: xr.Dataset, truth: xr.Dataset) -> None:
    """Raise :class:`~paper_repro.errors.UserError` unless ``result`` is a fit of the capture
    ``truth``: ground truth present, the same pixel grid, sample, seed and geometry."""
    if "normal" not in truth or "a_d" not in truth:
        raise UserError("the truth has no ground truth maps (not a simulated capture; see paper_repro.evaluate.TRUTH_FILES)")
    if result.sizes["y"] != truth.sizes["y"] or result.sizes["x"] != truth.sizes["x"]:
        raise UserError(f"result ({result.sizes['y']} x {result.sizes['x']} px) and truth ({truth.sizes['y']} x {truth.sizes['x']} px) "
                        "differ in resolution: score a result against the capture it was fitted from")
    if "x" in truth.coords and not (np.allclose(result.x.values, truth.x.values) and np.allclose(result.y.values, truth.y.values)):
        raise UserError("result and truth cover different pixel grids: score a result against the capture it was fitted from")
    captured = result.attrs.get("capture", {})
    for key in ("sample", "seed"):
        if key in captured and key in truth.attrs and captured[key] != truth.attrs[key]:
            raise UserError(f"the result was fitted from {key} {captured[key]!r}, the truth store is {key} {truth.attrs[key]!r}: "
                            "score a result against the capture it was fitted from")
    if "setup" in result.attrs and "setup" in truth.attrs:
        a, b = Setup.from_dict(result.attrs["setup"]), Setup.from_dict(truth.attrs["setup"])
        if not all(np.allclose(getattr(a, k), getattr(b, k)) for k in ("T", "t", "E", "aspect")):
            raise UserError("the result was fitted from a capture of another geometry (setup) than the truth store's")


RELIGHT_FRESNEL = {"schlick": True, "none": False, "capture": "capture", "conductor": "conductor", "dielectric": render.Dielectric()}
"""Named Fresnel modes -> :func:`paper_repro.render.render_maps`'s ``fresnel``
(:mod:`paper_repro.render.fresnel`): Schlick's factor restored at the new geometry; none (the
normal-incidence a_s as is); the capture's factor frozen; a metal's (Schlick's curve with the
pixel's own F0); the exact dielectric's (index 1.6488, that of F0 = 0.06, or :func:`relight_fresnel`'s ``ior``)."""


def fit_ior(result: xr.Dataset) -> float | None:
    """The index of refraction a result was fitted with (``FitConfig.ior``, ``fit --ior``; None:
    Schlick's at F0 = 0.06): the default index of its dielectric relighting (:func:`relight_result`,
    the Mitsuba export)."""
    return result.attrs.get("settings", {}).get("ior")


def fit_fresnel(result: xr.Dataset) -> str:
    """The relighting's Fresnel mode (:data:`RELIGHT_FRESNEL`) of the law a result was fitted with:
    ``"conductor"`` for a fit told it is a metal (``FitConfig.metal``), ``"dielectric"`` for one
    told its index (``FitConfig.ior``; at that index, :func:`relight_ior`), else ``"schlick"``
    (the paper's Sec. 5.3): :func:`relight_result`'s default."""
    settings = result.attrs.get("settings", {})
    return "conductor" if settings.get("metal") else "schlick" if settings.get("ior") is None else "dielectric"


def relight_ior(result: xr.Dataset, fresnel: str, ior: float | None = None) -> float | None:
    """``ior``, or for the ``"dielectric"`` mode without one the index the result was fitted with
    (:func:`fit_ior`): the index :func:`relight_result` and the Mitsuba export render."""
    return fit_ior(result) if ior is None and fresnel == "dielectric" else ior


def relight_law(result: xr.Dataset, fresnel: str | None = None, ior: float | None = None) -> tuple[str, float | None]:
    """The relighting's Fresnel mode name and index: ``fresnel`` or by default :func:`fit_fresnel`'s,
    and :func:`relight_ior`'s index for it (what :func:`relight_result` renders)."""
    fresnel = fit_fresnel(result) if fresnel is None else fresnel
    return fresnel, relight_ior(result, fresnel, ior)


def relight_fresnel(fresnel: str = "schlick", ior: float | None = None):
    """:data:`RELIGHT_FRESNEL`'s mode of name ``fresnel``, the dielectric's of index ``ior`` if given;
    a :class:`~paper_repro.errors.UserError` names what is wrong."""
    if fresnel not in RELIGHT_FRESNEL:
        raise UserError(f"fresnel {fresnel!r}: one of {', '.join(RELIGHT_FRESNEL)}")
    if ior is None:
        return RELIGHT_FRESNEL[fresnel]
    if fresnel != "dielectric":
        raise UserError(f"an index of refraction ({ior}) goes with the dielectric Fresnel mode, not {fresnel!r}: give fresnel dielectric")
    try:
        return render.Dielectric(float(ior))
    except (TypeError, ValueError) as exc:
        raise UserError(str(exc)) from None


def relight_result(result: xr.Dataset, disk, camera=None, fresnel: str | None = None, lobe: str | None = None,
                   black_level: float = 0.0, ambient: float = 0.0, ior: float | None = None) -> np.ndarray:
    """A result's maps rendered (:func:`paper_repro.render.render_maps`) under a white screen
    ``disk`` (:class:`paper_repro.render.Disk`) from ``camera`` (world position, default the
    capture's), in the fit's units (N, N, 3): the rest of the screen glowing at ``black_level`` of
    white and a room light ``ambient`` (of the screen's white, on the albedos) added by linearity,
    as a photo of a real screen holds them. ``fresnel``, ``ior``: :func:`relight_fresnel`'s, by
    default the law the result was fitted with (:func:`relight_law`); ``lobe``:
    default the result's own (:func:`paper_repro.fit.results.render_lobe`). A camera or screen the
    sample cannot see is a :class:`~paper_repro.errors.UserError`."""
    mode = relight_fresnel(*relight_law(result, fresnel, ior))
    if not (0 <= black_level < 1) or ambient < 0:
        raise UserError("the black level must be in [0, 1) and the ambient light >= 0")
    emission = MonitorEmission(**result.attrs["emission"])
    maps = {k: result[k].values for k in render.MAP_NAMES}
    kw = dict(emission=emission, view=camera, fresnel=mode, lobe=lobe or render_lobe(result))
    setup, pts = setup_of(result), sample_points(result)
    try:
        img = render.render_maps(maps, pts, setup, disk, **kw)
        if black_level > 0:
            img = (1 - black_level) * img + black_level * render.render_maps(maps, pts, setup, np.ones((9, 16)), **kw)
    except ValueError as exc:  # a camera or screen the sample cannot see
        raise UserError(f"cannot render this view: {exc}") from None
    return img + ambient * emission.c_E * (maps["a_d"] + 0.05 * maps["a_s"])


REFERENCES = "references.yaml"
"""The file of a truth folder that lists reference photos: ``photos:``, each with ``file`` (a
rectified linear EXR of the sample at the maps' resolution, in the fit's units), ``camera``
(world position X Y Z), ``disk`` (a white disk CX CY R on the capture's screen, screen units) and optionally
``fresnel`` (:data:`RELIGHT_FRESNEL`, default ``schlick``; ``dielectric`` with an ``ior``, default
1.6488), ``black_level`` and ``ambient``."""


def load_references(folder: Path, shape) -> list[dict]:
    """The reference photos of a truth folder (:data:`REFERENCES`), each entry with its image
    under ``photo``; [] without the file. Raises :class:`~paper_repro.errors.UserError` naming what
    is wrong."""

    f = folder / REFERENCES
    if not f.exists():
        return []
    try:
        doc = yaml.safe_load(f.read_text())
    except yaml.YAMLError as exc:
        raise UserError(f"{f}: not valid YAML ({str(exc).splitlines()[0]})") from None
    entries = doc.get("photos") if isinstance(doc, dict) else None
    if not isinstance(entries, list) or not entries:
        raise UserError(f"{f}: needs a list 'photos:' of entries with file, camera and disk")
    out = []
    for i, e in enumerate(entries):
        where = f"{f}, photo {i + 1}"
        if not isinstance(e, dict) or not {"file", "camera", "disk"} <= set(e):
            raise UserError(f"{where}: needs file, camera (X Y Z) and disk (CX CY R)")
        camera, disk = np.asarray(e["camera"], np.float64), np.asarray(e["disk"], np.float64)
        if camera.shape != (3,) or not (np.all(np.isfinite(camera)) and camera[2] > 0):
            raise UserError(f"{where}: camera must be X Y Z above the sample plane (Z > 0, world units)")
        if disk.shape != (3,) or not (np.all(np.isfinite(disk)) and disk[2] > 0):
            raise UserError(f"{where}: disk must be CX CY R with R > 0 (screen units)")
        photo_file = folder / str(e["file"])
        if not photo_file.is_file():
            raise UserError(f"{where}: no such photo {photo_file}")
        photo = read_photo(photo_file)
        if photo.shape[:2] != tuple(shape):
            raise UserError(f"{photo_file}: {photo.shape[1]} x {photo.shape[0]} px, the maps are {shape[1]} x {shape[0]}")
        fres, ior = e.get("fresnel", "schlick"), e.get("ior")
        try:
            relight_fresnel(fres, ior)
        except UserError as exc:
            raise UserError(f"{where}: {exc}") from None
        out.append({"file": str(e["file"]), "camera": camera.tolist(), "disk": disk.tolist(), "fresnel": fres, "ior": ior,
                    "black_level": float(e.get("black_level", 0.0)), "ambient": float(e.get("ambient", 0.0)), "photo": photo})
    return out


def reference_psnr(result: xr.Dataset, references: list[dict]) -> dict:
    """PSNR (dB) of the result relit as each reference photo was taken (:func:`relight_result`)
    against the photo, over the result's valid pixels: ``{file: dB}``."""
    valid = valid_map(result)
    return {r["file"]: render.psnr(relight_result(result, render.Disk(*r["disk"]), np.asarray(r["camera"]), r["fresnel"],
                                                  black_level=r["black_level"], ambient=r["ambient"], ior=r["ior"]), r["photo"], mask=valid)
            for r in references}


TRUTH_FILES = {"a_d": "diffuse.exr", "normal": "normal.exr", "a_s": "specular.exr", "sigma": "sigma.exr", "gamma": "gamma.exr",
               "region": "region.exr"}
"""A user's own ground truth as a folder of linear EXR maps, named as ``paper-repro export`` names
them (:func:`load_truth`): ``diffuse.exr`` (a_d, RGB) and ``normal.exr`` (unit normals, raw
signed x, y, z in the sample frame, z up) are required; ``specular.exr`` (a_s, RGB, the albedo at
normal incidence), ``sigma.exr`` (glossiness, needed with a_s), ``gamma.exr`` (kurtosis >= 1,
default 1) and ``region.exr`` (integer region ids, for per-region metrics) are optional. Maps
are at the result's resolution, row 0 at the sample's +y edge (docs/conventions.md)."""


def load_truth(path) -> xr.Dataset:
    """The ground truth at ``path``: a simulated capture store (with its relighting photos), or a
    folder of EXR maps (:data:`TRUTH_FILES`). Raises :class:`~paper_repro.errors.UserError` naming
    what is missing or wrong."""

    path = Path(path)
    if store_kind(path) is not None:
        return open_capture(path)
    if not path.is_dir():
        raise UserError(f"no truth at {path}: give a simulated capture store or a folder of EXR maps (diffuse.exr, normal.exr, ...)")
    maps = {}
    for name, file in TRUTH_FILES.items():
        f = path / file
        if f.exists():
            img = read_photo(f)
            maps[name] = img if name in ("a_d", "a_s", "normal") else img[..., 0]
        elif name in ("a_d", "normal"):
            raise UserError(f"{path}: the truth needs {file} (see paper_repro.evaluate.TRUTH_FILES)")
    shape = maps["a_d"].shape[:2]
    for name, a in maps.items():
        if a.shape[:2] != shape:
            raise UserError(f"{path / TRUTH_FILES[name]}: {a.shape[1]} x {a.shape[0]} pixels, but diffuse.exr is {shape[1]} x {shape[0]}")
        if not np.all(np.isfinite(a)):
            raise UserError(f"{path / TRUTH_FILES[name]}: contains NaN or infinite values")
    norm = np.linalg.norm(maps["normal"], axis=-1)
    if np.any(np.abs(norm - 1) > 1e-2) or np.any(maps["normal"][..., 2] <= 0):
        raise UserError(f"{path / 'normal.exr'}: needs unit normals with z > 0 (raw signed x, y, z; not encoded (n + 1) / 2)")
    if "a_s" in maps and "sigma" not in maps:
        raise UserError(f"{path}: specular.exr needs sigma.exr (the lobe's glossiness) beside it")
    if "gamma" in maps and np.any(maps["gamma"] < 1):
        raise UserError(f"{path / 'gamma.exr'}: kurtosis must be >= 1")
    if "sigma" in maps and np.any(maps["sigma"] <= 0):
        raise UserError(f"{path / 'sigma.exr'}: glossiness must be > 0")
    dims = {"a_d": ("y", "x", "channel"), "a_s": ("y", "x", "channel"), "normal": ("y", "x", "component"), "sigma": ("y", "x"),
            "gamma": ("y", "x"), "region": ("y", "x")}
    references = load_references(path, shape)
    ds = xr.Dataset({k: (dims[k], np.round(v).astype(np.int32) if k == "region" else v.astype(np.float32)) for k, v in maps.items()},
                    attrs={"kind": "truth", "source": str(path)})
    if references:
        ds["reference"] = (("photo", "y", "x", "channel"), np.stack([r.pop("photo") for r in references]).astype(np.float32))
        ds.attrs["references"] = references
    if "a_s" not in ds:
        ds["a_s"] = (dims["a_s"], np.zeros(shape + (3,), np.float32))
        ds["sigma"] = (dims["sigma"], np.ones(shape, np.float32))
    return ds


def evaluate(result: xr.Dataset, truth: xr.Dataset, relight: bool = True) -> dict:
    """All metrics of a result against a ground truth (see module doc; :func:`load_truth`), over
    the result's valid pixels (:func:`paper_repro.fit.results.valid_map`; ``invalid_pixels`` counts the
    others). ``a_s_median_rel`` compares the result's specular albedo at normal incidence (the
    capture's Fresnel factor divided out, Sec. 5.2) with the truth's, ``a_s_observed_median_rel``
    the observed lobe strength at the capture geometry with it. With a ``region`` map, the map
    metrics are also given per region (``regions``). With reference photos (:data:`REFERENCES`),
    ``reference_psnr_db`` scores the result relit as each was taken. The held-out and relit errors
    of the simulated views need the capture (a simulated capture store as the truth)."""

    check_pair(result, truth)
    emission = MonitorEmission(**result.attrs["emission"])
    valid = valid_map(result)
    get = {k: result[k].values for k in ("a_d", "a_s", "sigma", "normal")}
    out = map_metrics(get, truth, valid)
    observed = map_metrics({**get, "a_s": result["a_s_observed"].values}, truth, valid)
    if "a_s_median_rel" in observed:
        out["a_s_observed_median_rel"] = observed["a_s_median_rel"]
    out["invalid_pixels"] = int((~valid).sum())
    if "region" in truth:
        ids = truth.region.values
        out["regions"] = {str(int(r)): map_metrics(get, truth, valid & (ids == r)) for r in np.unique(ids[valid])}
    if "references" in truth.attrs:
        refs = [{**r, "photo": truth.reference.values[i]} for i, r in enumerate(truth.attrs["references"])]
        out["reference_psnr_db"] = reference_psnr(result, refs)
    if "spectrum" in truth:
        out["held_out_median_rel"] = held_out_error(result.theta.values, truth, emission)
        if relight and "relight" in truth:
            out["relight_psnr_db"] = relight_psnr(result, truth, emission)
    return out


def sample_material(truth: xr.Dataset) -> brdf.Material:
    """The simulator's reflectance family of a simulated capture (its ``material`` attribute;
    none: :data:`paper_repro.simulate.brdf.DEFAULT`)."""
    return brdf.Material.from_dict(truth.attrs.get("material"))


def sample_fresnel(truth: xr.Dataset):
    """The renderer's Fresnel mode for a simulated sample (:func:`paper_repro.render.render_maps`),
    from its capture's ``material`` attribute, as the user of a real capture knows what was
    captured: ``"conductor"`` for a metal; for an exact dielectric its index
    (:class:`paper_repro.render.Dielectric`: PLASTIC's and LAYERED's 1.5); else True (Schlick's with
    :math:`F_0 = 0.06`, the paper's Sec. 5.2, which the paper's samples photograph)."""
    law = sample_material(truth).fresnel
    if law.kind == "conductor":
        return "conductor"
    if law.kind == "dielectric":
        if law.coloured:
            raise ValueError(f"the renderer's dielectric mode has one index; this sample's differs per channel: {law.eta}")
        return render.Dielectric(law.eta[0])
    return True


def relight_renderings(result: xr.Dataset, truth: xr.Dataset, fresnel=None, emission=None) -> np.ndarray:
    """The fitted maps rendered (:mod:`paper_repro.render`) as the simulated capture's relighting
    photos see them: under each of its white disks, from each of its views, (view, light, N, N, 3).
    The photos also hold the panel's black level (the rest of the screen glows at
    ``black_level`` of white) and the room's ambient light; both are added by linearity from the
    capture's display and camera attributes, in the fit's units (``c_E`` = camera units).
    ``fresnel``: as in :func:`paper_repro.render.render_maps` (``"capture"``: Fig. 10's "without
    Fresnel"); None: the sample's own (:func:`sample_fresnel`)."""

    emission = MonitorEmission(**result.attrs["emission"]) if emission is None else emission
    fresnel = sample_fresnel(truth) if fresnel is None else fresnel
    at = truth.attrs
    setup = setup_of(truth)
    pts = sample_points(truth)
    maps = {k: result[k].values for k in render.MAP_NAMES}
    black, ambient = at["display"]["black_level"], at["camera"]["ambient"]
    room = ambient * emission.c_E * (maps["a_d"] + 0.05 * maps["a_s"])
    out = []
    for vs in at["views"].values():
        view = Setup.from_dict(vs)
        kw = dict(emission=emission, view=view, fresnel=fresnel, lobe=render_lobe(result))
        glow = render.render_maps(maps, pts, setup, np.ones((9, 16)), **kw)
        out.append([(1 - black) * render.render_maps(maps, pts, setup, tuple(light), **kw) + black * glow + room for light in at["lights"]])
    return np.asarray(out, np.float32)


def psnr_table(renderings: np.ndarray, truth: xr.Dataset) -> dict:
    """PSNR (dB) of :func:`relight_renderings` against the relighting photos, per view and light,
    and the minimum per view."""

    out = {}
    for v, name in enumerate(truth.attrs["views"]):
        vals = [float(render.psnr(renderings[v, li], truth.relight.values[v, li])) for li in range(renderings.shape[1])]
        out[name] = {"per_light": vals, "min": min(vals)}
    return out


def relight_psnr(result: xr.Dataset, truth: xr.Dataset, emission) -> dict:
    """:func:`psnr_table` of :func:`relight_renderings` (Fresnel at the new geometry)."""
    return psnr_table(relight_renderings(result, truth, emission=emission), truth)


def truth_theta(truth: xr.Dataset) -> np.ndarray:
    r"""The ground-truth maps of a simulated capture as the fit's unknowns theta (N*N, 10): the
    observed specular albedo is the truth's :math:`\rho_s` times the sample's own Fresnel factor
    :math:`F(\theta)/F(1)` at the capture geometry (:func:`sample_material`; Schlick's with
    :math:`F_0 = 0.06` for the paper's samples, Sec. 5.2), the strength its photos show."""

    n = truth.normal.values.reshape(-1, 3)
    cos_o = np.sum(n * setup_of(truth).view_direction(sample_points(truth).reshape(-1, 3)), -1)
    f = np.asarray(sample_material(truth).fresnel.factor(np.clip(cos_o, 0.0, 1.0)))
    a_obs = truth.a_s.values.reshape(-1, 3) * (f if f.ndim == 2 else f[:, None])
    return model.pack(truth.a_d.values.reshape(-1, 3), a_obs, truth.sigma.values.ravel(), truth.gamma.values.ravel(), n[:, :2] / n[:, 2:3])


def truth_result(truth: xr.Dataset, emission, theta=None, lobe: str = FitConfig().lobe) -> xr.Dataset:
    """The ground-truth maps as a result Dataset (the capture's geometry, the calibrated
    ``emission``): :func:`relight_psnr` of it is what a perfect fit would score, its maps drawn as
    the specular ``lobe`` (``FitConfig.lobe``) says. ``theta`` (N*N, 10): other unknowns in their
    place (e.g. a fit started at the truth)."""

    attrs = {"capture": {k: truth.attrs[k] for k in ("sample", "size", "seed") if k in truth.attrs}, "setup": truth.attrs["setup"],
             "emission": dataclasses.asdict(emission), "source": "ground truth" if theta is None else "unknowns given",
             "settings": {"lobe": lobe}}
    theta = truth_theta(truth) if theta is None else theta
    return results.result_dataset(maps(theta, measurements(truth)), truth.x.values, truth.y.values, attrs)


def from_truth(truth: xr.Dataset, emission, iterations: int = 20, more=(), lobe: str = FitConfig().lobe,
               ior: float | None = None, metal: bool = False) -> dict:
    """:func:`map_metrics` of the per-pixel stage (:func:`paper_repro.fit.fit_pixels`, no
    searches) started at the truth and run ``iterations`` LM steps at the data resolution: the
    minimum the per-pixel objective has near the truth for this capture's noise; with its relit
    PSNR per view (``relight_psnr_db``, the worst light: what the capture's data can tell a new
    view, e.g. nothing of a lobe that never reflects the screen). With ``more``, captures of
    other screen placements, the joint objective's (:func:`paper_repro.fit.placements.refine`).
    ``lobe``, ``ior``, ``metal``: the model's specular lobe and Fresnel law (``FitConfig.lobe``,
    ``FitConfig.ior``, ``FitConfig.metal``)."""

    cfg = FitConfig(refit_fraction=None, lobe=lobe, ior=ior, metal=metal)
    m, start = measurements(truth, cfg.saturation), truth_theta(truth)
    if more:
        placements.check_placements(truth, more)
        ms = placements.facing([m] + [measurements(d, cfg.saturation) for d in more], start, cfg)
        theta = placements.refine(ms, start, iterations, emission, cfg, rows=max(1, cfg.chunk // m.Z.shape[0]))
    else:
        theta = fit_pixels(m, start, iterations, emission, cfg)
    psnr = relight_psnr(truth_result(truth, emission, theta, lobe), truth, emission)
    return {**map_metrics(maps(theta, m), truth), "relight_psnr_db": {v: p["min"] for v, p in psnr.items()}}

