//! Retrying failed jobs, with recorded solver settings or from new perturbed starts.

use crate::util::{
    FAST_SWEEP, assert_complete_and_unique, count, sweep_run, wingbeat_ok, write_sweep,
};

#[test]
fn retry_reruns_failed_jobs_with_recorded_solver_settings() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = write_sweep(
        dir.path(),
        &FAST_SWEEP.replace("strips = 16", "strips = 16\n[solver]\nmax_evaluations = 5"),
    );
    let db = dir.path().join("retry.db");
    sweep_run(&sweep, &db);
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
