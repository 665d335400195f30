# %% [markdown]
# # Figure 7: the model fits, component by component
#
# The paper's Fig. 7 shows, for each dataset, the recovered diffuse albedo $a_d$, specular
# albedo $a_s$, glossiness (shown as $1/\sigma$), kurtosis $\gamma$ and the normal map,
# "exaggerated by a factor of two for display purposes". All datasets were solved with the
# same optimizer settings (Sec. 8).
#
# The simulated captures come with their ground truth, so here each fit is drawn beside the
# truth and the error maps (relative albedo errors, absolute errors of $\log\sigma$ and
# $\gamma$, normal angle error in degrees; grey where the truth has no visible specular lobe,
# where $a_s$, $\sigma$ and $\gamma$ are not observable). $a_s$ is the Fresnel-corrected
# specular albedo (Sec. 5.2: divided by Schlick's factor at the capture geometry).
# Glossiness and kurtosis of fit and truth share one colour bar.

# %%
import matplotlib.pyplot as plt

from paper_repro import figures
from paper_repro.figures import panels
from paper_repro.pipeline import SAMPLES, Workspace

ws = Workspace.from_env()
fits = {name: panels.maps_of(ws.result(name)) for name in SAMPLES}
truths = {name: panels.maps_of(ws.capture(name)) for name in SAMPLES}

# %% [markdown]
# ## Overview: the fitted maps of every dataset (the layout of the paper's figure)

# %%
ranges = panels.map_ranges(*fits.values())
rows = [panels.map_row(fits[name], ranges, titles=(i == 0)) for i, name in enumerate(SAMPLES)]
fig = panels.grid(rows, row_labels=[n.upper() for n in SAMPLES], size=1.9, column_colorbars=True)
figures.save(fig, "07_fig7_maps")

# %% [markdown]
# ## Each dataset: fit, ground truth and errors

# %%
for name in SAMPLES:
    fit, truth = fits[name], truths[name]
    r = panels.map_ranges(fit, truth)
    rows = [panels.map_row(fit, r), panels.map_row(truth, r, titles=False), panels.error_row(panels.error_maps(fit, truth))]
    fig = panels.grid(rows, row_labels=["fit", "ground truth", "error"], title=name.upper(), size=1.9)
    figures.save(fig, f"07_fig7_maps_{name}")
    plt.close(fig)

# %% [markdown]
# ## The errors in numbers
# Medians over pixels (the specular albedo over pixels with a visible lobe), from
# `paper_repro.evaluate` (rounded).

# %%
print(f"{'dataset':>9} {'normal med':>10} {'normal p95':>10} {'a_d rel':>8} {'a_s rel':>8}  (degrees, relative)")
for name in SAMPLES:
    m = ws.metrics(name)
    print(f"{name:>9} {m['normal_median_deg']:10.2f} {m['normal_p95_deg']:10.2f} {m['a_d_median_rel']:8.2f} {m.get('a_s_median_rel', float('nan')):8.2f}")
