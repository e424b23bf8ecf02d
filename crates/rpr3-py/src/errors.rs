//! The one mapping of core errors onto Python exceptions: every core error type has its
//! function here, and the bindings call these (nowhere else builds an exception from a core
//! error). Bad arguments → `ValueError` naming the argument; numerical outcomes → the
//! `rpr3.Error` family, one class per cause:
//!
//! ```text
//! Error
//! ├── ConvergenceError       an iteration (Newton, an SVD) did not meet its tolerance/cap
//! ├── SingularityError       a singular J_A where it must be inverted (a leg's type-1
//! │                          singularity: B_ii = 0)
//! │   └── DegenerateLegError a leg of zero length (its direction is undefined)
//! ├── NoSolutionError        no pose realises the leg lengths (a leg that cannot reach its
//! │                          platform joint; coincident distal points)
//! ├── NumericalError         a non-finite intermediate from accepted inputs
//! ├── MassMatrixError        a controller's M(x) is not invertible
//! ├── QpInfeasibleError      the force-limited controller's QP has no solution
//! ├── SimulationError        a simulation stopped early (trajectory, time)
//! │   └── WorkspaceError     it left the valid region (a stroke, a zero-length leg)
//! ├── IdentificationError    data that do not excite the parameters, a solver failure
//! └── LogError               (crate::log) a log that cannot be written or read
//! ```

use crate::simulate::PyTrajectory;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::{PyErr, create_exception};
use rpr3_core as core;
use rpr3_core::{ControlError, KinematicsError, ModelError};

create_exception!(
    _rpr3,
    Error,
    PyException,
    "Base class of rpr3's numerical failures."
);
create_exception!(
    _rpr3,
    ConvergenceError,
    Error,
    "An iteration (Newton's, an SVD's) did not meet its tolerance within its cap."
);
create_exception!(
    _rpr3,
    SingularityError,
    Error,
    "A singular Jacobian where it must be inverted."
);
create_exception!(
    _rpr3,
    DegenerateLegError,
    SingularityError,
    "A leg of zero length: its direction, hence the Jacobian, is undefined."
);
create_exception!(
    _rpr3,
    NoSolutionError,
    Error,
    "No pose realises the given leg lengths."
);
create_exception!(
    _rpr3,
    NumericalError,
    Error,
    "A computation on accepted inputs produced NaN or an infinity."
);
create_exception!(
    _rpr3,
    MassMatrixError,
    Error,
    "A controller's mass matrix M(x) is not invertible."
);
create_exception!(
    _rpr3,
    QpInfeasibleError,
    Error,
    "The force-limited controller's QP has no solution (or its solver failed)."
);
create_exception!(
    _rpr3,
    SimulationError,
    Error,
    "A simulation stopped early; `trajectory` holds the samples so far, `time` when."
);
create_exception!(
    _rpr3,
    WorkspaceError,
    SimulationError,
    "A simulation left the valid region (a stroke left, a leg of zero length)."
);
create_exception!(
    _rpr3,
    IdentificationError,
    Error,
    "Identification failed: data that do not excite the parameters, or the conic solver failed."
);

/// Add the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("ConvergenceError", py.get_type::<ConvergenceError>())?;
    m.add("SingularityError", py.get_type::<SingularityError>())?;
    m.add("DegenerateLegError", py.get_type::<DegenerateLegError>())?;
    m.add("NoSolutionError", py.get_type::<NoSolutionError>())?;
    m.add("NumericalError", py.get_type::<NumericalError>())?;
    m.add("MassMatrixError", py.get_type::<MassMatrixError>())?;
    m.add("QpInfeasibleError", py.get_type::<QpInfeasibleError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("WorkspaceError", py.get_type::<WorkspaceError>())?;
    m.add("IdentificationError", py.get_type::<IdentificationError>())?;
    Ok(())
}

/// Kinematics errors: bad arguments → `ValueError`; numerical outcomes → the `rpr3.Error`
/// family.
pub fn kin(e: KinematicsError) -> PyErr {
    kin_at(e, None)
}

/// As [`kin`], with the batch row that failed in the message.
pub fn kin_at(e: KinematicsError, row: Option<usize>) -> PyErr {
    let msg = match row {
        Some(r) => format!("row {r}: {e}"),
        None => e.to_string(),
    };
    match e {
        KinematicsError::NonFinite { .. }
        | KinematicsError::OutOfDomain { .. }
        | KinematicsError::NegativeLength { .. }
        | KinematicsError::InvalidSettings { .. } => PyValueError::new_err(msg),
        KinematicsError::NotConverged { .. } | KinematicsError::DecompositionFailed { .. } => {
            ConvergenceError::new_err(msg)
        }
        KinematicsError::Singular { .. } => SingularityError::new_err(msg),
        KinematicsError::DegenerateLeg { .. } => DegenerateLegError::new_err(msg),
        // A leg that cannot reach its joint, or distal points that coincide (the family's
        // direct kinematics cannot eliminate): no pose to give.
        KinematicsError::NoSolution { .. }
        | KinematicsError::Unreachable { .. }
        | KinematicsError::CoincidentDistalPoints { .. } => NoSolutionError::new_err(msg),
        // A leg at its type-1 singularity where its row must be divided by B_ii.
        KinematicsError::LegSingular { .. } => SingularityError::new_err(msg),
        KinematicsError::NonFiniteResult { .. } => NumericalError::new_err(msg),
        _ => Error::new_err(msg),
    }
}

/// An invalid robot description → `ValueError` naming the keyword of `rpr3.Robot`.
pub fn model(e: &ModelError) -> PyErr {
    let msg = match e {
        ModelError::NonFinite { argument, value } => {
            format!("{} must be finite, got {value}", python_name(argument))
        }
        ModelError::OutOfDomain {
            argument,
            value,
            limit,
        } => format!(
            "{} = {value:e} is outside the accepted domain |value| <= {limit:e}",
            python_name(argument)
        ),
        ModelError::TooSmall {
            argument,
            value,
            min,
        } => format!(
            "{} = {value:e} is below the accepted minimum {min:e}",
            python_name(argument)
        ),
        ModelError::NotPositive { argument, value } => {
            format!("{} must be positive, got {value}", python_name(argument))
        }
        ModelError::Negative { argument, value } => {
            format!("{} must be >= 0, got {value}", python_name(argument))
        }
        ModelError::InvalidStroke { leg, min, max } => {
            format!("stroke[{leg}]: need 0 <= min < max, got ({min}, {max})")
        }
        other => other.to_string(),
    };
    PyValueError::new_err(msg)
}

/// The keyword of `rpr3.Robot` for a field of the core's description.
fn python_name(field: &str) -> String {
    match field {
        "platform_inertia.mass" => return "platform_mass".into(),
        "platform_inertia.inertia" => return "platform_inertia".into(),
        f if f.starts_with("damping.actuated") => {
            return f.replace("damping.actuated", "actuator_damping");
        }
        f if f.starts_with("damping.base_joint") => {
            return f.replace("damping.base_joint", "base_damping");
        }
        f if f.starts_with("damping.platform_joint") => {
            return f.replace("damping.platform_joint", "platform_damping");
        }
        _ => {}
    }
    if let Some(rest) = field.strip_prefix("legs[") {
        if let Some((i, name)) = rest.split_once("].") {
            return format!("{name}[{i}]");
        }
    }
    field.to_string()
}

/// A controller's failure: a bad time → `ValueError`; the model's kinematics as [`kin`];
/// a singular `J_A` → `SingularityError`; `M(x)` not invertible → `MassMatrixError`; no QP
/// solution → `QpInfeasibleError`.
pub fn control(e: ControlError) -> PyErr {
    let msg = e.to_string();
    match e {
        ControlError::InvalidTime { .. } => PyValueError::new_err(msg),
        ControlError::Kinematics(k) => kin(k),
        ControlError::Singular { .. } => SingularityError::new_err(msg),
        ControlError::MassMatrixNotInvertible { .. } => MassMatrixError::new_err(msg),
        ControlError::QpInfeasible { .. } => QpInfeasibleError::new_err(msg),
        _ => Error::new_err(msg),
    }
}

/// Force limits that cannot be built → `ValueError` naming the argument (`force_limit`,
/// `force_min`, `force_max` or `horizon`).
pub fn force_limits(e: core::control::ForceLimitsError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Invalid CLIK settings → `ValueError`.
pub fn clik(e: core::ClikError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Sampled data that cannot make a reference → `ValueError`.
pub fn reference(e: core::reference::ReferenceError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A run's times or sampled forces that cannot make a run → `ValueError`.
pub fn held(e: core::reference::HeldForcesError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// An unknown scenario or an invalid override → `ValueError`.
pub fn scenario(e: core::scenario::ScenarioError) -> PyErr {
    PyValueError::new_err(e.0)
}

/// Identification errors: bad input → `ValueError`; a failing sample the kinematics mapping
/// with its index; data that do not excite the parameters and solver failures
/// `IdentificationError`; a pendulum run `SimulationError` (with `time`, no trajectory).
pub fn ident(py: Python<'_>, e: core::ident::IdentError) -> PyErr {
    use core::ident::IdentError as E;
    match e {
        E::InvalidInput { .. } => value(e.to_string()),
        E::Sample { index, error } => kin_at(error, Some(index)),
        E::NotExciting { .. } | E::Solver { .. } => IdentificationError::new_err(e.to_string()),
        E::Simulation { t, .. } => {
            let err = SimulationError::new_err(e.to_string());
            let v = err.value(py);
            let _ = v.setattr("time", t);
            let _ = v.setattr("trajectory", py.None());
            err
        }
        _ => Error::new_err(e.to_string()),
    }
}

/// A simulation that stopped early: bad settings → `ValueError`; a bad initial state as
/// [`kin`] (bad arguments named `pose0/velocity0`); leaving the strokes or a leg of zero
/// length → `WorkspaceError`; the rest → `SimulationError`. The exception carries
/// `trajectory` (the samples so far) and `time`.
pub fn simulation(py: Python<'_>, f: core::SimulationFailure) -> PyErr {
    let msg = f.to_string();
    let trajectory = Py::new(
        py,
        PyTrajectory {
            inner: f.trajectory,
        },
    )
    .ok()
    .map(|t| t.into_any());
    simulation_error(py, &f.error, msg, trajectory)
}

/// [`simulation`]'s exception for `error` (message `msg`), carrying `trajectory` (any Python
/// object: a `Trajectory`, a member's dict of arrays) and `time`.
pub fn simulation_error(
    py: Python<'_>,
    error: &core::SimulationError,
    msg: String,
    trajectory: Option<Py<PyAny>>,
) -> PyErr {
    use core::SimulationError as E;
    let (err, t) = match error {
        E::InvalidSettings { .. } => return value(msg),
        E::InitialState(e) => {
            let e2 = kin(e.clone());
            return if e2.is_instance_of::<PyValueError>(py) {
                value(format!("pose0/velocity0: {e}"))
            } else {
                e2
            };
        }
        E::OutsideStroke { t, .. } | E::OutsideRange { t, .. } => {
            (WorkspaceError::new_err(msg), *t)
        }
        E::Dynamics {
            t,
            error: KinematicsError::DegenerateLeg { .. },
        } => (WorkspaceError::new_err(msg), *t),
        E::Dynamics { t, .. }
        | E::NonFinite { t, .. }
        | E::Force { t, .. }
        | E::Integrator { t, .. }
        | E::Observer { t, .. } => (SimulationError::new_err(msg), *t),
        _ => (SimulationError::new_err(msg), f64::NAN),
    };
    let v = err.value(py);
    let _ = v.setattr("trajectory", trajectory);
    let _ = v.setattr("time", t);
    err
}

/// Scalar arguments in the accepted domain (finite, at most `1e15` in magnitude), else a
/// `ValueError` naming the first bad one.
pub fn check_args(args: &[(&'static str, f64)]) -> PyResult<()> {
    for &(name, v) in args {
        rpr3_core::domain::check_value(name, 0, v).map_err(|_| {
            value(format!(
                "{name} must be finite with |{name}| <= {:e}, got {v}",
                rpr3_core::domain::MAX_MAGNITUDE
            ))
        })?;
    }
    Ok(())
}

/// A scalar result, or `NumericalError` if it is not finite.
pub fn finite_result(quantity: &'static str, v: f64) -> PyResult<f64> {
    rpr3_core::domain::check_result(quantity, [v].iter()).map_err(kin)?;
    Ok(v)
}

/// A resource a Python object holds until it is closed: `Ok` while it is open, else the
/// `ValueError` "{what} is closed".
pub fn open<T>(inner: &mut Option<T>, what: impl FnOnce() -> String) -> PyResult<&mut T> {
    inner
        .as_mut()
        .ok_or_else(|| value(format!("{} is closed", what())))
}

/// A `ValueError` with a message.
pub fn value(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// An argument that could not be extracted, as pyo3's own argument extraction reports it:
/// the error unchanged (numpy's `TypeError` or `ValueError`), with the note "while
/// processing '{name}'".
pub fn argument(py: Python<'_>, name: &str, e: PyErr) -> PyErr {
    let _ = e
        .value(py)
        .call_method1("add_note", (format!("while processing '{name}'"),));
    e
}

/// A missing key → `KeyError`.
pub fn key(msg: impl Into<String>) -> PyErr {
    pyo3::exceptions::PyKeyError::new_err(msg.into())
}

/// A bad robot or run file → `ValueError` (its message names the file, the key and the line);
/// a file that cannot be read or written → `OSError` (`FileNotFoundError` when it is missing).
pub fn file(e: rpr3_core::FileError, path: Option<&std::path::Path>) -> PyErr {
    match &e {
        rpr3_core::FileError::Io { file, .. } => {
            let missing = path.is_some_and(|p| p == file.as_path()) && !file.exists();
            if missing {
                pyo3::exceptions::PyFileNotFoundError::new_err(e.to_string())
            } else {
                pyo3::exceptions::PyOSError::new_err(e.to_string())
            }
        }
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// Design studies: bad settings → `ValueError`; a design's failure → as [`kin_at`] with the
/// design's index.
pub fn design(e: rpr3_core::design::DesignError) -> PyErr {
    use rpr3_core::design::DesignError;
    match e {
        DesignError::InvalidSettings { .. } => PyValueError::new_err(e.to_string()),
        DesignError::Design { index, error } => kin_at(error, Some(index)),
        other => Error::new_err(other.to_string()),
    }
}

create_exception!(
    _rpr3,
    LogError,
    Error,
    "A log that cannot be written, read or repaired: not an MCAP file, not a log of rpr3, damaged where it should be whole; or a live view whose server cannot start."
);

/// Core log errors onto Python: I/O → `OSError` (its errno subclass, with `path` when given),
/// bad settings and times → `ValueError`, the rest → `rpr3.LogError`.
pub fn log(e: rpr3_core::log::LogError, path: Option<&std::path::Path>) -> PyErr {
    use rpr3_core::log::LogError as E;
    match (e, path) {
        (E::Io(io), Some(path)) => match io.raw_os_error() {
            Some(code) => pyo3::exceptions::PyOSError::new_err((
                code,
                io.to_string(),
                path.display().to_string(),
            )),
            None => pyo3::exceptions::PyOSError::new_err(format!("{}: {io}", path.display())),
        },
        (E::Io(io), None) => PyErr::from(io),
        (e @ (E::InvalidSettings { .. } | E::Time { .. }), _) => value(e.to_string()),
        (e, _) => LogError::new_err(e.to_string()),
    }
}
