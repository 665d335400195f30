r"""Levenberg-Marquardt for the MAP fit of Sec. 7 (residuals of App. E).

The objective of a set of pixels is

.. math::  C(\theta) = \sum_{i,j,c} w_{ijc}\,|\hat f_0(\omega_j; p_i, \theta_i)_c - Z_{ijc}|^2
           + \sum_{i,k} \Big(\frac{\theta_{ik} - \mu_k}{\nu_k}\Big)^2 + \|R\theta\|^2,

with :math:`w = 160^2` on valid measurements and 0 on masked (saturated, invalid) ones, real
and imaginary parts stacked as pairs (Sec. 7), the point priors :math:`(\mu, \nu)` of App. E and,
in the coupled stages only, the linear smoothness and curl priors :math:`R` of
:mod:`paper_repro.fit.priors`. Each step solves the damped Gauss-Newton system

.. math::  (J^\top W J + \mathrm{diag}(\nu^{-2}) + R^\top R + \lambda\,\mathrm{diag}(\cdot))\,\delta = -g

exactly per pixel (10 x 10, batched) when :math:`R = 0` (:func:`lm_pixels`), or by
block-Jacobi preconditioned conjugate gradients over the whole image otherwise
(:func:`lm_coupled`, matrix-free). The Jacobian is exact (:func:`paper_repro.model.geometric_jacobian`);
the paper used finite differences.
"""

from __future__ import annotations

from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Bool, Complex, Float

from .. import model
from ..model import blocks
from . import priors

DATA_WEIGHT = 160.0
"""Weight of the data residuals relative to the priors (App. E)."""

BOUNDS = {
    model.LOG_SIGMA: (float(np.log(1e-3)), 0.0),  # sigma in [0.001, 1]
    model.LOG_GAMMA_M1: (-7.0, 1.5),  # gamma in [1.001, 5.5]
    model.N_X: (-2.0, 2.0),
    model.N_Y: (-2.0, 2.0),
}
"""Box the steps are projected on (albedos: see :data:`MAX_ALBEDO`)."""

MAX_ALBEDO = (2.0, 3.0)
"""Upper bounds of a_d and of the observed a_s (lower bounds 0): a lobe that barely reaches the
screen can otherwise buy a fit with an absurd albedo, which a new light or view then exposes."""


class Data(NamedTuple):
    """Measurements of P pixels: spectra ``Z`` (P, F, 3) and squared residual weights ``w`` (P, F, 3)."""

    Z: jnp.ndarray
    w: jnp.ndarray


class Priors(NamedTuple):
    """Point priors as arrays: means ``mu`` (10,) and inverse variances ``inv_var`` (10,)."""

    mu: jnp.ndarray
    inv_var: jnp.ndarray

    @classmethod
    def of(cls, p: priors.PointPriors = priors.PointPriors()) -> "Priors":
        mu, nu = p.arrays()
        return cls(jnp.asarray(mu, jnp.float32), jnp.asarray(1.0 / nu**2, jnp.float32))


@jax.jit
def white_dc(pre: model.Precomputed):
    """DC measurement of a flat white Lambertian (albedo 1) at each pixel (P,): the unit in which
    the data residuals are weighted (:func:`make_data`)."""
    j0 = jnp.argmin(jnp.sum(jnp.abs(pre.frame.omega), -1))
    return pre.pixels.K[:, 2, j0].real


def make_data(Z: Complex[Array, "P F 3"], mask: Bool[Array, "P F 3"] | None = None, weight: float = DATA_WEIGHT, scale=None) -> Data:
    """:class:`Data` from spectra (P, F, 3) complex and an optional validity mask (P, F, 3).

    ``scale`` (P,): the unit of each pixel's measurements, so that the residuals weighted by
    ``weight`` = 160 (App. E) are in albedo-like units whatever the camera's exposure; the
    fit uses :func:`white_dc`, which makes the monitor calibration's radiometric scale (App. A)
    also the scale of the priors."""
    Z = jnp.asarray(Z, jnp.complex64)
    m = jnp.ones(Z.shape, jnp.float32) if mask is None else jnp.asarray(mask, jnp.float32)
    w = jnp.float32(weight**2) * m
    if scale is not None:
        w = w / jnp.asarray(scale, jnp.float32)[:, None, None] ** 2
    return Data(Z, w)


MAX_STEP = {model.LOG_SIGMA: 0.5, model.LOG_GAMMA_M1: 0.5, model.N_X: 0.05, model.N_Y: 0.05}
"""Largest change of the non-linear unknowns in one step (a trust region: a Gauss-Newton step
from far away can throw a narrow lobe off the screen, where nothing pulls it back)."""


def limit_step(delta):
    """Clip a step to :data:`MAX_STEP`."""
    for k, m in MAX_STEP.items():
        delta = delta.at[..., k].set(jnp.clip(delta[..., k], -m, m))
    return delta


@jax.jit
def project(theta: Float[Array, "... 10"]) -> Float[Array, "... 10"]:
    """Keep a step inside :data:`BOUNDS` and :data:`MAX_ALBEDO`."""
    theta = theta.at[..., model.A_D].set(jnp.clip(theta[..., model.A_D], 0.0, MAX_ALBEDO[0]))
    theta = theta.at[..., model.A_S].set(jnp.clip(theta[..., model.A_S], 0.0, MAX_ALBEDO[1]))
    for k, (lo, hi) in BOUNDS.items():
        theta = theta.at[..., k].set(jnp.clip(theta[..., k], lo, hi))
    return theta


def captures(data: Data | tuple, pre: model.Precomputed | tuple) -> tuple[tuple[Data, ...], tuple[model.Precomputed, ...]]:
    """The measurements and geometry terms of one capture, or of several captures of the same
    pixels (tuples of equal length, :mod:`paper_repro.fit.placements`), as tuples."""
    if isinstance(data, Data):
        return (data,), (pre,)
    if isinstance(pre, model.Precomputed) or len(data) != len(pre) or not data:
        raise ValueError("several captures need one Data and one Precomputed each (tuples of equal length)")
    return tuple(data), tuple(pre)


def prior_cost(theta: Float[Array, "P 10"], pri: Priors) -> Float[Array, " P"]:
    """The point priors' cost per pixel (P,) (App. E)."""
    return jnp.sum((theta - pri.mu) ** 2 * pri.inv_var, -1)


def pixel_costs(theta: Float[Array, "P 10"], data: Data | tuple, pre: model.Precomputed | tuple, pri: Priors) -> Float[Array, " P"]:
    """Per-pixel data + point-prior cost (P,); over several captures (tuples, :func:`captures`)
    the sum of their data terms, the priors counted once."""
    cost = prior_cost(theta, pri)
    for d, p in zip(*captures(data, pre)):
        r = model.spectrum(theta, p, check=False) - d.Z
        cost = cost + jnp.sum(d.w * (r.real**2 + r.imag**2), axis=(1, 2))
    return cost


def normal_equations(theta: Float[Array, "P 10"], data: Data | tuple, pre: model.Precomputed | tuple, pri: Priors):
    r"""Per-pixel cost (P,), half-gradient g (P, 10) and Gauss-Newton matrix
    :math:`H = J^\top W J + \mathrm{diag}(\nu^{-2})` (P, 10, 10). Over several captures of the
    same pixels (tuples, :func:`captures`) the data terms add,
    :math:`H = \sum_k J_k^\top W_k J_k + \mathrm{diag}(\nu^{-2})`, and so do the costs and gradients.

    Each data term is built from the compact Jacobian (:class:`paper_repro.model.GeometricJacobian`) without forming
    J (P, F, 3, 10): channel c predicts :math:`a_{d,c} D + a_{s,c} S`, so its derivatives are the
    six functions of frequency :math:`B_c = (D,\ S,\ a_{d,c}\,\partial_q D + a_{s,c}\,\partial_q S)`,
    and H holds their weighted inner products
    :math:`\langle B_u, B_v\rangle_c = \sum_f w_{fc}\,\mathrm{Re}(\bar B_u B_v)`: the albedo
    blocks are diagonal in c, the blocks of q = (log sigma, log(gamma-1), n_x, n_y) sum over c."""
    cost, g = prior_cost(theta, pri), (theta - pri.mu) * pri.inv_var
    H = jnp.broadcast_to(jnp.diag(pri.inv_var), theta.shape + theta.shape[-1:])
    for d, p in zip(*captures(data, pre)):
        terms = _data_normal_equations(theta, d, p)
        cost, g, H = cost + terms[0], g + terms[1], H + terms[2]
    return cost, g, H


def _data_normal_equations(theta, data: Data, pre: model.Precomputed):
    """One capture's data term of :func:`normal_equations`: its cost, half-gradient and J^T W J."""
    gj = model.geometric_jacobian(theta, pre, check=False)
    a_d, a_s = theta[:, model.A_D, None], theta[:, model.A_S, None]  # (P, 3, 1)
    D, S = gj.D[:, None], gj.S[:, None]  # (P, 1, F): channel-major, frequencies last
    w = jnp.swapaxes(data.w, 1, 2)  # (P, 3, F)
    r = a_d * D + a_s * S - jnp.swapaxes(data.Z, 1, 2)
    cost = jnp.sum(w * (r.real**2 + r.imag**2), axis=(1, 2))
    B = [jnp.broadcast_to(D, r.shape), jnp.broadcast_to(S, r.shape)]
    B += [a_d * gj.dD[:, None, :, u] + a_s * gj.dS[:, None, :, u] for u in range(4)]
    dot = lambda x, y: jnp.sum(w * (x.real * y.real + x.imag * y.imag), -1)  # (P, 3)
    G = {(u, v): dot(B[u], B[v]) for u in range(6) for v in range(u, 6)}
    G.update({(v, u): G[u, v] for u, v in list(G)})
    diag3 = lambda x: x[:, :, None] * jnp.eye(3, dtype=x.dtype)  # (P, 3) -> (P, 3, 3)
    Hdq = jnp.stack([G[0, 2 + u] for u in range(4)], -1)  # (P, 3, 4)
    Hsq = jnp.stack([G[1, 2 + u] for u in range(4)], -1)
    Hqq = jnp.stack([jnp.stack([G[2 + u, 2 + v].sum(1) for v in range(4)], -1) for u in range(4)], -2)  # (P, 4, 4)
    H = jnp.concatenate([jnp.concatenate([diag3(G[0, 0]), diag3(G[0, 1]), Hdq], -1),
                         jnp.concatenate([diag3(G[0, 1]), diag3(G[1, 1]), Hsq], -1),
                         jnp.concatenate([jnp.swapaxes(Hdq, 1, 2), jnp.swapaxes(Hsq, 1, 2), Hqq], -1)], 1)
    gr = [dot(b, r) for b in B]
    g = jnp.concatenate([gr[0], gr[1], jnp.stack([gr[2 + u].sum(1) for u in range(4)], -1)], -1)
    return cost, g, H


def _damped(H, lam):
    """Marquardt damping: H + lam diag(H) (per pixel ``lam``)."""
    d = jnp.diagonal(H, axis1=-2, axis2=-1)
    return H + (lam[..., None] * d)[..., None] * jnp.eye(H.shape[-1], dtype=H.dtype)


def _freeze(g, H, frozen: tuple):
    """The normal equations with the unknowns ``frozen`` (indices into theta's last axis) held:
    their rows and columns of H replaced by the identity's and their gradient zeroed, so the step
    leaves them alone and solves exactly for the others."""
    if not frozen:
        return g, H
    free = jnp.ones(H.shape[-1], H.dtype).at[jnp.asarray(frozen)].set(0.0)
    H = H * free[:, None] * free[None, :] + jnp.diag(1.0 - free)
    return g * free, H


@partial(jax.jit, static_argnames=("iterations", "frozen"))
def lm_pixels(theta: Float[Array, "P 10"], data: Data | tuple, pre: model.Precomputed | tuple, pri: Priors, iterations: int, lam0: float = 1e-2, frozen: tuple = ()):
    """``iterations`` independent LM steps at every pixel (no spatial priors): the high-resolution
    stage of Sec. 7.1. A step is kept where it lowers the pixel's cost (then lambda / 3), else
    lambda x 4. Returns (theta, final per-pixel cost).

    ``frozen``: indices of unknowns held at their starting values (a tuple, e.g.
    ``(model.LOG_GAMMA_M1,)`` at the lower bound for a single specular lobe, Fig. 4).
    ``data`` and ``pre`` may be tuples: several captures of the same pixels, fitted jointly
    (:func:`normal_equations`)."""
    frozen = tuple(sorted({int(i) for i in frozen}))
    if any(not 0 <= i < model.N_UNKNOWNS for i in frozen):
        raise ValueError(f"frozen indices must lie in [0, {model.N_UNKNOWNS}), got {frozen}")

    def body(_, state):
        theta, lam = state
        cost, g, H = normal_equations(theta, data, pre, pri)
        g, H = _freeze(g, H, frozen)
        delta = -jnp.linalg.solve(_damped(H, lam), g[..., None])[..., 0]
        cand = project(theta + limit_step(delta))
        better = pixel_costs(cand, data, pre, pri) < cost
        return jnp.where(better[:, None], cand, theta), jnp.where(better, lam / 3, lam * 4)

    theta, _ = jax.lax.fori_loop(0, iterations, body, (theta, jnp.full(theta.shape[:1], lam0, theta.dtype)))
    return theta, pixel_costs(theta, data, pre, pri)


def _pcg(apply_A, b, apply_Minv, iterations: int):
    """Preconditioned conjugate gradients from 0, fixed iteration count (JAX-traceable)."""
    x = jnp.zeros_like(b)
    r = b
    z = apply_Minv(r)
    p = z
    rz = jnp.vdot(r, z)

    def body(_, s):
        x, r, p, rz = s
        Ap = apply_A(p)
        alpha = rz / jnp.maximum(jnp.vdot(p, Ap), 1e-30)
        x, r = x + alpha * p, r - alpha * Ap
        z = apply_Minv(r)
        rz_new = jnp.vdot(r, z)
        return x, r, z + (rz_new / jnp.maximum(rz, 1e-30)) * p, rz_new

    x, *_ = jax.lax.fori_loop(0, iterations, body, (x, r, p, rz))
    return x


_block_equations = jax.jit(normal_equations)
_block_costs = jax.jit(pixel_costs)


def lm_coupled(theta: Float[Array, "P 10"], data: Data, pre: model.Precomputed, pri: Priors, smooth: priors.Smoothness, shape: tuple,
               iterations: int, cg_iterations: int = 60, lam0: float = 1e-2):
    """``iterations`` LM steps on an image of pixels (``shape`` = (h, w), theta (h*w, 10)) with the
    spatial priors ``smooth`` (Sec. 7.1): the coupled low-resolution stages. The damped system is
    solved matrix-free by conjugate gradients, preconditioned by the exact inverse of each
    pixel's 10 x 10 diagonal block. A step is kept if it lowers the total cost (then lambda / 3),
    else lambda x 4. Returns (theta, total cost).

    The per-pixel parts (normal equations, costs) run in :mod:`paper_repro.model.blocks` of pixels,
    compiled once for every stage; only the coupled solve (:func:`_coupled_step`) is compiled
    per image shape."""
    theta = np.asarray(theta)
    P = theta.shape[0]
    parts = blocks.split((data, pre.pixels))
    per_block = lambda f, th: blocks.join([f(t, d, pre._replace(pixels=px), pri) for t, (d, px) in zip(blocks.split(th), parts)], P)
    total = lambda th, smooth_cost: float(np.sum(per_block(_block_costs, th), dtype=np.float64)) + float(smooth_cost)
    cost, lam = total(theta, _smoothness_cost(theta, smooth, shape)), float(lam0)
    for _ in range(iterations):
        _, g, H = per_block(_block_equations, theta)
        cand, cand_smooth = _coupled_step(theta, g, H, lam, smooth, shape, cg_iterations)
        cand = np.asarray(cand)
        c_new = total(cand, cand_smooth)
        if c_new < cost:  # False for NaN
            theta, cost, lam = cand, c_new, lam / 3
        else:
            lam *= 4
    return theta, cost


@partial(jax.jit, static_argnames=("shape",))
def _smoothness_cost(theta, smooth: priors.Smoothness, shape: tuple):
    return jnp.sum(priors.smoothness_residual(theta.reshape(shape + (model.N_UNKNOWNS,)), smooth) ** 2)


@partial(jax.jit, static_argnames=("shape", "cg_iterations"))
def _coupled_step(theta, g, H, lam, smooth: priors.Smoothness, shape: tuple, cg_iterations: int):
    """One damped step of :func:`lm_coupled` from the pixels' normal equations (g, H): the step
    projected on the bounds, and its smoothness cost."""
    RtR = priors.smoothness_normal_matrix(smooth, shape)
    Rdiag = priors.smoothness_diagonal(shape, smooth).reshape(-1, model.N_UNKNOWNS)
    img = lambda v: v.reshape(shape + (model.N_UNKNOWNS,))
    g = g + RtR(img(theta)).reshape(g.shape)
    Hl = _damped(H, jnp.full(H.shape[:1], lam, H.dtype))
    Minv = jnp.linalg.inv(Hl + jax.vmap(jnp.diag)(Rdiag))
    apply_A = lambda v: (jnp.einsum("puv,pv->pu", Hl, v.reshape(g.shape)) + RtR(img(v)).reshape(g.shape)).ravel()
    apply_Minv = lambda v: jnp.einsum("puv,pv->pu", Minv, v.reshape(g.shape)).ravel()
    delta = _pcg(apply_A, -g.ravel(), apply_Minv, cg_iterations).reshape(g.shape)
    cand = project(theta + limit_step(delta))
    return cand, _smoothness_cost(cand, smooth, shape)


class Moments(NamedTuple):
    """What :func:`best_albedos` needs of the data, whatever the candidate lobe: per pixel the
    weights and weighted spectra stacked as ``M`` (P, F, 9) = (w, w Re Z, w Im Z) per channel,
    and the weighted data energy ``zz`` (P,) = sum w |Z|^2."""

    M: jnp.ndarray
    zz: jnp.ndarray

    @classmethod
    def of(cls, data: Data | tuple) -> "Moments | tuple":
        """The moments of one capture's data, or a tuple of them for several (:func:`captures`)."""
        if not isinstance(data, Data):
            return tuple(cls.of(d) for d in data)
        M = jnp.concatenate([data.w, data.w * data.Z.real, data.w * data.Z.imag], -1)
        return cls(M, jnp.sum(data.w * (data.Z.real**2 + data.Z.imag**2), axis=(1, 2)))


def best_albedos(q: Float[Array, "P 4"], data: Data | tuple, pre: model.Precomputed | tuple, pri: Priors, moments: Moments | tuple | None = None):
    r"""For fixed non-linear unknowns ``q`` (P, 4) the model is linear in the albedos: the best
    non-negative (a_d, a_s) per channel under the data and point priors, and the cost.
    Returns theta (P, 10) and its per-pixel cost (P,).

    Per channel c the normal equations need the weighted inner products of the geometric spectra
    D, S (Eq. 11-12) with each other and with the data, :math:`\langle D, D\rangle_c`,
    :math:`\langle D, S\rangle_c`, :math:`\langle S, S\rangle_c`, :math:`\langle D, Z\rangle_c`,
    :math:`\langle S, Z\rangle_c` (:math:`\langle x, y\rangle_c = \sum_f w_{fc}\,\mathrm{Re}(\bar x_f y_f)`),
    all of them one small product with the data's :class:`Moments` (pass them to reuse them over
    many candidates); the cost follows from the same products,
    :math:`\sum_c a_d^2\langle D,D\rangle + 2 a_d a_s\langle D,S\rangle + a_s^2\langle S,S\rangle
    - 2 a_d\langle D,Z\rangle - 2 a_s\langle S,Z\rangle + \langle Z,Z\rangle`, without a
    second evaluation of the spectra. Over several captures of the same pixels (tuples,
    :func:`captures`; :mod:`paper_repro.fit.placements`) the inner products of the captures add."""
    datas, pres = captures(data, pre)
    moms = Moments.of(datas) if moments is None else ((moments,) if isinstance(moments, Moments) else tuple(moments))
    dd = ds = ss = dz = sz = zz = 0.0
    for p, mom in zip(pres, moms):
        D, S = model.geometric_spectra(q, p.pixels, p.frame)  # (P, F)
        V = jnp.stack([D.real**2 + D.imag**2, D.real * S.real + D.imag * S.imag, S.real**2 + S.imag**2, D.real, D.imag, S.real, S.imag], -2)
        R = jnp.einsum("pkf,pfj->pkj", V, mom.M)  # (P, 7, 9)
        dd, ds, ss = dd + R[:, 0, 0:3], ds + R[:, 1, 0:3], ss + R[:, 2, 0:3]
        dz, sz, zz = dz + R[:, 3, 3:6] + R[:, 4, 6:9], sz + R[:, 5, 3:6] + R[:, 6, 6:9], zz + mom.zz
    i_d, i_s = pri.inv_var[0], pri.inv_var[3]
    A11, A12, A22 = dd + i_d, ds, ss + i_s
    b1, b2 = dz + pri.mu[0] * i_d, sz + pri.mu[3] * i_s
    det = A11 * A22 - A12**2
    a_d, a_s = (A22 * b1 - A12 * b2) / det, (A11 * b2 - A12 * b1) / det
    # the non-negative solution: if one is negative, the other alone
    only_d, only_s = jnp.maximum(b1 / A11, 0.0), jnp.maximum(b2 / A22, 0.0)
    a_d, a_s = jnp.where(a_s < 0, only_d, jnp.where(a_d < 0, 0.0, a_d)), jnp.where(a_s < 0, 0.0, jnp.where(a_d < 0, only_s, a_s))
    theta = project(jnp.concatenate([a_d, a_s, q], -1))
    a_d, a_s = theta[:, model.A_D], theta[:, model.A_S]
    data_cost = jnp.sum(a_d**2 * dd + 2 * a_d * a_s * ds + a_s**2 * ss - 2 * (a_d * dz + a_s * sz), -1) + zz
    return theta, data_cost + prior_cost(theta, pri)


def lowest(cands: Float[Array, "C P 10"], costs: Float[Array, "C P"]):
    """Per pixel the candidate of lowest cost: ``cands`` (C, P, ...) and ``costs`` (C, P) ->
    (P, ...) and (P,). The first of the lowest wins ties; a NaN cost never wins."""
    pick = jnp.argmin(jnp.nan_to_num(costs, nan=jnp.inf), 0)
    cols = jnp.arange(costs.shape[1])
    return cands[pick, cols], costs[pick, cols]


def _at_frequencies(data: Data, pre: model.Precomputed, max_frequency: float) -> tuple[Data, model.Precomputed]:
    r"""The problem restricted to the frequencies with :math:`|\omega|_\infty \le` ``max_frequency``
    (gathered by numpy); unchanged when that is all of them."""
    keep = np.flatnonzero(np.max(np.abs(np.asarray(pre.frame.omega)), -1) <= max_frequency)
    if len(keep) == pre.frame.omega.shape[0]:
        return data, pre
    take = lambda v, axis: jnp.asarray(np.take(np.asarray(v), keep, axis=axis))
    pixels = pre.pixels._replace(K=take(pre.pixels.K, 2))
    return Data(take(data.Z, 1), take(data.w, 1)), pre._replace(pixels=pixels, frame=pre.frame._replace(omega=take(pre.frame.omega, 0)))


def search_normals(theta: Float[Array, "P 10"], data: Data | tuple, pre: model.Precomputed | tuple, pri: Priors, centre=None, radius: float = 0.25, steps: int = 11,
                   sigma: float = 0.06, max_frequency: float = 6.0):
    r"""Grid search of the tangent normal (``steps`` x ``steps`` offsets within +-``radius`` of
    ``centre`` (P, 2), by default theta's) for a *wide* lobe (``sigma``) against the low
    frequencies only (:math:`|\omega|_\infty \le` ``max_frequency``), where the cost is smooth
    in the lobe's position; the albedos are solved exactly for every candidate
    (:func:`best_albedos`).
    Returns theta with the best normal and ``log sigma`` reset to the wide value, to be refined by
    :func:`lm_pixels` on all frequencies. Used where the LM ends far from the data: a narrow lobe
    seen off its initial position gives the local steps nothing to follow. Over several captures
    (tuples, :func:`captures`) the candidates' costs are the joint ones."""
    low = [_at_frequencies(d, p, max_frequency) for d, p in zip(*captures(data, pre))]
    data, pre = low[0] if isinstance(data, Data) else (tuple(d for d, _ in low), tuple(p for _, p in low))
    return _search_normals(theta, data, pre, pri, centre, radius, steps, sigma)


@partial(jax.jit, static_argnames=("steps", "batch"))
def _search_normals(theta, low_data: Data, pre: model.Precomputed, pri: Priors, centre, radius, steps: int, sigma, batch: int = 32):
    u = jnp.linspace(-radius, radius, steps)
    offs = jnp.concatenate([jnp.zeros((1, 2)), jnp.stack(jnp.meshgrid(u, u), -1).reshape(-1, 2)]).astype(theta.dtype)  # the centre first
    log_s = jnp.full(theta.shape[:1] + (1,), jnp.log(sigma), theta.dtype)
    centre = theta[:, model.NORMAL_XY] if centre is None else jnp.asarray(centre, theta.dtype)

    mom = Moments.of(low_data)

    def candidate(o):  # the normal centre + o with its best albedos: theta (P, 10), cost (P,)
        n = jnp.clip(centre + o, BOUNDS[model.N_X][0], BOUNDS[model.N_X][1])
        return best_albedos(jnp.concatenate([log_s, theta[:, model.LOG_GAMMA_M1, None], n], -1), low_data, pre, pri, mom)

    cands, costs = jax.lax.map(candidate, offs, batch_size=batch)  # (C, P, 10), (C, P), ``batch`` candidates vectorised
    return lowest(cands, costs)[0].astype(theta.dtype)


@jax.jit
def data_fraction(theta: Float[Array, "P 10"], data: Data | tuple, pre: model.Precomputed | tuple) -> Float[Array, " P"]:
    """Fraction of each pixel's weighted data energy the fit leaves unexplained (P,); over several
    captures (tuples, :func:`captures`), of their data together."""
    left = energy = 0.0
    for d, p in zip(*captures(data, pre)):
        left = left + jnp.sum(d.w * jnp.abs(model.spectrum(theta, p, check=False) - d.Z) ** 2, axis=(1, 2))
        energy = energy + jnp.sum(d.w * jnp.abs(d.Z) ** 2, axis=(1, 2))
    return left / jnp.maximum(energy, 1e-30)


def refine_normals(theta: Float[Array, "P 10"], data: Data | tuple, pre: model.Precomputed | tuple, pri: Priors,
                   levels=((0.05, 0.015, 20.0, 7), (0.01, 0.004, 1e9, 7))):
    """Coarse-to-fine continuation of :func:`search_normals` for near-mirror lobes: for each
    ``(radius, sigma, max_frequency, steps)`` of ``levels``, a grid search of steps x steps
    offsets around the previous level's normal with a narrower lobe against more frequencies.
    The defaults take the wide search's grid spacing 0.05 down to 0.017 and then 0.0033 in the
    tangent normal, each level's radius covering the previous spacing's half, the last finer than
    a sigma = 0.004 lobe (CRUMPLED's tape) needs. 11 x 11 offsets per level gave the same maps and
    relit PSNR (to 0.1 dB) on the six samples at 256, at 1.2x the per-pixel stage's time at 512."""
    for radius, sigma, f_max, steps in levels:
        theta = search_normals(theta, data, pre, pri, radius=radius, sigma=sigma, max_frequency=f_max, steps=steps)
    return theta


@jax.jit
def search_lobe(theta: Float[Array, "P 10"], data: Data | tuple, pre: model.Precomputed | tuple, pri: Priors, sigma_factors=(0.25, 0.5, 1.0, 2.0, 4.0),
                log_gamma_m1=(-3.0, -1.0, 0.4, 1.0)):
    r"""Grid search of the lobe's shape: :math:`\sigma` scaled by each of ``sigma_factors`` times
    each kurtosis :math:`\log(\gamma - 1)` of ``log_gamma_m1``, the normal kept and the albedos
    solved exactly for every candidate (:func:`best_albedos`); returns the best candidate, or
    ``theta`` where none is better.

    Used, like :func:`search_normals`, where the LM ends far from the data: the coupled stages'
    smoothness prior hands a pixel whose lobe differs from its neighbours' (a scuff on glossy
    plastic) their sigma and kurtosis, and from there the steps find the near-degenerate trade of
    a narrower lobe for more diffuse albedo instead of the wider lobe (measured on PYNCHON's
    scuffs: cost 9e6 -> 4e4 after the search and four LM steps, the truth's own cost)."""
    grid = jnp.stack([g.ravel() for g in jnp.meshgrid(jnp.log(jnp.asarray(sigma_factors)), jnp.asarray(log_gamma_m1), indexing="ij")], -1)
    grid = grid.astype(theta.dtype)
    q = jnp.broadcast_to(theta[None, :, model.Q], (len(grid),) + theta[:, model.Q].shape)  # (C, P, 4)
    q = q.at[..., 0].add(grid[:, None, 0]).at[..., 1].set(grid[:, None, 1])
    return search_candidates(theta, q, data, pre, pri)


@jax.jit
def search_candidates(theta: Float[Array, "P 10"], q: Float[Array, "C P 4"], data: Data | tuple, pre: model.Precomputed | tuple, pri: Priors):
    """Search over given candidates: per pixel the lowest-cost of ``theta`` (P, 10) and the
    candidates' non-linear unknowns ``q`` (C, P, 4) = (log sigma, log(gamma - 1), n_x, n_y), each
    with its albedos solved exactly (:func:`best_albedos`); ``theta`` itself on ties. The
    per-pixel stage passes the neighbours' fits (:func:`paper_repro.fit.fit_pixels`)."""
    mom = Moments.of(data)
    cands, costs = jax.vmap(lambda qc: best_albedos(qc, data, pre, pri, mom))(q)  # (C, P, 10), (C, P)
    cands = jnp.concatenate([theta[None], cands.astype(theta.dtype)])
    costs = jnp.concatenate([pixel_costs(theta, data, pre, pri)[None], costs])
    return lowest(cands, costs)[0]
