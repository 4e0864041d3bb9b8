//! The tests' one way to run the `wingbeat` binary (after ripgrep's `tests/util.rs`): a
//! [`TestCommand`] whose every failed expectation shows the command, the working directory,
//! the exit status, stdout and stderr; and the fixtures several test modules share.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::OnceLock;
use wingbeat::store::Store;

/// One run of the `wingbeat` binary, built up argument by argument.
#[derive(Debug)]
pub struct TestCommand {
    command: Command,
    /// The arguments as given, for the failure message.
    shown: Vec<String>,
}

impl TestCommand {
    /// `wingbeat ARGS`.
    pub fn new(args: &[&str]) -> Self {
        let mut command = Self {
            command: Command::new(env!("CARGO_BIN_EXE_wingbeat")),
            shown: Vec::new(),
        };
        for arg in args {
            command = command.arg(arg);
        }
        command
    }

    /// `wingbeat query SQL --db DB`.
    pub fn query(db: impl AsRef<OsStr>, sql: &str) -> Self {
        Self::new(&["query", sql]).db(db)
    }

    /// One more argument.
    pub fn arg(mut self, arg: impl AsRef<OsStr>) -> Self {
        self.shown.push(arg.as_ref().to_string_lossy().into_owned());
        self.command.arg(arg);
        self
    }

    /// More arguments.
    pub fn args(self, args: &[&str]) -> Self {
        args.iter().fold(self, |command, arg| command.arg(arg))
    }

    /// `--db DB`.
    pub fn db(self, db: impl AsRef<OsStr>) -> Self {
        self.arg("--db").arg(db)
    }

    /// `--json`.
    pub fn json(self) -> Self {
        self.arg("--json")
    }

    /// Sets an environment variable of the run.
    pub fn env(mut self, key: &str, value: impl AsRef<OsStr>) -> Self {
        self.command.env(key, value);
        self
    }

    /// Runs in `dir`.
    pub fn current_dir(mut self, dir: &Path) -> Self {
        self.command.current_dir(dir);
        self
    }

    /// Runs to the end, whatever the exit status.
    pub fn output(&mut self) -> Output {
        self.command.output().expect("run wingbeat")
    }

    /// Runs to the end and asserts success.
    pub fn expect_success(&mut self) -> Output {
        let out = self.output();
        assert!(out.status.success(), "{}", self.describe(&out));
        out
    }

    /// Runs to the end, asserts success, and returns stdout.
    pub fn stdout(&mut self) -> String {
        let out = self.expect_success();
        String::from_utf8(out.stdout).expect("UTF-8 output")
    }

    /// Runs to the end, asserts success, and parses stdout as JSON.
    pub fn stdout_json<T: serde::de::DeserializeOwned>(&mut self) -> T {
        let out = self.expect_success();
        serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
            panic!(
                "stdout is not the JSON expected ({e})\n{}",
                self.describe(&out)
            )
        })
    }

    /// Runs to the end and asserts a refusal: exit status `code` and stderr holding each of
    /// `needles` (the flag or key, the allowed range, ...). Returns stderr.
    pub fn expect_failure(&mut self, code: i32, needles: &[&str]) -> String {
        let out = self.output();
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(code), "{}", self.describe(&out));
        for needle in needles {
            assert!(
                stderr.contains(needle),
                "stderr lacks `{needle}`\n{}",
                self.describe(&out)
            );
        }
        stderr
    }

    /// Starts it with piped output (for tests that interrupt it).
    pub fn spawn(&mut self) -> Child {
        self.command
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn wingbeat")
    }

    /// The command, its directory, its status and its output, for an assertion message.
    pub fn describe(&self, out: &Output) -> String {
        let dir = self
            .command
            .get_current_dir()
            .map(Path::to_path_buf)
            .or_else(|| std::env::current_dir().ok())
            .unwrap_or_default();
        format!(
            "command: wingbeat {}\ndirectory: {}\nstatus: {}\n--- stdout\n{}\n--- stderr\n{}",
            self.shown.join(" "),
            dir.display(),
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )
    }
}

/// Runs `wingbeat ARGS` to the end and returns what it did, whatever its exit status.
pub fn wingbeat(args: &[&str]) -> Output {
    TestCommand::new(args).output()
}

/// Runs `wingbeat ARGS` and asserts that it succeeded.
pub fn wingbeat_ok(args: &[&str]) -> Output {
    TestCommand::new(args).expect_success()
}

/// The rows of `wingbeat query SQL --db DB --json` (which must succeed), as JSON objects.
pub fn query_json(
    db: impl AsRef<OsStr>,
    sql: &str,
) -> Vec<serde_json::Map<String, serde_json::Value>> {
    TestCommand::query(db, sql).json().stdout_json()
}

/// The first value of the first row of `wingbeat query SQL --db DB --csv` (which must succeed).
pub fn query_first(db: impl AsRef<OsStr>, sql: &str) -> String {
    let text = TestCommand::query(db, sql).arg("--csv").stdout();
    let row = text
        .lines()
        .nth(1)
        .unwrap_or_else(|| panic!("no row from {sql}"));
    row.split(',').next().unwrap().trim().to_string()
}

/// A repeatable pseudo-random sequence in [0, 1) (a fixed linear congruential generator).
pub fn uniform_sequence(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A quick sweep (coarse numerics) with 2 conditions × 32 starts.
pub const FAST_SWEEP: &str = r#"name = "fast"
description = "test sweep"
[grid]
speed_mps = [6, 14]
climb_deg = 0
[problem]
levels = 2
[model]
time_steps = 200
strips = 16
"#;

/// A one-thread async runtime for the store.
pub fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
}

/// `wingbeat sweep run SWEEP --db DB`, which must succeed.
pub fn sweep_run(sweep: &Path, db: &Path) -> Output {
    TestCommand::new(&["sweep", "run"])
        .arg(sweep)
        .db(db)
        .expect_success()
}

/// Writes sweep file text to `dir/fast.toml`.
pub fn write_sweep(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("fast.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Every job's end as text, sorted: converged runs with their numbers to the bit, failed ones
/// with their reason. Equal fingerprints mean equal results.
pub fn results(db: &Path) -> Vec<String> {
    results_at(&db.into())
}

/// [`results`] of any database.
pub fn results_at(db: &wingbeat::store::Location) -> Vec<String> {
    rows_as_text(
        db,
        "SELECT c.speed_mps, j.start_index, j.state, COALESCE(j.last_error, ''), \
         s.power_w, s.frequency_hz, s.elevation_amplitude_deg, s.pronation_amplitude_deg, s.stroke_plane_deg, s.extension_amplitude, \
         s.flight_power_w, s.induced_power_w, s.profile_power_w, s.aerodynamic_work_w, s.energy_deficit_w \
         FROM jobs j JOIN conditions c ON c.id = j.condition_id LEFT JOIN solutions s ON s.job_id = j.id \
         ORDER BY c.speed_mps, j.start_index",
    )
}

/// Each row of a read-only query of any database as one line of its values, in order.
pub fn rows_as_text(db: &wingbeat::store::Location, sql: &str) -> Vec<String> {
    runtime().block_on(async {
        let store = Store::open_read_only(db).await.unwrap();
        let (_, rows) = store.query_rows(sql).await.unwrap();
        rows.iter()
            .map(|r| {
                r.iter()
                    .map(|v| v.to_string())
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect()
    })
}

/// The single number a query of the database returns (through the library, read-only).
pub fn count(db: &Path, sql: &str) -> i64 {
    runtime().block_on(async {
        let store = Store::open_read_only(&db.into()).await.unwrap();
        let (_, rows) = store.query_rows(sql).await.unwrap();
        rows[0][0].as_i64().unwrap()
    })
}

/// The results of one uninterrupted run of the fast sweep (computed once per test binary).
pub fn reference() -> &'static Vec<String> {
    static REFERENCE: OnceLock<Vec<String>> = OnceLock::new();
    REFERENCE.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let sweep = write_sweep(dir.path(), FAST_SWEEP);
        let db = dir.path().join("reference.db");
        TestCommand::new(&["sweep", "run"])
            .arg(&sweep)
            .db(&db)
            .expect_success();
        let r = results(&db);
        assert_eq!(r.len(), 64);
        r
    })
}

/// Every job finished, each converged one with exactly one solution, no runner left behind.
pub fn assert_complete_and_unique(db: &Path) {
    assert_eq!(
        count(
            db,
            "SELECT COUNT(*) FROM jobs WHERE state IN ('pending', 'running')"
        ),
        0,
        "no job left behind"
    );
    assert_eq!(
        count(db, "SELECT COUNT(*) FROM solutions"),
        count(db, "SELECT COUNT(*) FROM jobs WHERE state = 'done'")
    );
    assert_eq!(
        count(db, "SELECT COUNT(*) FROM solutions"),
        count(db, "SELECT COUNT(DISTINCT job_id) FROM solutions")
    );
    assert_eq!(
        count(db, "SELECT COUNT(*) FROM runners"),
        0,
        "runners unregister"
    );
}

/// Row counts and a checksum of every table: equal fingerprints mean an unchanged database.
pub fn fingerprint(db: &Path) -> Vec<String> {
    let mut out = results(db);
    for table in ["sweeps", "conditions", "jobs", "solutions", "runners"] {
        out.push(format!(
            "{table}:{}",
            count(db, &format!("SELECT COUNT(*) FROM {table}"))
        ));
    }
    out
}

/// Asserts that exact derivatives `exact[q][i]` of the three quantities (power, mean force x
/// and z) along each variable `i` of `x` match central differences of `at`, the quantities'
/// values at a point, to 1e-4 of their size (for the forces at least 0.04 N, for the power 1%
/// of `power_w`); `context` names the case in a failure.
pub fn assert_matches_central_differences<const N: usize>(
    x: [f64; N],
    exact: &[[f64; 8]; 3],
    power_w: f64,
    at: impl Fn([f64; N]) -> [f64; 3],
    context: &str,
) {
    for i in 0..N {
        let h = 1e-6 * x[i].abs().max(0.1);
        let shifted = |delta: f64| {
            let mut y = x;
            y[i] += delta;
            at(y)
        };
        let (plus, minus) = (shifted(h), shifted(-h));
        for q in 0..3 {
            let numeric = (plus[q] - minus[q]) / (2.0 * h);
            let scale = exact[q][i].abs().max(1e-2 * [power_w, 4.0, 4.0][q]);
            assert!(
                (numeric - exact[q][i]).abs() < 1e-4 * scale,
                "{context}: quantity {q}, variable {i}: dual {} vs difference {numeric}",
                exact[q][i]
            );
        }
    }
}

/// The built-in pigeon with the default polar, in power formulation `power`, with wake `wake`
/// and `time_steps` steps per beat.
pub fn pigeon_model(
    power: wingbeat::physics::PowerMode,
    wake: wingbeat::physics::WakeMode,
    time_steps: usize,
) -> wingbeat::physics::Model {
    let settings = wingbeat::physics::ModelSettings {
        power,
        wake,
        time_steps,
        ..Default::default()
    };
    wingbeat::physics::Model::new(
        wingbeat::physics::Bird::pigeon(),
        wingbeat::physics::Polar::default_naca6409(),
        settings,
    )
}
