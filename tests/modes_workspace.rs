//! Assembly modes (polynomial route against the scan and a dense multi-start Newton), a
//! six-solution example, non-singular assembly-mode changes, and the workspace tools on other
//! designs than the reference.

use rpr3_core::{ModeChangeSettings, ModeMethod, NewtonSettings, Pose, Robot, Vec2, Vec3};
use std::f64::consts::{FRAC_PI_3, PI, TAU};

mod common;
use common::{Lcg, design, ipc_design, pose_distance, wrap};

/// Distinct solutions of Newton from a dense grid of starts over the base's bounding box
/// (enlarged by the platform) and every orientation.
fn multistart(r: &Robot, q: &Vec3) -> Vec<Pose> {
    let b = r.base();
    let m = r.platform().iter().map(|p| p.norm()).fold(0.0, f64::max) + q.max();
    let (x0, x1) = (
        b.iter().map(|p| p.x).fold(f64::MAX, f64::min) - m,
        b.iter().map(|p| p.x).fold(f64::MIN, f64::max) + m,
    );
    let (y0, y1) = (
        b.iter().map(|p| p.y).fold(f64::MAX, f64::min) - m,
        b.iter().map(|p| p.y).fold(f64::MIN, f64::max) + m,
    );
    let s = NewtonSettings {
        max_iterations: 60,
        ..NewtonSettings::default()
    };
    let mut out: Vec<Pose> = Vec::new();
    let n = 7;
    for i in 0..n {
        for j in 0..n {
            for k in 0..18 {
                let start = Pose::new(
                    x0 + (x1 - x0) * (i as f64 + 0.5) / n as f64,
                    y0 + (y1 - y0) * (j as f64 + 0.5) / n as f64,
                    -PI + TAU * k as f64 / 18.0,
                );
                if let Ok(sol) = r.forward_kinematics(q, &start, &s) {
                    let mut p = sol.pose;
                    p[2] = wrap(p[2]);
                    if !out
                        .iter()
                        .any(|o| pose_distance(r, o, &p) < 1e-7 * r.length_scale())
                    {
                        out.push(p);
                    }
                }
            }
        }
    }
    out
}

fn check_modes(r: &Robot, q: &Vec3, modes: &[rpr3_core::DirectSolution]) {
    assert!(modes.len() <= 6, "{} modes", modes.len());
    for (k, m) in modes.iter().enumerate() {
        assert!(
            (r.leg_lengths(&m.pose) - q).norm() <= 1e-10 * r.length_scale(),
            "residual of {:?}",
            m.pose
        );
        assert!(m.pose[2] > -PI && m.pose[2] <= PI);
        if k > 0 {
            assert!(modes[k - 1].pose[2] <= m.pose[2]);
        }
        for o in &modes[..k] {
            assert!(pose_distance(r, &o.pose, &m.pose) >= 1e-8 * r.length_scale());
        }
    }
}

/// Random general designs and poses: the polynomial route finds every mode the multi-start
/// Newton finds (and nothing that does not realise q), and agrees with the scan wherever the
/// scan resolves the modes.
#[test]
fn polynomial_route_matches_multistart_newton_and_scan() {
    let mut g = Lcg(2024);
    let mut total_modes = 0;
    let mut six = 0;
    for case in 0..60 {
        let big = g.range(20.0, 100.0);
        let small = big * g.range(0.1, 1.2);
        let r = design(
            std::array::from_fn(|_| (g.range(0.0, big), g.range(0.0, big))).map(|p| p),
            std::array::from_fn(|_| (g.range(-small, small), g.range(-small, small))),
        );
        let c = r.base().iter().fold(Vec2::zeros(), |a, b| a + b) / 3.0;
        let x = Pose::new(
            c.x + g.range(-0.3, 0.3) * big,
            c.y + g.range(-0.3, 0.3) * big,
            g.range(-PI, PI),
        );
        let q = r.leg_lengths(&x);
        let found = r.assembly_modes_detailed(&q).unwrap();
        assert_eq!(found.method, ModeMethod::Polynomial);
        let modes = r.assembly_modes(&q).unwrap();
        check_modes(&r, &q, &modes);
        assert!(
            modes
                .iter()
                .any(|m| pose_distance(&r, &m.pose, &x) < 1e-8 * r.length_scale()),
            "case {case}: generating pose missing"
        );
        let newton = multistart(&r, &q);
        for s in &newton {
            let best = modes
                .iter()
                .map(|m| pose_distance(&r, &m.pose, s))
                .fold(f64::INFINITY, f64::min);
            let regular = r.singularity_measure(&r.jacobian(s).unwrap()) > 1e-6;
            let tol = if regular { 1e-8 } else { 1e-4 } * r.length_scale();
            assert!(
                best <= tol,
                "case {case}: Newton solution {s} missing from {modes:?}"
            );
        }
        // Every scan mode is a polynomial mode (the scan may miss close pairs, not add modes).
        for s in r.assembly_modes_scan(&q).unwrap() {
            assert!(
                modes
                    .iter()
                    .any(|m| pose_distance(&r, &m.pose, &s.pose) < 1e-7 * r.length_scale()),
                "case {case}: scan mode {:?} missing",
                s.pose
            );
        }
        total_modes += modes.len();
        six += (modes.len() == 6) as usize;
    }
    assert!(total_modes > 120, "{total_modes}");
    let _ = six;
}

/// The scan's known misses (tests/properties.rs, ignored there): close pairs of modes and a
/// mode on the scan's seam. The polynomial route finds them.
#[test]
fn polynomial_route_finds_the_scans_known_misses() {
    let reference = Robot::reference();
    let close_pair = design(
        [(0.0, 0.0), (100.0, 0.0), (50.0, 100.0 * 3f64.sqrt() / 2.0)],
        [(5.0, -1.0), (6.0, -10.0), (1.0, 0.0)],
    );
    let seam = design(
        [(0.0, 0.0), (100.0, 0.0), (50.0, 100.0 * 3f64.sqrt() / 2.0)],
        [(1.0, -15.0), (15.0, 11.0), (-3.0, 7.0)],
    );
    let cases: [(&Robot, Pose, usize); 3] = [
        (&close_pair, Pose::new(54.0, 19.0, 0.5), 2),
        (
            &reference,
            Pose::new(57.0, 28.87, 2.0 * FRAC_PI_3 + 0.004),
            2,
        ),
        (&seam, Pose::new(70.0, 15.0, 0.0), 0),
    ];
    for (r, x, at_least) in cases {
        let q = r.leg_lengths(&x);
        let modes = r.assembly_modes(&q).unwrap();
        check_modes(r, &q, &modes);
        assert!(
            modes
                .iter()
                .any(|m| pose_distance(r, &m.pose, &x) < 1e-8 * r.length_scale()),
            "{x} missing: {modes:?}"
        );
        assert!(modes.len() >= at_least.max(1));
        for s in multistart(r, &q) {
            assert!(
                modes
                    .iter()
                    .any(|m| pose_distance(r, &m.pose, &s) < 1e-6 * r.length_scale()),
                "{s} missing"
            );
        }
    }
    // The consequence fixed (a reachable q with too few Newton iterations is NotConverged with
    // 2 modes, not NoSolution): tests/properties.rs, `regression_no_solution_for_reachable_lengths`.
}

/// Six real assembly modes. Design: [`ipc_design`]; leg lengths ρ = (14.98, 15.38, 12), as
/// Zein, Wenger & Chablat (2008) are cited for six assembly modes at this q (not checked here
/// against the paper's text; Sauer's case below is). What this test does verify is that the
/// six are real, distinct, realise q, are all found by the dense multi-start Newton too, and
/// that three have each sign of det J_A.
#[test]
fn six_real_assembly_modes() {
    let r = ipc_design();
    let q = Vec3::new(14.98, 15.38, 12.0);
    let found = r.assembly_modes_detailed(&q).unwrap();
    assert_eq!(found.modes.len(), 6, "{:?}", found.modes);
    let modes = r.assembly_modes(&q).unwrap();
    check_modes(&r, &q, &modes);
    let newton = multistart(&r, &q);
    assert_eq!(newton.len(), 6);
    for s in &newton {
        assert!(
            modes
                .iter()
                .any(|m| pose_distance(&r, &m.pose, s) < 1e-8 * r.length_scale())
        );
    }
    assert_eq!(r.assembly_modes_scan(&q).unwrap().len(), 6);
    assert_eq!(found.modes.iter().filter(|m| m.branch > 0).count(), 3);
    assert_eq!(found.modes.iter().filter(|m| m.branch < 0).count(), 3);
    // The sextic's six real roots are the six orientations.
    let s = r.direct_kinematics_polynomial(&q).unwrap();
    let roots = s.real_roots();
    assert_eq!(roots.len(), 6, "{roots:?}");
    for m in &found.modes {
        assert!(
            roots
                .iter()
                .any(|t| (wrap(2.0 * t.atan() - m.pose[2])).abs() < 1e-9)
        );
    }
}

/// docs/model.md §3: for similar triangles the sextic factors into a q-independent quadratic without
/// real roots and a quartic, so at most 4 real modes; the reference design inside its
/// strokes has exactly 2, with opposite signs of det J_A.
#[test]
fn reference_design_sextic_factors() {
    let r = Robot::reference();
    let mut g = Lcg(7);
    let polys: Vec<[f64; 7]> = (0..3)
        .map(|_| {
            let x = Pose::new(g.range(40.0, 60.0), g.range(20.0, 35.0), g.range(-0.5, 0.5));
            r.direct_kinematics_polynomial(&r.leg_lengths(&x))
                .unwrap()
                .coefficients
        })
        .collect();
    // A common quadratic factor: the complex roots shared by every q. Find them from the
    // companion matrix of the first sextic and check they are roots of the others.
    let comp = |c: &[f64; 7]| {
        let n = 6;
        let mut m = nalgebra::DMatrix::<f64>::zeros(n, n);
        for i in 1..n {
            m[(i, i - 1)] = 1.0;
        }
        for i in 0..n {
            m[(i, n - 1)] = -c[i] / c[n];
        }
        m.complex_eigenvalues()
    };
    let ev = comp(&polys[0]);
    let eval = |c: &[f64; 7], z: nalgebra::Complex<f64>| {
        let mut v = nalgebra::Complex::new(0.0, 0.0);
        for k in (0..7).rev() {
            v = v * z + c[k];
        }
        v.norm() / c.iter().map(|a| a.abs()).sum::<f64>() / (1.0 + z.norm()).powi(6)
    };
    let shared: Vec<_> = ev
        .iter()
        .filter(|z| polys[1..].iter().all(|c| eval(c, **z) < 1e-9))
        .collect();
    assert_eq!(shared.len(), 2, "eigenvalues {ev:?}");
    assert!(
        shared.iter().all(|z| z.im.abs() > 1e-3),
        "the shared factor has no real roots: {shared:?}"
    );
    // Exactly 2 modes inside the strokes, opposite branches.
    for _ in 0..20 {
        let x = Pose::new(g.range(40.0, 60.0), g.range(20.0, 35.0), g.range(-0.8, 0.6));
        let q = r.leg_lengths(&x);
        if !r.within_strokes(&q) {
            continue;
        }
        let found = r.assembly_modes_detailed(&q).unwrap();
        assert_eq!(found.modes.len(), 2);
        assert_eq!(found.modes[0].branch * found.modes[1].branch, -1);
    }
}

/// Follow a returned path again independently: Newton warm-started along a finer
/// subdivision, det J_A keeping its sign, ending in the target mode.
fn verify_path(r: &Robot, p: &rpr3_core::ModeChangePath, target: &Pose) {
    let s = NewtonSettings::default();
    let mut x = p.poses[0];
    let sign = r.singularity_det(&x).unwrap() > 0.0;
    for w in p.q.windows(2) {
        for k in 1..=8 {
            let q = w[0] + (w[1] - w[0]) * (k as f64 / 8.0);
            x = r.forward_kinematics(&q, &x, &s).unwrap().pose;
            let d = r.singularity_det(&x).unwrap();
            assert!((d > 0.0) == sign, "det J_A changed sign at q = {q}");
        }
    }
    assert!(
        (p.q[0] - p.q[p.q.len() - 1]).norm() < 1e-12,
        "not a closed path"
    );
    assert!(
        pose_distance(r, &x, target) < 1e-6 * r.length_scale(),
        "ended at {x}, not {target}"
    );
    assert!(p.det.iter().all(|d| (*d > 0.0) == sign) && p.min_measure > 0.0);
}

/// The cuspidal property: on the Innocenti–Parenti-Castelli design, modes of the same branch
/// are joined by closed joint-space paths that never meet det J_A = 0, here in the section
/// ρ3 = 12 of the joint space.
#[test]
fn nonsingular_assembly_mode_change() {
    let r = ipc_design();
    let q = Vec3::new(14.98, 15.38, 12.0);
    let settings = ModeChangeSettings {
        joint_ranges: Some([(5.0, 30.0), (5.0, 30.0), (12.0, 12.0)]),
        nodes: 31,
    };
    let mc = r.mode_changes(&q, &settings, None).unwrap();
    assert_eq!(mc.modes.len(), 6);
    assert!(mc.nonsingular_change_exists());
    for p in &mc.paths {
        assert_ne!(p.from, p.to);
        assert_eq!(mc.modes[p.from].branch, mc.modes[p.to].branch);
        assert!(mc.connected(p.from, p.to));
        assert!(p.q.iter().all(|v| (v[2] - 12.0).abs() < 1e-12));
        verify_path(&r, p, &mc.modes[p.to].pose);
    }
    // Modes of opposite branches are never joined.
    for a in 0..6 {
        for b in 0..6 {
            if mc.modes[a].branch != mc.modes[b].branch {
                assert!(!mc.connected(a, b));
            }
        }
    }
}

/// The reference design is not cuspidal inside its strokes: its two modes have opposite
/// signs of det J_A (docs/model.md §3), so no path joins them.
#[test]
fn reference_design_changes_mode_only_through_a_singularity() {
    let r = Robot::reference();
    let q = r.leg_lengths(&Pose::new(55.0, 30.0, 0.2));
    let mut calls = 0;
    let mc = r
        .mode_changes(
            &q,
            &ModeChangeSettings {
                nodes: 7,
                ..Default::default()
            },
            Some(&mut |_, _| calls += 1),
        )
        .unwrap();
    assert_eq!(mc.modes.len(), 2);
    assert!(!mc.nonsingular_change_exists() && !mc.connected(0, 1));
    assert!(calls >= 2 && mc.vertices > 0 && mc.edges > 0);
}

/// Workspace on a general design: the exact area against a fine indicator count, and
/// reachable orientations against the constant-orientation workspaces.
#[test]
fn workspace_tools_on_a_general_design() {
    let r = ipc_design();
    for phi in [0.0, 0.6, -1.2] {
        let ws = r.constant_orientation_workspace(phi).unwrap();
        let grid = r.workspace_grid(phi, 401).unwrap();
        let map = r.workspace_map(phi, &grid, None).unwrap();
        let cell = (grid.x.1 - grid.x.0) / 400.0 * (grid.y.1 - grid.y.0) / 400.0;
        let count = map.inside.iter().filter(|b| **b).count() as f64 * cell;
        assert!(
            (count - ws.area()).abs() <= 0.01 * ws.area() + 4.0 * cell * 400.0,
            "{phi}: {count} vs {}",
            ws.area()
        );
        // A point inside the workspace at φ lists φ among its reachable orientations.
        for j in (0..grid.ny).step_by(37) {
            for i in (0..grid.nx).step_by(41) {
                let k = map.index(i, j);
                let iv = r
                    .reachable_orientations(&Vec2::new(map.x(i), map.y(j)))
                    .unwrap();
                let listed = iv.iter().any(|&(s, e)| (phi - s).rem_euclid(TAU) <= e - s);
                if map.inside[k] {
                    assert!(listed, "({}, {}) at {phi}: {iv:?}", map.x(i), map.y(j));
                }
            }
        }
    }
}

/// The planar "Stewart platform" of T. Sauer, *Numerical Analysis* (Pearson, 2nd ed. 2012, and
/// the 3rd ed.), chapter 1, Reality Check 1, "Kinematics of the Stewart platform": a 3-RPR with
/// base joints (0, 0), (x1, 0) = (5, 0), (x2, y2) = (0, 6) and platform sides L1 = L3 = 3,
/// L2 = 3√2 with angle γ = π/4 between L3 and L2. Sauer's pose (x, y, θ) is the first platform
/// joint and the angle of side L3; with the platform frame there and its x axis along L3, the
/// platform joints are (0, 0), (L3, 0) = (3, 0) and L2 (cos γ, sin γ) = (3, 3), and Sauer's
/// pose is rpr3's pose.
fn sauer_design() -> Robot {
    let mut d = rpr3_core::RobotDescription::reference();
    d.base = [
        Vec2::new(0.0, 0.0),
        Vec2::new(5.0, 0.0),
        Vec2::new(0.0, 6.0),
    ];
    let (l2, l3, gamma) = (3.0 * 2f64.sqrt(), 3.0, std::f64::consts::FRAC_PI_4);
    d.platform = [
        Vec2::new(0.0, 0.0),
        Vec2::new(l3, 0.0),
        Vec2::new(l2 * gamma.cos(), l2 * gamma.sin()),
    ];
    d.strokes = [rpr3_core::Stroke {
        min: 0.5,
        max: 20.0,
    }; 3];
    Robot::new(d).unwrap()
}

/// Sauer's own route, written from the book and sharing no code with rpr3: for a trial θ the
/// three loop equations p_i² = |strut i|² are linear in (x, y) after subtracting the first,
/// x = N1/D, y = N2/D, and θ is a pose iff f(θ) = N1² + N2² − p1² D² = 0. Returns f(θ) and
/// (x, y).
fn sauer_f(p: [f64; 3], theta: f64) -> (f64, f64, f64) {
    let (x1, x2, y2) = (5.0, 0.0, 6.0);
    let (l2, l3, gamma) = (3.0 * 2f64.sqrt(), 3.0, std::f64::consts::FRAC_PI_4);
    let (p1, p2, p3) = (p[0], p[1], p[2]);
    let a2 = l3 * theta.cos() - x1;
    let b2 = l3 * theta.sin();
    let a3 = l2 * (theta + gamma).cos() - x2;
    let b3 = l2 * (theta + gamma).sin() - y2;
    let n1 =
        b3 * (p2 * p2 - p1 * p1 - a2 * a2 - b2 * b2) - b2 * (p3 * p3 - p1 * p1 - a3 * a3 - b3 * b3);
    let n2 = -a3 * (p2 * p2 - p1 * p1 - a2 * a2 - b2 * b2)
        + a2 * (p3 * p3 - p1 * p1 - a3 * a3 - b3 * b3);
    let d = 2.0 * (a2 * b3 - b2 * a3);
    (n1 * n1 + n2 * n2 - p1 * p1 * d * d, n1 / d, n2 / d)
}

/// The roots of Sauer's f on (−π, π]: sign changes on a grid of 20 000 intervals, bisected to
/// the last bit.
fn sauer_roots(p: [f64; 3]) -> Vec<f64> {
    let n = 20_000;
    let at = |k: usize| -PI + TAU * k as f64 / n as f64;
    let mut roots = Vec::new();
    for k in 0..n {
        let (mut a, mut b) = (at(k), at(k + 1));
        let (fa, fb) = (sauer_f(p, a).0, sauer_f(p, b).0);
        if fa == 0.0 {
            roots.push(a);
            continue;
        }
        if fa.signum() == fb.signum() {
            continue;
        }
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if m <= a || m >= b {
                break;
            }
            if sauer_f(p, m).0.signum() == fa.signum() {
                a = m;
            } else {
                b = m;
            }
        }
        roots.push(0.5 * (a + b));
    }
    roots
}

/// Sauer's loop equations (p_i² = |strut i|², his parametrisation, not rpr3's `leg_lengths`)
/// at a pose: the largest |p_i − |strut i||.
fn sauer_residual(p: [f64; 3], pose: &Pose) -> f64 {
    let (x, y, t) = (pose[0], pose[1], pose[2]);
    let (l2, l3, gamma) = (3.0 * 2f64.sqrt(), 3.0, std::f64::consts::FRAC_PI_4);
    let v1 = (x, y);
    let v2 = (x + l3 * t.cos() - 5.0, y + l3 * t.sin());
    let v3 = (x + l2 * (t + gamma).cos(), y + l2 * (t + gamma).sin() - 6.0);
    [v1, v2, v3]
        .iter()
        .zip(p)
        .map(|(v, pi)| (v.0.hypot(v.1) - pi).abs())
        .fold(0.0, f64::max)
}

/// rpr3's modes for Sauer's struts: exactly `count` of them, each realising the struts in
/// Sauer's loop equations to 1e-12, matching his f's roots one to one (θ to 1e-9, (x, y) to
/// 1e-8), and found again by the dense multi-start Newton.
fn check_sauer(p: [f64; 3], count: usize) -> Vec<Pose> {
    let r = sauer_design();
    let q = Vec3::from(p);
    let found = r.assembly_modes_detailed(&q).unwrap();
    assert_eq!(found.method, ModeMethod::Polynomial);
    let modes: Vec<Pose> = found.modes.iter().map(|m| m.pose).collect();
    assert_eq!(modes.len(), count, "{modes:?}");
    check_modes(&r, &q, &r.assembly_modes(&q).unwrap());
    let roots = sauer_roots(p);
    assert_eq!(roots.len(), count, "Sauer's f has roots {roots:?}");
    for m in &modes {
        assert!(sauer_residual(p, m) < 1e-12, "{m:?}");
        let t = roots
            .iter()
            .copied()
            .min_by(|a, b| wrap(a - m[2]).abs().total_cmp(&wrap(b - m[2]).abs()))
            .unwrap();
        assert!(wrap(t - m[2]).abs() < 1e-9, "θ {} against {t}", m[2]);
        let (_, x, y) = sauer_f(p, t);
        assert!(
            (x - m[0]).abs() < 1e-8 && (y - m[1]).abs() < 1e-8,
            "{m:?}: ({x}, {y})"
        );
    }
    let newton = multistart(&r, &q);
    assert_eq!(newton.len(), count, "{newton:?}");
    modes
}

/// Sauer's step 4: struts p1 = p2 = 5, p3 = 3, "find all four poses"; the book's orientations,
/// as printed to four decimals in public course material, θ = −0.7208, −0.3310, 1.1437, 2.1159.
/// Step 5: p2 = 7, "there are six poses". Checked three ways: rpr3's sextic route, the bisected
/// roots of Sauer's own f(θ), and the multi-start Newton.
#[test]
fn sauer_reality_check_four_and_six_poses() {
    let four = check_sauer([5.0, 5.0, 3.0], 4);
    let printed = [-0.7208, -0.3310, 1.1437, 2.1159];
    for (m, t) in four.iter().zip(printed) {
        assert!(
            (m[2] - t).abs() <= 5e-5,
            "θ = {} against the printed {t}",
            m[2]
        );
    }
    let six = check_sauer([5.0, 7.0, 3.0], 6);
    let r = sauer_design();
    let branches: Vec<f64> = six
        .iter()
        .map(|m| r.jacobian(m).unwrap().determinant())
        .collect();
    assert!(branches.iter().all(|d| d.abs() > 1e-6), "{branches:?}");
}
