//! The report's test scenarios (docs/model.md §6, §8), named and runnable, each returning its time
//! series and a summary.
//!
//! | name | what |
//! |---|---|
//! | `clik-test1` | CLIK to the constant `(70, 40, −π/6)`, `K = I`, `k = 1`, 10 s |
//! | `clik-test2` | CLIK along the test-2 track around home, `K = I` (override `gain` = 20), 20 s |
//! | `clik-test3` | CLIK with `φ_d = −1.2 sin(πt/12)` at `(x0, y0)` (override `at`), `K = 20 I`, 12 s |
//! | `control-joint-test1` | joint-space computed torque to test 1's pose, from rest at home, 10 s |
//! | `control-joint-test2` | joint-space computed torque along docs/model.md §8's track, 20 s |
//! | `control-operational-test1` | operational-space computed torque, test 1, 10 s |
//! | `control-operational-test2` | operational-space computed torque, test 2, 20 s |
//! | `control-operational-test2-limited` | test 2 with the QP force limits (default ±100) |
//!
//! CLIK runs default to the inverse law and Euler at 1 ms; controllers run at 1 kHz with a
//! zero-order hold against the minimal-form plant (RK4), gains `K_p = 20 I`, `K_v = 10 I`.

use crate::clik::{ClikIntegrator, ClikLaw, ClikOutcome, ClikRun, ClikSettings, clik};
use crate::control::{
    ForceLimits, Gains, JointComputedTorque, LimitReport, LimitedOperational,
    OperationalComputedTorque, PdGravity,
};
use crate::math::{Mat3, Pose, Vec3};
use crate::reference::Reference;
use crate::reference::report::ReportReference;
use crate::robot::Robot;
use crate::simulate::{
    ForceError, ForceSampling, SimulationFailure, SimulationSettings, Trajectory, simulate,
};
use crate::verdict::Verdict;

/// What a scenario runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScenarioKind {
    /// Closed-loop inverse kinematics ([`clik`]), no dynamics.
    Clik,
    /// Joint-space computed torque against the simulated plant.
    JointControl,
    /// Operational-space computed torque against the simulated plant (QP-limited when the
    /// scenario or the options give a force limit).
    OperationalControl,
}

impl ScenarioKind {
    /// `"clik"`, `"joint"` or `"operational"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Clik => "clik",
            Self::JointControl => "joint",
            Self::OperationalControl => "operational",
        }
    }
}

/// One of the report's scenarios: what it runs, on which reference, for how long, with which
/// defaults ([`ScenarioOptions`] overrides them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario {
    /// The name [`run_scenario`] takes.
    pub name: &'static str,
    /// What it is, in words.
    pub description: &'static str,
    /// What it runs.
    pub kind: ScenarioKind,
    /// The report's reference it follows (around the design's home pose).
    pub reference: ReportReference,
    /// Duration (s).
    pub duration: f64,
    /// CLIK gain `K = gain·I` (CLIK scenarios; `None` for the controllers).
    pub gain: Option<f64>,
    /// `K_p = kp·I` (controllers; `None` for CLIK).
    pub kp: Option<f64>,
    /// `K_v = kv·I` (controllers; `None` for CLIK).
    pub kv: Option<f64>,
    /// Symmetric actuator force limit of the QP (the limited scenario; `None`: unlimited).
    pub force_limit: Option<f64>,
}

const fn clik_scenario(
    name: &'static str,
    description: &'static str,
    reference: ReportReference,
    duration: f64,
    gain: f64,
) -> Scenario {
    Scenario {
        name,
        description,
        kind: ScenarioKind::Clik,
        reference,
        duration,
        gain: Some(gain),
        kp: None,
        kv: None,
        force_limit: None,
    }
}

const fn control_scenario(
    name: &'static str,
    description: &'static str,
    kind: ScenarioKind,
    reference: ReportReference,
    duration: f64,
    force_limit: Option<f64>,
) -> Scenario {
    Scenario {
        name,
        description,
        kind,
        reference,
        duration,
        gain: None,
        kp: Some(20.0),
        kv: Some(10.0),
        force_limit,
    }
}

/// The report's scenarios: the one table of their names, references, durations and gains.
///
/// ```
/// use rpr3_core::scenario::{SCENARIO_TABLE, SCENARIOS};
/// assert_eq!(SCENARIO_TABLE.len(), SCENARIOS.len());
/// assert_eq!(SCENARIO_TABLE[0].duration, 10.0);
/// assert_eq!(SCENARIO_TABLE[7].force_limit, Some(100.0));
/// ```
pub const SCENARIO_TABLE: [Scenario; 8] = {
    use ReportReference::{ClikTest2, ClikTest3, ControlTest2, Test1};
    use ScenarioKind::{JointControl, OperationalControl};
    [
        clik_scenario(
            "clik-test1",
            "CLIK to the constant (70, 40, -pi/6), K = I, k = 1, 10 s",
            Test1,
            10.0,
            1.0,
        ),
        clik_scenario(
            "clik-test2",
            "CLIK along the test-2 track around home, K = I, 20 s",
            ClikTest2,
            20.0,
            1.0,
        ),
        clik_scenario(
            "clik-test3",
            "CLIK with phi_d = -1.2 sin(pi t / 12) at (x0, y0) (override at), K = 20 I, 12 s",
            ClikTest3,
            12.0,
            20.0,
        ),
        control_scenario(
            "control-joint-test1",
            "joint-space computed torque to test 1's pose, from rest at home, 10 s",
            JointControl,
            Test1,
            10.0,
            None,
        ),
        control_scenario(
            "control-joint-test2",
            "joint-space computed torque along docs/model.md §8's track, 20 s",
            JointControl,
            ControlTest2,
            20.0,
            None,
        ),
        control_scenario(
            "control-operational-test1",
            "operational-space computed torque, test 1, 10 s",
            OperationalControl,
            Test1,
            10.0,
            None,
        ),
        control_scenario(
            "control-operational-test2",
            "operational-space computed torque, test 2, 20 s",
            OperationalControl,
            ControlTest2,
            20.0,
            None,
        ),
        control_scenario(
            "control-operational-test2-limited",
            "test 2 with the QP force limits (±100)",
            OperationalControl,
            ControlTest2,
            20.0,
            Some(100.0),
        ),
    ]
};

/// The scenario names, in [`SCENARIO_TABLE`]'s order.
pub const SCENARIOS: [&str; SCENARIO_TABLE.len()] = {
    let mut names = [""; SCENARIO_TABLE.len()];
    let mut i = 0;
    while i < names.len() {
        names[i] = SCENARIO_TABLE[i].name;
        i += 1;
    }
    names
};

/// The scenario named `name`, or `None`.
pub fn scenario(name: &str) -> Option<&'static Scenario> {
    SCENARIO_TABLE.iter().find(|s| s.name == name)
}

/// Overrides of a scenario's defaults (`None`: the scenario's default).
#[derive(Debug, Clone, Default)]
pub struct ScenarioOptions {
    /// CLIK law.
    pub law: Option<ClikLaw>,
    /// CLIK gain `K = gain·I`.
    pub gain: Option<f64>,
    /// CLIK damping `k`.
    pub damping: Option<f64>,
    /// Step.
    pub dt: Option<f64>,
    /// Duration.
    pub duration: Option<f64>,
    /// CLIK integration rule.
    pub method: Option<ClikIntegrator>,
    /// `(x, y)` of `clik-test3`.
    pub at: Option<(f64, f64)>,
    /// `K_p = kp·I`.
    pub kp: Option<f64>,
    /// `K_v = kv·I`.
    pub kv: Option<f64>,
    /// Symmetric actuator force limit (the limited scenario; also makes any operational
    /// scenario limited).
    pub force_limit: Option<f64>,
    /// The controller's model when it differs from the plant (a mismatch study).
    pub model: Option<Robot>,
    /// The final pose error (length units) within which the run has reached its reference
    /// ([`ScenarioResult::verdict`]; default [`Verdict::default_tolerance`]).
    pub tolerance: Option<f64>,
}

/// A scenario's summary. Errors are `‖(x̃, ỹ, ℓ·φ̃)‖` (length units, `ℓ` =
/// [`Robot::platform_radius`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Error at the last sample.
    pub final_error: f64,
    /// Largest error.
    pub peak_error: f64,
    /// First time after which the error stays within 1 % of the initial error (`None` when
    /// the initial error is zero or it never settles).
    pub settling_time: Option<f64>,
    /// Smallest `|det J_A|` along the run.
    pub min_abs_det: f64,
    /// Largest actuator force magnitude (0 for CLIK).
    pub peak_force: f64,
    /// Fraction of the steps at which the force limits shaped the forces (limited runs).
    pub limits_active_fraction: f64,
}

/// A scenario's result.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioResult {
    /// Scenario name.
    pub name: String,
    /// Time.
    pub t: Vec<f64>,
    /// `x_d(t)`.
    pub reference: Vec<Pose>,
    /// The CLIK estimate or the simulated pose.
    pub pose: Vec<Pose>,
    /// `x_d − x`.
    pub pose_error: Vec<Vec3>,
    /// `q_d − q`.
    pub joint_error: Vec<Vec3>,
    /// Leg lengths `q` of the pose.
    pub leg_lengths: Vec<Vec3>,
    /// `det J_A` at the pose.
    pub det_jacobian: Vec<f64>,
    /// Actuator forces (empty for CLIK).
    pub force: Vec<Vec3>,
    /// The QP's report per step (limited runs).
    pub limits: Vec<LimitReport>,
    /// `completed`, or why the run stopped early.
    pub outcome: String,
    /// Whether it reached its reference's final pose within `tolerance`, in the reference's
    /// assembly mode, or stopped early ([`Verdict::judge`]).
    pub verdict: Verdict,
    /// The tolerance of the verdict (length units).
    pub tolerance: f64,
    /// The summary.
    pub summary: Summary,
}

impl ScenarioResult {
    /// The verdict judged again against `tolerance` (length units; `None`: the default).
    pub fn judged(mut self, robot: &Robot, tolerance: Option<f64>) -> Self {
        self.tolerance = tolerance.unwrap_or_else(|| Verdict::default_tolerance(robot));
        self.verdict = match (self.pose.last(), self.reference.last()) {
            (Some(x), Some(xd)) => Verdict::judge(
                robot,
                self.outcome != "completed",
                x,
                xd,
                Some(self.tolerance),
            ),
            _ => Verdict::Stopped,
        };
        self
    }
}

/// An unknown scenario or an invalid override.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ScenarioError(pub String);

fn summarise(robot: &Robot, r: &mut ScenarioResult) {
    let errs: Vec<f64> = r
        .pose_error
        .iter()
        .map(|e| robot.pose_error_norm(e))
        .collect();
    let e0 = errs.first().copied().unwrap_or(0.0);
    let settling = if e0 > 0.0 {
        let tol = 0.01 * e0;
        match errs.iter().rposition(|&e| e > tol) {
            None => Some(0.0),
            Some(k) if k + 1 < errs.len() => Some(r.t[k + 1]),
            Some(_) => None,
        }
    } else {
        None
    };
    r.summary = Summary {
        final_error: errs.last().copied().unwrap_or(0.0),
        peak_error: errs.iter().copied().fold(0.0, f64::max),
        settling_time: settling,
        min_abs_det: r
            .det_jacobian
            .iter()
            .map(|d| d.abs())
            .fold(f64::INFINITY, f64::min),
        peak_force: r.force.iter().map(|f| f.abs().max()).fold(0.0, f64::max),
        limits_active_fraction: if r.limits.is_empty() {
            0.0
        } else {
            r.limits.iter().filter(|l| l.any_active()).count() as f64 / r.limits.len() as f64
        },
    };
}

/// Refuse the overrides that do not apply to the scenario `name` (an unknown name is left to
/// [`run_scenario`]): CLIK scenarios take `law`, `gain`, `damping` (the damped law only),
/// `dt`, `duration`, `method`, `at` (`clik-test3` only) and `tolerance`; controllers take
/// `kp`, `kv`, `dt`, `duration`, `force_limit` (the operational-space scenarios only), `model`
/// and `tolerance`. The error names the first override that does not apply.
pub fn check_applicable(name: &str, o: &ScenarioOptions) -> Result<(), ScenarioError> {
    let Some(spec) = scenario(name) else {
        return Ok(());
    };
    let clik = spec.kind == ScenarioKind::Clik;
    let damped = o.law == Some(ClikLaw::Damped);
    let operational = spec.kind == ScenarioKind::OperationalControl;
    // (the option, whether it is given, what it is, whether it applies to `name`)
    let given: [(&str, bool, &str, bool); 9] = [
        ("law", o.law.is_some(), "a CLIK law", clik),
        ("gain", o.gain.is_some(), "the CLIK gain K", clik),
        (
            "method",
            o.method.is_some(),
            "the CLIK integration rule",
            clik,
        ),
        (
            "at",
            o.at.is_some(),
            "clik-test3's centre",
            spec.reference == ReportReference::ClikTest3,
        ),
        (
            "damping",
            o.damping.is_some(),
            "the damped law's k",
            clik && damped,
        ),
        ("kp", o.kp.is_some(), "a controller's gain K_p", !clik),
        ("kv", o.kv.is_some(), "a controller's gain K_v", !clik),
        (
            "force_limit",
            o.force_limit.is_some(),
            "the operational-space controller's force limit",
            operational,
        ),
        (
            "model",
            o.model.is_some(),
            "a controller's own model",
            !clik,
        ),
    ];
    for (key, set, what, applies) in given {
        if !set || applies {
            continue;
        }
        let why = match key {
            "damping" if clik => "it applies to the damped law only (law = damped)",
            "force_limit" if !clik => "it applies to the operational-space scenarios only",
            "at" if clik => "it applies to clik-test3 only",
            _ if clik => {
                "a CLIK scenario takes law, gain, damping, dt, duration, method, at \
                 (clik-test3) and tolerance"
            }
            _ => {
                "a controller scenario takes kp, kv, dt, duration, force_limit \
                 (operational space), model and tolerance"
            }
        };
        return Err(ScenarioError(format!(
            "{key} ({what}) does not apply to {name}: {why}"
        )));
    }
    Ok(())
}

/// Run a named scenario on `robot` (the plant). An override that does not apply to the
/// scenario is an error ([`check_applicable`]), never silently ignored.
///
/// ```
/// use rpr3_core::{Robot, scenario::{run_scenario, ScenarioOptions}};
/// let r = run_scenario("control-operational-test1", &Robot::reference(), &ScenarioOptions::default()).unwrap();
/// assert!(r.summary.final_error < 1e-3 * r.summary.peak_error);
/// ```
pub fn run_scenario(
    name: &str,
    robot: &Robot,
    o: &ScenarioOptions,
) -> Result<ScenarioResult, ScenarioError> {
    let bad = |what: &str, v: f64| ScenarioError(format!("{what} must be finite and > 0, got {v}"));
    for (what, v) in [
        ("gain", o.gain),
        ("dt", o.dt),
        ("duration", o.duration),
        ("kp", o.kp),
        ("kv", o.kv),
        ("force_limit", o.force_limit),
        ("tolerance", o.tolerance),
    ] {
        if let Some(v) = v {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(what, v));
            }
        }
    }
    if let Some(k) = o.damping {
        if !(k.is_finite() && k >= 0.0) {
            return Err(ScenarioError(format!(
                "damping must be finite and >= 0, got {k}"
            )));
        }
    }
    if let Some((x, y)) = o.at {
        if !(x.is_finite() && y.is_finite()) {
            return Err(ScenarioError(format!("at must be finite, got ({x}, {y})")));
        }
    }
    check_applicable(name, o)?;
    let Some(spec) = scenario(name) else {
        return Err(ScenarioError(format!(
            "unknown scenario {name:?}; known: {}",
            SCENARIOS.join(", ")
        )));
    };
    let x0 = robot.home_pose();
    let reference = spec.reference.motion(&x0, o.at);
    let duration = o.duration.unwrap_or(spec.duration);
    let or = |v: Option<f64>, default: Option<f64>| v.or(default).unwrap_or_default();
    if spec.kind == ScenarioKind::Clik {
        let settings = ClikSettings {
            law: o.law.unwrap_or(ClikLaw::Inverse),
            gain: Mat3::identity() * or(o.gain, spec.gain),
            damping: o.damping.unwrap_or(1.0),
            dt: o.dt.unwrap_or(1e-3),
            duration,
            integrator: o.method.unwrap_or(ClikIntegrator::Euler),
            ..Default::default()
        };
        let run = clik(robot, &reference, &settings).map_err(|e| ScenarioError(e.to_string()))?;
        return Ok(clik_result(name, robot, run).judged(robot, o.tolerance));
    }
    let model = o.model.clone().unwrap_or_else(|| robot.clone());
    let gains = Gains {
        kp: Mat3::identity() * or(o.kp, spec.kp),
        kv: Mat3::identity() * or(o.kv, spec.kv),
    };
    let settings = SimulationSettings {
        dt: o.dt.unwrap_or(1e-3),
        duration,
        force_sampling: ForceSampling::ZeroOrderHold,
        ..Default::default()
    };
    let controller = if spec.kind == ScenarioKind::JointControl {
        Controller::Joint(JointComputedTorque {
            model,
            reference: &reference,
            gains,
        })
    } else {
        let inner = OperationalComputedTorque {
            model,
            reference: &reference,
            gains,
        };
        match o.force_limit.or(spec.force_limit) {
            Some(l) => {
                Controller::Limited(LimitedOperational::new(inner, ForceLimits::symmetric(l)))
            }
            None => Controller::Operational(inner),
        }
    };
    let (sim, limits) = simulate_controller(robot, &x0, &Vec3::zeros(), controller, &settings);
    Ok(controller_result(name, robot, &reference, sim, limits).judged(robot, o.tolerance))
}

fn empty_summary() -> Summary {
    Summary {
        final_error: 0.0,
        peak_error: 0.0,
        settling_time: None,
        min_abs_det: 0.0,
        peak_force: 0.0,
        limits_active_fraction: 0.0,
    }
}

/// A CLIK run as a scenario result named `name`, its outcome in words and its summary
/// computed.
pub fn clik_result(name: &str, robot: &Robot, run: ClikRun) -> ScenarioResult {
    let outcome = match run.outcome {
        ClikOutcome::Completed => "completed".to_string(),
        ClikOutcome::Singular { t, measure } => {
            format!("singular J_A at t = {t:.3} s (measure {measure:.1e}): the inverse law stops")
        }
        ClikOutcome::Diverged { t } => format!("diverged at t = {t:.3} s"),
    };
    let leg_lengths = run.estimate.iter().map(|x| robot.leg_lengths(x)).collect();
    let mut r = ScenarioResult {
        name: name.to_string(),
        t: run.t,
        reference: run.reference,
        pose: run.estimate,
        pose_error: run.pose_error,
        joint_error: run.joint_error,
        leg_lengths,
        det_jacobian: run.det_jacobian,
        force: Vec::new(),
        limits: Vec::new(),
        outcome,
        verdict: Verdict::Stopped,
        tolerance: 0.0,
        summary: empty_summary(),
    };
    summarise(robot, &mut r);
    r.judged(robot, None)
}

/// A controller of [`crate::control`], as [`simulate_controller`] runs it.
#[allow(clippy::large_enum_variant)] // one value per run, moved into the simulation
pub enum Controller<R: Reference> {
    /// Joint-space computed torque.
    Joint(JointComputedTorque<R>),
    /// Operational-space computed torque.
    Operational(OperationalComputedTorque<R>),
    /// Operational-space computed torque under force limits (its reports are kept).
    Limited(LimitedOperational<R>),
    /// PD plus gravity compensation (or feed-forward).
    PdGravity(PdGravity<R>),
}

/// Simulate `robot` from `(pose0, velocity0)` under `controller`: the simulation's result and,
/// for [`Controller::Limited`], the force limits' report of every step.
pub fn simulate_controller<R: Reference>(
    robot: &Robot,
    pose0: &Pose,
    velocity0: &Vec3,
    controller: Controller<R>,
    settings: &SimulationSettings,
) -> (Result<Trajectory, Box<SimulationFailure>>, Vec<LimitReport>) {
    let law = |f: &dyn Fn(f64, &Pose, &Vec3) -> Result<Vec3, ForceError>| {
        simulate(
            robot,
            pose0,
            velocity0,
            |t: f64, x: &Pose, v: &Vec3| f(t, x, v),
            settings,
        )
    };
    match controller {
        Controller::Joint(c) => (law(&|t, x, v| Ok(c.control(t, x, v)?)), Vec::new()),
        Controller::Operational(c) => (law(&|t, x, v| Ok(c.control(t, x, v)?)), Vec::new()),
        Controller::PdGravity(c) => (law(&|t, x, v| Ok(c.control(t, x, v)?)), Vec::new()),
        Controller::Limited(mut c) => {
            let log = std::cell::RefCell::new(Vec::new());
            let res = simulate(
                robot,
                pose0,
                velocity0,
                |t: f64, x: &Pose, v: &Vec3| -> Result<Vec3, ForceError> {
                    let rep = c.control(t, x, v)?;
                    log.borrow_mut().push(rep);
                    Ok(rep.applied)
                },
                settings,
            );
            (res, log.into_inner())
        }
    }
}

/// A simulated run that tracked `reference` as a scenario result named `name` (a failed run
/// keeps its samples so far, its error as the outcome), its summary computed.
pub fn controller_result(
    name: &str,
    robot: &Robot,
    reference: &dyn Reference,
    sim: Result<Trajectory, Box<SimulationFailure>>,
    limits: Vec<LimitReport>,
) -> ScenarioResult {
    let (traj, outcome) = match sim {
        Ok(t) => (t, "completed".to_string()),
        Err(f) => {
            let msg = f.error.to_string();
            (f.trajectory, msg)
        }
    };
    let refs: Vec<Pose> = traj.t.iter().map(|&t| reference.sample(t).pose).collect();
    let pose_error = refs.iter().zip(&traj.pose).map(|(r, x)| r - x).collect();
    let joint_error = refs
        .iter()
        .zip(&traj.leg_lengths)
        .map(|(r, q)| robot.leg_lengths(r) - q)
        .collect();
    let mut r = ScenarioResult {
        name: name.to_string(),
        t: traj.t,
        reference: refs,
        pose: traj.pose,
        pose_error,
        joint_error,
        leg_lengths: traj.leg_lengths,
        det_jacobian: traj.det_jacobian,
        force: traj.force,
        limits,
        outcome,
        verdict: Verdict::Stopped,
        tolerance: 0.0,
        summary: empty_summary(),
    };
    summarise(robot, &mut r);
    r.judged(robot, None)
}
