"""Real captures in and out: photo folders (linear EXR or 16-bit TIFF) and a geometry YAML.

A capture folder holds one image per photo of :func:`paper_repro.patterns.capture_plan`, named by
:attr:`paper_repro.patterns.Photo.name` (``w+040+000_k1.exr``, ``window.exr``, ``black.exr``,
optionally ``calibration.exr``), rectified to the sample plane, and ``geometry.yaml``:

.. code-block:: yaml

    setup: {T: [[1, 0], [0, -0.707], [0, 0.707]], t: [0, 3.34, 3.34], E: [0, -6.69, 6.69],
            aspect: 1.7778, meters_per_unit: 0.0845}
    sample: {size_units: 1.2}            # side of the rectified square, world units
    frequencies: {held_out: [[5, 0], [0, 5], ...]}   # extra verification frequencies, optional
    encoding: linear                     # photos must be linear (RAW-derived), not sRGB

:func:`import_capture` checks everything a real capture gets wrong and says which file and what:
missing or extra photos, mismatched sizes, 8-bit or gamma-encoded images, NaNs or negative values.
:func:`export_capture` writes a (simulated) capture in that form, for the round trip.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr
import yaml

from . import patterns
from .setup import Setup
from .store import PHOTO_KINDS, SCHEMA_VERSION, clipped_measurements, clipped_variable, photo_groups

SUFFIXES = (".exr", ".tif", ".tiff")


class ImportError_(ValueError):
    """A capture folder cannot be imported; the message names the file and the problem."""


def write_exr(path, image) -> None:
    """Write a float image (H, W) or (H, W, 3) as a linear float32 EXR."""
    import OpenEXR

    a = np.ascontiguousarray(np.asarray(image, dtype=np.float32))
    channels = {"RGB": a} if a.ndim == 3 else {"Y": a}
    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}, channels).write(str(path))


def read_photo(path) -> np.ndarray:
    """Read a linear photo (H, W, 3) float32 from EXR or 16-bit TIFF (scaled to [0, 1])."""
    path = Path(path)
    if path.suffix.lower() == ".exr":
        import OpenEXR

        try:
            ch = OpenEXR.File(str(path)).channels()
        except Exception as exc:  # noqa: BLE001
            raise ImportError_(f"{path.name}: not a readable EXR file ({exc})") from exc
        if "RGB" in ch:
            img = ch["RGB"].pixels
        elif all(c in ch for c in "RGB"):
            img = np.stack([ch[c].pixels for c in "RGB"], -1)
        elif "Y" in ch:
            img = np.repeat(ch["Y"].pixels[..., None], 3, -1)
        else:
            raise ImportError_(f"{path.name}: EXR has channels {sorted(ch)}, expected RGB or Y")
        return np.asarray(img, dtype=np.float32)
    import tifffile

    img = tifffile.imread(path)
    if img.dtype == np.uint8:
        raise ImportError_(f"{path.name}: 8-bit image; use linear 16-bit TIFF or EXR photos (8-bit JPEG/PNG-like data is gamma-encoded and too coarse)")
    if img.dtype != np.uint16:
        raise ImportError_(f"{path.name}: TIFF of type {img.dtype}, expected 16-bit unsigned")
    img = img.astype(np.float32) / 65535.0
    return np.repeat(img[..., None], 3, -1) if img.ndim == 2 else img[..., :3]


def _plan(geometry: dict) -> tuple[np.ndarray, list]:
    held = np.array(geometry.get("frequencies", {}).get("held_out", []), dtype=np.int64).reshape(-1, 2)
    freqs = np.concatenate([patterns.capture_frequencies(), held]) if len(held) else patterns.capture_frequencies()
    plan = patterns.capture_plan(freqs, calibration=False)
    return freqs, plan


def import_capture(photo_dir, geometry_yaml) -> xr.Dataset:
    """Read a capture folder into a capture Dataset (:mod:`paper_repro.store`'s schema, without the
    ground-truth variables). Raises :class:`ImportError_` naming the file and the problem."""
    photo_dir = Path(photo_dir)
    if not photo_dir.is_dir():
        raise ImportError_(f"{photo_dir}: no such folder")
    geometry = yaml.safe_load(Path(geometry_yaml).read_text())
    if geometry.get("encoding", "linear") != "linear":
        raise ImportError_(f"{geometry_yaml}: encoding is {geometry.get('encoding')!r}; photos must be linear (decode RAW without a tone curve)")
    try:
        g = geometry["setup"]
        setup = Setup(T=g["T"], t=g["t"], E=g["E"], aspect=g["aspect"], meters_per_unit=g.get("meters_per_unit", 1.0), name=g.get("name", "imported"))
    except (KeyError, TypeError, ValueError) as exc:
        raise ImportError_(f"{geometry_yaml}: bad 'setup' ({exc})") from exc
    freqs, plan = _plan(geometry)
    files = {p.stem: p for p in photo_dir.iterdir() if p.suffix.lower() in SUFFIXES}
    expected = [ph.name for ph in plan]
    missing = [n for n in expected if n not in files]
    extra = sorted(set(files) - set(expected) - {"calibration"})
    if missing:
        raise ImportError_(f"{photo_dir}: {len(missing)} photo(s) missing: {', '.join(missing[:8])}{' ...' if len(missing) > 8 else ''}")
    if extra:
        raise ImportError_(f"{photo_dir}: unexpected photo(s) {', '.join(extra[:8])} (not in the capture plan; wrong name or frequency?)")
    images, shape = [], None
    for name in expected:
        img = read_photo(files[name])
        if shape is None:
            shape = img.shape
        if img.shape != shape or img.ndim != 3 or img.shape[0] != img.shape[1]:
            raise ImportError_(f"{files[name].name}: size {img.shape}, expected a square {shape} like the other photos")
        if not np.all(np.isfinite(img)):
            raise ImportError_(f"{files[name].name}: contains NaN or infinite values")
        if img.min() < -1e-3:
            raise ImportError_(f"{files[name].name}: negative values (min {img.min():.3g}); photos must be linear, black-level subtracted")
        images.append(img)
    photos = np.stack(images)  # (n, H, W, 3)
    Z = patterns.photos_to_spectrum(photos, plan, freqs)  # (F, H, W, 3)
    n = shape[0]
    size_units = float(geometry.get("sample", {}).get("size_units", 1.2))
    u = (np.arange(n) + 0.5) * size_units / n - size_units / 2
    coords = _coords(plan, freqs, u)
    data = {
        "photos": (("photo", "y", "x", "channel"), photos.astype(np.float32)),
        "spectrum": (("frequency", "y", "x", "channel", "part"), np.stack([Z.real, Z.imag], -1).astype(np.float32)),
    }
    if "calibration" in files:
        data["calibration"] = (("y", "x", "channel"), read_photo(files["calibration"]))
    attrs = {
        "schema_version": SCHEMA_VERSION,
        "kind": "capture",
        "sample": geometry.get("name", photo_dir.name),
        "size": n,
        "sample_size_units": size_units,
        "setup": {"T": setup.T.tolist(), "t": setup.t.tolist(), "E": setup.E.tolist(), "aspect": setup.aspect, "meters_per_unit": setup.meters_per_unit, "name": setup.name},
        "photo_names": expected,
        "source": str(photo_dir),
    }
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    return ds.assign(clipped=clipped_variable(clipped_measurements(photos, photo_groups(ds))))


def _coords(plan, freqs, u) -> dict:
    n_capture = len(patterns.capture_frequencies())
    return {
        "photo": np.arange(len(plan)),
        "photo_kind": ("photo", np.array([PHOTO_KINDS[p.kind] for p in plan], np.int8)),
        "omega_x": ("photo", np.array([p.omega[0] for p in plan], np.int32)),
        "omega_y": ("photo", np.array([p.omega[1] for p in plan], np.int32)),
        "phase_k": ("photo", np.array([p.k for p in plan], np.int8)),
        "frequency": np.arange(len(freqs)),
        "freq_x": ("frequency", freqs[:, 0].astype(np.int32)),
        "freq_y": ("frequency", freqs[:, 1].astype(np.int32)),
        "held_out": ("frequency", (np.arange(len(freqs)) >= n_capture).astype(np.int8)),
        "x": ("x", u.astype(np.float32)),
        "y": ("y", u[::-1].astype(np.float32)),
        "channel": np.arange(3),
        "part": np.arange(2),
    }


def export_capture(ds: xr.Dataset, out_dir) -> Path:
    """Write a capture Dataset as a photo folder (linear EXR per photo) plus ``geometry.yaml``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for i, name in enumerate(ds.attrs["photo_names"]):
        write_exr(out / f"{name}.exr", ds.photos.values[i])
    if "calibration" in ds:
        write_exr(out / "calibration.exr", ds.calibration.values)
    held = np.stack([ds.freq_x.values, ds.freq_y.values], -1)[ds.held_out.values == 1]
    geometry = {
        "name": ds.attrs.get("sample", "capture"),
        "setup": ds.attrs["setup"],
        "sample": {"size_units": float(ds.attrs.get("sample_size_units", 1.2))},
        "frequencies": {"held_out": held.tolist()},
        "encoding": "linear",
    }
    (out / "geometry.yaml").write_text(yaml.safe_dump(geometry, sort_keys=False))
    return out
