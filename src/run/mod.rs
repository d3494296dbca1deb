//! Running a world with its estimators and controllers: the world side ([`WorldRunner`]), the
//! per-vehicle components built from the world file, one-process runs ([`run_in_process`]), the
//! recorder every mode records through, and Monte-Carlo batches. The multi-process lockstep mode
//! over iceoryx2 is in [`crate::sitl`] and drives these same types.

pub mod batch;
pub mod components;
mod in_process;
mod recorder;
mod runner;

pub use in_process::{run_in_process, run_observed, run_observed_until_stopped, run_until_stopped, TickView};
pub use recorder::{every_ticks_for, LogRateError, RecordPaths, Recorder};
pub use runner::{ComponentError, LockstepError, RunError, WorldRunner, PARALLEL_VEHICLES};
