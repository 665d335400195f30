r"""Priors of the MAP fit (paper Sec. 7, 7.1, App. E).

Every prior is a residual that is *linear* in the unknowns ``theta`` (:data:`paper_repro.model.UNKNOWNS`):

* point-wise Gaussian priors :math:`(u_k - \mu_k)/\nu_k` (App. E): :math:`a_d`: (0, 1),
  :math:`a_s`: (0, 0.5), :math:`\log\sigma`: (-3, 1), :math:`\log(\gamma-1)`: (-1, 0.5),
  tangent normals: (0, 0.1);
* in the coupled low-resolution stages (Sec. 7.1), weighted finite differences of the albedos
  (data-dependent weights, :func:`albedo_weights`), unit-weight finite differences of
  :math:`\log\sigma` and :math:`\log(\gamma-1)`, and the curl of the tangent normal map
  :math:`(-D_y n_x + D_x n_y)/0.01` (integrability), all scaled by :math:`32/w` at a stage of
  width :math:`w`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ..model import ALBEDOS, LOG_GAMMA_M1, LOG_SIGMA, N_UNKNOWNS, N_X, N_Y


@dataclass(frozen=True)
class PointPriors:
    """Means and deviations of the point-wise priors (App. E), per unknown group."""

    a_d: tuple = (0.0, 1.0)
    a_s: tuple = (0.0, 0.5)
    log_sigma: tuple = (-3.0, 1.0)
    log_gamma_minus_1: tuple = (-1.0, 0.5)
    normal: tuple = (0.0, 0.1)

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(mu, nu), each (10,), in the order of :data:`paper_repro.model.UNKNOWNS`."""
        groups = [self.a_d] * 3 + [self.a_s] * 3 + [self.log_sigma, self.log_gamma_minus_1] + [self.normal] * 2
        mu, nu = np.array(groups, dtype=np.float64).T
        return mu, nu


@dataclass(frozen=True)
class SmoothnessPriors:
    """Weights of the spatial priors of the coupled stages (Sec. 7.1, App. E)."""

    curl_std: float = 0.01  # residual (-D_y n_x + D_x n_y) / 0.01
    log_sigma_weight: float = 1.0
    log_gamma_weight: float = 1.0
    albedo_scale: float = 0.5  # weight = 0.5 / |derivative of the normalised DC image|
    reference_width: float = 32.0  # relaxation 32 / w
    max_albedo_weight: float = 100.0  # caps 0.5 / |derivative| where the data are flat


class Smoothness(NamedTuple):
    """Edge weights of one stage: albedo weights along x (h, w-1, 6) and y (h-1, w, 6) for the
    six albedo unknowns, and the scalar weights of log sigma, log(gamma-1) and the curl (all
    including the 32/w relaxation)."""

    wx: jnp.ndarray
    wy: jnp.ndarray
    w_sigma: float
    w_gamma: float
    w_curl: float


def albedo_weights(dc_measured: Float[np.ndarray, "w w 3"], dc_diffuse: Float[np.ndarray, "w w"], dc_specular: Float[np.ndarray, "w w"], cfg: SmoothnessPriors = SmoothnessPriors()):
    r"""App. E's data-dependent albedo smoothness weights, (h, w-1, 6) along x and (h-1, w, 6) along y.

    The measured DC image (h, w, 3) is divided by the DC that a perfectly diffuse (resp.
    perfectly specular) material would give at each point; the weight of a finite difference is
    :math:`\tfrac12 / |\partial|` of that normalised image (capped at ``max_albedo_weight``), so
    that edges in the data relax the smoothness of the albedos."""
    def weights(ratio):
        gx = np.abs(np.diff(ratio, axis=1))
        gy = np.abs(np.diff(ratio, axis=0))
        cap = lambda g: np.minimum(cfg.albedo_scale / np.maximum(g, 1e-12), cfg.max_albedo_weight)
        return cap(gx), cap(gy)

    dc = np.asarray(dc_measured, dtype=np.float64)
    dx, dy = weights(dc / np.asarray(dc_diffuse)[..., None])
    sx, sy = weights(dc / np.asarray(dc_specular)[..., None])
    return np.concatenate([dx, sx], -1), np.concatenate([dy, sy], -1)


def stage_smoothness(wx, wy, width: int, cfg: SmoothnessPriors = SmoothnessPriors()) -> Smoothness:
    """The stage's weights: everything scaled by the relaxation ``reference_width / width``."""
    relax = cfg.reference_width / width
    return Smoothness(jnp.asarray(wx * relax, jnp.float32), jnp.asarray(wy * relax, jnp.float32), cfg.log_sigma_weight * relax,
                      cfg.log_gamma_weight * relax, relax / cfg.curl_std)


def smoothness_residual(theta: Float[Array, "h w 10"], s: Smoothness) -> Float[Array, " R"]:
    r"""The spatial prior residuals of an image of unknowns ``theta`` (h, w, 10), a flat vector
    (linear in ``theta``). Normals use world orientation: x along columns, y along rows
    *upwards* (row 0 is the top of the sample), so the curl is
    :math:`\partial_x n_y - \partial_y n_x` with :math:`\partial_y = -` (row difference)."""
    dx = theta[:, 1:] - theta[:, :-1]  # (h, w-1, 10)
    dy = theta[:-1] - theta[1:]  # upwards: row i (higher y) minus row i+1
    parts = [
        (s.wx * dx[..., ALBEDOS]).ravel(),
        (s.wy * dy[..., ALBEDOS]).ravel(),
        s.w_sigma * dx[..., LOG_SIGMA].ravel(), s.w_sigma * dy[..., LOG_SIGMA].ravel(),
        s.w_gamma * dx[..., LOG_GAMMA_M1].ravel(), s.w_gamma * dy[..., LOG_GAMMA_M1].ravel(),
    ]
    nx, ny = theta[..., N_X], theta[..., N_Y]
    # curl on the cells between 2x2 pixels: both differences averaged over the cell's two sides
    dny_dx = 0.5 * ((ny[:-1, 1:] - ny[:-1, :-1]) + (ny[1:, 1:] - ny[1:, :-1]))
    dnx_dy = 0.5 * ((nx[:-1, :-1] - nx[1:, :-1]) + (nx[:-1, 1:] - nx[1:, 1:]))
    parts.append(s.w_curl * (dny_dx - dnx_dy).ravel())
    return jnp.concatenate(parts)


def smoothness_diagonal(shape: tuple[int, int], s: Smoothness) -> Float[Array, "h w 10"]:
    r"""diag(R^T R) of :func:`smoothness_residual` (h, w, 10) (for the block-Jacobi preconditioner)."""
    h, w = shape
    z = lambda *shp: jnp.zeros(shp, s.wx.dtype)
    d = z(h, w, N_UNKNOWNS)
    ex = z(h, w, 6).at[:, 1:].add(s.wx**2).at[:, :-1].add(s.wx**2)
    ey = z(h, w, 6).at[1:].add(s.wy**2).at[:-1].add(s.wy**2)
    d = d.at[..., ALBEDOS].set(ex + ey)
    deg = z(h, w).at[:, 1:].add(1.0).at[:, :-1].add(1.0).at[1:].add(1.0).at[:-1].add(1.0)
    d = d.at[..., LOG_SIGMA].set(s.w_sigma**2 * deg).at[..., LOG_GAMMA_M1].set(s.w_gamma**2 * deg)
    cells = z(h, w).at[:-1, :-1].add(1.0).at[1:, :-1].add(1.0).at[:-1, 1:].add(1.0).at[1:, 1:].add(1.0)
    return d.at[..., N_X].set(0.25 * s.w_curl**2 * cells).at[..., N_Y].set(0.25 * s.w_curl**2 * cells)


def smoothness_normal_matrix(s: Smoothness, shape):
    """``v -> R^T R v`` for :func:`smoothness_residual` (linear, exact adjoint by autodiff)."""
    zero = jnp.zeros(shape + (N_UNKNOWNS,), s.wx.dtype)
    _, vjp = jax.vjp(lambda t: smoothness_residual(t, s), zero)
    return lambda v: vjp(smoothness_residual(v, s))[0]
