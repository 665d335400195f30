"""Screen frame, camera and sample grid (Sec. 4.1, Eq. 2)."""

import math

import numpy as np
import pytest

from paper_repro.capture import setup as S
from paper_repro.model import specular


@pytest.mark.parametrize("preset", [S.desktop, S.laptop])
def test_presets_geometry(preset):
    st = preset()
    np.testing.assert_allclose(st.T.T @ st.T, np.eye(2), atol=1e-12)
    # the screen's front normal points from the screen centre at the sample centre
    np.testing.assert_allclose(st.screen_normal, -st.t / np.linalg.norm(st.t), atol=1e-12)
    # the sample centre sees the screen centre in the mirror direction of the camera (Fig. 1)
    x, D, r, hits = specular.mirror_point(np.zeros(3), np.array([0, 0, 1.0]), st.view_direction(np.zeros(3)), st.T, st.t, st.screen_normal)
    assert bool(hits)
    np.testing.assert_allclose(x, [0, 0], atol=1e-9)
    assert float(D) == pytest.approx(np.linalg.norm(st.t))


def test_desktop_is_24_inch_16_9_at_45_degrees():
    st = S.desktop()
    width_m = 2 * math.pi * st.meters_per_unit
    assert width_m == pytest.approx(24 * 0.0254 * 16 / math.hypot(16, 9), rel=1e-12)
    tilt = math.degrees(math.acos(abs(st.screen_normal[2])))
    assert tilt == pytest.approx(45.0)
    assert st.aspect == pytest.approx(16 / 9)


def test_foot_and_distance():
    st = S.desktop()
    p = np.array([[0.3, -0.2, 0.0], [0.0, 0.0, 0.0]])
    x0, d = st.foot(p)
    X0 = st.to_world(x0)
    # the foot is the closest screen point: p - X(x0) is along the screen normal, of length d
    np.testing.assert_allclose(p - X0, d[:, None] * st.screen_normal, atol=1e-12)
    assert np.all(d > 0)


def test_bad_arguments_raise():
    st = S.desktop()
    with pytest.raises(ValueError, match="behind"):
        st.foot(st.t + 2 * (st.t / np.linalg.norm(st.t)))  # beyond the screen
    with pytest.raises(ValueError, match="shape"):
        st.foot(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="NaN"):
        st.foot(np.array([np.nan, 0, 0]))
    with pytest.raises(ValueError, match="orthonormal"):
        S.Setup(T=np.ones((3, 2)), t=st.t, E=st.E)
    with pytest.raises(ValueError, match="shape"):
        S.Setup(T=np.eye(3), t=st.t, E=st.E)
    with pytest.raises(ValueError, match="above"):
        S.Setup(T=st.T, t=st.t, E=-st.E)
    with pytest.raises(ValueError):
        S.SampleGrid(size=-1.0)


def test_setup_is_immutable():
    st = S.desktop()
    with pytest.raises(ValueError):
        st.T[0, 0] = 2.0
    with pytest.raises(AttributeError):
        st.aspect = 1.0


def test_sample_grid():
    g = S.SampleGrid(size=1.0, resolution=4)
    pts = g.points()
    assert pts.shape == (4, 4, 3)
    np.testing.assert_allclose(pts[0, 0], [-0.375, 0.375, 0.0])
    np.testing.assert_allclose(pts[-1, -1], [0.375, -0.375, 0.0])
    assert g.pixel_pitch == 0.25


def test_a_placement_moves_the_screen_about_the_sample_centre_only():
    """``turned_screen``: the tilt changes the screen's angle from the normal, the azimuth turns it
    about the normal; the screen still faces the sample centre, the camera stays, and a tilt that
    takes the screen below the sample plane is refused. Placement names read back as themselves."""
    base = S.desktop()
    moved = S.turned_screen(base, 30.0, -25.0)
    np.testing.assert_array_equal(moved.E, base.E)
    np.testing.assert_allclose(moved.T.T @ moved.T, np.eye(2), atol=1e-12)
    np.testing.assert_allclose(moved.screen_normal, -moved.t / np.linalg.norm(moved.t), atol=1e-12)
    assert np.linalg.norm(moved.t) == pytest.approx(np.linalg.norm(base.t))
    assert math.degrees(math.acos(moved.t[2] / np.linalg.norm(moved.t))) == pytest.approx(20.0)
    assert math.degrees(math.atan2(moved.t[1], moved.t[0])) == pytest.approx(90.0 + 30.0)
    assert moved.name == "desktop+screen30tilt-25"
    with pytest.raises(ValueError, match="below the sample plane"):
        S.turned_screen(base, 0.0, 25.0)
    for p in (S.Placement(90.0), S.Placement(0.0, -25.0), S.Placement(-45.5, 20.0)):
        assert S.Placement.parse(p.name) == p
    assert S.Placement.parse("90") == S.Placement.parse(90.0) == S.Placement(90.0)
    with pytest.raises(ValueError, match="unknown screen placement"):
        S.Placement.parse("tilt")
