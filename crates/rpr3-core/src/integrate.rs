//! Time integration: fixed-step classical Runge–Kutta (RK4) and the adaptive embedded
//! Dormand–Prince 5(4) pair with error control, on fixed-size state vectors (no allocation).

use nalgebra::SVector;

/// Settings of the adaptive Dormand–Prince 5(4) integrator.
///
/// ```
/// let s = rpr3_core::integrate::AdaptiveSettings::default();
/// assert_eq!((s.rtol, s.atol, s.h_min, s.max_steps), (1e-9, 1e-12, 1e-12, 1_000_000));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveSettings {
    /// Relative tolerance of the local error (default `1e-9`).
    pub rtol: f64,
    /// Absolute tolerance of the local error (default `1e-12`).
    pub atol: f64,
    /// Smallest step before giving up (default `1e-12`).
    pub h_min: f64,
    /// Largest number of steps (accepted and rejected) in one call (default 10⁶).
    pub max_steps: usize,
}

impl Default for AdaptiveSettings {
    fn default() -> Self {
        Self {
            rtol: 1e-9,
            atol: 1e-12,
            h_min: 1e-12,
            max_steps: 1_000_000,
        }
    }
}

/// A failure of an integrator.
#[derive(Debug, Clone, PartialEq)]
pub enum IntegrationError<E> {
    /// The right-hand side failed.
    Rhs(E),
    /// The error control drove the step below `h_min`.
    StepTooSmall {
        /// Where.
        t: f64,
        /// The step it asked for.
        h: f64,
    },
    /// More than `max_steps` steps.
    TooManySteps {
        /// Where.
        t: f64,
    },
}

/// Step counters of the adaptive integrator.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AdaptiveStats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
}

/// The right-hand side `ẏ = f(t, y)` the integrators evaluate: every closure
/// `FnMut(f64, &SVector<f64, N>) -> Result<SVector<f64, N>, E>` is one.
///
/// A type of its own whose [`Self::eval`] is `#[inline(always)]` has its evaluations
/// inlined into the step, where a closure the compiler keeps out of line returns each
/// derivative through memory (written element by element, read back as pairs: a stall on
/// the chain of stages, measured in `BENCHMARKS.md`).
///
/// ```
/// use nalgebra::SVector;
/// use rpr3_core::integrate::{Rhs, rk4_step};
/// struct Decay(f64);
/// impl Rhs<1> for Decay {
///     type Error = ();
///     #[inline(always)]
///     fn eval(&mut self, _t: f64, y: &SVector<f64, 1>) -> Result<SVector<f64, 1>, ()> {
///         Ok(-self.0 * y)
///     }
/// }
/// let (mut f, y0) = (Decay(2.0), SVector::<f64, 1>::new(1.0));
/// let k1 = f.eval(0.0, &y0)?;
/// let y = rk4_step(&mut f, 0.0, &y0, 1e-3, &k1)?;
/// assert!((y[0] - (-2e-3f64).exp()).abs() < 1e-15);
/// # Ok::<(), ()>(())
/// ```
pub trait Rhs<const N: usize> {
    /// Why an evaluation failed.
    type Error;
    /// `f(t, y)`.
    fn eval(&mut self, t: f64, y: &SVector<f64, N>) -> Result<SVector<f64, N>, Self::Error>;
}

impl<const N: usize, E, F> Rhs<N> for F
where
    F: FnMut(f64, &SVector<f64, N>) -> Result<SVector<f64, N>, E>,
{
    type Error = E;
    #[inline(always)]
    fn eval(&mut self, t: f64, y: &SVector<f64, N>) -> Result<SVector<f64, N>, E> {
        self(t, y)
    }
}

/// One classical RK4 step from `(t, y)` with step `h`, given `k1 = f(t, y)` (callers that
/// already evaluated it, e.g. to record the state's derivative, pass it in).
#[inline]
pub fn rk4_step<const N: usize, E>(
    f: &mut impl Rhs<N, Error = E>,
    t: f64,
    y: &SVector<f64, N>,
    h: f64,
    k1: &SVector<f64, N>,
) -> Result<SVector<f64, N>, E> {
    let k2 = f.eval(t + 0.5 * h, &(y + 0.5 * h * k1))?;
    let k3 = f.eval(t + 0.5 * h, &(y + 0.5 * h * k2))?;
    let k4 = f.eval(t + h, &(y + h * k3))?;
    Ok(y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4))
}

// Dormand–Prince 5(4) tableau.
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    // First same as last: the last stage is taken at the fifth-order solution.
    [B5[0], B5[1], B5[2], B5[3], B5[4], B5[5]],
];
const B5: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];
const B4: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];

/// Advance from `(t0, y0)` to exactly `t1` with Dormand–Prince 5(4) and error control
/// (`err = max_i |e_i| / (atol + rtol·max(|y_i|, |ŷ_i|))`, steps scaled by
/// `0.9·err^(−1/5)` within `[0.2, 5]`). `h` is the first trial step and returns the next
/// suggested one; `k1 = f(t0, y0)`.
#[allow(clippy::too_many_arguments)]
pub fn dopri5_advance<const N: usize, E>(
    f: &mut impl Rhs<N, Error = E>,
    t0: f64,
    y0: &SVector<f64, N>,
    t1: f64,
    k1: &SVector<f64, N>,
    h: &mut f64,
    settings: &AdaptiveSettings,
    stats: &mut AdaptiveStats,
) -> Result<SVector<f64, N>, IntegrationError<E>> {
    let mut t = t0;
    let mut y = *y0;
    let mut k0 = *k1;
    let mut steps = 0usize;
    while t < t1 {
        let last = *h >= t1 - t;
        let step = if last { t1 - t } else { *h };
        let mut k = [SVector::<f64, N>::zeros(); 7];
        k[0] = k0;
        for s in 1..7 {
            let mut ys = y;
            for (j, kj) in k.iter().enumerate().take(s) {
                if A[s][j] != 0.0 {
                    ys += (step * A[s][j]) * kj;
                }
            }
            k[s] = f
                .eval(t + C[s] * step, &ys)
                .map_err(IntegrationError::Rhs)?;
        }
        let mut y5 = y;
        let mut y4 = y;
        for s in 0..7 {
            y5 += (step * B5[s]) * k[s];
            y4 += (step * B4[s]) * k[s];
        }
        let mut err: f64 = 0.0;
        for i in 0..N {
            let sc = settings.atol + settings.rtol * y[i].abs().max(y5[i].abs());
            err = err.max((y5[i] - y4[i]).abs() / sc);
        }
        steps += 1;
        if steps > settings.max_steps {
            return Err(IntegrationError::TooManySteps { t });
        }
        let factor = if err == 0.0 {
            5.0
        } else {
            (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
        };
        if err <= 1.0 && err.is_finite() {
            t = if last { t1 } else { t + step };
            y = y5;
            k0 = k[6]; // FSAL
            stats.accepted += 1;
            if !last || factor < 1.0 {
                *h = step * factor;
            }
        } else {
            stats.rejected += 1;
            *h = step
                * if err.is_finite() {
                    factor.min(1.0)
                } else {
                    0.2
                };
            if *h < settings.h_min {
                return Err(IntegrationError::StepTooSmall { t, h: *h });
            }
        }
    }
    Ok(y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    // Harmonic oscillator y'' = −y: exact solution (cos t, −sin t).
    fn osc(_t: f64, y: &Vector2<f64>) -> Result<Vector2<f64>, ()> {
        Ok(Vector2::new(y[1], -y[0]))
    }

    #[test]
    fn rk4_is_fourth_order() {
        let err = |h: f64| {
            let mut y = Vector2::new(1.0, 0.0);
            let n = (1.0 / h).round() as usize;
            for k in 0..n {
                let t = k as f64 * h;
                let k1 = osc(t, &y).unwrap();
                y = rk4_step(&mut osc, t, &y, h, &k1).unwrap();
            }
            (y - Vector2::new(1f64.cos(), -1f64.sin())).norm()
        };
        let ratio = err(0.02) / err(0.01);
        assert!((ratio - 16.0).abs() < 1.0, "{ratio}");
    }

    #[test]
    fn dopri5_meets_its_tolerance() {
        let y0 = Vector2::new(1.0, 0.0);
        let s = AdaptiveSettings {
            rtol: 1e-10,
            atol: 1e-12,
            ..Default::default()
        };
        let mut h = 1e-3;
        let mut stats = AdaptiveStats::default();
        let k1 = osc(0.0, &y0).unwrap();
        let y = dopri5_advance(&mut osc, 0.0, &y0, 10.0, &k1, &mut h, &s, &mut stats).unwrap();
        assert!((y - Vector2::new(10f64.cos(), -10f64.sin())).norm() < 1e-8);
        assert!(stats.accepted > 10 && stats.accepted < 2000, "{stats:?}");
    }
}
