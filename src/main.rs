//! The `rotorsim` command: parses arguments and dispatches to the subcommands in `cli`.

mod cli;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

use cli::args::{Cli, Command, Components, Live, Observers, Pacing, Recording};
use cli::commands::{self, Failure, Verbosity, WorldArgs};

/// Exit codes: 0 success, 1 the run failed, 2 bad input (file, field, argument).
const EXIT_RUN_FAILED: u8 = 1;
const EXIT_BAD_INPUT: u8 = 2;

fn main() -> ExitCode {
    // Like any Unix tool: a closed pipe (`rotorsim ... | head`) ends the process quietly
    // instead of a panic on the next print.
    // SAFETY: setting a signal disposition to the default before any thread starts.
    unsafe { libc::signal(libc::SIGPIPE, libc::SIG_DFL) };
    // iceoryx2's own warnings (a peer's service gone while a failed run winds down, no config
    // file) would bury the one-line error this tool prints; IOX2_LOG_LEVEL=warn shows them.
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return argument_error(e),
    };
    let verbosity = match (cli.quiet, cli.verbose) {
        (true, _) => Verbosity::Quiet,
        (_, true) => Verbosity::Verbose,
        _ => Verbosity::Normal,
    };
    let command = cli.command.unwrap_or(Command::Sitl {
        world: PathBuf::from("worlds/default.toml"),
        components: Components::default(),
        instance: None,
        recording: Recording::default(),
        pacing: Pacing::default(),
        live: Live::default(),
        no_pin: false,
        observers: Observers::default(),
    });
    let result = match command {
        Command::Sitl {
            world,
            components,
            instance,
            recording,
            pacing,
            live,
            no_pin,
            observers,
        } => {
            let a = commands::SitlArgs {
                instance,
                pacing: &pacing,
                live: &live,
                no_pin,
                observers: &observers,
            };
            commands::sitl(&world, &components, &recording, a, verbosity)
        }
        Command::Run {
            world,
            components,
            recording,
        } => commands::run(&world, &components, &recording, verbosity),
        Command::World {
            world,
            instance,
            summary,
            log,
            mcap,
            log_every,
            supervised,
            pacing,
            live,
            pin_cpu,
            observers,
        } => {
            let speed = live.speed(&pacing);
            let foxglove = live.foxglove;
            let a = WorldArgs {
                world: &world,
                instance: instance.as_deref(),
                summary,
                log,
                mcap,
                speed,
                foxglove,
                observers: &observers,
                every_ticks: log_every,
                supervised,
            };
            commands::pin(pin_cpu).and_then(|()| commands::world_process(a, verbosity))
        }
        Command::Estimator {
            world,
            vehicle,
            estimator,
            instance,
            pin_cpu,
        } => commands::pin(pin_cpu)
            .and_then(|()| commands::estimator(&world, vehicle.as_deref(), estimator, instance.as_deref())),
        Command::Controller {
            world,
            vehicle,
            controller,
            instance,
            pin_cpu,
        } => commands::pin(pin_cpu)
            .and_then(|()| commands::controller(&world, vehicle.as_deref(), controller, instance.as_deref())),
        Command::Plot { run_dir } => commands::plot(&run_dir),
        Command::Batch {
            world,
            runs,
            seed,
            controllers,
            estimator,
            condition,
            name,
            mismatch,
            gust,
            wind,
            vehicle,
            suite,
            jobs,
            run_dir,
            logs,
        } => {
            // The parser holds --runs to 1..=1 000 000.
            let runs = runs as usize;
            let a = commands::BatchArgs {
                world,
                runs,
                seed,
                controllers,
                estimator,
                condition,
                name,
                mismatch,
                gust,
                wind,
                vehicle,
                suite,
                jobs,
                run_dir,
                logs,
            };
            commands::batch(a, verbosity)
        }
        Command::Check { file } => commands::check(&file),
        Command::Replay {
            world,
            commands: cmds,
            out,
            vehicle,
            duration,
        } => commands::replay(&world, &cmds, &out, vehicle.as_deref(), duration),
        Command::Simulate { world } => commands::simulate(&world),
        Command::Ardupilot {
            world,
            bind,
            timeout,
            vehicle,
            duration,
            print_params,
            recording,
            live,
        } => {
            let a = commands::ArdupilotArgs {
                world,
                bind,
                timeout,
                vehicle,
                duration,
                print_params,
                foxglove: live.foxglove,
            };
            commands::ardupilot(a, &recording, verbosity)
        }
        Command::Px4 {
            world,
            bind,
            instance,
            vehicle,
            timeout,
            duration,
            print_params,
            recording,
            live,
        } => {
            let a = cli::px4::Px4Args {
                world,
                bind,
                instance,
                vehicle,
                timeout,
                duration,
                print_params,
                foxglove: live.foxglove,
            };
            cli::px4::px4(a, &recording, verbosity)
        }
        Command::Messages => {
            print!("{}", rotorsim::messages::layout_markdown());
            Ok(())
        }
    };
    report(result)
}

/// Help and version go out as clap prints them; a bad argument becomes one line like every other
/// error (clap's first line, with its "tip" if it has one), exit code 2.
fn argument_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        e.exit();
    }
    // clap's text: the error, its indented details (missing arguments, possible values, tips),
    // then the usage; the details are kept, folded into the line.
    let text = e.render().to_string();
    let parts: Vec<&str> = text
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .filter(|l| !l.is_empty())
        .collect();
    let message = parts.join(" ");
    let message = message.trim_start_matches("error: ");
    report(Err(Failure::BadInput(format!("{message} (see --help)"))))
}

fn report(result: Result<(), Failure>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::BadInput(m)) => {
            eprintln!("rotorsim: error: {m}");
            ExitCode::from(EXIT_BAD_INPUT)
        }
        Err(Failure::Run(m)) => {
            eprintln!("rotorsim: error: {m}");
            ExitCode::from(EXIT_RUN_FAILED)
        }
    }
}
