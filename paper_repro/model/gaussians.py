r"""Closed-form algebra of 2-D Gaussians on the screen plane (paper Sec. 6).

Everything the image formation model needs reduces to three operations on
unnormalised Gaussians

.. math::  G(x) = c \exp\!\big(-\tfrac12 (x-m)^\top S^{-1} (x-m)\big),

kept as a :class:`Gaussian` ``(c, m, S)`` with *covariance* ``S``:

* the product of two Gaussians is a Gaussian (used for :math:`N_{DWE,k}`,
  :math:`N_{WE}` and the specular lobes times :math:`N_{WE}`);
* the Fourier transform, with the paper's convention
  :math:`\hat f(\omega) = \int f(x) e^{-i\omega^\top x} dx` (Eq. 4-5),
  :math:`\widehat G(\omega) = 2\pi c \sqrt{\det S}\, e^{-i\omega^\top m - \omega^\top S\omega/2}`;
* the transform of an affine function times a Gaussian (the rule behind Eq. 12),
  :math:`\mathcal F[(a^\top x + b) G](\omega) = (a^\top(m - i S\omega) + b)\,\widehat G(\omega)`,
  which follows from :math:`\mathcal F[x G] = i\nabla_\omega \widehat G`.

All 2x2 inverses and determinants are written out by hand: batched
``jnp.linalg.inv``/``det`` inside ``vmap(jacfwd(...))`` hung on JAX 0.10 CPUs
(docs/conventions.md, "Known traps"), and the closed forms are faster anyway.
Arrays broadcast over any leading batch shape ``...``.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Complex, Float

TWO_PI = 2.0 * jnp.pi


class Gaussian(NamedTuple):
    r"""An unnormalised 2-D Gaussian :math:`c\,\exp(-\frac12 (x-m)^\top S^{-1}(x-m))`.

    A NamedTuple, hence a JAX pytree: it passes through ``jit`` and ``vmap``.
    """

    c: Float[Array, "..."]
    m: Float[Array, "... 2"]
    S: Float[Array, "... 2 2"]


# --- hand-written 2x2 algebra ------------------------------------------------


def det2(A: Float[ArrayLike, "... 2 2"]) -> Float[Array, "..."]:
    """Determinant of a batch of 2x2 matrices."""
    A = jnp.asarray(A)
    return A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] * A[..., 1, 0]


def inv2(A: Float[ArrayLike, "... 2 2"]) -> Float[Array, "... 2 2"]:
    """Inverse of a batch of 2x2 matrices by the adjugate formula."""
    A = jnp.asarray(A)
    adj = jnp.stack(
        [
            jnp.stack([A[..., 1, 1], -A[..., 0, 1]], axis=-1),
            jnp.stack([-A[..., 1, 0], A[..., 0, 0]], axis=-1),
        ],
        axis=-2,
    )
    return adj / det2(A)[..., None, None]


def chol2(S: Float[ArrayLike, "... 2 2"]) -> Float[Array, "... 2 2"]:
    """Lower Cholesky factors :math:`L L^\top = S` of a batch of 2x2 covariances."""
    S = jnp.asarray(S)
    a = jnp.sqrt(S[..., 0, 0])
    b = S[..., 1, 0] / a
    c = jnp.sqrt(jnp.maximum(S[..., 1, 1] - b**2, 0.0))
    z = jnp.zeros_like(a)
    return jnp.stack([jnp.stack([a, z], -1), jnp.stack([b, c], -1)], -2)


def matvec2(A: Float[ArrayLike, "... 2 2"], v: Float[ArrayLike, "... 2"]) -> Float[Array, "... 2"]:
    """``A @ v`` for batches of 2x2 matrices and 2-vectors."""
    A, v = jnp.asarray(A), jnp.asarray(v)
    return jnp.stack(
        [A[..., 0, 0] * v[..., 0] + A[..., 0, 1] * v[..., 1], A[..., 1, 0] * v[..., 0] + A[..., 1, 1] * v[..., 1]],
        axis=-1,
    )


def quad2(A: Float[ArrayLike, "... 2 2"], v: Float[ArrayLike, "... 2"]) -> Float[Array, "..."]:
    """The quadratic form ``v^T A v``."""
    v = jnp.asarray(v)
    return jnp.sum(v * matvec2(A, v), axis=-1)


def diag2(a: Float[ArrayLike, "..."], b: Float[ArrayLike, "..."]) -> Float[Array, "... 2 2"]:
    """A batch of diagonal 2x2 matrices ``diag(a, b)``."""
    a, b = jnp.asarray(a), jnp.asarray(b)
    dt = jnp.promote_types(jnp.result_type(a, b), jnp.float32)
    a, b = jnp.broadcast_arrays(a.astype(dt), b.astype(dt))
    z = jnp.zeros_like(a)
    return jnp.stack([jnp.stack([a, z], -1), jnp.stack([z, b], -1)], -2)


# --- Gaussians ----------------------------------------------------------------


def expand(g: Gaussian) -> Gaussian:
    """Insert a trailing batch axis (before the event axes): batch ``(...)`` becomes ``(..., 1)``."""
    return Gaussian(jnp.asarray(g.c)[..., None], jnp.asarray(g.m)[..., None, :], jnp.asarray(g.S)[..., None, :, :])


def normalized(m: Float[ArrayLike, "... 2"], S: Float[ArrayLike, "... 2 2"], weight: ArrayLike = 1.0) -> Gaussian:
    r"""``weight`` times the normal density :math:`\mathcal N(x; m, S)`, which integrates to ``weight``."""
    S = jnp.asarray(S)
    c = jnp.asarray(weight) / (TWO_PI * jnp.sqrt(det2(S)))
    return Gaussian(c, jnp.asarray(m), S)


def evaluate(g: Gaussian, x: Float[ArrayLike, "... 2"]) -> Float[Array, "..."]:
    """Evaluate ``g`` at points ``x`` (primal domain); batch shapes broadcast."""
    r = jnp.asarray(x) - g.m
    return g.c * jnp.exp(-0.5 * quad2(inv2(g.S), r))


def log_product(g1: Gaussian, g2: Gaussian):
    r"""The product of two Gaussians (positive ``c``) as ``(log c, m, S)`` (Sec. 6, "closedness
    under multiplication"). With :math:`\Sigma = S_1 + S_2`:
    :math:`S = S_1 \Sigma^{-1} S_2`, :math:`m = S_2\Sigma^{-1} m_1 + S_1\Sigma^{-1} m_2`,
    :math:`\log c = \log c_1 + \log c_2 - \frac12 (m_1-m_2)^\top \Sigma^{-1} (m_1-m_2)`.
    This form never subtracts large quadratic terms, so it stays accurate in float32 for very
    narrow lobes (sigma = 0.004) next to the wide window; the log keeps far-off products finite.
    """
    Sinv = inv2(g1.S + g2.S)
    S = g1.S @ Sinv @ g2.S
    S = 0.5 * (S + jnp.swapaxes(S, -1, -2))
    m = matvec2(g2.S @ Sinv, g1.m) + matvec2(g1.S @ Sinv, g2.m)
    log_c = jnp.log(g1.c) + jnp.log(g2.c) - 0.5 * quad2(Sinv, g1.m - g2.m)
    return log_c, m, S


def product(g1: Gaussian, g2: Gaussian) -> Gaussian:
    """The product of two Gaussians with positive ``c``, itself a Gaussian (see :func:`log_product`)."""
    log_c, m, S = log_product(g1, g2)
    return Gaussian(jnp.exp(log_c), m, S)


def integral(g: Gaussian) -> Float[Array, "..."]:
    r"""The integral of ``g`` over the plane, :math:`2\pi c\sqrt{\det S}` (= its transform at 0)."""
    return TWO_PI * g.c * jnp.sqrt(det2(g.S))


def fourier(g: Gaussian, omega: Float[ArrayLike, "F 2"]) -> Complex[Array, "... F"]:
    r"""Fourier transform :math:`\widehat G(\omega) = 2\pi c\sqrt{\det S}\,e^{-i\omega^\top m - \omega^\top S\omega/2}`.

    Evaluated at every frequency of ``omega`` (shape ``(F, 2)``); the result has
    the Gaussian's batch shape followed by ``F``.
    """
    omega = jnp.asarray(omega, dtype=g.m.dtype)
    phase = jnp.einsum("...i,fi->...f", g.m, omega)
    spread = jnp.einsum("fi,...ij,fj->...f", omega, g.S, omega)
    return (integral(g)[..., None] * jnp.exp(-0.5 * spread)) * jnp.exp(-1j * phase)


def affine_fourier(
    a: Float[ArrayLike, "... 2"], b: Float[ArrayLike, "..."], g: Gaussian, omega: Float[ArrayLike, "F 2"]
) -> Complex[Array, "... F"]:
    r"""Fourier transform of :math:`(a^\top x + b)\,G(x)` (the rule behind Eq. 12):
    :math:`\big(a^\top(m - iS\omega) + b\big)\,\widehat G(\omega)`."""
    omega = jnp.asarray(omega, dtype=g.m.dtype)
    a = jnp.asarray(a)
    am = jnp.sum(a * g.m, axis=-1)[..., None]
    aSw = jnp.einsum("...i,...ij,fj->...f", a, g.S, omega)
    return (am - 1j * aSw + jnp.asarray(b)[..., None]) * fourier(g, omega)


def window_gaussian(aspect: float) -> Gaussian:
    r"""The window :math:`w = N_W` as a Gaussian: peak 1, mean 0, :math:`\Sigma_W = \mathrm{diag}(1, 1/a^2)` (Sec. 4.3)."""
    return Gaussian(np.float64(1.0), np.zeros(2), np.diag([1.0, 1.0 / aspect**2]))
