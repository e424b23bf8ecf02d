//! `rpr3.Robot`: a thin wrapper of `rpr3_core::Robot`.

use crate::convert::{
    Arr, RowsView, States, anchors, exact3, mat_out, per_motion, per_pose, per_state, rows_into,
    rows_out, rows3, state_args, vec3, vec3_arg, vec3_out,
};
use crate::errors::{kin, kin_at, value};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rpr3_core as core;
use rpr3_core::{DirectSolution, Guesses, KinematicsError, NewtonSettings, Pose, Vec3};

/// A scalar (same for every leg) or a length-3 sequence.
fn per_leg(arr: Option<Arr<'_>>, name: &str, default: [f64; 3]) -> PyResult<[f64; 3]> {
    let Some(arr) = arr else { return Ok(default) };
    let a = arr.as_array();
    let vals: Vec<f64> = match a.ndim() {
        0 => vec![a.iter().copied().next().unwrap_or(f64::NAN); 3],
        1 if a.len() == 3 => a.iter().copied().collect(),
        _ => {
            return Err(value(format!(
                "{name} must be a number or have shape (3,), got {:?}",
                a.shape()
            )));
        }
    };
    Ok([vals[0], vals[1], vals[2]])
}

fn scalar(arr: Option<Arr<'_>>, name: &str, default: f64) -> PyResult<f64> {
    let Some(arr) = arr else { return Ok(default) };
    let a = arr.as_array();
    if a.ndim() != 0 {
        return Err(value(format!(
            "{name} must be a number, got shape {:?}",
            a.shape()
        )));
    }
    Ok(a.iter().copied().next().unwrap_or(f64::NAN))
}

/// A planar 3-RPR parallel manipulator: three base anchors, three platform anchors, the
/// legs' and platform's dynamic parameters and the legs' strokes. Immutable.
///
/// Every keyword is optional; the defaults are the report's design (docs/model.md §1) with the
/// library's parameters (docs/model.md §7). Leg parameters are a number (all legs) or three numbers;
/// ``stroke`` is ``(min, max)`` or a (3, 2) array.
#[pyclass(name = "Robot", module = "rpr3", frozen)]
pub struct PyRobot {
    pub inner: core::Robot,
}

#[pymethods]
impl PyRobot {
    #[new]
    #[pyo3(signature = (base=None, platform=None, *, cylinder_length=None, cylinder_mass=None, piston_length=None, piston_mass=None, platform_mass=None, platform_inertia=None, stroke=None, gravity=None, actuator_damping=None, base_damping=None, platform_damping=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        base: Option<Arr<'_>>,
        platform: Option<Arr<'_>>,
        cylinder_length: Option<Arr<'_>>,
        cylinder_mass: Option<Arr<'_>>,
        piston_length: Option<Arr<'_>>,
        piston_mass: Option<Arr<'_>>,
        platform_mass: Option<Arr<'_>>,
        platform_inertia: Option<Arr<'_>>,
        stroke: Option<Arr<'_>>,
        gravity: Option<Arr<'_>>,
        actuator_damping: Option<Arr<'_>>,
        base_damping: Option<Arr<'_>>,
        platform_damping: Option<Arr<'_>>,
    ) -> PyResult<Self> {
        let mut d = core::RobotDescription::reference();
        if let Some(b) = base {
            d.base = anchors(&b, "base")?;
        }
        if let Some(p) = platform {
            d.platform = anchors(&p, "platform")?;
        }
        let leg = core::LegParameters::default();
        let cl = per_leg(cylinder_length, "cylinder_length", [leg.cylinder_length; 3])?;
        let cm = per_leg(cylinder_mass, "cylinder_mass", [leg.cylinder_mass; 3])?;
        let pl = per_leg(piston_length, "piston_length", [leg.piston_length; 3])?;
        let pm = per_leg(piston_mass, "piston_mass", [leg.piston_mass; 3])?;
        for i in 0..3 {
            d.legs[i] = core::LegParameters {
                cylinder_length: cl[i],
                cylinder_mass: cm[i],
                piston_length: pl[i],
                piston_mass: pm[i],
            };
        }
        let pdef = core::PlatformParameters::default();
        d.platform_inertia = core::PlatformParameters {
            mass: scalar(platform_mass, "platform_mass", pdef.mass)?,
            inertia: scalar(platform_inertia, "platform_inertia", pdef.inertia)?,
        };
        if let Some(s) = stroke {
            let a = s.as_array();
            d.strokes = match a.shape() {
                [2] => {
                    [core::Stroke {
                        min: a[[0]],
                        max: a[[1]],
                    }; 3]
                }
                [3, 2] => std::array::from_fn(|i| core::Stroke {
                    min: a[[i, 0]],
                    max: a[[i, 1]],
                }),
                sh => {
                    return Err(value(format!(
                        "stroke must have shape (2,) or (3, 2), got {sh:?}"
                    )));
                }
            };
        }
        if let Some(g) = gravity {
            let a = g.as_array();
            if a.shape() != [2] {
                return Err(value(format!(
                    "gravity must have shape (2,), got {:?}",
                    a.shape()
                )));
            }
            d.gravity = core::Vec2::new(a[[0]], a[[1]]);
        }
        d.damping = core::Damping {
            actuated: per_leg(actuator_damping, "actuator_damping", [0.0; 3])?,
            base_joint: per_leg(base_damping, "base_damping", [0.0; 3])?,
            platform_joint: per_leg(platform_damping, "platform_damping", [0.0; 3])?,
        };
        core::Robot::new(d)
            .map(|inner| Self { inner })
            .map_err(|e| crate::errors::model(&e))
    }

    /// The report's reference design (docs/model.md §1) with the default parameters.
    #[staticmethod]
    fn reference() -> Self {
        Self {
            inner: core::Robot::reference(),
        }
    }

    /// Base anchors B_i, (3, 2), base frame.
    #[getter]
    fn base<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let b = self.inner.base();
        Array2::from_shape_fn((3, 2), |(i, k)| b[i][k]).into_pyarray(py)
    }
    /// Platform anchors P_i, (3, 2), platform frame.
    #[getter]
    fn platform<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let p = self.inner.platform();
        Array2::from_shape_fn((3, 2), |(i, k)| p[i][k]).into_pyarray(py)
    }
    /// Stroke limits, (3, 2): row i is (min, max) of leg i.
    #[getter]
    fn stroke<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let s = self.inner.strokes();
        Array2::from_shape_fn((3, 2), |(i, k)| if k == 0 { s[i].min } else { s[i].max })
            .into_pyarray(py)
    }
    /// The dynamic parameters as a dict: per-leg (3,) arrays cylinder_length, cylinder_mass,
    /// piston_length, piston_mass, actuator_damping, base_damping, platform_damping; floats
    /// platform_mass and platform_inertia; gravity (2,).
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let l = self.inner.legs();
        let col = |f: fn(&core::LegParameters) -> f64| {
            Array1::from_iter(l.iter().map(f)).into_pyarray(py)
        };
        d.set_item("cylinder_length", col(|p| p.cylinder_length))?;
        d.set_item("cylinder_mass", col(|p| p.cylinder_mass))?;
        d.set_item("piston_length", col(|p| p.piston_length))?;
        d.set_item("piston_mass", col(|p| p.piston_mass))?;
        d.set_item("platform_mass", self.inner.platform_inertia().mass)?;
        d.set_item("platform_inertia", self.inner.platform_inertia().inertia)?;
        let g = self.inner.gravity();
        d.set_item("gravity", Array1::from_vec(vec![g.x, g.y]).into_pyarray(py))?;
        let dm = self.inner.damping();
        d.set_item(
            "actuator_damping",
            Array1::from_vec(dm.actuated.to_vec()).into_pyarray(py),
        )?;
        d.set_item(
            "base_damping",
            Array1::from_vec(dm.base_joint.to_vec()).into_pyarray(py),
        )?;
        d.set_item(
            "platform_damping",
            Array1::from_vec(dm.platform_joint.to_vec()).into_pyarray(py),
        )?;
        Ok(d)
    }
    /// The home pose (3,): φ = 0, platform anchors' centroid over the base anchors' centroid.
    #[getter]
    fn home_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec3_out(py, &self.inner.home_pose())
    }
    /// Largest anchor-to-anchor distance (L = 100 for the reference design); Newton's
    /// tolerance is relative to it.
    #[getter]
    fn length_scale(&self) -> f64 {
        self.inner.length_scale()
    }
    /// RMS distance of the platform anchors from their centroid (used to make J_A unit-free).
    #[getter]
    fn platform_radius(&self) -> f64 {
        self.inner.platform_radius()
    }
    /// Degrees of freedom by Grübler's planar count: 3·7 − 2·9 = 3.
    #[getter]
    fn mobility(&self) -> i32 {
        self.inner.mobility()
    }

    fn __repr__(&self) -> String {
        let b = self.inner.base();
        let p = self.inner.platform();
        format!(
            "Robot(base=[[{}, {}], [{}, {}], [{}, {}]], platform=[[{}, {}], [{}, {}], [{}, {}]])",
            b[0].x,
            b[0].y,
            b[1].x,
            b[1].y,
            b[2].x,
            b[2].y,
            p[0].x,
            p[0].y,
            p[1].x,
            p[1].y,
            p[2].x,
            p[2].y
        )
    }

    /// Leg lengths q = f(x) (length units): (3,) → (3,), (N, 3) → (N, 3); ``pose`` is (x, y, φ)
    /// in length units and rad. Strokes are not applied (see ``within_strokes``). Raises
    /// ValueError for a wrong shape or a non-finite or out-of-domain (|v| > 1e15) entry, naming
    /// the argument (and the row in a batch).
    fn inverse_kinematics<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = per_pose(&pose, |x| {
            let mut q = [Vec3::zeros()];
            self.inner
                .leg_lengths_batch(std::slice::from_ref(x), &mut q)
                .map_err(|e| e.error)?;
            Ok(q[0])
        })?;
        Ok(q.into_py(py))
    }

    /// Joint angles at a pose (3,) (rad): a dict of ``alpha`` (absolute leg angles, base joints),
    /// ``gamma`` (platform joints, α − φ wrapped to (−π, π]), ``theta_dh`` (the report's DH
    /// base angles) and ``directions`` (unit leg vectors, (3, 2)); batch inputs give (N, 3) /
    /// (N, 3, 2). ``pose`` is (x, y, φ) in length units and rad. Raises ValueError for a wrong
    /// shape or a non-finite or out-of-domain (|v| > 1e15) entry, naming the argument;
    /// DegenerateLegError where a leg has zero length (its direction is undefined; the row
    /// named in a batch).
    fn joint_angles<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (iks, batch) = per_pose(&pose, |x| self.inner.inverse_kinematics(x))?.into_vec();
        let column = |f: fn(&core::InverseKinematics) -> Vec3| {
            rows_out(py, &iks.iter().map(f).collect::<Vec<_>>(), batch)
        };
        let d = PyDict::new(py);
        d.set_item("alpha", column(|ik| ik.alpha))?;
        d.set_item("gamma", column(|ik| ik.gamma))?;
        d.set_item("theta_dh", column(|ik| core::dh_base_angles(&ik.alpha)))?;
        let directions = if batch {
            States::Batch(iks.iter().map(|ik| ik.directions).collect())
        } else {
            States::One(iks[0].directions)
        };
        d.set_item("directions", directions.into_py(py))?;
        Ok(d)
    }

    /// The analytic Jacobian J_A = ∂q/∂x (rows (u_x, u_y, length units per rad)): (3,) → (3,
    /// 3), (N, 3) → (N, 3, 3); ``pose`` is (x, y, φ) in length units and rad. Raises ValueError
    /// for a wrong shape or a non-finite or out-of-domain (|v| > 1e15) entry, naming the
    /// argument; DegenerateLegError where a leg has zero length (the row named in a batch).
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        per_pose(&pose, |x| self.inner.jacobian(x)).map(|s| s.into_py(py))
    }

    /// The time derivative of J_A along ``velocity`` ẋ (ẋ, ẏ per s, φ̇ rad/s): (3, 3), so that
    /// q̈ = J_A ẍ + J̇_A ẋ; single state only, ``pose`` is (x, y, φ) in length units and rad.
    /// Raises ValueError for a wrong shape or a non-finite or out-of-domain (|v| > 1e15) entry,
    /// naming the argument; DegenerateLegError where a leg has zero length.
    fn jacobian_derivative<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
        velocity: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (x, v) = state_args(&pose, &velocity)?;
        Ok(mat_out(
            py,
            &self.inner.jacobian_derivative(&x, &v).map_err(kin)?,
        ))
    }

    /// Leg rates q̇ = J_A(x) ẋ (length units/s), (3,); single state only, ``pose`` is (x, y, φ)
    /// in length units and rad, ``velocity`` (ẋ, ẏ, φ̇) per second. Raises ValueError for a
    /// wrong shape or a non-finite or out-of-domain (|v| > 1e15) entry, naming the argument;
    /// DegenerateLegError where a leg has zero length.
    fn leg_rates<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
        velocity: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (x, v) = state_args(&pose, &velocity)?;
        Ok(vec3_out(py, &self.inner.leg_rates(&x, &v).map_err(kin)?))
    }

    /// Whether leg lengths ``q`` (length units) are inside the strokes: (3,) → bool, (N, 3) →
    /// (N,) bool. Raises ValueError for a wrong shape or a non-finite or out-of-domain (|v| >
    /// 1e15) entry, naming the argument.
    fn within_strokes<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let inside = per_state([(&q, "q")], |[q]| Ok(self.inner.within_strokes(q)))?;
        Ok(inside.into_py(py))
    }

    /// Direct kinematics by Newton from ``guess`` (None: the home pose): the pose (x, y, φ)
    /// (length units, rad) with leg lengths ``q``. Single (3,) → pose (3,); batch (N, 3) → (N,
    /// 3), ``guess`` None, (3,) or (N, 3), run without the GIL on all cores. ``tol`` is
    /// relative to ``length_scale``; ``max_iter`` caps Newton's iterations. With
    /// ``return_info=True`` also returns the iteration counts and residuals (int / float, (N,)
    /// in a batch). Raises ValueError for a wrong shape or a non-finite or out-of-domain (|v| >
    /// 1e15) entry, naming the argument or for a negative ``max_iter``; ConvergenceError,
    /// SingularityError, NoSolutionError (batch: the first failing row is named).
    #[pyo3(signature = (q, guess=None, tol=NewtonSettings::default().tolerance, max_iter=NewtonSettings::default().max_iterations as i64, *, return_info=false), text_signature = "($self, q, guess=None, tol=1e-12, max_iter=50, *, return_info=False)")]
    fn forward_kinematics<'py>(
        &self,
        py: Python<'py>,
        q: Arr<'py>,
        guess: Option<Arr<'py>>,
        tol: f64,
        max_iter: i64,
        return_info: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = rows3(&q, "q")?;
        if max_iter < 0 {
            return Err(value(format!("max_iter must be >= 0, got {max_iter}")));
        }
        let settings = NewtonSettings {
            tolerance: tol,
            max_iterations: max_iter as usize,
            ..Default::default()
        };
        let g = match &guess {
            None => None,
            Some(g) => Some(rows3(g, "guess")?),
        };
        let n = q.rows.len();
        let mut out: Vec<Result<DirectSolution, KinematicsError>> = vec![
            Ok(DirectSolution {
                pose: Pose::zeros(),
                iterations: 0,
                residual: 0.0
            });
            n
        ];
        let guesses = match &g {
            None => Guesses::Home,
            Some(g) if !g.batch => Guesses::Same(g.rows[0]),
            Some(g) if q.batch => Guesses::Each(&g.rows),
            Some(_) => return Err(value("guess must have shape (3,) for a single q")),
        };
        let robot = &self.inner;
        let rows = &q.rows;
        py.detach(|| robot.forward_kinematics_batch(rows, guesses, &settings, &mut out))
            .map_err(kin)?;
        let mut poses = Vec::with_capacity(n);
        let mut iters = Vec::with_capacity(n);
        let mut res = Vec::with_capacity(n);
        for (r, o) in out.into_iter().enumerate() {
            let s = o.map_err(|e| kin_at(e, q.batch.then_some(r)))?;
            poses.push(s.pose);
            iters.push(s.iterations as i64);
            res.push(s.residual);
        }
        let p = rows_out(py, &poses, q.batch);
        if !return_info {
            return Ok(p);
        }
        let (it, rs) = if q.batch {
            (
                Array1::from_vec(iters).into_pyarray(py).into_any(),
                Array1::from_vec(res).into_pyarray(py).into_any(),
            )
        } else {
            (
                iters[0].into_pyobject(py)?.into_any(),
                res[0].into_pyobject(py)?.into_any(),
            )
        };
        Ok(pyo3::types::PyTuple::new(py, [p, it, rs])?.into_any())
    }

    /// The report's constraint matrix A = [H J_as, H J_nas, −H Gᵀ], (6, 9), acting on [q̇1,
    /// q̇2, q̇3, θ̇1, θ̇2, θ̇3, ẋ, ẏ, φ̇]; single state, ``pose`` is (x, y, φ) in length units
    /// and rad. Raises ValueError for a wrong shape or a non-finite or out-of-domain (|v| >
    /// 1e15) entry, naming the argument; DegenerateLegError where a leg has zero length.
    fn constraint_matrix<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let x = vec3_arg(&pose, "pose")?;
        Ok(mat_out(py, &self.inner.constraint_matrix(&x).map_err(kin)?))
    }

    /// The report's loop-closure matrices as a dict: ``J`` (9, 6) leg Jacobians over (θ1, q1,
    /// θ2, q2, θ3, q3), ``B`` (9, 3), ``G`` = Bᵀ (3, 9), ``H`` (6, 9), ``A`` (6, 9); single
    /// state, ``pose`` is (x, y, φ) in length units and rad. Raises ValueError for a wrong
    /// shape or a non-finite or out-of-domain (|v| > 1e15) entry, naming the argument;
    /// DegenerateLegError where a leg has zero length.
    fn loop_closure<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let x = vec3_arg(&pose, "pose")?;
        let lc = self.inner.loop_closure(&x).map_err(kin)?;
        let d = PyDict::new(py);
        d.set_item("J", mat_out(py, &lc.leg_jacobian))?;
        d.set_item("B", mat_out(py, &lc.platform_map))?;
        d.set_item("G", mat_out(py, &lc.grasp()))?;
        d.set_item("H", mat_out(py, &lc.selection))?;
        d.set_item("A", mat_out(py, &lc.constraint))?;
        Ok(d)
    }

    /// The basis [I; N_nas; N_E] (9, 3) of N(A) with the actuated rates first; single state,
    /// ``pose`` is (x, y, φ) in length units and rad. Raises ValueError for a wrong shape or a
    /// non-finite or out-of-domain (|v| > 1e15) entry, naming the argument; SingularityError
    /// where J_A is singular (N_E = inv(J_A) does not exist).
    fn null_space_basis<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let x = vec3_arg(&pose, "pose")?;
        Ok(mat_out(
            py,
            &self.inner.null_space_basis(&x).map_err(kin)?.basis,
        ))
    }

    /// The closed-chain Jacobian N_E (3, 3): ẋ = N_E q̇; equals inv(J_A). Single state,
    /// ``pose`` is (x, y, φ) in length units and rad. Raises ValueError for a wrong shape or a
    /// non-finite or out-of-domain (|v| > 1e15) entry, naming the argument; SingularityError
    /// where J_A is singular.
    fn closed_chain_jacobian<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let x = vec3_arg(&pose, "pose")?;
        Ok(mat_out(
            py,
            &self.inner.closed_chain_jacobian(&x).map_err(kin)?,
        ))
    }

    /// Passive-joint rates for a platform velocity (rad/s): (θ̇ base joints (3,), γ̇ platform
    /// joints (3,)); single state, ``pose`` is (x, y, φ) in length units and rad, ``velocity``
    /// (ẋ, ẏ, φ̇) per second. Raises ValueError for a wrong shape or a non-finite or
    /// out-of-domain (|v| > 1e15) entry, naming the argument; DegenerateLegError where a leg
    /// has zero length.
    fn passive_rates<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
        velocity: Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
        let (x, v) = state_args(&pose, &velocity)?;
        let r = self.inner.passive_rates(&x, &v).map_err(kin)?;
        Ok((vec3_out(py, &r.base), vec3_out(py, &r.platform)))
    }

    /// The report's null-space facts at a pose, computed by SVD: a dict of dim N(H J_as)
    /// (``actuated``, always 0), dim N(H J_nas) (``passive``, the number of zero-length legs),
    /// dim N(H Gᵀ) (``platform``, always 0). Single state, ``pose`` is (x, y, φ) in length
    /// units and rad. Raises ValueError for a wrong shape or a non-finite or out-of-domain (|v|
    /// > 1e15) entry, naming the argument; ConvergenceError if the SVD does not converge.
    fn null_space_facts<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let x = vec3_arg(&pose, "pose")?;
        let f = self.inner.null_space_facts(&x).map_err(kin)?;
        crate::convert::fields_dict!(py, f, [actuated, passive, platform])
    }

    /// det J_A (length units² per rad): (3,) → float, (N, 3) → (N,); ``pose`` is (x, y, φ) in
    /// length units and rad. Raises ValueError for a wrong shape or a non-finite or
    /// out-of-domain (|v| > 1e15) entry, naming the argument; DegenerateLegError where a leg
    /// has zero length (the row named in a batch).
    fn singularity_det<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        per_pose(&pose, |x| self.inner.singularity_det(x))?.into_py(py)
    }

    /// Inverse condition number of the unit-free J_A (0 at a singularity, 1 isotropic; no
    /// unit): (3,) → float, (N, 3) → (N,); ``pose`` is (x, y, φ) in length units and rad.
    /// Raises ValueError for a wrong shape or a non-finite or out-of-domain (|v| > 1e15) entry,
    /// naming the argument; DegenerateLegError where a leg has zero length; ConvergenceError if
    /// the SVD does not converge (the row named in a batch).
    fn conditioning<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        per_pose(&pose, |x| self.inner.conditioning(x))?.into_py(py)
    }

    /// The exact singularity locus at orientation ``phi``, as a dict: ``kind`` is
    /// "everywhere" (det J_A ≡ 0 at this φ), "circle" (with ``center``, ``radius``), "conic"
    /// or "empty"; ``coefficients`` [a, b, c, d, e, f] and ``origin`` (x0, y0) of
    /// F = aX² + bXY + cY² + dX + eY + f (X = x − x0, Y = y − y0), F = det J_A·q1·q2·q3.
    fn singularity_curve<'py>(&self, py: Python<'py>, phi: f64) -> PyResult<Bound<'py, PyDict>> {
        let c = self.inner.singularity_curve(phi).map_err(kin)?;
        let d = PyDict::new(py);
        let put_conic = |d: &Bound<'py, PyDict>, c: &core::Conic| -> PyResult<()> {
            d.set_item(
                "coefficients",
                Array1::from_vec(c.coefficients.to_vec()).into_pyarray(py),
            )?;
            d.set_item(
                "origin",
                Array1::from_vec(vec![c.origin.x, c.origin.y]).into_pyarray(py),
            )
        };
        match c {
            core::SingularityCurve::Everywhere => d.set_item("kind", "everywhere")?,
            core::SingularityCurve::Circle {
                center,
                radius,
                conic,
            } => {
                d.set_item("kind", "circle")?;
                d.set_item(
                    "center",
                    Array1::from_vec(vec![center.x, center.y]).into_pyarray(py),
                )?;
                d.set_item("radius", radius)?;
                put_conic(&d, &conic)?;
            }
            core::SingularityCurve::Conic(conic) => {
                d.set_item("kind", "conic")?;
                put_conic(&d, &conic)?;
            }
            core::SingularityCurve::Empty(conic) => {
                d.set_item("kind", "empty")?;
                put_conic(&d, &conic)?;
            }
        }
        Ok(d)
    }

    /// Forward dynamics: the platform acceleration ẍ for pose, velocity and actuator forces
    /// τ (along the legs), optionally an external ``wrench`` (Fx, Fy, Mz) on the platform.
    /// ``form``: "minimal" (M ẍ + h = J_Aᵀ τ, the fast path; works through singularities),
    /// "kkt" (the report's constrained form) or "quasi" (quasi-velocities; raises
    /// SingularityError where J_A is singular). All three agree to round-off. (3,) inputs →
    /// (3,); (N, 3) inputs → (N, 3), computed without the GIL on all cores (minimal form).
    /// With ``return_reactions=True`` (single state) also returns the joint reactions (3, 2):
    /// row i is the force leg i exerts on the platform, base frame. ``pose`` is (x, y, φ) in
    /// length units and rad, velocity per s, forces in force units. Raises ValueError for a
    /// wrong shape, a non-finite or out-of-domain entry (naming the argument), shapes that
    /// disagree or an unknown ``form``; DegenerateLegError where a leg has zero length;
    /// SingularityError in the quasi form where J_A is singular (the row named in a batch).
    #[pyo3(signature = (pose, velocity, force, form="minimal", *, wrench=None, return_reactions=false))]
    #[allow(clippy::too_many_arguments)]
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        velocity: &Bound<'py, PyAny>,
        force: &Bound<'py, PyAny>,
        form: &str,
        wrench: Option<Arr<'py>>,
        return_reactions: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let w = wrench_or_zero(wrench.as_ref())?;
        // One state given as float64 (3,) arrays: read in place, no conversion at all.
        if form == "minimal" && !return_reactions {
            if let (Some(x), Some(v), Some(f)) = (exact3(pose), exact3(velocity), exact3(force)) {
                let a = self.inner.forward_dynamics(&x, &v, &f, &w).map_err(kin)?;
                return Ok(vec3_out(py, &a).into_any());
            }
        }
        let x = RowsView::new(pose, "pose")?;
        let v = RowsView::new(velocity, "velocity")?;
        let f = RowsView::new(force, "force")?;
        let n = x.len();
        if v.len() != n || f.len() != n || v.batch != x.batch || f.batch != x.batch {
            return Err(value(format!(
                "pose, velocity and force must have the same shape, got {} / {} / {} rows",
                n,
                v.len(),
                f.len()
            )));
        }
        let robot = &self.inner;
        match form {
            "minimal" if !return_reactions => {
                // The rows read in place (C-contiguous float64: no copy) and the output
                // written in place, the GIL released while the core's batch runs (on all
                // cores from 512 rows; serially below, where rayon's overhead dominates).
                let (xs, vs, fs) = (x.rows()?, v.rows()?, f.rows()?);
                rows_into(py, n, x.batch, |out| {
                    py.detach(|| robot.forward_dynamics_batch(&xs, &vs, &fs, &w, out))
                        .map_err(|e| kin_at(e.error, x.batch.then_some(e.index)))
                })
            }
            "minimal" | "kkt" | "quasi" => {
                if return_reactions && x.batch {
                    return Err(value(
                        "return_reactions=True takes a single state, not a batch",
                    ));
                }
                let stab = core::Baumgarte::default();
                let (xs, vs, fs) = (x.rows()?, v.rows()?, f.rows()?);
                let mut acc = Vec::with_capacity(n);
                let mut reactions = [core::Vec2::zeros(); 3];
                for k in 0..n {
                    let at = |e| kin_at(e, x.batch.then_some(k));
                    let js = robot.joint_state(&xs[k], &vs[k]).map_err(at)?;
                    let a = match form {
                        "quasi" => robot
                            .forward_dynamics_quasi(&js, &fs[k], &w, &stab)
                            .map_err(at)?,
                        _ => robot
                            .forward_dynamics_kkt(&js, &fs[k], &w, &stab)
                            .map_err(at)?,
                    };
                    let pa = if form == "minimal" {
                        robot
                            .forward_dynamics(&xs[k], &vs[k], &fs[k], &w)
                            .map_err(at)?
                    } else {
                        a.platform
                    };
                    acc.push(pa);
                    reactions = a.reactions;
                }
                let a = rows_out(py, &acc, x.batch);
                if !return_reactions {
                    return Ok(a);
                }
                let r = Array2::from_shape_fn((3, 2), |(i, k)| reactions[i][k])
                    .into_pyarray(py)
                    .into_any();
                Ok(pyo3::types::PyTuple::new(py, [a, r])?.into_any())
            }
            other => Err(value(format!(
                "form must be \"minimal\", \"kkt\" or \"quasi\", got {other:?}"
            ))),
        }
    }

    /// Inverse dynamics: the actuator forces τ (force units, along the legs) for (pose,
    /// velocity, acceleration), optionally with an external ``wrench`` (Fx, Fy, Mz) on the
    /// platform. (3,) → (3,), (N, 3) → (N, 3); ``pose`` is (x, y, φ) in length units and rad,
    /// velocity and acceleration per s and s². Raises ValueError for a wrong shape or a
    /// non-finite or out-of-domain (|v| > 1e15) entry, naming the argument or for shapes that
    /// disagree; SingularityError where J_A is singular (no τ can produce an arbitrary
    /// acceleration there; the row named in a batch).
    #[pyo3(signature = (pose, velocity, acceleration, *, wrench=None))]
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
        velocity: Bound<'py, PyAny>,
        acceleration: Bound<'py, PyAny>,
        wrench: Option<Arr<'py>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let w = wrench_or_zero(wrench.as_ref())?;
        let tau = per_motion(&pose, &velocity, &acceleration, |x, v, a| {
            self.inner.inverse_dynamics(x, v, a, &w)
        })?;
        Ok(tau.into_py(py))
    }

    /// The joint reactions for a motion (pose, velocity, acceleration, each (3,)) under actuator
    /// forces τ (3,)
    /// (force units): (3, 2), row i the force leg i exerts on the platform (base frame); (N, 3)
    /// inputs → (N, 3, 2). Needs no inversion of J_A. ``pose`` is (x, y, φ) in length units and
    /// rad. Raises ValueError for a wrong shape or a non-finite or out-of-domain (|v| > 1e15)
    /// entry, naming the argument or for shapes that disagree; DegenerateLegError where a leg
    /// has zero length (the row named in a batch).
    fn reaction_forces<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
        velocity: Bound<'py, PyAny>,
        acceleration: Bound<'py, PyAny>,
        force: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let args = [
            (&pose, "pose"),
            (&velocity, "velocity"),
            (&acceleration, "acceleration"),
            (&force, "force"),
        ];
        let r = per_state(args, |[x, v, a, f]| self.inner.reaction_forces(x, v, a, f))?;
        Ok(r.into_py(py))
    }

    /// The mass matrix M(x) of the minimal form M ẍ + h = J_Aᵀ τ (mass units; mass·length units
    /// per rad in the φ entries), symmetric positive definite, also on the singular loci: (3,)
    /// → (3, 3), (N, 3) → (N, 3, 3); ``pose`` is (x, y, φ) in length units and rad. Raises
    /// ValueError for a wrong shape or a non-finite or out-of-domain (|v| > 1e15) entry, naming
    /// the argument (the row named in a batch); DegenerateLegError where a leg has zero length.
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        per_pose(&pose, |x| self.inner.mass_matrix(x)).map(|s| s.into_py(py))
    }

    /// The bias forces h(x, ẋ) (3,) of the minimal form (Coriolis and centrifugal terms minus
    /// gravity, friction and the ``wrench`` (Fx, Fy, Mz)), so that M ẍ + h = J_Aᵀ τ; single
    /// state, ``pose`` is (x, y, φ) in length units and rad, ``velocity`` per s. Raises
    /// ValueError for a wrong shape or a non-finite or out-of-domain (|v| > 1e15) entry, naming
    /// the argument; DegenerateLegError where a leg has zero length.
    #[pyo3(signature = (pose, velocity, *, wrench=None))]
    fn bias_forces<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
        velocity: Bound<'py, PyAny>,
        wrench: Option<Arr<'py>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let w = wrench_or_zero(wrench.as_ref())?;
        let (x, v) = state_args(&pose, &velocity)?;
        let d = self.inner.minimal_dynamics(&x, &v, &w).map_err(kin)?;
        Ok(vec3_out(py, &d.bias))
    }

    /// Kinetic energy of the legs and the platform (mass·length²/s²): (3,) → float, (N, 3) →
    /// (N,); ``pose`` is (x, y, φ) in length units and rad, ``velocity`` (ẋ, ẏ, φ̇) per s.
    /// Raises ValueError for a wrong shape or a non-finite or out-of-domain (|v| > 1e15) entry,
    /// naming the argument or for shapes that disagree; DegenerateLegError where a leg has zero
    /// length (the row named in a batch).
    fn kinetic_energy<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
        velocity: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let args = [(&pose, "pose"), (&velocity, "velocity")];
        per_state(args, |[x, v]| self.inner.kinetic_energy(x, v))?.into_py(py)
    }

    /// Gravity's potential energy (mass·length²/s², 0 without gravity): (3,) → float, (N, 3) →
    /// (N,); ``pose`` is (x, y, φ) in length units and rad. Raises ValueError for a wrong shape
    /// or a non-finite or out-of-domain (|v| > 1e15) entry, naming the argument;
    /// DegenerateLegError where a leg has zero length (the row named in a batch).
    fn potential_energy<'py>(
        &self,
        py: Python<'py>,
        pose: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        per_pose(&pose, |x| self.inner.potential_energy(x))?.into_py(py)
    }

    /// The locus det J_A = 0 at orientation ``phi`` found numerically on a grid (any
    /// geometry): returns (points (K, 2), segments (S, 2) int64 indices into points). Both are
    /// empty when det J_A ≡ 0 at this φ (see singularity_curve). ``x_range``/``y_range``
    /// default to the base's bounding box enlarged by 10 % of length_scale; ``resolution`` is
    /// the number of grid nodes per axis (an int or (nx, ny)).
    #[pyo3(signature = (phi, x_range=None, y_range=None, resolution=None))]
    fn singularity_locus<'py>(
        &self,
        py: Python<'py>,
        phi: f64,
        x_range: Option<(f64, f64)>,
        y_range: Option<(f64, f64)>,
        resolution: Option<Arr<'py>>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i64>>)> {
        let grid = crate::workspace::grid_args(x_range, y_range, resolution, |n| {
            Ok(core::LocusGrid::around(&self.inner, n))
        })?;
        let robot = &self.inner;
        let l = py
            .detach(|| robot.singularity_locus(phi, &grid))
            .map_err(kin)?;
        let pts =
            Array2::from_shape_fn((l.points.len(), 2), |(i, k)| l.points[i][k]).into_pyarray(py);
        let seg = Array2::from_shape_fn((l.segments.len(), 2), |(i, k)| l.segments[i][k] as i64)
            .into_pyarray(py);
        Ok((pts, seg))
    }
}

/// The optional ``wrench`` argument, zero when absent.
pub(crate) fn wrench_or_zero(wrench: Option<&Arr<'_>>) -> PyResult<Vec3> {
    wrench.map_or(Ok(Vec3::zeros()), |w| vec3(w, "wrench"))
}
