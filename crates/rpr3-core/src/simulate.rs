//! Simulation: integrate the dynamics under a force law and record a trajectory; stop with a
//! typed error (and the trajectory so far) when the state leaves the valid region.

use crate::dynamics::Baumgarte;
use crate::error::KinematicsError;
use crate::integrate::{
    AdaptiveSettings, AdaptiveStats, IntegrationError, Rhs, dopri5_advance, rk4_step,
};
use crate::math::{Mat, Pose, Vec2, Vec3, wrap_angle};
use crate::robot::Robot;
use crate::state::{JointState, LegLanes};
use nalgebra::SVector;

/// Which equations of motion are integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Form {
    /// Minimal coordinates `(x, ẋ)`: the fast path; no loop-closure drift by construction.
    #[default]
    Minimal,
    /// The report's KKT form on the 9 coordinates, with constraint stabilisation.
    Kkt,
    /// The report's quasi-velocity form on the 9 coordinates, with constraint stabilisation
    /// (fails on a singularity, where `J_A` is not invertible).
    Quasi,
}

/// The integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Classical fourth-order Runge–Kutta with the fixed step `dt`.
    Rk4,
    /// Dormand–Prince 5(4) with error control between the output times `k·dt`.
    DormandPrince(AdaptiveSettings),
}

/// How the force law is sampled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ForceSampling {
    /// Called at every stage of the integrator: a continuous-time law.
    #[default]
    Continuous,
    /// Called once per output step at `t_k` and held over `[t_k, t_k + dt)` (a sampled
    /// controller, or open-loop samples).
    ZeroOrderHold,
}

/// Simulation settings.
///
/// ```
/// let s = rpr3_core::SimulationSettings::default();
/// assert_eq!((s.dt, s.duration, s.projection, s.enforce_strokes), (1e-3, 1.0, true, true));
/// assert_eq!((s.baumgarte.alpha, s.baumgarte.beta), (10.0, 10.0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationSettings {
    /// Output (and RK4) step (default `1e-3`).
    pub dt: f64,
    /// Duration (default 1).
    pub duration: f64,
    /// Integrator (default RK4).
    pub method: Method,
    /// Equations of motion (default minimal).
    pub form: Form,
    /// Baumgarte gains of the 9-coordinate forms (default `α = β = 10`).
    pub baumgarte: Baumgarte,
    /// Project the 9-coordinate state onto the constraint manifold (positions and velocities,
    /// in the metric of the mass matrix) after every step (default true).
    pub projection: bool,
    /// Stop when a leg leaves its stroke (default true). A leg reaching zero length or a
    /// non-finite value always stops the run.
    pub enforce_strokes: bool,
    /// How the force law is sampled (default continuous).
    pub force_sampling: ForceSampling,
    /// A constant external wrench on the platform (default zero).
    pub wrench: Vec3,
}

impl Default for SimulationSettings {
    fn default() -> Self {
        Self {
            dt: 1e-3,
            duration: 1.0,
            method: Method::Rk4,
            form: Form::Minimal,
            baumgarte: Baumgarte {
                alpha: 10.0,
                beta: 10.0,
            },
            projection: true,
            enforce_strokes: true,
            force_sampling: ForceSampling::Continuous,
            wrench: Vec3::zeros(),
        }
    }
}

/// A failure reported by a force law.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ForceError(pub String);

/// Actuator forces as a function of time and platform state.
pub trait ForceLaw {
    /// The forces `τ` (along the legs) at `t`, pose `x`, velocity `ẋ`.
    fn force(&mut self, t: f64, pose: &Pose, velocity: &Vec3) -> Result<Vec3, ForceError>;
}

impl<F: FnMut(f64, &Pose, &Vec3) -> Result<Vec3, ForceError>> ForceLaw for F {
    fn force(&mut self, t: f64, pose: &Pose, velocity: &Vec3) -> Result<Vec3, ForceError> {
        self(t, pose, velocity)
    }
}

/// A recorded run: one sample per output time `t_k = k·dt`.
#[derive(Clone, PartialEq, Default)]
pub struct Trajectory {
    /// Time.
    pub t: Vec<f64>,
    /// Platform pose.
    pub pose: Vec<Pose>,
    /// Platform velocity.
    pub velocity: Vec<Vec3>,
    /// Platform acceleration.
    pub acceleration: Vec<Vec3>,
    /// Leg lengths `q`.
    pub leg_lengths: Vec<Vec3>,
    /// Leg rates `q̇`.
    pub leg_rates: Vec<Vec3>,
    /// Base joint angles `θ_i` (absolute leg angles).
    pub base_angles: Vec<Vec3>,
    /// Platform joint angles `γ_i = θ_i − φ`, wrapped.
    pub platform_angles: Vec<Vec3>,
    /// Actuator forces `τ`.
    pub force: Vec<Vec3>,
    /// Joint reactions `λ_i` (force of leg `i` on the platform).
    pub reactions: Vec<[Vec2; 3]>,
    /// Kinetic energy.
    pub kinetic_energy: Vec<f64>,
    /// Gravity's potential energy.
    pub potential_energy: Vec<f64>,
    /// `det J_A`.
    pub det_jacobian: Vec<f64>,
    /// Loop-closure residual `‖Φ‖` (0 for the minimal form, where the legs follow the pose).
    pub closure_residual: Vec<f64>,
    /// Accepted and rejected steps of the adaptive integrator.
    pub stats: AdaptiveStats,
}

impl std::fmt::Debug for Trajectory {
    /// A summary (the arrays are long): the sample count, the time span, the last pose.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trajectory")
            .field("samples", &self.len())
            .field("t_end", &self.t.last())
            .field("last_pose", &self.pose.last().map(|p| [p[0], p[1], p[2]]))
            .field("stats", &self.stats)
            .finish()
    }
}

impl Trajectory {
    /// Empty every signal, keeping the storage, and make room for `n` samples: a trajectory
    /// given to [`simulate_into`] again is written without a new allocation.
    fn clear_for(&mut self, n: usize) {
        fn reuse<T>(v: &mut Vec<T>, n: usize) {
            v.clear();
            v.reserve(n);
        }
        reuse(&mut self.t, n);
        reuse(&mut self.pose, n);
        reuse(&mut self.velocity, n);
        reuse(&mut self.acceleration, n);
        reuse(&mut self.leg_lengths, n);
        reuse(&mut self.leg_rates, n);
        reuse(&mut self.base_angles, n);
        reuse(&mut self.platform_angles, n);
        reuse(&mut self.force, n);
        reuse(&mut self.reactions, n);
        reuse(&mut self.kinetic_energy, n);
        reuse(&mut self.potential_energy, n);
        reuse(&mut self.det_jacobian, n);
        reuse(&mut self.closure_residual, n);
        self.stats = AdaptiveStats::default();
    }
    /// Every recorded number of the [complete](Self::len) samples, in a fixed order: the
    /// times, then sample by sample the signals
    /// in the order of the fields (pose, velocity, acceleration, leg lengths, leg rates, base
    /// and platform angles, force, reactions, the energies, `det J_A`, the closure residual).
    /// For checksums, finiteness checks, and comparing two runs bit for bit.
    ///
    /// ```
    /// use rpr3_core::{ForceError, Pose, Robot, SimulationSettings, Vec3, simulate};
    /// let robot = Robot::reference();
    /// let settings = SimulationSettings { duration: 0.01, ..Default::default() };
    /// let free = |_t: f64, _x: &Pose, _v: &Vec3| Ok::<_, ForceError>(Vec3::zeros());
    /// let run = |s| simulate(&robot, &robot.home_pose(), &Vec3::zeros(), free, s);
    /// let (a, b) = (run(&settings)?, run(&settings)?);
    /// assert_eq!(a.values().count(), a.len() * 35); // the time and 34 numbers a sample
    /// assert!(a.values().all(f64::is_finite));
    /// assert!(a.values().map(f64::to_bits).eq(b.values().map(f64::to_bits)));
    /// # Ok::<(), Box<rpr3_core::SimulationFailure>>(())
    /// ```
    pub fn values(&self) -> impl Iterator<Item = f64> + '_ {
        let vectors = [
            &self.pose,
            &self.velocity,
            &self.acceleration,
            &self.leg_lengths,
            &self.leg_rates,
            &self.base_angles,
            &self.platform_angles,
            &self.force,
        ];
        let n = self.len();
        self.t[..n].iter().copied().chain((0..n).flat_map(move |k| {
            let vector = vectors.into_iter().flat_map(move |s| s[k].iter().copied());
            let reactions = self.reactions[k].into_iter().flat_map(|r| [r.x, r.y]);
            let scalars = [
                self.kinetic_energy[k],
                self.potential_energy[k],
                self.det_jacobian[k],
                self.closure_residual[k],
            ];
            vector.chain(reactions).chain(scalars)
        }))
    }
    /// Number of samples: those that every signal has. A trajectory from a run has every
    /// signal at the same length; one edited by hand (the fields are public) counts only its
    /// complete samples, so that what reads it by sample never indexes past a signal's end.
    pub fn len(&self) -> usize {
        [
            self.t.len(),
            self.pose.len(),
            self.velocity.len(),
            self.acceleration.len(),
            self.leg_lengths.len(),
            self.leg_rates.len(),
            self.base_angles.len(),
            self.platform_angles.len(),
            self.force.len(),
            self.reactions.len(),
            self.kinetic_energy.len(),
            self.potential_energy.len(),
            self.det_jacobian.len(),
            self.closure_residual.len(),
        ]
        .into_iter()
        .min()
        .unwrap_or(0)
    }
    /// Whether there is no (complete) sample.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Why a simulation stopped early. Times are simulation times.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimulationError {
    /// A setting is out of range.
    #[error("invalid setting {setting}: {reason}")]
    InvalidSettings {
        /// The setting.
        setting: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The initial state is invalid.
    #[error("invalid initial state: {0}")]
    InitialState(KinematicsError),
    /// A leg left its stroke.
    #[error("at t = {t:.6}: leg {} length {length:.6} left its stroke [{min}, {max}]", .leg + 1)]
    OutsideStroke {
        /// When.
        t: f64,
        /// The leg's index (0-based; its message counts legs from 1).
        leg: usize,
        /// Its length.
        length: f64,
        /// Stroke lower bound.
        min: f64,
        /// Stroke upper bound.
        max: f64,
    },
    /// A leg of a member of the family ([`crate::family::Mechanism::simulate`]) left its
    /// range: an RPR leg's stroke, an RRR leg's range of angles, a PRR leg's rail.
    #[error("at t = {t:.6}: leg {} ({kind}) {what} {value:.6} left its range [{min}, {max}]", .leg + 1)]
    OutsideRange {
        /// When.
        t: f64,
        /// The leg's index (0-based; its message counts legs from 1).
        leg: usize,
        /// Its kind (`RPR`, `RRR`, `PRR`).
        kind: &'static str,
        /// What its coordinate is (`length`, `angle`, `slider position`).
        what: &'static str,
        /// The value.
        value: f64,
        /// The range's lower bound.
        min: f64,
        /// The range's upper bound.
        max: f64,
    },
    /// The dynamics failed (a leg reached zero length, a singularity in the quasi form).
    #[error("at t = {t:.6}: {error}")]
    Dynamics {
        /// When.
        t: f64,
        /// What.
        error: KinematicsError,
    },
    /// A state or force became NaN or infinite.
    #[error("at t = {t:.6}: {quantity} is not finite")]
    NonFinite {
        /// When.
        t: f64,
        /// What.
        quantity: &'static str,
    },
    /// The force law failed.
    #[error("at t = {t:.6}: the force law failed: {message}")]
    Force {
        /// When.
        t: f64,
        /// Its message.
        message: String,
    },
    /// The adaptive integrator could not meet its tolerance.
    #[error("at t = {t:.6}: the adaptive integrator failed ({reason})")]
    Integrator {
        /// When.
        t: f64,
        /// Step too small or too many steps.
        reason: String,
    },
    /// The observer of [`simulate_observed`] stopped the run (a log that cannot be written).
    #[error("at t = {t:.6}: the observer stopped the run: {message}")]
    Observer {
        /// When.
        t: f64,
        /// Its message.
        message: String,
    },
}

/// A failed run: the error and every sample recorded before it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{error} ({} samples recorded)", trajectory.len())]
pub struct SimulationFailure {
    /// Why it stopped.
    pub error: SimulationError,
    /// The samples up to the last valid time.
    pub trajectory: Trajectory,
}

/// What the integrator's right-hand side can fail with.
#[derive(Debug)]
enum RhsError {
    Dyn(KinematicsError),
    Force(ForceError),
}

/// The integrator's right-hand side within one step: the model's derivative under the force
/// law's force at each stage, or under the force `held` at the step's start. Its own type
/// rather than a closure so that the stages are inlined into the step (see [`Rhs`]).
struct Stages<'a, M, F> {
    model: &'a M,
    force: &'a mut F,
    held: Option<Vec3>,
}

impl<const N: usize, M: Model<N>, F: ForceLaw> Rhs<N> for Stages<'_, M, F> {
    type Error = RhsError;
    #[inline(always)]
    fn eval(&mut self, t: f64, y: &SVector<f64, N>) -> Result<SVector<f64, N>, RhsError> {
        let f = match self.held {
            Some(tau) => tau,
            None => {
                let (x, v) = self.model.platform(y);
                self.force.force(t, &x, &v).map_err(RhsError::Force)?
            }
        };
        self.model.deriv(y, &f).map(|d| d.0).map_err(RhsError::Dyn)
    }
}

/// One recorded sample's dynamic quantities.
struct Sample {
    pose: Pose,
    velocity: Vec3,
    acceleration: Vec3,
    q: Vec3,
    qd: Vec3,
    theta: Vec3,
    reactions: [Vec2; 3],
    closure: f64,
    /// Kinetic and potential energy.
    energies: (f64, f64),
    det: f64,
}

/// The two state layouts behind one loop.
trait Model<const N: usize> {
    /// What the derivative computed that the sample reuses (the per-state stage, or the
    /// reactions of the 9-coordinate forms).
    type Stage;
    fn platform(&self, y: &SVector<f64, N>) -> (Pose, Vec3);
    fn deriv(
        &self,
        y: &SVector<f64, N>,
        tau: &Vec3,
    ) -> Result<(SVector<f64, N>, Self::Stage), KinematicsError>;
    fn sample(
        &self,
        y: &SVector<f64, N>,
        dy: &SVector<f64, N>,
        stage: Self::Stage,
        tau: &Vec3,
    ) -> Result<Sample, KinematicsError>;
    fn post_step(&self, y: SVector<f64, N>) -> SVector<f64, N>;
    /// The robot simulated.
    fn robot(&self) -> &Robot;
}

struct MinimalModel<'a> {
    robot: &'a Robot,
    wrench: Vec3,
}

impl Model<6> for MinimalModel<'_> {
    type Stage = LegLanes;
    #[inline(always)]
    fn platform(&self, y: &SVector<f64, 6>) -> (Pose, Vec3) {
        (Pose::new(y[0], y[1], y[2]), Vec3::new(y[3], y[4], y[5]))
    }
    #[inline(always)]
    fn deriv(
        &self,
        y: &SVector<f64, 6>,
        tau: &Vec3,
    ) -> Result<(SVector<f64, 6>, LegLanes), KinematicsError> {
        let (x, v) = self.platform(y);
        let l = self.robot.checked_lanes(&x, &v)?;
        let a = self
            .robot
            .forward_dynamics_lanes(&l, &x, v[2], tau, &self.wrench)?;
        Ok((
            SVector::<f64, 6>::new(v[0], v[1], v[2], a[0], a[1], a[2]),
            l,
        ))
    }
    #[inline(always)]
    fn sample(
        &self,
        y: &SVector<f64, 6>,
        dy: &SVector<f64, 6>,
        l: LegLanes,
        tau: &Vec3,
    ) -> Result<Sample, KinematicsError> {
        let (x, v) = self.platform(y);
        let a = Vec3::new(dy[3], dy[4], dy[5]);
        let m = self.robot.motion_summary_lanes(&l, &x, &v, &a, tau);
        Ok(Sample {
            pose: x,
            velocity: v,
            acceleration: a,
            q: m.lengths,
            qd: m.leg_rates,
            theta: m.angles,
            reactions: m.reactions,
            closure: 0.0,
            energies: (m.kinetic_energy, m.potential_energy),
            det: m.det_jacobian,
        })
    }
    fn post_step(&self, y: SVector<f64, 6>) -> SVector<f64, 6> {
        y
    }
    fn robot(&self) -> &Robot {
        self.robot
    }
}

/// 9-coordinate state: `[θ1, q1, θ2, q2, θ3, q3, x, y, φ]` then their rates.
struct JointModel<'a> {
    robot: &'a Robot,
    wrench: Vec3,
    quasi: bool,
    stab: Baumgarte,
    projection: bool,
}

fn to_joint_state(y: &SVector<f64, 18>) -> JointState {
    JointState {
        legs: std::array::from_fn(|i| Vec2::new(y[2 * i], y[2 * i + 1])),
        leg_rates: std::array::from_fn(|i| Vec2::new(y[9 + 2 * i], y[9 + 2 * i + 1])),
        pose: Pose::new(y[6], y[7], y[8]),
        velocity: Vec3::new(y[15], y[16], y[17]),
    }
}

impl JointModel<'_> {
    /// `∂Φ/∂z` (6×9), `Φ`, and the inverse of the diagonal mass metric.
    fn constraint_jacobian(&self, y: &SVector<f64, 18>) -> (Mat<6, 9>, Mat<6, 1>, Mat<9, 1>) {
        let r = self.robot;
        let closure = r.joint_closure(&to_joint_state(y));
        let mut winv = Mat::<9, 1>::zeros();
        for i in 0..3 {
            let b = r.leg_inertia(i, y[2 * i + 1]);
            winv[2 * i] = 1.0 / b[(0, 0)];
            winv[2 * i + 1] = 1.0 / b[(1, 1)];
        }
        let be = r.platform_mass_matrix();
        for k in 0..3 {
            winv[6 + k] = 1.0 / be[(k, k)];
        }
        (closure.matrix(), closure.residual, winv)
    }

    /// The minimum-norm (mass metric) correction `−W⁻¹Aᵀ(AW⁻¹Aᵀ)⁻¹·e`.
    fn correction(a: &Mat<6, 9>, winv: &Mat<9, 1>, e: &Mat<6, 1>) -> Option<Mat<9, 1>> {
        let wat = Mat::<9, 9>::from_diagonal(winv) * a.transpose();
        let k = a * wat;
        k.cholesky().map(|c| -(wat * c.solve(e)))
    }
}

impl Model<18> for JointModel<'_> {
    type Stage = [Vec2; 3];
    #[inline(always)]
    fn platform(&self, y: &SVector<f64, 18>) -> (Pose, Vec3) {
        (Pose::new(y[6], y[7], y[8]), Vec3::new(y[15], y[16], y[17]))
    }
    fn deriv(
        &self,
        y: &SVector<f64, 18>,
        tau: &Vec3,
    ) -> Result<(SVector<f64, 18>, [Vec2; 3]), KinematicsError> {
        let s = to_joint_state(y);
        let acc = if self.quasi {
            self.robot
                .forward_dynamics_quasi(&s, tau, &self.wrench, &self.stab)?
        } else {
            self.robot
                .forward_dynamics_kkt(&s, tau, &self.wrench, &self.stab)?
        };
        let mut dy = SVector::<f64, 18>::zeros();
        for k in 0..9 {
            dy[k] = y[9 + k];
        }
        for i in 0..3 {
            dy[9 + 2 * i] = acc.legs[i][0];
            dy[9 + 2 * i + 1] = acc.legs[i][1];
        }
        for k in 0..3 {
            dy[15 + k] = acc.platform[k];
        }
        Ok((dy, acc.reactions))
    }
    fn sample(
        &self,
        y: &SVector<f64, 18>,
        dy: &SVector<f64, 18>,
        reactions: [Vec2; 3],
        _tau: &Vec3,
    ) -> Result<Sample, KinematicsError> {
        let s = to_joint_state(y);
        let (phi, _) = self.robot.closure_residual(&s);
        // Energies from the 9-coordinate state itself (what the integrator conserves).
        let mut ke = 0.5
            * s.velocity
                .dot(&(self.robot.platform_mass_matrix() * s.velocity));
        for i in 0..3 {
            ke += 0.5
                * s.leg_rates[i].dot(&(self.robot.leg_inertia(i, s.legs[i][1]) * s.leg_rates[i]));
        }
        let pe = self.robot.potential_energy(&s.pose)?;
        let det = self.robot.singularity_det(&s.pose)?;
        Ok(Sample {
            energies: (ke, pe),
            det,
            pose: s.pose,
            velocity: s.velocity,
            acceleration: Vec3::new(dy[15], dy[16], dy[17]),
            q: Vec3::new(y[1], y[3], y[5]),
            qd: Vec3::new(y[10], y[12], y[14]),
            theta: Vec3::new(y[0], y[2], y[4]),
            reactions,
            closure: phi.norm(),
        })
    }
    fn post_step(&self, mut y: SVector<f64, 18>) -> SVector<f64, 18> {
        if !self.projection {
            return y;
        }
        let tol = 1e-14 * self.robot.length_scale();
        for _ in 0..4 {
            let (a, phi, winv) = self.constraint_jacobian(&y);
            if phi.norm() <= tol {
                break;
            }
            let Some(dz) = Self::correction(&a, &winv, &phi) else {
                break;
            };
            for k in 0..9 {
                y[k] += dz[k];
            }
        }
        let (a, _, winv) = self.constraint_jacobian(&y);
        let zd = Mat::<9, 1>::from_fn(|k, _| y[9 + k]);
        if let Some(dz) = Self::correction(&a, &winv, &(a * zd)) {
            for k in 0..9 {
                y[9 + k] += dz[k];
            }
        }
        y
    }
    fn robot(&self) -> &Robot {
        self.robot
    }
}

fn finite<const N: usize>(y: &SVector<f64, N>) -> bool {
    y.iter().all(|v| v.is_finite())
}

/// Simulate the robot from `(pose0, velocity0)` under `force` for `settings.duration`,
/// recording every `dt`.
///
/// On failure the error carries every sample recorded up to the last valid time.
///
/// ```
/// use rpr3_core::{ForceError, Robot, SimulationSettings, Vec3, simulate};
/// let robot = Robot::reference();
/// let settings = SimulationSettings { duration: 0.5, ..Default::default() };
/// let traj = simulate(&robot, &robot.home_pose(), &Vec3::new(1.0, 0.0, 0.1),
///                     |_t: f64, _x: &Vec3, _v: &Vec3| Ok::<_, ForceError>(Vec3::zeros()), &settings).unwrap();
/// assert_eq!(traj.len(), 501);
/// let e0 = traj.kinetic_energy[0];
/// assert!((traj.kinetic_energy[500] - e0).abs() < 1e-9 * e0);
/// ```
pub fn simulate(
    robot: &Robot,
    pose0: &Pose,
    velocity0: &Vec3,
    force: impl ForceLaw,
    settings: &SimulationSettings,
) -> Result<Trajectory, Box<SimulationFailure>> {
    simulate_reusing(
        robot,
        pose0,
        velocity0,
        force,
        settings,
        Trajectory::default(),
    )
}

/// [`simulate`], calling `observer` with the trajectory so far after every recorded sample
/// (its last sample is the new one): a logger that writes the run as it goes. An `Err` from
/// the observer stops the run with [`SimulationError::Observer`].
///
/// ```
/// use rpr3_core::{ForceError, Robot, SimulationSettings, Vec3, simulate::simulate_observed};
/// let robot = Robot::reference();
/// let settings = SimulationSettings { duration: 0.1, ..Default::default() };
/// let mut seen = 0;
/// let tr = simulate_observed(&robot, &robot.home_pose(), &Vec3::zeros(),
///     |_t: f64, _x: &Vec3, _v: &Vec3| Ok::<_, ForceError>(Vec3::zeros()), &settings,
///     &mut |tr| { seen = tr.len(); Ok(()) }).unwrap();
/// assert_eq!(seen, tr.len());
/// ```
pub fn simulate_observed(
    robot: &Robot,
    pose0: &Pose,
    velocity0: &Vec3,
    force: impl ForceLaw,
    settings: &SimulationSettings,
    observer: &mut dyn FnMut(&Trajectory) -> Result<(), String>,
) -> Result<Trajectory, Box<SimulationFailure>> {
    written_into(Trajectory::default(), |tr| {
        simulate_with(robot, pose0, velocity0, force, settings, tr, observer)
    })
}

/// [`simulate`] into a trajectory the caller keeps: its storage is reused (cleared, then
/// written), so a study that runs many simulations allocates once. On failure the error is
/// returned and `trajectory` holds every sample recorded before it (what
/// [`SimulationFailure::trajectory`] holds for [`simulate`]).
///
/// ```
/// use rpr3_core::{ForceError, Robot, SimulationSettings, Trajectory, Vec3, simulate_into};
/// let robot = Robot::reference();
/// let settings = SimulationSettings { duration: 0.2, ..Default::default() };
/// let free = |_t: f64, _x: &Vec3, _v: &Vec3| Ok::<_, ForceError>(Vec3::zeros());
/// let mut tr = Trajectory::default();
/// for speed in [0.5, 1.0, 2.0] {
///     simulate_into(&robot, &robot.home_pose(), &Vec3::new(speed, 0.0, 0.0), free, &settings, &mut tr)?;
///     assert_eq!(tr.len(), 201);
/// }
/// # Ok::<(), rpr3_core::simulate::SimulationError>(())
/// ```
pub fn simulate_into(
    robot: &Robot,
    pose0: &Pose,
    velocity0: &Vec3,
    force: impl ForceLaw,
    settings: &SimulationSettings,
    trajectory: &mut Trajectory,
) -> Result<(), SimulationError> {
    simulate_with(robot, pose0, velocity0, force, settings, trajectory, |_| {
        Ok(())
    })
}

/// [`simulate`] into the storage of `trajectory` (a run that has been read, given back): the
/// owned form of [`simulate_into`], with [`simulate`]'s result. The bindings call it with the
/// storage of a trajectory Python has freed.
///
/// ```
/// use rpr3_core::{ForceError, Robot, SimulationSettings, Trajectory, Vec3};
/// use rpr3_core::simulate::simulate_reusing;
/// let robot = Robot::reference();
/// let settings = SimulationSettings { duration: 0.1, ..Default::default() };
/// let free = |_t: f64, _x: &Vec3, _v: &Vec3| Ok::<_, ForceError>(Vec3::zeros());
/// let first = simulate_reusing(&robot, &robot.home_pose(), &Vec3::zeros(), free, &settings, Trajectory::default()).unwrap();
/// let again = simulate_reusing(&robot, &robot.home_pose(), &Vec3::zeros(), free, &settings, first).unwrap();
/// assert_eq!(again.len(), 101);
/// ```
pub fn simulate_reusing(
    robot: &Robot,
    pose0: &Pose,
    velocity0: &Vec3,
    force: impl ForceLaw,
    settings: &SimulationSettings,
    trajectory: Trajectory,
) -> Result<Trajectory, Box<SimulationFailure>> {
    written_into(trajectory, |tr| {
        simulate_with(robot, pose0, velocity0, force, settings, tr, |_| Ok(()))
    })
}

/// Run `f` on `trajectory`: the trajectory, or the error with the samples before it.
fn written_into(
    mut trajectory: Trajectory,
    f: impl FnOnce(&mut Trajectory) -> Result<(), SimulationError>,
) -> Result<Trajectory, Box<SimulationFailure>> {
    match f(&mut trajectory) {
        Ok(()) => Ok(trajectory),
        Err(error) => Err(Box::new(SimulationFailure { error, trajectory })),
    }
}

/// The number of steps the settings ask for, after the check of every setting (before
/// anything is allocated).
pub(crate) fn checked_steps(settings: &SimulationSettings) -> Result<usize, SimulationError> {
    let bad = |setting: &'static str, reason: String| SimulationError::InvalidSettings {
        setting,
        reason,
    };
    if !(settings.dt.is_finite() && settings.dt > 0.0) {
        return Err(bad(
            "dt",
            format!("must be finite and > 0, got {}", settings.dt),
        ));
    }
    if !(settings.duration.is_finite() && settings.duration >= 0.0) {
        return Err(bad(
            "duration",
            format!("must be finite and >= 0, got {}", settings.duration),
        ));
    }
    let steps = crate::domain::step_count(settings.duration, settings.dt).map_err(|n| {
        bad(
            "duration",
            format!(
                "{n:e} steps of dt; at most {} samples",
                crate::domain::MAX_SAMPLES
            ),
        )
    })?;
    for (name, v) in [
        ("baumgarte.alpha", settings.baumgarte.alpha),
        ("baumgarte.beta", settings.baumgarte.beta),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(bad(name, format!("must be finite and >= 0, got {v}")));
        }
    }
    for k in 0..3 {
        if !settings.wrench[k].is_finite() {
            return Err(bad(
                "wrench",
                format!("wrench[{k}] must be finite, got {}", settings.wrench[k]),
            ));
        }
    }
    if let Method::DormandPrince(a) = settings.method {
        if !(a.rtol > 0.0
            && a.atol > 0.0
            && a.rtol.is_finite()
            && a.atol.is_finite()
            && a.h_min > 0.0)
        {
            return Err(bad(
                "rtol/atol",
                format!(
                    "must be finite and > 0, got rtol={}, atol={}, h_min={}",
                    a.rtol, a.atol, a.h_min
                ),
            ));
        }
    }
    Ok(steps)
}

/// The one simulation loop's entry: settings checked, the form chosen, the run written into
/// `traj` (cleared first), `observer` called after every sample.
fn simulate_with(
    robot: &Robot,
    pose0: &Pose,
    velocity0: &Vec3,
    mut force: impl ForceLaw,
    settings: &SimulationSettings,
    traj: &mut Trajectory,
    mut observer: impl FnMut(&Trajectory) -> Result<(), String>,
) -> Result<(), SimulationError> {
    // Emptied in every case, with room for the run when the settings allow one.
    let steps = checked_steps(settings);
    traj.clear_for(steps.as_ref().map_or(0, |n| n + 1));
    let steps = steps?;
    let js = robot
        .joint_state(pose0, velocity0)
        .map_err(SimulationError::InitialState)?;
    match settings.form {
        Form::Minimal => {
            let y0 = SVector::<f64, 6>::new(
                pose0[0],
                pose0[1],
                pose0[2],
                velocity0[0],
                velocity0[1],
                velocity0[2],
            );
            run(
                &MinimalModel {
                    robot,
                    wrench: settings.wrench,
                },
                y0,
                &mut force,
                settings,
                steps,
                traj,
                &mut observer,
            )
        }
        Form::Kkt | Form::Quasi => {
            let mut y0 = SVector::<f64, 18>::zeros();
            for i in 0..3 {
                y0[2 * i] = js.legs[i][0];
                y0[2 * i + 1] = js.legs[i][1];
                y0[9 + 2 * i] = js.leg_rates[i][0];
                y0[9 + 2 * i + 1] = js.leg_rates[i][1];
            }
            for k in 0..3 {
                y0[6 + k] = pose0[k];
                y0[15 + k] = velocity0[k];
            }
            let model = JointModel {
                robot,
                wrench: settings.wrench,
                quasi: settings.form == Form::Quasi,
                stab: settings.baumgarte,
                projection: settings.projection,
            };
            run(&model, y0, &mut force, settings, steps, traj, &mut observer)
        }
    }
}

/// Integrate and record `steps` steps from `y0` into `traj` (cleared, with room for them).
fn run<const N: usize, M: Model<N>>(
    model: &M,
    y0: SVector<f64, N>,
    force: &mut impl ForceLaw,
    settings: &SimulationSettings,
    steps: usize,
    traj: &mut Trajectory,
    observer: &mut impl FnMut(&Trajectory) -> Result<(), String>,
) -> Result<(), SimulationError> {
    let mut y = y0;
    let mut h_adapt = settings.dt;
    let hold = settings.force_sampling == ForceSampling::ZeroOrderHold;
    macro_rules! stop {
        ($e:expr) => {
            return Err($e)
        };
    }
    for k in 0..=steps {
        let t = if k == steps {
            settings
                .duration
                .max(k as f64 * settings.dt)
                .min(settings.duration)
        } else {
            k as f64 * settings.dt
        };
        let t = if k == 0 { 0.0 } else { t };
        if !finite(&y) {
            stop!(SimulationError::NonFinite {
                t,
                quantity: "state"
            });
        }
        let (x, v) = model.platform(&y);
        let tau = match force.force(t, &x, &v) {
            Ok(f) => f,
            Err(e) => stop!(SimulationError::Force { t, message: e.0 }),
        };
        if !tau.iter().all(|f| f.is_finite()) {
            stop!(SimulationError::NonFinite {
                t,
                quantity: "force"
            });
        }
        let (k1, reactions) = match model.deriv(&y, &tau) {
            Ok(d) => d,
            Err(e) => stop!(SimulationError::Dynamics { t, error: e }),
        };
        let s = match model.sample(&y, &k1, reactions, &tau) {
            Ok(s) => s,
            Err(e) => stop!(SimulationError::Dynamics { t, error: e }),
        };
        if settings.enforce_strokes {
            if let Err(v) = model.robot().check_strokes(&s.q) {
                stop!(SimulationError::OutsideStroke {
                    t,
                    leg: v.leg,
                    length: v.length,
                    min: v.min,
                    max: v.max
                });
            }
        }
        // Record.
        let (ke, pe) = s.energies;
        let det = s.det;
        if !(ke.is_finite() && pe.is_finite() && s.acceleration.iter().all(|a| a.is_finite())) {
            stop!(SimulationError::NonFinite {
                t,
                quantity: "acceleration or energy"
            });
        }
        traj.t.push(t);
        traj.pose.push(s.pose);
        traj.velocity.push(s.velocity);
        traj.acceleration.push(s.acceleration);
        traj.leg_lengths.push(s.q);
        traj.leg_rates.push(s.qd);
        traj.base_angles.push(Vec3::new(
            wrap_angle(s.theta[0]),
            wrap_angle(s.theta[1]),
            wrap_angle(s.theta[2]),
        ));
        traj.platform_angles
            .push(Vec3::from_fn(|i, _| wrap_angle(s.theta[i] - s.pose[2])));
        traj.force.push(tau);
        traj.reactions.push(s.reactions);
        traj.kinetic_energy.push(ke);
        traj.potential_energy.push(pe);
        traj.det_jacobian.push(det);
        traj.closure_residual.push(s.closure);
        if let Err(message) = observer(traj) {
            stop!(SimulationError::Observer { t, message });
        }
        if k == steps {
            break;
        }
        let t_next = if k + 1 == steps {
            settings.duration
        } else {
            (k + 1) as f64 * settings.dt
        };
        let h = t_next - t;
        let mut rhs = Stages {
            model,
            force: &mut *force,
            held: hold.then_some(tau),
        };
        let next = match settings.method {
            Method::Rk4 => rk4_step(&mut rhs, t, &y, h, &k1).map_err(IntegrationError::Rhs),
            Method::DormandPrince(a) => dopri5_advance(
                &mut rhs,
                t,
                &y,
                t_next,
                &k1,
                &mut h_adapt,
                &a,
                &mut traj.stats,
            ),
        };
        y = match next {
            Ok(y) => model.post_step(y),
            Err(IntegrationError::Rhs(RhsError::Dyn(e))) => {
                stop!(SimulationError::Dynamics { t, error: e })
            }
            Err(IntegrationError::Rhs(RhsError::Force(e))) => {
                stop!(SimulationError::Force { t, message: e.0 })
            }
            Err(IntegrationError::StepTooSmall { t, h }) => {
                stop!(SimulationError::Integrator {
                    t,
                    reason: format!("step {h:e} below h_min")
                })
            }
            Err(IntegrationError::TooManySteps { t }) => stop!(SimulationError::Integrator {
                t,
                reason: "too many steps".into()
            }),
        };
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::RobotDescription;

    fn zero(_t: f64, _x: &Pose, _v: &Vec3) -> Result<Vec3, ForceError> {
        Ok(Vec3::zeros())
    }

    #[test]
    fn energy_is_conserved_without_forces() {
        let r = Robot::reference();
        let s = SimulationSettings {
            duration: 10.0,
            ..Default::default()
        };
        let tr = simulate(&r, &r.home_pose(), &Vec3::new(2.0, -1.0, 0.1), zero, &s).unwrap();
        assert_eq!(tr.len(), 10_001);
        let e0 = tr.kinetic_energy[0];
        let drift = tr
            .kinetic_energy
            .iter()
            .map(|e| (e - e0).abs())
            .fold(0.0, f64::max)
            / e0;
        assert!(drift <= 1e-8, "relative drift {drift:e}");
    }

    #[test]
    fn kkt_with_stabilisation_keeps_the_loops_closed_and_matches_minimal() {
        let r = Robot::reference();
        let v0 = Vec3::new(2.0, -1.0, 0.1);
        let law = |t: f64, _x: &Pose, _v: &Vec3| {
            Ok::<_, ForceError>(Vec3::new((2.0 * t).sin(), 0.5, -(t).cos()))
        };
        let base = SimulationSettings {
            duration: 10.0,
            ..Default::default()
        };
        let m = simulate(&r, &r.home_pose(), &v0, law, &base).unwrap();
        for form in [Form::Kkt, Form::Quasi] {
            let k = simulate(
                &r,
                &r.home_pose(),
                &v0,
                law,
                &SimulationSettings { form, ..base },
            )
            .unwrap();
            let worst = k.closure_residual.iter().copied().fold(0.0, f64::max);
            assert!(
                worst <= 1e-9 * r.length_scale(),
                "{form:?}: closure {worst:e}"
            );
            let dx = (k.pose[10_000] - m.pose[10_000]).norm();
            assert!(dx < 1e-6, "{form:?}: {dx:e}");
        }
        // Without projection nor Baumgarte the residual drifts but stays small; with Baumgarte
        // alone it stays bounded.
        let bg = SimulationSettings {
            form: Form::Kkt,
            projection: false,
            ..base
        };
        let k = simulate(&r, &r.home_pose(), &v0, law, &bg).unwrap();
        assert!(k.closure_residual.iter().copied().fold(0.0, f64::max) < 1e-6);
    }

    #[test]
    fn adaptive_agrees_with_rk4() {
        let r = Robot::reference();
        let v0 = Vec3::new(1.0, 1.0, -0.2);
        let s = SimulationSettings {
            duration: 2.0,
            dt: 1e-2,
            ..Default::default()
        };
        let a = simulate(
            &r,
            &r.home_pose(),
            &v0,
            zero,
            &SimulationSettings {
                method: Method::DormandPrince(AdaptiveSettings::default()),
                ..s
            },
        )
        .unwrap();
        let fine = simulate(
            &r,
            &r.home_pose(),
            &v0,
            zero,
            &SimulationSettings { dt: 1e-4, ..s },
        )
        .unwrap();
        assert!(
            (a.pose[200] - fine.pose[20_000]).norm() < 1e-8,
            "{}",
            (a.pose[200] - fine.pose[20_000]).norm()
        );
        assert!(a.stats.accepted > 0);
    }

    #[test]
    fn leaving_the_strokes_stops_with_the_partial_trajectory() {
        let r = Robot::reference();
        let s = SimulationSettings {
            duration: 10.0,
            ..Default::default()
        };
        let push =
            |_t: f64, _x: &Pose, _v: &Vec3| Ok::<_, ForceError>(Vec3::new(50.0, -20.0, -20.0));
        let f = simulate(&r, &r.home_pose(), &Vec3::zeros(), push, &s).unwrap_err();
        match f.error {
            SimulationError::OutsideStroke { t, leg, length, .. } => {
                assert!(t > 0.0 && t < 10.0);
                assert!(!r.strokes()[leg].contains(length));
                assert_eq!(f.trajectory.len(), (t / s.dt).round() as usize);
                assert!(r.within_strokes(f.trajectory.leg_lengths.last().unwrap()));
            }
            e => panic!("{e:?}"),
        }
        // With strokes off the same run goes on until something else happens (or the end).
        let off = SimulationSettings {
            enforce_strokes: false,
            duration: 0.5,
            ..s
        };
        assert!(simulate(&r, &r.home_pose(), &Vec3::zeros(), push, &off).is_ok());
    }

    /// Every signal of two trajectories, bit for bit.
    fn same_bits(a: &Trajectory, b: &Trajectory) -> bool {
        let bits = |t: &Trajectory| t.values().map(f64::to_bits).collect::<Vec<_>>();
        a.len() == b.len() && a.stats == b.stats && bits(a) == bits(b)
    }

    /// A trajectory whose signals were edited to different lengths counts its complete
    /// samples, and its values stay within them (the logger's steps: `log::tests`).
    #[test]
    fn a_trajectory_edited_by_hand_counts_its_complete_samples() {
        let r = Robot::reference();
        let s = SimulationSettings {
            duration: 0.01,
            ..Default::default()
        };
        let mut tr = simulate(&r, &r.home_pose(), &Vec3::zeros(), zero, &s).unwrap();
        assert_eq!(tr.len(), 11);
        tr.reactions.pop();
        tr.t.push(1.0);
        assert_eq!(tr.len(), 10);
        assert_eq!(tr.values().count(), 10 * 35);
        tr.closure_residual.clear();
        assert!(tr.is_empty() && tr.values().next().is_none());
    }

    #[test]
    fn a_reused_trajectory_is_the_fresh_one_without_a_new_allocation() {
        let r = Robot::reference();
        let s = SimulationSettings {
            duration: 1.0,
            ..Default::default()
        };
        let push =
            |_t: f64, _x: &Pose, _v: &Vec3| Ok::<_, ForceError>(Vec3::new(50.0, -20.0, -20.0));
        let v0 = Vec3::new(1.0, -0.5, 0.1);
        let mut tr = Trajectory::default();
        // A failed run first: the samples before the failure, as `simulate` gives them.
        let long = SimulationSettings {
            duration: 10.0,
            ..s
        };
        let err = simulate_into(&r, &r.home_pose(), &Vec3::zeros(), push, &long, &mut tr);
        let fresh = simulate(&r, &r.home_pose(), &Vec3::zeros(), push, &long).unwrap_err();
        assert_eq!(err, Err(fresh.error));
        assert!(tr.len() > 10 && same_bits(&tr, &fresh.trajectory));
        // Then full runs of every form into the same storage: the fresh result, bit for bit.
        let capacity = tr.t.capacity();
        let first = tr.pose.as_ptr();
        for form in [Form::Minimal, Form::Kkt, Form::Quasi] {
            let s = SimulationSettings { form, ..s };
            simulate_into(&r, &r.home_pose(), &v0, zero, &s, &mut tr).unwrap();
            let fresh = simulate(&r, &r.home_pose(), &v0, zero, &s).unwrap();
            assert!(same_bits(&tr, &fresh), "{form:?}");
            assert_eq!(tr.len(), 1001);
        }
        // 1001 samples fit in what the failed 10 s run reserved: nothing was reallocated.
        assert!(capacity >= 10_001);
        assert_eq!((tr.t.capacity(), tr.pose.as_ptr()), (capacity, first));
        // An invalid setting leaves an empty trajectory, not the last run's samples.
        let bad = SimulationSettings { dt: -1.0, ..s };
        assert!(simulate_into(&r, &r.home_pose(), &v0, zero, &bad, &mut tr).is_err());
        assert!(tr.is_empty());
    }

    #[test]
    fn errors_are_typed() {
        let r = Robot::reference();
        let s = SimulationSettings {
            duration: 0.1,
            ..Default::default()
        };
        let nan =
            |_t: f64, _x: &Pose, _v: &Vec3| Ok::<_, ForceError>(Vec3::new(f64::NAN, 0.0, 0.0));
        assert!(matches!(
            simulate(&r, &r.home_pose(), &Vec3::zeros(), nan, &s)
                .unwrap_err()
                .error,
            SimulationError::NonFinite {
                quantity: "force",
                ..
            }
        ));
        let failing = |t: f64, _x: &Pose, _v: &Vec3| {
            if t > 0.05 {
                Err(ForceError("boom".into()))
            } else {
                Ok(Vec3::zeros())
            }
        };
        let e = simulate(&r, &r.home_pose(), &Vec3::zeros(), failing, &s).unwrap_err();
        assert!(matches!(e.error, SimulationError::Force { .. }) && e.trajectory.len() > 40);
        let bad = SimulationSettings { dt: 0.0, ..s };
        assert!(matches!(
            simulate(&r, &r.home_pose(), &Vec3::zeros(), zero, &bad)
                .unwrap_err()
                .error,
            SimulationError::InvalidSettings { setting: "dt", .. }
        ));
        let singular_start = Pose::new(0.0, 10.0 / 3f64.sqrt(), 0.0);
        assert!(matches!(
            simulate(&r, &singular_start, &Vec3::zeros(), zero, &s)
                .unwrap_err()
                .error,
            SimulationError::InitialState(_)
        ));
        // The quasi form reports a singular state (here: it starts on φ = −π/3).
        let mut d = RobotDescription::reference();
        d.strokes = [crate::robot::Stroke { min: 0.0, max: 1e3 }; 3];
        let r = Robot::new(d).unwrap();
        let x_s = Pose::new(50.0, 30.0, -std::f64::consts::FRAC_PI_3);
        let spin = SimulationSettings {
            form: Form::Quasi,
            duration: 1.0,
            ..Default::default()
        };
        let e = simulate(&r, &x_s, &Vec3::new(0.0, 0.0, -1.0), zero, &spin).unwrap_err();
        assert!(
            matches!(
                e.error,
                SimulationError::Dynamics {
                    t: 0.0,
                    error: KinematicsError::Singular { .. }
                }
            ),
            "{:?}",
            e.error
        );
        // The minimal and KKT forms go through det J_A = 0 (it changes sign on the way).
        let x0 = Pose::new(50.0, 30.0, -0.9);
        for form in [Form::Minimal, Form::Kkt] {
            let ok = simulate(
                &r,
                &x0,
                &Vec3::new(0.0, 0.0, -1.0),
                zero,
                &SimulationSettings { form, ..spin },
            )
            .unwrap();
            assert!(
                ok.det_jacobian[0] > 0.0 && *ok.det_jacobian.last().unwrap() < 0.0,
                "{form:?}"
            );
        }
    }

    #[test]
    fn zero_order_hold_holds() {
        let r = Robot::reference();
        let s = SimulationSettings {
            duration: 0.01,
            force_sampling: ForceSampling::ZeroOrderHold,
            ..Default::default()
        };
        let mut calls = 0;
        let law = |_t: f64, _x: &Pose, _v: &Vec3| {
            calls += 1;
            Ok::<_, ForceError>(Vec3::new(1.0, 0.0, 0.0))
        };
        simulate(&r, &r.home_pose(), &Vec3::zeros(), law, &s).unwrap();
        assert_eq!(calls, 11);
    }
}
