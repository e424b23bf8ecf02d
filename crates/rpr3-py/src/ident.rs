//! The submodule `rpr3.ident`: bindings of `rpr3_core::ident` (argument conversion, error
//! mapping, GIL release). It is registered in `sys.modules` as `rpr3.ident`, so that
//! `import rpr3.ident` and `from rpr3.ident import X` find it; its one pure-Python helper,
//! `track_pendulum`, is added by `rpr3/__init__.py` from `rpr3/_ident.py`.

use crate::convert::{
    Arr, dmat_out as dmat, per_motion, rows_array as rows_arr, rows3, scalars_array as vec1, series,
};
use crate::errors::{ident as ident_err, value};
use crate::robot::PyRobot;
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use rpr3_core::ident as core;
use rpr3_core::{ForceError, Pose, Vec3};

/// The submodule's docstring (`help(rpr3.ident)`; its example runs in the tests).
const DOC: &str = r#"Identifiability and identification of dynamic parameters (docs/model.md §7, §9; the report's ch. 5).

The report's one-link pendulum ``τ = π1·θ̈ + π2·cos θ`` (``π1 = m·d² + I_z1``, ``π2 = m·g·d``):

- :func:`pendulum_observability`: the observability codistribution of the system augmented
  with its parameters, exact (forward-mode automatic differentiation in the core), with its
  rank and kernel by SVD.
- :class:`Pendulum` (its model and simulation), :func:`reconstruct_pendulum` (the algebraic
  reconstruction of ``(π1, π2)`` from ``y, ẏ, ÿ, y⃛`` and ``τ, τ̇``, derivatives by
  Savitzky–Golay), :class:`LinearizingController` and :func:`track_pendulum` (input–state
  linearisation).

The 3-RPR: its dynamics is linear in the parameters (per leg ``a, m2, m2·d2`` — and ``m1·d1``
with gravity —, the platform's ``m_E, I_E``, optionally the friction coefficients):

- :func:`regressor`: ``τ = Y·π + offset`` at states; :func:`parameter_values`: the
  description's ``π``;
- :func:`base_parameters`: the identifiable combinations (rank, condition number);
- :func:`design_excitation`: a sum-of-sinusoids trajectory with a well-conditioned regressor;
- :func:`identify`: ordinary and physically consistent (second-order-cone constrained) least
  squares from a record of poses and forces.

>>> import numpy as np, rpr3
>>> from rpr3 import ident
>>> o = ident.pendulum_observability([0.35, 4.905, 0.4, 1.2])
>>> o.rank, o.rows
(4, ['dh', 'dLfh', 'dLf2h', 'dLgLfh', 'dLf3h'])
>>> ident.pendulum_observability([0.35, 4.905, 0.4, 1.2], autonomous=True).rank
3

Bad arguments raise ``ValueError`` naming the argument; data that do not excite the
parameters, or a failure of the conic solver, raise :class:`IdentificationError` (an
:class:`rpr3.Error`); a singular sample raises :class:`rpr3.SingularityError` naming its row.
"#;

/// The core's defaults of the functions below.
fn observability() -> core::pendulum::ObservabilitySettings {
    core::pendulum::ObservabilitySettings::default()
}
fn input() -> core::PendulumInput {
    core::PendulumInput::default()
}
fn reconstruction() -> core::ReconstructionSettings {
    core::ReconstructionSettings::default()
}
fn pendulum_run() -> core::PendulumSettings {
    core::PendulumSettings::default()
}
fn excitation() -> core::ExcitationSettings {
    core::ExcitationSettings::default()
}
fn identification() -> core::IdentificationSettings {
    core::IdentificationSettings::default()
}

/// `(N, 3)` rows (a single `(3,)` is one row).
fn batch(arr: &Arr<'_>, name: &str) -> PyResult<Vec<Vec3>> {
    Ok(rows3(arr, name)?.rows)
}

/// The core's default parameter options (each leg its own parameters, no friction).
fn options() -> core::ParameterOptions {
    core::ParameterOptions::default()
}

/// The options for `shared` (one set of leg parameters) and `friction`.
fn options_for(shared: bool, friction: bool) -> core::ParameterOptions {
    core::ParameterOptions {
        shared_legs: shared,
        friction,
    }
}

// ----------------------------------------------------------------------------------------
// The pendulum.

/// The observability study of the pendulum's augmented system at one point (see
/// ``rpr3.ident.pendulum_observability``).
#[pyclass(name = "PendulumObservability", module = "rpr3.ident", frozen)]
pub struct PyObservability {
    inner: core::Observability,
}

#[pymethods]
impl PyObservability {
    /// The codistribution's generators, one row per Lie derivative, (rows, n).
    #[getter]
    fn matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        dmat(py, &self.inner.matrix)
    }
    /// The rows' names: "dh", "dLfh", "dLf2h", "dLgLfh", ….
    #[getter]
    fn rows(&self) -> Vec<String> {
        self.inner.rows.clone()
    }
    /// Singular values of ``matrix``, decreasing.
    #[getter]
    fn singular_values<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.singular_values)
    }
    /// Rank of ``matrix`` to the tolerance.
    #[getter]
    fn rank(&self) -> usize {
        self.inner.rank
    }
    /// Orthonormal basis of the kernel, as columns, (n, n - rank).
    #[getter]
    fn kernel<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        dmat(py, &self.inner.kernel)
    }
    /// ∂(y, ẏ, …, y⁽ⁿ⁻¹⁾)/∂ξ at the given input (τ, τ̇, τ̈), (n, n).
    #[getter]
    fn input_matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        dmat(py, &self.inner.input_matrix)
    }
    /// Singular values of ``input_matrix``.
    #[getter]
    fn input_singular_values<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.input_singular_values)
    }
    /// Rank of ``input_matrix``.
    #[getter]
    fn input_rank(&self) -> usize {
        self.inner.input_rank
    }
    /// Kernel basis of ``input_matrix``, as columns.
    #[getter]
    fn input_kernel<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        dmat(py, &self.inner.input_kernel)
    }
    /// Linear parametrisation: (det D11, det D21, det D31); None for the physical one.
    #[getter]
    fn minors<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.minors.map(|m| vec1(py, &m))
    }
    /// The relative rank tolerance used.
    #[getter]
    fn tolerance(&self) -> f64 {
        self.inner.tolerance
    }
    fn __repr__(&self) -> String {
        format!(
            "PendulumObservability(rank {} of {}, {} rows)",
            self.inner.rank,
            self.inner.matrix.ncols(),
            self.inner.matrix.nrows()
        )
    }
}

/// The observability codistribution of the pendulum's augmented system at ``xi``.
///
/// ``parametrization="linear"``: ``xi = (π1, π2, θ, θ̇)``; ``"physical"``:
/// ``xi = (m, d, I_z1, θ, θ̇)`` with ``gravity`` (m/s²) known. The rows of ``matrix`` are the
/// differentials of the report's Lie derivatives — linear ``dh, dL_f h, dL_f²h, dL_gL_f h,
/// dL_f³h`` (eq. 5.6), physical those and ``dL_f⁴h, dL_gL_f³h`` (eq. 5.8) — or, with
/// ``order=k``, of every Lie word in ``f`` and ``g`` of length ≤ k. ``autonomous=True``
/// (``τ ≡ 0``) keeps the drift's words only. ``rank`` counts singular values above
/// ``tol·σ_max``; ``kernel`` holds an orthonormal basis of the indistinguishable directions
/// as columns. ``input_matrix`` is ``∂(y, ẏ, …, y⁽ⁿ⁻¹⁾)/∂ξ`` along the input ``(tau,
/// tau_dot, tau_ddot)`` (N·m, N·m/s, N·m/s²) — the Jacobian the algebraic reconstruction
/// inverts, with ``det = τ·det D31 + τ̇·det D11`` in the linear case; ``minors`` are the
/// report's ``(det D11, det D21, det D31)``. Returns a PendulumObservability. Raises
/// ValueError for a ``xi`` of the wrong length or not finite, an unknown parametrization,
/// an ``order`` out of range or a ``tol`` outside (0, 1).
#[pyfunction]
#[pyo3(signature = (xi, tau=input().tau, tau_dot=input().tau_dot, parametrization="linear", autonomous=observability().autonomous, *, tau_ddot=input().tau_ddot, gravity=core::Pendulum::STANDARD_GRAVITY, order=None, tol=observability().tolerance), text_signature = "(xi, tau=1.0, tau_dot=0.0, parametrization='linear', autonomous=False, *, tau_ddot=0.0, gravity=9.81, order=None, tol=1e-09)")]
#[allow(clippy::too_many_arguments)]
fn pendulum_observability(
    py: Python<'_>,
    xi: Arr<'_>,
    tau: f64,
    tau_dot: f64,
    parametrization: &str,
    autonomous: bool,
    tau_ddot: f64,
    gravity: f64,
    order: Option<usize>,
    tol: f64,
) -> PyResult<PyObservability> {
    let xi = series(&xi, "xi")?;
    let kind = match parametrization {
        "linear" => core::Parametrization::Linear,
        "physical" => core::Parametrization::Physical { gravity },
        p => {
            return Err(value(format!(
                "parametrization must be \"linear\" or \"physical\", got {p:?}"
            )));
        }
    };
    let s = core::pendulum::ObservabilitySettings {
        autonomous,
        order,
        tolerance: tol,
    };
    let u = core::PendulumInput {
        tau,
        tau_dot,
        tau_ddot,
    };
    core::pendulum_observability(&xi, kind, &u, &s)
        .map(|inner| PyObservability { inner })
        .map_err(|e| ident_err(py, e))
}

/// The report's one-link pendulum τ = π1·θ̈ + π2·cos θ (π1 = m·d² + I_z1, π2 = m·g·d).
#[pyclass(name = "Pendulum", module = "rpr3.ident", frozen)]
pub struct PyPendulum {
    inner: core::Pendulum,
}

/// A simulated pendulum run: one sample per output time.
#[pyclass(name = "PendulumTrajectory", module = "rpr3.ident", frozen)]
pub struct PyPendulumTrajectory {
    inner: core::PendulumTrajectory,
}

#[pymethods]
impl PyPendulumTrajectory {
    /// Time (N,).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.t)
    }
    /// The angle θ (N,), rad.
    #[getter]
    fn theta<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.theta)
    }
    /// The angular rate θ̇ (N,), rad/s.
    #[getter]
    fn theta_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.theta_dot)
    }
    /// The angular acceleration θ̈ (N,), rad/s².
    #[getter]
    fn theta_ddot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.theta_ddot)
    }
    /// The torque τ applied (N,), N·m.
    #[getter]
    fn torque<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.torque)
    }
    fn __len__(&self) -> usize {
        self.inner.t.len()
    }
}

#[pymethods]
impl PyPendulum {
    /// From the linear parameters π1 > 0 (kg·m²), π2 (N·m). Raises ValueError for π1 ≤ 0
    /// or a non-finite value.
    #[new]
    fn new(py: Python<'_>, pi1: f64, pi2: f64) -> PyResult<Self> {
        core::Pendulum::new(pi1, pi2)
            .map(|inner| Self { inner })
            .map_err(|e| ident_err(py, e))
    }
    /// From mass m > 0 (kg), centre-of-mass distance d (m), inertia I_z1 ≥ 0 (kg·m²) and
    /// gravity g (m/s²). Raises ValueError for m ≤ 0, I_z1 < 0, m·d² + I_z1 = 0 or a
    /// non-finite value.
    #[staticmethod]
    #[pyo3(signature = (mass, distance, inertia, gravity=core::Pendulum::STANDARD_GRAVITY), text_signature = "(mass, distance, inertia, gravity=9.81)")]
    fn physical(
        py: Python<'_>,
        mass: f64,
        distance: f64,
        inertia: f64,
        gravity: f64,
    ) -> PyResult<Self> {
        core::Pendulum::physical(mass, distance, inertia, gravity)
            .map(|inner| Self { inner })
            .map_err(|e| ident_err(py, e))
    }
    /// π1 = m·d² + I_z1.
    #[getter]
    fn pi1(&self) -> f64 {
        self.inner.pi1()
    }
    /// π2 = m·g·d.
    #[getter]
    fn pi2(&self) -> f64 {
        self.inner.pi2()
    }
    /// θ̈ = (τ − π2·cos θ)/π1 (rad/s²) at θ (rad) under τ (N·m). Raises ValueError for an
    /// argument that is not finite or exceeds 1e15 in magnitude, NumericalError if the result
    /// is not finite.
    fn acceleration(&self, theta: f64, tau: f64) -> PyResult<f64> {
        crate::errors::check_args(&[("theta", theta), ("tau", tau)])?;
        crate::errors::finite_result("acceleration", self.inner.acceleration(theta, tau))
    }
    /// τ = π1·θ̈ + π2·cos θ (N·m) at θ (rad) and θ̈ (rad/s²). Raises ValueError for an
    /// argument that is not finite or exceeds 1e15 in magnitude, NumericalError if the result
    /// is not finite.
    fn torque(&self, theta: f64, theta_ddot: f64) -> PyResult<f64> {
        crate::errors::check_args(&[("theta", theta), ("theta_ddot", theta_ddot)])?;
        crate::errors::finite_result("torque", self.inner.torque(theta, theta_ddot))
    }
    /// Simulate from (θ0 rad, θ̇0 rad/s) under ``torque`` (N·m): a number (default 0) or a
    /// callable (t, θ, θ̇) → τ (called at every RK4 stage), for ``duration`` seconds with
    /// step ``dt`` seconds. Returns a PendulumTrajectory. Raises ValueError for bad
    /// settings or a torque that is neither a number nor a callable; an exception raised by
    /// the callable propagates unchanged; a non-finite state raises SimulationError.
    #[pyo3(signature = (theta0, theta_dot0=0.0, torque=None, duration=pendulum_run().duration, dt=pendulum_run().dt), text_signature = "($self, theta0, theta_dot0=0.0, torque=None, duration=10.0, dt=0.001)")]
    fn simulate(
        &self,
        py: Python<'_>,
        theta0: f64,
        theta_dot0: f64,
        torque: Option<Bound<'_, PyAny>>,
        duration: f64,
        dt: f64,
    ) -> PyResult<PyPendulumTrajectory> {
        let s = core::PendulumSettings { duration, dt };
        let mut err: Option<PyErr> = None;
        let res = match torque {
            Some(f) if f.is_callable() => {
                let law = |t: f64, th: f64, thd: f64| -> Result<f64, ForceError> {
                    f.call1((t, th, thd))
                        .and_then(|o| o.extract::<f64>())
                        .map_err(|e| {
                            let msg = e.to_string();
                            err.get_or_insert(e);
                            ForceError(msg)
                        })
                };
                core::simulate_pendulum(&self.inner, theta0, theta_dot0, law, &s)
            }
            other => {
                let c: f64 = match other {
                    None => 0.0,
                    Some(o) => o.extract().map_err(|_| {
                        value(
                            "torque must be a number or a callable (t, theta, theta_dot) -> float",
                        )
                    })?,
                };
                py.detach(|| {
                    core::simulate_pendulum(&self.inner, theta0, theta_dot0, |_, _, _| Ok(c), &s)
                })
            }
        };
        if let Some(e) = err {
            return Err(e);
        }
        res.map(|inner| PyPendulumTrajectory { inner })
            .map_err(|e| ident_err(py, e))
    }
    fn __repr__(&self) -> String {
        format!(
            "Pendulum(pi1={}, pi2={})",
            self.inner.pi1(),
            self.inner.pi2()
        )
    }
}

/// Input–state linearisation: τ = π2·cos θ + π1·v, v = z̈_d − a1·(θ̇ − ż_d) − a0·(θ − z_d).
#[pyclass(name = "LinearizingController", module = "rpr3.ident", frozen)]
pub struct PyController {
    inner: core::LinearizingController,
}

#[pymethods]
impl PyController {
    /// With the model ``model`` (a Pendulum) and gains a1 > 0 (1/s), a0 > 0 (1/s²). Raises
    /// ValueError for a gain that is not positive and finite.
    #[new]
    fn new(py: Python<'_>, model: &PyPendulum, a1: f64, a0: f64) -> PyResult<Self> {
        core::LinearizingController::new(model.inner, a1, a0)
            .map(|inner| Self { inner })
            .map_err(|e| ident_err(py, e))
    }
    /// The model's (π1, π2).
    #[getter]
    fn model(&self) -> (f64, f64) {
        (self.inner.model.pi1(), self.inner.model.pi2())
    }
    /// The gain a1 (1/s) on the rate error θ̇ − ż_d.
    #[getter]
    fn a1(&self) -> f64 {
        self.inner.a1
    }
    /// The gain a0 (1/s²) on the error θ − z_d.
    #[getter]
    fn a0(&self) -> f64 {
        self.inner.a0
    }
    /// The torque τ (N·m) at (θ rad, θ̇ rad/s) for the reference (z_d, ż_d, z̈_d). Raises
    /// ValueError for an argument that is not finite or exceeds 1e15 in magnitude,
    /// NumericalError if the torque is not finite.
    fn torque(&self, theta: f64, theta_dot: f64, reference: (f64, f64, f64)) -> PyResult<f64> {
        let (r0, r1, r2) = reference;
        crate::errors::check_args(&[
            ("theta", theta),
            ("theta_dot", theta_dot),
            ("reference", r0),
            ("reference", r1),
            ("reference", r2),
        ])?;
        crate::errors::finite_result("torque", self.inner.torque(theta, theta_dot, [r0, r1, r2]))
    }
    /// The closed-form (z̃(t), z̃̇(t)) of z̃̈ + a1·z̃̇ + a0·z̃ = 0 from (e0, e0_dot) at time
    /// ``t`` (s). Raises ValueError for an argument that is not finite or exceeds 1e15 in
    /// magnitude, NumericalError if the response is not finite.
    fn error_response(&self, e0: f64, e0_dot: f64, t: f64) -> PyResult<(f64, f64)> {
        crate::errors::check_args(&[("e0", e0), ("e0_dot", e0_dot), ("t", t)])?;
        let (e, ed) = self.inner.error_response(e0, e0_dot, t);
        Ok((
            crate::errors::finite_result("error", e)?,
            crate::errors::finite_result("error rate", ed)?,
        ))
    }
}

/// The algebraic reconstruction of (π1, π2) over a record (see
/// ``rpr3.ident.reconstruct_pendulum``).
#[pyclass(name = "PendulumReconstruction", module = "rpr3.ident", frozen)]
pub struct PyReconstruction {
    inner: core::Reconstruction,
}

#[pymethods]
impl PyReconstruction {
    /// Indices of the valid samples (M,).
    #[getter]
    fn index<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        Array1::from_iter(self.inner.index.iter().map(|&i| i as i64)).into_pyarray(py)
    }
    /// Their times (M,).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.t)
    }
    /// π1 at the valid samples (M,).
    #[getter]
    fn pi1<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.pi1)
    }
    /// π2 at the valid samples (M,).
    #[getter]
    fn pi2<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.pi2)
    }
    /// Per input sample, whether it is valid (N,) bool.
    #[getter]
    fn valid<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<bool>> {
        Array1::from_vec(self.inner.valid.clone()).into_pyarray(py)
    }
    /// Per input sample, D = ÿ·ẏ·sin y + y⃛·cos y (N,).
    #[getter]
    fn denominator<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.denominator)
    }
    /// Smoothed y and its derivatives ẏ, ÿ, y⃛, (4, N).
    #[getter]
    fn derivatives<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let d = &self.inner.derivatives;
        Array2::from_shape_fn((4, d[0].len()), |(k, i)| d[k][i]).into_pyarray(py)
    }
    /// τ̇ per input sample (N,).
    #[getter]
    fn tau_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.tau_dot)
    }
    /// Median of the pointwise estimates (π1, π2), or None when no sample is valid.
    #[getter]
    fn median(&self) -> Option<(f64, f64)> {
        self.inner.median.map(|m| (m[0], m[1]))
    }
    /// Least squares of π1·ÿ + π2·cos y = τ, or None when not exciting.
    #[getter]
    fn least_squares(&self) -> Option<(f64, f64)> {
        self.inner.least_squares.map(|m| (m[0], m[1]))
    }
    fn __repr__(&self) -> String {
        format!(
            "PendulumReconstruction({} of {} samples valid, median {:?})",
            self.inner.index.len(),
            self.inner.valid.len(),
            self.inner.median
        )
    }
}

/// Reconstruct ``(π1, π2)`` over a uniformly sampled record of ``y = θ`` (rad) and ``τ``
/// (N·m), ``t`` (s), each (N,).
///
/// ``π1 = (τ·ẏ·sin y + τ̇·cos y)/D``, ``π2 = (τ·y⃛ − τ̇·ÿ)/D``, ``D = ÿ·ẏ·sin y + y⃛·cos y``
/// (docs/model.md §9's corrected form), the derivatives by Savitzky–Golay (``window`` odd,
/// polynomial ``order`` ≥ 3); ``τ̇`` is ``tau_dot`` or the filter's derivative of ``tau``.
/// Samples with ``|D| ≤ mask_tolerance·max|D|`` (or at the round-off floor) and, with
/// ``trim_edges``, the first and last ``window // 2`` are masked: the result's ``pi1``,
/// ``pi2``, ``t``, ``index`` hold the valid samples only and ``valid`` the mask — no NaN is
/// returned. ``median`` and ``least_squares`` (of ``π1·ÿ + π2·cos y = τ``) summarise the
/// run, or are None when the record holds no information. Returns a PendulumReconstruction.
/// Raises ValueError for series of unequal lengths, non-uniform or non-finite samples, or a
/// bad window/order.
#[pyfunction]
#[pyo3(signature = (t, y, tau, tau_dot=None, *, window=reconstruction().window, order=reconstruction().order, mask_tolerance=reconstruction().mask_tolerance, trim_edges=reconstruction().trim_edges), text_signature = "(t, y, tau, tau_dot=None, *, window=31, order=5, mask_tolerance=0.05, trim_edges=True)")]
#[allow(clippy::too_many_arguments)]
fn reconstruct_pendulum(
    py: Python<'_>,
    t: Arr<'_>,
    y: Arr<'_>,
    tau: Arr<'_>,
    tau_dot: Option<Arr<'_>>,
    window: usize,
    order: usize,
    mask_tolerance: f64,
    trim_edges: bool,
) -> PyResult<PyReconstruction> {
    let (t, y, tau) = (series(&t, "t")?, series(&y, "y")?, series(&tau, "tau")?);
    let td = tau_dot.map(|a| series(&a, "tau_dot")).transpose()?;
    let s = core::ReconstructionSettings {
        window,
        order,
        mask_tolerance,
        trim_edges,
    };
    py.detach(|| core::reconstruct_pendulum(&t, &y, &tau, td.as_deref(), &s))
        .map(|inner| PyReconstruction { inner })
        .map_err(|e| ident_err(py, e))
}

/// Savitzky–Golay smoothing (``derivative=0``) or the ``derivative``-th derivative of a
/// series ``y`` (N,) sampled every ``dt`` seconds (the ends from off-centre fits, like
/// scipy's ``mode="interp"``): (N,), in y's units per second to the ``derivative``. Raises
/// ValueError for an even or too short ``window``, ``order`` ≥ ``window``, a ``derivative``
/// above ``order``, a ``dt`` not > 0 or a non-finite ``y``.
#[pyfunction]
#[pyo3(signature = (y, dt, window, order, derivative=0))]
fn savgol<'py>(
    py: Python<'py>,
    y: Arr<'py>,
    dt: f64,
    window: usize,
    order: usize,
    derivative: usize,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let y = series(&y, "y")?;
    let sg = core::SavitzkyGolay::new(window, order).map_err(|e| ident_err(py, e))?;
    Ok(vec1(
        py,
        &sg.apply(&y, dt, derivative).map_err(|e| ident_err(py, e))?,
    ))
}

// ----------------------------------------------------------------------------------------
// The 3-RPR.

/// The regressors at one state or a batch (see ``rpr3.ident.regressor``).
#[pyclass(name = "Regressor", module = "rpr3.ident", frozen)]
pub struct PyRegressor {
    names: Vec<String>,
    items: Vec<core::Regressor>,
    batch: bool,
}

impl PyRegressor {
    fn cols<'py>(
        &self,
        py: Python<'py>,
        pick: impl Fn(&core::Regressor) -> &Vec<Vec3>,
    ) -> Bound<'py, PyAny> {
        let p = self.names.len();
        if self.batch {
            Array3::from_shape_fn((self.items.len(), 3, p), |(n, i, j)| {
                pick(&self.items[n])[j][i]
            })
            .into_pyarray(py)
            .into_any()
        } else {
            Array2::from_shape_fn((3, p), |(i, j)| pick(&self.items[0])[j][i])
                .into_pyarray(py)
                .into_any()
        }
    }
    fn offs<'py>(
        &self,
        py: Python<'py>,
        pick: impl Fn(&core::Regressor) -> Vec3,
    ) -> Bound<'py, PyAny> {
        let v: Vec<Vec3> = self.items.iter().map(pick).collect();
        crate::convert::rows_out(py, &v, self.batch)
    }
}

#[pymethods]
impl PyRegressor {
    /// Y: τ = Y·π + offset; (3, p), or (N, 3, p) for a batch.
    #[getter]
    fn matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.cols(py, |r| &r.actuator)
    }
    /// Y_x: J_Aᵀτ = Y_x·π + platform_offset; (3, p) or (N, 3, p).
    #[getter]
    fn platform_matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.cols(py, |r| &r.platform)
    }
    /// The known forces J_A⁻ᵀ·k_x (friction from the description when not estimated); (3,)
    /// or (N, 3).
    #[getter]
    fn offset<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.offs(py, |r| r.offset)
    }
    /// k_x; (3,) or (N, 3).
    #[getter]
    fn platform_offset<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.offs(py, |r| r.platform_offset)
    }
    /// The parameters' names (p).
    #[getter]
    fn parameter_names(&self) -> Vec<String> {
        self.names.clone()
    }
}

/// The regressor at one state ((3,) pose, velocity, acceleration: ``matrix`` is (3, p)) or
/// a batch ((N, 3) each: (N, 3, p)): ``τ = Y·π + offset`` (N) and ``J_Aᵀτ = Y_x·π +
/// platform_offset`` (N, N, N·cm), with ``parameter_names``. ``shared``: one set of leg
/// parameters; ``friction``: the viscous friction coefficients are parameters (otherwise the
/// robot's are in the offset). Returns a Regressor. Raises ValueError for bad shapes or
/// non-finite states, SingularityError where ``J_A`` is singular (the batch row named).
#[pyfunction]
#[pyo3(signature = (robot, pose, velocity, acceleration, *, shared=options().shared_legs, friction=options().friction), text_signature = "(robot, pose, velocity, acceleration, *, shared=False, friction=False)")]
fn regressor(
    robot: &PyRobot,
    pose: Bound<'_, PyAny>,
    velocity: Bound<'_, PyAny>,
    acceleration: Bound<'_, PyAny>,
    shared: bool,
    friction: bool,
) -> PyResult<PyRegressor> {
    let layout = core::ParameterLayout::new(&robot.inner, options_for(shared, friction));
    let (items, batch) = per_motion(&pose, &velocity, &acceleration, |x, v, a| {
        layout.regressor(&robot.inner, x, v, a)
    })?
    .into_vec();
    Ok(PyRegressor {
        names: layout.names(),
        items,
        batch,
    })
}

/// The parameter names and the values (p,) of ``robot``'s description, in the units of
/// ``Robot.parameters``. Raises ValueError with ``shared`` when the legs are not identical.
#[pyfunction]
#[pyo3(signature = (robot, *, shared=options().shared_legs, friction=options().friction), text_signature = "(robot, *, shared=False, friction=False)")]
fn parameter_values<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    shared: bool,
    friction: bool,
) -> PyResult<(Vec<String>, Bound<'py, PyArray1<f64>>)> {
    let layout = core::ParameterLayout::new(&robot.inner, options_for(shared, friction));
    let v = layout.values(&robot.inner).map_err(|e| ident_err(py, e))?;
    Ok((layout.names(), vec1(py, &v)))
}

/// The identifiable combinations of the parameters (see ``rpr3.ident.base_parameters``).
#[pyclass(name = "BaseParameters", module = "rpr3.ident", frozen)]
pub struct PyBaseParameters {
    inner: core::BaseParameters,
}

#[pymethods]
impl PyBaseParameters {
    /// The full parameters' names (p).
    #[getter]
    fn parameter_names(&self) -> Vec<String> {
        self.inner.parameter_names.clone()
    }
    /// The base parameters as expressions, e.g. "m2_1 + 0.01·I_E" (r).
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.names.clone()
    }
    /// Indices of the independent columns (r,).
    #[getter]
    fn base<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        Array1::from_iter(self.inner.base.iter().map(|&i| i as i64)).into_pyarray(py)
    }
    /// Indices of the dependent columns (p − r,).
    #[getter]
    fn dependent<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        Array1::from_iter(self.inner.dependent.iter().map(|&i| i as i64)).into_pyarray(py)
    }
    /// K, (r, p): β = K·π.
    #[getter]
    fn combination<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        dmat(py, &self.inner.combination)
    }
    /// The rank r.
    #[getter]
    fn rank(&self) -> usize {
        self.inner.rank
    }
    /// Condition number of the equilibrated independent columns.
    #[getter]
    fn condition_number(&self) -> f64 {
        self.inner.condition_number
    }
    /// Singular values of the whole equilibrated stacked regressor (p,), decreasing.
    #[getter]
    fn singular_values<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.singular_values)
    }
    /// β = K·π for a full parameter vector (p,). Raises ValueError for a vector of another
    /// length or with a non-finite entry, NumericalError if β is not finite.
    fn apply<'py>(&self, py: Python<'py>, pi: Arr<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let pi = series(&pi, "pi")?;
        if pi.len() != self.inner.parameter_names.len() {
            return Err(value(format!(
                "pi must have {} values, got {}",
                self.inner.parameter_names.len(),
                pi.len()
            )));
        }
        let beta = self.inner.apply(&pi);
        rpr3_core::domain::check_result("beta", beta.iter()).map_err(crate::errors::kin)?;
        Ok(vec1(py, &beta))
    }
    fn __repr__(&self) -> String {
        format!(
            "BaseParameters(rank {} of {}, condition number {:.3})",
            self.inner.rank,
            self.inner.parameter_names.len(),
            self.inner.condition_number
        )
    }
}

/// The identifiable combinations ``β = K·π`` of the parameters over the states (``poses``,
/// ``velocities``, ``accelerations``, (N, 3) each): the stacked regressor's columns,
/// equilibrated, are kept in order when independent to ``tol``; ``names`` are the
/// combinations (e.g. ``"m2_1 + 0.01·I_E"``), with ``rank`` and ``condition_number``.
/// Returns a BaseParameters. Raises ValueError for bad shapes or a ``tol`` outside (0, 1),
/// SingularityError at a singular state, IdentificationError when no state excites a
/// parameter.
#[pyfunction]
#[pyo3(signature = (robot, poses, velocities, accelerations, *, shared=options().shared_legs, friction=options().friction, tol=identification().tolerance), text_signature = "(robot, poses, velocities, accelerations, *, shared=False, friction=False, tol=1e-08)")]
#[allow(clippy::too_many_arguments)]
fn base_parameters(
    py: Python<'_>,
    robot: &PyRobot,
    poses: Arr<'_>,
    velocities: Arr<'_>,
    accelerations: Arr<'_>,
    shared: bool,
    friction: bool,
    tol: f64,
) -> PyResult<PyBaseParameters> {
    let (x, v, a) = (
        batch(&poses, "poses")?,
        batch(&velocities, "velocities")?,
        batch(&accelerations, "accelerations")?,
    );
    if v.len() != x.len() || a.len() != x.len() {
        return Err(value(format!(
            "poses, velocities and accelerations must have as many rows ({}, {}, {})",
            x.len(),
            v.len(),
            a.len()
        )));
    }
    let states: Vec<(Pose, Vec3, Vec3)> = (0..x.len()).map(|k| (x[k], v[k], a[k])).collect();
    let r = &robot.inner;
    py.detach(|| core::base_parameters(r, options_for(shared, friction), &states, tol))
        .map(|inner| PyBaseParameters { inner })
        .map_err(|e| ident_err(py, e))
}

/// A periodic exciting trajectory (see ``rpr3.ident.design_excitation``).
#[pyclass(name = "Excitation", module = "rpr3.ident", frozen)]
pub struct PyExcitation {
    inner: core::Excitation,
}

#[pymethods]
impl PyExcitation {
    /// The centre pose (3,).
    #[getter]
    fn center<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, self.inner.center.as_slice())
    }
    /// The period T.
    #[getter]
    fn period(&self) -> f64 {
        self.inner.period
    }
    /// Sine coefficients A_k, (K, 3).
    #[getter]
    fn sine<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows_arr(py, &self.inner.sine)
    }
    /// Cosine coefficients B_k, (K, 3).
    #[getter]
    fn cosine<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows_arr(py, &self.inner.cosine)
    }
    /// The condition number reached.
    #[getter]
    fn condition_number(&self) -> f64 {
        self.inner.condition_number
    }
    /// Objective evaluations spent.
    #[getter]
    fn evaluations(&self) -> usize {
        self.inner.evaluations
    }
    /// (pose, velocity, acceleration) at times ``t`` (a number: (3,) each; (N,): (N, 3) each).
    /// Raises ValueError for ``t`` of more than one dimension or a non-finite time.
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        t: Arr<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let a = t.as_array();
        let (ts, b): (Vec<f64>, bool) = match a.ndim() {
            0 => (a.iter().copied().collect(), false),
            1 => (a.iter().copied().collect(), true),
            _ => {
                return Err(value(format!(
                    "t must be a number or one-dimensional, got shape {:?}",
                    a.shape()
                )));
            }
        };
        if let Some(i) = ts.iter().position(|x| !x.is_finite()) {
            return Err(value(format!("t[{i}] must be finite, got {}", ts[i])));
        }
        let s: Vec<(Pose, Vec3, Vec3)> = ts.iter().map(|&t| self.inner.state(t)).collect();
        let pick = |f: fn(&(Pose, Vec3, Vec3)) -> Vec3| -> Vec<Vec3> { s.iter().map(f).collect() };
        Ok((
            crate::convert::rows_out(py, &pick(|x| x.0), b),
            crate::convert::rows_out(py, &pick(|x| x.1), b),
            crate::convert::rows_out(py, &pick(|x| x.2), b),
        ))
    }
}

/// A periodic trajectory ``x(t) = c + Σ_k A_k sin(kωt) + B_k cos(kωt)`` (``harmonics``
/// terms, ``period`` seconds) around the home pose minimising the condition number of the
/// stacked regressor over ``samples`` points of a period (``iterations`` of a seeded
/// search, ``seed``), every leg inside its stroke (``stroke_margin`` of it kept free at both
/// ends) and ``J_A`` away from singular (its conditioning above ``min_measure``).
/// ``Excitation.evaluate(t)`` gives ``(pose, velocity, acceleration)``. Raises ValueError
/// for settings out of range, IdentificationError when no trajectory meets the bounds.
#[pyfunction]
#[pyo3(signature = (robot, *, shared=options().shared_legs, friction=options().friction, harmonics=excitation().harmonics, period=excitation().period, samples=excitation().samples, iterations=excitation().iterations, stroke_margin=excitation().stroke_margin, min_measure=excitation().min_measure, seed=excitation().seed), text_signature = "(robot, *, shared=False, friction=False, harmonics=2, period=10.0, samples=100, iterations=400, stroke_margin=0.1, min_measure=0.2, seed=1)")]
#[allow(clippy::too_many_arguments)]
fn design_excitation(
    py: Python<'_>,
    robot: &PyRobot,
    shared: bool,
    friction: bool,
    harmonics: usize,
    period: f64,
    samples: usize,
    iterations: usize,
    stroke_margin: f64,
    min_measure: f64,
    seed: u64,
) -> PyResult<PyExcitation> {
    let s = core::ExcitationSettings {
        options: options_for(shared, friction),
        harmonics,
        period,
        samples,
        iterations,
        stroke_margin,
        min_measure,
        seed,
    };
    let r = &robot.inner;
    py.detach(|| core::design_excitation(r, &s))
        .map(|inner| PyExcitation { inner })
        .map_err(|e| ident_err(py, e))
}

/// An identification result (see ``rpr3.ident.identify``).
#[pyclass(name = "Identification", module = "rpr3.ident", frozen)]
pub struct PyIdentification {
    inner: core::Identification,
}

#[pymethods]
impl PyIdentification {
    /// The base parameters' estimate (r,): constrained if ``physical``, else least squares.
    #[getter]
    fn values<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.values)
    }
    /// Their names (expressions in the parameters).
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.names.clone()
    }
    /// Covariance of the least-squares estimate σ²(W_BᵀW_B)⁻¹, (r, r).
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        dmat(py, &self.inner.covariance)
    }
    /// Whether ``values`` is physically consistent.
    #[getter]
    fn consistent(&self) -> bool {
        self.inner.consistent
    }
    /// Whether ``values`` is the constrained estimate.
    #[getter]
    fn physical(&self) -> bool {
        self.inner.physical
    }
    /// A full consistent parameter vector reproducing ``values`` (p,), or None.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.parameters.as_ref().map(|p| vec1(py, p))
    }
    /// The full parameters' names (p).
    #[getter]
    fn parameter_names(&self) -> Vec<String> {
        self.inner.layout.names()
    }
    /// K, (r, p): β = K·π.
    #[getter]
    fn combination<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        dmat(py, &self.inner.base.combination)
    }
    /// The ordinary least-squares estimate (r,).
    #[getter]
    fn ols<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.ols)
    }
    /// Whether it is consistent.
    #[getter]
    fn ols_consistent(&self) -> bool {
        self.inner.ols_consistent
    }
    /// The constraints' best relative margin for the least squares (< 0: inconsistent).
    #[getter]
    fn ols_margin(&self) -> f64 {
        self.inner.ols_margin
    }
    /// The constrained estimate (r,).
    #[getter]
    fn constrained<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.constrained)
    }
    /// The force noise deviation used for the covariance.
    #[getter]
    fn noise(&self) -> f64 {
        self.inner.noise
    }
    /// RMS force residual of ``values``.
    #[getter]
    fn residual_rms(&self) -> f64 {
        self.inner.residual_rms
    }
    /// The rank r.
    #[getter]
    fn rank(&self) -> usize {
        self.inner.base.rank
    }
    /// Condition number of the equilibrated independent columns.
    #[getter]
    fn condition_number(&self) -> f64 {
        self.inner.base.condition_number
    }
    /// Samples used.
    #[getter]
    fn samples(&self) -> usize {
        self.inner.samples
    }
    /// The predicted forces at states: (3,) for one, (N, 3) for a batch. Raises ValueError for
    /// a bad shape or value (naming the argument), an rpr3.Error subclass where the model
    /// cannot be evaluated at a state.
    fn predict<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
        velocity: Bound<'py, PyAny>,
        acceleration: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let tau = per_motion(&pose, &velocity, &acceleration, |x, v, a| {
            self.inner.predict(x, v, a)
        })?;
        Ok(tau.into_py(py))
    }
    fn __repr__(&self) -> String {
        format!(
            "Identification({} base parameters from {} samples, {}, consistent={})",
            self.inner.values.len(),
            self.inner.samples,
            if self.inner.physical {
                "constrained"
            } else {
                "least squares"
            },
            if self.inner.consistent {
                "True"
            } else {
                "False"
            }
        )
    }
}

/// Identify the base parameters from a uniformly sampled record: ``t`` (N,) seconds,
/// ``pose`` and ``force`` (N, 3), and ``velocity``/``acceleration`` (N, 3) or None (then
/// Savitzky–Golay of the poses, ``window``/``order``, dropping ``window // 2`` samples at
/// each end).
///
/// Returns an Identification: ``values`` (the constrained one if ``physical``, else the
/// ordinary least squares), ``names``, ``covariance`` (with the force noise deviation
/// ``noise``, N, or the residual's if None), ``consistent``, ``parameters`` (a consistent
/// full vector, or None), both estimates (``ols``, ``constrained``) and ``predict(pose,
/// velocity, acceleration)``; ``tol`` is the rank tolerance, ``consistency_tol`` the margin
/// of physical consistency. Raises ValueError for bad shapes or settings, SingularityError
/// at a singular sample (its index named), IdentificationError when the data do not excite
/// every base parameter or the conic solver fails.
#[pyfunction]
#[pyo3(signature = (robot, t, pose, force, velocity=None, acceleration=None, physical=identification().physical, noise=None, *, shared=options().shared_legs, friction=options().friction, window=21, order=5, tol=identification().tolerance, consistency_tol=identification().consistency_tolerance), text_signature = "(robot, t, pose, force, velocity=None, acceleration=None, physical=True, noise=None, *, shared=False, friction=False, window=21, order=5, tol=1e-08, consistency_tol=1e-06)")]
#[allow(clippy::too_many_arguments)]
fn identify(
    py: Python<'_>,
    robot: &PyRobot,
    t: Arr<'_>,
    pose: Arr<'_>,
    force: Arr<'_>,
    velocity: Option<Arr<'_>>,
    acceleration: Option<Arr<'_>>,
    physical: bool,
    noise: Option<f64>,
    shared: bool,
    friction: bool,
    window: usize,
    order: usize,
    tol: f64,
    consistency_tol: f64,
) -> PyResult<PyIdentification> {
    let t = series(&t, "t")?;
    let x = batch(&pose, "pose")?;
    let f = batch(&force, "force")?;
    let v = velocity.map(|a| batch(&a, "velocity")).transpose()?;
    let a = acceleration
        .map(|a| batch(&a, "acceleration"))
        .transpose()?;
    let s = core::IdentificationSettings {
        options: options_for(shared, friction),
        physical,
        noise,
        tolerance: tol,
        consistency_tolerance: consistency_tol,
    };
    let r = &robot.inner;
    py.detach(|| {
        let samples = core::estimate::samples_from_record(
            &t,
            &x,
            &f,
            v.as_deref(),
            a.as_deref(),
            window,
            order,
        )?;
        core::identify(r, &samples, &s)
    })
    .map(|inner| PyIdentification { inner })
    .map_err(|e| ident_err(py, e))
}

/// Add this family's functions and classes to the module.
pub fn register(parent: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = parent.py();
    let m = PyModule::new(py, "rpr3.ident")?;
    m.setattr("__doc__", DOC)?;
    m.add(
        "IdentificationError",
        py.get_type::<crate::errors::IdentificationError>(),
    )?;
    m.add_class::<PyObservability>()?;
    m.add_class::<PyPendulum>()?;
    m.add_class::<PyPendulumTrajectory>()?;
    m.add_class::<PyController>()?;
    m.add_class::<PyReconstruction>()?;
    m.add_class::<PyRegressor>()?;
    m.add_class::<PyBaseParameters>()?;
    m.add_class::<PyExcitation>()?;
    m.add_class::<PyIdentification>()?;
    m.add_function(wrap_pyfunction!(pendulum_observability, &m)?)?;
    m.add_function(wrap_pyfunction!(reconstruct_pendulum, &m)?)?;
    m.add_function(wrap_pyfunction!(savgol, &m)?)?;
    m.add_function(wrap_pyfunction!(regressor, &m)?)?;
    m.add_function(wrap_pyfunction!(parameter_values, &m)?)?;
    m.add_function(wrap_pyfunction!(base_parameters, &m)?)?;
    m.add_function(wrap_pyfunction!(design_excitation, &m)?)?;
    m.add_function(wrap_pyfunction!(identify, &m)?)?;
    let mut names: Vec<String> = m
        .dict()
        .keys()
        .iter()
        .map(|k| k.extract::<String>())
        .collect::<PyResult<_>>()?;
    names.retain(|n| !n.starts_with('_'));
    // `track_pendulum` is the package's (rpr3/_ident.py), added to this module on import.
    names.push("track_pendulum".into());
    names.sort();
    m.add("__all__", names)?;
    parent.add("ident", &m)?;
    // `import rpr3.ident` finds it here (an extension module holds no file for it).
    py.import("sys")?
        .getattr("modules")?
        .set_item("rpr3.ident", &m)?;
    Ok(())
}
