//! MuJoCo export: the robot as an MJCF model ([`Robot::to_mjcf`]) and rpr3's state as
//! MuJoCo's ([`Robot::mujoco_state`]).
//!
//! The model is an open tree closed by three point constraints:
//!
//! - leg `i` (`i = 0, 1, 2`): body `cylinder_i` at `B_i` with hinge `base_i` (axis z; its
//!   angle is the absolute leg angle `α_i` from the base x axis), the cylinder a slender bar
//!   of mass `m1`, centre at `d1/2` along the leg, inertia `m1·d1²/12`; inside it body
//!   `piston_i` with slide `slide_i` along the leg, whose coordinate is the leg length `q_i`
//!   (the body's origin is the platform joint), the piston a slender bar of mass `m2`, centre
//!   at `−d2/2` from its origin, inertia `m2·d2²/12`; the slide's range is the stroke;
//! - body `platform` with slides `platform_x`, `platform_y` and hinge `platform_phi`: its
//!   coordinates are the pose `(x, y, φ)`, mass `m_E` at its origin, inertia `I_E` about z;
//!   sites `anchor_i` at `P_i`;
//! - equality constraints `loop_i`: `connect` between the piston tip `tip_i` and `anchor_i`;
//! - actuators `force_i`: motors on `slide_i` (gear 1, unlimited), so `ctrl = τ`;
//! - gravity in the base plane; viscous friction as joint damping (prismatic and base
//!   revolute joints) and, for the platform revolute joints, as the damping of a fixed tendon
//!   `platform_joint_i = α_i − φ` (emitted only when that damping is not zero).
//!
//! State mapping (`qpos` and `qvel` have the same layout, nq = nv = 9):
//! `[α_0, q_0, α_1, q_1, α_2, q_2, x, y, φ]` and their rates; `ctrl = (τ_1, τ_2, τ_3)`.
//! From MuJoCo back to rpr3: the pose is `qpos[6..9]`, the velocity `qvel[6..9]`, the
//! platform acceleration `qacc[6..9]` (base frame, as rpr3's).
//!
//! MuJoCo's equality constraints are soft: its accelerations differ from the exact ones by a
//! relative error of order `(1 − d)` (`d` the impedance, [`MjcfSettings::impedance`]).

use crate::error::KinematicsError;
use crate::math::{Pose, Vec2, Vec3};
use crate::robot::Robot;
use std::fmt::Write;

/// Settings of the MJCF export.
///
/// ```
/// let s = rpr3_core::mjcf::MjcfSettings::default();
/// assert_eq!((s.timestep, s.impedance, s.time_constant), (1e-4, 0.9999, 2e-4));
/// assert_eq!((s.iterations, s.tolerance), (100, 1e-10));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MjcfSettings {
    /// `option/timestep` (default `1e-4`).
    pub timestep: f64,
    /// The loop constraints' impedance `d` (`solimp = "d d 0.001 0.5 2"`, default `0.9999`,
    /// MuJoCo's largest): the constraints' softness, hence the accelerations' error, scales
    /// with `1 − d`.
    pub impedance: f64,
    /// The loop constraints' time constant (`solref = "tc 1"`, default `2e-4`): how fast a
    /// drift of the loops is pulled back; MuJoCo clamps it to at least twice the timestep.
    pub time_constant: f64,
    /// `option/iterations` of the constraint solver (default 100).
    pub iterations: u32,
    /// `option/tolerance` of the constraint solver (default `1e-10`).
    pub tolerance: f64,
}

impl Default for MjcfSettings {
    fn default() -> Self {
        Self {
            timestep: 1e-4,
            impedance: 0.9999,
            time_constant: 2e-4,
            iterations: 100,
            tolerance: 1e-10,
        }
    }
}

/// Invalid export settings.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid MJCF setting {setting}: {reason}")]
pub struct MjcfError {
    /// The setting.
    pub setting: &'static str,
    /// What is wrong.
    pub reason: String,
}

pub(crate) fn f(v: f64) -> String {
    format!("{v:?}")
}

/// `<site name pos="x y 0" size>`, indented by `indent`.
pub(crate) fn site(w: &mut String, indent: &str, name: &str, at: Vec2, size: f64) {
    let _ = writeln!(
        w,
        "{indent}<site name=\"{name}\" pos=\"{} {} 0\" size=\"{}\"/>",
        f(at.x),
        f(at.y),
        f(size)
    );
}

/// The `<inertial>` of a slender bar along x: centre at `centre` on the axis, mass `mass`,
/// transverse inertia `inertia` (the axial one 1e-6 of it).
pub(crate) fn bar_inertial(w: &mut String, indent: &str, centre: f64, mass: f64, inertia: f64) {
    let _ = writeln!(
        w,
        "{indent}<inertial pos=\"{} 0 0\" mass=\"{}\" diaginertia=\"{} {} {}\"/>",
        f(centre),
        f(mass),
        f(1e-6 * inertia),
        f(inertia),
        f(inertia)
    );
}

/// A drawn capsule (no contact, no mass) `fromto` (already formatted), of radius `size`.
pub(crate) fn capsule(w: &mut String, indent: &str, fromto: &str, size: f64, rgba: &str) {
    let _ = writeln!(
        w,
        "{indent}<geom type=\"capsule\" fromto=\"{fromto}\" size=\"{}\" contype=\"0\" conaffinity=\"0\" mass=\"0\" rgba=\"{rgba}\"/>",
        f(size)
    );
}

/// Check the export settings (the same rules for every member of the family).
pub(crate) fn check_settings(s: &MjcfSettings) -> Result<(), MjcfError> {
    let bad = |setting, reason: String| Err(MjcfError { setting, reason });
    if !(s.timestep.is_finite() && s.timestep > 0.0) {
        return bad(
            "timestep",
            format!("must be finite and > 0, got {}", s.timestep),
        );
    }
    if !(s.impedance > 0.0 && s.impedance < 1.0) {
        return bad(
            "impedance",
            format!("must be in (0, 1), got {}", s.impedance),
        );
    }
    if !(s.time_constant.is_finite() && s.time_constant > 0.0) {
        return bad(
            "time_constant",
            format!("must be finite and > 0, got {}", s.time_constant),
        );
    }
    if !(s.tolerance.is_finite() && s.tolerance >= 0.0) {
        return bad(
            "tolerance",
            format!("must be finite and >= 0, got {}", s.tolerance),
        );
    }
    if s.iterations == 0 || s.iterations > 1_000_000 {
        return bad(
            "iterations",
            format!("must be in 1..=1e6, got {}", s.iterations),
        );
    }
    Ok(())
}

/// The opening of a model: `<mujoco>`, the comment `comment`, the compiler, the options
/// (gravity `gravity` in the base plane) and `<worldbody>`.
pub(crate) fn open_model(w: &mut String, comment: &str, gravity: Vec2, s: &MjcfSettings) {
    let _ = writeln!(w, "<mujoco model=\"rpr3\">");
    let _ = writeln!(w, "  <!-- {comment} -->");
    let _ = writeln!(w, "  <compiler angle=\"radian\"/>");
    let _ = writeln!(
        w,
        "  <option gravity=\"{} {} 0\" timestep=\"{}\" iterations=\"{}\" tolerance=\"{}\" solver=\"Newton\"/>",
        f(gravity.x),
        f(gravity.y),
        f(s.timestep),
        s.iterations,
        f(s.tolerance)
    );
    let _ = writeln!(w, "  <worldbody>");
}

/// What an RPR leg's bodies carry: the bars' lengths, masses and transverse inertias, the
/// slide's range and the joints' damping.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RprBars {
    pub cylinder_length: f64,
    /// The cylinder's centre of mass from the base joint.
    pub cylinder_centre: f64,
    /// The piston's centre of mass from the platform joint (towards the base joint).
    pub piston_centre: f64,
    pub cylinder_mass: f64,
    pub cylinder_inertia: f64,
    pub piston_length: f64,
    pub piston_mass: f64,
    pub piston_inertia: f64,
    pub range: (f64, f64),
    pub base_damping: f64,
    pub slide_damping: f64,
}

/// RPR leg `i` (see the [module](self)): the site `base_anchor_i` at `base`, the body
/// `cylinder_i` with hinge `base_i`, inside it the body `piston_i` with slide `slide_i` and
/// the site `tip_i`.
pub(crate) fn rpr_leg(w: &mut String, i: usize, base: Vec2, l: &RprBars, radius: f64) {
    site(w, "    ", &format!("base_anchor_{i}"), base, radius);
    let _ = writeln!(
        w,
        "    <body name=\"cylinder_{i}\" pos=\"{} {} 0\">",
        f(base.x),
        f(base.y)
    );
    let _ = writeln!(
        w,
        "      <joint name=\"base_{i}\" type=\"hinge\" axis=\"0 0 1\" damping=\"{}\"/>",
        f(l.base_damping)
    );
    bar_inertial(
        w,
        "      ",
        l.cylinder_centre,
        l.cylinder_mass,
        l.cylinder_inertia,
    );
    let fromto = format!("0 0 0 {} 0 0", f(l.cylinder_length));
    capsule(w, "      ", &fromto, radius, "0.5 0.5 0.6 1");
    let _ = writeln!(w, "      <body name=\"piston_{i}\">");
    let _ = writeln!(
        w,
        "        <joint name=\"slide_{i}\" type=\"slide\" axis=\"1 0 0\" limited=\"true\" range=\"{} {}\" damping=\"{}\"/>",
        f(l.range.0),
        f(l.range.1),
        f(l.slide_damping)
    );
    bar_inertial(
        w,
        "        ",
        -l.piston_centre,
        l.piston_mass,
        l.piston_inertia,
    );
    let fromto = format!("{} 0 0 0 0 0", f(-l.piston_length));
    capsule(w, "        ", &fromto, radius / 2.0, "0.8 0.4 0.2 1");
    let _ = writeln!(
        w,
        "        <site name=\"tip_{i}\" pos=\"0 0 0\" size=\"{}\"/>",
        f(radius)
    );
    let _ = writeln!(w, "      </body>");
    let _ = writeln!(w, "    </body>");
}

/// The platform revolutes' viscous friction as fixed tendons `platform_joint_i` (emitted only
/// for a non-zero damping): leg `i`'s damping and the joints whose sum is its link's
/// absolute angle, so the tendon's length is that angle minus `platform_phi` (the joint's
/// relative angle, up to its sign).
pub(crate) fn platform_joint_tendons(w: &mut String, legs: [(f64, Vec<String>); 3]) {
    if legs.iter().all(|(c, _)| *c == 0.0) {
        return;
    }
    let _ = writeln!(w, "  <tendon>");
    for (i, (c, joints)) in legs.iter().enumerate() {
        if *c != 0.0 {
            let terms: String = joints
                .iter()
                .map(|j| format!("<joint joint=\"{j}\" coef=\"1\"/>"))
                .collect();
            let _ = writeln!(
                w,
                "    <fixed name=\"platform_joint_{i}\" damping=\"{}\">{terms}<joint joint=\"platform_phi\" coef=\"-1\"/></fixed>",
                f(*c)
            );
        }
    }
    let _ = writeln!(w, "  </tendon>");
}

/// The body `platform` (slides `platform_x`, `platform_y`, hinge `platform_phi`; mass
/// `mass` at its origin, inertia `inertia` about z; the sites `anchor_i` at the platform
/// joints, the sides drawn) and the end of `<worldbody>`.
pub(crate) fn platform_body(
    w: &mut String,
    platform: &[Vec2; 3],
    mass: f64,
    inertia: f64,
    radius: f64,
) {
    let (me, ie) = (mass, inertia);
    let _ = writeln!(w, "    <body name=\"platform\">");
    for (name, kind, axis) in [
        ("platform_x", "slide", "1 0 0"),
        ("platform_y", "slide", "0 1 0"),
        ("platform_phi", "hinge", "0 0 1"),
    ] {
        let _ = writeln!(
            w,
            "      <joint name=\"{name}\" type=\"{kind}\" axis=\"{axis}\"/>"
        );
    }
    let _ = writeln!(
        w,
        "      <inertial pos=\"0 0 0\" mass=\"{}\" diaginertia=\"{} {} {}\"/>",
        f(me),
        f(ie / 2.0),
        f(ie / 2.0),
        f(ie)
    );
    for i in 0..3 {
        let (p, q) = (platform[i], platform[(i + 1) % 3]);
        site(w, "      ", &format!("anchor_{i}"), p, radius);
        let fromto = format!("{} {} 0 {} {} 0", f(p.x), f(p.y), f(q.x), f(q.y));
        capsule(w, "      ", &fromto, radius / 2.0, "0.2 0.5 0.8 1");
    }
    let _ = writeln!(w, "    </body>");
    let _ = writeln!(w, "  </worldbody>");
}

/// The loops `loop_i` (`connect` of `tip_i` to `anchor_i`), the motors (`actuators[i]`'s
/// name and joint), the `home` keyframe when there is one, and the end of the model.
pub(crate) fn close_model(
    w: &mut String,
    s: &MjcfSettings,
    actuators: &[(String, String); 3],
    home: Option<&[f64]>,
) {
    let solref = format!("{} 1", f(s.time_constant));
    let imp = f(s.impedance);
    let solimp = format!("{imp} {imp} 0.001 0.5 2");
    let _ = writeln!(w, "  <equality>");
    for i in 0..3 {
        let _ = writeln!(
            w,
            "    <connect name=\"loop_{i}\" site1=\"tip_{i}\" site2=\"anchor_{i}\" solref=\"{solref}\" solimp=\"{solimp}\"/>"
        );
    }
    let _ = writeln!(w, "  </equality>");
    let _ = writeln!(w, "  <actuator>");
    for (name, joint) in actuators {
        let _ = writeln!(
            w,
            "    <motor name=\"{name}\" joint=\"{joint}\" gear=\"1\" ctrllimited=\"false\"/>"
        );
    }
    let _ = writeln!(w, "  </actuator>");
    if let Some(qpos) = home {
        let q: Vec<String> = qpos.iter().map(|v| f(*v)).collect();
        let _ = writeln!(w, "  <keyframe>");
        let _ = writeln!(w, "    <key name=\"home\" qpos=\"{}\"/>", q.join(" "));
        let _ = writeln!(w, "  </keyframe>");
    }
    let _ = writeln!(w, "</mujoco>");
}

impl Robot {
    /// The MJCF model of this robot (layout and state mapping in [`crate::mjcf`]), for
    /// `mujoco.MjModel.from_xml_string`.
    ///
    /// ```
    /// use rpr3_core::{Robot, mjcf::MjcfSettings};
    /// let xml = Robot::reference().to_mjcf(&MjcfSettings::default()).unwrap();
    /// assert_eq!(xml.matches("<connect ").count(), 3);
    /// assert_eq!(xml.matches("<motor ").count(), 3);
    /// ```
    pub fn to_mjcf(&self, settings: &MjcfSettings) -> Result<String, MjcfError> {
        let s = settings;
        check_settings(s)?;
        let d = self.description();
        let radius = 0.01 * self.length_scale();
        // MuJoCo needs positive masses and principal inertias: a bar's axial inertia (never
        // excited in the plane) is 1e-6 of its transverse one, a massless cylinder gets a
        // mass 1e-12 of the total.
        let total: f64 = d
            .legs
            .iter()
            .map(|l| l.cylinder_mass + l.piston_mass)
            .sum::<f64>()
            + d.platform_inertia.mass;
        let floor_mass = 1e-12 * total;
        let mut x = String::new();
        let w = &mut x;
        let comment = format!(
            "A planar 3-RPR exported by rpr3 {}. qpos = qvel layout: [alpha_0, q_0, alpha_1, q_1, alpha_2, q_2, x, y, phi]; ctrl = actuator forces.",
            env!("CARGO_PKG_VERSION")
        );
        open_model(w, &comment, d.gravity, s);
        for i in 0..3 {
            let l = d.legs[i];
            let m1 = l.cylinder_mass.max(floor_mass);
            let st = d.strokes[i];
            let bars = RprBars {
                cylinder_length: l.cylinder_length,
                cylinder_centre: l.cylinder_length / 2.0,
                piston_centre: l.piston_length / 2.0,
                cylinder_mass: m1,
                cylinder_inertia: (m1 * l.cylinder_length.powi(2) / 12.0).max(f64::MIN_POSITIVE),
                piston_length: l.piston_length,
                piston_mass: l.piston_mass,
                piston_inertia: l.piston_mass * l.piston_length.powi(2) / 12.0,
                range: (st.min, st.max),
                base_damping: d.damping.base_joint[i],
                slide_damping: d.damping.actuated[i],
            };
            rpr_leg(w, i, d.base[i], &bars, radius);
        }
        platform_body(
            w,
            &d.platform,
            d.platform_inertia.mass,
            d.platform_inertia.inertia,
            radius,
        );
        platform_joint_tendons(
            w,
            std::array::from_fn(|i| (d.damping.platform_joint[i], vec![format!("base_{i}")])),
        );
        let actuators = std::array::from_fn(|i| (format!("force_{i}"), format!("slide_{i}")));
        let home = self.mujoco_state(&self.home_pose(), &Vec3::zeros()).ok();
        close_model(w, s, &actuators, home.as_ref().map(|(q, _)| &q[..]));
        Ok(x)
    }

    /// MuJoCo's `(qpos, qvel)` of the model of [`Robot::to_mjcf`] for the platform state
    /// `(pose, velocity)` (velocity in the base frame): `[α_0, q_0, α_1, q_1, α_2, q_2, x, y, φ]`
    /// and their rates, from the inverse kinematics (consistent: the loops close exactly).
    ///
    /// ```
    /// use rpr3_core::{Robot, Vec3};
    /// let r = Robot::reference();
    /// let (qpos, qvel) = r.mujoco_state(&r.home_pose(), &Vec3::new(1.0, 0.0, 0.0)).unwrap();
    /// assert!((qpos[1] - 55.0757).abs() < 1e-4 && qvel[6] == 1.0);
    /// ```
    pub fn mujoco_state(
        &self,
        pose: &Pose,
        velocity: &Vec3,
    ) -> Result<([f64; 9], [f64; 9]), KinematicsError> {
        let s = self.joint_state(pose, velocity)?;
        let mut qpos = [0.0; 9];
        let mut qvel = [0.0; 9];
        for i in 0..3 {
            qpos[2 * i] = s.legs[i][0];
            qpos[2 * i + 1] = s.legs[i][1];
            qvel[2 * i] = s.leg_rates[i][0];
            qvel[2 * i + 1] = s.leg_rates[i][1];
        }
        for k in 0..3 {
            qpos[6 + k] = pose[k];
            qvel[6 + k] = velocity[k];
        }
        Ok((qpos, qvel))
    }
}

#[cfg(test)]
mod tests {
    use super::MjcfSettings;
    use crate::Robot;
    use crate::robot::test_designs::general;

    /// The numbers of the attributes `key="…"` of every element `<tag …>`, in order.
    fn attributes(xml: &str, tag: &str, key: &str) -> Vec<Vec<f64>> {
        xml.lines()
            .filter(|l| l.trim_start().starts_with(&format!("<{tag} ")))
            .map(|l| {
                let at = l.find(&format!(" {key}=\"")).expect(key) + key.len() + 3;
                let end = at + l[at..].find('"').unwrap();
                l[at..end].split(' ').map(|v| v.parse().unwrap()).collect()
            })
            .collect()
    }

    /// The sites sit on the anchors, the bars' inertials carry the legs' masses, centres and
    /// `m·d²/12`, the capsules span the cylinders, the pistons and the platform's sides.
    #[test]
    fn sites_inertials_and_capsules_follow_the_description() {
        let r = Robot::new(general()).unwrap();
        let d = r.description();
        let xml = r.to_mjcf(&MjcfSettings::default()).unwrap();
        let pos = attributes(&xml, "site", "pos");
        let size = attributes(&xml, "site", "size");
        assert_eq!(pos.len(), 9);
        for i in 0..3 {
            let (b, p) = (d.base[i], d.platform[i]);
            assert_eq!(pos[2 * i], vec![b.x, b.y, 0.0]);
            assert_eq!(pos[2 * i + 1], vec![0.0; 3]);
            assert_eq!(pos[6 + i], vec![p.x, p.y, 0.0]);
        }
        assert!(size.iter().all(|s| s == &size[0]));
        let (mass, centre) = (
            attributes(&xml, "inertial", "mass"),
            attributes(&xml, "inertial", "pos"),
        );
        let diag = attributes(&xml, "inertial", "diaginertia");
        for (i, l) in d.legs.iter().enumerate() {
            let (c, p) = (2 * i, 2 * i + 1);
            assert_eq!(mass[c][0], l.cylinder_mass);
            assert_eq!(centre[c][0], l.cylinder_length / 2.0);
            let i1 = l.cylinder_mass * l.cylinder_length.powi(2) / 12.0;
            assert_eq!(diag[c], vec![1e-6 * i1, i1, i1]);
            assert_eq!(mass[p][0], l.piston_mass);
            assert_eq!(centre[p][0], -l.piston_length / 2.0);
            let i2 = l.piston_mass * l.piston_length.powi(2) / 12.0;
            assert_eq!(diag[p], vec![1e-6 * i2, i2, i2]);
        }
        let fromto = attributes(&xml, "geom", "fromto");
        for (i, l) in d.legs.iter().enumerate() {
            assert_eq!(
                fromto[2 * i],
                vec![0.0, 0.0, 0.0, l.cylinder_length, 0.0, 0.0]
            );
            assert_eq!(
                fromto[2 * i + 1],
                vec![-l.piston_length, 0.0, 0.0, 0.0, 0.0, 0.0]
            );
            let (p, q) = (d.platform[i], d.platform[(i + 1) % 3]);
            assert_eq!(fromto[6 + i], vec![p.x, p.y, 0.0, q.x, q.y, 0.0]);
        }
    }
}
