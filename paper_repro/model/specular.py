r"""The specular lobe: two Gaussians in the half-vector plane, mapped onto the screen (Sec. 5.2, App. C).

In the plane :math:`\Pi_{p,n}` orthogonal to the unit normal :math:`n` at unit distance
from :math:`p`, the half vector :math:`h` has coordinates :math:`y = B^\top h / (n^\top h)`
(:math:`B` an orthonormal tangent basis of :math:`n`). The microfacet lobe there is the
average of two normalised isotropic Gaussians of standard deviations

.. math::  \sigma_1 = c\sigma/\gamma,\quad \sigma_2 = c\sigma\gamma,\quad
           c = \sqrt{2/(\gamma^{-2} + \gamma^2)},

so that the mixture's standard deviation stays :math:`\sigma` (App. C); :math:`\gamma = 1`
is a single Gaussian, larger :math:`\gamma` a pointier, heavier-tailed lobe. For small
half-angles :math:`(h^\top n)^\alpha \approx e^{-\alpha |y|^2/2}`, so the Blinn exponent is
:math:`\alpha = \sigma^{-2}` (Sec. 5.2).

The screen point :math:`x` maps to :math:`y` through the incident direction
:math:`\omega_i = (X(x) - p)/D` and :math:`H = \omega_i + \omega_o`. At the mirror point
:math:`x^*` (:math:`h = n`, :math:`\omega_i = r = 2(n^\top\omega_o)n - \omega_o`) the map is
linearised (App. C): with :math:`D^*` the distance to :math:`X(x^*)`,

.. math::  \frac{\partial y}{\partial x}\Big|_{x^*} = J = \frac{B^\top (I - r r^\top)\, T}{2 D^* (n^\top\omega_o)},
           \qquad J^\top J = \frac{T^\top (I - rr^\top)(I - nn^\top)(I - rr^\top) T}{4 D^{*2} (n^\top \omega_o)^2},

(:math:`B` drops out since :math:`BB^\top = I - nn^\top`). Pulled back through this affine
map each lobe stays a *normalised* Gaussian on the screen, mean :math:`x^*`, covariance
:math:`\sigma_l^2 (J^\top J)^{-1}`, weight 1/2: the specular albedo :math:`a_s` is the fraction
of the incident light in the lobe (docs/conventions.md).

**Lobe mixtures** (:class:`LobeMixture`). The pair above is one case of a lobe made of :math:`K`
normalised Gaussians of widths :math:`\sigma_k = c\sigma\gamma^{e_k} r_k` and weights
:math:`w_k` (:func:`component_widths`): App. C's pair is :math:`e = (-1, 1)`, :math:`r = (1, 1)`,
:math:`w = (\frac12, \frac12)` (:data:`BECKMANN`). This project's GGX lobe (:data:`GGX`) makes each
of the pair's two lobes a Trowbridge-Reitz (GGX) lobe of roughness :math:`\alpha_l = \sqrt2\sigma_l`
(the simulator's convention, :mod:`paper_repro.simulate.brdf`), whose slope density
:math:`g_\alpha(y) = 1/(\pi\alpha^2(1 + |y|^2/\alpha^2)^2)` (Walter et al. 2007, Eq. 33 over the
half-vector plane) has no variance and no Gaussian transform; it is replaced by the four Gaussians
:data:`GGX_SCALES`, :data:`GGX_WEIGHTS` of widths :math:`\rho_j\alpha` closest to it in the
:math:`L^1` norm over the plane (0.0193, against 0.36 for the best single Gaussian), so that the
lobe keeps the closed-form transforms of Eq. 11.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from . import gaussians as G
from ._checks import require


@jax.tree_util.register_dataclass
@dataclass(frozen=True, eq=False)
class LobeMixture:
    r"""A specular lobe as :math:`K` normalised Gaussians in the half-vector plane (module doc):
    component :math:`k` has width :math:`c\sigma\gamma^{e_k} r_k` (``exponent`` :math:`e_k`,
    ``scale`` :math:`r_k`), weight ``weight`` :math:`w_k` (they sum to 1) and Smith shadowing of
    roughness ``shadow`` :math:`\times` its width, Beckmann's or, with ``ggx``, GGX's
    (:func:`paper_repro.model.microfacet.shadowing`). A JAX pytree: the arrays (K,) are traced,
    ``ggx`` is static (one compiled program per kind of shadowing and :math:`K`)."""

    exponent: np.ndarray
    scale: np.ndarray
    weight: np.ndarray
    shadow: np.ndarray
    ggx: bool = dataclasses.field(default=False, metadata=dict(static=True))

    def cast(self, dtype) -> "LobeMixture":
        """The same mixture with its arrays as JAX arrays of ``dtype``."""
        return dataclasses.replace(self, **{f: jnp.asarray(getattr(self, f), dtype) for f in ("exponent", "scale", "weight", "shadow")})


GGX_SCALES = (0.4424, 0.7974, 1.5832, 3.9173)
r"""Widths :math:`\rho_j` (in units of :math:`\alpha`) of the four Gaussians closest in :math:`L^1` to
GGX's slope density of roughness :math:`\alpha` (module doc; this project's fit, Nelder-Mead on the
radial density; ``tests/model/test_specular.py`` measures the distance)."""

GGX_WEIGHTS = (0.2270, 0.4480, 0.2514, 0.0736)
"""Weights of the four Gaussians of :data:`GGX_SCALES` (they sum to 1)."""

BECKMANN = LobeMixture(np.array([-1.0, 1.0]), np.ones(2), np.full(2, 0.5), np.full(2, np.sqrt(2.0)))
r"""App. C's pair: two Gaussians :math:`c\sigma/\gamma`, :math:`c\sigma\gamma` of weight 1/2, each a
Beckmann lobe of roughness :math:`\sqrt2\sigma_l` (:mod:`paper_repro.model.microfacet`)."""

GGX = LobeMixture(np.repeat([-1.0, 1.0], 4), np.tile(np.sqrt(2.0) * np.array(GGX_SCALES), 2),
                  np.tile(0.5 * np.array(GGX_WEIGHTS), 2), np.tile(1.0 / np.array(GGX_SCALES), 2), ggx=True)
r"""App. C's pair with each lobe a GGX lobe of roughness :math:`\alpha_l = \sqrt2\sigma_l` drawn as
the four Gaussians of :data:`GGX_SCALES` (widths :math:`\sqrt2\rho_j\sigma_l`), shadowed by GGX's
Smith term at :math:`\alpha_l`: eight Gaussians (module doc)."""


def component_widths(sigma, gamma, mixture: LobeMixture = BECKMANN):
    r"""Widths :math:`c\sigma\gamma^{e_k} r_k` (..., K) of a :class:`LobeMixture`'s Gaussians;
    :data:`BECKMANN`'s are :func:`kurtosis_widths`.

    >>> [round(float(v), 4) for v in component_widths(0.1, 1.0, GGX)[:4]]
    [0.0626, 0.1128, 0.2239, 0.554]
    """
    s1, s2 = kurtosis_widths(sigma, gamma)
    xp = jnp if isinstance(s1, jax.Array) else np
    e, r = (xp.asarray(v, dtype=s1.dtype) for v in (mixture.exponent, mixture.scale))
    return xp.where(e < 0, s1[..., None], s2[..., None]) * r


def kurtosis_widths(sigma, gamma):
    r"""Standard deviations :math:`(c\sigma/\gamma,\ c\sigma\gamma)` of the two lobes (App. C).

    The mixture :math:`\frac12[\mathcal N(0,\sigma_1^2 I) + \mathcal N(0, \sigma_2^2 I)]` has
    per-axis variance :math:`(\sigma_1^2 + \sigma_2^2)/2 = \sigma^2`.
    """
    xp = jnp if isinstance(sigma, jax.Array) or isinstance(gamma, jax.Array) else np  # numpy in, numpy out
    sigma, gamma = xp.asarray(sigma, dtype=None if xp is jnp else float), xp.asarray(gamma, dtype=None if xp is jnp else float)
    require(sigma > 0, "glossiness sigma must be > 0", sigma)
    require(gamma >= 1, "kurtosis gamma must be >= 1", gamma)
    c = xp.sqrt(2.0 / (gamma**-2 + gamma**2))
    return c * sigma / gamma, c * sigma * gamma


def blinn_exponent(sigma):
    r"""Blinn exponent :math:`\alpha = \sigma^{-2}` of glossiness ``sigma`` (Sec. 5.2)."""
    return jnp.asarray(sigma) ** -2


def reflect(omega_o, n):
    """Mirror direction r = 2 (n.w_o) n - w_o of the unit view direction about the unit normal."""
    return 2.0 * jnp.sum(n * omega_o, axis=-1, keepdims=True) * n - omega_o


def mirror_point(p, n, omega_o, T, t, screen_normal):
    r"""Screen coordinates :math:`x^*` where the mirror ray of :math:`p` meets the screen plane,
    the distance :math:`D^*` to it, the mirror direction :math:`r`, and ``hits`` (the ray runs towards
    the screen's front side). Where it misses, :math:`D^*` is set to 1 so that values stay finite."""
    r = reflect(omega_o, n)
    d = jnp.sum((p - t) * screen_normal, axis=-1)
    approach = -jnp.sum(r * screen_normal, axis=-1)
    hits = approach > 1e-6
    D = jnp.where(hits, d / jnp.where(hits, approach, 1.0), 1.0)
    X = p + D[..., None] * r
    return (X - t) @ T, D, r, hits


def screen_metric(n, omega_o, r, D, T):
    r""":math:`J^\top J` of the linearised screen -> half-vector-plane map at the mirror point (App. C)."""
    # P_r T and then (I - n n^T) P_r T; Q = (P_r T)^T (I - nn^T) (P_r T).
    PrT = T - r[..., :, None] * (r @ T)[..., None, :]  # (..., 3, 2)
    nPrT = jnp.einsum("...i,...ij->...j", n, PrT)  # (..., 2)
    Q = jnp.einsum("...ki,...kj->...ij", PrT, PrT) - nPrT[..., :, None] * nPrT[..., None, :]
    k2 = 1.0 / (2.0 * D * jnp.sum(n * omega_o, axis=-1)) ** 2
    return k2[..., None, None] * Q


def screen_lobes(p, n, omega_o, sigma, gamma, T, t, screen_normal,
                 mixture: LobeMixture = BECKMANN) -> tuple[G.Gaussian, jnp.ndarray]:
    r"""The specular Gaussians :math:`N_{S,l}(x; p, E, \sigma, \gamma, n)` on the screen (App. C).

    ``p``, ``n``, ``omega_o``: (..., 3) (unit ``n`` and view direction); ``sigma``, ``gamma``: (...).
    Returns the lobes with batch shape (..., K) (App. C's pair: K = 2, weight 1/2 each; ``mixture``'s
    weights :math:`w_k`), mean :math:`x^*`, covariance :math:`\sigma_k^2 (J^\top J)^{-1}`, and the
    boolean ``hits`` of :func:`mirror_point`.
    """
    xs, D, r, hits = mirror_point(p, n, omega_o, T, t, screen_normal)
    JtJ_inv = G.inv2(screen_metric(n, omega_o, r, D, T))
    var = component_widths(jnp.asarray(sigma), jnp.asarray(gamma), mixture) ** 2  # (..., K)
    S = var[..., None, None] * JtJ_inv[..., None, :, :]
    m = jnp.broadcast_to(xs[..., None, :], var.shape + (2,))
    return G.normalized(m, S, jnp.asarray(mixture.weight, var.dtype)), hits


def half_vector_coordinates(x, p, n, omega_o, T, t, B):
    r"""The exact (non-linear) map :math:`y = B^\top H/(n^\top H)` from screen points ``x`` (..., 2)
    to the half-vector plane :math:`\Pi_{p,n}`; ``B`` (3, 2) is an orthonormal tangent basis of ``n``
    (App. C). For checks of the linearisation and for figures."""
    X = jnp.asarray(x) @ jnp.asarray(T).T + t
    wi = X - p
    wi = wi / jnp.linalg.norm(wi, axis=-1, keepdims=True)
    H = wi + omega_o
    return (H @ B) / (H @ n)[..., None]


def tangent_basis(n):
    """An orthonormal basis (3, 2) of the plane orthogonal to the unit vector ``n`` (3,)."""
    n = jnp.asarray(n)
    helper = jnp.where(jnp.abs(n[0]) < 0.9, jnp.array([1.0, 0.0, 0.0], n.dtype), jnp.array([0.0, 1.0, 0.0], n.dtype))
    b1 = jnp.cross(helper, n)
    b1 = b1 / jnp.linalg.norm(b1)
    return jnp.stack([b1, jnp.cross(n, b1)], axis=-1)
