# %% [markdown]
# # Figure 8: the laptop setup (BLUEBOOK)
#
# All datasets but one were lit by a 24-inch IPS desktop screen tilted by about 45 degrees;
# BLUEBOOK was captured with a laptop screen (Sec. 8, Fig. 8). The paper notes a small amount
# of cross-talk between reflectance components unique to this dataset, and suspects the laptop
# panel's spatial emission, which "appears more complex than that of the desktop screen": the
# model assumes a Gaussian emission profile $\tilde N_E$ (Sec. 4.2), calibrated per monitor from
# a white-paper capture (App. A).
#
# Here: the two setups' geometry, the simulated panels' true emission profiles (heavy-tailed,
# the laptop's asymmetric vertically) against the calibrated Gaussians, and BLUEBOOK's fit.

# %%
import matplotlib.pyplot as plt
import numpy as np

from paper_repro import figures
from paper_repro.figures import panels
from paper_repro.capture import setup
from paper_repro.pipeline import CALIBRATION, Workspace
from paper_repro.simulate.display import Display

ws = Workspace.from_env()
screens = {"desktop": setup.desktop(), "laptop": setup.laptop()}
calibrated = {s: ws.monitor(s) for s in screens}
true_display = {s: Display(**ws.capture(CALIBRATION[s]).attrs["display"]) for s in screens}

# %% [markdown]
# ## Geometry and emission
# Left: side view (world $y$-$z$ plane, metres) of screen, camera and sample. Middle and right:
# emitted radiance against the emission direction's tangent $u = (x - x_0)/d$, through the
# peak, each profile divided by its peak value (the calibrated $c_E$ is in camera units). The
# shaded spans are the directions in which the screen is seen from the sample's centre.

# %%
fig, (ax_g, ax_h, ax_v) = plt.subplots(1, 3, figsize=(14, 4), constrained_layout=True)
colours = {"desktop": "C0", "laptop": "C3"}
half_sample = 0.5 * ws.capture("bluebook").attrs["sample_size_units"]
span = {}
for s, st in screens.items():
    m = st.meters_per_unit
    hy = st.half_extent[1]
    ends = np.array([st.t - st.T[:, 1] * hy, st.t + st.T[:, 1] * hy]) * m
    ax_g.plot(ends[:, 1], ends[:, 2], color=colours[s], lw=4, label=f"{s} screen")
    ax_g.plot(*(st.E[1:] * m), "o", color=colours[s], ms=8, label=f"{s} camera")
    for target in (st.t, st.E):
        ax_g.plot([0, target[1] * m], [0, target[2] * m], color=colours[s], lw=0.8, ls=":")
    x0, d = st.foot(np.zeros(3))
    hx = st.half_extent[0]
    span[s] = ((-hx - x0[0]) / d, (hx - x0[0]) / d), ((-hy - x0[1]) / d, (hy - x0[1]) / d)
ax_g.plot([-half_sample * m, half_sample * m], [0, 0], "k", lw=5, label="sample")
ax_g.set(xlabel="y (m)", ylabel="z (m)", title="setups, side view", aspect="equal")
ax_g.legend(fontsize=7, loc="upper center")

u = np.linspace(-2.5, 2.5, 501)
for s in screens:
    em, disp = calibrated[s], true_display[s]
    gauss = lambda ux, uy: np.exp(-0.5 * (ux**2 / em.s_x**2 + (uy - em.m_y) ** 2 / em.s_y**2))
    true = lambda ux, uy: np.asarray(disp.emission(ux, uy)) / disp.c
    ax_h.plot(u, true(u, disp.m_y), color=colours[s], label=f"{s}: simulated panel")
    ax_h.plot(u, gauss(u, em.m_y), color=colours[s], ls="--", label=f"{s}: calibrated Gaussian")
    ax_v.plot(u, true(0.0 * u, u), color=colours[s], label=f"{s}: simulated panel")
    ax_v.plot(u, gauss(0.0 * u, u), color=colours[s], ls="--", label=f"{s}: calibrated Gaussian")
    ax_h.axvspan(*span[s][0], color=colours[s], alpha=0.08)
    ax_v.axvspan(*span[s][1], color=colours[s], alpha=0.08)
ax_h.set(xlabel="horizontal tangent $u_1$", ylabel="relative radiance", title="emission, horizontal slice")
ax_v.set(xlabel="vertical tangent $u_2$", ylabel="relative radiance", title="emission, vertical slice")
ax_h.legend(fontsize=7, loc="upper left")
figures.save(fig, "08_fig8_laptop")

# %% [markdown]
# ## BLUEBOOK's fit and a relit rendering
# Top: the fitted maps (as in Fig. 7). Bottom: photographs under a held-out disk light next to
# renderings of the fit, from the capture view and from the view turned by 180 degrees
# (one exposure per pair, PSNR on the rendering).

# %%
ds, res, renders = ws.capture("bluebook"), ws.result("bluebook"), ws.renders("bluebook")
views = list(ds.attrs["views"])
pairs = []
for view in ("capture", "rotated180"):
    v = views.index(view)
    E = ds.attrs["views"][view]["E"]
    photo, render = ds.relight.values[v, 0], renders["fresnel"][v, 0]
    (p_img, r_img), _ = panels.srgb([panels.orient(photo, E), panels.orient(render, E)])
    pairs += [panels.Panel(p_img, f"photo, {view}"), panels.Panel(r_img, f"rendering, {view}", note=panels.psnr_note(render, photo)[1])]
rows = [panels.map_row(panels.maps_of(res)), pairs]
fig = panels.grid(rows, row_labels=["fit", "relit"], title="BLUEBOOK (laptop screen)", size=2.0)
figures.save(fig, "08_fig8_bluebook")

# %% [markdown]
# ## Numbers
# The calibrated emission parameters ($c_E$ in camera units, spreads and offset in tangent
# units) and BLUEBOOK's errors (rounded).

# %%
for s, em in calibrated.items():
    print(f"{s:>8}: c_E = {em.c_E:.3f}, s_x = {em.s_x:.3f}, s_y = {em.s_y:.3f}, m_y = {em.m_y:.3f}")
m = ws.metrics("bluebook")
print(f"bluebook: normal error median {m['normal_median_deg']:.1f} deg, p95 {m['normal_p95_deg']:.1f} deg, "
      f"a_d {m['a_d_median_rel']:.2f}, a_s {m['a_s_median_rel']:.2f} (median relative errors)")
print("bluebook relighting PSNR (worst light per view): "
      + ", ".join(f"{v} {t['min']:.1f} dB" for v, t in m["relight_psnr_db"].items()))
