"""Package APIs imported on first use (PEP 562), so that importing one module of a package does
not load the others (the simulator imports the capture geometry and the patterns of
:mod:`paper_repro.model` without its analytic model)."""

from __future__ import annotations

import importlib


def lazy_api(package: str, module: str, names):
    """A module ``__getattr__`` for ``package``: each of ``names`` taken from its submodule
    ``module`` (e.g. ``".image_formation"``) when first asked for, any other name imported as a
    submodule (as an eager import of the API would have made it an attribute)."""
    names = frozenset(names)

    def __getattr__(name):
        if name in names:
            return getattr(importlib.import_module(module, package), name)
        try:
            return importlib.import_module(f".{name}", package)
        except ModuleNotFoundError as exc:
            if exc.name != f"{package}.{name}":
                raise
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None

    return __getattr__
