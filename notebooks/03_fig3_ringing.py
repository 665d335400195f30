# %% [markdown]
# # Figure 3: the measurements are not a reflectance function by themselves
#
# The photos give Fourier coefficients $Z(\omega) = \int f_0(x)\,e^{-i\omega^\top x}\,dx$ of the
# windowed reflectance function (Eq. 5) at a few integer frequencies only. Integer frequencies
# are periodic over the screen's width $2\pi$, so one can read the samples as Fourier-series
# coefficients and sum them (Sec. 4.4):
#
# $$\tilde f(x) = \frac{1}{(2\pi)^2}\sum_{\omega\in\Omega\cup-\Omega} Z(\omega)\,e^{i\omega^\top x},
# \qquad Z(-\omega) = \overline{Z(\omega)} .$$
#
# The captured set (0-4, 6, 10, 20, 40 on the axes and diagonals) leaves most of the spectrum
# out, so this *truncated Fourier sum* rings, and goes negative, where the model fit to the same
# data is a clean non-negative lobe.
#
# Along one axis the samples $Z(\Omega_x, 0)$ are the 1-D transform of the projection
# $\bar f_0(x_1) = \int f_0(x_1, x_2)\,dx_2$ (projection-slice theorem), so the horizontal
# frequencies alone describe the lobe's profile across the screen:
# $\tilde{\bar f}(x_1) = \frac{1}{2\pi}\sum_k Z(k, 0)\,e^{ikx_1}$. The first panel compares that
# with the fitted model's projection; the second sums all 33 captured frequencies in 2-D on the
# horizontal line through the lobe's peak $x^*$ and compares it with the model's $f_0$ there.
# The point is P1 of Fig. 2 (glossy on a diffuse base).

# %%
import matplotlib.pyplot as plt
import numpy as np

from paper_repro import figures
from paper_repro.capture.readers import measurements, sample_points, setup_of
from paper_repro.figures import pixel
from paper_repro.pipeline import Workspace

ws = Workspace.from_env()
ds, res = ws.capture("mix"), ws.result("mix")
emission = ws.monitor(ws.screen("mix"))
setup, points = setup_of(ds), sample_points(ds)
y, x = pixel.select_points(ds.a_d.values, ds.a_s.values, ds.sigma.values)["P1"]
p, theta = points[y, x], res.theta.values[y, x].astype(np.float64)

# %% [markdown]
# ## The horizontal-axis data, summed, against the fit
# Blue: the truncated sum of the measured coefficients (held-out frequencies excluded, as in the
# fit). Red: the fitted model's projection $\bar f_0$, by quadrature of Eq. (9). Dashed red: the
# *model's* spectrum at the same frequencies, summed the same way: it reproduces the blue curve,
# so the ringing is the truncation, not noise. Means over the colour channels. In 2-D (right)
# the 33 samples cover a far smaller part of a narrow lobe's spectrum, and the sum also loses
# most of the peak.

# %%
x1 = np.linspace(-np.pi, np.pi, 801)
data = pixel.data_slice(ds, y, x, "x")
used = ~data.held_out
blue = pixel.inverse_ft_axis(data.Z[used], data.k[used], x1).mean(-1)
_, red, red_d, red_s = pixel.projection(theta, p, setup, emission, x1)
red = red.mean(-1)
fit_at_k = pixel.model_slice(theta, p, setup, emission, k=data.k[used])
low = pixel.inverse_ft_axis(fit_at_k.total, data.k[used], x1).mean(-1)

# 2-D: all captured frequencies, on the horizontal line through the specular peak
m = measurements(ds)
xstar = pixel.lobe_peak(theta, p, setup)
line = np.stack([x1, np.full_like(x1, xstar[1])], -1)
blue2 = pixel.inverse_ft(m.Z[y, x], m.frequencies, line).mean(-1)
_, red2, _, _ = pixel.primal_line(theta, p, setup, emission, x1, xstar[1])
red2 = red2.mean(-1)

fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13, 4.2), constrained_layout=True)
ax.plot(x1, blue, "C0", lw=1.6, label="inverse FT of data")
ax.plot(x1, red, "C3", lw=2, label="our model fit")
ax.plot(x1, low, "C3--", lw=0.9, label="model, same frequencies")
ax.axhline(0, color="k", lw=0.5)
ax.set(xlabel="screen position $x_1$", ylabel=r"intensity $\bar f_0(x_1) = \int f_0\,dx_2$", xlim=(-np.pi, np.pi),
       title="horizontal frequencies: the lobe's profile")
ax.legend()
ax2.plot(x1, blue2, "C0", lw=1.6, label="inverse FT of data (33 frequencies, 2-D)")
ax2.plot(x1, red2, "C3", lw=2, label="our model fit")
ax2.axhline(0, color="k", lw=0.5)
ax2.set(xlabel="screen position $x_1$", ylabel=r"intensity $f_0(x_1, x_2^*)$", xlim=(-np.pi, np.pi),
        title=f"slice through the lobe's peak, $x_2^* = {xstar[1]:.2f}$")
ax2.legend()
figures.save(fig, "03_fig3_ringing")

# %% [markdown]
# ## How much it rings
# The depth of the negative lobes of the data's truncated sum, relative to its peak, against
# the fit's minimum (a sum of Gaussians times a positive affine factor: never negative), and how
# far the data's sum and the model's sum at the same frequencies differ.

# %%
print(f"fitted sigma = {float(res.sigma.values[y, x]):.2g}")
print(f"data's inverse FT: peak {blue.max():.3g}, deepest negative lobe {blue.min() / blue.max():.1%} of the peak")
print(f"model fit: peak {red.max():.3g}, minimum {red.min() / red.max():.1%} of the peak")
print(f"data vs model through the same truncation: RMS difference {np.sqrt(np.mean((blue - low) ** 2)) / low.max():.1%} of the peak")
print(f"2-D sum of all 33 frequencies on the peak's line: peak {blue2.max():.3g}, the model's {red2.max():.3g}")
