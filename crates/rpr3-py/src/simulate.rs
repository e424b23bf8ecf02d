//! `rpr3.simulate` and `rpr3.Trajectory`.

use crate::convert::{Arr, rows_array as rows, rows3, scalars_array as scalars, vec3, vec3_out};
use crate::errors::value;
use crate::robot::PyRobot;
use numpy::ndarray::Array3;
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayLike1};
use pyo3::prelude::*;
use rpr3_core as core;
use rpr3_core::reference::HeldForces;
use rpr3_core::{ForceError, Pose, Vec3};

/// The core's default settings of a run, whose fields are `rpr3.simulate`'s defaults.
pub(crate) fn defaults() -> core::SimulationSettings {
    core::SimulationSettings::default()
}

/// The core's default tolerances of the adaptive integrator.
pub(crate) fn adaptive() -> core::integrate::AdaptiveSettings {
    core::integrate::AdaptiveSettings::default()
}

/// A simulated run: one sample per output time t_k = k·dt, as numpy arrays.
#[pyclass(name = "Trajectory", module = "rpr3", frozen)]
pub struct PyTrajectory {
    pub inner: core::Trajectory,
}

/// The storage of the last dropped trajectory (of at most [`SPARE_MAX_SAMPLES`]), kept for the
/// next run without a log: glibc returns a freed run's pages to the system, and a new run of
/// 20 000 samples then pays about 1 300 page faults (1.8 ms of a 14 ms run, measured). The
/// trajectories users hold are never touched: only the storage of one Python has freed.
static SPARE: std::sync::Mutex<Option<core::Trajectory>> = std::sync::Mutex::new(None);

/// The largest storage kept in [`SPARE`]: 2¹⁷ samples (about 40 MB).
const SPARE_MAX_SAMPLES: usize = 1 << 17;

impl Drop for PyTrajectory {
    fn drop(&mut self) {
        let capacity = self.inner.t.capacity();
        if capacity > SPARE_MAX_SAMPLES {
            return;
        }
        if let Ok(mut spare) = SPARE.try_lock() {
            if spare.as_ref().is_none_or(|s| s.t.capacity() < capacity) {
                *spare = Some(std::mem::take(&mut self.inner));
            }
        }
    }
}

/// A trajectory to simulate into: the spare storage if there is one.
pub(crate) fn spare_trajectory() -> core::Trajectory {
    SPARE
        .try_lock()
        .ok()
        .and_then(|mut s| s.take())
        .unwrap_or_default()
}

#[pymethods]
impl PyTrajectory {
    /// Time (N,).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        scalars(py, &self.inner.t)
    }
    /// Platform pose (N, 3).
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.pose)
    }
    /// Platform velocity (N, 3).
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.velocity)
    }
    /// Platform acceleration (N, 3).
    #[getter]
    fn acceleration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.acceleration)
    }
    /// Leg lengths q (N, 3).
    #[getter]
    fn leg_lengths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.leg_lengths)
    }
    /// Leg rates q̇ (N, 3).
    #[getter]
    fn leg_rates<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.leg_rates)
    }
    /// Base joint angles θ_i (absolute leg angles) (N, 3).
    #[getter]
    fn base_angles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.base_angles)
    }
    /// Platform joint angles γ_i = θ_i − φ (N, 3).
    #[getter]
    fn platform_angles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.platform_angles)
    }
    /// Actuator forces τ (N, 3).
    #[getter]
    fn force<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.inner.force)
    }
    /// Joint reactions (N, 3, 2): the force leg i exerts on the platform, base frame.
    #[getter]
    fn reactions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        let r = &self.inner.reactions;
        Array3::from_shape_fn((r.len(), 3, 2), |(n, i, k)| r[n][i][k]).into_pyarray(py)
    }
    /// Kinetic energy (N,).
    #[getter]
    fn kinetic_energy<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        scalars(py, &self.inner.kinetic_energy)
    }
    /// Gravity's potential energy (N,).
    #[getter]
    fn potential_energy<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        scalars(py, &self.inner.potential_energy)
    }
    /// det J_A (N,).
    #[getter]
    fn det_jacobian<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        scalars(py, &self.inner.det_jacobian)
    }
    /// Loop-closure residual ‖Φ‖ (N,); 0 for the minimal form.
    #[getter]
    fn closure_residual<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        scalars(py, &self.inner.closure_residual)
    }
    /// Accepted and rejected steps of the adaptive integrator, (accepted, rejected).
    #[getter]
    fn steps(&self) -> (usize, usize) {
        (self.inner.stats.accepted, self.inner.stats.rejected)
    }
    fn __len__(&self) -> usize {
        self.inner.len()
    }
    fn __repr__(&self) -> String {
        let n = self.inner.len();
        let end = self.inner.t.last().copied().unwrap_or(0.0);
        format!("Trajectory({n} samples, t = 0 … {end})")
    }
}

/// Simulate ``robot`` from ``pose0``, ``velocity0`` for ``duration`` under ``force``, recording
/// every ``dt``.
///
/// ``force``: a callable ``(t, pose, velocity) -> (3,)`` (called at every integrator stage,
/// or once per step with ``hold=True``), a constant (3,) array, or an (N, 3) array of samples
/// held over each step (N ≥ the number of steps; sample k acts on [k·dt, (k+1)·dt)).
/// ``method``: "rk4" (fixed step dt) or "dopri5" (Dormand–Prince 5(4), ``rtol``/``atol``,
/// adaptive between output times). ``form``: "minimal", "kkt" or "quasi" (the 9-coordinate
/// forms are stabilised by ``baumgarte`` = (α, β) and, if ``projection``, projected onto the
/// constraints after every step). ``enforce_strokes``: stop when a leg leaves its stroke.
///
/// Returns a Trajectory. A run that leaves the valid region raises WorkspaceError (a stroke
/// left, a leg of zero length) or SimulationError (a non-finite state, an integrator
/// failure, a singularity in the quasi form), with the samples recorded so far in the
/// exception's ``trajectory`` attribute and the time in ``time``. An exception raised by the
/// force callable propagates unchanged.
///
/// ``log``: a path (str or os.PathLike) or an ``rpr3.Logger``: the run is written into an MCAP
/// log step by step as it goes (a path gets a log of its own, closed with the run's outcome).
/// ``live``: True (port 8765), a port, or an ``rpr3.LiveServer``: the run is served to Foxglove
/// as it goes ("Open connection → ws://localhost:8765"), paced to wall time at the server's
/// speed (True and a port: real time, the server stopped after the run).
#[pyfunction]
#[pyo3(signature = (robot, pose0, velocity0, force=None, duration=defaults().duration, dt=defaults().dt, method="rk4", form="minimal", *, rtol=adaptive().rtol, atol=adaptive().atol, baumgarte=(defaults().baumgarte.alpha, defaults().baumgarte.beta), projection=defaults().projection, enforce_strokes=defaults().enforce_strokes, hold=defaults().force_sampling == core::ForceSampling::ZeroOrderHold, wrench=None, log=None, live=None), text_signature = "(robot, pose0, velocity0, force=None, duration=1.0, dt=0.001, method='rk4', form='minimal', *, rtol=1e-09, atol=1e-12, baumgarte=(10.0, 10.0), projection=True, enforce_strokes=True, hold=False, wrench=None, log=None, live=None)")]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    pose0: Arr<'py>,
    velocity0: Arr<'py>,
    force: Option<Bound<'py, PyAny>>,
    duration: f64,
    dt: f64,
    method: &str,
    form: &str,
    rtol: f64,
    atol: f64,
    baumgarte: (f64, f64),
    projection: bool,
    enforce_strokes: bool,
    hold: bool,
    wrench: Option<Arr<'py>>,
    log: Option<Bound<'py, PyAny>>,
    live: Option<Bound<'py, PyAny>>,
) -> PyResult<PyTrajectory> {
    let x0 = vec3(&pose0, "pose0")?;
    let v0 = vec3(&velocity0, "velocity0")?;
    let method = method_arg(method, rtol, atol)?;
    let form = match form {
        "minimal" => core::Form::Minimal,
        "kkt" => core::Form::Kkt,
        "quasi" => core::Form::Quasi,
        f => {
            return Err(value(format!(
                "form must be \"minimal\", \"kkt\" or \"quasi\", got {f:?}"
            )));
        }
    };
    let mut settings = core::SimulationSettings {
        dt,
        duration,
        method,
        form,
        baumgarte: core::Baumgarte {
            alpha: baumgarte.0,
            beta: baumgarte.1,
        },
        projection,
        enforce_strokes,
        force_sampling: if hold {
            core::ForceSampling::ZeroOrderHold
        } else {
            core::ForceSampling::Continuous
        },
        wrench: match &wrench {
            Some(w) => vec3(w, "wrench")?,
            None => Vec3::zeros(),
        },
    };
    core::reference::output_steps(duration, dt).map_err(crate::errors::held)?;
    let r = &robot.inner;
    let mut log = crate::log::LogTarget::new(log.as_ref(), live.as_ref(), r)?;
    let mut log_error = None;
    let logger = log.logger();
    let builtin = match &force {
        Some(f) => crate::control::Builtin::of(f)?,
        None => None,
    };
    if let Some(b) = &builtin {
        b.check_plant(["RPR"; 3])?;
    }
    let result = match force {
        // A built-in controller: the whole loop in Rust, no Python call per step.
        Some(_) if builtin.is_some() => {
            let mut c = builtin.expect("checked");
            let law = |t: f64, x: &Pose, v: &Vec3| c.control(t, x, v);
            let res =
                crate::log::simulate_logged(logger, &mut log_error, r, &x0, &v0, law, &settings);
            if let Err(e) = c.reference_error() {
                let _ = log.finish(&res, log_error);
                return Err(e);
            }
            res
        }
        Some(f) if f.is_callable() => {
            let mut err: Option<PyErr> = None;
            let law = |t: f64, x: &Pose, v: &Vec3| call_force(py, &f, "force", t, x, v, &mut err);
            let res =
                crate::log::simulate_logged(logger, &mut log_error, r, &x0, &v0, law, &settings);
            if let Some(e) = err {
                let _ = log.finish(&res, log_error); // the callable's exception comes first
                return Err(e);
            }
            res
        }
        other => {
            let law = match &other {
                None => HeldForces::constant(Vec3::zeros()),
                Some(obj) => {
                    let a: Arr<'py> = obj.extract().map_err(|_| {
                        value("force must be a callable, a (3,) array or an (N, 3) array")
                    })?;
                    let f = rows3(&a, "force")?;
                    if f.batch {
                        HeldForces::new(f.rows, dt, duration).map_err(crate::errors::held)?
                    } else {
                        HeldForces::constant(f.rows[0])
                    }
                }
            };
            // Held forces are read once a step (see `HeldForces`): a sample acts on its whole
            // step, and a constant gives the run of every-stage sampling bit for bit.
            settings.force_sampling = core::ForceSampling::ZeroOrderHold;
            py.detach(|| {
                crate::log::simulate_logged(logger, &mut log_error, r, &x0, &v0, law, &settings)
            })
        }
    };
    log.finish(&result, log_error)?;
    match result {
        Ok(inner) => Ok(PyTrajectory { inner }),
        Err(failure) => Err(crate::errors::simulation(py, *failure)),
    }
}

/// One call of a Python force law `f(t, x, v) -> (3,)` (`name` the argument, for messages):
/// its value, or a [`ForceError`] with the Python exception kept in `err` (the first one), so
/// that the run stops and the caller re-raises it unchanged.
pub(crate) fn call_force(
    py: Python<'_>,
    f: &Bound<'_, PyAny>,
    name: &str,
    t: f64,
    x: &Pose,
    v: &Vec3,
    err: &mut Option<PyErr>,
) -> Result<Vec3, ForceError> {
    let call = || -> PyResult<Vec3> {
        let (xa, va) = (vec3_out(py, x), vec3_out(py, v));
        let out = f.call1((t, xa, va))?;
        let a: PyArrayLike1<'_, f64, AllowTypeChange> = out.extract().map_err(|_| {
            value(format!(
                "the {name} callable must return 3 numbers, got {}",
                out.repr().map(|r| r.to_string()).unwrap_or_default()
            ))
        })?;
        let a = a.as_array();
        if a.len() != 3 {
            return Err(value(format!(
                "the {name} callable must return shape (3,), got ({},)",
                a.len()
            )));
        }
        Ok(Vec3::new(a[0], a[1], a[2]))
    };
    call().map_err(|e| {
        let msg = e.to_string();
        err.get_or_insert(e);
        ForceError(msg)
    })
}

/// The `method` argument (`"rk4"` or `"dopri5"` with `rtol`, `atol`).
pub(crate) fn method_arg(method: &str, rtol: f64, atol: f64) -> PyResult<core::Method> {
    match method {
        "rk4" => Ok(core::Method::Rk4),
        "dopri5" => Ok(core::Method::DormandPrince(
            core::integrate::AdaptiveSettings {
                rtol,
                atol,
                ..Default::default()
            },
        )),
        m => Err(value(format!(
            "method must be \"rk4\" or \"dopri5\", got {m:?}"
        ))),
    }
}
