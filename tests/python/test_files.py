"""Robot files and run files as a user meets them: ``Robot.from_file`` / ``save``, errors
naming the key and the line, ``rpr3.run_file`` and ``rpr3 run FILE.toml``, and ``--robot FILE``
on every subcommand giving the same answers as the Python API on that design."""

import functools
import math
import pathlib

import cli_runner
import numpy as np
import pytest
import rpr3

ROOT = pathlib.Path(__file__).resolve().parents[2]
ROBOTS = ROOT / "examples" / "robots"
RUNS = ROOT / "examples" / "runs"
ASYM = ROBOTS / "asymmetric.toml"


# The command as a user runs it; a failure raises unless a test passes check=False.
rpr3_cli = functools.partial(cli_runner.rpr3_cli, check=True)


def same_robot(a: rpr3.Robot, b: rpr3.Robot) -> None:
    np.testing.assert_array_equal(a.base, b.base)
    np.testing.assert_array_equal(a.platform, b.platform)
    np.testing.assert_array_equal(a.stroke, b.stroke)
    pa, pb = a.parameters, b.parameters
    assert pa.keys() == pb.keys()
    for k in pa:
        np.testing.assert_array_equal(pa[k], pb[k], err_msg=k)


def test_reference_file_is_the_reference_design():
    same_robot(rpr3.Robot.from_file(ROBOTS / "reference.toml"), rpr3.Robot.reference())
    same_robot(rpr3.Robot.from_file(str(ROBOTS / "reference.toml")), rpr3.Robot.reference())


def test_save_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(5)
    robot = rpr3.Robot(
        base=rng.uniform(-100, 100, (3, 2)),
        platform=rng.uniform(-10, 10, (3, 2)) / 3.0,
        cylinder_length=rng.uniform(50, 70, 3),
        cylinder_mass=[0.0, 1.0 / 3.0, 2.5],
        piston_mass=rng.uniform(0.5, 1.5, 3),
        platform_mass=math.pi,
        platform_inertia=1.000000000000001e-15,  # the smallest accepted magnitude's neighbour
        stroke=[[1e-9, 90.0], [0.1 + 0.2, 95.0], [25.0, 1e15]],
        gravity=[0.0, -981.0],
        actuator_damping=[0.1, 0.0, 2.0],
        base_damping=1.5,
        platform_damping=[0.0, 0.0, 7.0],
    )
    path = tmp_path / "mine.toml"
    robot.save(path)
    back = rpr3.Robot.from_file(path)
    same_robot(back, robot)
    assert back.to_toml() == robot.to_toml() == path.read_text()
    same_robot(rpr3.Robot.from_toml(robot.to_toml()), robot)
    # The same answers through the file: kinematics and dynamics at a pose.
    x = robot.home_pose + [1.0, -2.0, 0.1]
    np.testing.assert_array_equal(back.inverse_kinematics(x), robot.inverse_kinematics(x))


def test_bad_files_name_the_key_and_the_line(tmp_path):
    text = rpr3.Robot.reference().to_toml()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("piston_length = 30.0", "piston_length = -30.0", 1))
    line = text.splitlines().index("piston_length = 30.0  # d2 [length]") + 1
    with pytest.raises(ValueError) as e:
        rpr3.Robot.from_file(bad)
    assert f"bad.toml: line {line}: leg[0].piston_length: must be > 0, got -30" in str(e.value)
    with pytest.raises(ValueError, match=r"line \d+: leg\[1\].cylinder_mas: unknown key"):
        rpr3.Robot.from_toml(
            text.replace("[[leg]]  # leg[1]\n", "[[leg]]  # leg[1]\ncylinder_mas = 2.0\n")
        )
    with pytest.raises(ValueError, match="line 5: gravity: must hold 2 numbers, got 3"):
        rpr3.Robot.from_toml(text.replace("gravity = [0.0, 0.0]", "gravity = [0.0, 0.0, -9.8]"))
    with pytest.raises(ValueError, match="line 1, column 7: not valid TOML"):
        rpr3.Robot.from_toml("[[leg]\n")
    with pytest.raises(ValueError, match="is this a robot file"):
        rpr3.Robot.from_file(RUNS / "clik-test1.toml")
    with pytest.raises(FileNotFoundError):
        rpr3.Robot.from_file(tmp_path / "missing.toml")
    with pytest.raises(OSError):
        rpr3.Robot.reference().save(tmp_path / "no" / "such" / "folder.toml")


@pytest.mark.parametrize("name", ["clik-test3", "control-operational-test1"])
def test_shipped_run_files_give_the_named_scenarios(name):
    from_file = rpr3.run_file(RUNS / f"{name}.toml", out=None)
    built_in = rpr3.run_scenario(name)
    assert from_file.name == built_in.name and from_file.outcome == built_in.outcome
    for k in ("t", "reference", "pose", "force", "det_jacobian"):
        np.testing.assert_array_equal(getattr(from_file, k), getattr(built_in, k), err_msg=k)
    assert from_file.summary == built_in.summary


def test_run_file_on_another_robot_and_its_outputs(tmp_path):
    robot = rpr3.Robot.from_file(ASYM)
    run = rpr3.load_run(RUNS / "control-operational-test2.toml", robot)
    assert run.robot_source == "override" and run.law == "operational-computed-torque"
    r = rpr3.run_file(RUNS / "control-operational-test2.toml", robot=robot, out=tmp_path)
    same = rpr3.run_scenario("control-operational-test2", robot)
    np.testing.assert_array_equal(r.pose, same.pose)
    files = sorted(p.name for p in tmp_path.iterdir())
    assert files == [
        "control-operational-test2.mcap",
        "control-operational-test2.md",
        "control-operational-test2.png",
    ]
    log = rpr3.read_log(str(tmp_path / "control-operational-test2.mcap"))
    assert log.complete and len(log["t"]) == len(r)
    assert (tmp_path / "control-operational-test2.png").stat().st_size > 20_000
    md = (tmp_path / "control-operational-test2.md").read_text()
    assert "robot: override" in md and r.outcome in md


def test_a_users_run_file(tmp_path):
    """A run of one's own: an inline robot, waypoints with quintic timing, PD + gravity with
    Dormand–Prince, only a summary as output."""
    robot_tables = (
        rpr3.Robot.from_file(ASYM)
        .to_toml()
        .replace("rpr3_robot = 1\n", "")
        .replace("gravity = [0.0, 0.0]", "")
        .replace("[[leg]]", "[[robot.leg]]")
        .replace("[platform]", "[robot.platform]")
    )
    text = f"""rpr3_run = 1
name = "mine"
duration = 3.0
method = "dormand-prince"

[reference]
kind = "waypoints"
timing = "quintic"
relative_to = "home"
t = [0.0, 1.0, 2.5]
poses = [[0.0, 0.0, 0.0], [5.0, 2.0, 0.1], [-3.0, 4.0, -0.1]]

[law]
kind = "pd-gravity"
kp = 2000.0
kv = 200.0
feedforward = true

[output]
summary = "mine.md"

[robot]
gravity = [0.0, -50.0]
{robot_tables}"""
    path = tmp_path / "run.toml"
    path.write_text(text)
    r = rpr3.run_file(path, out=tmp_path / "out")
    assert r.name == "mine" and r.outcome == "completed" and len(r) == 3001
    assert r.summary["final_error"] < 0.02 * r.summary["peak_error"] + 1e-3
    assert (tmp_path / "out" / "mine.md").exists()
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["mine.md"]
    # The same run from the command line.
    out = rpr3_cli("run", path, "--out", tmp_path / "cli").stdout
    assert "mine (pd-gravity, robot inline)" in out and "completed" in out
    assert (tmp_path / "cli" / "mine.md").read_text() == (tmp_path / "out" / "mine.md").read_text()
    # A bad key: the command says which and where, status 1.
    path.write_text(text.replace("kp = 2000.0", "kp = [2000.0, 1.0]"))
    line = text.splitlines().index("kp = 2000.0") + 1
    bad = rpr3_cli("run", path, check=False)
    assert bad.returncode == 1
    assert f"{path}: line {line}: law.kp: must hold 3 numbers, got 2" in bad.stderr
    with pytest.raises(ValueError, match="law.kp"):
        rpr3.run_file(path)


def test_every_subcommand_takes_robot(tmp_path):
    robot = rpr3.Robot.from_file(ASYM)
    x = robot.home_pose + [3.0, -2.0, 0.2]
    q = robot.inverse_kinematics(x)

    def first_vector(out: str) -> np.ndarray:
        return np.array([float(v) for v in out.split("[")[1].split("]")[0].split()])

    out = rpr3_cli("ik", *x, "--robot", ASYM).stdout
    np.testing.assert_allclose(first_vector(out), q, atol=1e-6)
    ref_q = rpr3.Robot.reference().inverse_kinematics(x)
    np.testing.assert_allclose(first_vector(rpr3_cli("ik", *x).stdout), ref_q, atol=1e-6)
    assert np.abs(ref_q - q).max() > 1.0
    out = rpr3_cli("fk", *q, "--robot", ASYM).stdout
    np.testing.assert_allclose(first_vector(out), robot.forward_kinematics(q), atol=1e-8)
    out = rpr3_cli("fk", *q, "--robot", ASYM, "--all").stdout
    assert f"{len(robot.assembly_modes(q))} assembly modes" in out
    assert "asymmetric.toml" in rpr3_cli("kinematics", "--robot", ASYM).stdout
    assert rpr3_cli("list", "--robot", ASYM).stdout.split() == rpr3.scenarios()
    out = rpr3_cli("run", "clik-test2", "--robot", ASYM).stdout
    s = rpr3.run_scenario("clik-test2", robot).summary
    assert f"{s['final_error']:.3g}" in out
    out = rpr3_cli("run", RUNS / "clik-test2.toml", "--robot", ASYM, "--out", tmp_path).stdout
    assert f"{s['final_error']:.3g}" in out and "robot override" in out
    bad = rpr3_cli("ik", "50", "30", "0", "--robot", tmp_path / "nope.toml", check=False)
    assert bad.returncode == 1 and "nope.toml" in bad.stderr
    bad = rpr3_cli("run", RUNS / "clik-test1.toml", "--gain", "3", check=False)
    assert bad.returncode == 1 and "--gain" in bad.stderr


def test_demo_on_a_design_says_what_does_not_apply(tmp_path):
    """A design with strokes tight around its home leg lengths: every reference of the
    report leaves them, so nothing runs and the summary says why, scenario by scenario."""
    ref = rpr3.Robot.reference()
    q0 = ref.inverse_kinematics(ref.home_pose)
    tight = rpr3.Robot(stroke=np.column_stack([q0 - 2.0, q0 + 2.0]))
    path = tmp_path / "tight.toml"
    tight.save(path)
    res = rpr3_cli("demo", "--robot", path, "--out", tmp_path / "out")
    assert "wrote 0 runs" in res.stdout
    summary = (tmp_path / "out" / "summary.md").read_text()
    assert f"on the design of {path}" in summary
    assert summary.count("outside its stroke") == 20
    assert "x_d(t = " in summary and "Not checked" in summary
    from rpr3.__main__ import demo_runs, why_not_applicable

    # On the asymmetric design: a scenario is skipped exactly when its reference (or the
    # home start of a controller) leaves a stroke; checked against the run's own reference.
    robot = rpr3.Robot.from_file(ASYM)
    verdicts = []
    for name, _variant, kw in demo_runs(robot):
        reason = why_not_applicable(name, kw, robot)
        r = rpr3.run_scenario(name, robot, **kw)
        q = robot.inverse_kinematics(r.reference[::10])
        inside = bool(np.all(robot.within_strokes(q)))
        verdicts.append(reason is None)
        if reason is None:
            assert inside, name
        elif not name.startswith("control"):
            assert not inside, (name, reason)
    assert any(verdicts)


def test_other_modules_add_subcommands(tmp_path, monkeypatch, capsys):
    """The registry other modules use: a module named in COMMAND_MODULES adds a subcommand
    that takes --robot like every other."""
    (tmp_path / "rpr3_extra_commands.py").write_text(
        "from rpr3._cli import load_robot\n"
        "def add_commands(sub, common):\n"
        "    p = sub.add_parser('hello', parents=[common])\n"
        "    p.set_defaults(func=lambda a: print('home', load_robot(a).home_pose) or 0)\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    import rpr3.__main__ as cli

    monkeypatch.setattr(cli, "COMMAND_MODULES", ["rpr3_extra_commands"])
    assert cli.main(["hello", "--robot", str(ASYM)]) == 0
    home = rpr3.Robot.from_file(ASYM).home_pose
    assert f"{home[0]:.4f}"[:5] in capsys.readouterr().out
    assert cli.main(["hello", "--robot", str(tmp_path / "missing.toml")]) == 1
