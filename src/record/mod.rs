//! Run records: the per-tick CSV log (ground truth, estimate, commands) and the run summary.

mod cycle_times;
pub mod flip;
#[cfg(feature = "live")]
pub mod live;
mod log;
#[cfg(feature = "mcap")]
pub mod mcap;
#[cfg(feature = "plot")]
pub mod plot;
#[cfg(feature = "cli")]
mod rundir;
mod summary;

pub use cycle_times::CycleTimes;
pub use log::{columns as log_columns, timing_path, RunLog};
#[cfg(feature = "cli")]
pub use rundir::RunDir;

/// A record that could not be written or read, or a live view that could not start: the file
/// (or address) and the underlying error.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// Writing or reading `path` failed (I/O, CSV, MCAP or image encoding).
    #[error("{}: {source}", .path.display())]
    File {
        /// The file concerned.
        path: std::path::PathBuf,
        /// The underlying error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The file is readable but not what it should be (a log without a vehicle column).
    #[error("{}: {reason}", .path.display())]
    Content {
        /// The file concerned.
        path: std::path::PathBuf,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The Foxglove WebSocket server could not start on `address` (already in use, not a local
    /// address…).
    #[error("foxglove live view on {address}: {source}")]
    Live {
        /// The address the server was asked to bind.
        address: std::net::SocketAddr,
        /// The underlying error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

impl RecordError {
    /// `source` while writing or reading `path`.
    pub fn file(path: &std::path::Path, source: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> Self {
        RecordError::File {
            path: path.to_path_buf(),
            source: source.into(),
        }
    }
}
pub use summary::{LockstepStats, RunSummary, VehicleSummary, VehicleTracker};
