//! Tuning tool: try a flip setup without rebuilding the library — its plan from hover (open
//! loop, measured hover to hover like the flip report), or a closed-loop Monte-Carlo batch of
//! the default world flown with it (`run::batch::batch_with`). What the README's tuning figures
//! were measured with.
//!
//! Arguments are key=value: `mode=plan|batch` (default plan), `gentle=1` (first: start from the
//! gentle flip instead of the default), durations `climb= flip= rec=`
//! (s), weights `q.I= cq.I= fq.I= rq.I= qf.I= mq.I= mqf.I= r=` (stage, climb/roll/recovery
//! scales, terminal, MPC stage and terminal; I indexes [δp, δv, δθ, δω, δw]), the position band
//! `band=BELOW,ABOVE lat= bw= mbw=`, the penalty on rolling past one turn `ow= mow= omar=` (deg), `cont=` continuation steps, `replan=FROM,UNTIL` (s);
//! plan mode: `vehicle=x500.urdf trace=1`, the vehicle scaled `pm= pi= pk=` (mass, inertia, kf); batch mode: `runs= cond= seed= jobs= vehicle=
//! est=gt gust= mismatch=`, `FLIP_RUNS=1` prints every run, `FLIP_LOGS=dir` keeps the logs.
//!
//! `cargo run --release --example flip_explore -- mode=batch runs=60 seed=11 flip=1.2`

use std::path::Path;

use rotorsim::controller::ilqr::problems::FlipSetup;
use rotorsim::controller::ilqr::IlqrSettings;
use rotorsim::controller::IlqrFlip;
use rotorsim::controller::Mission;
use rotorsim::math::STANDARD_GRAVITY;
use rotorsim::record::flip::report_of_trajectory;
use rotorsim::run::batch::{batch_with, standard_condition, table, BatchOptions};
use rotorsim::run::components::{make_estimator, Components, ControllerKind, EstimatorKind};
use rotorsim::world::WorldModel;

fn main() -> Result<(), String> {
    let mut setup = FlipSetup::default();
    let mut mode = "plan".to_string();
    let mut runs = 20usize;
    let mut cond = "default".to_string();
    let mut vehicle: Option<String> = None;
    let mut seed = 1u64;
    let mut jobs = 2usize;
    let mut replan: Option<(f64, f64)> = None;
    let mut trace = false;
    let mut estimator = EstimatorKind::Ekf;
    let mut gust: Option<f64> = None;
    let mut mismatch: Option<f64> = None;
    // Plan mode: the vehicle's mass, inertia and kf scaled (what the executor's identified model
    // looks like for a mismatched vehicle).
    let mut plan_scales = [1.0f64; 3];
    for a in std::env::args().skip(1) {
        let (k, v) = a.split_once('=').ok_or(format!("{a}: key=value"))?;
        let f = || v.parse::<f64>().map_err(|e| format!("{a}: {e}"));
        match k {
            "mode" => mode = v.into(),
            // The gentle flip as the starting point (what the x500 flies); give it first.
            "gentle" => setup = FlipSetup::gentle(),
            "climb" => setup.climb_s = f()?,
            "flip" => setup.flip_s = f()?,
            "rec" => setup.recovery_s = f()?,
            "runs" => runs = v.parse().map_err(|_| "runs")?,
            "cond" => cond = v.into(),
            "vehicle" => vehicle = Some(v.into()),
            "seed" => seed = v.parse().map_err(|_| "seed")?,
            "jobs" => jobs = v.parse().map_err(|_| "jobs")?,
            "trace" => trace = v == "1",
            "est" => {
                estimator = if v == "gt" {
                    EstimatorKind::GroundTruth
                } else {
                    EstimatorKind::Ekf
                }
            }
            "gust" => gust = Some(f()?),
            "mismatch" => mismatch = Some(f()?),
            "pm" => plan_scales[0] = f()?,
            "pi" => plan_scales[1] = f()?,
            "pk" => plan_scales[2] = f()?,
            "r" => setup.r = f()?,
            "bw" => setup.band_weight = f()?,
            "lat" => setup.lateral_band_m = f()?,
            "mbw" => setup.mpc_band_weight = f()?,
            "ow" => setup.roll_limit_weight = f()?,
            "mow" => setup.mpc_roll_limit_weight = f()?,
            "omar" => setup.roll_limit_margin_rad = f()?.to_radians(),
            "band" => {
                let (a, b) = v.split_once(',').ok_or("band=LO,HI")?;
                setup.height_band_m = [a.parse().map_err(|_| "band")?, b.parse().map_err(|_| "band")?];
            }
            "cont" => setup.continuation_steps = v.parse().map_err(|_| "cont")?,
            "replan" => {
                let (a, b) = v.split_once(',').ok_or("replan=A,B")?;
                replan = Some((a.parse().map_err(|_| "replan")?, b.parse().map_err(|_| "replan")?));
            }
            _ => {
                let (name, i) = k.split_once('.').ok_or(format!("unknown {k}"))?;
                let i: usize = i.parse().map_err(|_| format!("index {k}"))?;
                let x = f()?;
                match name {
                    "q" => setup.q[i] = x,
                    "cq" => setup.climb_q_scale[i] = x,
                    "fq" => setup.roll_q_scale[i] = x,
                    "rq" => setup.recovery_q_scale[i] = x,
                    "qf" => setup.q_terminal[i] = x,
                    "mq" => setup.mpc_q[i] = x,
                    "mqf" => setup.mpc_q_terminal[i] = x,
                    _ => return Err(format!("unknown {k}")),
                }
            }
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    if mode == "plan" {
        let name = vehicle.unwrap_or_else(|| "x_quad.urdf".into());
        let mut v = rotorsim::model::load_vehicle(&root.join("models").join(&name)).map_err(|e| e.to_string())?;
        v.mass_kg *= plan_scales[0];
        v.inertia_b *= plan_scales[1];
        for r in &mut v.rotors {
            r.motor_constant *= plan_scales[2];
        }
        let plan = setup
            .plan(&v, STANDARD_GRAVITY, IlqrSettings::default())
            .map_err(|e| e.to_string())?;
        let r = report_of_trajectory("plan", &plan.states, setup.dt_s, 0.3).ok_or("a plan has states")?;
        println!(
            "plan {:.2}+{:.2}+{:.2}: restab {:?} h2h {:?} loss {:.3} climb {:.3} dev {:.3} peak {:.1} roll {:.1} tilt {:.1} iters {} sat {:.0}%",
            setup.climb_s,
            setup.flip_s,
            setup.recovery_s,
            r.time_to_restabilise_s,
            r.duration_s,
            r.altitude_loss_m,
            r.max_climb_m,
            r.max_horizontal_deviation_m,
            plan.max_roll_deg,
            plan.total_roll_deg,
            plan.final_tilt_deg,
            plan.report.iterations,
            plan.saturated_fraction * 100.0
        );
        if trace {
            let roll = rotorsim::math::attitude::cumulative_roll(plan.states.iter().map(|x| &x.q_wb));
            for (k, x) in plan.states.iter().enumerate() {
                let u = plan.controls.get(k).copied().unwrap_or_default();
                println!(
                    "{:5.2} roll {:7.1} x {:6.3} y {:6.3} z {:6.3} vz {:6.2} vy {:6.2} w {:6.2} u {:5.0} {:5.0} {:5.0} {:5.0}",
                    k as f64 * setup.dt_s,
                    roll[k].to_degrees(),
                    x.p_w.x,
                    x.p_w.y,
                    x.p_w.z - 5.0,
                    x.v_w.z,
                    x.v_w.y,
                    x.omega_b.x,
                    u[0],
                    u[1],
                    u[2],
                    u[3]
                );
            }
        }
        return Ok(());
    }
    let world = WorldModel::load(&root.join("worlds/default.toml")).map_err(|e| e.to_string())?;
    let mut condition = standard_condition(&cond).ok_or("condition")?;
    if let Some(v) = vehicle {
        condition.vehicle = Some(root.join("models").join(v));
    }
    if let Some(g) = gust {
        condition.gust_m_s = g;
    }
    if let Some(m) = mismatch {
        condition.mismatch = m;
    }
    let opts = BatchOptions {
        runs,
        seed,
        controllers: vec![ControllerKind::Mission],
        estimator,
        condition,
        jobs,
        log_dir: std::env::var_os("FLIP_LOGS").map(Into::into),
    };
    let make = |w: &WorldModel, _kind: ControllerKind| {
        Components::new(w, |i| {
            let v = &w.vehicles()[i];
            let g = w.gravity_w().norm();
            let dt = w.control_period_ns() as f64 * 1e-9;
            let yaw = v.pose.rotation.euler_angles().2;
            let mut flip =
                IlqrFlip::with_setup(&v.nominal, g, dt, setup).map_err(|e| rotorsim::run::RunError::Component {
                    vehicle: v.name.clone(),
                    source: e.into(),
                })?;
            if let Some((a, b)) = replan {
                flip = flip.with_replan_window(a, b);
            }
            let mission = Mission::new(
                &v.nominal,
                g,
                dt,
                &v.mission,
                v.pose.translation,
                yaw,
                Some(Box::new(flip)),
            );
            Ok((make_estimator(estimator, w, i)?, Box::new(mission) as _))
        })
    };
    let report = batch_with(&world, &opts, &|_, _| {}, &make).map_err(|e| e.to_string())?;
    print!("{}", table(&report));
    if std::env::var_os("FLIP_RUNS").is_some() {
        let varied = rotorsim::run::batch::condition_world(&world, &opts.condition).map_err(|e| e.to_string())?;
        for v in rotorsim::run::batch::variations(&varied, &opts) {
            println!(
                "variation {:3}: mass x{:.3} inertia x{:.3} kf x{:.3}",
                v.index, v.mass_scale, v.inertia_scale, v.motor_constant_scale
            );
        }
        for r in &report.runs {
            if let Some(f) = &r.flip {
                println!(
                    "run {:3}: loss {:.3} climb {:.2} dev {:.3} over {:4.1} restab {:?} h2h {:?} {}",
                    r.variation,
                    f.altitude_loss_m,
                    f.max_climb_m,
                    f.max_horizontal_deviation_m,
                    f.over_rotation_deg,
                    f.time_to_restabilise_s,
                    f.duration_s,
                    r.violations.join("; ")
                );
            }
        }
    }
    Ok(())
}
