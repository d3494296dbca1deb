//! `rotorsim run`: world, estimators and controllers in one process, exchanging the same
//! messages in the same order as the multi-process `sitl` — hence the same results.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::components::Components;
use super::recorder::{RecordPaths, Recorder};
use super::runner::PARALLEL_VEHICLES;
use super::{RunError, WorldRunner};
use crate::controller::{ControlOutput, Controller};
use crate::estimator::Estimator;
use crate::messages::{SensorFrame, VehicleStateEstimate};
use crate::record::RunSummary;
use crate::world::WorldModel;

/// One vehicle's estimator and controller, borrowed for a control tick.
type ComponentPair<'a> = (&'a mut Box<dyn Estimator>, &'a mut Box<dyn Controller>);

/// What happened to one vehicle in one control tick, for an observer of a run.
pub struct TickView<'a> {
    /// The world after the tick's sensors were sampled and before its commands apply.
    pub runner: &'a WorldRunner,
    /// The vehicle's index in the world.
    pub vehicle: usize,
    /// The sensor frame its estimator got this tick.
    pub frame: &'a SensorFrame,
    /// The estimate its estimator answered.
    pub estimate: &'a VehicleStateEstimate,
    /// The command (and flight phase, if any) its controller answered.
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

/// [`run_observed`] and [`run_until_stopped`] at once: `observe` (or anything else) may set
/// `stop` to end the run at the next control tick with [`RunError::Interrupted`] (the Python
/// package's hook for a controller that raised and for Ctrl-C).
pub fn run_observed_until_stopped(
    world: WorldModel,
    components: Components,
    paths: &RecordPaths,
    observe: &mut dyn FnMut(&TickView),
    stop: &AtomicBool,
) -> Result<RunSummary, RunError> {
    drive(world, components, paths, observe, Some(stop))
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
            // Every vehicle's estimator and controller see only their own vehicle's frame and
            // state, so they run in parallel (from PARALLEL_VEHICLES vehicles on) with the same
            // results; recording, observing and applying the commands stay in vehicle order.
            let frames = runner.frames();
            let answer = |(frame, (estimator, controller)): (SensorFrame, ComponentPair)| {
                let est = estimator.update(&frame);
                let out = controller.update(&est);
                (frame, est, out)
            };
            let pairs = frames.into_iter().zip(components.pairs_mut());
            let answers: Vec<(SensorFrame, VehicleStateEstimate, ControlOutput)> = if n >= PARALLEL_VEHICLES {
                pairs.collect::<Vec<_>>().into_par_iter().map(answer).collect()
            } else {
                pairs.map(answer).collect()
            };
            for (v, (frame, est, out)) in answers.iter().enumerate() {
                recorder.record(&runner, v, frame, est, out)?;
                observe(&TickView {
                    runner: &runner,
                    vehicle: v,
                    frame,
                    estimate: est,
                    output: out,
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
