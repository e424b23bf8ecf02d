//! Criterion benchmarks of the MCAP logs (issue 5): the cost of logging a step, a 20 s run at
//! 1 kHz logged in full (target ≤ 200 ms and ≤ 30 MB), streaming during the simulation, and
//! reading back. The file sizes are printed before the timings.
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rpr3_core::control::{Gains, OperationalComputedTorque};
use rpr3_core::log::{Compression, LogSettings, Logger, RunRecord, read_log, write_log};
use rpr3_core::reference::report;
use rpr3_core::simulate::simulate_observed;
use rpr3_core::{ForceSampling, Pose, Robot, SimulationSettings, Trajectory, Vec3, simulate};
use std::hint::black_box;
use std::io::{Seek, SeekFrom, Write};
use std::time::Duration;

/// docs/model.md §8's test 2 (operational-space computed torque, 1 kHz, held): every signal moves.
fn settings(duration: f64) -> SimulationSettings {
    SimulationSettings {
        duration,
        force_sampling: ForceSampling::ZeroOrderHold,
        ..Default::default()
    }
}

fn controller(r: &Robot) -> OperationalComputedTorque<rpr3_core::reference::Sinusoids> {
    OperationalComputedTorque {
        model: r.clone(),
        reference: report::control_test2(&r.home_pose()),
        gains: Gains::default(),
    }
}

fn tracking_run(r: &Robot, duration: f64) -> Trajectory {
    let c = controller(r);
    simulate(
        r,
        &r.home_pose(),
        &Vec3::zeros(),
        |t: f64, x: &Pose, v: &Vec3| Ok(c.control(t, x, v)?),
        &settings(duration),
    )
    .unwrap()
}

/// A seekable sink that keeps nothing: the logger's own cost, no memory growth.
#[derive(Default)]
struct Null {
    pos: u64,
    end: u64,
}

impl Write for Null {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.pos += buf.len() as u64;
        self.end = self.end.max(self.pos);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Seek for Null {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        self.pos = match to {
            SeekFrom::Start(p) => p,
            SeekFrom::End(d) => (self.end as i64 + d) as u64,
            SeekFrom::Current(d) => (self.pos as i64 + d) as u64,
        };
        Ok(self.pos)
    }
}

fn variants() -> [(&'static str, LogSettings); 4] {
    let d = LogSettings::default();
    [
        // zstd chunks, the scene at 60 Hz of run time, every signal at every step.
        ("default", d),
        (
            "lz4",
            LogSettings {
                compression: Compression::Lz4,
                ..d
            },
        ),
        // Every step of the scene, uncompressed (the logs before the compact defaults).
        ("full", LogSettings::full()),
        ("signals_only", LogSettings { scene: false, ..d }),
    ]
}

fn logging(c: &mut Criterion) {
    let r = Robot::reference();
    let tr = tracking_run(&r, 20.0);
    let dir = std::env::temp_dir();
    let path = dir.join(format!("rpr3-bench-log-{}.mcap", std::process::id()));
    for (name, s) in variants() {
        let stats = write_log(&path, &r, &tr, &s).unwrap();
        eprintln!(
            "log 20 s at 1 kHz, {name}: {} steps, {} messages, {:.2} MB, {:.0} bytes/step",
            stats.steps,
            stats.messages,
            stats.bytes as f64 / 1e6,
            stats.bytes as f64 / stats.steps as f64
        );
    }
    // One step of a full trajectory (the scene and 4 signal topics), default settings, into a
    // null sink
    // (the encoding on the caller's thread; the writer thread keeps up).
    let mut log = Logger::new(Null::default(), &r, &LogSettings::default()).unwrap();
    let mut k = 0usize;
    let mut t = 0.0;
    c.bench_function("log_step_full", |b| {
        b.iter(|| {
            let mut s = tr.step(k % tr.len());
            s.t = t;
            t += 1e-3;
            k += 1;
            log.log_step(black_box(&s)).unwrap()
        })
    });
    drop(log);
    let mut g = c.benchmark_group("log_20s_1kHz");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    g.throughput(Throughput::Elements(tr.len() as u64));
    for (name, s) in variants() {
        g.bench_function(format!("{name}_to_file"), |b| {
            b.iter(|| write_log(&path, &r, black_box(&tr), &s).unwrap())
        });
    }
    // The simulation alone and streamed to a log as it runs: the difference is the overhead.
    let ctl = controller(&r);
    let law = |t: f64, x: &Pose, v: &Vec3| Ok(ctl.control(t, x, v)?);
    g.bench_function("simulate_only", |b| {
        b.iter(|| simulate(&r, &r.home_pose(), &Vec3::zeros(), law, &settings(20.0)).unwrap())
    });
    g.bench_function("simulate_streamed", |b| {
        b.iter(|| {
            let mut log = Logger::create(&path, &r, &LogSettings::default()).unwrap();
            simulate_observed(
                &r,
                &r.home_pose(),
                &Vec3::zeros(),
                law,
                &settings(20.0),
                &mut |tr| log.observe(tr).map_err(|e| e.to_string()),
            )
            .unwrap();
            log.finish().unwrap()
        })
    });
    // Reading back every signal.
    write_log(&path, &r, &tr, &LogSettings::default()).unwrap();
    g.bench_function("read_back", |b| {
        b.iter(|| read_log(black_box(&path)).unwrap())
    });
    g.finish();
    std::fs::remove_file(&path).ok();
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1)).sample_size(30);
    targets = logging
}
criterion_main!(benches);
