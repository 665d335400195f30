"""Notebook hygiene: every percent-format source has its executed .ipynb beside it, with the same
cells (so nbval checks what is reviewed), and saves its figure under its own number."""

import re
from pathlib import Path

import nbformat
import pytest

from paper_repro.figures import notebooks

SOURCES = notebooks.sources()


def test_there_are_notebooks():
    assert len(SOURCES) >= 2


@pytest.mark.parametrize("src", SOURCES, ids=lambda p: p.name)
def test_stored_notebook_matches_its_source(src: Path):
    stored = nbformat.read(src.with_suffix(".ipynb"), as_version=4)
    built = notebooks.build(src)
    assert [c.source for c in stored.cells] == [c.source for c in built.cells]
    assert [c.cell_type for c in stored.cells] == [c.cell_type for c in built.cells]
    assert all(c.get("execution_count") for c in stored.cells if c.cell_type == "code"), "not executed"
    for cell in stored.cells:
        for out in cell.get("outputs", []):
            assert not any(k.startswith("image/") for k in out.get("data", {})), "images must be stripped"
            assert out.get("name") != "stderr", "notebooks must not write to stderr"


@pytest.mark.parametrize("src", SOURCES, ids=lambda p: p.name)
def test_notebook_saves_its_figure(src: Path):
    """Each notebook saves a figure named after its number (``figures.save(FIGURE, "NN_...")``)."""
    assert re.search(rf'figures\.save\([\w.]+, "{re.escape(src.name[:3])}', src.read_text())


METHOD = [p for p in SOURCES if p.name.startswith("m")]


def test_method_series_follows_the_figure_series():
    figure = [p for p in SOURCES if p.name[:2].isdigit()]
    assert [p.name[:3] for p in METHOD] == [f"m{i:02d}" for i in range(1, len(METHOD) + 1)]
    assert SOURCES == figure + METHOD


@pytest.mark.parametrize("src", METHOD, ids=lambda p: p.name)
def test_method_notebook_opens_with_what_you_will_learn(src: Path):
    first = notebooks.build(src).cells[0]
    assert first.cell_type == "markdown" and "## What you will learn" in first.source
