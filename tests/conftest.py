"""Test configuration: JAX in float64, so that checks against quadrature measure the model and
not float32 rounding (float32 accuracy has its own test in tests/model/test_image_formation.py)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

jax.config.update("jax_enable_x64", True)


@pytest.fixture
def rng():
    return np.random.default_rng(20130721)


@pytest.fixture(scope="session")
def model_spectra():
    """``(pts, theta) -> (pre, Z)``: the analytic model's own spectra (no simulator gap) of pixels at
    ``pts`` (P, 3) with unknowns ``theta`` (P, 10), desktop setup, c_E = 0.7, float32."""
    from paper_repro import model
    from paper_repro.model.emission import MonitorEmission
    from paper_repro.capture.setup import desktop

    def make(pts, theta):
        pre = model.precompute(desktop(), pts, MonitorEmission(0.7), dtype=jnp.float32)
        return pre, np.asarray(model.spectrum(jnp.asarray(theta, jnp.float32), pre))

    return make
