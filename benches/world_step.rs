//! µs per world step (1 kHz physics, the reference quad): (a) flying at hover, (b) resting on
//! the ground with motors off, (c) flying among 100 static obstacles, (d) tumbling under
//! changing commands, (e) 1, 10 and 100 vehicles hovering 3 m apart; (a), (b) and (e) also
//! through rapier every step (`_rapier`: fast path off, sleeping off), the path before the
//! fast path and sleeping, measured in the same run. Run: `cargo bench --bench world_step`.

use criterion::{criterion_group, criterion_main, Criterion};
use rotorsim::math::{Transform, Vec3, STANDARD_GRAVITY};
use rotorsim::model::load_vehicle;
use rotorsim::shape::{Geometry, PlacedShape};
use rotorsim::sim::Sim;
use rotorsim::world::{Obstacle, VehicleSpec, WorldModel};

fn world(z: f64, hover: bool, obstacles: usize) -> WorldModel {
    swarm(1, z, hover, obstacles)
}

/// `vehicles` reference quads on a 3 m grid at height `z`, and `obstacles` boxes.
fn swarm(vehicles: usize, z: f64, hover: bool, obstacles: usize) -> WorldModel {
    let model = load_vehicle(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/x_quad.urdf"
    )))
    .unwrap();
    let mut w = WorldModel::builder("bench", 0.001).unwrap();
    let side = (vehicles as f64).sqrt().ceil() as usize;
    for k in 0..vehicles {
        let (i, j) = ((k % side) as f64, (k / side) as f64);
        w.vehicle(VehicleSpec::new(
            &format!("quad{k}"),
            model.clone(),
            Vec3::new(3.0 * i, 3.0 * j, z),
            STANDARD_GRAVITY,
            hover,
        ));
    }
    for k in 0..obstacles {
        // A 10 × 10 grid of 1 m boxes, 4 m apart, the vehicle hovering in a free cell.
        let (i, j) = ((k % 10) as f64 - 4.5, (k / 10) as f64 - 4.5);
        w.obstacle(Obstacle {
            shape: PlacedShape {
                name: format!("box{k}"),
                pose: Transform::from_xyz_rpy([4.0 * i, 4.0 * j, 0.5], [0.0, 0.0, 0.0]),
                geometry: Geometry::Box {
                    half_extents: Vec3::repeat(0.5),
                },
            },
            friction: 0.8,
            restitution: 0.0,
            movable: false,
        });
    }
    w.build().unwrap()
}

/// A simulation of `world`; `rapier`: every step through rapier (fast path and sleeping off).
fn sim(world: WorldModel, rapier: bool) -> Sim {
    let mut sim = Sim::new(world).unwrap();
    sim.set_fast_path(!rapier);
    sim.set_sleeping(!rapier);
    sim
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("world_step");
    for rapier in [false, true] {
        let tag = if rapier { "_rapier" } else { "" };
        let mut flying = sim(world(5.0, true, 0), rapier);
        g.bench_function(format!("flying{tag}"), |b| b.iter(|| flying.step()));
        let mut resting = sim(world(0.12, false, 0), rapier);
        for _ in 0..2000 {
            resting.step();
        }
        let v = resting.vehicle(0).expect("a vehicle of the world");
        assert!(
            v.in_contact() && v.asleep() != rapier,
            "resting (asleep unless through rapier)"
        );
        g.bench_function(format!("resting{tag}"), |b| b.iter(|| resting.step()));
    }
    let mut cluttered = sim(world(1.0, true, 100), false);
    g.bench_function("flying_100_obstacles", |b| b.iter(|| cluttered.step()));
    let mut tumbling = sim(world(1e6, true, 0), false);
    let mut k = 0u64;
    g.bench_function("tumbling", |b| {
        b.iter(|| {
            k += 1;
            if k.is_multiple_of(4) {
                let s = (k as f64 * 0.01).sin();
                tumbling
                    .set_motor_commands(0, &[1200.0 + 500.0 * s, 1200.0 - 500.0 * s, 1100.0, 1300.0])
                    .unwrap();
            }
            tumbling.step()
        })
    });
    for n in [1, 10, 100] {
        for rapier in [false, true] {
            let tag = if rapier { "_rapier" } else { "" };
            let mut many = sim(swarm(n, 5.0, true, 0), rapier);
            g.bench_function(format!("vehicles_{n}{tag}"), |b| b.iter(|| many.step()));
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
