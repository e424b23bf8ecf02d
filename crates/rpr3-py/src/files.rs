//! Robot files, run files and the MuJoCo export: `Robot.from_file`, `Robot.save`,
//! `Robot.from_toml`, `Robot.to_toml`, `Robot.to_mjcf`, `Robot.mujoco_state`,
//! `rpr3.load_run` → `rpr3.RunFile`.

use crate::control::{PyReference, PyScenarioResult};
use crate::convert::vec3;
use crate::errors::{file, kin, value};
use crate::robot::PyRobot;
use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rpr3_core as core;
use rpr3_core::files::run::{ControllerKind, RunFile, RunLaw, reference_stroke_exit};
use rpr3_core::mjcf::MjcfSettings;
use std::path::PathBuf;

use crate::convert::Arr;

/// The keyword arguments of ``to_mjcf`` (the Robot's and the Mechanism's: the same five, the
/// defaults of [`MjcfSettings`]) as the core's settings for `export`; its error as ValueError.
pub(crate) fn to_mjcf_with<E: std::fmt::Display>(
    export: impl FnOnce(&MjcfSettings) -> Result<String, E>,
    timestep: f64,
    impedance: f64,
    time_constant: f64,
    iterations: u32,
    tolerance: f64,
) -> PyResult<String> {
    export(&MjcfSettings {
        timestep,
        impedance,
        time_constant,
        iterations,
        tolerance,
    })
    .map_err(|e| value(e.to_string()))
}

#[pymethods]
impl PyRobot {
    /// Read a robot file (TOML: see the README's "Robot files"). Raises ``ValueError`` naming
    /// the file, the key and the line for a bad file, ``OSError`` when it cannot be read.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let inner = py
            .detach(|| core::Robot::from_file(&path))
            .map_err(|e| file(e, Some(&path)))?;
        Ok(Self { inner })
    }

    /// A robot from the text of a robot file. Raises ``ValueError`` naming the key and the
    /// line.
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        let inner = core::Robot::from_toml(text).map_err(|e| file(e, None))?;
        Ok(Self { inner })
    }

    /// The robot file's text: every number in its shortest exact form (``from_toml`` gives
    /// this robot back bit for bit), each key's unit in a comment.
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// Write the robot file (``to_toml``) to ``path``. Raises ``OSError`` when it cannot be
    /// written.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.inner.save(&path).map_err(|e| file(e, Some(&path)))
    }

    /// This robot as a MuJoCo model (an MJCF string for ``mujoco.MjModel.from_xml_string``):
    /// per leg a hinge ``base_i`` at B_i (angle α_i) and a slide ``slide_i`` (the leg length
    /// q_i, range the stroke); the platform on slides ``platform_x``, ``platform_y`` and hinge
    /// ``platform_phi``; three ``connect`` equalities ``loop_i`` closing the legs on the
    /// platform; motors ``force_i`` on the slides (``ctrl`` = τ). ``qpos`` and ``qvel`` are
    /// ``[α_0, q_0, α_1, q_1, α_2, q_2, x, y, φ]`` (see ``mujoco_state``).
    ///
    /// ``timestep`` [s]; ``impedance`` d of the loops' ``solimp`` in (0, 1) (their softness, and
    /// the accelerations' relative error, scale with 1 − d); ``time_constant`` [s] of their
    /// ``solref``; ``iterations``, ``tolerance`` of the constraint solver. Raises
    /// ``ValueError`` for a setting out of range.
    #[pyo3(signature = (*, timestep=MjcfSettings::default().timestep, impedance=MjcfSettings::default().impedance, time_constant=MjcfSettings::default().time_constant, iterations=MjcfSettings::default().iterations, tolerance=MjcfSettings::default().tolerance), text_signature = "($self, *, timestep=0.0001, impedance=0.9999, time_constant=0.0002, iterations=100, tolerance=1e-10)")]
    fn to_mjcf(
        &self,
        timestep: f64,
        impedance: f64,
        time_constant: f64,
        iterations: u32,
        tolerance: f64,
    ) -> PyResult<String> {
        to_mjcf_with(
            |s| self.inner.to_mjcf(s),
            timestep,
            impedance,
            time_constant,
            iterations,
            tolerance,
        )
    }

    /// The first sample of ``reference`` over [0, ``duration``] s, every 10 ms (both ends
    /// included), that puts a leg outside its stroke, after ``start`` (3,) when given (a
    /// controller's initial pose): a dict ``{"t": float | None (None: the start), "pose":
    /// (3,), "leg": int (0-based), "length": float, "stroke": (min, max), "message": str}``,
    /// or None when every sample is inside. The check ``RunFile.check`` makes and
    /// ``rpr3 demo`` uses to skip scenarios. Raises ValueError for a non-finite ``start``.
    #[pyo3(signature = (reference, duration, start=None))]
    fn reference_stroke_exit<'py>(
        &self,
        py: Python<'py>,
        reference: &PyReference,
        duration: f64,
        start: Option<Arr<'py>>,
    ) -> PyResult<Option<Bound<'py, PyDict>>> {
        let start = start.map(|s| vec3(&s, "start")).transpose()?;
        let Some(e) = reference_stroke_exit(&self.inner, reference, duration, start.as_ref())
        else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("t", e.t)?;
        d.set_item(
            "pose",
            Array1::from_vec(e.pose.as_slice().to_vec()).into_pyarray(py),
        )?;
        d.set_item("leg", e.leg)?;
        d.set_item("length", e.length)?;
        d.set_item("stroke", (e.stroke.min, e.stroke.max))?;
        d.set_item("message", e.to_string())?;
        Ok(Some(d))
    }

    /// MuJoCo's ``(qpos, qvel)``, each (9,), of the model of ``to_mjcf`` for the platform
    /// state (``pose`` (3,), ``velocity`` (3,) in the base frame): ``[α_0, q_0, α_1, q_1, α_2,
    /// q_2, x, y, φ]`` and their rates. Back from MuJoCo: pose ``qpos[6:9]``, velocity
    /// ``qvel[6:9]``, acceleration ``qacc[6:9]``. Raises ``ValueError`` for non-finite input,
    /// ``rpr3.SingularityError`` for a leg of zero length.
    fn mujoco_state<'py>(
        &self,
        py: Python<'py>,
        pose: Arr<'py>,
        velocity: Arr<'py>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
        let x = vec3(&pose, "pose")?;
        let v = vec3(&velocity, "velocity")?;
        let (qpos, qvel) = self.inner.mujoco_state(&x, &v).map_err(kin)?;
        Ok((
            Array1::from_vec(qpos.to_vec()).into_pyarray(py),
            Array1::from_vec(qvel.to_vec()).into_pyarray(py),
        ))
    }
}

/// A run file, read and checked (see the README's "Run files"): ``name``, ``robot``,
/// ``robot_source``, ``law``, ``duration``, ``outputs``; ``run()`` runs it. Made by
/// ``rpr3.load_run``.
#[pyclass(name = "RunFile", module = "rpr3", frozen)]
pub struct PyRunFile {
    inner: RunFile,
}

#[pymethods]
impl PyRunFile {
    /// The run's name (the file's ``name``, else the file name without ``.toml``).
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }
    /// The plant.
    #[getter]
    fn robot(&self) -> PyRobot {
        PyRobot {
            inner: self.inner.robot.clone(),
        }
    }
    /// Where the robot came from: a robot file's path, "reference", "inline" or "override".
    #[getter]
    fn robot_source(&self) -> &str {
        &self.inner.robot_source
    }
    /// The law's kind: "clik-inverse", "clik-transpose", "clik-damped",
    /// "joint-computed-torque", "operational-computed-torque" (with force limits:
    /// "operational-computed-torque-limited") or "pd-gravity".
    #[getter]
    fn law(&self) -> &'static str {
        match &self.inner.law {
            RunLaw::Clik(s) => match s.law {
                core::ClikLaw::Inverse => "clik-inverse",
                core::ClikLaw::Transpose => "clik-transpose",
                core::ClikLaw::Damped => "clik-damped",
            },
            RunLaw::Controller { kind, limits, .. } => match (kind, limits) {
                (ControllerKind::JointComputedTorque, _) => "joint-computed-torque",
                (ControllerKind::OperationalComputedTorque, None) => "operational-computed-torque",
                (ControllerKind::OperationalComputedTorque, Some(_)) => {
                    "operational-computed-torque-limited"
                }
                (ControllerKind::PdGravity, _) => "pd-gravity",
                _ => "controller",
            },
            _ => "unknown",
        }
    }
    /// Duration [s].
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }
    /// The outputs to write: ``{"log", "picture", "summary"}``, each a file name relative to
    /// the output folder, or None.
    #[getter]
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let o = &self.inner.outputs;
        for (k, v) in [
            ("log", &o.log),
            ("picture", &o.picture),
            ("summary", &o.summary),
        ] {
            d.set_item(k, v.as_ref().map(|p| p.display().to_string()))?;
        }
        Ok(d)
    }
    /// Check the run without running it: its reference, sampled every 10 ms, and a
    /// controller's start keep every leg inside its stroke (``Robot.reference_stroke_exit``;
    /// not checked for a controller with ``enforce_strokes = false``). Raises ValueError
    /// naming the file, the key (``reference.poses[2]``, ``reference.pose``, ``start``) and
    /// the line.
    fn check(&self) -> PyResult<()> {
        self.inner.check().map_err(|e| file(e, None))
    }
    /// Check that the outputs the run names can be written under the folder ``out``: each
    /// file's folder exists or can be created, and is writable. Raises ValueError naming the
    /// file, the key (``output.log``, ...) and the line.
    fn check_outputs(&self, out: PathBuf) -> PyResult<()> {
        self.inner.check_outputs(&out).map_err(|e| file(e, None))
    }
    /// Run it (the GIL is released) after ``check()``: a ``ScenarioResult``. A run that stops
    /// early (a singularity, a stroke left) is a result whose ``outcome`` says why. Raises
    /// ValueError (``check``'s) for a reference that leaves the strokes.
    fn run(&self, py: Python<'_>) -> PyResult<PyScenarioResult> {
        let inner = py.detach(|| self.inner.run()).map_err(|e| value(e.0))?;
        Ok(PyScenarioResult { inner })
    }
    fn __repr__(&self) -> String {
        format!(
            "RunFile({:?}, robot {}, {:.3} s)",
            self.inner.name,
            self.inner.robot_source,
            self.inner.duration()
        )
    }
}

/// Read and check a run file (TOML: see the README's "Run files"); ``robot`` replaces the
/// robot it names (references relative to the home pose follow the new robot). Raises
/// ``ValueError`` naming the file, the key and the line for a bad file, ``OSError`` when it
/// cannot be read.
#[pyfunction]
#[pyo3(signature = (path, robot=None))]
fn load_run(py: Python<'_>, path: PathBuf, robot: Option<&PyRobot>) -> PyResult<PyRunFile> {
    let robot = robot.map(|r| r.inner.clone());
    let inner = py
        .detach(|| RunFile::from_file_on(&path, robot))
        .map_err(|e| file(e, Some(&path)))?;
    Ok(PyRunFile { inner })
}

/// Add this family to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRunFile>()?;
    m.add_function(wrap_pyfunction!(load_run, m)?)?;
    Ok(())
}
