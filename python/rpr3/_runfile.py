"""Run files from Python: :func:`run_file` and the outputs a run file names."""

from __future__ import annotations

import os
import pathlib
from collections.abc import Mapping

from . import _rpr3
from ._rpr3 import Robot, RunFile, ScenarioResult


def fmt_figure(v: object, digits: int = 4) -> str:
    """A summary figure as the summaries print it: ``—`` for none, a float to ``digits``
    significant digits, anything else as ``str``. Raises nothing of its own."""
    if v is None:
        return "—"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


# The units of a run summary's figures (docs/model.md, "Conventions at a glance": forces are in
# mass · length / s² of the robot's units).
SUMMARY_UNITS = {
    "final_error": "length",
    "peak_error": "length",
    "settling_time": "s",
    "min_abs_det": "length",
    "peak_force": "force",
    "limits_active_fraction": "1",
}

# Why a summary's settling time can be empty.
NO_SETTLING = (
    "settling time — : the error never stays within 1 % of its initial value (a tracking run "
    "follows a moving reference, or the run stopped), or the run starts on its reference"
)


# The same as a sentence of its own, for the summaries' notes.
NO_SETTLING_NOTE = NO_SETTLING[0].upper() + NO_SETTLING[1:] + "."


def summary_lines(summary: Mapping[str, object]) -> list[str]:
    """A run summary's figures as the command prints them, one line each with its unit, and a
    line saying why the settling time is empty when it is. Raises nothing of its own."""
    lines = [
        f"  {k:24s} {fmt_figure(v, 3)} [{SUMMARY_UNITS.get(k, '?')}]" for k, v in summary.items()
    ]
    if summary.get("settling_time", 0.0) is None:
        lines.append(f"  ({NO_SETTLING})")
    return lines


def summary_markdown(run: RunFile, result: ScenarioResult) -> str:
    """The summary of one ``run`` and its ``result`` as Markdown: what was run, how it ended, the
    error figures. Raises nothing of its own.
    """
    s = result.summary
    lines = [
        f"# rpr3 run: {run.name}",
        "",
        f"- robot: {run.robot_source}",
        f"- law: {run.law}",
        f"- duration: {run.duration:g} s, {len(result)} samples",
        f"- outcome: {result.outcome}",
        f"- verdict: {result.verdict} (tolerance {result.tolerance:.3g} length units)",
        "",
        "Errors are ‖(x̃, ỹ, ℓφ̃)‖ in length units (ℓ = the platform radius); det J_A in length "
        "units; forces in the robot's force unit (mass · length / s²).",
        "",
        "| final error | peak error | settling [s] | min abs det J_A | peak force | limits active |",
        "|---|---|---|---|---|---|",
        f"| {fmt_figure(s['final_error'])} | {fmt_figure(s['peak_error'])} | {fmt_figure(s['settling_time'])} | "
        f"{fmt_figure(s['min_abs_det'])} | {fmt_figure(s['peak_force'])} | "
        f"{100 * s['limits_active_fraction']:.1f} % |",
    ]
    if s["settling_time"] is None:
        lines += ["", NO_SETTLING_NOTE]
    return "\n".join(lines) + "\n"


def write_outputs(
    run: RunFile, result: ScenarioResult, out: str | os.PathLike[str]
) -> list[pathlib.Path]:
    """Write the outputs ``run`` names (log, picture, summary) for ``result`` under the folder
    ``out`` (their folders created: ``run.check_outputs(out)`` checks before a run that they
    can be); returns the paths written. The picture needs matplotlib (``rpr3[plot]``). Raises
    OSError when a file cannot be written, ImportError for a picture without matplotlib.
    """
    folder = pathlib.Path(out)
    written = []
    outputs = run.outputs
    for name in outputs.values():
        if name:
            (folder / str(name)).parent.mkdir(parents=True, exist_ok=True)
    if outputs["log"]:
        path = folder / outputs["log"]
        result.to_mcap(str(path), run.robot)
        written.append(path)
    if outputs["picture"]:
        import matplotlib.pyplot as plt

        from . import plot

        path = folder / outputs["picture"]
        plot.run(result, str(path), robot=run.robot, title=run.name)
        plt.close("all")
        written.append(path)
    if outputs["summary"]:
        path = folder / outputs["summary"]
        path.write_text(summary_markdown(run, result), encoding="utf-8")
        written.append(path)
    return written


def run_file(
    path: str | os.PathLike[str],
    *,
    robot: Robot | None = None,
    out: str | os.PathLike[str] | None = ".",
) -> ScenarioResult:
    """Run a run file (TOML: see the README's "Run files") and write the outputs it names
    (its ``[output]`` table: log, picture, summary) under the folder ``out`` (default the
    current folder; ``None`` writes nothing).

    ``robot`` replaces the robot the file names (references relative to the home pose follow
    it). Before the run, its reference is checked against the strokes (``RunFile.check``) and
    its outputs against ``out`` (``RunFile.check_outputs``). Returns the ``ScenarioResult``
    (time series, ``outcome``, ``summary``). Raises ``ValueError`` naming the file, the key and
    the line for a bad file, a reference that leaves the strokes or an output that cannot be
    written; ``OSError`` when a file cannot be read or written.
    """
    run = _rpr3.load_run(path, robot)
    run.check()
    if out is not None:
        run.check_outputs(out)
    result = run.run()
    if out is not None:
        write_outputs(run, result, out)
    return result
