//! Open-loop playback: rotor speed commands from a CSV file drive one vehicle of a world and
//! every physics step's state goes to a CSV file — for system identification and for comparing
//! with other simulators.
//!
//! Input header `t,w1,...,wn`: time (s) and rotor speed commands (rad/s) in motor order, times
//! non-decreasing, each row held (zero-order hold) from the first physics step at or after its
//! `t` until the next row. Before the first row the world's initial rotor speeds are commanded.
//! Speeds must not be negative; above a rotor's ω_max they saturate there, as an ESC would.
//!
//! Output header `t,px,py,pz,vx,vy,vz,qw,qx,qy,qz,wx,wy,wz,r1,...,rn`: one row at t = 0 and one
//! after every step; base link position and velocity in world ENU, attitude quaternion
//! body → world (w, x, y, z), body rates FLU, actual rotor speeds (rad/s). Numbers are written
//! in Rust's shortest round-trip form, so the file is exact.

use std::io::Write;
use std::path::Path;

use thiserror::Error;

use crate::sim::{Sim, SimError, StepOutcome};
use crate::time::step_at_or_after;

/// Why a replay failed.
#[derive(Debug, Error)]
pub enum ReplayError {
    /// The command file could not be read.
    #[error("{file}: cannot read: {source}")]
    Read {
        /// The command file.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The command file is not a valid command CSV.
    #[error("{file}:{line}: {message}")]
    Format {
        /// The command file.
        file: String,
        /// 1-based line of the offending row (1: the header; 0 if unknown).
        line: u64,
        /// What is wrong with it.
        message: String,
    },
    /// The state file could not be written.
    #[error("{file}: cannot write: {source}")]
    Write {
        /// The output file.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The simulation refused a step.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The state became non-finite.
    #[error("the simulation diverged (non-finite state) at t = {t} s; rows up to there were written")]
    Diverged {
        /// Simulated time of the divergence, s.
        t: f64,
    },
}

/// One command row: from `tick` on, hold `speeds`.
#[derive(Debug, Clone, PartialEq)]
pub struct CommandRow {
    /// First physics step the row applies at (the first at or after its `t`).
    pub tick: u64,
    /// Rotor speed commands in motor order, rad/s (not negative).
    pub speeds: Vec<f64>,
}

/// Reads a command CSV for a vehicle with `rotors` rotors and physics step `dt_ns`.
pub fn read_commands(path: &Path, rotors: usize, dt_ns: u64) -> Result<Vec<CommandRow>, ReplayError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| ReplayError::Read {
        file: file.clone(),
        source,
    })?;
    parse_commands(&text, &file, rotors, dt_ns)
}

/// Parses command CSV `text` (named `file` in errors) as [`read_commands`] does.
pub fn parse_commands(text: &str, file: &str, rotors: usize, dt_ns: u64) -> Result<Vec<CommandRow>, ReplayError> {
    let err = |line: u64, message: String| ReplayError::Format {
        file: file.to_string(),
        line,
        message,
    };
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| err(1, e.to_string()))?.clone();
    let expected: Vec<String> = std::iter::once("t".to_string())
        .chain((1..=rotors).map(|i| format!("w{i}")))
        .collect();
    if header.iter().collect::<Vec<_>>() != expected.iter().map(String::as_str).collect::<Vec<_>>() {
        return Err(err(
            1,
            format!(
                "header must be `{}` (the vehicle has {rotors} rotors), found `{}`",
                expected.join(","),
                header.iter().collect::<Vec<_>>().join(",")
            ),
        ));
    }
    let mut rows = Vec::new();
    let mut last_t = f64::NEG_INFINITY;
    for record in reader.records() {
        let record = record.map_err(|e| err(e.position().map(|p| p.line()).unwrap_or(0), e.to_string()))?;
        let line = record.position().map(|p| p.line()).unwrap_or(0);
        let mut values = Vec::with_capacity(record.len());
        for (col, field) in record.iter().enumerate() {
            let v: f64 = field
                .parse()
                .map_err(|_| err(line, format!("column {}: {field:?} is not a number", expected[col])))?;
            if !v.is_finite() {
                return Err(err(line, format!("column {}: {field:?} is not finite", expected[col])));
            }
            values.push(v);
        }
        if let Some((col, v)) = values.iter().enumerate().skip(1).find(|(_, v)| **v < 0.0) {
            return Err(err(
                line,
                format!("column {}: {v} rad/s: rotor speeds are not negative", expected[col]),
            ));
        }
        let t = values[0];
        if t < 0.0 || t < last_t {
            return Err(err(
                line,
                format!("t = {t}: times must be non-negative and non-decreasing"),
            ));
        }
        last_t = t;
        rows.push(CommandRow {
            tick: step_at_or_after(dt_ns, t),
            speeds: values[1..].to_vec(),
        });
    }
    Ok(rows)
}

/// Runs `steps` physics steps of `sim`, commanding `vehicle` from `rows`, writing the state
/// CSV to `out`. Returns the number of rows written after the header.
pub fn replay(
    sim: &mut Sim,
    vehicle: usize,
    rows: &[CommandRow],
    steps: u64,
    out: &mut dyn Write,
) -> Result<u64, ReplayError> {
    let n = sim
        .vehicle(vehicle)
        .ok_or(SimError::NoVehicle(vehicle))?
        .rotor_speeds()
        .len();
    let io = |source| ReplayError::Write {
        file: "output".into(),
        source,
    };
    let mut header = String::from("t,px,py,pz,vx,vy,vz,qw,qx,qy,qz,wx,wy,wz");
    for i in 1..=n {
        header.push_str(&format!(",r{i}"));
    }
    writeln!(out, "{header}").map_err(io)?;
    write_row(sim, vehicle, out).map_err(io)?;
    let mut written = 1;
    let mut next = 0;
    for _ in 0..steps {
        while next < rows.len() && rows[next].tick <= sim.tick() {
            sim.set_motor_commands(vehicle, &rows[next].speeds)?;
            next += 1;
        }
        let outcome = sim.step();
        write_row(sim, vehicle, out).map_err(io)?;
        written += 1;
        if let StepOutcome::Diverged { .. } = outcome {
            out.flush().map_err(io)?;
            return Err(ReplayError::Diverged { t: sim.time_s() });
        }
    }
    out.flush().map_err(io)?;
    Ok(written)
}

fn write_row(sim: &Sim, vehicle: usize, out: &mut dyn Write) -> std::io::Result<()> {
    let vr = sim.vehicle(vehicle).expect("checked by replay");
    let s = vr.state();
    let (p, v, q, w) = (s.position_w, s.velocity_w, s.q_wb, s.omega_b);
    write!(
        out,
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        sim.time_s(),
        p.x,
        p.y,
        p.z,
        v.x,
        v.y,
        v.z,
        q.w,
        q.i,
        q.j,
        q.k,
        w.x,
        w.y,
        w.z
    )?;
    for r in vr.rotor_speeds() {
        write!(out, ",{r}")?;
    }
    writeln!(out)
}

/// Replays a command file into an output file (the `rotorsim replay` command).
pub fn replay_files(
    sim: &mut Sim,
    vehicle: usize,
    commands: &Path,
    out_path: &Path,
    steps: u64,
) -> Result<u64, ReplayError> {
    let rotors = sim
        .vehicle(vehicle)
        .ok_or(SimError::NoVehicle(vehicle))?
        .rotor_speeds()
        .len();
    let rows = read_commands(commands, rotors, sim.world().dt_ns())?;
    let file = std::fs::File::create(out_path).map_err(|source| ReplayError::Write {
        file: out_path.display().to_string(),
        source,
    })?;
    let mut w = std::io::BufWriter::new(file);
    replay(sim, vehicle, &rows, steps, &mut w).map_err(|e| match e {
        ReplayError::Write { source, .. } => ReplayError::Write {
            file: out_path.display().to_string(),
            source,
        },
        other => other,
    })
}
