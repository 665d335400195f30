# %% [markdown]
# # Figure 10: Fresnel at a grazing view
#
# The model has no Fresnel term during the fit: the specular albedo it recovers holds the
# Fresnel factor of the capture geometry (45 degrees). After the fit, the paper divides it by
# Schlick's approximation at the capture geometry and multiplies Schlick's factor back in at
# render time, with $F_0 = 0.06$ (Sec. 5.2). Fig. 10 shows each dataset from "a significantly
# lower viewing angle than the 45 degree angle used for capture": rendered without accounting
# for the change in Fresnel reflectance (left), with it (middle), and photographed (right).
#
# Here "without Fresnel" is the rendering with Schlick's factor frozen at the capture geometry
# (renders key `capture_fresnel`), "with Fresnel" evaluates it at the new geometry (`fresnel`),
# and the photograph is the simulator's (its BRDF has a true Schlick-Fresnel microfacet lobe).
# Each row shares one exposure.

# %%
import numpy as np

from paper_repro import figures
from paper_repro.figures import panels
from paper_repro.pipeline import SAMPLES, Workspace

ws = Workspace.from_env()
VIEW = "grazing"

# %%
rows, table = [], {}
for name in SAMPLES:
    ds, renders = ws.capture(name), ws.renders(name)
    v = list(ds.attrs["views"]).index(VIEW)
    photos = ds.relight.values[v]
    li = int(np.argmax([np.percentile(p, 99.9) for p in photos]))  # the disk with the most highlight
    without, with_, photo = renders["capture_fresnel"][v, li], renders["fresnel"][v, li], photos[li]
    keys = ("capture_fresnel", "fresnel")
    table[name] = {
        "shown": (panels.psnr_note(without, photo)[0], panels.psnr_note(with_, photo)[0]),
        "all": tuple(float(np.mean([panels.psnr_note(renders[k][v, j], photos[j])[0] for j in range(len(photos))])) for k in keys),
        "median": tuple(float(np.mean([panels.median_error(renders[k][v, j], photos[j]) for j in range(len(photos))])) for k in keys),
    }
    E = ds.attrs["views"][VIEW]["E"]
    shown, _ = panels.srgb([panels.orient(a, E) for a in (without, with_, photo)])
    titles = ["without Fresnel", "with Fresnel", "photograph"] if not rows else ["", "", ""]
    notes = [f"{table[name]['shown'][0]:.1f} dB", f"{table[name]['shown'][1]:.1f} dB", ""]
    rows.append([panels.Panel(img, t, note=n) for img, t, n in zip(shown, titles, notes)])
fig = panels.grid(rows, row_labels=[n.upper() for n in SAMPLES], size=2.0)
figures.save(fig, "10_fig10_fresnel")

# %% [markdown]
# ## Renderings against the photograph
# PSNR for the disk shown and averaged over the three disk lights; and, since a few mis-fitted
# pixels (spurious highlights, which Fresnel brightens too at grazing angles) can dominate the
# PSNR, the median absolute error relative to the photo's peak, averaged over the disks.
# Accounting for Fresnel should bring the rendering closer to the photograph.

# %%
print(f"{'':>9} {'PSNR shown (dB)':>16} {'PSNR mean (dB)':>16} {'median error (%)':>17}")
print(f"{'dataset':>9} {'without':>8}{'with':>8} {'without':>8}{'with':>8} {'without':>8}{'with':>9}")
for name, t in table.items():
    print(f"{name:>9} {t['shown'][0]:8.1f}{t['shown'][1]:8.1f} {t['all'][0]:8.1f}{t['all'][1]:8.1f} "
          f"{100 * t['median'][0]:8.2f}{100 * t['median'][1]:9.2f}")
by_psnr = sum(t["all"][1] > t["all"][0] for t in table.values())
by_median = sum(t["median"][1] < t["median"][0] for t in table.values())
print(f"with Fresnel closer to the photo in {by_psnr} of {len(table)} datasets by mean PSNR, {by_median} by median error")
