//! The subcommands: thin over the library, turning errors into one line and an exit code.

use std::path::{Path, PathBuf};

use rotorsim::math::STANDARD_GRAVITY;
use rotorsim::model::load_vehicle;
use rotorsim::record::RunDir;
use rotorsim::record::RunSummary;
use rotorsim::run::components::{ControllerKind, EstimatorKind};
use rotorsim::run::RecordPaths;
use rotorsim::sim::{Sim, StepOutcome};
use rotorsim::sitl::processes;
use rotorsim::sitl::{SitlError, SitlOptions};
use rotorsim::summary::{vehicle_summary, world_summary};
use rotorsim::transport::Instance;
use rotorsim::world::WorldModel;

use super::args::{Components, Live, Observers, Pacing, Recording};

/// Why a command failed: bad input (exit 2) or a failed run (exit 1).
pub enum Failure {
    BadInput(String),
    Run(String),
}

pub type Outcome = Result<(), Failure>;

/// Output verbosity.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Verbosity {
    Quiet,
    Normal,
    Verbose,
}

/// Loads a world and builds it once, so that mistakes which only show when the shapes are placed
/// (a vehicle inside a wall) are reported against the file before any process starts.
pub(super) fn load_world(path: &Path) -> Result<WorldModel, Failure> {
    let w = load_world_unbuilt(path)?;
    Sim::new(w.clone()).map_err(|e| Failure::BadInput(format!("{}: {e}", path.display())))?;
    Ok(w)
}

/// Loads a world without building it: for the estimator and controller processes, whose world
/// process builds (and checks) it.
fn load_world_unbuilt(path: &Path) -> Result<WorldModel, Failure> {
    WorldModel::load(path).map_err(|e| Failure::BadInput(e.to_string()))
}

/// Refuses a controller that cannot fly one of the vehicles, before anything runs.
fn check_controller(path: &Path, w: &WorldModel, kind: ControllerKind, vehicles: std::ops::Range<usize>) -> Outcome {
    for v in vehicles {
        rotorsim::run::components::check_controller(kind, w, v)
            .map_err(|e| Failure::BadInput(format!("{}: {e}", path.display())))?;
    }
    Ok(())
}

pub fn check(file: &Path) -> Outcome {
    let ext = file.extension().and_then(|e| e.to_str()).unwrap_or("");
    match ext {
        _ if ext == "urdf" || rotorsim::model::is_sdf(file) => {
            let m = load_vehicle(file).map_err(|e| Failure::BadInput(e.to_string()))?;
            print!("{}", vehicle_summary(&m, STANDARD_GRAVITY));
        }
        "toml" => {
            let w = load_world(file)?;
            print!("{}", world_summary(&w));
            check_flips(file, &w)?;
        }
        _ => {
            return Err(Failure::BadInput(format!(
                "{}: expected a .urdf or .sdf model, a Gazebo model directory or a .toml world file",
                file.display()
            )))
        }
    }
    println!("ok");
    Ok(())
}

/// Plans each vehicle's mission flip as `run` and `sitl` will (the iLQR controller's nominal
/// plan from hover), so that a flip its planner refuses — a geometry it does not support, a
/// vehicle too weak — is reported by `check` with the same line, not only when the run starts.
fn check_flips(file: &Path, w: &WorldModel) -> Outcome {
    for (i, v) in w.vehicles().iter().enumerate() {
        let Some(flip) = &v.mission.flip else { continue };
        match rotorsim::run::components::make_controller(ControllerKind::Mission, w, i) {
            Ok(_) => println!(
                "  vehicle {:?} flip: the iLQR planner accepts a {} s roll ({} rotors)",
                v.name,
                flip.duration_s,
                v.nominal.rotors.len()
            ),
            Err(e) => {
                return Err(Failure::BadInput(format!(
                    "{}: vehicles[{i}].mission.flip: {e} (`run` and `sitl` refuse it too: remove [vehicles.mission.flip] or fly `--controller hold`)",
                    file.display()
                )))
            }
        }
    }
    Ok(())
}

pub fn replay(world: &Path, commands: &Path, out: &Path, vehicle: Option<&str>, duration: Option<f64>) -> Outcome {
    let w = load_world(world)?;
    let index = match vehicle {
        Some(name) => w
            .vehicle_index(name)
            .ok_or_else(|| Failure::BadInput(format!("{}: no vehicle named {name:?}", world.display())))?,
        None => 0,
    };
    // The parser holds --duration to (0, 86400] s.
    let steps = duration.map_or(w.duration_ticks(), |d| rotorsim::time::step_at_or_after(w.dt_ns(), d));
    check_output_file(out, "--out")?;
    let mut sim = Sim::new(w).map_err(|e| Failure::BadInput(e.to_string()))?;
    let rows = rotorsim::replay::replay_files(&mut sim, index, commands, out, steps).map_err(|e| match e {
        rotorsim::replay::ReplayError::Diverged { .. } | rotorsim::replay::ReplayError::Write { .. } => {
            Failure::Run(e.to_string())
        }
        other => Failure::BadInput(other.to_string()),
    })?;
    println!("wrote {rows} rows ({} s) to {}", sim.time_s(), out.display());
    Ok(())
}

pub fn simulate(world: &Path) -> Outcome {
    let w = load_world(world)?;
    let mut sim = Sim::new(w).map_err(|e| Failure::BadInput(e.to_string()))?;
    println!(
        "simulating {} for {} s open loop (rotors held at their initial commands)",
        world.display(),
        sim.world().duration_s()
    );
    let start = std::time::Instant::now();
    let mut contacts = Vec::new();
    while !sim.finished() {
        if let StepOutcome::Diverged { vehicle } = sim.step() {
            return Err(Failure::Run(format!(
                "vehicle {} diverged at t = {} s",
                sim.world().vehicles()[vehicle].name,
                sim.time_s()
            )));
        }
        contacts.extend(sim.contact_events().iter().cloned());
    }
    let wall = start.elapsed().as_secs_f64();
    for vehicle in sim.vehicles() {
        let (v, s) = (vehicle.spec(), vehicle.state());
        let (r, p, y) = s.q_wb.euler_angles();
        println!(
            "{}: position [{:.4}, {:.4}, {:.4}] m, velocity [{:.4}, {:.4}, {:.4}] m/s, rpy [{:.2}, {:.2}, {:.2}] deg",
            v.name,
            s.position_w.x,
            s.position_w.y,
            s.position_w.z,
            s.velocity_w.x,
            s.velocity_w.y,
            s.velocity_w.z,
            r.to_degrees(),
            p.to_degrees(),
            y.to_degrees()
        );
    }
    for c in contacts.iter().take(10) {
        let t = rotorsim::time::tick_seconds(sim.world().dt_ns(), c.tick + 1);
        println!(
            "contact: t = {t:.3} s {} hit {} with impulse {:.4} N s",
            sim.body_name(rotorsim::sim::Body::Vehicle(c.vehicle)),
            sim.body_name(c.other),
            c.impulse
        );
    }
    println!(
        "{} steps in {:.3} s wall: {:.2} us/step, {:.0}x real time",
        sim.tick(),
        wall,
        wall * 1e6 / sim.tick() as f64,
        sim.time_s() / wall
    );
    Ok(())
}

pub fn print_summary(s: &RunSummary) {
    print!("{s}");
}

/// Refuses an output file that cannot be written before the run rather than after it: a
/// directory, or a file in a directory that does not exist.
fn check_output_file(path: &Path, flag: &str) -> Result<(), Failure> {
    let bad = |why: String| Err(Failure::BadInput(format!("{flag} {}: {why}", path.display())));
    if path.is_dir() {
        return bad("is a directory, not a file".into());
    }
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !parent.is_dir() {
        return bad(format!("directory {} does not exist", parent.display()));
    }
    Ok(())
}

/// The run directory: one the user named that cannot be made is their input's fault.
fn create_run_dir(asked: Option<&Path>, scenario: &str) -> Result<RunDir, Failure> {
    RunDir::create(asked, scenario).map_err(|e| {
        let why = match &e {
            rotorsim::record::RecordError::File { path, source } => {
                format!("{}: cannot create the run directory: {source}", path.display())
            }
            other => other.to_string(),
        };
        match asked {
            Some(_) => Failure::BadInput(format!("--run-dir {why}")),
            None => Failure::Run(why),
        }
    })
}

/// The run directory (if recording) and the record paths for it.
pub(super) fn recording_paths(
    rec: &Recording,
    scenario: &str,
) -> Result<(Option<RunDir>, RecordPaths, Option<PathBuf>), Failure> {
    // The run directory first: --log and --summary may point into it.
    let dir = if rec.no_record {
        None
    } else {
        Some(create_run_dir(rec.run_dir.as_deref(), scenario)?)
    };
    let checked = [(&rec.summary, "--summary"), (&rec.log, "--log")]
        .into_iter()
        .try_for_each(|(p, flag)| p.as_deref().map_or(Ok(()), |p| check_output_file(p, flag)));
    if let Err(e) = checked {
        if let Some(d) = &dir {
            let _ = std::fs::remove_dir(&d.path); // only if still empty
        }
        return Err(e);
    }
    let Some(dir) = dir else {
        return Ok((
            None,
            RecordPaths {
                log: rec.log.clone(),
                ..Default::default()
            },
            rec.summary.clone(),
        ));
    };
    let paths = RecordPaths {
        log: Some(rec.log.clone().unwrap_or_else(|| dir.log())),
        mcap: Some(dir.mcap()),
        ..Default::default()
    };
    let summary = Some(dir.summary());
    Ok((Some(dir), paths, summary))
}

pub(super) fn finish_records(s: &RunSummary, dir: Option<&RunDir>, rec: &Recording, verbosity: Verbosity) -> Outcome {
    if let Some(p) = &rec.summary {
        s.write(p).map_err(|e| Failure::Run(format!("{}: {e}", p.display())))?;
    }
    if let Some(d) = dir {
        s.write(&d.summary())
            .map_err(|e| Failure::Run(format!("{}: {e}", d.summary().display())))?;
        if let Some(log) = &rec.log {
            // The log went where the user asked; the plots read it from there.
            let _ = std::fs::copy(log, d.log());
        }
        if !rec.no_plots {
            let made = rotorsim::record::plot::plot_run(&d.path).map_err(|e| Failure::Run(format!("plots: {e}")))?;
            if verbosity == Verbosity::Verbose {
                for p in made {
                    println!("plot: {}", p.display());
                }
            }
        }
        println!("run directory: {}", d.path.display());
    }
    Ok(())
}

pub fn run(world: &Path, c: &Components, rec: &Recording, verbosity: Verbosity) -> Outcome {
    let w = load_world(world)?;
    check_controller(world, &w, c.controller, 0..w.vehicles().len())?;
    let every_ticks = log_every(&w, rec)?;
    let (dir, mut paths, _) = recording_paths(rec, w.name())?;
    paths.every_ticks = every_ticks;
    let components = rotorsim::run::components::Components::built_in(&w, c.estimator, c.controller)
        .map_err(|e| Failure::BadInput(format!("{}: {e}", world.display())))?;
    let stop = super::signals::stop_flag();
    let s = rotorsim::run::run_until_stopped(w, components, &paths, &stop).map_err(|e| match (&e, &dir) {
        (rotorsim::run::RunError::Interrupted { .. }, Some(d)) => Failure::Run(format!("{e}, in {}", d.path.display())),
        _ => Failure::Run(e.to_string()),
    })?;
    print_summary(&s);
    finish_records(&s, dir.as_ref(), rec, verbosity)?;
    fail_without_estimate(&s)
}

/// The control ticks between two records for `--log-rate` (1 without it).
fn log_every(w: &WorldModel, rec: &Recording) -> Result<u64, Failure> {
    match rec.log_rate {
        Some(hz) => rotorsim::run::every_ticks_for(w, hz).map_err(|e| Failure::BadInput(e.to_string())),
        None => Ok(1),
    }
}

/// Refuses `--log-rate` for the bridges, whose records follow the autopilot's frames.
pub(super) fn no_log_rate(rec: &Recording, command: &str) -> Outcome {
    match rec.log_rate {
        Some(_) => Err(Failure::BadInput(format!(
            "--log-rate applies to `run` and `sitl`, not `{command}`"
        ))),
        None => Ok(()),
    }
}

/// A run whose estimator never gave a valid estimate failed, whatever else it did (the same
/// line from `run`, `sitl` and `world`).
fn fail_without_estimate(s: &RunSummary) -> Outcome {
    match s.without_valid_estimate() {
        Some(e) => Err(Failure::Run(e.to_string())),
        None => Ok(()),
    }
}

/// How `sitl` runs its processes.
pub struct SitlArgs<'a> {
    pub instance: Option<String>,
    pub pacing: &'a Pacing,
    pub live: &'a Live,
    pub no_pin: bool,
    pub observers: &'a Observers,
}

pub fn sitl(world: &Path, c: &Components, rec: &Recording, a: SitlArgs, verbosity: Verbosity) -> Outcome {
    let SitlArgs {
        instance,
        pacing,
        live,
        no_pin,
        observers,
    } = a;
    let w = load_world(world)?;
    check_controller(world, &w, c.controller, 0..w.vehicles().len())?;
    rotorsim::sitl::check_limits(world, &w).map_err(|e| Failure::BadInput(e.to_string()))?;
    processes::check_pacing(&w, live.speed(pacing)).map_err(|e| Failure::BadInput(e.to_string()))?;
    let every_ticks = log_every(&w, rec)?;
    let (dir, mut paths, summary) = recording_paths(rec, w.name())?;
    paths.every_ticks = every_ticks;
    let foxglove = live.foxglove.map(free_port).transpose()?;
    let opts = SitlOptions {
        world: world.to_path_buf(),
        instance,
        estimator: c.estimator,
        controller: c.controller,
        log: paths.log.clone(),
        mcap: paths.mcap.clone(),
        summary: summary.or_else(|| rec.summary.clone()),
        speed: live.speed(pacing),
        foxglove,
        pin: !no_pin,
        forward_output: verbosity == Verbosity::Verbose,
        stop: Some(super::signals::stop_flag()),
        observers: observers.observers,
        lossless: observers.lossless,
        every_ticks: paths.every_ticks,
    };
    if let (Some(a), true) = (foxglove, verbosity != Verbosity::Quiet) {
        println!(
            "Foxglove live view: ws://{a} (Foxglove: Open connection), paced at {}x real time",
            opts.speed.unwrap_or(1.0)
        );
    }
    let s = rotorsim::sitl::sitl(&opts).map_err(|e| match (e, &dir) {
        (e, _) if e.is_bad_input() => Failure::BadInput(e.to_string()),
        (SitlError::Interrupted, Some(d)) => Failure::Run(format!(
            "interrupted: the processes were stopped; the log and recording so far are in {}",
            d.path.display()
        )),
        (other, _) => Failure::Run(other.to_string()),
    })?;
    print_summary(&s);
    finish_records(&s, dir.as_ref(), rec, verbosity)?;
    fail_without_estimate(&s)
}

/// `address` with port 0 replaced by a port that is free now: the live view is served by the
/// world process, and the address printed here must be the one it binds.
fn free_port(address: std::net::SocketAddr) -> Result<std::net::SocketAddr, Failure> {
    if address.port() != 0 {
        return Ok(address);
    }
    std::net::TcpListener::bind(address)
        .and_then(|l| l.local_addr())
        .map_err(|e| Failure::BadInput(format!("--foxglove {address}: {e}")))
}

fn instance(arg: Option<&str>) -> Result<Instance, Failure> {
    Instance::from_arg_or_env(arg).map_err(|e| Failure::BadInput(e.to_string()))
}

pub fn pin(cpu: Option<usize>) -> Outcome {
    if let Some(c) = cpu {
        processes::pin_to_cpu(c).map_err(|e| Failure::BadInput(format!("--pin-cpu {c}: {e}")))?;
    }
    Ok(())
}

pub struct WorldArgs<'a> {
    pub world: &'a Path,
    pub instance: Option<&'a str>,
    pub summary: Option<PathBuf>,
    pub log: Option<PathBuf>,
    pub mcap: Option<PathBuf>,
    pub speed: Option<f64>,
    pub foxglove: Option<std::net::SocketAddr>,
    pub observers: &'a Observers,
    pub every_ticks: u64,
    /// Started by `sitl`, which judges the run itself.
    pub supervised: bool,
}

pub fn world_process(a: WorldArgs, verbosity: Verbosity) -> Outcome {
    let w = load_world(a.world)?;
    rotorsim::sitl::check_limits(a.world, &w).map_err(|e| Failure::BadInput(e.to_string()))?;
    processes::check_pacing(&w, a.speed).map_err(|e| Failure::BadInput(e.to_string()))?;
    let i = instance(a.instance)?;
    let opts = processes::WorldOptions {
        log: a.log,
        mcap: a.mcap,
        summary: a.summary,
        speed: a.speed,
        foxglove: a.foxglove,
        observers: a.observers.observers,
        lossless: a.observers.lossless,
        every_ticks: a.every_ticks,
    };
    let s = processes::world_process(w, &i, &opts).map_err(|e| Failure::Run(format!("world: {e}")))?;
    if verbosity != Verbosity::Quiet {
        print_summary(&s);
    }
    match a.supervised {
        true => Ok(()),
        false => fail_without_estimate(&s),
    }
}

pub fn estimator(world: &Path, vehicle: Option<&str>, kind: EstimatorKind, inst: Option<&str>) -> Outcome {
    peer(world, vehicle, inst, None, |w, v, i| {
        processes::estimator_process(w, v, kind, i)
    })
}

pub fn controller(world: &Path, vehicle: Option<&str>, kind: ControllerKind, inst: Option<&str>) -> Outcome {
    peer(world, vehicle, inst, Some(kind), |w, v, i| {
        processes::controller_process(w, v, kind, i)
    })
}

/// An estimator or controller process (`controller`: the kind to check against the vehicle).
fn peer(
    world: &Path,
    vehicle: Option<&str>,
    inst: Option<&str>,
    controller: Option<ControllerKind>,
    body: impl FnOnce(&WorldModel, usize, &Instance) -> Result<u64, rotorsim::run::RunError>,
) -> Outcome {
    let w = load_world_unbuilt(world)?;
    let i = instance(inst)?;
    let v = match vehicle {
        Some(name) => w
            .vehicle_index(name)
            .ok_or_else(|| Failure::BadInput(format!("{}: no vehicle named {name:?}", world.display())))?,
        None => 0,
    };
    if let Some(kind) = controller {
        check_controller(world, &w, kind, v..v + 1)?;
    }
    body(&w, v, &i).map(|_| ()).map_err(|e| Failure::Run(e.to_string()))
}

pub fn plot(dir: &Path) -> Outcome {
    if !dir.join("log.csv").is_file() {
        return Err(Failure::BadInput(format!(
            "{}: not a run directory (no log.csv)",
            dir.display()
        )));
    }
    let made = rotorsim::record::plot::plot_run(dir).map_err(|e| Failure::Run(e.to_string()))?;
    if made.is_empty() {
        return Err(Failure::BadInput(format!(
            "{}: log.csv has no rows, nothing to plot",
            dir.display()
        )));
    }
    for p in made {
        println!("{}", p.display());
    }
    Ok(())
}

pub struct BatchArgs {
    pub world: PathBuf,
    pub runs: usize,
    pub seed: u64,
    pub controllers: Vec<ControllerKind>,
    pub estimator: EstimatorKind,
    /// A standard condition by name (default: `default`), changed by the options below.
    pub condition: Option<String>,
    pub name: Option<String>,
    pub mismatch: Option<f64>,
    pub gust: Option<f64>,
    pub wind: Option<[f64; 3]>,
    pub vehicle: Option<PathBuf>,
    /// Run the standard suite (every standard condition, the world's vehicle and the x500).
    pub suite: bool,
    pub jobs: Option<usize>,
    pub run_dir: Option<PathBuf>,
    pub logs: bool,
}

/// The condition the arguments ask for: a standard one, with what was given changed.
fn batch_condition(a: &BatchArgs) -> Result<rotorsim::run::batch::BatchCondition, Failure> {
    use rotorsim::run::batch::{standard_condition, standard_conditions};
    let base = a.condition.as_deref().unwrap_or("default");
    let c = standard_condition(base).ok_or_else(|| {
        let names: Vec<String> = standard_conditions().into_iter().map(|c| c.name).collect();
        Failure::BadInput(format!("--condition {base:?}: not one of {}", names.join(", ")))
    })?;
    let mut c = c.changed(&rotorsim::run::batch::ConditionChanges {
        mismatch: a.mismatch,
        gust_m_s: a.gust,
        wind_m_s: a.wind,
        vehicle: a.vehicle.clone(),
    });
    if let Some(n) = &a.name {
        c.name = n.clone();
    }
    Ok(c)
}

fn progress_bar(total: u64, verbosity: Verbosity) -> indicatif::ProgressBar {
    let bar = if verbosity == Verbosity::Quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(total)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {elapsed} elapsed, ETA {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

fn write_json(path: &Path, value: &impl serde::Serialize) -> Outcome {
    let text = serde_json::to_string_pretty(value).map_err(|e| Failure::Run(e.to_string()))?;
    std::fs::write(path, text + "\n").map_err(|e| Failure::Run(format!("{}: {e}", path.display())))
}

/// A batch option refused by `BatchOptions::check`, worded with the CLI's flags (the world's
/// own faults named by its file).
fn batch_option_failure(world: &Path, e: rotorsim::run::batch::BatchOptionError) -> Failure {
    Failure::BadInput(match e.field {
        None => format!("{}: {}", world.display(), e.message),
        // The message starts with the file.
        Some("vehicle") => format!("--vehicle {}", e.message),
        Some(f) => {
            let flag = match f {
                "gust_m_s" => "gust",
                "wind_m_s" => "wind",
                f => f,
            };
            format!("--{flag}: {}", e.message)
        }
    })
}

pub fn batch(a: BatchArgs, verbosity: Verbosity) -> Outcome {
    use rotorsim::run::batch::{
        batch, standard_conditions, suite_table, table, BatchCondition, BatchOptions, SuiteBatch,
    };
    let w = load_world(&a.world)?;
    let options = |condition: BatchCondition, jobs: usize, log_dir: Option<PathBuf>| BatchOptions {
        runs: a.runs,
        seed: a.seed,
        controllers: a.controllers.clone(),
        estimator: a.estimator,
        condition,
        jobs,
        log_dir,
    };
    // Every figure of a batch is about the flip: refuse a batch that cannot fly one (the
    // library's checks, as the Python package's), before anything is written.
    options(BatchCondition::default(), 1, None)
        .check(&w)
        .map_err(|e| batch_option_failure(&a.world, e))?;
    // The suite: every standard condition for the world's vehicle, then for the x500 beside it.
    let conditions: Vec<(String, BatchCondition)> = if a.suite {
        let x500 = w.vehicles()[0].model.source.with_file_name("x500.urdf");
        if !x500.is_file() {
            return Err(Failure::BadInput(format!(
                "--suite flies the x500 too, and {} is not there",
                x500.display()
            )));
        }
        let own = w.vehicles()[0].model.name.clone();
        let mut all: Vec<(String, BatchCondition)> =
            standard_conditions().into_iter().map(|c| (own.clone(), c)).collect();
        all.extend(standard_conditions().into_iter().map(|c| {
            (
                "x500".to_string(),
                BatchCondition {
                    name: c.name.clone(),
                    vehicle: Some(x500.clone()),
                    ..c
                },
            )
        }));
        all
    } else {
        let c = batch_condition(&a)?;
        let vehicle = match &c.vehicle {
            Some(v) => v
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            None => w.vehicles()[0].model.name.clone(),
        };
        vec![(vehicle, c)]
    };
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
    for (_, c) in &conditions {
        options(c.clone(), jobs, None)
            .check(&w)
            .map_err(|e| batch_option_failure(&a.world, e))?;
    }
    let tag = if a.suite { "suite" } else { "batch" };
    let dir = create_run_dir(a.run_dir.as_deref(), &format!("{}-{tag}", w.name()))?;
    let mut batches = Vec::new();
    let total = (a.runs * a.controllers.len() * conditions.len()) as u64;
    let bar = progress_bar(total, verbosity);
    for (k, (vehicle, condition)) in conditions.into_iter().enumerate() {
        let sub = if a.suite {
            dir.path.join(format!("{vehicle}-{}", condition.name))
        } else {
            dir.path.clone()
        };
        std::fs::create_dir_all(&sub).map_err(|e| Failure::Run(format!("{}: {e}", sub.display())))?;
        let log_dir = if a.logs {
            let d = sub.join("runs");
            std::fs::create_dir_all(&d).map_err(|e| Failure::Run(format!("{}: {e}", d.display())))?;
            Some(d)
        } else {
            None
        };
        let opts = options(condition, jobs, log_dir);
        let done_before = (k * a.runs * a.controllers.len()) as u64;
        let report = batch(&w, &opts, &|done, _| bar.set_position(done_before + done as u64))
            .map_err(|e| Failure::BadInput(e.to_string()))?;
        if !a.suite {
            bar.finish_and_clear();
            print!("{}", table(&report));
        }
        for r in report.runs.iter().filter(|r| r.error.is_some()) {
            println!(
                "{vehicle} {} run {} ({}): {}",
                report.condition.name,
                r.variation,
                r.controller,
                r.error.as_deref().unwrap_or("")
            );
        }
        write_json(&sub.join("batch.json"), &report)?;
        batches.push(SuiteBatch { vehicle, report });
    }
    bar.finish_and_clear();
    if a.suite {
        print!("{}", suite_table(&batches));
        let path = dir.path.join("suite.json");
        write_json(&path, &batches)?;
        println!(
            "suite report: {} (and one batch.json per condition beside it)",
            path.display()
        );
    } else {
        println!("batch report: {}", dir.path.join("batch.json").display());
    }
    Ok(())
}

pub struct ArdupilotArgs {
    pub world: PathBuf,
    pub bind: Option<std::net::SocketAddr>,
    pub timeout: f64,
    pub vehicle: Option<String>,
    pub duration: Option<f64>,
    pub print_params: bool,
    pub foxglove: Option<std::net::SocketAddr>,
}

pub fn ardupilot(a: ArdupilotArgs, rec: &Recording, verbosity: Verbosity) -> Outcome {
    use rotorsim::bridge::ardupilot::{params, Bridge, BridgeError, BridgeOptions};
    let w = load_world(&a.world)?;
    let file = a.world.display();
    let vehicle = match &a.vehicle {
        Some(name) => w
            .vehicle_index(name)
            .ok_or_else(|| Failure::BadInput(format!("{file}: no vehicle named {name:?}")))?,
        None => 0,
    };
    if a.print_params {
        let text = params::parm_for_vehicle(&w, vehicle)
            .map_err(|e| Failure::BadInput(format!("{file}: vehicles[{vehicle}].autopilot.channels: {e}")))?;
        print!("{text}");
        return Ok(());
    }
    no_log_rate(rec, "ardupilot")?;
    let stop = super::signals::stop_flag();
    let (dir, mut paths, _) = recording_paths(rec, w.name())?;
    paths.live = a.foxglove;
    let opts = BridgeOptions {
        bind: a.bind,
        vehicle: a.vehicle.clone(),
        timeout_s: a.timeout,
        duration_s: a.duration,
        stop: Some(stop),
        echo: verbosity != Verbosity::Quiet,
    };
    let bridge = Bridge::new(w, opts, &paths).map_err(|e| match e {
        e @ (BridgeError::Config(_) | BridgeError::Channels { .. } | BridgeError::World(_)) => {
            Failure::BadInput(e.to_string())
        }
        other => Failure::Run(other.to_string()),
    })?;
    if verbosity != Verbosity::Quiet {
        for line in bridge.describe() {
            println!("{line}");
        }
        println!(
            "listening on {} for ArduCopter SITL, e.g. `sim_vehicle.py -v ArduCopter -f X --model JSON --add-param-file=ardupilot/<vehicle>.parm` (docs/ardupilot.md); Ctrl-C stops",
            bridge.local_addr()
        );
    }
    let out = bridge.run().map_err(|e| Failure::Run(e.to_string()))?;
    let r = &out.report;
    println!(
        "ArduPilot link: {} frames ({} physics steps), {} resent replies, {} frame_count jumps, {} restarts, {} ignored datagrams; {}",
        r.frames, r.physics_steps, r.resent, r.jumps, r.restarts, r.rejected, r.stop
    );
    if let Some(l) = &r.latency {
        println!(
            "bridge latency (servo packet in -> reply out): p50 {:.1} us, p99 {:.1} us, max {:.1} us",
            l.cycle_p50_us, l.cycle_p99_us, l.cycle_max_us
        );
    }
    print_summary(&out.summary);
    if let Some(d) = &dir {
        let path = d.path.join("ardupilot.json");
        let text = serde_json::to_string_pretty(r).map_err(|e| Failure::Run(e.to_string()))?;
        std::fs::write(&path, text + "\n").map_err(|e| Failure::Run(format!("{}: {e}", path.display())))?;
    }
    finish_records(&out.summary, dir.as_ref(), rec, verbosity)
}
