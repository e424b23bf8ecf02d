//! How a run ended, in the terms a user decides by (docs/errors.md, "Outcomes and exit
//! codes"): it reached its target, it ran to its end without reaching it, it stopped early, or
//! it ended in another assembly mode than its reference.
//!
//! A run's `outcome` says what happened mechanically ("completed", or why it stopped); its
//! [`Verdict`] says whether that is a success. CLIK runs ([`crate::ClikRun`]) and scenario
//! results ([`crate::scenario::ScenarioResult`], which run files return too) carry one; the
//! command's exit status is [`Verdict::exit_code`].

use crate::math::{Pose, wrap_angle};
use crate::robot::Robot;

/// The default tolerance on a run's final pose error, as a fraction of
/// [`Robot::length_scale`] (0.014 length units on the reference design).
pub const DEFAULT_TOLERANCE_FRACTION: f64 = 1e-4;

/// How a run ended.
///
/// ```
/// use rpr3_core::{Robot, Verdict};
/// let r = Robot::reference();
/// let x = r.home_pose();
/// let far = x + rpr3_core::Pose::new(30.0, 0.0, 0.0);
/// assert_eq!(Verdict::judge(&r, false, &x, &x, None), Verdict::Reached);
/// assert_eq!(Verdict::judge(&r, false, &x, &far, None), Verdict::NotReached);
/// assert_eq!(Verdict::judge(&r, true, &x, &x, None), Verdict::Stopped);
/// assert_eq!(Verdict::Reached.exit_code(), 0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Verdict {
    /// It ran to its end and its final pose is within the tolerance of the reference's.
    Reached,
    /// It ran to its end, in the reference's assembly mode, but its final pose error is above
    /// the tolerance.
    NotReached,
    /// It stopped before its end: a leg left its stroke, a singularity, a numerical failure
    /// (the run's outcome says which).
    Stopped,
    /// It ran to its end in another assembly mode than the reference's: the sign of
    /// `det J_A` differs, or the leg lengths agree within the tolerance while the pose does not.
    ModeChanged,
}

impl Verdict {
    /// Its name: `"reached"`, `"not-reached"`, `"stopped"` or `"mode-changed"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Reached => "reached",
            Verdict::NotReached => "not-reached",
            Verdict::Stopped => "stopped",
            Verdict::ModeChanged => "mode-changed",
        }
    }

    /// Whether the run did what it was asked (only [`Verdict::Reached`]).
    pub fn is_success(self) -> bool {
        self == Verdict::Reached
    }

    /// The command's exit status for a run that ended so: 0 reached, 3 not reached, 4 another
    /// assembly mode, 5 stopped (1 and 2 are the command's errors and usage errors).
    pub fn exit_code(self) -> i32 {
        match self {
            Verdict::Reached => 0,
            Verdict::NotReached => 3,
            Verdict::ModeChanged => 4,
            Verdict::Stopped => 5,
        }
    }

    /// The tolerance used when none is given: [`DEFAULT_TOLERANCE_FRACTION`] of the robot's
    /// [`Robot::length_scale`].
    pub fn default_tolerance(robot: &Robot) -> f64 {
        DEFAULT_TOLERANCE_FRACTION * robot.length_scale()
    }

    /// The verdict on a tracking run that `stopped` early or ended at `pose` while its
    /// reference ended at `reference`. The pose error is `‖(x̃, ỹ, ℓ·φ̃)‖` (`φ̃` wrapped,
    /// `ℓ` the platform radius, as the runs' summaries measure it), against `tolerance`
    /// (length units; default [`Verdict::default_tolerance`]).
    pub fn judge(
        robot: &Robot,
        stopped: bool,
        pose: &Pose,
        reference: &Pose,
        tolerance: Option<f64>,
    ) -> Verdict {
        if stopped {
            return Verdict::Stopped;
        }
        let tol = tolerance.unwrap_or_else(|| Verdict::default_tolerance(robot));
        let mut e = reference - pose;
        e[2] = wrap_angle(e[2]);
        if robot.pose_error_norm(&e) <= tol {
            return Verdict::Reached;
        }
        let same_legs = (robot.leg_lengths(reference) - robot.leg_lengths(pose)).norm() <= tol;
        let branch = |x: &Pose| robot.singularity_det(x).map(f64::signum).ok();
        let (a, b) = (branch(pose), branch(reference));
        let other_side = matches!((a, b), (Some(a), Some(b)) if a * b < 0.0);
        if same_legs || other_side {
            Verdict::ModeChanged
        } else {
            Verdict::NotReached
        }
    }
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn judged_against_an_independent_reading_of_each_case() {
        let r = Robot::reference();
        let x = Pose::new(58.0, 33.0, 0.35);
        let tol = Verdict::default_tolerance(&r);
        assert!((tol - 1e-4 * r.length_scale()).abs() < 1e-18);
        // Within the tolerance, and a whole turn of φ is the same pose.
        let near = x + Pose::new(0.5 * tol, 0.0, 0.0);
        assert_eq!(Verdict::judge(&r, false, &near, &x, None), Verdict::Reached);
        let turned = x + Pose::new(0.0, 0.0, std::f64::consts::TAU);
        assert_eq!(
            Verdict::judge(&r, false, &turned, &x, None),
            Verdict::Reached
        );
        // Just above it, same side of det J_A = 0.
        let off = x + Pose::new(2.0 * tol, 0.0, 0.0);
        assert_eq!(
            Verdict::judge(&r, false, &off, &x, None),
            Verdict::NotReached
        );
        assert_eq!(
            Verdict::judge(&r, false, &off, &x, Some(3.0 * tol)),
            Verdict::Reached
        );
        // The other assembly mode of the same leg lengths (the reference design has two, of
        // opposite det J_A): found by the sextic, checked here by its leg lengths and sign.
        let q = r.leg_lengths(&x);
        let modes = r.assembly_modes(&q).unwrap();
        let other = modes
            .iter()
            .map(|m| m.pose)
            .find(|p| (p[2] - x[2]).abs() > 1e-3)
            .unwrap();
        assert!((r.leg_lengths(&other) - q).norm() < 1e-9);
        let dx = r.singularity_det(&x).unwrap();
        let dother = r.singularity_det(&other).unwrap();
        assert!(dx * dother < 0.0);
        assert_eq!(
            Verdict::judge(&r, false, &other, &x, None),
            Verdict::ModeChanged
        );
        // Stopped wins over everything.
        assert_eq!(Verdict::judge(&r, true, &x, &x, None), Verdict::Stopped);
        let codes: Vec<i32> = [
            Verdict::Reached,
            Verdict::NotReached,
            Verdict::ModeChanged,
            Verdict::Stopped,
        ]
        .iter()
        .map(|v| v.exit_code())
        .collect();
        assert_eq!(codes, [0, 3, 4, 5]);
    }
}
