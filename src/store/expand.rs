//! Sweeps and their expansion into conditions and jobs.

use super::*;

impl Store {
    /// The stored sweep named `name`.
    pub async fn find_sweep(&self, name: &str) -> StoreResult<Option<StoredSweep>> {
        let sql = "SELECT id, name, definition_json, definition_hash FROM sweeps WHERE name = $1";
        Ok(on_pool!(self, pool => sqlx::query_as(sql).bind(name).fetch_optional(pool).await?))
    }

    /// Every stored sweep, by name.
    pub async fn sweeps(&self) -> StoreResult<Vec<StoredSweep>> {
        let sql = "SELECT id, name, definition_json, definition_hash FROM sweeps ORDER BY name";
        Ok(on_pool!(self, pool => sqlx::query_as(sql).fetch_all(pool).await?))
    }

    /// Expands `plan` into conditions and jobs, or finds it already expanded. A sweep of the
    /// same name expanded from a different definition is refused unless `replace`, which
    /// deletes it (and its results) first.
    pub async fn expand(&self, plan: &ExpansionPlan, replace: bool) -> StoreResult<Expansion> {
        let hash = sha256_hex(&plan.definition_json);
        if let Some(existing) = self.find_sweep(&plan.name).await? {
            if existing.definition_hash == hash {
                return Ok(Expansion {
                    sweep: existing,
                    created: false,
                });
            }
            if !replace {
                return Err(Error::Store(format!(
                    "sweep `{}` in this database was expanded from a different definition (stored hash {}, file hash {}); \
                     give the changed sweep a new `name`, or run again with --replace to discard the stored sweep and its results",
                    plan.name,
                    &existing.definition_hash[..12],
                    &hash[..12]
                )));
            }
            on_pool!(self, pool => {
                sqlx::query("DELETE FROM sweeps WHERE id = $1")
                    .bind(existing.id)
                    .execute(pool)
                    .await?;
            });
        }
        on_pool!(self, pool => {
            let mut tx = pool.begin().await?;
            sqlx::query(INSERT_SWEEP)
            .bind(&plan.name)
            .bind(&plan.definition_json)
            .bind(&hash)
            .bind(PROGRAM_VERSION)
            .bind(now_ms())
            .execute(&mut *tx)
            .await?;
            let sweep_id: i64 = sqlx::query_scalar("SELECT id FROM sweeps WHERE name = $1")
                .bind(&plan.name)
                .fetch_one(&mut *tx)
                .await?;
            for (index, condition) in plan.conditions.iter().enumerate() {
                let vertical = condition.speed_mps
                    * FlightCondition::new(condition.speed_mps, condition.climb_deg)
                        .climb_rad
                        .sin();
                sqlx::query(INSERT_CONDITION)
                .bind(sweep_id)
                .bind(index as i64)
                .bind(condition.speed_mps)
                .bind(condition.climb_deg)
                .bind(vertical)
                .bind(&condition.parameters_json)
                .execute(&mut *tx)
                .await?;
                let condition_id: i64 = sqlx::query_scalar(
                    "SELECT id FROM conditions WHERE sweep_id = $1 AND condition_index = $2",
                )
                .bind(sweep_id)
                .bind(index as i64)
                .fetch_one(&mut *tx)
                .await?;
                for (start_index, start) in condition.starts.iter().enumerate() {
                    sqlx::query(
                        "INSERT INTO jobs (sweep_id, condition_id, start_index, start_frequency_hz, start_elevation_amplitude_deg, \
                         start_pronation_amplitude_deg, start_stroke_plane_deg, start_extension_amplitude) \
                         VALUES ($1, $2, $3, $4, $5, $6, $7, $8) ON CONFLICT (condition_id, start_index) DO NOTHING",
                    )
                    .bind(sweep_id)
                    .bind(condition_id)
                    .bind(start_index as i64)
                    .bind(start[0])
                    .bind(start[1])
                    .bind(start[2])
                    .bind(start[3])
                    .bind(start[4])
                    .execute(&mut *tx)
                    .await?;
                }
            }
            tx.commit().await?;
        });
        let sweep = self
            .find_sweep(&plan.name)
            .await?
            .ok_or_else(|| Error::Store("sweep vanished after expansion".to_string()))?;
        Ok(Expansion {
            sweep,
            created: true,
        })
    }

    /// Conditions of a sweep, in grid order.
    pub async fn conditions(&self, sweep_id: i64) -> StoreResult<Vec<StoredCondition>> {
        let sql = "SELECT id, speed_mps, climb_deg, parameters_json FROM conditions WHERE sweep_id = $1 ORDER BY condition_index";
        Ok(on_pool!(self, pool => sqlx::query_as(sql).bind(sweep_id).fetch_all(pool).await?))
    }
}
