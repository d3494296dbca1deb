//! `rotorsim sitl`: spawns the world and, per vehicle, an estimator and a controller as separate
//! OS processes of this same binary; forwards their output with a prefix; stops them all when
//! the world finishes, on Ctrl-C, or when one dies (naming it); and removes everything the
//! instance put in shared memory, whatever happened.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use thiserror::Error;

use super::processes::current_cpu;
use crate::record::RunSummary;
use crate::run::components::{ControllerKind, EstimatorKind};
use crate::transport::ipc::{remove_instance, MAX_SITL_VEHICLES};
use crate::transport::Instance;
use crate::world::WorldModel;

/// Why a SITL run did not complete. [`SitlError::World`], [`SitlError::Instance`] and
/// [`SitlError::InstanceInUse`] are the user's input; the others are failures of the run.
#[derive(Debug, Error)]
pub enum SitlError {
    /// The world file could not be loaded (its own error names file, line and field).
    #[error(transparent)]
    World(#[from] crate::world::WorldError),
    /// The `--instance` id is not a valid one.
    #[error("--instance {0}")]
    Instance(#[from] crate::transport::InstanceIdError),
    /// Processes of another run are alive on the requested instance.
    #[error("--instance {id}: in use by running processes ({}); pick another id", .alive.join(", "))]
    InstanceInUse {
        /// The instance id asked for.
        id: String,
        /// Node names of the living processes found on it.
        alive: Vec<String>,
    },
    /// More vehicles than the SITL services are sized for.
    #[error("{}: {vehicles} vehicles, but `sitl` runs at most {max} (the world's wake-up service has one notifier per controller; `run` flies any number)", .path.display())]
    TooManyVehicles {
        /// The world file.
        path: PathBuf,
        /// Vehicles it declares.
        vehicles: usize,
        /// [`MAX_SITL_VEHICLES`].
        max: usize,
    },
    /// A process could not be started.
    #[error("cannot start {process} ({}): {source}", .exe.display())]
    Spawn {
        /// Its label (`world`, `estimator:<vehicle>`, `controller:<vehicle>`).
        process: String,
        /// The executable run (this binary).
        exe: PathBuf,
        /// Why the spawn failed.
        #[source]
        source: std::io::Error,
    },
    /// The path of the running executable, which the processes are started from, is unknown.
    #[error("cannot find the rotorsim executable: {0}")]
    Executable(#[source] std::io::Error),
    /// A process exited unsuccessfully or was killed before the run completed.
    #[error("{process} (pid {pid}) {how}")]
    ProcessFailed {
        /// Its label (`world`, `estimator:<vehicle>`, `controller:<vehicle>`).
        process: String,
        /// Its process id.
        pid: u32,
        /// How it ended (exit status or signal), followed by the last line it wrote to stderr.
        how: String,
    },
    /// [`SitlOptions::stop`] was set (Ctrl-C, SIGTERM, a test): the processes were stopped.
    #[error("interrupted")]
    Interrupted,
    /// The world's summary could not be read back.
    #[error("{}: {source}", .path.display())]
    Summary {
        /// The summary file the world wrote.
        path: PathBuf,
        /// The I/O or JSON error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

impl SitlError {
    /// The run never started because of the user's input (exit code 2 in the CLI).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            SitlError::World(_)
                | SitlError::Instance(_)
                | SitlError::InstanceInUse { .. }
                | SitlError::TooManyVehicles { .. }
                | SitlError::Spawn { .. }
        )
    }
}

/// What [`sitl`] runs and how: the `rotorsim sitl` flags as a value.
#[derive(Debug, Clone)]
pub struct SitlOptions {
    /// The world file; every process loads it itself.
    pub world: PathBuf,
    /// The instance id (`--instance`); `None`: a fresh one ([`Instance::unique`]).
    pub instance: Option<String>,
    /// The built-in estimator each vehicle's estimator process runs.
    pub estimator: EstimatorKind,
    /// The built-in controller each vehicle's controller process runs.
    pub controller: ControllerKind,
    /// The world process writes `log.csv` here.
    pub log: Option<PathBuf>,
    /// The world process writes the MCAP recording here.
    pub mcap: Option<PathBuf>,
    /// Keep the world's summary JSON here (`None`: a temporary file, removed after reading).
    pub summary: Option<PathBuf>,
    /// Pace the world to this multiple of real time (`None`: as fast as lockstep allows).
    pub speed: Option<f64>,
    /// The world process serves a Foxglove live view here.
    pub foxglove: Option<std::net::SocketAddr>,
    /// Pin all processes to the CPU the supervisor starts on.
    pub pin: bool,
    /// Print the processes' output (prefixed).
    pub forward_output: bool,
    /// Set from outside (a signal handler, a test) to stop the run: the children are stopped
    /// and the run ends with [`SitlError::Interrupted`].
    pub stop: Option<Arc<AtomicBool>>,
    /// Observers the world waits for before tick 0 (processes of your own; they may join the
    /// instance before the run starts).
    pub observers: usize,
    /// The observers acknowledge every tick and the world waits for them.
    pub lossless: bool,
    /// Record every this many control ticks (`--log-rate`; 0 or 1: every tick).
    pub every_ticks: u64,
}

/// Whether a node of an instance is one of the processes `sitl` starts.
fn is_sitl_process(node: &str) -> bool {
    node == "world" || node.starts_with("estimator-") || node.starts_with("controller-")
}

/// A child process and what it is.
struct Proc {
    label: String,
    child: Child,
    done: Option<ExitStatus>,
    /// Last line it wrote to stderr (its error message when it fails).
    last_error: Arc<std::sync::Mutex<String>>,
}

fn describe(status: &ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exited with status {c}"),
        (None, Some(s)) => format!("was killed by signal {s}{}", if s == 9 { " (SIGKILL)" } else { "" }),
        _ => "ended".into(),
    }
}

/// Removes the instance's shared memory when dropped, even on panics, once no process of it is
/// alive: observers of the run may still be reading its last tick, and they leave their own
/// services clean.
struct InstanceGuard(Instance);

impl Drop for InstanceGuard {
    fn drop(&mut self) {
        let until = Instant::now() + OBSERVERS_LEAVING_WAIT;
        while !crate::transport::ipc::alive_nodes_of(&self.0).is_empty() && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(5));
        }
        if crate::transport::ipc::alive_nodes_of(&self.0).is_empty() {
            remove_instance(&self.0);
        }
    }
}

/// How long the supervisor waits after a run for observers to leave before it leaves their
/// files to them.
const OBSERVERS_LEAVING_WAIT: Duration = Duration::from_secs(2);

/// Makes a child die with this process: the kernel sends it SIGTERM when the supervisor dies
/// (even by SIGKILL), which it handles like any SIGTERM (it stops, finishes its records and
/// cleans the instance). A supervisor that died before the child could ask for that is seen
/// as a changed parent, and the child does not start.
fn die_with_parent(cmd: &mut Command) {
    use std::os::unix::process::CommandExt;
    let parent = std::process::id() as libc::pid_t;
    // SAFETY: between fork and exec only async-signal-safe calls (prctl, getppid) and no
    // allocation (the error is a raw OS error).
    unsafe {
        cmd.pre_exec(move || {
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            if libc::getppid() != parent {
                return Err(std::io::Error::from_raw_os_error(libc::ESRCH));
            }
            Ok(())
        })
    };
}

fn spawn(exe: &Path, label: &str, args: &[String], forward: bool) -> Result<Proc, SitlError> {
    let mut cmd = Command::new(exe);
    cmd.args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    die_with_parent(&mut cmd);
    let mut child = cmd.spawn().map_err(|source| SitlError::Spawn {
        process: label.to_string(),
        exe: exe.to_path_buf(),
        source,
    })?;
    let last_error = Arc::new(std::sync::Mutex::new(String::new()));
    let streams = [
        (
            child
                .stdout
                .take()
                .map(|s| Box::new(s) as Box<dyn std::io::Read + Send>),
            false,
        ),
        (
            child
                .stderr
                .take()
                .map(|s| Box::new(s) as Box<dyn std::io::Read + Send>),
            true,
        ),
    ];
    for (stream, is_err) in streams {
        let Some(stream) = stream else { continue };
        let prefix = format!("[{label}] ");
        let last = last_error.clone();
        std::thread::spawn(move || {
            for line in BufReader::new(stream).lines().map_while(Result::ok) {
                if is_err {
                    if let Ok(mut l) = last.lock() {
                        l.clone_from(&line);
                    }
                }
                if forward {
                    eprintln!("{prefix}{line}");
                }
            }
        });
    }
    Ok(Proc {
        label: label.to_string(),
        child,
        done: None,
        last_error,
    })
}

/// How long stopped children get to leave before they are killed. Leaving includes writing the
/// records' ends (the CSV flush, the MCAP summary and footer), which on a loaded machine took
/// longer than 3 s and left a recording without its footer; a child that hangs is still
/// killed.
const STOP_GRACE: Duration = Duration::from_secs(10);

fn terminate(procs: &mut [Proc]) {
    for p in procs.iter_mut().filter(|p| p.done.is_none()) {
        // SAFETY: kill on a pid we spawned and have not reaped. SIGCONT after the SIGTERM (as
        // a shell's `kill` does for a stopped job): a stopped child wakes to handle it.
        unsafe {
            libc::kill(p.child.id() as i32, libc::SIGTERM);
            libc::kill(p.child.id() as i32, libc::SIGCONT);
        }
    }
    // Time for the world to finish its records (log, MCAP footer) and for the last one out
    // to clean the instance.
    let until = Instant::now() + STOP_GRACE;
    while Instant::now() < until && procs.iter().any(|p| p.done.is_none()) {
        for p in procs.iter_mut().filter(|p| p.done.is_none()) {
            if let Ok(Some(s)) = p.child.try_wait() {
                p.done = Some(s);
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    for p in procs.iter_mut().filter(|p| p.done.is_none()) {
        let _ = p.child.kill();
        p.done = p.child.wait().ok();
    }
}

/// Refuses, before any process starts, a world the instance's services are not sized for.
pub fn check_limits(path: &Path, world: &WorldModel) -> Result<(), SitlError> {
    let n = world.vehicles().len();
    if n > MAX_SITL_VEHICLES {
        return Err(SitlError::TooManyVehicles {
            path: path.to_path_buf(),
            vehicles: n,
            max: MAX_SITL_VEHICLES,
        });
    }
    Ok(())
}

/// Runs a world as separate processes; returns the world's summary.
pub fn sitl(opts: &SitlOptions) -> Result<RunSummary, SitlError> {
    let world = WorldModel::load(&opts.world)?;
    check_limits(&opts.world, &world)?;
    let instance = match &opts.instance {
        Some(id) => {
            let i = Instance::new(id)?;
            // A run of this instance still going is not ours to clobber; one killed earlier
            // left only files, which are freed.
            let alive = crate::transport::ipc::alive_nodes_of(&i);
            // Observers may be there first, waiting for the run; anything else is another run.
            let others: Vec<&String> = alive
                .iter()
                .filter(|n| opts.observers == 0 || is_sitl_process(n))
                .collect();
            if !others.is_empty() {
                return Err(SitlError::InstanceInUse {
                    id: id.clone(),
                    alive: others.into_iter().cloned().collect(),
                });
            }
            if alive.is_empty() {
                remove_instance(&i);
            }
            i
        }
        None => Instance::unique(),
    };
    let _guard = InstanceGuard(instance.clone());
    let exe = std::env::current_exe().map_err(SitlError::Executable)?;
    let world_path = opts.world.display().to_string();
    let summary_path = opts
        .summary
        .clone()
        .unwrap_or_else(|| std::env::temp_dir().join(format!("rotorsim-{}-summary.json", instance.id)));
    let mut common = vec!["--instance".to_string(), instance.id.clone()];
    if opts.pin {
        common.extend(["--pin-cpu".to_string(), current_cpu().to_string()]);
    }
    let mut world_args = vec!["world".to_string(), world_path.clone()];
    world_args.extend(common.clone());
    world_args.extend([
        "--summary".to_string(),
        summary_path.display().to_string(),
        "--quiet".to_string(),
        "--supervised".to_string(),
    ]);
    if let Some(l) = &opts.log {
        world_args.extend(["--log".to_string(), l.display().to_string()]);
    }
    if let Some(m) = &opts.mcap {
        world_args.extend(["--mcap".to_string(), m.display().to_string()]);
    }
    if let Some(s) = opts.speed {
        world_args.extend(["--speed".to_string(), s.to_string()]);
    }
    if let Some(a) = opts.foxglove {
        world_args.extend(["--foxglove".to_string(), a.to_string()]);
    }
    if opts.every_ticks > 1 {
        world_args.extend(["--log-every".to_string(), opts.every_ticks.to_string()]);
    }
    if opts.observers > 0 {
        world_args.extend(["--observers".to_string(), opts.observers.to_string()]);
        if opts.lossless {
            world_args.push("--lossless".to_string());
        }
    }
    let mut procs = Vec::new();
    let interrupted = opts.stop.clone().unwrap_or_default();
    let started = (|| -> Result<(), SitlError> {
        // The world first: it creates the services, and a peer that finds it at once never
        // has to look for it again (with 64 vehicles, 128 peers listing the instance's nodes
        // while they waited starved the machine).
        procs.push(spawn(&exe, "world", &world_args, opts.forward_output)?);
        for v in world.vehicles() {
            let mut e = vec![
                "estimator".into(),
                world_path.clone(),
                "--vehicle".into(),
                v.name.clone(),
                "--estimator".into(),
                opts.estimator.name().into(),
            ];
            e.extend(common.clone());
            procs.push(spawn(&exe, &format!("estimator:{}", v.name), &e, opts.forward_output)?);
            let mut c = vec![
                "controller".into(),
                world_path.clone(),
                "--vehicle".into(),
                v.name.clone(),
                "--controller".into(),
                opts.controller.name().into(),
            ];
            c.extend(common.clone());
            procs.push(spawn(&exe, &format!("controller:{}", v.name), &c, opts.forward_output)?);
        }
        Ok(())
    })();
    if let Err(e) = started {
        terminate(&mut procs);
        return Err(e);
    }

    let failure = loop {
        if interrupted.load(Ordering::SeqCst) {
            break Some(SitlError::Interrupted);
        }
        let mut failed = None;
        for p in procs.iter_mut().filter(|p| p.done.is_none()) {
            if let Ok(Some(s)) = p.child.try_wait() {
                p.done = Some(s);
                if !s.success() && failed.is_none() {
                    // Give the output thread a moment to read the child's last words.
                    std::thread::sleep(Duration::from_millis(20));
                    let said = p.last_error.lock().map(|l| l.clone()).unwrap_or_default();
                    let how = if said.is_empty() {
                        describe(&s)
                    } else {
                        format!("{}: {}", describe(&s), said.trim_start_matches("rotorsim: error: "))
                    };
                    failed = Some(SitlError::ProcessFailed {
                        process: p.label.clone(),
                        pid: p.child.id(),
                        how,
                    });
                }
            }
        }
        if failed.is_some() {
            break failed;
        }
        let world_done = procs.iter().any(|p| p.label == "world" && p.done.is_some());
        if procs.iter().all(|p| p.done.is_some()) {
            break None;
        }
        if world_done {
            // The world finished cleanly: the others end with the END tick; give them a moment.
            let until = Instant::now() + Duration::from_secs(3);
            while Instant::now() < until && procs.iter().any(|p| p.done.is_none()) {
                for p in procs.iter_mut().filter(|p| p.done.is_none()) {
                    if let Ok(Some(s)) = p.child.try_wait() {
                        p.done = Some(s);
                    }
                }
                std::thread::sleep(Duration::from_millis(5));
            }
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    terminate(&mut procs);
    if let Some(f) = failure {
        // The temporary summary goes; a file the user named stays (it is theirs, and the world
        // may have written it before the run failed).
        if opts.summary.is_none() {
            let _ = std::fs::remove_file(&summary_path);
        }
        return Err(f);
    }
    let text = std::fs::read_to_string(&summary_path).map_err(|e| SitlError::Summary {
        path: summary_path.clone(),
        source: Box::new(e),
    })?;
    if opts.summary.is_none() {
        let _ = std::fs::remove_file(&summary_path);
    }
    serde_json::from_str(&text).map_err(|e| SitlError::Summary {
        path: summary_path.clone(),
        source: Box::new(e),
    })
}
