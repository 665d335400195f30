r"""The reconstruction: capture store -> SVBRDF maps (paper Sec. 7, 7.1, 7.2, App. D, E).

:func:`reconstruct` runs the stages of :mod:`paper_repro.fit.stages` in order: App. D's initial
guess at 32 x 32, the coupled stages at 32, 64 and 128 (12, 3 and 3 Levenberg-Marquardt
iterations with App. E's priors), each started from the previous one upsampled (Sec. 7.2), the
per-pixel stage at 512 (:func:`paper_repro.fit.restarts.fit_pixels`, in bands of rows, each saved
so that an interrupted fit resumes: :class:`WorkDir`), the per-pixel uncertainty, and the
upsampling to the data resolution. Saturated measurements (any of the photos that make a
frequency's measurement at its clipping level) are masked, not fitted.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import re
import shutil
import sys
import time
import warnings
from pathlib import Path

import dask
import numpy as np
import xarray as xr
from tqdm.auto import tqdm

from .. import model
from ..capture import store
from ..capture.readers import Measurements, downsample, measurements
from ..model.emission import MonitorEmission
from . import placements, results
from .config import FitConfig
from .initial import initial_theta
from .restarts import fit_pixels
from .stages import fit_coupled, maps, pixel_uncertainty, precomputed, stage_plan, upsample_theta

FIT_SOURCES = ("model", "fit", "capture/__init__.py", "capture/store.py", "capture/readers.py", "capture/setup.py", "capture/patterns.py", "errors.py", "lazy.py")
"""The code a fit runs, relative to the ``paper_repro`` package: the model and fit packages whole,
and the store, readers, errors and lazy exports they use (every module that importing :mod:`paper_repro.fit`
imports)."""


def fit_source_files() -> list[Path]:
    """The files of :data:`FIT_SOURCES`, sorted."""
    root = Path(__file__).resolve().parent.parent
    return sorted(f for entry in FIT_SOURCES for f in ((root / entry).rglob("*.py") if (root / entry).is_dir() else [root / entry]))


def code_fingerprint() -> str:
    """The first 16 hex digits of the SHA-256 of :data:`FIT_SOURCES`' source, as it was when this
    module was imported (the code that runs, even if the files change meanwhile): result stores
    and the resumable work directory record it, so that
    :meth:`paper_repro.pipeline.Workspace.result` refits a sample once the fitting code has
    changed (its settings alone would not tell)."""
    return _FINGERPRINT


_FINGERPRINT = hashlib.sha256(b"".join(f.read_bytes() for f in fit_source_files())).hexdigest()[:16]


def capture_digest(m: Measurements) -> str:
    """SHA-256 (16 hex digits) of what a fit reads from a capture: spectra, validity mask, sample
    points and geometry. Keys the resumable work directory, so that bands saved by a fit of
    another capture are never reused (whatever its name or size)."""
    h = hashlib.sha256()
    for a in (m.Z, m.mask, m.points, m.frequencies):
        h.update(str((a.dtype, a.shape)).encode())
        h.update(np.ascontiguousarray(a).data)
    h.update(json.dumps(m.setup.as_dict(), sort_keys=True).encode())
    return h.hexdigest()[:16]


def config_key(cfg: FitConfig, emission: MonitorEmission, m: Measurements, more=()) -> str:
    """The key of a resumable fit: a hash of the settings, the fitting code, the emission and the
    capture's content (and of the other screen placements' ``more``, Measurements), so that a
    work directory is reused only for the same fit."""
    key = {"cfg": cfg.as_dict(), "code": code_fingerprint(), "emission": dataclasses.asdict(emission), "capture": capture_digest(m)}
    if more:
        key["placements"] = [capture_digest(x) for x in more]
    text = json.dumps(key, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


WORK_FILES = re.compile(r"key|lock|coupled(\.tmp)?\.npy|rows_\d{5}(\.tmp)?\.npy")
"""The files a fit's work directory holds: only a directory of these is the fit's to clear."""


class WorkDir:
    """The resumable work directory of a fit (``RESULT.partial``): its ``key`` (settings, code,
    emission and :func:`capture_digest`), the coupled stages' solution, one file per finished band
    of the per-pixel stage, and ``lock``, the process id of the fit writing it."""

    def __init__(self, path: Path, key: str):
        self.path, self.key = Path(path), key

    def open(self) -> None:
        """Take the lock, and clear what a fit with another key left (refusing a directory that is
        not a fit's work directory)."""
        p = self.path
        if p.exists() and (not p.is_dir() or any(not WORK_FILES.fullmatch(f.name) for f in p.iterdir())):
            raise store.StoreError(f"{p} is not a fit's work directory (it holds other files); move it away or choose another --out")
        p.mkdir(parents=True, exist_ok=True)
        self._lock()
        if (p / "key").exists() and (p / "key").read_text() != self.key:
            for f in p.iterdir():  # left by a fit of another capture or with other settings: start again
                if f.name != "lock":
                    f.unlink()
        (p / "key").write_text(self.key)

    def _lock(self) -> None:
        lock = self.path / "lock"
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            try:
                pid = int(lock.read_text() or 0)
            except (OSError, ValueError):
                pid = 0
            if pid and pid != os.getpid() and store.pid_alive(pid):
                raise store.StoreError(f"another fit (process {pid}) is writing {self.path.name.removesuffix('.partial')}; "
                                       "wait for it to finish or stop it") from None
            lock.unlink(missing_ok=True)  # its fit has ended
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        with os.fdopen(fd, "w") as f:
            f.write(str(os.getpid()))

    def release(self) -> None:
        (self.path / "lock").unlink(missing_ok=True)

    def remove(self) -> None:
        shutil.rmtree(self.path, ignore_errors=True)

    def load(self, name: str, shape) -> np.ndarray | None:
        """A saved array of ``shape``, or None when absent; a damaged file (a fit killed while
        writing it, a disk error) is reported, removed and recomputed."""
        f = self.path / name
        if not f.exists():
            return None
        try:
            a = np.load(f)
            if a.shape != tuple(shape):
                raise ValueError(f"shape {a.shape}, expected {tuple(shape)}")
        except (OSError, ValueError, EOFError) as exc:
            warnings.warn(f"{f} is damaged ({exc}); computing it again", stacklevel=2)
            f.unlink(missing_ok=True)
            return None
        return a

    def save(self, name: str, a) -> None:
        tmp = self.path / name.replace(".npy", ".tmp.npy")
        np.save(tmp, a)
        tmp.rename(self.path / name)


def reconstruct(ds: xr.Dataset, emission: MonitorEmission, cfg: FitConfig = FitConfig(), out=None, overwrite: bool = False,
                progress: bool = True, client=None, work_dir=None, more=()) -> xr.Dataset:
    """Fit a capture store ``ds`` (Sec. 7): the coupled multi-resolution stages, the per-pixel
    stage and the upsampling to the data resolution. Returns the result Dataset (and writes it
    atomically to ``out`` if given; an existing ``out`` is replaced only with ``overwrite`` and only
    if it is a result store).

    The per-pixel stage maps over bands of rows with dask (threads, or the dask.distributed
    ``client`` if given). Each finished band is saved in ``work_dir`` (default: ``out`` + ``.partial``,
    :class:`WorkDir`), with the coupled stages' solution: an interrupted fit of the same capture
    with the same settings resumes from there. The directory is removed once the result is
    written, or when the fit fails (it is kept when interrupted).

    ``more``: captures of the same sample with the screen elsewhere and the camera fixed (this
    project's extension, :mod:`paper_repro.fit.placements`); the per-pixel stage is then followed by
    ``cfg.placement_iterations`` LM steps on all the placements' data at once, and the uncertainty
    is that of the joint fit."""
    out = None if out is None else Path(out)
    if out is not None and (out.exists() or out.is_symlink()):
        if not overwrite:
            raise store.StoreError(f"{out} exists; pass overwrite=True (--overwrite) to replace it")
        store.check_replaceable(out, "result")
    placements.check_placements(ds, more)
    t0 = time.perf_counter()  # the timings' "load": reading the spectra
    full = measurements(ds, cfg.saturation)
    others = [measurements(d, cfg.saturation) for d in more]
    work_path = Path(work_dir) if work_dir is not None else (None if out is None else out.with_name(out.name + ".partial"))
    work = None if work_path is None else WorkDir(work_path, config_key(cfg, emission, full, others))
    if work is None:
        return _reconstruct(ds, full, emission, cfg, out, overwrite, progress, client, work, others, t0)
    work.open()
    try:
        return _reconstruct(ds, full, emission, cfg, out, overwrite, progress, client, work, others, t0)
    finally:  # kept for resuming when interrupted (and always when the caller named it)
        if work_dir is None and not isinstance(sys.exc_info()[1], KeyboardInterrupt):
            work.remove()
        else:
            work.release()


def _reconstruct(ds, full: Measurements, emission, cfg: FitConfig, out, overwrite, progress, client, work: WorkDir | None,
                 others: list[Measurements], t0: float) -> xr.Dataset:
    timings = {}
    N = full.Z.shape[0]
    coupled, (hi, hi_iters) = stage_plan(N, cfg)
    timings["load"] = time.perf_counter() - t0
    bar = tqdm(total=len(coupled) + 2 + bool(others), desc="fit", unit="stage", disable=not progress)
    m_hi = downsample(full, hi)
    theta_hi = None if work is None else work.load("coupled.npy", (hi * hi, model.N_UNKNOWNS))
    if theta_hi is not None:
        bar.update(len(coupled))
    else:
        prev, theta = None, None
        for w, iters in coupled:
            t = time.perf_counter()
            bar.set_description(f"fit: {w}x{w} coupled, {iters} iterations")
            m_w = downsample(full, w)
            if prev is None:
                theta = initial_theta(m_w.Z.reshape(w * w, *m_w.Z.shape[2:]), precomputed(m_w, emission, cfg), cfg.initial)
            else:
                theta = upsample_theta(prev, theta, m_w, cfg)
            theta, _ = fit_coupled(m_w, theta, iters, emission, cfg)
            prev = m_w
            timings[f"coupled_{w}"] = time.perf_counter() - t
            bar.update(1)
        t = time.perf_counter()
        if prev is None:
            theta_hi = initial_theta(m_hi.Z.reshape(hi * hi, *m_hi.Z.shape[2:]), precomputed(m_hi, emission, cfg), cfg.initial)
        elif prev.Z.shape[0] == hi:
            theta_hi = np.asarray(theta)
        else:
            theta_hi = np.asarray(upsample_theta(prev, theta, m_hi, cfg))
        timings["upsample_to_per_pixel"] = time.perf_counter() - t
        if work is not None:
            work.save("coupled.npy", theta_hi)

    # Per-pixel stage: bands of rows, saved as they finish (resumable), mapped with dask.
    t = time.perf_counter()
    bar.set_description(f"fit: {hi}x{hi} per pixel, {hi_iters} iterations")
    rows = max(1, cfg.chunk // hi)
    theta_hi = np.array(theta_hi).reshape(hi, hi, -1)

    def band(y0):
        ys = slice(y0, min(y0 + rows, hi))
        name = f"rows_{y0:05d}.npy"
        shape = ((ys.stop - ys.start) * hi, theta_hi.shape[-1])
        saved = None if work is None else work.load(name, shape)
        if saved is not None:
            return y0, saved
        th = fit_pixels(m_hi, theta_hi[ys].reshape(-1, theta_hi.shape[-1]), hi_iters, emission, cfg, rows=ys)
        if work is not None:
            work.save(name, th)
        return y0, th

    tasks = [dask.delayed(band)(y0) for y0 in range(0, hi, rows)]
    done = client.gather(client.compute(tasks)) if client is not None else dask.compute(*tasks, scheduler="threads", num_workers=1)
    for y0, th in done:
        theta_hi[y0 : y0 + rows] = th.reshape(-1, hi, theta_hi.shape[-1])
    timings["per_pixel"] = time.perf_counter() - t
    bar.update(1)
    ms_hi = [m_hi] + [downsample(m, hi) for m in others]
    if others:
        ms_hi = placements.facing(ms_hi, theta_hi.reshape(hi * hi, -1), cfg)
        t = time.perf_counter()
        bar.set_description(f"fit: {hi}x{hi} per pixel, {len(ms_hi)} screen placements, up to {cfg.placement_iterations} iterations")
        theta_hi = placements.refine(ms_hi, theta_hi.reshape(hi * hi, -1), cfg.placement_iterations, emission, cfg, rows).reshape(hi, hi, -1)
        timings["placements"] = time.perf_counter() - t
        bar.update(1)
    unc = {}
    if cfg.uncertainty:
        t = time.perf_counter()
        bar.set_description("fit: per-pixel uncertainty")
        unc = pixel_uncertainty(ms_hi, theta_hi.reshape(hi * hi, -1), emission, cfg, rows)
        timings["uncertainty"] = time.perf_counter() - t

    t = time.perf_counter()
    bar.set_description("fit: upsampling to the data resolution")
    theta_full = np.asarray(upsample_theta(m_hi, theta_hi.reshape(hi * hi, -1), full, cfg)) if N > hi else theta_hi.reshape(N * N, -1)
    f = N // hi  # the uncertainty of a per-pixel fit repeated over the data pixels it covers
    unc = {k: np.repeat(np.repeat(v.reshape((hi, hi) + v.shape[1:]), f, 0), f, 1).astype(np.float32) for k, v in unc.items()}
    timings["upsample_to_data"] = time.perf_counter() - t
    bar.update(1)
    bar.close()
    timings["total"] = time.perf_counter() - t0

    attrs = {"capture": {k: ds.attrs.get(k) for k in ("sample", "size", "seed", "generator") if k in ds.attrs},
             "setup": ds.attrs["setup"], "emission": dataclasses.asdict(emission), "settings": json.loads(json.dumps(cfg.as_dict(), default=str)), "code": code_fingerprint(),
             "stages": {"coupled": [list(s) for s in coupled], "per_pixel": [hi, hi_iters]}, "timings_s": timings}
    if others:
        attrs["placements"] = [m.setup.as_dict() for m in others]
    res = results.result_dataset({**maps(theta_full, full), **unc}, ds.x.values, ds.y.values, attrs)
    if out is not None:
        store.write(res, out, overwrite=overwrite)
    return res
