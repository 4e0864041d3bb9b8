//! The store's promises at its edges: the one file holds every committed row when a command
//! exits, `query` cannot write a byte anywhere, damage is found before anything is written, and
//! each storage failure is one sentence with its remedy, tested on real faults (a full and a
//! read-only file system, a corrupted copy).

use crate::util::{
    FAST_SWEEP, TestCommand, assert_complete_and_unique, count, results, runtime, sweep_run,
    wingbeat_ok, write_sweep,
};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use wingbeat::store::{Location, StorageFault, Store};

/// Every file in `dir` (recursively) with its length and content, for "nothing changed".
fn folder_state(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut state = BTreeMap::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            state.extend(folder_state(&path));
        } else {
            state.insert(path.clone(), std::fs::read(&path).unwrap());
        }
    }
    state
}

/// Copies only `db` (not its `-wal` or `-shm`) into a fresh folder and returns the copy.
fn copy_alone(db: &Path, into: &Path) -> PathBuf {
    std::fs::create_dir_all(into).unwrap();
    let copy = into.join(db.file_name().unwrap());
    std::fs::copy(db, &copy).unwrap();
    copy
}

/// No write-ahead log or shared-memory file beside `db`.
fn assert_no_log_beside(db: &Path) {
    for suffix in ["-wal", "-shm"] {
        let side = PathBuf::from(format!("{}{suffix}", db.display()));
        assert!(
            !side.exists(),
            "{} is left beside the database",
            side.display()
        );
    }
}

#[test]
fn after_every_writing_command_the_db_file_alone_holds_every_row() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = write_sweep(dir.path(), FAST_SWEEP);
    let db = dir.path().join("w.db");
    let check = |stage: &str, expected_jobs: i64| {
        assert_no_log_beside(&db);
        let copy = copy_alone(&db, &dir.path().join(format!("copy-{stage}")));
        assert_eq!(
            count(&copy, "SELECT COUNT(*) FROM jobs"),
            expected_jobs,
            "{stage}"
        );
        assert_eq!(results(&copy), results(&db), "{stage}");
    };
    wingbeat_ok(&[
        "sweep",
        "expand",
        sweep.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
    ]);
    check("expand", 64);
    sweep_run(&sweep, &db);
    check("run", 64);
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE state = 'done'"),
        64
    );
    wingbeat_ok(&["sweep", "retry", "fast", "--db", db.to_str().unwrap()]);
    check("retry", 64);
    let pulled = dir.path().join("pulled.db");
    wingbeat_ok(&[
        "db",
        "pull",
        "--from",
        db.to_str().unwrap(),
        "--into",
        pulled.to_str().unwrap(),
    ]);
    assert_no_log_beside(&pulled);
    let copy = copy_alone(&pulled, &dir.path().join("copy-pull"));
    assert_eq!(results(&copy), results(&db));
    wingbeat_ok(&["db", "upgrade", "--db", db.to_str().unwrap()]);
    check("upgrade", 64);
    // A reader leaves nothing beside the file either.
    TestCommand::query(&db, "SELECT COUNT(*) FROM solutions").expect_success();
    assert_no_log_beside(&db);
}

#[test]
fn query_refuses_every_statement_that_could_write_and_leaves_the_folder_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = write_sweep(dir.path(), FAST_SWEEP);
    let db = dir.path().join("q.db");
    wingbeat_ok(&[
        "sweep",
        "expand",
        sweep.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
    ]);
    let before = folder_state(dir.path());
    let stolen = dir.path().join("stolen.db");
    let refused = [
        (
            format!("VACUUM INTO '{}'", stolen.display()),
            "`VACUUM INTO` writes",
        ),
        (
            format!("ATTACH '{}' AS other", stolen.display()),
            "ATTACH of",
        ),
        (
            "PRAGMA journal_mode = DELETE".to_string(),
            "changes a setting",
        ),
        ("PRAGMA user_version = 7".to_string(), "changes a setting"),
        ("PRAGMA wal_checkpoint".to_string(), "wal_checkpoint"),
        (
            "SELECT load_extension('/tmp/evil.so')".to_string(),
            "load_extension",
        ),
        (
            "SELECT 1; DELETE FROM jobs".to_string(),
            "several statements",
        ),
        ("DELETE FROM jobs".to_string(), "DELETE from jobs"),
        (
            "INSERT INTO runners VALUES ('x', 'h', 1, 0, 0)".to_string(),
            "INSERT into runners",
        ),
        (
            "UPDATE jobs SET state = 'done'".to_string(),
            "UPDATE of jobs",
        ),
        ("CREATE TABLE t (a)".to_string(), "changes the schema"),
        ("CREATE TEMP TABLE t (a)".to_string(), "changes the schema"),
        ("DROP VIEW solutions_view".to_string(), "changes the schema"),
        ("BEGIN".to_string(), "transaction control"),
        // The command line binds no values, so a placeholder is refused before it runs.
        (
            "SELECT * FROM jobs WHERE state = $1".to_string(),
            "takes 1 value ($1), but 0 were given",
        ),
    ];
    for (sql, named) in &refused {
        TestCommand::query(&db, sql).expect_failure(2, &["query refused", named]);
    }
    assert!(!stolen.exists());
    assert_eq!(folder_state(dir.path()), before, "the folder changed");
    // Reading pragmas and table-valued pragma functions still work.
    let columns = TestCommand::query(&db, "PRAGMA table_info(jobs)").stdout();
    assert!(columns.contains("claim_rank"), "{columns}");
    let listed = TestCommand::query(
        &db,
        "SELECT name FROM pragma_table_info('solutions') WHERE name = 'power_w'",
    )
    .stdout();
    assert!(listed.contains("power_w"), "{listed}");
    assert!(
        TestCommand::query(&db, "PRAGMA user_version")
            .stdout()
            .contains('0')
    );
    assert_eq!(
        folder_state(dir.path()),
        before,
        "a read changed the folder"
    );
}

#[test]
fn a_long_query_is_cancelled_at_its_time_limit() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = write_sweep(dir.path(), FAST_SWEEP);
    let db = dir.path().join("slow.db");
    wingbeat_ok(&[
        "sweep",
        "expand",
        sweep.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
    ]);
    let (error, after) = runtime().block_on(async {
        // One connection, so that the query after the cancelled one runs on the same.
        let store = Store::open_read_only_with(&Location::from(&db), 1)
            .await
            .unwrap();
        let forever = "WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c) SELECT COUNT(*) FROM c";
        let limits = wingbeat::store::ReadLimits { rows: 10, bytes: 1 << 20 };
        let result = store
            .read_only_query_within(forever, &[], limits, std::time::Duration::from_millis(300))
            .await;
        // The cancelled query's limit is gone: the store's own reads and another user query
        // on the same connection run.
        let status = store.status(None).await;
        let again = store
            .read_only_query("SELECT COUNT(*) FROM jobs", &[], limits)
            .await;
        store.close().await.unwrap();
        (result.unwrap_err(), status.and(again))
    });
    let fault = &error.storage().expect("a storage error").fault;
    assert_eq!(fault, &StorageFault::TimedOut { limit_ms: 300 }, "{error}");
    assert!(error.to_string().contains("its limit of 0.3 s"), "{error}");
    let ((_, rows), cut) = after.expect("the connection works after the cancel");
    assert_eq!((rows[0][0].as_i64(), cut), (Some(64), None));
}

/// A copy of a real database with 40 KB of random bytes written into it at 200 KB (the pages
/// of its jobs), as the issue found: the file SQLite's checks reject.
fn damaged_copy(dir: &Path) -> PathBuf {
    let sweep = write_sweep(
        dir,
        FAST_SWEEP
            .replace("[6, 14]", "[6, 8, 10, 12, 14, 16, 18, 20, 22, 24]")
            .as_str(),
    );
    let db = dir.join("whole.db");
    sweep_run(&sweep, &db);
    let bad = dir.join("damaged.db");
    std::fs::copy(&db, &bad).unwrap();
    let length = std::fs::metadata(&bad).unwrap().len();
    let at = (200 * 1024).min(length / 2);
    let mut noise = crate::util::uniform_sequence(7);
    let bytes: Vec<u8> = (0..40 * 1024).map(|_| (noise() * 256.0) as u8).collect();
    use std::io::{Seek, SeekFrom, Write};
    let mut file = std::fs::OpenOptions::new().write(true).open(&bad).unwrap();
    file.seek(SeekFrom::Start(at)).unwrap();
    file.write_all(&bytes).unwrap();
    bad
}

#[test]
fn a_damaged_file_is_found_by_db_check_status_and_serve_and_no_command_writes_it() {
    let dir = tempfile::tempdir().unwrap();
    let bad = damaged_copy(dir.path());
    let before = std::fs::read(&bad).unwrap();
    let bad_text = bad.to_str().unwrap();
    // db check finds it and fails.
    let out = TestCommand::new(&["db", "check", "--db", bad_text]).output();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("the file is damaged"), "{text}");
    // query says it is damaged rather than printing a number.
    TestCommand::query(&bad, "SELECT COUNT(*) FROM solutions")
        .expect_failure(2, &["damaged", "wingbeat db check"]);
    // sweep run refuses to write into it, and expands nothing.
    let smoke = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/smoke.toml");
    let refusal = TestCommand::new(&["sweep", "run", smoke.to_str().unwrap(), "--db", bad_text])
        .expect_failure(
            2,
            &[
                "damaged",
                "nothing writes to a damaged file",
                &format!("wingbeat db check --db {bad_text}"),
                &format!("wingbeat db pull --from {bad_text} --into RESCUED.db"),
            ],
        );
    assert!(
        !refusal.contains("the database`"),
        "a real path, no placeholder: {refusal}"
    );
    TestCommand::new(&["worker", "--db", bad_text]).expect_failure(2, &["damaged"]);
    // status and serve say that it is damaged instead of showing its tallies.
    TestCommand::new(&["sweep", "status", "--db", bad_text])
        .expect_failure(2, &["damaged", "wingbeat db check"]);
    TestCommand::new(&["serve", "--port", "0", "--db", bad_text])
        .expect_failure(2, &["damaged", "wingbeat db check"]);
    assert_eq!(
        std::fs::read(&bad).unwrap(),
        before,
        "the damaged file changed"
    );
    // A whole file passes.
    let whole = dir.path().join("whole.db");
    let text = TestCommand::new(&["db", "check", "--db", whole.to_str().unwrap()]).stdout();
    assert!(
        text.contains("integrity check: ok") && text.contains("nothing is wrong"),
        "{text}"
    );
}

/// A copy of the whole database of [`damaged_copy`] with `pages` leaf pages of `table`
/// (found by SQLite's `dbstat`) overwritten with noise: damage that only that table takes.
fn with_damaged_table(dir: &Path, table: &str, pages: usize) -> PathBuf {
    let whole = dir.join("whole.db");
    let leaves: Vec<i64> = crate::util::query_json(
        &whole,
        &format!(
            "SELECT pageno FROM dbstat WHERE name = '{table}' AND pagetype = 'leaf' ORDER BY pageno"
        ),
    )
    .iter()
    .map(|row| row["pageno"].as_i64().unwrap())
    .collect();
    assert!(
        leaves.len() > pages + 2,
        "{table} has {} leaf pages",
        leaves.len()
    );
    let bad = dir.join(format!("damaged-{table}.db"));
    std::fs::copy(&whole, &bad).unwrap();
    let mut noise = crate::util::uniform_sequence(11);
    use std::io::{Seek, SeekFrom, Write};
    let mut file = std::fs::OpenOptions::new().write(true).open(&bad).unwrap();
    // Pages from the middle of the table, so that rows on both sides survive.
    for &page in leaves.iter().skip(leaves.len() / 3).take(pages) {
        let bytes: Vec<u8> = (0..4096).map(|_| (noise() * 256.0) as u8).collect();
        file.seek(SeekFrom::Start((page as u64 - 1) * 4096))
            .unwrap();
        file.write_all(&bytes).unwrap();
    }
    bad
}

#[test]
fn db_pull_rescues_every_row_a_damaged_file_can_still_give() {
    let dir = tempfile::tempdir().unwrap();
    damaged_copy(dir.path());
    let whole = dir.path().join("whole.db");
    for table in ["jobs", "solutions"] {
        rescue_from(
            dir.path(),
            &whole,
            &with_damaged_table(dir.path(), table, 2),
            table,
        );
    }
}

/// `db pull` of the damaged file `bad` (a copy of `whole` whose `table` took the damage):
/// a whole, resumable copy with every row that could be read, which a run finishes to the
/// whole file's results.
fn rescue_from(dir: &Path, whole: &Path, bad: &Path, table: &str) {
    let rescued = dir.join(format!("rescued-{table}.db"));
    let mut pull = TestCommand::new(&["db", "pull", "--from"])
        .arg(bad)
        .arg("--into")
        .arg(&rescued);
    let out = pull.output();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{}", pull.describe(&out));
    assert!(
        stdout.contains("is damaged: every row that could be read is in"),
        "{}",
        pull.describe(&out)
    );
    // The copy is whole and a resumable sweep.
    TestCommand::new(&["db", "check", "--db", rescued.to_str().unwrap()]).stdout();
    // Every solution it holds is the whole file's, to the bit, where it was read.
    let solutions = |db: &Path| -> std::collections::BTreeSet<String> {
        crate::util::query_json(
            db,
            "SELECT speed_mps, start_index, power_w, frequency_hz, elevation_amplitude_deg FROM solutions_view",
        )
        .into_iter()
        .map(|row| serde_json::Value::Object(row).to_string())
        .collect()
    };
    let (from_whole, from_rescue) = (solutions(whole), solutions(&rescued));
    assert!(
        from_rescue.is_subset(&from_whole),
        "nothing invented: {:?}",
        from_rescue.difference(&from_whole).collect::<Vec<_>>()
    );
    let all = count(whole, "SELECT COUNT(*) FROM solutions");
    let copied = count(&rescued, "SELECT COUNT(*) FROM solutions");
    if table == "jobs" {
        // The jobs took the damage: every solution is still readable, and each is placed.
        assert_eq!(copied, all, "{stdout}");
    } else {
        assert!(copied > 0 && copied < all, "{copied} of {all}: {stdout}");
    }
    let said: Vec<&str> = stdout.lines().filter(|l| l.starts_with("  - ")).collect();
    assert!(
        said.iter()
            .any(|l| l.contains(&format!("{table}: ")) && l.contains("lost: ids")),
        "the damaged table says what it lost: {stdout}"
    );
    // Running the same sweep on the copy finishes it with the whole file's results.
    let sweep = dir.join("fast.toml");
    sweep_run(&sweep, &rescued);
    assert_complete_and_unique(&rescued);
    assert_eq!(results(&rescued), results(whole), "{stdout}");
}

#[test]
fn a_value_changed_behind_the_stores_back_is_found_by_db_check() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = write_sweep(dir.path(), FAST_SWEEP);
    let db = dir.path().join("flipped.db");
    sweep_run(&sweep, &db);
    TestCommand::new(&["db", "check", "--db", db.to_str().unwrap()]).stdout();
    let (elevation, power) = runtime().block_on(async {
        let pool = sqlx::SqlitePool::connect(&format!("sqlite://{}", db.display()))
            .await
            .unwrap();
        // A degree of elevation on one run; and the global power of a condition, in the row
        // and in the table that holds it alone.
        let elevation: i64 = sqlx::query_scalar(
            "UPDATE solutions SET elevation_amplitude_deg = elevation_amplitude_deg + 16 \
             WHERE id = (SELECT MIN(id) FROM solutions) RETURNING id",
        )
        .fetch_one(&pool)
        .await
        .unwrap();
        let power: i64 = sqlx::query_scalar(
            "UPDATE solutions SET power_w = power_w * 0.99 \
             WHERE id = (SELECT MAX(id) FROM solutions) RETURNING id",
        )
        .fetch_one(&pool)
        .await
        .unwrap();
        pool.close().await;
        (elevation, power)
    });
    let out = TestCommand::new(&["db", "check", "--db", db.to_str().unwrap()]).output();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(
        text.contains(&format!(
            "2 solutions hold values that differ from their checksum, changed after they were stored: solution_id {elevation}, {power}"
        )),
        "{text}"
    );
    // A copy keeps the checksum it was stored with, so the change is found there too.
    let copy = dir.path().join("copy.db");
    TestCommand::new(&["db", "pull", "--from", db.to_str().unwrap(), "--into"])
        .arg(&copy)
        .stdout();
    let out = TestCommand::new(&["db", "check", "--db", copy.to_str().unwrap()]).output();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("2 solutions hold values that differ"));
}

#[test]
fn db_check_reports_each_broken_invariant_of_a_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = write_sweep(dir.path(), FAST_SWEEP);
    let db = dir.path().join("i.db");
    sweep_run(&sweep, &db);
    // Break the store's invariants behind its back, as a bug or a hand edit could.
    runtime().block_on(async {
        let pool = sqlx::SqlitePool::connect(&format!("sqlite://{}", db.display()))
            .await
            .unwrap();
        for sql in [
            "UPDATE jobs SET state = 'pending' WHERE id = (SELECT MIN(job_id) FROM solutions)",
            "DELETE FROM solutions WHERE id = (SELECT MAX(id) FROM solutions)",
            "UPDATE jobs SET state = 'running', runner_id = 'nobody:1:0' WHERE id = (SELECT MAX(id) FROM jobs WHERE state = 'done')",
            "UPDATE sweeps SET definition_json = definition_json || ' '",
        ] {
            sqlx::query(sql).execute(&pool).await.unwrap();
        }
        pool.close().await;
    });
    let out = TestCommand::new(&["db", "check", "--db", db.to_str().unwrap()]).output();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    for finding in [
        "integrity check: ok",
        "jobs that are not done have a solution",
        "done jobs have no solution",
        "tallies disagree",
        "running jobs name no registered runner",
        "does not match its hash",
    ] {
        assert!(text.contains(finding), "lacks `{finding}`:\n{text}");
    }
}

/// Whether this process may mount a small file system (root, with the privilege to mount), or
/// says why not and skips; under `CI=true` it must be able to.
fn may_mount() -> bool {
    let ok = Command::new("unshare")
        .args(["-m", "sh", "-c", "mount -t tmpfs -o size=64k tmpfs /mnt"])
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "CI=true but a small file system cannot be mounted for the storage-fault tests"
        );
        eprintln!("cannot mount a tmpfs here (needs root): skipping the real-fault test");
    }
    ok
}

/// A tmpfs of `size` mounted at a fresh folder (unmounted when dropped).
struct SmallFileSystem {
    dir: tempfile::TempDir,
}

impl SmallFileSystem {
    fn mount(size: &str) -> Self {
        let dir = tempfile::tempdir().unwrap();
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir.path())
            .status()
            .unwrap();
        assert!(ok.success(), "mount tmpfs");
        Self { dir }
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    fn remount_read_only(&self) {
        let ok = Command::new("mount")
            .args(["-o", "remount,ro"])
            .arg(self.path())
            .status()
            .unwrap();
        assert!(ok.success(), "remount read-only");
    }
}

impl Drop for SmallFileSystem {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(self.dir.path()).status();
    }
}

/// Many quick conditions, one start each: a sweep whose commits grow the file steadily.
const MANY_CONDITIONS: &str = r#"name = "many"
description = "many quick conditions"
[grid]
speed_mps = { from = 8, to = 20, step = 0.01 }
climb_deg = 0
[problem]
levels = 1
[model]
time_steps = 16
strips = 4
[solver]
restarts = 0
"#;

#[test]
fn a_full_disk_stops_the_run_with_what_was_kept_and_the_rerun_finishes_it() {
    if !may_mount() {
        return;
    }
    let disk = SmallFileSystem::mount("16m");
    let sweep = write_sweep(disk.path(), MANY_CONDITIONS);
    let db = disk.path().join("sweep.db");
    let db_text = db.to_str().unwrap();
    wingbeat_ok(&["sweep", "expand", sweep.to_str().unwrap(), "--db", db_text]);
    // Leave about 256 KB: room for some commits, not for all 1201.
    let free = {
        // Free space in KB, by `df`.
        let out = Command::new("df")
            .args(["-k", "--output=avail"])
            .arg(disk.path())
            .output()
            .unwrap();
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .nth(1)
            .unwrap()
            .trim()
            .parse::<u64>()
            .unwrap()
    };
    let filler = disk.path().join("filler");
    std::fs::write(
        &filler,
        vec![0u8; ((free.saturating_sub(256)) * 1024) as usize],
    )
    .unwrap();
    let stderr = TestCommand::new(&[
        "sweep",
        "run",
        sweep.to_str().unwrap(),
        "--db",
        db_text,
        "--batch",
        "4",
    ])
    .expect_failure(
        2,
        &[
            "the disk is full",
            "nothing committed is lost",
            "free space, then run the same command again to resume",
        ],
    );
    let error: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(error.len(), 1, "one sentence: {stderr}");
    assert_eq!(error[0].matches("full").count(), 1, "said once: {stderr}");
    // Either the file alone holds every committed row, or the message says that its log
    // holds some and must be kept with it.
    let log = disk.path().join("sweep.db-wal");
    let log_left = std::fs::metadata(&log).is_ok_and(|m| m.len() > 0);
    let alone = tempfile::tempdir().unwrap();
    std::fs::copy(&db, alone.path().join("sweep.db")).unwrap();
    let in_file_alone = count(
        &alone.path().join("sweep.db"),
        "SELECT COUNT(*) FROM jobs WHERE state IN ('done', 'failed')",
    );
    let kept = count(
        &db,
        "SELECT COUNT(*) FROM jobs WHERE state IN ('done', 'failed')",
    );
    // The sentence says how many this run had committed: what the file holds.
    assert!(kept > 0, "some commits before the disk filled: {stderr}");
    assert!(
        error[0].contains(&format!("the {kept} jobs this run committed")),
        "{stderr}"
    );
    if log_left {
        assert!(
            error[0].contains("sweep.db-wal beside the file: keep the two together"),
            "the log holds committed work, and the message says so: {stderr}"
        );
    } else {
        assert_eq!(
            in_file_alone, kept,
            "the file alone holds every committed row"
        );
    }
    std::fs::remove_file(&filler).unwrap();
    sweep_run(&sweep, &db);
    assert_complete_and_unique(&db);
    assert_eq!(count(&db, "SELECT COUNT(*) FROM jobs"), 1201);
    assert!(
        kept < 1201,
        "the disk filled before the end ({kept} committed)"
    );
}

#[test]
fn a_read_only_file_system_is_named_and_nothing_is_written() {
    if !may_mount() {
        return;
    }
    let disk = SmallFileSystem::mount("8m");
    let sweep = write_sweep(disk.path(), FAST_SWEEP);
    let db = disk.path().join("ro.db");
    let db_text = db.to_str().unwrap();
    wingbeat_ok(&["sweep", "expand", sweep.to_str().unwrap(), "--db", db_text]);
    let before = std::fs::read(&db).unwrap();
    disk.remount_read_only();
    let stderr = TestCommand::new(&["sweep", "run", sweep.to_str().unwrap(), "--db", db_text])
        .expect_failure(
            2,
            &[
                "mounted read-only",
                "nothing was written",
                "copy it somewhere writable",
            ],
        );
    assert_eq!(stderr.trim().lines().count(), 1, "one sentence: {stderr}");
    // Reading still works.
    assert_eq!(count(&db, "SELECT COUNT(*) FROM jobs"), 64);
    assert_eq!(std::fs::read(&db).unwrap(), before);
    // The library tells the kinds apart without reading messages.
    assert_eq!(
        fault_of_opening(&db),
        Some(StorageFault::ReadOnly(
            wingbeat::store::ReadOnlyPart::FileSystem
        ))
    );
}

/// The kind of storage failure that opening `db` for writing gives (it must fail): the library
/// tells the kinds apart without reading messages.
fn fault_of_opening(db: &Path) -> Option<StorageFault> {
    let error = runtime()
        .block_on(Store::open(&Location::from(db)))
        .unwrap_err();
    error.storage().map(|s| s.fault.clone())
}

#[test]
fn a_damaged_copy_is_a_typed_malformed_error() {
    let dir = tempfile::tempdir().unwrap();
    let bad = damaged_copy(dir.path());
    assert_eq!(fault_of_opening(&bad), Some(StorageFault::Malformed));
}

#[test]
fn a_condition_marked_infeasible_is_revived_by_a_start_that_converges() {
    use wingbeat::optimise::{BoundCrossing, Infeasibility, RunResult, Variable};
    use wingbeat::store::{ExpansionPlan, JobOutcome, PlannedCondition, StartSet};
    let dir = tempfile::tempdir().unwrap();
    let db = Location::from(&dir.path().join("revive.db"));
    let spec = wingbeat::optimise::ProblemSpec {
        levels: 2,
        ..Default::default()
    };
    let plan = ExpansionPlan::listed(
        "revive".to_string(),
        "{}".to_string(),
        vec![PlannedCondition {
            speed_mps: 1.0,
            climb_deg: -60.0,
            parameters: Default::default(),
            start_set: 0,
            alias_climbs_deg: Vec::new(),
            continuation_level: None,
        }],
        vec![StartSet::new(
            (0..32)
                .map(|i| wingbeat::optimise::paper_five(spec.start_point(i)))
                .collect(),
        )],
    );
    let outcome = |job: &wingbeat::store::ClaimedJob, converged: bool| {
        let mut run = RunResult::panicked(&spec, job.start_index, String::new());
        run.converged = converged;
        if converged {
            run.reason = wingbeat::optimise::RunReason::Converged;
            run.power_w = 10.0;
            run.variables = spec.start_point(job.start_index);
            run.residual_n = [0.0; 2];
            run.min_hand_clearance_m = 0.0;
        } else {
            run.reason = wingbeat::optimise::RunReason::SolverError;
            run.infeasibility = Some(Infeasibility {
                crossings: vec![BoundCrossing {
                    variable: Variable::StrokePlane,
                    upper: false,
                    bound: -90.0,
                }],
                least_residual_n: [1.0, 1.0],
            });
        }
        JobOutcome {
            job_id: job.job_id,
            condition_id: job.condition_id,
            run,
            wall_time_s: 0.1,
            skipped: false,
        }
    };
    runtime().block_on(async {
        let store = Store::open(&db).await.unwrap();
        let sweep = store.expand(&plan, false).await.unwrap().sweep;
        store.register_runner("r", "h", 1).await.unwrap();
        let held = store.claim(sweep.id, "r", 4).await.unwrap();
        // Three certified failures (a sixteenth of 32, and at least three): a suspect.
        let failures: Vec<_> = held[..3].iter().map(|j| outcome(j, false)).collect();
        let committed = store.commit("r", &failures).await.unwrap();
        assert_eq!(committed.suspects.len(), 1);
        let condition = committed.suspects[0].0;
        // The probe found nothing: marked, and the pending jobs skipped.
        assert_eq!(
            store.mark_infeasible(condition, "test").await.unwrap(),
            Some(28)
        );
        assert!(store.claim(sweep.id, "r", 4).await.unwrap().is_empty());
        // The job still running converges after all: the condition is feasible again.
        let committed = store.commit("r", &[outcome(&held[3], true)]).await.unwrap();
        assert_eq!(committed.revived, vec![condition]);
        assert_eq!(store.claim(sweep.id, "r", 64).await.unwrap().len(), 28);
        let status = store.status(Some("revive")).await.unwrap().remove(0);
        assert_eq!((status.done, status.failed, status.skipped), (1, 3, 0));
        assert_eq!(status.running, 28);
        assert_eq!(status.conditions_infeasible, 0);
        store.close().await.unwrap();
    });
}

#[test]
fn a_missing_folder_is_named_as_missing_not_as_read_only() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = write_sweep(dir.path(), FAST_SWEEP);
    let db = dir.path().join("no-such-folder").join("sweep.db");
    let stderr = TestCommand::new(&[
        "sweep",
        "run",
        sweep.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
    ])
    .expect_failure(2, &["no-such-folder does not exist", "nothing was written"]);
    assert!(!stderr.contains("read-only"), "{stderr}");
    assert!(!dir.path().join("no-such-folder").exists());
    assert_eq!(fault_of_opening(&db), Some(StorageFault::FolderMissing));
}
