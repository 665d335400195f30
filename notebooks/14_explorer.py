# %% [markdown]
# # Explorer: one pixel's data and fit
#
# Pick a pixel and see what the fit made of it: the measured spectrum along the horizontal and
# vertical frequency axes, $Z(\Omega, 0)$ and $Z(0, \Omega)$ (Eq. 5; black dots, held-out
# frequencies grey), the fitted model's spectrum (Eq. 10-12; solid, with its diffuse and
# specular parts dashed), the fitted reflectance lobe over the screen $f_0(x)$ (Eq. 9; the cross
# marks the mirror point $x^*$ of App. C), and the fitted maps $a_d$, $a_s$, $1/\sigma$ and the
# normal (Sec. 7) with the pixel marked.
#
# The drawing is `paper_repro.pixel.draw_pixel`. The first cell draws a fixed pixel (the
# sharpest highlight of MIX, P4 of Fig. 2) and saves the figure; the last cell makes it
# interactive with sliders and a dataset menu (in Jupyter with ipywidgets; when the notebook
# runs headless it just builds the widgets).

# %%
import matplotlib.pyplot as plt
import numpy as np

from paper_repro import figures, pixel
from paper_repro.pipeline import SAMPLES, Workspace

ws = Workspace.from_env()
_cache = {}


def load(name):
    """Capture, fit and calibrated emission of dataset ``name`` (kept once loaded)."""
    if name not in _cache:
        _cache[name] = (ws.capture(name), ws.result(name), ws.monitor(ws.screen(name)))
    return _cache[name]


ds, res, emission = load("mix")
y0, x0 = pixel.select_points(ds.a_d.values, ds.a_s.values, ds.sigma.values)["P4"]

# %% [markdown]
# ## A fixed pixel

# %%
fig = plt.figure(figsize=(16, 8), constrained_layout=True)
theta = pixel.draw_pixel(fig, ds, res, emission, y0, x0, name="MIX")
figures.save(fig, "14_explorer")
a_d, a_s, sigma, gamma = theta[:3].mean(), theta[3:6].mean(), np.exp(theta[6]), 1 + np.exp(theta[7])
print(f"MIX, P4: a_d = {a_d:.2f}, a_s = {a_s:.2f}, sigma = {sigma:.2g}, gamma = {gamma:.2g}")

# %% [markdown]
# ## Interactive
# Move the sliders or change the dataset: the figure is redrawn for that pixel below the controls
# (the figure above is the starting pixel). Nothing is drawn until a control changes, so the cell
# also runs headless.

# %%
# NBVAL_IGNORE_OUTPUT
import ipywidgets as widgets
from IPython.display import display

N = ds.sizes["y"]
out = widgets.Output()
controls = {
    "name": widgets.Dropdown(options=list(SAMPLES), value="mix", description="dataset"),
    "y": widgets.IntSlider(value=y0, min=0, max=N - 1, description="y (row)", continuous_update=False),
    "x": widgets.IntSlider(value=x0, min=0, max=N - 1, description="x (column)", continuous_update=False),
}


def redraw(_change=None):
    name, y, x = (controls[k].value for k in ("name", "y", "x"))
    d, r, e = load(name)
    with out:
        out.clear_output(wait=True)
        f = plt.figure(figsize=(16, 8), constrained_layout=True)
        pixel.draw_pixel(f, d, r, e, min(y, d.sizes["y"] - 1), min(x, d.sizes["x"] - 1), name=name.upper())
        plt.show()


for c in controls.values():
    c.observe(redraw, names="value")
display(widgets.HBox(list(controls.values())), out)
