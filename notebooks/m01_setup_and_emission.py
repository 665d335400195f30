# %% [markdown]
# # Method 1: the setup and the emission model
#
# ## What you will learn
#
# * where the screen, the camera and the sample are, in the coordinates every later step uses
#   (Sec. 4.1, Eq. 2);
# * how the monitor's light leaves the screen: the Gaussian emission $\tilde N_E$ of Sec. 4.2;
# * how App. A calibrates $\tilde N_E$ from a photographed sheet of white paper, step by step,
#   and how close the Gaussian comes to the (non-Gaussian) panel the simulator uses;
# * why a screen whose response curve is unknown can still show exactly linear grey levels
#   (thresholded binary frames, Sec. 4.2).
#
# ## Overview
#
# The method notebooks step through the paper in reading order: this one (the hardware),
# `m02_measurement` (patterns and photos become Fourier coefficients), `m03_model` (the
# reflectance model and its closed-form transform), `m04_fit` (the fit, stage by stage) and
# `m05_what_can_go_wrong`. Each section states its equation, then runs a few lines of
# `paper_repro` on the workspace's simulated data (`paper_repro.pipeline.Workspace`, whose size
# comes from `PAPER_REPRO_SIZE`).

# %%
import matplotlib.pyplot as plt
import numpy as np

from paper_repro import calibration, figures
from paper_repro.figures import walkthrough
from paper_repro.capture import setup
from paper_repro.model import emission
from paper_repro.pipeline import CALIBRATION, REFERENCE_ALBEDO, Workspace
from paper_repro.simulate.display import Display

ws = Workspace.from_env()
print(f"workspace: {ws.size} x {ws.size} pixels")

# %% [markdown]
# ## 1. The screen frame and the camera (Sec. 4.1)
#
# Lengths are in *screen units*: the screen's half-width is $\pi$, so the screen is
# $x \in [-\pi, \pi] \times [-\pi/a, \pi/a]$ for aspect $a$. A screen point $x$ (2-D) sits at
# the world position
#
# $$X(x) = T x + t, \qquad T \in \mathbb R^{3\times 2},\ T^\top T = I \qquad \text{(Eq. 2)},$$
#
# the sample lies in the plane $z = 0$ and the camera at $E$. Every sample point $p$ has a foot
# point on the screen and a distance to it,
#
# $$x_0 = T^\top (p - t), \qquad d(p) = n_s^\top (p - t), \qquad n_s = T_{:,1} \times T_{:,2},$$
#
# which scale and shift everything the point sees of the screen (Sec. 4.2, App. B). The two
# presets are the paper's desktop screen and the laptop of Fig. 8 (distances are this project's
# choice; the paper gives none).

# %%
presets = {name: make() for name, make in setup.PRESETS.items()}
for name, st in presets.items():
    s = walkthrough.setup_summary(st)
    print(f"{name:>8}: screen {s['screen_width_m']:.3f} m wide, centre {s['screen_distance_m']:.2f} m away at {s['screen_angle_deg']:.0f} deg "
          f"from the normal; camera {s['camera_distance_m']:.2f} m away at {s['camera_angle_deg']:.0f} deg")
    print(f"{'':>8}  sample centre: x0 = {np.round(s['foot'], 3) + 0.0}, d = {s['d']:.2f} units = {s['d_m']:.2f} m")
st = presets["desktop"]
print("desktop T =", (np.round(st.T, 3) + 0.0).tolist(), " n_s =", (np.round(st.screen_normal, 3) + 0.0).tolist())

# %% [markdown]
# Side view (world $y$-$z$ plane, metres): the screen, the camera, the sample, and for the
# sample's centre the perpendicular to the screen plane (length $d$, ending at the foot point
# $x_0$).

# %%
fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
walkthrough.plot_side_view(ax, presets)
ax.set_title("the two setups, side view")
figures.save(fig, "m01_setup")

# %% [markdown]
# ## 2. The emission distribution $\tilde N_E$ (Sec. 4.2)
#
# An LCD does not emit equally in all directions. The paper models what a viewer at unit
# distance in front of the screen origin sees of a full-white screen as a Gaussian of the screen
# position,
#
# $$\tilde N_E(x) = c_E \exp\!\big(-\tfrac12 (x - m)^\top S^{-1} (x - m)\big), \qquad
# S = \mathrm{diag}(s_x^2, s_y^2),\ m = (0, m_y),$$
#
# and a sample point $p$ sees the scaled and shifted copy $N_E(x; p) = \tilde N_E((x - x_0)/d)$:
# a Gaussian with mean $x_0 + d\,m$ and covariance $d^2 S$. Four numbers per monitor:
# $c_E, s_x, s_y, m_y$ (`emission.MonitorEmission`; the defaults below are a first guess).

# %%
guess = emission.MonitorEmission()
x0, d = st.foot(np.zeros(3))
g = guess.gaussian(x0, d)
print(f"first guess: c_E = {guess.c_E}, s_x = {guess.s_x}, s_y = {guess.s_y}, m_y = {guess.m_y}")
print(f"seen from the sample centre: mean {np.round(np.asarray(g.m), 3)}, covariance diag {np.round(np.diag(np.asarray(g.S)), 2)}")

# %% [markdown]
# ## 3. Calibrating $\tilde N_E$ from white paper (App. A)
#
# App. A photographs a sheet of white paper with the same patterns, assumes it Lambertian and
# flat ($a_d$ fixed, $a_s = 0$, $n = (0, 0, 1)$), and fits only the four emission parameters
# to a few hundred evenly spaced pixels:
#
# $$\min_{c_E, s_x, s_y, m_y}\ \sum_{i,j} \big|\hat f_0(\omega_j; p_i, a_d, 0, n_0; c_E, s_x, s_y, m_y) - Z_{ij}\big|^2 .$$
#
# This also fixes the radiometric scale: later albedos are in units of the paper's albedo
# (the simulated sheet has albedo 0.8, so the fit is told `reference_albedo=0.8`).
#
# **Step 1: the capture.** The workspace's simulated white-paper capture of the desktop screen;
# its DC measurement (the window photo minus the black photo) is brightest where the emission
# points.
#
# **Step 2: the model with the first guess.** The measured DC divided by the model's DC of a
# flat white sheet under `guess`, and the relative RMS difference $\|\hat Z - Z\| / \|Z\|$
# over all pixels and frequencies: the ratio is nearly constant but far from 1, so the guess's
# scale $c_E$ is the main error; the scatter around the constant is mostly the camera's noise.

# %%
paper = ws.capture(CALIBRATION["desktop"])
pred0, Z = walkthrough.white_paper_prediction(paper, guess, REFERENCE_ALBEDO)
ratio0 = Z[..., 0, :].real.mean(-1) / pred0[..., 0, :].real.mean(-1)
print(f"first guess: measured / predicted DC from {ratio0.min():.2f} to {ratio0.max():.2f}; "
      f"relative RMS over all frequencies {walkthrough.relative_rms(pred0, Z):.1%}")

# %% [markdown]
# **Step 3: the fit.** `calibration.calibrate_monitor` runs App. A's least squares (a
# trust-region solver, `scipy.optimize.least_squares`, from the first guess). The workspace keeps
# the same calibration for the fits (`ws.monitor`).

# %%
fitted, report = calibration.calibrate_monitor(paper, reference_albedo=REFERENCE_ALBEDO)
pred1, _ = walkthrough.white_paper_prediction(paper, fitted, REFERENCE_ALBEDO)
ratio1 = Z[..., 0, :].real.mean(-1) / pred1[..., 0, :].real.mean(-1)
print(f"fitted on {report['pixels']} pixels: c_E = {fitted.c_E:.3f}, s_x = {fitted.s_x:.3f}, s_y = {fitted.s_y:.3f}, m_y = {fitted.m_y:.3f}")
print(f"measured / predicted DC from {ratio1.min():.3f} to {ratio1.max():.3f}; relative RMS over all frequencies "
      f"{walkthrough.relative_rms(pred0, Z):.1%} -> {walkthrough.relative_rms(pred1, Z):.2%}")
print("the workspace's calibration agrees to 3 decimals:", bool(np.allclose(ws.monitor("desktop").as_array(), fitted.as_array(), atol=5e-4)))

# %% [markdown]
# **Step 4: against the simulator's panel.** The simulated screen is *not* Gaussian: its
# emission is the heavier-tailed $c\,(1 + (u_1/b_x)^2 + ((u_2 - m_y)/b_y)^2)^{-q}$ of the
# direction's tangent $u = (x - x_0)/d$ (`simulate.display`). The Gaussian can only match it over
# the directions in which the sample sees the screen (shaded). Half widths at half maximum and
# the vertical offset:

# %%
panel = Display(**paper.attrs["display"])
gx, gy = walkthrough.half_max_widths(fitted)
px, py_up, py_down = walkthrough.display_half_max_widths(panel)
print(f"half width at half maximum, horizontal: Gaussian {gx:.2f}, panel {px:.2f}; vertical: Gaussian {gy:.2f}, panel {py_up:.2f} up / {py_down:.2f} down")
print(f"vertical offset m_y: Gaussian {fitted.m_y:.3f}, panel {panel.m_y:.3f}")

# %% [markdown]
# Left to right: the paper's DC measurement; the measured DC divided by the model's under the
# first guess and under the calibrated emission (noise around a constant); and the emission
# profiles of the simulated panel and of the calibrated Gaussian through their peaks, against the
# tangent $u$, each divided by its peak value (shaded: the directions in which the sample's centre
# sees the screen, horizontally and vertically).

# %%
images = {"paper: DC measurement": Z[..., 0, :].real.mean(-1), "measured / model, first guess": ratio0, "measured / model, calibrated": ratio1}
fig, axes = plt.subplots(1, 4, figsize=(17, 3.6), constrained_layout=True)
for ax, (title, img) in zip(axes, images.items()):
    fig.colorbar(ax.imshow(img, cmap="RdBu_r" if "model" in title else "viridis"), ax=ax, shrink=0.8)
    ax.set(title=title, xticks=[], yticks=[])
walkthrough.plot_emission_profiles(axes[3], fitted, panel, st)
figures.save(fig, "m01_calibration")

# %% [markdown]
# ## 4. Linear grey levels from an unknown display response (Sec. 4.2)
#
# The patterns are grey levels $h(x) \in [0, 1]$, but a screen shows level $h$ as some unknown
# radiance $L(h)$ (roughly $h^{2.2}$). The paper sidesteps the response: during the exposure the
# screen shows binary frames
#
# $$\tilde h(x; s) = H\big(h(x) - s\big), \qquad s \in [0, 1] \text{ the elapsed exposure time},$$
#
# each pixel pure black or pure white, on for a fraction $h$ of the time. The camera integrates
# $L_0 + h(x)\,(L_1 - L_0)$: linear in $h$ whatever $L$ does between black and white.
# `emission.binary_frames` makes the frames, `emission.exposure` integrates them through a
# response.

# %%
levels = np.arange(256) / 255
frames = emission.binary_frames(levels, n_frames=255)
for gamma in (1.0, 1.8, 2.2, 2.6):
    response = lambda v, g=gamma: 0.002 + 0.998 * emission.gamma_response(v, g)  # with a black level L_0 = 0.002
    shown = emission.exposure(frames, response)
    line = np.polyval(np.polyfit(levels, shown, 1), levels)
    print(f"gamma {gamma}: thresholded frames: largest deviation from a line {np.abs(shown - line).max():.4f}; "
          f"level shown directly: {np.abs(response(levels) - np.polyval(np.polyfit(levels, response(levels), 1), levels)).max():.4f}")
sim = emission.exposure(emission.binary_frames(levels, n_frames=panel.n_frames), lambda v: v)
print(f"with the simulator's {panel.n_frames} frames per exposure the levels are quantised: largest error {np.abs(sim - levels).max():.4f}")

# %% [markdown]
# Left: the frames that show a ramp of grey levels (white: on), one row per frame. Right: the
# exposure against the grey level, through three display responses, shown directly (dashed) and
# as binary frames (solid: one line for every response).

# %%
fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(12, 3.8), constrained_layout=True)
ax0.imshow(emission.binary_frames(np.linspace(0, 1, 400), 64), aspect="auto", cmap="gray", extent=[0, 1, 64, 0], interpolation="nearest")
ax0.set(xlabel="grey level $h$ of a ramp pattern", ylabel="frame (exposure time)", title="binary frames $H(h - s)$")
for gamma, c in zip((1.0, 1.8, 2.6), ("C0", "C1", "C3")):
    ax1.plot(levels, emission.gamma_response(levels, gamma), c + "--", lw=1, label=f"level shown directly, gamma {gamma}")
    ax1.plot(levels, emission.exposure(frames, lambda v, g=gamma: emission.gamma_response(v, g)), c, lw=2, alpha=0.6, label=f"binary frames, gamma {gamma}")
ax1.set(xlabel="grey level $h$", ylabel="exposure (relative radiance)", title="exposure against grey level")
ax1.legend(fontsize=7)
figures.save(fig, "m01_binary_frames")
