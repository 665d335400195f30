# %% [markdown]
# # Explorer: the spectrum and the fit, pixel by pixel and frequency by frequency
#
# ## What you will see
#
# One figure of a dataset (`paper_repro.figures.explorer.Explorer`), drawn first for a fixed pixel, then
# with controls:
#
# * top left, **the spectrum over the image at one frequency** $\omega = k d$ (Eq. 5): the
#   magnitude $|Z|$ (log scale) and the phase of every pixel, measured, predicted by the fit
#   (Eq. 10-12) or their difference; the phase is greyed out where $|Z|$ is down in the noise;
# * top middle, **one pixel's spectrum along a frequency direction** $d$: the x and y axes or one
#   of the two diagonals, the four directions of the capture (Sec. 8). Black dots are the
#   measurements the fit used, grey dots the held-out frequencies (5, 8, 14, 30, on the axes) it
#   never saw; the solid line is the fitted model, its diffuse and specular parts dashed, the
#   dotted line the noise floor, and the ring the frequency of the images;
# * top right, **the pixel's fitted lobe** $f_0(x)$ over the screen (Eq. 9, log scale), the cross
#   at its mirror point $x^*$ (App. C);
# * bottom, **the maps** (Sec. 7): $a_d$, $a_s$, $1/\sigma$, $\gamma$ and the normal, of the fit
#   or of the simulation's truth, and the fit's error at the held-out frequencies, the pixel
#   marked in red on every image. The title compares the pixel's fitted unknowns with the truth.
#
# In the interactive part, the dataset menu has the six samples of the paper and the two failure
# cases of Fig. 11 (a dataset not built yet is simulated, calibrated and fitted when chosen, with
# its progress shown under the controls); the pixel is chosen with the sliders, Fig. 2's example
# points P1-P4, or a click on any image; the frequency with the direction buttons and the slider,
# or a click on the spectrum. Every change updates the same figure in place. In JupyterLab (with
# ipympl, installed with the project) the figure is a live widget that takes the clicks; where
# ipympl is missing the explorer shows a picture of the figure after each change.

# %%
# %matplotlib inline
import numpy as np

from paper_repro import figures
from paper_repro.figures.explorer import Explorer
from paper_repro.pipeline import Workspace

ws = Workspace.from_env()

# %% [markdown]
# ## A fixed pixel
# MIX at P4, the sharpest highlight of Fig. 2, with the spectrum along the horizontal axis and the
# images at $\omega = (10, 0)$: the highlight's spectrum stays flat out to the highest frequencies
# (a narrow lobe), and at frequency 10 only the glossy materials still have energy.

# %%
fixed = Explorer(ws, "mix", at="P4", direction="x", k=10, canvas="agg")
figures.save(fixed.figure, "14_explorer")
theta = fixed.theta
a_d, a_s, sigma, gamma = theta[:3].mean(), theta[3:6].mean(), np.exp(theta[6]), 1 + np.exp(theta[7])
print(f"MIX, P4: a_d = {a_d:.2f}, a_s = {a_s:.2f}, sigma = {sigma:.2g}, gamma = {gamma:.2g}")
fixed.figure

# %% [markdown]
# ## Interactive
# The controls are above the figure; the line under them reports what is being built and any
# error. Nothing changes until a control does, so the cell also runs headless.

# %%
# NBVAL_IGNORE_OUTPUT
explorer = Explorer(ws, "mix", at="P4")
explorer.widget
