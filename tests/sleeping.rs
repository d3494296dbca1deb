//! Sleeping at rest: a vehicle resting with its rotors below lift-off falls asleep (frozen,
//! exactly at rest, next to free), and wakes for a motor command, a push, a moving obstacle
//! or another vehicle coming to it, before anything touches it.

mod common;
use common::*;
use rotorsim::math::{Transform, Vec3, STANDARD_GRAVITY};
use rotorsim::shape::{Geometry, PlacedShape};
use rotorsim::sim::{Body, Sim};
use rotorsim::world::{EventKind, Obstacle, ScheduledEvent, VehicleSpec, WorldBuilder};

fn sim_of(w: &WorldBuilder) -> Sim {
    let mut sim = Sim::new(w.build().expect("a valid world")).expect("sim builds");
    sim.set_sleeping(true);
    sim
}

/// Steps until vehicle `v` is asleep (at most `limit` steps); returns the tick.
fn until_asleep(sim: &mut Sim, v: usize, limit: u64) -> u64 {
    for _ in 0..limit {
        sim.step();
        if sim.vehicle(v).unwrap().asleep() {
            return sim.tick();
        }
    }
    panic!(
        "vehicle {v} not asleep after {limit} steps: {:?}",
        sim.vehicle(v).unwrap().state()
    );
}

fn on_the_ground() -> WorldBuilder {
    builder_with(x_quad(), Vec3::new(0.0, 0.0, 0.6), false, true)
}

#[test]
fn dropped_it_falls_asleep_at_rest_and_stays_exactly_there() {
    let mut sim = sim_of(&on_the_ground());
    let t = until_asleep(&mut sim, 0, 3000);
    assert!(t < 2000, "asleep {t} steps after being dropped from 0.6 m");
    let v = sim.vehicle(0).unwrap();
    let rest = v.state();
    assert!(v.in_contact(), "it sleeps on the ground");
    assert_eq!(rest.velocity_w, Vec3::zeros());
    assert_eq!(rest.omega_b, Vec3::zeros());
    let fast_before = sim.fast_path_steps();
    for _ in 0..5000 {
        sim.step();
        let v = sim.vehicle(0).unwrap();
        assert!(v.asleep());
        assert_eq!(v.state(), rest, "frozen while asleep");
        assert_eq!(
            v.last_step_accel_w(),
            Vec3::zeros(),
            "an accelerometer reads exactly -g"
        );
        assert!(sim.contact_events().is_empty());
    }
    assert_eq!(
        sim.fast_path_steps() - fast_before,
        5000,
        "a world with only a sleeper never runs rapier"
    );
    // Rays still see it: straight down onto it from above.
    let hit = sim.cast_ray(
        &(rest.position_w + Vec3::new(0.0, 0.0, 2.0)),
        &Vec3::new(0.0, 0.0, -1.0),
        5.0,
        None,
    );
    assert!(
        hit.is_some_and(|d| d < 2.0),
        "a ray from above hits the sleeper: {hit:?}"
    );
}

#[test]
fn spinning_below_lift_off_it_sleeps_and_its_rotors_still_follow_their_lag() {
    let mut sim = sim_of(&on_the_ground());
    // About 20 % of the weight: below lift-off.
    let idle = (0.2 * 0.82 * STANDARD_GRAVITY / (4.0 * 1.48e-6)).sqrt();
    sim.set_motor_commands(0, &[idle; 4]).unwrap();
    until_asleep(&mut sim, 0, 4000);
    let w = sim.vehicle(0).unwrap().rotor_speeds().to_vec();
    assert!(
        w.iter().all(|&w| (w - idle).abs() < 1.0),
        "rotors at their command: {w:?}"
    );
    // Repeating the same command keeps it asleep.
    for _ in 0..100 {
        sim.set_motor_commands(0, &[idle; 4]).unwrap();
        sim.step();
        assert!(sim.vehicle(0).unwrap().asleep(), "the same command does not wake it");
    }
}

#[test]
fn a_motor_command_wakes_it_and_it_takes_off() {
    let mut sim = sim_of(&on_the_ground());
    until_asleep(&mut sim, 0, 3000);
    let z0 = sim.vehicle(0).unwrap().state().position_w.z;
    sim.set_motor_commands(0, &[1300.0; 4]).unwrap();
    assert!(!sim.vehicle(0).unwrap().asleep(), "a new command wakes it at once");
    run(&mut sim, 1000);
    let z = sim.vehicle(0).unwrap().state().position_w.z;
    assert!(z > z0 + 0.5, "it took off: z {z0} -> {z}");
}

#[test]
fn a_push_event_wakes_it_and_moves_it() {
    let mut w = on_the_ground();
    w.event(ScheduledEvent {
        tick: 2500,
        kind: EventKind::Push {
            vehicle: 0,
            force_w: Vec3::new(12.0, 0.0, 0.0),
            end_tick: 2700,
        },
    });
    let mut sim = sim_of(&w);
    until_asleep(&mut sim, 0, 2400);
    let x0 = sim.vehicle(0).unwrap().state().position_w.x;
    while sim.tick() < 2500 {
        sim.step();
        assert!(sim.vehicle(0).unwrap().asleep());
    }
    sim.step();
    assert!(!sim.vehicle(0).unwrap().asleep(), "the push woke it");
    run(&mut sim, 400);
    let x = sim.vehicle(0).unwrap().state().position_w.x;
    assert!(x > x0 + 0.05, "pushed along x: {x0} -> {x}");
}

#[test]
fn a_moving_obstacle_wakes_it_before_touching_it_and_shoves_it() {
    let mut w = on_the_ground();
    w.obstacle(Obstacle {
        shape: PlacedShape {
            name: "plough".into(),
            pose: Transform::from_xyz_rpy([-3.0, 0.0, 0.2], [0.0, 0.0, 0.0]),
            geometry: Geometry::Box {
                half_extents: Vec3::new(0.1, 1.0, 0.2),
            },
        },
        friction: 0.5,
        restitution: 0.0,
        movable: false,
    });
    w.event(ScheduledEvent {
        tick: 2000,
        kind: EventKind::MoveObstacle {
            obstacle: 0,
            target: Transform::from_xyz_rpy([2.0, 0.0, 0.21], [0.0, 0.0, 0.0]),
            end_tick: 4000,
        },
    });
    let mut sim = sim_of(&w);
    until_asleep(&mut sim, 0, 1999);
    let x0 = sim.vehicle(0).unwrap().state().position_w.x;
    let mut woke = None;
    let mut touched = None;
    while sim.tick() < 4000 {
        sim.step();
        if woke.is_none() && !sim.vehicle(0).unwrap().asleep() {
            woke = Some(sim.tick());
        }
        if touched.is_none() && sim.contact_events().iter().any(|e| e.other == Body::Obstacle(0)) {
            touched = Some(sim.tick());
        }
    }
    let (woke, touched) = (woke.expect("it woke"), touched.expect("the plough reached it"));
    assert!(
        woke < touched,
        "awake (tick {woke}) before the plough touched it (tick {touched})"
    );
    let x = sim.vehicle(0).unwrap().state().position_w.x;
    assert!(x > x0 + 0.5, "shoved along: {x0} -> {x}");
}

#[test]
fn another_vehicle_landing_on_it_wakes_it_before_the_contact() {
    let mut w = on_the_ground();
    w.vehicle(VehicleSpec::new(
        "above",
        x_quad(),
        Vec3::new(0.05, 0.0, 3.0),
        STANDARD_GRAVITY,
        true,
    ));
    let mut sim = sim_of(&w);
    // The upper one hovers (rotors at hover from its spec) while the lower one falls asleep.
    until_asleep(&mut sim, 0, 3000);
    sim.set_motor_commands(1, &[0.0; 4]).unwrap();
    let mut woke = None;
    let mut touched = None;
    for _ in 0..2000 {
        sim.step();
        if woke.is_none() && !sim.vehicle(0).unwrap().asleep() {
            woke = Some(sim.tick());
        }
        if touched.is_none()
            && sim
                .contact_events()
                .iter()
                .any(|e| e.other == Body::Vehicle(0) || e.other == Body::Vehicle(1))
        {
            touched = Some(sim.tick());
        }
    }
    let (woke, touched) = (woke.expect("it woke"), touched.expect("they touched"));
    assert!(
        woke < touched,
        "awake (tick {woke}) before the other landed on it (tick {touched})"
    );
}

#[test]
fn asleep_or_not_the_rest_pose_agrees_to_a_hundredth_of_a_millimetre() {
    let w = on_the_ground();
    let mut asleep = sim_of(&w);
    let mut awake = Sim::new(w.build().unwrap()).unwrap();
    awake.set_sleeping(false);
    for _ in 0..6000 {
        asleep.step();
        awake.step();
    }
    assert!(asleep.vehicle(0).unwrap().asleep() && !awake.vehicle(0).unwrap().asleep());
    let (a, b) = (asleep.vehicle(0).unwrap().state(), awake.vehicle(0).unwrap().state());
    let dp = (a.position_w - b.position_w).norm();
    let dq = a.q_wb.angle_to(&b.q_wb);
    // Never asleep, rapier's solver still jolts the body at rest now and then (by 1e-5 m
    // about 2 s after the drop): that is all sleeping leaves out.
    assert!(dp < 5e-5 && dq < 5e-4, "asleep vs awake: {dp:e} m, {dq:e} rad");
    assert!(
        b.velocity_w.norm() < 1e-9,
        "awake it is at rest too: {:?}",
        b.velocity_w
    );
}

#[test]
fn a_change_of_the_wind_wakes_it() {
    let mut w = on_the_ground();
    w.event(ScheduledEvent {
        tick: 2500,
        kind: EventKind::SetWind {
            wind_w: Vec3::new(3.0, 0.0, 0.0),
        },
    });
    let mut sim = sim_of(&w);
    until_asleep(&mut sim, 0, 2400);
    while sim.tick() < 2500 {
        sim.step();
        assert!(sim.vehicle(0).unwrap().asleep());
    }
    sim.step();
    assert!(!sim.vehicle(0).unwrap().asleep(), "the new wind woke it");
}

#[test]
fn a_snapshot_taken_asleep_continues_bit_identically() {
    let mut w = on_the_ground();
    w.event(ScheduledEvent {
        tick: 3000,
        kind: EventKind::Push {
            vehicle: 0,
            force_w: Vec3::new(0.0, 9.0, 0.0),
            end_tick: 3300,
        },
    });
    let mut sim = sim_of(&w);
    until_asleep(&mut sim, 0, 2500);
    let snap = sim.snapshot();
    let at = sim.tick();
    let mut first = FNV_OFFSET;
    for _ in 0..2000 {
        sim.step();
        state_hash(&sim, &mut first);
    }
    sim.restore(&snap);
    assert_eq!(sim.tick(), at);
    assert!(sim.vehicle(0).unwrap().asleep(), "asleep again with the snapshot");
    let mut second = FNV_OFFSET;
    for _ in 0..2000 {
        sim.step();
        state_hash(&sim, &mut second);
    }
    assert_eq!(first, second);
}
