//! Conversions at the Python boundary shared by every binding: core errors to Python
//! exceptions and array-likes to checked `f64` vectors.

use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use crate::error::Error;

/// Converts a core error to the Python exception the conventions prescribe.
pub fn to_py_err(e: Error) -> PyErr {
    match e {
        Error::InvalidParameter { .. } => PyValueError::new_err(e.to_string()),
        Error::Diverged { .. } => PyRuntimeError::new_err(e.to_string()),
    }
}

/// Reads any array-like of numbers as a 1-D `f64` vector of length `len`, naming `name` in
/// the error on a wrong shape or a non-numeric value. Non-finite values are checked by the
/// callers that need to.
pub fn vector_arg(obj: &Bound<'_, PyAny>, name: &str, len: usize) -> PyResult<Vec<f64>> {
    // Fast path: a float64 ndarray of the right shape (any strides) is read directly.
    if let Ok(arr) = obj.cast::<PyArrayDyn<f64>>() {
        if arr.shape() == [len] {
            return Ok(arr.readonly().as_array().iter().copied().collect());
        }
    }
    let np = obj.py().import("numpy")?;
    let not_numbers = || {
        PyValueError::new_err(format!(
            "{name} must be an array of real numbers of shape ({len},)"
        ))
    };
    // numpy would cast complex to float64 silently dropping the imaginary part.
    let complex = np
        .call_method1("iscomplexobj", (obj,))
        .and_then(|r| r.extract::<bool>())
        .unwrap_or(false);
    if complex {
        return Err(not_numbers());
    }
    let arr = np
        .call_method1("asarray", (obj, "float64"))
        .map_err(|_| not_numbers())?;
    let arr = arr
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| PyValueError::new_err(format!("{name} must be an array of float64")))?;
    if arr.shape() != [len] {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape ({len},), got shape {:?}",
            arr.shape()
        )));
    }
    // Iterating the view also accepts non-contiguous arrays (slices with a step, columns).
    Ok(arr.readonly().as_array().iter().copied().collect())
}

/// Reads a finite 1-D vector (see [`vector_arg`]); NaN or inf raise `ValueError` naming the
/// first bad index.
pub fn finite_vector_arg(obj: &Bound<'_, PyAny>, name: &str, len: usize) -> PyResult<Vec<f64>> {
    let v = vector_arg(obj, name, len)?;
    crate::error::check_finite(name, &v).map_err(to_py_err)?;
    Ok(v)
}
