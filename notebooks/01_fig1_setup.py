# %% [markdown]
# # Figure 1: the setup, and a photograph against a rendering
#
# The capture setup (Sec. 4.1, Sec. 8) is a screen and a camera, nothing moving: an LCD tilted by
# about 45 degrees faces the sample, and the camera looks at the sample from the opposite side,
# roughly in the mirror direction. A screen point $x$ (2-D screen coordinates, half-width $\pi$)
# sits at the world position (Eq. 2)
#
# $$X(x) = T x + t,\qquad T \in \mathbb R^{3\times2},\ T^\top T = I,$$
#
# and each camera pixel sees one surface point $p$ on the sample plane $z = 0$. The screen shows
# windowed sinusoids (Sec. 4.3); every pixel integrates the pattern against its reflectance lobe
# over the screen (Fig. 5).
#
# Right half of the figure: a simulated photograph of MIX under a light the capture never used
# (a white disk on the screen, Fig. 9's relighting photos), next to the rendering of the fitted
# maps under the same disk (Sec. 5.3: two Blinn lobes, Schlick Fresnel), both in sRGB with the
# same exposure.

# %%
import matplotlib.pyplot as plt
import numpy as np
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from paper_repro import figures, render
from paper_repro.capture.setup import desktop
from paper_repro.pipeline import Workspace

setup = desktop()
ws = Workspace.from_env()
ds = ws.capture("mix")
renders = ws.renders("mix")
view = list(ds.attrs["views"]).index("capture")
light = 0  # the first relighting disk
disk = ds.attrs["lights"][light]  # centre x, y and radius in screen units

# %% [markdown]
# ## The geometry in 3-D (metres)
# The screen rectangle with its frame ($t$ and the columns of $T$), the disk light of the
# relighting photo on it, the camera $E$, the sample square, the camera's rays to the sample's
# corners and centre, the mirror ray from the sample centre to the screen, and a few rays of
# light from screen points to the sample centre.

# %%
mpu = setup.meters_per_unit
hx, hy = setup.half_extent
half = 0.5 * float(ds.attrs["sample_size_units"])
W = lambda x: setup.to_world(np.asarray(x, np.float64)) * mpu
corners = W([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]])
sample = np.array([[-half, -half, 0], [half, -half, 0], [half, half, 0], [-half, half, 0], [-half, -half, 0]]) * mpu
E, t, centre = setup.E * mpu, setup.t * mpu, np.zeros(3)

fig = plt.figure(figsize=(16, 5.2), constrained_layout=True)
gs = fig.add_gridspec(1, 3, width_ratios=[1.3, 1, 1])
ax = fig.add_subplot(gs[0], projection="3d")
ax.plot(*corners.T, "k-", lw=1.5)
ax.add_collection3d(Poly3DCollection([corners[:4]], facecolor="0.8", alpha=0.35, edgecolor="none"))
phi = np.linspace(0, 2 * np.pi, 60)
ax.plot(*W(np.c_[disk[0] + disk[2] * np.cos(phi), disk[1] + disk[2] * np.sin(phi)]).T, color="gold", lw=2, label="disk light")
for col, c in ((0, "C3"), (1, "C2")):
    ax.quiver(*t, *(setup.T[:, col] * 0.12), color=c, lw=1.5, arrow_length_ratio=0.25)
ax.quiver(*t, *(setup.screen_normal * 0.12), color="C0", lw=1.5, arrow_length_ratio=0.25)
ax.text(*(t + setup.T[:, 0] * 0.14), "$T_{:,1}$", color="C3")
ax.text(*(t + setup.T[:, 1] * 0.14), "$T_{:,2}$", color="C2")
ax.text(*(t + setup.screen_normal * 0.14), "$n_s$", color="C0")
ax.text(*t, " $t$")
ax.add_collection3d(Poly3DCollection([sample[:4]], facecolor="C1", alpha=0.5, edgecolor="C1"))
ax.plot(*sample.T, "C1-", lw=2, label="sample")
ax.scatter(*E, color="k", s=30)
ax.text(*E, "  camera $E$")
for q in [*sample[:4], centre]:
    ax.plot(*np.c_[E, q], color="0.5", lw=0.7)
# mirror ray from the sample centre (flat normal) up to the screen plane
r = np.array([0.0, -setup.view_direction(np.zeros(3))[1], setup.view_direction(np.zeros(3))[2]])
d = float(np.dot(-setup.t, setup.screen_normal)) / float(-np.dot(r, setup.screen_normal))  # d(p) / (-r . n_s)
ax.plot(*np.c_[centre, r * d * mpu], "C3--", lw=1.2, label="mirror ray")
for x in ([-2.2, 1.0], [2.2, -0.8], [0.0, 1.4], [-1.0, -1.2]):
    ax.plot(*np.c_[W(x), centre], color="gold", lw=0.8, alpha=0.8)
ax.set(xlabel="x (m)", ylabel="y (m)", zlabel="z (m)", title="setup: screen, camera, sample")
ax.set_box_aspect((np.ptp(corners[:, 0]), np.ptp([corners[:, 1].max(), E[1]]), np.ptp([0, corners[:, 2].max(), E[2]])))
ax.view_init(elev=22, azim=-62)
ax.legend(loc="upper left", fontsize=8)

photo = ds.relight.values[view, light]
fit = renders["fresnel"][view, light]
exposure = 0.3 / float(np.median(photo))  # the diffuse paper mid-grey; highlights clip, as in a photo
for k, (img, title) in enumerate([(photo, "photograph (simulated), new light"), (fit, "rendering of the fit, same light")]):
    a = fig.add_subplot(gs[k + 1])
    a.imshow(render.to_srgb(img, exposure), interpolation="nearest")
    a.set(title=title, xticks=[], yticks=[])
figures.save(fig, "01_fig1_setup")

# %% [markdown]
# ## How close the rendering is
# PSNR of the rendering against the photograph (peak: the photograph's maximum), for this light
# and the capture's view; `paper_repro.evaluate.psnr_table` has all lights and views.

# %%
print(f"screen {2 * hx * mpu:.2f} m x {2 * hy * mpu:.2f} m, camera {np.linalg.norm(E):.2f} m from the sample centre")
print(f"PSNR, capture view, disk light {light}: {render.psnr(fit, photo):.1f} dB")
