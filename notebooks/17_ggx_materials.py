# %% [markdown]
# # Materials with long-tailed lobes: the Beckmann lobe against the GGX lobe
#
# Not a paper figure. Two simulated materials outside the model's default family, each captured
# once with the paper's setup and fitted twice, with the same data and the same stages:
#
# - **PLASTIC**: moulded plastic, GGX (Trowbridge-Reitz) lobes of alpha 0.05-0.15 and the exact
#   Fresnel of a dielectric of index 1.5, over coloured diffuse parts;
# - **COPPER**: polished and hammered copper, GGX lobes of alpha 0.02-0.06, a conductor's
#   Fresnel, no diffuse albedo at all.
#
# The fits: **the default lobe** (`FitConfig.lobe = "microfacet"`: App. C's two Gaussians,
# each corrected towards a Beckmann microfacet lobe), **the GGX lobe** (`"ggx"`: each of the two
# lobes a GGX lobe, drawn as four Gaussians so that its spectrum stays closed-form), and **the
# GGX lobe told the material's Fresnel law**, which the fit carries across the lobe in place of
# Schlick's curve at `F0 = 0.06`: PLASTIC's index (`FitConfig.ior = 1.5`, `fit --ior 1.5`, the
# exact dielectric's law), and that COPPER is a metal (`FitConfig.metal`, `fit --metal`:
# Schlick's curve at a metal's grey `F0 = 0.7`, nearly flat).
#
# ## What you will learn
# - how a lobe's tail, which a Gaussian does not have, ends up in the diffuse albedo, and why
#   that only shows away from the capture view;
# - what the GGX lobe changes: the albedos, and the highlight's falloff at new views;
# - why a metal needs its own Fresnel at new views (`fresnel="conductor"`): a dielectric's
#   reflectance rises towards grazing, a metal's, already high, barely does;
# - what a known index of refraction buys a plastic, and knowing it is a metal buys copper, in
#   the fit and at new views.
#
# Each fit is relit by the renderer with its own lobe (`fit.results.render_lobe`), and each
# sample with its own kind of Fresnel (`evaluate.sample_fresnel`: COPPER as a metal, PLASTIC as
# the dielectric of index 1.5, `render.Dielectric(1.5)`).

# %%
import dataclasses

import numpy as np

from paper_repro import evaluate, figures
from paper_repro.figures import panels
from paper_repro.pipeline import Workspace

ws = Workspace.from_env()
LOBES = {"default lobe": ws, "GGX lobe": dataclasses.replace(ws, lobe="ggx"),
         "GGX lobe, its law": dataclasses.replace(ws, lobe="ggx", known_fresnel=True)}
SAMPLES = {"plastic": "ior 1.5", "copper": "a metal"}  # the law each is told
truths = {name: ws.capture(name) for name in SAMPLES}
fits = {(name, label): LOBES[label].result(name) for name in SAMPLES for label in LOBES}

# %% [markdown]
# ## The maps against the truth
# The median diffuse albedo (COPPER's truth has none) and its relative error, the specular
# albedo's relative error where the lobe is strong enough to score, and the relit PSNR at every
# view (the worst of the three screen disks) against the simulator's photographs.

# %%
renders, table = {}, {}
for (name, label), res in fits.items():
    truth = truths[name]
    renders[name, label] = evaluate.relight_renderings(res, truth)
    m = evaluate.evaluate(res, truth, relight=False)
    table[name, label] = (float(np.median(res.a_d.values)), m["a_d_median_rel"], m.get("a_s_median_rel", float("nan")),
                          {v: p["min"] for v, p in evaluate.psnr_table(renders[name, label], truth).items()})
views = list(next(iter(table.values()))[3])
print(f"{'':>30} {'a_d':>5} {'a_d err':>8} {'a_s err':>8}  " + " ".join(f"{v:>10}" for v in views))
for (name, label), (a_d, e_d, e_s, psnr) in table.items():
    err_d = "-" if name == "copper" else f"{e_d:.2f}"
    print(f"{name + ', ' + label:>30} {a_d:5.2f} {err_d:>8} {e_s:8.2f}  " + " ".join(f"{psnr[v]:8.0f} dB" for v in views))

# %% [markdown]
# ## At the grazing view
# The photograph and each fit relit at the grazing view (15 degrees) under the disk with the
# most highlight. With the default lobe the fit explains the lobe's tail as diffuse albedo: at the
# capture view the sum is right, away from it the base is too bright and the highlight too dim.

# %%
VIEW = "grazing"
rows = []
for name in SAMPLES:
    truth = truths[name]
    v = list(truth.attrs["views"]).index(VIEW)
    photos = truth.relight.values[v]
    li = int(np.argmax([np.percentile(p, 99.9) for p in photos]))
    E = truth.attrs["views"][VIEW]["E"]
    relit = [renders[name, label][v, li] for label in LOBES]
    labels = [label.replace("its law", SAMPLES[name]) for label in LOBES]
    shown, _ = panels.srgb([panels.orient(a, E) for a in [photos[li]] + relit])
    rows.append([panels.Panel(shown[0], f"{name}: photograph")]
                + [panels.Panel(img, label, note=panels.psnr_note(r, photos[li])[1]) for img, label, r in zip(shown[1:], labels, relit)])
fig = panels.grid(rows, size=2.1)
figures.save(fig, "17_ggx_materials")

# %% [markdown]
# The GGX lobe takes the tail out of the diffuse albedo (COPPER's from about a third of its
# specular albedo to near 0) and keeps the highlight's falloff at the new views. PLASTIC's exact
# dielectric Fresnel, which Schlick's curve with `F0 = 0.06` follows only roughly across a wide
# lobe, is what the known index takes out of the fit; COPPER's law, nearly flat where Schlick's
# at `F0 = 0.06` rises towards grazing, is what telling the fit it is a metal puts in. What is
# left: COPPER's grazing view, where the renderer's Schlick curve with the pixel's own `F0` misses
# the conductor's law and one capture leaves the lobe's far side unseen (`figures/README.md`,
# "The GGX lobe").
