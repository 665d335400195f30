"""The independent per-pixel stage (paper Sec. 7.1) and this project's restarts of it.

The paper ends the reconstruction with a few Levenberg-Marquardt iterations per pixel at 512 x 512,
started from the coupled stages. Some pixels end there in a wrong basin: a normal that the
coupled stages smoothed away, a near-mirror lobe explained by a wide one, a wide lobe traded for
diffuse. :func:`fit_pixels` finds them by what the fit leaves unexplained, its cost, or an albedo
no material has, and restarts them from grid searches (:mod:`paper_repro.fit.lm`), keeping a
restart only where it lowers the pixel's cost. Every restart has a setting in
:class:`~paper_repro.fit.config.FitConfig`; :meth:`~paper_repro.fit.config.FitConfig.paper` turns
off all but the basic ones.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
from jaxtyping import Float

from .. import model
from ..capture.readers import Measurements
from ..model import blocks
from ..model.emission import MonitorEmission
from . import lm
from .config import FitConfig
from .stages import precomputed, stage_data

FLAT_RESTART_DISTANCE = 0.125
"""``FitConfig.flat_restarts`` searches around the flat normal only where the start normal is
farther than this from it (in x or y): half the radius of :func:`paper_repro.fit.lm.search_normals`'
grid, within which the search around the start already covers the flat normal's neighbourhood."""

NEIGHBOURS = tuple((dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dy or dx)
"""Offsets of the 8 neighbours whose fits ``FitConfig.neighbour_restarts`` tries as starts."""


class PixelFits:
    """The per-pixel stage's state on one band of rows: each pixel's best fit so far (``th``,
    ``cost``, and ``frac``, the fraction of its data left unexplained), and the steps that may
    improve it. A step maps ``(idx, data, pre)`` of a block of pixels to their (theta, cost).
    ``part`` is one capture's band, or a list of bands of the same pixels, one per screen
    placement: then every step works on their joint objective (:mod:`paper_repro.fit.placements`)."""

    def __init__(self, part: Measurements | list, theta, iterations: int, emission: MonitorEmission, cfg: FitConfig):
        parts = [part] if isinstance(part, Measurements) else list(part)
        pres = tuple(precomputed(p, emission, cfg) for p in parts)
        datas = tuple(stage_data(p, pre, cfg) for p, pre in zip(parts, pres))
        self.pre, self.data = (pres[0], datas[0]) if len(parts) == 1 else (pres, datas)
        self.pri = lm.Priors.of(cfg.point_priors)
        self.iterations = iterations
        self.start = np.asarray(theta, np.float32)
        self.th = self.start.copy()
        self.cost, self.frac = np.full(len(self.start), np.inf, np.float32), np.full(len(self.start), np.inf, np.float32)
        self.shape = parts[0].Z.shape[:2]

    def block(self, idx):
        """The data and geometry terms of the pixels ``idx`` (of each capture)."""
        if isinstance(self.pre, model.Precomputed):
            return blocks.take(self.data, idx), self.pre._replace(pixels=blocks.take(self.pre.pixels, idx))
        return blocks.take(self.data, idx), tuple(p._replace(pixels=blocks.take(p.pixels, idx)) for p in self.pre)

    def costly(self, cfg: FitConfig) -> np.ndarray:
        """Pixels costing more than ``cfg.refit_cost`` times the median pixel (none without it)."""
        limit = np.inf if cfg.refit_cost is None else cfg.refit_cost
        return self.cost > limit * np.median(self.cost)

    def unexplained(self, cfg: FitConfig) -> np.ndarray:
        """Pixels leaving more than ``cfg.refit_fraction`` of their data unexplained, or costly."""
        return (self.frac > cfg.refit_fraction) | self.costly(cfg)

    def run(self, todo, step) -> None:
        """``step`` on the pixels ``todo`` in blocks of :data:`paper_repro.model.blocks.BLOCK` (the
        last padded); keeps what lowers a pixel's cost."""
        for i in range(0, len(todo), blocks.BLOCK):
            part_idx = todo[i : i + blocks.BLOCK]
            n = len(part_idx)
            idx = blocks.padded(part_idx)
            sub_data, sub_pre = self.block(idx)
            t, c = step(idx, sub_data, sub_pre)
            f = np.asarray(lm.data_fraction(t, sub_data, sub_pre))[:n]
            t, c = np.asarray(t)[:n], np.asarray(c)[:n]
            keep = c < self.cost[part_idx]
            self.th[part_idx[keep]], self.cost[part_idx[keep]], self.frac[part_idx[keep]] = t[keep], c[keep], f[keep]

    def tried(self, idx, state, *steps) -> None:
        """Runs ``steps`` on the pixels ``idx`` from ``state`` (theta, cost, fraction) instead of
        their fit; keeps what ends lower than that fit."""
        fitted = self.th[idx], self.cost[idx], self.frac[idx]
        self.th[idx], self.cost[idx], self.frac[idx] = state
        for step in steps:
            self.run(idx, step)
        worse = self.cost[idx] >= fitted[1]
        self.th[idx[worse]], self.cost[idx[worse]], self.frac[idx[worse]] = (a[worse] for a in fitted)

    # --- steps ---

    def lm_steps(self, idx, data, pre):
        """The LM iterations from the current fit."""
        return lm.lm_pixels(jnp.asarray(self.th[idx]), data, pre, self.pri, self.iterations)

    def _best_run(self, starts, data, pre):
        runs = [lm.lm_pixels(c, data, pre, self.pri, self.iterations) for c in starts]
        return lm.lowest(jnp.stack([t for t, _ in runs]), jnp.stack([c for _, c in runs]))

    def _normal_searches(self, t0, centre, data, pre):
        """The wide-lobe grid of normals around ``centre``, and its near-mirror refinement."""
        wide = lm.search_normals(t0, data, pre, self.pri, centre=centre)
        return wide, lm.refine_normals(wide, data, pre, self.pri)

    def restarts(self, idx, data, pre):
        """The two normal searches around the start normal and the lobe search, each followed by
        the LM; the lowest."""
        t0 = jnp.asarray(self.th[idx])
        starts = (*self._normal_searches(t0, self.start[idx, model.NORMAL_XY], data, pre), lm.search_lobe(t0, data, pre, self.pri))
        return self._best_run(starts, data, pre)

    def flat_restarts(self, idx, data, pre):
        """The two normal searches around the flat normal, each followed by the LM; the lowest."""
        flat = np.zeros((len(idx), 2), np.float32)
        return self._best_run(self._normal_searches(jnp.asarray(self.th[idx]), flat, data, pre), data, pre)

    def lobe_restart(self, idx, data, pre):
        """The lobe search, then the LM."""
        return lm.lm_pixels(lm.search_lobe(jnp.asarray(self.th[idx]), data, pre, self.pri), data, pre, self.pri, self.iterations)

    def neighbour_restart(self, idx, data, pre):
        """The best of the 8 neighbours' lobes and normals (within the band), then the LM."""
        h, w = self.shape
        y, x = np.divmod(idx, w)
        q = np.stack([self.th[np.clip(y + dy, 0, h - 1) * w + np.clip(x + dx, 0, w - 1), model.Q] for dy, dx in NEIGHBOURS])
        t0 = lm.search_candidates(jnp.asarray(self.th[idx]), jnp.asarray(q), data, pre, self.pri)
        return lm.lm_pixels(t0, data, pre, self.pri, self.iterations)


def fit_pixels(m: Measurements, theta: Float[np.ndarray, "P 10"], iterations: int, emission: MonitorEmission, cfg: FitConfig, rows=None):
    """The independent per-pixel stage (Sec. 7.1) on the rows ``rows`` (a slice; all by default):
    theta (rows*w, 10) -> theta.

    Every pixel gets ``iterations`` LM iterations from ``theta`` (the paper's stage). Then, unless
    ``cfg.refit_fraction`` is None, the restarts, each kept only where it lowers the pixel's cost:

    1. *flagged* pixels, with more than ``refit_fraction`` of their data unexplained or a cost
       above ``refit_cost`` times the median pixel's (those flagged by cost alone get the LM
       iterations once more first): :meth:`PixelFits.restarts`;
    2. with ``flat_restarts``, those still flagged whose start normal is farther than
       :data:`FLAT_RESTART_DISTANCE` from flat: the normal searches around the flat normal (the
       sample is near-planar, Sec. 1);
    3. *bright* pixels (a_d or a_s above ``refit_albedo`` in a channel: a material reflecting more
       than it receives), and the unflagged leaving more than ``lobe_fraction`` unexplained (a wide
       lobe traded for diffuse): the lobe search; then the flagged and the bright get the LM once
       more, and the bright the lobe search once more;
    4. those flagged by their unexplained data that end still flagged with a_s at its bound
       (:data:`paper_repro.fit.lm.MAX_ALBEDO`): the other order from the first LM round's fit
       (LM, restarts, LM; either order can end a near-mirror lobe there);
    5. with ``neighbour_restarts``, those still flagged and those leaving more than
       ``neighbour_fraction`` unexplained: their neighbours' fits as starts
       (:meth:`PixelFits.neighbour_restart`), in ``neighbour_passes`` rounds.
    """
    rows = slice(0, m.Z.shape[0]) if rows is None else rows
    part = Measurements(m.Z[rows], m.mask[rows], m.points[rows], m.frequencies, m.setup)
    s = PixelFits(part, theta, iterations, emission, cfg)
    s.run(np.arange(len(s.start)), s.lm_steps)
    if cfg.refit_fraction is None:
        return s.th
    th, cost, frac = s.th, s.cost, s.frac  # updated in place by the steps
    costly, unexplained = lambda: s.costly(cfg), lambda: s.unexplained(cfg)
    bright = lambda: np.maximum(th[:, model.A_D].max(-1), th[:, model.A_S].max(-1)) > cfg.refit_albedo
    above = lambda fraction: np.zeros(len(th), bool) if fraction is None else frac > fraction  # None: no pixel
    s.run(np.flatnonzero(costly() & (frac <= cfg.refit_fraction)), s.lm_steps)
    more = np.flatnonzero(frac > cfg.refit_fraction)  # these restart from the first round's fit in step 4
    first = th[more], cost[more], frac[more]
    s.run(np.flatnonzero(unexplained()), s.restarts)
    if cfg.flat_restarts:
        far = np.abs(s.start[:, model.NORMAL_XY]).max(-1) > FLAT_RESTART_DISTANCE
        s.run(np.flatnonzero(unexplained() & far), s.flat_restarts)
    s.run(np.flatnonzero((bright() | above(cfg.lobe_fraction)) & ~unexplained()), s.lobe_restart)
    s.run(np.flatnonzero(unexplained() | bright()), s.lm_steps)
    s.run(np.flatnonzero(bright()), s.lobe_restart)
    again = (unexplained() & (th[:, model.A_S].max(-1) >= 0.99 * lm.MAX_ALBEDO[1]))[more]
    s.tried(more[again], [a[again] for a in first], s.lm_steps, s.restarts, s.lm_steps)
    if cfg.neighbour_restarts:
        for _ in range(cfg.neighbour_passes):
            s.run(np.flatnonzero(unexplained() | above(cfg.neighbour_fraction)), s.neighbour_restart)
    return th
