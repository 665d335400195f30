# %% [markdown]
# # Method 3: the model
#
# ## What you will learn
#
# * how the Lambertian lobe over the screen becomes three Gaussians times an affine factor
#   (Sec. 5.1, App. B);
# * what the two specular Gaussians and the kurtosis $\gamma$ do to the lobe and its spectrum
#   (Sec. 5.2, App. C);
# * how a lobe defined in the half-vector plane is mapped onto the screen by one affine map, and
#   where that approximation holds (App. C);
# * that the closed-form transform of the whole model (Eq. 10-12) agrees with brute-force
#   numerical integration of its primal form (Eq. 9), at a fraction of the cost (Sec. 6).
#
# ## Overview
#
# `m02` turned photos into measurements $Z_j(p) = \int f_0(x; p)\,e^{-i\omega_j^\top x}\,dx$. The
# model predicts them. Per pixel it writes the windowed reflectance function as
#
# $$f_0(x) = \Big[a_d\,A(x) \sum_{k=1}^{3} N_{D,k}(x) + a_s \sum_{l=1}^{2} N_{S,l}(x)\Big]\,N_W(x)\,N_E(x)
# \qquad \text{(Eq. 9)},$$
#
# a sum of Gaussians (one of them times an affine function) multiplied by the Gaussian window
# and emission. Products of Gaussians are Gaussians and their Fourier transforms are closed-form,
# so $\hat f_0(\omega)$ needs no numerical integration. The unknowns per pixel are $a_d$ and
# $a_s$ (RGB), the glossiness $\sigma$, the kurtosis $\gamma$ and the normal $n$ (10 numbers,
# `model.UNKNOWNS`). This notebook runs in double precision, for the comparison of Section 4.

# %%
import time

import jax

jax.config.update("jax_enable_x64", True)  # the quadrature comparison below in float64 (the fit itself runs in float32)

import matplotlib.pyplot as plt
import numpy as np

from paper_repro import figures, model
from paper_repro.figures import walkthrough
from paper_repro.capture import patterns
from paper_repro.model import diffuse, quadrature
from paper_repro.model.emission import MonitorEmission
from paper_repro.capture.setup import desktop

setup, emission = desktop(), MonitorEmission()
p = np.array([0.3, -0.2, 0.0])  # a point right of and below the sample centre
theta = model.pack([0.5, 0.4, 0.3], [0.6, 0.6, 0.6], sigma=0.08, gamma=1.8, n_xy=[0.05, 0.04])
n = np.asarray(model.unpack(theta)[4])
print(f"unknowns {model.UNKNOWNS}\ntheta = {np.round(theta, 3)}")

# %% [markdown]
# ## 1. The diffuse lobe as three Gaussians (Sec. 5.1, App. B)
#
# A Lambertian point reflects, per unit screen area, the screen light weighted by
#
# $$\rho_d(x; p, n) = \frac{d(p)}{\pi D(x; p)^4}\,\big[n^\top T x + n^\top (t - p)\big] \qquad \text{(Eq. 7)},$$
#
# $D$ the distance from $p$ to $X(x)$. The bracket is affine in $x$: the factor
# $A(x) = \frac{d}{\pi}[n^\top T x + n^\top(t - p)]$. The bell $1/D^4$ is, after scaling by $d$
# and shifting to the foot point $x_0$, the prototype $U(r) = 1/(r^2 + 1)^2$, which App. B
# approximates by three zero-mean Gaussians:
#
# $$U(x) \approx \sum_{k=1}^{3} \alpha_k\,\mathcal N(x; 0, s_k^2 I), \qquad
# \frac{1}{D^4} \approx \sum_k N_{D,k}(x) \qquad \text{(Eq. 8)}.$$

# %%
r = np.linspace(0, 4, 401)
U, mog = diffuse.prototype(r**2), diffuse.mixture(r**2)
print(f"App. B: alpha = {diffuse.APPENDIX_B_ALPHA}, s = {diffuse.APPENDIX_B_S}; largest |mixture - U| on r in [0, 4]: {np.abs(mog - U).max():.4f} (U(0) = 1)")
hx, hy = setup.half_extent
X = np.stack(np.meshgrid(np.linspace(-hx, hx, 385), np.linspace(-hy, hy, 217)), -1)
exact, approx = walkthrough.diffuse_lobe(X, p, n, setup)
print(f"over the screen at p: largest |A sum N_D - rho_d| = {np.abs(approx - exact).max() / exact.max():.2%} of the peak; "
      f"integrals differ by {approx.sum() / exact.sum() - 1:+.2%}")

# %% [markdown]
# ## 2. Two specular Gaussians: glossiness and kurtosis (Sec. 5.2, App. C)
#
# The specular lobe lives in the plane orthogonal to the normal at unit distance, in the
# coordinates $y = B^\top h / (n^\top h)$ of the half vector $h$. It is the average of two
# normalised isotropic Gaussians,
#
# $$\tfrac12\big[\mathcal N(y; 0, \sigma_1^2 I) + \mathcal N(y; 0, \sigma_2^2 I)\big], \qquad
# \sigma_1 = c\sigma/\gamma,\ \sigma_2 = c\sigma\gamma,\ c = \sqrt{2/(\gamma^{-2} + \gamma^2)},$$
#
# whose standard deviation stays $\sigma$ for every $\gamma$. $\gamma = 1$ is one Gaussian;
# larger $\gamma$ gives a pointier peak with heavier tails (higher kurtosis), and a spectrum that
# decays more like a straight line in log-log than a parabola (Fig. 4). The Blinn exponent of
# glossiness $\sigma$ is $\sigma^{-2}$.

# %%
SIGMA = 0.1
for gamma in (1.0, 1.5, 2.5):
    s1, s2 = (float(v) for v in model.specular.kurtosis_widths(SIGMA, gamma))
    print(f"gamma {gamma}: sigma_1 = {s1:.4f}, sigma_2 = {s2:.4f}, sqrt((s1^2 + s2^2)/2) = {np.sqrt((s1**2 + s2**2) / 2):.4f}, "
          f"kurtosis {walkthrough.lobe_kurtosis(gamma):.2f}")
print(f"Blinn exponent of sigma = {SIGMA}: {float(model.specular.blinn_exponent(SIGMA)):.0f}")

# %% [markdown]
# ## 3. The affine map onto the screen (App. C)
#
# Screen point $x$ is seen from $p$ in the direction $\omega_i = (X(x) - p)/D$; with the view
# direction $\omega_o$ it has the half vector $H = \omega_i + \omega_o$ and the coordinates
# $y(x) = B^\top H / (n^\top H)$. At the mirror point $x^*$ (where $h = n$, i.e. the mirror
# direction $r = 2(n^\top\omega_o)n - \omega_o$ meets the screen, at distance $D^*$) the map is
# linearised:
#
# $$y(x) \approx J\,(x - x^*), \qquad J = \frac{B^\top (I - r r^\top)\,T}{2 D^* (n^\top \omega_o)} .$$
#
# Pulled back through this affine map each specular Gaussian stays a Gaussian on the screen,
# with mean $x^*$ and covariance $\sigma_l^2 (J^\top J)^{-1}$: this is what keeps the model
# closed-form. It is accurate while the lobe is narrow compared with the distance to the screen;
# below, the lobe through the exact map against the linearised one, for a glossy and a wide lobe.

# %%
xs = walkthrough.screen_map(theta, p, setup, np.zeros((1, 2)))[2]
grid = np.stack(np.meshgrid(np.linspace(xs[0] - 3, xs[0] + 3, 301), np.linspace(xs[1] - 2, xs[1] + 2, 201)), -1)
y_exact, y_lin, xs, J = walkthrough.screen_map(theta, p, setup, grid)
print(f"mirror point x* = {np.round(xs, 3)}; J = {np.round(J, 4).tolist()}")
lobes = {}
for sigma in (0.03, 0.08, 0.2):
    lobes[sigma] = [walkthrough.lobe_density(np.linalg.norm(y, axis=-1), sigma, 1.8) for y in (y_exact, y_lin)]
    ex, li = lobes[sigma]
    print(f"sigma = {sigma}: linearised lobe against the exact map: relative L2 difference {np.linalg.norm(li - ex) / np.linalg.norm(ex):.1%}")

# %% [markdown]
# Left: App. B's mixture against the prototype $U$. Middle: the specular lobe's radial profile for
# three kurtoses at the same $\sigma$. Right: its transform (log scale): a parabola-like fall for
# one Gaussian, a long straight-ish tail for large $\gamma$.

# %%
fig, axes = plt.subplots(1, 3, figsize=(15, 3.8), constrained_layout=True)
axes[0].plot(r, U, "k", lw=2.5, label=r"$U = 1/(r^2 + 1)^2$")
axes[0].plot(r, mog, "C3--", label="three Gaussians (App. B)")
rr, k = np.linspace(0, 0.5, 400), np.linspace(0, 80, 400)
for gamma in (1.0, 1.5, 2.5):
    axes[1].semilogy(rr, walkthrough.lobe_density(rr, SIGMA, gamma), label=f"gamma {gamma}")
    axes[2].semilogy(k, walkthrough.lobe_transform(k, SIGMA, gamma), label=f"gamma {gamma}")
axes[0].set(xlabel="radius $r = |x - x_0| / d$", title="diffuse prototype")
axes[1].set(xlabel="$|y|$ (half-vector plane)", ylim=(1e-2, None), title=f"specular lobe, sigma = {SIGMA}")
axes[2].set(xlabel="frequency $k$ (half-vector plane)", ylim=(1e-4, 1.1), title="its Fourier transform")
for ax in axes[:2]:
    ax.legend(fontsize=8)
figures.save(fig, "m03_lobes")

# %% [markdown]
# The specular lobe on the screen around $x^*$ (+), at 10, 50 and 90 % of its peak, through the
# exact map (solid) and the affine one (dashed), for $\sigma = 0.08$ (blue) and $\sigma = 0.2$ (red).

# %%
fig, ax = plt.subplots(figsize=(6, 3.8), constrained_layout=True)
ext = [grid[0, 0, 0], grid[0, -1, 0], grid[0, 0, 1], grid[-1, 0, 1]]
for sigma, c in ((0.08, "C0"), (0.2, "C3")):
    for img, ls in zip(lobes[sigma], ("-", "--")):
        ax.contour(img / img.max(), levels=[0.1, 0.5, 0.9], colors=c, linestyles=ls, extent=ext, origin="lower")
ax.plot(*xs, "k+")
ax.set(xlabel="screen $x_1$", ylabel="screen $x_2$", aspect="equal", title="specular lobes on the screen")
figures.save(fig, "m03_affine_map")

# %% [markdown]
# ## 4. The closed-form transform against brute force (Sec. 6)
#
# With every factor of Eq. (9) a Gaussian (or an affine function times one), the transform is
#
# $$\hat f_0(\omega) = a_d \sum_k \mathcal F\big[A\,N_{D,k} N_W N_E\big](\omega) + a_s \sum_l \mathcal F\big[N_{S,l} N_W N_E\big](\omega)
# \qquad \text{(Eq. 10-12)},$$
#
# the products by Gaussian algebra and the affine factor by the rule
# $\mathcal F[(a^\top x + b) g] = (b + i\,a^\top \nabla_\omega)\,\hat g$ (`gaussians.affine_fourier`).
# `model.spectrum` evaluates it for all 33 capture frequencies at once; `quadrature.adaptive_spectrum`
# integrates the primal $f_0$ of Eq. (9) numerically, term by term on grids laid along each
# Gaussian's axes. Both use the same approximations (Sections 1 and 3), so they must agree to
# the quadrature's precision.

# %%
omega = patterns.capture_frequencies()
walkthrough.closed_form_spectrum(theta, p, setup, omega, emission)  # compile once
t0 = time.perf_counter()
closed = walkthrough.closed_form_spectrum(theta, p, setup, omega, emission)
t1 = time.perf_counter()
brute = np.asarray(quadrature.adaptive_spectrum(theta, p, setup, omega, emission))
t2 = time.perf_counter()
err = np.abs(closed - brute).max() / np.abs(brute).max()
print(f"closed form: {1e3 * (t1 - t0):.1f} ms elapsed; quadrature: {t2 - t1:.1f} s elapsed (both for {len(omega)} frequencies x 3 colours)")
print(f"largest difference relative to the largest coefficient below 1e-12: {err < 1e-12}")

# %% [markdown]
# Left: the pixel's spectrum at the 33 capture frequencies both ways. Right: their difference per
# frequency, relative to the largest coefficient.

# %%
fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 3.8), constrained_layout=True)
j = np.arange(len(omega))
ax.semilogy(j, np.abs(brute).mean(-1), "ko", ms=5, label="quadrature of Eq. (9)")
ax.semilogy(j, np.abs(closed).mean(-1), "C3.", label="closed form, Eq. (10-12)")
ax.set(xlabel="frequency index (DC, then x axis, y axis, diagonals)", ylabel=r"$|\hat f_0|$ (mean over colour)", ylim=(1e-20, 2),
       title="one pixel's spectrum (quadrature's rounding floor near 1e-17)")
ax.legend(fontsize=8)
ax2.semilogy(j, np.maximum(np.abs(closed - brute).max(-1) / np.abs(brute).max(), 1e-18), "C0o", ms=4)
ax2.set(xlabel="frequency index", ylabel="|closed - quadrature| / max |Z|", title=f"difference (largest {err:.1e})")
figures.save(fig, "m03_closed_form")
