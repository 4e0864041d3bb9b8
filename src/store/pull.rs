//! `db pull`: copies sweeps, conditions, jobs and solutions from one store into another (a
//! PostgreSQL queue into a local SQLite file) by their unique keys, never by row ids. It is
//! incremental and idempotent; `running` jobs arrive as `pending`, so the copy is a resumable
//! sweep.

use super::{Backend, INSERT_SWEEP, RECOUNT_CONDITIONS, Store, StoreResult};

#[derive(sqlx::FromRow)]
struct ConditionRecord {
    condition_index: i64,
    speed_mps: f64,
    climb_deg: f64,
    vertical_speed_mps: f64,
    parameters_json: String,
    infeasible_reason: Option<String>,
    solve_time_s: f64,
    first_start_ms: Option<i64>,
    last_finish_ms: Option<i64>,
}

#[derive(sqlx::FromRow)]
struct AliasRecord {
    condition_index: i64,
    climb_deg: f64,
}

#[derive(sqlx::FromRow)]
struct JobRecord {
    condition_index: i64,
    start_index: i64,
    start_frequency_hz: f64,
    start_elevation_amplitude_deg: f64,
    start_pronation_amplitude_deg: f64,
    start_stroke_plane_deg: f64,
    start_extension_amplitude: f64,
    state: String,
    attempts: i64,
    last_error: Option<String>,
    solver_json: Option<String>,
    started_ms: Option<i64>,
    finished_ms: Option<i64>,
    wall_time_s: Option<f64>,
    evaluations: Option<i64>,
    claim_rank: i64,
    infeasibility: Option<String>,
}

#[derive(sqlx::FromRow)]
struct SolutionRecord {
    condition_index: i64,
    start_index: i64,
    frequency_hz: f64,
    elevation_amplitude_deg: f64,
    pronation_amplitude_deg: f64,
    stroke_plane_deg: f64,
    extension_amplitude: f64,
    power_w: f64,
    residual_x_n: f64,
    residual_z_n: f64,
    min_hand_clearance_m: f64,
    iterations: i64,
    evaluations: i64,
    flight_power_w: Option<f64>,
    induced_power_w: Option<f64>,
    profile_power_w: Option<f64>,
    aerodynamic_work_w: Option<f64>,
    energy_deficit_w: Option<f64>,
    elevation_offset_deg: f64,
    pronation_offset_deg: f64,
    downstroke_share: f64,
}

#[derive(sqlx::FromRow)]
struct SweepRecord {
    name: String,
    definition_json: String,
    definition_hash: String,
    program_version: String,
    created_ms: i64,
    expanded_ms: Option<i64>,
}

/// What a pull changed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PullSummary {
    /// Sweeps copied (new or already there).
    pub sweeps: usize,
    /// Job rows inserted or brought up to date.
    pub jobs_changed: u64,
    /// Solution rows inserted.
    pub solutions_added: u64,
}

const SWEEP_SQL: &str = "SELECT name, definition_json, definition_hash, program_version, created_ms, expanded_ms FROM sweeps WHERE name = $1";
const CONDITIONS_SQL: &str = "SELECT c.condition_index, c.speed_mps, c.climb_deg, c.vertical_speed_mps, c.parameters_json, c.infeasible_reason, \
     c.solve_time_s, c.first_start_ms, c.last_finish_ms \
     FROM conditions c JOIN sweeps sw ON sw.id = c.sweep_id WHERE sw.name = $1 ORDER BY c.condition_index";
const ALIASES_SQL: &str = "SELECT c.condition_index, a.climb_deg FROM condition_aliases a JOIN conditions c ON c.id = a.condition_id \
     JOIN sweeps sw ON sw.id = c.sweep_id WHERE sw.name = $1 ORDER BY c.condition_index, a.climb_deg";
const JOBS_SQL: &str = "SELECT c.condition_index, j.start_index, j.start_frequency_hz, j.start_elevation_amplitude_deg, \
     j.start_pronation_amplitude_deg, j.start_stroke_plane_deg, j.start_extension_amplitude, j.state, j.attempts, j.last_error, \
     j.solver_json, j.started_ms, j.finished_ms, j.wall_time_s, j.evaluations, j.claim_rank, j.infeasibility FROM jobs j \
     JOIN conditions c ON c.id = j.condition_id JOIN sweeps sw ON sw.id = j.sweep_id WHERE sw.name = $1 \
     ORDER BY c.condition_index, j.start_index";
const SOLUTIONS_SQL: &str = "SELECT c.condition_index, j.start_index, s.frequency_hz, s.elevation_amplitude_deg, \
     s.pronation_amplitude_deg, s.stroke_plane_deg, s.extension_amplitude, s.power_w, s.residual_x_n, s.residual_z_n, \
     s.min_hand_clearance_m, s.iterations, s.evaluations, s.flight_power_w, s.induced_power_w, s.profile_power_w, \
     s.aerodynamic_work_w, s.energy_deficit_w, s.elevation_offset_deg, s.pronation_offset_deg, s.downstroke_share \
     FROM solutions s JOIN jobs j ON j.id = s.job_id \
     JOIN conditions c ON c.id = s.condition_id JOIN sweeps sw ON sw.id = c.sweep_id WHERE sw.name = $1 \
     ORDER BY c.condition_index, j.start_index";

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
                 solver_json, started_ms, finished_ms, wall_time_s, evaluations, claim_rank, infeasibility) \
                 SELECT $1, c.id, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, $17, $18 FROM conditions c \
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
            .execute(&mut *$tx)
            .await?
            .rows_affected();
        }
        changed
    }};
}

/// Inside a transaction: adds the pulled solutions not already here; how many.
macro_rules! pull_solutions {
    ($tx:expr, $sweep_id:expr, $rows:expr) => {{
        let mut changed = 0u64;
        for s in $rows {
            changed += sqlx::query(
                "INSERT INTO solutions (job_id, condition_id, frequency_hz, elevation_amplitude_deg, pronation_amplitude_deg, \
                 stroke_plane_deg, extension_amplitude, power_w, residual_x_n, residual_z_n, min_hand_clearance_m, iterations, evaluations, \
                 flight_power_w, induced_power_w, profile_power_w, aerodynamic_work_w, energy_deficit_w, \
                 elevation_offset_deg, pronation_offset_deg, downstroke_share) \
                 SELECT j.id, c.id, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, $17, $18, $19, $20, $21, $22 \
                 FROM conditions c \
                 JOIN jobs j ON j.condition_id = c.id AND j.start_index = $3 \
                 WHERE c.sweep_id = $1 AND c.condition_index = $2 ON CONFLICT (job_id) DO NOTHING",
            )
            .bind($sweep_id)
            .bind(s.condition_index)
            .bind(s.start_index)
            .bind(s.frequency_hz)
            .bind(s.elevation_amplitude_deg)
            .bind(s.pronation_amplitude_deg)
            .bind(s.stroke_plane_deg)
            .bind(s.extension_amplitude)
            .bind(s.power_w)
            .bind(s.residual_x_n)
            .bind(s.residual_z_n)
            .bind(s.min_hand_clearance_m)
            .bind(s.iterations)
            .bind(s.evaluations)
            .bind(s.flight_power_w)
            .bind(s.induced_power_w)
            .bind(s.profile_power_w)
            .bind(s.aerodynamic_work_w)
            .bind(s.energy_deficit_w)
            .bind(s.elevation_offset_deg)
            .bind(s.pronation_offset_deg)
            .bind(s.downstroke_share)
            .execute(&mut *$tx)
            .await?
            .rows_affected();
        }
        changed
    }};
}

impl Store {
    /// Copies the sweeps named (all when `names` is empty) from this store into `target`.
    pub async fn pull_into(&self, target: &Store, names: &[String]) -> StoreResult<PullSummary> {
        let names: Vec<String> = if names.is_empty() {
            self.sweeps().await?.into_iter().map(|s| s.name).collect()
        } else {
            names.to_vec()
        };
        let mut summary = PullSummary::default();
        for name in &names {
            let sweep: Option<SweepRecord> = on_pool!(self, pool => sqlx::query_as(SWEEP_SQL).bind(name).fetch_optional(pool).await?);
            let sweep = sweep.ok_or_else(|| crate::error::NotFound::Sweep {
                name: name.clone(),
                database: self.location().to_string(),
            })?;
            let conditions: Vec<ConditionRecord> = on_pool!(self, pool => sqlx::query_as(CONDITIONS_SQL).bind(name).fetch_all(pool).await?);
            let aliases: Vec<AliasRecord> = on_pool!(self, pool => sqlx::query_as(ALIASES_SQL).bind(name).fetch_all(pool).await?);
            let jobs: Vec<JobRecord> =
                on_pool!(self, pool => sqlx::query_as(JOBS_SQL).bind(name).fetch_all(pool).await?);
            let solutions: Vec<SolutionRecord> = on_pool!(self, pool => sqlx::query_as(SOLUTIONS_SQL).bind(name).fetch_all(pool).await?);
            target
                .absorb(
                    &sweep,
                    &conditions,
                    &aliases,
                    &jobs,
                    &solutions,
                    &mut summary,
                )
                .await?;
            summary.sweeps += 1;
        }
        Ok(summary)
    }

    /// Writes one pulled sweep in one transaction, matching rows by their unique keys.
    async fn absorb(
        &self,
        sweep: &SweepRecord,
        conditions: &[ConditionRecord],
        aliases: &[AliasRecord],
        jobs: &[JobRecord],
        solutions: &[SolutionRecord],
        summary: &mut PullSummary,
    ) -> StoreResult<()> {
        if let Some(existing) = self.find_sweep(&sweep.name).await?
            && existing.definition_hash != sweep.definition_hash
        {
            return Err(crate::error::Conflict::Pull {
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
                     infeasible_reason, solve_time_s, first_start_ms, last_finish_ms) \
                     VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10) ON CONFLICT (sweep_id, condition_index) \
                     DO UPDATE SET infeasible_reason = excluded.infeasible_reason, solve_time_s = excluded.solve_time_s, \
                     first_start_ms = excluded.first_start_ms, last_finish_ms = excluded.last_finish_ms",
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
