//! `rotorsim run`: world, estimators and controllers in one process, exchanging the same
//! messages in the same order as the multi-process `sitl` — hence the same results.

use std::sync::atomic::{AtomicBool, Ordering};

use super::components::Components;
use super::recorder::{RecordPaths, Recorder};
use super::{RunError, WorldRunner};
use crate::controller::ControlOutput;
use crate::messages::{SensorFrame, VehicleStateEstimate};
use crate::record::RunSummary;
use crate::world::WorldModel;

/// What happened to one vehicle in one control tick, for an observer of a run.
pub struct TickView<'a> {
    /// The world after the tick's sensors were sampled and before its commands apply.
    pub runner: &'a WorldRunner,
    pub vehicle: usize,
    pub frame: &'a SensorFrame,
    pub estimate: &'a VehicleStateEstimate,
    pub output: &'a ControlOutput,
}

/// Runs `world` to its end with `components` (one estimator and controller per vehicle),
/// recording to `paths`. The wall clock is read only for the summary's timing figures.
pub fn run_in_process(world: WorldModel, components: Components, paths: &RecordPaths) -> Result<RunSummary, RunError> {
    run_observed(world, components, paths, &mut |_| {})
}

/// As [`run_in_process`], calling `observe` for every vehicle at every control tick (the hook
/// for examples and tests that want more than the summary, e.g. contact events or phases).
pub fn run_observed(
    world: WorldModel,
    components: Components,
    paths: &RecordPaths,
    observe: &mut dyn FnMut(&TickView),
) -> Result<RunSummary, RunError> {
    drive(world, components, paths, observe, None)
}

/// As [`run_in_process`], stopping early once `stop` is set (a Ctrl-C or SIGTERM handler sets
/// it): the records so far are then completed and the run ends with
/// [`RunError::Interrupted`].
pub fn run_until_stopped(
    world: WorldModel,
    components: Components,
    paths: &RecordPaths,
    stop: &AtomicBool,
) -> Result<RunSummary, RunError> {
    drive(world, components, paths, &mut |_| {}, Some(stop))
}

fn drive(
    world: WorldModel,
    mut components: Components,
    paths: &RecordPaths,
    observe: &mut dyn FnMut(&TickView),
    stop: Option<&AtomicBool>,
) -> Result<RunSummary, RunError> {
    let n = world.vehicles().len();
    if components.len() != n {
        return Err(RunError::ComponentCount {
            components: components.len(),
            vehicles: n,
        });
    }
    let mut recorder = Recorder::new(&world, paths)?;
    let mut runner = WorldRunner::new(world)?;
    let start = std::time::Instant::now();
    let flown = (|| -> Result<(), RunError> {
        loop {
            if stop.is_some_and(|s| s.load(Ordering::SeqCst)) {
                return Err(RunError::Interrupted {
                    t_s: runner.sim().time_s(),
                });
            }
            for v in 0..n {
                let (estimator, controller) = components.get_mut(v).expect("one pair per vehicle, checked");
                let frame = runner.frame(v);
                let est = estimator.update(&frame);
                let out = controller.update(&est);
                recorder.record(&runner, v, &frame, &est, &out)?;
                observe(&TickView {
                    runner: &runner,
                    vehicle: v,
                    frame: &frame,
                    estimate: &est,
                    output: &out,
                });
                runner.apply(v, &out.motors)?;
            }
            if runner.finished() {
                return Ok(());
            }
            runner.advance()?;
        }
    })();
    if let Err(e) = flown {
        // What was recorded so far stays readable: the log flushed, the MCAP file finished.
        let _ = recorder.close();
        return Err(e);
    }
    recorder.finish(&runner, "run", start.elapsed().as_secs_f64(), None)
}
