//! Run records: the per-tick CSV log (ground truth, estimate, commands) and the run summary.

pub mod flip;
#[cfg(feature = "live")]
pub mod live;
pub mod log;
#[cfg(feature = "mcap")]
pub mod mcap;
#[cfg(feature = "plot")]
pub mod plot;
#[cfg(feature = "cli")]
pub mod rundir;
pub mod summary;

pub use log::RunLog;
pub use summary::{LockstepStats, RunSummary, VehicleSummary};
