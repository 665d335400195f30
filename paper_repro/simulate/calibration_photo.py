r"""The geometric calibration photo of App. A, taken by a perspective camera at E.

App. A: "a single photo taken from the same configuration as the data images ... display an
image of a white square on the monitor. Additionally, we place a mirror and a square marker on
the material sample plane." Unlike the rectified photos of :mod:`.capture`, this photo is what a
pinhole camera at the camera position :math:`E` records, so that :math:`E` can be recovered from
it (:mod:`paper_repro.geometry_calibration`).

Camera model (OpenCV convention): a world point :math:`X` has camera coordinates
:math:`x_c = R (X - E)` (x right, y down, z forward) and pixel coordinates
:math:`u = f\,x_{c,1}/x_{c,3} + c_u`, :math:`v = f\,x_{c,2}/x_{c,3} + c_v`. Pixel ``[i, j]`` (row,
column) covers :math:`[j, j+1) \times [i, i+1)`, its centre is :math:`(j + \tfrac12, i + \tfrac12)`.
No lens distortion.

Scene on the plane :math:`z = 0` (:class:`CalibrationTarget`, world units): white paper
(Lambertian albedo 0.8) everywhere, a front-surface mirror (:math:`a_s = 1`, a very sharp lobe,
no diffuse) and a black square ring marker with an orientation dot. The screen shows a white
square (``render.Extra("square", ...)``).

Radiance per pixel, with ``supersample`` x ``supersample`` ray samples per pixel for the
material coverage (exact plane geometry; a real sensor integrates over the pixel area):

* paper and marker are Lambertian, so their radiance is :math:`a_d(p)` times one smooth factor
  (render's Lambert term, view independent) that :func:`render.render` evaluates with
  :math:`a_d = 1` at nodes every ``FIELD_STEP`` pixels, interpolated to the pixel centres: the
  pixel gets that factor times its mean albedo;
* where a pixel sees any mirror, :func:`render.render` gives the mirror's radiance towards E at
  ``mirror_supersample`` x ``mirror_supersample`` ray samples (the reflection of the white square,
  blurred only by the lobe; at pixels that straddle the mirror's border, as if the mirror went
  on: it reflects black there), weighted by the pixel's mirror coverage; pixels across the
  reflection's edges are sampled again at ``edge_supersample`` x ``edge_supersample`` rays.

Only the plane is in view (the camera looks down at the sample; the screen itself is not in the
frame).

Ray samples are stratified and jittered (from ``rng``), so that the sampling's residual error
is noise that averages out along an edge rather than a bias along it.

The simulator never calls the analytic model.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from ..setup import Setup
from . import render
from .camera import Camera
from .display import Display

SCREEN_SQUARE = (0.0, 0.0, 1.0)
"""The white square on the screen: centre x, y and half side in screen units (the screen is
[-pi, pi] x [-pi/a, pi/a]). Its reflection covers about 1.5 x 2.1 world units of the mirror in
both presets."""

QUADRATURE = render.Quadrature(omega_max=20.0)
"""A square carries no fine sinusoids (as for capture's relighting photos): local grids need not
resolve 57 rad per unit."""


@dataclass(frozen=True)
class PinholeCamera:
    """Intrinsics of the calibration camera: ``width`` x ``height`` pixels, focal length
    ``focal`` in pixels, principal point ``(cu, cv)`` in pixels (default: the image centre).

    The defaults give a 320 x 240 photo with a 39-degree horizontal field of view
    (f = 450 px, a 50 mm lens on an APS-C sensor at this resolution): from the presets' camera
    distances (9.5 and 12.2 world units) it covers about +-3.4 and +-4.3 units of the sample
    plane across at the sample centre, the mirror and the marker with margin.
    """

    width: int = 320
    height: int = 240
    focal: float = 450.0
    cu: float | None = None
    cv: float | None = None

    def __post_init__(self):
        if not (int(self.width) == self.width >= 8 and int(self.height) == self.height >= 8):
            raise ValueError(f"PinholeCamera needs integer width, height >= 8, got {self.width} x {self.height}")
        if not (np.isfinite(self.focal) and self.focal > 0):
            raise ValueError(f"PinholeCamera focal length must be positive, got {self.focal}")

    @property
    def principal_point(self) -> tuple[float, float]:
        return (self.width / 2 if self.cu is None else float(self.cu), self.height / 2 if self.cv is None else float(self.cv))

    @property
    def K(self) -> np.ndarray:
        """The 3x3 intrinsic matrix."""
        cu, cv = self.principal_point
        return np.array([[self.focal, 0.0, cu], [0.0, self.focal, cv], [0.0, 0.0, 1.0]])

    def rays(self, u, v) -> np.ndarray:
        """Unit ray directions in camera coordinates through pixel coordinates ``u``, ``v``."""
        cu, cv = self.principal_point
        d = np.stack(np.broadcast_arrays((np.asarray(u) - cu) / self.focal, (np.asarray(v) - cv) / self.focal, 1.0), -1)
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def project(self, X, R, E) -> np.ndarray:
        """Pixel coordinates (..., 2) of world points ``X`` (..., 3) for rotation ``R``, centre ``E``."""
        xc = (np.asarray(X) - E) @ np.asarray(R).T
        return xc[..., :2] / xc[..., 2:] * self.focal + np.array(self.principal_point)


def look_at(E, target=(0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Rotation R (world -> camera, rows: right, down, forward) of a camera at ``E`` looking at
    ``target`` with the world's ``up`` pointing up in the image."""
    E, target, up = (np.asarray(a, dtype=np.float64) for a in (E, target, up))
    f = target - E
    if not np.all(np.isfinite(f)) or np.linalg.norm(f) == 0:
        raise ValueError(f"look_at needs finite, distinct E = {E} and target = {target}")
    f /= np.linalg.norm(f)
    r = np.cross(f, up)
    if np.linalg.norm(r) < 1e-9:
        raise ValueError("look_at: the viewing direction is parallel to 'up'")
    r /= np.linalg.norm(r)
    return np.stack([r, np.cross(f, r), f])


@dataclass(frozen=True)
class CalibrationTarget:
    """What lies on the sample plane z = 0 for the calibration photo (world units; the presets'
    1 unit is 8.5 mm on the desktop, 4.9 mm on the laptop).

    * ``marker_centre``, ``marker_outer``, ``marker_inner``: a black (albedo ``black``) square
      ring, axis aligned, outer half side 0.7 and inner half side 0.45 (a 1.4-unit square: 12 cm
      on the desktop, 7 cm on the laptop). Its 8 corners are the calibration features.
    * ``dot``: a black square (centre offset and half side, marker coordinates) inside the ring's
      white interior in the (+x, +y) quadrant: it tells the marker's orientation (a square is
      4-fold symmetric).
    * ``mirror_centre``, ``mirror_half``: the front-surface mirror (half sizes along x and y),
      under the reflection of the screen's white square.
    * ``paper``: albedo of the white paper elsewhere.
    """

    marker_centre: tuple = (2.0, 0.0)
    marker_outer: float = 0.7
    marker_inner: float = 0.45
    dot: tuple = (0.18, 0.18, 0.08)
    mirror_centre: tuple = (-0.15, 0.1)
    mirror_half: tuple = (1.2, 1.6)
    paper: float = 0.8
    black: float = 0.03

    def __post_init__(self):
        dx, dy, dh = self.dot
        if not 0 < self.marker_inner < self.marker_outer:
            raise ValueError("CalibrationTarget needs 0 < marker_inner < marker_outer")
        if not (dh > 0 and max(abs(dx), abs(dy)) + dh < self.marker_inner and min(dx, dy) - dh > 0):
            raise ValueError("the orientation dot must lie inside the (+x, +y) quadrant of the ring's interior")
        mx, my = self.mirror_centre
        hx, hy = self.mirror_half
        cx, cy = self.marker_centre
        if abs(cx - mx) < hx + self.marker_outer and abs(cy - my) < hy + self.marker_outer:
            raise ValueError("the marker must not overlap the mirror")

    def marker_corners(self) -> np.ndarray:
        """World (x, y) of the ring's corners (8, 2): outer then inner, counter-clockwise from
        (-h, -h) as seen from above."""
        s = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=np.float64)
        c = np.asarray(self.marker_centre, dtype=np.float64)
        return np.concatenate([c + self.marker_outer * s, c + self.marker_inner * s])

    def albedo(self, x, y) -> np.ndarray:
        """Lambertian albedo of paper and marker at plane points (0 on the mirror)."""
        cx, cy = self.marker_centre
        lx, ly = np.asarray(x) - cx, np.asarray(y) - cy
        box = np.maximum(np.abs(lx), np.abs(ly))
        ring = (box <= self.marker_outer) & (box >= self.marker_inner)
        dx, dy, dh = self.dot
        dot = np.maximum(np.abs(lx - dx), np.abs(ly - dy)) <= dh
        a = np.where(ring | dot, self.black, self.paper)
        return np.where(self.on_mirror(x, y), 0.0, a)

    def on_mirror(self, x, y) -> np.ndarray:
        mx, my = self.mirror_centre
        hx, hy = self.mirror_half
        return (np.abs(np.asarray(x) - mx) <= hx) & (np.abs(np.asarray(y) - my) <= hy)


def plane_points(pinhole: PinholeCamera, R, E, u, v) -> np.ndarray:
    """Intersections (..., 3) of the rays through pixel coordinates ``u``, ``v`` with z = 0
    (NaN where a ray does not go down to the plane)."""
    d = pinhole.rays(u, v) @ np.asarray(R)  # world directions
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(d[..., 2] < -1e-9, -E[2] / d[..., 2], np.nan)
    return E + s[..., None] * d


def _surface(P: int, mirror: bool) -> render.Surface:
    f = np.float32
    one, zero = np.ones((P, 3), f), np.zeros((P, 3), f)
    return render.Surface(zero if mirror else one, one if mirror else zero, np.full(P, 0.002, f), np.full(P, 1.01, f),
                          np.tile(f([0, 0, 1]), (P, 1)), np.ones(P, f), np.zeros(P, f), np.full((P, 8), -np.pi / 2, f))


@functools.lru_cache(maxsize=4)
def _weights(photos: render.PhotoSet, display: Display, quad: render.Quadrature):
    # Lambert only uses the coarse global grid (render picks the fine one only for specular lobes
    # wider than quad.switch_std), so it stands in for both.
    coarse = render.screen_weights(photos, display, quad)
    return coarse, coarse


_NO_GLOBAL = render.ScreenWeights(np.zeros((1, 2), np.float32), np.zeros((1, 1), np.float32))
"""An empty global grid for the mirror: it has no diffuse part, and its lobe (far narrower than
``quad.switch_std``) is integrated on its own local grid around the mirror point; rays that
reflect away from the screen plane get no light (the lobe does not reach the screen)."""

FIELD_STEP = 4
"""Pixel spacing of the nodes where the Lambertian factor is rendered (then cubic-interpolated)."""


def _lambert_field(setup, display, pinhole, R, photos, quad, weights) -> np.ndarray:
    """Radiance of a white Lambertian plane (albedo 1) at every pixel centre (H, W): rendered at
    nodes every ``FIELD_STEP`` pixels and interpolated (it varies on the scale of the screen's
    distance, hundreds of pixels); 0 where a ray misses the plane."""
    H, W = pinhole.height, pinhole.width
    gu = np.arange(-FIELD_STEP, W + 2 * FIELD_STEP, FIELD_STEP, dtype=np.float64)
    gv = np.arange(-FIELD_STEP, H + 2 * FIELD_STEP, FIELD_STEP, dtype=np.float64)
    nodes = plane_points(pinhole, R, setup.E, *np.meshgrid(gu, gv))
    ok = np.isfinite(nodes[..., 0])
    field = np.zeros(ok.shape)
    if ok.any():
        rad = render.render(_surface(int(ok.sum()), False), nodes[ok], setup, display, photos, quad, weights, camera=setup.E)
        field[ok] = rad[:, 0, 0]
    u, v = np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5)
    out = ndimage.map_coordinates(field, [(v - gv[0]) / FIELD_STEP, (u - gu[0]) / FIELD_STEP], order=3, mode="nearest")
    return np.where(np.isfinite(plane_points(pinhole, R, setup.E, u, v)[..., 0]), np.maximum(out, 0.0), 0.0)


def render_calibration_photo(setup: Setup, display: Display, camera: Camera, pinhole: PinholeCamera,
                             rng: np.random.Generator, quad: render.Quadrature = QUADRATURE,
                             target: CalibrationTarget = CalibrationTarget(), screen_square=SCREEN_SQUARE,
                             rotation=None, supersample: int = 6, mirror_supersample: int = 1,
                             edge_supersample: int = 8) -> np.ndarray:
    """The App. A calibration photo (H, W, 3) in [0, 1] as a pinhole camera at ``setup.E`` takes
    it (looking at the sample centre unless ``rotation`` is given; see the module doc)."""
    R = look_at(setup.E) if rotation is None else np.asarray(rotation, dtype=np.float64)
    if R.shape != (3, 3) or not np.allclose(R @ R.T, np.eye(3), atol=1e-9):
        raise ValueError("rotation must be a 3x3 rotation matrix")
    if not math.isclose(display.aspect, setup.aspect, rel_tol=1e-6):
        raise ValueError(f"display aspect {display.aspect} differs from the setup's {setup.aspect}")
    H, W = pinhole.height, pinhole.width
    photos = render.PhotoSet((), (render.Extra("square", tuple(float(v) for v in screen_square)),))
    weights = _weights(photos, display, quad)

    def samples(n, which=None):  # pixel coordinates of n x n stratified, jittered samples per pixel: (..., n*n) each
        i, j = np.nonzero(np.ones((H, W), bool) if which is None else which)
        o = np.arange(n) / n
        ou, ov = (a.ravel() + rng.uniform(0, 1 / n, (len(i), n * n)) for a in np.meshgrid(o, o))
        u, v = j[:, None] + ou, i[:, None] + ov
        return (u, v) if which is not None else (u.reshape(H, W, -1), v.reshape(H, W, -1))

    def mirror_radiance(which, n):  # mirror radiance at n x n ray samples of the pixels ``which``: (M, n*n)
        mq = plane_points(pinhole, R, setup.E, *samples(n, which))  # (M, n*n, 3)
        ok = np.isfinite(mq[..., 0])
        rad = render.render(_surface(int(ok.sum()), True), mq[ok], setup, display, photos, quad, (_NO_GLOBAL, _NO_GLOBAL), camera=setup.E)
        out = np.zeros(ok.shape, np.float32)
        out[ok] = rad[:, 0, 0]
        return out

    su, sv = samples(supersample)
    q = plane_points(pinhole, R, setup.E, su, sv)
    hit = np.isfinite(q[..., 0])
    qx, qy = np.where(hit, q[..., 0], 1e9), np.where(hit, q[..., 1], 1e9)
    albedo = np.where(hit, target.albedo(qx, qy), 0.0).mean(-1)  # (H, W)
    mirror = (hit & target.on_mirror(qx, qy)).mean(-1)

    radiance = np.where(albedo > 0, albedo * _lambert_field(setup, display, pinhole, R, photos, quad, weights), 0.0).astype(np.float32)
    seen = mirror > 0
    if seen.any():
        coarse = np.zeros((H, W), np.float32)
        coarse[seen] = mirror_radiance(seen, mirror_supersample).mean(-1)
        # pixels across the reflection's edges (a 3 x 3 neighbourhood that varies by more than 3%
        # of the brightest) are sampled again, finer: the lobe's local grid integrates the
        # square's hard edge to first order, so the sharp edge profile steps within a pixel
        spread = ndimage.maximum_filter(coarse, 3) - ndimage.minimum_filter(coarse, 3)
        edge = seen & (spread > 0.03 * max(float(coarse.max()), 1e-12))
        if edge.any():
            coarse[edge] = mirror_radiance(edge, edge_supersample).mean(-1)
        radiance += mirror * coarse
    radiance += camera.ambient * (albedo + 0.05 * mirror)
    return camera.expose(np.repeat(radiance[..., None], 3, -1), rng)
