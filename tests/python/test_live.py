"""The live view tested as Foxglove meets it: a real WebSocket client (npm
``@foxglove/ws-protocol``'s ``FoxgloveClient``, ``tests/render/live_client.js``) connects to
``rpr3.LiveServer``, subscribes to every channel, decodes every message with the advertised
schema, and what it received equals, message for message and byte for byte, the log of the
same run (``simulate(log=..., live=...)`` writes both). The pacing to wall time is measured.
"""

from __future__ import annotations

import base64
import json
import os
import pathlib
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest
import rpr3
from cli_runner import rpr3_cli
from mcap.reader import make_reader

ROOT = pathlib.Path(__file__).resolve().parents[2]
RENDER = ROOT / "tests" / "render"


@pytest.fixture(scope="module")
def node() -> str:
    """node with tests/render's and tests/js's packages (tests/render/setup.sh installs them)."""
    node = shutil.which("node")
    ready = (RENDER / "node_modules" / "@foxglove" / "ws-protocol").is_dir() and (
        ROOT / "tests" / "js" / "node_modules" / "protobufjs"
    ).is_dir()
    if node and not ready and shutil.which("npm"):
        subprocess.run(["bash", str(RENDER / "setup.sh")], check=True, timeout=900)
        ready = True
    if not (node and ready):
        if os.environ.get("CI"):
            pytest.fail("node and tests/render's packages are needed for the live-view client")
        pytest.skip("node or tests/render/node_modules missing (bash tests/render/setup.sh)")
    return node


def log_messages(path: pathlib.Path) -> dict[str, list[tuple[int, bytes]]]:
    """Per topic, (log time, bytes) of every message, read by the PyPI mcap reader."""
    out: dict[str, list[tuple[int, bytes]]] = {}
    with open(path, "rb") as f:
        for _schema, channel, m in make_reader(f).iter_messages():
            out.setdefault(channel.topic, []).append((m.log_time, bytes(m.data)))
    return out


def serve_to_client(node: str, tmp_path: pathlib.Path, run, speed: float = 4.0):
    """Start a server and the client, wait for its subscriptions, ``run(server)``, close;
    returns (what ``run`` returned, the client's report, wall seconds of ``run``)."""
    out = tmp_path / "client.json"
    with rpr3.LiveServer(0, speed=speed) as server:
        assert server.url.startswith("ws://127.0.0.1:") and server.port > 0
        client = subprocess.Popen(
            [node, str(RENDER / "live_client.js"), server.url, str(out), "--timeout", "120"]
        )
        try:
            assert server.wait_for_client(timeout=30.0, settle=0.5), "the client subscribed"
            t0 = time.perf_counter()
            result = run(server)
            wall = time.perf_counter() - t0
        finally:
            server.close()
        assert client.wait(timeout=60) == 0
    return result, json.loads(out.read_text()), wall


def test_a_live_simulation_reaches_a_real_client_and_equals_its_log(node, tmp_path):
    robot = rpr3.Robot.reference()
    ctrl = rpr3.OperationalComputedTorque(
        robot, rpr3.Reference.report("control-test2"), kp=20.0, kv=10.0
    )
    path = tmp_path / "live.mcap"
    duration, speed = 0.6, 2.0
    tr, report, wall = serve_to_client(
        node,
        tmp_path,
        lambda server: rpr3.simulate(
            robot,
            robot.home_pose,
            [0, 0, 0],
            ctrl,
            duration=duration,
            hold=True,
            log=path,
            live=server,
        ),
        speed=speed,
    )
    assert report["decodeErrors"] == []
    # Every channel of the logs is advertised, with the logs' schemas and encodings.
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    logged = {
        c.topic: (c.message_encoding, summary.schemas[c.schema_id].name)
        for c in summary.channels.values()
    }
    advertised = {c["topic"]: (c["encoding"], c["schemaName"]) for c in report["channels"]}
    for topic, enc in logged.items():
        assert advertised[topic] == enc, topic
    assert {"/tf", "/scene/base", "/scene/mechanism", "/rpr/events", "/rpr/platform"} <= set(
        advertised
    )
    # What arrived equals the log, message for message, byte for byte, with its times.
    received: dict[str, list[tuple[int, bytes]]] = {}
    for m in report["messages"]:
        received.setdefault(m["topic"], []).append(
            (int(m["timestamp"]), base64.b64decode(m["data"]))
        )
    want = log_messages(path)
    assert set(received) == set(want)
    for topic in want:
        assert received[topic] == want[topic], topic
    assert len(received["/rpr/platform"]) == len(tr) == round(duration / 1e-3) + 1
    # The time broadcast follows the run; the run was paced to wall time at the speed.
    assert report["times"] >= len(tr) // 2
    assert wall >= duration / speed * 0.95, wall
    # The log read back is the run (live does not change what is logged).
    back = rpr3.read_log(path)
    assert np.array_equal(back["leg_lengths"], tr.leg_lengths)


def test_a_finished_run_is_served_live_and_equals_its_log(node, tmp_path):
    robot = rpr3.Robot.reference()
    run = rpr3.run_scenario("clik-test1", robot, law="inverse", duration=0.4)
    path = tmp_path / "clik.mcap"
    run.to_mcap(path, robot)
    stats, report, wall = serve_to_client(
        node, tmp_path, lambda server: rpr3.serve_live(run, server, robot), speed=4.0
    )
    assert stats["steps"] == len(run) and stats["bytes"] == 0
    assert report["decodeErrors"] == []
    received: dict[str, list[tuple[int, bytes]]] = {}
    for m in report["messages"]:
        received.setdefault(m["topic"], []).append(
            (int(m["timestamp"]), base64.b64decode(m["data"]))
        )
    assert received == log_messages(path)
    assert wall >= 0.4 / 4.0 * 0.95


def test_live_arguments_are_checked(tmp_path):
    robot = rpr3.Robot.reference()
    with pytest.raises(ValueError, match="speed"):
        rpr3.LiveServer(0, speed=0.0)
    with pytest.raises(ValueError, match="speed"):
        rpr3.LiveServer(0, speed=float("nan"))
    with pytest.raises(ValueError, match="live must be"):
        rpr3.simulate(robot, robot.home_pose, [0, 0, 0], duration=0.01, live="yes")
    with pytest.raises(ValueError, match="port"):
        rpr3.simulate(robot, robot.home_pose, [0, 0, 0], duration=0.01, live=70000)
    with rpr3.LiveServer(0, speed=float("inf")) as a:
        # The port is taken: a typed error.
        with pytest.raises(rpr3.LogError, match="live view"):
            rpr3.LiveServer(a.port)
        # No client: the run still goes (at infinite speed, at once), and the server is handed
        # back for the next run.
        tr = rpr3.simulate(robot, robot.home_pose, [0, 0, 0], duration=0.05, live=a)
        assert len(tr) == 51 and not a.closed
        assert a.wait_for_client(timeout=0.05) is False
        with pytest.raises(ValueError, match="timeout"):
            a.wait_for_client(timeout=-1.0)
    assert a.closed
    with pytest.raises(ValueError, match="closed"):
        rpr3.simulate(robot, robot.home_pose, [0, 0, 0], duration=0.01, live=a)
    with pytest.raises(ValueError, match="closed"):
        rpr3.serve_live(tr, a)


def test_the_command_line_serves_a_run_live_and_repairs_a_log(tmp_path):
    args = ("--duration", 0.2, "--live", "--port", 0, "--speed", "inf", "--wait", 0)
    p = rpr3_cli("run", "clik-test1", *args, timeout=120)
    # 0.2 s is too short to reach the target: exit status 3 (not reached), served all the same.
    assert p.returncode == 3, p.stderr
    assert "live view on ws://127.0.0.1:" in p.stdout and "served 201 steps" in p.stdout
    log = tmp_path / "whole.mcap"
    rpr3.run_scenario("clik-test1", duration=0.2).to_mcap(log)
    p = rpr3_cli("log", "info", log)
    assert p.returncode == 0 and "201 steps" in p.stdout and "complete" in p.stdout, p.stdout
    (tmp_path / "junk.mcap").write_bytes(b"junk")
    p = rpr3_cli("log", "repair", tmp_path / "junk.mcap")
    assert p.returncode == 1 and "not an MCAP file" in p.stderr, p.stderr


def test_no_client_can_stall_the_command(node, tmp_path):
    """Issue 28.6: ``rpr3 run --live`` with two reading clients, one that subscribes and then
    stops reading (its socket paused, the connection kept open: a backgrounded browser tab) and
    one that leaves half-way. The run keeps its pace, the command exits within 1 s of the run's
    end and says it cut the stalled client off, and the readers get every message at speed 1.
    The run is long enough (8 s, ~7 MB) that the stalled client's socket fills (the kernel keeps
    about 4 MB for a socket that is not read)."""
    duration = 8.0
    command = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "rpr3",
            "run",
            "control-operational-test2",
            "--duration",
            str(duration),
            "--live",
            "--port",
            "0",
            "--speed",
            "1",
            "--wait",
            "30",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )
    peers = None
    try:
        assert command.stdout is not None
        stamped: list[tuple[float, str]] = []
        for line in command.stdout:
            stamped.append((time.perf_counter(), line))
            if line.startswith("waiting up to"):
                break
        url = next(w for _, line in stamped for w in line.split() if w.startswith("ws://"))
        out = tmp_path / "peers.json"
        peers = subprocess.Popen(
            [
                node,
                str(RENDER / "live_peer.js"),
                url.rstrip(":"),
                str(out),
                "read,read,stall,leave",
                "--leave-after",
                "1",
                "--stall-for",
                str(duration + 2.5),
                "--timeout",
                "60",
            ],
            stdout=subprocess.PIPE,
            text=True,
        )
        assert peers.stdout is not None and peers.stdout.readline() == "subscribed\n"
        subscribed = time.perf_counter()
        for line in command.stdout:
            stamped.append((time.perf_counter(), line))
        assert command.wait(timeout=30) == 0, command.stderr.read() if command.stderr else ""
        exited = time.perf_counter()
        assert peers.wait(timeout=30) == 0
    finally:
        for p in (command, peers):
            if p is not None and p.poll() is None:
                p.kill()
    served = next(t for t, line in stamped if line.startswith("served "))
    text = "".join(line for _, line in stamped)
    # Paced to wall time (the wait for the subscriptions to settle first), not held.
    assert duration * 0.95 <= served - subscribed <= duration + 3.0, (served - subscribed, text)
    assert exited - served < 1.0, (exited - served, text)
    assert "1 client had stopped reading and was cut off" in text, text
    reports = json.loads(out.read_text())
    steps = round(duration / 1e-3) + 1
    per_step = ("/rpr/platform", "/rpr/legs", "/rpr/error", "/rpr/reference", "/rpr/jacobian")
    end_ns = str(round(duration * 1e9))
    for r in reports:
        if r["mode"] == "read":
            # Every message, to the last (the run's outcome event included).
            assert r["closedBy"] == "server", r
            for topic in per_step:
                assert r["counts"][topic] == steps, (topic, r["counts"])
                assert r["last"][topic] == end_ns, (topic, r["last"])
            assert r["counts"]["/rpr/events"] >= 1 and r["times"] == steps, r
        elif r["mode"] == "leave":
            assert r["closedBy"] == "self" and 0 < r["counts"]["/rpr/platform"] < steps, r
        else:
            # What the kernel had buffered, then the close: far from the whole run.
            assert r["closedBy"] == "server" and r["counts"].get("/rpr/platform", 0) < steps, r
