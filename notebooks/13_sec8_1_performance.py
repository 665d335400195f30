# %% [markdown]
# # Sec. 8.1: performance
#
# The paper's Matlab implementation took about two hours per dataset on a quad-core laptop
# (Intel Core i7-Q820): the regularized low-resolution phase 15 minutes, the high-resolution
# per-pixel solve 1.5 hours, the final upsampling 10 minutes. "Most of the computation time is
# spent evaluating the model and its derivatives."
#
# This notebook puts the same three stages of this project next to them. The numbers come from
# `make bench` (`figures/benchmark.json`: a 1024 x 1024 capture on this project's 2-core CPU,
# compilation included, as on a machine's first fit; a second run finds the compiled programs in
# JAX's persistent cache), not from this run: timings are measured in the benchmark, side by
# side, never in a notebook whose output is compared by nbval.

# %%
import json

import matplotlib.pyplot as plt
import numpy as np

from paper_repro import figures
from paper_repro.pipeline import ROOT, Workspace

bench = json.loads((ROOT / "figures" / "benchmark.json").read_text())
fit = bench["fit"]
t = fit["timings_s"]
paper = fit["paper_matlab_quad_core_s"]

# %% [markdown]
# ## The stages, grouped as the paper groups them
# Coupled = the regularized 32/64/128 stages with the upsampling between them; per pixel = the
# independent 512 x 512 solve (with the normal search of outlier pixels); upsampling = Sec. 7.2
# to the full 1024 x 1024. Loading the capture (reading the spectra and the saturation mask) and
# this project's per-pixel error bars (`fit.uncertainty`) have no counterpart in the paper's
# breakdown and are counted on their own.

# %%
ours = {
    "load": t["load"],
    "coupled": sum(v for k, v in t.items() if k.startswith("coupled_")) + t["upsample_to_per_pixel"],
    "per_pixel": t["per_pixel"],
    "upsample": t["upsample_to_data"],
    "uncertainty": t.get("uncertainty", 0.0),
}
stages = ["coupled", "per_pixel", "upsample"]
labels = {"load": "load", "coupled": "low-res,\nregularized", "per_pixel": "high-res,\nper pixel", "upsample": "final\nupsampling"}

fig, ax = plt.subplots(figsize=(7.5, 4), constrained_layout=True)
x = np.arange(len(stages))
ax.bar(x - 0.2, [paper[s] for s in stages], 0.4, label="paper (Matlab, 4-core laptop)", color="0.6")
ax.bar(x + 0.2, [ours[s] for s in stages], 0.4, label=f"paper-repro ({bench['machine']['cpus']}-core CPU, JAX)", color="C0")
ax.set_yscale("log")
ax.set_xticks(x, [labels[s] for s in stages])
ax.set_ylabel("seconds (log scale)")
ax.set_title(f"reconstruction of a {fit['size']} x {fit['size']} capture, by stage")
ax.legend(loc="upper right")
for xi, s in zip(x, stages):
    ax.annotate(f"{paper[s] / ours[s]:.0f}x", (xi, max(paper[s], ours[s]) * 1.3), ha="center")
ax.set_ylim(1, paper["per_pixel"] * 6)
figures.save(fig, "13_sec8_1_performance")

# %% [markdown]
# ## The table

# %%
print(f"{'stage':<12}{'paper (s)':>11}{'ours (s)':>10}")
for s in stages:
    print(f"{s:<12}{paper[s]:>11.0f}{ours[s]:>10.0f}")
print(f"{'total':<12}{paper['total']:>11.0f}{t['total']:>10.0f}   (ours includes {ours['load']:.0f} s of loading, {ours['uncertainty']:.0f} s of error bars)")
print(f"peak memory {fit['peak_rss_gib']:.1f} GiB (goal {fit['goal_peak_rss_gib']:.0f}); total goal {fit['goal_total_s']:.0f} s")
print(f"with the compiled programs already in the cache (every later fit): total {fit['warm']['timings_s']['total']:.0f} s")
if "fit_ggx" in bench:  # `paper-repro bench --fit-lobe ggx`: the GGX lobe's price, beside the default's in one run
    g = bench["fit_ggx"]
    print(f"GGX lobe (FitConfig(lobe='ggx')): total {g['timings_s']['total']:.0f} s, "
          f"{g['timings_s']['total'] / g['default_lobe']['total_s']:.1f} x the default lobe's fit in the same run")

# %% [markdown]
# ## The fits behind this run's figures
# The workspace's fits store their own stage timings (at this run's size; not printed, since
# they vary from run to run).

# %%
ws = Workspace.from_env()
rows = {name: ws.result(name).attrs["timings_s"] for name in ("mix", "pynchon", "eco", "crumpled", "tile", "bluebook")}
fig, ax = plt.subplots(figsize=(7.5, 3.2), constrained_layout=True)
bottom = np.zeros(len(rows))
keys = ["load", "coupled", "per_pixel", "uncertainty", "upsample_to_data"]
for key in keys:
    vals = np.array([sum(v for k, v in r.items() if k.startswith(key) or (key == "coupled" and k == "upsample_to_per_pixel")) for r in rows.values()])
    ax.barh(list(rows), vals, left=bottom, label=key.replace("_", " "))
    bottom += vals
ax.set_xlabel("seconds")
ax.set_title(f"this run's fits at {ws.size} x {ws.size}")
ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
ax.invert_yaxis()
figures.save(fig, "13_sec8_1_workspace_fits")
