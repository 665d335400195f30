# %% [markdown]
# # Method 5: what can go wrong
#
# ## What you will learn
#
# * how to tell, from the data alone, that the fit has not explained a pixel: the fraction of
#   its data the model leaves unexplained;
# * what such a pixel looks like when the material lies outside the model (brushed metal's
#   anisotropic lobe, Sec. 8.2);
# * what the per-pixel stage's restarts do for pixels that the local Levenberg-Marquardt steps
#   leave stuck (Sec. 7.1), and what the cheaper restart settings give up;
# * the failure cases of Fig. 11, briefly: one that the data show, one that they hide.
#
# ## Overview
#
# The fit of `m04` minimises a non-convex objective from a start computed at low resolution; the
# model of `m03` covers isotropic two-lobe materials on a near-planar sample. Two things can go
# wrong: the optimiser ends in a poor local minimum although the model could explain the data
# (restarts help), or no parameters of the model explain the data (nothing helps, but the
# residual says so) or explain them only from the capture's viewpoint (the residual does not say
# so). The workspace's fits (`Workspace.result`, the project's full `fit.reconstruct`) and a few
# per-pixel fits run here show each case.

# %%
import time

import matplotlib.pyplot as plt
import numpy as np

from paper_repro import figures, fit
from paper_repro.capture import readers
from paper_repro.figures import pixel, pixel_plots, walkthrough
from paper_repro.pipeline import Workspace

ws = Workspace.from_env()
cfg = fit.FitConfig()

# %% [markdown]
# ## 1. How much of a pixel's data the fit leaves unexplained
#
# With the data weights $w$ of App. E, the unexplained fraction of pixel $i$ is
#
# $$u_i = \frac{\sum_{j,c} w_{ijc}\,|\hat f_0(\omega_j; p_i, \theta_i)_c - Z_{ijc}|^2}{\sum_{j,c} w_{ijc}\,|Z_{ijc}|^2} .$$
#
# Camera noise alone leaves a small $u$; the per-pixel stage restarts pixels above 2 %
# (Section 3). The final fits of three samples: MIX (within the model), BRUSHED (an anisotropic lobe the model cannot represent)
# and TOWEL (self-shadowing fibres):

# %%
u = {}
for name in ("mix", "brushed", "towel"):
    ds = ws.capture(name)
    u[name] = walkthrough.unexplained(readers.measurements(ds), ws.result(name).theta.values.reshape(-1, 10), ws.monitor(ws.screen(name)))
    print(f"{name:>8}: unexplained fraction median {100 * np.median(u[name]):.2g} %, largest {100 * u[name].max():.2g} %; "
          f"pixels above 2 %: {(u[name] > 0.02).mean():.0%}")

# %% [markdown]
# ## 2. A pixel the model cannot explain: brushed metal
#
# Brushed metal reflects a lobe that is narrow across the brushing and wide along it (the
# simulator scales its roughness by the anisotropy $k$ one way and by $1/k$ the other). Along one
# frequency axis its spectrum then reaches much higher frequencies than along the other (here
# the vertical one: the lobe is narrow in the screen's vertical direction); the model's isotropic
# lobe has a single $\sigma$ and must compromise, and fits neither. The spectra along both axes
# at BRUSHED's median pixel:

# %%
ds, res = ws.capture("brushed"), ws.result("brushed")
emission = ws.monitor(ws.screen("brushed"))
y, x = np.unravel_index(np.argsort(u["brushed"], axis=None)[u["brushed"].size // 2], u["brushed"].shape)
s, k = float(ds.sigma.values[y, x]), float(ds.aniso.values[y, x])
print(f"pixel (row {y}, column {x}): true lobe widths {s * k:.3f} and {s / k:.4f} (anisotropy {k:.1f}); "
      f"fitted isotropic sigma {float(res.sigma.values[y, x]):.3f}; unexplained {100 * u['brushed'][y, x]:.2g} %")

# %% [markdown]
# The pixel's data along both frequency axes against the fit (red; its diffuse and specular parts
# dashed), and the unexplained fraction over the sample (the pixel marked).

# %%
fig, axes = plt.subplots(1, 3, figsize=(15, 4), constrained_layout=True)
theta, point = res.theta.values[y, x].astype(np.float64), readers.sample_points(ds)[y, x]
for ax, axis in zip(axes[:2], ("x", "y")):
    fitted = pixel.model_slice(theta, point, readers.setup_of(ds), emission, axis=axis)
    pixel_plots.plot_spectrum(ax, pixel.data_slice(ds, y, x, axis), fitted, pixel.noise_floor(ds), axis=axis, title=f"BRUSHED: spectrum along $\\omega_{axis}$")
axes[0].legend(fontsize=7, loc="lower left")
im = axes[2].imshow(u["brushed"], cmap="magma", vmin=0)
axes[2].plot(x, y, "s", mfc="none", mec="c", ms=8)
axes[2].set(title="BRUSHED: unexplained fraction $u$", xticks=[], yticks=[])
fig.colorbar(im, ax=axes[2], shrink=0.8)
figures.save(fig, "m05_brushed")

# %% [markdown]
# ## 3. What the restarts do (Sec. 7.1)
#
# Levenberg-Marquardt only follows the local slope. A narrow lobe that the coarse stages put in
# the wrong place on the screen gives it nothing to follow, and a pixel can end with a lobe traded
# for diffuse albedo. The per-pixel stage (`fit.fit_pixels`) therefore flags the pixels that leave
# more than 2 % of their data unexplained and restarts them from grid searches of the normal
# (`lm.search_normals`, refined for near-mirror lobes by `lm.refine_normals`) and of the lobe's
# shape (`lm.search_lobe`), keeping whatever ends lower, and searches the lobe where $a_d$ exceeds
# a white diffuser's: that much is `paper-repro fit --basic-restarts` (`walkthrough.basic_restarts`).
# The defaults add a flag for pixels that cost over 30 times the median pixel, searches around
# the flat normal, a lobe search for pixels above 0.2 %, and starts from the neighbours' fits.
# MIX again, from the start that the full fit uses (its coupled stages, `walkthrough.coupled_start`):

# %%
ds, emission = ws.capture("mix"), ws.monitor(ws.screen("mix"))
N = ds.sizes["y"]
W = 64 if N >= 64 and N % 64 == 0 else N  # as in m04
m, truth = readers.downsample(readers.measurements(ds), W), walkthrough.truth_at(ds, W)
start = walkthrough.coupled_start(m, emission, cfg)
print(f"MIX at {W} x {W}: start from the coupled stages {fit.stage_plan(W, cfg)[0]} (width, iterations)")

# %% [markdown]
# The per-pixel stage (4 LM iterations, `fit.fit_pixels`) from that start under each setting:
# how many pixels stay above the 2 % flag and above the 0.2 % of the lobe search, and the worst.

# %%
settings = {"no restarts (LM only)": walkthrough.no_restarts(cfg), "basic restarts": walkthrough.basic_restarts(cfg), "default restarts": cfg}
fits, frac = {}, {}
for name, c in settings.items():
    t = time.perf_counter()
    fits[name] = fit.fit_pixels(m, start, cfg.high_res[1], emission, c)
    frac[name] = walkthrough.unexplained(m, fits[name], emission, cfg)
    print(f"{name:<22}: {(frac[name] > 0.02).sum():3d} pixels above 2 %, {(frac[name] > 0.002).sum():3d} above 0.2 %, "
          f"largest {100 * frac[name].max():.2g} %   ({time.perf_counter() - t:.1f} s elapsed)")

# %% [markdown]
# The errors of the three fits against the truth over the pixels that the LM alone leaves stuck
# above 2 % (normal angle in degrees, median relative albedo errors, median $|\Delta\log\sigma|$):

# %%
stuck = frac["no restarts (LM only)"] > 0.02
print(f"{stuck.sum()} stuck pixels of {stuck.size} ({W} x {W})")
print(walkthrough.METRICS_HEADER)
for name in settings:
    print(walkthrough.metrics_row(name, walkthrough.stage_maps(fits[name], m, W), truth, valid=stuck))

# %% [markdown]
# The worst stuck pixel: its data along the horizontal frequency axis against the LM-only fit and
# the fit after the default restarts, and where the stuck pixels are.

# %%
y, x = np.unravel_index(np.argmax(frac["no restarts (LM only)"]), stuck.shape)
fig, axes = plt.subplots(1, 3, figsize=(15, 4), constrained_layout=True)
for ax, name in zip(axes[:2], ("no restarts (LM only)", "default restarts")):
    th = fits[name].reshape(W, W, -1)[y, x].astype(np.float64)
    pixel_plots.plot_spectrum(ax, walkthrough.data_slice_of(m, y, x), pixel.model_slice(th, m.points[y, x], m.setup, emission), title=f"{name}: {frac[name][y, x]:.1%} unexplained")
axes[0].legend(fontsize=7, loc="lower left")
axes[2].imshow(np.log10(np.maximum(frac["no restarts (LM only)"], 1e-6)), cmap="magma")
axes[2].plot(x, y, "s", mfc="none", mec="c", ms=8)
axes[2].set(title=r"LM only: $\log_{10} u$", xticks=[], yticks=[])
figures.save(fig, "m05_restarts")

# %% [markdown]
# ## 4. The failure cases of Fig. 11
#
# Sec. 8.2 shows two materials outside the model. The relit renderings of the workspace's fits
# against simulated photographs under new lights (PSNR, worst of three lights per view) tell
# them apart:
#
# * BRUSHED leaves a quarter of its data unexplained (Section 1): the failure is visible in the
#   data, and its renderings are poor from every view;
# * TOWEL is explained almost perfectly from the capture view: the darkening that its fibres'
#   self-shadowing causes is absorbed by the model's parameters (in the paper "mistaken for
#   specularity"), so neither the residual nor the capture view's rendering shows a problem.
#   Only the new views show that the fit does not generalise.

# %%
for name in ("brushed", "towel"):
    psnr = ws.metrics(name)["relight_psnr_db"]
    print(f"{name:>8}: unexplained median {100 * np.median(u[name]):.2g} %; relit PSNR " + ", ".join(f"{v} {p['min']:.1f} dB" for v, p in psnr.items()))
towel, towel_fit = ws.capture("towel"), ws.result("towel")
print(f"   towel: true specular albedo {towel.a_s.values.max():.2f}; fitted above 0.05 on {(towel_fit.a_s.values.mean(-1) > 0.05).mean():.0%} of the pixels")
