//! The job queue: runners and their heartbeats, claims, commits, releases, retries, and the
//! reclaiming of jobs left by dead runners.

use super::*;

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
        let runners: Vec<RunnerRow> =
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
            for id in &dead {
                reclaimed += sqlx::query(
                    "UPDATE jobs SET state = CASE WHEN attempts >= $2 THEN 'failed' ELSE 'pending' END, \
                     last_error = CASE WHEN attempts >= $2 THEN $3 ELSE last_error END, runner_id = NULL \
                     WHERE state = 'running' AND runner_id = $1",
                )
                .bind(id)
                .bind(MAX_ATTEMPTS)
                .bind(&abandoned)
                .execute(&mut *tx)
                .await?
                .rows_affected();
                sqlx::query("DELETE FROM runners WHERE id = $1")
                    .bind(id)
                    .execute(&mut *tx)
                    .await?;
            }
            tx.commit().await?;
        });
        Ok(reclaimed)
    }

    /// Claims up to `limit` pending jobs of a sweep for `runner_id`, atomically: two runners
    /// never get the same job (on PostgreSQL by `FOR UPDATE SKIP LOCKED`, on SQLite by its
    /// single writer).
    pub async fn claim(
        &self,
        sweep_id: i64,
        runner_id: &str,
        limit: usize,
    ) -> StoreResult<Vec<ClaimedJob>> {
        const CLAIM: &str = "UPDATE jobs SET state = 'running', runner_id = $1, started_ms = $2, attempts = attempts + 1 \
             WHERE id IN (SELECT id FROM jobs WHERE sweep_id = $3 AND state = 'pending' ORDER BY id LIMIT $4{lock}) \
             RETURNING id, condition_id, start_index, solver_json";
        let sql = CLAIM.replace(
            "{lock}",
            match self.backend {
                Backend::Sqlite(_) => "",
                Backend::Postgres(_) => " FOR UPDATE SKIP LOCKED",
            },
        );
        let rows: Vec<ClaimRow> = on_pool!(self, pool => sqlx::query_as(sqlx::AssertSqlSafe(sql))
            .bind(runner_id)
            .bind(now_ms())
            .bind(sweep_id)
            .bind(limit as i64)
            .fetch_all(pool)
            .await?);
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
    /// row, the others `failed` with their reason. A job this runner no longer holds (reclaimed
    /// by another) is skipped, so nothing is ever stored twice. Returns the jobs written.
    pub async fn commit(&self, runner_id: &str, outcomes: &[JobOutcome]) -> StoreResult<usize> {
        let now = now_ms();
        let mut written = 0;
        on_pool!(self, pool => {
            let mut tx = pool.begin().await?;
            for o in outcomes {
                let run = &o.run;
                let (state, error) = o.state_and_error();
                let updated = sqlx::query(
                    "UPDATE jobs SET state = $1, last_error = $2, runner_id = NULL, finished_ms = $3, wall_time_s = $4, evaluations = $5 \
                     WHERE id = $6 AND state = 'running' AND runner_id = $7",
                )
                .bind(state)
                .bind(error)
                .bind(now)
                .bind(o.wall_time_s)
                .bind(run.evaluations as i64)
                .bind(o.job_id)
                .bind(runner_id)
                .execute(&mut *tx)
                .await?
                .rows_affected();
                if updated == 0 {
                    continue;
                }
                written += 1;
                if run.converged {
                    let v = run.variables;
                    sqlx::query(
                        "INSERT INTO solutions (job_id, condition_id, frequency_hz, elevation_amplitude_deg, pronation_amplitude_deg, \
                         stroke_plane_deg, extension_amplitude, power_w, residual_x_n, residual_z_n, min_hand_clearance_m, iterations, evaluations, \
                         flight_power_w, induced_power_w, profile_power_w, aerodynamic_work_w, energy_deficit_w) \
                         VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, $17, $18) ON CONFLICT (job_id) DO NOTHING",
                    )
                    .bind(o.job_id)
                    .bind(o.condition_id)
                    .bind(v[Variable::Frequency.index()])
                    .bind(v[Variable::ElevationAmplitude.index()])
                    .bind(v[Variable::PronationAmplitude.index()])
                    .bind(v[Variable::StrokePlane.index()])
                    .bind(v[Variable::ExtensionAmplitude.index()])
                    .bind(run.power_w)
                    .bind(run.residual_n[0])
                    .bind(run.residual_n[1])
                    .bind(run.min_hand_clearance_m)
                    .bind(run.iterations as i64)
                    .bind(run.evaluations as i64)
                    .bind(run.energy.flight_power_w)
                    .bind(run.energy.induced_power_w)
                    .bind(run.energy.profile_power_w)
                    .bind(run.energy.aerodynamic_work_w)
                    .bind(run.energy.energy_deficit_w())
                    .execute(&mut *tx)
                    .await?;
                }
            }
            tx.commit().await?;
        });
        Ok(written)
    }

    /// Failed jobs of a sweep (optionally only those of conditions `condition_ids`) back to
    /// pending. Each job's solver settings for its next attempt come from `settings`, given the
    /// settings it last ran with (`None`: the sweep's own) and its attempt count; they are
    /// recorded on the job, so that its result can be recomputed. Returns how many.
    pub async fn retry(
        &self,
        sweep_id: i64,
        condition_ids: Option<&[i64]>,
        settings: impl Fn(Option<SolverSettings>, i64) -> SolverSettings,
    ) -> StoreResult<u64> {
        let ids: Vec<Option<i64>> = match condition_ids {
            Some(list) => list.iter().map(|&i| Some(i)).collect(),
            None => vec![None],
        };
        let mut count = 0;
        on_pool!(self, pool => {
            let mut tx = pool.begin().await?;
            for id in &ids {
                let failed: Vec<RetryRow> = sqlx::query_as(
                    "SELECT id, attempts, solver_json FROM jobs WHERE sweep_id = $1 AND state = 'failed' \
                     AND (CAST($2 AS BIGINT) IS NULL OR condition_id = $2) ORDER BY id",
                )
                .bind(sweep_id)
                .bind(*id)
                .fetch_all(&mut *tx)
                .await?;
                for row in failed {
                    let previous = row.solver_json.and_then(|s| serde_json::from_str(&s).ok());
                    let next = settings(previous, row.attempts);
                    let json = serde_json::to_string(&next).expect("settings serialise");
                    count += sqlx::query(
                        "UPDATE jobs SET state = 'pending', solver_json = $1 WHERE id = $2 AND state = 'failed'",
                    )
                    .bind(json)
                    .bind(row.id)
                    .execute(&mut *tx)
                    .await?
                    .rows_affected();
                }
            }
            tx.commit().await?;
        });
        Ok(count)
    }
}

/// Whether a process with this pid exists on this host.
fn process_alive(pid: i64) -> bool {
    if pid <= 0 || pid > i32::MAX as i64 {
        return false;
    }
    // Signal 0 checks existence; EPERM means it exists but is not ours.
    // SAFETY: `kill` with signal 0 sends nothing and touches no memory of ours; the pid is a
    // positive `i32` (checked above), so it names one process, not a group.
    let result = unsafe { libc::kill(pid as i32, 0) };
    result == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}
