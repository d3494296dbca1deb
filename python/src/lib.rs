//! `rotorsim._rotorsim`: the Python extension over the rotorsim library (PyO3). Every class
//! and function here wraps a library type or function; the logic stays in the library. The
//! pure-Python package `rotorsim` (python/rotorsim/) re-exports these and adds the gymnasium
//! environments and the Ray backend of `batch`.
//!
//! Long calls (stepping, runs, batches) release the GIL; a Python controller takes it back
//! for its own call only.

use pyo3::prelude::*;

mod batch;
mod convert;
mod errors;
mod run;
mod runner;
mod sim;
mod vec_sim;
mod world;

#[pymodule]
fn _rotorsim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("WorldError", py.get_type::<errors::WorldError>())?;
    m.add("RunError", py.get_type::<errors::RunError>())?;
    m.add_class::<world::World>()?;
    m.add_class::<world::WorldBuilder>()?;
    m.add_class::<sim::Sim>()?;
    m.add_class::<sim::Snapshot>()?;
    m.add_class::<runner::Runner>()?;
    m.add_class::<vec_sim::VecSim>()?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(batch::batch_variations, m)?)?;
    m.add_function(wrap_pyfunction!(batch::batch_run_chunk, m)?)?;
    m.add_function(wrap_pyfunction!(batch::batch_report, m)?)?;
    m.add_function(wrap_pyfunction!(batch::batch_local, m)?)?;
    m.add("STATE_COLUMNS", sim::STATE_COLUMNS.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
