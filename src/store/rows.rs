//! Rows as the store reads them (`FromRow`, by column name), and what it hands out.

use super::continuation::JobStart;
use crate::optimise::{RunResult, SolverSettings, Variable};

/// A sweep as stored.
#[derive(Debug, Clone, sqlx::FromRow)]
pub struct StoredSweep {
    /// Row id.
    pub id: i64,
    /// Name.
    pub name: String,
    /// Canonical JSON of the definition.
    pub definition_json: String,
    /// Its SHA-256.
    pub definition_hash: String,
    /// When its expansion finished, Unix ms (`None` while it is being expanded).
    pub expanded_ms: Option<i64>,
}

/// A sweep as `wingbeat sweep list` shows it.
#[derive(Debug, Clone, sqlx::FromRow)]
pub struct SweepListing {
    /// Name.
    pub name: String,
    /// The version that expanded it.
    pub program_version: String,
    /// SHA-256 of its definition.
    pub definition_hash: String,
    /// Its conditions.
    pub conditions: i64,
    /// Its jobs.
    pub jobs: i64,
}

/// A condition as stored.
#[derive(Debug, Clone, sqlx::FromRow)]
pub struct StoredCondition {
    /// Row id.
    pub id: i64,
    /// Flight speed, m/s.
    pub speed_mps: f64,
    /// Climb angle, degrees.
    pub climb_deg: f64,
    /// The condition's parameter values (empty: the sweep's own).
    #[sqlx(try_from = "String")]
    pub parameters: crate::sweep::ParameterSet,
}

impl StoredCondition {
    /// The flight condition.
    pub fn flight(&self) -> wingbeat_physics::FlightCondition {
        wingbeat_physics::FlightCondition::new(self.speed_mps, self.climb_deg)
    }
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
    /// Where it starts.
    pub start: JobStart,
}

#[derive(sqlx::FromRow)]
pub(super) struct ClaimRow {
    id: i64,
    condition_id: i64,
    start_index: i64,
    solver_json: Option<String>,
    start_json: Option<String>,
}

impl From<ClaimRow> for ClaimedJob {
    fn from(r: ClaimRow) -> Self {
        Self {
            job_id: r.id,
            condition_id: r.condition_id,
            start_index: r.start_index as usize,
            solver: r.solver_json.and_then(|s| serde_json::from_str(&s).ok()),
            start: JobStart::from_json(r.start_json.as_deref()),
        }
    }
}

#[derive(sqlx::FromRow)]
pub(super) struct RetryRow {
    pub id: i64,
    pub condition_id: i64,
    pub state: String,
    pub attempts: i64,
    pub solver_json: Option<String>,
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
    /// Not solved: its condition was found infeasible after the job was claimed.
    pub skipped: bool,
}

impl JobOutcome {
    /// The job's new state and, for a failure, its reason.
    pub(super) fn state_and_error(&self) -> (&'static str, Option<String>) {
        let run = &self.run;
        if self.skipped {
            (
                "skipped",
                Some("skipped: its condition is infeasible".to_string()),
            )
        } else if run.converged {
            ("done", None)
        } else if run.detail.is_empty() {
            ("failed", Some(run.reason.name().to_string()))
        } else {
            (
                "failed",
                Some(format!("{}: {}", run.reason.name(), run.detail)),
            )
        }
    }

    /// A failed run's infeasibility certificate, as stored (`jobs.infeasibility`).
    pub(super) fn signature(&self) -> Option<String> {
        if self.skipped || self.run.converged {
            return None;
        }
        self.run.infeasibility.as_ref().map(|i| i.signature())
    }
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
    /// Jobs not run because their condition was found infeasible.
    pub skipped: i64,
    /// Conditions.
    pub conditions: i64,
    /// Conditions whose every job is done, failed or skipped.
    pub conditions_finished: i64,
    /// Conditions found infeasible (their remaining jobs skipped).
    pub conditions_infeasible: i64,
    /// Conditions of a continuation sweep whose next starts are still to be made (from their
    /// neighbours' results, or after their seeded starts all failed).
    pub awaiting: i64,
    /// Of the failed jobs, those of conditions found infeasible (`sweep retry` leaves them).
    pub failed_in_infeasible: i64,
    /// Grid points merged into another condition (the climb angles at 0 m/s beyond the one).
    pub merged_points: i64,
    /// Whether its expansion is complete.
    pub expanded: bool,
    /// From the first start to the last finish, s.
    pub wall_time_s: f64,
    /// Sum of solve times, s.
    pub solve_time_s: f64,
}

#[derive(sqlx::FromRow)]
pub(super) struct StatusRow {
    name: String,
    expanded_ms: Option<i64>,
    total: i64,
    running: i64,
    done: i64,
    failed: i64,
    skipped: i64,
    first_start_ms: Option<i64>,
    last_finish_ms: Option<i64>,
    solve_time_s: f64,
    conditions: i64,
    conditions_finished: i64,
    conditions_infeasible: i64,
    awaiting: i64,
    failed_in_infeasible: i64,
    merged_points: i64,
}

impl From<StatusRow> for SweepStatus {
    fn from(r: StatusRow) -> Self {
        Self {
            name: r.name,
            pending: r.total - r.running - r.done - r.failed - r.skipped,
            running: r.running,
            done: r.done,
            failed: r.failed,
            skipped: r.skipped,
            conditions: r.conditions,
            conditions_finished: r.conditions_finished,
            conditions_infeasible: r.conditions_infeasible,
            awaiting: r.awaiting,
            failed_in_infeasible: r.failed_in_infeasible,
            merged_points: r.merged_points,
            expanded: r.expanded_ms.is_some(),
            wall_time_s: match (r.first_start_ms, r.last_finish_ms) {
                (Some(a), Some(b)) if b > a => (b - a) as f64 / 1000.0,
                _ => 0.0,
            },
            solve_time_s: r.solve_time_s,
        }
    }
}

/// Work left in some sweeps (what a worker waits for before it exits).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Work {
    /// Jobs waiting for a runner.
    pub pending: i64,
    /// Jobs held by runners whose heartbeat is fresh.
    pub running_live: i64,
    /// Jobs held by runners whose heartbeat is stale (they will be reclaimed).
    pub running_stale: i64,
    /// Continuation conditions whose next starts are still to be made.
    pub awaiting: i64,
}

impl Work {
    /// Whether nothing is pending, nothing runs under a live runner or waits to be reclaimed,
    /// and no continuation condition awaits its starts.
    pub fn is_finished(&self) -> bool {
        self.pending == 0 && self.running_live == 0 && self.running_stale == 0 && self.awaiting == 0
    }
}

/// One converged run of a sweep, with its class (`solutions_view`): every read of a stored
/// solution selects [`solution_columns`] into it. Its quantities are [`SolutionValues`], so a
/// quantity added to `stored_quantities!` reaches every face that reads solutions.
#[derive(Debug, Clone, Default, PartialEq, sqlx::FromRow)]
pub struct SolutionRow {
    /// The solution's row id.
    pub solution_id: i64,
    /// Its condition's place in the grid.
    pub condition_index: i64,
    /// Its start's index in the condition's start design.
    pub start_index: i64,
    /// Flight speed, m/s.
    pub speed_mps: f64,
    /// Climb angle, degrees.
    pub climb_deg: f64,
    /// Global, near-global or local.
    #[sqlx(try_from = "String")]
    pub class: crate::optimise::OptimumClass,
    /// Every stored quantity.
    #[sqlx(flatten)]
    pub values: SolutionValues,
}

/// The columns of a [`SolutionRow`] before its values: its keys and its class.
const SOLUTION_KEY_COLUMNS: &[&str] = &[
    "solution_id",
    "condition_index",
    "start_index",
    "speed_mps",
    "climb_deg",
    "class",
];

/// The columns of `solutions_view` (and `global_solutions`) a [`SolutionRow`] reads, comma
/// separated: its keys, its class and [`SOLUTION_VALUE_COLUMNS`].
pub fn solution_columns() -> &'static str {
    static COLUMNS: std::sync::LazyLock<String> = std::sync::LazyLock::new(|| {
        SOLUTION_KEY_COLUMNS
            .iter()
            .chain(SOLUTION_VALUE_COLUMNS)
            .copied()
            .collect::<Vec<_>>()
            .join(", ")
    });
    &COLUMNS
}

/// Defines the quantities a solution row stores beside its keys, each once: its doc, its type,
/// its unit, where `solve --json`'s runs carry it, and how a run gives it. From it come
/// [`SolutionValues`] (what is inserted for a run, copied by `db pull` and covered by the row's
/// checksum), [`SOLUTION_VALUE_COLUMNS`] (the columns, in its order), the checksum itself and
/// [`STORED_QUANTITIES`], the table that docs/database.md's column list and a test of every
/// face are made from. A new stored output is one migration, one entry here and its physics.
macro_rules! stored_quantities {
    (
        $(
            $(#[doc = $doc:literal])*
            $field:ident: $ty:ty, unit $unit:literal, json $json:ident, of |$run:ident, $v:ident| $of:expr;
        )*
    ) => {
        /// The values a solution row stores beside its keys, as one record, in the order of
        /// [`SOLUTION_VALUE_COLUMNS`].
        #[derive(Debug, Clone, Default, PartialEq, sqlx::FromRow)]
        pub struct SolutionValues {
            $(
                $(#[doc = $doc])*
                pub $field: $ty,
            )*
        }

        impl SolutionValues {
            /// The stored values of a converged run.
            #[allow(unused_variables)]
            pub fn of_run(run: &RunResult) -> Self {
                Self {
                    $($field: { let $run = run; let $v = &run.variables; $of },)*
                }
            }

            /// The checksum of these values: the first 16 bytes of SHA-256 over each value's
            /// exact bits, in column order (little-endian; a missing value as one zero byte, a
            /// present one after a one), in hex. Equal on every backend: each stores a
            /// double's bits exactly, but for the sign of a zero (SQLite keeps a
            /// whole-numbered REAL as an integer, so `-0.0` reads back as `0.0`), which is
            /// left out.
            pub fn checksum(&self) -> String {
                use sha2::{Digest, Sha256};
                let mut hash = Sha256::new();
                $(Stored::hash_into(&self.$field, &mut hash);)*
                hash.finalize()[..16]
                    .iter()
                    .map(|b| format!("{b:02x}"))
                    .collect()
            }

            /// Every stored quantity with its value, in column order (`None`: NULL), for a
            /// face that shows them all.
            pub fn each(&self) -> impl Iterator<Item = (&'static StoredQuantity, Option<f64>)> {
                STORED_QUANTITIES
                    .iter()
                    .zip([$(Stored::as_number(&self.$field)),*])
            }
        }

        /// The columns of a solution row that [`SolutionValues`] holds, in its order.
        pub const SOLUTION_VALUE_COLUMNS: &[&str] = &[$(stringify!($field)),*];

        /// Every stored quantity of a solution row, in column order.
        pub const STORED_QUANTITIES: &[StoredQuantity] = &[
            $(
                StoredQuantity {
                    column: stringify!($field),
                    unit: $unit,
                    doc: concat!($($doc),*),
                    sql_type: <$ty as Stored>::SQL_TYPE,
                    nullable: <$ty as Stored>::NULLABLE,
                    json: RunJson::$json,
                },
            )*
        ];
    };
}

/// One stored quantity of a solution row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StoredQuantity {
    /// Its column in `solutions` and the views, and its key in `solve --json`'s runs.
    pub column: &'static str,
    /// Its unit (`""` for a pure number).
    pub unit: &'static str,
    /// What it is.
    pub doc: &'static str,
    /// Its SQL type, as both dialects of the migrations declare it (`DOUBLE PRECISION`,
    /// `BIGINT`).
    pub sql_type: &'static str,
    /// Whether it may be NULL (a row stored before the quantity existed).
    pub nullable: bool,
    /// Where `solve --json`'s runs carry it.
    pub json: RunJson,
}

/// Where `solve --json`'s runs carry a stored quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunJson {
    /// In every run.
    Always,
    /// Where some run's value is not the paper's (the asymmetry's values: a problem that frees
    /// them moves them off it).
    WhereAsymmetric,
    /// Not there (the database and `eval` have it).
    Never,
}

/// A type a solution row stores: its SQL type and its bytes in the checksum.
trait Stored {
    const SQL_TYPE: &'static str;
    const NULLABLE: bool;
    fn hash_into(&self, hash: &mut sha2::Sha256);
    fn as_number(&self) -> Option<f64>;
}

impl Stored for f64 {
    const SQL_TYPE: &'static str = "DOUBLE PRECISION";
    const NULLABLE: bool = false;
    fn hash_into(&self, hash: &mut sha2::Sha256) {
        use sha2::Digest;
        hash.update((self + 0.0).to_bits().to_le_bytes());
    }
    fn as_number(&self) -> Option<f64> {
        Some(*self)
    }
}

impl Stored for i64 {
    const SQL_TYPE: &'static str = "BIGINT";
    const NULLABLE: bool = false;
    fn hash_into(&self, hash: &mut sha2::Sha256) {
        use sha2::Digest;
        hash.update(self.to_le_bytes());
    }
    fn as_number(&self) -> Option<f64> {
        Some(*self as f64)
    }
}

impl Stored for Option<f64> {
    const SQL_TYPE: &'static str = "DOUBLE PRECISION";
    const NULLABLE: bool = true;
    fn hash_into(&self, hash: &mut sha2::Sha256) {
        use sha2::Digest;
        match self {
            None => hash.update([0u8]),
            Some(x) => {
                hash.update([1u8]);
                x.hash_into(hash);
            }
        }
    }
    fn as_number(&self) -> Option<f64> {
        *self
    }
}

stored_quantities! {
    /// Wingbeat frequency.
    frequency_hz: f64, unit "Hz", json Always, of |run, v| v[Variable::Frequency.index()];
    /// Elevation amplitude.
    elevation_amplitude_deg: f64, unit "deg", json Always,
        of |run, v| v[Variable::ElevationAmplitude.index()];
    /// Pronation amplitude.
    pronation_amplitude_deg: f64, unit "deg", json Always,
        of |run, v| v[Variable::PronationAmplitude.index()];
    /// Stroke-plane angle.
    stroke_plane_deg: f64, unit "deg", json Always, of |run, v| v[Variable::StrokePlane.index()];
    /// Upstroke extension amplitude.
    extension_amplitude: f64, unit "", json Always,
        of |run, v| v[Variable::ExtensionAmplitude.index()];
    /// Mean mechanical power.
    power_w: f64, unit "W", json Always, of |run, v| run.power_w;
    /// Force residual along the flight path.
    residual_x_n: f64, unit "N", json Always, of |run, v| run.residual_n[0];
    /// Force residual normal to it.
    residual_z_n: f64, unit "N", json Always, of |run, v| run.residual_n[1];
    /// The hand's least clearance of the body's mid-plane.
    min_hand_clearance_m: f64, unit "m", json Never, of |run, v| run.min_hand_clearance_m;
    /// Solver iterations.
    iterations: i64, unit "", json Always, of |run, v| run.iterations as i64;
    /// Model evaluations.
    evaluations: i64, unit "", json Always, of |run, v| run.evaluations as i64;
    /// `V·F̄x` (NULL before the budget existed).
    flight_power_w: Option<f64>, unit "W", json Always, of |run, v| Some(run.energy.flight_power_w);
    /// `-F̄·v_i`.
    induced_power_w: Option<f64>, unit "W", json Always,
        of |run, v| Some(run.energy.induced_power_w);
    /// The mean profile dissipation.
    profile_power_w: Option<f64>, unit "W", json Always,
        of |run, v| Some(run.energy.profile_power_w);
    /// The signed mean aerodynamic work.
    aerodynamic_work_w: Option<f64>, unit "W", json Always,
        of |run, v| Some(run.energy.aerodynamic_work_w);
    /// The floor less the aerodynamic work.
    energy_deficit_w: Option<f64>, unit "W", json Always,
        of |run, v| Some(run.energy.energy_deficit_w());
    /// Elevation offset (the paper's 0 unless the problem set or freed it).
    elevation_offset_deg: f64, unit "deg", json WhereAsymmetric,
        of |run, v| v[Variable::ElevationOffset.index()];
    /// Pronation offset.
    pronation_offset_deg: f64, unit "deg", json WhereAsymmetric,
        of |run, v| v[Variable::PronationOffset.index()];
    /// The downstroke's share of the beat (the paper's 1/2).
    downstroke_share: f64, unit "", json WhereAsymmetric,
        of |run, v| v[Variable::DownstrokeShare.index()];
}

/// Running jobs of a sweep held by one runner (`host` and the heartbeat's age are missing
/// where the runner is no longer registered).
#[derive(Debug, Clone, PartialEq, Eq, sqlx::FromRow)]
pub struct Holder {
    /// The runner's id.
    pub runner_id: String,
    /// Its host, if it is registered.
    pub host: Option<String>,
    /// Its process id, if it is registered.
    pub pid: Option<i64>,
    /// Milliseconds since its heartbeat, if it is registered.
    pub age_ms: Option<i64>,
    /// The running jobs it holds.
    pub jobs: i64,
}

/// A runner registered on the database, with the age of its heartbeat by the database's clock.
#[derive(Debug, Clone, PartialEq, Eq, sqlx::FromRow)]
pub struct RunnerHealth {
    /// The runner's id (`host:pid:start`).
    pub id: String,
    /// Its host.
    pub host: String,
    /// Its process id on that host.
    pub pid: i64,
    /// Milliseconds since its last heartbeat.
    pub age_ms: i64,
}

/// A stored solution with no energy budget yet, with its kinematics.
#[derive(Debug, Clone, sqlx::FromRow)]
pub struct UnbudgetedSolution {
    /// The solution's row id.
    pub solution_id: i64,
    /// Its condition's row id.
    pub condition_id: i64,
    /// Wingbeat frequency, Hz.
    pub frequency_hz: f64,
    /// Elevation amplitude, degrees.
    pub elevation_amplitude_deg: f64,
    /// Pronation amplitude, degrees.
    pub pronation_amplitude_deg: f64,
    /// Stroke-plane angle, degrees.
    pub stroke_plane_deg: f64,
    /// Upstroke extension amplitude.
    pub extension_amplitude: f64,
}

impl UnbudgetedSolution {
    /// The five variables in user units, in the order of `Variable::ALL`.
    pub fn variables(&self) -> [f64; 5] {
        [
            self.frequency_hz,
            self.elevation_amplitude_deg,
            self.pronation_amplitude_deg,
            self.stroke_plane_deg,
            self.extension_amplitude,
        ]
    }
}

impl SolutionValues {
    /// The paper's five variables in user units, in the order of `Variable::ALL`.
    pub fn variables(&self) -> [f64; 5] {
        [
            self.frequency_hz,
            self.elevation_amplitude_deg,
            self.pronation_amplitude_deg,
            self.stroke_plane_deg,
            self.extension_amplitude,
        ]
    }

    /// All eight variables in user units, in the order of `Variable::EVERY`.
    pub fn all_variables(&self) -> [f64; wingbeat_physics::VARIABLE_COUNT] {
        let [f, phi, theta, gamma, e] = self.variables();
        [
            f,
            phi,
            theta,
            gamma,
            e,
            self.elevation_offset_deg,
            self.pronation_offset_deg,
            self.downstroke_share,
        ]
    }

    /// The energy budget, if it is stored.
    pub fn budget(&self) -> Option<wingbeat_physics::EnergyBudget> {
        Some(wingbeat_physics::EnergyBudget {
            flight_power_w: self.flight_power_w?,
            induced_power_w: self.induced_power_w?,
            profile_power_w: self.profile_power_w?,
            aerodynamic_work_w: self.aerodynamic_work_w?,
        })
    }
}

impl SolutionRow {
    /// The paper's five variables in user units, in the order of `Variable::ALL`.
    pub fn variables(&self) -> [f64; 5] {
        self.values.variables()
    }

    /// All eight variables in user units, in the order of `Variable::EVERY`.
    pub fn all_variables(&self) -> [f64; wingbeat_physics::VARIABLE_COUNT] {
        self.values.all_variables()
    }
}

/// One converged run with its sweep's definition (for `plot --solution`).
#[derive(Debug, Clone, sqlx::FromRow)]
pub struct SolutionDetail {
    /// The sweep's name.
    pub sweep: String,
    /// The run.
    #[sqlx(flatten)]
    pub solution: SolutionRow,
    /// Canonical JSON of the sweep's definition.
    pub definition_json: String,
    /// Its condition's parameter values (empty: the sweep's own).
    #[sqlx(try_from = "String")]
    pub parameters: crate::sweep::ParameterSet,
}

/// Column names and rows as JSON.
pub type Table = (Vec<String>, Vec<Vec<serde_json::Value>>);

/// How much of a query's result is read at most: rows, and bytes of values (text by its
/// length, any other value as 8), so that neither a long result nor a few huge values can
/// exhaust memory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadLimits {
    /// Rows.
    pub rows: usize,
    /// Bytes of values.
    pub bytes: usize,
}

impl ReadLimits {
    /// No limit (the program's own reads, whose size it knows).
    pub const NONE: Self = Self {
        rows: usize::MAX,
        bytes: usize::MAX,
    };
}

/// Why a result was cut short.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Truncated {
    /// It had more rows than the limit, which were left unread.
    Rows(usize),
    /// Its values came to more bytes than the limit.
    Bytes(usize),
}

impl std::fmt::Display for Truncated {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Rows(n) => write!(f, "the first {n} rows"),
            Self::Bytes(n) => write!(f, "the rows within the limit of {} MB", n / (1024 * 1024)),
        }
    }
}

/// The bytes a value counts for against [`ReadLimits::bytes`].
pub fn value_bytes(value: &serde_json::Value) -> usize {
    match value {
        serde_json::Value::String(s) => s.len(),
        _ => 8,
    }
}

/// Runs SQL on a connection (or pool) of either backend and reads every row as JSON values:
/// one body, compiled per executor type. Values are read as the first of integer, real,
/// boolean and text that the column's type decodes to; PostgreSQL's `numeric` (for example
/// `AVG` of an integer) is not decoded: cast it (`CAST(AVG(x) AS DOUBLE PRECISION)`). At most
/// `$limits` ([`ReadLimits`]) are read; the result says whether, and why, it was cut short.
/// The body is an async block awaited in place, so that an error ends the read and nothing
/// else: the caller's clean-up after it (a time limit's removal) always runs.
macro_rules! rows_as_json {
    ($executor:expr, $sql:expr, $params:expr, $limits:expr) => {
        async {
            use futures_util::TryStreamExt;
            use sqlx::{Column, Executor, Row, SqlSafeStr, Statement, TypeInfo, ValueRef};
            let text = || sqlx::AssertSqlSafe($sql.to_string());
            let mut query = sqlx::query(text());
            for p in $params {
                query = query.bind(*p);
            }
            let limits: $crate::store::ReadLimits = $limits;
            let mut out: Vec<Vec<serde_json::Value>> = Vec::new();
            let mut columns: Option<Vec<String>> = None;
            let mut truncated = None;
            let mut bytes = 0usize;
            {
                let mut stream = query.fetch(&mut *$executor);
                while let Some(row) = stream.try_next().await? {
                    if out.len() == limits.rows {
                        truncated = Some($crate::store::Truncated::Rows(limits.rows));
                        break;
                    }
                    if columns.is_none() {
                        columns =
                            Some(row.columns().iter().map(|c| c.name().to_string()).collect());
                    }
                    let mut values = Vec::with_capacity(row.columns().len());
                    for (i, column) in row.columns().iter().enumerate() {
                        let value = if row.try_get_raw(i)?.is_null() {
                            serde_json::Value::Null
                        } else if let Ok(v) = row.try_get::<i64, _>(i) {
                            serde_json::json!(v)
                        } else if let Ok(v) = row.try_get::<i32, _>(i) {
                            serde_json::json!(v)
                        } else if let Ok(v) = row.try_get::<f64, _>(i) {
                            serde_json::json!(v)
                        } else if let Ok(v) = row.try_get::<f32, _>(i) {
                            serde_json::json!(v)
                        } else if let Ok(v) = row.try_get::<bool, _>(i) {
                            serde_json::json!(v)
                        } else if let Ok(v) = row.try_get::<String, _>(i) {
                            serde_json::json!(v)
                        } else {
                            serde_json::Value::String(format!(
                                "<{}>",
                                column.type_info().name().to_lowercase()
                            ))
                        };
                        bytes = bytes.saturating_add($crate::store::value_bytes(&value));
                        values.push(value);
                    }
                    if bytes > limits.bytes {
                        truncated = Some($crate::store::Truncated::Bytes(limits.bytes));
                        break;
                    }
                    out.push(values);
                }
            }
            let columns: Vec<String> = match columns {
                Some(columns) => columns,
                // No rows: ask the statement for its columns.
                None => (&mut *$executor)
                    .prepare(text().into_sql_str())
                    .await?
                    .columns()
                    .iter()
                    .map(|c| c.name().to_string())
                    .collect(),
            };
            Ok::<_, super::StoreError>(((columns, out), truncated))
        }
        .await
    };
}
pub(super) use rows_as_json;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_checksum_changes_with_any_value_but_not_with_the_sign_of_a_zero() {
        let values = SolutionValues {
            frequency_hz: 3.0,
            stroke_plane_deg: -0.0,
            flight_power_w: Some(2.0),
            ..Default::default()
        };
        let sum = values.checksum();
        assert_eq!(sum.len(), 32);
        let positive = SolutionValues {
            stroke_plane_deg: 0.0,
            ..values.clone()
        };
        assert_eq!(positive.checksum(), sum, "SQLite reads -0.0 back as 0.0");
        for changed in [
            SolutionValues {
                frequency_hz: 3.0 + 1e-15,
                ..values.clone()
            },
            SolutionValues {
                flight_power_w: None,
                ..values.clone()
            },
            SolutionValues {
                induced_power_w: Some(0.0),
                ..values.clone()
            },
            SolutionValues {
                iterations: 1,
                ..values.clone()
            },
        ] {
            assert_ne!(changed.checksum(), sum, "{changed:?}");
        }
    }
}
