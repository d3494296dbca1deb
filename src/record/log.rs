//! The run log: one CSV row per vehicle per control tick with ground truth, the estimate and
//! the motor command, numbers in shortest round-trip form (ryu; so logs compare byte for byte).
//! Rows are flushed every 25 ticks and on close, so a run that fails leaves a readable log.
//!
//! Header: `tick,t,vehicle,px,py,pz,vx,vy,vz,qw,qx,qy,qz,wx,wy,wz,
//! est_px,est_py,est_pz,est_vx,est_vy,est_vz,est_qw,est_qx,est_qy,est_qz,est_health,
//! cmd1..cmd<n>,r1..r<n>,phase,cum_roll,adaptive_gain,iterations` (n = the most rotors of any
//! vehicle; absent slots empty). Optimiser solve times (wall clock, so not reproducible) go to
//! `timing.csv` beside the log: `tick,t,vehicle,solve_us`.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::messages::{ActuatorMotors, FlightPhase, SensorFrame, VehicleStateEstimate};

/// The log's column names in order (the header of `log.csv`, module docs) for `max_rotors`
/// command and speed columns: the one definition the CSV and the Python package's log
/// columns share.
pub fn columns(max_rotors: usize) -> Vec<String> {
    let mut names: Vec<String> = [
        "tick",
        "t",
        "vehicle",
        "px",
        "py",
        "pz",
        "vx",
        "vy",
        "vz",
        "qw",
        "qx",
        "qy",
        "qz",
        "wx",
        "wy",
        "wz",
        "est_px",
        "est_py",
        "est_pz",
        "est_vx",
        "est_vy",
        "est_vz",
        "est_qw",
        "est_qx",
        "est_qy",
        "est_qz",
        "est_health",
    ]
    .map(String::from)
    .to_vec();
    names.extend((1..=max_rotors).map(|i| format!("cmd{i}")));
    names.extend((1..=max_rotors).map(|i| format!("r{i}")));
    names.extend(["phase", "cum_roll", "adaptive_gain", "iterations"].map(String::from));
    names
}

/// An open run log (`log.csv`) and its `timing.csv`.
pub struct RunLog {
    out: BufWriter<File>,
    timing: Option<BufWriter<File>>,
    path: PathBuf,
    names: Vec<String>,
    rotors: usize,
    rows: u64,
}

impl RunLog {
    /// Creates the log at `path` (and its timing file beside it) for vehicles `vehicle_names`,
    /// with `max_rotors` command and speed columns; writes the headers.
    pub fn create(path: &Path, vehicle_names: &[String], max_rotors: usize) -> std::io::Result<RunLog> {
        let mut out = BufWriter::new(File::create(path)?);
        writeln!(out, "{}", columns(max_rotors).join(","))?;
        out.flush()?;
        let timing_path = timing_path(path);
        let mut timing = BufWriter::new(File::create(timing_path)?);
        writeln!(timing, "tick,t,vehicle,solve_us")?;
        Ok(RunLog {
            out,
            timing: Some(timing),
            path: path.to_path_buf(),
            names: vehicle_names.to_vec(),
            rotors: max_rotors,
            rows: 0,
        })
    }

    /// The log file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes the row of vehicle number `vehicle` for one control tick: truth from `frame`'s
    /// odometry, the estimate, the motor command and the phase (and a timing row if it carries
    /// a solve time).
    pub fn record(
        &mut self,
        vehicle: usize,
        frame: &SensorFrame,
        est: &VehicleStateEstimate,
        cmd: &ActuatorMotors,
        phase: &FlightPhase,
    ) -> std::io::Result<()> {
        let o = &frame.odometry;
        let mut buf = ryu::Buffer::new();
        let mut line = format!(
            "{},{},{}",
            frame.clock.stamp.tick,
            buf.format(frame.clock.stamp.time_ns as f64 / 1e9),
            self.names[vehicle]
        );
        let mut push = |v: f64| {
            line.push(',');
            line.push_str(buf.format(v));
        };
        for v in o
            .position_m
            .iter()
            .chain(&o.velocity_m_s)
            .chain(&o.q_wxyz)
            .chain(&o.angular_velocity_rad_s)
        {
            push(*v);
        }
        for v in est.position_m.iter().chain(&est.velocity_m_s).chain(&est.q_wxyz) {
            push(*v);
        }
        line.push_str(&format!(",{}", est.health));
        let cmds = cmd.commands();
        let count = frame.esc.map(|e| e.count as usize).unwrap_or(0);
        let speeds = frame.esc.map(|e| e.rotor_speed_rad_s);
        for i in 0..self.rotors {
            line.push(',');
            if let Some(c) = cmds.get(i) {
                line.push_str(buf.format(*c));
            }
        }
        for i in 0..self.rotors {
            line.push(',');
            if let Some(s) = speeds.filter(|_| i < count) {
                line.push_str(buf.format(s[i]));
            }
        }
        line.push_str(&format!(",{}", phase.phase));
        for v in [phase.cumulative_roll_rad, phase.adaptive_gain] {
            line.push(',');
            line.push_str(buf.format(v));
        }
        // Solve times are wall-clock figures: they go to the timing file, never into the log
        // (logs compare byte for byte between runs).
        line.push_str(&format!(",{}", phase.iterations));
        if phase.solve_time_us > 0.0 {
            if let Some(t) = self.timing.as_mut() {
                writeln!(
                    t,
                    "{},{},{},{}",
                    frame.clock.stamp.tick,
                    buf.format(frame.clock.stamp.time_ns as f64 / 1e9),
                    self.names[vehicle],
                    phase.solve_time_us
                )?;
            }
        }
        writeln!(self.out, "{line}")?;
        self.rows += 1;
        if self.rows.is_multiple_of(25 * self.names.len() as u64) {
            self.out.flush()?;
        }
        Ok(())
    }

    /// Writes out every buffered row of both files.
    pub fn flush(&mut self) -> std::io::Result<()> {
        if let Some(t) = self.timing.as_mut() {
            t.flush()?;
        }
        self.out.flush()
    }
}

impl Drop for RunLog {
    fn drop(&mut self) {
        let _ = self.flush();
    }
}

/// Where the solve times of the log at `log` go: `timing.csv` beside `log.csv`, else
/// `<stem>.timing.csv`.
pub fn timing_path(log: &Path) -> PathBuf {
    match log.file_stem().and_then(|s| s.to_str()) {
        Some("log") | None => log.with_file_name("timing.csv"),
        Some(stem) => log.with_file_name(format!("{stem}.timing.csv")),
    }
}
