# %% [markdown]
# # Appendix B: the diffuse lobe as three Gaussians
#
# A Lambertian point lit by the screen reflects, per unit screen area, the lobe of Eq. (7):
#
# $$\rho_d(x; p, n) = \frac{d(p)}{\pi D(x; p)^4}\,[n^\top T x + n^\top(t - p)].$$
#
# The bell $1/D^4$ is the prototype $U(x) = 1/(x^\top x + 1)^2$, scaled by the distance $d$
# and centred on the foot point $x_0$. The paper approximates $U$ by three zero-mean
# Gaussians, so that the whole diffuse term has a closed-form Fourier transform (Eq. 12).
# Here the project fits those three Gaussians itself and compares with App. B's constants.

# %%
import matplotlib.pyplot as plt
import numpy as np

from paper_repro import figures
from paper_repro.model import diffuse

alpha, s = diffuse.fit_prototype()
paper_alpha, paper_s = np.array(diffuse.APPENDIX_B_ALPHA), np.array(diffuse.APPENDIX_B_S)

# %% [markdown]
# ## The recovered constants next to the paper's
# Least squares on the radial profile $r \in [0, 10]$, normalised Gaussians
# $\alpha_k \mathcal N(x; 0, s_k^2 I)$.

# %%
print(f"{'k':>2} {'alpha (ours)':>13} {'alpha (paper)':>14} {'s (ours)':>9} {'s (paper)':>10}")
for k in range(3):
    print(f"{k + 1:>2} {alpha[k]:13.4f} {paper_alpha[k]:14.4f} {s[k]:9.4f} {paper_s[k]:10.4f}")
print(f"largest relative difference: {np.max(np.abs(np.r_[alpha / paper_alpha, s / paper_s] - 1)):.1%}")
print(f"U(0) = {diffuse.mixture(0.0, alpha, s):.4f} (ours), {diffuse.mixture(0.0):.4f} (paper's constants)")

# %% [markdown]
# ## The fit over the radius

# %%
r = np.linspace(0, 4, 400)
U = diffuse.prototype(r**2)
fig, (ax, ax_err) = plt.subplots(1, 2, figsize=(10, 3.6))
ax.plot(r, U, "k", lw=2.5, label=r"$U = 1/(r^2 + 1)^2$")
ax.plot(r, diffuse.mixture(r**2, alpha, s), "C3--", label="three Gaussians (ours)")
for k in range(3):
    ax.plot(r, alpha[k] * np.exp(-0.5 * r**2 / s[k] ** 2) / (2 * np.pi * s[k] ** 2), "C0:", lw=1)
ax.set(xlabel="radius $r = |x - x_0| / d$", ylabel="value", title="Prototype and mixture (components dotted)")
ax.legend()
ax_err.plot(r, diffuse.mixture(r**2, alpha, s) - U, "C3", label="ours")
ax_err.plot(r, diffuse.mixture(r**2) - U, "C0--", label="paper's constants")
ax_err.axhline(0, color="k", lw=0.5)
ax_err.set(xlabel="radius $r$", ylabel="mixture - U", title="Approximation error")
ax_err.legend()
figures.save(fig, "12_appendix_b_diffuse_fit")

# %%
err = diffuse.mixture(r**2, alpha, s) - U
print(f"max |error| over r in [0, 4]: {np.max(np.abs(err)):.4f} (peak of U is 1)")
