"""The distributions as a user installs them: the abi3 wheel and the sdist of ``make wheel``
(in ``target/dist``; ``make test`` builds them before pytest).

- The wheel's name, tags and metadata: one version for the crates, the wheel and
  ``rpr3.__version__``; every classifier one of PyPI's; the extras; the module, stubs, py.typed.
- The sdist holds what building from source needs (both crates, the lock file, the Python
  package, the README).
- The wheel installed into a fresh virtual environment whose PATH has no cargo and no rustc:
  rpr3 imports from there, the README's Python examples run (each block in its own empty
  folder, as tests/python/test_demo_and_readme.py runs them; the blocks found by
  tests/python/test_docs.py's finder), and ``rpr3 demo --out DIR`` writes its 20 runs.
"""

from __future__ import annotations

import email.parser
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tarfile
import zipfile

import pytest
import rpr3
from test_docs import python_blocks

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib  # type: ignore[no-redef]

ROOT = pathlib.Path(__file__).resolve().parents[2]
DIST = ROOT / "target" / "dist"
WHEEL_TAG = "cp39-abi3-manylinux_2_28_x86_64"


def _one(pattern: str) -> pathlib.Path:
    found = sorted(DIST.glob(pattern))
    if not found:
        if os.environ.get("CI"):
            pytest.fail(f"no {pattern} in {DIST}: make wheel builds it")
        pytest.skip(f"no {pattern} in {DIST} (make wheel)")
    assert len(found) == 1, found
    return found[0]


@pytest.fixture(scope="module")
def wheel() -> pathlib.Path:
    return _one("rpr3-*.whl")


@pytest.fixture(scope="module")
def sdist() -> pathlib.Path:
    return _one("rpr3-*.tar.gz")


def workspace_version() -> str:
    cargo = tomllib.loads((ROOT / "Cargo.toml").read_text())
    return cargo["workspace"]["package"]["version"]


def test_one_version_for_the_crates_the_wheel_and_the_module(wheel, sdist):
    version = workspace_version()
    for crate in ("rpr3-core", "rpr3-py"):
        manifest = tomllib.loads((ROOT / "crates" / crate / "Cargo.toml").read_text())
        assert manifest["package"]["version"] == {"workspace": True}, crate
    assert wheel.name == f"rpr3-{version}-{WHEEL_TAG}.whl"
    assert sdist.name == f"rpr3-{version}.tar.gz"
    assert rpr3.__version__ == version


def test_the_wheel_holds_the_module_its_stubs_and_complete_metadata(wheel):
    from trove_classifiers import classifiers as known

    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        info = f"rpr3-{workspace_version()}.dist-info"
        meta = email.parser.Parser().parsestr(z.read(f"{info}/METADATA").decode())
        tags = email.parser.Parser().parsestr(z.read(f"{info}/WHEEL").decode())
        entry_points = z.read(f"{info}/entry_points.txt").decode()
    assert {"rpr3/_rpr3.abi3.so", "rpr3/py.typed", "rpr3/_rpr3.pyi", "rpr3/__init__.py"} <= names
    assert not [n for n in names if re.search(r"cpython-\d+.*\.so$", n)], "one abi3 module only"
    assert tags["Root-Is-Purelib"] == "false" and tags.get_all("Tag") == [WHEEL_TAG]
    assert meta["Name"] == "rpr3" and meta["Requires-Python"] == ">=3.9"
    assert meta["License-Expression"] == "MIT OR Apache-2.0"
    assert "3-DOF parallel" in meta["Summary"]
    assert meta["Description-Content-Type"].startswith("text/markdown") and meta.get_payload()
    urls = dict(u.split(", ", 1) for u in meta.get_all("Project-URL"))
    assert {"Homepage", "Documentation", "Repository", "Issues"} <= set(urls)
    classifiers = meta.get_all("Classifier")
    assert classifiers and not set(classifiers) - known, set(classifiers) - known
    assert not [c for c in classifiers if c.startswith("License ::")], "PEP 639: SPDX only"
    assert {"plot", "design", "test", "docs"} <= set(meta.get_all("Provides-Extra"))
    assert any(r.startswith("numpy") for r in meta.get_all("Requires-Dist"))
    assert "rpr3=rpr3.__main__:main" in entry_points.replace(" ", "")


def test_the_sdist_holds_what_a_build_from_source_needs(sdist):
    with tarfile.open(sdist) as t:
        top = f"rpr3-{workspace_version()}/"
        names = {n.removeprefix(top) for n in t.getnames()}
    for needed in (
        "pyproject.toml",
        "Cargo.toml",
        "Cargo.lock",
        "README.md",
        "crates/rpr3-core/Cargo.toml",
        "crates/rpr3-core/README.md",
        "crates/rpr3-core/src/lib.rs",
        "crates/rpr3-py/Cargo.toml",
        "crates/rpr3-py/src/lib.rs",
        "python/rpr3/__init__.py",
        "python/rpr3/_rpr3.pyi",
        "PKG-INFO",
    ):
        assert needed in names, needed


def _without_rust(venv: pathlib.Path) -> dict[str, str]:
    """The environment with the venv first on PATH and no folder holding cargo or rustc
    (~/.cargo/bin, a system toolchain), no cargo/rustup variables, no PYTHONPATH."""
    keep = [
        d
        for d in os.environ.get("PATH", "").split(os.pathsep)
        if d and not any((pathlib.Path(d) / exe).exists() for exe in ("cargo", "rustc"))
    ]
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith(("CARGO", "RUSTUP", "RUSTC", "PYTHON", "VIRTUAL_ENV"))
    }
    env["PATH"] = os.pathsep.join([str(venv / "bin"), *keep])
    env["VIRTUAL_ENV"] = str(venv)
    env["MPLBACKEND"] = "Agg"
    return env


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory) -> tuple[pathlib.Path, dict[str, str]]:
    """A fresh venv with the wheel (and its plot and design extras, which the README's examples
    use) installed from PyPI's packages, nothing of the repository's build."""
    venv = tmp_path_factory.mktemp("wheel") / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    env = _without_rust(venv)
    py = str(venv / "bin" / "python")
    subprocess.run(
        # --no-compile: no .pyc of every installed package written up front (half the time).
        [
            py,
            "-m",
            "pip",
            "install",
            "-q",
            "--no-compile",
            "--disable-pip-version-check",
            f"{wheel}[plot,design]",
        ],
        check=True,
        timeout=900,
        env=env,
    )
    return venv, env


def _run(installed, args, cwd, timeout=600) -> subprocess.CompletedProcess[str]:
    venv, env = installed
    p = subprocess.run(
        args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout, check=False
    )
    assert p.returncode == 0, f"{args}: exit {p.returncode}\n{p.stdout[-2000:]}\n{p.stderr[-4000:]}"
    return p


def test_the_wheel_imports_without_a_rust_toolchain(installed, tmp_path):
    venv, _ = installed
    probe = (
        "import shutil, sys, rpr3, rpr3._rpr3 as m\n"
        "assert shutil.which('cargo') is None and shutil.which('rustc') is None, 'cargo on PATH'\n"
        "print(rpr3.__version__, rpr3.__file__, m.__file__, sys.version_info[:2])\n"
    )
    out = _run(installed, [str(venv / "bin" / "python"), "-c", probe], tmp_path).stdout.split()
    version, package, module = out[0], pathlib.Path(out[1]), pathlib.Path(out[2])
    assert version == workspace_version()
    assert package.is_relative_to(venv) and module.name == "_rpr3.abi3.so", (package, module)


def test_the_readme_examples_run_from_the_wheel(installed, tmp_path):
    venv, _ = installed
    blocks = python_blocks(ROOT / "README.md")
    assert blocks, "README has no python example"
    for i, code in enumerate(blocks, start=1):
        folder = tmp_path / f"block{i}"
        folder.mkdir()
        (folder / f"block{i}.py").write_text(code)
        _run(installed, [str(venv / "bin" / "python"), f"block{i}.py"], folder)


def test_the_demo_runs_from_the_wheel(installed, tmp_path):
    venv, _ = installed
    out = tmp_path / "demo"
    assert shutil.which("rpr3", path=str(venv / "bin"))
    _run(installed, [str(venv / "bin" / "rpr3"), "demo", "--out", str(out)], tmp_path, 1200)
    logs, pngs = sorted(out.glob("*.mcap")), sorted(out.glob("*.png"))
    assert len(logs) == 20 and len(pngs) == 20 and (out / "summary.md").is_file()
    total = sum(p.stat().st_size for p in out.iterdir())
    # 100 MB with the compact logs' defaults (zstd, the scene at 60 Hz; 278 MB before them),
    # the JSON signals at every step most of it.
    print(f"rpr3 demo from the wheel: {total / 1e6:.1f} MB")
    assert total < 115e6, total
