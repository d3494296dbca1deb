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
    // Rotor inertia as RotorS simulates it: the rotor link's izz (scaled up by the xacro) spun
    // at ω / rotorVelocitySlowdownSim (10).
    assert_eq!(front.inertia_kg_m2, 6.0179e-05 / 10.0);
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
        // The propeller's own inertia, given explicitly (the SDF's rotor link izz).
        assert_eq!(r.inertia_kg_m2, 2.649858234714004e-05);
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

/// Closed-form hover speed of n identical vertical rotors: √(m g / (n kf)).
fn closed_form_hover(m: &rotorsim::model::VehicleModel) -> f64 {
    (m.mass_kg * STANDARD_GRAVITY / (m.rotors.len() as f64 * m.rotors[0].motor_constant)).sqrt()
}

#[test]
fn a_rotors_style_pelican_reads_rotor_inertia_as_rotors_simulates_it() {
    let m = load_vehicle(&repo_path("tests/data/compat/rotors_pelican_like.urdf")).expect("loads");
    // Body 1.0 + 4 rotors × 0.01 + IMU 0.015.
    assert!((m.mass_kg - 1.055).abs() < 1e-12);
    assert_eq!(m.rotors.len(), 4);
    // "+": rotor 0 forward at 0.21 m, 0.05 m up, then counter-clockwise.
    assert!((m.rotors[0].position_b - Vec3::new(0.21, 0.0, 0.05)).norm() < 1e-9);
    assert!((m.rotors[1].position_b - Vec3::new(0.0, 0.21, 0.05)).norm() < 1e-9);
    for r in &m.rotors {
        assert_eq!(r.motor_constant, 9.9865e-06);
        assert_eq!((r.time_constant_up_s, r.time_constant_down_s), (0.0125, 0.025));
        assert_eq!(r.max_speed_rad_s, 838.0);
        // The file's rotor link izz (a 0.256 m blade box, 0.01 kg, scaled up by
        // rotorVelocitySlowdownSim = 10 RotorS style, written to 10 digits) over the slowdown.
        let izz = 0.0005481583333;
        assert!((r.inertia_kg_m2 - izz / 10.0).abs() < 1e-18, "{}", r.inertia_kg_m2);
    }
    assert!((m.hover_speed(STANDARD_GRAVITY) - closed_form_hover(&m)).abs() < 1e-9);
}

#[test]
fn the_slowdown_a_plugin_states_divides_its_rotor_inertia() {
    let text = std::fs::read_to_string(repo_path("tests/data/compat/rotors_pelican_like.urdf")).unwrap();
    let dir = std::env::temp_dir().join(format!("rotorsim-slowdown-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("slowdown5.urdf");
    std::fs::write(
        &path,
        text.replace(
            "<rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>\n    </plugin>\n  </gazebo>\n  <gazebo reference",
            "<rotorVelocitySlowdownSim>5</rotorVelocitySlowdownSim>\n    </plugin>\n  </gazebo>\n  <gazebo reference",
        ),
    )
    .unwrap();
    let five = load_vehicle(&path).expect("loads");
    let ten = load_vehicle(&repo_path("tests/data/compat/rotors_pelican_like.urdf")).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    for (a, b) in five.rotors.iter().zip(&ten.rotors) {
        assert!((a.inertia_kg_m2 - 2.0 * b.inertia_kg_m2).abs() < 1e-18);
    }
}

#[test]
fn px4_style_sdf_files_load_the_values_they_hold() {
    for (file, n, mass, arm, z, rotor_mass, kf, max) in [
        (
            "tests/data/compat/px4_quad.sdf",
            4,
            2.0,
            0.246,
            0.06,
            0.016,
            8.54858e-06,
            1000.0,
        ),
        (
            "tests/data/compat/px4_hexa_classic.sdf",
            6,
            2.2,
            0.28,
            0.05,
            0.012,
            8.54858e-06,
            1000.0,
        ),
        ("models/hexa_x", 6, 1.6, 0.25, 0.05, 0.01, 8.54858e-06, 1000.0),
        ("models/octo_x.sdf", 8, 2.5, 0.32, 0.05, 0.01, 8.54858e-06, 1000.0),
    ] {
        let m = load_vehicle(&repo_path(file)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m.rotors.len(), n, "{file}");
        assert!(
            (m.mass_kg - (mass + n as f64 * rotor_mass)).abs() < 1e-12,
            "{file}: {}",
            m.mass_kg
        );
        for (i, r) in m.rotors.iter().enumerate() {
            // X layouts: rotor i at 360° (i + ½) / n, counter-clockwise; spins alternate.
            let a = std::f64::consts::TAU * (i as f64 + 0.5) / n as f64;
            let p = Vec3::new(arm * a.cos(), arm * a.sin(), z);
            assert!((r.position_b - p).norm() < 1e-5, "{file} rotor {i}: {:?}", r.position_b);
            assert!((r.axis_b - Vec3::z()).norm() < 1e-12);
            assert_eq!(r.spin, if i % 2 == 0 { Spin::Ccw } else { Spin::Cw });
            assert_eq!(
                (r.motor_constant, r.moment_constant, r.max_speed_rad_s),
                (kf, 0.016, max)
            );
            assert_eq!((r.time_constant_up_s, r.time_constant_down_s), (0.0125, 0.025));
            assert_eq!(
                (r.rotor_drag_coefficient, r.rolling_moment_coefficient),
                (8.06428e-05, 1e-06)
            );
        }
        assert!(
            (m.hover_speed(STANDARD_GRAVITY) - closed_form_hover(&m)).abs() < 1e-9,
            "{file}"
        );
        // Body box + one disc per rotor; visual meshes are not collisions.
        assert_eq!(m.collision.len(), 1 + n, "{file}");
        // A balanced layout: no net torque at a common speed.
        let a = m.allocation().thrust_and_torques();
        for row in 1..4 {
            assert!(a.row(row).sum().abs() < 1e-10, "{file}: row {row}");
        }
    }
}

#[test]
fn an_sdf_composite_inertia_sums_the_links_at_their_poses() {
    let m = load_vehicle(&repo_path("tests/data/compat/px4_quad.sdf")).unwrap();
    // Base diag(0.0216667, 0.0216667, 0.04) + 4 rotors (the file's own izz 0.00145524 + m d²,
    // d² = 2 × 0.173948², the file's rounded pose) about the COM.
    let com_z = 4.0 * 0.016 * 0.06 / 2.064;
    assert!((m.com_b.z - com_z).abs() < 1e-12);
    let izz = 0.04 + 4.0 * (0.00145524 + 0.016 * 2.0 * 0.173948f64.powi(2));
    assert!(
        (m.inertia_b[(2, 2)] - izz).abs() < 1e-9,
        "{} vs {izz}",
        m.inertia_b[(2, 2)]
    );
}

#[test]
fn an_invalid_inertia_points_at_its_numbers_and_says_the_smallest_fix() {
    let e = load_vehicle(&repo_path("tests/data/compat/rotors_hexa_bad_inertia.urdf")).unwrap_err();
    let msg = e.to_string();
    // The <inertia> line of base_link_inertia (where the numbers are), not the empty base_link.
    assert!(
        msg.contains("<link name=\"hexa_bad_inertia/base_link_inertia\"> inertial/inertia"),
        "{msg}"
    );
    let line = std::fs::read_to_string(repo_path("tests/data/compat/rotors_hexa_bad_inertia.urdf"))
        .unwrap()
        .lines()
        .position(|l| l.contains("izz=\"0.0977\""))
        .unwrap()
        + 1;
    assert!(msg.contains(&format!(".urdf:{line}:")), "{msg}");
    assert!(msg.contains("triangle inequality"), "{msg}");
    assert!(msg.contains("izz = 0.097700 must be at most"), "{msg}");
    assert!(msg.contains("[vehicles.overrides] inertia = ["), "{msg}");
    // And the suggested izz is valid: the composite then meets the triangle inequality.
    let at_most: f64 = msg
        .split("must be at most ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(at_most < 0.0977 && at_most > 0.08, "{at_most}");
}
