//! Closed-loop inverse kinematics (docs/model.md §6, report §2.3–2.6): the direct kinematics solved
//! in time by integrating `x̂̇` so that `f(x̂)` tracks `q_d(t) = f(x_d(t))`.
//!
//! With `e = q_d − f(x̂)`:
//! - inverse: `x̂̇ = J_A(x̂)⁻¹ (q̇_d + K e)`;
//! - transpose: `x̂̇ = J_A(x̂)ᵀ K e`;
//! - damped least squares: `x̂̇ = J_Aᵀ (J_A J_Aᵀ + k² I)⁻¹ (q̇_d + K e)`.

use crate::kinematics::check_finite;
use crate::math::{Mat3, Pose, Vec3};
use crate::reference::Reference;
use crate::robot::Robot;
use crate::verdict::Verdict;

/// The CLIK law.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClikLaw {
    /// Jacobian inverse.
    Inverse,
    /// Jacobian transpose.
    Transpose,
    /// Damped least squares (damping `k` in [`ClikSettings::damping`]).
    Damped,
}

/// The integration rule of the estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClikIntegrator {
    /// Explicit Euler (the report's choice).
    Euler,
    /// Classical Runge–Kutta 4.
    Rk4,
}

/// CLIK settings.
///
/// ```
/// let s = rpr3_core::ClikSettings::default();
/// assert_eq!((s.gain[(0, 0)], s.damping, s.dt, s.duration), (1.0, 1.0, 1e-3, 10.0));
/// assert_eq!(s.singularity_threshold, 1e-3);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClikSettings {
    /// The law (default inverse).
    pub law: ClikLaw,
    /// Gain `K` (default `I`).
    pub gain: Mat3,
    /// Damping `k` of the damped law (default 1).
    pub damping: f64,
    /// Step (default `1e-3`, docs/model.md §6).
    pub dt: f64,
    /// Duration (default 10).
    pub duration: f64,
    /// Integration rule (default Euler).
    pub integrator: ClikIntegrator,
    /// The inverse law stops (outcome [`ClikOutcome::Singular`]) when
    /// [`Robot::singularity_measure`] of `J_A(x̂)` falls below this, or when `det J_A(x̂)`
    /// changes sign between two steps (default `1e-3`).
    pub singularity_threshold: f64,
    /// Initial estimate (default: the robot's home pose).
    pub start: Option<Pose>,
    /// The final pose error (length units) within which the run has reached its reference
    /// ([`ClikRun::verdict`]; default [`Verdict::default_tolerance`]).
    pub tolerance: Option<f64>,
}

impl Default for ClikSettings {
    fn default() -> Self {
        Self {
            law: ClikLaw::Inverse,
            gain: Mat3::identity(),
            damping: 1.0,
            dt: 1e-3,
            duration: 10.0,
            integrator: ClikIntegrator::Euler,
            singularity_threshold: 1e-3,
            start: None,
            tolerance: None,
        }
    }
}

/// How a CLIK run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ClikOutcome {
    /// It ran for the whole duration.
    Completed,
    /// The inverse law met a singular `J_A(x̂)` at time `t` (the run stops there).
    Singular {
        /// When.
        t: f64,
        /// The singularity measure there.
        measure: f64,
    },
    /// The estimate diverged (non-finite, a leg of zero length, a joint error or a position
    /// error above `10·L`, or an orientation error above `10π`) at time `t` (the run stops
    /// there).
    Diverged {
        /// When.
        t: f64,
    },
}

/// A CLIK run, one sample per step.
#[derive(Debug, Clone, PartialEq)]
pub struct ClikRun {
    /// Time.
    pub t: Vec<f64>,
    /// `x_d(t)`.
    pub reference: Vec<Pose>,
    /// The estimate `x̂(t)`.
    pub estimate: Vec<Pose>,
    /// `q_d(t) = f(x_d(t))`.
    pub joint_reference: Vec<Vec3>,
    /// `e = q_d − f(x̂)`.
    pub joint_error: Vec<Vec3>,
    /// `x_d − x̂`.
    pub pose_error: Vec<Vec3>,
    /// `det J_A(x̂)`.
    pub det_jacobian: Vec<f64>,
    /// How it ended.
    pub outcome: ClikOutcome,
    /// Whether it reached the reference's final pose within the settings' tolerance (in its
    /// assembly mode), or stopped early ([`Verdict::judge`]).
    pub verdict: Verdict,
}

/// Invalid CLIK settings.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid CLIK setting {setting}: {reason}")]
pub struct ClikError {
    /// The setting.
    pub setting: &'static str,
    /// What is wrong.
    pub reason: String,
}

enum Step {
    Rate(Vec3),
    Singular(f64),
    Degenerate,
}

fn clik_rate(robot: &Robot, s: &ClikSettings, xh: &Pose, qd: &Vec3, qd_dot: &Vec3) -> Step {
    let (q, j, ok) = robot.lengths_and_jacobian_unchecked(xh);
    if !ok || !q.iter().all(|v| v.is_finite()) {
        return Step::Degenerate;
    }
    let e = qd - q;
    match s.law {
        ClikLaw::Inverse => {
            let m = robot.singularity_measure(&j);
            if m.is_nan() || m < s.singularity_threshold {
                return Step::Singular(m);
            }
            match j.try_inverse() {
                Some(inv) => Step::Rate(inv * (qd_dot + s.gain * e)),
                None => Step::Singular(0.0),
            }
        }
        ClikLaw::Transpose => Step::Rate(j.transpose() * (s.gain * e)),
        ClikLaw::Damped => {
            let a = j * j.transpose() + Mat3::identity() * (s.damping * s.damping);
            match a.cholesky() {
                Some(c) => Step::Rate(j.transpose() * c.solve(&(qd_dot + s.gain * e))),
                None => Step::Singular(0.0),
            }
        }
    }
}

/// Run CLIK against `reference` (docs/model.md §6).
///
/// ```
/// use rpr3_core::{ClikLaw, ClikSettings, Robot, clik, reference::report};
/// let robot = Robot::reference();
/// let run = clik(&robot, &report::test1(), &ClikSettings { law: ClikLaw::Inverse, duration: 10.0, ..Default::default() }).unwrap();
/// let e = run.pose_error.last().unwrap().norm();
/// assert!(e < 1e-3 * run.pose_error[0].norm());
/// ```
pub fn clik(
    robot: &Robot,
    reference: &dyn Reference,
    settings: &ClikSettings,
) -> Result<ClikRun, ClikError> {
    let bad = |setting, reason: String| Err(ClikError { setting, reason });
    if !(settings.dt.is_finite() && settings.dt > 0.0) {
        return bad("dt", format!("must be finite and > 0, got {}", settings.dt));
    }
    if !(settings.duration.is_finite() && settings.duration >= 0.0) {
        return bad(
            "duration",
            format!("must be finite and >= 0, got {}", settings.duration),
        );
    }
    if !settings.gain.iter().all(|g| g.is_finite()) {
        return bad("gain", "must be finite".into());
    }
    if !(settings.damping.is_finite() && settings.damping >= 0.0) {
        return bad(
            "damping",
            format!("must be finite and >= 0, got {}", settings.damping),
        );
    }
    if !(settings.singularity_threshold.is_finite() && settings.singularity_threshold >= 0.0) {
        return bad(
            "singularity_threshold",
            format!(
                "must be finite and >= 0, got {}",
                settings.singularity_threshold
            ),
        );
    }
    if let Some(tol) = settings.tolerance {
        if !(tol.is_finite() && tol > 0.0) {
            return bad("tolerance", format!("must be finite and > 0, got {tol}"));
        }
    }
    let start = settings.start.unwrap_or_else(|| robot.home_pose());
    if check_finite("start", &start).is_err() {
        return bad("start", "must be finite".into());
    }
    let steps = match crate::domain::step_count(settings.duration, settings.dt) {
        Ok(n) => n,
        Err(n) => {
            return bad(
                "duration",
                format!(
                    "{n:e} steps; at most {} samples",
                    crate::domain::MAX_SAMPLES
                ),
            );
        }
    };
    let mut run = ClikRun {
        t: Vec::with_capacity(steps + 1),
        reference: Vec::with_capacity(steps + 1),
        estimate: Vec::with_capacity(steps + 1),
        joint_reference: Vec::with_capacity(steps + 1),
        joint_error: Vec::with_capacity(steps + 1),
        pose_error: Vec::with_capacity(steps + 1),
        det_jacobian: Vec::with_capacity(steps + 1),
        outcome: ClikOutcome::Completed,
        verdict: Verdict::Stopped,
    };
    // q_d and q̇_d from the reference.
    let joint_ref = |t: f64| -> (Pose, Vec3, Vec3) {
        let r = reference.sample(t);
        let (q, j, _) = robot.lengths_and_jacobian_unchecked(&r.pose);
        (r.pose, q, j * r.velocity)
    };
    let big = 10.0 * robot.length_scale();
    let mut xh = start;
    let mut last_det: Option<f64> = None;
    for k in 0..=steps {
        let t = if k == steps {
            settings.duration
        } else {
            k as f64 * settings.dt
        };
        let (xd, qd, _) = joint_ref(t);
        let (q, j, ok) = robot.lengths_and_jacobian_unchecked(&xh);
        let e = qd - q;
        let wandered = !((xh[0] - xd[0]).hypot(xh[1] - xd[1]) < big
            && (xh[2] - xd[2]).abs() < 10.0 * std::f64::consts::PI);
        if !ok
            || !xh.iter().all(|v| v.is_finite())
            || e.norm().is_nan()
            || e.norm() >= big
            || wandered
        {
            run.outcome = ClikOutcome::Diverged { t };
            break;
        }
        let det = j.determinant();
        if settings.law == ClikLaw::Inverse {
            let m = robot.singularity_measure(&j);
            let crossed = last_det.is_some_and(|d| d * det < 0.0);
            if m.is_nan() || m < settings.singularity_threshold || crossed {
                run.outcome = ClikOutcome::Singular { t, measure: m };
                break;
            }
        }
        last_det = Some(det);
        run.t.push(t);
        run.reference.push(xd);
        run.estimate.push(xh);
        run.joint_reference.push(qd);
        run.joint_error.push(e);
        run.pose_error.push(xd - xh);
        run.det_jacobian.push(det);
        if k == steps {
            break;
        }
        let h = (if k + 1 == steps {
            settings.duration
        } else {
            (k + 1) as f64 * settings.dt
        }) - t;
        let rate = |ts: f64, x: &Pose| -> Step {
            let (_, qd, qdd) = joint_ref(ts);
            clik_rate(robot, settings, x, &qd, &qdd)
        };
        let next = match settings.integrator {
            ClikIntegrator::Euler => match rate(t, &xh) {
                Step::Rate(v) => Ok(xh + h * v),
                other => Err(other),
            },
            ClikIntegrator::Rk4 => (|| {
                let k1 = match rate(t, &xh) {
                    Step::Rate(v) => v,
                    o => return Err(o),
                };
                let k2 = match rate(t + 0.5 * h, &(xh + 0.5 * h * k1)) {
                    Step::Rate(v) => v,
                    o => return Err(o),
                };
                let k3 = match rate(t + 0.5 * h, &(xh + 0.5 * h * k2)) {
                    Step::Rate(v) => v,
                    o => return Err(o),
                };
                let k4 = match rate(t + h, &(xh + h * k3)) {
                    Step::Rate(v) => v,
                    o => return Err(o),
                };
                Ok(xh + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4))
            })(),
        };
        match next {
            Ok(x) => xh = x,
            Err(Step::Singular(m)) => {
                run.outcome = ClikOutcome::Singular { t, measure: m };
                break;
            }
            Err(_) => {
                run.outcome = ClikOutcome::Diverged { t };
                break;
            }
        }
    }
    if let (Some(x), Some(xd)) = (run.estimate.last(), run.reference.last()) {
        let stopped = run.outcome != ClikOutcome::Completed;
        run.verdict = Verdict::judge(robot, stopped, x, xd, settings.tolerance);
    }
    Ok(run)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::report;

    #[test]
    fn all_laws_converge_on_test1() {
        let r = Robot::reference();
        for law in [ClikLaw::Inverse, ClikLaw::Transpose, ClikLaw::Damped] {
            for integrator in [ClikIntegrator::Euler, ClikIntegrator::Rk4] {
                let s = ClikSettings {
                    law,
                    integrator,
                    duration: 30.0,
                    gain: Mat3::identity() * 5.0,
                    ..Default::default()
                };
                let run = clik(&r, &report::test1(), &s).unwrap();
                assert_eq!(run.outcome, ClikOutcome::Completed);
                let e = run.joint_error.last().unwrap().norm();
                assert!(e < 1e-3, "{law:?} {integrator:?}: {e}");
            }
        }
    }

    #[test]
    fn inverse_law_with_exact_start_tracks_to_roundoff() {
        // With x̂(0) = x_d(0) and the feed-forward q̇_d, the continuous inverse law has e ≡ 0;
        // RK4 keeps it at the integration error.
        let r = Robot::reference();
        let reference = report::clik_test2(&r.home_pose());
        let s = ClikSettings {
            integrator: ClikIntegrator::Rk4,
            gain: Mat3::identity() * 20.0,
            duration: 5.0,
            ..Default::default()
        };
        let run = clik(&r, &reference, &s).unwrap();
        let worst = run.pose_error.iter().map(|e| e.norm()).fold(0.0, f64::max);
        assert!(worst < 1e-9, "{worst:e}");
    }

    #[test]
    fn settings_are_checked() {
        let r = Robot::reference();
        let bad = ClikSettings {
            dt: -1.0,
            ..Default::default()
        };
        assert_eq!(clik(&r, &report::test1(), &bad).unwrap_err().setting, "dt");
        let bad = ClikSettings {
            damping: f64::NAN,
            ..Default::default()
        };
        assert_eq!(
            clik(&r, &report::test1(), &bad).unwrap_err().setting,
            "damping"
        );
    }
}
