//! A continuation sweep's conditions as the runner advances them (docs/optimiser.md,
//! "Continuation"): what each has solved, its converged optima as its children's seeds, and the
//! jobs of its next stage, written at most once however many runners try at the same time.

use super::*;
use crate::optimise::Variable;
use std::collections::HashMap;
use wingbeat_physics::VARIABLE_COUNT;

/// How far a continuation condition's starts have come (`conditions.continuation_stage`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// No jobs yet: its starts come from its parents once they are solved.
    Awaiting,
    /// Its seeded jobs: the parents' optima and space-filling points.
    Seeded,
    /// One job from where its probe met the force balance (no seeded start converged).
    Probing,
    /// The full design (the coarse lattice, or no other start converged).
    Full,
}

impl Stage {
    const NAMES: [(&'static str, Stage); 4] = [
        ("awaiting", Self::Awaiting),
        ("seeded", Self::Seeded),
        ("probing", Self::Probing),
        ("full", Self::Full),
    ];

    /// The stored name.
    pub fn name(self) -> &'static str {
        Self::NAMES
            .iter()
            .find(|(_, s)| *s == self)
            .map(|(n, _)| *n)
            .expect("every stage is named")
    }

    /// The stage of a stored name.
    pub fn parse(name: &str) -> Option<Self> {
        Self::NAMES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, s)| *s)
    }
}

/// Where a job starts (`jobs.start_json`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JobStart {
    /// The sweep's own design's point of the job's start index (NULL).
    Design,
    /// This point, user units in the order of [`crate::optimise::Variable::EVERY`] (a JSON
    /// array).
    At([f64; wingbeat_physics::VARIABLE_COUNT]),
    /// Where its condition's probe meets the force balance (`"probe"`); nowhere, if the probe
    /// meets it nowhere ([`crate::optimise::PROBE_UNBALANCED`]).
    Probe,
}

impl JobStart {
    /// As stored.
    pub fn to_json(&self) -> Option<String> {
        match self {
            Self::Design => None,
            Self::At(point) => Some(serde_json::json!(point.to_vec()).to_string()),
            Self::Probe => Some("\"probe\"".to_string()),
        }
    }

    /// From the stored text (anything else than a point or `"probe"` reads as the design's).
    pub fn from_json(text: Option<&str>) -> Self {
        let Some(text) = text else {
            return Self::Design;
        };
        match serde_json::from_str::<serde_json::Value>(text) {
            Ok(serde_json::Value::String(s)) if s == "probe" => Self::Probe,
            Ok(value) => serde_json::from_value::<[f64; wingbeat_physics::VARIABLE_COUNT]>(value)
                .map_or(Self::Design, Self::At),
            Err(_) => Self::Design,
        }
    }
}

/// A condition of a continuation sweep, as its stage is judged.
#[derive(Debug, Clone, PartialEq, Eq, sqlx::FromRow)]
pub struct ContinuationCondition {
    /// Condition row id.
    pub id: i64,
    /// Its index in the grid.
    pub condition_index: i64,
    /// Its continuation level.
    pub level: i64,
    /// Its stage's stored name ([`Stage::parse`]).
    pub stage: String,
    /// Jobs pending or running.
    pub unfinished: i64,
    /// Jobs converged.
    pub converged: i64,
    /// Jobs written.
    pub jobs_total: i64,
    /// Whether it is marked infeasible (1) or not (0).
    pub infeasible: i64,
}

impl ContinuationCondition {
    /// Its stage (an unknown name reads as awaiting, which makes nothing until it is known).
    pub fn stage(&self) -> Stage {
        Stage::parse(&self.stage).unwrap_or(Stage::Awaiting)
    }
}

/// A converged solution of a condition: its variables (user units, in the order of
/// [`Variable::EVERY`]) and its power, W.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StoredOptimum {
    /// Its variables.
    pub variables: [f64; VARIABLE_COUNT],
    /// Its mean power, W.
    pub power_w: f64,
}

/// A job a continuation stage writes.
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuationJob {
    /// Its start index within the condition (unique there).
    pub start_index: usize,
    /// Where it starts.
    pub start: JobStart,
    /// Its place in the condition's claim order.
    pub claim_rank: i64,
    /// Its solver settings, where not the sweep's own.
    pub solver: Option<SolverSettings>,
}

/// Whether condition `c` of a continuation sweep awaits its next starts: its parents' results,
/// or, all its seeded or probe starts finished and none converged, its next stage (false for
/// every condition of the other sweeps).
pub(super) const AWAITING_SQL: &str = "(COALESCE(c.continuation_stage, '') = 'awaiting' \
     OR (COALESCE(c.continuation_stage, '') IN ('seeded', 'probing') AND c.jobs_done = 0 \
     AND c.infeasible_reason IS NULL AND c.jobs_done + c.jobs_failed + c.jobs_skipped = c.jobs_total))";

/// Conditions per `IN (…)` list of a read.
const IDS_PER_STATEMENT: usize = 500;

impl Store {
    /// Every condition of continuation sweep `sweep_id`, in grid order.
    pub async fn continuation_conditions(
        &self,
        sweep_id: i64,
    ) -> StoreResult<Vec<ContinuationCondition>> {
        let sql = "SELECT id, condition_index, continuation_level AS level, continuation_stage AS stage, \
                   CAST(jobs_total - jobs_done - jobs_failed - jobs_skipped AS BIGINT) AS unfinished, \
                   jobs_done AS converged, jobs_total, \
                   CAST(CASE WHEN infeasible_reason IS NULL THEN 0 ELSE 1 END AS BIGINT) AS infeasible \
                   FROM conditions WHERE sweep_id = $1 AND continuation_level IS NOT NULL \
                   ORDER BY condition_index";
        Ok(on_pool!(self, pool => sqlx::query_as(sql).bind(sweep_id).fetch_all(pool).await?))
    }

    /// The converged solutions of each of `condition_ids`, in start order.
    pub async fn converged_optima(
        &self,
        condition_ids: &[i64],
    ) -> StoreResult<HashMap<i64, Vec<StoredOptimum>>> {
        let mut found: HashMap<i64, Vec<StoredOptimum>> = HashMap::new();
        for ids in condition_ids.chunks(IDS_PER_STATEMENT) {
            let list: Vec<String> = (1..=ids.len()).map(|k| format!("${k}")).collect();
            let sql = format!(
                "SELECT s.condition_id, s.frequency_hz, s.elevation_amplitude_deg, \
                 s.pronation_amplitude_deg, s.stroke_plane_deg, s.extension_amplitude, \
                 s.elevation_offset_deg, s.pronation_offset_deg, s.downstroke_share, s.power_w \
                 FROM solutions s JOIN jobs j ON j.id = s.job_id WHERE s.condition_id IN ({}) \
                 ORDER BY s.condition_id, j.start_index",
                list.join(", ")
            );
            type Row = (i64, f64, f64, f64, f64, f64, f64, f64, f64, f64);
            let rows: Vec<Row> = on_pool!(self, pool => {
                let mut query = sqlx::query_as(sqlx::AssertSqlSafe(sql));
                for id in ids {
                    query = query.bind(*id);
                }
                query.fetch_all(pool).await?
            });
            for (condition_id, f, phi, theta, gamma, e, phi0, theta0, tau, power_w) in rows {
                let mut variables = [0.0; VARIABLE_COUNT];
                for (v, value) in Variable::EVERY
                    .iter()
                    .zip([f, phi, theta, gamma, e, phi0, theta0, tau])
                {
                    variables[v.index()] = value;
                }
                found
                    .entry(condition_id)
                    .or_default()
                    .push(StoredOptimum { variables, power_w });
            }
        }
        Ok(found)
    }

    /// The stored failure of condition `condition_id`'s probe job, if it has one that failed.
    pub async fn probe_failure(&self, condition_id: i64) -> StoreResult<Option<String>> {
        let sql = "SELECT last_error FROM jobs WHERE condition_id = $1 AND start_json = $2 AND state = 'failed'";
        let found: Option<Option<String>> = on_pool!(self, pool => sqlx::query_scalar(sql)
            .bind(condition_id)
            .bind(JobStart::Probe.to_json())
            .fetch_optional(pool)
            .await?);
        Ok(found.flatten())
    }

    /// Moves condition `condition_id` from stage `from` to `to` and writes `jobs`, in one
    /// transaction; nothing when it is no longer at `from` (another runner moved it first).
    /// Says whether it moved it.
    pub async fn advance_condition(
        &self,
        condition_id: i64,
        from: Stage,
        to: Stage,
        jobs: &[ContinuationJob],
    ) -> StoreResult<bool> {
        let mut moved = false;
        on_pool!(self, pool => {
            let mut tx = pool.begin().await?;
            let claimed = sqlx::query(
                "UPDATE conditions SET continuation_stage = $3 WHERE id = $1 AND continuation_stage = $2",
            )
            .bind(condition_id)
            .bind(from.name())
            .bind(to.name())
            .execute(&mut *tx)
            .await?
            .rows_affected();
            if claimed == 1 {
                let mut written = 0i64;
                for job in jobs {
                    let paper = match job.start {
                        JobStart::At(point) => crate::optimise::paper_five(point),
                        // Made by the worker; the columns are informational.
                        JobStart::Design | JobStart::Probe => [0.0; 5],
                    };
                    written += sqlx::query(
                        "INSERT INTO jobs (sweep_id, condition_id, start_index, start_frequency_hz, \
                         start_elevation_amplitude_deg, start_pronation_amplitude_deg, start_stroke_plane_deg, \
                         start_extension_amplitude, claim_rank, solver_json, start_json) \
                         SELECT c.sweep_id, c.id, $2, $3, $4, $5, $6, $7, $8, $9, $10 FROM conditions c WHERE c.id = $1 \
                         ON CONFLICT (condition_id, start_index) DO NOTHING",
                    )
                    .bind(condition_id)
                    .bind(job.start_index as i64)
                    .bind(paper[0])
                    .bind(paper[1])
                    .bind(paper[2])
                    .bind(paper[3])
                    .bind(paper[4])
                    .bind(job.claim_rank)
                    .bind(job.solver.map(|s| serde_json::to_string(&s).expect("settings serialise")))
                    .bind(job.start.to_json())
                    .execute(&mut *tx)
                    .await?
                    .rows_affected() as i64;
                }
                sqlx::query("UPDATE conditions SET jobs_total = jobs_total + $2 WHERE id = $1")
                    .bind(condition_id)
                    .bind(written)
                    .execute(&mut *tx)
                    .await?;
                moved = true;
            }
            tx.commit().await?;
        });
        Ok(moved)
    }
}
