"""Every ```python block of the documentation site (docs/**/*.md) runs as written.

Each page's blocks run in order in one namespace (a later block uses what an earlier one
made), in a fresh, empty temporary folder: a page names no file it does not write itself, so
that it runs in any folder, as a user with the installed package runs it. A block titled as a
script (```` ```python title="name.py" ````) is saved under its name and run as one
(``python name.py``, in its own process), as the page tells the user to. A failure names the
page and the block's number.
"""

from __future__ import annotations

import os
import pathlib
import re
import subprocess
import sys
import traceback

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
FENCE = re.compile(r"^```python([^\n]*)\n(.*?)^```", re.S | re.M)
SCRIPT_TITLE = re.compile(r"""\btitle=["']([\w.-]+\.py)["']""")


def python_blocks_titled(page: pathlib.Path) -> list[tuple[str | None, str]]:
    """The ```python blocks of a page, in order: (the script's name if the block is titled as
    one, else None; the code)."""
    out = []
    for attributes, code in FENCE.findall(page.read_text()):
        m = SCRIPT_TITLE.search(attributes)
        out.append((m.group(1) if m else None, code))
    return out


def python_blocks(page: pathlib.Path) -> list[str]:
    """The ```python blocks of a page, in order."""
    return [code for _, code in python_blocks_titled(page)]


PAGES = sorted(p for p in DOCS.rglob("*.md") if python_blocks(p))


def test_the_site_has_examples_on_the_pages_that_need_them():
    names = {p.relative_to(DOCS).as_posix() for p in PAGES}
    for page in [
        "tutorial.md",
        "kinematics.md",
        "workspace.md",
        "dynamics.md",
        "control.md",
        "identification.md",
        "logs.md",
        "design.md",
        "files.md",
        "errors.md",
    ]:
        assert page in names, page


def test_the_block_finder_finds_fenced_blocks_only():
    import tempfile

    text = "a\n```python\nx = 1\n```\n```sh\nls\n```\n```python\ny = x + 1\n```\n"
    with tempfile.TemporaryDirectory() as d:
        page = pathlib.Path(d) / "p.md"
        page.write_text(text)
        assert python_blocks(page) == ["x = 1\n", "y = x + 1\n"]


def test_the_block_finder_reads_script_titles():
    import tempfile

    text = '```python title="run_me.py"\nprint(1)\n```\n```python\nx = 1\n```\n'
    with tempfile.TemporaryDirectory() as d:
        page = pathlib.Path(d) / "p.md"
        page.write_text(text)
        assert python_blocks_titled(page) == [("run_me.py", "print(1)\n"), (None, "x = 1\n")]


def test_the_findings_page_prints_every_number_the_scenario_test_asserts():
    """tests/scenarios.rs asserts each number of docs/findings.md to the digits printed; every
    literal it asserts that way (``printed(what, value, NUMBER, unit)``) is on the page as written
    there, so that the page and the test cannot drift apart."""
    rust = (ROOT / "tests" / "scenarios.rs").read_text()
    literals = re.findall(
        r"printed\(\s*(?:\"[^\"]*\"|&format!\([^)]*\)),\s*[^;]*?,\s*([0-9][0-9.e+-]*),\s*[0-9.e+-]+,?\s*\)",
        rust,
    )
    assert len(literals) >= 15, literals
    page = (DOCS / "findings.md").read_text()

    def on_page(n: str) -> bool:  # 559.0 in Rust is printed 559
        shown = n[:-2] if n.endswith(".0") else n
        return re.search(rf"(?<![\d.]){re.escape(shown)}(?![\d])", page) is not None

    missing = [n for n in literals if not on_page(n)]
    assert not missing, (
        f"docs/findings.md does not print {missing}, which tests/scenarios.rs asserts"
    )


def test_the_docs_name_no_file_of_the_repository_in_their_examples():
    """The examples run in any folder: no block reads the checkout's examples/ or foxglove/."""
    for page in PAGES:
        for i, code in enumerate(python_blocks(page), start=1):
            assert not re.search(r"""["'](examples|foxglove)/""", code), f"{page.name}, block {i}"


@pytest.mark.parametrize("page", PAGES, ids=[p.relative_to(DOCS).as_posix() for p in PAGES])
def test_page_examples_run(page: pathlib.Path, tmp_path: pathlib.Path, monkeypatch):
    assert not any(tmp_path.iterdir())  # a fresh, empty folder
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    namespace: dict = {"__name__": "__docs__"}
    name = page.relative_to(DOCS).as_posix()
    for i, (script, code) in enumerate(python_blocks_titled(page), start=1):
        where = f"docs/{name}, python block {i}"
        if script is not None:
            run_as_script(where, script, code, tmp_path)
            continue
        try:
            exec(compile(code, where, "exec"), namespace)
        except Exception:
            pytest.fail(f"{where} failed:\n{traceback.format_exc()}\n--- the block ---\n{code}")
    assert os.getcwd() == str(tmp_path), f"docs/{name} changed the working folder"


def run_as_script(where: str, name: str, code: str, folder: pathlib.Path) -> None:
    """Save a block as ``name`` in ``folder`` and run it there as ``python name`` does."""
    path = folder / name
    assert not path.exists(), f"{where}: {name} would overwrite a file of the page"
    path.write_text(code)
    p = subprocess.run(
        [sys.executable, name], cwd=folder, capture_output=True, text=True, timeout=600
    )
    if p.returncode != 0:
        pytest.fail(
            f"{where} ({name}, run as a script) exited {p.returncode}:\n"
            f"--- stderr ---\n{p.stderr[-4000:]}\n--- the script ---\n{code}"
        )
