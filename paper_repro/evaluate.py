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

import numpy as np
import xarray as xr

from .errors import UserError
from .setup import Setup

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
    import jax.numpy as jnp

    from . import model
    from .fit import sample_points, setup_of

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
        raise UserError("the truth store has no ground truth (not a simulated capture)")
    if result.sizes["y"] != truth.sizes["y"] or result.sizes["x"] != truth.sizes["x"]:
        raise UserError(f"result ({result.sizes['y']} x {result.sizes['x']} px) and truth ({truth.sizes['y']} x {truth.sizes['x']} px) "
                        "differ in resolution: score a result against the capture it was fitted from")
    if not (np.allclose(result.x.values, truth.x.values) and np.allclose(result.y.values, truth.y.values)):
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


def evaluate(result: xr.Dataset, truth: xr.Dataset, relight: bool = True) -> dict:
    """All metrics of a result against a simulated capture (see module doc), over the result's
    valid pixels (:func:`paper_repro.results.valid_map`; ``invalid_pixels`` counts the others)."""
    from .emission import MonitorEmission
    from .results import valid_map

    check_pair(result, truth)
    emission = MonitorEmission(**result.attrs["emission"])
    valid = valid_map(result)
    out = map_metrics({k: result[k].values for k in ("a_d", "a_s", "sigma", "normal")}, truth, valid)
    out["invalid_pixels"] = int((~valid).sum())
    out["held_out_median_rel"] = held_out_error(result.theta.values, truth, emission)
    if relight:
        out["relight_psnr_db"] = relight_psnr(result, truth, emission)
    return out


def relight_renderings(result: xr.Dataset, truth: xr.Dataset, fresnel=True, emission=None) -> np.ndarray:
    """The fitted maps rendered (:mod:`paper_repro.render`) as the simulated capture's relighting
    photos see them: under each of its white disks, from each of its views, (view, light, N, N, 3).
    The photos also hold the panel's black level (the rest of the screen glows at
    ``black_level`` of white) and the room's ambient light; both are added by linearity from the
    capture's display and camera attributes, in the fit's units (``c_E`` = camera units).
    ``fresnel``: as in :func:`paper_repro.render.render_maps` (``"capture"``: Fig. 10's "without
    Fresnel")."""
    from . import render
    from .emission import MonitorEmission
    from .fit import sample_points, setup_of
    from .setup import Setup

    emission = MonitorEmission(**result.attrs["emission"]) if emission is None else emission
    at = truth.attrs
    setup = setup_of(truth)
    pts = sample_points(truth)
    maps = {k: result[k].values for k in render.MAP_NAMES}
    black, ambient = at["display"]["black_level"], at["camera"]["ambient"]
    room = ambient * emission.c_E * (maps["a_d"] + 0.05 * maps["a_s"])
    out = []
    for vs in at["views"].values():
        view = Setup.from_dict(vs)
        kw = dict(emission=emission, view=view, fresnel=fresnel)
        glow = render.render_maps(maps, pts, setup, np.ones((9, 16)), **kw)
        out.append([(1 - black) * render.render_maps(maps, pts, setup, tuple(light), **kw) + black * glow + room for light in at["lights"]])
    return np.asarray(out, np.float32)


def psnr_table(renderings: np.ndarray, truth: xr.Dataset) -> dict:
    """PSNR (dB) of :func:`relight_renderings` against the relighting photos, per view and light,
    and the minimum per view."""
    from . import render

    out = {}
    for v, name in enumerate(truth.attrs["views"]):
        vals = [float(render.psnr(renderings[v, li], truth.relight.values[v, li])) for li in range(renderings.shape[1])]
        out[name] = {"per_light": vals, "min": min(vals)}
    return out


def relight_psnr(result: xr.Dataset, truth: xr.Dataset, emission) -> dict:
    """:func:`psnr_table` of :func:`relight_renderings` (Fresnel at the new geometry)."""
    return psnr_table(relight_renderings(result, truth, emission=emission), truth)


def truth_theta(truth: xr.Dataset) -> np.ndarray:
    """The ground-truth maps of a simulated capture as the fit's unknowns theta (N*N, 10), the
    observed specular albedo with the capture's Fresnel factor restored (Sec. 5.2)."""
    from . import fresnel, model
    from .fit import sample_points, setup_of

    n = truth.normal.values.reshape(-1, 3)
    cos_o = np.sum(n * setup_of(truth).view_direction(sample_points(truth).reshape(-1, 3)), -1)[:, None]
    a_obs = np.asarray(fresnel.restore(truth.a_s.values.reshape(-1, 3), cos_o))
    return model.pack(truth.a_d.values.reshape(-1, 3), a_obs, truth.sigma.values.ravel(), truth.gamma.values.ravel(), n[:, :2] / n[:, 2:3])


def truth_result(truth: xr.Dataset, emission, theta=None) -> xr.Dataset:
    """The ground-truth maps as a result Dataset (the capture's geometry, the calibrated
    ``emission``): :func:`relight_psnr` of it is what a perfect fit would score. ``theta``
    (N*N, 10): other unknowns in their place (e.g. a fit started at the truth)."""
    import dataclasses

    from . import results
    from .fit import maps, measurements

    attrs = {"capture": {k: truth.attrs[k] for k in ("sample", "size", "seed") if k in truth.attrs}, "setup": truth.attrs["setup"],
             "emission": dataclasses.asdict(emission), "source": "ground truth" if theta is None else "unknowns given"}
    theta = truth_theta(truth) if theta is None else theta
    return results.result_dataset(maps(theta, measurements(truth)), truth.x.values, truth.y.values, attrs)


def from_truth(truth: xr.Dataset, emission, iterations: int = 20) -> dict:
    """:func:`map_metrics` of the per-pixel stage (:func:`paper_repro.fit.fit_pixels`, no
    searches) started at the truth and run ``iterations`` LM steps at the data resolution: the
    minimum the per-pixel objective has near the truth for this capture's noise; with its relit
    PSNR per view (``relight_psnr_db``, the worst light: what the capture's data can tell a new
    view, e.g. nothing of a lobe that never reflects the screen)."""
    from .fit import FitConfig, fit_pixels, maps, measurements

    cfg = FitConfig(refit_fraction=None)
    m = measurements(truth, cfg)
    theta = fit_pixels(m, truth_theta(truth), iterations, emission, cfg)
    psnr = relight_psnr(truth_result(truth, emission, theta), truth, emission)
    return {**map_metrics(maps(theta, m), truth), "relight_psnr_db": {v: p["min"] for v, p in psnr.items()}}

