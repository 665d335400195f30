"""The data behind the figures, made on demand and cached: simulated captures (Sec. 8's datasets),
the monitor calibrations (App. A), the fits (Sec. 7), their metrics and their relit renderings
(Figs. 6-11).

The notebooks ask a :class:`Workspace` for what they draw (``ws.result("mix")``); whatever is
missing, or older than what it is made from, is made first, so a notebook run on a fresh machine
builds its own data. ``make figures`` builds everything up front with a progress display
(``python -m paper_repro.pipeline``); ``make test`` does the same at a small size in ``build/``
before nbval.

A fit may also use other screen placements of the same sample (:mod:`paper_repro.fit.placements`):
``ws.result("eco", placements=(90,))`` simulates the capture with the screen turned by 90 degrees
(:func:`paper_repro.capture.setup.turned_screen`) and fits both; its files carry ``+screen90``.
A placement is a :class:`~paper_repro.capture.setup.Placement` or its name: ``"tilt-25"`` tilts the
screen 25 degrees towards the sample's normal.

The workspace comes from the environment: ``PAPER_REPRO_SIZE`` (pixels per side, default 128),
``PAPER_REPRO_DATA`` (captures, default ``data/``), ``PAPER_REPRO_RESULTS`` (calibrations, fits,
metrics and renderings, default ``results/``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import evaluate
from .calibration import calibrate_monitor, load_emission, save_emission
from .capture.store import open_capture
from .fit import FitConfig, code_fingerprint, reconstruct
from .fit.results import open_result
from .capture.setup import PRESETS, Placement
from .simulate import samples
from .simulate.camera import Camera
from .simulate.capture import simulate

ROOT = Path(__file__).resolve().parents[1]

SAMPLES = ("mix", "pynchon", "eco", "crumpled", "tile", "bluebook")
"""The paper's six datasets (Sec. 8, Figs. 6-10)."""
FAILURES = ("brushed", "towel")
"""The failure cases of Fig. 11."""
CALIBRATION = {"desktop": "paper", "laptop": "paper_laptop"}
"""The white-paper capture that calibrates each screen (App. A)."""
REFERENCE_ALBEDO = 0.8
"""The simulated white paper's albedo (:func:`paper_repro.simulate.samples.paper`)."""
FRESNEL_MODES = {"fresnel": None, "capture_fresnel": "capture"}
"""Renderings kept per dataset: Fresnel at the new geometry (the sample's own kind:
Schlick's, a metal's, an exact dielectric's; :func:`paper_repro.evaluate.sample_fresnel`), and
frozen at the capture's (Fig. 10)."""


PLACEMENT_NOISE_SEED = 7_000_001
"""Camera noise seed of a simulated further screen placement (plus its azimuth and 1000 times its
tilt, in degrees): its noise is independent of the first capture's."""


def _mtime(path: Path) -> float:
    """Modification time of a file or a zarr store (its root ``zarr.json``); 0 when missing."""
    p = path / "zarr.json" if path.is_dir() else path
    return p.stat().st_mtime if p.exists() else 0.0


@dataclass(frozen=True)
class Workspace:
    """Where a figure run keeps its captures and results, at which size, the specular lobe its
    fits use (``FitConfig.lobe``; results of another than the default are kept apart, ``+LOBE``),
    and whether they are told the sample's Fresnel law as the user of a real capture may know the
    material (``known_fresnel``: an exact dielectric's index, ``FitConfig.ior``, kept apart as
    ``+ior``; that a conductor is a metal, ``FitConfig.metal``, kept apart as ``+metal``)."""

    size: int = 128
    data: Path = ROOT / "data"
    results: Path = ROOT / "results"
    progress: bool = False
    lobe: str = FitConfig().lobe
    known_fresnel: bool = False

    def config(self, name: str) -> FitConfig:
        """The fit's settings of sample ``name``: the defaults with this workspace's lobe, and with
        ``known_fresnel`` the sample's Fresnel law (:meth:`ior`, :meth:`metal`)."""
        return FitConfig(lobe=self.lobe, ior=self.ior(name), metal=self.metal(name))

    def _law(self, name: str):
        return samples.make(name, 8).material.fresnel if self.known_fresnel else None

    def ior(self, name: str) -> float | None:
        """The index of refraction the fits of sample ``name`` are told: with ``known_fresnel``, that
        of an exact dielectric sample (PLASTIC's and LAYERED's 1.5), else None."""
        law = self._law(name)
        return law.eta[0] if law is not None and law.kind == "dielectric" else None

    def metal(self, name: str) -> bool:
        """Whether the fits of sample ``name`` are told it is a metal: with ``known_fresnel``, a
        conductor sample's (COPPER's)."""
        law = self._law(name)
        return law is not None and law.kind == "conductor"

    @classmethod
    def from_env(cls, progress: bool = False) -> Workspace:
        env = os.environ
        size = env.get("PAPER_REPRO_SIZE", str(cls.size))
        if not size.isdigit() or int(size) < 8:
            raise ValueError(f"PAPER_REPRO_SIZE must be an integer >= 8, got {size!r}")
        return cls(int(size), Path(env.get("PAPER_REPRO_DATA", cls.data)), Path(env.get("PAPER_REPRO_RESULTS", cls.results)), progress)

    # --- paths -------------------------------------------------------------------------------
    def capture_path(self, name: str) -> Path:
        return self.data / f"{name}_{self.size}.zarr"

    def monitor_path(self, screen: str) -> Path:
        return self.results / f"monitor_{screen}_{self.size}.json"

    def placement_path(self, name: str, placement) -> Path:
        return self.data / f"{name}_{self.size}_{Placement.parse(placement).name}.zarr"

    def key(self, name: str, placements=()) -> str:
        """``name``, with ``+NAME`` for each other screen placement of the fit (its
        :attr:`~paper_repro.capture.setup.Placement.name`: ``+screen90``, ``+tilt-25``), then
        ``+LOBE`` for a lobe other than the default (``+ggx``), then ``+ior`` for a fit told the
        sample's index of refraction (:meth:`ior`), ``+metal`` for one told it is a metal (:meth:`metal`)."""
        lobe = "" if self.lobe == FitConfig().lobe else f"+{self.lobe}"
        law = "+ior" if self.ior(name) is not None else "+metal" if self.metal(name) else ""
        return name + "".join(f"+{Placement.parse(p).name}" for p in placements) + lobe + law

    def result_path(self, name: str, placements=()) -> Path:
        return self.results / f"{self.key(name, placements)}_{self.size}.zarr"

    def metrics_path(self, name: str, placements=()) -> Path:
        return self.results / f"{self.key(name, placements)}_{self.size}.metrics.json"

    def renders_path(self, name: str, placements=()) -> Path:
        return self.results / f"{self.key(name, placements)}_{self.size}.renders.npz"

    def _say(self, text: str) -> None:
        if self.progress:
            print(text, flush=True)

    # --- the stages, each made when missing or stale ------------------------------------------
    def capture(self, name: str):
        """The simulated capture store of sample ``name`` (Sec. 4, 8), simulated again if the
        store was made with another camera (:meth:`_camera`)."""

        path = self.capture_path(name)
        if path.exists():
            ds = open_capture(path)
            if ds.attrs.get("camera") == self._camera():
                return ds
            self._say(f"{path} was simulated with another camera: simulating it again")
        self._say(f"simulating {name} at {self.size}x{self.size} -> {path}")
        path.parent.mkdir(parents=True, exist_ok=True)
        simulate(name, self.size, progress=self.progress, out=path, overwrite=True)
        return open_capture(path)

    def placement(self, name: str, placement):
        """The capture of sample ``name`` with its screen moved as ``placement`` says (a
        :class:`~paper_repro.capture.setup.Placement` or its name; a number: an azimuth in degrees),
        the camera fixed (:func:`paper_repro.capture.setup.turned_screen`), simulated when missing
        or made with another camera."""

        placement = Placement.parse(placement)
        path = self.placement_path(name, placement)
        if path.exists():
            ds = open_capture(path)
            if ds.attrs.get("camera") == self._camera():
                return ds
        self._say(f"simulating {name} at {self.size}x{self.size}, screen placement {placement.name} -> {path}")
        path.parent.mkdir(parents=True, exist_ok=True)
        simulate(name, self.size, progress=self.progress, out=path, overwrite=True, setup=placement.setup(PRESETS[self.screen(name)]()),
                 noise_seed=PLACEMENT_NOISE_SEED + int(round(placement.azimuth)) + 1000 * int(round(placement.tilt)))
        return open_capture(path)

    def _camera(self) -> dict:
        """The simulator's camera at this size, as a capture store records it."""


        return json.loads(json.dumps(dataclasses.asdict(Camera().at_size(self.size))))

    def screen(self, name: str) -> str:
        """``"desktop"`` or ``"laptop"``: the screen sample ``name`` is captured with."""

        return samples.make(name, 8).setup

    def monitor(self, screen: str = "desktop"):
        """The calibrated emission of ``screen`` (App. A), from its white-paper capture."""

        name = CALIBRATION[screen]
        path = self.monitor_path(screen)
        ds = self.capture(name)
        if _mtime(path) < _mtime(self.capture_path(name)):
            self._say(f"calibrating the {screen} monitor from {name}")
            path.parent.mkdir(parents=True, exist_ok=True)
            emission, report = calibrate_monitor(ds, reference_albedo=REFERENCE_ALBEDO)
            save_emission(emission, path, report, setup=ds.attrs["setup"])
        return load_emission(path)

    def result(self, name: str, placements=()):
        """The fitted maps of sample ``name`` (Sec. 7), refitted when the capture, the
        calibration, the fit's settings or its code (:func:`paper_repro.fit.code_fingerprint`)
        changed; with ``placements`` (:meth:`placement`'s) fitted with those screen placements too."""

        ds = self.capture(name)
        more = [self.placement(name, a) for a in placements]
        emission = self.monitor(self.screen(name))
        path = self.result_path(name, placements)
        if self.result_stale(name, placements):
            self._say(f"fitting {self.key(name, placements)}")
            path.parent.mkdir(parents=True, exist_ok=True)
            reconstruct(ds, emission, self.config(name), out=path, overwrite=True, progress=self.progress, more=more)
        return open_result(path)

    def result_stale(self, name: str, placements=()) -> str | None:
        """Why the fit of sample ``name`` (with ``placements``) must be made (again): missing, older
        than its captures or its monitor calibration, or made with other settings or code; None
        when it is up to date."""

        path = self.result_path(name, placements)
        if not path.exists():
            return "missing"
        made_from = [self.capture_path(name), self.monitor_path(self.screen(name))] + [self.placement_path(name, a) for a in placements]
        if _mtime(path) < max(_mtime(p) for p in made_from):
            return "older than its capture or calibration"
        settings = json.loads(json.dumps(self.config(name).as_dict(), default=str))
        attrs = open_result(path).attrs
        if attrs.get("settings") != settings:
            return "other settings"
        return "other code" if attrs.get("code") != code_fingerprint() else None

    def metrics(self, name: str, placements=()) -> dict:
        """:func:`paper_repro.evaluate.evaluate` of the fit against the truth (cached JSON)."""

        res = self.result(name, placements)
        path = self.metrics_path(name, placements)
        if _mtime(path) < _mtime(self.result_path(name, placements)):
            self._say(f"evaluating {self.key(name, placements)}")
            truth = self.capture(name)
            out = evaluate.evaluate(res, truth, relight=False)
            out["relight_psnr_db"] = evaluate.psnr_table(self.renders(name, placements)["fresnel"], truth)
            path.write_text(json.dumps(out, indent=1))
        return json.loads(path.read_text())

    def renders(self, name: str, placements=()) -> dict:
        """Relit renderings of the fit as the simulated relighting photos see them, (view, light,
        N, N, 3), under each of :data:`FRESNEL_MODES` (cached ``.npz``)."""

        res = self.result(name, placements)
        path = self.renders_path(name, placements)
        if _mtime(path) < _mtime(self.result_path(name, placements)):
            self._say(f"rendering {self.key(name, placements)} under the relighting disks")
            truth = self.capture(name)
            arrays = {key: evaluate.relight_renderings(res, truth, fresnel=mode) for key, mode in FRESNEL_MODES.items()}
            tmp = path.with_suffix(".tmp.npz")
            np.savez_compressed(tmp, **arrays)
            tmp.rename(path)
        with np.load(path) as f:
            return {k: f[k] for k in f.files}

    def prepare(self, names=SAMPLES + FAILURES) -> dict:
        """Make everything the notebooks use; returns the seconds each sample took."""
        times = {}
        for i, name in enumerate(names, 1):
            self._say(f"[{i}/{len(names)}] {name}")
            t = time.perf_counter()
            self.metrics(name)
            times[name] = time.perf_counter() - t
        return times


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Make the captures, calibrations, fits, metrics and renderings the notebooks draw.")
    ap.add_argument("names", nargs="*", help="samples (default: the six datasets and the two failure cases)")
    args = ap.parse_args(argv)
    ws = Workspace.from_env(progress=True)
    t = time.perf_counter()
    times = ws.prepare(tuple(args.names) or SAMPLES + FAILURES)
    print(f"data for the figures ready at {ws.size}x{ws.size} in {time.perf_counter() - t:.0f} s: "
          + ", ".join(f"{k} {v:.0f} s" for k, v in times.items()), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
