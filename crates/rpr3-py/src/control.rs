//! Bindings of references, CLIK, controllers and scenarios: `rpr3.Reference`, `rpr3.clik`,
//! `rpr3.ClikResult`, the controller classes, `rpr3.scenarios`, `rpr3.run_scenario`.

use crate::convert::{
    Arr, rows_array as rows, rows3, scalars_array as scalars, state_args, vec3, vec3_out,
};
use crate::errors::value;
use crate::robot::PyRobot;
use numpy::ndarray::{Array1, Array2};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rpr3_core as core;
use rpr3_core::control::{ControlModel, DynamicTerms, ForceLimits, Gains};
use rpr3_core::reference::{RefSample, Reference};
use rpr3_core::{Mat3, Pose, Vec3};
use std::sync::Mutex;

/// The core's default CLIK settings, whose fields are `rpr3.clik`'s defaults.
fn clik_defaults() -> core::ClikSettings {
    core::ClikSettings::default()
}

/// The core references a `rpr3.Reference` can hold.
enum RefKind {
    Constant(core::reference::Constant),
    Sinusoids(core::reference::Sinusoids),
    Quintic(core::reference::Quintic),
    Sampled(core::reference::Sampled),
    /// A Python callable `t -> pose` or `t -> (pose, velocity, acceleration)`.
    Callable(Py<PyAny>),
}

/// A reference motion x_d(t) with its velocity and acceleration. Build one with the static
/// constructors (``constant``, ``sinusoids``, ``quintic``, ``sampled``, ``callable``,
/// ``report``), evaluate it with ``sample(t)``.
#[pyclass(name = "Reference", module = "rpr3", frozen)]
pub struct PyReference {
    kind: RefKind,
    /// The first exception raised by a callable reference.
    error: Mutex<Option<PyErr>>,
}

impl PyReference {
    fn new(kind: RefKind) -> Self {
        Self {
            kind,
            error: Mutex::new(None),
        }
    }
    /// Take the exception a callable raised, if any.
    fn take_error(&self) -> Option<PyErr> {
        self.error.lock().ok().and_then(|mut e| e.take())
    }
    fn call(&self, py: Python<'_>, f: &Py<PyAny>, t: f64) -> PyResult<RefSample> {
        let out = f.bind(py).call1((t,))?;
        let vec = |o: &Bound<'_, PyAny>, what: &str| -> PyResult<Vec3> {
            let a: PyArrayLike1<'_, f64, AllowTypeChange> = o
                .extract()
                .map_err(|_| value(format!("the reference callable's {what} must be 3 numbers")))?;
            let a = a.as_array();
            if a.len() != 3 || !a.iter().all(|v| v.is_finite()) {
                return Err(value(format!(
                    "the reference callable's {what} must be 3 finite numbers"
                )));
            }
            Ok(Vec3::new(a[0], a[1], a[2]))
        };
        if let Ok(t3) = out.cast::<pyo3::types::PyTuple>() {
            if t3.len() == 3 {
                return Ok(RefSample {
                    pose: vec(&t3.get_item(0)?, "pose")?,
                    velocity: vec(&t3.get_item(1)?, "velocity")?,
                    acceleration: vec(&t3.get_item(2)?, "acceleration")?,
                });
            }
        }
        // Pose only: the core's central differences.
        let pose = vec(&out, "pose")?;
        core::reference::from_poses(t, pose, |t| vec(&f.bind(py).call1((t,))?, "pose"))
    }
}

impl Reference for PyReference {
    fn sample(&self, t: f64) -> RefSample {
        match &self.kind {
            RefKind::Constant(r) => r.sample(t),
            RefKind::Sinusoids(r) => r.sample(t),
            RefKind::Quintic(r) => r.sample(t),
            RefKind::Sampled(r) => r.sample(t),
            RefKind::Callable(f) => Python::attach(|py| match self.call(py, f, t) {
                Ok(s) => s,
                Err(e) => {
                    if let Ok(mut slot) = self.error.lock() {
                        slot.get_or_insert(e);
                    }
                    let nan = Vec3::repeat(f64::NAN);
                    RefSample {
                        pose: nan,
                        velocity: nan,
                        acceleration: nan,
                    }
                }
            }),
        }
    }
}

/// A shared handle so that CLIK and controllers can hold the same Python reference.
struct Shared(Py<PyReference>);

impl Reference for Shared {
    fn sample(&self, t: f64) -> RefSample {
        Reference::sample(self.0.get(), t)
    }
}

#[pymethods]
impl PyReference {
    /// A constant pose (3,): (x, y, φ) in length units and rad. Raises ValueError for a
    /// wrong shape or a non-finite entry.
    #[staticmethod]
    fn constant(pose: Arr<'_>) -> PyResult<Self> {
        Ok(Self::new(RefKind::Constant(core::reference::Constant(
            vec3(&pose, "pose")?,
        ))))
    }
    /// ``offset + Σ A sin(ω t + ψ)`` per coordinate: ``offset`` (3,) a pose, ``terms`` a list
    /// of ``(coordinate, amplitude, omega, phase)`` with coordinate 0 (x), 1 (y) or 2 (φ),
    /// ω in rad/s, ψ in rad. Raises ValueError for a coordinate other than 0, 1, 2 or a
    /// non-finite number (naming the term).
    #[staticmethod]
    fn sinusoids(offset: Arr<'_>, terms: Vec<(usize, f64, f64, f64)>) -> PyResult<Self> {
        let offset = vec3(&offset, "offset")?;
        let terms = terms
            .into_iter()
            .map(
                |(coordinate, amplitude, omega, phase)| core::reference::Sine {
                    coordinate,
                    amplitude,
                    omega,
                    phase,
                },
            )
            .collect();
        core::reference::Sinusoids::new(offset, terms)
            .map(|s| Self::new(RefKind::Sinusoids(s)))
            .map_err(crate::errors::reference)
    }
    /// A quintic rest-to-rest motion from the pose ``start`` (3,) at ``t0`` (s) to ``end``
    /// (3,) over ``duration`` (s), zero velocity and acceleration at both ends, constant
    /// outside. Raises ValueError for a ``duration`` not finite and > 0, a non-finite ``t0``
    /// or a bad pose.
    #[staticmethod]
    #[pyo3(signature = (start, end, duration, t0=0.0))]
    fn quintic(start: Arr<'_>, end: Arr<'_>, duration: f64, t0: f64) -> PyResult<Self> {
        let (start, end) = (vec3(&start, "start")?, vec3(&end, "end")?);
        core::reference::Quintic::new(start, end, duration, t0)
            .map(|q| Self::new(RefKind::Quintic(q)))
            .map_err(crate::errors::reference)
    }
    /// Sampled poses (N, 3) at strictly increasing times ``t`` (N,) seconds, interpolated by
    /// natural cubic splines (continuous velocity and acceleration); constant outside. Raises
    /// ValueError for fewer than 2 samples, lengths that differ, times that do not increase
    /// or values that are not finite (naming the sample).
    #[staticmethod]
    fn sampled(t: Vec<f64>, poses: Arr<'_>) -> PyResult<Self> {
        let p = rows3(&poses, "poses")?;
        core::reference::Sampled::new(t, p.rows)
            .map(|s| Self::new(RefKind::Sampled(s)))
            .map_err(crate::errors::reference)
    }
    /// A Python callable ``t -> pose`` (3,) (velocity and acceleration by central
    /// differences, h = 1e-4 s) or ``t -> (pose, velocity, acceleration)``. Raises ValueError
    /// if ``f`` is not callable; what the callable raises (or returns that is not 3 finite
    /// numbers: ValueError) surfaces from the call that sampled it.
    #[staticmethod]
    fn callable(f: Bound<'_, PyAny>) -> PyResult<Self> {
        if !f.is_callable() {
            return Err(value("f must be callable"));
        }
        Ok(Self::new(RefKind::Callable(f.unbind())))
    }
    /// The report's references around the home pose of ``robot`` (an rpr3.Robot or an
    /// rpr3.Mechanism; default: the reference design): "test1" (constant (70, 40, −π/6)),
    /// "clik-test2", "clik-test3" (at ``at``, default home), "control-test2". Raises
    /// ValueError for an unknown name.
    #[staticmethod]
    #[pyo3(signature = (name, robot=None, at=None))]
    fn report(
        name: &str,
        robot: Option<&Bound<'_, PyAny>>,
        at: Option<(f64, f64)>,
    ) -> PyResult<Self> {
        use core::reference::report::{ReportMotion, ReportReference};
        let Some(which) = ReportReference::from_name(name) else {
            let known: Vec<&str> = ReportReference::ALL.iter().map(|r| r.name()).collect();
            return Err(value(format!(
                "unknown report reference {name:?}: {}",
                known.join(", ")
            )));
        };
        let x0 = match robot {
            None => core::Robot::reference().home_pose(),
            Some(r) => {
                if let Ok(r) = r.cast::<PyRobot>() {
                    r.get().inner.home_pose()
                } else if let Ok(m) = r.cast::<crate::family::PyMechanism>() {
                    m.get().inner.home_pose()
                } else {
                    return Err(value("robot must be an rpr3.Robot or an rpr3.Mechanism"));
                }
            }
        };
        Ok(Self::new(match which.motion(&x0, at) {
            ReportMotion::Constant(c) => RefKind::Constant(c),
            ReportMotion::Sinusoids(s) => RefKind::Sinusoids(s),
        }))
    }
    /// ``(pose, velocity, acceleration)`` at time ``t`` (s), each (3,) (length units, rad and
    /// their rates per s, s²). Raises ValueError for a non-finite or out-of-domain ``t``; the
    /// exception of a callable reference propagates.
    fn sample<'py>(
        &self,
        py: Python<'py>,
        t: f64,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        rpr3_core::domain::check_value("t", 0, t).map_err(crate::errors::kin)?;
        let s = Reference::sample(self, t);
        if let Some(e) = self.take_error() {
            return Err(e);
        }
        Ok((
            vec3_out(py, &s.pose),
            vec3_out(py, &s.velocity),
            vec3_out(py, &s.acceleration),
        ))
    }
}

/// Make a `rpr3.Reference` from what the user gave: a Reference, a callable, a (3,) pose.
fn to_reference(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<Py<PyReference>> {
    if let Ok(r) = obj.cast::<PyReference>() {
        return Ok(r.clone().unbind());
    }
    if obj.is_callable() {
        return Py::new(py, PyReference::callable(obj.clone())?);
    }
    let a: Arr<'_> = obj.extract().map_err(|_| {
        value("reference must be a rpr3.Reference, a callable t -> pose, or a (3,) pose")
    })?;
    Py::new(py, PyReference::constant(a)?)
}

fn parse_law(law: &str) -> PyResult<core::ClikLaw> {
    Ok(match law {
        "inverse" => core::ClikLaw::Inverse,
        "transpose" => core::ClikLaw::Transpose,
        "damped" => core::ClikLaw::Damped,
        other => {
            return Err(value(format!(
                "law must be \"inverse\", \"transpose\" or \"damped\", got {other:?}"
            )));
        }
    })
}

fn parse_method(m: &str) -> PyResult<core::ClikIntegrator> {
    Ok(match m {
        "euler" => core::ClikIntegrator::Euler,
        "rk4" => core::ClikIntegrator::Rk4,
        other => {
            return Err(value(format!(
                "method must be \"euler\" or \"rk4\", got {other:?}"
            )));
        }
    })
}

/// A 3×3 gain from a number (times I), a (3,) diagonal or a (3, 3) matrix.
fn gain_matrix(g: &Bound<'_, PyAny>, name: &str) -> PyResult<Mat3> {
    if let Ok(v) = g.extract::<f64>() {
        if !v.is_finite() {
            return Err(value(format!("{name} must be finite, got {v}")));
        }
        return Ok(Mat3::identity() * v);
    }
    let a: Arr<'_> = g
        .extract()
        .map_err(|_| value(format!("{name} must be a number, (3,) or (3, 3)")))?;
    let a = a.as_array();
    let m = match a.shape() {
        [3] => Mat3::from_diagonal(&Vec3::new(a[[0]], a[[1]], a[[2]])),
        [3, 3] => Mat3::from_fn(|i, j| a[[i, j]]),
        sh => {
            return Err(value(format!(
                "{name} must be a number, (3,) or (3, 3), got shape {sh:?}"
            )));
        }
    };
    if !m.iter().all(|v| v.is_finite()) {
        return Err(value(format!("{name} must be finite")));
    }
    Ok(m)
}

/// A CLIK run: numpy arrays, one row per step.
#[pyclass(name = "ClikResult", module = "rpr3", frozen)]
pub struct PyClikResult {
    pub(crate) run: core::ClikRun,
}

#[pymethods]
impl PyClikResult {
    /// Time (N,).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        scalars(py, &self.run.t)
    }
    /// x_d(t) (N, 3).
    #[getter]
    fn reference<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.run.reference)
    }
    /// The estimate x̂(t) (N, 3) (also ``pose``).
    #[getter]
    fn estimate<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.run.estimate)
    }
    /// The estimate x̂(t) (N, 3).
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.run.estimate)
    }
    /// q_d(t) (N, 3).
    #[getter]
    fn joint_reference<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.run.joint_reference)
    }
    /// e = q_d − f(x̂) (N, 3).
    #[getter]
    fn joint_error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.run.joint_error)
    }
    /// x_d − x̂ (N, 3).
    #[getter]
    fn pose_error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.run.pose_error)
    }
    /// det J_A(x̂) (N,).
    #[getter]
    fn det_jacobian<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        scalars(py, &self.run.det_jacobian)
    }
    /// "completed", "singular" (the inverse law met a singular J_A) or "diverged".
    #[getter]
    fn outcome(&self) -> &'static str {
        match self.run.outcome {
            core::ClikOutcome::Completed => "completed",
            core::ClikOutcome::Singular { .. } => "singular",
            core::ClikOutcome::Diverged { .. } => "diverged",
        }
    }
    /// How the run ended as a success or not: "reached" (its final pose within the
    /// tolerance of the reference's), "not-reached", "stopped" (``outcome`` says why) or
    /// "mode-changed" (it ended in another assembly mode than the reference's).
    #[getter]
    fn verdict(&self) -> &'static str {
        self.run.verdict.as_str()
    }
    /// True when ``verdict == "reached"``.
    #[getter]
    fn ok(&self) -> bool {
        self.run.verdict.is_success()
    }
    /// The time the run stopped early, or None.
    #[getter]
    fn stopped_at(&self) -> Option<f64> {
        match self.run.outcome {
            core::ClikOutcome::Completed => None,
            core::ClikOutcome::Singular { t, .. } | core::ClikOutcome::Diverged { t } => Some(t),
        }
    }
    fn __len__(&self) -> usize {
        self.run.t.len()
    }
}

/// Closed-loop inverse kinematics (docs/model.md §6): integrate x̂ so that f(x̂) tracks
/// q_d(t) = f(x_d(t)). ``reference``: a rpr3.Reference, a callable t -> pose, or a (3,) pose.
/// ``law``: "inverse" | "transpose" | "damped"; ``gain``: K (a number, (3,) diagonal or
/// (3, 3)); ``damping``: k of the damped law; ``method``: "euler" | "rk4"; ``start``: x̂(0)
/// (default the home pose). The inverse law stops with ``outcome == "singular"`` where
/// J_A(x̂) is singular (``singularity_threshold`` on the scale-free measure, or a sign change
/// of det J_A); a run that blows up stops with "diverged". ``dt``, ``duration`` in seconds.
/// ``tolerance``: the final pose error (length units) within which the run has reached its
/// reference (``verdict``; default 1e-4 × ``robot.length_scale``). Returns a ClikResult. Raises ValueError for bad settings or a bad reference; the exception
/// of a callable reference propagates.
#[pyfunction]
#[pyo3(signature = (robot, reference, law="inverse", gain=None, damping=clik_defaults().damping, dt=clik_defaults().dt, duration=clik_defaults().duration, method="euler", start=None, singularity_threshold=clik_defaults().singularity_threshold, tolerance=None), text_signature = "(robot, reference, law='inverse', gain=None, damping=1.0, dt=0.001, duration=10.0, method='euler', start=None, singularity_threshold=0.001, tolerance=None)")]
#[allow(clippy::too_many_arguments)]
pub fn clik(
    py: Python<'_>,
    robot: &PyRobot,
    reference: Bound<'_, PyAny>,
    law: &str,
    gain: Option<Bound<'_, PyAny>>,
    damping: f64,
    dt: f64,
    duration: f64,
    method: &str,
    start: Option<Arr<'_>>,
    singularity_threshold: f64,
    tolerance: Option<f64>,
) -> PyResult<PyClikResult> {
    let r = to_reference(py, &reference)?;
    let settings = core::ClikSettings {
        law: parse_law(law)?,
        gain: match &gain {
            Some(g) => gain_matrix(g, "gain")?,
            None => clik_defaults().gain,
        },
        damping,
        dt,
        duration,
        integrator: parse_method(method)?,
        singularity_threshold,
        start: match &start {
            Some(s) => Some(vec3(s, "start")?),
            None => None,
        },
        tolerance,
    };
    let run = core::clik(&robot.inner, &Shared(r.clone_ref(py)), &settings)
        .map_err(crate::errors::clik)?;
    if let Some(e) = r.get().take_error() {
        return Err(e);
    }
    Ok(PyClikResult { run })
}

fn check_ref_error(r: &Py<PyReference>) -> PyResult<()> {
    match r.get().take_error() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// One controller call from Python: the state `(pose, velocity)` read ([`state_args`]),
/// `control` run on it, then the first exception a callable `reference` raised meanwhile
/// (it wins over the controller's own outcome), then the controller's error mapped.
fn controller_call<T>(
    reference: &Py<PyReference>,
    pose: &Bound<'_, PyAny>,
    velocity: &Bound<'_, PyAny>,
    control: impl FnOnce(&Pose, &Vec3) -> Result<T, core::ControlError>,
) -> PyResult<T> {
    let (x, v) = state_args(pose, velocity)?;
    let out = control(&x, &v);
    check_ref_error(reference)?;
    out.map_err(crate::errors::control)
}

macro_rules! controller_common {
    ($ty:ident) => {
        #[pymethods]
        impl $ty {
            /// The forces τ (3,) along the legs at time ``t`` (s) for the measured ``pose``
            /// (3,) and ``velocity`` (3,): the controller is the ``force`` of
            /// ``rpr3.simulate``. Raises ValueError for bad arguments (a non-finite ``t``,
            /// a wrong shape), SingularityError where J_A is singular, MassMatrixError for
            /// a mass matrix that is not invertible; the exception of a callable
            /// reference propagates.
            fn __call__<'py>(
                &self,
                py: Python<'py>,
                t: f64,
                pose: Bound<'py, PyAny>,
                velocity: Bound<'py, PyAny>,
            ) -> PyResult<Bound<'py, PyArray1<f64>>> {
                let tau = controller_call(&self.reference, &pose, &velocity, |x, v| {
                    self.inner.control(t, x, v)
                })?;
                Ok(vec3_out(py, &tau))
            }
        }
    };
}

/// A controller's model: the 3-RPR `Robot` or a member of the family (`Mechanism`), each the
/// core's [`ControlModel`] (the match only forwards).
#[derive(Clone)]
pub(crate) enum AnyModel {
    Robot(core::Robot),
    Mechanism(core::Mechanism),
}

impl AnyModel {
    /// `model` as a Robot or a Mechanism, else a `ValueError` naming it.
    fn of(model: &Bound<'_, PyAny>) -> PyResult<Self> {
        if let Ok(r) = model.cast::<PyRobot>() {
            Ok(Self::Robot(r.get().inner.clone()))
        } else if let Ok(m) = model.cast::<crate::family::PyMechanism>() {
            Ok(Self::Mechanism(m.get().inner.clone()))
        } else {
            Err(value(format!(
                "model must be an rpr3.Robot or an rpr3.Mechanism, got {}",
                model
                    .get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default()
            )))
        }
    }
    /// Its legs' kinds (`"RPR"` ×3 for a Robot).
    pub(crate) fn kinds(&self) -> [&'static str; 3] {
        match self {
            Self::Robot(_) => ["RPR"; 3],
            Self::Mechanism(m) => m.kinds().map(|k| k.name()),
        }
    }
}

macro_rules! forward {
    ($self:ident, $m:ident => $e:expr) => {
        match $self {
            AnyModel::Robot($m) => $e,
            AnyModel::Mechanism($m) => $e,
        }
    };
}

impl ControlModel for AnyModel {
    fn actuated_and_jacobian(&self, pose: &Pose) -> Result<(Vec3, Mat3), core::KinematicsError> {
        forward!(self, m => ControlModel::actuated_and_jacobian(m, pose))
    }
    fn kinematic_terms(
        &self,
        pose: &Pose,
        velocity: &Vec3,
    ) -> Result<(Vec3, Mat3, Vec3), core::KinematicsError> {
        forward!(self, m => m.kinematic_terms(pose, velocity))
    }
    fn dynamic_terms(
        &self,
        pose: &Pose,
        velocity: &Vec3,
    ) -> Result<DynamicTerms, core::KinematicsError> {
        forward!(self, m => m.dynamic_terms(pose, velocity))
    }
    fn singularity_measure_at(&self, pose: &Pose, jacobian: &Mat3) -> f64 {
        forward!(self, m => m.singularity_measure_at(pose, jacobian))
    }
    fn inverse_dynamics(
        &self,
        pose: &Pose,
        velocity: &Vec3,
        acceleration: &Vec3,
        wrench: &Vec3,
    ) -> Result<Vec3, core::KinematicsError> {
        forward!(self, m => ControlModel::inverse_dynamics(m, pose, velocity, acceleration, wrench))
    }
}

/// A computed-torque controller class: the core controller `$core` on a shared reference,
/// built from `(model, reference, kp=None, kv=None)`.
macro_rules! computed_torque {
    ($(#[$doc:meta])* $ty:ident, $name:literal, $core:ident) => {
        $(#[$doc])*
        #[pyclass(name = $name, module = "rpr3", frozen)]
        pub struct $ty {
            inner: core::control::$core<Shared, AnyModel>,
            reference: Py<PyReference>,
        }

        #[pymethods]
        impl $ty {
            #[new]
            #[pyo3(signature = (model, reference, kp=None, kv=None))]
            fn new(
                py: Python<'_>,
                model: &Bound<'_, PyAny>,
                reference: Bound<'_, PyAny>,
                kp: Option<Bound<'_, PyAny>>,
                kv: Option<Bound<'_, PyAny>>,
            ) -> PyResult<Self> {
                let model = AnyModel::of(model)?;
                let r = to_reference(py, &reference)?;
                let g = gains_or_default(kp, kv)?;
                Ok(Self {
                    inner: core::control::$core {
                        model,
                        reference: Shared(r.clone_ref(py)),
                        gains: g,
                    },
                    reference: r,
                })
            }
        }
        controller_common!($ty);
    };
}

computed_torque!(
    /// Computed torque in joint space (docs/model.md §8, the report's quasi-velocity form):
    /// with an exact model the joint errors obey q̃̈ + Kv q̃̇ + Kp q̃ = 0. ``model``: the
    /// controller's model, a Robot or a Mechanism (may differ from the plant's but has its leg kinds); ``reference``: as for
    /// ``clik``; ``kp``, ``kv``: a number, (3,) or (3, 3) (default the report's 20 and 10).
    /// Call it as ``controller(t, pose, velocity)``; pass it as the ``force`` of
    /// ``rpr3.simulate`` (use ``hold=True`` for a sampled controller). Raises
    /// SingularityError where J_A is singular.
    PyJointCt,
    "JointComputedTorque",
    JointComputedTorque
);

computed_torque!(
    /// Computed torque in operational space (docs/model.md §8): F = M (ẍ_d + Kv x̃̇ + Kp x̃)
    /// + h, τ = J_A⁻ᵀ F, so that x̃̈ + Kv x̃̇ + Kp x̃ = 0 with an exact model. Arguments as
    /// for JointComputedTorque. Raises SingularityError where J_A is singular.
    PyOperationalCt,
    "OperationalComputedTorque",
    OperationalComputedTorque
);

/// The baseline: PD on the joint errors plus gravity compensation, or with
/// ``feedforward=True`` plus the reference's inverse dynamics.
#[pyclass(name = "PdGravity", module = "rpr3", frozen)]
pub struct PyPdGravity {
    inner: core::control::PdGravity<Shared, AnyModel>,
    reference: Py<PyReference>,
}

#[pymethods]
impl PyPdGravity {
    #[new]
    #[pyo3(signature = (model, reference, kp=None, kv=None, feedforward=false))]
    fn new(
        py: Python<'_>,
        model: &Bound<'_, PyAny>,
        reference: Bound<'_, PyAny>,
        kp: Option<Bound<'_, PyAny>>,
        kv: Option<Bound<'_, PyAny>>,
        feedforward: bool,
    ) -> PyResult<Self> {
        let model = AnyModel::of(model)?;
        let r = to_reference(py, &reference)?;
        let g = gains_or_default(kp, kv)?;
        Ok(Self {
            inner: core::control::PdGravity {
                model,
                reference: Shared(r.clone_ref(py)),
                gains: g,
                feedforward,
            },
            reference: r,
        })
    }
}
controller_common!(PyPdGravity);

/// One of the built-in controllers, borrowed for `rpr3.simulate`: the run calls it as a core
/// force law, with no Python call per step (unless its reference is a Python callable).
pub(crate) enum Builtin<'py> {
    Joint(PyRef<'py, PyJointCt>),
    Operational(PyRef<'py, PyOperationalCt>),
    Pd(PyRef<'py, PyPdGravity>),
    Limited(PyRefMut<'py, PyLimited>),
}

impl<'py> Builtin<'py> {
    /// `Some` when `obj` is a built-in controller.
    pub(crate) fn of(obj: &Bound<'py, PyAny>) -> PyResult<Option<Self>> {
        Ok(if let Ok(c) = obj.cast::<PyJointCt>() {
            Some(Self::Joint(c.borrow()))
        } else if let Ok(c) = obj.cast::<PyOperationalCt>() {
            Some(Self::Operational(c.borrow()))
        } else if let Ok(c) = obj.cast::<PyPdGravity>() {
            Some(Self::Pd(c.borrow()))
        } else if let Ok(c) = obj.cast::<PyLimited>() {
            Some(Self::Limited(c.try_borrow_mut()?))
        } else {
            None
        })
    }

    /// The forces at `(t, x, ẋ)` (the limited controller records its report, as a call does).
    pub(crate) fn control(
        &mut self,
        t: f64,
        pose: &Pose,
        velocity: &Vec3,
    ) -> Result<Vec3, core::ForceError> {
        match self {
            Self::Joint(c) => Ok(c.inner.control(t, pose, velocity)?),
            Self::Operational(c) => Ok(c.inner.control(t, pose, velocity)?),
            Self::Pd(c) => Ok(c.inner.control(t, pose, velocity)?),
            Self::Limited(c) => {
                let rep = c.inner.control(t, pose, velocity)?;
                c.inner.reports.push(rep);
                Ok(rep.applied)
            }
        }
    }

    /// The kinds of its model's legs (the limited controller's model is a 3-RPR).
    pub(crate) fn kinds(&self) -> [&'static str; 3] {
        match self {
            Self::Joint(c) => c.inner.model.kinds(),
            Self::Operational(c) => c.inner.model.kinds(),
            Self::Pd(c) => c.inner.model.kinds(),
            Self::Limited(_) => ["RPR"; 3],
        }
    }

    /// A `ValueError` unless its model's legs are of `plant`'s kinds (its efforts are then the
    /// plant's actuated efforts).
    pub(crate) fn check_plant(&self, plant: [&'static str; 3]) -> PyResult<()> {
        let kinds = self.kinds();
        if kinds == plant {
            Ok(())
        } else {
            Err(value(format!(
                "force: the controller's model has legs {} and the simulated robot {}: its \
                 efforts would not be this robot's actuated efforts",
                kinds.join("-"),
                plant.join("-")
            )))
        }
    }

    /// The first exception its reference raised during the run, if any.
    pub(crate) fn reference_error(&self) -> PyResult<()> {
        check_ref_error(match self {
            Self::Joint(c) => &c.reference,
            Self::Operational(c) => &c.reference,
            Self::Pd(c) => &c.reference,
            Self::Limited(c) => &c.reference,
        })
    }
}

/// `kp`, `kv` as given, the core's default gains where absent.
fn gains_or_default(kp: Option<Bound<'_, PyAny>>, kv: Option<Bound<'_, PyAny>>) -> PyResult<Gains> {
    let d = Gains::default();
    Ok(Gains {
        kp: kp.map_or(Ok(d.kp), |g| gain_matrix(&g, "kp"))?,
        kv: kv.map_or(Ok(d.kv), |g| gain_matrix(&g, "kv"))?,
    })
}

/// Operational-space computed torque under actuator limits: at each call a small QP on
/// clarabel finds the forces closest to the computed-torque ones in the metric of the
/// task-space inertia, inside ``±force_limit`` (or ``force_min``/``force_max``, (3,)) and
/// keeping the legs' predicted lengths (``horizon`` seconds ahead) inside the strokes.
/// ``reports`` holds, per call, the time, the unconstrained and applied forces and which
/// limits were active.
#[pyclass(name = "LimitedOperational", module = "rpr3", unsendable)]
pub struct PyLimited {
    inner: core::control::LimitedOperational<Shared>,
    reference: Py<PyReference>,
}

#[pymethods]
impl PyLimited {
    #[new]
    #[pyo3(signature = (model, reference, force_limit=None, kp=None, kv=None, *, force_min=None, force_max=None, horizon=ForceLimits::DEFAULT_HORIZON), text_signature = "(model, reference, force_limit=None, kp=None, kv=None, *, force_min=None, force_max=None, horizon=0.05)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        model: &PyRobot,
        reference: Bound<'_, PyAny>,
        force_limit: Option<f64>,
        kp: Option<Bound<'_, PyAny>>,
        kv: Option<Bound<'_, PyAny>>,
        force_min: Option<Arr<'_>>,
        force_max: Option<Arr<'_>>,
        horizon: f64,
    ) -> PyResult<Self> {
        let r = to_reference(py, &reference)?;
        let g = gains_or_default(kp, kv)?;
        let force_min = force_min.map(|m| vec3(&m, "force_min")).transpose()?;
        let force_max = force_max.map(|m| vec3(&m, "force_max")).transpose()?;
        let lim = ForceLimits::from_options(force_limit, force_min, force_max, horizon)
            .map_err(crate::errors::force_limits)?;
        let inner = core::control::OperationalComputedTorque {
            model: model.inner.clone(),
            reference: Shared(r.clone_ref(py)),
            gains: g,
        };
        Ok(Self {
            inner: core::control::LimitedOperational::new(inner, lim),
            reference: r,
        })
    }

    /// The forces τ (3,) along the legs at time ``t`` (s) for the measured ``pose`` (3,) and
    /// ``velocity`` (3,), inside the limits; the call's report is appended to ``reports``.
    /// Raises ValueError for bad arguments, SingularityError where J_A is singular,
    /// QpInfeasibleError when the QP has no solution; the exception of a callable reference
    /// propagates.
    fn __call__<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        pose: Bound<'py, PyAny>,
        velocity: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let inner = &mut self.inner;
        let rep = controller_call(&self.reference, &pose, &velocity, |x, v| {
            inner.control(t, x, v)
        })?;
        self.inner.reports.push(rep);
        Ok(vec3_out(py, &rep.applied))
    }

    /// The per-call reports as a dict of arrays: ``t`` (N,), ``unconstrained`` and
    /// ``applied`` (N, 3), ``force_active`` and ``stroke_active`` (N, 3) bool,
    /// ``stroke_infeasible`` (N,) bool.
    #[getter]
    fn reports<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        limit_dict(py, &self.inner.reports)
    }
}

fn limit_dict<'py>(
    py: Python<'py>,
    reps: &[core::control::LimitReport],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = reps.len();
    d.set_item(
        "t",
        Array1::from_iter(reps.iter().map(|r| r.t)).into_pyarray(py),
    )?;
    d.set_item(
        "unconstrained",
        rows(
            py,
            &reps.iter().map(|r| r.unconstrained).collect::<Vec<_>>(),
        ),
    )?;
    d.set_item(
        "applied",
        rows(py, &reps.iter().map(|r| r.applied).collect::<Vec<_>>()),
    )?;
    d.set_item(
        "force_active",
        Array2::from_shape_fn((n, 3), |(i, k)| reps[i].force_active[k]).into_pyarray(py),
    )?;
    d.set_item(
        "stroke_active",
        Array2::from_shape_fn((n, 3), |(i, k)| reps[i].stroke_active[k]).into_pyarray(py),
    )?;
    d.set_item(
        "stroke_infeasible",
        Array1::from_iter(reps.iter().map(|r| r.stroke_infeasible)).into_pyarray(py),
    )?;
    Ok(d)
}

/// The result of ``rpr3.run_scenario``: numpy arrays, one row per step, and ``summary``.
#[pyclass(name = "ScenarioResult", module = "rpr3", frozen)]
pub struct PyScenarioResult {
    pub(crate) inner: core::scenario::ScenarioResult,
}

#[pymethods]
impl PyScenarioResult {
    /// Scenario name.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }
    /// Time (N,).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        scalars(py, &self.inner.t)
    }
    /// x_d(t) (N, 3).
    #[getter]
    fn reference<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.reference)
    }
    /// The CLIK estimate or the simulated pose (N, 3).
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.pose)
    }
    /// x_d − x (N, 3).
    #[getter]
    fn pose_error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.pose_error)
    }
    /// q_d − q (N, 3).
    #[getter]
    fn joint_error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.joint_error)
    }
    /// Leg lengths (N, 3).
    #[getter]
    fn leg_lengths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.leg_lengths)
    }
    /// det J_A (N,).
    #[getter]
    fn det_jacobian<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        scalars(py, &self.inner.det_jacobian)
    }
    /// Actuator forces (N, 3); (0, 3) for CLIK.
    #[getter]
    fn force<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.force)
    }
    /// The force-limited controller's per-step reports (a dict, empty arrays otherwise).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        limit_dict(py, &self.inner.limits)
    }
    /// "completed", or why the run stopped early.
    #[getter]
    fn outcome(&self) -> &str {
        &self.inner.outcome
    }
    /// How the run ended as a success or not: "reached" (its final pose within ``tolerance``
    /// of the reference's), "not-reached", "stopped" (``outcome`` says why) or
    /// "mode-changed" (it ended in another assembly mode than the reference's).
    #[getter]
    fn verdict(&self) -> &'static str {
        self.inner.verdict.as_str()
    }
    /// True when ``verdict == "reached"``.
    #[getter]
    fn ok(&self) -> bool {
        self.inner.verdict.is_success()
    }
    /// The ``rpr3`` command's exit status for this verdict: 0 reached, 3 not reached, 4 another
    /// assembly mode, 5 stopped.
    #[getter]
    fn exit_code(&self) -> i32 {
        self.inner.verdict.exit_code()
    }
    /// The verdict's tolerance on the final pose error ‖(x̃, ỹ, ℓ φ̃)‖ (length units).
    #[getter]
    fn tolerance(&self) -> f64 {
        self.inner.tolerance
    }
    /// ``final_error``, ``peak_error`` (‖(x̃, ỹ, ℓ φ̃)‖, ℓ = platform_radius),
    /// ``settling_time`` (to 1 % of the initial error; None if it never settles or starts at
    /// zero), ``min_abs_det``, ``peak_force``, ``limits_active_fraction``.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        crate::convert::fields_dict!(
            py,
            self.inner.summary,
            [
                final_error,
                peak_error,
                settling_time,
                min_abs_det,
                peak_force,
                limits_active_fraction
            ]
        )
    }
    fn __len__(&self) -> usize {
        self.inner.t.len()
    }
    fn __repr__(&self) -> String {
        format!(
            "ScenarioResult({:?}, {} samples, {}, {})",
            self.inner.name,
            self.inner.t.len(),
            self.inner.outcome,
            self.inner.verdict
        )
    }
}

/// The names of the report's scenarios (for ``run_scenario``), a list of str.
#[pyfunction]
pub fn scenarios() -> Vec<&'static str> {
    core::scenario::SCENARIOS.to_vec()
}

/// The core's table of the report's scenarios, in ``scenarios()``' order: a list of dicts
/// ``{"name", "description", "kind" ("clik" | "joint" | "operational"), "reference" (a name
/// of ``Reference.report``), "duration" [s], "gain" (CLIK's K = gain·I, or None), "kp", "kv"
/// (the controllers' gains, or None), "force_limit" (or None)}``.
#[pyfunction]
pub fn scenario_table(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    core::scenario::SCENARIO_TABLE
        .iter()
        .map(|s| {
            let d = PyDict::new(py);
            d.set_item("name", s.name)?;
            d.set_item("description", s.description)?;
            d.set_item("kind", s.kind.name())?;
            d.set_item("reference", s.reference.name())?;
            d.set_item("duration", s.duration)?;
            d.set_item("gain", s.gain)?;
            d.set_item("kp", s.kp)?;
            d.set_item("kv", s.kv)?;
            d.set_item("force_limit", s.force_limit)?;
            Ok(d)
        })
        .collect()
}

/// Run a named scenario of the report (see ``scenarios()``) on ``robot`` (default: the
/// reference design), with optional overrides: ``law``, ``gain``, ``damping``, ``dt``,
/// ``duration``, ``method`` ("euler" | "rk4"), ``at`` ((x, y) of clik-test3), ``kp``, ``kv``,
/// ``force_limit``, ``model`` (the controller's robot model, for a mismatch study); None
/// keeps the scenario's own; ``tolerance``: the final pose error (length units) within which
/// the run has reached its reference (default 1e-4 × ``robot.length_scale``). Returns a
/// ScenarioResult (a run that stops early says why in ``outcome``; ``verdict`` says whether
/// it succeeded). Raises ValueError for an unknown scenario or an override out of range.
#[pyfunction]
#[pyo3(signature = (name, robot=None, *, law=None, gain=None, damping=None, dt=None, duration=None, method=None, at=None, kp=None, kv=None, force_limit=None, model=None, tolerance=None))]
#[allow(clippy::too_many_arguments)]
pub fn run_scenario(
    py: Python<'_>,
    name: &str,
    robot: Option<&PyRobot>,
    law: Option<&str>,
    gain: Option<f64>,
    damping: Option<f64>,
    dt: Option<f64>,
    duration: Option<f64>,
    method: Option<&str>,
    at: Option<(f64, f64)>,
    kp: Option<f64>,
    kv: Option<f64>,
    force_limit: Option<f64>,
    model: Option<&PyRobot>,
    tolerance: Option<f64>,
) -> PyResult<PyScenarioResult> {
    let options = core::scenario::ScenarioOptions {
        law: law.map(parse_law).transpose()?,
        gain,
        damping,
        dt,
        duration,
        method: method.map(parse_method).transpose()?,
        at,
        kp,
        kv,
        force_limit,
        model: model.map(|m| m.inner.clone()),
        tolerance,
    };
    let plant = robot
        .map(|r| r.inner.clone())
        .unwrap_or_else(core::Robot::reference);
    let inner = py
        .detach(|| core::scenario::run_scenario(name, &plant, &options))
        .map_err(crate::errors::scenario)?;
    Ok(PyScenarioResult { inner })
}

/// Add this family to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyReference>()?;
    m.add_class::<PyClikResult>()?;
    m.add_class::<PyJointCt>()?;
    m.add_class::<PyOperationalCt>()?;
    m.add_class::<PyPdGravity>()?;
    m.add_class::<PyLimited>()?;
    m.add_class::<PyScenarioResult>()?;
    m.add_function(wrap_pyfunction!(clik, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_table, m)?)?;
    m.add_function(wrap_pyfunction!(run_scenario, m)?)?;
    Ok(())
}
