"""Pinocchio's constrained dynamics of a 3-RRR against rpr3's (``Mechanism.forward_dynamics``).

The peer is built here from the mechanism's data only: a Pinocchio tree — per leg a revolute
at the base joint B_i (the actuated angle θ_i) carrying the proximal link, a revolute at the
elbow (the relative angle ψ_i) carrying the distal link; the platform on a PX → PY → RZ chain —
closed by three CONTACT_3D constraints between each distal link's far end and its platform
joint, solved by ``pin.constraintDynamics`` (proximal, exact to round-off). rpr3's kinematics
gives the tree's state (``Mechanism.mujoco_state``: its layout is this tree's), never its
dynamics. Gravity in the plane; no friction (checked against the KKT form and MuJoCo
elsewhere). On the reference 3-RRR and the Kotlarski 3-RRR with random link masses, centres
and inertias, the platform accelerations agree to 1e-10 relative, and a deliberately wrong
model (one link's centre of mass moved) is caught.
"""

from __future__ import annotations

import pathlib

import numpy as np
import pytest
import rpr3
from conftest import require

ROBOTS = pathlib.Path(__file__).resolve().parents[2] / "examples" / "robots"


@pytest.fixture(scope="module")
def pin():
    return require("pinocchio")


def link_inertia(pin, link: dict):
    """A link along the body's x axis: its mass at (com, 0, 0), its inertia about z."""
    i = link["inertia"]
    return pin.Inertia(link["mass"], np.array([link["com"], 0.0, 0.0]), np.diag([i, i, i]))


class PinocchioRRR:
    """The 3-RRR as a closed Pinocchio tree (velocity layout: θ_i at 2i, ψ_i at 2i + 1, the
    platform's (ẋ, ẏ, φ̇) at 6, 7, 8: the layout of ``Mechanism.mujoco_state``)."""

    def __init__(self, pin, m: rpr3.Mechanism):
        self.pin = pin
        inertia = m.inertia
        model = pin.Model()
        ends = []
        for i, leg in enumerate(m.legs):
            assert leg["kind"] == "RRR"
            a, b = leg["proximal_length"], leg["distal_length"]
            li = inertia["legs"][i]
            bx, by = leg["base"]
            j1 = model.addJoint(
                0, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([bx, by, 0.0])), f"base_{i}"
            )
            model.appendBodyToJoint(j1, link_inertia(pin, li["proximal"]), pin.SE3.Identity())
            j2 = model.addJoint(
                j1, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([a, 0.0, 0.0])), f"elbow_{i}"
            )
            model.appendBodyToJoint(j2, link_inertia(pin, li["distal"]), pin.SE3.Identity())
            ends.append((j2, pin.SE3(np.eye(3), np.array([b, 0.0, 0.0]))))
        jx = model.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "platform_x")
        jy = model.addJoint(jx, pin.JointModelPY(), pin.SE3.Identity(), "platform_y")
        jz = model.addJoint(jy, pin.JointModelRZ(), pin.SE3.Identity(), "platform_phi")
        p = inertia["platform"]
        model.appendBodyToJoint(
            jz,
            pin.Inertia(p["mass"], np.zeros(3), np.diag([p["inertia"]] * 3)),
            pin.SE3.Identity(),
        )
        gx, gy = inertia["gravity"]
        model.gravity = pin.Motion(np.array([gx, gy, 0.0]), np.zeros(3))
        self.model, self.data = model, model.createData()
        self.constraints = pin.StdVec_RigidConstraintModel()
        for i, (joint, placement) in enumerate(ends):
            px, py = m.legs[i]["platform"]
            self.constraints.append(
                pin.RigidConstraintModel(
                    pin.ContactType.CONTACT_3D,
                    model,
                    joint,
                    placement,
                    jz,
                    pin.SE3(np.eye(3), np.array([px, py, 0.0])),
                    pin.ReferenceFrame.LOCAL,
                )
            )
        self.datas = pin.StdVec_RigidConstraintData()
        for c in self.constraints:
            self.datas.append(c.createData())
        self.prox = pin.ProximalSettings(1e-14, 1e-9, 20)
        pin.initConstraintDynamics(model, self.data, self.constraints, self.datas)

    def forward_dynamics(self, m: rpr3.Mechanism, x, xd, tau) -> np.ndarray:
        q, v = (np.asarray(a) for a in m.mujoco_state(x, xd))
        t = np.zeros(9)
        t[0:6:2] = tau
        a = self.pin.constraintDynamics(
            self.model, self.data, q, v, t, self.constraints, self.datas, self.prox
        )
        return np.array(a[6:9])


def random_inertia(m: rpr3.Mechanism, rng) -> rpr3.Mechanism:
    s = m.length_scale

    def link():
        return {
            "mass": rng.uniform(0.2, 2.0),
            "com": s * rng.uniform(0.05, 0.4),
            "inertia": s**2 * rng.uniform(0.001, 0.05),
        }

    return m.with_inertia(
        {
            "platform": {"mass": rng.uniform(1, 5), "inertia": s**2 * rng.uniform(0.01, 0.1)},
            "gravity": (0.3 * s, -9.81 * s),
            "legs": [{"proximal": link(), "distal": link()} for _ in range(3)],
        }
    )


MEMBERS = {
    "reference 3-RRR": rpr3.Mechanism.reference_rrr,
    "3rrr-kotlarski": lambda: rpr3.Mechanism.from_file(ROBOTS / "3rrr-kotlarski.toml"),
}


@pytest.mark.parametrize("name", sorted(MEMBERS))
def test_a_3rrr_agrees_with_pinocchio(pin, name):
    rng = np.random.default_rng(17)
    m = random_inertia(MEMBERS[name](), rng)
    peer = PinocchioRRR(pin, m)
    s = m.length_scale
    wrong = m.with_inertia(
        {"legs": [{"distal": {"com": 1.05 * m.inertia["legs"][0]["distal"]["com"]}}, {}, {}]}
    )
    worst, caught = 0.0, 0.0
    n = 0
    while n < 30:
        x = m.home_pose + rng.uniform(-1, 1, 3) * [0.08 * s, 0.08 * s, 0.3]
        try:
            if np.abs(m.type1_measures(x)).min() < 0.2 or m.type2_measure(x) < 0.05:
                continue
        except rpr3.Error:
            continue
        xd = rng.uniform(-1, 1, 3) * [0.5 * s, 0.5 * s, 2.0]
        tau = rng.uniform(-1, 1, 3) * 5.0 * s**2
        a = m.forward_dynamics(x, xd, tau)
        ref = peer.forward_dynamics(m, x, xd, tau)
        w = np.array([1.0, 1.0, m.platform_radius])
        worst = max(worst, np.linalg.norm((a - ref) * w) / np.linalg.norm(ref * w))
        b = wrong.forward_dynamics(x, xd, tau)
        caught = max(caught, np.linalg.norm((b - ref) * w) / np.linalg.norm(ref * w))
        n += 1
    assert worst <= 1e-10, (name, worst)
    assert caught > 1e4 * max(worst, 1e-15), (name, caught, worst)
