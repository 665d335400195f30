"""Monitor emission and the thresholded binary frames (Sec. 4.2)."""

import numpy as np
import pytest

from paper_repro.model import gaussians as G
from paper_repro.model.emission import MonitorEmission, binary_frames, exposure, gamma_response


def test_emission_gaussian_matches_direct_formula(rng):
    em = MonitorEmission(c_E=0.8, s_x=1.1, s_y=0.7, m_y=0.2)
    x0, d = np.array([0.3, -0.5]), 4.0
    x = rng.normal(scale=3.0, size=(100, 2))
    np.testing.assert_allclose(G.evaluate(em.gaussian(x0, d), x), em.radiance(x, x0, d), rtol=1e-10)
    # the viewer at unit distance in front of the origin sees the prototype N~_E
    assert float(em.radiance(np.array([0.0, 0.2]), np.zeros(2), 1.0)) == pytest.approx(0.8)


def test_emission_rejects_bad_parameters():
    with pytest.raises(ValueError):
        MonitorEmission(s_x=0.0)


def test_binary_frames_linearise_a_gamma_display():
    """Thresholded frames integrate to a response linear in the grey level under gamma 2.2;
    showing the grey levels directly does not."""
    h = np.arange(256) / 255.0
    frames = binary_frames(h, n_frames=255)
    assert frames.dtype == bool and frames.shape == (255, 256)
    thresholded = exposure(frames, gamma_response)
    np.testing.assert_allclose(thresholded, h, atol=1e-12)  # exact for 8-bit levels
    plain = gamma_response(h)
    assert np.max(np.abs(plain - h)) > 0.15  # a gamma-2.2 screen is far from linear
    # with fewer frames the frame average quantises h to 1/n but stays linear on average
    coarse = exposure(binary_frames(h, n_frames=64), gamma_response)
    assert np.max(np.abs(coarse - h)) <= 1 / 64
    slope = np.polyfit(h, coarse, 1)[0]
    assert slope == pytest.approx(1.0, abs=0.01)


def test_binary_frames_reject_bad_input():
    with pytest.raises(ValueError, match="NaN"):
        binary_frames(np.array([0.2, np.nan]))
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        binary_frames(np.array([1.5]))
