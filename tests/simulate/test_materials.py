"""The simulator's materials outside the analytic model's family (paper_repro.simulate): Fresnel
modes against their closed forms, the GGX lobe (Walter et al. 2007), the flat screen, the material
samples, and the original family unchanged."""

import dataclasses

import numpy as np
import pytest

from paper_repro.capture.setup import SampleGrid, desktop
from paper_repro.simulate import brdf, capture, display, render, samples
from paper_repro.simulate.camera import Camera

COS = np.linspace(0.0, 1.0, 101)
PHOTOS = render.PhotoSet(((40, 0), (0, 3)), (render.Extra("window"), render.Extra("black"), render.Extra("white")))
"""A few photos for the rendering tests: two phase sets (one at the highest captured frequency),
the window and black photos, and full white."""


@pytest.fixture(scope="module")
def weights():
    return render.weights_for(PHOTOS, display.desktop_display())


def _snell_fresnel(cos_i, n_complex):
    """Unpolarised Fresnel reflectance from Snell's law in complex arithmetic (Born and Wolf):
    r_s = (c_i - n c_t)/(c_i + n c_t), r_p = (n c_i - c_t)/(n c_i + c_t), F = (|r_s|^2 + |r_p|^2)/2."""
    c_i = np.asarray(cos_i, complex)
    n = np.asarray(n_complex, complex)
    c_t = np.sqrt(1 - (1 - c_i**2) / n**2)
    rs = (c_i - n * c_t) / (c_i + n * c_t)
    rp = (n * c_i - c_t) / (n * c_i + c_t)
    return 0.5 * (np.abs(rs) ** 2 + np.abs(rp) ** 2)


# --- Fresnel --------------------------------------------------------------------------------


def test_default_is_schlick_with_f0_0_06_unchanged():
    f = brdf.Fresnel()
    assert f.kind == "schlick" and f.f0 == 0.06 == brdf.F0
    assert brdf.Material() == brdf.DEFAULT and brdf.DEFAULT.fresnel == f and brdf.DEFAULT.distribution == "beckmann"
    np.testing.assert_allclose(np.asarray(f.reflectance(COS)), 0.06 + 0.94 * (1 - COS) ** 5, rtol=1e-6)
    np.testing.assert_array_equal(np.asarray(f.reflectance(COS)), np.asarray(brdf.schlick(COS)))
    np.testing.assert_allclose(np.asarray(f.factor(COS)), np.asarray(brdf.schlick(COS)) / 0.06, rtol=1e-6)
    assert samples.make("mix", 8).material == brdf.DEFAULT and samples.make("mix", 8).emission == "lcd"


def test_fresnel_off_is_one():
    f = brdf.Fresnel.none()
    np.testing.assert_array_equal(np.asarray(f.reflectance(COS)), np.ones_like(COS))
    np.testing.assert_array_equal(f.normal_incidence(), np.ones(3))


@pytest.mark.parametrize("ior", [1.33, 1.5, 2.4])
def test_exact_dielectric_fresnel(ior):
    f = brdf.Fresnel.dielectric(ior)
    assert float(f.reflectance(1.0)) == pytest.approx(((ior - 1) / (ior + 1)) ** 2, rel=1e-6)
    assert float(f.reflectance(0.0)) == pytest.approx(1.0, abs=1e-6)
    np.testing.assert_allclose(np.asarray(f.reflectance(COS)), _snell_fresnel(COS, ior), rtol=2e-5, atol=1e-7)
    # Brewster's angle: r_p = 0, F = r_s^2 / 2 with cos theta_t = sin theta_B
    c_b = np.cos(np.arctan(ior))
    s_b = np.sin(np.arctan(ior))
    assert float(f.reflectance(c_b)) == pytest.approx(0.5 * ((c_b - ior * s_b) / (c_b + ior * s_b)) ** 2, rel=1e-5)
    assert not f.coloured and float(f.factor(1.0)) == pytest.approx(1.0)
    assert brdf.Fresnel.dielectric(1.5).normal_incidence() == pytest.approx([0.04] * 3)


@pytest.mark.parametrize("metal", ["COPPER", "GOLD"])
def test_conductor_fresnel(metal):
    eta, k = (np.array(v) for v in getattr(brdf, metal))
    f = brdf.Fresnel.conductor(eta, k)
    assert f.coloured
    f1 = ((eta - 1) ** 2 + k**2) / ((eta + 1) ** 2 + k**2)
    np.testing.assert_allclose(np.asarray(f.reflectance(1.0)), f1, rtol=1e-6)
    np.testing.assert_allclose(f.normal_incidence(), f1, rtol=1e-12)
    np.testing.assert_allclose(np.asarray(f.reflectance(0.0)), 1.0, atol=1e-6)
    np.testing.assert_allclose(np.asarray(f.factor(1.0)), 1.0, rtol=1e-6)
    R = np.asarray(f.reflectance(COS))  # (101, 3)
    for c in range(3):
        np.testing.assert_allclose(R[:, c], _snell_fresnel(COS, eta[c] + 1j * k[c]), rtol=2e-5, atol=1e-7)
    if metal == "COPPER":  # red > green > blue: copper's colour
        assert f1[0] > 0.9 and f1[0] > f1[1] > f1[2] > 0.45


def test_conductor_without_extinction_is_the_dielectric():
    np.testing.assert_allclose(np.asarray(brdf.fresnel_conductor(COS, 1.5, 0.0)), np.asarray(brdf.fresnel_dielectric(COS, 1.5)), rtol=1e-5, atol=1e-7)


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="Fresnel mode"):
        brdf.Fresnel("mirror")
    with pytest.raises(ValueError, match="distribution"):
        brdf.Material("phong")
    with pytest.raises(ValueError, match="lobe_weights"):
        brdf.Material(lobe_weights=(0.5, 0.6))
    with pytest.raises(ValueError, match="emission profile"):
        display.Display(profile="oled")


# --- GGX --------------------------------------------------------------------------------------


@pytest.mark.parametrize("alpha_u, alpha_v", [(0.05, 0.05), (0.3, 0.3), (0.1, 0.4)])
def test_ggx_is_normalised_over_projected_solid_angle(alpha_u, alpha_v):
    """int D(h) (n.h) dw_h = 1, by quadrature in theta (tan-spaced, the tails are |y|^-4) and phi."""
    a = max(alpha_u, alpha_v)
    y = np.concatenate([np.linspace(0, 50 * a, 8001)[:-1], np.geomspace(50 * a, 1e5, 1001)])
    t = np.arctan(y)
    phi = (np.arange(64) + 0.5) / 64 * 2 * np.pi
    T, P = np.meshgrid(t, phi, indexing="ij")
    h = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1)
    D = np.asarray(brdf.ggx(h, alpha_u, alpha_v), np.float64)
    inner = np.mean(D * np.cos(T) * np.sin(T), axis=1) * 2 * np.pi  # over phi
    assert np.trapezoid(inner, t) == pytest.approx(1.0, rel=2e-3)
    # the half-vector-plane density of App. C's convention: 1 / (pi a^2 (1 + |y|^2/a^2)^2)
    if alpha_u == alpha_v:
        hp = np.stack([np.sin(t), 0 * t, np.cos(t)], -1)[:4000]
        np.testing.assert_allclose(np.asarray(brdf.ggx(hp, alpha_u, alpha_u)) * np.cos(t[:4000]) ** 4,
                                   1 / (np.pi * alpha_u**2 * (1 + y[:4000] ** 2 / alpha_u**2) ** 2), rtol=1e-4)


def test_ggx_smith_g1_closed_form():
    """G1 = 2 / (1 + sqrt(1 + alpha^2 tan^2)): at alpha 0.5, 60 degrees 2 / (1 + sqrt(1.75)); the
    same as 1 / (1 + Lambda), Lambda = (-1 + sqrt(1 + 1/a^2)) / 2, a = 1 / (alpha tan) (Heitz 2014)."""
    assert float(brdf.smith_g1_ggx(np.cos(np.pi / 3), 0.5)) == pytest.approx(2 / (1 + np.sqrt(1.75)), rel=1e-6)
    assert float(brdf.smith_g1_ggx(1.0, 0.3)) == pytest.approx(1.0)
    th = np.linspace(0.05, 1.5, 30)
    for alpha in (0.05, 0.2, 0.8):
        a = 1 / (alpha * np.tan(th))
        lam = (-1 + np.sqrt(1 + 1 / a**2)) / 2
        np.testing.assert_allclose(np.asarray(brdf.smith_g1_ggx(np.cos(th), alpha)), 1 / (1 + lam), rtol=1e-5)


def test_ggx_lobe_alpha_is_sqrt2_sigma_and_matches_beckmann_at_its_peak():
    """At normal incidence and view (F = 1, G = 1) the lobe is D(n) / 4 = 1 / (4 pi alpha^2) with
    alpha = sqrt(2) sigma: the same peak as the Beckmann lobe of the same sigma."""
    n = np.array([[0.0, 0.0, 1.0]])
    frame = np.asarray(brdf.tangent_frame(n))
    sigma = 0.1
    ggx = float(brdf.specular_lobe(n, n, frame, sigma, material=brdf.Material("ggx", brdf.Fresnel.none()))[0])
    beck = float(brdf.specular_lobe(n, n, frame, sigma, material=brdf.Material("beckmann", brdf.Fresnel.none()))[0])
    assert ggx == pytest.approx(1 / (4 * np.pi * 2 * sigma**2), rel=1e-5)
    assert beck == pytest.approx(ggx, rel=1e-5)
    # a coloured Fresnel gives one lobe value per channel, F / F(1) = 1 here
    cu = brdf.specular_lobe(n, n, frame, sigma, material=brdf.Material("ggx", brdf.Fresnel.conductor(*brdf.COPPER)))
    assert cu.shape == (1, 3) and np.asarray(cu) == pytest.approx(ggx, rel=1e-5)


def test_ggx_quadrature_matches_brute_force(weights):
    """The renderer's split of narrow GGX lobes (core on the local grid, tails on the global one)
    against the same integrand summed over the LCD's pixel centres (the panel's own image, 8-bit
    levels shown by binary frames), under a window and 40 cycles per screen width: within 1e-3
    of the lobe's white response (measured 1.4e-4 at sigma 0.008 to 0.2, conductor Fresnel
    included, with half-pixel spacing)."""
    import jax
    import jax.numpy as jnp

    st, disp, photos = desktop(), display.desktop_display(), PHOTOS
    mat = samples.make("copper", 8).material  # GGX, copper's coloured Fresnel
    sig = np.array([0.012, 0.024])  # screen stds 0.11 and 0.22: both on their own grids, tails on the global one
    P = len(sig)
    n = np.array([[0.02, -0.01, 1.0], [-0.01, 0.03, 1.0]])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    surf = render.Surface(np.zeros((P, 3)), np.ones((P, 3)), sig, np.full(P, 1.3), n, np.ones(P), np.zeros(P), np.full((P, 8), -np.pi / 2))
    pts = np.array([[0.1, -0.2, 0.0], [-0.25, 0.1, 0.0]])
    got = render.render(surf, pts, st, disp, photos, weights=weights, chunk=2, material=mat)
    xs, ys = disp.pixel_centres()
    area = (2 * np.pi / disp.width_px) * (2 * np.pi / disp.aspect / disp.height_px)  # one LCD pixel
    frame = render.Frame(*(jnp.asarray(v, jnp.float32) for v in (st.T, st.t, st.screen_normal, st.E)))
    S = render.Surface(*(jnp.asarray(np.asarray(v, np.float32)) for v in surf))

    @jax.jit
    def block(X):
        _, spec = render._integrand(jnp.broadcast_to(X, (P,) + X.shape), S, jnp.asarray(pts, jnp.float32), frame,
                                    disp, jnp.ones((P, 2)), False, True, False, material=mat)
        return jnp.einsum("pnc,nj->pjc", spec, render._shown(render._levels(X, photos, disp.aspect), disp))

    brute = np.zeros((P, photos.n_photos, 3))
    for r0 in range(0, len(ys), 135):
        X = np.stack(np.meshgrid(xs, ys[r0 : r0 + 135]), -1).reshape(-1, 2).astype(np.float32)
        brute += np.asarray(block(jnp.asarray(X)), np.float64) * area
    white = brute[:, -1:, :]
    assert np.max(np.abs(got - brute) / white) < 1e-3


# --- the flat screen ----------------------------------------------------------------------------


def test_flat_emission_is_constant():
    lcd = display.desktop_display()
    flat = display.with_profile(lcd, "flat")
    u = np.linspace(-3, 3, 41)
    U, V = np.meshgrid(u, u)
    np.testing.assert_array_equal(np.asarray(flat.emission(U, V)), np.full(U.shape, flat.c))
    assert float(np.ptp(np.asarray(lcd.emission(U, V)))) > 0.5  # the LCD's profile is not flat
    assert display.with_profile(lcd, "lcd") is lcd and flat.profile == "flat" and lcd.profile == "lcd"
    lap = display.with_profile(display.laptop_display(), "flat")
    assert float(lap.emission(0.0, 2.0)) == float(lap.emission(-1.0, -2.0)) == lap.c


def test_flat_screen_lights_a_lambertian_point_as_its_form_factor():
    """Under full white from a flat (Lambertian) panel, a Lambertian point of albedo 1 reflects
    c / pi times the integral of cos(theta_i) d/D^3 over the screen: the sum over its pixels."""
    st, flat = desktop(), display.with_profile(display.desktop_display(), "flat")
    photos = render.PhotoSet((), (render.Extra("white"),))
    p = np.array([0.2, -0.1, 0.0])
    surf = render.Surface(np.ones((1, 3)), np.zeros((1, 3)), np.full(1, 0.3), np.full(1, 1.5), np.array([[0.0, 0.0, 1.0]]),
                          np.ones(1), np.zeros(1), np.full((1, 8), -np.pi / 2))
    got = render.render(surf, p[None], st, flat, photos)[0, 0]
    xs, ys = flat.pixel_centres()
    X = np.stack(np.meshgrid(xs, ys), -1) @ st.T.T + st.t - p  # world vectors to every pixel centre
    D = np.linalg.norm(X, axis=-1)
    d = (p - st.t) @ st.screen_normal
    area = (2 * np.pi / flat.width_px) * (2 * np.pi / flat.aspect / flat.height_px)
    expect = flat.c / np.pi * np.sum(np.maximum(X[..., 2] / D, 0) * d / D**3) * area
    np.testing.assert_allclose(got, expect, rtol=1e-3)
    lcd = render.render(surf, p[None], st, display.desktop_display(), photos)[0, 0]
    assert np.all(lcd < got)  # the LCD's profile falls off from its normal; the flat panel's does not


# --- the samples ---------------------------------------------------------------------------------


def test_material_samples_truth():
    for name in samples.MATERIALS:
        assert name in samples.GENERATORS
    sat, pla, cu, lay = (samples.make(n, 32) for n in samples.MATERIALS)
    alpha = lambda s: np.sqrt(2) * s.sigma
    # satin: weak, wide GGX lobe (Schlick), coloured diffuse
    assert sat.material.distribution == "ggx" and sat.material.fresnel.kind == "schlick"
    assert 0.03 <= sat.a_s.min() and sat.a_s.max() <= 0.08 and alpha(sat).min() >= 0.2
    assert np.ptp(sat.a_d.reshape(-1, 3), 0).max() > 0.1 and np.ptp(sat.a_s) > 0.01
    # plastic: dielectric IOR 1.5, a_s = F(1) = 0.04, GGX alpha 0.05-0.15
    assert pla.material.fresnel == brdf.Fresnel.dielectric(1.5)
    np.testing.assert_allclose(pla.a_s, 0.04)
    assert alpha(pla).min() == pytest.approx(0.05, abs=1e-6) and 0.13 < alpha(pla).max() <= 0.15 + 1e-9
    # copper: conductor Fresnel, no diffuse, a_s = F(1) per channel times tarnish in [0.8, 1]
    assert cu.material.fresnel.kind == "conductor" and cu.material.fresnel.coloured
    assert np.all(cu.a_d == 0)
    ratio = cu.a_s / cu.material.fresnel.normal_incidence()
    assert np.allclose(ratio, ratio[..., :1]) and 0.8 - 1e-9 <= ratio.min() and ratio.max() <= 1 + 1e-9
    assert 0.02 - 1e-9 <= alpha(cu).min() and alpha(cu).max() <= 0.06 + 1e-9
    # layered: unequal weights; the truth's (sigma, gamma) are the two lobes' widths
    assert lay.material.lobe_weights == (0.3, 0.7)
    s1, s2 = (np.sqrt(2) * np.asarray(s) for s in brdf.kurtosis_sigmas(lay.sigma, lay.gamma))
    assert 0.03 - 1e-6 <= s1.min() and s1.max() <= 0.05 + 1e-6 and 0.25 - 1e-6 <= s2.min() and s2.max() <= 0.35 + 1e-6
    for s in (sat, pla, cu, lay):  # mild normal variation
        n = brdf.normals_from_height(s.height, samples.SAMPLE_SIZE / 32)
        tilt = np.degrees(np.arccos(n[..., 2]))
        assert 0.05 < tilt.max() < 20


@pytest.mark.parametrize("name", ["satin", "plastic", "layered"])
def test_material_samples_render(name, weights):
    """Material samples under a few photos: finite, non-negative, lit (real quadrature, 8 x 8
    pixels; copper's material is rendered by the brute-force comparison above)."""
    s = samples.make(name, 8)
    surf, _ = capture.surface_of(s)
    pts = SampleGrid(samples.SAMPLE_SIZE, 8).points().reshape(-1, 3)
    out = render.render(surf, pts, desktop(), display.desktop_display(), PHOTOS, weights=weights, chunk=64, material=s.material)
    assert out.shape == (64, PHOTOS.n_photos, 3) and np.all(np.isfinite(out)) and np.all(out >= 0)
    assert np.all(out[:, 8] > out[:, 9])  # the window photo lights every pixel


def test_simulate_passes_the_material_and_records_it(monkeypatch):
    """capture.simulate hands each sample's material to its photos (the calibration scene keeps
    the default), the flat screen where a sample asks for it, and stores the truth."""
    seen = []

    def fake_render(surf, points, setup, disp, photos, quad=None, weights=None, camera=None, chunk=256, progress=None, material=brdf.DEFAULT):
        seen.append((photos.n_photos, material, disp.profile))
        return np.full((len(points), photos.n_photos, 3), 0.01, np.float32)

    monkeypatch.setattr(render, "render", fake_render)
    monkeypatch.setattr(render, "weights_for", lambda *a, **k: None)
    flat_copper = lambda n, seed=0: dataclasses.replace(samples.copper(n, seed), emission="flat")
    monkeypatch.setitem(samples.GENERATORS, "copper", flat_copper)
    ds = capture.simulate("copper", 8, progress=False, held_out=False)
    for v in ("a_d", "a_s", "sigma", "gamma", "normal", "height", "relight", "spectrum"):
        assert v in ds and np.all(np.isfinite(ds[v].values))
    np.testing.assert_allclose(ds.a_s.values, samples.copper(8).a_s, rtol=1e-6)
    assert ds.attrs["material"]["fresnel"]["kind"] == "conductor" and ds.attrs["material"]["distribution"] == "ggx"
    assert ds.attrs["display"]["profile"] == "flat"
    calib = [m for n, m, _ in seen if n == 1]
    assert calib == [brdf.DEFAULT] and all(m == samples.copper(8).material for n, m, _ in seen if n != 1)
    assert {p for _, _, p in seen} == {"flat"}


def test_original_family_unchanged(weights):
    """MIX renders as before the material modes existed: values computed with the unchanged
    simulator (sums over the 64 pixels and the 11 photos per channel, and three pixels' first
    photo), its tape's narrow lobes on local grids and the rest on the global one."""
    s = samples.make("mix", 8)
    assert s.material == brdf.DEFAULT
    surf, _ = capture.surface_of(s)
    pts = SampleGrid(samples.SAMPLE_SIZE, 8).points().reshape(-1, 3)
    out = render.render(surf, pts, desktop(), display.desktop_display(), PHOTOS, weights=weights, chunk=64)
    np.testing.assert_allclose(out.astype(np.float64).sum((0, 1)), [45.35839588698582, 46.89496025837434, 44.089869042654755], rtol=1e-5)
    np.testing.assert_allclose(out[[9, 27, 50], 0, 1], [0.008245587348937988, 0.42732080817222595, 0.0073966383934021], rtol=1e-5)
    attrs = capture.capture_attrs("mix", s, 8, 0, desktop(), display.desktop_display(), Camera(), render.Quadrature(), PHOTOS, {})
    assert "material" not in attrs and attrs["display"]["profile"] == "lcd"
