//! The log module's tests: every log written here is read back by the mcap crate's readers
//! (summary, statistics, chunk and message indexes, CRCs) and by [`read_log`], its clocks and
//! frames checked, its signals compared bit for bit with the run in memory.

use super::*;
use crate::clik::ClikOutcome;
use crate::clik::{ClikLaw, ClikSettings, clik};
use crate::math::{Pose, Vec2, Vec3};
use crate::reference::report;
use crate::robot::Robot;
use crate::scenario::{ScenarioOptions, run_scenario};
use crate::simulate::Trajectory;
use crate::simulate::{ForceError, Form, SimulationSettings, simulate, simulate_observed};
use foxglove::messages::Timestamp;
use foxglove::messages::{FrameTransforms, Log, SceneUpdate};
use prost::Message as _;
use std::collections::{HashMap, HashSet};
use std::io::Cursor;

fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("rpr3-log-test-{}-{name}.mcap", std::process::id()))
}

/// docs/model.md §8's test 2: operational-space computed torque along the track, at 1 kHz with a
/// zero-order hold — a run with every signal moving.
pub(crate) fn tracking_run(duration: f64) -> Trajectory {
    use crate::control::{Gains, OperationalComputedTorque};
    let robot = Robot::reference();
    let c = OperationalComputedTorque {
        model: robot.clone(),
        reference: report::control_test2(&robot.home_pose()),
        gains: Gains::default(),
    };
    let s = SimulationSettings {
        duration,
        force_sampling: crate::ForceSampling::ZeroOrderHold,
        ..Default::default()
    };
    simulate(
        &robot,
        &robot.home_pose(),
        &Vec3::zeros(),
        |t: f64, x: &Pose, v: &Vec3| Ok(c.control(t, x, v)?),
        &s,
    )
    .unwrap()
}

fn push(t: f64, _x: &Pose, _v: &Vec3) -> Result<Vec3, ForceError> {
    Ok(Vec3::new(2.0 * (3.0 * t).sin(), -1.0, 0.5 * (t).cos()))
}

fn log_to_vec<R: RunRecord + ?Sized>(robot: &Robot, run: &R, settings: &LogSettings) -> Vec<u8> {
    let mut log = Logger::new(Cursor::new(Vec::new()), robot, settings).unwrap();
    log.log_run(run).unwrap();
    let (cursor, stats) = log.finish_into_inner().unwrap();
    assert_eq!(stats.steps, run.steps());
    let bytes = cursor.into_inner();
    assert_eq!(bytes.len() as u64, stats.bytes);
    bytes
}

/// Everything a real reader checks: structure, CRCs, indexes, one clock, timestamps, frames.
/// Returns the messages per topic.
fn check_structure(bytes: &[u8]) -> HashMap<String, usize> {
    let summary = mcap::Summary::read(bytes).unwrap().expect("a summary");
    let stats = summary.stats.clone().expect("statistics");
    assert!(stats.chunk_count as usize == summary.chunk_indexes.len() && stats.chunk_count > 0);
    assert_eq!(
        stats.metadata_count as usize,
        summary.metadata_indexes.len()
    );
    // Chunk by chunk through the indexes; every message's index entry matches it.
    let mut indexed = 0u64;
    for ci in &summary.chunk_indexes {
        let idx = summary.read_message_indexes(bytes, ci).unwrap();
        let n: usize = idx.values().map(|v| v.len()).sum();
        let msgs: Vec<_> = summary
            .stream_chunk(bytes, ci)
            .unwrap()
            .map(|m| m.unwrap())
            .collect();
        assert_eq!(n, msgs.len());
        for m in &msgs {
            assert!(m.log_time >= ci.message_start_time && m.log_time <= ci.message_end_time);
        }
        indexed += n as u64;
    }
    assert_eq!(indexed, stats.message_count);
    // Linearly, chunk CRCs validated: the clock, the sequences, the timestamps inside.
    let mut per_topic: HashMap<String, usize> = HashMap::new();
    let mut seq: HashMap<u16, u32> = HashMap::new();
    let mut frames: HashSet<String> = HashSet::from(["world".to_string()]);
    let mut last = 0u64;
    let opts = mcap::read::Options::ValidateChunkCrcs.into();
    for m in mcap::MessageStream::new_with_options(bytes, opts).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.log_time, m.publish_time);
        assert!(m.log_time >= last, "messages are in time order");
        last = m.log_time;
        let s = seq.entry(m.channel.id).or_insert(0);
        assert_eq!(m.sequence, *s + 1);
        *s = m.sequence;
        let topic = m.channel.topic.clone();
        let ts = |t: Option<Timestamp>| t.expect("a timestamp").total_nanos();
        let connected = |frames: &HashSet<String>, f: &str| {
            assert!(
                frames.contains(f),
                "{topic}: frame {f} not yet connected to world"
            )
        };
        match topic.as_str() {
            "/tf" => {
                let tf = FrameTransforms::decode(&m.data[..]).unwrap();
                for t in tf.transforms {
                    assert_eq!(ts(t.timestamp), m.log_time);
                    assert!(
                        frames.contains(&t.parent_frame_id),
                        "{} before its parent",
                        t.child_frame_id
                    );
                    let q = t.rotation.unwrap();
                    assert!((q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z - 1.0).abs() < 1e-12);
                    frames.insert(t.child_frame_id);
                }
            }
            "/scene/base" | "/scene/mechanism" => {
                let u = SceneUpdate::decode(&m.data[..]).unwrap();
                for e in u.entities {
                    assert_eq!(ts(e.timestamp), m.log_time);
                    connected(&frames, &e.frame_id);
                    for c in &e.cylinders {
                        let q = c.pose.unwrap().orientation.unwrap();
                        assert!(
                            (q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z - 1.0).abs() < 1e-12
                        );
                        assert!(c.bottom_scale == 1.0 && c.top_scale == 1.0);
                    }
                }
            }
            "/rpr/events" => {
                let l = Log::decode(&m.data[..]).unwrap();
                assert_eq!(ts(l.timestamp), m.log_time);
            }
            t if t.starts_with("/rpr/") => {
                assert_eq!(m.channel.message_encoding, "json");
                let schema = m.channel.schema.as_ref().unwrap();
                assert_eq!(schema.encoding, "jsonschema");
                let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
                if let Some(t) = v.get("t") {
                    assert_eq!((t.as_f64().unwrap() * 1e9).round() as u64, m.log_time);
                }
            }
            other => panic!("unexpected topic {other}"),
        }
        *per_topic.entry(topic).or_insert(0) += 1;
    }
    assert_eq!(
        per_topic.values().sum::<usize>() as u64,
        stats.message_count
    );
    per_topic
}

/// A logger at `path` in chunks of `chunk_size` bytes that has written the first `steps` steps
/// of `run` and flushed them, still open.
fn flushed_after<R: RunRecord + ?Sized>(
    path: &std::path::Path,
    robot: &Robot,
    run: &R,
    chunk_size: u64,
    steps: usize,
) -> Logger {
    let settings = LogSettings {
        chunk_size,
        ..Default::default()
    };
    let mut log = Logger::create(path, robot, &settings).unwrap();
    for k in 0..steps {
        log.log_step(&run.step(k)).unwrap();
    }
    log.flush().unwrap();
    log
}

fn same(a: &[Vec3], b: &[Vec3]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| (0..3).all(|k| x[k].to_bits() == y[k].to_bits()))
}

#[test]
fn a_simulation_reads_back_bit_for_bit_in_every_form() {
    let robot = Robot::reference();
    for form in [Form::Minimal, Form::Kkt] {
        let s = SimulationSettings {
            duration: 1.0,
            form,
            ..Default::default()
        };
        let tr = simulate(
            &robot,
            &robot.home_pose(),
            &Vec3::new(1.0, -0.5, 0.1),
            push,
            &s,
        )
        .unwrap();
        let bytes = log_to_vec(
            &robot,
            &tr,
            &LogSettings {
                chunk_size: 64 << 10,
                scene_rate: None,
                ..Default::default()
            },
        );
        let topics = check_structure(&bytes);
        assert_eq!(topics["/tf"], tr.len());
        assert_eq!(topics["/scene/base"], 1);
        assert_eq!(topics["/rpr/legs"], tr.len());
        assert!(!topics.contains_key("/rpr/reference") && !topics.contains_key("/rpr/limits"));
        let back = read_log_bytes(&bytes).unwrap();
        assert!(back.complete && back.stopped.is_none());
        assert_eq!(back.len(), tr.len());
        assert!(
            back.t()
                .iter()
                .zip(&tr.t)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        for (name, v) in [
            ("pose", &tr.pose),
            ("velocity", &tr.velocity),
            ("acceleration", &tr.acceleration),
            ("leg_lengths", &tr.leg_lengths),
            ("leg_rates", &tr.leg_rates),
            ("base_angles", &tr.base_angles),
            ("platform_angles", &tr.platform_angles),
            ("force", &tr.force),
        ] {
            assert!(same(&back.vec3(name).unwrap(), v), "{form:?}: {name}");
        }
        for (name, v) in [
            ("det_jacobian", &tr.det_jacobian),
            ("kinetic_energy", &tr.kinetic_energy),
            ("potential_energy", &tr.potential_energy),
            ("closure_residual", &tr.closure_residual),
        ] {
            assert!(
                back.scalars(name)
                    .unwrap()
                    .iter()
                    .zip(v)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{name}"
            );
        }
        let r = back.get("reactions").unwrap();
        assert_eq!(r.width, 6);
        for (k, rk) in tr.reactions.iter().enumerate() {
            for (i, v) in rk.iter().enumerate() {
                assert_eq!((r.row(k)[2 * i], r.row(k)[2 * i + 1]), (v.x, v.y));
            }
        }
        let c = back.scalars("conditioning").unwrap();
        assert!(c.iter().all(|c| *c > 0.0 && *c <= 1.0));
        assert_eq!(back.metadata["rpr3"]["metres_per_unit"], "0.01");
        assert_eq!(back.metadata["rpr3.run"]["steps"], tr.len().to_string());
    }
}

#[test]
fn streaming_during_the_simulation_equals_logging_the_result() {
    let robot = Robot::reference();
    let s = SimulationSettings {
        duration: 0.5,
        ..Default::default()
    };
    let path = temp("stream");
    let mut log = Logger::create(&path, &robot, &LogSettings::default()).unwrap();
    let tr = simulate_observed(
        &robot,
        &robot.home_pose(),
        &Vec3::zeros(),
        push,
        &s,
        &mut |tr| log.observe(tr).map_err(|e| e.to_string()),
    )
    .unwrap();
    log.log_outcome("completed", true).unwrap();
    log.finish().unwrap();
    let streamed = std::fs::read(&path).unwrap();
    write_log(&path, &robot, &tr, &LogSettings::default()).unwrap();
    let whole = std::fs::read(&path).unwrap();
    std::fs::remove_file(&path).ok();
    assert_eq!(
        read_log_bytes(&streamed).unwrap(),
        read_log_bytes(&whole).unwrap()
    );
}

#[test]
fn clik_and_scenarios_log_their_references_errors_and_events() {
    let robot = Robot::reference();
    // CLIK test 3 at home: the inverse law meets the singularity.
    let run = clik(
        &robot,
        &report::clik_test3(robot.home_pose()[0], robot.home_pose()[1]),
        &ClikSettings {
            law: ClikLaw::Inverse,
            gain: crate::Mat3::identity() * 20.0,
            duration: 12.0,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(matches!(run.outcome, ClikOutcome::Singular { .. }));
    let bytes = log_to_vec(&robot, &run, &LogSettings::default());
    let topics = check_structure(&bytes);
    assert_eq!(topics["/rpr/reference"], run.t.len());
    assert!(!topics.contains_key("/rpr/dynamics"));
    let back = read_log_bytes(&bytes).unwrap();
    assert!(same(&back.vec3("pose").unwrap(), &run.estimate));
    assert!(same(&back.vec3("reference").unwrap(), &run.reference));
    assert!(same(&back.vec3("joint_error").unwrap(), &run.joint_error));
    assert!(same(&back.vec3("pose_error").unwrap(), &run.pose_error));
    assert!(back.vec3("force").is_none());
    let near = back
        .events
        .iter()
        .find(|e| e.message.starts_with("near a singularity"))
        .expect("a near-singularity event");
    assert_eq!(near.level, EventLevel::Warning);
    let end = back.events.last().unwrap();
    assert!(
        end.level == EventLevel::Error && end.message.starts_with("singular J_A"),
        "{end:?}"
    );
    assert!(near.t < end.t);
    // The force-limited scenario: limits and their events.
    let res = run_scenario(
        "control-operational-test2-limited",
        &robot,
        &ScenarioOptions {
            duration: Some(1.0),
            ..Default::default()
        },
    )
    .unwrap();
    let bytes = log_to_vec(&robot, &res, &LogSettings::default());
    check_structure(&bytes);
    let back = read_log_bytes(&bytes).unwrap();
    assert!(same(&back.vec3("force").unwrap(), &res.force));
    assert!(same(&back.vec3("leg_lengths").unwrap(), &res.leg_lengths));
    let active = back.get("force_active").unwrap();
    for (k, l) in res.limits.iter().enumerate() {
        assert_eq!(active.row(k), l.force_active.map(|a| a as u8 as f64));
    }
    assert!(
        back.events
            .iter()
            .any(|e| e.message.starts_with("force limit active"))
    );
    assert_eq!(back.events.last().unwrap().message, "completed");
}

#[test]
fn leaving_the_workspace_is_an_event_and_the_outcome() {
    let robot = Robot::reference();
    let s = SimulationSettings {
        duration: 10.0,
        ..Default::default()
    };
    let shove = |_t: f64, _x: &Pose, _v: &Vec3| Ok::<_, ForceError>(Vec3::new(50.0, -20.0, -20.0));
    let f = simulate(&robot, &robot.home_pose(), &Vec3::zeros(), shove, &s).unwrap_err();
    // Without the strokes enforced the same push runs on: the log marks the leg outside.
    let off = simulate(
        &robot,
        &robot.home_pose(),
        &Vec3::zeros(),
        shove,
        &SimulationSettings {
            enforce_strokes: false,
            duration: f.trajectory.t.last().unwrap() + 0.05,
            ..s
        },
    )
    .unwrap();
    let back = read_log_bytes(&log_to_vec(&robot, &off, &LogSettings::default())).unwrap();
    assert!(
        back.events.iter().any(|e| e.level == EventLevel::Warning
            && e.message.starts_with("leaving the workspace: leg"))
    );
    let back = read_log_bytes(&log_to_vec(&robot, &*f, &LogSettings::default())).unwrap();
    let end = back.events.last().unwrap();
    assert!(
        end.level == EventLevel::Error && end.message.starts_with("left the workspace"),
        "{end:?}"
    );
    assert_eq!(back.metadata["rpr3.run"]["normal_end"], "false");
}

#[test]
fn a_log_cut_short_gives_back_its_finished_chunks() {
    let robot = Robot::reference();
    let s = SimulationSettings {
        duration: 3.0,
        ..Default::default()
    };
    let tr = simulate(
        &robot,
        &robot.home_pose(),
        &Vec3::new(0.5, 0.2, 0.0),
        push,
        &s,
    )
    .unwrap();
    let path = temp("crash");
    let mut log = flushed_after(&path, &robot, &tr, 32 << 10, 2000);
    for k in 2000..2500 {
        log.log_step(&tr.step(k)).unwrap();
    }
    // A crash: no finish, no drop; what reached the file is what the chunks wrote.
    std::mem::forget(log);
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_file(&path).ok();
    assert!(mcap::Summary::read(&bytes).is_err() || mcap::Summary::read(&bytes).unwrap().is_none());
    let back = read_log_bytes(&bytes).unwrap();
    // Not complete; `stopped` names the damage only when the file ends inside a record (the
    // writer thread may also have stopped at a chunk boundary).
    assert!(!back.complete);
    let n = back.len();
    assert!((2000..2500).contains(&n), "{n} steps recovered");
    // Chunks end between steps: the last step read back is whole.
    assert!(
        back.vec3("force").unwrap()[n - 1]
            .iter()
            .all(|v| v.is_finite())
    );
    assert!(
        back.vec3("leg_lengths").unwrap()[n - 1]
            .iter()
            .all(|v| v.is_finite())
    );
    assert!(same(&back.vec3("pose").unwrap(), &tr.pose[..n]));
    assert!(same(&back.vec3("force").unwrap(), &tr.force[..n]));
    // Any prefix of the file is as good: the reader never fails on a truncated log.
    for cut in [
        8 + 1,
        bytes.len() / 3,
        bytes.len() / 2 + 17,
        bytes.len() - 1,
    ] {
        if let Ok(d) = read_log_bytes(&bytes[..cut]) {
            assert!(!d.complete && d.len() <= n);
        }
    }
}

#[test]
fn non_finite_values_are_flagged_not_written() {
    let robot = Robot::reference();
    let path = temp("nan");
    let mut log = Logger::create(&path, &robot, &LogSettings::default()).unwrap();
    let x = robot.home_pose();
    log.log_step(&Step {
        t: 0.0,
        pose: x,
        force: Some(Vec3::new(1.0, f64::NAN, 0.0)),
        ..Default::default()
    })
    .unwrap();
    log.log_step(&Step {
        t: 0.001,
        pose: Pose::new(f64::INFINITY, 0.0, 0.0),
        ..Default::default()
    })
    .unwrap();
    log.log_step(&Step {
        t: 0.002,
        pose: x,
        force: Some(Vec3::new(1.0, 2.0, 3.0)),
        ..Default::default()
    })
    .unwrap();
    log.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_file(&path).ok();
    check_structure(&bytes);
    let back = read_log_bytes(&bytes).unwrap();
    assert_eq!(back.len(), 3);
    let f = back.vec3("force").unwrap();
    assert!(f[0].iter().all(|v| v.is_nan()) && f[2] == Vec3::new(1.0, 2.0, 3.0));
    assert!(back.vec3("pose").unwrap()[1].iter().all(|v| v.is_nan()));
    let warnings: Vec<_> = back
        .events
        .iter()
        .filter(|e| e.level == EventLevel::Warning)
        .map(|e| e.message.as_str())
        .collect();
    assert!(
        warnings
            .iter()
            .any(|m| m.starts_with("/rpr/legs.force is not finite")),
        "{warnings:?}"
    );
    assert!(
        warnings
            .iter()
            .any(|m| m.starts_with("/rpr/platform.pose is not finite")),
        "{warnings:?}"
    );
    assert!(
        warnings
            .iter()
            .any(|m| m.starts_with("the pose cannot be drawn")),
        "{warnings:?}"
    );
}

#[test]
fn errors_are_typed() {
    let robot = Robot::reference();
    let path = temp("errors");
    for (s, setting) in [
        (
            LogSettings {
                metres_per_unit: 0.0,
                ..Default::default()
            },
            "metres_per_unit",
        ),
        (
            LogSettings {
                chunk_size: 10,
                ..Default::default()
            },
            "chunk_size",
        ),
        (
            LogSettings {
                singularity_threshold: f64::NAN,
                ..Default::default()
            },
            "singularity_threshold",
        ),
    ] {
        match Logger::create(&path, &robot, &s) {
            Err(LogError::InvalidSettings { setting: got, .. }) => assert_eq!(got, setting),
            other => panic!("{other:?}"),
        }
    }
    let mut log = Logger::create(&path, &robot, &LogSettings::default()).unwrap();
    let step = |t| Step {
        t,
        pose: robot.home_pose(),
        ..Default::default()
    };
    assert!(matches!(
        log.log_step(&step(-1.0)),
        Err(LogError::Time { .. })
    ));
    assert!(matches!(
        log.log_step(&step(f64::NAN)),
        Err(LogError::Time { .. })
    ));
    log.log_step(&step(1.0)).unwrap();
    assert!(matches!(
        log.log_step(&step(0.5)),
        Err(LogError::Time { .. })
    ));
    log.finish().unwrap();
    std::fs::write(&path, b"not an mcap file at all").unwrap();
    assert!(matches!(read_log(&path), Err(LogError::Format(_))));
    std::fs::remove_file(&path).ok();
    assert!(matches!(read_log(&path), Err(LogError::Io(_))));
    assert!(matches!(
        Logger::create("/nonexistent-dir/x.mcap", &robot, &LogSettings::default()),
        Err(LogError::Io(_))
    ));
    // An MCAP file from elsewhere is not an rpr3 log.
    let mut w = mcap::Writer::new(Cursor::new(Vec::new())).unwrap();
    w.finish().unwrap();
    let other = w.into_inner().into_inner();
    assert!(matches!(read_log_bytes(&other), Err(LogError::Format(_))));
}

#[test]
fn a_full_scale_log_is_small() {
    // 20 s at 1 kHz, every signal at every step (the time is benched): 8.3 MB with the
    // defaults (zstd, the scene at 60 Hz; the JSON signals are about 90 % of it), 49 MB every
    // step uncompressed. The first budget, with lz4 and the scene at every step, was 30 MB.
    let tr = tracking_run(20.0);
    let robot = Robot::reference();
    let path = temp("size");
    let stats = write_log(&path, &robot, &tr, &LogSettings::default()).unwrap();
    let full = write_log(&path, &robot, &tr, &LogSettings::full()).unwrap();
    std::fs::remove_file(&path).ok();
    assert_eq!((stats.steps, full.steps), (20_001, 20_001));
    eprintln!(
        "20 s log: {} bytes by default, {} in full",
        stats.bytes, full.bytes
    );
    assert!(stats.bytes < 10_000_000, "{} bytes", stats.bytes);
    assert!(
        stats.bytes * 5 < full.bytes,
        "{} of {} bytes",
        stats.bytes,
        full.bytes
    );
}

/// Every signal of `a` and `b`, value by value, bit for bit (NaN included).
fn same_signals(a: &LogData, b: &LogData) {
    assert_eq!(
        a.signals.keys().collect::<Vec<_>>(),
        b.signals.keys().collect::<Vec<_>>()
    );
    for (name, sa) in &a.signals {
        let sb = &b.signals[name];
        assert_eq!(
            (sa.width, sa.values.len()),
            (sb.width, sb.values.len()),
            "{name}"
        );
        for (k, (x, y)) in sa.values.iter().zip(&sb.values).enumerate() {
            assert_eq!(x.to_bits(), y.to_bits(), "{name}[{k}]: {x} against {y}");
        }
    }
    assert_eq!(a.events, b.events);
    assert_eq!(a.metadata, b.metadata);
}

#[test]
fn compact_logs_hold_the_signals_of_full_ones_bit_for_bit() {
    // The defaults (zstd, the scene at 60 Hz), lz4 and every step uncompressed: the same
    // signals, events and metadata; only the scene's messages and the bytes differ.
    let robot = Robot::reference();
    let tr = tracking_run(2.0);
    let full = log_to_vec(&robot, &tr, &LogSettings::full());
    let topics_full = check_structure(&full);
    let summary = mcap::Summary::read(&full).unwrap().unwrap();
    assert!(
        summary
            .chunk_indexes
            .iter()
            .all(|c| c.compression.is_empty())
    );
    assert_eq!(topics_full["/tf"], tr.len());
    let back_full = read_log_bytes(&full).unwrap();
    for (settings, compression) in [
        (LogSettings::default(), "zstd"),
        (
            LogSettings {
                compression: Compression::Lz4,
                ..Default::default()
            },
            "lz4",
        ),
    ] {
        let bytes = log_to_vec(&robot, &tr, &settings);
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        assert!(
            summary
                .chunk_indexes
                .iter()
                .all(|c| c.compression == compression)
        );
        let topics = check_structure(&bytes);
        let back = read_log_bytes(&bytes).unwrap();
        same_signals(&back, &back_full);
        for (topic, n) in &topics_full {
            if !matches!(topic.as_str(), "/tf" | "/scene/mechanism") {
                assert_eq!(topics[topic], *n, "{topic}");
            }
        }
        // 2 s: 4.9 MB in full, 1.4 MB with lz4, 1.0 MB with zstd (the scene at 60 Hz).
        assert!(
            bytes.len() * 3 < full.len(),
            "{compression}: {} of {}",
            bytes.len(),
            full.len()
        );
    }
    // And a run of the streaming logger, with the producer's stage.
    let tr = tracking_run(0.5);
    let mut log = Logger::new(Cursor::new(Vec::new()), &robot, &LogSettings::default()).unwrap();
    for k in 0..tr.len() {
        let st = tr.step(k);
        let state = robot.state(&st.pose, &Vec3::zeros()).unwrap();
        log.log_step_with_state(&st, &state).unwrap();
    }
    log.log_outcome("completed", true).unwrap();
    let (c, _) = log.finish_into_inner().unwrap();
    same_signals(
        &read_log_bytes(&c.into_inner()).unwrap(),
        &read_log_bytes(&log_to_vec(&robot, &tr, &LogSettings::full())).unwrap(),
    );
}

/// The log times (ns) of the messages on `topic`.
fn times(bytes: &[u8], topic: &str) -> Vec<u64> {
    mcap::MessageStream::new(bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == topic)
        .map(|m| m.log_time)
        .collect()
}

#[test]
fn the_scene_is_drawn_at_its_rate_at_every_change_and_at_the_end() {
    let robot = Robot::reference();
    // A 1 kHz run of 2.0005 s: 60 Hz gives the first step of each 1/60 s, 121 periods, and
    // the last step (not the first of its period).
    let s = SimulationSettings {
        duration: 2.0005,
        ..Default::default()
    };
    let tr = simulate(&robot, &robot.home_pose(), &Vec3::zeros(), push, &s).unwrap();
    let t_end = (tr.t[tr.len() - 1] * 1e9).round() as u64;
    for rate in [60.0, 25.0, 1000.0] {
        let settings = LogSettings {
            scene_rate: Some(rate),
            ..Default::default()
        };
        let bytes = log_to_vec(&robot, &tr, &settings);
        let topics = check_structure(&bytes);
        assert_eq!(topics["/rpr/platform"], tr.len());
        let tf = times(&bytes, "/tf");
        assert_eq!(tf, times(&bytes, "/scene/mechanism"));
        let periods: Vec<u64> =
            tr.t.iter()
                .map(|t| ((t * 1e9).round() * 1e-9 * rate).floor() as u64)
                .collect();
        let mut expected: Vec<u64> = (0..tr.len())
            .filter(|&k| k == 0 || periods[k] != periods[k - 1])
            .map(|k| (tr.t[k] * 1e9).round() as u64)
            .collect();
        if *expected.last().unwrap() != t_end {
            expected.push(t_end);
        }
        assert_eq!(tf, expected, "{rate} Hz");
        assert!(
            tf.windows(2)
                .all(|w| (w[1] - w[0]) as f64 <= 1e9 / rate + 1.1e6)
        );
    }
    // A change of what is drawn is drawn when it happens: the reference outline appearing at
    // steps 10 and leaving at 20 of a 1 kHz run, legs leaving the stroke.
    let home = robot.home_pose();
    let mut log = Logger::new(Cursor::new(Vec::new()), &robot, &LogSettings::default()).unwrap();
    for k in 0..40 {
        log.log_step(&Step {
            t: k as f64 * 1e-3,
            pose: home,
            reference: (10..20).contains(&k).then_some(home),
            ..Default::default()
        })
        .unwrap();
    }
    let (c, _) = log.finish_into_inner().unwrap();
    let bytes = c.into_inner();
    check_structure(&bytes);
    assert_eq!(
        times(&bytes, "/scene/mechanism"),
        [
            0u64, 10_000_000, 17_000_000, 20_000_000, 34_000_000, 39_000_000
        ]
    );
    // A rate that is not a positive number is refused.
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let s = LogSettings {
            scene_rate: Some(bad),
            ..Default::default()
        };
        assert!(matches!(
            Logger::new(Cursor::new(Vec::new()), &robot, &s),
            Err(LogError::InvalidSettings {
                setting: "scene_rate",
                ..
            })
        ));
    }
}

/// A small log of several chunks (about 20 KB): a CLIK-like run with a reference.
const STEPS: usize = 24;

fn small_chunked_log(robot: &Robot, scene: bool) -> Vec<u8> {
    let mut log = Logger::new(
        Cursor::new(Vec::new()),
        robot,
        &LogSettings {
            chunk_size: if scene { 2048 } else { 1024 },
            scene,
            ..Default::default()
        },
    )
    .unwrap();
    let home = robot.home_pose();
    for k in 0..STEPS {
        let t = k as f64 * 1e-3;
        let pose = home + Vec3::new(2.0 * t, -t, 0.1 * t);
        log.log_step(&Step {
            t,
            pose,
            reference: Some(home),
            force: Some(Vec3::new(1.0, 2.0, 3.0)),
            ..Default::default()
        })
        .unwrap();
    }
    log.log_outcome("completed", true).unwrap();
    let (c, _) = log.finish_into_inner().unwrap();
    c.into_inner()
}

#[test]
fn read_log_ends_on_any_file_with_a_value_or_a_typed_error() {
    let robot = Robot::reference();
    // Every prefix of a log (cut at every byte; a log with the scene, whose schemas are most of
    // its bytes, at every 7th): the steps of its finished chunks, or a typed error; never a
    // panic, never more than the whole, never a step that differs from the whole's.
    for (scene, every) in [(false, 1), (true, 7)] {
        let bytes = small_chunked_log(&robot, scene);
        let whole = read_log_bytes(&bytes).unwrap();
        assert!(whole.complete && whole.len() == STEPS);
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        assert!(summary.chunk_indexes.len() >= 3, "several chunks");
        let (mut read, mut errors) = (0, 0);
        let pose = whole.vec3("pose").unwrap();
        for cut in (0..bytes.len()).step_by(every) {
            match read_log_bytes(&bytes[..cut]) {
                Ok(d) => {
                    read += 1;
                    assert!(!d.complete, "a prefix of {cut} bytes is not complete");
                    assert!(d.len() <= whole.len());
                    if !d.is_empty() {
                        assert_eq!(&d.vec3("pose").unwrap()[..], &pose[..d.len()], "cut {cut}");
                    }
                }
                Err(LogError::Format(_) | LogError::Mcap(_)) => errors += 1,
                Err(e) => panic!("cut {cut}: {e:?}"),
            }
        }
        assert!(
            read > 0 && errors > 0,
            "{read} prefixes read, {errors} not logs"
        );
        assert!(
            read > bytes.len() / every / 2,
            "most prefixes read: {read} of {}",
            bytes.len() / every
        );
    }
    let bytes = small_chunked_log(&robot, true);
    // Random bytes, with and without the magic; empty; a directory.
    let mut x = 0x2545_f491_4f6c_dd1du64;
    for len in [0usize, 1, 7, 8, 9, 64, 1000, 100_000] {
        for magic in [false, true] {
            let mut b: Vec<u8> = (0..len)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    x as u8
                })
                .collect();
            if magic && len >= 8 {
                b[..8].copy_from_slice(mcap::MAGIC);
            }
            assert!(
                matches!(
                    read_log_bytes(&b),
                    Err(LogError::Format(_) | LogError::Mcap(_))
                ),
                "{len} random bytes"
            );
        }
    }
    assert!(matches!(read_log_bytes(b""), Err(LogError::Format(m)) if m.contains("empty")));
    assert!(matches!(
        read_log(std::env::temp_dir()),
        Err(LogError::Io(_))
    ));
    // Bytes flipped inside a whole file: an error or the readable part, never a panic.
    for at in (8..bytes.len()).step_by(97) {
        let mut b = bytes.clone();
        b[at] ^= 0x5a;
        let _ = read_log_bytes(&b);
    }
}

#[test]
fn the_reference_outline_is_deleted_and_comes_back() {
    let robot = Robot::reference();
    // Every step drawn (at 100 Hz, above the default scene rate).
    let mut log = Logger::new(Cursor::new(Vec::new()), &robot, &LogSettings::full()).unwrap();
    let home = robot.home_pose();
    let has_ref = |k: usize| !(10..20).contains(&k);
    for k in 0..30 {
        log.log_step(&Step {
            t: k as f64 * 1e-2,
            pose: home,
            reference: has_ref(k).then_some(home + Vec3::new(1.0, 0.5, 0.05)),
            ..Default::default()
        })
        .unwrap();
    }
    let (c, _) = log.finish_into_inner().unwrap();
    let bytes = c.into_inner();
    check_structure(&bytes);
    // Apply the updates as a viewer does: deletions first (of entities older than the
    // deletion), then the entities of the message.
    let mut drawn: HashMap<String, u64> = HashMap::new();
    let mut k = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic != "/scene/mechanism" {
            continue;
        }
        let u = SceneUpdate::decode(&m.data[..]).unwrap();
        for d in &u.deletions {
            assert_eq!(d.id, "reference");
            assert_eq!(d.timestamp.unwrap().total_nanos(), m.log_time);
            drawn.retain(|id, ts| !(id == &d.id && *ts < m.log_time));
        }
        let ids: Vec<&str> = u.entities.iter().map(|e| e.id.as_str()).collect();
        assert_eq!(ids.contains(&"reference"), has_ref(k), "step {k}: {ids:?}");
        assert_eq!(u.deletions.is_empty(), has_ref(k), "step {k}");
        assert_eq!(ids.len(), if has_ref(k) { 5 } else { 4 });
        for e in &u.entities {
            drawn.insert(e.id.clone(), e.timestamp.unwrap().total_nanos());
        }
        assert_eq!(drawn.contains_key("reference"), has_ref(k), "step {k}");
        k += 1;
    }
    assert_eq!(k, 30);
}

#[test]
fn legs_are_drawn_from_the_base_joint_and_never_pass_the_platform_joint() {
    let robot = Robot::reference();
    let st = robot.strokes()[0];
    let c = scene::drawn_cylinder(st.min, robot.legs()[0].cylinder_length);
    assert!(c < st.min && c > 0.5 * st.min);
    let mut visible_before = -1.0;
    for i in 0..=200 {
        let q = 0.5 * st.min + i as f64 * (1.2 * st.max - 0.5 * st.min) / 200.0;
        let (cyl, start, piston) = scene::leg_segments(c, q);
        assert!(
            cyl > 0.0 && cyl < q,
            "the cylinder ends before the platform joint"
        );
        assert!(
            start > 0.0 && start < cyl,
            "the piston starts inside the cylinder"
        );
        assert!(
            ((start + piston) - q).abs() < 1e-12,
            "the piston ends at the joint"
        );
        let visible = q - cyl;
        assert!(
            visible > 0.0 && visible >= visible_before,
            "the piston slides out"
        );
        visible_before = visible;
    }
    // In a log: each leg's cylinder and piston along the leg, from B_i to P_i.
    let bytes = small_chunked_log(&robot, true);
    let s = LogSettings::default().metres_per_unit;
    for m in mcap::MessageStream::new(&bytes).unwrap().take(400) {
        let m = m.unwrap();
        if m.channel.topic != "/scene/mechanism" {
            continue;
        }
        let u = SceneUpdate::decode(&m.data[..]).unwrap();
        for (i, e) in u.entities.iter().take(3).enumerate() {
            let b = robot.base()[i];
            let centre = |k: usize| {
                let p = e.cylinders[k].pose.unwrap().position.unwrap();
                Vec2::new(p.x / s, p.y / s)
            };
            let len = |k: usize| e.cylinders[k].size.unwrap().z / s;
            let (tube, piston) = ((centre(0), len(0)), (centre(1), len(1)));
            let q_reach = (piston.0 - b).norm() + 0.5 * piston.1; // B_i to the piston's end
            assert!(
                (tube.0 - b).norm() - 0.5 * tube.1 < 1e-9,
                "the cylinder starts at B_i"
            );
            assert!(
                (tube.0 - b).norm() + 0.5 * tube.1 < q_reach,
                "it ends before P_i"
            );
        }
    }
}

#[test]
fn a_repaired_log_is_complete_indexed_and_holds_every_finished_chunk() {
    let tr = tracking_run(1.0);
    let robot = Robot::reference();
    let path = temp("repair");
    let log = flushed_after(&path, &robot, &tr, 16 << 10, 700);
    std::mem::forget(log); // killed: no summary, no footer
    let cut = read_log(&path).unwrap();
    assert!(!cut.complete && cut.len() > 100);
    let out = temp("repaired");
    let r = repair_log(&path, Some(&out)).unwrap();
    assert!(!r.already_complete && r.chunks >= 1);
    assert_eq!(r.steps as usize, cut.len());
    let bytes = std::fs::read(&out).unwrap();
    let topics = check_structure(&bytes); // summary, indexes, CRCs: a seeking reader opens it
    assert_eq!(topics["/rpr/platform"], cut.len());
    let back = read_log_bytes(&bytes).unwrap();
    assert!(back.complete && back.stopped.is_none());
    assert_eq!(
        back.signals, cut.signals,
        "every finished chunk, bit for bit"
    );
    assert_eq!(back.metadata["rpr3.repair"]["steps"], cut.len().to_string());
    assert_eq!(back.metadata["rpr3"], cut.metadata["rpr3"]);
    // Seeking: the last chunk's messages through the index.
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let last = summary.chunk_indexes.last().unwrap();
    assert!(summary.stream_chunk(&bytes, last).unwrap().count() > 0);
    // A whole file is left as it is; in place, the file itself is repaired.
    let again = repair_log(&out, None).unwrap();
    assert!(again.already_complete);
    assert_eq!(std::fs::read(&out).unwrap(), bytes);
    let r = repair_log(&path, None).unwrap();
    assert!(!r.already_complete && read_log(&path).unwrap().complete);
    assert!(matches!(
        repair_log(std::env::temp_dir(), None),
        Err(LogError::Io(_))
    ));
    std::fs::write(&out, b"garbage").unwrap();
    assert!(matches!(repair_log(&out, None), Err(LogError::Format(_))));
    for p in [path, out] {
        std::fs::remove_file(p).ok();
    }
}

/// Each step's derived geometry, by the route the logger took before it read the per-state
/// stage: the inverse kinematics (lengths, angles) and `J_A` of the pose (leg rates, `det J_A`,
/// conditioning), each where the step lacks it: `[q, θ, γ, q̇]` and `(det, conditioning)`.
fn derived_by_inverse_kinematics(robot: &Robot, s: &Step) -> ([Option<Vec3>; 4], (f64, f64)) {
    let ik = robot.inverse_kinematics(&s.pose).ok();
    let jac = robot.lengths_and_jacobian(&s.pose).ok().map(|(_, j)| j);
    let det = s.det_jacobian.or_else(|| jac.map(|j| j.determinant()));
    let conditioning = jac.map(|j| robot.conditioning_of(&j));
    (
        [
            s.leg_lengths.or_else(|| ik.map(|k| k.lengths)),
            s.base_angles
                .or_else(|| ik.map(|k| k.alpha.map(crate::math::wrap_angle))),
            s.platform_angles.or_else(|| ik.map(|k| k.gamma)),
            s.leg_rates.or_else(|| Some(jac? * s.velocity?)),
        ],
        (det.unwrap_or(f64::NAN), conditioning.unwrap_or(f64::NAN)),
    )
}

/// The log's derived signals (what a step lacks of the leg lengths and rates, the joint angles,
/// `det J_A`, the conditioning) are those of the inverse kinematics and `J_A` of each pose — the
/// route the logger took before it read the per-state stage — to round-off, on every named
/// scenario of the report (1 s each), on a simulation, and on bare steps (pose and velocity
/// only). Measured: angles 8.9e-16 rad, lengths identical, `det J_A` 9e-18 of `‖J_A‖³`, leg
/// rates 4e-16 relative, conditioning 1.3e-8 (its own round-off, see below). And a log given
/// the producer's stages ([`Logger::log_step_with_state`]) is the same file, byte for byte.
#[test]
fn derived_signals_match_the_inverse_kinematics_on_the_reports_scenarios() {
    let robot = Robot::reference();
    let options = ScenarioOptions {
        duration: Some(1.0),
        ..Default::default()
    };
    let mut runs: Vec<(String, Vec<Step>)> = crate::scenario::SCENARIOS
        .iter()
        .map(|name| {
            let r = run_scenario(name, &robot, &options).unwrap();
            (
                name.to_string(),
                (0..r.steps()).map(|k| r.step(k)).collect(),
            )
        })
        .collect();
    let tr = tracking_run(1.0);
    runs.push((
        "simulation".into(),
        (0..tr.len()).map(|k| tr.step(k)).collect(),
    ));
    let bare = (0..tr.len())
        .map(|k| Step {
            t: tr.t[k],
            pose: tr.pose[k],
            velocity: Some(tr.velocity[k]),
            ..Default::default()
        })
        .collect();
    runs.push(("bare steps".into(), bare));
    // The largest difference: angles (rad), lengths, rates and det J_A relative to their
    // size, conditioning (a number in [0, 1]) absolute.
    let mut worst = [0.0f64; 5];
    for (name, steps) in &runs {
        let log = |staged: bool| {
            let mut log =
                Logger::new(Cursor::new(Vec::new()), &robot, &LogSettings::default()).unwrap();
            for s in steps {
                if staged {
                    let v = s.velocity.unwrap_or_else(|| Vec3::new(0.3, -0.2, 0.1));
                    let stage = robot.state(&s.pose, &v).unwrap();
                    log.log_step_with_state(s, &stage).unwrap();
                } else {
                    log.log_step(s).unwrap();
                }
            }
            log.finish_into_inner().unwrap().0.into_inner()
        };
        let bytes = log(false);
        assert!(bytes == log(true), "{name}: the staged log differs");
        let back = read_log_bytes(&bytes).unwrap();
        let signal = |n: &str| back.vec3(n).unwrap_or_else(|| panic!("{name}: no {n}"));
        let (q, th, ga) = (
            signal("leg_lengths"),
            signal("base_angles"),
            signal("platform_angles"),
        );
        let (det, cond) = (
            back.scalars("det_jacobian").unwrap(),
            back.scalars("conditioning").unwrap(),
        );
        let rates = back.vec3("leg_rates");
        for (k, s) in steps.iter().enumerate() {
            let ([eq, eth, ega, erates], (edet, econd)) = derived_by_inverse_kinematics(&robot, s);
            let (eq, eth, ega) = (eq.unwrap(), eth.unwrap(), ega.unwrap());
            let mut at = |w: usize, d: f64| worst[w] = worst[w].max(d);
            at(0, (th[k] - eth).abs().max().max((ga[k] - ega).abs().max()));
            at(1, (q[k] - eq).norm() / eq.norm());
            at(
                2,
                (det[k] - edet).abs() / robot.jacobian(&s.pose).unwrap().norm().powi(3),
            );
            at(3, (cond[k] - econd).abs());
            match (&rates, erates) {
                (Some(r), Some(e)) => at(4, (r[k] - e).norm() / e.norm().max(1e-300)),
                (None, None) => {}
                _ => panic!("{name}: leg rates given and expected differ in presence"),
            }
        }
    }
    println!("worst: angles, lengths, det, conditioning, rates: {worst:?}");
    // The conditioning's own round-off is about √ε where two singular values of J_A nearly
    // coincide (around the reference design's home pose): `singular_values3` takes them from a
    // quadratic whose discriminant cancels there, so a one-ulp change of J_A moves it by ~1e-8.
    for (w, tol) in worst.iter().zip([1e-14, 1e-15, 1e-14, 1e-7, 1e-12]) {
        assert!(*w <= tol, "differences {worst:?}");
    }
}

/// Runs edited by hand (their fields are public) to signals of different lengths log the steps
/// every signal has, instead of indexing past the end of the shorter ones.
#[test]
fn runs_with_signals_of_different_lengths_log_their_complete_steps() {
    let robot = Robot::reference();
    let mut run = clik(
        &robot,
        &report::clik_test2(&robot.home_pose()),
        &ClikSettings {
            duration: 0.05,
            ..Default::default()
        },
    )
    .unwrap();
    let n = run.t.len();
    run.pose_error.truncate(n - 3);
    run.t.push(1.0);
    assert_eq!(run.steps(), n - 3);
    let back = read_log_bytes(&log_to_vec(&robot, &run, &LogSettings::default())).unwrap();
    assert!(same(&back.vec3("pose").unwrap(), &run.estimate[..n - 3]));
    let s = SimulationSettings {
        duration: 0.01,
        ..Default::default()
    };
    let mut tr = simulate(&robot, &robot.home_pose(), &Vec3::zeros(), push, &s).unwrap();
    tr.kinetic_energy.truncate(4);
    assert_eq!(tr.steps(), 4);
    let back = read_log_bytes(&log_to_vec(&robot, &tr, &LogSettings::default())).unwrap();
    assert!(same(&back.vec3("pose").unwrap(), &tr.pose[..4]));
}

#[test]
fn a_log_of_identical_steps_compresses_within_the_readers_ratio_bound() {
    // zstd's best case on rpr3's logs: every step the same (a run held still, t not moving).
    // Its chunks stay far inside the ratio the reader accepts (MAX_CHUNK_RATIO), so a whole
    // file is never taken for a damaged one.
    let robot = Robot::reference();
    for compression in [Compression::Zstd, Compression::Lz4] {
        let s = LogSettings {
            compression,
            scene: false,
            ..Default::default()
        };
        let mut log = Logger::new(Cursor::new(Vec::new()), &robot, &s).unwrap();
        let step = Step {
            t: 0.0,
            pose: robot.home_pose(),
            ..Default::default()
        };
        for _ in 0..30_000 {
            log.log_step(&step).unwrap();
        }
        let (c, _) = log.finish_into_inner().unwrap();
        let bytes = c.into_inner();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        for ci in &summary.chunk_indexes {
            assert!(
                ci.uncompressed_size < 200 * ci.compressed_size,
                "{compression:?}"
            );
        }
        let back = read_log_bytes(&bytes).unwrap();
        assert!(back.complete && back.len() == 30_000, "{compression:?}");
    }
}
