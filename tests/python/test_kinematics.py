"""Inverse and direct kinematics, J_A and its derivative, against independent routes."""

import math

import numpy as np
import pytest
import rpr3


def ik_numpy(robot, x):
    """Leg lengths written out independently of the library (docs/model.md §2)."""
    c, s = math.cos(x[2]), math.sin(x[2])
    R = np.array([[c, -s], [s, c]])
    V = x[:2] + robot.platform @ R.T
    return np.linalg.norm(V - robot.base, axis=1)


def test_inverse_kinematics_matches_numpy(robot, poses):
    q = robot.inverse_kinematics(poses)
    assert q.shape == (len(poses), 3) and q.dtype == np.float64
    for x, qi in zip(poses[:20], q[:20]):
        np.testing.assert_allclose(qi, ik_numpy(robot, x), rtol=0, atol=1e-12)
        np.testing.assert_array_equal(robot.inverse_kinematics(x), qi)


def test_home_leg_lengths(robot):
    q = robot.inverse_kinematics(robot.home_pose)
    np.testing.assert_allclose(q, [math.hypot(50, 40 / math.sqrt(3))] * 3, atol=1e-12)
    assert abs(q[0] - 55.0757) < 1e-4


def test_inputs_accept_lists_and_ints(robot):
    np.testing.assert_allclose(
        robot.inverse_kinematics([50, 28, 0]), ik_numpy(robot, np.array([50.0, 28.0, 0.0]))
    )


def test_joint_angles(robot, poses):
    x = poses[3]
    a = robot.joint_angles(x)
    c, s = math.cos(x[2]), math.sin(x[2])
    V = x[:2] + robot.platform @ np.array([[c, -s], [s, c]]).T
    G = V - robot.base
    alpha = np.arctan2(G[:, 1], G[:, 0])
    np.testing.assert_allclose(a["alpha"], alpha, atol=1e-14)
    gamma = (alpha - x[2] + math.pi) % (2 * math.pi) - math.pi
    np.testing.assert_allclose(a["gamma"], gamma, atol=1e-14)
    np.testing.assert_allclose(a["directions"], G / np.linalg.norm(G, axis=1)[:, None], atol=1e-14)
    # The report's DH leg directions: (sin θ, −cos θ) for legs 1, 2 (docs/model.md §2).
    th = a["theta_dh"]
    np.testing.assert_allclose([math.sin(th[0]), -math.cos(th[0])], a["directions"][0], atol=1e-14)
    b = robot.joint_angles(poses[:5])
    assert b["alpha"].shape == (5, 3) and b["directions"].shape == (5, 3, 2)


def fd_jacobian(robot, x, h=1e-6):
    J = np.empty((3, 3))
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        J[:, k] = (ik_numpy(robot, x + e) - ik_numpy(robot, x - e)) / (2 * h)
    return J


def test_jacobian_against_finite_differences(robot, poses):
    Js = robot.jacobian(poses[:30])
    assert Js.shape == (30, 3, 3)
    for x, J in zip(poses[:30], Js):
        np.testing.assert_allclose(J, fd_jacobian(robot, x), atol=1e-7)


def test_jacobian_derivative_and_leg_rates(robot, poses):
    x, v = poses[5], np.array([2.0, -1.0, 0.3])
    h = 1e-6
    fd = (robot.jacobian(x + h * v) - robot.jacobian(x - h * v)) / (2 * h)
    np.testing.assert_allclose(robot.jacobian_derivative(x, v), fd, atol=1e-7)
    qd = (ik_numpy(robot, x + h * v) - ik_numpy(robot, x - h * v)) / (2 * h)
    np.testing.assert_allclose(robot.leg_rates(x, v), qd, atol=1e-7)


def test_within_strokes(robot):
    assert robot.within_strokes([30, 60, 90]) is True
    assert robot.within_strokes([29.99, 60, 60]) is False
    np.testing.assert_array_equal(robot.within_strokes([[40, 40, 40], [95, 40, 40]]), [True, False])


def test_kinematics_does_not_filter_by_stroke(robot):
    # A pose whose leg 1 is far outside the stroke: the geometry is still computed.
    x = np.array([10.0, 10.0, 0.0])
    q = robot.inverse_kinematics(x)
    assert q[0] < 30 and not robot.within_strokes(q)
    np.testing.assert_allclose(robot.forward_kinematics(q, guess=x + 0.5), x, atol=1e-9)


def test_forward_kinematics_round_trip(robot, poses):
    q = robot.inverse_kinematics(poses)
    for qi, x in zip(q[:50], poses[:50]):
        np.testing.assert_allclose(robot.forward_kinematics(qi), x, atol=1e-9)
    pose, it, res = robot.forward_kinematics(q[0], guess=poses[0] + 1e-3, return_info=True)
    assert isinstance(it, int) and 1 <= it <= 4
    assert 0 <= res <= 1e-12 * robot.length_scale
    np.testing.assert_allclose(ik_numpy(robot, pose), q[0], atol=1e-10)


def test_forward_kinematics_batch(robot, poses):
    q = robot.inverse_kinematics(poses)
    np.testing.assert_allclose(robot.forward_kinematics(q), poses, atol=1e-9)
    np.testing.assert_allclose(robot.forward_kinematics(q, guess=robot.home_pose), poses, atol=1e-9)
    x, it, res = robot.forward_kinematics(q, guess=poses + 1e-4, return_info=True)
    np.testing.assert_allclose(x, poses, atol=1e-9)
    assert it.shape == res.shape == (len(poses),) and it.max() <= 3 and res.max() <= 1e-10


def test_large_batch_matches_single(robot):
    rng = np.random.default_rng(3)
    n = 5000  # above the parallel threshold
    x = np.column_stack(
        [50 + rng.uniform(-10, 10, n), 29 + rng.uniform(-8, 8, n), rng.uniform(-0.5, 0.5, n)]
    )
    q = robot.inverse_kinematics(x)
    xb = robot.forward_kinematics(q)
    for k in rng.choice(n, 20, replace=False):
        np.testing.assert_array_equal(xb[k], robot.forward_kinematics(q[k]))


def test_tolerance_and_iterations(robot):
    x = np.array([70.0, 40.0, -math.pi / 6])
    q = robot.inverse_kinematics(x)
    _, it_tight, res = robot.forward_kinematics(q, tol=1e-14, return_info=True)
    _, it_loose, _ = robot.forward_kinematics(q, tol=1e-3, return_info=True)
    assert it_loose < it_tight and res <= 1e-12
    with pytest.raises(rpr3.ConvergenceError, match=r"did not converge after 2 iterations"):
        robot.forward_kinematics(q, max_iter=2)


def test_no_solution(robot):
    with pytest.raises(rpr3.NoSolutionError, match="no pose realises"):
        robot.forward_kinematics([5.0, 5.0, 5.0])
    with pytest.raises(rpr3.NoSolutionError, match="row 1"):
        robot.forward_kinematics([[55.0757, 55.0757, 55.0757], [5.0, 5.0, 5.0]])


def test_singular_start(robot):
    q = robot.inverse_kinematics([55, 30, -0.9])
    with pytest.raises(rpr3.SingularityError, match="singular Jacobian"):
        robot.forward_kinematics(q, guess=[50, 28, -math.pi / 3])


def test_zero_length_leg_is_a_singularity(robot):
    x = np.array([0.0, 10 / math.sqrt(3), 0.0])  # platform anchor 1 on base anchor 1
    assert robot.inverse_kinematics(x)[0] == 0.0
    with pytest.raises(rpr3.SingularityError, match="leg 1 has zero length"):
        robot.jacobian(x)


@pytest.mark.parametrize(
    "call, match",
    [
        (
            lambda r: r.inverse_kinematics([1.0, 2.0]),
            r"pose must have shape \(3,\) or \(N, 3\), got \[2\]",
        ),
        (lambda r: r.inverse_kinematics(np.zeros((4, 2))), r"pose must have shape"),
        (lambda r: r.inverse_kinematics(np.zeros((2, 3, 1))), r"pose must have shape"),
        (lambda r: r.inverse_kinematics([50, np.nan, 0]), r"pose\[1\] must be finite, got NaN"),
        (
            lambda r: r.inverse_kinematics([[50, 30, 0], [50, 30, np.inf]]),
            r"pose\[1, 2\] must be finite",
        ),
        (lambda r: r.jacobian([np.nan, 0, 0]), r"pose\[0\] must be finite"),
        (lambda r: r.jacobian_derivative([50, 30, 0], [1, 2]), r"velocity must have shape"),
        (
            lambda r: r.jacobian_derivative([50, 30, 0], [1, np.nan, 0]),
            r"velocity\[1\] must be finite",
        ),
        (
            lambda r: r.jacobian_derivative(np.zeros((2, 3)), [1, 0, 0]),
            r"pose must have shape \(3,\), got \(2, 3\)",
        ),
        (lambda r: r.leg_rates([50, 30, 0], [1, 0]), r"velocity must have shape"),
        (lambda r: r.forward_kinematics([50, 50]), r"q must have shape"),
        (lambda r: r.forward_kinematics([50, np.nan, 50]), r"q\[1\] must be finite"),
        (lambda r: r.forward_kinematics([50, -1, 50]), r"q\[1\] is a leg length and must be >= 0"),
        (lambda r: r.forward_kinematics([55, 55, 55], guess=[1, 2]), r"guess must have shape"),
        (
            lambda r: r.forward_kinematics([55, 55, 55], guess=[50, np.inf, 0]),
            r"guess\[1\] must be finite",
        ),
        (
            lambda r: r.forward_kinematics([55, 55, 55], guess=np.zeros((2, 3))),
            r"guess must have shape \(3,\) for a single q",
        ),
        (
            lambda r: r.forward_kinematics(np.full((3, 3), 55.0), guess=np.zeros((2, 3))),
            r"2 guesses for 3",
        ),
        (lambda r: r.forward_kinematics([55, 55, 55], tol=0.0), r"invalid setting tol"),
        (lambda r: r.forward_kinematics([55, 55, 55], tol=np.nan), r"invalid setting tol"),
        (lambda r: r.forward_kinematics([55, 55, 55], max_iter=-1), r"max_iter must be >= 0"),
        (lambda r: r.within_strokes([1, 2]), r"q must have shape"),
        (lambda r: r.assembly_modes([1, 2, -3]), r"q\[2\] is a leg length"),
    ],
)
def test_bad_arguments_raise_value_error(robot, call, match):
    with pytest.raises(ValueError, match=match):
        call(robot)


def test_wrong_types_raise(robot):
    with pytest.raises(ValueError, match="could not convert string to float"):
        robot.inverse_kinematics("abc")
    with pytest.raises(TypeError):
        robot.forward_kinematics([55, 55, 55], tol="small")


def test_assembly_modes(robot):
    x = np.array([58.0, 33.0, 0.35])
    q = robot.inverse_kinematics(x)
    modes = robot.assembly_modes(q)
    assert modes.shape == (2, 3)
    # Mirrored by φ ↔ −2π/3 − φ with opposite signs of det J_A (docs/model.md §3).
    phis = sorted(modes[:, 2])
    np.testing.assert_allclose(phis, sorted([0.35, -2 * math.pi / 3 - 0.35]), atol=1e-9)
    dets = robot.singularity_det(modes)
    assert dets[0] * dets[1] < 0
    for m in modes:
        np.testing.assert_allclose(ik_numpy(robot, m), q, atol=1e-10)
    assert robot.assembly_modes([5.0, 5.0, 5.0]).shape == (0, 3)
