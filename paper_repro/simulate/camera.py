"""The camera: a linear RAW-like sensor (Sec. 8 used a Canon 5D Mark II).

Radiance is scaled by the exposure to electrons, gets Poisson shot noise and Gaussian read noise
(the usual Poisson-Gaussian model, the Poisson part drawn as a Gaussian of equal variance), is
quantised to 14 bits and clipped at saturation. Photos are returned in [0, 1] (DN / (2^14 - 1))
and are already rectified to the sample plane (the simulator renders per sample-plane pixel).

Resolution. The sensor resolves the sample at a fixed number of photosites, whatever resolution
the capture is simulated at: Sec. 8 computes every solution at the data resolution 1024 x 1024,
so the camera is taken to see the sample across ``photosites_across`` = 1024 photosites. A
capture simulated at N < 1024 pixels is that photo binned to N: each data pixel averages
``binning**2`` = (1024 / N)^2 photosites, whose electrons add (shot noise, read noise per
photosite) and whose codes are averaged. At N = 1024 (and above) a data pixel is one photosite.
``photosites_across=None`` makes every data pixel one photosite at any N (about 1024 / N times
the noise of the paper's camera at low resolution).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Camera:
    full_scale: float = 1.5  # radiance (white screen = 1) that saturates the sensor
    full_well: float = 60000.0  # electrons at full scale (a Canon 5D Mark II holds about 60 000)
    read_noise: float = 4.0  # electrons per photosite
    bits: int = 14
    ambient: float = 0.002  # ambient radiance reaching the sample (relative to a white screen)
    photosites_across: float | None = 1024.0  # photosites across the sample (Sec. 8: 1024 x 1024 data); None: one per data pixel
    binning: float = 1.0  # photosites averaged per data pixel along each axis (set by :meth:`at_size`)

    def at_size(self, size: int) -> "Camera":
        """This camera with the :attr:`binning` of a capture of ``size`` x ``size`` data pixels."""
        b = 1.0 if self.photosites_across is None else max(1.0, self.photosites_across / size)
        return dataclasses.replace(self, binning=float(b))

    def expose(self, radiance, rng: np.random.Generator) -> np.ndarray:
        """Photo values in [0, 1] from radiance (any shape); 1.0 means saturated."""
        n = np.float32(self.binning**2)  # photosites per data pixel
        e = np.clip(np.asarray(radiance, np.float32), 0, None) * np.float32(n * self.full_well / self.full_scale)
        e += rng.standard_normal(size=e.shape, dtype=np.float32) * np.sqrt(e + np.float32(n * self.read_noise**2))
        levels = np.float32(n * (2**self.bits - 1))  # the sum of the photosites' codes
        e *= levels / np.float32(n * self.full_well)
        np.clip(np.round(e, out=e), 0, levels, out=e)
        e /= levels
        return e

    def noise_std(self, value) -> np.ndarray:
        """Standard deviation of a photo value (in [0, 1] units) at mean ``value``."""
        n = self.binning**2
        e = np.asarray(value) * n * self.full_well
        return np.sqrt(e + n * self.read_noise**2) / (n * self.full_well)
