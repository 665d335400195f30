"""Display helpers of the result figures (Figs. 6-11): exposure, orientation, normal encoding,
error maps and the grid layout."""

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

from paper_repro.figures import panels


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_flat_normal_encodes_to_half_half_one():
    rgb = panels.normal_rgb(np.tile([0.0, 0.0, 1.0], (4, 5, 1)))
    assert rgb.shape == (4, 5, 3)
    np.testing.assert_allclose(rgb, np.broadcast_to([0.5, 0.5, 1.0], rgb.shape))


def test_exaggeration_doubles_the_slope_and_keeps_unit_length():
    n = _unit([[0.1, -0.05, 1.0], [0.3, 0.2, 0.9]])
    e = panels.exaggerate_normals(n, 2.0)
    np.testing.assert_allclose(np.linalg.norm(e, axis=-1), 1.0)
    np.testing.assert_allclose(e[:, :2] / e[:, 2:], 2.0 * n[:, :2] / n[:, 2:])
    np.testing.assert_allclose(panels.exaggerate_normals(n, 1.0), n)
    # small tilts: the angle doubles too
    small = _unit([0.01, 0.0, 1.0])
    ang = lambda v: np.degrees(np.arccos(v[..., 2]))
    assert ang(panels.exaggerate_normals(small, 2.0)) == pytest.approx(2 * ang(small), rel=1e-3)


def test_normal_rgb_direction():
    rgb = panels.normal_rgb(_unit([0.3, 0.0, 1.0]), exaggerate=1.0)
    assert rgb[0] > 0.5 and rgb[1] == pytest.approx(0.5)


@pytest.mark.parametrize("bad", [np.zeros((3, 2)), np.array([[0.0, 0.0, -1.0]]), np.array([[np.nan, 0, 1]])])
def test_bad_normals_are_refused(bad):
    with pytest.raises(ValueError):
        panels.normal_rgb(bad)


def test_bad_exaggeration_is_refused():
    with pytest.raises(ValueError):
        panels.exaggerate_normals([0, 0, 1], 0.0)


def test_exposure_maps_the_percentile_to_white():
    a = np.linspace(0, 2.0, 1001)
    e = panels.exposure_for(a, percentile=50, white=0.5)
    assert e == pytest.approx(0.5)
    # a row shares one exposure: the brighter image sets it
    dim, bright = np.full((4, 4, 3), 0.1), np.full((4, 4, 3), 0.4)
    (s_dim, s_bright), e = panels.srgb([dim, bright], percentile=100)
    assert e == pytest.approx(0.9 / 0.4)
    assert s_dim.max() < s_bright.max() <= 1.0


def test_exposure_falls_back_to_the_maximum_for_sparse_images():
    a = np.zeros(1000)
    a[3] = 2.0  # one highlight: the 99th percentile is black
    assert panels.exposure_for(a) == pytest.approx(0.45)


@pytest.mark.parametrize("bad", [[], np.zeros((3, 3)), np.array([1.0, np.inf])])
def test_exposure_of_bad_images_is_refused(bad):
    with pytest.raises(ValueError):
        panels.exposure_for(bad)


def test_given_exposure_must_be_positive():
    with pytest.raises(ValueError):
        panels.srgb([np.ones((2, 2))], exposure=-1.0)


def test_orientation_of_the_views():
    img = np.arange(6).reshape(2, 3)
    assert panels.quarter_turns([0.0, -6.7, 6.7]) == 0  # capture
    assert panels.quarter_turns([6.7, 0.0, 6.7]) == 1  # rotated90
    assert panels.quarter_turns([0.0, 6.7, 6.7]) == 2  # rotated180
    np.testing.assert_array_equal(panels.orient(img, [0.0, -9.1, 2.4]), img)
    turned = panels.orient(img, [6.7, 0.0, 6.7])
    # the camera on the +x side sees the -x edge (left column) at the top
    np.testing.assert_array_equal(turned[0], img[::-1, 0])
    np.testing.assert_array_equal(panels.orient(img, [0.0, 6.7, 6.7]), img[::-1, ::-1])
    with pytest.raises(ValueError):
        panels.orient(np.arange(3), [0, -1, 1])


def test_error_maps():
    N = 4
    n = np.tile([0.0, 0.0, 1.0], (N, N, 1))
    truth = dict(a_d=np.full((N, N, 3), 0.5), a_s=np.zeros((N, N, 3)), sigma=np.full((N, N), 0.1), gamma=np.full((N, N), 1.5), normal=n)
    truth["a_s"][0] = 0.5  # only the first row has a visible lobe
    tilted = np.tile(_unit([np.tan(np.radians(10)), 0.0, 1.0]), (N, N, 1))
    fit = dict(truth, a_d=np.full((N, N, 3), 0.6), normal=tilted)
    err = panels.error_maps(fit, truth)
    np.testing.assert_allclose(err["normal_deg"], 10.0, rtol=1e-6)
    np.testing.assert_allclose(err["a_d_rel"], 0.2, rtol=1e-6)
    assert np.all(err["a_s_rel"][0] == 0) and np.all(np.isnan(err["a_s_rel"][1:]))
    with pytest.raises(ValueError):
        panels.error_maps(dict(fit, a_d=np.zeros((2, 2, 3))), truth)


def test_psnr_note():
    ref = np.ones((8, 8, 3))
    value, text = panels.psnr_note(ref * 0.9, ref)
    assert value == pytest.approx(20.0)
    assert text == "20.0 dB"


def test_panel_validation():
    with pytest.raises(ValueError):
        panels.Panel(np.zeros((4, 4, 2)))
    with pytest.raises(ValueError):
        panels.Panel(np.full((4, 4, 3), 2.0))  # RGB must be display values


def test_grid_layout_with_colour_bars():
    import matplotlib.pyplot as plt

    N = 6
    maps = dict(a_d=np.full((N, N, 3), 0.5), a_s=np.full((N, N, 3), 0.2), sigma=np.full((N, N), 0.05),
                gamma=np.full((N, N), 1.5), normal=np.tile([0.0, 0.0, 1.0], (N, N, 1)))
    rows = [panels.map_row(maps), panels.error_row(panels.error_maps(maps, maps)), [None, panels.Panel(np.zeros((N, N, 3)), note="x")]]
    fig = panels.grid(rows, row_labels=["fit", "error", "photo"], title="t")
    axes = fig.get_axes()
    # 3 x 5 image axes + colour bars: 2 in the map row, 5 in the error row, and invisible ones
    # that keep the columns aligned (3 in the map row, 1 in the photo row)
    assert len(axes) == 15 + 7 + 4
    assert sum(ax.get_visible() for ax in axes) == 15 + 7
    plt.close(fig)
    with pytest.raises(ValueError):
        panels.grid([[]])
    with pytest.raises(ValueError):
        panels.grid(rows, row_labels=["one"])


def test_grid_with_one_colour_bar_per_column():
    import matplotlib.pyplot as plt

    N = 6
    maps = dict(a_d=np.full((N, N, 3), 0.5), a_s=np.full((N, N, 3), 0.2), sigma=np.full((N, N), 0.05),
                gamma=np.full((N, N), 1.5), normal=np.tile([0.0, 0.0, 1.0], (N, N, 1)))
    fig = panels.grid([panels.map_row(maps), panels.map_row(maps, titles=False)], column_colorbars=True)
    assert len(fig.get_axes()) == 10 + 2  # glossiness and kurtosis columns
    plt.close(fig)


def test_median_error_ignores_a_few_outliers():
    photo = np.ones((10, 10, 3))
    rendered = photo * 1.1
    rendered[0, 0] = 50.0  # one spurious highlight
    assert panels.median_error(rendered, photo) == pytest.approx(0.1)
    with pytest.raises(ValueError):
        panels.median_error(rendered[:5], photo)
    with pytest.raises(ValueError):
        panels.median_error(photo, np.zeros_like(photo))
