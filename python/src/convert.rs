//! Outcomes into Python objects: the CLI's JSON as dicts, lists and numbers, a variants
//! table as numpy arrays (numbers, flags) and lists of str (names).

use dicycle::app::TableColumn;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::Value;

/// A JSON value as the Python object `json.loads` would give for it.
pub fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any(),
            (None, Some(u)) => u.into_pyobject(py)?.into_any(),
            (None, None) => n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| json_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A variants table as a list of `(column, values)`.
pub fn table_to_py<'py>(
    py: Python<'py>,
    table: Vec<(String, TableColumn)>,
) -> PyResult<Bound<'py, PyAny>> {
    let cols = table
        .into_iter()
        .map(|(name, col)| {
            let values = match col {
                TableColumn::Num(v) => PyArray1::from_vec(py, v).into_any(),
                TableColumn::Bool(v) => PyArray1::from_vec(py, v).into_any(),
                TableColumn::Text(v) => PyList::new(py, v)?.into_any(),
            };
            Ok((name, values))
        })
        .collect::<PyResult<Vec<_>>>()?;
    Ok(PyList::new(py, cols)?.into_any())
}
