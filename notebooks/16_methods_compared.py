# %% [markdown]
# # The paper's method, this project's default, and further screen placements
#
# Not a paper figure. The same capture of ECO (paper over a glossy base with a very wide lobe)
# fitted four ways:
#
# - **the paper's method** (`FitConfig.paper()`: App. C's lobe, App. E's priors, no restarts
#   beyond the basic one);
# - **this project's default** (`FitConfig()`: the Beckmann microfacet lobe's moments in place of
#   App. C's linearised lobe, and the restarts of `paper_repro.fit.restarts`);
# - **the default with a second screen placement**: the screen turned by 90 degrees about the
#   sample, the camera fixed, both captures fitted jointly (`paper_repro.fit.placements`; a
#   capture extension beyond the paper);
# - **the default with the screen tilted twice**: two more captures with the screen tilted 25
#   degrees towards the sample's normal and 20 degrees away from it, all three fitted jointly.
#
# ## What you will learn
# - why a wide, weak lobe and the diffuse term trade against each other when the screen stands
#   in one place, and how that shows at a view the capture never saw;
# - what the microfacet lobe changes (the renderer's floor at grazing views) and what it cannot
#   (the albedos along the trade);
# - what further screen placements buy: each pixel sees another part of its lobe against the
#   same diffuse term, and a tilted screen shows the lobes of normals whose mirror direction
#   misses the screen in its first place.
#
# Each fit is drawn by the renderer of its own lobe (`fit.results.render_lobe`).

# %%
import numpy as np

from paper_repro import evaluate, figures
from paper_repro.figures import panels
from paper_repro.fit import FitConfig, reconstruct
from paper_repro.pipeline import Workspace

ws = Workspace.from_env()
name = "eco"
truth, emission = ws.capture(name), ws.monitor(ws.screen(name))
fits = {"paper's method": reconstruct(truth, emission, FitConfig.paper(), progress=False),
        "default": ws.result(name),
        "default, two placements": ws.result(name, placements=(90,)),
        "default, screen tilted": ws.result(name, placements=("tilt-25", "tilt20"))}

# %% [markdown]
# ## The maps against the truth
# Median relative error of the diffuse and specular albedos, median normal error, and the relit
# PSNR at every view (the worst of the three screen disks) against the simulator's photographs.

# %%
table = {}
for label, res in fits.items():
    m = evaluate.evaluate(res, truth, relight=False)
    psnr = evaluate.psnr_table(evaluate.relight_renderings(res, truth, emission=emission), truth)
    table[label] = {"a_d": m["a_d_median_rel"], "a_s": m["a_s_median_rel"], "normals": m["normal_median_deg"],
                    "psnr": {v: p["min"] for v, p in psnr.items()}}
views = list(next(iter(table.values()))["psnr"])
print(f"{'':>24} {'a_d':>6} {'a_s':>6} {'normal':>7}  " + " ".join(f"{v:>10}" for v in views))
for label, t in table.items():
    print(f"{label:>24} {t['a_d']:6.2f} {t['a_s']:6.2f} {t['normals']:6.1f}°  " + " ".join(f"{t['psnr'][v]:8.0f} dB" for v in views))

# %% [markdown]
# ## At the grazing view
# The photograph and each fit relit at the grazing view (15 degrees) under the disk with the
# most highlight, one exposure per row; below, each fit's diffuse albedo error. Along the trade
# a fit puts too much of the lobe into `a_d`: it renders the base too bright and the highlight too
# dim away from the capture view.

# %%
VIEW = "grazing"
v = list(truth.attrs["views"]).index(VIEW)
photos = truth.relight.values[v]
li = int(np.argmax([np.percentile(p, 99.9) for p in photos]))
E = truth.attrs["views"][VIEW]["E"]
renders = [evaluate.relight_renderings(res, truth, emission=emission)[v, li] for res in fits.values()]
shown, _ = panels.srgb([panels.orient(a, E) for a in [photos[li]] + renders])
row = [panels.Panel(shown[0], "photograph")]
row += [panels.Panel(img, label, note=panels.psnr_note(r, photos[li])[1]) for img, label, r in zip(shown[1:], fits, renders)]
errors = [None] + [panels.Panel(panels.error_maps({k: res[k].values for k in ("a_d", "a_s", "sigma", "gamma", "normal")}, truth)["a_d_rel"],
                                "a_d error", cmap="magma", vmin=0, vmax=1, label="relative") for res in fits.values()]
fig = panels.grid([row, errors], size=2.1)
figures.save(fig, "16_methods_compared")
