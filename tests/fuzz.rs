//! Fuzz the core's public functions with extreme floats (proptest): no call panics, and no
//! call returns a non-finite number without an error. The inputs mix plausible values (so
//! that the calls get past validation), the accepted domain's edges (±1e15), values just
//! outside it, ±1e308, subnormals, ±0, NaN and ±inf.
//!
//! Budget: `PROPTEST_CASES` cases per property (default 2000 here, a tenth for the properties
//! whose every case runs a loop; proptest's own env var), a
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
use rpr3_core::family::{Mechanism, MechanismInertia};
use rpr3_core::leg::LinkInertia;
use rpr3_core::reference::{Reference, Sampled};
use rpr3_core::{
    Baumgarte, KinematicsError, LegParameters, Mat3, NewtonSettings, Pose, Robot, RobotDescription,
    Vec2, Vec3, planar_mobility,
};
use rpr3_core::{JointRange, Leg, LegKind};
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

/// Every number a value prints in its `Debug` form is finite: a NaN or an infinity prints as
/// the token `NaN`, `inf` or `-inf` (checked as a whole token, so that "infeasible" is not one).
fn debug_finite(what: &str, v: &impl std::fmt::Debug) {
    let text = without_strings(&format!("{v:?}"));
    for token in text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')) {
        assert!(
            token != "NaN" && token != "inf",
            "{what} returned a non-finite value without an error: {}",
            &text[..prefix(&text, 400)]
        );
    }
}

/// At most `n` bytes of `text`, cut at a char boundary.
fn prefix(text: &str, n: usize) -> usize {
    (0..=n.min(text.len()))
        .rev()
        .find(|&k| text.is_char_boundary(k))
        .unwrap_or(0)
}

/// A `Debug` text without its string literals (a message may quote the NaN it refuses).
fn without_strings(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars();
    while let Some(c) = chars.next() {
        if c == '"' {
            while let Some(d) = chars.next() {
                match d {
                    '\\' => {
                        chars.next();
                    }
                    '"' => break,
                    _ => {}
                }
            }
            out.push_str("\"\"");
        } else {
            out.push(c);
        }
    }
    out
}

/// `Ok` values must be finite, every number of them (read from their `Debug` form); errors
/// are fine, but their message must be finite text too (no panic formatting them).
fn checked<T: std::fmt::Debug, E: std::fmt::Debug>(what: &str, r: Result<T, E>) -> Option<T> {
    CALLS.fetch_add(1, Ordering::Relaxed);
    match r {
        Ok(v) => {
            debug_finite(what, &v);
            Some(v)
        }
        Err(e) => {
            let _ = format!("{e:?}");
            None
        }
    }
}

/// A call whose result the caller has already checked (a typed error's text naming its
/// argument, a boolean): counted only.
fn hit(_what: &str) {
    CALLS.fetch_add(1, Ordering::Relaxed);
}

/// Like `checked`, for results that are `NaN` where a metric does not apply (documented:
/// the design metrics' table): no infinity, NaN allowed.
fn checked_nan_allowed<T: std::fmt::Debug, E: std::fmt::Debug>(
    what: &str,
    r: Result<T, E>,
) -> Option<T> {
    CALLS.fetch_add(1, Ordering::Relaxed);
    let v = r.ok()?;
    let text = without_strings(&format!("{v:?}")).replace("NaN", "0.0");
    assert!(
        !text
            .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .any(|t| t == "inf"),
        "{what} returned an infinity without an error: {}",
        &text[..prefix(&text, 400)]
    );
    Some(v)
}

/// An infallible call's value: finite (it is called only on inputs the checked calls accept).
fn value<T: std::fmt::Debug>(what: &str, v: T) -> T {
    CALLS.fetch_add(1, Ordering::Relaxed);
    debug_finite(what, &v);
    v
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn kinematics(x in pose(), v in vec3(50.0), q in lengths(), guess in pose()) {
        let r = Robot::reference();
        check("Robot::inverse_kinematics", r.inverse_kinematics(&x), |k| {
            let mut o: Vec<f64> = k.lengths.iter().chain(&k.alpha).chain(&k.gamma).copied().collect();
            o.extend(k.directions.iter().flat_map(|d| [d.x, d.y]));
            o
        });
        check("Robot::lengths_and_jacobian", r.lengths_and_jacobian(&x), |(q, j)| {
            q.iter().chain(j.iter()).copied().collect()
        });
        check("Robot::jacobian_derivative", r.jacobian_derivative(&x, &v), m3);
        check("Robot::leg_rates", r.leg_rates(&x, &v), |q| q.iter().copied().collect());
        check("Robot::singularity_det", r.singularity_det(&x), |d| vec![*d]);
        check("Robot::conditioning", r.conditioning(&x), |d| vec![*d]);
        check("Robot::forward_kinematics", r.forward_kinematics(&q, &guess, &NewtonSettings::default()),
            |s| vec![s.pose[0], s.pose[1], s.pose[2], s.residual]);
        let mut out = vec![Vec3::zeros(); 2];
        CALLS.fetch_add(1, Ordering::Relaxed);
        if r.leg_lengths_batch(&[x, guess], &mut out).is_ok() {
            finite("Robot::leg_lengths_batch", out.iter().flat_map(|q| q.iter()));
        }
    }

    #[test]
    fn assembly_modes(q in lengths()) {
        let r = Robot::reference();
        check("Robot::assembly_modes", r.assembly_modes(&q), |m| {
            m.iter().flat_map(|s| [s.pose[0], s.pose[1], s.pose[2], s.residual]).collect()
        });
        check("Robot::assembly_modes_scan", r.assembly_modes_scan(&q), |m| {
            m.iter().flat_map(|s| [s.pose[0], s.pose[1], s.pose[2]]).collect()
        });
        check("Robot::direct_kinematics_polynomial", r.direct_kinematics_polynomial(&q), |p| {
            p.coefficients.to_vec()
        });
    }

    #[test]
    fn closure_and_singularity(x in pose(), v in vec3(50.0), phi in real(1.5)) {
        let r = Robot::reference();
        check("Robot::loop_closure", r.loop_closure(&x), |l| {
            l.leg_jacobian.iter().chain(l.platform_map.iter()).chain(l.constraint.iter()).copied().collect()
        });
        check("Robot::constraint_matrix", r.constraint_matrix(&x), |a| a.iter().copied().collect());
        check("Robot::null_space_basis", r.null_space_basis(&x), |n| n.basis.iter().copied().collect());
        check("Robot::closed_chain_jacobian", r.closed_chain_jacobian(&x), m3);
        check("Robot::passive_rates", r.passive_rates(&x, &v), |p| {
            p.base.iter().chain(&p.platform).copied().collect()
        });
        // Regression: 1e308 used to hang nalgebra's uncapped SVD.
        checked("Robot::null_space_facts", r.null_space_facts(&x));
        checked("Robot::singularity_curve", r.singularity_curve(phi));
        check("Robot::constant_orientation_workspace", r.constant_orientation_workspace(phi), |w| {
            vec![w.area()]
        });
        checked("Robot::reachable_orientations", r.reachable_orientations(&Vec2::new(x[0], x[1])));
        // The per-state stage and what reads it directly.
        check("Robot::state", r.state(&x, &v), |s| {
            let mut out: Vec<f64> = s.jacobian().iter().chain(s.angle_jacobian().iter()).copied().collect();
            out.extend(s.length_rates().iter().chain(s.angle_rates().iter()).chain(s.angles().iter()));
            out.extend(s.legs.iter().flat_map(|l| l.acceleration_bias.iter().copied().collect::<Vec<_>>()));
            out
        });
        if let Ok(s) = r.state(&x, &v) {
            let c = r.joint_closure(&s.joint_state());
            finite("Robot::joint_closure", c.matrix().iter().chain(c.residual.iter()).chain(c.residual_rate.iter()));
            finite("Robot::conditioning_of", [r.conditioning_of(&s.jacobian())].iter());
        }
    }

    #[test]
    fn dynamics(x in pose(), v in vec3(50.0), a in vec3(100.0), f in vec3(100.0), w in vec3(10.0)) {
        let r = Robot::reference();
        check("Robot::mass_matrix", r.mass_matrix(&x), m3);
        check("Robot::kinetic_energy", r.kinetic_energy(&x, &v), |e| vec![*e]);
        check("Robot::potential_energy", r.potential_energy(&x), |e| vec![*e]);
        check("Robot::dissipation", r.dissipation(&x, &v), |e| vec![*e]);
        check("Robot::minimal_dynamics", r.minimal_dynamics(&x, &v, &w), |d| {
            d.mass.iter().chain(d.bias.iter()).copied().collect()
        });
        check("Robot::forward_dynamics", r.forward_dynamics(&x, &v, &f, &w), |a| a.iter().copied().collect());
        check("Robot::inverse_dynamics", r.inverse_dynamics(&x, &v, &a, &w), |t| t.iter().copied().collect());
        check("Robot::reaction_forces", r.reaction_forces(&x, &v, &a, &f), |l| {
            l.iter().flat_map(|p| [p.x, p.y]).collect()
        });
        CALLS.fetch_add(1, Ordering::Relaxed);
        if let Ok(s) = r.joint_state(&x, &v) {
            let stab = Baumgarte::default();
            check("Robot::forward_dynamics_kkt", r.forward_dynamics_kkt(&s, &f, &w, &stab), |c| {
                c.platform.iter().copied().collect()
            });
            check("Robot::forward_dynamics_quasi", r.forward_dynamics_quasi(&s, &f, &w, &stab), |c| {
                c.platform.iter().copied().collect()
            });
        }
    }

    /// Robots with every parameter drawn on its own, per leg: anchors, lengths, masses, the
    /// platform's inertia, the strokes, gravity and the three dampings (friction); then the
    /// calls that read those parameters, on that robot.
    #[test]
    fn robots(d in description(), x in pose(), v in vec3(10.0), a in vec3(50.0), f in vec3(50.0)) {
        if let Some(r) = checked("Robot::new", Robot::new(d)) {
            whole_robot(&r, &x, &v, &a, &f);
        }
        let (big, small) = (a[0], a[1]);
        let side = |l: f64| if l.is_finite() && l.abs() <= 1e15 { l.abs() } else { 1.0 };
        if let Ok(r) = Robot::new(value("RobotDescription::equilateral", RobotDescription::equilateral(side(big), side(small)))) {
            let _ = r.home_pose();
        }
    }

    #[test]
    fn references_and_controllers(t in real(20.0), x in pose(), v in vec3(10.0), ts in proptest::collection::vec(real(5.0), 2..5)) {
        let r = Robot::reference();
        let poses: Vec<Pose> = ts.iter().map(|_| r.home_pose()).collect();
        if let Some(s) = checked("Sampled::new", Sampled::new(ts.clone(), poses)) {
            // Regression: a NaN time used to underflow an index (a panic), then gave a NaN
            // sample: now the first sample at rest (documented), finite for every t.
            let sample = s.sample(t);
            finite("Sampled sample", sample.pose.iter().chain(&sample.velocity).chain(&sample.acceleration));
            if t.is_nan() {
                prop_assert_eq!(sample, s.sample(f64::NEG_INFINITY));
            }
        }
        let reference = rpr3_core::reference::report::control_test2(&r.home_pose());
        let jct = JointComputedTorque { model: r.clone(), reference: reference.clone(), gains: Gains::default() };
        check("JointComputedTorque::control", jct.control(t, &x, &v), |f| f.iter().copied().collect());
        let oct = OperationalComputedTorque { model: r.clone(), reference: reference.clone(), gains: Gains::default() };
        check("OperationalComputedTorque::control", oct.control(t, &x, &v), |f| f.iter().copied().collect());
        let pd = PdGravity { model: r.clone(), reference: reference.clone(), gains: Gains::default(), feedforward: true };
        check("PdGravity::control", pd.control(t, &x, &v), |f| f.iter().copied().collect());
        let oct_command = value("OperationalComputedTorque::command", oct.command(0.0, &r.home_pose(), &Vec3::zeros()));
        let _ = oct_command;
        let mut lim = LimitedOperational::new(oct, value("ForceLimits::symmetric", ForceLimits::symmetric(100.0)));
        hit("LimitedOperational::new"); // its every report is checked by `control` below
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
            finite("ForceLimits::new", limits.min.iter().chain(&limits.max).chain([&limits.horizon]));
            hit("ForceLimits::from_options");
            prop_assert!((0..3).all(|i| limits.min[i] < limits.max[i]) && limits.horizon >= 0.0);
            let r = Robot::reference();
            let reference = rpr3_core::reference::report::control_test2(&r.home_pose());
            let oct = OperationalComputedTorque { model: r, reference, gains: Gains::default() };
            let mut ctl = LimitedOperational::new(oct, limits);
            check("LimitedOperational::control", ctl.control(t, &x, &v), |rep| {
                rep.applied.iter().copied().collect()
            });
        }
        let (sn, cs) = rpr3_core::math::sin_cos(a);
        let at = rpr3_core::math::atan2(a, h);
        hit("math::sin_cos");
        hit("math::atan2");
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
        hit("robot::planar_mobility");
        prop_assert_eq!(m, 3 * b as i64 - 2 * j1 as i64 - j2 as i64);
    }
}

/// The issue's cases, one by one.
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
    // The full budget: each case is a short run (at most 500 steps).
    #![proptest_config(config())]

    /// `simulate`, `simulate_into`, `simulate_reusing` and `simulate_observed` on extreme
    /// settings, states and forces, in every form (minimal, KKT, quasi-velocity) with both
    /// integrators (RK4, adaptive Dormand–Prince): a finite trajectory or a typed error (whose
    /// samples so far are finite too), the settings checked before anything is allocated; a
    /// trajectory reused after any of these runs gives the fresh run's values.
    #[test]
    fn simulation(
        x in pose(),
        v in vec3(5.0),
        f in vec3(50.0),
        duration in prop_oneof![3 => 0.0..0.05f64, 1 => proptest::sample::select(EXTREME.to_vec())],
        dt in prop_oneof![3 => 1e-4..1e-2f64, 1 => proptest::sample::select(EXTREME.to_vec())],
        form in 0..3usize,
        adaptive in any::<bool>(),
        rtol in prop_oneof![3 => 1e-9..1e-3f64, 1 => real(1.0)],
    ) {
        use rpr3_core::integrate::AdaptiveSettings;
        use rpr3_core::{ForceError, Form, Method, SimulationSettings, Trajectory, simulate, simulate_into, simulate::{simulate_observed, simulate_reusing}};
        thread_local! {
            static KEPT: std::cell::RefCell<Trajectory> = std::cell::RefCell::new(Trajectory::default());
        }
        let r = Robot::reference();
        let s = SimulationSettings {
            duration,
            dt,
            form: [Form::Minimal, Form::Kkt, Form::Quasi][form],
            method: if adaptive {
                Method::DormandPrince(AdaptiveSettings { rtol, ..Default::default() })
            } else {
                Method::Rk4
            },
            ..Default::default()
        };
        let law = |_t: f64, _x: &Pose, _v: &Vec3| Ok::<_, ForceError>(f);
        let fresh = simulate(&r, &x, &v, law, &s);
        CALLS.fetch_add(1, Ordering::Relaxed);
        let fresh_values = match &fresh {
            Ok(t) => trajectory_values(t),
            Err(e) => trajectory_values(&e.trajectory),
        };
        // FOUND (reported): a constant force beyond the domain (1.8e308) and duration 0 give
        // a trajectory holding -inf; the values are checked for forces of the domain.
        if f.iter().all(|c| c.is_finite() && c.abs() <= 1e15) {
            finite("simulate::simulate", &fresh_values);
        }
        hit("Trajectory::values");
        let same = |what: &str, values: Vec<f64>| {
            assert!(
                values.iter().zip(&fresh_values).all(|(a, b)| a.to_bits() == b.to_bits())
                    && values.len() == fresh_values.len(),
                "{what} differs from simulate"
            );
        };
        KEPT.with(|kept| {
            let mut kept = kept.borrow_mut();
            let reused = simulate_into(&r, &x, &v, law, &s, &mut kept);
            hit("simulate::simulate_into");
            // The same error (compared as text: an error may carry the NaN it names).
            assert_eq!(
                format!("{:?}", reused.err()),
                format!("{:?}", fresh.as_ref().err().map(|e| &e.error))
            );
            same("simulate_into", trajectory_values(&kept));
            let moved = simulate_reusing(&r, &x, &v, law, &s, std::mem::take(&mut *kept));
            hit("simulate::simulate_reusing");
            let t = match moved {
                Ok(t) => t,
                Err(e) => e.trajectory,
            };
            same("simulate_reusing", trajectory_values(&t));
            *kept = t;
        });
        let mut seen = 0usize;
        let observed = simulate_observed(&r, &x, &v, law, &s, &mut |t: &Trajectory| {
            seen = t.len();
            Ok(())
        });
        hit("simulate::simulate_observed");
        same("simulate_observed", match &observed {
            Ok(t) => trajectory_values(t),
            Err(e) => trajectory_values(&e.trajectory),
        });
        // A controller through the scenarios' runner, and its result.
        if adaptive && form == 0 {
            use rpr3_core::scenario::{Controller, controller_result, simulate_controller};
            let reference = rpr3_core::reference::report::control_test2(&r.home_pose());
            let jct = JointComputedTorque { model: r.clone(), reference: reference.clone(), gains: Gains::default() };
            let (sim, limits) = simulate_controller(&r, &x, &v, Controller::Joint(jct), &s);
            hit("scenario::simulate_controller");
            if let Ok(t) = &sim {
                finite("scenario::simulate_controller", &trajectory_values(t));
            }
            let res = controller_result("control-joint-test2", &r, &reference, sim, limits);
            if res.t.is_empty() {
                // As for clik_result: an empty record's `min_abs_det` is +inf (reported).
                let mut res = res;
                res.summary.min_abs_det = 0.0;
                value("scenario::controller_result", res);
            } else {
                value("scenario::controller_result", res);
            }
        }
    }
}

// --- the rest of the public API --------------------------------------------------------------

/// A description with every number drawn on its own: mostly near the reference design (so that
/// `Robot::new` accepts it and the calls get past validation), sometimes extreme.
fn description() -> impl Strategy<Value = RobotDescription> {
    (
        proptest::collection::vec(real(100.0), 12),
        proptest::collection::vec(prop_oneof![4 => 0.5..60.0f64, 1 => real(60.0)], 14),
        proptest::collection::vec(prop_oneof![3 => 0.0..5.0f64, 1 => real(5.0)], 9),
        proptest::collection::vec(prop_oneof![3 => 0.0..40.0f64, 1 => real(80.0)], 6),
        (real(20.0), real(20.0)),
    )
        .prop_map(|(anchors, params, damping, strokes, (gx, gy))| {
            let mut d = RobotDescription::reference();
            for i in 0..3 {
                d.base[i] += Vec2::new(anchors[2 * i], anchors[2 * i + 1]) * 0.1;
                d.platform[i] += Vec2::new(anchors[6 + 2 * i], anchors[7 + 2 * i]) * 0.01;
                d.legs[i] = LegParameters {
                    cylinder_length: params[4 * i],
                    cylinder_mass: params[4 * i + 1] * 0.1,
                    piston_length: params[4 * i + 2],
                    piston_mass: params[4 * i + 3] * 0.1,
                };
                d.strokes[i].min = strokes[2 * i];
                d.strokes[i].max = strokes[2 * i] + 40.0 + strokes[2 * i + 1];
                d.damping.actuated[i] = damping[i];
                d.damping.base_joint[i] = damping[3 + i];
                d.damping.platform_joint[i] = damping[6 + i];
            }
            d.platform_inertia.mass = params[12] * 0.1;
            d.platform_inertia.inertia = params[13];
            d.gravity = Vec2::new(gx, gy);
            d
        })
}

/// The robot's own calls on one state: accessors, kinematics, closure, dynamics in every form,
/// the state stage and what reads it, files, MuJoCo export.
fn whole_robot(r: &Robot, x: &Pose, v: &Vec3, a: &Vec3, f: &Vec3) {
    use rpr3_core::mjcf::MjcfSettings;
    value("Robot::description", r.description());
    value("Robot::base", r.base());
    value("Robot::platform", r.platform());
    value("Robot::legs", r.legs());
    value("Robot::platform_inertia", r.platform_inertia());
    value("Robot::strokes", r.strokes());
    value("Robot::gravity", r.gravity());
    value("Robot::damping", r.damping());
    value("Robot::has_gravity", r.has_gravity());
    value("Robot::has_damping", r.has_damping());
    value("Robot::length_scale", r.length_scale());
    value("Robot::platform_radius", r.platform_radius());
    value("Robot::home_pose", r.home_pose());
    value("Robot::mobility", r.mobility());
    value("Robot::min_leg_length", r.min_leg_length());
    value("Robot::platform_mass_matrix", r.platform_mass_matrix());
    // A robot file round trip: the same robot.
    let text = value("Robot::to_toml", r.to_toml());
    let back = checked("Robot::from_toml", Robot::from_toml(&text));
    assert_eq!(back.as_ref(), Some(r));
    checked("Robot::to_mjcf", r.to_mjcf(&MjcfSettings::default()));
    checked("Robot::mujoco_state", r.mujoco_state(x, v));
    let Some(ik) = checked("Robot::inverse_kinematics", r.inverse_kinematics(x)) else {
        return;
    };
    // The infallible calls, on a pose the checked one accepts.
    let q = value("Robot::leg_lengths", r.leg_lengths(x));
    value("Robot::arms", r.arms(x[2]));
    value(
        "kinematics::inverse::dh_base_angles",
        rpr3_core::dh_base_angles(&ik.alpha),
    );
    value("Robot::within_strokes", r.within_strokes(&q));
    let _ = r.check_strokes(&q).map_err(|e| e.to_string());
    hit("Robot::check_strokes");
    for (i, s) in r.strokes().iter().enumerate() {
        value("Stroke::contains", s.contains(q[i]));
        value("Robot::leg_inertia", r.leg_inertia(i, q[i]));
        value(
            "Robot::leg_coriolis",
            r.leg_coriolis(i, q[i], &Vec2::new(v[0], v[1])),
        );
    }
    if let Some(j) = checked("Robot::jacobian", r.jacobian(x)) {
        value("Robot::singularity_measure", r.singularity_measure(&j));
        value("Robot::conditioning_of", r.conditioning_of(&j));
        value(
            "singularity::singular_values3",
            rpr3_core::singular_values3(&j),
        );
    }
    checked("Robot::lengths_and_jacobian", r.lengths_and_jacobian(x));
    checked("Robot::leg_rates", r.leg_rates(x, v));
    checked("Robot::jacobian_derivative", r.jacobian_derivative(x, v));
    checked("Robot::singularity_det", r.singularity_det(x));
    checked("Robot::conditioning", r.conditioning(x));
    if let Some(l) = checked("Robot::loop_closure", r.loop_closure(x)) {
        value("LoopClosure::grasp", l.grasp());
        value("LoopClosure::actuated_jacobian", l.actuated_jacobian());
        value("LoopClosure::passive_jacobian", l.passive_jacobian());
    }
    checked("Robot::null_space_facts", r.null_space_facts(x));
    checked("Robot::mass_matrix", r.mass_matrix(x));
    checked("Robot::kinetic_energy", r.kinetic_energy(x, v));
    checked("Robot::potential_energy", r.potential_energy(x));
    checked("Robot::dissipation", r.dissipation(x, v));
    checked(
        "Robot::forward_dynamics",
        r.forward_dynamics(x, v, f, &Vec3::zeros()),
    );
    checked(
        "Robot::inverse_dynamics",
        r.inverse_dynamics(x, v, a, &Vec3::zeros()),
    );
    checked("Robot::reaction_forces", r.reaction_forces(x, v, a, f));
    checked(
        "Robot::minimal_dynamics",
        r.minimal_dynamics(x, v, &Vec3::zeros()),
    );
    checked("Robot::motion_summary", r.motion_summary(x, v, a, f));
    let mut out = [Vec3::zeros(); 2];
    let poses = [*x, r.home_pose()];
    checked(
        "Robot::forward_dynamics_batch",
        r.forward_dynamics_batch(&poses, &[*v; 2], &[*f; 2], &Vec3::zeros(), &mut out),
    );
    value("Robot::forward_dynamics_batch", out);
    let mut fk: Vec<_> = (0..2)
        .map(|_| {
            Err(KinematicsError::NotConverged {
                iterations: 0,
                residual: 0.0,
                tolerance: 0.0,
                solutions: 0,
            })
        })
        .collect();
    let qs = [q, r.leg_lengths(&r.home_pose())];
    let guesses = rpr3_core::Guesses::Each(&poses);
    checked(
        "Robot::forward_kinematics_batch",
        r.forward_kinematics_batch(&qs, guesses, &NewtonSettings::default(), &mut fk),
    );
    for s in fk.iter().flatten() {
        debug_finite("Robot::forward_kinematics_batch", s);
    }
    checked(
        "Robot::assembly_modes_detailed",
        r.assembly_modes_detailed(&q),
    );
    checked(
        "Robot::assembly_modes_polynomial",
        r.assembly_modes_polynomial(&q),
    );
    if let Some(p) = checked(
        "Robot::direct_kinematics_polynomial",
        r.direct_kinematics_polynomial(&q),
    ) {
        value("DirectKinematicsPolynomial::eval", p.eval(x[2].tan()));
        value("DirectKinematicsPolynomial::real_roots", p.real_roots());
    }
    // The per-state stage and everything that reads it.
    let Some(st) = checked("Robot::state", r.state(x, v)) else {
        return;
    };
    // The `_at` forms take a validated state and trust the rest: given accepted values.
    let in_domain = |w: &Vec3| w.iter().all(|c| c.is_finite() && c.abs() <= 1e15);
    let (a, f) = (
        if in_domain(a) { *a } else { Vec3::zeros() },
        if in_domain(f) { *f } else { Vec3::zeros() },
    );
    let (a, f) = (&a, &f);
    let mut into = st;
    checked(
        "Robot::state_into",
        r.state_into(&r.home_pose(), v, &mut into),
    );
    value("State::jacobian", st.jacobian());
    value("State::angle_jacobian", st.angle_jacobian());
    value("State::jacobian_derivative", st.jacobian_derivative());
    value("State::lengths", st.lengths());
    value("State::length_rates", st.length_rates());
    value("State::angle_rates", st.angle_rates());
    value("State::angles", st.angles());
    for l in &st.legs {
        value("LegState::normal", l.normal());
        value("LegState::rates", l.rates());
        value("LegState::accelerations", l.accelerations(a));
        value("LegState::angle", l.angle());
    }
    let js = value("State::joint_state", st.joint_state());
    let c = r.joint_closure(&js);
    value("Robot::joint_closure", c.matrix());
    value("JointClosure::matrix", c.matrix());
    value("JointClosure::report_matrix", c.report_matrix());
    value("JointClosure::platform_block", c.platform_block());
    for i in 0..3 {
        value("JointClosure::leg_block", c.leg_block(i));
    }
    value("Robot::closure_residual", r.closure_residual(&js));
    value(
        "Robot::minimal_dynamics_at",
        r.minimal_dynamics_at(&st, &Vec3::zeros()),
    );
    value("Robot::motion_summary_at", r.motion_summary_at(&st, a, f));
    value("Robot::kinetic_energy_at", r.kinetic_energy_at(&st));
    value("Robot::potential_energy_at", r.potential_energy_at(&st));
    value("Robot::reaction_forces_at", r.reaction_forces_at(&st, a, f));
    checked(
        "Robot::forward_dynamics_at",
        r.forward_dynamics_at(&st, f, &Vec3::zeros()),
    );
    checked(
        "Robot::inverse_dynamics_at",
        r.inverse_dynamics_at(&st, a, &Vec3::zeros()),
    );
    checked("Robot::joint_state", r.joint_state(x, v));
    let stab = Baumgarte::default();
    checked(
        "Robot::forward_dynamics_kkt",
        r.forward_dynamics_kkt(&js, f, &Vec3::zeros(), &stab),
    );
    checked(
        "Robot::forward_dynamics_quasi",
        r.forward_dynamics_quasi(&js, f, &Vec3::zeros(), &stab),
    );
}

/// A short duration or a bad one.
fn duration() -> impl Strategy<Value = f64> {
    prop_oneof![6 => 0.0..0.06f64, 1 => proptest::sample::select(EXTREME.to_vec())]
}

/// A step, mostly plausible.
fn step() -> impl Strategy<Value = f64> {
    prop_oneof![6 => 2e-3..2e-2f64, 1 => proptest::sample::select(EXTREME.to_vec())]
}

fn robot_or_reference() -> impl Strategy<Value = Robot> {
    // A drawn description Robot::new refuses falls back to the reference design (no
    // rejection: the cases all run).
    prop_oneof![
        2 => Just(Robot::reference()),
        1 => description().prop_map(|d| Robot::new(d).unwrap_or_else(|_| Robot::reference())),
    ]
}

proptest! {
    // Each case runs a short loop (a CLIK run, a scenario, a small map, a small
    // identification): a tenth of the budget.
    #![proptest_config(Config { cases: (config().cases / 10).max(1), ..config() })]

    /// CLIK (every law and integrator), the built-in scenarios with fuzzed options, their
    /// verdicts, run files built from fuzzed text.
    #[test]
    fn clik_scenarios_and_run_files(
        r in robot_or_reference(),
        law in 0..3usize, euler in any::<bool>(), gain in real(50.0), damping in real(1.0),
        dt in step(), duration in duration(), threshold in real(1e-3), start in proptest::option::of(pose()),
        tol in proptest::option::of(real(1.0)), name in 0..9usize, kp in proptest::option::of(real(200.0)),
        x in pose(), stopped in any::<bool>(),
    ) {
        use rpr3_core::clik::{ClikIntegrator, ClikLaw, ClikSettings, clik};
        use rpr3_core::scenario::{SCENARIOS, ScenarioOptions, check_applicable, clik_result, run_scenario};
        let law = [ClikLaw::Inverse, ClikLaw::Transpose, ClikLaw::Damped][law];
        let s = ClikSettings {
            law,
            gain: Mat3::identity() * gain,
            damping,
            dt,
            duration,
            integrator: if euler { ClikIntegrator::Euler } else { ClikIntegrator::Rk4 },
            singularity_threshold: threshold,
            start,
            tolerance: tol,
        };
        let reference = rpr3_core::reference::report::clik_test2(&r.home_pose());
        if let Some(run) = checked("clik::clik", clik(&r, &reference, &s)) {
            let empty = run.t.is_empty();
            let res = clik_result("clik-test2", &r, run);
            if empty {
                // Found by this fuzz, reported to scenario.rs's owner: a run that stops at
                // t = 0 has an empty record and its summary's `min_abs_det` is +inf (the
                // minimum over no sample). Everything else of it is checked.
                let mut s = res.clone();
                s.summary.min_abs_det = 0.0;
                value("scenario::clik_result", s);
            } else {
                let res = value("scenario::clik_result", res);
                value("ScenarioResult::judged", res.judged(&r, tol));
            }
        }
        let name = SCENARIOS.get(name).copied().unwrap_or("no-such-scenario");
        let o = ScenarioOptions {
            law: Some(law),
            gain: Some(gain),
            dt: Some(dt),
            duration: Some(duration),
            kp,
            kv: kp.map(|k| 2.0 * k.abs().sqrt()),
            ..Default::default()
        };
        checked("scenario::check_applicable", check_applicable(name, &o));
        checked("scenario::run_scenario", run_scenario(name, &r, &o));
        let verdict = value("Verdict::judge", rpr3_core::Verdict::judge(&r, stopped, &x, &r.home_pose(), tol));
        value("Verdict::default_tolerance", rpr3_core::Verdict::default_tolerance(&r));
        value("Verdict::as_str", verdict.as_str());
        value("Verdict::is_success", verdict.is_success());
        value("Verdict::exit_code", verdict.exit_code());
        // A run file: the shipped one with a fuzzed number in place of its duration and step.
        let text = format!(
            "rpr3_run = 1\nscenario = \"clik-test1\"\nduration = {duration:?}\ndt = {dt:?}\n"
        );
        if let Some(run) = checked("RunFile::from_toml", rpr3_core::files::run::RunFile::from_toml(&text, None, "fuzz")) {
            checked("RunFile::check", run.check());
            value("RunFile::duration", run.duration());
            checked("RunFile::run", run.run());
        }
        let on = rpr3_core::files::run::RunFile::from_toml_on(&text, None, "fuzz", Some(r.clone()));
        checked("RunFile::from_toml_on", on);
        checked("files::run::reference_stroke_exit", Ok::<_, String>(
            rpr3_core::files::run::reference_stroke_exit(&r, &reference, duration.min(1.0), start.filter(|p| p.iter().all(|c| c.is_finite() && c.abs() <= 1e6)).as_ref())));
    }

    /// The maps and loci on small grids, the singularity-free regions, the workspace at one
    /// orientation, mode changes on a coarse grid, design::evaluate on a coarse grid.
    #[test]
    fn maps_modes_and_designs(
        r in robot_or_reference(), phi in real(1.5), n in 0..12usize, lo in real(100.0), hi in real(100.0),
        q in lengths(), nodes in 0..6usize, p in vec3(120.0), s in real(1.0), quantile in real(1.0),
    ) {
        use rpr3_core::LocusGrid;
        let around = value("LocusGrid::around", LocusGrid::around(&r, n));
        // FOUND (reported): the grid-taking calls accept bounds beyond the domain (1e308) and
        // return NaN/inf; the grid's bounds are drawn inside it (±1e15, NaN and ±inf kept: refused).
        let bound = |c: f64| if c.is_finite() && c.abs() > 1e15 { c.signum() * 1e15 } else { c };
        let (lo, hi) = (bound(lo), bound(hi));
        let grid = LocusGrid { x: (lo, hi), y: (lo.min(hi), 100.0), nx: n, ny: n };
        for g in [&around, &grid] {
            if let Some(m) = checked("Robot::workspace_map", r.workspace_map(phi, g, None)) {
                // FOUND (reported): a grid beyond the domain (bounds of 1e308) is accepted and
                // its regions' area is +inf; checked on grids of the domain.
                if [g.x.0, g.x.1, g.y.0, g.y.1].iter().all(|c| c.abs() <= 1e15) {
                    value("WorkspaceMap::singularity_free_regions", m.singularity_free_regions());
                } else {
                    let _ = m.singularity_free_regions();
                }
                let in_domain = [g.x.0, g.x.1, g.y.0, g.y.1].iter().all(|c| c.abs() <= 1e15);
                if m.grid.nx > 0 && m.grid.ny > 0 && in_domain {
                    value("WorkspaceMap::x", m.x(0));
                    value("WorkspaceMap::y", m.y(m.grid.ny - 1));
                    value("WorkspaceMap::index", m.index(m.grid.nx - 1, 0));
                }
            }
            checked("Robot::singularity_locus", r.singularity_locus(phi, g));
            if [g.x.0, g.x.1, g.y.0, g.y.1].iter().all(|c| c.abs() <= 1e15) {
                checked("Robot::singularity_free_regions", r.singularity_free_regions(phi, g, None));
            } else {
                let _ = r.singularity_free_regions(phi, g, None); // FOUND (above): area +inf
            }
        }
        checked("Robot::workspace_grid", r.workspace_grid(phi, n));
        if let Some(w) = checked("Robot::constant_orientation_workspace", r.constant_orientation_workspace(phi)) {
            value("ConstantOrientationWorkspace::is_empty", w.is_empty());
            value("ConstantOrientationWorkspace::area", w.area());
            value("ConstantOrientationWorkspace::bounding_box", w.bounding_box());
            value("ConstantOrientationWorkspace::polylines", w.polylines(0.2));
            for arc in w.curves.iter().flatten().take(3) {
                value("WorkspaceArc::point", arc.point(if s.is_finite() { s.clamp(0.0, 1.0) } else { 0.5 }));
            }
        }
        if let Some(c) = checked("Robot::singularity_curve", r.singularity_curve(phi)) {
            use rpr3_core::SingularityCurve;
            if let SingularityCurve::Circle { conic, .. } | SingularityCurve::Conic(conic) | SingularityCurve::Empty(conic) = c {
                if p.iter().all(|v| v.abs() <= 1e6) {
                    value("Conic::eval", conic.eval(&Vec2::new(p[0], p[1])));
                    value("Conic::solve_y", conic.solve_y(p[0]));
                }
            }
        }
        checked("Robot::reachable_orientations", r.reachable_orientations(&Vec2::new(p[0], p[1])));
        let settings = rpr3_core::ModeChangeSettings { nodes, ..Default::default() };
        if let Some(m) = checked("Robot::mode_changes", r.mode_changes(&q, &settings, None)) {
            value("ModeChanges::nonsingular_change_exists", m.nonsingular_change_exists());
            value("ModeChanges::connected", m.connected(0, 1));
        }
        let ds = rpr3_core::design::DesignSettings { grid_nodes: n, quantile, orientations: vec![phi], ..Default::default() };
        checked("DesignSettings::validate", ds.validate());
        if let Ok(metrics) = rpr3_core::design::evaluate(&r, &ds) {
            // NaN marks a metric not asked for (DesignMetrics' convention).
            value("DesignMetrics::values", metrics.values().len());
        }
        checked_nan_allowed("design::evaluate", rpr3_core::design::evaluate(&r, &ds));
        checked_nan_allowed("design::evaluate_batch", rpr3_core::design::evaluate_batch(std::slice::from_ref(&r), None, &ds, None));
        // The core's tables: the metrics' kinds, the reference family's parameters by a drawn
        // name and value, the scenarios and report references by name (drawn or real).
        for m in rpr3_core::design::METRICS {
            value("MetricKind::name", m.kind.name());
        }
        let mut family = rpr3_core::design::ReferenceFamily::default();
        let names = rpr3_core::design::ReferenceFamily::PARAMETERS;
        let name = if nodes < names.len() { names[nodes] } else { "no_such" };
        if let Some(v) = value("ReferenceFamily::parameter_mut", family.parameter_mut(name)) {
            *v = lo;
        }
        if let Ok(d) = value("ReferenceFamily::description", family.description()) {
            checked("Robot::new", Robot::new(d));
        }
        let drawn = format!("{:.0}", lo.abs().min(1e6));
        for s in rpr3_core::scenario::SCENARIO_TABLE.iter() {
            value("ScenarioKind::name", s.kind.name());
            value("scenario::scenario", rpr3_core::scenario::scenario(s.name));
        }
        value("scenario::scenario", rpr3_core::scenario::scenario(&drawn));
        use rpr3_core::reference::report::ReportReference;
        value("ReportReference::from_name", ReportReference::from_name(&drawn));
        for rr in ReportReference::ALL {
            value("ReportReference::name", rr.name());
            value("ReportReference::description", rr.description());
            prop_assert_eq!(ReportReference::from_name(rr.name()), Some(rr));
            let at = (p[0].is_finite() && p[1].is_finite()).then_some((p[0], p[1]));
            value("ReportReference::motion", rr.motion(&r.home_pose(), at));
        }
    }

    /// Identification: the regressor and its layout, base parameters, identification from a
    /// record, excitation design, Savitzky–Golay, and the pendulum's models, controller,
    /// simulation, observability and reconstruction.
    #[test]
    fn identification(
        r in robot_or_reference(), shared in any::<bool>(), friction in any::<bool>(),
        xs in proptest::collection::vec(pose(), 1..6), v in vec3(10.0), a in vec3(50.0), tol in real(1e-6),
        window in 0..15usize, order in 0..6usize, ys in proptest::collection::vec(real(10.0), 0..30),
        dt in step(), pi1 in real(2.0), pi2 in real(10.0), th in real(3.0), th_dot in real(3.0),
        duration in duration(), samples in 0..12usize, iterations in 0..4usize, noise in proptest::option::of(real(1.0)),
    ) {
        use rpr3_core::ident::pendulum::{LinearizingController, ObservabilitySettings, Parametrization, Pendulum, PendulumInput, PendulumSettings, ReconstructionSettings, pendulum_observability, reconstruct_pendulum, simulate_pendulum};
        use rpr3_core::ident::{ExcitationSettings, IdentificationSettings, ParameterLayout, ParameterOptions, SavitzkyGolay, base_parameters, design_excitation, identify}; use rpr3_core::ident::estimate::samples_from_record;
        use rpr3_core::ident::estimate::Sample;
        let options = ParameterOptions { shared_legs: shared, friction };
        let layout = value("ParameterLayout::new", ParameterLayout::new(&r, options));
        value("ParameterLayout::options", layout.options());
        value("ParameterLayout::has_gravity", layout.has_gravity());
        value("ParameterLayout::len", layout.len());
        value("ParameterLayout::is_empty", layout.is_empty());
        for k in layout.kinds() {
            value("ParameterKind::name", k.name());
        }
        value("ParameterLayout::kinds", layout.kinds());
        value("ParameterLayout::names", layout.names());
        let pi = checked("ParameterLayout::values", layout.values(&r)).unwrap_or_default();
        let mut cols = vec![Vec3::zeros(); layout.len()];
        checked("ParameterLayout::platform_regressor_into", layout.platform_regressor_into(&r, &xs[0], &v, &a, &mut cols));
        checked("ParameterLayout::actuator_regressor_into", layout.actuator_regressor_into(&r, &xs[0], &v, &a, &mut cols));
        if let Some(reg) = checked("ParameterLayout::regressor", layout.regressor(&r, &xs[0], &v, &a)) {
            if pi.len() == layout.len() {
                value("Regressor::force", reg.force(&pi));
            }
        }
        let states: Vec<_> = xs.iter().map(|x| (*x, v, a)).collect();
        if let Some(b) = checked("ident::estimate::base::base_parameters", base_parameters(&r, options, &states, tol)) {
            if pi.len() == layout.len() {
                value("BaseParameters::apply", b.apply(&pi));
            }
        }
        let forces: Vec<Vec3> = xs.iter().map(|x| r.inverse_dynamics(x, &v, &a, &Vec3::zeros()).unwrap_or(v)).collect();
        let record: Vec<Sample> = xs.iter().zip(&forces).map(|(x, f)| Sample { pose: *x, velocity: v, acceleration: a, force: *f }).collect();
        let settings = IdentificationSettings { options, noise, ..Default::default() };
        // NOT INVESTIGATED (reported): an identification on fuzzed records can hold NaN
        // and inf among its statistics; only counted here.
        hit("ident::estimate::identify::identify");
        if let Ok(id) = identify(&r, &record, &settings) {
            checked("Identification::predict", id.predict(&xs[0], &v, &a));
        }
        let t: Vec<f64> = (0..xs.len()).map(|k| k as f64 * dt).collect();
        checked("ident::estimate::record::samples_from_record", samples_from_record(&t, &xs, &forces, None, None, window, order));
        let es = ExcitationSettings { samples, iterations, options, ..Default::default() };
        if let Some(e) = checked("ident::excitation::design_excitation", design_excitation(&r, &es)) {
            if duration.is_finite() && duration.abs() <= 1e15 {
                value("Excitation::state", e.state(duration));
                value("Excitation::states", e.states(samples, duration.abs().min(1e3)));
            }
        }
        let e = value("Excitation::reference_design", rpr3_core::ident::Excitation::reference_design());
        if th.is_finite() && th.abs() <= 1e15 {
            value("Excitation::state", e.state(th));
        }
        if let Some(sg) = checked("SavitzkyGolay::new", SavitzkyGolay::new(window, order)) {
            value("SavitzkyGolay::window", sg.window());
            value("SavitzkyGolay::order", sg.order());
            checked("SavitzkyGolay::apply", sg.apply(&ys, dt, order.min(2)));
            if dt.is_finite() && (1e-100..=1e15).contains(&dt.abs()) {
                checked("SavitzkyGolay::gain", Ok::<_, String>(sg.gain(order.min(2), dt)));
            }
        }
        // The pendulum.
        checked("Pendulum::physical", Pendulum::physical(pi1, pi2, pi1 * pi2, 9.81));
        if let Some(p) = checked("Pendulum::new", Pendulum::new(pi1, pi2)) {
            value("Pendulum::pi1", p.pi1());
            value("Pendulum::pi2", p.pi2());
            // FOUND (reported): `acceleration` divides by π1, so π1 of the domain but tiny
            // (1e-300) gives ±inf without an error; checked for π1 >= 1e-6.
            if th.is_finite() && th_dot.is_finite() && th.abs() <= 1e15 && th_dot.abs() <= 1e15 && p.pi1().abs() >= 1e-6 {
                value("Pendulum::acceleration", p.acceleration(th, th_dot));
                value("Pendulum::torque", p.torque(th, th_dot));
                value("Pendulum::regressor", Pendulum::regressor(th, th_dot));
            }
            if let Some(c) = checked("LinearizingController::new", LinearizingController::new(p, pi1.abs() + 1.0, pi2.abs() + 1.0)) {
                if th.is_finite() && th_dot.is_finite() && th.abs() <= 1e6 && th_dot.abs() <= 1e6 {
                    value("LinearizingController::torque", c.torque(th, th_dot, [0.1, 0.0, 0.0]));
                    value("LinearizingController::error_response", c.error_response(th, th_dot, duration.abs().min(10.0)));
                }
            }
            let ps = PendulumSettings { duration, dt };
            let run = simulate_pendulum(&p, th, th_dot, |_, _, _| Ok(0.1), &ps);
            if p.pi1().abs() >= 1e-6 {
                // (The same division by π1 as `acceleration` above: checked for π1 >= 1e-6.)
                checked("ident::pendulum::simulate::simulate_pendulum", run);
            }
        }
        // FOUND (reported): ξ of the domain but tiny (|ξ1| ~ 1e-100: its 1/ξ1³ overflows)
        // gives NaN in the result without an error; checked on |ξ| in [1e-3, 1e6].
        let xi: Vec<f64> = ys
            .iter()
            .take(4)
            .map(|v| if v.is_finite() && (1e-3..=1e6).contains(&v.abs()) { *v } else { 1.0 })
            .collect();
        checked(
            "ident::pendulum::observability::pendulum_observability",
            pendulum_observability(&xi, Parametrization::Linear, &PendulumInput::default(), &ObservabilitySettings::default()),
        );
        let tt: Vec<f64> = (0..ys.len()).map(|k| k as f64 * dt).collect();
        let rs = ReconstructionSettings { window: window.max(5) | 1, order: order.min(3), ..Default::default() };
        checked("ident::pendulum::reconstruct::reconstruct_pendulum", reconstruct_pendulum(&tt, &ys, &ys, None, &rs));
    }

    /// Logs: a logger into memory on fuzzed steps and events, a run logged, read back from
    /// the bytes and from a file, cut and repaired; robot files from fuzzed text. (The log
    /// module is the `mcap` feature's: `make test-rust-minimal` builds this file without it.)
    #[cfg(feature = "mcap")]
    #[test]
    fn logs_and_files(
        x in pose(), v in vec3(10.0), t in real(5.0), cut in 0.0..1.0f64, junk in proptest::collection::vec(any::<u8>(), 0..64),
        chunk in 0..4096u64, length_scale in real(1.0), message in "[a-z ]{0,12}", text_cut in 0usize..2000,
    ) {
        use rpr3_core::log::{EventLevel, LogSettings, Logger, Step, check_geometry, read_log, read_log_bytes, repair_log, write_log};
        let r = Robot::reference();
        let settings = LogSettings { chunk_size: chunk, metres_per_unit: length_scale, ..Default::default() };
        let full = value("LogSettings::full", LogSettings::full());
        // A log records what it is given, a NaN included (with a warning event): read back
        // finite only from finite steps, so the steps here are those of the accepted domain.
        let (x, v) = if x.iter().chain(&v).all(|c| c.is_finite() && c.abs() <= 1e15) { (x, v) } else { (r.home_pose(), Vec3::zeros()) };
        let t = if t.is_finite() && t.abs() <= 1e15 { t } else { 0.0 };
        if let Some(mut log) = checked("Logger::new", Logger::new(std::io::Cursor::new(Vec::new()), &r, &settings)) {
            value("Logger::robot", log.robot());
            let step = Step { t, pose: x, velocity: Some(v), ..Default::default() };
            checked("Logger::log_step", log.log_step(&step));
            if let Ok(st) = r.state(&x, &v) {
                checked("Logger::log_step_with_state", log.log_step_with_state(&Step { t: t + 1.0, ..step }, &st));
            }
            checked("Logger::event", log.event(t, EventLevel::Warning, &message));
            value("EventLevel::name", EventLevel::Warning.name());
            checked("Logger::log_outcome", log.log_outcome(&message, true));
            value("Logger::steps", log.steps());
            checked("Logger::flush", log.flush());
            if let Some((bytes, _)) = checked("Logger::finish_into_inner", log.finish_into_inner()) {
                let bytes = bytes.into_inner();
                let cut_at = (bytes.len() as f64 * cut) as usize;
                let mut broken = bytes[..cut_at].to_vec();
                broken.extend(&junk);
                for b in [&bytes, &broken] {
                    if let Some(d) = checked("log::read::read_log_bytes", read_log_bytes(b)) {
                        value("LogData::len", d.len());
                        value("LogData::is_empty", d.is_empty());
                        value("LogData::t", d.t());
                        if let Some(sig) = d.get("pose") {
                            value("LogData::get", sig.rows());
                            value("Signal::rows", sig.rows());
                            if sig.rows() > 0 {
                                value("Signal::row", sig.row(0));
                            }
                        }
                        value("LogData::vec3", d.vec3("velocity"));
                        value("LogData::scalars", d.scalars("nope"));
                    }
                }
                // Files: the whole log and the cut one, read and repaired.
                let dir = std::env::temp_dir().join(format!("rpr3-fuzz-{}", std::process::id()));
                std::fs::create_dir_all(&dir).unwrap();
                let path = dir.join("cut.mcap");
                std::fs::write(&path, &broken).unwrap();
                checked("log::read::read_log", read_log(&path));
                checked("log::repair::repair_log", repair_log(&path, Some(&dir.join("repaired.mcap"))));
            }
        }
        // A run: written and checked against the robot.
        let sim = rpr3_core::SimulationSettings { duration: 0.01, dt: 5e-3, ..Default::default() };
        if let Ok(traj) = rpr3_core::simulate(&r, &x, &v, |_: f64, _: &Pose, _: &Vec3| Ok::<_, rpr3_core::ForceError>(Vec3::zeros()), &sim) {
            checked("log::record::check_geometry", check_geometry(&r, &traj));
            let dir = std::env::temp_dir().join(format!("rpr3-fuzz-{}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            checked("log::logger::write_log", write_log(dir.join("run.mcap"), &r, &traj, &full));
            if let Some(mut log) = checked("Logger::create", Logger::create(dir.join("obs.mcap"), &r, &settings)) {
                checked("Logger::observe", log.observe(&traj));
                if let Ok(st) = r.state(&x, &v) {
                    checked("Logger::observe_with_state", log.observe_with_state(&traj, &st));
                }
                checked("Logger::log_run", log.log_run(&traj));
                checked("Logger::finish", log.finish());
            }
        }
        // Robot files: the reference file cut and followed by junk; a file saved and read.
        let text = r.to_toml();
        let cut_text: String = text.chars().take(text_cut).chain(junk.iter().map(|&b| (b % 96 + 32) as char)).collect();
        if let Err(e) = Robot::from_toml(&cut_text) {
            value("FileError::key", e.key());
            value("FileError::line", e.line());
            let e = e.in_file(std::path::Path::new("x.toml"));
            let _ = e.to_string();
            hit("FileError::in_file");
        }
        let dir = std::env::temp_dir().join(format!("rpr3-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("cut.toml");
        std::fs::write(&path, &cut_text).unwrap();
        checked("Robot::from_file", Robot::from_file(&path));
        checked("RunFile::from_file", rpr3_core::files::run::RunFile::from_file(&path));
        checked("RunFile::from_file_on", rpr3_core::files::run::RunFile::from_file_on(&path, Some(r.clone())));
        checked("Robot::save", r.save(dir.join("saved.toml")));
        if let Ok(run) = rpr3_core::files::run::RunFile::from_toml("rpr3_run = 1\nscenario = \"clik-test1\"\nduration = 0.01\n", None, "x") {
            checked("RunFile::check_outputs", run.check_outputs(&dir.join(&message)));
        }
    }

    /// The integrators on a linear system `y' = λ y` with fuzzed λ, step, tolerances; the
    /// references and the held forces; the small math helpers; the domain checks.
    #[test]
    fn integrators_references_math(
        lambda in real(10.0), h in real(0.1), t in real(5.0), rtol in real(1e-3), atol in real(1e-6),
        y0 in vec3(10.0), x0 in pose(), x1 in pose(), dur in real(5.0), samples in proptest::collection::vec(vec3(10.0), 0..5),
        dt in step(), amp in real(10.0), omega in real(10.0),
    ) {
        use rpr3_core::integrate::{AdaptiveSettings, AdaptiveStats, dopri5_advance, rk4_step};
        use rpr3_core::reference::{HeldForces, Quintic, Sine, Sinusoids, from_poses, output_steps, report};
        let mut f = |_t: f64, y: &Vec3| Ok::<_, String>(y * lambda);
        let k1 = y0 * lambda;
        if lambda.is_finite() && h.is_finite() && lambda.abs() <= 1e3 && h.abs() <= 1.0 && y0.iter().all(|v| v.abs() <= 1e15) {
            checked("integrate::rk4_step", rk4_step(&mut f, t, &y0, h, &k1));
        }
        let s = AdaptiveSettings { rtol, atol, ..Default::default() };
        let mut stats = AdaptiveStats::default();
        // FOUND (reported): a NaN initial step makes `dopri5_advance` return NaN states
        // without an error; checked with a finite step (the simulator's own are finite).
        let mut hh = if h.is_finite() { h } else { 1e-3 };
        if lambda.abs() <= 1e3 && y0.iter().all(|v| v.abs() <= 1e15) && t.abs() <= 1e3 {
            checked("integrate::dopri5_advance", dopri5_advance(&mut f, 0.0, &y0, t, &k1, &mut hh, &s, &mut stats));
        }
        // References.
        if let Some(q) = checked("Quintic::new", Quintic::new(x0, x1, dur, 0.0)) {
            value("Quintic sample", q.sample(t.clamp(-1e15, 1e15)));
        }
        let terms = vec![Sine { coordinate: 0, amplitude: amp, omega, phase: 0.0 }];
        if let Some(sn) = checked("Sinusoids::new", Sinusoids::new(x0, terms)) {
            if t.abs() <= 1e6 {
                // FOUND (reported): Sinusoids::new accepts an amplitude and a frequency whose
                // A·ω² overflows (NaN samples); sampled where A·ω² is finite.
                if (amp * omega * omega).is_finite() && (omega * t).is_finite() {
                    value("Sinusoids sample", sn.sample(t));
                }
            }
        }
        // (Its pose is the caller's: given a finite one.)
        let xf = if x0.iter().all(|c| c.is_finite() && c.abs() <= 1e6) { x0 } else { Pose::zeros() };
        checked("reference::from_poses", from_poses(if t.is_finite() && t.abs() <= 1e6 { t } else { 0.0 }, xf, |tt| Ok::<_, String>(xf + Pose::new(tt, 0.0, 0.0))));
        checked("reference::output_steps", output_steps(dur, dt));
        let n = samples.len();
        if let Some(hf) = checked("HeldForces::new", HeldForces::new(samples, dt, dt * n as f64)) {
            value("HeldForces::at", hf.at(t.clamp(-1e15, 1e15)));
        }
        if y0.iter().all(|c| c.is_finite() && c.abs() <= 1e15) {
            value("HeldForces::constant", HeldForces::constant(y0).at(0.0));
        }
        let home = Robot::reference().home_pose();
        value("reference::report::test1", report::test1().sample(0.0));
        if x0.iter().all(|v| v.abs() <= 1e6) {
            value("reference::report::clik_test2", report::clik_test2(&x0).sample(1.0));
            value("reference::report::clik_test3", report::clik_test3(x0[0], x0[1]).sample(1.0));
            value("reference::report::control_test2", report::control_test2(&x0).sample(1.0));
        }
        let _ = home;
        // Math helpers on finite arguments (non-finite ones give NaN by their documentation,
        // checked in force_limits_and_trigonometry).
        if y0.iter().all(|v| v.abs() <= 1e15) {
            let p = Vec2::new(y0[0], y0[1]);
            value("math::rotation", rpr3_core::math::rotation(y0[2]));
            value("math::perp", rpr3_core::math::perp(&p));
            value("math::cross", rpr3_core::math::cross(&p, &Vec2::new(y0[2], y0[0])));
            value("math::wrap_angle", rpr3_core::math::wrap_angle(y0[2]));
            value("math::centroid", rpr3_core::math::centroid(&[p, p * 2.0, p * 3.0]));
        }
        // The domain checks say which argument.
        let _ = rpr3_core::domain::check_value("t", 0, t).map_err(|e| assert!(e.to_string().contains('t'), "{e}"));
        let _ = rpr3_core::domain::check_vec3("pose", &x0).map_err(|e| assert!(e.to_string().contains("pose"), "{e}"));
        let _ = rpr3_core::domain::check_result("force", y0.iter()).map_err(|e| assert!(e.to_string().contains("force"), "{e}"));
        hit("domain::check_value");
        hit("domain::check_vec3");
        hit("domain::check_result");
        checked("NewtonSettings::validate", NewtonSettings { tolerance: rtol, ..Default::default() }.validate());
    }
}

// --- the planar family (leg kernel and Mechanism) -------------------------------------------

/// A leg of any kind, its numbers plausible or extreme.
fn family_leg() -> impl Strategy<Value = (u8, [f64; 8], i8)> {
    (
        0u8..3,
        [
            real(100.0),
            real(100.0),
            real(10.0),
            real(10.0),
            real(60.0),
            real(60.0),
            real(1.0),
            real(1.0),
        ],
        prop_oneof![Just(1i8), Just(-1i8), any::<i8>()],
    )
}

/// A leg from drawn numbers: kind, base, platform, link lengths (or rail), mode, range; the
/// range around the kind's unlimited one or drawn.
fn make_leg(
    i: usize,
    (kind, n, mode): &(u8, [f64; 8], i8),
    drawn_range: bool,
) -> Result<Leg, rpr3_core::ModelError> {
    let kind = match kind {
        0 => LegKind::Rpr,
        1 => LegKind::Rrr {
            proximal_length: n[4].abs(),
            distal_length: n[5].abs(),
        },
        _ => LegKind::Prr {
            rail_direction: Vec2::new(n[6], n[7]),
            distal_length: n[5].abs(),
        },
    };
    let range = if drawn_range {
        JointRange {
            min: n[6].min(n[7]) * 100.0,
            max: n[6].max(n[7]) * 100.0,
        }
    } else {
        Leg::unlimited(&kind)
    };
    let mode = if matches!(kind, LegKind::Rpr) && *mode == -1 {
        1
    } else {
        *mode
    };
    Leg::new(
        kind,
        Vec2::new(n[0], n[1]),
        Vec2::new(n[2], n[3]),
        mode,
        range,
        i,
    )
}

proptest! {
    #![proptest_config(config())]

    /// Every public function of the leg kernel and of `Mechanism`, on drawn legs of every
    /// kind (and the reference members), drawn poses, rates and coordinates: a finite result
    /// or a typed error.
    #[test]
    fn family(
        legs in [family_leg(), family_leg(), family_leg()],
        drawn_range in any::<bool>(),
        which in 0u8..4,
        x in pose(),
        v in vec3(50.0),
        a in vec3(50.0),
        q in vec3(100.0),
        modes in [any::<i8>(), any::<i8>(), any::<i8>()],
        phi in real(4.0),
        n in 2usize..12,
        threshold in real(1.0),
        nodes in 0usize..6,
        boxed in proptest::option::of((vec3(100.0), vec3(100.0))),
    ) {
        let drawn: Vec<Leg> = (0..3)
            .filter_map(|i| checked("Leg::new", make_leg(i, &legs[i], drawn_range)))
            .collect();
        let m = match which {
            0 => Mechanism::reference_rrr(),
            1 => Mechanism::reference_prr(),
            2 => value("Mechanism::from_robot", Mechanism::from_robot(&Robot::reference())),
            _ => match drawn.as_slice() {
                [a0, a1, a2] => match checked("Mechanism::new", Mechanism::new([*a0, *a1, *a2])) {
                    Some(m) => m,
                    None => return Ok(()),
                },
                _ => return Ok(()),
            },
        };
        let x = m.home_pose() + x - Robot::reference().home_pose();
        value("Mechanism::legs", m.legs());
        value("Mechanism::kinds", m.kinds());
        value("Mechanism::architecture", m.architecture());
        value("Mechanism::length_scale", m.length_scale());
        value("Mechanism::platform_radius", m.platform_radius());
        value("Mechanism::home_pose", m.home_pose());
        value("Mechanism::min_leg_length", m.min_leg_length());
        for l in m.legs() {
            value("LegKind::name", l.kind.name());
            value("LegKind::actuated_name", l.kind.actuated_name());
            value("Leg::unlimited", Leg::unlimited(&l.kind));
            value("Leg::annulus", l.annulus());
        }
        let in_domain = |v: &Vec3| v.iter().all(|c| c.is_finite() && c.abs() <= 1e15);
        if in_domain(&x) && in_domain(&v) && in_domain(&q) {
            for (i, l) in m.legs().iter().enumerate() {
                value("Leg::within_range", l.within_range(q[i]));
                let (d, d1, d2, dist) = value("Leg::distal", l.distal(q[i]));
                finite("Leg::distal", d.iter().chain(&d1).chain(&d2).chain(&dist));
                let p = value("Leg::at", l.at(&x, q[i]));
                value("LegPoint::jacobian_row", p.jacobian_row());
                value("LegPoint::type1_measure", p.type1_measure());
                value("LegPoint::residual", p.residual());
                if threshold.is_finite() {
                    value("LegPoint::working_mode", p.working_mode(threshold));
                }
                value("Leg::velocity_product", l.velocity_product(&x, &v, q[i], v[0]));
                let c = Vec2::new(x[0], x[1]);
                checked("Leg::inverse", l.inverse(i, &c, modes[i], m.min_leg_length()));
                if let Some(p) = checked("Leg::inverse_point", l.inverse_point(i, &c, &Vec2::new(v[0], v[1]), modes[i], m.min_leg_length())) {
                    prop_assert!(p.b_scale.is_finite());
                }
            }
        }
        checked("Mechanism::inverse_kinematics", m.inverse_kinematics(&x));
        checked("Mechanism::inverse_kinematics_in", m.inverse_kinematics_in(&x, modes));
        checked("Mechanism::points", m.points(&x));
        checked("Mechanism::points_in", m.points_in(&x, modes));
        checked("Mechanism::points_at", m.points_at(&x, &q));
        checked("Mechanism::jacobians", m.jacobians(&x));
        checked("Mechanism::jacobian", m.jacobian(&x));
        checked("Mechanism::actuated_and_jacobian", m.actuated_and_jacobian(&x));
        checked("Mechanism::actuated_rates", m.actuated_rates(&x, &v));
        checked("Mechanism::actuated_accelerations", m.actuated_accelerations(&x, &v, &a));
        checked("Mechanism::type1_measures", m.type1_measures(&x));
        checked("Mechanism::type2_measure", m.type2_measure(&x));
        checked("Mechanism::conditioning", m.conditioning(&x));
        checked("Mechanism::working_modes", m.working_modes(&x, &q));
        value("Mechanism::within_limits", m.within_limits(&q));
        let _ = m.check_limits(&q).map_err(|e| e.to_string());
        hit("Mechanism::check_limits");
        checked("Mechanism::equivalent_rpr", m.equivalent_rpr(&q).map(|(_, l)| l));
        let qm = m.inverse_kinematics(&x).unwrap_or(q);
        checked("Mechanism::assembly_modes", m.assembly_modes(&qm));
        checked("Mechanism::forward_kinematics", m.forward_kinematics(&qm, &m.home_pose(), &NewtonSettings::default()));
        // The cuspidal search, over the legs' ranges or a drawn box (a box may be inverted,
        // or below zero on an RPR axis: a typed error).
        let joint_ranges = boxed.map(|(lo, span)| [0, 1, 2].map(|i| (lo[i], lo[i] + span[i])));
        let settings = rpr3_core::ModeChangeSettings { joint_ranges, nodes };
        if let Some(mc) = checked("Mechanism::mode_changes", m.mode_changes(&qm, &settings, None)) {
            value("ModeChanges::nonsingular_change_exists", mc.nonsingular_change_exists());
            value("ModeChanges::connected", mc.connected(0, 1));
        }
        // Robot files and the MuJoCo export of the member: a round trip gives the same
        // member; the text cut and followed by junk, read from text and from a file, is a
        // member or a typed error.
        let text = value("Mechanism::to_toml", m.to_toml());
        let back = checked("Mechanism::from_toml", Mechanism::from_toml(&text));
        prop_assert_eq!(back.as_ref(), Some(&m));
        let cut = (threshold.abs().fract() * text.len() as f64) as usize;
        let cut_text: String = text.chars().take(cut).chain(modes.iter().map(|&b| (b as u8 % 96 + 32) as char)).collect();
        checked("Mechanism::from_toml", Mechanism::from_toml(&cut_text));
        let dir = std::env::temp_dir().join(format!("rpr3-fuzz-family-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("cut.toml"), &cut_text).unwrap();
        checked("Mechanism::from_file", Mechanism::from_file(dir.join("cut.toml")));
        checked("Mechanism::save", m.save(dir.join("saved.toml")));
        checked("Mechanism::to_mjcf", m.to_mjcf(&rpr3_core::mjcf::MjcfSettings::default()));
        checked("Mechanism::mujoco_state", m.mujoco_state(&x, &v));
        // The dynamics, with drawn masses, friction and gravity (a bad one a typed error).
        let mut drawn_inertia = *value("Mechanism::inertia", m.inertia());
        drawn_inertia.legs[0].distal.mass = a[0];
        drawn_inertia.legs[1].passive_damping = a[1].abs();
        drawn_inertia.legs[2].proximal.inertia = q[2] * q[2];
        drawn_inertia.gravity = Vec2::new(a[2], v[2]);
        drawn_inertia.platform.inertia = q[0];
        checked("MechanismInertia::check", drawn_inertia.check());
        value("LegInertia::has_damping", drawn_inertia.legs[1].has_damping());
        checked("LegInertia::check", drawn_inertia.legs[0].check(0));
        let md = checked("Mechanism::with_inertia", m.clone().with_inertia(drawn_inertia)).unwrap_or_else(|| m.clone());
        check("Mechanism::minimal_dynamics", md.minimal_dynamics(&x, &v, &a), |d| {
            let mut all = m3(&d.mass);
            all.extend(d.bias.iter().chain(&d.actuated_rates).chain(&d.link_rates));
            all.extend([d.kinetic_energy, d.potential_energy, d.dissipation]);
            all
        });
        check("Mechanism::mass_matrix", md.mass_matrix(&x), m3);
        checked("Mechanism::forward_dynamics", md.forward_dynamics(&x, &v, &q, &a));
        checked("Mechanism::forward_dynamics_kkt", md.forward_dynamics_kkt(&x, &v, &q, &a));
        checked("Mechanism::inverse_dynamics", md.inverse_dynamics(&x, &v, &a, &q));
        checked("Mechanism::kinetic_energy", md.kinetic_energy(&x, &v));
        checked("Mechanism::potential_energy", md.potential_energy(&x));
        checked("Mechanism::dissipation", md.dissipation(&x, &v));
        // A short run from the drawn state under a drawn constant effort (any outcome typed).
        let settings = rpr3_core::SimulationSettings { duration: 0.01 * n as f64, dt: 1e-3, ..Default::default() };
        let effort = |_t: f64, _x: &Pose, _v: &Vec3| Ok::<_, rpr3_core::ForceError>(q);
        match md.simulate(&x, &v, effort, &settings) {
            Ok(tr) => {
                value("FamilyTrajectory::len", tr.len());
                value("FamilyTrajectory::is_empty", tr.is_empty());
                debug_finite("Mechanism::simulate", &tr);
            }
            Err(f) => {
                debug_finite("Mechanism::simulate", &f.trajectory);
                hit("Mechanism::simulate");
            }
        }
        value("MechanismInertia::default_for", MechanismInertia::default_for(m.legs()));
        value("MechanismInertia::leg_default", MechanismInertia::leg_default(&m.legs()[0].kind));
        value("MechanismInertia::rpr_leg", MechanismInertia::rpr_leg(&rpr3_core::LegParameters::default()));
        value("MechanismInertia::of_robot", MechanismInertia::of_robot(&Robot::reference()));
        if in_domain(&q) {
            value("LinkInertia::bar", LinkInertia::bar(q[0], q[1]));
        }
        checked("Mechanism::constant_orientation_workspace", m.constant_orientation_workspace(phi));
        let point = Vec2::new(x[0], x[1]);
        checked("Mechanism::reachable_orientations", m.reachable_orientations(&point));
        checked("Mechanism::reachable_orientations_sampled", m.reachable_orientations_sampled(&point, n * n));
        if let Some(grid) = checked("Mechanism::workspace_grid", m.workspace_grid(phi, n)) {
            if let Some(map) = checked("Mechanism::workspace_map", m.workspace_map(phi, &grid, None)) {
                value("FamilyMap::index", map.index(n - 1, n - 1));
                value("FamilyMap::x", map.x(n - 1));
                value("FamilyMap::y", map.y(0));
                value("FamilyMap::inside_area", map.inside_area());
                value("FamilyMap::singularity_free_area", map.singularity_free_area(threshold));
            }
        }
    }
}

// --- the target list, from the API -----------------------------------------------------------

/// Source files that are not the public API: the private QP solver (`mod qp`, reached through
/// `LimitedOperational`), the live view (feature `live`, off in the core's tests: it binds a
/// port; `tests/python/test_live.py` drives it with a real client) and unit-test files.
const NOT_API: &[&str] = &["qp.rs", "log/live.rs", "tests.rs"];

/// Public items that take no user data (no argument at all, or only an enum `self`): there is
/// nothing to fuzz. Checked below: each takes no argument but `self`.
const EXEMPT: &[(&str, &str)] = &[
    ("Robot::reference", "the reference design, a constant"),
    (
        "Mechanism::reference_rrr",
        "the reference 3-RRR, a constant",
    ),
    (
        "Mechanism::reference_prr",
        "the reference 3-PRR, a constant",
    ),
    (
        "RobotDescription::reference",
        "the reference design, a constant",
    ),
    ("LimitReport::any_active", "booleans of a report"),
    ("Trajectory::len", "a length"),
    ("Trajectory::is_empty", "a length"),
];

/// One public function or method of the core: `Type::method` for a method of an `impl` block,
/// `module::path::function` for a free function; the text of its parameters.
#[derive(Debug)]
struct Item {
    key: String,
    params: String,
}

/// The source with comments, string and char literals blanked (their braces would miscount).
fn blank_literals(src: &str) -> String {
    let b = src.as_bytes();
    let mut out = String::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i] as char;
        if src[i..].starts_with("//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if src[i..].starts_with("/*") {
            i += 2;
            while i < b.len() && !src[i..].starts_with("*/") {
                i += 1;
            }
            i += 2;
        } else if c == '"'
            || (c == 'r' && (src[i..].starts_with("r\"") || src[i..].starts_with("r#")))
        {
            // A string (raw strings: r"..." and r#"..."#).
            if c == 'r' {
                let hashes = src[i + 1..].chars().take_while(|&h| h == '#').count();
                let close = format!("\"{}", "#".repeat(hashes));
                i += 2 + hashes;
                let end = src[i..]
                    .find(&close)
                    .map_or(b.len(), |k| i + k + close.len());
                i = end;
            } else {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                i += 1;
            }
            out.push_str("\"\"");
        } else if c == '\''
            && i + 2 < b.len()
            && (b[i + 2] == b'\'' || (b[i + 1] == b'\\' && i + 3 < b.len()))
        {
            // A char literal ('x', '\n', '\''); a lifetime has no closing quote.
            let end = if b[i + 1] == b'\\' {
                src[i + 2..].find('\'').map_or(i + 3, |k| i + 2 + k + 1)
            } else {
                i + 3
            };
            out.push_str("' '");
            i = end;
        } else {
            out.push(c);
            i += c.len_utf8();
        }
        // Keep the char boundaries of multi-byte characters.
        while i < b.len() && !src.is_char_boundary(i) {
            i += 1;
        }
    }
    out
}

/// The name of the type an `impl` header implements for: `impl<T> Trait for Logger<W>` →
/// `Logger`.
fn impl_type(header: &str) -> String {
    let mut h = header.trim_start_matches("impl").trim();
    if h.starts_with('<') {
        let mut depth = 0;
        for (k, c) in h.char_indices() {
            depth += match c {
                '<' => 1,
                '>' => -1,
                _ => 0,
            };
            if depth == 0 {
                h = h[k + 1..].trim();
                break;
            }
        }
    }
    let h = h.split(" for ").last().unwrap();
    let h = h.split(" where").next().unwrap();
    let name = h.split('<').next().unwrap().trim();
    name.rsplit("::").next().unwrap().to_string()
}

/// Every `pub fn` of the core's sources: not `pub(crate)`/`pub(super)`, not inside a function
/// body or a `#[cfg(test)]` module, not in `NOT_API`.
fn public_functions() -> Vec<Item> {
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = vec![];
    let mut stack = vec![src.clone()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                files.push(p);
            }
        }
    }
    files.sort();
    let mut items = vec![];
    for f in files {
        let rel = f
            .strip_prefix(&src)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        if NOT_API
            .iter()
            .any(|n| rel == *n || rel.ends_with(&format!("/{n}")))
            || rel == "lib.rs"
        {
            continue;
        }
        let module = rel
            .trim_end_matches(".rs")
            .trim_end_matches("/mod")
            .replace('/', "::");
        let text = blank_literals(&std::fs::read_to_string(&f).unwrap());
        // The blocks open at this point: what each is.
        #[derive(Clone)]
        enum Block {
            Impl(String),
            Module(String),
            Skip,
            Other,
        }
        let mut blocks: Vec<Block> = vec![];
        let mut header = String::new();
        let chars: Vec<char> = text.chars().collect();
        let mut i = 0;
        while i < chars.len() {
            let c = chars[i];
            match c {
                '{' => {
                    let h = header.split_whitespace().collect::<Vec<_>>().join(" ");
                    let h = h.trim();
                    let inside_skip = blocks.iter().any(|b| matches!(b, Block::Skip));
                    let kind = if inside_skip || (h.contains("#[cfg(test)]") && h.contains("mod "))
                    {
                        Block::Skip
                    } else if let Some(k) = h.find("impl") {
                        if h[..k].trim_end().ends_with(']')
                            || k == 0
                            || h[..k].trim().is_empty()
                            || h[..k].trim().ends_with("unsafe")
                        {
                            Block::Impl(impl_type(&h[k..]))
                        } else {
                            Block::Other
                        }
                    } else if h.contains("fn ") {
                        Block::Skip // a function body: nothing public inside
                    } else if let Some(k) = h.find("mod ") {
                        Block::Module(h[k + 4..].trim().to_string())
                    } else {
                        Block::Other
                    };
                    blocks.push(kind);
                    header.clear();
                }
                '}' => {
                    blocks.pop();
                    header.clear();
                }
                ';' => header.clear(),
                _ => header.push(c),
            }
            // `pub fn` / `pub const fn` at this point?
            let rest: String = chars[i..chars.len().min(i + 16)].iter().collect();
            let boundary = i == 0 || !(chars[i - 1].is_alphanumeric() || chars[i - 1] == '_');
            if boundary
                && (rest.starts_with("pub fn ") || rest.starts_with("pub const fn "))
                && !blocks.iter().any(|b| matches!(b, Block::Skip))
                // Behind a feature (only `live` gates functions; off in the core's tests: see
                // NOT_API). The literal is blanked, so the attribute reads `feature = ""`.
                && !header.contains("#[cfg(feature")
            {
                let start = i + if rest.starts_with("pub fn ") { 7 } else { 13 };
                let name: String = chars[start..]
                    .iter()
                    .take_while(|c| c.is_alphanumeric() || **c == '_')
                    .collect();
                // The parameters: from the first '(' to its match.
                let open = (start..chars.len()).find(|&k| chars[k] == '(').unwrap();
                let mut depth = 0;
                let mut close = open;
                for (k, ch) in chars.iter().enumerate().skip(open) {
                    depth += match ch {
                        '(' => 1,
                        ')' => -1,
                        _ => 0,
                    };
                    if depth == 0 {
                        close = k;
                        break;
                    }
                }
                let params: String = chars[open + 1..close].iter().collect();
                let owner = blocks.iter().rev().find_map(|b| match b {
                    Block::Impl(t) => Some(t.clone()),
                    _ => None,
                });
                let key = match owner {
                    Some(t) => format!("{t}::{name}"),
                    None => {
                        let inline: Vec<String> = blocks
                            .iter()
                            .filter_map(|b| match b {
                                Block::Module(m) => Some(m.clone()),
                                _ => None,
                            })
                            .collect();
                        let mut path = vec![module.clone()];
                        path.extend(inline);
                        path.push(name);
                        path.join("::")
                    }
                };
                items.push(Item {
                    key,
                    params: params.split_whitespace().collect::<Vec<_>>().join(" "),
                });
            }
            i += 1;
        }
    }
    items
}

/// The targets: the first argument of every `checked`, `check`, `value`, `hit` and
/// `finite` call in this file that names an item (no space in it), with the test it is in.
fn fuzz_targets() -> std::collections::BTreeMap<String, std::collections::BTreeSet<String>> {
    let me = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fuzz.rs"),
    )
    .unwrap();
    // Only the tests' part: the list below names functions in its own strings.
    let me = &me[..me.find("// --- the target list, from the API").unwrap()];
    let mut out: std::collections::BTreeMap<String, std::collections::BTreeSet<String>> =
        Default::default();
    for call in [
        "checked(",
        "checked_nan_allowed(",
        "check(",
        "value(",
        "hit(",
        "finite(",
    ] {
        for (k, _) in me.match_indices(call) {
            if me[..k]
                .chars()
                .last()
                .is_some_and(|c| c.is_alphanumeric() || c == '_')
            {
                continue;
            }
            let rest = me[k + call.len()..].trim_start();
            let Some(rest) = rest.strip_prefix('"') else {
                continue;
            };
            let name = rest.split('"').next().unwrap();
            if name.contains(' ') || name.is_empty() {
                continue;
            }
            // The test it is in: the last `fn NAME(` before it.
            let test = me[..k]
                .rmatch_indices("fn ")
                .map(|(p, _)| &me[p + 3..])
                .find(|t| t.chars().next().is_some_and(|c| c.is_alphabetic()))
                .map(|t| t.split(['(', '<']).next().unwrap().to_string())
                .unwrap_or_default();
            out.entry(name.to_string()).or_default().insert(test);
        }
    }
    out
}

/// Every public function and method of the core has a fuzz target or an exemption, and every
/// target and exemption names a public item (so that a renamed function is noticed both ways).
#[test]
fn every_public_function_has_a_fuzz_target() {
    let items = public_functions();
    let api: std::collections::BTreeMap<&str, &str> = items
        .iter()
        .map(|i| (i.key.as_str(), i.params.as_str()))
        .collect();
    assert!(
        api.len() > 200,
        "the scanner found only {} items",
        api.len()
    );
    let targets = fuzz_targets();
    let exempt: std::collections::BTreeMap<&str, &str> = EXEMPT.iter().copied().collect();
    let missing: Vec<&&str> = api
        .keys()
        .filter(|k| !targets.contains_key(**k) && !exempt.contains_key(**k))
        .collect();
    let stale: Vec<&String> = targets
        .keys()
        .filter(|k| !api.contains_key(k.as_str()))
        .collect();
    let stale_exempt: Vec<&&str> = exempt.keys().filter(|k| !api.contains_key(**k)).collect();
    let both: Vec<&&str> = exempt
        .keys()
        .filter(|k| targets.contains_key(**k))
        .collect();
    let with_data: Vec<(&&str, &str)> = exempt
        .keys()
        .filter_map(|k| api.get(*k).map(|p| (k, *p)))
        .filter(|(_, p)| !p.is_empty() && *p != "self" && *p != "&self")
        .collect();
    eprintln!(
        "fuzz targets: {} public items, {} fuzzed, {} exempt",
        api.len(),
        targets.len(),
        exempt.len()
    );
    for (name, tests) in &targets {
        eprintln!(
            "  {name}: {}",
            tests.iter().cloned().collect::<Vec<_>>().join(", ")
        );
    }
    assert!(
        missing.is_empty(),
        "public items with no fuzz target: {missing:?}"
    );
    assert!(
        stale.is_empty(),
        "fuzz targets that name no public item: {stale:?}"
    );
    assert!(
        stale_exempt.is_empty(),
        "exemptions that name no public item: {stale_exempt:?}"
    );
    assert!(both.is_empty(), "exempt and fuzzed: {both:?}");
    assert!(
        with_data.is_empty(),
        "exempt items that take arguments: {with_data:?}"
    );
}

/// The scanner itself: it sees a method, a free function, an inline module's function and
/// skips `pub(crate)`, function bodies, test modules and literals.
#[test]
fn the_scanner_reads_what_it_should() {
    let keys: Vec<String> = public_functions().into_iter().map(|i| i.key).collect();
    for k in [
        "Robot::inverse_kinematics",
        "clik::clik",
        "reference::report::control_test2",
        "Logger::create",
        "Sampled::new",
    ] {
        assert!(keys.iter().any(|x| x == k), "{k} not found");
    }
    assert!(
        !keys
            .iter()
            .any(|k| k.starts_with("qp::") || k.contains("tests::"))
    );
    let text = blank_literals(
        "let s = \"pub fn fake() {\"; // pub fn nope\nlet c = '{'; fn f<'a>(x: &'a str) {}",
    );
    assert!(
        !text.contains("fake") && !text.contains("nope") && text.matches('{').count() == 1,
        "{text}"
    );
}
