r"""Features of the geometric calibration photo (paper App. A): the screen's white square seen in
the mirror and the square ring marker, located to sub-pixel accuracy.

Edges are located along profiles normal to each side of a rough quadrilateral: the edge position
is the profile's area estimate :math:`s_0 = s_{\max} - \int (p(s) - p_{lo}) / (p_{hi} - p_{lo})\, ds`,
unbiased for any symmetric blur and for the pixel box; lines are fitted by total least squares
and intersected.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage
from scipy.spatial import ConvexHull

from .target import CalibrationTarget, PinholeCamera


def grey(photo, pinhole: PinholeCamera) -> np.ndarray:
    p = np.asarray(photo, dtype=np.float64)
    if p.ndim == 3 and p.shape[-1] in (1, 3):
        p = p.mean(-1)
    if p.ndim != 2:
        raise ValueError(f"photo must have shape (H, W, 3) or (H, W), got {np.shape(photo)}")
    if p.shape != (pinhole.height, pinhole.width):
        raise ValueError(f"photo is {p.shape[1]} x {p.shape[0]} pixels but the pinhole camera is {pinhole.width} x {pinhole.height}")
    if not np.all(np.isfinite(p)):
        raise ValueError("photo contains NaN or infinite values")
    if not p.max() > 0:
        raise ValueError("photo is black: nothing to calibrate from")
    return p


def _pixel_outline(mask: np.ndarray) -> np.ndarray:
    """Corners (n, 2) (u, v) of the pixel squares of ``mask``, for convex hulls of its outline."""
    v, u = np.nonzero(mask)
    c = np.stack([u + 0.5, v + 0.5], -1)
    return (c[:, None, :] + 0.5 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]])).reshape(-1, 2)


def _quad_corners(mask: np.ndarray) -> np.ndarray:
    """Rough corners (4, 2) (u, v pixel coordinates, ordered by angle) of a roughly
    quadrilateral region: the largest-area quadrilateral on its convex hull's vertices, found
    greedily (farthest point, farthest from it, farthest from that diagonal on each side)."""
    pts = _pixel_outline(mask)
    hull = pts[ConvexHull(pts).vertices]
    c = hull.mean(0)
    a = hull[np.argmax(np.sum((hull - c) ** 2, -1))]
    b = hull[np.argmax(np.sum((hull - a) ** 2, -1))]
    n = np.array([-(b - a)[1], (b - a)[0]])
    side = (hull - a) @ n
    p, q = hull[np.argmax(side)], hull[np.argmin(side)]
    quad = np.array([a, p, b, q])
    ang = np.arctan2(*(quad - quad.mean(0)).T[::-1])
    return quad[np.argsort(ang)]


def _edge_points(grey: np.ndarray, a, b, half: float = 2.5, step: float = 0.25) -> np.ndarray:
    """Sub-pixel edge points (n, 2) along the image segment a -> b (its middle 76%): the area
    estimate of the step's position on each profile normal to the segment (module doc)."""
    d = b - a
    length = np.linalg.norm(d)
    d = d / length
    n = np.array([-d[1], d[0]])
    ts = np.linspace(0.12, 0.88, max(4, int(0.76 * length)))
    s = np.arange(-half, half + step / 2, step)
    base = a + ts[:, None] * length * d
    xy = base[:, None, :] + s[None, :, None] * n  # (m, k, 2) pixel coordinates (u, v)
    prof = ndimage.map_coordinates(grey, [xy[..., 1] - 0.5, xy[..., 0] - 0.5], order=1, mode="nearest")
    end = s.size // 7 + 1
    lo, hi = prof[:, :end].mean(1), prof[:, -end:].mean(1)
    contrast = hi - lo
    ok = np.abs(contrast) > 0.2 * np.median(np.abs(contrast))
    frac = (prof - lo[:, None]) / np.where(ok, contrast, 1.0)[:, None]
    s0 = s[-1] - np.trapezoid(np.clip(frac, -0.5, 1.5), s, axis=1)
    ok &= np.abs(s0) < half - 0.75
    return (base + s0[:, None] * n)[ok]


def _fit_line(pts: np.ndarray, min_points: int = 5):
    """Total-least-squares line (unit normal n, offset c: n.x = c) through ``pts``, refitted
    once without points beyond 3 robust standard deviations; and the kept points."""
    if len(pts) < min_points:
        raise ValueError("too few edge points on a side of the quadrilateral")
    for _ in range(2):
        m = pts.mean(0)
        n = np.linalg.svd(pts - m)[2][-1]
        r = (pts - m) @ n
        mad = 1.4826 * np.median(np.abs(r)) + 1e-6
        keep = np.abs(r) < 3 * mad
        if keep.all() or keep.sum() < min_points:
            break
        pts = pts[keep]
    return n, n @ m, pts


def refine_quad(grey, corners, what: str, iterations: int = 3):
    """Sub-pixel corners (4, 2) and the edge points of each side (list of 4 arrays): edge
    points along the current sides, lines fitted to them, corners where adjacent lines meet."""
    for _ in range(iterations):
        lines, sides = [], []
        for k in range(4):
            a, b = corners[k], corners[(k + 1) % 4]
            if not np.linalg.norm(b - a) >= 4:
                raise ValueError(f"{what}: a side of its quadrilateral is shorter than 4 pixels")
            try:
                n, c, pts = _fit_line(_edge_points(grey, a, b))
            except ValueError as e:
                raise ValueError(f"{what}: {e}") from None
            lines.append((n, c))
            sides.append(pts)
        A = [np.stack([lines[k - 1][0], lines[k][0]]) for k in range(4)]
        if min(abs(np.linalg.det(a)) for a in A) < 0.1:  # adjacent sides within 6 degrees of parallel
            raise ValueError(f"{what}: adjacent sides of its quadrilateral are nearly parallel")
        corners = np.array([np.linalg.solve(A[k], [lines[k - 1][1], lines[k][1]]) for k in range(4)])
    return corners, sides


def _components(mask):
    return ndimage.label(mask)


def _touches_border(m):
    return m[0].any() or m[-1].any() or m[:, 0].any() or m[:, -1].any()


def find_square(grey: np.ndarray):
    """The white square's reflection: the largest component above half the photo's maximum;
    rough corners (4, 2)."""
    g = ndimage.gaussian_filter(grey, 1.0)
    paper = np.median(g)
    bright = g > 0.5 * g.max()
    if not g.max() > 8 * paper:
        raise ValueError("the screen's white square is not visible in the mirror (no region much brighter than the paper)")
    lab, n = _components(bright)
    sizes = ndimage.sum(bright, lab, np.arange(1, n + 1))
    m = lab == 1 + int(np.argmax(sizes))
    if m.sum() < 30 or _touches_border(m):
        raise ValueError("the white square's reflection is too small or cut by the photo's border")
    return m, _quad_corners(m)


def find_marker(grey: np.ndarray, square_mask: np.ndarray, target: CalibrationTarget):
    """The ring marker: a dark component (below half the local paper level), off the photo's
    border and away from the square's reflection, that looks like ``target``'s ring: a convex
    quadrilateral outline (solidity > 0.9), a hole of about the expected area fraction
    (inner / outer)^2, much brighter than the ring, holding one dark dot of about the expected
    size. Returns the ring's outer and inner rough corners (4, 2) each and the dot's centroid."""
    g = ndimage.gaussian_filter(grey, 0.7)
    paper = np.median(g)
    level = ndimage.gaussian_filter(ndimage.maximum_filter(ndimage.gaussian_filter(np.minimum(g, 2 * paper), 2), 25), 6)
    dark = (g < 0.5 * level) & ~square_mask
    lab, n = _components(dark)
    sizes = np.bincount(lab.ravel(), minlength=n + 1)
    near_square = set(np.unique(lab[ndimage.binary_dilation(square_mask, iterations=3)]).tolist())
    hole_ratio = (target.marker_inner / target.marker_outer) ** 2
    dot_ratio = (target.dot[2] / target.marker_inner) ** 2
    best = None
    for k, sl in enumerate(ndimage.find_objects(lab), start=1):
        if sl is None or k in near_square or sizes[k] < 40:
            continue
        box = lab[sl]
        m = box == k
        filled = ndimage.binary_fill_holes(m)
        hole = filled & ~m
        if hole.sum() < 20 or any(a.start == 0 or a.stop == b for a, b in zip(sl, lab.shape)):  # or on the border
            continue
        frac = hole.sum() / filled.sum()
        if not 0.5 * hole_ratio < frac < min(0.95, 1.6 * hole_ratio):
            continue
        if filled.sum() / ConvexHull(_pixel_outline(filled)).volume < 0.85:  # not a convex outline
            continue
        dots = [j for j in np.unique(box[hole]) if j not in (0, k) and sizes[j] >= 3]
        if len(dots) != 1 or not 0.2 * dot_ratio < sizes[dots[0]] / hole.sum() < 5 * dot_ratio:
            continue
        if not g[sl][m].mean() < 0.35 * g[sl][hole & (box == 0)].mean():
            continue
        score = abs(np.log(frac / hole_ratio))
        if best is None or score < best[0]:
            best = (score, sl, m, hole, box == dots[0])
    if best is None:
        raise ValueError("marker not found: no dark square ring with an orientation dot on the paper")
    _, sl, m, hole, dot = best
    full = lambda a: np.pad(a, [(b.start, n - b.stop) for b, n in zip(sl, lab.shape)])
    m, hole, dot = full(m), full(hole), full(dot)
    v, u = np.nonzero(dot)
    return _quad_corners(m | hole), _quad_corners(hole), np.array([u.mean() + 0.5, v.mean() + 0.5])
