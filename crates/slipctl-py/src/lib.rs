//! The native module `slipctl._slipctl`; the Python package `slipctl` re-exports it.
#![deny(unsafe_code)]

use pyo3::prelude::*;

#[pymodule]
fn _slipctl(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
