r"""Schlick's Fresnel approximation with :math:`F_0 = 0.06` (paper Sec. 5.2).

The paper assumes a dielectric of index of refraction about 1.65,
:math:`F_0 = ((\eta - 1)/(\eta + 1))^2 \approx 0.06`, and approximately cancels
the Fresnel effect baked into the observed lobe by dividing the specular albedo
by Schlick's prediction at the capture geometry; renderings reintroduce it for
new views (Sec. 5.2, 5.3, Fig. 10).
"""

from __future__ import annotations

import jax.numpy as jnp

F0 = 0.06
"""Normal-incidence reflectance used throughout the paper (Sec. 5.2)."""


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
