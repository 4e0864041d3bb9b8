//! The coordinator of one run: the task that owns the database. It claims jobs for the worker
//! threads, commits their results in batches, keeps the runner's heartbeat, and has conditions
//! probed whose starts keep failing for want of a bound crossed.

use super::conditions::solvable_conditions;
use super::progress::ProgressDisplay;
use super::worker::{Infeasible, Shared, Task, WorkerMessage, worker};
use super::{RunOptions, RunSummary};
use crate::store::{JobOutcome, Store};
use crate::sweep::SweepDefinition;
use std::collections::HashSet;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};

/// Runs the sweep's pending jobs on `options.workers` threads until none is left or `stop` is
/// set; what was committed is in `summary` whether or not it returns an error.
pub(super) async fn coordinate(
    store: &Store,
    definition: &SweepDefinition,
    sweep_id: i64,
    options: &RunOptions,
    stop: Arc<AtomicBool>,
    runner_id: &str,
    summary: &mut RunSummary,
) -> crate::Result<()> {
    let conditions = Arc::new(solvable_conditions(store, definition, sweep_id).await?);
    let settings = definition.solver;
    let workers = options.workers.max(1);
    let infeasible: Infeasible = Arc::default();
    let suspended: Infeasible = Arc::default();
    let (task_tx, task_rx) = mpsc::channel::<Task>();
    let task_rx = Arc::new(Mutex::new(task_rx));
    let (result_tx, results) = tokio::sync::mpsc::unbounded_channel::<WorkerMessage>();
    let handles: Vec<_> = (0..workers)
        .map(|_| {
            let (task_rx, result_tx, stop) =
                (Arc::clone(&task_rx), result_tx.clone(), Arc::clone(&stop));
            let (conditions, infeasible) = (Arc::clone(&conditions), Arc::clone(&infeasible));
            let suspended = Arc::clone(&suspended);
            let solve = options.solve;
            std::thread::spawn(move || {
                let shared = Shared {
                    settings: &settings,
                    solve,
                    conditions: &conditions,
                    infeasible: &infeasible,
                    suspended: &suspended,
                    stop: &stop,
                };
                worker(&task_rx, &result_tx, &shared)
            })
        })
        .collect();
    drop(result_tx);

    let status = store.status(Some(&definition.name)).await?;
    let (total, already) = status.first().map_or((0, 0), |s| {
        (
            (s.pending + s.running + s.done + s.failed + s.skipped) as u64,
            (s.done + s.failed + s.skipped) as u64,
        )
    });
    let mut state = Coordinator {
        display: ProgressDisplay::new(options.progress.clone(), total, already),
        buffer: Vec::new(),
        released: Vec::new(),
        in_flight: 0,
        probed: HashSet::new(),
        infeasible,
        suspended,
        task_tx: Some(task_tx),
        results,
    };
    let result = state
        .run(store, sweep_id, options, &stop, runner_id, summary)
        .await;
    let last = state.commit(store, runner_id, summary).await;
    // The workers stop whether or not the last commit worked.
    state.task_tx.take();
    for handle in handles {
        let _ = handle.join();
    }
    state.display.finish();
    result?;
    last?;
    store.release(runner_id, &state.released).await?;
    summary.released += state.released.len();
    summary.interrupted = stop.load(Ordering::SeqCst);
    Ok(())
}

/// The coordinator's state between messages.
struct Coordinator {
    display: ProgressDisplay,
    /// Outcomes not yet committed.
    buffer: Vec<JobOutcome>,
    /// Jobs handed back unstarted.
    released: Vec<i64>,
    /// Tasks sent and not yet answered.
    in_flight: usize,
    /// Conditions this run has probed already.
    probed: HashSet<i64>,
    infeasible: Infeasible,
    /// Conditions being probed now: not claimed, and their claimed jobs handed back.
    suspended: Infeasible,
    task_tx: Option<mpsc::Sender<Task>>,
    results: tokio::sync::mpsc::UnboundedReceiver<WorkerMessage>,
}

impl Coordinator {
    async fn run(
        &mut self,
        store: &Store,
        sweep_id: i64,
        options: &RunOptions,
        stop: &AtomicBool,
        runner_id: &str,
        summary: &mut RunSummary,
    ) -> crate::Result<()> {
        let workers = options.workers.max(1);
        let mut exhausted = false;
        let mut last_commit = Instant::now();
        let mut last_heartbeat = Instant::now();
        let mut ticker = tokio::time::interval(Duration::from_millis(200));
        // Mean solve time so far, to size the claims to about `claim_work` of work.
        let (mut solved, mut solve_time_s) = (0usize, 0.0f64);
        loop {
            let stopping = stop.load(Ordering::SeqCst);
            let per_job_s = if solved == 0 {
                f64::INFINITY
            } else {
                solve_time_s / solved as f64
            };
            let target = (2 * workers)
                .max((options.claim_work.as_secs_f64() / per_job_s * workers as f64) as usize)
                .min(1024);
            // Keep every worker busy with at least one job queued behind it; refill at half.
            if !stopping && !exhausted && self.in_flight <= target / 2 {
                let except: Vec<i64> = self
                    .suspended
                    .lock()
                    .map(|set| set.iter().copied().collect())
                    .unwrap_or_default();
                let jobs = store
                    .claim_except(sweep_id, runner_id, target - self.in_flight, &except)
                    .await?;
                exhausted = jobs.is_empty();
                for job in jobs {
                    self.send(Task::Solve(job));
                }
            }
            if self.in_flight == 0 && (exhausted || stopping) {
                return Ok(());
            }
            // A certified failure is committed at once, so that the infeasibility rule sees it
            // before more of its condition's starts are spent.
            let mut certified = false;
            let message = tokio::select! {
                message = self.results.recv() => Some(message),
                _ = ticker.tick() => None,
            };
            if let Some(message) = message {
                match message {
                    Some(WorkerMessage::Finished(outcome)) => {
                        self.in_flight -= 1;
                        if !outcome.skipped {
                            solved += 1;
                            solve_time_s += outcome.wall_time_s;
                        }
                        certified = !outcome.run.converged && outcome.run.infeasibility.is_some();
                        self.display.record(outcome.run.converged, outcome.skipped);
                        self.buffer.push(*outcome);
                    }
                    Some(WorkerMessage::Abandoned(job_id)) => {
                        self.in_flight -= 1;
                        self.released.push(job_id);
                    }
                    Some(WorkerMessage::Probed(condition_id, probe, seconds)) => {
                        self.in_flight -= 1;
                        store.add_probe_time(condition_id, seconds).await?;
                        self.judge(store, runner_id, condition_id, &probe, summary)
                            .await?;
                        // A feasible condition's jobs are pending again, to be claimed.
                        exhausted = false;
                    }
                    None => return Ok(()),
                }
            }
            if self.buffer.len() >= options.batch
                || certified
                || (!self.buffer.is_empty() && last_commit.elapsed() >= options.commit_every)
            {
                if self.commit(store, runner_id, summary).await? {
                    exhausted = false;
                }
                last_commit = Instant::now();
            }
            if last_heartbeat.elapsed() >= Duration::from_secs(5) {
                store.heartbeat(runner_id).await?;
                last_heartbeat = Instant::now();
            }
            self.display.tick();
        }
    }

    fn send(&mut self, task: Task) {
        if let Some(tx) = &self.task_tx
            && tx.send(task).is_ok()
        {
            self.in_flight += 1;
        }
    }

    /// Commits the buffered outcomes, tells the workers which conditions are infeasible, and
    /// has the suspect ones probed; says whether a condition was revived (its skipped jobs are
    /// pending again).
    async fn commit(
        &mut self,
        store: &Store,
        runner_id: &str,
        summary: &mut RunSummary,
    ) -> crate::Result<bool> {
        if self.buffer.is_empty() {
            return Ok(false);
        }
        let committed = store.commit(runner_id, &self.buffer).await?;
        for outcome in &self.buffer {
            if outcome.skipped {
                summary.skipped += 1;
            } else if outcome.run.converged {
                summary.done += 1;
            } else {
                summary.failed += 1;
            }
        }
        self.buffer.clear();
        if let Ok(mut set) = self.infeasible.lock() {
            set.extend(committed.marked.iter().copied());
            for id in &committed.revived {
                set.remove(id);
            }
        }
        for (condition_id, _) in committed.suspects {
            if self.probed.insert(condition_id) {
                if let Ok(mut set) = self.suspended.lock() {
                    set.insert(condition_id);
                }
                self.send(Task::Probe(condition_id));
            }
        }
        Ok(!committed.revived.is_empty())
    }

    /// A probe's verdict: a condition no start point's least-squares search can balance is
    /// marked infeasible, and its jobs are skipped.
    async fn judge(
        &mut self,
        store: &Store,
        runner_id: &str,
        condition_id: i64,
        probe: &crate::optimise::Probe,
        summary: &mut RunSummary,
    ) -> crate::Result<()> {
        // The jobs handed back while the probe ran go back to pending first.
        store.release(runner_id, &self.released).await?;
        self.released.clear();
        if let Ok(mut set) = self.suspended.lock() {
            set.remove(&condition_id);
        }
        if probe.feasible {
            return Ok(());
        }
        let failed = store.certified_failures(condition_id).await?;
        if let Some(skipped) = store
            .mark_infeasible(condition_id, &probe.reason(failed))
            .await?
        {
            summary.infeasible_conditions += 1;
            self.display.skip(skipped);
            if let Ok(mut set) = self.infeasible.lock() {
                set.insert(condition_id);
            }
        }
        Ok(())
    }
}
