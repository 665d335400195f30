"""Real captures in and out: photo folders (linear EXR or 16-bit TIFF) and a geometry YAML.

A capture folder holds one image per photo of :func:`paper_repro.capture.patterns.capture_plan`, named by
:attr:`paper_repro.capture.patterns.Photo.name` (``w+040+000_k1.exr``, ``window.exr``, ``black.exr``,
optionally ``calibration.exr``), rectified to the sample plane, and ``geometry.yaml``:

.. code-block:: yaml

    setup: {T: [[1, 0], [0, -0.707], [0, 0.707]], t: [0, 3.34, 3.34], E: [0, -6.69, 6.69],
            aspect: 1.7778, meters_per_unit: 0.0845}
    sample: {size_units: 1.2}            # side of the rectified square, world units
    frequencies: {held_out: [[5, 0], [0, 5], ...]}   # extra verification frequencies, optional
    encoding: linear                     # photos must be linear (RAW-derived), not sRGB
    clip_level: 0.999                    # where the camera saturates, optional (see import_capture)

:func:`import_capture` checks everything a real capture gets wrong and says which file and what:
missing or extra photos, mismatched sizes, 8-bit or gamma-encoded images, NaNs or negative values.
:func:`export_capture` writes a (simulated) capture in that form, for the round trip.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr
import yaml

from ..errors import UserError
from ..capture import patterns
from ..capture.setup import Setup
from .store import PHOTO_KINDS, SCHEMA_VERSION, clipped_measurements, clipped_variable, photo_groups

SUFFIXES = (".exr", ".tif", ".tiff")
TIFF_CLIP_LEVEL = 1.0
"""16-bit TIFF photos are clipped at their integer maximum (65535, read as 1.0)."""


class ImportError_(UserError):
    """A capture folder cannot be imported; the message names the file and the problem."""


def write_exr(path, image) -> None:
    """Write a float image (H, W) or (H, W, 3) as a linear float32 EXR."""
    import OpenEXR  # lazy: only EXR files need it

    a = np.ascontiguousarray(np.asarray(image, dtype=np.float32))
    channels = {"RGB": a} if a.ndim == 3 else {"Y": a}
    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}, channels).write(str(path))


def read_photo(path) -> np.ndarray:
    """Read a linear photo (H, W, 3) float32 from EXR or 16-bit TIFF (scaled to [0, 1])."""
    path = Path(path)
    if path.suffix.lower() == ".exr":
        import OpenEXR  # lazy: only EXR files need it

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
    import tifffile  # lazy: only TIFF files need it

    try:
        img = tifffile.imread(path)
    except Exception as exc:  # noqa: BLE001
        raise ImportError_(f"{path.name}: not a readable TIFF file ({exc})") from exc
    if img.ndim == 3 and img.shape[0] in (3, 4) and img.shape[-1] not in (3, 4):
        img = np.moveaxis(img, 0, -1)  # planar (separate) RGB -> interleaved
    if img.ndim not in (2, 3) or (img.ndim == 3 and img.shape[-1] not in (3, 4)):
        raise ImportError_(f"{path.name}: TIFF of shape {img.shape}, expected a grey (H, W) or colour (H, W, 3) image")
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


def load_geometry(path) -> tuple[dict, Setup, float]:
    """Read and check a geometry YAML (module doc): (the document, its setup, the sample's side in
    world units). Raises :class:`ImportError_` for a missing, malformed or impossible geometry."""
    path = Path(path)
    try:
        geometry = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ImportError_(f"{path}: no such geometry file (paper-repro export-photos writes an example)") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ImportError_(f"{path}: cannot read the geometry ({exc})") from None
    except yaml.YAMLError as exc:
        raise ImportError_(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(geometry, dict) or not isinstance(geometry.get("setup"), dict):
        raise ImportError_(f"{path}: expected a mapping with a 'setup' entry (T, t, E, aspect), got {type(geometry).__name__}"
                           " (see paper_repro.capture.photo_io for the format)")
    if geometry.get("encoding", "linear") != "linear":
        raise ImportError_(f"{path}: encoding is {geometry.get('encoding')!r}; photos must be linear (decode RAW without a tone curve)")
    try:
        g = geometry["setup"]
        setup = Setup(T=g["T"], t=g["t"], E=g["E"], aspect=g["aspect"], meters_per_unit=g.get("meters_per_unit", 1.0), name=g.get("name", "imported"))
        sample = geometry.get("sample") or {}
        size_units = float(sample.get("size_units", 1.2))
        geometry_problems(setup, size_units)
    except KeyError as exc:
        raise ImportError_(f"{path}: 'setup' lacks {exc} (it needs T, t, E and aspect)") from None
    except (TypeError, ValueError, AttributeError) as exc:
        raise ImportError_(f"{path}: bad geometry: {exc}") from None
    return geometry, setup, size_units


def geometry_problems(setup: Setup, size_units: float) -> None:
    """Raise ``ValueError`` saying what to change when the capture geometry cannot be fitted: a
    sample of no size, a screen below the sample plane, or one whose front (the normal
    ``T[:,0] x T[:,1]``) does not face every corner of the sample."""
    if not np.isfinite(size_units) or size_units <= 0:
        raise ValueError(f"sample size_units must be > 0, got {size_units}")
    if setup.t[2] <= 0:
        raise ValueError(f"the screen's centre t = {setup.t.tolist()} is not above the sample plane z = 0")
    h = size_units / 2
    corners = np.array([[sx * h, sy * h, 0.0] for sx in (-1, 1) for sy in (-1, 1)])
    if np.any((corners - setup.t) @ setup.screen_normal <= 0):
        raise ValueError("the screen's front normal T[:,0] x T[:,1] faces away from the sample; "
                         "a mirror-imaged frame: negate one column of T (and keep t)")


LINEARITY_RANGE = (0.9, 1.5)
"""Accepted median of :func:`phase_sum_ratio`: linear photos give 4/pi = 1.27 where the lobe is
wider than a period and 1 to 1.41 for a mirror; a tone curve lifts the darker phase photos more
than the window photo (the sRGB curve gives about 1.9-2.3, a gamma of 1.5 about 1.6-1.8)."""


def phase_sum_ratio(photos: np.ndarray, plan, freqs) -> float:
    r"""The median over bright pixels of :math:`(\sum_k P_k - 4 B) / (W - B)` at the highest
    frequencies: the four phase photos :math:`P_k` sum to the screen's
    :math:`w(x)(|\sin| + |\cos|)`, which averages :math:`4/\pi` of the window photo :math:`W`
    over a period (Sec. 4.3); with black photo :math:`B` the ambient light cancels. Linear photos
    give 1 to 1.41 per pixel; photos with a tone curve (sRGB, gamma) give far more."""
    names = [p.name for p in plan]
    window, black = photos[names.index("window")], photos[names.index("black")]
    signal = window - black
    top = np.max(np.abs(freqs), axis=1).max()
    ratios = []
    for w in freqs[np.max(np.abs(freqs), axis=1) == top]:
        idx = [i for i, p in enumerate(plan) if p.kind == "phase" and tuple(p.omega) == tuple(w)]
        if len(idx) == 4:
            ratios.append((photos[idx].sum(0) - 4 * black))
    if not ratios:
        return float("nan")
    bright = signal > 0.25 * np.percentile(signal, 99)
    r = np.mean(ratios, 0)[bright] / signal[bright]
    return float(np.median(r)) if r.size else float("nan")


def check_photos(photos: np.ndarray, plan, freqs, photo_dir, check_linear: bool = True) -> None:
    """Refuse photo sets that would fit to nonsense: a window photo no brighter than the black one
    (swapped, or the screen off), phase photos that do not vary, or non-linear photos
    (:func:`phase_sum_ratio`)."""
    names = [p.name for p in plan]
    window, black = photos[names.index("window")], photos[names.index("black")]
    diff = float(np.median(window - black))
    scale = float(np.max(np.abs(photos)))
    if scale == 0:
        raise ImportError_(f"{photo_dir}: every photo is black; check the exposure and that the screen was on")
    if diff <= 1e-3 * scale:
        swap = " (are window and black swapped?)" if diff < 0 else ""
        raise ImportError_(f"{photo_dir}: window photo is not brighter than black photo (median difference {diff:.3g}){swap}; "
                           "the window photo shows the screen's Gaussian window, the black photo the screen off")
    phases = photos[[i for i, p in enumerate(plan) if p.kind == "phase"]]
    if float(np.max(phases.std(0))) <= 1e-4 * scale:
        raise ImportError_(f"{photo_dir}: the phase photos do not vary (every pattern gives the same photo); "
                           "check that each photo was taken with its own pattern on the screen")
    if check_linear:
        r = phase_sum_ratio(photos, plan, freqs)
        lo, hi = LINEARITY_RANGE
        if np.isfinite(r) and not lo <= r <= hi:
            raise ImportError_(f"{photo_dir}: the photos do not look linear (phase photos sum to {r:.2f} times the window's "
                               f"signal; linear photos give {lo}-{hi}): decode RAW without a tone curve or gamma, "
                               "or pass --skip-linearity-check if you are sure")


def import_capture(photo_dir, geometry_yaml, clip_level: float | None = None, check_linear: bool = True) -> xr.Dataset:
    """Read a capture folder into a capture Dataset (:mod:`paper_repro.capture.store`'s schema, without the
    ground-truth variables). Raises :class:`ImportError_` naming the file and the problem.

    Measurements are marked clipped where a photo reaches ``clip_level``: the argument, else the
    geometry's ``clip_level``, else the data type's own: a 16-bit TIFF's maximum (if any photo is
    one), none for float EXR (linear HDR values above 1 are valid)."""
    photo_dir = Path(photo_dir)
    if not photo_dir.is_dir():
        raise ImportError_(f"{photo_dir}: no such folder")
    geometry, setup, size_units = load_geometry(geometry_yaml)
    freqs, plan = _plan(geometry)
    files = {}
    for p in sorted(photo_dir.iterdir()):
        if p.suffix.lower() in SUFFIXES:
            if p.stem in files:
                raise ImportError_(f"{photo_dir}: both {files[p.stem].name} and {p.name}; keep one file per photo")
            files[p.stem] = p
    expected = [ph.name for ph in plan]
    missing = [n for n in expected if n not in files]
    extra = sorted(set(files) - set(expected) - {"calibration"})
    if missing:
        raise ImportError_(f"{photo_dir}: {len(missing)} photo(s) missing: {', '.join(missing[:8])}{' ...' if len(missing) > 8 else ''}")
    if extra:
        raise ImportError_(f"{photo_dir}: unexpected photo(s) {', '.join(extra[:8])} (not in the capture plan; wrong name or frequency?)")
    if clip_level is None:
        all_float = all(files[n].suffix.lower() == ".exr" for n in expected)
        clip_level = geometry.get("clip_level", None if all_float else TIFF_CLIP_LEVEL)
    if clip_level is not None and not (isinstance(clip_level, (int, float)) and clip_level > 0):
        raise ImportError_(f"clip level must be a number > 0, got {clip_level!r} (--clip-level or the geometry's clip_level)")
    images, shape = [], None
    for name in expected:
        img = read_photo(files[name])
        if shape is None:
            shape = img.shape
            if img.shape[0] != img.shape[1]:
                raise ImportError_(f"{files[name].name}: {img.shape[1]} x {img.shape[0]} pixels; photos must be rectified to the square sample")
        if img.shape != shape:
            raise ImportError_(f"{files[name].name}: {img.shape[1]} x {img.shape[0]} pixels, but {files[expected[0]].name} is {shape[1]} x {shape[0]}")
        if not np.all(np.isfinite(img)):
            raise ImportError_(f"{files[name].name}: contains NaN or infinite values")
        if img.min() < -1e-3:
            raise ImportError_(f"{files[name].name}: negative values (min {img.min():.3g}); photos must be linear, black-level subtracted")
        images.append(img)
    photos = np.stack(images)  # (n, H, W, 3)
    check_photos(photos, plan, freqs, photo_dir, check_linear)
    Z = patterns.photos_to_spectrum(photos, plan, freqs)  # (F, H, W, 3)
    n = shape[0]
    u = (np.arange(n) + 0.5) * size_units / n - size_units / 2
    coords = _coords(plan, freqs, u)
    data = {
        "photos": (("photo", "y", "x", "channel"), photos.astype(np.float32)),
        "spectrum": (("frequency", "y", "x", "channel", "part"), np.stack([Z.real, Z.imag], -1).astype(np.float32)),
    }
    if "calibration" in files:
        cal = read_photo(files["calibration"])
        if cal.shape != shape:
            raise ImportError_(f"{files['calibration'].name}: {cal.shape[1]} x {cal.shape[0]} pixels, but the photos are {shape[1]} x {shape[0]}")
        data["calibration"] = (("y", "x", "channel"), cal)
    attrs = {
        "schema_version": SCHEMA_VERSION,
        "kind": "capture",
        "sample": geometry.get("name", photo_dir.name),
        "size": n,
        "sample_size_units": size_units,
        "setup": setup.as_dict(),
        "photo_names": expected,
        "source": str(photo_dir),
    }
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    hit = clipped_measurements(photos, photo_groups(ds), np.inf if clip_level is None else clip_level)
    return ds.assign(clipped=clipped_variable(hit, clip_level))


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


def export_files(ds: xr.Dataset) -> list[str]:
    """The file names :func:`export_capture` writes for ``ds``."""
    return [f"{n}.exr" for n in ds.attrs["photo_names"]] + (["calibration.exr"] if "calibration" in ds else []) + ["geometry.yaml"]


def export_capture(ds: xr.Dataset, out_dir, overwrite: bool = False) -> Path:
    """Write a capture Dataset as a photo folder (linear EXR per photo) plus ``geometry.yaml``;
    files already there are replaced only with ``overwrite``."""
    out = Path(out_dir)
    clash = [n for n in export_files(ds) if (out / n).exists()]
    if clash and not overwrite:
        raise ImportError_(f"{out} already holds {', '.join(clash[:4])}{' ...' if len(clash) > 4 else ''}; pass --overwrite to replace them")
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
    if "clipped" in ds and ds.clipped.attrs.get("threshold") is not None:
        geometry["clip_level"] = float(ds.clipped.attrs["threshold"])
    (out / "geometry.yaml").write_text(yaml.safe_dump(geometry, sort_keys=False))
    return out
