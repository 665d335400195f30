r"""Physically standard reflectance for the simulator: Lambert plus a microfacet lobe.

.. math::  f_r(\omega_i, \omega_o) = \frac{a_d}{\pi}
   + \rho_s\,\frac{F(\omega_i^\top h)}{F(1)}\,\frac{D(h)\,G(\omega_i, \omega_o)}{4\,(n^\top\omega_i)(n^\top\omega_o)}

* :math:`D`: a mixture of two normalised lobes, :math:`D = w_1 D_1 + w_2 D_2`, equal by default
  (:math:`w_1 = w_2 = 1/2`, the kurtosis mixture of App. C), of widths
  :math:`\sigma_{1,2} = c\sigma/\gamma,\ c\sigma\gamma`, :math:`c = \sqrt{2/(\gamma^{-2} + \gamma^2)}`.
  Each lobe is

  - **Beckmann** (the default) of roughness :math:`m_l = \sqrt2\,\sigma_l`: exactly a normal
    density of std :math:`\sigma_l` in the half-vector plane (:math:`y = \tan\theta_h`), i.e.
    Blinn exponent :math:`\approx\sigma_l^{-2}`; or
  - **GGX** (Trowbridge-Reitz; Walter et al. 2007, Eq. 33) of roughness
    :math:`\alpha_l = \sqrt2\,\sigma_l`,
    :math:`D(h) = \alpha^2 / \big(\pi\cos^4\theta_h\,(\alpha^2 + \tan^2\theta_h)^2\big)`,
    normalised as :math:`\int D(h)\,(n^\top h)\,d\omega_h = 1`. In the half-vector plane it is
    the density :math:`1/\big(\pi\alpha^2(1 + |y|^2/\alpha^2)^2\big)`: the same peak as the
    Beckmann lobe of the same :math:`\sigma_l` (the common matching :math:`\alpha = m`), a
    core as narrow as a Gaussian of std :math:`\sigma_l/\sqrt2`, and tails :math:`\propto |y|^{-4}`
    (infinite variance: no moment matching exists). So for GGX ``sigma`` is the
    *Beckmann-equivalent* glossiness, :math:`\sigma = \alpha/\sqrt2`.

  Optionally anisotropic: roughness scaled by ``aniso`` along a tangent at angle ``phi`` and by
  ``1/aniso`` across it (brushed metal, Fig. 11).
* :math:`G`: Smith's shadowing-masking per lobe, :math:`G_1(\omega_i) G_1(\omega_o)` at the
  isotropic roughness: for Beckmann Walter et al. 2007's rational fit (their Eq. 27), for GGX
  the exact :math:`G_1 = 2 / \big(1 + \sqrt{1 + \alpha^2\tan^2\theta_v}\big)` (their Eq. 34).
* :math:`F` (:class:`Fresnel`), divided by its value at normal incidence so that :math:`\rho_s`
  is the lobe's albedo at normal incidence whatever the mode:

  - ``"schlick"`` (the default): :math:`F_0 + (1 - F_0)(1 - \cos)^5`, :math:`F_0 = 0.06`
    (:mod:`paper_repro.model.fresnel`'s convention, the paper's heuristic of Sec. 5.2);
  - ``"none"``: :math:`F = 1`;
  - ``"dielectric"``: the exact unpolarised Fresnel reflectance of a real index of refraction
    :math:`\eta` (Cook and Torrance 1982; Walter et al. 2007, Eq. 22; Pharr,
    Jakob and Humphreys, *PBRT* 3rd ed., Sec. 8.2.1 ``FrDielectric``); :math:`F(1) =
    ((\eta - 1)/(\eta + 1))^2`, 0.04 at :math:`\eta = 1.5`;
  - ``"conductor"``: the exact unpolarised reflectance of a complex index :math:`\eta + ik`
    per RGB channel (*PBRT* 3rd ed., Sec. 8.2.1 ``FrConductor``); :math:`F(1) =
    ((\eta - 1)^2 + k^2)/((\eta + 1)^2 + k^2)`, coloured.

Ground truth therefore means: ``a_d`` Lambertian albedo, ``a_s`` = :math:`\rho_s`, the
lobes' total albedo at normal incidence (for a conductor, set to its :math:`F(1)` per channel, the
lobe's normal-incidence reflectance; with unequal weights :math:`w_l` the lobes carry
:math:`w_l\rho_s` each), ``sigma`` (Beckmann-equivalent for GGX), ``gamma``, the unit normal.
Written for JAX arrays with any leading batch shape; the :class:`Material` (the per-sample
choice of distribution, Fresnel and lobe weights) is static.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

F0 = 0.06

DISTRIBUTIONS = ("beckmann", "ggx")
FRESNEL_KINDS = ("none", "schlick", "dielectric", "conductor")

COPPER = ((0.2004376970, 0.9240334304, 1.1022119527), (3.9129485033, 2.4528477015, 2.1421879552))
"""Approximate complex IOR (eta per R, G, B; k per R, G, B) of copper: the measured spectral
n, k that PBRT and Mitsuba ship as ``Cu`` reduced to RGB, as tabulated by the Tungsten renderer
(``ComplexIorData.hpp``, B. Bitterli). Approximate: an RGB reduction of a spectrum, not a
measurement at three wavelengths. Normal-incidence reflectance about (0.95, 0.62, 0.51)."""

GOLD = ((0.1431189557, 0.3749570432, 1.4424785571), (3.9831604247, 2.3857207478, 1.6032152899))
"""Approximate complex IOR of gold (``Au``), from the same table as :data:`COPPER`; normal-incidence
reflectance about (0.97, 0.80, 0.32)."""


def _rgb(v) -> tuple:
    a = np.broadcast_to(np.asarray(v, float), (3,))
    return tuple(float(x) for x in a)


@dataclass(frozen=True)
class Fresnel:
    """A Fresnel mode: ``kind`` one of :data:`FRESNEL_KINDS`; ``f0`` for Schlick; ``eta`` (real
    part of the index of refraction) and ``k`` (extinction), per RGB channel, for the exact
    modes (``k`` is ignored by ``"dielectric"``). Build with :meth:`none`, :meth:`schlick`,
    :meth:`dielectric` or :meth:`conductor`."""

    kind: str = "schlick"
    f0: float = F0
    eta: tuple = (1.5, 1.5, 1.5)
    k: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        if self.kind not in FRESNEL_KINDS:
            raise ValueError(f"unknown Fresnel mode {self.kind!r}; choose one of {FRESNEL_KINDS}")
        object.__setattr__(self, "eta", _rgb(self.eta))
        object.__setattr__(self, "k", _rgb(self.k))
        if self.kind == "schlick" and not 0 < self.f0 <= 1:
            raise ValueError(f"Schlick's F0 must be in (0, 1], got {self.f0}")
        if self.kind in ("dielectric", "conductor") and min(self.eta) <= 0:
            raise ValueError(f"the index of refraction must be positive, got {self.eta}")

    @classmethod
    def none(cls) -> "Fresnel":
        return cls("none")

    @classmethod
    def schlick(cls, f0: float = F0) -> "Fresnel":
        return cls("schlick", f0=float(f0))

    @classmethod
    def dielectric(cls, ior: float = 1.5) -> "Fresnel":
        return cls("dielectric", eta=ior)

    @classmethod
    def conductor(cls, eta, k) -> "Fresnel":
        return cls("conductor", eta=eta, k=k)

    @property
    def coloured(self) -> bool:
        """Whether :math:`F/F(1)` differs between the RGB channels (then it is evaluated per channel)."""
        if self.kind == "conductor":
            return len(set(zip(self.eta, self.k))) > 1
        return self.kind == "dielectric" and len(set(self.eta)) > 1

    def reflectance(self, cos_theta):
        r""":math:`F(\cos\theta)`: (...) for the scalar modes, (..., 3) where :attr:`coloured`."""
        c = jnp.asarray(cos_theta)
        if self.kind == "none":
            return jnp.ones_like(c)
        if self.kind == "schlick":
            return schlick(c, self.f0)
        eta = jnp.asarray(self.eta) if self.coloured else self.eta[0]
        c = c[..., None] if self.coloured else c
        if self.kind == "dielectric":
            return fresnel_dielectric(c, eta)
        k = jnp.asarray(self.k) if self.coloured else self.k[0]
        return fresnel_conductor(c, eta, k)

    def normal_incidence(self) -> np.ndarray:
        """:math:`F(1)` per RGB channel (3,)."""
        if self.kind == "none":
            return np.ones(3)
        if self.kind == "schlick":
            return np.full(3, self.f0)
        eta, k = np.asarray(self.eta), np.asarray(self.k) if self.kind == "conductor" else np.zeros(3)
        return ((eta - 1) ** 2 + k**2) / ((eta + 1) ** 2 + k**2)

    def factor(self, cos_theta):
        r""":math:`F(\cos\theta) / F(1)`, the angular factor of the lobe (1 at normal incidence)."""
        f1 = self.normal_incidence()
        return self.reflectance(cos_theta) / (jnp.asarray(f1) if self.coloured else float(f1[0]))

    def as_dict(self) -> dict:
        return {"kind": self.kind, "f0": self.f0, "eta": list(self.eta), "k": list(self.k)}

    @classmethod
    def from_dict(cls, d: dict) -> "Fresnel":
        """The mode :meth:`as_dict` wrote."""
        return cls(d["kind"], f0=d["f0"], eta=d["eta"], k=d["k"])


@dataclass(frozen=True)
class Material:
    """A sample's reflectance family (static, one per sample): the lobes' ``distribution`` (one
    of :data:`DISTRIBUTIONS`), the :class:`Fresnel` mode, and the weights :math:`w_1, w_2` of
    the two mixture lobes (narrow, wide), summing to 1. The default is the simulator's original
    family: Beckmann, Schlick with :math:`F_0 = 0.06`, equal weights."""

    distribution: str = "beckmann"
    fresnel: Fresnel = Fresnel()
    lobe_weights: tuple = (0.5, 0.5)

    def __post_init__(self):
        if self.distribution not in DISTRIBUTIONS:
            raise ValueError(f"unknown distribution {self.distribution!r}; choose one of {DISTRIBUTIONS}")
        w = tuple(float(x) for x in self.lobe_weights)
        if len(w) != 2 or min(w) < 0 or abs(sum(w) - 1) > 1e-9:
            raise ValueError(f"lobe_weights must be two non-negative numbers summing to 1, got {self.lobe_weights}")
        object.__setattr__(self, "lobe_weights", w)

    @property
    def ggx(self) -> bool:
        return self.distribution == "ggx"

    def as_dict(self) -> dict:
        return {"distribution": self.distribution, "fresnel": self.fresnel.as_dict(), "lobe_weights": list(self.lobe_weights)}

    @classmethod
    def from_dict(cls, d: dict | None) -> "Material":
        """The family :meth:`as_dict` wrote (a capture's ``material`` attribute); None: :data:`DEFAULT`.

        >>> Material.from_dict(Material("ggx", Fresnel.dielectric(1.5)).as_dict()).fresnel.kind
        'dielectric'
        """
        if not d:
            return DEFAULT
        return cls(d["distribution"], Fresnel.from_dict(d["fresnel"]), tuple(d["lobe_weights"]))


DEFAULT = Material()
"""Beckmann lobes, Schlick with :math:`F_0 = 0.06`, equal weights."""


def kurtosis_sigmas(sigma, gamma):
    """Per-lobe standard deviations (c sigma / gamma, c sigma gamma) of the kurtosis mixture."""
    c = jnp.sqrt(2.0 / (gamma**-2 + gamma**2))
    return c * sigma / gamma, c * sigma * gamma


def schlick(cos_theta, f0=F0):
    r"""Schlick's approximation :math:`F_0 + (1 - F_0)(1 - \cos\theta)^5`."""
    return f0 + (1.0 - f0) * (1.0 - jnp.clip(cos_theta, 0.0, 1.0)) ** 5


def fresnel_dielectric(cos_i, eta):
    r"""Exact unpolarised Fresnel reflectance of a dielectric of relative index ``eta`` (from the
    side of the incident light) at incidence cosine ``cos_i``, in Cook and Torrance's form
    (Walter et al. 2007, Eq. 22): with :math:`g = \sqrt{\eta^2 - 1 + c^2}`,

    .. math::  F = \frac{(g - c)^2}{2 (g + c)^2}\Big(1 + \frac{(c (g + c) - 1)^2}{(c (g - c) + 1)^2}\Big),

    1 beyond total internal reflection (:math:`g^2 < 0`); :math:`((\eta - 1)/(\eta + 1))^2` at
    :math:`c = 1` and 1 at grazing incidence."""
    c = jnp.clip(jnp.abs(cos_i), 0.0, 1.0)
    g2 = eta * eta - 1.0 + c * c
    g = jnp.sqrt(jnp.maximum(g2, 0.0))
    a = (g - c) / (g + c + 1e-30)
    b = (c * (g + c) - 1.0) / (c * (g - c) + 1.0)
    return jnp.where(g2 > 0, 0.5 * a * a * (1.0 + b * b), 1.0)


def fresnel_conductor(cos_i, eta, k):
    r"""Exact unpolarised Fresnel reflectance of a conductor of complex index :math:`\eta + ik`
    (relative to the outside medium) at incidence cosine ``cos_i`` (Pharr, Jakob and Humphreys,
    *PBRT* 3rd ed., Sec. 8.2.1, ``FrConductor``): with :math:`s^2 = 1 - c^2`,
    :math:`t_0 = \eta^2 - k^2 - s^2`, :math:`a^2 + b^2 = \sqrt{t_0^2 + 4\eta^2k^2}`,
    :math:`a = \sqrt{(a^2 + b^2 + t_0)/2}`,

    .. math::  R_s = \frac{a^2 + b^2 + c^2 - 2ac}{a^2 + b^2 + c^2 + 2ac},\quad
               R_p = R_s\,\frac{c^2 (a^2 + b^2) + s^4 - 2acs^2}{c^2 (a^2 + b^2) + s^4 + 2acs^2},\quad
               F = \frac{R_s + R_p}{2};

    :math:`((\eta - 1)^2 + k^2)/((\eta + 1)^2 + k^2)` at :math:`c = 1`, the dielectric's
    reflectance at :math:`k = 0`, 1 at grazing incidence."""
    c = jnp.clip(jnp.abs(cos_i), 0.0, 1.0)
    c2 = c * c
    s2 = 1.0 - c2
    t0 = eta * eta - k * k - s2
    a2b2 = jnp.sqrt(t0 * t0 + 4.0 * eta * eta * k * k)
    t1 = a2b2 + c2
    a = jnp.sqrt(jnp.maximum(0.5 * (a2b2 + t0), 0.0))
    t2 = 2.0 * c * a
    rs = (t1 - t2) / (t1 + t2)
    t3 = c2 * a2b2 + s2 * s2
    t4 = t2 * s2
    rp = rs * (t3 - t4) / (t3 + t4)
    return 0.5 * (rp + rs)


def smith_g1(cos_v, m):
    r"""Smith's masking :math:`G_1` of a Beckmann surface of roughness ``m`` at cosine ``cos_v``:
    Walter et al. 2007, Eq. 27 (rational approximation), :math:`a = 1/(m\tan\theta_v)`,
    :math:`G_1 = (3.535a + 2.181a^2)/(1 + 2.276a + 2.577a^2)` for :math:`a < 1.6`, else 1. The
    simulator's own, so that its BRDF does not depend on the analytic model's microfacet lobe."""
    cos_v = jnp.clip(jnp.asarray(cos_v), 1e-6, 1.0)
    a = cos_v / (m * jnp.sqrt(jnp.maximum(1.0 - cos_v**2, 1e-24)))
    g = (3.535 * a + 2.181 * a**2) / (1.0 + 2.276 * a + 2.577 * a**2)
    return jnp.where(a < 1.6, g, 1.0)


def smith_g1_ggx(cos_v, alpha):
    r"""Smith's G1 for a GGX surface, exact (Walter et al. 2007, Eq. 34):
    :math:`2 / \big(1 + \sqrt{1 + \alpha^2\tan^2\theta_v}\big)`."""
    cos_v = jnp.clip(cos_v, 1e-6, 1.0)
    tan2 = (1.0 - cos_v**2) / cos_v**2
    return 2.0 / (1.0 + jnp.sqrt(1.0 + alpha**2 * tan2))


def ggx(h_local, alpha_u, alpha_v):
    r"""Normalised (anisotropic) GGX distribution (Walter et al. 2007, Eq. 33, with Heitz 2014's
    anisotropic form): :math:`1 / \big(\pi\alpha_u\alpha_v\cos^4\theta_h\,(1 + (y_u/\alpha_u)^2 +
    (y_v/\alpha_v)^2)^2\big)`, :math:`y = (h_u, h_v)/h_n`; ``h_local`` (..., 3) in the tangent frame."""
    hz = jnp.clip(h_local[..., 2], 1e-6, 1.0)
    tu, tv = h_local[..., 0] / hz, h_local[..., 1] / hz
    return 1.0 / (jnp.pi * alpha_u * alpha_v * hz**4 * (1.0 + (tu / alpha_u) ** 2 + (tv / alpha_v) ** 2) ** 2)


def beckmann(h_local, m_u, m_v):
    """Normalised (anisotropic) Beckmann distribution; ``h_local`` (..., 3) in the tangent frame."""
    hz = jnp.clip(h_local[..., 2], 1e-6, 1.0)
    tu, tv = h_local[..., 0] / hz, h_local[..., 1] / hz
    return jnp.exp(-((tu / m_u) ** 2 + (tv / m_v) ** 2)) / (jnp.pi * m_u * m_v * hz**4)


def specular_lobe(wi, wo, frame, sigma_l, aniso=1.0, material: Material = DEFAULT):
    r"""One lobe's :math:`\frac{F}{F(1)}\frac{D G}{4 (n\cdot\omega_i)(n\cdot\omega_o)}\,(n\cdot\omega_i)^+`
    (the cosine-weighted BRDF, without :math:`\rho_s` and the mixture weight), of the
    ``material``'s distribution and Fresnel mode: (...), or (..., 3) for a coloured Fresnel.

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
    cos_d = (w[0] * h[0] + w[1] * h[1] + w[2] * h[2]) * jnp.sqrt(inv_len2)  # wi . h
    if material == DEFAULT:  # the original expression, kept term for term
        D = jnp.exp(-((hu / (hn_c * mu)) ** 2 + (hv / (hn_c * mv)) ** 2)) / (jnp.pi * mu * mv * cos_h2**2)
        G = smith_g1(cos_i, m) * smith_g1(cos_o, m)
        F = schlick(cos_d) / F0
        val = F * D * G / (4.0 * jnp.maximum(cos_o, 1e-6))
        return jnp.where((cos_i > 0) & (cos_o > 0), val, 0.0)
    if material.ggx:
        t2 = (hu / (hn_c * mu)) ** 2 + (hv / (hn_c * mv)) ** 2
        D = 1.0 / (jnp.pi * mu * mv * cos_h2**2 * (1.0 + t2) ** 2)
        G = smith_g1_ggx(cos_i, m) * smith_g1_ggx(cos_o, m)
    else:
        D = jnp.exp(-((hu / (hn_c * mu)) ** 2 + (hv / (hn_c * mv)) ** 2)) / (jnp.pi * mu * mv * cos_h2**2)
        G = smith_g1(cos_i, m) * smith_g1(cos_o, m)
    val = jnp.where((cos_i > 0) & (cos_o > 0), D * G / (4.0 * jnp.maximum(cos_o, 1e-6)), 0.0)
    if material.fresnel.kind == "none":
        return val
    F = material.fresnel.factor(cos_d)
    return F * val[..., None] if material.fresnel.coloured else F * val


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
    run towards -y (image convention of :class:`paper_repro.capture.setup.SampleGrid`)."""

    h = np.asarray(height, dtype=np.float64)
    dz_dx = np.gradient(h, pitch, axis=1)
    dz_dy = -np.gradient(h, pitch, axis=0)
    n = np.stack([-dz_dx, -dz_dy, np.ones_like(h)], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)
