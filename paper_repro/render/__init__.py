"""Rendering fitted or true maps under new light (paper Sec. 5.3, 8, Fig. 1, 9, 10).

- :mod:`~paper_repro.render.relight`  the maps' reflectance integrated over a screen light from
  any camera (the microfacet, Blinn or Gaussian lobe; Eq. 1)
- :mod:`~paper_repro.render.fresnel`  the Fresnel factor at a new geometry (Schlick's, a metal's,
  a dielectric's of a given index)
- :mod:`~paper_repro.render.lights`   the screen lights (a disk, an image, a function) and their
  quadrature
- :mod:`~paper_repro.render.images`   sRGB encoding, PSNR and EXR output

The package exports their API (``render.render_maps``, ``render.Disk``, ``render.psnr``, ...).
"""

from .fresnel import Dielectric
from .images import psnr, to_srgb, write_exr
from .lights import Disk, Quadrature, ScreenFunction, ScreenImage, as_light
from .relight import BLINN_MAX_SIGMA, LOBES, MAP_NAMES, render_maps
