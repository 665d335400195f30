"""Run the notebooks in order: each ``notebooks/NN_*.py`` (the figure series, one per figure)
and ``notebooks/mNN_*.py`` (the method series, stepping through the paper in reading order), in
jupytext percent format (the reviewable source), is executed headless and saved with its text
outputs (images are stripped: they live in the figures directory, and nbval ignores them).

``python -m paper_repro.figures.notebooks [NAME ...]`` (``make figures``) runs all notebooks, or those
whose file names contain one of the NAMEs, on the workspace of the environment
(:mod:`paper_repro.pipeline`; 128 x 128 by default), writes their figures to ``figures/`` and the
executed notebooks to ``figures/notebooks/``. With ``--reference`` (``make notebooks``) the
executed notebooks become ``notebooks/NN_*.ipynb`` (and ``mNN_*.ipynb``), the outputs nbval
compares in ``make test``, which runs them on the small workspace of :data:`NBVAL_ENV`. Figures a
notebook made before (``NN_*.png``, ``.pdf``; ``mNN*`` for the method series) are removed first,
so nothing is left stale.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from . import figures_dir

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = ROOT / "notebooks"
NBVAL_ENV = {"PAPER_REPRO_SIZE": "32", "PAPER_REPRO_DATA": "build/nbval/data", "PAPER_REPRO_RESULTS": "build/nbval/results",
             "PAPER_REPRO_FIGURES": "build/nbval/figures"}
"""The small workspace of the nbval references and of ``make test`` (paths relative to the project;
the Makefile's ``NBVAL_ENV`` is the same under its directory, checked by ``tests/test_packaging.py``)."""


def sources(names=()) -> list[Path]:
    """Notebook sources in run order, filtered by ``names``: the figure series
    ``notebooks/NN_*.py``, then the method series ``notebooks/mNN_*.py`` (each in its own order)."""
    all_ = sorted(NOTEBOOKS.glob("[0-9][0-9]_*.py")) + sorted(NOTEBOOKS.glob("m[0-9][0-9]_*.py"))
    return [p for p in all_ if not names or any(n in p.name for n in names)]


def build(src: Path):
    """The notebook (nbformat node) of a percent-format source, with the python3 kernel."""
    import jupytext  # lazy: only to run notebooks

    nb = jupytext.read(src)
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.metadata.pop("jupytext", None)
    for i, cell in enumerate(nb.cells):
        cell["id"] = f"cell-{i:02d}"  # stable ids: a rerun changes only what the notebook printed
    return nb


def strip_images(nb):
    """Drop image data from outputs (kept as figures/ files) and the execution timestamps, keep the
    text that nbval compares: a rerun changes only what the notebook printed."""
    for cell in nb.cells:
        cell.get("metadata", {}).pop("execution", None)
        for out in cell.get("outputs", []):
            data = out.get("data")
            if data:
                for key in [k for k in data if k.startswith("image/")]:
                    del data[key]
    return nb


def run(src: Path, out_dir: Path, timeout: int = 1800) -> Path:
    """Execute ``src`` in ``notebooks/`` and write it with its text outputs to ``out_dir``."""
    import nbformat  # lazy: only to run notebooks
    from nbclient import NotebookClient  # lazy: only to run notebooks


    prefix = src.name[:3]  # 'NN_', or 'mNN' for the method series
    for old in figures_dir().glob(f"{prefix}*"):
        if old.suffix in (".png", ".pdf"):
            old.unlink()
    nb = build(src)
    NotebookClient(nb, timeout=timeout, kernel_name="python3", resources={"metadata": {"path": str(NOTEBOOKS)}},
                   extra_arguments=["--IPKernelApp.log_level=ERROR"]).execute()  # no start-up chatter
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            if out.get("output_type") == "stream" and out.get("name") == "stderr":
                raise RuntimeError(f"{src.name} wrote to stderr (nbval would fail): {out.get('text', '')[:500]}")
    out_dir.mkdir(parents=True, exist_ok=True)
    dst = out_dir / src.with_suffix(".ipynb").name
    nbformat.write(strip_images(nb), dst)
    return dst


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="run only notebooks whose names contain these")
    ap.add_argument("--reference", action="store_true",
                    help="on the small nbval workspace, writing notebooks/NN_*.ipynb (the outputs make test compares)")
    args = ap.parse_args(argv)
    if args.reference:
        os.environ.update({k: str(ROOT / v) if k != "PAPER_REPRO_SIZE" else v for k, v in NBVAL_ENV.items()})
    out_dir = NOTEBOOKS if args.reference else ROOT / "figures" / "notebooks"
    srcs = sources(args.names)
    if not srcs:
        print("no notebooks matched", file=sys.stderr)
        return 1
    for i, src in enumerate(srcs, 1):
        t0 = time.perf_counter()
        print(f"[{i}/{len(srcs)}] {src.name} ...", flush=True)
        run(src, out_dir)
        print(f"[{i}/{len(srcs)}] {src.name} done in {time.perf_counter() - t0:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
