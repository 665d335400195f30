r"""The simulator's quadrature: photos as integrals of the physical reflectance over the screen.

A pixel seeing the sample point :math:`p` records (Eq. 1, with the true reflectance)

.. math::  L = \int_{\text{screen}} f_r(\omega_i(x), \omega_o)\,(n^\top\omega_i)^+\,V(p, \omega_i)\,
           E\big(\tfrac{x - x_0}{d}\big)\,S(x)\,\frac{d}{D(x)^3}\,dx

(:math:`d/D^3` turns screen area into solid angle, :math:`V` is self-shadowing, :math:`E` the
panel's angular emission, :math:`S` the radiance of the LCD image, piecewise constant over its
pixels). The integrand is split, by linearity, into

* a **smooth part** (Lambert, and specular lobes wider than ``switch_std`` screen units):
  sampled on a global grid of nodes and integrated as its Catmull-Rom interpolant against the
  exact LCD image, :math:`\sum_n f(x_n) W_{n}`, :math:`W_n = \int \phi_n(x) S(x) dx` computed once
  per photo from the full-resolution LCD image (third-order accurate in the node spacing, with
  every LCD pixel and 8-bit level of the pattern kept);
* **narrow specular lobes**: each of the two mixture lobes on its own grid around the mirror
  point, laid out along the lobe's axes (through the Jacobian of the exact screen ->
  half-vector-plane map) to +-``local_radius`` standard deviations, against the continuous
  pattern (see :func:`_local_sums`). Accurate down to sigma = 0.004 (Blinn exponent 60 000),
  except where a lobe straddles the screen's edge (first-order there; the window is 0.7%).

The reflectance family is the per-sample :class:`.brdf.Material`. A coloured Fresnel mode (a
conductor) makes the specular integrand a function of the channel: it is then summed per RGB
channel. GGX lobes (:func:`.brdf.ggx`) have tails :math:`\propto |y|^{-4}` that no local grid of a
few standard deviations holds (9 % of the mass lies beyond 4.5 of them), so a narrow GGX lobe is
split by a smooth partition of unity: in the lobe's own units :math:`u` (:math:`\alpha` per
axis), the local grid, laid out to :math:`\pm(` ``local_radius`` + :data:`GGX_EXTRA_RADIUS` :math:`)`,
integrates it times :math:`\chi(|u|) = \tfrac12\operatorname{erfc}((|u| - r_c)/w)`
(:func:`ggx_taper`), and the global grid the rest, times :math:`1 - \chi` (smooth on the global
grid's scale), with no overlap and no gap.

None of this uses the analytic model's Gaussians: node placement only needs the mirror point.

One module: the simulator's screen quadrature is one algorithm (node placement, LCD-image
weights, the per-lobe grids and their compiled kernels share their data layout).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.scipy.special import erfc

from . import brdf
from .display import Display

GGX_EXTRA_RADIUS = 1.5
r"""A GGX lobe's local grid reaches ``local_radius`` + this, in units of its :math:`\alpha` (not
:math:`\sigma = \alpha/\sqrt2`): 6 by default, beyond which 2.7 % of its mass lies."""
GGX_TAPER = (2.0, 1.0)
r"""The partition of unity of a narrow GGX lobe (:func:`ggx_taper`): centre :math:`r_c` = the
local grid's radius minus the first number, width :math:`w` the second (units of :math:`\alpha`).
At the grid's edge :math:`\chi` = 2e-3 of a lobe 1/37^2 of its peak."""
GGX_MARGIN = 10.0
r"""Spectral margin of GGX local grids: the lobe's spectrum decays as :math:`e^{-\alpha|k|}`, not
as a Gaussian, so the highest integrated frequency keeps 10 (:math:`e^{-10}`), not 6, in hand."""


# --- photos: what the screen shows --------------------------------------------------------


@dataclass(frozen=True)
class Extra:
    """A non-sinusoidal screen image: 'window', 'black', 'white', 'disk' (centre x, y, radius in
    screen units) or 'square' (centre x, y, half side)."""

    kind: str
    params: tuple = ()

    @property
    def name(self) -> str:
        if not self.params:
            return self.kind
        return self.kind + "_" + "_".join(f"{v:+.3f}" for v in self.params)


@dataclass(frozen=True)
class PhotoSet:
    """Photos of one capture: four phase photos per frequency of ``frequencies`` (in that order,
    k = 0..3, Sec. 4.3), then the ``extras``."""

    frequencies: tuple = ()
    extras: tuple = ()

    @property
    def n_photos(self) -> int:
        return 4 * len(self.frequencies) + len(self.extras)

    def names(self) -> list[str]:
        out = [f"w{w[0]:+04d}{w[1]:+04d}_k{k}" for w in self.frequencies for k in range(4)]
        return out + [e.name for e in self.extras]


def _rectified(th):
    r"""The four phases :math:`\max(0, \sin(\theta + k\pi/2))`, k = 0..3, of Sec. 4.3 at phases
    ``th`` (..., F): (..., F, 4)."""
    s, c = jnp.sin(th), jnp.cos(th)
    return jnp.maximum(jnp.stack([s, c, -s, -c], axis=-1), 0.0)


def _phase_sums(g, xs, A, photos: PhotoSet, radius: float, n_max: int, margin: float = 6.0):
    r"""Sums :math:`\sum_n g_n \max(0, \sin(\theta_f(x_n) + k\pi/2))` of node values ``g``
    (B, n, n) on a local grid (nodes :math:`x = x_s + A u`, u on the square grid of
    ``linspace(-radius, radius, n)``, rows = u_2) over the phases
    :math:`\theta_f = \omega_f^\top x` of every frequency: (B, F, 4).

    On the grid :math:`\theta_f = \omega_f^\top x_s + \nu_f^\top u` with :math:`\nu_f = A^\top\omega_f`,
    so :math:`e^{im\theta}` factors into one exponential per axis and
    :math:`\sum_n g_n e^{im\theta_n} = e^{im\omega^\top x_s}\sum_r e^{im\nu_2 u_r}\sum_c g_{rc}e^{im\nu_1 u_c}`
    (a matrix product, no per-node transcendental). The rectified sine's Fourier series,
    :math:`\max(0, \sin\phi) = \tfrac1\pi + \tfrac12\sin\phi - \tfrac2\pi\sum_{n\ge1}
    \frac{\cos 2n\phi}{4n^2 - 1}` (:math:`\cos 2n(\theta + k\pi/2) = (-1)^{nk}\cos 2n\theta`), then
    gives the four phases from the harmonics m = 1, 2, 4, ..., 2 ``n_max``:

    * where the grid resolves fewer than ``n_max`` of the harmonics 2n (:func:`_resolved_harmonics`),
      the series is cut after the resolved ones: the lobe does not see the others (their aliases
      would be the trapezoid rule's error at the kinks);
    * where it resolves all, the kinks are summed exactly,
      :math:`\max(0, \pm s) = (|s| \pm s)/2`, with :math:`\sum g |\sin\theta|` and
      :math:`\sum g |\cos\theta|` node by node (from the factored exponentials)."""
    B, n, _ = g.shape
    om = jnp.asarray(np.array(photos.frequencies, np.float32))  # (F, 2)
    u = jnp.linspace(-radius, radius, n, dtype=g.dtype)
    nu = jnp.einsum("bij,fi->bfj", A, om)  # (B, F, 2)
    harm = _resolved_harmonics(nu, radius, n, n_max, margin)  # (B, F)
    ms = np.array((1,) + tuple(2 * k for k in range(1, n_max + 1)), np.float32)
    # e^{i m nu_a u} per axis: (B, F, M, n) cosines and sines
    ph1, ph2 = (nu[..., a, None, None] * ms[:, None] * u for a in (0, 1))
    c1, s1, c2, s2 = jnp.cos(ph1), jnp.sin(ph1), jnp.cos(ph2), jnp.sin(ph2)
    # sum over columns as one real matrix product per pixel: (n_r, n_c) @ (n_c, 2 F M)
    R = jnp.einsum("brc,bkc->bkr", g, jnp.stack([c1, s1], 1).reshape(B, -1, n)).reshape((B, 2) + c1.shape[1:])
    Rc, Rs = R[:, 0], R[:, 1]  # sum_c g cos / sin(m nu_1 u_c): (B, F, M, n_r)
    sr = jnp.sum(Rc * c2 - Rs * s2, -1)  # real and imaginary parts of sum_n g e^{i m nu.u_n}
    si = jnp.sum(Rc * s2 + Rs * c2, -1)
    c0 = (xs @ om.T)[..., None] * ms  # (B, F, M)
    re, im = jnp.cos(c0) * sr - jnp.sin(c0) * si, jnp.sin(c0) * sr + jnp.cos(c0) * si  # sum g e^{i m theta}
    G0 = jnp.sum(g, (1, 2))[:, None]
    S1, C1 = im[..., 0], re[..., 0]  # sum g sin(theta), sum g cos(theta)
    k = np.arange(1, n_max + 1)
    coef = jnp.where(harm[..., None] >= k, 1.0 / (4.0 * k * k - 1.0), 0.0)  # (B, F, n_max)
    every = jnp.sum(coef * re[..., 1:], -1)
    alt = jnp.sum(coef * re[..., 1:] * (-1.0) ** k, -1)
    a_even, a_odd = G0 / np.pi - 2 / np.pi * every, G0 / np.pi - 2 / np.pi * alt
    series = jnp.stack([0.5 * S1 + a_even, 0.5 * C1 + a_odd, -0.5 * S1 + a_even, -0.5 * C1 + a_odd], -1)
    # exact kinks: cos and sin of theta node by node from the per-axis factors (m = 1)
    cc, sc = jnp.cos(c0[..., 0, None]), jnp.sin(c0[..., 0, None])
    ar, ai = c2[..., 0, :] * cc - s2[..., 0, :] * sc, c2[..., 0, :] * sc + s2[..., 0, :] * cc  # e^{i(c0 + nu_2 u_r)}
    br, bi = c1[..., 0, None, :], s1[..., 0, None, :]
    cos_t = ar[..., :, None] * br - ai[..., :, None] * bi  # (B, F, n_r, n_c)
    sin_t = ar[..., :, None] * bi + ai[..., :, None] * br
    AS = jnp.sum(g[:, None] * jnp.abs(sin_t), (-1, -2))
    AC = jnp.sum(g[:, None] * jnp.abs(cos_t), (-1, -2))
    exact = 0.5 * jnp.stack([AS + S1, AC + C1, AS - S1, AC - C1], -1)
    return jnp.where((harm >= n_max)[..., None], exact, series)


def _window(x, aspect: float):
    """The Gaussian window of every pattern (Sec. 4.1) at screen points ``x`` (..., 2)."""
    return jnp.exp(-0.5 * (x[..., 0] ** 2 + (aspect * x[..., 1]) ** 2))


def _levels(x, photos: PhotoSet, aspect: float):
    """Grey levels in [0, 1] of every photo at screen points ``x`` (..., 2): (..., n_photos)."""
    w = _window(x, aspect)
    cols = []
    if photos.frequencies:
        om = jnp.asarray(np.array(photos.frequencies, dtype=np.float32))
        th = x @ om.T  # (..., F)
        ph = _rectified(th).reshape(th.shape[:-1] + (4 * len(photos.frequencies),))
        cols.append(w[..., None] * ph)
    for e in photos.extras:
        if e.kind == "window":
            v = w
        elif e.kind == "black":
            v = jnp.zeros_like(w)
        elif e.kind == "white":
            v = jnp.ones_like(w)
        elif e.kind == "disk":
            cx, cy, r = e.params
            v = (((x[..., 0] - cx) ** 2 + (x[..., 1] - cy) ** 2) <= r * r).astype(w.dtype)
        elif e.kind == "square":
            cx, cy, hs = e.params
            v = ((jnp.abs(x[..., 0] - cx) <= hs) & (jnp.abs(x[..., 1] - cy) <= hs)).astype(w.dtype)
        else:
            raise ValueError(f"unknown screen image kind {e.kind!r}")
        cols.append(v[..., None])
    return jnp.concatenate(cols, axis=-1)


def _shown(levels, display: Display):
    """Exposure-averaged radiance (relative to white) of grey levels in [0, 1]: rounded to 8 bits,
    then shown by the thresholded binary frames over the panel's black level (Sec. 4.2)."""
    return display.shown(jnp.round(levels * 255.0))


# --- global grid with Catmull-Rom weights --------------------------------------------------


def _catmull_rom(s):
    a = jnp.abs(s)
    return jnp.where(a < 1, 1.5 * a**3 - 2.5 * a**2 + 1, jnp.where(a < 2, -0.5 * a**3 + 2.5 * a**2 - 4 * a + 2, 0.0))


@dataclass(frozen=True)
class Quadrature:
    """Quadrature settings (screen units). Specular lobes with screen std below ``switch_std`` get
    their own grid (+-``local_radius`` stds, spacing <= ``local_step`` stds and fine enough for
    ``omega_max``, just above the highest captured frequency (40, 40), 57 rad per unit); on these
    grids the rectified phase patterns keep the first ``harmonics`` harmonics that the grid
    resolves (:func:`_resolved_harmonics`; the exact kinks where it resolves more). Wider lobes and
    Lambert use the global grid: spacing ``global_spacing`` / 2 for lobes narrower than
    ``coarse_std``, ``global_spacing`` otherwise (Catmull-Rom error below 1e-3 of the lobe's mass,
    measured in 1-D). Local grid sizes come from ``local_sizes`` (one compiled shape each); GGX
    lobes: :meth:`local_size_ggx`."""

    global_spacing: float = 0.1
    coarse_std: float = 0.3
    switch_std: float = 0.25
    local_radius: float = 4.5
    local_step: float = 0.5
    omega_max: float = 60.0
    local_sizes: tuple = (19, 23, 27, 35, 43, 51)
    harmonics: int = 12

    def local_size(self, s_max: float) -> int:
        """Nodes per axis for a lobe of screen std ``s_max``: spacing <= local_step stds and
        <= 2 pi / (omega_max + 6 / s) screen units (trapezoid aliasing below e^-18)."""
        h_u = min(self.local_step, 2 * np.pi / (self.omega_max * s_max + 6.0))
        need = int(np.ceil(2 * self.local_radius / h_u)) + 1
        return next((n for n in self.local_sizes if n >= need), self.local_sizes[-1])

    def local_size_ggx(self, a_max: float) -> int:
        r"""Nodes per axis for a GGX lobe of screen scale :math:`\alpha` = ``a_max`` (units of which
        the grid spans +-(``local_radius`` + :data:`GGX_EXTRA_RADIUS`)): spacing <= local_step and
        <= 2 pi / (omega_max alpha + :data:`GGX_MARGIN`)."""
        h_u = min(self.local_step, 2 * np.pi / (self.omega_max * a_max + GGX_MARGIN))
        need = int(np.ceil(2 * (self.local_radius + GGX_EXTRA_RADIUS) / h_u)) + 1
        return next((n for n in self.local_sizes if n >= need), self.local_sizes[-1])

    def refined(self) -> "Quadrature":
        """Twice as fine and a little wider (for convergence checks)."""
        return Quadrature(self.global_spacing / 2, self.coarse_std, self.switch_std, self.local_radius + 0.5,
                          self.local_step / 2, self.omega_max, tuple(2 * n - 1 for n in self.local_sizes), self.harmonics)


@dataclass(frozen=True, eq=False)
class ScreenWeights:
    """Global nodes (N, 2) and their weights ``W`` (N, n_photos) for one display and photo set."""

    nodes: np.ndarray
    W: np.ndarray


def screen_weights(photos: PhotoSet, display: Display, quad: Quadrature, block_rows: int = 120) -> ScreenWeights:
    r""":math:`W_{n,j} = \int \phi_n(x) S_j(x)\,dx` for Catmull-Rom node functions on the global grid,
    from the full-resolution LCD image of every photo (separable: :math:`\Phi_y^\top S_j \Phi_x`):
    each LCD pixel's 8-bit level shown through the binary frames (:func:`_shown`)."""
    hx, hy = np.pi, np.pi / display.aspect
    h = quad.global_spacing
    nx, ny = int(np.ceil(hx / h)) + 2, int(np.ceil(hy / h)) + 2
    gx, gy = np.arange(-nx, nx + 1) * h, np.arange(-ny, ny + 1) * h
    cx, cy = display.pixel_centres()
    px, py = 2 * hx / display.width_px, 2 * hy / display.height_px
    Phx = np.asarray(_catmull_rom((cx[:, None] - gx[None, :]) / h), dtype=np.float32) * px  # (W, Nx)
    Phy = np.asarray(_catmull_rom((cy[:, None] - gy[None, :]) / h), dtype=np.float32) * py  # (H, Ny)
    W = np.zeros((len(gy), len(gx), photos.n_photos), dtype=np.float32)
    X = np.stack(np.meshgrid(cx, cy), -1).astype(np.float32)  # (H, W, 2), row 0 at the top
    f = jax.jit(lambda x: _shown(_levels(x, photos, display.aspect), display))
    for r0 in range(0, display.height_px, block_rows):
        S = np.asarray(f(jnp.asarray(X[r0 : r0 + block_rows])))  # (rows, W, J)
        W += np.einsum("ry,rxj,xn->ynj", Phy[r0 : r0 + block_rows], S, Phx, optimize=True)
    G = np.stack(np.meshgrid(gx, gy), -1)
    return ScreenWeights(G.reshape(-1, 2).astype(np.float32), W.reshape(-1, photos.n_photos))


# --- the integrand ---------------------------------------------------------------------------


class Surface(NamedTuple):
    """Per-pixel ground truth (leading axis = pixels): albedos (3), glossiness, kurtosis, unit
    normal (3), anisotropy ratio and tangent angle, and horizon elevations (n_azimuths) for
    self-shadowing (all -pi/2 for none)."""

    a_d: jnp.ndarray
    a_s: jnp.ndarray
    sigma: jnp.ndarray
    gamma: jnp.ndarray
    normal: jnp.ndarray
    aniso: jnp.ndarray
    phi: jnp.ndarray
    horizon: jnp.ndarray


class Frame(NamedTuple):
    T: jnp.ndarray
    t: jnp.ndarray
    ns: jnp.ndarray
    E: jnp.ndarray


def _visibility(wi, horizon):
    """Soft visibility of direction ``wi`` (..., N, 3) under per-pixel horizon elevations (..., A)."""
    n_az = horizon.shape[-1]
    az = jnp.arctan2(wi[..., 1], wi[..., 0])
    elev = jnp.arcsin(jnp.clip(wi[..., 2], -1, 1))
    f = (az / (2 * jnp.pi) % 1.0) * n_az
    i0 = jnp.floor(f).astype(jnp.int32) % n_az
    i1 = (i0 + 1) % n_az
    t = f - jnp.floor(f)
    hz = jnp.take_along_axis(horizon, i0, -1) * (1 - t) + jnp.take_along_axis(horizon, i1, -1) * t
    return jnp.clip((elev - hz) / 0.02 + 0.5, 0.0, 1.0)


def _integrand(x, surf: Surface, p, frame: Frame, display: Display, lobe_mask, with_diffuse: bool,
               with_specular: bool = True, shadows: bool = True, lobe: int | None = None,
               material: brdf.Material = brdf.DEFAULT):
    """Lambertian and specular radiance densities per unit screen area, ``(dif, spec)`` each
    (B, N) (``spec`` (B, N, 3) for a coloured Fresnel), at screen points x (B, N, 2) lit by full
    white, to be multiplied by ``a_d`` and ``a_s``. ``lobe_mask`` (B, 2), or (B, 2, N) per node,
    weighs the mixture lobes (times ``material.lobe_weights``); the static flags skip work that
    a chunk of pixels does not need. Component-wise, so that XLA fuses it into few loops."""
    T, t = frame.T, frame.t
    x1, x2 = x[..., 0], x[..., 1]
    pc = [p[:, c, None] for c in range(3)]
    v = [T[c, 0] * x1 + T[c, 1] * x2 + t[c] - pc[c] for c in range(3)]
    D2 = v[0] ** 2 + v[1] ** 2 + v[2] ** 2
    inv_D = jax.lax.rsqrt(D2)
    wi = jnp.stack([vc * inv_D for vc in v], -1)
    d = jnp.sum((p - t) * frame.ns, -1)[:, None]
    x0 = (p - t) @ T
    geometry = display.emission((x1 - x0[:, 0, None]) / d, (x2 - x0[:, 1, None]) / d) * d * inv_D**3
    if shadows:
        geometry = geometry * _visibility(wi, surf.horizon)
    n = surf.normal
    zero = jnp.zeros_like(x1)
    dif = jnp.maximum(wi[..., 0] * n[:, 0, None] + wi[..., 1] * n[:, 1, None] + wi[..., 2] * n[:, 2, None], 0.0) / jnp.pi * geometry if with_diffuse else zero
    spec = zero
    if with_specular:
        wo = frame.E - p
        wo = wo / jnp.linalg.norm(wo, axis=-1, keepdims=True)
        frame_n = brdf.tangent_frame(n, surf.phi)
        if material.fresnel.coloured:
            spec = zero[..., None]
        for l, s_l in enumerate(brdf.kurtosis_sigmas(surf.sigma, surf.gamma)):
            if lobe is not None and l != lobe:
                continue
            if material == brdf.DEFAULT:
                f_l = brdf.specular_lobe(wi, wo[:, None, :], frame_n[:, None, :, :], s_l[:, None], surf.aniso[:, None])
                spec = spec + 0.5 * f_l * lobe_mask[:, l, None]
                continue
            f_l = brdf.specular_lobe(wi, wo[:, None, :], frame_n[:, None, :, :], s_l[:, None], surf.aniso[:, None], material)
            m_l = lobe_mask[:, l, None] if lobe_mask.ndim == 2 else lobe_mask[:, l]
            m_l = m_l[..., None] if f_l.ndim == 3 else m_l
            spec = spec + material.lobe_weights[l] * f_l * m_l
        spec = spec * (geometry[..., None] if spec.ndim == 3 else geometry)
    return dif, spec


def _half_vector_map(x, p, frame_n, wo, frame: Frame):
    """Exact screen -> half-vector-plane map y = B^T H / (n.H) (App. C's T), B = tangent rows."""
    X = frame.T @ x + frame.t
    wi = (X - p) / jnp.linalg.norm(X - p)
    H = wi + wo
    return (frame_n[:2] @ H) / (frame_n[2] @ H)


def _local_grids(surf: Surface, p, frame: Frame, radius: float, n_nodes: int, scale: float = 1.0):
    """The mirror points xs (B, 2) and, for each mixture lobe: grid nodes (B, 2, n^2, 2), node weight (B, 2), the lobe's largest
    screen std (B, 2), whether its mirror ray reaches the screen (B,), and the grid's axes A
    (B, 2, 2, 2): nodes = mirror point + A u on the square grid u. ``scale``: the grid's unit in
    lobe stds (sqrt 2 for GGX lobes, whose unit is alpha); the widths scale with it."""
    wo = frame.E - p
    wo = wo / jnp.linalg.norm(wo, axis=-1, keepdims=True)
    n = surf.normal
    r = 2 * jnp.sum(n * wo, -1, keepdims=True) * n - wo
    d = jnp.sum((p - frame.t) * frame.ns, -1)
    approach = -jnp.sum(r * frame.ns, -1)
    hits = approach > 1e-3
    dist = jnp.where(hits, d / jnp.where(hits, approach, 1.0), 1.0)
    xs = (p + dist[:, None] * r - frame.t) @ frame.T  # mirror points (B, 2)
    frame_n = brdf.tangent_frame(n, surf.phi)
    J = jax.vmap(jax.jacfwd(_half_vector_map), in_axes=(0, 0, 0, 0, None))(xs, p, frame_n, wo, frame)  # (B, 2, 2)
    detJ = J[:, 0, 0] * J[:, 1, 1] - J[:, 0, 1] * J[:, 1, 0]
    Jinv = jnp.stack([jnp.stack([J[:, 1, 1], -J[:, 0, 1]], -1), jnp.stack([-J[:, 1, 0], J[:, 0, 0]], -1)], -2) / detJ[:, None, None]
    u = jnp.linspace(-radius, radius, n_nodes)
    U = jnp.stack(jnp.meshgrid(u, u), -1).reshape(-1, 2)  # (n^2, 2)
    hu = u[1] - u[0]
    nodes, weights, widths, axes = [], [], [], []
    for s_l in brdf.kurtosis_sigmas(surf.sigma, surf.gamma):
        A = Jinv * jnp.stack([s_l * surf.aniso, s_l / surf.aniso], -1)[:, None, :]  # columns scaled (B, 2, 2)
        if scale != 1.0:
            A = A * scale
        nodes.append(xs[:, None, :] + U @ jnp.swapaxes(A, -1, -2))
        detA = jnp.abs(A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0])
        weights.append(detA * hu**2)
        widths.append(jnp.sqrt(jnp.max(jnp.sum(A**2, axis=-2), axis=-1)))  # longest column ~ largest std
        axes.append(A)
    return xs, jnp.stack(nodes, 1), jnp.stack(weights, 1), jnp.stack(widths, 1), hits, jnp.stack(axes, 1)


def _resolved_harmonics(nu, radius: float, n_nodes: int, n_max: int, margin: float = 6.0):
    """How many harmonics 2n omega of the rectified patterns a local grid integrates without
    aliasing, per pixel and frequency (B, F), at most ``n_max``; ``nu`` (B, F, 2) = A^T omega, the
    frequencies in grid units.

    On the grid u (spacing h, lobe std ~ 1) a term exp(i m nu . u) is integrated to within e^-18
    while |m nu_j| <= 2 pi / h - 6 on both axes (the lobe's spectrum has decayed by then), so the
    harmonics above are left out: the lobe does not see them, and their aliases would be the
    trapezoid rule's error at the kinks. ``margin``: the 6 above (:data:`GGX_MARGIN` for GGX)."""
    h = 2 * radius / (n_nodes - 1)
    m = (2 * np.pi / h - margin) / (2 * jnp.max(jnp.abs(nu), -1) + 1e-12)
    return jnp.clip(jnp.floor(m), 0, n_max).astype(jnp.int32)


def _local_sums(g, nodes, xs, A, photos: PhotoSet, display: Display, radius: float, n_max: int, margin: float = 6.0):
    r""":math:`\sum_n g_n S_j(x_n)` over a local grid (nodes (B, n^2, 2) = ``xs`` + A u) for every
    photo j: (B, n_photos). :math:`S_j` is the relative radiance (full white = 1, before the
    angular profile) of the continuous pattern above the panel's black level, zero off the screen;
    the phase photos come from :func:`_phase_sums`.

    The local grids' nodes cannot resolve LCD pixel edges or the level steps of 8-bit images shown
    through binary frames. Over a lobe a few pixels wide the pixel grid only blurs by
    sinc(omega pixel / 2) = 0.9985 at omega = 57, and the level steps (1/180 of white) average
    out; the global grid keeps both exactly (:func:`screen_weights`)."""
    B, N = g.shape
    hx, hy = np.pi, np.pi / display.aspect
    g = jnp.where((jnp.abs(nodes[..., 0]) <= hx) & (jnp.abs(nodes[..., 1]) <= hy), g, 0.0)
    cols = []
    if photos.frequencies:
        n = int(round(np.sqrt(N)))
        gw = (g * _window(nodes, display.aspect)).reshape(B, n, n)
        cols.append(_phase_sums(gw, xs, A, photos, radius, n_max, margin).reshape(B, -1))
    if photos.extras:
        cols.append(jnp.einsum("bn,bnj->bj", g, _levels(nodes, PhotoSet((), photos.extras), display.aspect)))
    bl = display.black_level
    return bl * jnp.sum(g, -1, keepdims=True) + (1.0 - bl) * jnp.concatenate(cols, -1)


def ggx_taper(r, radius: float):
    r"""The local share :math:`\chi(r) = \tfrac12\operatorname{erfc}((r - r_c)/w)` of a narrow GGX
    lobe at distance ``r`` from its mirror point in its own units (:math:`\alpha`), on a local grid
    of half-side ``radius`` (:data:`GGX_TAPER`); the global grid takes :math:`1 - \chi`."""
    return 0.5 * erfc((r - (radius - GGX_TAPER[0])) / GGX_TAPER[1])


def _ggx_global_mask(gnodes, xs, axes, use, radius: float):
    r"""Per node of the global grid (N, 2), the share (B, 2, N) of each lobe that it integrates:
    :math:`1 - \chi(|A^{-1}(x - x_s)|)` for lobes on their own grids (``use``), 1 otherwise."""
    out = []
    for l in range(2):
        A = axes[:, l]  # (B, 2, 2)
        det = A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
        dx = gnodes[None, :, 0] - xs[:, 0, None]
        dy = gnodes[None, :, 1] - xs[:, 1, None]
        u1 = (A[:, 1, 1, None] * dx - A[:, 0, 1, None] * dy) / det[:, None]
        u2 = (-A[:, 1, 0, None] * dx + A[:, 0, 0, None] * dy) / det[:, None]
        share = 1.0 - ggx_taper(jnp.sqrt(u1 * u1 + u2 * u2), radius)
        out.append(jnp.where(use[:, l, None], share, 1.0))
    return jnp.stack(out, 1)


def _render_chunk(surf: Surface, p, frame: Frame, use, gnodes, W, display: Display, photos: PhotoSet,
                  radius: float, n_nodes: int, spec_global: bool, local: tuple, shadows: bool, n_max: int,
                  material: brdf.Material = brdf.DEFAULT):
    """Photos (B, n_photos, 3) of a chunk; ``use`` (B, 2): lobes integrated on their own grids
    (GGX lobes: their cores, the tails on the global grid, :func:`ggx_taper`)."""
    ggx_tails = material.ggx and any(local)
    scale = float(np.sqrt(2.0)) if material.ggx else 1.0
    margin = GGX_MARGIN if material.ggx else 6.0
    coloured = material.fresnel.coloured
    if ggx_tails:
        xs, nodes, weights, _, _, axes = _local_grids(surf, p, frame, radius, n_nodes, scale)
        mask = _ggx_global_mask(gnodes, xs, axes, use, radius)
    else:
        mask = (~use).astype(p.dtype)
    dif, spec = _integrand(jnp.broadcast_to(gnodes, p.shape[:1] + gnodes.shape), surf, p, frame, display,
                           mask, True, spec_global, shadows, material=material)
    out = (dif @ W)[..., None] * surf.a_d[:, None, :]
    if spec_global:
        spec_sum = jnp.einsum("bnc,nj->bjc", spec, W) if coloured else spec @ W
    else:
        spec_sum = 0.0
    if any(local):
        if not ggx_tails:
            xs, nodes, weights, _, _, axes = _local_grids(surf, p, frame, radius, n_nodes)
        if material.ggx:
            u = jnp.linspace(-radius, radius, n_nodes)
            U = jnp.stack(jnp.meshgrid(u, u), -1).reshape(-1, 2)
            taper = ggx_taper(jnp.sqrt(jnp.sum(U * U, -1)), radius)  # (n^2,), at the nodes' u
        for l in range(2):
            if not local[l]:
                continue
            onehot = jnp.zeros((p.shape[0], 2), p.dtype).at[:, l].set(use[:, l].astype(p.dtype))
            _, sl = _integrand(nodes[:, l], surf, p, frame, display, onehot, False, True, shadows, lobe=l, material=material)
            w_l = weights[:, l, None] * taper if material.ggx else weights[:, l, None]
            args = (nodes[:, l], xs, axes[:, l], photos, display, radius, n_max)
            if coloured:
                part = jnp.stack([_local_sums(sl[..., c] * w_l, *args, margin) for c in range(3)], -1)
            elif material == brdf.DEFAULT:
                part = _local_sums(sl * w_l, *args)
            else:
                part = _local_sums(sl * w_l, *args, margin)
            spec_sum = spec_sum + part
    if coloured:
        return out + spec_sum * surf.a_s[:, None, :]
    return out + jnp.asarray(spec_sum)[..., None] * surf.a_s[:, None, :]


_render_chunk_jit = jax.jit(
    _render_chunk, static_argnames=("display", "photos", "radius", "n_nodes", "spec_global", "local", "shadows", "n_max", "material")
)
_local_grids_jit = jax.jit(_local_grids, static_argnames=("radius", "n_nodes", "scale"))


def _as_surface(surf: Surface, sl, pad) -> Surface:
    return Surface(*(jnp.asarray(np.pad(np.asarray(v[sl], np.float32), [(0, pad)] + [(0, 0)] * (np.ndim(v) - 1), mode="edge")) for v in surf))


def render(surf: Surface, points, setup, display: Display, photos: PhotoSet, quad: Quadrature = Quadrature(),
           weights: tuple | None = None, camera=None, chunk: int = 256, progress=None,
           material: brdf.Material = brdf.DEFAULT) -> np.ndarray:
    """Radiance (P, n_photos, 3) reflected towards the camera by every point of ``points`` (P, 3)
    under every photo of ``photos``; ``camera`` overrides ``setup.E`` (new views). ``weights``
    (the pair of :func:`weights_for`) are computed if not given; ``material``: the reflectance
    family (:class:`.brdf.Material`).

    The work per chunk of pixels follows what the chunk needs: lobes narrower than
    ``quad.switch_std`` on their own grids (sized for the widest of them), the rest on the
    global grid; no specular or shadow terms where there are none. For GGX lobes the
    thresholds apply to the Beckmann-equivalent width (sigma), the fine global grid to cores
    (std sigma / sqrt 2) narrower than ``quad.coarse_std`` and to the tails of the lobes on
    their own grids, and the local grids are sized by :meth:`Quadrature.local_size_ggx`."""
    coarse, fine = weights_for(photos, display, quad) if weights is None else weights
    E = setup.E if camera is None else np.asarray(camera, dtype=np.float64)
    frame = Frame(*(jnp.asarray(v, jnp.float32) for v in (setup.T, setup.t, setup.screen_normal, E)))
    points = np.asarray(points, dtype=np.float32)
    P = len(points)
    if points.ndim != 2 or points.shape[1] != 3 or any(np.shape(v)[0] != P for v in surf):
        raise ValueError(f"points must be (P, 3) and every surface map must have P = {P} rows")
    out = np.empty((P, photos.n_photos, 3), dtype=np.float32)
    grids = [(jnp.asarray(g.nodes), jnp.asarray(g.W)) for g in (coarse, fine)]
    # Which lobes get their own grids, and how fine; then sort the pixels by grid size so that
    # each chunk compiles (and pays) for what its pixels need.
    widths, hits = [], []
    for i in range(0, P, chunk):
        sl = slice(i, min(i + chunk, P))
        pad = chunk - (sl.stop - sl.start)
        _, _, _, w_, h_, _ = _local_grids_jit(_as_surface(surf, sl, pad), jnp.asarray(np.pad(points[sl], [(0, pad), (0, 0)], mode="edge")), frame, quad.local_radius, 3)
        widths.append(np.asarray(w_)[: sl.stop - sl.start])
        hits.append(np.asarray(h_)[: sl.stop - sl.start])
    widths, hits = np.concatenate(widths), np.concatenate(hits)
    specular = np.asarray(surf.a_s).max(axis=-1) > 0
    use_all = hits[:, None] & (widths < quad.switch_std) & specular[:, None]
    if material.ggx:
        need = np.array([quad.local_size_ggx(float(np.sqrt(2.0) * w[u].max())) if u.any() else 0 for w, u in zip(widths, use_all)])
        fine_needed = np.any(specular[:, None] & ~use_all & (widths / np.sqrt(2.0) < quad.coarse_std), axis=1) | np.any(use_all, axis=1)
        radius = quad.local_radius + GGX_EXTRA_RADIUS
    else:
        need = np.array([quad.local_size(float(w[u].max())) if u.any() else 0 for w, u in zip(widths, use_all)])
        fine_needed = np.any(specular[:, None] & ~use_all & (widths < quad.coarse_std), axis=1)
        radius = quad.local_radius
    order = np.lexsort((need, fine_needed))
    for i in range(0, P, chunk):
        idx = order[i : i + chunk]
        pad = chunk - len(idx)
        idx_p = np.pad(idx, (0, pad), mode="edge")  # pad the last chunk: one compiled shape per variant
        part = Surface(*(jnp.asarray(np.asarray(v, np.float32)[idx_p]) for v in surf))
        pts = jnp.asarray(points[idx_p])
        use = use_all[idx_p]
        local = tuple(bool(np.any(use[:, l])) for l in range(2))
        n_nodes = int(need[idx_p].max()) if any(local) else 3
        spec_global = bool(np.any(specular[idx_p][:, None] & ~use)) or (material.ggx and any(local))
        shadows = bool(np.any(np.asarray(part.horizon) > -np.pi / 2 + 1e-6))
        gnodes, W = grids[int(fine_needed[idx_p].any())]
        res = _render_chunk_jit(part, pts, frame, jnp.asarray(use), gnodes, W, display, photos,
                                radius, n_nodes, spec_global, local, shadows, quad.harmonics, material)
        out[idx] = np.asarray(res)[: len(idx)]
        if progress is not None:
            progress(len(idx))
    return out


def weights_for(photos: PhotoSet, display: Display, quad: Quadrature = Quadrature()) -> tuple:
    """The (coarse, fine) global weights of ``photos``: spacing ``global_spacing`` and half of it."""
    fine = Quadrature(quad.global_spacing / 2)
    return screen_weights(photos, display, quad), screen_weights(photos, display, fine)
