r"""The Beckmann microfacet lobe against App. C's half-vector Gaussian: the factor between them,
and App. C's screen lobe corrected towards the microfacet lobe where the measurements see it.

A Cook-Torrance lobe with a normalised distribution :math:`D` (Beckmann: :math:`(n^\top h)^4 D(h)`
is the density :math:`g(y)` over the half-vector plane, :math:`y = \tan\theta_h`; Walter et al.
2007, Eq. 25), Smith shadowing :math:`G = G_1(\omega_i)G_1(\omega_o)` and Fresnel :math:`F`
reflects, per unit solid angle of incident light,

.. math::  f_s\,(n^\top\omega_i)\,d\omega_i = \frac{F D G}{4\,(n^\top\omega_o)}\,d\omega_i
           = g(y)\,dy\;\underbrace{\frac{F(\omega_i^\top h)}{F(n^\top\omega_o)}\,
             \frac{G\,(\omega_i^\top h)}{(n^\top h)(n^\top\omega_o)}}_{M}\,F(n^\top\omega_o),

using :math:`d\omega_h/d\omega_i = 1/(4\,\omega_i^\top h)` and :math:`d\omega_h = (n^\top h)^3 dy`.
App. C keeps only :math:`g(y)\,dy` (then linearises :math:`y(x)` at the mirror point :math:`x^*`;
:mod:`paper_repro.model.specular`) and the paper's Sec. 5.2 the Fresnel factor at the mirror
configuration. :math:`M(x^*) = G_1(n^\top\omega_o)^2`, and across a wide lobe :math:`M` and the
Jacobian :math:`|\det\partial y/\partial x|` vary to first order in :math:`x - x^*`.

**The correction** (:func:`corrected_product`). What the measurements see of a lobe is its
product with the window and emission :math:`N_{WE}` (Eq. 11); for a wide lobe that is a patch of
its flank, far from :math:`x^*` in the lobe's own standard deviations, where neither App. C's
linearised :math:`y(x)` nor :math:`M \approx M(x^*)` holds. So App. C's product
:math:`N_{S,l}N_{WE}` (mean :math:`m`, covariance :math:`S`) is replaced by the Gaussian with the
integral, mean and covariance of :math:`R\,N_{S,l}N_{WE}`, :math:`R = E/N_{S,l}` the ratio of the
exact microfacet lobe per unit screen area (:func:`log_lobe`; exact :math:`y(x)`, shadowing, the
half-vector terms and Fresnel across the lobe) to App. C's screen Gaussian, its moments taken by
Gauss-Hermite quadrature along the product's axes (:data:`MOMENT_ORDER` nodes per axis). The lobe
keeps the closed-form transform of Eq. 11; :math:`R > 0`, so the covariance stays positive
definite. Smith's :math:`G_1` for Beckmann is Walter et al. 2007's rational approximation (their
Eq. 27) at roughness :math:`m_l = \sqrt2\sigma_l` per lobe; :math:`F` is Schlick's with
:math:`F_0 = 0.06` (:mod:`paper_repro.model.fresnel`), or, given the material's index
:math:`\eta` (``FitConfig.ior``, this project's), the exact dielectric's, or for a metal
(``FitConfig.metal``, this project's) Schlick's at the grey :math:`F_0 = 0.7`
(:func:`paper_repro.model.fresnel.ratio`).

**GGX** (:data:`paper_repro.model.specular.GGX`). Each of the four Gaussians that stand for a GGX
lobe of roughness :math:`\alpha_l` is corrected alike, its :math:`D` the Gaussian's density over the
half-vector plane and its shadowing GGX's exact Smith term at :math:`\alpha_l` (Walter et al. 2007,
Eq. 34): :class:`~paper_repro.model.specular.LobeMixture` says which, per lobe.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from . import fresnel, gaussians as G, specular

MOMENT_ORDER = 3
"""Gauss-Hermite nodes per axis of :func:`corrected_product`'s moments (this project's setting)."""


def smith_g1(cos_v, m):
    r"""Smith's masking :math:`G_1` of a Beckmann surface of roughness ``m`` for a direction at
    cosine ``cos_v`` to the normal: Walter et al. 2007, Eq. 27 (rational approximation),
    :math:`a = 1/(m\tan\theta_v)`, :math:`G_1 = (3.535a + 2.181a^2)/(1 + 2.276a + 2.577a^2)` for
    :math:`a < 1.6`, else 1.

    >>> float(smith_g1(1.0, 0.1)), round(float(smith_g1(0.2, 0.5)), 4)
    (1.0, 0.766)
    """
    cos_v = jnp.clip(jnp.asarray(cos_v), 1e-6, 1.0)
    a = cos_v / (m * jnp.sqrt(jnp.maximum(1.0 - cos_v**2, 1e-24)))
    g = (3.535 * a + 2.181 * a**2) / (1.0 + 2.276 * a + 2.577 * a**2)
    return jnp.where(a < 1.6, g, 1.0)


def smith_g1_ggx(cos_v, alpha):
    r"""Smith's masking :math:`G_1` of a GGX surface of roughness ``alpha`` for a direction at cosine
    ``cos_v`` to the normal, exact: Walter et al. 2007, Eq. 34,
    :math:`G_1 = 2/(1 + \sqrt{1 + \alpha^2\tan^2\theta_v})`.

    >>> float(smith_g1_ggx(1.0, 0.1)), round(float(smith_g1_ggx(0.2, 0.5)), 4)
    (1.0, 0.5486)
    """
    cos_v = jnp.clip(jnp.asarray(cos_v), 1e-6, 1.0)
    tan2 = (1.0 - cos_v**2) / cos_v**2
    return 2.0 / (1.0 + jnp.sqrt(1.0 + alpha**2 * tan2))


def shadowing(cos_i, cos_o, roughness, ggx: bool = False):
    r"""Smith's :math:`G = G_1(\cos_i)G_1(\cos_o)` at ``roughness``: Beckmann's (:func:`smith_g1`), or
    GGX's (:func:`smith_g1_ggx`) with ``ggx``."""
    g1 = smith_g1_ggx if ggx else smith_g1
    return g1(cos_i, roughness) * g1(cos_o, roughness)


def factor(cos_i, cos_o, cos_d, cos_h, m, ggx: bool = False):
    r""":math:`M` without its Fresnel ratio (module doc): :math:`G_1(\cos_i)G_1(\cos_o)\,
    \cos_d / (\cos_h \cos_o)`, with :math:`\cos_d = \omega_i^\top h`, :math:`\cos_h = n^\top h`; what
    turns App. C's normalised half-vector density into a microfacet lobe (1 at the mirror point of an
    unshadowed lobe); Smith's term Beckmann's at roughness ``m``, or GGX's with ``ggx`` (:func:`shadowing`).

    >>> float(factor(0.8, 0.8, 0.8, 1.0, 0.05))
    1.0
    """
    return shadowing(cos_i, cos_o, m, ggx) * cos_d / (cos_h * cos_o)


def log_lobe(x, p, n, omega_o, sigma_l, T, t, screen_normal, roughness=None, ggx: bool = False, eta=0.0, f0=fresnel.F0):
    r""":math:`\log E(x)` of one microfacet lobe of width ``sigma_l`` (module doc) at screen points ``x``
    (..., 2): the lobe's reflected fraction per unit screen area, per unit lobe albedo and
    relative to the Fresnel factor at the mirror configuration,

    .. math::  E = \frac{D\,G\,F(\omega_i^\top h)}{4\,(n^\top\omega_o)\,F(n^\top\omega_o)}\,\frac{d}{|X - p|^3},
               \qquad D = \frac{\mathcal N(y; 0, \sigma_l^2 I)}{(n^\top h)^4},

    :math:`d/|X-p|^3` turning screen area into solid angle (:math:`d` the point's distance to the
    screen plane). ``p``, ``n``, ``omega_o`` (..., 3) broadcast against ``x``; ``T`` (3, 2), ``t``,
    ``screen_normal`` (3,) the screen frame; Smith's term at ``roughness`` (default
    :math:`\sqrt2\sigma_l`, the Beckmann lobe's), GGX's with ``ggx`` (:func:`shadowing`); :math:`F`
    Schlick's at ``f0``, or the exact dielectric's of index ``eta`` > 0 (:func:`paper_repro.model.fresnel.ratio`)."""
    # written per component (no size-3 trailing axes), one logarithm per point
    x0, x1 = x[..., 0], x[..., 1]
    v = [x0 * T[c, 0] + x1 * T[c, 1] + (t[c] - p[..., c]) for c in range(3)]
    D2 = v[0] ** 2 + v[1] ** 2 + v[2] ** 2
    inv_D = jax.lax.rsqrt(D2)
    H = [v[c] * inv_D + omega_o[..., c] for c in range(3)]
    Hn = jnp.maximum(H[0] * n[..., 0] + H[1] * n[..., 1] + H[2] * n[..., 2], 1e-6)
    H2 = H[0] ** 2 + H[1] ** 2 + H[2] ** 2
    t2 = sum((H[c] - Hn * n[..., c]) ** 2 for c in range(3)) / Hn**2  # |y|^2 = tan^2 theta_h, without cancellation
    cos_d = 0.5 * jnp.sqrt(H2)  # w_i . h = |H| / 2
    cos_i = jnp.maximum((v[0] * n[..., 0] + v[1] * n[..., 1] + v[2] * n[..., 2]) * inv_D, 1e-6)
    cos_o = jnp.clip(jnp.sum(n * omega_o, axis=-1), 1e-6, 1.0)
    m = jnp.sqrt(2.0) * sigma_l if roughness is None else roughness
    d = jnp.sum((p - t) * screen_normal, axis=-1)
    # D = N(y; 0, s^2) / cos_h^4 with cos_h^2 = Hn^2 / H2; d / |X - p|^3 = d inv_D^3
    pre = (shadowing(cos_i, cos_o, m, ggx) * fresnel.ratio(cos_d, cos_o, eta, f0) / (4.0 * cos_o)
           * d * inv_D**3 * (H2 / Hn**2) ** 2 / (2.0 * jnp.pi * sigma_l**2))
    return -0.5 * t2 / sigma_l**2 + jnp.log(pre)


def corrected_product(log_c, m, S, lobes: G.Gaussian, p, n, omega_o, sigma_l, T, t, screen_normal, strength,
                      mixture: specular.LobeMixture = specular.BECKMANN, order: int = MOMENT_ORDER, eta=0.0, f0=fresnel.F0):
    r"""The product :math:`N_{S,l}N_{WE}` = ``(log_c, m, S)`` (batch (..., K), from
    :func:`paper_repro.model.gaussians.log_product`) with App. C's lobe ``lobes`` replaced by the
    microfacet lobe (module doc): the Gaussian ``(log_c', m', S')`` with the integral, mean and
    covariance of :math:`R\,N_{S,l}N_{WE}`, by Gauss-Hermite quadrature of ``order`` x ``order`` nodes
    along the product's axes.

    ``p``, ``n``, ``omega_o`` broadcast against the lobes' batch; ``sigma_l`` (..., K) the lobes'
    widths; ``mixture`` their weights and shadowing (:class:`~paper_repro.model.specular.LobeMixture`);
    ``strength`` (traced scalar): 0 returns the product unchanged, 1 corrected; ``eta``, ``f0``: the
    Fresnel law's (:func:`log_lobe`)."""
    return jax.lax.cond(strength > 0, lambda: _moments(log_c, m, S, lobes, p, n, omega_o, sigma_l, T, t, screen_normal, mixture, order, eta, f0),
                        lambda: (log_c, m, S))


def _moments(log_c, m, S, lobes, p, n, omega_o, sigma_l, T, t, screen_normal, mixture, order, eta, f0):
    u, w = np.polynomial.hermite_e.hermegauss(order)
    U = np.stack(np.meshgrid(u, u, indexing="ij"), -1).reshape(-1, 2).astype(np.float64)
    W = np.outer(w, w).reshape(-1) / np.sum(w) ** 2
    L = G.chol2(S)  # (..., 2, 2)
    X = m[..., None, :] + jnp.einsum("...ij,kj->...ki", L, jnp.asarray(U, m.dtype))  # (..., K, 2)
    expand = lambda v: jnp.asarray(v)[..., None, :]
    lob_k = G.Gaussian(lobes.c[..., None], expand(lobes.m), lobes.S[..., None, :, :])
    weight, shadow = (jnp.asarray(v, m.dtype)[:, None] for v in (mixture.weight, mixture.shadow))  # (K, 1)
    log_rk = (log_lobe(X, expand(p), expand(n), expand(omega_o), sigma_l[..., None], T, t, screen_normal,
                       shadow * sigma_l[..., None], mixture.ggx, eta, f0) + jnp.log(weight)
              - (jnp.log(lob_k.c) - 0.5 * G.quad2(G.inv2(lob_k.S), X - lob_k.m)))
    shift = jnp.max(log_rk, axis=-1, keepdims=True)  # weights relative to the largest: no overflow
    rk = jnp.exp(log_rk - shift) * jnp.asarray(W, m.dtype)
    w0 = jnp.sum(rk, axis=-1)
    mean = jnp.einsum("...k,...ki->...i", rk, X) / w0[..., None]
    d = X - mean[..., None, :]
    cov = jnp.einsum("...k,...ki,...kj->...ij", rk, d, d) / w0[..., None, None]
    cov = 0.5 * (cov + jnp.swapaxes(cov, -1, -2))
    # the product's integral 2 pi c sqrt(det S) times E[R]; as a Gaussian of covariance cov
    return log_c + jnp.log(w0) + shift[..., 0] + 0.5 * jnp.log(G.det2(S) / G.det2(cov)), mean, cov
