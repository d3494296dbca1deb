//! `rotorsim run`: world, estimators and controllers in one process, exchanging the same
//! messages in the same order as the multi-process `sitl` — hence the same results.

use super::components::{make_controller, make_estimator, ControllerKind, EstimatorKind};
use super::recorder::{RecordPaths, Recorder};
use super::{RunError, WorldRunner};
use crate::controller::ControlOutput;
use crate::record::RunSummary;
use crate::messages::{SensorFrame, VehicleStateEstimate};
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

/// Runs `world` to its end, recording to `paths`. The wall clock is read only
/// for the summary's timing figures.
pub fn run_in_process(
    world: WorldModel,
    estimator: EstimatorKind,
    controller: ControllerKind,
    paths: &RecordPaths,
) -> Result<RunSummary, RunError> {
    run_observed(world, estimator, controller, paths, &mut |_| {})
}

/// As [`run_in_process`], calling `observe` for every vehicle at every control tick (the hook
/// for examples and tests that want more than the summary, e.g. contact events or phases).
pub fn run_observed(
    world: WorldModel,
    estimator: EstimatorKind,
    controller: ControllerKind,
    paths: &RecordPaths,
    observe: &mut dyn FnMut(&TickView),
) -> Result<RunSummary, RunError> {
    let n = world.vehicles.len();
    let mut estimators = Vec::new();
    let mut controllers = Vec::new();
    for i in 0..n {
        estimators.push(make_estimator(estimator, &world, i)?);
        controllers.push(make_controller(controller, &world, i)?);
    }
    let mut recorder = Recorder::new(&world, paths)?;
    let mut runner = WorldRunner::new(world)?;
    let start = std::time::Instant::now();
    loop {
        for v in 0..n {
            let frame = runner.frame(v);
            let est = estimators[v].update(&frame);
            let out = controllers[v].update(&est);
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
            break;
        }
        runner.advance()?;
    }
    recorder.finish(&runner, "run", start.elapsed().as_secs_f64(), None)
}
