"""Fuzz every public entry point of ``rpr3``, ``rpr3.ident`` and ``rpr3.plot``.

Every call must end, within a time limit, with finite values or one of the allowed
exceptions: ``ValueError``, ``TypeError``, ``OverflowError``, ``OSError`` or an
``rpr3.Error`` subclass (``KeyError`` only from ``LogData[...]``). The arguments come from
hypothesis strategies: plausible values (so that the calls get past validation), NaN, ±inf,
±1e308, subnormals, values just outside the accepted domain (|x| > 1e15), negative and zero
sizes, huge integers, arrays of the wrong shape or dtype, wrong types, callables that return
garbage or raise, non-existent, empty, random and truncated files, directories.

Each call runs in a worker process with a watchdog: a call that does not answer within
``RPR3_FUZZ_TIMEOUT`` seconds (default 60) fails the test, naming the call, and the worker is
killed and restarted (a hang that holds the GIL cannot be interrupted in-process). A worker
that dies (an abort) fails the test the same way.

Budget: ``RPR3_FUZZ_EXAMPLES`` calls per entry point (default 30; fixed seed, derandomised,
so CI runs the same calls every time, in two to three minutes). A longer, randomised run::

    RPR3_FUZZ_EXAMPLES=500 RPR3_FUZZ_RANDOM=1 .venv/bin/python -m pytest tests/python/test_fuzz.py

(``make fuzz-long``). The counts of calls, typed errors and values are printed at the end of
the pytest run (conftest's terminal summary) and kept in ``STATS``.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import pathlib
import pickle
import tempfile
import traceback
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

EXAMPLES = int(os.environ.get("RPR3_FUZZ_EXAMPLES", "30"))
TIMEOUT = float(os.environ.get("RPR3_FUZZ_TIMEOUT", "60"))
RANDOM = os.environ.get("RPR3_FUZZ_RANDOM", "") not in ("", "0")

STATS = {"calls": 0, "errors": 0, "values": 0, "targets": 0}

# Hypothesis warns when an argument's repr is long (a 34 kB array): expected here.
pytestmark = pytest.mark.filterwarnings("ignore::hypothesis.errors.HypothesisWarning")

FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    database=None,
    derandomize=not RANDOM,
    print_blob=False,
    suppress_health_check=list(HealthCheck),
)


# --- what the worker resolves --------------------------------------------------------------


@dataclass(frozen=True)
class Fx:
    """A value the worker builds itself (robots, controllers, files, callables, junk)."""

    name: str

    def __repr__(self) -> str:
        return f"<{self.name}>"


@dataclass(frozen=True)
class Call:
    """``target(*args, **kwargs)``; ``target`` is ``module:attr.attr`` or ``@fixture.attr``."""

    target: str
    args: tuple
    kwargs: dict

    def __repr__(self) -> str:
        a = [_short(x) for x in self.args] + [f"{k}={_short(v)}" for k, v in self.kwargs.items()]
        return f"{self.target}({', '.join(a)})"


def _short(x: Any) -> str:
    if isinstance(x, np.ndarray):
        body = np.array2string(x.ravel()[:6], threshold=6, precision=4)
        return f"array(shape={x.shape}, dtype={x.dtype}, {body})"
    r = repr(x)
    return r if len(r) < 200 else r[:200] + "…"


class UserCallbackError(Exception):
    """What the fuzzer's own raising callbacks raise: it must propagate unchanged."""


# --- the worker ----------------------------------------------------------------------------


def _fixtures(tmp: pathlib.Path) -> dict[str, Any]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import rpr3
    from rpr3 import ident

    robot = rpr3.Robot.reference()
    home = robot.home_pose
    lazy: dict[str, Any] = {}

    def cached(name, make):
        def get():
            if name not in lazy:
                lazy[name] = make()
            return lazy[name]

        return get

    def write_log() -> str:
        p = tmp / "good.mcap"
        if not p.exists():
            rpr3.simulate(robot, home, np.zeros(3), None, duration=0.02).to_mcap(str(p), robot)
        return str(p)

    def file_with(name: str, data: bytes) -> str:
        p = tmp / name
        p.write_bytes(data)
        return str(p)

    def truncated(frac: float) -> str:
        data = pathlib.Path(write_log()).read_bytes()
        return file_with(f"truncated-{frac}.mcap", data[: int(len(data) * frac)])

    def new_logger():
        n = len(list(tmp.glob("logger-*.mcap")))
        return rpr3.Logger(str(tmp / f"logger-{n}.mcap"), robot)

    def ident_data():
        ex = fx["excitation"]()
        t = np.linspace(0, ex.period, 200)
        x, v, a = ex.evaluate(t)
        f = robot.inverse_dynamics(x, v, a)
        return t, x, f, v, a

    rng = np.random.default_rng(3)
    ref = rpr3.Reference.report("control-test2")
    fx: dict[str, Any] = {
        "robot": lambda: robot,
        "robot_g": cached("robot_g", lambda: rpr3.Robot(gravity=[0.0, -9.81])),
        "reference": lambda: ref,
        "ref_constant": cached("rc", lambda: rpr3.Reference.constant(home)),
        "ref_sampled": cached(
            "rs",
            lambda: rpr3.Reference.sampled(
                [0.0, 1.0, 2.0], np.array([home, home + [1, 1, 0.1], home + [2, 0, 0]])
            ),
        ),
        "ref_callable": cached(
            "rf", lambda: rpr3.Reference.callable(lambda t: home + [np.sin(t), 0.0, 0.0])
        ),
        "jct": cached("jct", lambda: rpr3.JointComputedTorque(robot, ref)),
        "oct": cached("oct", lambda: rpr3.OperationalComputedTorque(robot, ref)),
        "pd": cached("pd", lambda: rpr3.PdGravity(robot, ref, feedforward=True)),
        "oct_rrr": cached(
            "oct_rrr",
            lambda: rpr3.OperationalComputedTorque(
                rpr3.Mechanism.reference_rrr(),
                rpr3.Reference.constant(rpr3.Mechanism.reference_rrr().home_pose),
            ),
        ),
        "limited": cached("lim", lambda: rpr3.LimitedOperational(robot, ref, 50.0)),
        "trajectory": cached(
            "traj", lambda: rpr3.simulate(robot, home, np.zeros(3), [1.0, 0.0, -1.0], 0.05)
        ),
        "clik_result": cached("clik", lambda: rpr3.clik(robot, ref, duration=0.05)),
        "scenario_result": cached(
            "scen", lambda: rpr3.run_scenario("control-joint-test2", duration=0.05)
        ),
        "logger": new_logger,
        "log_data": cached("ld", lambda: rpr3.read_log(write_log())),
        "good_log": write_log,
        "pendulum": cached("pend", lambda: ident.Pendulum(0.35, 4.905)),
        "linearizing": cached(
            "lin", lambda: ident.LinearizingController(ident.Pendulum(0.35, 4.905), 6.0, 9.0)
        ),
        "excitation": cached(
            "excitation", lambda: ident.design_excitation(robot, samples=40, iterations=20)
        ),
        "base_parameters": cached(
            "bp",
            lambda: ident.base_parameters(
                robot,
                home + rng.uniform(-5, 5, (30, 3)) * [1, 1, 0.05],
                rng.normal(size=(30, 3)),
                rng.normal(size=(30, 3)),
            ),
        ),
        "identification": cached(
            "idf", lambda: ident.identify(robot, *ident_data()[:3], physical=False)
        ),
        "id_t": lambda: fx["ident_data"]()[0],
        "id_x": lambda: fx["ident_data"]()[1],
        "id_f": lambda: fx["ident_data"]()[2],
        "ident_data": cached("idd", ident_data),
        "observability": cached(
            "obs", lambda: ident.pendulum_observability([0.35, 4.905, 0.4, 1.2])
        ),
        "mechanism": cached("mech", rpr3.Mechanism.reference_rrr),
        "mechanism_prr": cached("mech_prr", rpr3.Mechanism.reference_prr),
        "mechanism_mixed": cached("mech_mixed", lambda: rpr3.Mechanism(_mixed_legs())),
        "mechanism_file": lambda: file_with(
            "mechanism.toml", rpr3.Mechanism(_mixed_legs()).to_toml().encode()
        ),
        "mechanism_text": lambda: rpr3.Mechanism(_mixed_legs()).to_toml(),
        "cut_mechanism_text": lambda: rpr3.Mechanism(_mixed_legs()).to_toml()[
            : int(rng.integers(0, 600))
        ],
        "robot_file": lambda: file_with("robot.toml", robot.to_toml().encode()),
        "robot_text": lambda: robot.to_toml(),
        "cut_robot_text": lambda: robot.to_toml()[: int(rng.integers(0, 400))],
        "run_file": cached(
            "runf",
            lambda: rpr3.load_run(
                str(PACKAGE.parents[1] / "examples" / "runs" / "clik-test1.toml")
            ),
        ),
        "mode_changes": cached(
            "mc",
            lambda: robot.mode_changes(robot.inverse_kinematics(home + [5, -3, 0.3]), nodes=5),
        ),
        "axes": lambda: plt.subplots()[1],
        # Files and paths.
        "missing_file": lambda: str(tmp / "does-not-exist" / "x.mcap"),
        "directory": lambda: str(tmp),
        "empty_file": lambda: file_with("empty.mcap", b""),
        "random_file": lambda: file_with("random.mcap", rng.bytes(4096)),
        "magic_only": lambda: file_with("magic.mcap", b"\x89MCAP0\r\n"),
        "truncated_log_10": lambda: truncated(0.1),
        "truncated_log_50": lambda: truncated(0.5),
        "truncated_log_99": lambda: truncated(0.99),
        "new_path": lambda: str(tmp / f"out-{rng.integers(1 << 30)}.mcap"),
        "new_png": lambda: str(tmp / f"fig-{rng.integers(1 << 30)}.png"),
        # Callables.
        "cb_ok3": lambda: lambda *a: np.array([0.5, -0.5, 0.1]),
        "cb_ok1": lambda: lambda *a: 0.1,
        "cb_nan": lambda: lambda *a: float("nan"),
        "cb_nan3": lambda: lambda *a: np.full(3, np.nan),
        "cb_huge3": lambda: lambda *a: np.full(3, 1e300),
        "cb_str": lambda: lambda *a: "not a number",
        "cb_raise": lambda: _raiser,
        "cb_pose": lambda: lambda t: home + [0.1 * t, 0.0, 0.0],
        "cb_ref3": lambda: lambda t: (0.1 * t, 0.0, 0.0),
        # Junk.
        "object": object,
        "lambda": lambda: lambda: None,
    }
    return fx


def _robot_then(keywords: dict, method: str, *args: Any) -> Any:
    """A robot built from fuzzed keywords, then one of its methods on fuzzed arguments (the
    design's parameters reach the dynamics only this way)."""
    import rpr3

    return getattr(rpr3.Robot(**keywords), method)(*args)


# The reference footprint (docs/model.md §1), for the family's legs.
_BASE = [(0.0, 0.0), (100.0, 0.0), (50.0, 50.0 * math.sqrt(3.0))]
_PLATFORM = [
    (0.0, -10.0 / math.sqrt(3.0)),
    (5.0, 5.0 / math.sqrt(3.0)),
    (-5.0, 5.0 / math.sqrt(3.0)),
]


def _mixed_legs() -> list[dict]:
    """An RPR-RRR-PRR member on the reference footprint."""
    return [
        {"kind": "RPR", "base": _BASE[0], "platform": _PLATFORM[0], "range": (0.0, 200.0)},
        {
            "kind": "RRR",
            "base": _BASE[1],
            "platform": _PLATFORM[1],
            "proximal_length": 40.0,
            "distal_length": 35.0,
            "working_mode": -1,
        },
        {
            "kind": "PRR",
            "base": _BASE[2],
            "platform": _PLATFORM[2],
            "rail_direction": (-0.5, -0.5 * math.sqrt(3.0)),
            "distal_length": 40.0,
            "range": (0.0, 100.0),
        },
    ]


def _raiser(*_a):
    raise UserCallbackError("raised by the fuzzer's callback")


def _resolve(x: Any, fx: dict[str, Any]) -> Any:
    if isinstance(x, Fx):
        return fx[x.name]()
    if isinstance(x, tuple):
        return tuple(_resolve(v, fx) for v in x)
    if isinstance(x, list):
        return [_resolve(v, fx) for v in x]
    if isinstance(x, dict):
        return {k: _resolve(v, fx) for k, v in x.items()}
    return x


def _lookup(target: str, fx: dict[str, Any]) -> Any:
    import importlib

    if target.startswith("@"):
        name, *attrs = target[1:].split(".")
        obj = fx[name]()
    else:
        mod, path = target.split(":")
        obj = importlib.import_module(mod)
        attrs = path.split("[")[0].split(".")
    for a in attrs:
        obj = getattr(obj, a)
    return obj


def _nonfinite(x: Any, path: str, depth: int = 0) -> str | None:
    """The path of a non-finite number inside a result, or None."""
    if depth > 4 or x is None or isinstance(x, (bool, str, bytes, int, np.bool_, np.integer)):
        return None
    if isinstance(x, (float, np.floating)):
        return None if math.isfinite(x) else f"{path} = {x}"
    if isinstance(x, complex):
        return None if (math.isfinite(x.real) and math.isfinite(x.imag)) else path
    if isinstance(x, np.ndarray):
        if x.dtype.kind in "fc" and not np.isfinite(x).all():
            return f"{path} (shape {x.shape}) holds {x[~np.isfinite(x)][:3]}"
        if x.dtype == object:
            for i, v in enumerate(x.ravel()[:50]):
                if (bad := _nonfinite(v, f"{path}[{i}]", depth + 1)) is not None:
                    return bad
        return None
    if isinstance(x, dict):
        for k, v in x.items():
            if (bad := _nonfinite(v, f"{path}[{k!r}]", depth + 1)) is not None:
                return bad
        return None
    if isinstance(x, (list, tuple)):
        for i, v in enumerate(x[:200]):
            if (bad := _nonfinite(v, f"{path}[{i}]", depth + 1)) is not None:
                return bad
        return None
    mod = type(x).__module__ or ""
    if mod.startswith("rpr3"):
        for name in dir(type(x)):
            if name.startswith("_") or name in _SKIP_ATTRS:
                continue
            attr = getattr(type(x), name, None)
            if not isinstance(attr, property) and type(attr).__name__ != "getset_descriptor":
                continue
            try:
                v = getattr(x, name)
            except Exception:  # a property that raises is checked by its own target
                continue
            if (bad := _nonfinite(v, f"{path}.{name}", depth + 1)) is not None:
                return bad
    return None


# Result attributes that may hold NaN by design (documented: "NaN where …").
_SKIP_ATTRS = {"minors"}


def _allowed(e: BaseException, target: str) -> bool:
    import rpr3

    if isinstance(e, (ValueError, TypeError, OverflowError, OSError, rpr3.Error)):
        return True
    if isinstance(e, UserCallbackError):
        return True
    return isinstance(e, KeyError) and target.endswith("__getitem__")


PACKAGE = pathlib.Path(__file__).resolve().parents[2] / "python" / "rpr3"


def _undocumented_python_error(e: BaseException) -> str | None:
    """An exception that pure-Python code of ``rpr3`` (python/rpr3/*.py) raised by accident:
    its innermost frame in the package is not a ``raise`` statement (a ``TypeError`` from
    ``None + 1`` in ``rpr3.plot``, say), and it did not come out of the compiled module or a
    user's callback. ``None`` for a documented error (an explicit ``raise``, or one from the
    compiled module or from numpy/matplotlib called with the user's bad value)."""
    import linecache

    import rpr3

    if isinstance(e, (UserCallbackError, ValueError, OSError, OverflowError, rpr3.Error)):
        # What the compiled module raises (its calls add no frame: the innermost frame is the
        # Python line that called it) and the documented kinds.
        return None
    tb = e.__traceback__
    last = None
    while tb is not None:
        if pathlib.Path(tb.tb_frame.f_code.co_filename).resolve().parent == PACKAGE:
            last = tb
        tb = tb.tb_next
    if last is None:
        return None
    # Raised in the package itself (not in a library it called)?
    inner = last
    while inner.tb_next is not None:
        inner = inner.tb_next
    if inner is not last:
        return None
    code = last.tb_frame.f_code
    line = linecache.getline(code.co_filename, last.tb_lineno).strip()
    if line.startswith("raise") or " raise " in f" {line} ":
        return None
    return f"{pathlib.Path(code.co_filename).name}:{last.tb_lineno}: {line}"


def _names_an_argument(e: BaseException, fn: Any, args: tuple, kwargs: dict) -> bool:
    """A ``ValueError``'s message names one of the call's arguments (its parameter names from
    the signature, the keywords passed); True when the signature cannot be read."""
    import inspect

    if not isinstance(e, ValueError) or fn is _robot_then:
        return True  # (_robot_then: the robot's keywords and the method's arguments)
    # KNOWN GAP (reported to the bindings' owner, issue 29): an array of strings reaches
    # numpy's float conversion in crates/rpr3-py before the argument is named.
    if str(e).startswith("could not convert string to float"):
        return True
    try:
        params = list(inspect.signature(fn).parameters)
    except (TypeError, ValueError):
        return True
    if params == ["args", "kwargs"] and getattr(fn, "__name__", "") == "__call__":
        # A controller's call (a type slot: no text signature): its documented parameters.
        params = ["t", "pose", "velocity"]
    passed = [p for p in params[: len(args)] if p not in ("self", "cls")] + list(kwargs)
    if not passed:
        return True
    text = str(e)
    return any(name in text for name in passed)


def _worker(conn) -> None:  # pragma: no cover - runs in the child
    os.environ.setdefault("MPLBACKEND", "Agg")
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="rpr3-fuzz-"))
    fx = _fixtures(tmp)
    conn.send(("ready", ""))
    while True:
        try:
            call = conn.recv()
        except EOFError:
            return
        try:
            fn = _lookup(call.target, fx)
            args = _resolve(call.args, fx)
            kwargs = _resolve(call.kwargs, fx)
        except BaseException:
            conn.send(("setup", traceback.format_exc()))
            continue
        try:
            out = fn(*args, **kwargs)
        except BaseException as e:
            verdict = "error" if _allowed(e, call.target) else "bad-error"
            detail = f"{type(e).__module__}.{type(e).__qualname__}: {e}"
            accident = _undocumented_python_error(e)
            if accident is not None:
                verdict, detail = "accident", f"{detail}\n  raised by accident at {accident}"
            elif verdict == "error" and not _names_an_argument(e, fn, args, kwargs):
                verdict, detail = "unnamed-argument", f"{detail}\n  names no argument of the call"
            conn.send((verdict, detail))
            continue
        finally:
            try:
                import matplotlib.pyplot as plt

                plt.close("all")
            except Exception:
                pass
        bad = _nonfinite(out, "result")
        conn.send(("bad-value", bad) if bad else ("value", type(out).__name__))


class Runner:
    """A worker process and a watchdog on each call."""

    def __init__(self) -> None:
        self.ctx = mp.get_context("spawn")
        self.proc = None
        self.conn = None
        self.start()

    def start(self) -> None:
        parent, child = self.ctx.Pipe()
        self.proc = self.ctx.Process(target=_worker, args=(child,), daemon=True)
        self.proc.start()
        child.close()
        self.conn = parent
        if not parent.poll(120):
            raise RuntimeError("the fuzz worker did not start")
        parent.recv()

    def stop(self) -> None:
        if self.proc is not None and self.proc.is_alive():
            self.proc.kill()
            self.proc.join(5)

    def call(self, call: Call) -> tuple[str, str]:
        STATS["calls"] += 1
        try:
            self.conn.send(call)
        except (BrokenPipeError, pickle.PicklingError, OSError):
            self.stop()
            self.start()
            self.conn.send(call)
        if self.conn.poll(TIMEOUT):
            try:
                return self.conn.recv()
            except EOFError:
                pass
            code = self.proc.exitcode if self.proc.join(5) is None else None
            self.stop()
            self.start()
            return "crash", f"the worker died (exit code {code})"
        self.stop()
        self.start()
        return "hang", f"no answer within {TIMEOUT:g} s"


@pytest.fixture(scope="module")
def runner():
    r = Runner()
    yield r
    r.stop()


# --- strategies ----------------------------------------------------------------------------

EXTREME = [
    math.nan,
    math.inf,
    -math.inf,
    1e308,
    -1e308,
    5e-324,
    -5e-324,
    2.2250738585072014e-308,
    0.0,
    -0.0,
    1e15,
    -1e15,
    1.0000001e15,
    1e16,
    1e200,
    -1e300,
    1e-300,
]
JUNK = st.sampled_from(
    [None, "x", "", b"\x00", [], {}, (), Fx("object"), Fx("lambda"), True, 1j, 2**70, [None]]
)
extreme = st.sampled_from(EXTREME)
moderate = st.floats(-200, 200, allow_nan=False)
small_pos = st.floats(1e-3, 10.0)
real = st.one_of(moderate, extreme, st.floats(allow_nan=True, allow_infinity=True))
real_or_junk = st.one_of(real, JUNK)
ints = st.one_of(
    st.integers(-3, 40), st.sampled_from([2**31, 2**32 + 1, 2**63, 2**64, 2**100, -(2**63) - 1])
)
ints_or_junk = st.one_of(ints, JUNK, st.sampled_from([1.5, math.nan]))
bools = st.one_of(st.booleans(), JUNK)

DTYPES = [np.float64, np.float32, np.int64, np.int8, np.bool_, np.complex128, np.uint64]
SHAPES = [(3,), (2,), (4,), (0,), (), (1, 3), (5, 3), (0, 3), (3, 3), (2, 3, 3), (3, 2), (7,)]


def weird_arrays() -> st.SearchStrategy:
    return st.one_of(
        hnp.arrays(
            st.sampled_from(DTYPES), st.sampled_from(SHAPES), elements=None, fill=st.nothing()
        ),
        hnp.arrays(np.float64, st.sampled_from(SHAPES), elements=st.sampled_from(EXTREME)),
        st.lists(real, max_size=5),
        st.just(np.array(["a", "b", "c"])),
        st.just(np.array([1.0, 2.0, 3.0], dtype=object)),
    )


HOME = np.array([50.0, 50.0 / math.sqrt(3.0), 0.0])


def near_home(scale=(25.0, 20.0, 0.8)) -> st.SearchStrategy:
    return st.tuples(*(st.floats(-s, s) for s in scale)).map(lambda d: HOME + np.array(d))


def pose_like() -> st.SearchStrategy:
    """A (3,) pose: mostly plausible, sometimes with extreme components, a batch, or junk."""
    one_extreme = st.tuples(near_home(), st.integers(0, 2), extreme).map(
        lambda t: np.where(np.arange(3) == t[1], t[2], t[0])
    )
    batch = st.lists(near_home(), min_size=1, max_size=6).map(np.array)
    return st.one_of(
        near_home(), near_home(), one_extreme, batch, weird_arrays(), JUNK, st.just(np.zeros(3))
    )


def vec3_like() -> st.SearchStrategy:
    plausible = st.tuples(moderate, moderate, moderate).map(np.array)
    one_extreme = st.tuples(plausible, st.integers(0, 2), extreme).map(
        lambda t: np.where(np.arange(3) == t[1], t[2], t[0])
    )
    return st.one_of(plausible, plausible, one_extreme, weird_arrays(), JUNK)


def q_like() -> st.SearchStrategy:
    """Leg lengths: mostly those of a reachable pose."""
    from_pose = near_home((20.0, 15.0, 0.6)).map(_leg_lengths)
    return st.one_of(from_pose, from_pose, vec3_like(), pose_like())


def _leg_lengths(pose: np.ndarray) -> np.ndarray:
    base = np.array([[0.0, 0.0], [100.0, 0.0], [50.0, 50.0 * math.sqrt(3.0)]])
    plat = np.array(
        [[0.0, -10.0 / math.sqrt(3.0)], [5.0, 5.0 / math.sqrt(3.0)], [-5.0, 5.0 / math.sqrt(3.0)]]
    )
    c, s = math.cos(pose[2]), math.sin(pose[2])
    v = pose[:2] + plat @ np.array([[c, s], [-s, c]])
    return np.linalg.norm(v - base, axis=1)


def phi_like() -> st.SearchStrategy:
    return st.one_of(st.floats(-1.2, 1.2), extreme, JUNK)


def rng_like() -> st.SearchStrategy:
    """An (lo, hi) range for the maps."""
    return st.one_of(
        st.none(),
        st.tuples(st.floats(-20, 60), st.floats(60, 140)),
        st.tuples(real, real),
        JUNK,
    )


def resolution_like() -> st.SearchStrategy:
    return st.one_of(
        st.none(),
        st.integers(-2, 30),
        st.tuples(st.integers(-1, 25), st.integers(-1, 25)),
        st.sampled_from([10**9, 2**64, (2**40, 2**40), (10**5, 10**5)]),
        JUNK,
    )


def duration_like() -> st.SearchStrategy:
    return st.one_of(st.floats(0.0, 0.1), extreme, JUNK)


def dt_like() -> st.SearchStrategy:
    return st.one_of(st.sampled_from([1e-3, 5e-3, 0.02]), extreme, st.floats(-1.0, 1.0), JUNK)


def choice(*valid: str) -> st.SearchStrategy:
    return st.one_of(st.sampled_from(valid), st.sampled_from(["", "bogus", "MINIMAL"]), JUNK)


def path_like(good: str = "good_log") -> st.SearchStrategy:
    return st.sampled_from(
        [
            Fx(good),
            Fx("missing_file"),
            Fx("directory"),
            Fx("empty_file"),
            Fx("random_file"),
            Fx("magic_only"),
            Fx("truncated_log_10"),
            Fx("truncated_log_50"),
            Fx("truncated_log_99"),
            "",
            "\x00",
            None,
            3,
        ]
    )


def out_path() -> st.SearchStrategy:
    return st.one_of(
        st.just(Fx("new_path")), st.sampled_from([Fx("directory"), Fx("missing_file"), "", None])
    )


def force_like() -> st.SearchStrategy:
    return st.one_of(
        vec3_like(),
        st.sampled_from(
            [
                None,
                Fx("cb_ok3"),
                Fx("cb_nan3"),
                Fx("cb_huge3"),
                Fx("cb_str"),
                Fx("cb_raise"),
                Fx("cb_ok1"),
                Fx("jct"),
                Fx("oct"),
                Fx("pd"),
                Fx("limited"),
            ]
        ),
    )


def reference_like() -> st.SearchStrategy:
    return st.one_of(
        st.sampled_from(
            [
                Fx("reference"),
                Fx("ref_constant"),
                Fx("ref_sampled"),
                Fx("ref_callable"),
                Fx("cb_pose"),
                Fx("cb_nan3"),
                Fx("cb_raise"),
                Fx("cb_str"),
            ]
        ),
        pose_like(),
    )


def robot_like() -> st.SearchStrategy:
    return st.one_of(st.just(Fx("robot")), st.just(Fx("robot")), st.just(Fx("robot_g")), JUNK)


def gain_like() -> st.SearchStrategy:
    return st.one_of(st.none(), small_pos, vec3_like(), weird_arrays(), extreme, JUNK)


def progress_like() -> st.SearchStrategy:
    return st.sampled_from([None, False, Fx("cb_ok1"), Fx("cb_raise"), Fx("cb_str"), "x"])


def kw(**optional: st.SearchStrategy) -> st.SearchStrategy:
    return st.fixed_dictionaries({}, optional=optional)


def args(*positional: st.SearchStrategy, min_args: int | None = None) -> st.SearchStrategy:
    """Positional arguments; a prefix of them (at least ``min_args``) is passed."""
    n = len(positional)
    lo = n if min_args is None else min_args
    return st.integers(lo, n).flatmap(lambda k: st.tuples(*positional[:k]))


# --- the entry points ----------------------------------------------------------------------

P = pose_like
V = vec3_like

T: dict[str, tuple[str, st.SearchStrategy, st.SearchStrategy]] = {}


def target(name: str, a: st.SearchStrategy, k: st.SearchStrategy | None = None) -> None:
    T[name] = (name, a, k if k is not None else st.just({}))


ROBOT_KW = kw(
    base=weird_arrays(),
    platform=weird_arrays(),
    cylinder_length=st.one_of(real, vec3_like()),
    cylinder_mass=st.one_of(real, vec3_like()),
    piston_length=st.one_of(real, vec3_like()),
    piston_mass=st.one_of(real, vec3_like()),
    platform_mass=real_or_junk,
    platform_inertia=real_or_junk,
    stroke=st.one_of(weird_arrays(), st.tuples(real, real)),
    gravity=weird_arrays(),
    actuator_damping=st.one_of(real, vec3_like()),
    base_damping=st.one_of(real, vec3_like()),
    platform_damping=st.one_of(real, vec3_like()),
)
target(
    "rpr3:Robot",
    args(st.one_of(st.none(), weird_arrays()), st.one_of(st.none(), weird_arrays()), min_args=0),
    ROBOT_KW,
)
target("rpr3:Robot.reference", st.just(()))
ROBOT_PARAMS = kw(
    cylinder_mass=st.one_of(st.floats(0, 5), extreme),
    piston_mass=st.one_of(st.floats(1e-3, 5), extreme),
    platform_mass=st.one_of(st.floats(1e-3, 5), extreme),
    platform_inertia=st.one_of(st.floats(1e-3, 50), extreme),
    cylinder_length=st.one_of(st.floats(1, 80), extreme),
    piston_length=st.one_of(st.floats(1, 80), extreme),
    gravity=st.one_of(st.tuples(moderate, moderate).map(list), st.just([0.0, -1e15])),
    actuator_damping=st.one_of(st.floats(0, 10), extreme),
)
for m, extra in [
    ("forward_dynamics", (V(), V())),
    ("inverse_dynamics", (V(), V())),
    ("mass_matrix", ()),
    ("bias_forces", (V(),)),
    ("kinetic_energy", (V(),)),
    ("potential_energy", ()),
    ("reaction_forces", (V(), V(), V())),
]:
    target(
        f"test_fuzz:_robot_then[{m}]",
        st.tuples(ROBOT_PARAMS, st.just(m), P(), *extra),
    )
for m in [
    "inverse_kinematics",
    "joint_angles",
    "jacobian",
    "mass_matrix",
    "potential_energy",
    "constraint_matrix",
    "loop_closure",
    "null_space_basis",
    "closed_chain_jacobian",
    "null_space_facts",
    "singularity_det",
    "conditioning",
]:
    target(f"@robot.{m}", st.tuples(P()))
for m in ["jacobian_derivative", "leg_rates", "passive_rates", "kinetic_energy"]:
    target(f"@robot.{m}", st.tuples(P(), V()))
target("@robot.within_strokes", st.tuples(q_like()))
target(
    "@robot.forward_kinematics",
    args(
        q_like(),
        st.one_of(st.none(), P()),
        st.one_of(st.floats(1e-14, 1e-6), real_or_junk),
        ints_or_junk,
        min_args=1,
    ),
    kw(return_info=bools),
)
target("@robot.assembly_modes", st.tuples(q_like()), kw(return_info=bools))
target("@robot.assembly_modes_scan", st.tuples(q_like()))
target("@robot.direct_kinematics_polynomial", st.tuples(q_like()))
target(
    "@robot.workspace",
    st.tuples(phi_like()),
    kw(max_angle=st.one_of(st.floats(0.005, 0.5), real_or_junk)),
)
target(
    "@robot.reachable_orientations",
    st.tuples(
        st.one_of(
            st.tuples(st.floats(0, 100), st.floats(0, 90)).map(np.array), weird_arrays(), JUNK
        )
    ),
)
for m in ["workspace_map", "conditioning_map", "singularity_map"]:
    target(
        f"@robot.{m}",
        args(phi_like(), rng_like(), rng_like(), resolution_like(), min_args=1),
        kw(progress=progress_like()),
    )
target(
    "@robot.mode_changes",
    st.tuples(q_like()),
    kw(
        joint_ranges=st.one_of(st.none(), weird_arrays()),
        nodes=st.one_of(st.integers(-1, 7), ints_or_junk),
        progress=progress_like(),
    ),
)
target("@robot.singularity_curve", st.tuples(phi_like()))
target(
    "@robot.singularity_locus",
    args(phi_like(), rng_like(), rng_like(), resolution_like(), min_args=1),
)
target(
    "@robot.forward_dynamics",
    args(P(), V(), V(), choice("minimal", "kkt", "quasi"), min_args=3),
    kw(wrench=V(), return_reactions=bools),
)
target("@robot.inverse_dynamics", st.tuples(P(), V(), V()), kw(wrench=V()))
target("@robot.reaction_forces", st.tuples(P(), V(), V(), V()))
target("@robot.bias_forces", st.tuples(P(), V()), kw(wrench=V()))
target("rpr3:planar_mobility", args(ints_or_junk, ints_or_junk, ints_or_junk, min_args=2))

# rpr3.Mechanism: the planar 3-DOF family.
pair_like = st.one_of(st.tuples(moderate, moderate), st.tuples(real, real), weird_arrays(), JUNK)


def leg_like() -> st.SearchStrategy:
    """A leg's dict: plausible keys and values, extreme numbers, keys of another kind, junk."""
    kinds = st.one_of(st.sampled_from(["RPR", "RRR", "PRR", "rrr", "XYZ", ""]), JUNK)
    length = st.one_of(st.floats(1.0, 80.0), real_or_junk)
    return st.fixed_dictionaries(
        {"kind": kinds, "base": pair_like, "platform": pair_like},
        optional={
            "proximal_length": length,
            "distal_length": length,
            "rail_direction": pair_like,
            "working_mode": st.one_of(st.sampled_from([1, -1, 0, 2, 1.5, -1.0]), JUNK),
            "range": st.one_of(st.tuples(st.floats(-4, 0), st.floats(0, 200)), pair_like),
            "bogus": st.just(1.0),
        },
    )


def _one_bad(legs: list[dict], i: int, key: str, v: Any) -> list[dict]:
    out = [dict(leg) for leg in legs]
    out[i % 3][key] = v
    return out


VALID_LEGS = st.just(_mixed_legs())
legs_like = st.one_of(
    VALID_LEGS,
    st.tuples(
        VALID_LEGS,
        st.integers(0, 2),
        st.sampled_from(
            ["base", "platform", "proximal_length", "distal_length", "rail_direction", "range"]
        ),
        st.one_of(real_or_junk, pair_like),
    ).map(lambda t: _one_bad(*t)),
    st.lists(leg_like(), max_size=4),
    JUNK,
)
target("rpr3:Mechanism", st.tuples(legs_like))
target("rpr3:Mechanism.from_robot", st.tuples(robot_like()))
target("rpr3:Mechanism.reference_rrr", st.just(()))
target("rpr3:Mechanism.reference_prr", st.just(()))
MECHANISM_TEXT = st.one_of(
    st.sampled_from(
        [Fx("mechanism_text"), Fx("cut_mechanism_text"), Fx("robot_text"), "", "rpr3_robot = 1\n"]
    ),
    st.text(max_size=40),
    JUNK,
)
target(
    "rpr3:Mechanism.from_file",
    st.tuples(st.one_of(st.sampled_from([Fx("mechanism_file"), Fx("robot_file")]), path_like())),
)
target("rpr3:Mechanism.from_toml", st.tuples(MECHANISM_TEXT))


def actuated_like() -> st.SearchStrategy:
    """Actuated coordinates: angles, slider positions, leg lengths, extremes, junk."""
    coords = st.tuples(st.floats(-3.5, 3.5), st.floats(-3.5, 3.5), st.floats(-10.0, 110.0))
    return st.one_of(coords.map(np.array), q_like())


POINT = st.one_of(
    st.tuples(st.floats(0, 100), st.floats(0, 90)).map(np.array), weird_arrays(), JUNK
)
modes_like = st.one_of(
    st.sampled_from([[1, 1, 1], [1, -1, 1], [-1, -1, -1], [1, 0, 1], [2, 1, 1], [1, 1]]),
    weird_arrays(),
    JUNK,
)


def _constant_effort(t, x, xd):
    """A picklable effort law for ``Mechanism.simulate``."""
    return [0.0, 1.0, 2.0]


INERTIA_LIKE = st.one_of(
    st.builds(
        lambda g, m: {"gravity": (g, -9.81), "platform": {"mass": m, "inertia": m}},
        real_or_junk,
        real_or_junk,
    ),
    st.builds(
        lambda m, c: {
            "legs": [{"distal": {"mass": m, "com": c, "inertia": m}}, {}, {"passive_damping": c}]
        },
        real_or_junk,
        real_or_junk,
    ),
    st.dictionaries(st.sampled_from(["platform", "gravity", "legs", "mass"]), JUNK, max_size=3),
    JUNK,
)
for mech in ["mechanism", "mechanism_mixed"]:
    for m in [
        "inverse_kinematics",
        "jacobian",
        "jacobians",
        "type1_measures",
        "type2_measure",
        "conditioning",
        "distal_points",
        "platform_joints",
    ]:
        target(f"@{mech}.{m}", st.tuples(P()))
    target(
        f"@{mech}.mode_changes",
        st.tuples(actuated_like()),
        kw(
            joint_ranges=st.one_of(
                st.none(),
                st.tuples(st.floats(-4, 4), st.floats(0, 1)).map(
                    lambda t: np.array([[t[0], t[0] + t[1]]] * 3)
                ),
                weird_arrays(),
            ),
            nodes=st.one_of(st.integers(-1, 5), ints_or_junk),
            progress=progress_like(),
        ),
    )
    target(f"@{mech}.inverse_kinematics_in", st.tuples(P(), modes_like))
    target(f"@{mech}.actuated_rates", st.tuples(P(), V()))
    target(f"@{mech}.actuated_accelerations", st.tuples(P(), V(), V()))
    target(f"@{mech}.working_modes", st.tuples(P(), actuated_like()))
    for m in ["within_limits", "check_limits", "assembly_modes", "distal_points_at"]:
        target(f"@{mech}.{m}", st.tuples(actuated_like()))
    target(
        f"@{mech}.forward_kinematics",
        args(
            actuated_like(),
            st.one_of(st.none(), P()),
            st.one_of(st.floats(1e-14, 1e-6), real_or_junk),
            ints_or_junk,
            min_args=1,
        ),
        kw(return_info=bools),
    )
    for m in ["workspace_map", "workspace_area"]:
        target(
            f"@{mech}.{m}",
            args(phi_like(), st.one_of(st.integers(-1, 40), ints_or_junk), min_args=1),
        )
    target(f"@{mech}.constant_orientation_workspace_area", st.tuples(phi_like()))
    target(f"@{mech}.to_toml", st.just(()))
    target(f"@{mech}.save", st.tuples(out_path()))
    target(
        f"@{mech}.to_mjcf",
        st.just(()),
        kw(
            timestep=real_or_junk,
            impedance=real_or_junk,
            time_constant=real_or_junk,
            iterations=ints_or_junk,
            tolerance=real_or_junk,
        ),
    )
    target(f"@{mech}.mujoco_state", st.tuples(P(), V()))
    target(
        f"@{mech}.forward_dynamics",
        args(P(), V(), V(), st.sampled_from(["minimal", "kkt", "quasi", 3]), min_args=3),
        kw(wrench=V()),
    )
    target(f"@{mech}.inverse_dynamics", st.tuples(P(), V(), V()), kw(wrench=V()))
    target(f"@{mech}.bias_forces", st.tuples(P(), V()), kw(wrench=V()))
    for m in ["mass_matrix", "potential_energy"]:
        target(f"@{mech}.{m}", st.tuples(P()))
    for m in ["kinetic_energy", "dissipation"]:
        target(f"@{mech}.{m}", st.tuples(P(), V()))
    target(f"@{mech}.with_inertia", st.tuples(INERTIA_LIKE))
    target(
        f"@{mech}.simulate",
        args(
            P(),
            V(),
            st.one_of(st.none(), V(), weird_arrays(), st.just(_constant_effort)),
            st.one_of(st.floats(0.0, 0.05), real_or_junk),
            st.one_of(st.floats(1e-3, 1e-2), real_or_junk),
            st.sampled_from(["rk4", "dopri5", "euler"]),
            min_args=2,
        ),
        kw(enforce_limits=bools, hold=bools, wrench=V()),
    )
    target(f"@{mech}.reachable_orientations", st.tuples(POINT))
    target(
        f"@{mech}.reachable_orientations_sampled",
        args(POINT, st.one_of(st.integers(-1, 400), ints_or_junk), min_args=1),
    )

SIM_KW = kw(
    rtol=real_or_junk,
    atol=real_or_junk,
    baumgarte=st.one_of(st.tuples(real, real), JUNK),
    projection=bools,
    enforce_strokes=bools,
    hold=bools,
    wrench=V(),
    log=st.one_of(st.none(), out_path(), st.just(Fx("logger"))),
)
target(
    "rpr3:simulate",
    args(
        robot_like(),
        P(),
        V(),
        force_like(),
        duration_like(),
        dt_like(),
        choice("rk4", "dopri5"),
        choice("minimal", "kkt", "quasi"),
        min_args=3,
    ),
    SIM_KW,
)
TO_MCAP_KW = kw(
    metres_per_unit=real_or_junk,
    compression=choice("lz4", "zstd", "none"),
    chunk_size=ints_or_junk,
    singularity_threshold=real_or_junk,
    scene=bools,
)
for res in ["trajectory", "clik_result", "scenario_result"]:
    target(
        f"@{res}.to_mcap",
        args(out_path(), st.one_of(st.none(), robot_like()), min_args=1),
        TO_MCAP_KW,
    )
    target(f"@{res}.__len__", st.just(()))

target("rpr3:Reference.constant", st.tuples(P()))
target(
    "rpr3:Reference.sinusoids",
    st.tuples(P(), st.one_of(st.lists(st.tuples(ints, real, real, real), max_size=3), JUNK)),
)
target(
    "rpr3:Reference.quintic",
    args(P(), P(), st.one_of(small_pos, real_or_junk), real_or_junk, min_args=3),
)
target(
    "rpr3:Reference.sampled",
    st.tuples(
        st.one_of(st.lists(real, max_size=5), weird_arrays(), JUNK),
        st.one_of(st.lists(near_home(), max_size=5).map(np.array), weird_arrays(), JUNK),
    ),
)
target(
    "rpr3:Reference.callable",
    st.tuples(st.one_of(st.sampled_from([Fx("cb_pose"), Fx("cb_nan3")]), JUNK)),
)
target(
    "rpr3:Reference.report",
    args(
        choice("test1", "clik-test2", "clik-test3", "control-test2"),
        st.one_of(st.none(), robot_like()),
        st.one_of(st.none(), st.tuples(real, real), JUNK),
        min_args=1,
    ),
)
for ref in ["reference", "ref_constant", "ref_sampled", "ref_callable"]:
    target(f"@{ref}.sample", st.tuples(st.one_of(st.floats(-1, 30), real_or_junk)))
target(
    "rpr3:clik",
    args(
        robot_like(),
        reference_like(),
        choice("inverse", "transpose", "damped"),
        gain_like(),
        real_or_junk,
        dt_like(),
        duration_like(),
        choice("euler", "rk4"),
        st.one_of(st.none(), P()),
        real_or_junk,
        min_args=2,
    ),
)
CONTROL_MODEL = st.one_of(robot_like(), st.sampled_from([Fx("mechanism"), Fx("mechanism_mixed")]))
for cls in ["JointComputedTorque", "OperationalComputedTorque", "PdGravity"]:
    target(
        f"rpr3:{cls}", args(CONTROL_MODEL, reference_like(), gain_like(), gain_like(), min_args=2)
    )
target(
    "rpr3:LimitedOperational",
    args(
        robot_like(),
        reference_like(),
        st.one_of(st.none(), small_pos, real_or_junk),
        gain_like(),
        gain_like(),
        min_args=2,
    ),
    kw(force_min=V(), force_max=V(), horizon=real_or_junk),
)
for c in ["jct", "oct", "pd", "limited", "oct_rrr"]:
    target(f"@{c}.__call__", st.tuples(st.one_of(st.floats(0, 20), real_or_junk), P(), V()))
target("rpr3:scenarios", st.just(()))
target(
    "rpr3:run_scenario",
    args(
        choice(
            "clik-test1", "control-joint-test2", "control-operational-test2-limited", "clik-test3"
        ),
        st.one_of(st.none(), robot_like()),
        min_args=1,
    ),
    kw(
        law=st.one_of(st.none(), choice("inverse", "transpose", "damped")),
        gain=st.one_of(st.none(), real_or_junk),
        damping=st.one_of(st.none(), real_or_junk),
        dt=st.one_of(st.none(), dt_like()),
        duration=st.one_of(st.just(0.05), duration_like()),
        method=st.one_of(st.none(), choice("euler", "rk4")),
        at=st.one_of(st.none(), st.tuples(real, real)),
        kp=st.one_of(st.none(), real_or_junk),
        kv=st.one_of(st.none(), real_or_junk),
        force_limit=st.one_of(st.none(), real_or_junk),
        model=st.one_of(st.none(), robot_like()),
    ),
)

LOG_KW = kw(
    **{
        k: st.one_of(V(), weird_arrays())
        for k in [
            "velocity",
            "acceleration",
            "reference",
            "joint_reference",
            "leg_lengths",
            "leg_rates",
            "base_angles",
            "platform_angles",
            "pose_error",
            "joint_error",
            "force",
        ]
    },
    reactions=weird_arrays(),
    det_jacobian=real_or_junk,
    kinetic_energy=real_or_junk,
)
target("rpr3:Logger", args(out_path(), st.one_of(st.none(), robot_like()), min_args=1), TO_MCAP_KW)
target("@logger.log", st.tuples(st.one_of(st.floats(0, 10), real_or_junk), P()), LOG_KW)
target(
    "@logger.event",
    args(
        real_or_junk,
        st.one_of(st.text(max_size=20), JUNK),
        choice("debug", "info", "warning", "error"),
        min_args=2,
    ),
)
target("@logger.outcome", args(st.one_of(st.text(max_size=20), JUNK), bools, min_args=1))
target("@logger.flush", st.just(()))
target("@logger.close", st.just(()))
target("rpr3:read_log", st.tuples(path_like()))
# Robot files, MuJoCo export, the examples.
TEXT = st.one_of(
    st.sampled_from([Fx("robot_text"), Fx("cut_robot_text"), "", "rpr3_robot = 1\n", "[[leg]]"]),
    st.text(max_size=40),
    JUNK,
)
target("rpr3:Robot.from_file", st.tuples(st.one_of(st.just(Fx("robot_file")), path_like())))
target("rpr3:Robot.from_toml", st.tuples(TEXT))
target("@robot.to_toml", st.just(()))
target("@robot.save", st.tuples(out_path()))
target(
    "@robot.to_mjcf",
    st.just(()),
    kw(
        timestep=real_or_junk,
        impedance=real_or_junk,
        time_constant=real_or_junk,
        iterations=ints_or_junk,
        tolerance=real_or_junk,
    ),
)
target("@robot.mujoco_state", st.tuples(P(), V()))
target(
    "@robot.reference_stroke_exit",
    args(reference_like(), duration_like(), st.one_of(st.none(), P()), min_args=2),
)
target("@log_data.__len__", st.just(()))
target("@run_file.check", st.just(()))
target("@run_file.check_outputs", st.tuples(st.one_of(st.just(Fx("directory")), path_like())))
target("@run_file.run", st.just(()))
target("rpr3.examples:names", st.just(()))
target("rpr3.examples:root", st.just(()))
target(
    "rpr3.examples:path",
    st.tuples(st.one_of(st.sampled_from(["robots/reference.toml", "nope", "../x", ""]), JUNK)),
)
# Robot and run files, and the repair of logs, on the same good, missing and corrupt files (the
# repair writes beside, never over, the fixtures).
target("rpr3:load_run", st.tuples(path_like()))
target("rpr3:run_file", st.tuples(path_like()), st.just({"out": tempfile.gettempdir()}))
target(
    "rpr3:repair_log",
    st.tuples(path_like()),
    st.just({"output": os.path.join(tempfile.gettempdir(), "rpr3-fuzz-repaired.mcap")}),
)
target(
    "@log_data.__getitem__",
    st.tuples(st.one_of(st.sampled_from(["pose", "t", "force", "nope", ""]), JUNK)),
)
target("@log_data.__contains__", st.tuples(st.one_of(st.sampled_from(["pose", "nope"]), JUNK)))
target("@log_data.keys", st.just(()))

# rpr3.ident
I = "rpr3.ident:"
target(
    I + "pendulum_observability",
    args(
        st.one_of(
            st.tuples(small_pos, small_pos, moderate, moderate).map(list),
            weird_arrays(),
            st.lists(real, max_size=6),
        ),
        real_or_junk,
        real_or_junk,
        choice("linear", "physical"),
        bools,
        min_args=1,
    ),
    kw(
        tau_ddot=real_or_junk,
        gravity=real_or_junk,
        order=st.one_of(st.none(), ints_or_junk),
        tol=real_or_junk,
    ),
)
target(
    I + "reconstruct_pendulum",
    args(
        st.one_of(st.just(np.linspace(0, 2, 120)), weird_arrays()),
        st.one_of(st.just(np.sin(np.linspace(0, 2, 120))), weird_arrays()),
        st.one_of(st.just(np.cos(np.linspace(0, 2, 120))), weird_arrays()),
        st.one_of(st.none(), weird_arrays()),
        min_args=3,
    ),
    kw(window=ints_or_junk, order=ints_or_junk, mask_tolerance=real_or_junk, trim_edges=bools),
)
target(
    I + "savgol",
    args(
        st.one_of(st.just(np.sin(np.linspace(0, 3, 50))), weird_arrays()),
        st.one_of(st.just(0.01), real_or_junk),
        ints_or_junk,
        ints_or_junk,
        ints_or_junk,
        min_args=4,
    ),
)
target(
    I + "track_pendulum",
    args(
        st.just(Fx("pendulum")),
        st.sampled_from([Fx("cb_ref3"), Fx("cb_raise"), Fx("cb_nan"), Fx("cb_str")]),
        duration_like(),
        dt_like(),
        st.one_of(st.none(), st.just(Fx("pendulum"))),
        min_args=2,
    ),
)
target(I + "regressor", st.tuples(robot_like(), P(), V(), V()), kw(shared=bools, friction=bools))
target(I + "parameter_values", st.tuples(robot_like()), kw(shared=bools, friction=bools))
target(
    I + "base_parameters",
    st.tuples(robot_like(), P(), V(), V()),
    kw(shared=bools, friction=bools, tol=real_or_junk),
)
target(
    I + "design_excitation",
    st.tuples(robot_like()),
    kw(
        harmonics=st.one_of(st.integers(-1, 3), ints_or_junk),
        period=real_or_junk,
        samples=st.one_of(st.integers(-1, 40), ints_or_junk),
        iterations=st.one_of(st.integers(-1, 10), ints_or_junk),
        stroke_margin=real_or_junk,
        min_measure=real_or_junk,
        seed=ints_or_junk,
        shared=bools,
        friction=bools,
    ),
)
target(
    I + "identify",
    st.tuples(
        robot_like(),
        st.one_of(st.just(Fx("id_t")), weird_arrays()),
        st.one_of(st.just(Fx("id_x")), P()),
        st.one_of(st.just(Fx("id_f")), V()),
    ),
    kw(
        physical=bools,
        noise=st.one_of(st.none(), real_or_junk),
        window=ints_or_junk,
        order=ints_or_junk,
        tol=real_or_junk,
        consistency_tol=real_or_junk,
    ),
)
target(I + "Pendulum", st.tuples(real_or_junk, real_or_junk))
target(
    I + "Pendulum.physical",
    args(real_or_junk, real_or_junk, real_or_junk, real_or_junk, min_args=3),
)
target("@pendulum.acceleration", st.tuples(real_or_junk, real_or_junk))
target("@pendulum.torque", st.tuples(real_or_junk, real_or_junk))
target(
    "@pendulum.simulate",
    args(
        real_or_junk,
        real_or_junk,
        st.one_of(
            st.none(),
            real_or_junk,
            st.sampled_from([Fx("cb_ok1"), Fx("cb_nan"), Fx("cb_raise"), Fx("cb_str")]),
        ),
        duration_like(),
        dt_like(),
        min_args=1,
    ),
)
target(
    I + "LinearizingController",
    st.tuples(st.one_of(st.just(Fx("pendulum")), JUNK), real_or_junk, real_or_junk),
)
target(
    "@linearizing.torque",
    st.tuples(real_or_junk, real_or_junk, st.one_of(st.tuples(real, real, real), JUNK)),
)
target("@linearizing.error_response", st.tuples(real_or_junk, real_or_junk, real_or_junk))
target("@excitation.evaluate", st.tuples(st.one_of(real_or_junk, weird_arrays())))
target(
    "@base_parameters.apply",
    st.tuples(
        st.one_of(weird_arrays(), JUNK, hnp.arrays(np.float64, st.integers(0, 20), elements=real))
    ),
)
target("@identification.predict", st.tuples(P(), V(), V()))

# rpr3.plot
PL = "rpr3.plot:"
target(
    PL + "draw_mechanism",
    st.tuples(
        st.one_of(st.just(Fx("axes")), JUNK),
        st.one_of(
            robot_like(),
            st.sampled_from([Fx("mechanism"), Fx("mechanism_prr"), Fx("mechanism_mixed")]),
        ),
        P(),
    ),
    kw(alpha=real_or_junk, base=bools, q=st.one_of(st.none(), actuated_like())),
)
target(PL + "singularity_loci", st.tuples(robot_like(), phi_like()), kw(show_workspace=bools))
target(
    PL + "figure_2_1",
    st.tuples(
        st.one_of(
            st.none(),
            st.just(Fx("new_png")),
            st.sampled_from([Fx("directory"), Fx("missing_file")]),
        )
    ),
)
target(PL + "figure_2_2", st.tuples(st.one_of(st.none(), st.sampled_from([Fx("directory")]))))
target(
    PL + "workspace",
    st.tuples(robot_like(), phi_like()),
    kw(resolution=st.one_of(st.integers(-1, 30), ints_or_junk)),
)
target(
    PL + "conditioning_map",
    st.tuples(robot_like(), phi_like()),
    kw(resolution=st.one_of(st.integers(-1, 30), ints_or_junk)),
)
target(
    PL + "assembly_modes",
    st.one_of(
        st.tuples(robot_like(), q_like()),
        st.tuples(
            st.sampled_from([Fx("mechanism"), Fx("mechanism_prr"), Fx("mechanism_mixed")]),
            actuated_like(),
        ),
    ),
)
target(
    PL + "mode_change",
    st.tuples(robot_like(), st.one_of(st.just(Fx("mode_changes")), JUNK, st.just({"paths": []}))),
    kw(pair=ints_or_junk),
)

RESULT = st.one_of(
    st.sampled_from([Fx("trajectory"), Fx("clik_result"), Fx("scenario_result"), Fx("log_data")]),
    JUNK,
    st.just({"t": np.arange(3.0)}),
)
target(
    PL + "clik_figure",
    st.tuples(st.one_of(RESULT, st.just({"a": Fx("clik_result")}))),
    kw(title=st.one_of(st.text(max_size=5), JUNK)),
)
target(PL + "control_figure", args(RESULT, st.one_of(st.none(), robot_like()), min_args=1))
target(
    PL + "mechanism_at",
    args(
        RESULT,
        st.one_of(st.lists(real, max_size=3), JUNK),
        st.one_of(st.none(), robot_like()),
        min_args=2,
    ),
)
target(PL + "scenario_figure", args(RESULT, st.one_of(st.none(), robot_like()), min_args=1))
target(
    PL + "run",
    args(
        RESULT,
        st.one_of(st.none(), st.just(Fx("new_png")), st.sampled_from([Fx("directory")])),
        min_args=1,
    ),
    kw(robot=st.one_of(st.none(), robot_like()), title=st.one_of(st.text(max_size=5), JUNK)),
)
target(  # paths that write nothing (a GIF takes seconds): the checks before the frames
    PL + "animate",
    args(
        RESULT,
        st.one_of(st.none(), st.sampled_from([Fx("directory"), Fx("missing_file"), "x.avi"])),
        min_args=1,
    ),
    kw(
        robot=st.one_of(st.none(), robot_like()),
        fps=real_or_junk,
        every=ints_or_junk,
        duration=real_or_junk,
        max_frames=ints_or_junk,
        dpi=real_or_junk,
    ),
)

# Known failures in code this suite does not own (reported to its owner), else empty.
XFAIL: dict[str, str] = {}

# Known, reported gaps of the two checks issue 29 added, per target (the rest of each target's
# checks still run: a hang, a crash, a non-finite value or another error still fails):
# a ValueError whose message names no argument of the call ("unnamed-argument"), and an
# exception raised by accident in pure-Python code, not by a ``raise`` ("accident").
KNOWN_UNNAMED: set[str] = {
    # Messages that name the value by another word than the parameter ("velocity", "pose",
    # "result", "force_limit"), or name nothing (pyo3's "expected tuple of length 2",
    # matplotlib's "Format 'mcap' is not supported").
    "@jct.__call__",
    "@limited.__call__",
    "@oct.__call__",
    "@pd.__call__",
    "@linearizing.torque",
    "@robot.singularity_locus",
    "rpr3.plot:clik_figure",
    "rpr3.plot:draw_mechanism",
    "rpr3.plot:figure_2_1",
    "rpr3:JointComputedTorque",
    "rpr3:LimitedOperational",
    "rpr3:OperationalComputedTorque",
    "rpr3:PdGravity",
    "rpr3:Reference.report",
    "rpr3:clik",
    "rpr3:load_run",
    "rpr3:run_file",
    # A file's content error names the file, its line and key (docs/files.md), not the
    # parameter that holds the path or the text.
    "rpr3:Robot.from_file",
    "rpr3:Robot.from_toml",
    "rpr3:Mechanism.from_file",
    "rpr3:Mechanism.from_toml",
}
KNOWN_ACCIDENT: set[str] = {
    # A None passed on unchecked to the compiled module (its TypeError names no argument).
    "rpr3.ident:track_pendulum",
    "rpr3.plot:conditioning_map",
    "rpr3.plot:singularity_loci",
    "rpr3.plot:workspace",
    # len(None) in rpr3/_report_plots.py (mechanism_at(result, None)): a bug there.
    "rpr3.plot:mechanism_at",
    # math.cos on an unchecked pose in rpr3/plot.py (draw_mechanism with a string array).
    "rpr3.plot:draw_mechanism",
    # A None path passed on unchecked from rpr3/_runfile.py to the compiled module.
    "rpr3:run_file",
}


@pytest.mark.parametrize("name", sorted(T))
def test_every_call_ends_with_a_value_or_a_typed_error(runner, name):
    if name in XFAIL:
        pytest.xfail(XFAIL[name])
    _, a, k = T[name]
    STATS["targets"] += 1

    @FUZZ
    @given(a, k)
    def run(arguments, keywords):
        call = Call(name, tuple(arguments), dict(keywords))
        verdict, detail = runner.call(call)
        if verdict == "error" or (
            (verdict == "unnamed-argument" and name in KNOWN_UNNAMED)
            or (verdict == "accident" and name in KNOWN_ACCIDENT)
        ):
            STATS["errors"] += 1
        elif verdict == "value":
            STATS["values"] += 1
        else:
            pytest.fail(f"{verdict}: {call!r}\n  {detail}", pytrace=False)

    run()


MODULES = ("rpr3", "rpr3.ident", "rpr3.plot", "rpr3.design", "rpr3.examples")


def public_items() -> dict[str, Any]:
    """Every public function, class, method and property of the fuzzed modules, by name:
    ``module:function``, ``module:Class`` (its constructor), ``module:Class.member``. From each
    module's ``__all__``; members from the class's own ``__dict__`` (not ``_`` names, but
    ``__call__``, ``__getitem__``, ``__contains__``, ``__len__``); exception classes and plain
    data (constants) are not callables and are left out."""
    import importlib

    dunders = {"__call__", "__getitem__", "__contains__", "__len__"}
    out: dict[str, Any] = {}
    for mod_name in MODULES:
        mod = importlib.import_module(mod_name)
        for name in mod.__all__:
            obj = getattr(mod, name)
            if isinstance(obj, type) and issubclass(obj, BaseException):
                continue
            if isinstance(obj, type):
                out[f"{mod_name}:{name}"] = obj
                for member, attr in vars(obj).items():
                    if member.startswith("_") and member not in dunders:
                        continue
                    out[f"{mod_name}:{name}.{member}"] = attr
            elif callable(obj):
                out[f"{mod_name}:{name}"] = obj
    return out


# Fixtures (``@name`` targets) and the class each is an instance of: checked by
# test_the_suite_covers_every_public_name.
FIXTURE_CLASSES = {
    "robot": "rpr3:Robot",
    "reference": "rpr3:Reference",
    "jct": "rpr3:JointComputedTorque",
    "oct": "rpr3:OperationalComputedTorque",
    "oct_rrr": "rpr3:OperationalComputedTorque",
    "pd": "rpr3:PdGravity",
    "limited": "rpr3:LimitedOperational",
    "trajectory": "rpr3:Trajectory",
    "clik_result": "rpr3:ClikResult",
    "scenario_result": "rpr3:ScenarioResult",
    "logger": "rpr3:Logger",
    "log_data": "rpr3:LogData",
    "pendulum": "rpr3.ident:Pendulum",
    "linearizing": "rpr3.ident:LinearizingController",
    "excitation": "rpr3.ident:Excitation",
    "base_parameters": "rpr3.ident:BaseParameters",
    "identification": "rpr3.ident:Identification",
    "run_file": "rpr3:RunFile",
    "mechanism": "rpr3:Mechanism",
    "mechanism_prr": "rpr3:Mechanism",
    "mechanism_mixed": "rpr3:Mechanism",
}

# Public items with no target yet, each with why (issue 29: listed, not hidden; the guard
# fails for any public item added that is neither fuzzed nor listed here).
NOT_FUZZED: dict[str, str] = {
    # The live view binds a port and serves it: tests/python/test_live.py drives it with a
    # real WebSocket client.
    **{
        f"rpr3:{k}": "binds a port (tests/python/test_live.py)"
        for k in [
            "LiveServer",
            "LiveServer.wait_for_client",
            "LiveServer.close",
            "LiveServer.url",
            "LiveServer.closed",
            "LiveServer.port",
            "LiveServer.cut_off",
            "serve_live",
        ]
    },
    "rpr3.ident:PendulumTrajectory.__len__": "a length (no argument)",
    # rpr3.design (pure Python over the core's design::evaluate, which tests/fuzz.rs fuzzes):
    # no target yet (issue 29, left for a follow-up: its sweeps and optimisations run for
    # seconds a call; tests/python/test_design.py checks each).
    **{
        f"rpr3.design:{k}": "no fuzz target yet (issue 29 follow-up)"
        for k in [
            "Metric",
            "Task",
            "Task.scenario",
            "Task.reference",
            "Task.controller",
            "Task.dt",
            "Task.duration",
            "Task.kp",
            "Task.kv",
            "Task.force_limit",
            "Task.as_dict",
            "Task.from_dict",
            "reference_family",
            "evaluate",
            "sweep",
            "sample_points",
            "optimize",
            "OptimizationResult",
            "OptimizationResult.plot_front",
            "OptimizationResult.plot_designs",
            "monte_carlo",
            "MonteCarloResult",
            "MonteCarloResult.plot_histogram",
            "tables_equal",
            "write_parquet",
            "read_parquet",
            "plot_front",
            "plot_designs",
            "plot_histogram",
        ]
    },
}


def _covered() -> set[str]:
    """The public items the targets reach: a target's own name, a fixture's method, and every
    property of a class whose instances the targets return or use (``_nonfinite`` reads them
    all)."""
    names = set()
    for t in T:
        if t.startswith("@"):
            fx, _, member = t[1:].partition(".")
            names.add(f"{FIXTURE_CLASSES.get(fx, '?')}.{member.split('[')[0]}")
        else:
            names.add(t.split("[")[0])
    return names


def test_the_suite_covers_every_public_name():
    """Each public function, class, method and property of rpr3, rpr3.ident, rpr3.plot,
    rpr3.design and rpr3.examples is a fuzz target (or reached as a result's property, or
    listed in NOT_FUZZED with its reason); every name listed exists."""
    items = public_items()
    covered = _covered()
    reached = {c for c in FIXTURE_CLASSES.values()} | RESULT_CLASSES
    missing = []
    for key, attr in items.items():
        if key in covered or key in NOT_FUZZED:
            continue
        owner = key.rsplit(".", 1)[0] if "." in key.split(":")[1] else None
        is_property = isinstance(attr, property) or type(attr).__name__ == "getset_descriptor"
        if owner is not None and is_property and owner in reached:
            continue  # read by _nonfinite on every instance a target returns
        if owner is None and key in reached:
            continue  # a result type: built by the library, reached through the targets
        missing.append(key)
    assert not missing, f"{len(missing)} public items have no fuzz target: {missing}"
    stale = [k for k in NOT_FUZZED if k not in items]
    assert not stale, f"NOT_FUZZED names no public item: {stale}"
    assert all(c in items for c in FIXTURE_CLASSES.values())


# Result types: returned by the targets (their properties read by _nonfinite), not built by
# a user.
RESULT_CLASSES = {
    "rpr3:Trajectory",
    "rpr3:ClikResult",
    "rpr3:ScenarioResult",
    "rpr3:LogData",
    "rpr3:RunFile",
    "rpr3.ident:PendulumObservability",
    "rpr3.ident:PendulumTrajectory",
    "rpr3.ident:PendulumReconstruction",
    "rpr3.ident:Regressor",
    "rpr3.ident:BaseParameters",
    "rpr3.ident:Excitation",
    "rpr3.ident:Identification",
}


def test_the_fixtures_are_of_their_classes(tmp_path):
    """FIXTURE_CLASSES says the truth: each fixture is an instance of its class."""
    import importlib

    fx = _fixtures(tmp_path)
    for name, cls in FIXTURE_CLASSES.items():
        mod, _, cname = cls.partition(":")
        assert isinstance(fx[name](), getattr(importlib.import_module(mod), cname)), name


# --- the named cases, one regression test each ------------------------------------


def test_null_space_facts_of_1e308_ends(runner):
    """It hung (nalgebra's uncapped SVD on an overflowed matrix, holding the GIL)."""
    verdict, detail = runner.call(Call("@robot.null_space_facts", ([1e308, 1e308, 1e308],), {}))
    assert verdict == "error" and "ValueError" in detail and "pose" in detail, detail


def test_nan_time_is_a_value_error_not_a_panic():
    import rpr3

    robot = rpr3.Robot.reference()
    h = robot.home_pose
    ref = rpr3.Reference.sampled([0.0, 1.0, 2.0], np.array([h, h + 1.0, h]))
    with pytest.raises(ValueError, match="t"):
        ref.sample(float("nan"))
    for ctrl in (
        rpr3.JointComputedTorque(robot, ref),
        rpr3.OperationalComputedTorque(robot, ref),
        rpr3.PdGravity(robot, ref),
        rpr3.LimitedOperational(robot, ref, 100.0),
    ):
        with pytest.raises(ValueError, match="t"):
            ctrl(float("nan"), h, np.zeros(3))
    # Times so far apart that the spline overflowed: rejected at construction.
    with pytest.raises(ValueError, match="sample 1"):
        rpr3.Reference.sampled([0.0, 5e203], np.array([h, h]))


def test_planar_mobility_does_not_overflow():
    import rpr3

    assert rpr3.planar_mobility(2**31, 0) == 3 * 2**31
    assert rpr3.planar_mobility(2**32 - 1, 0, 0) == 3 * (2**32 - 1)
    with pytest.raises(OverflowError):
        rpr3.planar_mobility(2**32, 0)
    with pytest.raises(OverflowError):
        rpr3.planar_mobility(-1, 0)


@pytest.mark.parametrize("pose", [[1e200, 0.0, 0.0], [1e308, 1e308, 1e308], [50.0, 30.0, 1e300]])
def test_extreme_finite_poses_are_value_errors_naming_the_argument(pose):
    import rpr3

    robot = rpr3.Robot.reference()
    v = np.zeros(3)
    calls = {
        "inverse_kinematics": lambda: robot.inverse_kinematics(pose),
        "mass_matrix": lambda: robot.mass_matrix(pose),
        "bias_forces": lambda: robot.bias_forces(pose, v),
        "kinetic_energy": lambda: robot.kinetic_energy(pose, v),
        "constraint_matrix": lambda: robot.constraint_matrix(pose),
        "jacobian_derivative": lambda: robot.jacobian_derivative(pose, v),
        "forward_dynamics": lambda: robot.forward_dynamics(pose, v, v),
        "inverse_dynamics": lambda: robot.inverse_dynamics(pose, v, v),
        "null_space_basis": lambda: robot.null_space_basis(pose),
    }
    for name, call in calls.items():
        with pytest.raises(ValueError, match="pose"):
            call()
            pytest.fail(name)
    with pytest.raises(ValueError, match="velocity"):
        robot.kinetic_energy(robot.home_pose, [1e200, 0.0, 0.0])
    with pytest.raises(ValueError, match="force"):
        robot.forward_dynamics(robot.home_pose, v, [0.0, 1e300, 0.0])


def test_each_controller_failure_has_its_own_class():
    import rpr3

    robot = rpr3.Robot.reference()
    ref = rpr3.Reference.report("control-test2")
    ctrl = rpr3.JointComputedTorque(robot, ref)
    on_anchor = [0.0, 10.0 / math.sqrt(3.0), 0.0]  # platform anchor 1 on base anchor 1
    with pytest.raises(rpr3.DegenerateLegError):
        ctrl(0.0, on_anchor, np.zeros(3))
    with pytest.raises(rpr3.SingularityError) as e:
        ctrl(0.0, [50.0, 28.0, -math.pi / 3], np.zeros(3))
    assert type(e.value) is rpr3.SingularityError
    assert issubclass(rpr3.DegenerateLegError, rpr3.SingularityError)
    for cls in (rpr3.MassMatrixError, rpr3.QpInfeasibleError, rpr3.NumericalError):
        assert issubclass(cls, rpr3.Error) and not issubclass(cls, rpr3.SingularityError)


def test_long_computations_check_their_limits_before_allocating():
    import rpr3
    from rpr3 import ident

    robot = rpr3.Robot.reference()
    with pytest.raises(ValueError, match="duration"):
        ident.Pendulum(0.35, 4.905).simulate(0.1, duration=1e9, dt=1e-3)
    with pytest.raises(ValueError, match="duration"):
        rpr3.simulate(robot, robot.home_pose, np.zeros(3), None, duration=1e5, dt=1e-3)
    with pytest.raises(ValueError, match="duration"):
        rpr3.clik(robot, robot.home_pose, duration=1e5, dt=1e-3)
    with pytest.raises(ValueError, match="samples"):
        ident.design_excitation(robot, samples=2**31)
    with pytest.raises(ValueError, match="max_iter"):
        robot.forward_kinematics(robot.inverse_kinematics(robot.home_pose), max_iter=10**9)


def test_data_that_excite_nothing_raise_identification_error():
    import rpr3
    from rpr3 import ident

    robot = rpr3.Robot.reference()
    with pytest.raises(ident.IdentificationError):
        ident.base_parameters(robot, robot.home_pose, np.zeros(3), np.zeros(3))


def test_pendulum_scalars_reject_nan():
    from rpr3 import ident

    p = ident.Pendulum(0.35, 4.905)
    c = ident.LinearizingController(p, 6.0, 9.0)
    for call in (
        lambda: p.acceleration(0.0, math.nan),
        lambda: p.torque(math.inf, 0.0),
        lambda: c.torque(0.0, 0.0, (0.0, 0.0, math.nan)),
        lambda: c.error_response(0.0, 0.0, math.nan),
    ):
        with pytest.raises(ValueError):
            call()


def test_summary_md_computes_the_transpose_gain_limit():
    """summary.md's stability limit was typed text ("K ≈ 20.35"); it is computed now."""
    from rpr3.__main__ import transpose_gain_limit

    lo, hi = transpose_gain_limit()
    assert 0 < hi - lo <= 0.05
    assert round(lo, 2) == 20.31 and round(hi, 2) == 20.35  # README, CLIK test 2
