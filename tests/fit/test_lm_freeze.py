"""lm.lm_pixels with frozen unknowns (Fig. 4's single-lobe fits hold log(gamma - 1) fixed)."""

import jax.numpy as jnp
import numpy as np
import pytest

from paper_repro import model
from paper_repro.fit import lm


@pytest.fixture(scope="module")
def problem(model_spectra):
    rng = np.random.default_rng(3)
    P = 16
    pts = np.c_[rng.uniform(-0.4, 0.4, (P, 2)), np.zeros(P)]
    theta = model.pack(rng.uniform(0.2, 0.7, (P, 3)), rng.uniform(0.3, 0.8, (P, 3)), np.exp(rng.uniform(np.log(0.02), np.log(0.1), P)),
                       2.5, rng.normal(0, 0.03, (P, 2))).astype(np.float32)
    pre, Z = model_spectra(pts, theta)
    start = theta.copy()
    start[:, model.A_D] *= 0.8
    start[:, model.LOG_SIGMA] += 0.2
    start[:, model.LOG_GAMMA_M1] = lm.BOUNDS[model.LOG_GAMMA_M1][0]  # a single lobe (gamma -> 1)
    return pre, theta, lm.make_data(Z, scale=lm.white_dc(pre)), jnp.asarray(start)


def test_frozen_unknowns_stay_put_and_others_move(problem):
    pre, _, data, start = problem
    th, cost = lm.lm_pixels(start, data, pre, lm.Priors.of(), 8, frozen=(model.LOG_GAMMA_M1,))
    th = np.asarray(th)
    np.testing.assert_array_equal(th[:, model.LOG_GAMMA_M1], np.asarray(start)[:, model.LOG_GAMMA_M1])
    assert np.abs(th[:, model.A_D] - np.asarray(start)[:, model.A_D]).max() > 1e-3  # the free unknowns were fitted
    assert np.all(np.isfinite(np.asarray(cost)))


def test_freeing_kurtosis_fits_heavy_tails_better(problem):
    """Data of a two-lobe material (gamma = 2.5): the single lobe leaves more unexplained."""
    pre, _, data, start = problem
    pri = lm.Priors.of()
    one, _ = lm.lm_pixels(start, data, pre, pri, 15, frozen=(model.LOG_GAMMA_M1,))
    two, _ = lm.lm_pixels(start.at[:, model.LOG_GAMMA_M1].set(0.0), data, pre, pri, 15)
    f1, f2 = (np.median(np.asarray(lm.data_fraction(t, data, pre))) for t in (one, two))
    assert f2 < 0.5 * f1


def test_no_frozen_is_the_default_step(problem):
    pre, _, data, start = problem
    a, ca = lm.lm_pixels(start, data, pre, lm.Priors.of(), 3)
    b, cb = lm.lm_pixels(start, data, pre, lm.Priors.of(), 3, frozen=())
    np.testing.assert_array_equal(np.asarray(a), np.asarray(b))


def test_bad_frozen_index_is_refused(problem):
    pre, _, data, start = problem
    with pytest.raises(ValueError, match="frozen"):
        lm.lm_pixels(start, data, pre, lm.Priors.of(), 2, frozen=(10,))
