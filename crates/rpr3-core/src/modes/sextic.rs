//! The elimination of Gosselin, Sefrioui & Richard: the sextic of the direct kinematics in
//! `t = tan(φ/2)` and the polynomial route to every assembly mode (see [the module](super)).

use super::check_q;
use super::poly::*;
use crate::error::KinematicsError;
use crate::kinematics::{DirectSolution, NewtonSettings};
use crate::math::{Pose, Vec2, Vec3, cross, perp, rotation};
use crate::robot::Robot;
use std::f64::consts::PI;

// ---------------------------------------------------------------------------------------
// The elimination
// ---------------------------------------------------------------------------------------

/// The univariate polynomial of the direct kinematics for given leg lengths: the sextic
/// `S(t)` in `t = tan(φ/2)` of Gosselin, Sefrioui & Richard (1992), derived in the
/// [module documentation](self). Its real roots are the orientations of the assembly modes.
///
/// ```
/// use rpr3_core::Robot;
/// let robot = Robot::reference();
/// let x = robot.home_pose();
/// let s = robot.direct_kinematics_polynomial(&robot.leg_lengths(&x)).unwrap();
/// assert!(s.eval((x[2] / 2.0).tan()).abs() < 1e-12);    // φ = 0 is a root
/// assert!(s.remainder < 1e-12);                           // 1 + t² divided the octic exactly
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DirectKinematicsPolynomial {
    /// `S(t) = Σ coefficients[k]·t^k`, `t = tan(φ/2)`, scaled so that the largest |coefficient|
    /// is 1 (all zero when [`degenerate`](Self::degenerate)).
    pub coefficients: [f64; 7],
    /// The remainder of the division of the octic `F(t)` by `1 + t²`, relative to `F`'s
    /// largest coefficient: zero up to round-off (a check of the elimination).
    pub remainder: f64,
    /// `F` vanishes identically (relative to the size of its terms): the elimination does not
    /// determine `φ` (e.g. a base that mirrors a congruent platform).
    pub degenerate: bool,
}

impl DirectKinematicsPolynomial {
    /// `S(t)`.
    pub fn eval(&self, t: f64) -> f64 {
        horner(&self.coefficients, t)
    }

    /// The real roots `t` of `S`, ascending (a root at `t = ∞`, i.e. `φ = π`, is not listed:
    /// it shows as a vanishing leading coefficient). Near-double roots may appear twice.
    pub fn real_roots(&self) -> Vec<f64> {
        if self.degenerate {
            return vec![];
        }
        let (c, n) = trimmed(&self.coefficients);
        if n == 0 {
            return vec![];
        }
        let bound = cauchy_bound(&c[..=n]);
        let (r, k) = real_roots(&c[..=n], -bound, bound);
        let mut v = r[..k].to_vec();
        v.sort_by(f64::total_cmp);
        v
    }
}

/// The geometry of the elimination for one `q`, normalised by `L`, relative to leg 1.
struct Elimination {
    d: [Vec2; 2],
    e: [Vec2; 2],
    kappa: [f64; 2],
    r0sq: f64,
}

impl Elimination {
    fn new(robot: &Robot, q: &Vec3) -> Self {
        let s = 1.0 / robot.length_scale();
        let (b, p) = (robot.base(), robot.platform());
        let d = [(p[1] - p[0]) * s, (p[2] - p[0]) * s];
        let e = [(b[1] - b[0]) * s, (b[2] - b[0]) * s];
        let r = q * s;
        let r0sq = r[0] * r[0];
        let kappa = std::array::from_fn(|k| {
            r[k + 1] * r[k + 1] - r0sq - d[k].norm_squared() - e[k].norm_squared()
        });
        Self { d, e, kappa, r0sq }
    }

    /// `(S, relative remainder, degenerate)`.
    fn sextic(&self) -> ([f64; 7], f64, bool) {
        // Rows Ã_i = 2(R̃ d_i − w e_i), right-hand sides h̃_i = κ_i w + 2 (R̃ d_i)·e_i, with
        // R̃ = (1 + t²) R(φ) = [[1 − t², −2t], [2t, 1 − t²]] and w = 1 + t².
        let mut ax = [[0.0; 3]; 2];
        let mut ay = [[0.0; 3]; 2];
        let mut h = [[0.0; 3]; 2];
        for k in 0..2 {
            let (d, e, kap) = (self.d[k], self.e[k], self.kappa[k]);
            ax[k] = [2.0 * (d.x - e.x), -4.0 * d.y, -2.0 * (d.x + e.x)];
            ay[k] = [2.0 * (d.y - e.y), 4.0 * d.x, -2.0 * (d.y + e.y)];
            let (de, dxe) = (d.dot(&e), cross(&d, &e));
            h[k] = [kap + 2.0 * de, 4.0 * dxe, kap - 2.0 * de];
        }
        let dd = sub5(&mul(&ax[0], &ay[1]), &mul(&ax[1], &ay[0]));
        let nx = sub5(&mul(&h[0], &ay[1]), &mul(&h[1], &ay[0]));
        let ny = sub5(&mul(&ax[0], &h[1]), &mul(&ax[1], &h[0]));
        let [fx, fy, fd]: [[f64; 9]; 3] = [mul(&nx, &nx), mul(&ny, &ny), mul(&dd, &dd)];
        let f: [f64; 9] = std::array::from_fn(|k| fx[k] + fy[k] - self.r0sq * fd[k]);
        let terms = (0..9).fold(0.0f64, |m, k| {
            m.max(fx[k].abs() + fy[k].abs() + self.r0sq * fd[k].abs())
        });
        let fmax = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if fmax.is_nan() || fmax <= 1e-11 * terms {
            return ([0.0; 7], 0.0, true);
        }
        // F = (1 + t²) S + (r1 t + r0), from the top.
        let mut s = [0.0; 7];
        s[6] = f[8];
        s[5] = f[7];
        for k in (0..5).rev() {
            s[k] = f[k + 2] - s[k + 2];
        }
        let rem = (f[1] - s[1]).abs().max((f[0] - s[0]).abs()) / fmax;
        let smax = s.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        (s.map(|v| v / smax), rem, false)
    }

    /// The positions `u = V_1 − B_1` (normalised) at orientation `phi`: one by Cramer, plus the
    /// two line–circle points where the linear system is nearly singular. `None` when both
    /// rows vanish (the orientation does not determine `u`).
    fn positions(&self, phi: f64) -> Option<([Vec2; 3], usize)> {
        let rot = rotation(phi);
        let mut a = [Vec2::zeros(); 2];
        let mut h = [0.0; 2];
        for k in 0..2 {
            let rd = rot * self.d[k];
            a[k] = 2.0 * (rd - self.e[k]);
            h[k] = self.kappa[k] + 2.0 * rd.dot(&self.e[k]);
        }
        let (n0, n1) = (a[0].norm(), a[1].norm());
        if n0.max(n1) <= 1e-12 {
            return None;
        }
        let det = cross(&a[0], &a[1]);
        let mut out = [Vec2::zeros(); 3];
        let mut k = 0;
        if det.abs() > 1e-12 * n0 * n1 {
            out[0] = Vec2::new(h[0] * a[1].y - h[1] * a[0].y, a[0].x * h[1] - a[1].x * h[0]) / det;
            k = 1;
        }
        if det.abs() <= 1e-6 * n0 * n1 {
            let (row, rhs) = if n0 >= n1 { (a[0], h[0]) } else { (a[1], h[1]) };
            let nr = row.norm();
            let along = rhs / nr;
            let across = (self.r0sq - along * along).max(0.0).sqrt();
            let (dir, side) = (row / nr, perp(&row) / nr);
            out[k] = along * dir + across * side;
            out[k + 1] = along * dir - across * side;
            k += 2;
        }
        Some((out, k))
    }
}

impl Robot {
    /// The sextic `S(t)`, `t = tan(φ/2)`, of the direct kinematics for leg lengths `q` (see
    /// [`DirectKinematicsPolynomial`] and the [module documentation](self)).
    pub fn direct_kinematics_polynomial(
        &self,
        q: &Vec3,
    ) -> Result<DirectKinematicsPolynomial, KinematicsError> {
        check_q(q)?;
        let (coefficients, remainder, degenerate) = Elimination::new(self, q).sextic();
        Ok(DirectKinematicsPolynomial {
            coefficients,
            remainder,
            degenerate,
        })
    }

    /// The polynomial route on validated `q`; `None` when it does not apply.
    pub(super) fn modes_polynomial(&self, q: &Vec3) -> Option<Vec<DirectSolution>> {
        let el = Elimination::new(self, q);
        let (s, _, degenerate) = el.sextic();
        if degenerate {
            return None;
        }
        let (c, n) = trimmed(&s);
        let mut phis = [0.0; 2 * MAX_DEGREE + 1];
        let mut np = 0;
        if n < 6 {
            phis[0] = PI;
            np = 1;
        }
        if n > 0 {
            let bound = cauchy_bound(&c[..=n]);
            let (roots, k) = real_roots(&c[..=n], -bound, bound);
            for t in &roots[..k] {
                phis[np] = 2.0 * t.atan();
                np += 1;
            }
        }
        let settings = NewtonSettings {
            max_iterations: 30,
            singularity_threshold: 0.0,
            ..NewtonSettings::default()
        };
        let tol = settings.tolerance * self.length_scale();
        let big_l = self.length_scale();
        let (b0, p0) = (self.base()[0], self.platform()[0]);
        let mut modes: Vec<DirectSolution> = Vec::with_capacity(6);
        for &phi in &phis[..np] {
            let (us, nu) = el.positions(phi)?;
            for u in &us[..nu] {
                let v1 = b0 + big_l * u;
                let o = v1 - rotation(phi) * p0;
                let cand = Pose::new(o.x, o.y, phi);
                let sol = match self.newton(q, &cand, &settings) {
                    Ok(s) => s,
                    Err(_) => {
                        let res = (q - self.leg_lengths(&cand)).norm();
                        if res.is_nan() || res > tol {
                            continue;
                        }
                        DirectSolution {
                            pose: cand,
                            iterations: 0,
                            residual: res,
                        }
                    }
                };
                self.push_distinct(&mut modes, sol);
            }
        }
        modes.sort_by(|x, y| x.pose[2].total_cmp(&y.pose[2]));
        Some(modes)
    }

    /// The polynomial route alone: `Ok(None)` where it does not apply (a degenerate
    /// elimination), else the modes as [`Self::assembly_modes`] returns them.
    pub fn assembly_modes_polynomial(
        &self,
        q: &Vec3,
    ) -> Result<Option<Vec<DirectSolution>>, KinematicsError> {
        check_q(q)?;
        Ok(self.modes_polynomial(q))
    }
}
