//! Run records: the per-tick CSV log (ground truth, estimate, commands) and the run summary.

pub mod flip;
pub mod live;
pub mod log;
pub mod mcap;
pub mod plot;
pub mod rundir;
pub mod summary;

pub use log::RunLog;
pub use summary::{LockstepStats, RunSummary, VehicleSummary};
