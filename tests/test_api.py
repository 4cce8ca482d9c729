"""The package's public face: the verbs at the top (lazily), ``__all__`` in every module, and a
docstring on every public name."""

from __future__ import annotations

import ast
import importlib
import inspect
import json
import os
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import auvmission

ROOT = Path(__file__).resolve().parent.parent
LIBRARY = ROOT / "auvmission"
VERBS = (
    "read_area",
    "load_config",
    "plan_survey",
    "write_survey",
    "evaluate_mission",
    "replay_mission",
    "check_mission",
    "read_mission",
    "write_mission",
    "connect",
)
MODULES = sorted(info.name for info in pkgutil.iter_modules(auvmission.__path__) if info.name != "__main__")


def _python(code: str) -> str:
    done = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    return done.stdout


@pytest.mark.parametrize("name", auvmission.__all__)
def test_every_exported_name_resolves_and_has_a_docstring(name: str) -> None:
    value = getattr(auvmission, name)
    if name != "__version__":
        assert inspect.getdoc(value), name


def test_the_verbs_are_exported_and_callable() -> None:
    for verb in VERBS:
        assert verb in auvmission.__all__
        assert callable(getattr(auvmission, verb))
    assert auvmission.plan_survey is importlib.import_module("auvmission.survey").plan_survey
    with pytest.raises(AttributeError, match="no attribute 'plan_everything'"):
        _ = auvmission.plan_everything  # type: ignore[attr-defined]


def test_import_is_lazy() -> None:
    """``import auvmission`` loads none of the heavy libraries (the CLI's start-up needs it)."""
    heavy = ("numpy", "scipy", "shapely", "pyproj", "pymavlink", "matplotlib", "dask", "click")
    code = "import sys, json, auvmission; print(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))"
    assert set(json.loads(_python(code))).isdisjoint(heavy)


def test_help_shows_the_verbs() -> None:
    text = _python("import auvmission; help(auvmission)")
    functions = text.split("\nFUNCTIONS\n", 1)[1]
    for verb in VERBS:
        assert f"\n    {verb}(" in functions, verb


@pytest.mark.parametrize("name", MODULES)
def test_every_module_declares_its_public_names(name: str) -> None:
    module = importlib.import_module(f"auvmission.{name}")
    assert isinstance(module.__all__, list), name
    tree = ast.parse((LIBRARY / f"{name}.py").read_text())
    defined = {n.name for n in tree.body if isinstance(n, ast.FunctionDef | ast.ClassDef)}
    for exported in module.__all__:
        assert hasattr(module, exported), f"{name}.__all__ names {exported!r}, which it lacks"
    public = {d for d in defined if not d.startswith("_")}
    assert public <= set(module.__all__), f"{name}: public but not in __all__: {public - set(module.__all__)}"
    for exported in public:
        assert inspect.getdoc(getattr(module, exported)), f"{name}.{exported} has no docstring"
