//! Reference motions `x_d(t)` with their velocity and acceleration: constants, sums of
//! sinusoids (the report's test references), quintic rest-to-rest motions, sampled arrays
//! (interpolated by natural cubic splines), closures, and poses differentiated by central
//! differences ([`from_poses`]); and the sampled force input held over each output step
//! ([`HeldForces`], a zero-order hold).

use crate::math::{Pose, Vec3};

/// A reference sample: pose, velocity and acceleration at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefSample {
    /// `x_d(t)`.
    pub pose: Pose,
    /// `ẋ_d(t)`.
    pub velocity: Vec3,
    /// `ẍ_d(t)`.
    pub acceleration: Vec3,
}

/// A reference motion of the platform.
pub trait Reference {
    /// The sample at time `t`.
    fn sample(&self, t: f64) -> RefSample;
}

impl<R: Reference + ?Sized> Reference for Box<R> {
    fn sample(&self, t: f64) -> RefSample {
        (**self).sample(t)
    }
}

impl<R: Reference + ?Sized> Reference for &R {
    fn sample(&self, t: f64) -> RefSample {
        (**self).sample(t)
    }
}

/// A constant pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constant(pub Pose);

impl Reference for Constant {
    fn sample(&self, _t: f64) -> RefSample {
        RefSample {
            pose: self.0,
            velocity: Vec3::zeros(),
            acceleration: Vec3::zeros(),
        }
    }
}

/// One sinusoidal term `A·sin(ω t + ψ)` of one coordinate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sine {
    /// Coordinate (0 = x, 1 = y, 2 = φ).
    pub coordinate: usize,
    /// Amplitude `A`.
    pub amplitude: f64,
    /// Angular frequency `ω` (rad/s).
    pub omega: f64,
    /// Phase `ψ` (rad).
    pub phase: f64,
}

/// `x_d(t) = offset + Σ_k A_k sin(ω_k t + ψ_k) e_{c_k}`: the report's references are of this form.
#[derive(Debug, Clone, PartialEq)]
pub struct Sinusoids {
    /// The constant part.
    pub offset: Pose,
    /// The terms.
    pub terms: Vec<Sine>,
}

impl Reference for Sinusoids {
    fn sample(&self, t: f64) -> RefSample {
        let mut s = RefSample {
            pose: self.offset,
            velocity: Vec3::zeros(),
            acceleration: Vec3::zeros(),
        };
        for term in &self.terms {
            let (sn, cs) = (term.omega * t + term.phase).sin_cos();
            let c = term.coordinate.min(2);
            s.pose[c] += term.amplitude * sn;
            s.velocity[c] += term.amplitude * term.omega * cs;
            s.acceleration[c] -= term.amplitude * term.omega * term.omega * sn;
        }
        s
    }
}

/// A quintic rest-to-rest motion from `start` (at `t0`) to `end` (at `t0 + duration`), with
/// zero velocity and acceleration at both ends; constant outside.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quintic {
    /// Start pose.
    pub start: Pose,
    /// End pose.
    pub end: Pose,
    /// Start time.
    pub t0: f64,
    /// Duration (> 0).
    pub duration: f64,
}

impl Reference for Quintic {
    fn sample(&self, t: f64) -> RefSample {
        let d = self.end - self.start;
        let tau = ((t - self.t0) / self.duration).clamp(0.0, 1.0);
        let inside = t > self.t0 && t < self.t0 + self.duration;
        let s = tau.powi(3) * (10.0 - 15.0 * tau + 6.0 * tau * tau);
        let sd = if inside {
            30.0 * tau * tau * (1.0 - tau).powi(2) / self.duration
        } else {
            0.0
        };
        let sdd = if inside {
            60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / self.duration.powi(2)
        } else {
            0.0
        };
        RefSample {
            pose: self.start + s * d,
            velocity: sd * d,
            acceleration: sdd * d,
        }
    }
}

/// A sampled reference, interpolated by a natural cubic spline per coordinate (continuous
/// velocity and acceleration); constant (the end samples) outside the sampled interval.
#[derive(Debug, Clone, PartialEq)]
pub struct Sampled {
    t: Vec<f64>,
    x: Vec<Pose>,
    /// Second derivatives at the knots.
    m: Vec<Vec3>,
}

/// Why sampled data cannot make a reference.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ReferenceError {
    /// Fewer than two samples, or lengths that differ.
    #[error(
        "a sampled reference needs at least 2 samples of equal count in t and pose, got {t} and {pose}"
    )]
    TooFewSamples {
        /// Times given.
        t: usize,
        /// Poses given.
        pose: usize,
    },
    /// Times not strictly increasing, or a non-finite value.
    #[error("sample {index}: {reason}")]
    BadSample {
        /// The sample.
        index: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// A quintic's duration that is not finite and positive.
    #[error("duration must be finite and > 0, got {0}")]
    Duration(f64),
    /// A quintic's start time that is not finite.
    #[error("t0 must be finite, got {0}")]
    StartTime(f64),
    /// A sinusoid's coordinate that is not 0 (x), 1 (y) or 2 (φ).
    #[error("terms[{index}]: coordinate must be 0, 1 or 2, got {coordinate}")]
    Coordinate {
        /// The term.
        index: usize,
        /// Its coordinate.
        coordinate: usize,
    },
    /// A sinusoid's amplitude, frequency or phase that is not finite.
    #[error("terms[{index}]: amplitude, omega and phase must be finite")]
    NonFiniteTerm {
        /// The term.
        index: usize,
    },
}

impl Sinusoids {
    /// `offset + Σ terms`, each term's coordinate 0, 1 or 2 and its numbers finite; the
    /// offset finite and within the accepted domain.
    pub fn new(offset: Pose, terms: Vec<Sine>) -> Result<Self, ReferenceError> {
        // Found by tests/fuzz.rs: a NaN offset was accepted (NaN samples; issue 29).
        if crate::domain::check_vec3("offset", &offset).is_err() {
            return Err(ReferenceError::BadSample {
                index: 0,
                reason: "the offset is not finite or outside the accepted domain (|value| <= 1e15)",
            });
        }
        for (index, s) in terms.iter().enumerate() {
            if s.coordinate > 2 {
                return Err(ReferenceError::Coordinate {
                    index,
                    coordinate: s.coordinate,
                });
            }
            if !(s.amplitude.is_finite() && s.omega.is_finite() && s.phase.is_finite()) {
                return Err(ReferenceError::NonFiniteTerm { index });
            }
        }
        Ok(Self { offset, terms })
    }
}

impl Quintic {
    /// From `start` at `t0` to `end` at `t0 + duration`; `duration` finite and > 0, `t0`
    /// finite.
    pub fn new(start: Pose, end: Pose, duration: f64, t0: f64) -> Result<Self, ReferenceError> {
        if !(duration.is_finite() && duration > 0.0) {
            return Err(ReferenceError::Duration(duration));
        }
        if !t0.is_finite() {
            return Err(ReferenceError::StartTime(t0));
        }
        // Found by tests/fuzz.rs: a NaN start or end was accepted (NaN samples; issue 29).
        for (index, p) in [start, end].iter().enumerate() {
            if crate::domain::check_vec3("pose", p).is_err() {
                return Err(ReferenceError::BadSample {
                    index,
                    reason: "the pose (0: start, 1: end) is not finite or outside the accepted domain (|value| <= 1e15)",
                });
            }
        }
        Ok(Self {
            start,
            end,
            t0,
            duration,
        })
    }
}

impl Sampled {
    /// A spline through `(t_k, x_k)`; `t` strictly increasing, all values finite.
    pub fn new(t: Vec<f64>, x: Vec<Pose>) -> Result<Self, ReferenceError> {
        let n = t.len();
        if n < 2 || x.len() != n {
            return Err(ReferenceError::TooFewSamples {
                t: n,
                pose: x.len(),
            });
        }
        for k in 0..n {
            if !t[k].is_finite() || !x[k].iter().all(|v| v.is_finite()) {
                return Err(ReferenceError::BadSample {
                    index: k,
                    reason: "not finite",
                });
            }
            if crate::domain::check_value("t", k, t[k]).is_err()
                || crate::domain::check_vec3("poses", &x[k]).is_err()
            {
                return Err(ReferenceError::BadSample {
                    index: k,
                    reason: "outside the accepted domain (|value| <= 1e15)",
                });
            }
            if k > 0 && t[k] <= t[k - 1] {
                return Err(ReferenceError::BadSample {
                    index: k,
                    reason: "times must increase strictly",
                });
            }
        }
        // Natural spline: tridiagonal system for the interior second derivatives (Thomas).
        let mut m = vec![Vec3::zeros(); n];
        if n > 2 {
            let mut c = vec![0.0; n];
            let mut d = vec![Vec3::zeros(); n];
            for k in 1..n - 1 {
                let (h0, h1) = (t[k] - t[k - 1], t[k + 1] - t[k]);
                let a = h0;
                let b = 2.0 * (h0 + h1);
                let cc = h1;
                let rhs = 6.0 * ((x[k + 1] - x[k]) / h1 - (x[k] - x[k - 1]) / h0);
                let denom = b - a * c[k - 1];
                c[k] = cc / denom;
                d[k] = (rhs - a * d[k - 1]) / denom;
            }
            for k in (1..n - 1).rev() {
                m[k] = d[k] - c[k] * m[k + 1];
            }
        }
        // Samples a subnormal time apart make the slopes overflow: an error, not a NaN later.
        for k in 0..n - 1 {
            let slope = (x[k + 1] - x[k]) / (t[k + 1] - t[k]);
            if !(slope.iter().chain(m[k].iter()).all(|v| v.is_finite())) {
                return Err(ReferenceError::BadSample {
                    index: k + 1,
                    reason: "too close in time to the previous sample: the spline overflows",
                });
            }
        }
        Ok(Self { t, x, m })
    }
}

impl Reference for Sampled {
    /// The spline at `t`; before the first sample and after the last, that sample at rest
    /// (zero velocity and acceleration). A NaN `t` is treated as before the first sample: the
    /// first pose at rest, finite (no index is derived from it; the controllers and the
    /// bindings refuse a NaN time before they sample).
    fn sample(&self, t: f64) -> RefSample {
        let n = self.t.len();
        if t.is_nan() || t <= self.t[0] || t >= self.t[n - 1] {
            let k = if t.is_nan() || t <= self.t[0] {
                0
            } else {
                n - 1
            };
            return RefSample {
                pose: self.x[k],
                velocity: Vec3::zeros(),
                acceleration: Vec3::zeros(),
            };
        }
        let k = self.t.partition_point(|&tk| tk <= t) - 1;
        let h = self.t[k + 1] - self.t[k];
        let (a, b) = ((self.t[k + 1] - t) / h, (t - self.t[k]) / h);
        let (m0, m1, x0, x1) = (self.m[k], self.m[k + 1], self.x[k], self.x[k + 1]);
        let pose = a * x0 + b * x1 + ((a.powi(3) - a) * m0 + (b.powi(3) - b) * m1) * (h * h / 6.0);
        let velocity =
            (x1 - x0) / h + ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) * (h / 6.0);
        let acceleration = a * m0 + b * m1;
        RefSample {
            pose,
            velocity,
            acceleration,
        }
    }
}

/// A closure `t ↦ RefSample`.
pub struct FnReference<F: Fn(f64) -> RefSample>(pub F);

impl<F: Fn(f64) -> RefSample> Reference for FnReference<F> {
    fn sample(&self, t: f64) -> RefSample {
        (self.0)(t)
    }
}

/// The step of the central differences that [`from_poses`] takes, in seconds: `1e-4`.
///
/// ```
/// assert_eq!(rpr3_core::reference::CENTRAL_DIFFERENCE_STEP, 1e-4);
/// ```
pub const CENTRAL_DIFFERENCE_STEP: f64 = 1e-4;

/// A reference sample from poses alone: `pose = x_d(t)` is given, `pose_at` gives `x_d` at
/// `t ± h` (`h` = [`CENTRAL_DIFFERENCE_STEP`], called at `t + h` first, then at `t − h`), and
/// the derivatives are the central differences
/// `ẋ_d ≈ (x_d(t+h) − x_d(t−h)) / 2h`, `ẍ_d ≈ (x_d(t+h) − 2 x_d(t) + x_d(t−h)) / h²`
/// (errors `O(h²)`). The first error of `pose_at` is returned as is.
pub fn from_poses<E>(
    t: f64,
    pose: Pose,
    mut pose_at: impl FnMut(f64) -> Result<Pose, E>,
) -> Result<RefSample, E> {
    let h = CENTRAL_DIFFERENCE_STEP;
    let after = pose_at(t + h)?;
    let before = pose_at(t - h)?;
    Ok(RefSample {
        pose,
        velocity: (after - before) / (2.0 * h),
        acceleration: (after - 2.0 * pose + before) / (h * h),
    })
}

/// The number of output steps of a run of `duration` at `dt`: `⌈duration/dt⌉`, a ratio within
/// `1e-9` of an integer counted as that integer (so that `1.0 / 1e-3` is 1000 steps, not
/// 1001). Errors: `dt` not finite and > 0, `duration` not finite and ≥ 0.
///
/// ```
/// use rpr3_core::reference::output_steps;
/// assert_eq!(output_steps(1.0, 1e-3), Ok(1000));
/// assert_eq!((output_steps(0.0105, 1e-3), output_steps(0.0, 1e-3)), (Ok(11), Ok(0)));
/// assert!(output_steps(1.0, 0.0).is_err() && output_steps(-1.0, 1e-3).is_err());
/// ```
pub fn output_steps(duration: f64, dt: f64) -> Result<usize, HeldForcesError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(HeldForcesError::Step(dt));
    }
    if !(duration.is_finite() && duration >= 0.0) {
        return Err(HeldForcesError::Duration(duration));
    }
    Ok(crate::domain::step_count(duration, dt).unwrap_or_else(|n| n as usize))
}

/// Forces sampled once per output step and held over it (a zero-order hold): sample `k` acts
/// on `[k·dt, (k+1)·dt)`; past the last sample, the last one holds. [`HeldForces::constant`]
/// is one force for the whole run.
///
/// A run driven by held forces sets [`ForceSampling::ZeroOrderHold`] (the force read once a
/// step, at its start), so that each sample acts on its whole step; for a constant this is the
/// run sampled at every stage, bit for bit, read once a step instead of at each RK4 stage.
///
/// [`ForceSampling::ZeroOrderHold`]: crate::simulate::ForceSampling::ZeroOrderHold
#[derive(Debug, Clone, PartialEq)]
pub struct HeldForces {
    samples: Vec<Vec3>,
    dt: f64,
}

/// Why sampled forces cannot drive a run (or a run's times are invalid).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum HeldForcesError {
    /// The step is not finite and positive.
    #[error("dt must be finite and > 0, got {0}")]
    Step(f64),
    /// The duration is not finite and non-negative.
    #[error("duration must be finite and >= 0, got {0}")]
    Duration(f64),
    /// A sample is not finite or outside the accepted domain (|value| <= 1e15).
    #[error("force sample {index} must be finite with |value| <= 1e15, got {value:?}")]
    BadSample {
        /// The sample's index (0-based).
        index: usize,
        /// The sample.
        value: [f64; 3],
    },
    /// Fewer samples than the run's steps (at least one).
    #[error("force has {samples} samples for {steps} steps of dt")]
    TooFew {
        /// Samples given.
        samples: usize,
        /// Steps of the run.
        steps: usize,
    },
}

impl HeldForces {
    /// One sample per step of a run of `duration` at `dt`: at least
    /// `max(1, `[`output_steps`]`(duration, dt))` of them.
    pub fn new(samples: Vec<Vec3>, dt: f64, duration: f64) -> Result<Self, HeldForcesError> {
        let steps = output_steps(duration, dt)?;
        // Found by tests/fuzz.rs: a NaN sample was kept and returned by `at` (issue 29).
        if let Some((index, f)) = samples
            .iter()
            .enumerate()
            .find(|(_, f)| crate::domain::check_vec3("force", f).is_err())
        {
            return Err(HeldForcesError::BadSample {
                index,
                value: [f[0], f[1], f[2]],
            });
        }
        if samples.len() < steps.max(1) {
            return Err(HeldForcesError::TooFew {
                samples: samples.len(),
                steps,
            });
        }
        Ok(Self { samples, dt })
    }

    /// One force for the whole run.
    pub fn constant(force: Vec3) -> Self {
        Self {
            samples: vec![force],
            dt: 1.0,
        }
    }

    /// The force acting at time `t`: sample `⌊t/dt⌋` (a time within `1e-9·dt` below a step
    /// counts as that step), clamped to the samples given; sample 0 before `t = 0`.
    pub fn at(&self, t: f64) -> Vec3 {
        let k = ((t / self.dt) + 1e-9).floor().max(0.0) as usize;
        self.samples[k.min(self.samples.len() - 1)]
    }
}

impl crate::simulate::ForceLaw for HeldForces {
    fn force(
        &mut self,
        t: f64,
        _pose: &Pose,
        _velocity: &Vec3,
    ) -> Result<Vec3, crate::simulate::ForceError> {
        Ok(self.at(t))
    }
}

/// The report's references on a design with home pose `x0` (docs/model.md §6, §8).
pub mod report {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_6, PI};

    /// The report's reference motions by name: the one table that [`crate::scenario`], the
    /// bindings' `Reference.report` and the command line read.
    ///
    /// ```
    /// use rpr3_core::reference::{Reference, report::ReportReference};
    /// let names: Vec<&str> = ReportReference::ALL.iter().map(|r| r.name()).collect();
    /// assert_eq!(names, ["test1", "clik-test2", "clik-test3", "control-test2"]);
    /// let home = rpr3_core::Robot::reference().home_pose();
    /// let m = ReportReference::from_name("test1").unwrap().motion(&home, None);
    /// assert_eq!(m.sample(3.0).pose[0], 70.0);
    /// ```
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum ReportReference {
        /// [`test1`].
        Test1,
        /// [`clik_test2`].
        ClikTest2,
        /// [`clik_test3`].
        ClikTest3,
        /// [`control_test2`].
        ControlTest2,
    }

    /// A report reference built: a constant or a sum of sinusoids.
    #[derive(Debug, Clone, PartialEq)]
    pub enum ReportMotion {
        /// Test 1's constant pose.
        Constant(Constant),
        /// The sinusoidal references.
        Sinusoids(Sinusoids),
    }

    impl Reference for ReportMotion {
        fn sample(&self, t: f64) -> RefSample {
            match self {
                Self::Constant(c) => c.sample(t),
                Self::Sinusoids(s) => s.sample(t),
            }
        }
    }

    impl ReportReference {
        /// Every report reference, in the report's order.
        pub const ALL: [Self; 4] = [
            Self::Test1,
            Self::ClikTest2,
            Self::ClikTest3,
            Self::ControlTest2,
        ];

        /// The name (`"test1"`, `"clik-test2"`, `"clik-test3"`, `"control-test2"`).
        pub fn name(self) -> &'static str {
            match self {
                Self::Test1 => "test1",
                Self::ClikTest2 => "clik-test2",
                Self::ClikTest3 => "clik-test3",
                Self::ControlTest2 => "control-test2",
            }
        }

        /// The motion in words (docs/model.md §6, §8).
        pub fn description(self) -> &'static str {
            match self {
                Self::Test1 => "the constant (70, 40, -pi/6)",
                Self::ClikTest2 => {
                    "x0 + (10 sin t, 10 (1 - cos t), 0), phi_d = 0.5 sin(pi t / 24), around the home pose x0"
                }
                Self::ClikTest3 => {
                    "position fixed at (x, y) (default home), phi_d = -1.2 sin(pi t / 12)"
                }
                Self::ControlTest2 => {
                    "x0 + (15 sin(2 pi t / T), 7.5 sin(4 pi t / T), 0), phi_d = 0.3 sin(2 pi t / T), T = 10 s"
                }
            }
        }

        /// The reference named `name`, or `None`.
        pub fn from_name(name: &str) -> Option<Self> {
            Self::ALL.into_iter().find(|r| r.name() == name)
        }

        /// The motion around the home pose `home` (`at`: clik-test3's `(x, y)`, default the
        /// home position; the other references ignore it).
        pub fn motion(self, home: &Pose, at: Option<(f64, f64)>) -> ReportMotion {
            match self {
                Self::Test1 => ReportMotion::Constant(test1()),
                Self::ClikTest2 => ReportMotion::Sinusoids(clik_test2(home)),
                Self::ClikTest3 => {
                    let (x, y) = at.unwrap_or((home[0], home[1]));
                    ReportMotion::Sinusoids(clik_test3(x, y))
                }
                Self::ControlTest2 => ReportMotion::Sinusoids(control_test2(home)),
            }
        }
    }

    /// CLIK and control test 1: the constant `(70, 40, −π/6)`.
    pub fn test1() -> Constant {
        Constant(Pose::new(70.0, 40.0, -FRAC_PI_6))
    }

    /// CLIK test 2 around the home pose (docs/model.md §10 erratum 3):
    /// `x0 + (10 sin t, 10(1 − cos t), 0)`, `φ_d = 0.5 sin(πt/24)`.
    pub fn clik_test2(x0: &Pose) -> Sinusoids {
        Sinusoids {
            offset: Pose::new(x0[0], x0[1] + 10.0, 0.0),
            terms: vec![
                Sine {
                    coordinate: 0,
                    amplitude: 10.0,
                    omega: 1.0,
                    phase: 0.0,
                },
                Sine {
                    coordinate: 1,
                    amplitude: 10.0,
                    omega: 1.0,
                    phase: -FRAC_PI_2,
                },
                Sine {
                    coordinate: 2,
                    amplitude: 0.5,
                    omega: PI / 24.0,
                    phase: 0.0,
                },
            ],
        }
    }

    /// CLIK test 3: position fixed at `(x, y)`, `φ_d = −1.2 sin(πt/12)` (crosses `−π/3` near
    /// `t ≈ 4.05 s` and `7.95 s`).
    pub fn clik_test3(x: f64, y: f64) -> Sinusoids {
        Sinusoids {
            offset: Pose::new(x, y, 0.0),
            terms: vec![Sine {
                coordinate: 2,
                amplitude: -1.2,
                omega: PI / 12.0,
                phase: 0.0,
            }],
        }
    }

    /// Control test 2 (docs/model.md §8): `x0 + (15 sin(2πt/T), 7.5 sin(4πt/T), 0)`,
    /// `φ_d = 0.3 sin(2πt/T)`, `T = 10 s`.
    pub fn control_test2(x0: &Pose) -> Sinusoids {
        let w = 2.0 * PI / 10.0;
        Sinusoids {
            offset: Pose::new(x0[0], x0[1], 0.0),
            terms: vec![
                Sine {
                    coordinate: 0,
                    amplitude: 15.0,
                    omega: w,
                    phase: 0.0,
                },
                Sine {
                    coordinate: 1,
                    amplitude: 7.5,
                    omega: 2.0 * w,
                    phase: 0.0,
                },
                Sine {
                    coordinate: 2,
                    amplitude: 0.3,
                    omega: w,
                    phase: 0.0,
                },
            ],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampled_rejects_what_would_overflow() {
        // Regression (found by tests/fuzz.rs): times 5e203 apart made h² overflow to NaN.
        let p = vec![Pose::zeros(), Pose::new(1.0, 0.0, 0.0)];
        assert!(matches!(
            Sampled::new(vec![0.0, 5.3e203], p.clone()),
            Err(ReferenceError::BadSample { index: 1, .. })
        ));
        assert!(matches!(
            Sampled::new(vec![0.0, 5e-324], p),
            Err(ReferenceError::BadSample { index: 1, .. })
        ));
    }

    #[test]
    fn held_forces_refuse_a_non_finite_sample() {
        // Regression (found by tests/fuzz.rs): a NaN sample was accepted and returned by `at`.
        for bad in [f64::NAN, f64::INFINITY, 1e16] {
            let samples = vec![Vec3::zeros(), Vec3::new(0.0, bad, 0.0)];
            assert!(matches!(
                HeldForces::new(samples, 0.1, 0.2),
                Err(HeldForcesError::BadSample { index: 1, .. })
            ));
        }
        assert!(HeldForces::new(vec![Vec3::new(1e15, 0.0, 0.0); 2], 0.1, 0.2).is_ok());
    }

    #[test]
    fn sinusoids_and_quintics_refuse_non_finite_poses() {
        // Regression (found by tests/fuzz.rs): a NaN offset, start or end was accepted.
        let nan = Pose::new(0.0, 0.0, f64::NAN);
        assert!(Sinusoids::new(nan, vec![]).is_err());
        assert!(Sinusoids::new(Pose::new(1e16, 0.0, 0.0), vec![]).is_err());
        assert!(Sinusoids::new(Pose::zeros(), vec![]).is_ok());
        let (a, b) = (Pose::zeros(), Pose::new(1.0, 0.0, 0.0));
        assert!(Quintic::new(a, nan, 1.0, 0.0).is_err());
        assert!(Quintic::new(nan, b, 1.0, 0.0).is_err());
        assert!(Quintic::new(a, b, 1.0, 0.0).is_ok());
    }

    #[test]
    fn sampled_at_nan_time_is_the_first_sample_at_rest_not_a_panic() {
        // Regression: `partition_point(..) - 1` underflowed for a NaN time; then it returned
        // NaN (issue 29): now the documented finite value, the first sample at rest.
        let r = Sampled::new(
            vec![0.0, 1.0, 2.0],
            vec![
                Pose::zeros(),
                Pose::new(1.0, 2.0, 0.1),
                Pose::new(2.0, 1.0, 0.0),
            ],
        )
        .unwrap();
        let s = r.sample(f64::NAN);
        assert_eq!(s, r.sample(-1.0));
        assert_eq!(s.pose, Pose::zeros());
        assert_eq!((s.velocity, s.acceleration), (Vec3::zeros(), Vec3::zeros()));
        for t in [
            f64::NEG_INFINITY,
            -1e308,
            1e308,
            f64::INFINITY,
            f64::MIN_POSITIVE,
        ] {
            let s = r.sample(t);
            assert!(s.pose.iter().all(|v| v.is_finite()), "{t}");
        }
    }

    fn check_derivatives(r: &dyn Reference, ts: &[f64]) {
        let h = 1e-5;
        for &t in ts {
            let s = r.sample(t);
            let (a, b) = (r.sample(t - h), r.sample(t + h));
            assert!(
                ((b.pose - a.pose) / (2.0 * h) - s.velocity).norm() < 1e-6,
                "velocity at {t}"
            );
            assert!(
                ((b.velocity - a.velocity) / (2.0 * h) - s.acceleration).norm() < 1e-5,
                "acceleration at {t}"
            );
        }
    }

    #[test]
    fn report_references() {
        let x0 = Pose::new(50.0, 28.0, 0.0);
        let r = report::clik_test2(&x0);
        let t = 1.3;
        let s = r.sample(t);
        let expect = x0
            + Pose::new(
                10.0 * t.sin(),
                10.0 * (1.0 - t.cos()),
                0.5 * (std::f64::consts::PI * t / 24.0).sin(),
            );
        assert!((s.pose - expect).norm() < 1e-12);
        assert!((r.sample(0.0).pose - x0).norm() < 1e-12);
        check_derivatives(&r, &[0.0, 0.7, 3.0]);
        let c = report::control_test2(&x0);
        assert!((c.sample(2.5).pose - (x0 + Pose::new(15.0, 0.0, 0.3))).norm() < 1e-12);
        check_derivatives(&c, &[0.1, 4.0]);
        let t3 = report::clik_test3(50.0, 28.0);
        let crossing = 12.0 / std::f64::consts::PI * (std::f64::consts::FRAC_PI_3 / 1.2).asin();
        assert!(
            (t3.sample(crossing).pose[2] + std::f64::consts::FRAC_PI_3).abs() < 1e-12
                && (crossing - 4.05).abs() < 0.01
        );
    }

    #[test]
    fn central_differences_match_the_analytic_derivatives() {
        // Independent route: the sinusoids' closed-form velocity and acceleration.
        let r = report::control_test2(&Pose::new(50.0, 28.0, 0.0));
        for t in [0.0, 0.37, 2.5, 7.9] {
            let exact = r.sample(t);
            let mut calls = Vec::new();
            let s = from_poses(t, exact.pose, |tt| {
                calls.push(tt);
                Ok::<_, ()>(r.sample(tt).pose)
            })
            .unwrap();
            assert_eq!(calls, vec![t + 1e-4, t - 1e-4]);
            assert_eq!(s.pose, exact.pose);
            // Truncation h²/6·|x⃛| ≤ 1e-8·15·(2π/10·2)³ ≈ 5e-8 for the velocity; round-off
            // ε·|x|/h² ≈ 1e-4 for the acceleration.
            assert!((s.velocity - exact.velocity).norm() < 1e-6, "{t}");
            assert!((s.acceleration - exact.acceleration).norm() < 1e-3, "{t}");
        }
        // The callable's error comes back unchanged, and stops the differencing.
        let mut n = 0;
        let e = from_poses(0.0, Pose::zeros(), |_| {
            n += 1;
            Err::<Pose, _>("boom")
        });
        assert_eq!((e, n), (Err("boom"), 1));
    }

    #[test]
    fn held_forces_hold_each_sample_over_its_step() {
        // Independent route: the sample index counted by hand from the step boundaries.
        let dt = 0.01;
        let f: Vec<Vec3> = (0..10).map(|k| Vec3::new(k as f64, 0.0, -1.0)).collect();
        let mut h = HeldForces::new(f.clone(), dt, 0.1).unwrap();
        for (t, k) in [
            (-1.0, 0),
            (0.0, 0),
            (0.0099, 0),
            (0.01, 1),
            (3.0 * 0.01, 3), // 0.030000000000000002 and 0.03 alike
            (0.0999, 9),
            (5.0, 9),
        ] {
            assert_eq!(h.at(t), f[k], "t = {t}");
            use crate::simulate::ForceLaw;
            assert_eq!(h.force(t, &Pose::zeros(), &Vec3::zeros()), Ok(f[k]));
        }
        // Each output time k·dt, computed as the run computes it, reads sample k.
        for k in 0..10 {
            assert_eq!(h.at(k as f64 * dt), f[k]);
        }
        let c = HeldForces::constant(Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(
            (c.at(-1.0), c.at(50.0)),
            (Vec3::new(1.0, 2.0, 3.0), c.at(0.0))
        );
        // One sample is enough for a run of one step, not of two.
        let one = vec![Vec3::new(1.0, 0.0, 0.0)];
        assert!(HeldForces::new(one.clone(), dt, dt).is_ok());
        assert!(HeldForces::new(one.clone(), dt, 0.0).is_ok());
        assert_eq!(
            HeldForces::new(one, dt, 2.0 * dt),
            Err(HeldForcesError::TooFew {
                samples: 1,
                steps: 2
            })
        );
        assert_eq!(
            HeldForces::new(f.clone(), dt, 0.2),
            Err(HeldForcesError::TooFew {
                samples: 10,
                steps: 20
            })
        );
        assert_eq!(
            HeldForces::new(f.clone(), 0.0, 1.0),
            Err(HeldForcesError::Step(0.0))
        );
        assert_eq!(
            HeldForces::new(f.clone(), dt, f64::NAN).map_err(|e| e.to_string()),
            Err("duration must be finite and >= 0, got NaN".into())
        );
        assert!(HeldForces::new(vec![], dt, 0.0).is_err());
        // Steps counted by hand: 1000 of 1 ms in 1 s (1.0/1e-3 rounds to 1000.0000000000001),
        // 1001 in 1.0005 s.
        assert_eq!(output_steps(1.0, 1e-3), Ok(1000));
        assert_eq!(output_steps(1.0005, 1e-3), Ok(1001));
        assert_eq!(output_steps(0.3, 0.1), Ok(3));
    }

    /// A constant force held once a step is the run sampled at every stage, bit for bit, with
    /// both integrators and both forms.
    #[test]
    fn a_held_constant_is_the_continuous_constant() {
        use crate::simulate::{ForceSampling, Form, Method, SimulationSettings, simulate};
        let r = crate::Robot::reference();
        let (x0, v0) = (r.home_pose(), Vec3::new(0.5, -0.2, 0.03));
        let f = Vec3::new(3.0, -1.0, 2.0);
        for form in [Form::Minimal, Form::Kkt] {
            for method in [
                Method::Rk4,
                Method::DormandPrince(crate::integrate::AdaptiveSettings::default()),
            ] {
                let run = |force_sampling| {
                    let s = SimulationSettings {
                        duration: 0.2,
                        form,
                        method,
                        force_sampling,
                        ..Default::default()
                    };
                    simulate(&r, &x0, &v0, HeldForces::constant(f), &s).unwrap()
                };
                let (held, sampled) = (
                    run(ForceSampling::ZeroOrderHold),
                    run(ForceSampling::Continuous),
                );
                let bits = |t: &crate::simulate::Trajectory| {
                    t.values().map(f64::to_bits).collect::<Vec<_>>()
                };
                assert!(
                    held.len() > 100 && bits(&held) == bits(&sampled),
                    "{form:?}"
                );
            }
        }
    }

    #[test]
    fn quintic_is_rest_to_rest() {
        let q = Quintic {
            start: Pose::new(0.0, 0.0, 0.0),
            end: Pose::new(10.0, -5.0, 1.0),
            t0: 1.0,
            duration: 2.0,
        };
        for t in [0.5, 1.0] {
            let s = q.sample(t);
            assert!(
                s.pose.norm() < 1e-15 && s.velocity.norm() < 1e-15 && s.acceleration.norm() < 1e-12
            );
        }
        let e = q.sample(3.0);
        assert!((e.pose - q.end).norm() < 1e-12 && e.velocity.norm() < 1e-12);
        assert!((q.sample(2.0).pose - 0.5 * q.end).norm() < 1e-12);
        check_derivatives(&q, &[1.3, 2.0, 2.7]);
    }

    #[test]
    fn constructors_check_their_arguments() {
        let sine = |coordinate, amplitude| Sine {
            coordinate,
            amplitude,
            omega: 1.0,
            phase: 0.0,
        };
        assert!(Sinusoids::new(Pose::zeros(), vec![sine(2, 1.0)]).is_ok());
        assert_eq!(
            Sinusoids::new(Pose::zeros(), vec![sine(0, 1.0), sine(3, 1.0)]),
            Err(ReferenceError::Coordinate {
                index: 1,
                coordinate: 3
            })
        );
        assert_eq!(
            Sinusoids::new(Pose::zeros(), vec![sine(1, f64::INFINITY)]),
            Err(ReferenceError::NonFiniteTerm { index: 0 })
        );
        let (a, b) = (Pose::zeros(), Pose::new(1.0, 0.0, 0.0));
        assert_eq!(
            Quintic::new(a, b, 2.0, 1.0),
            Ok(Quintic {
                start: a,
                end: b,
                t0: 1.0,
                duration: 2.0
            })
        );
        for d in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                Quintic::new(a, b, d, 0.0),
                Err(ReferenceError::Duration(_))
            ));
        }
        assert!(matches!(
            Quintic::new(a, b, 1.0, f64::NAN),
            Err(ReferenceError::StartTime(_))
        ));
    }

    #[test]
    fn spline_interpolates_and_is_smooth() {
        let t: Vec<f64> = (0..=40).map(|k| k as f64 * 0.1).collect();
        let x: Vec<Pose> = t
            .iter()
            .map(|&t| Pose::new(t.sin(), (2.0 * t).cos(), 0.1 * t))
            .collect();
        let s = Sampled::new(t.clone(), x.clone()).unwrap();
        for k in 0..t.len() {
            assert!((s.sample(t[k]).pose - x[k]).norm() < 1e-12);
        }
        let mid = s.sample(1.05);
        assert!((mid.pose - Pose::new(1.05f64.sin(), 2.1f64.cos(), 0.105)).norm() < 1e-3);
        assert!((mid.velocity - Vec3::new(1.05f64.cos(), -2.0 * 2.1f64.sin(), 0.1)).norm() < 1e-2);
        check_derivatives(&s, &[0.55, 1.23, 2.5]);
        assert!(matches!(
            Sampled::new(vec![0.0], vec![Pose::zeros()]),
            Err(ReferenceError::TooFewSamples { .. })
        ));
        assert!(matches!(
            Sampled::new(vec![0.0, 0.0], vec![Pose::zeros(); 2]),
            Err(ReferenceError::BadSample { index: 1, .. })
        ));
    }
}
