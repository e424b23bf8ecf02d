"""The benchmarks' one timing loop: wall times of repeated calls, after warm-ups.

Imported by the scripts of this folder (run as ``.venv/bin/python benches/<script>.py``, so
this folder is on ``sys.path``).
"""

from __future__ import annotations

import time


def wall_times(fn, repeats: int, warmups: int = 0) -> list[float]:
    """Wall time (s) of each of ``repeats`` calls of ``fn()``, after ``warmups`` untimed ones."""
    for _ in range(warmups):
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return times
