//! Criterion benchmarks of identification (issue 6): the regressor at one state, a whole
//! identification from 10 000 samples, the pendulum's observability study and reconstruction.
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rpr3_core::ident::pendulum::ObservabilitySettings;
use rpr3_core::ident::{
    Excitation, IdentificationSettings, ParameterLayout, ParameterOptions, Parametrization,
    PendulumInput, ReconstructionSettings, Sample, identify, pendulum_observability,
    reconstruct_pendulum,
};
use rpr3_core::{Pose, Robot, Vec3};
use std::hint::black_box;
use std::time::Duration;

#[path = "../tests/common/mod.rs"]
mod common;
use common::excited_pendulum;

/// Benchmark `f` at the state `(x, v, a)`, each hidden from the optimiser.
fn bench_at_state<T>(
    c: &mut Criterion,
    name: &str,
    (x, v, a): &(Pose, Vec3, Vec3),
    mut f: impl FnMut(&Pose, &Vec3, &Vec3) -> T,
) {
    c.bench_function(name, |b| {
        b.iter(|| f(black_box(x), black_box(v), black_box(a)))
    });
}

fn regressor(c: &mut Criterion) {
    let r = Robot::reference();
    let state = (
        r.home_pose() + Pose::new(6.0, -3.0, 0.25),
        Vec3::new(2.0, -1.0, 0.3),
        Vec3::new(10.0, -4.0, 6.0),
    );
    for (name, options) in [
        ("own_legs", ParameterOptions::default()),
        (
            "shared_legs",
            ParameterOptions {
                shared_legs: true,
                friction: false,
            },
        ),
    ] {
        let layout = ParameterLayout::new(&r, options);
        let mut cols = vec![Vec3::zeros(); layout.len()];
        bench_at_state(
            c,
            &format!("regressor_platform_{name}"),
            &state,
            |x, v, a| {
                layout
                    .platform_regressor_into(&r, x, v, a, &mut cols)
                    .unwrap()
            },
        );
        bench_at_state(
            c,
            &format!("regressor_actuator_{name}"),
            &state,
            |x, v, a| {
                layout
                    .actuator_regressor_into(&r, x, v, a, &mut cols)
                    .unwrap()
            },
        );
    }
}

fn identification(c: &mut Criterion) {
    let r = Robot::reference();
    let e = Excitation::reference_design();
    let n = 10_000;
    let samples: Vec<Sample> = e
        .states(n, 10.0)
        .into_iter()
        .enumerate()
        .map(|(k, (pose, velocity, acceleration))| {
            let f = r
                .inverse_dynamics(&pose, &velocity, &acceleration, &Vec3::zeros())
                .unwrap();
            let w = 0.5 * ((k as f64 * 12.9898).sin() * 43758.5453).fract();
            Sample {
                pose,
                velocity,
                acceleration,
                force: f + Vec3::new(w, -w, 0.5 * w),
            }
        })
        .collect();
    let mut g = c.benchmark_group("identify_10k");
    g.sample_size(20).measurement_time(Duration::from_secs(6));
    g.throughput(Throughput::Elements(n as u64));
    for (name, physical) in [("ols_and_constrained", true), ("ols_returned", false)] {
        let s = IdentificationSettings {
            physical,
            ..Default::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| identify(&r, black_box(&samples), &s).unwrap())
        });
    }
    g.finish();
}

fn pendulum(c: &mut Criterion) {
    let xi = [0.35, 4.905, 0.4, 1.2];
    let s = ObservabilitySettings::default();
    c.bench_function("pendulum_observability_linear", |b| {
        b.iter(|| {
            pendulum_observability(
                black_box(&xi),
                Parametrization::Linear,
                &PendulumInput::default(),
                &s,
            )
            .unwrap()
        })
    });
    let xp = [1.0, 0.5, 0.1, 0.4, 1.2];
    c.bench_function("pendulum_observability_physical", |b| {
        b.iter(|| {
            pendulum_observability(
                black_box(&xp),
                Parametrization::Physical { gravity: 9.81 },
                &PendulumInput::default(),
                &s,
            )
            .unwrap()
        })
    });
    let (_, tr) = excited_pendulum();
    let rs = ReconstructionSettings::default();
    c.bench_function("reconstruct_pendulum_10k", |b| {
        b.iter(|| reconstruct_pendulum(black_box(&tr.t), &tr.theta, &tr.torque, None, &rs).unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1)).sample_size(50);
    targets = regressor, identification, pendulum
}
criterion_main!(benches);
