//! A world assembled in code gets the same checks as a world file (the builder refuses what
//! cannot be simulated, by vehicle and field), and the simulation never panics on a bad index:
//! accessors return `None` and setters an error for a vehicle or rotor the world does not
//! have, and nothing changes then.

mod common;

use common::{repo_path, x_quad, DT};
use rotorsim::math::{Vec3, STANDARD_GRAVITY};
use rotorsim::sim::{Body, RigidState, Sim, SimError};
use rotorsim::world::{VehicleSpec, WorldModel};

fn world_with(spec: VehicleSpec) -> Result<WorldModel, rotorsim::world::WorldError> {
    let mut w = WorldModel::builder("api", DT).unwrap();
    w.vehicle(spec);
    w.build()
}

fn hovering_quad() -> VehicleSpec {
    VehicleSpec::new("quad", x_quad(), Vec3::new(0.0, 0.0, 2.0), STANDARD_GRAVITY, true)
}

#[test]
fn a_vehicle_spec_that_cannot_be_simulated_is_refused_by_name_and_field() {
    let mut short = hovering_quad();
    short.rotor_speeds.pop();
    let e = world_with(short).expect_err("refused");
    assert_eq!(e.field(), Some("vehicles[0].rotor_speeds"));
    assert_eq!(e.to_string(), "<api>: vehicles[0].rotor_speeds: 3 values for 4 rotors");

    let mut fast = hovering_quad();
    fast.rotor_speeds[2] = f64::NAN;
    let e = world_with(fast).expect_err("refused");
    assert!(e.to_string().contains("rotor 2: NaN rad/s"), "{e}");

    let mut moving = hovering_quad();
    moving.velocity_w.x = f64::INFINITY;
    let e = world_with(moving).expect_err("refused");
    assert!(e.to_string().contains("vehicles[0].velocity: must be finite"), "{e}");

    // A loaded world changed through its builder is checked again.
    let loaded = WorldModel::load(&repo_path("worlds/hover.toml")).unwrap();
    let mut variation = loaded.to_builder();
    variation.vehicles_mut()[0].rotor_speeds.push(0.0);
    let e = variation.build().expect_err("refused");
    assert!(e.to_string().contains("rotor_speeds: 5 values for 4 rotors"), "{e}");
}

#[test]
fn accessors_and_setters_for_a_missing_vehicle_or_rotor_refuse_and_change_nothing() {
    let mut sim = Sim::new(world_with(hovering_quad()).unwrap()).unwrap();
    assert!(sim.vehicle(1).is_none());
    assert!(sim.vehicle_named("other").is_none());
    assert!(sim.obstacle_pose(0).is_none());
    assert_eq!(sim.set_motor_commands(1, &[0.0; 4]), Err(SimError::NoVehicle(1)));
    assert_eq!(sim.set_rotor_failed(1, 0, true), Err(SimError::NoVehicle(1)));
    assert!(matches!(
        sim.set_rotor_failed(0, 4, true),
        Err(SimError::NoRotor {
            rotor: 4,
            rotors: 4,
            ..
        })
    ));
    let before = sim.vehicle(0).unwrap().state();
    let bad = RigidState {
        position_w: Vec3::new(f64::NAN, 0.0, 0.0),
        ..before
    };
    assert!(sim.set_vehicle_state(0, &bad).is_err());
    assert!(sim.set_vehicle_state(3, &before).is_err());
    let v = sim.vehicle(0).unwrap();
    assert_eq!(v.state(), before, "refused calls change nothing");
    assert_eq!(v.rotor_failed(), &[false; 4]);
    assert_eq!(v.spec().name, "quad");
    assert_eq!(sim.vehicles().count(), 1);
}

#[test]
fn contact_events_name_the_other_body_by_a_typed_id_resolved_on_request() {
    let world = WorldModel::load(&repo_path("worlds/obstacles.toml")).unwrap();
    let sim = Sim::new(world).unwrap();
    assert_eq!(sim.body_name(Body::Ground), "ground");
    assert_eq!(sim.body_name(Body::Vehicle(0)), sim.world().vehicles()[0].name);
    assert_eq!(sim.body_name(Body::Obstacle(0)), sim.world().obstacles()[0].shape.name);
    assert_eq!(sim.body_name(Body::Obstacle(999)), "?");
}

#[test]
fn a_builder_tells_its_step_gravity_and_vehicles_so_events_can_be_aimed() {
    let mut b = WorldModel::builder("api", DT).unwrap();
    assert_eq!(b.dt_ns(), 1_000_000);
    assert_eq!(b.gravity(), Vec3::new(0.0, 0.0, -STANDARD_GRAVITY));
    assert_eq!(b.vehicle_index("quad"), None);
    b.vehicle(hovering_quad());
    assert_eq!(b.vehicle_index("quad"), Some(0));
    let loaded = WorldModel::load(&repo_path("worlds/hover.toml")).unwrap();
    assert_eq!(loaded.to_builder().dt_ns(), loaded.dt_ns());
}
