//! Python exceptions for the library's errors, with the CLI's one-line messages.

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::PyErr;

create_exception!(
    _rotorsim,
    WorldError,
    PyValueError,
    "A world or vehicle (URDF) that cannot be loaded, built or simulated; the message is the CLI's one line (file:line: field: why)."
);
create_exception!(
    _rotorsim,
    RunError,
    PyRuntimeError,
    "A run that failed (divergence, a component that cannot fly the vehicle, a record that cannot be written)."
);

/// A world that cannot be loaded or built.
pub fn world(e: rotorsim::world::WorldError) -> PyErr {
    WorldError::new_err(e.to_string())
}

/// A world whose simulation cannot be built, named by its source as the CLI does.
pub fn sim_build(world: &rotorsim::world::WorldModel, e: rotorsim::sim::SimError) -> PyErr {
    WorldError::new_err(format!("{}: {e}", world.source().display()))
}

/// A call refused by the simulation (unknown vehicle, wrong command count, NaN): bad input.
pub fn refused(e: rotorsim::sim::SimError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A run error: bad input (world, components) is a WorldError or ValueError, the rest RunError.
pub fn run(e: rotorsim::run::RunError) -> PyErr {
    use rotorsim::run::RunError as E;
    match e {
        E::World(w) => world(w),
        E::Sim(s) => match s {
            rotorsim::sim::SimError::NoVehicle(_)
            | rotorsim::sim::SimError::NoRotor { .. }
            | rotorsim::sim::SimError::CommandCount { .. }
            | rotorsim::sim::SimError::CommandNotFinite { .. }
            | rotorsim::sim::SimError::NotFinite { .. } => refused(s),
            other => WorldError::new_err(other.to_string()),
        },
        e @ (E::Sensors { .. } | E::Mismatch { .. } | E::ComponentCount { .. }) => PyValueError::new_err(e.to_string()),
        other => RunError::new_err(other.to_string()),
    }
}

/// A bad argument.
pub fn value(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}
