"""Calibration (paper Sec. 4.2, App. A): the monitor's emission and the capture's geometry.

- :mod:`~paper_repro.calibration.monitor`   the emission profile from a white-paper capture (Sec. 4.2)
- :mod:`~paper_repro.calibration.target`    the calibration photo's pinhole camera and target (App. A)
- :mod:`~paper_repro.calibration.detection` the target's features in the photo, to sub-pixel accuracy
- :mod:`~paper_repro.calibration.geometry`  the screen and camera pose from one photo of the target,
  and the rectification of photos onto the sample grid (App. A)

The package exports the monitor calibration's API (imported on first use) (``calibrate_monitor``, ``save_emission``,
``load_emission``, ``check_screen``).
"""

import importlib

__all__ = ["BOUNDS", "KIND", "SCREEN_TOLERANCE", "calibrate_monitor", "check_screen", "load_emission", "save_emission"]


def __getattr__(name):
    """The monitor calibration's API, imported on first use (PEP 562), so that the simulator's
    import of :mod:`~paper_repro.calibration.target` does not load the model."""
    if name in __all__:
        return getattr(importlib.import_module(".monitor", __name__), name)
    try:  # a submodule, as an eager import of the API would have made it an attribute
        return importlib.import_module(f".{name}", __name__)
    except ModuleNotFoundError as exc:
        if exc.name != f"{__name__}.{name}":
            raise
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
