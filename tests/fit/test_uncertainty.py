"""paper_repro.fit.uncertainty: the Laplace approximation's error bars are calibrated where the model
is exact, and show the wide-lobe/diffuse trade as a strong a_d-a_s anticorrelation."""

import jax.numpy as jnp
import numpy as np
import pytest

from paper_repro import model
from paper_repro.fit import lm, uncertainty
from paper_repro.model.emission import MonitorEmission
from paper_repro.capture.setup import desktop


@pytest.fixture(scope="module")
def fitted():
    """1024 pixels of model-generated spectra with Gaussian noise, fitted by the per-pixel LM from the truth."""
    rng = np.random.default_rng(5)
    P = 1024
    pts = np.c_[rng.uniform(-0.5, 0.5, (P, 2)), np.zeros(P)]
    pre = model.precompute(desktop(), pts, MonitorEmission(0.67), dtype=jnp.float32)
    theta = model.pack(rng.uniform(0.1, 0.8, (P, 3)), rng.uniform(0.1, 0.9, (P, 3)), np.exp(rng.uniform(np.log(0.01), np.log(0.3), P)),
                       1 + np.exp(rng.normal(-1, 0.5, P)), rng.normal(0, 0.03, (P, 2))).astype(np.float32)
    Z = np.asarray(model.spectrum(jnp.asarray(theta), pre))
    Z = (Z + 5e-4 * (rng.normal(size=Z.shape) + 1j * rng.normal(size=Z.shape))).astype(np.complex64)
    data, pri = lm.make_data(Z, scale=lm.white_dc(pre)), lm.Priors.of()
    fit = np.asarray(lm.lm_pixels(jnp.asarray(theta), data, pre, pri, 10)[0])
    return theta, fit, uncertainty.laplace(fit, data, pre, pri, np.ones((P, 3)))


@pytest.mark.parametrize("name, sl", [("a_d_std", model.A_D), ("a_s_std", model.A_S), ("log_sigma_std", model.LOG_SIGMA)])
def test_error_bars_cover_the_truth_as_a_gaussian_would(fitted, name, sl):
    theta, fit, u = fitted
    c = uncertainty.coverage(fit[:, sl], theta[:, sl], u[name])
    assert 0.60 <= c["within_1_std"] <= 0.80 and 0.90 <= c["within_2_std"] <= 0.99, c


def test_a_wide_lobe_trades_with_the_diffuse_term(fitted):
    """Wider lobes leave a_d far less certain, and a_d and a_s anticorrelated (a lobe whose light
    spreads over the screen is hard to tell from diffuse light)."""
    theta, _, u = fitted
    sigma = np.exp(theta[:, model.LOG_SIGMA])
    assert np.median(u["a_d_std"][sigma > 0.15]) > 5 * np.median(u["a_d_std"][sigma < 0.03])
    assert u["a_d_a_s_corr"][(sigma > 0.05) & (sigma < 0.2)].mean() < -0.7
    assert (u["a_d_a_s_corr"] < 0).mean() > 0.9


def test_summary_shapes_and_normal_angle():
    theta = model.pack(np.full((2, 3), 0.5), np.full((2, 3), 0.2), 0.1, 1.5, np.array([[0.0, 0.0], [0.3, 0.0]]))
    cov = np.zeros((2, 10, 10))
    cov[:, model.N_X, model.N_X] = 1e-4  # std 0.01 in n_x
    u = uncertainty.summarize(theta, cov, np.ones((2, 3)))
    assert {k: v.shape for k, v in u.items()} == {"a_d_std": (2, 3), "a_s_std": (2, 3), "log_sigma_std": (2,), "normal_std_deg": (2,),
                                                   "a_d_a_s_corr": (2, 3)}
    # d angle / d n_x = 1 / (1 + n_x^2) for a normal tilted along x
    np.testing.assert_allclose(u["normal_std_deg"], np.degrees(0.01 / (1 + np.array([0.0, 0.09]))), rtol=1e-6)
