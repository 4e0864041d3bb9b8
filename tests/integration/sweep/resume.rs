//! Interrupted sweeps (SIGKILL, SIGINT, SIGTERM, SIGHUP, a closed output, a runner killed
//! beside another, an expansion stopped part-way) resume to the results of an uninterrupted run, with
//! nothing committed lost and nothing duplicated.

use crate::util::{
    TestCommand, assert_complete_and_unique, count, results, runtime, sweep_run, write_sweep,
};
use std::path::Path;
use std::process::{Child, Command, Output};
use std::sync::OnceLock;
use std::time::{Duration, Instant};
use wingbeat::store::Store;

/// Waits until at least `n` jobs are committed (done or failed), or the runner has ended.
fn wait_for_commits(db: &Path, n: i64, child: &mut Child) {
    let begin = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return;
        }
        if db.exists() {
            let committed = runtime().block_on(async {
                let Ok(store) = Store::open_read_only(&db.into()).await else {
                    return 0;
                };
                match store
                    .query_rows("SELECT COUNT(*) FROM jobs WHERE state IN ('done', 'failed')")
                    .await
                {
                    Ok((_, rows)) => rows[0][0].as_i64().unwrap_or(0),
                    Err(_) => 0,
                }
            });
            if committed >= n {
                return;
            }
        }
        assert!(
            begin.elapsed() < Duration::from_secs(60),
            "no commits after 60 s"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The fast sweep at eight speeds (256 jobs): long enough that an interruption after 8 commits
/// lands part-way through.
const LONG_SWEEP: &str = r#"name = "long"
description = "test sweep"
[grid]
speed_mps = [6, 8, 10, 12, 14, 16, 18, 20]
climb_deg = 0
[problem]
levels = 2
[model]
time_steps = 200
strips = 16
"#;

/// The results of one uninterrupted run of the long sweep (computed once per test binary).
fn long_reference() -> &'static Vec<String> {
    static REFERENCE: OnceLock<Vec<String>> = OnceLock::new();
    REFERENCE.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let sweep = write_sweep(dir.path(), LONG_SWEEP);
        let db = dir.path().join("reference.db");
        sweep_run(&sweep, &db);
        let r = results(&db);
        assert_eq!(r.len(), 256);
        r
    })
}

/// Runs the long sweep, interrupts it with `interrupt` once 8 jobs are committed, checks with
/// `after_stop` what the stop left (given whether the run was still going), resumes with the
/// same command, and checks that the results equal those of an uninterrupted run, with no job
/// lost or duplicated. Wherever the interruption lands, even after the end, those hold.
fn interrupt_then_resume(
    db_name: &str,
    interrupt: impl FnOnce(Child) -> Output,
    after_stop: impl FnOnce(&Path, &str, &Output, bool),
) {
    let dir = tempfile::tempdir().unwrap();
    let sweep = write_sweep(dir.path(), LONG_SWEEP);
    let db = dir.path().join(db_name);
    let args = [
        "sweep",
        "run",
        sweep.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
        "--batch",
        "4",
    ];
    let mut command = TestCommand::new(&args);
    let mut child = command.spawn();
    wait_for_commits(&db, 8, &mut child);
    let stopped = interrupt(child);
    let partial = count(
        &db,
        "SELECT COUNT(*) FROM jobs WHERE state IN ('done', 'failed')",
    );
    // What was committed stays committed: at least the 8 seen before the interruption.
    assert!((8..=256).contains(&partial), "{partial} committed");
    after_stop(&db, &command.describe(&stopped), &stopped, partial < 256);
    TestCommand::new(&args).expect_success();
    assert_complete_and_unique(&db);
    assert_eq!(&results(&db), long_reference());
}

#[test]
fn a_sweep_killed_with_sigkill_resumes_to_the_same_results() {
    interrupt_then_resume(
        "killed.db",
        |mut child| {
            child.kill().unwrap(); // SIGKILL
            child.wait_with_output().unwrap()
        },
        |_, _, _, _| {},
    );
}

/// What every clean stop leaves: the status of its signal and a message of what was kept (when
/// it stopped part-way), nothing running, no runner registered, and the one file whole: no
/// log beside it, and a copy of it alone holds every committed job.
fn assert_clean_stop(db: &Path, described: &str, out: &Output, part_way: bool, status: i32) {
    if part_way {
        assert_eq!(out.status.code(), Some(status), "{described}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains("every job finished so far is committed")
                && stderr.contains("the sweep is unfinished: run `wingbeat sweep run"),
            "{described}"
        );
    }
    assert_eq!(
        count(db, "SELECT COUNT(*) FROM jobs WHERE state = 'running'"),
        0
    );
    assert_eq!(count(db, "SELECT COUNT(*) FROM runners"), 0);
    for suffix in ["-wal", "-shm"] {
        let side = format!("{}{suffix}", db.display());
        assert!(!Path::new(&side).exists(), "{side} left: {described}");
    }
    let copy_dir = tempfile::tempdir().unwrap();
    let copy = copy_dir.path().join("copy.db");
    std::fs::copy(db, &copy).unwrap();
    assert_eq!(results(&copy), results(db), "{described}");
}

/// Sends `signal` to a child.
fn signal(child: &Child, signal: &str) {
    let status = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

#[test]
fn a_sweep_stopped_with_sigint_sigterm_or_sighup_commits_whole_and_resumes() {
    // Ctrl-C, what SLURM and `kill` send, and an ssh session's hang-up.
    for (name, status) in [("INT", 130), ("TERM", 143), ("HUP", 129)] {
        interrupt_then_resume(
            &format!("stopped-{name}.db"),
            |child| {
                signal(&child, name);
                child.wait_with_output().unwrap()
            },
            |db, described, out, part_way| {
                assert_clean_stop(db, described, out, part_way, status);
                if part_way {
                    let stderr = String::from_utf8_lossy(&out.stderr);
                    assert!(
                        stderr.contains(
                            ["Ctrl-C", "SIGTERM", "SIGHUP"]
                                [[130, 143, 129].iter().position(|&s| s == status).unwrap()]
                        ),
                        "the message names the signal: {described}"
                    );
                }
            },
        );
    }
}

#[test]
fn a_closed_output_stops_the_run_cleanly() {
    // `wingbeat sweep run … | head -1`: the reader of the output goes away mid-run.
    interrupt_then_resume(
        "piped.db",
        |mut child| {
            drop(child.stdout.take());
            child.wait_with_output().unwrap()
        },
        |db, described, out, part_way| assert_clean_stop(db, described, out, part_way, 141),
    );
}

#[test]
fn a_survivor_takes_back_the_jobs_of_a_runner_killed_beside_it_and_exits_0() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = write_sweep(dir.path(), LONG_SWEEP);
    let db = dir.path().join("shared.db");
    TestCommand::new(&["sweep", "expand"])
        .arg(&sweep)
        .db(&db)
        .expect_success();
    let args = [
        "sweep",
        "run",
        sweep.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
        "--workers",
        "1",
        "--batch",
        "2",
    ];
    let mut survivor_command = TestCommand::new(&args);
    let survivor = survivor_command.spawn();
    let mut victim = TestCommand::new(&args).spawn();
    wait_for_commits(&db, 16, &mut victim);
    victim.kill().unwrap(); // SIGKILL: its claimed jobs stay `running` under it
    victim.wait().unwrap();
    let out = survivor.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", survivor_command.describe(&out));
    assert_complete_and_unique(&db);
    assert_eq!(&results(&db), long_reference());
}

#[test]
fn two_first_runs_at_once_on_a_new_file_both_work() {
    for attempt in 0..3 {
        let dir = tempfile::tempdir().unwrap();
        let sweep = write_sweep(dir.path(), LONG_SWEEP);
        let db = dir.path().join("new.db");
        let args = [
            "sweep",
            "run",
            sweep.to_str().unwrap(),
            "--db",
            db.to_str().unwrap(),
            "--workers",
            "1",
        ];
        let (mut a, mut b) = (TestCommand::new(&args), TestCommand::new(&args));
        let (child_a, child_b) = (a.spawn(), b.spawn());
        let (out_a, out_b) = (
            child_a.wait_with_output().unwrap(),
            child_b.wait_with_output().unwrap(),
        );
        assert!(
            out_a.status.success(),
            "attempt {attempt}: {}",
            a.describe(&out_a)
        );
        assert!(
            out_b.status.success(),
            "attempt {attempt}: {}",
            b.describe(&out_b)
        );
        assert_complete_and_unique(&db);
        assert_eq!(&results(&db), long_reference());
    }
}

/// A grid of 3721 conditions and 904,203 jobs: its expansion takes a few seconds.
const LARGE_GRID: &str = r#"name = "large"
[grid]
speed_mps = { from = 0.5, to = 30.5, step = 0.5 }
climb_deg = { from = -60, to = 60, step = 2 }
"#;

#[test]
fn sigterm_during_an_expansion_stops_it_whole_and_the_next_run_carries_on() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = write_sweep(dir.path(), LARGE_GRID);
    let db = dir.path().join("large.db");
    let mut command = TestCommand::new(&["sweep", "expand"]).arg(&sweep).db(&db);
    let child = command.spawn();
    // Once some of its conditions are stored.
    let begin = Instant::now();
    while count_or_zero(&db, "SELECT COUNT(*) FROM conditions") == 0 {
        assert!(
            begin.elapsed() < Duration::from_secs(60),
            "no conditions after 60 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    signal(&child, "TERM");
    let out = child.wait_with_output().unwrap();
    let described = command.describe(&out);
    let stored = count(&db, "SELECT COUNT(*) FROM conditions");
    if stored < 3721 {
        assert_eq!(out.status.code(), Some(143), "{described}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("stopped by SIGTERM"),
            "{described}"
        );
        assert_eq!(
            count(&db, "SELECT COUNT(*) FROM sweeps WHERE expanded_ms IS NULL"),
            1,
            "the sweep is marked as not yet expanded"
        );
    }
    for suffix in ["-wal", "-shm"] {
        assert!(
            !Path::new(&format!("{}{suffix}", db.display())).exists(),
            "{described}"
        );
    }
    // Each stored condition has all its jobs, and the next expansion carries on.
    assert_eq!(count(&db, "SELECT COUNT(*) FROM jobs"), stored * 243);
    TestCommand::new(&["sweep", "expand"])
        .arg(&sweep)
        .db(&db)
        .expect_success();
    assert_eq!(count(&db, "SELECT COUNT(*) FROM conditions"), 3721);
    assert_eq!(count(&db, "SELECT COUNT(*) FROM jobs"), 3721 * 243);
}

/// [`count`], or 0 while the file or its tables are not there yet.
fn count_or_zero(db: &Path, sql: &str) -> i64 {
    if !db.exists() {
        return 0;
    }
    runtime().block_on(async {
        let Ok(store) = Store::open_read_only(&db.into()).await else {
            return 0;
        };
        let n = match store.query_rows(sql).await {
            Ok((_, rows)) => rows[0][0].as_i64().unwrap_or(0),
            Err(_) => 0,
        };
        store.close().await.ok();
        n
    })
}
