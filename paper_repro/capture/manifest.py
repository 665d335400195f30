"""``data_manifest.yaml``: the datasets, how they are made, and the statistics they must reproduce.

Each entry names its sample, size, seed, store, the CLI call and make target that produce it, and
``summary``: rounded statistics of the store (mean DC spectrum and mean window photo per channel,
mean ground-truth albedos), a content signature of every variable (:func:`signature`) and a
digest of the attributes (:func:`attributes_digest`), which :func:`verify` recomputes.
:func:`summarize` computes them.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import xarray as xr
import yaml

from .store import COMPLETE_CHUNKS, StoreError, open_capture

TOLERANCE = 1e-4
"""Absolute tolerance of the rounded statistics."""
SIGNATURE_RTOL = 1e-4
"""Relative tolerance of a content signature, of the variable's mean magnitude: far above the
rounding differences of a simulation on another machine, far below any edit of the data."""
UNSIGNED_ATTRS = ("source", COMPLETE_CHUNKS)
"""Attributes left out of :func:`attributes_digest` (where a store was made from, how it was written)."""


def _signs(n: int, k: int) -> np.ndarray:
    """A fixed pseudo-random +-1 sequence of length ``n`` for axis ``k`` (integer hashing: the same
    on every machine)."""
    i = np.arange(n, dtype=np.uint64) * np.uint64(2654435761) + np.uint64(40503 * (k + 1))
    return 1.0 - 2.0 * ((i >> np.uint64(13)) & np.uint64(1)).astype(np.float64)


def signature(var: xr.DataArray) -> list[float]:
    """Content signature of a variable: its mean, mean magnitude and mean after multiplying by a
    fixed +-1 pattern along each axis (so a negation, a mirror image, a zeroed or replaced part
    changes it); computed chunk by chunk."""
    x = var.astype(np.float64)
    w = 1.0
    for k, d in enumerate(var.dims):
        w = w * xr.DataArray(_signs(var.sizes[d], k), dims=(d,))
    return [float(v) for v in (x.mean().values, abs(x).mean().values, (x * w).mean().values)]


def attributes_digest(ds: xr.Dataset) -> str:
    """SHA-256 (16 hex digits) of a store's attributes (geometry, camera, display, sample, seed,
    photo names...), but :data:`UNSIGNED_ATTRS`."""
    attrs = {k: v for k, v in ds.attrs.items() if k not in UNSIGNED_ATTRS}
    return hashlib.sha256(json.dumps(attrs, sort_keys=True, default=str).encode()).hexdigest()[:16]


def signature_problems(got: dict, want: dict) -> list[str]:
    """The variables whose signatures differ (or are missing or extra)."""
    problems = []
    for name in sorted(set(got) | set(want)):
        if name not in got:
            problems.append(f"variable {name} is missing")
        elif name not in want:
            problems.append(f"variable {name} is not in the manifest")
        elif not np.allclose(got[name], want[name], rtol=0, atol=SIGNATURE_RTOL * max(abs(want[name][1]), 1e-12)):
            problems.append(f"variable {name} differs from the manifest (signature {got[name]}, manifest says {want[name]})")
    return problems


def summarize(ds) -> dict:
    """Summary statistics of a capture store (rounded floats)."""
    dc = ds.spectrum.isel(frequency=0, part=0).mean(("y", "x")).values
    win = ds.photos.isel(photo=int(np.flatnonzero(ds.photo_kind.values == 1)[0])).mean(("y", "x")).values
    r = lambda a: [round(float(v), 6) for v in np.atleast_1d(a)]
    return {
        "mean_dc": r(dc),
        "mean_window_photo": r(win),
        "mean_a_d": r(ds.a_d.mean(("y", "x")).values),
        "mean_a_s": r(ds.a_s.mean(("y", "x")).values),
        "mean_sigma": r(ds.sigma.mean().values)[0],
        "attributes": attributes_digest(ds),
        "signatures": {name: [float(f"{v:.10g}") for v in signature(ds[name])] for name in sorted(ds.data_vars)},
    }


def load(path="data_manifest.yaml") -> dict:
    return yaml.safe_load(Path(path).read_text())


def verify(manifest="data_manifest.yaml", data="data", size: int | None = None) -> list[str]:
    """Problems found: stores missing or invalid, statistics that differ from the manifest's
    (only the entries of ``size`` when given; a manifest with no such entry is a problem too)."""
    problems = []
    entries = [e for e in load(manifest).get("datasets", []) if size is None or e["size"] == size]
    if not entries:
        return [f"{manifest} lists no datasets" + (f" of size {size}" if size else "")]
    for entry in entries:
        path = Path(data) / entry["store"]
        try:
            ds = open_capture(path)
        except StoreError as exc:
            problems.append(f"{entry['id']}: {exc}")
            continue
        for key in ("sample", "size", "seed"):
            if ds.attrs.get(key) != entry[key]:
                problems.append(f"{entry['id']}: store has {key} = {ds.attrs.get(key)!r}, manifest says {entry[key]!r}")
        got = summarize(ds)
        for key, want in entry.get("summary", {}).items():
            if key == "signatures":
                problems += [f"{entry['id']}: {p}" for p in signature_problems(got[key], want)]
            elif key == "attributes":
                if got[key] != want:
                    problems.append(f"{entry['id']}: the attributes differ from the manifest's (digest {got[key]}, manifest says {want}): "
                                    "geometry, camera or generator settings changed")
            elif not np.allclose(got[key], want, atol=TOLERANCE, rtol=0):
                problems.append(f"{entry['id']}: {key} is {got[key]}, manifest says {want}")
    return problems


STANDS_IN_FOR = {
    "paper": "the sheet of white paper of the monitor calibration (App. A)",
    "paper_laptop": "the same white paper in front of the laptop screen: BLUEBOOK's monitor calibration",
    "mix": "MIX (Sec. 8, Fig. 6-7): paper, cardboard, tape, pencil marks, steep slopes",
    "pynchon": "PYNCHON: worn glossy plastic book cover, scratches and scuffs, heavy-tailed lobes",
    "eco": "ECO: heavy paper jacket with debossed letters, a shiny swirl, very wide specular",
    "crumpled": "CRUMPLED: crumpled paper with near-mirror tape (sigma near 0.004)",
    "tile": "TILE: moderately specular tile, repeating texture, steep holes",
    "bluebook": "BLUEBOOK (Fig. 8): worn laminated book cover, laptop screen",
    "brushed": "failure case of Fig. 11: anisotropic brushed metal",
    "towel": "failure case of Fig. 11: towel with self-shadowing",
    "satin": "material outside the model's family: satin paint/fabric, a weak wide GGX lobe (Schlick) over a two-coloured woven diffuse base",
    "plastic": "material outside the model's family: moulded plastic, exact dielectric Fresnel (IOR 1.5, a_s = 0.04), GGX alpha 0.05-0.15, coloured diffuse",
    "copper": "material outside the model's family: polished and hammered copper, conductor Fresnel (complex IOR per RGB), GGX alpha 0.02-0.06, no diffuse",
    "layered": "material outside the model's family: lacquered wood, narrow and wide GGX lobes weighted 0.3/0.7, dielectric Fresnel, diffuse grain",
}


def entry(name: str, size: int, seed: int = 0, summary: dict | None = None) -> dict:
    """The manifest entry of sample ``name`` at ``size``."""
    store = f"{name}_{size}.zarr"
    return {
        "id": f"{name}_{size}",
        "stands_in_for": STANDS_IN_FOR[name],
        "sample": name,
        "size": size,
        "seed": seed,
        "generator": "paper_repro.simulate.capture.simulate (default Quadrature, Camera)",
        "store": store,
        "make": f"make data SIZE={size}",
        "cli": f"paper-repro simulate {name} --size {size} --seed {seed} --out data/{store}",
        "summary": summary or {},
    }


def update(manifest="data_manifest.yaml", data="data", size: int = 128) -> dict:
    """Rewrite the manifest's entries for ``size`` with the statistics of the stores in ``data``."""
    path = Path(manifest)
    doc = load(path) if path.exists() else {"schema_version": 1, "datasets": []}
    keep = [e for e in doc.get("datasets", []) if e.get("size") != size]
    new = []
    for name in STANDS_IN_FOR:
        ds = open_capture(Path(data) / f"{name}_{size}.zarr")
        new.append(entry(name, size, int(ds.attrs["seed"]), summarize(ds)))
    doc["datasets"] = keep + new
    header = path.read_text().split("schema_version")[0] if path.exists() else ""
    path.write_text(header + yaml.safe_dump({"schema_version": doc.get("schema_version", 1), "datasets": doc["datasets"]}, sort_keys=False, width=120))
    return doc
