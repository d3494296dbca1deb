//! Command-line arguments (clap), shared between subcommands.

use std::net::SocketAddr;
use std::path::PathBuf;

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::{Args, Parser, Subcommand};

use rotorsim::run::components::{ControllerKind, EstimatorKind};

#[derive(Parser)]
#[command(
    name = "rotorsim",
    version,
    about = "Deterministic multirotor simulator (rapier3d world, URDF vehicles, lockstep SITL)",
    after_help = "With no command: `rotorsim sitl worlds/default.toml`.\nExit codes: 0 success, 1 the run failed, 2 bad input (file, field, argument)."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Print less: only errors and the final report (the `world` process prints only errors;
    /// its report is what --summary writes).
    #[arg(long, short, global = true)]
    pub quiet: bool,
    /// Print more (the processes' output in SITL).
    #[arg(long, short, global = true)]
    pub verbose: bool,
}

/// Where a run's records go.
#[derive(Args, Clone, Debug, Default)]
pub struct Recording {
    /// Run directory (default: runs/<scenario>-<UTC time>) for summary.json, log.csv,
    /// recording.mcap and plots/.
    #[arg(long)]
    pub run_dir: Option<PathBuf>,
    /// Write no run directory (only what --summary / --log ask for).
    #[arg(long)]
    pub no_record: bool,
    /// Skip the PNG plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Also write the summary JSON here.
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// Also write the per-tick CSV log here.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Write log.csv and the MCAP file at this rate, Hz (it must divide the control rate; the
    /// last tick is always written; the summary still sees every tick). Default: every tick
    /// (an hour at 250 Hz: ~0.6 GB of log, ~0.9 GB of MCAP).
    #[arg(long, value_parser = log_rate, allow_negative_numbers = true)]
    pub log_rate: Option<f64>,
}

#[derive(Args, Clone, Debug, Default)]
pub struct Live {
    /// Serve a Foxglove live view (WebSocket, default 127.0.0.1:8765: Foxglove's "Open
    /// connection"); paces `sitl`/`world` to real time unless --speed says otherwise
    /// (under `ardupilot`, ArduPilot's own --speedup paces the run).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = rotorsim::record::live::DEFAULT_ADDRESS)]
    pub foxglove: Option<SocketAddr>,
}

impl Live {
    /// The pacing to run at: as asked, else real time when a viewer is served.
    pub fn speed(&self, pacing: &Pacing) -> Option<f64> {
        pacing.speed().or(self.foxglove.map(|_| 1.0))
    }
}

/// Processes of your own watching a SITL run (docs/messages.md, "Observers").
#[derive(Args, Clone, Debug, Default)]
pub struct Observers {
    /// Hold tick 0 until N observers have joined (subscribers of a vehicle's `clock` beyond
    /// its estimator and controller); they may start before or after the run.
    #[arg(long, default_value_t = 0, value_parser = observer_count)]
    pub observers: usize,
    /// The observers are lossless: each acknowledges every tick on `_world/observer_ack` and
    /// the world waits for them as for a controller.
    #[arg(long, requires = "observers")]
    pub lossless: bool,
}

#[derive(Args, Clone, Debug, Default)]
pub struct Pacing {
    /// Pace to wall clock, like Gazebo.
    #[arg(long, conflicts_with = "speed")]
    pub realtime: bool,
    /// Pace to N times real time.
    #[arg(long, value_parser = speed_factor, allow_negative_numbers = true)]
    pub speed: Option<f64>,
}

impl Pacing {
    pub fn speed(&self) -> Option<f64> {
        if self.realtime {
            Some(1.0)
        } else {
            self.speed
        }
    }
}

#[derive(Args, Clone, Debug)]
pub struct Components {
    #[arg(long, value_parser = estimator_kind(), default_value = "ekf")]
    pub estimator: EstimatorKind,
    #[arg(long, value_parser = controller_kind(), default_value = "mission")]
    pub controller: ControllerKind,
}

impl Default for Components {
    fn default() -> Self {
        Components {
            estimator: EstimatorKind::Ekf,
            controller: ControllerKind::Mission,
        }
    }
}

#[derive(Subcommand)]
pub enum Command {
    /// Lockstep SITL: world, estimator and controller as separate processes over iceoryx2.
    Sitl {
        #[arg(default_value = "worlds/default.toml")]
        world: PathBuf,
        #[command(flatten)]
        components: Components,
        /// Instance id (isolates parallel runs); default: a fresh one.
        #[arg(long)]
        instance: Option<String>,
        #[command(flatten)]
        recording: Recording,
        #[command(flatten)]
        pacing: Pacing,
        #[command(flatten)]
        live: Live,
        /// Do not pin the processes to one CPU.
        #[arg(long)]
        no_pin: bool,
        #[command(flatten)]
        observers: Observers,
    },
    /// World, estimator and controller in one process (same messages and results as `sitl`).
    Run {
        #[arg(default_value = "worlds/default.toml")]
        world: PathBuf,
        #[command(flatten)]
        components: Components,
        #[command(flatten)]
        recording: Recording,
    },
    /// The world process of a SITL run (started by `sitl`, or by hand with the same --instance).
    /// Start it before its estimator and controller processes: it creates the instance's
    /// services and waits for them.
    World {
        world: PathBuf,
        /// Instance id shared with the estimator and controller processes (isolates runs).
        #[arg(long)]
        instance: Option<String>,
        /// Write the summary JSON here.
        #[arg(long)]
        summary: Option<PathBuf>,
        /// Write the per-tick CSV log here.
        #[arg(long)]
        log: Option<PathBuf>,
        /// Write the MCAP recording here.
        #[arg(long)]
        mcap: Option<PathBuf>,
        /// Write the log and the MCAP file every N control ticks (and the last one).
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
        log_every: u64,
        /// Started by `sitl`, which judges the run from the summary itself (so that `sitl`
        /// fails a run with the same line as `run`).
        #[arg(long, hide = true)]
        supervised: bool,
        #[command(flatten)]
        pacing: Pacing,
        #[command(flatten)]
        live: Live,
        /// Pin this process to CPU N.
        #[arg(long, value_parser = cpu_index)]
        pin_cpu: Option<usize>,
        #[command(flatten)]
        observers: Observers,
    },
    /// An estimator process: sensors in, VehicleStateEstimate out (start the world first).
    Estimator {
        world: PathBuf,
        /// Vehicle name (default: the first).
        #[arg(long)]
        vehicle: Option<String>,
        #[arg(long, value_parser = estimator_kind(), default_value = "ekf")]
        estimator: EstimatorKind,
        /// Instance id of the world process to join.
        #[arg(long)]
        instance: Option<String>,
        /// Pin this process to CPU N.
        #[arg(long, value_parser = cpu_index)]
        pin_cpu: Option<usize>,
    },
    /// A controller process: VehicleStateEstimate in, ActuatorMotors out (start the world first).
    Controller {
        world: PathBuf,
        /// Vehicle name (default: the first).
        #[arg(long)]
        vehicle: Option<String>,
        #[arg(long, value_parser = controller_kind(), default_value = "mission")]
        controller: ControllerKind,
        /// Instance id of the world process to join.
        #[arg(long)]
        instance: Option<String>,
        /// Pin this process to CPU N.
        #[arg(long, value_parser = cpu_index)]
        pin_cpu: Option<usize>,
    },
    /// Monte-Carlo flips with model mismatch, noise seeds and a gust, per controller, in parallel;
    /// `--suite` runs the standard conditions for the world's vehicle and the x500 in one table.
    Batch {
        #[arg(default_value = "worlds/default.toml")]
        world: PathBuf,
        /// Runs per controller.
        #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..=MAX_RUNS))]
        runs: u64,
        /// Seed of the variations.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Controllers flown on the same variations.
        #[arg(long, value_parser = controller_kind(), value_delimiter = ',', default_values_t = [ControllerKind::Mission, ControllerKind::Clover])]
        controllers: Vec<ControllerKind>,
        #[arg(long, value_parser = estimator_kind(), default_value = "ekf")]
        estimator: EstimatorKind,
        /// A standard condition: default (±10 % mismatch, 2 m/s gust), gust-4, gust-6 (deviation
        /// limit 0.25 m), mismatch-20; the options below change it.
        #[arg(long, conflicts_with = "suite")]
        condition: Option<String>,
        /// The condition's name in batch.json (default: the standard one's, `-custom` if changed).
        #[arg(long, conflicts_with = "suite")]
        name: Option<String>,
        /// Mass / inertia / kf mismatch half-width in [0, 0.5) (0.1 = ±10 %; default: the condition's).
        #[arg(long, value_parser = mismatch_fraction, allow_negative_numbers = true, conflicts_with = "suite")]
        mismatch: Option<f64>,
        /// Peak gust, m/s (0 for none; default: the condition's).
        #[arg(long, value_parser = gust_speed, allow_negative_numbers = true, conflicts_with = "suite")]
        gust: Option<f64>,
        /// Steady wind added to the world's, m/s: X,Y,Z (world ENU).
        #[arg(long, value_parser = wind_vector, allow_negative_numbers = true, conflicts_with = "suite")]
        wind: Option<[f64; 3]>,
        /// Fly this URDF in place of the world's vehicle (its physics and the controller's model).
        #[arg(long, conflicts_with = "suite")]
        vehicle: Option<PathBuf>,
        /// Run the standard suite: every standard condition for the world's vehicle and for
        /// x500.urdf beside its model, iLQR and Clover side by side, one table (+ suite.json).
        #[arg(long)]
        suite: bool,
        /// Parallel runs (default: the number of CPUs).
        #[arg(long, value_parser = job_count)]
        jobs: Option<usize>,
        /// Where to write batch.json (default: runs/<scenario>-batch-<UTC time>).
        #[arg(long)]
        run_dir: Option<PathBuf>,
        /// Also write every run's log (log.csv columns) to <run dir>/runs/<controller>-<run>.csv.
        #[arg(long)]
        logs: bool,
    },
    /// Render the PNG plots of a run directory.
    Plot { run_dir: PathBuf },
    /// Validate a URDF model or a world file and print its summary.
    Check {
        /// A `.urdf` vehicle or a `.toml` world.
        file: PathBuf,
    },
    /// Open-loop playback of rotor speed commands from a CSV file.
    Replay {
        world: PathBuf,
        /// Input CSV `t,w1,...,wn` (s, rad/s; zero-order hold).
        #[arg(long)]
        commands: PathBuf,
        /// Output CSV, one row per physics step.
        #[arg(long)]
        out: PathBuf,
        /// Vehicle name (default: the first).
        #[arg(long)]
        vehicle: Option<String>,
        /// Simulated seconds (default: the world's duration).
        #[arg(long, value_parser = simulated_seconds, allow_negative_numbers = true)]
        duration: Option<f64>,
    },
    /// Simulate a world open loop (rotors held at their initial speeds) and print what happened.
    Simulate {
        #[arg(default_value = "worlds/default.toml")]
        world: PathBuf,
    },
    /// Print the byte layout of every message (the reference in docs/messages.md).
    Messages,
    /// Be ArduPilot SITL's physics: serve its JSON interface so ArduCopter flies the world's
    /// vehicle in lockstep (docs/ardupilot.md).
    Ardupilot {
        world: PathBuf,
        /// UDP address to listen on (default: the vehicle's `[vehicles.autopilot] bind`, else
        /// 127.0.0.1:9002, where ArduPilot's JSON backend sends).
        #[arg(long)]
        bind: Option<SocketAddr>,
        /// Stop when ArduPilot has sent nothing for this many seconds (wall time) after it
        /// started sending.
        #[arg(long, default_value_t = 10.0, value_parser = link_timeout, allow_negative_numbers = true)]
        timeout: f64,
        /// Vehicle ArduPilot flies (default: the first).
        #[arg(long)]
        vehicle: Option<String>,
        /// Stop after this many simulated seconds (default: only when ArduPilot goes away or on
        /// Ctrl-C; the world's scenario duration does not apply).
        #[arg(long, value_parser = simulated_seconds, allow_negative_numbers = true)]
        duration: Option<f64>,
        /// Print the ArduCopter parameter file estimated for the vehicle and exit.
        #[arg(long)]
        print_params: bool,
        #[command(flatten)]
        recording: Recording,
        #[command(flatten)]
        live: Live,
    },
    /// Be PX4 SITL's simulator: accept PX4's MAVLink connection (TCP 4560 + instance) and fly
    /// the world's vehicle in lockstep (docs/px4.md).
    Px4 {
        world: PathBuf,
        /// TCP address to listen on (default 127.0.0.1:4560 + instance, where PX4's
        /// simulator_mavlink connects).
        #[arg(long)]
        bind: Option<SocketAddr>,
        /// PX4 instance (`px4 -i N`): port 4560 + N, PX4 system id N + 1, vehicle N of the
        /// world unless --vehicle names one.
        #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=254))]
        instance: u32,
        /// Vehicle PX4 flies (default: vehicle number --instance).
        #[arg(long)]
        vehicle: Option<String>,
        /// Wall seconds allowed for PX4's first message, for each lockstep answer, and for PX4
        /// to reconnect after it has gone.
        #[arg(long, default_value_t = 10.0, value_parser = link_timeout, allow_negative_numbers = true)]
        timeout: f64,
        /// Stop after this many simulated seconds (default: only when PX4 goes away or on
        /// Ctrl-C; the world's scenario duration does not apply).
        #[arg(long, value_parser = simulated_seconds, allow_negative_numbers = true)]
        duration: Option<f64>,
        /// Print the PX4 parameter file (px4-rc.params) for the vehicle and exit.
        #[arg(long)]
        print_params: bool,
        #[command(flatten)]
        recording: Recording,
        #[command(flatten)]
        live: Live,
    },
}

/// Most runs a batch takes (its table and JSON hold every run).
const MAX_RUNS: u64 = 1_000_000;

/// A finite number in (0, max], or a message saying what `what` must be.
fn positive_up_to(s: &str, max: f64, what: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= max => Ok(v),
        _ => Err(format!("{what} must be a number in (0, {max}]")),
    }
}

/// `--log-rate`: a positive rate, Hz (checked against the world's control rate later).
fn log_rate(s: &str) -> Result<f64, String> {
    positive_up_to(s, 1e9, "the log rate (Hz)")
}

/// `--speed`: a factor of real time.
fn speed_factor(s: &str) -> Result<f64, String> {
    positive_up_to(s, 1e6, "the factor of real time")
}

/// `--timeout` of the ArduPilot link: seconds, at most a day.
fn link_timeout(s: &str) -> Result<f64, String> {
    positive_up_to(s, 86_400.0, "the timeout (seconds)")
}

/// `--duration`: simulated seconds, at most a day (as a world's `scenario.duration`).
fn simulated_seconds(s: &str) -> Result<f64, String> {
    positive_up_to(s, 86_400.0, "the duration (simulated seconds)")
}

/// `--mismatch`: a half-width in [0, 0.5) (a model at −50 % mass or kf is no longer the vehicle).
fn mismatch_fraction(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if (0.0..rotorsim::run::batch::MAX_MISMATCH).contains(&v) => Ok(v),
        _ => Err("the mismatch half-width must be a number in [0, 0.5)".into()),
    }
}

/// `--gust`: a peak speed in [0, 50] m/s.
fn gust_speed(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if (0.0..=rotorsim::run::batch::MAX_GUST_M_S).contains(&v) => Ok(v),
        _ => Err("the gust must be a speed in [0, 50] m/s".into()),
    }
}

/// `--wind X,Y,Z`: three components, m/s, each in [−30, 30].
fn wind_vector(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<Option<f64>> = s
        .split(',')
        .map(|p| {
            let max = rotorsim::run::batch::MAX_WIND_M_S;
            p.trim().parse::<f64>().ok().filter(|v| (-max..=max).contains(v))
        })
        .collect();
    match parts.as_slice() {
        [Some(x), Some(y), Some(z)] => Ok([*x, *y, *z]),
        _ => Err("the wind must be X,Y,Z: three speeds in [-30, 30] m/s".into()),
    }
}

/// `--jobs`: at least one parallel run.
fn job_count(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if (1..=1024).contains(&n) => Ok(n),
        _ => Err("the number of parallel runs must be in 1..=1024".into()),
    }
}

/// `--observers`: at most what the instance's services are sized for.
fn observer_count(s: &str) -> Result<usize, String> {
    let max = rotorsim::transport::ipc::MAX_OBSERVERS;
    match s.parse::<usize>() {
        Ok(n) if n <= max => Ok(n),
        _ => Err(format!(
            "at most {max} observers (the services' subscriber slots beyond the estimator and controller)"
        )),
    }
}

/// `--pin-cpu`: an index the kernel's CPU sets can hold.
fn cpu_index(s: &str) -> Result<usize, String> {
    let max = libc::CPU_SETSIZE as usize;
    match s.parse::<usize>() {
        Ok(c) if c < max => Ok(c),
        _ => Err(format!("a CPU index below {max}")),
    }
}

/// A parser for one of a library kind's names, listing each with its description in `--help`.
fn kind_parser<K: Copy + Send + Sync + 'static>(
    all: &'static [K],
    name: fn(K) -> &'static str,
    description: fn(K) -> &'static str,
) -> impl TypedValueParser<Value = K> {
    PossibleValuesParser::new(all.iter().map(|&k| PossibleValue::new(name(k)).help(description(k)))).map(move |s| {
        *all.iter()
            .find(|&&k| name(k) == s)
            .expect("clap only passes listed names")
    })
}

fn estimator_kind() -> impl TypedValueParser<Value = EstimatorKind> {
    kind_parser(EstimatorKind::ALL, EstimatorKind::name, EstimatorKind::description)
}

fn controller_kind() -> impl TypedValueParser<Value = ControllerKind> {
    kind_parser(ControllerKind::ALL, ControllerKind::name, ControllerKind::description)
}
