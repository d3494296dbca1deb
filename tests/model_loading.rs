//! The loader against files it did not write: a RotorS-style URDF (xacro expanded) loads
//! unchanged, and the bundled models carry the parameters their sources publish.

mod common;
use common::*;
use rotorsim::math::{Vec3, STANDARD_GRAVITY};
use rotorsim::model::{load_vehicle, Spin};

#[test]
fn a_rotors_style_urdf_loads_unchanged() {
    let m = load_vehicle(&repo_path("tests/data/compat/rotors_hummingbird.urdf")).expect("loads");
    // Composite mass: body 0.68 + 4 rotors × 0.009 + IMU 0.015.
    assert!((m.mass_kg - (0.68 + 4.0 * 0.009 + 0.015)).abs() < 1e-12);
    assert_eq!(m.rotors.len(), 4);
    let front = &m.rotors[0];
    assert_eq!(front.joint, "hummingbird/rotor_0_joint");
    assert!((front.position_b - Vec3::new(0.17, 0.0, 0.01)).norm() < 1e-12);
    assert_eq!((front.spin, m.rotors[1].spin), (Spin::Ccw, Spin::Cw));
    assert_eq!(front.max_speed_rad_s, 838.0);
    assert_eq!(front.rotor_drag_coefficient, 8.06428e-05);
    // Rotor inertia from the rotor link's izz, RotorS style.
    assert_eq!(front.inertia_kg_m2, 6.0179e-05);
    // Visual meshes use package:// URIs (not needed); no collision mesh, so no warnings.
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    // Base + 4 rotor discs.
    assert_eq!(m.collision.len(), 5);
    let w_h = m.hover_speed(STANDARD_GRAVITY);
    assert!((w_h - (m.mass_kg * STANDARD_GRAVITY / (4.0 * 8.54858e-06)).sqrt()).abs() < 1e-9);
    // It hovers in the world.
    let mut sim = sim_with(m, Vec3::new(0.0, 0.0, 3.0), true, true);
    run(&mut sim, 3000);
    assert!((sim.vehicle(0).unwrap().state().position_w.z - 3.0).abs() < 1e-3);
}

#[test]
fn the_x_quad_matches_spec_section_3() {
    let m = x_quad();
    assert_eq!(m.mass_kg, 0.82);
    assert_eq!(m.inertia_b, rotorsim::math::Mat3::from_diagonal(&Vec3::repeat(0.045)));
    assert_eq!(m.rotors.len(), 4);
    for r in &m.rotors {
        assert!((r.position_b.xy().norm() - 0.15).abs() < 1e-9, "arm 0.15 m");
        let angle = r.position_b.y.atan2(r.position_b.x).to_degrees().abs();
        assert!(
            (angle - 45.0).abs() < 1e-6 || (angle - 135.0).abs() < 1e-6,
            "X layout: {angle}"
        );
        assert_eq!(r.motor_constant, 1.48e-6);
        assert!(
            (r.moment_constant * r.motor_constant - 9.4e-8).abs() < 1e-14,
            "km = 9.4e-8"
        );
        assert_eq!(
            (r.time_constant_up_s, r.time_constant_down_s, r.max_speed_rad_s),
            (0.02, 0.02, 2100.0)
        );
        assert_eq!(r.inertia_kg_m2, 6.56e-6);
    }
    assert_eq!(m.aero.linear_drag_b, Vec3::repeat(0.1));
    assert_eq!(m.aero.angular_drag_b, Vec3::repeat(0.003));
    assert!((m.hover_speed(STANDARD_GRAVITY) - 1165.5).abs() < 0.1);
    assert!((m.thrust_to_weight() - 3.25).abs() < 0.01);
}

#[test]
fn the_x500_carries_px4_parameters() {
    let m = x500();
    assert!((m.mass_kg - (2.0 + 4.0 * 0.016076923076923075)).abs() < 1e-12);
    for r in &m.rotors {
        assert_eq!(r.motor_constant, 8.54858e-06);
        assert_eq!(r.moment_constant, 0.016);
        assert_eq!((r.time_constant_up_s, r.time_constant_down_s), (0.0125, 0.025));
        assert_eq!(r.max_speed_rad_s, 1000.0);
        assert_eq!(
            (r.rotor_drag_coefficient, r.rolling_moment_coefficient),
            (8.06428e-05, 1e-06)
        );
    }
}

#[test]
fn the_allocation_matrix_follows_the_rotor_geometry() {
    let m = x_quad();
    let a = m.allocation().thrust_and_torques();
    let arm = 0.15 / 2f64.sqrt();
    // Columns in motor order; rows Fz, τx = y T, τy = −x T, τz = −d km.
    let expect = [(arm, -arm, 1.0), (-arm, arm, 1.0), (arm, arm, -1.0), (-arm, -arm, -1.0)];
    for (i, (x, y, d)) in expect.iter().enumerate() {
        assert!((a[(0, i)] - 1.48e-6).abs() < 1e-18);
        assert!((a[(1, i)] - y * 1.48e-6).abs() < 1e-15);
        assert!((a[(2, i)] + x * 1.48e-6).abs() < 1e-15);
        assert!((a[(3, i)] + d * 9.4e-8).abs() < 1e-15);
    }
}
