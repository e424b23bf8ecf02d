"""The main job: the ``rpr3`` command (also ``python -m rpr3``).

Subcommands (each takes ``--robot FILE``, a robot file; default the reference design):

- ``rpr3 demo [--out DIR]``: every scenario of the report → one PNG (and one MCAP log) per
  run in DIR, plus ``summary.md`` with the table of findings. On another design the scenarios
  whose reference leaves the design's strokes are skipped, and the summary says why.
- ``rpr3 run SCENARIO [--law …] [--gain …] … [--out DIR]``: one scenario, its summary, its
  picture (and log); ``rpr3 run FILE.toml [--out DIR]``: a run file (its outputs under DIR,
  default the current folder).
- ``--animate [gif|mp4]`` (``run``, ``demo``): also each run's animation of the mechanism, next
  to its picture (``rpr3.plot.animate``); the pictures are ``rpr3.plot.run``'s.
- ``rpr3 run SCENARIO --live [--port PORT] [--speed S]``: the run served to Foxglove as it
  plays (``rpr3._cli_log``).
- ``rpr3 log repair FILE``, ``rpr3 log info FILE``: a log cut short made whole; what a log holds.
- ``rpr3 list``: the scenarios.
- ``rpr3 kinematics``: the design's kinematics at the report's test poses, the singularity
  loci, the dynamics and the scenario table, printed; each step runs even when one before it
  failed (a failed step is named, exit status 1).
- ``rpr3 ik X Y PHI``: leg lengths, joint angles, det J_A; ``rpr3 fk Q1 Q2 Q3 [--all]``: the
  direct kinematics (Newton from the home pose, or every assembly mode); angles in rad in and
  out, or degrees with ``--degrees``.
- ``ik``, ``fk`` and ``kinematics`` on a robot file with RRR or PRR legs (``--robot FILE``)
  read it as an ``rpr3.Mechanism`` and print that member's results: the actuated coordinates
  with their units (length, or rad for an RRR leg's angle), the working modes, the type-1 and
  type-2 measures, and each assembly mode's working modes and branch (the sign of det A).
- ``rpr3 check FILE``: a robot file or a run file validated without running it (a run file's
  reference against the strokes, its outputs against ``--out``).
- ``rpr3 --version``; every argument's unit in ``--help``. An option that does not apply to the
  scenario is an error (``rpr3.run_scenario`` refuses it); a scenario without ``--out`` writes
  no files.

Other modules add subcommands: each is named in ``COMMAND_MODULES`` and defines
``add_commands(subparsers, common)`` (see ``rpr3._cli``).
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import pathlib
import sys
import time
from typing import Any, cast

import numpy as np

import rpr3
from rpr3 import _cli_log, _rpr3
from rpr3._cli import common_options, load_design, load_robot, robot_label
from rpr3._runfile import NO_SETTLING_NOTE, fmt_figure, summary_lines

# Modules that add subcommands: each defines ``add_commands(subparsers, common)``.
COMMAND_MODULES: list[str] = ["rpr3._cli_design"]


def report_poses(robot: rpr3.Robot | rpr3.Mechanism) -> list[tuple[str, np.ndarray]]:
    """The poses of the report's tests on ``robot`` (relative to its home pose where the report's
    are): a list of (label, pose (3,) [length, length, rad]), sampled from the core's report
    references (``rpr3.Reference.report``). Raises nothing of its own.
    """
    x0, y0, _ = robot.home_pose

    def at(name: str, t: float, centre: tuple[float, float] | None = None) -> np.ndarray:
        return rpr3.Reference.report(name, robot, at=centre).sample(t)[0]

    out: list[tuple[str, np.ndarray]] = [("home x0", robot.home_pose)]
    out.append(("CLIK/control test 1 x_d", at("test1", 0.0)))
    for t in (3.0, 6.0, 12.0):
        out.append((f"CLIK test 2 x_d(t={t:g})", at("clik-test2", t)))
    for centre, tag in (((x0, y0), "(x0, y0)"), ((x0 + 20, y0 + 20), "(x0+20, y0+20)")):
        for t in (2.0, 6.0):
            out.append((f"CLIK test 3 {tag} t={t:g}", at("clik-test3", t, centre)))
    for t in (2.5, 5.0):
        out.append((f"control test 2 x_d(t={t:g})", at("control-test2", t)))
    return out


# The core's scenario table (``rpr3._rpr3.scenario_table``), by name.
_SCENARIOS = {s["name"]: s for s in _rpr3.scenario_table()}


# The failures a step of ``rpr3 kinematics`` reports and goes on from.
_STEP_ERRORS: tuple[type[Exception], ...] = (ValueError, ArithmeticError, rpr3.Error)


class _Steps:
    """The steps of ``rpr3 kinematics``: each runs, a failure is printed with the step's name
    and the next step runs; ``failed`` lists the steps that failed."""

    def __init__(self) -> None:
        self.failed: list[str] = []
        self.total = 0

    def run(self, name: str, step: Any, *args: Any) -> None:
        """Run ``step(*args)``; an error of ``_STEP_ERRORS`` is printed as
        ``step "NAME" FAILED: …`` and counted. Raises nothing of its own."""
        self.total += 1
        try:
            step(*args)
        except _STEP_ERRORS as err:
            self.fail(name, err)

    def fail(self, name: str, err: BaseException) -> None:
        """Count the step ``name`` failed with ``err`` (printed). Raises nothing."""
        print(f'  step "{name}" FAILED: {type(err).__name__}: {err}')
        if name not in self.failed:
            self.failed.append(name)


def kinematics_report(robot: rpr3.Robot | None = None, label: str = "the reference design") -> int:
    """Print ``robot``'s kinematics, dynamics and scenario table (default: the reference design),
    naming it ``label`` (``rpr3 kinematics``). Each step (the test poses, the joint angles, the
    singularity loci, the assembly modes, the dynamics, the scenarios) runs even when one before
    it failed; a failed step is printed with its name. Returns the exit status: 0 when every step
    ran, 1 when one failed (the failed steps are named on stderr). A run that stops (a leg leaving
    its stroke under gravity) is a result, printed, not a failure. Raises nothing of its own.
    """
    robot = rpr3.Robot.reference() if robot is None else robot
    np.set_printoptions(precision=4, suppress=True)
    steps = _Steps()
    print(f"rpr3 {rpr3.__version__} — {label.replace('the ', '', 1)}")
    print(f"  base anchors      {robot.base.tolist()}")
    print(f"  platform anchors  {np.round(robot.platform, 4).tolist()}")
    strokes = (
        robot.stroke[0].tolist()
        if (robot.stroke == robot.stroke[0]).all()
        else robot.stroke.tolist()
    )
    print(f"  strokes           {strokes}   mobility (Grübler) {robot.mobility}")
    print()
    steps.run("test poses", _pose_table, robot, steps)
    print()
    steps.run("joint angles at home", _joint_angles, robot)
    print()
    steps.run("singularity loci", _singularity_loci, robot)
    print()
    steps.run("assembly modes at home", _home_modes, robot)
    print()
    dynamics(robot, steps)
    print()
    scenarios(robot, steps)
    if steps.failed:
        print(
            f"rpr3 kinematics: {len(steps.failed)} of {steps.total} steps failed: "
            f"{', '.join(steps.failed)}",
            file=sys.stderr,
        )
        return 1
    return 0


def _pose_table(robot: rpr3.Robot, steps: _Steps) -> None:
    """The report's test poses: IK, strokes, det J_A, conditioning, DK, modes (a row that fails
    is printed and counted as the step's failure)."""
    header = (
        f"{'pose':34s} {'x':>8s} {'y':>8s} {'phi':>8s} | {'q1':>8s} {'q2':>8s} {'q3':>8s} {'in':>3s} | "
        f"{'det J_A':>10s} {'cond':>7s} | {'DK it':>5s} {'DK err':>8s} {'modes':>5s}"
    )
    print("The report's test poses (x, y, q in length units, phi in rad):")
    print(header)
    print("-" * len(header))
    for name, x in report_poses(robot):
        try:
            q = robot.inverse_kinematics(x)
            inside = "yes" if robot.within_strokes(q) else "NO"
            det = robot.singularity_det(x)
            cond = robot.conditioning(x)
            try:
                sol, it, _res = robot.forward_kinematics(q, return_info=True)
                err = float(np.abs(sol - x).max())
                # Newton finds the mode nearest its start: past a singularity that is the mirror.
                dk = f"{it:5d} {err:8.1e}" if err < 1e-6 else f"{it:5d} {'mirror':>8s}"
            except rpr3.Error as e:
                dk = f"{type(e).__name__:>14s}"
            modes = robot.assembly_modes(q)
        except _STEP_ERRORS as err:
            print(f"{name:34s} {x[0]:8.3f} {x[1]:8.3f} {x[2]:8.4f} | ", end="")
            steps.fail("test poses", err)
            continue
        print(
            f"{name:34s} {x[0]:8.3f} {x[1]:8.3f} {x[2]:8.4f} | {q[0]:8.4f} {q[1]:8.4f} {q[2]:8.4f} {inside:>3s} | "
            f"{det:10.3e} {cond:7.4f} | {dk} {len(modes):5d}"
        )


def _joint_angles(robot: rpr3.Robot) -> None:
    a = robot.joint_angles(robot.home_pose)
    print("Joint angles at home (deg):")
    print(f"  alpha (base joints, absolute)   {np.degrees(a['alpha'])}")
    print(f"  gamma (platform joints, α − φ)  {np.degrees(a['gamma'])}")
    print(f"  theta (the report's DH angles)  {np.degrees(a['theta_dh'])}")


def _singularity_loci(robot: rpr3.Robot) -> None:
    print(
        "Singularity loci det J_A = 0 (report figures 2.1–2.2; phi in rad, lengths in length units):"
    )
    for phi in (0.0, -math.pi / 6, -math.pi / 3, 2 * math.pi / 3):
        c = robot.singularity_curve(phi)
        if c["kind"] == "circle":
            pts, _ = robot.singularity_locus(phi)
            worst = float(np.abs(np.hypot(*(pts - c["center"]).T) - c["radius"]).max())
            print(
                f"  phi = {phi:+.4f}: circle centre {np.round(c['center'], 4)}, radius {c['radius']:.4f}; "
                f"grid finder: {len(pts)} points, max distance from the circle {worst:.1e}"
            )
        else:
            print(f"  phi = {phi:+.4f}: {c['kind']}")


def _home_modes(robot: rpr3.Robot) -> None:
    q = robot.inverse_kinematics(robot.home_pose)
    print("Assembly modes of the home leg lengths (x, y, phi; sign of det J_A):")
    for m in robot.assembly_modes(q):
        print(f"  {np.round(m, 6)}  {'+' if robot.singularity_det(m) > 0 else '-'}")


def scenarios(robot: rpr3.Robot, steps: _Steps | None = None) -> None:
    """Print the report's scenarios on ``robot`` and their summaries; a run that raises is
    printed and counted in ``steps`` (step "scenario NAME"), the others still run. Without
    ``steps`` the error is raised (ValueError for bad arguments, an rpr3.Error subclass for a
    numerical failure).
    """
    print("The report's scenarios (errors ‖(x̃, ỹ, ℓφ̃)‖ in length units):")
    print(
        f"  {'scenario':34s} {'variant':25s} {'final':>9s} {'peak':>9s} {'settle':>7s} {'min|det|':>9s} "
        f"{'peak F':>8s}  outcome"
    )
    x0, y0, _ = robot.home_pose
    runs: list[tuple[str, str, dict]] = []
    for law in ("inverse", "transpose", "damped"):
        runs.append(("clik-test1", law, {"law": law}))
    for law in ("inverse", "transpose", "damped"):
        for gain in (1.0, 20.0):
            runs.append(("clik-test2", f"{law}, K={gain:g}", {"law": law, "gain": gain}))
    for law in ("inverse", "transpose", "damped"):
        runs.append(("clik-test3", f"{law}, (x0, y0)", {"law": law}))
        runs.append(
            ("clik-test3", f"{law}, (x0+20, y0+20)", {"law": law, "at": (x0 + 20, y0 + 20)})
        )
    for name in rpr3.scenarios():
        spec = _SCENARIOS[name]
        if spec["kind"] != "clik":
            runs.append((name, f"Kp={spec['kp']:g}, Kv={spec['kv']:g}", {}))
    for name, variant, kw in runs:
        try:
            r = rpr3.run_scenario(name, robot, **kw)
        except _STEP_ERRORS as err:
            if steps is None:
                raise
            print(f"  {name:34s} {variant:25s} ", end="")
            steps.total += 1
            steps.fail(f"scenario {name} ({variant})", err)
            continue
        s = r.summary
        settle = "-" if s["settling_time"] is None else f"{s['settling_time']:.2f}"
        outcome = r.outcome if len(r.outcome) < 40 else r.outcome[:37] + "..."
        print(
            f"  {name:34s} {variant:25s} {s['final_error']:9.2e} {s['peak_error']:9.3g} {settle:>7s} "
            f"{s['min_abs_det']:9.2e} {s['peak_force']:8.1f}  {outcome}"
        )


def dynamics(robot: rpr3.Robot, steps: _Steps | None = None) -> None:
    """Print the dynamics of ``robot``: mass matrix, the three forms, free motion, a push; each a
    step of ``steps`` (a failure printed and counted, the next part still runs; without
    ``steps`` one is made and its failures only printed). A motion that leaves a stroke (a
    design under gravity falls) is printed as a result. Raises nothing of its own.
    """
    steps = _Steps() if steps is None else steps
    print("Dynamics (the design's parameters; forces in force units):")
    steps.run("mass matrix", _mass_matrix, robot)
    steps.run("forward dynamics", _forward_dynamics, robot)
    steps.run("free motion", _free_motion, robot)
    steps.run("constant push", _push, robot)


def _mass_matrix(robot: rpr3.Robot) -> None:
    print(
        f"  mass matrix at home  {np.round(np.diag(robot.mass_matrix(robot.home_pose)), 4)} (diagonal)"
    )


def _forward_dynamics(robot: rpr3.Robot) -> None:
    x = rpr3.Reference.report("test1").sample(0.0)[0]
    v = np.array([1.0, -0.5, 0.1])
    tau = np.array([10.0, -5.0, 3.0])
    acc = {form: robot.forward_dynamics(x, v, tau, form) for form in ("minimal", "kkt", "quasi")}
    spread = max(float(np.abs(acc[f] - acc["minimal"]).max()) for f in acc)
    print(
        f"  forward dynamics at x_d of test 1: {np.round(acc['minimal'], 6)}; "
        f"the three forms differ by {spread:.1e}"
    )


def _free_motion(robot: rpr3.Robot) -> None:
    """10 s of free motion from home (RK4, 1 ms) in the minimal and the KKT forms; a motion
    that leaves a stroke (gravity) is printed as the result."""
    try:
        t0 = time.perf_counter()
        free = rpr3.simulate(robot, robot.home_pose, [2.0, -1.0, 0.1], None, duration=10.0, dt=1e-3)
        wall = time.perf_counter() - t0
    except rpr3.SimulationError as err:
        print(f"  10 s free motion from home: stops: {err}; no energy drift to measure")
        return
    e = free.kinetic_energy
    print(
        f"  10 s free motion, RK4 at 1 ms: energy drift {np.abs(e - e[0]).max() / e[0]:.1e} (relative), "
        f"{wall * 1e3:.1f} ms wall time"
    )
    kkt = rpr3.simulate(
        robot, robot.home_pose, [2.0, -1.0, 0.1], None, duration=10.0, dt=1e-3, form="kkt"
    )
    print(
        f"  same in the report's KKT form (Baumgarte + projection): loop-closure residual "
        f"<= {kkt.closure_residual.max():.1e}, pose differs from minimal by {np.abs(kkt.pose - free.pose).max():.1e}"
    )


def _push(robot: rpr3.Robot) -> None:
    try:
        rpr3.simulate(robot, robot.home_pose, [0, 0, 0], [50.0, -20.0, -20.0], duration=10.0)
        print("  constant push (50, -20, -20): stays inside the strokes for 10 s")
    except rpr3.SimulationError as err:
        print(f"  constant push (50, -20, -20): {err}")


# --- the command line ----------------------------------------------------------------------


def demo_runs(robot: rpr3.Robot) -> list[tuple[str, str, dict]]:
    """Every run of the demo on ``robot``: a list of (scenario, variant label, overrides for
    ``rpr3.run_scenario``). Raises nothing of its own.
    """
    x0, y0, _ = robot.home_pose
    runs: list[tuple[str, str, dict]] = [
        ("clik-test1", law, {"law": law}) for law in ("inverse", "transpose", "damped")
    ]
    for gain in (1.0, 20.0):
        for law in ("inverse", "transpose", "damped"):
            runs.append(("clik-test2", f"{law}-K{gain:g}", {"law": law, "gain": gain}))
    for at, tag in ((None, "x0y0"), ((x0 + 20, y0 + 20), "x0+20y0+20")):
        for law in ("inverse", "transpose", "damped"):
            runs.append(("clik-test3", f"{law}-{tag}", {"law": law, "at": at}))
    for name in rpr3.scenarios():
        if _SCENARIOS[name]["kind"] != "clik":
            runs.append((name, "default", {}))
    return runs


class Progress:
    """A progress bar on stderr (tqdm's look without the dependency): ``Progress(total, label)``,
    then ``step(note)`` once per item.
    """

    def __init__(self, total: int, label: str) -> None:
        self.total, self.done, self.label = total, 0, label
        self.t0 = time.perf_counter()
        self._draw()

    def _draw(self, note: str = "") -> None:
        width = 30
        filled = int(width * self.done / max(self.total, 1))
        bar = "#" * filled + "." * (width - filled)
        el = time.perf_counter() - self.t0
        sys.stderr.write(
            f"\r{self.label} [{bar}] {self.done}/{self.total} {el:5.1f}s {note[:40]:40s}"
        )
        sys.stderr.flush()

    def step(self, note: str = "") -> None:
        """Count one item done and redraw, with ``note`` (at most 40 characters shown). Raises
        nothing.
        """
        self.done += 1
        self._draw(note)
        if self.done == self.total:
            sys.stderr.write("\n")


def _write_outputs(
    result: rpr3.ScenarioResult,
    robot: rpr3.Robot,
    out: pathlib.Path,
    stem: str,
    animate: str | None = None,
) -> list[str]:
    """The PNG (``rpr3.plot.run``), the MCAP log and, with ``animate`` ("gif" or "mp4"), the
    animation (``rpr3.plot.animate``) of one run; returns the file names written."""
    import rpr3.plot

    files = []
    png = out / f"{stem}.png"
    rpr3.plot.run(result, str(png), robot=robot)
    import matplotlib.pyplot as plt

    plt.close("all")
    files.append(png.name)
    log = out / f"{stem}.mcap"
    result.to_mcap(str(log), robot)
    files.append(log.name)
    if animate:
        files.append(_write_animation(result, robot, out / f"{stem}.{animate}").name)
    return files


def _write_animation(
    result: rpr3.ScenarioResult, robot: rpr3.Robot | None, path: pathlib.Path
) -> pathlib.Path:
    """``--animate``: the run's animation (``rpr3.plot.animate``, the defaults: 20 fps, at most
    240 frames) written to ``path`` (.gif or .mp4); returns ``path``."""
    import matplotlib.pyplot as plt

    import rpr3.plot

    rpr3.plot.animate(result, str(path), robot=robot)
    plt.close("all")
    return path


def _check_animate(args: argparse.Namespace) -> None:
    """ValueError naming ``--animate`` before the run when its writer is missing (MP4 needs the
    ffmpeg program)."""
    if getattr(args, "animate", None) == "mp4":
        from matplotlib import animation

        if not animation.writers.is_available("ffmpeg"):
            raise ValueError(
                "--animate mp4: matplotlib's ffmpeg writer is not available (install the "
                "ffmpeg program, or use --animate gif)"
            )


def _fmt(v: object) -> str:
    return fmt_figure(v, 3)


def why_not_applicable(name: str, kw: dict, robot: rpr3.Robot) -> str | None:
    """Why the report's scenario ``name`` (with overrides ``kw``) does not apply to ``robot``, as a
    sentence, or None when it does.

    A scenario applies when its reference x_d(t), sampled every 10 ms, and the home pose (the
    controllers' start) keep every leg inside its stroke: ``Robot.reference_stroke_exit``, the
    core's check that run files also pass before they run (``RunFile.check``). Test 1's pose is
    absolute (70, 40, −π/6); the other references are relative to the design's home pose.
    Raises ValueError for an unknown scenario or a bad override.
    """
    spec = _SCENARIOS[name]
    duration = kw.get("duration", spec["duration"])
    ref = rpr3.Reference.report(spec["reference"], robot, at=kw.get("at"))
    start = robot.home_pose if spec["kind"] != "clik" else None
    exit_ = robot.reference_stroke_exit(ref, duration, start)
    if exit_ is None:
        return None
    return str(exit_["message"]).replace(
        "the start pose", "the home pose (the controllers' start)", 1
    )


def cmd_demo(args: argparse.Namespace) -> int:
    """``rpr3 demo``: every applicable scenario on the robot of ``args`` → one PNG and one MCAP log
    per run and ``summary.md`` in ``args.out``; returns the exit status 0. Raises what the calls
    it makes raise (ValueError for bad arguments, OSError for files, an rpr3.Error subclass for a
    numerical failure); ``main`` turns them into exit status 1.
    """
    _check_animate(args)
    robot = load_robot(args)
    label = robot_label(args)
    out = _output_folder(args.out, "--out")
    runs = demo_runs(robot)
    bar = Progress(len(runs), "rpr3 demo")
    rows = []
    skipped: list[tuple[str, str, str]] = []
    results: dict[tuple[str, str], rpr3.ScenarioResult] = {}
    for name, variant, kw in runs:
        reason = why_not_applicable(name, kw, robot)
        if reason is not None:
            skipped.append((name, variant, reason))
            bar.step(f"{name} {variant}: skipped")
            continue
        r = rpr3.run_scenario(name, robot, **kw)
        results[(name, variant)] = r
        files = _write_outputs(r, robot, out, f"{name}-{variant}", args.animate)
        rows.append((name, variant, r, files))
        bar.step(f"{name} {variant}")
    (out / "summary.md").write_text(summary_markdown(rows, results, label, skipped))
    print(f"wrote {len(rows)} runs to {out}/ (summary.md, {sum(len(f) for *_, f in rows)} files)")
    for name, variant, reason in skipped:
        print(f"skipped {name} ({variant}): {reason}")
    return 0


def transpose_gain_limit(
    lo: float = 20.0, hi: float = 100.0, step: float = 0.05
) -> tuple[float, float]:
    """Gains ``(stable, unstable)`` within ``step`` of CLIK test 2's transpose-law stability limit,
    bisecting [``lo``, ``hi``]: stable means the run completes with every leg error below 1 (just
    above the limit the Euler iteration settles into a period-2 oscillation with larger leg
    errors). The same search as ``tests/scenarios.rs``; about a dozen 20 s runs (~1 s). Raises
    ValueError for a non-positive gain.
    """

    def stable(gain: float) -> bool:
        r = rpr3.run_scenario("clik-test2", law="transpose", gain=gain)
        return r.outcome == "completed" and float(np.linalg.norm(r.joint_error, axis=1).max()) < 1.0

    while hi - lo > step:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo, hi


def summary_markdown(
    rows: list,
    results: dict,
    label: str = "the reference design",
    skipped: list[tuple[str, str, str]] | None = None,
) -> str:
    """The demo's summary as Markdown: the table of ``rows`` (scenario, variant, result, files), the
    runs ``skipped`` and why, and the report's findings checked from ``results`` (when every run
    they need was run), for the design named ``label``. Raises nothing of its own.
    """
    lines = [
        f"# rpr3 demo: the report's scenarios on {label}",
        "",
        "Errors are ‖(x̃, ỹ, ℓφ̃)‖ in length units (ℓ = platform radius); settling to 1 % of the "
        "initial error; det J_A in length units; forces in the robot's force unit "
        "(mass · length / s²). Legs are numbered from 1.",
        "",
        NO_SETTLING_NOTE,
        "",
        "| scenario | variant | final error | peak error | settling [s] | min abs det J_A | peak force | outcome | verdict | files |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, variant, r, files in rows:
        s = r.summary
        lines.append(
            f"| {name} | {variant} | {_fmt(s['final_error'])} | {_fmt(s['peak_error'])} | {_fmt(s['settling_time'])} | "
            f"{_fmt(s['min_abs_det'])} | {_fmt(s['peak_force'])} | {r.outcome} | {r.verdict} | {', '.join(files)} |"
        )
    if skipped:
        lines += ["", "## Scenarios that do not apply to this design", ""]
        lines += [f"- {name} ({variant}): {reason}" for name, variant, reason in skipped]
    try:
        lines += _findings(results, label == "the reference design")
    except KeyError:
        lines += [
            "",
            "## The report's findings",
            "",
            "Not checked: they compare runs that were skipped on this design.",
        ]
    return "\n".join(lines) + "\n"


def _findings(results: dict, reference: bool = True) -> list[str]:
    """The report's findings checked on the demo's results (KeyError if a run is missing);
    ``reference``: the results are the reference design's (its own figures are quoted)."""
    lines: list[str] = []
    g = lambda n, v: results[(n, v)].summary  # noqa: E731
    st = [g("clik-test1", law)["settling_time"] for law in ("inverse", "transpose", "damped")]
    lines += ["", "## The report's findings", ""]
    ok = (
        st[0] is not None
        and st[1] is not None
        and st[0] < st[1]
        and (st[2] is None or st[1] < st[2])
    )
    lines.append(
        f"- CLIK test 1, inverse fastest and damped slowest: **{'yes' if ok else 'no'}** (settling {', '.join(_fmt(x) for x in st)} s)"
    )
    k_stable, k_unstable = transpose_gain_limit() if reference else (math.nan, math.nan)
    better = all(
        g("clik-test2", f"{law}-K20")["final_error"] < g("clik-test2", f"{law}-K1")["final_error"]
        for law in ("inverse", "transpose", "damped")
    )
    lines.append(
        f"- CLIK test 2, K = 20 beats K = 1 for every law: **{'yes' if better else 'no'}**"
        + (
            " (the transpose law's stability limit at dt = 1 ms lies between"
            f" K = {k_stable:.2f} and {k_unstable:.2f}, see the README)"
            if reference
            else ""
        )
    )
    inv = [results[("clik-test3", f"inverse-{tag}")].outcome for tag in ("x0y0", "x0+20y0+20")]
    passes = [
        results[("clik-test3", f"{law}-x0+20y0+20")].outcome == "completed"
        for law in ("transpose", "damped")
    ]
    lines.append(
        f"- CLIK test 3, the inverse law fails at the singularity at both positions: **{'yes' if all(o.startswith('singular') for o in inv) else 'no'}**; "
        f"transpose and damped pass it at (x0+20, y0+20): **{'yes' if all(passes) else 'no'}**"
    )
    c1 = [
        g(n, "default")["final_error"] for n in ("control-joint-test1", "control-operational-test1")
    ]
    lines.append(
        f"- Control test 1, both controllers settle: **{'yes' if max(c1) < 1e-6 else 'no'}** (final errors {', '.join(_fmt(x) for x in c1)})"
    )
    j2, o2 = g("control-joint-test2", "default"), g("control-operational-test2", "default")
    lines.append(
        f"- Control test 2, operational space gives the smaller end-effector error: **{'yes' if o2['peak_error'] < j2['peak_error'] else 'no'}** "
        f"(peak {_fmt(o2['peak_error'])} vs {_fmt(j2['peak_error'])}: a small effect)"
    )
    lim = g("control-operational-test2-limited", "default")
    lines.append(
        f"- Force-limited test 2: peak force {_fmt(lim['peak_force'])}, limits active in {100 * lim['limits_active_fraction']:.1f} % of the steps, final error {_fmt(lim['final_error'])}"
    )
    return lines


_SCENARIO_OPTIONS = (
    "law",
    "gain",
    "damping",
    "dt",
    "duration",
    "method",
    "kp",
    "kv",
    "force_limit",
)


def cmd_run(args: argparse.Namespace) -> int:
    """``rpr3 run SCENARIO|FILE.toml``: one scenario with the overrides of ``args`` (or a run file),
    its summary printed, its picture and log under ``--out``, served live with ``--live``;
    returns the run's exit status (``ScenarioResult.exit_code``: 0 reached, 3 not reached, 4
    another assembly mode, 5 stopped). Raises what the calls it makes raise (ValueError for bad
    arguments, OSError for files, an rpr3.Error subclass for a numerical failure); ``main`` turns
    them into exit status 1.
    """
    target = args.scenario
    if target.endswith(".toml") or (
        target not in rpr3.scenarios() and pathlib.Path(target).is_file()
    ):
        return cmd_run_file(args)
    if target not in rpr3.scenarios():
        args.parser.error(
            f"argument SCENARIO: invalid choice: {target!r} (choose a run file FILE.toml or "
            f"one of {', '.join(rpr3.scenarios())})"
        )
    _check_animate(args)
    robot = load_robot(args)
    kw = {k: getattr(args, k) for k in _SCENARIO_OPTIONS if getattr(args, k) is not None}
    if args.at is not None:
        kw["at"] = tuple(args.at)
    if args.out:
        _output_folder(args.out, "--out")
    try:
        # The core refuses an override that does not apply to the scenario (before running).
        r = rpr3.run_scenario(args.scenario, robot, **kw)
    except ValueError as err:
        raise ValueError(_option_names(str(err), kw)) from None
    print(f"{r.name}: {len(r)} samples, {r.outcome}; {_verdict_line(r)}")
    print("\n".join(summary_lines(r.summary)))
    if getattr(args, "live", False):
        _cli_log.serve(r, robot, args)
    if args.out:
        out = pathlib.Path(args.out)
        stem = args.scenario + "".join(f"-{k}{v}" for k, v in kw.items() if k != "at")
        files = _write_outputs(r, robot, out, stem, args.animate)
        print(f"wrote {', '.join(files)} to {out}/")
    elif args.animate:
        stem = args.scenario + "".join(f"-{k}{v}" for k, v in kw.items() if k != "at")
        print(f"wrote {_write_animation(r, robot, pathlib.Path(f'{stem}.{args.animate}'))}")
    else:
        print("no files written (--out DIR writes the picture and the log)")
    return r.exit_code


def _option_names(message: str, kw: dict) -> str:
    """``message`` of ``rpr3.run_scenario`` with an override's name written as the command's
    option (``force_limit`` → ``--force-limit``) when it starts with one."""
    for k in kw:
        if message.startswith(f"{k} "):
            return f"--{k.replace('_', '-')}" + message[len(k) :]
    return message


def _output_folder(path: str, option: str) -> pathlib.Path:
    """The output folder ``path`` of ``option``, created (with its parents) before a run;
    ValueError naming ``option`` when it is a file, or cannot be created or written."""
    folder = pathlib.Path(path)
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"{option} {path}: not a folder (a file is there)")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValueError(f"{option} {path}: cannot create the folder ({err.strerror})") from None
    if not os.access(folder, os.W_OK):
        raise ValueError(f"{option} {path}: the folder is not writable")
    return folder


def cmd_run_file(args: argparse.Namespace) -> int:
    """``rpr3 run FILE.toml``: the run file, its summary printed, its outputs under ``--out``
    (default the current folder); returns the run's exit status (as ``cmd_run``). Raises
    ValueError when scenario
    options are given with a run file. Raises what the calls it makes raise (ValueError for bad
    arguments, OSError for files, an rpr3.Error subclass for a numerical failure); ``main`` turns
    them into exit status 1.
    """
    from rpr3._runfile import write_outputs

    given = [f"--{k.replace('_', '-')}" for k in _SCENARIO_OPTIONS if getattr(args, k) is not None]
    if args.at is not None:
        given.append("--at")
    if given:
        raise ValueError(
            f"{', '.join(given)}: options of the named scenarios; a run file sets its own "
            "(edit the file)"
        )
    _check_animate(args)
    robot = None if args.robot is None else load_robot(args)
    run = rpr3.load_run(args.scenario, robot)
    out = args.out or "."
    run.check()  # the reference against the strokes (run() checks it too)
    if args.out:
        _output_folder(args.out, "--out")
    run.check_outputs(out)  # [output]'s files can be written under the folder
    r = run.run()
    print(
        f"{run.name} ({run.law}, robot {run.robot_source}): {len(r)} samples, {r.outcome}; "
        f"{_verdict_line(r)}"
    )
    print("\n".join(summary_lines(r.summary)))
    written = write_outputs(run, r, out)
    if args.animate:
        # Next to the run file's picture (or named after the run when it names none).
        picture = pathlib.Path(run.outputs["picture"] or run.name)
        path = pathlib.Path(out) / picture.with_suffix(f".{args.animate}")
        path.parent.mkdir(parents=True, exist_ok=True)
        written.append(_write_animation(r, run.robot, path))
    if written:
        print(f"wrote {', '.join(str(p) for p in written)}")
    return r.exit_code


def _verdict_line(r: Any) -> str:
    """The verdict of a run result in words, with its tolerance [length]."""
    words = {
        "reached": "reached its reference",
        "not-reached": "did NOT reach its reference",
        "stopped": "STOPPED early",
        "mode-changed": "ended in ANOTHER assembly mode than its reference",
    }[r.verdict]
    return f"{r.verdict}: {words} (final error {r.summary['final_error']:.3g}, tolerance {r.tolerance:.3g})"


def cmd_list(_args: argparse.Namespace) -> int:
    """``rpr3 list``: print the scenarios' names; returns 0. Raises nothing."""
    for n in rpr3.scenarios():
        print(n)
    return 0


def _angle_in(args: argparse.Namespace, value: float, name: str) -> float:
    """An angle argument in rad: ``value`` read in degrees with ``--degrees``; in rad, a warning
    on stderr when |value| > 2π (degrees given by mistake?). Raises nothing."""
    if args.degrees:
        return math.radians(value)
    if abs(value) > 2 * math.pi:
        print(
            f"rpr3 {args.command}: warning: {name} = {value:g} rad is more than 2π "
            "(angles are in rad; --degrees reads and prints degrees)",
            file=sys.stderr,
        )
    return value


def _angles_out(args: argparse.Namespace, a: Any) -> Any:
    """Angles ``a`` [rad] in the command's unit: degrees with ``--degrees``, else rad."""
    return np.degrees(a) if args.degrees else np.asarray(a)


def cmd_ik(args: argparse.Namespace) -> int:
    """``rpr3 ik X Y PHI [--degrees]``: print the leg lengths, joint angles and det J_A of the
    pose in ``args`` (angles in rad, or degrees with ``--degrees``, in and out); returns 0, or 3
    when the leg lengths are outside the strokes. Raises what the calls it makes raise
    (ValueError for bad arguments, OSError for files, an rpr3.Error subclass for a numerical
    failure); ``main`` turns them into exit status 1.
    """
    robot = load_design(args)
    x = np.array([args.x, args.y, _angle_in(args, args.phi, "PHI")])
    if isinstance(robot, rpr3.Mechanism):
        return _member_ik(args, robot, x)
    q = robot.inverse_kinematics(x)
    a = robot.joint_angles(x)
    print(
        f"q      = {np.round(q, 6)}  ({'inside' if robot.within_strokes(q) else 'OUTSIDE'} the strokes {robot.stroke.tolist()})"
    )
    unit, digits = ("deg", 4) if args.degrees else ("rad", 6)
    print(f"alpha  = {np.round(_angles_out(args, a['alpha']), digits)} {unit}")
    print(f"gamma  = {np.round(_angles_out(args, a['gamma']), digits)} {unit}")
    print(f"det J_A = {robot.singularity_det(x):.6g}, conditioning {robot.conditioning(x):.4f}")
    return 0 if robot.within_strokes(q) else 3


def cmd_fk(args: argparse.Namespace) -> int:
    """``rpr3 fk Q1 Q2 Q3 [--all] [--guess X Y PHI] [--degrees]``: print the direct kinematics
    (Newton) or every assembly mode of the leg lengths in ``args`` (phi in rad, or degrees with
    ``--degrees``, for ``--guess`` and the poses printed); returns 0, or 1 when ``--all`` finds
    no mode (as Newton's NoSolutionError does). A robot file with RRR or PRR legs reads Q1..Q3
    as that member's actuated coordinates (an RRR leg's angle in rad, or degrees with
    ``--degrees``) and prints each mode's working modes and branch. Raises what the calls it
    makes raise
    (ValueError for bad arguments, OSError for files, an rpr3.Error subclass for a numerical
    failure); ``main`` turns them into exit status 1.
    """
    robot = load_design(args)
    if isinstance(robot, rpr3.Mechanism):
        return _member_fk(args, robot)
    q = np.array([args.q1, args.q2, args.q3])
    unit = "deg" if args.degrees else "rad"

    def shown(pose: Any, digits: int) -> Any:
        out = np.array(pose, dtype=float)
        out[2] = _angles_out(args, out[2])
        return np.round(out, digits)

    if args.all:
        modes = robot.assembly_modes(q)
        print(f"{len(modes)} assembly modes (x, y, phi [{unit}]):")
        for m in modes:
            print(f"  {shown(m, 6)}  det J_A {robot.singularity_det(m):+.4g}")
        if len(modes) == 0:
            print(f"rpr3 fk: error: no pose realises the leg lengths {q.tolist()}", file=sys.stderr)
            return 1
        return 0
    guess = None
    if args.guess is not None:
        guess = [args.guess[0], args.guess[1], _angle_in(args, args.guess[2], "--guess PHI")]
    pose, it, res = robot.forward_kinematics(q, guess=guess, return_info=True)
    print(
        f"pose = {shown(pose, 9)}  (x, y, phi [{unit}]; {it} Newton iterations, residual {res:.1e})"
    )
    return 0


def cmd_kinematics(args: argparse.Namespace) -> int:
    """``rpr3 kinematics [--robot FILE]``: :func:`kinematics_report` on a 3-RPR robot file (or
    the reference design), :func:`member_report` on a file with RRR or PRR legs. Returns the
    exit status (0, or 1 when a step failed). Raises ValueError naming the file, key and line for
    a bad robot file, OSError when it cannot be read.
    """
    design = load_design(args)
    if isinstance(design, rpr3.Mechanism):
        return member_report(design, robot_label(args))
    return kinematics_report(design, robot_label(args))


# What each kind's actuated coordinate is, and whether it is an angle (rad).
_ACTUATED = {"RPR": ("length", False), "RRR": ("angle", True), "PRR": ("slider position", False)}


def _coordinate(
    args: argparse.Namespace, kind: str, value: float, digits: int = 6
) -> tuple[str, str]:
    """An actuated coordinate and its unit: "length", or an angle's "rad" (its value in "deg"
    with ``--degrees``, to two digits fewer)."""
    if _ACTUATED[kind][1]:
        if getattr(args, "degrees", False):
            return f"{math.degrees(value):.{max(digits - 2, 1)}f}", "deg"
        return f"{value:.{digits}f}", "rad"
    return f"{value:.{digits}f}", "length"


def _modes_text(modes: Any) -> str:
    """Working modes as ``[+1, +1, -1]`` (0 where a leg is type-1 singular)."""
    return "[" + ", ".join(f"{int(m):+d}" if m else "0" for m in modes) + "]"


def _branch_text(branch: int) -> str:
    return {1: "+", -1: "-"}.get(int(branch), "0 (singular)")


def _limits_text(mech: rpr3.Mechanism, q: Any) -> tuple[bool, str]:
    """Whether ``q`` is inside every range, and how that is said (the core's message naming the
    first leg outside)."""
    try:
        mech.check_limits(q)
    except ValueError as e:
        return False, f"OUTSIDE its range: {e}"
    return True, "inside every range"


def _member_ik(args: argparse.Namespace, mech: rpr3.Mechanism, x: Any) -> int:
    """``rpr3 ik`` on a member of the family: each leg's actuated coordinate with its unit, the
    working modes, the type-1 and type-2 measures; 0, or 3 outside a range."""
    q = mech.inverse_kinematics(x)
    unit = "deg" if args.degrees else "rad"
    shown = np.array(x, dtype=float)
    shown[2] = _angles_out(args, shown[2])
    print(
        f"{mech.architecture} at (x, y, phi) = {np.round(shown, 6).tolist()} [length, length, {unit}]:"
    )
    for i, leg in enumerate(mech.legs):
        kind = leg["kind"]
        value, unit_i = _coordinate(args, kind, q[i])
        lo, hi = (_coordinate(args, kind, v, 4)[0] for v in leg["range"])
        print(
            f"  q{i + 1} = {value:>11s} {unit_i:6s} leg {i + 1} {kind} {_ACTUATED[kind][0]}, "
            f"range [{lo}, {hi}] {unit_i}"
        )
    inside, limits = _limits_text(mech, q)
    print(f"  {limits}")
    t1 = mech.type1_measures(x)
    print(
        f"working modes {_modes_text(mech.working_modes(x, q))}, type-1 measures "
        f"{np.round(t1, 4).tolist()}"
    )
    print(f"type-2 measure {mech.type2_measure(x):.6g}, conditioning {mech.conditioning(x):.4f}")
    return 0 if inside else 3


def _member_q(args: argparse.Namespace, mech: rpr3.Mechanism) -> np.ndarray:
    """Q1..Q3 of ``rpr3 fk`` as the member's actuated coordinates: an RRR leg's in rad (read in
    degrees with ``--degrees``; a warning past 2π rad), the others [length]."""
    q = np.array([args.q1, args.q2, args.q3], dtype=float)
    for i, kind in enumerate(mech.kinds):
        if _ACTUATED[kind][1]:
            q[i] = _angle_in(args, q[i], f"Q{i + 1}")
    return q


def _member_fk(args: argparse.Namespace, mech: rpr3.Mechanism) -> int:
    """``rpr3 fk`` on a member of the family: Newton's mode, or every mode (``--all``), each
    with its working modes and branch; 0, or 1 when ``--all`` finds none."""
    q = _member_q(args, mech)
    unit = "deg" if args.degrees else "rad"

    def shown(pose: Any, digits: int) -> Any:
        out = np.array(pose, dtype=float)
        out[2] = _angles_out(args, out[2])
        return np.round(out, digits)

    if args.all:
        modes = mech.assembly_modes(q)
        print(
            f"{len(modes)} assembly modes of the {mech.architecture} (x, y, phi [{unit}]; "
            "working modes; branch: the sign of det A):"
        )
        for m in modes:
            print(
                f"  {shown(m['pose'], 6)}  working modes {_modes_text(m['working_modes'])}  "
                f"branch {_branch_text(m['branch'])}  type-2 {m['type2_measure']:.4g}"
            )
        if len(modes) == 0:
            print(
                f"rpr3 fk: error: no pose realises the actuated coordinates {q.tolist()}",
                file=sys.stderr,
            )
            return 1
        return 0
    guess = None
    if args.guess is not None:
        guess = [args.guess[0], args.guess[1], _angle_in(args, args.guess[2], "--guess PHI")]
    # One q (3,): one mode's dict.
    mode = cast("dict[str, Any]", mech.forward_kinematics(q, guess=guess, return_info=True))
    print(
        f"pose = {shown(mode['pose'], 9)}  (x, y, phi [{unit}]; working modes "
        f"{_modes_text(mode['working_modes'])}, branch {_branch_text(mode['branch'])}, "
        f"residual {mode['residual']:.1e})"
    )
    return 0


def member_report(mech: rpr3.Mechanism, label: str = "the reference design") -> int:
    """Print the kinematics of a member of the planar 3-DOF family (``rpr3 kinematics`` on a
    robot file with RRR or PRR legs), naming it ``label``: its legs, the report's test poses
    (actuated coordinates, ranges, type-2 measure, conditioning, Newton's direct kinematics,
    the number of assembly modes), the assembly modes at home with their working modes and
    branches, and the workspace's area at φ = 0. Each step runs even when one before it failed.
    Returns the exit status: 0 when every step ran, 1 when one failed (named on stderr). Raises
    nothing of its own.
    """
    np.set_printoptions(precision=4, suppress=True)
    steps = _Steps()
    print(f"rpr3 {rpr3.__version__} — {label.replace('the ', '', 1)}")
    print(f"  architecture      {mech.architecture}")
    for i, leg in enumerate(mech.legs):
        kind = leg["kind"]
        extra = ""
        if kind == "RRR":
            extra = f", links {leg['proximal_length']:g} + {leg['distal_length']:g}"
        elif kind == "PRR":
            d = np.round(leg["rail_direction"], 4).tolist()
            extra = f", rail direction {d}, link {leg['distal_length']:g}"
        unit = "rad" if _ACTUATED[kind][1] else "length"
        print(
            f"  leg {i + 1} {kind}         base {list(leg['base'])}, platform "
            f"{np.round(leg['platform'], 4).tolist()}{extra}, working mode "
            f"{leg['working_mode']:+d}, {_ACTUATED[kind][0]} range {list(leg['range'])} [{unit}]"
        )
    print()
    steps.run("test poses", _member_pose_table, mech, steps)
    print()
    steps.run("assembly modes at home", _member_home_modes, mech)
    print()
    steps.run("workspace", _member_workspace, mech)
    if steps.failed:
        print(
            f"rpr3 kinematics: {len(steps.failed)} of {steps.total} steps failed: "
            f"{', '.join(steps.failed)}",
            file=sys.stderr,
        )
        return 1
    return 0


def _member_pose_table(mech: rpr3.Mechanism, steps: _Steps) -> None:
    """The report's test poses on a member: its actuated coordinates, the ranges, the type-2
    measure, the conditioning, Newton's direct kinematics from home and the modes (a pose a leg
    cannot reach is printed and the table goes on: it is the design's answer, not a failure)."""
    header = (
        f"{'pose':34s} {'x':>8s} {'y':>8s} {'phi':>8s} | {'q1':>8s} {'q2':>8s} {'q3':>8s} {'in':>3s} | "
        f"{'type-2':>10s} {'cond':>7s} | {'DK err':>8s} {'modes':>5s}"
    )
    units = ", ".join(
        f"q{i + 1} {'rad' if _ACTUATED[k][1] else 'length'}" for i, k in enumerate(mech.kinds)
    )
    print(f"The report's test poses (x, y in length units, phi in rad; {units}):")
    print(header)
    print("-" * len(header))
    for name, x in report_poses(mech):
        start = f"{name:34s} {x[0]:8.3f} {x[1]:8.3f} {x[2]:8.4f} | "
        try:
            q = mech.inverse_kinematics(x)
        except rpr3.NoSolutionError as unreachable:
            print(f"{start}unreachable: {unreachable}")
            continue
        try:
            inside = "yes" if mech.within_limits(q) else "NO"
            t2 = mech.type2_measure(x)
            cond = mech.conditioning(x)
            try:
                sol = mech.forward_kinematics(q)
                dk_err = float(np.abs(sol - x).max())
                dk = f"{dk_err:8.1e}" if dk_err < 1e-6 else f"{'other':>8s}"
            except rpr3.Error as e:
                dk = f"{type(e).__name__:>14s}"
            modes = mech.assembly_modes(q)
        except _STEP_ERRORS as err:
            print(start, end="")
            steps.fail("test poses", err)
            continue
        print(
            f"{start}{q[0]:8.4f} {q[1]:8.4f} {q[2]:8.4f} {inside:>3s} | "
            f"{t2:10.3e} {cond:7.4f} | {dk} {len(modes):5d}"
        )


def _member_home_modes(mech: rpr3.Mechanism) -> None:
    q = mech.inverse_kinematics(mech.home_pose)
    print(
        "Assembly modes of the home pose's actuated coordinates (x, y, phi; working modes; "
        "branch: the sign of det A):"
    )
    for m in mech.assembly_modes(q):
        print(
            f"  {np.round(m['pose'], 6)}  working modes {_modes_text(m['working_modes'])}  "
            f"branch {_branch_text(m['branch'])}"
        )


def _member_workspace(mech: rpr3.Mechanism) -> None:
    exact = mech.constant_orientation_workspace_area(0.0)
    grid = mech.workspace_area(0.0)
    text = f"exact {exact:.6g}, " if exact is not None else ""
    print(
        f"Constant-orientation workspace at phi = 0 (length units²): {text}grid of 201 x 201 "
        f"nodes {grid:.6g}"
    )


def cmd_check(args: argparse.Namespace) -> int:
    """``rpr3 check FILE [--out DIR] [--robot FILE]``: validate a robot file or a run file
    without running it and say what was checked; returns 0 when it is valid. A run file (it has
    ``rpr3_run``) is read (every key), its reference checked against the strokes (every 10 ms,
    ``RunFile.check``) and its outputs against the folder ``--out`` (default the current folder,
    ``RunFile.check_outputs``). A robot file with RRR or PRR legs is read as an rpr3.Mechanism
    (its home pose's actuated coordinates checked against the ranges). Raises ValueError naming
    the file, the key and the line (``main`` prints it, exit status 1), OSError when the file
    cannot be read.
    """
    path = pathlib.Path(args.file)
    text = path.read_text(encoding="utf-8")
    if any(line.split("=")[0].strip() == "rpr3_run" for line in text.splitlines()):
        robot = None if args.robot is None else load_robot(args)
        run = rpr3.load_run(path, robot)
        out = args.out or "."
        run.check()
        run.check_outputs(out)
        files = [str(v) for v in run.outputs.values() if v]
        print(f"{path}: a valid run file")
        print(
            f"  read: every key (run {run.name!r}, {run.law}, {run.duration:g} s, "
            f"robot {run.robot_source})"
        )
        print("  reference: sampled every 10 ms, every leg inside its stroke")
        print(
            f"  outputs: {', '.join(files)} can be written under {out}/"
            if files
            else "  outputs: none named (no [output] table)"
        )
        return 0
    design = load_design(argparse.Namespace(robot=path))
    if isinstance(design, rpr3.Mechanism):
        return _member_check(path, design)
    robot = design
    q = robot.inverse_kinematics(robot.home_pose)
    print(f"{path}: a valid robot file")
    print("  read: every key (geometry, strokes, inertias, friction, gravity)")
    print(
        f"  home pose {np.round(robot.home_pose, 4).tolist()} (x, y [length], phi [rad]): legs "
        f"{np.round(q, 4).tolist()}, {'inside' if robot.within_strokes(q) else 'OUTSIDE'} "
        f"the strokes {robot.stroke.tolist()}"
    )
    return 0


def _member_check(path: pathlib.Path, mech: rpr3.Mechanism) -> int:
    """``rpr3 check`` on a robot file with RRR or PRR legs: what was read, and the home pose's
    actuated coordinates against the ranges; returns 0."""
    q = mech.inverse_kinematics(mech.home_pose)
    _, limits = _limits_text(mech, q)
    units = ", ".join("rad" if _ACTUATED[k][1] else "length" for k in mech.kinds)
    print(f"{path}: a valid robot file")
    print(
        f"  read: every key of its {mech.architecture} (kinds, joints, link lengths, rails, "
        "working modes, ranges)"
    )
    print(
        f"  home pose {np.round(mech.home_pose, 4).tolist()} (x, y [length], phi [rad]): "
        f"actuated coordinates {np.round(q, 4).tolist()} [{units}], {limits}"
    )
    return 0


EXIT_STATUS = """units: lengths (x, y, leg lengths q) in the robot file's length unit, angles in rad
  (ik/fk: --degrees reads and prints degrees), time in s, forces in the robot's force unit.

exit status:
  0  success: the run reached its reference; the answer was found (inside the strokes);
     `check`: the file is valid; `kinematics`: every step ran
  1  error: a bad argument or file, or a numerical failure (no solution, no convergence);
     an option that does not apply to the scenario; a run file's reference that leaves the
     strokes or an output that cannot be written (refused before the run);
     `kinematics`: a step failed (each named, the others still ran)
  2  usage: an unknown command or option
  3  the run ran to its end but did not reach its reference within its tolerance;
     `ik`: the pose's leg lengths are outside the strokes
  4  the run ended in another assembly mode than its reference
  5  the run stopped early (a leg left its stroke, a singularity, a numerical failure)"""


class _Formatter(argparse.HelpFormatter):
    """argparse's help, with the descriptions wrapped and the epilog (``EXIT_STATUS``) kept as
    written."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        if text == EXIT_STATUS:
            return "".join(indent + line for line in text.splitlines(keepends=True))
        return super()._fill_text(text, width, indent)


_SUB: dict[str, Any] = {"formatter_class": _Formatter, "epilog": EXIT_STATUS}


def build_parser() -> argparse.ArgumentParser:
    """The ``rpr3`` command's argument parser with every subcommand (those of ``COMMAND_MODULES``
    and ``rpr3 log`` included). Raises ImportError when a command module cannot be imported.
    """
    p = argparse.ArgumentParser(
        prog="rpr3",
        description="The planar 3-RPR manipulator: the report's scenarios, logs and pictures.",
        **_SUB,
    )
    p.add_argument("--version", action="version", version=f"rpr3 {rpr3.__version__}")
    common = common_options()
    sub = p.add_subparsers(dest="command")
    d = sub.add_parser(
        "demo",
        parents=[common],
        help="every scenario of the report → PNGs, logs and summary.md",
        description="Every scenario of the report on the robot: one PNG and one MCAP log per "
        "run and summary.md (the table of findings) in DIR. On another design the scenarios "
        "whose reference leaves the strokes are skipped, and the summary says why.",
        **_SUB,
    )
    d.add_argument(
        "--out",
        default="out",
        metavar="DIR",
        help="output folder, created if missing (default: out)",
    )
    d.add_argument(
        "--animate",
        nargs="?",
        const="gif",
        choices=("gif", "mp4"),
        help="also write each run's animation next to its PNG (GIF by default; MP4 needs ffmpeg)",
    )
    d.set_defaults(func=cmd_demo)
    r = sub.add_parser(
        "run",
        parents=[common],
        help="run one scenario, or a run file",
        description="Run one of the report's scenarios (its defaults changed by the options "
        "below; an option that does not apply to the scenario is an error) or a run file "
        "(FILE.toml: it sets its own options; its reference and outputs are checked before "
        "it runs). Prints the summary; exits with the run's verdict (below).",
        **_SUB,
    )
    r.add_argument(
        "scenario",
        metavar="SCENARIO|FILE.toml",
        help=f"a scenario ({', '.join(rpr3.scenarios())}) or a run file",
    )
    g = r.add_argument_group("CLIK scenarios (clik-*)")
    g.add_argument(
        "--law",
        choices=("inverse", "transpose", "damped"),
        help="the CLIK law (default: inverse)",
    )
    g.add_argument(
        "--gain",
        type=float,
        metavar="K",
        help="the CLIK gain K = K·I [1/s] (default: 1; clik-test3: 20)",
    )
    g.add_argument(
        "--damping",
        type=float,
        metavar="k",
        help="the damped law's damping k, as in J Jᵀ + k² I (J's units; --law damped only; "
        "default: 1)",
    )
    g.add_argument(
        "--method",
        choices=("euler", "rk4"),
        help="the CLIK integration rule (default: euler)",
    )
    g.add_argument(
        "--at",
        type=float,
        nargs=2,
        metavar=("X", "Y"),
        help="clik-test3 only: the centre (x, y) [length] of its rotation (default: the home pose's)",
    )
    c = r.add_argument_group("controller scenarios (control-*)")
    c.add_argument("--kp", type=float, help="the controller's gain K_p = kp·I [1/s²] (default: 20)")
    c.add_argument("--kv", type=float, help="the controller's gain K_v = kv·I [1/s] (default: 10)")
    c.add_argument(
        "--force-limit",
        dest="force_limit",
        type=float,
        metavar="F",
        help="operational-space scenarios only: |τ_i| <= F [force] by a QP at every step "
        "(default: none; control-operational-test2-limited: 100)",
    )
    b = r.add_argument_group("every scenario")
    b.add_argument(
        "--dt", type=float, help="the step [s] (default: 0.001; controllers: the control period)"
    )
    b.add_argument(
        "--duration",
        type=float,
        help="the run's duration [s] (default: the scenario's, 10 s or 20 s; clik-test3: 12 s)",
    )
    r.add_argument(
        "--out",
        metavar="DIR",
        help="write the run's picture (PNG) and log (MCAP) into DIR, created if missing; "
        "checked before the run. A scenario without --out writes no files; a run file "
        "writes the files its [output] table names under DIR (default: the current folder)",
    )
    r.add_argument(
        "--animate",
        nargs="?",
        const="gif",
        choices=("gif", "mp4"),
        help="also write the mechanism's animation (rpr3.plot.animate: 20 fps, at most 240 "
        "frames) next to the picture, under --out (default: the current folder); GIF by "
        "default, MP4 needs ffmpeg",
    )
    _cli_log.add_live_arguments(r)
    r.set_defaults(func=cmd_run, parser=r)
    sub.add_parser(
        "list", parents=[common], help="the scenarios", description="Print the scenarios' names."
    ).set_defaults(func=cmd_list)
    k = sub.add_parser(
        "kinematics",
        parents=[common],
        help="print the kinematics, dynamics and scenario table",
        description="The design's kinematics at the report's test poses, the singularity loci, "
        "the assembly modes at home, the dynamics and the scenario table, printed. Each step "
        "runs even when one before it failed; a failed step is named (exit status 1).",
        **_SUB,
    )
    k.set_defaults(func=cmd_kinematics)
    degrees = argparse.ArgumentParser(add_help=False)
    degrees.add_argument(
        "--degrees",
        action="store_true",
        help="angles in degrees, in and out (default: rad)",
    )
    i = sub.add_parser(
        "ik",
        parents=[common, degrees],
        help="inverse kinematics of a pose",
        description="The leg lengths, joint angles, det J_A and conditioning of the pose "
        "(X, Y, PHI). Exits 3 when the leg lengths are outside the strokes.",
        **_SUB,
    )
    i.add_argument("x", metavar="X", type=float, help="the platform's x [length]")
    i.add_argument("y", metavar="Y", type=float, help="the platform's y [length]")
    i.add_argument(
        "phi",
        metavar="PHI",
        type=float,
        help="the platform's orientation [rad; deg with --degrees] (a warning when |PHI| > 2π rad)",
    )
    i.set_defaults(func=cmd_ik)
    f = sub.add_parser(
        "fk",
        parents=[common, degrees],
        help="direct kinematics of leg lengths",
        description="The pose (x, y, phi) of the leg lengths (Q1, Q2, Q3): Newton from the home "
        "pose (or --guess), or every assembly mode (--all; exits 1 when there is none).",
        **_SUB,
    )
    for n in ("q1", "q2", "q3"):
        f.add_argument(n, metavar=n.upper(), type=float, help=f"leg {n[1]}'s length [length]")
    f.add_argument(
        "--guess",
        type=float,
        nargs=3,
        metavar=("X", "Y", "PHI"),
        help="Newton's start [length, length, rad; PHI in deg with --degrees] (default: the home pose)",
    )
    f.add_argument("--all", action="store_true", help="every assembly mode")
    f.set_defaults(func=cmd_fk)
    ch = sub.add_parser(
        "check",
        parents=[common],
        help="validate a robot file or a run file without running it",
        description="Read and check a robot file or a run file (every key; a run file's "
        "reference against the strokes, sampled every 10 ms, and its outputs against the "
        "output folder) and say what was checked. Exits 0 when valid, 1 with the error "
        "(file, key and line) otherwise.",
        **_SUB,
    )
    ch.add_argument("file", metavar="FILE", help="a robot file or a run file (TOML)")
    ch.add_argument(
        "--out",
        metavar="DIR",
        help="a run file's output folder to check its outputs against (default: the current folder)",
    )
    ch.set_defaults(func=cmd_check)
    for module in COMMAND_MODULES:
        importlib.import_module(module).add_commands(sub, common)
    _cli_log.register(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    """The ``rpr3`` command: parse ``argv`` (default ``sys.argv[1:]``), run the subcommand and
    return its exit status (``EXIT_STATUS``): 0 success, 1 for an error (ValueError, OSError,
    rpr3.Error: printed as ``rpr3 NAME: error: …``), 2 for bad usage (argparse), 3–5 for a run
    that did not reach its reference, ended in another assembly mode or stopped early. Raises
    SystemExit only through argparse (``--help``, a usage error).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return int(args.func(args))
    except (ValueError, OSError, rpr3.Error) as e:
        print(f"rpr3 {args.command}: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
