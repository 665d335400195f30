"""The docstrings' examples (``>>>``) run and print what they say."""

import doctest
import importlib
import pkgutil

import pytest

import paper_repro

MODULES = sorted(m.name for m in pkgutil.walk_packages(paper_repro.__path__, "paper_repro.") if not m.name.endswith("__main__"))


def _with_examples():
    for name in MODULES:
        if any(t.examples for t in doctest.DocTestFinder().find(importlib.import_module(name))):
            yield name


@pytest.mark.parametrize("name", list(_with_examples()))
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0, f"{name}: {result.failed} of {result.attempted} examples failed"
