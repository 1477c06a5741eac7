//! Python values as the YAML values the node's parameter table parses (`-p name:=value` and
//! parameter files give it the same), so a parameter is checked by the node's own rules.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_yaml::Value;

/// `v` as YAML: bool, int, float, str, or a list or tuple of those.
pub fn to_yaml(name: &str, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        let n: i64 = v.extract().map_err(|_| {
            PyValueError::new_err(format!("parameter '{name}': integer out of range"))
        })?;
        return Ok(Value::Number(n.into()));
    }
    if v.is_instance_of::<PyFloat>() {
        let x: f64 = v.extract()?;
        return Ok(Value::Number(x.into()));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.try_iter()?.collect::<PyResult<_>>()?;
        return items
            .iter()
            .map(|i| to_yaml(name, i))
            .collect::<PyResult<Vec<_>>>()
            .map(Value::Sequence);
    }
    // numpy scalars and the like: as a float when they convert to one.
    match v.extract::<f64>() {
        Ok(x) => Ok(Value::Number(x.into())),
        Err(_) => Err(PyValueError::new_err(format!(
            "parameter '{name}': {} is not a bool, number, string or list",
            v.get_type().name()?
        ))),
    }
}
