//! The logger: a run step by step into an MCAP file (and to a live view), the events it
//! derives, the summary at the end.

use super::channels::{CHANNELS, EVENTS, SCENE_BASE, SCENE_MECHANISM, TF, describe, signal_topics};
use super::step::Derived;
use super::{
    Compression, EventLevel, LogError, LogSettings, RunRecord, Step, scene, signals, write,
};
use crate::math::Vec2;
use crate::robot::Robot;
use crate::simulate::Trajectory;
use crate::state::State;
use foxglove::messages::{Log, Timestamp, log::Level};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

/// What a finished log holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogStats {
    /// Steps logged.
    pub steps: usize,
    /// Messages written, all topics.
    pub messages: u64,
    /// File size, bytes.
    pub bytes: u64,
}

/// Where the run was at the last step, for the events (entering and leaving states).
#[derive(Default)]
struct EventState {
    near_singular: bool,
    outside: [bool; 3],
    force_limited: bool,
    /// `topic.key` already reported non-finite, and whether an undrawable pose was.
    nonfinite: Vec<String>,
    undrawable: bool,
}

fn timestamp(ns: u64) -> Timestamp {
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

/// A step whose drawing the scene rate skipped: what it takes to draw it (the last step of a
/// run is drawn when the log is finished, so that the scene ends where the run does).
#[derive(Clone, Copy)]
struct SkippedScene {
    ns: u64,
    pose: crate::math::Pose,
    stage: State,
    outside: [bool; 3],
    near: bool,
    reference: Option<crate::math::Pose>,
}

/// The scene rate's bookkeeping: the period of the last step drawn and what it showed.
#[derive(Default)]
struct SceneClock {
    /// `floor(t · rate)` of the last step drawn.
    period: Option<u64>,
    /// The last drawing's `(outside, near, reference shown)`.
    shown: Option<([bool; 3], bool, bool)>,
    skipped: Option<SkippedScene>,
}

impl SceneClock {
    /// Whether the step at `ns` is drawn at `rate` (`None`: every step) with what it shows.
    fn due(&mut self, ns: u64, rate: Option<f64>, shows: ([bool; 3], bool, bool)) -> bool {
        let period = rate.map(|r| (ns as f64 * 1e-9 * r).floor() as u64);
        let due = rate.is_none() || self.period != period || self.shown != Some(shows);
        if due {
            self.period = period;
            self.shown = Some(shows);
        }
        due
    }
}

fn encode(buf: &mut Vec<u8>, msg: &impl prost::Message) {
    buf.clear();
    msg.encode(buf).expect("a Vec grows as needed");
}

/// Writes a run into an MCAP file step by step (see the [module docs](crate::log)).
pub struct Logger<W: Write + Seek + Send + 'static = BufWriter<File>> {
    out: Outputs<W>,
    robot: Robot,
    settings: LogSettings,
    scene: scene::Scene,
    base_logged: bool,
    scene_clock: SceneClock,
    proto: Vec<u8>,
    json: Vec<u8>,
    flagged: Vec<&'static str>,
    last_ns: Option<u64>,
    last_t: f64,
    steps: usize,
    events: EventState,
    outcome: Option<(String, bool)>,
}

impl<W: Write + Seek + Send + 'static> std::fmt::Debug for Logger<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Logger")
            .field("steps", &self.steps)
            .field("messages", &self.out.messages)
            .field("file", &self.out.file.is_some())
            .field("settings", &self.settings)
            .finish()
    }
}

impl Logger<BufWriter<File>> {
    /// Create (or truncate) the file at `path` and start a log of `robot`.
    pub fn create(
        path: impl AsRef<Path>,
        robot: &Robot,
        settings: &LogSettings,
    ) -> Result<Self, LogError> {
        settings.check()?;
        let file = File::create(path)?;
        Self::new(BufWriter::with_capacity(1 << 16, file), robot, settings)
    }
}

impl Logger<BufWriter<File>> {
    /// A logger without a file that serves the run live through `server`: the same messages
    /// as a log, none written.
    #[cfg(feature = "live")]
    pub fn live(
        server: super::live::LiveServer,
        robot: &Robot,
        settings: &LogSettings,
    ) -> Result<Self, LogError> {
        settings.check()?;
        Ok(Self::with_outputs(None, robot, settings).with_live(server))
    }
}

/// Where the messages go: the file's writer thread, the live server.
struct Outputs<W: Write + Seek + Send + 'static> {
    file: Option<write::Sink<W>>,
    #[cfg(feature = "live")]
    live: Option<super::live::LiveServer>,
    /// Messages handed over.
    messages: u64,
}

impl<W: Write + Seek + Send + 'static> Outputs<W> {
    fn push(&mut self, c: usize, ns: u64, data: &[u8]) -> Result<(), LogError> {
        self.messages += 1;
        #[cfg(feature = "live")]
        if let Some(l) = &mut self.live {
            l.publish(c, ns, data);
        }
        match &mut self.file {
            Some(f) => f.push(c, ns, data),
            None => Ok(()),
        }
    }

    fn end_step(&mut self, _ns: u64) -> Result<(), LogError> {
        if let Some(f) = &mut self.file {
            f.end_step()?;
        }
        #[cfg(feature = "live")]
        if let Some(l) = &mut self.live {
            l.end_step(_ns);
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<(), LogError> {
        match &mut self.file {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }

    fn finish(&mut self, metadata: mcap::records::Metadata) -> Result<Option<(W, u64)>, LogError> {
        match &mut self.file {
            Some(f) => f.finish(metadata).map(Some),
            None => Ok(None),
        }
    }
}

impl<W: Write + Seek + Send + 'static> Logger<W> {
    /// Start a log of `robot` into `writer` (any seekable byte sink).
    pub fn new(writer: W, robot: &Robot, settings: &LogSettings) -> Result<Self, LogError> {
        settings.check()?;
        let compression = match settings.compression {
            Compression::Zstd => Some(mcap::Compression::Zstd),
            Compression::Lz4 => Some(mcap::Compression::Lz4),
            Compression::None => None,
        };
        let options = mcap::WriteOptions::new()
            .compression(compression)
            .compression_level(1)
            .compression_threads(0)
            .chunk_size(Some(settings.chunk_size.saturating_mul(8)))
            .library(format!(
                "rpr3-core {} ({})",
                env!("CARGO_PKG_VERSION"),
                mcap::LIBRARY_IDENTIFIER
            ));
        let mut mcap = options.create(writer)?;
        mcap.write_metadata(&mcap::records::Metadata {
            name: "rpr3".into(),
            metadata: Self::describe_robot(robot, settings),
        })?;
        let file = write::Sink::start(mcap, settings.chunk_size, CHANNELS.len(), describe)?;
        Ok(Self::with_outputs(Some(file), robot, settings))
    }

    fn with_outputs(file: Option<write::Sink<W>>, robot: &Robot, settings: &LogSettings) -> Self {
        Self {
            out: Outputs {
                file,
                #[cfg(feature = "live")]
                live: None,
                messages: 0,
            },
            robot: robot.clone(),
            settings: *settings,
            scene: scene::Scene::new(robot, settings.metres_per_unit),
            base_logged: false,
            scene_clock: SceneClock::default(),
            proto: Vec::with_capacity(4096),
            json: Vec::with_capacity(1024),
            flagged: Vec::new(),
            last_ns: None,
            last_t: 0.0,
            steps: 0,
            events: EventState::default(),
            outcome: None,
        }
    }

    /// Serve the run live through `server` too (see [`super::live`]).
    #[cfg(feature = "live")]
    pub fn with_live(mut self, server: super::live::LiveServer) -> Self {
        self.out.live = Some(server);
        self
    }

    /// Serve the run live through `server` from the next step on, or stop serving (`None`);
    /// the server served until now is handed back.
    #[cfg(feature = "live")]
    pub fn set_live(
        &mut self,
        server: Option<super::live::LiveServer>,
    ) -> Option<super::live::LiveServer> {
        std::mem::replace(&mut self.out.live, server)
    }

    fn describe_robot(robot: &Robot, s: &LogSettings) -> BTreeMap<String, String> {
        let pts = |p: &[Vec2; 3]| {
            format!(
                "[{}]",
                p.iter()
                    .map(|v| format!("[{}, {}]", v.x, v.y))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        let mut m = BTreeMap::new();
        m.insert(
            "library".into(),
            format!("rpr3-core {}", env!("CARGO_PKG_VERSION")),
        );
        m.insert("metres_per_unit".into(), s.metres_per_unit.to_string());
        m.insert("units".into(), "signals in model units (the report's lengths, rad, s); the 3D scene in metres = model units x metres_per_unit".into());
        m.insert(
            "frames".into(),
            "world -> base -> platform (world origin at the base anchors' centroid)".into(),
        );
        m.insert("base".into(), pts(robot.base()));
        m.insert("platform".into(), pts(robot.platform()));
        m.insert(
            "strokes".into(),
            format!(
                "[{}]",
                robot
                    .strokes()
                    .iter()
                    .map(|s| format!("[{}, {}]", s.min, s.max))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        );
        m.insert(
            "legs".into(),
            format!(
                "[{}]",
                robot
                    .legs()
                    .iter()
                    .map(|l| format!("[{}, {}]", l.cylinder_length, l.piston_length))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        );
        m.insert(
            "platform_radius".into(),
            robot.platform_radius().to_string(),
        );
        m
    }

    /// The robot drawn.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }
    /// Steps logged so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    fn time(&mut self, t: f64) -> Result<u64, LogError> {
        let bad = |reason: String| Err(LogError::Time { t, reason });
        if !t.is_finite() || t < 0.0 {
            return bad("must be finite and >= 0".into());
        }
        let ns = (t * 1e9).round();
        if ns >= u32::MAX as f64 * 1e9 {
            return bad("is beyond the timestamp range (136 years)".into());
        }
        let ns = ns as u64;
        if let Some(last) = self.last_ns {
            if ns < last {
                return bad(format!(
                    "is earlier than the step before (t = {})",
                    self.last_t
                ));
            }
        }
        self.last_ns = Some(ns);
        self.last_t = t;
        Ok(ns)
    }

    /// Log one step: the frames and the mechanism, every signal the step has, the events.
    /// The geometry the step lacks comes from one [`Robot::state`] at its pose; a producer that
    /// has the stage gives it to [`Self::log_step_with_state`] instead.
    pub fn log_step(&mut self, step: &Step) -> Result<(), LogError> {
        self.log_step_staged(step, None)
    }

    /// [`Self::log_step`] with the producer's per-state stage at the step's pose (what
    /// [`Robot::state`] gave it): the logger reads the mechanism, `J_A` and what the step lacks
    /// of the lengths and angles from it instead of computing them. The log is the same as
    /// [`Self::log_step`]'s, byte for byte. A stage at another pose is not used.
    pub fn log_step_with_state(&mut self, step: &Step, state: &State) -> Result<(), LogError> {
        self.log_step_staged(step, Some(state))
    }

    fn log_step_staged(&mut self, step: &Step, stage: Option<&State>) -> Result<(), LogError> {
        let ns = self.time(step.t)?;
        let d = Derived::new(&self.robot, step, stage);
        let outside: [bool; 3] = match d.q {
            Some(q) => std::array::from_fn(|i| !self.robot.strokes()[i].contains(q[i])),
            None => [false; 3],
        };
        let threshold = self.settings.singularity_threshold;
        let near = d.conditioning.map(|c| c < threshold);
        if self.settings.scene {
            match &d.stage {
                Ok(stage) => {
                    let near = near.unwrap_or(false);
                    let shown =
                        matches!(step.reference, Some(r) if r.iter().all(|v| v.is_finite()));
                    let skipped = SkippedScene {
                        ns,
                        pose: step.pose,
                        stage: *stage,
                        outside,
                        near,
                        reference: step.reference,
                    };
                    if self
                        .scene_clock
                        .due(ns, self.settings.scene_rate, (outside, near, shown))
                    {
                        self.scene_clock.skipped = None;
                        self.draw(&skipped)?;
                    } else {
                        self.scene_clock.skipped = Some(skipped);
                    }
                }
                Err(e) if !self.events.undrawable => {
                    self.events.undrawable = true;
                    let why = e.to_string();
                    self.event_at(ns, EventLevel::Warning, &format!("the pose cannot be drawn from t = {} s ({why}); the scene waits for a valid pose", step.t))?;
                }
                Err(_) => {}
            }
        }
        for (c, name, topic) in signal_topics() {
            if !signals::write_message(&mut self.json, topic, |name| d.get(name), &mut self.flagged)
            {
                continue;
            }
            self.out.push(c, ns, &self.json)?;
            for i in 0..self.flagged.len() {
                let key = format!("{name}.{}", self.flagged[i]);
                if !self.events.nonfinite.contains(&key) {
                    let msg = format!(
                        "{key} is not finite at t = {} s: left out of the message and listed in its `nonfinite`",
                        step.t
                    );
                    self.events.nonfinite.push(key);
                    self.event_at(ns, EventLevel::Warning, &msg)?;
                }
            }
        }
        // Events: entering and leaving states.
        if let Some(c) = d.conditioning {
            if !self.events.near_singular && c < threshold {
                self.events.near_singular = true;
                let det = d.det.unwrap_or(f64::NAN);
                self.event_at(ns, EventLevel::Warning, &format!("near a singularity: conditioning {c:.3e} < {threshold} (det J_A = {det:.3e})"))?;
            } else if self.events.near_singular && c > 1.25 * threshold {
                self.events.near_singular = false;
                self.event_at(
                    ns,
                    EventLevel::Info,
                    &format!("away from the singularity: conditioning {c:.3}"),
                )?;
            }
        }
        if let Some(q) = d.q {
            for i in 0..3 {
                let st = self.robot.strokes()[i];
                if outside[i] != self.events.outside[i] && q[i].is_finite() {
                    self.events.outside[i] = outside[i];
                    if outside[i] {
                        self.event_at(ns, EventLevel::Warning, &format!("leaving the workspace: leg {} length {:.4} outside its stroke [{}, {}]", i + 1, q[i], st.min, st.max))?;
                    } else {
                        self.event_at(
                            ns,
                            EventLevel::Info,
                            &format!("leg {} back inside its stroke (length {:.4})", i + 1, q[i]),
                        )?;
                    }
                }
            }
        }
        if let Some(l) = &step.limits {
            let active = l.force_active.iter().any(|&a| a);
            if active != self.events.force_limited {
                self.events.force_limited = active;
                if active {
                    let which: Vec<String> = (0..3)
                        .filter(|&i| l.force_active[i])
                        .map(|i| (i + 1).to_string())
                        .collect();
                    let msg = format!(
                        "force limit active on actuator {}: unconstrained ({:.1}, {:.1}, {:.1}), applied ({:.1}, {:.1}, {:.1})",
                        which.join(", "),
                        l.unconstrained[0],
                        l.unconstrained[1],
                        l.unconstrained[2],
                        l.applied[0],
                        l.applied[1],
                        l.applied[2]
                    );
                    self.event_at(ns, EventLevel::Warning, &msg)?;
                } else {
                    self.event_at(ns, EventLevel::Info, "force limits inactive")?;
                }
            }
        }
        self.out.end_step(ns)?;
        self.steps += 1;
        Ok(())
    }

    /// Draw the mechanism: `/tf`, the base the first time, `/scene/mechanism`.
    fn draw(&mut self, s: &SkippedScene) -> Result<(), LogError> {
        let (ns, ts) = (s.ns, timestamp(s.ns));
        self.scene.set_pose(ts, &s.pose);
        encode(&mut self.proto, self.scene.tf());
        self.out.push(TF, ns, &self.proto)?;
        if !self.base_logged {
            encode(&mut self.proto, self.scene.base(ts));
            self.out.push(SCENE_BASE, ns, &self.proto)?;
            self.base_logged = true;
        }
        self.scene.set_mechanism(
            ts,
            &s.stage,
            &self.robot,
            s.outside,
            s.near,
            s.reference.as_ref(),
        );
        encode(&mut self.proto, self.scene.mechanism());
        self.out.push(SCENE_MECHANISM, ns, &self.proto)
    }

    fn event_at(&mut self, ns: u64, level: EventLevel, message: &str) -> Result<(), LogError> {
        let level = match level {
            EventLevel::Debug => Level::Debug,
            EventLevel::Info => Level::Info,
            EventLevel::Warning => Level::Warning,
            EventLevel::Error => Level::Error,
        };
        let msg = Log {
            timestamp: Some(timestamp(ns)),
            level: level as i32,
            message: message.into(),
            name: "rpr3".into(),
            file: String::new(),
            line: 0,
        };
        encode(&mut self.proto, &msg);
        self.out.push(EVENTS, ns, &self.proto)
    }

    /// Log an event (a `foxglove.Log` on `/rpr/events`) at time `t` (not earlier than the
    /// last step).
    pub fn event(&mut self, t: f64, level: EventLevel, message: &str) -> Result<(), LogError> {
        let ns = self.time(t)?;
        self.event_at(ns, level, message)
    }

    /// Record how the run ended: an event at the last step's time (info for a normal end,
    /// error otherwise) and the `outcome` of the `rpr3.run` metadata.
    pub fn log_outcome(&mut self, message: &str, normal: bool) -> Result<(), LogError> {
        let ns = self.last_ns.unwrap_or(0);
        self.event_at(
            ns,
            if normal {
                EventLevel::Info
            } else {
                EventLevel::Error
            },
            message,
        )?;
        self.outcome = Some((message.to_string(), normal));
        Ok(())
    }

    /// Log the last sample of a growing trajectory: the observer of
    /// [`crate::simulate::simulate_observed`].
    pub fn observe(&mut self, trajectory: &Trajectory) -> Result<(), LogError> {
        match trajectory.len() {
            0 => Ok(()),
            n => self.log_step(&trajectory.step(n - 1)),
        }
    }

    /// [`Self::observe`] with the simulation's per-state stage at the last sample (see
    /// [`Self::log_step_with_state`]).
    pub fn observe_with_state(
        &mut self,
        trajectory: &Trajectory,
        state: &State,
    ) -> Result<(), LogError> {
        match trajectory.len() {
            0 => Ok(()),
            n => self.log_step_with_state(&trajectory.step(n - 1), state),
        }
    }

    /// Log every step of a run, then its outcome.
    pub fn log_run<R: RunRecord + ?Sized>(&mut self, run: &R) -> Result<(), LogError> {
        for k in 0..run.steps() {
            self.log_step(&run.step(k))?;
        }
        if let Some((msg, normal)) = run.outcome() {
            self.log_outcome(&msg, normal)?;
        }
        Ok(())
    }

    /// Write what is queued, finish the current chunk and flush it to the writer; wait until it
    /// is done (chunks are also finished as they fill up).
    pub fn flush(&mut self) -> Result<(), LogError> {
        self.out.flush()
    }

    /// Write the run's metadata, the summary (statistics, schemas, channels, indexes) and the
    /// footer; flush. Returns what the log holds.
    pub fn finish(self) -> Result<LogStats, LogError> {
        self.finish_outputs().map(|(_, stats)| stats)
    }

    /// [`Self::finish`], handing back the writer too (e.g. the bytes of an in-memory log).
    ///
    /// A live-only logger (`Logger::live`, feature `live`) has no writer: that is an error here, use
    /// [`Self::finish`].
    pub fn finish_into_inner(self) -> Result<(W, LogStats), LogError> {
        match self.finish_outputs()? {
            (Some((w, bytes)), mut stats) => {
                stats.bytes = bytes;
                Ok((w, stats))
            }
            (None, _) => Err(LogError::Mcap("a live-only log has no writer".into())),
        }
    }

    fn finish_outputs(mut self) -> Result<(Option<(W, u64)>, LogStats), LogError> {
        // The last step, if the scene rate skipped it: the scene ends where the run does.
        if let Some(last) = self.scene_clock.skipped.take() {
            self.draw(&last)?;
            self.out.end_step(last.ns)?;
        }
        let mut run = BTreeMap::new();
        run.insert("steps".to_string(), self.steps.to_string());
        run.insert("t_end".to_string(), self.last_t.to_string());
        if let Some((msg, normal)) = &self.outcome {
            run.insert("outcome".to_string(), msg.clone());
            run.insert("normal_end".to_string(), normal.to_string());
        }
        let inner = self.out.finish(mcap::records::Metadata {
            name: "rpr3.run".into(),
            metadata: run,
        })?;
        let bytes = inner.as_ref().map(|(_, b)| *b).unwrap_or(0);
        Ok((
            inner,
            LogStats {
                steps: self.steps,
                messages: self.out.messages,
                bytes,
            },
        ))
    }
}

/// Write a whole run into a new log at `path`.
///
/// ```
/// use rpr3_core::{ClikSettings, Robot, clik, reference::report, log::{LogSettings, read_log, write_log}};
/// let robot = Robot::reference();
/// let run = clik(&robot, &report::test1(), &ClikSettings { duration: 1.0, ..Default::default() }).unwrap();
/// let path = std::env::temp_dir().join(format!("rpr3-doc-clik-{}.mcap", std::process::id()));
/// let stats = write_log(&path, &robot, &run, &LogSettings::default())?;
/// assert_eq!(stats.steps, 1001);
/// let back = read_log(&path)?;
/// assert_eq!(back.vec3("pose_error").unwrap(), run.pose_error);
/// assert_eq!(back.events.last().unwrap().message, "completed");
/// std::fs::remove_file(&path).ok();
/// # Ok::<(), rpr3_core::log::LogError>(())
/// ```
pub fn write_log<R: RunRecord + ?Sized>(
    path: impl AsRef<Path>,
    robot: &Robot,
    run: &R,
    settings: &LogSettings,
) -> Result<LogStats, LogError> {
    let mut log = Logger::create(path, robot, settings)?;
    log.log_run(run)?;
    log.finish()
}
