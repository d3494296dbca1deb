//! The free-flight fast path (a step in which no vehicle can reach anything skips rapier's
//! pipeline) changes nothing: each scenario below is run with it on and off, and every step's
//! full state (bits), every contact event and every ray cast must agree, while the fast path
//! must actually have carried a good part of the run and handed over to rapier before each
//! contact.

mod common;
use common::*;
use rotorsim::math::{Transform, Vec3, STANDARD_GRAVITY};
use rotorsim::shape::{Geometry, PlacedShape};
use rotorsim::sim::{ContactEvent, Sim};
use rotorsim::world::{EventKind, Obstacle, ScheduledEvent, VehicleSpec, WorldBuilder};

fn obstacle(name: &str, xyz: [f64; 3], rpy: [f64; 3], geometry: Geometry, restitution: f64) -> Obstacle {
    Obstacle {
        shape: PlacedShape {
            name: name.into(),
            pose: Transform::from_xyz_rpy(xyz, rpy),
            geometry,
        },
        friction: 0.6,
        restitution,
        movable: false,
    }
}

fn slab(half: [f64; 3]) -> Geometry {
    Geometry::Box {
        half_extents: Vec3::new(half[0], half[1], half[2]),
    }
}

/// Everything one step shows of the world: every vehicle's state bits and rotor speeds, and
/// ray casts down from each vehicle and sideways through the scene (other vehicles included).
fn observe(sim: &Sim) -> Vec<u64> {
    let mut out = Vec::new();
    for v in sim.vehicles() {
        let s = v.state();
        out.extend(s.position_w.iter().map(|x| x.to_bits()));
        out.extend(s.velocity_w.iter().map(|x| x.to_bits()));
        out.extend([s.q_wb.w, s.q_wb.i, s.q_wb.j, s.q_wb.k].iter().map(|x| x.to_bits()));
        out.extend(s.omega_b.iter().map(|x| x.to_bits()));
        out.extend(v.rotor_speeds().iter().map(|x| x.to_bits()));
        out.extend(v.last_step_accel_w().iter().map(|x| x.to_bits()));
        let down = sim.cast_ray(&s.position_w, &Vec3::new(0.0, 0.0, -1.0), 40.0, Some(v.index()));
        let side = sim.cast_ray(&(s.position_w - Vec3::new(6.0, 0.0, 0.0)), &Vec3::x(), 12.0, None);
        for hit in [down, side] {
            out.push(hit.map_or(u64::MAX, f64::to_bits));
        }
    }
    out
}

struct Run {
    states: Vec<Vec<u64>>,
    events: Vec<ContactEvent>,
    fast_steps: u64,
}

fn run_with(world: &WorldBuilder, steps: u64, fast: bool, sleeping: bool, mut drive: impl FnMut(&mut Sim)) -> Run {
    let mut sim = Sim::new(world.build().expect("a valid world")).expect("sim builds");
    sim.set_fast_path(fast);
    sim.set_sleeping(sleeping);
    let mut states = vec![observe(&sim)];
    let mut events = Vec::new();
    for _ in 0..steps {
        drive(&mut sim);
        sim.step();
        events.extend_from_slice(sim.contact_events());
        states.push(observe(&sim));
    }
    Run {
        states,
        events,
        fast_steps: sim.fast_path_steps(),
    }
}

/// Runs `world` with the fast path on and off, with and without sleeping at rest, and checks
/// that the fast path changes nothing, step by step; returns the contact events and how many
/// steps the fast path took (without sleeping).
fn same_either_way(
    name: &str,
    world: &WorldBuilder,
    steps: u64,
    drive: impl Fn(&mut Sim) + Copy,
) -> (Vec<ContactEvent>, u64) {
    let mut result = None;
    for sleeping in [false, true] {
        let on = run_with(world, steps, true, sleeping, drive);
        let off = run_with(world, steps, false, sleeping, drive);
        assert_eq!(off.fast_steps, 0, "{name}: the fast path was off");
        for (k, (a, b)) in on.states.iter().zip(&off.states).enumerate() {
            if a != b {
                let diff: Vec<(usize, f64, f64)> = a
                    .iter()
                    .zip(b)
                    .enumerate()
                    .filter(|(_, (x, y))| x != y)
                    .map(|(i, (x, y))| (i, f64::from_bits(*x), f64::from_bits(*y)))
                    .collect();
                panic!("{name} (sleeping {sleeping}): the state differs at tick {k} with the fast path on: {diff:?}");
            }
        }
        assert_eq!(on.events, off.events, "{name} (sleeping {sleeping}): contact events");
        let ticks: Vec<u64> = on.events.iter().map(|e| e.tick).collect();
        eprintln!(
            "{name} (sleeping {sleeping}): {} of {steps} steps on the fast path; contacts began at ticks {ticks:?}",
            on.fast_steps
        );
        result.get_or_insert((on.events, on.fast_steps));
    }
    result.expect("two runs")
}

/// The names of what each contact event touched.
fn others(events: &[ContactEvent], world: &WorldBuilder) -> Vec<String> {
    let sim = Sim::new(world.build().unwrap()).unwrap();
    events.iter().map(|e| sim.body_name(e.other).to_string()).collect()
}

#[test]
fn flown_into_a_wall_and_onto_a_thin_plate_it_gives_the_same_contacts_and_states() {
    // At 1.6 m with rotors off, thrown at 9 m/s towards a wall 4 m away; it bounces off and
    // falls onto a 6 mm plate on posts below its path.
    let mut w = builder_with(x_quad(), Vec3::new(0.0, 0.0, 2.6), false, true);
    w.vehicles_mut()[0].velocity_w = Vec3::new(9.0, 0.3, 2.0);
    w.vehicles_mut()[0].omega_b = Vec3::new(0.4, -0.8, 1.5);
    w.obstacle(obstacle(
        "wall",
        [4.5, 0.0, 2.0],
        [0.0, 0.0, 0.3],
        slab([0.05, 3.0, 2.0]),
        0.3,
    ));
    w.obstacle(obstacle(
        "plate",
        [2.6, 0.0, 0.8],
        [0.0, 0.0, 0.0],
        slab([1.6, 2.5, 0.003]),
        0.0,
    ));
    let (events, fast) = same_either_way("wall and plate", &w, 2500, |_| {});
    let names = others(&events, &w);
    assert!(names.iter().any(|n| n == "wall"), "it hits the wall: {names:?}");
    assert!(names.iter().any(|n| n == "plate"), "then the plate: {names:?}");
    assert!(
        fast > 300,
        "the fast path carried the flight to the wall ({fast} steps)"
    );
    let first_contact = events.iter().map(|e| e.tick).min().unwrap();
    assert!(
        first_contact > 300,
        "the first contact came after the free flight ({first_contact})"
    );
}

#[test]
fn through_a_thin_pole_at_speed_and_down_to_the_ground_it_is_the_same() {
    // A 1 cm pole straight ahead at 15 m/s (0.015 m per step: less than the pole is thick
    // plus the vehicle's legs), then the ground.
    let mut w = builder_with(x_quad(), Vec3::new(-8.0, 0.05, 1.2), false, true);
    w.vehicles_mut()[0].velocity_w = Vec3::new(15.0, 0.0, 1.0);
    w.obstacle(obstacle(
        "pole",
        [0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0],
        Geometry::Cylinder {
            radius: 0.01,
            half_length: 1.0,
        },
        0.1,
    ));
    let (events, fast) = same_either_way("pole", &w, 2000, |_| {});
    let names = others(&events, &w);
    assert!(names.iter().any(|n| n == "pole"), "it hits the pole: {names:?}");
    assert!(names.iter().any(|n| n == "ground"), "then the ground: {names:?}");
    assert!(fast > 200, "fast path steps: {fast}");
}

#[test]
fn two_vehicles_flown_into_each_other_report_the_same_contact() {
    let mut w = builder_with(x_quad(), Vec3::new(-3.0, 0.0, 4.0), true, true);
    w.vehicle(VehicleSpec::new(
        "other",
        x_quad(),
        Vec3::new(3.0, 0.04, 4.02),
        STANDARD_GRAVITY,
        true,
    ));
    w.vehicles_mut()[0].velocity_w = Vec3::new(4.0, 0.0, 0.0);
    w.vehicles_mut()[1].velocity_w = Vec3::new(-4.0, 0.0, 0.0);
    let (events, fast) = same_either_way("head-on", &w, 1500, |_| {});
    assert!(
        events
            .iter()
            .any(|e| e.other == rotorsim::sim::Body::Vehicle(1) && e.vehicle == 0),
        "vehicle 0 reports touching vehicle 1: {events:?}"
    );
    assert!(fast > 400, "fast path steps: {fast}");
}

#[test]
fn a_moving_obstacle_swept_into_a_hovering_vehicle_is_the_same() {
    let mut w = builder_with(x_quad(), Vec3::new(0.0, 0.0, 3.0), true, true);
    w.obstacle(obstacle(
        "door",
        [-5.0, 0.0, 3.0],
        [0.0, 0.0, 0.0],
        slab([0.1, 1.0, 1.0]),
        0.2,
    ));
    w.event(ScheduledEvent {
        tick: 100,
        kind: EventKind::MoveObstacle {
            obstacle: 0,
            target: Transform::from_xyz_rpy([4.0, 0.0, 3.0], [0.0, 0.0, 0.5]),
            end_tick: 1400,
        },
    });
    let (events, fast) = same_either_way("moving door", &w, 1800, |_| {});
    let names = others(&events, &w);
    assert!(names.iter().any(|n| n == "door"), "the door hits it: {names:?}");
    assert!(fast > 300, "fast path steps: {fast}");
}

#[test]
fn taking_off_flying_and_landing_under_changing_commands_is_the_same() {
    // From the ground: full thrust, a tumbling random walk of commands high up, then the
    // rotors cut so it falls back onto the ground.
    let w = builder_with(x_quad(), Vec3::new(0.0, 0.0, 0.12), false, true);
    let drive = |sim: &mut Sim| {
        let k = sim.tick();
        let cmd = match k {
            0..=1199 => [1250.0; 4],
            1200..=1999 => {
                let s = (k as f64 * 0.013).sin();
                [1150.0 + 200.0 * s, 1150.0 - 200.0 * s, 1100.0, 1180.0]
            }
            _ => [0.0; 4],
        };
        sim.set_motor_commands(0, &cmd).unwrap();
    };
    let (events, fast) = same_either_way("take-off and landing", &w, 4500, drive);
    assert!(
        events
            .iter()
            .filter(|e| e.tick > 2000)
            .any(|e| e.other == rotorsim::sim::Body::Ground),
        "it lands: {events:?}"
    );
    assert!(fast > 500, "fast path steps: {fast}");
}
