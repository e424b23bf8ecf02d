//! The reference design's numbers from docs/model.md §1–§6, each checked against a value computed
//! here by an independent route (closed forms from docs/model.md, geometry recomputed from the
//! anchors, nalgebra's SVD and inverse), never against a number printed by the library.

use nalgebra::{Matrix3, Vector2, Vector3};
use rpr3_core::{
    LocusGrid, NewtonSettings, NullSpaceFacts, Pose, Robot, SingularityCurve, Vec2, Vec3,
    planar_mobility,
};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_3, FRAC_PI_6, PI, TAU};

mod common;
use common::wrap;

/// Base side `L` and platform side `l` of the reference design (docs/model.md §1).
const BIG_L: f64 = 100.0;
const SMALL_L: f64 = 10.0;

fn s3() -> f64 {
    3f64.sqrt()
}

/// docs/model.md §1's anchors, written out.
fn model_base() -> [Vec2; 3] {
    [
        Vector2::new(0.0, 0.0),
        Vector2::new(BIG_L, 0.0),
        Vector2::new(BIG_L / 2.0, BIG_L * s3() / 2.0),
    ]
}

fn model_platform() -> [Vec2; 3] {
    [
        Vector2::new(0.0, -SMALL_L / s3()),
        Vector2::new(SMALL_L / 2.0, SMALL_L / (2.0 * s3())),
        Vector2::new(-SMALL_L / 2.0, SMALL_L / (2.0 * s3())),
    ]
}

fn rot(phi: f64, p: &Vec2) -> Vec2 {
    let (s, c) = phi.sin_cos();
    Vector2::new(c * p.x - s * p.y, s * p.x + c * p.y)
}

/// Leg vectors `G_i` and arms `r_i` from docs/model.md §2, on the docs/model.md's anchors.
fn legs(x: &Pose) -> ([Vec2; 3], [Vec2; 3]) {
    let (b, p) = (model_base(), model_platform());
    let c = Vector2::new(x[0], x[1]);
    let r = [0, 1, 2].map(|i| rot(x[2], &p[i]));
    ([0, 1, 2].map(|i| c + r[i] - b[i]), r)
}

fn lengths(x: &Pose) -> Vec3 {
    let (g, _) = legs(x);
    Vector3::new(g[0].norm(), g[1].norm(), g[2].norm())
}

/// `J_A` of docs/model.md §2 (report eq. 2.1): row `i` = `[u_i, u_i · R'(φ)P_i]`.
fn jacobian(x: &Pose) -> Matrix3<f64> {
    let (g, r) = legs(x);
    let mut j = Matrix3::zeros();
    for i in 0..3 {
        let u = g[i] / g[i].norm();
        j[(i, 0)] = u.x;
        j[(i, 1)] = u.y;
        j[(i, 2)] = u.dot(&Vector2::new(-r[i].y, r[i].x));
    }
    j
}

fn home() -> Pose {
    Vector3::new(BIG_L / 2.0, BIG_L / (2.0 * s3()), 0.0)
}

/// The mirrored assembly mode of a similar design `P_i = s·R(β)·(B_i − c)` (derived here):
/// with `ψ = φ + β` and `M = s·R(ψ) − I` (a scaled rotation by `θ = arg(s·e^{iψ} − 1)`),
/// `q_i² = ‖p − c‖² + (1 + s² − 2s·cos ψ)‖d_i‖² + 2 (p − c)·M d_i`, `d_i = B_i − c`; the pose
/// `φ' = −2β − φ`, `p' = c + R(−2θ)(p − c)` has the same three lengths (`ψ → −ψ` turns `M`
/// into `Mᵀ`). For the reference design `s = l/L` and `β = π/3`, so `φ' = −2π/3 − φ`.
fn mirror(x: &Pose) -> Pose {
    let (s, beta) = (SMALL_L / BIG_L, FRAC_PI_3);
    let c = Vector2::new(BIG_L / 2.0, BIG_L / (2.0 * s3()));
    let psi = x[2] + beta;
    let theta = (s * psi.sin()).atan2(s * psi.cos() - 1.0);
    let p = c + rot(-2.0 * theta, &(Vector2::new(x[0], x[1]) - c));
    Vector3::new(p.x, p.y, wrap(-2.0 * beta - x[2]))
}

fn close(a: &Pose, b: &Pose, tol: f64) -> bool {
    (a[0] - b[0]).hypot(a[1] - b[1]) + wrap(a[2] - b[2]).abs() * SMALL_L <= tol
}

/// docs/model.md §5's closed form of the locus at orientation `phi`: the radicand and `y1 ≤ y2`.
fn model_locus_radicand(phi: f64, x: f64) -> f64 {
    let (bl, l) = (BIG_L, SMALL_L);
    3.0 * bl * bl + 12.0 * phi.sin() * l * s3() * bl + 36.0 * x * bl + 12.0 * l * l
        - 12.0 * phi.cos() * l * bl
        - 36.0 * x * x
}

fn model_locus(phi: f64, x: f64) -> Option<(f64, f64)> {
    let d = model_locus_radicand(phi, x);
    let y0 = BIG_L * s3() / 6.0;
    (d >= 0.0).then(|| (y0 - d.sqrt() / 6.0, y0 + d.sqrt() / 6.0))
}

// ---------------------------------------------------------------------------------------
// docs/model.md §1: design, home pose, mobility
// ---------------------------------------------------------------------------------------

#[test]
fn reference_design_is_the_model_design() {
    let r = Robot::reference();
    for i in 0..3 {
        assert!((r.base()[i] - model_base()[i]).norm() < 1e-12, "B{}", i + 1);
        assert!(
            (r.platform()[i] - model_platform()[i]).norm() < 1e-12,
            "P{}",
            i + 1
        );
    }
    // The platform frame's origin is the platform centroid.
    let p = model_platform();
    assert!(((p[0] + p[1] + p[2]) / 3.0).norm() < 1e-14);
    // Sides L and l.
    for (i, j) in [(0, 1), (1, 2), (2, 0)] {
        assert!(((model_base()[i] - model_base()[j]).norm() - BIG_L).abs() < 1e-12);
        assert!(((p[i] - p[j]).norm() - SMALL_L).abs() < 1e-12);
    }
    assert_eq!(r.length_scale(), BIG_L);
    // Strokes d2 … d1 + d2 = 30 … 90 (docs/model.md §7).
    for s in r.strokes() {
        assert_eq!((s.min, s.max), (30.0, 90.0));
    }
}

#[test]
fn home_pose_and_its_leg_lengths() {
    let r = Robot::reference();
    let h = r.home_pose();
    assert!((h - home()).norm() < 1e-12, "{h}");
    assert!((h[1] - 28.867_513_459_481_29).abs() < 1e-9);
    // At home V1 = (50, 50/√3 − 10/√3) = (50, 40/√3), so q1 = √(50² + (40/√3)²); by the
    // design's symmetry all three legs have that length.
    let expect = (50f64.powi(2) + (40.0 / s3()).powi(2)).sqrt();
    assert!((expect - 55.0757).abs() < 1e-4);
    let q = r.leg_lengths(&h);
    for i in 0..3 {
        assert!((q[i] - expect).abs() < 1e-12, "q{} = {}", i + 1, q[i]);
    }
    assert!((lengths(&h) - q).norm() < 1e-12);
    assert!(r.within_strokes(&q));
    // Leg angles at home: α1 = atan((40/√3)/50); legs 2 and 3 at +120° and −120° from it.
    let ik = r.inverse_kinematics(&h).unwrap();
    let a1 = (40.0 / s3() / 50.0).atan();
    assert!((ik.alpha[0] - a1).abs() < 1e-12);
    assert!(wrap(ik.alpha[1] - (a1 + 2.0 * FRAC_PI_3)).abs() < 1e-12);
    assert!(wrap(ik.alpha[2] - (a1 - 2.0 * FRAC_PI_3)).abs() < 1e-12);
    // The report's DH base angles (docs/model.md §2): θ1 = α1 + π/2, θ2 = α2 + π/2, θ3 = α3 + π/6.
    let th = rpr3_core::dh_base_angles(&ik.alpha);
    assert!(wrap(th[0] - (a1 + FRAC_PI_2)).abs() < 1e-12);
    assert!(wrap(th[1] - (a1 + 2.0 * FRAC_PI_3 + FRAC_PI_2)).abs() < 1e-12);
    assert!(wrap(th[2] - (a1 - 2.0 * FRAC_PI_3 + FRAC_PI_6)).abs() < 1e-12);
}

#[test]
fn grubler_mobility_is_three() {
    // 7 moving bodies (3 cylinders, 3 pistons, the platform), 3 prismatic + 6 revolute joints.
    let (bodies, prismatic, revolute) = (7, 3, 6);
    let m = 3 * bodies - 2 * (prismatic + revolute);
    assert_eq!(m, 3);
    assert_eq!(planar_mobility(7, 9, 0), m);
    assert_eq!(i64::from(Robot::reference().mobility()), m);
    // The same number from the velocity constraints: A (6×9) has rank 6 at regular poses,
    // so the mechanism's instantaneous mobility dim N(A) is 9 − 6 = 3.
    let r = Robot::reference();
    for x in [
        home(),
        Vector3::new(70.0, 40.0, -FRAC_PI_6),
        Vector3::new(41.0, 22.0, 0.8),
    ] {
        let a = r.constraint_matrix(&x).unwrap();
        let sv = a.svd(false, false).singular_values;
        let rank = sv.iter().filter(|&&s| s > 1e-10 * sv.max()).count();
        assert_eq!(9 - rank, m as usize, "{x}: singular values {sv}");
    }
}

// ---------------------------------------------------------------------------------------
// docs/model.md §2–§3 and §6, §8: inverse then direct kinematics on the test poses
// ---------------------------------------------------------------------------------------

/// The poses of docs/model.md §6 (CLIK tests) and §8 (control tests), sampled in time.
fn model_test_poses() -> Vec<(&'static str, f64, Pose)> {
    let x0 = home();
    let mut v = vec![(
        "CLIK/control test 1",
        0.0,
        Vector3::new(70.0, 40.0, -FRAC_PI_6),
    )];
    for k in 0..=96 {
        let t = 0.5 * k as f64;
        v.push((
            "CLIK test 2",
            t,
            x0 + Vector3::new(
                10.0 * t.sin(),
                10.0 * (1.0 - t.cos()),
                0.5 * (PI * t / 24.0).sin(),
            ),
        ));
        v.push((
            "CLIK test 3 at (x0, y0)",
            t,
            Vector3::new(x0[0], x0[1], -1.2 * (PI * t / 12.0).sin()),
        ));
    }
    for k in 0..=80 {
        let t = 0.25 * k as f64;
        let w = TAU * t / 10.0;
        v.push((
            "control test 2",
            t,
            x0 + Vector3::new(15.0 * w.sin(), 7.5 * (2.0 * w).sin(), 0.3 * w.sin()),
        ));
    }
    v
}

#[test]
fn model_test_poses_stay_inside_the_strokes() {
    // docs/model.md §7: every reference case of §6 and §8 but CLIK test 3 at (x0+20, y0+20) stays
    // inside 30 … 90.
    for (name, t, x) in model_test_poses() {
        let q = lengths(&x);
        assert!(
            q.iter().all(|&l| (30.0..=90.0).contains(&l)),
            "{name} at t = {t}: {q}"
        );
        assert!(Robot::reference().within_strokes(&q));
    }
    // The exception's reference pose x_d = (x0 + 20, y0 + 20, −1.2 sin(πt/12)) itself stays
    // inside too: leg 1 peaks at 88.71 (φ = 1.2), leg 3 bottoms at 36.93. (It is the CLIK
    // estimate travelling there from x0 through the singularity that need not.)
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for k in 0..=2400 {
        let t = 0.01 * k as f64;
        let x = home() + Vector3::new(20.0, 20.0, -1.2 * (PI * t / 12.0).sin());
        let q = lengths(&x);
        lo = lo.min(q.min());
        hi = hi.max(q.max());
    }
    assert!(
        (hi - 88.714).abs() < 1e-3 && (lo - 36.934).abs() < 1e-3,
        "{lo} … {hi}"
    );
}

#[test]
fn test_pose_1_numbers() {
    // (70, 40, −π/6): arms R(−π/6)P_i and leg vectors by hand.
    let r = Robot::reference();
    let x = Vector3::new(70.0, 40.0, -FRAC_PI_6);
    let (c, s) = ((-FRAC_PI_6).cos(), (-FRAC_PI_6).sin());
    let a = SMALL_L / s3();
    // P1 = (0, −a), a = l/√3, so R(φ)P1 = (a·sinφ, −a·cosφ).
    let v1 = Vector2::new(70.0 + s * a, 40.0 - c * a);
    let q1 = v1.norm();
    let q = r.leg_lengths(&x);
    assert!((q[0] - q1).abs() < 1e-12, "{} vs {q1}", q[0]);
    assert!((q - lengths(&x)).norm() < 1e-12);
    // J_A and its inverse (nalgebra) against the library's closed-chain Jacobian N_E.
    let j = jacobian(&x);
    assert!((r.jacobian(&x).unwrap() - j).norm() < 1e-13);
    let inv = j.try_inverse().unwrap();
    assert!((r.closed_chain_jacobian(&x).unwrap() - inv).norm() < 1e-10 * inv.norm());
}

#[test]
fn inverse_then_direct_from_home_on_the_test_poses() {
    let r = Robot::reference();
    let s = NewtonSettings::default();
    let det_home = jacobian(&home()).determinant();
    let mut mirrored = 0;
    for (name, t, x) in model_test_poses() {
        let q = lengths(&x);
        let d = wrap(x[2] + FRAC_PI_3).abs();
        if d < 0.05 {
            // On (or next to) the singular orientation φ = −π/3: not a direct-kinematics case.
            continue;
        }
        let sol = r
            .forward_kinematics(&q, &r.home_pose(), &s)
            .unwrap_or_else(|e| panic!("{name} at t = {t}: {e}"));
        assert!(
            (q - lengths(&sol.pose)).norm() <= 1e-12 * BIG_L,
            "{name} t = {t}"
        );
        let got = Vector3::new(sol.pose[0], sol.pose[1], wrap(sol.pose[2]));
        if x[2] > -FRAC_PI_3 {
            // Same side of the singular orientation as home: the pose itself.
            assert!(
                close(&got, &x, 1e-9 * BIG_L),
                "{name} t = {t}: {got} vs {x}"
            );
        } else {
            // Beyond φ = −π/3 Newton from home stays on home's side: it finds the mirrored
            // mode φ' = −2π/3 − φ, whose det J_A has home's sign.
            assert!(
                close(&got, &mirror(&x), 1e-9 * BIG_L),
                "{name} t = {t}: {got} vs {}",
                mirror(&x)
            );
            assert!(jacobian(&got).determinant() * det_home > 0.0);
            mirrored += 1;
        }
        // A warm start next to the pose recovers it whichever side it is on.
        let warm = r
            .forward_kinematics(&q, &(x + Vector3::new(1e-3, -1e-3, 1e-3)), &s)
            .unwrap();
        assert!(close(&warm.pose, &x, 1e-9 * BIG_L), "{name} t = {t}");
        assert!(warm.iterations <= 3, "{name} t = {t}: {}", warm.iterations);
    }
    // CLIK test 3 at (x0, y0) does reach beyond −π/3 (φ_d down to −1.2).
    assert!(mirrored > 0);
}

// ---------------------------------------------------------------------------------------
// docs/model.md §3: two mirrored assembly modes inside the strokes
// ---------------------------------------------------------------------------------------

#[test]
fn mirror_closed_form_has_the_same_leg_lengths() {
    // The independent derivation used below, checked on its own.
    for x in [
        home(),
        Vector3::new(58.0, 33.0, 0.35),
        Vector3::new(70.0, 40.0, -FRAC_PI_6),
    ] {
        let m = mirror(&x);
        assert!((lengths(&m) - lengths(&x)).norm() < 1e-11, "{x} → {m}");
        assert!(jacobian(&m).determinant() * jacobian(&x).determinant() < 0.0);
    }
    // At home the mirror is home's position turned to −2π/3.
    assert!(close(
        &mirror(&home()),
        &Vector3::new(home()[0], home()[1], -2.0 * FRAC_PI_3),
        1e-12
    ));
}

#[test]
fn exactly_two_mirrored_modes_over_a_grid_inside_the_strokes() {
    let r = Robot::reference();
    let mut checked = 0;
    // 24 orientations around the circle, and some just beside the singular ones, where the
    // two modes come together (the scan-only solver of commit 5747b26 missed them there).
    let mut phis: Vec<f64> = (0..24)
        .map(|m| -PI + TAU * (m as f64 + 0.5) / 24.0)
        .collect();
    for phi_s in [-FRAC_PI_3, 2.0 * FRAC_PI_3] {
        for d in [1e-3, 4e-3, 2e-2] {
            phis.extend([wrap(phi_s - d), wrap(phi_s + d)]);
        }
    }
    for i in 0..=12 {
        for k in 0..=12 {
            for &phi in &phis {
                let x = Vector3::new(20.0 + 5.0 * i as f64, 0.0 + 5.0 * k as f64, phi);
                let q = lengths(&x);
                if !q.iter().all(|&l| (30.0..=90.0).contains(&l)) {
                    continue;
                }
                let modes = r.assembly_modes(&q).unwrap();
                assert_eq!(modes.len(), 2, "{x}: {modes:?}");
                let (mine, other) = if close(&modes[0].pose, &x, 1e-8 * BIG_L) {
                    (&modes[0], &modes[1])
                } else {
                    (&modes[1], &modes[0])
                };
                assert!(
                    close(&mine.pose, &x, 1e-8 * BIG_L),
                    "{x} not among {modes:?}"
                );
                assert!(
                    close(&other.pose, &mirror(&x), 1e-8 * BIG_L),
                    "{x}: mirror {} vs mode {}",
                    mirror(&x),
                    other.pose
                );
                for md in &modes {
                    assert!((lengths(&md.pose) - q).norm() <= 1e-10 * BIG_L);
                }
                let (d0, d1) = (
                    jacobian(&mine.pose).determinant(),
                    jacobian(&other.pose).determinant(),
                );
                assert!(d0 * d1 < 0.0, "{x}: det J_A {d0} and {d1}");
                // The two lie on either side of φ = −π/3: φ + π/3 has opposite signs.
                assert!(wrap(mine.pose[2] + FRAC_PI_3) * wrap(other.pose[2] + FRAC_PI_3) < 0.0);
                checked += 1;
            }
        }
    }
    assert!(
        checked > 500,
        "only {checked} grid poses inside the strokes"
    );
}

// ---------------------------------------------------------------------------------------
// docs/model.md §5: singularities
// ---------------------------------------------------------------------------------------

#[test]
fn singular_orientations_everywhere() {
    let r = Robot::reference();
    for phi in [-FRAC_PI_3, 2.0 * FRAC_PI_3] {
        assert_eq!(
            r.singularity_curve(phi).unwrap(),
            SingularityCurve::Everywhere
        );
        for (x, y) in [(50.0, 28.87), (20.0, 10.0), (75.0, 60.0), (-30.0, 140.0)] {
            let p = Vector3::new(x, y, phi);
            // Platform and base homothetic: the three legs meet at the homothety centre.
            let d = jacobian(&p).determinant();
            assert!(d.abs() < 1e-12, "{p}: {d}");
            assert!(r.singularity_det(&p).unwrap().abs() < 1e-12);
        }
        // The numerical locus finder says so too, without listing points.
        let l = r
            .singularity_locus(phi, &LocusGrid::around(&r, 20))
            .unwrap();
        assert!(l.everywhere && l.points.is_empty());
    }
}

#[test]
fn model_locus_formula_against_singularity_curve() {
    let r = Robot::reference();
    for phi in [0.0, -FRAC_PI_6, 0.4, 1.3] {
        // Completing the square in docs/model.md §5's formula:
        // 36(y − L√3/6)² + 36(x − L/2)² = 12(L² + √3·l·L·sinφ + l² − l·L·cosφ),
        // a circle about the base centroid (L/2, L√3/6).
        let rho2 = (BIG_L * BIG_L + s3() * SMALL_L * BIG_L * phi.sin() + SMALL_L * SMALL_L
            - SMALL_L * BIG_L * phi.cos())
            / 3.0;
        let SingularityCurve::Circle {
            center,
            radius,
            conic,
        } = r.singularity_curve(phi).unwrap()
        else {
            panic!("φ = {phi}: not a circle");
        };
        assert!((center - Vector2::new(BIG_L / 2.0, BIG_L * s3() / 6.0)).norm() < 1e-9);
        assert!(
            (radius - rho2.sqrt()).abs() < 1e-9,
            "{radius} vs {}",
            rho2.sqrt()
        );
        let mut n = 0;
        for k in 0..=200 {
            let x = -20.0 + 140.0 * k as f64 / 200.0;
            let ys = conic.solve_y(x);
            match model_locus(phi, x) {
                Some((y1, y2)) => {
                    assert_eq!(ys.len(), 2, "φ = {phi}, x = {x}");
                    // Near the vertical tangents y is ill-conditioned in x: compare there
                    // with a tolerance that follows |dy/dx|.
                    let slope = 1.0 + BIG_L / model_locus_radicand(phi, x).sqrt().max(1e-3);
                    assert!(
                        (ys[0] - y1).abs() < 1e-9 * BIG_L * slope,
                        "{x}: {ys:?} vs {y1}"
                    );
                    assert!(
                        (ys[1] - y2).abs() < 1e-9 * BIG_L * slope,
                        "{x}: {ys:?} vs {y2}"
                    );
                    for y in [y1, y2] {
                        let p = Vector3::new(x, y, phi);
                        if lengths(&p).min() < 1.0 {
                            continue;
                        }
                        let d = jacobian(&p).determinant();
                        assert!(d.abs() < 1e-9 * slope, "det J_A = {d:e} at {p}");
                        let det = r.singularity_det(&p).unwrap();
                        assert!(det.abs() < 1e-9 * slope, "singularity_det = {det:e} at {p}");
                        n += 1;
                    }
                }
                None => assert!(ys.is_empty(), "φ = {phi}, x = {x}: {ys:?}"),
            }
        }
        assert!(n > 200);
    }
}

#[test]
fn model_locus_formula_against_the_grid_finder() {
    let r = Robot::reference();
    for phi in [0.0, -FRAC_PI_6] {
        let grid = LocusGrid {
            x: (-20.0, 120.0),
            y: (-40.0, 100.0),
            nx: 141,
            ny: 141,
        };
        let locus = r.singularity_locus(phi, &grid).unwrap();
        assert!(!locus.everywhere);
        // Every point found satisfies the docs/model.md's formula in implicit form,
        // 36(y − L√3/6)² = radicand(x).
        for p in &locus.points {
            let lhs = 36.0 * (p.y - BIG_L * s3() / 6.0).powi(2);
            let rhs = model_locus_radicand(phi, p.x);
            assert!(
                (lhs - rhs).abs() < 1e-9 * 36.0 * BIG_L * BIG_L,
                "{p}: {lhs} vs {rhs}"
            );
        }
        // And the formula's curve is covered: each of its points is within a grid cell of a
        // found point.
        let h = 140.0 / 140.0;
        for k in 0..=100 {
            let x = -5.0 + 110.0 * k as f64 / 100.0;
            let Some((y1, y2)) = model_locus(phi, x) else {
                continue;
            };
            for y in [y1, y2] {
                let q = Vector2::new(x, y);
                let near = locus
                    .points
                    .iter()
                    .map(|p| (p - q).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    near < 1.5 * h,
                    "φ = {phi}: ({x}, {y}) is {near} from the locus"
                );
            }
        }
        // A closed curve inside the grid: every point in exactly two segments.
        let mut deg = vec![0; locus.points.len()];
        for s in &locus.segments {
            deg[s[0]] += 1;
            deg[s[1]] += 1;
        }
        assert!(deg.iter().all(|&d| d == 2), "open locus at φ = {phi}");
    }
}

// ---------------------------------------------------------------------------------------
// docs/model.md §4: the loop-closure formalism
// ---------------------------------------------------------------------------------------

#[test]
fn null_space_facts_of_the_report() {
    let r = Robot::reference();
    let none = NullSpaceFacts {
        actuated: 0,
        passive: 0,
        platform: 0,
    };
    // Regular poses, and on the singular orientation (the facts are about the legs).
    for x in [
        home(),
        Vector3::new(70.0, 40.0, -FRAC_PI_6),
        Vector3::new(50.0, 30.0, -FRAC_PI_3),
        Vector3::new(35.0, 20.0, 2.0 * FRAC_PI_3),
    ] {
        assert_eq!(r.null_space_facts(&x).unwrap(), none, "{x}");
    }
    // Independent check at a regular pose: ranks of the blocks of A (nalgebra SVD).
    let x = Vector3::new(62.0, 31.0, 0.3);
    let a = r.constraint_matrix(&x).unwrap();
    for c0 in [0, 3, 6] {
        let block = a.fixed_view::<6, 3>(0, c0).into_owned();
        let sv = block.svd(false, false).singular_values;
        assert!(sv.min() > 1e-9 * sv.max(), "block {c0}: {sv}");
    }
    // N(H·J_nas) ≠ {0} iff some q_i = 0: put platform anchor i on base anchor i.
    let (b, p) = (model_base(), model_platform());
    for i in 0..3 {
        for phi in [0.0, 0.7, -2.0] {
            let c = b[i] - rot(phi, &p[i]);
            let x = Vector3::new(c.x, c.y, phi);
            assert!(lengths(&x)[i] < 1e-12);
            let f = r.null_space_facts(&x).unwrap();
            assert_eq!(
                f,
                NullSpaceFacts {
                    actuated: 0,
                    passive: 1,
                    platform: 0
                },
                "leg {i} at zero length, φ = {phi}"
            );
        }
    }
}

#[test]
fn closed_chain_jacobian_is_the_inverse_on_the_test_poses() {
    let r = Robot::reference();
    for (name, t, x) in model_test_poses() {
        let d = wrap(x[2] + FRAC_PI_3).abs();
        if d < 0.05 {
            continue;
        }
        let inv = jacobian(&x).try_inverse().unwrap();
        let ne = r.closed_chain_jacobian(&x).unwrap();
        assert!(
            (ne - inv).norm() < 1e-9 * inv.norm(),
            "{name} at t = {t}: ‖N_E − J_A⁻¹‖ = {:e}",
            (ne - inv).norm()
        );
    }
}
