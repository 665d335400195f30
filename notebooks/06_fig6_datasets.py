# %% [markdown]
# # Figure 6: the datasets, from the capture view and from the relighting views
#
# The paper's Fig. 6 shows each of the six material samples (Sec. 8: MIX, PYNCHON, ECO,
# CRUMPLED, TILE, BLUEBOOK) photographed from the viewpoint used for capture (top row; these
# photos were "for illustrative purposes only, and were not used as an input to the solver")
# and from the viewpoints used for the ground-truth relighting comparisons of Fig. 9 (below).
#
# Here the photographs are the capture simulator's: the top row is the window photo (the screen
# showing the window $w(x)$ alone, the DC measurement of Sec. 4.3) seen by the capture camera at
# 45 degrees; the rows below are the relighting photos under a white disk on the screen (the
# centre one of the three held-out lights), seen from cameras turned by 90 and 180 degrees about
# the sample normal, and from a grazing camera. Each photo has its own exposure (its 99th
# percentile is shown at 90% white: highlights clip, as in a photograph); photos of turned
# cameras are shown the way those cameras see the sample (far side up).

# %%
import numpy as np

from paper_repro import figures
from paper_repro.capture.store import PHOTO_KINDS
from paper_repro.figures import panels
from paper_repro.pipeline import SAMPLES, Workspace

ws = Workspace.from_env()
captures = {name: ws.capture(name) for name in SAMPLES}
VIEWS = ("rotated90", "rotated180", "grazing")
LIGHT = 0  # the disk at the screen centre


def window_photo(ds):
    """The photo taken with the window pattern on the screen (the DC photo of Sec. 4.3)."""
    (i,) = np.flatnonzero(ds.photo_kind.values == PHOTO_KINDS["window"])
    return ds.photos.values[i]


def relight_photo(ds, view):
    v = list(ds.attrs["views"]).index(view)
    return panels.orient(ds.relight.values[v, LIGHT], ds.attrs["views"][view]["E"])


# %% [markdown]
# ## The photographs

# %%
rows = [[window_photo(ds) for ds in captures.values()]] + [[relight_photo(ds, v) for ds in captures.values()] for v in VIEWS]
grid = []
for r, images in enumerate(rows):
    shown = [panels.srgb([img])[0][0] for img in images]
    grid.append([panels.Panel(img, name.upper() if r == 0 else "") for img, name in zip(shown, SAMPLES)])
fig = panels.grid(grid, row_labels=["capture view\n(window photo)"] + [f"{v}\n(disk light)" for v in VIEWS], size=1.8)
figures.save(fig, "06_fig6_datasets")

# %% [markdown]
# ## What the cameras see
# The capture camera looks at the sample from 45 degrees; the grazing view is much flatter,
# so the sample reflects less of the screen's light towards it (mean photo values, camera
# units where 1 is saturation).

# %%
for view in ("capture",) + VIEWS:
    E = np.asarray(captures["mix"].attrs["views"][view]["E"])
    elevation = np.degrees(np.arctan2(E[2], np.hypot(E[0], E[1])))
    print(f"{view:>10}: camera elevation {elevation:4.0f} deg, turned by {90 * panels.quarter_turns(E):3d} deg")
print("mean of the window photos: " + ", ".join(f"{n} {window_photo(ds).mean():.3f}" for n, ds in captures.items()))
