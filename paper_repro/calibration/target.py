r"""The geometric calibration's camera and target (paper App. A): a pinhole camera with known
intrinsics, and what lies on the sample plane for the calibration photo (white paper, a mirror, a
square ring marker with an orientation dot).

Camera model (OpenCV convention): a world point :math:`X` has camera coordinates
:math:`x_c = R (X - E)` (x right, y down, z forward) and pixel coordinates
:math:`u = f\,x_{c,1}/x_{c,3} + c_u`, :math:`v = f\,x_{c,2}/x_{c,3} + c_v`. Pixel ``[i, j]`` (row,
column) covers :math:`[j, j+1) \times [i, i+1)`, its centre is :math:`(j + \tfrac12, i + \tfrac12)`.
No lens distortion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
