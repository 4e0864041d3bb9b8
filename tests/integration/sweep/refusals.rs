//! Bad input is refused with a message naming the file, the key and the range, and changes
//! nothing; an old schema is refused by the read-only commands until `db upgrade`.

use crate::util::{
    FAST_SWEEP, TestCommand, count, fingerprint, runtime, sweep_run, wingbeat_ok, write_sweep,
};
use std::path::Path;

#[test]
fn bad_input_is_refused_and_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let tiny = FAST_SWEEP
        .replace("speed_mps = [6, 14]", "speed_mps = 10")
        .replace("levels = 2", "levels = 1");
    let sweep = write_sweep(dir.path(), &tiny);
    let db = dir.path().join("w.db");
    sweep_run(&sweep, &db);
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
        let mut named = needles.to_vec();
        named.push("bad.toml");
        TestCommand::new(&["sweep", "run"])
            .arg(&path)
            .db(&db)
            .expect_failure(2, &named);
        assert_eq!(fingerprint(&db), before, "{what} changed the database");
    }
    // The same sweep name from a changed file is refused, with the way out.
    std::fs::write(&sweep, tiny.replace("time_steps = 200", "time_steps = 300")).unwrap();
    TestCommand::new(&["sweep", "run"])
        .arg(&sweep)
        .db(&db)
        .expect_failure(2, &["different definition", "--replace", "new `name`"]);
    assert_eq!(
        fingerprint(&db),
        before,
        "a changed sweep file changed the database"
    );
    // A query that writes is refused.
    TestCommand::query(&db, "UPDATE jobs SET state = 'pending'")
        .expect_failure(2, &["query refused", "UPDATE of jobs writes"]);
    assert_eq!(
        fingerprint(&db),
        before,
        "a writing query changed the database"
    );
    // Bad flags.
    TestCommand::new(&["sweep", "run"])
        .arg(&sweep)
        .db(&db)
        .arg("--workers")
        .arg("0")
        .expect_failure(2, &["--workers", "1 to 256"]);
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
    let query = || TestCommand::query(db, "SELECT COUNT(*) AS n FROM sweeps");
    query().expect_failure(
        2,
        &[
            &format!(
                "schema is at migration 1 of {}",
                wingbeat::store::known_migrations()
            ),
            &format!("wingbeat db upgrade --db {db}"),
        ],
    );
    wingbeat_ok(&["db", "upgrade", "--db", db]);
    assert!(query().stdout().contains('0'));
}

#[test]
fn a_grid_too_large_is_refused_before_anything_is_built_or_written() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("none.db");
    // About 9×10⁹ conditions: counted, never built.
    let huge = write_sweep(
        dir.path(),
        "name = \"huge\"\n[grid]\nspeed_mps = { from = 0, to = 99.999, step = 0.001 }\n\
         climb_deg = { from = -90, to = 90, step = 0.002 }\n",
    );
    for command in [["sweep", "run"], ["sweep", "expand"]] {
        let stderr = TestCommand::new(&command)
            .arg(&huge)
            .db(&db)
            .expect_failure(
                2,
                &[
                    "fast.toml:2: key `grid`",
                    "9000010000 conditions × 243 starts = 2187002430000 jobs",
                    "more than the limit of 10000000",
                    "TB expanded",
                    "`--max-jobs` raises the limit",
                ],
            );
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(!db.exists(), "nothing is opened for writing");
    }
    // A list of five million values is refused by its length alone.
    let long: Vec<String> = (0..5_000_000).map(|i| format!("{}", i % 30)).collect();
    let listed = write_sweep(
        dir.path(),
        &format!(
            "name = \"long\"\n[grid]\nspeed_mps = [{}]\nclimb_deg = 0\n",
            long.join(", ")
        ),
    );
    TestCommand::new(&["sweep", "run"])
        .arg(&listed)
        .db(&db)
        .expect_failure(2, &["grid.speed_mps", "5000000 values; at most 100000"]);
    assert!(!db.exists());
    // The limit is the caller's to raise.
    let medium = write_sweep(
        dir.path(),
        "name = \"medium\"\n[grid]\nspeed_mps = [4, 8]\nclimb_deg = [0, 10]\n",
    );
    TestCommand::new(&["sweep", "expand"])
        .arg(&medium)
        .db(&db)
        .arg("--max-jobs")
        .arg("100")
        .expect_failure(2, &["4 conditions × 243 starts = 972 jobs", "limit of 100"]);
    assert!(!db.exists());
    TestCommand::new(&["sweep", "expand"])
        .arg(&medium)
        .db(&db)
        .arg("--max-jobs")
        .arg("972")
        .expect_success();
    assert_eq!(count(&db, "SELECT COUNT(*) FROM jobs"), 972);
}

#[test]
fn a_value_given_twice_on_an_axis_is_one_condition_and_said_so() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = write_sweep(
        dir.path(),
        &FAST_SWEEP.replace("speed_mps = [6, 14]", "speed_mps = [8, 8.0, 8, 14]"),
    );
    let db = dir.path().join("twice.db");
    let out = TestCommand::new(&["sweep", "expand"])
        .arg(&sweep)
        .db(&db)
        .expect_success();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("grid.speed_mps gives 8 more than once; the grid has each value once"),
        "{stderr}"
    );
    assert_eq!(count(&db, "SELECT COUNT(*) FROM conditions"), 2);
    // The definition is the one written without the repeats: the same hash.
    let once = write_sweep(
        dir.path(),
        &FAST_SWEEP.replace("speed_mps = [6, 14]", "speed_mps = [8, 14]"),
    );
    TestCommand::new(&["sweep", "expand"])
        .arg(&once)
        .db(&db)
        .expect_success();
    assert_eq!(count(&db, "SELECT COUNT(*) FROM sweeps"), 1);
}

#[test]
fn expanding_a_large_grid_takes_the_memory_of_a_chunk() {
    // 3721 conditions × 243 starts = 904,203 jobs; the plan makes conditions one at a time.
    let definition = wingbeat::sweep::SweepDefinition::parse(
        "name = \"large\"\n[grid]\nspeed_mps = { from = 0.5, to = 30.5, step = 0.5 }\n\
         climb_deg = { from = -60, to = 60, step = 2 }\n",
        "large.toml",
        Path::new("."),
    )
    .unwrap();
    let plan = definition.plan();
    assert_eq!(plan.condition_count(), 3721);
    assert_eq!(plan.job_count(), 904_203);
    // Every condition by index is the one the whole grid lists, in its order.
    let points = definition.grid_points();
    for index in [0, 1, 60, 61, 1860, 3720] {
        let c = plan.condition(index);
        assert_eq!(
            (c.speed_mps, c.climb_deg),
            (points[index].speed_mps, points[index].climb_deg),
            "{index}"
        );
    }
}
