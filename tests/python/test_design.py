"""rpr3.design as a user meets it: evaluate → DataFrame, sweeps (Sobol from scipy, grid,
random), Parquet with metadata and resume, NSGA-II, Monte Carlo over tolerances, the
``rpr3 design`` command (serial; the Dask runs are in test_design_dask.py)."""

from __future__ import annotations

import json
import math
import pathlib

import numpy as np
import pytest
from cli_runner import rpr3_cli
from conftest import require

pd = require("pandas")
require("pyarrow")
require("scipy")

import rpr3  # noqa: E402
import rpr3.design as design  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
BOUNDS = {"base_side": (80.0, 120.0), "platform_side": (5.0, 30.0), "stroke_max": (70.0, 110.0)}


def frames_equal(a, b) -> None:
    """Same rows, same columns, same values bit for bit (NaN = NaN, <NA> = <NA>)."""
    assert list(a.columns) == list(b.columns)
    assert len(a) == len(b)
    for c in a.columns:
        x, y = a[c], b[c]
        assert str(x.dtype) == str(y.dtype), c
        if x.dtype == float:
            assert np.array_equal(x.to_numpy(), y.to_numpy(), equal_nan=True), c
            assert np.array_equal(x.to_numpy().view(np.uint64), y.to_numpy().view(np.uint64)), (
                f"{c}: not bit for bit"
            )
        else:
            assert x.isna().equals(y.isna()), c
            assert (x[~x.isna()].to_numpy() == y[~y.isna()].to_numpy()).all(), c


def test_evaluate_returns_a_documented_table():
    robots = [rpr3.Robot.reference(), design.reference_family({"base_side": 110.0})]
    df = design.evaluate(robots, orientations=[0.0, 0.3])
    assert list(df["design"]) == [0, 1]
    for name in design.METRICS:
        assert name in df.columns
        assert df.attrs["metrics"][name]["unit"] == design.METRICS[name].unit
    assert df.attrs["rpr3_version"] == rpr3.__version__
    # The exact area at each orientation (the workspace binding) averaged.
    r = robots[0]
    exact = np.mean([r.workspace(p)["area"] for p in (0.0, 0.3)])
    assert df.loc[0, "workspace_area"] == pytest.approx(exact, rel=1e-12)
    assert df.loc[0, "assembly_modes"] == 2
    assert df["cuspidal"].isna().all() and df["task_peak_force"].isna().all()
    assert str(df["assembly_modes"].dtype) == "Int64" and str(df["cuspidal"].dtype) == "boolean"


def test_conditioning_statistics_match_the_workspace_map():
    r = rpr3.Robot.reference()
    df = design.evaluate([r], grid_nodes=25, quantile=0.2)
    ws = r.workspace(0.0)
    x0, x1, y0, y1 = ws["bounds"]
    m = 0.05 * max(x1 - x0, y1 - y0)
    xs, ys = np.linspace(x0 - m, x1 + m, 25), np.linspace(y0 - m, y1 + m, 25)
    X, Y = np.meshgrid(xs, ys)
    poses = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)
    inside = r.within_strokes(r.inverse_kinematics(poses))
    c = r.conditioning(poses[inside])
    assert df.loc[0, "conditioning_mean"] == pytest.approx(c.mean(), rel=1e-9)
    assert df.loc[0, "conditioning_min"] == pytest.approx(c.min(), rel=1e-9)
    assert df.loc[0, "conditioning_quantile"] == pytest.approx(np.quantile(c, 0.2), rel=1e-9)


def test_task_metrics_match_the_scenario():
    r = rpr3.Robot.reference()
    task = design.Task(scenario="control-operational-test1", duration=1.0)
    df = design.evaluate([r], orientations=[], task=task)
    run = rpr3.run_scenario("control-operational-test1", r, duration=1.0)
    f = run.force
    assert df.loc[0, "task_peak_force"] == run.summary["peak_force"]
    assert df.loc[0, "task_rms_force"] == pytest.approx(np.sqrt(np.mean(f**2)), rel=1e-12)
    assert bool(df.loc[0, "task_completed"])
    # A mismatched model: the plant is heavier than the controller believes.
    heavy = design.reference_family({"platform_mass": 4.5, "platform_inertia": 37.5})
    mm = design.evaluate([heavy], models=[r], orientations=[], task=task)
    assert mm.loc[0, "task_rms_error"] > df.loc[0, "task_rms_error"]


def test_a_sampled_reference_task():
    r = rpr3.Robot.reference()
    t = np.linspace(0.0, 2.0, 21)
    x0 = r.home_pose
    poses = np.stack([x0[0] + 5 * np.sin(t), x0[1] + 0 * t, 0.1 * np.sin(t)], axis=1)
    # Started at rest on the reference's first pose with an exact model, the operational
    # computed torque's error obeys e'' + 10 e' + 20 e = 0 from e(0) = 0, e'(0) = v_d(0):
    # e(t) = v_d(0) (exp(s1 t) - exp(s2 t)) / (s1 - s2), s = -5 ± √5.
    v0 = rpr3.Reference.sampled(t, poses).sample(1e-9)[1]  # (at t = 0 itself: held, at rest)
    s1, s2 = -5 + math.sqrt(5), -5 - math.sqrt(5)
    tt = np.arange(0.0, 2.0005, 1e-3)
    h = (np.exp(s1 * tt) - np.exp(s2 * tt)) / (s1 - s2)
    speed = math.sqrt(v0[0] ** 2 + v0[1] ** 2 + (r.platform_radius * v0[2]) ** 2)
    task = design.Task(reference=(t, poses), controller="operational", duration=2.0)
    df = design.evaluate([r], orientations=[], task=task)
    assert bool(df.loc[0, "task_completed"]) and df.loc[0, "task_peak_force"] > 0.0
    assert df.loc[0, "task_peak_error"] == pytest.approx(speed * h.max(), rel=1e-2)
    assert df.loc[0, "task_rms_error"] == pytest.approx(speed * np.sqrt(np.mean(h**2)), rel=1e-2)
    # The joint-space law tracks the same motion (its error dynamics live in the legs).
    joint = design.evaluate(
        [r],
        orientations=[],
        task=design.Task(reference=(t, poses), controller="joint", duration=2.0),
    )
    assert bool(joint.loc[0, "task_completed"]) and joint.loc[0, "task_final_error"] < 1e-2
    with pytest.raises(ValueError, match="duration"):
        design.evaluate([r], task=design.Task(reference=(t, poses)))
    with pytest.raises(ValueError, match="controller"):
        design.evaluate([r], task=design.Task(reference=(t, poses), controller="pd", duration=1.0))


def test_bad_arguments_raise_value_errors_naming_them():
    r = rpr3.Robot.reference()
    with pytest.raises(ValueError, match="grid_nodes"):
        design.evaluate([r], grid_nodes=1)
    with pytest.raises(ValueError, match="quantile"):
        design.evaluate([r], quantile=2.0)
    with pytest.raises(ValueError, match="orientations"):
        design.evaluate([r], orientations=[math.nan])
    with pytest.raises(ValueError, match="task.scenario"):
        design.evaluate([r], task="clik-test1")
    with pytest.raises(ValueError, match="robots\\[0\\]"):
        design.evaluate(["not a robot"])
    with pytest.raises(ValueError, match="bounds"):
        design.sweep(design.reference_family, {"base_side": (2.0, 1.0)}, 4)
    with pytest.raises(ValueError, match="method"):
        design.sweep(design.reference_family, BOUNDS, 4, method="latin")
    with pytest.raises(ValueError, match="n must be"):
        design.sweep(design.reference_family, BOUNDS, 0)
    with pytest.raises(ValueError, match="task: unknown"):
        design.evaluate([r], task={"scenario": "control-joint-test1", "gain": 3})
    with pytest.raises(TypeError, match="'grid_node'"):
        design.sweep(design.reference_family, BOUNDS, 4, grid_node=15)


def test_sweep_and_evaluate_share_the_default_settings():
    """The settings sweep leaves out are evaluate's defaults (read from its signature)."""
    df = design.sweep(design.reference_family, BOUNDS, 4, seed=0)
    names, points = design.sample_points(BOUNDS, 4, "sobol", seed=0)
    ok = (df["error"] == "").to_numpy()
    assert ok.sum() >= 2
    robots = [design.reference_family(dict(zip(names, p))) for p in points[ok]]
    one = design.evaluate(robots)
    metrics = [c for c in one.columns if c != "design"]
    frames_equal(df[ok][metrics].reset_index(drop=True), one[metrics].reset_index(drop=True))


def test_sample_points_are_scipys_sobol_a_grid_and_uniform_draws():
    from scipy.stats import qmc

    names, v = design.sample_points(BOUNDS, 64, "sobol", seed=3)
    assert names == list(BOUNDS)
    lo, hi = np.array([b[0] for b in BOUNDS.values()]), np.array([b[1] for b in BOUNDS.values()])
    expect = qmc.scale(qmc.Sobol(3, scramble=True, seed=3).random(64), lo, hi)
    assert np.array_equal(v, expect)
    _, g = design.sample_points(BOUNDS, 30, "grid")
    assert g.shape == (27, 3)  # 3 levels: 3**3 = 27 <= 30 < 4**3
    assert set(g[:, 0]) == {80.0, 100.0, 120.0}
    _, u = design.sample_points(BOUNDS, 10, "random", seed=1)
    assert np.array_equal(u, np.random.default_rng(1).uniform(lo, hi, (10, 3)))


def test_sweep_puts_the_parameters_beside_the_metrics_and_keeps_rejected_designs():
    bounds = {"stroke_min": (20.0, 100.0), "stroke_max": (70.0, 110.0)}
    df = design.sweep(design.reference_family, bounds, 32, seed=0, grid_nodes=15)
    assert list(df.columns[:3]) == ["design", "stroke_min", "stroke_max"]
    bad = df["stroke_min"] >= df["stroke_max"]
    assert bad.any() and (~bad).any()
    assert (df.loc[bad, "error"].str.contains("stroke")).all()
    assert df.loc[bad, "workspace_area"].isna().all() and df.loc[bad, "assembly_modes"].isna().all()
    assert (df.loc[~bad, "error"] == "").all() and df.loc[~bad, "workspace_area"].notna().all()
    # Each row is the design make() builds from its parameters.
    row = df[~bad].iloc[0]
    one = design.evaluate(
        [design.reference_family({"stroke_min": row.stroke_min, "stroke_max": row.stroke_max})],
        grid_nodes=15,
    )
    assert one.loc[0, "workspace_area"] == row.workspace_area


def test_parquet_keeps_parameters_definitions_version_and_resumes(tmp_path):
    out = tmp_path / "s.parquet"
    calls = []

    def make(p):
        calls.append(p)
        return design.reference_family(p)

    full = design.sweep(make, BOUNDS, 48, out=out, grid_nodes=15, chunk_size=8)
    assert len(calls) == 48 and out.exists()
    assert not (tmp_path / "s.parquet.parts").exists()
    back = design.read_parquet(out)
    frames_equal(back, full)
    spec = back.attrs["spec"]
    assert spec["rpr3_version"] == rpr3.__version__
    assert spec["parameters"] == {k: list(v) for k, v in BOUNDS.items()}
    assert spec["metrics"]["workspace_area"]["unit"] == "length²"
    assert spec["method"] == "sobol" and spec["n"] == 48 and spec["settings"]["grid_nodes"] == 15
    import pyarrow.parquet as pq

    field = pq.read_schema(out).field("singularity_free_area")
    assert field.metadata[b"unit"] == "length²".encode()

    # A partial file (an interrupted sweep): every third row kept. The resumed sweep computes
    # only the missing rows and returns the same table.
    partial = full[full["design"] % 3 == 0].reset_index(drop=True)
    design.write_parquet(partial, out, spec)
    calls.clear()
    resumed = design.sweep(make, BOUNDS, 48, out=out, grid_nodes=15, chunk_size=8)
    assert len(calls) == 48 - len(partial)
    frames_equal(resumed, full)

    # Leftover chunk files of a stopped run are read back too.
    parts = tmp_path / "t.parquet.parts"
    calls.clear()
    first = design.sweep(make, BOUNDS, 48, out=tmp_path / "t.parquet", grid_nodes=15, chunk_size=8)
    (tmp_path / "t.parquet").unlink()
    parts.mkdir()
    design._write_part(
        parts / "part-000000000.parquet",
        np.arange(16),
        {k: first[k].astype("float64").to_numpy(na_value=np.nan)[:16] for k in design.METRICS}
        | {"error": first["error"].to_numpy()[:16]},
        first.attrs["spec"],
    )
    calls.clear()
    again = design.sweep(make, BOUNDS, 48, out=tmp_path / "t.parquet", grid_nodes=15, chunk_size=8)
    assert len(calls) == 32
    frames_equal(again, first)

    # Another spec in the file: refused, not mixed.
    with pytest.raises(ValueError, match="another sweep"):
        design.sweep(make, BOUNDS, 48, out=out, grid_nodes=17)


def test_optimize_returns_a_feasible_pareto_set_and_pictures(tmp_path):
    require("pymoo")

    def run():
        return design.optimize(
            design.reference_family,
            {"base_side": (80.0, 120.0), "stroke_max": (70.0, 110.0)},
            {"singularity_free_area": "max", "conditioning_mean": "max"},
            {"workspace_area": (1500.0, None)},
            pop_size=12,
            n_gen=4,
            seed=1,
            grid_nodes=15,
        )

    res = run()
    p, h = res.pareto, res.history
    assert len(h) == 12 * 4 and set(h["generation"]) == {0, 1, 2, 3}
    assert len(p) >= 1 and (p["workspace_area"] >= 1500.0).all()
    # Non-dominated among the feasible evaluated designs.
    feas = h[h["workspace_area"] >= 1500.0]
    for _, row in p.iterrows():
        dominated = (
            (feas["singularity_free_area"] >= row.singularity_free_area)
            & (feas["conditioning_mean"] >= row.conditioning_mean)
            & (
                (feas["singularity_free_area"] > row.singularity_free_area)
                | (feas["conditioning_mean"] > row.conditioning_mean)
            )
        )
        assert not dominated.any()
    # Deterministic for its seed.
    again = run()
    frames_equal(again.history, h)
    f1 = res.plot_front(str(tmp_path / "front.png"))
    f2 = res.plot_designs(str(tmp_path / "best.png"), k=2)
    assert (tmp_path / "front.png").stat().st_size > 10_000
    assert (tmp_path / "best.png").stat().st_size > 10_000
    assert len(f2.axes) == 2 and len(f1.axes) == 1


def test_monte_carlo_over_tolerances():
    r = rpr3.Robot.reference()
    task = design.Task(scenario="control-operational-test1", duration=1.0)
    tol = {"platform_mass": 0.2, "platform_inertia": 0.2, "base": 0.5}
    mc = design.monte_carlo(r, task, tol, n=12, seed=4)
    s = mc.samples
    assert len(s) == 12 and "d_platform_mass" in s.columns and "d_base_3y" in s.columns
    assert (s["d_platform_mass"].abs() <= 0.2).all() and (s["d_base_1x"].abs() <= 0.5).all()
    assert s["d_piston_mass_2"].eq(0.0).all()
    # Row k is the plant drawn for it, tracked with the nominal model.
    k = 5
    plant = rpr3.Robot(
        r.base + np.array([[s.loc[k, f"d_base_{i}{a}"] for a in "xy"] for i in (1, 2, 3)]),
        r.platform,
        platform_mass=3.0 * (1 + s.loc[k, "d_platform_mass"]),
        platform_inertia=25.0 * (1 + s.loc[k, "d_platform_inertia"]),
    )
    one = design.evaluate([plant], models=[r], orientations=[], task=task)
    assert one.loc[0, "task_rms_error"] == s.loc[k, "task_rms_error"]
    # The mismatch changes the tracking; without tolerances every plant is the nominal one.
    assert (s["task_rms_error"] != mc.nominal.loc[0, "task_rms_error"]).all()
    exact = design.monte_carlo(r, task, {}, n=3, seed=4).samples
    assert (exact["task_rms_error"] == mc.nominal.loc[0, "task_rms_error"]).all()
    q = mc.quantiles
    assert list(q.index) == [0.05, 0.5, 0.95]
    assert q.loc[0.5, "task_peak_force"] == pytest.approx(np.quantile(s["task_peak_force"], 0.5))
    fig = mc.plot_histogram()
    assert len(fig.axes) == 2
    with pytest.raises(ValueError, match="tolerances"):
        design.monte_carlo(r, task, {"anchors": 1.0}, n=2)


def test_robots_pickle_through_their_description():
    import pickle

    r = design.reference_family({"base_side": 90.0, "platform_mass": 4.0})
    back = pickle.loads(pickle.dumps(r))
    assert np.array_equal(back.base, r.base) and back.parameters["platform_mass"] == 4.0


# The parameters and metrics of the commands' specs: two parameters, one orientation, a coarse
# grid.
SMALL_STUDY = (
    "[parameters]\nbase_side = [80.0, 120.0]\nstroke_max = [70.0, 110.0]\n"
    "[metrics]\norientations = [0.0]\ngrid_nodes = 15\n"
)


def test_the_command_writes_a_table_pictures_and_a_summary(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text("family = 'reference'\nn = 64\nmethod = 'sobol'\n" + SMALL_STUDY)
    out = tmp_path / "out"
    p = rpr3_cli("design", "sweep", spec, "--out", out, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "64/64" in p.stderr  # the progress bar
    df = design.read_parquet(out / "sweep.parquet")
    serial = design.sweep(
        design.reference_family,
        {"base_side": (80.0, 120.0), "stroke_max": (70.0, 110.0)},
        64,
        orientations=[0.0],
        grid_nodes=15,
    )
    frames_equal(df, serial)
    for f in ("sweep_scatter.png", "sweep_histograms.png", "summary.md"):
        assert (out / f).stat().st_size > 500
    assert "workspace_area" in (out / "summary.md").read_text()
    # A broken spec: a clear error, exit code 1.
    bad = tmp_path / "bad.toml"
    bad.write_text("n = 4\n[parameters]\nbase_side = [1.0]\n")
    p = rpr3_cli("design", "sweep", bad, "--out", out, timeout=120)
    assert p.returncode == 1 and "base_side" in p.stderr


def test_the_optimize_command(tmp_path):
    require("pymoo")
    spec = tmp_path / "opt.toml"
    spec.write_text(
        "family = 'reference'\nseed = 2\n"
        + SMALL_STUDY
        + "[task]\nscenario = 'control-operational-test1'\nduration = 0.5\n"
        "[optimize]\nobjectives = { singularity_free_area = 'max', task_peak_force = 'min' }\n"
        "constraints = { task_completed = [1, 'none'] }\npop_size = 8\nn_gen = 2\n"
    )
    out = tmp_path / "o"
    p = rpr3_cli("design", "optimize", spec, "--out", out, timeout=300)
    assert p.returncode == 0, p.stderr
    pareto = design.read_parquet(out / "pareto.parquet")
    assert len(pareto) >= 1 and pareto["task_completed"].all()
    assert json.loads(json.dumps(pareto.attrs["spec"]["objectives"]))["task_peak_force"] == "min"
    for f in ("pareto_front.png", "best_designs.png", "history.parquet", "summary.md"):
        assert (out / f).exists()


def test_example_specs_parse():
    from rpr3 import _cli_design

    for name in ("sweep.toml", "optimize.toml"):
        spec = _cli_design._load_toml(str(ROOT / "examples" / "design" / name))
        assert spec["family"] == "reference"
    assert _cli_design._load_toml(str(ROOT / "examples" / "design" / "sweep.toml"))["n"] >= 10_000
