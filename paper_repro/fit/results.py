"""Result stores: the recovered SVBRDF maps as an xarray Dataset in a zarr v3 store (paper
Sec. 7, Fig. 7); their export as textures, a Mitsuba scene or a glTF material is
:mod:`paper_repro.export` (``export_textures`` and ``TEXTURES`` are re-exported here).

Schema (``attrs['kind'] == 'result'``): ``a_d``, ``a_s`` (y, x, channel) diffuse and specular
albedo (``a_s`` at normal incidence: the capture's Fresnel factor cancelled, Sec. 5.2;
``a_s_observed`` before), ``sigma`` and ``gamma`` (y, x) glossiness and kurtosis, ``normal``
(y, x, component) unit normals in the sample frame, ``theta`` (y, x, unknown) the raw
unknowns of :data:`paper_repro.model.UNKNOWNS`, and ``valid`` (y, x), False where most of a
pixel's measurements were clipped (:data:`paper_repro.fit.VALID_FRACTION`): its maps there are
placeholders, not measurements (a store without ``valid`` counts every pixel valid); and the
per-pixel uncertainty of :mod:`paper_repro.fit.uncertainty` (optional): ``a_d_std``, ``a_s_std``
(y, x, channel), ``log_sigma_std``, ``normal_std_deg`` (y, x), ``a_d_a_s_corr`` (y, x, channel). Attributes: the fit settings, the fitting
code's fingerprint (``code``, :func:`paper_repro.fit.code_fingerprint`), the monitor emission,
the capture's geometry, stage timings, ``schema_version``.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..capture.store import SCHEMA_VERSION, StoreError, header_problems, open_validated
from ..model import UNKNOWNS

RENDER_LOBES = {"microfacet": "microfacet", "app_c": "gaussian", "ggx": "ggx"}
"""The fit's specular lobe (``FitConfig.lobe``, :data:`paper_repro.model.SPECULAR_LOBES`) -> the
renderer's lobe that draws its maps as the fit's model saw them (:mod:`paper_repro.render`)."""


def fit_lobe(ds) -> str:
    """The specular lobe a result was fitted with (``FitConfig.lobe``; ``"microfacet"`` where its
    settings name none)."""
    return ds.attrs.get("settings", {}).get("lobe", "microfacet")


def render_lobe(ds) -> str:
    """:data:`RENDER_LOBES` of a result's fit lobe (:func:`fit_lobe`)."""
    return RENDER_LOBES[fit_lobe(ds)]


RESULT_VARIABLES = {
    "a_d": ("y", "x", "channel"),
    "a_s": ("y", "x", "channel"),
    "a_s_observed": ("y", "x", "channel"),
    "sigma": ("y", "x"),
    "gamma": ("y", "x"),
    "normal": ("y", "x", "component"),
    "theta": ("y", "x", "unknown"),
    "valid": ("y", "x"),
    "a_d_std": ("y", "x", "channel"),
    "a_s_std": ("y", "x", "channel"),
    "log_sigma_std": ("y", "x"),
    "normal_std_deg": ("y", "x"),
    "a_d_a_s_corr": ("y", "x", "channel"),
}
OPTIONAL = ("valid", "a_d_std", "a_s_std", "log_sigma_std", "normal_std_deg", "a_d_a_s_corr")
REQUIRED_ATTRS = ("emission", "setup")
UNITS = {
    "a_d": "albedo relative to the calibration sheet",
    "a_s": "specular albedo at normal incidence (Fresnel F0 = 0.06 cancelled)",
    "a_s_observed": "specular lobe strength at the capture geometry",
    "sigma": "glossiness (std of the half-vector lobe, tangent units)",
    "gamma": "kurtosis (>= 1)",
    "normal": "unit normal, sample frame (z up)",
    "theta": "raw unknowns (paper_repro.model.UNKNOWNS)",
    "valid": "1 where most measurements were unclipped, else 0",
    "a_d_std": "standard deviation of a_d (Laplace approximation, paper_repro.fit.uncertainty)",
    "a_s_std": "standard deviation of a_s (Laplace approximation)",
    "log_sigma_std": "standard deviation of log sigma (Laplace approximation)",
    "normal_std_deg": "standard deviation of the normal's direction, degrees (Laplace approximation)",
    "a_d_a_s_corr": "correlation of a_d and a_s per channel (Laplace approximation)",
}


def result_dataset(maps: dict, x, y, attrs: dict) -> xr.Dataset:
    """Build a result Dataset from maps (see module doc) and pixel coordinates."""

    ds = xr.Dataset({k: (dims, np.asarray(maps[k], bool if k == "valid" else np.float32), {"long_name": UNITS[k]})
                     for k, dims in RESULT_VARIABLES.items() if k in maps},
                    coords={"x": np.asarray(x, np.float32), "y": np.asarray(y, np.float32), "channel": np.arange(3),
                            "component": np.arange(3), "unknown": np.arange(len(UNKNOWNS))},
                    attrs={"schema_version": SCHEMA_VERSION, "kind": "result", "unknowns": list(UNKNOWNS), **attrs})
    problems = validate_result(ds)
    if problems:
        raise StoreError("invalid result: " + "; ".join(problems))
    return ds


def validate_result(ds: xr.Dataset) -> list[str]:
    """Problems with a result Dataset (empty when valid)."""
    problems = header_problems(ds, "result")
    for name, dims in RESULT_VARIABLES.items():
        if name not in ds:
            if name not in OPTIONAL:
                problems.append(f"missing variable {name!r}")
        elif ds[name].dims != dims:
            problems.append(f"{name} has dims {ds[name].dims}, expected {dims}")
    for a in REQUIRED_ATTRS:
        if a not in ds.attrs:
            problems.append(f"missing attribute {a!r}")
    if problems:
        return problems
    for name in set(RESULT_VARIABLES) - set(OPTIONAL):
        if not bool(np.isfinite(ds[name]).all()):
            problems.append(f"{name} contains NaN or infinite values")
    if bool((ds.sigma <= 0).any()) or bool((ds.gamma < 1).any()):
        problems.append("sigma <= 0 or gamma < 1")
    return problems


def open_result(path) -> xr.Dataset:
    """Open and validate a result store; :class:`~paper_repro.capture.store.StoreError` says what is wrong."""
    return open_validated(path, validate_result, "result")


def valid_map(ds: xr.Dataset) -> np.ndarray:
    """(y, x) bool: the pixels whose maps the data support (all, for a store without ``valid``)."""
    return ds.valid.values.astype(bool) if "valid" in ds else np.ones((ds.sizes["y"], ds.sizes["x"]), bool)
