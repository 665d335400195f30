r"""Geometric calibration from one photo (App. A): camera position E, screen frame T and origin t.

App. A: "We use a simple geometric calibration method to measure the required screen
transformation matrix T, screen origin vector t and the camera position E. This requires only a
single photo taken from the same configuration as the data images. ... display an image of a
white square on the monitor. Additionally, we place a mirror and a square marker on the material
sample plane. This image is enough to compute the calibration and to rectify the sample plane in
the photos."

The photo is modelled as a pinhole camera with known intrinsics :math:`K`, rotation :math:`R`
and centre :math:`E`: :math:`u \sim K R (X - E)` (:class:`~paper_repro.calibration.target.PinholeCamera`).

1. **Camera pose from the marker.** The marker's 8 corners (a black square ring on the plane
   z = 0, known size and position) and the image are related by a homography
   :math:`u \sim H (x, y, 1)^\top` with :math:`K^{-1} H \propto [r_1\ r_2\ \mathbf t_c]`, the first two
   columns of :math:`R` and :math:`\mathbf t_c = -R E`. Normalising the columns, completing
   :math:`r_3 = r_1 \times r_2` and projecting onto a rotation gives :math:`R` and
   :math:`E = -R^\top \mathbf t_c`. The ring's orientation dot picks among the square's 4 symmetric
   assignments; :math:`E_z > 0` picks the handedness.
2. **Screen pose from the mirror.** A mirror in the plane shows the virtual image
   :math:`M X` of each screen point, :math:`M = \mathrm{diag}(1, 1, -1)` (equivalently: the screen
   seen from :math:`E' = M E` through the plane points where the reflection appears). The white
   square's corners :math:`c_k` (screen units) therefore map to the image by a second homography
   with :math:`K^{-1} H' \propto [R M T\ \ R(M t - E)]`, so
   :math:`T = M R^\top \lambda K^{-1} H'_{:,1:2}` (orthonormalised) and
   :math:`t = M (R^\top \lambda K^{-1} H'_{:,3} + E)`. The square is 4-fold symmetric: the
   solution whose front normal faces the sample and that is closest to ``initial`` (or, without
   it, whose screen y axis points most upward) is kept.
3. **Joint refinement.** Both poses (12 parameters) are refined by
   :func:`scipy.optimize.least_squares` on the perpendicular pixel distances of all detected
   sub-pixel edge points to the projected model edges (12 edges).

The features (the marker's corners, the square's, their sub-pixel edge points) come from
:mod:`paper_repro.calibration.detection`.

Assumptions: no lens distortion, a front-surface mirror lying in the sample plane, the square
fully inside the mirror and the marker fully in the photo.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage, optimize
from scipy.spatial.transform import Rotation

from ..capture.setup import SampleGrid, Setup
from . import detection
from .target import CalibrationTarget, PinholeCamera

MIRROR = np.diag([1.0, 1.0, -1.0])


# --- poses ---------------------------------------------------------------------------------


def homography(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """Normalised DLT homography H (3x3) with dst ~ H src, from n >= 4 point pairs (n, 2)."""

    def norm(p):
        c = p.mean(0)
        s = np.sqrt(2) / np.mean(np.linalg.norm(p - c, axis=1))
        return np.array([[s, 0, -s * c[0]], [0, s, -s * c[1]], [0, 0, 1]])

    Ns, Nd = norm(src), norm(dst)
    a = (np.c_[src, np.ones(len(src))]) @ Ns.T
    b = (np.c_[dst, np.ones(len(dst))]) @ Nd.T
    rows = []
    for (x, y, w), (u, v, z) in zip(a, b):
        rows.append([0, 0, 0, -z * x, -z * y, -z * w, v * x, v * y, v * w])
        rows.append([z * x, z * y, z * w, 0, 0, 0, -u * x, -u * y, -u * w])
    h = np.linalg.svd(np.array(rows))[2][-1].reshape(3, 3)
    return np.linalg.inv(Nd) @ h @ Ns


def _closest_rotation(A):
    U, _, Vt = np.linalg.svd(A)
    return U @ np.diag([1, 1, np.linalg.det(U @ Vt)]) @ Vt


def camera_pose(K, plane_xy, image_uv):
    """R (world -> camera) and centre E from plane points (x, y, 0) and their pixels (step 1)."""
    B = np.linalg.solve(K, homography(plane_xy, image_uv))
    lam = 2.0 / (np.linalg.norm(B[:, 0]) + np.linalg.norm(B[:, 1]))
    if B[2, 2] * lam < 0:  # the plane's origin in front of the camera
        lam = -lam
    r1, r2, tc = lam * B[:, 0], lam * B[:, 1], lam * B[:, 2]
    R = _closest_rotation(np.stack([r1, r2, np.cross(r1, r2)], 1))
    return R, -R.T @ tc


def screen_pose(K, R, E, square_xy, image_uv):
    """T (3x2) and t of the screen from the reflected square's corners (step 2)."""
    B = R.T @ np.linalg.solve(K, homography(square_xy, image_uv))  # ~ [M T, M t - E] up to scale
    lam = 2.0 / (np.linalg.norm(B[:, 0]) + np.linalg.norm(B[:, 1]))
    centre = np.r_[square_xy.mean(0), 1.0]
    if (R @ (lam * B @ centre))[2] < 0:  # virtual points in front of the camera
        lam = -lam
    U, _, Vt = np.linalg.svd(lam * B[:, :2], full_matrices=False)
    T = MIRROR @ (U @ Vt)
    return T, MIRROR @ (lam * B[:, 2] + E)


def _rotations(quad):
    """The 8 ways to assign image corners (4, 2) to model corners in order: 4 rotations, 2 senses."""
    out = []
    for order in (quad, quad[::-1]):
        for k in range(4):
            out.append(np.roll(order, -k, axis=0))
    return out


def _square_corners(screen_square):
    cx, cy, hs = screen_square
    return np.array([[cx - hs, cy - hs], [cx + hs, cy - hs], [cx + hs, cy + hs], [cx - hs, cy + hs]], dtype=np.float64)


# --- joint refinement ----------------------------------------------------------------------


def _line_residuals(uv_pred, sides):
    """Signed distances (pixels) of each side's edge points to the line through the predicted
    corners k, k+1 of ``uv_pred`` (4, 2)."""
    res = []
    for k, pts in enumerate(sides):
        a, b = uv_pred[k], uv_pred[(k + 1) % 4]
        d = (b - a) / np.linalg.norm(b - a)
        res.append((pts[:, 0] - a[0]) * d[1] - (pts[:, 1] - a[1]) * d[0])
    return np.concatenate(res)


def _unpack(x, R0, Rs0):
    R = Rotation.from_rotvec(x[:3]).as_matrix() @ R0
    Rs = Rotation.from_rotvec(x[6:9]).as_matrix() @ Rs0
    return R, x[3:6], Rs[:, :2], x[9:12]


def _predict(x, R0, Rs0, pinhole, marker3d, square_xy):
    R, E, T, t = _unpack(x, R0, Rs0)
    uv_marker = pinhole.project(marker3d, R, E)
    uv_square = pinhole.project((square_xy @ T.T + t) @ MIRROR, R, E)
    return uv_marker, uv_square


def _residuals(x, R0, Rs0, pinhole, marker3d, square_xy, marker_sides, square_sides):
    uv_marker, uv_square = _predict(x, R0, Rs0, pinhole, marker3d, square_xy)
    return np.concatenate([_line_residuals(uv_marker[:4], marker_sides[:4]), _line_residuals(uv_marker[4:], marker_sides[4:]),
                           _line_residuals(uv_square, square_sides)])


# --- the calibration -----------------------------------------------------------------------


def calibrate_geometry(photo, pinhole: PinholeCamera, target: CalibrationTarget, screen_square, aspect: float,
                       meters_per_unit: float, initial: Setup | None = None) -> tuple[Setup, dict]:
    """Recover ``Setup(T, t, E)`` from the App. A calibration photo (module doc, steps 1-3).

    ``photo``: (H, W, 3) or (H, W) linear image from ``pinhole``; ``target``: the marker and
    mirror on the sample plane; ``screen_square``: the white square shown (centre x, y, half
    side, screen units); ``aspect``, ``meters_per_unit``: passed to the Setup; ``initial``: a
    rough setup that picks among the square's symmetric solutions (optional).

    Returns the Setup and a report: camera ``rotation`` (3x3, world -> camera), sub-pixel
    ``marker_corners`` (8, 2) and ``square_corners`` (4, 2) in model order, RMS edge residuals
    ``rms_marker_px`` and ``rms_square_px``, ``n_edge_points``, the ``closed_form`` (E, T, t)
    before the refinement, and the optimiser's ``success``.
    """
    grey = detection.grey(photo, pinhole)
    sq = np.asarray(screen_square, dtype=np.float64)
    if sq.shape != (3,) or not np.all(np.isfinite(sq)) or not sq[2] > 0:
        raise ValueError(f"screen_square must be finite (centre x, centre y, half side > 0), got {screen_square}")
    if not (np.isfinite(aspect) and aspect > 0 and np.isfinite(meters_per_unit) and meters_per_unit > 0):
        raise ValueError("aspect and meters_per_unit must be positive")
    if abs(sq[0]) + sq[2] > np.pi * (1 + 1e-9) or abs(sq[1]) + sq[2] > np.pi / aspect * (1 + 1e-9):
        raise ValueError(f"screen_square {tuple(sq)} does not fit on the screen [-pi, pi] x [-pi/a, pi/a]")
    K = pinhole.K
    square_mask, square_rough = detection.find_square(grey)
    outer_rough, inner_rough, dot_uv = detection.find_marker(grey, square_mask, target)

    outer, outer_sides = detection.refine_quad(grey, outer_rough, "marker not found (outer edge of the ring)")
    inner, inner_sides = detection.refine_quad(grey, inner_rough, "marker not found (inner edge of the ring)")
    inner_idx = [int(np.argmin(np.linalg.norm(inner - c, axis=1))) for c in outer]  # inner corner next to each outer one
    if sorted(inner_idx) != [0, 1, 2, 3]:
        raise ValueError("marker not found: the ring's inner and outer corners do not pair up")
    square, square_sides = detection.refine_quad(grey, square_rough, "white square not visible in the mirror")

    # Step 1: the camera, from the assignment with the camera above the plane and the dot in (+x, +y).
    model = target.marker_corners()
    centre = np.asarray(target.marker_centre, dtype=np.float64)
    pose = None
    for order in _rotations(np.arange(4)):
        uv = np.concatenate([outer[order], inner[np.array(inner_idx)[order]]])
        R, E = camera_pose(K, model, uv)
        H = homography(uv, model)
        dot = H @ np.r_[dot_uv, 1.0]
        dot = dot[:2] / dot[2] - centre
        if E[2] > 0 and dot[0] > 0 and dot[1] > 0:
            pose = (R, E, order)
            break
    if pose is None:
        raise ValueError("marker not found: no assignment of its corners puts the camera above the plane with the dot in place")
    R, E, order = pose
    marker_sides = _sides_in_order(outer_sides, order) + _sides_in_order(inner_sides, [inner_idx[k] for k in order])

    # Step 2: the screen, from the square's reflection.
    square_xy = _square_corners(sq)
    best = None
    for o in _rotations(np.arange(4)):
        T, t = screen_pose(K, R, E, square_xy, square[o])
        n = np.cross(T[:, 0], T[:, 1])
        if n @ (-t) <= 0:
            continue
        score = np.sum(T * initial.T) if initial is not None else T[2, 1]
        if best is None or score > best[0]:
            best = (score, T, t, o)
    if best is None:
        raise ValueError("white square not visible in the mirror: no screen pose faces the sample")
    _, T, t, o = best
    square_sides = _sides_in_order(square_sides, o)
    _check_in_mirror(pinhole, R, E, target, square[o])

    # Step 3: joint refinement on the edge points.
    marker3d = np.c_[model, np.zeros(8)]
    Rs0 = np.c_[T, np.cross(T[:, 0], T[:, 1])]
    x0 = np.r_[np.zeros(3), E, np.zeros(3), t]
    args = (R, Rs0, pinhole, marker3d, square_xy, marker_sides, square_sides)
    sol = optimize.least_squares(_residuals, x0, args=args, loss="soft_l1", f_scale=0.5, x_scale="jac")
    R1, E1, T1, t1 = _unpack(sol.x, R, Rs0)
    res = _residuals(sol.x, *args)
    n_marker = sum(len(s) for s in marker_sides)
    uv_marker, uv_square = _predict(sol.x, R, Rs0, pinhole, marker3d, square_xy)
    setup = Setup(T=T1, t=t1, E=E1, aspect=float(aspect), meters_per_unit=float(meters_per_unit), name="calibrated")
    report = {
        "rotation": R1,
        "marker_corners": uv_marker,
        "square_corners": uv_square,
        "rms_marker_px": float(np.sqrt(np.mean(res[:n_marker] ** 2))),
        "rms_square_px": float(np.sqrt(np.mean(res[n_marker:] ** 2))),
        "n_edge_points": int(len(res)),
        "closed_form": {"E": E, "T": T, "t": t},
        "success": bool(sol.success),
    }
    return setup, report


def _sides_in_order(sides, order):
    """Edge points of the model's sides k -> k+1 given the image corners ``order`` (model k =
    image corner order[k]); image side j joins image corners j, j+1."""
    out = []
    for k in range(4):
        a, b = order[k], order[(k + 1) % 4]
        j = a if (a + 1) % 4 == b else b  # the image side between a and b
        out.append(sides[j])
    return out


def _check_in_mirror(pinhole, R, E, target: CalibrationTarget, square_uv):
    """The reflection must lie inside the mirror (else its edges may be the mirror's)."""
    mx, my = target.mirror_centre
    hx, hy = target.mirror_half
    d = pinhole.rays(square_uv[:, 0], square_uv[:, 1]) @ R
    q = E[:2] - E[2] / d[:, 2:] * d[:, :2]
    margin = 0.02 * min(hx, hy)
    if np.any(np.abs(q[:, 0] - mx) > hx - margin) or np.any(np.abs(q[:, 1] - my) > hy - margin):
        raise ValueError("white square not fully visible in the mirror: its reflection reaches the mirror's edge")


def rectify(photo, pinhole: PinholeCamera, rotation, E, grid: SampleGrid = SampleGrid()) -> np.ndarray:
    """The photo resampled (bilinear) on the sample-plane ``grid`` (App. A: the calibration also
    rectifies the sample plane): pixel [i, j] of the result sees world (x_j, y_i, 0)."""
    p = np.asarray(photo, dtype=np.float64)
    uv = pinhole.project(grid.points(), np.asarray(rotation), np.asarray(E))
    chans = p[..., None] if p.ndim == 2 else p
    out = np.stack([ndimage.map_coordinates(chans[..., c], [uv[..., 1] - 0.5, uv[..., 0] - 0.5], order=1, mode="constant", cval=np.nan)
                    for c in range(chans.shape[-1])], -1)
    return out[..., 0] if p.ndim == 2 else out
