r"""Small helpers of the method notebooks (``notebooks/m01_*.py`` to ``m05_*.py``), which step
through the paper in reading order. Each helper names the section it illustrates; the method
itself lives in the modules they call (:mod:`paper_repro.capture.setup`, :mod:`~paper_repro.model.emission`,
:mod:`~paper_repro.calibration`, :mod:`~paper_repro.capture.patterns`, :mod:`~paper_repro.model`,
:mod:`~paper_repro.model.specular`, :mod:`~paper_repro.fit`, :mod:`~paper_repro.fit.lm`), and these only
gather what a notebook shows: summaries, the photos of one frequency, one pixel's prediction,
the maps of one stage of the fit.
"""

from __future__ import annotations

import dataclasses
import math

import jax.numpy as jnp
import numpy as np
import xarray as xr

from .. import fit, model
from ..capture import readers
from ..capture.readers import measurements, sample_points, setup_of
from ..capture.store import PHOTO_KINDS
from ..evaluate import map_metrics
from ..fit import FitConfig, lm, maps, priors
from ..fit.initial import initial_theta
from ..model import diffuse, gaussians as G, specular
from ..model.emission import MonitorEmission
from ..capture.setup import Setup
from .pixel import AXES, Slice

# --- Sec. 4.1: the setup --------------------------------------------------------------------------


def setup_summary(setup: Setup, p=(0.0, 0.0, 0.0)) -> dict:
    r"""The numbers of a capture geometry (Sec. 4.1, Eq. 2), in metres and degrees: the screen's
    width, the distance of its centre :math:`t` from the sample centre and the angle of
    :math:`t` from the sample normal, the same for the camera :math:`E`, and for the sample point
    ``p`` its foot :math:`x_0 = T^\top(p - t)` (screen units) and distance
    :math:`d(p) = n_s^\top(p - t)` (screen units and metres)."""
    mpu = setup.meters_per_unit
    angle = lambda v: math.degrees(math.acos(float(v[2]) / float(np.linalg.norm(v))))
    x0, d = setup.foot(np.asarray(p, np.float64))
    return {"screen_width_m": 2 * math.pi * mpu, "screen_distance_m": float(np.linalg.norm(setup.t)) * mpu,
            "screen_angle_deg": angle(setup.t), "camera_distance_m": float(np.linalg.norm(setup.E)) * mpu,
            "camera_angle_deg": angle(setup.E), "foot": np.asarray(x0, np.float64), "d": float(d), "d_m": float(d) * mpu}


# --- Sec. 4.2, App. A: the emission -------------------------------------------------------------------


def half_max_widths(emission: MonitorEmission) -> tuple[float, float]:
    r"""Half widths at half maximum of the model's Gaussian :math:`\tilde N_E` (Sec. 4.2),
    horizontally and vertically, in tangent units: :math:`s\sqrt{2\ln 2}`."""
    k = math.sqrt(2 * math.log(2))
    return emission.s_x * k, emission.s_y * k


def display_half_max_widths(display) -> tuple[float, float, float]:
    r"""Half widths at half maximum of a simulated panel's emission
    (:class:`paper_repro.simulate.display.Display`), horizontally, upwards and downwards of its
    peak: :math:`(1 + (u/b)^2)^{-q} = 1/2` at :math:`u = b\sqrt{2^{1/q} - 1}` (infinite for a flat
    panel). The panel is not Gaussian, so App. A's calibration can match it only approximately."""
    if display.profile == "flat":
        return math.inf, math.inf, math.inf
    k = math.sqrt(2 ** (1 / display.q) - 1)
    return display.b_x * k, display.b_y_up * k, display.b_y_down * k


def white_paper_prediction(ds, emission: MonitorEmission, albedo: float):
    r"""What App. A's calibration compares with a white-paper capture ``ds``: the model's spectra
    (N, N, F, 3) of a flat Lambertian sheet (:math:`a_d` = ``albedo``, :math:`a_s = 0`,
    :math:`n = (0, 0, 1)`) under ``emission``, and the measured spectra (N, N, F, 3) at the same
    frequencies (held-out ones left out, :func:`paper_repro.capture.readers.measurements`)."""

    m = measurements(ds)
    N = m.Z.shape[0]
    pre = model.precompute(m.setup, m.points.reshape(-1, 3), emission, m.frequencies, dtype=jnp.float32)
    theta = np.tile(model.pack(np.full(3, albedo), np.zeros(3), 0.1, 1.5, np.zeros(2)), (N * N, 1))
    pred = np.asarray(model.spectrum(jnp.asarray(theta, jnp.float32), pre)).reshape(m.Z.shape)
    return pred, m.Z


def relative_rms(pred, Z) -> float:
    r""":math:`\|\hat Z - Z\| / \|Z\|` over all entries: how much of the data a model leaves unexplained."""
    return float(np.linalg.norm(np.asarray(pred) - np.asarray(Z)) / np.linalg.norm(np.asarray(Z)))


def plot_side_view(ax, setups: dict) -> None:
    """Draw setups (name -> :class:`~paper_repro.capture.setup.Setup`) in the world y-z plane, in metres
    (Sec. 4.1): each screen's vertical section through its centre, its camera, and the
    perpendicular from the sample centre to the screen plane (length :math:`d`, ending at the foot
    point :math:`x_0`); the sample as a black bar."""
    for i, (name, st) in enumerate(setups.items()):
        c, m, hy = f"C{3 * i}", st.meters_per_unit, st.half_extent[1]
        ends = np.array([st.to_world([0.0, -hy]), st.to_world([0.0, hy])]) * m
        foot = st.to_world(st.foot(np.zeros(3))[0]) * m
        ax.plot(ends[:, 1], ends[:, 2], c, lw=4, label=f"{name} screen")
        ax.plot(*(st.E[1:] * m), "o", color=c, label=f"{name} camera")
        ax.plot([0, foot[1]], [0, foot[2]], c, ls=":", lw=1)
    ax.plot([-0.05, 0.05], [0, 0], "k", lw=5, label="sample")
    ax.set(xlabel="y (m)", ylabel="z (m)", aspect="equal")
    ax.legend(fontsize=8)


def plot_emission_profiles(ax, emission: MonitorEmission, display, setup: Setup, u=None) -> None:
    r"""Draw a simulated panel's emission (:class:`paper_repro.simulate.display.Display`) and the
    calibrated Gaussian :math:`\tilde N_E` (Sec. 4.2, App. A) against the direction's tangent
    :math:`u = (x - x_0)/d`, through the peak horizontally and vertically, each divided by its peak;
    shaded: the directions in which the sample's centre sees the screen."""
    u = np.linspace(-2.5, 2.5, 501) if u is None else np.asarray(u, np.float64)
    gauss = lambda a, b: np.exp(-0.5 * (a**2 / emission.s_x**2 + (b - emission.m_y) ** 2 / emission.s_y**2))
    x0, d = setup.foot(np.zeros(3))
    for k, (a, b, c, label) in enumerate(((u, display.m_y + 0 * u, "C0", "horizontal"), (0 * u, u, "C3", "vertical"))):
        ax.plot(u, np.asarray(display.emission(a, b)) / display.c, c, label=f"panel, {label}")
        ax.plot(u, gauss(a, b), c, ls="--", label=f"calibrated Gaussian, {label}")
        half = setup.half_extent[k]
        ax.axvspan((-half - x0[k]) / d, (half - x0[k]) / d, color=c, alpha=0.08)
    ax.set(xlabel="tangent $u$", ylabel="relative radiance", title="emission profiles")
    ax.legend(fontsize=7)


# --- Sec. 4.3: the measurement ----------------------------------------------------------------------------


def frequency_index(ds, omega) -> int:
    """Index along a capture store's ``frequency`` axis of the integer frequency ``omega`` (Sec. 4.3, 8)."""
    hit = np.flatnonzero((ds.freq_x.values == omega[0]) & (ds.freq_y.values == omega[1]))
    if len(hit) == 0:
        raise ValueError(f"the capture has no frequency {tuple(omega)}")
    return int(hit[0])


def phase_photos(ds, omega) -> np.ndarray:
    r"""The four photos (4, N, N, 3) of a capture store taken under the phase patterns
    :math:`g_{j,k} = w\max(0, \sin(\omega_j^\top x + k\pi/2))` of frequency ``omega``,
    :math:`k = 0..3` (Sec. 4.3), in that order."""

    kind, ox, oy, k = (ds[v].values for v in ("photo_kind", "omega_x", "omega_y", "phase_k"))
    idx = []
    for phase in range(4):
        hit = np.flatnonzero((kind == PHOTO_KINDS["phase"]) & (ox == omega[0]) & (oy == omega[1]) & (k == phase))
        if len(hit) != 1:
            raise ValueError(f"the capture has no photo of frequency {tuple(omega)}, phase {phase}")
        idx.append(int(hit[0]))
    return ds.photos.values[idx].astype(np.float64)


def dc_photos(ds) -> tuple[np.ndarray, np.ndarray]:
    """The window photo and the black photo (N, N, 3) of a capture store, whose difference is the
    DC measurement (Sec. 4.3)."""

    kind = ds.photo_kind.values
    get = lambda name: ds.photos.values[int(np.flatnonzero(kind == PHOTO_KINDS[name])[0])].astype(np.float64)
    return get("window"), get("black")


def stored_spectrum(ds, omega) -> np.ndarray:
    """The capture store's measurement Z (N, N, 3) complex at frequency ``omega`` (Sec. 4.3)."""
    sp = ds.spectrum.isel(frequency=frequency_index(ds, omega)).values.astype(np.float64)
    return sp[..., 0] + 1j * sp[..., 1]


def pixel_prediction(ds, theta, emission: MonitorEmission, y: int, x: int):
    r"""One pixel's measured spectrum ``Z`` (F, 3) at all of the capture's frequencies (held-out
    ones included), the model's prediction :math:`\hat f_0(\omega_j)` (Eq. 10) from ``theta``
    (10,) there, and the ``held_out`` flags (F,)."""

    freqs = np.stack([ds.freq_x.values, ds.freq_y.values], -1)
    pre = model.precompute(setup_of(ds), sample_points(ds)[y, x][None], emission, freqs)
    pred = np.asarray(model.spectrum(jnp.asarray(np.asarray(theta)[None], pre.frame.T.dtype), pre))[0]
    sp = ds.spectrum.values[:, y, x].astype(np.float64)
    return sp[..., 0] + 1j * sp[..., 1], pred, ds.held_out.values.astype(bool)


# --- Sec. 5-6, App. B, C: the model ----------------------------------------------------------------------


def diffuse_lobe(x, p, n, setup: Setup):
    r"""The Lambertian screen lobe of one point ``p`` (3,) with unit normal ``n`` (3,) at screen
    points ``x`` (..., 2), exact and as the model writes it (Sec. 5.1, App. B):
    :math:`\rho_d = \frac{d}{\pi D^4}\,n^\top(X(x) - p)` (Eq. 7) and
    :math:`A(x)\sum_k N_{D,k}(x)` (Eq. 8), the three Gaussians standing in for :math:`1/D^4`.
    Returns ``(exact, mixture)``."""

    p, n, x = (np.asarray(v, np.float64) for v in (p, n, x))
    x0, d = setup.foot(p)
    exact = diffuse.rho_d_exact(x, p, n, setup.T, setup.t, d)
    a, b = (np.asarray(v, np.float64) for v in diffuse.affine_factor(n, p, setup.T, setup.t, d))
    ND = np.asarray(G.evaluate(diffuse.inverse_distance4(x0, d), jnp.asarray(x)[..., None, :]), np.float64).sum(-1)
    return exact, (x @ a + b) * ND


def lobe_density(r, sigma, gamma) -> np.ndarray:
    r"""The specular lobe in the half-vector plane as a function of the radius :math:`|y|`
    (Sec. 5.2, App. C): :math:`\frac12[\mathcal N(y; 0, \sigma_1^2 I) + \mathcal N(y; 0, \sigma_2^2 I)]`,
    :math:`\sigma_{1,2} = c\sigma/\gamma,\ c\sigma\gamma`."""
    s1, s2 = (float(v) for v in specular.kurtosis_widths(float(sigma), float(gamma)))
    r = np.asarray(r, np.float64)
    return 0.5 * sum(np.exp(-0.5 * r**2 / s**2) / (2 * np.pi * s**2) for s in (s1, s2))


def lobe_transform(k, sigma, gamma) -> np.ndarray:
    r"""The Fourier transform of :func:`lobe_density` along one axis of the half-vector plane:
    :math:`\frac12[e^{-\sigma_1^2 k^2/2} + e^{-\sigma_2^2 k^2/2}]` (App. C): log-quadratic for
    one Gaussian (:math:`\gamma = 1`), heavier-tailed as :math:`\gamma` grows (Fig. 4)."""
    s1, s2 = (float(v) for v in specular.kurtosis_widths(float(sigma), float(gamma)))
    k = np.asarray(k, np.float64)
    return 0.5 * (np.exp(-0.5 * (s1 * k) ** 2) + np.exp(-0.5 * (s2 * k) ** 2))


def lobe_kurtosis(gamma) -> float:
    r"""Kurtosis (fourth moment over the squared variance) of the two-lobe mixture along one axis
    (App. C): :math:`6(v_1^2 + v_2^2)/(v_1 + v_2)^2` with :math:`v_l = \sigma_l^2`, 3 for a single
    Gaussian (:math:`\gamma = 1`) and growing with :math:`\gamma`; it does not depend on :math:`\sigma`."""
    v1, v2 = (float(v) ** 2 for v in specular.kurtosis_widths(1.0, float(gamma)))
    return 6 * (v1**2 + v2**2) / (v1 + v2) ** 2


def screen_map(theta, p, setup: Setup, x):
    r"""The map from screen points ``x`` (..., 2) to the half-vector plane of one pixel
    (``theta`` (10,), ``p`` (3,)), exact and linearised at the mirror point (App. C):
    returns ``(y_exact, y_linear, x_star, J)`` with :math:`y = B^\top H / (n^\top H)`,
    :math:`y \approx J (x - x^*)` and
    :math:`J = B^\top (I - r r^\top) T / (2 D^* n^\top\omega_o)` (2, 2)."""
    _, _, _, _, n = (np.asarray(v, np.float64) for v in model.unpack(jnp.asarray(np.asarray(theta, np.float64))))
    p = np.asarray(p, np.float64)
    wo = setup.view_direction(p)
    T, t, ns = (jnp.asarray(v) for v in (setup.T, setup.t, setup.screen_normal))
    xs, D, r, _ = (np.asarray(v, np.float64) for v in specular.mirror_point(jnp.asarray(p), jnp.asarray(n), jnp.asarray(wo), T, t, ns))
    B = np.asarray(specular.tangent_basis(jnp.asarray(n)), np.float64)
    J = B.T @ (np.eye(3) - np.outer(r, r)) @ setup.T / (2 * D * float(n @ wo))
    x = np.asarray(x, np.float64)
    y_exact = np.asarray(specular.half_vector_coordinates(jnp.asarray(x), jnp.asarray(p), jnp.asarray(n), jnp.asarray(wo), T, t,
                                                          jnp.asarray(B)), np.float64)
    return y_exact, (x - xs) @ J.T, xs, J


def data_slice_of(m, y: int, x: int, axis: str = "x"):
    """The measurements of pixel (row ``y``, column ``x``) of ``m`` (:class:`paper_repro.capture.readers.Measurements`,
    e.g. block-averaged by :func:`paper_repro.capture.readers.downsample`) along a frequency axis, as
    :func:`paper_repro.figures.pixel.data_slice` gives them for a capture store (no held-out frequencies:
    the fit's measurements leave them out; Sec. 4.3)."""

    a = np.asarray(AXES[axis])
    f = np.asarray(m.frequencies)
    k = f @ a
    on = np.flatnonzero((f[:, 0] * a[1] == 0) & (f[:, 1] * a[0] == 0) & (k >= 0))
    on = on[np.argsort(k[on], kind="stable")]
    return Slice(k[on].astype(np.float64), np.asarray(m.Z[y, x, on], np.complex128), np.zeros(len(on), bool))


def closed_form_spectrum(theta, p, setup: Setup, omega, emission: MonitorEmission | None = None) -> np.ndarray:
    r"""One pixel's predicted spectrum (F, 3) at the frequencies ``omega`` (F, 2) by the closed
    form of Eq. (10)-(12) (:func:`paper_repro.model.spectrum`), in the precision JAX runs in."""
    pre = model.precompute(setup, np.asarray(p, np.float64)[None], emission, omega)
    return np.asarray(model.spectrum(jnp.asarray(np.asarray(theta)[None], pre.frame.T.dtype), pre))[0]


# --- Sec. 7, App. D, E: the fit ----------------------------------------------------------------------------


def without_priors(cfg, point: bool = False, smoothness: bool = False):
    r"""``cfg`` (:class:`paper_repro.fit.FitConfig`) with App. E's point priors (``point``) and/or
    the coupled stages' smoothness and integrability priors (``smoothness``) switched off: the
    point priors' deviations made 1000 times larger (a prior that no longer pulls), the
    smoothness weights and the curl's zero. Only to see what the priors do (Sec. 7.1)."""
    if point:
        wide = lambda pair: (pair[0], pair[1] * 1e3)
        pp = cfg.point_priors
        cfg = dataclasses.replace(cfg, point_priors=priors.PointPriors(*(wide(getattr(pp, f.name)) for f in dataclasses.fields(pp))))
    if smoothness:
        cfg = dataclasses.replace(cfg, smoothness=dataclasses.replace(cfg.smoothness, curl_std=math.inf, log_sigma_weight=0.0,
                                                                      log_gamma_weight=0.0, albedo_scale=0.0))
    return cfg


def initial_guess(m, emission: MonitorEmission, cfg=None) -> np.ndarray:
    r"""App. D's initial guess (:func:`paper_repro.fit.initial.initial_theta`) for the measurements
    ``m`` (:class:`paper_repro.capture.readers.Measurements`) at their resolution, theta (w*w, 10)."""

    cfg = FitConfig() if cfg is None else cfg
    w = m.Z.shape[0]
    pre = model.precompute(m.setup, m.points.reshape(-1, 3), emission, m.frequencies, dtype=jnp.float32)
    return initial_theta(m.Z.reshape(w * w, *m.Z.shape[2:]), pre, cfg.initial)


def stage_maps(theta, m, size: int) -> dict:
    r"""The maps (:func:`paper_repro.fit.maps`: albedos with the capture's Fresnel factor
    cancelled, glossiness, kurtosis, normals) of a stage's solution ``theta`` (w*w, 10) at the
    resolution of ``m``, each pixel repeated to ``size`` x ``size`` (nearest neighbour), so that a
    low-resolution stage is scored against the full-resolution truth
    (:func:`paper_repro.evaluate.map_metrics`) and drawn at one size (Sec. 7.1)."""

    w = m.Z.shape[0]
    if size % w:
        raise ValueError(f"size {size} is not a multiple of the stage's width {w}")
    f = size // w
    out = maps(np.asarray(theta), m)
    keys = ("a_d", "a_s", "sigma", "gamma", "normal")
    return {k: np.repeat(np.repeat(np.asarray(out[k]), f, axis=0), f, axis=1) for k in keys}


def basic_restarts(cfg):
    """``cfg`` with the per-pixel stage's basic restarts only (``paper-repro fit --basic-restarts``:
    no cost flag, flat-normal searches, lobe searches at 0.2 % or neighbour restarts; Sec. 7.1)."""
    return dataclasses.replace(cfg, lobe_fraction=None, refit_cost=None, flat_restarts=False, neighbour_restarts=False)


def no_restarts(cfg):
    """``cfg`` with the per-pixel stage's Levenberg-Marquardt iterations alone, no restarts (Sec. 7.1)."""
    return dataclasses.replace(cfg, refit_fraction=None)


def unexplained(m, theta, emission: MonitorEmission, cfg=None) -> np.ndarray:
    r"""Per pixel the fraction of its weighted data energy that ``theta`` (w*w, 10) leaves
    unexplained, :math:`\sum w|\hat Z - Z|^2 / \sum w|Z|^2` (App. E's data term,
    :func:`paper_repro.fit.lm.data_fraction`), as an image (w, w): what the per-pixel stage's restarts
    look at (Sec. 7.1)."""

    cfg = FitConfig() if cfg is None else cfg
    w = m.Z.shape[0]
    pre = model.precompute(m.setup, m.points.reshape(-1, 3), emission, m.frequencies, dtype=jnp.float32)
    data = lm.make_data(m.Z.reshape(w * w, *m.Z.shape[2:]), m.mask.reshape(w * w, *m.mask.shape[2:]), cfg.data_weight, lm.white_dc(pre))
    return np.asarray(lm.data_fraction(jnp.asarray(theta, jnp.float32), data, pre)).reshape(w, w)


def truth_at(ds, width: int):
    """The simulator's true maps (a_d, a_s, sigma, gamma, normal) of a capture store ``ds`` at
    ``width`` x ``width`` pixels, block means as :func:`paper_repro.capture.readers.downsample` makes the
    measurements (sigma averaged in log, normals renormalised): the truth a fit at that width is
    scored against (:func:`paper_repro.evaluate.map_metrics`). ``ds`` itself at its own width."""

    N = ds.sizes["y"]
    if width == N:
        return ds
    if N % width:
        raise ValueError(f"the capture's width {N} is not a multiple of {width}")
    f = N // width
    block = lambda a: np.asarray(a, np.float64).reshape(width, f, width, f, *np.shape(a)[2:]).mean((1, 3))
    n = block(ds.normal.values)
    maps = {"a_d": block(ds.a_d.values), "a_s": block(ds.a_s.values), "sigma": np.exp(block(np.log(ds.sigma.values))),
            "gamma": block(ds.gamma.values), "normal": n / np.linalg.norm(n, axis=-1, keepdims=True)}
    dims = {"a_d": ("y", "x", "channel"), "a_s": ("y", "x", "channel"), "sigma": ("y", "x"), "gamma": ("y", "x"), "normal": ("y", "x", "component")}
    return xr.Dataset({k: (dims[k], v) for k, v in maps.items()})


METRICS_HEADER = f"{'':<40}{'normal median':>14}{'normal p95':>11}{'a_d':>7}{'a_s':>7}{'log sigma':>10}"
"""Column titles of :func:`metrics_row` (degrees; median relative albedo errors; median absolute
error of log sigma)."""


def metrics_row(label: str, maps: dict, truth, valid=None) -> str:
    """One line of map errors (:func:`paper_repro.evaluate.map_metrics` of ``maps`` against
    ``truth`` over the pixels ``valid``, all by default), rounded for print, under
    :data:`METRICS_HEADER`."""

    e = map_metrics(maps, truth, valid)
    return (f"{label:<40}{e['normal_median_deg']:14.1f}{e['normal_p95_deg']:11.1f}{e['a_d_median_rel']:7.2f}"
            f"{e.get('a_s_median_rel', float('nan')):7.2f}{e.get('log_sigma_median_abs', float('nan')):10.2f}")


def coupled_start(m, emission: MonitorEmission, cfg=None) -> np.ndarray:
    r"""The per-pixel stage's start as :func:`paper_repro.fit.reconstruct` makes it for the
    measurements ``m`` (Sec. 7.1): App. D's guess at the first coupled stage of
    :func:`paper_repro.fit.stage_plan`, the coupled stages, each upsampled to the next
    (Sec. 7.2), and the last upsampled to ``m``'s width; theta (w*w, 10)."""

    cfg = fit.FitConfig() if cfg is None else cfg
    coupled, _ = fit.stage_plan(m.Z.shape[0], cfg)
    prev = theta = None
    for width, iterations in coupled:
        m_w = readers.downsample(m, width)
        theta = initial_guess(m_w, emission, cfg) if prev is None else fit.upsample_theta(prev, theta, m_w, cfg)
        theta, _ = fit.fit_coupled(m_w, theta, iterations, emission, cfg)
        prev = m_w
    if prev is None:
        return initial_guess(m, emission, cfg)
    return np.asarray(theta) if prev.Z.shape[0] == m.Z.shape[0] else np.asarray(fit.upsample_theta(prev, theta, m, cfg))
