//! The observability codistribution of the augmented pendulum (the parameters as constant
//! states), by exact Lie derivatives with nested dual numbers.

use crate::ident::ad::Nested;
use crate::ident::{IdentError, check_finite_slice};
use nalgebra::DMatrix;

/// Which parameters are states of the augmented system.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Parametrization {
    /// `ξ = (π1, π2, θ, θ̇)`: `ξ̇4 = −(ξ2/ξ1)·cos ξ3 + τ/ξ1`, `y = ξ3`.
    Linear,
    /// `ξ = (m, d, I_z1, θ, θ̇)` with `g` known: `ξ̇5 = (τ − g·ξ1·ξ2·cos ξ4)/(ξ1·ξ2² + ξ3)`,
    /// `y = ξ4`.
    Physical {
        /// The gravity `g` (known; the bindings' default is
        /// [`Pendulum::STANDARD_GRAVITY`](super::Pendulum::STANDARD_GRAVITY)).
        gravity: f64,
    },
}

/// The input and its first two derivatives at the point, for the output-derivative matrix of
/// [`Observability::input_matrix`].
///
/// ```
/// let u = rpr3_core::ident::PendulumInput::default();
/// assert_eq!((u.tau, u.tau_dot, u.tau_ddot), (1.0, 0.0, 0.0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PendulumInput {
    /// `τ` (default 1).
    pub tau: f64,
    /// `τ̇` (default 0).
    pub tau_dot: f64,
    /// `τ̈` (default 0; used by the physical parametrisation's `y⁗`).
    pub tau_ddot: f64,
}

impl Default for PendulumInput {
    fn default() -> Self {
        Self {
            tau: 1.0,
            tau_dot: 0.0,
            tau_ddot: 0.0,
        }
    }
}

/// Settings of [`pendulum_observability`].
///
/// ```
/// let s = rpr3_core::ident::pendulum::ObservabilitySettings::default();
/// assert_eq!((s.autonomous, s.order, s.tolerance), (false, None, 1e-9));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObservabilitySettings {
    /// `τ ≡ 0`: only the drift's Lie derivatives `dL_f^k h` (default false).
    pub autonomous: bool,
    /// `None` (default): the report's rows — linear `dh, dL_f h, dL_f²h, dL_gL_f h, dL_f³h`
    /// (eq. 5.6), physical those and `dL_f⁴h, dL_gL_f³h` (eq. 5.8); autonomous, the drift's
    /// rows up to the same order. `Some(k)`: every Lie word in `f` and `g` (in `f` alone if
    /// autonomous) of length ≤ `k`, shortest first, `f` before `g`.
    pub order: Option<usize>,
    /// Relative rank tolerance: a singular value counts if it exceeds `tolerance·σ_max`
    /// (default `1e-9`).
    pub tolerance: f64,
}

impl Default for ObservabilitySettings {
    fn default() -> Self {
        Self {
            autonomous: false,
            order: None,
            tolerance: 1e-9,
        }
    }
}

/// The observability study at one point of the augmented system.
#[derive(Debug, Clone, PartialEq)]
pub struct Observability {
    /// The codistribution's generators at the point, one row per Lie derivative
    /// (`rows.len() × n`, `n` = 4 or 5 states).
    pub matrix: DMatrix<f64>,
    /// The rows' names: `dh`, `dLfh`, `dLf2h`, `dLgLfh`, … (outermost derivative first).
    pub rows: Vec<String>,
    /// Singular values of `matrix`, decreasing.
    pub singular_values: Vec<f64>,
    /// Its rank to the tolerance (`n`: locally observable at the point).
    pub rank: usize,
    /// An orthonormal basis of its kernel, as columns (`n × (n − rank)`): the directions in
    /// which initial states (parameters included) are indistinguishable to first order.
    pub kernel: DMatrix<f64>,
    /// `∂(y, ẏ, …, y⁽ⁿ⁻¹⁾)/∂ξ` at the given input `(τ, τ̇, τ̈)` (zero if autonomous): the
    /// Jacobian of the equations the algebraic reconstruction solves (`n × n`). For the
    /// linear parametrisation `det = τ·det D31 + τ̇·det D11 = −(τ·ξ4·sin ξ3 + τ̇·cos ξ3)/ξ1³`.
    pub input_matrix: DMatrix<f64>,
    /// Singular values of `input_matrix`.
    pub input_singular_values: Vec<f64>,
    /// Rank of `input_matrix` to the tolerance.
    pub input_rank: usize,
    /// Orthonormal kernel basis of `input_matrix`, as columns.
    pub input_kernel: DMatrix<f64>,
    /// Linear parametrisation only: the report's `(det D11, det D21, det D31)`, the 4×4
    /// minors of rows `(dh, dL_f h, dL_f²h, dL_gL_f h)`, `(dh, dL_f h, dL_f²h, dL_f³h)` and
    /// `(dh, dL_f h, dL_gL_f h, dL_f³h)` (each equals the determinant of its lower-left 2×2
    /// block `D_k1`, since the upper right block is `I₂`).
    pub minors: Option<[f64; 3]>,
    /// The relative rank tolerance used.
    pub tolerance: f64,
}

/// A vector field letter of a Lie word.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Letter {
    F,
    G,
}

struct Augmented {
    kind: Parametrization,
}

impl Augmented {
    fn n(&self) -> usize {
        match self.kind {
            Parametrization::Linear => 4,
            Parametrization::Physical { .. } => 5,
        }
    }

    /// `(drift, input field)` at `x` (any depth).
    fn fields(&self, x: &[Nested]) -> (Vec<Nested>, Vec<Nested>) {
        let k = x[0].depth();
        let zero = Nested::constant(0.0, k);
        match self.kind {
            Parametrization::Linear => {
                let inv = x[0].recip();
                let a = -&(&(&x[1] * &inv) * &x[2].cos());
                (
                    vec![zero.clone(), zero.clone(), x[3].clone(), a],
                    vec![zero.clone(), zero.clone(), zero, inv],
                )
            }
            Parametrization::Physical { gravity } => {
                let j = &(&x[0] * &(&x[1] * &x[1])) + &x[2];
                let inv = j.recip();
                let a = -&(&(&(&(&x[0] * &x[1]) * &x[3].cos()) * &inv) * gravity);
                (
                    vec![zero.clone(), zero.clone(), zero.clone(), x[4].clone(), a],
                    vec![zero.clone(), zero.clone(), zero.clone(), zero, inv],
                )
            }
        }
    }

    fn output(&self) -> usize {
        self.n() - 2
    }
}

/// `L_{w0} L_{w1} … h` at `x`, where `field(letter, x)` evaluates a field.
fn lie(
    word: &[Letter],
    output: usize,
    x: &[Nested],
    field: &dyn Fn(Letter, &[Nested]) -> Vec<Nested>,
) -> Nested {
    match word.split_first() {
        None => x[output].clone(),
        Some((first, rest)) => {
            let v = field(*first, x);
            let lifted: Vec<Nested> = x.iter().zip(&v).map(|(a, b)| Nested::dual(a, b)).collect();
            lie(rest, output, &lifted, field).eps()
        }
    }
}

/// The gradient of `lie(word)` with respect to the first `n` coordinates of the point `p`.
fn lie_gradient(
    word: &[Letter],
    output: usize,
    p: &[f64],
    n: usize,
    field: &dyn Fn(Letter, &[Nested]) -> Vec<Nested>,
) -> Vec<f64> {
    (0..n)
        .map(|j| {
            let x: Vec<Nested> = p
                .iter()
                .enumerate()
                .map(|(i, &v)| {
                    Nested::dual(
                        &Nested::constant(v, 0),
                        &Nested::constant(if i == j { 1.0 } else { 0.0 }, 0),
                    )
                })
                .collect();
            lie(word, output, &x, field).eps().re()
        })
        .collect()
}

fn label(word: &[Letter]) -> String {
    let mut s = String::from("d");
    let mut i = 0;
    while i < word.len() {
        let mut j = i;
        while j < word.len() && word[j] == word[i] {
            j += 1;
        }
        s.push_str(if word[i] == Letter::F { "Lf" } else { "Lg" });
        if j - i > 1 {
            s.push_str(&(j - i).to_string());
        }
        i = j;
    }
    s.push('h');
    s
}

/// Every word over `letters` of length ≤ `order`, shortest first, in `letters`' order.
fn all_words(letters: &[Letter], order: usize) -> Vec<Vec<Letter>> {
    let mut out = vec![vec![]];
    let mut last = vec![vec![]];
    for _ in 0..order {
        let mut next = Vec::new();
        for w in &last {
            for &l in letters {
                let mut v = vec![l];
                v.extend_from_slice(w);
                next.push(v);
            }
        }
        // Sort each length so that words read left to right in letters' order.
        next.sort_by_key(|w: &Vec<Letter>| {
            w.iter()
                .map(|l| if *l == Letter::F { '0' } else { '1' })
                .collect::<String>()
        });
        out.extend(next.iter().cloned());
        last = next;
    }
    out
}

fn report_words(kind: Parametrization, autonomous: bool) -> Vec<Vec<Letter>> {
    use Letter::{F, G};
    let max = match kind {
        Parametrization::Linear => 3,
        Parametrization::Physical { .. } => 4,
    };
    if autonomous {
        return (0..=max).map(|k| vec![F; k]).collect();
    }
    let mut w = vec![vec![], vec![F], vec![F, F], vec![G, F], vec![F, F, F]];
    if max == 4 {
        w.push(vec![F, F, F, F]);
        w.push(vec![G, F, F, F]);
    }
    w
}

/// Singular values (decreasing), rank and orthonormal kernel basis of `m` (`· × n`).
/// The SVD is capped ([`crate::domain::SVD_MAX_ITERATIONS`]); a non-finite matrix or one
/// it cannot decompose is an error, never a hang.
fn rank_and_kernel(
    m: &DMatrix<f64>,
    tol: f64,
) -> Result<(Vec<f64>, usize, DMatrix<f64>), IdentError> {
    if m.iter().any(|v| !v.is_finite()) {
        return Err(IdentError::InvalidInput {
            argument: "xi",
            reason: "the Lie derivatives overflow at this point".into(),
        });
    }
    let n = m.ncols();
    // Pad to at least n rows so that the SVD yields a full set of right singular vectors.
    let rows = m.nrows().max(n);
    let mut a = DMatrix::zeros(rows, n);
    a.view_mut((0, 0), (m.nrows(), n)).copy_from(m);
    let max = crate::domain::SVD_MAX_ITERATIONS;
    let svd = a
        .try_svd(false, true, f64::EPSILON, max)
        .ok_or_else(|| IdentError::Solver {
            status: "the SVD did not converge".into(),
            iterations: max as u32,
        })?;
    let vt = svd.v_t.expect("v_t requested");
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| svd.singular_values[j].total_cmp(&svd.singular_values[i]));
    let sv: Vec<f64> = order.iter().map(|&i| svd.singular_values[i]).collect();
    let smax = sv[0];
    let rank = sv.iter().filter(|&&s| s > tol * smax && s > 0.0).count();
    let mut kernel = DMatrix::zeros(n, n - rank);
    for (c, &i) in order[rank..].iter().enumerate() {
        let mut v: Vec<f64> = (0..n).map(|k| vt[(i, k)]).collect();
        // Deterministic sign: the largest component positive.
        let big = v
            .iter()
            .copied()
            .fold(0.0f64, |a, b| if b.abs() > a.abs() { b } else { a });
        if big < 0.0 {
            v.iter_mut().for_each(|x| *x = -*x);
        }
        for k in 0..n {
            kernel[(k, c)] = v[k];
        }
    }
    Ok((sv, rank, kernel))
}

/// The observability codistribution of the pendulum's augmented system at the point `xi`
/// (4 states for [`Parametrization::Linear`], 5 for [`Parametrization::Physical`]), its rank
/// and kernel, the report's minors, and the output-derivative matrix at the input `input`.
///
/// docs/model.md §9 at a generic point: linear rank 4 (locally observable); `τ = 0` rank 3 with kernel
/// `(ξ1, ξ2, 0, 0)`; physical rank 4 of 5 with kernel `(1/ξ2², −1/(ξ1ξ2), 1, 0, 0)`.
///
/// ```
/// use rpr3_core::ident::{Parametrization, PendulumInput, pendulum_observability};
/// use rpr3_core::ident::pendulum::ObservabilitySettings;
/// let xi = [0.35, 4.905, 0.4, 1.2];
/// let o = pendulum_observability(&xi, Parametrization::Linear, &PendulumInput::default(), &ObservabilitySettings::default()).unwrap();
/// assert_eq!(o.rank, 4);
/// let d = o.minors.unwrap();                                    // det D11 = −cos ξ3/ξ1³
/// assert!((d[0] + 0.4f64.cos() / 0.35f64.powi(3)).abs() < 1e-12 && d[1].abs() < 1e-12);
/// let free = ObservabilitySettings { autonomous: true, ..Default::default() };
/// let o = pendulum_observability(&xi, Parametrization::Linear, &PendulumInput::default(), &free).unwrap();
/// assert_eq!(o.rank, 3);                                        // kernel ∝ (ξ1, ξ2, 0, 0)
/// let k = o.kernel.column(0);
/// assert!((k[1] / k[0] - 4.905 / 0.35).abs() < 1e-9 && k[2].abs() < 1e-12);
/// ```
pub fn pendulum_observability(
    xi: &[f64],
    parametrization: Parametrization,
    input: &PendulumInput,
    settings: &ObservabilitySettings,
) -> Result<Observability, IdentError> {
    let sys = Augmented {
        kind: parametrization,
    };
    let n = sys.n();
    if xi.len() != n {
        return Err(IdentError::InvalidInput {
            argument: "xi",
            reason: format!(
                "must have {n} components for this parametrisation, got {}",
                xi.len()
            ),
        });
    }
    check_finite_slice("xi", xi)?;
    check_finite_slice("tau", &[input.tau, input.tau_dot, input.tau_ddot])?;
    if !(settings.tolerance.is_finite() && settings.tolerance > 0.0 && settings.tolerance < 1.0) {
        return Err(IdentError::InvalidInput {
            argument: "tolerance",
            reason: format!("must be in (0, 1), got {}", settings.tolerance),
        });
    }
    match parametrization {
        Parametrization::Linear if xi[0] == 0.0 => {
            return Err(IdentError::InvalidInput {
                argument: "xi",
                reason: "xi[0] = π1 must be nonzero".into(),
            });
        }
        Parametrization::Physical { gravity } => {
            check_finite_slice("gravity", &[gravity])?;
            if xi[0] * xi[1] * xi[1] + xi[2] == 0.0 {
                return Err(IdentError::InvalidInput {
                    argument: "xi",
                    reason: "m·d² + I_z1 must be nonzero".into(),
                });
            }
        }
        _ => {}
    }
    if let Some(k) = settings.order {
        if k > 6 {
            return Err(IdentError::InvalidInput {
                argument: "order",
                reason: format!("must be <= 6, got {k}"),
            });
        }
    }
    let field = |l: Letter, x: &[Nested]| {
        let (f, g) = sys.fields(x);
        if l == Letter::F { f } else { g }
    };
    let words = match settings.order {
        None => report_words(parametrization, settings.autonomous),
        Some(k) => all_words(
            if settings.autonomous {
                &[Letter::F]
            } else {
                &[Letter::F, Letter::G]
            },
            k,
        ),
    };
    let out = sys.output();
    let mut matrix = DMatrix::zeros(words.len(), n);
    for (r, w) in words.iter().enumerate() {
        for (c, v) in lie_gradient(w, out, xi, n, &field).into_iter().enumerate() {
            matrix[(r, c)] = v;
        }
    }
    if matrix.iter().any(|v| !v.is_finite()) {
        return Err(IdentError::InvalidInput {
            argument: "xi",
            reason: "the Lie derivatives overflow at this point".into(),
        });
    }
    let rows = words.iter().map(|w| label(w)).collect();
    let (singular_values, rank, kernel) = rank_and_kernel(&matrix, settings.tolerance)?;

    // Output derivatives along the input (τ, τ̇, τ̈) as a polynomial in time: the state is
    // extended by (u0, u1, u2) with u̇0 = u1, u̇1 = u2, u̇2 = 0 and drift F = f + g·u0.
    let (tau, tau_dot, tau_ddot) = if settings.autonomous {
        (0.0, 0.0, 0.0)
    } else {
        (input.tau, input.tau_dot, input.tau_ddot)
    };
    let mut p = xi.to_vec();
    p.extend_from_slice(&[tau, tau_dot, tau_ddot]);
    let extended = |_l: Letter, x: &[Nested]| {
        let (f, g) = sys.fields(&x[..n]);
        let mut v: Vec<Nested> = f.iter().zip(&g).map(|(a, b)| a + &(b * &x[n])).collect();
        v.push(x[n + 1].clone());
        v.push(x[n + 2].clone());
        v.push(Nested::constant(0.0, x[0].depth()));
        v
    };
    let mut input_matrix = DMatrix::zeros(n, n);
    for k in 0..n {
        let word = vec![Letter::F; k];
        for (c, v) in lie_gradient(&word, out, &p, n, &extended)
            .into_iter()
            .enumerate()
        {
            input_matrix[(k, c)] = v;
        }
    }
    let (input_singular_values, input_rank, input_kernel) =
        rank_and_kernel(&input_matrix, settings.tolerance)?;

    let minors = match parametrization {
        Parametrization::Linear => {
            let rep = report_words(parametrization, false);
            let g: Vec<Vec<f64>> = rep
                .iter()
                .map(|w| lie_gradient(w, out, xi, n, &field))
                .collect();
            let det = |r: [usize; 4]| DMatrix::from_fn(4, 4, |i, j| g[r[i]][j]).determinant();
            Some([det([0, 1, 2, 3]), det([0, 1, 2, 4]), det([0, 1, 3, 4])])
        }
        Parametrization::Physical { .. } => None,
    };
    Ok(Observability {
        matrix,
        rows,
        singular_values,
        rank,
        kernel,
        input_matrix,
        input_singular_values,
        input_rank,
        input_kernel,
        minors,
        tolerance: settings.tolerance,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    use std::f64::consts::FRAC_PI_2;

    fn obs(
        xi: &[f64],
        kind: Parametrization,
        autonomous: bool,
        order: Option<usize>,
    ) -> Observability {
        let s = ObservabilitySettings {
            autonomous,
            order,
            ..Default::default()
        };
        pendulum_observability(xi, kind, &PendulumInput::default(), &s).unwrap()
    }

    /// The report's eq. 5.6 matrix, written out.
    fn report_do(x: &[f64]) -> DMatrix<f64> {
        let (x1, x2, x3, x4) = (x[0], x[1], x[2], x[3]);
        let (s, c) = x3.sin_cos();
        DMatrix::from_row_slice(
            5,
            4,
            &[
                0.0,
                0.0,
                1.0,
                0.0,
                0.0,
                0.0,
                0.0,
                1.0,
                x2 * c / (x1 * x1),
                -c / x1,
                x2 * s / x1,
                0.0,
                -1.0 / (x1 * x1),
                0.0,
                0.0,
                0.0,
                -x4 * x2 * s / (x1 * x1),
                x4 * s / x1,
                x4 * x2 * c / x1,
                x2 * s / x1,
            ],
        )
    }

    fn in_span(k: &DMatrix<f64>, v: &[f64]) -> bool {
        let v = nalgebra::DVector::from_column_slice(v).normalize();
        let proj = k * (k.transpose() * &v);
        (proj - v).norm() < 1e-9
    }

    #[test]
    fn linear_codistribution_matches_the_report() {
        for xi in [
            [0.35, 4.905, 0.4, 1.2],
            [2.0, -1.0, 2.5, -0.3],
            [0.7, 3.0, -1.1, 4.0],
        ] {
            let o = obs(&xi, Parametrization::Linear, false, None);
            assert_eq!(o.rows, ["dh", "dLfh", "dLf2h", "dLgLfh", "dLf3h"]);
            assert!((&o.matrix - report_do(&xi)).norm() < 1e-12 * report_do(&xi).norm());
            assert_eq!(o.rank, 4);
            let (x1, x3, x4) = (xi[0], xi[2], xi[3]);
            let d = o.minors.unwrap();
            assert!((d[0] + x3.cos() / x1.powi(3)).abs() < 1e-12 * (1.0 + d[0].abs())); // det D11
            assert!(d[1].abs() < 1e-12); // det D21 ≡ 0
            assert!((d[2] + x4 * x3.sin() / x1.powi(3)).abs() < 1e-12 * (1.0 + d[2].abs())); // det D31
            // Output derivatives at (τ, τ̇): det = τ·D31 + τ̇·D11.
            for (tau, taud) in [(1.0, 0.0), (0.3, -2.0), (0.0, 1.5)] {
                let s = ObservabilitySettings::default();
                let u = PendulumInput {
                    tau,
                    tau_dot: taud,
                    tau_ddot: 0.0,
                };
                let o = pendulum_observability(&xi, Parametrization::Linear, &u, &s).unwrap();
                let det = o.input_matrix.determinant();
                assert!(
                    (det - (tau * d[2] + taud * d[0])).abs() < 1e-11 * (1.0 + det.abs()),
                    "{det}"
                );
            }
        }
    }

    #[test]
    fn special_points() {
        // ξ3 = 90° alone, ξ4 = 0 alone: still rank 4 (one of D11, D31 is nonzero).
        assert_eq!(
            obs(
                &[0.35, 4.905, FRAC_PI_2, 1.2],
                Parametrization::Linear,
                false,
                None
            )
            .rank,
            4
        );
        assert_eq!(
            obs(
                &[0.35, 4.905, 0.4, 0.0],
                Parametrization::Linear,
                false,
                None
            )
            .rank,
            4
        );
        // Both: rank 3, π2 unobservable (the gravity term vanishes there, at rest).
        let o = obs(
            &[0.35, 4.905, FRAC_PI_2, 0.0],
            Parametrization::Linear,
            false,
            None,
        );
        assert_eq!(o.rank, 3);
        assert!(in_span(&o.kernel, &[0.0, 1.0, 0.0, 0.0]));
        // The next order (dL_f⁴h, dL_gL_f³h) restores rank 4 there.
        let o4 = obs(
            &[0.35, 4.905, FRAC_PI_2, 0.0],
            Parametrization::Linear,
            false,
            Some(4),
        );
        assert_eq!((o4.matrix.nrows(), o4.rank), (31, 4));
        // The autonomous pendulum at that equilibrium reveals no parameter at any order.
        let a = obs(
            &[0.35, 4.905, FRAC_PI_2, 0.0],
            Parametrization::Linear,
            true,
            Some(6),
        );
        assert_eq!(a.rank, 2);
        assert!(
            in_span(&a.kernel, &[1.0, 0.0, 0.0, 0.0]) && in_span(&a.kernel, &[0.0, 1.0, 0.0, 0.0])
        );
    }

    #[test]
    fn autonomous_kernel_is_the_scaling_of_the_parameters() {
        for xi in [
            [0.35, 4.905, 0.4, 1.2],
            [2.0, -1.0, 2.5, -0.3],
            [0.35, 4.905, 0.4, 0.0],
        ] {
            for order in [None, Some(5)] {
                let o = obs(&xi, Parametrization::Linear, true, order);
                assert_eq!(o.rank, 3);
                assert!(
                    in_span(&o.kernel, &[xi[0], xi[1], 0.0, 0.0]),
                    "{}",
                    o.kernel
                );
            }
        }
        let o = obs(
            &[0.35, 4.905, 0.4, 1.2],
            Parametrization::Linear,
            true,
            None,
        );
        assert_eq!(o.rows, ["dh", "dLfh", "dLf2h", "dLf3h"]);
        assert_eq!(o.input_rank, 3);
    }

    #[test]
    fn physical_parameters_have_a_one_dimensional_kernel() {
        for xi in [
            [1.0, 0.5, 0.1, 0.4, 1.2],
            [2.0, 0.3, 0.05, -1.0, 0.7],
            [1.0, 0.5, 0.1, FRAC_PI_2, 0.0],
        ] {
            let o = obs(
                &xi,
                Parametrization::Physical { gravity: 9.81 },
                false,
                None,
            );
            assert_eq!(
                o.rows,
                ["dh", "dLfh", "dLf2h", "dLgLfh", "dLf3h", "dLf4h", "dLgLf3h"]
            );
            assert_eq!(o.rank, 4, "{:?}", o.singular_values);
            let (m, d) = (xi[0], xi[1]);
            assert!(in_span(
                &o.kernel,
                &[1.0 / (d * d), -1.0 / (m * d), 1.0, 0.0, 0.0]
            ));
        }
        // The report's Δ4 expressions: L_f⁴h = k·c·ξ5² − k²·c·s and L_gL_f³h = k·s/J with
        // k = g·ξ1·ξ2/J, J = ξ1ξ2² + ξ3 — their gradients by central differences.
        let g = 9.81;
        let f4 = |x: &[f64]| {
            let j = x[0] * x[1] * x[1] + x[2];
            let k = g * x[0] * x[1] / j;
            k * x[3].cos() * x[4] * x[4] - k * k * x[3].cos() * x[3].sin()
        };
        let gf3 = |x: &[f64]| {
            let j = x[0] * x[1] * x[1] + x[2];
            g * x[0] * x[1] / (j * j) * x[3].sin()
        };
        let xi = [1.3, 0.4, 0.2, 0.7, -0.9];
        let o = obs(&xi, Parametrization::Physical { gravity: g }, false, None);
        for (row, f) in [(5usize, &f4 as &dyn Fn(&[f64]) -> f64), (6, &gf3)] {
            for c in 0..5 {
                let h = 1e-6;
                let (mut a, mut b) = (xi, xi);
                a[c] += h;
                b[c] -= h;
                let fd = (f(&a) - f(&b)) / (2.0 * h);
                assert!(
                    (o.matrix[(row, c)] - fd).abs() < 1e-6 * (1.0 + fd.abs()),
                    "row {row} col {c}: {} vs {fd}",
                    o.matrix[(row, c)]
                );
            }
        }
        // With τ ≡ 0 the ratio is all that shows: rank 3 of 5.
        assert_eq!(
            obs(&xi, Parametrization::Physical { gravity: g }, true, None).rank,
            3
        );
    }

    #[test]
    fn observability_rejects_bad_input() {
        let s = ObservabilitySettings::default();
        let u = PendulumInput::default();
        let bad = |xi: &[f64], kind, s: &ObservabilitySettings, u: &PendulumInput| {
            pendulum_observability(xi, kind, u, s).unwrap_err()
        };
        assert!(matches!(
            bad(&[1.0, 2.0, 3.0], Parametrization::Linear, &s, &u),
            IdentError::InvalidInput { argument: "xi", .. }
        ));
        assert!(matches!(
            bad(&[0.0, 2.0, 3.0, 1.0], Parametrization::Linear, &s, &u),
            IdentError::InvalidInput { argument: "xi", .. }
        ));
        assert!(matches!(
            bad(&[1e-300, 2.0, 3.0, 1.0], Parametrization::Linear, &s, &u),
            IdentError::InvalidInput { argument: "xi", .. }
        ));
        assert!(matches!(
            bad(&[1.0, f64::NAN, 3.0, 1.0], Parametrization::Linear, &s, &u),
            IdentError::InvalidInput { argument: "xi", .. }
        ));
        assert!(matches!(
            bad(
                &[1.0, 0.0, 0.0, 1.0, 1.0],
                Parametrization::Physical { gravity: 9.81 },
                &s,
                &u
            ),
            IdentError::InvalidInput { argument: "xi", .. }
        ));
        let t = ObservabilitySettings {
            tolerance: 0.0,
            ..s
        };
        assert!(matches!(
            bad(&[1.0, 2.0, 3.0, 1.0], Parametrization::Linear, &t, &u),
            IdentError::InvalidInput {
                argument: "tolerance",
                ..
            }
        ));
        let o = ObservabilitySettings {
            order: Some(7),
            ..s
        };
        assert!(matches!(
            bad(&[1.0, 2.0, 3.0, 1.0], Parametrization::Linear, &o, &u),
            IdentError::InvalidInput {
                argument: "order",
                ..
            }
        ));
        let nu = PendulumInput {
            tau: f64::INFINITY,
            ..u
        };
        assert!(matches!(
            bad(&[1.0, 2.0, 3.0, 1.0], Parametrization::Linear, &s, &nu),
            IdentError::InvalidInput {
                argument: "tau",
                ..
            }
        ));
    }
}
