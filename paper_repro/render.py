r"""Rendering recovered SVBRDF maps under new screen lights and views (paper Sec. 5.3, 8, Figs. 9, 10).

The fit's maps (diffuse albedo :math:`a_d`, specular albedo :math:`a_s` at normal incidence,
glossiness :math:`\sigma`, kurtosis :math:`\gamma`, unit normal :math:`n`) are rendered "as a sum
of two Fresnel-modulated Blinn lobes plus Lambert" (Sec. 5.3), lit by an image on the capture
screen (Sec. 8: white disks on black, Fig. 9) and seen from the capture camera or a new one
(Fig. 10). A pixel at :math:`p` sends towards the camera (Eq. 1)

.. math::  L(p \to E) = \int_{\text{screen}} f_r(\omega_i(x), \omega_o)\,(n^\top\omega_i)^+\,
           \tilde N_E\big(\tfrac{x - x_0}{d}\big)\,S(x)\,\frac{d}{D(x)^3}\,dx ,

:math:`d/D^3` turning screen area into solid angle, :math:`\tilde N_E` the monitor's angular
emission (:class:`paper_repro.emission.MonitorEmission`, the model's Gaussian, Sec. 4.2) and
:math:`S(x)` the image's linear radiance relative to full white.

**The BRDF.** Lambert :math:`a_d/\pi` plus the kurtosis mixture of App. C: in the half-vector
plane :math:`\Pi_{p,n}` (coordinates :math:`y = B^\top h/(n^\top h)`, :math:`|y| = \tan\theta_h`)
the lobe is :math:`\tfrac12[g_{\sigma_1}(y) + g_{\sigma_2}(y)]`,
:math:`\sigma_{1,2} = c\sigma/\gamma,\ c\sigma\gamma`, :math:`c = \sqrt{2/(\gamma^{-2}+\gamma^2)}`,
each :math:`g` a *normalised* density over :math:`\Pi_{p,n}`, so that, exactly as in the model
(:func:`paper_repro.specular.screen_lobes`), the reflected radiance is

.. math::  L_s = a_s \sum_l \tfrac12 \int g_{\sigma_l}(y)\,\frac{F(\omega_i^\top h)}{F_0}\,L_i(\omega_i(y))\,dy,
           \qquad f_s\,(n^\top\omega_i) = a_s \frac{F}{F_0}\,\frac{\tfrac12\sum_l g_{\sigma_l}(y)}{4\,(\omega_i^\top h)\,(n^\top h)^3}

(:math:`d\omega_h/d\omega_i = 1/(4\,\omega_i^\top h)`, :math:`dy/d\omega_h = 1/\cos^3\theta_h`).
``lobe="microfacet"`` (the default, this project's): the Beckmann microfacet lobe, :math:`g_\sigma =
\mathcal N(y; 0, \sigma^2 I)` times Smith's shadowing and the half-vector factor of
:func:`paper_repro.microfacet.factor`, i.e. :math:`f_s = a_s \frac{F}{F_0}\frac{D G}{4 (n^\top\omega_i)
(n^\top\omega_o)}` with :math:`D` Beckmann of roughness :math:`\sqrt2\sigma_l` per lobe: the lobe
the fit's default model approximates (:data:`paper_repro.model.SPECULAR_LOBES`) and the one
renderers draw from the exported maps (:mod:`paper_repro.export`).
``lobe="blinn"`` (the paper's renderings, Sec. 5.2-5.3): the Blinn lobe
:math:`g_\sigma(y) = \frac{\alpha - 2}{2\pi}(n^\top h)^\alpha`, :math:`\alpha = \sigma^{-2}`
(:func:`paper_repro.specular.blinn_exponent`), normalised over the plane; :math:`(n^\top h)^\alpha
\approx e^{-|y|^2/2\sigma^2}` for small :math:`\sigma`, with a little heavier tails.
Lobes wider than :math:`\sigma_l = 0.5` (:math:`\alpha < 4`) are clamped to :math:`\alpha = 4`.
``lobe="gaussian"``: :math:`g_\sigma = \mathcal N(y; 0, \sigma^2 I)`, the model's own half-vector
lobe before its linearisation onto the screen (App. C; what the ``"app_c"`` model fits).
:math:`F` is Schlick's with :math:`F_0 = 0.06` (:mod:`paper_repro.fresnel`): ``fresnel=True``
restores it at every incident direction of the new geometry (Sec. 5.3); ``fresnel="capture"``
freezes it at its capture value :math:`F(n^\top\omega_o^{cap})` (what the fit observed at the
mirror configuration: Fig. 10, "without Fresnel"); ``fresnel=False`` leaves :math:`a_s` as it is
(the normal-incidence strength, :math:`F/F_0 = 1`).

**Units.** The output is radiance in the units of the screen's full-white radiance at the
emission peak (:math:`c_E`, 1 by default): the same scale as the model's predictions
(:func:`paper_repro.model.primal`, the DC measurement of :func:`paper_repro.model.spectrum`), and
linear in the albedos. So maps fitted to spectra in camera units render in those camera units;
ground-truth (physical) albedos render as radiance relative to white, which a simulated camera
records as radiance / ``Camera.full_scale`` (:mod:`paper_repro.simulate.camera`).

**Quadrature** (:class:`Quadrature`). The smooth part (Lambert, and lobes wider than
``switch`` times the light's feature size on the screen) is integrated over the light's support:
a polar Gauss-Legendre grid over a disk (spectrally accurate, the integrand being smooth inside and
the rim exact), or the cells of a grid over the whole screen for images (exact cell averages of the
piecewise-constant image) and callables (cell centres); unlit nodes are dropped. Each narrower lobe
(largest screen std ``w`` through App. C's linearised map at the mirror point) gets its own nodes:

* lobes whose footprint (``lobe_radius + 1`` stds) misses the light are skipped;
* over a constant part of the light (inside a disk, a flat patch of an image): a uniform grid in
  the half-vector plane, :math:`y = \sigma_l u`, :math:`u \in [-R, R]^2` (``smooth_nodes`` per
  axis), mapped exactly onto the screen (:math:`h \to \omega_i \to x`); the lobe is a fixed bell
  there and the trapezoid rule is spectrally accurate;
* across a disk's rim: Gauss-Legendre nodes over the annular sector of the disk that holds the
  footprint (``rim_nodes`` per axis), the rim being the sector's edge (exact quadrature of the lobe
  against the disk: Fig. 9's sharp highlights at :math:`\sigma = 0.004`); footprints over the disk's
  centre belong to lobes wider than r/11, which the disk's own nodes resolve;
* across an image's edges: the uniform half-vector grid with ``lobe_nodes`` per axis, the image
  looked up through a trilinear mip-map at about one node footprint (no staircase from sampling
  LCD pixels; edges blurred over a node); for callables the same grid, sampled as is.

Measured (``tests/test_render.py``, float32): Lambert within 1e-5 of brute-force integration;
lobes of sigma = 0.004-0.1 on a disk within 2e-4 inside, on and across the rim; a rasterised disk
(ScreenImage) within 0.1-0.4% of brute force over its pixels. Lobes are sorted into (pixel, lobe)
tasks of these kinds, each kind one compiled shape: a 256 x 256 relighting by a disk takes about
a second on two (shared) CPU cores once compiled (about 5 s with compilation); a whole-screen image
about 15 s.

Not modelled: the screen's black level and room light (add them by linearity: render a white
:class:`ScreenImage` and scale it), parallax and self-shadowing (the maps carry no geometry).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping

import jax
import jax.numpy as jnp
import numpy as np

from . import fresnel as fresnel_mod
from . import microfacet
from .emission import MonitorEmission
from .setup import Setup, check_points

MAP_NAMES = ("a_d", "a_s", "sigma", "gamma", "normal")
"""Keys of the maps :func:`render_maps` takes (also the order of a 5-tuple, :func:`paper_repro.model.unpack`'s)."""

_MIP_FACTOR = 0.6
"""Mip level = log2(factor x node footprint / LCD pixel): 0.6 measured best against brute-force
integration of a rasterised disk (between 0.4 and 2: rim errors up to 0.5%, 1%)."""

LOBES = ("microfacet", "blinn", "gaussian")
"""The specular lobes :func:`render_maps` draws (module doc)."""

BLINN_MAX_SIGMA = 0.5
"""Blinn lobes are normalised by (alpha - 2)/(2 pi): widths above this (alpha < 4) are clamped."""


# --- quadrature settings -------------------------------------------------------------------------


@dataclass(frozen=True)
class Quadrature:
    r"""Quadrature settings (screen units; see the module doc).

    ``disk_radial`` x ``disk_angular``: Gauss-Legendre x uniform nodes over a disk;
    ``screen_spacing``: cell size of the whole-screen grid for images and callables;
    a lobe gets nodes of its own when its largest screen std (through the linearised map at the
    mirror point, App. C) is below ``switch`` times the light's feature size (a disk's radius; 4 cells
    of the screen grid for images and callables); then ``smooth_nodes`` (over a constant light) or
    ``lobe_nodes`` (across an image's edges) per axis of a uniform grid over :math:`u \in [-R, R]^2`
    in the half-vector plane, ``R = lobe_radius`` standard deviations, or ``rim_nodes`` per axis of
    Gauss-Legendre nodes over the annular sector of a disk's rim that holds the footprint.
    """

    disk_radial: int = 12
    disk_angular: int = 40
    screen_spacing: float = 0.08
    lobe_nodes: int = 25
    smooth_nodes: int = 13
    rim_nodes: int = 20
    lobe_radius: float = 4.5
    switch: float = 0.5

    def __post_init__(self):
        if min(self.disk_radial, self.disk_angular, self.lobe_nodes, self.smooth_nodes, self.rim_nodes) < 2 or self.screen_spacing <= 0:
            raise ValueError(f"invalid quadrature settings {self}")
        if not (self.lobe_radius > 0 and self.switch > 0):
            raise ValueError(f"lobe_radius and switch must be positive, got {self}")

    def refined(self, factor: float = 2.0) -> "Quadrature":
        """``factor`` times as many nodes per axis and a wider lobe grid (convergence checks)."""
        k = float(factor)
        grow = lambda n: int(round((n - 1) * k * (self.lobe_radius + 1) / self.lobe_radius)) + 1
        return Quadrature(int(round(self.disk_radial * k)), int(round(self.disk_angular * k)), self.screen_spacing / k,
                          grow(self.lobe_nodes), grow(self.smooth_nodes), int(round(self.rim_nodes * k)), self.lobe_radius + 1.0,
                          self.switch)


# --- lights ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Disk:
    """A disk of colour ``color`` (linear radiance relative to full white) on black: centre
    (``cx``, ``cy``) and radius ``r`` in screen units (Sec. 8, Fig. 9; :data:`LIGHTS` of the simulator)."""

    cx: float
    cy: float
    r: float
    color: tuple = (1.0, 1.0, 1.0)

    def __post_init__(self):
        if not (self.r > 0 and math.isfinite(self.cx) and math.isfinite(self.cy)):
            raise ValueError(f"a disk needs a finite centre and a radius > 0, got {self}")
        object.__setattr__(self, "color", _rgb(self.color))


@dataclass(frozen=True, eq=False)
class ScreenImage:
    """An image shown on the whole screen: ``image`` (H, W) or (H, W, 3), linear radiance relative
    to full white, row 0 at the top (+y), column 0 at the left (-x), covering the physical screen
    :math:`[-\\pi, \\pi] \\times [-\\pi/a, \\pi/a]` with pixels as squares of constant radiance (an LCD)."""

    image: np.ndarray

    def __post_init__(self):
        a = np.asarray(self.image, dtype=np.float64)
        if a.ndim == 2:
            a = np.repeat(a[..., None], 3, axis=-1)
        if a.ndim != 3 or a.shape[-1] != 3 or min(a.shape[:2]) < 1:
            raise ValueError(f"a screen image must be (H, W) or (H, W, 3), got {np.shape(self.image)}")
        if not np.all(np.isfinite(a)) or np.any(a < 0):
            raise ValueError("a screen image must be finite and non-negative (linear radiance)")
        object.__setattr__(self, "image", a)


@dataclass(frozen=True, eq=False)
class ScreenFunction:
    """A pattern given by a JAX-traceable function ``fn(x)`` of screen points ``x`` (..., 2) returning
    linear radiance relative to white, (...) or (..., 3). Integrated at the cell centres of the
    screen grid and at the lobe nodes, without edge smoothing (smooth patterns integrate best)."""

    fn: Callable


def _rgb(c) -> tuple:
    c = np.broadcast_to(np.asarray(c, dtype=np.float64), (3,))
    if not np.all(np.isfinite(c)) or np.any(c < 0):
        raise ValueError(f"a colour must be three finite non-negative values, got {c}")
    return tuple(float(v) for v in c)


def as_light(light):
    """A light from: a :class:`Disk`, :class:`ScreenImage` or :class:`ScreenFunction`; a tuple
    ``(cx, cy, r)`` (a white disk); an array (H, W[, 3]) (an image); or a callable (a function)."""
    if isinstance(light, (Disk, ScreenImage, ScreenFunction)):
        return light
    if callable(light):
        return ScreenFunction(light)
    if isinstance(light, (tuple, list)) and len(light) in (3, 4) and all(np.ndim(v) == 0 or i == 3 for i, v in enumerate(light)):
        return Disk(*(float(v) for v in light[:3]), *light[3:])
    a = np.asarray(light)
    if a.ndim in (2, 3):
        return ScreenImage(a)
    raise ValueError(f"cannot make a screen light from {light!r}: give a Disk, (cx, cy, r), an image or a callable")


@dataclass(frozen=True)
class _Kind:
    """The static (compile-time) description of a light: 'disk', 'image' (H, W) or 'fn'."""

    name: str
    shape: tuple = ()
    fn: Callable | None = field(default=None, compare=True)


def _light_parts(light, aspect: float, quad: Quadrature):
    """(kind, data, nodes (M, 2), weights (M,), rgb (M, 3), feature size) of a light: ``data`` the
    traced arrays of :func:`_lobe_light`, the nodes its smooth-part quadrature."""
    hx, hy = math.pi, math.pi / aspect
    if isinstance(light, Disk):
        xr, wr = np.polynomial.legendre.leggauss(quad.disk_radial)
        rho = (xr + 1) / 2 * light.r
        w_rho = wr / 2 * light.r * rho
        phi = (np.arange(quad.disk_angular) + 0.5) * 2 * math.pi / quad.disk_angular
        R, PHI = np.meshgrid(rho, phi, indexing="ij")
        nodes = np.stack([light.cx + R * np.cos(PHI), light.cy + R * np.sin(PHI)], -1).reshape(-1, 2)
        w = (w_rho[:, None] * np.full(quad.disk_angular, 2 * math.pi / quad.disk_angular)[None, :]).reshape(-1)
        inside = (np.abs(nodes[:, 0]) <= hx) & (np.abs(nodes[:, 1]) <= hy)  # a disk over the border: first order
        rgb = np.asarray(light.color)[None, :] * inside[:, None]
        data = (np.array([light.cx, light.cy, light.r]), np.asarray(light.color))
        return _Kind("disk"), data, nodes, w, rgb, light.r
    nx, ny = max(2, int(math.ceil(2 * hx / quad.screen_spacing))), max(2, int(math.ceil(2 * hy / quad.screen_spacing)))
    ex, ey = np.linspace(-hx, hx, nx + 1), np.linspace(hy, -hy, ny + 1)  # cell edges (rows top to bottom)
    cx, cy = (ex[1:] + ex[:-1]) / 2, (ey[1:] + ey[:-1]) / 2
    X, Y = np.meshgrid(cx, cy)
    nodes = np.stack([X, Y], -1).reshape(-1, 2)
    w = np.full(len(nodes), (2 * hx / nx) * (2 * hy / ny))
    feature = 4 * max(2 * hx / nx, 2 * hy / ny)
    if isinstance(light, ScreenImage):
        img = light.image
        H, W = img.shape[:2]
        Ax = _box_overlap(np.linspace(-hx, hx, W + 1), ex)  # (nx, W) fraction of each image column in a cell
        Ay = _box_overlap(np.linspace(-hy, hy, H + 1), ey[::-1])[::-1, ::-1]  # (ny, H), both from the top
        cells = np.einsum("yh,hwc,xw->yxc", Ay, img, Ax, optimize=True)
        flat, table = _mip_pyramid(img)
        return _Kind("image", (H, W)), (flat, table), nodes, w, cells.reshape(-1, 3), feature
    fn = light.fn
    rgb = np.asarray(jnp.broadcast_to(_as_rgb(fn(jnp.asarray(nodes))), (len(nodes), 3)), dtype=np.float64)
    return _Kind("fn", (), fn), (), nodes, w, rgb, feature


def _mip_pyramid(img):
    """Box-filtered levels of an image (2x2 averages, edge-replicated at odd sizes), flattened:
    (sum of level sizes, 3) and a table (levels, 3) of (rows, columns, offset)."""
    levels = [np.asarray(img, np.float64)]
    while min(levels[-1].shape[:2]) > 1:
        a = levels[-1]
        a = np.pad(a, [(0, a.shape[0] % 2), (0, a.shape[1] % 2), (0, 0)], mode="edge")
        levels.append(0.25 * (a[0::2, 0::2] + a[1::2, 0::2] + a[0::2, 1::2] + a[1::2, 1::2]))
    offsets = np.cumsum([0] + [l.shape[0] * l.shape[1] for l in levels[:-1]])
    table = np.array([(l.shape[0], l.shape[1], o) for l, o in zip(levels, offsets)], np.int32)
    return np.concatenate([l.reshape(-1, 3) for l in levels]), table


def _footprint_stats(img, xs, reach, aspect: float):
    """Whether an image is black, or constant, over the square footprints ``xs`` (P, 2) +- ``reach``
    (P, L) on the screen: exact box sums and sums of squares from summed-area tables (float64).
    Footprints off the screen count as black (the screen emits nothing there)."""
    H, W = img.shape[:2]
    hx, hy = math.pi, math.pi / aspect
    sat = lambda a: np.pad(a.cumsum(0).cumsum(1), [(1, 0), (1, 0)] + [(0, 0)] * (a.ndim - 2))
    S1, S2 = sat(img), sat(img**2)
    c0 = np.clip(np.floor((xs[:, 0, None] - reach + hx) / (2 * hx) * W), 0, W).astype(int)
    c1 = np.clip(np.ceil((xs[:, 0, None] + reach + hx) / (2 * hx) * W), 0, W).astype(int)
    r0 = np.clip(np.floor((hy - xs[:, 1, None] - reach) / (2 * hy) * H), 0, H).astype(int)
    r1 = np.clip(np.ceil((hy - xs[:, 1, None] + reach) / (2 * hy) * H), 0, H).astype(int)
    box = lambda S: S[r1, c1] - S[r0, c1] - S[r1, c0] + S[r0, c0]  # (P, L, 3)
    count = np.maximum((r1 - r0) * (c1 - c0), 1)[..., None]
    mean = box(S1) / count
    var = box(S2) / count - mean**2
    empty = ((r1 - r0) * (c1 - c0) == 0)
    black = empty | np.all(box(S1) <= 1e-12 * count, -1)
    flat = np.all(var <= 1e-10 * np.maximum(mean**2, 1e-30), -1)
    return black, flat


def _box_overlap(src_edges, dst_edges):
    """(len(dst)-1, len(src)-1): the fraction of each destination cell covered by each source cell
    (ascending edges), so that ``A @ values`` is the cell average of a piecewise-constant function."""
    lo = np.maximum(dst_edges[:-1, None], src_edges[None, :-1])
    hi = np.minimum(dst_edges[1:, None], src_edges[None, 1:])
    return np.clip(hi - lo, 0, None) / (dst_edges[1:] - dst_edges[:-1])[:, None]


def _as_rgb(v):
    v = jnp.asarray(v)
    return v[..., None] * jnp.ones(3, v.dtype) if v.ndim == 0 or v.shape[-1] != 3 else v


def _cell_coverage(z, a, b):
    """Fraction of a grid cell (an a x b rectangle's projection, a >= b) on the inner side of a
    straight edge at signed distance ``z``: the CDF of U(-a/2, a/2) + U(-b/2, b/2) (piecewise quadratic)."""
    lo, mid = 0.5 * (a + b), 0.5 * (a - b)
    za = jnp.abs(z)
    inner = jnp.where(za <= mid, 0.5 + za / a, 1.0 - (lo - za) ** 2 / (2 * a * b))
    g = jnp.where(za >= lo, 1.0, inner)  # coverage at |z|; the far side by symmetry
    return jnp.where(z >= 0, g, 1.0 - g)


def _lobe_light(kind: _Kind, data, x, jac, h_y, aspect: float):
    """Light (..., 3) at lobe nodes ``x`` (..., 2), each edge replaced by the fraction of the node's
    grid cell (side ``h_y`` in the half-vector plane) that lies inside it: an edge at signed screen
    distance s with unit normal nu is, in y, at distance s/|J^T nu| with normal J^T nu/|J^T nu|
    (``jac`` = dx/dy at the mirror point, the edge taken straight over a cell). The node sum then
    integrates a straight edge exactly whatever its direction (analytic coverage)."""
    hx, hy = math.pi, math.pi / aspect

    def ramp(s, nu):
        g1 = jac[0, 0] * nu[..., 0] + jac[1, 0] * nu[..., 1]
        g2 = jac[0, 1] * nu[..., 0] + jac[1, 1] * nu[..., 1]
        g = jnp.sqrt(g1**2 + g2**2) + 1e-30
        a = h_y * jnp.maximum(jnp.abs(g1), jnp.abs(g2)) / g
        b = jnp.maximum(h_y * jnp.minimum(jnp.abs(g1), jnp.abs(g2)) / g, 1e-6 * h_y)
        return _cell_coverage(s / g, a, b)

    one, zero = jnp.ones_like(x[..., 0]), jnp.zeros_like(x[..., 0])
    sx, sy = hx - jnp.abs(x[..., 0]), hy - jnp.abs(x[..., 1])
    border = ramp(sx, jnp.stack([one, zero], -1)) * ramp(sy, jnp.stack([zero, one], -1))
    if kind.name == "disk":
        (cx, cy, r), color = data[0], data[1]
        v = jnp.stack([x[..., 0] - cx, x[..., 1] - cy], -1)
        dist = jnp.sqrt(jnp.sum(v**2, -1) + 1e-30)
        return (ramp(r - dist, v / dist[..., None]) * border)[..., None] * color
    if kind.name == "image":
        return _mip_lookup(kind, data, x, jac, h_y, aspect) * border[..., None]
    return _as_rgb(kind.fn(x)).astype(x.dtype) * border[..., None]


def _mip_lookup(kind: _Kind, data, x, jac, h_y, aspect: float):
    """Trilinear mip-map lookup of a :class:`ScreenImage` at screen points ``x`` (..., 2): the image
    box-filtered over about one node footprint, the longer of the grid's axes ``jac @ e_k h_y`` on the
    screen (the image analogue of the disk's smoothed rim: no staircase from sampling LCD pixels)."""
    flat, table = data
    H, W = kind.shape
    hx, hy = math.pi, math.pi / aspect
    foot = h_y * jnp.sqrt(jnp.maximum(jac[0, 0] ** 2 + jac[1, 0] ** 2, jac[0, 1] ** 2 + jac[1, 1] ** 2))
    pix = 2 * hx / W
    n_lev = table.shape[0]
    lv = jnp.clip(jnp.log2(jnp.maximum(_MIP_FACTOR * foot / pix, 1e-6)), 0.0, n_lev - 1.0)
    k0 = jnp.floor(lv).astype(jnp.int32)
    k1 = jnp.minimum(k0 + 1, n_lev - 1)
    f = lv - k0

    def level(k):
        rows, cols, off = table[k, 0], table[k, 1], table[k, 2]
        u = (x[..., 0] + hx) / (2 * hx) * cols - 0.5  # continuous column, pixel centres at integers
        v = (hy - x[..., 1]) / (2 * hy) * rows - 0.5
        u0, v0 = jnp.floor(u), jnp.floor(v)
        fu, fv = (u - u0)[..., None], (v - v0)[..., None]
        c0 = jnp.clip(u0, 0, cols - 1).astype(jnp.int32)
        c1 = jnp.clip(u0 + 1, 0, cols - 1).astype(jnp.int32)
        r0 = jnp.clip(v0, 0, rows - 1).astype(jnp.int32)
        r1 = jnp.clip(v0 + 1, 0, rows - 1).astype(jnp.int32)
        at = lambda r, c: flat[off + r * cols + c]
        return (1 - fv) * ((1 - fu) * at(r0, c0) + fu * at(r0, c1)) + fv * ((1 - fu) * at(r1, c0) + fu * at(r1, c1))

    return (1 - f) * level(k0) + f * level(k1)


# --- per-pixel integrand ---------------------------------------------------------------------------


def kurtosis_widths_np(sigma, gamma):
    """App. C's lobe widths on the host (numpy), as :func:`paper_repro.specular.kurtosis_widths`."""
    c = np.sqrt(2.0 / (gamma**-2.0 + gamma**2.0))
    return c * sigma / gamma, c * sigma * gamma


def _lobe_sigmas(sigma, gamma):
    """App. C's two widths (c sigma / gamma, c sigma gamma) (:func:`paper_repro.specular.kurtosis_widths`, traced)."""
    c = jnp.sqrt(2.0 / (gamma**-2 + gamma**2))
    return jnp.stack([c * sigma / gamma, c * sigma * gamma], -1)


def _tangent_basis(n):
    helper = jnp.where(jnp.abs(n[0]) < 0.9, jnp.array([1.0, 0.0, 0.0], n.dtype), jnp.array([0.0, 1.0, 0.0], n.dtype))
    b1 = jnp.cross(helper, n)
    b1 = b1 / jnp.linalg.norm(b1)
    return jnp.stack([b1, jnp.cross(n, b1)], axis=-1)  # (3, 2)


def _emission(x, x0, d, em):
    """Gaussian emission N~_E((x - x0)/d) (Sec. 4.2); ``em`` = (c_E, s_x, s_y, m_y)."""
    u0, u1 = (x[..., 0] - x0[0]) / d, (x[..., 1] - x0[1]) / d
    return em[0] * jnp.exp(-0.5 * ((u0 / em[1]) ** 2 + ((u1 - em[3]) / em[2]) ** 2))


def _density(t2, s, lobe: str):
    """Half-vector-plane density g_s(y) (per unit y-area) at |y|^2 = ``t2`` (see module doc)."""
    if lobe in ("gaussian", "microfacet"):
        return jnp.exp(-0.5 * t2 / s**2) / (2 * jnp.pi * s**2)
    s = jnp.minimum(s, BLINN_MAX_SIGMA)
    alpha = s**-2.0
    return (alpha - 2.0) / (2 * jnp.pi) * jnp.exp(-0.5 * alpha * jnp.log1p(t2))


def _x_of_y(y, p, n, B, wo, T, t, ns, d):
    """Exact map from half-vector-plane coordinates y (..., 2) to screen points (..., 2), with the
    incident directions (..., 3), cos(w_i, h) and whether the ray reaches the screen's front.
    Written per component, so that XLA fuses it into one loop over the nodes."""
    y0, y1 = y[..., 0], y[..., 1]
    hv = [n[c] + B[c, 0] * y0 + B[c, 1] * y1 for c in range(3)]
    inv = jax.lax.rsqrt(hv[0] ** 2 + hv[1] ** 2 + hv[2] ** 2)
    h = [v * inv for v in hv]
    cos_d = h[0] * wo[0] + h[1] * wo[1] + h[2] * wo[2]
    wi = [2 * cos_d * h[c] - wo[c] for c in range(3)]
    approach = -(wi[0] * ns[0] + wi[1] * ns[1] + wi[2] * ns[2])
    ok = approach > 1e-6
    s = d / jnp.where(ok, approach, 1.0)
    r = [p[c] + s * wi[c] - t[c] for c in range(3)]
    x = jnp.stack([r[0] * T[0, 0] + r[1] * T[1, 0] + r[2] * T[2, 0], r[0] * T[0, 1] + r[1] * T[1, 1] + r[2] * T[2, 1]], -1)
    return x, jnp.stack(wi, -1), cos_d, ok


def _geometry(p, n, frame):
    T, t, ns, E = frame
    wo = E - p
    wo = wo / jnp.linalg.norm(wo)
    d = jnp.dot(p - t, ns)
    x0 = (p - t) @ T
    B = _tangent_basis(n)
    return T, t, ns, wo, d, x0, B


def _mirror_jacobian(p, n, frame):
    """Mirror point x* (2,), dx/dy at y = 0 (2, 2) and whether the mirror ray hits the screen."""
    T, t, ns, wo, d, x0, B = _geometry(p, n, frame)
    f = lambda y: _x_of_y(y, p, n, B, wo, T, t, ns, d)[0]
    y0 = jnp.zeros(2, p.dtype)
    xs, jac = f(y0), jax.jacfwd(f)(y0)
    ok = _x_of_y(y0, p, n, B, wo, T, t, ns, d)[3]
    return xs, jac, ok & (jnp.dot(n, wo) > 0)


def _lobe_screen_std(p, n, sigma, gamma, frame):
    """(x*, largest screen std of each lobe (2,), hits) through the linearised map (App. C)."""
    xs, J, ok = _mirror_jacobian(p, n, frame)
    M = J @ J.T
    tr, det = M[0, 0] + M[1, 1], M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    lam = tr / 2 + jnp.sqrt(jnp.maximum(tr**2 / 4 - det, 0.0))
    return xs, _lobe_sigmas(sigma, gamma) * jnp.sqrt(lam), ok


def _fresnel_factor(cos_d, fcap, mode):
    if mode == "true":
        return fresnel_mod.schlick(cos_d) / fresnel_mod.F0
    if mode == "capture":
        return fcap
    return jnp.ones_like(cos_d)


def _screen_terms(nodes, w, p, n, frame, em):
    """Per screen node (M,): emitted radiance x solid angle (Eq. 1's d/D^3, quadrature weight ``w``
    included), incident directions (3 x (M,)), their cosine with ``n``, and the view direction."""
    T, t, ns, wo, d, x0, B = _geometry(p, n, frame)
    v = [nodes[:, 0] * T[c, 0] + nodes[:, 1] * T[c, 1] + t[c] - p[c] for c in range(3)]
    inv_D = jax.lax.rsqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
    wi = [vc * inv_D for vc in v]
    geom = _emission(nodes, x0, d, em) * d * inv_D**3 * w
    cos_i = wi[0] * n[0] + wi[1] * n[1] + wi[2] * n[2]
    return geom, wi, cos_i, wo


def _lobes_on_screen(wi, cos_i, wo, n, sigmas, weights, fcap, lobe, fresnel):
    """The mixture lobe's f_s cos(theta_i) at screen nodes (per unit solid angle, unit albedo):
    sum_l weights[l] g_l(y) F/F0 / (4 (w_i.h) (n.h)^3) (module doc), zero below the horizon."""
    H = [wi[c] + wo[c] for c in range(3)]
    Hn = H[0] * n[0] + H[1] * n[1] + H[2] * n[2]
    Hlen = jnp.sqrt(H[0] ** 2 + H[1] ** 2 + H[2] ** 2)
    Hn_c = jnp.maximum(Hn, 1e-12)
    t2 = sum((H[c] - Hn * n[c]) ** 2 for c in range(3)) / Hn_c**2  # tan^2 of the half angle, no cancellation
    cos_d = 0.5 * Hlen  # wi.h = (1 + wi.wo)/|H| = |H|/2
    jac = Hlen**2 / (2.0 * Hn_c**3)  # dy/dw_i = 1/(4 (wi.h) (n.h)^3)
    cos_o = jnp.dot(n, wo)
    ok = (cos_i > 0) & (Hn > 0) & (cos_o > 0)
    cos_h = Hn_c / Hlen
    g = sum(weights[l] * _density(t2, sigmas[l], lobe) * _microfacet_factor(lobe, cos_i, cos_o, cos_d, cos_h, sigmas[l])
            for l in range(len(sigmas)))
    return jnp.where(ok, g * jac * _fresnel_factor(cos_d, fcap, fresnel), 0.0)


def _microfacet_factor(lobe: str, cos_i, cos_o, cos_d, cos_h, s):
    """For ``lobe="microfacet"``, :func:`paper_repro.microfacet.factor` at roughness sqrt(2) s (Smith
    shadowing and the half-vector terms that make the Gaussian density a Beckmann lobe); else 1."""
    if lobe != "microfacet":
        return 1.0
    clip = lambda c: jnp.maximum(c, 1e-6)
    return microfacet.factor(clip(cos_i), clip(cos_o), clip(cos_d), clip(cos_h), jnp.sqrt(2.0) * s)


def _pixel(a_d, a_s, sigma, gamma, n, fcap, area, p, frame, em, nodes, w, rgb, *, lobe, fresnel, do_area_spec):
    """Smooth part of one pixel over the light's nodes, Eq. (1) in screen area: Lambert (3,) and
    the lobes flagged in ``area`` (2,) (weight 1/2 each, times ``a_s``) (3,)."""
    geom, wi, cos_i, wo = _screen_terms(nodes, w, p, n, frame, em)
    lit = geom[:, None] * rgb  # (M, 3)
    dif = jnp.sum(jnp.maximum(cos_i, 0.0)[:, None] * lit, 0) / jnp.pi * a_d
    if not do_area_spec:
        return dif, jnp.zeros(3, p.dtype)
    sig_l = _lobe_sigmas(sigma, gamma)
    val = _lobes_on_screen(wi, cos_i, wo, n, (sig_l[0], sig_l[1]), (0.5 * area[0], 0.5 * area[1]), fcap, lobe, fresnel)
    return dif, jnp.sum(val[:, None] * lit, 0) * a_s


def _rim_task(s_l, window, n, fcap, p, frame, em, data, gl, *, aspect, lobe, fresnel):
    """One lobe (unit albedo, full weight) straddling a disk's rim, integrated in the disk's polar
    coordinates over the annular sector ``window`` = (rho_lo, rho_hi, phi_c, half_angle) that holds
    the lobe's screen footprint: Gauss-Legendre nodes ``gl`` = (u, w) on [-1, 1] along both, the rim
    being the sector's edge rho = r (exact quadrature of the lobe against the disk)."""
    (cx, cy, r), color = data
    u, wu = gl
    rho = window[0] + (window[1] - window[0]) * (u + 1) / 2
    phi = window[2] + window[3] * u
    R, PHI = jnp.meshgrid(rho, phi, indexing="ij")
    W = (wu[:, None] * wu[None, :]) * ((window[1] - window[0]) / 2) * window[3] * R
    nodes = jnp.stack([cx + R * jnp.cos(PHI), cy + R * jnp.sin(PHI)], -1).reshape(-1, 2)
    inside = (jnp.abs(nodes[:, 0]) <= math.pi) & (jnp.abs(nodes[:, 1]) <= math.pi / aspect)
    geom, wi, cos_i, wo = _screen_terms(nodes, W.reshape(-1) * inside, p, n, frame, em)
    val = _lobes_on_screen(wi, cos_i, wo, n, (s_l,), (1.0,), fcap, lobe, fresnel)
    return jnp.sum(val * geom) * color


def _lobe_task(s_l, n, fcap, p, frame, em, data, u, *, kind, aspect, lobe, fresnel, h_u):
    """One lobe of one pixel (unit albedo, full weight) on its own half-vector grid y = s_l u
    (spacing ``h_u`` in u), mapped exactly onto the screen: (3,) (module doc)."""
    T, t, ns, wo, d, x0, B = _geometry(p, n, frame)
    _, jxy, _ = _mirror_jacobian(p, n, frame)
    y = s_l * u  # (N^2, 2)
    x, wi, cos_d, ok = _x_of_y(y, p, n, B, wo, T, t, ns, d)
    ok = ok & (wi[:, 0] * n[0] + wi[:, 1] * n[1] + wi[:, 2] * n[2] > 0) & (cos_d > 0) & (jnp.dot(n, wo) > 0)
    t2 = jnp.sum(y**2, -1)
    cos_i = wi[:, 0] * n[0] + wi[:, 1] * n[1] + wi[:, 2] * n[2]
    shadow = _microfacet_factor(lobe, cos_i, jnp.dot(n, wo), cos_d, jax.lax.rsqrt(1.0 + t2), s_l)
    weight = _density(t2, s_l, lobe) * shadow * (s_l * h_u) ** 2
    L = _emission(x, x0, d, em)[:, None] * _lobe_light(kind, data, x, jxy, s_l * h_u, aspect)
    val = jnp.where(ok, weight * _fresnel_factor(cos_d, fcap, fresnel), 0.0)
    return jnp.sum(val[:, None] * L, 0)


@jax.jit
def _classify(p, n, sigma, gamma, frame):
    return jax.vmap(_lobe_screen_std, in_axes=(0, 0, 0, 0, None))(p, n, sigma, gamma, frame)


_CACHE: dict = {}


def _compiled(which: str, **static):
    """jit(vmap) of :func:`_pixel` or :func:`_lobe_task` over a chunk, one per static variant."""
    key = (which,) + tuple(sorted(static.items(), key=lambda kv: kv[0]))
    if key not in _CACHE:
        if which == "pixel":
            f = jax.vmap(lambda *a: _pixel(*a, **static), in_axes=(0,) * 8 + (None,) * 5)
        elif which == "rim":
            f = jax.vmap(lambda *a: _rim_task(*a, **static), in_axes=(0,) * 5 + (None,) * 4)
        else:
            f = jax.vmap(lambda *a: _lobe_task(*a, **static), in_axes=(0,) * 4 + (None,) * 4)
        _CACHE[key] = jax.jit(f)
    return _CACHE[key]


def _grid_u(radius: float, nodes: int):
    u1 = np.linspace(-radius, radius, nodes)
    return np.stack(np.meshgrid(u1, u1), -1).reshape(-1, 2), float(u1[1] - u1[0])


def _run_chunks(f, per_item, consts, n_items, chunk, dt):
    """Apply ``f`` to ``per_item`` arrays (leading axis ``n_items``) in padded chunks; numpy outputs."""
    outs = None
    for i in range(0, n_items, chunk):
        j = min(i + chunk, n_items)
        idx = np.pad(np.arange(i, j), (0, chunk - (j - i)), mode="edge")  # one compiled shape
        res = f(*[jnp.asarray(a[idx], dt) for a in per_item], *consts)
        res = [np.asarray(r, np.float64)[: j - i] for r in (res if isinstance(res, tuple) else (res,))]
        outs = [np.empty((n_items,) + r.shape[1:]) for r in res] if outs is None else outs
        for o, r in zip(outs, res):
            o[i:j] = r
    return outs if outs is not None else []


# --- public API ------------------------------------------------------------------------------------


def _maps_arrays(maps, P: int):
    if isinstance(maps, Mapping) or hasattr(maps, "data_vars"):
        missing = [k for k in MAP_NAMES if k not in maps]
        if missing:
            raise ValueError(f"maps lack {missing}; need {MAP_NAMES}")
        vals = [np.asarray(maps[k]) for k in MAP_NAMES]
    elif isinstance(maps, (tuple, list)) and len(maps) == 5:
        vals = [np.asarray(v) for v in maps]
    else:
        raise ValueError(f"maps must be a mapping with keys {MAP_NAMES} or a 5-tuple in that order")
    shapes = {"a_d": (P, 3), "a_s": (P, 3), "sigma": (P,), "gamma": (P,), "normal": (P, 3)}
    out = {}
    for k, v in zip(MAP_NAMES, vals):
        v = np.asarray(v, dtype=np.float64)
        if v.size != int(np.prod(shapes[k])):
            raise ValueError(f"map {k!r} has shape {v.shape}; expected {P} pixels ({shapes[k]} after flattening)")
        v = v.reshape(shapes[k])
        if not np.all(np.isfinite(v)):
            raise ValueError(f"map {k!r} contains NaN or infinite values")
        out[k] = v
    if np.any(out["sigma"] <= 0):
        raise ValueError("glossiness sigma must be > 0")
    if np.any(out["gamma"] < 1):
        raise ValueError("kurtosis gamma must be >= 1 (App. C)")
    norm = np.linalg.norm(out["normal"], axis=-1)
    if np.any(norm < 1e-6):
        raise ValueError("normals must be non-zero")
    out["normal"] = out["normal"] / norm[:, None]
    if np.any(out["normal"][:, 2] <= 0):
        raise ValueError("normals must point up (n_z > 0), the sample plane's front")
    return out


def _view_setup(setup: Setup, view) -> Setup:
    """``view`` None: the capture setup; a Setup: it replaces screen and camera (the sample turned,
    :func:`paper_repro.simulate.capture.rotated`); a position (3,): a new camera, same screen."""
    if view is None:
        return setup
    if isinstance(view, Setup):
        return view
    E = np.asarray(view, dtype=np.float64)
    if E.shape != (3,):
        raise ValueError(f"view must be a Setup or a camera position (3,), got shape {E.shape}")
    import dataclasses

    return dataclasses.replace(setup, E=E, name=f"{setup.name}+camera")


def render_maps(maps, points, setup: Setup, light, emission: MonitorEmission | None = None, view=None,
                fresnel=True, chunk: int = 512, lobe: str = "microfacet", quad: Quadrature = Quadrature(),
                components: bool = False, dtype=jnp.float32):
    r"""Radiance (..., 3) towards the camera of sample points ``points`` (..., 3) with SVBRDF ``maps``,
    lit by ``light`` on the screen of ``setup`` (Eq. 1, Sec. 5.3; see the module doc).

    ``maps``: mapping (dict, xarray Dataset) or 5-tuple ``(a_d, a_s, sigma, gamma, normal)``, each with
    the points' pixel count: ``a_d``, ``a_s`` (..., 3) (``a_s`` at normal incidence), ``sigma`` and
    ``gamma`` >= 1 (...), ``normal`` (..., 3) (normalised here, n_z > 0).
    ``light``: :class:`Disk` or ``(cx, cy, r)`` (white disk, screen units), :class:`ScreenImage` or an
    array (H, W[, 3]), :class:`ScreenFunction` or a callable ``f(x) -> radiance``; linear radiance
    relative to full white. ``emission``: the monitor's profile (default :class:`MonitorEmission`).
    ``view``: None (capture camera ``setup.E``), a :class:`Setup` (new screen and camera, e.g. the
    sample turned), or a camera position (3,). ``fresnel``: True (Schlick restored at the new
    geometry), ``"capture"`` (frozen at the capture geometry ``setup.E``, Fig. 10 "without Fresnel"),
    False (no Fresnel factor). ``lobe``: one of :data:`LOBES` (module doc). ``components``: return
    ``{"diffuse", "specular"}`` instead of their sum. Units: radiance relative to the screen's white
    at the emission peak, the model's scale (module doc).
    """
    if fresnel not in (True, False, "capture"):
        raise ValueError(f"fresnel must be True, False or 'capture', got {fresnel!r}")
    if lobe not in LOBES:
        raise ValueError(f"lobe must be one of {LOBES}, got {lobe!r}")
    if int(chunk) != chunk or chunk < 1:
        raise ValueError(f"chunk must be a positive integer, got {chunk}")
    emission = MonitorEmission() if emission is None else emission
    pts = check_points(points)
    lead = pts.shape[:-1]
    pts = pts.reshape(-1, 3)
    P = len(pts)
    m = _maps_arrays(maps, P)
    geo = _view_setup(setup, view)
    geo.foot(pts)  # validates: points in front of the (new) screen
    lt = as_light(light)
    kind, data, nodes, w, rgb, feature = _light_parts(lt, geo.aspect, quad)
    if fresnel == "capture":
        wo_c = setup.view_direction(pts)
        fcap = np.asarray(fresnel_mod.schlick(np.clip(np.sum(wo_c * m["normal"], -1), 0, 1))) / fresnel_mod.F0
    else:
        fcap = np.ones(P)
    dt = jnp.dtype(dtype)
    frame = tuple(jnp.asarray(v, dt) for v in (geo.T, geo.t, geo.screen_normal, geo.E))
    em = jnp.asarray(emission.as_array(), dt)

    # which lobes get their own grid (narrow, reaching the light) and which the light's nodes
    xs, widths, hits = (np.asarray(v) for v in _classify(jnp.asarray(pts, dt), jnp.asarray(m["normal"], dt),
                                                           jnp.asarray(m["sigma"], dt), jnp.asarray(m["gamma"], dt), frame))
    specular = np.max(m["a_s"], -1) > 0
    own = hits[:, None] & (widths < quad.switch * feature) & specular[:, None]
    area = specular[:, None] & ~own
    fine = own.copy()
    coarse = np.zeros_like(own)
    rim = np.zeros_like(own)
    if isinstance(lt, Disk):  # lobe grids that miss the disk are skipped; those inside it are smooth
        reach = (quad.lobe_radius + 1.0) * widths
        rho = np.hypot(xs[:, 0] - lt.cx, xs[:, 1] - lt.cy)[:, None]
        gap = rho - lt.r
        border = np.minimum(math.pi - np.abs(xs[:, 0]), math.pi / geo.aspect - np.abs(xs[:, 1]))[:, None]
        inside = (-gap > reach) & (border > reach)
        straddle = own & (gap < reach) & ~inside
        rim = straddle & (rho > reach)  # the footprint lies in an annular sector away from the centre
        area |= straddle & ~rim  # lobes over the disk's centre and rim: wider than r / 11, the disk's nodes resolve them
        fine = np.zeros_like(own)
        coarse = own & inside
    elif isinstance(lt, ScreenImage):  # skip black footprints; constant ones are smooth
        reach = (quad.lobe_radius + 1.0) * widths
        border = np.minimum(math.pi - np.abs(xs[:, 0]), math.pi / geo.aspect - np.abs(xs[:, 1]))[:, None]
        black, flat = _footprint_stats(lt.image, xs, reach, geo.aspect)
        fine = own & ~black & ~(flat & (border > reach))
        coarse = own & ~black & flat & (border > reach)
    # the smooth part needs only the lit nodes (padded to a multiple of 128: few compiled shapes)
    lit_nodes = np.flatnonzero(np.max(rgb, -1) > 0)
    pad = (-len(lit_nodes)) % 128 if len(lit_nodes) else 128
    keep = np.concatenate([lit_nodes, np.full(pad, lit_nodes[0] if len(lit_nodes) else 0)])
    nodes, rgb = nodes[keep], rgb[keep]
    w = np.concatenate([w[lit_nodes], np.zeros(pad)])

    dif_out = np.zeros((P, 3))
    spec_out = np.zeros((P, 3))
    fmode = {True: "true", False: "none"}.get(fresnel, fresnel)
    light_consts = (jnp.asarray(nodes, dt), jnp.asarray(w, dt), jnp.asarray(rgb, dt))
    cols = [m["a_d"], m["a_s"], m["sigma"], m["gamma"], m["normal"], fcap, area.astype(np.float64), pts]
    for flag in (False, True):  # pixels with and without wide lobes, each its own compiled variant
        sel = np.flatnonzero(area.any(1) == flag)
        if len(sel) == 0:
            continue
        f = _compiled("pixel", lobe=lobe, fresnel=fmode, do_area_spec=flag)
        dif, spec = _run_chunks(f, [c[sel] for c in cols], (frame, em) + light_consts, len(sel), chunk, dt)
        dif_out[sel] += dif
        spec_out[sel] += spec
    sig_l = np.stack(kurtosis_widths_np(m["sigma"], m["gamma"]), -1)  # (P, 2)
    data_j = jax.tree.map(lambda v: jnp.asarray(v, jnp.int32 if v.dtype.kind == "i" else dt), data)
    for mask, nodes_u in ((fine, quad.lobe_nodes), (coarse, quad.smooth_nodes)):
        pix, lob = np.nonzero(mask)
        if len(pix) == 0:
            continue
        U, h_u = _grid_u(quad.lobe_radius, nodes_u)
        f = _compiled("lobe", kind=kind, aspect=float(geo.aspect), lobe=lobe, fresnel=fmode, h_u=h_u)
        (res,) = _run_chunks(f, [sig_l[pix, lob], m["normal"][pix], fcap[pix], pts[pix]],
                             (frame, em, data_j, jnp.asarray(U, dt)), len(pix), chunk, dt)
        np.add.at(spec_out, pix, 0.5 * res * m["a_s"][pix])
    pix, lob = np.nonzero(rim)
    if len(pix):
        reach_r = (quad.lobe_radius + 1.0) * widths[pix, lob]
        rho_r = np.hypot(xs[pix, 0] - lt.cx, xs[pix, 1] - lt.cy)
        window = np.stack([np.maximum(rho_r - reach_r, 0.0), np.full(len(pix), lt.r),
                           np.arctan2(xs[pix, 1] - lt.cy, xs[pix, 0] - lt.cx), np.arcsin(np.minimum(reach_r / rho_r, 1.0))], -1)
        gu, gw = np.polynomial.legendre.leggauss(quad.rim_nodes)
        f = _compiled("rim", aspect=float(geo.aspect), lobe=lobe, fresnel=fmode)
        (res,) = _run_chunks(f, [sig_l[pix, lob], window, m["normal"][pix], fcap[pix], pts[pix]],
                             (frame, em, data_j, (jnp.asarray(gu, dt), jnp.asarray(gw, dt))), len(pix), chunk, dt)
        np.add.at(spec_out, pix, 0.5 * res * m["a_s"][pix])
    if components:
        return {"diffuse": dif_out.reshape(lead + (3,)), "specular": spec_out.reshape(lead + (3,))}
    return (dif_out + spec_out).reshape(lead + (3,))


def maps_from_theta(theta) -> dict:
    """The maps of :func:`render_maps` from the fit's unknowns ``theta`` (..., 10) (:func:`paper_repro.model.unpack`)."""
    from .model import unpack

    a_d, a_s, sigma, gamma, n = (np.asarray(v) for v in unpack(theta))
    return dict(zip(MAP_NAMES, (a_d, a_s, sigma, gamma, n)))


def to_srgb(linear, exposure: float = 1.0) -> np.ndarray:
    """Display encoding: ``linear * exposure`` clipped to [0, 1] and sRGB-encoded (IEC 61966-2-1,
    ``colour.cctf_encoding``), float in [0, 1]."""
    import colour

    x = np.clip(np.asarray(linear, dtype=np.float64) * float(exposure), 0.0, 1.0)
    return np.asarray(colour.cctf_encoding(x, function="sRGB"))


def write_exr(path, image) -> None:
    """Write a linear rendering (H, W, 3) or (H, W) as a float32 EXR (:func:`paper_repro.capture_io.write_exr`)."""
    from .capture_io import write_exr as _write

    a = np.asarray(image)
    if a.ndim not in (2, 3) or (a.ndim == 3 and a.shape[-1] != 3):
        raise ValueError(f"an EXR image must be (H, W) or (H, W, 3), got {a.shape}")
    _write(path, a)


def psnr(rendered, reference, peak=None, mask=None) -> float:
    r"""Peak signal-to-noise ratio :math:`10\log_{10}(\text{peak}^2/\text{MSE})` in dB over all
    values (pixels and channels; ``mask`` selects pixels). ``peak`` defaults to the reference's
    maximum (its brightest highlight), the usual convention for linear HDR-ish images."""
    r, g = np.asarray(rendered, dtype=np.float64), np.asarray(reference, dtype=np.float64)
    if r.shape != g.shape:
        raise ValueError(f"rendered {r.shape} and reference {g.shape} must have the same shape")
    if mask is not None:
        mk = np.broadcast_to(np.asarray(mask, bool), r.shape[: np.ndim(mask)])
        r, g = r[mk], g[mk]
    peak = float(np.max(g)) if peak is None else float(peak)
    if not peak > 0:
        raise ValueError(f"peak must be positive, got {peak}")
    mse = float(np.mean((r - g) ** 2))
    return math.inf if mse == 0 else 10.0 * math.log10(peak**2 / mse)
