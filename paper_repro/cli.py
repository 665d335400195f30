"""The ``paper-repro`` command line.

Subcommands:

* ``paper-repro patterns --width W --height H --out DIR``: the images to show on a real screen
  (Sec. 4.3), one 8-bit PNG per photo, with ``listing.json`` saying which photo each belongs to;
  ``--frames N`` also writes each pattern's thresholded binary frame sequence (Sec. 4.2) as a
  bit-packed ``.npz``.
* ``paper-repro simulate NAME --size N --out STORE``: a simulated capture (:mod:`paper_repro.simulate`).
* ``paper-repro import PHOTO_DIR --geometry FILE.yaml --out STORE``: a real capture
  (:mod:`paper_repro.capture.photo_io`); ``paper-repro export-photos STORE --out DIR`` the reverse.
* ``paper-repro calibrate PAPER_STORE --out monitor.json``: the monitor calibration (App. A);
* ``paper-repro calibrate --photo PHOTO.exr --aspect A --meters-per-unit M --out geometry.yaml``:
  the geometric calibration (App. A), the ``setup`` for ``paper-repro import``;
  ``paper-repro fit STORE --monitor monitor.json --out RESULT`` the reconstruction (Sec. 7;
  ``--basic-restarts``: the per-pixel stage without its cost flag, flat-normal searches, lobe
  searches at 0.2 % unexplained and neighbour restarts);
  ``paper-repro evaluate RESULT --truth STORE`` its accuracy (JSON); ``paper-repro export RESULT
  --out DIR [--format exr|mitsuba|gltf]`` its textures, a Mitsuba 3 scene or a glTF material
  (:mod:`paper_repro.export`); ``paper-repro relight RESULT --disk CX CY R [--camera X Y Z] --out
  IMG.exr [--compare PHOTO.exr]`` a rendering under a disk light from any camera
  (:mod:`paper_repro.render`), with its PSNR against a photo; ``fit --scheduler tcp://HOST:PORT``
  runs the per-pixel stage on a dask.distributed cluster.
* ``paper-repro data verify``: the stores listed in ``data_manifest.yaml`` against its statistics.
* ``paper-repro bench``: the benchmarks of :mod:`paper_repro.bench`.

Outputs are checked before any work (:func:`output`): ``--overwrite`` replaces only what the
command itself writes (a store of its kind, its own kind of file, its own files in a folder),
never one of its inputs. A :class:`~paper_repro.errors.UserError` or an OSError of the user's
environment (permissions, a full disk) prints one ``error: ...`` line and exits with status 2;
Ctrl-C exits with status 130 at once; any other exception is a bug and keeps its traceback.

One module: the parser and one short handler per subcommand, each handler calling the library
(the work itself lives in the stage packages); the handlers import what they use when they run,
so that ``--help`` and the argument checks answer without loading the fit, xarray or zarr.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import errno
import json
import os
import signal
import sys
import tempfile
from pathlib import Path

import numpy as np

from .errors import UserError

STORE_KINDS = ("capture", "result")
FILE_KINDS = {"monitor": "a monitor calibration (paper-repro calibrate)", "geometry": "a geometry YAML (calibrate --photo)",
              "rendering": "a rendering (paper-repro relight)"}
RENDERING_TAG = ("paperReproKind", "rendering")
"""The EXR header attribute that marks a rendering of ``paper-repro relight`` (what --overwrite may replace)."""


def _file_kind(path: Path) -> str | None:
    """``"monitor"``, ``"geometry"`` or ``"rendering"`` for a file this tool wrote, else None."""
    try:
        if path.suffix.lower() == ".exr":
            import OpenEXR

            return "rendering" if OpenEXR.File(str(path), header_only=True).header().get(RENDERING_TAG[0]) == RENDERING_TAG[1] else None
        text = path.read_text()
        if path.suffix.lower() == ".json":
            return "monitor" if json.loads(text).get("kind") == "monitor_calibration" else None
        import yaml

        doc = yaml.safe_load(text)
        return "geometry" if isinstance(doc, dict) and isinstance(doc.get("setup"), dict) else None
    except Exception:  # noqa: BLE001 - unreadable or unparsable (JSON, YAML): not a file of ours
        return None


def _inside(a: Path, b: Path) -> bool:
    return a == b or b in a.parents


def output(out, kind: str, overwrite: bool, inputs=()) -> Path:
    """Check the output ``out`` of a command before any work: it is none of the command's
    ``inputs``, nor inside one, nor (for a store, which replacing deletes) holding one; an
    existing ``out`` is replaced only with ``overwrite`` and only if it is what this tool writes
    there (a store or file of ``kind``, a folder for the folder kinds ``patterns``, ``photos`` and
    ``textures``, whose own files the command checks); its folder exists (made if missing) and is
    writable. Raises :class:`UserError`."""
    from .capture.store import check_replaceable

    out = Path(out)
    target = out.resolve()
    folder_kinds = ("patterns", "photos", "textures")
    for inp in inputs:
        src = Path(inp).resolve()
        if _inside(target, src) or (kind not in folder_kinds and _inside(src, target)):
            raise UserError(f"--out {out} is or holds an input of this command ({inp}); write to another path")
    if out.exists() or out.is_symlink():
        if kind in STORE_KINDS:
            if not overwrite:
                raise UserError(f"{out} exists; pass --overwrite to replace it")
            check_replaceable(out, kind)
        elif kind in FILE_KINDS:
            if not overwrite:
                raise UserError(f"{out} exists; pass --overwrite to replace it")
            if not out.is_file() or _file_kind(out) != kind:
                raise UserError(f"{out} is not {FILE_KINDS[kind]}; --overwrite replaces only such a file: choose another --out")
        elif kind in folder_kinds and not out.is_dir():
            raise UserError(f"{out} exists and is not a folder; choose another --out")
    parent = target.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".paper-repro-write-test-", dir=parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise UserError(f"cannot write to {parent} ({exc.strerror}); choose a writable --out") from None
    return out


def _patterns(args) -> int:
    from PIL import Image
    from tqdm import tqdm

    from .model.emission import binary_frames
    from .capture.patterns import capture_frequencies, capture_plan, held_out_frequencies, pattern_image

    if args.width < 16 or args.height < 16:
        raise UserError(f"screen size {args.width}x{args.height} is too small (--width and --height must be >= 16 pixels)")
    if args.frames < 0:
        raise UserError(f"--frames must be >= 0 (0: no binary frames), got {args.frames}")
    out = output(args.out, "patterns", args.overwrite)
    if out.exists() and any(out.iterdir()):
        if not args.overwrite:
            raise UserError(f"{out} exists and is not empty; pass --overwrite to replace its patterns")
        if not (out / "listing.json").exists():
            raise UserError(f"{out} holds no patterns (no listing.json); --overwrite replaces only patterns written here: choose another --out")
    freqs = capture_frequencies()
    if args.held_out:
        freqs = np.concatenate([freqs, held_out_frequencies()])
    plan = capture_plan(freqs)
    out.mkdir(parents=True, exist_ok=True)
    listing = []
    for photo in tqdm(plan, desc="patterns", unit="image", disable=args.quiet):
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


def _positive(name: str, value, minimum: int = 1) -> None:
    if value is not None and value < minimum:
        raise UserError(f"{name} must be an integer >= {minimum}, got {value}")


def _simulate(args) -> int:
    from .capture.setup import PRESETS, turned_screen
    from .simulate.capture import simulate
    from .simulate.samples import make

    _positive("--size", args.size, 8)
    out = output(args.out, "capture", args.overwrite)
    moved = args.screen_azimuth or args.screen_tilt
    try:
        setup = turned_screen(PRESETS[make(args.name, 8).setup](), args.screen_azimuth, args.screen_tilt) if moved else None
    except ValueError as e:
        raise UserError(f"--screen-tilt {args.screen_tilt:g}: {e}") from None
    simulate(args.name, args.size, seed=args.seed, progress=not args.quiet, out=out, overwrite=args.overwrite, setup=setup,
             noise_seed=args.noise_seed)
    print(f"wrote {out}")
    return 0


def _import(args) -> int:
    from .capture.photo_io import import_capture
    from .capture.store import write

    out = output(args.out, "capture", args.overwrite, inputs=(args.photo_dir, args.geometry))
    ds = import_capture(args.photo_dir, args.geometry, clip_level=args.clip_level, check_linear=not args.skip_linearity_check)
    write(ds, out, overwrite=args.overwrite)
    clipped = float(ds.clipped.mean())
    print(f"imported {ds.sizes['photo']} photos ({ds.sizes['y']}x{ds.sizes['x']}) into {out}; "
          f"{100 * clipped:.2f} % of the measurements clipped " + (f"at {level}" if (level := ds.clipped.attrs["threshold"]) is not None else "(float photos: no clip level; --clip-level sets one)"))
    return 0


def _export_photos(args) -> int:
    from .capture.photo_io import export_capture
    from .capture.store import open_capture

    out = output(args.out, "photos", args.overwrite, inputs=(args.store,))
    export_capture(open_capture(args.store), out, overwrite=args.overwrite)
    print(f"wrote photos and geometry.yaml to {out}")
    return 0


def _data_verify(args) -> int:
    from .capture.manifest import verify

    problems = verify(args.manifest, args.data, args.size)
    for p in problems:
        print(p, file=sys.stderr)
    if not problems:
        print("every dataset of the manifest" + (f" of size {args.size}" if args.size else "") + " verifies")
    return 1 if problems else 0


def _data_summarize(args) -> int:
    from .capture.manifest import update

    update(args.manifest, args.data, args.size)
    print(f"updated {args.manifest}")
    return 0


def _calibrate(args) -> int:
    if (args.store is None) == (args.photo is None):
        raise UserError("calibrate needs either a white-paper capture store (the monitor) or --photo (the geometry), not both")
    if args.photo is not None:
        return _calibrate_geometry(args)
    from .calibration import calibrate_monitor, save_emission
    from .capture.store import open_capture

    if not args.reference_albedo > 0:
        raise UserError(f"--reference-albedo must be > 0, got {args.reference_albedo}")
    _positive("--pixels", args.pixels, 4)
    out = output(args.out, "monitor", args.overwrite, inputs=(args.store,))
    ds = open_capture(args.store)
    emission, report = calibrate_monitor(ds, reference_albedo=args.reference_albedo, n_pixels=args.pixels, progress=not args.quiet)
    save_emission(emission, out, report, setup=ds.attrs["setup"])
    print(json.dumps(report, indent=1))
    return 0


def _calibrate_geometry(args) -> int:
    """App. A's geometric calibration from one perspective photo -> the ``setup`` of a geometry YAML."""
    import yaml

    from .calibration.geometry import calibrate_geometry
    from .calibration.target import CalibrationTarget, PinholeCamera
    from .capture.photo_io import read_photo

    if args.aspect is None or args.meters_per_unit is None:
        raise UserError("calibrate --photo needs the screen's --aspect (width / height) and --meters-per-unit (width in metres / 2 pi)")
    if not (args.aspect > 0 and args.meters_per_unit > 0 and args.focal > 0):
        raise UserError("--aspect, --meters-per-unit and --focal must be > 0")
    out = output(args.out, "geometry", args.overwrite, inputs=(args.photo,))
    if not Path(args.photo).is_file():
        raise UserError(f"no calibration photo at {args.photo}")
    photo = read_photo(args.photo)
    pinhole = PinholeCamera(width=photo.shape[1], height=photo.shape[0], focal=args.focal)
    try:
        setup, report = calibrate_geometry(photo, pinhole, CalibrationTarget(), tuple(args.square), args.aspect, args.meters_per_unit)
    except ValueError as exc:  # every failure of the detection and pose is about the photo or the arguments
        raise UserError(f"{args.photo}: {exc}") from exc
    d = setup.as_dict()
    out.write_text(yaml.safe_dump({"setup": d}, sort_keys=False))
    print(json.dumps({k: report[k] for k in ("rms_marker_px", "rms_square_px", "n_edge_points", "success")} | {"setup": d}, indent=1))
    return 0


def _fit(args) -> int:
    from .calibration import check_screen, load_emission
    from .capture.store import open_capture
    from .fit import FitConfig, reconstruct, stage_plan
    from .fit.results import valid_map

    _positive("--per-pixel-size", args.per_pixel_size)
    out = output(args.out, "result", args.overwrite, inputs=(args.store, args.monitor, *args.placement))
    ds = open_capture(args.store)
    more = [open_capture(p) for p in args.placement]
    emission = load_emission(args.monitor)
    if not args.force_monitor:
        check_screen(args.monitor, ds.attrs["setup"])
    cfg = FitConfig() if args.per_pixel_size is None else FitConfig(high_res=(args.per_pixel_size, FitConfig().high_res[1]))
    if args.basic_restarts:
        cfg = dataclasses.replace(cfg, lobe_fraction=None, refit_cost=None, flat_restarts=False, neighbour_restarts=False)
    try:
        cfg = dataclasses.replace(cfg, lobe=args.lobe, ior=args.ior, metal=args.metal)
    except ValueError as exc:
        raise UserError(f"--{exc}") from None  # FitConfig's messages start with the setting's name
    stage_plan(ds.sizes["y"], cfg)
    client = None if args.scheduler is None else _connect(args.scheduler)
    try:
        res = reconstruct(ds, emission, cfg, out=out, overwrite=args.overwrite, progress=not args.quiet, client=client, more=more)
    finally:
        if client is not None:
            client.close()
    invalid = int((~valid_map(res)).sum())
    note = f"; {invalid} pixel(s) invalid (most measurements clipped; 'valid' in the result)" if invalid else ""
    print(f"wrote {out} ({res.attrs['timings_s']['total']:.1f} s){note}")
    return 0


def _connect(address: str):
    """A dask.distributed Client of the scheduler at ``address`` (``tcp://HOST:PORT``)."""
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - distributed is a dependency
        raise UserError("--scheduler needs the 'distributed' package (pip install distributed)") from None
    if "://" not in address or not address.split("://", 1)[1]:
        raise UserError(f"--scheduler {address!r} is no scheduler address; give one like tcp://HOST:8786 (what `dask scheduler` prints)")
    try:
        return Client(address, timeout="20s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise UserError(f"cannot connect to the dask scheduler at {address} ({exc}); start one (`dask scheduler`, and "
                        "`dask worker ADDRESS` on each machine) or leave --scheduler out to fit with local threads") from None


def _evaluate(args) -> int:
    from . import evaluate
    from .fit.results import open_result

    metrics = evaluate.evaluate(open_result(args.result), evaluate.load_truth(args.truth), relight=not args.no_relight)
    print(json.dumps(metrics, indent=1))
    return 0


def _export(args) -> int:
    from .export import gltf, mitsuba
    from .export.textures import export_textures
    from .fit.results import open_result

    out = output(args.out, "textures", args.overwrite, inputs=(args.result,))
    mitsuba_only = {"--fresnel": args.fresnel, "--camera": args.camera, "--disk": args.disk, "--black-level": args.black_level,
                    "--emission": args.emission, "--width": args.width, "--spp": args.spp, "--ior": args.ior}
    given = [k for k, v in mitsuba_only.items() if v is not None] + (["--rectified"] if args.rectified else [])
    if args.format != "mitsuba" and given:
        raise UserError(f"{', '.join(given)} only apply to --format mitsuba")
    res = open_result(args.result)
    if args.format == "exr":
        paths = export_textures(res, out, overwrite=args.overwrite)
        print("wrote " + ", ".join(p.name for p in paths) + f" to {out}")
        return 0
    if args.format == "gltf":
        path = gltf.write_gltf(res, out, overwrite=args.overwrite)
        problems = gltf.validate(path)
        if problems:  # a bug, not the user's
            raise RuntimeError("the written glTF fails validation: " + "; ".join(problems))
        print(f"wrote {path} (quad and material; textures in {out / 'textures'})")
        return 0
    _positive("--width", args.width)
    _positive("--spp", args.spp)
    if args.black_level is not None and args.disk is None:
        raise UserError("--black-level is the glow around a --disk; without --disk the whole screen is white")
    try:
        path = mitsuba.write_scene(res, out, fresnel=args.fresnel, view=_camera(args.camera), light=_disk(args.disk),
                                   black_level=args.black_level or 0.0, emission=args.emission or "profile",
                                   camera="rectified" if args.rectified else "perspective", width=args.width, spp=args.spp or 64,
                                   overwrite=args.overwrite, ior=args.ior)
    except ValueError as exc:  # the light or the camera: the arguments'
        raise UserError(str(exc)) from None
    print(f"wrote {path} (render: mitsuba {path}, variant scalar_rgb)")
    return 0


def _camera(xyz):
    """None, or a camera position (3,) above the sample plane (a UserError otherwise)."""
    if xyz is None:
        return None
    E = np.asarray(xyz, np.float64)
    if not (np.all(np.isfinite(E)) and E[2] > 0):
        raise UserError(f"--camera {' '.join(map(str, xyz))}: the camera must be above the sample plane (Z > 0, world units)")
    return E


def _disk(cxr):
    from .render import Disk

    if cxr is None:
        return None
    if not (np.all(np.isfinite(cxr)) and cxr[2] > 0):
        raise UserError(f"--disk {' '.join(map(str, cxr))}: needs a finite centre and a radius R > 0 (screen units)")
    return Disk(*map(float, cxr))


def _relight(args) -> int:
    from . import render
    from .capture.photo_io import read_photo
    from .evaluate import relight_law, relight_result
    from .export.textures import write_exr
    from .fit.results import open_result, valid_map

    if not (0 <= args.black_level < 1) or args.ambient < 0:
        raise UserError("--black-level must be in [0, 1) and --ambient >= 0")
    if Path(args.out).suffix.lower() != ".exr":
        raise UserError(f"--out {args.out}: relight writes an OpenEXR image; name it IMG.exr")
    inputs = (args.result,) + ((args.compare,) if args.compare else ())
    out = output(args.out, "rendering", args.overwrite, inputs=inputs)
    res = open_result(args.result)
    N = res.sizes["y"]
    photo = None
    if args.compare is not None:
        if not Path(args.compare).is_file():
            raise UserError(f"--compare {args.compare}: no such photo")
        photo = read_photo(args.compare)
        if photo.shape[:2] != (N, N):
            raise UserError(f"--compare {args.compare}: {photo.shape[1]} x {photo.shape[0]} px, the result is {N} x {N}: "
                            "give a rectified photo of the sample at the result's resolution")
    E = _camera(args.camera)
    fresnel, ior = relight_law(res, args.fresnel, args.ior)
    img = relight_result(res, _disk(args.disk), E, fresnel, args.lobe, args.black_level, args.ambient, ior)
    camera = res.attrs["setup"]["E"] if E is None else E
    write_exr(out, img, {RENDERING_TAG[0]: RENDERING_TAG[1], "comments": f"paper-repro relight: disk {tuple(args.disk)}, camera "
                         f"{tuple(np.round(camera, 6))}, fresnel {fresnel}{'' if ior is None else f' (ior {ior})'}, lobe {args.lobe}; radiance in the fit's units"})
    note = ""
    if photo is not None:
        valid = valid_map(res)
        note = f"; PSNR against {args.compare}: {render.psnr(img, photo, mask=valid):.2f} dB" + (
            f" over the {int(valid.sum())} valid pixels" if not valid.all() else "")
    print(f"wrote {out} ({N} x {N}, camera at {', '.join(f'{v:.4g}' for v in camera)}){note}")
    return 0


ENVIRONMENT_ERRORS = (errno.EACCES, errno.EPERM, errno.EROFS, errno.ENOSPC, errno.EDQUOT, errno.ENOENT, errno.EISDIR, errno.ENOTDIR)
"""OSErrors that are the user's environment (permissions, a full disk, a missing path), not a bug."""


def _parser() -> argparse.ArgumentParser:
    from importlib.metadata import PackageNotFoundError, version

    from .capture.patterns import CALIBRATION_SQUARE
    from .simulate.samples import GENERATORS

    try:
        ver = version("paper-repro")
    except PackageNotFoundError:
        ver = "unknown"
    ap = argparse.ArgumentParser(prog="paper-repro", description="Frequency-domain SVBRDF capture (Aittala et al. 2013)")
    ap.add_argument("--version", action="version", version=f"paper-repro {ver}")
    sub = ap.add_subparsers(dest="command", required=True)
    over = "replace an existing output of the same kind (never an input, a plain folder or another file)"
    p = sub.add_parser("patterns", help="export the capture patterns for a real screen")
    p.add_argument("--width", type=int, required=True, help="screen width in pixels")
    p.add_argument("--height", type=int, required=True, help="screen height in pixels")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--frames", type=int, default=0, help="also write N thresholded binary frames per pattern")
    p.add_argument("--held-out", action="store_true", help="add the held-out verification frequencies")
    p.add_argument("--overwrite", action="store_true", help="replace the patterns of an earlier export in --out")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_patterns)
    s = sub.add_parser("simulate", help="simulate the capture of a material sample into a zarr store")
    s.add_argument("name", choices=sorted(GENERATORS), help="sample to capture")
    s.add_argument("--size", type=int, default=128, help="pixels per side, >= 8 (default 128)")
    s.add_argument("--seed", type=int, default=0, help="random seed of the sample and the camera noise (default 0)")
    s.add_argument("--screen-azimuth", type=float, default=0.0, metavar="DEG",
                   help="turn the screen by DEG degrees about the sample's normal, the camera fixed (a further screen placement)")
    s.add_argument("--screen-tilt", type=float, default=0.0, metavar="DEG",
                   help="tilt the screen DEG degrees further from the sample's normal (negative: towards it), the camera fixed "
                        "(a further screen placement; with --screen-azimuth, tilted first)")
    s.add_argument("--noise-seed", type=int, default=None, help="seed of the camera noise (default: from --seed; give a second placement another)")
    s.add_argument("--out", required=True, help="output capture store (directory, .zarr)")
    s.add_argument("--overwrite", action="store_true", help=over)
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=_simulate)
    i = sub.add_parser("import", help="import a real capture: a folder of linear EXR / 16-bit TIFF photos and a geometry YAML")
    i.add_argument("photo_dir", help="folder of photos named like the patterns (w+040+000_k1.exr, window.exr, black.exr, ...)")
    i.add_argument("--geometry", required=True, help="geometry YAML (format: paper_repro.capture.photo_io)")
    i.add_argument("--out", required=True, help="output capture store")
    i.add_argument("--clip-level", type=float, default=None,
                   help="photo value at which the camera saturates (default: a 16-bit TIFF's maximum; none for float EXR)")
    i.add_argument("--skip-linearity-check", action="store_true", help="import photos that look tone-mapped (not linear) anyway")
    i.add_argument("--overwrite", action="store_true", help=over)
    i.set_defaults(func=_import)
    e = sub.add_parser("export-photos", help="write a capture store's photos as EXR files plus geometry.yaml")
    e.add_argument("store", help="capture store")
    e.add_argument("--out", required=True, help="output folder")
    e.add_argument("--overwrite", action="store_true", help="replace photos and geometry.yaml already in --out")
    e.set_defaults(func=_export_photos)
    d = sub.add_parser("data", help="datasets of data_manifest.yaml")
    dsub = d.add_subparsers(dest="data_command", required=True)
    v = dsub.add_parser("verify", help="check every generated store against the manifest's statistics and content signatures")
    v.add_argument("--manifest", default="data_manifest.yaml", help="manifest file (default data_manifest.yaml)")
    v.add_argument("--data", default="data", help="directory holding the stores")
    v.add_argument("--size", type=int, default=None, help="only the datasets of this size")
    v.set_defaults(func=_data_verify)
    u = dsub.add_parser("summarize", help="write the statistics of the generated stores into the manifest")
    u.add_argument("--manifest", default="data_manifest.yaml", help="manifest file (default data_manifest.yaml)")
    u.add_argument("--data", default="data", help="directory holding the stores")
    u.add_argument("--size", type=int, default=128, help="the datasets of this size (default 128)")
    u.set_defaults(func=_data_summarize)
    c = sub.add_parser("calibrate", help="App. A: the monitor from a white-paper capture, or the geometry from a calibration photo (--photo)")
    c.add_argument("store", nargs="?", default=None, help="capture store of a sheet of white paper (monitor calibration)")
    c.add_argument("--out", required=True, help="output: monitor JSON, or with --photo a geometry YAML (its 'setup' for paper-repro import)")
    c.add_argument("--reference-albedo", type=float, default=1.0, help="the sheet's albedo if known (default 1, as the paper)")
    c.add_argument("--pixels", type=int, default=400, help="evenly spaced pixels to fit (default 400)")
    c.add_argument("--photo", default=None, help="perspective photo (linear EXR / 16-bit TIFF) of the white square in a mirror and the marker")
    c.add_argument("--focal", type=float, default=450.0, help="the photo's focal length in pixels (default 450)")
    c.add_argument("--square", type=float, nargs=3, default=CALIBRATION_SQUARE, metavar=("X", "Y", "HALF"),
                   help="the white square shown: centre and half side in screen units (default 0 0 1, what `patterns` shows)")
    c.add_argument("--aspect", type=float, default=None, help="screen width / height (with --photo)")
    c.add_argument("--meters-per-unit", type=float, default=None, help="screen width in metres / 2 pi (with --photo)")
    c.add_argument("--overwrite", action="store_true", help=over)
    c.add_argument("--quiet", action="store_true", help="no progress bar")
    c.set_defaults(func=_calibrate)
    f = sub.add_parser("fit", help="reconstruct SVBRDF maps from a capture store (Sec. 7)")
    f.add_argument("store", help="capture store")
    f.add_argument("--monitor", required=True, help="monitor calibration JSON of the capture's screen (paper-repro calibrate)")
    f.add_argument("--out", required=True, help="output result store (an interrupted fit resumes from OUT.partial)")
    f.add_argument("--placement", action="append", default=[], metavar="STORE",
                   help="a capture of the same sample with the screen elsewhere and the camera fixed, fitted jointly (repeatable)")
    f.add_argument("--per-pixel-size", type=int, default=None, help="resolution of the per-pixel stage, dividing the capture's (default 512)")
    f.add_argument("--basic-restarts", action="store_true",
                   help="restart only the pixels with unexplained data or a_d > 1, around their start (faster, less accurate; figures/README.md)")
    f.add_argument("--lobe", choices=("microfacet", "ggx", "app_c"), default="microfacet",  # model.SPECULAR_LOBES
                   help="the model's specular lobe: Beckmann microfacet (default), GGX (heavier tails: plastics, metals), "
                   "or App. C's Gaussians (the paper's)")
    f.add_argument("--ior", type=float, default=None,
                   help="the material's index of refraction, if known (1.5 for most plastics): the exact dielectric's Fresnel "
                   "across the lobe (default: Schlick's at F0 = 0.06, the paper's); relight then renders that law by default")
    f.add_argument("--metal", action="store_true",
                   help="the material is a metal: Schlick's Fresnel at a metal's grey F0 = 0.7 across the lobe, nearly flat "
                   "(default: at F0 = 0.06, the paper's); relight then renders a metal's (--fresnel conductor) by default")
    f.add_argument("--force-monitor", action="store_true", help="use a monitor calibration made on another (or an unrecorded) screen")
    f.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run the per-pixel stage on the dask.distributed cluster of this scheduler (default: local threads)")
    f.add_argument("--overwrite", action="store_true", help=over)
    f.add_argument("--quiet", action="store_true", help="no progress bars")
    f.set_defaults(func=_fit)
    ev = sub.add_parser("evaluate", help="JSON accuracy metrics of a result against a ground truth (a simulated capture, or your own maps)")
    ev.add_argument("result", help="result store (paper-repro fit)")
    ev.add_argument("--truth", required=True, help="the simulated capture store the result was fitted from, or a folder of "
                    "EXR truth maps (diffuse.exr, normal.exr, optional specular/sigma/gamma/region.exr: paper_repro.evaluate.TRUTH_FILES)")
    ev.add_argument("--no-relight", action="store_true", help="skip the relit-image PSNR")
    ev.set_defaults(func=_evaluate)
    x = sub.add_parser("export", help="write a result's maps as EXR textures, a Mitsuba 3 scene or a glTF 2.0 material")
    x.add_argument("result", help="result store (paper-repro fit)")
    x.add_argument("--out", required=True, help="output folder")
    x.add_argument("--format", choices=("exr", "mitsuba", "gltf"), default="exr",
                   help="exr: linear EXR textures (default); mitsuba: scene.xml and textures/; gltf: sample.gltf, sample.bin and PNGs")
    x.add_argument("--fresnel", choices=("dielectric", "none", "capture"), default=None,
                   help="mitsuba: the lobes' Fresnel: exact dielectric (index --ior, default 1.6488: F0 = 0.06) relative to the capture's "
                   "(default), none, or the capture's frozen (the default for a fit --metal)")
    x.add_argument("--ior", type=float, default=None,
                   help="mitsuba, with the dielectric Fresnel: the material's index of refraction (1.5 for most plastics; default the "
                   "one the result was fitted with, fit --ior, else 1.6488)")
    x.add_argument("--camera", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"),
                   help="mitsuba: camera position in world units (default: the capture's camera)")
    x.add_argument("--disk", type=float, nargs=3, default=None, metavar=("CX", "CY", "R"),
                   help="mitsuba: light the sample by a white disk on the screen (screen units) instead of the whole screen white")
    x.add_argument("--black-level", type=float, default=None, help="mitsuba, with --disk: the rest of the screen glows at this fraction of white (default 0)")
    x.add_argument("--emission", choices=("profile", "flat"), default=None,
                   help="mitsuba: the monitor's angular profile baked as seen from the sample's centre (default) or a uniform screen")
    x.add_argument("--rectified", action="store_true",
                   help="mitsuba: image plane parallel to the sample, the image exactly the sample square (as the photos); default: looking at it")
    x.add_argument("--width", type=int, default=None, help="mitsuba: image width in pixels (default: the result's resolution)")
    x.add_argument("--spp", type=int, default=None, help="mitsuba: samples per pixel (default 64)")
    x.add_argument("--overwrite", action="store_true", help="replace files of the same export already in --out")
    x.set_defaults(func=_export)
    r = sub.add_parser("relight", help="render a result under a disk light on its screen from any camera, and its PSNR against a photo")
    r.add_argument("result", help="result store (paper-repro fit)")
    r.add_argument("--disk", type=float, nargs=3, required=True, metavar=("CX", "CY", "R"),
                   help="white disk on the capture screen: centre and radius in screen units (the screen is [-pi, pi] x [-pi/a, pi/a])")
    r.add_argument("--camera", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"),
                   help="camera position in world units, Z > 0 (default: the capture's camera)")
    r.add_argument("--fresnel", choices=("schlick", "none", "capture", "conductor", "dielectric"), default=None,  # evaluate.RELIGHT_FRESNEL
                   help="schlick: Fresnel restored at the new geometry; none: the normal-incidence a_s as is; "
                   "capture: the capture's factor frozen (Fig. 10's 'without Fresnel'); conductor: a metal's "
                   "(Schlick's curve with the pixel's own F0); dielectric: the exact dielectric's of index --ior "
                   "(default: the law the fit was told, fit --metal: conductor, fit --ior: dielectric; else schlick)")
    r.add_argument("--ior", type=float, default=None,
                   help="with --fresnel dielectric: the material's index of refraction (1.5 for most plastics; default the one "
                   "the result was fitted with, fit --ior, else 1.6488, the index of the paper's F0 = 0.06)")
    r.add_argument("--lobe", choices=("microfacet", "ggx", "blinn", "gaussian"), default=None,  # render.LOBES
                   help="the specular lobe: Beckmann microfacet, GGX, Blinn (the paper's renderings) or App. C's Gaussians "
                   "(default: the one the fit's model used)")
    r.add_argument("--black-level", type=float, default=0.0, help="the rest of the screen glows at this fraction of white (default 0; the simulator's 0.002)")
    r.add_argument("--ambient", type=float, default=0.0, help="room light reaching the sample, relative to white (default 0; the simulator's 0.002)")
    r.add_argument("--out", required=True, help="output rendering, linear EXR (the sample square, row 0 = +y)")
    r.add_argument("--compare", default=None, help="a rectified linear photo (EXR / 16-bit TIFF) of the same view and light: print the PSNR")
    r.add_argument("--overwrite", action="store_true", help="replace a rendering an earlier relight wrote at --out")
    r.set_defaults(func=_relight)
    sub.add_parser("bench", help="run the benchmarks (paper-repro bench --help lists their options)", add_help=False)
    return ap


@contextlib.contextmanager
def _on_interrupt(message: str):
    """While the command runs, Ctrl-C (SIGINT) prints ``message`` and exits with status 130 at
    once, wherever the main thread is (an import, a wait for a worker thread): what the command
    leaves is resumable or removed by its next run. SIGINT left ignored (a background job) stays
    ignored; off the main thread nothing changes."""
    def handler(signum, frame):
        print(message, file=sys.stderr)
        sys.stderr.flush()
        sys.stdout.flush()
        os._exit(130)

    try:
        previous = signal.getsignal(signal.SIGINT)
        if previous is signal.SIG_IGN:
            raise ValueError("SIGINT is ignored")
        signal.signal(signal.SIGINT, handler)
    except ValueError:  # not the main thread, or ignored on purpose
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    interrupted = "interrupted"
    try:
        if argv[:1] == ["bench"]:
            from . import bench

            bench.main(argv[1:])
            return 0
        args = _parser().parse_args(argv)
        if args.command == "fit":
            interrupted = "interrupted; rerun the same command to resume"
        with _on_interrupt(interrupted):
            return args.func(args)
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        if exc.errno not in ENVIRONMENT_ERRORS:
            raise
        where = f" {exc.filename}" if exc.filename else ""
        print(f"error: cannot access{where}: {exc.strerror}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(interrupted, file=sys.stderr)
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(130)  # now: without waiting for a worker thread's computation to finish


if __name__ == "__main__":
    sys.exit(main())
