"""App. E's priors (paper_repro.fit.priors): the smoothness operator, the curl prior, the albedo weights."""


import jax
import jax.numpy as jnp
import numpy as np
import pytest

from paper_repro.fit import priors


def _smooth(shape, rng):
    h, w = shape
    return priors.Smoothness(jnp.asarray(rng.uniform(0.5, 2, (h, w - 1, 6)), jnp.float32), jnp.asarray(rng.uniform(0.5, 2, (h - 1, w, 6)), jnp.float32),
                             0.7, 1.3, 25.0)


def test_smoothness_operator_diagonal_and_adjoint():
    """diag(R^T R) and v -> R^T R v agree with the explicit matrix of the linear residual."""
    rng = np.random.default_rng(0)
    shape = (4, 5)
    s = _smooth(shape, rng)
    R = np.asarray(jax.jacfwd(lambda t: priors.smoothness_residual(t, s))(jnp.zeros(shape + (10,), jnp.float32))).reshape(-1, 4 * 5 * 10)
    np.testing.assert_allclose(np.asarray(priors.smoothness_diagonal(shape, s)).ravel(), np.diag(R.T @ R), rtol=1e-5)
    v = rng.normal(size=shape + (10,)).astype(np.float32)
    np.testing.assert_allclose(np.asarray(priors.smoothness_normal_matrix(s, shape)(jnp.asarray(v))).ravel(), R.T @ R @ v.ravel(), rtol=1e-4, atol=1e-3)


def test_curl_prior_vanishes_on_height_field_normals():
    """Normals of a height field (n_x = -dh/dx, n_y = -dh/dy with y up the image) have no curl;
    a rotational field has (App. E's integrability prior)."""
    h, w = 6, 7
    y, x = np.meshgrid(-np.arange(h, dtype=np.float32), np.arange(w, dtype=np.float32), indexing="ij")  # y decreases down the rows
    a, b, c = 0.01, -0.02, 0.015
    theta = np.zeros((h, w, 10), np.float32)
    theta[..., 8], theta[..., 9] = -(2 * a * x + b * y), -(b * x + 2 * c * y)
    s = priors.Smoothness(jnp.zeros((h, w - 1, 6)), jnp.zeros((h - 1, w, 6)), 0.0, 0.0, 1.0)
    assert float(jnp.abs(priors.smoothness_residual(jnp.asarray(theta), s)).max()) < 1e-6
    theta[..., 8], theta[..., 9] = -0.01 * y, 0.01 * x  # curl 0.02 everywhere
    curl = np.asarray(priors.smoothness_residual(jnp.asarray(theta), s))[-(h - 1) * (w - 1):]
    np.testing.assert_allclose(curl, 0.02, rtol=1e-4)


def test_albedo_weights_relax_at_edges():
    """App. E: the albedo smoothness weight is 1/2 over the normalised DC's derivative: small across an edge."""
    dc = np.ones((4, 6, 3))
    dc[:, 3:] = 2.0
    wx, wy = priors.albedo_weights(dc, np.ones((4, 6)), np.full((4, 6), 0.5))
    assert wx.shape == (4, 5, 6) and wy.shape == (3, 6, 6)
    assert wx[0, 2, 0] == pytest.approx(0.5) and wx[0, 2, 3] == pytest.approx(0.25)  # diffuse / specular normalisation
    assert wx[0, 0, 0] == wy[0, 0, 0] == priors.SmoothnessPriors().max_albedo_weight  # flat data: capped
