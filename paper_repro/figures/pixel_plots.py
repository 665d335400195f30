"""One pixel in one figure (paper Figs. 2-4; the method notebooks): Fig. 2's spectrum panel and a
pixel's data, fit, primal lobe and maps together (:func:`draw_pixel`), from
:mod:`paper_repro.figures.pixel`'s slices."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
from matplotlib.colors import LogNorm

from .. import model
from ..capture.readers import sample_points, setup_of
from ..model.emission import MonitorEmission
from ..render import to_srgb
from . import pixel


def _grey(z):
    """Mean over the colour channels (the last axis)."""
    return np.asarray(z).mean(-1)


def plot_spectrum(ax, data: pixel.Slice, fit: pixel.ModelSlice, floor: float | None = None, dc_at: float = 0.5, parts: bool = True,
                  title: str | None = None, axis: str = "x"):
    r"""Fig. 2's top-row panel: :math:`|Z|` against :math:`k` on log-log axes (mean over channels;
    the DC drawn at ``k = dc_at``): fitted data black, held-out grey, the model solid, its
    diffuse and specular parts dashed, the noise floor dotted."""
    kk = np.where(data.k == 0, dc_at, data.k)
    kf = np.where(fit.k == 0, dc_at, fit.k)
    order = np.argsort(kf)
    dense = fit.k[order] > 0
    ax.loglog(kf[order][dense], np.abs(_grey(fit.total))[order][dense], "C3-", lw=1.8, label="model fit")
    if parts:
        ax.loglog(kf[order][dense], np.abs(_grey(fit.diffuse))[order][dense], "C0--", lw=1, label="diffuse part")
        ax.loglog(kf[order][dense], np.abs(_grey(fit.specular))[order][dense], "C1--", lw=1, label="specular part")
    m = np.abs(_grey(data.Z))
    ax.loglog(kk[~data.held_out], m[~data.held_out], "ko", ms=4, label="measured")
    if data.held_out.any():
        ax.loglog(kk[data.held_out], m[data.held_out], "o", color="0.6", ms=4, label="held out")
    if floor is not None:
        ax.axhline(floor, color="0.5", ls=":", lw=1, label="noise floor")
    ax.axvline(dc_at, color="0.85", lw=0.8, zorder=0)
    ax.set_xlim(dc_at * 0.8, 70)
    lo = floor / 10 if floor else max(m[m > 0].min() / 10, 1e-8)
    ax.set_ylim(lo, max(m.max(), np.abs(_grey(fit.total)).max()) * 2)
    ax.set_xlabel(rf"frequency $\omega_{axis}$ (DC at {dc_at})")
    ax.set_ylabel(r"$|Z|$")
    if title:
        ax.set_title(title)


def _map_images(ds_or_res):
    a_d = np.asarray(ds_or_res.a_d.values)
    a_s = np.asarray(ds_or_res.a_s.values)
    sig = np.asarray(ds_or_res.sigma.values)
    n = np.asarray(ds_or_res.normal.values)
    return a_d, a_s, sig, n


def draw_pixel(fig, ds, res, emission: MonitorEmission, y: int, x: int, name: str | None = None):
    r"""One figure of pixel (row ``y``, column ``x``): its measured spectrum along the
    horizontal and vertical frequency axes with the fit (Sec. 4.4, Eq. 10-12), the fitted primal
    lobe :math:`f_0` over the screen (Eq. 9), and the fitted maps :math:`a_d`, :math:`a_s`,
    :math:`1/\sigma` and the normal (Sec. 7) with the pixel marked. Draws into ``fig`` (cleared)
    and returns the fitted ``theta`` of the pixel."""

    y, x = pixel.check_pixel(ds, y, x)
    setup = setup_of(ds)
    p = sample_points(ds)[y, x]
    theta = np.asarray(res.theta.values[y, x], np.float64)
    floor = pixel.noise_floor(ds, res)
    fig.clear()
    gs = fig.add_gridspec(2, 4)
    for j, axis in enumerate(("x", "y")):
        ax = fig.add_subplot(gs[0, j])
        plot_spectrum(ax, pixel.data_slice(ds, y, x, axis), pixel.model_slice(theta, p, setup, emission, axis=axis), floor, axis=axis,
                      title=f"spectrum along $\\omega_{axis}$")
        if j == 0:
            ax.legend(fontsize=7, loc="lower left")
    ax = fig.add_subplot(gs[0, 2:])
    hx, hy = setup.half_extent

    xs, ys = np.linspace(-hx, hx, 385), np.linspace(-hy, hy, 217)
    X = np.stack(np.meshgrid(xs, ys), -1)
    f = np.asarray(model.primal(X, jnp.asarray(theta), p, setup, emission)).mean(-1)
    top = max(float(f.max()), 1e-30)
    im = ax.imshow(np.maximum(f, top * 1e-4), extent=[-hx, hx, -hy, hy], origin="lower", cmap="inferno",
                   norm=LogNorm(vmin=top * 1e-4, vmax=top))
    xstar = pixel.lobe_peak(theta, p, setup)
    ax.plot(*xstar, "c+", ms=10)
    ax.set(title=r"fitted lobe $f_0(x)$ on the screen (log scale)", xlabel="screen $x_1$", ylabel="screen $x_2$", xlim=(-hx, hx), ylim=(-hy, hy))
    fig.colorbar(im, ax=ax, shrink=0.8)
    a_d, a_s, sig, n = _map_images(res)
    imgs = [("$a_d$", to_srgb(a_d), None), ("$a_s$", to_srgb(a_s / max(float(a_s.max()), 1e-6)), None),
            (r"$1/\sigma$ (log scale)", 1.0 / sig, "viridis"), ("normal", 0.5 * (n + 1), None)]
    for j, (title, img, cmap) in enumerate(imgs):
        ax = fig.add_subplot(gs[1, j])
        im = ax.imshow(img, cmap=cmap, interpolation="nearest", norm=LogNorm() if cmap else None)
        ax.plot(x, y, "s", mfc="none", mec="r", ms=8, mew=1.5)
        ax.set(title=title, xticks=[], yticks=[])
        if cmap:
            fig.colorbar(im, ax=ax, shrink=0.8)
    a_d_p, a_s_p, sigma_p, gamma_p, _ = (np.asarray(v) for v in model.unpack(jnp.asarray(theta)))
    label = f"{name}: " if name else ""
    rgb = lambda a: "(" + ", ".join(f"{float(v):.2f}" for v in a) + ")"
    fig.suptitle(f"{label}pixel (y={y}, x={x}): sigma = {float(sigma_p):.3g}, gamma = {float(gamma_p):.3g}, "
                 f"a_d = {rgb(a_d_p)}, a_s = {rgb(a_s_p)} (observed)")
    return theta
