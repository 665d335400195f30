r"""Per-pixel uncertainty of the fitted maps: a Laplace approximation at the per-pixel solution.

The per-pixel stage (Sec. 7.1) minimises, independently per pixel,
:math:`C(\theta) = \sum_{f,c} w_{fc} |r_{fc}(\theta)|^2 + \sum_i (\theta_i - \mu_i)^2 / \nu_i^2`
(data weighted by App. E's 160, point priors of App. E). Read as a negative log-posterior at an
unknown temperature :math:`T`, :math:`p(\theta) \propto \exp(-C(\theta) / (2T))`, its Laplace
approximation at the solution :math:`\hat\theta` is the Gaussian of covariance
:math:`\Sigma = T H^{-1}`, with :math:`H = J^\top W J + \mathrm{diag}(\nu^{-2})` the Gauss-Newton
matrix (half the Hessian; :func:`paper_repro.fit.lm.normal_equations`). :math:`T` is estimated per
pixel from the residual it leaves, the reduced chi-square
:math:`\hat T = \sum w |r|^2 / (n - 10)` over its :math:`n` valid real measurements: so the
uncertainty also grows where the model does not explain the data.

From :math:`\Sigma` (Laplace 1774; MacKay 1992, "A practical Bayesian framework for
backpropagation networks", Sec. 4, for its use as error bars): the standard deviations of
:math:`a_d` and :math:`a_s` per channel (:math:`a_s` at normal incidence, scaled like the map by
the capture's Fresnel factor, Sec. 5.2), of :math:`\log\sigma`, of the normal's angle (degrees,
through the Jacobian of :func:`paper_repro.model.tangent_normal`), and the :math:`a_d`-:math:`a_s`
correlation per channel, which is strongly negative where a weak wide lobe trades with the
diffuse term.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from .. import model
from ..model import blocks
from . import lm

MAPS = ("a_d_std", "a_s_std", "log_sigma_std", "normal_std_deg", "a_d_a_s_corr")
"""The uncertainty maps of a result store (:func:`laplace`)."""


@jax.jit
def _laplace_block(theta, data, pre, pri: lm.Priors):
    cost, _, H = lm.normal_equations(theta, data, pre, pri)
    n = sum(2.0 * jnp.sum(d.w > 0, axis=(1, 2)) for d in lm.captures(data, pre)[0])  # real measurements (real and imaginary parts)
    T = jnp.maximum(cost - lm.prior_cost(theta, pri), 0.0) / jnp.maximum(n - model.N_UNKNOWNS, 1.0)
    scale = jnp.sqrt(jnp.diagonal(H, axis1=-2, axis2=-1))  # equilibrated: H is badly scaled across unknowns
    Hs = H / (scale[:, :, None] * scale[:, None, :])
    cov = jnp.linalg.solve(Hs, jnp.broadcast_to(jnp.eye(model.N_UNKNOWNS, dtype=H.dtype), H.shape))
    cov = cov / (scale[:, :, None] * scale[:, None, :]) * T[:, None, None]
    return cov


def covariance(theta, data: lm.Data | tuple, pre: model.Precomputed | tuple, pri: lm.Priors) -> Float[Array, "P 10 10"]:
    r"""The Laplace covariance :math:`\hat T H^{-1}` (P, 10, 10) of the unknowns at ``theta``
    (P, 10) (module doc), in blocks of :data:`paper_repro.model.blocks.BLOCK` pixels; over
    several captures of the same pixels if ``data`` and ``pre`` are tuples
    (:func:`paper_repro.fit.lm.normal_equations`)."""
    datas, pres = lm.captures(data, pre)

    def one(part):
        th, ds, pixels = part
        return _laplace_block(th, ds, tuple(p._replace(pixels=x) for p, x in zip(pres, pixels)), pri)

    return blocks.map_blocks(one, (jnp.asarray(theta, jnp.float32), datas, tuple(p.pixels for p in pres)))


def summarize(theta, cov, fresnel_factor) -> dict:
    """The maps of :data:`MAPS` from unknowns ``theta`` (P, 10), their covariance (P, 10, 10) and
    the capture's Fresnel factor ``a_s / a_s_observed`` (P, 3) (module doc)."""
    theta, cov = np.asarray(theta, np.float64), np.asarray(cov, np.float64)
    var = np.diagonal(cov, axis1=-2, axis2=-1).clip(0)
    sd = np.sqrt(var)
    d, s = np.arange(3), np.arange(3, 6)
    corr = cov[:, d, s] / np.maximum(sd[:, d] * sd[:, s], 1e-30)
    # angle of the unit normal n(n_x, n_y): its Jacobian (3 x 2), propagated
    t = theta[:, [model.N_X, model.N_Y]]
    norm = np.sqrt(1 + (t**2).sum(-1))
    v = np.concatenate([t, np.ones((len(t), 1))], -1)
    Jn = (np.eye(3)[None, :, :2] - v[:, :, None] * t[:, None, :] / norm[:, None, None] ** 2) / norm[:, None, None]
    q = [model.N_X, model.N_Y]
    cov_n = Jn @ cov[:, q][:, :, q] @ np.swapaxes(Jn, 1, 2)
    return {"a_d_std": sd[:, d], "a_s_std": sd[:, s] * np.asarray(fresnel_factor, np.float64), "log_sigma_std": sd[:, model.LOG_SIGMA],
            "normal_std_deg": np.degrees(np.sqrt(np.trace(cov_n, axis1=-2, axis2=-1).clip(0))), "a_d_a_s_corr": np.clip(corr, -1, 1)}


def laplace(theta, data: lm.Data | tuple, pre: model.Precomputed | tuple, pri: lm.Priors, fresnel_factor) -> dict:
    """:func:`summarize` of :func:`covariance`: the uncertainty maps (P, ...) of a per-pixel fit."""
    return summarize(theta, covariance(theta, data, pre, pri), fresnel_factor)


def coverage(estimate, truth, std) -> dict:
    """Fractions of values whose truth lies within 1 and 2 standard deviations of the estimate
    (a calibrated Gaussian gives 0.683 and 0.954)."""
    z = np.abs(np.asarray(estimate, np.float64) - np.asarray(truth, np.float64)) / np.maximum(np.asarray(std, np.float64), 1e-30)
    z = z[np.isfinite(z)]
    return {"within_1_std": float(np.mean(z <= 1)), "within_2_std": float(np.mean(z <= 2)), "count": int(z.size)}
