//! Dynamics (docs/model.md §7, report §3): the legs' and platform's inertia and Coriolis matrices,
//! kinetic energy, forward dynamics in three forms that agree to round-off, inverse dynamics
//! and the joint reaction forces.
//!
//! Coordinates. Leg `i` has `ξ_i = (θ_i, q_i)`: its absolute angle (the base joint) and its
//! length (the actuated joint). The platform has `x = (x, y, φ)`. The 9-coordinate forms
//! (KKT, quasi-velocities) use `ξ = (θ1, q1, θ2, q2, θ3, q3)` and `x` together, tied by the
//! six loop-closure constraints `Φ_i = B_i + q_i·u(θ_i) − (p + R(φ)·P_i) = 0`; the minimal
//! form uses `x` alone (`ξ` is then the inverse kinematics of `x`).
//!
//! Forces. `τ_i` acts along leg `i` (on `q_i`). Gravity and viscous friction come from the
//! [`Robot`]'s description; an external wrench `w = (F_x, F_y, M_z)` acts on the platform at
//! its frame origin, in the base frame. The joint reaction `λ_i` is the force leg `i` exerts on
//! the platform at its joint, in the base frame.

use crate::domain::check_result;
use crate::error::KinematicsError;
use crate::kinematics::check_finite;
use crate::math::{Lane, Lanes, Mat, Mat2, Mat3, Pose, Vec2, Vec3, lanes, perp, sum3};
use crate::robot::{LegConstants, Robot};
use crate::state::{JointState, LegLanes, State};

/// Accelerations of all 9 coordinates and the joint reactions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstrainedAcceleration {
    /// `(θ̈_i, q̈_i)` per leg.
    pub legs: [Vec2; 3],
    /// Platform acceleration `ẍ`.
    pub platform: Vec3,
    /// `λ_i`: the force leg `i` exerts on the platform at its joint (base frame).
    pub reactions: [Vec2; 3],
}

/// Baumgarte stabilisation of the acceleration-level constraint:
/// `Φ̈ + 2α·Φ̇ + β²·Φ = 0` instead of `Φ̈ = 0` (both 0: none).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Baumgarte {
    /// Velocity gain `α` (1/s).
    pub alpha: f64,
    /// Position gain `β` (1/s).
    pub beta: f64,
}

/// Everything the minimal form computes at one state: `M(x)·ẍ + h(x, ẋ) = J_Aᵀ·τ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinimalDynamics {
    /// `M(x)`, symmetric positive definite.
    pub mass: Mat3,
    /// `h(x, ẋ)`: Coriolis and centrifugal terms minus gravity, friction and the wrench.
    pub bias: Vec3,
    /// `J_A(x)`.
    pub jacobian: Mat3,
    /// Per leg, `ξ̇_i = (θ̇_i, q̇_i)`.
    pub leg_rates: [Vec2; 3],
    /// Leg lengths `q`.
    pub lengths: Vec3,
}

/// Everything a simulation records at one sample, from one pass over the legs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionSummary {
    /// Leg lengths `q`.
    pub lengths: Vec3,
    /// Leg rates `q̇`.
    pub leg_rates: Vec3,
    /// Absolute leg angles `θ_i` (base joints).
    pub angles: Vec3,
    /// Joint reactions `λ_i` (force of leg `i` on the platform).
    pub reactions: [Vec2; 3],
    /// Kinetic energy.
    pub kinetic_energy: f64,
    /// Gravity's potential energy.
    pub potential_energy: f64,
    /// `det J_A`.
    pub det_jacobian: f64,
}

/// `$robot.$f::<GRAVITY, DAMPING>(args)` with the robot's gravity and friction flags as
/// constants, so that the terms a design lacks are compiled out of its loops.
macro_rules! with_terms {
    ($robot:ident . $f:ident ( $($arg:expr),* )) => {
        match ($robot.has_gravity(), $robot.has_damping()) {
            (false, false) => $robot.$f::<false, false>($($arg),*),
            (true, false) => $robot.$f::<true, false>($($arg),*),
            (false, true) => $robot.$f::<false, true>($($arg),*),
            (true, true) => $robot.$f::<true, true>($($arg),*),
        }
    };
    ($robot:ident . $f:ident :: <$t:ty> ( $($arg:expr),* )) => {
        match ($robot.has_gravity(), $robot.has_damping()) {
            (false, false) => $robot.$f::<false, false, $t>($($arg),*),
            (true, false) => $robot.$f::<true, false, $t>($($arg),*),
            (false, true) => $robot.$f::<false, true, $t>($($arg),*),
            (true, true) => $robot.$f::<true, true, $t>($($arg),*),
        }
    };
}

impl Robot {
    /// The entry points' common first step: the named inputs checked (finite, within the
    /// domain), then the per-state stage at `(pose, velocity)`.
    #[inline(always)]
    fn checked_state<const N: usize>(
        &self,
        pose: &Pose,
        velocity: &Vec3,
        inputs: [(&'static str, &Vec3); N],
    ) -> Result<State, KinematicsError> {
        Ok(self
            .checked_lanes_with(pose, velocity, inputs)?
            .state(pose, velocity))
    }

    /// [`Self::checked_state`] as the legs' lanes (for the entry points that never store the
    /// legs).
    #[inline(always)]
    fn checked_lanes_with<const N: usize>(
        &self,
        pose: &Pose,
        velocity: &Vec3,
        inputs: [(&'static str, &Vec3); N],
    ) -> Result<LegLanes, KinematicsError> {
        for (argument, v) in inputs {
            check_finite(argument, v)?;
        }
        self.checked_lanes(pose, velocity)
    }

    /// Leg `i`'s inertia matrix `B_i(q) = [[a + m2 q² − m2 d2 q, 0], [0, m2]]` over `(θ_i, q_i)`,
    /// `a = m1·d1²/3 + m2·d2²/3`.
    #[inline]
    pub fn leg_inertia(&self, leg: usize, q: f64) -> Mat2 {
        let c = &self.leg_constants()[leg];
        Mat2::new(angle_inertia(c, q), 0.0, 0.0, c.m2)
    }

    /// Leg `i`'s Coriolis matrix `C_i = [[m2 s q̇, m2 s θ̇], [−m2 s θ̇, 0]]`, `s = q − d2/2`
    /// (the same form for every leg: the report's leg-3 matrix is an erratum). `Ḃ_i − 2C_i`
    /// is skew.
    #[inline]
    pub fn leg_coriolis(&self, leg: usize, q: f64, leg_rates: &Vec2) -> Mat2 {
        let ms = coriolis_factor(&self.leg_constants()[leg], q);
        Mat2::new(
            ms * leg_rates[1],
            ms * leg_rates[0],
            -ms * leg_rates[0],
            0.0,
        )
    }

    /// The platform's inertia matrix `B_E = diag(m_E, m_E, I_E)`.
    #[inline]
    pub fn platform_mass_matrix(&self) -> Mat3 {
        let p = self.platform_inertia();
        Mat3::from_diagonal(&Vec3::new(p.mass, p.mass, p.inertia))
    }

    /// Generalised forces `Q_i` on leg `i` other than the actuator and the constraint, over
    /// `(θ_i, q_i)`: gravity on the leg's first moment `m1·d1/2 + m2·(q − d2/2)`, and the
    /// joints' viscous friction (the platform joint's torque on the leg side).
    #[inline]
    fn leg_forces(&self, i: usize, q: f64, u: &Vec2, rates: &Vec2, phid: f64) -> Vec2 {
        let c = &self.leg_constants()[i];
        let f =
            with_terms!(self.leg_forces_with::<f64>(c, q, [u.x, u.y], [rates[0], rates[1]], phid));
        Vec2::new(f[0], f[1])
    }

    /// [`Self::leg_forces`] for one leg (`T = f64`) or the three ([`Lanes`]), with leg
    /// direction `u` and rates `(θ̇, q̇)`.
    #[inline(always)]
    fn leg_forces_with<const GRAVITY: bool, const DAMPING: bool, T: Lane>(
        &self,
        c: &LegConstants<T>,
        q: T,
        u: [T; 2],
        rates: [T; 2],
        phid: f64,
    ) -> [T; 2] {
        let mut f = [T::from(0.0), T::from(0.0)];
        if GRAVITY {
            let g = self.gravity();
            // n = perp(u).
            let (g_n, g_u) = (-u[1] * g.x + u[0] * g.y, u[0] * g.x + u[1] * g.y);
            f = [(c.c0 + c.m2 * q) * g_n, c.m2 * g_u];
        }
        if DAMPING {
            f[0] -= c.base_joint * rates[0] + platform_joint_friction(c, rates[0], phid);
            f[1] -= c.actuated * rates[1];
        }
        f
    }

    /// Generalised forces `Q_E` on the platform other than the constraints: gravity, the
    /// wrench and the platform joints' friction reactions.
    #[inline]
    fn platform_forces(&self, wrench: &Vec3, theta_rates: &Vec3, phid: f64) -> Vec3 {
        let mut f = self.platform_external_forces(wrench);
        if self.has_damping() {
            let c = self.leg_constants();
            f[2] += (0..3)
                .map(|i| platform_joint_friction(&c[i], theta_rates[i], phid))
                .sum::<f64>();
        }
        f
    }

    /// The part of `Q_E` that does not depend on the legs: the wrench and gravity.
    #[inline(always)]
    fn platform_external_forces(&self, wrench: &Vec3) -> Vec3 {
        let mut f = *wrench;
        if self.has_gravity() {
            let m = self.platform_inertia().mass;
            let g = self.gravity();
            f[0] += m * g.x;
            f[1] += m * g.y;
        }
        f
    }

    /// `B_i·ξ̈_i + C_i·ξ̇_i − Q_i` of a leg at a state, for leg accelerations `xi_dd`: one leg
    /// (`T = f64`) or the three ([`Lanes`]).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn leg_residual_with<const GRAVITY: bool, const DAMPING: bool, T: Lane>(
        &self,
        c: &LegConstants<T>,
        q: T,
        u: [T; 2],
        rates: [T; 2],
        xi_dd: [T; 2],
        phid: f64,
    ) -> [T; 2] {
        let [thd, qd] = rates;
        let ms = coriolis_factor(c, q);
        let q_leg = self.leg_forces_with::<GRAVITY, DAMPING, T>(c, q, u, rates, phid);
        [
            angle_inertia(c, q) * xi_dd[0] + ms * qd * thd * 2.0 - q_leg[0],
            c.m2 * xi_dd[1] - ms * thd * thd - q_leg[1],
        ]
    }

    /// [`Self::leg_residual_with`] of the three legs at their lanes' state, for leg
    /// accelerations `xi_dd` (`(θ̈, q̈)` lanes).
    #[inline(always)]
    fn lanes_residual<const GRAVITY: bool, const DAMPING: bool>(
        &self,
        l: &LegLanes,
        xi_dd: [Lanes; 2],
        phid: f64,
    ) -> [Lanes; 2] {
        let c = &self.lane_constants().legs;
        let rates = [l.angle_rate, l.length_rate];
        self.leg_residual_with::<GRAVITY, DAMPING, Lanes>(
            c,
            l.length,
            l.direction,
            rates,
            xi_dd,
            phid,
        )
    }

    /// The minimal-coordinate dynamics `M(x)·ẍ + h(x, ẋ, w) = J_Aᵀ·τ` at one state:
    /// `M = B_E + Σ W_iᵀ B_i W_i` with `W_i = ∂(θ_i, q_i)/∂x`, and
    /// `h = Σ W_iᵀ (B_i·Ẇ_i ẋ + C_i·ξ̇_i − Q_i) − Q_E`. No direct kinematics; no allocation.
    pub fn minimal_dynamics(
        &self,
        pose: &Pose,
        velocity: &Vec3,
        wrench: &Vec3,
    ) -> Result<MinimalDynamics, KinematicsError> {
        let s = self.checked_state(pose, velocity, [("wrench", wrench)])?;
        Ok(self.minimal_dynamics_at(&s, wrench))
    }

    /// [`Self::minimal_dynamics`] at a computed [`State`] (`wrench` must be finite).
    #[inline]
    pub fn minimal_dynamics_at(&self, s: &State, wrench: &Vec3) -> MinimalDynamics {
        let l = LegLanes::of(s);
        let (m, rhs) = self.minimal_terms(&l, s.velocity[2], &Vec3::zeros(), wrench);
        MinimalDynamics {
            mass: Mat3::new(m[0], m[1], m[2], m[1], m[3], m[4], m[2], m[4], m[5]),
            bias: -rhs,
            jacobian: s.jacobian(),
            leg_rates: std::array::from_fn(|i| s.legs[i].rates()),
            lengths: s.lengths(),
        }
    }

    /// `M` (its upper triangle `m00, m01, m02, m11, m12, m22`) and `J_Aᵀ·τ − h` at a state,
    /// the three legs' terms side by side ([`Lanes`]) and summed at the end.
    #[inline(always)]
    fn minimal_terms(
        &self,
        l: &LegLanes,
        phid: f64,
        force: &Vec3,
        wrench: &Vec3,
    ) -> ([f64; 6], Vec3) {
        with_terms!(self.minimal_terms_with(l, phid, force, wrench))
    }

    #[inline(always)]
    fn minimal_terms_with<const GRAVITY: bool, const DAMPING: bool>(
        &self,
        l: &LegLanes,
        phid: f64,
        force: &Vec3,
        wrench: &Vec3,
    ) -> ([f64; 6], Vec3) {
        let c = &self.lane_constants().legs;
        let [wt0, wt1, wt2] = l.angle_row;
        let [wq0, wq1] = l.direction;
        let wq2 = l.length_row_phi;
        let m = self.mass_lanes(l);
        // J_Aᵀτ − h = Q_E + Σ_i (τ_i w_q,i − W_iᵀ(B_i·Ẇ_i ẋ + C_i·ξ̇_i − Q_i)).
        let rho = self.lanes_residual::<GRAVITY, DAMPING>(l, l.acceleration_bias, phid);
        let f = lanes(|i| force[i]) - rho[1];
        let mut torque = f * wq2 - rho[0] * wt2;
        if DAMPING {
            torque += platform_joint_friction(c, l.angle_rate, phid);
        }
        let rhs = self.platform_external_forces(wrench)
            + Vec3::new(
                sum3(f * wq0 - rho[0] * wt0),
                sum3(f * wq1 - rho[0] * wt1),
                sum3(torque),
            );
        (m, rhs)
    }

    /// `M = B_E + Σ_i (I_θ,i w_θ,i w_θ,iᵀ + m2,i w_q,i w_q,iᵀ)` from the legs' lanes (its upper
    /// triangle `m00, m01, m02, m11, m12, m22`): the part of [`Self::minimal_terms`] that
    /// depends on the pose only.
    #[inline(always)]
    fn mass_lanes(&self, l: &LegLanes) -> [f64; 6] {
        let c = &self.lane_constants().legs;
        let i_theta = angle_inertia(c, l.length);
        let [wt0, wt1, wt2] = l.angle_row;
        let [wq0, wq1] = l.direction;
        let wq2 = l.length_row_phi;
        let (it0, it1, it2) = (i_theta * wt0, i_theta * wt1, i_theta * wt2);
        let (mq0, mq1, mq2) = (c.m2 * wq0, c.m2 * wq1, c.m2 * wq2);
        let p = self.platform_inertia();
        [
            p.mass + sum3(it0 * wt0 + mq0 * wq0),
            sum3(it0 * wt1 + mq0 * wq1),
            sum3(it0 * wt2 + mq0 * wq2),
            p.mass + sum3(it1 * wt1 + mq1 * wq1),
            sum3(it1 * wt2 + mq1 * wq2),
            p.inertia + sum3(it2 * wt2 + mq2 * wq2),
        ]
    }

    /// The quantities a simulation records at a state `(x, ẋ, ẍ)` under forces `τ` (see
    /// [`MotionSummary`]), from one pass over the legs; the same values as
    /// [`Self::reaction_forces`], [`Self::kinetic_energy`], [`Self::potential_energy`] and
    /// [`Self::singularity_det`].
    pub fn motion_summary(
        &self,
        pose: &Pose,
        velocity: &Vec3,
        acceleration: &Vec3,
        force: &Vec3,
    ) -> Result<MotionSummary, KinematicsError> {
        let inputs = [("acceleration", acceleration), ("force", force)];
        let l = self.checked_lanes_with(pose, velocity, inputs)?;
        Ok(self.motion_summary_lanes(&l, pose, velocity, acceleration, force))
    }

    /// [`Self::motion_summary`] at a computed [`State`].
    pub fn motion_summary_at(&self, s: &State, acceleration: &Vec3, force: &Vec3) -> MotionSummary {
        let l = LegLanes::of(s);
        self.motion_summary_lanes(&l, &s.pose, &s.velocity, acceleration, force)
    }

    /// [`Self::motion_summary`] from the legs' lanes at `(pose, velocity)`.
    #[inline(always)]
    pub(crate) fn motion_summary_lanes(
        &self,
        l: &LegLanes,
        pose: &Pose,
        velocity: &Vec3,
        acceleration: &Vec3,
        force: &Vec3,
    ) -> MotionSummary {
        let q = l.length.to_array();
        let [ux, uy] = l.direction.map(|x| x.to_array());
        let qd = l.length_rate.to_array();
        MotionSummary {
            lengths: Vec3::new(q[0], q[1], q[2]),
            leg_rates: Vec3::new(qd[0], qd[1], qd[2]),
            angles: Vec3::from_fn(|i, _| crate::math::atan2(uy[i], ux[i])),
            reactions: self.reactions_lanes(l, velocity[2], acceleration, force),
            kinetic_energy: self.kinetic_energy_lanes(l, velocity),
            potential_energy: self.potential_energy_lanes(l, pose),
            det_jacobian: l.jacobian().determinant(),
        }
    }

    /// The mass matrix `M(x)` of the minimal form (positive definite everywhere, also on the
    /// singular loci).
    pub fn mass_matrix(&self, pose: &Pose) -> Result<Mat3, KinematicsError> {
        let l = self.checked_lanes(pose, &Vec3::zeros())?;
        let [m00, m01, m02, m11, m12, m22] = self.mass_lanes(&l);
        let m = Mat3::new(m00, m01, m02, m01, m11, m12, m02, m12, m22);
        check_result("mass matrix", m.iter())?;
        Ok(m)
    }

    /// Forward dynamics in minimal coordinates (the fast path): `ẍ = M⁻¹(J_Aᵀ τ − h)`.
    /// Works through `det J_A = 0`.
    ///
    /// ```
    /// use rpr3_core::{Robot, Vec3};
    /// let robot = Robot::reference();
    /// let acc = robot.forward_dynamics(&robot.home_pose(), &Vec3::zeros(), &Vec3::new(1.0, 0.0, 0.0), &Vec3::zeros()).unwrap();
    /// assert!(acc.norm() > 0.0);
    /// ```
    pub fn forward_dynamics(
        &self,
        pose: &Pose,
        velocity: &Vec3,
        force: &Vec3,
        wrench: &Vec3,
    ) -> Result<Vec3, KinematicsError> {
        check_finite("force", force)?;
        check_finite("wrench", wrench)?;
        let l = self.checked_lanes(pose, velocity)?;
        self.forward_dynamics_lanes(&l, pose, velocity[2], force, wrench)
    }

    /// [`Self::forward_dynamics`] at a computed [`State`] (`force` and `wrench` finite).
    #[inline]
    pub fn forward_dynamics_at(
        &self,
        s: &State,
        force: &Vec3,
        wrench: &Vec3,
    ) -> Result<Vec3, KinematicsError> {
        self.forward_dynamics_lanes(&LegLanes::of(s), &s.pose, s.velocity[2], force, wrench)
    }

    /// [`Self::forward_dynamics`] from the legs' lanes at `pose` (the hot path: the legs are
    /// never stored).
    #[inline(always)]
    pub(crate) fn forward_dynamics_lanes(
        &self,
        l: &LegLanes,
        pose: &Pose,
        phid: f64,
        force: &Vec3,
        wrench: &Vec3,
    ) -> Result<Vec3, KinematicsError> {
        let (m, rhs) = self.minimal_terms(l, phid, force, wrench);
        let acc = solve_spd3(&m, &rhs).ok_or(KinematicsError::Singular {
            pose: [pose[0], pose[1], pose[2]],
            iteration: 0,
            measure: 0.0,
            threshold: 0.0,
        })?;
        check_result("acceleration", acc.iter())?;
        Ok(acc)
    }

    /// Kinetic energy `T = ½ẋᵀB_Eẋ + Σ ½ξ̇_iᵀB_iξ̇_i` (from the leg rates, not from `M`).
    pub fn kinetic_energy(&self, pose: &Pose, velocity: &Vec3) -> Result<f64, KinematicsError> {
        let t = self.kinetic_energy_lanes(&self.checked_lanes(pose, velocity)?, velocity);
        check_result("kinetic energy", [t].iter())?;
        Ok(t)
    }

    /// [`Self::kinetic_energy`] at a computed [`State`].
    #[inline]
    pub fn kinetic_energy_at(&self, s: &State) -> f64 {
        self.kinetic_energy_lanes(&LegLanes::of(s), &s.velocity)
    }

    /// [`Self::kinetic_energy`] from the legs' lanes.
    #[inline(always)]
    pub(crate) fn kinetic_energy_lanes(&self, l: &LegLanes, v: &Vec3) -> f64 {
        let p = self.platform_inertia();
        let c = &self.lane_constants().legs;
        let (thd, qd) = (l.angle_rate, l.length_rate);
        let legs = (angle_inertia(c, l.length) * thd * thd + c.m2 * qd * qd) * 0.5;
        0.5 * (p.mass * (v[0] * v[0] + v[1] * v[1]) + p.inertia * v[2] * v[2]) + sum3(legs)
    }

    /// Potential energy of gravity, `V = −g·Σ_bodies m·c` (zero at the base origin), with the
    /// cylinder's centre at `B_i + (d1/2)·u_i`, the piston's at `B_i + (q_i − d2/2)·u_i` and
    /// the platform's mass at its frame origin.
    pub fn potential_energy(&self, pose: &Pose) -> Result<f64, KinematicsError> {
        let v = self.potential_energy_lanes(&self.checked_lanes(pose, &Vec3::zeros())?, pose);
        check_result("potential energy", [v].iter())?;
        Ok(v)
    }

    /// [`Self::potential_energy`] at a computed [`State`]: per leg
    /// `−(m1 + m2)·g·B_i − (m1·d1/2 + m2·(q_i − d2/2))·g·u_i`.
    #[inline]
    pub fn potential_energy_at(&self, s: &State) -> f64 {
        self.potential_energy_lanes(&LegLanes::of(s), &s.pose)
    }

    /// [`Self::potential_energy`] from the legs' lanes.
    #[inline(always)]
    pub(crate) fn potential_energy_lanes(&self, l: &LegLanes, pose: &Pose) -> f64 {
        if !self.has_gravity() {
            return 0.0;
        }
        let g = self.gravity();
        let k = self.lane_constants();
        let c = &k.legs;
        let [ux, uy] = l.direction;
        let legs = c.mass * (k.base[0] * g.x + k.base[1] * g.y)
            + (c.c0 + c.m2 * l.length) * (ux * g.x + uy * g.y);
        -self.platform_inertia().mass * g.dot(&Vec2::new(pose[0], pose[1])) - sum3(legs)
    }

    /// Power dissipated by the viscous friction at a state (≥ 0).
    pub fn dissipation(&self, pose: &Pose, velocity: &Vec3) -> Result<f64, KinematicsError> {
        let s = self.state(pose, velocity)?;
        let d = self.damping();
        Ok(s.legs
            .iter()
            .enumerate()
            .map(|(i, k)| {
                let (thd, qd) = (k.angle_rate, k.length_rate);
                d.actuated[i] * qd * qd
                    + d.base_joint[i] * thd * thd
                    + d.platform_joint[i] * (thd - velocity[2]).powi(2)
            })
            .sum())
    }

    /// Inverse dynamics: the actuator forces `τ = J_A⁻ᵀ (M ẍ + h)` for `(x, ẋ, ẍ)`. Needs
    /// `J_A` regular: fails with [`KinematicsError::Singular`] on a singularity.
    pub fn inverse_dynamics(
        &self,
        pose: &Pose,
        velocity: &Vec3,
        acceleration: &Vec3,
        wrench: &Vec3,
    ) -> Result<Vec3, KinematicsError> {
        let inputs = [("acceleration", acceleration), ("wrench", wrench)];
        let s = self.checked_state(pose, velocity, inputs)?;
        self.inverse_dynamics_at(&s, acceleration, wrench)
    }

    /// [`Self::inverse_dynamics`] at a computed [`State`]: `J_Aᵀτ = f` with
    /// `f = Σ W_iᵀ(B_i ξ̈_i + C_i ξ̇_i − Q_i) + B_E ẍ − Q_E`, solved by the rows' cross products
    /// (`τ_0 = f·(w_1 × w_2) / det J_A`, …) after the singularity test of
    /// [`Robot::singularity_measure`] against [`crate::kinematics::SINGULAR_MEASURE`].
    #[inline]
    pub fn inverse_dynamics_at(
        &self,
        s: &State,
        acceleration: &Vec3,
        wrench: &Vec3,
    ) -> Result<Vec3, KinematicsError> {
        let f = self.residual_forces(s, acceleration, wrench);
        let [a, b, c] = &s.legs;
        let (bc, ca, ab) = (
            b.length_row.cross(&c.length_row),
            c.length_row.cross(&a.length_row),
            a.length_row.cross(&b.length_row),
        );
        let det = a.length_row.dot(&bc);
        self.check_regular(&s.jacobian(), det, &s.pose)?;
        let tau = Vec3::new(f.dot(&bc), f.dot(&ca), f.dot(&ab)) / det;
        check_result("force", tau.iter())?;
        Ok(tau)
    }

    /// `f = Σ W_iᵀ(B_i ξ̈_i + C_i ξ̇_i − Q_i) + B_E ẍ − Q_E` at a state for `ẍ` (the terms
    /// chosen once for the design, as in [`Self::mass_and_bias`]).
    #[inline(always)]
    fn residual_forces(&self, s: &State, acceleration: &Vec3, wrench: &Vec3) -> Vec3 {
        with_terms!(self.residual_forces_with(s, acceleration, wrench))
    }

    #[inline(always)]
    fn residual_forces_with<const GRAVITY: bool, const DAMPING: bool>(
        &self,
        s: &State,
        acceleration: &Vec3,
        wrench: &Vec3,
    ) -> Vec3 {
        let phid = s.velocity[2];
        let p = self.platform_inertia();
        let mut f = Vec3::new(
            p.mass * acceleration[0],
            p.mass * acceleration[1],
            p.inertia * acceleration[2],
        ) - self.platform_forces(wrench, &s.angle_rates(), phid);
        for (k, c) in s.legs.iter().zip(self.leg_constants()) {
            let xi_dd = k.accelerations(acceleration);
            let (u, rates) = (k.direction, [k.angle_rate, k.length_rate]);
            let rho = self.leg_residual_with::<GRAVITY, DAMPING, f64>(
                c,
                k.length,
                [u.x, u.y],
                rates,
                [xi_dd[0], xi_dd[1]],
                phid,
            );
            f += rho[0] * k.angle_row + rho[1] * k.length_row;
        }
        f
    }

    /// The joint reactions `λ_i` (force of leg `i` on the platform, base frame) for a motion
    /// `(x, ẋ, ẍ)` under actuator forces `τ`, from each leg's own equations
    /// `(H J_i)ᵀ λ_i = Q_i + (0, τ_i) − B_i ξ̈_i − C_i ξ̇_i`. Needs no inversion of `J_A`.
    pub fn reaction_forces(
        &self,
        pose: &Pose,
        velocity: &Vec3,
        acceleration: &Vec3,
        force: &Vec3,
    ) -> Result<[Vec2; 3], KinematicsError> {
        let inputs = [("acceleration", acceleration), ("force", force)];
        let l = self.checked_lanes_with(pose, velocity, inputs)?;
        Ok(self.reactions_lanes(&l, velocity[2], acceleration, force))
    }

    /// [`Self::reaction_forces`] at a computed [`State`].
    #[inline]
    pub fn reaction_forces_at(&self, s: &State, acceleration: &Vec3, force: &Vec3) -> [Vec2; 3] {
        self.reactions_lanes(&LegLanes::of(s), s.velocity[2], acceleration, force)
    }

    /// The reactions from the legs' lanes: `λ_i = ρ_q·u_i + (ρ_θ/q_i)·n_i` with
    /// `ρ = (0, τ_i) − (B_i ξ̈_i + C_i ξ̇_i − Q_i)`.
    #[inline(always)]
    pub(crate) fn reactions_lanes(
        &self,
        l: &LegLanes,
        phid: f64,
        acceleration: &Vec3,
        force: &Vec3,
    ) -> [Vec2; 3] {
        with_terms!(self.reactions_lanes_with(l, phid, acceleration, force))
    }

    #[inline(always)]
    fn reactions_lanes_with<const GRAVITY: bool, const DAMPING: bool>(
        &self,
        l: &LegLanes,
        phid: f64,
        acceleration: &Vec3,
        force: &Vec3,
    ) -> [Vec2; 3] {
        let rho = self.lanes_residual::<GRAVITY, DAMPING>(l, l.accelerations(acceleration), phid);
        let along = lanes(|i| force[i]) - rho[1];
        let across = -rho[0] / l.length;
        let [ux, uy] = l.direction;
        // n = perp(u).
        let lx = (along * ux - across * uy).to_array();
        let ly = (along * uy + across * ux).to_array();
        std::array::from_fn(|i| Vec2::new(lx[i], ly[i]))
    }

    /// The consistent 9-coordinate state of a platform state (inverse kinematics of `x` and
    /// `ẋ`).
    pub fn joint_state(&self, pose: &Pose, velocity: &Vec3) -> Result<JointState, KinematicsError> {
        Ok(self.state(pose, velocity)?.joint_state())
    }

    /// The pieces of the 9-coordinate forms at a state: per-leg `J̃1` blocks, `J̃2` (6×3), the
    /// diagonal of `B`, the right-hand sides `f_ξ` (legs) and `f_E` (platform) and the
    /// acceleration-level constraint right-hand side `c` (with Baumgarte terms).
    #[inline(always)]
    fn constrained_terms(
        &self,
        s: &JointState,
        force: &Vec3,
        wrench: &Vec3,
        stab: &Baumgarte,
    ) -> Result<ConstrainedTerms, KinematicsError> {
        // One pass over the 24 inputs; the named checks only when one fails (the cold path).
        use crate::domain::within;
        let legs = |v: &[Vec2; 3]| within(&[v[0].x, v[0].y, v[1].x, v[1].y, v[2].x, v[2].y]);
        let inside = legs(&s.legs)
            & legs(&s.leg_rates)
            & within(s.pose.as_slice())
            & within(s.velocity.as_slice())
            & within(force.as_slice())
            & within(wrench.as_slice());
        if !inside {
            for i in 0..3 {
                check_finite("state.legs", &Vec3::new(s.legs[i][0], s.legs[i][1], 0.0))?;
                check_finite(
                    "state.leg_rates",
                    &Vec3::new(s.leg_rates[i][0], s.leg_rates[i][1], 0.0),
                )?;
            }
            check_finite("state.pose", &s.pose)?;
            check_finite("state.velocity", &s.velocity)?;
            check_finite("force", force)?;
            check_finite("wrench", wrench)?;
        }
        let cl = self.joint_closure(s);
        let mut t = ConstrainedTerms {
            directions: cl.directions,
            lengths: cl.lengths,
            j1: [Mat2::zeros(); 3],
            j2: cl.platform_block(),
            b_diag: [Vec2::zeros(); 3],
            f_xi: [Vec2::zeros(); 3],
            f_e: Vec3::zeros(),
            c: Mat::<6, 1>::zeros(),
        };
        let mut thetad = Vec3::zeros();
        let min_len = self.min_leg_length();
        let (phi, phid) = (&cl.residual, &cl.residual_rate);
        for i in 0..3 {
            let q = s.legs[i][1];
            if !(q.abs() > min_len) {
                return Err(KinematicsError::DegenerateLeg { leg: i, length: q });
            }
            let rates = s.leg_rates[i];
            let (thd, qd) = (rates[0], rates[1]);
            let (u, n, r) = (cl.directions[i], perp(&cl.directions[i]), cl.arms[i]);
            t.j1[i] = cl.leg_block(i);
            let b = self.leg_inertia(i, q);
            t.b_diag[i] = Vec2::new(b[(0, 0)], b[(1, 1)]);
            t.f_xi[i] = self.leg_forces(i, q, &u, &rates, s.velocity[2]) + Vec2::new(0.0, force[i])
                - self.leg_coriolis(i, q, &rates) * rates;
            // c = −(J̃̇1 ξ̇ − J̃̇2 ẋ) − 2αΦ̇ − β²Φ.
            let ci = q * thd * thd * u - 2.0 * qd * thd * n - s.velocity[2].powi(2) * r;
            t.c[2 * i] = ci.x - 2.0 * stab.alpha * phid[2 * i] - stab.beta.powi(2) * phi[2 * i];
            t.c[2 * i + 1] =
                ci.y - 2.0 * stab.alpha * phid[2 * i + 1] - stab.beta.powi(2) * phi[2 * i + 1];
            thetad[i] = thd;
        }
        t.f_e = self.platform_forces(wrench, &thetad, s.velocity[2]);
        Ok(t)
    }

    /// Forward dynamics in the report's constrained (KKT) form (docs/model.md §7 form 1):
    /// `[[B, 0, J̃1ᵀ], [0, B_E, −J̃2ᵀ], [J̃1, −J̃2, 0]]·[ξ̈; ẍ; λ] = [f_ξ; f_E; c]`, solved through
    /// its Schur complement `(J̃1 B⁻¹ J̃1ᵀ + J̃2 B_E⁻¹ J̃2ᵀ)·λ = J̃1 B⁻¹ f_ξ − J̃2 B_E⁻¹ f_E − c`
    /// (B and B_E are diagonal), itself inverted by the Woodbury identity (its leg blocks are
    /// 2×2, the platform's coupling has rank 3). Returns the reactions `λ` too. Works through
    /// `det J_A = 0`.
    pub fn forward_dynamics_kkt(
        &self,
        state: &JointState,
        force: &Vec3,
        wrench: &Vec3,
        stab: &Baumgarte,
    ) -> Result<ConstrainedAcceleration, KinematicsError> {
        let t = self.constrained_terms(state, force, wrench, stab)?;
        let pm = self.platform_inertia();
        let be_inv = Vec3::new(1.0 / pm.mass, 1.0 / pm.mass, 1.0 / pm.inertia);
        // The Schur complement K = D + J̃2 B_E⁻¹ J̃2ᵀ, D = blockdiag(J̃1,i B_i⁻¹ J̃1,iᵀ), is
        // inverted by the Woodbury identity: with J̃1,i = [q_i n_i, u_i] (n_i ⟂ u_i unit),
        // D_i⁻¹ = (B_θ,i/q_i²) n_i n_iᵀ + B_q,i u_i u_iᵀ, and
        // λ = D⁻¹(r − J̃2 μ), (B_E + J̃2ᵀ D⁻¹ J̃2) μ = J̃2ᵀ D⁻¹ r: three 2×2 blocks and one 3×3
        // solve instead of a 6×6 factorisation.
        let mut dinv = [Mat2::zeros(); 3];
        let mut g = [Vec2::zeros(); 3];
        let mut w = [Vec2::zeros(); 3];
        // B_i⁻¹ (diagonal), one division per entry, multiplied wherever it is applied.
        let b_inv: [Vec2; 3] =
            std::array::from_fn(|i| Vec2::new(1.0 / t.b_diag[i][0], 1.0 / t.b_diag[i][1]));
        // S = B_E + Σ J̃2,iᵀ D_i⁻¹ J̃2,i (upper triangle) and its right-hand side.
        let mut sm = [pm.mass, 0.0, 0.0, pm.mass, 0.0, pm.inertia];
        let mut srhs = Vec3::zeros();
        let fe = t.f_e.component_mul(&be_inv);
        for i in 0..3 {
            let (u, q) = (t.directions[i], t.lengths[i]);
            let n = perp(&u);
            let (kn, ku) = (t.b_diag[i][0] / (q * q), t.b_diag[i][1]);
            let di = kn * n * n.transpose() + ku * u * u.transpose();
            let wi = Vec2::new(t.j2[(2 * i, 2)], t.j2[(2 * i + 1, 2)]);
            // r_i = J̃1,i B_i⁻¹ f_ξ,i − J̃2,i B_E⁻¹ f_E − c_i.
            let binv_f = t.f_xi[i].component_mul(&b_inv[i]);
            let ri = t.j1[i] * binv_f
                - (Vec2::new(fe[0], fe[1]) + fe[2] * wi)
                - Vec2::new(t.c[2 * i], t.c[2 * i + 1]);
            let gi = di * ri;
            let dw = di * wi;
            sm[0] += di[(0, 0)];
            sm[1] += di[(0, 1)];
            sm[2] += dw[0];
            sm[3] += di[(1, 1)];
            sm[4] += dw[1];
            sm[5] += wi.dot(&dw);
            srhs += Vec3::new(gi[0], gi[1], wi.dot(&gi));
            dinv[i] = di;
            g[i] = gi;
            w[i] = wi;
        }
        let mu = solve_spd3(&sm, &srhs).ok_or(KinematicsError::Singular {
            pose: [state.pose[0], state.pose[1], state.pose[2]],
            iteration: 0,
            measure: 0.0,
            threshold: 0.0,
        })?;
        let mut out = ConstrainedAcceleration {
            legs: [Vec2::zeros(); 3],
            platform: Vec3::zeros(),
            reactions: [Vec2::zeros(); 3],
        };
        let mut jt_lambda = Vec3::zeros();
        for i in 0..3 {
            let li = g[i] - dinv[i] * (Vec2::new(mu[0], mu[1]) + mu[2] * w[i]);
            let acc = t.f_xi[i] - t.j1[i].transpose() * li;
            out.legs[i] = acc.component_mul(&b_inv[i]);
            out.reactions[i] = li;
            jt_lambda += Vec3::new(li.x, li.y, w[i].dot(&li));
        }
        out.platform = (t.f_e + jt_lambda).component_mul(&be_inv);
        check_constrained(&out)?;
        Ok(out)
    }

    /// Forward dynamics in quasi-velocities (docs/model.md §7 form 2, report §3.4): with `S` the basis
    /// `[I; N_nas; N_E]` of `N(A)` and `v = q̇` the actuated rates,
    /// `v̇ = (SᵀB̃S)⁻¹ [Sᵀτ̃ − (SᵀB̃Ṡ + SᵀC̃S)·v]`; then `ẍ = N_E v̇ + (Ṡv)_E` and
    /// `θ̈ = N_nas v̇ + (Ṡv)_nas`. The reactions are recovered from the legs' equations. Needs
    /// `J_A` regular ([`KinematicsError::Singular`] otherwise).
    pub fn forward_dynamics_quasi(
        &self,
        state: &JointState,
        force: &Vec3,
        wrench: &Vec3,
        stab: &Baumgarte,
    ) -> Result<ConstrainedAcceleration, KinematicsError> {
        let t = self.constrained_terms(state, force, wrench, stab)?;
        // Constraint A·[q̇_as; q̇_nas; ẋ] = 0 with A = [H J_as, H J_nas, −H Gᵀ]: the passive block
        // K = [H J_nas, −H Gᵀ] (6×6) and the actuated block H J_as (6×3).
        let mut kp = Mat::<6, 6>::zeros();
        let mut ka = Mat::<6, 3>::zeros();
        for i in 0..3 {
            kp[(2 * i, i)] = t.j1[i][(0, 0)];
            kp[(2 * i + 1, i)] = t.j1[i][(1, 0)];
            ka[(2 * i, i)] = t.j1[i][(0, 1)];
            ka[(2 * i + 1, i)] = t.j1[i][(1, 1)];
        }
        kp.fixed_view_mut::<6, 3>(0, 3).copy_from(&(-t.j2));
        let lu = kp.lu();
        let singular = || KinematicsError::Singular {
            pose: [state.pose[0], state.pose[1], state.pose[2]],
            iteration: 0,
            measure: 0.0,
            threshold: 0.0,
        };
        // The quasi-velocities need J_A regular at the state's pose.
        match self.lengths_and_jacobian(&state.pose) {
            Ok((_, j)) => {
                self.check_regular(&j, j.determinant(), &state.pose)?;
            }
            Err(_) => return Err(singular()),
        }
        let n = lu.solve(&(-ka)).ok_or_else(singular)?; // [N_nas; N_E]
        let sv = lu.solve(&t.c).ok_or_else(singular)?; // Ṡv = [θ̈_0; ẍ_0] at v̇ = 0
        // 9-coordinate order [q_as (3); θ (3); x (3)].
        let mut s = Mat::<9, 3>::zeros();
        s.fixed_view_mut::<3, 3>(0, 0).copy_from(&Mat3::identity());
        s.fixed_view_mut::<6, 3>(3, 0).copy_from(&n);
        let be = self.platform_mass_matrix();
        let mut bt = Mat::<9, 1>::zeros(); // diagonal of B̃
        let mut f = Mat::<9, 1>::zeros(); // τ̃ − C̃ S v (leg Coriolis already in f_ξ)
        for i in 0..3 {
            bt[i] = t.b_diag[i][1];
            bt[3 + i] = t.b_diag[i][0];
            f[i] = t.f_xi[i][1];
            f[3 + i] = t.f_xi[i][0];
        }
        for k in 0..3 {
            bt[6 + k] = be[(k, k)];
            f[6 + k] = t.f_e[k];
        }
        let mut sdv = Mat::<9, 1>::zeros();
        sdv.fixed_view_mut::<6, 1>(3, 0).copy_from(&sv);
        // B̃ is diagonal: Sᵀ B̃ S and Sᵀ (f − B̃ Ṡv) with B̃'s rows scaled, no 9×9 product.
        let mut bs_s = s;
        for (i, mut row) in bs_s.row_iter_mut().enumerate() {
            row *= bt[i];
        }
        let mass = s.transpose() * bs_s;
        let rhs = s.transpose() * (f - bt.component_mul(&sdv));
        let vd = mass
            .cholesky()
            .map(|c| c.solve(&rhs))
            .ok_or_else(singular)?;
        let acc9 = s * vd + sdv;
        let mut out = ConstrainedAcceleration {
            legs: [Vec2::zeros(); 3],
            platform: Vec3::new(acc9[6], acc9[7], acc9[8]),
            reactions: [Vec2::zeros(); 3],
        };
        for i in 0..3 {
            out.legs[i] = Vec2::new(acc9[3 + i], acc9[i]);
            // (H J_i)ᵀ λ_i = f_ξ,i − B_i ξ̈_i.
            let r = t.f_xi[i]
                - Vec2::new(
                    t.b_diag[i][0] * out.legs[i][0],
                    t.b_diag[i][1] * out.legs[i][1],
                );
            out.reactions[i] = t.j1[i]
                .transpose()
                .try_inverse()
                .map(|m| m * r)
                .ok_or_else(singular)?;
        }
        check_constrained(&out)?;
        Ok(out)
    }
}

impl Robot {
    /// Minimal-form forward dynamics over many states, into `out` (all slices of one length;
    /// `wrench` is shared). With the `parallel` feature the items are spread over all cores.
    /// The first failing item stops the batch and is named.
    pub fn forward_dynamics_batch(
        &self,
        poses: &[Pose],
        velocities: &[Vec3],
        forces: &[Vec3],
        wrench: &Vec3,
        out: &mut [Vec3],
    ) -> Result<(), crate::kinematics::BatchError> {
        let n = out.len();
        assert!(
            poses.len() == n && velocities.len() == n && forces.len() == n,
            "forward_dynamics_batch: lengths must match"
        );
        let one = |k: usize, o: &mut Vec3| -> Result<(), crate::kinematics::BatchError> {
            *o = self
                .forward_dynamics(&poses[k], &velocities[k], &forces[k], wrench)
                .map_err(|error| crate::kinematics::BatchError { index: k, error })?;
            Ok(())
        };
        #[cfg(feature = "parallel")]
        {
            use rayon::prelude::*;
            // Two chunks per thread at least (an item is ~70 ns, a rayon task ~1 µs), at most
            // 2048 items each; batches under 512 items stay on the calling thread.
            let threads = rayon::current_num_threads().max(1);
            let chunk = (n / (2 * threads)).clamp(256, 2048);
            if n >= 512 && threads > 1 {
                return out
                    .par_chunks_mut(chunk)
                    .enumerate()
                    .try_for_each(|(c, items)| {
                        items
                            .iter_mut()
                            .enumerate()
                            .try_for_each(|(i, o)| one(c * chunk + i, o))
                    });
            }
        }
        out.iter_mut().enumerate().try_for_each(|(k, o)| one(k, o))
    }
}

/// The backstop of the 9-coordinate forms: every acceleration and reaction finite.
fn check_constrained(a: &ConstrainedAcceleration) -> Result<(), KinematicsError> {
    check_result("platform acceleration", a.platform.iter())?;
    for i in 0..3 {
        check_result("leg acceleration", a.legs[i].iter())?;
        check_result("reaction", a.reactions[i].iter())?;
    }
    Ok(())
}

/// A leg's inertia about its base joint, `I_θ,i(q) = a + m2·q² − m2·d2·q` (the first entry of
/// `B_i`).
#[inline(always)]
fn angle_inertia<T: Lane>(c: &LegConstants<T>, q: T) -> T {
    c.a + c.m2 * q * q - c.m2d2 * q
}

/// `m2·s = m2·(q − d2/2)`, the factor of the Coriolis matrix `C_i`.
#[inline(always)]
fn coriolis_factor<T: Lane>(c: &LegConstants<T>, q: T) -> T {
    c.m2 * q - c.m2d2 * 0.5
}

/// The torque of leg `i`'s platform-joint friction, `d_P,i·(θ̇_i − φ̇)` (the joint turns at
/// the leg's rate relative to the platform's): on the platform, and its opposite on the leg.
#[inline(always)]
fn platform_joint_friction<T: Lane>(c: &LegConstants<T>, theta_rate: T, phid: f64) -> T {
    c.platform_joint * (theta_rate - phid)
}

/// Solve `M·x = b` for a symmetric positive definite 3×3 `M`, given by its upper triangle
/// `[m00, m01, m02, m11, m12, m22]`, by an unrolled `LDLᵀ` factorisation (no square root,
/// three divisions); `None` if `M` is not positive definite.
#[inline(always)]
pub(crate) fn solve_spd3(m: &[f64; 6], b: &Vec3) -> Option<Vec3> {
    let [m00, m01, m02, m11, m12, m22] = *m;
    if !(m00 > 0.0) {
        return None;
    }
    let i0 = 1.0 / m00;
    let (l10, l20) = (m01 * i0, m02 * i0);
    let d1 = m11 - l10 * m01;
    if !(d1 > 0.0) {
        return None;
    }
    let i1 = 1.0 / d1;
    let l21 = (m12 - l20 * m01) * i1;
    let d2 = m22 - l20 * m02 - l21 * l21 * d1;
    if !(d2 > 0.0) {
        return None;
    }
    // L y = b, then D Lᵀ x = y.
    let y0 = b[0];
    let y1 = b[1] - l10 * y0;
    let y2 = b[2] - l20 * y0 - l21 * y1;
    let x2 = y2 / d2;
    let x1 = y1 * i1 - l21 * x2;
    let x0 = y0 * i0 - l10 * x1 - l20 * x2;
    Some(Vec3::new(x0, x1, x2))
}

struct ConstrainedTerms {
    /// `u_i` and `q_i`: `J̃1,i = [q_i n_i, u_i]`.
    directions: [Vec2; 3],
    lengths: Vec3,
    j1: [Mat2; 3],
    j2: Mat<6, 3>,
    b_diag: [Vec2; 3],
    f_xi: [Vec2; 3],
    f_e: Vec3,
    c: Mat<6, 1>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{RobotDescription, test_designs};

    fn robots() -> Vec<Robot> {
        let general = test_designs::general();
        let heavy = test_designs::heavy();
        // Gravity alone and friction alone: each combination of the optional terms.
        let mut falling = RobotDescription::reference();
        falling.gravity = Vec2::new(3.0, -9.81);
        let mut damped = RobotDescription::reference();
        damped.damping = heavy.damping;
        vec![
            Robot::reference(),
            Robot::new(general).unwrap(),
            Robot::new(heavy).unwrap(),
            Robot::new(falling).unwrap(),
            Robot::new(damped).unwrap(),
        ]
    }

    fn states(r: &Robot) -> Vec<(Pose, Vec3, Vec3)> {
        let h = r.home_pose();
        (0..25)
            .map(|k| {
                let t = k as f64;
                (
                    h + Pose::new(
                        8.0 * (0.7 * t).sin(),
                        6.0 * (1.3 * t).cos(),
                        0.4 * (0.9 * t).sin(),
                    ),
                    Vec3::new(
                        3.0 * (1.1 * t).cos(),
                        -2.0 * (0.3 * t).sin(),
                        0.5 * (2.1 * t).cos(),
                    ),
                    Vec3::new(10.0 * (0.2 * t).sin(), -5.0, 7.0 * (t).cos()),
                )
            })
            .collect()
    }

    /// The lanes compute each leg as the one-leg (`f64`) formulas do, and the fourth lane (a
    /// copy of leg 3) reaches no sum: the minimal form's `M` and `J_Aᵀτ − h`, the reactions
    /// and the energies against the sums written out leg by leg (to round-off: the sums are
    /// taken in another order).
    #[test]
    fn lanes_are_the_legs_one_at_a_time() {
        for r in robots() {
            for (x, v, a) in states(&r) {
                let tau = Vec3::new(2.0, -3.0, 5.0);
                let w = Vec3::new(0.3, -0.7, 1.1);
                let s = r.state(&x, &v).unwrap();
                let l = LegLanes::of(&s);
                let phid = v[2];
                let (m, rhs) = r.minimal_terms(&l, phid, &tau, &w);
                let (mut m1, mut rhs1) = (r.platform_mass_matrix(), Vec3::zeros());
                rhs1 += r.platform_forces(&w, &s.angle_rates(), phid);
                let mut reactions = [Vec2::zeros(); 3];
                let (mut t, mut pot) = (0.0, 0.0);
                for (i, k) in s.legs.iter().enumerate() {
                    let c = &r.leg_constants()[i];
                    let (u, rates) = (
                        [k.direction.x, k.direction.y],
                        [k.angle_rate, k.length_rate],
                    );
                    let b = r.leg_inertia(i, k.length);
                    m1 += b[(0, 0)] * k.angle_row * k.angle_row.transpose()
                        + b[(1, 1)] * k.length_row * k.length_row.transpose();
                    let bias = [k.acceleration_bias.x, k.acceleration_bias.y];
                    let rho =
                        with_terms!(r.leg_residual_with::<f64>(c, k.length, u, rates, bias, phid));
                    rhs1 += tau[i] * k.length_row - rho[0] * k.angle_row - rho[1] * k.length_row;
                    let xi = k.accelerations(&a);
                    let rho = with_terms!(r.leg_residual_with::<f64>(
                        c,
                        k.length,
                        u,
                        rates,
                        [xi.x, xi.y],
                        phid
                    ));
                    reactions[i] =
                        (tau[i] - rho[1]) * k.direction - (rho[0] / k.length) * k.normal();
                    t += 0.5 * k.rates().dot(&(b * k.rates()));
                    pot -= c.mass * r.gravity().dot(&r.base()[i])
                        + (c.c0 + c.m2 * k.length) * r.gravity().dot(&k.direction);
                }
                let m_lanes = Mat3::new(m[0], m[1], m[2], m[1], m[3], m[4], m[2], m[4], m[5]);
                let scale = m1.norm();
                assert!((m_lanes - m1).norm() <= 1e-14 * scale, "{m_lanes} vs {m1}");
                assert!(
                    (rhs - rhs1).norm() <= 1e-12 * (1.0 + rhs1.norm()),
                    "{rhs} vs {rhs1}"
                );
                let lr = r.reaction_forces_at(&s, &a, &tau);
                for i in 0..3 {
                    assert!((lr[i] - reactions[i]).norm() <= 1e-12 * (1.0 + reactions[i].norm()));
                }
                t += 0.5 * v.dot(&(r.platform_mass_matrix() * v));
                assert!((r.kinetic_energy_at(&s) - t).abs() <= 1e-13 * t.abs().max(1.0));
                if r.has_gravity() {
                    pot -= r.platform_inertia().mass * r.gravity().dot(&Vec2::new(x[0], x[1]));
                    assert!((r.potential_energy_at(&s) - pot).abs() <= 1e-12 * pot.abs().max(1.0));
                }
            }
        }
    }

    #[test]
    fn three_forms_agree() {
        let w = Vec3::new(0.3, -0.7, 1.1);
        for r in robots() {
            for (x, v, tau) in states(&r) {
                let a_min = r.forward_dynamics(&x, &v, &tau, &w).unwrap();
                let s = r.joint_state(&x, &v).unwrap();
                let kkt = r
                    .forward_dynamics_kkt(&s, &tau, &w, &Baumgarte::default())
                    .unwrap();
                let quasi = r
                    .forward_dynamics_quasi(&s, &tau, &w, &Baumgarte::default())
                    .unwrap();
                let scale = a_min.norm().max(1.0);
                assert!(
                    (kkt.platform - a_min).norm() <= 1e-10 * scale,
                    "{} vs {}",
                    kkt.platform,
                    a_min
                );
                assert!(
                    (quasi.platform - a_min).norm() <= 1e-10 * scale,
                    "{} vs {}",
                    quasi.platform,
                    a_min
                );
                let lam = r.reaction_forces(&x, &v, &a_min, &tau).unwrap();
                for i in 0..3 {
                    let ls = lam[i].norm().max(1.0);
                    assert!((kkt.reactions[i] - lam[i]).norm() <= 1e-9 * ls);
                    assert!((quasi.reactions[i] - lam[i]).norm() <= 1e-9 * ls);
                    assert!(
                        (kkt.legs[i] - quasi.legs[i]).norm() <= 1e-9 * kkt.legs[i].norm().max(1.0)
                    );
                }
            }
        }
    }

    #[test]
    fn kkt_schur_matches_a_dense_solve() {
        let r = &robots()[1];
        let (x, v, tau) = states(r)[3];
        let w = Vec3::zeros();
        let s = r.joint_state(&x, &v).unwrap();
        let t = r
            .constrained_terms(&s, &tau, &w, &Baumgarte::default())
            .unwrap();
        // The report's 15×15 KKT matrix, assembled whole.
        let mut k = Mat::<15, 15>::zeros();
        let mut rhs = Mat::<15, 1>::zeros();
        let be = r.platform_mass_matrix();
        for i in 0..3 {
            k[(2 * i, 2 * i)] = t.b_diag[i][0];
            k[(2 * i + 1, 2 * i + 1)] = t.b_diag[i][1];
            rhs[2 * i] = t.f_xi[i][0];
            rhs[2 * i + 1] = t.f_xi[i][1];
            for a in 0..2 {
                for b in 0..2 {
                    k[(9 + 2 * i + a, 2 * i + b)] = t.j1[i][(a, b)];
                    k[(2 * i + b, 9 + 2 * i + a)] = t.j1[i][(a, b)];
                }
            }
        }
        for a in 0..3 {
            k[(6 + a, 6 + a)] = be[(a, a)];
            rhs[6 + a] = t.f_e[a];
        }
        for row in 0..6 {
            for c in 0..3 {
                k[(9 + row, 6 + c)] = -t.j2[(row, c)];
                k[(6 + c, 9 + row)] = -t.j2[(row, c)];
            }
            rhs[9 + row] = t.c[row];
        }
        let sol = k.lu().solve(&rhs).unwrap();
        let kkt = r
            .forward_dynamics_kkt(&s, &tau, &w, &Baumgarte::default())
            .unwrap();
        assert!((Vec3::new(sol[6], sol[7], sol[8]) - kkt.platform).norm() < 1e-10);
        assert!((Vec2::new(sol[9], sol[10]) - kkt.reactions[0]).norm() < 1e-9);
    }

    #[test]
    fn mass_matrix_gives_the_kinetic_energy_and_is_positive_definite() {
        for r in robots() {
            for (x, v, _) in states(&r) {
                let m = r.mass_matrix(&x).unwrap();
                // The pose-only route and the minimal form's, bit for bit.
                assert_eq!(m, r.minimal_dynamics(&x, &v, &Vec3::zeros()).unwrap().mass);
                let t = r.kinetic_energy(&x, &v).unwrap();
                assert!((0.5 * v.dot(&(m * v)) - t).abs() < 1e-11 * t.max(1.0));
                assert!((m - m.transpose()).norm() < 1e-12 * m.norm());
                assert!(m.cholesky().is_some());
            }
        }
        // docs/model.md §7: at home M ≈ diag(6.52, 6.52, 131) and positive definite on the singular
        // orientation too.
        let r = Robot::reference();
        let m = r.mass_matrix(&r.home_pose()).unwrap();
        assert!(
            (m[(0, 0)] - 6.52).abs() < 0.01
                && (m[(1, 1)] - 6.52).abs() < 0.01
                && (m[(2, 2)] - 131.0).abs() < 1.0,
            "{m}"
        );
        let ms = r
            .mass_matrix(&Pose::new(50.0, 30.0, -std::f64::consts::FRAC_PI_3))
            .unwrap();
        assert!(ms.cholesky().is_some());
    }

    /// dE/dt by central differences along the motion, E = T + V.
    fn energy_rate(r: &Robot, x: &Pose, v: &Vec3, a: &Vec3) -> f64 {
        let h = 1e-5;
        let e = |s: f64| {
            let xs = x + s * v + 0.5 * s * s * a;
            let vs = v + s * a;
            r.kinetic_energy(&xs, &vs).unwrap() + r.potential_energy(&xs).unwrap()
        };
        (e(h) - e(-h)) / (2.0 * h)
    }

    #[test]
    fn power_balance() {
        let w = Vec3::new(0.5, 0.2, -0.3);
        for r in robots() {
            for (x, v, tau) in states(&r) {
                let a = r.forward_dynamics(&x, &v, &tau, &w).unwrap();
                let qd = r.leg_rates(&x, &v).unwrap();
                let expected = tau.dot(&qd) + w.dot(&v) - r.dissipation(&x, &v).unwrap();
                let got = energy_rate(&r, &x, &v, &a);
                assert!(
                    (got - expected).abs() < 1e-6 * expected.abs().max(1.0),
                    "{got} vs {expected}"
                );
            }
        }
    }

    #[test]
    fn inverse_of_forward_is_identity() {
        let w = Vec3::new(0.1, 0.0, 0.2);
        for r in robots() {
            for (x, v, tau) in states(&r) {
                let a = r.forward_dynamics(&x, &v, &tau, &w).unwrap();
                let back = r.inverse_dynamics(&x, &v, &a, &w).unwrap();
                assert!(
                    (back - tau).norm() < 1e-9 * tau.norm().max(1.0),
                    "{back} vs {tau}"
                );
            }
        }
    }

    #[test]
    fn singular_pose_behaviour() {
        let r = Robot::reference();
        let x = Pose::new(50.0, 30.0, -std::f64::consts::FRAC_PI_3);
        let v = Vec3::new(0.5, 0.1, 0.2);
        let tau = Vec3::new(1.0, 2.0, 3.0);
        let a = r.forward_dynamics(&x, &v, &tau, &Vec3::zeros()).unwrap();
        let s = r.joint_state(&x, &v).unwrap();
        let kkt = r
            .forward_dynamics_kkt(&s, &tau, &Vec3::zeros(), &Baumgarte::default())
            .unwrap();
        assert!((kkt.platform - a).norm() < 1e-9 * a.norm().max(1.0));
        assert!(matches!(
            r.forward_dynamics_quasi(&s, &tau, &Vec3::zeros(), &Baumgarte::default()),
            Err(KinematicsError::Singular { .. })
        ));
        assert!(matches!(
            r.inverse_dynamics(&x, &v, &a, &Vec3::zeros()),
            Err(KinematicsError::Singular { .. })
        ));
    }

    /// The backstop: a state whose numbers overflow in the dynamics (here hand-made, with
    /// rows of 1e200: the public entry points' domain checks keep real states far from this)
    /// gives a typed error, never a NaN or infinite acceleration or force.
    #[test]
    fn overflowing_intermediates_are_typed_errors() {
        let r = Robot::reference();
        let mut s = r.state(&r.home_pose(), &Vec3::new(1.0, 2.0, 0.1)).unwrap();
        for leg in &mut s.legs {
            leg.length_row *= 1e200;
            leg.angle_row *= 1e200;
        }
        let fd = r.forward_dynamics_at(&s, &Vec3::new(1.0, 1.0, 1.0), &Vec3::zeros());
        assert!(
            matches!(
                fd,
                Err(KinematicsError::NonFiniteResult { .. } | KinematicsError::Singular { .. })
            ),
            "{fd:?}"
        );
        let id = r.inverse_dynamics_at(&s, &Vec3::new(1.0, 1.0, 1.0), &Vec3::zeros());
        assert!(id.is_err(), "{id:?}");
        // An acceleration that overflows the leg residuals: a finite force or an error.
        let s = r.state(&r.home_pose(), &Vec3::zeros()).unwrap();
        match r.inverse_dynamics_at(&s, &Vec3::new(1e300, 1e300, 1e300), &Vec3::zeros()) {
            Ok(tau) => assert!(tau.iter().all(|v| v.is_finite()), "{tau}"),
            Err(e) => assert!(
                matches!(e, KinematicsError::NonFiniteResult { quantity: "force" }),
                "{e:?}"
            ),
        }
    }

    /// The constrained forms take the 9-coordinate state from the caller: each of its 24
    /// numbers is held to the accepted domain (finite, at most `MAX_MAGNITUDE`), and the one
    /// outside it is named.
    #[test]
    fn constrained_inputs_outside_the_domain_are_named() {
        let r = Robot::reference();
        let js = r
            .joint_state(&r.home_pose(), &Vec3::new(1.0, 2.0, 0.1))
            .unwrap();
        let (z, stab) = (Vec3::zeros(), Baumgarte::default());
        for bad in [1e200, f64::INFINITY, f64::NAN] {
            for (k, name) in [(0, "state.legs"), (1, "state.leg_rates"), (2, "state.pose")] {
                let mut s = js;
                match k {
                    0 => s.legs[2][1] = bad,
                    1 => s.leg_rates[1][0] = bad,
                    _ => s.pose[2] = bad,
                }
                for res in [
                    r.forward_dynamics_kkt(&s, &z, &z, &stab),
                    r.forward_dynamics_quasi(&s, &z, &z, &stab),
                ] {
                    match res {
                        Err(KinematicsError::OutOfDomain { argument, .. })
                        | Err(KinematicsError::NonFinite { argument, .. }) => {
                            assert_eq!(argument, name, "{bad}")
                        }
                        other => panic!("{name} = {bad}: {other:?}"),
                    }
                }
            }
            let force = Vec3::new(0.0, bad, 0.0);
            assert!(r.forward_dynamics_kkt(&js, &force, &z, &stab).is_err());
        }
    }

    #[test]
    fn motion_summary_matches_the_separate_functions() {
        for r in robots() {
            for (x, v, tau) in states(&r).into_iter().take(5) {
                let a = r.forward_dynamics(&x, &v, &tau, &Vec3::zeros()).unwrap();
                let m = r.motion_summary(&x, &v, &a, &tau).unwrap();
                let lam = r.reaction_forces(&x, &v, &a, &tau).unwrap();
                for i in 0..3 {
                    assert!((m.reactions[i] - lam[i]).norm() < 1e-12 * lam[i].norm().max(1.0));
                }
                assert!(
                    (m.kinetic_energy - r.kinetic_energy(&x, &v).unwrap()).abs()
                        < 1e-12 * m.kinetic_energy.max(1.0)
                );
                assert!((m.potential_energy - r.potential_energy(&x).unwrap()).abs() < 1e-9);
                assert!((m.det_jacobian - r.singularity_det(&x).unwrap()).abs() < 1e-14);
                let ik = r.inverse_kinematics(&x).unwrap();
                assert!(
                    (m.angles - ik.alpha).norm() < 1e-14 && (m.lengths - ik.lengths).norm() < 1e-12
                );
                assert!((m.leg_rates - r.leg_rates(&x, &v).unwrap()).norm() < 1e-12);
            }
        }
    }

    #[test]
    fn unrolled_ldlt_matches_nalgebra() {
        let m = Mat3::new(4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0);
        let upper = |m: &Mat3| {
            [
                m[(0, 0)],
                m[(0, 1)],
                m[(0, 2)],
                m[(1, 1)],
                m[(1, 2)],
                m[(2, 2)],
            ]
        };
        let b = Vec3::new(1.0, -2.0, 0.5);
        assert!(
            (solve_spd3(&upper(&m), &b).unwrap() - m.cholesky().unwrap().solve(&b)).norm() < 1e-15
        );
        // Random SPD matrices `Q·diag(λ)·Qᵀ` of condition numbers up to 10⁸: the error within
        // a small multiple of cond·ε, as a backward-stable solve gives. (The adjugate, one
        // division instead of three, was tried and fails this: 400·cond·ε at 10⁸.)
        let mut rand = crate::math::test_random(0x9e37_79b9_7f4a_7c15);
        for k in 0..2000 {
            let cond = 10f64.powi(k % 9);
            let q = Mat3::from_fn(|_, _| rand()).qr().q();
            let lam = Vec3::new(1.0, cond.sqrt() * (1.0 + rand().abs()), cond);
            let m = q * Mat3::from_diagonal(&lam) * q.transpose() * (1.0 + 100.0 * rand().abs());
            let m = 0.5 * (m + m.transpose());
            let b = Vec3::from_fn(|_, _| rand());
            let x = m.cholesky().unwrap().solve(&b);
            // The reference: Cholesky's solution refined three times.
            let l = m.cholesky().unwrap();
            let mut z = x;
            for _ in 0..3 {
                z += l.solve(&(b - m * z));
            }
            let y = solve_spd3(&upper(&m), &b).unwrap();
            assert!(
                (y - z).norm() <= 4.0 * cond * f64::EPSILON * z.norm(),
                "cond {cond:e}: {y} vs {z}"
            );
        }
        let indefinite = Mat3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert!(solve_spd3(&upper(&indefinite), &b).is_none());
        assert!(solve_spd3(&[f64::NAN, 0.0, 0.0, 1.0, 0.0, 1.0], &b).is_none());
    }

    #[test]
    fn leg_matrices() {
        let r = Robot::reference();
        // Ḃ − 2C is skew-symmetric.
        let (q, rates) = (47.0, Vec2::new(0.3, -1.2));
        let h = 1e-6;
        let bdot =
            (r.leg_inertia(0, q + h * rates[1]) - r.leg_inertia(0, q - h * rates[1])) / (2.0 * h);
        let n = bdot - 2.0 * r.leg_coriolis(0, q, &rates);
        assert!((n + n.transpose()).norm() < 1e-5, "{n}"); // FD rounding on entries ~5e3
        // Reference values: a = 2·3600/3 + 900/3 = 2700.
        assert!((r.leg_inertia(2, 0.0)[(0, 0)] - 2700.0).abs() < 1e-9);
    }
}
