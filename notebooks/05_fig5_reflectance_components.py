# %% [markdown]
# # Figure 5: the reflectance components over the screen
#
# The image formation model (Eq. 9) writes what one pixel sees as the integral over the
# screen of the pattern times
#
# $$f_0(x) = \Big[a_d A(x) \sum_k N_{D,k}(x) + a_s \sum_l N_{S,l}(x)\Big]\, N_W(x)\, N_E(x).$$
#
# This notebook draws each factor for one surface point in screen coordinates (the albedos are
# left out, as in the paper's figure): the window $N_W$, the monitor's emission $N_E$ towards
# the point, the diffuse lobe $A\sum_k N_{D,k}$, the two specular Gaussians
# $\sum_l N_{S,l}$, and the products that enter the integral.

# %%
import matplotlib.pyplot as plt
import numpy as np

from paper_repro import figures, model
from paper_repro.model import specular
from paper_repro.model.emission import MonitorEmission
from paper_repro.capture.patterns import window
from paper_repro.capture.setup import desktop

setup = desktop()
emission = MonitorEmission()
p = np.array([0.3, -0.2, 0.0])  # a point right of and below the sample centre
theta = model.pack([1, 1, 1], [1, 1, 1], sigma=0.08, gamma=1.8, n_xy=[0.05, 0.04])

# %% [markdown]
# ## Each factor, evaluated pointwise on the screen plane
# The physical screen is $x \in [-\pi, \pi] \times [-\pi/a, \pi/a]$ (white frame).

# %%
hx, hy = setup.half_extent
xs, ys = np.linspace(-1.3 * hx, 1.3 * hx, 521), np.linspace(-1.3 * hy, 1.3 * hy, 293)
X = np.stack(np.meshgrid(xs, ys), axis=-1)
x0, d = setup.foot(p)
dif, spec = (np.asarray(v) for v in model.primal_terms(X, theta, p, setup, emission))
N_W = window(X, setup.aspect)
N_E = np.asarray(emission.radiance(X, x0, d))
we = N_W * N_E
diffuse_lobe = dif.sum(-1) / np.where(we > 1e-300, we, np.inf)  # A(x) sum_k N_D,k(x)
specular_lobe = spec.sum(-1) / np.where(we > 1e-300, we, np.inf)  # sum_l N_S,l(x)

panels = [
    ("window $N_W$", N_W),
    ("emission $N_E$ towards $p$", N_E),
    (r"diffuse lobe $A\,\sum_k N_{D,k}$", diffuse_lobe),
    (r"specular lobe $\sum_l N_{S,l}$", specular_lobe),
    (r"diffuse $\times\, N_W N_E$", dif.sum(-1)),
    (r"specular $\times\, N_W N_E$", spec.sum(-1)),
]
fig, axes = plt.subplots(3, 2, figsize=(11, 9.5), constrained_layout=True)
for ax, (title, img) in zip(axes.flat, panels):
    im = ax.imshow(img, extent=[xs[0], xs[-1], ys[0], ys[-1]], origin="lower", cmap="inferno")
    ax.add_patch(plt.Rectangle((-hx, -hy), 2 * hx, 2 * hy, fill=False, ec="w", lw=1))
    ax.set_title(title)
    ax.set_xlabel("screen $x_1$")
    ax.set_ylabel("screen $x_2$")
    fig.colorbar(im, ax=ax, shrink=0.8)
figures.save(fig, "05_fig5_reflectance_components")

# %% [markdown]
# ## Numbers behind the picture
# The specular lobe sits at the mirror point $x^*$; the diffuse lobe is centred near the foot
# point $x_0$ and is much wider. The integral of each component is what the DC photo sees.

# %%
_, _, sigma, gamma, n = model.unpack(theta)
xstar = np.asarray(specular.mirror_point(p, np.asarray(n), setup.view_direction(p), setup.T, setup.t, setup.screen_normal)[0])
cell = (xs[1] - xs[0]) * (ys[1] - ys[0])
print(f"foot point x0 = {np.round(x0, 3)}, distance d = {d:.3f} screen units")
print(f"mirror point x* = {np.round(xstar, 3)}")
print(f"diffuse term integral  = {dif.sum() * cell:.4f}")
print(f"specular term integral = {spec.sum() * cell:.4f}")
