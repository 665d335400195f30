"""Test configuration: JAX in float64, so that checks against quadrature measure the model and
not float32 rounding (float32 accuracy has its own test in test_model.py)."""

import jax
import numpy as np
import pytest

jax.config.update("jax_enable_x64", True)


@pytest.fixture
def rng():
    return np.random.default_rng(20130721)
