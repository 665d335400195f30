"""The ``paper-repro`` command line.

Subcommands:

* ``paper-repro patterns --width W --height H --out DIR``: the images to show on a real screen
  (Sec. 4.3), one 8-bit PNG per photo, with ``listing.json`` saying which photo each belongs to;
  ``--frames N`` also writes each pattern's thresholded binary frame sequence (Sec. 4.2) as a
  bit-packed ``.npz``.
* ``paper-repro bench``: the benchmarks of :mod:`paper_repro.bench`.
"""

from __future__ import annotations

import argparse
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
    b = sub.add_parser("bench", help="run the benchmarks (see python -m paper_repro.bench --help)")
    b.add_argument("rest", nargs=argparse.REMAINDER)
    b.set_defaults(func=_bench)
    args = ap.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
