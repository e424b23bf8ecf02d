//! The run file: a user's own run (a robot, a reference motion, a law, its gains and
//! limits, the step, duration and integrator, the outputs), in TOML.
//!
//! ```toml
//! rpr3_run = 1                       # the format's version (required)
//! name = "my-run"                    # (default: the file's name without .toml)
//! robot = "../robots/reference.toml" # a robot file, relative to this file; "reference";
//!                                    # or an inline [robot] table (default: the reference design)
//! duration = 10.0                    # [s] (required)
//! dt = 0.001                         # step [s] (default 0.001)
//! method = "euler"                   # CLIK: "euler" | "rk4" (default "euler");
//!                                    # controllers: "rk4" | "dormand-prince" (default "rk4")
//! start = [50.0, 28.87, 0.0]         # CLIK: the initial estimate; controllers: the initial
//!                                    # pose (default: the robot's home pose) [length, length, rad]
//! start_velocity = [0.0, 0.0, 0.0]   # controllers: initial velocity (default 0)
//!
//! [reference]
//! kind = "constant"                  # "constant" | "waypoints" | "sinusoids"
//! relative_to = "origin"             # "origin" | "home": poses relative to the home pose
//! pose = [70.0, 40.0, -0.5236]       # constant: x_d [length, length, rad]
//! # waypoints: t = [0.0, 2.0, 5.0] (s, increasing), poses = [[x, y, phi], ...],
//! #   timing = "quintic" (rest to rest between waypoints) | "spline" (natural cubic through them)
//! # sinusoids: offset = [x, y, phi] and [[reference.term]] tables:
//! #   coordinate = "x" | "y" | "phi", amplitude, omega [rad/s], phase [rad] (default 0)
//!
//! [law]
//! kind = "clik-inverse"  # "clik-inverse" | "clik-transpose" | "clik-damped" |
//!                        # "joint-computed-torque" | "operational-computed-torque" | "pd-gravity"
//! gain = 1.0             # CLIK: K, a number (times I) or the 3 diagonal entries (default 1)
//! # clik-damped: damping = 1.0 (k); clik-inverse: singularity_threshold = 1e-3
//! # controllers: kp = 20.0, kv = 10.0 (numbers or diagonals); pd-gravity: feedforward = false;
//! #   force_limit = 100.0 (operational-computed-torque only: ±limit, or a table
//! #   { min = [..], max = [..], horizon = 0.05 }); model = a robot file or inline table (the
//! #   controller's own model, for a mismatch study)
//!
//! [simulation]           # controllers only
//! form = "minimal"       # "minimal" | "kkt" | "quasi"
//! force_sampling = "zero-order-hold"   # | "continuous" (default zero-order-hold: 1 kHz at dt 1 ms)
//! enforce_strokes = true # stop when a leg leaves its stroke
//!
//! [output]               # files written by `rpr3 run` and `rpr3.run_file`, relative to the
//! log = "my-run.mcap"    # output folder: the MCAP log (opens in Foxglove),
//! picture = "my-run.png" # the picture (Python only: matplotlib),
//! summary = "my-run.md"  # the summary table
//! ```
//!
//! Every key is checked ([`FileError`] names the key and the line of anything missing,
//! unknown, mistyped or out of range). Before a run, [`RunFile::check`] samples the reference
//! every [`REFERENCE_CHECK_STEP`] (10 ms, as `rpr3 demo` checks the report's scenarios) and
//! refuses a reference (or a controller's start) that puts a leg outside its stroke, naming
//! the key and line of the waypoint, pose or table; [`RunFile::check_outputs`] refuses output
//! paths that cannot be written under an output folder. [`RunFile::run`] calls `check` first.

use super::robot::robot_from_table;
use super::{Doc, FileError, Item, Place, Table, read_text};
use crate::clik::{ClikIntegrator, ClikLaw, ClikSettings, clik};
use crate::control::{
    ForceLimits, Gains, JointComputedTorque, LimitedOperational, OperationalComputedTorque,
    PdGravity,
};
use crate::integrate::AdaptiveSettings;
use crate::math::{Mat3, Pose, Vec3};
use crate::reference::{Constant, Quintic, RefSample, Reference, Sampled, Sine, Sinusoids};
use crate::robot::{Robot, Stroke};
use crate::scenario::{
    Controller, ScenarioError, ScenarioResult, clik_result, controller_result, simulate_controller,
};
use crate::simulate::{ForceSampling, Form, Method, SimulationSettings};
use std::path::{Path, PathBuf};

/// The version of the run file format this library reads.
pub const RUN_FORMAT: u64 = 1;

/// Most waypoints of a reference.
pub const MAX_WAYPOINTS: usize = 1_000_000;
/// Most sinusoidal terms of a reference.
pub const MAX_TERMS: usize = 10_000;
/// Most steps of a run (`duration / dt`).
pub const MAX_STEPS: f64 = 1e8;

/// Rest-to-rest quintic motions through waypoints, one after the other: the pose stops at
/// each waypoint.
#[derive(Debug, Clone, PartialEq)]
pub struct QuinticChain {
    segments: Vec<Quintic>,
}

impl QuinticChain {
    /// Quintics between consecutive `(t_k, x_k)`; `t` strictly increasing (checked by the
    /// caller), at least two waypoints.
    fn new(t: &[f64], poses: &[Pose]) -> Self {
        Self {
            segments: (1..t.len())
                .map(|k| Quintic {
                    start: poses[k - 1],
                    end: poses[k],
                    t0: t[k - 1],
                    duration: t[k] - t[k - 1],
                })
                .collect(),
        }
    }
}

impl Reference for QuinticChain {
    /// The first start plus each segment's displacement so far: every segment is constant
    /// outside its interval, so their sum is the chain.
    fn sample(&self, t: f64) -> RefSample {
        let mut s = RefSample {
            pose: self.segments[0].start,
            velocity: Vec3::zeros(),
            acceleration: Vec3::zeros(),
        };
        for q in &self.segments {
            let r = q.sample(t);
            s.pose += r.pose - q.start;
            s.velocity += r.velocity;
            s.acceleration += r.acceleration;
        }
        s
    }
}

/// The reference motion of a run file.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum RunReference {
    /// `kind = "constant"`.
    Constant(Constant),
    /// `kind = "waypoints"`, `timing = "quintic"`.
    Quintic(QuinticChain),
    /// `kind = "waypoints"`, `timing = "spline"`.
    Spline(Sampled),
    /// `kind = "sinusoids"`.
    Sinusoids(Sinusoids),
}

impl Reference for RunReference {
    fn sample(&self, t: f64) -> RefSample {
        match self {
            Self::Constant(r) => r.sample(t),
            Self::Quintic(r) => r.sample(t),
            Self::Spline(r) => r.sample(t),
            Self::Sinusoids(r) => r.sample(t),
        }
    }
}

/// The controllers a run file names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ControllerKind {
    /// `joint-computed-torque`.
    JointComputedTorque,
    /// `operational-computed-torque` (limited when `force_limit` is given).
    OperationalComputedTorque,
    /// `pd-gravity`.
    PdGravity,
}

/// The law of a run file.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
#[allow(clippy::large_enum_variant)] // one value per run file, read once
pub enum RunLaw {
    /// CLIK with these settings (law, gain, damping, step, duration, integrator, start).
    Clik(ClikSettings),
    /// A controller against the plant, simulated.
    Controller {
        /// Which.
        kind: ControllerKind,
        /// `K_p`, `K_v`.
        gains: Gains,
        /// `pd-gravity`: add the reference's inverse dynamics.
        feedforward: bool,
        /// Force limits (operational space only).
        limits: Option<ForceLimits>,
        /// The controller's model when it is not the plant.
        model: Option<Robot>,
        /// Step, duration, integrator, form, force sampling, strokes.
        simulation: SimulationSettings,
        /// Initial pose (default home).
        start: Option<Pose>,
        /// Initial velocity.
        start_velocity: Vec3,
    },
}

/// What a run writes (paths relative to the output folder).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunOutputs {
    /// The MCAP log.
    pub log: Option<PathBuf>,
    /// The picture (written by the Python package).
    pub picture: Option<PathBuf>,
    /// The summary (Markdown).
    pub summary: Option<PathBuf>,
}

/// A parsed, checked run file.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFile {
    /// The run's name.
    pub name: String,
    /// The plant.
    pub robot: Robot,
    /// Where the robot came from: a file's path, `reference` or `inline`.
    pub robot_source: String,
    /// `x_d(t)`.
    pub reference: RunReference,
    /// The law.
    pub law: RunLaw,
    /// The outputs.
    pub outputs: RunOutputs,
    /// Where the checked values are written in the file (for [`RunFile::check`]'s errors).
    places: RunPlaces,
}

/// The keys and lines of a run file's reference, start and outputs.
#[derive(Debug, Clone, PartialEq, Default)]
struct RunPlaces {
    /// The file, when the run came from one.
    file: Option<PathBuf>,
    /// `(t_k, place)`: a stroke left at `t <= t_k` (and after the previous `t`) is named by
    /// this place (a waypoint's pose; the constant pose; the sinusoids' table).
    reference: Vec<(f64, Place)>,
    /// `start` (its line, or the file's top when absent: the home pose).
    start: Option<Place>,
    /// `output.log`, `output.picture`, `output.summary`.
    outputs: [Option<Place>; 3],
}

/// The step at which [`RunFile::check`] samples a reference (s): 10 ms, as `rpr3 demo` checks
/// whether a report scenario applies to a design.
pub const REFERENCE_CHECK_STEP: f64 = 0.01;

/// Where a motion first puts a leg outside its stroke ([`reference_stroke_exit`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrokeExit {
    /// The sample's time (s); `None` for the start pose.
    pub t: Option<f64>,
    /// The pose there [length, length, rad].
    pub pose: Pose,
    /// The leg (0-based index; messages count from 1).
    pub leg: usize,
    /// Its length there (length units).
    pub length: f64,
    /// Its stroke.
    pub stroke: Stroke,
}

impl std::fmt::Display for StrokeExit {
    /// `x_d(t = 1.23 s) = (x, y, φ) puts leg 2 at 95.02, outside its stroke [30, 90]`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.pose;
        match self.t {
            Some(t) => write!(f, "x_d(t = {t:.2} s)")?,
            None => write!(f, "the start pose")?,
        }
        write!(
            f,
            " = ({:.2}, {:.2}, {:.3}) puts leg {} at {:.2}, outside its stroke [{}, {}]",
            x[0],
            x[1],
            x[2],
            self.leg + 1,
            self.length,
            self.stroke.min,
            self.stroke.max
        )
    }
}

/// The first sample of `reference` over `[0, duration]` (every [`REFERENCE_CHECK_STEP`]:
/// `round(duration / step) + 1` evenly spaced times, both ends included) whose leg lengths
/// leave `robot`'s strokes, after `start` when given (a controller's initial pose); `None`
/// when every sample is inside (a non-finite length counts as outside). The one check of
/// `rpr3 demo` (which scenarios apply to a design) and of [`RunFile::check`].
///
/// ```
/// use rpr3_core::{Pose, Robot};
/// use rpr3_core::files::run::reference_stroke_exit;
/// use rpr3_core::reference::Constant;
/// let r = Robot::reference();
/// assert!(reference_stroke_exit(&r, &Constant(r.home_pose()), 1.0, None).is_none());
/// let far = Constant(Pose::new(150.0, 0.0, 0.0));
/// let e = reference_stroke_exit(&r, &far, 1.0, None).unwrap();
/// assert_eq!((e.t, e.leg), (Some(0.0), 0));
/// assert!(e.to_string().starts_with("x_d(t = 0.00 s) = (150.00, 0.00, 0.000) puts leg 1 at 150.11"));
/// ```
pub fn reference_stroke_exit(
    robot: &Robot,
    reference: &dyn Reference,
    duration: f64,
    start: Option<&Pose>,
) -> Option<StrokeExit> {
    let exit = |t: Option<f64>, pose: Pose| -> Option<StrokeExit> {
        let q = robot.leg_lengths(&pose);
        (0..3)
            .find(|&i| !robot.strokes()[i].contains(q[i]))
            .map(|leg| StrokeExit {
                t,
                pose,
                leg,
                length: q[leg],
                stroke: robot.strokes()[leg],
            })
    };
    if let Some(e) = start.and_then(|x| exit(None, *x)) {
        return Some(e);
    }
    let duration = if duration.is_finite() && duration > 0.0 {
        duration
    } else {
        0.0
    };
    let intervals = (duration / REFERENCE_CHECK_STEP).round() as usize;
    (0..=intervals).find_map(|k| {
        let t = if intervals == 0 {
            0.0
        } else {
            duration * k as f64 / intervals as f64
        };
        exit(Some(t), reference.sample(t).pose)
    })
}

fn robot_value(
    item: Item<'_, '_>,
    key: &str,
    dir: Option<&Path>,
) -> Result<(Robot, String), FileError> {
    if item.is_string() {
        let s = item.string(key)?;
        if s == "reference" {
            return Ok((Robot::reference(), "reference".into()));
        }
        let path = match dir {
            Some(d) => d.join(s),
            None => PathBuf::from(s),
        };
        if !path.is_file() {
            return Err(Place {
                key: key.to_string(),
                line: item.line,
            }
            .error(format!(
                "robot file {} not found (a path relative to the run file, or \"reference\")",
                path.display()
            )));
        }
        Ok((Robot::from_file(&path)?, path.display().to_string()))
    } else if item.is_table() {
        let t = item.table(key)?;
        let r = robot_from_table(&t, false)?;
        t.finish()?;
        Ok((r, "inline".into()))
    } else {
        Err(Place {
            key: key.to_string(),
            line: item.line,
        }
        .error("must be a robot file's path, \"reference\" or a table of the robot file's keys"))
    }
}

/// A gain: a number (times `I`) or the 3 diagonal entries.
fn gain(t: &Table<'_, '_>, key: &'static str, default: f64) -> Result<Mat3, FileError> {
    let Some(item) = t.get(key) else {
        return Ok(Mat3::identity() * default);
    };
    let k = t.key(key);
    if item.is_array() {
        Ok(Mat3::from_diagonal(&Vec3::from(item.numbers::<3>(&k)?)))
    } else {
        Ok(Mat3::identity() * item.number(&k)?)
    }
}

fn positive(p: Place, v: f64, what: &str) -> Result<f64, FileError> {
    if v > 0.0 {
        Ok(v)
    } else {
        Err(p.error(format!("{what} must be > 0, got {v}")))
    }
}

fn non_negative(p: Place, v: f64) -> Result<f64, FileError> {
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(p.error(format!("must be >= 0, got {v}")))
    }
}

fn pose(item: &Item<'_, '_>, key: &str) -> Result<Pose, FileError> {
    Ok(Pose::from(item.numbers::<3>(key)?))
}

/// The reference and, per part of it, the time up to which that part is named in errors.
type ReadReference = (RunReference, Vec<(f64, Place)>);

fn read_reference(t: &Table<'_, '_>, home: &Pose) -> Result<ReadReference, FileError> {
    let kind = t
        .choice("kind", &["constant", "waypoints", "sinusoids"])?
        .ok_or_else(|| {
            t.place().error(
                "missing key `reference.kind` (\"constant\", \"waypoints\" or \"sinusoids\")",
            )
        })?;
    let origin = match t.choice("relative_to", &["origin", "home"])? {
        Some("home") => *home,
        _ => Pose::zeros(),
    };
    let mut places = Vec::new();
    let r = match kind {
        "constant" => {
            let p = pose(&t.require("pose")?, &t.key("pose"))?;
            places.push((f64::INFINITY, t.place_of("pose")));
            RunReference::Constant(Constant(origin + p))
        }
        "waypoints" => {
            let timing = t.choice("timing", &["quintic", "spline"])?.ok_or_else(|| {
                t.place()
                    .error("missing key `reference.timing` (\"quintic\" or \"spline\")")
            })?;
            let ti = t.require("t")?;
            let times = ti.array(&t.key("t"))?;
            let pi = t.require("poses")?;
            let poses = pi.array(&t.key("poses"))?;
            if times.len() < 2 || times.len() > MAX_WAYPOINTS {
                return Err(t.place_of("t").error(format!(
                    "needs 2 to {MAX_WAYPOINTS} waypoint times, got {}",
                    times.len()
                )));
            }
            if poses.len() != times.len() {
                return Err(t.place_of("poses").error(format!(
                    "needs one pose per time: {} times, {} poses",
                    times.len(),
                    poses.len()
                )));
            }
            let mut tv = Vec::with_capacity(times.len());
            for (k, it) in times.iter().enumerate() {
                let v = it.number(&format!("{}[{k}]", t.key("t")))?;
                if let Some(prev) = tv.last() {
                    if v <= *prev {
                        return Err(Place {
                            key: format!("{}[{k}]", t.key("t")),
                            line: it.line,
                        }
                        .error(format!("times must increase strictly: {v} after {prev}")));
                    }
                }
                tv.push(v);
            }
            let mut pv = Vec::with_capacity(poses.len());
            for (k, it) in poses.iter().enumerate() {
                let key = format!("{}[{k}]", t.key("poses"));
                pv.push(origin + pose(it, &key)?);
                places.push((tv[k], Place { key, line: it.line }));
            }
            match timing {
                "quintic" => RunReference::Quintic(QuinticChain::new(&tv, &pv)),
                _ => RunReference::Spline(
                    Sampled::new(tv, pv).map_err(|e| t.place_of("t").error(e.to_string()))?,
                ),
            }
        }
        _ => {
            let offset = t.numbers::<3>("offset")?.map_or(Pose::zeros(), Pose::from);
            let mut terms = Vec::new();
            if let Some(item) = t.get("term") {
                let items = item.array(&t.key("term"))?;
                if items.len() > MAX_TERMS {
                    return Err(t
                        .place_of("term")
                        .error(format!("at most {MAX_TERMS} terms, got {}", items.len())));
                }
                for (k, it) in items.iter().enumerate() {
                    let tt = it.table(&format!("{}[{k}]", t.key("term")))?;
                    let coordinate = match tt.choice("coordinate", &["x", "y", "phi"])? {
                        Some("x") => 0,
                        Some("y") => 1,
                        Some(_) => 2,
                        None => {
                            return Err(tt
                                .place()
                                .error("missing key `coordinate` (\"x\", \"y\" or \"phi\")"));
                        }
                    };
                    let amplitude = tt.require("amplitude")?.number(&tt.key("amplitude"))?;
                    let omega = tt.require("omega")?.number(&tt.key("omega"))?;
                    let phase = tt.number("phase")?.unwrap_or(0.0);
                    tt.finish()?;
                    terms.push(Sine {
                        coordinate,
                        amplitude,
                        omega,
                        phase,
                    });
                }
            }
            places.push((f64::INFINITY, t.place()));
            RunReference::Sinusoids(Sinusoids {
                offset: origin + offset,
                terms,
            })
        }
    };
    Ok((r, places))
}

impl RunFile {
    /// Read a run file's text; relative robot paths resolve against `dir` (the current
    /// folder when `None`); `name` is the run's name when the file gives none.
    ///
    /// ```
    /// use rpr3_core::files::run::RunFile;
    /// let text = r#"
    /// rpr3_run = 1
    /// duration = 2.0
    /// [reference]
    /// kind = "constant"
    /// relative_to = "home"
    /// pose = [5.0, 0.0, 0.1]
    /// [law]
    /// kind = "operational-computed-torque"
    /// "#;
    /// let run = RunFile::from_toml(text, None, "example").unwrap();
    /// let r = run.run().unwrap();
    /// assert_eq!(r.outcome, "completed");
    /// assert!(r.summary.final_error < 1e-2 * r.summary.peak_error);
    /// let e = RunFile::from_toml(&text.replace("kind = \"constant\"", "kind = \"steady\""), None, "x").unwrap_err();
    /// assert_eq!((e.key(), e.line()), (Some("reference.kind"), Some(5)));
    /// ```
    pub fn from_toml(text: &str, dir: Option<&Path>, name: &str) -> Result<Self, FileError> {
        Self::from_toml_on(text, dir, name, None)
    }

    /// [`RunFile::from_toml`] on `robot` instead of the robot the file names (which is then
    /// not read); references relative to the home pose use this robot's.
    pub fn from_toml_on(
        text: &str,
        dir: Option<&Path>,
        name: &str,
        robot: Option<Robot>,
    ) -> Result<Self, FileError> {
        let doc = Doc::parse(text)?;
        let root = doc.root();
        match root.get("rpr3_run") {
            Some(v) => {
                let n = v.count("rpr3_run")?;
                if n != RUN_FORMAT {
                    return Err(root.place_of("rpr3_run").error(format!(
                        "format version {n}; this rpr3 reads version {RUN_FORMAT}"
                    )));
                }
            }
            None => {
                return Err(root.place().error(format!(
                    "missing key `rpr3_run` (the format version, {RUN_FORMAT}): is this a run file?"
                )));
            }
        }
        let name = root.string("name")?.unwrap_or(name).to_string();
        let (robot, robot_source) = match (robot, root.get("robot")) {
            (Some(r), _) => (r, "override".into()),
            (None, Some(item)) => robot_value(item, "robot", dir)?,
            (None, None) => (Robot::reference(), "reference".into()),
        };
        let home = robot.home_pose();
        let duration_place = root.place_of("duration");
        let duration = root
            .require("duration")?
            .number("duration")
            .and_then(|d| non_negative(duration_place.clone(), d))?;
        let dt = match root.number("dt")? {
            Some(dt) => positive(root.place_of("dt"), dt, "the step")?,
            None => 1e-3,
        };
        if duration / dt > MAX_STEPS {
            return Err(duration_place.error(format!(
                "{:.3e} steps of dt = {dt}; at most {MAX_STEPS:e}",
                duration / dt
            )));
        }
        let start = root.numbers::<3>("start")?.map(Pose::from);
        let start_place = root.place_of("start");
        let (reference, reference_places) = {
            let t = root
                .table("reference")?
                .ok_or_else(|| root.place().error("missing the [reference] table"))?;
            let r = read_reference(&t, &home)?;
            t.finish()?;
            r
        };
        let mut places = RunPlaces {
            file: None,
            reference: reference_places,
            start: None,
            outputs: [None, None, None],
        };
        let lt = root
            .table("law")?
            .ok_or_else(|| root.place().error("missing the [law] table"))?;
        let kind = lt
            .choice(
                "kind",
                &[
                    "clik-inverse",
                    "clik-transpose",
                    "clik-damped",
                    "joint-computed-torque",
                    "operational-computed-torque",
                    "pd-gravity",
                ],
            )?
            .ok_or_else(|| lt.place().error("missing key `law.kind`"))?;
        let law = if let Some(clik_law) = match kind {
            "clik-inverse" => Some(ClikLaw::Inverse),
            "clik-transpose" => Some(ClikLaw::Transpose),
            "clik-damped" => Some(ClikLaw::Damped),
            _ => None,
        } {
            let d = ClikSettings::default();
            let integrator = match root.choice("method", &["euler", "rk4"])? {
                Some("rk4") => ClikIntegrator::Rk4,
                _ => ClikIntegrator::Euler,
            };
            let damping = if clik_law == ClikLaw::Damped {
                match lt.number("damping")? {
                    Some(k) => non_negative(lt.place_of("damping"), k)?,
                    None => d.damping,
                }
            } else {
                d.damping
            };
            let singularity_threshold = if clik_law == ClikLaw::Inverse {
                match lt.number("singularity_threshold")? {
                    Some(k) => non_negative(lt.place_of("singularity_threshold"), k)?,
                    None => d.singularity_threshold,
                }
            } else {
                d.singularity_threshold
            };
            if root.has("start_velocity") {
                return Err(root
                    .place_of("start_velocity")
                    .error("a CLIK run has no velocity to start from (controllers only)"));
            }
            if root.has("simulation") {
                return Err(root
                    .place_of("simulation")
                    .error("[simulation] is for controllers; a CLIK run has none"));
            }
            RunLaw::Clik(ClikSettings {
                law: clik_law,
                gain: gain(&lt, "gain", 1.0)?,
                damping,
                dt,
                duration,
                integrator,
                singularity_threshold,
                start,
                tolerance: None,
            })
        } else {
            let kind = match kind {
                "joint-computed-torque" => ControllerKind::JointComputedTorque,
                "operational-computed-torque" => ControllerKind::OperationalComputedTorque,
                _ => ControllerKind::PdGravity,
            };
            let dg = Gains::default();
            let gains = Gains {
                kp: gain(&lt, "kp", dg.kp[(0, 0)])?,
                kv: gain(&lt, "kv", dg.kv[(0, 0)])?,
            };
            let feedforward = if kind == ControllerKind::PdGravity {
                lt.boolean("feedforward")?.unwrap_or(false)
            } else {
                false
            };
            let limits = match lt.get("force_limit") {
                None => None,
                Some(_) if kind != ControllerKind::OperationalComputedTorque => {
                    return Err(lt.place_of("force_limit").error(
                        "force limits are enforced by the operational-space controller only (kind = \"operational-computed-torque\")",
                    ));
                }
                Some(item) if item.is_table() => {
                    let ft = item.table(&lt.key("force_limit"))?;
                    let min = Vec3::from(ft.require("min")?.numbers::<3>(&ft.key("min"))?);
                    let max = Vec3::from(ft.require("max")?.numbers::<3>(&ft.key("max"))?);
                    if let Some(i) = (0..3).find(|&i| min[i] >= max[i]) {
                        return Err(ft.place_of("max").error(format!(
                            "need min < max for every actuator; actuator {i}: {} >= {}",
                            min[i], max[i]
                        )));
                    }
                    let horizon = match ft.number("horizon")? {
                        Some(h) => non_negative(ft.place_of("horizon"), h)?,
                        None => 0.05,
                    };
                    ft.finish()?;
                    Some(ForceLimits { min, max, horizon })
                }
                Some(item) => {
                    let l = item.number(&lt.key("force_limit"))?;
                    Some(ForceLimits::symmetric(positive(
                        lt.place_of("force_limit"),
                        l,
                        "the force limit",
                    )?))
                }
            };
            let model = match lt.get("model") {
                Some(item) => Some(robot_value(item, &lt.key("model"), dir)?.0),
                None => None,
            };
            let method = match root.choice("method", &["rk4", "dormand-prince"])? {
                Some("dormand-prince") => Method::DormandPrince(AdaptiveSettings::default()),
                _ => Method::Rk4,
            };
            let mut simulation = SimulationSettings {
                dt,
                duration,
                method,
                force_sampling: ForceSampling::ZeroOrderHold,
                ..Default::default()
            };
            if let Some(st) = root.table("simulation")? {
                simulation.form = match st.choice("form", &["minimal", "kkt", "quasi"])? {
                    Some("kkt") => Form::Kkt,
                    Some("quasi") => Form::Quasi,
                    _ => Form::Minimal,
                };
                if let Some(fs) = st.choice("force_sampling", &["zero-order-hold", "continuous"])? {
                    simulation.force_sampling = if fs == "continuous" {
                        ForceSampling::Continuous
                    } else {
                        ForceSampling::ZeroOrderHold
                    };
                }
                if let Some(b) = st.boolean("enforce_strokes")? {
                    simulation.enforce_strokes = b;
                }
                st.finish()?;
            }
            places.start = Some(start_place);
            RunLaw::Controller {
                kind,
                gains,
                feedforward,
                limits,
                model,
                simulation,
                start,
                start_velocity: root
                    .numbers::<3>("start_velocity")?
                    .map_or(Vec3::zeros(), Vec3::from),
            }
        };
        lt.finish()?;
        let mut outputs = RunOutputs::default();
        if let Some(ot) = root.table("output")? {
            let path = |key: &'static str| -> Result<Option<PathBuf>, FileError> {
                let Some(s) = ot.string(key)? else {
                    return Ok(None);
                };
                if s.is_empty() {
                    return Err(ot.place_of(key).error("must be a file name, got \"\""));
                }
                Ok(Some(PathBuf::from(s)))
            };
            outputs.log = path("log")?;
            outputs.picture = path("picture")?;
            outputs.summary = path("summary")?;
            for (k, key) in ["log", "picture", "summary"].into_iter().enumerate() {
                if ot.has(key) {
                    places.outputs[k] = Some(ot.place_of(key));
                }
            }
            ot.finish()?;
        }
        root.finish()?;
        Ok(Self {
            name,
            robot,
            robot_source,
            reference,
            law,
            outputs,
            places,
        })
    }

    /// Read a run file; robot paths in it are relative to its folder; its name defaults to
    /// the file's stem.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, FileError> {
        Self::from_file_on(path, None)
    }

    /// [`RunFile::from_file`] on `robot` instead of the robot the file names.
    pub fn from_file_on(path: impl AsRef<Path>, robot: Option<Robot>) -> Result<Self, FileError> {
        let path = path.as_ref();
        let text = read_text(path)?;
        let stem = path
            .file_stem()
            .map_or_else(|| "run".to_string(), |s| s.to_string_lossy().into_owned());
        let mut run =
            Self::from_toml_on(&text, path.parent(), &stem, robot).map_err(|e| match e {
                // Errors of a robot file it names already carry that file.
                e @ (FileError::Io { .. }
                | FileError::Syntax { file: Some(_), .. }
                | FileError::Invalid { file: Some(_), .. }) => e,
                e => e.in_file(path),
            })?;
        run.places.file = Some(path.to_path_buf());
        Ok(run)
    }

    /// An error at `place`, attributed to the run's file when it came from one.
    fn error_at(&self, place: &Place, message: String) -> FileError {
        let e = place.error(message);
        match &self.places.file {
            Some(f) => e.in_file(f),
            None => e,
        }
    }

    /// Check the run before running it: its reference, sampled every
    /// [`REFERENCE_CHECK_STEP`] over its duration ([`reference_stroke_exit`]), and a
    /// controller's start pose (`start`, default the home pose) keep every leg inside its
    /// stroke. A controller run with `[simulation] enforce_strokes = false` is not checked
    /// (the strokes do not stop it). `Err` names the key and line: the waypoint the motion
    /// was heading to (`reference.poses[k]`), the constant `reference.pose`, the
    /// `[reference]` table of sinusoids, or `start`.
    ///
    /// ```
    /// use rpr3_core::files::run::RunFile;
    /// let text = "rpr3_run = 1\nduration = 4.0\n[reference]\nkind = \"waypoints\"\n\
    ///     timing = \"quintic\"\nrelative_to = \"home\"\nt = [0.0, 3.0]\n\
    ///     poses = [[0.0, 0.0, 0.0], [60.0, 0.0, 0.0]]\n[law]\nkind = \"clik-inverse\"\n";
    /// let run = RunFile::from_toml(text, None, "leaves").unwrap();
    /// let e = run.check().unwrap_err();
    /// assert_eq!((e.key(), e.line()), (Some("reference.poses[1]"), Some(8)));
    /// assert!(e.to_string().contains("puts leg 1 at"), "{e}");
    /// assert!(run.run().is_err());
    /// ```
    pub fn check(&self) -> Result<(), FileError> {
        let start = match &self.law {
            RunLaw::Controller { simulation, .. } if !simulation.enforce_strokes => {
                return Ok(());
            }
            RunLaw::Controller { start, .. } => {
                Some(start.unwrap_or_else(|| self.robot.home_pose()))
            }
            RunLaw::Clik(_) => None,
        };
        let Some(exit) = reference_stroke_exit(
            &self.robot,
            &self.reference,
            self.duration(),
            start.as_ref(),
        ) else {
            return Ok(());
        };
        let checked = format!(
            "(the reference is checked every {} s against the strokes before the run)",
            REFERENCE_CHECK_STEP
        );
        match exit.t {
            None => {
                let place = self.places.start.clone().unwrap_or(Place {
                    key: "start".into(),
                    line: 1,
                });
                Err(self.error_at(
                    &place,
                    format!("{exit}: a controller starts there at rest (default: the home pose)"),
                ))
            }
            Some(t) => {
                let place = self
                    .places
                    .reference
                    .iter()
                    .find(|(tk, _)| t <= *tk)
                    .or(self.places.reference.last())
                    .map_or(
                        Place {
                            key: "reference".into(),
                            line: 1,
                        },
                        |(_, p)| p.clone(),
                    );
                Err(self.error_at(&place, format!("{exit} {checked}")))
            }
        }
    }

    /// Check that the outputs the run names can be written under the folder `out` before
    /// running: each file's folder exists or can be created (its nearest existing ancestor
    /// is a folder, writable), and the file is not a folder. `Err` names the key
    /// (`output.log`, …) and its line.
    pub fn check_outputs(&self, out: &Path) -> Result<(), FileError> {
        let o = &self.outputs;
        for (k, (key, path)) in [
            ("log", &o.log),
            ("picture", &o.picture),
            ("summary", &o.summary),
        ]
        .into_iter()
        .enumerate()
        {
            let Some(path) = path else { continue };
            let place = self.places.outputs[k].clone().unwrap_or(Place {
                key: format!("output.{key}"),
                line: 1,
            });
            let full = out.join(path);
            if let Err(why) = writable(&full) {
                return Err(
                    self.error_at(&place, format!("cannot write {}: {why}", full.display()))
                );
            }
        }
        Ok(())
    }

    /// The duration of the run (s).
    pub fn duration(&self) -> f64 {
        match &self.law {
            RunLaw::Clik(s) => s.duration,
            RunLaw::Controller { simulation, .. } => simulation.duration,
        }
    }

    /// Run it: CLIK ([`crate::clik()`]) or the controller against the plant
    /// ([`simulate_controller`]), as a [`ScenarioResult`] (the same type as the report's
    /// scenarios), after [`RunFile::check`]. A run that stops early (a singularity, a stroke
    /// left) is a result whose `outcome` says why; `Err` for a reference that leaves the
    /// strokes (`check`'s error, with its key and line) and for settings the solvers reject.
    pub fn run(&self) -> Result<ScenarioResult, ScenarioError> {
        self.check().map_err(|e| ScenarioError(e.to_string()))?;
        let robot = &self.robot;
        match &self.law {
            RunLaw::Clik(settings) => {
                let run = clik(robot, &self.reference, settings)
                    .map_err(|e| ScenarioError(e.to_string()))?;
                Ok(clik_result(&self.name, robot, run))
            }
            RunLaw::Controller {
                kind,
                gains,
                feedforward,
                limits,
                model,
                simulation,
                start,
                start_velocity,
            } => {
                let model = model.clone().unwrap_or_else(|| robot.clone());
                let reference = &self.reference;
                let gains = *gains;
                let controller = match (kind, limits) {
                    (ControllerKind::JointComputedTorque, _) => {
                        Controller::Joint(JointComputedTorque {
                            model,
                            reference,
                            gains,
                        })
                    }
                    (ControllerKind::OperationalComputedTorque, None) => {
                        Controller::Operational(OperationalComputedTorque {
                            model,
                            reference,
                            gains,
                        })
                    }
                    (ControllerKind::OperationalComputedTorque, Some(l)) => {
                        Controller::Limited(LimitedOperational::new(
                            OperationalComputedTorque {
                                model,
                                reference,
                                gains,
                            },
                            *l,
                        ))
                    }
                    (ControllerKind::PdGravity, _) => Controller::PdGravity(PdGravity {
                        model,
                        reference,
                        gains,
                        feedforward: *feedforward,
                    }),
                };
                let x0 = start.unwrap_or_else(|| robot.home_pose());
                let (sim, reports) =
                    simulate_controller(robot, &x0, start_velocity, controller, simulation);
                Ok(controller_result(
                    &self.name,
                    robot,
                    &self.reference,
                    sim,
                    reports,
                ))
            }
        }
    }
}

/// Whether a file can be written at `path`: `Err` says why not (it is a folder; a folder on
/// its way is a file; the nearest existing folder is not writable).
fn writable(path: &Path) -> Result<(), String> {
    if path.is_dir() {
        return Err("it is a folder".into());
    }
    let mut dir = path.parent();
    while let Some(d) = dir {
        let d = if d.as_os_str().is_empty() {
            Path::new(".")
        } else {
            d
        };
        match std::fs::metadata(d) {
            Ok(m) if m.is_dir() => {
                return if m.permissions().readonly() {
                    Err(format!("the folder {} is read-only", d.display()))
                } else {
                    Ok(())
                };
            }
            Ok(_) => return Err(format!("{} is a file, not a folder", d.display())),
            Err(_) => dir = d.parent(),
        }
    }
    Ok(())
}
