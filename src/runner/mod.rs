//! The sweep runner: one coordinator task owns the database (it claims jobs, commits results in
//! batches and keeps the runner's heartbeat); a fixed pool of worker threads solves. Stopping
//! (Ctrl-C) stops the claiming, lets running solves finish, hands unstarted jobs back and
//! commits everything before returning.
//!
//! Files: `coordinator.rs` (the task that owns the database), `worker.rs` (the solver threads),
//! `conditions.rs` (each stored condition's model and problem), `progress.rs` (the terminal's
//! bar or lines), `identity.rs` (the runner's host and pid), `upgrade.rs` (what `db upgrade`
//! computes beside the schema).

mod conditions;
mod continuation;
mod coordinator;
mod identity;
mod progress;
mod upgrade;
mod worker;

pub use continuation::{Advanced, advance_continuation};
pub use identity::{host_name, runner_identity};
pub use progress::{Progress, ProgressRecord};
pub use upgrade::fill_energy_budgets;

use crate::optimise::{ProblemSpec, RunResult, SolverSettings, solve_start};
use crate::store::Store;
use crate::sweep::SweepDefinition;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};
use wingbeat_physics::{FlightCondition, Model};

/// Solver threads of one run or solve: at least one, and no more than any machine this runs on
/// has cores for.
pub const THREADS: wingbeat_physics::limits::Limit =
    wingbeat_physics::limits::Limit::whole(1.0, 256.0);

/// Options of one run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Solver threads (never more are used).
    pub workers: usize,
    /// Results per commit at most.
    pub batch: usize,
    /// Longest time between commits.
    pub commit_every: Duration,
    /// Progress display.
    pub progress: Progress,
    /// A runner whose heartbeat is older than this has its jobs taken back.
    pub stale_after: Duration,
    /// About how much work to claim at a time (at least two jobs per thread). Zero for one
    /// machine (two jobs per thread, so that runners sharing a file share the work finely);
    /// `worker` claims a second's worth, so that many workers on one PostgreSQL queue make
    /// fewer, larger claims.
    pub claim_work: Duration,
    /// How each start is solved ([`solve_start`]).
    pub solve: SolveStart,
    /// Once nothing is left to claim, whether to wait for the jobs other runners hold (and
    /// take back those of a runner that dies), so that the run ends with the sweep finished.
    /// It stops waiting when none of them has finished a job for `stale_after`. A `worker`,
    /// which serves several sweeps, waits in its own loop instead.
    pub wait_for_others: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            workers: 2,
            batch: 64,
            commit_every: Duration::from_secs(2),
            progress: Progress::Quiet,
            stale_after: Duration::from_secs(120),
            claim_work: Duration::ZERO,
            solve: solve_start,
            wait_for_others: true,
        }
    }
}

/// What a run did.
#[derive(Debug, Clone, Default)]
pub struct RunSummary {
    /// Jobs committed as done (converged).
    pub done: usize,
    /// Jobs committed as failed (did not converge).
    pub failed: usize,
    /// Jobs committed as skipped (their condition was found infeasible after they were claimed).
    pub skipped: usize,
    /// Conditions this run found infeasible.
    pub infeasible_conditions: usize,
    /// Jobs handed back unstarted because of a stop.
    pub released: usize,
    /// Jobs taken back from runners found dead before this run ended (and then solved).
    pub reclaimed: usize,
    /// Whether the run was stopped before the sweep finished.
    pub interrupted: bool,
    /// Wall time, s.
    pub wall_time_s: f64,
}

/// Solves every pending job of the expanded sweep `sweep_id`, until none is left or `stop` is
/// set. Before it ends it takes back the jobs of runners that are provably dead (a process
/// gone from this host, or a heartbeat older than the lease `options.stale_after`) and solves
/// them too; jobs of runners that may still be alive stay theirs (`RunSummary::reclaimed`
/// counts what was taken back).
pub async fn run_sweep(
    store: &Store,
    definition: &SweepDefinition,
    sweep_id: i64,
    options: &RunOptions,
    stop: Arc<AtomicBool>,
) -> crate::Result<RunSummary> {
    let begin = Instant::now();
    let (runner_id, host, pid) = runner_identity();
    store.reclaim_stale(&host, options.stale_after).await?;
    store.register_runner(&runner_id, &host, pid).await?;
    let mut summary = RunSummary::default();
    let result = async {
        loop {
            coordinator::coordinate(
                store,
                definition,
                sweep_id,
                options,
                Arc::clone(&stop),
                &runner_id,
                &mut summary,
            )
            .await?;
            if summary.interrupted {
                return Ok(());
            }
            let reclaimed = store.reclaim_stale(&host, options.stale_after).await?;
            summary.reclaimed += reclaimed as usize;
            if reclaimed > 0 {
                continue;
            }
            // A continuation sweep's next jobs, once those before them are finished.
            if advance_continuation(store, definition, sweep_id)
                .await?
                .any()
            {
                continue;
            }
            if !(options.wait_for_others
                && wait_for_others(store, sweep_id, &host, options, &stop, &mut summary).await?)
            {
                // Other runners may have finished the jobs the next ones wait for.
                if summary.interrupted
                    || !(options.wait_for_others
                        && advance_continuation(store, definition, sweep_id)
                            .await?
                            .any())
                {
                    return Ok(());
                }
            }
        }
    }
    .await;
    let cleanup = store.unregister_runner(&runner_id).await;
    // A storage failure says what this run had committed before it (a full disk loses nothing).
    result.map_err(|e| match e {
        crate::Error::Storage(s) => {
            crate::Error::Storage(s.after_committing((summary.done + summary.failed) as u64))
        }
        other => other,
    })?;
    cleanup?;
    summary.wall_time_s = begin.elapsed().as_secs_f64();
    Ok(summary)
}

/// Waits while other runners hold jobs of the sweep: true when there is work to claim again
/// (jobs handed back, or taken back from a runner that died), false when nothing is left, when
/// the run is stopped, or when none of the other runners' jobs has finished for
/// `options.stale_after` (the caller then reports who holds them).
async fn wait_for_others(
    store: &Store,
    sweep_id: i64,
    host: &str,
    options: &RunOptions,
    stop: &AtomicBool,
    summary: &mut RunSummary,
) -> crate::Result<bool> {
    use std::sync::atomic::Ordering;
    let mut ended = store.jobs_ended(sweep_id).await?;
    let mut progress_at = Instant::now();
    loop {
        let work = store.work_left(&[sweep_id], options.stale_after).await?;
        if work.pending > 0 {
            return Ok(true);
        }
        if work.running_live == 0 && work.running_stale == 0 {
            return Ok(false);
        }
        if stop.load(Ordering::SeqCst) {
            summary.interrupted = true;
            return Ok(false);
        }
        tokio::time::sleep(Duration::from_millis(500)).await;
        let reclaimed = store.reclaim_stale(host, options.stale_after).await?;
        if reclaimed > 0 {
            summary.reclaimed += reclaimed as usize;
            return Ok(true);
        }
        let now = store.jobs_ended(sweep_id).await?;
        if now != ended {
            (ended, progress_at) = (now, Instant::now());
        } else if progress_at.elapsed() >= options.stale_after {
            return Ok(false);
        }
    }
}

/// How one start is solved: [`solve_start`] unless a caller injects another (a test's faulty
/// solve, to show that a panic fails its job and nothing else).
pub type SolveStart =
    fn(&Model, FlightCondition, &ProblemSpec, &SolverSettings, usize) -> RunResult;
