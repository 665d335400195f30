r"""Levenberg-Marquardt for the MAP fit of Sec. 7 (residuals of App. E).

The objective of a set of pixels is

.. math::  C(\theta) = \sum_{i,j,c} w_{ijc}\,|\hat f_0(\omega_j; p_i, \theta_i)_c - Z_{ijc}|^2
           + \sum_{i,k} \Big(\frac{\theta_{ik} - \mu_k}{\nu_k}\Big)^2 + \|R\theta\|^2,

with :math:`w = 160^2` on valid measurements and 0 on masked (saturated, invalid) ones, real
and imaginary parts stacked as pairs (Sec. 7), the point priors :math:`(\mu, \nu)` of App. E and,
in the coupled stages only, the linear smoothness and curl priors :math:`R` of
:mod:`paper_repro.priors`. Each step solves the damped Gauss-Newton system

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

from . import model, priors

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


def make_data(Z, mask=None, weight: float = DATA_WEIGHT, scale=None) -> Data:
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
def project(theta):
    """Keep a step inside :data:`BOUNDS` and :data:`MAX_ALBEDO`."""
    theta = theta.at[..., :3].set(jnp.clip(theta[..., :3], 0.0, MAX_ALBEDO[0]))
    theta = theta.at[..., 3:6].set(jnp.clip(theta[..., 3:6], 0.0, MAX_ALBEDO[1]))
    for k, (lo, hi) in BOUNDS.items():
        theta = theta.at[..., k].set(jnp.clip(theta[..., k], lo, hi))
    return theta


def pixel_costs(theta, data: Data, pre: model.Precomputed, pri: Priors):
    """Per-pixel data + point-prior cost (P,)."""
    r = model._spectrum(theta, pre) - data.Z
    return jnp.sum(data.w * (r.real**2 + r.imag**2), axis=(1, 2)) + jnp.sum((theta - pri.mu) ** 2 * pri.inv_var, -1)


def normal_equations(theta, data: Data, pre: model.Precomputed, pri: Priors):
    """Per-pixel cost (P,), half-gradient g (P, 10) and Gauss-Newton matrix H (P, 10, 10)."""
    Zp, J = model._assemble(theta, model._geometric_jacobian(theta, pre))  # (P,F,3), (P,F,3,10)
    r = Zp - data.Z
    cost = jnp.sum(data.w * (r.real**2 + r.imag**2), axis=(1, 2)) + jnp.sum((theta - pri.mu) ** 2 * pri.inv_var, -1)
    wJ = data.w[..., None] * J
    g = jnp.einsum("pfcu,pfc->pu", wJ.real, r.real) + jnp.einsum("pfcu,pfc->pu", wJ.imag, r.imag)
    H = jnp.einsum("pfcu,pfcv->puv", wJ.real, J.real) + jnp.einsum("pfcu,pfcv->puv", wJ.imag, J.imag)
    g = g + (theta - pri.mu) * pri.inv_var
    H = H + jnp.diag(pri.inv_var)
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
def lm_pixels(theta, data: Data, pre: model.Precomputed, pri: Priors, iterations: int, lam0: float = 1e-2, frozen: tuple = ()):
    """``iterations`` independent LM steps at every pixel (no spatial priors): the high-resolution
    stage of Sec. 7.1. A step is kept where it lowers the pixel's cost (then lambda / 3), else
    lambda x 4. Returns (theta, final per-pixel cost).

    ``frozen``: indices of unknowns held at their starting values (a tuple, e.g.
    ``(model.LOG_GAMMA_M1,)`` at the lower bound for a single specular lobe, Fig. 4)."""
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


@partial(jax.jit, static_argnames=("shape", "iterations", "cg_iterations"))
def lm_coupled(theta, data: Data, pre: model.Precomputed, pri: Priors, smooth: priors.Smoothness, shape: tuple,
               iterations: int, cg_iterations: int = 60, lam0: float = 1e-2):
    """``iterations`` LM steps on an image of pixels (``shape`` = (h, w), theta (h*w, 10)) with the
    spatial priors ``smooth`` (Sec. 7.1): the coupled low-resolution stages. The damped system is
    solved matrix-free by conjugate gradients, preconditioned by the exact inverse of each
    pixel's 10 x 10 diagonal block. Returns (theta, total cost)."""
    RtR = priors.smoothness_normal_matrix(smooth, shape)
    Rdiag = priors.smoothness_diagonal(shape, smooth).reshape(-1, model.N_UNKNOWNS)
    img = lambda v: v.reshape(shape + (model.N_UNKNOWNS,))

    def total(theta):
        rs = priors.smoothness_residual(img(theta), smooth)
        return jnp.sum(pixel_costs(theta, data, pre, pri)) + jnp.sum(rs**2)

    def body(_, state):
        theta, lam, cost = state
        _, g, H = normal_equations(theta, data, pre, pri)
        g = g + RtR(img(theta)).reshape(g.shape)
        Hl = _damped(H, jnp.full(H.shape[:1], lam))
        block = Hl + jax.vmap(jnp.diag)(Rdiag)
        Minv = jnp.linalg.inv(block)
        apply_A = lambda v: (jnp.einsum("puv,pv->pu", Hl, v.reshape(g.shape)) + RtR(img(v)).reshape(g.shape)).ravel()
        apply_Minv = lambda v: jnp.einsum("puv,pv->pu", Minv, v.reshape(g.shape)).ravel()
        delta = _pcg(apply_A, -g.ravel(), apply_Minv, cg_iterations).reshape(g.shape)
        cand = project(theta + limit_step(delta))
        c_new = total(cand)
        better = c_new < cost
        return (jnp.where(better, cand, theta), jnp.where(better, lam / 3, lam * 4), jnp.where(better, c_new, cost))

    theta, _, cost = jax.lax.fori_loop(0, iterations, body, (theta, jnp.asarray(lam0, theta.dtype), total(theta)))
    return theta, cost


def best_albedos(q, data: Data, pre: model.Precomputed, pri: Priors):
    """For fixed non-linear unknowns ``q`` (P, 4) the model is linear in the albedos: the best
    non-negative (a_d, a_s) per channel under the data and point priors, and the cost.
    Returns theta (P, 10) and its per-pixel cost (P,)."""
    D, S = model._geometric_spectra(q, pre.pixels, pre.frame)  # (P, F)
    w = data.w  # (P, F, 3)
    dot = lambda a, b: jnp.einsum("pfc,pf->pc", w, (jnp.conj(a) * b).real)
    i_d, i_s = pri.inv_var[0], pri.inv_var[3]
    A11, A12, A22 = dot(D, D) + i_d, dot(D, S), dot(S, S) + i_s
    b1 = jnp.einsum("pfc->pc", w * (jnp.conj(D)[..., None] * data.Z).real) + pri.mu[0] * i_d
    b2 = jnp.einsum("pfc->pc", w * (jnp.conj(S)[..., None] * data.Z).real) + pri.mu[3] * i_s
    det = A11 * A22 - A12**2
    a_d, a_s = (A22 * b1 - A12 * b2) / det, (A11 * b2 - A12 * b1) / det
    # the non-negative solution: if one is negative, the other alone
    only_d, only_s = jnp.maximum(b1 / A11, 0.0), jnp.maximum(b2 / A22, 0.0)
    a_d, a_s = jnp.where(a_s < 0, only_d, jnp.where(a_d < 0, 0.0, a_d)), jnp.where(a_s < 0, 0.0, jnp.where(a_d < 0, only_s, a_s))
    theta = project(jnp.concatenate([a_d, a_s, q], -1))
    return theta, pixel_costs(theta, data, pre, pri)


def _at_frequencies(data: Data, pre: model.Precomputed, keep) -> tuple[Data, model.Precomputed]:
    """The problem restricted to the frequencies ``keep`` (indices; gathered by numpy)."""
    take = lambda v, axis: jnp.asarray(np.take(np.asarray(v), keep, axis=axis))
    pixels = pre.pixels._replace(K=take(pre.pixels.K, 2))
    return Data(take(data.Z, 1), take(data.w, 1)), pre._replace(pixels=pixels, frame=pre.frame._replace(omega=take(pre.frame.omega, 0)))


def search_normals(theta, data: Data, pre: model.Precomputed, pri: Priors, centre=None, radius: float = 0.25, steps: int = 11,
                   sigma: float = 0.06, max_frequency: float = 6.0):
    r"""Grid search of the tangent normal (``steps`` x ``steps`` offsets within +-``radius`` of
    ``centre`` (P, 2), by default theta's) for a *wide* lobe (``sigma``) against the low frequencies only
    (:math:`|\omega|_\infty \le` ``max_frequency``), where the cost is smooth in the lobe's
    position; the albedos are solved exactly for every candidate (:func:`best_albedos`).
    Returns theta with the best normal and ``log sigma`` reset to the wide value, to be refined by
    :func:`lm_pixels` on all frequencies. Used where the LM ends far from the data: a narrow lobe
    seen off its initial position gives the local steps nothing to follow."""
    keep = np.flatnonzero(np.max(np.abs(np.asarray(pre.frame.omega)), -1) <= max_frequency)
    if len(keep) < pre.frame.omega.shape[0]:
        data, pre = _at_frequencies(data, pre, keep)
    return _search_normals(theta, data, pre, pri, centre, radius, steps, sigma)


@partial(jax.jit, static_argnames=("steps",))
def _search_normals(theta, low_data: Data, pre: model.Precomputed, pri: Priors, centre, radius, steps: int, sigma):
    u = jnp.linspace(-radius, radius, steps)
    offs = jnp.stack(jnp.meshgrid(u, u), -1).reshape(-1, 2)
    log_s = jnp.full(theta.shape[:1] + (1,), jnp.log(sigma), theta.dtype)
    centre = theta[:, 8:10] if centre is None else jnp.asarray(centre, theta.dtype)

    def body(state, o):
        best, cost = state
        n = jnp.clip(centre + o, BOUNDS[model.N_X][0], BOUNDS[model.N_X][1])
        cand, c = best_albedos(jnp.concatenate([log_s, theta[:, 7:8], n], -1), low_data, pre, pri)
        better = c < cost
        return (jnp.where(better[:, None], cand, best).astype(best.dtype), jnp.where(better, c, cost).astype(cost.dtype)), None

    init = best_albedos(jnp.concatenate([log_s, theta[:, 7:8], centre], -1), low_data, pre, pri)
    init = (init[0].astype(theta.dtype), init[1])
    (best, _), _ = jax.lax.scan(body, init, offs)
    return best


@jax.jit
def data_fraction(theta, data: Data, pre: model.Precomputed):
    """Fraction of each pixel's weighted data energy the fit leaves unexplained (P,)."""
    r = model._spectrum(theta, pre) - data.Z
    return jnp.sum(data.w * jnp.abs(r) ** 2, axis=(1, 2)) / jnp.maximum(jnp.sum(data.w * jnp.abs(data.Z) ** 2, axis=(1, 2)), 1e-30)



def refine_normals(theta, data: Data, pre: model.Precomputed, pri: Priors, levels=((0.05, 0.015, 20.0), (0.01, 0.004, 1e9))):
    """Coarse-to-fine continuation of :func:`search_normals` for near-mirror lobes: for each
    ``(radius, sigma, max_frequency)`` of ``levels``, a grid search around the previous level's
    normal with a narrower lobe against more frequencies (the defaults take the wide search's
    grid spacing 0.05 down to 0.002 in the tangent normal, finer than a sigma = 0.004 lobe,
    CRUMPLED's tape, needs)."""
    for radius, sigma, f_max in levels:
        theta = search_normals(theta, data, pre, pri, radius=radius, sigma=sigma, max_frequency=f_max)
    return theta


@jax.jit
def search_lobe(theta, data: Data, pre: model.Precomputed, pri: Priors, sigma_factors=(0.25, 0.5, 1.0, 2.0, 4.0),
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
    best, cost = theta, pixel_costs(theta, data, pre, pri)
    for f in sigma_factors:
        for g in log_gamma_m1:
            q = theta[:, 6:10].at[:, 0].add(jnp.log(f)).at[:, 1].set(g)
            cand, c = best_albedos(q, data, pre, pri)
            better = c < cost
            best, cost = jnp.where(better[:, None], cand.astype(best.dtype), best), jnp.where(better, c, cost)
    return best
