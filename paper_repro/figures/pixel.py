r"""One pixel's data and fit: spectrum slices, model slices, the primal lobe, the truncated
inverse Fourier transform of the data, and the choice of example points (paper Sec. 4.4,
Figs. 2-4; the explorer notebook).

A pixel :math:`p_i` measures :math:`Z_{ij} = \int f_0(x; p_i)\,e^{-i\omega_j^\top x}\,dx` (Eq. 5,
with the window inside :math:`f_0`, Eq. 9) at the capture's integer frequencies
:math:`\omega_j`. Along one frequency axis, :math:`\omega = k e_a`, these are samples of the
1-D transform of the projection :math:`\bar f_0(x_a) = \int f_0\,dx_{b}` (the projection-slice
theorem), so the horizontal-axis data of Fig. 2 and 3 describe the lobe's profile across the
screen's width. Integer frequencies make :math:`e^{-i\omega^\top x}` periodic over
:math:`2\pi` (the screen's width), so the coefficients are also Fourier-series coefficients on
that period: :func:`inverse_ft` sums them (Sec. 4.4's "truncated Fourier sum").
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp
import numpy as np
from scipy import ndimage

from .. import model
from ..capture.readers import measurements, sample_points, setup_of
from ..fit import FitConfig, lm
from ..capture import patterns
from ..model import specular
from ..model.emission import MonitorEmission
from ..capture.setup import Setup

AXES = {"x": (1, 0), "y": (0, 1)}
"""Frequency axes of the slices: ``"x"`` is the horizontal axis :math:`\\omega = (k, 0)` of Fig. 2."""


def _axis(axis: str) -> np.ndarray:
    if axis not in AXES:
        raise ValueError(f"axis must be one of {sorted(AXES)}, got {axis!r}")
    return np.array(AXES[axis], dtype=np.float64)


def check_pixel(ds, y: int, x: int) -> tuple[int, int]:
    """``(y, x)`` as ints, checked to lie inside the store ``ds`` (TypeError, IndexError otherwise)."""
    N, M = ds.sizes["y"], ds.sizes["x"]
    if not (isinstance(y, (int, np.integer)) and isinstance(x, (int, np.integer))):
        raise TypeError(f"pixel indices must be integers, got y={y!r}, x={x!r}")
    if not (0 <= y < N and 0 <= x < M):
        raise IndexError(f"pixel (y={y}, x={x}) is outside the {N} x {M} image")
    return int(y), int(x)


# --- measured data ---------------------------------------------------------------------------


class Slice(NamedTuple):
    """Measurements of one pixel along a frequency axis: ``k`` (F,) the frequency
    (cycles across the screen's width, :math:`\\omega = k e_a`), ``Z`` (F, 3) complex,
    ``held_out`` (F,) True for verification frequencies that the fit never saw."""

    k: np.ndarray
    Z: np.ndarray
    held_out: np.ndarray


def data_slice(ds, y: int, x: int, axis: str = "x") -> Slice:
    r"""The measured spectrum :math:`Z_{ij}` (Eq. 5, combined from the phase photos by Sec. 4.3's
    rule) of pixel (row ``y``, column ``x``) at the capture's frequencies :math:`\omega = k e_a`,
    :math:`k \ge 0` (DC included), sorted by ``k``: Fig. 2's black and grey dots."""
    check_pixel(ds, y, x)
    _axis(axis)
    return data_slice_along(ds, y, x, axis)


def noise_floor(ds, res=None, frequency: int = 40, glossy_sigma: float = 0.1) -> float:
    r"""Typical magnitude of the measurement noise: the median :math:`|Z|` (mean over channels)
    at the highest captured frequency (``frequency`` on both axes and diagonals), over the pixels
    whose lobe has no energy there (fitted :math:`\sigma \ge` ``glossy_sigma``, or all pixels
    without a fit ``res``). Fig. 2's "noise floor"."""
    fx, fy = ds.freq_x.values.astype(int), ds.freq_y.values.astype(int)
    idx = np.flatnonzero(np.maximum(np.abs(fx), np.abs(fy)) == frequency)
    if len(idx) == 0:
        raise ValueError(f"the capture has no frequency {frequency}")
    sp = ds.spectrum.isel(frequency=idx).values  # (F, N, N, 3, 2)
    mag = np.abs((sp[..., 0] + 1j * sp[..., 1]).mean(-1))  # (F, N, N)
    if res is not None:
        dull = np.asarray(res.sigma.values) >= glossy_sigma
        if dull.sum() >= 4:
            mag = mag[:, dull]
    return float(np.median(mag))


DIRECTIONS = dict(zip(("x", "y", "diagonal", "antidiagonal"), patterns.DIRECTIONS))
"""The capture's four frequency directions by name (Sec. 8, :data:`paper_repro.capture.patterns.DIRECTIONS`),
``{"x": (1, 0), "y": (0, 1), "diagonal": (1, 1), "antidiagonal": (1, -1)}``:
along direction :math:`d` the frequencies are :math:`\\omega = k d`, :math:`k = 0, 1, 2, \\dots`
(on the diagonals :math:`|\\omega| = \\sqrt 2 k`)."""


def direction_vector(direction: str) -> np.ndarray:
    """The integer vector :math:`d` (2,) of a direction of :data:`DIRECTIONS`."""
    if direction not in DIRECTIONS:
        raise ValueError(f"direction must be one of {tuple(DIRECTIONS)}, got {direction!r}")
    return np.array(DIRECTIONS[direction], dtype=np.int64)


def data_slice_along(ds, y: int, x: int, direction: str = "x") -> Slice:
    r"""The measured spectrum :math:`Z_{ij}` (Eq. 5) of pixel (row ``y``, column ``x``) at the
    capture's frequencies :math:`\omega = k d` along any of the four :data:`DIRECTIONS`
    (:math:`k \ge 0`, DC included), sorted by ``k``; on the axes the same as :func:`data_slice`."""
    y, x = check_pixel(ds, y, x)
    d = direction_vector(direction)
    fx, fy = ds.freq_x.values.astype(np.int64), ds.freq_y.values.astype(np.int64)
    dot = fx * d[0] + fy * d[1]
    on = (fx * d[1] == fy * d[0]) & (dot >= 0) & (dot % (d @ d) == 0)  # omega = k d, k a non-negative integer
    idx = np.flatnonzero(on)
    k = dot[idx] // (d @ d)
    order = np.argsort(k, kind="stable")
    idx, k = idx[order], k[order]
    sp = ds.spectrum.isel(frequency=idx, y=y, x=x).values  # (F, 3, 2)
    return Slice(k.astype(np.float64), sp[..., 0] + 1j * sp[..., 1], ds.held_out.values[idx].astype(bool))


# --- the model ----------------------------------------------------------------------------------


class ModelSlice(NamedTuple):
    """The model's spectrum of one pixel along a frequency axis: ``k`` (K,), and the ``total``,
    its ``diffuse`` and ``specular`` parts (K, 3) complex (albedos applied)."""

    k: np.ndarray
    total: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray


def model_slice(theta, point, setup: Setup, emission: MonitorEmission | None = None, k=None, axis: str = "x") -> ModelSlice:
    r"""The fitted spectrum :math:`\hat f_0(k e_a)` of one pixel (Eq. 10-12) at any, also
    non-integer, frequencies ``k`` (default: 0 and 200 log-spaced values in [0.5, 60]), split into
    :math:`a_d \sum_k \hat A_{DWE,k}\hat N_{DWE,k}` and :math:`a_s \sum_l \widehat{N_{S,l}N_{WE}}`:
    Fig. 2's solid and dashed lines. ``theta`` (10,), ``point`` (3,)."""
    _axis(axis)
    return model_slice_along(theta, point, setup, emission, k, axis)


def model_slice_along(theta, point, setup: Setup, emission: MonitorEmission | None = None, k=None,
                      direction: str = "x", lobe: str = "microfacet") -> ModelSlice:
    r"""The fitted spectrum :math:`\hat f_0(k d)` of one pixel (Eq. 10-12) along any of the four
    :data:`DIRECTIONS` at frequencies ``k`` (default as :func:`model_slice`), split into its
    diffuse and specular parts, with the specular ``lobe`` of the fit; on the axes the same as
    :func:`model_slice`."""
    theta = np.asarray(theta)
    if theta.shape != (model.N_UNKNOWNS,):
        raise ValueError(f"theta must have shape ({model.N_UNKNOWNS},), got {theta.shape}")
    k = np.r_[0.0, np.geomspace(0.5, 60.0, 200)] if k is None else np.asarray(k, dtype=np.float64).ravel()
    omega = k[:, None] * direction_vector(direction).astype(np.float64)[None, :]
    pre = model.precompute(setup, np.asarray(point, np.float64).reshape(1, 3), emission, omega, lobe=lobe)
    th = jnp.asarray(theta[None], dtype=pre.frame.T.dtype)
    _, _, _, _, n = model.unpack(th)
    D = np.asarray(model.diffuse_spectrum(n, pre.pixels))[0]  # (K,)
    S = np.asarray(model.specular_spectrum(th[:, model.Q], pre.pixels, pre.frame))[0]
    dif = D[:, None] * theta[model.A_D][None, :]
    spec = S[:, None] * theta[model.A_S][None, :]
    return ModelSlice(k, dif + spec, dif, spec)


def lobe_peak(theta, point, setup: Setup) -> np.ndarray:
    r"""The mirror point :math:`x^*` (App. C), where the specular lobe of a pixel peaks on the
    screen, (2,)."""
    _, _, _, _, n = model.unpack(jnp.asarray(np.asarray(theta, np.float64)))
    p = jnp.asarray(np.asarray(point, np.float64))
    wo = jnp.asarray(setup.view_direction(np.asarray(point, np.float64)))
    xs = specular.mirror_point(p, n, wo, *(jnp.asarray(v) for v in (setup.T, setup.t, setup.screen_normal)))[0]
    return np.asarray(xs, np.float64)


def primal_line(theta, point, setup: Setup, emission: MonitorEmission | None = None, x1=None, x2: float = 0.0):
    r""":math:`f_0(x)` of Eq. (9) for one pixel on the horizontal screen line :math:`x = (x_1, x_2)`:
    ``(x1, total, diffuse, specular)`` with the parts (len(x1), 3), albedos applied. Default
    ``x1``: 801 points across the screen, :math:`[-\pi, \pi]`."""
    x1 = np.linspace(-np.pi, np.pi, 801) if x1 is None else np.asarray(x1, np.float64)
    X = np.stack([x1, np.full_like(x1, x2)], -1)
    theta = np.asarray(theta)
    dif, spec = (np.asarray(v, np.float64) for v in model.primal_terms(X, jnp.asarray(theta), point, setup, emission))
    d = dif.sum(-1)[:, None] * theta[model.A_D]
    s = spec.sum(-1)[:, None] * theta[model.A_S]
    return x1, d + s, d, s


def projection(theta, point, setup: Setup, emission: MonitorEmission | None = None, x1=None, axis: str = "x", n_quad: int = 1601):
    r"""The projection :math:`\bar f_0(x_a) = \int f_0(x)\,dx_b` of Eq. (9)'s primal function onto
    the screen axis ``axis`` (trapezoid rule over :math:`x_b \in [-\pi, \pi]`, ``n_quad`` nodes):
    the function whose 1-D transform the measurements along that frequency axis sample
    (projection-slice theorem). Returns ``(x_a, total, diffuse, specular)``, parts (len(x_a), 3)."""
    a = _axis(axis)
    xa = np.linspace(-np.pi, np.pi, 801) if x1 is None else np.asarray(x1, np.float64)
    xb = np.linspace(-np.pi, np.pi, n_quad)
    A, B = np.meshgrid(xa, xb, indexing="ij")
    X = np.stack([A, B], -1) if a[0] else np.stack([B, A], -1)
    theta = np.asarray(theta)
    dif, spec = (np.asarray(v, np.float64) for v in model.primal_terms(X, jnp.asarray(theta), point, setup, emission))
    w = np.full(n_quad, xb[1] - xb[0])
    w[[0, -1]] *= 0.5
    d = np.einsum("ab,b->a", dif.sum(-1), w)[:, None] * theta[model.A_D]
    s = np.einsum("ab,b->a", spec.sum(-1), w)[:, None] * theta[model.A_S]
    return xa, d + s, d, s


# --- back to the primal domain ---------------------------------------------------------------------


def inverse_ft(Z, omega, x) -> np.ndarray:
    r"""The truncated Fourier sum of Sec. 4.4 (Fig. 3's blue curve): the measurements read as
    Fourier-series coefficients on the period :math:`[-\pi, \pi]^2` (integer frequencies),

    .. math::  f(x) \approx \frac{1}{(2\pi)^2} \sum_{\omega \in \Omega \cup -\Omega} Z(\omega)\, e^{i\omega^\top x},

    completed by :math:`Z(-\omega) = \overline{Z(\omega)}` (:math:`f` is real). With all integer
    frequencies up to a bound this is the band-limited :math:`f_0`; with the capture's sparse set
    it rings. ``Z`` (F, ...) complex at ``omega`` (F, 2); ``x`` (..., 2) screen points; returns
    (x's leading shape) + Z's trailing shape, real."""
    omega = np.asarray(omega, dtype=np.float64)
    Z = np.asarray(Z)
    x = np.asarray(x, dtype=np.float64)
    if omega.ndim != 2 or omega.shape[1] != 2 or Z.shape[:1] != omega.shape[:1]:
        raise ValueError(f"Z (F, ...) and omega (F, 2) must agree, got {Z.shape} and {omega.shape}")
    if x.shape[-1:] != (2,):
        raise ValueError(f"x must have shape (..., 2), got {x.shape}")
    keys = {tuple(w) for w in omega.tolist()}
    # each omega with its conjugate partner counted once: weight 2 Re(.) unless -omega is in the set too
    weight = np.array([1.0 if (-a, -b) in keys else 2.0 for a, b in omega.tolist()])
    weight[np.all(omega == 0, axis=1)] = 1.0
    phase = np.exp(1j * (x @ omega.T))  # (..., F)
    out = np.tensordot(phase * weight, Z.reshape(len(omega), -1), axes=(-1, 0)).real  # (..., C)
    return out.reshape(x.shape[:-1] + Z.shape[1:]) / (2 * np.pi) ** 2


def inverse_ft_axis(Z, k, x) -> np.ndarray:
    r"""The 1-D truncated Fourier sum of the measurements along one frequency axis,
    :math:`\bar f(x_a) \approx \frac{1}{2\pi}\sum_{k} Z(k)\,e^{i k x_a}` over
    :math:`k \in K \cup -K` (conjugate-completed): the band-limited, sparsely sampled projection
    :math:`\bar f_0` (:func:`projection`). ``Z`` (F, ...) at ``k`` (F,) >= 0; ``x`` (...)."""
    k = np.asarray(k, dtype=np.float64)
    if k.ndim != 1 or np.any(k < 0):
        raise ValueError("k must be a 1-D array of non-negative frequencies")
    omega = np.stack([k, np.zeros_like(k)], -1)
    x = np.asarray(x, dtype=np.float64)
    X = np.stack([x, np.zeros_like(x)], -1)
    return 2 * np.pi * inverse_ft(Z, omega, X)


# --- example points (Fig. 2) ------------------------------------------------------------------------


POINT_NAMES = {"P1": "moderate gloss", "P2": "diffuse", "P3": "dull gloss", "P4": "highly specular"}


def _uniform(*maps, tol: float = 0.05) -> np.ndarray:
    """Pixels whose 3 x 3 neighbourhood has (within ``tol``) the same value in every map: inside a
    material, not on an antialiased edge or a thin line."""

    ok = np.ones(maps[0].shape, bool)
    for m in maps:
        spread = ndimage.maximum_filter(m, size=3, mode="nearest") - ndimage.minimum_filter(m, size=3, mode="nearest")
        ok &= spread <= tol
    return ok


def _interior_best(score, valid, rel_tol=0.02):
    """The pixel (y, x) among the best-scoring ones (within ``rel_tol`` of the best valid score)
    that lies deepest inside their region (largest distance to its edge), so that it stays away
    from material boundaries at any resolution."""

    if not valid.any():
        raise ValueError("no pixel satisfies the selection rule")
    s = np.where(valid, score, -np.inf)
    best = s.max()
    near = s >= best - rel_tol * abs(best) - 1e-12
    dist = ndimage.distance_transform_edt(np.pad(near, 1))[1:-1, 1:-1]
    y, x = np.unravel_index(np.argmax(np.where(near, dist, -1)), near.shape)
    return int(y), int(x)


def select_points(a_d, a_s, sigma) -> dict:
    r"""Fig. 2's four points, chosen by rule from (ground-truth) maps ``a_d``, ``a_s`` (N, N, 3)
    and ``sigma`` (N, N), as (row, column):

    * P1 moderate gloss: :math:`0.02 \le \sigma \le 0.1`, the largest :math:`\bar a_d \bar a_s`
      (a visible lobe on a diffuse base);
    * P2 diffuse: the smallest :math:`\bar a_s / \bar a_d`;
    * P3 dull gloss: :math:`\sigma \ge 0.1`, the largest :math:`\bar a_s`;
    * P4 highly specular: the smallest :math:`\sigma` among :math:`\bar a_s \ge \frac12 \max \bar a_s`;

    only pixels inside a uniform material count (3 x 3 neighbourhood of equal :math:`\log\sigma`,
    :math:`\bar a_s`, :math:`\bar a_d`), each the most interior pixel of its best-scoring region. Raises ``ValueError`` where a
    sample has no such pixel."""
    a_d, a_s, sigma = (np.asarray(v, np.float64) for v in (a_d, a_s, sigma))
    if a_d.ndim != 3 or a_d.shape != a_s.shape or a_d.shape[:2] != sigma.shape or a_d.shape[-1] != 3:
        raise ValueError(f"need a_d, a_s (N, M, 3) and sigma (N, M), got {a_d.shape}, {a_s.shape}, {sigma.shape}")
    ad, as_ = a_d.mean(-1), a_s.mean(-1)
    uniform = _uniform(np.log(np.maximum(sigma, 1e-6)), as_, ad)
    every = np.ones(sigma.shape, bool)
    # (score, rule); inside uniform materials where there are any, else anywhere
    rules = {
        "P1": (ad * as_, (sigma >= 0.02) & (sigma <= 0.1)),
        "P2": (-as_ / np.maximum(ad, 1e-6), every),
        "P3": (as_, sigma >= 0.1),
        "P4": (-sigma, as_ >= 0.5 * as_.max()),
    }
    pts = {k: _interior_best(score, rule & uniform if (rule & uniform).any() else rule) for k, (score, rule) in rules.items()}
    if len(set(pts.values())) < 4:
        raise ValueError(f"the rules picked the same pixel twice: {pts}")
    return pts


def falloff_frequency(ms: ModelSlice, floor: float) -> float:
    r"""The lowest frequency :math:`k > 0` at which the model's magnitude (mean over channels)
    falls to ``floor`` (linear interpolation in log-log), ``inf`` if it stays above it over
    ``ms.k``. Fig. 2's "decayed to the noise floor by frequency ...", Sec. 4.4."""
    if not floor > 0:
        raise ValueError(f"floor must be positive, got {floor}")
    k, mag = ms.k, np.abs(ms.total.mean(-1))
    pos = k > 0
    k, mag = k[pos], mag[pos]
    below = np.flatnonzero(mag <= floor)
    if len(below) == 0:
        return float("inf")
    i = below[0]
    if i == 0:
        return float(k[0])
    lk, lm = np.log(k[i - 1 : i + 1]), np.log(np.maximum(mag[i - 1 : i + 1], 1e-300))
    t = (np.log(floor) - lm[0]) / (lm[1] - lm[0])
    return float(np.exp(lk[0] + t * (lk[1] - lk[0])))


# --- pixel subsets (Fig. 4) ---------------------------------------------------------------------


def held_out_errors(theta, ds, emission: MonitorEmission, pixels, lobe: str = "microfacet") -> np.ndarray:
    r"""Per-pixel error of the model's prediction at the held-out frequencies (never fitted),
    RMS over frequencies and channels relative to the DC (as :func:`paper_repro.evaluate.held_out_error`),
    for the flat pixel indices ``pixels`` (P,) and their ``theta`` (P, 10), with the specular
    ``lobe`` they were fitted with."""

    pixels = np.asarray(pixels, dtype=int)
    theta = np.asarray(theta)
    if theta.shape != (len(pixels), model.N_UNKNOWNS):
        raise ValueError(f"theta must have shape ({len(pixels)}, {model.N_UNKNOWNS}), got {theta.shape}")
    held = np.flatnonzero(ds.held_out.values == 1)
    if len(held) == 0:
        raise ValueError("the capture has no held-out frequencies")
    N = ds.sizes["y"]
    freqs = np.stack([ds.freq_x.values[held], ds.freq_y.values[held]], -1)
    pre = model.precompute(setup_of(ds), sample_points(ds).reshape(-1, 3)[pixels], emission, freqs, lobe=lobe)
    pred = np.asarray(model.spectrum(jnp.asarray(theta, pre.frame.T.dtype), pre))  # (P, F, 3)
    sp = ds.spectrum.isel(frequency=held).values.reshape(len(held), N * N, 3, 2)[:, pixels]
    Z = (sp[..., 0] + 1j * sp[..., 1]).transpose(1, 0, 2)
    dc = np.linalg.norm(ds.spectrum.isel(frequency=0, part=0).values.reshape(N * N, 3)[pixels], axis=-1)
    return np.linalg.norm(pred - Z, axis=(1, 2)) / np.sqrt(len(held)) / np.maximum(dc, 1e-12)


class Refit(NamedTuple):
    """A per-pixel refit of a subset: ``theta`` (P, 10), the weighted data cost of App. E
    (P,, priors excluded) and the fraction of the data energy left unexplained (P,)."""

    theta: np.ndarray
    data_cost: np.ndarray
    unexplained: np.ndarray


def refit_pixels(ds, emission: MonitorEmission, pixels, theta, iterations: int, frozen: tuple = (), cfg=None) -> Refit:
    r"""The independent per-pixel Levenberg-Marquardt stage of Sec. 7.1 (residuals and point
    priors of App. E, :func:`paper_repro.fit.lm.lm_pixels`) on the flat pixel indices ``pixels`` (P,)
    of capture ``ds``, started from ``theta`` (P, 10), with the unknowns ``frozen`` held
    (e.g. ``(model.LOG_GAMMA_M1,)``: Fig. 4's single lobe). Same data and weights as the fit."""

    cfg = FitConfig() if cfg is None else cfg
    pixels = np.asarray(pixels, dtype=int)
    theta = np.asarray(theta)
    if theta.shape != (len(pixels), model.N_UNKNOWNS):
        raise ValueError(f"theta must have shape ({len(pixels)}, {model.N_UNKNOWNS}), got {theta.shape}")
    m = measurements(ds, cfg.saturation)
    Z = m.Z.reshape(-1, *m.Z.shape[2:])[pixels]
    mask = m.mask.reshape(-1, *m.mask.shape[2:])[pixels]
    pre = model.precompute(m.setup, m.points.reshape(-1, 3)[pixels], emission, m.frequencies, dtype=jnp.float32, lobe=cfg.lobe, ior=cfg.ior)
    data = lm.make_data(Z, mask, cfg.data_weight, lm.white_dc(pre))
    th, _ = lm.lm_pixels(jnp.asarray(theta, jnp.float32), data, pre, lm.Priors.of(cfg.point_priors), iterations, frozen=tuple(frozen))
    r = model.spectrum(th, pre) - data.Z
    cost = jnp.sum(data.w * (r.real**2 + r.imag**2), axis=(1, 2))
    return Refit(np.asarray(th), np.asarray(cost), np.asarray(lm.data_fraction(th, data, pre)))
