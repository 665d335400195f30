"""Test configuration: JAX in float64, so that checks against quadrature measure the model and
not float32 rounding (float32 accuracy has its own test in tests/model/test_image_formation.py);
each test file's compiled programs released after it."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

jax.config.update("jax_enable_x64", True)


@pytest.fixture(autouse=True, scope="module")
def _release_compiled_programs():
    """Drop JAX's compiled programs once a test file is done. Each program XLA compiles for the
    CPU (or loads from the persistent cache) holds memory mappings for as long as JAX keeps it,
    which is the life of the process; a pytest worker that runs many test files would reach the
    kernel's limit (``vm.max_map_count``, 65530 by default), and loading the next program then
    fails and takes the worker down with a segmentation fault. Programs a later file needs come
    back from the persistent cache."""
    yield
    jax.clear_caches()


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
