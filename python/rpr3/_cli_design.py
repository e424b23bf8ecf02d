"""``rpr3 design sweep SPEC.toml --out DIR`` and ``rpr3 design optimize SPEC.toml --out DIR``.

The spec (TOML) names the family of designs, the parameters and their bounds, the metrics'
settings, the task, and for ``optimize`` the objectives and constraints::

    family = "reference"            # rpr3.design.reference_family, or "package.module:function"
    n = 16384                       # sweep: designs (Sobol points)
    method = "sobol"                # sobol | grid | random
    seed = 0
    chunk_size = 256                # optional

    [parameters]                    # name = [low, high]
    base_side = [80.0, 120.0]
    platform_side = [5.0, 30.0]

    [metrics]                       # rpr3.design.evaluate's settings
    orientations = [0.0, 0.5]
    grid_nodes = 31

    [task]                          # optional: rpr3.design.Task's fields
    scenario = "control-operational-test1"
    duration = 2.0

    [optimize]                      # optimize only
    objectives = { singularity_free_area = "max", task_peak_force = "min" }
    constraints = { task_completed = [1, "none"] }   # [low, high], "none" for an open side
    pop_size = 40
    n_gen = 20

``--scheduler ADDRESS`` runs the chunks on that Dask scheduler; ``--workers N`` starts a
LocalCluster of N worker processes (one thread each) for the run. Writes into DIR: the
table (``sweep.parquet`` / ``pareto.parquet`` and ``history.parquet``), a Markdown summary
(``summary.md``) and pictures (PNG).
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import pathlib
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

_TOP = {"family", "n", "method", "seed", "chunk_size", "parameters", "metrics", "task", "optimize"}


def _load_toml(path: str) -> dict:
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover - Python < 3.11
        import tomli as tomllib  # type: ignore[import-not-found, no-redef, unused-ignore]
    try:
        with open(path, "rb") as f:
            spec = tomllib.load(f)
    except OSError as e:
        raise ValueError(f"{path}: {e.strerror}") from e
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{path}: not valid TOML ({e})") from e
    unknown = set(spec) - _TOP
    if unknown:
        raise ValueError(f"{path}: unknown keys {sorted(unknown)}; known: {sorted(_TOP)}")
    if not isinstance(spec.get("parameters"), dict) or not spec["parameters"]:
        raise ValueError(f"{path}: [parameters] must name at least one parameter = [low, high]")
    return spec


def family(name: str) -> Callable[[dict], Any]:
    """The design family ``name``: ``"reference"`` → :func:`rpr3.design.reference_family`;
    ``"pkg.mod:func"`` → that function (it must be importable on the Dask workers too). Raises
    ValueError for a name that is neither or a function that cannot be imported.
    """
    from . import design

    if name == "reference":
        return design.reference_family
    if ":" not in name:
        raise ValueError(f'family must be "reference" or "package.module:function", got {name!r}')
    mod, _, fn = name.partition(":")
    try:
        f = getattr(importlib.import_module(mod), fn)
    except (ImportError, AttributeError) as e:
        raise ValueError(f"family {name!r}: {e}") from e
    if not callable(f):
        raise ValueError(f"family {name!r} is not callable")
    return f


def _open(value: Any) -> float | None:
    return None if value in (None, "none", "None") else float(value)


def _settings(spec: dict) -> dict:
    s = dict(spec.get("metrics", {}))
    if "task" in spec:
        s["task"] = dict(spec["task"])
    return s


class _Cluster:
    """The Dask client of a run: a scheduler's address, a LocalCluster of N processes, or
    none (this process, all cores)."""

    def __init__(self, scheduler: str | None, workers: int | None) -> None:
        self.cluster = None
        self.client = None
        if scheduler and workers:
            raise ValueError("give --scheduler or --workers, not both")
        if scheduler or workers:
            from distributed import Client, LocalCluster

            if scheduler:
                self.client = Client(scheduler)
            else:
                self.cluster = LocalCluster(
                    n_workers=int(workers or 1),
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                )
                self.client = Client(self.cluster)

    def close(self) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _timed_on_cluster(args: argparse.Namespace, run: Callable[[Any], Any]) -> tuple[Any, float]:
    """``run(client)`` on the Dask client ``--scheduler`` or ``--workers`` name (closed after):
    its result and its wall time (s)."""
    cluster = _Cluster(args.scheduler, args.workers)
    try:
        t0 = time.perf_counter()
        result = run(cluster.client)
        return result, time.perf_counter() - t0
    finally:
        cluster.close()


def _summary(
    path: pathlib.Path, title: str, spec_path: str, df: Any, seconds: float, extra: str = ""
) -> None:
    from . import __version__
    from .design import METRICS

    lines = [
        f"# {title}",
        "",
        f"rpr3 {__version__}, spec `{spec_path}`, {len(df)} designs in {seconds:.1f} s "
        f"({len(df) / max(seconds, 1e-9):.0f} designs/s, wall time of the whole run).",
        "",
        "| metric | unit | min | median | max | NaN/NA |",
        "|---|---|---|---|---|---|",
    ]
    for k, m in METRICS.items():
        v = df[k].astype("float64").to_numpy(na_value=np.nan)
        ok = v[np.isfinite(v)]
        if ok.size:
            lines.append(
                f"| {k} | {m.unit} | {ok.min():.4g} | {np.median(ok):.4g} | {ok.max():.4g} "
                f"| {v.size - ok.size} |"
            )
        else:
            lines.append(f"| {k} | {m.unit} | | | | {v.size} |")
    invalid = int((df["error"] != "").sum())
    lines += ["", f"Designs the family rejected: {invalid}.", ""]
    if extra:
        lines += [extra, ""]
    path.write_text("\n".join(lines))


def _sweep_pictures(out: pathlib.Path, df: Any, names: list[str]) -> list[str]:
    from .plot import _finish, _pyplot

    plt = _pyplot()
    wrote = []
    metrics = [
        k
        for k in (
            "workspace_area",
            "singularity_free_area",
            "conditioning_mean",
            "task_peak_force",
            "task_rms_error",
        )
        if df[k].notna().any()
    ]
    d = len(names)
    fig, axes = plt.subplots(len(metrics), d, figsize=(3.2 * d, 2.6 * len(metrics)), squeeze=False)
    for i, k in enumerate(metrics):
        for j, p in enumerate(names):
            ax = axes[i][j]
            ax.scatter(df[p], df[k].astype(float), s=2, alpha=0.4, color="tab:blue")
            if i == len(metrics) - 1:
                ax.set_xlabel(p)
            if j == 0:
                ax.set_ylabel(k, fontsize=8)
            ax.grid(True, lw=0.4, alpha=0.5)
    fig.suptitle(f"Sweep: {len(df)} designs — metrics against parameters")
    _finish(fig, str(out / "sweep_scatter.png"))
    plt.close(fig)
    wrote.append("sweep_scatter.png")
    fig, axes = plt.subplots(1, len(metrics), figsize=(3.6 * len(metrics), 3.0), squeeze=False)
    for ax, k in zip(axes[0], metrics):
        v = df[k].astype("float64").to_numpy(na_value=np.nan)
        ax.hist(v[np.isfinite(v)], bins=40, color="tab:green", alpha=0.8)
        ax.set_xlabel(k, fontsize=8)
        ax.grid(True, lw=0.4, alpha=0.5)
    _finish(fig, str(out / "sweep_histograms.png"))
    plt.close(fig)
    wrote.append("sweep_histograms.png")
    return wrote


def _study(
    spec: dict, out: str
) -> tuple[Callable[[dict], Any], pathlib.Path, dict[str, tuple[float, float]]]:
    """What a study's spec sets up: its family's constructor, the output folder (created) and
    the parameters' bounds."""
    make = family(spec.get("family", "reference"))
    folder = pathlib.Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    bounds = {k: tuple(v) for k, v in spec["parameters"].items()}
    return make, folder, bounds


def cmd_sweep(args: argparse.Namespace) -> int:
    """``rpr3 design sweep SPEC.toml``: the sweep of the spec → ``sweep.parquet``, pictures and
    ``summary.md`` in ``--out``, on ``--workers`` local processes or a ``--scheduler``; returns
    0. Raises ValueError for a bad spec (naming the file and key), OSError for files, ImportError
    without the ``rpr3[design]`` extra.
    """
    from . import design

    spec = _load_toml(args.spec)
    make, out, bounds = _study(spec, args.out)
    df, seconds = _timed_on_cluster(
        args,
        lambda client: design.sweep(
            make,
            bounds,
            int(spec.get("n", 1024)),
            method=spec.get("method", "sobol"),
            seed=int(spec.get("seed", 0)),
            client=client,
            out=out / "sweep.parquet",
            resume=not args.no_resume,
            chunk_size=spec.get("chunk_size"),
            progress=not args.quiet,
            **_settings(spec),
        ),
    )
    pictures = _sweep_pictures(out, df, list(bounds))
    where = (
        f"scheduler {args.scheduler}"
        if args.scheduler
        else f"LocalCluster of {args.workers} worker processes"
        if args.workers
        else "this process"
    )
    _summary(out / "summary.md", "Design sweep", args.spec, df, seconds, f"Ran on {where}.")
    print(
        f"rpr3 design sweep: {len(df)} designs in {seconds:.1f} s → {out / 'sweep.parquet'}, "
        f"{', '.join(pictures)}, summary.md"
    )
    return 0


def cmd_optimize(args: argparse.Namespace) -> int:
    """``rpr3 design optimize SPEC.toml``: NSGA-II over the spec's parameters → ``pareto.parquet``,
    ``history.parquet``, pictures and ``summary.md`` in ``--out``; returns 0. Raises ValueError
    for a bad spec (naming the file and key), OSError for files, ImportError without the
    ``rpr3[design]`` extra.
    """
    from . import design

    spec = _load_toml(args.spec)
    opt = dict(spec.get("optimize", {}))
    if "objectives" not in opt:
        raise ValueError(f'{args.spec}: [optimize] needs objectives = {{ metric = "max" }}')
    make, out, bounds = _study(spec, args.out)
    constraints = {k: (_open(v[0]), _open(v[1])) for k, v in opt.get("constraints", {}).items()}
    res, seconds = _timed_on_cluster(
        args,
        lambda client: design.optimize(
            make,
            bounds,
            dict(opt["objectives"]),
            constraints,
            pop_size=int(opt.get("pop_size", 40)),
            n_gen=int(opt.get("n_gen", 20)),
            seed=int(spec.get("seed", 0)),
            client=client,
            chunk_size=spec.get("chunk_size"),
            progress=not args.quiet,
            **_settings(spec),
        ),
    )
    meta = {
        "kind": "optimize",
        "parameters": {k: list(v) for k, v in bounds.items()},
        "objectives": res.objectives,
        "constraints": {k: list(v) for k, v in res.constraints.items()},
        "seed": int(spec.get("seed", 0)),
        "settings": res.settings,
    }
    design.write_parquet(res.pareto, out / "pareto.parquet", meta)
    design.write_parquet(res.history, out / "history.parquet", meta)
    from .plot import _pyplot

    plt = _pyplot()
    plt.close(res.plot_front(str(out / "pareto_front.png")))
    if len(res.pareto):
        plt.close(res.plot_designs(str(out / "best_designs.png"), k=3))
    cols = ["design", *res.parameters, *res.objectives]
    table = res.pareto[cols].head(20).to_string(index=False) if len(res.pareto) else "(none)"
    _summary(
        out / "summary.md",
        "Design optimisation (NSGA-II)",
        args.spec,
        res.history,
        seconds,
        f"Objectives {json.dumps(res.objectives)}, constraints "
        f"{json.dumps({k: list(v) for k, v in res.constraints.items()})}.\n\n"
        f"Pareto set ({len(res.pareto)} designs):\n\n```\n{table}\n```",
    )
    print(
        f"rpr3 design optimize: {len(res.history)} designs evaluated, {len(res.pareto)} on the "
        f"front, {seconds:.1f} s → {out}"
    )
    return 0


def register(sub: Any) -> None:
    """Add ``design sweep`` and ``design optimize`` to the ``rpr3`` command's subparsers ``sub``.
    Raises nothing.
    """
    d = sub.add_parser("design", help="design studies: sweeps and optimisation (rpr3[design])")
    dsub = d.add_subparsers(dest="design_command", required=True)
    for name, func, text in (
        ("sweep", cmd_sweep, "evaluate the designs of a spec's sweep → Parquet, pictures"),
        ("optimize", cmd_optimize, "NSGA-II over a spec's parameters → Pareto set, pictures"),
    ):
        p = dsub.add_parser(name, help=text)
        p.add_argument("spec", help="the study's TOML spec")
        p.add_argument("--out", required=True, help="output folder")
        p.add_argument("--scheduler", help="a Dask scheduler's address (tcp://host:port)")
        p.add_argument(
            "--workers", type=int, help="start a Dask LocalCluster of N worker processes"
        )
        p.add_argument("--quiet", action="store_true", help="no progress bar")
        if name == "sweep":
            p.add_argument(
                "--no-resume", action="store_true", help="ignore rows of an earlier run in DIR"
            )
        p.set_defaults(func=func)


def _finite(v: float) -> bool:
    return math.isfinite(v)


def add_commands(sub: Any, common: Any) -> None:
    """The ``rpr3`` command's hook (``COMMAND_MODULES``): adds ``design sweep|optimize`` to ``sub``
    (``common`` unused). Raises nothing.
    """
    register(sub)
