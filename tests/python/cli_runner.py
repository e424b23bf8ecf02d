"""The ``rpr3`` command run as a user runs it, for the tests that drive it."""

from __future__ import annotations

import subprocess
import sys


def rpr3_cli(*args, timeout: float | None = None) -> subprocess.CompletedProcess[str]:
    """``python -m rpr3 ARGS…`` (each argument through ``str``), its output captured as text;
    the caller checks the exit code."""
    return subprocess.run(
        [sys.executable, "-m", "rpr3", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
