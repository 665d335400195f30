"""Calibration (paper Sec. 4.2, App. A): the monitor's emission and the capture's geometry.

- :mod:`~paper_repro.calibration.monitor`   the emission profile from a white-paper capture (Sec. 4.2)
- :mod:`~paper_repro.calibration.target`    the calibration photo's pinhole camera and target (App. A)
- :mod:`~paper_repro.calibration.detection` the target's features in the photo, to sub-pixel accuracy
- :mod:`~paper_repro.calibration.geometry`  the screen and camera pose from one photo of the target,
  and the rectification of photos onto the sample grid (App. A)

The package exports the monitor calibration's API (imported on first use) (``calibrate_monitor``, ``save_emission``,
``load_emission``, ``check_screen``).
"""

from ..lazy import lazy_api

__all__ = ["BOUNDS", "KIND", "SCREEN_TOLERANCE", "calibrate_monitor", "check_screen", "load_emission", "save_emission"]


__getattr__ = lazy_api(__name__, ".monitor", __all__)
"""The API of :mod:`monitor` imported on first use (:func:`paper_repro.lazy.lazy_api`)."""
