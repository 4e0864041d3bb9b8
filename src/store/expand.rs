//! Sweeps and their expansion into conditions and jobs. A sweep is expanded in transactions of
//! about [`EXPANSION_CHUNK_JOBS`] jobs, so that the write-ahead log stays small however large
//! the sweep; the sweep's `expanded_ms` is set by the last, and until then the next expansion
//! of the same definition carries on where the last committed transaction ended.

use super::*;
use crate::sweep::StartSet;

/// Jobs written per transaction while a sweep is expanded (a few MB of log each).
pub const EXPANSION_CHUNK_JOBS: usize = 50_000;

/// Conditions per multi-row `INSERT` (9 values each, well inside both backends' limits on
/// bound values).
const CONDITIONS_PER_STATEMENT: usize = 200;

/// Starts per `INSERT … SELECT` (7 values each).
const STARTS_PER_STATEMENT: usize = 2_000;

impl Store {
    /// The stored sweep named `name`.
    pub async fn find_sweep(&self, name: &str) -> StoreResult<Option<StoredSweep>> {
        let sql = "SELECT id, name, definition_json, definition_hash, expanded_ms FROM sweeps WHERE name = $1";
        Ok(on_pool!(self, pool => sqlx::query_as(sql).bind(name).fetch_optional(pool).await?))
    }

    /// The stored sweep `name`, or [`NotFound::Sweep`] naming this
    /// database.
    pub async fn sweep(&self, name: &str) -> StoreResult<StoredSweep> {
        self.find_sweep(name)
            .await?
            .ok_or_else(|| self.no_sweep(name).into())
    }

    /// That this database has no sweep `name`.
    pub fn no_sweep(&self, name: &str) -> super::NotFound {
        super::NotFound::Sweep {
            name: name.to_string(),
            database: self.location().to_string(),
        }
    }

    /// Every stored sweep, by name.
    pub async fn sweeps(&self) -> StoreResult<Vec<StoredSweep>> {
        let sql = "SELECT id, name, definition_json, definition_hash, expanded_ms FROM sweeps ORDER BY name";
        Ok(on_pool!(self, pool => sqlx::query_as(sql).fetch_all(pool).await?))
    }

    /// Expands `plan` into conditions and jobs, or finds it already expanded (or carries on
    /// with an expansion that was interrupted). A sweep of the same name expanded from a
    /// different definition is refused unless `replace`, which deletes it (and its results)
    /// first.
    pub async fn expand(&self, plan: &ExpansionPlan, replace: bool) -> StoreResult<Expansion> {
        let never = std::sync::atomic::AtomicBool::new(false);
        self.expand_until(plan, replace, &never).await
    }

    /// [`Store::expand`] that stops after the transaction being written once `stop` is set:
    /// what it wrote is kept, and the next expansion of the same definition carries on
    /// ([`Expansion::complete`] says whether it finished).
    pub async fn expand_until(
        &self,
        plan: &ExpansionPlan,
        replace: bool,
        stop: &std::sync::atomic::AtomicBool,
    ) -> StoreResult<Expansion> {
        let hash = sha256_hex(&plan.definition_json);
        if let Some(existing) = self.find_sweep(&plan.name).await? {
            if existing.definition_hash == hash {
                if existing.expanded_ms.is_some() {
                    return Ok(Expansion {
                        sweep: existing,
                        created: false,
                        complete: true,
                    });
                }
                // An interrupted expansion: carried on below.
            } else if !replace {
                return Err(crate::store::Conflict::Definition {
                    sweep: plan.name.clone(),
                    stored: existing.definition_hash.chars().take(12).collect(),
                    given: hash.chars().take(12).collect(),
                }
                .into());
            } else {
                on_pool!(self, pool => {
                    sqlx::query("DELETE FROM sweeps WHERE id = $1")
                        .bind(existing.id)
                        .execute(pool)
                        .await?;
                });
            }
        }
        on_pool!(self, pool => {
            sqlx::query(INSERT_SWEEP)
                .bind(&plan.name)
                .bind(&plan.definition_json)
                .bind(&hash)
                .bind(PROGRAM_VERSION)
                .bind(now_ms())
                .bind(None::<i64>)
                .execute(pool)
                .await?;
        });
        let sweep = self.find_sweep(&plan.name).await?.ok_or_else(|| {
            crate::sweep::Unreadable::Vanished {
                sweep: plan.name.clone(),
            }
        })?;
        if !self.expand_conditions(sweep.id, plan, stop).await? {
            return Ok(Expansion {
                sweep,
                created: true,
                complete: false,
            });
        }
        on_pool!(self, pool => {
            sqlx::query("UPDATE sweeps SET expanded_ms = $1 WHERE id = $2")
                .bind(now_ms())
                .bind(sweep.id)
                .execute(pool)
                .await?;
        });
        let sweep = self.find_sweep(&plan.name).await?.ok_or_else(|| {
            crate::sweep::Unreadable::Vanished {
                sweep: plan.name.clone(),
            }
        })?;
        Ok(Expansion {
            sweep,
            created: true,
            complete: true,
        })
    }

    /// Writes the plan's conditions that are not stored yet, with their jobs and aliases, in
    /// transactions of about [`EXPANSION_CHUNK_JOBS`] jobs. Each transaction writes whole
    /// conditions, so a stored condition has all its jobs and the expansion resumes after the
    /// last stored one. The conditions are made chunk by chunk, so that memory does not grow
    /// with the grid. `stop`, when set, ends it after the chunk being written (the next
    /// expansion carries on).
    async fn expand_conditions(
        &self,
        sweep_id: i64,
        plan: &ExpansionPlan,
        stop: &std::sync::atomic::AtomicBool,
    ) -> StoreResult<bool> {
        let stored: i64 = on_pool!(self, pool => sqlx::query_scalar(
            "SELECT COALESCE(MAX(condition_index), -1) FROM conditions WHERE sweep_id = $1",
        )
        .bind(sweep_id)
        .fetch_one(pool)
        .await?);
        let mut next = usize::try_from(stored + 1).unwrap_or(0);
        let count = plan.condition_count();
        let mut starts: Option<(usize, StartSet)> = None;
        while next < count {
            if stop.load(std::sync::atomic::Ordering::SeqCst) {
                return Ok(false);
            }
            // Consecutive conditions of one start set, up to the chunk's size (at least one).
            let first = plan.condition(next);
            let set = first.start_set;
            // A continuation level above 0 is written without jobs (its starts come later).
            let awaiting = first.awaits_starts();
            if starts.as_ref().is_none_or(|(id, _)| *id != set) {
                starts = Some((set, plan.start_set(set)));
            }
            let start_set = &starts.as_ref().expect("set above").1;
            let per_condition = if awaiting {
                1
            } else {
                start_set.points.len().max(1)
            };
            let mut chunk = vec![first];
            while next + chunk.len() < count
                && (chunk.len() + 1) * per_condition <= EXPANSION_CHUNK_JOBS
            {
                let condition = plan.condition(next + chunk.len());
                if condition.start_set != set || condition.awaits_starts() != awaiting {
                    break;
                }
                chunk.push(condition);
            }
            let no_starts = StartSet::new(Vec::new());
            let chunk_starts = if awaiting { &no_starts } else { start_set };
            self.expand_chunk(sweep_id, next, &chunk, chunk_starts)
                .await?;
            next += chunk.len();
        }
        Ok(true)
    }

    /// The plan's conditions `first..` (`conditions`, of one start set `starts`), their
    /// aliases and their jobs, in one transaction.
    async fn expand_chunk(
        &self,
        sweep_id: i64,
        first: usize,
        conditions: &[PlannedCondition],
        starts: &StartSet,
    ) -> StoreResult<()> {
        let end = first + conditions.len();
        on_pool!(self, pool => {
            let mut tx = pool.begin().await?;
            for (offset, batch) in conditions.chunks(CONDITIONS_PER_STATEMENT).enumerate() {
                let base = first + offset * CONDITIONS_PER_STATEMENT;
                let sql = insert_conditions_sql(batch.len());
                let mut query = sqlx::query(sqlx::AssertSqlSafe(sql));
                for (k, condition) in batch.iter().enumerate() {
                    let vertical = condition.speed_mps
                        * FlightCondition::new(condition.speed_mps, condition.climb_deg)
                            .climb_rad
                            .sin();
                    let stage = condition.continuation_level.map(|level| {
                        if level == 0 { "full" } else { "awaiting" }
                    });
                    query = query
                        .bind(sweep_id)
                        .bind((base + k) as i64)
                        .bind(condition.speed_mps)
                        .bind(condition.climb_deg)
                        .bind(vertical)
                        .bind(condition.parameters.to_json())
                        .bind(starts.points.len() as i64)
                        .bind(condition.continuation_level.map(|l| l as i64))
                        .bind(stage);
                }
                query.execute(&mut *tx).await?;
            }
            for (k, condition) in conditions.iter().enumerate() {
                for &climb in &condition.alias_climbs_deg {
                    sqlx::query(
                        "INSERT INTO condition_aliases (condition_id, climb_deg) \
                         SELECT c.id, $3 FROM conditions c WHERE c.sweep_id = $1 AND c.condition_index = $2 \
                         ON CONFLICT DO NOTHING",
                    )
                    .bind(sweep_id)
                    .bind((first + k) as i64)
                    .bind(climb)
                    .execute(&mut *tx)
                    .await?;
                }
            }
            for (offset, slice) in starts.points.chunks(STARTS_PER_STATEMENT).enumerate() {
                let from = offset * STARTS_PER_STATEMENT;
                let sql = insert_jobs_sql(slice.len());
                let mut query = sqlx::query(sqlx::AssertSqlSafe(sql))
                    .bind(sweep_id)
                    .bind(first as i64)
                    .bind((end - 1) as i64);
                for (k, point) in slice.iter().enumerate() {
                    query = query.bind((from + k) as i64);
                    for value in point {
                        query = query.bind(*value);
                    }
                    query = query.bind(start_rank(starts, from + k));
                }
                query.execute(&mut *tx).await?;
            }
            tx.commit().await?;
        });
        Ok(())
    }

    /// Conditions of a sweep, in grid order.
    pub async fn conditions(&self, sweep_id: i64) -> StoreResult<Vec<StoredCondition>> {
        let sql = "SELECT id, speed_mps, climb_deg, parameters_json AS parameters FROM conditions WHERE sweep_id = $1 ORDER BY condition_index";
        Ok(on_pool!(self, pool => sqlx::query_as(sql).bind(sweep_id).fetch_all(pool).await?))
    }
}

fn start_rank(starts: &StartSet, index: usize) -> i64 {
    starts.claim_ranks[index]
}

/// `INSERT INTO conditions` of `count` rows, each with its job count and continuation level
/// and stage.
fn insert_conditions_sql(count: usize) -> String {
    let rows: Vec<String> = (0..count)
        .map(|k| {
            let values: Vec<String> = (1..=9).map(|i| format!("${}", 9 * k + i)).collect();
            format!("({})", values.join(", "))
        })
        .collect();
    format!(
        "INSERT INTO conditions (sweep_id, condition_index, speed_mps, climb_deg, vertical_speed_mps, parameters_json, jobs_total, \
         continuation_level, continuation_stage) \
         VALUES {} ON CONFLICT (sweep_id, condition_index) DO NOTHING",
        rows.join(", ")
    )
}

/// Every job of conditions `$2..=$3` of sweep `$1` for `count` starts (`$4…`, seven values
/// each: index, the five start values, claim rank), by one `INSERT … SELECT`.
fn insert_jobs_sql(count: usize) -> String {
    let rows: Vec<String> = (0..count)
        .map(|k| {
            let p = 3 + 7 * k;
            format!(
                "(${}, ${}, ${}, ${}, ${}, ${}, ${})",
                p + 1,
                p + 2,
                p + 3,
                p + 4,
                p + 5,
                p + 6,
                p + 7
            )
        })
        .collect();
    format!(
        "WITH s (start_index, f, phi, theta, gamma, e, claim_rank) AS (VALUES {}) \
         INSERT INTO jobs (sweep_id, condition_id, start_index, start_frequency_hz, start_elevation_amplitude_deg, \
         start_pronation_amplitude_deg, start_stroke_plane_deg, start_extension_amplitude, claim_rank) \
         SELECT $1, c.id, s.start_index, s.f, s.phi, s.theta, s.gamma, s.e, s.claim_rank \
         FROM conditions c CROSS JOIN s WHERE c.sweep_id = $1 AND c.condition_index BETWEEN $2 AND $3 \
         ORDER BY c.condition_index, s.start_index \
         ON CONFLICT (condition_id, start_index) DO NOTHING",
        rows.join(", ")
    )
}
