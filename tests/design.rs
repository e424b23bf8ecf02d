//! Design metrics against independent routes: the exact workspace area against Monte Carlo
//! sampling of the inverse kinematics, the singularity-free area against a sampled sign of
//! det J_A, the conditioning statistics against the pointwise conditioning, the mode count
//! against a brute-force scan written here, the cuspidal property on a published cuspidal
//! design, the task metrics against the closed-form error dynamics of computed torque and the
//! inverse dynamics along it; the batch against one-by-one evaluation, bit for bit.

use rpr3_core::design::{
    Controller, DesignSettings, Task, TaskKind, TaskRegion, evaluate, evaluate_batch,
};
use rpr3_core::reference::Sampled;
use rpr3_core::scenario::{ScenarioOptions, run_scenario};
use rpr3_core::{ModeChangeSettings, Pose, Robot, RobotDescription, Stroke, Vec2, Vec3};
use std::f64::consts::{FRAC_PI_6, PI, TAU};

mod common;
use common::{Lcg, ipc_design};

fn with_strokes(mut d: RobotDescription, min: f64, max: f64) -> Robot {
    d.strokes = [Stroke { min, max }; 3];
    Robot::new(d).unwrap()
}

/// A design with dissimilar base and platform (a general conic as singularity locus).
fn general() -> Robot {
    let mut d = RobotDescription::reference();
    d.base = [
        Vec2::new(0.0, 0.0),
        Vec2::new(90.0, 5.0),
        Vec2::new(35.0, 80.0),
    ];
    d.platform = [
        Vec2::new(-6.0, -4.0),
        Vec2::new(9.0, -2.0),
        Vec2::new(1.0, 8.0),
    ];
    d.strokes = [Stroke {
        min: 20.0,
        max: 85.0,
    }; 3];
    Robot::new(d).unwrap()
}

/// A box holding every position where all legs can be in their strokes.
fn sampling_box(r: &Robot) -> (Vec2, Vec2) {
    let reach = r.strokes().iter().map(|s| s.max).fold(0.0, f64::max) + r.length_scale();
    let (mut lo, mut hi) = (Vec2::repeat(f64::INFINITY), Vec2::repeat(f64::NEG_INFINITY));
    for b in r.base() {
        lo = lo.inf(&(b - Vec2::repeat(reach)));
        hi = hi.sup(&(b + Vec2::repeat(reach)));
    }
    (lo, hi)
}

/// Monte Carlo estimate of the constant-orientation workspace area by the inverse
/// kinematics, with its standard error.
fn mc_area(r: &Robot, phi: f64, n: usize, rng: &mut Lcg) -> (f64, f64) {
    let (lo, hi) = sampling_box(r);
    let box_area = (hi.x - lo.x) * (hi.y - lo.y);
    let hits = (0..n)
        .filter(|_| {
            let p = Pose::new(rng.range(lo.x, hi.x), rng.range(lo.y, hi.y), phi);
            r.within_strokes(&r.leg_lengths(&p))
        })
        .count() as f64;
    let f = hits / n as f64;
    (f * box_area, box_area * (f * (1.0 - f) / n as f64).sqrt())
}

#[test]
fn workspace_area_agrees_with_monte_carlo_inverse_kinematics() {
    let mut rng = Lcg(7);
    let designs = [
        Robot::reference(),
        with_strokes(RobotDescription::equilateral(120.0, 20.0), 25.0, 100.0),
        general(),
    ];
    for r in &designs {
        let phis = vec![0.0, -FRAC_PI_6, 0.9];
        let s = DesignSettings {
            orientations: phis.clone(),
            ..Default::default()
        };
        let m = evaluate(r, &s).unwrap();
        let mut exact = Vec::new();
        for &phi in &phis {
            let (a, se) = mc_area(r, phi, 300_000, &mut rng);
            // The exact area at this orientation, through a one-orientation evaluation.
            let one = evaluate(
                r,
                &DesignSettings {
                    orientations: vec![phi],
                    ..Default::default()
                },
            )
            .unwrap()
            .workspace_area;
            assert!(
                (one - a).abs() < 4.0 * se + 1e-9,
                "phi {phi}: exact {one}, Monte Carlo {a} ± {se}"
            );
            exact.push(one);
        }
        let mean = exact.iter().sum::<f64>() / 3.0;
        let min = exact.iter().copied().fold(f64::INFINITY, f64::min);
        assert!((m.workspace_area - mean).abs() < 1e-12 * mean);
        assert_eq!(m.workspace_area_min, min);
    }
}

#[test]
fn singularity_free_area_agrees_with_the_sampled_sign_of_det() {
    // Strokes 10…120 let the singularity circle of φ = −π/6 cut the workspace in two parts
    // (one per sign of det J_A, each connected); the metric is the larger.
    let r = with_strokes(RobotDescription::reference(), 10.0, 120.0);
    let phi = -FRAC_PI_6;
    let s = DesignSettings {
        orientations: vec![phi],
        grid_nodes: 201,
        ..Default::default()
    };
    let m = evaluate(&r, &s).unwrap();
    let grid = r.workspace_grid(phi, 201).unwrap();
    let regions = r
        .workspace_map(phi, &grid, None)
        .unwrap()
        .singularity_free_regions();
    let big: Vec<_> = regions.regions.iter().filter(|g| g.nodes > 50).collect();
    assert_eq!(big.len(), 2, "{:?}", regions.regions);
    assert!(big[0].sign != big[1].sign);
    let mut rng = Lcg(11);
    let (lo, hi) = sampling_box(&r);
    let n = 400_000;
    let (mut pos, mut neg) = (0usize, 0usize);
    for _ in 0..n {
        let p = Pose::new(rng.range(lo.x, hi.x), rng.range(lo.y, hi.y), phi);
        if r.within_strokes(&r.leg_lengths(&p)) {
            match r.singularity_det(&p) {
                Ok(d) if d > 0.0 => pos += 1,
                Ok(d) if d < 0.0 => neg += 1,
                _ => {}
            }
        }
    }
    let box_area = (hi.x - lo.x) * (hi.y - lo.y);
    let larger = pos.max(neg) as f64 / n as f64 * box_area;
    assert!(
        (m.singularity_free_area - larger).abs() < 0.03 * larger,
        "metric {}, Monte Carlo {larger}",
        m.singularity_free_area
    );
    // Without the singularity (φ = 0 on the reference strokes) the region is the workspace.
    let r0 = Robot::reference();
    let m0 = evaluate(
        &r0,
        &DesignSettings {
            grid_nodes: 201,
            ..Default::default()
        },
    )
    .unwrap();
    assert!((m0.singularity_free_area - m0.workspace_area).abs() < 0.02 * m0.workspace_area);
    // Never more than the workspace: its exact area times a share of its nodes (on the
    // reference design the grid's nodes × cell area had given 3266 against the exact 3243).
    assert!(m0.singularity_free_area <= m0.workspace_area);
    assert!(m.singularity_free_area <= m.workspace_area);
    // At a singular orientation nothing is singularity-free.
    let ms = evaluate(
        &r0,
        &DesignSettings {
            orientations: vec![-PI / 3.0],
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(ms.singularity_free_area, 0.0);
}

/// Linear interpolation between order statistics, written again.
fn quantile(mut v: Vec<f64>, q: f64) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let pos = q * (v.len() - 1) as f64;
    let (i, f) = (pos.floor() as usize, pos.fract());
    if i + 1 < v.len() {
        v[i] * (1.0 - f) + v[i + 1] * f
    } else {
        v[i]
    }
}

#[test]
fn conditioning_statistics_agree_with_the_pointwise_conditioning() {
    let r = general();
    let phis = [0.0, 0.4];
    let n = 31;
    let s = DesignSettings {
        orientations: phis.to_vec(),
        grid_nodes: n,
        quantile: 0.1,
        ..Default::default()
    };
    let m = evaluate(&r, &s).unwrap();
    let mut vals = Vec::new();
    for &phi in &phis {
        // The grid over the exact workspace's bounding box, enlarged by 5 %.
        let (lo, hi) = r
            .constant_orientation_workspace(phi)
            .unwrap()
            .bounding_box()
            .unwrap();
        let pad = 0.05 * (hi - lo).max();
        let (x0, x1, y0, y1) = (lo.x - pad, hi.x + pad, lo.y - pad, hi.y + pad);
        for j in 0..n {
            for i in 0..n {
                let x = x0 + i as f64 * (x1 - x0) / (n - 1) as f64;
                let y = y0 + j as f64 * (y1 - y0) / (n - 1) as f64;
                let p = Pose::new(x, y, phi);
                if r.within_strokes(&r.leg_lengths(&p)) {
                    vals.push(r.conditioning(&p).unwrap());
                }
            }
        }
    }
    assert!(vals.len() > 200);
    let mean = vals.iter().sum::<f64>() / vals.len() as f64;
    let min = vals.iter().copied().fold(f64::INFINITY, f64::min);
    assert!((m.conditioning_mean - mean).abs() < 1e-9, "{m:?} {mean}");
    assert!((m.conditioning_min - min).abs() < 1e-9);
    assert!((m.conditioning_quantile - quantile(vals, 0.1)).abs() < 1e-9);
    assert!(m.region_coverage.is_nan());

    // Over a task region: the nodes of the rectangle inside the strokes.
    let region = TaskRegion {
        x: (40.0, 65.0),
        y: (20.0, 40.0),
        nodes: 11,
    };
    let m = evaluate(
        &r,
        &DesignSettings {
            orientations: vec![0.0],
            region: Some(region),
            ..Default::default()
        },
    )
    .unwrap();
    let mut inside = Vec::new();
    for j in 0..11 {
        for i in 0..11 {
            let p = Pose::new(40.0 + 2.5 * i as f64, 20.0 + 2.0 * j as f64, 0.0);
            if r.within_strokes(&r.leg_lengths(&p)) {
                inside.push(r.conditioning(&p).unwrap());
            }
        }
    }
    assert!((m.region_coverage - inside.len() as f64 / 121.0).abs() < 1e-15);
    let mean = inside.iter().sum::<f64>() / inside.len() as f64;
    assert!((m.conditioning_mean - mean).abs() < 1e-9);
}

/// Assembly modes counted by brute force: the orientation `φ` is scanned densely; legs 1 and
/// 2 put the platform origin on two circles (centres `B_i − R(φ)P_i`, radii `q_i`) that meet
/// in up to two points; each mode is a zero of leg 3's residual along one of the two branches.
fn brute_force_mode_count(r: &Robot, q: &Vec3) -> usize {
    let n = 200_000;
    let rot =
        |p: f64, v: &Vec2| Vec2::new(p.cos() * v.x - p.sin() * v.y, p.sin() * v.x + p.cos() * v.y);
    let resid = |phi: f64, branch: f64| -> Option<f64> {
        let c: Vec<Vec2> = (0..3)
            .map(|i| r.base()[i] - rot(phi, &r.platform()[i]))
            .collect();
        let d = c[1] - c[0];
        let dist = d.norm();
        let a = (q[0] * q[0] - q[1] * q[1] + dist * dist) / (2.0 * dist);
        let h2 = q[0] * q[0] - a * a;
        if h2 < 0.0 {
            return None;
        }
        let e = d / dist;
        let p = c[0] + a * e + branch * h2.sqrt() * Vec2::new(-e.y, e.x);
        Some((p - c[2]).norm_squared() - q[2] * q[2])
    };
    let mut count = 0;
    for branch in [1.0, -1.0] {
        let mut prev: Option<f64> = None;
        for k in 0..=n {
            let phi = -PI + TAU * k as f64 / n as f64;
            let v = resid(phi, branch);
            if let (Some(a), Some(b)) = (prev, v) {
                if (a > 0.0) != (b > 0.0) {
                    count += 1;
                }
            }
            prev = v;
        }
    }
    count
}

#[test]
fn assembly_mode_count_agrees_with_a_brute_force_scan() {
    let mut rng = Lcg(3);
    let mut seen = std::collections::BTreeSet::new();
    let mut designs = vec![Robot::reference(), general()];
    for _ in 0..4 {
        let mut d = RobotDescription::reference();
        d.base = [
            Vec2::new(0.0, 0.0),
            Vec2::new(rng.range(60.0, 120.0), rng.range(-10.0, 10.0)),
            Vec2::new(rng.range(10.0, 80.0), rng.range(50.0, 110.0)),
        ];
        d.platform = [
            Vec2::new(rng.range(-30.0, -5.0), rng.range(-20.0, 0.0)),
            Vec2::new(rng.range(5.0, 30.0), rng.range(-20.0, 0.0)),
            Vec2::new(rng.range(-10.0, 10.0), rng.range(5.0, 30.0)),
        ];
        designs.push(Robot::new(d).unwrap());
    }
    for r in &designs {
        for _ in 0..4 {
            let home = r.home_pose();
            let pose = Pose::new(
                home[0] + rng.range(-15.0, 15.0),
                home[1] + rng.range(-15.0, 15.0),
                rng.range(-1.0, 1.0),
            );
            let m = evaluate(
                r,
                &DesignSettings {
                    orientations: vec![],
                    mode_pose: Some(pose),
                    ..Default::default()
                },
            )
            .unwrap();
            let brute = brute_force_mode_count(r, &r.leg_lengths(&pose));
            assert_eq!(m.assembly_modes, brute, "{:?} at {pose:?}", r.base());
            seen.insert(brute);
        }
    }
    // Six modes: the published design of Innocenti & Parenti-Castelli at q = (14.98, 15.38, 12).
    let ipc = ipc_design();
    let q = Vec3::new(14.98, 15.38, 12.0);
    for mode in ipc.assembly_modes(&q).unwrap() {
        let m = evaluate(
            &ipc,
            &DesignSettings {
                orientations: vec![],
                mode_pose: Some(mode.pose),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(m.assembly_modes, brute_force_mode_count(&ipc, &q));
        seen.insert(m.assembly_modes);
    }
    assert!(seen.contains(&6) && seen.contains(&2), "{seen:?}");
}

#[test]
fn cuspidal_on_the_published_design_and_not_on_the_reference() {
    let r = ipc_design();
    let q = Vec3::new(14.98, 15.38, 12.0);
    let pose = r.assembly_modes(&q).unwrap()[0].pose;
    let s = DesignSettings {
        orientations: vec![],
        mode_pose: Some(pose),
        cuspidal: Some(ModeChangeSettings {
            joint_ranges: Some([(5.0, 30.0), (5.0, 30.0), (12.0, 12.0)]),
            nodes: 31,
        }),
        ..Default::default()
    };
    let m = evaluate(&r, &s).unwrap();
    assert_eq!(m.assembly_modes, 6);
    assert_eq!(m.cuspidal, Some(true));
    let reference = Robot::reference();
    let m = evaluate(
        &reference,
        &DesignSettings {
            orientations: vec![],
            cuspidal: Some(ModeChangeSettings {
                nodes: 5,
                ..Default::default()
            }),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(m.cuspidal, Some(false));
    // Leg lengths outside the searched box: the test does not apply.
    let m = evaluate(
        &reference,
        &DesignSettings {
            orientations: vec![],
            mode_pose: Some(Pose::new(50.0, 28.0, 0.0)),
            cuspidal: Some(ModeChangeSettings {
                joint_ranges: Some([(40.0, 41.0); 3]),
                nodes: 5,
            }),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(m.cuspidal, None);
}

fn scenario_task(name: &str, duration: f64) -> Task {
    Task {
        kind: TaskKind::Scenario(name.into()),
        dt: None,
        duration: Some(duration),
        kp: None,
        kv: None,
        force_limit: None,
    }
}

/// With an exact model, operational computed torque gives `x̃̈ + K_v x̃̇ + K_p x̃ = 0` in each
/// coordinate: from rest, `x̃(t) = x̃(0)·g(t)`, `g = (s₂e^{s₁t} − s₁e^{s₂t})/(s₂ − s₁)`,
/// `s₁,₂ = −5 ± √5` for `K_p = 20`, `K_v = 10`. The tracking errors follow from `g`; the forces
/// from the inverse dynamics along `x_d − x̃(0)g(t)`.
#[test]
fn task_metrics_agree_with_the_closed_form_error_dynamics() {
    let r = Robot::reference();
    let duration = 3.0;
    let s = DesignSettings {
        orientations: vec![],
        task: Some(scenario_task("control-operational-test1", duration)),
        ..Default::default()
    };
    let t = evaluate(&r, &s).unwrap().task.unwrap();
    assert!(t.completed);
    let xd = Pose::new(70.0, 40.0, -FRAC_PI_6);
    let e0 = xd - r.home_pose();
    let norm = |e: &Vec3| (e[0] * e[0] + e[1] * e[1] + (r.platform_radius() * e[2]).powi(2)).sqrt();
    let (s1, s2) = (-5.0 + 5f64.sqrt(), -5.0 - 5f64.sqrt());
    let g = |t: f64| (s2 * (s1 * t).exp() - s1 * (s2 * t).exp()) / (s2 - s1);
    let dg = |t: f64| s1 * s2 * ((s1 * t).exp() - (s2 * t).exp()) / (s2 - s1);
    let ddg = |t: f64| s1 * s2 * (s1 * (s1 * t).exp() - s2 * (s2 * t).exp()) / (s2 - s1);
    let steps = (duration / 1e-3).round() as usize;
    let (mut sum_e2, mut sum_f2, mut peak_f) = (0.0, 0.0, 0.0f64);
    for k in 0..=steps {
        let tk = k as f64 * 1e-3;
        sum_e2 += (norm(&e0) * g(tk)).powi(2);
        let x = xd - e0 * g(tk);
        let tau = r
            .inverse_dynamics(&x, &(-e0 * dg(tk)), &(-e0 * ddg(tk)), &Vec3::zeros())
            .unwrap();
        sum_f2 += tau.norm_squared();
        peak_f = peak_f.max(tau.abs().max());
    }
    let n = (steps + 1) as f64;
    assert!((t.peak_error - norm(&e0)).abs() < 1e-9 * norm(&e0));
    let rms_e = (sum_e2 / n).sqrt();
    assert!(
        (t.rms_error - rms_e).abs() < 2e-3 * rms_e,
        "{} vs {rms_e}",
        t.rms_error
    );
    assert!((t.final_error - norm(&e0) * g(duration)).abs() < 1e-2 * norm(&e0) * g(duration));
    // The zero-order hold holds each force for a step: agreement to the step's order.
    assert!(
        (t.peak_force - peak_f).abs() < 1e-2 * peak_f,
        "{} vs {peak_f}",
        t.peak_force
    );
    let rms_f = (sum_f2 / (3.0 * n)).sqrt();
    assert!(
        (t.rms_force - rms_f).abs() < 1e-2 * rms_f,
        "{} vs {rms_f}",
        t.rms_force
    );

    // The same run through the scenario route.
    let run = run_scenario(
        "control-operational-test1",
        &r,
        &ScenarioOptions {
            duration: Some(duration),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(t.peak_force, run.summary.peak_force);
    assert_eq!(t.peak_error, run.summary.peak_error);
    assert_eq!(t.final_error, run.summary.final_error);
}

#[test]
fn a_reference_task_and_a_model_mismatch() {
    let r = Robot::reference();
    // The constant reference of test 1 as a sampled reference, tracked from rest there, with
    // an exact model: no error, the forces that hold the platform (zero without gravity).
    let xd = Pose::new(70.0, 40.0, -FRAC_PI_6);
    let reference = Sampled::new(vec![0.0, 1.0, 2.0], vec![xd; 3]).unwrap();
    let task = Task {
        kind: TaskKind::Reference {
            reference,
            controller: Controller::Joint,
        },
        dt: None,
        duration: Some(1.0),
        kp: None,
        kv: None,
        force_limit: None,
    };
    let s = DesignSettings {
        orientations: vec![],
        task: Some(task),
        ..Default::default()
    };
    let t = evaluate(&r, &s).unwrap().task.unwrap();
    assert!(
        t.completed && t.peak_error < 1e-9 && t.peak_force < 1e-9,
        "{t:?}"
    );

    // A heavier plant than the model: the controller's error is no longer zero, and the
    // batch with models equals the scenario run with that model.
    let mut d = RobotDescription::reference();
    d.platform_inertia.mass *= 1.3;
    d.platform_inertia.inertia *= 1.3;
    let plant = Robot::new(d).unwrap();
    let s = DesignSettings {
        orientations: vec![],
        task: Some(scenario_task("control-joint-test2", 4.0)),
        ..Default::default()
    };
    let models = [r.clone(), r.clone()];
    let both = evaluate_batch(&[r.clone(), plant.clone()], Some(&models), &s, None).unwrap();
    let matched = both[0].task.unwrap();
    let mismatched = both[1].task.unwrap();
    let run = run_scenario(
        "control-joint-test2",
        &plant,
        &ScenarioOptions {
            duration: Some(4.0),
            model: Some(r.clone()),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(mismatched.peak_force, run.summary.peak_force);
    assert_eq!(mismatched.final_error, run.summary.final_error);
    assert!(mismatched.rms_error > matched.rms_error);
}

#[test]
fn a_batch_equals_one_by_one_evaluation_bit_for_bit() {
    let mut rng = Lcg(5);
    let robots: Vec<Robot> = (0..24)
        .map(|_| {
            let mut d = RobotDescription::equilateral(rng.range(80.0, 120.0), rng.range(5.0, 20.0));
            d.strokes = [Stroke {
                min: rng.range(20.0, 35.0),
                max: rng.range(80.0, 110.0),
            }; 3];
            Robot::new(d).unwrap()
        })
        .collect();
    let s = DesignSettings {
        orientations: vec![0.0, 0.5],
        grid_nodes: 21,
        ..Default::default()
    };
    let mut calls = Vec::new();
    let batch = evaluate_batch(&robots, None, &s, Some(&mut |d, t| calls.push((d, t)))).unwrap();
    assert_eq!(calls.last(), Some(&(24, 24)));
    for (r, m) in robots.iter().zip(&batch) {
        let one = evaluate(r, &s).unwrap();
        // Bit for bit, NaN included.
        assert_eq!(format!("{one:?}"), format!("{m:?}"));
    }
    #[cfg(feature = "parallel")]
    {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let serial = pool.install(|| evaluate_batch(&robots, None, &s, None).unwrap());
        assert_eq!(format!("{serial:?}"), format!("{batch:?}"));
    }
}
