//! A continuation sweep (`start_design = "continuation"`): its runner makes the starts the
//! continuation study makes and reaches the same optima for the same evaluations, and a run
//! killed part-way resumes to the same results, nothing lost and nothing solved twice.

use crate::util::{
    TestCommand, assert_complete_and_unique, count, rows_as_text, runtime, write_sweep,
};
use std::path::Path;
use std::sync::OnceLock;
use std::time::{Duration, Instant};
use wingbeat::report::continuation::{Kind, StudyGrid, study_with};
use wingbeat::store::{Location, Store};
use wingbeat::sweep::SweepDefinition;
use wingbeat::sweep::continuation::ContinuationDesign;

/// A 3 by 3 grid on a lattice of stride 2: the four corners take the paper's 243 starts, the
/// five others their neighbours' optima.
pub const CONTINUATION_SWEEP: &str = r#"name = "continued"
description = "test sweep"
[grid]
speed_mps = [12, 13, 14]
climb_deg = [-5, 0, 5]
[problem]
start_design = "continuation"
continuation_stride = 2
[model]
time_steps = 200
strips = 16
"#;

/// Every job's end as text, in grid and start order: the condition, its stage, the start's
/// point, how it ended and, converged, its numbers to the bit. Equal lists mean equal results.
pub fn job_ends(db: &Location) -> Vec<String> {
    rows_as_text(
        db,
        "SELECT c.speed_mps, c.climb_deg, c.continuation_level, c.continuation_stage, c.jobs_total, \
         j.start_index, COALESCE(j.start_json, ''), j.state, COALESCE(j.last_error, ''), j.evaluations, \
         s.power_w, s.frequency_hz, s.elevation_amplitude_deg, s.pronation_amplitude_deg, \
         s.stroke_plane_deg, s.extension_amplitude \
         FROM jobs j JOIN conditions c ON c.id = j.condition_id LEFT JOIN solutions s ON s.job_id = j.id \
         ORDER BY c.condition_index, j.start_index",
    )
}

/// The sweep file in `dir`.
fn sweep_file(dir: &Path) -> std::path::PathBuf {
    write_sweep(dir, CONTINUATION_SWEEP)
}

/// The job ends of one uninterrupted run (computed once per test binary).
pub fn continuation_reference() -> &'static Vec<String> {
    static REFERENCE: OnceLock<Vec<String>> = OnceLock::new();
    REFERENCE.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let db = dir.path().join("reference.db");
        TestCommand::new(&["sweep", "run"])
            .arg(sweep_file(dir.path()))
            .db(&db)
            .expect_success();
        assert_complete_and_unique(&db);
        job_ends(&db.as_path().into())
    })
}

#[test]
fn a_continuation_sweep_makes_the_studys_starts_and_reaches_its_optima() {
    let dir = tempfile::tempdir().unwrap();
    let file = sweep_file(dir.path());
    let db = dir.path().join("continued.db");
    TestCommand::new(&["sweep", "run"])
        .arg(&file)
        .db(&db)
        .expect_success();
    assert_complete_and_unique(&db);
    let status = runtime().block_on(async {
        let store = Store::open_read_only(&db.as_path().into()).await.unwrap();
        store.status(Some("continued")).await.unwrap().remove(0)
    });
    assert_eq!(
        (status.awaiting, status.conditions_finished),
        (0, 9),
        "{status:?}"
    );
    assert_eq!(job_ends(&db.as_path().into()), *continuation_reference());
    // The coarse lattice took the full design; the rest fewer than a tenth of it.
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(*) FROM conditions WHERE continuation_level = 0 AND jobs_total = 243"
        ),
        4
    );
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(*) FROM conditions WHERE continuation_level = 1"
        ),
        5
    );

    let definition = SweepDefinition::load(&file).unwrap();
    let grid = StudyGrid {
        speeds_mps: definition.speeds_mps.clone(),
        climbs_deg: definition.climbs_deg.clone(),
    };
    let design = ContinuationDesign {
        stride: 2,
        ..Default::default()
    };
    let rows = study_with(definition.build_model(), &grid, &design, 2, &mut |_| {});
    assert_eq!(rows.len(), 9);
    for row in &rows {
        let at = format!(
            "c.speed_mps = {} AND c.climb_deg = {}",
            row.speed_mps, row.climb_deg
        );
        let stored = |what: &str| {
            count(
                &db,
                &format!(
                    "SELECT {what} FROM jobs j JOIN conditions c ON c.id = j.condition_id WHERE {at}"
                ),
            )
        };
        let (jobs, evaluations) = (
            stored("COUNT(*)"),
            stored("CAST(SUM(j.evaluations) AS BIGINT)"),
        );
        assert_eq!(jobs as usize, row.continuation.starts, "{row:?}");
        assert_eq!(
            evaluations as usize, row.continuation.evaluations,
            "{row:?}"
        );
        let power: f64 = crate::util::query_first(
            &db,
            &format!(
                "SELECT MIN(s.power_w) FROM solutions s JOIN conditions c ON c.id = s.condition_id WHERE {at}"
            ),
        )
        .parse()
        .unwrap();
        assert_eq!(Some(power), row.continuation.power_w, "{row:?}");
        if row.kind != Kind::Full {
            assert!(
                row.continuation.evaluations * 5 < row.full.evaluations,
                "{row:?}"
            );
        }
    }
}

#[test]
fn a_continuation_sweep_killed_with_sigkill_resumes_to_the_same_results() {
    let dir = tempfile::tempdir().unwrap();
    let file = sweep_file(dir.path());
    let db = dir.path().join("killed.db");
    let args = [
        "sweep",
        "run",
        file.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
        "--batch",
        "4",
    ];
    let mut child = TestCommand::new(&args).spawn();
    // Killed once the finer level's first seeded starts are committed.
    let begin = Instant::now();
    let seeded_done =
        "SELECT COUNT(*) FROM jobs WHERE start_json IS NOT NULL AND state IN ('done', 'failed')";
    // Zero until the file and its tables are there.
    let committed_seeds = || {
        runtime().block_on(async {
            let Ok(store) = Store::open_read_only(&db.as_path().into()).await else {
                return 0;
            };
            match store.query_rows(seeded_done).await {
                Ok((_, rows)) => rows[0][0].as_i64().unwrap_or(0),
                Err(_) => 0,
            }
        })
    };
    while child.try_wait().unwrap().is_none() {
        if db.exists() && committed_seeds() >= 2 {
            break;
        }
        assert!(
            begin.elapsed() < Duration::from_secs(120),
            "no seeded start"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let committed = count(
        &db,
        "SELECT COUNT(*) FROM jobs WHERE state IN ('done', 'failed')",
    );
    assert!(committed >= 2 * 243, "{committed} committed");
    TestCommand::new(&args).expect_success();
    assert_complete_and_unique(&db);
    assert_eq!(job_ends(&db.as_path().into()), *continuation_reference());
}

/// The coarse envelope (sweeps/envelope-coarse.toml's grid) at coarse numerics and 32 starts,
/// by the full design or by the continuation design (sweeps/envelope-coarse-continuation.toml's
/// stride).
fn coarse_envelope(name: &str, continuation: bool) -> String {
    format!(
        r#"name = "{name}"
description = "test sweep"
[grid]
speed_mps = [0, 0.1, 5, 10, 15, 20, 25, 30]
climb_deg = {{ from = -60, to = 60, step = 30 }}
[problem]
levels = 2
{}
[model]
time_steps = 200
strips = 16
"#,
        if continuation {
            "start_design = \"continuation\"\ncontinuation_stride = 2"
        } else {
            ""
        }
    )
}

#[test]
fn the_coarse_envelope_by_continuation_finds_the_full_designs_optima_and_its_infeasible_conditions()
{
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("envelope.db");
    for (name, continuation) in [("full", false), ("continued", true)] {
        let file = dir.path().join(format!("{name}.toml"));
        std::fs::write(&file, coarse_envelope(name, continuation)).unwrap();
        TestCommand::new(&["sweep", "run"])
            .arg(&file)
            .db(&db)
            .expect_success();
    }
    assert_complete_and_unique(&db);
    let check = TestCommand::new(&["db", "check", "--db", db.to_str().unwrap()]).stdout();
    assert!(check.contains("nothing is wrong"), "{check}");
    // The same conditions have an optimum, each the same to 1e-6, or none in either.
    let per_sweep = |name: &str| {
        format!(
            "SELECT c.speed_mps, c.climb_deg, MIN(s.power_w) AS power_w FROM conditions c \
             JOIN sweeps w ON w.id = c.sweep_id LEFT JOIN solutions s ON s.condition_id = c.id \
             WHERE w.name = '{name}' GROUP BY c.id, c.speed_mps, c.climb_deg"
        )
    };
    let differ = format!(
        "SELECT COUNT(*) FROM ({}) f JOIN ({}) k ON k.speed_mps = f.speed_mps AND k.climb_deg = f.climb_deg \
         WHERE (f.power_w IS NULL) <> (k.power_w IS NULL) OR ABS(k.power_w / f.power_w - 1) > 1e-6",
        per_sweep("full"),
        per_sweep("continued")
    );
    assert_eq!(count(&db, &differ), 0);
    let infeasible = "SELECT COUNT(*) FROM conditions c JOIN sweeps w ON w.id = c.sweep_id \
                      WHERE w.name = 'continued' AND c.infeasible_reason IS NOT NULL";
    assert!(count(&db, infeasible) >= 8, "{}", count(&db, infeasible));
    let evaluations = |name: &str| {
        count(
            &db,
            &format!(
                "SELECT CAST(SUM(j.evaluations) AS BIGINT) FROM jobs j JOIN sweeps w ON w.id = j.sweep_id WHERE w.name = '{name}'"
            ),
        )
    };
    assert!(evaluations("continued") < evaluations("full"));
}
