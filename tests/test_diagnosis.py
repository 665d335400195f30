"""paper_repro.diagnosis: the quadratures of the exact terms (App. B, App. C) against the model,
the defect correction at the truth, and the diagnosis with nothing removed against the per-pixel
stage that evaluate.from_truth runs."""

import jax.numpy as jnp
import numpy as np
import pytest

from paper_repro import diagnosis as dg, fit, model
from paper_repro.capture import readers
from paper_repro.capture import patterns
from paper_repro.model.emission import MonitorEmission
from paper_repro.capture.setup import desktop

EMISSION = MonitorEmission(0.66, 0.8, 0.65, 0.1)
POINTS = np.array([[0.0, 0.0, 0.0], [0.5, -0.4, 0.0], [-0.55, 0.5, 0.0]])
SMALL = dg.DiagnosisSettings(quad_block=4)


def _theta(sigma):
    return model.pack(np.full((3, 3), 0.5), np.full((3, 3), 0.3), np.asarray(sigma, float), np.full(3, 1.5),
                      np.array([[0.0, 0.0], [0.1, -0.05], [-0.05, 0.1]]))


def test_appendix_b_quadrature_is_the_model_K_and_the_exact_K_is_within_appendix_b_accuracy():
    """The grid quadrature of App. B's three Gaussians is the model's K to 1e-8 of the DC; the
    exact 1/D^4 departs from it by App. B's accuracy (measured 0.06-0.1 % of the DC here)."""
    om = patterns.capture_frequencies()
    K = np.asarray(model.precompute(desktop(), POINTS, EMISSION, om).pixels.K)
    dc = np.abs(K[:, 2, 0])[:, None, None]
    Kb = dg.exact_diffuse_spectra(desktop(), POINTS, EMISSION, om, SMALL, appendix_b=True)
    Ke = dg.exact_diffuse_spectra(desktop(), POINTS, EMISSION, om, SMALL)
    assert np.abs(Kb - K).max() / dc.min() < 1e-8
    err = (np.abs(Ke - K) / dc).max(axis=(1, 2))
    assert np.all(err < 3e-3) and np.all(err > 1e-5)


def test_lobe_quadratures_against_the_model():
    """The linearised lobe's quadrature is the model's App. C spectrum (``lobe="app_c"``) (to 1e-7 of the DC); the exact pull-back
    equals it for a near-mirror lobe (sigma 0.004) and departs from it by a few percent for a
    wide one (sigma 0.28, measured 2.8 % of the DC at the centre)."""
    om = patterns.capture_frequencies()
    for sigma, lo, hi in ((0.004, 0.0, 2e-3), (0.28, 3e-3, 0.1)):
        th = _theta(np.full(3, sigma))
        pre = model.precompute(desktop(), POINTS, EMISSION, om, lobe="app_c")
        S = np.asarray(model.specular_spectrum(jnp.asarray(th[:, 6:]), pre.pixels, pre.frame))
        lin = dg.exact_lobe_spectra(th, desktop(), POINTS, EMISSION, om, "linearised", SMALL)
        assert np.all(np.abs(lin - S).max(-1) / np.abs(S[:, 0]) < 1e-7)
        ex = dg.exact_lobe_spectra(th, desktop(), POINTS, EMISSION, om, "exact", SMALL)
        err = np.abs(ex - S).max(-1) / np.abs(S[:, 0])
        assert err[0] < hi and err[0] >= lo, err


@pytest.fixture(scope="module")
def tiny():
    """Measurements of a 4 x 4 ECO-like patch (wide lobe, tilted normals) made by the model plus
    a perturbation (so that the fit from the truth moves), and the truth theta (16, 10)."""
    from paper_repro.capture.setup import SampleGrid

    rng = np.random.default_rng(5)
    points = SampleGrid(1.2, 4).points()
    P = 16
    th = model.pack(rng.uniform(0.4, 0.7, (P, 3)), rng.uniform(0.2, 0.4, (P, 3)), rng.uniform(0.2, 0.3, P), np.full(P, 1.5),
                    rng.uniform(-0.05, 0.05, (P, 2)))
    om = patterns.capture_frequencies()
    pre = model.precompute(desktop(), points.reshape(-1, 3), EMISSION, om, dtype=jnp.float32)
    Z = np.asarray(model.spectrum(jnp.asarray(th, jnp.float32), pre))
    Z = Z * (1 + 0.02 * np.cos(np.arange(len(om)))[None, :, None]) + 1e-3 * rng.standard_normal(Z.shape)
    m = readers.Measurements(Z.reshape(4, 4, len(om), 3).astype(np.complex64), np.ones((4, 4, len(om), 3), bool), points, om, desktop())
    return m, th


def test_defect_corrected_model_at_the_truth_is_the_exact_spectrum(tiny):
    """model(theta*) + a_s* delta S is a_d* D + a_s* S_exact at every pixel."""
    m, th = tiny
    dS = dg.specular_defect(th, m, EMISSION, "exact", SMALL)
    corrected = dg.model_spectrum(th, m, EMISSION) + dS[:, :, None] * th[:, None, model.A_S]
    pre = dg.precomputed(m, EMISSION)
    n = np.asarray(model.unpack(jnp.asarray(th))[4])
    D = np.einsum("pc,pcf->pf", n, np.asarray(pre.pixels.K))
    S = dg.exact_lobe_spectra(th, m.setup, m.points.reshape(-1, 3), EMISSION, m.frequencies, "exact", SMALL)
    exact = D[:, :, None] * th[:, None, model.A_D] + S[:, :, None] * th[:, None, model.A_S]
    assert np.abs(corrected - exact).max() < 1e-5 * np.abs(exact[:, 0]).max()
    assert np.abs(dS).max() > 1e-3 * np.abs(S[:, 0]).max()  # a wide lobe: the correction is not nothing


def test_nothing_removed_is_the_from_truth_fit(tiny):
    """With nothing removed the diagnosis's LM from the truth is the per-pixel stage exactly as
    evaluate.from_truth runs it (fit.fit_pixels, no restarts, 20 steps), and it moves."""
    m, th = tiny
    cfg = fit.FitConfig(refit_fraction=None)
    ours, _ = dg.fit_from(m, th, EMISSION, 20, cfg)
    ref = fit.fit_pixels(m, th, 20, EMISSION, cfg)
    np.testing.assert_array_equal(ours, ref)
    assert np.abs(ours - th).max() > 1e-3
