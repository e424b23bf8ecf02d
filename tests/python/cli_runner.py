"""The ``rpr3`` command run as a user runs it, for the tests that drive it."""

from __future__ import annotations

import subprocess
import sys


def rpr3_cli(
    *args, timeout: float | None = None, check: bool = False, cwd=None
) -> subprocess.CompletedProcess[str]:
    """``python -m rpr3 ARGS…`` (each argument through ``str``) in ``cwd``, its output
    captured as text; with ``check`` a non-zero exit raises ``CalledProcessError``, else the
    caller checks the exit code."""
    return subprocess.run(
        [sys.executable, "-m", "rpr3", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        check=check,
        cwd=cwd,
    )
