//! Hover equilibrium: at the analytic hover speed ω_h = sqrt(m g / (4 kf)) the vehicle holds
//! its altitude.

mod common;
use common::*;
use rotorsim::math::{Vec3, STANDARD_GRAVITY};

/// |Δz| over the claim's horizon, m.
const HOVER_TOLERANCE_M: f64 = 1e-3;

#[test]
fn x_quad_holds_altitude_at_the_analytic_hover_speed_for_10_s() {
    let model = x_quad();
    // Closed form with the SPEC.md §3 numbers, written independently of the loader.
    let w_h = (0.82 * STANDARD_GRAVITY / (4.0 * 1.48e-6)).sqrt();
    assert!((model.hover_speed(STANDARD_GRAVITY) - w_h).abs() < 1e-9);
    assert!((w_h - 1165.5).abs() < 0.1, "SPEC.md quotes ≈ 1166 rad/s");
    let mut sim = sim_with(model, Vec3::new(0.0, 0.0, 5.0), true, true);
    let mut max_dz: f64 = 0.0;
    for _ in 0..10_000 {
        sim.step();
        max_dz = max_dz.max((sim.vehicle(0).unwrap().state().position_w.z - 5.0).abs());
    }
    assert!(max_dz < HOVER_TOLERANCE_M, "max |dz| = {max_dz} m");
    let s = sim.vehicle(0).unwrap().state();
    assert!(
        s.position_w.xy().norm() < 1e-9 && s.omega_b.norm() < 1e-9,
        "no drift or rotation: {s:?}"
    );
}

#[test]
fn x500_loads_and_hovers_at_its_own_hover_speed() {
    let model = x500();
    // The centre of mass sits above the rotor plane's origin only slightly; thrust is vertical.
    let w_h = (model.mass_kg * STANDARD_GRAVITY / (4.0 * 8.54858e-06)).sqrt();
    assert!((model.hover_speed(STANDARD_GRAVITY) - w_h).abs() < 1e-9);
    let mut sim = sim_with(model, Vec3::new(0.0, 0.0, 5.0), true, true);
    assert_eq!(sim.vehicle(0).unwrap().rotor_speeds(), &[w_h; 4]);
    let mut max_dz: f64 = 0.0;
    for _ in 0..10_000 {
        sim.step();
        max_dz = max_dz.max((sim.vehicle(0).unwrap().state().position_w.z - 5.0).abs());
    }
    assert!(max_dz < HOVER_TOLERANCE_M, "max |dz| = {max_dz} m");
    assert!(sim.vehicle(0).unwrap().state().omega_b.norm() < 1e-9);
}
