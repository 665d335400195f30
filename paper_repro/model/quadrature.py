r"""Brute-force numerical integration of Eq. (9): the reference for the analytic model (Sec. 6).

:math:`L_j = \int f_0(x)\, g_j(x)\, dx` with :math:`g_j = w\,e^{-i\omega_j^\top x}`: the window is part
of :math:`f_0` here (:func:`paper_repro.model.primal_terms`), so the integral is the plain
Fourier transform of the primal model, computed from pointwise evaluations only.

Two rules:

* :func:`adaptive_spectrum`: each of the five terms of :math:`f_0` (three diffuse, two specular)
  on its own grid, laid out along the principal axes of that term's Gaussian envelope
  (+-9 standard deviations, spacing fine enough for the highest frequency). The trapezoidal
  rule converges spectrally for such integrands: this is the accurate reference.
* :func:`uniform_spectrum`: one uniform grid over the screen plane, the "brute force numerical
  integration" against which the paper claims its speed-up (Sec. 6); its spacing must resolve
  the sharpest lobe.
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from . import diffuse, gaussians as G, image_formation as model, specular
from .emission import MonitorEmission
from ..capture.setup import Setup


def _frame_grid(m, S, omega, radius: float):
    """Nodes (N, 2) and the common quadrature weight of a grid along the axes of N(m, S)."""
    L = G.chol2(S)
    kappa = float(jnp.max(jnp.linalg.norm(jnp.asarray(omega) @ L, axis=-1)))
    h = min(0.5, 2 * np.pi / (kappa + 12.0))
    n = 32 * int(np.ceil((2 * radius / h + 1) / 32))  # few distinct sizes: few recompilations
    u = jnp.linspace(-radius, radius, n)
    U = jnp.stack(jnp.meshgrid(u, u), axis=-1).reshape(-1, 2)
    return m + U @ L.T, jnp.abs(G.det2(L)) * (u[1] - u[0]) ** 2


def _envelopes(theta, p, setup: Setup, emission: MonitorEmission):
    """Means and covariances of the Gaussian envelopes of the five terms of f0 (three diffuse,
    two specular); they only place the quadrature nodes."""
    _, _, sigma, gamma, n = model.unpack(theta)
    x0, d = setup.foot(p)
    we = G.product(G.window_gaussian(setup.aspect), emission.gaussian(x0, d))
    lobes, _ = specular.screen_lobes(
        jnp.asarray(p), n, jnp.asarray(setup.view_direction(p)), sigma, gamma,
        jnp.asarray(setup.T), jnp.asarray(setup.t), jnp.asarray(setup.screen_normal),
    )
    env = []
    for g, count in ((diffuse.inverse_distance4(x0, d), 3), (lobes, 2)):
        prod = G.product(g, we)
        env += [(prod.m[i], prod.S[i]) for i in range(count)]
    return env


@partial(jax.jit, static_argnames=("term", "setup", "emission"))
def _term_transform(x, wq, theta, p, omega, term, setup, emission):
    dif, spec = model.primal_terms(x, theta, p, setup, emission)
    vals = jnp.concatenate([dif, spec], axis=-1)[:, term]
    return wq * (jnp.exp(-1j * (omega @ x.T)) @ vals)


def adaptive_spectrum(theta, p, setup: Setup, omega, emission: MonitorEmission | None = None, radius: float = 9.0):
    """Spectrum (F, 3) of one pixel by term-wise quadrature of Eq. (9) (the accurate reference)."""
    emission = MonitorEmission() if emission is None else emission
    theta, p = jnp.asarray(theta), jnp.asarray(p)
    omega = jnp.asarray(omega, dtype=theta.dtype)
    terms = []
    for i, (m, S) in enumerate(_envelopes(theta, p, setup, emission)):
        x, wq = _frame_grid(m, S, omega, radius)
        terms.append(_term_transform(x, wq, theta, p, omega, i, setup, emission))
    dif, spec = sum(terms[:3]), sum(terms[3:])
    return dif[:, None] * theta[model.A_D] + spec[:, None] * theta[model.A_S]


def uniform_axes(setup: Setup, h: float, half_width: float = 9.0):
    """Node coordinates of a uniform grid of spacing ``h`` over [-X, X] x [-X/a, X/a] (X = 9 window
    standard deviations: the window is below 1e-17 beyond): ``(xs, ys)``."""
    xs = jnp.arange(-half_width, half_width + h / 2, h)
    ys = jnp.arange(-half_width / setup.aspect, half_width / setup.aspect + h / 2, h)
    return xs, ys


@partial(jax.jit, static_argnames=("setup", "emission"))
def _uniform(xs, ys, theta, p, omega, setup, emission):
    X, Y = jnp.meshgrid(xs, ys)  # (Ny, Nx)
    f0 = model.primal(jnp.stack([X, Y], axis=-1), theta, p, setup, emission)  # (Ny, Nx, 3)
    # e^{-i w.x} = e^{-i w_x x} e^{-i w_y y} on a tensor grid: contract x, then y (no (F, N) matrix).
    ex = jnp.exp(-1j * omega[:, 0:1] * xs[None, :])  # (F, Nx)
    ey = jnp.exp(-1j * omega[:, 1:2] * ys[None, :])  # (F, Ny)
    rows = jnp.einsum("fx,yxc->fyc", ex, f0.astype(ex.dtype))
    return (xs[1] - xs[0]) * (ys[1] - ys[0]) * jnp.einsum("fy,fyc->fc", ey, rows)


@partial(jax.jit, static_argnames=("setup", "emission"))
def _uniform_batch(xs, ys, theta, p, omega, setup, emission):
    return jax.vmap(_uniform, in_axes=(None, None, 0, 0, None, None, None))(xs, ys, theta, p, omega, setup, emission)


def uniform_spectrum(theta, p, setup: Setup, omega, h: float, emission: MonitorEmission | None = None):
    """Spectrum (F, 3) of one pixel (``theta`` (10,), ``p`` (3,)), or (P, F, 3) of a batch, by the
    trapezoidal rule on a uniform screen grid of spacing ``h``: the brute-force integration of
    Eq. (9) (its cost grows as 1/h^2)."""
    emission = MonitorEmission() if emission is None else emission
    theta = jnp.asarray(theta)
    xs, ys = (v.astype(theta.dtype) for v in uniform_axes(setup, h))
    args = (xs, ys, theta, jnp.asarray(p, dtype=theta.dtype), jnp.asarray(omega, dtype=theta.dtype), setup, emission)
    return _uniform(*args) if theta.ndim == 1 else _uniform_batch(*args)
