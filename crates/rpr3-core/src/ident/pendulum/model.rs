//! The pendulum's model: its parameters `(π1, π2)`, the dynamics `τ = π1·θ̈ + π2·cos θ` and
//! their regressor.

use crate::ident::{IdentError, check_finite_slice, check_positive};

/// The pendulum's dynamic parameters `(π1, π2)`: `τ = π1·θ̈ + π2·cos θ`.
///
/// ```
/// use rpr3_core::ident::Pendulum;
/// let p = Pendulum::physical(1.0, 0.5, 0.1, 9.81).unwrap();   // m, d, I_z1, g
/// assert!((p.pi1() - 0.35).abs() < 1e-15 && (p.pi2() - 4.905).abs() < 1e-12);
/// assert!((p.torque(0.3, p.acceleration(0.3, 2.0)) - 2.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pendulum {
    pi1: f64,
    pi2: f64,
}

impl Pendulum {
    /// The standard gravity (m/s²) the physical parametrisation assumes unless told otherwise:
    /// the default `g` of [`Pendulum::physical`]'s callers (the Python bindings' `gravity=`)
    /// and of [`Parametrization::Physical`](super::Parametrization::Physical).
    ///
    /// ```
    /// use rpr3_core::ident::Pendulum;
    /// let p = Pendulum::physical(2.0, 0.5, 0.0, Pendulum::STANDARD_GRAVITY).unwrap();
    /// assert_eq!(p.pi2(), 2.0 * 9.81 * 0.5);
    /// ```
    pub const STANDARD_GRAVITY: f64 = 9.81;

    /// From the linear parameters: `π1 > 0` (the inertia about the joint), `π2` finite.
    pub fn new(pi1: f64, pi2: f64) -> Result<Self, IdentError> {
        check_positive("pi1", pi1)?;
        check_finite_slice("pi2", &[pi2])?;
        Ok(Self { pi1, pi2 })
    }

    /// From the physical parameters: mass `m > 0`, distance `d` of the centre of mass from the
    /// joint, inertia `I_z1 ≥ 0` about the centre of mass, gravity `g`:
    /// `π1 = m·d² + I_z1`, `π2 = m·g·d`.
    pub fn physical(
        mass: f64,
        distance: f64,
        inertia: f64,
        gravity: f64,
    ) -> Result<Self, IdentError> {
        check_positive("mass", mass)?;
        check_finite_slice("distance", &[distance])?;
        check_finite_slice("gravity", &[gravity])?;
        if !(inertia.is_finite() && inertia >= 0.0) {
            return Err(IdentError::InvalidInput {
                argument: "inertia",
                reason: format!("must be finite and >= 0, got {inertia}"),
            });
        }
        Self::new(
            mass * distance * distance + inertia,
            mass * gravity * distance,
        )
        .map_err(|_| IdentError::InvalidInput {
            argument: "distance",
            reason: "m·d² + I_z1 must be > 0".into(),
        })
    }

    /// `π1 = m·d² + I_z1`.
    pub fn pi1(&self) -> f64 {
        self.pi1
    }

    /// `π2 = m·g·d`.
    pub fn pi2(&self) -> f64 {
        self.pi2
    }

    /// Forward dynamics: `θ̈ = (τ − π2·cos θ)/π1`.
    #[inline]
    pub fn acceleration(&self, theta: f64, tau: f64) -> f64 {
        (tau - self.pi2 * theta.cos()) / self.pi1
    }

    /// Inverse dynamics: `τ = π1·θ̈ + π2·cos θ`.
    #[inline]
    pub fn torque(&self, theta: f64, theta_ddot: f64) -> f64 {
        self.pi1 * theta_ddot + self.pi2 * theta.cos()
    }

    /// The regressor `Y = [θ̈, cos θ]`: `τ = Y·(π1, π2)`.
    #[inline]
    pub fn regressor(theta: f64, theta_ddot: f64) -> [f64; 2] {
        [theta_ddot, theta.cos()]
    }
}
