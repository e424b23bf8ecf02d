//! MuJoCo export of every member of the planar 3-DOF parallel family
//! ([`Mechanism::to_mjcf`]) and rpr3's state as MuJoCo's ([`Mechanism::mujoco_state`]).
//!
//! The model has the 3-RPR's structure ([`crate::mjcf`]): an open tree — three legs hanging
//! from the base and a free planar platform — closed by three point constraints. Leg `i`
//! (`i = 0, 1, 2`) starts with the site `base_anchor_i` at its base joint `B_i` and ends with
//! the site `tip_i` on its last body; by kind:
//!
//! - **RPR**: exactly the 3-RPR's leg — body `cylinder_i` at `B_i` with hinge `base_i`, inside
//!   it body `piston_i` with slide `slide_i` along the leg (its range the leg's range) and
//!   `tip_i` at the piston body's origin;
//! - **RRR**: body `proximal_i` at `B_i` with hinge `base_i` (axis z; actuated; limited only
//!   when the leg's range is not the whole circle), inside it body `distal_i` at the elbow
//!   (`a_i` along the proximal link) with hinge `elbow_i`, and `tip_i` at the distal link's
//!   far end (`b_i` along it);
//! - **PRR**: body `slider_i` at `B_i` with slide `rail_i` along the rail direction `d_i`
//!   (actuated; its range the rail range), inside it body `distal_i` at the slider with hinge
//!   `slider_joint_i`, and `tip_i` at `b_i` along the distal link.
//!
//! Then, as for the 3-RPR: body `platform` with slides `platform_x`, `platform_y` and hinge
//! `platform_phi` (its coordinates the pose `(x, y, φ)`), sites `anchor_i` at the platform
//! joints `P_i`; the equality constraints `loop_i` (`connect` of `tip_i` to `anchor_i`); the
//! actuators `act_i`, motors (gear 1, unlimited) on the leg's actuated joint (`slide_i`,
//! `base_i` or `rail_i`), so `ctrl` is the actuated forces or torques; a `home` keyframe at
//! the member's home pose when its inverse kinematics is defined there.
//!
//! **Dynamics.** The bodies carry the member's mass properties
//! ([`Mechanism::inertia`], docs/model.md §12): each link's mass at its centre of mass with
//! its inertia about z (an RPR leg's cylinder and piston, an RRR leg's proximal and distal
//! links, a PRR leg's distal link), a PRR slider's mass (a small sphere's inertia: it does not
//! turn), the platform's mass and inertia at its frame's origin; gravity in the base plane;
//! viscous friction as joint damping (the actuated joint, the leg's other passive joint) and
//! the platform revolutes' as fixed tendons `platform_joint_i` coupling the joints that make
//! the link's absolute angle with `platform_phi` (emitted only when that damping is not
//! zero). MuJoCo needs positive masses and inertias: a massless body gets `10⁻¹²` of the
//! total mass, a bar's axial inertia (never excited in the plane) is `10⁻⁶` of its
//! transverse one. So MuJoCo's accelerations are the member's within its soft loop
//! constraints' error (`tests/python/test_family_mjcf.py`).
//!
//! **State mapping** (`qpos` and `qvel` have the same layout, nq = nv = 9): leg `i`'s two
//! joints in tree order at `[2i, 2i + 1]`, then the pose at `[6, 7, 8]`:
//!
//! | leg kind | `qpos[2i]` | `qpos[2i + 1]` |
//! |---|---|---|
//! | RPR | `α_i`, the leg's angle from the base x axis | `q_i`, the leg length (actuated) |
//! | RRR | `θ_i`, the proximal link's angle from the base x axis (actuated) | `ψ_i`, the distal link's angle relative to the proximal link, in `(−π, π]` |
//! | PRR | `s_i`, the slider's position along `d_i` (actuated) | `γ_i`, the distal link's angle from the base x axis |
//!
//! and `qvel` their rates. [`Mechanism::mujoco_state`] takes them from the inverse kinematics
//! in the legs' working modes ([`Mechanism::points`]): the actuated coordinate and rate
//! `q̇ = J ẋ` ([`Mechanism::actuated_rates`]); the passive angles from each leg's link vector
//! `e_i = C_i − D_i` ([`LegPoint::link`]), whose angle is `α_i` (RPR), `θ_i + ψ_i` (RRR) or
//! `γ_i` (PRR), and their rates from `ė_i = Ċ_i − Ḋ_i = ṗ + φ̇ perp(r_i) − D_i' q̇_i` (the
//! point's [`LegPoint::platform_joint`] and [`LegPoint::distal_rate`]) as
//! `(e_i × ė_i)/|e_i|²`. An RRR angle `θ_i` is the inverse kinematics' `(−π, π]` value, or,
//! when the leg's range is limited, that value shifted by whole turns into
//! `[min, min + 2π)`, so that MuJoCo reads it within the hinge's range. So the loops close
//! exactly at the mapped state. From MuJoCo back to rpr3: the pose is `qpos[6..9]`, the
//! velocity `qvel[6..9]`, the actuated coordinates `qpos[2i + 1]` (RPR) or `qpos[2i]` (RRR,
//! PRR).
//!
//! The names differ from the 3-RPR's export ([`Robot::to_mjcf`](crate::Robot::to_mjcf)) in
//! one place: its motors are `force_i`, the family's `act_i` (an actuated torque for an RRR
//! leg).

use crate::error::KinematicsError;
use crate::family::Mechanism;
use crate::leg::{Leg, LegInertia, LegKind, LegPoint, LinkInertia};
use crate::math::{Pose, Vec2, Vec3, atan2, cross, perp, wrap_angle};
use crate::mjcf::{
    MjcfError, MjcfSettings, RprBars, bar_inertial, capsule, check_settings, close_model, f,
    open_model, platform_body, platform_joint_tendons, rpr_leg, site,
};
use std::f64::consts::TAU;
use std::fmt::Write;

/// A link's mass and inertia as MuJoCo takes them: at least `floor` (a massless link's
/// share, see the [module](self)) and a positive inertia.
fn floored(link: &LinkInertia, floor: f64, length: f64) -> LinkInertia {
    let mass = link.mass.max(floor);
    LinkInertia {
        mass,
        com: link.com,
        inertia: link
            .inertia
            .max(mass * length * length / 12.0 * 1e-12)
            .max(f64::MIN_POSITIVE),
    }
}

/// Whether an RRR leg's range is the whole circle (its base hinge then unlimited).
fn full_circle(leg: &Leg) -> bool {
    leg.range.max - leg.range.min >= TAU - 1e-12
}

/// The names of leg `i`'s two coordinates in `qpos` order, for the model's comment.
fn coordinate_names(kind: &LegKind, i: usize) -> String {
    match kind {
        LegKind::Rpr => format!("alpha_{i}, q_{i}"),
        LegKind::Rrr { .. } => format!("theta_{i}, psi_{i}"),
        LegKind::Prr { .. } => format!("s_{i}, gamma_{i}"),
    }
}

/// A link along its body's x axis from the origin: its inertial and a drawn capsule of
/// `length`.
fn bar(w: &mut String, indent: &str, length: f64, link: &LinkInertia, radius: f64, rgba: &str) {
    bar_inertial(w, indent, link.com, link.mass, link.inertia);
    let fromto = format!("0 0 0 {} 0 0", f(length));
    capsule(w, indent, &fromto, radius / 2.0, rgba);
}

/// The distal link's body `distal_i` (at `pos` in its parent), its hinge `joint` (viscous
/// `damping`), the link `link` of length `b` and the site `tip_i` at its far end.
#[allow(clippy::too_many_arguments)]
fn distal_body(
    w: &mut String,
    i: usize,
    pos: f64,
    joint: &str,
    damping: f64,
    b: f64,
    link: &LinkInertia,
    radius: f64,
) {
    let _ = writeln!(w, "      <body name=\"distal_{i}\" pos=\"{} 0 0\">", f(pos));
    let _ = writeln!(
        w,
        "        <joint name=\"{joint}\" type=\"hinge\" axis=\"0 0 1\" damping=\"{}\"/>",
        f(damping)
    );
    bar(w, "        ", b, link, radius, "0.8 0.4 0.2 1");
    let _ = writeln!(
        w,
        "        <site name=\"tip_{i}\" pos=\"{} 0 0\" size=\"{}\"/>",
        f(b),
        f(radius)
    );
    let _ = writeln!(w, "      </body>");
}

/// An RRR leg `i` (see the [module](self)).
fn rrr_leg(w: &mut String, i: usize, leg: &Leg, a: f64, b: f64, l: &LegInertia, radius: f64) {
    site(w, "    ", &format!("base_anchor_{i}"), leg.base, radius);
    let _ = writeln!(
        w,
        "    <body name=\"proximal_{i}\" pos=\"{} {} 0\">",
        f(leg.base.x),
        f(leg.base.y)
    );
    let range = if full_circle(leg) {
        String::new()
    } else {
        format!(
            " limited=\"true\" range=\"{} {}\"",
            f(leg.range.min),
            f(leg.range.max)
        )
    };
    let _ = writeln!(
        w,
        "      <joint name=\"base_{i}\" type=\"hinge\" axis=\"0 0 1\"{range} damping=\"{}\"/>",
        f(l.actuator_damping)
    );
    bar(w, "      ", a, &l.proximal, 2.0 * radius, "0.5 0.5 0.6 1");
    let elbow = format!("elbow_{i}");
    distal_body(w, i, a, &elbow, l.passive_damping, b, &l.distal, radius);
    let _ = writeln!(w, "    </body>");
}

/// A PRR leg `i` (see the [module](self)): the rail drawn in the base over its range when
/// that is within `10 L`.
#[allow(clippy::too_many_arguments)]
fn prr_leg(
    w: &mut String,
    i: usize,
    leg: &Leg,
    d: Vec2,
    b: f64,
    l: &LegInertia,
    radius: f64,
    scale: f64,
) {
    site(w, "    ", &format!("base_anchor_{i}"), leg.base, radius);
    let (lo, hi) = (leg.range.min, leg.range.max);
    if lo.abs().max(hi.abs()) <= 10.0 * scale {
        let (p, q) = (leg.base + lo * d, leg.base + hi * d);
        let fromto = format!("{} {} 0 {} {} 0", f(p.x), f(p.y), f(q.x), f(q.y));
        capsule(w, "    ", &fromto, radius / 4.0, "0.4 0.4 0.4 1");
    }
    let _ = writeln!(
        w,
        "    <body name=\"slider_{i}\" pos=\"{} {} 0\">",
        f(leg.base.x),
        f(leg.base.y)
    );
    let _ = writeln!(
        w,
        "      <joint name=\"rail_{i}\" type=\"slide\" axis=\"{} {} 0\" limited=\"true\" range=\"{} {}\" damping=\"{}\"/>",
        f(d.x),
        f(d.y),
        f(lo),
        f(hi),
        f(l.actuator_damping)
    );
    let inertia = 0.4 * l.proximal.mass * radius * radius;
    let _ = writeln!(
        w,
        "      <inertial pos=\"0 0 0\" mass=\"{}\" diaginertia=\"{} {} {}\"/>",
        f(l.proximal.mass),
        f(inertia),
        f(inertia),
        f(inertia)
    );
    let fromto = format!(
        "{} {} 0 {} {} 0",
        f(-radius * d.x),
        f(-radius * d.y),
        f(radius * d.x),
        f(radius * d.y)
    );
    capsule(w, "      ", &fromto, radius, "0.5 0.5 0.6 1");
    let joint = format!("slider_joint_{i}");
    distal_body(w, i, 0.0, &joint, l.passive_damping, b, &l.distal, radius);
    let _ = writeln!(w, "    </body>");
}

/// The angle of a link `e` and its rate for the link's rate `ed`.
fn angle_and_rate(e: &Vec2, ed: &Vec2) -> (f64, f64) {
    (atan2(e.y, e.x), cross(e, ed) / e.norm_squared())
}

impl Mechanism {
    /// The MJCF model of this member (layout, dynamics and state mapping in
    /// [`crate::mjcf_family`]), for `mujoco.MjModel.from_xml_string`. Errors: invalid
    /// settings (the 3-RPR export's rules, [`Robot::to_mjcf`](crate::Robot::to_mjcf)).
    ///
    /// ```
    /// use rpr3_core::{family::Mechanism, mjcf::MjcfSettings};
    /// let xml = Mechanism::reference_rrr().to_mjcf(&MjcfSettings::default()).unwrap();
    /// assert_eq!(xml.matches("<connect ").count(), 3);
    /// assert_eq!(xml.matches("type=\"hinge\"").count(), 7); // base, elbow ×3, φ
    /// assert!(xml.contains("<motor name=\"act_0\" joint=\"base_0\""));
    /// ```
    pub fn to_mjcf(&self, settings: &MjcfSettings) -> Result<String, MjcfError> {
        check_settings(settings)?;
        let scale = self.length_scale();
        let radius = 0.01 * scale;
        let legs = self.legs();
        let layout: Vec<String> = (0..3).map(|i| coordinate_names(&legs[i].kind, i)).collect();
        let comment = format!(
            "A planar {} exported by rpr3 {}. qpos = qvel layout: [{}, x, y, phi]; ctrl = actuated forces or torques.",
            self.architecture(),
            env!("CARGO_PKG_VERSION"),
            layout.join(", ")
        );
        let inertia = self.inertia();
        let total = inertia.platform.mass
            + inertia
                .legs
                .iter()
                .map(|l| l.proximal.mass + l.distal.mass)
                .sum::<f64>();
        let floor = 1e-12 * total;
        let mut x = String::new();
        let w = &mut x;
        open_model(w, &comment, inertia.gravity, settings);
        for (i, leg) in legs.iter().enumerate() {
            let li = &inertia.legs[i];
            let b = match leg.kind {
                LegKind::Rpr => scale / 2.0,
                LegKind::Rrr { distal_length, .. } | LegKind::Prr { distal_length, .. } => {
                    distal_length
                }
            };
            let (a, slider) = match leg.kind {
                LegKind::Rrr {
                    proximal_length, ..
                } => (proximal_length, false),
                LegKind::Prr { .. } => (b, true),
                LegKind::Rpr => (scale / 2.0, false),
            };
            let l = LegInertia {
                proximal: if slider {
                    LinkInertia {
                        mass: li.proximal.mass.max(floor),
                        ..li.proximal
                    }
                } else {
                    floored(&li.proximal, floor, a)
                },
                distal: floored(&li.distal, floor, b),
                ..*li
            };
            match leg.kind {
                LegKind::Rpr => {
                    let drawn = |c: f64| if c > 0.0 { 2.0 * c } else { scale / 2.0 };
                    let bars = RprBars {
                        cylinder_length: drawn(l.proximal.com),
                        cylinder_centre: l.proximal.com,
                        piston_centre: l.distal.com,
                        cylinder_mass: l.proximal.mass,
                        cylinder_inertia: l.proximal.inertia,
                        piston_length: drawn(l.distal.com),
                        piston_mass: l.distal.mass,
                        piston_inertia: l.distal.inertia,
                        range: (leg.range.min, leg.range.max),
                        base_damping: l.passive_damping,
                        slide_damping: l.actuator_damping,
                    };
                    rpr_leg(w, i, leg.base, &bars, radius);
                }
                LegKind::Rrr {
                    proximal_length: a,
                    distal_length: b,
                } => rrr_leg(w, i, leg, a, b, &l, radius),
                LegKind::Prr {
                    rail_direction: d,
                    distal_length: b,
                } => prr_leg(w, i, leg, d, b, &l, radius, scale),
            }
        }
        let platform: [Vec2; 3] = std::array::from_fn(|i| legs[i].platform);
        platform_body(
            w,
            &platform,
            inertia.platform.mass,
            inertia.platform.inertia,
            radius,
        );
        platform_joint_tendons(
            w,
            std::array::from_fn(|i| {
                let joints = match legs[i].kind {
                    LegKind::Rpr => vec![format!("base_{i}")],
                    LegKind::Rrr { .. } => vec![format!("base_{i}"), format!("elbow_{i}")],
                    LegKind::Prr { .. } => vec![format!("slider_joint_{i}")],
                };
                (inertia.legs[i].platform_damping, joints)
            }),
        );
        let actuators = std::array::from_fn(|i| {
            let joint = match legs[i].kind {
                LegKind::Rpr => format!("slide_{i}"),
                LegKind::Rrr { .. } => format!("base_{i}"),
                LegKind::Prr { .. } => format!("rail_{i}"),
            };
            (format!("act_{i}"), joint)
        });
        let home = self.mujoco_state(&self.home_pose(), &Vec3::zeros()).ok();
        close_model(w, settings, &actuators, home.as_ref().map(|(q, _)| &q[..]));
        Ok(x)
    }

    /// MuJoCo's `(qpos, qvel)` of the model of [`Self::to_mjcf`] for the platform state
    /// `(pose, velocity)` (velocity in the base frame), nine numbers each: per leg its two
    /// joints (the [module](crate::mjcf_family)'s table), then `(x, y, φ)`; from the inverse
    /// kinematics in the legs' working modes, so the loops close exactly.
    ///
    /// Errors: as [`Self::actuated_rates`] (a bad pose or velocity, a leg that cannot reach
    /// its joint, a leg at its type-1 singularity).
    ///
    /// ```
    /// use rpr3_core::{family::Mechanism, Vec3};
    /// let m = Mechanism::reference_prr();
    /// let (qpos, qvel) = m.mujoco_state(&m.home_pose(), &Vec3::new(1.0, 0.0, 0.0)).unwrap();
    /// let q = m.inverse_kinematics(&m.home_pose()).unwrap();
    /// assert_eq!((qpos[0], qpos[2], qpos[4]), (q[0], q[1], q[2]));
    /// assert_eq!((qpos.len(), qvel[6]), (9, 1.0));
    /// ```
    pub fn mujoco_state(
        &self,
        pose: &Pose,
        velocity: &Vec3,
    ) -> Result<(Vec<f64>, Vec<f64>), KinematicsError> {
        let rates = self.actuated_rates(pose, velocity)?;
        let points = self.points(pose)?;
        let mut qpos = vec![0.0; 9];
        let mut qvel = vec![0.0; 9];
        let v = Vec2::new(velocity[0], velocity[1]);
        for (i, (leg, p)) in self.legs().iter().zip(&points).enumerate() {
            let qd = rates[i];
            let (link, link_rate) = link_and_rate(p, pose, &v, velocity[2], qd);
            let (gamma, gamma_dot) = angle_and_rate(&link, &link_rate);
            let (pos, vel) = match leg.kind {
                LegKind::Rpr => ([gamma, p.actuated], [gamma_dot, qd]),
                LegKind::Rrr { .. } => {
                    let theta = if full_circle(leg) {
                        p.actuated
                    } else {
                        leg.range.min + (p.actuated - leg.range.min).rem_euclid(TAU)
                    };
                    let psi = wrap_angle(gamma - p.actuated);
                    ([theta, psi], [qd, gamma_dot - qd])
                }
                LegKind::Prr { .. } => ([p.actuated, gamma], [qd, gamma_dot]),
            };
            qpos[2 * i..2 * i + 2].copy_from_slice(&pos);
            qvel[2 * i..2 * i + 2].copy_from_slice(&vel);
        }
        for k in 0..3 {
            qpos[6 + k] = pose[k];
            qvel[6 + k] = velocity[k];
        }
        Ok((qpos, qvel))
    }
}

/// A leg's link `e_i` and its rate `ė_i = Ċ_i − Ḋ_i = ṗ + φ̇ perp(r_i) − D_i' q̇_i` from its
/// point at `pose` (`r_i = C_i − p`), the platform's linear velocity `v` and angular rate
/// `phid`, and the actuated rate `qd`.
fn link_and_rate(p: &LegPoint, pose: &Pose, v: &Vec2, phid: f64, qd: f64) -> (Vec2, Vec2) {
    let r = p.platform_joint - Vec2::new(pose[0], pose[1]);
    (p.link, v + phid * perp(&r) - qd * p.distal_rate)
}
