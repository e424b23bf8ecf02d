"""The family's dynamics from Python (``Mechanism.forward_dynamics`` and the rest), against
MuJoCo: ``Mechanism.to_mjcf`` carries the member's masses, inertias, gravity and friction, and
MuJoCo's own constrained dynamics of that tree (``mj_forward`` with the motors driven by τ)
must give rpr3's platform accelerations within its soft loop constraints' error (≤ 1e-3
relative, as for the 3-RPR in test_mjcf.py), for a 3-RRR, a 3-PRR and a mixed robot from
``examples/robots/`` with random link masses, centres, inertias, gravity and friction.
"""

from __future__ import annotations

import pathlib

import numpy as np
import peers
import pytest
import rpr3
from conftest import require

ROBOTS = pathlib.Path(__file__).resolve().parents[2] / "examples" / "robots"
FILES = ["3rrr-kotlarski.toml", "3prr-reference.toml", "mixed-rpr-rrr-prr.toml"]


def with_physics(m: rpr3.Mechanism, rng: np.random.Generator, damping: bool) -> rpr3.Mechanism:
    """``m`` with every link's mass, centre and inertia, gravity and friction drawn."""
    scale = m.length_scale

    def link():
        return {
            "mass": rng.uniform(0.2, 2.0),
            "com": scale * rng.uniform(0.05, 0.4),
            "inertia": scale**2 * rng.uniform(0.001, 0.05),
        }

    c = 1.0 if damping else 0.0
    legs = [
        {
            "proximal": link(),
            "distal": link(),
            "actuator_damping": c * rng.uniform(0.1, 2.0),
            "passive_damping": c * scale**2 * rng.uniform(0.01, 0.2),
            "platform_damping": c * scale**2 * rng.uniform(0.01, 0.2),
        }
        for _ in range(3)
    ]
    return m.with_inertia(
        {
            "platform": {
                "mass": rng.uniform(1.0, 5.0),
                "inertia": scale**2 * rng.uniform(0.01, 0.1),
            },
            "gravity": (rng.uniform(-1.0, 1.0) * scale / 100, -9.81 * scale / 100),
            "legs": legs,
        }
    )


def states(m: rpr3.Mechanism, rng: np.random.Generator, n: int):
    """n states near home, every leg away from its type-1 singularity and A regular."""
    scale = m.length_scale
    out = []
    while len(out) < n:
        x = m.home_pose + rng.uniform(-1, 1, 3) * [0.08 * scale, 0.08 * scale, 0.3]
        try:
            ok = np.abs(m.type1_measures(x)).min() > 0.2 and m.type2_measure(x) > 0.05
        except rpr3.Error:
            continue
        if ok:
            v = rng.uniform(-1, 1, 3) * [0.5 * scale, 0.5 * scale, 2.0]
            tau = rng.uniform(-1, 1, 3) * scale * 5.0
            out.append((x, v, tau))
    return [np.array(c) for c in zip(*out)]


@pytest.mark.parametrize("name", FILES)
def test_accelerations_match_mujoco(name):
    mujoco = require("mujoco")
    rng = np.random.default_rng(7)
    m = with_physics(rpr3.Mechanism.from_file(ROBOTS / name), rng, damping=True)
    model = mujoco.MjModel.from_xml_string(m.to_mjcf())
    d = mujoco.MjData(model)
    xs, vs, taus = states(m, rng, 40)
    a = m.forward_dynamics(xs, vs, taus)
    a_mj = np.empty_like(a)
    for k, (x, v, tau) in enumerate(zip(xs, vs, taus)):
        d.qpos[:], d.qvel[:] = m.mujoco_state(x, v)
        d.ctrl[:] = tau
        mujoco.mj_forward(model, d)
        a_mj[k] = d.qacc[6:9]
    err = peers.scaled_rel_error(a_mj, a, m.platform_radius)
    assert err.max() <= 1e-3, (name, err.max())
    assert np.median(err) <= 1e-4, (name, np.median(err))
    # The comparison has teeth: dropping the velocity terms, or the friction, is off by far more.
    still = peers.scaled_rel_error(
        m.forward_dynamics(xs, np.zeros_like(vs), taus), a, m.platform_radius
    )
    assert np.median(still) > 30 * np.median(err)
    frictionless = with_physics(
        rpr3.Mechanism.from_file(ROBOTS / name), np.random.default_rng(7), False
    )
    off = peers.scaled_rel_error(frictionless.forward_dynamics(xs, vs, taus), a, m.platform_radius)
    assert np.median(off) > 30 * np.median(err)


def test_the_two_forms_inverse_dynamics_and_energies_agree():
    rng = np.random.default_rng(3)
    for name in FILES:
        m = with_physics(rpr3.Mechanism.from_file(ROBOTS / name), rng, damping=True)
        xs, vs, taus = states(m, rng, 10)
        a = m.forward_dynamics(xs, vs, taus)
        np.testing.assert_allclose(
            m.forward_dynamics(xs, vs, taus, "kkt"), a, rtol=1e-9, atol=1e-12
        )
        np.testing.assert_allclose(m.inverse_dynamics(xs, vs, a), taus, rtol=1e-8, atol=1e-9)
        mass = m.mass_matrix(xs)
        kinetic = 0.5 * np.einsum("ni,nij,nj->n", vs, mass, vs)
        np.testing.assert_allclose(m.kinetic_energy(xs, vs), kinetic, rtol=1e-12)
        h = m.bias_forces(xs[0], vs[0])
        np.testing.assert_allclose(mass[0] @ a[0] + h, m.mass_matrix(xs[0]) @ a[0] + h)
        assert (m.dissipation(xs, vs) > 0).all()


def test_inertia_round_trips_and_bad_entries_name_themselves():
    m = rpr3.Mechanism.reference_prr()
    inertia = m.inertia
    assert m.with_inertia(inertia).inertia == inertia
    back = rpr3.Mechanism.from_toml(m.with_inertia({"gravity": (0.0, -9.81)}).to_toml())
    assert back.inertia["gravity"] == (0.0, -9.81)
    for bad, needle in [
        ({"legs": [{"distal": {"mass": -1.0}}, {}, {}]}, "legs[0].distal.mass"),
        ({"platform": {"inertia": 0.0}}, "platform.inertia"),
        ({"legs": [{}, {"elbow": 1.0}, {}]}, 'inertia["legs"][1]: unknown key "elbow"'),
        ({"legs": [{}, {}]}, "3 entries"),
        ({"gravity": "down"}, 'inertia["gravity"]'),
        ({"legs": [{}, {}, {"actuator_damping": "x"}]}, 'inertia["legs"][2]["actuator_damping"]'),
    ]:
        with pytest.raises(ValueError) as e:
            m.with_inertia(bad)
        assert needle in str(e.value), (bad, str(e.value))
    x = m.home_pose
    with pytest.raises(ValueError, match="tau"):
        m.forward_dynamics(x, np.zeros(3), [np.inf, 0.0, 0.0])
    with pytest.raises(ValueError, match="form"):
        m.forward_dynamics(x, np.zeros(3), np.zeros(3), "quasi")


def test_simulate_runs_every_member_and_reports_where_a_leg_cannot_follow():
    for name in FILES:
        m = rpr3.Mechanism.from_file(ROBOTS / name)
        x0 = m.home_pose + [0.01 * m.length_scale, 0.0, 0.05]
        run = m.simulate(x0, np.zeros(3), duration=0.5)
        assert run["pose"].shape == (501, 3) and run["t"][-1] == pytest.approx(0.5)
        # With no effort, no gravity and no friction the energy stays put.
        e = run["kinetic_energy"] + run["potential_energy"]
        assert np.ptp(e) <= 1e-10 * max(abs(e).max(), 1e-300) + 1e-300
        # A held constant effort gives the same run as a callable returning it (bit for bit).
        tau = np.array([1.0, -0.5, 0.2]) * m.length_scale
        held = m.simulate(x0, np.zeros(3), tau, duration=0.05)
        called = m.simulate(x0, np.zeros(3), lambda t, x, xd: tau, duration=0.05, hold=True)
        np.testing.assert_array_equal(held["pose"], called["pose"])
        adaptive = m.simulate(x0, np.zeros(3), tau, duration=0.05, method="dopri5")
        np.testing.assert_allclose(adaptive["pose"], held["pose"], rtol=1e-8, atol=1e-9)
    # Thrown out of its workspace, a 3-RRR stops with the samples before it.
    m = rpr3.Mechanism.reference_rrr()
    with pytest.raises((rpr3.SimulationError, rpr3.WorkspaceError)) as e:
        m.simulate(m.home_pose, [100.0, 0.0, 0.0], duration=2.0)
    tr = e.value.trajectory
    assert 1 < len(tr["t"]) < 2001 and 0 < e.value.time < 2.0
    assert (np.abs(m.type1_measures(tr["pose"])) > 0).all()
    with pytest.raises(ValueError, match="method"):
        m.simulate(m.home_pose, np.zeros(3), method="euler")
    with pytest.raises(ValueError, match="xd0"):
        m.simulate(m.home_pose, [np.nan, 0.0, 0.0])
    with pytest.raises(ZeroDivisionError):
        m.simulate(m.home_pose, np.zeros(3), lambda t, x, xd: 1 / 0)


def test_builtin_controllers_drive_a_member():
    """The 3-RPR's controllers take a Mechanism as their model and run inside
    Mechanism.simulate: operational computed torque with the exact model leaves the closed-form
    error e(t) = e0 (r2 e^{r1 t} − r1 e^{r2 t})/(r2 − r1) of ë + 10 ė + 20 e = 0."""
    m = rpr3.Mechanism.from_file(ROBOTS / "3rrr-kotlarski.toml")
    target = m.home_pose
    x0 = target + np.array([0.01, -0.008, 0.05])
    ref = rpr3.Reference.constant(target)
    run = m.simulate(x0, np.zeros(3), rpr3.OperationalComputedTorque(m, ref), duration=1.0)
    r1, r2 = np.roots([1.0, 10.0, 20.0])
    t = run["t"][[250, 500, 1000]]
    want = np.outer((r2 * np.exp(r1 * t) - r1 * np.exp(r2 * t)) / (r2 - r1), x0 - target)
    np.testing.assert_allclose(run["pose"][[250, 500, 1000]] - target, want, atol=1e-9)
    # The Python callable route gives the same run.
    ct = rpr3.OperationalComputedTorque(m, ref)
    called = m.simulate(x0, np.zeros(3), lambda t, x, xd: ct(t, x, xd), duration=0.05)
    np.testing.assert_allclose(called["pose"], run["pose"][:51], rtol=0, atol=1e-15)
    for law in (rpr3.JointComputedTorque, rpr3.PdGravity):
        out = m.simulate(x0, np.zeros(3), law(m, ref), duration=0.2)
        assert np.isfinite(out["pose"]).all()
    # A controller whose model has other legs is refused, for either plant.
    robot = rpr3.Robot.reference()
    with pytest.raises(ValueError, match="RPR-RPR-RPR"):
        m.simulate(x0, np.zeros(3), rpr3.OperationalComputedTorque(robot, ref))
    with pytest.raises(ValueError, match="RRR-RRR-RRR"):
        rpr3.simulate(robot, robot.home_pose, np.zeros(3), rpr3.PdGravity(m, ref))
    with pytest.raises(ValueError, match="model"):
        rpr3.PdGravity("robot", ref)
