//! The planar family on the leg kernel against the 3-RPR, side by side (criterion): the
//! inverse kinematics with the Jacobian, and every assembly mode, for the reference 3-RRR and
//! 3-PRR (`Mechanism::reference_rrr`, `reference_prr`, the reference design's footprint),
//! the reference 3-RPR as a `Mechanism` and as the 3-RPR `Robot`.
//!
//! Run: `cargo bench -p rpr3-core --bench family`. The targets are the ratios
//! `family_ik_plus_jacobian/3-RRR` ÷ `family_ik_plus_jacobian/3-RPR_robot` ≤ 1.5 and
//! `family_assembly_modes/3-RRR` ÷ `family_assembly_modes/3-RPR_robot` ≤ 1.5, and
//! `family_forward_dynamics/3-RRR` ÷ `family_forward_dynamics/3-RPR_robot` ≤ 1.5 and
//! `family_controlled_run_20s/3-RRR` ÷ `family_controlled_run_20s/3-RPR_robot` ≤ 1.5
//! (BENCHMARKS.md).

use criterion::{Criterion, criterion_group, criterion_main};
use rpr3_core::family::Mechanism;
use rpr3_core::simulate::{ForceError, SimulationSettings, simulate};
use rpr3_core::{Pose, Robot, Vec3};
use std::hint::black_box;
use std::time::Duration;

fn family(c: &mut Criterion) {
    let robot = Robot::reference();
    let rpr = Mechanism::from_robot(&robot);
    let rrr = Mechanism::reference_rrr();
    let prr = Mechanism::reference_prr();
    // The same offset from each member's home: inside every workspace, away from singularities.
    let off = Pose::new(4.0, -3.0, 0.15);
    let mut g = c.benchmark_group("family_ik_plus_jacobian");
    let x = robot.home_pose() + off;
    g.bench_function("3-RPR_robot", |b| {
        b.iter(|| black_box(&robot).lengths_and_jacobian(black_box(&x)))
    });
    for (name, m) in [("3-RPR", &rpr), ("3-RRR", &rrr), ("3-PRR", &prr)] {
        let x = m.home_pose() + off;
        assert!(m.actuated_and_jacobian(&x).is_ok(), "{name}");
        g.bench_function(name, |b| {
            b.iter(|| black_box(m).actuated_and_jacobian(black_box(&x)))
        });
    }
    g.finish();

    let mut g = c.benchmark_group("family_assembly_modes");
    let q = robot.leg_lengths(&x);
    g.bench_function("3-RPR_robot", |b| {
        b.iter(|| black_box(&robot).assembly_modes(black_box(&q)))
    });
    for (name, m) in [("3-RPR", &rpr), ("3-RRR", &rrr), ("3-PRR", &prr)] {
        let q = m.inverse_kinematics(&(m.home_pose() + off)).unwrap();
        assert!(!m.assembly_modes(&q).unwrap().is_empty(), "{name}");
        g.bench_function(name, |b| {
            b.iter(|| black_box(m).assembly_modes(black_box(&q)))
        });
    }
    g.finish();

    // The minimal form's forward dynamics at the same states, at rest under a push.
    let mut g = c.benchmark_group("family_forward_dynamics");
    let (v, tau, w) = (
        Vec3::new(1.0, -0.5, 0.1),
        Vec3::new(5.0, -3.0, 2.0),
        Vec3::zeros(),
    );
    g.bench_function("3-RPR_robot", |b| {
        b.iter(|| black_box(&robot).forward_dynamics(black_box(&x), &v, &tau, &w))
    });
    for (name, m) in [("3-RPR", &rpr), ("3-RRR", &rrr), ("3-PRR", &prr)] {
        let x = m.home_pose() + off;
        assert!(m.forward_dynamics(&x, &v, &tau, &w).is_ok(), "{name}");
        g.bench_function(name, |b| {
            b.iter(|| black_box(m).forward_dynamics(black_box(&x), &v, &tau, &w))
        });
    }
    g.finish();

    // A 20 s run at 1 kHz (RK4) under a joint-space PD law holding the start's actuated
    // coordinates, from a push off it: the 3-RPR Robot's `simulate` and a member's.
    let mut g = c.benchmark_group("family_controlled_run_20s");
    g.sample_size(10);
    let settings = SimulationSettings {
        duration: 20.0,
        enforce_strokes: false,
        ..Default::default()
    };
    let (kp, kd) = (400.0, 40.0);
    let v0 = Vec3::new(2.0, -1.0, 0.05);
    let q0 = robot.leg_lengths(&x);
    g.bench_function("3-RPR_robot", |b| {
        b.iter(|| {
            let law = |_t: f64, p: &Pose, v: &Vec3| {
                let (q, j) = robot
                    .lengths_and_jacobian(p)
                    .map_err(|e| ForceError(e.to_string()))?;
                Ok::<_, ForceError>(kp * (q0 - q) - kd * (j * v))
            };
            simulate(black_box(&robot), &x, &v0, law, &settings).unwrap()
        })
    });
    for (name, m) in [("3-RPR", &rpr), ("3-RRR", &rrr), ("3-PRR", &prr)] {
        let x = m.home_pose() + off;
        let q0 = m.inverse_kinematics(&x).unwrap();
        // A torque per radian for an RRR leg: the same stiffness at the link's length.
        let scale = match name {
            "3-RRR" => 40.0 * 40.0,
            _ => 1.0,
        };
        let law = |_t: f64, p: &Pose, v: &Vec3| {
            let (q, j) = m
                .actuated_and_jacobian(p)
                .map_err(|e| ForceError(e.to_string()))?;
            Ok::<_, ForceError>(scale * (kp * (q0 - q) - kd * (j * v)))
        };
        assert!(m.simulate(&x, &v0, law, &settings).is_ok(), "{name}");
        g.bench_function(name, |b| {
            b.iter(|| black_box(m).simulate(&x, &v0, law, &settings).unwrap())
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = family
}
criterion_main!(benches);
