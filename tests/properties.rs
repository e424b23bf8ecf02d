//! Property tests over random poses of random valid 3-RPR geometries (not only the
//! reference design).
//!
//! Every property checks the library against an independent route: finite differences,
//! an algebraic identity, the geometry recomputed here from the anchors, or an independent
//! multi-start Newton written in this file.
//!
//! Case counts are kept small so that the whole file runs in a few seconds in debug mode;
//! set `PROPTEST_CASES=n` to run every property `n` times instead (e.g. in release mode:
//! `PROPTEST_CASES=5000 cargo test --release -p rpr3-core --test properties`).

use nalgebra::{Matrix3, Vector2, Vector3};
use proptest::prelude::*;
use proptest::test_runner::Config as ProptestConfig;
use rpr3_core::{
    Conic, LocusGrid, NewtonSettings, Pose, Robot, RobotDescription, SingularityCurve, Vec2, Vec3,
    singular_values3,
};
use std::f64::consts::{FRAC_PI_3, PI, TAU};

mod common;
use common::{pose_distance, wrap};

// ---------------------------------------------------------------------------------------
// Configuration
// ---------------------------------------------------------------------------------------

/// `n` cases, unless `PROPTEST_CASES` asks for another count.
fn cases(n: u32) -> ProptestConfig {
    let n = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(n);
    ProptestConfig {
        cases: n,
        max_global_rejects: 100 * n.max(100),
        // The tests live outside the crate directory, where proptest's file persistence
        // cannot find a source root; past failures are kept as explicit regression tests.
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

// ---------------------------------------------------------------------------------------
// Independent geometry (recomputed from the anchors, not through the library)
// ---------------------------------------------------------------------------------------

fn rot(phi: f64, p: &Vec2) -> Vec2 {
    let (s, c) = phi.sin_cos();
    Vector2::new(c * p.x - s * p.y, s * p.x + c * p.y)
}

/// Leg vectors `G_i = p + R(φ)P_i − B_i` and arms `r_i = R(φ)P_i`.
fn legs(robot: &Robot, x: &Pose) -> ([Vec2; 3], [Vec2; 3]) {
    let p = Vector2::new(x[0], x[1]);
    let mut g = [Vec2::zeros(); 3];
    let mut r = [Vec2::zeros(); 3];
    for i in 0..3 {
        r[i] = rot(x[2], &robot.platform()[i]);
        g[i] = p + r[i] - robot.base()[i];
    }
    (g, r)
}

fn my_lengths(robot: &Robot, x: &Pose) -> Vec3 {
    let (g, _) = legs(robot, x);
    Vector3::new(g[0].norm(), g[1].norm(), g[2].norm())
}

/// `J_A` from its definition: row `i` = `[u_i, u_i · (R'(φ)P_i)]`.
fn my_jacobian(robot: &Robot, x: &Pose) -> Matrix3<f64> {
    let (g, r) = legs(robot, x);
    let mut j = Matrix3::zeros();
    for i in 0..3 {
        let u = g[i] / g[i].norm();
        let dr = Vector2::new(-r[i].y, r[i].x);
        j[(i, 0)] = u.x;
        j[(i, 1)] = u.y;
        j[(i, 2)] = u.dot(&dr);
    }
    j
}

/// Singular values of `m` by nalgebra's SVD, descending.
fn svd_singular_values(m: &Matrix3<f64>) -> Vec3 {
    let mut sv: Vec<f64> = m
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    sv.sort_by(|a, b| b.total_cmp(a));
    Vector3::new(sv[0], sv[1], sv[2])
}

/// Singular values of `J_A·diag(1, 1, 1/ℓ)` by nalgebra's SVD, descending.
fn unitless_singular_values(robot: &Robot, j: &Matrix3<f64>) -> Vec3 {
    let mut jj = *j;
    for i in 0..3 {
        jj[(i, 2)] /= robot.platform_radius();
    }
    svd_singular_values(&jj)
}

fn centroid(p: &[Vec2; 3]) -> Vec2 {
    (p[0] + p[1] + p[2]) / 3.0
}

fn area(p: &[Vec2; 3]) -> f64 {
    let (a, b) = (p[1] - p[0], p[2] - p[0]);
    0.5 * (a.x * b.y - a.y * b.x).abs()
}

fn diameter(p: &[Vec2; 3]) -> f64 {
    let mut d: f64 = 0.0;
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        d = d.max((p[i] - p[j]).norm());
    }
    d
}

/// Whether a triangle is far from degenerate: its area is at least 10 % of an equilateral
/// triangle's of the same diameter (`√3/4·d²`).
fn well_shaped(p: &[Vec2; 3]) -> bool {
    area(p) >= 0.1 * 3f64.sqrt() / 4.0 * diameter(p).powi(2)
}

fn robot_from(base: [Vec2; 3], platform: [Vec2; 3]) -> Robot {
    Robot::new(RobotDescription {
        base,
        platform,
        ..RobotDescription::reference()
    })
    .expect("a well-shaped design is valid")
}

// ---------------------------------------------------------------------------------------
// Strategies
// ---------------------------------------------------------------------------------------

/// Three points around `center`, at angles `a0 + s·(2πk/3 + jitter_k)` (s = ±1, so both
/// orientations of the triangle occur) and radii in `[r_lo, r_hi]`.
fn triangle(r_lo: f64, r_hi: f64) -> impl Strategy<Value = [Vec2; 3]> {
    (
        -PI..PI,
        prop::array::uniform3(-0.6f64..0.6),
        prop::array::uniform3(r_lo..r_hi),
        any::<bool>(),
    )
        .prop_map(|(a0, jit, rad, flip)| {
            let s = if flip { -1.0 } else { 1.0 };
            let mut p = [Vec2::zeros(); 3];
            for k in 0..3 {
                let a = a0 + s * (TAU * k as f64 / 3.0 + jit[k]);
                p[k] = rad[k] * Vector2::new(a.cos(), a.sin());
            }
            p
        })
}

/// A random general design: base triangle of circumradius 35…70 placed anywhere in a
/// 100-box, platform triangle of radius 3…25 with its frame origin off the centroid.
fn general_design() -> impl Strategy<Value = Robot> {
    (
        triangle(35.0, 70.0),
        (-50.0f64..50.0, -50.0f64..50.0),
        triangle(3.0, 25.0),
        (-0.3f64..0.3, -0.3f64..0.3),
    )
        .prop_filter_map("degenerate triangle", |(b, (ox, oy), p, (px, py))| {
            if !(well_shaped(&b) && well_shaped(&p)) {
                return None;
            }
            let o = Vector2::new(ox, oy);
            let rp = diameter(&p);
            let po = Vector2::new(px * rp, py * rp);
            Some(robot_from(
                [b[0] + o, b[1] + o, b[2] + o],
                [p[0] + po, p[1] + po, p[2] + po],
            ))
        })
}

/// A random design with a platform similar to the base (same orientation, leg `i` joining
/// corresponding vertices): `P_i = s·R(β)·(B_i − centroid(B))`. Returns `(robot, β)`.
fn similar_design() -> impl Strategy<Value = (Robot, f64)> {
    (
        triangle(35.0, 70.0),
        (-50.0f64..50.0, -50.0f64..50.0),
        0.04f64..0.6,
        -PI..PI,
    )
        .prop_filter_map("degenerate triangle", |(b, (ox, oy), s, beta)| {
            if !well_shaped(&b) {
                return None;
            }
            let o = Vector2::new(ox, oy);
            let base = [b[0] + o, b[1] + o, b[2] + o];
            let c = centroid(&base);
            let platform = [0, 1, 2].map(|i| s * rot(beta, &(base[i] - c)));
            Some((robot_from(base, platform), beta))
        })
}

/// Any of: the reference design, a similar design, a general design.
fn any_design() -> impl Strategy<Value = Robot> {
    prop_oneof![
        1 => Just(Robot::reference()),
        1 => similar_design().prop_map(|(r, _)| r),
        3 => general_design(),
    ]
}

/// A random pose for `robot`: the platform origin within 60 % of the base's size of the
/// base centroid, any orientation.
fn pose_in(robot: &Robot, u: (f64, f64, f64)) -> Pose {
    let c = centroid(robot.base());
    let reach = 0.6 * diameter(robot.base()) / 3f64.sqrt();
    let (rho, ang, phi) = (reach * u.0.sqrt(), u.1, u.2);
    Vector3::new(c.x + rho * ang.cos(), c.y + rho * ang.sin(), phi)
}

fn unit_pose() -> impl Strategy<Value = (f64, f64, f64)> {
    (0.0f64..1.0, -PI..PI, -PI..PI)
}

/// A design and a pose whose legs are all at least 5 % of `L` long.
fn design_and_pose() -> impl Strategy<Value = (Robot, Pose)> {
    (any_design(), unit_pose()).prop_filter_map("short leg", |(r, u)| {
        let x = pose_in(&r, u);
        (my_lengths(&r, &x).min() >= 0.05 * r.length_scale()).then_some((r, x))
    })
}

/// As [`design_and_pose`], and `J_A` well-conditioned (inverse condition number ≥ `c`).
fn regular_design_and_pose(c: f64) -> impl Strategy<Value = (Robot, Pose)> {
    design_and_pose().prop_filter("near-singular pose", move |(r, x)| {
        r.conditioning(x).unwrap() >= c
    })
}

fn velocity() -> impl Strategy<Value = Vec3> {
    (-10.0f64..10.0, -10.0f64..10.0, -1.0f64..1.0).prop_map(|(a, b, c)| Vector3::new(a, b, c))
}

// ---------------------------------------------------------------------------------------
// An independent direct kinematics: damped Newton on the geometry of this file
// ---------------------------------------------------------------------------------------

/// Damped Newton on `q − f(x) = 0` in plain `f64` arithmetic (fast in debug builds too):
/// `J_A` from its definition, Cramer's rule, step halving while the residual does not drop.
/// `None` unless it meets `‖q − f(x)‖ ≤ 1e-12·L`.
fn my_newton(robot: &Robot, q: &Vec3, start: &Pose) -> Option<Pose> {
    let b: [[f64; 2]; 3] = robot.base().map(|v| [v.x, v.y]);
    let p: [[f64; 2]; 3] = robot.platform().map(|v| [v.x, v.y]);
    let q = [q[0], q[1], q[2]];
    // Residual vector, its norm and J_A at x.
    let eval = |x: &[f64; 3], jac: bool| {
        let (s, c) = x[2].sin_cos();
        let mut r = [0.0; 3];
        let mut j = [[0.0; 3]; 3];
        for i in 0..3 {
            let (ax, ay) = (c * p[i][0] - s * p[i][1], s * p[i][0] + c * p[i][1]);
            let (gx, gy) = (x[0] + ax - b[i][0], x[1] + ay - b[i][1]);
            let n = gx.hypot(gy);
            r[i] = q[i] - n;
            if jac {
                j[i] = [gx / n, gy / n, (-ay * gx + ax * gy) / n];
            }
        }
        let res = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
        (r, res, j)
    };
    let det3 = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let tol = 1e-12 * robot.length_scale();
    let mut x = [start[0], start[1], start[2]];
    let (mut r, mut res, mut j) = eval(&x, true);
    for _ in 0..60 {
        if res <= tol {
            return Some(Vector3::new(x[0], x[1], x[2]));
        }
        let d = det3(&j);
        if d == 0.0 || !d.is_finite() {
            return None;
        }
        let mut dx = [0.0; 3];
        for k in 0..3 {
            let mut m = j;
            for i in 0..3 {
                m[i][k] = r[i];
            }
            dx[k] = det3(&m) / d;
        }
        let mut step = 1.0;
        loop {
            let xn = [
                x[0] + step * dx[0],
                x[1] + step * dx[1],
                x[2] + step * dx[2],
            ];
            let (_, rn, _) = eval(&xn, false);
            if rn < res || step < 1e-8 {
                if !rn.is_finite() || rn >= res {
                    return None; // stagnation: no descent along the Newton direction
                }
                x = xn;
                (r, res, j) = eval(&x, true);
                break;
            }
            step *= 0.5;
        }
    }
    (res <= tol).then(|| Vector3::new(x[0], x[1], x[2]))
}

/// The conic of a [`SingularityCurve`], if it has one.
fn conic_of(c: &SingularityCurve) -> Option<Conic> {
    match c {
        SingularityCurve::Everywhere => None,
        SingularityCurve::Circle { conic, .. } => Some(*conic),
        SingularityCurve::Conic(conic) | SingularityCurve::Empty(conic) => Some(*conic),
    }
}

/// Hadamard ratio of `J_A·diag(1,1,1/ℓ)` computed here (0 singular, 1 orthogonal rows).
fn my_measure(robot: &Robot, j: &Matrix3<f64>) -> f64 {
    let mut jj = *j;
    for i in 0..3 {
        jj[(i, 2)] /= robot.platform_radius();
    }
    let rows: f64 = (0..3).map(|i| jj.row(i).norm()).product();
    jj.determinant().abs() / rows
}

// ---------------------------------------------------------------------------------------
// Properties
// ---------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(cases(96))]

    /// `leg_lengths` is the geometry: `‖p + R(φ)P_i − B_i‖`, and `inverse_kinematics` agrees
    /// with it (lengths, directions, absolute angles, platform angles `γ = α − φ`).
    #[test]
    fn inverse_kinematics_is_the_geometry((r, x) in design_and_pose()) {
        let q = r.leg_lengths(&x);
        let mine = my_lengths(&r, &x);
        prop_assert!((q - mine).norm() <= 1e-13 * r.length_scale(), "{q} vs {mine}");
        let ik = r.inverse_kinematics(&x).unwrap();
        prop_assert_eq!(ik.lengths, q);
        let (g, _) = legs(&r, &x);
        for (i, gi) in g.iter().enumerate() {
            prop_assert!((ik.directions[i] - gi / gi.norm()).norm() < 1e-14);
            prop_assert!((ik.alpha[i] - gi.y.atan2(gi.x)).abs() < 1e-14);
            prop_assert!(wrap(ik.gamma[i] - (ik.alpha[i] - x[2])).abs() < 1e-13);
            prop_assert!(ik.gamma[i] > -PI - 1e-15 && ik.gamma[i] <= PI + 1e-15);
        }
    }

    /// Direct ∘ inverse: Newton from a trajectory warm start (~1e-3 away) and from a
    /// perturbed start (~1 % of L, 0.02 rad away) recovers the pose to 1e-9·L, with the
    /// residual it reports ≤ tolerance·L and equal to the true residual.
    #[test]
    fn direct_inverts_inverse(
        (r, x) in regular_design_and_pose(0.1),
        warm in prop::array::uniform3(-1e-3f64..1e-3),
        far in prop::array::uniform3(-1.0f64..1.0),
    ) {
        let settings = NewtonSettings::default();
        let big_l = r.length_scale();
        let q = r.leg_lengths(&x);
        let starts = [
            x + Vector3::new(warm[0], warm[1], warm[2]),
            x + Vector3::new(0.01 * big_l * far[0], 0.01 * big_l * far[1], 0.02 * far[2]),
        ];
        for (k, start) in starts.iter().enumerate() {
            let sol = r.forward_kinematics(&q, start, &settings)
                .map_err(|e| TestCaseError::fail(format!("start {k} {start}: {e}")))?;
            prop_assert!(sol.residual <= settings.tolerance * big_l);
            let true_res = (q - my_lengths(&r, &sol.pose)).norm();
            prop_assert!(true_res <= settings.tolerance * big_l, "true residual {true_res:e}");
            prop_assert!((true_res - sol.residual).abs() <= 1e-14 * big_l);
            let err = (sol.pose[0] - x[0]).hypot(sol.pose[1] - x[1])
                + (sol.pose[2] - x[2]).abs() * r.platform_radius();
            prop_assert!(err <= 1e-9 * big_l, "start {k}: error {err:e} at {}", sol.pose);
            if k == 0 {
                prop_assert!(sol.iterations <= 4, "warm start took {} iterations", sol.iterations);
            }
        }
        // Started on the solution, it takes no step.
        let exact = r.forward_kinematics(&q, &x, &settings).unwrap();
        prop_assert!(exact.iterations <= 1);
    }

    /// `J_A` against central finite differences of `leg_lengths`, and against the definition.
    #[test]
    fn jacobian_matches_finite_differences((r, x) in design_and_pose()) {
        let j = r.jacobian(&x).unwrap();
        prop_assert!((j - my_jacobian(&r, &x)).norm() < 1e-13 * (1.0 + j.norm()));
        let (q, j2) = r.lengths_and_jacobian(&x).unwrap();
        prop_assert_eq!(j2, j);
        prop_assert_eq!(q, r.leg_lengths(&x));
        let steps = [1e-5 * r.length_scale(), 1e-5 * r.length_scale(), 1e-5];
        let scale = [1.0, 1.0, r.platform().iter().map(|p| p.norm()).fold(0.0, f64::max)];
        for k in 0..3 {
            let mut e = Vector3::zeros();
            e[k] = steps[k];
            let fd = (r.leg_lengths(&(x + e)) - r.leg_lengths(&(x - e))) / (2.0 * steps[k]);
            let err = (fd - j.column(k)).norm();
            prop_assert!(err <= 1e-7 * scale[k], "column {k}: {err:e}\n{j}\nfd {fd}");
        }
    }

    /// `J̇_A(x, ẋ)` against central differences of `J_A` along the velocity, and
    /// `q̈ = J_A ẍ + J̇_A ẋ` along a straight-line, constant-speed motion (ẍ = 0).
    #[test]
    fn jacobian_derivative_matches_finite_differences(
        (r, x) in design_and_pose(),
        v in velocity(),
    ) {
        let jd = r.jacobian_derivative(&x, &v).unwrap();
        let h = 1e-6;
        let fd = (r.jacobian(&(x + h * v)).unwrap() - r.jacobian(&(x - h * v)).unwrap()) / (2.0 * h);
        let scale = 1.0 + fd.norm();
        prop_assert!((jd - fd).norm() <= 1e-6 * scale, "J̇ {jd}\nfd {fd}");
        // Second difference of q along the line: q̈ = J̇_A ẋ.
        let h = 1e-4;
        let qdd = (r.leg_lengths(&(x + h * v)) - 2.0 * r.leg_lengths(&x)
            + r.leg_lengths(&(x - h * v))) / (h * h);
        let scale = 1.0 + (jd * v).norm();
        prop_assert!((jd * v - qdd).norm() <= 1e-4 * scale, "{} vs {qdd}", jd * v);
        // Leg rates are J_A ẋ (first difference of q).
        let qd = (r.leg_lengths(&(x + h * v)) - r.leg_lengths(&(x - h * v))) / (2.0 * h);
        let lr = r.leg_rates(&x, &v).unwrap();
        prop_assert!((lr - qd).norm() <= 1e-6 * (1.0 + lr.norm()));
    }

    /// The closed-chain Jacobian of the loop-closure formalism inverts `J_A`: `N_E·J_A = I`
    /// (to round-off times the condition number), and `[I; N_nas; N_E]` spans `N(A)`.
    #[test]
    fn null_space_basis_inverts_j_a((r, x) in regular_design_and_pose(1e-3)) {
        let j = r.jacobian(&x).unwrap();
        let sv = j.svd(false, false).singular_values;
        let kappa = sv.max() / sv.min();
        let ne = r.closed_chain_jacobian(&x).unwrap();
        let err = (ne * j - Matrix3::identity()).norm();
        prop_assert!(err <= 1e-13 * kappa.max(1.0) * 10.0, "‖N_E J_A − I‖ = {err:e}, κ = {kappa:e}");
        prop_assert!((j * ne - Matrix3::identity()).norm() <= 1e-12 * kappa.max(1.0));

        let nb = r.null_space_basis(&x).unwrap();
        let a = r.constraint_matrix(&x).unwrap();
        let an = a * nb.basis;
        prop_assert!(an.norm() <= 1e-13 * a.norm() * nb.basis.norm(), "‖A·N‖ = {:e}", an.norm());
        // The first block is the identity, the others are the named blocks.
        prop_assert_eq!(nb.basis.fixed_view::<3, 3>(0, 0).into_owned(), Matrix3::identity());
        prop_assert_eq!(nb.basis.fixed_view::<3, 3>(3, 0).into_owned(), nb.passive);
        prop_assert_eq!(nb.basis.fixed_view::<3, 3>(6, 0).into_owned(), nb.platform);
        // A has full row rank 6 at a regular pose, so N(A) is 3-dimensional (the mobility).
        let sa = a.svd(false, false).singular_values;
        prop_assert!(sa.min() > 1e-9 * sa.max(), "rank(A) < 6: {sa}");
    }

    /// Passive-joint rates against finite differences of the inverse kinematics' angles
    /// (`α̇` at the base, `γ̇ = α̇ − φ̇` at the platform), and `θ̇ = N_nas·J_A·ẋ`.
    #[test]
    fn passive_rates_match_finite_differences(
        (r, x) in regular_design_and_pose(1e-3),
        v in velocity(),
    ) {
        let pr = r.passive_rates(&x, &v).unwrap();
        let h = 1e-6;
        let ip = r.inverse_kinematics(&(x + h * v)).unwrap();
        let im = r.inverse_kinematics(&(x - h * v)).unwrap();
        for i in 0..3 {
            let da = wrap(ip.alpha[i] - im.alpha[i]) / (2.0 * h);
            let dg = wrap(ip.gamma[i] - im.gamma[i]) / (2.0 * h);
            let s = 1.0 + da.abs();
            prop_assert!((pr.base[i] - da).abs() <= 1e-6 * s, "α̇{i}: {} vs {da}", pr.base[i]);
            prop_assert!((pr.platform[i] - dg).abs() <= 1e-6 * s, "γ̇{i}: {} vs {dg}", pr.platform[i]);
        }
        let nb = r.null_space_basis(&x).unwrap();
        let via = nb.passive * r.jacobian(&x).unwrap() * v;
        prop_assert!((via - pr.base).norm() <= 1e-9 * (1.0 + pr.base.norm()), "{via} vs {}", pr.base);
    }

    /// For a general geometry the constant-orientation conic is `det(J_A)·q1·q2·q3` exactly
    /// (both are the same quadratic in (x, y)): its value at random points, its sign and its
    /// zeros.
    #[test]
    fn conic_is_det_times_lengths(
        r in any_design(),
        phi in -PI..PI,
        pts in prop::collection::vec((0.0f64..1.0, -PI..PI), 8),
    ) {
        let curve = r.singularity_curve(phi).unwrap();
        let Some(conic) = conic_of(&curve) else {
            // Only at a singular orientation: then det J_A vanishes everywhere.
            let x = pose_in(&r, (0.3, 0.7, phi));
            prop_assert!(my_measure(&r, &my_jacobian(&r, &x)) < 1e-9);
            return Ok(());
        };
        for &(a, b) in &pts {
            let x = pose_in(&r, (a, b, phi));
            let (g, arms) = legs(&r, &x);
            let q: f64 = g.iter().map(|v| v.norm()).product();
            prop_assume!(g.iter().all(|v| v.norm() > 1e-3 * r.length_scale()));
            let det = my_jacobian(&r, &x).determinant();
            let value = conic.eval(&Vector2::new(x[0], x[1]));
            // Round-off scale of det M = Π‖(G_i, r_i × G_i)‖ over the conic's sample points
            // (up to ~3 L from the anchors).
            let big_l = r.length_scale();
            let scale: f64 = (0..3)
                .map(|i| (g[i].norm() + 3.0 * big_l) * (1.0 + arms[i].norm()))
                .product();
            prop_assert!((value - det * q).abs() <= 1e-12 * scale,
                "F = {value:e}, det·q1q2q3 = {:e}, scale {scale:e}", det * q);
        }
        // Zeros: points on the conic (solve_y) are singular poses.
        let c = centroid(r.base());
        for dx in [-0.4, -0.2, 0.0, 0.15, 0.35] {
            let xx = c.x + dx * r.length_scale();
            for y in conic.solve_y(xx) {
                let x = Vector3::new(xx, y, phi);
                let (g, _) = legs(&r, &x);
                if g.iter().any(|v| v.norm() < 1e-2 * r.length_scale()) {
                    continue;
                }
                let m = my_measure(&r, &my_jacobian(&r, &x));
                prop_assert!(m < 1e-8, "measure {m:e} at {x} on the conic");
            }
        }
    }

    /// The numerical locus finder's points are singular poses for any geometry.
    #[test]
    fn grid_locus_points_are_singular(r in any_design(), phi in -PI..PI) {
        let grid = LocusGrid::around(&r, 40);
        let locus = r.singularity_locus(phi, &grid).unwrap();
        if locus.everywhere {
            prop_assert!(matches!(r.singularity_curve(phi).unwrap(), SingularityCurve::Everywhere));
            return Ok(());
        }
        for p in &locus.points {
            let x = Vector3::new(p.x, p.y, phi);
            let (g, _) = legs(&r, &x);
            if g.iter().any(|v| v.norm() < 1e-2 * r.length_scale()) {
                continue;
            }
            let m = my_measure(&r, &my_jacobian(&r, &x));
            prop_assert!(m < 1e-8, "measure {m:e} at {x}");
        }
        for s in &locus.segments {
            prop_assert!(s[0] < locus.points.len() && s[1] < locus.points.len() && s[0] != s[1]);
        }
    }

    /// Similar base and platform: at any orientation but the two singular ones the locus is
    /// a circle on which `det J_A` vanishes; at the two singular orientations (`φ = −β` and
    /// `π − β`: platform homothetic to the base) `det J_A ≡ 0`.
    #[test]
    fn similar_designs_have_circular_loci(
        (r, beta) in similar_design(),
        phi in -PI..PI,
        ts in prop::collection::vec(-PI..PI, 6),
        pts in prop::collection::vec((0.0f64..1.0, -PI..PI), 4),
    ) {
        prop_assume!(wrap(phi + beta).abs() > 0.05 && (PI - wrap(phi + beta).abs()) > 0.05);
        check_circle(&r, phi, &ts)?;
        for phi_s in [-beta, PI - beta] {
            prop_assert_eq!(r.singularity_curve(phi_s).unwrap(), SingularityCurve::Everywhere);
            for &(a, b) in &pts {
                let x = pose_in(&r, (a, b, phi_s));
                if my_lengths(&r, &x).min() < 1e-2 * r.length_scale() {
                    continue;
                }
                let m = my_measure(&r, &my_jacobian(&r, &x));
                prop_assert!(m < 1e-12, "measure {m:e} at {x}");
            }
        }
    }

    /// The reference design: a circle at random φ, `det J_A = 0` at `φ = −π/3` and `2π/3`
    /// for any (x, y).
    #[test]
    fn reference_singularities(
        phi in -PI..PI,
        ts in prop::collection::vec(-PI..PI, 6),
        pts in prop::collection::vec((-20.0f64..120.0, -20.0f64..110.0), 6),
    ) {
        let r = Robot::reference();
        let d = wrap(phi + FRAC_PI_3).abs();
        prop_assume!(d > 0.05 && PI - d > 0.05);
        check_circle(&r, phi, &ts)?;
        for phi_s in [-FRAC_PI_3, 2.0 * FRAC_PI_3] {
            prop_assert_eq!(r.singularity_curve(phi_s).unwrap(), SingularityCurve::Everywhere);
            for &(px, py) in &pts {
                let x = Vector3::new(px, py, phi_s);
                if my_lengths(&r, &x).min() < 1.0 {
                    continue;
                }
                let j = my_jacobian(&r, &x);
                prop_assert!(my_measure(&r, &j) < 1e-13, "measure {:e} at {x}", my_measure(&r, &j));
                prop_assert!(r.singularity_det(&x).unwrap().abs() < 1e-12);
                prop_assert!(r.conditioning(&x).unwrap() < 1e-7);
            }
        }
    }

}

proptest! {
    #![proptest_config(cases(48))]

    /// Newton never returns garbage: from any start, for leg lengths that may or may not be
    /// reachable, it returns a pose that realises them (residual recomputed here) or one of
    /// the numerical failures, never a bad-argument error.
    #[test]
    fn direct_kinematics_fails_cleanly(
        r in any_design(),
        u in unit_pose(),
        start in unit_pose(),
        scale in prop::array::uniform3(0.5f64..1.5),
        reachable in any::<bool>(),
    ) {
        let x = pose_in(&r, u);
        let mut q = r.leg_lengths(&x);
        if !reachable {
            for i in 0..3 {
                q[i] *= scale[i];
            }
        }
        let guess = pose_in(&r, start);
        match r.forward_kinematics(&q, &guess, &NewtonSettings::default()) {
            Ok(sol) => {
                let res = (q - my_lengths(&r, &sol.pose)).norm();
                prop_assert!(res <= 1e-12 * r.length_scale(), "residual {res:e}");
                prop_assert!(sol.residual <= 1e-12 * r.length_scale());
            }
            Err(e) => {
                use rpr3_core::KinematicsError as E;
                prop_assert!(
                    matches!(e, E::Singular { .. } | E::NotConverged { .. } | E::NoSolution { .. }),
                    "{e:?}"
                );
            }
        }
    }

    /// Similar base and platform (`P_i = s·R(β)(B_i − c)`): the mirrored pose derived here,
    /// `φ' = −2β − φ`, `p' = c + R(−2θ)(p − c)` with `θ = arg(s·e^{i(φ+β)} − 1)`, realises the
    /// same leg lengths with the opposite sign of `det J_A`; there are at most 4 assembly
    /// modes (multi-start Newton and `assembly_modes` agree), and `assembly_modes` finds the
    /// mirrored one.
    #[test]
    fn similar_designs_mirrored_modes((r, beta) in similar_design(), u in unit_pose()) {
        let x = pose_in(&r, u);
        prop_assume!(my_lengths(&r, &x).min() >= 0.05 * r.length_scale());
        prop_assume!(r.conditioning(&x).unwrap() >= 1e-3);
        let c = centroid(r.base());
        let s = r.platform()[0].norm() / (r.base()[0] - c).norm();
        let psi = x[2] + beta;
        let theta = (s * psi.sin()).atan2(s * psi.cos() - 1.0);
        let pm = c + rot(-2.0 * theta, &(Vector2::new(x[0], x[1]) - c));
        let xm = Vector3::new(pm.x, pm.y, wrap(-2.0 * beta - x[2]));
        let q = my_lengths(&r, &x);
        prop_assert!((my_lengths(&r, &xm) - q).norm() <= 1e-11 * r.length_scale());
        let (d, dm) = (my_jacobian(&r, &x).determinant(), my_jacobian(&r, &xm).determinant());
        prop_assert!(d * dm < 0.0, "det J_A {d:e} at {x}, {dm:e} at the mirror {xm}");
        let report = compare_with_multistart(&r, &x, Solver::Default)?.expect("assembly_modes always answers");
        prop_assert!(report.missing_resolvable.is_empty(), "{}", report.describe(&r));
        prop_assert!(report.newton.len() <= 4 && report.modes.len() <= 4, "{}", report.describe(&r));
        let mirrored_found = report.modes.iter().any(|m| pose_distance(&r, m, &xm) < 1e-8 * r.length_scale());
        prop_assert!(mirrored_found, "mirror {xm} not found\n{}", report.describe(&r));
    }

    /// `assembly_modes` against a dense multi-start Newton (400 starts over x, y, φ, written
    /// in this file) plus the pose that generated `q`: every returned mode realises `q`
    /// (residual ≤ 1e-10·L, recomputed here), modes are distinct, sorted, at most 6; every
    /// regular Newton solution the core's scan can resolve (its cut-leg angle more than two
    /// scan steps from every other solution's) is among the modes, the generating pose
    /// included. (The scan alone missed close pairs; `assembly_modes` now takes the
    /// polynomial route first, checked by `assembly_modes_every_mode_strict`.)
    #[test]
    fn assembly_modes_match_multistart_newton((r, x) in regular_design_and_pose(1e-3)) {
        let report = compare_with_multistart(&r, &x, Solver::Default)?.expect("assembly_modes always answers");
        prop_assert!(report.missing_resolvable.is_empty(), "{}", report.describe(&r));
    }

    /// The same, for the reference design with every leg inside its stroke and `φ` at least
    /// 0.005 rad from the singular orientations (where the two modes merge): every mode is
    /// found, and there are exactly 2 (docs/model.md §3).
    #[test]
    fn reference_modes_match_multistart_newton(u in unit_pose()) {
        let r = Robot::reference();
        let x = pose_in(&r, u);
        let d = wrap(x[2] + FRAC_PI_3).abs();
        prop_assume!(d > 0.005 && PI - d > 0.005);
        prop_assume!(r.within_strokes(&my_lengths(&r, &x)));
        let report = compare_with_multistart(&r, &x, Solver::Default)?.expect("assembly_modes always answers");
        prop_assert!(report.missing_all().is_empty(), "{}", report.describe(&r));
        prop_assert_eq!(report.modes.len(), 2, "{}", report.describe(&r));
        prop_assert_eq!(report.newton.len(), 2, "{}", report.describe(&r));
    }
}

proptest! {
    #![proptest_config(cases(256))]

    /// Strict version: every Newton solution is among the modes, however close two of them
    /// are in the cut leg's angle. The scan-only solver failed this in about one case in
    /// fifty (the regressions below); the sextic route passes it.
    #[test]
    fn assembly_modes_every_mode_strict((r, x) in regular_design_and_pose(1e-3)) {
        let report = compare_with_multistart(&r, &x, Solver::Default)?.expect("assembly_modes always answers");
        prop_assert!(report.missing_all().is_empty(), "{}", report.describe(&r));
    }

    /// The polynomial route alone, where it applies, finds every Newton solution.
    #[test]
    fn polynomial_route_every_mode_strict((r, x) in regular_design_and_pose(1e-3)) {
        if let Some(report) = compare_with_multistart(&r, &x, Solver::Polynomial)? {
            prop_assert!(report.missing_all().is_empty(), "{}", report.describe(&r));
        }
    }

    /// The scan alone (the fallback) finds every Newton solution it can resolve (cut-leg
    /// angles more than two scan steps apart); its known limit is closer pairs.
    #[test]
    fn scan_route_finds_every_resolvable_mode((r, x) in regular_design_and_pose(1e-3)) {
        let report = compare_with_multistart(&r, &x, Solver::Scan)?.expect("the scan always answers");
        prop_assert!(report.missing_resolvable.is_empty(), "{}", report.describe(&r));
    }
}

/// Step of the core's scan of the cut leg's angle (`modes::MODE_SCAN_SAMPLES` samples).
const SCAN_STEP: f64 = TAU / rpr3_core::modes::MODE_SCAN_SAMPLES as f64;

struct MultistartReport {
    q: Vec3,
    generating: Pose,
    modes: Vec<Pose>,
    /// Distinct Newton solutions (the generating pose included).
    newton: Vec<Pose>,
    /// Missing Newton solutions the scan should resolve: (pose, distance to the nearest mode).
    missing_resolvable: Vec<(Pose, f64)>,
    /// Missing Newton solutions closer than two scan steps to another in the cut-leg angle.
    missing_close: Vec<(Pose, f64)>,
}

impl MultistartReport {
    fn missing_all(&self) -> Vec<(Pose, f64)> {
        [self.missing_resolvable.clone(), self.missing_close.clone()].concat()
    }
    fn describe(&self, r: &Robot) -> String {
        let fmt = |v: &[Pose]| {
            v.iter()
                .map(|p| format!("({:.12}, {:.12}, {:.12})", p[0], p[1], p[2]))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let miss = |v: &[(Pose, f64)]| {
            v.iter()
                .map(|(p, d)| {
                    format!(
                        "({:.12}, {:.12}, {:.12}) [nearest mode {d:.3e}]",
                        p[0], p[1], p[2]
                    )
                })
                .collect::<Vec<_>>()
                .join(", ")
        };
        format!(
            "q = ({:.15}, {:.15}, {:.15}) from pose {}\nbase {:?}\nplatform {:?}\nassembly_modes: [{}]\nNewton: [{}]\nmissing (resolvable): [{}]\nmissing (within two scan steps of another): [{}]",
            self.q[0],
            self.q[1],
            self.q[2],
            fmt(&[self.generating]),
            r.base().iter().map(|p| (p.x, p.y)).collect::<Vec<_>>(),
            r.platform().iter().map(|p| (p.x, p.y)).collect::<Vec<_>>(),
            fmt(&self.modes),
            fmt(&self.newton),
            miss(&self.missing_resolvable),
            miss(&self.missing_close),
        )
    }
}

/// Which of the core's assembly-mode solvers to check.
#[derive(Debug, Clone, Copy)]
enum Solver {
    /// `assembly_modes` (the polynomial route, the scan where it does not apply).
    Default,
    /// `assembly_modes_scan` alone.
    Scan,
    /// `assembly_modes_polynomial` alone (`None` where it does not apply).
    Polynomial,
}

/// Run one of the core's solvers and the independent multi-start Newton on `q = f(x)` and
/// compare; `None` if the solver declines (the polynomial route on a degenerate elimination).
fn compare_with_multistart(
    r: &Robot,
    x: &Pose,
    solver: Solver,
) -> Result<Option<MultistartReport>, TestCaseError> {
    let q = r.leg_lengths(x);
    let modes = match solver {
        Solver::Default => r.assembly_modes(&q).unwrap(),
        Solver::Scan => r.assembly_modes_scan(&q).unwrap(),
        Solver::Polynomial => match r.assembly_modes_polynomial(&q).unwrap() {
            Some(m) => m,
            None => return Ok(None),
        },
    };
    check_modes(r, &q, &modes)?;
    let big_l = r.length_scale();
    let b = r.base();
    let lo = |f: fn(&Vec2) -> f64| b.iter().map(f).fold(f64::MAX, f64::min);
    let hi = |f: fn(&Vec2) -> f64| b.iter().map(f).fold(f64::MIN, f64::max);
    let (x0, x1, y0, y1) = (lo(|p| p.x), hi(|p| p.x), lo(|p| p.y), hi(|p| p.y));
    let mut newton: Vec<Pose> = vec![Vector3::new(x[0], x[1], wrap(x[2]))];
    for i in 0..5 {
        for k in 0..5 {
            for m in 0..16 {
                let start = Vector3::new(
                    x0 + (x1 - x0) * (i as f64 + 0.5) / 5.0,
                    y0 + (y1 - y0) * (k as f64 + 0.5) / 5.0,
                    -PI + TAU * m as f64 / 16.0,
                );
                let Some(mut s) = my_newton(r, &q, &start) else {
                    continue;
                };
                s[2] = wrap(s[2]);
                if !newton
                    .iter()
                    .any(|f| pose_distance(r, f, &s) < 1e-7 * big_l)
                {
                    newton.push(s);
                }
            }
        }
    }
    // The core cuts the longest leg and scans its angle.
    let a = q.imax();
    let cut_angle = |p: &Pose| {
        let (g, _) = legs(r, p);
        g[a].y.atan2(g[a].x)
    };
    let mut report = MultistartReport {
        q,
        generating: *x,
        modes: modes.iter().map(|m| m.pose).collect(),
        newton: newton.clone(),
        missing_resolvable: vec![],
        missing_close: vec![],
    };
    for s in &newton {
        // A nearly singular Newton solution is a near-double root, known only roughly.
        let regular = my_measure(r, &my_jacobian(r, s)) >= 1e-4;
        let tol = if regular { 1e-8 } else { 1e-4 } * big_l;
        let best = modes
            .iter()
            .map(|m| pose_distance(r, &m.pose, s))
            .fold(f64::INFINITY, f64::min);
        if best <= tol {
            continue;
        }
        let close = newton.iter().any(|o| {
            pose_distance(r, o, s) >= 1e-7 * big_l
                && wrap(cut_angle(o) - cut_angle(s)).abs() <= 2.0 * SCAN_STEP
        });
        if close || !regular {
            report.missing_close.push((*s, best));
        } else {
            report.missing_resolvable.push((*s, best));
        }
    }
    Ok(Some(report))
}

// ---------------------------------------------------------------------------------------
// Regressions: failures found here in the scan-only `assembly_modes` of commit 5747b26
// (now `assembly_modes_scan`); `assembly_modes` takes the polynomial route first
// ---------------------------------------------------------------------------------------

fn reference_with_platform(p: [(f64, f64); 3]) -> Robot {
    robot_from(
        *Robot::reference().base(),
        p.map(|(x, y)| Vector2::new(x, y)),
    )
}

fn assert_mode_found(r: &Robot, x: &Pose) {
    let q = r.leg_lengths(x);
    assert!(my_newton(r, &q, x).is_some());
    let modes = r.assembly_modes(&q).unwrap();
    assert!(
        modes
            .iter()
            .any(|m| pose_distance(r, &m.pose, x) < 1e-8 * r.length_scale()),
        "q = {q:?}: pose {x:?} (conditioning {:.3}) realises q but assembly_modes returned {:?}",
        r.conditioning(x).unwrap(),
        modes.iter().map(|m| m.pose).collect::<Vec<_>>()
    );
}

/// Two well-conditioned modes (inverse condition numbers 0.235 and 0.158, φ = 0.5 and 0.970)
/// whose cut-leg (leg 3) angles differ by 0.0041 rad, less than the scan step 2π/720: both
/// lay in one scan interval, the residual did not change sign across it, and the scan-only
/// `assembly_modes` returned no mode at all. All legs are inside the strokes.
#[test]
fn regression_close_pair_general_design() {
    let r = reference_with_platform([(5.0, -1.0), (6.0, -10.0), (1.0, 0.0)]);
    let x = Vector3::new(54.0, 19.0, 0.5);
    let other = my_newton(&r, &r.leg_lengths(&x), &Vector3::new(54.6, 18.7, 0.97)).unwrap();
    assert!(pose_distance(&r, &x, &other) > 1.0);
    assert_mode_found(&r, &x);
    assert_mode_found(&r, &other);
}

/// Its consequence: `forward_kinematics` called a reachable `q` unreachable. Three Newton
/// iterations from (50, 30, 2) are not enough, and the failure is classified by
/// `assembly_modes`, which found nothing: `NoSolution` instead of `NotConverged`.
#[test]
fn regression_no_solution_for_reachable_lengths() {
    let r = reference_with_platform([(5.0, -1.0), (6.0, -10.0), (1.0, 0.0)]);
    let q = r.leg_lengths(&Vector3::new(54.0, 19.0, 0.5));
    let few = NewtonSettings {
        max_iterations: 3,
        ..NewtonSettings::default()
    };
    let e = r
        .forward_kinematics(&q, &Vector3::new(50.0, 30.0, 2.0), &few)
        .unwrap_err();
    assert!(
        matches!(
            e,
            rpr3_core::KinematicsError::NotConverged { solutions: 2, .. }
        ),
        "{e:?}"
    );
}

/// The reference design near its singular orientation `2π/3` (here 2π/3 + 0.004, legs in
/// their strokes): the two mirrored modes are 0.008 rad apart and the scan-only solver found
/// neither. Within about 0.02 rad of `−π/3` or `2π/3` most poses failed this way.
#[test]
fn regression_reference_near_singular_orientation() {
    let r = Robot::reference();
    let x = Vector3::new(57.0, 28.87, 2.0 * FRAC_PI_3 + 0.004);
    assert!(r.within_strokes(&r.leg_lengths(&x)));
    assert_mode_found(&r, &x);
    let q = r.leg_lengths(&x);
    assert_eq!(r.assembly_modes(&q).unwrap().len(), 2);
}

/// A mode whose cut-leg angle is exactly 0 lies on the scan's seam, where the residual is
/// evaluated twice (t = 0 and t = 2π, which round-off makes slightly different points).
/// Here leg 1 (the longest) is horizontal at the pose (70, 15, 0) (conditioning 0.32): the
/// scan-only solver returned only the other mode (moving the pose by 1e-12 in y made it
/// find both).
#[test]
fn regression_mode_on_the_scan_seam() {
    let r = reference_with_platform([(1.0, -15.0), (15.0, 11.0), (-3.0, 7.0)]);
    let x = Vector3::new(70.0, 15.0, 0.0);
    assert_mode_found(&r, &x);
}

// ---------------------------------------------------------------------------------------
// Shared checks
// ---------------------------------------------------------------------------------------

/// `singularity_curve(phi)` is a circle (or, if the numbers say so, empty) and `det J_A`
/// vanishes on it.
fn check_circle(r: &Robot, phi: f64, ts: &[f64]) -> Result<(), TestCaseError> {
    match r.singularity_curve(phi).unwrap() {
        SingularityCurve::Circle {
            center,
            radius,
            conic,
        } => {
            prop_assert!(radius > 0.0);
            for &t in ts {
                let p = center + radius * Vector2::new(t.cos(), t.sin());
                prop_assert!(conic.eval(&p).abs() <= 1e-9 * conic.eval(&center).abs().max(1.0));
                let x = Vector3::new(p.x, p.y, phi);
                if my_lengths(r, &x).min() < 1e-2 * r.length_scale() {
                    continue;
                }
                let m = my_measure(r, &my_jacobian(r, &x));
                prop_assert!(
                    m < 1e-9,
                    "measure {m:e} at {x} (circle c = {center}, ρ = {radius})"
                );
            }
            // Off the circle (well inside / outside) the pose is regular.
            for f in [0.5, 1.5] {
                let p = center + f * radius * Vector2::new(ts[0].cos(), ts[0].sin());
                let x = Vector3::new(p.x, p.y, phi);
                if my_lengths(r, &x).min() < 1e-2 * r.length_scale() {
                    continue;
                }
                prop_assert!(my_measure(r, &my_jacobian(r, &x)) > 1e-9);
            }
        }
        SingularityCurve::Empty(conic) => {
            // No real point: det J_A has one sign on a grid around the base.
            let c = centroid(r.base());
            let s0 = conic.eval(&c).signum();
            for i in -5..=5 {
                for k in -5..=5 {
                    let p = c + 0.3 * r.length_scale() * Vector2::new(i as f64, k as f64);
                    let x = Vector3::new(p.x, p.y, phi);
                    let (g, _) = legs(r, &x);
                    let q: f64 = g.iter().map(|v| v.norm()).product();
                    let d = my_jacobian(r, &x).determinant() * q;
                    prop_assert!(d.signum() == s0, "empty locus but det changes sign at {x}");
                }
            }
        }
        other => prop_assert!(
            false,
            "similar design at φ = {phi}: expected a circle, got {other:?}"
        ),
    }
    Ok(())
}

fn check_modes(
    r: &Robot,
    q: &Vec3,
    modes: &[rpr3_core::DirectSolution],
) -> Result<(), TestCaseError> {
    let big_l = r.length_scale();
    prop_assert!(modes.len() <= 6, "{} modes", modes.len());
    for m in modes {
        let res = (q - my_lengths(r, &m.pose)).norm();
        prop_assert!(res <= 1e-10 * big_l, "mode {} residual {res:e}", m.pose);
        prop_assert!(m.residual <= 1e-10 * big_l);
        prop_assert!(m.pose[2] > -PI - 1e-12 && m.pose[2] <= PI + 1e-12);
    }
    for (a, ma) in modes.iter().enumerate() {
        for mb in &modes[a + 1..] {
            prop_assert!(pose_distance(r, &ma.pose, &mb.pose) >= 1e-8 * big_l);
        }
    }
    prop_assert!(
        modes.windows(2).all(|w| w[0].pose[2] <= w[1].pose[2]),
        "not sorted by φ"
    );
    Ok(())
}

/// The closed-form singular values (no iteration) and nalgebra's SVD agree, the smallest to
/// relative accuracy.
#[test]
fn singular_values3_match_svd() {
    let ms = [
        Matrix3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0),
        Matrix3::new(1.0, 0.0, 0.0, 0.0, 1e-9, 0.0, 0.0, 0.0, 3.0),
        Matrix3::new(0.3, -0.2, 0.9, 0.5, 0.5, 0.5, -1.0, 0.1, 0.2),
    ];
    for m in ms {
        let sv = svd_singular_values(&m);
        let ours = singular_values3(&m);
        for k in 0..3 {
            assert!(
                (ours[k] - sv[k]).abs() <= 1e-12 * sv[0] + 1e-9 * sv[k],
                "{ours} vs {sv}"
            );
        }
    }
}

/// The conic's coefficients and the exact circle agree for the reference design: the centre
/// is the base centroid (a fact of the equilateral, centred design).
#[test]
fn reference_circle_centre_is_the_base_centroid() {
    let r = Robot::reference();
    for phi in [0.0, 0.3, -0.5, 1.7, -2.5] {
        let SingularityCurve::Circle { center, .. } = r.singularity_curve(phi).unwrap() else {
            panic!("not a circle at {phi}");
        };
        assert!((center - centroid(r.base())).norm() < 1e-9, "{center}");
    }
    // The singular value route (nalgebra) and the library's conditioning agree.
    let x = Vector3::new(61.0, 33.0, 0.4);
    let sv = unitless_singular_values(&r, &my_jacobian(&r, &x));
    assert!((r.conditioning(&x).unwrap() - sv[2] / sv[0]).abs() < 1e-12);
}
