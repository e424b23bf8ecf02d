//! Simulation of a member of the family (docs/model.md §12): the minimal form integrated in
//! `(x, ẋ)` by RK4 or Dormand–Prince under a force law, with the 3-RPR's settings
//! ([`SimulationSettings`]) and its typed stops ([`SimulationError`]).
//!
//! The run stops, with every sample before it, where a leg cannot follow: a leg leaving its
//! range ([`SimulationError::OutsideRange`], when `enforce_strokes`), a leg reaching its
//! type-1 singularity or the edge of its reach ([`SimulationError::Dynamics`] with
//! [`KinematicsError::LegSingular`] or [`KinematicsError::Unreachable`]: the legs' working
//! modes are held, so an RRR elbow never flips silently), a non-finite state, a failing force
//! law or integrator.

use super::Mechanism;
use crate::error::KinematicsError;
use crate::integrate::{AdaptiveStats, dopri5_advance, rk4_step};
use crate::kinematics::check_finite;
use crate::math::{Pose, Vec3};
use crate::simulate::{
    ForceError, ForceLaw, ForceSampling, Form, Method, SimulationError, SimulationSettings,
    checked_steps,
};
use nalgebra::SVector;

/// A member's recorded run: one sample per output time `t_k = k·dt`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FamilyTrajectory {
    /// Times (s).
    pub t: Vec<f64>,
    /// Platform poses.
    pub pose: Vec<Pose>,
    /// Platform velocities (base frame).
    pub velocity: Vec<Vec3>,
    /// Platform accelerations.
    pub acceleration: Vec<Vec3>,
    /// The actuated coordinates (the legs' working modes).
    pub actuated: Vec<Vec3>,
    /// Their rates.
    pub actuated_rates: Vec<Vec3>,
    /// The actuated efforts applied.
    pub effort: Vec<Vec3>,
    /// Kinetic energy.
    pub kinetic_energy: Vec<f64>,
    /// Gravity's potential energy.
    pub potential_energy: Vec<f64>,
    /// The power the joints' friction dissipates.
    pub dissipation: Vec<f64>,
}

impl FamilyTrajectory {
    /// The number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Whether no sample was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// A member's failed run: the error and every sample recorded before it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{error} ({} samples recorded)", trajectory.len())]
pub struct FamilySimulationFailure {
    /// Why it stopped.
    pub error: SimulationError,
    /// The samples up to the last valid time.
    pub trajectory: FamilyTrajectory,
}

/// What the right-hand side can fail with.
#[derive(Debug)]
enum Stop {
    Dynamics(KinematicsError),
    Force(ForceError),
}

impl Mechanism {
    /// Simulate from `(pose0, velocity0)` under the actuated efforts of `law` (a closure
    /// `(t, x, ẋ) → τ` or any [`ForceLaw`]) with `settings`' step, duration, integrator, force
    /// sampling, wrench and `enforce_strokes` (here: every leg's range). `settings.form` must
    /// be [`Form::Minimal`] (the family has no 9-coordinate form); `baumgarte` and
    /// `projection` do not apply.
    ///
    /// ```
    /// use rpr3_core::{family::Mechanism, ForceError, Pose, SimulationSettings, Vec3};
    /// let m = Mechanism::reference_rrr();
    /// let x0 = m.home_pose() + Pose::new(2.0, -1.0, 0.1);
    /// let settings = SimulationSettings { duration: 0.5, ..Default::default() };
    /// let free = |_t: f64, _x: &Pose, _v: &Vec3| Ok::<_, ForceError>(Vec3::zeros());
    /// let run = m.simulate(&x0, &Vec3::new(1.0, 0.0, 0.0), free, &settings).unwrap();
    /// let e = |k: usize| run.kinetic_energy[k] + run.potential_energy[k];
    /// assert_eq!(run.len(), 501);
    /// assert!((e(500) - e(0)).abs() <= 1e-9 * e(0));
    /// ```
    ///
    /// Errors: [`SimulationError::InvalidSettings`] for a bad setting (checked before anything
    /// is allocated), [`SimulationError::InitialState`] for a bad or unreachable initial
    /// state; [`SimulationError::OutsideRange`] for a leg leaving its range (with
    /// `enforce_strokes`), [`SimulationError::Dynamics`] for a leg at its type-1 singularity
    /// or the edge of its reach (the working modes are held: an RRR elbow never flips
    /// silently), and the integrator's and the force law's stops, each with the samples
    /// recorded before it.
    pub fn simulate(
        &self,
        pose0: &Pose,
        velocity0: &Vec3,
        mut law: impl ForceLaw,
        settings: &SimulationSettings,
    ) -> Result<FamilyTrajectory, Box<FamilySimulationFailure>> {
        let fail = |error, trajectory| Box::new(FamilySimulationFailure { error, trajectory });
        let steps = checked_steps(settings).map_err(|e| fail(e, FamilyTrajectory::default()))?;
        if settings.form != Form::Minimal {
            let error = SimulationError::InvalidSettings {
                setting: "form",
                reason: format!(
                    "a Mechanism integrates the minimal form only, got {:?}",
                    settings.form
                ),
            };
            return Err(fail(error, FamilyTrajectory::default()));
        }
        let w = settings.wrench;
        self.minimal_dynamics(pose0, velocity0, &w).map_err(|e| {
            fail(
                SimulationError::InitialState(e),
                FamilyTrajectory::default(),
            )
        })?;
        let n = steps + 1;
        let mut tr = FamilyTrajectory {
            t: Vec::with_capacity(n),
            pose: Vec::with_capacity(n),
            velocity: Vec::with_capacity(n),
            acceleration: Vec::with_capacity(n),
            actuated: Vec::with_capacity(n),
            actuated_rates: Vec::with_capacity(n),
            effort: Vec::with_capacity(n),
            kinetic_energy: Vec::with_capacity(n),
            potential_energy: Vec::with_capacity(n),
            dissipation: Vec::with_capacity(n),
        };
        let dt = settings.dt;
        let mut y = SVector::<f64, 6>::zeros();
        y.fixed_rows_mut::<3>(0).copy_from(pose0);
        y.fixed_rows_mut::<3>(3).copy_from(velocity0);
        let mut h = dt;
        let mut stats = AdaptiveStats::default();
        for k in 0..=steps {
            let t = k as f64 * dt;
            let (x, v): (Pose, Vec3) = (y.fixed_rows::<3>(0).into(), y.fixed_rows::<3>(3).into());
            if !y.iter().all(|c| c.is_finite()) {
                let e = SimulationError::NonFinite {
                    t,
                    quantity: "state",
                };
                return Err(fail(e, tr));
            }
            // The sample at t_k: the effort, the dynamics, the limits.
            let tau = match law.force(t, &x, &v) {
                Ok(f) if f.iter().all(|c| c.is_finite()) => f,
                Ok(_) => {
                    let e = SimulationError::NonFinite {
                        t,
                        quantity: "force",
                    };
                    return Err(fail(e, tr));
                }
                Err(e) => return Err(fail(SimulationError::Force { t, message: e.0 }, tr)),
            };
            // One pass over the legs (with the actuated angles) for q, M, h and ẍ.
            let sample = check_finite("velocity", &v)
                .and_then(|_| self.points(&x))
                .and_then(|p| {
                    let d = self.dynamics_at(&p, &x, &v, &w)?;
                    let acc = self.accelerations(&d, &tau)?;
                    Ok((
                        d,
                        acc,
                        Vec3::new(p[0].actuated, p[1].actuated, p[2].actuated),
                    ))
                });
            let (d, acc, q) = match sample {
                Ok(s) => s,
                Err(error) => return Err(fail(SimulationError::Dynamics { t, error }, tr)),
            };
            if settings.enforce_strokes {
                if let Err(l) = self.check_limits(&q) {
                    let e = SimulationError::OutsideRange {
                        t,
                        leg: l.leg,
                        kind: l.kind,
                        what: l.what,
                        value: l.value,
                        min: l.min,
                        max: l.max,
                    };
                    return Err(fail(e, tr));
                }
            }
            tr.t.push(t);
            tr.pose.push(x);
            tr.velocity.push(v);
            tr.acceleration.push(acc);
            tr.actuated.push(q);
            tr.actuated_rates.push(d.actuated_rates);
            tr.effort.push(tau);
            tr.kinetic_energy.push(d.kinetic_energy);
            tr.potential_energy.push(d.potential_energy);
            tr.dissipation.push(d.dissipation);
            if k == steps {
                break;
            }
            // The step to t_{k+1}.
            let held = settings.force_sampling == ForceSampling::ZeroOrderHold;
            let mut rhs = |s: f64, y: &SVector<f64, 6>| -> Result<SVector<f64, 6>, Stop> {
                let (x, v): (Pose, Vec3) =
                    (y.fixed_rows::<3>(0).into(), y.fixed_rows::<3>(3).into());
                let f = if held {
                    tau
                } else {
                    law.force(s, &x, &v).map_err(Stop::Force)?
                };
                let a = self
                    .forward_dynamics(&x, &v, &f, &w)
                    .map_err(Stop::Dynamics)?;
                let mut out = SVector::<f64, 6>::zeros();
                out.fixed_rows_mut::<3>(0).copy_from(&v);
                out.fixed_rows_mut::<3>(3).copy_from(&a);
                Ok(out)
            };
            let mut k1 = SVector::<f64, 6>::zeros();
            k1.fixed_rows_mut::<3>(0).copy_from(&v);
            k1.fixed_rows_mut::<3>(3).copy_from(&acc);
            let next = match settings.method {
                Method::Rk4 => rk4_step(&mut rhs, t, &y, dt, &k1).map_err(|e| match e {
                    Stop::Dynamics(error) => SimulationError::Dynamics { t, error },
                    Stop::Force(e) => SimulationError::Force { t, message: e.0 },
                }),
                Method::DormandPrince(a) => {
                    dopri5_advance(&mut rhs, t, &y, t + dt, &k1, &mut h, &a, &mut stats).map_err(
                        |e| match e {
                            crate::integrate::IntegrationError::Rhs(Stop::Dynamics(error)) => {
                                SimulationError::Dynamics { t, error }
                            }
                            crate::integrate::IntegrationError::Rhs(Stop::Force(e)) => {
                                SimulationError::Force { t, message: e.0 }
                            }
                            other => SimulationError::Integrator {
                                t,
                                reason: format!("{other:?}"),
                            },
                        },
                    )
                }
            };
            match next {
                Ok(n) => y = n,
                Err(e) => return Err(fail(e, tr)),
            }
        }
        Ok(tr)
    }
}
