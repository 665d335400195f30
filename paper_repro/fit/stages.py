r"""The stages of the reconstruction (paper Sec. 7.1, 7.2, App. E): the per-capture terms and data
of one stage, App. E's smoothness weights, one coupled stage, the upsampling between stages, the
per-pixel uncertainty and the maps of a solution.

Multi-resolution scheme (Sec. 7.1, footnote 1): the measurements are box-averaged to 32 x 32,
64 x 64 and 128 x 128 (:func:`paper_repro.capture.readers.downsample`) and fitted there with the
coupled priors (:func:`fit_coupled`), each stage started from the previous one upsampled by Sec.
7.2's scheme (:func:`upsample_theta`); then 512 x 512 independently per pixel
(:func:`paper_repro.fit.restarts.fit_pixels`) and the upsampling to the data resolution.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
from jaxtyping import Float

from .. import model
from ..capture.readers import Measurements
from ..errors import UserError
from ..model import blocks, fresnel
from ..model.emission import MonitorEmission
from . import lm, priors, uncertainty, upsample
from .config import FitConfig


def data_vectors(Z, mask) -> np.ndarray:
    """Real data vectors (..., F 3 2) for the upsampling: the spectra (..., F, 3) complex64 read as
    (real, imaginary) pairs, masked entries set to zero (one pass, no complex temporaries)."""
    pairs = np.asarray(Z, np.complex64).view(np.float32).reshape(Z.shape + (2,))
    return np.where(mask[..., None], pairs, np.float32(0)).reshape(Z.shape[:-2] + (-1,))


def precomputed(m: Measurements, emission: MonitorEmission, cfg: FitConfig) -> model.Precomputed:
    """Sec. 6's per-capture terms of ``m``'s pixels (:func:`paper_repro.model.precompute`) in
    float32, with ``cfg``'s lobe and Fresnel law."""
    return model.precompute(m.setup, m.points.reshape(-1, 3), emission, m.frequencies, dtype=jnp.float32, lobe=cfg.lobe, ior=cfg.ior,
                            metal=cfg.metal)


def stage_data(m: Measurements, pre: model.Precomputed, cfg: FitConfig) -> lm.Data:
    """The LM's data of one stage: ``m``'s spectra and validity per pixel, with ``cfg``'s data
    weight and the scale of a white diffuser's DC (:func:`paper_repro.fit.lm.white_dc`)."""
    return lm.make_data(m.Z.reshape(-1, *m.Z.shape[2:]), m.mask.reshape(-1, *m.mask.shape[2:]), cfg.data_weight, lm.white_dc(pre))


def smoothness(m: Measurements, pre: model.Precomputed, cfg: FitConfig) -> priors.Smoothness:
    """App. E's weights at one stage: the measured DC divided by a perfectly diffuse and a
    perfectly specular material's predicted DC."""
    w = m.Z.shape[0]
    j0 = int(np.flatnonzero((m.frequencies == 0).all(-1))[0])
    base = model.pack(np.zeros(3), np.zeros(3), cfg.initial.sigma0, cfg.initial.gamma0, np.zeros(2)).astype(np.float32)
    dif, spec = base.copy(), base.copy()
    dif[model.A_D], spec[model.A_S] = 1.0, 1.0
    dc_of = lambda th, px: model.spectrum(jnp.tile(th, (blocks.BLOCK, 1)), pre._replace(pixels=px), check=False)[:, j0, 0].real
    pred = lambda th: blocks.map_blocks(lambda px: dc_of(th, px), pre.pixels).reshape(w, w)
    dc = m.Z[:, :, j0].real
    wx, wy = priors.albedo_weights(dc, np.maximum(pred(dif), 1e-12), np.maximum(pred(spec), 1e-12), cfg.smoothness)
    return priors.stage_smoothness(wx, wy, w, cfg.smoothness)


def fit_coupled(m: Measurements, theta: Float[np.ndarray, "P 10"], iterations: int, emission: MonitorEmission, cfg: FitConfig):
    """One coupled stage (Sec. 7.1): theta (w*w, 10) -> (theta, cost)."""
    w = m.Z.shape[0]
    pre = precomputed(m, emission, cfg)
    th, cost = lm.lm_coupled(jnp.asarray(theta, jnp.float32), stage_data(m, pre, cfg), pre, lm.Priors.of(cfg.point_priors),
                             smoothness(m, pre, cfg), (w, w), iterations, cfg.cg_iterations)
    return np.asarray(th), float(cost)


def upsample_theta(lo: Measurements, theta_lo: Float[np.ndarray, "p 10"], hi: Measurements, cfg: FitConfig) -> Float[np.ndarray, "P 10"]:
    """Sec. 7.2: theta at ``hi``'s resolution from the solution at ``lo``'s, (W*W, 10)."""
    w, W = lo.Z.shape[0], hi.Z.shape[0]
    out = upsample.upsample(data_vectors(lo.Z, lo.mask), np.asarray(theta_lo).reshape(w, w, -1),
                            data_vectors(hi.Z, hi.mask), window=cfg.upsample_window)
    return lm.project(jnp.asarray(out).reshape(W * W, -1))


def pixel_uncertainty(m: Measurements | list, theta, emission: MonitorEmission, cfg: FitConfig, rows: int) -> dict:
    """:func:`paper_repro.fit.uncertainty.laplace` of the per-pixel stage's solution theta (N*N, 10)
    on the measurements ``m`` (N x N; or a list of them, one per screen placement,
    :mod:`paper_repro.fit.placements`), band by band of ``rows`` rows: the uncertainty maps (N*N, ...)."""
    ms = list(m) if isinstance(m, list) else [m]
    N = ms[0].Z.shape[0]
    parts = []
    pri = lm.Priors.of(cfg.point_priors)
    for y0 in range(0, N, rows):
        ys = slice(y0, min(y0 + rows, N))
        band = [Measurements(mk.Z[ys], mk.mask[ys], mk.points[ys], mk.frequencies, mk.setup) for mk in ms]
        pres = tuple(precomputed(part, emission, cfg) for part in band)
        datas = tuple(stage_data(part, pre, cfg) for part, pre in zip(band, pres))
        th = np.asarray(theta).reshape(N, N, -1)[ys].reshape(-1, theta.shape[-1])
        n = np.asarray(model.unpack(jnp.asarray(th))[4])
        cos_o = np.sum(n * ms[0].setup.view_direction(band[0].points.reshape(-1, 3)), -1)[:, None]
        factor = np.asarray(fresnel.cancel(np.ones((len(th), 3), np.float32), cos_o))
        parts.append(uncertainty.laplace(th, datas, pres, pri, factor))
    return {k: np.concatenate([p[k] for p in parts]) for k in uncertainty.MAPS}


VALID_FRACTION = 0.5
"""A pixel is marked invalid in the result (``valid`` False) when fewer than this fraction of its
measurements are unclipped: its maps are not supported by the data."""


def maps(theta: Float[np.ndarray, "P 10"], m: Measurements) -> dict:
    """Per-pixel maps from theta (N*N, 10): albedos, specular albedo with the capture's Fresnel
    factor cancelled (Sec. 5.2; cos = n . omega_o), glossiness, kurtosis, unit normal, and
    ``valid``: at least :data:`VALID_FRACTION` of the pixel's measurements unclipped."""
    N = m.Z.shape[0]
    a_d, a_obs, sigma, gamma, n = (np.asarray(v) for v in model.unpack(jnp.asarray(theta)))
    wo = m.setup.view_direction(m.points.reshape(-1, 3))
    a_s = np.asarray(fresnel.cancel(a_obs, np.sum(n * wo, -1)[:, None]))
    img = lambda a: a.reshape((N, N) + a.shape[1:]).astype(np.float32)
    return {"a_d": img(a_d), "a_s": img(a_s), "a_s_observed": img(a_obs), "sigma": img(sigma), "gamma": img(gamma), "normal": img(n),
            "theta": img(np.asarray(theta)), "valid": m.mask.mean((2, 3)) >= VALID_FRACTION}


def stage_plan(N: int, cfg: FitConfig) -> tuple[list, tuple]:
    """The coupled stages (width, iterations) that fit a capture of N x N pixels, and the
    per-pixel stage's (width, iterations): widths must divide N; the per-pixel stage runs at
    min(512, N) (Sec. 7.1). A capture too small for any coupled stage below that (N <= 32) gets
    the first stage's regularized solve at its own width, so that no fit starts per pixel from
    App. D's guess alone."""
    hi = min(cfg.high_res[0], N)
    if N % hi:
        raise UserError(f"the data resolution {N} is not a multiple of the per-pixel stage's {hi}: choose a per-pixel size that divides {N}")
    coupled = [(w, it) for w, it in cfg.stages if w < hi and hi % w == 0]
    if not coupled and cfg.stages:
        coupled = [(hi, cfg.stages[0][1])]
    return coupled, (hi, cfg.high_res[1])
