//! Scene builders shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use rotorsim::math::{Vec3, STANDARD_GRAVITY};
use rotorsim::model::{load_vehicle, EffectOverrides, ModelOverrides, VehicleModel};
use rotorsim::sim::Sim;
use rotorsim::world::{VehicleSpec, WorldBuilder, WorldModel};

pub const DT: f64 = 0.001;

pub fn repo_path(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

pub fn x_quad() -> VehicleModel {
    load_vehicle(&repo_path("models/x_quad.urdf")).expect("x_quad loads")
}

pub fn x500() -> VehicleModel {
    load_vehicle(&repo_path("models/x500.urdf")).expect("x500 loads")
}

/// The model with every aerodynamic and gyroscopic effect off (motor lag kept).
pub fn without_aero(m: &VehicleModel) -> VehicleModel {
    ModelOverrides {
        effects: Some(EffectOverrides {
            rotor_drag: Some(false),
            rolling_moment: Some(false),
            rotor_gyroscopic: Some(false),
            body_drag: Some(false),
            angular_drag: Some(false),
            ..Default::default()
        }),
        ..Default::default()
    }
    .apply(m)
    .expect("valid overrides")
}

/// A world with one vehicle at `position`; `ground` adds the z = 0 plane.
pub fn world_with(model: VehicleModel, position: Vec3, hover: bool, ground: bool) -> WorldModel {
    builder_with(model, position, hover, ground)
        .build()
        .expect("a valid world")
}

/// [`world_with`] before it is built, to add to it.
pub fn builder_with(model: VehicleModel, position: Vec3, hover: bool, ground: bool) -> WorldBuilder {
    let mut w = WorldModel::builder("test", DT).expect("dt");
    if !ground {
        w.ground(None);
    }
    w.vehicle(VehicleSpec::new("quad", model, position, STANDARD_GRAVITY, hover));
    w
}

pub fn sim_with(model: VehicleModel, position: Vec3, hover: bool, ground: bool) -> Sim {
    Sim::new(world_with(model, position, hover, ground)).expect("sim builds")
}

pub fn run(sim: &mut Sim, steps: u64) {
    for _ in 0..steps {
        assert_eq!(sim.step(), rotorsim::sim::StepOutcome::Running);
    }
}

/// FNV-1a over the bits of a vehicle's full state, for golden values.
pub fn state_hash(sim: &Sim, hash: &mut u64) {
    for i in 0..sim.vehicle_count() {
        let s = sim.vehicle(i).unwrap().state();
        let q = s.q_wb;
        let words = s
            .position_w
            .iter()
            .chain(s.velocity_w.iter())
            .chain([q.w, q.i, q.j, q.k].iter())
            .chain(s.omega_b.iter())
            .chain(sim.vehicle(i).unwrap().rotor_speeds().iter())
            .map(|v| v.to_bits())
            .collect::<Vec<u64>>();
        for w in words {
            for b in w.to_le_bytes() {
                *hash ^= b as u64;
                *hash = hash.wrapping_mul(0x100000001b3);
            }
        }
    }
}

pub const FNV_OFFSET: u64 = 0xcbf29ce484222325;
