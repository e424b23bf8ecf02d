//! The one home of numpy ⇄ fixed-size nalgebra conversions: arguments read with shape and
//! finiteness checks (one state read in place when it is a float64 (3,) array), results out
//! as numpy arrays.

use crate::errors::{kin, kin_at, value};
use numpy::ndarray::{Array1, Array2, Array3, ArrayViewD};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLikeDyn, PyArrayMethods,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use rpr3_core::{KinematicsError, Mat3, Vec3};
use std::borrow::Cow;

/// Any float64 array-like argument (converted by numpy when it is not one already).
pub type Arr<'py> = PyArrayLikeDyn<'py, f64, AllowTypeChange>;

/// An argument that is one 3-vector or an `(N, 3)` batch of them.
pub struct Rows {
    pub rows: Vec<Vec3>,
    /// True when the argument was `(N, 3)` (outputs keep the batch shape).
    pub batch: bool,
}

/// The most states one call takes as an `(N, 3)` argument (2²⁸, 6 GiB of float64 per
/// argument): checked before anything is read or allocated, so that an array that claims more
/// rows than memory holds (a zero-stride view) is refused at once instead of being read for
/// minutes or aborting on a failed allocation. Larger batches are split by the caller.
pub const MAX_ROWS: usize = 1 << 28;

fn shape_str(a: &ArrayViewD<'_, f64>) -> String {
    format!("{:?}", a.shape())
}

/// Check a `(3,)` or `(N, 3)` float64 argument: its shape, then that every entry is finite;
/// errors name the argument and the offending entry. Returns whether it is a batch `(N, 3)`.
fn check_rows(arr: &Arr<'_>, name: &str) -> PyResult<bool> {
    let a = arr.as_array();
    let batch = match a.ndim() {
        1 if a.len() == 3 => false,
        2 if a.shape()[1] == 3 => true,
        _ => {
            return Err(value(format!(
                "{name} must have shape (3,) or (N, 3), got {}",
                shape_str(&a)
            )));
        }
    };
    if batch && a.shape()[0] > MAX_ROWS {
        return Err(value(format!(
            "{name} has {} rows, more than the {MAX_ROWS} states one call takes: split the batch",
            a.shape()[0]
        )));
    }
    fn first_bad<'a>(it: impl Iterator<Item = &'a f64>) -> Option<(usize, f64)> {
        it.copied().enumerate().find(|(_, x)| !x.is_finite())
    }
    let bad = match a.as_slice() {
        Some(flat) => first_bad(flat.iter()),
        None => first_bad(a.iter()),
    };
    if let Some((i, v)) = bad {
        let at = if batch {
            format!("[{}, {}]", i / 3, i % 3)
        } else {
            format!("[{i}]")
        };
        return Err(value(format!("{name}{at} must be finite, got {v}")));
    }
    Ok(batch)
}

/// The rows of a checked `(3,)` or `(N, 3)` array: its buffer itself as `&[Vec3]` when it is
/// C-contiguous and aligned (`Vec3` is three `f64`s, `bytemuck`-checked), one copy otherwise.
fn rows_of<'a>(arr: &'a Arr<'_>) -> PyResult<Cow<'a, [Vec3]>> {
    // `ArrayView::to_slice`: C order only (numpy's `as_slice` also takes Fortran order,
    // whose buffer is not row after row).
    if let Some(rows) = arr
        .as_array()
        .to_slice()
        .and_then(|flat| bytemuck::try_cast_slice::<f64, Vec3>(flat).ok())
    {
        return Ok(Cow::Borrowed(rows));
    }
    let a = arr.as_array();
    let mut rows: Vec<Vec3> = Vec::new();
    rows.try_reserve_exact(a.len() / 3).map_err(|_| {
        pyo3::exceptions::PyMemoryError::new_err(format!("{} rows of 3 float64", a.len() / 3))
    })?;
    let mut it = a.iter().copied();
    while let (Some(x), Some(y), Some(z)) = (it.next(), it.next(), it.next()) {
        rows.push(Vec3::new(x, y, z));
    }
    Ok(Cow::Owned(rows))
}

/// Read `(3,)` or `(N, 3)` float64 (any array-like is converted), checking shape and
/// finiteness; errors name the argument and the offending entry. The rows are copied out
/// (see [`RowsView`] for reading them in place).
pub fn rows3(arr: &Arr<'_>, name: &str) -> PyResult<Rows> {
    let batch = check_rows(arr, name)?;
    Ok(Rows {
        rows: rows_of(arr)?.into_owned(),
        batch,
    })
}

/// A `(3,)` or `(N, 3)` float64 argument checked as [`rows3`] does, its rows read in place:
/// a C-contiguous float64 array is borrowed (read-only) and its buffer seen as `&[Vec3]`, no
/// copy; other input is converted (numpy) or copied once.
///
/// The buffer is read while the GIL may be released (a batch): as with numpy's own
/// GIL-free loops, another Python thread writing to the same array meanwhile races with the
/// read (the values read are then unspecified, never out of bounds).
pub struct RowsView<'py> {
    array: Arr<'py>,
    /// True when the argument was `(N, 3)` (outputs keep the batch shape).
    pub batch: bool,
}

impl RowsView<'_> {
    /// Extract and check the argument `name`.
    pub fn new<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<RowsView<'py>> {
        let array = array_arg(obj, name)?;
        let batch = check_rows(&array, name)?;
        Ok(RowsView { array, batch })
    }

    /// The rows (borrowed from the buffer when it is C-contiguous and aligned).
    pub fn rows(&self) -> PyResult<Cow<'_, [Vec3]>> {
        rows_of(&self.array)
    }

    /// The number of rows (1 for a `(3,)` argument).
    pub fn len(&self) -> usize {
        self.array.len() / 3
    }
}

/// A new float64 array of `n` rows — `(N, 3)` when `batch`, else `(3,)` (then `n` is 1) —
/// whose buffer `fill` writes as `&mut [Vec3]`, in place: the output is allocated once (by
/// numpy, zeroed) and not copied.
pub fn rows_into<'py>(
    py: Python<'py>,
    n: usize,
    batch: bool,
    fill: impl FnOnce(&mut [Vec3]) -> PyResult<()>,
) -> PyResult<Bound<'py, PyAny>> {
    let out = zeros_rows(py, n, batch)?;
    {
        let mut w = out.try_readwrite()?;
        let flat = w
            .as_slice_mut()
            .map_err(|e| crate::errors::Error::new_err(e.to_string()))?;
        // A fresh numpy array is aligned for f64, hence for Vec3.
        let rows = bytemuck::try_cast_slice_mut::<f64, Vec3>(flat)
            .map_err(|e| crate::errors::Error::new_err(format!("output buffer: {e}")))?;
        fill(rows)?;
    }
    Ok(out.into_any())
}

/// A new zeroed float64 array of `n` rows (`(N, 3)`, or `(3,)` when not `batch`):
/// numpy's `PyArray_Zeros`, its failure (out of memory) a Python `MemoryError` where
/// `numpy::PyArray::zeros` would panic.
fn zeros_rows(
    py: Python<'_>,
    n: usize,
    batch: bool,
) -> PyResult<Bound<'_, numpy::PyArrayDyn<f64>>> {
    use numpy::npyffi::{PY_ARRAY_API, npy_intp};
    use numpy::{Element, PyArrayDescrMethods};
    let rows = npy_intp::try_from(n).map_err(|_| value(format!("{n} rows")))?;
    let mut dims: [npy_intp; 2] = if batch { [rows, 3] } else { [3, 0] };
    let ndim = if batch { 2 } else { 1 };
    // SAFETY: `dims` holds `ndim` dimensions; the descriptor reference is stolen by numpy,
    // as `into_dtype_ptr` provides; the result is a new reference or null with the error set.
    unsafe {
        let ptr = PY_ARRAY_API.PyArray_Zeros(
            py,
            ndim,
            dims.as_mut_ptr(),
            f64::get_dtype(py).into_dtype_ptr(),
            0,
        );
        Ok(Bound::from_owned_ptr_or_err(py, ptr)?.cast_into_unchecked())
    }
}

/// Exactly one 3-vector.
pub fn vec3(arr: &PyArrayLikeDyn<'_, f64, AllowTypeChange>, name: &str) -> PyResult<Vec3> {
    if let Some(v) = single3(arr, name)? {
        return Ok(v);
    }
    let r = rows3(arr, name)?;
    if r.batch {
        return Err(value(format!(
            "{name} must have shape (3,), got ({}, 3)",
            r.rows.len()
        )));
    }
    Ok(r.rows[0])
}

/// numpy's ndarray type and float64 descriptor (both numpy singletons, alive as long as
/// numpy is loaded), looked up once.
fn ndarray_and_f64(
    py: Python<'_>,
) -> (
    *mut pyo3::ffi::PyTypeObject,
    *mut numpy::npyffi::PyArray_Descr,
) {
    static CACHE: pyo3::sync::PyOnceLock<(usize, usize)> = pyo3::sync::PyOnceLock::new();
    let &(t, d) = CACHE.get_or_init(py, || {
        // SAFETY: the GIL is held; numpy's C API is imported by rust-numpy on first use.
        let t =
            unsafe { numpy::npyffi::get_type_object(py, numpy::npyffi::NpyTypes::PyArray_Type) };
        // A strong reference kept for ever: the descriptor never goes away.
        let d = numpy::PyArrayDescr::of::<f64>(py).into_ptr();
        (t as usize, d as usize)
    });
    (t as _, d as _)
}

/// The fastest path for one state: `Some(v)` when `obj` is a 1-D float64 numpy array (of
/// numpy's own float64 dtype, any stride) of 3 finite entries; `None` otherwise (the caller
/// then extracts it as any array-like, which checks and reports). No conversion, no
/// allocation, no borrow registration: the array's header is read directly and the three
/// values copied at once, while the GIL is held.
#[inline]
pub fn exact3(obj: &Bound<'_, PyAny>) -> Option<Vec3> {
    let (ndarray, f64_descr) = ndarray_and_f64(obj.py());
    let p = obj.as_ptr();
    // SAFETY: `p` is a live object (borrowed); it is read as an ndarray only once its type is
    // ndarray or a subclass; a 1-D array's `dimensions`/`strides` hold one entry each and its
    // data `3 · stride` bytes; the GIL is held and the values are copied before any Python
    // code can run, so no other reference can write to the buffer meanwhile.
    unsafe {
        let ty = pyo3::ffi::Py_TYPE(p);
        if ty != ndarray && pyo3::ffi::PyType_IsSubtype(ty, ndarray) == 0 {
            return None;
        }
        let a = &(*p.cast::<numpy::npyffi::PyArrayObject>()).fields;
        if a.nd != 1 || *a.dimensions != 3 || a.descr != f64_descr {
            return None;
        }
        let (data, stride) = (a.data.cast::<u8>().cast_const(), *a.strides);
        let at = |k: isize| std::ptr::read_unaligned(data.offset(k * stride).cast::<f64>());
        let v = Vec3::new(at(0), at(1), at(2));
        (v[0].is_finite() && v[1].is_finite() && v[2].is_finite()).then_some(v)
    }
}

/// Extract an argument as any float64 array-like, failing as pyo3's own argument extraction
/// does (a `TypeError` naming the argument; numpy's `ValueError` as it is).
pub fn array_arg<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Arr<'py>> {
    obj.extract()
        .map_err(|e: PyErr| crate::errors::argument(obj.py(), name, e))
}

/// Exactly one 3-vector argument: a float64 (3,) array read in place ([`exact3`]), or any
/// array-like checked and converted as [`vec3`] does.
#[inline]
pub fn vec3_arg(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec3> {
    match exact3(obj) {
        Some(v) => Ok(v),
        None => vec3(&array_arg(obj, name)?, name),
    }
}

/// One state's `pose` and `velocity` arguments, each exactly one 3-vector ([`vec3_arg`]).
#[inline]
pub fn state_args(pose: &Bound<'_, PyAny>, velocity: &Bound<'_, PyAny>) -> PyResult<(Vec3, Vec3)> {
    Ok((vec3_arg(pose, "pose")?, vec3_arg(velocity, "velocity")?))
}

/// The value of a per-state function at one state, or at each state of a batch.
pub enum States<T> {
    /// Every argument was one (3,) state.
    One(T),
    /// Every argument was `(N, 3)`: one value per row.
    Batch(Vec<T>),
}

/// `f` at one state or at each row of a batch. Arguments (`(object, name)`): each a float64
/// (3,) array read in place — the fast path, no conversion —, or any array-like of shape
/// (3,) or (N, 3), checked ([`rows3`]) and agreeing in shape ([`same_rows`]). A failure of
/// `f` maps through [`crate::errors::kin_at`], naming the row in a batch.
#[inline]
pub fn per_state<'py, const N: usize, T>(
    args: [(&Bound<'py, PyAny>, &str); N],
    mut f: impl FnMut([&Vec3; N]) -> Result<T, KinematicsError>,
) -> PyResult<States<T>> {
    let mut one = [Vec3::zeros(); N];
    let mut fast = true;
    for (slot, (obj, _)) in one.iter_mut().zip(&args) {
        match exact3(obj) {
            Some(v) => *slot = v,
            None => {
                fast = false;
                break;
            }
        }
    }
    if fast {
        return f(one.each_ref()).map(States::One).map_err(kin);
    }
    let mut arrays = Vec::with_capacity(N);
    for (obj, name) in &args {
        arrays.push(array_arg(obj, name)?);
    }
    let mut rows = Vec::with_capacity(N);
    for (a, (_, name)) in arrays.iter().zip(&args) {
        rows.push(rows3(a, name)?);
    }
    let named: Vec<(&Rows, &str)> = rows.iter().zip(&args).map(|(r, (_, n))| (r, *n)).collect();
    same_rows(&named)?;
    let (batch, n) = (rows[0].batch, rows[0].rows.len());
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let at = std::array::from_fn(|i| &rows[i].rows[k]);
        out.push(f(at).map_err(|e| kin_at(e, batch.then_some(k)))?);
    }
    Ok(match out.pop() {
        Some(v) if !batch => States::One(v),
        last => {
            out.extend(last);
            States::Batch(out)
        }
    })
}

/// `f` at each pose of the argument `pose` ((3,) or (N, 3)): [`per_state`] with that one
/// argument.
#[inline]
pub fn per_pose<T>(
    pose: &Bound<'_, PyAny>,
    mut f: impl FnMut(&Vec3) -> Result<T, KinematicsError>,
) -> PyResult<States<T>> {
    per_state([(pose, "pose")], |[x]| f(x))
}

/// `f` at each motion of the arguments `pose`, `velocity`, `acceleration` ((3,) or (N, 3)
/// each, agreeing): [`per_state`] with those three arguments.
#[inline]
pub fn per_motion<T>(
    pose: &Bound<'_, PyAny>,
    velocity: &Bound<'_, PyAny>,
    acceleration: &Bound<'_, PyAny>,
    mut f: impl FnMut(&Vec3, &Vec3, &Vec3) -> Result<T, KinematicsError>,
) -> PyResult<States<T>> {
    let args = [
        (pose, "pose"),
        (velocity, "velocity"),
        (acceleration, "acceleration"),
    ];
    per_state(args, |[x, v, a]| f(x, v, a))
}

impl<T> States<T> {
    /// The values in order, and whether the arguments were a batch.
    pub fn into_vec(self) -> (Vec<T>, bool) {
        match self {
            Self::One(v) => (vec![v], false),
            Self::Batch(v) => (v, true),
        }
    }
}

impl States<bool> {
    /// A bool for one state, (N,) bool for a batch.
    pub fn into_py<'py>(self, py: Python<'py>) -> Bound<'py, PyAny> {
        match self {
            Self::One(b) => pyo3::types::PyBool::new(py, b).to_owned().into_any(),
            Self::Batch(b) => Array1::from_vec(b).into_pyarray(py).into_any(),
        }
    }
}

impl States<Vec3> {
    /// (3,) for one state, (N, 3) for a batch.
    pub fn into_py<'py>(self, py: Python<'py>) -> Bound<'py, PyAny> {
        match self {
            Self::One(v) => vec3_out(py, &v).into_any(),
            Self::Batch(v) => rows_out(py, &v, true),
        }
    }
}

impl States<Mat3> {
    /// (3, 3) for one state, (N, 3, 3) for a batch.
    pub fn into_py<'py>(self, py: Python<'py>) -> Bound<'py, PyAny> {
        match self {
            Self::One(m) => mat_out(py, &m).into_any(),
            Self::Batch(m) => mats_out(py, &m, true),
        }
    }
}

impl States<f64> {
    /// A float for one state, (N,) for a batch.
    pub fn into_py<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match self {
            Self::One(x) => Ok(x.into_pyobject(py)?.into_any()),
            Self::Batch(x) => scalars_out(py, x, true),
        }
    }
}

impl States<[rpr3_core::Vec2; 3]> {
    /// (3, 2) for one state, (N, 3, 2) for a batch.
    pub fn into_py<'py>(self, py: Python<'py>) -> Bound<'py, PyAny> {
        match self {
            Self::One(r) => Array2::from_shape_fn((3, 2), |(i, k)| r[i][k])
                .into_pyarray(py)
                .into_any(),
            Self::Batch(r) => Array3::from_shape_fn((r.len(), 3, 2), |(n, i, k)| r[n][i][k])
                .into_pyarray(py)
                .into_any(),
        }
    }
}

/// A dict of fields of a core value, each under its own name: `fields_dict!(py, value, [a,
/// b, …])` is `{"a": value.a, "b": value.b, …}` (each field converted as pyo3 does), a
/// `PyResult<Bound<PyDict>>`.
macro_rules! fields_dict {
    ($py:expr, $value:expr, [$($field:ident),+ $(,)?]) => {{
        let d = pyo3::types::PyDict::new($py);
        let v = &$value;
        (|| -> pyo3::PyResult<_> {
            $(d.set_item(stringify!($field), &v.$field)?;)+
            Ok(d)
        })()
    }};
}
pub(crate) use fields_dict;

/// The arguments of a batch call must agree in shape: `"{name} must have the same shape as
/// {first}"` otherwise.
pub fn same_rows(args: &[(&Rows, &str)]) -> PyResult<()> {
    let (first, name0) = args[0];
    for (r, name) in &args[1..] {
        if r.rows.len() != first.rows.len() || r.batch != first.batch {
            return Err(value(format!("{name} must have the same shape as {name0}")));
        }
    }
    Ok(())
}

/// A (3,) argument read without the finiteness check (a log flags non-finite values itself);
/// the shape is checked.
pub fn any3(a: &Arr<'_>, name: &str) -> PyResult<Vec3> {
    let v = a.as_array();
    if v.shape() != [3] {
        return Err(value(format!(
            "{name} must have shape (3,), got {:?}",
            v.shape()
        )));
    }
    Ok(Vec3::new(v[[0]], v[[1]], v[[2]]))
}

/// A 1-D float argument, every entry finite (`"{name}[i] must be finite"` otherwise).
pub fn series(arr: &Arr<'_>, name: &str) -> PyResult<Vec<f64>> {
    let a = arr.as_array();
    if a.ndim() != 1 {
        return Err(value(format!(
            "{name} must be one-dimensional, got shape {:?}",
            a.shape()
        )));
    }
    let v: Vec<f64> = a.iter().copied().collect();
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(value(format!("{name}[{i}] must be finite, got {}", v[i])));
    }
    Ok(v)
}

/// Rows out as (N, 3), whatever N (also 0 and 1: a recorded run's signal).
pub fn rows_array<'py>(py: Python<'py>, v: &[Vec3]) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((v.len(), 3), |(i, k)| v[i][k]).into_pyarray(py)
}

/// Values out as (N,).
pub fn scalars_array<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// A dynamic matrix out as a 2-D array.
pub fn dmat_out<'py>(py: Python<'py>, m: &nalgebra::DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// The single-state fast path: `Some(v)` when the argument is one finite 3-vector (read
/// without allocating), `None` when it has another shape (the caller falls back to
/// [`rows3`], which reports a bad shape); a non-finite entry is a `ValueError` naming it.
#[inline]
pub fn single3(
    arr: &PyArrayLikeDyn<'_, f64, AllowTypeChange>,
    name: &str,
) -> PyResult<Option<Vec3>> {
    let a = arr.as_array();
    if a.ndim() != 1 || a.len() != 3 {
        return Ok(None);
    }
    let v = Vec3::new(a[[0]], a[[1]], a[[2]]);
    if let Some(k) = (0..3).find(|&k| !v[k].is_finite()) {
        return Err(value(format!("{name}[{k}] must be finite, got {}", v[k])));
    }
    Ok(Some(v))
}

/// A `(3, 2)` array of anchors.
pub fn anchors(
    arr: &PyArrayLikeDyn<'_, f64, AllowTypeChange>,
    name: &str,
) -> PyResult<[rpr3_core::Vec2; 3]> {
    let a = arr.as_array();
    if a.shape() != [3, 2] {
        return Err(value(format!(
            "{name} must have shape (3, 2), got {}",
            shape_str(&a)
        )));
    }
    let mut out = [rpr3_core::Vec2::zeros(); 3];
    for i in 0..3 {
        for k in 0..2 {
            let v = a[[i, k]];
            if !v.is_finite() {
                return Err(value(format!("{name}[{i}, {k}] must be finite, got {v}")));
            }
            out[i][k] = v;
        }
    }
    Ok(out)
}

/// Rows out: `(3,)` for a single input, `(N, 3)` for a batch.
pub fn rows_out<'py>(py: Python<'py>, rows: &[Vec3], batch: bool) -> Bound<'py, PyAny> {
    if batch {
        let mut flat = Vec::with_capacity(3 * rows.len());
        for v in rows {
            flat.extend_from_slice(v.as_slice());
        }
        Array2::from_shape_vec((rows.len(), 3), flat)
            .expect("3 values per row")
            .into_pyarray(py)
            .into_any()
    } else {
        vec3_out(py, &rows[0]).into_any()
    }
}

/// A 3-vector out: a new float64 (3,) array made by numpy's `PyArray_NewFromDescr` with the
/// cached ndarray type and float64 descriptor (as `PyArray1::from_slice` does, without looking
/// the descriptor up per call), the three values written into it.
#[inline]
pub fn vec3_out<'py>(py: Python<'py>, v: &Vec3) -> Bound<'py, numpy::PyArray1<f64>> {
    let (ndarray, f64_descr) = ndarray_and_f64(py);
    let mut dims: [numpy::npyffi::npy_intp; 1] = [3];
    // SAFETY: the GIL is held; `PyArray_NewFromDescr` steals one reference to the descriptor
    // (given by the `Py_INCREF`) and returns a new C-contiguous, aligned (3,) float64 array
    // (or NULL with an exception set, which `from_owned_ptr` turns into a panic, as
    // rust-numpy's constructors do); its data hold 3 f64, written before Python sees it.
    unsafe {
        pyo3::ffi::Py_INCREF(f64_descr.cast());
        let p = numpy::npyffi::PY_ARRAY_API.PyArray_NewFromDescr(
            py,
            ndarray,
            f64_descr,
            1,
            dims.as_mut_ptr(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
            0,
            std::ptr::null_mut(),
        );
        let out = Bound::from_owned_ptr(py, p).cast_into_unchecked::<numpy::PyArray1<f64>>();
        let data = (*p.cast::<numpy::npyffi::PyArrayObject>())
            .fields
            .data
            .cast::<f64>();
        std::ptr::copy_nonoverlapping(v.as_ptr(), data, 3);
        out
    }
}

/// Scalars out: a float for a single input, `(N,)` for a batch.
pub fn scalars_out<'py>(py: Python<'py>, xs: Vec<f64>, batch: bool) -> PyResult<Bound<'py, PyAny>> {
    if batch {
        Ok(Array1::from_vec(xs).into_pyarray(py).into_any())
    } else {
        Ok(xs[0].into_pyobject(py)?.into_any())
    }
}

/// Any fixed-size matrix out as a 2-D array.
pub fn mat_out<'py, const R: usize, const C: usize>(
    py: Python<'py>,
    m: &nalgebra::SMatrix<f64, R, C>,
) -> Bound<'py, numpy::PyArray2<f64>> {
    Array2::from_shape_fn((R, C), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// 3×3 matrices out: `(3, 3)` single, `(N, 3, 3)` batch.
pub fn mats_out<'py>(py: Python<'py>, ms: &[Mat3], batch: bool) -> Bound<'py, PyAny> {
    if batch {
        Array3::from_shape_fn((ms.len(), 3, 3), |(n, i, j)| ms[n][(i, j)])
            .into_pyarray(py)
            .into_any()
    } else {
        mat_out(py, &ms[0]).into_any()
    }
}
