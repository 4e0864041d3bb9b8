//! Running sweeps: expansion, the end-to-end smoke sweep, two runners on one database, the
//! claim protocol, and a panicking solve.

use crate::util::{
    FAST_SWEEP, TestCommand, assert_complete_and_unique, count, reference, results, runtime,
    wingbeat, wingbeat_ok, write_sweep,
};
use std::path::Path;
use std::process::Output;
use std::time::Duration;
use wingbeat::store::Store;
use wingbeat::sweep::SweepDefinition;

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
            assert_eq!(status[0].pending as u64, definition.job_count(), "{file}");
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
    // The README's first command: no --db, so ./wingbeat.db in the working directory.
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("wingbeat.db");
    let smoke = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/smoke.toml");
    let out = TestCommand::new(&["sweep", "run"])
        .arg(&smoke)
        .current_dir(dir.path())
        .expect_success();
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
    let (mut command_a, mut command_b) = (TestCommand::new(&args), TestCommand::new(&args));
    let (child_a, child_b) = (command_a.spawn(), command_b.spawn());
    let (a, b) = (
        child_a.wait_with_output().unwrap(),
        child_b.wait_with_output().unwrap(),
    );
    assert!(a.status.success(), "{}", command_a.describe(&a));
    assert!(b.status.success(), "{}", command_b.describe(&b));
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
            skipped: false,
        };
        let a_outcomes: Vec<_> = by_a.iter().map(outcome).collect();
        // b cannot commit a's jobs; a can, once.
        assert_eq!(store.commit("b", &a_outcomes).await.unwrap().written, 0);
        assert_eq!(store.commit("a", &a_outcomes).await.unwrap().written, 10);
        assert_eq!(store.commit("a", &a_outcomes).await.unwrap().written, 0);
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
