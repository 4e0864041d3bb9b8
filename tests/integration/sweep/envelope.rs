//! Envelope sweeps: at 0 m/s the climb angles are one hover condition, and a condition no
//! start can fly is found from a sixteenth of its starts and a least-squares probe, and its
//! other starts skipped, while a condition that some starts fly keeps every start.

use crate::util::{TestCommand, count, query_json, sweep_run, write_sweep};
use wingbeat::optimise::{ProblemSpec, SolverSettings, infeasible_after, probe};
use wingbeat::physics::{FlightCondition, Model};

/// Hover, 0.1 m/s and 8 m/s at three climb angles, 32 starts each, coarse numerics: at 0.1 m/s
/// and -60° the stroke plane's bound (in wind axes) leaves no start able to fly.
const SMALL_ENVELOPE: &str = r#"name = "small-envelope"
description = "test sweep"
[grid]
speed_mps = [0, 0.1, 8]
climb_deg = [-60, 0, 30]
[problem]
levels = 2
[model]
time_steps = 200
strips = 16
"#;

#[test]
fn an_envelope_merges_its_hover_and_skips_the_condition_no_start_can_fly() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = write_sweep(dir.path(), SMALL_ENVELOPE);
    let db = dir.path().join("envelope.db");
    let out = sweep_run(&sweep, &db);
    let text = String::from_utf8_lossy(&out.stdout);
    // One hover for the three climb angles: 7 conditions, not 9.
    assert!(
        text.contains("7 conditions (the grid's 3 climb angles at 0 m/s are one hover condition: 2 grid points merged), 224 jobs"),
        "{text}"
    );
    assert_eq!(count(&db, "SELECT COUNT(*) FROM conditions"), 7);
    let hover = query_json(
        &db,
        "SELECT climb_deg, power_w, solution_id FROM global_solutions WHERE speed_mps = 0 ORDER BY climb_deg",
    );
    assert_eq!(hover.len(), 3, "the hover under each climb of the grid");
    assert_eq!(
        hover
            .iter()
            .map(|r| r["climb_deg"].as_f64().unwrap())
            .collect::<Vec<_>>(),
        [-60.0, 0.0, 30.0]
    );
    assert!(
        hover
            .iter()
            .all(|r| r["solution_id"] == hover[0]["solution_id"])
    );
    // The infeasible condition: found from its first failures, the rest skipped, the reason
    // said plainly in the database and at the end of the run.
    let found = query_json(
        &db,
        "SELECT jobs_done, jobs_failed, jobs_skipped, infeasible_reason FROM conditions WHERE speed_mps = 0.1 AND climb_deg = -60",
    );
    let condition = &found[0];
    assert_eq!(condition["jobs_done"], 0);
    let failed = condition["jobs_failed"].as_i64().unwrap();
    assert!(
        failed >= infeasible_after(32) as i64 && failed <= 12,
        "decided after {failed} failures"
    );
    assert_eq!(condition["jobs_skipped"].as_i64().unwrap(), 32 - failed);
    let reason = condition["infeasible_reason"].as_str().unwrap();
    assert!(reason.contains("stroke_plane_deg below -90"), "{reason}");
    assert!(
        text.contains("infeasible: 0.1 m/s, climb -60 deg: the force balance cannot be met"),
        "{text}"
    );
    assert!(text.contains("1 condition infeasible"), "{text}");
    // Every other condition converged in full: nothing else was skipped.
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE state = 'skipped'"),
        32 - failed
    );
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(*) FROM conditions WHERE infeasible_reason IS NOT NULL"
        ),
        1
    );
    // sweep status counts it apart from the failed jobs; db check finds nothing wrong.
    let status = TestCommand::new(&["sweep", "status", "--db", db.to_str().unwrap()]).stdout();
    let line = status.lines().nth(1).unwrap();
    let fields: Vec<&str> = line.split_whitespace().collect();
    assert_eq!(fields[5], (32 - failed).to_string(), "skipped: {status}");
    assert_eq!(fields[7], "1", "infeasible: {status}");
    let check = TestCommand::new(&["db", "check", "--db", db.to_str().unwrap()]).stdout();
    assert!(check.contains("nothing is wrong"), "{check}");
    // A retry leaves the infeasible condition alone unless asked.
    TestCommand::new(&[
        "sweep",
        "retry",
        "small-envelope",
        "--db",
        db.to_str().unwrap(),
    ])
    .expect_success();
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE state = 'skipped'"),
        32 - failed
    );
}

#[test]
fn the_probe_tells_an_unflyable_condition_from_one_that_few_starts_fly() {
    let model = Model::pigeon();
    let spec = ProblemSpec::default();
    let settings = SolverSettings::default();
    // 0.1 m/s, -60°: no least-squares search from any of the 243 start points meets the
    // force balance, and the nearest needs the stroke plane below its bound.
    let unflyable = probe(&model, FlightCondition::new(0.1, -60.0), &spec, &settings);
    assert!(!unflyable.feasible);
    assert_eq!(unflyable.probed, 243);
    let nearest = unflyable.nearest.expect("a certificate");
    assert!(
        nearest.signature().contains("stroke_plane_deg below -90"),
        "{nearest}"
    );
    // 15 m/s, 30°: about 6% of the paper's starts converge (the others fail for want of a
    // bound crossed), so its starts must all run; a probe finds the force balance early.
    let few = probe(&model, FlightCondition::new(15.0, 30.0), &spec, &settings);
    assert!(few.feasible);
    assert!(
        few.probed < 243,
        "stopped at the first balance ({})",
        few.probed
    );
}
