# %% [markdown]
# # Figure 11: failure cases
#
# Materials that break the model's assumptions "will have an unexpected expression in the
# Fourier-space measurements and might misguide the model fit" (Sec. 8.2). The paper shows two:
#
# * **brushed metal**, whose lobe "is very narrow in the horizontal direction, and wider in the
#   vertical direction": the isotropic lobe model "captures overall color, brightness, and
#   texture, but is unable to reproduce the anisotropy" (the anisotropic lobe is replaced by a
#   moderately glossy isotropic one);
# * **a towel**, whose fibres and bumps shadow the screen light: the fit "reproduces the
#   appearance from the original capture direction, but does not generalize well to novel
#   views"; "the complex visibility caused by the fibers and bumps is mistaken for specularity".
#
# The simulator makes both (an anisotropic microfacet lobe; self-shadowing of the screen
# light). Below: photographs against renderings of the fits under the held-out disk lights, from
# the capture view and from the view turned by 90 degrees (one exposure per pair, PSNR on the
# rendering).

# %%
import numpy as np

from paper_repro import figures
from paper_repro.figures import panels
from paper_repro.pipeline import FAILURES, Workspace

ws = Workspace.from_env()
VIEWS = ("capture", "rotated90")

# %%
rows, labels, psnr = [], [], {}
for name in FAILURES:
    ds, renders = ws.capture(name), ws.renders(name)
    for li in range(len(ds.attrs["lights"])):
        for view in VIEWS:
            v = list(ds.attrs["views"]).index(view)
            psnr[name, view, li] = panels.psnr_note(renders["fresnel"][v, li], ds.relight.values[v, li])[0]
    row = []
    for view in VIEWS:
        v = list(ds.attrs["views"]).index(view)
        li = int(np.argmax([np.percentile(p, 99.9) for p in ds.relight.values[v]]))  # the brightest highlight
        E = ds.attrs["views"][view]["E"]
        photo, render = ds.relight.values[v, li], renders["fresnel"][v, li]
        (p, r), _ = panels.srgb([panels.orient(photo, E), panels.orient(render, E)])
        titles = (f"photograph, {view}", f"our result, {view}") if not rows else ("", "")
        row += [panels.Panel(p, titles[0]), panels.Panel(r, titles[1], note=f"{psnr[name, view, li]:.1f} dB")]
    rows.append(row)
    labels.append(name.upper())
fig = panels.grid(rows, row_labels=labels, size=2.1)
figures.save(fig, "11_fig11_failures")

# %% [markdown]
# ## What the fit made of them
# The brushed metal's true lobe is anisotropic: the simulator scales its roughness by
# `aniso` along the brushing and by `1/aniso` across it; the fit can only choose one isotropic
# width in between. The towel's true material has no specular lobe at all; whatever specular
# albedo the fit gives it explains the view-dependent darkening of self-shadowing.

# %%
res, truth = ws.result("brushed"), ws.capture("brushed")
s, k = np.median(truth.sigma.values), np.median(truth.aniso.values)
print(f"brushed: true lobe widths {s * k:.3f} along and {s / k:.4f} across the brushing; "
      f"fitted isotropic sigma (median) {np.median(res.sigma.values):.3f}")
res, truth = ws.result("towel"), ws.capture("towel")
spurious = res.a_s.values.mean(-1) > 0.05
print(f"towel: true specular albedo {truth.a_s.values.max():.2f}; fitted specular albedo above 0.05 on {spurious.mean():.1%} "
      f"of the pixels (largest {res.a_s.values.mean(-1).max():.2f}); normal error median {ws.metrics('towel')['normal_median_deg']:.1f} deg")

# %% [markdown]
# ## PSNR (dB) under each disk light

# %%
for name in FAILURES:
    for view in VIEWS:
        vals = [psnr[name, view, li] for li in range(3)]
        print(f"{name:>8} {view:>10}: " + " / ".join(f"{p:.1f}" for p in vals) + f"   (mean {np.mean(vals):.1f})")
