"""The accuracy table: the paper's six samples simulated, fitted and scored against their
ground truth at one size (:func:`paper_repro.evaluate.evaluate`), then the four material samples
outside the analytic model's family (:data:`paper_repro.simulate.samples.MATERIALS`: GGX lobes,
exact dielectric and conductor Fresnel, unequal lobes), next to the two floors of
:mod:`paper_repro.evaluate`, which say what the data and the model leave to any fit:

* ``truth_psnr_db``: the ground-truth maps relit by the fit's renderer, per view (the Fresnel
  heuristic of Sec. 5.2 and the other model simplifications at new views);
* ``from_truth``: the per-pixel stage started at the truth (camera noise: the albedo errors at
  the per-pixel objective's own minimum), and its relit PSNR (what the capture's data can tell
  a new view).

``python -m paper_repro.accuracy --size 256 --out figures/accuracy_256.json`` (``make accuracy``):
the captures simulated first where missing, then the six datasets and the four material samples
fitted and scored (its run time is in the report). Each number is compared with its goal (:data:`GOALS`) in
the printed table; rows of an earlier report at the same size (``--placement`` runs) are kept
(:func:`previous_rows`). The goals are set for the six datasets; the material samples' rows are
marked against the same numbers to show how far a fit of the model gets on reflectance it does
not model (``copper`` has no diffuse albedo, so its relative a_d error has no scale; ``plastic``'s
a_s of 0.04 is below :data:`paper_repro.evaluate.SPECULAR_VISIBLE`, so it has no a_s error). """

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from . import evaluate
from .capture.setup import Placement
from .fit import FitConfig
from .model import SPECULAR_LOBES
from .pipeline import ROOT, SAMPLES, Workspace
from .simulate.samples import MATERIALS

GOALS = {"normal_median_deg": 1.5, "a_d_median_rel": 0.05, "a_s_median_rel": 0.15, "psnr_capture_db": 35.0, "psnr_new_views_db": 30.0}
"""The accuracy goals on the six samples at 256 x 256 with noise (upper bounds for errors, lower
bounds for PSNR: the capture view, and every new view)."""


def sample_row(ws: Workspace, name: str, placements=()) -> dict:
    """One sample's metrics (fit, cached in ``ws``), its floors and its fit time; with
    ``placements`` (:class:`~paper_repro.capture.setup.Placement`), of the fit with those screen placements too
    (:mod:`paper_repro.fit.placements`), whose from-truth floor is then the joint one."""
    metrics = ws.metrics(name, placements)
    truth, emission = ws.capture(name), ws.monitor(ws.screen(name))
    t = time.perf_counter()
    psnr = evaluate.relight_psnr(evaluate.truth_result(truth, emission, lobe=ws.lobe), truth, emission)
    floor = evaluate.from_truth(truth, emission, more=[ws.placement(name, a) for a in placements], lobe=ws.lobe, ior=ws.ior(name),
                                 metal=ws.metal(name))
    return {**metrics, "fit_s": ws.result(name, placements).attrs["timings_s"]["total"], "floors_s": time.perf_counter() - t,
            "truth_psnr_db": {v: p["min"] for v, p in psnr.items()}, "from_truth": floor}


def goals_met(row: dict) -> dict:
    """Which of :data:`GOALS` a sample's row meets."""
    psnr = {v: p["min"] for v, p in row["relight_psnr_db"].items()}
    new = [p for v, p in psnr.items() if v != "capture"]
    return {"normal_median_deg": row["normal_median_deg"] <= GOALS["normal_median_deg"],
            "a_d_median_rel": row["a_d_median_rel"] <= GOALS["a_d_median_rel"],
            "a_s_median_rel": row.get("a_s_median_rel", 0.0) <= GOALS["a_s_median_rel"],
            "psnr_capture_db": psnr["capture"] >= GOALS["psnr_capture_db"],
            "psnr_new_views_db": min(new) >= GOALS["psnr_new_views_db"]}


def format_row(name: str, row: dict) -> str:
    """One printed line: each number with a ``*`` where it misses its goal, the floors in brackets."""
    ok, f, nan = goals_met(row), row["from_truth"], float("nan")
    mark = lambda key, value: f"{value:.3f}" + ("" if ok[key] else "*")
    views = "/".join(f"{p['min']:.1f}" for p in row["relight_psnr_db"].values())
    truth = "/".join(f"{p:.1f}" for p in row["truth_psnr_db"].values())
    near = "/".join(f"{p:.1f}" for p in f["relight_psnr_db"].values())
    return (f"{name:9s} normals {mark('normal_median_deg', row['normal_median_deg'])} / {row['normal_p95_deg']:.1f}  "
            f"a_d {mark('a_d_median_rel', row['a_d_median_rel'])} (from truth {f['a_d_median_rel']:.3f})  "
            f"a_s {mark('a_s_median_rel', row.get('a_s_median_rel', nan))} (from truth {f.get('a_s_median_rel', nan):.3f})  "
            f"PSNR {views}{'' if ok['psnr_capture_db'] and ok['psnr_new_views_db'] else '*'} (truth {truth}; from truth {near})")


def previous_rows(path: Path, size: int) -> dict:
    """The rows of an earlier report at ``path`` made at the same size with the same lobe, or none:
    a run keeps them beside the rows it measures (those it measures again it replaces), so that the
    rows of other screen placements, each from its own run, stay in one report."""
    if not path.exists():
        return {}
    old = json.loads(path.read_text())
    return dict(old.get("samples", {})) if old.get("size") == size and old.get("lobe") == FitConfig().lobe else {}


def report(rows: dict, size: int) -> dict:
    """The report of ``rows`` (``samples``), with each row's :func:`goals_met`."""
    return {"size": size, "lobe": FitConfig().lobe, "goals": GOALS, "samples": rows, "goals_met": {k: goals_met(r) for k, r in rows.items()},
            "outside_model_family": [k for k in rows if k.split("+")[0] in MATERIALS]}


def placement(text: str) -> Placement:
    """``--placement``'s argument (:meth:`~paper_repro.capture.setup.Placement.parse`)."""
    try:
        return Placement.parse(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="The accuracy table: fit the six samples and the four material samples, "
                                             "and score them against the truth.")
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--out", type=Path, default=ROOT / "figures" / "accuracy_256.json")
    ap.add_argument("--placement", type=placement, action="append", default=[], metavar="PLACEMENT",
                    help="also fit each sample with its screen moved: an azimuth in degrees (90), tiltDEG (tilt-25: towards the "
                         "normal) or screenAZtiltDEG; repeatable, all placements fitted jointly")
    ap.add_argument("--lobe", choices=tuple(SPECULAR_LOBES), default=FitConfig().lobe,
                    help="the fit's specular lobe (FitConfig.lobe); rows of another than the default are keyed NAME+LOBE")
    ap.add_argument("--known-fresnel", action="store_true",
                    help="tell the fits of the exact dielectric samples (plastic, layered) their index of refraction "
                         "(FitConfig.ior), and the conductor (copper) that it is a metal (FitConfig.metal); their rows are "
                         "keyed NAME+ior, NAME+metal")
    ap.add_argument("names", nargs="*", help="samples (default: the six datasets, then the material samples)")
    args = ap.parse_args(argv)
    ws = Workspace(size=args.size, progress=True, lobe=args.lobe, known_fresnel=args.known_fresnel)
    rows = previous_rows(args.out, args.size)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    for name in args.names or SAMPLES + MATERIALS:
        key = ws.key(name)
        rows[key] = sample_row(ws, name)
        print(format_row(key, rows[key]), flush=True)
        if args.placement:
            key = ws.key(name, args.placement)
            rows[key] = sample_row(ws, name, tuple(args.placement))
            print(format_row(key, rows[key]), flush=True)
        args.out.write_text(json.dumps(report(rows, args.size), indent=1))  # after every sample: a long run keeps what it has measured
    print("* misses the goal; PSNR per view: " + "/".join(next(iter(rows.values()))["relight_psnr_db"]) + " (dB, the worst light)")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
