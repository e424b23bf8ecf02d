"""The report's time-domain figures (CLIK: figures 2.3–2.8; control: figures 4.1–4.16),
drawn from a result (``ScenarioResult``, ``ClikResult``, ``Trajectory``) or from a log read
back by ``rpr3.read_log`` (a mapping with the same names). Re-exported by ``rpr3.plot``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ._rpr3 import Robot

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

_LAW_COLORS = {"inverse": "tab:blue", "transpose": "tab:orange", "damped": "tab:green"}
_XYPHI = ("x", "y", "φ")


def _get(result: Any, name: str) -> np.ndarray | None:
    """An array of a result object or of a mapping (a log read back), or None."""
    if isinstance(result, Mapping):
        v = result.get(name)
    else:
        v = getattr(result, name, None)
        signals = getattr(result, "signals", None)  # a LogData read back by rpr3.read_log
        if v is None and isinstance(signals, Mapping):
            v = signals.get(name)
    return None if v is None else np.asarray(v)


def _outcome(result: Any) -> str | None:
    """The run's outcome: an attribute, a mapping entry, or a log's run metadata."""
    if isinstance(result, Mapping):
        o = result.get("outcome")
    else:
        o = getattr(result, "outcome", None)
        meta = getattr(result, "metadata", None)
        if o is None and isinstance(meta, Mapping):
            o = meta.get("rpr3.run", {}).get("outcome")
    return o if isinstance(o, str) else None


def _series(result: Any, *names: str) -> np.ndarray:
    for n in names:
        v = _get(result, n)
        if v is not None:
            return v
    raise ValueError(f"result has none of {names}")


def _plt() -> Any:
    from .plot import _pyplot

    return _pyplot()


def _finish(fig: Figure, path: str | None) -> Figure:
    from .plot import _finish as finish

    return finish(fig, path)


def clik_figure(
    runs: Any | Mapping[str, Any],
    *,
    title: str = "CLIK",
    path: str | None = None,
) -> Figure:
    """The report's CLIK figures (2.3–2.8): the pose error (x, y, φ) and det J_A against time,
    one line per run. ``runs``: one result, or a mapping label → result (e.g. one per law or
    per gain). A run the inverse law stopped at a singularity ends early; its end is marked.

    Raises ValueError when a result has none of the series drawn, ImportError without matplotlib,
    OSError when ``path`` cannot be written.
    """
    plt = _plt()
    if not isinstance(runs, Mapping) or "t" in runs or hasattr(runs, "signals"):
        runs = {"": runs}
    fig, axes = plt.subplots(4, 1, figsize=(8.0, 9.0), sharex=True)
    for k, (label, r) in enumerate(runs.items()):
        t = _series(r, "t")
        e = _series(r, "pose_error")
        det = _series(r, "det_jacobian")
        color = _LAW_COLORS.get(label.split(",")[0].strip(), f"C{k}")
        for i in range(3):
            axes[i].plot(t, e[:, i], color=color, lw=1.3, label=label or None)
        axes[3].plot(t, det, color=color, lw=1.3, label=label or None)
        outcome = _outcome(r)
        if outcome is not None and outcome.startswith("singular") and len(t):
            for ax in axes:
                ax.axvline(t[-1], color=color, ls=":", lw=1.0)
            axes[3].annotate(
                "inverse law stops",
                (t[-1], det[-1]),
                textcoords="offset points",
                xytext=(5, 5),
                fontsize=8,
                color=color,
            )
    units = ("length", "length", "rad")
    for i in range(3):
        axes[i].set_ylabel(f"{_XYPHI[i]}_d − x̂_{_XYPHI[i]} [{units[i]}]")
        axes[i].axhline(0.0, color="0.6", lw=0.6)
        axes[i].grid(alpha=0.3)
    axes[3].axhline(0.0, color="k", lw=0.8)
    axes[3].set_ylabel("det J_A")
    axes[3].set_xlabel("t [s]")
    axes[3].grid(alpha=0.3)
    axes[0].set_title(f"{title}: pose error and det J_A")
    if any(runs.keys()):
        axes[0].legend(fontsize=8, loc="upper right")
    return _finish(fig, path)


def path_panel(ax: Any, robot: Robot, pose: np.ndarray, ref: np.ndarray | None, title: str) -> None:
    """The path panel of the run figures: the mechanism at the first and last poses (when
    there are any), the reference's path (when given) and the platform's, in ``ax``. Raises
    nothing of its own."""
    from .plot import draw_mechanism

    if len(pose):
        draw_mechanism(ax, robot, pose[0], color="0.55", label="start", alpha=0.8)
        draw_mechanism(ax, robot, pose[-1], color="tab:blue", label="end", base=False)
    if ref is not None:
        ax.plot(ref[:, 0], ref[:, 1], color="tab:red", ls="--", lw=1.2, label="reference x_d")
    ax.plot(pose[:, 0], pose[:, 1], color="tab:blue", lw=1.2, label="platform x")
    ax.set_aspect("equal")
    ax.set_xlabel("x [length]")
    ax.set_ylabel("y [length]")
    ax.set_title(f"{title}: path")
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(alpha=0.3)


def control_figure(
    result: Any,
    robot: Robot | None = None,
    *,
    title: str = "Computed-torque control",
    path: str | None = None,
) -> Figure:
    """The report's control figures (4.1–4.16) on one page: the mechanism's path (the
    platform's and the reference's, the mechanism drawn at the start and the end), the joint
    errors q_d − q, the pose errors x_d − x and the actuator forces, against time.

    Raises ValueError when a result has none of the series drawn, ImportError without matplotlib,
    OSError when ``path`` cannot be written.
    """
    plt = _plt()

    robot = Robot.reference() if robot is None else robot
    from .plot import _check_robot

    _check_robot(robot)
    t = _series(result, "t")
    pose = _series(result, "pose")
    ref = _get(result, "reference")
    fig = plt.figure(figsize=(12.0, 8.0))
    gs = fig.add_gridspec(3, 2, width_ratios=[1.0, 1.25])
    path_panel(fig.add_subplot(gs[:, 0]), robot, pose, ref, title)
    je = _get(result, "joint_error")
    pe = _get(result, "pose_error")
    f = _get(result, "force")
    ax_j = fig.add_subplot(gs[0, 1])
    if je is not None and len(je):
        for i in range(3):
            ax_j.plot(t, je[:, i], lw=1.2, label=f"leg {i + 1}")
    ax_j.set_ylabel("q_d − q [length]")
    ax_j.set_title("joint errors")
    ax_p = fig.add_subplot(gs[1, 1], sharex=ax_j)
    if pe is not None and len(pe):
        ax_p.plot(t, pe[:, 0], lw=1.2, label="x")
        ax_p.plot(t, pe[:, 1], lw=1.2, label="y")
        ax2 = ax_p.twinx()
        ax2.plot(t, pe[:, 2], lw=1.2, color="tab:green", ls="--", label="φ")
        ax2.set_ylabel("φ_d − φ [rad]")
        ax2.legend(fontsize=8, loc="lower right")
    ax_p.set_ylabel("x_d − x [length]")
    ax_p.set_title("pose errors")
    ax_f = fig.add_subplot(gs[2, 1], sharex=ax_j)
    if f is not None and len(f):
        for i in range(3):
            ax_f.plot(t, f[:, i], lw=1.1, label=f"τ{i + 1}")
    ax_f.set_ylabel("force [force]")
    ax_f.set_xlabel("t [s]")
    ax_f.set_title("actuator forces")
    for ax in (ax_j, ax_p, ax_f):
        ax.grid(alpha=0.3)
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.legend(fontsize=8, loc="upper right")
    return _finish(fig, path)


def mechanism_at(
    result: Any,
    times: Sequence[float],
    robot: Robot | None = None,
    *,
    title: str = "The mechanism",
    path: str | None = None,
) -> Figure:
    """The mechanism drawn at chosen instants of a run (nearest samples), with the
    platform's path.

    Raises ValueError for empty ``times`` or a result without poses, ImportError without
    matplotlib, OSError when ``path`` cannot be written.
    """
    plt = _plt()
    from .plot import draw_mechanism

    robot = Robot.reference() if robot is None else robot
    from .plot import _check_robot

    _check_robot(robot)
    t = _series(result, "t")
    pose = _series(result, "pose")
    if not len(times):
        raise ValueError("times must not be empty")
    fig, ax = plt.subplots(figsize=(7.0, 6.5))
    ax.plot(pose[:, 0], pose[:, 1], color="0.4", lw=1.0, label="platform path")
    for k, tk in enumerate(times):
        i = int(np.argmin(np.abs(t - tk)))
        draw_mechanism(
            ax, robot, pose[i], color=f"C{k % 10}", label=f"t = {t[i]:.2f} s", base=(k == 0)
        )
    ax.set_aspect("equal")
    ax.set_xlabel("x [length]")
    ax.set_ylabel("y [length]")
    ax.set_title(title)
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(alpha=0.3)
    return _finish(fig, path)


def scenario_figure(result: Any, robot: Robot | None = None, *, path: str | None = None) -> Figure:
    """The figure that fits a scenario: ``clik_figure`` for ``clik-*``, ``control_figure``
    for ``control-*``.

    Raises ValueError when the result has none of the series drawn, ImportError without
    matplotlib, OSError when ``path`` cannot be written.
    """
    name = result.get("name", "") if isinstance(result, Mapping) else getattr(result, "name", "")
    if str(name).startswith("clik"):
        return clik_figure(result, title=str(name), path=path)
    return control_figure(result, robot, title=str(name) or "control", path=path)
