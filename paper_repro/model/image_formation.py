r"""The full image formation model: predicted spectra for every pixel (paper Sec. 6, Eq. 9-12).

Each pixel :math:`p_i` sees (Eq. 9) :math:`L_j = \int f_0(x)\,g_j(x)\,dx` with

.. math::  f_0(x) = \Big[a_d A(x) \sum_{k=1}^3 N_{D,k}(x) + a_s \sum_{l=1}^2 N_{S,l}(x)\Big] N_W(x) N_E(x),

whose Fourier transform is closed-form (Eq. 10-12):

.. math::  \hat f_0(\omega) = a_d \sum_k \hat A_{DWE,k}(\omega)\,\hat N_{DWE,k}(\omega)
           + a_s \sum_l \widehat{N_{S,l} N_{WE}}(\omega),

with :math:`N_{DWE,k} = N_{D,k}N_WN_E`, :math:`N_{WE} = N_WN_E` and the affine rule of
:func:`paper_repro.model.gaussians.affine_fourier` for :math:`\hat A_{DWE,k}`. (The extracted paper
text prints :math:`\hat N_{S,l}\hat N_{WE}`; the transform of the *product* is meant, as the
primal model shows, and is what is computed here.)

The geometry-only terms are computed once per capture (:func:`precompute`, "in a
pre-processing pass", Sec. 6). Because :math:`A` is linear in the unit normal, the whole
diffuse spectrum is :math:`\sum_c n_c K_c(\omega)` with three precomputed spectra :math:`K_c`.

Unknowns per pixel (Sec. 7), in this order (:data:`UNKNOWNS`): :math:`a_d` (RGB),
:math:`a_s` (RGB), :math:`\log\sigma`, :math:`\log(\gamma - 1)`, and the normal in tangent form
:math:`n \propto (n_x, n_y, 1)`.
"""

from __future__ import annotations

from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Complex, Float

from ..capture import patterns
from . import blocks, diffuse, fresnel, gaussians as G, microfacet, specular
from ._checks import require
from .emission import MonitorEmission, emission_gaussian
from ..capture.setup import Setup

UNKNOWNS = ("a_d_r", "a_d_g", "a_d_b", "a_s_r", "a_s_g", "a_s_b", "log_sigma", "log_gamma_minus_1", "n_x", "n_y")
"""Names of the 10 per-pixel unknowns, in the order of the last axis of ``theta`` (Sec. 7)."""
N_UNKNOWNS = len(UNKNOWNS)
A_D, A_S, LOG_SIGMA, LOG_GAMMA_M1, N_X, N_Y = slice(0, 3), slice(3, 6), 6, 7, 8, 9
ALBEDOS, Q, NORMAL_XY = slice(0, 6), slice(6, 10), slice(8, 10)
"""Positions in ``theta``: the albedos (linear unknowns), ``Q`` = (log sigma, log(gamma - 1), n_x,
n_y) (the non-linear ones, on which the spectra of unit albedos depend) and the tangent normal."""


def pack(a_d, a_s, sigma, gamma, n_xy) -> np.ndarray:
    """Build ``theta`` (..., 10) from albedos (..., 3), sigma, gamma (...) and tangent normals (..., 2)."""
    sigma, gamma = np.asarray(sigma, dtype=np.float64), np.asarray(gamma, dtype=np.float64)
    if np.any(~(sigma > 0)):
        raise ValueError("glossiness sigma must be > 0")
    if np.any(~(gamma > 1)):
        raise ValueError("kurtosis gamma must be > 1 (the fit uses log(gamma - 1))")
    a_d, a_s, n_xy = (np.asarray(v, dtype=np.float64) for v in (a_d, a_s, n_xy))
    shape = np.broadcast_shapes(a_d.shape[:-1], a_s.shape[:-1], sigma.shape, gamma.shape, n_xy.shape[:-1])
    parts = [
        np.broadcast_to(a_d, shape + (3,)),
        np.broadcast_to(a_s, shape + (3,)),
        np.broadcast_to(np.log(sigma), shape)[..., None],
        np.broadcast_to(np.log(gamma - 1.0), shape)[..., None],
        np.broadcast_to(n_xy, shape + (2,)),
    ]
    return np.concatenate(parts, axis=-1)


def unpack(theta: Float[Array, "... 10"]):
    """Split ``theta`` (..., 10) into ``(a_d, a_s, sigma, gamma, n)`` with ``n`` the unit normal (..., 3)."""
    theta = jnp.asarray(theta)
    return (
        theta[..., A_D],
        theta[..., A_S],
        jnp.exp(theta[..., LOG_SIGMA]),
        1.0 + jnp.exp(theta[..., LOG_GAMMA_M1]),
        tangent_normal(theta[..., N_X], theta[..., N_Y]),
    )


def tangent_normal(n_x: Float[Array, "..."], n_y: Float[Array, "..."]) -> Float[Array, "... 3"]:
    r"""Unit normal :math:`(n_x, n_y, 1)/\sqrt{1 + n_x^2 + n_y^2}` from its tangent form (Sec. 7)."""
    v = jnp.stack([n_x, n_y, jnp.ones_like(n_x)], axis=-1)
    return v / jnp.linalg.norm(v, axis=-1, keepdims=True)


SPECULAR_LOBES = {"microfacet": (1.0, specular.BECKMANN), "app_c": (0.0, specular.BECKMANN), "ggx": (1.0, specular.GGX)}
"""The specular lobes the model can predict, by name: the switch that
:func:`paper_repro.model.microfacet.corrected_product` takes and the lobe's
:class:`~paper_repro.model.specular.LobeMixture`. ``"app_c"`` (0) is the paper's (App. C's
normalised half-vector Gaussians, linearised onto the screen); ``"microfacet"`` (1, this project's
default) replaces each lobe's product with :math:`N_{WE}` by the Gaussian with the moments of the
Beckmann microfacet lobe times :math:`N_{WE}` (:mod:`paper_repro.model.microfacet`), the lobe that
:mod:`paper_repro.render` and the exported renderer scenes draw; ``"ggx"`` (this project's) does the
same for App. C's pair made of two GGX lobes, eight Gaussians
(:data:`paper_repro.model.specular.GGX`)."""


def lobe_strength(lobe: str) -> float:
    """The switch (0 or 1) of a lobe name of :data:`SPECULAR_LOBES`; ``ValueError`` for another name."""
    return _lobe(lobe)[0]


def _lobe(lobe: str):
    if lobe not in SPECULAR_LOBES:
        raise ValueError(f"specular lobe must be one of {tuple(SPECULAR_LOBES)}, got {lobe!r}")
    return SPECULAR_LOBES[lobe]


class ScreenFrame(NamedTuple):
    """Capture-wide constants: screen frame T, origin t, front normal n_s, frequencies (F, 2), the
    specular lobe's switch and mixture (:data:`SPECULAR_LOBES`) and the Fresnel law across it
    (``fresnel_eta``: 0 for Schlick's at ``fresnel_f0``, else the dielectric's index;
    :func:`paper_repro.model.fresnel.ratio`); arrays, traced."""

    T: Float[Array, "3 2"]
    t: Float[Array, "3"]
    screen_normal: Float[Array, "3"]
    omega: Float[Array, "F 2"]
    microfacet: Float[Array, ""]
    mixture: specular.LobeMixture
    fresnel_eta: Float[Array, ""]
    fresnel_f0: Float[Array, ""]


class PixelGeometry(NamedTuple):
    """Per-pixel geometry-only terms (Sec. 6's pre-processing pass), leading axis = pixels."""

    p: Float[Array, "P 3"]
    omega_o: Float[Array, "P 3"]
    we: G.Gaussian  # N_WE = N_W N_E, batch (P,)
    K: Complex[Array, "P 3 F"]  # diffuse spectra for n = e_x, e_y, e_z


class Precomputed(NamedTuple):
    """Everything :func:`spectrum` needs besides the unknowns."""

    pixels: PixelGeometry
    frame: ScreenFrame

    @property
    def n_pixels(self) -> int:
        return self.pixels.p.shape[0]


def precompute(
    setup: Setup, points, emission: MonitorEmission | None = None, frequencies=None, dtype=None, lobe: str = "microfacet",
    ior: float | None = None, metal: bool = False,
) -> Precomputed:
    r"""Geometry-only terms for sample points ``points`` (..., 3), flattened to (P, 3) (Sec. 6).

    Computes :math:`N_{WE}` and the diffuse spectra
    :math:`K_c(\omega) = \sum_k \mathcal F[A_c N_{DWE,k}](\omega)`, :math:`A_c` the affine factor of
    Eq. (8) for :math:`n = e_c`, at ``frequencies`` (default: the 33 of Sec. 8); ``lobe`` names the
    specular lobe of :data:`SPECULAR_LOBES`; the Fresnel factor across the lobe
    (:mod:`paper_repro.model.microfacet`) is Schlick's at :math:`F_0 = 0.06` (Sec. 5.2), or the
    exact dielectric's of index ``ior``, or with ``metal`` Schlick's at a metal's grey
    :data:`~paper_repro.model.fresnel.METAL_F0`.
    Raises ``ValueError`` for wrong shapes, NaNs, points behind the screen, an index not above 1,
    or an index for a metal.
    """
    if ior is not None and not (np.isfinite(ior) and ior > 1):
        raise ValueError(f"the index of refraction must be a number above 1 (1.5 for most plastics), got {ior}")
    if ior is not None and metal:
        raise ValueError("a metal has no real index of refraction: give ior (a dielectric) or metal, not both")
    strength, mixture = _lobe(lobe)
    emission = MonitorEmission() if emission is None else emission
    omega = patterns.check_frequencies(patterns.capture_frequencies() if frequencies is None else frequencies)
    p = np.asarray(points, dtype=np.float64)
    p = p.reshape(-1, 3) if p.ndim >= 1 and p.shape[-1] == 3 else p
    x0, d = setup.foot(p)  # validates shape, finiteness, front side
    omega_o = setup.view_direction(p)
    if np.any(omega_o[:, 2] <= 0):
        raise ValueError("the camera must see the sample's front side (E above the sample plane)")
    dt = jnp.asarray(1.0).dtype if dtype is None else jnp.dtype(dtype)
    law = (0.0 if ior is None else ior, fresnel.METAL_F0 if metal else fresnel.F0)  # fresnel_eta, fresnel_f0
    frame = ScreenFrame(*(jnp.asarray(v, dtype=dt) for v in (setup.T, setup.t, setup.screen_normal, omega, strength)),
                        mixture.cast(dt), *(jnp.asarray(v, dtype=dt) for v in law))
    p, x0, d, omega_o = (jnp.asarray(v, dtype=dt) for v in (p, x0, d, omega_o))
    # in blocks of pixels: one compiled program whatever the number of points
    params = jnp.asarray(emission.as_array(), dtype=dt)
    we, K = blocks.map_blocks(lambda b: geometry_terms(*b, frame, setup.aspect, params), (p, x0, d))
    return Precomputed(PixelGeometry(p, omega_o, *jax.tree.map(jnp.asarray, (we, K))), frame)


@partial(jax.jit, static_argnames=("aspect",))
def geometry_terms(p, x0, d, frame: ScreenFrame, aspect: float, emission_params):
    r"""The per-pixel terms of :func:`precompute` that the emission enters: the window times the
    emission :math:`N_{WE}` (Sec. 4.2, 6) and the diffuse spectra :math:`K_c` (Eq. 11-12, App. B),
    for points ``p`` (P, 3) with feet ``x0`` (P, 2) and distances ``d`` (P,). ``emission_params``:
    (c_E, s_x, s_y, m_y), traced (one compiled program for every emission; the monitor
    calibration differentiates through it)."""
    w = jax.tree.map(lambda v: jnp.asarray(v, dtype=d.dtype), G.window_gaussian(aspect))
    we = G.product(w, emission_gaussian(emission_params, x0, d))
    dwe = G.product(diffuse.inverse_distance4(x0, d), G.expand(we))  # batch (P, 3)
    # Affine factor for each basis normal e_c: a_c = d/pi T[c, :], b_c = d/pi (t - p)_c  (Eq. 8)
    eye = jnp.eye(3, dtype=d.dtype)
    a, b = diffuse.affine_factor(eye[None, :, :], p[:, None, :], frame.T, frame.t, d[:, None])  # (P,3,2), (P,3)
    dwe_c = jax.tree.map(lambda v: v[:, None], dwe)  # batch (P, 1, 3): leading axis, broadcast against 3 normals
    K = G.affine_fourier(a[:, :, None, :], b[:, :, None], dwe_c, frame.omega).sum(axis=2)  # (P, 3, F)
    return we, K


def _check_theta(theta, pre: Precomputed):
    theta = jnp.asarray(theta)
    if theta.shape != (pre.n_pixels, N_UNKNOWNS):
        raise ValueError(f"theta must have shape ({pre.n_pixels}, {N_UNKNOWNS}) for this geometry, got {theta.shape}")
    require(jnp.isfinite(theta), "theta contains NaN or infinite values", theta)
    return theta


def diffuse_spectrum(n: Float[Array, "P 3"], pixels: PixelGeometry) -> Complex[Array, "P F"]:
    r"""Diffuse geometric spectrum :math:`\sum_k \hat A_{DWE,k}\hat N_{DWE,k} = \sum_c n_c K_c` (Eq. 11-12)."""
    return jnp.einsum("...c,...cf->...f", n.astype(pixels.K.real.dtype), pixels.K)


def specular_transform_params(q, pixels: PixelGeometry, frame: ScreenFrame):
    r"""Parameters of the transforms of the two products :math:`N_{S,l} N_{WE}` (App. C, Eq. 11).

    Each transform is :math:`\exp(\ell_l - \frac12\omega^\top S_l\omega - i\omega^\top m_l)` with
    :math:`\ell_l = \log(2\pi c_l\sqrt{\det S_l})`, kept in log form so that far-off lobes
    underflow gracefully. ``q`` = (log sigma, log(gamma - 1), n_x, n_y), shape (..., 4).
    Returns ``ell`` (..., K), ``m`` (..., K, 2), ``S`` (..., K, 2, 2) and ``hits`` (...)
    (False where the mirror ray misses the screen plane; the lobe is then dropped). A lobe whose
    product is not finite (a mirror ray that meets the screen plane nearly edge-on, as a normal
    tilted away from a turned screen gives) is dropped too: ``ell`` far below any value, so
    that its transform and the transform's derivatives are 0.
    """
    n = tangent_normal(q[..., 2], q[..., 3])
    sigma, gamma = jnp.exp(q[..., 0]), 1.0 + jnp.exp(q[..., 1])
    lobes, hits = specular.screen_lobes(pixels.p, n, pixels.omega_o, sigma, gamma, frame.T, frame.t, frame.screen_normal,
                                        frame.mixture)
    log_c, m, S = G.log_product(lobes, G.expand(pixels.we))
    widths = specular.component_widths(sigma, gamma, frame.mixture)
    lobe = lambda v: v[..., None, :]
    log_c, m, S = microfacet.corrected_product(log_c, m, S, lobes, lobe(pixels.p), lobe(n), lobe(pixels.omega_o), widths,
                                               frame.T, frame.t, frame.screen_normal, frame.microfacet, frame.mixture,
                                               eta=frame.fresnel_eta, f0=frame.fresnel_f0)
    ell = jnp.log(2 * jnp.pi) + log_c + 0.5 * jnp.log(G.det2(S))  # log of the transform at 0
    ok = jnp.isfinite(ell) & jnp.isfinite(m).all(-1) & jnp.isfinite(S).all((-2, -1))
    eye = jnp.eye(2, dtype=S.dtype)
    return jnp.where(ok, ell, DROPPED), jnp.where(ok[..., None], m, 0.0), jnp.where(ok[..., None, None], S, eye), hits


DROPPED = -1e4
"""``ell`` of a dropped lobe (:func:`specular_transform_params`): exp of it is 0 in float32 and float64."""


def _lobe_transforms(ell, m, S, hits, omega):
    """Per-lobe transforms exp(ell - w^T S w / 2 - i w.m), (..., K, F); zero where ``hits`` is False."""
    wx, wy = omega[:, 0], omega[:, 1]
    spread = wx**2 * S[..., None, 0, 0] + 2 * wx * wy * S[..., None, 0, 1] + wy**2 * S[..., None, 1, 1]
    phase = wx * m[..., None, 0] + wy * m[..., None, 1]
    val = jnp.exp((ell[..., None] - 0.5 * spread) - 1j * phase)
    return jnp.where(hits[..., None, None], val, 0.0)


def specular_spectrum(q: Float[Array, "P 4"], pixels: PixelGeometry, frame: ScreenFrame) -> Complex[Array, "P F"]:
    r"""Specular geometric spectrum :math:`\sum_l \mathcal F[N_{S,l} N_{WE}](\omega)` (Eq. 10-11), (..., F)."""
    ell, m, S, hits = specular_transform_params(q, pixels, frame)
    return _lobe_transforms(ell, m, S, hits, frame.omega).sum(axis=-2)


def geometric_spectra(q: Float[Array, "P 4"], pixels: PixelGeometry, frame: ScreenFrame):
    """The diffuse and specular spectra (..., F) of unit albedos (Eq. 10's two sums without
    :math:`a_d`, :math:`a_s`), from the non-linear unknowns q = (log sigma, log(gamma - 1), n_x, n_y)."""
    n = tangent_normal(q[..., 2], q[..., 3])
    return diffuse_spectrum(n, pixels), specular_spectrum(q, pixels, frame)


@jax.jit
def _spectrum(theta, pre: Precomputed):
    Dsp, Ssp = geometric_spectra(theta[..., Q], pre.pixels, pre.frame)
    return theta[:, None, A_D] * Dsp[..., None] + theta[:, None, A_S] * Ssp[..., None]


def spectrum(theta: Float[Array, "P 10"], pre: Precomputed, check: bool = True) -> Complex[Array, "P F 3"]:
    r"""Predicted measurements :math:`\hat f_0(\omega_j; p_i, \ldots)` (Eq. 10) for all pixels,
    frequencies and colour channels. ``theta``: (P, 10). ``check=False`` skips the shape and
    finiteness checks (for the fit's inner loops, which may carry non-finite pixels)."""
    return _spectrum(_check_theta(theta, pre) if check else theta, pre)


class GeometricJacobian(NamedTuple):
    """Compact exact Jacobian of the prediction: ``Z = a_d D + a_s S`` per channel, so
    dZ/da_d = D, dZ/da_s = S and dZ/dq = a_d dD/dq + a_s dS/dq, q = theta[6:10]."""

    D: Complex[Array, "P F"]
    S: Complex[Array, "P F"]
    dD: Complex[Array, "P F 4"]
    dS: Complex[Array, "P F 4"]


@jax.jit
def _geometric_jacobian(theta, pre: Precomputed) -> GeometricJacobian:
    # The specular transform is exp(ell - w^T S w/2 - i w.m) per lobe, so for any unknown u,
    # d/du = transform * (d ell - w^T dS w / 2 - i w.dm): differentiate the few per-pixel
    # parameters (forward mode), then apply that rule at every frequency.
    q = theta[:, Q]
    omega = pre.frame.omega

    def params(qi, pix):
        ell, m, S, hits = specular_transform_params(qi, pix, pre.frame)
        return (ell, m, S), (ell, m, S, hits)

    d_params, (ell, m, S, hits) = jax.vmap(jax.jacfwd(params, has_aux=True))(q, pre.pixels)
    # a lobe that meets the screen plane nearly edge-on can have a finite value but no finite
    # derivative (a square root at 0): there the step is left to the other unknowns
    d_ell, d_m, d_S = (jnp.where(jnp.isfinite(d), d, 0.0) for d in d_params)  # (P,K,4), (P,K,2,4), (P,K,2,2,4)
    wx, wy = omega[:, 0], omega[:, 1]
    lobe = _lobe_transforms(ell, m, S, hits, omega)  # (P, K, F)

    def quad(A):  # w^T A w for a (..., 2, 2, U) array of matrices, -> (..., F, U)
        return wx[:, None] ** 2 * A[..., None, 0, 0, :] + (2 * wx * wy)[:, None] * A[..., None, 0, 1, :] + wy[:, None] ** 2 * A[..., None, 1, 1, :]

    d_phase = wx[:, None] * d_m[..., None, 0, :] + wy[:, None] * d_m[..., None, 1, :]  # (P, K, F, 4)
    d_log = (d_ell[:, :, None, :] - 0.5 * quad(d_S)) - 1j * d_phase
    Ssp = lobe.sum(axis=1)
    dS = (lobe[..., None] * d_log).sum(axis=1)
    # Diffuse: D = n(q) . K, so dD/dq = (dn/dq) . K (no dependence on sigma, gamma).
    def normal(qi):
        n = tangent_normal(qi[2], qi[3])
        return n, n

    dn, n = jax.vmap(jax.jacfwd(normal, has_aux=True))(q)  # (P,3,4), (P,3)
    K = pre.pixels.K
    Dsp = jnp.einsum("pc,pcf->pf", n.astype(K.real.dtype), K)
    dD = jnp.einsum("pcu,pcf->pfu", dn.astype(K.real.dtype), K)
    return GeometricJacobian(Dsp, Ssp, dD, dS)


def geometric_jacobian(theta: Float[Array, "P 10"], pre: Precomputed, check: bool = True) -> GeometricJacobian:
    """The Jacobian of :func:`spectrum` in compact form (:class:`GeometricJacobian`): exact, and
    all that a Gauss-Newton or Levenberg-Marquardt step needs, without the (P, F, 3, 10) array
    (``check`` as in :func:`spectrum`)."""
    return _geometric_jacobian(_check_theta(theta, pre) if check else theta, pre)


@jax.jit
def _assemble(theta, gj: GeometricJacobian):
    a_d, a_s = theta[:, None, A_D], theta[:, None, A_S]  # (P, 1, 3)
    Z = a_d * gj.D[..., None] + a_s * gj.S[..., None]
    eye = jnp.eye(3, dtype=Z.real.dtype)
    J_q = a_d[..., None] * gj.dD[:, :, None, :] + a_s[..., None] * gj.dS[:, :, None, :]  # (P, F, 3, 4)
    J = jnp.concatenate([gj.D[..., None, None] * eye, gj.S[..., None, None] * eye, J_q], axis=-1)
    return Z, J


def spectrum_and_jacobian(theta: Float[Array, "P 10"], pre: Precomputed) -> tuple[Complex[Array, "P F 3"], Complex[Array, "P F 3 10"]]:
    """Predicted spectrum (P, F, 3) and its full Jacobian (P, F, 3, 10) with respect to ``theta``
    (exact: forward-mode differentiation of the per-pixel transform parameters)."""
    theta = _check_theta(theta, pre)
    return _assemble(theta, _geometric_jacobian(theta, pre))


# --- primal domain (Eq. 9) ----------------------------------------------------


def primal_terms(x, theta, p, setup: Setup, emission: MonitorEmission | None = None, lobe: str = "microfacet"):
    r"""The terms of :math:`f_0` evaluated pointwise at screen points ``x`` (..., 2) for one pixel
    (``p`` (3,), ``theta`` (10,)), *without* albedos (Fig. 5):

    ``diffuse`` (..., 3): :math:`A(x) N_{D,k}(x) N_W(x) N_E(x)` for k = 1..3, and
    ``specular`` (..., K): :math:`N_{S,l}(x) N_W(x) N_E(x)` for the lobe's K Gaussians (App. C's pair:
    l = 1, 2; zero where the mirror ray misses).
    Every factor is evaluated from its definition (App. B, App. C, Sec. 4.2-4.3), with no Fourier
    algebra; ``lobe`` names the specular lobe (:data:`SPECULAR_LOBES`). Traceable: ``jit`` it with
    ``setup``, ``emission`` and ``lobe`` static.
    """
    emission = MonitorEmission() if emission is None else emission
    theta = jnp.asarray(theta)
    dt = theta.dtype
    x, p = jnp.asarray(x, dtype=dt), jnp.asarray(p, dtype=dt)
    _, _, sigma, gamma, n = unpack(theta)
    T, t, ns, E = (jnp.asarray(v, dtype=dt) for v in (setup.T, setup.t, setup.screen_normal, setup.E))
    x0, d = (p - t) @ T, jnp.dot(p - t, ns)
    require(d > 0, "the sample point is behind or on the screen plane (d(p) <= 0)", d)
    omega_o = (E - p) / jnp.linalg.norm(E - p)
    a, b = diffuse.affine_factor(n, p, T, t, d)
    A = x @ a + b
    we = jnp.exp(-0.5 * (x[..., 0] ** 2 + (setup.aspect * x[..., 1]) ** 2)) * emission.radiance(x, x0, d)
    ND = G.evaluate(diffuse.inverse_distance4(x0, d), x[..., None, :])  # (..., 3)
    strength, mixture = _lobe(lobe)
    mixture = mixture.cast(dt)
    lobes, hits = specular.screen_lobes(p, n, omega_o, sigma, gamma, T, t, ns, mixture)
    NS = G.evaluate(lobes, x[..., None, :])  # (..., K)
    if strength:  # the microfacet lobe's moments times N_WE (paper_repro.model.microfacet)
        we_g = G.product(G.window_gaussian(setup.aspect), emission.gaussian(x0, d))
        log_c, m, S = G.log_product(lobes, G.expand(we_g))
        widths = specular.component_widths(sigma, gamma, mixture)
        log_c2, m2, S2 = microfacet.corrected_product(log_c, m, S, lobes, p, n, omega_o, widths, T, t, ns, 1.0, mixture)
        # the corrected product lobe x N_WE, divided by N_WE (multiplied back below)
        NS = G.evaluate(G.Gaussian(jnp.exp(log_c2), m2, S2), x[..., None, :]) / G.evaluate(we_g, x)[..., None]
    NS = jnp.where(hits, NS, 0.0)
    return (A * we)[..., None] * ND, we[..., None] * NS


def primal(x, theta, p, setup: Setup, emission: MonitorEmission | None = None, lobe: str = "microfacet"):
    """:math:`f_0(x)` of Eq. (9) for one pixel, RGB (..., 3), at screen points ``x`` (..., 2)."""
    dif, spec = primal_terms(x, theta, p, setup, emission, lobe)
    theta = jnp.asarray(theta)
    return dif.sum(-1)[..., None] * theta[A_D] + spec.sum(-1)[..., None] * theta[A_S]
