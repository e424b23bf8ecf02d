"""``pip install .[test]`` installs everything the Python tests import, and no test skips
silently for a missing module.

Read statically (ast) from ``tests/python/*.py``: every module a test imports — at the top,
inside a function, or through ``conftest.require`` — is the standard library, rpr3 itself, a
test helper of this folder, numpy (rpr3's own dependency) or a distribution listed in the
``test`` extra of ``pyproject.toml``. Optional imports go through ``conftest.require`` (which
fails under ``CI=true``), never ``pytest.importorskip`` (which always skips).
"""

from __future__ import annotations

import ast
import pathlib
import re
import sys

import tomllib

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
# Import name → the distribution that provides it, where the two differ.
DISTRIBUTION = {
    "pinocchio": "pin",
    "distributed": "dask",
    "yaml": "pyyaml",
    "PIL": "pillow",
    "trove_classifiers": "trove-classifiers",
}


def extra_requirements() -> set[str]:
    extra = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"
    ]["test"]
    return {re.split(r"[\[<>=!~; ]", req, maxsplit=1)[0].lower() for req in extra}


def imported_modules(tree: ast.Module) -> set[str]:
    """Top-level names of every module imported, and of every ``require("…")`` argument."""
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
        elif (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id == "require"
            and node.args
            and isinstance(node.args[0], ast.Constant)
        ):
            names.add(str(node.args[0].value).split(".")[0])
    return names


def importorskip_calls(tree: ast.Module) -> list[int]:
    return [
        node.lineno
        for node in ast.walk(tree)
        if isinstance(node, ast.Attribute) and node.attr == "importorskip"
    ]


def test_the_test_extra_covers_every_import():
    local = {p.stem for p in HERE.glob("*.py")}
    allowed = extra_requirements()
    missing: dict[str, list[str]] = {}
    for path in sorted(HERE.glob("*.py")):
        for name in imported_modules(ast.parse(path.read_text())):
            if name in sys.stdlib_module_names or name in local or name in ("rpr3", "numpy"):
                continue
            if name == "rpr3_no_such_peer":  # the test of require's own failure
                continue
            if DISTRIBUTION.get(name, name).lower() not in allowed:
                missing.setdefault(name, []).append(path.name)
    assert not missing, f"imported by the tests but not in the test extra: {missing}"


def test_no_test_skips_silently_for_a_missing_module():
    found = {
        path.name: lines
        for path in sorted(HERE.glob("*.py"))
        if (lines := importorskip_calls(ast.parse(path.read_text())))
    }
    assert not found, f"pytest.importorskip skips even under CI=true; use require: {found}"


def test_the_checker_sees_what_it_checks():
    tree = ast.parse(
        "import os, pandas.io\nfrom scipy import stats\n"
        "def f():\n    import pymoo\n    require('matplotlib.image')\n"
        "    pytest.importorskip('x')\n"
    )
    assert imported_modules(tree) == {"os", "pandas", "scipy", "pymoo", "matplotlib"}
    assert importorskip_calls(tree) == [6]
    assert {"pin", "mujoco", "pandas", "dask", "hypothesis"} <= extra_requirements()
