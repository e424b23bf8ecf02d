//! The second route to a member's dynamics: every body in absolute coordinates, the joints
//! as constraints, and the loop closure solved with the accelerations in one KKT system
//! (docs/model.md §12). It shares with the minimal form only the inverse kinematics that
//! places the bodies: no leg row, no velocity product, no Kane term.
//!
//! The coordinates `z` (21): the platform `(x, y, φ)`, then per leg its proximal body and its
//! distal body, each `(x, y, θ)` of its centre of mass and its axis's angle (a PRR slider's
//! angle is held at 0). The joints (6 equations a leg, 18 in all, `Φ(z) = 0`): a revolute is
//! two points that coincide; a PRR rail holds the slider's centre on its line; an RPR leg's
//! prismatic joint holds the piston on the cylinder's axis at the cylinder's angle. With
//! `M_z = diag(m, m, I)` per body and `Q` the forces (gravity, the wrench, the actuators
//! along their joints, the joints' friction `−c ω W`),
//! `[M_z Φ_zᵀ; Φ_z 0] [z̈; −λ] = [Q; γ]`, `γ = −Φ̇_z ż`.

use super::Mechanism;
use crate::domain::check_result;
use crate::error::KinematicsError;
use crate::kinematics::check_finite;
use crate::leg::{LegKind, TYPE1_SINGULAR_MEASURE};
use crate::math::{Pose, Vec2, Vec3, atan2, perp, sin_cos};
use nalgebra::{DMatrix, DVector};

/// Coordinates: the platform and two bodies a leg.
const N: usize = 21;
/// Constraint equations.
const K: usize = 18;

/// A point of a body (its first coordinate and its body-fixed offset from the centre) or a
/// fixed point (placed by the configuration: only its velocity, zero, enters here).
#[derive(Clone, Copy)]
enum End {
    Body { at: usize, offset: Vec2 },
    Ground,
}

/// One joint's equations.
#[derive(Clone, Copy)]
enum Joint {
    /// Two points coincide (2 equations).
    Pin(End, End),
    /// A body's centre on a fixed line normal to `normal` (1 equation).
    Rail { at: usize, normal: Vec2 },
    /// Body `a`'s angle equals body `b`'s, or 0 (1 equation).
    Angle { a: usize, b: Option<usize> },
    /// Body `b`'s centre on body `a`'s axis through `origin` (1 equation).
    Axis { a: usize, b: usize, origin: Vec2 },
}

fn centre(z: &DVector<f64>, at: usize) -> Vec2 {
    Vec2::new(z[at], z[at + 1])
}

fn arm(z: &DVector<f64>, at: usize, offset: &Vec2) -> Vec2 {
    let (s, c) = sin_cos(z[at + 2]);
    Vec2::new(c * offset.x - s * offset.y, s * offset.x + c * offset.y)
}

impl Joint {
    fn rows(&self) -> usize {
        match self {
            Joint::Pin(..) => 2,
            _ => 1,
        }
    }

    /// Write the joint's rows of `Φ_z` at `row` and return its `γ = −Φ̇_z ż`.
    fn write(
        &self,
        z: &DVector<f64>,
        zd: &DVector<f64>,
        phi: &mut DMatrix<f64>,
        row: usize,
    ) -> [f64; 2] {
        match *self {
            Joint::Pin(a, b) => {
                let mut gamma = [0.0; 2];
                for (end, sign) in [(a, 1.0), (b, -1.0)] {
                    if let End::Body { at, offset } = end {
                        let r = arm(z, at, &offset);
                        let pr = perp(&r);
                        for k in 0..2 {
                            phi[(row + k, at + k)] += sign;
                            phi[(row + k, at + 2)] += sign * pr[k];
                            gamma[k] += sign * zd[at + 2] * zd[at + 2] * r[k];
                        }
                    }
                }
                gamma
            }
            Joint::Rail { at, normal } => {
                phi[(row, at)] = normal.x;
                phi[(row, at + 1)] = normal.y;
                [0.0; 2]
            }
            Joint::Angle { a, b } => {
                phi[(row, a + 2)] = 1.0;
                if let Some(b) = b {
                    phi[(row, b + 2)] = -1.0;
                }
                [0.0; 2]
            }
            Joint::Axis { a, b, origin } => {
                let (s, c) = sin_cos(z[a + 2]);
                let (w, n) = (Vec2::new(c, s), Vec2::new(-s, c));
                let g = centre(z, b) - origin;
                phi[(row, b)] = n.x;
                phi[(row, b + 1)] = n.y;
                phi[(row, a + 2)] = -w.dot(&g);
                let (thd, vb) = (zd[a + 2], centre(zd, b));
                [2.0 * thd * w.dot(&vb) + thd * thd * n.dot(&g), 0.0]
            }
        }
    }
}

/// The absolute-coordinate model of a member at one configuration.
struct Bodies {
    z: DVector<f64>,
    joints: Vec<Joint>,
    mass: DVector<f64>,
    /// Per leg: its actuated joint's, its passive joint's and its platform joint's rate rows.
    rates: [[DVector<f64>; 3]; 3],
}

impl Mechanism {
    /// Place every body at `pose` (the legs' working modes).
    fn bodies(&self, pose: &Pose) -> Result<Bodies, KinematicsError> {
        let q = self.inverse_kinematics(pose)?;
        let mut z = DVector::zeros(N);
        let mut mass = DVector::zeros(N);
        let pe = &self.inertia.platform;
        for k in 0..3 {
            z[k] = pose[k];
        }
        mass[0] = pe.mass;
        mass[1] = pe.mass;
        mass[2] = pe.inertia;
        let (s, c) = sin_cos(pose[2]);
        let mut joints = Vec::with_capacity(12);
        let zero = || DVector::<f64>::zeros(N);
        let mut rates: [[DVector<f64>; 3]; 3] = std::array::from_fn(|_| [zero(), zero(), zero()]);
        for (i, leg) in self.legs.iter().enumerate() {
            let inertia = &self.inertia.legs[i];
            let (c1, c2) = (inertia.proximal.com, inertia.distal.com);
            let (b1, b2) = (3 + 6 * i, 6 + 6 * i);
            let p = &leg.platform;
            let joint_c = Vec2::new(pose[0] + c * p.x - s * p.y, pose[1] + s * p.x + c * p.y);
            let at_platform = End::Body {
                at: 0,
                offset: leg.platform,
            };
            let unit = |a: f64| {
                let (s, c) = sin_cos(a);
                Vec2::new(c, s)
            };
            let (p1, t1, p2, t2);
            match leg.kind {
                LegKind::Rrr {
                    proximal_length: a,
                    distal_length: b,
                } => {
                    t1 = q[i];
                    let elbow = leg.base + a * unit(t1);
                    let g = joint_c - elbow;
                    t2 = atan2(g.y, g.x);
                    p1 = leg.base + c1 * unit(t1);
                    p2 = elbow + c2 * unit(t2);
                    joints.push(Joint::Pin(
                        End::Body {
                            at: b1,
                            offset: Vec2::new(-c1, 0.0),
                        },
                        End::Ground,
                    ));
                    joints.push(Joint::Pin(
                        End::Body {
                            at: b1,
                            offset: Vec2::new(a - c1, 0.0),
                        },
                        End::Body {
                            at: b2,
                            offset: Vec2::new(-c2, 0.0),
                        },
                    ));
                    joints.push(Joint::Pin(
                        End::Body {
                            at: b2,
                            offset: Vec2::new(b - c2, 0.0),
                        },
                        at_platform,
                    ));
                    rates[i][0][b1 + 2] = 1.0;
                    rates[i][1][b2 + 2] = 1.0;
                    rates[i][1][b1 + 2] = -1.0;
                }
                LegKind::Prr {
                    rail_direction: d,
                    distal_length: b,
                } => {
                    t1 = 0.0;
                    let slider = leg.base + q[i] * d;
                    let g = joint_c - slider;
                    t2 = atan2(g.y, g.x);
                    p1 = slider;
                    p2 = slider + c2 * unit(t2);
                    joints.push(Joint::Rail {
                        at: b1,
                        normal: perp(&d),
                    });
                    joints.push(Joint::Angle { a: b1, b: None });
                    joints.push(Joint::Pin(
                        End::Body {
                            at: b1,
                            offset: Vec2::zeros(),
                        },
                        End::Body {
                            at: b2,
                            offset: Vec2::new(-c2, 0.0),
                        },
                    ));
                    joints.push(Joint::Pin(
                        End::Body {
                            at: b2,
                            offset: Vec2::new(b - c2, 0.0),
                        },
                        at_platform,
                    ));
                    rates[i][0][b1] = d.x;
                    rates[i][0][b1 + 1] = d.y;
                    rates[i][1][b2 + 2] = 1.0;
                    rates[i][1][b1 + 2] = -1.0;
                }
                LegKind::Rpr => {
                    let g = joint_c - leg.base;
                    t1 = atan2(g.y, g.x);
                    t2 = t1;
                    let w = unit(t1);
                    p1 = leg.base + c1 * w;
                    p2 = joint_c - c2 * w;
                    joints.push(Joint::Pin(
                        End::Body {
                            at: b1,
                            offset: Vec2::new(-c1, 0.0),
                        },
                        End::Ground,
                    ));
                    joints.push(Joint::Angle { a: b2, b: Some(b1) });
                    joints.push(Joint::Axis {
                        a: b1,
                        b: b2,
                        origin: leg.base,
                    });
                    joints.push(Joint::Pin(
                        End::Body {
                            at: b2,
                            offset: Vec2::new(c2, 0.0),
                        },
                        at_platform,
                    ));
                    for k in 0..2 {
                        rates[i][0][b2 + k] = w[k];
                        rates[i][0][b1 + k] = -w[k];
                    }
                    rates[i][1][b1 + 2] = 1.0;
                }
            }
            rates[i][2][2] = 1.0;
            rates[i][2][b2 + 2] = -1.0;
            for (at, centre, angle, link) in
                [(b1, p1, t1, inertia.proximal), (b2, p2, t2, inertia.distal)]
            {
                z[at] = centre.x;
                z[at + 1] = centre.y;
                z[at + 2] = angle;
                mass[at] = link.mass;
                mass[at + 1] = link.mass;
                // A slider does not turn: its angle's inertia only keeps the system regular.
                mass[at + 2] = if matches!(leg.kind, LegKind::Prr { .. }) && at == b1 {
                    1.0
                } else {
                    link.inertia
                };
            }
        }
        Ok(Bodies {
            z,
            joints,
            mass,
            rates,
        })
    }

    /// Forward dynamics by the loop-closure (KKT) form in absolute coordinates (the
    /// independent route of docs/model.md §12): the same `ẍ` as [`Self::forward_dynamics`] to
    /// round-off. Dense and allocating: a reference, not a hot path.
    ///
    /// Errors: as [`Self::forward_dynamics`]; [`KinematicsError::LegSingular`] where a leg's
    /// passive rates are not determined by the platform's (a type-1 singularity), and
    /// [`KinematicsError::NonFiniteResult`] where the KKT system is singular.
    pub fn forward_dynamics_kkt(
        &self,
        pose: &Pose,
        velocity: &Vec3,
        force: &Vec3,
        wrench: &Vec3,
    ) -> Result<Vec3, KinematicsError> {
        check_finite("velocity", velocity)?;
        check_finite("force", force)?;
        check_finite("wrench", wrench)?;
        let b = self.bodies(pose)?;
        // Velocities: the platform's given, each leg's six from its six equations.
        let mut zd = DVector::zeros(N);
        for k in 0..3 {
            zd[k] = velocity[k];
        }
        let mut phi = DMatrix::zeros(K, N);
        let mut row = 0;
        for j in &b.joints {
            j.write(&b.z, &zd, &mut phi, row);
            row += j.rows();
        }
        for leg in 0..3 {
            let (r, c) = (6 * leg, 3 + 6 * leg);
            let block = phi.view((r, c), (6, 6)).into_owned();
            let rhs = -(phi.view((r, 0), (6, 3)) * velocity);
            let v = block.lu().solve(&rhs).ok_or(KinematicsError::LegSingular {
                leg,
                measure: 0.0,
                threshold: TYPE1_SINGULAR_MEASURE,
            })?;
            for k in 0..6 {
                zd[c + k] = v[k];
            }
        }
        // Φ_z and γ at the velocities.
        phi.fill(0.0);
        let mut gamma = DVector::zeros(K);
        let mut row = 0;
        for j in &b.joints {
            let g = j.write(&b.z, &zd, &mut phi, row);
            for k in 0..j.rows() {
                gamma[row + k] = g[k];
            }
            row += j.rows();
        }
        // Forces.
        let g = self.inertia.gravity;
        let mut q = DVector::zeros(N);
        for at in (0..N).step_by(3) {
            q[at] += b.mass[at] * g.x;
            q[at + 1] += b.mass[at + 1] * g.y;
        }
        for k in 0..3 {
            q[k] += wrench[k];
        }
        for (i, rows) in b.rates.iter().enumerate() {
            let l = &self.inertia.legs[i];
            q += force[i] * &rows[0];
            for (c, w) in [
                (l.actuator_damping, &rows[0]),
                (l.passive_damping, &rows[1]),
                (l.platform_damping, &rows[2]),
            ] {
                q -= (c * w.dot(&zd)) * w;
            }
        }
        let mut kkt = DMatrix::zeros(N + K, N + K);
        for k in 0..N {
            kkt[(k, k)] = b.mass[k];
        }
        kkt.view_mut((0, N), (N, K)).copy_from(&phi.transpose());
        kkt.view_mut((N, 0), (K, N)).copy_from(&phi);
        let mut rhs = DVector::zeros(N + K);
        rhs.rows_mut(0, N).copy_from(&q);
        rhs.rows_mut(N, K).copy_from(&gamma);
        let sol = kkt
            .lu()
            .solve(&rhs)
            .ok_or(KinematicsError::NonFiniteResult {
                quantity: "KKT solution",
            })?;
        let acc = Vec3::new(sol[0], sol[1], sol[2]);
        check_result("acceleration", acc.iter())?;
        Ok(acc)
    }
}
