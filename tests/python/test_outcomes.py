"""Outcomes that tell the truth (docs/errors.md, "Outcomes and exit codes"): each failure a user
met, run as the user ran it, with its verdict and the command's exit status asserted. Each
verdict is also read again from the result's own arrays, not trusted."""

from __future__ import annotations

import numpy as np
import pytest
import rpr3
import rpr3.examples
from cli_runner import rpr3_cli

# The reference stays inside the strokes (leg 1 at 83.3 at the target: checked before the run),
# but the underdamped controller (K_v small) overshoots it and a leg leaves its stroke.
OVERSHOOTS_ITS_STROKE = """\
rpr3_run = 1
name = "overshoots"
duration = 3.0

[reference]
kind = "constant"
relative_to = "home"
pose = [30.0, 0.0, 0.0]

[law]
kind = "operational-computed-torque"
kp = 100.0
kv = 2.0
"""


def test_a_run_file_that_leaves_a_stroke_fails(tmp_path):
    # (A run file whose reference itself leaves the strokes is refused before the run:
    # test_cli_command.py.)
    f = tmp_path / "overshoot.toml"
    f.write_text(OVERSHOOTS_ITS_STROKE)
    p = rpr3_cli("run", f, "--out", tmp_path / "out", cwd=tmp_path)
    assert p.returncode == 5, p.stdout + p.stderr
    assert "left its stroke" in p.stdout and "stopped: STOPPED early" in p.stdout
    r = rpr3.run_file(f, out=None)
    assert (r.verdict, r.ok, r.exit_code) == ("stopped", False, 5)
    # Independently: the run ended before its duration, with a leg length past the stroke's
    # upper bound at the next step (the last recorded one is still inside), while the
    # reference's own leg lengths are inside.
    robot = rpr3.Robot.reference()
    assert r.t[-1] < 3.0 - 1e-9
    assert r.leg_lengths[-1].max() > 89.0
    assert robot.within_strokes(robot.inverse_kinematics(r.reference[-1]))


def test_clik_far_from_its_target_is_not_reached():
    robot = rpr3.Robot.reference()
    target = np.array([300.0, 300.0, 0.0])
    c = rpr3.clik(robot, target, law="damped")
    assert c.outcome == "completed" and c.stopped_at is None
    # The final error read from the arrays: far above the default tolerance.
    tol = 1e-4 * robot.length_scale
    assert np.linalg.norm(c.pose_error[-1][:2]) > 1000 * tol
    end = c.estimate[-1]
    same_side = robot.singularity_det(end) * robot.singularity_det(target) > 0
    assert c.verdict == ("not-reached" if same_side else "mode-changed") and not c.ok
    # A run that reaches: the tolerance is the user's to set.
    near = robot.home_pose + np.array([3.0, -2.0, 0.1])
    ok = rpr3.clik(robot, near, gain=5.0, duration=5.0)
    assert ok.verdict == "reached" and ok.ok
    strict = rpr3.clik(robot, near, gain=5.0, duration=0.5, tolerance=1e-9)
    assert strict.outcome == "completed" and strict.verdict == "not-reached"
    with pytest.raises(ValueError, match="tolerance"):
        rpr3.clik(robot, near, tolerance=-1.0)


def test_clik_into_the_other_assembly_mode_is_mode_changed():
    robot = rpr3.Robot.reference()
    x = np.array([58.0, 33.0, 0.35])
    q = robot.inverse_kinematics(x)
    other = [m for m in robot.assembly_modes(q) if abs(m[2] - x[2]) > 1e-3][0]
    c = rpr3.clik(robot, other, law="transpose", gain=20.0, duration=20.0)
    assert c.outcome == "completed"
    end = c.estimate[-1]
    # The legs reached q, the pose is the mirrored one: another assembly mode.
    assert np.abs(robot.inverse_kinematics(end) - q).max() < 1e-3
    assert np.abs(end - other).max() > 1.0
    assert c.verdict == "mode-changed" and not c.ok


@pytest.mark.parametrize(
    "name, verdict",
    [("clik-test1", "reached"), ("clik-test3", "stopped"), ("control-joint-test1", "reached")],
)
def test_scenarios_exit_with_their_verdict(name, verdict):
    code = {"reached": 0, "stopped": 5}[verdict]
    p = rpr3_cli("run", name)
    assert p.returncode == code, p.stdout + p.stderr
    assert f"; {verdict}:" in p.stdout.splitlines()[0]
    r = rpr3.run_scenario(name)
    assert (r.verdict, r.exit_code, r.ok) == (verdict, code, verdict == "reached")
    if verdict == "reached":
        assert r.summary["final_error"] <= r.tolerance


def test_ik_outside_the_strokes_and_fk_without_a_mode_fail():
    p = rpr3_cli("ik", "500", "500", "0")
    assert p.returncode == 3 and "OUTSIDE the strokes" in p.stdout, p.stdout + p.stderr
    inside = rpr3_cli("ik", "50", "28.8675", "0")
    assert inside.returncode == 0 and "inside the strokes" in inside.stdout
    p = rpr3_cli("fk", "5", "5", "5", "--all")
    assert p.returncode == 1 and "0 assembly modes" in p.stdout
    assert "no pose realises the leg lengths [5.0, 5.0, 5.0]" in p.stderr
    assert rpr3_cli("fk", "5", "5", "5").returncode == 1


def test_the_exit_codes_are_documented_in_the_help():
    p = rpr3_cli("--help")
    assert p.returncode == 0
    for line in (
        "0  success",
        "3  the run ran to its end",
        "4  the run ended in another",
        "5  the run stopped early",
    ):
        assert line in p.stdout, p.stdout
