//! Assembly modes: every pose that realises given leg lengths (docs/model.md §3), and the search for
//! non-singular assembly-mode changes (the cuspidal property).
//!
//! ## The polynomial route ([`Robot::assembly_modes`])
//!
//! The elimination is the one of Gosselin, Sefrioui & Richard (MMT 27(2), 1992), written out
//! here. With lengths divided by `L` ([`Robot::length_scale`]), the base frame moved to
//! `B_1`, `u = V_1 − B_1` the first platform anchor, `d_i = P_i − P_1`, `e_i = B_i − B_1`
//! (`i = 2, 3`), the loop equations are `|u|² = q_1²` and `|u + R(φ)d_i − e_i|² = q_i²`.
//! Subtracting the first from the others leaves two equations *linear* in `u`,
//!
//! `2 (R(φ)d_i − e_i)·u = κ_i + 2 (R(φ)d_i)·e_i`,  `κ_i = q_i² − q_1² − |d_i|² − |e_i|²`,
//!
//! so by Cramer `u = N(φ)/D(φ)`. With the tangent half-angle `t = tan(φ/2)` and every entry
//! multiplied by `1 + t²`, the entries are quadratics in `t`, `D` and `N` quartics, and
//! `|u|² = q_1²` becomes the octic `F(t) = N_x² + N_y² − q_1² D² = 0`. At the circular points
//! `t = ±i` (where `1 + t² = 0`) every `R(φ)d` is proportional to the isotropic vector
//! `(1, i)`, `D = 0` and `N ∝ (1, i)`, so `F(±i) = 0`: `1 + t²` divides `F` exactly and the
//! quotient is the **sextic** `S(t)` ([`DirectKinematicsPolynomial`]), whose real roots are
//! the assembly modes' orientations (up to 6, docs/model.md §3).
//!
//! Real roots are isolated without complex arithmetic: the roots of `S'` split the root
//! bound interval into pieces where `S` is monotone (recursively down to the linear
//! `S⁽⁵⁾`), each sign change is solved by safeguarded Newton, and a critical point where `S`
//! nearly touches zero (a double root, i.e. a singular pose, blurred by round-off) is kept as
//! a candidate too. A root at `φ = π` (`t = ∞`) shows as a vanishing leading coefficient and
//! is tried explicitly. Each root gives `u` by Cramer — or, where `D(φ) ≈ 0` (two modes with
//! the same orientation), by the line `(R d_i − e_i)·u = …` meeting the circle `|u| = q_1` —,
//! and each candidate pose is polished by Newton on the original equations and kept only if
//! its residual meets the tolerance; duplicates are merged.
//!
//! Degenerate architectures. Similar base and platform (the reference design) are
//! "analytic": the sextic still holds but factors (docs/model.md §3), which changes nothing here — the
//! spurious factor has no real roots. A base that mirrors a congruent platform has `D ≡ 0`:
//! then `F = |N|²`, its real roots are double (touch points, kept as candidates) and each gives
//! two modes of the same orientation, both found by the line–circle step. Where a root's
//! orientation leaves `u` undetermined (both rows vanish: a congruent platform parallel to the
//! base, with a continuum of poses — a self-motion) or the octic vanishes identically, the
//! route reports itself inapplicable and [`Robot::assembly_modes`] falls back to the scan.
//!
//! ## The scan ([`Robot::assembly_modes_scan`])
//!
//! The cross-check, which needs no polynomial: the longest leg `a` turns through its angle
//! `t`; the platform anchor `V_a(t)` and leg `b`'s circle fix `V_b` (two branches), hence the
//! platform pose; the residual of the third leg is a scalar function of `t` on each branch,
//! whose zeros over a dense scan, refined by bisection and polished by Newton, are the modes.
//!
//! ## Mode changes ([`Robot::mode_changes`])
//!
//! Two assembly modes of the same `q` with the same sign of `det J_A` may lie in one
//! connected singularity-free region of the configuration space (a *cuspidal* design):
//! a closed path in joint space through `q` then carries one to the other without crossing
//! `det J_A = 0` (Innocenti & Parenti-Castelli, J. Mech. Design 120(1), 1998). The search
//! builds a lattice in the joint space through `q`, computes every mode at each node, links
//! the modes of neighbouring nodes by Newton continuation that keeps the sign of `det J_A`,
//! and reads the answer off the connected components.
//!
//! ## The checked direct kinematics ([`Robot::forward_kinematics`])
//!
//! Newton from a start pose finds the mode nearest it; where it fails, the modes decide
//! between no pose at all and an iteration that did not converge. It lives here, above the
//! kinematics' bare iteration on which the modes build, so that the kinematics do not depend
//! on the modes.
//!
//! Files: [`poly`] (polynomial arithmetic and real roots), [`sextic`] (the elimination and the
//! polynomial route), [`scan`] (the four-bar scan), [`changes`] (non-singular mode changes),
//! `direct` (the checked direct kinematics, one and batch).

pub mod changes;
mod direct;
pub mod poly;
pub mod scan;
pub mod sextic;
#[cfg(test)]
mod tests;

pub use changes::{ModeChangePath, ModeChangeSettings, ModeChanges};
pub use scan::MODE_SCAN_SAMPLES;
pub use sextic::DirectKinematicsPolynomial;

use crate::error::KinematicsError;
use crate::kinematics::DirectSolution;
use crate::math::{Pose, Vec2, Vec3, wrap_angle};
use crate::robot::Robot;

pub(crate) use crate::kinematics::check_q;

impl Robot {
    /// Add `sol` (φ wrapped) unless it repeats a mode to `1e-8·L`.
    pub(super) fn push_distinct(&self, modes: &mut Vec<DirectSolution>, sol: DirectSolution) {
        let mut p = sol.pose;
        p[2] = wrap_angle(p[2]);
        let dup = modes
            .iter()
            .any(|m| self.pose_distance(&m.pose, &p) < 1e-8 * self.length_scale());
        if !dup {
            modes.push(DirectSolution { pose: p, ..sol });
        }
    }

    /// Every real assembly mode for leg lengths `q`: the poses `x` with `f(x) = q`, each
    /// polished by Newton to the default tolerance (`1e-12·L`) and verified by its residual,
    /// distinct to `1e-8·L`, sorted by `φ` (wrapped to `(−π, π]`). An empty list means no pose
    /// realises `q`.
    ///
    /// It solves the sextic of the direct kinematics (the polynomial route, a few µs, see the
    /// [module documentation](self)), and falls back to [`Self::assembly_modes_scan`] for the
    /// architectures where the elimination degenerates. [`Self::assembly_modes_detailed`] adds
    /// each mode's sign of `det J_A` and passive joint angles.
    ///
    /// ```
    /// let robot = rpr3_core::Robot::reference();
    /// let q = robot.leg_lengths(&robot.home_pose());
    /// let modes = robot.assembly_modes(&q).unwrap();
    /// // The reference design has two modes here, mirrored on either side of φ = −π/3.
    /// assert_eq!(modes.len(), 2);
    /// assert!(modes.iter().any(|m| (m.pose - robot.home_pose()).norm() < 1e-9));
    /// ```
    pub fn assembly_modes(&self, q: &Vec3) -> Result<Vec<DirectSolution>, KinematicsError> {
        check_q(q)?;
        Ok(match self.modes_polynomial(q) {
            Some(m) => m,
            None => self.assembly_modes_scan(q)?,
        })
    }
}

impl Robot {
    /// Every assembly mode with its branch and passive joint angles (see [`AssemblyMode`]),
    /// and which method found them.
    ///
    /// ```
    /// use rpr3_core::{ModeMethod, Robot};
    /// let robot = Robot::reference();
    /// let found = robot.assembly_modes_detailed(&robot.leg_lengths(&robot.home_pose())).unwrap();
    /// assert_eq!(found.method, ModeMethod::Polynomial);
    /// // The two modes of the reference design lie on either side of the singular orientation.
    /// assert_eq!(found.modes[0].branch * found.modes[1].branch, -1);
    /// ```
    pub fn assembly_modes_detailed(&self, q: &Vec3) -> Result<AssemblyModes, KinematicsError> {
        check_q(q)?;
        let (sols, method) = match self.modes_polynomial(q) {
            Some(m) => (m, ModeMethod::Polynomial),
            None => (self.assembly_modes_scan(q)?, ModeMethod::Scan),
        };
        Ok(AssemblyModes {
            modes: sols.iter().map(|s| self.describe_mode(s)).collect(),
            method,
        })
    }

    fn describe_mode(&self, s: &DirectSolution) -> AssemblyMode {
        let (x, phi) = (Vec2::new(s.pose[0], s.pose[1]), s.pose[2]);
        let arms = self.arms(phi);
        let mut alpha = Vec3::zeros();
        let mut gamma = Vec3::zeros();
        for i in 0..3 {
            let g = x + arms[i] - self.base()[i];
            (alpha[i], gamma[i]) = crate::kinematics::joint_angles(&g, phi);
        }
        let (_, j, ok) = self.lengths_and_jacobian_unchecked(&s.pose);
        let (det, branch) = if ok {
            let d = j.determinant();
            let b = if self.singularity_measure(&j) >= MODE_SINGULAR_MEASURE {
                if d > 0.0 { 1 } else { -1 }
            } else {
                0
            };
            (d, b)
        } else {
            (0.0, 0)
        };
        AssemblyMode {
            pose: s.pose,
            residual: s.residual,
            det,
            branch,
            alpha,
            gamma,
        }
    }
}

/// Below this [`Robot::singularity_measure`] a mode's branch is reported as 0 (singular).
pub const MODE_SINGULAR_MEASURE: f64 = 1e-10;

/// One assembly mode with what tells it from the others.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssemblyMode {
    /// The pose `(x, y, φ)`, `φ` wrapped to `(−π, π]`.
    pub pose: Pose,
    /// `‖q − f(pose)‖`, at most `1e-12·L` (or what the scan's polish reached at a singular pose).
    pub residual: f64,
    /// `det J_A` at the pose (0 where a leg has zero length).
    pub det: f64,
    /// The branch: the sign of `det J_A` (`+1`, `−1`), or `0` at a singular pose
    /// ([`Robot::singularity_measure`] below [`MODE_SINGULAR_MEASURE`]) or a zero-length leg.
    /// A continuous motion that keeps `q` regular never changes it.
    pub branch: i8,
    /// Base revolute joint angles `α_i` (absolute leg angles, docs/model.md §2); 0 for a zero-length leg.
    pub alpha: Vec3,
    /// Platform revolute joint angles `γ_i = α_i − φ`, wrapped.
    pub gamma: Vec3,
}

/// Which method found the assembly modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModeMethod {
    /// The sextic (the default).
    Polynomial,
    /// The four-bar scan (the fallback for degenerate eliminations).
    Scan,
}

/// The answer of [`Robot::assembly_modes_detailed`].
#[derive(Debug, Clone, PartialEq)]
pub struct AssemblyModes {
    /// The modes, sorted by `φ`.
    pub modes: Vec<AssemblyMode>,
    /// How they were found.
    pub method: ModeMethod,
}
