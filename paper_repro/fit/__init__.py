"""The reconstruction (paper Sec. 7, App. D, E): capture store -> SVBRDF maps.

- :mod:`~paper_repro.fit.initial`         App. D's initial guess
- :mod:`~paper_repro.fit.priors`          App. E's point and smoothness priors
- :mod:`~paper_repro.fit.lm`              Levenberg-Marquardt per pixel and coupled, the best-albedo
  solve and the grid searches the restarts use (Sec. 7)
- :mod:`~paper_repro.fit.upsample`        Sec. 7.2's upsampling of a fit to a finer grid
- :mod:`~paper_repro.fit.uncertainty`     per-pixel standard deviations (a Laplace approximation)
- :mod:`~paper_repro.fit.config`          the settings (:class:`FitConfig`; the paper's and this
  project's, in one table)
- :mod:`~paper_repro.fit.stages`          one stage's data, the coupled stages, the upsampling
  between stages, the maps of a solution (Sec. 7.1, 7.2)
- :mod:`~paper_repro.fit.restarts`        the per-pixel stage and its restarts
- :mod:`~paper_repro.fit.placements`      the per-pixel stage over several screen placements (this
  project's capture extension)
- :mod:`~paper_repro.fit.reconstruction`  all stages in order, resumable (:func:`reconstruct`)
- :mod:`~paper_repro.fit.results`         the result store's schema

The package exports their API (``fit.FitConfig``, ``fit.reconstruct``, ``fit.fit_pixels``, ...).
"""

from . import placements
from .config import FitConfig
from .reconstruction import (
    FIT_SOURCES,
    WORK_FILES,
    WorkDir,
    capture_digest,
    code_fingerprint,
    config_key,
    fit_source_files,
    reconstruct,
)
from .restarts import FLAT_RESTART_DISTANCE, NEIGHBOURS, PixelFits, fit_pixels
from .stages import (
    VALID_FRACTION,
    data_vectors,
    fit_coupled,
    maps,
    pixel_uncertainty,
    precomputed,
    smoothness,
    stage_data,
    stage_plan,
    upsample_theta,
)
