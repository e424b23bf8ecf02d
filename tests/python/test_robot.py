"""Construction, validation and the robot's data."""

import math

import numpy as np
import pytest
import rpr3


def test_reference_design(robot):
    L, l = 100.0, 10.0
    s3 = math.sqrt(3)
    np.testing.assert_allclose(robot.base, [[0, 0], [L, 0], [L / 2, L * s3 / 2]], atol=1e-12)
    np.testing.assert_allclose(
        robot.platform, [[0, -l / s3], [l / 2, l / (2 * s3)], [-l / 2, l / (2 * s3)]], atol=1e-12
    )
    np.testing.assert_allclose(robot.home_pose, [50, 50 / s3, 0], atol=1e-12)
    np.testing.assert_allclose(robot.stroke, [[30, 90]] * 3)
    p = robot.parameters
    np.testing.assert_array_equal(p["cylinder_length"], [60] * 3)
    np.testing.assert_array_equal(p["piston_mass"], [1] * 3)
    assert (p["platform_mass"], p["platform_inertia"]) == (3.0, 25.0)
    assert robot.length_scale == 100.0
    assert robot.mobility == 3 == rpr3.planar_mobility(7, 9)
    assert rpr3.planar_mobility(3, 4) == 1  # four-bar linkage


def test_default_constructor_is_the_reference(robot):
    r = rpr3.Robot()
    np.testing.assert_array_equal(r.base, robot.base)
    np.testing.assert_array_equal(r.platform, robot.platform)
    assert "Robot(base=" in repr(r)


def test_general_geometry_and_home_pose():
    base = [[0, 0], [80, 10], [30, 70]]
    platform = [[1, -4], [6, 3], [-5, 2]]
    r = rpr3.Robot(
        base,
        platform,
        cylinder_length=[50, 55, 60],
        piston_mass=2.0,
        stroke=[[20, 80], [25, 85], [30, 90]],
    )
    c = np.mean(base, axis=0) - np.mean(platform, axis=0)
    np.testing.assert_allclose(r.home_pose, [c[0], c[1], 0], atol=1e-12)
    np.testing.assert_array_equal(r.parameters["cylinder_length"], [50, 55, 60])
    np.testing.assert_array_equal(r.stroke[1], [25, 85])


def test_collinear_anchors_are_accepted():
    r = rpr3.Robot(base=[[0, 0], [50, 0], [100, 0]], platform=[[-5, 0], [0, 0], [5, 0]])
    assert r.mobility == 3


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(base=[[0, 0], [1, 0]]), r"base must have shape \(3, 2\)"),
        (dict(base=[[0, 0], [100, 0], [50, np.nan]]), r"base\[2, 1\] must be finite"),
        (dict(platform=[[0, 0], [0, 0], [1, 1]]), r"platform: anchors 1 and 2 coincide"),
        (dict(base=[[0, 0], [100, 0], [0, 0]]), r"base: anchors 1 and 3 coincide"),
        (dict(cylinder_length=-1.0), r"cylinder_length\[0\] must be positive"),
        (dict(piston_length=[30, 0, 30]), r"piston_length\[1\] must be positive"),
        (dict(piston_mass=[1, 1, np.inf]), r"piston_mass\[2\] must be finite"),
        (dict(cylinder_mass=-0.5), r"cylinder_mass\[0\] must be >= 0"),
        (dict(platform_mass=0.0), r"platform_mass must be positive"),
        (dict(platform_inertia=-2.0), r"platform_inertia must be positive"),
        (dict(platform_mass=[1, 2]), r"platform_mass must be a number"),
        (dict(cylinder_length=[1, 2]), r"cylinder_length must be a number or have shape \(3,\)"),
        (dict(stroke=(90, 30)), r"stroke\[0\]: need 0 <= min < max"),
        (dict(stroke=(-1, 30)), r"stroke\[0\]: need 0 <= min < max"),
        (dict(stroke=[1, 2, 3]), r"stroke must have shape \(2,\) or \(3, 2\)"),
    ],
)
def test_invalid_descriptions_raise_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        rpr3.Robot(**kwargs)


def test_zero_cylinder_mass_is_allowed():
    rpr3.Robot(cylinder_mass=0.0)


def test_robot_is_immutable(robot):
    b = robot.base
    b[0, 0] = 123.0
    assert robot.base[0, 0] == 0.0
    with pytest.raises(AttributeError):
        robot.home_pose = np.zeros(3)


def test_error_hierarchy():
    for cls in (rpr3.ConvergenceError, rpr3.SingularityError, rpr3.NoSolutionError):
        assert issubclass(cls, rpr3.Error)
        assert not issubclass(cls, ValueError)
    assert issubclass(rpr3.Error, Exception)
