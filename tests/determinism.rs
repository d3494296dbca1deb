//! Determinism as a contract: the same scenario gives bit-identical states (compared through
//! `to_bits`), a snapshot restored mid-run continues bit-identically, and checked-in golden
//! hashes make any change of the physics visible in review.
//!
//! If a golden hash changes on purpose (a physics change), update the constant and say why in
//! the commit message; the failure message prints the new value.

mod common;
use common::*;
use rand::{Rng, SeedableRng};
use rotorsim::math::{Transform, Vec3};
use rotorsim::shape::{Geometry, PlacedShape};
use rotorsim::sim::Sim;
use rotorsim::world::Obstacle;

const GOLDEN_COLLISION: u64 = 0x2cccbcc3b3d05fbb;
/// Snapshot time: while the collision scenario is touching the wall. Its wall contacts are
/// impacts one step long (restitution 0.2): the steps ending at ticks 271 and 364 (the vehicle
/// is clear of the wall at 300); the snapshot is taken at the end of the first.
const SNAPSHOT_TICK: u64 = 271;
const GOLDEN_AGGRESSIVE: u64 = 0x1aa32c4d1bac0e6e;

/// x_quad thrown at 5 m/s into a wall at an angle, then falling to the ground, 2 s.
fn collision_scenario() -> Sim {
    let mut w = builder_with(x_quad(), Vec3::new(0.0, 0.0, 1.5), false, true);
    w.obstacle(Obstacle {
        shape: PlacedShape {
            name: "wall".into(),
            pose: Transform::from_xyz_rpy([1.5, 0.3, 1.5], [0.0, 0.0, 0.4]),
            geometry: Geometry::Box {
                half_extents: Vec3::new(0.05, 2.0, 1.5),
            },
        },
        friction: 0.6,
        restitution: 0.2,
        movable: false,
    });
    w.vehicles_mut()[0].velocity_w = Vec3::new(5.0, 0.5, 1.0);
    w.vehicles_mut()[0].omega_b = Vec3::new(0.5, -1.0, 2.0);
    Sim::new(w.build().unwrap()).unwrap()
}

/// x500 under a seeded random walk of rotor commands at 250 Hz, 2 s, no ground.
fn aggressive_scenario() -> (Sim, rand_chacha::ChaCha8Rng) {
    let w = world_with(x500(), Vec3::new(0.0, 0.0, 100.0), true, false);
    (Sim::new(w).unwrap(), rand_chacha::ChaCha8Rng::seed_from_u64(42))
}

fn drive(sim: &mut Sim, rng: &mut Option<rand_chacha::ChaCha8Rng>, steps: u64) {
    for _ in 0..steps {
        if let Some(rng) = rng.as_mut() {
            if sim.tick().is_multiple_of(4) {
                let cmd: Vec<f64> = sim
                    .vehicle(0)
                    .unwrap()
                    .motor_commands()
                    .to_vec()
                    .iter()
                    .map(|c| (c + rng.random_range(-150.0..150.0)).clamp(300.0, 1000.0))
                    .collect();
                sim.set_motor_commands(0, &cmd).unwrap();
            }
        }
        sim.step();
    }
}

fn hash_of_run(mut sim: Sim, mut rng: Option<rand_chacha::ChaCha8Rng>) -> u64 {
    let mut h = FNV_OFFSET;
    for _ in 0..2000 {
        drive(&mut sim, &mut rng, 1);
        state_hash(&sim, &mut h);
    }
    h
}

#[test]
fn the_same_scenario_twice_is_bit_identical() {
    assert_eq!(
        hash_of_run(collision_scenario(), None),
        hash_of_run(collision_scenario(), None)
    );
    let (a, ra) = aggressive_scenario();
    let (b, rb) = aggressive_scenario();
    assert_eq!(hash_of_run(a, Some(ra)), hash_of_run(b, Some(rb)));
}

#[test]
fn a_restored_snapshot_continues_bit_identically() {
    for aggressive in [false, true] {
        let (mut sim, mut rng) = if aggressive {
            let (s, r) = aggressive_scenario();
            (s, Some(r))
        } else {
            (collision_scenario(), None)
        };
        // Mid-run (in the collision scenario: in the step it hits the wall).
        drive(&mut sim, &mut rng, SNAPSHOT_TICK);
        assert_eq!(
            sim.vehicle(0).unwrap().in_contact(),
            !aggressive,
            "in contact at the snapshot only in the collision scenario"
        );
        let snap = sim.snapshot();
        let rng_at_snap = rng.clone();
        drive(&mut sim, &mut rng, 700);
        let mut first = FNV_OFFSET;
        state_hash(&sim, &mut first);
        // Wander off, then come back.
        drive(&mut sim, &mut rng, 123);
        sim.restore(&snap);
        let mut rng = rng_at_snap;
        assert_eq!(sim.tick(), SNAPSHOT_TICK);
        assert_eq!(
            sim.vehicle(0).unwrap().in_contact(),
            !aggressive,
            "the contact is restored with the snapshot"
        );
        drive(&mut sim, &mut rng, 700);
        let mut second = FNV_OFFSET;
        state_hash(&sim, &mut second);
        assert_eq!(first, second, "aggressive = {aggressive}");
    }
}

#[test]
fn the_collision_scenario_hits_the_wall_and_the_ground() {
    let mut sim = collision_scenario();
    let mut hit = Vec::new();
    let mut in_contact_at_snapshot = None;
    for _ in 0..2000 {
        sim.step();
        hit.extend(
            sim.contact_events()
                .iter()
                .map(|e| (e.tick, sim.body_name(e.other).to_string())),
        );
        if sim.tick() == SNAPSHOT_TICK {
            in_contact_at_snapshot = Some(sim.vehicle(0).unwrap().in_contact());
        }
    }
    let first_wall = hit.iter().find(|h| h.1 == "wall").expect("hits the wall").0;
    assert!(
        first_wall < SNAPSHOT_TICK,
        "the snapshot is taken after the wall contact began ({first_wall})"
    );
    // Still touching it at the snapshot: in contact in the step that ends there, and not with the
    // ground, which it has not reached yet.
    assert_eq!(
        in_contact_at_snapshot,
        Some(true),
        "in contact at the snapshot (tick {SNAPSHOT_TICK}): {hit:?}"
    );
    let first_ground = hit.iter().find(|h| h.1 == "ground").map(|h| h.0);
    assert!(
        first_ground.is_none_or(|t| t >= SNAPSHOT_TICK),
        "the contact at the snapshot is the wall: {hit:?}"
    );
    assert!(
        hit.iter().any(|h| h.1 == "ground"),
        "then falls to the ground: {hit:?} final {:?}",
        sim.vehicle(0).unwrap().state()
    );
}

#[test]
fn golden_hashes_of_a_collision_and_an_aggressive_flight() {
    let c = hash_of_run(collision_scenario(), None);
    let (a, r) = aggressive_scenario();
    let g = hash_of_run(a, Some(r));
    assert_eq!(c, GOLDEN_COLLISION, "collision scenario hash is now {c:#018x}");
    assert_eq!(g, GOLDEN_AGGRESSIVE, "aggressive scenario hash is now {g:#018x}");
}
