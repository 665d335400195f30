# %% [markdown]
# # The maps in another renderer: a Mitsuba 3 round trip
#
# The paper renders its maps with its own renderer (Sec. 5.3, Fig. 9). A user wants them in a
# production renderer. `paper-repro export RESULT --format mitsuba --out DIR` writes a Mitsuba 3
# scene: the sample rectangle with the fitted maps (the diffuse albedo, the normal map, and the two
# specular lobes of widths $c\sigma/\gamma$ and $c\sigma\gamma$ as two Beckmann microfacet lobes of
# half the weight each), the capture's screen as an area emitter showing a white disk, and a camera.
#
# ## What you will learn
# - how the exported scene renders in Mitsuba against this project's renderer of the same maps,
#   from a view the capture never saw;
# - how both compare with the simulator's photograph of that view (the ground truth).
#
# The scene is rendered by Mitsuba's `scalar_rgb` variant at the pixel centres seen from the new
# view's camera, with the monitor's emission profile baked into the emitter, the screen's black
# level and the room's light added, as the simulator's photos have them.

# %%
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from paper_repro import figures, render
from paper_repro.export import mitsuba
from paper_repro.pipeline import Workspace

ws = Workspace.from_env()
name, view, light = "pynchon", "rotated90", 1
res, cap = ws.result(name), ws.capture(name)
with tempfile.TemporaryDirectory() as tmp:
    out = mitsuba.photo_comparison(res, cap, Path(tmp), view=view, light=light, spp=256)

# %% [markdown]
# ## Mitsuba, this project's renderer and the photograph
# PSNR against the simulator's photo of the same view and disk (peak: the photo's brightest
# value), and between the two renderings.

# %%
images = {"Mitsuba 3 (exported scene)": out["mitsuba"], "paper_repro.render": out["own"], "simulated photograph": out["photo"]}
exposure = 0.7 / np.percentile(out["photo"], 95)
fig, axes = plt.subplots(1, 3, figsize=(10, 3.6), constrained_layout=True)
for ax, (title, img) in zip(axes, images.items()):
    ax.imshow(render.to_srgb(img, exposure))
    ax.set_title(title, fontsize=10)
    ax.set_axis_off()
fig.suptitle(f"{name.upper()}, view {view}, disk {light}")
figures.save(fig, "15_mitsuba_round_trip")
print(f"Mitsuba vs photo {out['psnr_mitsuba_db']:.0f} dB, paper_repro.render vs photo {out['psnr_own_db']:.0f} dB, "
      f"Mitsuba vs paper_repro.render {render.psnr(out['mitsuba'], out['own']):.0f} dB")
