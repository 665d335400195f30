"""Fixtures of the fit's unit tests: the analytic model's own spectra of 64 pixels."""


import numpy as np
import pytest

from paper_repro import model


@pytest.fixture(scope="module")
def synthetic(model_spectra):
    """Model-generated spectra (the analytic model itself, no gap) for 64 pixels with known theta."""
    rng = np.random.default_rng(1)
    P = 64
    pts = np.c_[rng.uniform(-0.5, 0.5, (P, 2)), np.zeros(P)]
    n_xy = rng.normal(0, 0.05, (P, 2))
    theta = model.pack(rng.uniform(0.1, 0.8, (P, 3)), rng.uniform(0.2, 0.9, (P, 3)), np.exp(rng.uniform(np.log(0.01), np.log(0.15), P)),
                       rng.uniform(1.05, 2.5, P), n_xy).astype(np.float32)
    pre, Z = model_spectra(pts, theta)
    Z = Z + (rng.normal(0, 2e-5, Z.shape) + 1j * rng.normal(0, 2e-5, Z.shape))
    return pre, theta, Z
