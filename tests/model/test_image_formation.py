"""The full image formation model, Eq. (9)-(12), against brute-force integration (Sec. 6)."""

import itertools

import jax.numpy as jnp
import numpy as np
import pytest

from paper_repro import model as M
from paper_repro.capture import patterns
from paper_repro.model import quadrature
from paper_repro.model.emission import MonitorEmission
from paper_repro.capture.setup import SampleGrid, desktop, laptop

OMEGA = patterns.capture_frequencies()


def relative_error(Z, ref):
    """Per-pixel error relative to the pixel's largest spectral magnitude, per channel."""
    return np.max(np.abs(Z - ref) / np.abs(ref).max(axis=-2, keepdims=True))


CASES = list(
    itertools.product(
        [0.004, 0.02, 0.1, 0.3],  # sigma: near-mirror (Blinn 60 000) to very wide
        [1.01, 1.5, 3.0],  # gamma
        [(0.0, 0.0), (0.2, -0.15)],  # flat and tilted normals (tangent form)
    )
)


@pytest.mark.parametrize("sigma,gamma,n_xy", CASES)
def test_analytic_spectrum_equals_quadrature(sigma, gamma, n_xy):
    """All 33 frequencies, points across the sample: relative error <= 1e-3 (measured: ~1e-14)."""
    st = desktop()
    pts = np.array([[0.0, 0.0, 0.0], [0.55, -0.5, 0.0], [-0.5, 0.45, 0.0]])
    theta = M.pack([0.6, 0.5, 0.4], [0.3, 0.35, 0.4], sigma, gamma, n_xy)
    Z = np.asarray(M.spectrum(np.repeat(theta[None], 3, 0), M.precompute(st, pts)))
    for Zi, p in zip(Z, pts):
        ref = np.asarray(quadrature.adaptive_spectrum(theta, p, st, OMEGA))
        assert relative_error(Zi, ref) <= 1e-3
        assert relative_error(Zi, ref) <= 1e-9  # in float64 the two agree to rounding


def test_analytic_spectrum_equals_uniform_grid_brute_force():
    """A second, naive rule: one uniform grid over the screen plane (laptop, custom emission)."""
    st = laptop()
    em = MonitorEmission(c_E=0.9, s_x=0.7, s_y=0.5, m_y=-0.1)
    p = np.array([0.3, 0.2, 0.0])
    theta = M.pack([0.2, 0.3, 0.4], [0.5, 0.5, 0.5], 0.05, 1.8, [-0.1, 0.05])
    Z = np.asarray(M.spectrum(theta[None], M.precompute(st, p[None], em)))[0]
    ref = np.asarray(quadrature.uniform_spectrum(theta, p, st, OMEGA, 0.01, em))
    assert relative_error(Z, ref) <= 1e-6


def test_float32_matches_float64():
    st = desktop()
    pts = SampleGrid(1.2, 6).points()
    theta = np.stack([M.pack([0.5, 0.4, 0.3], [0.2, 0.3, 0.4], s, 1.3, [0.05, -0.1]) for s in np.geomspace(0.004, 0.3, 36)])
    Z64 = np.asarray(M.spectrum(theta, M.precompute(st, pts)))
    Z32 = M.spectrum(theta.astype(np.float32), M.precompute(st, pts, dtype=jnp.float32))
    assert Z32.dtype == jnp.complex64 and Z64.dtype == np.complex128
    assert relative_error(np.asarray(Z32), Z64) <= 1e-4


def test_diffuse_and_specular_parts_are_linear_in_the_albedos():
    st = desktop()
    pre = M.precompute(st, np.zeros((1, 3)))
    base = M.pack([1, 1, 1], [0, 0, 0], 0.05, 1.5, [0, 0])[None]
    spec = M.pack([0, 0, 0], [1, 1, 1], 0.05, 1.5, [0, 0])[None]
    mixed = M.pack([0.2, 0.5, 0.8], [0.1, 0.3, 0.7], 0.05, 1.5, [0, 0])[None]
    Zd, Zs, Zm = (np.asarray(M.spectrum(t, pre)) for t in (base, spec, mixed))
    np.testing.assert_allclose(Zm, Zd * [0.2, 0.5, 0.8] + Zs * [0.1, 0.3, 0.7], rtol=1e-12, atol=1e-15)
    assert np.all(Zd[0, 0].imag == 0) and np.all(Zd[0, 0].real > 0)  # DC is real and positive


def test_specular_dc_is_the_lit_fraction_of_a_narrow_lobe():
    """A narrow normalised lobe integrates the screen's radiance at the mirror point: DC = a_s w(x*) E(x*)."""
    st = desktop()
    p = np.array([0.2, -0.1, 0.0])
    theta = M.pack([0, 0, 0], [1, 1, 1], 0.004, 1.01, [0, 0])
    Z = np.asarray(M.spectrum(theta[None], M.precompute(st, p[None])))[0, 0, 0]
    from paper_repro.model import specular

    xs = specular.mirror_point(p, np.array([0, 0, 1.0]), st.view_direction(p), st.T, st.t, st.screen_normal)[0]
    x0, d = st.foot(p)
    lit = patterns.window(np.asarray(xs), st.aspect) * float(MonitorEmission().radiance(xs, x0, d))
    # the lobe's finite width (std ~0.03 screen units) averages the window's curvature: ~0.3% here
    assert Z.real == pytest.approx(lit, rel=1e-2)
    assert abs(Z.imag) < 1e-2 * Z.real


def test_jacobian_matches_finite_differences(rng):
    st = desktop()
    pts = np.c_[rng.uniform(-0.5, 0.5, (5, 2)), np.zeros(5)]
    pre = M.precompute(st, pts)
    theta = np.stack([M.pack(rng.uniform(0.1, 0.9, 3), rng.uniform(0.1, 0.9, 3), s, g, rng.normal(0, 0.1, 2))
                      for s, g in zip([0.004, 0.01, 0.05, 0.1, 0.3], [1.01, 1.3, 2.0, 1.5, 3.0])])
    Z, J = (np.asarray(v) for v in M.spectrum_and_jacobian(theta, pre))
    np.testing.assert_allclose(Z, M.spectrum(theta, pre), rtol=1e-12, atol=1e-15)
    # central differences; steps balance truncation (~eps^2) against rounding: sharp lobes move
    # fast with the normal, so the normal steps are smaller
    steps = [1e-4] * 8 + [1e-6] * 2
    for u, eps in enumerate(steps):
        dt = np.zeros_like(theta)
        dt[:, u] = eps
        fd = (np.asarray(M.spectrum(theta + dt, pre)) - np.asarray(M.spectrum(theta - dt, pre))) / (2 * eps)
        scale = np.abs(fd).max(axis=(1, 2), keepdims=True) + 1e-12
        assert np.max(np.abs(J[..., u] - fd) / scale) < 1e-6, M.UNKNOWNS[u]
    gj = M.geometric_jacobian(theta, pre)
    np.testing.assert_allclose(J[..., 0, 0], gj.D, rtol=1e-12)


def test_pack_unpack_roundtrip():
    theta = M.pack([[0.1, 0.2, 0.3]], [[0.4, 0.5, 0.6]], [0.02], [1.7], [[0.1, -0.2]])
    a_d, a_s, sigma, gamma, n = M.unpack(theta)
    np.testing.assert_allclose(a_d, [[0.1, 0.2, 0.3]])
    np.testing.assert_allclose(a_s, [[0.4, 0.5, 0.6]])
    np.testing.assert_allclose(sigma, [0.02])
    np.testing.assert_allclose(gamma, [1.7])
    np.testing.assert_allclose(n, [np.array([0.1, -0.2, 1]) / np.sqrt(1.05)])


def test_primal_terms_sum_to_primal():
    st = desktop()
    theta = M.pack([0.6, 0.5, 0.4], [0.3, 0.35, 0.4], 0.05, 1.5, [0.1, 0])
    x = np.random.default_rng(0).normal(size=(50, 2))
    dif, spec = M.primal_terms(x, theta, np.zeros(3), st)
    f0 = np.asarray(M.primal(x, theta, np.zeros(3), st))
    np.testing.assert_allclose(f0, np.asarray(dif.sum(-1))[:, None] * theta[:3] + np.asarray(spec.sum(-1))[:, None] * theta[3:6])


def test_bad_arguments_raise():
    st = desktop()
    pre = M.precompute(st, np.zeros((2, 3)))
    good = np.tile(M.pack([0.5] * 3, [0.5] * 3, 0.05, 1.5, [0, 0]), (2, 1))
    with pytest.raises(ValueError, match=r"shape \(2, 10\)"):
        M.spectrum(good[:, :9], pre)
    with pytest.raises(ValueError, match=r"shape \(2, 10\)"):
        M.spectrum(good[:1], pre)
    bad = good.copy()
    bad[1, 7] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        M.spectrum(bad, pre)
    with pytest.raises(ValueError, match="NaN"):
        M.spectrum_and_jacobian(bad, pre)
    with pytest.raises(ValueError, match="sigma"):
        M.pack([0.5] * 3, [0.5] * 3, 0.0, 1.5, [0, 0])
    with pytest.raises(ValueError, match="gamma"):
        M.pack([0.5] * 3, [0.5] * 3, 0.1, 1.0, [0, 0])
    with pytest.raises(ValueError, match="behind"):
        M.precompute(st, (st.t * 1.5)[None])
    with pytest.raises(ValueError, match="shape"):
        M.precompute(st, np.zeros((4, 2)))
    with pytest.raises(ValueError, match="NaN"):
        M.precompute(st, np.array([[0.0, np.nan, 0.0]]))
    with pytest.raises(ValueError, match="frequencies"):
        M.precompute(st, np.zeros((1, 3)), frequencies=np.zeros((3,)))


def test_a_lobe_meeting_the_screen_edge_on_is_finite():
    """A normal tilted away from a turned screen (a second screen placement) sends the mirror ray
    nearly along the screen plane: the spectrum and its Jacobian stay finite."""
    from paper_repro.capture.setup import turned_screen

    theta = np.float32([[0.554, 0.610, 0.465, 0.343, 0.352, 0.341, -1.3187, -0.7811, 0.38215, 0.00625]])
    p = SampleGrid(1.2, 256).points()[73, 199][None]
    pre = M.precompute(turned_screen(desktop(), 90.0), p, MonitorEmission(0.7), dtype=jnp.float32)
    gj = M.geometric_jacobian(jnp.asarray(theta), pre)
    assert all(np.isfinite(np.asarray(v)).all() for v in gj)
    assert np.isfinite(np.asarray(M.spectrum(jnp.asarray(theta), pre))).all()
