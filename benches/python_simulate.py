"""Whole runs from Python: ``rpr3.simulate`` for 20 s at 1 kHz (RK4, every signal recorded).

Run with the project's venv after ``make develop``:

    .venv/bin/python benches/python_simulate.py [--repeats 7]

Rows: free motion (a constant zero force: no Python call per step), the built-in controllers
as ``force`` (the whole loop in Rust), and the same joint-space controller wrapped in a Python
``lambda`` (one Python call per force evaluation) for comparison. Each figure is the median
wall time of one call over the repeats, after one warm-up call.
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np
import rpr3
from _timing import wall_times


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    robot = rpr3.Robot.reference()
    home = robot.home_pose
    x0 = home + np.array([1.0, 1.0, 0.0])
    ref = rpr3.Reference.constant(home)
    joint = rpr3.JointComputedTorque(robot, ref, kp=100.0, kv=20.0)
    operational = rpr3.OperationalComputedTorque(robot, ref, kp=100.0, kv=20.0)
    big = 1e6

    rows = [
        (
            "free motion (constant zero force)",
            lambda: rpr3.simulate(robot, home, [0.5, 0.0, 0.02], None, duration=20.0, dt=1e-3),
        ),
        (
            "JointComputedTorque (built-in: the loop in Rust)",
            lambda: rpr3.simulate(robot, x0, [0, 0, 0], joint, duration=20.0, dt=1e-3),
        ),
        (
            "OperationalComputedTorque (built-in)",
            lambda: rpr3.simulate(robot, x0, [0, 0, 0], operational, duration=20.0, dt=1e-3),
        ),
        (
            "LimitedOperational, limits never reached (built-in, no QP)",
            lambda: rpr3.simulate(
                robot,
                x0,
                [0, 0, 0],
                rpr3.LimitedOperational(robot, ref, big, kp=100.0, kv=20.0),
                duration=20.0,
                dt=1e-3,
            ),
        ),
        (
            "JointComputedTorque through a Python lambda",
            lambda: rpr3.simulate(
                robot, x0, [0, 0, 0], lambda t, x, v: joint(t, x, v), duration=20.0, dt=1e-3
            ),
        ),
    ]
    print(f"rpr3 {rpr3.__version__}, 20 s at 1 kHz (20 001 samples), median of {args.repeats}")
    for name, fn in rows:
        t = statistics.median(wall_times(fn, args.repeats, warmups=1))
        print(f"{t * 1e3:9.2f} ms  {name}")


if __name__ == "__main__":
    main()
