"""Python batch throughput: direct and inverse kinematics (the target: >= 1 million poses/s)
and forward dynamics (issue 11: one call <= 0.5 µs, the batch >= 10 M states/s on 2 cores).

Run with the project's venv after `make develop`:

    .venv/bin/python benches/python_batch.py [-n 1000000] [--repeats 7]
        [--fd-sizes 1000 10000 100000] [--only kinematics|dynamics]

Kinematics: the median over repeats of poses per second for a batch of N poses, from the home
pose (guess=None) and from a warm start (guess = the true pose + 1e-3), and the same for the
inverse kinematics. Dynamics: ``robot.forward_dynamics(x, v, f)`` on one state of three
contiguous float64 (3,) arrays, best of 5 × 300 000 calls (timeit), and on (N, 3) arrays for
each N of ``--fd-sizes`` (median and fastest over repeats, at least 0.2 s of calls per N; on a
shared machine the fastest is the steadier figure). Wall-clock time of the whole call,
conversions included.
"""

from __future__ import annotations

import argparse
import functools
import os
import platform
import statistics
import timeit

import numpy as np
import rpr3
from _timing import wall_times


def poses(robot: rpr3.Robot, n: int, seed: int = 0) -> np.ndarray:
    """n poses around the reference design's home pose, inside its strokes."""
    rng = np.random.default_rng(seed)
    return np.column_stack(
        [50 + rng.uniform(-12, 12, n), 28.87 + rng.uniform(-10, 10, n), rng.uniform(-0.6, 0.6, n)]
    )


def kinematics(robot: rpr3.Robot, n: int, repeats: int) -> None:
    x = poses(robot, n)
    q = robot.inverse_kinematics(x)
    warm = x + 1e-3
    assert np.allclose(robot.forward_kinematics(q), x, atol=1e-9)
    print(f"kinematics, N = {n}, median of {repeats}")
    for name, fn in [
        ("forward_kinematics, guess=None (home)", lambda: robot.forward_kinematics(q)),
        ("forward_kinematics, warm start (+1e-3)", lambda: robot.forward_kinematics(q, guess=warm)),
        ("inverse_kinematics", lambda: robot.inverse_kinematics(x)),
    ]:
        t = statistics.median(wall_times(fn, repeats))
        print(f"  {name:42s} {t * 1e3:9.1f} ms  {n / t / 1e6:7.2f} M poses/s")


def dynamics(robot: rpr3.Robot, sizes: list[int], repeats: int) -> None:
    rng = np.random.default_rng(1)
    fd = robot.forward_dynamics
    x = np.ascontiguousarray(robot.home_pose + [3.0, -2.0, 0.1])
    v = np.array([0.5, 0.3, -0.05])
    f = np.array([10.0, -20.0, 5.0])
    assert np.all(np.isfinite(fd(x, v, f)))
    calls = 300_000
    best = min(timeit.repeat("fd(x, v, f)", globals=locals(), number=calls, repeat=5))
    print(
        f"forward_dynamics, one state of float64 (3,) arrays: {best / calls * 1e6:.3f} µs "
        f"(best of 5 × {calls})"
    )
    for n in sizes:
        xs = poses(robot, n, seed=n)
        vs = rng.uniform(-1.0, 1.0, (n, 3))
        fs = rng.uniform(-100.0, 100.0, (n, 3))
        out = fd(xs, vs, fs)
        assert out.shape == (n, 3) and np.all(np.isfinite(out))
        # The batch agrees with the single calls (a sample of rows).
        for k in range(0, n, max(1, n // 7)):
            assert np.array_equal(out[k], fd(xs[k], vs[k], fs[k]))
        reps = max(repeats, int(0.2 / max(n * 1e-7, 1e-6)))
        batch = functools.partial(fd, xs, vs, fs)
        times = wall_times(batch, reps, warmups=3)
        t, best = statistics.median(times), min(times)
        print(
            f"  batch N = {n:7d}: {t * 1e3:9.3f} ms  {n / t / 1e6:7.2f} M states/s median, "
            f"{n / best / 1e6:7.2f} best (of {reps})"
        )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("-n", type=int, default=1_000_000)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--fd-sizes", type=int, nargs="*", default=[1000, 10_000, 100_000])
    ap.add_argument("--only", choices=["kinematics", "dynamics"])
    args = ap.parse_args()
    robot = rpr3.Robot.reference()
    print(
        f"rpr3 {rpr3.__version__}, Python {platform.python_version()}, numpy {np.__version__}, "
        f"{os.cpu_count()} logical CPUs"
    )
    if args.only != "dynamics":
        kinematics(robot, args.n, args.repeats)
    if args.only != "kinematics":
        dynamics(robot, args.fd_sizes, args.repeats)


if __name__ == "__main__":
    main()
