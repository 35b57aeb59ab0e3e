//! Reading numpy arrays or sequences into fixed-size `f32` buffers, with errors
//! that name the argument.

use numpy::{PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::error::{type_error, value_error};

/// The number of values an argument may hold.
#[derive(Clone, Copy)]
pub enum Len {
    /// Exactly this many.
    Exact(usize),
    /// From 1 to this many.
    UpTo(usize),
}

impl Len {
    fn check(self, arg: &str, len: usize) -> PyResult<()> {
        match self {
            Len::Exact(n) if len != n => {
                Err(value_error(arg, format!("expected {n} values, got {len}")))
            }
            Len::UpTo(n) if len == 0 || len > n => Err(value_error(
                arg,
                format!("expected 1 to {n} values, got {len}"),
            )),
            _ => Ok(()),
        }
    }
}

/// Copies a 1-D float array or a sequence of numbers into the front of `out`
/// (which must hold the largest length `len` allows) and returns how many values
/// were read. Wrong type → `TypeError`; wrong length or dimension → `ValueError`;
/// both name `arg`.
pub fn read_f32s(obj: &Bound<'_, PyAny>, arg: &str, len: Len, out: &mut [f32]) -> PyResult<usize> {
    // Fast path: a float64 numpy array (what the simulator passes every tick).
    if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, f64>>() {
        let n = a.len();
        len.check(arg, n)?;
        let s = a
            .as_slice()
            .map_err(|_| value_error(arg, "array must be contiguous"))?;
        for (d, v) in out.iter_mut().zip(s) {
            *d = *v as f32;
        }
        return Ok(n);
    }
    if let Ok(nd) = obj.getattr("ndim").and_then(|n| n.extract::<usize>()) {
        if nd != 1 {
            return Err(value_error(
                arg,
                format!("expected a 1-D array, got {nd}-D"),
            ));
        }
    }
    let values: Vec<f64> = obj
        .extract()
        .map_err(|_| type_error(arg, "expected a 1-D sequence or array of numbers"))?;
    len.check(arg, values.len())?;
    for (d, v) in out.iter_mut().zip(&values) {
        *d = *v as f32;
    }
    Ok(values.len())
}

/// Reads exactly `N` values.
pub fn read_exact<const N: usize>(obj: &Bound<'_, PyAny>, arg: &str) -> PyResult<[f32; N]> {
    let mut buf = [0.0f32; N];
    read_f32s(obj, arg, Len::Exact(N), &mut buf)?;
    Ok(buf)
}
