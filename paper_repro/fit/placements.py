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
(:func:`paper_repro.fit.reconstruct` with ``more``); :func:`paper_repro.capture.setup.turned_screen`
gives the simulator a second placement. The same monitor shows the patterns in every placement,
so one emission calibration (App. A) serves them all.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from jaxtyping import Float

from ..capture.readers import Measurements, setup_of
from ..errors import UserError
from ..model import blocks
from ..model.emission import MonitorEmission
from . import lm
from .config import FitConfig
from .stages import precomputed, stage_data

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


ROUND = 10
"""LM steps between two convergence checks of :func:`refine`."""


def refine(ms: list[Measurements], theta: Float[np.ndarray, "P 10"], iterations: int, emission: MonitorEmission, cfg: FitConfig,
           rows: int) -> Float[np.ndarray, "P 10"]:
    """Up to ``iterations`` Levenberg-Marquardt steps per pixel on the joint objective of the
    captures ``ms`` (the same N x N pixels, one per screen placement; module doc) from ``theta``
    (N*N, 10), in bands of ``rows`` rows and blocks of :data:`paper_repro.model.blocks.BLOCK` pixels.

    The steps run in rounds of :data:`ROUND`; a pixel whose cost fell by less than
    ``cfg.placement_tolerance`` of itself over a round has converged and takes no more (most of a
    capture converges well before the slowest pixels of a wide-lobe valley)."""
    N = ms[0].Z.shape[0]
    theta = np.asarray(theta, np.float32).reshape(N, N, -1)
    out = np.empty_like(theta)
    pri = lm.Priors.of(cfg.point_priors)
    for y0 in range(0, N, rows):
        ys = slice(y0, min(y0 + rows, N))
        parts = [Measurements(m.Z[ys], m.mask[ys], m.points[ys], m.frequencies, m.setup) for m in ms]
        pres = [precomputed(part, emission, cfg) for part in parts]
        datas = [stage_data(part, pre, cfg) for part, pre in zip(parts, pres)]
        band = theta[ys].reshape(-1, theta.shape[-1]).copy()
        cost = np.full(len(band), np.inf, np.float32)
        active = np.arange(len(band))
        for done in range(0, iterations, ROUND):
            steps = min(ROUND, iterations - done)
            band[active], new = _lm_blocks(band[active], active, datas, pres, pri, steps)
            going = cost[active] - new > cfg.placement_tolerance * new
            cost[active] = new
            active = active[going]
            if not len(active):
                break
        out[ys] = band.reshape(ys.stop - ys.start, N, -1)
    return out.reshape(N * N, -1)


def _lm_blocks(th, pixels, datas, pres, pri, iterations):
    """:func:`paper_repro.fit.lm.lm_pixels` on the pixels ``pixels`` of a band from ``th`` (one row
    each), block by block: (theta, cost)."""
    th_out, cost = np.empty_like(th), np.empty(len(th), np.float32)
    for i in range(0, len(th), blocks.BLOCK):
        n = min(blocks.BLOCK, len(th) - i)
        local = blocks.padded(np.arange(i, i + n))
        idx = pixels[local]
        sub_d = tuple(blocks.take(d, idx) for d in datas)
        sub_p = tuple(p._replace(pixels=blocks.take(p.pixels, idx)) for p in pres)
        t, c = lm.lm_pixels(th[local], sub_d, sub_p, pri, iterations)
        th_out[i : i + n], cost[i : i + n] = np.asarray(t)[:n], np.asarray(c)[:n]
    return th_out, cost
