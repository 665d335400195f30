r"""The interactive explorer (notebook ``14_explorer``): a capture's spectrum and its fit, pixel by
pixel and frequency by frequency, for any dataset of a :class:`~paper_repro.pipeline.Workspace`
(the paper's six samples, :data:`~paper_repro.pipeline.SAMPLES`, and the failure cases of
Fig. 11, :data:`~paper_repro.pipeline.FAILURES`).

One figure, six panels on top and six maps below:

* **the spectrum over the image at one frequency** :math:`\omega_j = k d` (Eq. 5: :math:`Z_{ij}`
  of every pixel :math:`i`, mean over the colour channels), as magnitude (log scale) and phase
  images, of the measurements, of the fitted model (Eq. 10-12) or of their difference;
* **one pixel's spectrum along a frequency direction** :math:`d`, any of the four of Sec. 8 (the
  x and y axes and the two diagonals, :data:`paper_repro.figures.pixel.DIRECTIONS`), as in Fig. 2: the
  measurements the fit used (black), the held-out ones (grey), the model with its diffuse and
  specular parts, the noise floor, the chosen frequency ringed;
* **the pixel's fitted primal lobe** :math:`f_0(x)` over the screen (Eq. 9, log scale) with the
  mirror point :math:`x^*` of App. C;
* **the maps** (Sec. 7): :math:`a_d`, :math:`a_s`, :math:`1/\sigma`, :math:`\gamma` and the normal
  of the fit or of the simulation's truth, and the fit's error at the held-out frequencies (RMS
  relative to the DC, :func:`paper_repro.figures.pixel.held_out_errors`), the pixel marked on every image.

The controls (:attr:`Explorer.controls`) pick the dataset, the pixel (sliders, Fig. 2's example
points P1-P4, or a click on any image), the direction, the frequency (slider, or a click on the
spectrum), what the frequency images show and which maps. A change updates the figure's artists in
place (``set_data``, ``set_array``) and redraws that one figure. With ipympl the figure is a live
widget that takes the clicks; without it the explorer shows a picture of the figure after each
change. A dataset that is not built yet is simulated, calibrated and fitted when it is selected,
its progress shown in the explorer's message area.

One module: a single widget, whose controls, figure artists and their in-place updates share
one state (:class:`Explorer`); the data it shows comes from :mod:`paper_repro.figures.pixel` and
the model.
"""

from __future__ import annotations

import contextlib
import dataclasses
import html
import io
import time
import traceback
import warnings
from typing import NamedTuple

import jax
import jax.numpy as jnp
import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from .. import model
from ..capture.readers import sample_points, setup_of
from ..fit.results import fit_lobe
from ..pipeline import FAILURES, SAMPLES
from ..render import to_srgb
from . import pixel as px

VIEWS = ("measured", "model", "residual")
"""What the frequency images show: the measured :math:`Z`, the fitted model's, or measured minus model."""

MAPS = ("fit", "truth")
"""Whose maps the bottom row shows: the fit's (Sec. 7) or the simulation's ground truth."""

DIRECTION_LABELS = {"x": "x: (k, 0)", "y": "y: (0, k)", "diagonal": "diagonal: (k, k)", "antidiagonal": "antidiagonal: (k, -k)"}
"""Button labels of the frequency directions of :data:`paper_repro.figures.pixel.DIRECTIONS`."""

DC_AT = 0.5
"""Where the spectrum panel draws the DC on its logarithmic frequency axis (as Fig. 2)."""

MODEL_K = np.r_[0.0, np.geomspace(0.5, 60.0, 200)]
"""Frequencies of the model's curve in the spectrum panel (as :func:`paper_repro.figures.pixel.model_slice`)."""

PHASE_FLOOR = 3.0
"""The phase image greys out pixels whose :math:`|Z|` is under this multiple of the noise floor."""

_spectrum = jax.jit(model.spectrum)


class Dataset(NamedTuple):
    """What the explorer draws of one dataset, loaded once: ``capture`` (the spectrum in memory
    with its frequency coordinates), the fit ``result``, the calibrated ``emission``, the geometry,
    ``points`` (N, M, 3), ``theta`` (N, M, 10), the capture's frequencies ``omega`` (F, 2) and
    ``held_out`` (F,), the channel-mean spectrum ``Z`` (F, N, M) complex, the noise floor, the
    maps by :data:`MAPS` (None for the truth where the capture has none), the held-out error
    per pixel (N, M) and Fig. 2's example points."""

    name: str
    capture: object
    result: object
    emission: object
    setup: object
    points: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    held_out: np.ndarray
    Z: np.ndarray
    floor: float
    maps: dict
    held_out_error: np.ndarray
    examples: dict


def _maps_of(src) -> dict | None:
    """The map images of a result or a capture store: a_d, a_s (N, M, 3), sigma, gamma (N, M),
    normal (N, M, 3); None if any is missing."""
    keys = ("a_d", "a_s", "sigma", "gamma", "normal")
    if any(k not in src for k in keys):
        return None
    return {k: np.asarray(src[k].values, np.float64) for k in keys}


def load_dataset(ws, name: str) -> Dataset:
    """Everything the explorer draws of dataset ``name`` of workspace ``ws`` (made when missing:
    :meth:`~paper_repro.pipeline.Workspace.capture`, ``monitor``, ``result``)."""

    ds = ws.capture(name)
    emission = ws.monitor(ws.screen(name))
    res = ws.result(name)
    mem = ds[["spectrum"]].load()  # with freq_x, freq_y and held_out
    sp = mem.spectrum.values  # (F, N, M, 3, 2)
    Z = (sp[..., 0] + 1j * sp[..., 1]).mean(-1)
    theta = np.asarray(res.theta.values, np.float64)
    N, M = theta.shape[:2]
    fit_maps = _maps_of(res)
    truth = _maps_of(ds)
    try:
        examples = px.select_points(ds.a_d.values, ds.a_s.values, ds.sigma.values)
    except (ValueError, KeyError, AttributeError):
        examples = {}
    err = px.held_out_errors(theta.reshape(-1, model.N_UNKNOWNS), mem, emission, np.arange(N * M), fit_lobe(res)).reshape(N, M)
    return Dataset(name, mem, res, emission, setup_of(ds), sample_points(ds), theta,
                   np.stack([mem.freq_x.values, mem.freq_y.values], -1).astype(np.int64), mem.held_out.values.astype(bool), Z,
                   px.noise_floor(mem, res), {"fit": fit_maps, "truth": truth}, err, examples)


def frequency_index(data: Dataset, omega) -> int:
    """The index of frequency ``omega`` (2,) in the capture; ``KeyError`` if it was not captured."""
    hit = np.flatnonzero((data.omega == np.asarray(omega, np.int64)).all(-1))
    if len(hit) == 0:
        raise KeyError(f"the capture has no frequency {tuple(int(v) for v in omega)}")
    return int(hit[0])


def model_image(data: Dataset, omega) -> np.ndarray:
    r"""The fitted model's spectrum (Eq. 10-12) of every pixel at frequency ``omega`` (2,), mean
    over the colour channels, (N, M) complex."""
    N, M = data.theta.shape[:2]
    pre = model.precompute(data.setup, data.points.reshape(-1, 3), data.emission, np.asarray(omega, np.float64).reshape(1, 2),
                           lobe=fit_lobe(data.result))
    Z = _spectrum(jnp.asarray(data.theta.reshape(-1, model.N_UNKNOWNS), pre.frame.T.dtype), pre)
    return np.asarray(Z)[:, 0].mean(-1).reshape(N, M)


def pixel_model(data: Dataset, y: int, x: int, direction: str, k=MODEL_K) -> px.ModelSlice:
    r"""The fitted spectrum of pixel (``y``, ``x``) along ``direction`` at frequencies ``k``, with
    its diffuse and specular parts (Eq. 10-12): :func:`paper_repro.figures.pixel.model_slice_along`,
    evaluated as one compiled model call (the parts are the model with :math:`a_s = 0`, resp.
    :math:`a_d = 0`)."""
    theta = data.theta[y, x]
    parts = np.stack([theta, theta, theta])
    parts[1, model.A_S] = 0.0
    parts[2, model.A_D] = 0.0
    k = np.asarray(k, np.float64)
    omega = k[:, None] * px.direction_vector(direction)[None, :].astype(np.float64)
    pre = model.precompute(data.setup, np.repeat(data.points[y, x][None], 3, 0), data.emission, omega, lobe=fit_lobe(data.result))
    Z = np.asarray(_spectrum(jnp.asarray(parts, pre.frame.T.dtype), pre))  # (3, K, 3)
    return px.ModelSlice(k, Z[0], Z[1], Z[2])


def _screen_grid(setup, nx: int = 385, ny: int = 217):
    hx, hy = setup.half_extent
    xs, ys = np.linspace(-hx, hx, nx), np.linspace(-hy, hy, ny)
    return np.stack(np.meshgrid(xs, ys), -1), (-hx, hx, -hy, hy)


def _lobe_function(data: Dataset):
    """A compiled :math:`f_0(x)` of Eq. (9) (mean over channels) on the screen grid, of ``(theta, p)``."""
    X, _ = _screen_grid(data.setup)
    setup, emission, lobe = data.setup, data.emission, fit_lobe(data.result)
    return jax.jit(lambda th, p: model.primal(X, th, p, setup, emission, lobe).mean(-1))


def _in_kernel() -> bool:
    try:
        from IPython import get_ipython  # lazy: only in a notebook
    except ImportError:
        return False
    ip = get_ipython()
    return ip is not None and getattr(ip, "kernel", None) is not None


def _new_figure(canvas: str, figsize):
    """A figure on an ipympl canvas widget (``"ipympl"``) or on Agg (``"image"``, ``"agg"``)."""

    fig = Figure(figsize=figsize, layout="constrained")
    if canvas == "ipympl":
        from ipympl.backend_nbagg import Canvas, FigureManager  # lazy: only in a notebook

        c = Canvas(fig)
        with warnings.catch_warnings():  # ipympl's toolbar passes its canvas on to traitlets, which warns
            warnings.filterwarnings("ignore", category=DeprecationWarning, module="traitlets")
            FigureManager(c, 0)
        c.header_visible = False
        c.toolbar_position = "left"
    else:

        FigureCanvasAgg(fig)
    return fig


def _norm_limits(values, floor_ratio: float = 1e-4) -> tuple[float, float]:
    """Limits of a log-scaled image: its largest finite positive value and, at most ``1/floor_ratio``
    below it, its 1st percentile."""
    v = np.asarray(values, np.float64)
    v = v[np.isfinite(v) & (v > 0)]
    if len(v) == 0:
        return 1e-6, 1.0
    hi = float(v.max())
    lo = max(float(np.percentile(v, 1)), hi * floor_ratio)
    return (lo, hi) if lo < hi else (hi / 10, hi)


def _rgb(a) -> str:
    return "(" + ", ".join(f"{float(v):.2f}" for v in a) + ")"


class Explorer:
    r"""The explorer of a :class:`~paper_repro.pipeline.Workspace` ``ws``: the controls
    (:attr:`controls`, ipywidgets), one matplotlib figure (:attr:`figure`) and the whole interface
    to display (:attr:`widget`). Starts on dataset ``name`` at pixel ``at`` (``(y, x)``, or an
    example point ``"P1"``..``"P4"`` of Fig. 2; default P4, the sharpest highlight, where the
    dataset has it), frequency :math:`\omega = k d` (``direction``, ``k``) and ``view``.

    ``canvas``: ``"ipympl"`` (a live figure widget that takes clicks), ``"image"`` (a picture of
    the figure, rendered after each change), ``"agg"`` (the figure only, for scripts and tests),
    or ``"auto"``: ipympl inside a Jupyter kernel where it is installed, else a picture inside a
    kernel, else Agg. ``datasets``: the menu (default :data:`~paper_repro.pipeline.SAMPLES` and
    :data:`~paper_repro.pipeline.FAILURES`)."""

    def __init__(self, ws, name: str = "mix", at=None, direction: str = "x", k: int = 10,
                 view: str = "measured", canvas: str = "auto", figsize=(16, 7.5), datasets=None):
        import ipywidgets as widgets  # lazy: only in a notebook

        self.ws = ws
        self.datasets = tuple(SAMPLES + FAILURES if datasets is None else datasets)
        if name not in self.datasets:
            raise ValueError(f"dataset must be one of {self.datasets}, got {name!r}")
        if view not in VIEWS:
            raise ValueError(f"view must be one of {VIEWS}, got {view!r}")
        px.direction_vector(direction)  # a known direction
        if canvas == "auto":
            canvas = "image" if _in_kernel() else "agg"
            if canvas == "image":
                try:
                    import ipympl.backend_nbagg  # noqa: F401

                    canvas = "ipympl"
                except ImportError:
                    pass
        if canvas not in ("ipympl", "image", "agg"):
            raise ValueError(f"canvas must be 'auto', 'ipympl', 'image' or 'agg', got {canvas!r}")
        self.canvas = canvas
        self.errors: list[str] = []
        """Tracebacks of the errors raised inside the controls' callbacks (also shown in the message area)."""
        self.last_redraw_s = float("nan")
        """Seconds the last change took: the artists' update and the redraw (on a live canvas the
        drawing itself follows when the front end asks for it)."""
        self._data: dict[str, Dataset] = {}
        self._lobe_fns: dict[str, object] = {}
        self._model_images: dict[tuple, np.ndarray] = {}
        self._quiet = 0

        fmt = lambda n: f"{n} (failure case)" if n in FAILURES else n
        self.status = widgets.HTML(value="")
        """The message line: what is being built, and errors."""
        self.log = widgets.Output()
        """Progress output of a dataset being built (the workspace's messages and progress bars)."""
        self.controls = {
            "dataset": widgets.Dropdown(options=[(fmt(n), n) for n in self.datasets], value=name, description="dataset"),
            "example": widgets.Dropdown(options=[("-", "")], value="", description="example",
                                        layout=widgets.Layout(width="230px")),
            "y": widgets.IntSlider(value=0, min=0, max=1, description="y (row)", continuous_update=False),
            "x": widgets.IntSlider(value=0, min=0, max=1, description="x (column)", continuous_update=False),
            "direction": widgets.ToggleButtons(options=[(DIRECTION_LABELS[d], d) for d in px.DIRECTIONS],
                                               value=direction, description="direction",
                                               style={"button_width": "130px"}),
            "frequency": widgets.SelectionSlider(options=[("0", 0)], value=0, description="frequency k",
                                                 continuous_update=False, layout=widgets.Layout(width="420px")),
            "view": widgets.ToggleButtons(options=list(VIEWS), value=view, description="images",
                                          style={"button_width": "80px"}),
            "maps": widgets.ToggleButtons(options=list(MAPS), value="fit", description="maps",
                                          style={"button_width": "60px"}),
        }
        """The controls by name: ``dataset``, ``example``, ``y``, ``x``, ``direction``, ``frequency``
        (the multiple ``k`` of the direction), ``view`` (:data:`VIEWS`), ``maps`` (:data:`MAPS`)."""

        data = self._load(name)
        self._set_frequency_options(direction, k)
        self.figure = _new_figure(canvas, figsize)
        """The explorer's matplotlib figure (updated in place)."""
        self._picture = widgets.Image(format="png") if canvas == "image" else None
        self._build(data)
        with self._batch():
            self._sync_dataset_controls(data)
            self._set_pixel_controls(*self._start_pixel(data, at))
        self._cid = self.figure.canvas.mpl_connect("button_press_event", self.on_click)
        self._observe()
        self._refresh("all", draw=False)
        self.figure.draw_without_rendering()
        self.figure.set_layout_engine("none")  # the layout is kept from here on: a redraw does not lay out again
        self._draw()
        view_widget = self.figure.canvas if canvas == "ipympl" else self._picture
        rows = [widgets.HBox([self.controls[k] for k in ("dataset", "example", "y", "x")]),
                widgets.HBox([self.controls["direction"], self.controls["frequency"]]),
                widgets.HBox([self.controls["view"], self.controls["maps"]]),
                self.status, self.log]
        self.widget = widgets.VBox(rows + ([view_widget] if view_widget is not None else []))
        """The whole interface: the controls, the message area and the figure."""

    # --- selecting --------------------------------------------------------------------------
    @property
    def data(self) -> Dataset:
        """The dataset shown."""
        return self._data[self.controls["dataset"].value]

    @property
    def pixel(self) -> tuple[int, int]:
        """The pixel shown, (row, column)."""
        return int(self.controls["y"].value), int(self.controls["x"].value)

    @property
    def omega(self) -> np.ndarray:
        r"""The frequency of the images, :math:`\omega = k d` (2,)."""
        return self.controls["frequency"].value * px.direction_vector(self.controls["direction"].value)

    @property
    def theta(self) -> np.ndarray:
        """The fitted unknowns of the pixel shown (10,)."""
        y, x = self.pixel
        return self.data.theta[y, x]

    def select_dataset(self, name: str) -> None:
        """Show dataset ``name`` (built first when missing, with its progress in the message area),
        at its example point P4 or the same pixel."""
        self.controls["dataset"].value = name

    def select_pixel(self, y: int, x: int) -> None:
        """Show pixel (row ``y``, column ``x``)."""
        N, M = self.data.theta.shape[:2]
        if not (0 <= y < N and 0 <= x < M):
            raise IndexError(f"pixel (y={y}, x={x}) is outside the {N} x {M} image")
        with self._batch():
            self._set_pixel_controls(int(y), int(x))
        self._refresh("pixel")

    def select_direction(self, direction: str) -> None:
        """Draw the spectrum along ``direction`` (:data:`paper_repro.figures.pixel.DIRECTIONS`) and show the
        images at its nearest captured frequency."""
        px.direction_vector(direction)
        self.controls["direction"].value = direction

    def select_frequency(self, k: int) -> None:
        r"""Show the images at :math:`\omega = k d` (``k`` a captured multiple of the direction)."""
        ks = [v for _, v in self.controls["frequency"].options]
        if k not in ks:
            raise ValueError(f"k = {k} is not captured along {self.controls['direction'].value}: {ks}")
        self.controls["frequency"].value = int(k)

    def select_view(self, view: str) -> None:
        """What the frequency images show (:data:`VIEWS`)."""
        self.controls["view"].value = view

    def select_maps(self, which: str) -> None:
        """Whose maps the bottom row shows (:data:`MAPS`)."""
        self.controls["maps"].value = which

    def on_click(self, event) -> None:
        """A click on the figure (matplotlib's ``button_press_event``): on an image, select its
        pixel; on the spectrum, the nearest captured frequency. Ignored while the toolbar zooms or
        pans."""
        mode = getattr(getattr(self.figure.canvas, "toolbar", None), "mode", "")
        if getattr(mode, "value", mode) or event.inaxes is None or event.xdata is None or event.ydata is None:
            return
        try:
            if event.inaxes in self._image_axes:
                N, M = self.data.theta.shape[:2]
                x, y = int(round(event.xdata)), int(round(event.ydata))
                if 0 <= y < N and 0 <= x < M:
                    self.select_pixel(y, x)
            elif event.inaxes is self._ax_spec:
                ks = np.array([v for _, v in self.controls["frequency"].options], np.float64)
                at = np.log(np.where(ks == 0, DC_AT, ks))
                self.select_frequency(int(ks[np.argmin(np.abs(at - np.log(max(event.xdata, 1e-3))))]))
        except Exception:  # shown, not raised into the event loop
            self._error()

    # --- loading ------------------------------------------------------------------------------
    def _say(self, html: str) -> None:
        self.status.value = html

    def _load(self, name: str) -> Dataset:
        if name in self._data:
            self._say("")
            return self._data[name]
        ws = dataclasses.replace(self.ws, progress=True) if dataclasses.is_dataclass(self.ws) else self.ws
        steps = []
        if not ws.capture_path(name).exists():
            steps.append(f"simulating the capture ({ws.size} x {ws.size})")
        if not ws.result_path(name).exists():
            steps.append("calibrating the monitor and fitting" if not ws.monitor_path(ws.screen(name)).exists() else "fitting")
        t0 = time.perf_counter()
        what = ", then ".join(steps) if steps else "loading"
        self._say(f"<b>{name}</b>: {what} (a fit that is out of date is made again) ...")
        busy = [c for c in self.controls.values() if not c.disabled]
        for c in busy:
            c.disabled = True
        try:
            with self.log:
                data = load_dataset(ws, name)
            if steps and _in_kernel():
                self.log.clear_output()
        finally:
            for c in busy:
                c.disabled = False
        self._data[name] = data
        self._say(f"<b>{name}</b> ready ({time.perf_counter() - t0:.0f} s)" if steps else "")
        return data

    def _start_pixel(self, data: Dataset, at) -> tuple[int, int]:
        N, M = data.theta.shape[:2]
        if at is None:
            at = "P4" if "P4" in data.examples else (N // 2, M // 2)
        if isinstance(at, str):
            if at not in data.examples:
                raise ValueError(f"{data.name} has no example point {at!r} (it has {sorted(data.examples)})")
            at = data.examples[at]
        y, x = (int(v) for v in at)
        if not (0 <= y < N and 0 <= x < M):
            raise IndexError(f"pixel (y={y}, x={x}) is outside the {N} x {M} image")
        return y, x

    def _set_pixel_controls(self, y: int, x: int) -> None:
        self.controls["y"].value, self.controls["x"].value = y, x
        self.controls["example"].value = self._example_at(y, x)

    def _example_at(self, y: int, x: int) -> str:
        return next((k for k, v in self.data.examples.items() if tuple(v) == (y, x)), "")

    # --- controls -----------------------------------------------------------------------------
    @contextlib.contextmanager
    def _batch(self):
        """Change controls without their callbacks (the caller refreshes once)."""
        self._quiet += 1
        try:
            yield
        finally:
            self._quiet -= 1

    def _set_frequency_options(self, direction: str, k: int | None = None) -> None:
        data = self._data[self.controls["dataset"].value]
        d = px.direction_vector(direction)
        rows = [(int(w @ d) // int(d @ d), bool(h)) for w, h in zip(data.omega, data.held_out)
                if w[0] * d[1] == w[1] * d[0] and w @ d >= 0]
        rows.sort()
        options = [(f"{kk} (DC)" if kk == 0 else f"{kk} (held out)" if h else str(kk), kk) for kk, h in rows]
        ks = np.array([kk for kk, _ in rows])
        k = self.controls["frequency"].value if k is None else k
        nearest = int(ks[np.argmin(np.abs(np.log1p(ks) - np.log1p(max(k, 0))))])
        with self._batch():
            self.controls["frequency"].options = options
            self.controls["frequency"].value = nearest

    def _sync_dataset_controls(self, data: Dataset) -> None:
        N, M = data.theta.shape[:2]
        self.controls["y"].max, self.controls["x"].max = N - 1, M - 1
        self.controls["example"].options = [("-", "")] + [(f"{k} {px.POINT_NAMES[k]}", k) for k in sorted(data.examples)]
        self.controls["maps"].disabled = data.maps["truth"] is None
        if data.maps["truth"] is None:
            self.controls["maps"].value = "fit"

    def _observe(self) -> None:
        c = self.controls
        c["dataset"].observe(self._guard(self._on_dataset), names="value")
        c["example"].observe(self._guard(self._on_example), names="value")
        for key in ("y", "x"):
            c[key].observe(self._guard(self._on_pixel), names="value")
        c["direction"].observe(self._guard(self._on_direction), names="value")
        c["frequency"].observe(self._guard(lambda ch: self._refresh("frequency")), names="value")
        c["view"].observe(self._guard(lambda ch: self._refresh("frequency")), names="value")
        c["maps"].observe(self._guard(lambda ch: self._refresh("maps")), names="value")

    def _guard(self, fn):
        def handler(change):
            if self._quiet:
                return
            try:
                fn(change)
            except Exception:  # shown in the message area, not lost in the kernel's log
                self._error()
        return handler

    def _error(self) -> None:

        tb = traceback.format_exc()
        self.errors.append(tb)
        self._say(f"<span style='color:#b00'>error: {html.escape(tb.strip().splitlines()[-1])}</span>")

    def _on_dataset(self, change) -> None:
        old, new = change["old"], change["new"]
        y, x = self.pixel
        try:
            data = self._load(new)
        except Exception:
            with self._batch():
                self.controls["dataset"].value = old
            raise
        with self._batch():
            self._sync_dataset_controls(data)
            N, M = data.theta.shape[:2]
            self._set_pixel_controls(*(int(v) for v in data.examples.get("P4", (min(y, N - 1), min(x, M - 1)))))
            self._set_frequency_options(self.controls["direction"].value)
        self._refresh("all")

    def _on_example(self, change) -> None:
        if change["new"]:
            y, x = self.data.examples[change["new"]]
            self.select_pixel(int(y), int(x))

    def _on_pixel(self, change) -> None:
        with self._batch():
            self.controls["example"].value = self._example_at(*self.pixel)
        self._refresh("pixel")

    def _on_direction(self, change) -> None:
        self._set_frequency_options(change["new"])
        self._refresh("direction")

    # --- the figure ---------------------------------------------------------------------------
    def _build(self, data: Dataset) -> None:
        """Make every panel and artist once, with placeholder data of the right shapes."""

        fig = self.figure
        top, bottom = fig.subfigures(2, 1, height_ratios=[1.15, 1.0])
        gs_top = top.add_gridspec(1, 4, width_ratios=[1.0, 1.0, 2.3, 2.1])
        gs_bottom = bottom.add_gridspec(1, 6)
        N, M = data.theta.shape[:2]
        blank, blank3 = np.ones((N, M)), np.zeros((N, M, 3))
        ax = self._ax_mag = top.add_subplot(gs_top[0])
        self._im_mag = ax.imshow(blank, cmap="magma", norm=LogNorm(1e-3, 1.0), interpolation="nearest")
        top.colorbar(self._im_mag, ax=ax, shrink=0.7)
        ax = self._ax_phase = top.add_subplot(gs_top[1])

        cmap = matplotlib.colormaps["twilight"].with_extremes(bad="0.8")
        self._im_phase = ax.imshow(np.zeros((N, M)), cmap=cmap, vmin=-np.pi, vmax=np.pi, interpolation="nearest")
        cb = top.colorbar(self._im_phase, ax=ax, shrink=0.7, ticks=[-np.pi, 0, np.pi])
        cb.ax.set_yticklabels([r"$-\pi$", "0", r"$\pi$"])

        ax = self._ax_spec = top.add_subplot(gs_top[2])
        ax.set_xscale("log")
        ax.set_yscale("log")
        one = [1.0]
        self._ln_total, = ax.plot(one, one, "C3-", lw=1.8, label="model fit")
        self._ln_dif, = ax.plot(one, one, "C0--", lw=1, label="diffuse part")
        self._ln_spec, = ax.plot(one, one, "C1--", lw=1, label="specular part")
        self._ln_data, = ax.plot(one, one, "ko", ms=4, label="measured (fitted)")
        self._ln_held, = ax.plot(one, one, "o", color="0.6", ms=4, label="held out")
        self._ln_floor = ax.axhline(1.0, color="0.5", ls=":", lw=1, label="noise floor")
        self._ln_k = ax.axvline(1.0, color="C2", lw=0.8, alpha=0.6)
        self._ln_ring, = ax.plot(one, one, "o", mfc="none", mec="C2", ms=11, mew=1.8, label="chosen frequency")
        ax.axvline(DC_AT, color="0.85", lw=0.8, zorder=0)
        ax.set_xlim(DC_AT * 0.8, 70)
        ax.set_ylabel(r"$|Z|$ (mean over channels)")
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)

        ax = self._ax_lobe = top.add_subplot(gs_top[3])
        _, extent = _screen_grid(data.setup)
        X, _ = _screen_grid(data.setup)
        self._im_lobe = ax.imshow(np.ones(X.shape[:2]), extent=extent, origin="lower", cmap="inferno",
                                  norm=LogNorm(1e-4, 1.0))
        self._ln_star, = ax.plot([0.0], [0.0], "c+", ms=12, mew=1.5, label="mirror point $x^*$")
        ax.set(xlabel="screen $x_1$", ylabel="screen $x_2$", xlim=extent[:2], ylim=extent[2:])
        ax.set_title(r"fitted lobe $f_0(x)$ on the screen (Eq. 9, log scale)", fontsize=9)
        ax.legend(fontsize=7, loc="upper right")
        top.colorbar(self._im_lobe, ax=ax, shrink=0.7)

        titles = ["$a_d$", "$a_s$ (scaled to its maximum)", r"$1/\sigma$ (log scale)", r"$\gamma$", "normal",
                  "held-out error (log scale)"]
        self._ax_maps, self._im_maps = [], []
        for j, title in enumerate(titles):
            ax = bottom.add_subplot(gs_bottom[j])
            if j in (2, 5):
                im = ax.imshow(blank, cmap="viridis" if j == 2 else "cividis", norm=LogNorm(0.1, 1.0), interpolation="nearest")
            elif j == 3:
                im = ax.imshow(blank, cmap="viridis", vmin=1.0, vmax=2.0, interpolation="nearest")
            else:
                im = ax.imshow(blank3, interpolation="nearest")
            if j in (2, 3, 5):
                bottom.colorbar(im, ax=ax, shrink=0.7)
            ax.set(title=title, xticks=[], yticks=[])
            self._ax_maps.append(ax)
            self._im_maps.append(im)
        self._image_axes = [self._ax_mag, self._ax_phase] + self._ax_maps
        for ax in (self._ax_mag, self._ax_phase):
            ax.set(xticks=[], yticks=[])
        self._marks = [ax.plot([0], [0], "s", mfc="none", mec="r", ms=8, mew=1.5)[0] for ax in self._image_axes]
        self._title = fig.suptitle(" ", fontsize=10)
        self.artists = {"magnitude": self._im_mag, "phase": self._im_phase, "model": self._ln_total, "diffuse": self._ln_dif,
                        "specular": self._ln_spec, "measured": self._ln_data, "held_out": self._ln_held,
                        "noise_floor": self._ln_floor, "chosen": self._ln_ring, "lobe": self._im_lobe, "mirror_point": self._ln_star,
                        "maps": list(self._im_maps), "marks": list(self._marks), "title": self._title}
        """The artists the controls update, by name (``maps`` and ``marks``: lists, in the order of the map panels)."""
        self.axes = {"magnitude": self._ax_mag, "phase": self._ax_phase, "spectrum": self._ax_spec, "lobe": self._ax_lobe,
                     "maps": list(self._ax_maps)}
        """The panels by name (``maps``: the bottom row, left to right)."""

    def _refresh(self, what: str, draw: bool = True) -> None:
        """Update the artists of ``what`` ("pixel", "frequency", "direction", "maps", "all") and redraw."""
        t0 = time.perf_counter()
        parts = {"pixel": {"pixel"}, "frequency": {"frequency"}, "direction": {"pixel", "frequency"},
                 "maps": {"maps"}, "all": {"pixel", "frequency", "maps"}}[what]
        data = self.data
        if "maps" in parts:
            self._update_maps(data)
        if "frequency" in parts:
            self._update_frequency(data)
        if "pixel" in parts:
            self._update_pixel(data)
        self._update_chosen(data)
        self._update_title(data)
        if draw:
            self._draw()
        self.last_redraw_s = time.perf_counter() - t0

    def _draw(self) -> None:
        """Redraw the figure: ``draw_idle`` (a live canvas draws when the front end asks; Agg at once),
        or, for a picture, render it to PNG."""
        if self._picture is not None:
            buf = io.BytesIO()
            self.figure.savefig(buf, format="png", dpi=self.figure.dpi)
            self._picture.value = buf.getvalue()
        else:
            self.figure.canvas.draw_idle()

    def _frequency_data(self, data: Dataset) -> np.ndarray:
        omega = self.omega
        j = frequency_index(data, omega)
        view = self.controls["view"].value
        if view == "measured":
            return data.Z[j]
        key = (data.name, int(omega[0]), int(omega[1]))
        if key not in self._model_images:
            self._model_images[key] = model_image(data, omega)
        fit = self._model_images[key]
        return fit if view == "model" else data.Z[j] - fit

    def _update_frequency(self, data: Dataset) -> None:
        Z = self._frequency_data(data)
        mag = np.abs(Z)
        self._im_mag.set_data(mag)
        self._im_mag.set_clim(*_norm_limits(mag))
        self._im_phase.set_data(np.ma.masked_where(~(mag > PHASE_FLOOR * data.floor), np.angle(Z)))
        w = tuple(int(v) for v in self.omega)
        j = frequency_index(data, w)
        tag = ", held out" if data.held_out[j] else ""
        view = self.controls["view"].value
        self._ax_mag.set_title(f"$|Z|$ at $\\omega = {w}${tag}\n({view}, log scale)", fontsize=9)
        self._ax_phase.set_title(f"phase of $Z$ at $\\omega = {w}$\n({view}; grey: in the noise)", fontsize=9)
        k = self.controls["frequency"].value
        self._ln_k.set_xdata([k if k else DC_AT] * 2)

    def _update_pixel(self, data: Dataset) -> None:
        y, x = self.pixel
        direction = self.controls["direction"].value
        s = px.data_slice_along(data.capture, y, x, direction)
        fit = pixel_model(data, y, x, direction)
        kk = np.where(s.k == 0, DC_AT, s.k)
        m = np.abs(s.Z.mean(-1))
        self._ln_data.set_data(kk[~s.held_out], m[~s.held_out])
        self._ln_held.set_data(kk[s.held_out], m[s.held_out])
        dense = fit.k > 0
        for ln, z in ((self._ln_total, fit.total), (self._ln_dif, fit.diffuse), (self._ln_spec, fit.specular)):
            ln.set_data(fit.k[dense], np.abs(z.mean(-1))[dense])
        self._ln_floor.set_ydata([data.floor] * 2)
        top = max(float(m.max()), float(np.abs(fit.total.mean(-1)).max()), data.floor)
        self._ax_spec.set_ylim(data.floor / 10, top * 2)
        d = tuple(int(v) for v in px.direction_vector(direction))
        self._ax_spec.set_xlabel(f"frequency $k$ along $d = {d}$, $\\omega = k d$ (DC at {DC_AT})")
        self._ax_spec.set_title(f"pixel (y={y}, x={x}): spectrum along {direction} (Eq. 5, model Eq. 10-12)", fontsize=9)
        lobe = self._lobe_fns.get(data.name)
        if lobe is None:
            lobe = self._lobe_fns[data.name] = _lobe_function(data)
        f = np.asarray(lobe(jnp.asarray(self.theta), jnp.asarray(data.points[y, x])), np.float64)
        top = max(float(f.max()), 1e-30)
        self._im_lobe.set_data(np.maximum(f, top * 1e-4))
        self._im_lobe.set_clim(top * 1e-4, top)
        self._ln_star.set_data(*([v] for v in px.lobe_peak(self.theta, data.points[y, x], data.setup)))
        for mark in self._marks:
            mark.set_data([x], [y])

    def _update_chosen(self, data: Dataset) -> None:
        """The ring on the spectrum at the chosen frequency (the pixel's measured value there)."""
        y, x = self.pixel
        k = self.controls["frequency"].value
        z = data.Z[frequency_index(data, self.omega), y, x]
        self._ln_ring.set_data([k if k else DC_AT], [max(abs(z), data.floor / 10)])

    def _update_maps(self, data: Dataset) -> None:
        which = self.controls["maps"].value
        maps = data.maps[which] if data.maps[which] is not None else data.maps["fit"]
        both = [m for m in data.maps.values() if m is not None]
        a_s_top = max(max(float(m["a_s"].max()) for m in both), 1e-6)
        inv = [1.0 / np.maximum(m["sigma"], 1e-6) for m in both]
        gam = [m["gamma"] for m in both]
        imgs = [to_srgb(maps["a_d"]), to_srgb(maps["a_s"] / a_s_top), 1.0 / np.maximum(maps["sigma"], 1e-6), maps["gamma"],
                np.clip(0.5 * (maps["normal"] + 1), 0, 1), data.held_out_error]
        for im, img in zip(self._im_maps, imgs):
            im.set_data(img)
        self._im_maps[2].set_clim(*_norm_limits(np.concatenate([v.ravel() for v in inv]), 1e-3))
        lo, hi = min(float(g.min()) for g in gam), max(float(g.max()) for g in gam)
        self._im_maps[3].set_clim(lo, hi if hi > lo else lo + 1e-3)
        self._im_maps[5].set_clim(*_norm_limits(data.held_out_error, 1e-3))
        for ax, title in zip(self._ax_maps, ["$a_d$", "$a_s$ (scaled)", r"$1/\sigma$ (log scale)", r"$\gamma$", "normal"]):
            ax.set_title(f"{title}, {which}" if data.maps[which] is not None else title, fontsize=9)
        self._ax_maps[5].set_title("held-out error of the fit\n(RMS re DC, log scale)", fontsize=9)

    def _update_title(self, data: Dataset) -> None:
        y, x = self.pixel
        a_d, a_s, sigma, gamma, n = (np.asarray(v) for v in model.unpack(jnp.asarray(self.theta)))
        line = (f"{data.name.upper()}{' (failure case)' if data.name in FAILURES else ''}, pixel (y={y}, x={x}): "
                f"fit a_d = {_rgb(a_d)}, a_s = {_rgb(a_s)}, sigma = {float(sigma):.3g}, gamma = {float(gamma):.3g}, "
                f"normal = {_rgb(n)}; held-out error {100 * data.held_out_error[y, x]:.2g} %")
        truth = data.maps["truth"]
        if truth is not None:
            line += (f"\ntruth a_d = {_rgb(truth['a_d'][y, x])}, a_s = {_rgb(truth['a_s'][y, x])}, "
                     f"sigma = {truth['sigma'][y, x]:.3g}, gamma = {truth['gamma'][y, x]:.3g}, normal = {_rgb(truth['normal'][y, x])}")
        self._title.set_text(line)
