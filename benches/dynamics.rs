//! Criterion benchmarks of the dynamics (issue 3 targets in BENCHMARKS.md).
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::SVector;
use rpr3_core::integrate::rk4_step;
use rpr3_core::{
    Baumgarte, ForceError, Form, Pose, Robot, SimulationSettings, Trajectory, Vec3, simulate,
    simulate_into,
};
use std::hint::black_box;
use std::time::Duration;

fn state(r: &Robot) -> (Pose, Vec3, Vec3) {
    (
        r.home_pose() + Pose::new(6.0, -3.0, 0.25),
        Vec3::new(2.0, -1.0, 0.3),
        Vec3::new(10.0, -4.0, 6.0),
    )
}

fn dynamics(c: &mut Criterion) {
    let r = Robot::reference();
    let (x, v, tau) = state(&r);
    let w = Vec3::zeros();
    let js = r.joint_state(&x, &v).unwrap();
    let stab = Baumgarte::default();
    let a = r.forward_dynamics(&x, &v, &tau, &w).unwrap();
    c.bench_function("fd_minimal", |b| {
        b.iter(|| {
            r.forward_dynamics(black_box(&x), black_box(&v), black_box(&tau), &w)
                .unwrap()
        })
    });
    c.bench_function("fd_kkt", |b| {
        b.iter(|| {
            r.forward_dynamics_kkt(black_box(&js), black_box(&tau), &w, &stab)
                .unwrap()
        })
    });
    c.bench_function("fd_quasi", |b| {
        b.iter(|| {
            r.forward_dynamics_quasi(black_box(&js), black_box(&tau), &w, &stab)
                .unwrap()
        })
    });
    c.bench_function("inverse_dynamics", |b| {
        b.iter(|| {
            r.inverse_dynamics(black_box(&x), black_box(&v), black_box(&a), &w)
                .unwrap()
        })
    });
    c.bench_function("mass_matrix", |b| {
        b.iter(|| r.mass_matrix(black_box(&x)).unwrap())
    });
    let n = 10_000;
    let xs: Vec<Pose> = (0..n)
        .map(|k| x + Pose::new((k as f64 * 1e-3).sin(), 0.0, 0.0))
        .collect();
    let vs = vec![v; n];
    let ts = vec![tau; n];
    let mut out = vec![Vec3::zeros(); n];
    let mut g = c.benchmark_group("fd_minimal_batch_10k");
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("parallel", |b| {
        b.iter(|| {
            r.forward_dynamics_batch(&xs, &vs, &ts, &w, &mut out)
                .unwrap()
        })
    });
    g.finish();
}

fn integration(c: &mut Criterion) {
    let r = Robot::reference();
    // A leg-space PD law around the home leg lengths (IK inside, as a controller would).
    let q0 = r.leg_lengths(&r.home_pose());
    let zero = |_t: f64, x: &Pose, v: &Vec3| {
        let (q, j) = r
            .lengths_and_jacobian(x)
            .map_err(|e| ForceError(e.to_string()))?;
        Ok::<_, ForceError>(-50.0 * (q - q0) - 10.0 * (j * v))
    };
    let one = SimulationSettings {
        duration: 1e-3,
        ..Default::default()
    };
    // One RK4 step (plus the recording of its two end samples).
    c.bench_function("rk4_step_minimal", |b| {
        b.iter(|| {
            simulate(
                &r,
                black_box(&r.home_pose()),
                &Vec3::new(1.0, 0.0, 0.1),
                zero,
                &one,
            )
            .unwrap()
        })
    });
    let free = |_t: f64, _x: &Pose, _v: &Vec3| Ok::<_, ForceError>(Vec3::zeros());
    let mut g = c.benchmark_group("simulate_20s_1kHz_rk4");
    g.sample_size(20);
    for form in [Form::Minimal, Form::Kkt] {
        let s = SimulationSettings {
            duration: 20.0,
            form,
            ..Default::default()
        };
        let name = format!("{form:?}").to_lowercase();
        g.bench_function(format!("{name}_pd_law"), |b| {
            b.iter(|| {
                simulate(
                    &r,
                    black_box(&r.home_pose()),
                    &Vec3::new(1.0, 0.0, 0.1),
                    zero,
                    &s,
                )
                .unwrap()
            })
        });
        // The same run written into one trajectory kept across iterations (simulate_into):
        // without the allocator's fresh pages for every run.
        let mut kept = Trajectory::default();
        g.bench_function(format!("{name}_free_reused"), |b| {
            b.iter(|| {
                simulate_into(
                    &r,
                    black_box(&r.home_pose()),
                    &Vec3::new(0.5, 0.0, 0.02),
                    free,
                    &s,
                    &mut kept,
                )
                .unwrap();
                black_box(kept.len())
            })
        });
        if form == Form::Minimal {
            // The same 20 000 RK4 steps from the same state with nothing recorded: the public
            // forward dynamics as the right-hand side, a finite check a step, no samples, no
            // stroke check. The recorded run (`minimal_free_reused`) against it is the cost of
            // recording every signal (issue 27's ratio, BENCHMARKS.md).
            let x0 = r.home_pose();
            let v0 = Vec3::new(0.5, 0.0, 0.02);
            let zero = Vec3::zeros();
            let mut rhs = |_t: f64, y: &SVector<f64, 6>| {
                let (x, v) = (Pose::new(y[0], y[1], y[2]), Vec3::new(y[3], y[4], y[5]));
                r.forward_dynamics(&x, &v, &zero, &zero)
                    .map(|a| SVector::<f64, 6>::new(v[0], v[1], v[2], a[0], a[1], a[2]))
            };
            let steps = (s.duration / s.dt).round() as usize;
            g.bench_function("minimal_unrecorded", |b| {
                b.iter(|| {
                    let mut y = SVector::<f64, 6>::new(x0[0], x0[1], x0[2], v0[0], v0[1], v0[2]);
                    for k in 0..steps {
                        let t = k as f64 * s.dt;
                        let k1 = rhs(t, &y).unwrap();
                        y = rk4_step(&mut rhs, t, &y, s.dt, &k1).unwrap();
                        assert!(y.iter().all(|v| v.is_finite()));
                    }
                    black_box(y)
                })
            });
        }
        g.bench_function(format!("{name}_free"), |b| {
            b.iter(|| {
                simulate(
                    &r,
                    black_box(&r.home_pose()),
                    &Vec3::new(0.5, 0.0, 0.02),
                    free,
                    &s,
                )
                .unwrap()
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1)).sample_size(50);
    targets = dynamics, integration
}
criterion_main!(benches);
