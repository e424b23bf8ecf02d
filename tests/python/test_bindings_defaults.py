"""The defaults the stubs show are the defaults the compiled module uses.

The bindings take their defaults from the core's ``Default``s (``dt =
SimulationSettings::default().dt``). pyo3 prints such a default as ``...``, so those functions
carry a text signature with the numbers (for ``help()`` and stubtest), and the stubs
(``_rpr3.pyi``, ``ident.pyi``) show them too. For every default of every stub:

- the run-time signature shows the stub's value (``...`` only where a probe covers it);
- for every default taken from the core, a probe calls the function without the argument,
  with the stub's value, and with another value: the first two must agree and the third must
  differ (so the probe sees the argument, and the core's default is the number shown).
"""

from __future__ import annotations

import ast
import inspect
import math
import pathlib

import numpy as np
import pytest
import rpr3
import rpr3._rpr3 as compiled
import rpr3.ident as ident

STUBS = pathlib.Path(rpr3.__file__).parent
ROBOT = rpr3.Robot.reference()
HOME = ROBOT.home_pose


# --- the stubs' defaults ----------------------------------------------------------------


def _stub_defaults(path: pathlib.Path, module):
    """(qualified name, runtime callable, parameter, stub default) for each default."""
    tree = ast.parse(path.read_text())
    out = []

    def visit_def(node, owner, prefix):
        name = node.name
        if name.startswith("_") and name not in ("__new__", "__call__"):
            return
        target = owner if name == "__new__" else getattr(owner, name, None)
        if target is None:
            return
        a = node.args
        positional = a.posonlyargs + a.args
        pairs = list(zip(positional[len(positional) - len(a.defaults) :], a.defaults))
        pairs += [(k, d) for k, d in zip(a.kwonlyargs, a.kw_defaults) if d is not None]
        for arg, default in pairs:
            out.append((f"{prefix}{name}", target, arg.arg, ast.literal_eval(default)))

    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            visit_def(node, module, "")
        elif isinstance(node, ast.ClassDef) and hasattr(module, node.name):
            cls = getattr(module, node.name)
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    visit_def(item, cls, f"{node.name}.")
    return out


DEFAULTS = _stub_defaults(STUBS / "_rpr3.pyi", compiled) + _stub_defaults(
    STUBS / "ident.pyi", ident
)
# (The pure-Python helper track_pendulum is re-exported by the stub from rpr3/_ident.py, not
# restated: its defaults are its own.)


def _runtime_default(target, param):
    sig = inspect.signature(target)
    p = sig.parameters.get(param)
    assert p is not None, f"{target!r} has no parameter {param}"
    return p.default


# --- probes: what a call returns, comparable ---------------------------------------------


def snapshot(obj, depth=0):
    """A comparable picture of a result: arrays by value, objects by their properties."""
    if isinstance(obj, np.ndarray):
        return ("array", obj.shape, obj.dtype.str, obj.tobytes())
    if obj is None or isinstance(obj, (bool, int, float, str, bytes)):
        return obj
    if isinstance(obj, (list, tuple)):
        return tuple(snapshot(o, depth) for o in obj)
    if isinstance(obj, dict):
        return tuple(sorted((k, snapshot(v, depth)) for k, v in obj.items()))
    if depth > 2:
        return type(obj).__name__
    props = {}
    for name in dir(type(obj)):
        if name.startswith("_"):
            continue
        attr = inspect.getattr_static(type(obj), name)
        if callable(attr) or isinstance(attr, (staticmethod, classmethod)):
            continue
        props[name] = snapshot(getattr(obj, name), depth + 1)
    return (type(obj).__name__, tuple(sorted(props.items())))


def outcome(call):
    try:
        return ("value", snapshot(call()))
    except Exception as e:  # the probe compares failures too (a stroke left, a cap hit)
        return ("raised", type(e).__name__, str(e))


def _file(tmp, name, write):
    path = tmp / name
    write(path)
    return path.read_bytes()


def _pendulum_record():
    p = ident.Pendulum(0.35, 4.905)
    run = p.simulate(0.3, 0.0, lambda t, th, thd: 2.0 + math.sin(3.0 * t), duration=4.0)
    return run


def _ident_record():
    exc = ident.design_excitation(ROBOT, samples=40, iterations=20)
    t = np.linspace(0.0, exc.period, 400)
    x, v, a = exc.evaluate(t)
    f = ROBOT.inverse_dynamics(x, v, a)
    return t, x, v, a, f


_CACHE: dict = {}


def cached(key, make):
    if key not in _CACHE:
        _CACHE[key] = make()
    return _CACHE[key]


def _short_run():
    return rpr3.simulate(ROBOT, HOME, [0, 0, 0], [1.0, -1.0, 0.5], duration=0.05)


def _mcap(tmp, kw, kind):
    """A log's bytes: of a Logger (kind "logger") or of a run's to_mcap."""
    if kind == "logger":

        def write(path):
            with rpr3.Logger(path, **kw) as log:
                for k in range(200):
                    log.log(k * 1e-3, HOME + np.array([0.0, 0.0, -1.2 * k / 200]))

    else:
        run = {
            "Trajectory": _short_run,
            "ClikResult": lambda: rpr3.clik(ROBOT, HOME, duration=0.2),
            "ScenarioResult": lambda: rpr3.run_scenario("clik-test1", duration=0.2),
        }[kind]()

        def write(path):
            run.to_mcap(path, **kw)

    return _file(tmp, f"{kind}-{abs(hash(tuple(sorted(kw.items()))))}.mcap", write)


def _log_probe(kind):
    # A run that comes near the singular orientation φ = −π/3 (the Logger's), with enough
    # samples for several chunks of 4 KiB.
    return {
        "metres_per_unit": (lambda kw, tmp: _mcap(tmp, kw, kind), 0.5),
        "chunk_size": (lambda kw, tmp: _mcap(tmp, kw, kind), 4096),
        "singularity_threshold": (lambda kw, tmp: _mcap(tmp, kw, kind), 0.999),
        "scene": (lambda kw, tmp: _mcap(tmp, kw, kind), False),
        "scene_rate": (lambda kw, tmp: _mcap(tmp, kw, kind), 30.0),
        "compression": (lambda kw, tmp: _mcap(tmp, kw, kind), "lz4"),
    }


def _sim(**base):
    def call(kw, tmp):
        return rpr3.simulate(ROBOT, HOME, [0, 0, 0], **{**base, **kw})

    return call


def _clik(**base):
    ref = base.pop("ref", None) or rpr3.Reference.report("clik-test2")

    def call(kw, tmp):
        return rpr3.clik(ROBOT, ref, **{**base, **kw})

    return call


def _obs(**base):
    return lambda kw, tmp: ident.pendulum_observability(**{**base, **kw})


def _recon(kw, tmp):
    run = cached("pend", _pendulum_record)
    return ident.reconstruct_pendulum(run.t, run.theta, run.torque, **kw)


def _exc(kw, tmp):
    return ident.design_excitation(ROBOT, **{"samples": 30, "iterations": 15, **kw})


def _identify(**base):
    def call(kw, tmp):
        t, x, v, a, f = cached("ident", _ident_record)
        noisy = f + 1e-3 * np.sin(np.arange(f.size)).reshape(f.shape)
        return ident.identify(ROBOT, t, x, noisy, **{**base, **kw})

    return call


def _states():
    t, x, v, a, _ = cached("ident", _ident_record)
    return x[::10], v[::10], a[::10]


# "qualified name.parameter" → (call(kwargs, tmp_path), another value)
PROBES = {
    # rpr3.simulate: a push, a time-varying force, the constrained forms, a run out of the
    # strokes.
    "simulate.duration": (_sim(force=[1.0, 0.0, 0.0]), 0.5),
    "simulate.dt": (_sim(force=[1.0, 0.0, 0.0]), 2e-3),
    # Output steps of 0.1 s: the adaptive steps between them follow the tolerances.
    "simulate.rtol": (_sim(force=[100.0, -50.0, 20.0], method="dopri5", dt=0.1), 1e-3),
    "simulate.atol": (_sim(force=[100.0, -50.0, 20.0], method="dopri5", dt=0.1), 10.0),
    "simulate.baumgarte": (_sim(force=[50.0, -20.0, 10.0], form="kkt", duration=0.3), (0.0, 0.0)),
    "simulate.projection": (_sim(force=[50.0, -20.0, 10.0], form="kkt", duration=0.3), False),
    "simulate.enforce_strokes": (_sim(force=[3000.0, 0.0, 0.0]), False),
    "simulate.hold": (_sim(force=lambda t, x, v: [100.0 * math.sin(50.0 * t), 0.0, 0.0]), True),
    # rpr3.clik: the damped law for damping; test 3 meets the singular orientation.
    "clik.damping": (_clik(law="damped", duration=2.0), 3.0),
    "clik.dt": (_clik(duration=1.0), 2e-3),
    "clik.duration": (_clik(), 2.0),
    "clik.singularity_threshold": (_clik(ref=rpr3.Reference.report("clik-test3")), 0.2),
    # The force-limited controller near a stroke: the horizon predicts the legs' lengths.
    "LimitedOperational.__new__.horizon": (
        lambda kw, tmp: rpr3.LimitedOperational(
            ROBOT, HOME + np.array([30.0, 10.0, 0.0]), 1e4, **kw
        )(0.0, HOME + np.array([15.0, 5.0, 0.0]), np.array([300.0, 100.0, 0.0])),
        0.5,
    ),
    "Robot.forward_kinematics.tol": (
        lambda kw, tmp: ROBOT.forward_kinematics(
            ROBOT.inverse_kinematics(HOME + np.array([12.0, -7.0, 0.4])), return_info=True, **kw
        ),
        1e-4,
    ),
    "Robot.forward_kinematics.max_iter": (
        lambda kw, tmp: ROBOT.forward_kinematics(
            ROBOT.inverse_kinematics(HOME + np.array([12.0, -7.0, 0.4])), return_info=True, **kw
        ),
        1,
    ),
    "Robot.mode_changes.nodes": (
        lambda kw, tmp: ROBOT.mode_changes(ROBOT.inverse_kinematics(HOME), **kw)["lattice"],
        5,
    ),
    "Robot.to_mjcf.timestep": (lambda kw, tmp: ROBOT.to_mjcf(**kw), 1e-3),
    "Robot.to_mjcf.impedance": (lambda kw, tmp: ROBOT.to_mjcf(**kw), 0.99),
    "Robot.to_mjcf.time_constant": (lambda kw, tmp: ROBOT.to_mjcf(**kw), 1e-3),
    "Robot.to_mjcf.iterations": (lambda kw, tmp: ROBOT.to_mjcf(**kw), 7),
    "Robot.to_mjcf.tolerance": (lambda kw, tmp: ROBOT.to_mjcf(**kw), 1e-6),
    "evaluate_designs.orientations": (
        lambda kw, tmp: compiled.evaluate_designs([ROBOT], **kw),
        [0.3],
    ),
    "evaluate_designs.grid_nodes": (lambda kw, tmp: compiled.evaluate_designs([ROBOT], **kw), 11),
    "evaluate_designs.quantile": (lambda kw, tmp: compiled.evaluate_designs([ROBOT], **kw), 0.5),
    # rpr3.ident
    "pendulum_observability.tau": (_obs(xi=[0.35, 4.905, 0.4, 1.2]), 2.0),
    "pendulum_observability.tau_dot": (_obs(xi=[0.35, 4.905, 0.4, 1.2]), 1.0),
    "pendulum_observability.autonomous": (_obs(xi=[0.35, 4.905, 0.4, 1.2]), True),
    "pendulum_observability.tau_ddot": (
        _obs(xi=[1.0, 0.5, 0.1, 0.4, 1.2], parametrization="physical"),
        1.0,
    ),
    "pendulum_observability.tol": (_obs(xi=[0.35, 4.905, 0.4, 1.2]), 1e-3),
    # The physical parametrisation's known g (the core's Pendulum::STANDARD_GRAVITY).
    "pendulum_observability.gravity": (
        _obs(xi=[1.0, 0.5, 0.1, 0.4, 1.2], parametrization="physical"),
        1.62,
    ),
    "Pendulum.physical.gravity": (
        lambda kw, tmp: ident.Pendulum.physical(1.0, 0.5, 0.1, **kw),
        1.62,
    ),
    "Pendulum.simulate.duration": (
        lambda kw, tmp: ident.Pendulum(0.35, 4.905).simulate(0.3, **kw),
        2.0,
    ),
    "Pendulum.simulate.dt": (lambda kw, tmp: ident.Pendulum(0.35, 4.905).simulate(0.3, **kw), 2e-3),
    "reconstruct_pendulum.window": (_recon, 41),
    "reconstruct_pendulum.order": (_recon, 4),
    "reconstruct_pendulum.mask_tolerance": (_recon, 0.5),
    "reconstruct_pendulum.trim_edges": (_recon, False),
    "regressor.shared": (
        lambda kw, tmp: ident.regressor(ROBOT, *[s[0] for s in _states()], **kw),
        True,
    ),
    "regressor.friction": (
        lambda kw, tmp: ident.regressor(ROBOT, *[s[0] for s in _states()], **kw),
        True,
    ),
    "parameter_values.shared": (lambda kw, tmp: ident.parameter_values(ROBOT, **kw), True),
    "parameter_values.friction": (lambda kw, tmp: ident.parameter_values(ROBOT, **kw), True),
    "base_parameters.shared": (
        lambda kw, tmp: ident.base_parameters(ROBOT, *_states(), **kw),
        True,
    ),
    "base_parameters.friction": (
        lambda kw, tmp: ident.base_parameters(ROBOT, *_states(), **kw),
        True,
    ),
    "base_parameters.tol": (lambda kw, tmp: ident.base_parameters(ROBOT, *_states(), **kw), 0.5),
    "design_excitation.shared": (_exc, True),
    "design_excitation.friction": (_exc, True),
    "design_excitation.harmonics": (_exc, 1),
    "design_excitation.period": (_exc, 5.0),
    "design_excitation.samples": (
        lambda kw, tmp: ident.design_excitation(ROBOT, **{"iterations": 5, **kw}),
        20,
    ),
    "design_excitation.iterations": (
        lambda kw, tmp: ident.design_excitation(ROBOT, **{"samples": 20, **kw}),
        3,
    ),
    # A stroke margin the home pose does not meet (a ValueError); a conditioning bound that
    # binds.
    "design_excitation.stroke_margin": (_exc, 0.45),
    "design_excitation.min_measure": (_exc, 0.95),
    "design_excitation.seed": (_exc, 7),
    "identify.physical": (_identify(), False),
    "identify.shared": (_identify(), True),
    "identify.friction": (_identify(), True),
    "identify.tol": (_identify(), 0.5),
    # Consistent data are consistent under any margin: a negative one is refused instead.
    "identify.consistency_tol": (_identify(), -1.0),
}
for _kind in ("Trajectory", "ClikResult", "ScenarioResult"):
    for _p, _probe in _log_probe(_kind).items():
        PROBES[f"{_kind}.to_mcap.{_p}"] = _probe
for _p, _probe in _log_probe("logger").items():
    PROBES[f"Logger.__new__.{_p}"] = _probe


def _cases():
    for qual, target, param, stub in DEFAULTS:
        yield pytest.param(qual, target, param, stub, id=f"{qual}.{param}")


@pytest.mark.parametrize("qual,target,param,stub", list(_cases()))
def test_stub_default_is_the_runtime_default(qual, target, param, stub, tmp_path):
    runtime = _runtime_default(target, param)
    key = f"{qual}.{param}"
    if runtime is ...:
        assert key in PROBES, f"{key}: the run-time default is not printable; add a probe"
    else:
        assert type(runtime) is type(stub) and runtime == stub, (key, runtime, stub)
    if key not in PROBES:
        return
    call, other = PROBES[key]
    without = outcome(lambda: call({}, tmp_path))
    with_stub = outcome(lambda: call({param: stub}, tmp_path))
    with_other = outcome(lambda: call({param: other}, tmp_path))
    assert without == with_stub, f"{key}: the default is not the stub's {stub!r}"
    assert with_other != without, f"{key}: the probe does not see the argument"


def test_every_probe_is_used():
    keys = {f"{q}.{p}" for q, _, p, _ in DEFAULTS}
    assert not set(PROBES) - keys, set(PROBES) - keys
