//! The leg kernel of the planar 3-DOF parallel family: what one leg — RPR, RRR or PRR —
//! contributes to the kinematics, written once per kind (docs/model.md §11).
//!
//! Every member of the family holds its platform by three legs. Once a leg's actuated
//! coordinate `q_i` is fixed, its last passive joint — the **distal point** `D_i(q_i)` — is
//! fixed in the base, and the platform joint `C_i = p + R(φ)·P_i` is held at a fixed
//! **distance** `ℓ_i(q_i)` from it:
//!
//! | kind | actuated `q_i` | distal point `D_i` | distance `ℓ_i` |
//! |---|---|---|---|
//! | [`LegKind::Rpr`] | the leg length | the base joint `B_i` | `q_i` |
//! | [`LegKind::Rrr`] | the proximal link's angle `θ_i` | the elbow `B_i + a_i (cos θ_i, sin θ_i)` | the distal link `b_i` |
//! | [`LegKind::Prr`] | the slider's position `s_i` | the slider `B_i + s_i d_i` | the distal link `b_i` |
//!
//! So the leg's one loop equation is `Φ_i = ½(|e_i|² − ℓ_i²) = 0` with the **link** vector
//! `e_i = C_i − D_i`, and everything else follows from it. With `r_i = R(φ)·P_i`,
//! differentiating `Φ_i` gives the Gosselin–Angeles rows `A ẋ + B q̇ = 0`:
//!
//! - `A_i = (e_i, e_i·perp(r_i))` (the row of the type-2 matrix `A`),
//! - `B_ii = −(e_i·D_i' + ℓ_i ℓ_i')` (the diagonal of the type-1 matrix `B`),
//!
//! where `'` is `d/dq_i`; the actuated rates are `q̇_i = J_i·ẋ` with `J_i = −A_i/B_ii`.
//! Differentiating once more, `A_i ẍ + B_ii q̈_i + c_i = 0` with the velocity product
//! `c_i = |ė_i|² − φ̇² e_i·r_i − q̇_i² (e_i·D_i'' + ℓ_i'² + ℓ_i ℓ_i'')`,
//! `ė_i = ṗ + φ̇ perp(r_i) − D_i' q̇_i`, so `q̈_i = J_i·ẍ − c_i/B_ii`.
//!
//! The **working mode** of a leg is the sign of `−B_ii`: for an RRR leg it is the sign of
//! `(E_i − B_i) × (C_i − E_i)` (`−B_ii = a_i perp(u_i)·e_i`), for a PRR leg the sign of
//! `(C_i − S_i)·d_i`, and an RPR leg has one (`−B_ii = q_i > 0`). `B_ii = 0` is the leg's
//! **type-1 singularity** (an RRR leg stretched or folded, a PRR leg's distal link square
//! to its rail); [`LegPoint::type1_measure`] is `−B_ii` divided by its largest possible
//! magnitude `ℓ_i (|D_i'| + |ℓ_i'|)`, a unit-free number in `[−1, 1]` (the sine of the RRR
//! elbow angle, the cosine of the PRR link's angle to the rail, 1 for an RPR leg).
//!
//! An enum rather than a trait: a robot mixes kinds leg by leg and stores its three legs by
//! value in a fixed array (no boxing, no virtual call, `Copy`), and the set of kinds is
//! closed — every algorithm matches on it in one place, here.

use crate::error::{KinematicsError, ModelError};
#[cfg(test)]
use crate::math::wrap_angle;
use crate::math::{Pose, Vec2, Vec3, atan2, perp, sin_cos};
use std::f64::consts::{PI, TAU};

mod dynamics;
pub(crate) use dynamics::leg_dynamics;
pub use dynamics::{LegInertia, LinkInertia};

/// The kind of a leg and the geometry its kind adds to the base and platform joints.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum LegKind {
    /// Revolute–prismatic–revolute: a telescopic leg from `B_i` to `C_i`, its length actuated.
    Rpr,
    /// Revolute–revolute–revolute: the base revolute actuated, a proximal link of length
    /// `a_i` to the elbow, a distal link of length `b_i` to the platform joint.
    Rrr {
        /// `a_i`, the proximal link (base joint to elbow).
        proximal_length: f64,
        /// `b_i`, the distal link (elbow to platform joint).
        distal_length: f64,
    },
    /// Prismatic–revolute–revolute: a slider on a fixed rail through `B_i` along the unit
    /// vector `d_i`, actuated, and a distal link of length `b_i` to the platform joint.
    Prr {
        /// `d_i`, the rail's unit direction (normalised by [`Leg::new`], which keeps a direction
        /// already of unit length to rounding as it is).
        rail_direction: Vec2,
        /// `b_i`, the distal link (slider joint to platform joint).
        distal_length: f64,
    },
}

impl LegKind {
    /// The kind's name as the robot files write it: `"RPR"`, `"RRR"` or `"PRR"`.
    pub fn name(&self) -> &'static str {
        match self {
            LegKind::Rpr => "RPR",
            LegKind::Rrr { .. } => "RRR",
            LegKind::Prr { .. } => "PRR",
        }
    }

    /// What the actuated coordinate is, for messages: `"length"`, `"angle"`, `"slider position"`.
    pub fn actuated_name(&self) -> &'static str {
        match self {
            LegKind::Rpr => "length",
            LegKind::Rrr { .. } => "angle",
            LegKind::Prr { .. } => "slider position",
        }
    }
}

/// The admissible interval of a leg's actuated coordinate, `min ≤ q_i ≤ max`: an RPR leg's
/// stroke, a PRR leg's rail range, an RRR leg's range of base angles (radians; read on the
/// circle, so `[−π, π]` is every angle and `[3, 3.5]` crosses `π`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointRange {
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
}

/// One leg of a member of the family: its kind, its joints, its working mode and the limits
/// of its actuated coordinate. Built and checked by [`Leg::new`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Leg {
    /// The kind and its own lengths.
    pub kind: LegKind,
    /// The base joint `B_i`, base frame (an RPR leg's base revolute, an RRR leg's actuated
    /// revolute, a PRR leg's rail origin).
    pub base: Vec2,
    /// The platform joint `P_i`, platform frame.
    pub platform: Vec2,
    /// The working mode the inverse kinematics picks, `+1` or `−1` (see the
    /// [module](self)); an RPR leg has only `+1`.
    pub working_mode: i8,
    /// The limits of the actuated coordinate.
    pub range: JointRange,
}

/// A leg's kinematics at one pose and one value of its actuated coordinate (see the
/// [module](self) for the formulas): what [`Leg::at`] computes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LegPoint {
    /// The actuated coordinate `q_i`.
    pub actuated: f64,
    /// The platform joint `C_i = p + R(φ)·P_i`, base frame.
    pub platform_joint: Vec2,
    /// The distal point `D_i(q_i)` (base joint, elbow or slider).
    pub distal: Vec2,
    /// The link `e_i = C_i − D_i`.
    pub link: Vec2,
    /// The distance `ℓ_i(q_i)` the loop equation holds `|e_i|` to.
    pub distance: f64,
    /// `D_i' = dD_i/dq_i`.
    pub distal_rate: Vec2,
    /// Row `i` of the type-2 matrix, `A_i = (e_i, e_i·perp(r_i))`.
    pub a_row: Vec3,
    /// The type-1 diagonal entry `B_ii = −(e_i·D_i' + ℓ_i ℓ_i')`.
    pub b: f64,
    /// `ℓ_i (|D_i'| + |ℓ_i'|)`, the largest `|B_ii|` can be at this `ℓ_i`.
    pub b_scale: f64,
    /// For an RPR leg at its inverse kinematics, the 3-RPR's row `(u_i, u_i·perp(r_i))` of
    /// `J_A` (the kernel's one formula of it), which [`Self::jacobian_row`] returns: the same bits as
    /// [`crate::Robot::jacobian`]'s. `None` otherwise (the row is `−A_i/B_ii`).
    pub rpr_row: Option<Vec3>,
}

impl LegPoint {
    /// The row `J_i = ∂q_i/∂x = −A_i/B_ii` of the actuated Jacobian; `None` where the leg is
    /// type-1 singular ([`Self::type1_measure`] below [`TYPE1_SINGULAR_MEASURE`] in
    /// magnitude: `B_ii` vanishes and the row is undefined), or where the row overflows (a
    /// point far from closing its loop: `|A_i| ≫ |B_ii|`).
    #[inline]
    pub fn jacobian_row(&self) -> Option<Vec3> {
        let row = match self.rpr_row {
            // An RPR leg's measure is 1: its row is the 3-RPR's.
            Some(row) => row,
            // The measure's test without its division: |B_ii| ≥ threshold · its largest value.
            None if self.b_scale > 0.0 && self.b.abs() >= TYPE1_SINGULAR_MEASURE * self.b_scale => {
                self.a_row / (-self.b)
            }
            None => return None,
        };
        crate::domain::within(row.as_slice()).then_some(row)
    }

    /// `−B_ii / (ℓ_i (|D_i'| + |ℓ_i'|))` in `[−1, 1]`: 0 at the leg's type-1 singularity,
    /// its sign the working mode (see the [module](self)).
    #[inline]
    pub fn type1_measure(&self) -> f64 {
        if self.b_scale > 0.0 {
            -self.b / self.b_scale
        } else {
            0.0
        }
    }

    /// The working mode at this point: the sign of `−B_ii` (`0` where the leg is type-1
    /// singular: [`Self::type1_measure`] below `threshold` in magnitude, or exactly 0 whatever
    /// the threshold).
    #[inline]
    pub fn working_mode(&self, threshold: f64) -> i8 {
        let m = self.type1_measure();
        if !(m.abs() >= threshold) || m == 0.0 {
            0
        } else if m > 0.0 {
            1
        } else {
            -1
        }
    }

    /// The residual of the leg's loop equation, `|e_i| − ℓ_i`.
    #[inline]
    pub fn residual(&self) -> f64 {
        self.link.norm() - self.distance
    }
}

/// A leg shorter than this fraction of the design's length scale counts as degenerate (an RPR
/// leg's direction, an RRR leg's direction to its platform joint, undefined): `10⁻¹²`. The
/// one home of the threshold: [`crate::Robot::min_leg_length`] and
/// [`crate::family::Mechanism::min_leg_length`] are it times their length scale.
pub const DEGENERATE_LENGTH_RATIO: f64 = 1e-12;

/// An RPR leg's kinematics from its vector `G = p + R(φ)P − B` (`gx`, `gy`) and its arm's
/// normal `w = perp(R(φ)P)` (`wx`, `wy`): the length `q = |G|`, `1/q`, the direction
/// `u = G/q` and the angular entry `u·w` of its row `(u, u·w)` of `J_A`. The one home of these
/// formulas: the 3-RPR's inverse kinematics, `J_A`, the per-state stage (on [`crate::math::Lanes`],
/// the three legs at once), the maps and the family's RPR legs call it. `T` is one leg's
/// `f64` or the three legs' lanes; arithmetic is IEEE lane by lane, so a leg's values are the
/// same bits either way.
#[inline(always)]
pub(crate) fn rpr_row<T: crate::math::Lane>(gx: T, gy: T, wx: T, wy: T) -> RprRow<T> {
    let q = (gx * gx + gy * gy).sqrt();
    let inv_q = T::from(1.0) / q;
    let (ux, uy) = (gx * inv_q, gy * inv_q);
    RprRow {
        length: q,
        inv_length: inv_q,
        direction: [ux, uy],
        row_phi: ux * wx + uy * wy,
    }
}

/// What [`rpr_row`] computes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RprRow<T> {
    /// `q = |G|`.
    pub length: T,
    /// `1/q`.
    pub inv_length: T,
    /// `u = G/q` (`G·(1/q)`).
    pub direction: [T; 2],
    /// `u·w`, the third entry of the row `(u, u·w)`.
    pub row_phi: T,
}

impl RprRow<f64> {
    /// The row `(u, u·w)` of `J_A`.
    #[inline(always)]
    pub(crate) fn row(&self) -> Vec3 {
        Vec3::new(self.direction[0], self.direction[1], self.row_phi)
    }
    /// `u`.
    #[inline(always)]
    pub(crate) fn unit(&self) -> Vec2 {
        Vec2::new(self.direction[0], self.direction[1])
    }
}

/// A leg's row of the type-2 matrix `A` from its link `e = C − D` and arm `r = R(φ)·P`:
/// `(e, e·perp(r))` (for an RPR leg `e = G`, `q` times its row of `J_A`). The one home of
/// the row: [`LegPoint::a_row`] and the 3-RPR's exact singularity conic (`det M`, whose rows
/// these are) call it.
#[inline(always)]
pub(crate) fn type2_row(e: &Vec2, r: &Vec2) -> Vec3 {
    Vec3::new(e.x, e.y, e.dot(&perp(r)))
}

/// [`rpr_row`] of one leg from `G` and the arm `r`.
#[inline(always)]
pub(crate) fn rpr_row_of(g: &Vec2, r: &Vec2) -> RprRow<f64> {
    let w = perp(r);
    rpr_row(g.x, g.y, w.x, w.y)
}

/// A leg's joint angles from its vector `g = C − B` (base joint to platform joint): the base
/// joint's absolute angle `α = atan2(g_y, g_x)` and the platform joint's `γ = α − φ`, wrapped
/// to `(−π, π]` (both 0-based on the x axis; `α = 0` for `g = 0`). The one home of the
/// platform-joint angle.
#[inline]
pub(crate) fn joint_angles(g: &Vec2, phi: f64) -> (f64, f64) {
    let alpha = atan2(g.y, g.x);
    (alpha, crate::math::wrap_angle(alpha - phi))
}

/// Below this [`LegPoint::type1_measure`] (in magnitude) a leg counts as type-1 singular
/// where its row must be divided by `B_ii`: `1e-12`.
pub const TYPE1_SINGULAR_MEASURE: f64 = 1e-12;

/// The platform joint `C = p + R(φ)·P` and the arm `r = R(φ)·P` of a platform point at `pose`,
/// given `(sin φ, cos φ)`.
#[inline]
pub(crate) fn platform_joint(pose: &Pose, (s, c): (f64, f64), platform: &Vec2) -> (Vec2, Vec2) {
    let r = Vec2::new(
        c * platform.x - s * platform.y,
        s * platform.x + c * platform.y,
    );
    (Vec2::new(pose[0], pose[1]) + r, r)
}

/// The velocity product `c_i` (the [module](self)'s formula, its one home) of a leg with link
/// `e`, arm `r` and distal point and distance `distal` ([`Leg::distal`]) at platform velocity
/// `velocity` and actuated rate `qd`, with the link's rate `ė = ṗ + φ̇ perp(r) − D' q̇` it
/// passes through.
#[inline(always)]
pub(crate) fn velocity_product_of(
    e: &Vec2,
    r: &Vec2,
    distal: &(Vec2, Vec2, Vec2, [f64; 3]),
    velocity: &Vec3,
    qd: f64,
) -> (f64, Vec2) {
    let (_, d1, d2, [l, l1, l2]) = *distal;
    let phid = velocity[2];
    let ed = Vec2::new(velocity[0], velocity[1]) + phid * perp(r) - qd * d1;
    let c = ed.norm_squared() - phid * phid * e.dot(r) - qd * qd * (e.dot(&d2) + l1 * l1 + l * l2);
    (c, ed)
}

/// The point of a leg from its joint `c`, arm `r`, coordinate `q`, distal point and rate and
/// distance: the one place `A_i`, `B_ii` and the scale are written.
// The eight numbers are the leg's state in the module's table, named as there.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn point(c: Vec2, r: Vec2, q: f64, d: Vec2, d1: Vec2, l: f64, l1: f64, d1_norm: f64) -> LegPoint {
    let e = c - d;
    LegPoint {
        actuated: q,
        platform_joint: c,
        distal: d,
        link: e,
        distance: l,
        distal_rate: d1,
        a_row: type2_row(&e, &r),
        b: -(e.dot(&d1) + l * l1),
        b_scale: l * (d1_norm + l1.abs()),
        rpr_row: None,
    }
}

impl Leg {
    /// Check and normalise a leg: every number finite and within [`crate::domain`], link
    /// lengths positive, a non-zero rail direction (normalised here), `working_mode` `±1`
    /// (`+1` for an RPR leg), `min < max` (an RPR leg's `min ≥ 0`; an RRR leg's range at
    /// most `2π` wide). `index` names the leg in errors (`legs[i].…`).
    pub fn new(
        kind: LegKind,
        base: Vec2,
        platform: Vec2,
        working_mode: i8,
        range: JointRange,
        index: usize,
    ) -> Result<Self, ModelError> {
        let name = |field: &str| format!("legs[{index}].{field}");
        for (field, v) in [
            ("base.x", base.x),
            ("base.y", base.y),
            ("platform.x", platform.x),
            ("platform.y", platform.y),
            ("range.min", range.min),
            ("range.max", range.max),
        ] {
            crate::domain::model_finite(|| name(field), v)?;
        }
        let kind = match kind {
            LegKind::Rpr => LegKind::Rpr,
            LegKind::Rrr {
                proximal_length,
                distal_length,
            } => {
                crate::domain::model_positive(|| name("proximal_length"), proximal_length)?;
                crate::domain::model_positive(|| name("distal_length"), distal_length)?;
                kind
            }
            LegKind::Prr {
                rail_direction,
                distal_length,
            } => {
                crate::domain::model_finite(|| name("rail_direction.x"), rail_direction.x)?;
                crate::domain::model_finite(|| name("rail_direction.y"), rail_direction.y)?;
                crate::domain::model_positive(|| name("rail_direction"), rail_direction.norm())?;
                crate::domain::model_positive(|| name("distal_length"), distal_length)?;
                // A direction already of unit length to rounding is kept as it is, so that
                // checking a checked leg again changes nothing (dividing by a norm of 1 ± ε
                // would move its last bits).
                let n = rail_direction.norm();
                LegKind::Prr {
                    rail_direction: if (n - 1.0).abs() <= 4.0 * f64::EPSILON {
                        rail_direction
                    } else {
                        rail_direction / n
                    },
                    distal_length,
                }
            }
        };
        let mode_ok = match kind {
            LegKind::Rpr => working_mode == 1,
            _ => working_mode == 1 || working_mode == -1,
        };
        if !mode_ok {
            return Err(ModelError::InvalidWorkingMode {
                leg: index,
                kind: kind.name(),
                value: working_mode as i64,
            });
        }
        let width_ok = match kind {
            LegKind::Rrr { .. } => range.max - range.min <= TAU,
            _ => true,
        };
        let min_ok = !matches!(kind, LegKind::Rpr) || range.min >= 0.0;
        if !(range.min < range.max && width_ok && min_ok) {
            return Err(ModelError::InvalidRange {
                leg: index,
                kind: kind.name(),
                min: range.min,
                max: range.max,
            });
        }
        Ok(Self {
            kind,
            base,
            platform,
            working_mode,
            range,
        })
    }

    /// The distal point `D_i(q)`, its derivatives `D_i'`, `D_i''`, and the distance
    /// `(ℓ_i, ℓ_i', ℓ_i'')` at actuated coordinate `q` (the [module](self)'s table).
    #[inline]
    pub fn distal(&self, q: f64) -> (Vec2, Vec2, Vec2, [f64; 3]) {
        let (d, d1) = match self.kind {
            LegKind::Rpr => (self.base, Vec2::zeros()),
            LegKind::Rrr {
                proximal_length: a, ..
            } => {
                let (s, c) = sin_cos(q);
                let u = Vec2::new(c, s);
                (self.base + a * u, a * perp(&u))
            }
            LegKind::Prr {
                rail_direction: d, ..
            } => (self.base + q * d, d),
        };
        self.distal_from(q, d, d1)
    }

    /// [`Self::distal`] given `D_i` and `D_i'` (a [`LegPoint`]'s, no sine or cosine): `D_i''`
    /// is `perp(D_i')` for an RRR leg (`D' = a perp(u)`, `D'' = −a u`), 0 otherwise.
    #[inline]
    pub(crate) fn distal_from(&self, q: f64, d: Vec2, d1: Vec2) -> (Vec2, Vec2, Vec2, [f64; 3]) {
        match self.kind {
            LegKind::Rpr => (d, d1, Vec2::zeros(), [q, 1.0, 0.0]),
            LegKind::Rrr {
                distal_length: b, ..
            } => (d, d1, perp(&d1), [b, 0.0, 0.0]),
            LegKind::Prr {
                distal_length: b, ..
            } => (d, d1, Vec2::zeros(), [b, 0.0, 0.0]),
        }
    }

    /// The leg's kinematics at `pose` with actuated coordinate `q` (no check: the loop
    /// equation need not hold; [`LegPoint::residual`] tells by how much it does not).
    #[inline]
    pub fn at(&self, pose: &Pose, q: f64) -> LegPoint {
        self.at_with(pose, sin_cos(pose[2]), q)
    }

    /// [`Self::at`] given `(sin φ, cos φ)` (computed once for the three legs).
    #[inline]
    pub(crate) fn at_with(&self, pose: &Pose, sc: (f64, f64), q: f64) -> LegPoint {
        let (c, r) = platform_joint(pose, sc, &self.platform);
        let (d, d1, _, [l, l1, _]) = self.distal(q);
        point(c, r, q, d, d1, l, l1, self.distal_rate_norm())
    }

    /// `|D_i'|`: 0 (RPR), `a_i` (RRR), 1 (PRR).
    #[inline]
    fn distal_rate_norm(&self) -> f64 {
        match self.kind {
            LegKind::Rpr => 0.0,
            LegKind::Rrr {
                proximal_length, ..
            } => proximal_length,
            LegKind::Prr { .. } => 1.0,
        }
    }

    /// The velocity product `c_i` of the [module](self) at `(pose, velocity)` and actuated
    /// coordinate `q`, rate `qd`: `q̈_i = J_i·ẍ − c_i/B_ii`.
    #[inline]
    pub fn velocity_product(&self, pose: &Pose, velocity: &Vec3, q: f64, qd: f64) -> f64 {
        let (c, r) = platform_joint(pose, sin_cos(pose[2]), &self.platform);
        let distal = self.distal(q);
        velocity_product_of(&(c - distal.0), &r, &distal, velocity, qd).0
    }

    /// The inverse kinematics of this leg: the actuated coordinate that puts its platform
    /// joint at `c` (base frame) in working mode `mode` (`±1`; ignored by an RPR leg). An
    /// RRR angle is wrapped to `(−π, π]`. `min_length` is the smallest distance from the
    /// base joint an RPR leg may have (its direction is undefined below).
    ///
    /// Errors: [`KinematicsError::InvalidSettings`] for a `mode` other than `±1`;
    /// [`KinematicsError::DegenerateLeg`] for an RPR leg of zero length or an RRR
    /// leg whose platform joint is on its base joint; [`KinematicsError::Unreachable`] where
    /// the leg cannot reach `c` at all (an RRR leg's annulus `|a−b| ≤ |C−B| ≤ a+b`, a PRR
    /// leg's strip `|C−B − ((C−B)·d)d| ≤ b`).
    pub fn inverse(
        &self,
        leg: usize,
        c: &Vec2,
        mode: i8,
        min_length: f64,
    ) -> Result<f64, KinematicsError> {
        // The arm does not change the actuated coordinate: any will do.
        Ok(self
            .inverse_point(leg, c, &Vec2::zeros(), mode, min_length)?
            .actuated)
    }

    /// [`Self::inverse`] with the whole [`LegPoint`] at the solution, given the platform
    /// joint `c` and its arm `r = R(φ)·P_i`: the fused inverse kinematics and Jacobian rows
    /// (one square root per leg, and for an RRR leg one more and an `atan2`; no sine or cosine
    /// of the solved angle).
    #[inline(always)]
    pub fn inverse_point(
        &self,
        leg: usize,
        c: &Vec2,
        r: &Vec2,
        mode: i8,
        min_length: f64,
    ) -> Result<LegPoint, KinematicsError> {
        self.inverse_point_with::<true>(leg, c, r, mode, min_length)
    }

    /// [`Self::inverse_point`]; without `ANGLE` an RRR leg's [`LegPoint::actuated`] is left
    /// `NaN` (its `atan2` skipped: the dynamics needs the elbow, not the angle's value).
    #[inline(always)]
    pub(crate) fn inverse_point_with<const ANGLE: bool>(
        &self,
        leg: usize,
        c: &Vec2,
        r: &Vec2,
        mode: i8,
        min_length: f64,
    ) -> Result<LegPoint, KinematicsError> {
        if mode != 1 && mode != -1 {
            return Err(KinematicsError::InvalidSettings {
                setting: "mode",
                reason: format!(
                    "the working mode of leg {} must be +1 or -1, got {mode}",
                    leg + 1
                ),
            });
        }
        let g = c - self.base;
        let m = f64::from(mode);
        match self.kind {
            LegKind::Rpr => {
                let row = rpr_row_of(&g, r);
                let q = row.length;
                if q > min_length {
                    Ok(LegPoint {
                        rpr_row: Some(row.row()),
                        ..point(*c, *r, q, self.base, Vec2::zeros(), q, 1.0, 0.0)
                    })
                } else {
                    Err(KinematicsError::DegenerateLeg { leg, length: q })
                }
            }
            LegKind::Rrr {
                proximal_length: a,
                distal_length: b,
            } => {
                let dist = g.norm();
                if !(dist > min_length) {
                    return Err(KinematicsError::DegenerateLeg { leg, length: dist });
                }
                // One division: 1/(a·|g|) gives cos β and ĝ = g/|g| = g·a/(a·|g|).
                let inv = 1.0 / (a * dist);
                let cos_beta = 0.5 * (a * a + dist * dist - b * b) * inv;
                if !(cos_beta.abs() <= 1.0) {
                    return Err(KinematicsError::Unreachable {
                        leg,
                        kind: "RRR",
                        distance: dist,
                        reach: [(a - b).abs(), a + b],
                    });
                }
                // u = R(−m β)·ĝ, the proximal link's direction, without its angle's sine.
                let sin_beta = ((1.0 - cos_beta) * (1.0 + cos_beta)).sqrt();
                let gh = g * (a * inv);
                let u = cos_beta * gh - (m * sin_beta) * perp(&gh);
                let theta = if ANGLE { atan2(u.y, u.x) } else { f64::NAN };
                Ok(point(
                    *c,
                    *r,
                    theta,
                    self.base + a * u,
                    a * perp(&u),
                    b,
                    0.0,
                    a,
                ))
            }
            LegKind::Prr {
                rail_direction: d,
                distal_length: b,
            } => {
                let t = g.dot(&d);
                let off = perp(&d).dot(&g);
                let disc = (b - off.abs()) * (b + off.abs());
                if !(disc >= 0.0) {
                    return Err(KinematicsError::Unreachable {
                        leg,
                        kind: "PRR",
                        distance: off.abs(),
                        reach: [0.0, b],
                    });
                }
                let s = t - m * disc.sqrt();
                Ok(point(*c, *r, s, self.base + s * d, d, b, 0.0, 1.0))
            }
        }
    }

    /// Whether actuated coordinate `q` is inside [`Self::range`] (an RRR angle read on the
    /// circle: `q − min` wrapped to `[0, 2π)` is at most `max − min`).
    #[inline]
    pub fn within_range(&self, q: f64) -> bool {
        match self.kind {
            LegKind::Rrr { .. } => {
                let w = self.range.max - self.range.min;
                w >= TAU - 1e-12 || (q - self.range.min).rem_euclid(TAU) <= w
            }
            _ => q >= self.range.min && q <= self.range.max,
        }
    }

    /// The constant-orientation reach of the leg's platform joint when its range is no limit,
    /// as an annulus `[inner, outer]` about the base joint: `Some` for an RRR leg
    /// (`[|a−b|, a+b]`, when its range is the whole circle) and an RPR leg (its stroke);
    /// `None` for a PRR leg (a strip along the rail) or an RRR leg with limited angles.
    pub fn annulus(&self) -> Option<(f64, f64)> {
        match self.kind {
            LegKind::Rpr => Some((self.range.min, self.range.max)),
            LegKind::Rrr {
                proximal_length: a,
                distal_length: b,
            } if self.range.max - self.range.min >= TAU - 1e-12 => Some(((a - b).abs(), a + b)),
            _ => None,
        }
    }

    /// The default range of a kind: an RPR leg's `[0, 10⁶]` (no limit in practice), an RRR
    /// leg's `[−π, π]` (every angle), a PRR leg's `[−10⁶, 10⁶]`.
    pub fn unlimited(kind: &LegKind) -> JointRange {
        match kind {
            LegKind::Rpr => JointRange { min: 0.0, max: 1e6 },
            LegKind::Rrr { .. } => JointRange { min: -PI, max: PI },
            LegKind::Prr { .. } => JointRange {
                min: -1e6,
                max: 1e6,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn legs() -> [Leg; 3] {
        let r = JointRange { min: -PI, max: PI };
        [
            Leg::new(
                LegKind::Rpr,
                Vec2::new(0.0, 0.0),
                Vec2::new(1.0, -4.0),
                1,
                JointRange {
                    min: 0.0,
                    max: 100.0,
                },
                0,
            )
            .unwrap(),
            Leg::new(
                LegKind::Rrr {
                    proximal_length: 30.0,
                    distal_length: 25.0,
                },
                Vec2::new(80.0, 10.0),
                Vec2::new(6.0, 3.0),
                -1,
                r,
                1,
            )
            .unwrap(),
            Leg::new(
                LegKind::Prr {
                    rail_direction: Vec2::new(3.0, 4.0),
                    distal_length: 35.0,
                },
                Vec2::new(30.0, 70.0),
                Vec2::new(-5.0, 2.0),
                1,
                JointRange {
                    min: -100.0,
                    max: 100.0,
                },
                2,
            )
            .unwrap(),
        ]
    }

    /// The inverse kinematics closes the loop in the asked working mode, and every row of the
    /// kernel matches central differences of the inverse kinematics (an independent route:
    /// the rows come from differentiating the loop equation, the differences from solving it).
    #[test]
    fn rows_match_finite_differences_of_the_inverse_kinematics() {
        let pose = Pose::new(48.0, 36.0, 0.3);
        let v = Vec3::new(1.3, -0.7, 0.4);
        let acc = Vec3::new(-2.0, 0.9, 0.6);
        for (i, leg) in legs().iter().enumerate() {
            for mode in [1i8, -1] {
                if matches!(leg.kind, LegKind::Rpr) && mode < 0 {
                    continue;
                }
                let ik = |x: &Pose| {
                    let (c, _) = platform_joint(x, sin_cos(x[2]), &leg.platform);
                    leg.inverse(i, &c, mode, 1e-10).unwrap()
                };
                let q = ik(&pose);
                let p = leg.at(&pose, q);
                assert!(p.residual().abs() < 1e-12, "leg {i}: {}", p.residual());
                assert_eq!(
                    p.working_mode(1e-9),
                    if matches!(leg.kind, LegKind::Rpr) {
                        1
                    } else {
                        mode
                    }
                );
                let h = 1e-6;
                for k in 0..3 {
                    let mut e = Pose::zeros();
                    e[k] = h;
                    let (qp, qm) = (ik(&(pose + e)), ik(&(pose - e)));
                    let fd = wrap_angle(qp - qm) / (2.0 * h);
                    assert!(
                        (p.jacobian_row().unwrap()[k] - fd).abs() < 1e-7,
                        "leg {i} col {k}"
                    );
                }
                // Accelerations along x(t) = x + t v + t²/2 a.
                let at = |t: f64| ik(&(pose + t * v + 0.5 * t * t * acc));
                let h = 1e-4;
                let (q1, q0, qm) = (at(h), at(0.0), at(-h));
                let qd_fd = wrap_angle(q1 - qm) / (2.0 * h);
                let qdd_fd = (wrap_angle(q1 - q0) - wrap_angle(q0 - qm)) / (h * h);
                let qd = p.jacobian_row().unwrap().dot(&v);
                assert!((qd - qd_fd).abs() < 1e-7, "leg {i}: {qd} vs {qd_fd}");
                let qdd = p.jacobian_row().unwrap().dot(&acc)
                    - leg.velocity_product(&pose, &v, q, qd) / p.b;
                assert!((qdd - qdd_fd).abs() < 1e-5, "leg {i}: {qdd} vs {qdd_fd}");
                let t1 = p.type1_measure();
                assert!(t1.abs() <= 1.0 + 1e-15 && t1.abs() > 1e-3);
            }
        }
    }

    /// An RRR leg's measure is the sine of its elbow angle; a PRR leg's the cosine of its
    /// link's angle to the rail; both vanish at the singular configurations.
    #[test]
    fn type1_measure_is_the_elbow_sine_and_the_rail_cosine() {
        let [_, rrr, prr] = legs();
        let pose = Pose::new(48.0, 36.0, 0.3);
        let (c, _) = platform_joint(&pose, sin_cos(pose[2]), &rrr.platform);
        let q = rrr.inverse(1, &c, 1, 1e-10).unwrap();
        let p = rrr.at(&pose, q);
        let u = Vec2::new(q.cos(), q.sin());
        let e = p.link / p.link.norm();
        assert!((p.type1_measure() - (u.x * e.y - u.y * e.x)).abs() < 1e-14);
        // Stretched: the platform joint at distance a + b.
        let far = rrr.base + 55.0 * Vec2::new(0.6, 0.8);
        let q = rrr.inverse(1, &far, 1, 1e-10).unwrap();
        let x = Pose::new(far.x - rrr.platform.x, far.y - rrr.platform.y, 0.0);
        assert!(rrr.at(&x, q).type1_measure().abs() < 1e-7);
        let (c, _) = platform_joint(&pose, sin_cos(pose[2]), &prr.platform);
        let s = prr.inverse(2, &c, -1, 1e-10).unwrap();
        let p = prr.at(&pose, s);
        let d = Vec2::new(0.6, 0.8);
        assert!((p.type1_measure() - p.link.dot(&d) / 35.0).abs() < 1e-14);
        assert!(p.type1_measure() < 0.0);
    }

    #[test]
    fn out_of_reach_and_bad_legs_are_typed_errors() {
        let [_, rrr, prr] = legs();
        let far = rrr.base + Vec2::new(60.0, 0.0);
        assert!(matches!(
            rrr.inverse(1, &far, 1, 1e-10),
            Err(KinematicsError::Unreachable { leg: 1, .. })
        ));
        let off = prr.base + 36.0 * perp(&Vec2::new(0.6, 0.8));
        assert!(matches!(
            prr.inverse(2, &off, 1, 1e-10),
            Err(KinematicsError::Unreachable { leg: 2, .. })
        ));
        let r = JointRange { min: -PI, max: PI };
        let bad = Leg::new(
            LegKind::Rrr {
                proximal_length: -1.0,
                distal_length: 1.0,
            },
            Vec2::zeros(),
            Vec2::zeros(),
            1,
            r,
            2,
        );
        assert!(
            bad.unwrap_err()
                .to_string()
                .contains("legs[2].proximal_length")
        );
        let bad = Leg::new(LegKind::Rpr, Vec2::zeros(), Vec2::zeros(), -1, r, 0);
        assert!(matches!(
            bad,
            Err(ModelError::InvalidWorkingMode { leg: 0, .. })
        ));
        let bad = Leg::new(
            LegKind::Prr {
                rail_direction: Vec2::zeros(),
                distal_length: 1.0,
            },
            Vec2::zeros(),
            Vec2::zeros(),
            1,
            r,
            1,
        );
        assert!(
            bad.unwrap_err()
                .to_string()
                .contains("legs[1].rail_direction")
        );
    }

    #[test]
    fn ranges_of_angles_are_read_on_the_circle() {
        let [_, mut rrr, _] = legs();
        rrr.range = JointRange { min: 3.0, max: 3.5 };
        assert!(rrr.within_range(-3.0)); // −3 + 2π = 3.28
        assert!(!rrr.within_range(0.0));
        assert!(rrr.annulus().is_none());
        rrr.range = JointRange { min: -PI, max: PI };
        assert_eq!(rrr.annulus(), Some((5.0, 55.0)));
    }
}
