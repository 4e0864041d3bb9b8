//! The solver threads: each takes a task (a claimed job, or a condition to probe), does it and
//! sends the result to the coordinator.

use super::conditions::Solvable;
use crate::optimise::multistart::solve_start_at;
use crate::optimise::{
    PROBE_UNBALANCED, Probe, ProblemSpec, RunReason, RunResult, SolverSettings, probe,
};
use crate::runner::SolveStart;
use crate::store::{ClaimedJob, JobOutcome, JobStart};
use std::collections::{HashMap, HashSet};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::Instant;
use wingbeat_physics::{FlightCondition, Model};

/// Conditions found infeasible while a run goes on: a worker skips their jobs rather than
/// solving them.
pub(super) type Infeasible = Arc<Mutex<HashSet<i64>>>;

/// What a worker is given.
pub(super) enum Task {
    /// Solve a claimed job.
    Solve(ClaimedJob),
    /// Probe a condition whose starts keep failing with certificates (`crate::optimise::probe`).
    Probe(i64),
}

/// What a worker sends the coordinator (boxed where far larger than an id).
pub(super) enum WorkerMessage {
    /// A job's end.
    Finished(Box<JobOutcome>),
    /// A job handed back unstarted (the run is stopping).
    Abandoned(i64),
    /// A condition's probe, and its wall time, s.
    Probed(i64, Box<Probe>, f64),
}

/// Everything a worker reads.
pub(super) struct Shared<'a> {
    pub settings: &'a SolverSettings,
    pub solve: SolveStart,
    pub conditions: &'a HashMap<i64, Solvable>,
    pub infeasible: &'a Infeasible,
    /// Conditions being probed: their jobs are handed back until the probe decides.
    pub suspended: &'a Infeasible,
    pub stop: &'a AtomicBool,
}

/// Takes tasks until the channel closes.
pub(super) fn worker(
    tasks: &Mutex<mpsc::Receiver<Task>>,
    results: &tokio::sync::mpsc::UnboundedSender<WorkerMessage>,
    shared: &Shared,
) {
    loop {
        let task = match tasks.lock() {
            Ok(rx) => match rx.recv() {
                Ok(task) => task,
                Err(_) => return,
            },
            Err(_) => return,
        };
        let message = match task {
            Task::Solve(job) => solve(job, shared),
            Task::Probe(condition_id) => {
                let Some(solvable) = shared.conditions.get(&condition_id) else {
                    // Not this run's condition: nothing learned, so nothing is skipped.
                    let nothing = Probe {
                        feasible: true,
                        nearest: None,
                        probed: 0,
                        balanced_at: None,
                        evaluations: 0,
                    };
                    if results
                        .send(WorkerMessage::Probed(condition_id, Box::new(nothing), 0.0))
                        .is_err()
                    {
                        return;
                    }
                    continue;
                };
                let (model, spec) = (&solvable.variant.0, &solvable.variant.1);
                let begin = Instant::now();
                let found = probe(model, solvable.condition, spec, shared.settings);
                WorkerMessage::Probed(condition_id, Box::new(found), begin.elapsed().as_secs_f64())
            }
        };
        if results.send(message).is_err() {
            return;
        }
    }
}

/// One job: handed back if the run is stopping, skipped if its condition was found infeasible,
/// else solved (a panic fails the job and nothing else).
fn solve(job: ClaimedJob, shared: &Shared) -> WorkerMessage {
    let suspended = shared
        .suspended
        .lock()
        .is_ok_and(|set| set.contains(&job.condition_id));
    // A condition stored after this run began is not this run's to solve (it cannot be, once
    // the expansion is finished before any run starts).
    let Some(solvable) = shared.conditions.get(&job.condition_id) else {
        return WorkerMessage::Abandoned(job.job_id);
    };
    if shared.stop.load(Ordering::SeqCst) || suspended {
        return WorkerMessage::Abandoned(job.job_id);
    }
    let (model, spec) = (&solvable.variant.0, &solvable.variant.1);
    let skipped = shared
        .infeasible
        .lock()
        .is_ok_and(|set| set.contains(&job.condition_id));
    if skipped {
        return WorkerMessage::Finished(Box::new(JobOutcome {
            job_id: job.job_id,
            condition_id: job.condition_id,
            run: RunResult::panicked(spec, job.start_index, String::new()),
            wall_time_s: 0.0,
            skipped: true,
        }));
    }
    let begin = Instant::now();
    // A panic in one solve must not stop the worker: the coordinator would wait for its result
    // forever while the heartbeat kept the job from being reclaimed. It becomes a failed job
    // with reason `panic`, committed like any other.
    let settings = job.solver.as_ref().unwrap_or(shared.settings);
    let solved = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| match job.start {
        JobStart::Design => {
            (shared.solve)(model, solvable.condition, spec, settings, job.start_index)
        }
        JobStart::At(point) => solve_start_at(
            model,
            solvable.condition,
            spec,
            settings,
            job.start_index,
            point,
        ),
        JobStart::Probe => probe_start(
            model,
            solvable.condition,
            spec,
            shared.settings,
            settings,
            job.start_index,
        ),
    }));
    let run = solved.unwrap_or_else(|payload| {
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".to_string());
        RunResult::panicked(spec, job.start_index, message)
    });
    WorkerMessage::Finished(Box::new(JobOutcome {
        job_id: job.job_id,
        condition_id: job.condition_id,
        run,
        wall_time_s: begin.elapsed().as_secs_f64(),
        skipped: false,
    }))
}

/// A continuation condition's probe start: its probe (by the sweep's `probe_settings`), then one
/// start by `settings` from where the probe met the force balance; where it met it nowhere, a
/// failed run with [`PROBE_UNBALANCED`] and the probe's nearest certificate. The probe's
/// evaluations are the run's.
fn probe_start(
    model: &Model,
    condition: FlightCondition,
    spec: &ProblemSpec,
    probe_settings: &SolverSettings,
    settings: &SolverSettings,
    start_index: usize,
) -> RunResult {
    let found = probe(model, condition, spec, probe_settings);
    let mut run = match found.balanced_at {
        Some(at) => solve_start_at(model, condition, spec, settings, start_index, at),
        None => RunResult {
            reason: RunReason::Infeasible,
            detail: PROBE_UNBALANCED.to_string(),
            infeasibility: found.nearest.clone(),
            ..RunResult::panicked(spec, start_index, String::new())
        },
    };
    run.evaluations += found.evaluations;
    run
}
