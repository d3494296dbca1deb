//! µs per world step (1 kHz physics, the reference quad): (a) flying at hover, (b) resting on
//! the ground with motors off, (c) flying among 100 static obstacles, (d) tumbling under
//! changing commands. Run: `cargo bench --bench world_step`.

use criterion::{criterion_group, criterion_main, Criterion};
use rotorsim::math::{Transform, Vec3, STANDARD_GRAVITY};
use rotorsim::model::load_vehicle;
use rotorsim::shape::{Geometry, PlacedShape};
use rotorsim::sim::Sim;
use rotorsim::world::{Obstacle, VehicleSpec, WorldModel};

fn world(z: f64, hover: bool, obstacles: usize) -> WorldModel {
    let model = load_vehicle(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/x_quad.urdf"
    )))
    .unwrap();
    let mut w = WorldModel::builder("bench", 0.001).unwrap();
    w.vehicle(VehicleSpec::new(
        "quad",
        model,
        Vec3::new(0.0, 0.0, z),
        STANDARD_GRAVITY,
        hover,
    ));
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

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("world_step");
    let mut flying = Sim::new(world(5.0, true, 0)).unwrap();
    g.bench_function("flying", |b| b.iter(|| flying.step()));
    let mut resting = Sim::new(world(0.12, false, 0)).unwrap();
    for _ in 0..2000 {
        resting.step();
    }
    assert!(resting.vehicle(0).expect("a vehicle of the world").in_contact());
    g.bench_function("resting", |b| b.iter(|| resting.step()));
    let mut cluttered = Sim::new(world(1.0, true, 100)).unwrap();
    g.bench_function("flying_100_obstacles", |b| b.iter(|| cluttered.step()));
    let mut tumbling = Sim::new(world(1e6, true, 0)).unwrap();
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
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
