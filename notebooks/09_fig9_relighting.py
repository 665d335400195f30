# %% [markdown]
# # Figure 9: relighting under novel lights and views
#
# The paper checks its fits against photographs under conditions never used for fitting: the
# capture screen shows a white disk on black (a small area light at a new position), and the
# camera is turned by 90 or 180 degrees about the sample from the capture angle; the same
# conditions are rendered from the recovered maps (Sec. 8, Fig. 9).
#
# Here the "photographs" are the capture simulator's relighting photos under its three
# held-out disks, from the capture view and the two turned views; the renderings are
# `paper_repro.render` of the fitted maps with Schlick's Fresnel at the new geometry (Sec. 5.2),
# including the panel's black level and the room's ambient light. Each photo/rendering pair
# shares one exposure; the PSNR (peak = the photo's maximum, linear values) is printed on the
# rendering. Images of turned views are shown the way that camera sees the sample.

# %%
import matplotlib.pyplot as plt
import numpy as np

from paper_repro import figures
from paper_repro.figures import panels
from paper_repro.pipeline import SAMPLES, Workspace

ws = Workspace.from_env()
VIEWS = ("capture", "rotated90", "rotated180")


def pair(ds, renders, view, light):
    """Photo and rendering panels of one view and disk light, one exposure, PSNR on the rendering."""
    v = list(ds.attrs["views"]).index(view)
    E = ds.attrs["views"][view]["E"]
    photo, render = ds.relight.values[v, light], renders["fresnel"][v, light]
    value, note = panels.psnr_note(render, photo)
    (p, r), _ = panels.srgb([panels.orient(photo, E), panels.orient(render, E)])
    return [panels.Panel(p, "photo"), panels.Panel(r, "rendering", note=note)], value


# %% [markdown]
# ## Every dataset: three views x three disk lights
# Rows: the views; columns: photo and rendering under each disk (centre, upper left, lower right
# of the screen).

# %%
psnr = {}
for name in SAMPLES:
    ds, renders = ws.capture(name), ws.renders(name)
    lights = ds.attrs["lights"]
    rows = []
    for view in VIEWS:
        row = []
        for li in range(len(lights)):
            panels_, psnr[name, view, li] = pair(ds, renders, view, li)
            row += panels_
        rows.append(row)
    for row in rows[1:]:
        for p in row:
            p.title = ""
    for j, (cx, cy, r) in enumerate(lights):
        rows[0][2 * j].title = f"photo, disk ({cx:g}, {cy:g})"
    fig = panels.grid(rows, row_labels=list(VIEWS), title=name.upper(), size=1.6)
    figures.save(fig, f"09_fig9_relighting_{name}")
    plt.close(fig)

# %% [markdown]
# ## Overview: all datasets from the two turned views (the layout of the paper's figure)
# For each dataset and view, the disk whose photo has the most highlight (largest 99.9th
# percentile) is shown.

# %%
rows = []
for name in SAMPLES:
    ds, renders = ws.capture(name), ws.renders(name)
    row = []
    for view in ("rotated90", "rotated180"):
        v = list(ds.attrs["views"]).index(view)
        li = int(np.argmax([np.percentile(ds.relight.values[v, k], 99.9) for k in range(len(ds.attrs["lights"]))]))
        ps, _ = pair(ds, renders, view, li)
        ps[0].title, ps[1].title = (f"photo, {view}", f"rendering, {view}") if not rows else ("", "")
        row += ps
    rows.append(row)
fig = panels.grid(rows, row_labels=[n.upper() for n in SAMPLES], size=1.9)
figures.save(fig, "09_fig9_relighting")

# %% [markdown]
# ## PSNR of every panel (dB)
# Disks in the order of the capture's `lights` attribute: centre, upper left, lower right.

# %%
print(f"{'dataset':>9} " + " ".join(f"{v:>16}" for v in VIEWS))
for name in SAMPLES:
    print(f"{name:>9} " + " ".join(f"{' / '.join(f'{psnr[name, v, li]:.1f}' for li in range(3)):>16}" for v in VIEWS))
