"""The paper's figures (Sec. 4-9): what the notebooks draw with, and :func:`save`, which writes
every figure the same way (PNG and PDF into the project's ``figures/``).

- :mod:`~paper_repro.figures.panels`       image panels (sRGB rows, normal maps, error maps)
- :mod:`~paper_repro.figures.pixel`        one pixel's data and fit: spectrum and model slices, the
  primal lobe, the truncated inverse Fourier transform, Fig. 2's points (Sec. 4.4)
- :mod:`~paper_repro.figures.pixel_plots`  one pixel in one figure (Figs. 2-4)
- :mod:`~paper_repro.figures.walkthrough`  the method notebooks' steps
- :mod:`~paper_repro.figures.explorer`     the interactive explorer (notebook 14)
- :mod:`~paper_repro.figures.notebooks`    running the notebooks (``make figures``, ``make notebooks``)
"""

from __future__ import annotations

import os
from pathlib import Path


def figures_dir() -> Path:
    """``$PAPER_REPRO_FIGURES`` if set, else the ``figures/`` beside the nearest ``notebooks/``
    found walking up from the working directory (notebooks run inside ``notebooks/``)."""
    env = os.environ.get("PAPER_REPRO_FIGURES")
    if env:
        return Path(env)
    here = Path.cwd().resolve()
    for d in (here, *here.parents):
        if (d / "notebooks").is_dir() and (d / "paper_repro").is_dir():
            return d / "figures"
    return here / "figures"


def save(fig, name: str, dpi: int = 150) -> None:
    """Write ``fig`` as ``figures/<name>.png`` and ``.pdf``, replacing older versions (returns
    nothing, so that notebooks print no machine-specific paths)."""
    out = figures_dir()
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{name}.png", out / f"{name}.pdf"]
    # fixed metadata so that regenerated files differ only when the figure does
    fig.savefig(paths[0], dpi=dpi, bbox_inches="tight", metadata={"Software": None})
    fig.savefig(paths[1], bbox_inches="tight", metadata={"Creator": None, "Producer": None, "CreationDate": None})
