//! Controllers (docs/model.md §8, report §4): computed torque in joint space (the report's
//! quasi-velocity form) and in operational space, a PD-plus-gravity/feed-forward baseline,
//! and an actuator-limited operational-space controller that solves a small QP at every step
//! where the unconstrained forces break a limit (exactly, by the dual active-set method of
//! `qp.rs`; clarabel is its reference in the tests and its fallback).
//!
//! Each controller holds its own model of the robot (which may differ from the plant's: a
//! mismatch study), a [`Reference`] and gains; it maps the measured state `(t, x, ẋ)` to the
//! actuator forces `τ` and implements [`ForceLaw`], so it is the force of
//! [`crate::simulate()`] and of [`Mechanism::simulate`]. The computed-torque and PD
//! controllers are written once over [`ControlModel`], which the 3-RPR [`Robot`] and every
//! member of the family ([`Mechanism`]: actuated angles, slider positions) implement; the
//! actuator-limited controller is the 3-RPR's (its stroke prediction reads leg lengths).

use crate::error::{ControlError, KinematicsError};
use crate::family::Mechanism;
use crate::math::{Mat3, Pose, Vec3};
use crate::qp::{self, QpFailure};
use crate::reference::{RefSample, Reference};
use crate::robot::Robot;
use crate::simulate::{ForceError, ForceLaw};

/// Proportional and derivative gains `K_p`, `K_v` (docs/model.md §8 tests: `K_v = 10 I`, `K_p = 20 I`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// `K_p`.
    pub kp: Mat3,
    /// `K_v`.
    pub kv: Mat3,
}

impl Default for Gains {
    /// The report's gains: `K_p = 20 I`, `K_v = 10 I`.
    ///
    /// ```
    /// let g = rpr3_core::control::Gains::default();
    /// assert_eq!((g.kp[(0, 0)], g.kv[(2, 2)]), (20.0, 10.0));
    /// ```
    fn default() -> Self {
        Self {
            kp: Mat3::identity() * 20.0,
            kv: Mat3::identity() * 10.0,
        }
    }
}

impl From<ControlError> for ForceError {
    fn from(e: ControlError) -> Self {
        ForceError(e.to_string())
    }
}

/// What a controller reads of its model: the 3-RPR [`Robot`] and every member of the family
/// ([`crate::family::Mechanism`]) implement it, so that the computed-torque and PD controllers
/// are written once for both (the actuated coordinates are the leg lengths of a 3-RPR, the
/// base angles of an RRR leg, the slider positions of a PRR leg).
pub trait ControlModel {
    /// The actuated coordinates `q` and `J = ∂q/∂x` at `pose`.
    fn actuated_and_jacobian(&self, pose: &Pose) -> Result<(Vec3, Mat3), KinematicsError>;
    /// `q`, `J` and `J̇ẋ` (the actuated accelerations at `ẍ = 0`) at `(pose, velocity)`.
    fn kinematic_terms(
        &self,
        pose: &Pose,
        velocity: &Vec3,
    ) -> Result<(Vec3, Mat3, Vec3), KinematicsError>;
    /// [`Self::kinematic_terms`] and the minimal form's `M` and `h` (no wrench).
    fn dynamic_terms(&self, pose: &Pose, velocity: &Vec3) -> Result<DynamicTerms, KinematicsError>;
    /// The model's unit-free measure of how close `J` (at `pose`) is to singular, in `[0, 1]`.
    fn singularity_measure_at(&self, pose: &Pose, jacobian: &Mat3) -> f64;
    /// Inverse dynamics `τ = J⁻ᵀ(M ẍ + h)`.
    fn inverse_dynamics(
        &self,
        pose: &Pose,
        velocity: &Vec3,
        acceleration: &Vec3,
        wrench: &Vec3,
    ) -> Result<Vec3, KinematicsError>;
}

/// What [`ControlModel::dynamic_terms`] computes at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicTerms {
    /// `q`.
    pub actuated: Vec3,
    /// `J`.
    pub jacobian: Mat3,
    /// `J̇ẋ`.
    pub actuated_bias: Vec3,
    /// `M(x)`.
    pub mass: Mat3,
    /// `h(x, ẋ)`.
    pub bias: Vec3,
}

impl ControlModel for Robot {
    #[inline]
    fn actuated_and_jacobian(&self, pose: &Pose) -> Result<(Vec3, Mat3), KinematicsError> {
        self.lengths_and_jacobian(pose)
    }
    #[inline]
    fn kinematic_terms(
        &self,
        pose: &Pose,
        velocity: &Vec3,
    ) -> Result<(Vec3, Mat3, Vec3), KinematicsError> {
        // One per-state pass gives q, J_A and J̇_A.
        let s = self.state(pose, velocity)?;
        Ok((
            s.lengths(),
            s.jacobian(),
            s.jacobian_derivative() * velocity,
        ))
    }
    #[inline]
    fn dynamic_terms(&self, pose: &Pose, velocity: &Vec3) -> Result<DynamicTerms, KinematicsError> {
        // One per-state pass for M, h, J_A, q and J̇_A.
        let s = self.state(pose, velocity)?;
        let d = self.minimal_dynamics_at(&s, &Vec3::zeros());
        Ok(DynamicTerms {
            actuated: d.lengths,
            jacobian: d.jacobian,
            actuated_bias: s.jacobian_derivative() * velocity,
            mass: d.mass,
            bias: d.bias,
        })
    }
    #[inline]
    fn singularity_measure_at(&self, _pose: &Pose, jacobian: &Mat3) -> f64 {
        self.singularity_measure(jacobian)
    }
    #[inline]
    fn inverse_dynamics(
        &self,
        pose: &Pose,
        velocity: &Vec3,
        acceleration: &Vec3,
        wrench: &Vec3,
    ) -> Result<Vec3, KinematicsError> {
        Robot::inverse_dynamics(self, pose, velocity, acceleration, wrench)
    }
}

impl ControlModel for Mechanism {
    #[inline]
    fn actuated_and_jacobian(&self, pose: &Pose) -> Result<(Vec3, Mat3), KinematicsError> {
        Mechanism::actuated_and_jacobian(self, pose)
    }
    #[inline]
    fn kinematic_terms(
        &self,
        pose: &Pose,
        velocity: &Vec3,
    ) -> Result<(Vec3, Mat3, Vec3), KinematicsError> {
        let (q, j) = Mechanism::actuated_and_jacobian(self, pose)?;
        let bias = self.actuated_accelerations(pose, velocity, &Vec3::zeros())?;
        Ok((q, j, bias))
    }
    #[inline]
    fn dynamic_terms(&self, pose: &Pose, velocity: &Vec3) -> Result<DynamicTerms, KinematicsError> {
        let (q, j, actuated_bias) = self.kinematic_terms(pose, velocity)?;
        let d = self.minimal_dynamics(pose, velocity, &Vec3::zeros())?;
        Ok(DynamicTerms {
            actuated: q,
            jacobian: j,
            actuated_bias,
            mass: d.mass,
            bias: d.bias,
        })
    }
    #[inline]
    fn singularity_measure_at(&self, pose: &Pose, _jacobian: &Mat3) -> f64 {
        self.type2_measure(pose).unwrap_or(0.0)
    }
    #[inline]
    fn inverse_dynamics(
        &self,
        pose: &Pose,
        velocity: &Vec3,
        acceleration: &Vec3,
        wrench: &Vec3,
    ) -> Result<Vec3, KinematicsError> {
        Mechanism::inverse_dynamics(self, pose, velocity, acceleration, wrench)
    }
}

/// The reference sample at `t`, after checking `t` (a NaN time is an error, not a sample).
fn reference_at<R: Reference>(reference: &R, t: f64) -> Result<RefSample, ControlError> {
    if crate::domain::check_value("t", 0, t).is_err() {
        return Err(ControlError::InvalidTime {
            argument: "t",
            value: t,
            limit: crate::domain::MAX_MAGNITUDE,
        });
    }
    Ok(reference.sample(t))
}

/// The forces a controller returns must be finite.
fn finite_forces(tau: Vec3) -> Result<Vec3, ControlError> {
    crate::domain::check_result("controller force", tau.iter())?;
    Ok(tau)
}

/// Joint-space reference `(q_d, q̇_d, q̈_d)` of a platform reference sample.
fn joint_reference<M: ControlModel>(
    model: &M,
    r: &RefSample,
) -> Result<(Vec3, Vec3, Vec3), ControlError> {
    let (q, j, jd_v) = model.kinematic_terms(&r.pose, &r.velocity)?;
    crate::domain::check_vec3("reference acceleration", &r.acceleration)?;
    Ok((q, j * r.velocity, j * r.acceleration + jd_v))
}

/// `τ = J_A⁻ᵀ·(M·ẍ_cmd + h)`: the forces that give the platform acceleration `ẍ_cmd`.
fn forces_for<M: ControlModel>(
    model: &M,
    pose: &Pose,
    velocity: &Vec3,
    acc: &Vec3,
) -> Result<Vec3, ControlError> {
    let tau = model.inverse_dynamics(pose, velocity, acc, &Vec3::zeros())?;
    crate::domain::check_result("inverse dynamics force", tau.iter())?;
    Ok(tau)
}

/// Computed torque in joint space (report eq. 4.2, quasi-velocities `v = q̇`):
/// `τ = SᵀB̃S (v̇_d + K_v ṽ + K_p q̃) + (SᵀB̃Ṡ + SᵀC̃S) v`, computed through the minimal form
/// (`SᵀB̃S = J_A⁻ᵀ M J_A⁻¹`), so that with an exact model `q̃̈ + K_v q̃̇ + K_p q̃ = 0`.
pub struct JointComputedTorque<R: Reference, M: ControlModel = Robot> {
    /// The controller's model.
    pub model: M,
    /// The platform reference.
    pub reference: R,
    /// Gains on the joint errors.
    pub gains: Gains,
}

impl<R: Reference, M: ControlModel> JointComputedTorque<R, M> {
    /// The forces at `(t, x, ẋ)`. Errors: [`ControlError::InvalidTime`], the model's
    /// [`ControlError::Kinematics`] (bad pose or velocity, a leg of zero length),
    /// [`ControlError::Singular`] where `J_A` is singular.
    pub fn control(&self, t: f64, pose: &Pose, velocity: &Vec3) -> Result<Vec3, ControlError> {
        let r = reference_at(&self.reference, t)?;
        let (qd, qd_dot, qd_ddot) = joint_reference(&self.model, &r)?;
        // One pass for M, h, J, q and J̇ẋ; one inversion of J.
        let d = self.model.dynamic_terms(pose, velocity)?;
        let j = d.jacobian;
        let q_dot = j * velocity;
        let a_q = qd_ddot + self.gains.kv * (qd_dot - q_dot) + self.gains.kp * (qd - d.actuated);
        const THRESHOLD: f64 = 1e-12;
        let measure = self.model.singularity_measure_at(pose, &j);
        let singular = || ControlError::Singular {
            pose: [pose[0], pose[1], pose[2]],
            measure,
            threshold: THRESHOLD,
        };
        if measure.is_nan() || measure < THRESHOLD {
            return Err(singular());
        }
        let inv = j.try_inverse().ok_or_else(singular)?;
        // ẍ = J⁻¹ (q̈ − J̇ ẋ), τ = J⁻ᵀ (M ẍ + h).
        let acc = inv * (a_q - d.actuated_bias);
        finite_forces(inv.transpose() * (d.mass * acc + d.bias))
    }
}

impl<R: Reference, M: ControlModel> ForceLaw for JointComputedTorque<R, M> {
    fn force(&mut self, t: f64, pose: &Pose, velocity: &Vec3) -> Result<Vec3, ForceError> {
        Ok(self.control(t, pose, velocity)?)
    }
}

/// Computed torque in operational space (report §4.1.2): `F = Ω⁻¹(ẍ_d + K_v x̃̇ + K_p x̃) + h`,
/// `τ = J_A⁻ᵀ F` (`Ω⁻¹ = M`, the task-space inertia), so that with an exact model
/// `x̃̈ + K_v x̃̇ + K_p x̃ = 0`.
pub struct OperationalComputedTorque<R: Reference, M: ControlModel = Robot> {
    /// The controller's model.
    pub model: M,
    /// The platform reference.
    pub reference: R,
    /// Gains on the pose errors.
    pub gains: Gains,
}

impl<R: Reference, M: ControlModel> OperationalComputedTorque<R, M> {
    /// The commanded platform acceleration `ẍ_d + K_v x̃̇ + K_p x̃` (NaN for a NaN `t`; see
    /// [`Self::control`] for the checked forces).
    pub fn command(&self, t: f64, pose: &Pose, velocity: &Vec3) -> Vec3 {
        let r = self.reference.sample(t);
        r.acceleration + self.gains.kv * (r.velocity - velocity) + self.gains.kp * (r.pose - pose)
    }
    /// The forces at `(t, x, ẋ)`. Errors: [`ControlError::InvalidTime`], the model's
    /// [`ControlError::Kinematics`] (bad pose or velocity, a leg of zero length, a singular
    /// `J_A` in the inverse dynamics).
    pub fn control(&self, t: f64, pose: &Pose, velocity: &Vec3) -> Result<Vec3, ControlError> {
        reference_at(&self.reference, t)?;
        crate::domain::check_vec3("pose", pose)?;
        crate::domain::check_vec3("velocity", velocity)?;
        let acc = self.command(t, pose, velocity);
        crate::domain::check_result("commanded acceleration", acc.iter())?;
        forces_for(&self.model, pose, velocity, &acc)
    }
}

impl<R: Reference, M: ControlModel> ForceLaw for OperationalComputedTorque<R, M> {
    fn force(&mut self, t: f64, pose: &Pose, velocity: &Vec3) -> Result<Vec3, ForceError> {
        Ok(self.control(t, pose, velocity)?)
    }
}

/// The baseline: PD on the joint errors plus gravity compensation,
/// `τ = K_p q̃ + K_v q̃̇ + J_A⁻ᵀ g(x)`, or with `feedforward` the reference's inverse dynamics
/// instead of the gravity term, `τ = K_p q̃ + K_v q̃̇ + τ_id(x_d, ẋ_d, ẍ_d)`.
pub struct PdGravity<R: Reference, M: ControlModel = Robot> {
    /// The controller's model.
    pub model: M,
    /// The platform reference.
    pub reference: R,
    /// Gains (forces per unit joint error).
    pub gains: Gains,
    /// Add the reference's inverse dynamics (else gravity compensation only).
    pub feedforward: bool,
}

impl<R: Reference, M: ControlModel> PdGravity<R, M> {
    /// The forces at `(t, x, ẋ)`. Errors: [`ControlError::InvalidTime`], the model's
    /// [`ControlError::Kinematics`].
    pub fn control(&self, t: f64, pose: &Pose, velocity: &Vec3) -> Result<Vec3, ControlError> {
        let r = reference_at(&self.reference, t)?;
        let (qd, qd_dot, _) = joint_reference(&self.model, &r)?;
        let (q, j) = self.model.actuated_and_jacobian(pose)?;
        crate::domain::check_vec3("velocity", velocity)?;
        let pd = self.gains.kp * (qd - q) + self.gains.kv * (qd_dot - j * velocity);
        let extra = if self.feedforward {
            forces_for(&self.model, &r.pose, &r.velocity, &r.acceleration)?
        } else {
            // Gravity only: h(x, 0) with no wrench is −Q_gravity.
            forces_for(&self.model, pose, &Vec3::zeros(), &Vec3::zeros())?
        };
        finite_forces(pd + extra)
    }
}

impl<R: Reference, M: ControlModel> ForceLaw for PdGravity<R, M> {
    fn force(&mut self, t: f64, pose: &Pose, velocity: &Vec3) -> Result<Vec3, ForceError> {
        Ok(self.control(t, pose, velocity)?)
    }
}

/// Limits of the actuator-limited controller.
///
/// Build them checked with [`ForceLimits::new`] (explicit bounds) or
/// [`ForceLimits::from_options`] (a symmetric limit and/or per-side bounds, as the Python
/// `LimitedOperational(force_limit=…, force_min=…, force_max=…, horizon=…)` takes them):
///
/// ```
/// use rpr3_core::Vec3;
/// use rpr3_core::control::{ForceLimits, ForceLimitsError};
/// let lim = ForceLimits::new(Vec3::repeat(-50.0), Vec3::new(50.0, 60.0, 70.0), 0.1).unwrap();
/// assert_eq!((lim.max[2], lim.horizon), (70.0, 0.1));
/// // ±100 below, an explicit upper bound.
/// let mixed = ForceLimits::from_options(Some(100.0), None, Some(Vec3::repeat(20.0)), 0.05)
///     .unwrap();
/// assert_eq!((mixed.min[0], mixed.max[0]), (-100.0, 20.0));
/// let e = ForceLimits::new(Vec3::repeat(1.0), Vec3::zeros(), 0.05).unwrap_err();
/// assert!(matches!(e, ForceLimitsError::Inverted { .. }));
/// assert!(e.to_string().starts_with("force_min must be < force_max"));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceLimits {
    /// Lower force bound per actuator.
    pub min: Vec3,
    /// Upper force bound per actuator.
    pub max: Vec3,
    /// Look-ahead horizon of the stroke constraint (s): the predicted leg lengths
    /// `q + q̇ H + ½ q̈ H²` must stay inside the strokes (default
    /// [`ForceLimits::DEFAULT_HORIZON`]). 0 disables it.
    pub horizon: f64,
}

/// Why [`ForceLimits`] cannot be built; each variant names the argument (the names of
/// [`ForceLimits::from_options`]: `force_limit`, `force_min`, `force_max`, `horizon`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ForceLimitsError {
    /// The symmetric limit is not a finite positive number.
    #[error("{argument} must be finite and > 0, got {value}")]
    NotPositive {
        /// The argument (`force_limit`).
        argument: &'static str,
        /// Its value.
        value: f64,
    },
    /// A bound has a non-finite entry.
    #[error("{argument}[{index}] must be finite, got {value}")]
    NonFinite {
        /// The argument (`force_min` or `force_max`).
        argument: &'static str,
        /// The entry (actuator).
        index: usize,
        /// Its value.
        value: f64,
    },
    /// Some actuator's lower bound is not below its upper bound.
    #[error("force_min must be < force_max, got {min:?} and {max:?}")]
    Inverted {
        /// The lower bounds.
        min: [f64; 3],
        /// The upper bounds.
        max: [f64; 3],
    },
    /// The horizon is negative or not finite.
    #[error("horizon must be finite and >= 0, got {value}")]
    Horizon {
        /// Its value.
        value: f64,
    },
    /// Neither a symmetric limit nor both bounds were given.
    #[error("give force_limit, or force_min and force_max")]
    Missing,
}

impl ForceLimits {
    /// The stroke constraint's default look-ahead horizon (s).
    pub const DEFAULT_HORIZON: f64 = 0.05;

    /// Symmetric bounds `±limit` with the default horizon (unchecked; see
    /// [`ForceLimits::from_options`] for the checked form).
    pub fn symmetric(limit: f64) -> Self {
        Self {
            min: Vec3::repeat(-limit),
            max: Vec3::repeat(limit),
            horizon: Self::DEFAULT_HORIZON,
        }
    }

    /// Checked limits: every bound finite, `min[i] < max[i]` for each actuator, `horizon`
    /// finite and `>= 0`. The error names the argument (`force_min`, `force_max`, `horizon`).
    pub fn new(min: Vec3, max: Vec3, horizon: f64) -> Result<Self, ForceLimitsError> {
        for (argument, v) in [("force_min", &min), ("force_max", &max)] {
            if let Some(index) = (0..3).find(|&i| !v[i].is_finite()) {
                return Err(ForceLimitsError::NonFinite {
                    argument,
                    index,
                    value: v[index],
                });
            }
        }
        // Both finite here, so `>=` is exactly "not <".
        if (0..3).any(|i| min[i] >= max[i]) {
            return Err(ForceLimitsError::Inverted {
                min: min.into(),
                max: max.into(),
            });
        }
        if !(horizon.is_finite() && horizon >= 0.0) {
            return Err(ForceLimitsError::Horizon { value: horizon });
        }
        Ok(Self { min, max, horizon })
    }

    /// Checked limits from a symmetric `force_limit` (`±force_limit`, finite and `> 0`) and/or
    /// per-side bounds, which override that side: either `force_limit` or both bounds must be
    /// given ([`ForceLimitsError::Missing`] otherwise). Then as [`ForceLimits::new`].
    pub fn from_options(
        force_limit: Option<f64>,
        force_min: Option<Vec3>,
        force_max: Option<Vec3>,
        horizon: f64,
    ) -> Result<Self, ForceLimitsError> {
        let (min, max) = match (force_limit, force_min, force_max) {
            (Some(l), _, _) if !(l.is_finite() && l > 0.0) => {
                return Err(ForceLimitsError::NotPositive {
                    argument: "force_limit",
                    value: l,
                });
            }
            (Some(l), min, max) => (
                min.unwrap_or(Vec3::repeat(-l)),
                max.unwrap_or(Vec3::repeat(l)),
            ),
            (None, Some(min), Some(max)) => (min, max),
            (None, _, _) => return Err(ForceLimitsError::Missing),
        };
        Self::new(min, max, horizon)
    }
}

/// What the QP did at one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LimitReport {
    /// Time.
    pub t: f64,
    /// The unconstrained computed-torque forces.
    pub unconstrained: Vec3,
    /// The forces applied.
    pub applied: Vec3,
    /// Which force bounds are active (per actuator).
    pub force_active: [bool; 3],
    /// Which stroke constraints are active (per leg).
    pub stroke_active: [bool; 3],
    /// The stroke constraints could not be met within the force bounds and were dropped.
    pub stroke_infeasible: bool,
}

impl LimitReport {
    /// Whether any limit shaped the forces at this step.
    pub fn any_active(&self) -> bool {
        self.force_active
            .iter()
            .chain(self.stroke_active.iter())
            .any(|&a| a)
            || self.stroke_infeasible
    }
}

/// Operational-space computed torque under actuator limits: at each step the forces closest
/// to the computed-torque ones in the metric of the task-space inertia,
/// `min (τ − τ_ct)ᵀ W (τ − τ_ct)` with `W = J_A M⁻¹ J_Aᵀ` (so that the distance is that of the
/// resulting platform accelerations in the metric of `M`), subject to `τ_min ≤ τ ≤ τ_max` and
/// to the predicted leg lengths staying inside the strokes; solved by clarabel.
pub struct LimitedOperational<R: Reference> {
    /// The unconstrained controller.
    pub inner: OperationalComputedTorque<R>,
    /// The limits.
    pub limits: ForceLimits,
    /// One report per call.
    pub reports: Vec<LimitReport>,
    with_strokes: Option<Qp>,
    bounds_only: Option<Qp>,
}

impl<R: Reference> LimitedOperational<R> {
    /// A new controller with an empty report log.
    pub fn new(inner: OperationalComputedTorque<R>, limits: ForceLimits) -> Self {
        Self {
            inner,
            limits,
            reports: Vec::new(),
            with_strokes: None,
            bounds_only: None,
        }
    }

    /// The forces at `(t, x, ẋ)` and what the limits did. Errors: those of
    /// [`OperationalComputedTorque::control`], [`ControlError::MassMatrixNotInvertible`],
    /// [`ControlError::QpInfeasible`] when no forces within the bounds exist (or the solver
    /// fails).
    pub fn control(
        &mut self,
        t: f64,
        pose: &Pose,
        velocity: &Vec3,
    ) -> Result<LimitReport, ControlError> {
        let model = &self.inner.model;
        let tau_ct = self.inner.control(t, pose, velocity)?;
        let s = model.state(pose, velocity)?;
        let d = model.minimal_dynamics_at(&s, &Vec3::zeros());
        let j = d.jacobian;
        let minv = d
            .mass
            .try_inverse()
            .filter(|m| m.iter().all(|v| v.is_finite()))
            .ok_or(ControlError::MassMatrixNotInvertible {
                pose: [pose[0], pose[1], pose[2]],
            })?;
        let w = j * minv * j.transpose();
        let w = 0.5 * (w + w.transpose());
        // q̈ = W τ + b.
        let b = s.jacobian_derivative() * velocity - j * (minv * d.bias);
        let q = d.lengths;
        let qd = j * velocity;
        let hz = self.limits.horizon;
        let strokes = model.strokes();
        let limits = self.limits;
        let c = 0.5 * hz * hz;
        let base = q + qd * hz + c * b;
        let stroke_rows = (
            c * w,
            Vec3::from_fn(|i, _| strokes[i].min - base[i]),
            Vec3::from_fn(|i, _| strokes[i].max - base[i]),
        );
        let use_strokes = hz > 0.0;
        let ftol = 1e-7 * (1.0 + self.limits.max.abs().max().max(self.limits.min.abs().max()));
        let stol = |i: usize| 1e-7 * (1.0 + q[i]);
        // Slacks of a candidate: the force bounds, then the predicted strokes.
        let slacks = |tau: &Vec3| -> ([f64; 6], [f64; 6]) {
            let a = stroke_rows.0 * tau;
            (
                std::array::from_fn(|k| {
                    if k < 3 {
                        limits.max[k] - tau[k]
                    } else {
                        tau[k - 3] - limits.min[k - 3]
                    }
                }),
                std::array::from_fn(|k| {
                    if k < 3 {
                        stroke_rows.2[k] - a[k]
                    } else {
                        a[k - 3] - stroke_rows.1[k - 3]
                    }
                }),
            )
        };
        let meets_strokes = |s: &[f64; 6]| !use_strokes || (0..6).all(|k| s[k] >= -stol(k % 3));
        // The QP's objective is zero at τ_ct and positive elsewhere (W is positive definite):
        // where τ_ct meets every limit it is the optimum, with no solve. Else the box alone,
        // whose optimum is the whole problem's where it meets the strokes; else the whole QP.
        let (f0, s0) = slacks(&tau_ct);
        let (tau, infeasible) = if f0.iter().all(|&v| v >= -ftol) && meets_strokes(&s0) {
            (tau_ct, false)
        } else {
            let no_box = || ControlError::QpInfeasible {
                t,
                reason: "no forces within the bounds (min > max?), or the QP solvers failed".into(),
            };
            let boxed = match exact_qp(&w, &tau_ct, &limits, None) {
                Ok(x) => x,
                Err(QpFailure::Infeasible) => return Err(no_box()),
                Err(_) => {
                    qp_cached(&mut self.bounds_only, &w, &tau_ct, &limits, None)
                        .ok_or_else(no_box)?
                        .0
                }
            };
            if meets_strokes(&slacks(&boxed).1) {
                (boxed, false)
            } else {
                match exact_qp(&w, &tau_ct, &limits, Some(&stroke_rows)) {
                    Ok(x) => (x, false),
                    Err(QpFailure::Infeasible) => (boxed, true),
                    Err(_) => match qp_cached(
                        &mut self.with_strokes,
                        &w,
                        &tau_ct,
                        &limits,
                        Some(stroke_rows),
                    ) {
                        Some((t, _)) => (t, false),
                        None => (boxed, true),
                    },
                }
            }
        };
        let (fs, ss) = slacks(&tau);
        let mut rep = LimitReport {
            t,
            unconstrained: tau_ct,
            applied: tau,
            stroke_infeasible: infeasible,
            ..Default::default()
        };
        for i in 0..3 {
            rep.force_active[i] = fs[i] < ftol || fs[3 + i] < ftol;
            if use_strokes && !infeasible {
                rep.stroke_active[i] = ss[i] < stol(i) || ss[3 + i] < stol(i);
            }
        }
        Ok(rep)
    }
}

/// The limited controller's QP, `min ½τᵀWτ − (Wτ_ct)ᵀτ` subject to the force bounds and,
/// optionally, `lo ≤ A τ ≤ hi`, solved exactly by the dual active-set method of [`crate::qp`]
/// (a few 3×3 solves). clarabel ([`qp_cached`]) is the fallback should it reach its step cap.
fn exact_qp(
    w: &Mat3,
    tau_ct: &Vec3,
    lim: &ForceLimits,
    strokes: Option<&(Mat3, Vec3, Vec3)>,
) -> Result<Vec3, QpFailure> {
    let a = -(w * tau_ct);
    let mut c = [Vec3::zeros(); 12];
    let mut d = [0.0; 12];
    for i in 0..3 {
        c[i][i] = 1.0;
        d[i] = lim.max[i];
        c[3 + i][i] = -1.0;
        d[3 + i] = -lim.min[i];
    }
    match strokes {
        None => {
            let cb: [Vec3; 6] = std::array::from_fn(|j| c[j]);
            let db: [f64; 6] = std::array::from_fn(|j| d[j]);
            qp::solve(w, &a, &cb, &db).map(|s| s.x)
        }
        Some((am, lo, hi)) => {
            for r in 0..3 {
                let row = am.row(r).transpose();
                c[6 + r] = row;
                d[6 + r] = hi[r];
                c[9 + r] = -row;
                d[9 + r] = -lo[r];
            }
            qp::solve(w, &a, &c, &d).map(|s| s.x)
        }
    }
}

/// A reusable clarabel solver for `min ½τᵀWτ − (Wτ_ct)ᵀτ` subject to the force bounds and,
/// optionally, `lo ≤ A τ ≤ hi` (rows `[τ ≤ max; −τ ≤ −min; (Aτ ≤ hi; −Aτ ≤ −lo)]`). The
/// sparsity pattern is fixed (dense, explicit zeros kept), so after the first step the data
/// are updated in place instead of setting the solver up again.
struct Qp {
    solver: clarabel::solver::DefaultSolver<f64>,
    rows: usize,
}

impl Qp {
    fn data(
        w: &Mat3,
        tau_ct: &Vec3,
        lim: &ForceLimits,
        extra: &Option<(Mat3, Vec3, Vec3)>,
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let p = vec![
            w[(0, 0)],
            w[(0, 1)],
            w[(1, 1)],
            w[(0, 2)],
            w[(1, 2)],
            w[(2, 2)],
        ];
        let lin = -(w * tau_ct);
        let q = vec![lin[0], lin[1], lin[2]];
        let m = if extra.is_some() { 12 } else { 6 };
        let mut a = vec![0.0; 3 * m]; // column-major
        let mut b = vec![0.0; m];
        for i in 0..3 {
            a[i * m + i] = 1.0;
            a[i * m + 3 + i] = -1.0;
            b[i] = lim.max[i];
            b[3 + i] = -lim.min[i];
        }
        if let Some((am, lo, hi)) = extra {
            for r in 0..3 {
                for c in 0..3 {
                    a[c * m + 6 + r] = am[(r, c)];
                    a[c * m + 9 + r] = -am[(r, c)];
                }
                b[6 + r] = hi[r];
                b[9 + r] = -lo[r];
            }
        }
        (p, q, a, b)
    }

    fn new(
        w: &Mat3,
        tau_ct: &Vec3,
        lim: &ForceLimits,
        extra: &Option<(Mat3, Vec3, Vec3)>,
    ) -> Option<Self> {
        use clarabel::algebra::CscMatrix;
        use clarabel::solver::{DefaultSettings, DefaultSolver, NonnegativeConeT};
        let (p, q, a, b) = Self::data(w, tau_ct, lim, extra);
        let m = b.len();
        let pm = CscMatrix::new(3, 3, vec![0, 1, 3, 6], vec![0, 0, 1, 0, 1, 2], p);
        let rowval: Vec<usize> = (0..3).flat_map(|_| 0..m).collect();
        let am = CscMatrix::new(m, 3, vec![0, m, 2 * m, 3 * m], rowval, a);
        // Equilibration off: the data are well scaled (W ~ 1/mass, forces ~ bounds), and it made
        // each updated solve ~3x slower (54 -> 19 µs per step measured here).
        let settings = DefaultSettings {
            verbose: false,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            equilibrate_enable: false,
            ..Default::default()
        };
        let solver = DefaultSolver::new(&pm, &q, &am, &b, &[NonnegativeConeT(m)], settings).ok()?;
        Some(Self { solver, rows: m })
    }

    fn update(
        &mut self,
        w: &Mat3,
        tau_ct: &Vec3,
        lim: &ForceLimits,
        extra: &Option<(Mat3, Vec3, Vec3)>,
    ) -> bool {
        let (p, q, a, b) = Self::data(w, tau_ct, lim, extra);
        self.solver.update_P(&p).is_ok()
            && self.solver.update_q(&q).is_ok()
            && self.solver.update_A(&a).is_ok()
            && self.solver.update_b(&b).is_ok()
    }

    fn solve(&mut self) -> Option<(Vec3, Vec<f64>)> {
        use clarabel::solver::{IPSolver, SolverStatus};
        self.solver.solve();
        match self.solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                let x = &self.solver.solution.x;
                Some((Vec3::new(x[0], x[1], x[2]), self.solver.solution.s.clone()))
            }
            _ => None,
        }
    }
}

/// Solve with a cached solver of the right shape (created on first use).
fn qp_cached(
    cache: &mut Option<Qp>,
    w: &Mat3,
    tau_ct: &Vec3,
    lim: &ForceLimits,
    extra: Option<(Mat3, Vec3, Vec3)>,
) -> Option<(Vec3, Vec<f64>)> {
    let rows = if extra.is_some() { 12 } else { 6 };
    let reused = match cache.as_mut() {
        Some(qp) if qp.rows == rows => qp.update(w, tau_ct, lim, &extra),
        _ => false,
    };
    if !reused {
        *cache = Some(Qp::new(w, tau_ct, lim, &extra)?);
    }
    cache.as_mut()?.solve()
}

impl<R: Reference> ForceLaw for LimitedOperational<R> {
    fn force(&mut self, t: f64, pose: &Pose, velocity: &Vec3) -> Result<Vec3, ForceError> {
        let rep = self.control(t, pose, velocity)?;
        finite_forces(rep.applied)?;
        self.reports.push(rep);
        Ok(rep.applied)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::Baumgarte;
    use crate::error::KinematicsError;
    use crate::reference::report;
    use crate::robot::RobotDescription;

    #[test]
    fn force_limits_are_checked_and_name_the_argument() {
        use ForceLimitsError as E;
        let (lo, hi) = (Vec3::new(-1.0, -2.0, -3.0), Vec3::new(4.0, 5.0, 6.0));
        let ok = ForceLimits::new(lo, hi, 0.2).unwrap();
        assert_eq!((ok.min, ok.max, ok.horizon), (lo, hi, 0.2));
        // Symmetric, and each side overridden on its own.
        let s = ForceLimits::from_options(Some(7.0), None, None, 0.0).unwrap();
        assert_eq!((s.min, s.max), (Vec3::repeat(-7.0), Vec3::repeat(7.0)));
        let s = ForceLimits::from_options(Some(7.0), Some(lo), None, 0.0).unwrap();
        assert_eq!((s.min, s.max), (lo, Vec3::repeat(7.0)));
        let s = ForceLimits::from_options(None, Some(lo), Some(hi), 0.0).unwrap();
        assert_eq!((s.min, s.max), (lo, hi));
        assert_eq!(
            ForceLimits::symmetric(3.0).horizon,
            ForceLimits::DEFAULT_HORIZON
        );
        // Every refusal, each naming its argument.
        let cases = [
            (
                ForceLimits::from_options(Some(-1.0), None, None, 0.0),
                "force_limit",
            ),
            (
                ForceLimits::from_options(Some(f64::NAN), None, None, 0.0),
                "force_limit",
            ),
            (
                ForceLimits::from_options(None, Some(lo), None, 0.0),
                "give force_limit",
            ),
            (
                ForceLimits::from_options(None, None, None, 0.0),
                "give force_limit",
            ),
            (
                ForceLimits::new(Vec3::new(0.0, f64::INFINITY, 0.0), hi, 0.0),
                "force_min[1]",
            ),
            (
                ForceLimits::new(lo, Vec3::new(1.0, 1.0, f64::NAN), 0.0),
                "force_max[2]",
            ),
            (
                ForceLimits::new(hi, lo, 0.0),
                "force_min must be < force_max",
            ),
            // Equal bounds leave no room: refused too.
            (
                ForceLimits::new(lo, Vec3::new(4.0, -2.0, 6.0), 0.0),
                "force_min must be < force_max",
            ),
            (ForceLimits::new(lo, hi, -0.1), "horizon"),
            (ForceLimits::new(lo, hi, f64::INFINITY), "horizon"),
        ];
        for (r, name) in cases {
            let e = r.unwrap_err();
            assert!(e.to_string().starts_with(name), "{e} should name {name}");
        }
        assert!(matches!(
            ForceLimits::new(hi, lo, 0.0),
            Err(E::Inverted { .. })
        ));
    }

    #[test]
    fn joint_ct_imposes_the_commanded_joint_acceleration() {
        // Through the report's quasi-velocity form: v̇ = q̈ must equal the command.
        let r = Robot::reference();
        let c = JointComputedTorque {
            model: r.clone(),
            reference: report::control_test2(&r.home_pose()),
            gains: Gains::default(),
        };
        let x = r.home_pose() + Pose::new(3.0, -2.0, 0.1);
        let v = Vec3::new(0.5, 0.3, -0.05);
        let t = 1.7;
        let tau = c.control(t, &x, &v).unwrap();
        let js = r.joint_state(&x, &v).unwrap();
        let acc = r
            .forward_dynamics_quasi(&js, &tau, &Vec3::zeros(), &Baumgarte::default())
            .unwrap();
        let qdd = Vec3::new(acc.legs[0][1], acc.legs[1][1], acc.legs[2][1]);
        let rs = c.reference.sample(t);
        let (qd, qd_dot, qd_ddot) = joint_reference(&r, &rs).unwrap();
        let (q, j) = r.lengths_and_jacobian(&x).unwrap();
        let expected = qd_ddot + 10.0 * (qd_dot - j * v) + 20.0 * (qd - q);
        assert!(
            (qdd - expected).norm() < 1e-9 * expected.norm().max(1.0),
            "{qdd} vs {expected}"
        );
    }

    #[test]
    fn operational_ct_imposes_the_commanded_acceleration() {
        let mut d = RobotDescription::reference();
        d.gravity = crate::math::Vec2::new(0.0, -9.81);
        let r = Robot::new(d).unwrap();
        let c = OperationalComputedTorque {
            model: r.clone(),
            reference: report::test1(),
            gains: Gains::default(),
        };
        let x = r.home_pose();
        let v = Vec3::new(0.5, 0.3, -0.05);
        let tau = c.control(0.0, &x, &v).unwrap();
        let a = r.forward_dynamics(&x, &v, &tau, &Vec3::zeros()).unwrap();
        assert!((a - c.command(0.0, &x, &v)).norm() < 1e-9);
    }

    #[test]
    fn pd_gravity_holds_still_at_the_reference() {
        let mut d = RobotDescription::reference();
        d.gravity = crate::math::Vec2::new(0.0, -9.81);
        let r = Robot::new(d).unwrap();
        let x = r.home_pose();
        let c = PdGravity {
            model: r.clone(),
            reference: crate::reference::Constant(x),
            gains: Gains::default(),
            feedforward: false,
        };
        let tau = c.control(0.0, &x, &Vec3::zeros()).unwrap();
        assert!(
            r.forward_dynamics(&x, &Vec3::zeros(), &tau, &Vec3::zeros())
                .unwrap()
                .norm()
                < 1e-10
        );
    }

    #[test]
    fn each_failure_is_its_own_variant() {
        let r = Robot::reference();
        let h = r.home_pose();
        let v = Vec3::zeros();
        let reference = report::control_test2(&h);
        let jct = JointComputedTorque {
            model: r.clone(),
            reference: reference.clone(),
            gains: Gains::default(),
        };
        // Regression: a NaN time reached the reference's index arithmetic (a panic).
        for t in [f64::NAN, f64::INFINITY, 1e300] {
            assert!(matches!(
                jct.control(t, &h, &v),
                Err(ControlError::InvalidTime { argument: "t", .. })
            ));
        }
        // A leg of zero length: the model's own error, not a "singularity" string.
        let on_anchor = Pose::new(0.0, 10.0 / 3f64.sqrt(), 0.0);
        assert!(matches!(
            jct.control(0.0, &on_anchor, &v),
            Err(ControlError::Kinematics(KinematicsError::DegenerateLeg {
                leg: 0,
                ..
            }))
        ));
        // A singular J_A (φ = −π/3 on the reference design).
        let singular = Pose::new(50.0, 28.0, -std::f64::consts::FRAC_PI_3);
        assert!(matches!(
            jct.control(0.0, &singular, &v),
            Err(ControlError::Singular { .. })
        ));
        // Bounds with min > max: the QP has no solution.
        let inner = OperationalComputedTorque {
            model: r.clone(),
            reference,
            gains: Gains::default(),
        };
        let bad = ForceLimits {
            min: Vec3::repeat(1.0),
            max: Vec3::repeat(-1.0),
            horizon: 0.0,
        };
        let mut lim = LimitedOperational::new(inner, bad);
        assert!(matches!(
            lim.control(0.0, &h, &v),
            Err(ControlError::QpInfeasible { .. })
        ));
        // Through the ForceLaw interface the message survives.
        assert!(
            lim.force(0.0, &h, &v)
                .unwrap_err()
                .0
                .contains("QP has no solution")
        );
    }

    #[test]
    fn limited_controller_respects_bounds_and_reports() {
        let r = Robot::reference();
        let inner = OperationalComputedTorque {
            model: r.clone(),
            reference: report::test1(),
            gains: Gains::default(),
        };
        let free = inner.control(0.0, &r.home_pose(), &Vec3::zeros()).unwrap();
        let lim = 0.5 * free.abs().max();
        let mut c = LimitedOperational::new(inner, ForceLimits::symmetric(lim));
        let rep = c.control(0.0, &r.home_pose(), &Vec3::zeros()).unwrap();
        // The cached solver gives the same answer on the second call.
        assert!(
            (c.control(0.0, &r.home_pose(), &Vec3::zeros())
                .unwrap()
                .applied
                - rep.applied)
                .norm()
                < 1e-6 * lim
        );
        assert!(rep.applied.iter().all(|f| f.abs() <= lim * (1.0 + 1e-6)));
        assert!(rep.any_active() && rep.force_active.iter().any(|&a| a));
        // Loose bounds: the QP returns the unconstrained forces.
        let inner = OperationalComputedTorque {
            model: r.clone(),
            reference: report::test1(),
            gains: Gains::default(),
        };
        let mut c = LimitedOperational::new(inner, ForceLimits::symmetric(1e6));
        let rep = c.control(0.0, &r.home_pose(), &Vec3::zeros()).unwrap();
        assert!((rep.applied - free).norm() < 1e-6 * free.norm() && !rep.any_active());
    }

    /// The shortcuts are exact: where τ_ct meets the limits it is applied without a solve, and
    /// where the box's optimum meets the strokes it is applied without the whole QP — each the
    /// optimum clarabel finds for the whole problem.
    #[test]
    fn exact_qp_equals_clarabel_on_the_controller_problems() {
        // The box QP and the 12-row QP (bounds and predicted strokes) at states around the
        // reference design's home, with bounds that cut the computed-torque forces: the exact
        // dual active-set optimum against clarabel's interior-point one.
        let r = Robot::reference();
        let inner = OperationalComputedTorque {
            model: r.clone(),
            reference: report::test1(),
            gains: Gains::default(),
        };
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let (mut boxes, mut strokes, mut clarabel_infeasible) = (0, 0, 0);
        for _ in 0..300 {
            let x = r.home_pose() + Pose::new(15.0 * rnd(), 10.0 * rnd(), 0.4 * rnd());
            let v = Vec3::new(20.0 * rnd(), 20.0 * rnd(), rnd());
            let Ok(tau_ct) = inner.control(0.0, &x, &v) else {
                continue;
            };
            let Ok(d) = r.minimal_dynamics(&x, &v, &Vec3::zeros()) else {
                continue;
            };
            let minv = d.mass.try_inverse().unwrap();
            let w = d.jacobian * minv * d.jacobian.transpose();
            let w = 0.5 * (w + w.transpose());
            let lim = ForceLimits::symmetric((0.2 + 0.6 * rnd().abs()) * tau_ct.abs().max());
            let scale = tau_ct.norm();
            let exact = exact_qp(&w, &tau_ct, &lim, None).unwrap();
            let (cl, _) = qp_cached(&mut None, &w, &tau_ct, &lim, None).unwrap();
            assert!((exact - cl).norm() <= 1e-6 * scale, "box: {exact} vs {cl}");
            boxes += 1;
            // Stroke rows that cut the box optimum (the predicted lengths around it).
            let am = (1e-3 * rnd().abs() + 1e-4) * w;
            let pred = am * exact;
            let lo = pred - Vec3::from_fn(|_, _| 0.5 * rnd().abs() * pred.abs().max());
            let hi = pred - Vec3::from_fn(|_, _| 0.5 * rnd() * pred.abs().max());
            let rows = (am, lo.inf(&hi), lo.sup(&hi));
            // The stroke rows are small (½h²·W), so clarabel's feasibility tolerance allows it
            // to sit ~1e-4 (relative) off the vertex: compare the objectives and feasibility
            // (the exact optimum may not be worse) and the points loosely.
            let objective = |x: &Vec3| 0.5 * (x - tau_ct).dot(&(w * (x - tau_ct)));
            let feasible = |x: &Vec3| {
                let p = rows.0 * x;
                (0..3).all(|i| {
                    let (rt, ft) = (1e-9 * rows.2[i].abs().max(1.0), 1e-9 * scale);
                    p[i] <= rows.2[i] + rt
                        && p[i] >= rows.1[i] - rt
                        && x[i] <= lim.max[i] + ft
                        && x[i] >= lim.min[i] - ft
                })
            };
            match (
                exact_qp(&w, &tau_ct, &lim, Some(&rows)),
                qp_cached(&mut None, &w, &tau_ct, &lim, Some(rows)),
            ) {
                (Ok(e), Some((c, _))) => {
                    assert!(
                        feasible(&e),
                        "strokes: {e} infeasible: A e = {}, rows {:?}",
                        rows.0 * e,
                        (rows.1, rows.2)
                    );
                    // clarabel's point may break a stroke row by more than 1e-9 (its tolerance
                    // is not relative to these small rows): compare only where it is feasible.
                    if feasible(&c) {
                        assert!(
                            objective(&e) <= objective(&c) + 1e-7 * objective(&c).max(1.0),
                            "strokes: {e} ({}) worse than clarabel's {c} ({})",
                            objective(&e),
                            objective(&c)
                        );
                        assert!((e - c).norm() <= 1e-3 * scale, "strokes: {e} vs {c}");
                        strokes += 1;
                    } else {
                        clarabel_infeasible += 1;
                    }
                }
                (Err(QpFailure::Infeasible), None) => {}
                (Ok(e), None) => {
                    assert!(feasible(&e), "exact: {e} infeasible; clarabel failed");
                    clarabel_infeasible += 1;
                }
                // The random rows can leave a sliver of a feasible set (or none) that clarabel
                // approaches within its tolerance: its point must then break a row.
                (Err(QpFailure::Infeasible), Some((c, _))) => {
                    assert!(
                        !feasible(&c),
                        "exact: infeasible; clarabel: {c} is feasible"
                    );
                    clarabel_infeasible += 1;
                }
                (e, c) => panic!("the solvers disagree: {e:?} vs {c:?}"),
            }
        }
        eprintln!(
            "{boxes} box problems, {strokes} stroke problems compared, {clarabel_infeasible} \
             where clarabel's point breaks a stroke row or clarabel failed"
        );
        assert!(
            boxes > 200 && strokes > 100,
            "{boxes} box and {strokes} stroke problems"
        );
    }

    #[test]
    fn limited_controller_shortcuts_equal_the_whole_qp() {
        let r = Robot::reference();
        let inner = || OperationalComputedTorque {
            model: r.clone(),
            reference: report::test1(),
            gains: Gains::default(),
        };
        let x = r.home_pose() + Pose::new(2.0, -1.0, 0.1);
        let v = Vec3::new(0.5, 0.2, -0.05);
        let free = inner().control(0.0, &x, &v).unwrap();
        for lim in [1e6, 0.7 * free.abs().max(), 0.3 * free.abs().max()] {
            let mut c = LimitedOperational::new(inner(), ForceLimits::symmetric(lim));
            let rep = c.control(0.0, &x, &v).unwrap();
            if lim == 1e6 {
                assert_eq!(rep.applied, free); // no solve: bit for bit
            }
            // The whole QP, solved by clarabel.
            let d = r.minimal_dynamics(&x, &v, &Vec3::zeros()).unwrap();
            let minv = d.mass.try_inverse().unwrap();
            let w = d.jacobian * minv * d.jacobian.transpose();
            let w = 0.5 * (w + w.transpose());
            let jd = r.jacobian_derivative(&x, &v).unwrap();
            let b = jd * v - d.jacobian * (minv * d.bias);
            let hz = c.limits.horizon;
            let cc = 0.5 * hz * hz;
            let base = d.lengths + d.jacobian * v * hz + cc * b;
            let s = r.strokes();
            let rows = (
                cc * w,
                Vec3::from_fn(|i, _| s[i].min - base[i]),
                Vec3::from_fn(|i, _| s[i].max - base[i]),
            );
            let mut cache = None;
            let (whole, _) = qp_cached(
                &mut cache,
                &w,
                &free,
                &ForceLimits::symmetric(lim),
                Some(rows),
            )
            .unwrap();
            assert!(
                (rep.applied - whole).norm() < 1e-6 * lim.min(free.norm()),
                "{lim}: {} vs {whole}",
                rep.applied
            );
        }
    }
}
