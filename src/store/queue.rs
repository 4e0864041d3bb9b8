//! The job queue: runners and their heartbeats, claims, commits, releases, retries, and the
//! reclaiming of jobs left by dead runners. Every change of a job's state updates its
//! condition's tally in the same transaction (docs/database.md); a commit also applies the
//! infeasibility rule ([`crate::optimise::infeasible_after`]).

use super::rows::{SOLUTION_VALUE_COLUMNS, SolutionValues};
use super::*;
use crate::optimise::infeasible_after;
use std::collections::BTreeMap;

/// What a commit did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Committed {
    /// Jobs written (those this runner still held).
    pub written: usize,
    /// Conditions to probe, with their certified failures: a sixteenth of their starts failed
    /// with a certificate, none converged ([`crate::optimise::infeasible_after`]).
    pub suspects: Vec<(i64, usize)>,
    /// Every condition of the committed jobs that is marked infeasible now, by this runner or
    /// another (their jobs still in a runner's hands are skipped rather than solved).
    pub marked: Vec<i64>,
    /// Conditions that had been found infeasible but where a start has now converged after
    /// all: their skipped jobs are pending again.
    pub revived: Vec<i64>,
}

/// The change to one condition's tally from one transaction.
#[derive(Debug, Clone, Copy, Default)]
struct Tally {
    done: i64,
    failed: i64,
    skipped: i64,
    solve_time_s: f64,
    first_start_ms: Option<i64>,
    last_finish_ms: Option<i64>,
}

impl Tally {
    fn add(&mut self, state: &str, wall_time_s: f64, started_ms: Option<i64>, finished_ms: i64) {
        match state {
            "done" => self.done += 1,
            "failed" => self.failed += 1,
            _ => self.skipped += 1,
        }
        if state != "skipped" {
            self.solve_time_s += wall_time_s;
            self.first_start_ms = match (self.first_start_ms, started_ms) {
                (Some(a), Some(b)) => Some(a.min(b)),
                (a, b) => a.or(b),
            };
            self.last_finish_ms = Some(
                self.last_finish_ms
                    .map_or(finished_ms, |l| l.max(finished_ms)),
            );
        }
    }
}

/// Adds a tally to its condition's row.
const ADD_TALLY: &str = "UPDATE conditions SET jobs_done = jobs_done + $2, jobs_failed = jobs_failed + $3, \
     jobs_skipped = jobs_skipped + $4, solve_time_s = solve_time_s + $5, \
     first_start_ms = CASE WHEN $6 IS NULL THEN first_start_ms WHEN first_start_ms IS NULL OR first_start_ms > $6 THEN $6 ELSE first_start_ms END, \
     last_finish_ms = CASE WHEN $7 IS NULL THEN last_finish_ms WHEN last_finish_ms IS NULL OR last_finish_ms < $7 THEN $7 ELSE last_finish_ms END \
     WHERE id = $1";

/// Writes tallies inside a transaction (one statement per condition).
macro_rules! add_tallies {
    ($tx:expr, $tallies:expr) => {
        for (condition_id, t) in $tallies {
            sqlx::query(ADD_TALLY)
                .bind(condition_id)
                .bind(t.done)
                .bind(t.failed)
                .bind(t.skipped)
                .bind(t.solve_time_s)
                .bind(t.first_start_ms)
                .bind(t.last_finish_ms)
                .execute(&mut *$tx)
                .await?;
        }
    };
}

/// Stores a converged run's solution row inside a transaction (at most one per job), with the
/// checksum of its values.
macro_rules! insert_solution {
    ($tx:expr, $o:expr) => {{
        let o: &JobOutcome = $o;
        insert_solution_values!(
            $tx,
            o.job_id,
            o.condition_id,
            &SolutionValues::of_run(&o.run),
            None
        );
    }};
}

/// Inserts a solution row of job `$job_id` of condition `$condition_id` with `$values` and
/// the checksum `$checksum` (an `Option<String>`: a copied row keeps the one it was stored
/// with, so that a copy never hides a change; `None` computes it), unless the job has one;
/// the statement's number of rows.
macro_rules! insert_solution_values {
    ($tx:expr, $job_id:expr, $condition_id:expr, $values:expr, $checksum:expr) => {{
        let values: &SolutionValues = $values;
        let sql = insert_solution_sql();
        sqlx::query(sqlx::AssertSqlSafe(sql))
            .bind($job_id)
            .bind($condition_id)
            .bind(values.frequency_hz)
            .bind(values.elevation_amplitude_deg)
            .bind(values.pronation_amplitude_deg)
            .bind(values.stroke_plane_deg)
            .bind(values.extension_amplitude)
            .bind(values.power_w)
            .bind(values.residual_x_n)
            .bind(values.residual_z_n)
            .bind(values.min_hand_clearance_m)
            .bind(values.iterations)
            .bind(values.evaluations)
            .bind(values.flight_power_w)
            .bind(values.induced_power_w)
            .bind(values.profile_power_w)
            .bind(values.aerodynamic_work_w)
            .bind(values.energy_deficit_w)
            .bind(values.elevation_offset_deg)
            .bind(values.pronation_offset_deg)
            .bind(values.downstroke_share)
            .bind(Option::<String>::from($checksum).unwrap_or_else(|| values.checksum()))
            .execute(&mut *$tx)
            .await?
            .rows_affected()
    }};
}
pub(super) use insert_solution_values;

/// `INSERT INTO solutions` of one row: the job, the condition, [`SOLUTION_VALUE_COLUMNS`]
/// and the checksum, as `$1…`.
pub(super) fn insert_solution_sql() -> String {
    let columns = SOLUTION_VALUE_COLUMNS.join(", ");
    let values: Vec<String> = (1..=SOLUTION_VALUE_COLUMNS.len() + 3)
        .map(|k| format!("${k}"))
        .collect();
    format!(
        "INSERT INTO solutions (job_id, condition_id, {columns}, checksum) VALUES ({}) \
         ON CONFLICT (job_id) DO NOTHING",
        values.join(", ")
    )
}

/// Inside a transaction: a condition marked infeasible in which a start converged is not, after
/// all; its skipped jobs go back to pending and it is pushed onto `revived`.
macro_rules! revive_feasible {
    ($tx:expr, $tallies:expr, $revived:expr) => {
        for (&condition_id, t) in $tallies {
            if t.done == 0 {
                continue;
            }
            let marked: Option<Option<String>> = sqlx::query_scalar(
                "SELECT infeasible_reason FROM conditions WHERE id = $1",
            )
            .bind(condition_id)
            .fetch_optional(&mut *$tx)
            .await?;
            if let Some(Some(_)) = marked {
                let revived = sqlx::query(
                    "UPDATE jobs SET state = 'pending', last_error = NULL WHERE condition_id = $1 AND state = 'skipped'",
                )
                .bind(condition_id)
                .execute(&mut *$tx)
                .await?
                .rows_affected() as i64;
                sqlx::query(
                    "UPDATE conditions SET infeasible_reason = NULL, jobs_skipped = jobs_skipped - $2 WHERE id = $1",
                )
                .bind(condition_id)
                .bind(revived)
                .execute(&mut *$tx)
                .await?;
                $revived.push(condition_id);
            }
        }
    };
}

impl Store {
    /// Records a live runner, its heartbeat by the database's clock.
    pub async fn register_runner(&self, id: &str, host: &str, pid: u32) -> StoreResult<()> {
        let sql = format!(
            "INSERT INTO runners (id, host, pid, started_ms, heartbeat_ms) VALUES ($1, $2, $3, {now}, {now})",
            now = self.now_sql()
        );
        on_pool!(self, pool => {
            sqlx::query(sqlx::AssertSqlSafe(sql))
                .bind(id)
                .bind(host)
                .bind(i64::from(pid))
                .execute(pool)
                .await?;
        });
        Ok(())
    }

    /// Says that a runner is still alive (by the database's clock).
    pub async fn heartbeat(&self, id: &str) -> StoreResult<()> {
        let sql = format!(
            "UPDATE runners SET heartbeat_ms = {} WHERE id = $1",
            self.now_sql()
        );
        on_pool!(self, pool => {
            sqlx::query(sqlx::AssertSqlSafe(sql)).bind(id).execute(pool).await?;
        });
        Ok(())
    }

    /// Removes a runner that is stopping, handing any job it still holds back.
    pub async fn unregister_runner(&self, id: &str) -> StoreResult<()> {
        on_pool!(self, pool => {
            let mut tx = pool.begin().await?;
            sqlx::query(
                "UPDATE jobs SET state = 'pending', runner_id = NULL WHERE state = 'running' AND runner_id = $1",
            )
            .bind(id)
            .execute(&mut *tx)
            .await?;
            sqlx::query("DELETE FROM runners WHERE id = $1")
                .bind(id)
                .execute(&mut *tx)
                .await?;
            tx.commit().await?;
        });
        Ok(())
    }

    /// Takes back every job held by a runner that is gone: one on this host whose process no
    /// longer exists, or any whose heartbeat (database clock) is older than `stale_after`. The
    /// jobs of those runners, named by the runners' ids, go back to pending, or to failed
    /// (`abandoned`) after [`MAX_ATTEMPTS`] claims. Returns how many jobs were taken back.
    pub async fn reclaim_stale(&self, host: &str, stale_after: Duration) -> StoreResult<u64> {
        let sql = format!(
            "SELECT id, host, pid, {} - heartbeat_ms AS age_ms FROM runners",
            self.now_sql()
        );
        let runners: Vec<RunnerHealth> =
            on_pool!(self, pool => sqlx::query_as(sqlx::AssertSqlSafe(sql)).fetch_all(pool).await?);
        let dead: Vec<String> = runners
            .into_iter()
            .filter(|r| {
                (r.host == host && !process_alive(r.pid))
                    || r.age_ms > stale_after.as_millis() as i64
            })
            .map(|r| r.id)
            .collect();
        let abandoned = format!(
            "abandoned: claimed {MAX_ATTEMPTS} times by runners that stopped without finishing it"
        );
        let mut reclaimed = 0;
        on_pool!(self, pool => {
            let mut tx = pool.begin().await?;
            let mut tallies: BTreeMap<i64, Tally> = BTreeMap::new();
            for id in &dead {
                let rows: Vec<(i64, String, Option<i64>, Option<f64>)> = sqlx::query_as(
                    "UPDATE jobs SET state = CASE WHEN attempts >= $2 THEN 'failed' ELSE 'pending' END, \
                     last_error = CASE WHEN attempts >= $2 THEN $3 ELSE last_error END, runner_id = NULL \
                     WHERE state = 'running' AND runner_id = $1 RETURNING condition_id, state, started_ms, wall_time_s",
                )
                .bind(id)
                .bind(MAX_ATTEMPTS)
                .bind(&abandoned)
                .fetch_all(&mut *tx)
                .await?;
                reclaimed += rows.len() as u64;
                for (condition_id, state, started_ms, wall) in rows {
                    if state == "failed" {
                        tallies.entry(condition_id).or_default().add(
                            "failed",
                            wall.unwrap_or(0.0),
                            started_ms,
                            now_ms(),
                        );
                    }
                }
                sqlx::query("DELETE FROM runners WHERE id = $1")
                    .bind(id)
                    .execute(&mut *tx)
                    .await?;
            }
            add_tallies!(tx, &tallies);
            tx.commit().await?;
        });
        Ok(reclaimed)
    }

    /// Claims up to `limit` pending jobs of a sweep for `runner_id`, atomically: two runners
    /// never get the same job (on PostgreSQL by `FOR UPDATE SKIP LOCKED`, on SQLite by its
    /// single writer). Conditions are claimed in grid order, and each condition's jobs in its
    /// spread order (`claim_rank`).
    pub async fn claim(
        &self,
        sweep_id: i64,
        runner_id: &str,
        limit: usize,
    ) -> StoreResult<Vec<ClaimedJob>> {
        self.claim_except(sweep_id, runner_id, limit, &[]).await
    }

    /// [`Store::claim`], passing over the jobs of conditions `except` (those being probed).
    pub async fn claim_except(
        &self,
        sweep_id: i64,
        runner_id: &str,
        limit: usize,
        except: &[i64],
    ) -> StoreResult<Vec<ClaimedJob>> {
        let excluded = if except.is_empty() {
            String::new()
        } else {
            let list: Vec<String> = (0..except.len()).map(|k| format!("${}", k + 5)).collect();
            format!(" AND condition_id NOT IN ({})", list.join(", "))
        };
        let lock = match self.backend {
            Backend::Sqlite(_) => "",
            Backend::Postgres(_) => " FOR UPDATE SKIP LOCKED",
        };
        let sql = format!(
            "UPDATE jobs SET state = 'running', runner_id = $1, started_ms = $2, attempts = attempts + 1 \
             WHERE id IN (SELECT id FROM jobs WHERE sweep_id = $3 AND state = 'pending'{excluded} \
             ORDER BY condition_id, claim_rank LIMIT $4{lock}) \
             RETURNING id, condition_id, start_index, solver_json, start_json"
        );
        let rows: Vec<ClaimRow> = on_pool!(self, pool => {
            let mut query = sqlx::query_as(sqlx::AssertSqlSafe(sql))
                .bind(runner_id)
                .bind(now_ms())
                .bind(sweep_id)
                .bind(limit as i64);
            for id in except {
                query = query.bind(*id);
            }
            query.fetch_all(pool).await?
        });
        let mut jobs: Vec<ClaimedJob> = rows.into_iter().map(ClaimedJob::from).collect();
        jobs.sort_by_key(|j| j.job_id);
        Ok(jobs)
    }

    /// Hands claimed jobs that were not started back to pending.
    pub async fn release(&self, runner_id: &str, job_ids: &[i64]) -> StoreResult<()> {
        on_pool!(self, pool => {
            let mut tx = pool.begin().await?;
            for id in job_ids {
                sqlx::query(
                    "UPDATE jobs SET state = 'pending', runner_id = NULL, attempts = attempts - 1 \
                     WHERE id = $1 AND state = 'running' AND runner_id = $2",
                )
                .bind(id)
                .bind(runner_id)
                .execute(&mut *tx)
                .await?;
            }
            tx.commit().await?;
        });
        Ok(())
    }

    /// Commits finished jobs in one transaction: converged runs become `done` with a solution
    /// row, the others `failed` with their reason (or `skipped`, for a job whose condition was
    /// found infeasible before it started). A job this runner no longer holds (reclaimed by
    /// another) is skipped, so nothing is ever stored twice. In the same transaction each
    /// condition's tally is updated; a start that converges in a condition marked infeasible
    /// revives it; and conditions where [`infeasible_after`] starts failed with a certificate
    /// and none converged are returned for the runner to probe.
    pub async fn commit(&self, runner_id: &str, outcomes: &[JobOutcome]) -> StoreResult<Committed> {
        let now = now_ms();
        let mut committed = Committed::default();
        on_pool!(self, pool => {
            let mut tx = pool.begin().await?;
            let mut tallies: BTreeMap<i64, Tally> = BTreeMap::new();
            let mut certified: BTreeMap<i64, ()> = BTreeMap::new();
            for o in outcomes {
                let run = &o.run;
                let (state, error) = o.state_and_error();
                let signature = o.signature();
                let started: Option<Option<i64>> = sqlx::query_scalar(
                    "UPDATE jobs SET state = $1, last_error = $2, runner_id = NULL, finished_ms = $3, wall_time_s = $4, \
                     evaluations = $5, infeasibility = $8 \
                     WHERE id = $6 AND state = 'running' AND runner_id = $7 RETURNING started_ms",
                )
                .bind(state)
                .bind(error)
                .bind(now)
                .bind(o.wall_time_s)
                .bind(run.evaluations as i64)
                .bind(o.job_id)
                .bind(runner_id)
                .bind(&signature)
                .fetch_optional(&mut *tx)
                .await?;
                let Some(started_ms) = started else {
                    continue;
                };
                committed.written += 1;
                tallies
                    .entry(o.condition_id)
                    .or_default()
                    .add(state, o.wall_time_s, started_ms, now);
                if signature.is_some() {
                    certified.insert(o.condition_id, ());
                }
                if run.converged && !o.skipped {
                    insert_solution!(tx, o);
                }
            }
            add_tallies!(tx, &tallies);
            revive_feasible!(tx, &tallies, committed.revived);
            // Conditions where a sixteenth of the starts failed with a certificate and none
            // converged: the runner probes them (`crate::optimise::probe`).
            for condition_id in certified.into_keys() {
                let (done, total, marked, failed): (i64, i64, Option<String>, i64) = sqlx::query_as(
                    "SELECT c.jobs_done, c.jobs_total, c.infeasible_reason, \
                     (SELECT COUNT(*) FROM jobs j WHERE j.condition_id = c.id AND j.state = 'failed' AND j.infeasibility IS NOT NULL) \
                     FROM conditions c WHERE c.id = $1",
                )
                .bind(condition_id)
                .fetch_one(&mut *tx)
                .await?;
                if done == 0 && marked.is_none() && failed >= infeasible_after(total as usize) as i64 {
                    committed.suspects.push((condition_id, failed as usize));
                }
            }
            for &condition_id in tallies.keys() {
                let marked: bool = sqlx::query_scalar(
                    "SELECT infeasible_reason IS NOT NULL FROM conditions WHERE id = $1",
                )
                .bind(condition_id)
                .fetch_one(&mut *tx)
                .await?;
                if marked {
                    committed.marked.push(condition_id);
                }
            }
            tx.commit().await?;
        });
        Ok(committed)
    }

    /// Adds a probe's wall time to its condition's solve time (so that a sweep's time spent is
    /// whole).
    pub async fn add_probe_time(&self, condition_id: i64, seconds: f64) -> StoreResult<()> {
        on_pool!(self, pool => {
            sqlx::query("UPDATE conditions SET solve_time_s = solve_time_s + $2 WHERE id = $1")
                .bind(condition_id)
                .bind(seconds)
                .execute(pool)
                .await?;
        });
        Ok(())
    }

    /// The failed jobs of condition `condition_id` that carry an infeasibility certificate.
    pub async fn certified_failures(&self, condition_id: i64) -> StoreResult<usize> {
        let n: i64 = on_pool!(self, pool => sqlx::query_scalar(
            "SELECT COUNT(*) FROM jobs WHERE condition_id = $1 AND state = 'failed' AND infeasibility IS NOT NULL",
        )
        .bind(condition_id)
        .fetch_one(pool)
        .await?);
        Ok(n as usize)
    }

    /// Marks condition `condition_id` infeasible for `reason` and skips its pending jobs, unless
    /// one of its jobs has converged meanwhile or it is marked already. Returns the jobs skipped
    /// when it marked.
    pub async fn mark_infeasible(
        &self,
        condition_id: i64,
        reason: &str,
    ) -> StoreResult<Option<u64>> {
        let mut marked = None;
        on_pool!(self, pool => {
            let mut tx = pool.begin().await?;
            let claimed = sqlx::query(
                "UPDATE conditions SET infeasible_reason = $2 WHERE id = $1 AND jobs_done = 0 AND infeasible_reason IS NULL",
            )
            .bind(condition_id)
            .bind(reason)
            .execute(&mut *tx)
            .await?
            .rows_affected();
            if claimed == 1 {
                let skipped = sqlx::query(
                    "UPDATE jobs SET state = 'skipped', last_error = $2 WHERE condition_id = $1 AND state = 'pending'",
                )
                .bind(condition_id)
                .bind(format!("skipped: its condition is infeasible ({reason})"))
                .execute(&mut *tx)
                .await?
                .rows_affected() as i64;
                sqlx::query("UPDATE conditions SET jobs_skipped = jobs_skipped + $2 WHERE id = $1")
                    .bind(condition_id)
                    .bind(skipped)
                    .execute(&mut *tx)
                    .await?;
                marked = Some(skipped as u64);
            }
            tx.commit().await?;
        });
        Ok(marked)
    }

    /// Failed jobs of a sweep (optionally only those of conditions `condition_ids`) back to
    /// pending. Each job's solver settings for its next attempt come from `settings`, given the
    /// settings it last ran with (`None`: the sweep's own) and its attempt count; they are
    /// recorded on the job, so that its result can be recomputed. Conditions found infeasible
    /// keep their jobs unless `infeasible_too`, which puts their failed and skipped jobs back
    /// and clears the finding. Returns how many jobs.
    pub async fn retry(
        &self,
        sweep_id: i64,
        condition_ids: Option<&[i64]>,
        infeasible_too: bool,
        settings: impl Fn(Option<SolverSettings>, i64) -> SolverSettings,
    ) -> StoreResult<u64> {
        let ids: Vec<Option<i64>> = match condition_ids {
            Some(list) => list.iter().map(|&i| Some(i)).collect(),
            None => vec![None],
        };
        let mut count = 0;
        on_pool!(self, pool => {
            let mut tx = pool.begin().await?;
            let mut tallies: BTreeMap<i64, Tally> = BTreeMap::new();
            for id in &ids {
                let failed: Vec<RetryRow> = sqlx::query_as(
                    "SELECT j.id, j.condition_id, j.state, j.attempts, j.solver_json FROM jobs j JOIN conditions c ON c.id = j.condition_id \
                     WHERE j.sweep_id = $1 AND (CAST($2 AS BIGINT) IS NULL OR j.condition_id = $2) \
                     AND ((j.state = 'failed' AND ($3 OR c.infeasible_reason IS NULL)) OR (j.state = 'skipped' AND $3)) \
                     ORDER BY j.id",
                )
                .bind(sweep_id)
                .bind(*id)
                .bind(infeasible_too)
                .fetch_all(&mut *tx)
                .await?;
                for row in failed {
                    let previous = row.solver_json.and_then(|s| serde_json::from_str(&s).ok());
                    let next = settings(previous, row.attempts);
                    let json = serde_json::to_string(&next).expect("settings serialise");
                    let changed = sqlx::query(
                        "UPDATE jobs SET state = 'pending', solver_json = $1 WHERE id = $2 AND state IN ('failed', 'skipped')",
                    )
                    .bind(json)
                    .bind(row.id)
                    .execute(&mut *tx)
                    .await?
                    .rows_affected();
                    count += changed;
                    if changed > 0 {
                        let t = tallies.entry(row.condition_id).or_default();
                        if row.state == "failed" {
                            t.failed -= 1;
                        } else {
                            t.skipped -= 1;
                        }
                    }
                }
            }
            add_tallies!(tx, &tallies);
            if infeasible_too {
                for id in &ids {
                    sqlx::query(
                        "UPDATE conditions SET infeasible_reason = NULL WHERE sweep_id = $1 \
                         AND (CAST($2 AS BIGINT) IS NULL OR id = $2)",
                    )
                    .bind(sweep_id)
                    .bind(*id)
                    .execute(&mut *tx)
                    .await?;
                }
            }
            tx.commit().await?;
        });
        Ok(count)
    }
}

/// Whether a process with this pid exists on this host.
pub(super) fn process_alive(pid: i64) -> bool {
    if pid <= 0 || pid > i32::MAX as i64 {
        return false;
    }
    // Signal 0 checks existence; EPERM means it exists but is not ours.
    // SAFETY: `kill` with signal 0 sends nothing and touches no memory of ours; the pid is a
    // positive `i32` (checked above), so it names one process, not a group.
    let result = unsafe { libc::kill(pid as i32, 0) };
    result == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}
