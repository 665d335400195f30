r"""Geometry of the capture: screen frame, camera and sample plane (paper Sec. 4.1, App. A).

World units follow docs/conventions.md: the screen's half-width is :math:`\pi`, so the
physical screen is :math:`x \in [-\pi, \pi] \times [-\pi/a, \pi/a]` with aspect
:math:`a`. The sample lies in the plane :math:`z = 0` with normal :math:`+z`.
A screen point :math:`x` has world position (Eq. 2)

.. math::  X(x) = T x + t, \qquad T \in \mathbb R^{3\times 2},\ T^\top T = I.

For a sample point :math:`p`, its foot on the screen is :math:`x_0 = T^\top (p - t)`
and its orthogonal distance to the screen :math:`d(p) = n_s^\top (p - t)`, with
:math:`n_s = T_{:,0}\times T_{:,1}` the screen's front normal (it must face the sample).

The two presets are the paper's setups (Sec. 8, Fig. 1 and Fig. 8): a 24-inch 16:9
desktop IPS screen tilted by about 45 degrees with the camera opposite, and a
laptop screen. Distances are not given in the paper; the values below are
plausible desk-top distances and are stated in metres.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field

import numpy as np


def _frozen(a, shape, name) -> np.ndarray:
    a = np.array(a, dtype=np.float64)
    if a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or infinite values: {a}")
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class Setup:
    r"""Screen frame ``T`` (3x2), screen origin ``t``, camera position ``E`` (Sec. 4.1, Eq. 2).

    ``aspect`` is the screen's width/height ratio :math:`a`; ``meters_per_unit``
    converts world units (screen half-width = pi) to metres.
    """

    T: np.ndarray
    t: np.ndarray
    E: np.ndarray
    aspect: float = 16.0 / 9.0
    meters_per_unit: float = 1.0
    name: str = "custom"
    screen_normal: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        T = _frozen(self.T, (3, 2), "T")
        if not np.allclose(T.T @ T, np.eye(2), atol=1e-9):
            raise ValueError("T must have orthonormal columns (T^T T = I), Eq. (2)")
        object.__setattr__(self, "T", T)
        object.__setattr__(self, "t", _frozen(self.t, (3,), "t"))
        object.__setattr__(self, "E", _frozen(self.E, (3,), "E"))
        if not self.aspect > 0:
            raise ValueError(f"aspect must be positive, got {self.aspect}")
        ns = np.cross(T[:, 0], T[:, 1])
        ns.flags.writeable = False
        object.__setattr__(self, "screen_normal", ns)
        if self.E[2] <= 0:
            raise ValueError(f"camera E = {self.E} must be above the sample plane z = 0")

    def as_dict(self) -> dict:
        """JSON-compatible description (the ``setup`` attribute of the stores)."""
        return {"T": self.T.tolist(), "t": self.t.tolist(), "E": self.E.tolist(), "aspect": self.aspect,
                "meters_per_unit": self.meters_per_unit, "name": self.name}

    @classmethod
    def from_dict(cls, d: dict) -> "Setup":
        """The inverse of :meth:`as_dict`."""
        return cls(np.array(d["T"]), np.array(d["t"]), np.array(d["E"]), d["aspect"], d["meters_per_unit"], d.get("name", "custom"))

    @property
    def half_extent(self) -> tuple[float, float]:
        """Half-width and half-height of the physical screen in screen units: (pi, pi / a)."""
        return math.pi, math.pi / self.aspect

    def to_world(self, x) -> np.ndarray:
        """World position X(x) = T x + t of screen points ``x`` (..., 2), Eq. (2)."""
        return np.asarray(x) @ self.T.T + self.t

    def foot(self, p) -> tuple[np.ndarray, np.ndarray]:
        r"""Foot point :math:`x_0 = T^\top(p - t)` and distance :math:`d(p) = n_s^\top(p - t)` (App. B).

        Raises ``ValueError`` for points that are behind (or on) the screen plane.
        """
        p = check_points(p)
        r = p - self.t
        d = r @ self.screen_normal
        if np.any(d <= 0):
            bad = int(np.sum(d <= 0))
            raise ValueError(
                f"{bad} sample point(s) are behind or on the screen plane (d(p) <= 0); "
                "the screen's front normal T[:,0] x T[:,1] must face the sample"
            )
        return r @ self.T, d

    def view_direction(self, p) -> np.ndarray:
        """Unit vectors from sample points ``p`` towards the camera E."""
        v = self.E - check_points(p)
        return v / np.linalg.norm(v, axis=-1, keepdims=True)


def check_points(p) -> np.ndarray:
    """Validate an array of world points of shape (..., 3)."""
    p = np.asarray(p, dtype=np.float64)
    if p.ndim == 0 or p.shape[-1] != 3:
        raise ValueError(f"points must have shape (..., 3), got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("points contain NaN or infinite values")
    return p


def tilted_screen(
    diagonal_inch: float,
    aspect: float,
    screen_distance_m: float,
    screen_angle_deg: float,
    camera_distance_m: float,
    name: str,
) -> Setup:
    r"""A screen facing the sample centre from ``screen_angle_deg`` off the sample normal,
    and the camera on the opposite side in the mirror direction (Fig. 1, left).

    The screen centre lies at distance ``screen_distance_m`` along
    :math:`(0, \sin\theta, \cos\theta)`; its x axis is world x, its y axis points
    up along the tilted screen, and its front normal points at the sample centre.
    The camera sits at ``camera_distance_m`` along :math:`(0, -\sin\theta, \cos\theta)`,
    so the sample centre sees the screen centre in the mirror direction.
    """
    width_m = diagonal_inch * 0.0254 * aspect / math.hypot(aspect, 1.0)
    mpu = width_m / (2.0 * math.pi)
    th = math.radians(screen_angle_deg)
    s, c = math.sin(th), math.cos(th)
    T = np.array([[1.0, 0.0], [0.0, -c], [0.0, s]])
    t = np.array([0.0, s, c]) * screen_distance_m / mpu
    E = np.array([0.0, -s, c]) * camera_distance_m / mpu
    return Setup(T=T, t=t, E=E, aspect=aspect, meters_per_unit=mpu, name=name)


def desktop() -> Setup:
    """The paper's main setup (Sec. 8): 24-inch 16:9 IPS screen tilted by about 45 degrees,
    camera opposite at 45 degrees (the capture angle quoted in Fig. 10's caption)."""
    return tilted_screen(24.0, 16.0 / 9.0, 0.40, 45.0, 0.80, "desktop")


def laptop() -> Setup:
    """The BLUEBOOK setup (Sec. 8, Fig. 8): a 14-inch 16:9 laptop screen, closer and steeper."""
    return tilted_screen(14.0, 16.0 / 9.0, 0.28, 50.0, 0.60, "laptop")


PRESETS = {"desktop": desktop, "laptop": laptop}


def turned_screen(setup: Setup, azimuth_deg: float, tilt_deg: float = 0.0) -> Setup:
    r"""``setup`` with the screen moved about the sample centre, the camera left in place: a further
    screen placement for the same camera and sample (this project's capture extension,
    :mod:`paper_repro.fit.placements`). The screen is first tilted by ``tilt_deg`` further from
    the sample's normal (negative: towards it), about the horizontal axis
    :math:`a = \hat z \times t / |\hat z \times t|`, then turned by ``azimuth_deg`` about the normal
    (the world z axis through the sample centre). Both are rotations :math:`R` about axes through
    the sample centre, :math:`T' = R T`, :math:`t' = R t`, so the screen still faces the sample
    centre. A tilt that takes any of the screen's corners to or below the sample plane is refused.

    >>> turned = turned_screen(desktop(), 90.0)
    >>> bool(np.allclose(turned.E, desktop().E)), np.round(turned.screen_normal, 3).tolist()
    (True, [0.707, -0.0, -0.707])
    >>> raised = turned_screen(desktop(), 0.0, -25.0)  # the screen 20 degrees from the normal
    >>> round(math.degrees(math.acos(raised.t[2] / np.linalg.norm(raised.t))), 6)
    20.0
    """
    R = _rotation(np.array([0.0, 0.0, 1.0]), math.radians(azimuth_deg))
    if tilt_deg:
        axis = np.cross([0.0, 0.0, 1.0], setup.t)
        if np.linalg.norm(axis) < 1e-9 * np.linalg.norm(setup.t):
            raise ValueError("the screen faces the sample along its normal: a tilt has no axis (turn the screen instead)")
        R = R @ _rotation(axis / np.linalg.norm(axis), math.radians(tilt_deg))
    moved = dataclasses.replace(setup, T=R @ setup.T, t=R @ setup.t, name=f"{setup.name}+{Placement(azimuth_deg, tilt_deg).name}")
    w, h = moved.half_extent
    corners = moved.to_world(np.array([[-w, -h], [w, -h], [-w, h], [w, h]]))
    if np.any(corners[:, 2] <= 0):
        raise ValueError(f"a tilt of {tilt_deg:g} degrees takes the screen below the sample plane: tilt it less")
    return moved


def _rotation(axis, angle: float) -> np.ndarray:
    """The rotation by ``angle`` (radians) about the unit vector ``axis`` (Rodrigues' formula)."""
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * K @ K


@dataclass(frozen=True)
class Placement:
    """A further screen placement, as :func:`turned_screen` moves the screen: ``azimuth`` degrees
    about the sample's normal, ``tilt`` degrees further from it (negative: towards it).

    Its :attr:`name` names the files of a capture and of a fit with it (``screen90``,
    ``tilt-25``, ``screen90tilt-25``); :meth:`parse` reads a name back, or a bare number as an
    azimuth.

    >>> Placement.parse("90").name, Placement.parse("tilt-25"), Placement.parse("screen90tilt25").name
    ('screen90', Placement(azimuth=0.0, tilt=-25.0), 'screen90tilt25')
    """

    azimuth: float = 0.0
    tilt: float = 0.0

    def __post_init__(self):
        if not (math.isfinite(self.azimuth) and math.isfinite(self.tilt)):
            raise ValueError(f"a placement's azimuth and tilt must be finite, got {self.azimuth}, {self.tilt}")

    @property
    def name(self) -> str:
        turn = f"screen{self.azimuth:g}" if self.azimuth or not self.tilt else ""
        return turn + (f"tilt{self.tilt:g}" if self.tilt else "")

    def setup(self, base: Setup) -> Setup:
        """``base`` with its screen moved (:func:`turned_screen`)."""
        return turned_screen(base, self.azimuth, self.tilt)

    @classmethod
    def parse(cls, text) -> "Placement":
        """A placement from its :attr:`name`, a number (an azimuth) or a Placement."""
        if isinstance(text, Placement):
            return text
        num = r"([-+]?\d+(?:\.\d*)?)"
        m = re.fullmatch(f"{num}|(?:screen{num})?(?:tilt{num})?", str(text).strip())
        if m is None or not any(m.groups()):
            raise ValueError(f"unknown screen placement {text!r}: give an azimuth in degrees (90), tiltDEG (tilt-25) or screenAZtiltDEG")
        azimuth, turn, tilt = m.groups()
        return cls(float(azimuth or turn or 0.0), float(tilt or 0.0))


@dataclass(frozen=True)
class SampleGrid:
    """Square pixel grid on the sample plane z = 0, centred on the origin (rectified photos, App. A).

    ``size`` is the side length in world units, ``resolution`` the pixels per side.
    Pixel ``[i, j]`` (row i, column j) lies at world ``(x_j, y_i, 0)`` with y decreasing
    down the rows, as an image is viewed.
    """

    size: float = 1.2
    resolution: int = 64

    def __post_init__(self):
        if not (self.size > 0 and int(self.resolution) == self.resolution and self.resolution >= 1):
            raise ValueError(f"SampleGrid needs size > 0 and an integer resolution >= 1, got {self}")

    @property
    def pixel_pitch(self) -> float:
        return self.size / self.resolution

    def coordinates(self) -> tuple[np.ndarray, np.ndarray]:
        """Pixel-centre coordinates (x along columns, y along rows) in world units."""
        h = self.pixel_pitch
        u = (np.arange(self.resolution) + 0.5) * h - self.size / 2
        return u, -u

    def points(self) -> np.ndarray:
        """World positions of all pixel centres, shape (resolution, resolution, 3)."""
        x, y = self.coordinates()
        X, Y = np.meshgrid(x, y)
        return np.stack([X, Y, np.zeros_like(X)], axis=-1)
