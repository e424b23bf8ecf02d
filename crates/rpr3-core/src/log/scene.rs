//! The 3D scene in Foxglove's well-known schemas: the frames on `/tf`, the base, the legs and
//! the platform as `SceneUpdate` entities. Built once as templates whose
//! numbers are updated in place at every step (no allocation per step).
//!
//! The legs are drawn so that a person reads them: the cylinder (blue; red while the leg is
//! outside its stroke) from its base joint `B_i`, as long as the shortest leg the stroke allows
//! (90 % of the stroke's minimum, at most the model's cylinder length), so that it never
//! passes the platform joint; the piston (orange, thinner) from inside the cylinder to the
//! platform joint `P_i`, so that it slides out as the leg extends. The drawing is schematic:
//! the inertia model's cylinder and piston lengths are in the log's `rpr3` metadata.
//!
//! Frames: `world` (the root; its origin is the base anchors' centroid, z up), `base` (the
//! model's base frame), `platform` (the platform frame at the pose). Lengths are in metres:
//! model lengths × the log's length scale.

use crate::math::{Pose, Vec2, centroid};
use crate::robot::Robot;
use crate::state::State;
use foxglove::messages::{
    Color, CylinderPrimitive, FrameTransform, FrameTransforms, LinePrimitive, Point3,
    Pose as FxPose, Quaternion, SceneEntity, SceneEntityDeletion, SceneUpdate, TextPrimitive,
    Timestamp, TriangleListPrimitive, Vector3, line_primitive, scene_entity_deletion,
};

/// The root frame.
pub(crate) const WORLD: &str = "world";
/// The base frame.
pub(crate) const BASE: &str = "base";
/// The platform frame.
pub(crate) const PLATFORM: &str = "platform";

const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

const TUBE: Color = rgba(0.27, 0.45, 0.70, 1.0);
const TUBE_OUT: Color = rgba(0.90, 0.15, 0.10, 1.0);
const PISTON: Color = rgba(0.95, 0.60, 0.15, 1.0);
const PLATE: Color = rgba(0.10, 0.65, 0.55, 0.9);
const PLATE_SINGULAR: Color = rgba(0.95, 0.80, 0.10, 0.9);
const JOINT: Color = rgba(0.25, 0.25, 0.30, 1.0);
const FRAME_LINE: Color = rgba(0.55, 0.55, 0.60, 1.0);
const GHOST: Color = rgba(0.20, 0.85, 0.30, 0.8);
const LABEL: Color = rgba(0.9, 0.9, 0.9, 1.0);

/// No rotation.
const IDENTITY: Quaternion = Quaternion {
    x: 0.0,
    y: 0.0,
    z: 0.0,
    w: 1.0,
};

/// The rotation by `angle` about z.
pub(crate) fn yaw(angle: f64) -> Quaternion {
    let (s, c) = (0.5 * angle).sin_cos();
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: s,
        w: c,
    }
}

/// The rotation taking the z axis (a cylinder's axis) to the planar direction at `angle`:
/// `yaw(angle) ⊗ (π/2 about y)`.
pub(crate) fn z_to_planar(angle: f64) -> Quaternion {
    let (s, c) = (0.5 * angle).sin_cos();
    let k = std::f64::consts::FRAC_1_SQRT_2;
    Quaternion {
        x: -s * k,
        y: c * k,
        z: s * k,
        w: c * k,
    }
}

fn v3(x: f64, y: f64, z: f64) -> Vector3 {
    Vector3 { x, y, z }
}

fn pose_at(x: f64, y: f64, z: f64, q: Quaternion) -> Option<FxPose> {
    Some(FxPose {
        position: Some(v3(x, y, z)),
        orientation: Some(q),
    })
}

/// A point of the base plane.
fn point(x: f64, y: f64) -> Point3 {
    Point3 { x, y, z: 0.0 }
}

/// A closed outline through `points`, in its entity's frame.
fn outline(thickness: f64, points: Vec<Point3>, color: Color) -> LinePrimitive {
    LinePrimitive {
        r#type: line_primitive::Type::LineLoop as i32,
        pose: pose_at(0.0, 0.0, 0.0, IDENTITY),
        thickness,
        scale_invariant: false,
        points,
        color: Some(color),
        ..Default::default()
    }
}

/// A cylinder along its z axis at `pose`, `size` its diameters and length.
fn cylinder(pose: Option<FxPose>, size: Vector3, color: Color) -> CylinderPrimitive {
    CylinderPrimitive {
        pose,
        size: Some(size),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: Some(color),
    }
}

fn entity(frame: &str, id: &str) -> SceneEntity {
    SceneEntity {
        frame_id: frame.into(),
        id: id.into(),
        frame_locked: true,
        ..Default::default()
    }
}

/// The entity id of the reference platform's outline.
pub(crate) const REFERENCE: &str = "reference";

/// The scene's templates and sizes.
pub(crate) struct Scene {
    /// Metres per model unit.
    s: f64,
    tf: FrameTransforms,
    base: SceneUpdate,
    mechanism: SceneUpdate,
    /// The drawn cylinder's length per leg, model units.
    cylinders: [f64; 3],
    /// The reference outline while it is not drawn (then `mechanism` deletes it).
    reference: Option<SceneEntity>,
    /// The deletion of the reference outline while it is drawn.
    deletion: Option<SceneEntityDeletion>,
}

/// The drawn cylinder of a leg of stroke minimum `q_min` and model cylinder length `length`:
/// shorter than every leg length the stroke allows.
pub(crate) fn drawn_cylinder(q_min: f64, length: f64) -> f64 {
    (0.9 * q_min).min(length)
}

/// Where the cylinder and the piston of a leg of length `q` lie along it, from the base joint:
/// `(cylinder length, piston start, piston length)`. The cylinder never reaches the platform
/// joint (it shortens with a leg shorter than its stroke allows); the piston starts inside it.
pub(crate) fn leg_segments(cylinder: f64, q: f64) -> (f64, f64, f64) {
    let q = q.max(0.0);
    let c = cylinder.min(0.9 * q);
    let start = 0.5 * c;
    (c, start, q - start)
}

impl Scene {
    pub(crate) fn new(robot: &Robot, metres_per_unit: f64) -> Self {
        let s = metres_per_unit;
        let ls = robot.length_scale();
        let w = (0.03 * ls).min(0.5 * robot.platform_radius());
        let (tube, piston) = (w, 0.6 * w);
        let b = robot.base();
        let c = centroid(b);
        let tf = FrameTransforms {
            transforms: vec![
                FrameTransform {
                    timestamp: Some(Timestamp::new(0, 0)),
                    parent_frame_id: WORLD.into(),
                    child_frame_id: BASE.into(),
                    translation: Some(v3(-s * c.x, -s * c.y, 0.0)),
                    rotation: Some(IDENTITY),
                },
                FrameTransform {
                    timestamp: Some(Timestamp::new(0, 0)),
                    parent_frame_id: BASE.into(),
                    child_frame_id: PLATFORM.into(),
                    translation: Some(v3(0.0, 0.0, 0.0)),
                    rotation: Some(IDENTITY),
                },
            ],
        };
        // The base: its triangle, the base joints, labels. Logged once.
        let mut base_entity = entity(BASE, "base");
        base_entity.lines.push(outline(
            0.25 * w * s,
            b.iter().map(|p| point(s * p.x, s * p.y)).collect(),
            FRAME_LINE,
        ));
        for (i, p) in b.iter().enumerate() {
            base_entity.cylinders.push(cylinder(
                pose_at(s * p.x, s * p.y, 0.0, IDENTITY),
                v3(2.2 * w * s, 2.2 * w * s, 1.2 * w * s),
                JOINT,
            ));
            let out = (p - c).normalize() * 3.0 * w;
            base_entity.texts.push(TextPrimitive {
                pose: pose_at(s * (p.x + out.x), s * (p.y + out.y), 0.0, IDENTITY),
                billboard: true,
                font_size: 14.0,
                scale_invariant: true,
                color: Some(LABEL),
                text: format!("B{}", i + 1),
            });
        }
        let base = SceneUpdate {
            deletions: vec![],
            entities: vec![base_entity],
        };
        // The legs: a cylinder pivoting at B_i and a piston ending at the platform joint.
        let cylinders: [f64; 3] = std::array::from_fn(|i| {
            drawn_cylinder(robot.strokes()[i].min, robot.legs()[i].cylinder_length)
        });
        let mut entities = Vec::with_capacity(5);
        for (i, &len) in cylinders.iter().enumerate() {
            let mut e = entity(BASE, &format!("leg{}", i + 1));
            for (d, len, color) in [(tube, len, TUBE), (piston, len, PISTON)] {
                e.cylinders.push(cylinder(
                    pose_at(0.0, 0.0, 0.0, IDENTITY),
                    v3(d * s, d * s, len * s),
                    color,
                ));
            }
            entities.push(e);
        }
        // The platform, drawn in its own frame (it moves with /tf).
        let p = robot.platform();
        let mut plate = entity(PLATFORM, "platform");
        plate.triangles.push(TriangleListPrimitive {
            pose: pose_at(0.0, 0.0, 0.5 * tube * s, IDENTITY),
            points: p.iter().map(|a| point(s * a.x, s * a.y)).collect(),
            color: Some(PLATE),
            ..Default::default()
        });
        entities.push(plate);
        // The reference platform (when the run has a reference), an outline in the base frame.
        let mut ghost = entity(BASE, REFERENCE);
        ghost
            .lines
            .push(outline(0.15 * w * s, vec![Point3::default(); 3], GHOST));
        entities.push(ghost);
        Self {
            s,
            tf,
            base,
            mechanism: SceneUpdate {
                deletions: Vec::with_capacity(1),
                entities,
            },
            cylinders,
            reference: None,
            deletion: Some(SceneEntityDeletion {
                timestamp: None,
                r#type: scene_entity_deletion::Type::MatchingId as i32,
                id: REFERENCE.into(),
            }),
        }
    }

    /// Update the transforms to `pose` at `ts`.
    pub(crate) fn set_pose(&mut self, ts: Timestamp, pose: &Pose) {
        let s = self.s;
        for t in &mut self.tf.transforms {
            t.timestamp = Some(ts);
        }
        let t = &mut self.tf.transforms[1];
        t.translation = Some(v3(s * pose[0], s * pose[1], 0.0));
        t.rotation = Some(yaw(pose[2]));
    }

    /// Update the mechanism at `ts` from the per-state stage at the pose; `outside[i]`
    /// colours leg `i` red, `near_singular` the platform amber; `reference` places the
    /// reference outline (the platform anchors at `x_d`) or hides it.
    pub(crate) fn set_mechanism(
        &mut self,
        ts: Timestamp,
        stage: &State,
        robot: &Robot,
        outside: [bool; 3],
        near_singular: bool,
        reference: Option<&Pose>,
    ) {
        let s = self.s;
        let b = robot.base();
        let shown = matches!(reference, Some(r) if r.iter().all(|v| v.is_finite()));
        // The outline enters or leaves the entity list; its leaving is a deletion, sent with
        // every update it is absent from (a viewer that seeks there must delete it too).
        match (shown, self.reference.is_some()) {
            (true, true) => {
                let ghost = self.reference.take().expect("stashed");
                self.mechanism.entities.push(ghost);
                let d = self.mechanism.deletions.pop().expect("deletion sent");
                self.deletion = Some(d);
            }
            (false, false) => {
                let ghost = self.mechanism.entities.pop().expect("the outline");
                self.reference = Some(ghost);
                let d = self.deletion.take().expect("deletion kept");
                self.mechanism.deletions.push(d);
            }
            _ => {}
        }
        for d in &mut self.mechanism.deletions {
            d.timestamp = Some(ts);
        }
        for (i, e) in self.mechanism.entities.iter_mut().enumerate() {
            e.timestamp = Some(ts);
            if i < 3 {
                let leg = &stage.legs[i];
                let u = leg.direction;
                let q = z_to_planar(leg.angle());
                let (c, start, piston) = leg_segments(self.cylinders[i], leg.length);
                let tube_c: Vec2 = b[i] + u * (0.5 * c);
                let piston_c: Vec2 = b[i] + u * (start + 0.5 * piston);
                let tube = &mut e.cylinders[0];
                tube.pose = pose_at(s * tube_c.x, s * tube_c.y, 0.0, q);
                if let Some(size) = tube.size.as_mut() {
                    size.z = s * c;
                }
                tube.color = Some(if outside[i] { TUBE_OUT } else { TUBE });
                let p = &mut e.cylinders[1];
                p.pose = pose_at(s * piston_c.x, s * piston_c.y, 0.0, q);
                if let Some(size) = p.size.as_mut() {
                    size.z = s * piston;
                }
            } else if i == 3 {
                e.triangles[0].color = Some(if near_singular { PLATE_SINGULAR } else { PLATE });
            } else if let Some(r) = reference {
                let arms = robot.arms(r[2]);
                for (pt, a) in e.lines[0].points.iter_mut().zip(arms) {
                    *pt = point(s * (r[0] + a.x), s * (r[1] + a.y));
                }
            }
        }
    }

    /// The transforms.
    pub(crate) fn tf(&self) -> &FrameTransforms {
        &self.tf
    }
    /// The base (logged once), stamped `ts`.
    pub(crate) fn base(&mut self, ts: Timestamp) -> &SceneUpdate {
        self.base.entities[0].timestamp = Some(ts);
        &self.base
    }
    /// The legs, the platform and the reference outline.
    pub(crate) fn mechanism(&self) -> &SceneUpdate {
        &self.mechanism
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Quaternion as NQ, UnitQuaternion, Vector3 as NV};

    fn rot(q: &Quaternion, v: NV<f64>) -> NV<f64> {
        UnitQuaternion::from_quaternion(NQ::new(q.w, q.x, q.y, q.z)) * v
    }

    #[test]
    fn quaternions_are_unit_and_point_the_cylinder_along_the_leg() {
        for a in [-3.0, -1.2, 0.0, 0.4, 2.9] {
            let q = z_to_planar(a);
            assert!(((q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z) - 1.0).abs() < 1e-15);
            let d = rot(&q, NV::z());
            assert!(
                (d - NV::new(a.cos(), a.sin(), 0.0)).norm() < 1e-14,
                "{a}: {d:?}"
            );
            let y = yaw(a);
            assert!((rot(&y, NV::x()) - NV::new(a.cos(), a.sin(), 0.0)).norm() < 1e-14);
        }
        assert_eq!(yaw(0.0).w, 1.0);
    }
}
