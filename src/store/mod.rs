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
            #[cfg(feature = "postgres")]
            Backend::Postgres($pool) => $body,
            #[cfg(not(feature = "postgres"))]
            Backend::Postgres(never) => match *never {},
        }
    };
}

mod check;
mod continuation;
mod error;
mod expand;
mod fault;
mod location;
mod open;
mod postgres;
mod pull;
mod queue;
mod reads;
mod rescue;
mod rows;
mod sqlite;

pub use check::{CheckReport, SweepFindings};
pub use continuation::{ContinuationCondition, ContinuationJob, JobStart, Stage, StoredOptimum};
pub use error::{Conflict, Locate, NotFound, StoreError, StoreResult};
pub use fault::{QueryRefusal, ReadOnlyPart, StorageError, StorageFault};
pub use location::{Location, redact};
pub use open::known_migrations;
pub use pull::PullSummary;
pub use queue::Committed;
pub use rows::{
    ClaimedJob, Holder, JobOutcome, RunnerHealth, SolutionDetail, SolutionRow, StoredCondition,
    StoredSweep, SweepListing, SweepStatus, UnbudgetedSolution, Work, solution_columns,
};
pub use rows::{
    ReadLimits, RunJson, SOLUTION_VALUE_COLUMNS, STORED_QUANTITIES, SolutionValues, StoredQuantity,
    Table, Truncated, value_bytes,
};
pub use sqlite::LOG_LIMIT_BYTES;

use crate::optimise::SolverSettings;
pub use crate::sweep::{ExpansionPlan, PlannedCondition, StartSet};
use rows::{ClaimRow, RetryRow, StatusRow};
use sha2::{Digest, Sha256};
use sqlx::sqlite::SqlitePool;
use std::time::Duration;
use wingbeat_physics::{EnergyBudget, FlightCondition};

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
    /// Whether this call created it or carried on with its expansion (false: it was already
    /// expanded).
    pub created: bool,
    /// Whether its expansion is finished (false: stopped, to be carried on by the next).
    pub complete: bool,
}

/// PostgreSQL's pool. A build without the `postgres` feature (the Python package's) has no
/// value of it, so that the PostgreSQL arms of every match compile to nothing.
#[cfg(feature = "postgres")]
type PgPool = sqlx::postgres::PgPool;
#[cfg(not(feature = "postgres"))]
#[derive(Debug, Clone)]
enum PgPool {}

/// The connection pool of one backend.
#[derive(Debug, Clone)]
enum Backend {
    Sqlite(SqlitePool),
    Postgres(PgPool),
}

/// A sweep, unless one of its name is there (expansion and pull).
const INSERT_SWEEP: &str = "INSERT INTO sweeps (name, definition_json, definition_hash, program_version, created_ms, expanded_ms) \
     VALUES ($1, $2, $3, $4, $5, $6) ON CONFLICT (name) DO NOTHING";

/// Recomputes the job counts of every condition of sweep `$1` from its jobs (after a pull,
/// which copies the times from the source; `db check` compares the counts with the same).
const RECOUNT_CONDITIONS: &str = "UPDATE conditions SET \
     jobs_total = (SELECT COUNT(*) FROM jobs j WHERE j.condition_id = conditions.id), \
     jobs_done = (SELECT COUNT(*) FROM jobs j WHERE j.condition_id = conditions.id AND j.state = 'done'), \
     jobs_failed = (SELECT COUNT(*) FROM jobs j WHERE j.condition_id = conditions.id AND j.state = 'failed'), \
     jobs_skipped = (SELECT COUNT(*) FROM jobs j WHERE j.condition_id = conditions.id AND j.state = 'skipped') \
     WHERE sweep_id = $1";

/// The database's clock, Unix milliseconds, as SQL (liveness never depends on node clocks).
const SQLITE_NOW_MS: &str = "CAST(unixepoch('subsec') * 1000 AS INTEGER)";
const POSTGRES_NOW_MS: &str = "CAST(EXTRACT(EPOCH FROM clock_timestamp()) * 1000 AS BIGINT)";

/// `query` runs SQLite's quick check on a file up to this size before answering, so that a
/// damaged file is reported rather than read (about 70 MB/s here: under 2 s).
pub const QUERY_CHECK_LIMIT_BYTES: u64 = 128 * 1024 * 1024;

/// The longest a read-only user query may run before it is cancelled.
pub const QUERY_TIME_LIMIT: Duration = Duration::from_secs(30);

/// The largest value (text or blob) a read-only connection makes or reads: SQLite's
/// `SQLITE_LIMIT_LENGTH` on every read-only connection, so that one function call
/// (`zeroblob(1e9)`, `printf('%.*c', 4e8, 'x')`) is refused at once rather than run
/// between two checks of the time limit. The store's own values are far smaller (the
/// largest, a definition of a 100,000-value axis, is about 1 MB).
pub const VALUE_LIMIT_BYTES: usize = 16 * 1024 * 1024;

/// What is wrong where a read-only query names the placeholders `named` (their numbers, `$n`
/// as n, in any order and repeated) and `given` values came for them (`None` where they
/// match): each backend's one rule, so that too few values never bind NULL and match nothing.
pub(crate) fn placeholder_mismatch(named: &[usize], given: usize) -> Option<String> {
    let highest = named.iter().copied().max().unwrap_or(0);
    if highest != given {
        let takes = match highest {
            0 => "no values".to_string(),
            1 => "1 value ($1)".to_string(),
            n => format!("{n} values ($1 to ${n})"),
        };
        let were = if given == 1 { "was" } else { "were" };
        return Some(format!(
            "the statement takes {takes}, but {given} {were} given"
        ));
    }
    (1..=highest).find(|n| !named.contains(n)).map(|missing| {
        format!(
            "the statement takes {highest} values ($1 to ${highest}) but never names ${missing}"
        )
    })
}

/// Whether a query's column `name` holds JSON text: the stored definitions and settings
/// (`*_json`) and the views' `parameters`. The Python package decodes these.
pub fn is_json_column(name: &str) -> bool {
    name == "parameters" || name.ends_with("_json")
}

/// The store.
#[derive(Debug, Clone)]
pub struct Store {
    backend: Backend,
    location: Location,
    /// Opened for writing (by [`Store::open`]): closing checkpoints a SQLite file.
    writer: bool,
}

impl Store {
    /// Where the store is (printable: a URL's password is hidden).
    pub fn location(&self) -> &Location {
        &self.location
    }

    /// The database's clock as SQL.
    fn now_sql(&self) -> &'static str {
        match self.backend {
            Backend::Sqlite(_) => SQLITE_NOW_MS,
            Backend::Postgres(_) => POSTGRES_NOW_MS,
        }
    }
}
