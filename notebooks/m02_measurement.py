# %% [markdown]
# # Method 2: the measurement
#
# ## What you will learn
#
# * which patterns the screen shows, and why each frequency takes four photos (Sec. 4.3);
# * how the four phase photos combine into one complex Fourier coefficient per pixel, and why a
#   constant ambient light drops out of it;
# * what one pixel's measured spectrum looks like next to the model's prediction from the fit.
#
# ## Overview
#
# Each camera pixel sees one surface point $p$, and that point sees the whole screen through its
# reflectance function $f(x; p)$ (screen position $x$; the emission of `m01` is folded in). A
# photo under a screen pattern $g(x)$ therefore records $\int f(x; p)\,g(x)\,dx$ at every pixel
# at once. With windowed complex exponentials as patterns the photos are Fourier coefficients of
# $f$, the data that the model of `m03` and the fit of `m04` work with. The capture used here is
# the workspace's simulated MIX sample.

# %%
import matplotlib.pyplot as plt
import numpy as np

from paper_repro import figures
from paper_repro.figures import panels, pixel, pixel_plots, walkthrough
from paper_repro.capture import patterns
from paper_repro.pipeline import Workspace

ws = Workspace.from_env()
ds = ws.capture("mix")
OMEGA = (2, 0)  # the frequency shown below: two cycles across the screen's width
print(f"MIX at {ds.sizes['y']} x {ds.sizes['x']} pixels, {ds.sizes['photo']} photos, {ds.sizes['frequency']} frequencies")

# %% [markdown]
# ## 1. The patterns (Sec. 4.3)
#
# Pattern $j$ is a complex exponential under a Gaussian window,
#
# $$g_j(x) = w(x)\,e^{-i\omega_j^\top x}, \qquad w(x) = \exp\!\big(-\tfrac12 (x_1^2 + a^2 x_2^2)\big)
# \qquad \text{(Eq. 4)},$$
#
# so that the photo is $Z_j(p) = \int f(x; p)\,w(x)\,e^{-i\omega_j^\top x}\,dx$, the Fourier
# transform of the windowed reflectance function at $\omega_j$ (Eq. 5). Frequencies are integer
# vectors in cycles per $2\pi$ screen units. A screen cannot show negative or complex values, so
# each $g_j$ is shown as four non-negative phase-shifted patterns
#
# $$g_{j,k}(x) = w(x)\,\max\!\big(0, \sin(\omega_j^\top x + k\pi/2)\big), \qquad k = 0, 1, 2, 3 .$$
#
# The capture set (Sec. 8) is the DC and 1, 2, 3, 4, 6, 10, 20, 40 cycles along both axes and
# both diagonals: 33 frequencies, 32 x 4 + 2 = 130 photos (the DC takes a window photo and a
# black one). The simulator also photographs 8 held-out frequencies that the fit never sees.

# %%
omega = patterns.capture_frequencies()
print(f"{len(omega)} capture frequencies, {len(patterns.capture_plan(calibration=False))} photos; "
      f"held out: {patterns.held_out_frequencies().tolist()}")
screen = [patterns.pattern_image(patterns.Photo(0, "phase", OMEGA, k), 320, 180) for k in range(4)]
photos = walkthrough.phase_photos(ds, OMEGA)
print(f"the four photos of frequency {OMEGA}: mean camera value " + ", ".join(f"{p.mean():.4f}" for p in photos))

# %% [markdown]
# Top: the four patterns of $\omega = (2, 0)$ on the screen. Bottom: MIX photographed under
# each (one exposure for the four).

# %%
shown, _ = panels.srgb(list(photos))
rows = [[panels.Panel(img, f"pattern $g_{{j,{k}}}$", cmap="gray", vmin=0, vmax=1, colorbar=False) for k, img in enumerate(screen)],
        [panels.Panel(img, f"photo $Z_{{j,{k}}}$") for k, img in enumerate(shown)]]
fig = panels.grid(rows, row_labels=["screen", "camera"], size=2.6)
figures.save(fig, "m02_phase_photos")

# %% [markdown]
# ## 2. Four photos make one complex coefficient
#
# Since $\max(0, s) - \max(0, -s) = s$, opposite phases subtract to a signed sinusoid:
# $g_{j,1} - g_{j,3} = w\cos(\omega_j^\top x)$ and $g_{j,0} - g_{j,2} = w\sin(\omega_j^\top x)$.
# With $e^{-i\theta} = \cos\theta - i\sin\theta$,
#
# $$Z_j = (Z_{j,1} - Z_{j,3}) - i\,(Z_{j,0} - Z_{j,2}), \qquad Z_0 = Z_{\text{window}} - Z_{\text{black}}$$
#
# (`patterns.combine_phases`, `patterns.combine_dc`). The capture store holds these spectra; the
# combination done here reproduces them.

# %%
Z = patterns.combine_phases(*photos)
stored = walkthrough.stored_spectrum(ds, OMEGA)
window, black = walkthrough.dc_photos(ds)
dc = patterns.combine_dc(window, black)
print("combined = stored spectrum:", bool(np.allclose(Z, stored, rtol=0, atol=1e-6 * np.abs(stored).max())),
      "| DC too:", bool(np.allclose(dc, walkthrough.stored_spectrum(ds, (0, 0)), rtol=0, atol=1e-6 * np.abs(dc).max())))
print(f"|Z| at {OMEGA} relative to the DC: median {np.median(np.abs(Z).mean(-1) / dc.real.mean(-1)):.3f}")

# %% [markdown]
# A by-product is a linearity check (used by `paper-repro import` on real photos): since
# $\sum_k \max(0, \sin(\theta + k\pi/2)) = |\sin\theta| + |\cos\theta|$, whose mean over
# $\theta$ is $4/\pi$, the four phase photos of a frequency sum to about $4/\pi = 1.273$ times
# the window photo's signal wherever a lobe spans a few periods of the pattern.

# %%
for w in (OMEGA, (40, 0)):
    ratio = (walkthrough.phase_photos(ds, w) - black).sum(0).mean(-1) / dc.real.mean(-1)
    print(f"frequency {w}: sum of the four phase photos / window signal, median {np.median(ratio):.3f}")

# %% [markdown]
# ## 3. Ambient light cancels
#
# Any light that does not come from the patterns (a lamp in the room, the screen's black level)
# adds the same amount $c$ to every photo of a pixel. It cancels in each difference:
# $(Z_{j,1} + c) - (Z_{j,3} + c) = Z_{j,1} - Z_{j,3}$. Add a strong constant to the four photos
# (and to the window and black photos) and combine again:

# %%
ambient = 0.5 * photos.mean()  # half the photos' mean value, the same in every photo
Z_lit = patterns.combine_phases(*(photos + ambient))
dc_lit = patterns.combine_dc(window + ambient, black + ambient)
print(f"one photo's mean: {photos[0].mean():.4f} -> {(photos[0] + ambient).mean():.4f}")
print("Z unchanged:", bool(np.allclose(Z_lit, Z, rtol=0, atol=1e-12)), "| DC unchanged:", bool(np.allclose(dc_lit, dc, rtol=0, atol=1e-12)))

# %% [markdown]
# ## 4. One pixel's spectrum against the model
#
# All 41 coefficients of one pixel (33 fitted, 8 held out) form its measured spectrum
# $Z_j(p)$. The fit (`m04`) finds the model parameters whose prediction $\hat f_0(\omega_j; p)$
# (Eq. 10, `m03`) matches it. Here: the point P1 of Fig. 2 (moderate gloss on a diffuse base,
# chosen from the true maps by `pixel.select_points`), its data along the horizontal and
# vertical frequency axes (log-log; DC drawn at 0.5) against the fitted model, and the fit's
# relative residual $\|\hat Z - Z\| / \|Z\|$ on the fitted and on the held-out frequencies.

# %%
res, emission = ws.result("mix"), ws.monitor(ws.screen("mix"))
y, x = pixel.select_points(ds.a_d.values, ds.a_s.values, ds.sigma.values)["P1"]
theta = res.theta.values[y, x].astype(np.float64)
Zp, pred, held = walkthrough.pixel_prediction(ds, theta, emission, y, x)
for name, sel in (("fitted", ~held), ("held-out", held)):
    print(f"P1 (row {y}, column {x}): relative residual on the {name} frequencies {walkthrough.relative_rms(pred[sel], Zp[sel]):.1%}")

# %% [markdown]
# The explorer's view of the pixel (`pixel_plots.draw_pixel`): top, its data along both frequency axes
# (black fitted, grey held out) with the model (red; diffuse and specular parts dashed) and the
# fitted lobe $f_0$ on the screen; bottom, the fitted maps with the pixel marked.

# %%
fig = plt.figure(figsize=(17, 7.5), constrained_layout=True)
pixel_plots.draw_pixel(fig, ds, res, emission, y, x, name="P1")
figures.save(fig, "m02_pixel_spectrum")

# %% [markdown]
# Every coefficient, real and imaginary parts, measured against predicted (mean over the colour
# channels): on the diagonal where the model explains the data.

# %%
fig, ax = plt.subplots(figsize=(4.5, 4.2), constrained_layout=True)
for part, c in (("real", "C0"), ("imag", "C3")):
    ax.plot(getattr(Zp.mean(-1), part), getattr(pred.mean(-1), part), "o", color=c, ms=4, label=f"{part} part")
lim = np.abs(Zp).max() * 1.05
ax.plot([-lim, lim], [-lim, lim], "k", lw=0.5)
ax.set(xlabel="measured $Z_j$", ylabel=r"predicted $\hat f_0(\omega_j)$", title="P1: all 41 coefficients")
ax.legend(fontsize=8)
figures.save(fig, "m02_pixel_coefficients")
