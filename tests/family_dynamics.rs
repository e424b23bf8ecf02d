//! The family's dynamics (`Mechanism::minimal_dynamics`, `forward_dynamics`, …), each result
//! against a route that does not share its code: the loop-closure (KKT) form in absolute
//! coordinates (`forward_dynamics_kkt`); the 3-RPR's own minimal form for an all-RPR member;
//! Lagrange's equations by central differences of the kinetic and potential energies;
//! energy conservation under RK4 and Dormand–Prince with τ = 0; the power balance with
//! friction, integrated along a run.

mod common;

use common::Lcg;
use nalgebra::SVector;
use rpr3_core::family::{Mechanism, MechanismInertia};
use rpr3_core::integrate::{AdaptiveSettings, AdaptiveStats, dopri5_advance, rk4_step};
use rpr3_core::leg::{LegInertia, LinkInertia};
use rpr3_core::{
    Damping, JointRange, KinematicsError, Leg, LegKind, ModelError, Pose, Robot, RobotDescription,
    Vec2, Vec3,
};
use std::f64::consts::PI;

fn examples(name: &str) -> Mechanism {
    let path = format!(
        "{}/../../examples/robots/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    Mechanism::from_file(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The members under test: the reference 3-RRR and 3-PRR, the shipped 3-RRR, 3-PRR and mixed
/// files, and the reference 3-RPR as a member.
fn members() -> Vec<(&'static str, Mechanism)> {
    vec![
        ("reference 3-RRR", Mechanism::reference_rrr()),
        ("reference 3-PRR", Mechanism::reference_prr()),
        ("3rrr-kotlarski", examples("3rrr-kotlarski.toml")),
        ("3prr-reference", examples("3prr-reference.toml")),
        ("mixed", examples("mixed-rpr-rrr-prr.toml")),
        ("3-RPR", Mechanism::from_robot(&Robot::reference())),
    ]
}

/// `m` with every mass, centre, inertia and friction coefficient drawn per leg, and gravity.
fn with_physics(m: Mechanism, rng: &mut Lcg, damping: bool) -> Mechanism {
    let l = m.length_scale();
    let link = |rng: &mut Lcg| LinkInertia {
        mass: rng.range(0.2, 2.0),
        com: l * rng.range(0.05, 0.4),
        inertia: l * l * rng.range(0.001, 0.05),
    };
    let mut legs = m.inertia().legs;
    for leg in &mut legs {
        leg.proximal = link(rng);
        leg.distal = link(rng);
        let c = if damping { 1.0 } else { 0.0 };
        leg.actuator_damping = c * rng.range(0.1, 2.0);
        leg.passive_damping = c * l * l * rng.range(0.01, 0.2);
        leg.platform_damping = c * l * l * rng.range(0.01, 0.2);
    }
    let mut inertia = *m.inertia();
    inertia.legs = legs;
    inertia.platform.mass = rng.range(1.0, 5.0);
    inertia.platform.inertia = l * l * rng.range(0.01, 0.1);
    inertia.gravity = Vec2::new(rng.range(-1.0, 1.0), -9.81) * (l / 100.0);
    m.with_inertia(inertia).unwrap()
}

/// A state near home with every leg well away from its type-1 singularity and `A` regular.
fn state(m: &Mechanism, rng: &mut Lcg) -> (Pose, Vec3) {
    let l = m.length_scale();
    loop {
        let x = m.home_pose()
            + Pose::new(
                0.08 * l * rng.range(-1.0, 1.0),
                0.08 * l * rng.range(-1.0, 1.0),
                0.3 * rng.range(-1.0, 1.0),
            );
        let ok = m
            .type1_measures(&x)
            .is_ok_and(|t| t.iter().all(|v| v.abs() > 0.2))
            && m.type2_measure(&x).is_ok_and(|t| t > 0.05);
        if ok {
            let v = Vec3::new(
                0.2 * l * rng.range(-1.0, 1.0),
                0.2 * l * rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            );
            return (x, v);
        }
    }
}

fn rel(a: &Vec3, b: &Vec3) -> f64 {
    (a - b).norm() / a.norm().max(b.norm()).max(1e-300)
}

#[test]
fn forward_dynamics_agrees_with_the_kkt_form() {
    let mut rng = Lcg(11);
    for (name, m) in members() {
        let m = with_physics(m, &mut rng, true);
        let l = m.length_scale();
        for k in 0..40 {
            let (x, v) = state(&m, &mut rng);
            let tau = Vec3::from_fn(|_, _| l * rng.range(-5.0, 5.0));
            let w = Vec3::new(
                rng.range(-3.0, 3.0),
                rng.range(-3.0, 3.0),
                l * rng.range(-3.0, 3.0),
            );
            let a = m.forward_dynamics(&x, &v, &tau, &w).unwrap();
            let b = m.forward_dynamics_kkt(&x, &v, &tau, &w).unwrap();
            assert!(rel(&a, &b) < 1e-10, "{name} #{k}: {a} vs KKT {b}");
            // Inverse dynamics gives the efforts back.
            let t = m.inverse_dynamics(&x, &v, &a, &w).unwrap();
            assert!(rel(&t, &tau) < 1e-9, "{name} #{k}: {t} vs {tau}");
        }
    }
}

#[test]
fn an_all_rpr_member_has_the_3rprs_dynamics() {
    let mut d = RobotDescription::reference();
    d.gravity = Vec2::new(0.3, -9.81);
    d.damping = Damping {
        actuated: [0.5, 0.7, 0.9],
        base_joint: [3.0, 5.0, 7.0],
        platform_joint: [2.0, 4.0, 6.0],
    };
    d.legs[1].piston_mass = 1.7;
    d.legs[2].cylinder_length = 50.0;
    let robot = Robot::new(d).unwrap();
    let m = Mechanism::from_robot(&robot);
    let mut rng = Lcg(5);
    for k in 0..100 {
        let (x, v) = state(&m, &mut rng);
        let w = Vec3::new(
            rng.range(-3.0, 3.0),
            rng.range(-3.0, 3.0),
            rng.range(-30.0, 30.0),
        );
        let r = robot.minimal_dynamics(&x, &v, &w).unwrap();
        let f = m.minimal_dynamics(&x, &v, &w).unwrap();
        let scale = r.mass.norm();
        assert!((r.mass - f.mass).norm() <= 1e-13 * scale, "#{k}: M");
        assert!(
            (r.bias - f.bias).norm() <= 1e-12 * r.bias.norm().max(1.0),
            "#{k}: h {} vs {}",
            r.bias,
            f.bias
        );
        assert!((r.jacobian - f.jacobian).norm() <= 1e-14 * r.jacobian.norm());
        let e = robot.kinetic_energy(&x, &v).unwrap();
        assert!((e - f.kinetic_energy).abs() <= 1e-13 * e, "#{k}: T");
        let p = robot.potential_energy(&x).unwrap();
        assert!(
            (p - f.potential_energy).abs() <= 1e-12 * p.abs().max(1.0),
            "#{k}: V"
        );
        let dis = robot.dissipation(&x, &v).unwrap();
        assert!(
            (dis - f.dissipation).abs() <= 1e-12 * dis.max(1e-300),
            "#{k}: D"
        );
    }
}

/// `h(x, ẋ) = Ṁẋ − ∂T/∂x + ∂V/∂x` (no friction, no wrench), every derivative by central
/// differences of `M` and of the potential energy: Lagrange's equations against Kane's.
#[test]
fn the_bias_obeys_lagranges_equations() {
    let mut rng = Lcg(23);
    for (name, m) in members() {
        let m = with_physics(m, &mut rng, false);
        let l = m.length_scale();
        for k in 0..10 {
            let (x, v) = state(&m, &mut rng);
            let h = m.minimal_dynamics(&x, &v, &Vec3::zeros()).unwrap().bias;
            let eps = 1e-6;
            let mass = |x: &Pose| m.mass_matrix(x).unwrap();
            let pot = |x: &Pose| m.potential_energy(x).unwrap();
            let step = |i: usize| {
                let mut d = Pose::zeros();
                d[i] = eps * if i == 2 { 1.0 } else { l };
                d
            };
            let mdot = (mass(&(x + eps * v)) - mass(&(x - eps * v))) / (2.0 * eps);
            let mut lagrange = mdot * v;
            for i in 0..3 {
                let d = step(i);
                let h2 = d[i] * 2.0;
                let dt = (v.dot(&(mass(&(x + d)) * v)) - v.dot(&(mass(&(x - d)) * v))) / h2;
                let dv = (pot(&(x + d)) - pot(&(x - d))) / h2;
                lagrange[i] += -0.5 * dt + dv;
            }
            let scale = h.norm().max(lagrange.norm());
            assert!(
                (h - lagrange).norm() <= 1e-6 * scale,
                "{name} #{k}: Kane {h} vs Lagrange {lagrange}"
            );
        }
    }
}

/// `y = (x, ẋ, W)`, `Ẇ` the power the actuators and the wrench put in minus the friction's.
fn rhs(
    m: &Mechanism,
    tau: Vec3,
    w: Vec3,
) -> impl FnMut(f64, &SVector<f64, 7>) -> Result<SVector<f64, 7>, KinematicsError> + '_ {
    move |_t, y| {
        let (x, v) = (y.fixed_rows::<3>(0).into(), y.fixed_rows::<3>(3).into());
        let d = m.minimal_dynamics(&x, &v, &w)?;
        let a = m.forward_dynamics(&x, &v, &tau, &w)?;
        let power = tau.dot(&d.actuated_rates) + w.dot(&v) - d.dissipation;
        let mut out = SVector::<f64, 7>::zeros();
        out.fixed_rows_mut::<3>(0).copy_from(&v);
        out.fixed_rows_mut::<3>(3).copy_from(&a);
        out[6] = power;
        Ok(out)
    }
}

fn energy(m: &Mechanism, y: &SVector<f64, 7>) -> f64 {
    let (x, v): (Pose, Vec3) = (y.fixed_rows::<3>(0).into(), y.fixed_rows::<3>(3).into());
    let d = m.minimal_dynamics(&x, &v, &Vec3::zeros()).unwrap();
    d.kinetic_energy + d.potential_energy
}

/// Integrate for `duration` with RK4 (step `h`) or Dormand–Prince; the end state.
fn run(
    m: &Mechanism,
    y0: SVector<f64, 7>,
    tau: Vec3,
    w: Vec3,
    duration: f64,
    adaptive: bool,
) -> SVector<f64, 7> {
    let mut f = rhs(m, tau, w);
    if adaptive {
        let settings = AdaptiveSettings {
            rtol: 1e-12,
            atol: 1e-12,
            ..Default::default()
        };
        let mut stats = AdaptiveStats::default();
        let k1 = f(0.0, &y0).unwrap();
        let mut h = 1e-3;
        dopri5_advance(
            &mut f, 0.0, &y0, duration, &k1, &mut h, &settings, &mut stats,
        )
        .unwrap_or_else(|e| panic!("{e:?}"))
    } else {
        let h = 1e-3;
        let mut y = y0;
        let n = (duration / h).round() as usize;
        for i in 0..n {
            let t = i as f64 * h;
            let k1 = f(t, &y).unwrap();
            y = rk4_step(&mut f, t, &y, h, &k1).unwrap();
        }
        y
    }
}

fn start(m: &Mechanism, rng: &mut Lcg, speed: f64) -> SVector<f64, 7> {
    let (x, v) = state(m, rng);
    let mut y = SVector::<f64, 7>::zeros();
    y.fixed_rows_mut::<3>(0).copy_from(&x);
    y.fixed_rows_mut::<3>(3).copy_from(&(v * speed));
    y
}

#[test]
fn energy_is_conserved_with_no_effort_and_no_friction() {
    let mut rng = Lcg(31);
    for (name, m) in members() {
        let mut m = with_physics(m, &mut rng, false);
        let mut inertia = *m.inertia();
        inertia.gravity = Vec2::zeros();
        m = m.with_inertia(inertia).unwrap();
        for adaptive in [false, true] {
            let y0 = start(&m, &mut rng, 0.05);
            let y1 = run(&m, y0, Vec3::zeros(), Vec3::zeros(), 2.0, adaptive);
            let (e0, e1) = (energy(&m, &y0), energy(&m, &y1));
            assert!(
                (e1 - e0).abs() <= 1e-10 * e0.abs(),
                "{name} (adaptive {adaptive}): E {e0} -> {e1}"
            );
            assert!(
                (y1.fixed_rows::<3>(0) - y0.fixed_rows::<3>(0)).norm() > 1e-3 * m.length_scale()
            );
        }
    }
}

#[test]
fn the_power_balance_holds_with_friction_gravity_and_efforts() {
    let mut rng = Lcg(37);
    for (name, m) in members() {
        let m = with_physics(m, &mut rng, true);
        let l = m.length_scale();
        // Efforts that hold the platform against gravity about where it starts, so it stays
        // inside the workspace for the run.
        let y0 = start(&m, &mut rng, 0.05);
        let (x0, _): (Pose, Vec3) = (y0.fixed_rows::<3>(0).into(), Vec3::zeros());
        let hold = m
            .inverse_dynamics(&x0, &Vec3::zeros(), &Vec3::zeros(), &Vec3::zeros())
            .unwrap();
        let w = Vec3::new(0.01 * l, -0.02 * l, 0.001 * l * l);
        for adaptive in [false, true] {
            let y1 = run(&m, y0, hold, w, 1.0, adaptive);
            let (e0, e1) = (energy(&m, &y0), energy(&m, &y1));
            let work = y1[6];
            let scale = e0.abs().max(e1.abs()).max(work.abs());
            assert!(
                (e1 - e0 - work).abs() <= 1e-10 * scale,
                "{name} (adaptive {adaptive}): ΔE {} vs work {work}",
                e1 - e0
            );
        }
    }
}

#[test]
fn bad_inputs_and_singular_legs_are_typed_errors() {
    let m = Mechanism::reference_rrr();
    let x = m.home_pose();
    let z = Vec3::zeros();
    assert!(matches!(
        m.forward_dynamics(&x, &Vec3::new(f64::NAN, 0.0, 0.0), &z, &z),
        Err(KinematicsError::NonFinite {
            argument: "velocity",
            ..
        })
    ));
    assert!(matches!(
        m.forward_dynamics(&x, &z, &Vec3::new(0.0, f64::INFINITY, 0.0), &z),
        Err(KinematicsError::NonFinite {
            argument: "force",
            ..
        })
    ));
    assert!(matches!(
        m.forward_dynamics_kkt(&x, &z, &z, &Vec3::new(0.0, 0.0, 1e308)),
        Err(KinematicsError::OutOfDomain {
            argument: "wrench",
            ..
        })
    ));
    // Leg 1 stretched: its platform joint exactly a + b = 50 from its base joint.
    let rrr = |a: f64, b: f64, base: (f64, f64), platform: (f64, f64)| Leg {
        kind: LegKind::Rrr {
            proximal_length: a,
            distal_length: b,
        },
        base: Vec2::new(base.0, base.1),
        platform: Vec2::new(platform.0, platform.1),
        working_mode: 1,
        range: JointRange { min: -PI, max: PI },
    };
    let s = Mechanism::new([
        rrr(30.0, 20.0, (0.0, 0.0), (-5.0, 0.0)),
        rrr(40.0, 35.0, (100.0, 0.0), (5.0, 0.0)),
        rrr(50.0, 45.0, (50.0, 86.6), (0.0, 8.0)),
    ])
    .unwrap();
    let stretched = Pose::new(55.0, 0.0, 0.0);
    for r in [
        s.forward_dynamics(&stretched, &z, &z, &z),
        s.forward_dynamics_kkt(&stretched, &z, &z, &z),
    ] {
        assert!(
            matches!(r, Err(KinematicsError::LegSingular { leg: 0, .. })),
            "{r:?}"
        );
    }
    let mut inertia = *m.inertia();
    inertia.legs[1].distal.mass = -1.0;
    assert!(matches!(
        m.clone().with_inertia(inertia),
        Err(ModelError::Negative { argument, .. }) if argument == "legs[1].distal.mass"
    ));
    let mut inertia = *m.inertia();
    inertia.platform.inertia = 0.0;
    assert!(matches!(
        m.clone().with_inertia(inertia),
        Err(ModelError::NotPositive { argument, .. }) if argument == "platform.inertia"
    ));
    let mut inertia = *m.inertia();
    inertia.legs[2] = LegInertia {
        passive_damping: f64::NAN,
        ..inertia.legs[2]
    };
    assert!(matches!(
        m.with_inertia(inertia),
        Err(ModelError::NonFinite { argument, .. }) if argument == "legs[2].passive_damping"
    ));
    let _ = MechanismInertia::default_for(Mechanism::reference_prr().legs());
}

/// `Mechanism::simulate`: free motion keeps its energy under RK4 and Dormand–Prince (and
/// equals the hand-integrated run of `energy_is_conserved_…` above, sample for sample, with
/// RK4); a push that stretches an RRR leg stops with a typed error before the elbow could flip,
/// the samples before it kept; a leg leaving its range stops with `OutsideRange`; bad settings
/// are refused before anything runs.
#[test]
fn simulate_keeps_energy_and_stops_where_a_leg_cannot_follow() {
    use rpr3_core::simulate::{
        ForceError, ForceSampling, Method, SimulationError, SimulationSettings,
    };
    let m = Mechanism::reference_rrr();
    let free = |_t: f64, _x: &Pose, _v: &Vec3| Ok::<_, ForceError>(Vec3::zeros());
    let x0 = m.home_pose() + Pose::new(2.0, -1.0, 0.1);
    let v0 = Vec3::new(0.5, -0.3, 0.05);
    for method in [Method::Rk4, Method::DormandPrince(Default::default())] {
        let s = SimulationSettings {
            duration: 2.0,
            method,
            ..Default::default()
        };
        let run = m.simulate(&x0, &v0, free, &s).unwrap();
        assert_eq!(run.len(), 2001);
        let e = |k: usize| run.kinetic_energy[k] + run.potential_energy[k];
        assert!(
            (e(2000) - e(0)).abs() <= 1e-10 * e(0),
            "{method:?}: {} -> {}",
            e(0),
            e(2000)
        );
        // Each sample is the model at its state.
        let k = 1234;
        let q = m.inverse_kinematics(&run.pose[k]).unwrap();
        assert_eq!(run.actuated[k], q);
        assert_eq!(
            run.acceleration[k],
            m.forward_dynamics(
                &run.pose[k],
                &run.velocity[k],
                &Vec3::zeros(),
                &Vec3::zeros()
            )
            .unwrap()
        );
    }
    // The same run by hand (RK4 of the minimal form): the same bits.
    let s = SimulationSettings {
        duration: 0.1,
        ..Default::default()
    };
    let run = m.simulate(&x0, &v0, free, &s).unwrap();
    let mut f = rhs(&m, Vec3::zeros(), Vec3::zeros());
    let mut y = SVector::<f64, 7>::zeros();
    y.fixed_rows_mut::<3>(0).copy_from(&x0);
    y.fixed_rows_mut::<3>(3).copy_from(&v0);
    for i in 0..100 {
        let k1 = f(i as f64 * 1e-3, &y).unwrap();
        y = rk4_step(&mut f, i as f64 * 1e-3, &y, 1e-3, &k1).unwrap();
    }
    assert_eq!(run.pose[100], y.fixed_rows::<3>(0).into_owned());

    // Pushed along +x, leg 2 (whose base joint is at the far corner) is driven towards its
    // reach: the run stops with a typed error, never past it.
    let push = |_t: f64, _x: &Pose, _v: &Vec3| Ok::<_, ForceError>(Vec3::new(0.0, 2e4, 2e4));
    let s = SimulationSettings {
        duration: 5.0,
        ..Default::default()
    };
    let failure = m
        .simulate(&m.home_pose(), &Vec3::zeros(), push, &s)
        .unwrap_err();
    match &failure.error {
        SimulationError::Dynamics { t, error } => {
            assert!(
                matches!(
                    error,
                    KinematicsError::LegSingular { .. } | KinematicsError::Unreachable { .. }
                ),
                "{error:?}"
            );
            assert!(*t > 0.0 && failure.trajectory.len() > 1);
            let last = failure.trajectory.len() - 1;
            // Every kept sample has every elbow in its working mode.
            let modes = m
                .working_modes(
                    &failure.trajectory.pose[last],
                    &failure.trajectory.actuated[last],
                )
                .unwrap();
            assert_eq!(modes, [1, 1, 1]);
        }
        other => panic!("{other:?}"),
    }

    // A PRR slider leaves its rail's range.
    let p = Mechanism::reference_prr();
    let hold = |_t: f64, _x: &Pose, _v: &Vec3| Ok::<_, ForceError>(Vec3::zeros());
    let s = SimulationSettings {
        duration: 2.0,
        force_sampling: ForceSampling::ZeroOrderHold,
        ..Default::default()
    };
    let failure = match p.simulate(&p.home_pose(), &Vec3::new(80.0, 0.0, 0.0), hold, &s) {
        Ok(r) => panic!("ran through: {} samples", r.len()),
        Err(f) => f,
    };
    assert!(
        matches!(
            failure.error,
            SimulationError::OutsideRange {
                kind: "PRR",
                what: "slider position",
                ..
            } | SimulationError::Dynamics { .. }
        ),
        "{}",
        failure.error
    );

    // Settings.
    for s in [
        SimulationSettings {
            dt: 0.0,
            ..Default::default()
        },
        SimulationSettings {
            duration: f64::NAN,
            ..Default::default()
        },
        SimulationSettings {
            form: rpr3_core::simulate::Form::Kkt,
            ..Default::default()
        },
    ] {
        let e = m.simulate(&x0, &v0, free, &s).unwrap_err();
        assert!(
            matches!(e.error, SimulationError::InvalidSettings { .. }),
            "{}",
            e.error
        );
        assert!(e.trajectory.is_empty());
    }
    let e = m
        .simulate(
            &Pose::new(1e6, 0.0, 0.0),
            &v0,
            free,
            &SimulationSettings::default(),
        )
        .unwrap_err();
    assert!(
        matches!(
            e.error,
            SimulationError::InitialState(KinematicsError::Unreachable { .. })
        ),
        "{}",
        e.error
    );
}

/// The computed-torque controllers on members (the 3-RPR's, written once over
/// `ControlModel`): with the exact model, the error obeys `ë + K_v ė + K_p e = 0` — in the pose
/// (operational space) or in the actuated coordinates (joint space) — so from an initial error
/// and at rest it follows the closed form `e(t) = e₀ (r₂ e^{r₁t} − r₁ e^{r₂t})/(r₂ − r₁)`
/// (`r₁, r₂` the roots of `s² + K_v s + K_p`), written here; PD plus gravity brings a member
/// in a vertical plane to rest at its set point.
#[test]
fn computed_torque_on_members_follows_the_closed_form_error() {
    use rpr3_core::control::{Gains, JointComputedTorque, OperationalComputedTorque, PdGravity};
    use rpr3_core::reference::Constant;
    use rpr3_core::simulate::SimulationSettings;
    let (kp, kv) = (20.0_f64, 10.0_f64);
    let disc = (kv * kv - 4.0 * kp).sqrt();
    let (r1, r2) = ((-kv + disc) / 2.0, (-kv - disc) / 2.0);
    let closed = |e0: f64, t: f64| e0 * (r2 * (r1 * t).exp() - r1 * (r2 * t).exp()) / (r2 - r1);
    let gains = Gains {
        kp: rpr3_core::Mat3::identity() * kp,
        kv: rpr3_core::Mat3::identity() * kv,
    };
    let mut rng = Lcg(41);
    for (name, m) in members() {
        let m = with_physics(m, &mut rng, true);
        let l = m.length_scale();
        let target = m.home_pose();
        let x0 = target + Pose::new(0.02 * l, -0.015 * l, 0.05);
        let settings = SimulationSettings {
            duration: 1.0,
            ..Default::default()
        };
        // Operational space: the pose error.
        let ct = OperationalComputedTorque {
            model: m.clone(),
            reference: Constant(target),
            gains,
        };
        let run = m.simulate(&x0, &Vec3::zeros(), ct, &settings).unwrap();
        for k in [250, 500, 1000] {
            let t = run.t[k];
            let e = run.pose[k] - target;
            let want = (x0 - target).map(|e0| closed(e0, t));
            assert!(
                (e - want).norm() <= 1e-7 * (x0 - target).norm(),
                "{name} operational at t = {t}: {e} vs {want}"
            );
        }
        // Joint space: the actuated coordinates' error.
        let ct = JointComputedTorque {
            model: m.clone(),
            reference: Constant(target),
            gains,
        };
        let run = m.simulate(&x0, &Vec3::zeros(), ct, &settings).unwrap();
        let (q_d, q0) = (
            m.inverse_kinematics(&target).unwrap(),
            m.inverse_kinematics(&x0).unwrap(),
        );
        for k in [250, 500, 1000] {
            let t = run.t[k];
            let e = run.actuated[k] - q_d;
            let want = (q0 - q_d).map(|e0| closed(e0, t));
            assert!(
                (e - want).norm() <= 1e-7 * (q0 - q_d).norm(),
                "{name} joint at t = {t}: {e} vs {want}"
            );
        }
        // PD plus gravity, each leg's gains scaled by its row of J (a torque per radian for an
        // RRR leg): at rest near the set point after 10 s.
        let mass = m.mass_matrix(&target).unwrap()[(0, 0)];
        let j = m.jacobian(&target).unwrap();
        let per_leg = Vec3::from_fn(|i, _| mass / j.row(i).fixed_columns::<2>(0).norm_squared());
        let pd = PdGravity {
            model: m.clone(),
            reference: Constant(target),
            gains: Gains {
                kp: rpr3_core::Mat3::from_diagonal(&(per_leg * 400.0)),
                kv: rpr3_core::Mat3::from_diagonal(&(per_leg * 40.0)),
            },
            feedforward: false,
        };
        let s = SimulationSettings {
            duration: 10.0,
            ..Default::default()
        };
        let run = m.simulate(&x0, &Vec3::zeros(), pd, &s).unwrap();
        let last = run.len() - 1;
        assert!(
            (run.pose[last] - target).norm() <= 1e-3 * (x0 - target).norm(),
            "{name} PD+gravity: {}",
            run.pose[last] - target
        );
    }
}

/// The documented defaults (docs/model.md §12): a member built from its legs has the 3-RPR's
/// platform; an RPR leg the 3-RPR's cylinder and piston (bars of 60, mass 2 and of 30, mass 1);
/// RRR links and a PRR distal link uniform bars of mass 1 of their lengths (centre L/2,
/// inertia L²/12); a PRR slider of mass 1; no gravity, no friction. (The survivors of
/// `cargo mutants` on family/dynamics.rs: nothing asserted them.)
#[test]
fn default_mass_properties_are_the_documented_ones() {
    let bar = |m: f64, l: f64| LinkInertia {
        mass: m,
        com: l / 2.0,
        inertia: m * l * l / 12.0,
    };
    let rrr = Mechanism::reference_rrr();
    let prr = Mechanism::reference_prr();
    let rpr = Mechanism::new(*Mechanism::from_robot(&Robot::reference()).legs()).unwrap();
    for m in [&rrr, &prr, &rpr] {
        let i = m.inertia();
        assert_eq!((i.platform.mass, i.platform.inertia), (3.0, 25.0));
        assert_eq!(i.gravity, Vec2::zeros());
        for l in &i.legs {
            assert!(!l.has_damping());
        }
    }
    for l in &rrr.inertia().legs {
        assert_eq!((l.proximal, l.distal), (bar(1.0, 40.0), bar(1.0, 35.0)));
    }
    for l in &prr.inertia().legs {
        assert_eq!(l.proximal.mass, 1.0);
        assert_eq!(l.distal, bar(1.0, 40.0));
    }
    for l in &rpr.inertia().legs {
        assert_eq!((l.proximal, l.distal), (bar(2.0, 60.0), bar(1.0, 30.0)));
    }
}
