//! `sweep run` and `sweep retry`: a whole sweep run with its summary, and the failed jobs back
//! to pending.

use super::*;

/// What a sweep run did, with the sweep's state after it.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// The sweep's name.
    pub sweep: String,
    /// Whether this run expanded it (it was not in the database).
    pub expanded: bool,
    /// What this run committed.
    pub summary: RunSummary,
    /// The sweep in the database after the run.
    pub status: SweepStatus,
    /// For a retry, how many failed jobs it put back to pending.
    pub retried: Option<u64>,
    /// Where the run ended with jobs still running under other runners that may be alive:
    /// who holds them.
    pub held: Vec<crate::store::Holder>,
}

impl SweepReport {
    /// Whether the sweep is finished: nothing pending, nothing running, its expansion done.
    pub fn is_finished(&self) -> bool {
        let s = &self.status;
        s.expanded && s.pending == 0 && s.running == 0 && s.awaiting == 0
    }
}

impl SweepReport {
    /// The report as JSON (the Python package's `run_sweep` returns it).
    pub fn to_json(&self) -> Value {
        let s = &self.status;
        json!({
            "sweep": self.sweep,
            "expanded": self.expanded,
            "done_this_run": self.summary.done,
            "failed_this_run": self.summary.failed,
            "interrupted": self.summary.interrupted,
            "wall_time_s": self.summary.wall_time_s,
            "skipped_this_run": self.summary.skipped,
            "done": s.done,
            "failed": s.failed,
            "skipped": s.skipped,
            "pending": s.pending + s.running,
            "conditions": s.conditions,
            "conditions_finished": s.conditions_finished,
            "conditions_infeasible": s.conditions_infeasible,
            "conditions_awaiting": s.awaiting,
            "retried": self.retried,
            "finished": self.is_finished(),
            "held_by": self.held.iter().map(|h| json!({
                "runner": h.runner_id,
                "host": h.host,
                "pid": h.pid,
                "heartbeat_age_s": h.age_ms.map(|ms| ms as f64 / 1000.0),
                "jobs": h.jobs,
            })).collect::<Vec<_>>(),
        })
    }
}

/// `sweep run`: expands `definition` into `store` (or finds it expanded; `replace` discards a
/// stored sweep of the same name from another definition), then [`run_expanded_sweep`].
pub async fn run_sweep_definition(
    store: &Store,
    definition: &SweepDefinition,
    replace: bool,
    options: &RunOptions,
    stop: Arc<AtomicBool>,
) -> Result<SweepReport> {
    let expansion = store
        .expand_until(&definition.plan(), replace, &stop)
        .await?;
    if !expansion.complete {
        let status = status_of(store, &definition.name).await?;
        return Ok(SweepReport {
            sweep: definition.name.clone(),
            expanded: true,
            summary: crate::runner::RunSummary {
                interrupted: true,
                ..Default::default()
            },
            status,
            retried: None,
            held: Vec::new(),
        });
    }
    let mut report =
        run_expanded_sweep(store, definition, expansion.sweep.id, options, stop).await?;
    report.expanded = expansion.created;
    Ok(report)
}

/// Solves every pending job of the expanded sweep `sweep_id` until none is left or `stop` is
/// set, and reports what the run did and where the sweep stands.
pub async fn run_expanded_sweep(
    store: &Store,
    definition: &SweepDefinition,
    sweep_id: i64,
    options: &RunOptions,
    stop: Arc<AtomicBool>,
) -> Result<SweepReport> {
    let summary = run_sweep(store, definition, sweep_id, options, stop).await?;
    let status = status_of(store, &definition.name).await?;
    let held = if status.running > 0 {
        store.holders(sweep_id).await?
    } else {
        Vec::new()
    };
    Ok(SweepReport {
        sweep: definition.name.clone(),
        expanded: false,
        summary,
        status,
        retried: None,
        held,
    })
}

/// The status of sweep `name` (empty if it is not stored).
async fn status_of(store: &Store, name: &str) -> Result<SweepStatus> {
    Ok(store
        .status(Some(name))
        .await?
        .into_iter()
        .next()
        .unwrap_or_default())
}

/// What `sweep retry` is asked to do.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RetryRequest {
    /// Only the conditions at these (speed m/s, climb degrees); all when empty.
    pub conditions: Vec<(f64, f64)>,
    /// Solver settings to record on the retried jobs (each job's last ones otherwise).
    pub solver: SolverOptions,
    /// Also the conditions found infeasible (their failed and skipped jobs), clearing that.
    pub infeasible: bool,
}

/// `sweep retry`'s first step: the failed jobs of sweep `name` (those of the conditions asked
/// for) back to pending, each with the solver settings of its next attempt recorded. A retry
/// never repeats the failed computation: each job starts from its start point moved by its
/// attempt count's perturbation (docs/sweep-file.md, "Retrying"). Returns the sweep's
/// definition and id, and how many jobs.
pub async fn retry_failed(
    store: &Store,
    name: &str,
    request: &RetryRequest,
) -> Result<(SweepDefinition, i64, u64)> {
    let sweep = store.sweep(name).await?;
    let definition = SweepDefinition::from_canonical_json(&sweep.definition_json)?;
    let conditions = store.conditions(sweep.id).await?;
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
    let mut ids: Vec<i64> = Vec::new();
    for &(speed, climb) in &request.conditions {
        let matching: Vec<i64> = conditions
            .iter()
            .filter(|c| close(c.speed_mps, speed) && close(c.climb_deg, climb))
            .map(|c| c.id)
            .collect();
        if matching.is_empty() {
            return Err(crate::store::NotFound::Condition {
                sweep: name.to_string(),
                speed_mps: speed,
                climb_deg: climb,
                speeds: conditions
                    .iter()
                    .filter(|c| close(c.climb_deg, climb))
                    .map(|c| c.speed_mps)
                    .collect(),
            }
            .into());
        }
        ids.extend(matching);
    }
    let base = definition.solver;
    let next = |previous: Option<SolverSettings>, attempts: i64| {
        let mut settings = previous.unwrap_or(base);
        request.solver.apply(&mut settings);
        settings.perturbation = u32::try_from(attempts.max(1)).unwrap_or(u32::MAX);
        settings
    };
    next(None, 1).validate().map_err(InputError::from)?;
    let filter = (!ids.is_empty()).then_some(ids.as_slice());
    let count = store
        .retry(sweep.id, filter, request.infeasible, next)
        .await?;
    Ok((definition, sweep.id, count))
}
