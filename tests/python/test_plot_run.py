"""``rpr3.plot.run`` and ``rpr3.plot.animate`` on every kind of run result, and the command's
pictures and ``--animate`` (issue 28, item 7).

The figures are checked against the results' arrays (the lines drawn are the series), the
GIF of clik-test3 by its size, frame count and content, the errors by type and wording.
"""

from __future__ import annotations

import math
import pathlib
import sys

import numpy as np
import pytest
import rpr3
import rpr3.plot
from cli_runner import rpr3_cli

ROOT = pathlib.Path(__file__).resolve().parents[2]
RUN_FILE = ROOT / "examples" / "runs" / "asymmetric-waypoints.toml"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.fixture(scope="module")
def robot() -> rpr3.Robot:
    return rpr3.Robot.reference()


@pytest.fixture(scope="module")
def clik3() -> rpr3.ScenarioResult:
    """clik-test3 with the inverse law: it stops at the singularity at t = 4.049 s."""
    return rpr3.run_scenario("clik-test3")


@pytest.fixture(scope="module")
def control() -> rpr3.ScenarioResult:
    return rpr3.run_scenario("control-joint-test1", duration=2.0)


@pytest.fixture(scope="module")
def clik_result(robot) -> rpr3.ClikResult:
    return rpr3.clik(robot, rpr3.Reference.report("test1", robot), duration=2.0)


@pytest.fixture(scope="module")
def trajectory(robot) -> rpr3.Trajectory:
    return rpr3.simulate(robot, robot.home_pose, [2.0, -1.0, 0.1], [3.0, -1.0, -1.0], 1.0)


def _line_data(ax) -> list[tuple[np.ndarray, np.ndarray]]:
    return [
        (np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)) for ln in ax.lines
    ]


def _has_line(ax, x, y) -> bool:
    """Whether ``ax`` draws the series (x, y) as one of its lines."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    return any(
        lx.shape == x.shape and np.array_equal(lx, x) and np.array_equal(ly, y)
        for lx, ly in _line_data(ax)
    )


def _titled(fig, title: str):
    """The axes of ``fig`` titled ``title``."""
    (ax,) = [ax for ax in fig.axes if ax.get_title() == title]
    return ax


def _check_clik_figure(fig, result) -> None:
    axes = fig.axes
    assert len(axes) == 4
    t, e = result.t, result.pose_error
    for i in range(3):
        assert _has_line(axes[i], t, e[:, i]), f"pose error {i} not drawn"
    assert _has_line(axes[3], t, result.det_jacobian)
    assert axes[3].get_xlabel() == "t [s]"


# --- rpr3.plot.run -------------------------------------------------------------------------


def test_run_of_a_clik_result_is_the_clik_figure(clik_result):
    fig = rpr3.plot.run(clik_result)
    _check_clik_figure(fig, clik_result)
    assert fig.axes[0].get_title().startswith("CLIK")


def test_run_of_a_clik_scenario_marks_the_inverse_laws_stop(clik3):
    fig = rpr3.plot.run(clik3)
    _check_clik_figure(fig, clik3)
    assert fig.axes[0].get_title().startswith("clik-test3")
    t_end = clik3.t[-1]
    # The stop at the singularity: a vertical line at the last sample on every panel.
    for ax in fig.axes:
        assert any(np.allclose(x, t_end) and len(x) == 2 for x, _ in _line_data(ax))
    assert "inverse law stops" in [a.get_text() for a in fig.axes[3].texts]


def test_run_of_a_control_scenario_is_the_control_figure(control, robot):
    fig = rpr3.plot.run(control, robot=robot)
    ax_path = fig.axes[0]
    ax_j, ax_p = _titled(fig, "joint errors"), _titled(fig, "pose errors")
    ax_f = _titled(fig, "actuator forces")
    assert ax_path.get_title() == "control-joint-test1: path"
    assert _has_line(ax_path, control.pose[:, 0], control.pose[:, 1])
    assert _has_line(ax_path, control.reference[:, 0], control.reference[:, 1])
    for i in range(3):
        assert _has_line(ax_j, control.t, control.joint_error[:, i])
        assert _has_line(ax_f, control.t, control.force[:, i])
    assert _has_line(ax_p, control.t, control.pose_error[:, 0])


def test_run_of_a_run_file_is_its_picture(tmp_path):
    run = rpr3.load_run(RUN_FILE)
    result = rpr3.run_file(RUN_FILE, out=tmp_path)
    assert isinstance(result, rpr3.ScenarioResult)
    fig = rpr3.plot.run(result, robot=run.robot)
    ax_path = fig.axes[0]
    ax_j, ax_f = _titled(fig, "joint errors"), _titled(fig, "actuator forces")
    assert ax_path.get_title() == "asymmetric-waypoints: path"
    assert _has_line(ax_path, result.pose[:, 0], result.pose[:, 1])
    for i in range(3):
        assert _has_line(ax_f, result.t, result.force[:, i])
        assert _has_line(ax_j, result.t, result.joint_error[:, i])
    # The mechanism drawn is the run file's design (its base), not the reference design.
    b = run.robot.base
    assert _has_line(ax_path, np.append(b[:, 0], b[0, 0]), np.append(b[:, 1], b[0, 1]))
    # run_file's picture is this figure: the same PNG, byte for byte.
    fig.savefig(tmp_path / "mine.png", dpi=120)
    assert (tmp_path / "mine.png").read_bytes() == (
        tmp_path / "asymmetric-waypoints.png"
    ).read_bytes()


def test_run_of_a_clik_run_file_is_the_clik_figure(tmp_path):
    result = rpr3.run_file(ROOT / "examples" / "runs" / "clik-test3.toml", out=None)
    fig = rpr3.plot.run(result)
    _check_clik_figure(fig, result)


def test_run_of_a_trajectory_draws_path_legs_forces_energy(trajectory, robot):
    fig = rpr3.plot.run(trajectory, robot=robot)
    ax_path, ax_q, ax_f, ax_e = fig.axes
    t = trajectory.t
    assert _has_line(ax_path, trajectory.pose[:, 0], trajectory.pose[:, 1])
    for i in range(3):
        assert _has_line(ax_q, t, trajectory.leg_lengths[:, i])
        assert _has_line(ax_f, t, trajectory.force[:, i])
    ke, pe = trajectory.kinetic_energy, trajectory.potential_energy
    assert _has_line(ax_e, t, ke) and _has_line(ax_e, t, ke + pe)
    # The strokes as horizontal lines on the leg-length panel.
    lo, hi = robot.stroke[0]
    flat = {float(y[0]) for x, y in _line_data(ax_q) if len(y) == 2 and y[0] == y[1]}
    assert {float(lo), float(hi)} <= flat
    assert ax_path.get_title() == "simulation: path"


def test_run_writes_a_png_and_takes_a_title(clik3, tmp_path):
    path = tmp_path / "c.png"
    fig = rpr3.plot.run(clik3, str(path), title="mine")
    assert path.read_bytes()[:8] == PNG_MAGIC
    assert fig.axes[0].get_title().startswith("mine")


def test_the_command_draws_its_pictures_with_plot_run(monkeypatch, tmp_path):
    """One home for the run picture: ``rpr3 run`` (scenario and run file) calls plot.run."""
    import rpr3.__main__ as cli

    calls = []
    real = rpr3.plot.run

    def spy(result, path=None, **kw):
        calls.append((type(result).__name__, pathlib.Path(path).name))
        return real(result, path, **kw)

    monkeypatch.setattr(rpr3.plot, "run", spy)
    stem = "clik-test1-duration0.2"
    files = cli._write_outputs(
        rpr3.run_scenario("clik-test1", duration=0.2), rpr3.Robot.reference(), tmp_path, stem
    )
    assert files == [f"{stem}.png", f"{stem}.mcap"]
    # rpr3 demo --animate: each run's GIF beside its PNG, named in the summary's files.
    files = cli._write_outputs(
        rpr3.run_scenario("clik-test1", duration=0.2), rpr3.Robot.reference(), tmp_path, "a", "gif"
    )
    assert files == ["a.png", "a.mcap", "a.gif"]
    assert (tmp_path / "a.gif").read_bytes()[:6] == b"GIF89a"
    from rpr3._runfile import write_outputs

    write_outputs(rpr3.load_run(RUN_FILE), rpr3.load_run(RUN_FILE).run(), tmp_path)
    assert calls == [
        ("ScenarioResult", f"{stem}.png"),
        ("ScenarioResult", "a.png"),
        ("ScenarioResult", "asymmetric-waypoints.png"),
    ]


# --- rpr3.plot.animate ---------------------------------------------------------------------


def test_animate_writes_a_small_gif_of_clik_test3(clik3, tmp_path):
    from PIL import Image

    path = tmp_path / "clik-test3.gif"
    anim = rpr3.plot.animate(clik3, str(path))
    size = path.stat().st_size
    assert 0 < size <= 2 * 1024 * 1024, f"{size} bytes"
    # Real time at 20 fps: ceil(4.048 s * 20) + 1 frames from the first sample to the last.
    expected = math.ceil((clik3.t[-1] - clik3.t[0]) * 20) + 1
    assert expected == 82
    with Image.open(path) as im:
        assert im.format == "GIF"
        assert im.n_frames == expected
        assert im.size == (448, 416)
        assert im.info["duration"] == 50  # ms: 20 fps
        im.seek(0)
        first = np.asarray(im.convert("RGB"), dtype=int)
        im.seek(im.n_frames - 1)
        last = np.asarray(im.convert("RGB"), dtype=int)
    # The platform has turned by 1.05 rad between them: many pixels change.
    assert (np.abs(first - last).sum(axis=2) > 0).mean() > 0.005
    from matplotlib.animation import FuncAnimation

    assert isinstance(anim, FuncAnimation)


def test_animate_frames_by_every_duration_and_cap(clik_result, trajectory, tmp_path):
    from PIL import Image
    from rpr3.plot import _frame_indices

    t = clik_result.t  # 2001 samples over 2 s
    n = len(t)
    idx = _frame_indices(t, 20.0, 250, None, 240)
    assert idx.tolist() == list(range(0, n, 250))  # the last sample is one of them
    idx = _frame_indices(t, 20.0, 300, None, 240)
    assert idx.tolist() == [*range(0, n, 300), n - 1]  # the last sample added
    idx = _frame_indices(t, 10.0, None, 0.5, 240)
    assert idx.tolist() == [0, 500, 1000, 1500, 2000]  # 0.5 s at 10 fps, over the run
    assert len(_frame_indices(t, 20.0, None, None, 240)) == 41  # real time, both ends
    assert _frame_indices(t, 20.0, None, None, 6).tolist() == [0, 400, 800, 1200, 1600, 2000]
    assert len(_frame_indices(trajectory.t, 5.0, None, None, 240)) == 6  # 1 s at 5 fps
    # The file holds those frames, at 1/fps each.
    path = tmp_path / "a.gif"
    rpr3.plot.animate(clik_result, str(path), every=250, fps=10)
    with Image.open(path) as im:
        assert im.n_frames == len(range(0, n, 250))
        assert im.info["duration"] == 100


def test_animate_without_a_path_returns_the_animation(control, robot, tmp_path):
    anim = rpr3.plot.animate(control, robot=robot, every=1000)
    anim.save(str(tmp_path / "again.gif"), writer="pillow")
    from PIL import Image

    with Image.open(tmp_path / "again.gif") as im:
        assert im.n_frames == len(range(0, len(control), 1000))


def test_animate_mp4_needs_ffmpeg(clik_result, tmp_path):
    from matplotlib import animation

    path = tmp_path / "a.mp4"
    if animation.writers.is_available("ffmpeg"):
        rpr3.plot.animate(clik_result, str(path), every=200)
        assert path.stat().st_size > 0
    else:
        with pytest.raises(FileNotFoundError, match="'ffmpeg' animation writer"):
            rpr3.plot.animate(clik_result, str(path))
        assert not path.exists()


# --- the command's --animate -----------------------------------------------------------------


def test_the_command_writes_the_animation_next_to_the_picture(tmp_path):
    from PIL import Image

    p = rpr3_cli(
        "run", "clik-test1", "--duration", "1", "--out", tmp_path, "--animate", timeout=120
    )
    # The run's own exit status (1 s of CLIK has not reached the target yet: its verdict's).
    expected = getattr(rpr3.run_scenario("clik-test1", duration=1.0), "exit_code", 0)
    assert p.returncode == expected, p.stderr
    stem = "clik-test1-duration1.0"
    assert f"{stem}.gif" in p.stdout
    assert sorted(f.name for f in tmp_path.iterdir()) == [
        f"{stem}.gif",
        f"{stem}.mcap",
        f"{stem}.png",
    ]
    with Image.open(tmp_path / f"{stem}.gif") as im:
        assert im.n_frames == 21  # 1 s at 20 fps, both ends


def test_a_run_files_animation_goes_next_to_its_picture(tmp_path):
    import rpr3.__main__ as cli
    from PIL import Image

    text = (ROOT / "examples" / "runs" / "clik-test1.toml").read_text()
    robot = (ROOT / "examples" / "robots" / "reference.toml").as_posix()
    text = text.replace('robot = "../robots/reference.toml"', f'robot = "{robot}"')
    text = text.replace("duration = 10.0", "duration = 0.5")
    text = text.replace('picture = "clik-test1.png"', 'picture = "short.png"')
    path = tmp_path / "short.toml"
    path.write_text(text)
    out = tmp_path / "out"
    status = cli.main(["run", str(path), "--out", str(out), "--animate"])
    assert status == getattr(rpr3.load_run(path).run(), "exit_code", 0)
    assert (out / "short.png").read_bytes()[:8] == PNG_MAGIC  # the file's picture, and beside it
    with Image.open(out / "short.gif") as im:
        assert im.n_frames == 11  # 0.5 s at 20 fps, both ends


def test_the_commands_animate_option(capsys, tmp_path):
    import rpr3.__main__ as cli

    parser = cli.build_parser()
    assert parser.parse_args(["run", "clik-test1", "--animate"]).animate == "gif"
    assert parser.parse_args(["run", "clik-test1", "--animate", "mp4"]).animate == "mp4"
    assert parser.parse_args(["run", "clik-test1"]).animate is None
    assert parser.parse_args(["demo", "--animate"]).animate == "gif"
    with pytest.raises(SystemExit) as e:
        parser.parse_args(["run", "clik-test1", "--animate", "avi"])
    assert e.value.code == 2 and "--animate" in capsys.readouterr().err
    from matplotlib import animation

    if animation.writers.is_available("ffmpeg"):
        return
    # MP4 without ffmpeg: refused before the run, naming the option (exit status 1).
    for argv in (["run", "clik-test1"], ["run", str(RUN_FILE)], ["demo"]):
        assert cli.main([*argv, "--animate", "mp4", "--out", str(tmp_path)]) == 1
        err = capsys.readouterr().err
        assert "--animate mp4" in err and "ffmpeg" in err, err
    assert list(tmp_path.iterdir()) == []


# --- errors ----------------------------------------------------------------------------------


@pytest.mark.parametrize("fn", [rpr3.plot.run, rpr3.plot.animate])
@pytest.mark.parametrize("bad", [None, {"t": np.arange(3.0)}, np.zeros((3, 3)), "clik-test3"])
def test_a_result_that_is_not_a_run_result_is_a_type_error(fn, bad):
    with pytest.raises(TypeError, match="^result must be a run result"):
        fn(bad)


@pytest.mark.parametrize("fn", [rpr3.plot.run, rpr3.plot.animate])
def test_a_robot_that_is_not_a_robot_is_a_type_error(fn, clik_result):
    with pytest.raises(TypeError, match="^robot must be an rpr3.Robot"):
        fn(clik_result, robot="reference")


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"fps": 0}, "^fps must be in"),
        ({"fps": math.nan}, "^fps must be in"),
        ({"fps": 1000}, "^fps must be in"),
        ({"every": 0}, "^every must be in"),
        ({"duration": -1.0}, "^duration must be in"),
        ({"max_frames": 1}, "^max_frames must be in 2..3000"),
        ({"max_frames": 3001}, "^max_frames must be in 2..3000"),
        ({"dpi": 301}, "^dpi must be in"),
        ({"dpi": 0}, "^dpi must be in"),
        ({"every": 10, "duration": 1.0}, "^every, duration: give one"),
        ({"every": 1}, "^every: 1 gives 2001 frames"),
        ({"duration": 100.0}, "^duration: 100 s at 20 fps is 2000 frames"),
        ({"path": "run.png"}, "^path must end in .gif or .mp4"),
    ],
)
def test_bad_options_are_value_errors_naming_them(clik_result, kw, match):
    with pytest.raises(ValueError, match=match):
        rpr3.plot.animate(clik_result, **kw)


@pytest.mark.parametrize("kw", [{"fps": "fast"}, {"every": 2.5}, {"max_frames": True}])
def test_options_that_are_not_numbers_are_type_errors(clik_result, kw):
    name = next(iter(kw))
    with pytest.raises(TypeError, match=f"^{name} must be"):
        rpr3.plot.animate(clik_result, **kw)


def test_unwritable_paths_are_os_errors_before_drawing(clik3, tmp_path):
    missing = tmp_path / "no-such-folder"
    with pytest.raises(OSError):
        rpr3.plot.run(clik3, str(missing / "a.png"))
    with pytest.raises(OSError):
        rpr3.plot.animate(clik3, str(missing / "a.gif"))
    (tmp_path / "dir.gif").mkdir()
    with pytest.raises(OSError):
        rpr3.plot.animate(clik3, str(tmp_path / "dir.gif"))
    assert not missing.exists()


def test_without_matplotlib_both_raise_import_error(monkeypatch, clik3):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    for fn in (rpr3.plot.run, rpr3.plot.animate):
        with pytest.raises(ImportError, match="rpr3.plot needs matplotlib"):
            fn(clik3)
