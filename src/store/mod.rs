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

mod expand;
mod location;
mod open;
mod pull;
mod queue;
mod reads;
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
use sqlx::postgres::PgPool;
use sqlx::sqlite::SqlitePool;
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

/// The store.
#[derive(Debug, Clone)]
pub struct Store {
    backend: Backend,
    location: Location,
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
