//! The planar 3-DOF parallel family — 3-RPR, 3-RRR, 3-PRR and robots that mix their legs —
//! on the leg kernel ([`crate::leg`]): inverse kinematics per working mode, the
//! Gosselin–Angeles Jacobians `A ẋ + B q̇ = 0` and `J = ∂q/∂x = −B⁻¹A`, the direct kinematics
//! and every assembly mode, type-1 and type-2 singularities, the constant-orientation
//! workspace and its maps (docs/model.md §11).
//!
//! The direct kinematics of every member is the 3-RPR's with **moved anchors**: at given
//! actuated coordinates `q`, leg `i` holds its platform joint at the distance `ℓ_i(q_i)`
//! from its distal point `D_i(q_i)`, which is what a 3-RPR leg does from its base joint. So
//! [`Mechanism::equivalent_rpr`] builds that 3-RPR (base joints `D_i`, leg lengths `ℓ_i`) and
//! its sextic ([`crate::modes`]) gives every assembly mode; each mode is then described in
//! the member's own terms (working modes, `det A`'s sign, the type-1 measures).
//!
//! ```
//! use rpr3_core::family::Mechanism;
//! use rpr3_core::Pose;
//! let rrr = Mechanism::reference_rrr();
//! let x = rrr.home_pose() + Pose::new(2.0, -1.0, 0.1);
//! let theta = rrr.inverse_kinematics(&x)?;            // the base angles, the file's working modes
//! let modes = rrr.assembly_modes(&theta)?;             // every pose with these angles
//! assert!(modes.iter().any(|m| (m.pose - x).norm() < 1e-9 && m.working_modes == [1, 1, 1]));
//! let j = rrr.jacobian(&x)?;                           // ∂θ/∂x
//! let h = 1e-6;
//! let fd = (rrr.inverse_kinematics(&(x + Pose::new(h, 0.0, 0.0)))?
//!     - rrr.inverse_kinematics(&(x - Pose::new(h, 0.0, 0.0)))?) / (2.0 * h);
//! assert!((j.column(0) - fd).norm() < 1e-7);
//! # Ok::<(), rpr3_core::KinematicsError>(())
//! ```

use crate::error::{KinematicsError, ModelError};
use crate::kinematics::{DirectSolution, NewtonSettings, check_finite, pose_distance};
use crate::leg::{JointRange, Leg, LegKind, LegPoint, TYPE1_SINGULAR_MEASURE};
use crate::math::{Mat3, Pose, Vec2, Vec3, centroid, sin_cos, wrap_angle};
use crate::modes::changes::{
    CONTINUATION_MEASURE, ModeChangeSettings, ModeChanges, ModeSearch, search_mode_changes,
};
use crate::robot::{Robot, RobotDescription, Stroke};
use crate::singularity::{LocusGrid, singular_values3};
use crate::workspace::{ConstantOrientationWorkspace, OrientationIntervals, Progress};
use std::f64::consts::{PI, TAU};

mod dynamics;
mod kkt;
mod simulate;
pub use dynamics::{FamilyDynamics, MechanismInertia};
pub use simulate::{FamilySimulationFailure, FamilyTrajectory};

/// A member of the planar 3-DOF parallel family: three legs of any kinds ([`Leg`]) holding
/// one platform. Validated once by [`Mechanism::new`]; immutable.
#[derive(Debug, Clone, PartialEq)]
pub struct Mechanism {
    legs: [Leg; 3],
    length_scale: f64,
    platform_radius: f64,
    home: Pose,
    inertia: MechanismInertia,
}

/// A leg's actuated coordinate outside its range.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("leg {} ({kind}) {what} {value} is outside its range [{min}, {max}]", .leg + 1)]
pub struct LimitViolation {
    /// The leg (0-based; the message counts from 1).
    pub leg: usize,
    /// Its kind.
    pub kind: &'static str,
    /// What its coordinate is (`length`, `angle`, `slider position`).
    pub what: &'static str,
    /// The value.
    pub value: f64,
    /// Its range's lower bound.
    pub min: f64,
    /// Its range's upper bound.
    pub max: f64,
}

/// One assembly mode of a member: a pose realising the actuated coordinates, with what tells
/// it from the others.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FamilyMode {
    /// The pose, `φ` wrapped to `(−π, π]`.
    pub pose: Pose,
    /// The largest loop residual `| |e_i| − ℓ_i |` (at most `1e-12·L` after the polish).
    pub residual: f64,
    /// Each leg's working mode at this pose (the sign of `−B_ii`; 0 where the leg is type-1
    /// singular, its measure below `1e-10`).
    pub working_modes: [i8; 3],
    /// The branch: the sign of `det A` (0 where the type-2 measure is below `1e-10`).
    pub branch: i8,
    /// The type-2 measure at the pose ([`Mechanism::type2_measure`]).
    pub type2_measure: f64,
    /// Each leg's type-1 measure ([`LegPoint::type1_measure`]).
    pub type1_measures: Vec3,
}

/// Maps over a grid at one orientation: node `(i, j)` (x index `i`, y index `j`) is at
/// `index(i, j) = j·nx + i`. A node is `reachable` where every leg reaches its platform joint
/// in its working mode, `inside` where, besides, every actuated coordinate is within its
/// range; the measures are 0 where a node is not reachable.
#[derive(Debug, Clone, PartialEq)]
pub struct FamilyMap {
    /// The grid.
    pub grid: LocusGrid,
    /// The orientation.
    pub phi: f64,
    /// Whether each leg reaches its joint at the node.
    pub reachable: Vec<bool>,
    /// Whether the node is reachable and within every range.
    pub inside: Vec<bool>,
    /// The type-2 measure ([`Mechanism::type2_measure`]).
    pub type2: Vec<f64>,
    /// The smallest `|type-1 measure|` of the three legs.
    pub type1: Vec<f64>,
    /// `σ_min/σ_max` of the unit-free `A` ([`Mechanism::conditioning`]).
    pub conditioning: Vec<f64>,
}

impl FamilyMap {
    /// The node `(i, j)`'s index.
    pub fn index(&self, i: usize, j: usize) -> usize {
        j * self.grid.nx + i
    }
    /// The x of column `i`.
    pub fn x(&self, i: usize) -> f64 {
        self.grid.x.0 + (self.grid.x.1 - self.grid.x.0) * i as f64 / (self.grid.nx - 1) as f64
    }
    /// The y of row `j`.
    pub fn y(&self, j: usize) -> f64 {
        self.grid.y.0 + (self.grid.y.1 - self.grid.y.0) * j as f64 / (self.grid.ny - 1) as f64
    }
    /// The area the `inside` nodes cover (each node its cell).
    pub fn inside_area(&self) -> f64 {
        self.cell_area() * self.inside.iter().filter(|&&b| b).count() as f64
    }
    /// The area of the nodes inside and at least `threshold` from both kinds of singularity.
    pub fn singularity_free_area(&self, threshold: f64) -> f64 {
        let n = (0..self.inside.len())
            .filter(|&k| self.inside[k] && self.type2[k] >= threshold && self.type1[k] >= threshold)
            .count();
        self.cell_area() * n as f64
    }
    fn cell_area(&self) -> f64 {
        let g = &self.grid;
        (g.x.1 - g.x.0) / (g.nx - 1) as f64 * (g.y.1 - g.y.0) / (g.ny - 1) as f64
    }
}

impl Mechanism {
    /// Check a member: each leg valid ([`Leg::new`]'s rules, re-checked here), distinct base
    /// joints and distinct platform joints.
    pub fn new(legs: [Leg; 3]) -> Result<Self, ModelError> {
        let legs: [Leg; 3] = {
            let mut out = legs;
            for (i, l) in legs.iter().enumerate() {
                out[i] = Leg::new(l.kind, l.base, l.platform, l.working_mode, l.range, i)?;
            }
            out
        };
        let base: [Vec2; 3] = std::array::from_fn(|i| legs[i].base);
        let platform: [Vec2; 3] = std::array::from_fn(|i| legs[i].platform);
        let base_diameter = crate::robot::check_anchors("base", &base)?;
        let platform_diameter = crate::robot::check_anchors("platform", &platform)?;
        let pc = centroid(&platform);
        let platform_radius = crate::math::rms_radius(&platform);
        let home = home_pose(&legs, pc);
        let inertia = MechanismInertia::default_for(&legs);
        Ok(Self {
            legs,
            length_scale: base_diameter.max(platform_diameter),
            platform_radius,
            home,
            inertia,
        })
    }

    /// The 3-RPR `robot` as a member of the family: its anchors, strokes as ranges.
    pub fn from_robot(robot: &Robot) -> Self {
        let legs = std::array::from_fn(|i| Leg {
            kind: LegKind::Rpr,
            base: robot.base()[i],
            platform: robot.platform()[i],
            working_mode: 1,
            range: JointRange {
                min: robot.strokes()[i].min,
                max: robot.strokes()[i].max,
            },
        });
        Self::new(legs)
            .and_then(|m| m.with_inertia(MechanismInertia::of_robot(robot)))
            .expect("a valid robot is a valid member")
    }

    /// A 3-RRR on the reference design's footprint (docs/model.md §11): the reference base
    /// (side 100) and platform (side 10), proximal links 40, distal links 35, every working
    /// mode `+1`, angles unlimited.
    pub fn reference_rrr() -> Self {
        let d = RobotDescription::reference();
        let legs = std::array::from_fn(|i| Leg {
            kind: LegKind::Rrr {
                proximal_length: 40.0,
                distal_length: 35.0,
            },
            base: d.base[i],
            platform: d.platform[i],
            working_mode: 1,
            range: JointRange { min: -PI, max: PI },
        });
        Self::new(legs).expect("the reference 3-RRR is valid")
    }

    /// A 3-PRR on the reference design's footprint (docs/model.md §11): rails through the
    /// reference base joints along the base triangle's sides (leg `i`'s towards joint `i+1`),
    /// sliders in `[0, 100]`, distal links 40, every working mode `+1`.
    pub fn reference_prr() -> Self {
        let d = RobotDescription::reference();
        let legs = std::array::from_fn(|i| Leg {
            kind: LegKind::Prr {
                rail_direction: d.base[(i + 1) % 3] - d.base[i],
                distal_length: 40.0,
            },
            base: d.base[i],
            platform: d.platform[i],
            working_mode: 1,
            range: JointRange {
                min: 0.0,
                max: 100.0,
            },
        });
        Self::new(legs).expect("the reference 3-PRR is valid")
    }

    /// The legs.
    #[inline]
    pub fn legs(&self) -> &[Leg; 3] {
        &self.legs
    }
    /// The legs' kinds.
    pub fn kinds(&self) -> [LegKind; 3] {
        self.legs.map(|l| l.kind)
    }
    /// The architecture's name: `3-RPR`, `3-RRR`, `3-PRR` when the legs agree, else the legs
    /// in order, e.g. `RPR-RRR-PRR`.
    pub fn architecture(&self) -> String {
        let [a, b, c] = self.legs.map(|l| l.kind.name());
        if a == b && b == c {
            format!("3-{a}")
        } else {
            format!("{a}-{b}-{c}")
        }
    }
    /// The largest anchor-to-anchor distance of the base or the platform joints.
    #[inline]
    pub fn length_scale(&self) -> f64 {
        self.length_scale
    }
    /// The RMS distance of the platform joints from their centroid (the unit-free measures
    /// divide `A`'s angular column by it).
    #[inline]
    pub fn platform_radius(&self) -> f64 {
        self.platform_radius
    }
    /// The home pose: `φ = 0`, the platform joints' centroid over the centroid of the legs'
    /// mid-range platform-joint positions (for an RPR or RRR leg its base joint; for a PRR
    /// leg the rail's mid-range point), so that a symmetric design starts centred.
    #[inline]
    pub fn home_pose(&self) -> Pose {
        self.home
    }
    /// The distance below which a leg counts as degenerate:
    /// [`crate::leg::DEGENERATE_LENGTH_RATIO`]` · L`.
    #[inline]
    pub fn min_leg_length(&self) -> f64 {
        crate::leg::DEGENERATE_LENGTH_RATIO * self.length_scale
    }

    /// The actuated coordinates at `pose` in the legs' working modes (an RPR leg's length, an
    /// RRR leg's base angle in `(−π, π]`, a PRR leg's slider position). Ranges are not
    /// checked here ([`Self::check_limits`]).
    ///
    /// Errors: [`KinematicsError::NonFinite`]/[`KinematicsError::OutOfDomain`] for a bad
    /// pose, [`KinematicsError::Unreachable`] where a leg cannot reach its joint,
    /// [`KinematicsError::DegenerateLeg`] where a joint sits on its base joint.
    pub fn inverse_kinematics(&self, pose: &Pose) -> Result<Vec3, KinematicsError> {
        let p = self.points(pose)?;
        Ok(Vec3::new(p[0].actuated, p[1].actuated, p[2].actuated))
    }

    /// [`Self::inverse_kinematics`] in the working modes `modes` (`±1` per leg) instead of
    /// the legs' own.
    pub fn inverse_kinematics_in(
        &self,
        pose: &Pose,
        modes: [i8; 3],
    ) -> Result<Vec3, KinematicsError> {
        let p = self.points_in(pose, modes)?;
        Ok(Vec3::new(p[0].actuated, p[1].actuated, p[2].actuated))
    }

    /// Every leg's [`LegPoint`] at the inverse kinematics of `pose` (the legs' working
    /// modes): the actuated coordinates and the Jacobian rows together, one pass.
    #[inline]
    pub fn points(&self, pose: &Pose) -> Result<[LegPoint; 3], KinematicsError> {
        self.points_in(pose, self.legs.map(|l| l.working_mode))
    }

    /// [`Self::points`] in the working modes `modes`.
    #[inline(always)]
    pub fn points_in(&self, pose: &Pose, modes: [i8; 3]) -> Result<[LegPoint; 3], KinematicsError> {
        self.points_with::<true>(pose, modes)
    }

    /// [`Self::points_in`]; without `ANGLE` an RRR leg's actuated angle is left `NaN`
    /// ([`Leg::inverse_point_with`]).
    #[inline(always)]
    pub(crate) fn points_with<const ANGLE: bool>(
        &self,
        pose: &Pose,
        modes: [i8; 3],
    ) -> Result<[LegPoint; 3], KinematicsError> {
        check_finite("pose", pose)?;
        let sc = sin_cos(pose[2]);
        let min = self.min_leg_length();
        let mut out = [LegPoint::default(); 3];
        for i in 0..3 {
            let (c, r) = crate::leg::platform_joint(pose, sc, &self.legs[i].platform);
            out[i] = self.legs[i].inverse_point_with::<ANGLE>(i, &c, &r, modes[i], min)?;
        }
        Ok(out)
    }

    /// Every leg's [`LegPoint`] at `pose` and actuated coordinates `q` (the loop equations
    /// need not hold: the points' residuals tell).
    pub fn points_at(&self, pose: &Pose, q: &Vec3) -> Result<[LegPoint; 3], KinematicsError> {
        check_finite("pose", pose)?;
        check_finite("q", q)?;
        let sc = sin_cos(pose[2]);
        Ok(std::array::from_fn(|i| {
            self.legs[i].at_with(pose, sc, q[i])
        }))
    }

    /// The Gosselin–Angeles Jacobians at `pose` (inverse kinematics in the legs' working
    /// modes): `A` (rows `A_i = (e_i, e_i·perp(r_i))`) and the diagonal of `B`, so that
    /// `A ẋ + B q̇ = 0`.
    pub fn jacobians(&self, pose: &Pose) -> Result<(Mat3, Vec3), KinematicsError> {
        let p = self.points(pose)?;
        Ok((a_matrix(&p), Vec3::new(p[0].b, p[1].b, p[2].b)))
    }

    /// `J = ∂q/∂x = −B⁻¹A` at `pose` (the legs' working modes), so `q̇ = J ẋ`.
    ///
    /// Errors: as [`Self::inverse_kinematics`], and [`KinematicsError::LegSingular`] where a
    /// leg is at its type-1 singularity (its row's `B_ii` vanishes).
    pub fn jacobian(&self, pose: &Pose) -> Result<Mat3, KinematicsError> {
        Ok(self.actuated_and_jacobian(pose)?.1)
    }

    /// The actuated coordinates and `J` together (the fused hot path).
    #[inline]
    pub fn actuated_and_jacobian(&self, pose: &Pose) -> Result<(Vec3, Mat3), KinematicsError> {
        let p = self.points(pose)?;
        jacobian_of(&p)
    }

    /// The actuated rates `q̇ = J ẋ` at `pose`.
    pub fn actuated_rates(&self, pose: &Pose, velocity: &Vec3) -> Result<Vec3, KinematicsError> {
        check_finite("velocity", velocity)?;
        Ok(self.jacobian(pose)? * velocity)
    }

    /// The actuated accelerations `q̈ = J ẍ − B⁻¹c` at `(pose, velocity)` for the platform
    /// acceleration `acceleration` (`c` the legs' velocity products, [`Leg::velocity_product`]).
    pub fn actuated_accelerations(
        &self,
        pose: &Pose,
        velocity: &Vec3,
        acceleration: &Vec3,
    ) -> Result<Vec3, KinematicsError> {
        check_finite("velocity", velocity)?;
        check_finite("acceleration", acceleration)?;
        let p = self.points(pose)?;
        let (q, j) = jacobian_of(&p)?;
        let qd = j * velocity;
        Ok(Vec3::from_fn(|i, _| {
            j.row(i).transpose().dot(acceleration)
                - self.legs[i].velocity_product(pose, velocity, q[i], qd[i]) / p[i].b
        }))
    }

    /// The legs' type-1 measures at `pose` (the legs' working modes), each in `[−1, 1]`, its
    /// sign the working mode ([`LegPoint::type1_measure`]).
    pub fn type1_measures(&self, pose: &Pose) -> Result<Vec3, KinematicsError> {
        let p = self.points(pose)?;
        Ok(Vec3::from_fn(|i, _| p[i].type1_measure()))
    }

    /// The type-2 measure at `pose` (the legs' working modes): Hadamard's ratio
    /// `|det Â| / Π‖row_i(Â)‖` of `Â = diag(1/|e_i|)·A·diag(1, 1, 1/ℓ)` (`ℓ` the
    /// [`Self::platform_radius`]), in `[0, 1]`, 0 where `det A = 0`. For an RPR leg its row
    /// is `J_A`'s, so on a 3-RPR this is [`Robot::singularity_measure`].
    pub fn type2_measure(&self, pose: &Pose) -> Result<f64, KinematicsError> {
        Ok(self.type2_of(&self.points(pose)?))
    }

    /// `σ_min/σ_max` of the unit-free `Â` of [`Self::type2_measure`] at `pose` (the 3-RPR's
    /// [`Robot::conditioning`] on an all-RPR member).
    pub fn conditioning(&self, pose: &Pose) -> Result<f64, KinematicsError> {
        let a = self.unit_free_a(&self.points(pose)?);
        let sv = singular_values3(&a);
        Ok(if sv[0] > 0.0 { sv[2] / sv[0] } else { 0.0 })
    }

    fn unit_free_a(&self, p: &[LegPoint; 3]) -> Mat3 {
        let s = 1.0 / self.platform_radius;
        Mat3::from_fn(|i, k| {
            let n = p[i].link.norm();
            let n = if n > 0.0 { n } else { 1.0 };
            p[i].a_row[k] / n * if k == 2 { s } else { 1.0 }
        })
    }

    fn type2_of(&self, p: &[LegPoint; 3]) -> f64 {
        let a = self.unit_free_a(p);
        let prod = (0..3)
            .map(|i| a.row(i).norm_squared())
            .product::<f64>()
            .sqrt();
        if prod == 0.0 {
            0.0
        } else {
            a.determinant().abs() / prod
        }
    }

    /// The working mode of each leg at `pose` with actuated coordinates `q` (the sign of
    /// `−B_ii`; 0 where a leg's type-1 measure is below `1e-10`).
    pub fn working_modes(&self, pose: &Pose, q: &Vec3) -> Result<[i8; 3], KinematicsError> {
        let p = self.points_at(pose, q)?;
        Ok(p.map(|l| l.working_mode(MODE_SINGULAR_MEASURE)))
    }

    /// Whether every actuated coordinate is within its leg's range.
    pub fn within_limits(&self, q: &Vec3) -> bool {
        (0..3).all(|i| self.legs[i].within_range(q[i]))
    }

    /// The first leg outside its range, if any.
    pub fn check_limits(&self, q: &Vec3) -> Result<(), LimitViolation> {
        for (i, l) in self.legs.iter().enumerate() {
            if !l.within_range(q[i]) {
                return Err(LimitViolation {
                    leg: i,
                    kind: l.kind.name(),
                    what: l.kind.actuated_name(),
                    value: q[i],
                    min: l.range.min,
                    max: l.range.max,
                });
            }
        }
        Ok(())
    }

    /// Check actuated coordinates: finite, within the domain; an RPR leg's length `≥ 0`.
    fn check_actuated(&self, q: &Vec3) -> Result<(), KinematicsError> {
        check_finite("q", q)?;
        for index in 0..3 {
            if matches!(self.legs[index].kind, LegKind::Rpr) && q[index] < 0.0 {
                return Err(KinematicsError::NegativeLength {
                    argument: "q",
                    index,
                    value: q[index],
                });
            }
        }
        Ok(())
    }

    /// The 3-RPR with moved anchors that has this member's assembly modes at `q` (see the
    /// [module](self)): base joints the distal points `D_i(q_i)`, the same platform joints,
    /// and the distances `ℓ_i(q_i)` as its leg lengths (returned beside it).
    ///
    /// Errors: a bad `q`; [`KinematicsError::CoincidentDistalPoints`] where two distal points
    /// coincide.
    pub fn equivalent_rpr(&self, q: &Vec3) -> Result<(Robot, Vec3), KinematicsError> {
        self.check_actuated(q)?;
        let mut desc = RobotDescription::reference();
        let mut lengths = Vec3::zeros();
        for i in 0..3 {
            let (d, _, _, [l, _, _]) = self.legs[i].distal(q[i]);
            desc.base[i] = d;
            desc.platform[i] = self.legs[i].platform;
            lengths[i] = l;
            desc.strokes[i] = Stroke {
                min: 0.0,
                max: l.max(1.0) * 2.0,
            };
        }
        match Robot::new(desc) {
            Ok(r) => Ok((r, lengths)),
            Err(ModelError::CoincidentAnchors { i, j, distance, .. }) => {
                Err(KinematicsError::CoincidentDistalPoints { i, j, distance })
            }
            Err(ModelError::OutOfDomain { value, limit, .. }) => {
                Err(KinematicsError::OutOfDomain {
                    argument: "q",
                    index: 0,
                    value,
                    limit,
                })
            }
            Err(_) => Err(KinematicsError::NonFiniteResult {
                quantity: "distal point",
            }),
        }
    }

    /// Every assembly mode for actuated coordinates `q`: the poses whose loops close, each
    /// polished by Newton to `1e-12·L` and described ([`FamilyMode`]), sorted by `φ`. An
    /// empty list means no pose realises `q`. Ranges are not checked.
    pub fn assembly_modes(&self, q: &Vec3) -> Result<Vec<FamilyMode>, KinematicsError> {
        let (rpr, lengths) = self.equivalent_rpr(q)?;
        let modes = rpr.assembly_modes(&lengths)?;
        modes.iter().map(|m| self.describe(&m.pose, q)).collect()
    }

    /// The direct kinematics by Newton from `guess`: the assembly mode nearest it (the 3-RPR's
    /// checked iteration, [`Robot::forward_kinematics`], on [`Self::equivalent_rpr`]).
    pub fn forward_kinematics(
        &self,
        q: &Vec3,
        guess: &Pose,
        settings: &NewtonSettings,
    ) -> Result<FamilyMode, KinematicsError> {
        check_finite("guess", guess)?;
        let (rpr, lengths) = self.equivalent_rpr(q)?;
        let sol: DirectSolution = rpr.forward_kinematics(&lengths, guess, settings)?;
        self.describe(&sol.pose, q)
    }

    /// Decide, for actuated coordinates `q`, which of its assembly modes can be joined to each
    /// other without a singularity — neither `det A = 0` (type 2) nor a leg's type-1
    /// singularity, so every leg keeps its working mode (an RRR elbow never flips) — by a
    /// search of the joint space inside a box: the 3-RPR's search ([`Robot::mode_changes`],
    /// the same lattice, continuation and graph), with this member's Jacobian `J = −B⁻¹A`, its
    /// measures and, as the corrector, the Newton of [`Self::equivalent_rpr`] at each step.
    ///
    /// The box ([`ModeChangeSettings::joint_ranges`]) is by default each leg's range; an RRR
    /// leg's whole circle is searched as `[q_i − π, q_i + π]` (paths that cross its seam are not
    /// followed), a limited one shifted by whole turns to hold `q_i`. An RPR axis must stay
    /// `≥ 0`; angles are in radians. A `true` answer is constructive (the path is verified); a
    /// `false` one holds for the lattice's resolution and the box.
    ///
    /// ```
    /// use rpr3_core::ModeChangeSettings;
    /// use rpr3_core::family::Mechanism;
    /// let rrr = Mechanism::reference_rrr();
    /// let theta = rrr.inverse_kinematics(&rrr.home_pose())?;
    /// let s = 0.2;
    /// let settings = ModeChangeSettings {
    ///     joint_ranges: Some(std::array::from_fn(|i| (theta[i] - s, theta[i] + s))),
    ///     nodes: 3,
    /// };
    /// let found = rrr.mode_changes(&theta, &settings, None)?;
    /// assert_eq!(found.component.len(), found.modes.len());
    /// assert!(found.paths.iter().all(|p| found.connected(p.from, p.to)));
    /// # Ok::<(), rpr3_core::KinematicsError>(())
    /// ```
    pub fn mode_changes(
        &self,
        q: &Vec3,
        settings: &ModeChangeSettings,
        progress: Option<&mut dyn FnMut(usize, usize)>,
    ) -> Result<ModeChanges<FamilyMode>, KinematicsError> {
        search_mode_changes(self, q, settings, progress)
    }

    /// The [`FamilyMode`] description of `pose` at `q`.
    fn describe(&self, pose: &Pose, q: &Vec3) -> Result<FamilyMode, KinematicsError> {
        let p = self.points_at(pose, q)?;
        let residual = p.iter().map(|l| l.residual().abs()).fold(0.0, f64::max);
        let t2 = self.type2_of(&p);
        let det = a_matrix(&p).determinant();
        Ok(FamilyMode {
            pose: *pose,
            residual,
            working_modes: p.map(|l| l.working_mode(MODE_SINGULAR_MEASURE)),
            branch: if t2 < MODE_SINGULAR_MEASURE {
                0
            } else if det > 0.0 {
                1
            } else {
                -1
            },
            type2_measure: t2,
            type1_measures: Vec3::from_fn(|i, _| p[i].type1_measure()),
        })
    }

    /// The exact constant-orientation workspace at `phi` where every leg's reach is an annulus
    /// ([`Leg::annulus`]: RPR legs, RRR legs with unlimited angles; the working modes do not
    /// restrict it), as the 3-RPR's arcs ([`Robot::constant_orientation_workspace`]) on the
    /// annuli; `None` for a member with a PRR leg or a limited RRR leg (use
    /// [`Self::workspace_map`]).
    pub fn constant_orientation_workspace(
        &self,
        phi: f64,
    ) -> Result<Option<ConstantOrientationWorkspace>, KinematicsError> {
        check_finite("phi", &Vec3::new(phi, 0.0, 0.0))?;
        match self.annulus_robot() {
            Some(robot) => Ok(Some(robot.constant_orientation_workspace(phi)?)),
            None => Ok(None),
        }
    }

    /// The 3-RPR whose strokes are this member's annuli ([`Leg::annulus`]), where every leg's
    /// reach is one: the same base and platform joints.
    fn annulus_robot(&self) -> Option<Robot> {
        let mut desc = RobotDescription::reference();
        for i in 0..3 {
            let (lo, hi) = self.legs[i].annulus()?;
            desc.base[i] = self.legs[i].base;
            desc.platform[i] = self.legs[i].platform;
            desc.strokes[i] = Stroke { min: lo, max: hi };
        }
        Some(Robot::new(desc).expect("a member's joints and reaches make a valid 3-RPR"))
    }

    /// The orientations `φ` at which the platform origin can be at `point` with every leg
    /// reaching its joint (in its working mode) within its range, as intervals
    /// ([`OrientationIntervals`]: sorted, `lo ∈ [−π, π)`, an interval across `±π` once with
    /// `hi > π`, the whole circle `[(−π, π)]`); empty when none. Exact where every leg's
    /// reach is an annulus ([`Leg::annulus`]: the 3-RPR's closed form on the annuli, see
    /// [`Robot::reachable_orientations`]); otherwise [`Self::reachable_orientations_sampled`]
    /// with 3600 samples.
    pub fn reachable_orientations(
        &self,
        point: &Vec2,
    ) -> Result<OrientationIntervals, KinematicsError> {
        check_finite("point", &Vec3::new(point.x, point.y, 0.0))?;
        match self.annulus_robot() {
            Some(robot) => robot.reachable_orientations(point),
            None => self.reachable_orientations_sampled(point, 3600),
        }
    }

    /// [`Self::reachable_orientations`] by sampling: whether the pose `(point, φ)` is
    /// reachable within the ranges at `samples` orientations evenly spaced over the circle
    /// (`8 ≤ samples ≤ 10⁶`), each change refined by bisection to `10⁻¹²` rad. An interval
    /// narrower than the spacing `2π/samples` between two samples may be missed.
    pub fn reachable_orientations_sampled(
        &self,
        point: &Vec2,
        samples: usize,
    ) -> Result<OrientationIntervals, KinematicsError> {
        check_finite("point", &Vec3::new(point.x, point.y, 0.0))?;
        if !(8..=1_000_000).contains(&samples) {
            return Err(KinematicsError::InvalidSettings {
                setting: "samples",
                reason: format!("need 8 <= samples <= 1e6, got {samples}"),
            });
        }
        let ok = |phi: f64| {
            self.inverse_kinematics(&Pose::new(point.x, point.y, phi))
                .is_ok_and(|q| self.within_limits(&q))
        };
        let at = |k: usize| -PI + 2.0 * PI * k as f64 / samples as f64;
        // The boundary between a feasible `a` and an infeasible `b` (or the reverse).
        let edge = |mut a: f64, mut b: f64| {
            let fa = ok(a);
            for _ in 0..64 {
                if (b - a).abs() <= 1e-12 {
                    break;
                }
                let m = 0.5 * (a + b);
                if ok(m) == fa {
                    a = m;
                } else {
                    b = m;
                }
            }
            0.5 * (a + b)
        };
        let flags: Vec<bool> = (0..samples).map(|k| ok(at(k))).collect();
        if flags.iter().all(|&f| f) {
            return Ok(vec![(-PI, PI)]);
        }
        // Walk the circle from an infeasible sample, so that every interval opens and closes.
        let start = flags.iter().position(|&f| !f).unwrap_or(0);
        let mut out: OrientationIntervals = Vec::new();
        let mut open: Option<f64> = None;
        for step in 1..=samples {
            let (k0, k1) = ((start + step - 1) % samples, (start + step) % samples);
            let (a, b) = (at(k0), at(k0) + 2.0 * PI / samples as f64);
            match (flags[k0], flags[k1]) {
                (false, true) => open = Some(edge(b, a)),
                (true, false) => {
                    let lo = open.take().unwrap_or(a);
                    let mut hi = edge(a, b);
                    if hi < lo {
                        hi += 2.0 * PI;
                    }
                    out.push((lo, hi));
                }
                _ => {}
            }
        }
        // Each interval with lo in [−π, π), sorted.
        for iv in &mut out {
            while iv.0 >= PI {
                *iv = (iv.0 - 2.0 * PI, iv.1 - 2.0 * PI);
            }
            while iv.0 < -PI {
                *iv = (iv.0 + 2.0 * PI, iv.1 + 2.0 * PI);
            }
        }
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(out)
    }

    /// A grid that covers the reach of every leg at `phi`: the bounding box of the legs'
    /// reachable platform positions, enlarged by 5 %, `n × n` nodes.
    pub fn workspace_grid(&self, phi: f64, n: usize) -> Result<LocusGrid, KinematicsError> {
        check_finite("phi", &Vec3::new(phi, 0.0, 0.0))?;
        let rot = crate::math::rotation(phi);
        // Intersect the legs' bounding boxes of reach, shifted to the platform origin.
        let (mut lo, mut hi) = (Vec2::repeat(f64::MIN), Vec2::repeat(f64::MAX));
        for l in &self.legs {
            let off = l.base - rot * l.platform;
            let (a, b) = match l.kind {
                LegKind::Rpr => (Vec2::repeat(-l.range.max), Vec2::repeat(l.range.max)),
                LegKind::Rrr {
                    proximal_length: a,
                    distal_length: b,
                } => (Vec2::repeat(-(a + b)), Vec2::repeat(a + b)),
                LegKind::Prr {
                    rail_direction: d,
                    distal_length: b,
                } => {
                    let (s0, s1) = (d * l.range.min, d * l.range.max);
                    (s0.inf(&s1).add_scalar(-b), s0.sup(&s1).add_scalar(b))
                }
            };
            lo = lo.sup(&(off + a));
            hi = hi.inf(&(off + b));
        }
        if !(lo.x < hi.x && lo.y < hi.y) {
            let c = Vec2::new(self.home[0], self.home[1]);
            lo = c.add_scalar(-self.length_scale);
            hi = c.add_scalar(self.length_scale);
        }
        let m = 0.05 * (hi - lo).max();
        Ok(LocusGrid {
            x: (lo.x - m, hi.x + m),
            y: (lo.y - m, hi.y + m),
            nx: n,
            ny: n,
        })
    }

    /// Maps over `grid` at orientation `phi` (see [`FamilyMap`]): at each node the inverse
    /// kinematics in the legs' working modes, the ranges, the type-1 and type-2 measures and
    /// the conditioning. Rows run on all cores with the `parallel` feature;
    /// `progress(done_rows, total_rows)` after each block.
    pub fn workspace_map(
        &self,
        phi: f64,
        grid: &LocusGrid,
        mut progress: Progress<'_>,
    ) -> Result<FamilyMap, KinematicsError> {
        check_finite("phi", &Vec3::new(phi, 0.0, 0.0))?;
        grid.validate()?;
        let (nx, ny) = (grid.nx, grid.ny);
        let rows = crate::workspace::chunked_map(
            ny,
            8,
            |j| {
                let y = grid.y.0 + (grid.y.1 - grid.y.0) * j as f64 / (ny - 1) as f64;
                (0..nx)
                    .map(|i| {
                        let x = grid.x.0 + (grid.x.1 - grid.x.0) * i as f64 / (nx - 1) as f64;
                        self.node(&Pose::new(x, y, phi))
                    })
                    .collect::<Vec<_>>()
            },
            &mut progress,
            0,
            ny,
        );
        let n = nx * ny;
        let mut map = FamilyMap {
            grid: *grid,
            phi,
            reachable: Vec::with_capacity(n),
            inside: Vec::with_capacity(n),
            type2: Vec::with_capacity(n),
            type1: Vec::with_capacity(n),
            conditioning: Vec::with_capacity(n),
        };
        for node in rows.into_iter().flatten() {
            map.reachable.push(node.0);
            map.inside.push(node.1);
            map.type2.push(node.2);
            map.type1.push(node.3);
            map.conditioning.push(node.4);
        }
        Ok(map)
    }

    fn node(&self, x: &Pose) -> (bool, bool, f64, f64, f64) {
        match self.points(x) {
            Ok(p) => {
                let q = Vec3::new(p[0].actuated, p[1].actuated, p[2].actuated);
                let a = self.unit_free_a(&p);
                let sv = singular_values3(&a);
                let cond = if sv[0] > 0.0 && sv[2].is_finite() {
                    sv[2] / sv[0]
                } else {
                    0.0
                };
                let t1 = p
                    .iter()
                    .map(|l| l.type1_measure().abs())
                    .fold(1.0, f64::min);
                (true, self.within_limits(&q), self.type2_of(&p), t1, cond)
            }
            Err(_) => (false, false, 0.0, 0.0, 0.0),
        }
    }
}

impl ModeSearch for Mechanism {
    type Branch = [i8; 3];
    type Mode = FamilyMode;
    fn length_scale(&self) -> f64 {
        self.length_scale
    }
    fn platform_radius(&self) -> f64 {
        self.platform_radius
    }
    fn pose_distance(&self, a: &Pose, b: &Pose) -> f64 {
        pose_distance(self.platform_radius, a, b)
    }
    fn check_q(&self, q: &Vec3) -> Result<(), KinematicsError> {
        self.check_actuated(q)
    }
    fn default_box(&self, q: &Vec3) -> [(f64, f64); 3] {
        std::array::from_fn(|i| {
            let (leg, r) = (&self.legs[i], self.legs[i].range);
            match leg.kind {
                LegKind::Rrr { .. } if r.max - r.min >= TAU - 1e-12 => (q[i] - PI, q[i] + PI),
                LegKind::Rrr { .. } => {
                    let turns = ((q[i] - r.min) / TAU).floor() * TAU;
                    (r.min + turns, r.max + turns)
                }
                _ => (r.min, r.max),
            }
        })
    }
    fn axis_floor(&self, k: usize) -> Option<f64> {
        matches!(self.legs[k].kind, LegKind::Rpr).then_some(0.0)
    }
    fn axis_scale(&self, k: usize) -> f64 {
        match self.legs[k].kind {
            LegKind::Rrr { .. } => 1.0,
            _ => self.length_scale,
        }
    }
    fn mode_poses(&self, q: &Vec3) -> Vec<Pose> {
        self.equivalent_rpr(q)
            .and_then(|(rpr, lengths)| rpr.assembly_modes(&lengths))
            .map(|modes| modes.into_iter().map(|m| m.pose).collect())
            .unwrap_or_default()
    }
    fn detailed_modes(&self, q: &Vec3) -> Result<Vec<FamilyMode>, KinematicsError> {
        self.assembly_modes(q)
    }
    fn mode_pose(mode: &FamilyMode) -> Pose {
        mode.pose
    }
    fn branch_at(&self, x: &Pose, q: &Vec3) -> Option<[i8; 3]> {
        let p = self.points_at(x, q).ok()?;
        let modes = p.map(|l| l.working_mode(CONTINUATION_MEASURE));
        modes.iter().all(|&m| m != 0).then_some(modes)
    }
    fn local(&self, x: &Pose, b: [i8; 3]) -> Option<(Vec3, Mat3, f64)> {
        let p = self.points_in(x, b).ok()?;
        let (f, j) = jacobian_of(&p).ok()?;
        let type1 = p
            .iter()
            .map(|l| l.type1_measure().abs())
            .fold(1.0, f64::min);
        Some((f, j, self.type2_of(&p).min(type1)))
    }
    fn step(&self, target: &Vec3, from: &Vec3) -> Vec3 {
        Vec3::from_fn(|i, _| match self.legs[i].kind {
            LegKind::Rrr { .. } => wrap_angle(target[i] - from[i]),
            _ => target[i] - from[i],
        })
    }
    fn correct(
        &self,
        q: &Vec3,
        guess: &Pose,
        b: [i8; 3],
        settings: &NewtonSettings,
    ) -> Option<Pose> {
        let (rpr, lengths) = self.equivalent_rpr(q).ok()?;
        let pose = rpr.newton(&lengths, guess, settings).ok()?.pose;
        (self.branch_at(&pose, q) == Some(b)).then_some(pose)
    }
}

/// Below this measure (type-1 or type-2) a mode's working mode or branch is reported as 0.
pub const MODE_SINGULAR_MEASURE: f64 = 1e-10;

fn a_matrix(p: &[LegPoint; 3]) -> Mat3 {
    Mat3::from_rows(&[
        p[0].a_row.transpose(),
        p[1].a_row.transpose(),
        p[2].a_row.transpose(),
    ])
}

/// The actuated coordinates and `J = −B⁻¹A` of three points, or the type-1 singular leg.
#[inline(always)]
fn jacobian_of(p: &[LegPoint; 3]) -> Result<(Vec3, Mat3), KinematicsError> {
    let row = |leg: usize| {
        p[leg].jacobian_row().ok_or(KinematicsError::LegSingular {
            leg,
            measure: p[leg].type1_measure(),
            threshold: TYPE1_SINGULAR_MEASURE,
        })
    };
    let j = Mat3::from_rows(&[
        row(0)?.transpose(),
        row(1)?.transpose(),
        row(2)?.transpose(),
    ]);
    Ok((Vec3::new(p[0].actuated, p[1].actuated, p[2].actuated), j))
}

/// The home pose of [`Mechanism::home_pose`].
fn home_pose(legs: &[Leg; 3], platform_centroid: Vec2) -> Pose {
    let mid: [Vec2; 3] = std::array::from_fn(|i| {
        let l = &legs[i];
        match l.kind {
            LegKind::Prr {
                rail_direction: d, ..
            } => l.base + 0.5 * (l.range.min + l.range.max) * d,
            _ => l.base,
        }
    });
    let c = centroid(&mid) - platform_centroid;
    Pose::new(c.x, c.y, 0.0)
}
