r"""Schlick's Fresnel approximation with :math:`F_0 = 0.06` (paper Sec. 5.2).

The paper assumes a dielectric of index of refraction about 1.65,
:math:`F_0 = ((\eta - 1)/(\eta + 1))^2 \approx 0.06`, and approximately cancels
the Fresnel effect baked into the observed lobe by dividing the specular albedo
by Schlick's prediction at the capture geometry; renderings reintroduce it for
new views (Sec. 5.2, 5.3, Fig. 10).

Beside Schlick's curve, the exact unpolarised reflectance of a dielectric of a known index
(:func:`dielectric_fresnel`, this project's): the Fresnel law of a fit told the material's index
(``FitConfig.ior``, :func:`ratio`) and of the renderer's and the Mitsuba export's dielectric mode
(:mod:`paper_repro.render.fresnel`); and Schlick's curve at a metal's grey :data:`METAL_F0`, the
law across the lobe of a fit told that the material is a metal (``FitConfig.metal``).
"""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np

F0 = 0.06
"""Normal-incidence reflectance used throughout the paper (Sec. 5.2)."""

METAL_F0 = 0.7
r"""The grey normal-incidence reflectance of Schlick's curve across the lobe of a fit told that the
material is a metal (``FitConfig.metal``, this project's): a metal's :math:`F` barely rises
before grazing incidence, copper's exact :math:`F(1)` averaged over R, G, B is 0.69 (gold's 0.70;
:mod:`paper_repro.simulate.brdf`)."""


def f0_from_ior(eta: float) -> float:
    r""":math:`F_0 = ((\eta - 1)/(\eta + 1))^2` for a dielectric of index ``eta``."""
    return ((eta - 1.0) / (eta + 1.0)) ** 2


def schlick(cos_theta, f0: float = F0):
    r"""Schlick's approximation :math:`F(\theta) = F_0 + (1 - F_0)(1 - \cos\theta)^5`.

    ``cos_theta`` is the cosine between the half vector and the view (or light)
    direction; it is clipped to [0, 1].
    """
    c = jnp.clip(jnp.asarray(cos_theta), 0.0, 1.0)
    return f0 + (1.0 - f0) * (1.0 - c) ** 5


def cancel(a_s_observed, cos_theta, f0: float = F0):
    r"""Specular albedo with the capture geometry's Fresnel factor divided out (Sec. 5.2):
    :math:`a_s = a_{obs}\,F_0 / F(\theta)`.

    The paper divides by Schlick's prediction; this project keeps the constant :math:`F_0` so that
    :math:`a_s` is the lobe strength *at normal incidence* (equal to the observed one there).
    """
    return a_s_observed * f0 / schlick(cos_theta, f0)


def restore(a_s, cos_theta, f0: float = F0):
    r"""Specular lobe strength seen at a (new) geometry, :math:`a_s F(\theta) / F_0` (Sec. 5.3)."""
    return a_s * schlick(cos_theta, f0) / f0


def dielectric_eta(f0: float | None = None) -> float:
    r"""The real index whose normal-incidence Fresnel reflectance is ``f0`` (default :data:`F0`):
    :math:`\eta = (1 + \sqrt{F_0})/(1 - \sqrt{F_0})`.

    >>> round(dielectric_eta(), 4)
    1.6488
    """

    s = math.sqrt(F0 if f0 is None else f0)
    return (1 + s) / (1 - s)


def dielectric_fresnel(cos_theta, eta: float | None = None):
    r"""Unpolarised Fresnel reflectance of a dielectric of real index ``eta`` (default
    :func:`dielectric_eta`) at incidence cosines ``cos_theta`` from outside (Hecht, *Optics*, Sec.
    4.6): with Snell's :math:`\sin\theta_t = \sin\theta/\eta`,

    .. math::  F_\eta = \frac{r_s^2 + r_p^2}{2},\quad r_s = \frac{\cos\theta - \eta\cos\theta_t}{\cos\theta + \eta\cos\theta_t},\quad
               r_p = \frac{\eta\cos\theta - \cos\theta_t}{\eta\cos\theta + \cos\theta_t},

    Mitsuba's ``fresnel_conductor`` with ``k = 0``: :math:`((\eta - 1)/(\eta + 1))^2` at normal
    incidence, 1 at grazing incidence.

    >>> float(np.round(dielectric_fresnel(1.0, 1.5), 6))
    0.04
    """

    eta = dielectric_eta() if eta is None else eta
    c = jnp.clip(jnp.asarray(cos_theta), 1e-9, 1.0)
    st = jnp.sqrt(jnp.maximum(1 - c**2, 0)) / eta
    ct = jnp.sqrt(jnp.maximum(1 - st**2, 0))
    rs = (c - eta * ct) / (c + eta * ct)
    rp = (eta * c - ct) / (eta * c + ct)
    return 0.5 * (rs**2 + rp**2)


def ratio(cos_d, cos_o, eta=0.0, f0=F0):
    r"""The Fresnel factor across a lobe relative to its mirror configuration,
    :math:`F(\cos_d)/F(\cos_o)` (:mod:`paper_repro.model.microfacet`): Schlick's at ``f0`` where
    ``eta`` is 0 (the paper's Sec. 5.2 at :data:`F0`; a metal's at :data:`METAL_F0`), the exact
    dielectric's of index ``eta`` (> 1) else; both traced.

    >>> float(ratio(1.0, 1.0))
    1.0
    >>> round(float(ratio(0.3, 0.5)), 3), round(float(ratio(0.3, 0.5, f0=METAL_F0)), 3)
    (2.439, 1.058)
    """

    exact = eta > 0
    safe = jnp.where(exact, eta, 1.5)
    f = lambda c: jnp.where(exact, dielectric_fresnel(c, safe), schlick(c, f0))
    return f(cos_d) / f(cos_o)
