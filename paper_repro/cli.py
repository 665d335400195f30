"""The ``paper-repro`` command line.

Subcommands:

* ``paper-repro patterns --width W --height H --out DIR``: the images to show on a real screen
  (Sec. 4.3), one 8-bit PNG per photo, with ``listing.json`` saying which photo each belongs to;
  ``--frames N`` also writes each pattern's thresholded binary frame sequence (Sec. 4.2) as a
  bit-packed ``.npz``.
* ``paper-repro simulate NAME --size N --out STORE``: a simulated capture (:mod:`paper_repro.simulate`).
* ``paper-repro import PHOTO_DIR --geometry FILE.yaml --out STORE``: a real capture
  (:mod:`paper_repro.capture_io`); ``paper-repro export-photos STORE --out DIR`` the reverse.
* ``paper-repro calibrate PAPER_STORE --out monitor.json``: the monitor calibration (App. A);
* ``paper-repro calibrate --photo PHOTO.exr --aspect A --meters-per-unit M --out geometry.yaml``:
  the geometric calibration (App. A), the ``setup`` for ``paper-repro import``;
  ``paper-repro fit STORE --monitor monitor.json --out RESULT`` the reconstruction (Sec. 7;
  ``--basic-restarts``: the per-pixel stage without its cost flag, flat-normal searches, lobe
  searches at 0.2 % unexplained and neighbour restarts);
  ``paper-repro evaluate RESULT --truth STORE`` its accuracy (JSON); ``paper-repro export RESULT
  --out DIR`` its EXR textures.
* ``paper-repro data verify``: the stores listed in ``data_manifest.yaml`` against its statistics.
* ``paper-repro bench``: the benchmarks of :mod:`paper_repro.bench`.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np


def _patterns(args) -> int:
    from PIL import Image
    from tqdm import tqdm

    from .emission import binary_frames
    from .patterns import capture_frequencies, capture_plan, held_out_frequencies, pattern_image

    out = Path(args.out)
    if out.exists() and any(out.iterdir()) and not args.overwrite:
        print(f"error: {out} exists and is not empty; pass --overwrite to replace its patterns", file=sys.stderr)
        return 2
    if args.width < 16 or args.height < 16:
        print(f"error: screen size {args.width}x{args.height} is too small", file=sys.stderr)
        return 2
    freqs = capture_frequencies()
    if args.held_out:
        freqs = np.concatenate([freqs, held_out_frequencies()])
    plan = capture_plan(freqs)
    out.mkdir(parents=True, exist_ok=True)
    listing = []
    for photo in tqdm(plan, desc="patterns", unit="image"):
        level = np.round(pattern_image(photo, args.width, args.height) * 255).astype(np.uint8)
        name = f"{photo.index:03d}_{photo.name}"
        Image.fromarray(level, mode="L").save(out / f"{name}.png")
        entry = {"index": photo.index, "photo": photo.name, "kind": photo.kind, "omega": list(photo.omega), "k": photo.k, "image": f"{name}.png"}
        if args.frames:
            frames = binary_frames(level / 255.0, args.frames)
            np.savez_compressed(out / f"{name}_frames.npz", bits=np.packbits(frames, axis=-1), shape=np.array(frames.shape))
            entry["frames"] = f"{name}_frames.npz"
        listing.append(entry)
    meta = {
        "screen_px": [args.width, args.height],
        "aspect": args.width / args.height,
        "note": "Show each image full-screen and take one photo; 'frames' holds the thresholded binary "
        "sequence H(h - s) to show during the exposure on a screen of unknown response (Sec. 4.2).",
        "photos": listing,
    }
    (out / "listing.json").write_text(json.dumps(meta, indent=1))
    print(f"wrote {len(listing)} patterns to {out}")
    return 0


def _refuse_overwrite(out, overwrite: bool) -> Path:
    """Fail early (before long work) when ``out`` exists and ``--overwrite`` was not given."""
    from .store import StoreError

    out = Path(out)
    if out.exists() and not overwrite:
        raise StoreError(f"{out} exists; pass --overwrite to replace it")
    return out


def _simulate(args) -> int:
    from .simulate.capture import simulate

    out = _refuse_overwrite(args.out, args.overwrite)
    simulate(args.name, args.size, seed=args.seed, progress=not args.quiet, out=out, overwrite=args.overwrite)
    print(f"wrote {out}")
    return 0


def _import(args) -> int:
    from .capture_io import import_capture
    from .store import write

    ds = import_capture(args.photo_dir, args.geometry)
    write(ds, args.out, overwrite=args.overwrite)
    print(f"imported {ds.sizes['photo']} photos ({ds.sizes['y']}x{ds.sizes['x']}) into {args.out}")
    return 0


def _export_photos(args) -> int:
    from .capture_io import export_capture
    from .store import open_capture

    export_capture(open_capture(args.store), args.out)
    print(f"wrote photos and geometry.yaml to {args.out}")
    return 0


def _data_verify(args) -> int:
    from .manifest import verify

    problems = verify(args.manifest, args.data, args.size)
    for p in problems:
        print(p, file=sys.stderr)
    if not problems:
        print("every dataset of the manifest" + (f" of size {args.size}" if args.size else "") + " verifies")
    return 1 if problems else 0


def _data_summarize(args) -> int:
    from .manifest import update

    update(args.manifest, args.data, args.size)
    print(f"updated {args.manifest}")
    return 0


def _calibrate(args) -> int:
    if (args.store is None) == (args.photo is None):
        raise ValueError("calibrate needs either a white-paper capture store (the monitor) or --photo (the geometry), not both")
    out = _refuse_overwrite(args.out, args.overwrite)
    if args.photo is not None:
        return _calibrate_geometry(args, out)
    from .calibration import calibrate_monitor, save_emission
    from .store import open_capture

    emission, report = calibrate_monitor(open_capture(args.store), reference_albedo=args.reference_albedo, n_pixels=args.pixels)
    save_emission(emission, out, report)
    print(json.dumps(report, indent=1))
    return 0


def _calibrate_geometry(args, out: Path) -> int:
    """App. A's geometric calibration from one perspective photo -> the ``setup`` of a geometry YAML."""
    import yaml

    from .capture_io import read_photo
    from .geometry_calibration import calibrate_geometry
    from .simulate.calibration_photo import CalibrationTarget, PinholeCamera

    if args.aspect is None or args.meters_per_unit is None:
        raise ValueError("calibrate --photo needs the screen's --aspect (width / height) and --meters-per-unit (width in metres / 2 pi)")
    photo = read_photo(args.photo)
    pinhole = PinholeCamera(width=photo.shape[1], height=photo.shape[0], focal=args.focal)
    setup, report = calibrate_geometry(photo, pinhole, CalibrationTarget(), tuple(args.square), args.aspect, args.meters_per_unit)
    d = setup.as_dict()
    out.write_text(yaml.safe_dump({"setup": d}, sort_keys=False))
    print(json.dumps({k: report[k] for k in ("rms_marker_px", "rms_square_px", "n_edge_points", "success")} | {"setup": d}, indent=1))
    return 0


def _fit(args) -> int:
    from .calibration import load_emission
    from .fit import FitConfig, reconstruct
    from .store import open_capture

    ds = open_capture(args.store)
    emission = load_emission(args.monitor)
    cfg = FitConfig() if args.per_pixel_size is None else FitConfig(high_res=(args.per_pixel_size, FitConfig().high_res[1]))
    if args.basic_restarts:
        cfg = dataclasses.replace(cfg, lobe_fraction=None, refit_cost=None, flat_restarts=False, neighbour_restarts=False)
    res = reconstruct(ds, emission, cfg, out=args.out, overwrite=args.overwrite, progress=not args.quiet)
    print(f"wrote {args.out} ({res.attrs['timings_s']['total']:.1f} s)")
    return 0


def _evaluate(args) -> int:
    from . import evaluate
    from .results import open_result
    from .store import open_capture

    metrics = evaluate.evaluate(open_result(args.result), open_capture(args.truth), relight=not args.no_relight)
    print(json.dumps(metrics, indent=1))
    return 0


def _export(args) -> int:
    from .results import export_textures, open_result

    paths = export_textures(open_result(args.result), args.out, overwrite=args.overwrite)
    print("wrote " + ", ".join(p.name for p in paths) + f" to {args.out}")
    return 0


def _bench(args) -> int:
    from . import bench

    bench.main(args.rest)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="paper-repro", description="Frequency-domain SVBRDF capture (Aittala et al. 2013)")
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("patterns", help="export the capture patterns for a real screen")
    p.add_argument("--width", type=int, required=True, help="screen width in pixels")
    p.add_argument("--height", type=int, required=True, help="screen height in pixels")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--frames", type=int, default=0, help="also write N thresholded binary frames per pattern")
    p.add_argument("--held-out", action="store_true", help="add the held-out verification frequencies")
    p.add_argument("--overwrite", action="store_true", help="replace the contents of an existing directory")
    p.set_defaults(func=_patterns)
    s = sub.add_parser("simulate", help="simulate the capture of a material sample into a zarr store")
    from .simulate.samples import GENERATORS

    s.add_argument("name", choices=sorted(GENERATORS), help="sample to capture")
    s.add_argument("--size", type=int, default=128, help="pixels per side (default 128)")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--out", required=True, help="output store (directory, .zarr)")
    s.add_argument("--overwrite", action="store_true", help="replace an existing store")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=_simulate)
    i = sub.add_parser("import", help="import a real capture: a folder of linear EXR / 16-bit TIFF photos and a geometry YAML")
    i.add_argument("photo_dir")
    i.add_argument("--geometry", required=True, help="geometry YAML (see paper_repro.capture_io)")
    i.add_argument("--out", required=True, help="output capture store")
    i.add_argument("--overwrite", action="store_true")
    i.set_defaults(func=_import)
    e = sub.add_parser("export-photos", help="write a capture store's photos as EXR files plus geometry.yaml")
    e.add_argument("store")
    e.add_argument("--out", required=True)
    e.set_defaults(func=_export_photos)
    d = sub.add_parser("data", help="datasets of data_manifest.yaml")
    dsub = d.add_subparsers(dest="data_command", required=True)
    v = dsub.add_parser("verify", help="check every generated store against the manifest's summary statistics")
    v.add_argument("--manifest", default="data_manifest.yaml")
    v.add_argument("--data", default="data", help="directory holding the stores")
    v.add_argument("--size", type=int, default=None, help="only the datasets of this size")
    v.set_defaults(func=_data_verify)
    u = dsub.add_parser("summarize", help="write the statistics of the generated stores into the manifest")
    u.add_argument("--manifest", default="data_manifest.yaml")
    u.add_argument("--data", default="data")
    u.add_argument("--size", type=int, default=128)
    u.set_defaults(func=_data_summarize)
    c = sub.add_parser("calibrate", help="App. A: the monitor from a white-paper capture, or the geometry from a calibration photo (--photo)")
    c.add_argument("store", nargs="?", default=None, help="capture store of a sheet of white paper (monitor calibration)")
    c.add_argument("--out", required=True, help="output: monitor JSON, or with --photo a geometry YAML (its 'setup' for paper-repro import)")
    c.add_argument("--reference-albedo", type=float, default=1.0, help="the sheet's albedo if known (default 1, as the paper)")
    c.add_argument("--pixels", type=int, default=400, help="evenly spaced pixels to fit (default 400)")
    c.add_argument("--photo", default=None, help="perspective photo (linear EXR / 16-bit TIFF) of the white square in a mirror and the marker")
    c.add_argument("--focal", type=float, default=450.0, help="the photo's focal length in pixels (default 450)")
    c.add_argument("--square", type=float, nargs=3, default=(0.0, 0.0, 1.0), metavar=("X", "Y", "HALF"),
                   help="the white square shown: centre and half side in screen units (default 0 0 1)")
    c.add_argument("--aspect", type=float, default=None, help="screen width / height (with --photo)")
    c.add_argument("--meters-per-unit", type=float, default=None, help="screen width in metres / 2 pi (with --photo)")
    c.add_argument("--overwrite", action="store_true")
    c.set_defaults(func=_calibrate)
    f = sub.add_parser("fit", help="reconstruct SVBRDF maps from a capture store (Sec. 7)")
    f.add_argument("store", help="capture store")
    f.add_argument("--monitor", required=True, help="monitor calibration JSON (paper-repro calibrate)")
    f.add_argument("--out", required=True, help="output result store")
    f.add_argument("--per-pixel-size", type=int, default=None, help="resolution of the per-pixel stage (default 512)")
    f.add_argument("--basic-restarts", action="store_true",
                   help="restart only the pixels with unexplained data or a_d > 1, around their start (faster, less accurate; figures/README.md)")
    f.add_argument("--overwrite", action="store_true")
    f.add_argument("--quiet", action="store_true", help="no progress bars")
    f.set_defaults(func=_fit)
    ev = sub.add_parser("evaluate", help="JSON accuracy metrics of a result against a simulated capture's ground truth")
    ev.add_argument("result")
    ev.add_argument("--truth", required=True, help="the simulated capture store")
    ev.add_argument("--no-relight", action="store_true", help="skip the relit-image PSNR")
    ev.set_defaults(func=_evaluate)
    x = sub.add_parser("export", help="write a result's maps as EXR textures")
    x.add_argument("result")
    x.add_argument("--out", required=True)
    x.add_argument("--overwrite", action="store_true")
    x.set_defaults(func=_export)
    b = sub.add_parser("bench", help="run the benchmarks (see python -m paper_repro.bench --help)")
    b.add_argument("rest", nargs=argparse.REMAINDER)
    b.set_defaults(func=_bench)
    args = ap.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError) as exc:  # bad input (StoreError, ImportError_ are ValueErrors): say what, exit 2
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
