//! Reading results: sweep status, solutions for the figures and reports, listings, exports,
//! the energy budgets, and the read-only user query.

use super::rows::{ReadLimits, Table, Truncated, rows_as_json};
use super::*;

impl Store {
    /// Status of every sweep (or the one named), from the conditions' tallies: a sum over
    /// conditions and a count of the running jobs, never a count over all jobs.
    pub async fn status(&self, name: Option<&str>) -> StoreResult<Vec<SweepStatus>> {
        let sql = format!(
            "SELECT sw.name, sw.expanded_ms, \
               CAST(COALESCE(SUM(c.jobs_total), 0) AS BIGINT) AS total, \
               CAST(COALESCE(SUM(c.jobs_done), 0) AS BIGINT) AS done, \
               CAST(COALESCE(SUM(c.jobs_failed), 0) AS BIGINT) AS failed, \
               CAST(COALESCE(SUM(c.jobs_skipped), 0) AS BIGINT) AS skipped, \
               COUNT(c.id) AS conditions, \
               CAST(COALESCE(SUM(CASE WHEN c.jobs_done + c.jobs_failed + c.jobs_skipped = c.jobs_total AND NOT ({awaiting}) THEN 1 ELSE 0 END), 0) AS BIGINT) AS conditions_finished, \
               CAST(COALESCE(SUM(CASE WHEN {awaiting} THEN 1 ELSE 0 END), 0) AS BIGINT) AS awaiting, \
               CAST(COALESCE(SUM(CASE WHEN c.infeasible_reason IS NOT NULL THEN 1 ELSE 0 END), 0) AS BIGINT) AS conditions_infeasible, \
               CAST(COALESCE(SUM(CASE WHEN c.infeasible_reason IS NOT NULL THEN c.jobs_failed ELSE 0 END), 0) AS BIGINT) AS failed_in_infeasible, \
               MIN(c.first_start_ms) AS first_start_ms, MAX(c.last_finish_ms) AS last_finish_ms, \
               CAST(COALESCE(SUM(c.solve_time_s), 0) AS DOUBLE PRECISION) AS solve_time_s, \
               (SELECT COUNT(*) FROM jobs j WHERE j.sweep_id = sw.id AND j.state = 'running') AS running, \
               (SELECT COUNT(*) FROM condition_aliases a JOIN conditions ac ON ac.id = a.condition_id WHERE ac.sweep_id = sw.id) AS merged_points \
             FROM sweeps sw LEFT JOIN conditions c ON c.sweep_id = sw.id \
             WHERE (CAST($1 AS TEXT) IS NULL OR sw.name = $1) GROUP BY sw.id, sw.name, sw.expanded_ms ORDER BY sw.name",
            awaiting = super::continuation::AWAITING_SQL
        );
        let rows: Vec<StatusRow> = on_pool!(self, pool => sqlx::query_as(sqlx::AssertSqlSafe(sql)).bind(name).fetch_all(pool).await?);
        Ok(rows.into_iter().map(SweepStatus::from).collect())
    }

    /// Work left in the sweeps `sweep_ids`: pending jobs (from the tallies), and running jobs
    /// held by runners whose heartbeat (database clock) is younger than `live_within`.
    pub async fn work_left(&self, sweep_ids: &[i64], live_within: Duration) -> StoreResult<Work> {
        let sql = format!(
            "SELECT \
               CAST(COALESCE((SELECT SUM(c.jobs_total - c.jobs_done - c.jobs_failed - c.jobs_skipped) FROM conditions c WHERE c.sweep_id = $1), 0) AS BIGINT), \
               CAST(COALESCE(SUM(CASE WHEN r.id IS NOT NULL AND {now} - r.heartbeat_ms <= $2 THEN 1 ELSE 0 END), 0) AS BIGINT), \
               CAST(COALESCE(SUM(CASE WHEN r.id IS NULL OR {now} - r.heartbeat_ms > $2 THEN 1 ELSE 0 END), 0) AS BIGINT), \
               CAST((SELECT COUNT(*) FROM conditions c WHERE c.sweep_id = $1 AND {awaiting}) AS BIGINT) \
             FROM jobs j LEFT JOIN runners r ON r.id = j.runner_id WHERE j.sweep_id = $1 AND j.state = 'running'",
            now = self.now_sql(),
            awaiting = super::continuation::AWAITING_SQL
        );
        let mut work = Work::default();
        for &id in sweep_ids {
            let row: (i64, i64, i64, i64) = on_pool!(self, pool => sqlx::query_as(sqlx::AssertSqlSafe(sql.clone()))
                .bind(id)
                .bind(live_within.as_millis() as i64)
                .fetch_one(pool)
                .await?);
            // Not yet finished minus running: pending.
            work.running_live += row.1;
            work.running_stale += row.2;
            work.pending += row.0 - row.1 - row.2;
            work.awaiting += row.3;
        }
        Ok(work)
    }

    /// Every converged run of a sweep, with its class, in condition and start order.
    pub async fn solutions(&self, sweep: &str) -> StoreResult<Vec<SolutionRow>> {
        let sql = format!(
            "SELECT {} FROM solutions_view WHERE sweep = $1 ORDER BY condition_index, start_index",
            solution_columns()
        );
        Ok(
            on_pool!(self, pool => sqlx::query_as(sqlx::AssertSqlSafe(sql)).bind(sweep).fetch_all(pool).await?),
        )
    }

    /// The global run of every condition of a sweep (`global_solutions`: the hover once under
    /// each climb angle of the grid), by climb angle, then speed.
    pub async fn global_solutions(&self, sweep: &str) -> StoreResult<Vec<SolutionRow>> {
        let sql = format!(
            "SELECT {} FROM global_solutions WHERE sweep = $1 ORDER BY climb_deg, speed_mps",
            solution_columns()
        );
        Ok(
            on_pool!(self, pool => sqlx::query_as(sqlx::AssertSqlSafe(sql)).bind(sweep).fetch_all(pool).await?),
        )
    }

    /// Every converged run of one condition, lowest power first.
    pub async fn condition_solutions(
        &self,
        sweep: &str,
        condition_index: i64,
    ) -> StoreResult<Vec<SolutionRow>> {
        let sql = format!(
            "SELECT {} FROM solutions_view WHERE sweep = $1 AND condition_index = $2 \
             ORDER BY power_w, start_index",
            solution_columns()
        );
        Ok(
            on_pool!(self, pool => sqlx::query_as(sqlx::AssertSqlSafe(sql))
            .bind(sweep)
            .bind(condition_index)
            .fetch_all(pool)
            .await?),
        )
    }

    /// Condition `condition_index` of a sweep, if it has one.
    pub async fn condition_at(
        &self,
        sweep: &str,
        condition_index: i64,
    ) -> StoreResult<Option<StoredCondition>> {
        let sql = "SELECT c.id, c.speed_mps, c.climb_deg, c.parameters_json AS parameters FROM conditions c \
             JOIN sweeps s ON s.id = c.sweep_id WHERE s.name = $1 AND c.condition_index = $2";
        Ok(on_pool!(self, pool => sqlx::query_as(sql)
            .bind(sweep)
            .bind(condition_index)
            .fetch_optional(pool)
            .await?))
    }

    /// The jobs of a sweep that have ended (done, failed or skipped), from the conditions'
    /// tallies: what changes when a runner commits, so that a page drawn from the sweep's
    /// results can be kept until it does.
    pub async fn jobs_ended(&self, sweep_id: i64) -> StoreResult<i64> {
        let sql = "SELECT CAST(COALESCE(SUM(jobs_done + jobs_failed + jobs_skipped), 0) AS BIGINT) \
             FROM conditions WHERE sweep_id = $1";
        Ok(on_pool!(self, pool => sqlx::query_scalar(sql).bind(sweep_id).fetch_one(pool).await?))
    }

    /// Who holds the running jobs of sweep `sweep_id`, by runner.
    pub async fn holders(&self, sweep_id: i64) -> StoreResult<Vec<Holder>> {
        let sql = format!(
            "SELECT COALESCE(j.runner_id, '') AS runner_id, r.host, r.pid, {} - r.heartbeat_ms AS age_ms, COUNT(*) AS jobs \
             FROM jobs j LEFT JOIN runners r ON r.id = j.runner_id \
             WHERE j.sweep_id = $1 AND j.state = 'running' \
             GROUP BY j.runner_id, r.host, r.pid, r.heartbeat_ms ORDER BY j.runner_id",
            self.now_sql()
        );
        Ok(
            on_pool!(self, pool => sqlx::query_as(sqlx::AssertSqlSafe(sql)).bind(sweep_id).fetch_all(pool).await?),
        )
    }

    /// Every registered runner, with its heartbeat's age by the database's clock.
    pub async fn runners(&self) -> StoreResult<Vec<RunnerHealth>> {
        let sql = format!(
            "SELECT id, host, pid, {} - heartbeat_ms AS age_ms FROM runners ORDER BY id",
            self.now_sql()
        );
        Ok(on_pool!(self, pool => sqlx::query_as(sqlx::AssertSqlSafe(sql)).fetch_all(pool).await?))
    }

    /// The global run of every condition of a sweep with the condition's parameter values (a
    /// JSON object), in condition order. Needs the `parameters` column (migration 0002).
    pub async fn globals_with_parameters(
        &self,
        sweep: &str,
    ) -> StoreResult<Vec<(crate::sweep::ParameterSet, SolutionRow)>> {
        #[derive(sqlx::FromRow)]
        struct Row {
            #[sqlx(try_from = "String")]
            parameters: crate::sweep::ParameterSet,
            #[sqlx(flatten)]
            solution: SolutionRow,
        }
        let sql = format!(
            "SELECT parameters, {} FROM global_solutions WHERE sweep = $1 ORDER BY condition_index",
            solution_columns()
        );
        let rows: Vec<Row> = on_pool!(self, pool => sqlx::query_as(sqlx::AssertSqlSafe(sql)).bind(sweep).fetch_all(pool).await?);
        Ok(rows
            .into_iter()
            .map(|r| (r.parameters, r.solution))
            .collect())
    }

    /// One converged run by its id, with the definition of its sweep.
    pub async fn solution(&self, solution_id: i64) -> StoreResult<Option<SolutionDetail>> {
        let sql = format!(
            "SELECT sweep, {}, parameters, \
             (SELECT sw.definition_json FROM sweeps sw WHERE sw.name = v.sweep) AS definition_json \
             FROM solutions_view v WHERE solution_id = $1",
            solution_columns()
        );
        Ok(
            on_pool!(self, pool => sqlx::query_as(sqlx::AssertSqlSafe(sql)).bind(solution_id).fetch_optional(pool).await?),
        )
    }

    /// The conditions of a sweep found infeasible, in grid order: speed, climb, parameter
    /// values and the reason.
    pub async fn infeasible_conditions(
        &self,
        sweep: &str,
    ) -> StoreResult<Vec<(f64, f64, crate::sweep::ParameterSet, String)>> {
        let sql = "SELECT c.speed_mps, c.climb_deg, c.parameters_json, c.infeasible_reason FROM conditions c \
             JOIN sweeps sw ON sw.id = c.sweep_id WHERE sw.name = $1 AND c.infeasible_reason IS NOT NULL \
             ORDER BY c.condition_index";
        let rows: Vec<(f64, f64, String, String)> =
            on_pool!(self, pool => sqlx::query_as(sql).bind(sweep).fetch_all(pool).await?);
        rows.into_iter()
            .map(|(speed, climb, parameters, reason)| {
                let parameters = crate::sweep::ParameterSet::from_json(&parameters)?;
                Ok((speed, climb, parameters, reason))
            })
            .collect()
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

    /// Stores the energy budgets of solutions by their row ids, in one transaction, each row
    /// with the checksum of its new values.
    pub async fn set_budgets(&self, budgets: &[(i64, EnergyBudget)]) -> StoreResult<()> {
        let select = format!(
            "SELECT {} FROM solutions WHERE id = $1",
            SOLUTION_VALUE_COLUMNS.join(", ")
        );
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
                let values: SolutionValues = sqlx::query_as(sqlx::AssertSqlSafe(select.clone()))
                    .bind(id)
                    .fetch_one(&mut *tx)
                    .await?;
                sqlx::query("UPDATE solutions SET checksum = $1 WHERE id = $2")
                    .bind(values.checksum())
                    .bind(id)
                    .execute(&mut *tx)
                    .await?;
            }
            tx.commit().await?;
        });
        Ok(())
    }

    /// Gives every solution stored without a checksum (before checksums existed) the checksum
    /// of its values, in transactions of a thousand rows; how many (`db upgrade`).
    pub async fn fill_checksums(&self) -> StoreResult<usize> {
        #[derive(sqlx::FromRow)]
        struct Row {
            id: i64,
            #[sqlx(flatten)]
            values: SolutionValues,
        }
        let select = format!(
            "SELECT id, {} FROM solutions WHERE checksum IS NULL ORDER BY id LIMIT 1000",
            SOLUTION_VALUE_COLUMNS.join(", ")
        );
        let mut filled = 0;
        loop {
            let rows: Vec<Row> = on_pool!(self, pool => sqlx::query_as(sqlx::AssertSqlSafe(select.clone())).fetch_all(pool).await?);
            if rows.is_empty() {
                return Ok(filled);
            }
            on_pool!(self, pool => {
                let mut tx = pool.begin().await?;
                for row in &rows {
                    sqlx::query("UPDATE solutions SET checksum = $1 WHERE id = $2")
                        .bind(row.values.checksum())
                        .bind(row.id)
                        .execute(&mut *tx)
                        .await?;
                }
                tx.commit().await?;
            });
            filled += rows.len();
        }
    }

    /// Runs one SQL statement of the program's own and returns its column names and rows as
    /// JSON values. A user's SQL goes through [`Store::read_only_query`] instead.
    pub async fn query_rows(&self, sql: &str) -> StoreResult<Table> {
        self.query_rows_bound(sql, &[]).await
    }

    /// As [`Store::query_rows`], with text values bound to the statement's `$1`, `$2`, …
    /// placeholders in order (never spliced into the SQL).
    pub async fn query_rows_bound(&self, sql: &str, params: &[&str]) -> StoreResult<Table> {
        let (table, _) = on_pool!(self, pool => {
            let mut conn = pool.acquire().await?;
            rows_as_json!(conn, sql, params, ReadLimits::NONE)?
        });
        Ok(table)
    }

    /// Refuses a SQLite file of at most `up_to_bytes` that SQLite's quick check finds damaged
    /// (a larger file is read with each page's cells checked as read, and checked whole by
    /// `db check`); nothing on PostgreSQL.
    pub async fn refuse_if_damaged(&self, up_to_bytes: u64) -> StoreResult<()> {
        let (Backend::Sqlite(pool), Location::Sqlite(path)) = (&self.backend, &self.location)
        else {
            return Ok(());
        };
        if std::fs::metadata(path).map_or(true, |m| m.len() > up_to_bytes) {
            return Ok(());
        }
        let mut conn = pool.acquire().await?;
        let findings = sqlite::integrity_problems(&mut conn, false).await?;
        if findings.is_empty() {
            Ok(())
        } else {
            Err(sqlite::damaged(&findings).into())
        }
    }

    /// A user's SQL, which may only read: one statement, at most `limits` of its result (the
    /// second value says whether, and why, it was cut short), cancelled after
    /// [`QUERY_TIME_LIMIT`].
    ///
    /// On SQLite the statement is first prepared (not run) on the read-only connection under an
    /// authorizer that allows only reading actions, and SQLite is asked whether it writes
    /// (`VACUUM`, `ATTACH`, a writing pragma, `load_extension` and several statements are all
    /// refused, naming what was refused). Every value it makes is at most
    /// [`VALUE_LIMIT_BYTES`] (SQLite's `SQLITE_LIMIT_LENGTH` on the read-only connection), so
    /// that no single function call can take the memory or the time that a limit between
    /// steps would not catch. On PostgreSQL it runs in a read-only transaction as the role
    /// `wingbeat_reader`, which may only `SELECT` from the project's tables and views
    /// (docs/cluster.md), so that neither `COPY … TO` nor the server's file functions are
    /// open to it.
    pub async fn read_only_query(
        &self,
        sql: &str,
        params: &[&str],
        limits: ReadLimits,
    ) -> StoreResult<(Table, Option<Truncated>)> {
        self.read_only_query_within(sql, params, limits, QUERY_TIME_LIMIT)
            .await
    }

    /// [`Store::read_only_query`] with its own time limit, which a refusal for running
    /// longer names. A statement cancelled at its limit leaves the connection as it found it.
    pub async fn read_only_query_within(
        &self,
        sql: &str,
        params: &[&str],
        limits: ReadLimits,
        time_limit: Duration,
    ) -> StoreResult<(Table, Option<Truncated>)> {
        let result = match &self.backend {
            Backend::Sqlite(pool) => {
                let mut conn = pool.acquire().await?;
                sqlite::vet(&mut conn, sql, params.len()).await?;
                sqlite::set_time_limit(&mut conn, time_limit).await?;
                let result = rows_as_json!(conn, sql, params, limits);
                // Whatever the statement did, the next user of the connection has no limit
                // of this one's.
                sqlite::remove_time_limit(&mut conn).await?;
                result
            }
            #[cfg(not(feature = "postgres"))]
            Backend::Postgres(never) => match *never {},
            #[cfg(feature = "postgres")]
            Backend::Postgres(pool) => {
                let statement =
                    postgres::inline_parameters(sql, params).map_err(QueryRefusal::parameters)?;
                let mut tx = pool.begin().await?;
                sqlx::query(sqlx::AssertSqlSafe(format!(
                    "SET LOCAL statement_timeout = {}",
                    time_limit.as_millis()
                )))
                .execute(&mut *tx)
                .await?;
                sqlx::query("SET LOCAL standard_conforming_strings = on")
                    .execute(&mut *tx)
                    .await?;
                postgres::enter_reader_role(&mut tx).await?;
                let result = postgres::guarded_rows(&mut tx, &statement, limits).await;
                tx.rollback().await.ok();
                result
            }
        };
        result.map_err(|error| match error {
            super::StoreError::Storage(mut e) => {
                if let StorageFault::TimedOut { limit_ms } = &mut e.fault {
                    *limit_ms = time_limit.as_millis() as u64;
                }
                super::StoreError::Storage(e)
            }
            other => other,
        })
    }
}
