"""Argument checks that work on concrete arrays and stay silent under ``jit`` tracing."""

from __future__ import annotations

import jax
import numpy as np


def is_concrete(*xs) -> bool:
    """True when none of ``xs`` is a JAX tracer (so values can be inspected)."""
    return not any(isinstance(x, jax.core.Tracer) for x in xs)


def require(cond, message: str, *values) -> None:
    """Raise ``ValueError(message)`` unless ``cond`` holds everywhere; skipped while tracing."""
    if is_concrete(cond, *values) and not np.all(np.asarray(cond)):
        raise ValueError(message)
