//! The run directory: every `run`, `sitl` and `batch` writes `runs/<scenario>-<UTC time>/`
//! (or a directory the user names) with `summary.json`, `log.csv`, `recording.mcap` and
//! `plots/*.png`.

use std::path::{Path, PathBuf};

/// A run's output directory and the names of the files in it.
#[derive(Debug, Clone, PartialEq)]
pub struct RunDir {
    /// The directory.
    pub path: PathBuf,
}

impl RunDir {
    /// `dir` if given, else a fresh `runs/<name>-<UTC timestamp>` under the working directory.
    pub fn create(dir: Option<&Path>, name: &str) -> Result<RunDir, super::RecordError> {
        let path = match dir {
            Some(d) => d.to_path_buf(),
            None => {
                let stamp = humantime::format_rfc3339_seconds(std::time::SystemTime::now())
                    .to_string()
                    .replace(':', "");
                let base = PathBuf::from("runs").join(format!("{name}-{}", stamp.trim_end_matches('Z')));
                // Two runs in the same second get distinct directories.
                let mut p = base.clone();
                let mut k = 1;
                while p.exists() {
                    k += 1;
                    p = PathBuf::from(format!("{}-{k}", base.display()));
                }
                p
            }
        };
        std::fs::create_dir_all(&path).map_err(|e| super::RecordError::file(&path, e))?;
        Ok(RunDir { path })
    }

    /// `summary.json`: the run's figures, machine-readable.
    pub fn summary(&self) -> PathBuf {
        self.path.join("summary.json")
    }

    /// `log.csv`: one row per vehicle per control tick ([`RunLog`](super::RunLog)).
    pub fn log(&self) -> PathBuf {
        self.path.join("log.csv")
    }

    /// `recording.mcap`: every topic, for Foxglove.
    pub fn mcap(&self) -> PathBuf {
        self.path.join("recording.mcap")
    }

    /// `plots/`: the PNG plots.
    pub fn plots(&self) -> PathBuf {
        self.path.join("plots")
    }
}
