r"""Several screen placements, one camera: the per-pixel stage over more than one capture of a
sample (this project's extension of the capture of Sec. 4; the paper captures one placement).

With the screen in one place a wide, weak lobe and the diffuse term trade along a flat valley of
the cost: both are smooth over the part of the screen the pixel sees. A second placement of the
screen, the camera and the sample left where they are, shows each pixel another part of its lobe
(or only its tail) against the same diffuse term, and the trade has a minimum. The camera being
fixed, every capture sees the same pixels from the same direction: the unknowns
:math:`\theta` and the Fresnel factor of Sec. 5.2 are shared, and the objective of
:mod:`paper_repro.fit.lm` becomes

.. math::  C(\theta) = \sum_k \sum_{j,c} w_{kjc}\,|\hat f_0^{(k)}(\omega_j; p, \theta)_c - Z_{kjc}|^2
           + \sum_i \Big(\frac{\theta_i - \mu_i}{\nu_i}\Big)^2,

each placement k with its own geometry terms (Sec. 6) and data weights, App. E's point priors
once. :func:`refine` runs Levenberg-Marquardt on it from the one-placement fit
(:func:`paper_repro.fit.reconstruct` with ``more``), then the per-pixel stage's restarts where
the joint fit leaves data unexplained. A screen tilted towards or away from the sample's normal
also shows the lobes of normals whose mirror direction misses the screen in its first place
(steep near-mirror facets), which no fit of that one capture can see.
:func:`paper_repro.capture.setup.turned_screen` gives the simulator further placements, turned
about the normal or tilted. The same monitor shows the patterns in every placement, so one
emission calibration (App. A) serves them all.

The model's diffuse term (App. B) integrates :math:`n^\top\omega_i` over the whole screen, as a
linear function of the normal: it assumes the screen lies above the pixel's tangent plane. A
steep facet facing away from a placement of the screen sees part of it below that plane, where
the photos (the true :math:`(n^\top\omega_i)^+`) get nothing and the model subtracts light; no
unknowns fit such data (a fit started at the truth leaves it for an all-specular pixel). With
several placements there is other data of that pixel: :func:`facing` drops a capture's data at
the pixels that see more than ``FitConfig.horizon_fraction`` of its screen below their tangent
plane, as long as another capture of the pixel is kept.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import xarray as xr
from jaxtyping import Float

from .. import model
from ..capture.readers import Measurements, setup_of
from ..errors import UserError
from ..model.emission import MonitorEmission
from .config import FitConfig
from .restarts import PixelFits

CAMERA_TOLERANCE = 0.01
"""How far apart (relative to the camera's distance) two placements' calibrated camera positions
may lie: each capture's own geometry enters its model, so two geometric calibrations of one
camera (App. A) need not agree exactly."""


def check_placements(ds: xr.Dataset, more) -> None:
    """Raise :class:`~paper_repro.errors.UserError` unless every capture of ``more`` shows the
    sample of ``ds`` to the same camera on the same pixel grid, with the screen elsewhere."""
    first = setup_of(ds)
    for k, other in enumerate(more, 1):
        where = f"capture {k} of the other screen placements"
        if other.sizes["y"] != ds.sizes["y"] or other.sizes["x"] != ds.sizes["x"]:
            raise UserError(f"{where} has {other.sizes['y']} x {other.sizes['x']} pixels, the capture "
                            f"{ds.sizes['y']} x {ds.sizes['x']}: capture every placement on the same rectified grid")
        if not (np.allclose(other.x.values, ds.x.values) and np.allclose(other.y.values, ds.y.values)):
            raise UserError(f"{where} covers another part of the sample plane: rectify every placement to the same grid")
        s = setup_of(other)
        if np.linalg.norm(s.E - first.E) > CAMERA_TOLERANCE * np.linalg.norm(first.E):
            raise UserError(f"{where} has its camera at {np.round(s.E, 3).tolist()}, the capture at {np.round(first.E, 3).tolist()}: "
                            "only the screen may move between placements")
        if np.allclose(s.T, first.T) and np.allclose(s.t, first.t):
            raise UserError(f"{where} has the screen where the capture has it: move the screen between placements")
        if abs(s.aspect - first.aspect) > 1e-9 or abs(s.meters_per_unit - first.meters_per_unit) > 1e-9 * first.meters_per_unit:
            raise UserError(f"{where} was taken with another screen (aspect or size differ): use the same monitor in every placement")


HORIZON_NODES = (48, 27)
"""Screen points per axis (x, y) of :func:`below_horizon`'s count."""

HORIZON_CHUNK = 8192
"""Pixels per product of :func:`below_horizon` (memory bounded by this many x the screen points)."""


def below_horizon(m: Measurements, normals: Float[np.ndarray, "P 3"]) -> Float[np.ndarray, " P"]:
    r"""The fraction of the screen of capture ``m`` that lies below each pixel's tangent plane
    (:math:`(X(x) - p)^\top n < 0`, Eq. 2's :math:`X`), for unit ``normals`` (N*N, 3): counted on a
    grid of :data:`HORIZON_NODES` screen points (0 where the whole screen is above it).

    >>> from paper_repro.capture.setup import desktop
    >>> m = Measurements(None, None, np.zeros((1, 1, 3)), None, desktop())
    >>> float(below_horizon(m, np.array([[0.0, 0.0, 1.0]]))[0]), float(below_horizon(m, np.array([[0.0, 0.0, -1.0]]))[0])
    (0.0, 1.0)
    """
    st = m.setup
    u = np.linspace(-np.pi, np.pi, HORIZON_NODES[0])
    v = np.linspace(-np.pi / st.aspect, np.pi / st.aspect, HORIZON_NODES[1])
    x = np.stack(np.meshgrid(u, v), -1).reshape(-1, 2)
    n = np.asarray(normals, np.float64).reshape(-1, 3)
    p = np.asarray(m.points, np.float64).reshape(-1, 3)
    out = np.empty(len(n))
    for i in range(0, len(n), HORIZON_CHUNK):  # (T x + t - p) . n = x . (T^T n) + (t - p) . n
        ni = n[i : i + HORIZON_CHUNK]
        height = (ni @ st.T) @ x.T + np.sum((st.t - p[i : i + HORIZON_CHUNK]) * ni, -1)[:, None]
        out[i : i + HORIZON_CHUNK] = np.mean(height < 0, axis=-1)
    return out


def facing(ms: list[Measurements], theta: Float[np.ndarray, "P 10"], cfg: FitConfig) -> list[Measurements]:
    """The captures ``ms`` (one per screen placement) with each one's data masked at the pixels
    that see more than ``cfg.horizon_fraction`` of its screen below their tangent plane
    (:func:`below_horizon`, the normals of ``theta``; module doc), except where that would leave
    a pixel no capture; all kept with ``horizon_fraction`` None."""
    if cfg.horizon_fraction is None:
        return list(ms)
    n = np.asarray(model.unpack(jnp.asarray(theta))[4])
    drop = np.stack([below_horizon(m, n) > cfg.horizon_fraction for m in ms])
    drop[:, drop.all(0)] = False
    out = []
    for m, d in zip(ms, drop):
        mask = np.array(m.mask, copy=True)
        mask.reshape((-1,) + mask.shape[2:])[d] = False
        out.append(Measurements(m.Z, mask, m.points, m.frequencies, m.setup))
    return out


ROUND = 10
"""LM steps between two convergence checks of :func:`refine`."""


def refine(ms: list[Measurements], theta: Float[np.ndarray, "P 10"], iterations: int, emission: MonitorEmission, cfg: FitConfig,
           rows: int) -> Float[np.ndarray, "P 10"]:
    """Up to ``iterations`` Levenberg-Marquardt steps per pixel on the joint objective of the
    captures ``ms`` (the same N x N pixels, one per screen placement; module doc) from ``theta``
    (N*N, 10), in bands of ``rows`` rows and blocks of :data:`paper_repro.model.blocks.BLOCK` pixels;
    then the per-pixel stage's restarts on the joint objective. ``ms`` as :func:`facing` returns
    them for ``theta``.

    The steps run in rounds of :data:`ROUND`; a pixel whose cost fell by less than
    ``cfg.placement_tolerance`` of itself over a round has converged and takes no more (most of a
    capture converges well before the slowest pixels of a wide-lobe valley). Unless
    ``cfg.refit_fraction`` is None, the pixels then leaving more than ``refit_fraction`` of their
    data unexplained, or costing more than ``refit_cost`` times the median pixel, restart from the
    normal searches and the lobe search (:meth:`~paper_repro.fit.restarts.PixelFits.restarts`),
    and with ``neighbour_restarts`` those still flagged from their neighbours' joint fits, each
    followed by :data:`ROUND` LM steps and kept only where it lowers the joint cost: a lobe that
    only another placement shows (a near-mirror pixel whose mirror direction misses the screen
    in its first place) is far from the one-placement fit, and the local steps find no way there."""
    N = ms[0].Z.shape[0]
    theta = np.asarray(theta, np.float32).reshape(N, N, -1)
    out = np.empty_like(theta)
    for y0 in range(0, N, rows):
        ys = slice(y0, min(y0 + rows, N))
        parts = [Measurements(m.Z[ys], m.mask[ys], m.points[ys], m.frequencies, m.setup) for m in ms]
        s = PixelFits(parts, theta[ys].reshape(-1, theta.shape[-1]), ROUND, emission, cfg)
        active = np.arange(len(s.start))
        for done in range(0, iterations, ROUND):
            s.iterations = min(ROUND, iterations - done)
            before = s.cost[active].copy()
            s.run(active, s.lm_steps)
            active = active[before - s.cost[active] > cfg.placement_tolerance * s.cost[active]]
            if not len(active):
                break
        if cfg.refit_fraction is not None:
            s.iterations = ROUND
            s.run(np.flatnonzero(s.unexplained(cfg)), s.restarts)
            if cfg.neighbour_restarts:
                s.run(np.flatnonzero(s.unexplained(cfg)), s.neighbour_restart)
        out[ys] = s.th.reshape(ys.stop - ys.start, N, -1)
    return out.reshape(N * N, -1)
