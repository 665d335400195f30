"""Closed-form Gaussian algebra against brute-force numerics (Sec. 6)."""

import numpy as np
import pytest

from paper_repro.model import gaussians as G


def random_spd(rng, scale=1.0):
    A = rng.normal(size=(2, 2))
    return scale * (A @ A.T + 0.3 * np.eye(2))


def grid(m, S, n=401, radius=10.0):
    """Trapezoid nodes along the principal axes of N(m, S) and the node weight."""
    L = np.linalg.cholesky(S)
    u = np.linspace(-radius, radius, n)
    U = np.stack(np.meshgrid(u, u), -1).reshape(-1, 2)
    return m + U @ L.T, abs(np.linalg.det(L)) * (u[1] - u[0]) ** 2


def test_det_inv_match_numpy(rng):
    A = rng.normal(size=(50, 2, 2))
    np.testing.assert_allclose(G.det2(A), np.linalg.det(A), rtol=1e-12)
    np.testing.assert_allclose(G.inv2(A), np.linalg.inv(A), rtol=1e-9, atol=1e-12)
    v = rng.normal(size=(50, 2))
    np.testing.assert_allclose(G.matvec2(A, v), np.einsum("pij,pj->pi", A, v), rtol=1e-12)
    np.testing.assert_allclose(G.quad2(A, v), np.einsum("pi,pij,pj->p", v, A, v), rtol=1e-12)


def test_normalized_integrates_to_weight(rng):
    S = random_spd(rng)
    g = G.normalized(np.array([0.3, -1.0]), S, 0.7)
    x, w = grid(np.asarray(g.m), S)
    assert float(np.sum(G.evaluate(g, x)) * w) == pytest.approx(0.7, rel=1e-10)
    assert float(G.integral(g)) == pytest.approx(0.7, rel=1e-12)


def test_product_is_pointwise_product(rng):
    g1 = G.Gaussian(np.float64(1.3), rng.normal(size=2), random_spd(rng, 0.01))  # narrow, like sigma = 0.004 lobes
    g2 = G.Gaussian(np.float64(0.4), rng.normal(size=2), random_spd(rng, 4.0))
    g = G.product(g1, g2)
    x = np.asarray(g.m) + rng.normal(scale=0.05, size=(200, 2))
    np.testing.assert_allclose(G.evaluate(g, x), G.evaluate(g1, x) * G.evaluate(g2, x), rtol=1e-9)


def test_fourier_against_quadrature(rng):
    S = random_spd(rng)
    g = G.Gaussian(np.float64(2.0), np.array([0.5, -0.2]), S)
    omega = np.array([[0, 0], [1, 0], [0, 2], [3, -1], [4, 4]], dtype=float)
    x, w = grid(np.asarray(g.m), S)
    ref = (np.exp(-1j * omega @ x.T) * np.asarray(G.evaluate(g, x))).sum(1) * w
    np.testing.assert_allclose(G.fourier(g, omega), ref, rtol=1e-9, atol=1e-12)


def test_affine_rule_against_quadrature(rng):
    """F[(a.x + b) G](w) = (a.(m - i S w) + b) F[G](w): the rule behind Eq. (12)."""
    S = random_spd(rng)
    g = G.Gaussian(np.float64(1.0), np.array([-0.4, 0.9]), S)
    a, b = np.array([0.7, -1.1]), 0.35
    omega = np.array([[0, 0], [1, 1], [2, -3], [5, 0]], dtype=float)
    x, w = grid(np.asarray(g.m), S)
    vals = (x @ a + b) * np.asarray(G.evaluate(g, x))
    ref = (np.exp(-1j * omega @ x.T) * vals).sum(1) * w
    np.testing.assert_allclose(G.affine_fourier(a, b, g, omega), ref, rtol=1e-9, atol=1e-12)


def test_batch_shapes_broadcast(rng):
    g = G.normalized(rng.normal(size=(4, 3, 2)), np.broadcast_to(np.eye(2), (4, 3, 2, 2)))
    assert G.fourier(g, np.zeros((7, 2))).shape == (4, 3, 7)
    assert G.expand(g).c.shape == (4, 3, 1)
    other = G.normalized(np.zeros((4, 2)), np.broadcast_to(np.eye(2), (4, 2, 2)))
    assert G.product(g, G.expand(other)).c.shape == (4, 3)
