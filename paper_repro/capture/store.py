"""Data stores: xarray Datasets in zarr v3 stores, validated on open, written atomically.

Schemas (``attrs['kind']``):

* ``capture``: ``photos`` (photo, y, x, channel) in camera units [0, 1] (1 = saturated);
  ``spectrum`` (frequency, y, x, channel, part) the combined complex measurements (part 0 real,
  1 imaginary; Sec. 4.3); optionally the geometric ``calibration`` photo (y, x, channel) and
  ``clipped`` (frequency, y, x, channel), True where a photo combined into the measurement is at
  or above ``clipped.attrs['threshold']`` (:func:`clipped_measurements`); and in
  simulated captures the ground truth ``a_d``, ``a_s`` (y, x, channel), ``sigma``, ``gamma``,
  ``height`` (y, x), ``normal`` (y, x, component) and the relighting photos ``relight`` (view,
  light, y, x, channel).
  Geometry, monitor, camera and generator settings are attributes (JSON-compatible).

Strings stay out of arrays (zarr 3): photo kinds are integer codes (:data:`PHOTO_KINDS`), names
are attributes. Every store carries ``schema_version``.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import time
import uuid
import warnings
from pathlib import Path

import numpy as np
import xarray as xr
import zarr

from ..errors import UserError

SCHEMA_VERSION = 1
PHOTO_KINDS = {"phase": 0, "window": 1, "black": 2}

CAPTURE_VARIABLES = {
    "photos": ("photo", "y", "x", "channel"),
    "spectrum": ("frequency", "y", "x", "channel", "part"),
}
TRUTH_VARIABLES = {
    "a_d": ("y", "x", "channel"),
    "a_s": ("y", "x", "channel"),
    "sigma": ("y", "x"),
    "gamma": ("y", "x"),
    "normal": ("y", "x", "component"),
    "height": ("y", "x"),
    "relight": ("view", "light", "y", "x", "channel"),
}
"""Ground truth and relighting photos: only in simulated captures (all or none)."""
CAPTURE_COORDS = ("photo_kind", "omega_x", "omega_y", "phase_k", "freq_x", "freq_y", "held_out", "x", "y")
REQUIRED_ATTRS = ("setup", "photo_names", "size")


CLIP_LEVEL = 0.999
"""Photo values at or above this count as clipped (the camera saturates at 1)."""


def photo_groups(ds: xr.Dataset, freq_index=None) -> list[np.ndarray]:
    """The photos combined into the measurement at each frequency of ``freq_index`` (default: all):
    its four phases, or the window and black photos for the DC (Sec. 4.3)."""
    kind, ox, oy = ds.photo_kind.values, ds.omega_x.values, ds.omega_y.values
    groups = []
    for j in range(ds.sizes["frequency"]) if freq_index is None else freq_index:
        wx, wy = int(ds.freq_x[j]), int(ds.freq_y[j])
        if wx == 0 and wy == 0:
            groups.append(np.flatnonzero((kind == PHOTO_KINDS["window"]) | (kind == PHOTO_KINDS["black"])))
        else:
            groups.append(np.flatnonzero((kind == PHOTO_KINDS["phase"]) & (ox == wx) & (oy == wy)))
    return groups


CLIPPED_DIMS = ("frequency", "y", "x", "channel")


def clipped_variable(clipped, threshold: float = CLIP_LEVEL) -> tuple:
    """The ``clipped`` variable of a capture Dataset: (dims, data, attrs with its threshold)."""
    return CLIPPED_DIMS, clipped, {"threshold": threshold}


def clipped_measurements(photos, groups, threshold: float = CLIP_LEVEL) -> np.ndarray:
    """(F, ..., 3) bool from photos (n_photos, ..., 3): any photo of each group at or above
    ``threshold``, i.e. a measurement that saturation corrupted."""
    hit = np.asarray(photos) >= threshold
    return np.stack([hit[g].any(0) for g in groups])


class StoreError(UserError):
    """A store is missing, invalid, damaged, or would be overwritten."""


CHUNK = 64
"""Chunk length along y and x."""


def encoding(ds: xr.Dataset, chunk: int = CHUNK) -> dict:
    """Chunks small in y/x, whole along every other dimension."""
    enc = {}
    for name, var in ds.data_vars.items():
        enc[name] = {"chunks": tuple(min(chunk, n) if d in ("y", "x") else n for d, n in zip(var.dims, var.shape))}
    return enc


def store_kind(path) -> str | None:
    """``attrs['kind']`` of the paper-repro zarr store at ``path`` (``"capture"``, ``"result"``),
    or None when ``path`` is not such a store (a file, a plain folder, another zarr store)."""
    meta = Path(path) / "zarr.json"
    try:
        attrs = json.loads(meta.read_text()).get("attributes", {})
    except (OSError, ValueError, AttributeError):
        return None
    return attrs.get("kind") if isinstance(attrs, dict) and "schema_version" in attrs else None


def check_replaceable(path, kind: str) -> None:
    """Raise :class:`StoreError` unless the existing ``path`` is a paper-repro store of ``kind``:
    ``overwrite`` replaces only that, never a file, a plain folder or a store of another kind."""
    path = Path(path)
    found = store_kind(path)
    if found == kind:
        return
    what = ("a file" if path.is_file() else "a folder that is not a paper-repro store") if found is None else f"a {found} store"
    raise StoreError(f"{path} is {what}, not a {kind} store; --overwrite replaces only a {kind} store: "
                     "choose another output path or remove it yourself")


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` is running (on this machine)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


STALE_TEMPORARY_S = 3600.0
"""A temporary sibling without a process id in its name (or of a process that has ended) is
removed when a later write of the same store starts; one without an id only once this old."""


def remove_stale_temporaries(path) -> list[Path]:
    """Remove the temporary siblings (``.NAME.tmp-*``, ``.NAME.old-*``) that :func:`atomic` left
    for ``path`` in a run that was killed: those whose process has ended. Returns them."""
    path = Path(path)
    pattern = re.compile(rf"\.{re.escape(path.name)}\.(tmp|old)-(?:(\d+)-)?[0-9a-f]{{8}}")
    removed = []
    if not path.parent.is_dir():
        return removed
    for p in path.parent.iterdir():
        m = pattern.fullmatch(p.name)
        if m is None:
            continue
        pid = m.group(2)
        stale = (not pid_alive(int(pid))) if pid else time.time() - p.lstat().st_mtime > STALE_TEMPORARY_S
        if stale and p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)
            removed.append(p)
    return removed


LONG_NAMES = {
    "photos": ("1", "linear camera value of each photo (1 = saturation)"),
    "spectrum": ("1", "measured spectrum Z of Sec. 4.3 in camera units (part 0 real, 1 imaginary)"),
    "clipped": (None, "measurement combines a clipped photo"),
    "calibration": ("1", "geometric calibration photo of App. A"),
    "a_d": ("1", "diffuse albedo"),
    "a_s": ("1", "specular albedo at normal incidence"),
    "a_s_observed": ("1", "specular lobe strength at the capture geometry"),
    "sigma": ("1", "glossiness: standard deviation of the half-vector lobe in tangent units"),
    "gamma": ("1", "kurtosis of the two-lobe mixture"),
    "normal": ("1", "unit surface normal in the sample frame, z up"),
    "aniso": ("1", "anisotropy of the lobe (ratio of its widths)"),
    "phi": ("rad", "direction of the anisotropy"),
    "relight": ("1", "linear camera value of the relighting photos"),
    "theta": (None, "unknowns of the fit (attrs unknowns)"),
    "valid": (None, "the data support the maps (most measurements unclipped)"),
    "a_d_std": ("1", "standard deviation of a_d (Laplace approximation)"),
    "a_s_std": ("1", "standard deviation of a_s (Laplace approximation)"),
    "log_sigma_std": ("1", "standard deviation of log sigma (Laplace approximation)"),
    "normal_std_deg": ("degree", "standard deviation of the normal's direction (Laplace approximation)"),
    "a_d_a_s_corr": ("1", "correlation of a_d and a_s (Laplace approximation)"),
}
"""CF-style ``(units, long_name)`` of the store variables (units as UDUNITS strings; None for
flags and raw vectors); lengths (``height``, ``x``, ``y``) get the setup's metres per unit."""


def describe(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` with CF-style ``units`` and ``long_name`` on its known variables and coordinates
    (:data:`LONG_NAMES`; world lengths in screen units, whose UDUNITS string is the setup's
    ``"<meters_per_unit> m"``), and the colour channel's names as ``flag_meanings``. Existing
    ``long_name`` attributes are kept."""
    ds = ds.copy()
    setup = ds.attrs.get("setup") or {}
    length = f"{float(setup.get('meters_per_unit', 1.0)):.6g} m"
    table = {**LONG_NAMES, "height": (length, "height above the sample plane"),
             "x": (length, "position on the sample plane (screen units: half-width pi)"),
             "y": (length, "position on the sample plane (screen units: half-width pi); row 0 at +y"),
             "freq_x": (f"rad/({length})", "frequency along the screen's x"),
             "freq_y": (f"rad/({length})", "frequency along the screen's y")}
    for name, (units, long_name) in table.items():
        if name in ds.variables:
            attrs = {"long_name": long_name, **ds[name].attrs}
            if units is not None:
                attrs["units"] = units
            ds[name].attrs = attrs
    if "channel" in ds.coords:
        ds["channel"].attrs = {"long_name": "colour channel", "flag_values": [0, 1, 2], "flag_meanings": "R G B", **ds["channel"].attrs}
    return ds


COMPLETE_CHUNKS = "all_chunks_written"
"""Store attribute: every chunk of every array was written (:func:`atomic`), so one missing is damage."""


@contextlib.contextmanager
def atomic(path, overwrite: bool = False, kind: str | None = None):
    """Yield a temporary sibling of ``path`` to write a store into; on success it is renamed into
    place, on failure it is removed and ``path`` is left as it was. An existing ``path`` is replaced
    only with ``overwrite``, and only if it is a store of ``kind`` (:func:`check_replaceable`).
    Every chunk is written, fill values included, so that a missing chunk means damage
    (:func:`missing_chunks`). Temporaries of killed earlier writes are removed first."""
    path = Path(path)
    if path.exists() or path.is_symlink():
        if not overwrite:
            raise StoreError(f"{path} exists; pass overwrite=True (--overwrite) to replace it")
        if kind is not None:
            check_replaceable(path, kind)
    remove_stale_temporaries(path)
    tag = f"{os.getpid()}-{uuid.uuid4().hex[:8]}"
    tmp = path.with_name(f".{path.name}.tmp-{tag}")
    try:
        with zarr.config.set({"array.write_empty_chunks": True}):
            yield tmp
        zarr.open_group(tmp, mode="r+", zarr_format=3).attrs[COMPLETE_CHUNKS] = True
        with warnings.catch_warnings():  # zarr 3 marks consolidated metadata as outside its specification
            warnings.simplefilter("ignore", UserWarning)
            zarr.consolidate_metadata(tmp, zarr_format=3)  # so that a plain xr.open_zarr reads it without warning
        if path.exists():
            old = path.with_name(f".{path.name}.old-{tag}")
            path.rename(old)
            tmp.rename(path)
            shutil.rmtree(old)
        else:
            tmp.rename(path)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)


def missing_chunks(path) -> dict[str, int]:
    """Arrays of the zarr store ``path`` with chunks missing on disk: {name: count missing}.
    Only stores marked :data:`COMPLETE_CHUNKS` are checked (others may omit fill-value chunks)."""
    group = zarr.open_group(path, mode="r", zarr_format=3)
    if not group.attrs.get(COMPLETE_CHUNKS):
        return {}
    out = {}
    for name, arr in group.arrays():
        lost = arr.nchunks - arr.nchunks_initialized
        if lost:
            out[name] = lost
    return out


def write(ds: xr.Dataset, path, overwrite: bool = False) -> Path:
    """Write ``ds`` to the zarr v3 store ``path`` atomically (:func:`atomic`; an existing store is
    replaced only by one of the same ``attrs['kind']``)."""
    with atomic(path, overwrite, kind=ds.attrs.get("kind")) as tmp:
        ds = describe(ds)
        ds.to_zarr(tmp, mode="w-", zarr_format=3, encoding=encoding(ds), consolidated=False)
    return Path(path)


def header_problems(ds: xr.Dataset, kind: str) -> list[str]:
    """Problems with a store's ``kind`` and ``schema_version`` attributes."""
    problems = []
    if ds.attrs.get("kind") != kind:
        problems.append(f"attrs['kind'] is {ds.attrs.get('kind')!r}, expected {kind!r}")
    if ds.attrs.get("schema_version") != SCHEMA_VERSION:
        problems.append(f"schema_version is {ds.attrs.get('schema_version')!r}, expected {SCHEMA_VERSION}")
    return problems


def validate_capture(ds: xr.Dataset) -> list[str]:
    """Problems with a capture Dataset (empty when valid)."""
    problems = header_problems(ds, "capture")
    simulated = any(v in ds for v in TRUTH_VARIABLES)
    optional = {"calibration": ("y", "x", "channel"), "clipped": CLIPPED_DIMS}
    for name, dims in {**CAPTURE_VARIABLES, **(TRUTH_VARIABLES if simulated else {}), **optional}.items():
        if name not in ds:
            if name not in optional:
                problems.append(f"missing variable {name!r}" + (" (a simulated capture needs all ground truth)" if name in TRUTH_VARIABLES else ""))
        elif ds[name].dims != dims:
            problems.append(f"{name} has dims {ds[name].dims}, expected {dims}")
    for c in CAPTURE_COORDS:
        if c not in ds.coords:
            problems.append(f"missing coordinate {c!r}")
    for a in REQUIRED_ATTRS:
        if a not in ds.attrs:
            problems.append(f"missing attribute {a!r}")
    if problems:
        return problems
    if ds.sizes["y"] != ds.sizes["x"]:
        problems.append(f"the pixel grid must be square, got {ds.sizes['y']} x {ds.sizes['x']}")
    n_phase = int((ds.photo_kind == PHOTO_KINDS["phase"]).sum())
    if n_phase != 4 * int((ds.freq_x ** 2 + ds.freq_y ** 2 > 0).sum()):
        problems.append(f"{n_phase} phase photos do not make four per non-zero frequency")
    for name in ("photos", "spectrum") + (("a_d", "sigma", "normal") if simulated else ()):
        if not bool(np.isfinite(ds[name]).all()):
            problems.append(f"{name} contains NaN or infinite values")
    if simulated and (bool((ds.sigma <= 0).any()) or bool((ds.gamma < 1).any())):
        problems.append("ground truth has sigma <= 0 or gamma < 1")
    return problems


def open_validated(path, validate, what: str) -> xr.Dataset:
    """Open the zarr store ``path`` and check it with ``validate`` (Dataset -> list of problems);
    raises :class:`StoreError` saying what is wrong (``what``: the kind of store, for messages)."""
    path = Path(path)
    if not path.exists():
        raise StoreError(f"no store at {path} (expected a {what} store)")
    try:
        ds = xr.open_zarr(path, consolidated=False)
        lost = missing_chunks(path)
    except Exception as exc:  # noqa: BLE001 - report any reader failure as an invalid store
        raise StoreError(f"{path} is not a readable zarr store: {exc}") from exc
    if lost:
        raise StoreError(f"{path} is damaged: chunks missing from " + ", ".join(f"{k} ({n})" for k, n in sorted(lost.items()))
                         + "; make the store again (simulate, import or fit)")
    problems = validate(ds)
    if problems:
        raise StoreError(f"{path} is not a valid {what} store: " + "; ".join(problems))
    return ds


def open_capture(path) -> xr.Dataset:
    """Open and validate a capture store; raises :class:`StoreError` saying what is wrong."""
    return open_validated(path, validate_capture, "capture")
