//! iLQR benchmarks (against the iLQR performance targets): time per iteration and per full flip solve at N = 50 and N = 100,
//! plus the model step and its Jacobians. The flip is `FlipSetup::gentle()` (pre-climb, 360°
//! roll in 1.1 s, recovery: 2.3 s) at dt = 46 ms (N = 50) and 23 ms (N = 100), solved from its
//! inverse-dynamics warm start; the thesis reproduction problem (N = 50) for comparison.
//! Targets: ≤ 0.05 ms per iteration at N = 50, full solve ≤ 1 ms. Also: a plan as the flip
//! executor makes it in flight, warm-started by the nominal plan's feedback policy.
//!
//! Run: `cargo bench --bench ilqr` (add `-- --quick` for a short run). After the criterion
//! figures it prints each solve's iterations and the split of one iteration into derivatives,
//! backward pass and line-search rollouts.

use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion};
use rotorsim::controller::ilqr::problems::{FlipProblem, FlipSetup, ThesisSetup};
use rotorsim::controller::ilqr::{Ilqr, IlqrSettings};
use rotorsim::controller::model::{Control, InputJacobian, QuadState, StateJacobian};
use rotorsim::math::{Quat, Vec3, STANDARD_GRAVITY};
use rotorsim::model::load_vehicle;

/// Step length that gives the gentle flip (2.3 s) exactly `n` stages.
fn dt_for(n: usize) -> f64 {
    let f = FlipSetup::gentle();
    (f.climb_s + f.flip_s + f.recovery_s) / n as f64
}

fn flip(dt_s: f64) -> FlipProblem {
    let v = load_vehicle(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/models/x_quad.urdf"))).expect("x_quad loads");
    FlipSetup {
        dt_s,
        ..FlipSetup::gentle()
    }
    .build(&v, STANDARD_GRAVITY)
    .expect("flip problem")
}

fn settings() -> IlqrSettings {
    IlqrSettings::default()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("ilqr");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));

    let p = flip(0.02);
    let x = QuadState {
        p_w: Vec3::new(0.1, 0.2, 5.0),
        v_w: Vec3::new(0.5, -0.3, 2.0),
        q_wb: Quat::from_scaled_axis(Vec3::new(2.0, 0.3, -0.2)),
        omega_b: Vec3::new(12.0, 1.0, -0.5),
        rotor_speed: Control::new(300.0, 2000.0, 1900.0, 200.0),
    };
    let u = Control::new(0.0, 2100.0, 2100.0, 100.0);
    g.bench_function("model_step", |b| b.iter(|| p.model.step(black_box(&x), black_box(&u))));
    let (mut a, mut bm) = (StateJacobian::zeros(), InputJacobian::zeros());
    g.bench_function("model_step_with_jacobians", |b| {
        b.iter(|| {
            p.model
                .step_with_jacobians(black_box(&x), black_box(&u), &mut a, &mut bm)
        })
    });

    for n in [50, 100] {
        let p = flip(dt_for(n));
        assert_eq!(p.horizon, n);
        let mut one = Ilqr::new(
            p.model.clone(),
            n,
            IlqrSettings {
                max_iterations: 1,
                ..settings()
            },
        )
        .expect("solver");
        g.bench_function(BenchmarkId::new("flip_one_iteration", n), |b| {
            b.iter(|| {
                one.set_controls(&p.warm_start).expect("warm start");
                one.solve(&p.x0, &p.cost).expect("solve")
            })
        });
        let mut full = Ilqr::new(p.model.clone(), n, settings()).expect("solver");
        g.bench_function(BenchmarkId::new("flip_full_solve", n), |b| {
            b.iter(|| {
                full.set_controls(&p.warm_start).expect("warm start");
                full.solve(&p.x0, &p.cost).expect("solve")
            })
        });
    }
    // A plan in flight, as `IlqrFlip` makes it: from a state off the nominal start (elsewhere,
    // moving), warm-started by the nominal plan's feedback policy, solved to convergence.
    for n in [50, 100] {
        let p = flip(dt_for(n));
        let mut nominal = Ilqr::new(p.model.clone(), n, settings()).expect("solver");
        p.solve(&mut nominal, &p.x0).expect("nominal");
        let start = Vec3::new(2.0, -1.0, 7.0);
        let offset = start - p.x0.p_w;
        let x0 = QuadState {
            p_w: start,
            v_w: Vec3::new(0.03, -0.05, 0.02),
            ..p.x0
        };
        let here = FlipSetup {
            dt_s: dt_for(n),
            start_p_w: start,
            ..FlipSetup::gentle()
        }
        .build(
            &load_vehicle(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/models/x_quad.urdf"))).expect("x_quad"),
            STANDARD_GRAVITY,
        )
        .expect("flip problem");
        let mut s = Ilqr::new(p.model.clone(), n, settings()).expect("solver");
        g.bench_function(BenchmarkId::new("flip_plan_from_nominal_policy", n), |b| {
            b.iter(|| {
                let warm = nominal.policy_rollout(&here.model, &x0, &offset, 0, n);
                s.set_controls(&warm).expect("warm start");
                s.solve(&x0, &here.cost).expect("solve")
            })
        });
        let mut fresh = Ilqr::new(p.model.clone(), n, settings()).expect("solver");
        fresh
            .set_controls(&nominal.policy_rollout(&here.model, &x0, &offset, 0, n))
            .expect("warm start");
        let r = fresh.solve(&x0, &here.cost).expect("solve");
        println!(
            "flip plan from the nominal policy, N={n}: {} iterations, J {:.1} (nominal {:.1})",
            r.iterations,
            r.cost,
            nominal.cost()
        );
    }
    // Receding horizon, as an MPC loop runs it: a 1 s window (N = 50, 20 ms) sliding along the
    // 2 s flip plan, entered at the start of the roll; each re-solve follows one step of shift
    // and a small disturbance and is warm-started through the previous feedback policy.
    let p = flip(0.02);
    let mut plan = Ilqr::new(p.model.clone(), p.horizon, settings()).expect("solver");
    plan.set_controls(&p.warm_start).expect("warm start");
    plan.solve(&p.x0, &p.cost).expect("solve");
    for (n, start) in [(50, 15), (100, 0)] {
        let mut cost = p.cost.clone();
        if n < p.horizon {
            cost.set_terminal_weights(cost.weights().q * 5.0).expect("weights");
        }
        cost.set_offset(start);
        let mut window = Ilqr::new(p.model.clone(), n, settings()).expect("solver");
        let mut us = plan.controls()[start..].to_vec();
        us.resize(n, plan.controls()[p.horizon - 1]);
        window.set_controls(&us).expect("warm start");
        window.solve(&plan.states()[start], &cost).expect("solve");
        let mut x1 = window.states()[1];
        x1.v_w.y += 0.05;
        x1.omega_b.x += 0.1;
        cost.set_offset(start + 1);
        g.bench_function(BenchmarkId::new("mpc_resolve_after_shift", n), |b| {
            b.iter_batched_ref(
                || window.clone(),
                |s| {
                    s.shift(1);
                    s.solve(&x1, &cost).expect("solve")
                },
                BatchSize::SmallInput,
            )
        });
        let mut probe = window.clone();
        probe.shift(1);
        let r = probe.solve(&x1, &cost).expect("solve");
        println!("mpc N={n}: re-solve took {} iterations ({:?})", r.iterations, r.status);
    }
    let t = ThesisSetup::default().build().expect("thesis problem");
    let mut thesis = Ilqr::new(t.model.clone(), t.horizon, settings()).expect("solver");
    g.bench_function(BenchmarkId::new("thesis_full_solve", t.horizon), |b| {
        b.iter(|| {
            thesis.set_constant_controls(t.hover).expect("warm start");
            thesis.solve(&t.x0, &t.cost).expect("solve")
        })
    });
    g.finish();

    // Iterations and the split of the work, measured with a clock handed to the solver.
    for n in [50, 100] {
        let p = flip(dt_for(n));
        let mut s = Ilqr::new(p.model.clone(), p.horizon, settings()).expect("solver");
        let t0 = Instant::now();
        s.set_clock(Box::new(move || t0.elapsed().as_nanos() as u64));
        let mut best = None;
        for _ in 0..20 {
            s.set_controls(&p.warm_start).expect("warm start");
            let r = s.solve(&p.x0, &p.cost).expect("solve");
            if best
                .as_ref()
                .is_none_or(|b: &rotorsim::controller::ilqr::SolveReport| r.stats.total_ns < b.stats.total_ns)
            {
                best = Some(r);
            }
        }
        let Some(r) = best else { continue };
        let st = r.stats;
        let per = |ns: u64, n: u32| ns as f64 * 1e-3 / n.max(1) as f64;
        println!(
            "flip N={}: {} iterations ({:?}), J = {:.3}, best total {:.3} ms; per pass: derivatives {:.1} µs, backward {:.1} µs, rollout {:.1} µs ({} rollouts)",
            p.horizon,
            r.iterations,
            r.status,
            r.cost,
            st.total_ns as f64 * 1e-6,
            per(st.derivatives_ns, st.derivative_passes),
            per(st.backward_ns, st.backward_passes),
            per(st.forward_ns, st.forward_rollouts),
            st.forward_rollouts,
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
