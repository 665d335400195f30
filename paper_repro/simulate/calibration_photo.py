r"""The geometric calibration photo of App. A, taken by a perspective camera at E.

App. A: "a single photo taken from the same configuration as the data images ... display an
image of a white square on the monitor. Additionally, we place a mirror and a square marker on
the material sample plane." Unlike the rectified photos of :mod:`.capture`, this photo is what a
pinhole camera at the camera position :math:`E` records, so that :math:`E` can be recovered from
it (:mod:`paper_repro.calibration.geometry`).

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

import numpy as np
from scipy import ndimage

from ..calibration.target import CalibrationTarget, PinholeCamera, look_at, plane_points
from ..capture.setup import Setup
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
