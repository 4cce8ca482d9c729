"""The ``>>>`` examples of every library module run, and pass, as part of the suite."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import auvmission

MODULES = sorted(
    f"auvmission.{info.name}" for info in pkgutil.iter_modules(auvmission.__path__) if info.name != "__main__"
)


@pytest.mark.parametrize("name", ["auvmission", *MODULES])
def test_module_examples_pass(name: str) -> None:
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in finder.find(module, name):
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples of {name} failed (see above)"


def test_the_examples_are_found() -> None:
    """The runner above finds examples at all (a finder that found none would pass every module)."""
    finder = doctest.DocTestFinder(exclude_empty=True)
    found = {
        name: sum(len(t.examples) for t in finder.find(importlib.import_module(name), name))
        for name in ["auvmission", *MODULES]
    }
    for name in (
        "auvmission",
        "auvmission.config",
        "auvmission.formats",
        "auvmission.area",
        "auvmission.link",
    ):
        assert found[name] > 0, name
    assert sum(found.values()) >= 30
