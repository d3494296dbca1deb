//! Shared by the examples: paths into the repository, the phase timeline, one-line errors.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use rotorsim::messages::phase_ids;

/// A file of this repository (worlds/, models/), wherever the example is run from.
pub fn repo(relative: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(relative)
}

/// Runs an example body: its error, or a failed claim, becomes one line and exit code 1.
pub fn main_with(body: impl FnOnce() -> Result<(), String>) -> ExitCode {
    match body() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The flight phases a controller went through, with the time each began.
#[derive(Default)]
pub struct Timeline {
    pub entries: Vec<(f64, u32, u32)>,
}

impl Timeline {
    /// Notes the phase (and waypoint index) at time `t`, s.
    pub fn observe(&mut self, t: f64, phase: u32, waypoint: u32) {
        if self.entries.last().map(|&(_, p, w)| (p, w)) != Some((phase, waypoint)) {
            self.entries.push((t, phase, waypoint));
        }
    }

    pub fn reached(&self, phase: u32) -> Option<f64> {
        self.entries.iter().find(|e| e.1 == phase).map(|e| e.0)
    }

    pub fn print(&self) {
        let line: Vec<String> = self
            .entries
            .iter()
            .map(|&(t, p, w)| {
                if p == phase_ids::WAYPOINT {
                    format!("{t:.2} s waypoint {w}")
                } else {
                    format!("{t:.2} s {}", phase_ids::name(p))
                }
            })
            .collect();
        println!("phases: {}", line.join(" → "));
    }
}

/// Seconds of a frame's tick.
pub fn seconds(frame: &rotorsim::messages::SensorFrame) -> f64 {
    frame.clock.stamp.time_ns as f64 * 1e-9
}
