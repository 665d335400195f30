r"""The diffuse lobe: Lambert over the screen, 1/D^4 as three Gaussians (paper Sec. 5.1, App. B).

A Lambertian point of albedo :math:`a_d` reflects, per unit screen area (Eq. 7),

.. math::  \rho_d(x; p, n) = \frac{d(p)}{\pi D(x;p)^4}\,[n^\top T x + n^\top (t - p)],

the two cosines and the inverse-square law folded into :math:`1/D^4`. Writing
:math:`D^2 = |x - x_0|^2 + d^2`, :math:`1/D^4 = d^{-4} U((x - x_0)/d)` with the prototype
:math:`U(x) = 1/(x^\top x + 1)^2`, approximated by three zero-mean normalised Gaussians
:math:`U \approx \sum_k \alpha_k \mathcal N(x; 0, s_k^2 I)` (App. B; :math:`U(0) = 1`). Hence

.. math::  1/D^4 \approx d^{-2} \sum_k \alpha_k \mathcal N(x; x_0, d^2 s_k^2 I)
           =: \sum_k N_{D,k}(x; p)

and Eq. (8): :math:`\rho_d' = A(x; p, n) \sum_k N_{D,k}(x; p)` with the affine factor
:math:`A(x; p, n) = \frac{d}{\pi}[n^\top T x + n^\top(t - p)]`.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
from scipy.optimize import least_squares

from . import gaussians as G

APPENDIX_B_ALPHA = (1.0391, 1.5027, 0.4583)
"""Mixing coefficients alpha_U,k printed in App. B."""

APPENDIX_B_S = (1.5617, 0.7138, 0.3975)
"""Standard deviations s_k (Sigma_U,k = s_k^2 I) printed in App. B."""


def prototype(r2):
    r"""The prototype :math:`U(x) = 1/(x^\top x + 1)^2` as a function of :math:`r^2 = x^\top x` (App. B)."""
    return 1.0 / (np.asarray(r2) + 1.0) ** 2


def mixture(r2, alpha=APPENDIX_B_ALPHA, s=APPENDIX_B_S):
    r""":math:`\sum_k \alpha_k \mathcal N(x; 0, s_k^2 I)` at :math:`r^2 = x^\top x` (App. B)."""
    r2 = np.asarray(r2, dtype=np.float64)[..., None]
    alpha, s = np.asarray(alpha), np.asarray(s)
    return np.sum(alpha * np.exp(-0.5 * r2 / s**2) / (2 * np.pi * s**2), axis=-1)


def fit_prototype(r_max: float = 10.0, n: int = 4001) -> tuple[np.ndarray, np.ndarray]:
    r"""Fit three normalised Gaussians to :math:`U` by least squares on its radial profile,
    :math:`r \in [0, r_{max}]` uniformly (App. B). Returns ``(alpha, s)`` sorted by decreasing ``s``.

    This reproduces App. B's constants to within 0.7% (see ``tests/model/test_diffuse.py``).
    """
    r = np.linspace(0.0, r_max, n)
    target = prototype(r**2)

    def residual(q):
        return mixture(r**2, q[:3], np.exp(q[3:])) - target

    q0 = np.r_[1.0, 1.0, 1.0, np.log([2.0, 1.0, 0.5])]
    q = least_squares(residual, q0, x_scale="jac", xtol=1e-14, ftol=1e-14, gtol=1e-14).x
    alpha, s = q[:3], np.exp(q[3:])
    order = np.argsort(-s)
    return alpha[order], s[order]


def inverse_distance4(x0, d, alpha=APPENDIX_B_ALPHA, s=APPENDIX_B_S) -> G.Gaussian:
    r"""The three Gaussians :math:`N_{D,k}(x; p)` with :math:`\sum_k N_{D,k} \approx 1/D(x;p)^4` (App. B).

    Weights :math:`\alpha_k / d^2`, means :math:`x_0`, covariances :math:`d^2 s_k^2 I`.
    ``x0``: (..., 2), ``d``: (...); the result has batch shape (..., 3).
    """
    x0, d = jnp.asarray(x0), jnp.asarray(d)
    alpha, s = jnp.asarray(alpha, dtype=x0.dtype), jnp.asarray(s, dtype=x0.dtype)
    var = (d[..., None] * s) ** 2  # (..., 3)
    S = G.diag2(var, var)
    m = jnp.broadcast_to(x0[..., None, :], var.shape + (2,))
    return G.normalized(m, S, alpha / d[..., None] ** 2)


def affine_factor(n, p, T, t, d):
    r"""Coefficients of :math:`A(x; p, n) = a^\top x + b` (Eq. 8):
    :math:`a = \frac{d}{\pi} T^\top n`, :math:`b = \frac{d}{\pi} n^\top (t - p)`.

    ``n``, ``p``: (..., 3) (``n`` a unit normal); ``d``: (...). Returns ``a`` (..., 2), ``b`` (...).
    """
    n, p, T, t, d = (jnp.asarray(v) for v in (n, p, T, t, d))
    a = (d / jnp.pi)[..., None] * (n @ T)
    b = d / jnp.pi * jnp.sum(n * (t - p), axis=-1)
    return a, b


def rho_d_exact(x, p, n, T, t, d):
    r"""The exact Lambertian screen lobe :math:`\rho_d` of Eq. (7) (unclamped, like the model),
    evaluated directly from the distance :math:`D(x; p)`. ``x``: (..., 2); ``p``, ``n``: (3,)."""
    X = np.asarray(x) @ np.asarray(T).T + np.asarray(t)
    D2 = np.sum((X - np.asarray(p)) ** 2, axis=-1)
    return d / (np.pi * D2**2) * ((X - np.asarray(p)) @ np.asarray(n))
