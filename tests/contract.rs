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
