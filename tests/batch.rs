//! The Monte-Carlo batch, short (CI runs 10 variations; `rotorsim batch --runs 100` is the
//! full acceptance run quoted in the README): every run ends without error, the variations
//! really vary the physics, a batch is reproducible from its seed, and the iLQR flip beats the
//! Clover baseline under the same mismatch and gusts.

mod common;

use common::repo_path;
use rotorsim::run::batch::{batch, variations, varied_world, BatchCondition, BatchOptions, BatchReport};
use rotorsim::run::components::{ControllerKind, EstimatorKind};
use rotorsim::world::{EventKind, WorldModel};

fn options(runs: usize) -> BatchOptions {
    BatchOptions {
        runs,
        seed: 1,
        controllers: vec![ControllerKind::Mission, ControllerKind::Clover],
        estimator: EstimatorKind::Ekf,
        condition: BatchCondition::default(),
        jobs: 2,
        log_dir: None,
    }
}

fn stats<'a>(r: &'a BatchReport, controller: &str) -> &'a rotorsim::run::batch::ControllerStats {
    r.stats
        .iter()
        .find(|s| s.controller == controller)
        .expect("stats per controller")
}

#[test]
fn a_short_batch_runs_clean_is_reproducible_and_the_ilqr_flip_beats_the_clover_baseline() {
    let world = WorldModel::load(&repo_path("worlds/default.toml")).unwrap();
    let opts = options(10);
    let report = batch(&world, &opts, &|_, _| {}).unwrap();
    assert_eq!(report.runs.len(), 20, "10 variations × 2 controllers");
    for r in &report.runs {
        assert!(
            r.error.is_none(),
            "run {} ({}) failed: {:?}",
            r.variation,
            r.controller,
            r.error
        );
    }
    let (ilqr, clover) = (stats(&report, "mission"), stats(&report, "clover"));
    assert_eq!(ilqr.completed_rate, 1.0, "every iLQR flip completes");
    let median = |d: &Option<rotorsim::run::batch::Distribution>| d.as_ref().expect("flip figures").median;
    assert!(median(&ilqr.over_rotation_deg) < median(&clover.over_rotation_deg));
    assert!(median(&ilqr.max_horizontal_deviation_m) < median(&clover.max_horizontal_deviation_m));
    assert!(
        ilqr.success_rate > clover.success_rate,
        "{} vs {}",
        ilqr.success_rate,
        clover.success_rate
    );
    // Every run outside the limits is counted under the kinds of its violations, and the table
    // says so.
    let outside = report
        .runs
        .iter()
        .filter(|r| r.controller == "mission" && !r.within_acceptance)
        .count();
    let counted: usize = ilqr.violations.values().sum();
    assert!(counted >= outside, "{:?}", ilqr.violations);
    assert!(
        ilqr.violations.values().all(|n| (1..=10).contains(n)),
        "{:?}",
        ilqr.violations
    );
    if outside > 0 {
        assert!(rotorsim::run::batch::table(&report).contains("mission runs outside a limit: "));
    }
    // The re-plan on the identified roll effectiveness keeps a mismatched vehicle from swinging
    // far past 360° (the gentle flip without it: median 10°, up to 17°; the banded flip, which
    // brakes later to keep its height, 9° and 11° with it), and the climb within its limit.
    let max = |d: &Option<rotorsim::run::batch::Distribution>| d.as_ref().expect("flip figures").max;
    assert!(
        median(&ilqr.over_rotation_deg) <= 10.0 && max(&ilqr.over_rotation_deg) <= 15.0,
        "{:?}",
        ilqr.over_rotation_deg
    );
    assert!(max(&ilqr.max_climb_m) <= 1.0, "{:?}", ilqr.max_climb_m);
    assert!(
        max(&ilqr.time_to_restabilise_s) <= 1.0,
        "{:?}",
        ilqr.time_to_restabilise_s
    );

    // The same seed gives the same batch, run for run, whatever the threads do: every run
    // depends only on the seed, its index and the condition (one thread here, two above).
    let again = batch(&world, &BatchOptions { jobs: 1, ..opts }, &|_, _| {}).unwrap();
    let flips = |r: &BatchReport| {
        r.runs
            .iter()
            .map(|x| {
                let mut v = serde_json::to_value(x).unwrap();
                if let Some(t) = v.pointer_mut("/flip/timing") {
                    *t = serde_json::Value::Null;
                }
                v
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(flips(&report), flips(&again));
}

/// The conditions are named options: a vehicle swapped in (physics and the controller's model,
/// at its own hover speed), wind added, and both in the report's `condition`.
#[test]
fn a_condition_swaps_the_vehicle_adds_wind_and_is_named_in_the_report() {
    use rotorsim::run::batch::{condition_world, standard_condition, standard_conditions};
    let world = WorldModel::load(&repo_path("worlds/default.toml")).unwrap();
    let names: Vec<String> = standard_conditions().into_iter().map(|c| c.name).collect();
    assert_eq!(names, ["default", "gust-4", "gust-6", "mismatch-20"]);
    let gust6 = standard_condition("gust-6").unwrap();
    assert_eq!(
        (gust6.gust_m_s, gust6.limits.horizontal_deviation_m, gust6.target_within),
        (6.0, 0.25, Some(0.9))
    );
    let c = BatchCondition {
        name: "x500-windy".into(),
        wind_m_s: [1.0, -0.5, 0.0],
        vehicle: Some(repo_path("models/x500.urdf")),
        ..BatchCondition::default()
    };
    let w = condition_world(&world, &c).unwrap();
    let v = &w.vehicles()[0];
    assert_eq!(v.model.name, "x500");
    assert_eq!(v.model, v.nominal, "the controller knows the swapped-in vehicle");
    let hover = v.model.hover_speed(w.gravity_w().norm());
    assert!(
        v.rotor_speeds.iter().all(|s| (s - hover).abs() < 1e-9),
        "{:?}",
        v.rotor_speeds
    );
    assert_eq!(w.wind_w(), world.wind_w() + rotorsim::math::Vec3::new(1.0, -0.5, 0.0));
    let opts = BatchOptions {
        controllers: vec![ControllerKind::Mission],
        condition: c.clone(),
        ..options(1)
    };
    let report = batch(&world, &opts, &|_, _| {}).unwrap();
    let json = serde_json::to_value(&report).unwrap();
    assert_eq!(json["condition"]["name"], "x500-windy");
    assert_eq!(json["condition"]["wind_m_s"], serde_json::json!([1.0, -0.5, 0.0]));
    assert!(report.runs[0].error.is_none(), "{:?}", report.runs[0]);
}

#[test]
fn variations_mismatch_the_physics_only_and_add_a_gust() {
    let world = WorldModel::load(&repo_path("worlds/default.toml")).unwrap();
    let vars = variations(&world, &options(10));
    assert_eq!(vars.len(), 10);
    for v in &vars {
        for s in [v.mass_scale, v.inertia_scale, v.motor_constant_scale] {
            assert!((0.9..=1.1).contains(&s), "{v:?}");
        }
        let w = varied_world(&world, v).unwrap();
        let (sim, nominal) = (&w.vehicles()[0].model, &w.vehicles()[0].nominal);
        let unvaried = &world.vehicles()[0].model;
        assert!(
            (sim.mass_kg / nominal.mass_kg - v.mass_scale).abs() < 1e-12,
            "the physics gets the mismatch"
        );
        assert!(
            (sim.mass_kg / unvaried.mass_kg - v.mass_scale).abs() < 1e-12,
            "the mass scale reaches the physics"
        );
        for i in 0..3 {
            let ratio = sim.inertia_b[(i, i)] / unvaried.inertia_b[(i, i)];
            assert!(
                (ratio - v.inertia_scale).abs() < 1e-12,
                "the inertia scale reaches the physics: I{i}{i} × {ratio}, {v:?}"
            );
        }
        let off = (sim.inertia_b - unvaried.inertia_b * v.inertia_scale).norm() / unvaried.inertia_b.norm();
        assert!(off < 1e-12, "the whole inertia tensor is scaled: relative error {off}");
        assert_eq!(sim.rotors.len(), unvaried.rotors.len());
        for (r, u) in sim.rotors.iter().zip(&unvaried.rotors) {
            let ratio = r.motor_constant / u.motor_constant;
            assert!(
                (ratio - v.motor_constant_scale).abs() < 1e-12,
                "the motor-constant scale reaches the physics: kf × {ratio}, {v:?}"
            );
        }
        assert_eq!(
            nominal,
            &world.vehicles()[0].nominal,
            "the controller keeps the nominal model"
        );
        assert_eq!(w.events().len(), world.events().len() + 1, "one gust added");
        let gusts = |w: &WorldModel| {
            w.events()
                .iter()
                .filter(|e| matches!(e.kind, EventKind::Gust { .. }))
                .count()
        };
        assert_eq!(
            gusts(&w),
            gusts(&world) + 1,
            "the added event is a gust: {:?}",
            w.events()
        );
        let gust_tick = rotorsim::time::step_at_or_after(w.dt_ns(), v.gust_start_s);
        let added = w.events().iter().any(|e| {
            e.tick == gust_tick
                && matches!(e.kind, EventKind::Gust { delta_w, .. } if delta_w == rotorsim::math::Vec3::from(v.gust_velocity_m_s))
        });
        assert!(
            added,
            "a gust of {:?} at {} s: {:?}",
            v.gust_velocity_m_s,
            v.gust_start_s,
            w.events()
        );
    }
    let other_seed = variations(&world, &BatchOptions { seed: 2, ..options(10) });
    for (a, b) in vars.iter().zip(&other_seed) {
        assert_ne!(
            a.world_seed, b.world_seed,
            "another batch seed reseeds the sensor noise of run {}",
            a.index
        );
    }
    for (name, scale) in [
        (
            "mass",
            (|v: &rotorsim::run::batch::Variation| v.mass_scale) as fn(&_) -> f64,
        ),
        ("inertia", |v| v.inertia_scale),
        ("motor constant", |v| v.motor_constant_scale),
    ] {
        let scales: Vec<f64> = vars.iter().map(scale).collect();
        assert!(
            scales.iter().any(|m| *m > 1.02) && scales.iter().any(|m| *m < 0.98),
            "{name} really varies: {scales:?}"
        );
    }
}

#[test]
fn with_a_log_dir_every_run_leaves_its_log() {
    let world = WorldModel::load(&repo_path("worlds/default.toml")).unwrap();
    let root = std::env::temp_dir().join(format!("rotorsim-batch-logs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    // A directory that does not exist yet: the batch makes it.
    let dir = root.join("runs");
    let opts = BatchOptions {
        controllers: vec![ControllerKind::Mission],
        log_dir: Some(dir.clone()),
        ..options(2)
    };
    let report = batch(&world, &opts, &|_, _| {}).unwrap();
    let logs: Vec<String> = (0..2)
        .map(|i| std::fs::read_to_string(dir.join(format!("mission-{i}.csv"))))
        .collect::<Result<_, _>>()
        .unwrap_or_default();
    std::fs::remove_dir_all(&root).ok();
    assert_eq!(logs.len(), 2, "one log per run");
    for (r, log) in report.runs.iter().zip(&logs) {
        let mut lines = log.lines();
        assert!(lines.next().unwrap().starts_with("tick,t,vehicle,px"), "header");
        // 20 s at 250 Hz: one row per control tick.
        assert!(lines.count() >= 4900, "rows of run {}", r.variation);
    }
}

#[test]
fn a_run_computed_alone_and_reported_from_elsewhere_equals_the_batchs() {
    use rotorsim::run::batch::{condition_world, report, run_variation, BatchRun};
    let world = WorldModel::load(&repo_path("worlds/default.toml")).unwrap();
    let mut opts = options(3);
    opts.controllers = vec![ControllerKind::Mission];
    opts.condition.wind_m_s = [0.5, 0.0, 0.0];
    let whole = batch(&world, &opts, &|_, _| {}).unwrap();
    let cw = condition_world(&world, &opts.condition).unwrap();
    let vars = variations(&cw, &opts);
    // Variation 2 alone, as a Ray task runs it, then through JSON and back as it returns.
    let alone = run_variation(&cw, &opts, &vars[2], ControllerKind::Mission);
    let text = serde_json::to_string(&alone).unwrap();
    let back: BatchRun = serde_json::from_str(&text).unwrap();
    // Every simulated figure is bit-identical; the MPC solve times are wall-clock measurements.
    let simulated = |r: &BatchRun| {
        let mut r = r.clone();
        if let Some(f) = r.flip.as_mut() {
            f.timing.solve_time_median_us = 0.0;
            f.timing.solve_time_max_us = 0.0;
        }
        serde_json::to_string(&r).unwrap()
    };
    assert_eq!(simulated(&back), simulated(&whole.runs[2]), "bit-identical figures");
    // Runs in any order make the same report.
    let mut shuffled = whole.runs.clone();
    shuffled.reverse();
    let again = report(world.source().display().to_string(), &opts, vars, shuffled);
    assert_eq!(
        serde_json::to_string(&again).unwrap(),
        serde_json::to_string(&whole).unwrap()
    );
}

#[test]
fn a_changed_standard_condition_is_custom_and_keeps_what_was_not_changed() {
    use rotorsim::run::batch::{standard_condition, ConditionChanges};
    let gust4 = standard_condition("gust-4").unwrap();
    assert_eq!(gust4.clone().changed(&ConditionChanges::default()), gust4);
    let c = gust4.clone().changed(&ConditionChanges {
        wind_m_s: Some([1.0, 0.0, 0.0]),
        ..Default::default()
    });
    assert_eq!(c.name, "gust-4-custom");
    assert_eq!(c.target_within, None);
    assert_eq!(
        (c.gust_m_s, c.mismatch, c.wind_m_s),
        (4.0, gust4.mismatch, [1.0, 0.0, 0.0])
    );
}
