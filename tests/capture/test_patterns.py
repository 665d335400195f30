"""Window, frequency set, realisable phase patterns and their combination (Sec. 4.3, 8)."""

import numpy as np
import pytest

from paper_repro.capture import patterns as PT


def test_capture_set_is_the_papers():
    w = PT.capture_frequencies()
    assert w.shape == (33, 2)
    assert tuple(w[0]) == (0, 0)
    for f in (1, 2, 3, 4, 6, 10, 20, 40):
        for v in ((f, 0), (0, f), (f, f), (f, -f)):
            assert v in {tuple(r) for r in w}
    assert PT.held_out_frequencies().shape == (8, 2)
    assert not ({tuple(r) for r in PT.held_out_frequencies()} & {tuple(r) for r in w})


def test_photo_count_is_131():
    plan = PT.capture_plan()
    assert len(plan) == 131
    assert len(PT.capture_plan(calibration=False)) == 130
    assert sum(p.kind == "phase" for p in plan) == 128
    assert len({p.name for p in plan}) == 131
    assert [p.index for p in plan] == list(range(131))


def test_window_peak_and_shape():
    a = 16 / 9
    assert PT.window(np.zeros(2), a) == 1.0
    assert PT.window(np.array([1.0, 0.0]), a) == pytest.approx(np.exp(-0.5))
    assert PT.window(np.array([0.0, 1.0 / a]), a) == pytest.approx(np.exp(-0.5))
    # at the screen's edge the window is down to exp(-pi^2/2) = 0.7%
    assert PT.window(np.array([np.pi, 0.0]), a) == pytest.approx(np.exp(-np.pi**2 / 2))


def test_four_phases_recover_the_complex_measurement_and_cancel_ambient(rng):
    """Z_j = (Z1 - Z3) - i (Z0 - Z2) equals the integral against g_j = w e^{-i w.x}."""
    a = 16 / 9
    x = PT.screen_pixel_centres(640, 360, a)  # integrate over the physical screen
    dA = (2 * np.pi / 640) * (2 * np.pi / a / 360)
    # an arbitrary non-negative reflectance over the screen: a tilted bump plus a floor
    f = 0.2 + np.exp(-0.5 * np.sum((x - [0.4, -0.2]) ** 2, -1) / 0.3**2) * (1 + 0.3 * x[..., 0])
    ambient = 0.37
    freqs = np.array([[0, 0], [3, 0], [-2, 6], [20, 20]])
    plan = PT.capture_plan(freqs, calibration=False)
    photos = []
    for ph in plan:
        pattern = PT.pattern_image(ph, 640, 360)
        photos.append(np.sum(f * pattern) * dA + ambient)
    Z = PT.photos_to_spectrum(np.array(photos), plan, freqs)
    for j, w in enumerate(freqs):
        ref = np.sum(f * PT.complex_pattern(x, w, a)) * dA
        assert Z[j] == pytest.approx(ref, rel=1e-12, abs=1e-14)


def test_pattern_images_are_displayable():
    for ph in PT.capture_plan()[::7]:
        img = PT.pattern_image(ph, 160, 90)
        assert img.shape == (90, 160)
        assert img.min() >= 0.0 and img.max() <= 1.0


def test_missing_photos_and_bad_frequencies_raise():
    freqs = PT.capture_frequencies()
    plan = [p for p in PT.capture_plan(freqs) if p.name != "w+040+000_k2"]
    plan = [PT.Photo(i, p.kind, p.omega, p.k) for i, p in enumerate(plan)]
    with pytest.raises(ValueError, match=r"missing for frequencies \[\(40, 0\)\]"):
        PT.photos_to_spectrum(np.zeros((len(plan), 2, 2)), plan, freqs)
    with pytest.raises(ValueError, match="got 3 photos"):
        PT.photos_to_spectrum(np.zeros((3, 2, 2)), plan, freqs)
    with pytest.raises(ValueError, match="NaN"):
        PT.photos_to_spectrum(np.full((len(plan), 2), np.nan), plan, freqs)
    with pytest.raises(ValueError, match="shape"):
        PT.check_frequencies(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="duplicates"):
        PT.check_frequencies([[1, 0], [1, 0]])
    with pytest.raises(ValueError, match="phase index"):
        PT.phase_pattern(np.zeros(2), (1, 0), 4, 16 / 9)
