r"""The monitor: emission distribution and the unknown-response fix (paper Sec. 4.2, App. A).

**Emission distribution.** A viewer at unit distance in front of the screen origin,
with the screen showing full white, sees the radiance

.. math::  \tilde N_E(x) = c_E \exp\!\big(-\tfrac12 (x - m)^\top S^{-1} (x - m)\big),
           \qquad S = \mathrm{diag}(s_x^2, s_y^2),\ m = (0, m_y),

four parameters fitted by the monitor calibration of App. A. Towards a sample
point :math:`p` with foot :math:`x_0` and distance :math:`d` the emitted radiance is
the scaled and translated copy :math:`E_s(x; p) = \tilde N_E((x - x_0)/d)`, a
Gaussian with mean :math:`x_0 + d\,m` and covariance :math:`d^2 S` (Eq. 3).

**Unknown response curve.** To show a grey pattern :math:`h(x) \in [0, 1]` through
an unknown monotone display response, the screen shows during the exposure the
binary frames :math:`\tilde h(x; s) = H(h(x) - s)`, :math:`s` the elapsed exposure
time scaled to [0, 1]. Each frame is pure black or pure white, so the
exposure-integral is :math:`L_0 + h(x)\,(L_1 - L_0)`: linear in ``h`` whatever the
response.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

from . import gaussians as G


@dataclass(frozen=True)
class MonitorEmission:
    r"""Parameters of :math:`\tilde N_E` (Sec. 4.2): peak ``c_E``, spreads ``s_x``, ``s_y``
    (in tangent-of-angle units, i.e. screen units at unit distance) and vertical offset ``m_y``.

    The paper fits these per monitor (App. A) and does not print them; the
    defaults describe a typical IPS panel: radiance falls to about 60% at 45 degrees
    horizontally, a little faster vertically, with the peak slightly above the normal.
    """

    c_E: float = 1.0
    s_x: float = 1.0
    s_y: float = 0.8
    m_y: float = 0.1

    def __post_init__(self):
        if not (self.c_E > 0 and self.s_x > 0 and self.s_y > 0 and np.isfinite(self.m_y)):
            raise ValueError(f"MonitorEmission needs c_E, s_x, s_y > 0 and finite m_y, got {self}")

    def as_array(self) -> np.ndarray:
        """(c_E, s_x, s_y, m_y), the four unknowns of the monitor calibration (App. A)."""
        return np.array([self.c_E, self.s_x, self.s_y, self.m_y])

    def gaussian(self, x0, d) -> G.Gaussian:
        r""":math:`E_s(x; p)` as a Gaussian (:func:`emission_gaussian` of these parameters)."""
        return emission_gaussian(self.as_array(), x0, d)

    def radiance(self, x, x0, d):
        r""":math:`\tilde N_E((x - x_0)/d)` evaluated directly at screen points ``x`` (Sec. 4.2)."""
        return radiance((self.c_E, self.s_x, self.s_y, self.m_y), x, x0, d)


def radiance(params, x, x0, d):
    r""":math:`\tilde N_E((x - x_0)/d) = c_E \exp\big(-\tfrac12[(u_x/s_x)^2 + ((u_y - m_y)/s_y)^2]\big)`,
    :math:`u = (x - x_0)/d`, at screen points ``x`` (..., 2) (Sec. 4.2); ``params`` = (c_E, s_x,
    s_y, m_y) (may be traced: the renderer passes them as an array), ``d``: (...) or a scalar."""
    c_E, s_x, s_y, m_y = (params[i] for i in range(4))
    u = (jnp.asarray(x) - jnp.asarray(x0)) / jnp.asarray(d)[..., None]
    return c_E * jnp.exp(-0.5 * ((u[..., 0] / s_x) ** 2 + ((u[..., 1] - m_y) / s_y) ** 2))


def emission_gaussian(params, x0, d) -> G.Gaussian:
    r""":math:`E_s(x; p) = \tilde N_E((x - x_0)/d)` as a Gaussian: mean :math:`x_0 + d\,(0, m_y)`,
    covariance :math:`d^2 \mathrm{diag}(s_x^2, s_y^2)`, peak :math:`c_E` (Sec. 4.2).
    ``params`` = (c_E, s_x, s_y, m_y) (:meth:`MonitorEmission.as_array`; may be traced, so that the
    monitor calibration differentiates through it), ``x0``: (..., 2), ``d``: (...)."""
    x0, d = jnp.asarray(x0), jnp.asarray(d)
    c_E, s_x, s_y, m_y = jnp.asarray(params, dtype=d.dtype)
    m = x0 + d[..., None] * jnp.stack([jnp.zeros((), x0.dtype), m_y.astype(x0.dtype)])
    S = G.diag2((d * s_x) ** 2, (d * s_y) ** 2)
    return G.Gaussian(jnp.broadcast_to(c_E, d.shape), m, S)


def binary_frames(h, n_frames: int = 256) -> np.ndarray:
    r"""The thresholded time-varying frames :math:`\tilde h(x; s_k) = H(h(x) - s_k)` (Sec. 4.2).

    ``s_k = (k + 1/2) / n_frames`` samples the exposure time; with 8-bit levels
    ``h = q/255`` and ``n_frames = 255`` the frame average equals ``h`` exactly.
    Returns a boolean array of shape ``(n_frames, *h.shape)``.
    """
    h = np.asarray(h, dtype=np.float64)
    if not np.all(np.isfinite(h)):
        raise ValueError("pattern contains NaN or infinite values")
    if np.any((h < 0) | (h > 1)):
        raise ValueError(f"grey levels must lie in [0, 1], got range [{h.min()}, {h.max()}]")
    if int(n_frames) != n_frames or n_frames < 1:
        raise ValueError(f"n_frames must be a positive integer, got {n_frames}")
    s = (np.arange(n_frames) + 0.5) / n_frames
    return h[None, ...] > s.reshape((-1,) + (1,) * h.ndim)


def gamma_response(level, gamma: float = 2.2):
    """A display's radiance for a drive level in [0, 1], ``level ** gamma`` (a typical sRGB-like panel)."""
    return np.asarray(level, dtype=np.float64) ** gamma


def exposure(frames, response=gamma_response) -> np.ndarray:
    """Time-integrated radiance of a frame sequence ``(n_frames, ...)`` shown through ``response``,
    normalised by the exposure time (the mean over frames)."""
    return np.mean(response(np.asarray(frames, dtype=np.float64)), axis=0)
