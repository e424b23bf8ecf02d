"""rpr3.design on a real Dask LocalCluster of 2 worker processes: sweeps, optimisation and
Monte Carlo equal the serial results bit for bit; a worker killed in the middle of a sweep
is replaced, its chunks rescheduled, and the table is complete and identical; the command
runs on a LocalCluster with its progress bar."""

from __future__ import annotations

import os
import signal
import time

import pytest
from cli_runner import rpr3_cli
from conftest import require

require("pandas")
require("pyarrow")
distributed = require("distributed")

import rpr3  # noqa: E402
import rpr3.design as design  # noqa: E402
from test_design import frames_equal  # noqa: E402

BOUNDS = {
    "base_side": (80.0, 120.0),
    "platform_side": (5.0, 30.0),
    "stroke_min": (20.0, 40.0),
    "stroke_max": (70.0, 110.0),
}
TASK = design.Task(scenario="control-operational-test1", duration=0.5)


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    c = distributed.Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def test_a_sweep_on_the_cluster_equals_the_serial_sweep(client, tmp_path):
    serial = design.sweep(
        design.reference_family, BOUNDS, 256, grid_nodes=21, orientations=[0.0, 0.4]
    )
    seen = []
    with distributed.get_task_stream(client) as stream:
        dist = design.sweep(
            design.reference_family,
            BOUNDS,
            256,
            client=client,
            chunk_size=16,
            grid_nodes=21,
            orientations=[0.0, 0.4],
            progress=lambda d, t: seen.append((d, t)),
            out=tmp_path / "d.parquet",
        )
    frames_equal(dist, serial)
    frames_equal(design.read_parquet(tmp_path / "d.parquet"), serial)
    assert seen[0] == (0, 256) and seen[-1] == (256, 256) and len(seen) == 1 + 256 // 16
    # 16 chunks, on both workers.
    chunks = [t for t in stream.data if t["key"].startswith("rpr3-design-")]
    assert len(chunks) == 16 and len({t["worker"] for t in chunks}) == 2


def test_evaluate_and_monte_carlo_on_the_cluster_equal_the_serial_path(client):
    robots = [design.reference_family({"base_side": 90.0 + k}) for k in range(12)]
    frames_equal(
        design.evaluate(robots, client=client, chunk_size=3, task=TASK),
        design.evaluate(robots, task=TASK),
    )
    r = rpr3.Robot.reference()
    tol = {"platform_mass": 0.1, "base": 0.3}
    a = design.monte_carlo(r, TASK, tol, n=10, seed=2, client=client, chunk_size=2)
    b = design.monte_carlo(r, TASK, tol, n=10, seed=2)
    frames_equal(a.samples, b.samples)
    assert a.quantiles.equals(b.quantiles)


def test_optimize_on_the_cluster_equals_the_serial_search(client):
    kw = dict(
        objectives={"singularity_free_area": "max", "conditioning_mean": "max"},
        pop_size=8,
        n_gen=3,
        seed=5,
        grid_nodes=15,
    )
    a = design.optimize(design.reference_family, BOUNDS, client=client, chunk_size=2, **kw)
    b = design.optimize(design.reference_family, BOUNDS, **kw)
    frames_equal(a.history, b.history)
    frames_equal(a.pareto, b.pareto)


def test_a_worker_killed_mid_sweep_is_replaced_and_the_result_is_identical(client):
    # Chunks heavy enough (a 61×61 grid per orientation) that one is in flight when the kill
    # comes, on an idle machine too.
    settings = dict(grid_nodes=61, task=TASK)
    n = 160
    serial = design.sweep(design.reference_family, BOUNDS, n, **settings)
    pids = client.run(os.getpid)  # worker address -> process id
    killed = []

    def progress(done: int, total: int) -> None:
        # Early (most chunks still to run): kill a worker process that is running a chunk
        # (SIGKILL, no goodbye to the scheduler); if none is busy at this moment, try at the
        # next chunk.
        if not killed and done >= max(1, total // 8):
            busy = [w for w, keys in client.processing().items() if keys and w in pids]
            if busy:
                os.kill(pids[busy[0]], signal.SIGKILL)
                killed.append((pids[busy[0]], done, time.time()))

    dist = design.sweep(
        design.reference_family,
        BOUNDS,
        n,
        client=client,
        chunk_size=4,
        progress=progress,
        **settings,
    )
    assert killed and killed[0][1] < n
    frames_equal(dist, serial)

    # The scheduler took chunks back from the lost worker and ran them again elsewhere.
    def rescheduled(dask_scheduler):
        return sorted(
            {
                t[0]
                for t in dask_scheduler.transition_log
                if str(t[0]).startswith("rpr3-design-")
                and t[1] == "processing"
                and t[2] != "memory"
            }
        )

    again = client.run_on_scheduler(rescheduled)
    assert again, "no chunk was in flight on the killed worker"
    # The nanny started a new worker process in place of the killed one.
    client.wait_for_workers(2, timeout=60)
    after = set(client.run(os.getpid).values())
    assert killed[0][0] not in after and len(after) == 2


def test_the_command_on_a_local_cluster(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(
        "family = 'reference'\nn = 512\n"
        "[parameters]\nbase_side = [80.0, 120.0]\nplatform_side = [5.0, 30.0]\n"
        "stroke_min = [20.0, 40.0]\nstroke_max = [70.0, 110.0]\n"
        "[metrics]\norientations = [0.0, 0.5]\ngrid_nodes = 21\n"
    )
    out = tmp_path / "out"
    t0 = time.perf_counter()
    p = rpr3_cli("design", "sweep", spec, "--out", out, "--workers", 2, timeout=600)
    assert p.returncode == 0, p.stderr
    assert "512/512" in p.stderr, p.stderr[-2000:]
    assert time.perf_counter() - t0 < 600
    df = design.read_parquet(out / "sweep.parquet")
    serial = design.sweep(
        design.reference_family, BOUNDS, 512, orientations=[0.0, 0.5], grid_nodes=21
    )
    frames_equal(df, serial)
    assert (out / "sweep_scatter.png").exists() and "LocalCluster of 2" in (
        out / "summary.md"
    ).read_text()
