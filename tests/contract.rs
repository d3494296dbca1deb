//! The contract a peer of the world relies on, as docs/messages.md states it: the `armed` bit
//! of `ActuatorMotors.flags` means something (disarmed: the world stops the rotors).

mod common;

use common::x_quad;
use rotorsim::prelude::*;

/// Commands the hover speed on every rotor, with or without the armed bit.
struct Constant {
    speed_rad_s: f64,
    rotors: usize,
    armed: bool,
}

impl Controller for Constant {
    fn update(&mut self, e: &VehicleStateEstimate) -> ControlOutput {
        ActuatorMotors::new(e.stamp, &vec![self.speed_rad_s; self.rotors], self.armed).into()
    }
}

/// The altitude after 2 s of hover-speed commands from 5 m, and the final rotor speeds.
fn fly(armed: bool) -> (f64, Vec<f64>) {
    let model = x_quad();
    let hover = model.hover_speed(STANDARD_GRAVITY);
    let mut b = WorldModel::builder("armed", 0.001).unwrap();
    b.duration_s(2.0);
    b.vehicle(VehicleSpec::new(
        "quad",
        model.clone(),
        Vec3::new(0.0, 0.0, 5.0),
        STANDARD_GRAVITY,
        true,
    ));
    let world = b.build().unwrap();
    let rotors = model.rotors.len();
    let components = Components::new(&world, |_| {
        Ok((
            Box::new(rotorsim::estimator::GroundTruth) as Box<dyn Estimator>,
            Box::new(Constant {
                speed_rad_s: hover,
                rotors,
                armed,
            }) as Box<dyn Controller>,
        ))
    })
    .unwrap();
    let mut last = (0.0, Vec::new());
    rotorsim::run::run_observed(world, components, &RecordPaths::default(), &mut |v: &TickView| {
        last = (
            v.frame.odometry.position_m[2],
            v.runner.sim().vehicle(0).unwrap().rotor_speeds().to_vec(),
        );
    })
    .unwrap();
    last
}

#[test]
fn a_disarmed_command_stops_the_rotors_whatever_speeds_it_asks_for() {
    let (z_armed, speeds_armed) = fly(true);
    let (z_disarmed, speeds_disarmed) = fly(false);
    assert!(
        (z_armed - 5.0).abs() < 0.2,
        "armed at hover speed it hovers: z = {z_armed}"
    );
    assert!(speeds_armed.iter().all(|w| *w > 1000.0), "{speeds_armed:?}");
    assert!(z_disarmed < 0.5, "disarmed it falls from 5 m: z = {z_disarmed}");
    assert!(
        speeds_disarmed.iter().all(|w| *w < 1.0),
        "the rotors spun down: {speeds_disarmed:?}"
    );
}

#[path = "common/procs.rs"]
mod procs;

/// A lossless observer in Rust, started before `sitl --observers 1 --lossless` with the same
/// instance: it reads every tick's odometry and command and acknowledges each; it sees every
/// tick from 0 to the end, exactly as the run logged them (none lost, none late).
#[test]
fn a_lossless_observer_that_joins_before_sitl_sees_every_tick_as_logged() {
    use rotorsim::messages::{clock_flags, ObserverAck};
    use rotorsim::transport::{Bus, Woke};
    use rotorsim::transport::{Topic, Wake, WORLD_SCOPE};
    use std::time::Duration;

    let inst = procs::TestInstance::new("lobs");
    let dir = procs::TempDir::new("lobs");
    let world = procs::patient_world("worlds/hover.toml", &dir);
    let log = dir.join("log.csv");
    let id = inst.0.clone();
    let observer = std::thread::spawn(move || -> Vec<(u64, f64, f64)> {
        let bus = Bus::open(&id, "observer-0", false).unwrap();
        let odometry = bus.subscriber::<VehicleOdometry>("quad", Topic::Odometry).unwrap();
        let motors = bus.subscriber::<ActuatorMotors>("quad", Topic::Motors).unwrap();
        let woken = bus.waiter(WORLD_SCOPE, Wake::World).unwrap();
        let clock = bus.subscriber::<Clock>("quad", Topic::Clock).unwrap();
        let ack = bus.publisher::<ObserverAck>(WORLD_SCOPE, Topic::ObserverAck).unwrap();
        let wake_world = bus.notifier(WORLD_SCOPE, Wake::World).unwrap();
        let mut seen = Vec::new();
        let (mut odos, mut cmds) = (std::collections::BTreeMap::new(), std::collections::BTreeMap::new());
        let mut end = None;
        while end.is_none_or(|e| seen.len() as u64 <= e) {
            let next = seen.len() as u64;
            if !(odos.contains_key(&next) || cmds.contains_key(&next)) {
                assert_ne!(
                    woken.wait(Duration::from_secs(60)).unwrap(),
                    Woke::TimedOut,
                    "the run went quiet"
                );
            }
            while let Some(c) = clock.receive().unwrap() {
                if c.flags & clock_flags::END != 0 {
                    end = Some(c.stamp.tick);
                }
            }
            while let Some(o) = odometry.receive().unwrap() {
                odos.insert(o.stamp.tick, o);
            }
            while let Some(m) = motors.receive().unwrap() {
                cmds.insert(m.stamp.tick, m);
            }
            // A tick is complete with its odometry and its command: a publisher delivers to its
            // subscribers one after another, so the command (which came later) can arrive first.
            if let (Some(o), Some(m)) = (odos.get(&next), cmds.get(&next)) {
                seen.push((next, o.position_m[2], m.control_rad_s[0]));
                ack.send(&ObserverAck {
                    stamp: m.stamp,
                    pid: std::process::id(),
                    _reserved: 0,
                })
                .unwrap();
                wake_world.notify().unwrap();
                odos.remove(&next);
                cmds.remove(&next);
            } else {
                // Part of the tick is still on its way: look again shortly.
                std::thread::yield_now();
            }
        }
        seen
    });
    procs::wait_for_node(&inst, "observer-0", Duration::from_secs(30));
    let out = procs::output_within(
        std::process::Command::new(env!("CARGO_BIN_EXE_rotorsim")).args([
            "sitl",
            world.to_str().unwrap(),
            "--instance",
            inst.id(),
            "--observers",
            "1",
            "--lossless",
            "--no-record",
            "--quiet",
            "--log",
            log.to_str().unwrap(),
        ]),
        Duration::from_secs(300),
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let seen = observer.join().unwrap();
    let text = std::fs::read_to_string(&log).unwrap();
    let logged: Vec<(u64, f64, f64)> = text
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[5].parse().unwrap(), f[27].parse().unwrap())
        })
        .collect();
    assert_eq!(logged.len(), 2501);
    assert_eq!(seen, logged, "every tick seen, in order, as logged (tick, pz, cmd1)");
}

/// docs/messages.md (generated, and checked equal to the code by tests/world_files.rs) states
/// the whole contract: every topic's layout, `FlightPhase` and `ObserverAck` included, the
/// start condition, timeouts, overflow, signals, `armed` and observers.
#[test]
fn the_message_reference_states_every_topic_and_the_whole_contract() {
    use rotorsim::transport::Topic;
    let doc = rotorsim::messages::layout_markdown();
    for topic in [
        Topic::Clock,
        Topic::Imu,
        Topic::Baro,
        Topic::Mag,
        Topic::Gps,
        Topic::Range,
        Topic::Esc,
        Topic::Odometry,
        Topic::Estimate,
        Topic::Motors,
        Topic::Phase,
    ] {
        assert!(
            doc.contains(&format!("Topic `{}`", topic.name())),
            "{} has a layout",
            topic.name()
        );
    }
    assert!(doc.contains("Topic `_world/observer_ack`"));
    for section in [
        "### Quality of service",
        "### Overflow",
        "### Start condition",
        "### Timeouts and stalls",
        "### Signals",
        "### Motor commands: `armed`",
        "### Observers",
    ] {
        assert!(doc.contains(section), "{section}");
    }
    for fact in [
        "20 s; SIGINT, SIGTERM or SIGHUP end the wait at once",
        "subscriber buffer 16 samples",
        "overwrites the oldest",
        "2 × `command_timeout`",
    ] {
        assert!(doc.contains(fact), "{fact}");
    }
}
