"""MCAP logs checked with real readers.

- Structure: the PyPI ``mcap`` reader, CRCs validated, through the summary and its indexes
  (seeking) and linearly; statistics and message indexes agree with the messages.
- Foxglove: every ``foxglove.*`` message decoded with the protobuf descriptor in its schema
  record and validated against Foxglove's published JSON Schemas (npm ``@foxglove/schemas``,
  with ajv, in ``tests/js/validate.js``); every JSON signal against its own JSON Schema, which
  Foxglove's JSON Schema reader must accept.
- One clock, frames connected through ``/tf`` before any entity uses them.
- The signals read back (``rpr3.read_log`` and, independently, JSON-decoded from the PyPI
  reader) equal the result in memory, bit for bit.
- A logging process killed half-way leaves a file whose finished chunks are read back.
"""

from __future__ import annotations

import base64
import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import rpr3
from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader, SeekingReader, make_reader

ROOT = pathlib.Path(__file__).resolve().parents[2]
JS = ROOT / "tests" / "js"


@pytest.fixture(scope="session")
def node() -> str:
    """node with tests/js's packages installed (npm install into tests/js, once)."""
    node, npm = shutil.which("node"), shutil.which("npm")
    if not (node and npm):
        if os.environ.get("CI"):
            pytest.fail("node and npm are needed to validate the logs against Foxglove's schemas")
        pytest.skip("node/npm not installed")
    if not (JS / "node_modules" / "@foxglove" / "schemas").is_dir():
        subprocess.run(
            [npm, "install", "--prefix", str(JS), "--no-audit", "--no-fund", "--loglevel=error"],
            check=True,
            timeout=600,
        )
    return node


@pytest.fixture(scope="session")
def logs(tmp_path_factory) -> dict[str, tuple[pathlib.Path, object]]:
    """A log of every kind of run, with the result it was written from."""
    d = tmp_path_factory.mktemp("logs")
    robot = rpr3.Robot.reference()
    out: dict[str, tuple[pathlib.Path, object]] = {}

    ctrl = rpr3.OperationalComputedTorque(
        robot, rpr3.Reference.report("control-test2"), kp=20.0, kv=10.0
    )
    tr = rpr3.simulate(robot, robot.home_pose, [0, 0, 0], ctrl, duration=1.5, hold=True)
    out["trajectory"] = (d / "trajectory.mcap", tr)
    tr.to_mcap(d / "trajectory.mcap", robot)

    kkt = rpr3.simulate(
        robot, robot.home_pose, [1.0, -0.5, 0.1], [2.0, -1.0, 0.5], duration=0.5, form="kkt"
    )
    out["kkt"] = (d / "kkt.mcap", kkt)
    kkt.to_mcap(str(d / "kkt.mcap"), compression="zstd")

    streamed = rpr3.simulate(
        robot, robot.home_pose, [0, 0, 0], ctrl, duration=1.0, hold=True, log=d / "streamed.mcap"
    )
    out["streamed"] = (d / "streamed.mcap", streamed)

    run = rpr3.clik(
        robot, rpr3.Reference.report("clik-test3"), law="inverse", gain=20.0, duration=6.0
    )
    assert run.outcome == "singular"
    out["clik"] = (d / "clik.mcap", run)
    run.to_mcap(d / "clik.mcap")

    res = rpr3.run_scenario("control-operational-test2-limited", duration=1.0)
    out["limited"] = (d / "limited.mcap", res)
    res.to_mcap(d / "limited.mcap")

    with rpr3.Logger(d / "python.mcap", robot, metres_per_unit=0.02) as log:
        for k in range(50):
            x = robot.home_pose + np.array([0.1 * k, 0.0, 0.01 * k])
            force = [1.0, float("nan") if k == 10 else 2.0, 3.0]
            log.log(k * 0.02, x, force=force, reference=robot.home_pose)
        log.event(0.98, "a note from Python", "warning")
        log.outcome("completed")
    out["python"] = (d / "python.mcap", None)
    return out


def messages(path: pathlib.Path):
    with open(path, "rb") as f:
        yield from make_reader(f, validate_crcs=True).iter_messages(log_time_order=False)


def test_structure_summary_indexes_and_crcs(logs):
    for name, (path, _) in logs.items():
        with open(path, "rb") as f:
            reader = make_reader(f, validate_crcs=True)
            assert isinstance(reader, SeekingReader)
            summary = reader.get_summary()
            assert summary is not None and summary.statistics is not None, name
            stats = summary.statistics
            assert stats.chunk_count == len(summary.chunk_indexes) > 0, name
            assert stats.channel_count == len(summary.channels) and stats.schema_count == len(
                summary.schemas
            )
            indexed = list(reader.iter_messages())  # through the chunk indexes
            assert len(indexed) == stats.message_count, name
            counts: dict[int, int] = {}
            for _, channel, _ in indexed:
                counts[channel.id] = counts.get(channel.id, 0) + 1
            assert counts == dict(stats.channel_message_counts), name
            for ci in summary.chunk_indexes:
                assert ci.compression in ("lz4", "zstd") and ci.message_index_offsets, name
            meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
            assert meta["rpr3"]["frames"].startswith("world -> base -> platform")
            assert "steps" in meta["rpr3.run"]
        with open(path, "rb") as f:  # linearly, every record's CRC checked, to the footer
            linear = list(NonSeekingReader(f, validate_crcs=True).iter_messages())
        assert len(linear) == stats.message_count, name


def test_one_clock_and_sequences(logs):
    for name, (path, _) in logs.items():
        seq: dict[int, int] = {}
        last = -1
        for _, channel, msg in messages(path):
            assert msg.log_time == msg.publish_time, name
            assert msg.log_time >= last, f"{name}: messages out of time order"
            last = msg.log_time
            assert msg.sequence == seq.get(channel.id, 0) + 1
            seq[channel.id] = msg.sequence
            if channel.topic == "/rpr/platform":
                t = json.loads(msg.data)["t"]
                assert round(t * 1e9) == msg.log_time, name


def run_validator(node: str, logs, tmp_path) -> dict:
    schemas: dict[str, dict] = {}
    msgs = []
    for name, (path, _) in logs.items():
        for schema, channel, msg in messages(path):
            sid = f"{name}:{schema.id}"
            schemas.setdefault(
                sid,
                {
                    "name": schema.name,
                    "encoding": schema.encoding,
                    "data": base64.b64encode(schema.data).decode(),
                },
            )
            msgs.append(
                {
                    "log": name,
                    "topic": channel.topic,
                    "schema": sid,
                    "encoding": channel.message_encoding,
                    "log_time": msg.log_time,
                    "data": base64.b64encode(msg.data).decode(),
                }
            )
    src = tmp_path / "messages.json"
    src.write_text(json.dumps({"schemas": schemas, "messages": msgs}))
    proc = subprocess.run(
        [node, str(JS / "validate.js"), str(src)], capture_output=True, text=True, timeout=600
    )
    report = json.loads(proc.stdout) if proc.stdout else {"errors": [proc.stderr]}
    report["total"] = len(msgs)
    return report


@pytest.fixture(scope="session")
def validation(node, logs, tmp_path_factory) -> dict:
    return run_validator(node, logs, tmp_path_factory.mktemp("js"))


def test_every_message_validates_against_foxglove_and_own_schemas(validation):
    assert validation["errors"] == []
    checked = validation["checked"]
    assert sum(checked.values()) == validation["total"]  # every message, none skipped
    for schema in (
        "foxglove.FrameTransforms",
        "foxglove.SceneUpdate",
        "foxglove.Log",
        "rpr3.Platform",
        "rpr3.Legs",
        "rpr3.Jacobian",
    ):
        assert checked.get(schema, 0) > 0, schema
    for schema in (
        "rpr3.Platform",
        "rpr3.Reference",
        "rpr3.Legs",
        "rpr3.Error",
        "rpr3.Jacobian",
        "rpr3.Dynamics",
        "rpr3.Limits",
    ):
        assert schema in validation["schemas_ok"], (
            f"{schema}: not readable by Foxglove's JSON Schema reader"
        )


def test_frames_are_connected_through_tf_before_use(validation, logs):
    by_log: dict[str, list] = {}
    for log, t, kind, a, b in validation["frames"]:
        by_log.setdefault(log, []).append((t, kind, a, b))
    for name in logs:
        known = {"world"}
        entities = set()
        for t, kind, a, b in by_log[name]:  # file order = time order
            if kind == "tf":
                assert a in known, f"{name}: transform {a} -> {b} at {t} before {a} is connected"
                known.add(b)
            else:
                assert a in known, f"{name}: entity {b} in frame {a} at {t} before /tf connects it"
                entities.add(b)
        assert {"base", "platform"} <= known
        assert {"base", "leg1", "leg2", "leg3", "platform"} <= entities, name


def read_back_equal(log, result, names: str) -> None:
    """Each signal of ``names`` (space-separated) read back from the log equals the result's,
    bit for bit."""
    for name in names.split():
        assert np.array_equal(log[name], getattr(result, name)), name


def test_signals_read_back_equal_the_result(logs):
    path, tr = logs["trajectory"]
    log = rpr3.read_log(path)
    assert log.complete and log.stopped is None and len(log) == len(tr)
    read_back_equal(
        log,
        tr,
        "t pose velocity acceleration leg_lengths leg_rates base_angles platform_angles force "
        "reactions det_jacobian kinetic_energy potential_energy closure_residual",
    )
    assert ((0 < log["conditioning"]) & (log["conditioning"] <= 1)).all()
    # Independently: the JSON decoded from the PyPI reader.
    legs = [json.loads(m.data) for _, c, m in messages(path) if c.topic == "/rpr/legs"]
    assert np.array_equal(np.array([m["length"] for m in legs]), tr.leg_lengths)
    assert np.array_equal(
        np.array([[[r["x"], r["y"]] for r in m["reaction"]] for m in legs]), tr.reactions
    )

    path, kkt = logs["kkt"]
    log = rpr3.read_log(path)
    assert np.array_equal(log["closure_residual"], kkt.closure_residual) and np.array_equal(
        log["pose"], kkt.pose
    )

    path, run = logs["clik"]
    log = rpr3.read_log(path)
    read_back_equal(
        log, run, "t reference pose joint_reference joint_error pose_error det_jacobian"
    )
    assert "force" not in log and "kinetic_energy" not in log
    levels = [level for _, level, _ in log.events]
    messages_ = [m for _, _, m in log.events]
    assert any(m.startswith("near a singularity") for m in messages_)
    assert levels[-1] == "error" and messages_[-1].startswith("singular J_A")

    path, res = logs["limited"]
    log = rpr3.read_log(path)
    read_back_equal(
        log, res, "t reference pose pose_error joint_error leg_lengths det_jacobian force"
    )
    assert np.array_equal(log["force_active"], res.limits["force_active"])
    assert np.array_equal(log["force_unconstrained"], res.limits["unconstrained"])
    assert any(m.startswith("force limit active") for _, _, m in log.events)
    assert log.metadata["rpr3.run"]["outcome"] == "completed"


def test_streaming_during_simulate_equals_the_result(logs, tmp_path):
    path, tr = logs["streamed"]
    log = rpr3.read_log(path)
    whole = tmp_path / "whole.mcap"
    tr.to_mcap(whole)
    again = rpr3.read_log(whole)
    assert log.keys() == again.keys()
    for k in log.keys():
        assert np.array_equal(log[k], again[k], equal_nan=True), k
    assert log.events == again.events == [(1.0, "info", "completed")]
    # Into a Logger of one's own, two runs back to back.
    robot = rpr3.Robot.reference()
    with rpr3.Logger(tmp_path / "two.mcap") as lg:
        a = rpr3.simulate(robot, robot.home_pose, [0, 0, 0], [1.0, 0.0, 0.0], duration=0.2, log=lg)
        assert lg.steps == len(a)
    assert len(rpr3.read_log(tmp_path / "two.mcap")) == len(a)


def test_compact_logs_hold_the_signals_of_full_ones_value_by_value(logs, tmp_path):
    """The default log (zstd chunks, the scene at 60 Hz), lz4 and the old behaviour (every
    step, uncompressed): the same signals, value by value and bit for bit, the same events; the
    scene at its rate, ending at the last step."""
    for kind in ("trajectory", "clik", "limited"):
        _, run = logs[kind]
        run.to_mcap(tmp_path / f"{kind}-full.mcap", compression="none", scene_rate=None)
        full = rpr3.read_log(tmp_path / f"{kind}-full.mcap")
        for compression in ("zstd", "lz4"):
            path = tmp_path / f"{kind}-{compression}.mcap"
            run.to_mcap(path, compression=compression)
            back = rpr3.read_log(path)
            assert back.keys() == full.keys(), kind
            for k in full.keys():
                a, b = np.asarray(back[k]), np.asarray(full[k])
                assert a.shape == b.shape and a.dtype == b.dtype, (kind, k)
                assert (a.view(np.uint8) == b.view(np.uint8)).all(), (kind, k)
            assert back.events == full.events and back.metadata == full.metadata
            with open(path, "rb") as f:
                summary = make_reader(f).get_summary()
            assert summary is not None
            assert {c.compression for c in summary.chunk_indexes} == {compression}
            topics = dict(back.topics)
            assert topics.pop("/tf") == topics.pop("/scene/mechanism")
            full_topics = dict(full.topics)
            assert full_topics.pop("/tf") == full_topics.pop("/scene/mechanism") == len(full)
            assert topics == full_topics, kind
            assert path.stat().st_size * 3 < (tmp_path / f"{kind}-full.mcap").stat().st_size
        # The scene: at most 60 updates a second of run time, each change of the drawing, and
        # the last step.
        tf = [m.log_time for _, c, m in messages(path) if c.topic == "/tf"]
        assert tf[-1] == round(full.t[-1] * 1e9), kind
        assert len(tf) <= 60 * full.t[-1] + 1 + 40, (kind, len(tf))
    with open(tmp_path / "trajectory-full.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and {c.compression for c in summary.chunk_indexes} == {""}
    # The same from rpr3.Logger.
    robot = rpr3.Robot.reference()
    for kw in ({}, {"compression": "none", "scene_rate": None}, {"scene_rate": 10.0}):
        with rpr3.Logger(tmp_path / "lg.mcap", robot, **kw) as lg:
            for k in range(100):
                lg.log(k * 1e-3, robot.home_pose + [0.01 * k, 0.0, 0.0])
        tf = [m.log_time for _, c, m in messages(tmp_path / "lg.mcap") if c.topic == "/tf"]
        rate = kw.get("scene_rate", 60.0)
        expected = (
            list(range(0, 100_000_000, 1_000_000))
            if rate is None
            else sorted(
                {
                    k * 1_000_000
                    for k in range(100)
                    if k == 0 or int(k * rate / 1000) != int((k - 1) * rate / 1000)
                }
                | {99_000_000}
            )
        )
        assert tf == expected, kw
    for bad in (0.0, -60.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="scene_rate"):
            rpr3.Logger(tmp_path / "bad.mcap", robot, scene_rate=bad)


def test_a_failed_simulation_logs_its_outcome(tmp_path):
    robot = rpr3.Robot.reference()
    with pytest.raises(rpr3.WorkspaceError) as e:
        rpr3.simulate(
            robot,
            robot.home_pose,
            [0, 0, 0],
            [50.0, -20.0, -20.0],
            duration=10.0,
            log=tmp_path / "out.mcap",
        )
    log = rpr3.read_log(tmp_path / "out.mcap")
    assert log.complete and len(log) == len(e.value.trajectory)
    t, level, msg = log.events[-1]
    assert level == "error" and msg.startswith("left the workspace")


def test_python_logger_flags_non_finite_values(logs):
    path, _ = logs["python"]
    log = rpr3.read_log(path)
    assert len(log) == 50 and log.metadata["rpr3"]["metres_per_unit"] == "0.02"
    f = log["force"]
    assert np.isnan(f[10]).all() and np.array_equal(f[11], [1.0, 2.0, 3.0])
    assert np.allclose(log["pose_error"], rpr3.Robot.reference().home_pose - log["pose"])
    notes = [(lvl, m) for _, lvl, m in log.events]
    assert ("warning", "a note from Python") in notes
    assert any(m.startswith("/rpr/legs.force is not finite") for _, m in notes)
    nonfinite = [json.loads(m.data) for _, c, m in messages(path) if c.topic == "/rpr/legs"][10]
    assert nonfinite["nonfinite"] == ["force"] and "force" not in nonfinite


KILLED = """
import sys, rpr3
robot = rpr3.Robot.reference()
rpr3.simulate(robot, robot.home_pose, [0.3, 0.1, 0.0], [0.0, 0.0, 0.0], duration=600.0, log=sys.argv[1])
"""


def test_a_killed_logging_process_leaves_a_readable_log(tmp_path):
    path = tmp_path / "killed.mcap"
    proc = subprocess.Popen([sys.executable, "-c", KILLED, str(path)])
    try:
        deadline = time.monotonic() + 60
        while not (path.exists() and path.stat().st_size > 3_000_000):
            assert proc.poll() is None, "the logging process ended before it was killed"
            assert time.monotonic() < deadline, "the log did not grow"
            time.sleep(0.02)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    log = rpr3.read_log(path)
    assert not log.complete and log.stopped
    n = len(log)
    assert n > 1000
    assert np.allclose(np.diff(log.t), 1e-3)
    # What was recovered is what the run computed: the same run, as long, in memory.
    robot = rpr3.Robot.reference()
    tr = rpr3.simulate(robot, robot.home_pose, [0.3, 0.1, 0.0], [0.0, 0.0, 0.0], duration=log.t[-1])
    assert np.array_equal(log["pose"], tr.pose) and np.array_equal(
        log["leg_lengths"], tr.leg_lengths
    )
    # The PyPI reader recovers the same messages, then stops at the cut (the chunk being
    # written when the process died, its length not yet filled in).
    got = 0
    with open(path, "rb") as f:
        with pytest.raises(McapError):
            for _ in NonSeekingReader(f, validate_crcs=True).iter_messages(log_time_order=False):
                got += 1
    assert got == sum(log.topics.values())


def test_errors_are_typed(tmp_path, logs):
    robot = rpr3.Robot.reference()
    _, tr = logs["trajectory"]
    with pytest.raises(ValueError, match="compression"):
        tr.to_mcap(tmp_path / "a.mcap", compression="gzip")
    with pytest.raises(ValueError, match="metres_per_unit"):
        tr.to_mcap(tmp_path / "a.mcap", metres_per_unit=-1.0)
    other = rpr3.Robot(platform=[[0.0, -8.0], [7.0, 4.0], [-7.0, 4.0]])
    with pytest.raises(ValueError, match="robot"):
        tr.to_mcap(tmp_path / "a.mcap", other)
    with pytest.raises(FileNotFoundError):
        rpr3.read_log(tmp_path / "missing.mcap")
    with pytest.raises(IsADirectoryError):
        tr.to_mcap(tmp_path)
    (tmp_path / "junk.mcap").write_bytes(b"junk" * 10)
    with pytest.raises(rpr3.LogError):
        rpr3.read_log(tmp_path / "junk.mcap")
    assert issubclass(rpr3.LogError, rpr3.Error)
    lg = rpr3.Logger(tmp_path / "b.mcap")
    lg.log(1.0, robot.home_pose)
    with pytest.raises(ValueError, match="earlier"):
        lg.log(0.5, robot.home_pose)
    with pytest.raises(ValueError, match="shape"):
        lg.log(2.0, [1.0, 2.0])
    with pytest.raises(ValueError, match="level"):
        lg.event(2.0, "x", "loud")
    assert lg.close()["steps"] == 1
    with pytest.raises(ValueError, match="closed"):
        lg.log(3.0, robot.home_pose)
    with pytest.raises(ValueError, match="log"):
        rpr3.simulate(robot, robot.home_pose, [0, 0, 0], duration=0.01, log=42)
    with rpr3.Logger(tmp_path / "c.mcap", other) as lg:
        with pytest.raises(ValueError, match="another robot"):
            rpr3.simulate(robot, robot.home_pose, [0, 0, 0], duration=0.01, log=lg)


# The shipped layouts, and the log each is for (its kind of run).
LAYOUT_FOR = {
    "rpr3-clik.json": "clik",
    "rpr3-control.json": "limited",
    "rpr3-simulation.json": "trajectory",
}


@pytest.mark.parametrize("name", sorted(LAYOUT_FOR))
def test_each_layout_shows_what_its_logs_hold(logs, name):
    assert sorted(p.name for p in (ROOT / "foxglove").glob("*.json")) == sorted(LAYOUT_FOR)
    layout = json.loads((ROOT / "foxglove" / name).read_text())
    configs = layout["configById"]
    panels = [k.split("!")[0] for k in configs]
    # Foxglove 1.48's panel types (its log panel is RosOut); tests/python/test_foxglove.py
    # opens each layout in a real Foxglove.
    assert set(panels) <= {"3D", "RosOut", "Plot"} and "3D" in panels and "RosOut" in panels
    assert (
        configs[next(k for k in configs if k.startswith("RosOut!"))]["topicToRender"]
        == "/rpr/events"
    )
    # Every plotted path names a topic and a field of the logs' JSON Schemas, and the log of
    # the kind of run the layout is for has messages on it (no empty plot).
    fields: dict[str, dict] = {}
    for _name, (path, _) in logs.items():
        for schema, channel, _ in messages(path):
            if channel.message_encoding == "json":
                fields.setdefault(channel.topic, json.loads(schema.data)["properties"])
    held = {c.topic for _, c, _ in messages(logs[LAYOUT_FOR[name]][0])}
    plotted = [p["value"] for k, c in configs.items() if k.startswith("Plot!") for p in c["paths"]]
    for value in plotted:
        topic, _, rest = value.partition(".")
        key = rest.split(".")[0].split("[")[0]
        assert topic in fields and key in fields[topic], value
        assert topic in held, f"{name}: {value} is empty on a {LAYOUT_FOR[name]} log"
    for k, c in configs.items():
        if k.startswith("Plot!"):
            assert c["foxglovePanelTitle"] and c["legendDisplay"] in ("left", "none"), k
            labels = [p["label"] for p in c["paths"]]
            assert len(set(labels)) == len(labels) and c["foxglovePanelTitle"] not in labels
    three_d = next(c for k, c in configs.items() if k.startswith("3D!"))
    assert three_d["followTf"] == "world"
    assert (
        three_d["topics"]["/scene/mechanism"]["visible"]
        and three_d["topics"]["/scene/base"]["visible"]
    )
    # Frame labels a few cm high (the platform is about 10 cm across at the default scale).
    assert three_d["scene"]["transforms"]["labelSize"] <= 0.03
    # The camera frames the reference design at the default scale (base 1 m wide).
    assert 0.5 < three_d["cameraState"]["distance"] < 5
