# %% [markdown]
# # Figure 2: what the spectra of four points look like
#
# Photo $j$ of pixel $p$ measures the Fourier transform of the windowed reflectance function at
# the pattern's frequency (Eq. 5):
#
# $$Z_j(p) = \int f_0(x; p)\, e^{-i\omega_j^\top x}\,dx .$$
#
# Along the horizontal frequency axis, $\omega = (\Omega_x, 0)$, the magnitudes $|Z|$ show the
# shape of the lobe: a diffuse point's spectrum is gone by frequency 5 or so, a glossy lobe decays
# later, and the narrower the lobe, the later it decays (Sec. 4.4). The fitted model's spectrum
# (Eq. 10-12) is drawn as a solid line, its diffuse and specular parts dashed; black dots are the
# measurements the fit used, grey dots the held-out frequencies (5, 8, 14, 30) that it never saw.
# The bottom row shows the fitted lobes in the primal domain, across the screen on the horizontal
# line through the specular peak (Eq. 9), each with its own vertical scale.
#
# The four points are picked from the ground-truth maps of the MIX sample by rule
# (`paper_repro.figures.pixel.select_points`): P1 moderate gloss on a diffuse base, P2 the most diffuse,
# P3 dull gloss, P4 the sharpest highlight.

# %%
import matplotlib.pyplot as plt
import numpy as np

from paper_repro import figures
from paper_repro.capture.readers import sample_points, setup_of
from paper_repro.figures import pixel, pixel_plots
from paper_repro.pipeline import Workspace
from paper_repro.render import to_srgb

ws = Workspace.from_env()
ds, res = ws.capture("mix"), ws.result("mix")
emission = ws.monitor(ws.screen("mix"))
setup, points = setup_of(ds), sample_points(ds)
chosen = pixel.select_points(ds.a_d.values, ds.a_s.values, ds.sigma.values)
floor = pixel.noise_floor(ds, res)

# %% [markdown]
# ## The sample, the spectra along the horizontal axis, and the primal lobes
# Left: the capture's DC measurement (the photo under the window pattern) in sRGB, with the
# points. Magnitudes are means over the colour channels (complex mean, then $|\cdot|$). The DC is
# drawn at $\Omega_x = 0.5$ (thin vertical line). The dotted line is the noise floor: the median
# $|Z|$ at frequency 40 over the pixels whose fitted lobe is wide ($\sigma \ge 0.1$), which carry
# no signal there.

# %%
j0 = int(np.flatnonzero((ds.freq_x.values == 0) & (ds.freq_y.values == 0))[0])
dc = ds.spectrum.isel(frequency=j0, part=0).values
fig = plt.figure(figsize=(19, 7.5), constrained_layout=True)
gs = fig.add_gridspec(2, 5, width_ratios=[1.25, 1, 1, 1, 1])
ax = fig.add_subplot(gs[:, 0])
ax.imshow(to_srgb(0.4 * dc / np.median(dc)), interpolation="nearest")  # exposed for the paper: highlights clip
for name, (y, x) in chosen.items():
    ax.plot(x, y, "o", mfc="none", mec="r", ms=10, mew=1.5)
    ax.annotate(name, (x, y), xytext=(7, -7), textcoords="offset points", color="r", fontsize=12, weight="bold")
ax.set(title="MIX (DC measurement)", xticks=[], yticks=[])
summary = {}
for col, (name, (y, x)) in enumerate(chosen.items(), start=1):
    theta = res.theta.values[y, x].astype(np.float64)
    data = pixel.data_slice(ds, y, x, "x")
    fit = pixel.model_slice(theta, points[y, x], setup, emission)
    top, bottom = fig.add_subplot(gs[0, col]), fig.add_subplot(gs[1, col])
    pixel_plots.plot_spectrum(top, data, fit, floor, title=f"{name}: {pixel.POINT_NAMES[name]}")
    xstar = pixel.lobe_peak(theta, points[y, x], setup)
    x1, f, dif, spec = pixel.primal_line(theta, points[y, x], setup, emission, x2=xstar[1])
    bottom.plot(x1, f.mean(-1), "C3", lw=1.8, label="$f_0$ (fit)")
    bottom.plot(x1, dif.mean(-1), "C0--", lw=1, label="diffuse")
    bottom.plot(x1, spec.mean(-1), "C1--", lw=1, label="specular")
    bottom.set(xlabel="screen position $x_1$", ylabel="$f_0(x_1, x_2^*)$", xlim=(-np.pi, np.pi))
    if col == 1:
        top.legend(fontsize=8, loc="lower left")
        bottom.legend(fontsize=8)
    summary[name] = (float(res.sigma.values[y, x]), float(ds.sigma.values[y, x]), pixel.falloff_frequency(fit, floor))
fig.suptitle("Spectra on the horizontal frequency axis (top) and the fitted primal-domain lobes across the screen (bottom)")
figures.save(fig, "02_fig2_spectra")

# %% [markdown]
# ## Numbers behind the picture
# The frequency where the fitted spectrum meets the noise floor orders the points as in the
# paper's discussion: the diffuse point first, then dull gloss, moderate gloss, and the highly
# specular point last (or beyond the captured range).

# %%
print(f"noise floor |Z| = {floor:.2g}")
for name, (s_fit, s_true, k) in summary.items():
    where = f"at frequency {k:.2g}" if np.isfinite(k) else "only beyond frequency 60"
    print(f"{name} ({pixel.POINT_NAMES[name]}): fitted sigma = {s_fit:.2g} (truth {s_true:.2g}), "
          f"spectrum reaches the noise floor {where}")
