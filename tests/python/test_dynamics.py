"""Dynamics and simulation from Python: the forms agree, energy and power balance, inverse ∘
forward, stabilised closure, every error path."""

import math

import numpy as np
import pytest
import rpr3


@pytest.fixture(scope="module")
def heavy():
    """A design mounted in a vertical plane, with friction everywhere."""
    return rpr3.Robot(
        gravity=(0.0, -9.81),
        actuator_damping=[0.5, 0.2, 0.1],
        base_damping=0.3,
        platform_damping=[0.05, 0.2, 0.0],
    )


def states(n=30, seed=5):
    rng = np.random.default_rng(seed)
    x = np.column_stack(
        [50 + rng.uniform(-8, 8, n), 28.87 + rng.uniform(-6, 6, n), rng.uniform(-0.4, 0.4, n)]
    )
    v = rng.normal(scale=[2.0, 2.0, 0.3], size=(n, 3))
    f = rng.normal(scale=10.0, size=(n, 3))
    return x, v, f


@pytest.mark.parametrize("which", ["reference", "heavy"])
def test_three_forms_agree(robot, heavy, which):
    r = robot if which == "reference" else heavy
    x, v, f = states()
    w = np.array([0.3, -0.2, 0.5])
    a = r.forward_dynamics(x, v, f, wrench=w)
    assert a.shape == x.shape
    for form in ("kkt", "quasi"):
        b = r.forward_dynamics(x, v, f, form, wrench=w)
        assert np.abs(b - a).max() <= 1e-10 * np.abs(a).max()
    for k in range(5):
        np.testing.assert_array_equal(r.forward_dynamics(x[k], v[k], f[k], wrench=w), a[k])
        acc, lam = r.forward_dynamics(x[k], v[k], f[k], "kkt", wrench=w, return_reactions=True)
        np.testing.assert_allclose(
            lam, r.reaction_forces(x[k], v[k], a[k], f[k]), rtol=1e-9, atol=1e-9
        )


def test_inverse_of_forward(heavy):
    x, v, f = states()
    a = heavy.forward_dynamics(x, v, f)
    np.testing.assert_allclose(heavy.inverse_dynamics(x, v, a), f, rtol=1e-9, atol=1e-9)
    w = np.array([1.0, 2.0, -3.0])
    a = heavy.forward_dynamics(x[0], v[0], f[0], wrench=w)
    np.testing.assert_allclose(heavy.inverse_dynamics(x[0], v[0], a, wrench=w), f[0], atol=1e-9)


def test_mass_matrix_and_energy(robot):
    x, v, _ = states()
    M = robot.mass_matrix(x)
    T = robot.kinetic_energy(x, v)
    np.testing.assert_allclose(0.5 * np.einsum("ni,nij,nj->n", v, M, v), T, rtol=1e-12)
    np.testing.assert_allclose(
        robot.mass_matrix(robot.home_pose), np.diag([6.52, 6.52, 131.07]), atol=0.01
    )
    h = robot.bias_forces(x[0], v[0])
    np.testing.assert_allclose(
        np.linalg.solve(M[0], robot.jacobian(x[0]).T @ np.ones(3) - h),
        robot.forward_dynamics(x[0], v[0], np.ones(3)),
        rtol=1e-10,
    )


def test_power_balance(heavy):
    """dE/dt = τ·q̇ − friction losses, E = T + V, by central differences along the motion."""
    x, v, f = states(5)
    for xi, vi, fi in zip(x, v, f):
        a = heavy.forward_dynamics(xi, vi, fi)
        h = 1e-5

        def energy(s):
            xs, vs = xi + s * vi + 0.5 * s * s * a, vi + s * a
            return heavy.kinetic_energy(xs, vs) + heavy.potential_energy(xs)

        rate = (energy(h) - energy(-h)) / (2 * h)
        qd = heavy.leg_rates(xi, vi)
        th, ga = heavy.passive_rates(xi, vi)
        p = heavy.parameters
        loss = np.sum(
            p["actuator_damping"] * qd**2
            + p["base_damping"] * th**2
            + p["platform_damping"] * ga**2
        )
        assert abs(rate - (fi @ qd - loss)) < 1e-6 * max(1.0, abs(rate))


def test_singular_pose(robot):
    x = np.array([50.0, 30.0, -math.pi / 3])
    v, f = np.array([0.5, 0.1, 0.2]), np.array([1.0, 2.0, 3.0])
    a = robot.forward_dynamics(x, v, f)
    np.testing.assert_allclose(robot.forward_dynamics(x, v, f, "kkt"), a, rtol=1e-9)
    with pytest.raises(rpr3.SingularityError):
        robot.forward_dynamics(x, v, f, "quasi")
    with pytest.raises(rpr3.SingularityError):
        robot.inverse_dynamics(x, v, a)


def test_simulate_conserves_energy(robot):
    tr = rpr3.simulate(robot, robot.home_pose, [2.0, -1.0, 0.1], None, duration=10.0, dt=1e-3)
    assert len(tr) == 10001 and tr.pose.shape == (10001, 3) and tr.reactions.shape == (10001, 3, 2)
    e = tr.kinetic_energy
    assert np.abs(e - e[0]).max() / e[0] <= 1e-8
    np.testing.assert_allclose(tr.leg_lengths, robot.inverse_kinematics(tr.pose), atol=1e-12)
    np.testing.assert_allclose(tr.t, np.arange(10001) * 1e-3, atol=1e-12)
    np.testing.assert_allclose(
        tr.det_jacobian[::1000], robot.singularity_det(tr.pose[::1000]), rtol=1e-12
    )


def test_simulate_kkt_closure_and_agreement(robot):
    law = lambda t, x, v: [math.sin(2 * t), 0.5, -math.cos(t)]  # noqa: E731
    m = rpr3.simulate(robot, robot.home_pose, [2.0, -1.0, 0.1], law, duration=10.0)
    k = rpr3.simulate(robot, robot.home_pose, [2.0, -1.0, 0.1], law, duration=10.0, form="kkt")
    assert k.closure_residual.max() <= 1e-9 * robot.length_scale
    assert np.abs(k.pose - m.pose).max() < 1e-6
    np.testing.assert_allclose(m.force[100], [math.sin(0.2), 0.5, -math.cos(0.1)], atol=1e-12)
    d = rpr3.simulate(
        robot, robot.home_pose, [2.0, -1.0, 0.1], law, duration=2.0, dt=0.01, method="dopri5"
    )
    assert np.abs(d.pose[-1] - m.pose[2000]).max() < 1e-7 and d.steps[0] > 0


def test_power_along_a_simulation(robot):
    """T(t_end) − T(0) = ∫ τ·q̇ dt (no gravity, no friction)."""
    f = np.tile([5.0, -3.0, 2.0], (2000, 1))
    tr = rpr3.simulate(robot, robot.home_pose, [0.0, 0.0, 0.0], f, duration=2.0, dt=1e-3)
    p = np.sum(tr.force * tr.leg_rates, axis=1)
    work = np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(tr.t))
    assert abs(tr.kinetic_energy[-1] - tr.kinetic_energy[0] - work) < 1e-5 * max(1.0, work)


def test_open_loop_samples_are_held(robot):
    f = np.zeros((100, 3))
    f[50:] = [1.0, 1.0, 1.0]
    tr = rpr3.simulate(robot, robot.home_pose, [0, 0, 0], f, duration=0.1)
    np.testing.assert_array_equal(tr.force[49], [0, 0, 0])
    np.testing.assert_array_equal(tr.force[50], [1, 1, 1])
    assert np.all(tr.velocity[50] == 0) and np.any(tr.velocity[51] != 0)
    const = rpr3.simulate(robot, robot.home_pose, [0, 0, 0], [1.0, 1.0, 1.0], duration=0.05)
    np.testing.assert_array_equal(const.force[-1], [1, 1, 1])


def test_runs_reusing_a_dropped_trajectory_are_the_fresh_runs(robot):
    """A run after a dropped trajectory (its storage reused) gives the same bits as the first,
    and a trajectory still held is never touched by later runs."""
    import gc

    def run(v0, duration):
        return rpr3.simulate(robot, robot.home_pose, v0, None, duration=duration)

    def signals(tr):
        names = ["t", "pose", "velocity", "acceleration", "leg_lengths", "base_angles"]
        names += ["platform_angles", "force", "reactions", "kinetic_energy", "det_jacobian"]
        return {n: np.array(getattr(tr, n), copy=True) for n in names}

    held = run([1.0, 0.0, 0.1], 0.5)
    kept = signals(held)
    first = signals(run([0.5, -0.2, 0.05], 1.0))  # its storage is free again at once
    gc.collect()
    for v0, duration in [([0.5, -0.2, 0.05], 1.0), ([2.0, 1.0, -0.1], 0.3)]:
        again = signals(run(v0, duration))
        if duration == 1.0:
            for n, a in first.items():
                np.testing.assert_array_equal(again[n], a, err_msg=n)
        assert len(again["t"]) == round(duration / 1e-3) + 1
    for n, a in kept.items():
        np.testing.assert_array_equal(getattr(held, n), a, err_msg=n)


def test_leaving_the_stroke_raises_with_the_partial_trajectory(robot):
    with pytest.raises(rpr3.WorkspaceError, match=r"left its stroke") as e:
        rpr3.simulate(robot, robot.home_pose, [0, 0, 0], [50.0, -20.0, -20.0], duration=10.0)
    err = e.value
    assert isinstance(err, rpr3.SimulationError) and isinstance(err, rpr3.Error)
    tr = err.trajectory
    assert 0 < err.time < 10 and len(tr) == round(err.time / 1e-3)
    assert robot.within_strokes(tr.leg_lengths[-1])
    assert np.isfinite(tr.pose).all()


def test_force_callable_errors(robot):
    class Boom(Exception):
        pass

    def boom(t, x, v):
        if t > 0.01:
            raise Boom("at t")
        return np.zeros(3)

    with pytest.raises(Boom):
        rpr3.simulate(robot, robot.home_pose, [0, 0, 0], boom, duration=0.1)
    with pytest.raises(ValueError, match=r"must return shape \(3,\)"):
        rpr3.simulate(robot, robot.home_pose, [0, 0, 0], lambda t, x, v: [1.0, 2.0], duration=0.1)
    with pytest.raises(ValueError, match=r"must return 3 numbers"):
        rpr3.simulate(robot, robot.home_pose, [0, 0, 0], lambda t, x, v: "x", duration=0.1)
    with pytest.raises(rpr3.SimulationError, match=r"force is not finite"):
        rpr3.simulate(
            robot, robot.home_pose, [0, 0, 0], lambda t, x, v: [np.nan, 0, 0], duration=0.1
        )


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda r: r.forward_dynamics([50, 30, 0], [0, 0], [0, 0, 0]), r"velocity must have shape"),
        (
            lambda r: r.forward_dynamics([50, 30, 0], [0, 0, 0], [0, np.nan, 0]),
            r"force\[1\] must be finite",
        ),
        (
            lambda r: r.forward_dynamics([50, 30, 0], [0, 0, 0], [0, 0, 0], "lagrange"),
            r"form must be",
        ),
        (
            lambda r: r.forward_dynamics(np.zeros((2, 3)) + 50, np.zeros((3, 3)), np.zeros((2, 3))),
            r"same shape",
        ),
        (
            lambda r: r.forward_dynamics([50, 30, 0], [0, 0, 0], [0, 0, 0], wrench=[1, 2]),
            r"wrench must have shape",
        ),
        (
            lambda r: r.forward_dynamics(
                np.full((2, 3), 50.0), np.zeros((2, 3)), np.zeros((2, 3)), return_reactions=True
            ),
            r"single state",
        ),
        (
            lambda r: r.inverse_dynamics([50, 30, 0], [0, 0, 0], [np.inf, 0, 0]),
            r"acceleration\[0\] must be finite",
        ),
        (lambda r: r.kinetic_energy([50, 30, 0], np.zeros((2, 3))), r"same shape"),
        (lambda r: r.mass_matrix([1, 2]), r"pose must have shape"),
        (
            lambda r: rpr3.simulate(r, [50, 30, 0], [0, 0, 0], None, duration=1.0, dt=0.0),
            r"dt must be finite and > 0",
        ),
        (
            lambda r: rpr3.simulate(r, [50, 30, 0], [0, 0, 0], None, duration=-1.0),
            r"duration must be",
        ),
        (
            lambda r: rpr3.simulate(r, [50, 30, 0], [0, 0, 0], None, method="euler"),
            r"method must be",
        ),
        (lambda r: rpr3.simulate(r, [50, 30, 0], [0, 0, 0], None, form="x"), r"form must be"),
        (lambda r: rpr3.simulate(r, [50, 30], [0, 0, 0], None), r"pose0 must have shape"),
        (
            lambda r: rpr3.simulate(r, [50, 30, 0], [0, np.nan, 0], None),
            r"velocity0\[1\] must be finite",
        ),
        (
            lambda r: rpr3.simulate(r, [50, 30, 0], [0, 0, 0], np.zeros((5, 3)), duration=1.0),
            r"5 samples for 1000 steps",
        ),
        (lambda r: rpr3.simulate(r, [50, 30, 0], [0, 0, 0], "push"), r"force must be a callable"),
        (
            lambda r: rpr3.simulate(
                r, [50, 30, 0], [0, 0, 0], None, baumgarte=(-1.0, 0.0), form="kkt"
            ),
            r"baumgarte.alpha",
        ),
        (
            lambda r: rpr3.simulate(r, [50, 30, 0], [0, 0, 0], None, method="dopri5", rtol=0.0),
            r"rtol/atol",
        ),
        (lambda r: rpr3.Robot(gravity=[0, 1, 2]), r"gravity must have shape \(2,\)"),
        (lambda r: rpr3.Robot(actuator_damping=-1.0), r"actuator_damping\[0\] must be >= 0"),
        (
            lambda r: rpr3.Robot(platform_damping=[0, 0, np.nan]),
            r"platform_damping\[2\] must be finite",
        ),
    ],
)
def test_bad_arguments(robot, call, match):
    with pytest.raises(ValueError, match=match):
        call(robot)


def test_initial_state_on_a_base_anchor(robot):
    with pytest.raises(rpr3.SingularityError, match="zero length"):
        rpr3.simulate(robot, [0.0, 10 / math.sqrt(3), 0.0], [0, 0, 0], None, duration=0.1)


def test_parameters_round_trip(heavy):
    p = heavy.parameters
    np.testing.assert_array_equal(p["gravity"], [0, -9.81])
    np.testing.assert_array_equal(p["base_damping"], [0.3] * 3)


def test_forward_dynamics_any_layout_is_the_same_and_satisfies_the_equations(heavy):
    """The binding reads C-contiguous float64 in place and everything else through numpy; the
    batch writes its output in place. Every layout gives the same accelerations, and they
    satisfy M ẍ + h = J_Aᵀ τ, built from the other bindings (mass_matrix, bias_forces,
    jacobian: another route through the core)."""
    x, v, f = states(n=700)  # over the core's parallel threshold (512 rows)
    a = heavy.forward_dynamics(x, v, f)
    assert a.shape == (700, 3) and a.dtype == np.float64 and a.flags.c_contiguous
    for k in (0, 1, 350, 699):
        m = heavy.mass_matrix(x[k])
        h = heavy.bias_forces(x[k], v[k])
        j = heavy.jacobian(x[k])
        np.testing.assert_allclose(m @ a[k] + h, j.T @ f[k], rtol=1e-10, atol=1e-9)
    layouts = {
        "fortran": lambda y: np.asfortranarray(y),
        "strided": lambda y: np.repeat(y, 2, axis=0)[::2],
        "transposed view": lambda y: np.ascontiguousarray(y.T).T,
        "big-endian": lambda y: y.astype(">f8"),
        "list": lambda y: y.tolist(),
    }
    for name, layout in layouts.items():
        b = heavy.forward_dynamics(layout(x), layout(v), layout(f))
        np.testing.assert_array_equal(b, a, err_msg=name)
    # Single states: a (3,) view of any stride, another dtype, a list, a subclass.
    k = 3
    wide = np.zeros((3, 2))
    wide[:, 0] = x[k]

    class Sub(np.ndarray):
        pass

    for name, xk in {
        "strided (3,)": wide[:, 0],
        "negative stride": x[k][::-1].copy()[::-1],
        "list": list(x[k]),
        "subclass": x[k].copy().view(Sub),
    }.items():
        b = heavy.forward_dynamics(xk, v[k], f[k])
        assert b.shape == (3,), name
        np.testing.assert_array_equal(b, a[k], err_msg=name)
    np.testing.assert_array_equal(
        heavy.forward_dynamics(x[k], v[k].astype(np.float32).astype(np.float64), f[k]),
        heavy.forward_dynamics(x[k], v[k].astype(np.float32), f[k]),
    )
    # One state given as (1, 3) stays a batch; N = 0 is an empty batch.
    assert heavy.forward_dynamics(x[:1], v[:1], f[:1]).shape == (1, 3)
    assert heavy.forward_dynamics(x[:0], v[:0], f[:0]).shape == (0, 3)
    # The inputs are not written to.
    x0 = x.copy()
    heavy.forward_dynamics(x, v, f)
    np.testing.assert_array_equal(x, x0)


def test_a_batch_larger_than_the_limit_is_refused_before_it_is_read(robot):
    """A zero-stride view claims 2**40 rows of 24 bytes; it is refused at once (ValueError
    naming the argument and the limit) instead of being read for hours or aborting on a
    failed allocation; a zero-stride view within the limit is read as its values."""
    from numpy.lib.stride_tricks import as_strided

    x0 = robot.home_pose
    huge = as_strided(x0, shape=(2**40, 3), strides=(0, 8))
    zero = np.zeros(3)
    with pytest.raises(ValueError, match=r"pose has 1099511627776 rows.*268435456"):
        robot.forward_dynamics(huge, as_strided(zero, (2**40, 3), (0, 8)), huge)
    with pytest.raises(ValueError, match="velocity has"):
        robot.forward_dynamics(x0[None, :], as_strided(zero, (2**29, 3), (0, 8)), zero[None, :])
    small = as_strided(x0, shape=(1000, 3), strides=(0, 8))
    a = robot.forward_dynamics(small, np.zeros((1000, 3)), np.ones((1000, 3)))
    np.testing.assert_array_equal(
        a, np.tile(robot.forward_dynamics(x0, zero, np.ones(3)), (1000, 1))
    )


def test_forward_dynamics_batch_errors_name_the_argument_and_the_row(robot):
    x, v, f = states(n=600)
    bad = f.copy()
    bad[417, 2] = np.nan
    with pytest.raises(ValueError, match=r"force\[417, 2\] must be finite"):
        robot.forward_dynamics(x, v, bad)
    with pytest.raises(ValueError, match=r"pose must have shape \(3,\) or \(N, 3\)"):
        robot.forward_dynamics(x[:, :2], v, f)
    with pytest.raises(ValueError, match=r"same shape"):
        robot.forward_dynamics(x, v[:-1], f)
    # A pose on a base anchor (leg 1 of zero length) at row 300: a numerical failure, typed,
    # naming the row, in the serial (400 rows) and in the parallel batch (600 rows).
    on_anchor = x.copy()
    base, platform = robot.base, robot.platform
    # The pose whose platform anchor 0 sits on base anchor 0: x = B0 − P0 with φ = 0.
    on_anchor[300] = [base[0, 0] - platform[0, 0], base[0, 1] - platform[0, 1], 0.0]
    assert robot.inverse_kinematics(on_anchor[300])[0] == 0.0
    for n in (400, 600):
        with pytest.raises(rpr3.DegenerateLegError, match=r"row 300"):
            robot.forward_dynamics(on_anchor[:n], v[:n], f[:n])
