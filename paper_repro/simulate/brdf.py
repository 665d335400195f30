r"""Physically standard reflectance for the simulator: Lambert plus a microfacet lobe.

.. math::  f_r(\omega_i, \omega_o) = \frac{a_d}{\pi}
   + \rho_s\,\frac{F(\omega_i^\top h)}{F_0}\,\frac{D(h)\,G(\omega_i, \omega_o)}{4\,(n^\top\omega_i)(n^\top\omega_o)}

* :math:`D`: the equal mixture of two normalised Beckmann distributions of roughness
  :math:`m_l = \sqrt2\,\sigma_l`, :math:`\sigma_{1,2} = c\sigma/\gamma,\ c\sigma\gamma`,
  :math:`c = \sqrt{2/(\gamma^{-2} + \gamma^2)}` (the kurtosis mixture of App. C). A Beckmann lobe of
  roughness :math:`\sqrt2\sigma` is exactly a normal density of std :math:`\sigma` in the
  half-vector plane (:math:`y = \tan\theta_h`), i.e. Blinn exponent :math:`\approx\sigma^{-2}`.
  Optionally anisotropic: roughness scaled by ``aniso`` along a tangent at angle ``phi``
  and by ``1/aniso`` across it (brushed metal, Fig. 11).
* :math:`G`: Smith's shadowing-masking for Beckmann (Walter et al. 2007's rational fit), per lobe.
* :math:`F`: Schlick with :math:`F_0 = 0.06`; dividing by :math:`F_0` makes :math:`\rho_s` the
  lobe's albedo at normal incidence (:mod:`paper_repro.fresnel`'s convention).

Ground truth therefore means: ``a_d`` Lambertian albedo, ``a_s`` = :math:`\rho_s`, ``sigma``,
``gamma``, the unit normal. Written for JAX arrays with any leading batch shape.
"""

from __future__ import annotations

import jax.numpy as jnp

F0 = 0.06


def kurtosis_sigmas(sigma, gamma):
    """Per-lobe standard deviations (c sigma / gamma, c sigma gamma) of the kurtosis mixture."""
    c = jnp.sqrt(2.0 / (gamma**-2 + gamma**2))
    return c * sigma / gamma, c * sigma * gamma


def schlick(cos_theta):
    return F0 + (1.0 - F0) * (1.0 - jnp.clip(cos_theta, 0.0, 1.0)) ** 5


def _smith_g1(cos_v, m):
    """Smith's G1 for a Beckmann surface (rational approximation, Walter et al. 2007)."""
    cos_v = jnp.clip(cos_v, 1e-6, 1.0)
    a = cos_v / (m * jnp.sqrt(jnp.maximum(1.0 - cos_v**2, 1e-24)))  # 1 / (m tan theta_v)
    g = (3.535 * a + 2.181 * a**2) / (1.0 + 2.276 * a + 2.577 * a**2)
    return jnp.where(a < 1.6, g, 1.0)


def beckmann(h_local, m_u, m_v):
    """Normalised (anisotropic) Beckmann distribution; ``h_local`` (..., 3) in the tangent frame."""
    hz = jnp.clip(h_local[..., 2], 1e-6, 1.0)
    tu, tv = h_local[..., 0] / hz, h_local[..., 1] / hz
    return jnp.exp(-((tu / m_u) ** 2 + (tv / m_v) ** 2)) / (jnp.pi * m_u * m_v * hz**4)


def specular_lobe(wi, wo, frame, sigma_l, aniso=1.0):
    r"""One Beckmann lobe's :math:`\frac{F}{F_0}\frac{D G}{4 (n\cdot\omega_i)(n\cdot\omega_o)}\,(n\cdot\omega_i)^+`
    (the cosine-weighted BRDF, without :math:`\rho_s` and the mixture weight 1/2).

    ``wi``, ``wo``: unit directions (..., 3) in world coordinates; ``frame``: (..., 3, 3) rows
    (tangent, bitangent, normal). Written per component so that XLA fuses it into one loop.
    """
    w = [wi[..., c] for c in range(3)]
    o = [wo[..., c] for c in range(3)]
    dot = lambda a, r: a[0] * frame[..., r, 0] + a[1] * frame[..., r, 1] + a[2] * frame[..., r, 2]
    cos_i, cos_o = dot(w, 2), dot(o, 2)
    h = [w[c] + o[c] for c in range(3)]
    # local half vector (unnormalised): tangent, bitangent, normal components
    hu, hv, hn = dot(h, 0), dot(h, 1), dot(h, 2)
    hn_c = jnp.maximum(hn, 1e-6)
    m = jnp.sqrt(2.0) * sigma_l
    mu, mv = m * aniso, m / aniso
    inv_len2 = 1.0 / (hu**2 + hv**2 + hn**2)
    cos_h2 = hn_c**2 * inv_len2  # cos^2(theta_h)
    D = jnp.exp(-((hu / (hn_c * mu)) ** 2 + (hv / (hn_c * mv)) ** 2)) / (jnp.pi * mu * mv * cos_h2**2)
    G = _smith_g1(cos_i, m) * _smith_g1(cos_o, m)
    cos_d = (w[0] * h[0] + w[1] * h[1] + w[2] * h[2]) * jnp.sqrt(inv_len2)  # wi . h
    F = schlick(cos_d) / F0
    val = F * D * G / (4.0 * jnp.maximum(cos_o, 1e-6))
    return jnp.where((cos_i > 0) & (cos_o > 0), val, 0.0)


def tangent_frame(n, phi=0.0):
    """Rows (tangent, bitangent, normal) for unit normals ``n`` (..., 3): the tangent is world x
    rotated by ``phi`` about z, then made orthogonal to ``n``."""
    t0 = jnp.stack([jnp.cos(phi) * jnp.ones_like(n[..., 0]), jnp.sin(phi) * jnp.ones_like(n[..., 0]), jnp.zeros_like(n[..., 0])], -1)
    t = t0 - jnp.sum(t0 * n, -1, keepdims=True) * n
    t = t / jnp.linalg.norm(t, axis=-1, keepdims=True)
    b = jnp.cross(n, t)
    return jnp.stack([t, b, n], axis=-2)


def normals_from_height(height, pitch):
    """Unit normals (H, W, 3) of a height field (H, W) sampled every ``pitch`` world units; rows
    run towards -y (image convention of :class:`paper_repro.setup.SampleGrid`)."""
    import numpy as np

    h = np.asarray(height, dtype=np.float64)
    dz_dx = np.gradient(h, pitch, axis=1)
    dz_dy = -np.gradient(h, pitch, axis=0)
    n = np.stack([-dz_dx, -dz_dy, np.ones_like(h)], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)
