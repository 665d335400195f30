"""The diffuse lobe: App. B's three-Gaussian fit and the affine factor (Sec. 5.1, App. B)."""

import numpy as np
import pytest

from paper_repro.model import diffuse, gaussians as G
from paper_repro.capture.setup import desktop


def test_appendix_b_constants_are_normalised():
    """U(0) = sum alpha_k / (2 pi s_k^2) = 1 with the printed constants (to their rounding)."""
    assert diffuse.mixture(0.0) == pytest.approx(1.0, abs=2e-3)


def test_own_fit_reproduces_appendix_b():
    alpha, s = diffuse.fit_prototype()
    np.testing.assert_allclose(alpha, diffuse.APPENDIX_B_ALPHA, rtol=0.01)
    np.testing.assert_allclose(s, diffuse.APPENDIX_B_S, rtol=0.01)
    assert diffuse.mixture(0.0, alpha, s) == pytest.approx(1.0, abs=2e-3)
    r = np.linspace(0, 10, 1001)
    assert np.max(np.abs(diffuse.mixture(r**2, alpha, s) - diffuse.prototype(r**2))) < 0.01


def test_inverse_distance4_is_scaled_prototype(rng):
    st = desktop()
    p = np.array([0.2, -0.3, 0.0])
    x0, d = st.foot(p)
    x = x0 + rng.normal(scale=2 * d, size=(500, 2))
    approx = np.sum(G.evaluate(diffuse.inverse_distance4(x0, d), x[:, None, :]), -1)
    # the same mixture, evaluated as d^-4 U((x - x0)/d)
    np.testing.assert_allclose(approx, d**-4 * diffuse.mixture(np.sum(((x - x0) / d) ** 2, -1)), rtol=1e-10)
    exact = 1.0 / np.sum((st.to_world(x) - p) ** 2, -1) ** 2
    assert np.max(np.abs(approx - exact)) < 0.01 * exact.max()


def test_affine_factor_times_mixture_is_lambert(rng):
    """A(x) sum_k N_D,k approximates Eq. (7), the exact Lambertian screen lobe."""
    st = desktop()
    p = np.array([-0.4, 0.1, 0.0])
    n = np.array([0.1, -0.2, 1.0])
    n /= np.linalg.norm(n)
    x0, d = st.foot(p)
    x = x0 + rng.normal(scale=d, size=(500, 2))
    a, b = diffuse.affine_factor(n, p, st.T, st.t, d)
    model = (x @ np.asarray(a) + b) * np.sum(G.evaluate(diffuse.inverse_distance4(x0, d), x[:, None, :]), -1)
    exact = diffuse.rho_d_exact(x, p, n, st.T, st.t, d)
    assert np.max(np.abs(model - exact)) < 0.01 * np.abs(exact).max()


def test_lambert_lobe_integrates_to_the_form_factor():
    """Eq. (7) itself: over the infinite screen plane the clamped Lambertian lobe integrates to the
    form factor of a half-space tilted by theta from the normal, (1 + cos theta) / 2."""
    st = desktop()
    p = np.array([-0.4, 0.1, 0.0])
    n = np.array([0.1, -0.2, 1.0])
    n /= np.linalg.norm(n)
    x0, d = st.foot(p)
    # polar coordinates around the foot point, log-spaced radii out to 1e5 screen units
    t = np.linspace(np.log(1e-3), np.log(1e5), 3000)
    phi = np.linspace(0, 2 * np.pi, 720, endpoint=False)
    R, PHI = np.meshgrid(np.exp(t), phi)
    X = x0 + np.stack([R * np.cos(PHI), R * np.sin(PHI)], -1)
    f = np.clip(diffuse.rho_d_exact(X, p, n, st.T, st.t, d), 0, None)
    total = np.sum(f * R**2) * (t[1] - t[0]) * (phi[1] - phi[0])  # dA = r dr dphi = r^2 dt dphi
    assert total == pytest.approx((1 + n @ -st.screen_normal) / 2, rel=2e-3)
