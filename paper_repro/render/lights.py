r"""Screen lights for relighting (paper Sec. 8, Fig. 9): a disk, an image or a function shown on
the capture screen, and the quadrature of each (:class:`Quadrature`, the module doc of
:mod:`paper_repro.render.relight`).

A light is given in screen units (half-width :math:`\pi`, row 0 of an image at +y) as linear
radiance relative to full white. :func:`light_parts` gives the nodes and weights of its smooth
part (a polar Gauss-Legendre grid over a disk, exact cell averages of an image, cell centres of a
function); :func:`lobe_light` the light at a narrow lobe's own nodes, each edge replaced by the
covered fraction of the node's cell (a disk's rim, a screen border, an image through a
trilinear mip-map), and :func:`footprint_stats` whether an image is black or constant under a
lobe's footprint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import jax.numpy as jnp
import numpy as np

_MIP_FACTOR = 0.6
"""Mip level = log2(factor x node footprint / LCD pixel): 0.6 measured best against brute-force
integration of a rasterised disk (between 0.4 and 2: rim errors up to 0.5%, 1%)."""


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
class LightKind:
    """The static (compile-time) description of a light: 'disk', 'image' (H, W) or 'fn'."""

    name: str
    shape: tuple = ()
    fn: Callable | None = field(default=None, compare=True)


def light_parts(light, aspect: float, quad: Quadrature):
    """(kind, data, nodes (M, 2), weights (M,), rgb (M, 3), feature size) of a light: ``data`` the
    traced arrays of :func:`lobe_light`, the nodes its smooth-part quadrature."""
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
        return LightKind("disk"), data, nodes, w, rgb, light.r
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
        return LightKind("image", (H, W)), (flat, table), nodes, w, cells.reshape(-1, 3), feature
    fn = light.fn
    rgb = np.asarray(jnp.broadcast_to(_as_rgb(fn(jnp.asarray(nodes))), (len(nodes), 3)), dtype=np.float64)
    return LightKind("fn", (), fn), (), nodes, w, rgb, feature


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


def footprint_stats(img, xs, reach, aspect: float):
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


def lobe_light(kind: LightKind, data, x, jac, h_y, aspect: float):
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


def _mip_lookup(kind: LightKind, data, x, jac, h_y, aspect: float):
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
