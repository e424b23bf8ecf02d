"""The ``rpr3 log …`` subcommands and the ``--live`` option of ``rpr3 run``.

- ``rpr3 log repair FILE [--output OUT]``: rewrite a log cut short by a crash into a complete,
  indexed MCAP file (every finished chunk) that Foxglove opens and seeks.
- ``rpr3 log info FILE``: what a log holds (steps, topics, events, whether it is whole).
- ``rpr3 run SCENARIO --live [--port PORT] [--speed S] [--wait S]``: the run served to
  Foxglove ("Open connection → Foxglove WebSocket → ws://localhost:PORT") with the topics and
  schemas of its log, paced to wall time at ``speed`` (the defaults: the core's,
  ``rpr3._rpr3.defaults()``, shown by ``--help``).
"""

from __future__ import annotations

import argparse
import sys

import rpr3
from rpr3 import _rpr3


def add_live_arguments(run: argparse.ArgumentParser) -> None:
    """Add the live-view options of ``rpr3 run`` (``--live``, ``--port``, ``--host``, ``--speed``,
    ``--wait``) to the parser ``run``. Raises nothing.
    """
    g = run.add_argument_group("live view (Foxglove: Open connection → ws://localhost:PORT)")
    g.add_argument("--live", action="store_true", help="serve the run to Foxglove as it plays")
    d = _rpr3.defaults()
    g.add_argument(
        "--port",
        type=int,
        default=d["live_port"],
        help=f"WebSocket port (default {d['live_port']})",
    )
    g.add_argument(
        "--host", default=d["live_host"], help=f"address to listen on (default {d['live_host']})"
    )
    g.add_argument(
        "--speed",
        type=float,
        default=d["live_speed"],
        help=f"simulated seconds per second (default {d['live_speed']:g})",
    )
    g.add_argument(
        "--wait",
        type=float,
        default=d["live_wait"],
        help=f"seconds to wait for Foxglove to connect before playing (default {d['live_wait']:g}; "
        "0: play at once)",
    )


def serve(result: object, robot: rpr3.Robot, args: argparse.Namespace) -> None:
    """Serve a finished run ``result`` live on ``robot``, as ``rpr3 run --live`` asked in ``args``.
    Raises ValueError for a bad speed, rpr3.LogError when the server cannot start (the port is
    taken).
    """
    with rpr3.LiveServer(args.port, host=args.host, speed=args.speed) as server:
        print(f"live view on {server.url}: in Foxglove, Open connection → Foxglove WebSocket")
        if args.wait > 0:
            print(f"waiting up to {args.wait:g} s for a client …", flush=True)
            if not server.wait_for_client(timeout=args.wait):
                print("no client connected; playing anyway", flush=True)
        stats = rpr3.serve_live(result, server, robot)  # type: ignore[arg-type]
        print(f"served {stats['steps']} steps ({stats['messages']} messages)", flush=True)
    if server.cut_off:
        n, them = server.cut_off, "them" if server.cut_off > 1 else "it"
        print(
            f"{n} client{'s' if n > 1 else ''} had stopped reading and {'were' if n > 1 else 'was'} "
            f"cut off at the end (the messages queued for {them} dropped)"
        )


def cmd_repair(args: argparse.Namespace) -> int:
    """``rpr3 log repair FILE [--output OUT]``: make a log cut short whole; returns 0. Raises
    OSError when a file cannot be read or written, rpr3.LogError when it is not an MCAP file.
    """
    r = rpr3.repair_log(args.file, args.output)
    if r["already_complete"]:
        print(f"{args.file}: already complete, left as it is")
        return 0
    print(
        f"{r['path']}: repaired — {r['steps']} steps, {r['messages']} messages in {r['chunks']} "
        f"finished chunks kept ({r['bytes_in']} bytes read, {r['bytes_out']} written)"
    )
    if r["stopped"]:
        print(f"  the damaged file stopped: {r['stopped']}")
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    """``rpr3 log info FILE``: print the steps, topics and events of a log; returns 0. Raises
    OSError when it cannot be read, rpr3.LogError when it is not an rpr3 log.
    """
    log = rpr3.read_log(args.file)
    state = "complete" if log.complete else f"cut short ({log.stopped})"
    t = log.t
    span = f"t = {t[0]:g} … {t[-1]:g} s" if len(t) else "no steps"
    print(f"{args.file}: {len(log)} steps, {span}, {state}")
    for topic, n in log.topics.items():
        print(f"  {topic:20s} {n}")
    for t_ev, level, message in log.events:
        print(f"  [{t_ev:8.3f} s] {level:7s} {message}")
    if not log.complete:
        print("  `rpr3 log repair` makes it a whole, indexed file for Foxglove")
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``rpr3 log …`` to the command's subparsers ``sub``. Raises nothing."""
    log = sub.add_parser("log", help="MCAP logs: repair one cut short, show what one holds")
    lsub = log.add_subparsers(dest="log_command", required=True)
    rep = lsub.add_parser("repair", help="rewrite a log cut short into a whole, indexed one")
    rep.add_argument("file")
    rep.add_argument("--output", "-o", help="write here instead of over FILE")
    rep.set_defaults(func=cmd_repair)
    info = lsub.add_parser("info", help="steps, topics, events of a log")
    info.add_argument("file")
    info.set_defaults(func=cmd_info)


def main(argv: list[str] | None = None) -> int:
    """``python -m rpr3._cli_log …`` (the same as ``rpr3 log …``) on ``argv``: returns the exit
    status, 1 for an error (printed). Raises SystemExit only through argparse.
    """
    p = argparse.ArgumentParser(prog="rpr3")
    register(p.add_subparsers(dest="command", required=True))
    args = p.parse_args(argv)
    try:
        return int(args.func(args))
    except (OSError, ValueError, rpr3.Error) as e:
        print(f"rpr3 log: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main(["log", *sys.argv[1:]]))
