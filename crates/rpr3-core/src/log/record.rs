//! The producers: the runs the logger writes whole (a simulation, a failed one, a CLIK run, a
//! scenario), each as its steps and its outcome.

use super::{LogError, Step};
use crate::clik::{ClikOutcome, ClikRun};
use crate::math::Vec3;
use crate::robot::Robot;
use crate::scenario::ScenarioResult;
use crate::simulate::{SimulationError, SimulationFailure, Trajectory};

/// A run the logger can write whole: its steps and how it ended.
pub trait RunRecord {
    /// Number of steps.
    fn steps(&self) -> usize;
    /// Step `k` (`k < steps()`).
    fn step(&self, k: usize) -> Step;
    /// How it ended: a message and whether it is a normal end (`None`: not known).
    fn outcome(&self) -> Option<(String, bool)> {
        None
    }
}

impl RunRecord for Trajectory {
    fn steps(&self) -> usize {
        self.len()
    }
    fn step(&self, k: usize) -> Step {
        Step {
            t: self.t[k],
            pose: self.pose[k],
            velocity: Some(self.velocity[k]),
            acceleration: Some(self.acceleration[k]),
            leg_lengths: Some(self.leg_lengths[k]),
            leg_rates: Some(self.leg_rates[k]),
            base_angles: Some(self.base_angles[k]),
            platform_angles: Some(self.platform_angles[k]),
            force: Some(self.force[k]),
            reactions: Some(self.reactions[k]),
            det_jacobian: Some(self.det_jacobian[k]),
            kinetic_energy: Some(self.kinetic_energy[k]),
            potential_energy: Some(self.potential_energy[k]),
            closure_residual: Some(self.closure_residual[k]),
            ..Default::default()
        }
    }
    /// A trajectory is a completed run (a failed one is a [`SimulationFailure`]).
    fn outcome(&self) -> Option<(String, bool)> {
        Some(("completed".into(), true))
    }
}

impl RunRecord for SimulationFailure {
    fn steps(&self) -> usize {
        self.trajectory.len()
    }
    fn step(&self, k: usize) -> Step {
        self.trajectory.step(k)
    }
    fn outcome(&self) -> Option<(String, bool)> {
        let what = match self.error {
            SimulationError::OutsideStroke { .. } => "left the workspace",
            _ => "stopped",
        };
        Some((format!("{what}: {}", self.error), false))
    }
}

/// The length of the shortest of a run's signals: the steps every signal has (the fields are
/// public, so a run edited by hand may have signals of different lengths).
fn complete_steps(lengths: &[usize]) -> usize {
    lengths.iter().copied().min().unwrap_or(0)
}

impl RunRecord for ClikRun {
    fn steps(&self) -> usize {
        complete_steps(&[
            self.t.len(),
            self.estimate.len(),
            self.reference.len(),
            self.joint_reference.len(),
            self.joint_error.len(),
            self.pose_error.len(),
            self.det_jacobian.len(),
        ])
    }
    fn step(&self, k: usize) -> Step {
        Step {
            t: self.t[k],
            pose: self.estimate[k],
            reference: Some(self.reference[k]),
            joint_reference: Some(self.joint_reference[k]),
            joint_error: Some(self.joint_error[k]),
            pose_error: Some(self.pose_error[k]),
            det_jacobian: Some(self.det_jacobian[k]),
            ..Default::default()
        }
    }
    fn outcome(&self) -> Option<(String, bool)> {
        Some(match self.outcome {
            ClikOutcome::Completed => ("completed".into(), true),
            ClikOutcome::Singular { t, measure } => (
                format!(
                    "singular J_A at t = {t:.3} s (measure {measure:.1e}): the inverse law stops"
                ),
                false,
            ),
            ClikOutcome::Diverged { t } => (format!("diverged at t = {t:.3} s"), false),
        })
    }
}

impl RunRecord for ScenarioResult {
    fn steps(&self) -> usize {
        // `force` and `limits` are optional (read with `get`).
        complete_steps(&[
            self.t.len(),
            self.pose.len(),
            self.reference.len(),
            self.pose_error.len(),
            self.joint_error.len(),
            self.leg_lengths.len(),
            self.det_jacobian.len(),
        ])
    }
    fn step(&self, k: usize) -> Step {
        Step {
            t: self.t[k],
            pose: self.pose[k],
            reference: Some(self.reference[k]),
            pose_error: Some(self.pose_error[k]),
            joint_error: Some(self.joint_error[k]),
            leg_lengths: Some(self.leg_lengths[k]),
            det_jacobian: Some(self.det_jacobian[k]),
            force: self.force.get(k).copied(),
            limits: self.limits.get(k).copied(),
            ..Default::default()
        }
    }
    fn outcome(&self) -> Option<(String, bool)> {
        Some((self.outcome.clone(), self.outcome == "completed"))
    }
}

/// Check that `run` was made with `robot`: every step's leg lengths (given, finite) and
/// reference leg lengths match the robot's inverse kinematics of the pose and the reference
/// pose to `1e-6 ×` its length scale. A log drawn with the wrong geometry would look right and
/// be wrong. Error: [`LogError::InvalidSettings`] (setting `robot`) naming the worst mismatch.
pub fn check_geometry<R: RunRecord + ?Sized>(robot: &Robot, run: &R) -> Result<(), LogError> {
    let tol = 1e-6 * robot.length_scale();
    let finite = |v: &Vec3| v.iter().all(|x| x.is_finite());
    let mut worst = (0.0f64, "");
    for k in 0..run.steps() {
        let s = run.step(k);
        let pairs = [
            (Some(s.pose), s.leg_lengths, "leg lengths"),
            (s.reference, s.joint_reference, "reference leg lengths"),
        ];
        for (pose, q, what) in pairs {
            let (Some(x), Some(q)) = (pose, q) else {
                continue;
            };
            if !(finite(&x) && finite(&q)) {
                continue;
            }
            let d = (robot.leg_lengths(&x) - q).abs().max();
            if d > worst.0 {
                worst = (d, what);
            }
        }
    }
    if worst.0 > tol {
        return Err(LogError::InvalidSettings {
            setting: "robot",
            reason: format!(
                "the run's {} differ from this robot's by up to {:.3e}: pass the robot it was run with",
                worst.1, worst.0
            ),
        });
    }
    Ok(())
}
