//! The sweep store, on SQLite (one file: WAL, busy timeout, foreign keys; the embedded default)
//! or PostgreSQL (many machines). It owns all SQL of the program. Statements are shared, with
//! `$n` placeholders that both read; only the claim, the clock and the DDL (`migrations/sqlite`,
//! `migrations/postgres`) differ per backend. Every write happens in a transaction, so an
//! interrupted run loses nothing that was committed; unique keys make expanding a sweep twice,
//! or committing a job twice, a no-op.
//!
//! The store knows nothing of sweep files: it takes an [`ExpansionPlan`] (name, canonical JSON,
//! conditions, starts: plain data, made by the sweep layer below it), and the runner that solves
//! jobs sits above it.

/// Runs `$body` with `$pool` bound to the store's pool, whichever backend it is: the body is
/// compiled once per backend, so shared SQL is written once.
macro_rules! on_pool {
    ($store:expr, $pool:ident => $body:expr) => {
        match &$store.backend {
            Backend::Sqlite($pool) => $body,
            Backend::Postgres($pool) => $body,
        }
    };
}

mod location;
mod pull;
mod rows;

pub use location::{Location, redact};
pub use pull::PullSummary;
pub use rows::{
    ClaimedJob, JobOutcome, SolutionDetail, SolutionRow, StoredBudget, StoredCondition,
    StoredSweep, SweepListing, SweepStatus, UnbudgetedSolution, Work,
};

use crate::Error;
use crate::optimise::{SolverSettings, Variable};
use crate::physics::{EnergyBudget, FlightCondition};
pub use crate::sweep::{ExpansionPlan, PlannedCondition};
use rows::{ClaimRow, RetryRow, RunnerRow, StatusRow};
use sha2::{Digest, Sha256};
use sqlx::postgres::{PgConnectOptions, PgPool, PgPoolOptions};
use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous,
};
use std::time::Duration;

/// Results of the store.
pub type StoreResult<T> = crate::Result<T>;

/// The program version recorded with each sweep.
pub const PROGRAM_VERSION: &str = env!("CARGO_PKG_VERSION");

/// A job whose runners stopped without finishing it this many times is failed (`abandoned`)
/// rather than handed out again: it is likely what kills them.
pub const MAX_ATTEMPTS: i64 = 5;

/// Milliseconds since the Unix epoch, by this machine's clock (job timings only; liveness is
/// judged by the database's clock).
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

/// What expanding a sweep did.
#[derive(Debug, Clone)]
pub struct Expansion {
    /// The sweep.
    pub sweep: StoredSweep,
    /// Whether this call created it (false: it was already expanded).
    pub created: bool,
}

/// The connection pool of one backend.
#[derive(Debug, Clone)]
enum Backend {
    Sqlite(SqlitePool),
    Postgres(PgPool),
}

/// A sweep, unless one of its name is there (expansion and pull).
const INSERT_SWEEP: &str = "INSERT INTO sweeps (name, definition_json, definition_hash, program_version, created_ms) \
     VALUES ($1, $2, $3, $4, $5) ON CONFLICT (name) DO NOTHING";
/// A condition, unless its sweep has one of its index (expansion and pull).
const INSERT_CONDITION: &str = "INSERT INTO conditions (sweep_id, condition_index, speed_mps, climb_deg, vertical_speed_mps, parameters_json) \
     VALUES ($1, $2, $3, $4, $5, $6) ON CONFLICT (sweep_id, condition_index) DO NOTHING";

/// The database's clock, Unix milliseconds, as SQL (liveness never depends on node clocks).
const SQLITE_NOW_MS: &str = "CAST(unixepoch('subsec') * 1000 AS INTEGER)";
const POSTGRES_NOW_MS: &str = "CAST(EXTRACT(EPOCH FROM clock_timestamp()) * 1000 AS BIGINT)";

/// The schema of each backend: what `open` applies and `open_read_only` requires.
static SQLITE_MIGRATIONS: sqlx::migrate::Migrator = sqlx::migrate!("./migrations/sqlite");
static POSTGRES_MIGRATIONS: sqlx::migrate::Migrator = sqlx::migrate!("./migrations/postgres");

/// The store.
#[derive(Debug, Clone)]
pub struct Store {
    backend: Backend,
    location: Location,
}

impl Store {
    /// Opens (creating a SQLite file if needed) the database and applies the migrations.
    pub async fn open(location: &Location) -> StoreResult<Self> {
        let opened = |message: String| Error::Open {
            what: location.to_string(),
            message,
        };
        let backend = match location {
            Location::Sqlite(path) => {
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
                    .map_err(|e| opened(format!("cannot open the database: {e}")))?;
                SQLITE_MIGRATIONS
                    .run(&pool)
                    .await
                    .map_err(|e| opened(format!("migrations: {e}")))?;
                Backend::Sqlite(pool)
            }
            Location::Postgres(url) => {
                let pool = Self::postgres_pool(url, false)
                    .await
                    .map_err(|e| opened(format!("cannot connect: {e}")))?;
                POSTGRES_MIGRATIONS
                    .run(&pool)
                    .await
                    .map_err(|e| opened(format!("migrations: {e}")))?;
                Backend::Postgres(pool)
            }
        };
        Ok(Self {
            backend,
            location: location.clone(),
        })
    }

    /// Opens an existing database read-only (for `query`, `plot`, `report`): any statement
    /// that writes fails.
    pub async fn open_read_only(location: &Location) -> StoreResult<Self> {
        let opened = |message: String| Error::Open {
            what: location.to_string(),
            message,
        };
        let backend = match location {
            Location::Sqlite(path) => {
                if !path.exists() {
                    return Err(opened(
                        "no such database (run a sweep first, or pass --db)".to_string(),
                    ));
                }
                let options = SqliteConnectOptions::new()
                    .filename(path)
                    .read_only(true)
                    .busy_timeout(Duration::from_secs(30));
                let pool = SqlitePoolOptions::new()
                    .max_connections(1)
                    .connect_with(options)
                    .await
                    .map_err(|e| opened(format!("cannot open the database: {e}")))?;
                Backend::Sqlite(pool)
            }
            Location::Postgres(url) => Backend::Postgres(
                Self::postgres_pool(url, true)
                    .await
                    .map_err(|e| opened(format!("cannot connect: {e}")))?,
            ),
        };
        let store = Self {
            backend,
            location: location.clone(),
        };
        store.check_schema().await.map_err(|e| match e {
            Error::Database(e) => opened(format!("cannot read its schema version: {e}")),
            other => other,
        })?;
        Ok(store)
    }

    /// Refuses a database whose schema is older than this program's (its read-only commands
    /// would fail on a missing column), naming the command that upgrades it.
    async fn check_schema(&self) -> StoreResult<()> {
        let needed = match &self.backend {
            Backend::Sqlite(_) => SQLITE_MIGRATIONS.iter().count(),
            Backend::Postgres(_) => POSTGRES_MIGRATIONS.iter().count(),
        } as i64;
        let sql = "SELECT COUNT(*) FROM _sqlx_migrations WHERE success";
        let applied: (i64,) = on_pool!(self, pool => sqlx::query_as(sql).fetch_one(pool).await?);
        if applied.0 < needed {
            return Err(Error::Open {
                what: self.location.to_string(),
                message: format!(
                    "its schema is at migration {} of {needed}, older than this program's; \
                     run `wingbeat db upgrade --db {}` once to upgrade it",
                    applied.0, self.location
                ),
            });
        }
        Ok(())
    }

    /// A small pool (README "Cluster mode": connection budget). The password, if any, comes
    /// from the URL, `PGPASSWORD` or `~/.pgpass` (sqlx reads both), never from a script.
    async fn postgres_pool(url: &str, read_only: bool) -> Result<PgPool, sqlx::Error> {
        let mut options: PgConnectOptions = url.parse()?;
        if read_only {
            options = options.options([("default_transaction_read_only", "on")]);
        }
        PgPoolOptions::new()
            .max_connections(2)
            .acquire_timeout(Duration::from_secs(60))
            .connect_with(options)
            .await
    }

    /// Where the store is (printable: a URL's password is hidden).
    pub fn location(&self) -> &Location {
        &self.location
    }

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
             v.aerodynamic_work_w, sw.definition_json FROM solutions_view v JOIN sweeps sw ON sw.name = v.sweep \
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

    /// The database's clock as SQL.
    fn now_sql(&self) -> &'static str {
        match self.backend {
            Backend::Sqlite(_) => SQLITE_NOW_MS,
            Backend::Postgres(_) => POSTGRES_NOW_MS,
        }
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
