"""paper_repro.figures.explorer: the interactive explorer, driven through its controls on a 16 x 16
workspace (MIX, and the failure case BRUSHED built from inside the explorer)."""

import warnings
from types import SimpleNamespace

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from paper_repro.figures import pixel  # noqa: E402
from paper_repro.figures.explorer import Explorer, frequency_index, pixel_model  # noqa: E402
from paper_repro.pipeline import Workspace  # noqa: E402


@pytest.fixture(scope="module")
def ws(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("explorer")
    ws = Workspace(16, tmp / "data", tmp / "results")
    ws.result("mix")  # simulates MIX and the white paper, calibrates the monitor, fits
    return ws


@pytest.fixture(scope="module")
def ex(ws):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return Explorer(ws, "mix", at="P4", canvas="agg")


def _snapshot(ex):
    a = ex.artists
    return {"model": np.array(a["model"].get_ydata()), "measured": np.array(a["measured"].get_ydata()),
            "magnitude": np.array(a["magnitude"].get_array()), "phase": np.ma.filled(a["phase"].get_array(), np.nan),
            "lobe": np.array(a["lobe"].get_array()), "mark": np.array(a["marks"][0].get_xydata()),
            "a_d": np.array(a["maps"][0].get_array()), "title": a["title"].get_text(),
            "chosen": np.array(a["chosen"].get_xydata())}


def _changed(before, after, *keys):
    for k in keys:
        b, a = before[k], after[k]
        same = b == a if isinstance(b, str) else (b.shape == a.shape and np.allclose(b, a, equal_nan=True))
        assert not same, f"{k} did not change"


def test_controls_update_the_figure_in_place(ex):
    fig, axes, artists = ex.figure, list(ex.figure.axes), dict(ex.artists)
    assert ex.pixel == tuple(ex.data.examples["P4"]) and ex.controls["example"].value == "P4"
    c = ex.controls
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s0 = _snapshot(ex)
        c["y"].value = (c["y"].value + 5) % 16  # a slider moved: the pixel's spectrum, lobe and marks
        s1 = _snapshot(ex)
        _changed(s0, s1, "model", "lobe", "mark", "title")
        assert c["example"].value == ""
        c["example"].value = "P2"  # Fig. 2's diffuse point
        assert ex.pixel == tuple(ex.data.examples["P2"])
        s2 = _snapshot(ex)
        c["frequency"].value = 40  # the images at omega = (40, 0)
        s3 = _snapshot(ex)
        _changed(s2, s3, "magnitude", "chosen")
        np.testing.assert_array_equal(ex.omega, [40, 0])
        j = frequency_index(ex.data, (40, 0))
        np.testing.assert_allclose(ex.artists["magnitude"].get_array(), np.abs(ex.data.Z[j]))
        c["direction"].value = "antidiagonal"  # the spectrum along (k, -k); the frequency stays 40
        assert [k for _, k in c["frequency"].options] == [0, 1, 2, 3, 4, 6, 10, 20, 40]
        np.testing.assert_array_equal(ex.omega, [40, -40])
        s4 = _snapshot(ex)
        _changed(s3, s4, "model", "measured", "magnitude")
        c["view"].value = "residual"
        s5 = _snapshot(ex)
        _changed(s4, s5, "magnitude")
        c["view"].value = "model"
        assert ex.artists["magnitude"].get_array().shape == (16, 16)
        c["view"].value = "measured"
        c["maps"].value = "truth"
        s6 = _snapshot(ex)
        _changed(s5, s6, "a_d")
        c["maps"].value = "fit"
        ex.select_direction("y")  # the held-out frequencies are on the axes
        assert (30, True) in [(k, "held out" in label) for label, k in c["frequency"].options]
        ex.select_frequency(30)
        assert "held out" in ex.axes["magnitude"].get_title()
    assert ex.errors == []
    assert list(fig.axes) == axes and ex.artists == artists  # the same figure and artists throughout
    assert ex.last_redraw_s > 0
    with pytest.raises(ValueError):
        ex.select_frequency(7)
    with pytest.raises(IndexError):
        ex.select_pixel(16, 0)


def test_clicks_select_a_pixel_and_a_frequency(ex):
    ex.select_direction("x")
    before = _snapshot(ex)
    ex.on_click(SimpleNamespace(inaxes=ex.axes["maps"][2], xdata=3.2, ydata=11.7, button=1))
    assert ex.pixel == (12, 3) and (ex.controls["y"].value, ex.controls["x"].value) == (12, 3)
    _changed(before, _snapshot(ex), "model", "mark")
    ex.on_click(SimpleNamespace(inaxes=ex.axes["magnitude"], xdata=0.1, ydata=-0.2, button=1))
    assert ex.pixel == (0, 0)
    ex.on_click(SimpleNamespace(inaxes=ex.axes["spectrum"], xdata=13.0, ydata=1e-3, button=1))
    assert ex.controls["frequency"].value == 14  # the nearest captured frequency on the log axis
    ex.on_click(SimpleNamespace(inaxes=ex.axes["spectrum"], xdata=0.45, ydata=1e-3, button=1))
    assert ex.controls["frequency"].value == 0  # the DC, drawn at k = 0.5
    ex.on_click(SimpleNamespace(inaxes=None, xdata=None, ydata=None, button=1))  # outside the axes: nothing
    ex.on_click(SimpleNamespace(inaxes=ex.axes["maps"][0], xdata=40.0, ydata=3.0, button=1))  # off the image
    assert ex.pixel == (0, 0) and ex.errors == []


def test_model_curves_match_the_pixel_module(ex):
    """The explorer's compiled model curve is pixel.model_slice_along; the axis slices are the
    axis functions' (data_slice, model_slice)."""
    y, x = 4, 9
    d = ex.data
    for direction in ("x", "diagonal"):
        fast = pixel_model(d, y, x, direction)
        ref = pixel.model_slice_along(d.theta[y, x], d.points[y, x], d.setup, d.emission, direction=direction)
        scale = np.abs(ref.total).max()
        for a, b in zip(fast[1:], ref[1:]):
            np.testing.assert_allclose(a, b, atol=1e-6 * scale)
    ref = pixel.model_slice(d.theta[y, x], d.points[y, x], d.setup, d.emission, axis="y")
    new = pixel.model_slice_along(d.theta[y, x], d.points[y, x], d.setup, d.emission, direction="y")
    np.testing.assert_array_equal(ref.total, new.total)
    for axis in ("x", "y"):
        a, b = pixel.data_slice(d.capture, y, x, axis), pixel.data_slice_along(d.capture, y, x, axis)
        for u, v in zip(a, b):
            np.testing.assert_array_equal(u, v)
    s = pixel.data_slice_along(d.capture, y, x, "diagonal")
    np.testing.assert_array_equal(s.k, [0, 1, 2, 3, 4, 6, 10, 20, 40])
    assert not s.held_out.any()
    j = frequency_index(d, (20, 20))
    np.testing.assert_allclose(s.Z[s.k == 20][0].mean(), d.Z[j, y, x], rtol=1e-6)
    with pytest.raises(ValueError):
        pixel.direction_vector("z")


def test_a_failure_case_is_built_from_the_menu(ws, ex):
    assert not ws.capture_path("brushed").exists()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ex.controls["dataset"].value = "brushed"
    assert ex.errors == []
    assert "brushed" in ex.status.value and "ready" in ex.status.value
    assert ws.result_path("brushed").exists()
    assert "BRUSHED (failure case)" in ex.artists["title"].get_text()
    assert not any(c.disabled for k, c in ex.controls.items() if k != "maps")
    assert ("brushed (failure case)", "brushed") in ex.controls["dataset"].options
    ex.select_dataset("mix")  # loaded already: no message
    assert ex.status.value == "" and "MIX" in ex.artists["title"].get_text()


def test_the_live_canvas_takes_a_click(ws, ex):
    """With ipympl, a click arrives as the front end's message and selects the pixel."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        live = Explorer(ws, "mix", at="P1", canvas="ipympl")
    assert live.figure.canvas in live.widget.children
    ax = live.axes["maps"][0]
    px, py = ax.transData.transform((5.0, 2.0))  # column 5, row 2, in display pixels from the bottom
    height = live.figure.bbox.height
    live.figure.canvas._handle_message(None, {"type": "button_press", "x": px, "y": height - py, "button": 0,
                                              "buttons": 1, "modifiers": [], "guiEvent": {}}, [])
    assert live.pixel == (2, 5) and live.errors == []
    live.figure.canvas.toolbar.zoom()  # while the toolbar zooms, a click is the zoom's
    live.figure.canvas._handle_message(None, {"type": "button_press", "x": px + 40, "y": height - py, "button": 0,
                                              "buttons": 1, "modifiers": [], "guiEvent": {}}, [])
    assert live.pixel == (2, 5) and live.errors == []


def test_the_model_is_drawn_with_the_results_lobe(ex):
    """A result fitted with App. C's lobe is drawn with it (its settings name the lobe), not with
    the default."""
    y, x = 4, 9
    paper = ex.data._replace(result=SimpleNamespace(attrs={"settings": {"lobe": "app_c"}}))
    d = ex.data
    fast = pixel_model(paper, y, x, "x")
    ref = pixel.model_slice_along(d.theta[y, x], d.points[y, x], d.setup, d.emission, direction="x", lobe="app_c")
    np.testing.assert_allclose(fast.specular, ref.specular, atol=1e-6 * np.abs(ref.total).max())
    default = pixel_model(d, y, x, "x")
    assert not np.allclose(default.specular, fast.specular, atol=1e-4 * np.abs(ref.specular).max())
