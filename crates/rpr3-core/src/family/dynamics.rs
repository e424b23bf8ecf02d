//! The dynamics of a member of the family in minimal coordinates (docs/model.md §12):
//! `M(x) ẍ + h(x, ẋ) = Jᵀ τ`, `τ` on the actuated joints (an RPR leg's force, an RRR leg's
//! torque, a PRR leg's slider force), `J = ∂q/∂x` the actuated Jacobian.
//!
//! `M = B_E + Σ_i M_i` and `h = Σ_i h_i − Q_E`: the platform's `B_E = diag(m_E, m_E, I_E)`
//! (its mass at the platform frame's origin) and `Q_E` (gravity and the wrench), and each
//! leg's two bodies and three joints from the leg kernel ([`crate::leg::LegInertia`], its
//! module says how). For an all-RPR member with the 3-RPR's parameters this is the 3-RPR's
//! [`crate::Robot::minimal_dynamics`] (`tests/family_dynamics.rs` checks it), and for every
//! member [`Mechanism::forward_dynamics_kkt`] is the independent route through the loop
//! closure in absolute coordinates.

use super::Mechanism;
use crate::domain::check_result;
use crate::dynamics::solve_spd3;
use crate::error::{KinematicsError, ModelError};
use crate::kinematics::{SINGULAR_MEASURE, check_finite};
use crate::leg::{Leg, LegInertia, LegKind, LegPoint, LinkInertia, leg_dynamics};
use crate::math::{Mat3, Pose, Vec2, Vec3, sin_cos};
use crate::robot::{LegParameters, PlatformParameters, Robot};

/// A member's mass properties, friction and gravity.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MechanismInertia {
    /// The platform's mass (at its frame's origin) and rotational inertia about it.
    pub platform: PlatformParameters,
    /// Each leg's bodies and joint friction.
    pub legs: [LegInertia; 3],
    /// Gravity in the base plane (`(0, 0)`: a horizontal mechanism).
    pub gravity: Vec2,
}

impl MechanismInertia {
    /// The library's defaults: the 3-RPR's platform ([`PlatformParameters::default`]), each
    /// leg [`Self::leg_default`] for its kind, no gravity.
    pub fn default_for(legs: &[Leg; 3]) -> Self {
        Self {
            platform: PlatformParameters::default(),
            legs: legs.map(|l| Self::leg_default(&l.kind)),
            gravity: Vec2::zeros(),
        }
    }

    /// The library's default for a leg of `kind`: an RPR leg the 3-RPR's default cylinder and
    /// piston ([`LegParameters::default`], [`Self::rpr_leg`]); an RRR leg two uniform bars of
    /// mass 1 of its link lengths; a PRR leg a slider of mass 1 and a uniform distal bar of
    /// mass 1. No friction.
    pub fn leg_default(kind: &LegKind) -> LegInertia {
        match *kind {
            LegKind::Rpr => Self::rpr_leg(&LegParameters::default()),
            LegKind::Rrr {
                proximal_length,
                distal_length,
            } => LegInertia {
                proximal: LinkInertia::bar(1.0, proximal_length),
                distal: LinkInertia::bar(1.0, distal_length),
                ..LegInertia::default()
            },
            LegKind::Prr { distal_length, .. } => LegInertia {
                proximal: LinkInertia {
                    mass: 1.0,
                    com: 0.0,
                    inertia: 0.0,
                },
                distal: LinkInertia::bar(1.0, distal_length),
                ..LegInertia::default()
            },
        }
    }

    /// An RPR leg with the 3-RPR's slender cylinder and piston (docs/model.md §7): the
    /// cylinder a bar of `d1`, `m1` from the base joint, the piston a bar of `d2`, `m2` ending
    /// at the platform joint. No friction.
    pub fn rpr_leg(p: &LegParameters) -> LegInertia {
        LegInertia {
            proximal: LinkInertia::bar(p.cylinder_mass, p.cylinder_length),
            distal: LinkInertia::bar(p.piston_mass, p.piston_length),
            ..LegInertia::default()
        }
    }

    /// The 3-RPR `robot`'s: its platform, its legs' cylinders and pistons
    /// ([`Self::rpr_leg`]), its friction (`actuated`, `base_joint`, `platform_joint`) and
    /// gravity.
    pub fn of_robot(robot: &Robot) -> Self {
        let d = robot.damping();
        Self {
            platform: *robot.platform_inertia(),
            legs: std::array::from_fn(|i| LegInertia {
                actuator_damping: d.actuated[i],
                passive_damping: d.base_joint[i],
                platform_damping: d.platform_joint[i],
                ..Self::rpr_leg(&robot.legs()[i])
            }),
            gravity: *robot.gravity(),
        }
    }

    /// Check every number: finite and within [`crate::domain`], the platform's mass and
    /// inertia positive (so that `M(x)` is positive definite), the legs' [`LegInertia::check`].
    pub fn check(&self) -> Result<(), ModelError> {
        crate::domain::model_positive(|| "platform.mass".into(), self.platform.mass)?;
        crate::domain::model_positive(|| "platform.inertia".into(), self.platform.inertia)?;
        crate::domain::model_finite(|| "gravity.x".into(), self.gravity.x)?;
        crate::domain::model_finite(|| "gravity.y".into(), self.gravity.y)?;
        for (i, l) in self.legs.iter().enumerate() {
            l.check(i)?;
        }
        Ok(())
    }
}

/// Everything the minimal form computes at one state: `M(x)·ẍ + h(x, ẋ) = Jᵀ·τ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FamilyDynamics {
    /// `M(x)`, symmetric positive definite.
    pub mass: Mat3,
    /// `h(x, ẋ)`: the velocity terms minus gravity, friction and the wrench.
    pub bias: Vec3,
    /// `J(x) = ∂q/∂x`.
    pub jacobian: Mat3,
    /// The actuated rates `q̇ = J ẋ`.
    pub actuated_rates: Vec3,
    /// The links' angular rates `ψ̇_i` (the direction of each leg's link `e_i = C_i − D_i`).
    pub link_rates: Vec3,
    /// The kinetic energy `½ ẋᵀ M ẋ` (summed body by body).
    pub kinetic_energy: f64,
    /// The potential energy in gravity, `−Σ m g·p` over the platform and the legs' bodies.
    pub potential_energy: f64,
    /// The power the joints' friction dissipates, `Σ c_j ω_j²`.
    pub dissipation: f64,
}

impl Mechanism {
    /// The mass properties, friction and gravity.
    #[inline]
    pub fn inertia(&self) -> &MechanismInertia {
        &self.inertia
    }

    /// This member with mass properties, friction and gravity `inertia` (checked:
    /// [`MechanismInertia::check`]).
    pub fn with_inertia(mut self, inertia: MechanismInertia) -> Result<Self, ModelError> {
        inertia.check()?;
        self.inertia = inertia;
        Ok(self)
    }

    /// The minimal form at `(pose, velocity)` with the platform wrench `wrench` (its force
    /// and its torque about the platform frame's origin), at the legs' working modes.
    ///
    /// Errors: as [`Self::inverse_kinematics`] for the pose, [`KinematicsError::NonFinite`]
    /// or [`KinematicsError::OutOfDomain`] naming `velocity` or `wrench`,
    /// [`KinematicsError::LegSingular`] where a leg is type-1 singular (its rates are
    /// undefined there).
    pub fn minimal_dynamics(
        &self,
        pose: &Pose,
        velocity: &Vec3,
        wrench: &Vec3,
    ) -> Result<FamilyDynamics, KinematicsError> {
        check_finite("velocity", velocity)?;
        check_finite("wrench", wrench)?;
        // The legs' points without the RRR angles' values (the elbows are what the bodies need).
        let p = self.points_with::<false>(pose, self.legs.map(|l| l.working_mode))?;
        self.dynamics_at(&p, pose, velocity, wrench)
    }

    /// [`Self::minimal_dynamics`] from the legs' points at `pose` (`velocity`, `wrench`
    /// checked by the caller).
    pub(crate) fn dynamics_at(
        &self,
        p: &[LegPoint; 3],
        pose: &Pose,
        velocity: &Vec3,
        wrench: &Vec3,
    ) -> Result<FamilyDynamics, KinematicsError> {
        let (_, j) = super::jacobian_of(p)?;
        let sc = sin_cos(pose[2]);
        let pe = &self.inertia.platform;
        let g = self.inertia.gravity;
        let md = Vec3::new(pe.mass, pe.mass, pe.inertia);
        let mut out = FamilyDynamics {
            mass: Mat3::from_diagonal(&md),
            bias: -*wrench - Vec3::new(pe.mass * g.x, pe.mass * g.y, 0.0),
            jacobian: j,
            actuated_rates: Vec3::zeros(),
            link_rates: Vec3::zeros(),
            kinetic_energy: 0.5 * velocity.dot(&md.component_mul(velocity)),
            potential_energy: -pe.mass * (g.x * pose[0] + g.y * pose[1]),
            dissipation: 0.0,
        };
        for i in 0..3 {
            let leg = &self.legs[i];
            let (_, r) = crate::leg::platform_joint(pose, sc, &leg.platform);
            let row = j.row(i).transpose();
            let d = leg_dynamics(leg, &self.inertia.legs[i], &g, &p[i], &r, &row, velocity);
            out.mass += d.mass;
            out.bias += d.bias;
            out.kinetic_energy += d.kinetic;
            out.potential_energy += d.potential;
            out.dissipation += d.dissipation;
            out.actuated_rates[i] = d.rates[0];
            out.link_rates[i] = d.rates[1];
        }
        check_result("dynamics", out.mass.iter().chain(out.bias.iter()))?;
        Ok(out)
    }

    /// The mass matrix `M(x)` at `pose` (positive definite; [`Self::minimal_dynamics`]'s
    /// errors).
    pub fn mass_matrix(&self, pose: &Pose) -> Result<Mat3, KinematicsError> {
        Ok(self
            .minimal_dynamics(pose, &Vec3::zeros(), &Vec3::zeros())?
            .mass)
    }

    /// Forward dynamics: `ẍ = M⁻¹(Jᵀτ − h)` for actuator efforts `force` (works through
    /// `det A = 0`; not through a type-1 singularity, where the minimal form's leg rates are
    /// undefined).
    ///
    /// ```
    /// use rpr3_core::family::Mechanism;
    /// use rpr3_core::{Pose, Vec3};
    /// let rrr = Mechanism::reference_rrr();
    /// let x = rrr.home_pose() + Pose::new(2.0, -1.0, 0.1);
    /// let acc = rrr.forward_dynamics(&x, &Vec3::zeros(), &Vec3::new(100.0, 0.0, 0.0), &Vec3::zeros())?;
    /// let kkt = rrr.forward_dynamics_kkt(&x, &Vec3::zeros(), &Vec3::new(100.0, 0.0, 0.0), &Vec3::zeros())?;
    /// assert!((acc - kkt).norm() <= 1e-10 * acc.norm());
    /// # Ok::<(), rpr3_core::KinematicsError>(())
    /// ```
    pub fn forward_dynamics(
        &self,
        pose: &Pose,
        velocity: &Vec3,
        force: &Vec3,
        wrench: &Vec3,
    ) -> Result<Vec3, KinematicsError> {
        check_finite("force", force)?;
        let d = self.minimal_dynamics(pose, velocity, wrench)?;
        self.accelerations(&d, force)
    }

    /// `ẍ = M⁻¹(Jᵀτ − h)` of computed dynamics `d` for efforts `force`.
    pub(crate) fn accelerations(
        &self,
        d: &FamilyDynamics,
        force: &Vec3,
    ) -> Result<Vec3, KinematicsError> {
        let m = &d.mass;
        let upper = [
            m[(0, 0)],
            m[(0, 1)],
            m[(0, 2)],
            m[(1, 1)],
            m[(1, 2)],
            m[(2, 2)],
        ];
        let acc = solve_spd3(&upper, &(d.jacobian.transpose() * force - d.bias)).ok_or(
            KinematicsError::NonFiniteResult {
                quantity: "mass matrix factor",
            },
        )?;
        check_result("acceleration", acc.iter())?;
        Ok(acc)
    }

    /// Inverse dynamics: the actuator efforts `τ = J⁻ᵀ(M ẍ + h)` for `(x, ẋ, ẍ)`. Needs `A`
    /// regular: [`KinematicsError::Singular`] where the type-2 measure
    /// ([`Self::type2_measure`]) is below [`SINGULAR_MEASURE`].
    pub fn inverse_dynamics(
        &self,
        pose: &Pose,
        velocity: &Vec3,
        acceleration: &Vec3,
        wrench: &Vec3,
    ) -> Result<Vec3, KinematicsError> {
        check_finite("acceleration", acceleration)?;
        let d = self.minimal_dynamics(pose, velocity, wrench)?;
        let measure = self.type2_measure(pose)?;
        let singular = KinematicsError::Singular {
            pose: [pose[0], pose[1], pose[2]],
            iteration: 0,
            measure,
            threshold: SINGULAR_MEASURE,
        };
        if !(measure >= SINGULAR_MEASURE) {
            return Err(singular);
        }
        let tau = d
            .jacobian
            .transpose()
            .lu()
            .solve(&(d.mass * acceleration + d.bias))
            .ok_or(singular)?;
        check_result("force", tau.iter())?;
        Ok(tau)
    }

    /// The kinetic energy at `(pose, velocity)`.
    pub fn kinetic_energy(&self, pose: &Pose, velocity: &Vec3) -> Result<f64, KinematicsError> {
        Ok(self
            .minimal_dynamics(pose, velocity, &Vec3::zeros())?
            .kinetic_energy)
    }

    /// The potential energy in gravity at `pose`.
    pub fn potential_energy(&self, pose: &Pose) -> Result<f64, KinematicsError> {
        Ok(self
            .minimal_dynamics(pose, &Vec3::zeros(), &Vec3::zeros())?
            .potential_energy)
    }

    /// The power the joints' friction dissipates at `(pose, velocity)`.
    pub fn dissipation(&self, pose: &Pose, velocity: &Vec3) -> Result<f64, KinematicsError> {
        Ok(self
            .minimal_dynamics(pose, velocity, &Vec3::zeros())?
            .dissipation)
    }
}
