# %% [markdown]
# # Figure 4: one specular lobe against two
#
# The specular lobe of Sec. 5.2 and App. C is the average of two Gaussians with standard
# deviations $c\sigma/\gamma$ and $c\sigma\gamma$, $c = \sqrt{2/(\gamma^{-2} + \gamma^2)}$: the
# kurtosis $\gamma$ makes the lobe pointier with heavier tails at the same overall glossiness
# $\sigma$. A single Gaussian ($\gamma \to 1$) has a log-quadratic magnitude spectrum; layered
# materials show a more log-linear decay, which one lobe cannot follow (Sec. 5.2).
#
# Here the same pixels of PYNCHON (worn glossy plastic; the simulator gives it $\gamma = 2.5$,
# and the fit's own estimate is shown below) are refitted twice with the per-pixel
# Levenberg-Marquardt stage of Sec. 7.1, from the same start (the workspace's fit), with the same
# data, weights and priors (App. E) and the same number of iterations: once with $\gamma$ free
# (two lobes, the default), once with $\log(\gamma - 1)$ frozen at its lower bound
# ($\gamma = 1.001$: one lobe).

# %%
import matplotlib.pyplot as plt
import numpy as np

from paper_repro import figures, model
from paper_repro.capture.readers import sample_points, setup_of
from paper_repro.figures import pixel
from paper_repro.fit import lm
from paper_repro.pipeline import Workspace

ws = Workspace.from_env()
ds, res = ws.capture("pynchon"), ws.result("pynchon")
emission = ws.monitor(ws.screen("pynchon"))
setup, points = setup_of(ds), sample_points(ds)
N = ds.sizes["y"]
pixels = np.unique(np.linspace(0, N * N - 1, 256).round().astype(int))  # 256 pixels spread over the sample
start = res.theta.values.reshape(N * N, -1)[pixels].astype(np.float32)
single = start.copy()
single[:, model.LOG_GAMMA_M1] = lm.BOUNDS[model.LOG_GAMMA_M1][0]

# %% [markdown]
# ## The two fits
# `lm.lm_pixels(..., frozen=(model.LOG_GAMMA_M1,))` holds the kurtosis at the single lobe's value
# and solves for the other nine unknowns exactly as the default fit does.

# %%
ITERATIONS = 10
two = pixel.refit_pixels(ds, emission, pixels, start, ITERATIONS)
one = pixel.refit_pixels(ds, emission, pixels, single, ITERATIONS, frozen=(model.LOG_GAMMA_M1,))
held = {name: pixel.held_out_errors(f.theta, ds, emission, pixels) for name, f in (("one", one), ("two", two))}
gamma_two = np.asarray(model.unpack(two.theta)[3])

# %% [markdown]
# ## Spectra slices and residuals
# Top: three of the pixels (at the 10th, 50th and 90th percentile of the two-lobe fit's
# $\sigma$): measured $|Z|$ on the horizontal frequency axis (black; held-out grey) with the
# one-lobe fit (blue) and the two-lobe fit (red). Bottom: the residual $|Z - \hat Z|$ along the
# same axis, and (right) the distribution over all refitted pixels of the fraction of the data
# energy each fit leaves unexplained.

# %%
sig_two = np.asarray(model.unpack(two.theta)[2])
order = np.argsort(sig_two)
examples = [order[len(order) // 10], order[len(order) // 2], order[9 * len(order) // 10]]
fig, axes = plt.subplots(2, 4, figsize=(17, 7.5), constrained_layout=True)
for col, i in enumerate(examples):
    y, x = divmod(int(pixels[i]), N)
    data = pixel.data_slice(ds, y, x, "x")
    kk = np.where(data.k == 0, 0.5, data.k)
    mag = np.abs(data.Z.mean(-1))
    ax, axr = axes[0, col], axes[1, col]
    for f, colour, label in ((one, "C0", "one lobe"), (two, "C3", "two lobes")):
        ms = pixel.model_slice(f.theta[i].astype(np.float64), points[y, x], setup, emission)
        pos = ms.k > 0
        ax.loglog(ms.k[pos], np.abs(ms.total.mean(-1))[pos], colour, lw=1.8, label=label)
        at = pixel.model_slice(f.theta[i].astype(np.float64), points[y, x], setup, emission, k=data.k)
        r = np.abs((data.Z - at.total).mean(-1))
        axr.loglog(kk[~data.held_out], r[~data.held_out], "o-", color=colour, ms=4, lw=1, label=label)
        axr.loglog(kk[data.held_out], r[data.held_out], "s", color=colour, ms=5, mfc="none", label=f"{label}, held out")
    ax.loglog(kk[~data.held_out], mag[~data.held_out], "ko", ms=4, label="measured")
    ax.loglog(kk[data.held_out], mag[data.held_out], "o", color="0.6", ms=4, label="held out")
    ax.set(xlim=(0.4, 70), ylim=(max(mag.min() / 10, 1e-6), mag.max() * 2), xlabel=r"frequency $\omega_x$ (DC at 0.5)", ylabel="$|Z|$",
           title=f"sigma = {sig_two[i]:.2g}, gamma = {gamma_two[i]:.2g} (two lobes)")
    axr.set(xlim=(0.4, 70), xlabel=r"frequency $\omega_x$ (DC at 0.5)", ylabel=r"residual $|Z - \hat Z|$")
axes[0, 0].legend(fontsize=8, loc="lower left")
axes[1, 0].legend(fontsize=7, loc="upper left")
ax = axes[0, 3]
ax.semilogx(sig_two, gamma_two, ".", color="C3", ms=4)
ax.set(xlabel=r"$\sigma$ (two-lobe fit)", ylabel=r"$\gamma$ (two-lobe fit)", title="kurtosis found by the two-lobe fit")
ax = axes[1, 3]
bins = np.geomspace(max(min(one.unexplained.min(), two.unexplained.min()), 1e-7), max(one.unexplained.max(), two.unexplained.max()), 30)
ax.hist(one.unexplained, bins, color="C0", alpha=0.6, label="one lobe")
ax.hist(two.unexplained, bins, color="C3", alpha=0.6, label="two lobes")
ax.set(xscale="log", xlabel="unexplained fraction of the data", ylabel="pixels", title=f"{len(pixels)} pixels of PYNCHON")
ax.legend()
fig.suptitle("PYNCHON: a single specular lobe (blue) against two (red), same data, same start")
figures.save(fig, "04_fig4_two_lobes")

# %% [markdown]
# ## Numbers
# Medians over the refitted pixels: the weighted data cost of App. E (priors excluded), the
# unexplained fraction, and the held-out frequencies' prediction error relative to the DC
# (the definition of `paper_repro.evaluate`).

# %%
print(f"{len(pixels)} pixels, {ITERATIONS} LM iterations each; two-lobe fit: median gamma = {np.median(gamma_two):.2g} "
      f"(simulated {float(np.median(ds.gamma.values)):.2g})")
for name, f in (("one lobe ", one), ("two lobes", two)):
    key = name.split()[0]
    print(f"{name}: median data cost {np.median(f.data_cost):.2g}, unexplained {np.median(f.unexplained):.2g}, "
          f"held-out error {np.median(held[key]):.2g}")
print(f"two lobes fit better at {np.mean(two.data_cost < one.data_cost):.0%} of the pixels")
