//! The native module `slipctl._slipctl`; the Python package `slipctl` re-exports it.
#![deny(unsafe_code)]

use pyo3::prelude::*;

mod proto;

#[pymodule]
fn _slipctl(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    proto::register(m)?;
    Ok(())
}
