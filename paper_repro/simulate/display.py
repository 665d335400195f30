r"""The screen as the camera sees it: LCD pixel grid, 8-bit levels, binary frames, emission profile.

Unlike the model's Gaussian :math:`\tilde N_E` (Sec. 4.2), the simulated panel's angular
emission is a heavier-tailed rational profile of the emission direction's tangent
:math:`u = (x - x_0)/d`:

.. math::  E(u) = c\,\Big(1 + \big(\tfrac{u_1}{b_1}\big)^2 + \big(\tfrac{u_2 - m}{b_2(u_2)}\big)^2\Big)^{-q},

with :math:`b_2` taking different values above and below :math:`m` for an asymmetric
(laptop, TN-like) panel (``profile="lcd"``, the default). ``profile="flat"`` is an ideal
Lambertian emitter instead: the same radiance :math:`E(u) = c` in every direction (no cosine
factor on radiance; the cosine of the emitting area's foreshortening is the renderer's
:math:`d/D^3`, as for the LCD profile), a screen the model's Gaussian :math:`\tilde N_E` can only
approach in the limit of an infinitely wide :math:`S`. Grey levels are shown by the thresholded frames of Sec. 4.2, so the
exposure-averaged radiance is :math:`L_0 + (L_1 - L_0)\,\bar h` with :math:`\bar h` the 8-bit
level quantised to the frame count, whatever the display's gamma.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import jax.numpy as jnp
import numpy as np

PROFILES = ("lcd", "flat")
"""Angular emission profiles a :class:`Display` offers."""


@dataclass(frozen=True)
class Display:
    """A monitor: resolution, emission profile, response, black level, frames per exposure."""

    width_px: int = 1920
    height_px: int = 1080
    c: float = 1.0
    b_x: float = 1.1
    b_y_up: float = 0.9
    b_y_down: float = 0.9
    m_y: float = 0.1
    q: float = 1.0  # 1 is evaluated without a power (speed)
    gamma: float = 2.2
    black_level: float = 0.002
    n_frames: int = 180  # 3 s exposure at 60 Hz (Sec. 4.2)
    name: str = "desktop IPS"
    profile: str = "lcd"  # angular emission: "lcd" (the rational profile above) or "flat" (Lambertian)

    def __post_init__(self):
        if self.profile not in PROFILES:
            raise ValueError(f"unknown emission profile {self.profile!r}; choose one of {PROFILES}")

    @property
    def aspect(self) -> float:
        return self.width_px / self.height_px

    def emission(self, u_x, u_y):
        """Radiance towards direction tangent ``(u_x, u_y)`` relative to the screen normal, full white:
        the LCD's rational profile, or the constant ``c`` of a flat (Lambertian) panel."""
        if self.profile == "flat":
            return self.c * jnp.ones_like(jnp.asarray(u_x) + jnp.asarray(u_y))
        dy = u_y - self.m_y
        b_y = jnp.where(dy > 0, self.b_y_up, self.b_y_down) if self.b_y_up != self.b_y_down else self.b_y_up
        base = 1.0 + (u_x / self.b_x) ** 2 + (dy / b_y) ** 2
        return self.c / base if self.q == 1.0 else self.c * base ** (-self.q)

    def shown(self, level8):
        """Exposure-averaged relative radiance of 8-bit ``level8`` shown by thresholded binary frames:
        the fraction of frames k with (k + 1/2)/n < level/255, lifted by the black level (Sec. 4.2).
        The display's gamma drops out: each frame is pure black or pure white."""
        on = jnp.clip(jnp.ceil(jnp.asarray(level8) / 255.0 * self.n_frames - 0.5), 0, self.n_frames) / self.n_frames
        return self.black_level + (1.0 - self.black_level) * on

    def pixel_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """Screen coordinates of LCD pixel centres: columns (x) and rows (y, top row first)."""
        hx, hy = np.pi, np.pi / self.aspect
        x = ((np.arange(self.width_px) + 0.5) / self.width_px * 2 - 1) * hx
        y = (1 - (np.arange(self.height_px) + 0.5) / self.height_px * 2) * hy
        return x, y


def desktop_display() -> Display:
    """24-inch IPS panel: wide, symmetric horizontally, slightly brighter above the normal."""
    return Display()


def laptop_display() -> Display:
    """Laptop (TN-like) panel: narrower and asymmetric vertically (the BLUEBOOK setup, Sec. 8)."""
    return Display(width_px=1600, height_px=900, b_x=0.8, b_y_up=0.45, b_y_down=0.75, m_y=0.05, q=1.2, black_level=0.004, name="laptop TN")


def with_profile(display: Display, profile: str) -> Display:
    """``display`` with angular emission ``profile`` ("lcd" or "flat"); the same object if unchanged."""
    return display if profile == display.profile else replace(display, profile=profile, name=f"{display.name} ({profile})")
