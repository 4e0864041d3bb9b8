//! The sweep runner end to end: expansion into SQLite, the views, interruption by SIGKILL and
//! SIGINT with resume, two runners on one database, retry, and bad input that changes nothing.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};
use wingbeat::store::Store;
use wingbeat::sweep::SweepDefinition;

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

use crate::util::{wingbeat, wingbeat_ok};

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_wingbeat"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn wingbeat")
}

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
}

pub fn write_sweep(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("fast.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Every job's end as text, sorted: converged runs with their numbers to the bit, failed ones
/// with their reason. Equal fingerprints mean equal results.
fn results(db: &Path) -> Vec<String> {
    results_at(&db.into())
}

/// [`results`] of any database.
pub fn results_at(db: &wingbeat::store::Location) -> Vec<String> {
    runtime().block_on(async {
        let store = Store::open_read_only(db).await.unwrap();
        let (_, rows) = store
            .query_rows(
                "SELECT c.speed_mps, j.start_index, j.state, COALESCE(j.last_error, ''), \
                 s.power_w, s.frequency_hz, s.elevation_amplitude_deg, s.pronation_amplitude_deg, s.stroke_plane_deg, s.extension_amplitude, \
                 s.flight_power_w, s.induced_power_w, s.profile_power_w, s.aerodynamic_work_w, s.energy_deficit_w \
                 FROM jobs j JOIN conditions c ON c.id = j.condition_id LEFT JOIN solutions s ON s.job_id = j.id \
                 ORDER BY c.speed_mps, j.start_index",
            )
            .await
            .unwrap();
        rows.iter().map(|r| r.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(",")).collect()
    })
}

fn count(db: &Path, sql: &'static str) -> i64 {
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
        wingbeat_ok(&[
            "sweep",
            "run",
            sweep.to_str().unwrap(),
            "--db",
            db.to_str().unwrap(),
        ]);
        let r = results(&db);
        assert_eq!(r.len(), 64);
        r
    })
}

fn assert_complete_and_unique(db: &Path) {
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

#[test]
fn expansion_is_idempotent_and_counts_match_the_definition() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("w.db");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps");
    runtime().block_on(async {
        let store = Store::open(&(&db).into()).await.unwrap();
        for file in ["smoke.toml", "climb.toml", "cruise-control-e025.toml"] {
            let definition = SweepDefinition::load(&root.join(file)).unwrap();
            let first = store.expand(&definition.plan(), false).await.unwrap();
            let again = store.expand(&definition.plan(), false).await.unwrap();
            assert!(first.created && !again.created);
            assert_eq!(first.sweep.id, again.sweep.id);
            let status = store.status(Some(&definition.name)).await.unwrap();
            assert_eq!(status[0].pending as usize, definition.job_count(), "{file}");
            assert_eq!(
                status[0].conditions as usize,
                definition.conditions().len(),
                "{file}"
            );
        }
    });
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs"),
        96 + 25 * 243 + 61 * 81
    );
}

#[test]
fn smoke_sweep_end_to_end_with_one_global_solution_per_condition() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("smoke.db");
    let smoke = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/smoke.toml");
    let out = wingbeat_ok(&[
        "sweep",
        "run",
        smoke.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
    ]);
    assert_complete_and_unique(&db);
    assert_eq!(count(&db, "SELECT COUNT(*) FROM jobs"), 96);
    // The first run shows the answer: every start converged, and one global row per condition
    // (hover at 45.56 W, 16 m/s at 3.69 W).
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("96 converged and 0 failed"), "{text}");
    let answer = text
        .split("Global solution of each condition")
        .nth(1)
        .unwrap_or_else(|| panic!("no answer in: {text}"));
    let rows: Vec<&str> = answer
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with(|c: char| c.is_ascii_digit()))
        .collect();
    assert_eq!(rows.len(), 3, "{answer}");
    // The paper's point power is below the energy floor at every one of them, and says so.
    assert!(
        answer.contains("Power below the energy floor at 0 m/s")
            && answer.contains("16 m/s, climb 0 deg by 2.60 W"),
        "{answer}"
    );
    assert!(
        rows[0].starts_with("0.0 ") && rows[0].contains("45.561"),
        "{answer}"
    );
    assert!(
        rows[2].starts_with("16.0 ") && rows[2].contains("3.689"),
        "{answer}"
    );
    assert_eq!(count(&db, "SELECT COUNT(*) FROM global_solutions"), 3);
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(DISTINCT condition_index) FROM global_solutions"
        ),
        3
    );
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM solutions_view"),
        count(&db, "SELECT COUNT(*) FROM solutions")
    );
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(*) FROM near_global_solutions WHERE class = 'local'"
        ),
        0
    );
    // The global run is the cheapest of its condition, and near-global runs are within 5%.
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(*) FROM solutions_view v WHERE v.power_w < (SELECT g.power_w FROM global_solutions g WHERE g.condition_index = v.condition_index)"
        ),
        0
    );
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(*) FROM solutions_view v WHERE v.class = 'near_global' AND v.power_w > 1.05 * (SELECT g.power_w FROM global_solutions g WHERE g.condition_index = v.condition_index)"
        ),
        0
    );
    // Hover's global solution is the extended-upstroke mode found by `solve`.
    let hover = wingbeat(&[
        "query",
        "SELECT power_w, extension_amplitude FROM global_solutions WHERE speed_mps = 0",
        "--db",
        db.to_str().unwrap(),
        "--json",
    ]);
    let json: serde_json::Value = serde_json::from_slice(&hover.stdout).unwrap();
    assert!((json[0]["power_w"].as_f64().unwrap() - 45.56).abs() < 0.05);
    // Export and status.
    let csv = dir.path().join("smoke.csv");
    wingbeat_ok(&[
        "export",
        "smoke",
        "--csv",
        csv.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with(
        "solution_id,sweep,condition_index,speed_mps,climb_deg,vertical_speed_mps,start_index,frequency_hz"
    ));
    assert_eq!(
        text.lines().count() as i64,
        1 + count(&db, "SELECT COUNT(*) FROM solutions")
    );
    let status = String::from_utf8(
        wingbeat(&["sweep", "status", "smoke", "--db", db.to_str().unwrap()]).stdout,
    )
    .unwrap();
    assert!(
        status.contains("smoke") && status.contains("3/3"),
        "{status}"
    );
    // Running again finds it done: nothing is redone.
    let again = String::from_utf8(
        wingbeat(&[
            "sweep",
            "run",
            smoke.to_str().unwrap(),
            "--db",
            db.to_str().unwrap(),
        ])
        .stdout,
    )
    .unwrap();
    assert!(
        again.contains("committed 0 converged and 0 failed"),
        "{again}"
    );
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
        wingbeat_ok(&[
            "sweep",
            "run",
            sweep.to_str().unwrap(),
            "--db",
            db.to_str().unwrap(),
        ]);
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
    after_stop: impl FnOnce(&Path, &Output, bool),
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
    let mut child = spawn(&args);
    wait_for_commits(&db, 8, &mut child);
    let stopped = interrupt(child);
    let partial = count(
        &db,
        "SELECT COUNT(*) FROM jobs WHERE state IN ('done', 'failed')",
    );
    // What was committed stays committed: at least the 8 seen before the interruption.
    assert!((8..=256).contains(&partial), "{partial} committed");
    after_stop(&db, &stopped, partial < 256);
    let out = wingbeat(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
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
        |_, _, _| {},
    );
}

#[test]
fn a_sweep_stopped_with_sigint_commits_and_resumes() {
    interrupt_then_resume(
        "stopped.db",
        |child| {
            let status = Command::new("kill")
                .args(["-INT", &child.id().to_string()])
                .status()
                .unwrap();
            assert!(status.success());
            child.wait_with_output().unwrap()
        },
        |db, out, part_way| {
            let err = String::from_utf8_lossy(&out.stderr);
            // Stopped part-way, the run says so and how to resume (a run that had already
            // ended had nothing to stop).
            if part_way {
                assert_eq!(out.status.code(), Some(130), "{err}");
                assert!(err.contains("to resume, run"), "{err}");
            }
            // A clean stop leaves nothing running and no runner registered.
            assert_eq!(
                count(db, "SELECT COUNT(*) FROM jobs WHERE state = 'running'"),
                0
            );
            assert_eq!(count(db, "SELECT COUNT(*) FROM runners"), 0);
        },
    );
}

#[test]
fn two_runners_on_one_database_cooperate() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = write_sweep(dir.path(), FAST_SWEEP);
    let db = dir.path().join("shared.db");
    // Expand first (without solving), so that both runners meet an expanded sweep.
    wingbeat_ok(&[
        "sweep",
        "expand",
        sweep.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
    ]);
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
    let a = spawn(&args);
    let b = spawn(&args);
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    assert!(b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));
    // However the two interleaved, together they did all of the work, each job once (that
    // claims exclude each other is shown step by step in
    // `claims_of_two_runners_are_disjoint_and_a_job_commits_only_under_its_holder`).
    let committed = |out: &Output| -> i64 {
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let at = text
            .find("this run committed ")
            .unwrap_or_else(|| panic!("no summary line in: {text}"));
        let words: Vec<&str> = text[at..].split_whitespace().collect();
        // "this run committed N converged and M failed jobs"
        words[3].parse::<i64>().unwrap() + words[6].parse::<i64>().unwrap()
    };
    let (by_a, by_b) = (committed(&a), committed(&b));
    assert_eq!(
        by_a + by_b,
        64,
        "runner a committed {by_a}, runner b {by_b}"
    );
    assert_complete_and_unique(&db);
    assert_eq!(&results(&db), reference());
    // Every job was attempted exactly once: none ran twice at once.
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE attempts <> 1"),
        0
    );
}

#[test]
fn claims_of_two_runners_are_disjoint_and_a_job_commits_only_under_its_holder() {
    // The claim protocol step by step, with no scheduling involved: runner a claims, then
    // runner b; b's claim skips a's jobs; a commit of a job one does not hold writes nothing.
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("claims.db");
    let definition = SweepDefinition::parse(FAST_SWEEP, "fast.toml", dir.path()).unwrap();
    runtime().block_on(async {
        let store = Store::open(&db.as_path().into()).await.unwrap();
        let sweep = store.expand(&definition.plan(), false).await.unwrap().sweep;
        for runner in ["a", "b"] {
            store.register_runner(runner, "test", 0).await.unwrap();
        }
        let by_a = store.claim(sweep.id, "a", 10).await.unwrap();
        let by_b = store.claim(sweep.id, "b", 10).await.unwrap();
        assert_eq!((by_a.len(), by_b.len()), (10, 10));
        let ids = |jobs: &[wingbeat::store::ClaimedJob]| -> Vec<i64> {
            jobs.iter().map(|j| j.job_id).collect()
        };
        assert!(
            ids(&by_a).iter().all(|id| !ids(&by_b).contains(id)),
            "a's {:?} and b's {:?} overlap",
            ids(&by_a),
            ids(&by_b)
        );
        let outcome = |job: &wingbeat::store::ClaimedJob| wingbeat::store::JobOutcome {
            job_id: job.job_id,
            condition_id: job.condition_id,
            run: wingbeat::optimise::RunResult::panicked(
                &definition.problem,
                job.start_index,
                "not solved".to_string(),
            ),
            wall_time_s: 0.0,
        };
        let a_outcomes: Vec<_> = by_a.iter().map(outcome).collect();
        // b cannot commit a's jobs; a can, once.
        assert_eq!(store.commit("b", &a_outcomes).await.unwrap(), 0);
        assert_eq!(store.commit("a", &a_outcomes).await.unwrap(), 10);
        assert_eq!(store.commit("a", &a_outcomes).await.unwrap(), 0);
        // The next claim takes neither runner's jobs.
        let next = store.claim(sweep.id, "a", 64).await.unwrap();
        assert_eq!(next.len(), 64 - 20);
        assert!(
            ids(&next)
                .iter()
                .all(|id| !ids(&by_a).contains(id) && !ids(&by_b).contains(id))
        );
    });
}

#[test]
fn retry_reruns_failed_jobs_with_recorded_solver_settings() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = write_sweep(
        dir.path(),
        &FAST_SWEEP.replace("strips = 16", "strips = 16\n[solver]\nmax_evaluations = 5"),
    );
    let db = dir.path().join("retry.db");
    wingbeat_ok(&[
        "sweep",
        "run",
        sweep.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
    ]);
    let failed = count(&db, "SELECT COUNT(*) FROM jobs WHERE state = 'failed'");
    assert!(
        failed > 32,
        "5 evaluations are too few for most starts: {failed} failed"
    );
    assert!(
        count(
            &db,
            "SELECT COUNT(*) FROM jobs WHERE last_error = 'iteration_limit'"
        ) > 0
    );
    wingbeat_ok(&[
        "sweep",
        "retry",
        "fast",
        "--condition",
        "14",
        "--max-evaluations",
        "400",
        "--db",
        db.to_str().unwrap(),
    ]);
    assert!(
        count(
            &db,
            "SELECT COUNT(*) FROM jobs j JOIN conditions c ON c.id = j.condition_id WHERE c.speed_mps = 14 AND j.solver_json IS NOT NULL"
        ) > 0
    );
    assert!(
        count(
            &db,
            "SELECT COUNT(*) FROM jobs j JOIN conditions c ON c.id = j.condition_id WHERE c.speed_mps = 6 AND j.solver_json IS NOT NULL"
        ) == 0
    );
    assert!(count(&db, "SELECT COUNT(*) FROM jobs WHERE state = 'failed'") < failed);
    assert!(
        count(
            &db,
            "SELECT COUNT(*) FROM global_solutions WHERE speed_mps = 14"
        ) == 1
    );
    assert_complete_and_unique(&db);
}

#[test]
fn retry_without_options_starts_each_failed_job_from_a_new_perturbed_point() {
    // A single run of at most 30 evaluations leaves many starts failed; a retry that repeated
    // the computation would fail them all again.
    let dir = tempfile::tempdir().unwrap();
    let sweep = write_sweep(
        dir.path(),
        &FAST_SWEEP.replace(
            "strips = 16",
            "strips = 16\n[solver]\nmax_evaluations = 30\nrestarts = 0",
        ),
    );
    let db = dir.path().join("retry-plain.db");
    let db_arg = db.to_str().unwrap();
    wingbeat_ok(&["sweep", "run", sweep.to_str().unwrap(), "--db", db_arg]);
    let failed = count(&db, "SELECT COUNT(*) FROM jobs WHERE state = 'failed'");
    assert!(failed >= 10, "{failed} failed");
    wingbeat_ok(&["sweep", "retry", "fast", "--db", db_arg]);
    // Every retried job records the perturbation it ran with (its attempt count then: 1).
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(*) FROM jobs WHERE solver_json LIKE '%\"perturbation\":1%' AND attempts = 2"
        ),
        failed
    );
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(*) FROM jobs WHERE solver_json IS NULL AND attempts = 1"
        ),
        64 - failed
    );
    let still_failed = count(&db, "SELECT COUNT(*) FROM jobs WHERE state = 'failed'");
    assert!(
        still_failed < failed,
        "{still_failed} of {failed} failed again"
    );
    // A second retry moves each start again, by the next perturbation.
    wingbeat_ok(&["sweep", "retry", "fast", "--db", db_arg]);
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(*) FROM jobs WHERE solver_json LIKE '%\"perturbation\":2%' AND attempts = 3"
        ),
        still_failed
    );
    assert_complete_and_unique(&db);
}

/// A solve that panics at start 1 (a fault injected through the runner's API).
fn panics_at_start_1(
    model: &wingbeat::physics::Model,
    condition: wingbeat::physics::FlightCondition,
    spec: &wingbeat::optimise::ProblemSpec,
    settings: &wingbeat::optimise::SolverSettings,
    start_index: usize,
) -> wingbeat::optimise::RunResult {
    if start_index == 1 {
        panic!("test panic in the solve of start 1");
    }
    wingbeat::optimise::solve_start(model, condition, spec, settings, start_index)
}

#[test]
fn a_panicking_solve_fails_its_job_and_the_sweep_finishes() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("panic.db");
    let definition = SweepDefinition::parse(FAST_SWEEP, "fast.toml", dir.path()).unwrap();
    // The runner must not wait forever for the panicked worker's result.
    let summary = runtime().block_on(async {
        let store = Store::open(&db.as_path().into()).await.unwrap();
        let expansion = store.expand(&definition.plan(), false).await.unwrap();
        let options = wingbeat::runner::RunOptions {
            solve: panics_at_start_1,
            ..Default::default()
        };
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let run =
            wingbeat::runner::run_sweep(&store, &definition, expansion.sweep.id, &options, stop);
        tokio::time::timeout(Duration::from_secs(300), run)
            .await
            .expect("the runner hung after a panic")
            .unwrap()
    });
    assert_eq!((summary.done, summary.failed), (62, 2));
    // Start 1 of each of the two conditions panicked; everything else ran as usual.
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(*) FROM jobs WHERE state = 'failed' AND start_index = 1 \
             AND last_error = 'panic: test panic in the solve of start 1'"
        ),
        2
    );
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE state = 'done'"),
        62
    );
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(*) FROM jobs WHERE state IN ('pending', 'running')"
        ),
        0
    );
    // A retry by the program, without the fault, solves them.
    wingbeat_ok(&["sweep", "retry", "fast", "--db", db.to_str().unwrap()]);
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE state = 'done'"),
        64
    );
}

/// Row counts and a checksum of every table: equal fingerprints mean an unchanged database.
fn fingerprint(db: &Path) -> Vec<String> {
    let mut out = results(db);
    for table in ["sweeps", "conditions", "jobs", "solutions", "runners"] {
        let sql: &'static str = Box::leak(format!("SELECT COUNT(*) FROM {table}").into_boxed_str());
        out.push(format!("{table}:{}", count(db, sql)));
    }
    out
}

#[test]
fn bad_input_is_refused_and_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let tiny = FAST_SWEEP
        .replace("speed_mps = [6, 14]", "speed_mps = 10")
        .replace("levels = 2", "levels = 1");
    let sweep = write_sweep(dir.path(), &tiny);
    let db = dir.path().join("w.db");
    wingbeat_ok(&[
        "sweep",
        "run",
        sweep.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
    ]);
    let before = fingerprint(&db);
    let bad_cases: [(&str, String, &[&str]); 7] = [
        (
            "unknown key",
            tiny.replace("levels = 1", "levels = 1\ncolour = 3"),
            &["bad.toml:8", "problem.colour", "unknown key"],
        ),
        (
            "wrong type",
            tiny.replace("climb_deg = 0", "climb_deg = \"level\""),
            &["bad.toml:5", "grid.climb_deg", "found string"],
        ),
        (
            "reversed range",
            tiny.replace(
                "speed_mps = 10",
                "speed_mps = { from = 9, to = 3, step = 1 }",
            ),
            &["grid.speed_mps", "reversed"],
        ),
        (
            "zero step",
            tiny.replace(
                "speed_mps = 10",
                "speed_mps = { from = 3, to = 9, step = 0 }",
            ),
            &["bad.toml:4", "grid.speed_mps", "step 0"],
        ),
        (
            "empty list",
            tiny.replace("speed_mps = 10", "speed_mps = []"),
            &["grid.speed_mps", "empty"],
        ),
        (
            "bound outside the physical range",
            tiny.replace(
                "levels = 1",
                "levels = 1\nbounds = { elevation_amplitude_deg = [0, 120] }",
            ),
            &[
                "problem.bounds.elevation_amplitude_deg",
                "physical range 0 to 90 deg",
            ],
        ),
        (
            "missing bird file",
            tiny.replace("strips = 16", "strips = 16\nbird = \"birds/none.toml\""),
            &["model.bird", "cannot read", "birds/none.toml"],
        ),
    ];
    for (what, text, needles) in bad_cases {
        let path = dir.path().join("bad.toml");
        std::fs::write(&path, text).unwrap();
        let out = wingbeat(&[
            "sweep",
            "run",
            path.to_str().unwrap(),
            "--db",
            db.to_str().unwrap(),
        ]);
        assert!(!out.status.success(), "{what} accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        for needle in needles {
            assert!(err.contains(needle), "{what}: `{needle}` not in: {err}");
        }
        assert!(err.contains("bad.toml"), "{what}: {err}");
        assert_eq!(fingerprint(&db), before, "{what} changed the database");
    }
    // The same sweep name from a changed file is refused, with the way out.
    std::fs::write(&sweep, tiny.replace("time_steps = 200", "time_steps = 300")).unwrap();
    let out = wingbeat(&[
        "sweep",
        "run",
        sweep.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("different definition")
            && err.contains("--replace")
            && err.contains("new `name`"),
        "{err}"
    );
    assert_eq!(
        fingerprint(&db),
        before,
        "a changed sweep file changed the database"
    );
    // A query that writes is refused.
    let out = wingbeat(&[
        "query",
        "UPDATE jobs SET state = 'pending'",
        "--db",
        db.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("read-only"));
    assert_eq!(
        fingerprint(&db),
        before,
        "a writing query changed the database"
    );
    // Bad flags.
    let out = wingbeat(&[
        "sweep",
        "run",
        sweep.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
        "--workers",
        "0",
    ]);
    assert_eq!(out.status.code(), Some(2), "--workers 0 must be refused");
    assert!(String::from_utf8_lossy(&out.stderr).contains("--workers"));
    assert_eq!(fingerprint(&db), before);
    // --replace discards the old sweep and expands the new one.
    wingbeat_ok(&[
        "sweep",
        "run",
        sweep.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
        "--replace",
    ]);
    assert_eq!(count(&db, "SELECT COUNT(*) FROM sweeps"), 1);
}

#[test]
fn an_old_schema_is_refused_by_the_read_only_commands_and_upgraded_by_db_upgrade() {
    // A database as the first release wrote it: only migration 0001 applied.
    let dir = tempfile::tempdir().unwrap();
    let old = dir.path().join("migrations");
    std::fs::create_dir(&old).unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("migrations/sqlite/0001_schema.sql"),
        old.join("0001_schema.sql"),
    )
    .unwrap();
    let db = dir.path().join("old.db");
    runtime().block_on(async {
        let options = sqlx::sqlite::SqliteConnectOptions::new()
            .filename(&db)
            .create_if_missing(true);
        let pool = sqlx::SqlitePool::connect_with(options).await.unwrap();
        let migrator = sqlx::migrate::Migrator::new(old.as_path()).await.unwrap();
        migrator.run(&pool).await.unwrap();
        pool.close().await;
    });
    let db = db.to_str().unwrap();
    let query = ["query", "--db", db, "SELECT COUNT(*) AS n FROM sweeps"];
    let refused = wingbeat(&query);
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("schema is at migration 1 of 3")
            && stderr.contains(&format!("wingbeat db upgrade --db {db}")),
        "{stderr}"
    );
    wingbeat_ok(&["db", "upgrade", "--db", db]);
    let out = wingbeat_ok(&query);
    assert!(String::from_utf8_lossy(&out.stdout).contains('0'));
}
