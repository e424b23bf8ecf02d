"""Independent peer models (Pinocchio, MuJoCo) of the 3-RPR, validated on their own, then
used to cross-check rpr3's dynamics.

The peers (tests/python/peers.py) are built from the robot's data only and use rpr3's
*kinematics* to convert states, never its dynamics. The first group of tests validates the
Pinocchio model without rpr3's dynamics: the converted states satisfy the loop closures, the
tree's kinetic energy is docs/model.md §7's closed form, the reduced mass matrix at home is docs/model.md §7's
diag(6.52, 6.52, 131), the proximal solver agrees with a dense KKT solve built from an
independent (hand-written) constraint, the constraint accelerations vanish, energy is
conserved with τ = 0 and the power balance dT/dt = τ·q̇ holds (and these checks catch a
deliberately wrong model). The last group compares rpr3 against it.
"""

from __future__ import annotations

import numpy as np
import peers
import pytest
import rpr3
from conftest import require

# requirements-dev.txt and the `test` extra install pin (Python >= 3.10) and mujoco
# (>= 3.11). Without them these tests skip on a developer's machine and fail under CI=true
# (conftest.require): a missing peer is never a silent pass.


@pytest.fixture(scope="module", autouse=True)
def _pinocchio():
    return require("pinocchio")


DESIGNS = {"reference": rpr3.Robot.reference, "random": peers.random_design}


@pytest.fixture(scope="module", params=sorted(DESIGNS))
def design(request):
    robot = DESIGNS[request.param]()
    return robot, peers.PinocchioRPR(robot)


@pytest.fixture(scope="module")
def states(design):
    robot, _ = design
    return peers.random_states(robot, 50, seed=11)


def fourth_order_rate(f, h: float) -> float:
    """f'(0) by the five-point stencil."""
    return (-f(2 * h) + 8 * f(h) - 8 * f(-h) + f(-2 * h)) / (12 * h)


def energy_rate(model, pose, velocity, tau, h: float = 1e-3) -> float:
    """dT/dt along the model's own flow: d/ds T(x + s ẋ, ẋ + s ẍ) at s = 0."""
    acc = model.forward_dynamics(pose, velocity, tau)
    return fourth_order_rate(
        lambda s: model.kinetic_energy(pose + s * velocity, velocity + s * acc), h
    )


# --- the Pinocchio model on its own ---------------------------------------------------------


def test_converted_states_close_the_loops(design, states):
    robot, model = design
    for pose, vel, _ in zip(*states):
        pos, vel_res = model.constraint_residuals(pose, vel)
        assert np.abs(pos).max() <= 1e-12 * robot.length_scale
        assert np.abs(vel_res).max() <= 1e-12 * (1 + np.abs(vel).max() * robot.length_scale)


def test_tree_kinetic_energy_is_the_model_formula(design, states):
    robot, model = design
    planar = peers.PinocchioRPR(robot, "planar")
    for pose, vel, _ in zip(*states):
        t = peers.analytic_kinetic_energy(robot, pose, vel)
        assert model.kinetic_energy(pose, vel) == pytest.approx(t, rel=1e-13)
        assert planar.kinetic_energy(pose, vel) == pytest.approx(t, rel=1e-13)


def test_reduced_mass_matrix_at_home_is_the_model_value():
    robot = rpr3.Robot.reference()
    M = peers.PinocchioRPR(robot).reduced_mass_matrix(robot.home_pose)
    np.testing.assert_allclose(M, np.diag([6.52, 6.52, 131.0]), rtol=2e-3, atol=1e-12)


def dense_kkt(robot, model: peers.PinocchioRPR, pose, vel, tau) -> np.ndarray:
    """The tree's ddq by a dense KKT solve: Pinocchio's M and nle, our own constraint.

    The loop-closure acceleration residual (peers.loop_acceleration_residual, written by hand)
    is affine in ddq: r(a) = J a + γ, so γ = r(0) and J's columns are r(e_k) − γ. Only the six
    planar rows, so the KKT matrix is regular and no regularisation is involved. For the
    default (PX-PY-RZ chain) platform, whose ddq[6:9] is (ẍ, ÿ, φ̈).
    """
    assert model.platform_joint == "chain"
    pin = require("pinocchio")
    s = peers.tree_state(robot, pose, vel)
    q, v, t = model.pin_state_from_tree(s, tau)
    M = pin.crba(model.model, model.data, q)
    M = np.triu(M) + np.triu(M, 1).T
    b = pin.nonLinearEffects(model.model, model.data, q, v)

    def res(a):
        return peers.loop_acceleration_residual(robot, s, a[0:6:2], a[1:6:2], a[6:9]).ravel()

    g = res(np.zeros(9))
    J = np.column_stack([res(e) - g for e in np.eye(9)])
    K = np.block([[M, J.T], [J, np.zeros((6, 6))]])
    return np.linalg.solve(K, np.concatenate([t - b, -g]))[:9]


def test_proximal_solution_is_the_dense_kkt_solution(design, states):
    robot, model = design
    worst = 0.0
    for pose, vel, tau in zip(*states):
        q, v, t = model.pin_state(pose, vel, tau)
        a = np.array(model.solve(q, v, t))
        ref = dense_kkt(robot, model, pose, vel, tau)
        worst = max(worst, np.abs(a - ref).max() / np.abs(ref).max())
    assert worst <= 1e-12  # achieved: ~1e-15 (mu = 1e-9, 2–3 proximal iterations)


def test_constraint_accelerations_vanish(design, states):
    robot, model = design
    for pose, vel, tau in zip(*states):
        s, a, xdd = model.forward_dynamics_tree(pose, vel, tau)
        r = peers.loop_acceleration_residual(robot, s, a[0:6:2], a[1:6:2], xdd)
        scale = np.abs(a).max() * robot.length_scale + np.abs(vel).max() ** 2
        assert np.abs(r).max() <= 1e-13 * scale  # achieved: ~1e-15 · scale


def test_planar_joint_and_chain_agree(design, states):
    robot, model = design
    planar = peers.PinocchioRPR(robot, "planar")
    for pose, vel, tau in zip(*states):
        a = model.forward_dynamics(pose, vel, tau)
        b = planar.forward_dynamics(pose, vel, tau)
        assert peers.scaled_rel_error(b, a, robot.platform_radius)[0] <= 1e-12


def rk4_energy_drift(model, pose, vel, dt: float, steps: int) -> tuple[float, np.ndarray]:
    """Integrate the platform's (x, ẋ) with τ = 0 by RK4; max |T − T0| / T0 and the end pose."""
    tau = np.zeros(3)

    def f(x, v):
        return v, model.forward_dynamics(x, v, tau)

    x, v = np.array(pose, float), np.array(vel, float)
    t0 = model.kinetic_energy(x, v)
    drift = 0.0
    for _ in range(steps):
        k1 = f(x, v)
        k2 = f(x + dt / 2 * k1[0], v + dt / 2 * k1[1])
        k3 = f(x + dt / 2 * k2[0], v + dt / 2 * k2[1])
        k4 = f(x + dt * k3[0], v + dt * k3[1])
        x = x + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v = v + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        drift = max(drift, abs(model.kinetic_energy(x, v) - t0) / t0)
    return drift, x


def test_energy_is_conserved_without_forces(design, states):
    robot, model = design
    for pose, vel, _ in list(zip(*states))[:4]:
        drift, end = rk4_energy_drift(model, pose, vel, dt=1e-3, steps=200)  # 0.2 s
        assert robot.within_strokes(robot.inverse_kinematics(end))
        assert drift <= 1e-12  # achieved: ~3e-15


def test_power_balance(design, states):
    robot, model = design
    for pose, vel, tau in zip(*states):
        qd = robot.leg_rates(pose, vel)
        rate = energy_rate(model, pose, vel, tau)
        assert abs(rate - tau @ qd) <= 1e-10 * (np.abs(tau) @ np.abs(qd))  # achieved: ~1e-12
        t0 = model.kinetic_energy(pose, vel)
        assert abs(energy_rate(model, pose, vel, np.zeros(3))) <= 1e-10 * t0


class _PlanarWithoutCoriolis(peers.PinocchioRPR):
    """A deliberately wrong mapping: the planar joint's local acceleration without ω × v."""

    def platform_acceleration(self, q, v, a):
        phi = np.arctan2(q[9], q[8])
        return np.concatenate([peers.rot(phi) @ a[6:8], [a[8]]])


def test_the_energy_checks_catch_a_wrong_model():
    robot = rpr3.Robot.reference()
    wrong = _PlanarWithoutCoriolis(robot, "planar")
    poses, vels, _ = peers.random_states(robot, 10, seed=5)
    errors = [
        abs(energy_rate(wrong, p, v, np.zeros(3))) / wrong.kinetic_energy(p, v)
        for p, v in zip(poses, vels)
    ]
    assert max(errors) > 1e-3


# --- MuJoCo against Pinocchio ----------------------------------------------------------------


def test_mujoco_is_close_to_pinocchio(design, states):
    require("mujoco")
    robot, model = design
    mj = peers.MujocoRPR(robot)
    a_pin = np.array([model.forward_dynamics(*s) for s in zip(*states)])
    a_mj = np.array([mj.forward_dynamics(*s) for s in zip(*states)])
    err = peers.scaled_rel_error(a_mj, a_pin, robot.platform_radius)
    # Soft constraints, regulariser (1 − 0.9999)/0.9999 of the Delassus diagonal: median
    # ~2e-5, worst ~1e-4 on these states.
    assert np.median(err) <= 1e-4 and err.max() <= 1e-3
    for pose, vel, _ in zip(*states):
        assert mj.kinetic_energy(pose, vel) == pytest.approx(
            model.kinetic_energy(pose, vel), rel=1e-9
        )


# --- rpr3 against Pinocchio -----------------------------------------------------------------

# The Pinocchio model agrees with a regular dense KKT solve to ~1e-15 (see above), so this
# bound is rpr3's budget: a few hundred ulps amplified by the conditioning (> 0.05) of the poses.
RPR3_TOL = 1e-10


def test_rpr3_forward_dynamics_matches_pinocchio(design, states):
    robot, model = design
    poses, vels, taus = states
    a_pin = np.array([model.forward_dynamics(p, v, t) for p, v, t in zip(poses, vels, taus)])
    a_rpr3 = np.array([robot.forward_dynamics(p, v, t) for p, v, t in zip(poses, vels, taus)])
    err = peers.scaled_rel_error(a_rpr3, a_pin, robot.platform_radius)
    assert err.max() <= RPR3_TOL, f"worst scaled relative error {err.max():.2e}"
    batch = np.asarray(robot.forward_dynamics(poses, vels, taus))
    assert batch.shape == (len(poses), 3)
    assert peers.scaled_rel_error(batch, a_pin, robot.platform_radius).max() <= RPR3_TOL


def test_rpr3_kinetic_energy_matches_pinocchio(design, states):
    robot, model = design
    for pose, vel, _ in zip(*states):
        assert robot.kinetic_energy(pose, vel) == pytest.approx(
            model.kinetic_energy(pose, vel), rel=1e-12
        )


def test_rpr3_mass_matrix_matches_pinocchio(design, states):
    robot, model = design
    for pose in states[0][:20]:
        M = model.reduced_mass_matrix(pose)
        np.testing.assert_allclose(
            robot.mass_matrix(pose), M, rtol=1e-12, atol=1e-12 * np.abs(M).max()
        )


def test_a_missing_peer_fails_under_ci_and_skips_elsewhere(monkeypatch):
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="CI=true"):
        require("rpr3_no_such_peer")
    monkeypatch.delenv("CI")
    with pytest.raises(pytest.skip.Exception, match="not installed"):
        require("rpr3_no_such_peer")
