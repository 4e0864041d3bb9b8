//! The sweep store: one SQLite file (WAL, busy timeout, foreign keys), migrations from
//! `migrations/`, runtime queries kept beside the code that owns them. Every write happens in a
//! transaction, so an interrupted run loses nothing that was committed; unique keys make
//! expanding a sweep twice, or committing a job twice, a no-op.

use crate::Error;
use crate::optimise::{RunResult, SolverSettings, Variable};
use crate::physics::FlightCondition;
use crate::sweep::SweepDefinition;
use sha2::{Digest, Sha256};
use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous,
};
use sqlx::{Row, ValueRef};
use std::path::Path;
use std::time::Duration;

/// Results of the store.
pub type StoreResult<T> = crate::Result<T>;

/// The program version recorded with each sweep.
pub const PROGRAM_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Milliseconds since the Unix epoch.
pub fn now_ms() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_millis() as i64)
        .unwrap_or(0)
}

/// SHA-256 of a text, hex.
pub fn sha256_hex(text: &str) -> String {
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// A sweep as stored.
#[derive(Debug, Clone)]
pub struct StoredSweep {
    /// Row id.
    pub id: i64,
    /// Name.
    pub name: String,
    /// Canonical JSON of the definition.
    pub definition_json: String,
    /// Its SHA-256.
    pub definition_hash: String,
}

/// What expanding a sweep did.
#[derive(Debug, Clone)]
pub struct Expansion {
    /// The sweep.
    pub sweep: StoredSweep,
    /// Whether this call created it (false: it was already expanded).
    pub created: bool,
}

/// A job handed to a runner.
#[derive(Debug, Clone)]
pub struct ClaimedJob {
    /// Job row id.
    pub job_id: i64,
    /// Condition row id.
    pub condition_id: i64,
    /// Start index within the condition.
    pub start_index: usize,
    /// Solver settings recorded by a retry, if any.
    pub solver: Option<SolverSettings>,
}

/// The end of one job, to be committed.
#[derive(Debug, Clone)]
pub struct JobOutcome {
    /// Job row id.
    pub job_id: i64,
    /// Condition row id.
    pub condition_id: i64,
    /// The run (its `converged` flag decides done or failed).
    pub run: RunResult,
    /// Wall time of the solve, s.
    pub wall_time_s: f64,
}

/// Jobs of one sweep by state, with timing.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct SweepStatus {
    /// Sweep name.
    pub name: String,
    /// Pending jobs.
    pub pending: i64,
    /// Running jobs.
    pub running: i64,
    /// Converged jobs.
    pub done: i64,
    /// Jobs that did not converge.
    pub failed: i64,
    /// Conditions.
    pub conditions: i64,
    /// Conditions whose every job is done or failed.
    pub conditions_finished: i64,
    /// From the first start to the last finish, s.
    pub wall_time_s: f64,
    /// Sum of solve times, s.
    pub solve_time_s: f64,
}

/// The store.
#[derive(Debug, Clone)]
pub struct Store {
    pool: SqlitePool,
}

impl Store {
    /// Opens (creating if needed) the database at `path` and applies the migrations.
    pub async fn open(path: &Path) -> StoreResult<Self> {
        let options = SqliteConnectOptions::new()
            .filename(path)
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Normal)
            .busy_timeout(Duration::from_secs(30))
            .foreign_keys(true);
        let pool = SqlitePoolOptions::new()
            .max_connections(2)
            .connect_with(options)
            .await
            .map_err(|e| Error::Open {
                what: path.display().to_string(),
                message: format!("cannot open the database: {e}"),
            })?;
        sqlx::migrate!("./migrations")
            .run(&pool)
            .await
            .map_err(|e| Error::Open {
                what: path.display().to_string(),
                message: format!("migrations: {e}"),
            })?;
        Ok(Self { pool })
    }

    /// Opens an existing database read-only (for `query`): any statement that writes fails.
    pub async fn open_read_only(path: &Path) -> StoreResult<Self> {
        if !path.exists() {
            return Err(Error::Open {
                what: path.display().to_string(),
                message: "no such database (run a sweep first, or pass --db)".to_string(),
            });
        }
        let options = SqliteConnectOptions::new()
            .filename(path)
            .read_only(true)
            .busy_timeout(Duration::from_secs(30));
        let pool = SqlitePoolOptions::new()
            .max_connections(1)
            .connect_with(options)
            .await
            .map_err(|e| Error::Open {
                what: path.display().to_string(),
                message: format!("cannot open the database: {e}"),
            })?;
        Ok(Self { pool })
    }

    /// The pool, for read queries elsewhere (reports).
    pub fn pool(&self) -> &SqlitePool {
        &self.pool
    }

    /// The stored sweep named `name`.
    pub async fn find_sweep(&self, name: &str) -> StoreResult<Option<StoredSweep>> {
        let row = sqlx::query(
            "SELECT id, name, definition_json, definition_hash FROM sweeps WHERE name = ?",
        )
        .bind(name)
        .fetch_optional(&self.pool)
        .await?;
        Ok(row.map(|r| StoredSweep {
            id: r.get(0),
            name: r.get(1),
            definition_json: r.get(2),
            definition_hash: r.get(3),
        }))
    }

    /// Expands `definition` into conditions and jobs, or finds it already expanded. A sweep of
    /// the same name expanded from a different definition is refused unless `replace`, which
    /// deletes it (and its results) first.
    pub async fn expand(
        &self,
        definition: &SweepDefinition,
        replace: bool,
    ) -> StoreResult<Expansion> {
        let json = definition.canonical_json();
        let hash = sha256_hex(&json);
        if let Some(existing) = self.find_sweep(&definition.name).await? {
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
                    definition.name,
                    &existing.definition_hash[..12],
                    &hash[..12]
                )));
            }
            sqlx::query("DELETE FROM sweeps WHERE id = ?")
                .bind(existing.id)
                .execute(&self.pool)
                .await?;
        }
        let mut tx = self.pool.begin().await?;
        sqlx::query(
            "INSERT INTO sweeps (name, definition_json, definition_hash, program_version, created_ms) VALUES (?, ?, ?, ?, ?) \
             ON CONFLICT (name) DO NOTHING",
        )
        .bind(&definition.name)
        .bind(&json)
        .bind(&hash)
        .bind(PROGRAM_VERSION)
        .bind(now_ms())
        .execute(&mut *tx)
        .await?;
        let sweep_id: i64 = sqlx::query_scalar("SELECT id FROM sweeps WHERE name = ?")
            .bind(&definition.name)
            .fetch_one(&mut *tx)
            .await?;
        let starts: Vec<[f64; 5]> = (0..definition.problem.start_count())
            .map(|i| definition.problem.start_point(i))
            .collect();
        // Degrees as written in the file (not converted there and back), so that SQL can match them.
        for (index, (speed, climb_deg)) in definition.grid().into_iter().enumerate() {
            let condition = FlightCondition::new(speed, climb_deg);
            sqlx::query(
                "INSERT INTO conditions (sweep_id, condition_index, speed_mps, climb_deg, vertical_speed_mps) VALUES (?, ?, ?, ?, ?) \
                 ON CONFLICT (sweep_id, condition_index) DO NOTHING",
            )
            .bind(sweep_id)
            .bind(index as i64)
            .bind(speed)
            .bind(climb_deg)
            .bind(speed * condition.climb_rad.sin())
            .execute(&mut *tx)
            .await?;
            let condition_id: i64 = sqlx::query_scalar(
                "SELECT id FROM conditions WHERE sweep_id = ? AND condition_index = ?",
            )
            .bind(sweep_id)
            .bind(index as i64)
            .fetch_one(&mut *tx)
            .await?;
            for (start_index, start) in starts.iter().enumerate() {
                sqlx::query(
                    "INSERT INTO jobs (sweep_id, condition_id, start_index, start_frequency_hz, start_elevation_amplitude_deg, \
                     start_pronation_amplitude_deg, start_stroke_plane_deg, start_extension_amplitude) VALUES (?, ?, ?, ?, ?, ?, ?, ?) \
                     ON CONFLICT (condition_id, start_index) DO NOTHING",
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
        let sweep = self
            .find_sweep(&definition.name)
            .await?
            .ok_or_else(|| Error::Store("sweep vanished after expansion".to_string()))?;
        Ok(Expansion {
            sweep,
            created: true,
        })
    }

    /// Conditions of a sweep: row id → flight condition.
    pub async fn conditions(&self, sweep_id: i64) -> StoreResult<Vec<(i64, FlightCondition)>> {
        let rows = sqlx::query("SELECT id, speed_mps, climb_deg FROM conditions WHERE sweep_id = ? ORDER BY condition_index")
            .bind(sweep_id)
            .fetch_all(&self.pool)
            .await?;
        Ok(rows
            .iter()
            .map(|r| (r.get::<i64, _>(0), FlightCondition::new(r.get(1), r.get(2))))
            .collect())
    }

    /// Records a live runner.
    pub async fn register_runner(&self, id: &str, host: &str, pid: u32) -> StoreResult<()> {
        let now = now_ms();
        sqlx::query(
            "INSERT INTO runners (id, host, pid, started_ms, heartbeat_ms) VALUES (?, ?, ?, ?, ?)",
        )
        .bind(id)
        .bind(host)
        .bind(pid as i64)
        .bind(now)
        .bind(now)
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    /// Says that a runner is still alive.
    pub async fn heartbeat(&self, id: &str) -> StoreResult<()> {
        sqlx::query("UPDATE runners SET heartbeat_ms = ? WHERE id = ?")
            .bind(now_ms())
            .bind(id)
            .execute(&self.pool)
            .await?;
        Ok(())
    }

    /// Removes a runner that is stopping, handing any job it still holds back.
    pub async fn unregister_runner(&self, id: &str) -> StoreResult<()> {
        let mut tx = self.pool.begin().await?;
        sqlx::query("UPDATE jobs SET state = 'pending', runner_id = NULL WHERE state = 'running' AND runner_id = ?").bind(id).execute(&mut *tx).await?;
        sqlx::query("DELETE FROM runners WHERE id = ?")
            .bind(id)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(())
    }

    /// Puts back to pending every job held by a runner that is gone: one on this host whose
    /// process no longer exists, or any whose heartbeat is older than `stale_after`. Returns how
    /// many jobs were reclaimed.
    pub async fn reclaim_stale(&self, host: &str, stale_after: Duration) -> StoreResult<u64> {
        let rows = sqlx::query("SELECT id, host, pid, heartbeat_ms FROM runners")
            .fetch_all(&self.pool)
            .await?;
        let cutoff = now_ms() - stale_after.as_millis() as i64;
        let mut tx = self.pool.begin().await?;
        for row in rows {
            let (id, runner_host, pid, heartbeat): (String, String, i64, i64) =
                (row.get(0), row.get(1), row.get(2), row.get(3));
            let dead = (runner_host == host && !process_alive(pid)) || heartbeat < cutoff;
            if dead {
                sqlx::query("DELETE FROM runners WHERE id = ?")
                    .bind(&id)
                    .execute(&mut *tx)
                    .await?;
            }
        }
        let reclaimed = sqlx::query(
            "UPDATE jobs SET state = 'pending', runner_id = NULL WHERE state = 'running' \
             AND (runner_id IS NULL OR runner_id NOT IN (SELECT id FROM runners))",
        )
        .execute(&mut *tx)
        .await?
        .rows_affected();
        tx.commit().await?;
        Ok(reclaimed)
    }

    /// Claims up to `limit` pending jobs of a sweep for `runner_id` (atomic: two runners never
    /// get the same job).
    pub async fn claim(
        &self,
        sweep_id: i64,
        runner_id: &str,
        limit: usize,
    ) -> StoreResult<Vec<ClaimedJob>> {
        let rows = sqlx::query(
            "UPDATE jobs SET state = 'running', runner_id = ?, started_ms = ?, attempts = attempts + 1 \
             WHERE id IN (SELECT id FROM jobs WHERE sweep_id = ? AND state = 'pending' ORDER BY id LIMIT ?) \
             RETURNING id, condition_id, start_index, solver_json",
        )
        .bind(runner_id)
        .bind(now_ms())
        .bind(sweep_id)
        .bind(limit as i64)
        .fetch_all(&self.pool)
        .await?;
        let mut jobs: Vec<ClaimedJob> = rows
            .iter()
            .map(|r| {
                let solver: Option<String> = r.get(3);
                ClaimedJob {
                    job_id: r.get(0),
                    condition_id: r.get(1),
                    start_index: r.get::<i64, _>(2) as usize,
                    solver: solver.and_then(|s| serde_json::from_str(&s).ok()),
                }
            })
            .collect();
        jobs.sort_by_key(|j| j.job_id);
        Ok(jobs)
    }

    /// Hands claimed jobs that were not started back to pending.
    pub async fn release(&self, runner_id: &str, job_ids: &[i64]) -> StoreResult<()> {
        let mut tx = self.pool.begin().await?;
        for id in job_ids {
            sqlx::query("UPDATE jobs SET state = 'pending', runner_id = NULL WHERE id = ? AND state = 'running' AND runner_id = ?")
                .bind(id)
                .bind(runner_id)
                .execute(&mut *tx)
                .await?;
        }
        tx.commit().await?;
        Ok(())
    }

    /// Commits finished jobs in one transaction: converged runs become `done` with a solution
    /// row, the others `failed` with their reason. A job this runner no longer holds (reclaimed
    /// by another) is skipped, so nothing is ever stored twice. Returns the jobs written.
    pub async fn commit(&self, runner_id: &str, outcomes: &[JobOutcome]) -> StoreResult<usize> {
        let mut tx = self.pool.begin().await?;
        let now = now_ms();
        let mut written = 0;
        for o in outcomes {
            let run = &o.run;
            let (state, error) = if run.converged {
                ("done", None)
            } else if run.detail.is_empty() {
                ("failed", Some(run.reason.name().to_string()))
            } else {
                (
                    "failed",
                    Some(format!("{}: {}", run.reason.name(), run.detail)),
                )
            };
            let updated = sqlx::query(
                "UPDATE jobs SET state = ?, last_error = ?, runner_id = NULL, finished_ms = ?, wall_time_s = ?, evaluations = ? \
                 WHERE id = ? AND state = 'running' AND runner_id = ?",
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
                     stroke_plane_deg, extension_amplitude, power_w, residual_x_n, residual_z_n, min_hand_clearance_m, iterations, evaluations) \
                     VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?) ON CONFLICT (job_id) DO NOTHING",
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
                .execute(&mut *tx)
                .await?;
            }
        }
        tx.commit().await?;
        Ok(written)
    }

    /// Failed jobs of a sweep (optionally only those of conditions matching `filter`) back to
    /// pending. Each job's solver settings for its next attempt come from `settings`, given the
    /// settings it last ran with (`None`: the sweep's own) and its attempt count; they are
    /// recorded on the job, so that its result can be recomputed. Returns how many.
    pub async fn retry(
        &self,
        sweep_id: i64,
        condition_ids: Option<&[i64]>,
        settings: impl Fn(Option<SolverSettings>, i64) -> SolverSettings,
    ) -> StoreResult<u64> {
        let mut tx = self.pool.begin().await?;
        let mut count = 0;
        let ids: Vec<Option<i64>> = match condition_ids {
            Some(list) => list.iter().map(|&i| Some(i)).collect(),
            None => vec![None],
        };
        for id in ids {
            let failed = sqlx::query(
                "SELECT id, attempts, solver_json FROM jobs \
                 WHERE sweep_id = ? AND state = 'failed' AND (? IS NULL OR condition_id = ?) ORDER BY id",
            )
            .bind(sweep_id)
            .bind(id)
            .bind(id)
            .fetch_all(&mut *tx)
            .await?;
            for row in failed {
                let job_id: i64 = row.get("id");
                let attempts: i64 = row.get("attempts");
                let previous: Option<String> = row.get("solver_json");
                let previous = previous.and_then(|s| serde_json::from_str(&s).ok());
                let next = settings(previous, attempts);
                let json = serde_json::to_string(&next).expect("settings serialise");
                count += sqlx::query(
                    "UPDATE jobs SET state = 'pending', solver_json = ? WHERE id = ? AND state = 'failed'",
                )
                .bind(json)
                .bind(job_id)
                .execute(&mut *tx)
                .await?
                .rows_affected();
            }
        }
        tx.commit().await?;
        Ok(count)
    }

    /// Status of every sweep (or the one named).
    pub async fn status(&self, name: Option<&str>) -> StoreResult<Vec<SweepStatus>> {
        let rows = sqlx::query(
            "SELECT sw.name, \
               SUM(CASE WHEN j.state = 'pending' THEN 1 ELSE 0 END), \
               SUM(CASE WHEN j.state = 'running' THEN 1 ELSE 0 END), \
               SUM(CASE WHEN j.state = 'done' THEN 1 ELSE 0 END), \
               SUM(CASE WHEN j.state = 'failed' THEN 1 ELSE 0 END), \
               MIN(j.started_ms), MAX(j.finished_ms), COALESCE(SUM(j.wall_time_s), 0.0), \
               (SELECT COUNT(*) FROM conditions c WHERE c.sweep_id = sw.id), \
               (SELECT COUNT(*) FROM conditions c WHERE c.sweep_id = sw.id AND NOT EXISTS \
                  (SELECT 1 FROM jobs j2 WHERE j2.condition_id = c.id AND j2.state IN ('pending', 'running'))) \
             FROM sweeps sw LEFT JOIN jobs j ON j.sweep_id = sw.id \
             WHERE (? IS NULL OR sw.name = ?) GROUP BY sw.id, sw.name ORDER BY sw.name",
        )
        .bind(name)
        .bind(name)
        .fetch_all(&self.pool)
        .await?;
        Ok(rows
            .iter()
            .map(|r| {
                let first: Option<i64> = r.get(5);
                let last: Option<i64> = r.get(6);
                SweepStatus {
                    name: r.get(0),
                    pending: r.get::<Option<i64>, _>(1).unwrap_or(0),
                    running: r.get::<Option<i64>, _>(2).unwrap_or(0),
                    done: r.get::<Option<i64>, _>(3).unwrap_or(0),
                    failed: r.get::<Option<i64>, _>(4).unwrap_or(0),
                    wall_time_s: match (first, last) {
                        (Some(a), Some(b)) if b > a => (b - a) as f64 / 1000.0,
                        _ => 0.0,
                    },
                    solve_time_s: r.get(7),
                    conditions: r.get(8),
                    conditions_finished: r.get(9),
                }
            })
            .collect())
    }

    /// Runs one SQL statement and returns its column names and rows as JSON values.
    pub async fn query_rows(
        &self,
        sql: &str,
    ) -> StoreResult<(Vec<String>, Vec<Vec<serde_json::Value>>)> {
        self.query_rows_bound(sql, &[]).await
    }

    /// As [`Store::query_rows`], with text values bound to the statement's `?` placeholders in
    /// order (never spliced into the SQL).
    pub async fn query_rows_bound(
        &self,
        sql: &str,
        params: &[&str],
    ) -> StoreResult<(Vec<String>, Vec<Vec<serde_json::Value>>)> {
        use sqlx::{Column, SqlSafeStr};
        // The user's own SQL, run (for `query`) on a read-only connection.
        let text = || sqlx::AssertSqlSafe(sql.to_string());
        let mut query = sqlx::query(text());
        for p in params {
            query = query.bind(*p);
        }
        let rows = query.fetch_all(&self.pool).await?;
        let columns: Vec<String> = match rows.first() {
            Some(r) => r.columns().iter().map(|c| c.name().to_string()).collect(),
            None => {
                // No rows: ask the statement for its columns.
                use sqlx::{Executor, Statement};
                let statement = self.pool.prepare(text().into_sql_str()).await?;
                statement
                    .columns()
                    .iter()
                    .map(|c| c.name().to_string())
                    .collect()
            }
        };
        let mut out = Vec::with_capacity(rows.len());
        for row in &rows {
            let mut values = Vec::with_capacity(columns.len());
            for i in 0..columns.len() {
                let raw = row.try_get_raw(i)?;
                let value = if raw.is_null() {
                    serde_json::Value::Null
                } else if let Ok(v) = row.try_get::<i64, _>(i) {
                    serde_json::json!(v)
                } else if let Ok(v) = row.try_get::<f64, _>(i) {
                    serde_json::json!(v)
                } else if let Ok(v) = row.try_get::<String, _>(i) {
                    serde_json::json!(v)
                } else {
                    serde_json::Value::String("<blob>".to_string())
                };
                values.push(value);
            }
            out.push(values);
        }
        Ok((columns, out))
    }
}

/// Whether a process with this pid exists on this host.
fn process_alive(pid: i64) -> bool {
    if pid <= 0 || pid > i32::MAX as i64 {
        return false;
    }
    // Signal 0 checks existence; EPERM means it exists but is not ours.
    let result = unsafe { libc::kill(pid as i32, 0) };
    result == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}
