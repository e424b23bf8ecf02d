"""BENCHMARKS.md's first table, regenerated from the benchmark outputs of one run.

    .venv/bin/python benches/collect.py --run     # run every bench, then write the table (~15 min)
    .venv/bin/python benches/collect.py           # rewrite the table from the outputs on disk
    .venv/bin/python benches/collect.py --print   # print it instead of writing BENCHMARKS.md

``--run`` runs, one after the other and nothing else: ``cargo bench -p rpr3-core`` (every
criterion bench of the core), ``benches/compare_peers.py --json`` (rpr3 against Pinocchio and
MuJoCo in one process). The table is then built from
criterion's medians (``target/criterion/<row>/new/estimates.json``) and the peers' JSON
(``target/bench-peers.json``), and written between the markers ``<!-- table:begin -->`` and
``<!-- table:end -->`` of BENCHMARKS.md: the machine, the five ratio targets (each a ratio of
two figures of the same run), the peers side by side, and every criterion row.

Run it while nothing else runs on the machine: the ratios are side by side, the absolute
figures are only as good as the machine was quiet.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import pathlib
import platform
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
CRITERION = ROOT / "target" / "criterion"
PEERS = ROOT / "target" / "bench-peers.json"
DOC = ROOT / "BENCHMARKS.md"
BEGIN, END = "<!-- table:begin -->", "<!-- table:end -->"


def fmt(seconds: float) -> str:
    ns = seconds * 1e9
    if ns < 1e3:
        return f"{ns:.1f} ns"
    if ns < 1e6:
        return f"{ns / 1e3:.2f} µs"
    if ns < 1e9:
        return f"{ns / 1e6:.2f} ms"
    return f"{ns / 1e9:.2f} s"


def criterion_medians(root: pathlib.Path = CRITERION) -> dict[str, float]:
    """Every criterion row's median (s), keyed by its id (``group/function``)."""
    rows = {}
    for est in sorted(root.glob("**/new/estimates.json")):
        bench = est.parent.parent.relative_to(root).as_posix()
        rows[bench] = json.loads(est.read_text())["median"]["point_estimate"] * 1e-9
    return rows


def machine() -> list[tuple[str, str]]:
    def cmd(*args: str) -> str:
        try:
            return subprocess.run(args, capture_output=True, text=True, check=True).stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            return "unknown"

    model = "unknown"
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return [
        ("CPU", f"{model}, {os.cpu_count()} logical CPUs"),
        ("Kernel", f"{platform.system()} {platform.release()}"),
        ("Compiler", cmd("rustc", "-V")),
        ("Python", platform.python_version()),
    ]


def ratios(c: dict[str, float], peers: dict) -> list[tuple[str, str, str, str, str]]:
    """The targets: (what, how measured, ratio, target, met)."""
    m = peers.get("medians_s", {})
    cores = peers.get("cpus") or os.cpu_count() or 1
    out = []

    def row(what, how, value, target, ok):
        out.append((what, how, value, target, "met" if ok else "**not met**"))

    rec = c.get("simulate_20s_1kHz_rk4/minimal_free_reused")
    bare = c.get("simulate_20s_1kHz_rk4/minimal_unrecorded")
    if rec and bare:
        row(
            "recorded 20 s run / the same loop with nothing recorded",
            f"criterion, `dynamics` bench: {fmt(rec)} / {fmt(bare)}",
            f"{rec / bare:.2f}×",
            "≤ 1.25×",
            rec / bare <= 1.25,
        )
    sim, roll = m.get("rpr3.simulate 20 s"), m.get("MuJoCo rollout 20 000 RK4 steps")
    if sim and roll:
        row(
            "MuJoCo's rollout of 20 000 RK4 steps / `rpr3.simulate` of the 20 s run",
            f"`compare_peers.py`: {fmt(roll)} / {fmt(sim)}",
            f"{roll / sim:.1f}×",
            "≥ 30×",
            roll / sim >= 30,
        )
    single = m.get("rpr3 forward_dynamics, single call")
    for peer, key in [
        ("MuJoCo `mj_forward`", "MuJoCo mj_forward (set+forward − set)"),
        ("Pinocchio `constraintDynamics`", "Pinocchio constraintDynamics"),
    ]:
        if single and m.get(key):
            row(
                f"{peer} / one Python `forward_dynamics` call",
                f"`compare_peers.py`: {fmt(m[key])} / {fmt(single)}",
                f"{m[key] / single:.1f}×",
                "≥ 10×",
                m[key] / single >= 10,
            )
    batch = m.get("rpr3 forward_dynamics, batch (N=100000) per state")
    fd = c.get("fd_minimal")
    if batch and fd:
        eff = (1 / batch) / (cores / fd)
        row(
            f"Python batch forward dynamics / ({cores} cores × the single-state Rust rate)",
            f"`compare_peers.py` batch of 10⁵: {1e-6 / batch:.2f} M/s; "
            f"criterion `fd_minimal` {fmt(fd)}: {cores} × {1e-6 / fd:.2f} M/s",
            f"{100 * eff:.0f} %",
            "≥ 60 %",
            eff >= 0.6,
        )
    kkt = c.get("fd_kkt")
    if kkt and fd:
        row(
            "KKT form / minimal form (one forward dynamics)",
            f"criterion: `fd_kkt` {fmt(kkt)} / `fd_minimal` {fmt(fd)}",
            f"{kkt / fd:.2f}×",
            "≤ 3×",
            kkt / fd <= 3,
        )
    # The family (issue: the planar family on one leg kernel): a 3-RRR against the 3-RPR, the
    # same call side by side in the `family` bench, against the 3-RPR as a Mechanism (the same
    # API) and as the Robot.
    for what, group in [
        ("inverse kinematics + J", "family_ik_plus_jacobian"),
        ("every assembly mode", "family_assembly_modes"),
        ("forward dynamics", "family_forward_dynamics"),
        ("a 20 s PD-controlled run", "family_controlled_run_20s"),
    ]:
        rrr = c.get(f"{group}/3-RRR")
        for other, label in [
            ("3-RPR", "the 3-RPR as a `Mechanism`"),
            ("3-RPR_robot", "the 3-RPR `Robot`"),
        ]:
            base = c.get(f"{group}/{other}")
            if rrr and base:
                row(
                    f"3-RRR / {label}: {what}",
                    f"criterion, `family` bench: {fmt(rrr)} / {fmt(base)}",
                    f"{rrr / base:.2f}×",
                    "≤ 1.5×",
                    rrr / base <= 1.5,
                )
    return out


def table(c: dict[str, float], peers: dict) -> str:
    when = datetime.datetime.fromtimestamp(
        max(
            [p.stat().st_mtime for p in CRITERION.glob("**/new/estimates.json")]
            + ([PEERS.stat().st_mtime] if PEERS.exists() else [])
        ),
        tz=datetime.timezone.utc,
    )
    lines = [
        BEGIN,
        f"*Generated by `benches/collect.py` from the run that ended {when:%Y-%m-%d %H:%M} UTC;"
        " regenerate with `.venv/bin/python benches/collect.py --run` on a quiet machine.*",
        "",
        "| Machine | |",
        "|---|---|",
    ]
    lines += [f"| {k} | {v} |" for k, v in machine()]
    v = peers.get("versions", {})
    if v:
        lines.append(
            f"| Peers | Pinocchio {v.get('pinocchio')}, MuJoCo {v.get('mujoco')} (from PyPI) |"
        )
    lines += [
        "",
        "**Targets** (each a ratio of two figures measured in the same run)",
        "",
        "| Ratio | Measured as | Value | Target | |",
        "|---|---|---|---|---|",
    ]
    lines += ["| " + " | ".join(r) + " |" for r in ratios(c, peers)]
    m = peers.get("medians_s", {})
    if m:
        lines += [
            "",
            f"**rpr3 and its peers from Python** (`compare_peers.py`, one process, "
            f"N = {peers.get('n')} random valid states, median of {peers.get('repeats')} "
            "passes; per state or per run)",
            "",
            "| Call | Median |",
            "|---|---|",
        ]
        lines += [f"| {name} | {fmt(t)} |" for name, t in m.items()]
    lines += [
        "",
        "**Every criterion row** (median of the core's benches, `cargo bench -p rpr3-core`)",
        "",
        "| Benchmark | Median |",
        "|---|---|",
    ]
    lines += [f"| `{name}` | {fmt(t)} |" for name, t in c.items()]
    lines.append(END)
    return "\n".join(lines)


def run_all() -> None:
    py = sys.executable
    steps = [
        ["cargo", "bench", "-p", "rpr3-core"],
        [py, str(ROOT / "benches" / "compare_peers.py"), "-n", "1000", "--json", str(PEERS)],
    ]
    for s in steps:
        print("+", " ".join(s), flush=True)
        subprocess.run(s, cwd=ROOT, check=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", action="store_true", help="run every benchmark first")
    ap.add_argument("--print", action="store_true", help="print the table, don't write it")
    args = ap.parse_args()
    if args.run:
        run_all()
    c = criterion_medians()
    if not c:
        sys.exit(f"no criterion results under {CRITERION}: run with --run")
    peers = json.loads(PEERS.read_text()) if PEERS.exists() else {}
    t = table(c, peers)
    if args.print:
        print(t)
        return
    doc = DOC.read_text()
    if BEGIN in doc and END in doc:
        head, rest = doc.split(BEGIN, 1)
        doc = head + t + rest.split(END, 1)[1]
    else:
        title, _, body = doc.partition("\n")
        doc = f"{title}\n\n{t}\n{body}"
    DOC.write_text(doc)
    print(f"wrote the table into {DOC.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
