"""Forward dynamics of the 3-RPR: rpr3 against independent Pinocchio and MuJoCo models.

Run with the project's venv after `make develop` (pin and mujoco are in requirements-dev.txt):

    .venv/bin/python benches/compare_peers.py [-n 1000] [--repeats 9] [--design reference|random]

One process, one mechanism, the same N random valid states (poses inside the strokes with
conditioning > 0.05, random base-frame velocities and leg forces) for every solver. Each row is
the median over repeats (after a warm-up) of one pass over the N states, divided by N:

- Pinocchio: pin.constraintDynamics on a prepared tree state (three loop-closure point
  constraints, proximal solver) — the headline; the rpr3-state → tree-state conversion (rpr3
  kinematics calls) and the whole peers.PinocchioRPR.forward_dynamics are separate rows;
- MuJoCo: mj_forward (soft equality constraints, Newton solver), its time = (set qpos, qvel,
  qfrc_applied + mj_forward) − (the same sets alone); also mj_forward in a hot loop on one
  state, and the conversion;
- rpr3: robot.forward_dynamics(pose, velocity, force) called once per state on prepared (3,)
  arrays (as the peers' loops have their prepared states; on row views ``X[i]`` as a separate
  row), and once on the (N, 3) arrays (the batch path, which may use every core).

All of them are Python calls (pybind11 / boost.python / pyo3), so the per-call figures include
each binding's call overhead; the Python loop's own cost is shown as a row.

Then whole runs, 20 s at 1 kHz from the same state: ``rpr3.simulate`` (RK4, every signal
recorded, the whole loop in Rust) against MuJoCo's native rollout (``mujoco.rollout``, the C
loop) of the same 20 000 RK4 steps of the same mechanism, its full state recorded at every step.

``--json FILE`` also writes the medians (s) and the ratios, for ``benches/collect.py``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "python"))

import mujoco  # noqa: E402
import peers  # noqa: E402
import pinocchio as pin  # noqa: E402
import rpr3  # noqa: E402
from _timing import wall_times  # noqa: E402


def per_call(fn, n: int, repeats: int, warmups: int = 1) -> tuple[float, float]:
    """(median, fastest) over repeats of fn() (one pass over n states), per state, in seconds.

    On a shared machine the fastest pass is the steadier figure; the table shows both.
    """
    times = wall_times(fn, repeats, warmups)
    return statistics.median(times) / n, min(times) / n


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("-n", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--design", choices=["reference", "random"], default="reference")
    ap.add_argument("--run-repeats", type=int, default=7, help="repeats of the 20 s runs")
    ap.add_argument("--json", help="write the medians and ratios to this file")
    args = ap.parse_args()
    n, reps = args.n, args.repeats

    robot = rpr3.Robot.reference() if args.design == "reference" else peers.random_design()
    X, V, F = peers.random_states(robot, n, seed=0)
    P = peers.PinocchioRPR(robot)
    M = peers.MujocoRPR(robot)
    has_rpr3 = hasattr(rpr3.Robot, "forward_dynamics")

    print(
        f"CPU: {cpu_model()}, {os.cpu_count()} logical CPUs; {platform.system()} {platform.machine()}"
    )
    print(
        f"Python {platform.python_version()}, numpy {np.__version__}, rpr3 {rpr3.__version__}, "
        f"pinocchio {pin.__version__}, mujoco {mujoco.__version__}"
    )
    print(
        f"design: {args.design}; N = {n} states; median of {reps} passes after a warm-up; "
        f"per-state times"
    )

    # --- prepared peer states ----------------------------------------------------------------
    pin_states = [P.pin_state(x, v, f) for x, v, f in zip(X, V, F)]
    mj_states = [M.mj_state(x, v, f) for x, v, f in zip(X, V, F)]

    # --- accuracy on these states (sanity, not timed) -----------------------------------------
    a_pin = np.array([P.forward_dynamics(x, v, f) for x, v, f in zip(X, V, F)])
    a_mj = np.array([M.forward_dynamics(x, v, f) for x, v, f in zip(X, V, F)])
    e_mj = peers.scaled_rel_error(a_mj, a_pin, robot.platform_radius)
    print(
        f"MuJoCo vs Pinocchio, scaled relative error of (ẍ, ÿ, φ̈): median {np.median(e_mj):.1e}, "
        f"max {e_mj.max():.1e}"
    )
    has_batch = False
    if has_rpr3:
        a_r = np.array([robot.forward_dynamics(x, v, f) for x, v, f in zip(X, V, F)])
        e_r = peers.scaled_rel_error(a_r, a_pin, robot.platform_radius)
        print(f"rpr3 vs Pinocchio, scaled relative error: max {e_r.max():.1e} (single calls)")
        try:
            a_rb = np.asarray(robot.forward_dynamics(X, V, F))
            has_batch = a_rb.shape == X.shape
        except (TypeError, ValueError) as e:
            print(f"rpr3 batch forward_dynamics not available: {e}")
        if has_batch:
            e_rb = peers.scaled_rel_error(a_rb, a_pin, robot.platform_radius)
            print(f"rpr3 vs Pinocchio, scaled relative error: max {e_rb.max():.1e} (batch)")

    rows: list[tuple[str, float, float, str]] = []  # (name, median, best per state, kind)

    def timed(name: str, fn, kind: str) -> float:
        """Time fn (one pass over the n states), add its row; the median per state."""
        median, best = per_call(fn, n, reps)
        rows.append((name, median, best, kind))
        return median

    # --- Python loop overhead -----------------------------------------------------------------
    def empty_loop():
        for i in range(n):
            X[i], V[i], F[i]

    timed("Python loop + 3 row views (overhead)", empty_loop, "ref")

    # --- Pinocchio ----------------------------------------------------------------------------
    model, data = P.model, P.data
    cms, cds, prox = P.constraint_models, P.constraint_datas, P.prox
    cdyn = pin.constraintDynamics

    def pin_solve():
        for q, v, t in pin_states:
            cdyn(model, data, q, v, t, cms, cds, prox)

    def pin_convert():
        for x, v, f in zip(X, V, F):
            P.pin_state(x, v, f)

    def pin_full():
        for x, v, f in zip(X, V, F):
            P.forward_dynamics(x, v, f)

    timed("Pinocchio constraintDynamics", pin_solve, "peer")
    timed("Pinocchio state conversion (rpr3 kinematics)", pin_convert, "conv")
    timed("Pinocchio end to end (convert + solve + map)", pin_full, "conv")

    # --- MuJoCo -------------------------------------------------------------------------------
    mm, md = M.model, M.data
    fwd = mujoco.mj_forward

    def mj_set_only():
        for qpos, qvel, qfrc in mj_states:
            md.qpos[:] = qpos
            md.qvel[:] = qvel
            md.qfrc_applied[:] = qfrc

    def mj_set_and_forward():
        for qpos, qvel, qfrc in mj_states:
            md.qpos[:] = qpos
            md.qvel[:] = qvel
            md.qfrc_applied[:] = qfrc
            fwd(mm, md)

    M.set_state(*mj_states[0])

    def mj_hot():
        for _ in range(n):
            fwd(mm, md)

    def mj_convert():
        for x, v, f in zip(X, V, F):
            M.mj_state(x, v, f)

    t_set, best_set = per_call(mj_set_only, n, reps)
    t_both, best_both = per_call(mj_set_and_forward, n, reps)
    rows.append(
        ("MuJoCo mj_forward (set+forward − set)", t_both - t_set, best_both - best_set, "peer")
    )
    timed("MuJoCo mj_forward, hot loop on one state", mj_hot, "peer")
    rows.append(("MuJoCo setting qpos/qvel/qfrc_applied", t_set, best_set, "conv"))
    timed("MuJoCo state conversion (rpr3 kinematics)", mj_convert, "conv")

    # --- rpr3 ---------------------------------------------------------------------------------
    t_single = t_batch = None
    if has_rpr3:
        fd = robot.forward_dynamics

        # Prepared states, as the peers' loops have theirs (a list of (3,) float64 arrays);
        # the same calls on row views of the (N, 3) arrays are a separate row.
        r_states = [(X[i].copy(), V[i].copy(), F[i].copy()) for i in range(n)]

        def r_single():
            for x, v, f in r_states:
                fd(x, v, f)

        def r_rows():
            for i in range(n):
                fd(X[i], V[i], F[i])

        def r_batch():
            fd(X, V, F)

        t_single = timed("rpr3 forward_dynamics, single call", r_single, "rpr3")
        timed("rpr3 forward_dynamics, single call on row views X[i]", r_rows, "rpr3")
        if has_batch:
            t_batch = timed(f"rpr3 forward_dynamics, batch (N={n}) per state", r_batch, "rpr3")
            # A batch large enough for every core (the throughput row of BENCHMARKS.md): the
            # same states tiled to 10⁵ rows.
            big = 100_000
            Xb, Vb, Fb = (np.ascontiguousarray(np.resize(a, (big, 3))) for a in (X, V, F))
            tb, bb = per_call(lambda: fd(Xb, Vb, Fb), big, reps)
            rows.append((f"rpr3 forward_dynamics, batch (N={big}) per state", tb, bb, "rpr3"))
    else:
        print("rpr3 dynamics not available yet")

    # --- whole runs: 20 s at 1 kHz, RK4 ----------------------------------------------------------
    t_sim = t_roll = None
    if has_rpr3:
        from mujoco import rollout

        x0, v0 = robot.home_pose, np.array([0.5, 0.0, 0.02])
        steps = 20_000

        def r_sim():
            rpr3.simulate(robot, x0, v0, None, duration=steps * 1e-3, dt=1e-3)

        R = peers.MujocoRPR(robot)
        R.model.opt.integrator = int(mujoco.mjtIntegrator.mjINT_RK4)
        R.model.opt.timestep = 1e-3
        R.set_state(*R.mj_state(x0, v0))
        spec = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
        s0 = np.empty(mujoco.mj_stateSize(R.model, spec))
        mujoco.mj_getState(R.model, R.data, s0, spec)
        out = np.empty((1, steps, s0.size))

        def mj_rollout():
            rollout.rollout(R.model, R.data, s0[None, :], nstep=steps, state=out)

        t_sim = statistics.median(wall_times(r_sim, args.run_repeats, warmups=1))
        t_roll = statistics.median(wall_times(mj_rollout, args.run_repeats, warmups=1))
        # The same motion in both (MuJoCo's constraints are soft): the final poses compared.
        tr = rpr3.simulate(robot, x0, v0, None, duration=steps * 1e-3, dt=1e-3)
        mj_pose = out[0, -1, 1 + 6 : 1 + 9]
        print(
            f"20 s runs, final pose rpr3 {np.round(tr.pose[-1], 4)} / MuJoCo {np.round(mj_pose, 4)}"
        )

    # --- table --------------------------------------------------------------------------------
    head = f"{'per state (µs)':48s} {'median':>8s} {'best':>8s}"
    if t_single is not None:
        head += f" {'/ rpr3 single':>14s}"
    if t_batch is not None:
        head += f" {'/ rpr3 batch':>13s}"
    print()
    print(head)
    for name, t, best, kind in rows:
        line = f"{name:48s} {t * 1e6:8.3f} {best * 1e6:8.3f}"
        if t_single is not None and kind in ("peer", "conv"):
            line += f" {t / t_single:13.1f}×"
        if t_batch is not None and kind in ("peer", "conv"):
            line += f" {t / t_batch:12.1f}×"
        print(line)
    if t_batch is not None:
        print(
            f"(rpr3's batch may run on all {os.cpu_count()} logical CPUs; the peers' calls are single-threaded.)"
        )
    print(
        "\nRatios are peer median / rpr3 median (> 1: rpr3 is faster). The peer solver rows are "
        "the headline; conversion rows are the extra cost of driving a peer from rpr3's state."
    )
    medians = {name: t for name, t, _, _ in rows}
    if t_sim is not None and t_roll is not None:
        print(
            f"\n20 s at 1 kHz (20 000 RK4 steps), median of {args.run_repeats}: "
            f"rpr3.simulate {t_sim * 1e3:.2f} ms, MuJoCo rollout {t_roll * 1e3:.2f} ms: "
            f"{t_roll / t_sim:.1f}×"
        )
        medians["rpr3.simulate 20 s"] = t_sim
        medians["MuJoCo rollout 20 000 RK4 steps"] = t_roll
    if args.json:
        Path(args.json).write_text(
            json.dumps(
                {
                    "cpu": cpu_model(),
                    "cpus": os.cpu_count(),
                    "n": n,
                    "repeats": reps,
                    "versions": {
                        "python": platform.python_version(),
                        "rpr3": rpr3.__version__,
                        "pinocchio": pin.__version__,
                        "mujoco": mujoco.__version__,
                    },
                    "medians_s": medians,
                },
                indent=1,
            )
        )


if __name__ == "__main__":
    main()
