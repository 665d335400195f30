# %% [markdown]
# # Method 4: the fit
#
# ## What you will learn
#
# * how the fit starts: App. D's closed-form initial guess from two measurements per pixel;
# * what the objective of the maximum a posteriori fit is (Sec. 7, App. E), and what its point
#   priors and smoothness priors change in a coupled low-resolution stage;
# * how Sec. 7.2's data-dependent upsampling carries a solution to a finer resolution;
# * what the final independent per-pixel stage adds, with the error of the maps against the
#   simulator's truth after every step.
#
# ## Overview
#
# The fit recovers, for every pixel, the 10 unknowns of `m03` ($a_d$, $a_s$, $\sigma$, $\gamma$,
# $n$) from its measured spectrum (`m02`). The paper's scheme (Sec. 7.1) is multi-resolution:
# coupled stages at 32, 64 and 128 pixels with smoothness priors, each started from the previous
# one upsampled, then an independent per-pixel stage at 512 and a last upsampling to the data
# resolution. `paper_repro.fit.reconstruct` runs all of it; here the same functions are called one
# at a time, on MIX at 64 x 64 pixels (the capture block-averaged, `readers.downsample`, where the
# workspace is larger; its own size where it is smaller): one coupled stage at half that width,
# the upsampling, the per-pixel stage.

# %%
import time

import numpy as np

from paper_repro import figures, fit
from paper_repro.capture import readers
from paper_repro.figures import panels, walkthrough
from paper_repro.pipeline import Workspace

ws = Workspace.from_env()
ds, emission, cfg = ws.capture("mix"), ws.monitor(ws.screen("mix")), fit.FitConfig()
N = ds.sizes["y"]
W = 64 if N >= 64 and N % 64 == 0 else N  # the fitted resolution
m = readers.downsample(readers.measurements(ds), W)  # block means of the spectra: what a W x W camera measures
w = W // 2  # the coupled stage's width
lo, truth = readers.downsample(m, w), walkthrough.truth_at(ds, W)
print(f"capture {N} x {N}, fitted at {W} x {W}: coupled stage at {w} x {w}, per-pixel stage at {W} x {W}; {m.Z.shape[2]} frequencies")

# %% [markdown]
# ## 1. The initial guess (App. D)
#
# A diffuse lobe's spectrum has faded out by frequency 6 (`m02`), so the measurement at
# $\omega_6 = (6, 6)$ is mostly specular and the rest of the DC mostly diffuse. With a narrow
# reference lobe ($\sigma_0 = 0.03$, $\gamma_0 = 1.03$, $n_0 = (0, 0, 1)$), per colour channel:
#
# $$a_{s,0} = \frac{|Z_{\omega_6}|}{|\hat f_0(\omega_6; p, 0, 1, \sigma_0, \gamma_0, n_0)|}, \qquad
# a_{d,0} = \frac{Z_0 - |Z_{\omega_6}|}{\hat f_0(0; p, 1, 0, \sigma_0, \gamma_0, n_0)} .$$
#
# The errors below are against the true maps: normal angle (degrees, median and 95th
# percentile), median relative error of $a_d$ and of $a_s$ (the latter where the truth has a
# visible lobe), median $|\Delta\log\sigma|$. A stage below $W$ is scored with each of its pixels
# repeated to $W \times W$.

# %%
t = time.perf_counter()
theta0 = walkthrough.initial_guess(lo, emission, cfg)
print(f"App. D at {w} x {w}: {time.perf_counter() - t:.1f} s elapsed")
stages = {"initial guess": walkthrough.stage_maps(theta0, lo, W)}
print(walkthrough.METRICS_HEADER)
print(walkthrough.metrics_row(f"initial guess ({w} x {w})", stages["initial guess"], truth))

# %% [markdown]
# ## 2. A coupled stage, with and without its priors (Sec. 7, 7.1, App. E)
#
# The fit minimises, over all pixels' unknowns $\theta$ at once,
#
# $$C(\theta) = \sum_{i,j,c} w_{ijc}\,\big|\hat f_0(\omega_j; p_i, \theta_i)_c - Z_{ijc}\big|^2
# + \sum_{i,k} \Big(\frac{\theta_{ik} - \mu_k}{\nu_k}\Big)^2 + \|R\,\theta\|^2 .$$
#
# The data term has weight $w = 160^2$ (on a scale where a white diffuser's DC is 1; 0 for
# saturated measurements). The *point priors* $(\mu_k, \nu_k)$ of App. E keep every unknown
# plausible: $a_d \sim (0, 1)$, $a_s \sim (0, 0.5)$, $\log\sigma \sim (-3, 1)$,
# $\log(\gamma - 1) \sim (-1, 0.5)$, tangent normal $\sim (0, 0.1)$. In the coupled stages the
# *smoothness priors* $R$ add finite differences of the albedos (weighted by
# $\frac12 / |\partial|$ of the DC image divided by a white diffuser's, so that edges in the data
# relax them), of $\log\sigma$ and $\log(\gamma-1)$, and the curl of the normal field divided by
# 0.01 (a height field's normals have none), all relaxed by $32/w$ at width $w$ (at $w = 16$,
# the small test workspace, that doubles them). Levenberg-Marquardt steps (12 here, as in the
# paper's first stage) solve the coupled system by preconditioned conjugate gradients.
# `walkthrough.without_priors` switches the point priors (1000 times wider) or the smoothness
# terms (weights 0) off.

# %%
variants = {"priors on": cfg, "point priors off": walkthrough.without_priors(cfg, point=True),
            "smoothness off": walkthrough.without_priors(cfg, smoothness=True), "all priors off": walkthrough.without_priors(cfg, point=True, smoothness=True)}
coupled = {}
print(walkthrough.METRICS_HEADER)
for name, c in variants.items():
    t = time.perf_counter()
    coupled[name], _ = fit.fit_coupled(lo, theta0, cfg.stages[0][1], emission, c)
    print(walkthrough.metrics_row(f"coupled {w} x {w}, {name}", walkthrough.stage_maps(coupled[name], lo, W), truth)
          + f"   ({time.perf_counter() - t:.1f} s elapsed)")
stages["coupled, priors on"], stages["coupled, all priors off"] = (walkthrough.stage_maps(coupled[k], lo, W) for k in ("priors on", "all priors off"))

# %% [markdown]
# At this coarse stage the smoothness priors trade the sharp features (MIX's steep slopes: the
# normals' 95th percentile) for a smoother solution; whether that pays off shows only after the
# next stages (Section 4).
#
# ## 3. Upsampling (Sec. 7.2)
#
# The coarse solution $U^{lo}$ is carried to the finer grid with the help of the finer data: each
# fine pixel $I$ explains its data vector as a (nearly convex) combination of the data of the
# $5 \times 5$ coarse pixels $q(I)$ around it,
#
# $$w^* = \operatorname*{argmin}_{w \ge 0}\ \Big\| Z^{hi}_I - \sum_{m \in q(I)} w_m Z^{lo}_m \Big\|^2
# \ \ (\textstyle\sum_m w_m \approx 1), \qquad U^{hi}_I = \sum_{m\in q(I)} w^*_m U^{lo}_m
# \qquad \text{(Eq. 13)},$$
#
# and takes the same combination of their solutions: a fine pixel on the bright side of an edge
# takes the bright coarse pixel's solution, where repeating the coarse pixel would blur the edge.

# %%
t = time.perf_counter()
theta_up = fit.upsample_theta(lo, coupled["priors on"], m, cfg)
print(f"upsampling {w} -> {W}: {time.perf_counter() - t:.1f} s elapsed")
stages["upsampled (Sec. 7.2)"] = walkthrough.stage_maps(theta_up, m, W)
print(walkthrough.METRICS_HEADER)
print(walkthrough.metrics_row("each coarse pixel repeated", stages["coupled, priors on"], truth))
print(walkthrough.metrics_row("upsampled with the data (Eq. 13)", stages["upsampled (Sec. 7.2)"], truth))

# %% [markdown]
# ## 4. The per-pixel stage (Sec. 7.1)
#
# At the finest stage every pixel is fitted on its own: the same objective without $R$, a
# 10 x 10 Levenberg-Marquardt system per pixel, 4 iterations. Pixels that then leave more than
# 2 % of their data unexplained (or cost far more than the median pixel) are restarted from
# searches of the normal and of the lobe's shape (`m05`). The same stage started from the
# coupled stage fitted without any priors shows how much of the end result the coarse stage's
# priors decide.

# %%
t = time.perf_counter()
final = fit.fit_pixels(m, theta_up, cfg.high_res[1], emission, cfg)
print(f"per-pixel stage at {W} x {W}: {time.perf_counter() - t:.1f} s elapsed")
final_off = fit.fit_pixels(m, fit.upsample_theta(lo, coupled["all priors off"], m, cfg), cfg.high_res[1], emission, cfg)
stages["per-pixel stage"] = walkthrough.stage_maps(final, m, W)
print(walkthrough.METRICS_HEADER)
print(walkthrough.metrics_row("final, coupled priors on", stages["per-pixel stage"], truth))
print(walkthrough.metrics_row("final, coupled priors off", walkthrough.stage_maps(final_off, m, W), truth))

# %% [markdown]
# ## The maps after each step
# Rows: the truth, then each step (a coarse stage drawn at its own resolution). Columns as in
# Fig. 7: diffuse and specular albedo, glossiness $1/\sigma$, kurtosis $\gamma$, normals
# (exaggerated twice).

# %%
truth_maps = panels.maps_of(truth)
ranges = panels.map_ranges(truth_maps, *stages.values())
rows = [panels.map_row(truth_maps, ranges)] + [panels.map_row(s, ranges, titles=False) for s in stages.values()]
fig = panels.grid(rows, row_labels=["truth", *stages], size=1.9, column_colorbars=True)
figures.save(fig, "m04_fit_stages")
