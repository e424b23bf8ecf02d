//! `rpr3.Mechanism`: a member of the planar 3-DOF parallel family (3-RPR, 3-RRR, 3-PRR and
//! robots that mix their legs), a thin wrapper of `rpr3_core::Mechanism`. No mechanics here:
//! the legs are read from Python dicts, the core computes, the results go out as numpy arrays.
//!
//! The pose argument is named `x` (velocity `xd`, acceleration `xdd`), the actuated
//! coordinates `q`: the core's messages name `pose`, `velocity`, `acceleration`, and
//! [`py_name`] renames them so that a `ValueError` names the Python argument.

use crate::convert::{
    Arr, States, array_arg, mat_out, per_state, rows_out, rows3, vec3_arg, vec3_out,
};
use crate::errors::{file, kin, kin_at, value};
use crate::robot::PyRobot;
use numpy::IntoPyArray;
use numpy::ndarray::{Array1, Array2};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rpr3_core as core;
use rpr3_core::mjcf::MjcfSettings;
use rpr3_core::{
    FamilyMode, JointRange, KinematicsError, Leg, LegKind, ModelError, NewtonSettings, Pose, Vec2,
    Vec3,
};
use std::path::PathBuf;

/// A member of the planar 3-DOF parallel family: three legs of any kinds — RPR (the leg
/// length actuated), RRR (the base revolute actuated), PRR (a slider on a fixed rail actuated)
/// — holding one platform (docs/model.md §11). Immutable.
///
/// ``Mechanism(legs)``: ``legs`` is a list of 3 dicts, each ``{"kind": "RPR" | "RRR" |
/// "PRR", "base": (x, y), "platform": (x, y), "working_mode": ±1, "range": (min, max)}``
/// with, for an RRR leg, ``proximal_length`` and ``distal_length``, for a PRR leg
/// ``rail_direction`` (x, y) and ``distal_length``.
#[pyclass(name = "Mechanism", module = "rpr3", frozen)]
pub struct PyMechanism {
    pub inner: core::Mechanism,
}

/// The core's argument names → the Python ones: `pose` → `x`, `velocity` → `xd`,
/// `acceleration` → `xdd` (the others, `q`, `guess`, `phi`, are the same).
pub(crate) fn py_name(e: KinematicsError) -> KinematicsError {
    fn rename(a: &'static str) -> &'static str {
        match a {
            "pose" => "x",
            "velocity" => "xd",
            "acceleration" => "xdd",
            other => other,
        }
    }
    match e {
        KinematicsError::NonFinite {
            argument,
            index,
            value,
        } => KinematicsError::NonFinite {
            argument: rename(argument),
            index,
            value,
        },
        KinematicsError::OutOfDomain {
            argument,
            index,
            value,
            limit,
        } => KinematicsError::OutOfDomain {
            argument: rename(argument),
            index,
            value,
            limit,
        },
        other => other,
    }
}

/// [`kin`] after [`py_name`].
fn kin_x(e: KinematicsError) -> PyErr {
    kin(py_name(e))
}

/// `f` at the pose argument `x` ((3,) or (N, 3)), errors naming `x` and the row.
fn per_x<T>(
    x: &Bound<'_, PyAny>,
    mut f: impl FnMut(&Vec3) -> Result<T, KinematicsError>,
) -> PyResult<States<T>> {
    per_state([(x, "x")], |[x]| f(x).map_err(py_name))
}

/// An invalid description → `ValueError` naming the leg's key of `legs`.
fn model_err(e: ModelError) -> PyErr {
    let m = e.to_string();
    match &e {
        ModelError::InvalidWorkingMode { leg, .. } => {
            value(format!("legs[{leg}].working_mode: {m}"))
        }
        ModelError::InvalidRange { leg, .. } => value(format!("legs[{leg}].range: {m}")),
        _ if m.contains("legs[") => value(m),
        _ => value(format!("legs: {m}")),
    }
}

/// The keys a leg of each kind takes.
const COMMON_KEYS: [&str; 5] = ["kind", "base", "platform", "working_mode", "range"];

fn kind_keys(kind: &str) -> &'static [&'static str] {
    match kind {
        "RRR" => &["proximal_length", "distal_length"],
        "PRR" => &["rail_direction", "distal_length"],
        _ => &[],
    }
}

/// The numbers of the value `v` of key `key` of leg `i`: shape `shape` (`[]` a number, `[2]`
/// a pair).
fn numbers(v: &Bound<'_, PyAny>, i: usize, key: &str, shape: &[usize]) -> PyResult<Vec<f64>> {
    let name = format!("legs[{i}].{key}");
    let a: Arr<'_> = array_arg(v, &name)?;
    let a = a.as_array();
    if a.shape() != shape {
        let what = if shape.is_empty() {
            "a number".to_string()
        } else {
            "a pair (x, y)".to_string()
        };
        return Err(value(format!(
            "{name} must be {what}, got shape {:?}",
            a.shape()
        )));
    }
    Ok(a.iter().copied().collect())
}

/// One leg from its dict (leg `i` of `legs`), checked by `Leg::new`.
fn leg_from(i: usize, obj: &Bound<'_, PyAny>) -> PyResult<Leg> {
    let d = obj.cast::<PyDict>().map_err(|_| {
        PyTypeError::new_err(format!(
            "legs[{i}] must be a dict of the leg's keys, got {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    let kind_obj = d.get_item("kind")?.ok_or_else(|| {
        value(format!(
            "legs[{i}].kind is missing: \"RPR\", \"RRR\" or \"PRR\""
        ))
    })?;
    let kind_name: String = kind_obj
        .extract::<String>()
        .map_err(|_| {
            PyTypeError::new_err(format!(
                "legs[{i}].kind must be a str (\"RPR\", \"RRR\" or \"PRR\")"
            ))
        })?
        .to_ascii_uppercase();
    if !matches!(kind_name.as_str(), "RPR" | "RRR" | "PRR") {
        return Err(value(format!(
            "legs[{i}].kind must be \"RPR\", \"RRR\" or \"PRR\", got {kind_name:?}"
        )));
    }
    let extra = kind_keys(&kind_name);
    for (k, _) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| PyTypeError::new_err(format!("legs[{i}]: keys must be str")))?;
        if !COMMON_KEYS.contains(&key.as_str()) && !extra.contains(&key.as_str()) {
            let mut allowed: Vec<&str> = COMMON_KEYS.to_vec();
            allowed.extend_from_slice(extra);
            return Err(value(format!(
                "legs[{i}].{key}: not a key of an {kind_name} leg (it takes {})",
                allowed.join(", ")
            )));
        }
    }
    let get = |key: &str, shape: &[usize]| -> PyResult<Option<Vec<f64>>> {
        match d.get_item(key)? {
            None => Ok(None),
            Some(v) => numbers(&v, i, key, shape).map(Some),
        }
    };
    let require = |key: &str, shape: &[usize]| -> PyResult<Vec<f64>> {
        get(key, shape)?.ok_or_else(|| {
            value(format!(
                "legs[{i}].{key} is missing (an {kind_name} leg needs it)"
            ))
        })
    };
    let pair = |v: Vec<f64>| Vec2::new(v[0], v[1]);
    let base = pair(require("base", &[2])?);
    let platform = pair(require("platform", &[2])?);
    let kind = match kind_name.as_str() {
        "RRR" => LegKind::Rrr {
            proximal_length: require("proximal_length", &[])?[0],
            distal_length: require("distal_length", &[])?[0],
        },
        "PRR" => LegKind::Prr {
            rail_direction: pair(require("rail_direction", &[2])?),
            distal_length: require("distal_length", &[])?[0],
        },
        _ => LegKind::Rpr,
    };
    let working_mode = match get("working_mode", &[])? {
        None => 1,
        Some(v) if v[0] == 1.0 => 1,
        Some(v) if v[0] == -1.0 => -1,
        Some(v) => {
            return Err(value(format!(
                "legs[{i}].working_mode must be +1 or -1, got {}",
                v[0]
            )));
        }
    };
    let range = match get("range", &[2])? {
        None => Leg::unlimited(&kind),
        Some(v) => JointRange {
            min: v[0],
            max: v[1],
        },
    };
    Leg::new(kind, base, platform, working_mode, range, i).map_err(model_err)
}

/// A leg as the dict the constructor takes.
fn leg_dict<'py>(py: Python<'py>, l: &Leg) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("kind", l.kind.name())?;
    d.set_item("base", (l.base.x, l.base.y))?;
    d.set_item("platform", (l.platform.x, l.platform.y))?;
    match l.kind {
        LegKind::Rpr => {}
        LegKind::Rrr {
            proximal_length,
            distal_length,
        } => {
            d.set_item("proximal_length", proximal_length)?;
            d.set_item("distal_length", distal_length)?;
        }
        LegKind::Prr {
            rail_direction,
            distal_length,
        } => {
            d.set_item("rail_direction", (rail_direction.x, rail_direction.y))?;
            d.set_item("distal_length", distal_length)?;
        }
    }
    d.set_item("working_mode", i64::from(l.working_mode))?;
    d.set_item("range", (l.range.min, l.range.max))?;
    Ok(d)
}

/// An assembly mode as a dict: `pose` (3,), `residual`, `working_modes` (3,) int8, `branch`,
/// `type2_measure`, `type1_measures` (3,).
fn mode_dict<'py>(py: Python<'py>, m: &FamilyMode) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("pose", vec3_out(py, &m.pose))?;
    d.set_item("residual", m.residual)?;
    d.set_item(
        "working_modes",
        Array1::from_vec(m.working_modes.to_vec()).into_pyarray(py),
    )?;
    d.set_item("branch", i64::from(m.branch))?;
    d.set_item("type2_measure", m.type2_measure)?;
    d.set_item("type1_measures", vec3_out(py, &m.type1_measures))?;
    Ok(d)
}

/// Working modes `±1` per leg from the argument `modes` (3 numbers).
fn modes_arg(obj: &Bound<'_, PyAny>) -> PyResult<[i8; 3]> {
    let a: Arr<'_> = array_arg(obj, "modes")?;
    let a = a.as_array();
    if a.shape() != [3] {
        return Err(value(format!(
            "modes must have shape (3,), got {:?}",
            a.shape()
        )));
    }
    let mut out = [1i8; 3];
    for (i, &v) in a.iter().enumerate() {
        out[i] = if v == 1.0 {
            1
        } else if v == -1.0 {
            -1
        } else {
            return Err(value(format!("modes[{i}] must be +1 or -1, got {v}")));
        };
    }
    Ok(out)
}

/// A failure of the direct kinematics at actuated coordinates `q` (batch row `row`): as
/// [`kin_at`], but `NoSolution` names these `q` (the core's names the equivalent 3-RPR's leg
/// lengths, the distances `ℓ_i`, which are not the member's coordinates).
fn fk_err(e: KinematicsError, q: &Vec3, row: Option<usize>) -> PyErr {
    match e {
        KinematicsError::NoSolution { .. } => {
            let at = row.map(|r| format!("row {r}: ")).unwrap_or_default();
            crate::errors::NoSolutionError::new_err(format!(
                "{at}no pose realises the actuated coordinates q = ({}, {}, {}): the \
                 assembly-mode search found none",
                q[0], q[1], q[2]
            ))
        }
        e => kin_at(py_name(e), row),
    }
}

/// The grid size `n` of the maps: 2 to 10⁴ nodes per axis.
fn grid_nodes(n: usize) -> PyResult<usize> {
    if (2..=10_000).contains(&n) {
        Ok(n)
    } else {
        Err(value(format!(
            "n must be 2 to 10000 nodes per axis, got {n}"
        )))
    }
}

#[pymethods]
impl PyMechanism {
    /// Build and check a member from ``legs``, a list of 3 dicts (see the class). Keys:
    /// ``kind`` ("RPR", "RRR" or "PRR"), ``base`` (x, y) [length] the base joint B_i (an RRR
    /// leg's actuated revolute, a PRR leg's rail origin), ``platform`` (x, y) [length] the
    /// platform joint P_i in the platform frame, ``working_mode`` +1 or -1 (default +1; an
    /// RPR leg has only +1), ``range`` (min, max) of the actuated coordinate [length, or rad
    /// for an RRR leg; default unlimited: RPR (0, 1e6), RRR (-π, π), PRR (-1e6, 1e6)]; an RRR
    /// leg also ``proximal_length`` and ``distal_length`` [length], a PRR leg
    /// ``rail_direction`` (x, y) (normalised) and ``distal_length`` [length]. Raises
    /// ValueError naming the leg's key (``legs[1].distal_length``) for a missing, unknown or
    /// invalid value, or coincident joints; TypeError for a leg that is not a dict.
    #[new]
    fn new(legs: &Bound<'_, PyAny>) -> PyResult<Self> {
        let mut parsed = Vec::with_capacity(3);
        for (i, item) in legs.try_iter()?.enumerate() {
            if i >= 3 {
                return Err(value("legs must hold exactly 3 legs, got more"));
            }
            parsed.push(leg_from(i, &item?)?);
        }
        let legs: [Leg; 3] = parsed.try_into().map_err(|v: Vec<Leg>| {
            value(format!("legs must hold exactly 3 legs, got {}", v.len()))
        })?;
        core::Mechanism::new(legs)
            .map(|inner| Self { inner })
            .map_err(model_err)
    }

    /// The 3-RPR ``robot`` (an rpr3.Robot) as a member of the family: its anchors, its
    /// strokes as the legs' ranges. Raises TypeError when ``robot`` is not an rpr3.Robot.
    #[staticmethod]
    fn from_robot(robot: &PyRobot) -> Self {
        Self {
            inner: core::Mechanism::from_robot(&robot.inner),
        }
    }

    /// A 3-RRR on the reference design's footprint (docs/model.md §11): the reference base
    /// (side 100) and platform (side 10), proximal links 40, distal links 35, working modes
    /// +1, angles unlimited.
    #[staticmethod]
    fn reference_rrr() -> Self {
        Self {
            inner: core::Mechanism::reference_rrr(),
        }
    }

    /// A 3-PRR on the reference design's footprint (docs/model.md §11): rails through the
    /// reference base joints along the base triangle's sides, sliders in [0, 100], distal
    /// links 40, working modes +1.
    #[staticmethod]
    fn reference_prr() -> Self {
        Self {
            inner: core::Mechanism::reference_prr(),
        }
    }

    /// Read a robot file of any member (TOML: docs/files.md; a ``kind`` per ``[[leg]]``,
    /// "RPR" by default, so every 3-RPR robot file reads too). Raises ValueError naming the
    /// file, the key (``leg[2].distal_length``) and the line for a bad file, OSError
    /// (FileNotFoundError) when it cannot be read.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let inner = py
            .detach(|| core::Mechanism::from_file(&path))
            .map_err(|e| file(e, Some(&path)))?;
        Ok(Self { inner })
    }

    /// A member from the text of a robot file. Raises ValueError naming the key and the
    /// line.
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        let inner = core::Mechanism::from_toml(text).map_err(|e| file(e, None))?;
        Ok(Self { inner })
    }

    /// The robot file's text: every key of each leg's kind, every number in its shortest
    /// exact form (``from_toml`` gives this member back bit for bit).
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// Write the robot file (``to_toml``) to ``path``. Raises OSError when it cannot be
    /// written.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.inner.save(&path).map_err(|e| file(e, Some(&path)))
    }

    /// The legs, as the list of 3 dicts the constructor takes (``Mechanism(m.legs)`` is
    /// ``m``, bit for bit); pairs are tuples, the rail direction normalised.
    #[getter]
    fn legs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let items = self
            .inner
            .legs()
            .iter()
            .map(|l| leg_dict(py, l))
            .collect::<PyResult<Vec<_>>>()?;
        PyList::new(py, items)
    }

    /// The legs' kinds, e.g. ``["RRR", "RRR", "RRR"]``.
    #[getter]
    fn kinds(&self) -> Vec<&'static str> {
        self.inner.kinds().iter().map(|k| k.name()).collect()
    }

    /// The architecture's name: "3-RPR", "3-RRR", "3-PRR" when the legs agree, else the legs
    /// in order, e.g. "RPR-RRR-PRR".
    #[getter]
    fn architecture(&self) -> String {
        self.inner.architecture()
    }

    /// The largest anchor-to-anchor distance of the base or the platform joints [length].
    #[getter]
    fn length_scale(&self) -> f64 {
        self.inner.length_scale()
    }

    /// The RMS distance of the platform joints from their centroid [length] (the unit-free
    /// measures divide A's angular column by it).
    #[getter]
    fn platform_radius(&self) -> f64 {
        self.inner.platform_radius()
    }

    /// The home pose (3,) [length, length, rad]: φ = 0, the platform joints' centroid over
    /// the centroid of the legs' mid-range platform-joint positions.
    #[getter]
    fn home_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec3_out(py, &self.inner.home_pose())
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!("Mechanism({})", self.legs(py)?.repr()?))
    }

    /// The actuated coordinates q at pose ``x`` = (x, y, φ) [length, length, rad] in the
    /// legs' working modes: an RPR leg's length [length], an RRR leg's base angle in (−π, π]
    /// [rad], a PRR leg's slider position along its rail [length]. (3,) → (3,), (N, 3) → (N,
    /// 3). Ranges are not applied (``within_limits``). Raises ValueError for a wrong shape or
    /// a non-finite or out-of-domain (|v| > 1e15) entry, naming ``x`` (and the row in a
    /// batch); NoSolutionError where a leg cannot reach its platform joint;
    /// DegenerateLegError where a platform joint sits on its base joint (the row named in a
    /// batch).
    fn inverse_kinematics<'py>(
        &self,
        py: Python<'py>,
        x: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        Ok(per_x(&x, |x| self.inner.inverse_kinematics(x))?.into_py(py))
    }

    /// ``inverse_kinematics`` in the working modes ``modes`` (3 values, each +1 or -1; an RPR
    /// leg ignores its) instead of the legs' own: (3,) → (3,), (N, 3) → (N, 3). Raises
    /// ValueError for a bad ``x`` (naming it) or ``modes``; NoSolutionError,
    /// DegenerateLegError as ``inverse_kinematics``.
    fn inverse_kinematics_in<'py>(
        &self,
        py: Python<'py>,
        x: Bound<'py, PyAny>,
        modes: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = modes_arg(&modes)?;
        Ok(per_x(&x, |x| self.inner.inverse_kinematics_in(x, m))?.into_py(py))
    }

    /// J = ∂q/∂x = −B⁻¹A at pose ``x`` (the legs' working modes), so that q̇ = J ẋ: (3,) →
    /// (3, 3), (N, 3) → (N, 3, 3). Raises ValueError for a bad ``x``, naming it;
    /// NoSolutionError where a leg cannot reach its joint; SingularityError where a leg is at
    /// its type-1 singularity (B_ii = 0: an RRR leg stretched or folded, a PRR link square to
    /// its rail); DegenerateLegError (the row named in a batch).
    fn jacobian<'py>(&self, py: Python<'py>, x: Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        Ok(per_x(&x, |x| self.inner.jacobian(x))?.into_py(py))
    }

    /// The Gosselin–Angeles Jacobians at pose ``x`` (3,), so that A ẋ + B q̇ = 0: (A (3, 3),
    /// the diagonal of B (3,)); A's rows (e_i, e_i·perp(r_i)) with the link e_i = C_i − D_i.
    /// Defined at type-1 singularities too (B_ii = 0 there). Raises ValueError for a bad
    /// ``x``, naming it; NoSolutionError, DegenerateLegError as ``inverse_kinematics``.
    fn jacobians<'py>(
        &self,
        py: Python<'py>,
        x: Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>)> {
        let x = vec3_arg(&x, "x")?;
        let (a, b) = self.inner.jacobians(&x).map_err(kin_x)?;
        Ok((mat_out(py, &a), vec3_out(py, &b)))
    }

    /// The actuated rates q̇ = J ẋ [length/s or rad/s per leg] at pose ``x`` for the platform
    /// velocity ``xd`` (ẋ, ẏ, φ̇): (3,) → (3,), (N, 3) → (N, 3) (shapes agreeing). Raises
    /// ValueError for a bad argument, naming it; NoSolutionError, SingularityError (a leg at
    /// its type-1 singularity), DegenerateLegError (the row named in a batch).
    fn actuated_rates<'py>(
        &self,
        py: Python<'py>,
        x: Bound<'py, PyAny>,
        xd: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = per_state([(&x, "x"), (&xd, "xd")], |[x, v]| {
            self.inner.actuated_rates(x, v).map_err(py_name)
        })?;
        Ok(q.into_py(py))
    }

    /// The actuated accelerations q̈ = J ẍ − B⁻¹c at pose ``x``, velocity ``xd`` and platform
    /// acceleration ``xdd`` (c the legs' velocity products): (3,) → (3,), (N, 3) → (N, 3).
    /// Raises ValueError for a bad argument, naming it; NoSolutionError, SingularityError,
    /// DegenerateLegError as ``actuated_rates``.
    fn actuated_accelerations<'py>(
        &self,
        py: Python<'py>,
        x: Bound<'py, PyAny>,
        xd: Bound<'py, PyAny>,
        xdd: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = per_state([(&x, "x"), (&xd, "xd"), (&xdd, "xdd")], |[x, v, a]| {
            self.inner.actuated_accelerations(x, v, a).map_err(py_name)
        })?;
        Ok(q.into_py(py))
    }

    /// The legs' type-1 measures at pose ``x``, each in [−1, 1] (no unit), 0 at the leg's
    /// type-1 singularity, its sign the working mode (an RRR leg's elbow sine, a PRR link's
    /// cosine to its rail, 1 for an RPR leg): (3,) → (3,), (N, 3) → (N, 3). Raises ValueError
    /// for a bad ``x``, naming it; NoSolutionError, DegenerateLegError as
    /// ``inverse_kinematics``.
    fn type1_measures<'py>(
        &self,
        py: Python<'py>,
        x: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        Ok(per_x(&x, |x| self.inner.type1_measures(x))?.into_py(py))
    }

    /// The type-2 (parallel) singularity measure at pose ``x``: Hadamard's ratio of the
    /// unit-free A, in [0, 1] (no unit), 0 where det A = 0 (on an all-RPR member, that of the
    /// unit-free J_A). (3,) → float, (N, 3) → (N,). Raises ValueError for a
    /// bad ``x``, naming it; NoSolutionError, DegenerateLegError as ``inverse_kinematics``.
    fn type2_measure<'py>(
        &self,
        py: Python<'py>,
        x: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        per_x(&x, |x| self.inner.type2_measure(x))?.into_py(py)
    }

    /// σ_min/σ_max of the unit-free A at pose ``x`` (0 at a type-2 singularity, 1
    /// isotropic; a 3-RPR's ``Robot.conditioning``): (3,) → float, (N, 3) → (N,). Raises
    /// ValueError for a bad ``x``, naming it; NoSolutionError, DegenerateLegError as
    /// ``inverse_kinematics``.
    fn conditioning<'py>(
        &self,
        py: Python<'py>,
        x: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        per_x(&x, |x| self.inner.conditioning(x))?.into_py(py)
    }

    /// The working mode of each leg at pose ``x`` (3,) with actuated coordinates ``q`` (3,):
    /// (3,) int8, the sign of −B_ii, 0 where a leg is type-1 singular (measure below 1e-10).
    /// The loops need not close. Raises ValueError for a bad argument, naming it.
    fn working_modes<'py>(
        &self,
        py: Python<'py>,
        x: Bound<'py, PyAny>,
        q: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<i8>>> {
        let x = vec3_arg(&x, "x")?;
        let q = vec3_arg(&q, "q")?;
        let m = self.inner.working_modes(&x, &q).map_err(kin_x)?;
        Ok(Array1::from_vec(m.to_vec()).into_pyarray(py))
    }

    /// Whether every actuated coordinate ``q`` is within its leg's range (an RRR angle read
    /// on the circle): (3,) → bool, (N, 3) → (N,) bool. Raises ValueError for a wrong shape
    /// or a non-finite or out-of-domain entry, naming ``q``.
    fn within_limits<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let inside = per_state([(&q, "q")], |[q]| Ok(self.inner.within_limits(q)))?;
        Ok(inside.into_py(py))
    }

    /// Check the actuated coordinates ``q`` (3,) against the legs' ranges: None when every
    /// one is inside. Raises ValueError naming the first leg outside its range (``q[1]: leg 2
    /// (RRR) angle 3.5 is outside its range [-1, 1]``) or a bad ``q``.
    fn check_limits(&self, q: Bound<'_, PyAny>) -> PyResult<()> {
        let q = vec3_arg(&q, "q")?;
        self.inner
            .check_limits(&q)
            .map_err(|v| value(format!("q[{}]: {v}", v.leg)))
    }

    /// Every assembly mode for actuated coordinates ``q`` (3,): a list of dicts, sorted by
    /// φ, each ``{"pose": (3,), "residual": float [length], "working_modes": (3,) int8,
    /// "branch": int (the sign of det A, 0 when singular), "type2_measure": float,
    /// "type1_measures": (3,)}``; empty when no pose realises q. Ranges are not checked. The
    /// GIL is released. Raises ValueError for a bad ``q``, naming it (an RPR leg's length
    /// must be >= 0); NoSolutionError where two distal points (base joints, elbows, sliders)
    /// coincide (the elimination does not apply).
    fn assembly_modes<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyList>> {
        let q = vec3_arg(&q, "q")?;
        let m = &self.inner;
        let modes = py.detach(|| m.assembly_modes(&q)).map_err(kin_x)?;
        let items = modes
            .iter()
            .map(|m| mode_dict(py, m))
            .collect::<PyResult<Vec<_>>>()?;
        PyList::new(py, items)
    }

    /// Direct kinematics by Newton from ``guess`` (None: the home pose): the assembly mode
    /// nearest it for actuated coordinates ``q``. Single (3,) → pose (3,) [length, length,
    /// rad]; batch (N, 3) → (N, 3), ``guess`` None, (3,) or (N, 3). ``tol`` is relative to
    /// ``length_scale``; ``max_iter`` caps the iterations (at most 10⁴). With
    /// ``return_info=True`` returns the mode's description instead (the dict of
    /// ``assembly_modes``; a list of them for a batch). Raises ValueError for a bad argument,
    /// naming it (a negative ``max_iter``, a ``tol`` <= 0); NoSolutionError when no pose
    /// realises q (or two distal points coincide), ConvergenceError, SingularityError (a
    /// batch names its first failing row).
    #[pyo3(signature = (q, guess=None, tol=NewtonSettings::default().tolerance, max_iter=NewtonSettings::default().max_iterations as i64, *, return_info=false), text_signature = "($self, q, guess=None, tol=1e-12, max_iter=50, *, return_info=False)")]
    fn forward_kinematics<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'py, PyAny>,
        guess: Option<Bound<'py, PyAny>>,
        tol: f64,
        max_iter: i64,
        return_info: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = rows3(&array_arg(&q, "q")?, "q")?;
        if max_iter < 0 {
            return Err(value(format!("max_iter must be >= 0, got {max_iter}")));
        }
        let settings = NewtonSettings {
            tolerance: tol,
            max_iterations: max_iter as usize,
            ..Default::default()
        };
        settings.validate().map_err(kin)?;
        let g = match &guess {
            None => None,
            Some(g) => Some(rows3(&array_arg(g, "guess")?, "guess")?),
        };
        let n = q.rows.len();
        // One guess for every row, or one per row (a batch of q and of guesses).
        let home = [self.inner.home_pose()];
        let (guesses, each): (&[Pose], bool) = match &g {
            None => (&home, false),
            Some(g) if !g.batch => (&g.rows[..1], false),
            Some(g) if q.batch && g.rows.len() == n => (&g.rows, true),
            Some(_) => {
                return Err(value(
                    "guess must have shape (3,), or (N, 3) with the N rows of q",
                ));
            }
        };
        let m = &self.inner;
        let rows = &q.rows;
        // Row after row, up to the first that fails.
        let out: Result<Vec<FamilyMode>, (usize, KinematicsError)> = py.detach(|| {
            rows.iter()
                .enumerate()
                .map(|(r, q)| {
                    let g = &guesses[if each { r } else { 0 }];
                    m.forward_kinematics(q, g, &settings).map_err(|e| (r, e))
                })
                .collect()
        });
        let modes = out.map_err(|(r, e)| fk_err(e, &rows[r], q.batch.then_some(r)))?;
        if return_info {
            let items = modes
                .iter()
                .map(|m| mode_dict(py, m))
                .collect::<PyResult<Vec<_>>>()?;
            if q.batch {
                return Ok(PyList::new(py, items)?.into_any());
            }
            return Ok(items.into_iter().next().expect("one row").into_any());
        }
        let poses: Vec<Pose> = modes.iter().map(|m| m.pose).collect();
        Ok(rows_out(py, &poses, q.batch))
    }

    /// The distal points D_i at the inverse kinematics of pose ``x`` (the legs' working
    /// modes) [length]: an RPR leg's base joint, an RRR leg's elbow, a PRR leg's slider; (3,)
    /// → (3, 2), (N, 3) → (N, 3, 2). Raises ValueError for a bad ``x``, naming it;
    /// NoSolutionError, DegenerateLegError as ``inverse_kinematics``.
    fn distal_points<'py>(
        &self,
        py: Python<'py>,
        x: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let p = per_x(&x, |x| Ok(self.inner.points(x)?.map(|l| l.distal)))?;
        Ok(p.into_py(py))
    }

    /// The distal points D_i(q_i) [length] for actuated coordinates ``q`` (any values: no
    /// loop is closed): an RPR leg's base joint, an RRR leg's elbow at angle q_i, a PRR leg's
    /// slider at position q_i on its rail (so a rail's ends are the points at its range's
    /// bounds); (3,) → (3, 2), (N, 3) → (N, 3, 2). Raises ValueError for a wrong shape or a
    /// non-finite or out-of-domain entry, naming ``q``.
    fn distal_points_at<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let legs = self.inner.legs();
        let p = per_state([(&q, "q")], |[q]| {
            for i in 0..3 {
                core::domain::check_value("q", i, q[i])?;
            }
            Ok(std::array::from_fn::<Vec2, 3, _>(|i| {
                legs[i].distal(q[i]).0
            }))
        })?;
        Ok(p.into_py(py))
    }

    /// The platform joints C_i = p + R(φ)·P_i at pose ``x``, base frame [length]: (3,) → (3,
    /// 2), (N, 3) → (N, 3, 2) (no inverse kinematics: any pose). Raises ValueError for a bad
    /// ``x``, naming it.
    fn platform_joints<'py>(
        &self,
        py: Python<'py>,
        x: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let p = per_x(&x, |x| {
            Ok(self
                .inner
                .points_at(x, &Vec3::zeros())?
                .map(|l| l.platform_joint))
        })?;
        Ok(p.into_py(py))
    }

    /// Maps at orientation ``phi`` [rad] on an ``n`` × ``n`` grid covering every leg's reach
    /// (the bounding box enlarged by 5 %), computed without the GIL on all cores: a dict of
    /// ``x`` (n,), ``y`` (n,) [length], ``phi``, and (n, n) arrays indexed [j, i] (row y_j,
    /// column x_i): ``reachable`` (bool: every leg reaches its joint in its working mode),
    /// ``inside`` (bool: reachable and within every range), ``type2`` (the type-2 measure),
    /// ``type1`` (the smallest |type-1 measure|), ``conditioning`` (0 where not reachable).
    /// Raises ValueError for a non-finite ``phi`` or ``n`` outside 2..10000.
    #[pyo3(signature = (phi, n=201))]
    fn workspace_map<'py>(
        &self,
        py: Python<'py>,
        phi: f64,
        n: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = grid_nodes(n)?;
        let m = &self.inner;
        let map = py
            .detach(|| {
                let grid = m.workspace_grid(phi, n)?;
                m.workspace_map(phi, &grid, None)
            })
            .map_err(kin)?;
        let g = &map.grid;
        let d = PyDict::new(py);
        d.set_item(
            "x",
            Array1::from_shape_fn(g.nx, |i| map.x(i)).into_pyarray(py),
        )?;
        d.set_item(
            "y",
            Array1::from_shape_fn(g.ny, |j| map.y(j)).into_pyarray(py),
        )?;
        d.set_item("phi", phi)?;
        let grid2 = |v: &[f64]| {
            Array2::from_shape_vec((g.ny, g.nx), v.to_vec())
                .expect("nx·ny values")
                .into_pyarray(py)
        };
        let grid2b = |v: &[bool]| {
            Array2::from_shape_vec((g.ny, g.nx), v.to_vec())
                .expect("nx·ny values")
                .into_pyarray(py)
        };
        d.set_item("reachable", grid2b(&map.reachable))?;
        d.set_item("inside", grid2b(&map.inside))?;
        d.set_item("type2", grid2(&map.type2))?;
        d.set_item("type1", grid2(&map.type1))?;
        d.set_item("conditioning", grid2(&map.conditioning))?;
        Ok(d)
    }

    /// The area [length²] of the constant-orientation workspace at ``phi`` [rad] (the nodes
    /// ``inside`` of ``workspace_map(phi, n)``, each its grid cell): any member, an
    /// approximation that converges with ``n``. Raises ValueError for a non-finite ``phi``
    /// or ``n`` outside 2..10000.
    #[pyo3(signature = (phi, n=201))]
    fn workspace_area(&self, py: Python<'_>, phi: f64, n: usize) -> PyResult<f64> {
        let n = grid_nodes(n)?;
        let m = &self.inner;
        let map = py
            .detach(|| {
                let grid = m.workspace_grid(phi, n)?;
                m.workspace_map(phi, &grid, None)
            })
            .map_err(kin)?;
        Ok(map.inside_area())
    }

    /// The exact area [length²] of the constant-orientation workspace at ``phi`` [rad] where
    /// every leg's reach is an annulus (RPR legs, RRR legs with unlimited angles; the working
    /// modes do not restrict it), from the workspace's boundary arcs; None for a member with
    /// a PRR leg or an RRR leg of limited angles (use ``workspace_area``). Raises ValueError
    /// for a non-finite ``phi``.
    fn constant_orientation_workspace_area(&self, phi: f64) -> PyResult<Option<f64>> {
        let ws = self
            .inner
            .constant_orientation_workspace(phi)
            .map_err(kin)?;
        Ok(ws.map(|w| w.area()))
    }
    /// This member as a MuJoCo model (an MJCF string for ``mujoco.MjModel.from_xml_string``):
    /// the 3-RPR's open tree closed by three ``connect`` equalities ``loop_i``, per leg kind its
    /// bodies and joints (RPR: hinge ``base_i`` and slide ``slide_i``; RRR: hinges ``base_i``
    /// (actuated, θ_i) and ``elbow_i``; PRR: slide ``rail_i`` (actuated, s_i) and hinge
    /// ``slider_joint_i``), the platform on slides and a hinge, motors ``act_i`` on the
    /// actuated joints. The links carry placeholder inertia (mass 1, slender bars) until the
    /// family's dynamics: the model is for kinematics (loop residuals, Jacobians). ``qpos`` and
    /// ``qvel`` per leg, then (x, y, φ): see ``mujoco_state``.
    ///
    /// ``timestep`` [s]; ``impedance`` d of the loops' ``solimp`` in (0, 1); ``time_constant``
    /// [s] of their ``solref``; ``iterations``, ``tolerance`` of the constraint solver. Raises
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
        crate::files::to_mjcf_with(
            |s| self.inner.to_mjcf(s),
            timestep,
            impedance,
            time_constant,
            iterations,
            tolerance,
        )
    }

    /// MuJoCo's ``(qpos, qvel)``, each (9,), of the model of ``to_mjcf`` for the platform
    /// state ``x`` (3,), ``xd`` (3,) (base frame), through the inverse kinematics in the legs'
    /// working modes: per leg ``(α_i, q_i)`` (RPR), ``(θ_i, ψ_i)`` (RRR: ψ the elbow's angle,
    /// the distal link's relative to the proximal), ``(s_i, γ_i)`` (PRR: γ the distal link's
    /// absolute angle), then ``(x, y, φ)``, and their rates. Raises ValueError for a bad
    /// argument, naming it; NoSolutionError where a leg cannot reach its joint;
    /// SingularityError where a leg is type-1 singular; DegenerateLegError for a zero-length
    /// leg.
    fn mujoco_state<'py>(
        &self,
        py: Python<'py>,
        x: Bound<'py, PyAny>,
        xd: Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
        let x = vec3_arg(&x, "x")?;
        let v = vec3_arg(&xd, "xd")?;
        let (qpos, qvel) = self.inner.mujoco_state(&x, &v).map_err(kin_x)?;
        Ok((
            Array1::from_vec(qpos).into_pyarray(py),
            Array1::from_vec(qvel).into_pyarray(py),
        ))
    }

    /// The orientations at which the platform origin can be at ``point`` (2,) with every leg
    /// reaching its joint in its working mode within its range: (K, 2) intervals [lo, hi]
    /// (radians) sorted, lo in [−π, π), an interval across ±π given once with hi > π; [[−π, π]]
    /// for every orientation; (0, 2) for none. Exact where every leg's reach is an annulus
    /// (RPR legs, RRR legs with unlimited angles), else ``reachable_orientations_sampled``
    /// with 3600 samples. Raises ValueError for a bad ``point``, naming it.
    fn reachable_orientations<'py>(
        &self,
        py: Python<'py>,
        point: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let p = point2(&point)?;
        let iv = self.inner.reachable_orientations(&p).map_err(kin_x)?;
        Ok(intervals(py, &iv))
    }

    /// Which assembly modes of ``q`` (3,) can be joined without a singularity — neither
    /// det A = 0 (type 2) nor a leg's type-1 singularity, so every leg keeps its working mode
    /// (an RRR elbow never flips) — by a search of the joint space: a lattice of ``nodes`` per
    /// axis (3 to 201) through q over ``joint_ranges`` ((3, 2) rows (min, max) [length, or rad
    /// for an RRR leg]; default each leg's range, an RRR leg's whole circle searched as
    /// [q_i − π, q_i + π]; min == max holds that leg fixed; an RPR row needs min >= 0), every
    /// mode of every node, linked by Newton continuation that keeps the sign of det J and the
    /// working modes. A dict: ``modes`` (k, 3) poses, ``branch`` (k,) int8 (sign of det A),
    /// ``working_modes`` (k, 3) int8, ``component`` (k,) (equal labels: joined), ``paths`` a
    /// list of dicts ``{"from", "to", "q" (N, 3), "poses" (N, 3), "det" (N,),
    /// "min_measure"}`` (closed joint-space paths from q back to q carrying mode ``from`` into
    /// mode ``to``), ``lattice`` (3,), ``vertices``, ``edges``. ``progress``: True for a
    /// bar, or a callable (done, total). The GIL is released. Raises ValueError for a bad
    /// argument, naming it (also a q outside ``joint_ranges``); NoSolutionError where two
    /// distal points coincide.
    #[pyo3(signature = (q, *, joint_ranges=None, nodes=core::ModeChangeSettings::default().nodes, progress=None), text_signature = "($self, q, *, joint_ranges=None, nodes=17, progress=None)")]
    fn mode_changes<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'py, PyAny>,
        joint_ranges: Option<Bound<'py, PyAny>>,
        nodes: usize,
        progress: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        use crate::workspace::{
            joint_ranges_arg, mode_changes_dict, progress_callable, with_progress,
        };
        let q = vec3_arg(&q, "q")?;
        let joint_ranges = match joint_ranges {
            None => None,
            Some(r) => Some(joint_ranges_arg(&array_arg(&r, "joint_ranges")?)?),
        };
        let settings = core::ModeChangeSettings {
            joint_ranges,
            nodes,
        };
        let cb = progress_callable(py, progress, "mode changes")?;
        let m = &self.inner;
        let mc = with_progress(py, cb, |p| m.mode_changes(&q, &settings, p))?;
        let poses: Vec<Pose> = mc.modes.iter().map(|m| m.pose).collect();
        let branch: Vec<i8> = mc.modes.iter().map(|m| m.branch).collect();
        let d = mode_changes_dict(py, &mc, &poses, &branch)?;
        let wm = Array2::from_shape_fn((mc.modes.len(), 3), |(i, k)| mc.modes[i].working_modes[k]);
        d.set_item("working_modes", wm.into_pyarray(py))?;
        Ok(d)
    }

    /// ``reachable_orientations`` by sampling ``samples`` orientations evenly over the circle
    /// (8 ≤ samples ≤ 10⁶), each change refined by bisection to 1e-12 rad: an interval
    /// narrower than 2π/samples may be missed. Raises ValueError for a bad argument, naming
    /// it.
    #[pyo3(signature = (point, samples=3600))]
    fn reachable_orientations_sampled<'py>(
        &self,
        py: Python<'py>,
        point: Bound<'py, PyAny>,
        samples: usize,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let p = point2(&point)?;
        let iv = self
            .inner
            .reachable_orientations_sampled(&p, samples)
            .map_err(kin_x)?;
        Ok(intervals(py, &iv))
    }
}

/// A point argument `point` of shape (2,), finite and within the domain.
fn point2(point: &Bound<'_, PyAny>) -> PyResult<Vec2> {
    let a = array_arg(point, "point")?;
    let a = a.as_array();
    if a.shape() != [2] {
        return Err(value(format!(
            "point must have shape (2,), got {:?}",
            a.shape()
        )));
    }
    let p = Vec3::new(a[[0]], a[[1]], 0.0);
    rpr3_core::domain::check_vec3("point", &p).map_err(kin)?;
    Ok(Vec2::new(p.x, p.y))
}

/// Orientation intervals as a (K, 2) array.
fn intervals<'py>(py: Python<'py>, iv: &[(f64, f64)]) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn(
        (iv.len(), 2),
        |(i, k)| if k == 0 { iv[i].0 } else { iv[i].1 },
    )
    .into_pyarray(py)
}

/// Add the class to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyMechanism>()
}
