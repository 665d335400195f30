r"""Illumination patterns and the combination of photos into spectra (paper Sec. 4.3, 8).

Pattern :math:`j` is the windowed complex exponential (Eq. 4)

.. math::  g_j(x) = w(x)\, e^{-i\omega_j^\top x},\qquad
           w(x) = \exp(-\tfrac12 x^\top \Sigma_W^{-1} x),\ \Sigma_W = \mathrm{diag}(1, 1/a^2),

so that photo :math:`Z_{i,j}` is the Fourier transform of :math:`f(x; p_i)` (Eq. 5) at
:math:`\omega_j`. Frequencies are integer 2-vectors: :math:`\omega = (40, 0)` is 40 cycles
across the screen's width :math:`2\pi`. A screen shows only non-negative values, so each
:math:`g_j` is realised by four phase-shifted photos
:math:`g_{j,k}(x) = w(x)\max(0, \sin(\omega_j^\top x + k\pi/2))`, :math:`k = 0..3`, combined as

.. math::  Z_j = (Z_{j,1} - Z_{j,3}) - i\,(Z_{j,0} - Z_{j,2})

since :math:`\max(0,\sin\theta) - \max(0,-\sin\theta) = \sin\theta`; a constant ambient term
cancels in each difference. The DC term is the window photo minus a black photo.
With the 33 frequencies of Sec. 8 that is 32 x 4 + 2 = 130 photos, plus the geometric
calibration photo of App. A: the paper's 131.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


AXIS_FREQUENCIES = (1, 2, 3, 4, 6, 10, 20, 40)
"""Frequencies sampled on each axis and diagonal (Sec. 8)."""

HELD_OUT_AXIS_FREQUENCIES = (5, 8, 14, 30)
"""Extra frequencies on the x and y axes captured for verification only (the grey dots of Fig. 2)."""

DIRECTIONS = ((1, 0), (0, 1), (1, 1), (1, -1))
"""The x axis, the y axis and both diagonals of the frequency plane (Sec. 8)."""


def capture_frequencies(axis_frequencies=AXIS_FREQUENCIES, directions=DIRECTIONS) -> np.ndarray:
    """The capture set of Sec. 8 as integer vectors, shape (33, 2): (0, 0) first, then each
    direction's frequencies in increasing order."""
    rows = [(0, 0)] + [(f * dx, f * dy) for dx, dy in directions for f in axis_frequencies]
    return np.array(rows, dtype=np.int64)


def held_out_frequencies(axis_frequencies=HELD_OUT_AXIS_FREQUENCIES) -> np.ndarray:
    """Held-out verification frequencies on the x and y axes, shape (8, 2)."""
    return capture_frequencies(axis_frequencies, DIRECTIONS[:2])[1:]


def check_frequencies(omega) -> np.ndarray:
    """Validate a frequency list: shape (F, 2), finite, no duplicates."""
    omega = np.asarray(omega)
    if omega.ndim != 2 or omega.shape[1] != 2 or omega.shape[0] == 0:
        raise ValueError(f"frequencies must have shape (F, 2) with F >= 1, got {omega.shape}")
    if not np.all(np.isfinite(omega)):
        raise ValueError("frequencies contain NaN or infinite values")
    if len({tuple(w) for w in omega.tolist()}) != len(omega):
        raise ValueError("frequencies contain duplicates")
    return omega


def window(x, aspect: float) -> np.ndarray:
    r""":math:`w(x) = \exp(-\frac12 (x_1^2 + a^2 x_2^2))`, peak 1 at the screen centre (Sec. 4.3)."""
    x = np.asarray(x, dtype=np.float64)
    return np.exp(-0.5 * (x[..., 0] ** 2 + (aspect * x[..., 1]) ** 2))


def complex_pattern(x, omega, aspect: float) -> np.ndarray:
    r"""The ideal pattern :math:`g_j(x) = w(x)\,e^{-i\omega_j^\top x}` (Eq. 4)."""
    x = np.asarray(x, dtype=np.float64)
    return window(x, aspect) * np.exp(-1j * (x @ np.asarray(omega, dtype=np.float64)))


def phase_pattern(x, omega, k: int, aspect: float) -> np.ndarray:
    r"""A realisable pattern :math:`g_{j,k}(x) = w(x)\max(0, \sin(\omega_j^\top x + k\pi/2))`, values in [0, 1] (Sec. 4.3)."""
    if k not in (0, 1, 2, 3):
        raise ValueError(f"phase index k must be 0, 1, 2 or 3, got {k}")
    x = np.asarray(x, dtype=np.float64)
    return window(x, aspect) * np.maximum(0.0, np.sin(x @ np.asarray(omega, dtype=np.float64) + k * np.pi / 2))


def combine_phases(Z0, Z1, Z2, Z3) -> np.ndarray:
    r""":math:`Z_j = (Z_{j,1} - Z_{j,3}) - i(Z_{j,0} - Z_{j,2})` from the four phase photos (Sec. 4.3)."""
    Z0, Z1, Z2, Z3 = (np.asarray(z, dtype=np.float64) for z in (Z0, Z1, Z2, Z3))
    return (Z1 - Z3) - 1j * (Z0 - Z2)


def combine_dc(window_photo, black_photo) -> np.ndarray:
    """The DC measurement: the window photo minus the black photo (ambient cancels)."""
    return np.asarray(window_photo, dtype=np.float64) - np.asarray(black_photo, dtype=np.float64) + 0j


# --- the photo list -------------------------------------------------------------


@dataclass(frozen=True)
class Photo:
    """One photo of a capture: ``kind`` is 'phase', 'window', 'black' or 'calibration'."""

    index: int
    kind: str
    omega: tuple[int, int] = (0, 0)
    k: int = -1

    @property
    def name(self) -> str:
        """File-name stem, e.g. 'w+040+000_k1', 'window', 'black', 'calibration'."""
        if self.kind == "phase":
            return f"w{self.omega[0]:+04d}{self.omega[1]:+04d}_k{self.k}"
        return self.kind


def capture_plan(frequencies=None, calibration: bool = True) -> list[Photo]:
    """The photos of a capture (Sec. 4.3, 8): four phases per non-zero frequency, then the
    window and black photos for DC, then (optionally) the geometric calibration photo (App. A).

    For the paper's 33 frequencies this is 130 photos, 131 with the calibration photo.
    """
    omega = check_frequencies(capture_frequencies() if frequencies is None else frequencies)
    photos: list[Photo] = []
    for w in omega:
        if np.all(w == 0):
            continue
        for k in range(4):
            photos.append(Photo(len(photos), "phase", (int(w[0]), int(w[1])), k))
    if np.any(np.all(omega == 0, axis=1)):
        photos.append(Photo(len(photos), "window"))
        photos.append(Photo(len(photos), "black"))
    if calibration:
        photos.append(Photo(len(photos), "calibration"))
    return photos


def photos_to_spectrum(photos, plan: list[Photo], frequencies) -> np.ndarray:
    """Combine photos (``photos[i]`` taken under ``plan[i]``, any trailing image shape) into the
    complex measurements ``Z`` of shape ``(F, ...)``, in the order of ``frequencies`` (Sec. 4.3).

    Raises ``ValueError`` naming any frequency whose photos are missing.
    """
    omega = check_frequencies(frequencies)
    photos = np.asarray(photos, dtype=np.float64)
    if photos.shape[0] != len(plan):
        raise ValueError(f"got {photos.shape[0]} photos for a plan of {len(plan)}")
    if not np.all(np.isfinite(photos)):
        raise ValueError("photos contain NaN or infinite values")
    index = {(p.kind, p.omega, p.k): p.index for p in plan}
    out = np.empty((len(omega),) + photos.shape[1:], dtype=np.complex128)
    missing = []
    for j, w in enumerate(omega):
        w = (int(w[0]), int(w[1]))
        if w == (0, 0):
            keys = [("window", (0, 0), -1), ("black", (0, 0), -1)]
        else:
            keys = [("phase", w, k) for k in range(4)]
        if any(key not in index for key in keys):
            missing.append(w)
            continue
        imgs = [photos[index[key]] for key in keys]
        out[j] = combine_dc(*imgs) if w == (0, 0) else combine_phases(*imgs)
    if missing:
        raise ValueError(f"photos missing for frequencies {missing}")
    return out


# --- showing patterns on a real screen -------------------------------------------


def screen_pixel_centres(width_px: int, height_px: int, aspect: float) -> np.ndarray:
    """Screen coordinates of the centres of a ``width_px`` x ``height_px`` LCD, shape (H, W, 2);
    row 0 is the top of the screen (largest y)."""
    if width_px < 1 or height_px < 1:
        raise ValueError(f"screen size must be positive, got {width_px}x{height_px}")
    hx, hy = np.pi, np.pi / aspect
    x = ((np.arange(width_px) + 0.5) / width_px * 2 - 1) * hx
    y = (1 - (np.arange(height_px) + 0.5) / height_px * 2) * hy
    X, Y = np.meshgrid(x, y)
    return np.stack([X, Y], axis=-1)


CALIBRATION_SQUARE = (0.0, 0.0, 1.0)
"""The white square of the geometric calibration photo (App. A): centre x, y and half side in
screen units; ``paper-repro calibrate --photo``'s default ``--square``."""


def pattern_image(photo: Photo, width_px: int, height_px: int) -> np.ndarray:
    """Grey levels in [0, 1] that the screen shows for ``photo`` (Sec. 4.3); the aspect is the
    screen's pixel aspect ``width_px / height_px``. The calibration photo shows the white square
    :data:`CALIBRATION_SQUARE` (App. A), the one ``paper-repro calibrate --photo`` looks for."""
    aspect = width_px / height_px
    x = screen_pixel_centres(width_px, height_px, aspect)
    if photo.kind == "phase":
        return phase_pattern(x, photo.omega, photo.k, aspect)
    if photo.kind == "window":
        return window(x, aspect)
    if photo.kind == "black":
        return np.zeros((height_px, width_px))
    if photo.kind == "calibration":
        cx, cy, half = CALIBRATION_SQUARE
        return ((np.abs(x[..., 0] - cx) <= half) & (np.abs(x[..., 1] - cy) <= half)).astype(np.float64)
    raise ValueError(f"unknown photo kind {photo.kind!r}")
