r"""The renderer's Fresnel modes: how the specular strength the capture saw changes at a new
geometry (paper Sec. 5.2-5.3, Fig. 10).

The fit observes the lobe's strength :math:`a_{obs}` at the capture's mirror configuration
(incidence cosine :math:`\cos\theta_{cap} = n^\top\omega_o` towards the capture camera) and stores
:math:`a_s = a_{obs} F_0 / S(\theta_{cap})`, Schlick's factor :math:`S` at :math:`F_0 = 0.06`
divided out (:func:`paper_repro.model.fresnel.cancel`). A rendering puts a Fresnel factor back on
the lobe at each light direction, :math:`\cos\theta_d = \omega_i^\top h`, by one of the modes of
:func:`paper_repro.render.render_maps`'s ``fresnel``:

* ``True``: Schlick's, :math:`a_s S(\theta_d)/F_0` (Sec. 5.3);
* ``"capture"``: frozen at the capture's, :math:`a_s S(\theta_{cap})/F_0 = a_{obs}` (Fig. 10's
  "without Fresnel");
* ``False``: none, :math:`a_s` (the normal-incidence strength);
* ``"conductor"`` (this project's, for a metal): Schlick's curve with a coloured :math:`F_0` per
  pixel (the metallic convention of real-time renderers; Schlick 1994), solved so that it meets
  the observation, :math:`F_0 + (1 - F_0)(1 - \cos\theta_{cap})^5 = a_{obs}`; the curve is linear in
  :math:`F_0`, so the lobes are integrated against its two parts, :math:`1 - (1 - \cos)^5` and
  :math:`(1 - \cos)^5`, and weighed per channel;
* :class:`Dielectric` (this project's): the exact unpolarised Fresnel reflectance
  :math:`F_\eta` of a dielectric of index :math:`\eta`, :math:`a_{obs} F_\eta(\theta_d)/F_\eta(\theta_{cap})`:
  the capture view renders what the capture saw and a new geometry the dielectric's change from
  it. ``Dielectric()``'s index, :math:`\eta = 1.6488` (:func:`paper_repro.model.fresnel.dielectric_eta`), is the one whose
  :math:`F_\eta(0°)` is the paper's :math:`F_0 = 0.06`, and the Mitsuba export's
  (:mod:`paper_repro.export.mitsuba`); a user who knows the material gives its own (1.5 for most
  plastics and lacquers). Schlick's curve at :math:`F_0 = 0.06` is not that of any index: at 45
  degrees it is 13 % below :math:`F_{1.6488}`, at 60 degrees 21 %.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

from ..model import fresnel as schlick_fresnel
from ..model.fresnel import dielectric_eta, dielectric_fresnel

MODES = (True, False, "capture", "conductor")
"""The named modes of ``fresnel`` (module doc); a :class:`Dielectric` is the other one."""


@dataclass(frozen=True)
class Dielectric:
    """The exact dielectric Fresnel mode of index ``ior`` (module doc;
    :func:`paper_repro.model.fresnel.dielectric_fresnel`); default the index of the paper's
    :math:`F_0 = 0.06` (:func:`paper_repro.model.fresnel.dielectric_eta`, 1.6488)."""

    ior: float = dielectric_eta()

    def __post_init__(self):
        if not (math.isfinite(self.ior) and self.ior > 1):
            raise ValueError(f"a dielectric's index of refraction must be a number above 1 (1.5 for most plastics), got {self.ior}")


def mode(fresnel):
    """The hashable key of a ``fresnel`` argument (one compiled program per mode): ``"true"``,
    ``"none"``, ``"capture"``, ``"conductor"`` or ``("dielectric", ior)``; anything else is a
    ``ValueError`` that names the choices."""

    if isinstance(fresnel, Dielectric):
        return ("dielectric", float(fresnel.ior))
    if isinstance(fresnel, (bool, str)) and fresnel in MODES:
        return {True: "true", False: "none"}.get(fresnel, fresnel)
    raise ValueError(f"fresnel must be True, False, 'capture', 'conductor' or a Dielectric(ior), got {fresnel!r}")


def capture_factor(cos_cap, key) -> np.ndarray:
    r"""(P,) Schlick's factor :math:`S(\theta_{cap})/F_0` at the capture geometry for ``"capture"``
    (the strength it freezes), else 1 (unused)."""

    if key != "capture":
        return np.ones(np.shape(cos_cap))
    return np.asarray(schlick_fresnel.schlick(np.clip(cos_cap, 0, 1))) / schlick_fresnel.F0


def factor(cos_d, fcap, key):
    r"""The Fresnel terms (..., J) at light incidence cosines ``cos_d`` whose lobe integrals the
    specular coefficients (:func:`coefficients`) weigh: Schlick's ratio, the capture's ``fcap``, 1,
    a conductor's two parts of Schlick's curve, or the dielectric's :math:`F_\eta` (module doc)."""

    if key == "true":
        return (schlick_fresnel.schlick(cos_d) / schlick_fresnel.F0)[..., None]
    if key == "capture":
        return jnp.broadcast_to(fcap, jnp.shape(cos_d))[..., None]
    if key == "conductor":
        k = (1.0 - jnp.clip(cos_d, 0.0, 1.0)) ** 5
        return jnp.stack([1.0 - k, k], -1)
    if isinstance(key, tuple):
        return dielectric_fresnel(cos_d, key[1])[..., None]
    return jnp.ones_like(cos_d)[..., None]


def coefficients(a_s, cos_cap, key) -> np.ndarray:
    r"""(P, J, 3) coefficients of :func:`factor`'s terms for normal-incidence albedos ``a_s`` (P, 3)
    seen at capture cosines ``cos_cap`` (P,): ``a_s``; a conductor's :math:`F_0` and 1, :math:`F_0`
    solved from :math:`F_0 + (1 - F_0)(1 - \cos\theta_{cap})^5 = a_{obs}`; a dielectric's
    :math:`a_{obs}/F_\eta(\theta_{cap})` (module doc)."""

    if key != "conductor" and not isinstance(key, tuple):
        return a_s[:, None, :]
    a_obs = np.asarray(schlick_fresnel.restore(a_s, cos_cap[:, None]))
    if isinstance(key, tuple):
        return (a_obs / np.asarray(dielectric_fresnel(cos_cap, key[1]), np.float64)[:, None])[:, None, :]
    k = (1.0 - np.clip(cos_cap, 0.0, 1.0))[:, None] ** 5
    f0 = np.clip((a_obs - k) / (1.0 - k), 0.0, 1.0)
    return np.stack([f0, np.ones_like(f0)], 1)
