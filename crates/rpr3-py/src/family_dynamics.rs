//! `rpr3.Mechanism`'s dynamics (the core's `family::dynamics` and its KKT route): the minimal
//! form `M(x) ẍ + h(x, ẋ) = Jᵀ τ`, forward and inverse dynamics, energies, and the mass
//! properties as a dict. No mechanics here.

use crate::convert::{Arr, per_state, rows_array, rows3, scalars_array, vec3, vec3_arg, vec3_out};
use crate::errors::{kin, value};
use crate::family::PyMechanism;
use crate::robot::wrench_or_zero;
use crate::simulate::{adaptive, call_force, defaults, method_arg};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rpr3_core::family::{FamilyTrajectory, MechanismInertia};
use rpr3_core::leg::{LegInertia, LinkInertia};
use rpr3_core::reference::HeldForces;
use rpr3_core::simulate::{ForceSampling, SimulationSettings};
use rpr3_core::{KinematicsError, Pose, Vec2, Vec3};

/// The core's argument names → the Python ones (as the kinematics bindings do).
fn renamed(e: KinematicsError) -> KinematicsError {
    crate::family::py_name(e)
}

/// `d[key]` as a float, or `current` when absent; a value that is not a number is a
/// `ValueError` naming `path`.
fn number(d: &Bound<'_, PyDict>, key: &str, path: &str, current: f64) -> PyResult<f64> {
    match d.get_item(key)? {
        None => Ok(current),
        Some(v) => v
            .extract::<f64>()
            .map_err(|_| value(format!("{path}[\"{key}\"] must be a number, got {v}"))),
    }
}

/// `obj` as a dict whose keys are all in `keys`, else a `ValueError` naming `path`.
fn dict<'py>(obj: &Bound<'py, PyAny>, path: &str, keys: &[&str]) -> PyResult<Bound<'py, PyDict>> {
    let d = obj
        .cast::<PyDict>()
        .map_err(|_| value(format!("{path} must be a dict, got {obj}")))?;
    for k in d.keys() {
        let name: String = k.extract().unwrap_or_else(|_| k.to_string());
        if !keys.contains(&name.as_str()) {
            return Err(value(format!(
                "{path}: unknown key {name:?} (its keys: {})",
                keys.join(", ")
            )));
        }
    }
    Ok(d.clone())
}

const LINK_KEYS: [&str; 3] = ["mass", "com", "inertia"];
const LEG_KEYS: [&str; 5] = [
    "proximal",
    "distal",
    "actuator_damping",
    "passive_damping",
    "platform_damping",
];

fn link_from(obj: &Bound<'_, PyAny>, path: &str, l: LinkInertia) -> PyResult<LinkInertia> {
    let d = dict(obj, path, &LINK_KEYS)?;
    Ok(LinkInertia {
        mass: number(&d, "mass", path, l.mass)?,
        com: number(&d, "com", path, l.com)?,
        inertia: number(&d, "inertia", path, l.inertia)?,
    })
}

fn leg_from(obj: &Bound<'_, PyAny>, path: &str, l: LegInertia) -> PyResult<LegInertia> {
    let d = dict(obj, path, &LEG_KEYS)?;
    let link = |key: &str, current| match d.get_item(key)? {
        None => Ok(current),
        Some(v) => link_from(&v, &format!("{path}[\"{key}\"]"), current),
    };
    Ok(LegInertia {
        proximal: link("proximal", l.proximal)?,
        distal: link("distal", l.distal)?,
        actuator_damping: number(&d, "actuator_damping", path, l.actuator_damping)?,
        passive_damping: number(&d, "passive_damping", path, l.passive_damping)?,
        platform_damping: number(&d, "platform_damping", path, l.platform_damping)?,
    })
}

fn link_dict<'py>(py: Python<'py>, l: &LinkInertia) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("mass", l.mass)?;
    d.set_item("com", l.com)?;
    d.set_item("inertia", l.inertia)?;
    Ok(d)
}

#[pymethods]
impl PyMechanism {
    /// The mass properties, friction and gravity (docs/model.md §12), a dict:
    /// ``{"platform": {"mass", "inertia"}, "gravity": (gx, gy), "legs": [3 × {"proximal":
    /// {"mass", "com", "inertia"}, "distal": {…}, "actuator_damping", "passive_damping",
    /// "platform_damping"}]}``. The proximal body is an RPR leg's cylinder, an RRR leg's
    /// proximal link, a PRR leg's slider (its com and inertia unused); the distal body an
    /// RPR leg's piston (its com measured from the platform joint), an RRR or PRR leg's distal
    /// link (com from the elbow or slider joint). The passive damping is an RPR leg's base
    /// revolute's, an RRR leg's elbow's, a PRR leg's slider revolute's.
    #[getter]
    fn inertia<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let i = self.inner.inertia();
        let d = PyDict::new(py);
        let p = PyDict::new(py);
        p.set_item("mass", i.platform.mass)?;
        p.set_item("inertia", i.platform.inertia)?;
        d.set_item("platform", p)?;
        d.set_item("gravity", (i.gravity.x, i.gravity.y))?;
        let legs = PyList::empty(py);
        for l in &i.legs {
            let ld = PyDict::new(py);
            ld.set_item("proximal", link_dict(py, &l.proximal)?)?;
            ld.set_item("distal", link_dict(py, &l.distal)?)?;
            ld.set_item("actuator_damping", l.actuator_damping)?;
            ld.set_item("passive_damping", l.passive_damping)?;
            ld.set_item("platform_damping", l.platform_damping)?;
            legs.append(ld)?;
        }
        d.set_item("legs", legs)?;
        Ok(d)
    }

    /// This mechanism with other mass properties: ``inertia`` a dict of the shape of
    /// ``Mechanism.inertia``, any key left out keeping its current value (``legs`` a list of
    /// 3 dicts, each partial too). Raises ValueError for an unknown key, a value that is not
    /// a number, a negative mass, inertia or friction, a platform mass or inertia that is not
    /// positive (the message names the entry).
    fn with_inertia(&self, inertia: &Bound<'_, PyAny>) -> PyResult<Self> {
        let mut out: MechanismInertia = *self.inner.inertia();
        let d = dict(inertia, "inertia", &["platform", "gravity", "legs"])?;
        if let Some(p) = d.get_item("platform")? {
            let p = dict(&p, "inertia[\"platform\"]", &["mass", "inertia"])?;
            let path = "inertia[\"platform\"]";
            out.platform.mass = number(&p, "mass", path, out.platform.mass)?;
            out.platform.inertia = number(&p, "inertia", path, out.platform.inertia)?;
        }
        if let Some(g) = d.get_item("gravity")? {
            let g: (f64, f64) = g.extract().map_err(|_| {
                value(format!(
                    "inertia[\"gravity\"] must be two numbers (gx, gy), got {g}"
                ))
            })?;
            out.gravity = Vec2::new(g.0, g.1);
        }
        if let Some(legs) = d.get_item("legs")? {
            let legs = legs
                .cast::<PyList>()
                .map_err(|_| {
                    value(format!(
                        "inertia[\"legs\"] must be a list of 3 dicts, got {legs}"
                    ))
                })?
                .clone();
            if legs.len() != 3 {
                return Err(value(format!(
                    "inertia[\"legs\"] must have 3 entries, got {}",
                    legs.len()
                )));
            }
            for (i, l) in legs.iter().enumerate() {
                out.legs[i] = leg_from(&l, &format!("inertia[\"legs\"][{i}]"), out.legs[i])?;
            }
        }
        let inner = self
            .inner
            .clone()
            .with_inertia(out)
            .map_err(|e| value(format!("inertia: {e}")))?;
        Ok(Self { inner })
    }

    /// Forward dynamics: the platform acceleration ẍ for the actuated efforts ``tau`` (a
    /// force for an RPR or PRR leg, a torque for an RRR leg) at pose ``x`` and velocity
    /// ``xd``, with an optional platform ``wrench`` (Fx, Fy, Mz about the platform frame's
    /// origin): (3,) → (3,), (N, 3) → (N, 3). ``form`` "minimal" (M ẍ + h = Jᵀ τ, the fast
    /// path) or "kkt" (every body in absolute coordinates with the joints as constraints: the
    /// independent route, dense). Raises ValueError for a bad argument, naming it, or an
    /// unknown form; NoSolutionError where a leg cannot reach its joint, SingularityError
    /// where a leg is type-1 singular, DegenerateLegError (the row named in a batch).
    #[pyo3(signature = (x, xd, tau, form="minimal", *, wrench=None))]
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        x: Bound<'py, PyAny>,
        xd: Bound<'py, PyAny>,
        tau: Bound<'py, PyAny>,
        form: &str,
        wrench: Option<Arr<'py>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let w = wrench_or_zero(wrench.as_ref())?;
        let kkt = match form {
            "minimal" => false,
            "kkt" => true,
            other => {
                return Err(value(format!(
                    "form must be \"minimal\" or \"kkt\", got {other:?}"
                )));
            }
        };
        let m = &self.inner;
        let a = per_state([(&x, "x"), (&xd, "xd"), (&tau, "tau")], |[x, v, t]| {
            let t = &t.clone();
            if kkt {
                m.forward_dynamics_kkt(x, v, t, &w)
            } else {
                m.forward_dynamics(x, v, t, &w)
            }
            .map_err(|e| renamed(force_name(e)))
        })?;
        Ok(a.into_py(py))
    }

    /// Inverse dynamics: the actuated efforts τ = J⁻ᵀ(M ẍ + h) for pose ``x``, velocity
    /// ``xd`` and acceleration ``xdd``, with an optional platform ``wrench``: (3,) → (3,),
    /// (N, 3) → (N, 3). Raises ValueError for a bad argument, naming it; SingularityError at
    /// a type-1 or type-2 singularity (no τ gives every acceleration there), NoSolutionError,
    /// DegenerateLegError (the row named in a batch).
    #[pyo3(signature = (x, xd, xdd, *, wrench=None))]
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        x: Bound<'py, PyAny>,
        xd: Bound<'py, PyAny>,
        xdd: Bound<'py, PyAny>,
        wrench: Option<Arr<'py>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let w = wrench_or_zero(wrench.as_ref())?;
        let t = per_state([(&x, "x"), (&xd, "xd"), (&xdd, "xdd")], |[x, v, a]| {
            self.inner.inverse_dynamics(x, v, a, &w).map_err(renamed)
        })?;
        Ok(t.into_py(py))
    }

    /// The mass matrix M(x) of the minimal form, symmetric positive definite: (3,) → (3, 3),
    /// (N, 3) → (N, 3, 3). Raises ValueError for a bad ``x``; NoSolutionError,
    /// SingularityError (a type-1 singular leg), DegenerateLegError.
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        x: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        Ok(per_state([(&x, "x")], |[x]| {
            self.inner.mass_matrix(x).map_err(renamed)
        })?
        .into_py(py))
    }

    /// The bias forces h(x, ẋ) (3,) of M ẍ + h = Jᵀ τ: the velocity terms minus gravity,
    /// friction and the ``wrench``; one state. Raises ValueError for a bad argument, naming
    /// it; NoSolutionError, SingularityError, DegenerateLegError.
    #[pyo3(signature = (x, xd, *, wrench=None))]
    fn bias_forces<'py>(
        &self,
        py: Python<'py>,
        x: Bound<'py, PyAny>,
        xd: Bound<'py, PyAny>,
        wrench: Option<Arr<'py>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let w = wrench_or_zero(wrench.as_ref())?;
        let (x, v) = (vec3_arg(&x, "x")?, vec3_arg(&xd, "xd")?);
        let d = self
            .inner
            .minimal_dynamics(&x, &v, &w)
            .map_err(|e| kin(renamed(e)))?;
        Ok(vec3_out(py, &d.bias))
    }

    /// The kinetic energy of the platform and the legs' bodies: (3,) → float, (N, 3) → (N,).
    /// Raises as ``mass_matrix``, and ValueError for a bad ``xd``.
    fn kinetic_energy<'py>(
        &self,
        py: Python<'py>,
        x: Bound<'py, PyAny>,
        xd: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        per_state([(&x, "x"), (&xd, "xd")], |[x, v]| {
            self.inner.kinetic_energy(x, v).map_err(renamed)
        })?
        .into_py(py)
    }

    /// Gravity's potential energy of the platform and the legs' bodies (0 without gravity):
    /// (3,) → float, (N, 3) → (N,). Raises as ``mass_matrix``.
    fn potential_energy<'py>(
        &self,
        py: Python<'py>,
        x: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        per_state([(&x, "x")], |[x]| {
            self.inner.potential_energy(x).map_err(renamed)
        })?
        .into_py(py)
    }

    /// Simulate from ``x0``, ``xd0`` for ``duration`` under the actuated efforts ``tau``,
    /// recording every ``dt`` (docs/model.md §12). ``tau``: a built-in controller
    /// (``JointComputedTorque``, ``OperationalComputedTorque``, ``PdGravity`` whose ``model`` is a
    /// Mechanism with this one's leg kinds: the loop runs in Rust), a callable
    /// ``(t, x, xd) -> (3,)`` (called at every integrator stage, or once per step with
    /// ``hold=True``), a constant (3,) array, or an (N, 3) array of samples held over each
    /// step; None: no effort.
    /// ``method``: "rk4" (fixed step dt) or "dopri5" (``rtol``/``atol``, adaptive between
    /// output times). ``enforce_limits``: stop when a leg leaves its range. ``wrench``: a
    /// constant platform wrench.
    ///
    /// Returns a dict of arrays, one row per sample: ``t`` (N,), ``pose``, ``velocity``,
    /// ``acceleration``, ``actuated``, ``actuated_rates``, ``effort`` (N, 3),
    /// ``kinetic_energy``, ``potential_energy``, ``dissipation`` (N,). A run that cannot go on
    /// raises WorkspaceError (a leg left its range) or SimulationError (a leg at its type-1
    /// singularity or the edge of its reach — an RRR elbow never flips silently —, a
    /// non-finite state, an integrator failure), with the samples so far (that dict) in the
    /// exception's ``trajectory`` and the time in ``time``; ValueError for a bad argument,
    /// naming it. An exception raised by the ``tau`` callable propagates unchanged.
    #[pyo3(signature = (x0, xd0, tau=None, duration=defaults().duration, dt=defaults().dt, method="rk4", *, rtol=adaptive().rtol, atol=adaptive().atol, enforce_limits=defaults().enforce_strokes, hold=false, wrench=None), text_signature = "($self, x0, xd0, tau=None, duration=1.0, dt=0.001, method='rk4', *, rtol=1e-09, atol=1e-12, enforce_limits=True, hold=False, wrench=None)")]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        x0: Arr<'py>,
        xd0: Arr<'py>,
        tau: Option<Bound<'py, PyAny>>,
        duration: f64,
        dt: f64,
        method: &str,
        rtol: f64,
        atol: f64,
        enforce_limits: bool,
        hold: bool,
        wrench: Option<Arr<'py>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let x0 = vec3(&x0, "x0")?;
        let v0 = vec3(&xd0, "xd0")?;
        let mut settings = SimulationSettings {
            dt,
            duration,
            method: method_arg(method, rtol, atol)?,
            enforce_strokes: enforce_limits,
            force_sampling: if hold {
                ForceSampling::ZeroOrderHold
            } else {
                ForceSampling::Continuous
            },
            wrench: wrench_or_zero(wrench.as_ref())?,
            ..defaults()
        };
        rpr3_core::reference::output_steps(duration, dt).map_err(crate::errors::held)?;
        let m = &self.inner;
        let mut err: Option<PyErr> = None;
        let builtin = match &tau {
            Some(f) => crate::control::Builtin::of(f)?,
            None => None,
        };
        let result = match tau {
            // A built-in controller: the whole loop in Rust, no Python call per step.
            Some(_) if builtin.is_some() => {
                let mut c = builtin.expect("checked");
                c.check_plant(m.kinds().map(|k| k.name()))?;
                let law = |t: f64, x: &Pose, v: &Vec3| c.control(t, x, v);
                let res = m.simulate(&x0, &v0, law, &settings);
                c.reference_error()?;
                res
            }
            Some(f) if f.is_callable() => {
                let law = |t: f64, x: &Pose, v: &Vec3| call_force(py, &f, "tau", t, x, v, &mut err);
                m.simulate(&x0, &v0, law, &settings)
            }
            other => {
                let law = match &other {
                    None => HeldForces::constant(Vec3::zeros()),
                    Some(obj) => {
                        let a: Arr<'py> = obj.extract().map_err(|_| {
                            value("tau must be a callable, a (3,) array or an (N, 3) array")
                        })?;
                        let f = rows3(&a, "tau")?;
                        if f.batch {
                            HeldForces::new(f.rows, dt, duration).map_err(crate::errors::held)?
                        } else {
                            HeldForces::constant(f.rows[0])
                        }
                    }
                };
                settings.force_sampling = ForceSampling::ZeroOrderHold;
                py.detach(|| m.simulate(&x0, &v0, law, &settings))
            }
        };
        if let Some(e) = err {
            return Err(e);
        }
        match result {
            Ok(tr) => trajectory_dict(py, &tr),
            Err(f) => {
                let msg = f.to_string();
                let tr = trajectory_dict(py, &f.trajectory)?.into_any().unbind();
                Err(crate::errors::simulation_error(py, &f.error, msg, Some(tr)))
            }
        }
    }

    /// The power the joints' viscous friction dissipates (≥ 0): (3,) → float, (N, 3) →
    /// (N,). Raises as ``kinetic_energy``.
    fn dissipation<'py>(
        &self,
        py: Python<'py>,
        x: Bound<'py, PyAny>,
        xd: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        per_state([(&x, "x"), (&xd, "xd")], |[x, v]| {
            self.inner.dissipation(x, v).map_err(renamed)
        })?
        .into_py(py)
    }
}

/// The core's `force` → the Python `tau`.
fn force_name(e: KinematicsError) -> KinematicsError {
    match e {
        KinematicsError::NonFinite {
            argument: "force",
            index,
            value,
        } => KinematicsError::NonFinite {
            argument: "tau",
            index,
            value,
        },
        KinematicsError::OutOfDomain {
            argument: "force",
            index,
            value,
            limit,
        } => KinematicsError::OutOfDomain {
            argument: "tau",
            index,
            value,
            limit,
        },
        other => other,
    }
}

/// A member's run as a dict of arrays (see `Mechanism.simulate`).
fn trajectory_dict<'py>(py: Python<'py>, t: &FamilyTrajectory) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("t", scalars_array(py, &t.t))?;
    for (k, v) in [
        ("pose", &t.pose),
        ("velocity", &t.velocity),
        ("acceleration", &t.acceleration),
        ("actuated", &t.actuated),
        ("actuated_rates", &t.actuated_rates),
        ("effort", &t.effort),
    ] {
        d.set_item(k, rows_array(py, v))?;
    }
    for (k, v) in [
        ("kinetic_energy", &t.kinetic_energy),
        ("potential_energy", &t.potential_energy),
        ("dissipation", &t.dissipation),
    ] {
        d.set_item(k, scalars_array(py, v))?;
    }
    Ok(d)
}
