"""Levenberg-Marquardt and the grid searches (paper_repro.fit.lm), on the model's own spectra."""


import jax.numpy as jnp
import numpy as np

from paper_repro import evaluate, model
from paper_repro.fit import initial, lm


def test_normal_equations_equal_the_full_jacobians(synthetic):
    """The Gauss-Newton system assembled from the compact Jacobian equals J^T W J and J^T W r of
    the full Jacobian (P, F, 3, 10), with the point priors added, and the cost is the objective."""
    pre, theta, Z = synthetic
    rng = np.random.default_rng(3)
    th = jnp.asarray(theta + rng.normal(0, 0.02, theta.shape), pre.frame.omega.dtype)
    data = lm.make_data(Z, rng.uniform(size=Z.shape) > 0.1, scale=rng.uniform(0.5, 2, Z.shape[0]))
    pri = lm.Priors.of()
    cost, g, H = lm.normal_equations(th, data, pre, pri)
    Zp, J = model.spectrum_and_jacobian(th, pre)
    w = np.asarray(data.w)[..., None]
    r = np.asarray(Zp - data.Z)
    Jn = np.asarray(J)
    H_full = np.einsum("pfcu,pfcv->puv", w * Jn.real, Jn.real) + np.einsum("pfcu,pfcv->puv", w * Jn.imag, Jn.imag) + np.diag(np.asarray(pri.inv_var))
    g_full = np.einsum("pfcu,pfc->pu", w * Jn.real, r.real) + np.einsum("pfcu,pfc->pu", w * Jn.imag, r.imag) + (np.asarray(th) - np.asarray(pri.mu)) * np.asarray(pri.inv_var)
    np.testing.assert_allclose(np.asarray(H), H_full, rtol=1e-4, atol=1e-6 * np.abs(H_full).max())
    np.testing.assert_allclose(np.asarray(g), g_full, rtol=1e-4, atol=1e-6 * np.abs(g_full).max())
    np.testing.assert_allclose(np.asarray(cost), np.asarray(lm.pixel_costs(th, data, pre, pri)), rtol=1e-4)  # float32 data


def test_best_albedos_are_exact_for_the_true_lobe(synthetic):
    pre, theta, Z = synthetic
    weak = lm.Priors(jnp.zeros(10), jnp.full(10, 1e-8))
    th, _ = lm.best_albedos(jnp.asarray(theta[:, 6:]), lm.make_data(Z), pre, weak)
    np.testing.assert_allclose(np.asarray(th)[:, :6], theta[:, :6], atol=5e-3)  # noise 2e-5 per measurement


def test_levenberg_marquardt_recovers_model_data(synthetic):
    """From App. D's guess, the per-pixel LM (with its normal search where it stalls) recovers the
    unknowns of model-generated data: normals within 0.5 degrees, albedos within 2%, log sigma within 0.05."""
    pre, theta, Z = synthetic
    data, pri = lm.make_data(Z, scale=lm.white_dc(pre)), lm.Priors.of()
    g = jnp.asarray(initial.initial_theta(Z, pre))
    th, _ = lm.lm_pixels(g, data, pre, pri, 20)
    bad = np.asarray(lm.data_fraction(th, data, pre)) > 0.02
    if bad.any():
        cand, _ = lm.lm_pixels(lm.search_normals(th, data, pre, pri, centre=g[:, 8:10]), data, pre, pri, 20)
        th = jnp.where(jnp.asarray(bad)[:, None], cand, th)
    a_d, a_s, sigma, _, n = (np.asarray(v) for v in model.unpack(th))
    t_d, t_s, t_sigma, _, t_n = (np.asarray(v) for v in model.unpack(jnp.asarray(theta)))
    assert np.median(evaluate.normal_errors(n, t_n)) < 0.5
    assert np.median(evaluate.relative_errors(a_s, t_s)) < 0.02
    assert np.median(evaluate.relative_errors(a_d, t_d)) < 0.02
    assert np.median(np.abs(np.log(sigma / t_sigma))) < 0.05


def _model_pixels(model_spectra, theta, seed=2):
    rng = np.random.default_rng(seed)
    P = len(theta)
    pre, Z = model_spectra(np.c_[rng.uniform(-0.4, 0.4, (P, 2)), np.zeros(P)], theta)
    return pre, lm.make_data(Z, scale=lm.white_dc(pre)), lm.Priors.of()


def test_refined_normal_search_finds_a_near_mirror(model_spectra):
    """A sigma = 0.004 lobe (CRUMPLED's tape) 0.03 away from the start in the tangent normal: the
    wide search alone leaves the normal on its 0.05 grid; refining it comes within 0.002, and the
    LM then explains the data."""
    rng = np.random.default_rng(5)
    P = 32
    n_true = rng.normal(0, 0.04, (P, 2))
    theta = model.pack(np.full((P, 3), 0.5), np.full((P, 3), 1.0), 0.004, 1.1, n_true).astype(np.float32)
    pre, data, pri = _model_pixels(model_spectra, theta)
    start = jnp.asarray(theta).at[:, 8:10].add(jnp.asarray(rng.choice([-0.03, 0.03], (P, 2)), jnp.float32)).at[:, 6].set(np.float32(np.log(0.06)))
    wide = lm.search_normals(start, data, pre, pri)
    fine = lm.refine_normals(wide, data, pre, pri)
    err = lambda t: np.max(np.abs(np.asarray(t)[:, 8:10] - n_true), -1)
    assert np.median(err(fine)) <= 0.002 < np.median(err(wide))
    th, _ = lm.lm_pixels(fine, data, pre, pri, 8)
    assert np.median(np.asarray(lm.data_fraction(th, data, pre))) < 1e-3


def test_normal_search_around_the_flat_normal_finds_a_far_off_mirror(model_spectra):
    """CRUMPLED's tape at 256: the coupled stages left some near-mirror (sigma = 0.004) pixels'
    normals about 0.45 away from the truth, outside the grid around the start; the grid around
    the flat normal finds (nearly) all of them (the sample is near-planar)."""
    rng = np.random.default_rng(7)
    P = 32
    n_true = rng.normal(0, 0.04, (P, 2))
    theta = model.pack(np.full((P, 3), 0.7), np.full((P, 3), 1.0), 0.004, 1.1, n_true).astype(np.float32)
    pre, data, pri = _model_pixels(model_spectra, theta)
    start = jnp.asarray(theta).at[:, 8:10].add(jnp.asarray([-0.25, -0.45], jnp.float32)).at[:, 6].set(np.float32(np.log(0.06)))
    err = lambda t: np.max(np.abs(np.asarray(t)[:, 8:10] - n_true), -1)
    around = lambda centre: lm.refine_normals(lm.search_normals(start, data, pre, pri, centre=centre), data, pre, pri)
    assert np.median(err(around(start[:, 8:10]))) > 0.1
    assert np.mean(err(around(np.zeros((P, 2), np.float32))) <= 0.002) >= 0.9


def test_lobe_search_escapes_the_narrow_lobe_trade(model_spectra):
    """PYNCHON's scuffs: a wide, heavy-tailed lobe (sigma 0.04, gamma 2.5) started from its
    neighbours' narrow single lobe. The LM alone stays in the narrow-lobe-plus-diffuse minimum;
    after the lobe search it recovers sigma and the diffuse albedo."""
    P = 32
    rng = np.random.default_rng(6)
    theta = model.pack(np.full((P, 3), 0.6), np.full((P, 3), 0.8), 0.04, 2.5, rng.normal(0, 0.02, (P, 2))).astype(np.float32)
    pre, data, pri = _model_pixels(model_spectra, theta)
    start = jnp.asarray(theta).at[:, 6].set(np.float32(np.log(0.013))).at[:, 7].set(np.float32(-3.8))
    start, _ = lm.best_albedos(start[:, 6:], data, pre, pri)
    alone, c_alone = lm.lm_pixels(start, data, pre, pri, 4)
    found, c_found = lm.lm_pixels(lm.search_lobe(start, data, pre, pri), data, pre, pri, 4)
    assert np.median(np.asarray(c_found)) < 0.1 * np.median(np.asarray(c_alone))
    assert np.median(np.abs(np.asarray(found)[:, 6] - np.log(0.04))) < 0.1
    assert np.median(evaluate.relative_errors(np.asarray(found)[:, :3], theta[:, :3])) < 0.05


def test_lowest_picks_the_first_of_the_lowest_and_never_nan():
    cands = jnp.asarray([[10.0, 20.0, 30.0], [11.0, 21.0, 31.0]])[..., None]  # (C=2, P=3, 1)
    costs = jnp.asarray([[1.0, jnp.nan, 2.0], [1.0, 5.0, 1.0]])
    best, c = lm.lowest(cands, costs)
    np.testing.assert_array_equal(np.asarray(best)[:, 0], [10.0, 21.0, 31.0])
    np.testing.assert_array_equal(np.asarray(c), [1.0, 5.0, 1.0])
