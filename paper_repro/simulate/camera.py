"""The camera: a linear RAW-like sensor (Sec. 8 used a Canon 5D Mark II).

Radiance is scaled by the exposure to electrons, gets Poisson shot noise and Gaussian read noise
(the usual Poisson-Gaussian model, the Poisson part drawn as a Gaussian of equal variance), is
quantised to 14 bits and clipped at saturation. Photos are returned in [0, 1] (DN / (2^14 - 1))
and are already rectified to the sample plane (the simulator renders per sample-plane pixel).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Camera:
    full_scale: float = 1.5  # radiance (white screen = 1) that saturates the sensor
    full_well: float = 60000.0  # electrons at full scale (a Canon 5D Mark II holds about 60 000)
    read_noise: float = 4.0  # electrons
    bits: int = 14
    ambient: float = 0.002  # ambient radiance reaching the sample (relative to a white screen)

    def expose(self, radiance, rng: np.random.Generator) -> np.ndarray:
        """Photo values in [0, 1] from radiance (any shape); 1.0 means saturated."""
        e = np.clip(np.asarray(radiance, np.float32), 0, None) * np.float32(self.full_well / self.full_scale)
        e += rng.standard_normal(size=e.shape, dtype=np.float32) * np.sqrt(e + np.float32(self.read_noise**2))
        levels = 2**self.bits - 1
        e *= np.float32(levels / self.full_well)
        np.clip(np.round(e, out=e), 0, levels, out=e)
        e /= np.float32(levels)
        return e

    def noise_std(self, value) -> np.ndarray:
        """Standard deviation of a photo value (in [0, 1] units) at mean ``value``."""
        e = np.asarray(value) * self.full_well
        return np.sqrt(e + self.read_noise**2) / self.full_well
