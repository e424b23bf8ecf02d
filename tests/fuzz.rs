//! Fuzz the core's public functions with extreme floats (proptest): no call panics, and no
//! call returns a non-finite number without an error. The inputs mix plausible values (so
//! that the calls get past validation), the accepted domain's edges (±1e15), values just
//! outside it, ±1e308, subnormals, ±0, NaN and ±inf.
//!
//! Budget: `PROPTEST_CASES` cases per property (default 2000 here; proptest's own env var), a
//! fixed seed (the `Config`'s default `rng_seed` from the environment is replaced by a
//! deterministic one unless `RPR3_FUZZ_RANDOM` is set). A longer run:
//! `PROPTEST_CASES=20000 RPR3_FUZZ_RANDOM=1 cargo test -p rpr3-core --release --test fuzz`
//! (`make fuzz-long`).

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed};
use rpr3_core::control::{
    ForceLimits, Gains, JointComputedTorque, LimitedOperational, OperationalComputedTorque,
    PdGravity,
};
use rpr3_core::reference::{Reference, Sampled};
use rpr3_core::{
    Baumgarte, KinematicsError, LegParameters, Mat3, NewtonSettings, Pose, Robot, RobotDescription,
    Vec2, Vec3, planar_mobility,
};
use std::sync::atomic::{AtomicUsize, Ordering};

static CALLS: AtomicUsize = AtomicUsize::new(0);

fn config() -> Config {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000);
    let mut c = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    if std::env::var_os("RPR3_FUZZ_RANDOM").is_none() {
        c.rng_algorithm = RngAlgorithm::ChaCha;
        c.rng_seed = RngSeed::Fixed(20_081_010);
    }
    c
}

const EXTREME: [f64; 18] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MAX,
    f64::MIN,
    1e308,
    -1e308,
    5e-324,
    -5e-324,
    f64::MIN_POSITIVE,
    0.0,
    -0.0,
    1e15,
    -1e15,
    1.000_000_1e15,
    1e16,
    1e200,
    -1e300,
];

/// A float: plausible (around the reference design), an extreme one, or any bit pattern.
fn real(scale: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -scale..scale,
        2 => proptest::sample::select(EXTREME.to_vec()),
        1 => any::<f64>(),
        1 => -1e15..1e15f64,
    ]
}

fn vec3(scale: f64) -> impl Strategy<Value = Vec3> {
    (real(scale), real(scale), real(scale)).prop_map(|(a, b, c)| Vec3::new(a, b, c))
}

/// A pose, mostly inside the reference design's workspace.
fn pose() -> impl Strategy<Value = Pose> {
    prop_oneof![
        3 => (20.0..80.0f64, 10.0..50.0f64, -1.2..1.2f64).prop_map(|(x, y, p)| Pose::new(x, y, p)),
        2 => vec3(200.0),
    ]
}

/// Leg lengths, mostly those of a reachable pose.
fn lengths() -> impl Strategy<Value = Vec3> {
    prop_oneof![
        3 => (35.0..65.0f64, 20.0..40.0f64, -0.8..0.8f64)
            .prop_map(|(x, y, p)| Robot::reference().leg_lengths(&Pose::new(x, y, p))),
        2 => vec3(120.0),
    ]
}

fn finite<'a>(what: &str, v: impl IntoIterator<Item = &'a f64>) {
    for x in v {
        assert!(
            x.is_finite(),
            "{what} returned a non-finite value {x} without an error"
        );
    }
}

/// `Ok` values must be finite; errors are fine (they are typed by construction).
fn check<T>(what: &str, r: Result<T, impl std::fmt::Debug>, values: impl FnOnce(&T) -> Vec<f64>) {
    CALLS.fetch_add(1, Ordering::Relaxed);
    if let Ok(v) = r {
        finite(what, &values(&v));
    }
}

fn m3(m: &Mat3) -> Vec<f64> {
    m.iter().copied().collect()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn kinematics(x in pose(), v in vec3(50.0), q in lengths(), guess in pose()) {
        let r = Robot::reference();
        check("inverse_kinematics", r.inverse_kinematics(&x), |k| {
            let mut o: Vec<f64> = k.lengths.iter().chain(&k.alpha).chain(&k.gamma).copied().collect();
            o.extend(k.directions.iter().flat_map(|d| [d.x, d.y]));
            o
        });
        check("lengths_and_jacobian", r.lengths_and_jacobian(&x), |(q, j)| {
            q.iter().chain(j.iter()).copied().collect()
        });
        check("jacobian_derivative", r.jacobian_derivative(&x, &v), m3);
        check("leg_rates", r.leg_rates(&x, &v), |q| q.iter().copied().collect());
        check("singularity_det", r.singularity_det(&x), |d| vec![*d]);
        check("conditioning", r.conditioning(&x), |d| vec![*d]);
        check("forward_kinematics", r.forward_kinematics(&q, &guess, &NewtonSettings::default()),
            |s| vec![s.pose[0], s.pose[1], s.pose[2], s.residual]);
        let mut out = vec![Vec3::zeros(); 2];
        CALLS.fetch_add(1, Ordering::Relaxed);
        if r.leg_lengths_batch(&[x, guess], &mut out).is_ok() {
            finite("leg_lengths_batch", out.iter().flat_map(|q| q.iter()));
        }
    }

    #[test]
    fn assembly_modes(q in lengths()) {
        let r = Robot::reference();
        check("assembly_modes", r.assembly_modes(&q), |m| {
            m.iter().flat_map(|s| [s.pose[0], s.pose[1], s.pose[2], s.residual]).collect()
        });
        check("assembly_modes_scan", r.assembly_modes_scan(&q), |m| {
            m.iter().flat_map(|s| [s.pose[0], s.pose[1], s.pose[2]]).collect()
        });
        check("direct_kinematics_polynomial", r.direct_kinematics_polynomial(&q), |p| {
            p.coefficients.to_vec()
        });
    }

    #[test]
    fn closure_and_singularity(x in pose(), v in vec3(50.0), phi in real(1.5)) {
        let r = Robot::reference();
        check("loop_closure", r.loop_closure(&x), |l| {
            l.leg_jacobian.iter().chain(l.platform_map.iter()).chain(l.constraint.iter()).copied().collect()
        });
        check("constraint_matrix", r.constraint_matrix(&x), |a| a.iter().copied().collect());
        check("null_space_basis", r.null_space_basis(&x), |n| n.basis.iter().copied().collect());
        check("closed_chain_jacobian", r.closed_chain_jacobian(&x), m3);
        check("passive_rates", r.passive_rates(&x, &v), |p| {
            p.base.iter().chain(&p.platform).copied().collect()
        });
        // Regression: 1e308 used to hang nalgebra's uncapped SVD.
        check("null_space_facts", r.null_space_facts(&x), |_| vec![]);
        check("singularity_curve", r.singularity_curve(phi), |_| vec![]);
        check("constant_orientation_workspace", r.constant_orientation_workspace(phi), |w| {
            vec![w.area()]
        });
        check("reachable_orientations", r.reachable_orientations(&Vec2::new(x[0], x[1])), |_| vec![]);
        // The per-state stage and what reads it directly.
        check("state", r.state(&x, &v), |s| {
            let mut out: Vec<f64> = s.jacobian().iter().chain(s.angle_jacobian().iter()).copied().collect();
            out.extend(s.length_rates().iter().chain(s.angle_rates().iter()).chain(s.angles().iter()));
            out.extend(s.legs.iter().flat_map(|l| l.acceleration_bias.iter().copied().collect::<Vec<_>>()));
            out
        });
        if let Ok(s) = r.state(&x, &v) {
            let c = r.joint_closure(&s.joint_state());
            finite("joint_closure", c.matrix().iter().chain(c.residual.iter()).chain(c.residual_rate.iter()));
            finite("conditioning_of", [r.conditioning_of(&s.jacobian())].iter());
        }
    }

    #[test]
    fn dynamics(x in pose(), v in vec3(50.0), a in vec3(100.0), f in vec3(100.0), w in vec3(10.0)) {
        let r = Robot::reference();
        check("mass_matrix", r.mass_matrix(&x), m3);
        check("kinetic_energy", r.kinetic_energy(&x, &v), |e| vec![*e]);
        check("potential_energy", r.potential_energy(&x), |e| vec![*e]);
        check("dissipation", r.dissipation(&x, &v), |e| vec![*e]);
        check("minimal_dynamics", r.minimal_dynamics(&x, &v, &w), |d| {
            d.mass.iter().chain(d.bias.iter()).copied().collect()
        });
        check("forward_dynamics", r.forward_dynamics(&x, &v, &f, &w), |a| a.iter().copied().collect());
        check("inverse_dynamics", r.inverse_dynamics(&x, &v, &a, &w), |t| t.iter().copied().collect());
        check("reaction_forces", r.reaction_forces(&x, &v, &a, &f), |l| {
            l.iter().flat_map(|p| [p.x, p.y]).collect()
        });
        CALLS.fetch_add(1, Ordering::Relaxed);
        if let Ok(s) = r.joint_state(&x, &v) {
            let stab = Baumgarte::default();
            check("forward_dynamics_kkt", r.forward_dynamics_kkt(&s, &f, &w, &stab), |c| {
                c.platform.iter().copied().collect()
            });
            check("forward_dynamics_quasi", r.forward_dynamics_quasi(&s, &f, &w, &stab), |c| {
                c.platform.iter().copied().collect()
            });
        }
    }

    #[test]
    fn robots(
        anchors in proptest::collection::vec(real(100.0), 12),
        params in proptest::collection::vec(real(10.0), 6),
        x in pose(),
        v in vec3(10.0),
    ) {
        let mut d = RobotDescription::reference();
        for i in 0..3 {
            d.base[i] = Vec2::new(anchors[2 * i], anchors[2 * i + 1]);
            d.platform[i] = Vec2::new(anchors[6 + 2 * i], anchors[7 + 2 * i]) * 0.1;
        }
        d.legs = [LegParameters {
            cylinder_length: params[0],
            cylinder_mass: params[1],
            piston_length: params[2],
            piston_mass: params[3],
        }; 3];
        d.platform_inertia.mass = params[4];
        d.platform_inertia.inertia = params[5];
        CALLS.fetch_add(1, Ordering::Relaxed);
        if let Ok(r) = Robot::new(d) {
            finite("Robot::new", &[r.length_scale(), r.platform_radius(), r.home_pose()[0], r.home_pose()[1]]);
            check("inverse_kinematics", r.inverse_kinematics(&x), |k| k.lengths.iter().copied().collect());
            check("mass_matrix", r.mass_matrix(&x), m3);
            check("forward_dynamics", r.forward_dynamics(&x, &v, &Vec3::zeros(), &Vec3::zeros()),
                |a| a.iter().copied().collect());
            check("kinetic_energy", r.kinetic_energy(&x, &v), |e| vec![*e]);
            let q = r.leg_lengths(&x);
            check("assembly_modes", r.assembly_modes(&q), |m| {
                m.iter().flat_map(|s| [s.pose[0], s.pose[1], s.pose[2]]).collect()
            });
            check("null_space_facts", r.null_space_facts(&x), |_| vec![]);
        }
    }

    #[test]
    fn references_and_controllers(t in real(20.0), x in pose(), v in vec3(10.0), ts in proptest::collection::vec(real(5.0), 2..5)) {
        let r = Robot::reference();
        let poses: Vec<Pose> = ts.iter().map(|_| r.home_pose()).collect();
        CALLS.fetch_add(1, Ordering::Relaxed);
        if let Ok(s) = Sampled::new(ts.clone(), poses) {
            // Regression: a NaN time used to underflow an index (a panic).
            let sample = s.sample(t);
            if !t.is_nan() {
                finite("Sampled::sample", sample.pose.iter().chain(&sample.velocity).chain(&sample.acceleration));
            }
        }
        let reference = rpr3_core::reference::report::control_test2(&r.home_pose());
        let jct = JointComputedTorque { model: r.clone(), reference: reference.clone(), gains: Gains::default() };
        check("JointComputedTorque::control", jct.control(t, &x, &v), |f| f.iter().copied().collect());
        let oct = OperationalComputedTorque { model: r.clone(), reference: reference.clone(), gains: Gains::default() };
        check("OperationalComputedTorque::control", oct.control(t, &x, &v), |f| f.iter().copied().collect());
        let pd = PdGravity { model: r.clone(), reference: reference.clone(), gains: Gains::default(), feedforward: true };
        check("PdGravity::control", pd.control(t, &x, &v), |f| f.iter().copied().collect());
        let mut lim = LimitedOperational::new(oct, ForceLimits::symmetric(100.0));
        check("LimitedOperational::control", lim.control(t, &x, &v), |rep| rep.applied.iter().copied().collect());
    }

    /// The checked force limits on any numbers (a typed error or finite limits), the limited
    /// controller built from what they accept, and the hot paths' trigonometry (a NaN only for
    /// a non-finite argument, values in range otherwise).
    #[test]
    fn force_limits_and_trigonometry(
        lo in vec3(200.0), hi in vec3(200.0), lim in proptest::option::of(real(200.0)),
        h in real(1.0), t in real(20.0), x in pose(), v in vec3(10.0), a in real(1e3),
    ) {
        CALLS.fetch_add(2, Ordering::Relaxed);
        let built = [
            ForceLimits::new(lo, hi, h),
            ForceLimits::from_options(lim, Some(lo), None, h),
            ForceLimits::from_options(lim, None, Some(hi), h),
            ForceLimits::from_options(lim, None, None, h),
        ];
        for limits in built.into_iter().flatten() {
            finite("ForceLimits", limits.min.iter().chain(&limits.max).chain([&limits.horizon]));
            prop_assert!((0..3).all(|i| limits.min[i] < limits.max[i]) && limits.horizon >= 0.0);
            let r = Robot::reference();
            let reference = rpr3_core::reference::report::control_test2(&r.home_pose());
            let oct = OperationalComputedTorque { model: r, reference, gains: Gains::default() };
            let mut ctl = LimitedOperational::new(oct, limits);
            check("LimitedOperational::control (fuzzed limits)", ctl.control(t, &x, &v), |rep| {
                rep.applied.iter().copied().collect()
            });
        }
        let (sn, cs) = rpr3_core::math::sin_cos(a);
        let at = rpr3_core::math::atan2(a, h);
        if a.is_finite() {
            prop_assert!(sn.abs() <= 1.0 && cs.abs() <= 1.0);
        } else {
            prop_assert!(sn.is_nan() && cs.is_nan());
        }
        prop_assert!(at.is_nan() == (a.is_nan() || h.is_nan()));
        prop_assert!(at.is_nan() || at.abs() <= std::f64::consts::PI);
    }

    #[test]
    fn mobility_never_overflows(b in any::<u32>(), j1 in any::<u32>(), j2 in any::<u32>()) {
        CALLS.fetch_add(1, Ordering::Relaxed);
        let m = planar_mobility(b, j1, j2);
        prop_assert_eq!(m, 3 * b as i64 - 2 * j1 as i64 - j2 as i64);
    }
}

/// The cases, one by one.
#[test]
fn named_regressions() {
    let r = Robot::reference();
    // The hang: null_space_facts on 1e308 (the SVD was uncapped); now an argument error.
    assert!(matches!(
        r.null_space_facts(&Pose::new(1e308, 1e308, 1e308)),
        Err(KinematicsError::OutOfDomain {
            argument: "pose",
            index: 0,
            ..
        })
    ));
    // Silent non-finite results on finite extreme inputs: now argument errors.
    for x in [Pose::new(1e200, 0.0, 0.0), Pose::new(50.0, 30.0, 1e300)] {
        assert!(matches!(
            r.inverse_kinematics(&x),
            Err(KinematicsError::OutOfDomain { .. })
        ));
        assert!(matches!(
            r.mass_matrix(&x),
            Err(KinematicsError::OutOfDomain { .. })
        ));
        assert!(matches!(
            r.constraint_matrix(&x),
            Err(KinematicsError::OutOfDomain { .. })
        ));
    }
    let h = r.home_pose();
    assert!(matches!(
        r.kinetic_energy(&h, &Vec3::new(1e200, 0.0, 0.0)),
        Err(KinematicsError::OutOfDomain {
            argument: "velocity",
            ..
        })
    ));
    assert!(matches!(
        r.forward_dynamics(
            &h,
            &Vec3::zeros(),
            &Vec3::new(0.0, 1e308, 0.0),
            &Vec3::zeros()
        ),
        Err(KinematicsError::OutOfDomain {
            argument: "force",
            index: 1,
            ..
        })
    ));
    // planar_mobility used i32 arithmetic.
    assert_eq!(planar_mobility(u32::MAX, 0, 0), 3 * u32::MAX as i64);
}

/// The number of core calls made: with `--test-threads=1 --nocapture` this test runs last
/// (tests run in name order) and prints the total.
#[test]
fn zz_report_call_count() {
    eprintln!("fuzz: {} core calls", CALLS.load(Ordering::Relaxed));
}

/// Every recorded signal of a trajectory.
fn trajectory_values(t: &rpr3_core::Trajectory) -> Vec<f64> {
    t.values().collect()
}

proptest! {
    // A quarter of the budget: each case is a short run (at most 500 steps) of two forms.
    #![proptest_config(Config { cases: config().cases / 4, ..config() })]

    /// `simulate` and `simulate_into` on extreme settings, states and forces: a finite
    /// trajectory or a typed error (whose samples so far are finite too), the settings checked
    /// before anything is allocated; a trajectory reused after any of these runs gives the
    /// fresh run's values.
    #[test]
    fn simulation(
        x in pose(),
        v in vec3(5.0),
        f in vec3(50.0),
        duration in prop_oneof![3 => 0.0..0.05f64, 1 => proptest::sample::select(EXTREME.to_vec())],
        dt in prop_oneof![3 => 1e-4..1e-2f64, 1 => proptest::sample::select(EXTREME.to_vec())],
        kkt in any::<bool>(),
    ) {
        use rpr3_core::{ForceError, Form, SimulationSettings, Trajectory, simulate, simulate_into};
        thread_local! {
            static KEPT: std::cell::RefCell<Trajectory> = std::cell::RefCell::new(Trajectory::default());
        }
        let r = Robot::reference();
        let s = SimulationSettings {
            duration,
            dt,
            form: if kkt { Form::Kkt } else { Form::Minimal },
            ..Default::default()
        };
        let law = |_t: f64, _x: &Pose, _v: &Vec3| Ok::<_, ForceError>(f);
        let fresh = simulate(&r, &x, &v, law, &s);
        CALLS.fetch_add(1, Ordering::Relaxed);
        let fresh_values = match &fresh {
            Ok(t) => trajectory_values(t),
            Err(e) => trajectory_values(&e.trajectory),
        };
        finite("simulate", &fresh_values);
        KEPT.with(|kept| {
            let mut kept = kept.borrow_mut();
            let reused = simulate_into(&r, &x, &v, law, &s, &mut kept);
            CALLS.fetch_add(1, Ordering::Relaxed);
            // The same error (compared as text: an error may carry the NaN it names).
            assert_eq!(
                format!("{:?}", reused.err()),
                format!("{:?}", fresh.as_ref().err().map(|e| &e.error))
            );
            let values = trajectory_values(&kept);
            assert!(
                values.iter().zip(&fresh_values).all(|(a, b)| a.to_bits() == b.to_bits())
                    && values.len() == fresh_values.len(),
                "simulate_into differs from simulate"
            );
        });
    }
}
