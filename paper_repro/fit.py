r"""The reconstruction: capture store -> SVBRDF maps (paper Sec. 7, 7.1, 7.2, App. D, E).

Multi-resolution scheme (Sec. 7.1, footnote 1): the measurements are box-averaged to 32 x 32,
64 x 64 and 128 x 128 (the spectra are linear in the photos, so a block mean is what a
lower-resolution camera would measure) and fitted there with the coupled priors (12, 3 and 3
Levenberg-Marquardt iterations, relaxed by 32/w), each stage started from the previous one
upsampled by Sec. 7.2's scheme; then 512 x 512 (4 iterations) independently per pixel, and the
upsampling to the full data resolution. Saturated measurements (any of the photos that make a
frequency's measurement at its clipping level) are masked, not fitted.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import re
import shutil
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from . import blocks, fresnel, lm, model, priors, store, uncertainty, upsample
from .emission import MonitorEmission
from .errors import UserError
from .initial import InitialGuess, initial_theta
from .setup import Setup


FLAT_RESTART_DISTANCE = 0.125
"""``FitConfig.flat_restarts`` searches around the flat normal only where the start normal is
farther than this from it (in x or y): half the radius of :func:`paper_repro.lm.search_normals`'
grid, within which the search around the start already covers the flat normal's neighbourhood."""

NEIGHBOURS = tuple((dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dy or dx)
"""Offsets of the 8 neighbours whose fits ``FitConfig.neighbour_restarts`` tries as starts."""

FIT_MODULES = ("fit", "lm", "model", "priors", "upsample", "initial", "blocks", "fresnel", "gaussians", "diffuse", "specular",
               "patterns", "emission", "setup", "store", "_checks", "results", "errors", "uncertainty", "microfacet")
"""The modules of ``paper_repro`` that a fit runs: every one that importing this module imports,
and :mod:`paper_repro.results`, which writes its store."""


def code_fingerprint() -> str:
    """The first 16 hex digits of the SHA-256 of :data:`FIT_MODULES`' source, as it was when this
    module was imported (the code that runs, even if the files change meanwhile): result stores
    and the resumable work directory record it, so that
    :meth:`paper_repro.pipeline.Workspace.result` refits a sample once the fitting code has
    changed (its settings alone would not tell)."""
    return _FINGERPRINT


_FINGERPRINT = hashlib.sha256(b"".join((Path(__file__).parent / f"{name}.py").read_bytes() for name in FIT_MODULES)).hexdigest()[:16]


@dataclass(frozen=True)
class FitConfig:
    """Settings of the reconstruction. The stages, priors, initial guess and upsampling are the
    paper's (Sec. 7.1 footnote 1, App. D, E, Sec. 7.2); the specular lobe and the per-pixel stage's
    restarts are this project's (:meth:`paper` gives the paper's method as published)."""

    stages: tuple = ((32, 12), (64, 3), (128, 3))  # (width, LM iterations), coupled priors
    high_res: tuple = (512, 4)  # independent per pixel
    data_weight: float = lm.DATA_WEIGHT
    point_priors: priors.PointPriors = field(default_factory=priors.PointPriors)
    smoothness: priors.SmoothnessPriors = field(default_factory=priors.SmoothnessPriors)
    initial: InitialGuess = field(default_factory=InitialGuess)
    upsample_window: int = 5  # Sec. 7.2
    cg_iterations: int = 60
    # pixels per band of the per-pixel stage (one dask task, saved for resuming): the restarts of
    # a band's flagged pixels run in padded blocks, so bigger bands waste less on padding (1024:
    # 4 bands of 128 rows took the stage 5-20 s less than 16 of 32, figures/README.md Sec. 8.1)
    chunk: int = 65536
    saturation: float | None = None  # photo values at or above this count as clipped (None: the store's own ``clipped`` mask)
    refit_fraction: float | None = 0.02  # per-pixel stage: restarts where more of the data is unexplained
    lobe_fraction: float | None = 0.002  # per-pixel stage: search the lobe's shape where more of the data is unexplained
    refit_cost: float | None = 30.0  # per-pixel stage: also restart where the cost exceeds this times the median pixel's
    flat_restarts: bool = True  # per-pixel stage: normal searches around the flat normal for the still flagged (starts far from it)
    refit_albedo: float = 1.0  # per-pixel stage: search the lobe where a_d or a_s exceeds a perfect white diffuser's
    neighbour_restarts: bool = True  # per-pixel stage: the still flagged start from their neighbours' fits too
    neighbour_fraction: float | None = 0.0005  # ... and so do those that leave more of the data unexplained
    neighbour_passes: int = 2  # rounds of neighbour restarts (the second starts from the first's fits)
    uncertainty: bool = True  # per-pixel uncertainty maps (paper_repro.uncertainty) in the result
    # the specular lobe the model predicts (paper_repro.model.SPECULAR_LOBES): "microfacet" (this
    # project's: the Beckmann microfacet lobe to second order on the screen) or "app_c" (the paper's)
    lobe: str = "microfacet"

    def __post_init__(self):
        model.lobe_strength(self.lobe)  # ValueError for an unknown lobe

    @classmethod
    def paper(cls, **changes) -> "FitConfig":
        """The paper's method as published (Sec. 7, App. C-E): App. C's specular lobe and the
        per-pixel stage's basic restarts only (the cost-, lobe-, flat-normal- and neighbour-based ones
        off); ``changes`` override fields."""
        base = dict(lobe="app_c", lobe_fraction=None, refit_cost=None, flat_restarts=False, refit_albedo=float("inf"),
                    neighbour_restarts=False, neighbour_fraction=None)
        return cls(**{**base, **changes})

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


class Measurements(NamedTuple):
    """A capture prepared for fitting: spectra ``Z`` (N, N, F, 3) complex at ``frequencies``
    (F, 2, the capture set without the held-out ones), validity ``mask`` (N, N, F, 3),
    sample points (N, N, 3) and the geometry."""

    Z: np.ndarray
    mask: np.ndarray
    points: np.ndarray
    frequencies: np.ndarray
    setup: Setup


def setup_of(ds: xr.Dataset) -> Setup:
    """The capture geometry of a store."""
    return Setup.from_dict(ds.attrs["setup"])


def sample_points(ds: xr.Dataset) -> np.ndarray:
    """World positions (N, N, 3) of a store's pixel centres on the sample plane."""
    from .setup import SampleGrid

    N = ds.sizes["y"]
    size = float(ds.attrs.get("sample_size_units", abs(float(ds.x[-1] - ds.x[0])) * N / max(N - 1, 1)))
    return SampleGrid(size, N).points()


def saturation_mask(ds: xr.Dataset, freq_index, threshold: float | None, band: int = 64) -> np.ndarray:
    """Validity (N, N, F, 3) of the measurements at the frequencies ``freq_index``: False where
    any photo combined into it (four phases; window and black for the DC) is clipped. Read from
    the store's ``clipped`` where it was made at this ``threshold`` (any, for None: the clip
    level of the photos' data type, chosen at import), else from the photos (at
    :data:`paper_repro.store.CLIP_LEVEL` for None)."""
    if "clipped" in ds and (threshold is None or ds.clipped.attrs.get("threshold") == threshold):
        return ~np.ascontiguousarray(ds.clipped.isel(frequency=list(freq_index)).values.transpose(1, 2, 0, 3))
    threshold = store.CLIP_LEVEL if threshold is None else threshold
    groups = store.photo_groups(ds, freq_index)
    N = ds.sizes["y"]
    mask = np.empty((N, N, len(freq_index), 3), bool)
    for y0 in range(0, N, band):
        mask[y0 : y0 + band] = ~store.clipped_measurements(ds.photos[:, y0 : y0 + band].values, groups, threshold).transpose(1, 2, 0, 3)
    return mask


def measurements(ds: xr.Dataset, cfg: FitConfig = FitConfig()) -> Measurements:
    """Spectra, saturation mask and geometry of a capture store (held-out frequencies left out)."""
    use = np.flatnonzero(ds.held_out.values == 0)
    freqs = np.stack([ds.freq_x.values[use], ds.freq_y.values[use]], -1)
    sp = np.ascontiguousarray(ds.spectrum.isel(frequency=use).values, dtype=np.float32)  # (F, N, N, 3, 2)
    Z = np.ascontiguousarray(sp.view(np.complex64)[..., 0].transpose(1, 2, 0, 3))  # (real, imag) pairs read as complex
    return Measurements(Z, saturation_mask(ds, use, cfg.saturation), sample_points(ds), freqs, setup_of(ds))


def downsample(m: Measurements, width: int) -> Measurements:
    """Block means over valid measurements (a block's value is invalid if under half of it is valid)."""
    N = m.Z.shape[0]
    if width == N:
        return m
    if N % width:
        raise ValueError(f"the data resolution {N} is not a multiple of the stage width {width}")
    f = N // width
    tiles = lambda a: a.reshape(width, f, width, f, *a.shape[2:])
    w = tiles(m.mask.astype(np.float32))
    n = w.sum((1, 3))
    Z = (tiles(m.Z) * w).sum((1, 3)) / np.maximum(n, 1)
    return Measurements(Z.astype(np.complex64), n >= 0.5 * f * f, tiles(m.points).mean((1, 3)), m.frequencies, m.setup)


def data_vectors(Z, mask) -> np.ndarray:
    """Real data vectors (..., F 3 2) for the upsampling: the spectra (..., F, 3) complex64 read as
    (real, imaginary) pairs, masked entries set to zero (one pass, no complex temporaries)."""
    pairs = np.asarray(Z, np.complex64).view(np.float32).reshape(Z.shape + (2,))
    return np.where(mask[..., None], pairs, np.float32(0)).reshape(Z.shape[:-2] + (-1,))


def _pre(m: Measurements, emission: MonitorEmission, cfg: FitConfig) -> model.Precomputed:
    return model.precompute(m.setup, m.points.reshape(-1, 3), emission, m.frequencies, dtype=jnp.float32, lobe=cfg.lobe)


def _data(m: Measurements, pre: model.Precomputed, cfg: FitConfig) -> lm.Data:
    return lm.make_data(m.Z.reshape(-1, *m.Z.shape[2:]), m.mask.reshape(-1, *m.mask.shape[2:]), cfg.data_weight, lm.white_dc(pre))


def smoothness(m: Measurements, pre: model.Precomputed, cfg: FitConfig) -> priors.Smoothness:
    """App. E's weights at one stage: the measured DC divided by a perfectly diffuse and a
    perfectly specular material's predicted DC."""
    w = m.Z.shape[0]
    j0 = int(np.flatnonzero((m.frequencies == 0).all(-1))[0])
    base = model.pack(np.zeros(3), np.zeros(3), cfg.initial.sigma0, cfg.initial.gamma0, np.zeros(2)).astype(np.float32)
    dif, spec = base.copy(), base.copy()
    dif[model.A_D], spec[model.A_S] = 1.0, 1.0
    dc_of = lambda th, px: model._spectrum(jnp.tile(th, (blocks.BLOCK, 1)), pre._replace(pixels=px))[:, j0, 0].real
    pred = lambda th: blocks.map_blocks(lambda px: dc_of(th, px), pre.pixels).reshape(w, w)
    dc = m.Z[:, :, j0].real
    wx, wy = priors.albedo_weights(dc, np.maximum(pred(dif), 1e-12), np.maximum(pred(spec), 1e-12), cfg.smoothness)
    return priors.stage_smoothness(wx, wy, w, cfg.smoothness)


def fit_coupled(m: Measurements, theta, iterations: int, emission: MonitorEmission, cfg: FitConfig):
    """One coupled stage (Sec. 7.1): theta (w*w, 10) -> (theta, cost)."""
    w = m.Z.shape[0]
    pre = _pre(m, emission, cfg)
    th, cost = lm.lm_coupled(jnp.asarray(theta, jnp.float32), _data(m, pre, cfg), pre, lm.Priors.of(cfg.point_priors),
                             smoothness(m, pre, cfg), (w, w), iterations, cfg.cg_iterations)
    return np.asarray(th), float(cost)


def fit_pixels(m: Measurements, theta, iterations: int, emission: MonitorEmission, cfg: FitConfig, rows=None):
    """The independent per-pixel stage on the rows ``rows`` (a slice; all by default):
    theta (rows*w, 10) -> theta.

    Pixels that the LM leaves with more than ``cfg.refit_fraction`` = 2 % of their data
    unexplained, or with a cost above ``cfg.refit_cost`` = 30 times the median pixel's (a
    near-mirror pixel explained by a wide lobe leaves only 1-2 % of its strong signal
    unexplained, at thousands of times the truth's cost), get restarts (those flagged by their
    cost alone get the LM iterations once more first, all that a third of them need at 256): a
    normal search (:func:`paper_repro.lm.search_normals`) around the starting normal, the same
    refined for a near-mirror lobe (:func:`paper_repro.lm.refine_normals`) and a search of the
    lobe's shape (:func:`paper_repro.lm.search_lobe`), each followed by the LM iterations; the
    best of the three replaces the pixel's fit if it ends lower. With ``cfg.flat_restarts``, those still
    flagged whose start normal is farther than :data:`FLAT_RESTART_DISTANCE` from flat get the
    two normal searches once more around the flat normal (the sample is near-planar, Sec. 1: where the coupled stages ended a near-mirror
    pixel's normal far off, the truth lies outside the grid around the start). Pixels with a
    diffuse or specular albedo above ``cfg.refit_albedo`` = 1 in some channel (brighter than a perfect
    white diffuser in the calibration's units, App. A; a lobe reflecting more than the light it
    receives) get the lobe search and the LM iterations:
    there a glossy lobe's tail has been traded for diffuse, at hundreds of times the truth's
    cost yet under 2 % of the data unexplained. So do the other pixels that leave more than
    ``cfg.lobe_fraction`` = 0.2 % unexplained: TILE's grout, a weak wide lobe (a_s 0.05, sigma
    0.25) traded for diffuse (a_d 0.85, sigma 0.09), leaves 0.2-0.5 % at a fraction of the median
    pixel's cost (there the full restarts gain little more and cost more). The restarted and the
    bright ones then get the LM iterations once more, and the bright ones the lobe search once
    more (the LM can walk a pixel into the trade). Those flagged by their unexplained data that
    end still flagged with a_s at its bound (3, :data:`paper_repro.lm.MAX_ALBEDO`) get the other
    order from the first LM round's fit (the LM iterations, the restarts, the LM iterations),
    kept where it ends lower: either order can walk a near-mirror lobe there (BLUEBOOK 128: two
    pixels each way; at the grazing view one such pixel takes the image's PSNR to 8 dB).
    With ``cfg.neighbour_restarts``, those still flagged then start from their 8 neighbours' fits
    (lobe and normal, :data:`NEIGHBOURS`, within the band; :func:`paper_repro.lm.search_candidates`)
    and get the LM iterations, kept where they end lower: a normal that the coupled stages
    smoothed away and that lies outside the restarts' grids (ECO's letter walls, off by 0.47 in
    n_x) is often found by a neighbour's restarts (ECO 256: capture-view relit PSNR 41.9 -> 47.0 dB).
    So do those that leave more than ``cfg.neighbour_fraction`` = 0.05 % of their data unexplained
    (a lobe traded for diffuse, as TILE's grout, that a neighbour has untangled: TILE 256 a_d median
    error 5.3 -> 4.9 %), in ``cfg.neighbour_passes`` = 2 rounds, the second from the first's fits.
    ``lobe_fraction = None``, ``refit_cost = None``, ``flat_restarts = False`` and
    ``neighbour_restarts = False`` give the basic, faster restarts
    (accuracy and price of each: ``figures/README.md``)."""
    rows = slice(0, m.Z.shape[0]) if rows is None else rows
    part = Measurements(m.Z[rows], m.mask[rows], m.points[rows], m.frequencies, m.setup)
    pre = _pre(part, emission, cfg)
    data, pri = _data(part, pre, cfg), lm.Priors.of(cfg.point_priors)
    start = np.asarray(theta, np.float32)
    th, cost, frac = start.copy(), np.full(len(start), np.inf, np.float32), np.full(len(start), np.inf, np.float32)

    def in_blocks(todo, step):
        """``step(idx, sub_data, sub_pre) -> (theta, cost)`` on the pixels ``todo`` in blocks of
        :data:`paper_repro.blocks.BLOCK` (the last padded); keeps what lowers a pixel's cost."""
        for i in range(0, len(todo), blocks.BLOCK):
            part_idx = todo[i : i + blocks.BLOCK]
            n = len(part_idx)
            idx = blocks.padded(part_idx)
            sub_data, sub_pre = blocks.take(data, idx), pre._replace(pixels=blocks.take(pre.pixels, idx))
            t, c = step(idx, sub_data, sub_pre)
            f = np.asarray(lm.data_fraction(t, sub_data, sub_pre))[:n]
            t, c = np.asarray(t)[:n], np.asarray(c)[:n]
            keep = c < cost[part_idx]
            th[part_idx[keep]], cost[part_idx[keep]], frac[part_idx[keep]] = t[keep], c[keep], f[keep]

    def tried(idx, state, *steps):
        """Runs ``steps`` on the pixels ``idx`` from ``state`` (theta, cost, fraction) instead of
        their fit; keeps what ends lower than that fit."""
        fitted = th[idx], cost[idx], frac[idx]
        th[idx], cost[idx], frac[idx] = state
        for step in steps:
            in_blocks(idx, step)
        worse = cost[idx] >= fitted[1]
        th[idx[worse]], cost[idx[worse]], frac[idx[worse]] = (a[worse] for a in fitted)

    def best_run(starts, sub_data, sub_pre):
        runs = [lm.lm_pixels(c, sub_data, sub_pre, pri, iterations) for c in starts]
        return lm.lowest(jnp.stack([t for t, _ in runs]), jnp.stack([c for _, c in runs]))

    def normal_searches(t0, centre, sub_data, sub_pre):  # the wide-lobe grid around centre, and its near-mirror refinement
        wide = lm.search_normals(t0, sub_data, sub_pre, pri, centre=centre)
        return wide, lm.refine_normals(wide, sub_data, sub_pre, pri)

    def restarts(idx, sub_data, sub_pre):
        t0 = jnp.asarray(th[idx])
        starts = (*normal_searches(t0, start[idx, 8:10], sub_data, sub_pre), lm.search_lobe(t0, sub_data, sub_pre, pri))
        return best_run(starts, sub_data, sub_pre)

    def flat_restarts(idx, sub_data, sub_pre):
        flat = np.zeros((len(idx), 2), np.float32)
        return best_run(normal_searches(jnp.asarray(th[idx]), flat, sub_data, sub_pre), sub_data, sub_pre)

    def lobe_restart(idx, sub_data, sub_pre):
        return lm.lm_pixels(lm.search_lobe(jnp.asarray(th[idx]), sub_data, sub_pre, pri), sub_data, sub_pre, pri, iterations)

    h, w = part.Z.shape[:2]

    def neighbour_restart(idx, sub_data, sub_pre):  # the 8 neighbours' lobes and normals (within the band)
        y, x = np.divmod(idx, w)
        q = np.stack([th[np.clip(y + dy, 0, h - 1) * w + np.clip(x + dx, 0, w - 1), 6:10] for dy, dx in NEIGHBOURS])
        t0 = lm.search_candidates(jnp.asarray(th[idx]), jnp.asarray(q), sub_data, sub_pre, pri)
        return lm.lm_pixels(t0, sub_data, sub_pre, pri, iterations)

    lm_steps = lambda idx, d, p: lm.lm_pixels(jnp.asarray(th[idx]), d, p, pri, iterations)
    in_blocks(np.arange(len(start)), lm_steps)
    if cfg.refit_fraction is not None:
        limit = np.inf if cfg.refit_cost is None else cfg.refit_cost
        costly = lambda: cost > limit * np.median(cost)
        unexplained = lambda: (frac > cfg.refit_fraction) | costly()
        bright = lambda: np.maximum(th[:, model.A_D].max(-1), th[:, model.A_S].max(-1)) > cfg.refit_albedo
        in_blocks(np.flatnonzero(costly() & (frac <= cfg.refit_fraction)), lm_steps)
        more = np.flatnonzero(frac > cfg.refit_fraction)  # these restart from the first round's fit
        first = th[more], cost[more], frac[more]
        in_blocks(np.flatnonzero(unexplained()), restarts)
        if cfg.flat_restarts:  # where the start grid does not already hold the flat normal's neighbourhood
            far = np.abs(start[:, 8:10]).max(-1) > FLAT_RESTART_DISTANCE
            in_blocks(np.flatnonzero(unexplained() & far), flat_restarts)
        above = lambda fraction: np.zeros(len(th), bool) if fraction is None else frac > fraction  # None: no pixel
        in_blocks(np.flatnonzero((bright() | above(cfg.lobe_fraction)) & ~unexplained()), lobe_restart)
        in_blocks(np.flatnonzero(unexplained() | bright()), lm_steps)  # the LM goes on
        in_blocks(np.flatnonzero(bright()), lobe_restart)
        # where that leaves them unexplained with a_s at its bound, the other order from the first
        # round's fit: more LM, then the restarts (either order can end a lobe there, a basin the
        # restarts, which keep the lobe's shape, do not leave: BLUEBOOK 128, two pixels each way)
        again = (unexplained() & (th[:, model.A_S].max(-1) >= 0.99 * lm.MAX_ALBEDO[1]))[more]
        tried(more[again], [a[again] for a in first], lm_steps, restarts, lm_steps)
        if cfg.neighbour_restarts:
            for _ in range(cfg.neighbour_passes):
                in_blocks(np.flatnonzero(unexplained() | above(cfg.neighbour_fraction)), neighbour_restart)
    return th


def upsample_theta(lo: Measurements, theta_lo, hi: Measurements, cfg: FitConfig) -> np.ndarray:
    """Sec. 7.2: theta at ``hi``'s resolution from the solution at ``lo``'s, (W*W, 10)."""
    w, W = lo.Z.shape[0], hi.Z.shape[0]
    out = upsample.upsample(data_vectors(lo.Z, lo.mask), np.asarray(theta_lo).reshape(w, w, -1),
                            data_vectors(hi.Z, hi.mask), window=cfg.upsample_window)
    return lm.project(jnp.asarray(out).reshape(W * W, -1))


def pixel_uncertainty(m: Measurements, theta, emission: MonitorEmission, cfg: FitConfig, rows: int) -> dict:
    """:func:`paper_repro.uncertainty.laplace` of the per-pixel stage's solution theta (N*N, 10)
    on the measurements ``m`` (N x N), band by band of ``rows`` rows: the uncertainty maps (N*N, ...)."""
    N = m.Z.shape[0]
    parts = []
    pri = lm.Priors.of(cfg.point_priors)
    for y0 in range(0, N, rows):
        ys = slice(y0, min(y0 + rows, N))
        part = Measurements(m.Z[ys], m.mask[ys], m.points[ys], m.frequencies, m.setup)
        pre = _pre(part, emission, cfg)
        th = np.asarray(theta).reshape(N, N, -1)[ys].reshape(-1, theta.shape[-1])
        n = np.asarray(model.unpack(jnp.asarray(th))[4])
        cos_o = np.sum(n * m.setup.view_direction(part.points.reshape(-1, 3)), -1)[:, None]
        factor = np.asarray(fresnel.cancel(np.ones((len(th), 3), np.float32), cos_o))
        parts.append(uncertainty.laplace(th, _data(part, pre, cfg), pre, pri, factor))
    return {k: np.concatenate([p[k] for p in parts]) for k in uncertainty.MAPS}


VALID_FRACTION = 0.5
"""A pixel is marked invalid in the result (``valid`` False) when fewer than this fraction of its
measurements are unclipped: its maps are not supported by the data."""


def maps(theta, m: Measurements) -> dict:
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


def capture_digest(m: Measurements) -> str:
    """SHA-256 (16 hex digits) of what a fit reads from a capture: spectra, validity mask, sample
    points and geometry. Keys the resumable work directory, so that bands saved by a fit of
    another capture are never reused (whatever its name or size)."""
    h = hashlib.sha256()
    for a in (m.Z, m.mask, m.points, m.frequencies):
        h.update(str((a.dtype, a.shape)).encode())
        h.update(np.ascontiguousarray(a).data)
    h.update(json.dumps(m.setup.as_dict(), sort_keys=True).encode())
    return h.hexdigest()[:16]


def _config_key(cfg: FitConfig, emission: MonitorEmission, m: Measurements) -> str:
    text = json.dumps({"cfg": cfg.as_dict(), "code": code_fingerprint(), "emission": dataclasses.asdict(emission), "capture": capture_digest(m)},
                      sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


WORK_FILES = re.compile(r"key|lock|coupled(\.tmp)?\.npy|rows_\d{5}(\.tmp)?\.npy")
"""The files a fit's work directory holds: only a directory of these is the fit's to clear."""


class WorkDir:
    """The resumable work directory of a fit (``RESULT.partial``): its ``key`` (settings, code,
    emission and :func:`capture_digest`), the coupled stages' solution, one file per finished band
    of the per-pixel stage, and ``lock``, the process id of the fit writing it."""

    def __init__(self, path: Path, key: str):
        self.path, self.key = Path(path), key

    def open(self) -> None:
        """Take the lock, and clear what a fit with another key left (refusing a directory that is
        not a fit's work directory)."""
        p = self.path
        if p.exists() and (not p.is_dir() or any(not WORK_FILES.fullmatch(f.name) for f in p.iterdir())):
            raise store.StoreError(f"{p} is not a fit's work directory (it holds other files); move it away or choose another --out")
        p.mkdir(parents=True, exist_ok=True)
        self._lock()
        if (p / "key").exists() and (p / "key").read_text() != self.key:
            for f in p.iterdir():  # left by a fit of another capture or with other settings: start again
                if f.name != "lock":
                    f.unlink()
        (p / "key").write_text(self.key)

    def _lock(self) -> None:
        lock = self.path / "lock"
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            try:
                pid = int(lock.read_text() or 0)
            except (OSError, ValueError):
                pid = 0
            if pid and pid != os.getpid() and store.pid_alive(pid):
                raise store.StoreError(f"another fit (process {pid}) is writing {self.path.name.removesuffix('.partial')}; "
                                       "wait for it to finish or stop it") from None
            lock.unlink(missing_ok=True)  # its fit has ended
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        with os.fdopen(fd, "w") as f:
            f.write(str(os.getpid()))

    def release(self) -> None:
        (self.path / "lock").unlink(missing_ok=True)

    def remove(self) -> None:
        shutil.rmtree(self.path, ignore_errors=True)

    def load(self, name: str, shape) -> np.ndarray | None:
        """A saved array of ``shape``, or None when absent; a damaged file (a fit killed while
        writing it, a disk error) is reported, removed and recomputed."""
        f = self.path / name
        if not f.exists():
            return None
        try:
            a = np.load(f)
            if a.shape != tuple(shape):
                raise ValueError(f"shape {a.shape}, expected {tuple(shape)}")
        except (OSError, ValueError, EOFError) as exc:
            warnings.warn(f"{f} is damaged ({exc}); computing it again", stacklevel=2)
            f.unlink(missing_ok=True)
            return None
        return a

    def save(self, name: str, a) -> None:
        tmp = self.path / name.replace(".npy", ".tmp.npy")
        np.save(tmp, a)
        tmp.rename(self.path / name)


def reconstruct(ds: xr.Dataset, emission: MonitorEmission, cfg: FitConfig = FitConfig(), out=None, overwrite: bool = False,
                progress: bool = True, client=None, work_dir=None) -> xr.Dataset:
    """Fit a capture store ``ds`` (Sec. 7): the coupled multi-resolution stages, the per-pixel
    stage and the upsampling to the data resolution. Returns the result Dataset (and writes it
    atomically to ``out`` if given; an existing ``out`` is replaced only with ``overwrite`` and only
    if it is a result store).

    The per-pixel stage maps over bands of rows with dask (threads, or the dask.distributed
    ``client`` if given). Each finished band is saved in ``work_dir`` (default: ``out`` + ``.partial``,
    :class:`WorkDir`), with the coupled stages' solution: an interrupted fit of the same capture
    with the same settings resumes from there. The directory is removed once the result is
    written, or when the fit fails (it is kept when interrupted)."""
    out = None if out is None else Path(out)
    if out is not None and (out.exists() or out.is_symlink()):
        if not overwrite:
            raise store.StoreError(f"{out} exists; pass overwrite=True (--overwrite) to replace it")
        store.check_replaceable(out, "result")
    full = measurements(ds, cfg)
    work_path = Path(work_dir) if work_dir is not None else (None if out is None else out.with_name(out.name + ".partial"))
    work = None if work_path is None else WorkDir(work_path, _config_key(cfg, emission, full))
    if work is None:
        return _reconstruct(ds, full, emission, cfg, out, overwrite, progress, client, work)
    work.open()
    try:
        return _reconstruct(ds, full, emission, cfg, out, overwrite, progress, client, work)
    finally:  # kept for resuming when interrupted (and always when the caller named it)
        if work_dir is None and not isinstance(sys.exc_info()[1], KeyboardInterrupt):
            work.remove()
        else:
            work.release()


def _reconstruct(ds, full: Measurements, emission, cfg: FitConfig, out, overwrite, progress, client, work: WorkDir | None) -> xr.Dataset:
    import dask
    from tqdm.auto import tqdm

    from . import results

    timings = {}
    t0 = time.perf_counter()
    N = full.Z.shape[0]
    coupled, (hi, hi_iters) = stage_plan(N, cfg)
    timings["load"] = time.perf_counter() - t0
    bar = tqdm(total=len(coupled) + 2, desc="fit", unit="stage", disable=not progress)
    m_hi = downsample(full, hi)
    theta_hi = None if work is None else work.load("coupled.npy", (hi * hi, model.N_UNKNOWNS))
    if theta_hi is not None:
        bar.update(len(coupled))
    else:
        prev, theta = None, None
        for w, iters in coupled:
            t = time.perf_counter()
            bar.set_description(f"fit: {w}x{w} coupled, {iters} iterations")
            m_w = downsample(full, w)
            if prev is None:
                theta = initial_theta(m_w.Z.reshape(w * w, *m_w.Z.shape[2:]), _pre(m_w, emission, cfg), cfg.initial)
            else:
                theta = upsample_theta(prev, theta, m_w, cfg)
            theta, _ = fit_coupled(m_w, theta, iters, emission, cfg)
            prev = m_w
            timings[f"coupled_{w}"] = time.perf_counter() - t
            bar.update(1)
        t = time.perf_counter()
        if prev is None:
            theta_hi = initial_theta(m_hi.Z.reshape(hi * hi, *m_hi.Z.shape[2:]), _pre(m_hi, emission, cfg), cfg.initial)
        elif prev.Z.shape[0] == hi:
            theta_hi = np.asarray(theta)
        else:
            theta_hi = np.asarray(upsample_theta(prev, theta, m_hi, cfg))
        timings["upsample_to_per_pixel"] = time.perf_counter() - t
        if work is not None:
            work.save("coupled.npy", theta_hi)

    # Per-pixel stage: bands of rows, saved as they finish (resumable), mapped with dask.
    t = time.perf_counter()
    bar.set_description(f"fit: {hi}x{hi} per pixel, {hi_iters} iterations")
    rows = max(1, cfg.chunk // hi)
    theta_hi = np.array(theta_hi).reshape(hi, hi, -1)

    def band(y0):
        ys = slice(y0, min(y0 + rows, hi))
        name = f"rows_{y0:05d}.npy"
        shape = ((ys.stop - ys.start) * hi, theta_hi.shape[-1])
        saved = None if work is None else work.load(name, shape)
        if saved is not None:
            return y0, saved
        th = fit_pixels(m_hi, theta_hi[ys].reshape(-1, theta_hi.shape[-1]), hi_iters, emission, cfg, rows=ys)
        if work is not None:
            work.save(name, th)
        return y0, th

    tasks = [dask.delayed(band)(y0) for y0 in range(0, hi, rows)]
    done = client.gather(client.compute(tasks)) if client is not None else dask.compute(*tasks, scheduler="threads", num_workers=1)
    for y0, th in done:
        theta_hi[y0 : y0 + rows] = th.reshape(-1, hi, theta_hi.shape[-1])
    timings["per_pixel"] = time.perf_counter() - t
    bar.update(1)
    unc = {}
    if cfg.uncertainty:
        t = time.perf_counter()
        bar.set_description("fit: per-pixel uncertainty")
        unc = pixel_uncertainty(m_hi, theta_hi.reshape(hi * hi, -1), emission, cfg, rows)
        timings["uncertainty"] = time.perf_counter() - t

    t = time.perf_counter()
    bar.set_description("fit: upsampling to the data resolution")
    theta_full = np.asarray(upsample_theta(m_hi, theta_hi.reshape(hi * hi, -1), full, cfg)) if N > hi else theta_hi.reshape(N * N, -1)
    f = N // hi  # the uncertainty of a per-pixel fit repeated over the data pixels it covers
    unc = {k: np.repeat(np.repeat(v.reshape((hi, hi) + v.shape[1:]), f, 0), f, 1).astype(np.float32) for k, v in unc.items()}
    timings["upsample_to_data"] = time.perf_counter() - t
    bar.update(1)
    bar.close()
    timings["total"] = time.perf_counter() - t0

    attrs = {"capture": {k: ds.attrs.get(k) for k in ("sample", "size", "seed", "generator") if k in ds.attrs},
             "setup": ds.attrs["setup"], "emission": dataclasses.asdict(emission), "settings": json.loads(json.dumps(cfg.as_dict(), default=str)), "code": code_fingerprint(),
             "stages": {"coupled": [list(s) for s in coupled], "per_pixel": [hi, hi_iters]}, "timings_s": timings}
    res = results.result_dataset({**maps(theta_full, full), **unc}, ds.x.values, ds.y.values, attrs)
    if out is not None:
        store.write(res, out, overwrite=overwrite)
    return res
