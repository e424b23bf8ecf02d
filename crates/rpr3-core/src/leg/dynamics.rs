//! What one leg adds to the dynamics of a member of the family (docs/model.md §12): its two
//! bodies and its three joints, written once per kind.
//!
//! A leg moves with two coordinates: its actuated one `q_i` and the angle `ψ_i` of its link
//! `e_i = C_i − D_i` (the [kernel](super)'s notation). Both follow the platform:
//!
//! - `q̇_i = J_i ẋ` (the kernel's row) and `q̈_i = J_i ẍ + κ_q`, `κ_q = −c_i/B_ii`;
//! - `ψ̇_i = Ψ_i ẋ` with `Ψ_i = (perp(e)ᵀ [I | perp(r)] − (perp(e)·D') J_i) / |e|²` (so
//!   `ψ̇ = perp(e)·ė/|e|²`), and `ψ̈_i = Ψ_i ẍ + κ_ψ`,
//!   `κ_ψ = (perp(e)·ë₀ − 2 (e·ė) ψ̇) / |e|²`, `ë₀ = −φ̇² r − D' κ_q − D'' q̇²`.
//!
//! Its bodies (`w = e/|e|` along the link, `n = perp(w)`, `u` the RRR proximal link's unit
//! vector; each body's centre of mass at the offset its [`LinkInertia::com`] gives):
//!
//! | kind | proximal body | distal body |
//! |---|---|---|
//! | RPR | the cylinder: turns with `ψ` about `B`, centre `B + c₁ w` | the piston: centre `C − c₂ w = B + (q − c₂) w`, angle `ψ` |
//! | RRR | the proximal link: turns with `q = θ` about `B`, centre `B + c₁ u` | the distal link: centre `E + c₂ w`, angle `ψ` |
//! | PRR | the slider carriage: translates with `q = s`, centre `S` | the distal link: centre `S + c₂ w`, angle `ψ` |
//!
//! Each body's velocity `(v, ω)` is `S_q q̇ + S_ψ ψ̇` and its acceleration
//! `S_q q̈ + S_ψ ψ̈ + σ`; in the platform's terms `G = S_q J_i + S_ψ Ψ_i` and
//! `β = S_q κ_q + S_ψ κ_ψ + σ`, so by Kane's equations the leg adds `Σ Gᵀ M_b G` to `M(x)` and
//! `Σ Gᵀ (M_b β − (m g, 0))` to `h(x, ẋ)` (`M_b = diag(m, m, I)`). Its joints' viscous
//! friction adds `Σ c_j ω_j W_jᵀ` to `h`, `ω_j = W_j ẋ` each joint's relative rate: the
//! actuated joint (`q̇`), the other passive joint of the leg (RPR: the base revolute, `ψ̇`;
//! RRR: the elbow, `ψ̇ − q̇`; PRR: the slider's revolute, `ψ̇`), and the platform revolute
//! (`φ̇ − ψ̇`).

use super::{Leg, LegKind, LegPoint, velocity_product_of};
use crate::error::ModelError;
use crate::math::{Mat3, Vec2, Vec3, perp};

/// One rigid link's mass properties: its mass, where its centre of mass lies along it, and its
/// rotational inertia about the centre of mass.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct LinkInertia {
    /// Mass (≥ 0).
    pub mass: f64,
    /// The centre of mass's distance along the link from its reference joint: for a proximal
    /// link or an RPR cylinder from the base joint `B_i`; for an RRR or PRR distal link from
    /// the elbow or slider joint; for an RPR piston from the platform joint `C_i` back towards
    /// `B_i`. A PRR slider's is unused (it does not turn and its centre is the slider joint).
    pub com: f64,
    /// Rotational inertia about the centre of mass (≥ 0; unused for a PRR slider).
    pub inertia: f64,
}

impl LinkInertia {
    /// A slender uniform bar of `mass` and `length`: centre at `length/2`, inertia
    /// `mass·length²/12`.
    ///
    /// ```
    /// let b = rpr3_core::leg::LinkInertia::bar(2.0, 60.0);
    /// assert_eq!((b.com, b.inertia), (30.0, 600.0));
    /// ```
    pub fn bar(mass: f64, length: f64) -> Self {
        Self {
            mass,
            com: 0.5 * length,
            inertia: mass * length * length / 12.0,
        }
    }
}

/// A leg's mass properties and joint friction.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct LegInertia {
    /// The body that moves with the actuator: an RPR leg's cylinder, an RRR leg's proximal
    /// link, a PRR leg's slider carriage.
    pub proximal: LinkInertia,
    /// The body that reaches the platform joint: an RPR leg's piston, an RRR or PRR leg's
    /// distal link.
    pub distal: LinkInertia,
    /// Viscous friction of the actuated joint (force or torque per unit actuated rate).
    pub actuator_damping: f64,
    /// Viscous friction of the leg's other passive joint (torque per unit relative rate): an
    /// RPR leg's base revolute, an RRR leg's elbow, a PRR leg's slider revolute.
    pub passive_damping: f64,
    /// Viscous friction of the platform revolute (torque per unit relative rate `φ̇ − ψ̇`).
    pub platform_damping: f64,
}

impl LegInertia {
    /// Check every number: finite, within [`crate::domain`] (an inertia, a length squared,
    /// within its square), masses, inertias and friction `≥ 0`. `index` names the leg in errors (`legs[i].proximal.mass`).
    pub fn check(&self, index: usize) -> Result<(), ModelError> {
        let fields = [
            ("proximal.mass", self.proximal.mass, true),
            ("proximal.com", self.proximal.com, false),
            ("proximal.inertia", self.proximal.inertia, true),
            ("distal.mass", self.distal.mass, true),
            ("distal.com", self.distal.com, false),
            ("distal.inertia", self.distal.inertia, true),
            ("actuator_damping", self.actuator_damping, true),
            ("passive_damping", self.passive_damping, true),
            ("platform_damping", self.platform_damping, true),
        ];
        for (field, v, non_negative) in fields {
            let name = || format!("legs[{index}].{field}");
            if field.ends_with("inertia") {
                // A length squared: a bar's `m L²/12` within the domain of lengths.
                let limit = crate::domain::MAX_MAGNITUDE * crate::domain::MAX_MAGNITUDE;
                if !v.is_finite() {
                    return Err(ModelError::NonFinite {
                        argument: name(),
                        value: v,
                    });
                } else if v.abs() > limit {
                    return Err(ModelError::OutOfDomain {
                        argument: name(),
                        value: v,
                        limit,
                    });
                }
            } else {
                crate::domain::model_finite(name, v)?;
            }
            if non_negative && v < 0.0 {
                return Err(ModelError::Negative {
                    argument: name(),
                    value: v,
                });
            }
        }
        Ok(())
    }

    /// Whether any of the leg's joints has friction.
    pub fn has_damping(&self) -> bool {
        self.actuator_damping != 0.0 || self.passive_damping != 0.0 || self.platform_damping != 0.0
    }
}

/// What one leg adds to the minimal form at one state ([module](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LegDynamics {
    /// `Σ Gᵀ M_b G` over the leg's two bodies.
    pub mass: Mat3,
    /// `Σ Gᵀ (M_b β − (m g, 0))` and the joints' friction `Σ c_j ω_j W_jᵀ`.
    pub bias: Vec3,
    /// The bodies' kinetic energy.
    pub kinetic: f64,
    /// The bodies' potential energy in gravity `g`, `−Σ m g·p_b`.
    pub potential: f64,
    /// The power the joints' friction dissipates, `Σ c_j ω_j²` (≥ 0).
    pub dissipation: f64,
    /// `(q̇_i, ψ̇_i)`.
    pub rates: [f64; 2],
}

/// One body's motion: velocity `S_q q̇ + S_ψ ψ̇`, acceleration `S_q q̈ + S_ψ ψ̈ + σ`.
struct Body {
    s_q: Vec3,
    s_psi: Vec3,
    sigma: Vec3,
    centre: Vec2,
    link: LinkInertia,
}

/// A body turning about the fixed joint `b` with unit vector `u` (its angle's rate
/// `rate`), its centre at `c` along it: `(S, σ, centre)` of the [module](self).
#[inline(always)]
fn turning(b: Vec2, u: Vec2, c: f64, rate: f64) -> (Vec3, Vec3, Vec2) {
    let n = perp(&u);
    (
        Vec3::new(c * n.x, c * n.y, 1.0),
        Vec3::new(-c * u.x, -c * u.y, 0.0) * (rate * rate),
        b + c * u,
    )
}

/// What leg `leg` (mass properties `inertia`) adds to the minimal form at a state (see the
/// [module](self)): `p` its point at the pose (the loop closed), `r = R(φ)·P_i` its arm, `j`
/// its row `J_i` (finite: the leg not type-1 singular), `velocity` the platform's `ẋ`,
/// `gravity` the plane's.
///
/// The bodies are summed in the leg's own coordinates first — its 2×2 mass matrix
/// `L = Σ [S_q S_ψ]ᵀ M_b [S_q S_ψ]` and forces `n = L (κ_q, κ_ψ) + Σ [S_q S_ψ]ᵀ (M_b σ − F_b)`
/// — and then mapped once, `M_i = Kᵀ L K`, `h_i = Kᵀ n` with `K = (J_i; Ψ_i)`: the same sums
/// as the module's `Σ Gᵀ M_b G`, in fewer products.
#[inline]
pub(crate) fn leg_dynamics(
    leg: &Leg,
    inertia: &LegInertia,
    gravity: &Vec2,
    p: &LegPoint,
    r: &Vec2,
    j: &Vec3,
    velocity: &Vec3,
) -> LegDynamics {
    let e = p.link;
    let inv_e2 = 1.0 / e.norm_squared();
    let ne = perp(&e);
    let distal = leg.distal_from(p.actuated, p.distal, p.distal_rate);
    let (d, d1, d2, _) = distal;
    let qd = j.dot(velocity);
    let (c, ed) = velocity_product_of(&e, r, &distal, velocity, qd);
    let k_q = -c / p.b;
    let psi_row = (Vec3::new(ne.x, ne.y, e.dot(r)) - ne.dot(&d1) * j) * inv_e2;
    let psid = ne.dot(&ed) * inv_e2;
    let phid = velocity[2];
    let edd0 = -(phid * phid) * r - k_q * d1 - (qd * qd) * d2;
    let k_psi = (ne.dot(&edd0) - 2.0 * e.dot(&ed) * psid) * inv_e2;
    let w = e * inv_e2.sqrt();
    let n = perp(&w);
    // The distal body: centre D + λ w, λ = c₂ (RRR, PRR) or q − c₂ (RPR: the piston).
    let (lambda, lambda1) = match leg.kind {
        LegKind::Rpr => (p.actuated - inertia.distal.com, 1.0),
        _ => (inertia.distal.com, 0.0),
    };
    let dq = d1 + lambda1 * w;
    let dsig = d2 * (qd * qd) + (2.0 * lambda1 * qd * psid) * n - (lambda * psid * psid) * w;
    let distal_body = Body {
        s_q: Vec3::new(dq.x, dq.y, 0.0),
        s_psi: Vec3::new(lambda * n.x, lambda * n.y, 1.0),
        sigma: Vec3::new(dsig.x, dsig.y, 0.0),
        centre: d + lambda * w,
        link: inertia.distal,
    };
    let c1 = inertia.proximal.com;
    let proximal_body = match leg.kind {
        LegKind::Rpr => {
            let (s, sigma, centre) = turning(leg.base, w, c1, psid);
            Body {
                s_q: Vec3::zeros(),
                s_psi: s,
                sigma,
                centre,
                link: inertia.proximal,
            }
        }
        LegKind::Rrr {
            proximal_length, ..
        } => {
            let u = (d - leg.base) / proximal_length;
            let (s, sigma, centre) = turning(leg.base, u, c1, qd);
            Body {
                s_q: s,
                s_psi: Vec3::zeros(),
                sigma,
                centre,
                link: inertia.proximal,
            }
        }
        LegKind::Prr { .. } => Body {
            s_q: Vec3::new(d1.x, d1.y, 0.0),
            s_psi: Vec3::zeros(),
            sigma: Vec3::zeros(),
            centre: d,
            link: LinkInertia {
                inertia: 0.0,
                ..inertia.proximal
            },
        },
    };
    // The leg's own coordinates (q, ψ).
    let (mut l00, mut l01, mut l11) = (0.0, 0.0, 0.0);
    let (mut n0, mut n1) = (0.0, 0.0);
    let mut potential = 0.0;
    for b in [proximal_body, distal_body] {
        let (m, i) = (b.link.mass, b.link.inertia);
        let md = Vec3::new(m, m, i);
        let (mq, mpsi) = (md.component_mul(&b.s_q), md.component_mul(&b.s_psi));
        l00 += b.s_q.dot(&mq);
        l01 += b.s_q.dot(&mpsi);
        l11 += b.s_psi.dot(&mpsi);
        let f = md.component_mul(&b.sigma) - Vec3::new(m * gravity.x, m * gravity.y, 0.0);
        n0 += b.s_q.dot(&f);
        n1 += b.s_psi.dot(&f);
        potential -= m * gravity.dot(&b.centre);
    }
    n0 += l00 * k_q + l01 * k_psi;
    n1 += l01 * k_q + l11 * k_psi;
    let mut bias_phi = 0.0;
    let mut dissipation = 0.0;
    if inertia.has_damping() {
        let (ca, cp, cf) = (
            inertia.actuator_damping,
            inertia.passive_damping,
            inertia.platform_damping,
        );
        n0 += ca * qd;
        match leg.kind {
            LegKind::Rrr { .. } => {
                let omega = psid - qd;
                n0 -= cp * omega;
                n1 += cp * omega;
                dissipation += cp * omega * omega;
            }
            _ => {
                n1 += cp * psid;
                dissipation += cp * psid * psid;
            }
        }
        let omega = phid - psid;
        n1 -= cf * omega;
        bias_phi = cf * omega;
        dissipation += ca * qd * qd + cf * omega * omega;
    }
    let jj = j * j.transpose();
    let jp = j * psi_row.transpose();
    LegDynamics {
        mass: l00 * jj + l01 * (jp + jp.transpose()) + l11 * (psi_row * psi_row.transpose()),
        bias: n0 * j + n1 * psi_row + Vec3::new(0.0, 0.0, bias_phi),
        kinetic: 0.5 * (l00 * qd * qd + 2.0 * l01 * qd * psid + l11 * psid * psid),
        potential,
        dissipation,
        rates: [qd, psid],
    }
}
