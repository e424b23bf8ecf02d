//! MCAP logs: `rpr3.Logger`, `rpr3.read_log` → `rpr3.LogData`, the `to_mcap` methods of
//! `Trajectory`, `ClikResult` and `ScenarioResult`, and the streaming form of `rpr3.simulate`
//! (its `log=` keyword, wired through [`LogTarget`]).

use crate::convert::{Arr, any3};
use crate::errors::{self, value};
use crate::robot::PyRobot;
use numpy::IntoPyArray;
use numpy::ndarray::{Array1, Array2, Array3};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rpr3_core as core;
use rpr3_core::log::{self as clog, LogSettings, RunRecord};
use rpr3_core::{Pose, Vec2, Vec3};
use std::path::PathBuf;

/// [`errors::log`] with the file's path.
fn log_err_at(e: clog::LogError, path: &std::path::Path) -> PyErr {
    errors::log(e, Some(path))
}

/// [`errors::log`] without a path.
fn log_err(e: clog::LogError) -> PyErr {
    errors::log(e, None)
}

/// The core's default log settings, whose fields are the keywords' defaults.
fn log_defaults() -> LogSettings {
    LogSettings::default()
}

fn settings(
    metres_per_unit: f64,
    chunk_size: u64,
    compression: &str,
    singularity_threshold: f64,
    scene: bool,
    scene_rate: Option<f64>,
) -> PyResult<LogSettings> {
    let compression = match compression {
        "lz4" => clog::Compression::Lz4,
        "zstd" => clog::Compression::Zstd,
        "none" => clog::Compression::None,
        c => {
            return Err(value(format!(
                "compression must be \"zstd\", \"lz4\" or \"none\", got {c:?}"
            )));
        }
    };
    Ok(LogSettings {
        metres_per_unit,
        chunk_size,
        compression,
        singularity_threshold,
        scene,
        scene_rate,
    })
}

/// The core's live-view defaults (host, port, speed).
fn live_defaults() -> clog::LiveSettings {
    clog::LiveSettings::default()
}

fn stats_dict<'py>(py: Python<'py>, s: &clog::LogStats) -> PyResult<Bound<'py, PyDict>> {
    crate::convert::fields_dict!(py, s, [steps, messages, bytes])
}

fn robot_or_reference(robot: Option<&PyRobot>) -> core::Robot {
    robot
        .map(|r| r.inner.clone())
        .unwrap_or_else(core::Robot::reference)
}

/// The one `to_mcap`: the run checked against the robot drawn, then written whole.
fn to_mcap<R: RunRecord + Sync>(
    py: Python<'_>,
    run: &R,
    path: PathBuf,
    robot: Option<&PyRobot>,
    s: LogSettings,
) -> PyResult<Py<PyDict>> {
    let robot = robot_or_reference(robot);
    clog::check_geometry(&robot, run).map_err(log_err)?;
    let stats = py
        .detach(|| clog::write_log(&path, &robot, run, &s))
        .map_err(|e| log_err_at(e, &path))?;
    Ok(stats_dict(py, &stats)?.unbind())
}

/// The `to_mcap` method of a run's Python class (its field holding the core run).
macro_rules! to_mcap_method {
    ($class:ty, $field:ident) => {
        #[pymethods]
        impl $class {
            /// Write the run to an MCAP log at ``path`` that opens in Foxglove (see the README's
            /// "Logs and Foxglove"): the mechanism in 3D (``robot``, default the reference design;
            /// lengths × ``metres_per_unit`` metres), every signal as JSON, events. ``compression``:
            /// "zstd" (default) | "lz4" | "none"; ``chunk_size``: bytes per chunk before
            /// compression; ``singularity_threshold``: the conditioning below which the run is
            /// reported near a singularity; ``scene``: draw the mechanism; ``scene_rate``: how
            /// often it is drawn, Hz of run time (default 60; None: every step; the signals are
            /// at every step whatever the rate). ``compression="none", scene_rate=None``: the
            /// largest log, every step drawn. Returns ``{"steps", "messages", "bytes"}``. Raises ValueError when the run's leg lengths do not match ``robot``,
            /// OSError when the file cannot be written.
            #[pyo3(signature = (path, robot=None, *, metres_per_unit=log_defaults().metres_per_unit, compression="zstd", chunk_size=log_defaults().chunk_size, singularity_threshold=log_defaults().singularity_threshold, scene=log_defaults().scene, scene_rate=log_defaults().scene_rate), text_signature = "($self, path, robot=None, *, metres_per_unit=0.01, compression='zstd', chunk_size=1048576, singularity_threshold=0.05, scene=True, scene_rate=60.0)")]
            #[allow(clippy::too_many_arguments)]
            fn to_mcap(
                &self,
                py: Python<'_>,
                path: PathBuf,
                robot: Option<&PyRobot>,
                metres_per_unit: f64,
                compression: &str,
                chunk_size: u64,
                singularity_threshold: f64,
                scene: bool,
                scene_rate: Option<f64>,
            ) -> PyResult<Py<PyDict>> {
                let s = settings(
                    metres_per_unit,
                    chunk_size,
                    compression,
                    singularity_threshold,
                    scene,
                    scene_rate,
                )?;
                to_mcap(py, &self.$field, path, robot, s)
            }
        }
    };
}

to_mcap_method!(crate::simulate::PyTrajectory, inner);
to_mcap_method!(crate::control::PyClikResult, run);
to_mcap_method!(crate::control::PyScenarioResult, inner);

/// A log written step by step from Python: ``log(t, pose, ...)`` per step, ``event`` for
/// notes, ``close()`` (or a ``with`` block) to write the summary. Also the ``log=`` of
/// ``rpr3.simulate``, to stream a simulation into it.
///
/// ``robot``: the mechanism drawn (default the reference design); ``metres_per_unit``: metres per
/// model unit in the 3D scene (default 0.01: the report's centimetres); ``compression``: "zstd"
/// (default), "lz4" or "none"; ``chunk_size``: bytes per chunk before compression (a run
/// killed half-way loses at most the chunk being filled); ``singularity_threshold``: the
/// conditioning below which an event reports a near singularity; ``scene``: draw the mechanism;
/// ``scene_rate``: how often, Hz of run time (default 60, Foxglove's frame rate; None: every
/// step; the signals are at every step whatever the rate).
#[pyclass(name = "Logger", module = "rpr3")]
pub struct PyLogger {
    inner: Option<clog::Logger>,
    path: PathBuf,
    /// Steps logged before it was closed.
    steps: usize,
}

impl PyLogger {
    fn open(&mut self) -> PyResult<&mut clog::Logger> {
        let path = &self.path;
        crate::errors::open(&mut self.inner, || format!("the log {}", path.display()))
    }
}

#[pymethods]
impl PyLogger {
    #[new]
    #[pyo3(signature = (path, robot=None, *, metres_per_unit=log_defaults().metres_per_unit, compression="zstd", chunk_size=log_defaults().chunk_size, singularity_threshold=log_defaults().singularity_threshold, scene=log_defaults().scene, scene_rate=log_defaults().scene_rate), text_signature = "(path, robot=None, *, metres_per_unit=0.01, compression='zstd', chunk_size=1048576, singularity_threshold=0.05, scene=True, scene_rate=60.0)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        path: PathBuf,
        robot: Option<&PyRobot>,
        metres_per_unit: f64,
        compression: &str,
        chunk_size: u64,
        singularity_threshold: f64,
        scene: bool,
        scene_rate: Option<f64>,
    ) -> PyResult<Self> {
        let s = settings(
            metres_per_unit,
            chunk_size,
            compression,
            singularity_threshold,
            scene,
            scene_rate,
        )?;
        let logger = clog::Logger::create(&path, &robot_or_reference(robot), &s)
            .map_err(|e| log_err_at(e, &path))?;
        Ok(Self {
            inner: Some(logger),
            path,
            steps: 0,
        })
    }

    /// Log one step at time ``t`` (s, ≥ 0, non-decreasing) with the platform ``pose`` (3,) and
    /// whatever else the run has, each (3,) unless noted: ``velocity``, ``acceleration``,
    /// ``reference`` (x_d), ``joint_reference`` (q_d), ``leg_lengths``, ``leg_rates``,
    /// ``base_angles``, ``platform_angles``, ``pose_error``, ``joint_error``, ``force``,
    /// ``reactions`` (3, 2), and the scalars ``det_jacobian``, ``kinetic_energy``,
    /// ``potential_energy``, ``closure_residual``. What is left out and the geometry gives
    /// (leg lengths, angles, det J_A, errors from the reference) is derived from the pose.
    /// Non-finite values are allowed: they are flagged in the log, not written.
    #[pyo3(signature = (t, pose, *, velocity=None, acceleration=None, reference=None, joint_reference=None, leg_lengths=None, leg_rates=None, base_angles=None, platform_angles=None, pose_error=None, joint_error=None, force=None, reactions=None, det_jacobian=None, kinetic_energy=None, potential_energy=None, closure_residual=None))]
    #[allow(clippy::too_many_arguments)]
    fn log<'py>(
        &mut self,
        t: f64,
        pose: Arr<'py>,
        velocity: Option<Arr<'py>>,
        acceleration: Option<Arr<'py>>,
        reference: Option<Arr<'py>>,
        joint_reference: Option<Arr<'py>>,
        leg_lengths: Option<Arr<'py>>,
        leg_rates: Option<Arr<'py>>,
        base_angles: Option<Arr<'py>>,
        platform_angles: Option<Arr<'py>>,
        pose_error: Option<Arr<'py>>,
        joint_error: Option<Arr<'py>>,
        force: Option<Arr<'py>>,
        reactions: Option<Arr<'py>>,
        det_jacobian: Option<f64>,
        kinetic_energy: Option<f64>,
        potential_energy: Option<f64>,
        closure_residual: Option<f64>,
    ) -> PyResult<()> {
        // Non-finite values are the log's to flag, so read the arrays without the finiteness
        // check of `vec3` (shapes still checked).
        let o3 = |a: &Option<Arr<'py>>, name: &str| a.as_ref().map(|a| any3(a, name)).transpose();
        let reactions = match &reactions {
            None => None,
            Some(r) => {
                let v = r.as_array();
                if v.shape() != [3, 2] {
                    return Err(value(format!(
                        "reactions must have shape (3, 2), got {:?}",
                        v.shape()
                    )));
                }
                Some(std::array::from_fn(|i| Vec2::new(v[[i, 0]], v[[i, 1]])))
            }
        };
        let step = clog::Step {
            t,
            pose: any3(&pose, "pose")?,
            velocity: o3(&velocity, "velocity")?,
            acceleration: o3(&acceleration, "acceleration")?,
            reference: o3(&reference, "reference")?,
            joint_reference: o3(&joint_reference, "joint_reference")?,
            leg_lengths: o3(&leg_lengths, "leg_lengths")?,
            leg_rates: o3(&leg_rates, "leg_rates")?,
            base_angles: o3(&base_angles, "base_angles")?,
            platform_angles: o3(&platform_angles, "platform_angles")?,
            pose_error: o3(&pose_error, "pose_error")?,
            joint_error: o3(&joint_error, "joint_error")?,
            force: o3(&force, "force")?,
            reactions,
            det_jacobian,
            kinetic_energy,
            potential_energy,
            closure_residual,
            limits: None,
        };
        self.open()?.log_step(&step).map_err(log_err)
    }

    /// Log an event (a ``foxglove.Log`` on ``/rpr/events``) at time ``t``: ``level`` "debug",
    /// "info", "warning" or "error".
    #[pyo3(signature = (t, message, level="info"))]
    fn event(&mut self, t: f64, message: &str, level: &str) -> PyResult<()> {
        let level = match level {
            "debug" => clog::EventLevel::Debug,
            "info" => clog::EventLevel::Info,
            "warning" => clog::EventLevel::Warning,
            "error" => clog::EventLevel::Error,
            l => {
                return Err(value(format!(
                    "level must be \"debug\", \"info\", \"warning\" or \"error\", got {l:?}"
                )));
            }
        };
        self.open()?.event(t, level, message).map_err(log_err)
    }

    /// Record how the run ended (an event at the last step; the ``rpr3.run`` metadata).
    #[pyo3(signature = (message, normal=true))]
    fn outcome(&mut self, message: &str, normal: bool) -> PyResult<()> {
        self.open()?.log_outcome(message, normal).map_err(log_err)
    }

    /// Finish the current chunk and write it out now.
    fn flush(&mut self, py: Python<'_>) -> PyResult<()> {
        let l = self.open()?;
        py.detach(|| l.flush()).map_err(log_err)
    }

    /// Write the summary and close the file; ``{"steps", "messages", "bytes"}``. Closing twice
    /// is an error.
    fn close(&mut self, py: Python<'_>) -> PyResult<Py<PyDict>> {
        self.open()?;
        let l = self.inner.take().expect("checked open");
        self.steps = l.steps();
        let stats = py
            .detach(|| l.finish())
            .map_err(|e| log_err_at(e, &self.path))?;
        Ok(stats_dict(py, &stats)?.unbind())
    }

    /// Steps logged so far.
    #[getter]
    fn steps(&self) -> usize {
        self.inner.as_ref().map(|l| l.steps()).unwrap_or(self.steps)
    }

    /// Whether the log is closed.
    #[getter]
    fn closed(&self) -> bool {
        self.inner.is_none()
    }

    /// The file's path.
    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    fn __enter__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    /// Close the log (also when the block raised: a log of what ran is still whole).
    #[pyo3(signature = (*_args))]
    fn __exit__(
        &mut self,
        py: Python<'_>,
        _args: &Bound<'_, pyo3::types::PyTuple>,
    ) -> PyResult<bool> {
        if self.inner.is_some() {
            self.close(py)?;
        }
        Ok(false)
    }

    fn __repr__(&self) -> String {
        format!(
            "Logger({:?}, {} steps{})",
            self.path.display().to_string(),
            self.steps(),
            if self.closed() { ", closed" } else { "" }
        )
    }
}

/// A log read back by ``rpr3.read_log``: the signals as numpy arrays by name (``log["pose"]``,
/// ``log.signals``), the events, the metadata, and whether the file was whole.
#[pyclass(name = "LogData", module = "rpr3", frozen)]
pub struct PyLogData {
    inner: clog::LogData,
}

const BOOLEAN: [&str; 3] = ["force_active", "stroke_active", "stroke_infeasible"];

impl PyLogData {
    fn array<'py>(&self, py: Python<'py>, name: &str) -> Option<Bound<'py, PyAny>> {
        let s = self.inner.get(name)?;
        let n = s.rows();
        Some(if BOOLEAN.contains(&name) {
            let b: Vec<bool> = s.values.iter().map(|v| *v == 1.0).collect();
            if s.width == 1 {
                Array1::from_vec(b).into_pyarray(py).into_any()
            } else {
                Array2::from_shape_vec((n, s.width), b)
                    .expect("rows × width")
                    .into_pyarray(py)
                    .into_any()
            }
        } else {
            match s.width {
                1 => Array1::from_vec(s.values.clone())
                    .into_pyarray(py)
                    .into_any(),
                6 => Array3::from_shape_vec((n, 3, 2), s.values.clone())
                    .expect("rows × 3 × 2")
                    .into_pyarray(py)
                    .into_any(),
                w => Array2::from_shape_vec((n, w), s.values.clone())
                    .expect("rows × width")
                    .into_pyarray(py)
                    .into_any(),
            }
        })
    }
}

#[pymethods]
impl PyLogData {
    /// A signal by name: (N,) for scalars, (N, 3) for poses and per-leg values, (N, 3, 2) for
    /// ``reactions``, booleans for ``force_active``, ``stroke_active``, ``stroke_infeasible``.
    /// NaN where a step did not have the value (or had it non-finite).
    fn __getitem__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        self.array(py, name).ok_or_else(|| {
            errors::key(format!(
                "no signal {name:?} in this log; it has {}",
                self.keys().join(", ")
            ))
        })
    }
    fn __contains__(&self, name: &str) -> bool {
        self.inner.get(name).is_some()
    }
    /// The signal names.
    fn keys(&self) -> Vec<String> {
        self.inner.signals.keys().cloned().collect()
    }
    /// Every signal, name → array.
    #[getter]
    fn signals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for k in self.inner.signals.keys() {
            d.set_item(k, self.array(py, k))?;
        }
        Ok(d)
    }
    /// Time (N,).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.array(py, "t")
            .unwrap_or_else(|| Array1::<f64>::zeros(0).into_pyarray(py).into_any())
    }
    /// The events: a list of ``(t, level, message)``, level "debug" | "info" | "warning" | "error".
    #[getter]
    fn events<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(
            py,
            self.inner
                .events
                .iter()
                .map(|e| (e.t, e.level.name(), e.message.clone())),
        )
    }
    /// The metadata records, name → {key: value} (``rpr3``: robot and scale; ``rpr3.run``: steps, outcome).
    #[getter]
    fn metadata<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in &self.inner.metadata {
            d.set_item(k, v.clone().into_pyobject(py)?)?;
        }
        Ok(d)
    }
    /// Messages per topic.
    #[getter]
    fn topics(&self) -> std::collections::BTreeMap<String, u64> {
        self.inner.topics.clone()
    }
    /// Whether the file is whole (summary, indexes, footer); False for a run cut short, whose
    /// finished chunks were read.
    #[getter]
    fn complete(&self) -> bool {
        self.inner.complete
    }
    /// Why reading stopped before the end of a file cut short, or None.
    #[getter]
    fn stopped(&self) -> Option<String> {
        self.inner.stopped.clone()
    }
    fn __len__(&self) -> usize {
        self.inner.len()
    }
    fn __repr__(&self) -> String {
        format!(
            "LogData({} steps, {} signals, {} events{})",
            self.inner.len(),
            self.inner.signals.len(),
            self.inner.events.len(),
            if self.inner.complete {
                ""
            } else {
                ", cut short"
            }
        )
    }
}

/// Read an MCAP log written by rpr3 (``to_mcap``, ``rpr3.Logger``, ``simulate(log=...)``):
/// the signals as numpy arrays. A file cut short (a run killed half-way) is read up to its
/// last whole chunk, with ``complete`` False. Raises OSError if the file cannot be read,
/// rpr3.LogError if it is not an rpr3 log or is damaged.
#[pyfunction]
pub fn read_log(py: Python<'_>, path: PathBuf) -> PyResult<PyLogData> {
    let inner = py
        .detach(|| clog::read_log(&path))
        .map_err(|e| log_err_at(e, &path))?;
    Ok(PyLogData { inner })
}

/// Where `rpr3.simulate(..., log=..., live=...)` streams: nowhere, a file of its own, the
/// caller's `rpr3.Logger`, or a live view only; a live view can go with any of them.
pub(crate) struct LogTarget<'py> {
    sink: Sink<'py>,
    live: Option<LiveReturn<'py>>,
}

enum Sink<'py> {
    None,
    Owned(Box<clog::Logger>),
    Borrowed(PyRefMut<'py, PyLogger>),
}

/// What becomes of the live server after the run: stopped (one of the run's own), or handed
/// back to the caller's `rpr3.LiveServer`.
enum LiveReturn<'py> {
    Stop,
    To(PyRefMut<'py, PyLiveServer>),
}

/// The server of the `live` argument: None, True (port 8765), a port, or an `rpr3.LiveServer`.
fn live_server<'py>(
    live: Option<&Bound<'py, PyAny>>,
) -> PyResult<Option<(clog::LiveServer, LiveReturn<'py>)>> {
    let Some(obj) = live.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    if let Ok(s) = obj.cast::<PyLiveServer>() {
        let mut s = s
            .try_borrow_mut()
            .map_err(|_| value("live: the rpr3.LiveServer is in use"))?;
        let Some(mut server) = s.inner.take() else {
            return Err(value("live: the rpr3.LiveServer is closed"));
        };
        server.restart();
        return Ok(Some((server, LiveReturn::To(s))));
    }
    let port = if let Ok(b) = obj.cast::<pyo3::types::PyBool>() {
        if !b.is_true() {
            return Ok(None);
        }
        live_defaults().port
    } else {
        obj.extract::<u16>().map_err(|_| {
            value("live must be True, a port (an int in [0, 65535]) or an rpr3.LiveServer")
        })?
    };
    let server = clog::LiveServer::start(&clog::LiveSettings {
        port,
        ..Default::default()
    })
    .map_err(log_err)?;
    Ok(Some((server, LiveReturn::Stop)))
}

impl<'py> LogTarget<'py> {
    /// From the `log` argument (None, a path — str or os.PathLike —, or an `rpr3.Logger` of the
    /// same robot) and the `live` argument (None, True, a port, or an `rpr3.LiveServer`).
    pub(crate) fn new(
        log: Option<&Bound<'py, PyAny>>,
        live: Option<&Bound<'py, PyAny>>,
        robot: &core::Robot,
    ) -> PyResult<Self> {
        let mut sink = match log.filter(|o| !o.is_none()) {
            None => Sink::None,
            Some(obj) => match obj.cast::<PyLogger>() {
                Ok(l) => {
                    let mut l = l
                        .try_borrow_mut()
                        .map_err(|_| value("log: the rpr3.Logger is in use"))?;
                    if l.open()?.robot().description() != robot.description() {
                        return Err(value(
                            "log: the rpr3.Logger draws another robot than the one simulated",
                        ));
                    }
                    Sink::Borrowed(l)
                }
                Err(_) => {
                    let path: PathBuf = obj.extract().map_err(|_| {
                        value("log must be a path (str or os.PathLike) or an rpr3.Logger")
                    })?;
                    Sink::Owned(Box::new(
                        clog::Logger::create(&path, robot, &LogSettings::default())
                            .map_err(|e| log_err_at(e, &path))?,
                    ))
                }
            },
        };
        let live = match live_server(live)? {
            None => None,
            Some((server, back)) => {
                match &mut sink {
                    Sink::None => {
                        sink = Sink::Owned(Box::new(
                            clog::Logger::live(server, robot, &LogSettings::default())
                                .map_err(log_err)?,
                        ))
                    }
                    Sink::Owned(l) => {
                        l.set_live(Some(server));
                    }
                    Sink::Borrowed(l) => {
                        l.open()?.set_live(Some(server));
                    }
                }
                Some(back)
            }
        };
        Ok(Self { sink, live })
    }

    /// The logger to observe the run with.
    pub(crate) fn logger(&mut self) -> Option<&mut clog::Logger> {
        match &mut self.sink {
            Sink::None => None,
            Sink::Owned(l) => Some(l.as_mut()),
            Sink::Borrowed(l) => l.inner.as_mut(),
        }
    }

    /// After the run: the run's outcome logged (and served), the live server stopped or handed
    /// back, an owned log closed. A log error comes first (the run stopped because of it).
    pub(crate) fn finish(
        mut self,
        result: &Result<core::Trajectory, Box<core::SimulationFailure>>,
        error: Option<clog::LogError>,
    ) -> PyResult<()> {
        let logged = match error {
            Some(e) => Err(log_err(e)),
            None => self.log_outcome(result),
        };
        if let Some(back) = self.live.take() {
            let server = self.logger().and_then(|l| l.set_live(None));
            match back {
                LiveReturn::Stop => drop(server),
                LiveReturn::To(mut s) => s.inner = server,
            }
        }
        let normal = logged?;
        match self.sink {
            Sink::Owned(l) if normal.is_some() => l.finish().map(|_| ()).map_err(log_err),
            _ => Ok(()),
        }
    }

    /// Log how the run ended, into an owned log always, into the caller's only when abnormal.
    /// `None` when the run never started (bad settings, a bad initial state).
    fn log_outcome(
        &mut self,
        result: &Result<core::Trajectory, Box<core::SimulationFailure>>,
    ) -> PyResult<Option<bool>> {
        let outcome = match result {
            Ok(_) => ("completed".to_string(), true),
            Err(f)
                if matches!(
                    f.error,
                    core::SimulationError::InvalidSettings { .. }
                        | core::SimulationError::InitialState(_)
                ) =>
            {
                return Ok(None);
            }
            Err(f) => f.outcome().unwrap_or_else(|| (f.error.to_string(), false)),
        };
        let owned = matches!(self.sink, Sink::Owned(_));
        if let Some(l) = self.logger() {
            if owned || !outcome.1 {
                l.log_outcome(&outcome.0, outcome.1).map_err(log_err)?;
            }
        }
        Ok(Some(outcome.1))
    }
}

/// A live view of runs: a WebSocket server that Foxglove connects to ("Open connection →
/// Foxglove WebSocket → ``url``"), serving each run given to it (``rpr3.simulate(...,
/// live=server)``, ``rpr3.serve_live(run, server)``) with the topics and schemas of the logs,
/// paced to wall time: ``speed`` simulated seconds per second (default 1; ``inf``: no wait).
/// ``host`` (default "127.0.0.1"), ``port`` (default 8765; 0 picks a free one). Raises
/// ValueError for a speed that is not > 0, ``rpr3.LogError`` when the server cannot start (the
/// port is taken). ``close()`` (or a ``with`` block) stops it.
///
/// No client can stall it: a client that stops reading (a backgrounded browser tab) has at most
/// 16384 messages queued (about 5 MB; the oldest are dropped to make room) and the run keeps its
/// pace; ``close()`` takes at most 0.5 s, cutting off the clients that do not read
/// (``cut_off``).
#[pyclass(name = "LiveServer", module = "rpr3")]
pub struct PyLiveServer {
    inner: Option<clog::LiveServer>,
    url: String,
    port: u16,
    cut_off: usize,
}

impl PyLiveServer {
    fn open(&mut self) -> PyResult<&mut clog::LiveServer> {
        crate::errors::open(&mut self.inner, || "the rpr3.LiveServer".into())
    }
}

#[pymethods]
impl PyLiveServer {
    #[new]
    #[pyo3(signature = (port=live_defaults().port, *, host=None, speed=live_defaults().speed), text_signature = "(port=8765, *, host='127.0.0.1', speed=1.0)")]
    fn new(py: Python<'_>, port: u16, host: Option<String>, speed: f64) -> PyResult<Self> {
        let settings = clog::LiveSettings {
            host: host.unwrap_or_else(|| live_defaults().host),
            port,
            speed,
            ..live_defaults()
        };
        let server = py
            .detach(|| clog::LiveServer::start(&settings))
            .map_err(log_err)?;
        Ok(Self {
            url: server.url(),
            port: server.port(),
            inner: Some(server),
            cut_off: 0,
        })
    }

    /// The address to open in Foxglove, ``ws://host:port``.
    #[getter]
    fn url(&self) -> String {
        self.url.clone()
    }

    /// The port served on.
    #[getter]
    fn port(&self) -> u16 {
        self.port
    }

    /// Whether the server is stopped.
    #[getter]
    fn closed(&self) -> bool {
        self.inner.is_none()
    }

    /// Wait until a client (Foxglove) has subscribed to its topics — no new subscription for
    /// ``settle`` seconds (default 0.5) after the first — or ``timeout`` seconds (default 60)
    /// have passed. Returns whether a client subscribed.
    #[pyo3(signature = (timeout=clog::LiveServer::CLIENT_TIMEOUT.as_secs_f64(), settle=clog::LiveServer::CLIENT_SETTLE.as_secs_f64()), text_signature = "($self, timeout=60.0, settle=0.5)")]
    fn wait_for_client(&mut self, py: Python<'_>, timeout: f64, settle: f64) -> PyResult<bool> {
        let dur = |v: f64, name: &str| {
            std::time::Duration::try_from_secs_f64(v)
                .map_err(|_| value(format!("{name} must be finite and >= 0, got {v}")))
        };
        let (timeout, settle) = (dur(timeout, "timeout")?, dur(settle, "settle")?);
        let server = self.open()?;
        Ok(py.detach(|| server.wait_for_client(timeout, settle)))
    }

    /// Clients cut off when the server closed: they had stopped reading, and what was queued
    /// for them was dropped (0 while it is open).
    #[getter]
    fn cut_off(&self) -> usize {
        self.cut_off
    }

    /// Stop serving, in at most 0.5 s: the reading clients get what is queued for them (0.3 s),
    /// then the clients are disconnected; those that have not closed 0.2 s later are cut off
    /// (``cut_off``). Closing twice does nothing.
    fn close(&mut self, py: Python<'_>) {
        if let Some(s) = self.inner.take() {
            self.cut_off = py.detach(|| s.stop());
        }
    }

    fn __enter__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    #[pyo3(signature = (*_args))]
    fn __exit__(&mut self, py: Python<'_>, _args: &Bound<'_, pyo3::types::PyTuple>) -> bool {
        self.close(py);
        false
    }

    fn __repr__(&self) -> String {
        format!(
            "LiveServer({:?}{})",
            self.url,
            if self.closed() { ", closed" } else { "" }
        )
    }
}

/// Serve a finished run (a ``Trajectory``, ``ClikResult`` or ``ScenarioResult``) live through
/// ``server`` (an ``rpr3.LiveServer``), paced to wall time at its speed: the same messages its
/// log holds, ``robot`` drawn (default the reference design). Returns ``{"steps", "messages",
/// "bytes"}`` (``bytes`` 0: nothing is written). Raises ValueError for a run that does not match
/// ``robot`` or a closed server.
#[pyfunction]
#[pyo3(signature = (run, server, robot=None))]
pub fn serve_live(
    py: Python<'_>,
    run: &Bound<'_, PyAny>,
    server: &Bound<'_, PyLiveServer>,
    robot: Option<&PyRobot>,
) -> PyResult<Py<PyDict>> {
    let robot = robot_or_reference(robot);
    let mut srv = server
        .try_borrow_mut()
        .map_err(|_| value("server: the rpr3.LiveServer is in use"))?;
    let mut live = srv.inner.take().ok_or_else(|| value("server: closed"))?;
    live.restart();
    let mut logger = clog::Logger::live(live, &robot, &LogSettings::default()).map_err(log_err)?;
    fn serve<R: RunRecord + Sync>(
        py: Python<'_>,
        robot: &core::Robot,
        logger: &mut clog::Logger,
        run: &R,
    ) -> PyResult<()> {
        clog::check_geometry(robot, run).map_err(log_err)?;
        py.detach(|| logger.log_run(run)).map_err(log_err)
    }
    let served = if let Ok(r) = run.cast::<crate::simulate::PyTrajectory>() {
        serve(py, &robot, &mut logger, &r.borrow().inner)
    } else if let Ok(r) = run.cast::<crate::control::PyClikResult>() {
        serve(py, &robot, &mut logger, &r.borrow().run)
    } else if let Ok(r) = run.cast::<crate::control::PyScenarioResult>() {
        serve(py, &robot, &mut logger, &r.borrow().inner)
    } else {
        Err(value(
            "run must be an rpr3.Trajectory, rpr3.ClikResult or rpr3.ScenarioResult",
        ))
    };
    srv.inner = logger.set_live(None);
    let stats = logger.finish().map_err(log_err)?;
    served?;
    Ok(stats_dict(py, &stats)?.unbind())
}

/// Rewrite a log cut short by a crash (``path``) into a complete, indexed MCAP file holding
/// every finished chunk — summary, indexes, footer — that Foxglove then opens and seeks;
/// written to ``output`` (default: over ``path``, through a temporary file). A complete file is
/// left as it is. Returns ``{"already_complete", "messages", "steps", "chunks", "bytes_in",
/// "bytes_out", "stopped", "path"}``. Raises OSError if the file cannot be read or written,
/// ``rpr3.LogError`` if it is not an MCAP file.
#[pyfunction]
#[pyo3(signature = (path, output=None))]
pub fn repair_log(py: Python<'_>, path: PathBuf, output: Option<PathBuf>) -> PyResult<Py<PyDict>> {
    let r = py
        .detach(|| clog::repair_log(&path, output.as_deref()))
        .map_err(|e| log_err_at(e, &path))?;
    let d = crate::convert::fields_dict!(
        py,
        r,
        [
            already_complete,
            messages,
            steps,
            chunks,
            bytes_in,
            bytes_out,
            stopped,
            path
        ]
    )?;
    Ok(d.unbind())
}

/// `core::simulate`, observed by `logger` when there is one; the first log error is kept in
/// `error` (the run stops there).
pub(crate) fn simulate_logged(
    logger: Option<&mut clog::Logger>,
    error: &mut Option<clog::LogError>,
    robot: &core::Robot,
    pose0: &Pose,
    velocity0: &Vec3,
    force: impl core::ForceLaw,
    settings: &core::SimulationSettings,
) -> Result<core::Trajectory, Box<core::SimulationFailure>> {
    match logger {
        None => {
            let spare = crate::simulate::spare_trajectory();
            core::simulate::simulate_reusing(robot, pose0, velocity0, force, settings, spare)
        }
        Some(l) => {
            core::simulate::simulate_observed(robot, pose0, velocity0, force, settings, &mut |tr| {
                l.observe(tr).map_err(|e| {
                    let msg = e.to_string();
                    error.get_or_insert(e);
                    msg
                })
            })
        }
    }
}

/// Add this family to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("LogError", py.get_type::<errors::LogError>())?;
    m.add_class::<PyLogger>()?;
    m.add_class::<PyLogData>()?;
    m.add_function(wrap_pyfunction!(read_log, m)?)?;
    m.add_class::<PyLiveServer>()?;
    m.add_function(wrap_pyfunction!(serve_live, m)?)?;
    m.add_function(wrap_pyfunction!(repair_log, m)?)?;
    Ok(())
}
