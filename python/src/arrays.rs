//! Arrays in: shape and finiteness checked, so that a wrong call is a `ValueError`
//! naming the argument, never a crash.

use numpy::{PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A vector of `n` finite floats from a numpy array or any sequence of numbers.
pub fn vector(arg: &str, value: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<Vec<f64>> {
    reject_complex(arg, value)?;
    let v: Vec<f64> = match value.extract::<PyReadonlyArray1<'_, f64>>() {
        Ok(array) => match array.as_slice() {
            Ok(s) => s.to_vec(),
            Err(_) => array.as_array().iter().copied().collect(),
        },
        Err(_) => {
            if let Ok(array) = value.cast::<numpy::PyUntypedArray>()
                && array.ndim() != 1
            {
                return Err(PyValueError::new_err(format!(
                    "`{arg}` must be 1-D with {n} entries ({what}), got shape {:?}",
                    array.shape()
                )));
            }
            value.extract::<Vec<f64>>().map_err(|_| {
                PyValueError::new_err(format!(
                    "`{arg}` must be a sequence of {n} numbers ({what})"
                ))
            })?
        }
    };
    if v.len() != n {
        return Err(PyValueError::new_err(format!(
            "`{arg}` must have {n} entries ({what}), got {}",
            v.len()
        )));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "`{arg}[{i}]` is not finite ({:?})",
            v[i]
        )));
    }
    Ok(v)
}

/// A finite real-number argument from any Python number (a `TypeError` naming the
/// argument for anything else: PyO3's own conversion does not name it).
pub fn real(arg: &str, value: &Bound<'_, PyAny>) -> PyResult<f64> {
    reject_complex(arg, value)?;
    let v = value.extract::<f64>().map_err(|_| {
        let type_name = value
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_default();
        pyo3::exceptions::PyTypeError::new_err(format!(
            "`{arg}` must be a real number, got {type_name}"
        ))
    })?;
    finite(arg, v)
}

/// A finite float argument.
pub fn finite(arg: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "`{arg}` must be finite, got {v:?}"
        )))
    }
}

/// Whether `value` is complex: a Python `complex`, or a numpy array or scalar of a
/// complex dtype (numpy would silently drop the imaginary part when asked for floats).
fn is_complex(value: &Bound<'_, PyAny>) -> bool {
    if value.is_instance_of::<pyo3::types::PyComplex>() {
        return true;
    }
    value
        .getattr("dtype")
        .and_then(|d| d.getattr("kind"))
        .and_then(|k| k.extract::<String>())
        .is_ok_and(|k| k == "c")
}

/// A complex argument, or a sequence holding a complex entry, is refused by name.
pub fn reject_complex(arg: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
    let complex_entry = || -> bool {
        value
            .try_iter()
            .map(|items| items.flatten().any(|item| is_complex(&item)))
            .unwrap_or(false)
    };
    if is_complex(value) || (!value.is_instance_of::<pyo3::types::PyString>() && complex_entry()) {
        return Err(PyValueError::new_err(format!(
            "`{arg}` must be real: a complex value would lose its imaginary part"
        )));
    }
    Ok(())
}
