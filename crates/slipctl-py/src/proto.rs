//! Python bindings of the wire protocol (`slipctl-proto`), registered into `slipctl._slipctl`.

use pyo3::prelude::*;

/// Adds the protocol's classes, functions and constants to the native module.
pub fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
