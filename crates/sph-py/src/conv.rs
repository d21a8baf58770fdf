//! Every conversion between Python objects and the Rust types: numpy arrays ↔ `Vec<Vector>`,
//! and Python values ↔ `serde_json::Value` for parameters.
//!
//! Arrays in: a numpy array of dtype float64 or float32 is read directly (any strides); any
//! other sequence (list, tuple) goes through `numpy.asarray(x, dtype=float64)`. A numpy array
//! of another dtype, a wrong shape or length, or a NaN or infinite value raises `InputError`
//! (a `ValueError`) naming the argument. Arrays out are fresh float64 arrays.

use numpy::ndarray::{ArrayView1, ArrayView2};
use numpy::{PyArray1, PyArray2, PyArrayDescrMethods, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::{Map, Number, Value};
use sph_core::controller::RobotObservation;
use sph_core::math::{Real, Vector};

use crate::errors;

/// `obj` as a numpy array: as is when it already is one, else `numpy.asarray(obj, float64)`.
pub fn as_array<'py>(obj: &Bound<'py, PyAny>, arg: &str) -> PyResult<Bound<'py, PyUntypedArray>> {
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        return Ok(a.clone());
    }
    let py = obj.py();
    let np = py.import("numpy")?;
    let converted = np
        .getattr("asarray")?
        .call1((obj, np.getattr("float64")?))
        .map_err(|e| errors::input(format!("`{arg}`: cannot be converted to a float array: {e}")))?;
    Ok(converted.cast_into::<PyUntypedArray>()?)
}

fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

enum Float {
    F64,
    F32,
}

fn float_kind(a: &Bound<'_, PyUntypedArray>, arg: &str) -> PyResult<Float> {
    let py = a.py();
    let dt = a.dtype();
    if dt.is_equiv_to(&numpy::dtype::<f64>(py)) {
        Ok(Float::F64)
    } else if dt.is_equiv_to(&numpy::dtype::<f32>(py)) {
        Ok(Float::F32)
    } else {
        Err(errors::input(format!("`{arg}` must be a float64 or float32 array, got dtype {dt}")))
    }
}

fn finite(v: Vector, arg: &str, row: usize) -> PyResult<Vector> {
    if v.x.is_finite() && v.y.is_finite() {
        Ok(v)
    } else {
        Err(errors::input(format!(
            "`{arg}` row {row} is not finite: [{}, {}] (NaN, infinite, or beyond float32 range)",
            v.x, v.y
        )))
    }
}

fn rows_f64(view: ArrayView2<'_, f64>, arg: &str) -> PyResult<Vec<Vector>> {
    if let Some(s) = view.as_slice() {
        s.chunks_exact(2)
            .enumerate()
            .map(|(i, c)| finite(Vector::new(c[0] as Real, c[1] as Real), arg, i))
            .collect()
    } else {
        view.rows()
            .into_iter()
            .enumerate()
            .map(|(i, r)| finite(Vector::new(r[0] as Real, r[1] as Real), arg, i))
            .collect()
    }
}

fn rows_f32(view: ArrayView2<'_, f32>, arg: &str) -> PyResult<Vec<Vector>> {
    view.rows().into_iter().enumerate().map(|(i, r)| finite(Vector::new(r[0], r[1]), arg, i)).collect()
}

/// An `(N, 2)` array of points or velocities, m or m/s. `n`: the required row count.
pub fn vectors(obj: &Bound<'_, PyAny>, arg: &str, n: Option<usize>) -> PyResult<Vec<Vector>> {
    let a = as_array(obj, arg)?;
    let shape = a.shape();
    if shape.len() != 2 || shape[1] != 2 {
        let want = n.map_or("(N, 2)".to_owned(), |n| format!("({n}, 2)"));
        return Err(errors::input(format!("`{arg}` must have shape {want}, got {}", shape_str(shape))));
    }
    if let Some(n) = n
        && shape[0] != n
    {
        return Err(errors::input(format!("`{arg}` has {} rows, expected {n} (one per robot)", shape[0])));
    }
    match float_kind(&a, arg)? {
        Float::F64 => {
            let arr = a.cast::<PyArray2<f64>>()?.readonly();
            rows_f64(arr.as_array(), arg)
        }
        Float::F32 => {
            let arr = a.cast::<PyArray2<f32>>()?.readonly();
            rows_f32(arr.as_array(), arg)
        }
    }
}

/// A `(2,)` point, m.
pub fn point(obj: &Bound<'_, PyAny>, arg: &str) -> PyResult<Vector> {
    let v = scalars(obj, arg, Some(2))?;
    Ok(Vector::new(v[0], v[1]))
}

fn finite_scalar(x: Real, arg: &str, i: usize) -> PyResult<Real> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(errors::input(format!(
            "`{arg}`[{i}] is not finite: {x} (NaN, infinite, or beyond float32 range)"
        )))
    }
}

/// An `(N,)` array of scalars (headings, rad). `n`: the required length.
pub fn scalars(obj: &Bound<'_, PyAny>, arg: &str, n: Option<usize>) -> PyResult<Vec<Real>> {
    let a = as_array(obj, arg)?;
    let shape = a.shape();
    if shape.len() != 1 {
        let want = n.map_or("(N,)".to_owned(), |n| format!("({n},)"));
        return Err(errors::input(format!("`{arg}` must have shape {want}, got {}", shape_str(shape))));
    }
    if let Some(n) = n
        && shape[0] != n
    {
        return Err(errors::input(format!("`{arg}` has {} entries, expected {n}", shape[0])));
    }
    fn collect<T: Copy>(v: ArrayView1<'_, T>, arg: &str, f: impl Fn(T) -> Real) -> PyResult<Vec<Real>> {
        v.iter().enumerate().map(|(i, x)| finite_scalar(f(*x), arg, i)).collect()
    }
    match float_kind(&a, arg)? {
        Float::F64 => collect(a.cast::<PyArray1<f64>>()?.readonly().as_array(), arg, |x| x as Real),
        Float::F32 => collect(a.cast::<PyArray1<f32>>()?.readonly().as_array(), arg, |x| x),
    }
}

/// An `(N,)` boolean mask (a numpy bool array or a sequence of bools).
pub fn mask(obj: &Bound<'_, PyAny>, arg: &str, n: usize) -> PyResult<Vec<bool>> {
    if let Ok(a) = obj.cast::<PyArray1<bool>>() {
        let v: Vec<bool> = a.readonly().as_array().iter().copied().collect();
        if v.len() != n {
            return Err(errors::input(format!("`{arg}` has {} entries, expected {n}", v.len())));
        }
        return Ok(v);
    }
    if obj.cast::<PyUntypedArray>().is_ok() {
        return Err(errors::input(format!("`{arg}` must be a 1-D bool array of length {n}")));
    }
    let v: Vec<bool> =
        obj.extract().map_err(|_| errors::input(format!("`{arg}` must be a sequence of {n} bools")))?;
    if v.len() != n {
        return Err(errors::input(format!("`{arg}` has {} entries, expected {n}", v.len())));
    }
    Ok(v)
}

/// An `(M, k)` float array as a flat row-major `Vec` (`M = 0` allowed), every value finite.
pub fn rows(obj: &Bound<'_, PyAny>, arg: &str, k: usize) -> PyResult<Vec<f64>> {
    let a = as_array(obj, arg)?;
    let shape = a.shape();
    // An empty list arrives as shape (0,): no rows.
    if shape == [0] {
        return Ok(Vec::new());
    }
    if shape.len() != 2 || shape[1] != k {
        return Err(errors::input(format!("`{arg}` must have shape (M, {k}), got {}", shape_str(shape))));
    }
    let flat: Vec<f64> = match float_kind(&a, arg)? {
        Float::F64 => a.cast::<PyArray2<f64>>()?.readonly().as_array().iter().copied().collect(),
        Float::F32 => a.cast::<PyArray2<f32>>()?.readonly().as_array().iter().map(|&x| x as f64).collect(),
    };
    if let Some(i) = flat.iter().position(|x| !x.is_finite() || !(*x as Real).is_finite()) {
        return Err(errors::input(format!("`{arg}` row {} is not finite", i / k)));
    }
    Ok(flat)
}

/// Positions `(n, 2)` and headings `(n,)` into `robots` (length `n`).
pub fn read_poses(
    positions: &Bound<'_, PyAny>,
    headings: &Bound<'_, PyAny>,
    n: usize,
    robots: &mut [RobotObservation],
) -> PyResult<()> {
    let p = vectors(positions, "positions", Some(n))?;
    let h = scalars(headings, "headings", Some(n))?;
    for ((r, p), h) in robots.iter_mut().zip(p).zip(h) {
        *r = RobotObservation::new(p, h);
    }
    Ok(())
}

/// A single point `(2,)` or one point per robot `(n, 2)`.
pub enum OneOrMany {
    /// A `(2,)` input.
    One(Vector),
    /// An `(n, 2)` input.
    Many(Vec<Vector>),
}

/// A `(2,)` point or an `(n, 2)` array.
pub fn point_or_points(obj: &Bound<'_, PyAny>, arg: &str, n: usize) -> PyResult<OneOrMany> {
    let a = as_array(obj, arg)?;
    if a.ndim() == 2 {
        Ok(OneOrMany::Many(vectors(a.as_any(), arg, Some(n))?))
    } else if a.ndim() == 1 && a.shape()[0] == 2 {
        Ok(OneOrMany::One(point(a.as_any(), arg)?))
    } else {
        Err(errors::input(format!("`{arg}` must have shape (2,) or ({n}, 2), got {}", shape_str(a.shape()))))
    }
}

/// A seed: any int in [0, 2**64). Anything else raises `ParameterError` naming `seed`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Seed(pub u64);

impl<'a, 'py> FromPyObject<'a, 'py> for Seed {
    type Error = PyErr;
    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> Result<Self, Self::Error> {
        non_negative(&obj, "seed").map(Seed)
    }
}

/// An f32 as the f64 of its shortest decimal (`0.1f32` → `0.1`, not `0.10000000149011612`),
/// for scalar results such as periods and times.
pub fn tidy(x: f32) -> f64 {
    if x.is_finite() { x.to_string().parse::<f64>().unwrap_or(x as f64) } else { x as f64 }
}

/// A trial count: any int in [0, 2**64) that fits a usize. Anything else raises
/// `ParameterError` naming `trials`.
#[derive(Debug, Clone, Copy)]
pub struct TrialCount(pub usize);

impl<'a, 'py> FromPyObject<'a, 'py> for TrialCount {
    type Error = PyErr;
    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> Result<Self, Self::Error> {
        let n = non_negative(&obj, "trials")?;
        usize::try_from(n)
            .map(TrialCount)
            .map_err(|_| errors::parameter(Some("trials"), "`trials` is too large"))
    }
}

/// `(N, 2)` float64 array from vectors.
pub fn vectors_to_py<'py>(py: Python<'py>, v: &[Vector]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = v.iter().flat_map(|p| [p.x as f64, p.y as f64]).collect();
    PyArray1::from_vec(py, flat).reshape([v.len(), 2])
}

/// `(N, 2)` float64 array from pairs.
pub fn pairs_to_py<'py>(
    py: Python<'py>,
    v: impl ExactSizeIterator<Item = [Real; 2]>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = v.len();
    let flat: Vec<f64> = v.flat_map(|p| [p[0] as f64, p[1] as f64]).collect();
    PyArray1::from_vec(py, flat).reshape([n, 2])
}

/// A non-negative integer argument (robot counts, seeds, trial counts) as `u64`; anything
/// else raises `ParameterError` naming the argument.
pub fn non_negative(obj: &Bound<'_, PyAny>, arg: &str) -> PyResult<u64> {
    let as_int = index(obj);
    let Some(int) = as_int else {
        let ty = obj.get_type().name().map(|n| n.to_string()).unwrap_or_default();
        return Err(errors::parameter(Some(arg), format!("`{arg}` must be an int, got {ty}")));
    };
    int.extract::<u64>()
        .map_err(|_| errors::parameter(Some(arg), format!("`{arg}` must be in [0, 2**64), got {obj}")))
}

/// A `numpy.bool_` (type name `bool` in numpy 2, `bool_` before), which is not a Python bool.
fn is_numpy_bool(obj: &Bound<'_, PyAny>) -> bool {
    !obj.is_instance_of::<PyBool>()
        && obj.get_type().name().is_ok_and(|n| {
            let n = n.to_string();
            n == "bool" || n == "bool_"
        })
}

/// `obj` as a Python int when it is an integer: an `int` (not a `bool`) or an object with
/// `__index__` such as `numpy.int64` (but not `numpy.bool_`).
fn index<'py>(obj: &Bound<'py, PyAny>) -> Option<Bound<'py, PyAny>> {
    if obj.is_instance_of::<PyBool>() {
        return None;
    }
    if obj.is_instance_of::<PyInt>() {
        return Some(obj.clone());
    }
    if is_numpy_bool(obj) || obj.is_instance_of::<PyFloat>() {
        return None;
    }
    obj.call_method0("__index__").ok().filter(|i| i.is_instance_of::<PyInt>())
}

// ---------------------------------------------------------------------------------------------
// Parameters: Python values <-> serde_json::Value.

/// Deepest nesting of lists and dicts a parameter may have. The controllers' parameters are
/// at most 3 levels deep; the bound turns a self-referential or absurdly deep value into a
/// `ParameterError` instead of a stack overflow.
pub const MAX_PARAMETER_DEPTH: usize = 32;

/// A Python value (None, bool, int, float, str, list/tuple, dict with str keys, or anything
/// with `__float__`, such as numpy scalars) as JSON. `key` names it in errors; lists and
/// dicts nested deeper than [`MAX_PARAMETER_DEPTH`] (a value that contains itself) are refused.
pub fn to_json(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<Value> {
    to_json_at(obj, key, 0)
}

fn to_json_at(obj: &Bound<'_, PyAny>, key: &str, depth: usize) -> PyResult<Value> {
    if depth > MAX_PARAMETER_DEPTH {
        return Err(errors::parameter(
            Some(key),
            format!(
                "invalid parameter `{key}`: lists and dicts nested deeper than {MAX_PARAMETER_DEPTH} levels (a value that contains itself?)"
            ),
        ));
    }
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if is_numpy_bool(obj) {
        return Ok(Value::Bool(obj.is_truthy()?));
    }
    if let Some(int) = index(obj) {
        if let Ok(i) = int.extract::<i64>() {
            return Ok(Value::from(i));
        }
        if let Ok(u) = int.extract::<u64>() {
            return Ok(Value::from(u));
        }
        return Err(errors::parameter(
            Some(key),
            format!("invalid parameter `{key}`: integer {obj} is too large"),
        ));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.to_cow()?.into_owned()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut map = Map::new();
        for (k, v) in d.iter() {
            let k: String = k.extract().map_err(|_| {
                errors::parameter(Some(key), format!("invalid parameter `{key}`: dict keys must be str"))
            })?;
            let sub = format!("{key}.{k}");
            map.insert(k, to_json_at(&v, &sub, depth + 1)?);
        }
        return Ok(Value::Object(map));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            out.push(to_json_at(&v?, &format!("{key}[{i}]"), depth + 1)?);
        }
        return Ok(Value::Array(out));
    }
    let is_float = obj.is_instance_of::<PyFloat>();
    if let Ok(x) = obj.extract::<f64>() {
        return Number::from_f64(x).map(Value::Number).ok_or_else(|| {
            errors::parameter(Some(key), format!("invalid parameter `{key}` = {x}: expected a finite number"))
        });
    }
    let ty = obj.get_type().name().map(|n| n.to_string()).unwrap_or_default();
    let what = if is_float { "a finite float" } else { "None, bool, int, float, str, list or dict" };
    Err(errors::parameter(Some(key), format!("invalid parameter `{key}`: got a {ty}, expected {what}")))
}

/// JSON as a Python value. Numbers that are exactly representable as float32 (every parameter
/// is an f32 in Rust) are given as their shortest float32 decimal, so `0.1` reads back as `0.1`
/// and not `0.10000000149011612`.
pub fn from_json<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    use pyo3::IntoPyObjectExt;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_bound_py_any(py)?,
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_bound_py_any(py)?
            } else if let Some(u) = n.as_u64() {
                u.into_bound_py_any(py)?
            } else {
                let x = n.as_f64().unwrap_or(f64::NAN);
                let s = x as f32;
                let t = if s as f64 == x { tidy(s) } else { x };
                t.into_bound_py_any(py)?
            }
        }
        Value::String(s) => s.into_bound_py_any(py)?,
        Value::Array(a) => {
            let items = a.iter().map(|x| from_json(py, x)).collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, from_json(py, x)?)?;
            }
            d.into_any()
        }
    })
}
