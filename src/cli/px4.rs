//! `rotorsim px4`: PX4 SITL's simulator over its MAVLink HIL interface (docs/px4.md).

use std::net::SocketAddr;
use std::path::PathBuf;

use rotorsim::bridge::px4::{params, Bridge, BridgeError, BridgeOptions, BridgeReport};

use super::args::Recording;
use super::commands::{
    finish_records, load_world, no_log_rate, print_summary, recording_paths, Failure, Outcome, Verbosity,
};

pub struct Px4Args {
    pub world: PathBuf,
    pub bind: Option<SocketAddr>,
    pub instance: u32,
    pub vehicle: Option<String>,
    pub timeout: f64,
    pub duration: Option<f64>,
    pub print_params: bool,
    pub foxglove: Option<SocketAddr>,
}

fn print_report(r: &BridgeReport) {
    println!(
        "PX4 link: {} steps ({} free-running, {} in lockstep; {} physics steps), {} answers ({} late, {} duplicated), \
         {} missed steps, {} connection{} ({} restart{}), {} refused, {} control faults, {} ignored messages; {}",
        r.steps,
        r.free_run_steps,
        r.lockstep_steps,
        r.physics_steps,
        r.replies,
        r.late_replies,
        r.duplicate_replies,
        r.missed_steps,
        r.connections,
        if r.connections == 1 { "" } else { "s" },
        r.restarts,
        if r.restarts == 1 { "" } else { "s" },
        r.refused,
        r.control_faults,
        r.ignored_messages + r.undecodable_messages,
        r.stop
    );
    if let Some(f) = r.real_time_factor {
        println!(
            "lockstep: {:.1} s simulated in {:.1} s wall, {f:.1}x real time",
            r.lockstep_sim_s, r.lockstep_wall_s
        );
    }
    if let (Some(b), Some(p)) = (&r.latency, &r.px4_latency) {
        println!(
            "latency per step: bridge (answer in -> HIL_SENSOR out) p50 {:.1} us, p99 {:.1} us; PX4 (HIL_SENSOR out -> answer in) p50 {:.1} us, p99 {:.1} us",
            b.cycle_p50_us, b.cycle_p99_us, p.cycle_p50_us, p.cycle_p99_us
        );
    }
}

fn write_report(r: &BridgeReport, dir: Option<&rotorsim::record::RunDir>) -> Outcome {
    if let Some(d) = dir {
        let path = d.path.join("px4.json");
        let text = serde_json::to_string_pretty(r).map_err(|e| Failure::Run(e.to_string()))?;
        std::fs::write(&path, text + "\n").map_err(|e| Failure::Run(format!("{}: {e}", path.display())))?;
    }
    Ok(())
}

pub fn px4(a: Px4Args, rec: &Recording, verbosity: Verbosity) -> Outcome {
    let w = load_world(&a.world)?;
    let file = a.world.display();
    let vehicle = match &a.vehicle {
        Some(name) => w
            .vehicle_index(name)
            .ok_or_else(|| Failure::BadInput(format!("{file}: no vehicle named {name:?}")))?,
        None => a.instance as usize,
    };
    if vehicle >= w.vehicles().len() {
        return Err(Failure::BadInput(format!(
            "{file}: PX4 instance {} flies vehicle {vehicle} by default, but the world has {} (name one with --vehicle)",
            a.instance,
            w.vehicles().len()
        )));
    }
    if a.print_params {
        let text = params::rc_params_for_vehicle(&w, vehicle)
            .map_err(|e| Failure::BadInput(format!("{file}: vehicles[{vehicle}].autopilot.channels: {e}")))?;
        print!("{text}");
        return Ok(());
    }
    let stop = super::signals::stop_flag();
    no_log_rate(rec, "px4")?;
    let (dir, mut paths, _) = recording_paths(rec, w.name())?;
    paths.live = a.foxglove;
    let opts = BridgeOptions {
        bind: a.bind,
        instance: a.instance,
        vehicle: a.vehicle.clone(),
        timeout_s: a.timeout,
        duration_s: a.duration,
        stop: Some(stop),
        echo: verbosity != Verbosity::Quiet,
        ..Default::default()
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
            "listening on {} for PX4 SITL, e.g. `PATH=$ROTORSIM/px4/<vehicle>:$PATH PX4_SIM_MODEL=none_iris ./bin/px4{}` (docs/px4.md); Ctrl-C stops",
            bridge.local_addr(),
            if a.instance > 0 { format!(" -i {}", a.instance) } else { String::new() }
        );
    }
    match bridge.run() {
        Ok(out) => {
            print_report(&out.report);
            print_summary(&out.summary);
            write_report(&out.report, dir.as_ref())?;
            finish_records(&out.summary, dir.as_ref(), rec, verbosity)
        }
        Err(failed) => {
            // What the link saw is kept; the log and MCAP were finished by the bridge.
            if verbosity != Verbosity::Quiet {
                print_report(&failed.report);
            }
            let _ = write_report(&failed.report, dir.as_ref());
            if let (Some(s), Some(d)) = (&failed.summary, &dir) {
                let _ = s.write(&d.summary());
            }
            Err(Failure::Run(failed.error.to_string()))
        }
    }
}
