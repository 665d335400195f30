"""The two-lobe specular model and its screen mapping (Sec. 5.2, App. C)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from paper_repro.model import gaussians as G, specular
from paper_repro.capture.setup import desktop, laptop


@pytest.mark.parametrize("gamma", [1.0, 1.01, 1.5, 3.0])
def test_kurtosis_factor_keeps_the_standard_deviation(gamma):
    sigma = 0.05
    s1, s2 = specular.kurtosis_widths(sigma, gamma)
    # variance of the equal mixture of N(0, s1^2) and N(0, s2^2), per axis
    assert float((s1**2 + s2**2) / 2) == pytest.approx(sigma**2, rel=1e-12)
    # numerically: second moment of the mixture density along one axis
    r = np.linspace(-1, 1, 200001)
    dens = 0.5 * (np.exp(-0.5 * r**2 / s1**2) / s1 + np.exp(-0.5 * r**2 / s2**2) / s2) / np.sqrt(2 * np.pi)
    assert np.sum(dens * r**2) / np.sum(dens) == pytest.approx(sigma**2, rel=1e-6)
    if gamma > 1:
        assert float(s1) < sigma < float(s2)  # pointier core, heavier tail


def test_blinn_exponent_of_the_sharpest_lobe():
    """Sec. 8: sigma = 0.004 is a Blinn exponent of roughly 60 000."""
    assert float(specular.blinn_exponent(0.004)) == pytest.approx(62500)


def test_gaussian_approximates_blinn_for_small_half_angles():
    sigma = 0.05
    theta = np.linspace(0, 3 * sigma, 50)
    blinn = np.cos(theta) ** float(specular.blinn_exponent(sigma))
    gauss = np.exp(-0.5 * np.tan(theta) ** 2 / sigma**2)  # |y| = tan(theta_h) on the plane
    assert np.max(np.abs(blinn - gauss)) < 0.01


@pytest.mark.parametrize("preset", [desktop, laptop])
@pytest.mark.parametrize("n_xy", [(0.0, 0.0), (0.15, -0.1), (-0.3, 0.2)])
def test_linearised_map_matches_the_exact_map(preset, n_xy):
    """J^T J of App. C's first-order expansion equals the Jacobian of the exact screen ->
    half-vector-plane map at the mirror point, and that point maps to y = 0."""
    st = preset()
    p = np.array([0.25, -0.4, 0.0])
    n = np.array([n_xy[0], n_xy[1], 1.0])
    n /= np.linalg.norm(n)
    wo = st.view_direction(p)
    xs, D, r, hits = specular.mirror_point(p, n, wo, st.T, st.t, st.screen_normal)
    assert bool(hits)
    B = specular.tangent_basis(n)
    y = lambda x: specular.half_vector_coordinates(x, p, n, wo, st.T, st.t, B)
    np.testing.assert_allclose(y(xs), [0, 0], atol=1e-10)
    J = jax.jacfwd(y)(jnp.asarray(xs))
    np.testing.assert_allclose(specular.screen_metric(n, wo, r, D, st.T), J.T @ J, rtol=1e-8)


def test_screen_lobes_are_normalised_and_centred():
    st = desktop()
    p = np.array([0.1, 0.2, 0.0])
    n = np.array([0.0, 0.0, 1.0])
    wo = st.view_direction(p)
    lobes, hits = specular.screen_lobes(p, n, wo, 0.02, 2.0, st.T, st.t, st.screen_normal)
    assert lobes.c.shape == (2,) and bool(hits)
    np.testing.assert_allclose(G.integral(lobes), [0.5, 0.5], rtol=1e-12)
    xs = specular.mirror_point(p, n, wo, st.T, st.t, st.screen_normal)[0]
    np.testing.assert_allclose(lobes.m, np.stack([xs, xs]))
    # the lobe with gamma > 1 has one narrower and one wider component, ratio gamma^2 in std
    det = np.asarray(G.det2(lobes.S))
    assert (det[1] / det[0]) ** 0.25 == pytest.approx(4.0)


def test_lobe_matches_exact_pullback_near_the_mirror_point():
    """Near x*, the screen Gaussian equals the half-vector-plane lobe evaluated through the exact
    map (times the Jacobian determinant), to first order."""
    st = desktop()
    p = np.array([-0.2, 0.3, 0.0])
    n = np.array([0.05, 0.1, 1.0])
    n /= np.linalg.norm(n)
    wo = st.view_direction(p)
    sigma, gamma = 0.01, 1.0
    lobes, _ = specular.screen_lobes(p, n, wo, sigma, gamma, st.T, st.t, st.screen_normal)
    xs, D, r, _ = specular.mirror_point(p, n, wo, st.T, st.t, st.screen_normal)
    B = specular.tangent_basis(n)
    detJ = np.sqrt(np.linalg.det(np.asarray(specular.screen_metric(n, wo, r, D, st.T))))
    L = np.linalg.cholesky(np.asarray(lobes.S[0]))
    for u in ([0.5, 0], [0, 1.0], [-1, 1], [1.5, -0.5]):
        x = np.asarray(xs) + L @ np.array(u)
        y = np.asarray(specular.half_vector_coordinates(x, p, n, wo, st.T, st.t, B))
        exact = detJ * np.exp(-0.5 * y @ y / sigma**2) / (2 * np.pi * sigma**2)
        assert float(G.evaluate(lobes, x).sum()) == pytest.approx(exact, rel=0.05)


def test_bad_glossiness_and_kurtosis_raise():
    with pytest.raises(ValueError, match="sigma"):
        specular.kurtosis_widths(0.0, 1.5)
    with pytest.raises(ValueError, match="sigma"):
        specular.kurtosis_widths(-0.1, 1.5)
    with pytest.raises(ValueError, match="gamma"):
        specular.kurtosis_widths(0.1, 0.9)


def test_ggx_mixture_is_close_to_the_ggx_slope_density():
    """The four Gaussians of GGX_SCALES / GGX_WEIGHTS against GGX's slope density
    1 / (pi a^2 (1 + r^2/a^2)^2): L1 distance over the plane 0.0193 (0 = equal, 2 = disjoint), the
    best single Gaussian 0.36; weights sum to 1; and the GGX mixture's widths are the pair's times
    sqrt(2) rho_j."""
    r = np.concatenate([np.linspace(0, 3, 6000, endpoint=False), np.geomspace(3, 5000, 40000)])
    dr = np.gradient(r)
    ggx = 1 / (np.pi * (1 + r**2) ** 2)
    s, w = np.array(specular.GGX_SCALES), np.array(specular.GGX_WEIGHTS)
    mix = (w[:, None] * np.exp(-0.5 * r**2 / s[:, None] ** 2) / (2 * np.pi * s[:, None] ** 2)).sum(0)
    l1 = np.sum(np.abs(mix - ggx) * 2 * np.pi * r * dr)
    assert l1 == pytest.approx(0.0193, abs=5e-4)
    assert w.sum() == pytest.approx(1.0, abs=1e-12) and float(specular.GGX.weight.sum()) == pytest.approx(1.0)
    s1, s2 = specular.kurtosis_widths(0.07, 1.4)
    widths = specular.component_widths(0.07, 1.4, specular.GGX)
    np.testing.assert_allclose(widths, np.concatenate([s1 * np.sqrt(2) * s, s2 * np.sqrt(2) * s]), rtol=1e-12)
    np.testing.assert_allclose(specular.component_widths(0.07, 1.4), [s1, s2], rtol=1e-12)
