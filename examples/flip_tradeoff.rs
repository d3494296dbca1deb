//! The flip planner's trade-off curve: hover-to-hover duration against altitude loss, climb and
//! sideways deviation, for plans the iLQR makes on the controller's model (open loop, no noise,
//! no wind), measured with the flip report's own hover-to-hover definition
//! (`record::flip::report_of_trajectory` over the plan's 20 ms states, hover held after its end).
//!
//! Rows: the default flip; the previous default (0.6 s pre-climb, 1.1 s roll, 0.6 s recovery,
//! no position band); then, for a range of durations, the plan with the lateral drift left free
//! (what trajectory optimisation without a deviation limit finds: the figures the flip-quality
//! targets cite) and with
//! the default weights and position band (no penalty within 0.15 m below, 0.85 m above and
//! 0.05 m sideways).
//! Checks that every plan turns 360° (±10°) and ends upright, that the default plan stays inside
//! the acceptance limits, and that freeing the drift buys height at the cost of deviation.
//!
//! `cargo run --release --example flip_tradeoff [model.urdf]` (default: models/x_quad.urdf).

use std::path::Path;

use rotorsim::controller::ilqr::problems::{FlipPlan, FlipSetup};
use rotorsim::controller::ilqr::IlqrSettings;
use rotorsim::math::STANDARD_GRAVITY;
use rotorsim::record::flip::{report_of_trajectory, FlipReport};

/// One row: a named setup, planned and measured.
struct Row {
    name: String,
    report: FlipReport,
    plan: FlipPlan,
}

fn row(name: &str, setup: FlipSetup, vehicle: &rotorsim::model::VehicleModel) -> Result<Row, String> {
    let plan = setup
        .plan(vehicle, STANDARD_GRAVITY, IlqrSettings::default())
        .map_err(|e| format!("{name}: {e}"))?;
    let report = report_of_trajectory("plan", &plan.states, setup.dt_s, 0.3).ok_or("a plan has states")?;
    if (plan.total_roll_deg - 360.0).abs() > 10.0 || plan.final_tilt_deg > 5.0 {
        return Err(format!(
            "{name}: the plan does not fly a clean 360°: roll {:.0}°, final tilt {:.1}°",
            plan.total_roll_deg, plan.final_tilt_deg
        ));
    }
    Ok(Row {
        name: name.to_string(),
        report,
        plan,
    })
}

fn main() -> Result<(), String> {
    let name = std::env::args().nth(1).unwrap_or_else(|| "x_quad.urdf".into());
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models").join(&name);
    let vehicle = rotorsim::model::load_vehicle(&path).map_err(|e| e.to_string())?;
    let default = FlipSetup::default();
    let previous = FlipSetup {
        climb_s: 0.6,
        flip_s: 1.1,
        recovery_s: 0.6,
        band_weight: 0.0,
        mpc_band_weight: 0.0,
        recovery_q_scale: {
            let mut s = default.recovery_q_scale;
            for i in 3..6 {
                s[i] = 1.0;
            }
            s
        },
        ..default
    };
    // Drift left free: no lateral band and a y weight of 10 instead of 10⁴ (the height band at
    // 1/30 of its weight: at full weight some of these solves settle in a plan that never rolls).
    let free = |s: FlipSetup| {
        let mut f = FlipSetup {
            lateral_band_m: 1e3,
            band_weight: 300.0,
            ..s
        };
        f.q[1] = 10.0;
        f
    };
    let mut rows = vec![
        row("default", default, &vehicle)?,
        row("previous default", previous, &vehicle)?,
    ];
    for (climb_s, flip_s, recovery_s) in [(0.2, 1.0, 0.4), (0.3, 1.0, 0.4), (0.45, 1.1, 0.4), (0.45, 1.3, 0.4)] {
        let s = FlipSetup {
            climb_s,
            flip_s,
            recovery_s,
            ..default
        };
        let tag = format!("{climb_s:.2}+{flip_s:.2}+{recovery_s:.2} s");
        rows.push(row(&format!("{tag}, drift free"), free(s), &vehicle)?);
        rows.push(row(&format!("{tag}, banded"), s, &vehicle)?);
    }
    println!("{name}: planned flips measured hover to hover (open loop on the controller model)");
    println!(
        "{:<28} {:>13} {:>8} {:>8} {:>12} {:>13} {:>10}",
        "plan", "hover-hover s", "loss m", "climb m", "deviation m", "re-stabilise s", "saturated"
    );
    for r in &rows {
        println!(
            "{:<28} {:>13} {:>8.3} {:>8.3} {:>12.3} {:>13} {:>9.0}%",
            r.name,
            r.report.duration_s.map_or("-".into(), |d| format!("{d:.2}")),
            r.report.altitude_loss_m,
            r.report.max_climb_m,
            r.report.max_horizontal_deviation_m,
            r.report.time_to_restabilise_s.map_or("-".into(), |d| format!("{d:.2}")),
            r.plan.saturated_fraction * 100.0
        );
    }
    println!(
        "trajectory optimisation (planar model, no deviation limit): fastest 1.047 s; \
         no loss from 1.049 s with a 0.67 m climb; 0.59 m loss if it may not climb"
    );
    // The claims: the default plan is inside the acceptance limits (loss 0.3, climb 1.0,
    // deviation 0.15 m); without the deviation limit the same durations lose less height and
    // climb less, and drift further.
    let d = &rows[0].report;
    if d.altitude_loss_m > 0.3 || d.max_climb_m > 1.0 || d.max_horizontal_deviation_m > 0.15 {
        return Err(format!("the default plan is outside the limits: {d:?}"));
    }
    for pair in rows[2..].chunks(2) {
        let (f, b) = (&pair[0].report, &pair[1].report);
        let excursion = |r: &FlipReport| r.altitude_loss_m + r.max_climb_m;
        if !(excursion(f) < excursion(b) && f.max_horizontal_deviation_m > b.max_horizontal_deviation_m) {
            return Err(format!("{} vs {}: no trade-off", pair[0].name, pair[1].name));
        }
    }
    Ok(())
}
