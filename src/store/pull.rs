//! `db pull`: copies sweeps, conditions, jobs and solutions from one store into another (a
//! PostgreSQL queue into a local SQLite file) by their unique keys, never by row ids. It is
//! incremental and idempotent; `running` jobs arrive as `pending`, so the copy is a resumable
//! sweep.

use super::queue::{insert_solution_sql, insert_solution_values};
use super::rows::{SOLUTION_VALUE_COLUMNS, SolutionValues};
use super::{Backend, INSERT_SWEEP, RECOUNT_CONDITIONS, Store, StoreResult};

#[derive(Debug, Clone, sqlx::FromRow)]
pub(super) struct ConditionRecord {
    pub(super) condition_index: i64,
    pub(super) speed_mps: f64,
    pub(super) climb_deg: f64,
    pub(super) vertical_speed_mps: f64,
    pub(super) parameters_json: String,
    pub(super) infeasible_reason: Option<String>,
    pub(super) solve_time_s: f64,
    pub(super) first_start_ms: Option<i64>,
    pub(super) last_finish_ms: Option<i64>,
    pub(super) continuation_level: Option<i64>,
    pub(super) continuation_stage: Option<String>,
}

#[derive(Debug, Clone, sqlx::FromRow)]
pub(super) struct AliasRecord {
    pub(super) condition_index: i64,
    pub(super) climb_deg: f64,
}

#[derive(Debug, Clone, sqlx::FromRow)]
pub(super) struct JobRecord {
    pub(super) condition_index: i64,
    pub(super) start_index: i64,
    pub(super) start_frequency_hz: f64,
    pub(super) start_elevation_amplitude_deg: f64,
    pub(super) start_pronation_amplitude_deg: f64,
    pub(super) start_stroke_plane_deg: f64,
    pub(super) start_extension_amplitude: f64,
    pub(super) state: String,
    pub(super) attempts: i64,
    pub(super) last_error: Option<String>,
    pub(super) solver_json: Option<String>,
    pub(super) started_ms: Option<i64>,
    pub(super) finished_ms: Option<i64>,
    pub(super) wall_time_s: Option<f64>,
    pub(super) evaluations: Option<i64>,
    pub(super) claim_rank: i64,
    pub(super) infeasibility: Option<String>,
    pub(super) start_json: Option<String>,
}

#[derive(Debug, Clone, sqlx::FromRow)]
pub(super) struct SolutionRecord {
    pub(super) condition_index: i64,
    pub(super) start_index: i64,
    #[sqlx(flatten)]
    pub(super) values: SolutionValues,
    pub(super) checksum: Option<String>,
}

/// Every row of one sweep, as read from the source.
pub(super) struct Records {
    pub(super) sweep: SweepRecord,
    pub(super) conditions: Vec<ConditionRecord>,
    pub(super) aliases: Vec<AliasRecord>,
    pub(super) jobs: Vec<JobRecord>,
    pub(super) solutions: Vec<SolutionRecord>,
}

#[derive(Debug, Clone, sqlx::FromRow)]
pub(super) struct SweepRecord {
    pub(super) name: String,
    pub(super) definition_json: String,
    pub(super) definition_hash: String,
    pub(super) program_version: String,
    pub(super) created_ms: i64,
    pub(super) expanded_ms: Option<i64>,
}

/// What a pull changed.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct PullSummary {
    /// Sweeps copied (new or already there).
    pub sweeps: usize,
    /// Job rows inserted or brought up to date.
    pub jobs_changed: u64,
    /// Solution rows inserted.
    pub solutions_added: u64,
    /// From a damaged file: what was read past the damage and what could not be, one line
    /// each (empty when every row was read).
    pub unreadable: Vec<String>,
}

pub(super) const SWEEP_SQL: &str = "SELECT name, definition_json, definition_hash, program_version, created_ms, expanded_ms FROM sweeps WHERE name = $1";
const CONDITIONS_SQL: &str = "SELECT c.condition_index, c.speed_mps, c.climb_deg, c.vertical_speed_mps, c.parameters_json, c.infeasible_reason, \
     c.solve_time_s, c.first_start_ms, c.last_finish_ms, c.continuation_level, c.continuation_stage \
     FROM conditions c JOIN sweeps sw ON sw.id = c.sweep_id WHERE sw.name = $1 ORDER BY c.condition_index";
const ALIASES_SQL: &str = "SELECT c.condition_index, a.climb_deg FROM condition_aliases a JOIN conditions c ON c.id = a.condition_id \
     JOIN sweeps sw ON sw.id = c.sweep_id WHERE sw.name = $1 ORDER BY c.condition_index, a.climb_deg";
const JOBS_SQL: &str = "SELECT c.condition_index, j.start_index, j.start_frequency_hz, j.start_elevation_amplitude_deg, \
     j.start_pronation_amplitude_deg, j.start_stroke_plane_deg, j.start_extension_amplitude, j.state, j.attempts, j.last_error, \
     j.solver_json, j.started_ms, j.finished_ms, j.wall_time_s, j.evaluations, j.claim_rank, j.infeasibility, j.start_json FROM jobs j \
     JOIN conditions c ON c.id = j.condition_id JOIN sweeps sw ON sw.id = j.sweep_id WHERE sw.name = $1 \
     ORDER BY c.condition_index, j.start_index";
/// Every solution of sweep `$1` with its condition's and start's indices.
fn solutions_sql() -> String {
    let values: Vec<String> = SOLUTION_VALUE_COLUMNS
        .iter()
        .map(|c| format!("s.{c}"))
        .collect();
    format!(
        "SELECT c.condition_index, j.start_index, {}, s.checksum \
         FROM solutions s JOIN jobs j ON j.id = s.job_id \
         JOIN conditions c ON c.id = s.condition_id JOIN sweeps sw ON sw.id = c.sweep_id WHERE sw.name = $1 \
         ORDER BY c.condition_index, j.start_index",
        values.join(", ")
    )
}

/// Inside a transaction: brings the pulled jobs up to date; how many rows changed.
macro_rules! pull_jobs {
    ($tx:expr, $sweep_id:expr, $rows:expr) => {{
        let mut changed = 0u64;
        // A job is brought up to date unless it is already done here; a job running at
        // the source arrives pending (no runner here holds it).
        for j in $rows {
            let state = if j.state == "running" { "pending" } else { j.state.as_str() };
            changed += sqlx::query(
                "INSERT INTO jobs (sweep_id, condition_id, start_index, start_frequency_hz, start_elevation_amplitude_deg, \
                 start_pronation_amplitude_deg, start_stroke_plane_deg, start_extension_amplitude, state, attempts, last_error, \
                 solver_json, started_ms, finished_ms, wall_time_s, evaluations, claim_rank, infeasibility, start_json) \
                 SELECT $1, c.id, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, $17, $18, $19 FROM conditions c \
                 WHERE c.sweep_id = $1 AND c.condition_index = $2 \
                 ON CONFLICT (condition_id, start_index) DO UPDATE SET state = excluded.state, attempts = excluded.attempts, \
                 last_error = excluded.last_error, solver_json = excluded.solver_json, started_ms = excluded.started_ms, \
                 finished_ms = excluded.finished_ms, wall_time_s = excluded.wall_time_s, evaluations = excluded.evaluations, \
                 infeasibility = excluded.infeasibility \
                 WHERE jobs.state <> 'done' AND (jobs.state <> excluded.state OR jobs.attempts <> excluded.attempts)",
            )
            .bind($sweep_id)
            .bind(j.condition_index)
            .bind(j.start_index)
            .bind(j.start_frequency_hz)
            .bind(j.start_elevation_amplitude_deg)
            .bind(j.start_pronation_amplitude_deg)
            .bind(j.start_stroke_plane_deg)
            .bind(j.start_extension_amplitude)
            .bind(state)
            .bind(j.attempts)
            .bind(&j.last_error)
            .bind(&j.solver_json)
            .bind(j.started_ms)
            .bind(j.finished_ms)
            .bind(j.wall_time_s)
            .bind(j.evaluations)
            .bind(j.claim_rank)
            .bind(&j.infeasibility)
            .bind(&j.start_json)
            .execute(&mut *$tx)
            .await?
            .rows_affected();
        }
        changed
    }};
}

/// Inside a transaction: adds the pulled solutions not already here, each with the checksum
/// it was stored with; how many.
macro_rules! pull_solutions {
    ($tx:expr, $sweep_id:expr, $rows:expr) => {{
        let mut changed = 0u64;
        for s in $rows {
            let ids: Option<(i64, i64)> = sqlx::query_as(
                "SELECT j.id, c.id FROM conditions c JOIN jobs j ON j.condition_id = c.id AND j.start_index = $3 \
                 WHERE c.sweep_id = $1 AND c.condition_index = $2",
            )
            .bind($sweep_id)
            .bind(s.condition_index)
            .bind(s.start_index)
            .fetch_optional(&mut *$tx)
            .await?;
            if let Some((job_id, condition_id)) = ids {
                changed += insert_solution_values!(
                    $tx,
                    job_id,
                    condition_id,
                    &s.values,
                    s.checksum.clone()
                );
            }
        }
        changed
    }};
}

impl Store {
    /// Copies the sweeps named (all when `names` is empty) from this store into `target`. A
    /// sweep that a damaged SQLite file cannot give whole is rescued table by table: every row
    /// that can still be read is copied, and [`PullSummary::unreadable`] says what could not be.
    pub async fn pull_into(&self, target: &Store, names: &[String]) -> StoreResult<PullSummary> {
        let here = |e: super::StoreError| e.at(self.location());
        let names: Vec<String> = if names.is_empty() {
            self.sweeps()
                .await
                .map_err(here)?
                .into_iter()
                .map(|s| s.name)
                .collect()
        } else {
            names.to_vec()
        };
        let mut summary = PullSummary::default();
        for name in &names {
            let records = match self.read_whole(name).await {
                Err(super::StoreError::Storage(e))
                    if e.fault == super::StorageFault::Malformed
                        && matches!(self.backend, Backend::Sqlite(_)) =>
                {
                    self.rescue(name, &mut summary.unreadable)
                        .await
                        .map_err(here)?
                }
                other => other.map_err(here)?,
            };
            target.absorb(&records, &mut summary).await?;
            summary.sweeps += 1;
        }
        Ok(summary)
    }

    /// Every row of sweep `name`.
    async fn read_whole(&self, name: &str) -> StoreResult<Records> {
        let sweep: Option<SweepRecord> = on_pool!(self, pool => sqlx::query_as(SWEEP_SQL).bind(name).fetch_optional(pool).await?);
        let sweep = sweep.ok_or_else(|| self.no_sweep(name))?;
        let conditions: Vec<ConditionRecord> = on_pool!(self, pool => sqlx::query_as(CONDITIONS_SQL).bind(name).fetch_all(pool).await?);
        let aliases: Vec<AliasRecord> =
            on_pool!(self, pool => sqlx::query_as(ALIASES_SQL).bind(name).fetch_all(pool).await?);
        let jobs: Vec<JobRecord> =
            on_pool!(self, pool => sqlx::query_as(JOBS_SQL).bind(name).fetch_all(pool).await?);
        let solutions: Vec<SolutionRecord> = on_pool!(self, pool => sqlx::query_as(sqlx::AssertSqlSafe(solutions_sql())).bind(name).fetch_all(pool).await?);
        Ok(Records {
            sweep,
            conditions,
            aliases,
            jobs,
            solutions,
        })
    }

    /// Writes one pulled sweep in one transaction, matching rows by their unique keys.
    async fn absorb(&self, records: &Records, summary: &mut PullSummary) -> StoreResult<()> {
        let Records {
            sweep,
            conditions,
            aliases,
            jobs,
            solutions,
        } = records;
        if let Some(existing) = self.find_sweep(&sweep.name).await?
            && existing.definition_hash != sweep.definition_hash
        {
            return Err(crate::store::Conflict::Pull {
                sweep: sweep.name.clone(),
                target: self.location().to_string(),
            }
            .into());
        }
        on_pool!(self, pool => {
            let mut tx = pool.begin().await?;
            sqlx::query(INSERT_SWEEP)
            .bind(&sweep.name)
            .bind(&sweep.definition_json)
            .bind(&sweep.definition_hash)
            .bind(&sweep.program_version)
            .bind(sweep.created_ms)
            .bind(sweep.expanded_ms)
            .execute(&mut *tx)
            .await?;
            let sweep_id: i64 = sqlx::query_scalar("SELECT id FROM sweeps WHERE name = $1")
                .bind(&sweep.name)
                .fetch_one(&mut *tx)
                .await?;
            for c in conditions {
                sqlx::query(
                    "INSERT INTO conditions (sweep_id, condition_index, speed_mps, climb_deg, vertical_speed_mps, parameters_json, \
                     infeasible_reason, solve_time_s, first_start_ms, last_finish_ms, continuation_level, continuation_stage) \
                     VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12) ON CONFLICT (sweep_id, condition_index) \
                     DO UPDATE SET infeasible_reason = excluded.infeasible_reason, solve_time_s = excluded.solve_time_s, \
                     first_start_ms = excluded.first_start_ms, last_finish_ms = excluded.last_finish_ms, \
                     continuation_stage = excluded.continuation_stage",
                )
                .bind(sweep_id)
                .bind(c.condition_index)
                .bind(c.speed_mps)
                .bind(c.climb_deg)
                .bind(c.vertical_speed_mps)
                .bind(&c.parameters_json)
                .bind(&c.infeasible_reason)
                .bind(c.solve_time_s)
                .bind(c.first_start_ms)
                .bind(c.last_finish_ms)
                .bind(c.continuation_level)
                .bind(&c.continuation_stage)
                .execute(&mut *tx)
                .await?;
            }
            for a in aliases {
                sqlx::query(
                    "INSERT INTO condition_aliases (condition_id, climb_deg) SELECT c.id, $3 FROM conditions c \
                     WHERE c.sweep_id = $1 AND c.condition_index = $2 ON CONFLICT DO NOTHING",
                )
                .bind(sweep_id)
                .bind(a.condition_index)
                .bind(a.climb_deg)
                .execute(&mut *tx)
                .await?;
            }
            summary.jobs_changed += pull_jobs!(tx, sweep_id, jobs);
            summary.solutions_added += pull_solutions!(tx, sweep_id, solutions);
            sqlx::query(RECOUNT_CONDITIONS).bind(sweep_id).execute(&mut *tx).await?;
            sqlx::query("UPDATE sweeps SET expanded_ms = $1 WHERE id = $2 AND expanded_ms IS NULL")
                .bind(sweep.expanded_ms)
                .bind(sweep_id)
                .execute(&mut *tx)
                .await?;
            tx.commit().await?;
        });
        Ok(())
    }
}
