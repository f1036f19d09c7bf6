//! arrangement.json / inspect.json as Python objects: the JSON text through Python's
//! `json.loads` (so dicts keep the file's key order and numbers its exact values),
//! then every non-empty array of numbers becomes a 1-D numpy array and every
//! non-empty array of equal-length number arrays a 2-D one (joints (15, 3), polygons
//! (K, 2)); the 16-number row-major matrices `canonical_from_sensor` and
//! `pose_sensor` become (4, 4). float64, or int64 when every number is an integer in
//! the JSON (`image`). Other arrays stay lists.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList};

/// Keys whose 16 numbers are a row-major 4x4 matrix.
const MATRICES: [&str; 2] = ["canonical_from_sensor", "pose_sensor"];

/// `report` (serialisable) as Python objects with numpy arrays.
pub fn to_python<'py>(
    py: Python<'py>,
    report: &impl serde::Serialize,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(report).map_err(|e| {
        pyo3::exceptions::PyRuntimeError::new_err(format!("serialising the report: {e}"))
    })?;
    let value = py.import("json")?.call_method1("loads", (text,))?;
    convert(py, &value, None)
}

fn is_int(v: &Bound<'_, PyAny>) -> bool {
    v.is_instance_of::<PyInt>() && !v.is_instance_of::<PyBool>()
}

fn is_number(v: &Bound<'_, PyAny>) -> bool {
    is_int(v) || v.is_instance_of::<PyFloat>()
}

fn convert<'py>(
    py: Python<'py>,
    v: &Bound<'py, PyAny>,
    key: Option<&str>,
) -> PyResult<Bound<'py, PyAny>> {
    if let Ok(d) = v.cast::<PyDict>() {
        let out = PyDict::new(py);
        for (k, x) in d.iter() {
            let name: String = k.extract()?;
            out.set_item(&k, convert(py, &x, Some(&name))?)?;
        }
        return Ok(out.into_any());
    }
    let Ok(list) = v.cast::<PyList>() else {
        return Ok(v.clone());
    };
    let items: Vec<Bound<'py, PyAny>> = list.iter().collect();
    // Flat numbers and the array's shape, when it is numeric.
    let mut flat: Vec<Bound<'py, PyAny>> = Vec::new();
    let mut shape = None;
    if !items.is_empty() && items.iter().all(is_number) {
        flat = items.clone();
        shape = Some(match key {
            Some(k) if items.len() == 16 && MATRICES.contains(&k) => vec![4, 4],
            _ => vec![items.len()],
        });
    } else if let Some(Ok(first)) = items.first().map(|x| x.cast::<PyList>()) {
        let cols = first.len();
        let rows: Vec<Vec<Bound<'py, PyAny>>> = items
            .iter()
            .filter_map(|x| x.cast::<PyList>().ok().map(|r| r.iter().collect()))
            .collect();
        if cols > 0
            && rows.len() == items.len()
            && rows
                .iter()
                .all(|r: &Vec<_>| r.len() == cols && r.iter().all(is_number))
        {
            flat = rows.into_iter().flatten().collect();
            shape = Some(vec![items.len(), cols]);
        }
    }
    match shape {
        Some(shape) if flat.iter().all(is_int) => {
            let v: Vec<i64> = flat.iter().map(|x| x.extract()).collect::<PyResult<_>>()?;
            Ok(PyArray1::from_vec(py, v).reshape(shape)?.into_any())
        }
        Some(shape) => {
            let v: Vec<f64> = flat.iter().map(|x| x.extract()).collect::<PyResult<_>>()?;
            Ok(PyArray1::from_vec(py, v).reshape(shape)?.into_any())
        }
        None => {
            let out = PyList::empty(py);
            for x in &items {
                out.append(convert(py, x, None)?)?;
            }
            Ok(out.into_any())
        }
    }
}
