"""Design studies: evaluate, sweep, optimise and stress-test 3-RPR designs.

Every metric is computed by the Rust core in one batch call per chunk of designs
(``rpr3._rpr3.evaluate_designs``, all cores, the GIL released). The same chunks run in this
process or, with ``client=`` (a :class:`dask.distributed.Client`), on a Dask cluster; either
way the result is the same table, bit for bit: each design is evaluated on its own, and the
chunks are put back in order.

- :func:`evaluate` — metrics of given robots → a :class:`pandas.DataFrame`, one row a design.
- :func:`sweep` — designs built by ``make(params)`` at Sobol, grid or random points of
  ``bounds``; Parquet output that a later call resumes from.
- :func:`optimize` — NSGA-II (pymoo) over ``bounds``, objectives and constraints on the
  metrics → :class:`OptimizationResult` (the Pareto set, pictures).
- :func:`monte_carlo` — a controller's tracking error and peak force when the plant's
  anchors, masses and inertias are off by their tolerances and the controller keeps the
  nominal model.

The metrics, their units and definitions are in :data:`METRICS` (and in
``DataFrame.attrs["metrics"]``, and in the Parquet file's metadata). Lengths are in the
robot's length unit, forces in its force unit (the report's are consistent units with no
names), angles in radians.

Needs the ``design`` extra: ``pip install 'rpr3[design]'`` (pandas, scipy, pyarrow, pymoo,
dask[distributed], tqdm).

>>> import rpr3, rpr3.design
>>> df = rpr3.design.evaluate([rpr3.Robot.reference()])
>>> int(df.loc[0, "assembly_modes"])
2
"""

from __future__ import annotations

import copyreg
import dataclasses
import hashlib
import inspect
import json
import math
import os
import pathlib
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from . import _progress, _rpr3
from ._rpr3 import Robot, __version__, evaluate_designs

__all__ = [
    "METRICS",
    "Metric",
    "Task",
    "REFERENCE_BOUNDS",
    "reference_family",
    "evaluate",
    "sweep",
    "sample_points",
    "optimize",
    "OptimizationResult",
    "monte_carlo",
    "MonteCarloResult",
    "tables_equal",
    "write_parquet",
    "read_parquet",
    "plot_front",
    "plot_designs",
    "plot_histogram",
]


@dataclasses.dataclass(frozen=True)
class Metric:
    """One column of a design table: its unit and what it is."""

    unit: str
    definition: str


#: The metric columns of every design table, in order: the core's table
#: (``rpr3._rpr3.design_metrics``).
METRICS: dict[str, Metric] = {
    m["name"]: Metric(m["unit"], m["definition"]) for m in _rpr3.design_metrics()
}

_INT_COLUMNS = tuple(m["name"] for m in _rpr3.design_metrics() if m["kind"] == "count")
_BOOL_COLUMNS = tuple(m["name"] for m in _rpr3.design_metrics() if m["kind"] == "flag")

# The core's defaults of the metric settings (``rpr3._rpr3.defaults``), in evaluate's signature.
_DEFAULTS = _rpr3.defaults()


# --------------------------------------------------------------------------------------
# Robots travel to Dask workers as their descriptions.
# --------------------------------------------------------------------------------------


def _rebuild_robot(kwargs: dict) -> Robot:
    return Robot(**kwargs)


def _robot_kwargs(robot: Robot) -> dict:
    p: dict[str, Any] = dict(robot.parameters)
    return {"base": robot.base, "platform": robot.platform, "stroke": robot.stroke, **p}


def _reduce_robot(robot: Robot) -> tuple:
    return (_rebuild_robot, (_robot_kwargs(robot),))


copyreg.pickle(Robot, _reduce_robot)


# --------------------------------------------------------------------------------------
# Settings, tasks, the reference family
# --------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Task:
    """A controller tracking a reference on each design, at 1 kHz with a zero-order hold
    against the minimal-form plant (RK4), from rest.

    Either ``scenario``, one of the report's controller scenarios (the ``control-*`` names of
    :func:`rpr3.scenarios`), run around each design's home pose; or
    ``reference = (t, poses)``, samples (N,) s and (N, 3) of a motion interpolated by a cubic
    spline, tracked by ``controller`` (``"joint"`` or ``"operational"``) from its first pose,
    for ``duration`` s (required). ``dt`` (s), ``kp``, ``kv`` (gains ``kp·I``, ``kv·I``,
    default the controller scenarios' gains) and ``force_limit`` (the QP-limited operational controller) override the
    defaults."""

    scenario: str | None = None
    reference: tuple[Any, Any] | None = None
    controller: str = "operational"
    dt: float | None = None
    duration: float | None = None
    kp: float | None = None
    kv: float | None = None
    force_limit: float | None = None

    def as_dict(self) -> dict:
        """The plain dict the core takes (also the form in TOML specs and Parquet metadata)."""
        d: dict[str, Any] = {}
        if self.scenario is not None:
            d["scenario"] = self.scenario
        if self.reference is not None:
            t, poses = self.reference
            d["reference"] = (
                [float(v) for v in np.asarray(t, dtype=float).ravel()],
                np.asarray(poses, dtype=float).tolist(),
            )
            d["controller"] = self.controller
        for k in ("dt", "duration", "kp", "kv", "force_limit"):
            v = getattr(self, k)
            if v is not None:
                d[k] = float(v)
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Task:
        """A task from :meth:`as_dict`'s form; unknown keys raise ``ValueError``."""
        known = {f.name for f in dataclasses.fields(cls)}
        extra = set(d) - known
        if extra:
            raise ValueError(f"task: unknown keys {sorted(extra)}; known: {sorted(known)}")
        kw = dict(d)
        if kw.get("reference") is not None:
            t, poses = kw["reference"]
            kw["reference"] = (list(t), [list(p) for p in poses])
        return cls(**kw)


# The metric settings `evaluate` takes by name; `sweep`, `optimize` and the command pass them
# through as keywords. Their defaults live in one place, `evaluate`'s signature (read once,
# below it).
_SETTING_NAMES = (
    "orientations",
    "grid_nodes",
    "quantile",
    "region",
    "mode_pose",
    "cuspidal",
    "cuspidal_ranges",
    "task",
)


def _settings(**given: Any) -> dict:
    """The metric settings as plain (picklable, JSON-able) values, checked for type: those
    ``given``, the others at :func:`evaluate`'s defaults. TypeError for an unknown name."""
    unknown = sorted(set(given) - set(_SETTING_NAMES))
    if unknown:
        raise TypeError(f"unexpected setting(s) {', '.join(map(repr, unknown))}")
    values = {**_SETTING_DEFAULTS, **given}
    orientations, grid_nodes, quantile = (values[k] for k in _SETTING_NAMES[:3])
    region, mode_pose, cuspidal, cuspidal_ranges, task = (values[k] for k in _SETTING_NAMES[3:])
    if isinstance(task, str):
        task = Task(scenario=task)
    elif isinstance(task, Mapping):
        task = Task.from_dict(task)
    if task is not None and not isinstance(task, Task):
        raise ValueError(f"task must be a Task, a dict or a scenario name, got {type(task)}")
    s: dict[str, Any] = {
        "orientations": [float(p) for p in orientations],
        "grid_nodes": _int(grid_nodes, "grid_nodes"),
        "quantile": float(quantile),
        "region": None,
        "mode_pose": None if mode_pose is None else [float(v) for v in mode_pose],
        "cuspidal": None if cuspidal in (None, False) else _int(cuspidal, "cuspidal"),
        "cuspidal_ranges": None
        if cuspidal_ranges is None
        else [[float(a), float(b)] for a, b in cuspidal_ranges],
        "task": None if task is None else task.as_dict(),
    }
    if region is not None:
        if len(region) != 5:
            raise ValueError(
                f"region must be (x_min, x_max, y_min, y_max, nodes), got {list(region)}"
            )
        s["region"] = [float(v) for v in region[:4]] + [_int(region[4], "region nodes")]
    return s


def _int(v: Any, name: str) -> int:
    if isinstance(v, bool) or not float(v).is_integer():
        raise ValueError(f"{name} must be an integer, got {v!r}")
    return int(v)


def _core_kwargs(settings: dict) -> dict:
    kw = dict(settings)
    if kw["region"] is not None:
        kw["region"] = tuple(kw["region"])
    if kw["cuspidal_ranges"] is not None:
        kw["cuspidal_ranges"] = [tuple(r) for r in kw["cuspidal_ranges"]]
    if kw["task"] is not None:
        kw["task"] = dict(kw["task"])
        if "reference" in kw["task"]:
            t, poses = kw["task"]["reference"]
            kw["task"]["reference"] = (list(t), np.asarray(poses, dtype=float))
    return kw


#: Bounds of the reference family's parameters in a typical study (length units).
REFERENCE_BOUNDS: dict[str, tuple[float, float]] = {
    "base_side": (80.0, 120.0),
    "platform_side": (5.0, 30.0),
    "stroke_min": (20.0, 40.0),
    "stroke_max": (70.0, 110.0),
}


def reference_family(params: Mapping[str, float]) -> Robot:
    """The reference family (the core's ``design::ReferenceFamily``): the report's layout
    (equilateral base of side ``base_side``, equilateral platform of side ``platform_side``,
    origin at its centroid) with strokes ``stroke_min … stroke_max`` on every leg, each leg a
    cylinder of length ``stroke_max − stroke_min`` and a piston of length ``stroke_min`` (the
    reference's proportions). Optional parameters: ``platform_mass``, ``platform_inertia``,
    ``cylinder_mass``, ``piston_mass``. Missing ones take the reference design's values
    (``rpr3.Robot.reference()``). Raises ``ValueError`` for an invalid design (e.g.
    ``stroke_min ≥ stroke_max``) or an unknown parameter."""
    return _rpr3.reference_family(params)


# --------------------------------------------------------------------------------------
# The chunk: the unit of work, in this process or on a Dask worker
# --------------------------------------------------------------------------------------


def _empty_columns(n: int) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for name in METRICS:
        out[name] = np.full(n, -1 if name in _INT_COLUMNS else np.nan)
    return out


def _evaluate_chunk(
    make: Callable[[dict], Robot] | None,
    names: Sequence[str],
    values: np.ndarray | None,
    robots: Sequence[Robot] | None,
    models: Sequence[Robot] | None,
    settings: dict,
    threads: int | None,
) -> dict[str, Any]:
    """Build the chunk's designs (``make`` on each row of ``values``, or the given robots),
    evaluate them in one core batch call; a design that ``make`` rejects gets NaN metrics and
    its message in ``error``."""
    if robots is None:
        assert make is not None and values is not None
        built: list[Robot | None] = []
        errors: list[str] = []
        for row in values:
            try:
                r = make({n: float(v) for n, v in zip(names, row)})
                if not isinstance(r, Robot):
                    raise TypeError(f"make must return an rpr3.Robot, got {type(r).__name__}")
                built.append(r)
                errors.append("")
            except (ValueError, ArithmeticError) as e:
                built.append(None)
                errors.append(f"{type(e).__name__}: {e}")
    else:
        built = list(robots)
        errors = [""] * len(built)
    ok = [k for k, r in enumerate(built) if r is not None]
    valid: list[Robot] = [r for r in built if r is not None]
    cols = _empty_columns(len(built))
    if ok:
        res = evaluate_designs(
            valid,
            models=None if models is None else [models[k] for k in ok],
            threads=threads,
            **_core_kwargs(settings),
        )
        for name in METRICS:
            cols[name][ok] = res[name]
    cols["error"] = np.array(errors, dtype=object)
    return cols


def _worker_threads() -> int | None:
    """On a Dask worker: its thread count (the share of the machine the cluster gave it)."""
    try:
        from distributed import get_worker  # type: ignore[import-untyped, import-not-found, unused-ignore]

        return int(get_worker().state.nthreads)
    except (ImportError, ValueError, AttributeError):
        return None


def _evaluate_chunk_remote(*args: Any) -> dict[str, Any]:
    make, names, values, robots, models, settings, threads = args
    if threads is None:
        threads = _worker_threads()
    return _evaluate_chunk(make, names, values, robots, models, settings, threads)


def _chunks(n: int, size: int) -> list[tuple[int, int]]:
    return [(a, min(a + size, n)) for a in range(0, n, size)]


def _default_chunk(settings: dict, n: int, client: Any) -> int:
    # Small chunks when each design costs milliseconds (a task, the cuspidal search), so that
    # the progress bar moves and a lost worker loses little; large ones otherwise.
    heavy = settings["task"] is not None or settings["cuspidal"] is not None
    size = 16 if heavy else 256
    if client is not None:
        size = min(size, max(1, n // 16))
    return max(1, size)


def _run_chunks(
    calls: Sequence[tuple],
    sizes: Sequence[int],
    *,
    client: Any,
    progress: bool | Callable[[int, int], None],
    desc: str,
    on_done: Callable[[int, dict], None] | None = None,
) -> list[dict]:
    """Run ``_evaluate_chunk(*call)`` for every call, serially or on ``client``; results in the
    calls' order. ``progress``: a bar (True) or a callable ``(done_designs, total)``."""
    total = int(sum(sizes))
    bar = _progress.bar(desc) if progress is True else (progress or None)
    done = 0
    if bar is not None:
        bar(0, total)
    results: list[dict | None] = [None] * len(calls)
    if client is None:
        for k, call in enumerate(calls):
            results[k] = _evaluate_chunk(*call)
            if on_done is not None:
                on_done(k, results[k])  # type: ignore[arg-type]
            done += sizes[k]
            if bar is not None:
                bar(done, total)
    else:
        from distributed import as_completed  # type: ignore[import-untyped, import-not-found, unused-ignore]

        token = hashlib.sha1(os.urandom(16)).hexdigest()[:12]
        futures = {}
        for k, call in enumerate(calls):
            f = client.submit(
                _evaluate_chunk_remote, *call, key=f"rpr3-design-{token}-{k}", pure=False
            )
            futures[f.key] = (k, f)
        for f in as_completed([f for _, f in futures.values()]):
            k = futures[f.key][0]
            results[k] = f.result()
            if on_done is not None:
                on_done(k, results[k])  # type: ignore[arg-type]
            done += sizes[k]
            if bar is not None:
                bar(done, total)
    return [r for r in results if r is not None]


def _concat(parts: Sequence[dict]) -> dict[str, np.ndarray]:
    if not parts:
        out = _empty_columns(0)
        out["error"] = np.array([], dtype=object)
        return out
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def _frame(params: Mapping[str, np.ndarray], cols: Mapping[str, np.ndarray]) -> Any:
    import pandas as pd  # type: ignore[import-untyped, import-not-found, unused-ignore]

    data: dict[str, Any] = {}
    n = len(next(iter(cols.values()))) if cols else 0
    data["design"] = np.arange(n, dtype=np.int64)
    for k, v in params.items():
        data[k] = np.asarray(v, dtype=float)
    for name in METRICS:
        v = cols[name]
        if name in _INT_COLUMNS:
            data[name] = pd.array(np.where(v < 0, 0, v).astype(np.int64), dtype="Int64")
            data[name][v < 0] = pd.NA
        elif name in _BOOL_COLUMNS:
            b = pd.array(v == 1.0, dtype="boolean")
            b[np.isnan(v)] = pd.NA
            data[name] = b
        else:
            data[name] = np.asarray(v, dtype=float)
    data["error"] = np.asarray(cols["error"], dtype=object).astype(str)
    df = pd.DataFrame(data)
    df.attrs["metrics"] = {k: dataclasses.asdict(m) for k, m in METRICS.items()}
    df.attrs["rpr3_version"] = __version__
    return df


def evaluate(
    robots: Sequence[Robot],
    *,
    models: Sequence[Robot] | None = None,
    orientations: Sequence[float] = _DEFAULTS["design_orientations"],
    grid_nodes: int = _DEFAULTS["design_grid_nodes"],
    quantile: float = _DEFAULTS["design_quantile"],
    region: Sequence[float] | None = None,
    mode_pose: Sequence[float] | None = None,
    cuspidal: int | None = None,
    cuspidal_ranges: Sequence[Sequence[float]] | None = None,
    task: Task | Mapping[str, Any] | str | None = None,
    client: Any = None,
    chunk_size: int | None = None,
    progress: bool | Callable[[int, int], None] = False,
    threads: int | None = None,
) -> Any:
    """Every design metric of ``robots`` → a :class:`pandas.DataFrame`, one row a design
    (column ``design`` = its index), one column a metric (:data:`METRICS`: units and
    definitions, also in ``df.attrs["metrics"]``).

    ``orientations`` (rad): the constant-orientation workspace metrics are taken at each and
    aggregated (mean, min, pooled conditioning); empty → those metrics are NaN.
    ``grid_nodes``: nodes per axis of the grid over each workspace (2…1001). ``quantile``: the
    conditioning quantile (0…1). ``region = (x_min, x_max, y_min, y_max, nodes)``: take the
    conditioning statistics over this rectangle's nodes inside the strokes instead of the
    workspace (and report ``region_coverage``). ``mode_pose`` (3,): where the assembly modes
    are counted (default each design's home pose). ``cuspidal``: lattice nodes per axis of the
    non-singular mode-change search (3…201; cost ∝ nodes³; default: not run), within the
    strokes or ``cuspidal_ranges`` ((3, 2) joint box). ``task``: a :class:`Task`, its dict, or a
    scenario name; ``models`` (one per robot) are the task controllers' models when they
    differ from the plants (a model mismatch).

    ``client``: a ``dask.distributed.Client`` to run the chunks of ``chunk_size`` designs on
    (default: here, on all cores); ``progress``: a bar (True) or a callable ``(done, total)``;
    ``threads``: core threads per chunk (default all cores here, a worker's thread count on
    Dask). Raises ``ValueError`` for bad settings (naming them)."""
    robots = list(robots)
    for k, r in enumerate(robots):
        if not isinstance(r, Robot):
            raise ValueError(f"robots[{k}] must be an rpr3.Robot, got {type(r).__name__}")
    if models is not None:
        models = list(models)
        if len(models) != len(robots):
            raise ValueError(f"models: {len(models)} models for {len(robots)} robots")
    settings = _settings(
        orientations=orientations,
        grid_nodes=grid_nodes,
        quantile=quantile,
        region=region,
        mode_pose=mode_pose,
        cuspidal=cuspidal,
        cuspidal_ranges=cuspidal_ranges,
        task=task,
    )
    _check_settings(settings)
    n = len(robots)
    size = chunk_size or _default_chunk(settings, n, client)
    spans = _chunks(n, size)
    calls = [
        (
            None,
            (),
            None,
            robots[a:b],
            None if models is None else models[a:b],
            settings,
            threads,
        )
        for a, b in spans
    ]
    parts = _run_chunks(
        calls, [b - a for a, b in spans], client=client, progress=progress, desc="designs"
    )
    return _frame({}, _concat(parts))


_SETTING_DEFAULTS = {
    name: p.default
    for name, p in inspect.signature(evaluate).parameters.items()
    if name in _SETTING_NAMES
}


def _check_settings(settings: dict) -> None:
    """Validate the settings here, before any chunk is sent (a zero-design core call)."""
    evaluate_designs([], **_core_kwargs(settings))


# --------------------------------------------------------------------------------------
# Sweeps
# --------------------------------------------------------------------------------------


def _check_bounds(bounds: Mapping[str, Sequence[float]]) -> tuple[list[str], np.ndarray]:
    if not bounds:
        raise ValueError("bounds must name at least one parameter")
    names = list(bounds)
    b = []
    for k in names:
        lo_hi = bounds[k]
        if len(lo_hi) != 2:
            raise ValueError(f"bounds[{k!r}] must be (low, high), got {lo_hi!r}")
        lo, hi = float(lo_hi[0]), float(lo_hi[1])
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f"bounds[{k!r}] must be finite with low < high, got ({lo}, {hi})")
        b.append((lo, hi))
    return names, np.array(b)


#: Most designs one sweep may ask for.
MAX_DESIGNS = 100_000_000


def sample_points(
    bounds: Mapping[str, Sequence[float]], n: int, method: str = "sobol", seed: int = 0
) -> tuple[list[str], np.ndarray]:
    """The sweep's points: ``(names, values)`` with ``values`` (m, d).

    ``"sobol"``: the first ``n`` points of a scrambled Sobol sequence
    (``scipy.stats.qmc.Sobol(d, seed=seed)``; a power of two keeps its balance), scaled to the
    bounds. ``"random"``: ``n`` uniform points (``numpy.random.default_rng(seed)``).
    ``"grid"``: ``k`` evenly spaced levels per parameter including both bounds, ``k`` the
    largest integer with ``k**d ≤ n`` (so ``m = k**d``), the last parameter varying fastest.

    Raises ValueError for bad ``bounds`` (not (low, high), not finite, low ≥ high), an ``n`` out
    of range, a grid too small for the parameters or an unknown ``method``.
    """
    names, b = _check_bounds(bounds)
    n = _int(n, "n")
    if not 1 <= n <= MAX_DESIGNS:
        raise ValueError(f"n must be in 1..{MAX_DESIGNS}, got {n}")
    d = len(names)
    lo, hi = b[:, 0], b[:, 1]
    if method == "sobol":
        from scipy.stats import qmc  # type: ignore[import-untyped, import-not-found, unused-ignore]

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # "balance properties" for n ≠ 2^m
            u = qmc.Sobol(d, scramble=True, seed=seed).random(n)
        values = qmc.scale(u, lo, hi)
    elif method == "random":
        values = np.random.default_rng(seed).uniform(lo, hi, size=(n, d))
    elif method == "grid":
        k = 1
        while (k + 1) ** d <= n:
            k += 1
        if k < 2:
            raise ValueError(f"a grid over {d} parameters needs n >= {2**d}, got {n}")
        axes = [np.linspace(lo[i], hi[i], k) for i in range(d)]
        mesh = np.meshgrid(*axes, indexing="ij")
        values = np.stack([m.ravel() for m in mesh], axis=1)
    else:
        raise ValueError(f'method must be "sobol", "grid" or "random", got {method!r}')
    return names, np.ascontiguousarray(values, dtype=float)


def _spec_meta(kind: str, names: list[str], bounds: np.ndarray, extra: dict) -> dict:
    return {
        "kind": kind,
        "rpr3_version": __version__,
        "parameters": {k: [float(b[0]), float(b[1])] for k, b in zip(names, bounds)},
        "metrics": {k: dataclasses.asdict(m) for k, m in METRICS.items()},
        **extra,
    }


def sweep(
    make: Callable[[dict], Robot],
    bounds: Mapping[str, Sequence[float]],
    n: int,
    method: str = "sobol",
    seed: int = 0,
    client: Any = None,
    *,
    out: str | os.PathLike | None = None,
    resume: bool = True,
    chunk_size: int | None = None,
    progress: bool | Callable[[int, int], None] = False,
    threads: int | None = None,
    **settings: Any,
) -> Any:
    """Evaluate the designs ``make(params)`` at the points of ``bounds`` (a dict name →
    ``(low, high)``) chosen by ``method`` (see :func:`sample_points`) → a DataFrame: the
    design index, the parameters, then the metrics (:data:`METRICS`) and ``error`` (the message
    of a design ``make`` rejected with ``ValueError``, whose metrics are NaN/<NA>).

    ``settings`` are :func:`evaluate`'s (``orientations``, ``grid_nodes``, ``quantile``,
    ``region``, ``mode_pose``, ``cuspidal``, ``cuspidal_ranges``, ``task``). ``make`` must be
    picklable to run on ``client`` (a module-level function, or a closure cloudpickle can
    ship).

    ``out``: a Parquet file to write (with the parameters' bounds, the metrics' definitions,
    the settings and the rpr3 version in its metadata, see :func:`write_parquet`); each
    finished chunk is also kept in ``out + ".parts/"`` until the sweep completes. With
    ``resume`` (default) the rows already in ``out`` or in its parts — from a sweep of the same
    specification that stopped — are read back rather than evaluated again. The table is the
    same, bit for bit, whether it ran in one go, resumed, here or on Dask.

    Raises ValueError for bad bounds, ``n``, ``method`` or settings, or an ``out`` file of
    another sweep; TypeError when ``make`` does not return an rpr3.Robot; an rpr3.Error of a
    design's kinematics, naming its index.
    """
    names, b = _check_bounds(bounds)
    _, values = sample_points(bounds, n, method, seed)
    s = _settings(**settings)
    _check_settings(s)
    meta = _spec_meta(
        "sweep", names, b, {"method": method, "seed": int(seed), "n": int(n), "settings": s}
    )
    m = len(values)
    size = chunk_size or _default_chunk(s, m, client)
    done: dict[int, dict[str, np.ndarray]] = {}
    parts_dir = None
    if out is not None:
        out = pathlib.Path(out)
        parts_dir = out.with_name(out.name + ".parts")
        if resume:
            done = _load_done(out, parts_dir, meta)
        parts_dir.mkdir(parents=True, exist_ok=True)
    todo = np.array([k for k in range(m) if k not in done], dtype=np.int64)
    spans = _chunks(len(todo), size)
    calls = [(make, names, values[todo[a:b]], None, None, s, threads) for a, b in spans]

    def keep(k: int, cols: dict) -> None:
        if parts_dir is not None:
            a, b_ = spans[k]
            _write_part(parts_dir / f"part-{int(todo[a]):09d}.parquet", todo[a:b_], cols, meta)

    parts = _run_chunks(
        calls,
        [b_ - a for a, b_ in spans],
        client=client,
        progress=progress,
        desc="designs",
        on_done=keep,
    )
    fresh = _concat(parts)
    cols = _empty_columns(m)
    cols["error"] = np.array([""] * m, dtype=object)
    for key in cols:
        cols[key][todo] = fresh[key]
        for k, row in done.items():
            cols[key][k] = row[key]
    df = _frame({k: values[:, i] for i, k in enumerate(names)}, cols)
    df.attrs["spec"] = meta
    if out is not None:
        write_parquet(df, out, meta)
        assert parts_dir is not None
        for p in parts_dir.glob("part-*.parquet"):
            p.unlink()
        parts_dir.rmdir()
    return df


def _write_part(path: pathlib.Path, index: np.ndarray, cols: dict, meta: dict) -> None:
    import pyarrow as pa  # type: ignore[import-untyped, import-not-found, unused-ignore]
    import pyarrow.parquet as pq  # type: ignore[import-untyped, import-not-found, unused-ignore]

    data = {"design": pa.array(index, pa.int64())}
    for k in METRICS:
        data[k] = pa.array(np.asarray(cols[k], dtype=float))
    data["error"] = pa.array([str(e) for e in cols["error"]], pa.string())
    table = pa.table(data).replace_schema_metadata({"rpr3": json.dumps(meta)})
    tmp = path.with_suffix(".tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)


def _same_spec(a: dict, b: dict) -> bool:
    keys = ("kind", "parameters", "method", "seed", "settings")
    return all(
        json.dumps(a.get(k), sort_keys=True) == json.dumps(b.get(k), sort_keys=True) for k in keys
    )


def _load_done(out: pathlib.Path, parts_dir: pathlib.Path, meta: dict) -> dict[int, dict]:
    """Rows of an earlier run of the same spec: from ``out`` (a finished or partial table) and
    from the chunk files in ``parts_dir``. A file of another spec raises ``ValueError``."""
    import pyarrow.parquet as pq  # type: ignore[import-untyped, import-not-found, unused-ignore]

    done: dict[int, dict] = {}
    files = ([out] if out.exists() else []) + sorted(parts_dir.glob("part-*.parquet"))
    for f in files:
        try:
            table = pq.read_table(f)
        except Exception as e:  # a corrupt chunk file is evaluated again
            if f == out:
                raise ValueError(f"{out}: not a readable Parquet file ({e})") from e
            continue
        raw = (table.schema.metadata or {}).get(b"rpr3")
        if raw is None or not _same_spec(json.loads(raw), meta):
            raise ValueError(
                f"{f} holds another sweep (parameters, method, seed or settings differ); "
                "remove it or pass resume=False"
            )
        cols = table.to_pydict()
        for r, k in enumerate(cols["design"]):
            if k is None or not 0 <= k < meta["n"]:
                continue
            row: dict[str, Any] = {}
            for name in METRICS:
                v = cols[name][r]
                if name in _INT_COLUMNS:
                    row[name] = -1 if v is None else v
                elif name in _BOOL_COLUMNS:
                    row[name] = np.nan if v is None else float(v)
                else:
                    row[name] = np.nan if v is None else v
            row["error"] = cols["error"][r] or ""
            done[int(k)] = row
    return done


def tables_equal(a: Any, b: Any) -> bool:
    """Whether two design tables have the same columns, dtypes and values, bit for bit (NaN
    equal to NaN, <NA> to <NA>).

    Raises AttributeError when ``a`` or ``b`` is not a DataFrame; tables of other shapes or
    columns are unequal, not an error.
    """
    if list(a.columns) != list(b.columns) or len(a) != len(b):
        return False
    for c in a.columns:
        x, y = a[c], b[c]
        if str(x.dtype) != str(y.dtype):
            return False
        if x.dtype == float:
            if not np.array_equal(x.to_numpy().view(np.uint64), y.to_numpy().view(np.uint64)):
                return False
        elif not (
            x.isna().equals(y.isna())
            and bool((x[~x.isna()].to_numpy() == y[~y.isna()].to_numpy()).all())
        ):
            return False
    return True


# --------------------------------------------------------------------------------------
# Parquet
# --------------------------------------------------------------------------------------


def write_parquet(df: Any, path: str | os.PathLike, meta: Mapping[str, Any] | None = None) -> None:
    """Write a design table to Parquet (pyarrow): the table's columns, and in the schema's
    metadata under ``"rpr3"`` a JSON object with the rpr3 version, the metrics' definitions
    and units, and ``meta`` (the sweep's parameters and bounds, method, seed and settings);
    each metric column's field metadata holds its unit and definition. Written to a
    temporary file and renamed, so a reader never sees half a file.

    Raises OSError when ``path`` cannot be written, ImportError without pyarrow.
    """
    import pyarrow as pa  # type: ignore[import-untyped, import-not-found, unused-ignore]
    import pyarrow.parquet as pq  # type: ignore[import-untyped, import-not-found, unused-ignore]

    info = dict(meta or {})
    info.setdefault("rpr3_version", __version__)
    info.setdefault("metrics", {k: dataclasses.asdict(m) for k, m in METRICS.items()})
    table = pa.Table.from_pandas(df, preserve_index=False)
    fields = []
    for f in table.schema:
        if f.name in METRICS:
            m = METRICS[f.name]
            f = f.with_metadata({"unit": m.unit, "definition": m.definition})
        fields.append(f)
    schema = pa.schema(
        fields, metadata={**(table.schema.metadata or {}), b"rpr3": json.dumps(info).encode()}
    )
    table = table.cast(schema)
    path = pathlib.Path(path)
    tmp = path.with_name(path.name + ".tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)


def read_parquet(path: str | os.PathLike) -> Any:
    """A design table written by :func:`write_parquet`, with its metadata in
    ``df.attrs["spec"]`` (and the metrics' definitions in ``df.attrs["metrics"]``).

    Raises OSError when ``path`` cannot be read, ImportError without pyarrow.
    """
    import pyarrow.parquet as pq  # type: ignore[import-untyped, import-not-found, unused-ignore]

    table = pq.read_table(path)
    df = table.to_pandas()
    raw = (table.schema.metadata or {}).get(b"rpr3")
    spec = json.loads(raw) if raw else {}
    df.attrs["spec"] = spec
    df.attrs["metrics"] = spec.get("metrics", {})
    df.attrs["rpr3_version"] = spec.get("rpr3_version")
    return df


# --------------------------------------------------------------------------------------
# Optimisation
# --------------------------------------------------------------------------------------


@dataclasses.dataclass
class OptimizationResult:
    """The outcome of :func:`optimize`.

    ``pareto``: the feasible non-dominated designs (parameters and metrics), best first by the
    first objective; ``history``: every design evaluated (column ``generation``);
    ``objectives``: name → ``"max"``/``"min"``; ``constraints``: name → ``(low, high)``."""

    pareto: Any
    history: Any
    objectives: dict[str, str]
    constraints: dict[str, tuple[float | None, float | None]]
    make: Callable[[dict], Robot]
    parameters: list[str]
    settings: dict

    def plot_front(self, path: str | None = None) -> Any:
        """:func:`plot_front` of this result.

        Raises what :func:`plot_front` raises.
        """
        return plot_front(self, path)

    def plot_designs(self, path: str | None = None, k: int = 3) -> Any:
        """:func:`plot_designs` of the ``k`` best designs of the front.

        Raises what :func:`plot_designs` raises.
        """
        return plot_designs(self, path, k=k)


_PENALTY = 1e12


def optimize(
    make: Callable[[dict], Robot],
    bounds: Mapping[str, Sequence[float]],
    objectives: Mapping[str, str],
    constraints: Mapping[str, Sequence[float | None]] | None = None,
    *,
    pop_size: int = 40,
    n_gen: int = 20,
    seed: int = 0,
    client: Any = None,
    chunk_size: int | None = None,
    progress: bool | Callable[[int, int], None] = False,
    threads: int | None = None,
    **settings: Any,
) -> OptimizationResult:
    """Multi-objective search of ``bounds`` with NSGA-II (pymoo): ``objectives`` maps metric
    names to ``"max"`` or ``"min"``; ``constraints`` maps metric (or parameter) names to
    ``(low, high)`` (``None`` for an open side) — e.g. ``{"task_peak_force": (None, 150),
    "task_completed": (1, None)}`` for actuators of 150 force units that must keep every leg in
    its stroke along the task, ``{"region_coverage": (1, None)}`` for a task region inside the
    strokes. A design ``make`` rejects, or with a NaN objective, is infeasible. Each
    generation's population is one batch of chunks (here, or on ``client``); ``settings`` are
    :func:`evaluate`'s. Deterministic for a given ``seed``, here or on Dask.

    Raises ValueError for bad bounds, an unknown objective or constraint, a sense other than
    "max"/"min", ``pop_size`` < 4 or ``n_gen`` < 1, or bad settings; ImportError without pymoo.
    """
    from pymoo.algorithms.moo.nsga2 import NSGA2  # type: ignore[import-untyped, import-not-found, unused-ignore]
    from pymoo.core.problem import Problem  # type: ignore[import-untyped, import-not-found, unused-ignore]
    from pymoo.optimize import minimize  # type: ignore[import-untyped, import-not-found, unused-ignore]

    names, b = _check_bounds(bounds)
    s = _settings(**settings)
    _check_settings(s)
    if not objectives:
        raise ValueError("objectives must name at least one metric")
    for k, sense in objectives.items():
        if k not in METRICS:
            raise ValueError(f"objectives: unknown metric {k!r}; known: {list(METRICS)}")
        if sense not in ("max", "min"):
            raise ValueError(f'objectives[{k!r}] must be "max" or "min", got {sense!r}')
    cons: dict[str, tuple[float | None, float | None]] = {}
    for k, lo_hi in (constraints or {}).items():
        if k not in METRICS and k not in names:
            raise ValueError(f"constraints: unknown column {k!r}")
        lo, hi = lo_hi
        cons[k] = (None if lo is None else float(lo), None if hi is None else float(hi))
    pop_size, n_gen = _int(pop_size, "pop_size"), _int(n_gen, "n_gen")
    if pop_size < 4 or n_gen < 1:
        raise ValueError(f"need pop_size >= 4 and n_gen >= 1, got {pop_size}, {n_gen}")
    n_con = sum((lo is not None) + (hi is not None) for lo, hi in cons.values())
    history: list[Any] = []
    total = pop_size * n_gen
    bar = _progress.bar("designs") if progress is True else (progress or None)
    evaluated = [0]

    def run(x: np.ndarray) -> Any:
        size = chunk_size or _default_chunk(s, len(x), client)
        spans = _chunks(len(x), size)
        calls = [(make, names, x[a:b_], None, None, s, threads) for a, b_ in spans]
        base = evaluated[0]

        def step(done: int, _total: int) -> None:
            if bar is not None:
                bar(min(base + done, total), total)

        parts = _run_chunks(
            calls, [b_ - a for a, b_ in spans], client=client, progress=step, desc="designs"
        )
        evaluated[0] += len(x)
        df = _frame({k: x[:, i] for i, k in enumerate(names)}, _concat(parts))
        df["generation"] = len(history)
        history.append(df)
        return df

    def value(df: Any, k: str) -> np.ndarray:
        return df[k].astype("float64").to_numpy(na_value=np.nan)

    def evaluate_population(x: np.ndarray, out: dict, *args: Any, **kwargs: Any) -> None:
        df = run(np.asarray(x, dtype=float))
        valid = (df["error"] == "").to_numpy()
        f = []
        for k, sense in objectives.items():
            v = value(df, k)
            v = -v if sense == "max" else v
            f.append(np.where(np.isfinite(v) & valid, v, _PENALTY))
        out["F"] = np.stack(f, axis=1)
        if n_con:
            g = []
            for k, (lo, hi) in cons.items():
                v = value(df, k)
                for bound, sign in ((lo, -1.0), (hi, 1.0)):
                    if bound is not None:
                        gk = sign * (v - bound)
                        g.append(np.where(np.isfinite(gk) & valid, gk, _PENALTY))
            out["G"] = np.stack(g, axis=1)

    # The whole population in one call (a vectorised pymoo Problem).
    problem = Problem(
        n_var=len(names), n_obj=len(objectives), n_ieq_constr=n_con, xl=b[:, 0], xu=b[:, 1]
    )
    problem._evaluate = evaluate_population

    res = minimize(problem, NSGA2(pop_size=pop_size), ("n_gen", n_gen), seed=seed, verbose=False)
    import pandas as pd  # type: ignore[import-untyped, import-not-found, unused-ignore]

    hist = pd.concat(history, ignore_index=True)
    hist["design"] = np.arange(len(hist), dtype=np.int64)
    x_opt = np.atleast_2d(res.X) if res.X is not None else np.empty((0, len(names)))
    # The front's rows from the history (first occurrence of each optimal point).
    px = hist[names].to_numpy()
    rows = []
    for xo in x_opt:
        hit = np.flatnonzero(np.all(px == xo, axis=1))
        if hit.size:
            rows.append(int(hit[0]))
    first = next(iter(objectives))
    pareto = hist.iloc[sorted(set(rows))].sort_values(
        first, ascending=objectives[first] == "min", kind="stable"
    )
    pareto = pareto.reset_index(drop=True)
    pareto.attrs = dict(hist.attrs)
    return OptimizationResult(
        pareto=pareto,
        history=hist,
        objectives=dict(objectives),
        constraints=cons,
        make=make,
        parameters=names,
        settings=s,
    )


# --------------------------------------------------------------------------------------
# Monte Carlo over tolerances
# --------------------------------------------------------------------------------------


@dataclasses.dataclass
class MonteCarloResult:
    """The outcome of :func:`monte_carlo`: ``samples`` (one row a perturbed plant: its
    perturbations, then the metrics), ``nominal`` (the metrics of the unperturbed design),
    ``quantiles`` (rows: the quantiles asked; columns: the task metrics)."""

    samples: Any
    nominal: Any
    quantiles: Any

    def plot_histogram(
        self,
        path: str | None = None,
        metrics: Sequence[str] = ("task_rms_error", "task_peak_force"),
    ) -> Any:
        """:func:`plot_histogram` of this result.

        Raises what :func:`plot_histogram` raises.
        """
        return plot_histogram(self, path, metrics=metrics)


_TOLERANCES = (
    "base",
    "platform",
    "platform_mass",
    "platform_inertia",
    "cylinder_mass",
    "piston_mass",
)


def monte_carlo(
    robot: Robot,
    task: Task | Mapping[str, Any] | str,
    tolerances: Mapping[str, float],
    n: int = 200,
    seed: int = 0,
    client: Any = None,
    *,
    quantiles: Sequence[float] = (0.05, 0.5, 0.95),
    chunk_size: int | None = None,
    progress: bool | Callable[[int, int], None] = False,
    threads: int | None = None,
) -> MonteCarloResult:
    """The controller's tracking error and forces on ``n`` plants drawn around ``robot``,
    the controller keeping ``robot`` as its model (the model's mismatch against the plant).

    ``tolerances``: ``base`` and ``platform`` (length: each anchor coordinate moves by a
    uniform draw in ``±tol``), ``platform_mass``, ``platform_inertia``, ``cylinder_mass``,
    ``piston_mass`` (relative: each value is scaled by ``1 + u``, ``u`` uniform in ``±tol``,
    per leg for the legs). Draws come from ``numpy.random.default_rng(seed)`` in this order
    and are columns of ``samples`` (``d_base_1x`` … ``d_piston_mass_3``).

    Raises ValueError for an unknown or negative tolerance, a relative tolerance ≥ 1, an ``n``
    out of range or a missing task.
    """
    for name, v in tolerances.items():
        if name not in _TOLERANCES:
            raise ValueError(f"tolerances: unknown {name!r}; known: {list(_TOLERANCES)}")
        if not (math.isfinite(float(v)) and float(v) >= 0.0):
            raise ValueError(f"tolerances[{name!r}] must be finite and >= 0, got {v!r}")
    for name in ("platform_mass", "platform_inertia", "cylinder_mass", "piston_mass"):
        if float(tolerances.get(name, 0.0)) >= 1.0:
            raise ValueError(f"tolerances[{name!r}] must be < 1 (a relative tolerance)")
    n = _int(n, "n")
    if not 1 <= n <= MAX_DESIGNS:
        raise ValueError(f"n must be in 1..{MAX_DESIGNS}, got {n}")
    s = _settings(orientations=(), task=task)
    if s["task"] is None:
        raise ValueError("monte_carlo needs a task")
    _check_settings(s)
    rng = np.random.default_rng(seed)
    nominal = _robot_kwargs(robot)
    cols: dict[str, np.ndarray] = {}
    for which in ("base", "platform"):
        tol = float(tolerances.get(which, 0.0))
        d = rng.uniform(-tol, tol, size=(n, 3, 2))
        for i in range(3):
            for c, axis in enumerate("xy"):
                cols[f"d_{which}_{i + 1}{axis}"] = d[:, i, c]
    for which in ("platform_mass", "platform_inertia"):
        tol = float(tolerances.get(which, 0.0))
        cols[f"d_{which}"] = rng.uniform(-tol, tol, size=n)
    for which in ("cylinder_mass", "piston_mass"):
        tol = float(tolerances.get(which, 0.0))
        d = rng.uniform(-tol, tol, size=(n, 3))
        for i in range(3):
            cols[f"d_{which}_{i + 1}"] = d[:, i]
    plants = []
    for k in range(n):
        kw: dict[str, Any] = dict(nominal)
        kw["base"] = np.asarray(nominal["base"]) + np.array(
            [[cols[f"d_base_{i + 1}{a}"][k] for a in "xy"] for i in range(3)]
        )
        kw["platform"] = np.asarray(nominal["platform"]) + np.array(
            [[cols[f"d_platform_{i + 1}{a}"][k] for a in "xy"] for i in range(3)]
        )
        for which in ("platform_mass", "platform_inertia"):
            kw[which] = float(nominal[which]) * (1.0 + cols[f"d_{which}"][k])
        for which in ("cylinder_mass", "piston_mass"):
            kw[which] = np.asarray(nominal[which]) * (
                1.0 + np.array([cols[f"d_{which}_{i + 1}"][k] for i in range(3)])
            )
        plants.append(Robot(**kw))
    size = chunk_size or _default_chunk(s, n, client)
    spans = _chunks(n, size)
    calls = [(None, (), None, plants[a:b], [robot] * (b - a), s, threads) for a, b in spans]
    parts = _run_chunks(
        calls, [b - a for a, b in spans], client=client, progress=progress, desc="plants"
    )
    samples = _frame(cols, _concat(parts))
    nominal_df = _frame({}, _evaluate_chunk(None, (), None, [robot], [robot], s, threads))
    import pandas as pd  # type: ignore[import-untyped, import-not-found, unused-ignore]

    task_cols = [k for k in METRICS if k.startswith("task_") and k != "task_completed"]
    q = pd.DataFrame(
        {k: np.quantile(samples[k].to_numpy(dtype=float), list(quantiles)) for k in task_cols},
        index=pd.Index(list(quantiles), name="quantile"),
    )
    samples.attrs["spec"] = {
        "kind": "monte_carlo",
        "rpr3_version": __version__,
        "tolerances": {k: float(v) for k, v in tolerances.items()},
        "n": n,
        "seed": int(seed),
        "settings": s,
        "metrics": {k: dataclasses.asdict(m) for k, m in METRICS.items()},
    }
    return MonteCarloResult(samples=samples, nominal=nominal_df, quantiles=q)


# --------------------------------------------------------------------------------------
# Pictures (matplotlib)
# --------------------------------------------------------------------------------------


def _label(k: str) -> str:
    m = METRICS.get(k)
    return f"{k} ({m.unit})" if m is not None and m.unit not in ("1", "count", "bool") else k


def plot_front(result: OptimizationResult, path: str | None = None) -> Any:
    """The Pareto front of an optimisation: every evaluated design (grey, feasible ones
    darker) and the front (coloured), in the plane of the first two objectives (one objective:
    its value against the generation).

    Raises ImportError without matplotlib, OSError when ``path`` cannot be written.
    """
    from .plot import _finish, _pyplot

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 5.2))
    obj = list(result.objectives)
    h, p = result.history, result.pareto
    if len(obj) >= 2:
        x, y = obj[0], obj[1]
        ax.scatter(h[x], h[y], s=8, color="0.75", label="evaluated")
        ax.scatter(p[x], p[y], s=28, color="tab:red", label=f"Pareto set ({len(p)})", zorder=3)
        ax.set_xlabel(f"{_label(x)} [{result.objectives[x]}]")
        ax.set_ylabel(f"{_label(y)} [{result.objectives[y]}]")
    else:
        x = obj[0]
        ax.scatter(h["generation"], h[x], s=8, color="0.6", label="evaluated")
        ax.set_xlabel("generation")
        ax.set_ylabel(f"{_label(x)} [{result.objectives[x]}]")
    ax.set_title("NSGA-II: designs evaluated and the Pareto front")
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(fontsize=8)
    return _finish(fig, path)


def plot_designs(
    result: OptimizationResult | Any,
    path: str | None = None,
    *,
    k: int = 3,
    make: Callable[[dict], Robot] | None = None,
    parameters: Sequence[str] | None = None,
    phi: float = 0.0,
) -> Any:
    """The ``k`` first designs of a Pareto set (or of any design table with ``make`` and
    ``parameters``) drawn as mechanisms at their home pose, each with its constant-orientation
    workspace at ``phi`` (exact boundary) and its singularity locus.

    Raises ValueError for a table without ``make`` and ``parameters``, ImportError without
    matplotlib, OSError when ``path`` cannot be written.
    """
    from .plot import _finish, _pyplot, _singular_curve, _workspace_patch, draw_mechanism

    if isinstance(result, OptimizationResult):
        table, make, parameters = result.pareto, result.make, result.parameters
    else:
        table = result
        if make is None or parameters is None:
            raise ValueError("plot_designs of a table needs make and parameters")
    rows = table.head(max(1, int(k)))
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(rows), figsize=(4.6 * len(rows), 4.6), squeeze=False)
    for ax, (_, row) in zip(axes[0], rows.iterrows()):
        robot = make({p: float(row[p]) for p in parameters})
        ws = robot.workspace(phi)
        _workspace_patch(ax, ws)
        if ws["bounds"] is not None:
            _singular_curve(ax, robot, phi, label="det $J_A$ = 0")
        draw_mechanism(ax, robot, robot.home_pose)
        ax.set_aspect("equal", adjustable="box")
        ax.grid(True, lw=0.4, alpha=0.5)
        text = ", ".join(f"{p} {row[p]:.3g}" for p in parameters)
        ax.set_title(f"design {int(row['design'])}\n{text}", fontsize=8)
        b = robot.base
        lo, hi = b.min(axis=0), b.max(axis=0)
        if ws["bounds"] is not None:
            x0, x1, y0, y1 = ws["bounds"]
            lo, hi = np.minimum(lo, [x0, y0]), np.maximum(hi, [x1, y1])
        m = 0.08 * float(max(hi - lo))
        ax.set_xlim(lo[0] - m, hi[0] + m)
        ax.set_ylim(lo[1] - m, hi[1] + m)
    axes[0][0].legend(fontsize=7, loc="lower left")
    return _finish(fig, path)


def plot_histogram(
    result: MonteCarloResult,
    path: str | None = None,
    *,
    metrics: Sequence[str] = ("task_rms_error", "task_peak_force"),
    bins: int = 30,
) -> Any:
    """Histograms of Monte Carlo metrics, with the asked quantiles (dashed) and the nominal
    design's value (solid).

    Raises KeyError for a metric not in the samples, ImportError without matplotlib, OSError when
    ``path`` cannot be written.
    """
    from .plot import _finish, _pyplot

    plt = _pyplot()
    fig, axes = plt.subplots(1, len(metrics), figsize=(5.2 * len(metrics), 4.0), squeeze=False)
    for ax, k in zip(axes[0], metrics):
        v = result.samples[k].to_numpy(dtype=float)
        v = v[np.isfinite(v)]
        ax.hist(v, bins=bins, color="tab:blue", alpha=0.7)
        for q, val in result.quantiles[k].items():
            ax.axvline(val, color="k", ls="--", lw=1.0)
            ax.annotate(f"q{q:g}", (val, ax.get_ylim()[1] * 0.92), fontsize=7, rotation=90)
        ax.axvline(float(result.nominal[k].iloc[0]), color="tab:red", lw=1.5, label="nominal")
        ax.set_xlabel(_label(k))
        ax.set_ylabel("plants")
        ax.legend(fontsize=8)
        ax.grid(True, lw=0.4, alpha=0.5)
    fig.suptitle(f"Monte Carlo over tolerances: {len(result.samples)} plants")
    return _finish(fig, path)
