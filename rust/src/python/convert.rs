//! Conversions at the Python boundary shared by every binding: core errors to Python
//! exceptions and array-likes to checked `f64` vectors.

use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyString;

use crate::error::Error;

/// Longest stretch (s) a native loop may run without checking for signals: Ctrl-C must
/// raise `KeyboardInterrupt` within this time (plus one work unit).
pub const SIGNAL_CHECK_INTERVAL: f64 = 0.2;

/// Runs `total` work units as calls `f(n)` (each doing `n` units) with the GIL released,
/// checking for signals (Ctrl-C → `KeyboardInterrupt`) at least every
/// [`SIGNAL_CHECK_INTERVAL`] seconds. The chunk starts at `chunk` units and is resized after
/// every call from its measured duration, aiming at a quarter of the interval, so a slow
/// machine still checks often enough and a fast one does not pay for the GIL round trips.
///
/// `f` must leave its state at a unit boundary after each call; then on an interrupt (or an
/// error of `f`) the work done so far is kept and the state is consistent.
///
/// # Errors
/// The first error of `f`, or the exception raised by a signal handler.
pub fn run_interruptible<F>(py: Python<'_>, total: usize, chunk: usize, mut f: F) -> PyResult<()>
where
    F: FnMut(usize) -> PyResult<()> + Send,
{
    let mut chunk = chunk.max(1);
    let mut done = 0;
    while done < total {
        let n = chunk.min(total - done);
        let start = std::time::Instant::now();
        py.detach(|| f(n))?;
        done += n;
        py.check_signals()?;
        let seconds = start.elapsed().as_secs_f64();
        let target = 0.25 * SIGNAL_CHECK_INTERVAL;
        // Grow at most 2× per chunk, shrink as far as needed.
        let scaled = if seconds > 0.0 {
            (n as f64 * target / seconds).min(2.0 * n as f64)
        } else {
            2.0 * n as f64
        };
        chunk = (scaled as usize).max(1);
    }
    Ok(())
}

/// Converts a core error to the Python exception the conventions prescribe.
pub fn to_py_err(e: Error) -> PyErr {
    match e {
        Error::InvalidParameter { .. } => PyValueError::new_err(e.to_string()),
        Error::Diverged { .. } => PyRuntimeError::new_err(e.to_string()),
        Error::Interrupted => PyKeyboardInterrupt::new_err(e.to_string()),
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

/// The Python strings of `keys`, interned once per process in `cell`: a dict filled from them
/// at every step neither builds nor hashes its keys again.
pub fn key_strings<const N: usize>(
    py: Python<'_>,
    cell: &'static PyOnceLock<[Py<PyString>; N]>,
    keys: &[&str; N],
) -> &'static [Py<PyString>; N] {
    cell.get_or_init(py, || keys.map(|k| PyString::intern(py, k).unbind()))
}
