//! Run records: the per-tick CSV log (ground truth, estimate, commands) and the run summary.

pub mod cycle_times;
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

/// A record that could not be written or read, or a live view that could not start: the file
/// (or address) and the underlying error.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("{}: {source}", .path.display())]
    File {
        path: std::path::PathBuf,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The file is readable but not what it should be (a log without a vehicle column).
    #[error("{}: {reason}", .path.display())]
    Content {
        path: std::path::PathBuf,
        reason: &'static str,
    },
    #[error("foxglove live view on {address}: {source}")]
    Live {
        address: std::net::SocketAddr,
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
pub use summary::{LockstepStats, RunSummary, VehicleSummary};
