r"""Monitor calibration (paper App. A).

"We capture a dataset from a sheet of plain white paper, which we assume to be roughly
Lambertian. We then run a version of the optimization problem with the diffuse albedo fixed to
constant one, specular albedo to zero, and the normals to [0 0 1], and the glossiness and kurtosis
ignored. We choose an evenly spaced subset of a few hundred pixels and optimize to find the four
monitor Gaussian parameters that give the best fit to the data there. This procedure also fixes
the radiometric scale so that the albedo variables will be in proportion to the calibration paper
albedo."

The four unknowns are :class:`~paper_repro.model.emission.MonitorEmission`'s ``c_E``, ``s_x``, ``s_y``,
``m_y``; they enter the model through :math:`N_{WE}` and the diffuse spectra only
(:func:`paper_repro.model.geometry_terms`, which takes them as traced values). The residual is
one compiled program, its Jacobian is JAX's exact forward-mode derivative of it, and a
trust-region least-squares solver (``scipy.optimize.least_squares``, the spreads and peak kept
positive) fits them. ``reference_albedo`` is the calibration sheet's albedo when it is known (1 in
the paper).
"""

from __future__ import annotations

import json
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr
from scipy.optimize import least_squares
from tqdm.auto import tqdm

from .. import model
from ..capture.readers import measurements
from ..errors import UserError
from ..model.emission import MonitorEmission
from ..capture.setup import Setup

BOUNDS = ([1e-3, 0.05, 0.05, -2.0], [1e3, 10.0, 10.0, 2.0])
"""Bounds of (c_E, s_x, s_y, m_y) in the fit (this project's; the paper gives none)."""


def _subset(n: int, count: int) -> np.ndarray:
    k = max(2, int(round(np.sqrt(count))))
    idx = np.unique(np.round(np.linspace(0, n - 1, k + 2)[1:-1]).astype(int))
    return idx


def _residual_of(q, theta, Z, mask, scale, pre: model.Precomputed, x0, d, aspect: float):
    """The calibration's residual vector (real and imaginary parts) for emission parameters ``q``."""
    we, K = model.geometry_terms(pre.pixels.p, x0, d, pre.frame, aspect, q)
    r = (model.spectrum(theta, pre._replace(pixels=pre.pixels._replace(we=we, K=K))) - Z) * mask / scale
    return jnp.concatenate([r.real.ravel(), r.imag.ravel()])


_residual = jax.jit(_residual_of, static_argnames=("aspect",))
_jacobian = jax.jit(jax.jacfwd(_residual_of), static_argnames=("aspect",))
"""Compiled once per pixel count and screen: every calibration of that size reuses them."""


def calibrate_monitor(ds: xr.Dataset, reference_albedo: float = 1.0, n_pixels: int = 400,
                      initial: MonitorEmission = MonitorEmission(), progress: bool = False) -> tuple[MonitorEmission, dict]:
    """Fit the monitor emission Gaussian to a white-paper capture store ``ds`` (App. A).

    Returns the emission and a report (relative RMS residual before and after, the pixels used,
    the residual and Jacobian evaluations)."""


    if not reference_albedo > 0:
        raise ValueError(f"reference_albedo must be > 0, got {reference_albedo}")
    m = measurements(ds)
    N = m.Z.shape[0]
    idx = _subset(N, n_pixels)
    Z = jnp.asarray(m.Z[np.ix_(idx, idx)].reshape(-1, *m.Z.shape[2:]))
    mask = jnp.asarray(m.mask[np.ix_(idx, idx)].reshape(Z.shape), jnp.float32)
    pts = m.points[np.ix_(idx, idx)].reshape(-1, 3)
    theta = jnp.asarray(np.tile(model.pack(np.full(3, reference_albedo), np.zeros(3), 0.1, 1.5, np.zeros(2)), (len(pts), 1)), jnp.float32)
    scale = float(np.abs(np.asarray(Z[:, 0])).mean())
    pre = model.precompute(m.setup, pts, initial, m.frequencies, dtype=jnp.float32)
    x0, d = (jnp.asarray(v, jnp.float32) for v in m.setup.foot(pts))
    aspect = m.setup.aspect

    args = (theta, Z, mask, jnp.float32(scale), pre, x0, d)
    residual = lambda q: _residual(q, *args, aspect=aspect)
    jacobian = lambda q: _jacobian(q, *args, aspect=aspect)
    bar = tqdm(desc="calibrate: least-squares evaluations", unit="eval", disable=not progress)

    def fun(q):
        bar.update(1)
        return np.asarray(residual(jnp.asarray(q, jnp.float32)), np.float64)

    def jac(q):
        return np.asarray(jacobian(jnp.asarray(q, jnp.float32)), np.float64)

    q0 = initial.as_array()
    r0 = fun(q0)
    sol = least_squares(fun, q0, jac=jac, method="trf", x_scale="jac", bounds=BOUNDS)
    bar.close()
    fitted = MonitorEmission(*(float(v) for v in sol.x))
    report = {"reference_albedo": reference_albedo, "pixels": int(len(pts)), "evaluations": int(sol.nfev), "jacobian_evaluations": int(sol.njev),
              "relative_rms_before": float(np.sqrt(np.mean(r0**2))), "relative_rms_after": float(np.sqrt(np.mean(sol.fun**2))),
              "emission": {"c_E": fitted.c_E, "s_x": fitted.s_x, "s_y": fitted.s_y, "m_y": fitted.m_y}}
    return fitted, report


def save_emission(emission: MonitorEmission, path, report: dict | None = None, setup: dict | None = None) -> Path:
    """Write the calibrated emission (and the calibration report) as JSON, with the ``setup`` of the
    white-paper capture it was fitted on (the screen it belongs to, :func:`check_screen`)."""
    path = Path(path)
    doc = {"kind": KIND, "emission": {"c_E": emission.c_E, "s_x": emission.s_x, "s_y": emission.s_y, "m_y": emission.m_y},
           "setup": setup, "report": report or {}}
    path.write_text(json.dumps(doc, indent=1))
    return path


KIND = "monitor_calibration"
"""The ``kind`` of a monitor calibration file."""


def _read(path) -> dict:
    path = Path(path)
    if not path.exists():
        raise UserError(f"no monitor calibration at {path} (run `paper-repro calibrate` on a white-paper capture)")
    try:
        doc = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise UserError(f"{path} is not a monitor calibration (not readable JSON: {exc})") from None
    if not isinstance(doc, dict) or doc.get("kind") != KIND:
        kind = doc.get("kind") if isinstance(doc, dict) else type(doc).__name__
        raise UserError(f"{path} is not a monitor calibration (kind {kind!r}, expected {KIND!r}); make one with `paper-repro calibrate`")
    return doc


def load_emission(path) -> MonitorEmission:
    """Read a monitor calibration written by :func:`save_emission`; clear errors for bad files."""
    try:
        e = _read(path)["emission"]
        return MonitorEmission(float(e["c_E"]), float(e["s_x"]), float(e["s_y"]), float(e["m_y"]))
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, UserError):
            raise
        raise UserError(f"{path} is not a monitor calibration: {exc}") from exc


SCREEN_TOLERANCE = 1e-3
"""Largest difference (world units) in the screen frame T, origin t and aspect under which a
calibration counts as made for a capture's screen."""


def check_screen(path, setup: dict) -> None:
    """Raise :class:`~paper_repro.errors.UserError` unless the monitor calibration at ``path`` was
    made on the screen of a capture with ``setup`` (same aspect, frame T and origin t: the emission
    is a property of the screen in its place, App. A)."""
    recorded = _read(path).get("setup")
    if not recorded:
        raise UserError(f"{path} does not record the screen it was calibrated on; calibrate again with `paper-repro calibrate` "
                        "(or pass --force-monitor to use it anyway)")
    a, b = Setup.from_dict(recorded), Setup.from_dict(setup)
    diff = max(abs(a.aspect - b.aspect), float(np.abs(a.T - b.T).max()), float(np.abs(a.t - b.t).max()))
    if diff > SCREEN_TOLERANCE:
        raise UserError(f"{path} was calibrated on another screen ({a.name!r}, aspect {a.aspect:.4g}) than the capture's "
                        f"({b.name!r}, aspect {b.aspect:.4g}); calibrate this screen, or pass --force-monitor to use it anyway")
