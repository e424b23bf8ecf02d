"""The report's loop-closure matrices and the singularity tools."""

import math

import numpy as np
import pytest
import rpr3


def test_loop_closure_shapes_and_structure(robot, poses):
    x = poses[0]
    lc = robot.loop_closure(x)
    assert lc["J"].shape == (9, 6) and lc["B"].shape == (9, 3) and lc["G"].shape == (3, 9)
    assert lc["H"].shape == (6, 9) and lc["A"].shape == (6, 9)
    np.testing.assert_array_equal(lc["G"], lc["B"].T)
    H = lc["H"]
    J, B = lc["J"], lc["B"]
    Jas, Jnas = J[:, 1::2], J[:, 0::2]
    np.testing.assert_allclose(lc["A"], np.hstack([H @ Jas, H @ Jnas, -H @ B]), atol=0)
    np.testing.assert_array_equal(robot.constraint_matrix(x), lc["A"])


def test_constraint_is_the_velocity_loop_closure(robot, poses):
    """A·[q̇; θ̇; ẋ] = 0 for the rates of an actual motion (finite differences of the IK)."""
    x, v = poses[2], np.array([1.0, -0.5, 0.2])
    h = 1e-6
    qd = (robot.inverse_kinematics(x + h * v) - robot.inverse_kinematics(x - h * v)) / (2 * h)
    ad = (robot.joint_angles(x + h * v)["alpha"] - robot.joint_angles(x - h * v)["alpha"]) / (2 * h)
    rates = np.concatenate([qd, ad, v])
    assert np.abs(robot.constraint_matrix(x) @ rates).max() < 1e-7


def test_null_space_basis_and_closed_chain_jacobian(robot, poses):
    for x in poses[:20]:
        N = robot.null_space_basis(x)
        np.testing.assert_allclose(N[:3], np.eye(3), atol=0)
        assert np.abs(robot.constraint_matrix(x) @ N).max() < 1e-12
        NE = robot.closed_chain_jacobian(x)
        np.testing.assert_allclose(NE, np.linalg.inv(robot.jacobian(x)), atol=1e-12)
        np.testing.assert_array_equal(NE, N[6:])


def test_passive_rates(robot, poses):
    x, v = poses[4], np.array([0.5, 1.5, -0.1])
    th, ga = robot.passive_rates(x, v)
    N = robot.null_space_basis(x)
    np.testing.assert_allclose(th, N[3:6] @ robot.leg_rates(x, v), atol=1e-12)
    np.testing.assert_allclose(ga, th - v[2], atol=1e-15)


def test_null_space_facts(robot, poses):
    assert robot.null_space_facts(poses[0]) == {"actuated": 0, "passive": 0, "platform": 0}
    zero_leg = [0.0, 10 / math.sqrt(3), 0.0]
    assert robot.null_space_facts(zero_leg) == {"actuated": 0, "passive": 1, "platform": 0}


def test_singular_orientations(robot):
    rng = np.random.default_rng(1)
    for phi in (-math.pi / 3, 2 * math.pi / 3):
        x = np.column_stack([rng.uniform(30, 70, 50), rng.uniform(15, 45, 50), np.full(50, phi)])
        assert np.abs(robot.singularity_det(x)).max() < 1e-12
        assert robot.singularity_curve(phi) == {"kind": "everywhere"}
        pts, seg = robot.singularity_locus(phi)
        assert pts.shape == (0, 2) and seg.shape == (0, 2)
        with pytest.raises(rpr3.SingularityError):
            robot.closed_chain_jacobian(x[0])


def model_locus(phi, x, L=100.0, l=10.0):
    """docs/model.md §5's closed form for the reference design: (y1, y2) or None."""
    s3 = math.sqrt(3)
    d = (
        3 * L * L
        + 12 * math.sin(phi) * l * s3 * L
        + 36 * x * L
        + 12 * l * l
        - 12 * math.cos(phi) * l * L
        - 36 * x * x
    )
    if d < 0:
        return None
    return L * s3 / 6 - math.sqrt(d) / 6, L * s3 / 6 + math.sqrt(d) / 6


@pytest.mark.parametrize("phi", [0.0, -math.pi / 6])
def test_report_figures_loci(robot, phi):
    c = robot.singularity_curve(phi)
    assert c["kind"] == "circle"
    for x in np.linspace(0, 100, 21):
        ys = model_locus(phi, x)
        if ys is None:
            continue
        for y in ys:
            if robot.inverse_kinematics([x, y, phi]).min() < 1e-6:
                continue  # the circle passes through a base anchor, where a leg has zero length
            assert abs(math.hypot(x - c["center"][0], y - c["center"][1]) - c["radius"]) < 1e-9
            assert abs(robot.singularity_det([x, y, phi])) < 1e-12
    pts, seg = robot.singularity_locus(phi, resolution=150)
    assert len(pts) > 100 and seg.dtype == np.int64 and seg.max() < len(pts)
    for px, py in pts:
        ys = model_locus(phi, px)
        assert ys is not None and min(abs(py - ys[0]), abs(py - ys[1])) < 1e-8


def test_conditioning(robot, poses):
    c = robot.conditioning(poses)
    assert c.shape == (len(poses),) and np.all((c > 0) & (c <= 1))
    x = poses[0]
    J = robot.jacobian(x) @ np.diag([1, 1, 1 / robot.platform_radius])
    s = np.linalg.svd(J, compute_uv=False)
    assert abs(robot.conditioning(x) - s[-1] / s[0]) < 1e-12
    assert robot.conditioning([50, 30, -math.pi / 3]) < 1e-12


def test_general_geometry_conic(robot):
    r = rpr3.Robot(base=[[0, 0], [80, 10], [30, 70]], platform=[[1, -4], [6, 3], [-5, 2]])
    c = r.singularity_curve(0.3)
    assert c["kind"] in ("conic", "empty")
    a, b, cc, d, e, f = c["coefficients"]
    x0, y0 = c["origin"]
    pts, _ = r.singularity_locus(0.3, x_range=(-50, 150), y_range=(-50, 150), resolution=(120, 100))
    assert len(pts) > 10
    for px, py in pts:
        X, Y = px - x0, py - y0
        F = a * X * X + b * X * Y + cc * Y * Y + d * X + e * Y + f
        assert abs(F) < 1e-6 * (abs(f) + 1)
        assert abs(r.singularity_det([px, py, 0.3])) < 1e-9


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(x_range=(10, 5)), r"invalid setting x_range"),
        (dict(y_range=(0, np.inf)), r"invalid setting y_range"),
        (dict(resolution=1), r"resolution must be integers >= 2"),
        (dict(resolution=(10, 2.5)), r"resolution must be integers"),
        (dict(resolution=(2, 3, 4)), r"resolution must be an int or \(nx, ny\)"),
    ],
)
def test_locus_bad_arguments(robot, kwargs, match):
    with pytest.raises(ValueError, match=match):
        robot.singularity_locus(0.0, **kwargs)


def test_bad_phi(robot):
    with pytest.raises(ValueError, match=r"phi\[0\] must be finite"):
        robot.singularity_curve(float("nan"))
