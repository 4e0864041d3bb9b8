//! Reading results: sweep status, solutions for the figures and reports, listings, exports,
//! the energy budgets, and the read-only user query.

use super::*;

impl Store {
    /// Status of every sweep (or the one named).
    pub async fn status(&self, name: Option<&str>) -> StoreResult<Vec<SweepStatus>> {
        let sql = "SELECT sw.name, \
               SUM(CASE WHEN j.state = 'pending' THEN 1 ELSE 0 END) AS pending, \
               SUM(CASE WHEN j.state = 'running' THEN 1 ELSE 0 END) AS running, \
               SUM(CASE WHEN j.state = 'done' THEN 1 ELSE 0 END) AS done, \
               SUM(CASE WHEN j.state = 'failed' THEN 1 ELSE 0 END) AS failed, \
               MIN(j.started_ms) AS first_start_ms, MAX(j.finished_ms) AS last_finish_ms, \
               COALESCE(SUM(j.wall_time_s), 0.0) AS solve_time_s, \
               (SELECT COUNT(*) FROM conditions c WHERE c.sweep_id = sw.id) AS conditions, \
               (SELECT COUNT(*) FROM conditions c WHERE c.sweep_id = sw.id AND NOT EXISTS \
                  (SELECT 1 FROM jobs j2 WHERE j2.condition_id = c.id AND j2.state IN ('pending', 'running'))) AS conditions_finished \
             FROM sweeps sw LEFT JOIN jobs j ON j.sweep_id = sw.id \
             WHERE (CAST($1 AS TEXT) IS NULL OR sw.name = $1) GROUP BY sw.id, sw.name ORDER BY sw.name";
        let rows: Vec<StatusRow> =
            on_pool!(self, pool => sqlx::query_as(sql).bind(name).fetch_all(pool).await?);
        Ok(rows.into_iter().map(SweepStatus::from).collect())
    }

    /// Work left in the sweeps `sweep_ids`: pending jobs, and running jobs held by runners whose
    /// heartbeat (database clock) is younger than `live_within`.
    pub async fn work_left(&self, sweep_ids: &[i64], live_within: Duration) -> StoreResult<Work> {
        let sql = format!(
            "SELECT \
               SUM(CASE WHEN j.state = 'pending' THEN 1 ELSE 0 END) AS pending, \
               SUM(CASE WHEN j.state = 'running' AND r.id IS NOT NULL AND {now} - r.heartbeat_ms <= $2 THEN 1 ELSE 0 END) AS running_live, \
               SUM(CASE WHEN j.state = 'running' AND (r.id IS NULL OR {now} - r.heartbeat_ms > $2) THEN 1 ELSE 0 END) AS running_stale \
             FROM jobs j LEFT JOIN runners r ON r.id = j.runner_id WHERE j.sweep_id = $1",
            now = self.now_sql()
        );
        let mut work = Work::default();
        for &id in sweep_ids {
            let row: (Option<i64>, Option<i64>, Option<i64>) = on_pool!(self, pool => sqlx::query_as(sqlx::AssertSqlSafe(sql.clone()))
                .bind(id)
                .bind(live_within.as_millis() as i64)
                .fetch_one(pool)
                .await?);
            work.pending += row.0.unwrap_or(0);
            work.running_live += row.1.unwrap_or(0);
            work.running_stale += row.2.unwrap_or(0);
        }
        Ok(work)
    }

    /// Every converged run of a sweep, with its class, in condition and start order.
    pub async fn solutions(&self, sweep: &str) -> StoreResult<Vec<SolutionRow>> {
        let sql = "SELECT speed_mps, climb_deg, frequency_hz, elevation_amplitude_deg, pronation_amplitude_deg, stroke_plane_deg, \
             extension_amplitude, power_w, class, flight_power_w, induced_power_w, profile_power_w, aerodynamic_work_w FROM solutions_view WHERE sweep = $1 ORDER BY condition_index, start_index";
        Ok(on_pool!(self, pool => sqlx::query_as(sql).bind(sweep).fetch_all(pool).await?))
    }

    /// The global run of every condition of a sweep with the condition's parameter values (a
    /// JSON object), in condition order. Needs the `parameters` column (migration 0002).
    pub async fn globals_with_parameters(
        &self,
        sweep: &str,
    ) -> StoreResult<Vec<(String, SolutionRow)>> {
        #[derive(sqlx::FromRow)]
        struct Row {
            parameters: String,
            #[sqlx(flatten)]
            solution: SolutionRow,
        }
        let sql = "SELECT parameters, speed_mps, climb_deg, frequency_hz, elevation_amplitude_deg, pronation_amplitude_deg, \
             stroke_plane_deg, extension_amplitude, power_w, class, flight_power_w, induced_power_w, profile_power_w, aerodynamic_work_w FROM global_solutions WHERE sweep = $1 ORDER BY condition_index";
        let rows: Vec<Row> =
            on_pool!(self, pool => sqlx::query_as(sql).bind(sweep).fetch_all(pool).await?);
        Ok(rows
            .into_iter()
            .map(|r| (r.parameters, r.solution))
            .collect())
    }

    /// One converged run by its id, with the definition of its sweep.
    pub async fn solution(&self, solution_id: i64) -> StoreResult<Option<SolutionDetail>> {
        let sql = "SELECT v.sweep, v.speed_mps, v.climb_deg, v.frequency_hz, v.elevation_amplitude_deg, v.pronation_amplitude_deg, \
             v.stroke_plane_deg, v.extension_amplitude, v.power_w, v.class, v.flight_power_w, v.induced_power_w, v.profile_power_w, \
             v.aerodynamic_work_w, sw.definition_json, v.parameters FROM solutions_view v JOIN sweeps sw ON sw.name = v.sweep \
             WHERE v.solution_id = $1";
        Ok(
            on_pool!(self, pool => sqlx::query_as(sql).bind(solution_id).fetch_optional(pool).await?),
        )
    }

    /// Every sweep with its size, by name (`wingbeat sweep list`).
    pub async fn sweep_listing(&self) -> StoreResult<Vec<SweepListing>> {
        let sql = "SELECT s.name, s.program_version, s.definition_hash, \
             (SELECT COUNT(*) FROM conditions c WHERE c.sweep_id = s.id) AS conditions, \
             (SELECT COUNT(*) FROM jobs j WHERE j.sweep_id = s.id) AS jobs FROM sweeps s ORDER BY s.name";
        Ok(on_pool!(self, pool => sqlx::query_as(sql).fetch_all(pool).await?))
    }

    /// Every column of `solutions_view` for one sweep, in condition and start order (`wingbeat
    /// export`): its column names and rows.
    pub async fn export_solutions(
        &self,
        sweep: &str,
    ) -> StoreResult<(Vec<String>, Vec<Vec<serde_json::Value>>)> {
        self.query_rows_bound(
            "SELECT * FROM solutions_view WHERE sweep = $1 ORDER BY condition_index, start_index",
            &[sweep],
        )
        .await
    }

    /// The solutions of sweep `sweep_id` stored without an energy budget.
    pub async fn solutions_without_budget(
        &self,
        sweep_id: i64,
    ) -> StoreResult<Vec<UnbudgetedSolution>> {
        let sql = "SELECT s.id AS solution_id, s.condition_id, s.frequency_hz, s.elevation_amplitude_deg, \
             s.pronation_amplitude_deg, s.stroke_plane_deg, s.extension_amplitude FROM solutions s \
             JOIN conditions c ON c.id = s.condition_id WHERE c.sweep_id = $1 AND s.aerodynamic_work_w IS NULL \
             ORDER BY s.id";
        Ok(on_pool!(self, pool => sqlx::query_as(sql).bind(sweep_id).fetch_all(pool).await?))
    }

    /// Stores the energy budgets of solutions by their row ids, in one transaction.
    pub async fn set_budgets(&self, budgets: &[(i64, EnergyBudget)]) -> StoreResult<()> {
        on_pool!(self, pool => {
            let mut tx = pool.begin().await?;
            for (id, b) in budgets {
                sqlx::query(
                    "UPDATE solutions SET flight_power_w = $1, induced_power_w = $2, profile_power_w = $3, \
                     aerodynamic_work_w = $4, energy_deficit_w = $5 WHERE id = $6",
                )
                .bind(b.flight_power_w)
                .bind(b.induced_power_w)
                .bind(b.profile_power_w)
                .bind(b.aerodynamic_work_w)
                .bind(b.energy_deficit_w())
                .bind(id)
                .execute(&mut *tx)
                .await?;
            }
            tx.commit().await?;
        });
        Ok(())
    }

    /// Runs one SQL statement and returns its column names and rows as JSON values.
    pub async fn query_rows(
        &self,
        sql: &str,
    ) -> StoreResult<(Vec<String>, Vec<Vec<serde_json::Value>>)> {
        self.query_rows_bound(sql, &[]).await
    }

    /// As [`Store::query_rows`], with text values bound to the statement's `$1`, `$2`, …
    /// placeholders in order (never spliced into the SQL).
    pub async fn query_rows_bound(
        &self,
        sql: &str,
        params: &[&str],
    ) -> StoreResult<(Vec<String>, Vec<Vec<serde_json::Value>>)> {
        match &self.backend {
            Backend::Sqlite(pool) => rows::user_query_sqlite(pool, sql, params).await,
            Backend::Postgres(pool) => rows::user_query_postgres(pool, sql, params).await,
        }
    }
}
