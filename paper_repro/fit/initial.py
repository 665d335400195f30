r"""The initial guess of the fit (paper Sec. 7, App. D).

With :math:`\omega_6 = (6, 6)`, :math:`\sigma_0 = 0.03`, :math:`\gamma_0 = 1.03`,
:math:`n_0 = (0, 0, 1)`:

.. math::  a_{s,0} = \frac{|Z_{i,\omega_6}|}{|\hat f_0(\omega_6; p_i, 0, 1, \sigma_0, \gamma_0, n_0)|},\qquad
           a_{d,0} = \frac{Z_{i,0} - |Z_{i,\omega_6}|}{\hat f_0(0; p_i, 1, 0, \sigma_0, \gamma_0, n_0)}

per colour channel: the diffuse spectrum has faded out by frequency 6 (Fig. 2), so the
measurement there is mostly specular, and the rest of the DC is diffuse.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np
from jaxtyping import Complex, Float

from .. import model


@dataclass(frozen=True)
class InitialGuess:
    """App. D's constants."""

    omega: tuple = (6, 6)
    sigma0: float = 0.03
    gamma0: float = 1.03


def initial_theta(Z: Complex[np.ndarray, "P F 3"], pre: model.Precomputed, cfg: InitialGuess = InitialGuess()) -> Float[np.ndarray, "P 10"]:
    """theta (P, 10) from measured spectra ``Z`` (P, F, 3) at ``pre``'s frequencies (App. D)."""
    omega = np.asarray(pre.frame.omega)
    j6 = np.flatnonzero((omega == np.asarray(cfg.omega, dtype=omega.dtype)).all(-1))
    j0 = np.flatnonzero((omega == 0).all(-1))
    if len(j6) == 0 or len(j0) == 0:
        raise ValueError(f"the initial guess needs the frequencies {cfg.omega} and (0, 0) among the measured ones")
    P = pre.n_pixels
    base = model.pack(np.zeros(3), np.zeros(3), cfg.sigma0, cfg.gamma0, np.zeros(2))
    spec = np.array(base, np.float32)
    spec[model.A_S] = 1.0
    dif = np.array(base, np.float32)
    dif[model.A_D] = 1.0
    s6 = np.abs(np.asarray(model.spectrum(jnp.tile(spec, (P, 1)), pre))[:, j6[0], 0])
    d0 = np.asarray(model.spectrum(jnp.tile(dif, (P, 1)), pre))[:, j0[0], 0].real
    Z = np.asarray(Z)
    z6 = np.abs(Z[:, j6[0]])  # (P, 3)
    a_s = z6 / np.maximum(s6, 1e-12)[:, None]
    a_d = np.maximum(Z[:, j0[0]].real - z6, 0.0) / np.maximum(d0, 1e-12)[:, None]
    theta = np.tile(base, (P, 1))
    theta[:, model.A_D], theta[:, model.A_S] = a_d, a_s
    return theta.astype(np.float32)
