"""Run the notebooks in order (``make figures``): each ``notebooks/NN_*.py`` (jupytext percent
format, the reviewable source) becomes ``NN_*.ipynb``, is executed headless, and is saved with
its text outputs (images are stripped: they live in ``figures/``, and nbval ignores them).

``python -m paper_repro.notebooks [NAME ...]`` runs all notebooks or those whose file names
contain one of the NAMEs. Figures a notebook made before (``figures/NN_*``) are removed first,
so nothing is left stale.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
FIGURES = ROOT / "figures"


def sources(names=()) -> list[Path]:
    """Notebook sources ``notebooks/NN_*.py`` in run order, filtered by ``names``."""
    all_ = sorted(p for p in NOTEBOOKS.glob("[0-9][0-9]_*.py"))
    return [p for p in all_ if not names or any(n in p.name for n in names)]


def build(src: Path):
    """The notebook (nbformat node) of a percent-format source, with the python3 kernel."""
    import jupytext

    nb = jupytext.read(src)
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.metadata.pop("jupytext", None)
    return nb


def strip_images(nb):
    """Drop image data from outputs (kept as figures/ files), keep the text that nbval compares."""
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            data = out.get("data")
            if data:
                for key in [k for k in data if k.startswith("image/")]:
                    del data[key]
    return nb


def run(src: Path, timeout: int = 1800) -> Path:
    import nbformat
    from nbclient import NotebookClient

    prefix = src.name[:3]  # 'NN_'
    for old in FIGURES.glob(f"{prefix}*"):
        if old.suffix in (".png", ".pdf"):
            old.unlink()
    nb = build(src)
    NotebookClient(nb, timeout=timeout, kernel_name="python3", resources={"metadata": {"path": str(NOTEBOOKS)}}).execute()
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            if out.get("output_type") == "stream" and out.get("name") == "stderr":
                raise RuntimeError(f"{src.name} wrote to stderr (nbval would fail): {out.get('text', '')[:500]}")
    dst = src.with_suffix(".ipynb")
    nbformat.write(strip_images(nb), dst)
    return dst


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="run only notebooks whose names contain these")
    args = ap.parse_args(argv)
    srcs = sources(args.names)
    if not srcs:
        print("no notebooks matched", file=sys.stderr)
        return 1
    for i, src in enumerate(srcs, 1):
        t0 = time.perf_counter()
        print(f"[{i}/{len(srcs)}] {src.name} ...", flush=True)
        run(src)
        print(f"[{i}/{len(srcs)}] {src.name} done in {time.perf_counter() - t0:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
