//! Collisions with rapier's contact solver: landing level at the collider height, no tunnelling
//! through a wall at 10 m/s (with a contact event), and no creep while resting.

mod common;
use common::*;
use rotorsim::math::Vec3;
use rotorsim::shape::{Geometry, PlacedShape};
use rotorsim::world::Obstacle;

/// Height of x_quad's base link origin when its legs stand on the ground, m (legs reach 0.12 m
/// below the origin: centre −0.075, half length 0.045).
const X_QUAD_STANDING_HEIGHT_M: f64 = 0.12;
const LEVEL_TOL_M: f64 = 1e-3;
/// How far past a wall face a collision shape may get at 10 m/s (contact softness), m: five times
/// the 0.2 mm resting penetration the solver is set to allow (`normalized_allowed_linear_error`);
/// measured, the front rotor discs stop 0.3 µm short of the face.
const CONTACT_PENETRATION_TOL_M: f64 = 1e-3;

#[test]
fn dropped_from_1_m_it_comes_to_rest_level_at_its_collider_height() {
    let mut sim = sim_with(
        x_quad(),
        Vec3::new(0.0, 0.0, 1.0 + X_QUAD_STANDING_HEIGHT_M),
        false,
        true,
    );
    let mut touched = false;
    for _ in 0..3000 {
        sim.step();
        touched |= sim
            .contact_events()
            .iter()
            .any(|e| e.other == rotorsim::sim::Body::Ground);
    }
    assert!(touched, "a contact event with the ground was reported");
    let s = sim.vehicle(0).unwrap().state();
    assert!(
        (s.position_w.z - X_QUAD_STANDING_HEIGHT_M).abs() < LEVEL_TOL_M,
        "rest height {} m",
        s.position_w.z
    );
    let tilt = (s.q_wb * Vec3::z()).angle(&Vec3::z()).to_degrees();
    assert!(tilt < 0.1, "level: tilt {tilt} deg");
    assert!(s.velocity_w.norm() < 1e-3 && s.omega_b.norm() < 1e-2, "at rest: {s:?}");
    assert!(sim.vehicle(0).unwrap().in_contact());
}

#[test]
fn resting_with_motors_off_for_60_s_it_does_not_creep() {
    let mut sim = sim_with(
        x_quad(),
        Vec3::new(0.0, 0.0, X_QUAD_STANDING_HEIGHT_M + 0.002),
        false,
        true,
    );
    run(&mut sim, 2000); // settle
    let start = sim.vehicle(0).unwrap().state().position_w;
    let mut max_move: f64 = 0.0;
    for _ in 0..60_000 {
        sim.step();
        max_move = max_move.max((sim.vehicle(0).unwrap().state().position_w - start).norm());
    }
    assert!(max_move < 1e-4, "moved {max_move} m while resting");
}

/// The largest world x of any of `shapes` (in the base link frame) with the base link at `base`, m.
fn front_x(shapes: &[PlacedShape], base: &rotorsim::math::Transform) -> f64 {
    let x_of = |s: &PlacedShape| {
        let t = base.compose(&s.pose);
        // How far local axis `a` reaches along world x per unit length.
        let along = |a: Vec3| (t.rotation * a).x.abs();
        match &s.geometry {
            Geometry::Box { half_extents: h } => {
                t.translation.x + along(Vec3::x()) * h.x + along(Vec3::y()) * h.y + along(Vec3::z()) * h.z
            }
            Geometry::Sphere { radius } => t.translation.x + radius,
            Geometry::Cylinder { radius, half_length } => {
                let a = along(Vec3::z());
                t.translation.x + a * half_length + radius * (1.0 - a * a).max(0.0).sqrt()
            }
            Geometry::Capsule { radius, half_length } => t.translation.x + along(Vec3::z()) * half_length + radius,
            Geometry::Mesh { vertices, .. } => vertices.iter().map(|v| t.apply_point(v).x).fold(f64::MIN, f64::max),
        }
    };
    shapes.iter().map(x_of).fold(f64::MIN, f64::max)
}

#[test]
fn flown_into_a_wall_at_10_m_s_it_does_not_pass_through_and_a_contact_is_reported() {
    let model = without_aero(&x_quad());
    // Level, the vehicle's front (the front rotor discs) is 0.17 m ahead of its origin.
    let level_front = front_x(&model.collision, &rotorsim::math::Transform::IDENTITY);
    assert!(
        (level_front - 0.17).abs() < 1e-3,
        "x_quad's front is {level_front} m ahead of its origin"
    );
    let collision = model.collision.clone();
    let mut w = builder_with(model, Vec3::new(0.0, 0.0, 3.0), true, false);
    // A 5 cm thick wall whose near face is at x = 1 m.
    w.obstacle(Obstacle {
        shape: PlacedShape {
            name: "wall".into(),
            pose: rotorsim::math::Transform::from_xyz_rpy([1.025, 0.0, 3.0], [0.0, 0.0, 0.0]),
            geometry: Geometry::Box {
                half_extents: Vec3::new(0.025, 2.0, 2.0),
            },
        },
        friction: 0.5,
        restitution: 0.0,
        movable: false,
    });
    w.gravity_w(Vec3::zeros());
    w.vehicles_mut()[0].rotor_speeds = vec![0.0; 4];
    w.vehicles_mut()[0].velocity_w = Vec3::new(10.0, 0.0, 0.0);
    let mut sim = rotorsim::sim::Sim::new(w.build().unwrap()).unwrap();
    let mut events = Vec::new();
    let mut max_front: f64 = f64::MIN;
    for _ in 0..500 {
        sim.step();
        events.extend(sim.contact_events().iter().cloned());
        let s = sim.vehicle(0).unwrap().state();
        let base = rotorsim::math::Transform {
            rotation: s.q_wb,
            translation: s.position_w,
        };
        max_front = max_front.max(front_x(&collision, &base));
    }
    // Its collision shapes, wherever the vehicle is and however it turned, stay in front of the wall
    // face, bar the solver's contact softness.
    assert!(
        max_front < 1.0 + CONTACT_PENETRATION_TOL_M,
        "the vehicle's front never passes the wall face: max x = {max_front} m, {:.1} mm in",
        (max_front - 1.0) * 1e3
    );
    assert!(
        sim.vehicle(0).unwrap().state().velocity_w.x <= 1e-6,
        "stopped or bounced: v = {:?}",
        sim.vehicle(0).unwrap().state().velocity_w
    );
    let hit = events
        .iter()
        .find(|e| sim.body_name(e.other) == "wall")
        .expect("a contact event names the wall");
    assert!(
        hit.impulse > 0.0 && hit.normal_w[0] > 0.9,
        "impulse {} normal {:?}",
        hit.impulse,
        hit.normal_w
    );
    assert!(
        (0.95..1.06).contains(&hit.point_w[0]),
        "contact point at the wall face: {:?}",
        hit.point_w
    );
}
