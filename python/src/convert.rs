//! Values across the boundary: library types to Python objects through their serde form (one
//! path for summaries, reports, sensor frames and contact events; floats exact), and numbers
//! from Python checked for shape, dtype and finiteness (a ValueError, never a crash).

use numpy::{PyArrayDescrMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde::Serialize;
use serde_json::Value;

use crate::errors;

/// `v` as Python objects (dicts, lists, floats, ints, strings, None for absent or non-finite).
pub fn to_py<'py>(py: Python<'py>, v: &impl Serialize) -> PyResult<Bound<'py, PyAny>> {
    let value = serde_json::to_value(v).map_err(|e| errors::value(e.to_string()))?;
    value_to_py(py, &value)
}

fn value_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => {
            if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let items = a.iter().map(|x| value_to_py(py, x)).collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, value_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// Refuses a numpy array whose dtype is not float64 (a list or tuple of numbers is fine).
fn require_f64(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<()> {
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        let dtype = a.dtype();
        if !dtype.is_equiv_to(&numpy::dtype::<f64>(obj.py())) {
            return Err(errors::value(format!("{what}: dtype {dtype}, expected float64")));
        }
    }
    Ok(())
}

/// A 1-D float64 array or a sequence of numbers, of `len` values if given, all finite.
pub fn f64_vec(obj: &Bound<'_, PyAny>, what: &str, len: Option<usize>) -> PyResult<Vec<f64>> {
    require_f64(obj, what)?;
    let v: Vec<f64> = if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, f64>>() {
        a.as_array().to_vec()
    } else {
        obj.extract::<Vec<f64>>()
            .map_err(|_| errors::value(format!("{what}: expected a 1-D float64 array or a sequence of numbers")))?
    };
    if let Some(n) = len {
        if v.len() != n {
            return Err(errors::value(format!("{what}: expected {n} values, got {}", v.len())));
        }
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(errors::value(format!("{what}[{i}] = {}: must be finite", v[i])));
    }
    Ok(v)
}

/// Three finite numbers.
pub fn vec3(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<rotorsim::math::Vec3> {
    let v = f64_vec(obj, what, Some(3))?;
    Ok(rotorsim::math::Vec3::new(v[0], v[1], v[2]))
}

/// A 2-D float64 array of exactly `rows` × `cols` (C-contiguous or not).
pub fn f64_matrix<'py>(
    obj: &Bound<'py, PyAny>,
    what: &str,
    rows: usize,
    cols: usize,
) -> PyResult<PyReadonlyArray2<'py, f64>> {
    require_f64(obj, what)?;
    let a = obj
        .extract::<PyReadonlyArray2<'py, f64>>()
        .map_err(|_| errors::value(format!("{what}: expected a float64 array of shape ({rows}, {cols})")))?;
    if a.shape() != [rows, cols] {
        return Err(errors::value(format!(
            "{what}: expected shape ({rows}, {cols}), got {:?}",
            a.shape()
        )));
    }
    Ok(a)
}
