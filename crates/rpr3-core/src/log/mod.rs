//! MCAP logs of a run that open ready in Foxglove (cargo feature `mcap`, on by default).
//!
//! A [`Logger`] takes a run step by step ([`Logger::log_step`], or [`Logger::observe`] as the
//! observer of [`crate::simulate::simulate_observed`]) or whole ([`Logger::log_run`],
//! [`write_log`] for a [`Trajectory`](crate::Trajectory), a [`ClikRun`](crate::ClikRun), a
//! [`ScenarioResult`](crate::scenario::ScenarioResult) or a failed simulation); [`read_log`]
//! gives the signals back; [`repair_log`] makes a log cut short by a crash whole and indexed
//! again. With the `live` feature a `LiveServer` serves the same messages to Foxglove while the
//! run goes (module `live`).
//!
//! The files: `channels` (the table of every topic: its schema and encoding), `settings`,
//! `error`, `step` (one step and what the geometry derives from it), `record` (the runs written
//! whole), `logger`, `scene` (the 3D drawing), `signals` (the JSON signals and their schemas),
//! `write` (the MCAP writer thread), `read`, `repair`, `live`.
//!
//! # What a log holds
//!
//! | topic | schema (encoding) | what |
//! |---|---|---|
//! | `/tf` | `foxglove.FrameTransforms` (protobuf) | `world → base` and `base → platform`, at the scene rate |
//! | `/scene/base` | `foxglove.SceneUpdate` (protobuf) | the fixed base (entity `base`: triangle, joints, labels), once, right after the first `/tf` |
//! | `/scene/mechanism` | `foxglove.SceneUpdate` (protobuf) | at the scene rate: `leg1`…`leg3` (the cylinder from the base joint `B_i`, never reaching the platform joint, and the piston sliding out of it to the platform joint; the cylinder red outside the stroke), `platform` (amber near a singularity), `reference` (the reference platform's outline while the run has one; a deletion of it in every update it has none) |
//! | `/rpr/events` | `foxglove.Log` (protobuf) | entering and leaving a near-singular region, a leg leaving and re-entering its stroke, force limits becoming active and inactive, a non-finite value, the outcome |
//! | `/rpr/platform` | `rpr3.Platform` (JSON) | `t` (s), `pose{x,y,phi}`, `velocity`, `acceleration` |
//! | `/rpr/reference` | `rpr3.Reference` (JSON) | `pose{x,y,phi}` (x_d), `legs[3]` (q_d) |
//! | `/rpr/legs` | `rpr3.Legs` (JSON) | `length[3]`, `rate[3]`, `force[3]`, `base_angle[3]`, `platform_angle[3]`, `reaction[3]{x,y}` |
//! | `/rpr/error` | `rpr3.Error` (JSON) | `pose{x,y,phi}` (x_d − x), `joint[3]` (q_d − q), `norm` |
//! | `/rpr/jacobian` | `rpr3.Jacobian` (JSON) | `det`, `conditioning` |
//! | `/rpr/dynamics` | `rpr3.Dynamics` (JSON) | `kinetic_energy`, `potential_energy`, `closure_residual` |
//! | `/rpr/limits` | `rpr3.Limits` (JSON) | `unconstrained[3]`, `force_active[3]`, `stroke_active[3]`, `stroke_infeasible` |
//!
//! The signals and events are written at every step; the mechanism (`/tf`,
//! `/scene/mechanism`) at [`LogSettings::scene_rate`] (default 60 Hz of run time, the rate
//! Foxglove draws at, plus every step where the drawing changes state and the last step;
//! `None`: every step). A signal topic is written only for the steps that have some of its
//! fields (a CLIK run has no forces). Plot paths in Foxglove read like `/rpr/legs.length[0]` or
//! `/rpr/error.pose.phi`. Each JSON channel carries its JSON Schema. JSON has no NaN nor
//! infinity: a non-finite value is left out of its message, its key listed in the message's
//! `nonfinite` array, and a warning logged on `/rpr/events` the first time.
//!
//! # One clock, two units
//!
//! The log time, the publish time and every `foxglove.*` message's timestamp are the
//! simulation time (nanoseconds from t = 0, so Foxglove shows the run starting at 1970-01-01
//! 00:00:00); `/rpr/platform.t` holds it in seconds. The
//! signals keep the model's units (the report's lengths, radians, seconds). Foxglove draws in
//! metres: the 3D scene is the model × [`LogSettings::metres_per_unit`] metres per unit (default
//! 0.01, the report's units read as centimetres: the reference design's base is 1 m wide), with
//! the `world` frame's origin at the base anchors' centroid so that a camera aimed at the
//! origin frames the mechanism.
//!
//! # Crash safety
//!
//! Messages go into compressed chunks ([`LogSettings::compression`]: zstd by default, lz4 or
//! none) of about [`LogSettings::chunk_size`]
//! bytes (before compression) that end between two steps; each finished chunk is written to
//! the file at once, with its message indexes. The encoding happens on the caller's thread,
//! the MCAP writing and compression on a writer thread of the logger. A normal end
//! ([`Logger::finish`], or dropping the logger) writes the summary: statistics, schemas,
//! channels, chunk and metadata indexes, and the footer. A process killed half-way leaves a
//! file whose finished chunks — whole steps — a linear reader recovers ([`read_log`] does, and
//! says so in [`LogData::complete`]); [`repair_log`] rewrites them into a complete, indexed file
//! that a seeking reader (Foxglove's) opens. Any file — cut at any byte, damaged, empty, of
//! another producer — gives the readable part or a typed error: records (inside chunks too) are
//! read only up to 64 MiB, and a chunk's declared size is checked before it is decompressed.
//!
//! ```
//! use rpr3_core::log::{LogSettings, Logger, read_log};
//! use rpr3_core::simulate::simulate_observed;
//! use rpr3_core::{ForceError, Pose, Robot, SimulationSettings, Vec3};
//!
//! let robot = Robot::reference();
//! let path = std::env::temp_dir().join(format!("rpr3-doc-{}.mcap", std::process::id()));
//! let mut log = Logger::create(&path, &robot, &LogSettings::default())?;
//! let settings = SimulationSettings { duration: 0.2, ..Default::default() };
//! let push = |_t: f64, _x: &Pose, _v: &Vec3| Ok::<_, ForceError>(Vec3::new(1.0, -0.5, 0.2));
//! let tr = simulate_observed(&robot, &robot.home_pose(), &Vec3::zeros(), push, &settings,
//!                            &mut |tr| log.observe(tr).map_err(|e| e.to_string())).unwrap();
//! let stats = log.finish()?;
//! assert_eq!(stats.steps, tr.len());
//!
//! let back = read_log(&path)?;
//! assert!(back.complete);
//! assert_eq!(back.t(), &tr.t[..]);
//! assert_eq!(back.vec3("leg_lengths").unwrap(), tr.leg_lengths);   // bit for bit
//! std::fs::remove_file(&path).ok();
//! # Ok::<(), rpr3_core::log::LogError>(())
//! ```

mod channels;
mod error;
#[cfg(feature = "live")]
pub mod live;
mod logger;
mod read;
mod record;
mod repair;
mod scene;
mod settings;
mod signals;
mod step;
mod write;

pub use error::LogError;
#[cfg(feature = "live")]
pub use live::{LiveServer, LiveSettings};
pub use logger::{LogStats, Logger, write_log};
pub use read::{EventLevel, LogData, LogEvent, Signal, read_log, read_log_bytes};
pub use record::{RunRecord, check_geometry};
pub use repair::{RepairReport, repair_log};
pub use settings::{Compression, LogSettings};
pub use step::Step;

#[cfg(test)]
mod tests;
