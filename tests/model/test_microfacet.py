"""paper_repro.model.microfacet: Smith's G1, the microfacet lobe on the screen against the simulator's
lobe, and the corrected product's spectrum against the simulator's lobe by quadrature."""

import jax.numpy as jnp
import numpy as np
import pytest
from scipy.special import erf

from paper_repro import diagnosis as dg, model
from paper_repro.capture import patterns
from paper_repro.model import fresnel, gaussians as G, microfacet
from paper_repro.model.emission import MonitorEmission
from paper_repro.capture.setup import desktop
from paper_repro.simulate import brdf

EMISSION = MonitorEmission(0.66, 0.8, 0.65, 0.1)


def test_smith_g1_is_walter_rational_fit_of_the_exact_beckmann_masking():
    """Walter et al. 2007's rational G1 against the exact 1 / (1 + Lambda(a)) (their Eq. 25-27),
    within 0.5 % over cos 0.05-1 and roughness 0.01-0.7."""
    cos = np.linspace(0.05, 0.999, 60)[:, None]
    m = np.array([0.01, 0.1, 0.3, 0.7])[None, :]
    a = cos / (m * np.sqrt(1 - cos**2))
    exact = 1 / (1 + (erf(a) - 1) / 2 + np.exp(-(a**2)) / (2 * a * np.sqrt(np.pi)))
    approx = np.asarray(microfacet.smith_g1(cos, m))
    assert np.max(np.abs(approx - exact)) < 5e-3
    assert np.all(approx <= 1.0 + 1e-3) and np.all(approx > 0)  # the fit overshoots 1 by 1e-4 near a = 1.6


def test_log_lobe_is_the_simulators_beckmann_lobe_per_unit_screen_area():
    """exp(log_lobe) = the simulator's D G F / (4 cos_o) (its own implementation) times d / D^3 (screen
    area to solid angle), over Schlick's factor at the mirror configuration: equal to 1e-10."""
    st = desktop()
    p = np.array([0.3, -0.2, 0.0])
    n = np.array([0.1, -0.05, 1.0]) / np.linalg.norm([0.1, -0.05, 1.0])
    wo = st.view_direction(p[None])[0]
    x = np.random.default_rng(1).uniform(-2, 2, (50, 2))
    X = x @ st.T.T + st.t
    D = np.linalg.norm(X - p, axis=-1)
    wi = (X - p) / D[:, None]
    d = np.dot(p - st.t, st.screen_normal)
    for s_l in (0.05, 0.25):
        ours = np.exp(np.asarray(microfacet.log_lobe(jnp.asarray(x), p, n, wo, s_l, jnp.asarray(st.T), jnp.asarray(st.t), jnp.asarray(st.screen_normal))))
        lobe = np.asarray(brdf.specular_lobe(jnp.asarray(wi), jnp.broadcast_to(jnp.asarray(wo), wi.shape), brdf.tangent_frame(jnp.asarray(n)), s_l))
        ref = lobe * d / D**3 / (float(fresnel.schlick(np.dot(n, wo))) / fresnel.F0)
        np.testing.assert_allclose(ours, ref, rtol=1e-10, atol=1e-12 * ref.max())


def _spectra(sigma, lobe):
    pts = np.array([[0.0, 0.0, 0.0], [0.5, -0.4, 0.0], [-0.55, 0.5, 0.0], [0.2, 0.6, 0.0]])
    th = model.pack(np.full((4, 3), 0.5), np.full((4, 3), 0.3), np.full(4, sigma), np.full(4, 1.5),
                    np.array([[0.0, 0.0], [0.1, -0.05], [-0.05, 0.1], [0.03, 0.08]]))
    om = patterns.capture_frequencies()
    pre = model.precompute(desktop(), pts, EMISSION, om, lobe=lobe)
    S = np.asarray(model.specular_spectrum(jnp.asarray(th[:, 6:]), pre.pixels, pre.frame))
    return S, dg.exact_lobe_spectra(th, desktop(), pts, EMISSION, om, "brdf", dg.DiagnosisSettings(quad_block=4))


@pytest.mark.parametrize("sigma", [0.15, 0.28])
def test_corrected_lobe_is_closer_to_the_simulators_lobe_than_appendix_c(sigma):
    """The spectra of the "microfacet" model against the simulator's Beckmann lobe by quadrature:
    for wide lobes (sigma 0.15, 0.28) at least 1.5 times closer than App. C's (relative error over
    all frequencies; measured on ECO's lobed pixels: median 1.35 % -> 0.68 %)."""
    S_app, ex = _spectra(sigma, "app_c")
    S_mf, _ = _spectra(sigma, "microfacet")
    rel = lambda S: np.linalg.norm(S - ex, axis=-1) / np.linalg.norm(ex, axis=-1)
    assert np.median(rel(S_mf)) * 1.5 < np.median(rel(S_app)), (rel(S_mf), rel(S_app))
    assert np.all(rel(S_mf) < 0.02)


def test_narrow_lobes_stay_as_close_and_strength_zero_is_appendix_c():
    """A mirror-like lobe (sigma 0.004): the "microfacet" model is as close to the simulator's lobe as
    App. C's (measured relative errors 0.01-0.04 % for both); lobe="app_c" leaves App. C's product
    untouched, bit for bit."""
    S_app, ex = _spectra(0.004, "app_c")
    S_mf, _ = _spectra(0.004, "microfacet")
    rel = lambda S: np.linalg.norm(S - ex, axis=-1) / np.linalg.norm(ex, axis=-1)
    assert np.all(rel(S_mf) < rel(S_app) + 2e-4), (rel(S_mf), rel(S_app))
    g = G.Gaussian(jnp.array([[2.0, 3.0]]), jnp.zeros((1, 2, 2)), jnp.tile(jnp.eye(2), (1, 2, 1, 1)))
    p, n = jnp.zeros((1, 1, 3)), jnp.array([[[0.0, 0.0, 1.0]]])
    same = microfacet.corrected_product(jnp.log(g.c), g.m, g.S, g, p, n, n, jnp.full((1, 2), 0.1), jnp.asarray(desktop().T),
                                        jnp.asarray(desktop().t), jnp.asarray(desktop().screen_normal), 0.0)
    for a, b in zip(same, (jnp.log(g.c), g.m, g.S)):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    with pytest.raises(ValueError, match="specular lobe"):
        model.precompute(desktop(), np.zeros((1, 3)), lobe="phong")


def test_smith_g1_ggx_is_the_simulators():
    """The model's GGX masking against the simulator's own implementation (Walter et al. 2007, Eq. 34)."""
    cos = np.linspace(0.05, 1.0, 40)[:, None]
    a = np.array([0.02, 0.2, 0.6])[None, :]
    np.testing.assert_allclose(np.asarray(microfacet.smith_g1_ggx(cos, a)), np.asarray(brdf.smith_g1_ggx(cos, a)), rtol=1e-6)


@pytest.mark.parametrize("sigma", [0.05, 0.28])
def test_ggx_lobe_spectra_are_the_simulators_ggx_lobe(sigma):
    """The "ggx" model's specular spectra against the simulator's GGX lobe (Schlick's Fresnel) by
    quadrature: within 1.5 % on every pixel (measured 0.5-0.9 %), where the Beckmann "microfacet"
    model is 16-37 % off the same lobe."""
    pts = np.array([[0.0, 0.0, 0.0], [0.5, -0.4, 0.0], [-0.55, 0.5, 0.0], [0.2, 0.6, 0.0]])
    th = model.pack(np.full((4, 3), 0.5), np.full((4, 3), 0.3), np.full(4, sigma), np.full(4, 1.1),
                    np.array([[0.0, 0.0], [0.1, -0.05], [-0.05, 0.1], [0.03, 0.08]]))
    om = patterns.capture_frequencies()
    ex = dg.exact_lobe_spectra(th, desktop(), pts, EMISSION, om, "brdf", dg.DiagnosisSettings(quad_block=4, radius=12, nodes=256),
                               material=brdf.Material(distribution="ggx"))
    rel = {}
    for lobe in ("ggx", "microfacet"):
        pre = model.precompute(desktop(), pts, EMISSION, om, lobe=lobe)
        S = np.asarray(model.specular_spectrum(jnp.asarray(th[:, 6:]), pre.pixels, pre.frame))
        rel[lobe] = np.linalg.norm(S - ex, axis=-1) / np.linalg.norm(ex, axis=-1)
    assert np.all(rel["ggx"] < 0.015), rel
    assert np.all(rel["microfacet"] > 0.15), rel


def _errors_against_the_simulators_law(sigma, law, **models):
    """Relative errors (per pixel) of the "ggx" model's specular spectra, per unit strength seen at
    the capture geometry, against the simulator's GGX lobe with the Fresnel ``law`` by quadrature:
    for each of ``models``, ``model.precompute``'s Fresnel keywords."""
    pts = np.array([[0.0, 0.0, 0.0], [0.5, -0.4, 0.0], [-0.55, 0.5, 0.0], [0.2, 0.6, 0.0]])
    th = model.pack(np.full((4, 3), 0.5), np.full((4, 3), 0.3), np.full(4, sigma), np.full(4, 1.1),
                    np.array([[0.0, 0.0], [0.1, -0.05], [-0.05, 0.1], [0.03, 0.08]]))
    om = patterns.capture_frequencies()
    ex = dg.exact_lobe_spectra(th, desktop(), pts, EMISSION, om, "brdf", dg.DiagnosisSettings(quad_block=4, radius=12, nodes=256),
                               material=brdf.Material("ggx", law))
    n = np.asarray(model.tangent_normal(jnp.asarray(th[:, 8]), jnp.asarray(th[:, 9])))
    cos_o = np.sum(n * desktop().view_direction(pts), -1)
    ex = ex * (np.asarray(fresnel.schlick(cos_o)) / fresnel.F0 / np.asarray(law.factor(cos_o)))[:, None]  # per strength seen
    rel = {}
    for name, kw in models.items():
        pre = model.precompute(desktop(), pts, EMISSION, om, lobe="ggx", **kw)
        S = np.asarray(model.specular_spectrum(jnp.asarray(th[:, 6:]), pre.pixels, pre.frame))
        rel[name] = np.linalg.norm(S - ex, axis=-1) / np.linalg.norm(ex, axis=-1)
    return rel


@pytest.mark.parametrize("sigma", [0.05, 0.2])
def test_a_known_index_draws_the_exact_dielectric_across_the_lobe(sigma):
    """``ior`` (``FitConfig.ior``): against the simulator's GGX lobe with the exact dielectric
    Fresnel of index 1.5 (:func:`_errors_against_the_simulators_law`), within 1.5 % on every pixel
    with the index given (measured 0.5-0.9 %), closer than with Schlick's law at F0 = 0.06 (the
    default; 2-15 % off) on every pixel."""
    rel = _errors_against_the_simulators_law(sigma, brdf.Fresnel.dielectric(1.5), told=dict(ior=1.5), default={})
    assert np.all(rel["told"] < 0.015), rel
    assert np.all(rel["told"] < rel["default"]), rel
    with pytest.raises(ValueError, match="index of refraction"):
        model.precompute(desktop(), np.zeros((1, 3)), EMISSION, ior=0.9)


@pytest.mark.parametrize("sigma", [0.03, 0.1])
def test_a_metal_draws_its_nearly_flat_fresnel_across_the_lobe(sigma):
    """``metal`` (``FitConfig.metal``): against the simulator's GGX lobe with the exact Fresnel of
    a conductor (copper's complex index in green, F(1) = 0.62; :func:`_errors_against_the_simulators_law`),
    within 1.5 % on every pixel with Schlick's law at the grey ``METAL_F0`` across the lobe
    (measured 0.4-1.2 %), closer than with Schlick's at F0 = 0.06 (the default; 0.6-9.1 % off) on
    every pixel."""
    law = brdf.Fresnel.conductor((brdf.COPPER[0][1],) * 3, (brdf.COPPER[1][1],) * 3)
    rel = _errors_against_the_simulators_law(sigma, law, told=dict(metal=True), default={})
    assert np.all(rel["told"] < 0.015), rel
    assert np.all(rel["told"] < rel["default"]), rel
    with pytest.raises(ValueError, match="no real index"):
        model.precompute(desktop(), np.zeros((1, 3)), EMISSION, ior=1.5, metal=True)
