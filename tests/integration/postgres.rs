//! Cluster mode against a real PostgreSQL: a throwaway cluster started here (as the `postgres`
//! user, on a Unix socket in a temporary directory), one database per test. Where `initdb` is
//! missing these tests say so and pass, except under `CI=true`, where they fail.

use crate::util::{FAST_SWEEP, reference, results_at, write_sweep};
use crate::util::{TestCommand, query_first, query_json, wingbeat_ok};
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};
use wingbeat::store::{ExpansionPlan, Location, PlannedCondition, StartSet, Store};

/// The running test cluster: its socket directory (`None`: PostgreSQL is not installed).
fn cluster() -> Option<&'static PathBuf> {
    static CLUSTER: OnceLock<Option<PathBuf>> = OnceLock::new();
    CLUSTER
        .get_or_init(|| {
            let found = Command::new("sh")
                .args(["-c", "command -v initdb && command -v pg_ctl"])
                .output()
                .is_ok_and(|o| o.status.success());
            if !found {
                assert!(
                    std::env::var("CI").as_deref() != Ok("true"),
                    "CI=true but PostgreSQL (initdb, pg_ctl) is not on PATH"
                );
                eprintln!("PostgreSQL is not installed: skipping the cluster-mode tests");
                return None;
            }
            let dir = std::env::temp_dir().join(format!("wingbeat-pg-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            // initdb and postgres refuse to run as root: as root, run them as `postgres`.
            // SAFETY: `geteuid` reads the process's user id; it cannot fail or touch memory.
            let as_root = unsafe { libc::geteuid() } == 0;
            let run = |program: &str, args: &[&str]| {
                let mut command = if as_root {
                    let mut c = Command::new("runuser");
                    c.args(["-u", "postgres", "--", program]);
                    c
                } else {
                    Command::new(program)
                };
                let out = command.args(args).output().expect(program);
                assert!(
                    out.status.success(),
                    "{program} {args:?}: {}",
                    String::from_utf8_lossy(&out.stderr)
                );
            };
            if as_root {
                let ok = Command::new("chown")
                    .args(["postgres", dir.to_str().unwrap()])
                    .status()
                    .unwrap();
                assert!(ok.success());
            }
            let data = dir.join("data");
            let socket_option = format!("-c listen_addresses='' -k {}", dir.display());
            run(
                "initdb",
                &[
                    "-D",
                    data.to_str().unwrap(),
                    "-U",
                    "wingbeat",
                    "--auth=trust",
                ],
            );
            run(
                "pg_ctl",
                &[
                    "-D",
                    data.to_str().unwrap(),
                    "-l",
                    dir.join("log").to_str().unwrap(),
                    "-o",
                    &socket_option,
                    "-w",
                    "start",
                ],
            );
            STOP.set((data, as_root)).unwrap();
            // SAFETY: `stop_cluster` is an `extern "C" fn()`, valid for the whole process; a
            // panic inside it aborts rather than unwinding into C.
            unsafe { libc::atexit(stop_cluster) };
            Some(dir)
        })
        .as_ref()
}

static STOP: OnceLock<(PathBuf, bool)> = OnceLock::new();

/// Stops the test cluster when the test binary exits.
extern "C" fn stop_cluster() {
    if let Some((data, as_root)) = STOP.get() {
        let data = data.to_str().unwrap();
        let args = ["-D", data, "-m", "immediate", "stop"];
        let _ = if *as_root {
            Command::new("runuser")
                .args(["-u", "postgres", "--", "pg_ctl"])
                .args(args)
                .stdout(Stdio::null())
                .status()
        } else {
            Command::new("pg_ctl")
                .args(args)
                .stdout(Stdio::null())
                .status()
        };
    }
}

/// A fresh database in the test cluster, as a URL (`None` where PostgreSQL is missing).
fn fresh_database() -> Option<String> {
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    let dir = cluster()?;
    let name = format!("test{}", NEXT.fetch_add(1, Ordering::SeqCst));
    let admin = format!(
        "postgres://wingbeat@localhost/postgres?host={}",
        dir.display()
    );
    runtime().block_on(async {
        let pool = sqlx::PgPool::connect(&admin).await.unwrap();
        sqlx::query(sqlx::AssertSqlSafe(format!("CREATE DATABASE {name}")))
            .execute(&pool)
            .await
            .unwrap();
    });
    Some(format!(
        "postgres://wingbeat@localhost/{name}?host={}",
        dir.display()
    ))
}

/// A fresh database with the fast sweep expanded into it, the directory of its sweep file, and
/// the file.
fn expanded_fast_sweep() -> Option<(String, tempfile::TempDir, PathBuf)> {
    let url = fresh_database()?;
    let dir = tempfile::tempdir().unwrap();
    let sweep = write_sweep(dir.path(), FAST_SWEEP);
    wingbeat_ok(&["sweep", "expand", sweep.to_str().unwrap(), "--db", &url]);
    Some((url, dir, sweep))
}

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(4)
        .enable_all()
        .build()
        .unwrap()
}

/// A running `wingbeat worker`, with its command for the failure message.
struct Worker {
    command: TestCommand,
    child: std::process::Child,
}

fn spawn_worker(url: &str, extra: &[&str]) -> Worker {
    let mut command = TestCommand::new(&["worker", "--db", url, "--threads", "1"]);
    for arg in extra {
        command = command.arg(arg);
    }
    let child = command.spawn();
    Worker { command, child }
}

impl Worker {
    /// Waits for the worker to end and returns what it did.
    fn wait(self) -> (TestCommand, std::process::Output) {
        (self.command, self.child.wait_with_output().unwrap())
    }
}

fn wait_ok(worker: Worker) {
    let (command, out) = worker.wait();
    assert!(out.status.success(), "{}", command.describe(&out));
}

fn scalar(url: &str, sql: &str) -> i64 {
    query_first(url, sql).parse().unwrap()
}

/// Waits (at most 2 minutes) until at least `count` solutions are committed.
fn wait_for_solutions(url: &str, count: i64) {
    let begin = Instant::now();
    while scalar(url, "SELECT COUNT(*) FROM solutions") < count {
        assert!(begin.elapsed() < Duration::from_secs(120), "no progress");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Nothing pending or running, and a job is done exactly when it has its one solution.
fn assert_finished_once(url: &str) {
    assert_eq!(
        scalar(
            url,
            "SELECT COUNT(*) FROM jobs WHERE state IN ('pending', 'running')"
        ),
        0
    );
    assert_eq!(
        scalar(
            url,
            "SELECT COUNT(*) FROM jobs j LEFT JOIN solutions s ON s.job_id = j.id \
             WHERE (j.state = 'done') <> (s.id IS NOT NULL)"
        ),
        0,
        "a done job without its solution, or a solution of a job not done"
    );
}

#[test]
fn concurrent_claims_never_hand_out_a_job_twice() {
    let Some(url) = fresh_database() else { return };
    let location: Location = url.parse().unwrap();
    let rt = runtime();
    let claimed: Vec<i64> = rt.block_on(async {
        let store = Store::open(&location).await.unwrap();
        let plan = ExpansionPlan::listed(
            "claims".to_string(),
            "{}".to_string(),
            (0..8)
                .map(|i| PlannedCondition {
                    speed_mps: f64::from(i),
                    climb_deg: 0.0,
                    parameters: Default::default(),
                    start_set: 0,
                    alias_climbs_deg: Vec::new(),
                    continuation_level: None,
                })
                .collect(),
            vec![StartSet::new(vec![[5.0, 40.0, 20.0, -10.0, 0.5]; 400])],
        );
        let sweep = store.expand(&plan, false).await.unwrap().sweep;
        let mut tasks = Vec::new();
        for claimer in 0..16 {
            // Each claimer has its own pool, as separate worker processes would.
            let store = Store::open(&location).await.unwrap();
            tasks.push(tokio::spawn(async move {
                let mut mine = Vec::new();
                loop {
                    let jobs = store
                        .claim(sweep.id, &format!("claimer-{claimer}"), 8)
                        .await
                        .unwrap();
                    if jobs.is_empty() {
                        return mine;
                    }
                    mine.extend(jobs.iter().map(|j| j.job_id));
                }
            }));
        }
        let mut all = Vec::new();
        for task in tasks {
            all.extend(task.await.unwrap());
        }
        all
    });
    let distinct: HashSet<i64> = claimed.iter().copied().collect();
    assert_eq!(claimed.len(), 3200, "every job claimed");
    assert_eq!(distinct.len(), claimed.len(), "a job was claimed twice");
}

#[test]
fn three_workers_one_killed_do_every_job_once_with_the_sqlite_results() {
    let Some((url, _dir, _sweep)) = expanded_fast_sweep() else {
        return;
    };
    let mut victim = spawn_worker(&url, &[]);
    let others = [spawn_worker(&url, &[]), spawn_worker(&url, &[])];
    // Kill one as soon as it has committed work, in mid-run.
    wait_for_solutions(&url, 8);
    victim.child.kill().unwrap();
    victim.child.wait().unwrap();
    for worker in others {
        wait_ok(worker);
    }
    assert_finished_once(&url);
    assert_eq!(&results_at(&url.parse().unwrap()), reference());
}

#[test]
fn a_stale_runner_loses_its_jobs_and_its_late_commit_changes_nothing() {
    let Some((url, _dir, _sweep)) = expanded_fast_sweep() else {
        return;
    };
    let location: Location = url.parse().unwrap();
    let rt = runtime();
    // A runner on another host claims 10 jobs, then its heartbeat stops (10 minutes ago).
    let (store, held) = rt.block_on(async {
        let store = Store::open(&location).await.unwrap();
        let sweep = store.find_sweep("fast").await.unwrap().unwrap();
        store
            .register_runner("ghost", "another-node", 1)
            .await
            .unwrap();
        let held = store.claim(sweep.id, "ghost", 10).await.unwrap();
        (store, held)
    });
    assert_eq!(held.len(), 10);
    rt.block_on(async {
        let pool = sqlx::PgPool::connect(&url).await.unwrap();
        sqlx::query("UPDATE runners SET heartbeat_ms = heartbeat_ms - 600000 WHERE id = 'ghost'")
            .execute(&pool)
            .await
            .unwrap();
    });
    wait_ok(spawn_worker(&url, &["--stale-after", "30s"]));
    assert_eq!(&results_at(&location), reference());
    // The ghost wakes and commits a made-up result for a job it held: nothing changes.
    let before = results_at(&location);
    let written = rt.block_on(async {
        let sweep = store.find_sweep("fast").await.unwrap().unwrap();
        let definition =
            wingbeat::sweep::SweepDefinition::from_canonical_json(&sweep.definition_json).unwrap();
        let mut run = wingbeat::optimise::solve_start(
            &definition.build_model(),
            wingbeat::physics::FlightCondition::new(6.0, 0.0),
            &definition.problem,
            &definition.solver,
            held[0].start_index,
        );
        run.power_w = 1.0;
        let outcome = wingbeat::store::JobOutcome {
            job_id: held[0].job_id,
            condition_id: held[0].condition_id,
            run,
            wall_time_s: 0.1,
            skipped: false,
        };
        store.commit("ghost", &[outcome]).await.unwrap().written
    });
    assert_eq!(written, 0);
    assert_eq!(results_at(&location), before);
}

#[test]
fn pulled_sqlite_copy_has_the_same_solutions_and_a_second_pull_changes_nothing() {
    let Some(url) = fresh_database() else { return };
    let dir = tempfile::tempdir().unwrap();
    let sweep = write_sweep(dir.path(), FAST_SWEEP);
    wingbeat_ok(&["sweep", "run", sweep.to_str().unwrap(), "--db", &url]);
    let local = dir.path().join("local.db");
    let pull = |expect: &str| {
        let out = wingbeat_ok(&[
            "db",
            "pull",
            "--from",
            &url,
            "--into",
            local.to_str().unwrap(),
        ]);
        let text = String::from_utf8_lossy(&out.stdout).to_string();
        assert!(text.contains(expect), "{text}");
    };
    pull("64 job rows changed, 64 solutions added");
    let view = "SELECT * FROM solutions_view ORDER BY sweep, condition_index, start_index";
    let source = TestCommand::query(&url, view)
        .arg("--csv")
        .expect_success()
        .stdout;
    let copy = TestCommand::query(&local, view)
        .arg("--csv")
        .expect_success()
        .stdout;
    // Equal but for the row ids, which each database gives its own.
    let without_ids = |csv: &[u8]| -> Vec<String> {
        String::from_utf8_lossy(csv)
            .lines()
            .map(|l| l.split_once(',').unwrap().1.to_string())
            .collect()
    };
    assert_eq!(without_ids(&source), without_ids(&copy));
    assert_eq!(without_ids(&source).len(), 65);
    pull("0 job rows changed, 0 solutions added");
    // The copy is a sweep like any other: plot and report read it.
    let figures = dir.path().join("figures");
    wingbeat_ok(&[
        "plot",
        "fast",
        "--db",
        local.to_str().unwrap(),
        "--out",
        figures.to_str().unwrap(),
    ]);
}

#[test]
fn a_running_job_at_the_source_arrives_pending_and_resumes() {
    let Some((url, dir, sweep)) = expanded_fast_sweep() else {
        return;
    };
    let location: Location = url.parse().unwrap();
    runtime().block_on(async {
        let store = Store::open(&location).await.unwrap();
        let sweep = store.find_sweep("fast").await.unwrap().unwrap();
        store
            .register_runner("away", "another-node", 1)
            .await
            .unwrap();
        assert_eq!(store.claim(sweep.id, "away", 5).await.unwrap().len(), 5);
    });
    let local = dir.path().join("local.db");
    let local = local.to_str().unwrap();
    wingbeat_ok(&["db", "pull", "--from", &url, "--into", local]);
    assert_eq!(
        scalar(local, "SELECT COUNT(*) FROM jobs WHERE state = 'pending'"),
        64
    );
    wingbeat_ok(&["sweep", "run", sweep.to_str().unwrap(), "--db", local]);
    assert_eq!(&results_at(&local.parse().unwrap()), reference());
}

/// The golden job script, with this machine's program path put back.
fn golden_script() -> String {
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/smoke.sbatch");
    std::fs::read_to_string(golden)
        .unwrap()
        .replace("@PROGRAM@", env!("CARGO_BIN_EXE_wingbeat"))
}

#[test]
fn the_sbatch_script_matches_its_golden_copy_and_refuses_passwords() {
    let smoke = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/smoke.toml");
    let out = wingbeat_ok(&[
        "slurm",
        "submit",
        smoke.to_str().unwrap(),
        "--db",
        "postgres://wingbeat@db.example/sweeps",
        "--workers",
        "4",
        "--cpus-per-task",
        "8",
        "--time",
        "03:00:00",
        "--partition",
        "compute",
        "--account",
        "flight",
        "--dry-run",
    ]);
    assert_eq!(String::from_utf8_lossy(&out.stdout), golden_script());
    let stderr = TestCommand::new(&[
        "slurm",
        "submit",
        smoke.to_str().unwrap(),
        "--db",
        "postgres://wingbeat:s3cret@db.example/sweeps",
        "--workers",
        "2",
        "--dry-run",
    ])
    .expect_failure(2, &["~/.pgpass"]);
    assert!(!stderr.contains("s3cret"), "{stderr}");
    TestCommand::new(&["worker", "--db", "x.db", "--max-time", "5x"])
        .expect_failure(2, &["--max-time"]);
    // A refused count names the flag it came from.
    TestCommand::new(&["worker", "--db", "x.db", "--threads", "0"])
        .expect_failure(2, &["--threads: 0"]);
}

#[test]
fn slurm_submit_runs_the_array_through_a_fake_sbatch() {
    let Some(url) = fresh_database() else { return };
    let dir = tempfile::tempdir().unwrap();
    let sweep = write_sweep(dir.path(), FAST_SWEEP);
    // A stand-in for sbatch: runs every array task here, with SLURM_ARRAY_TASK_ID set, and
    // prints a job id as `sbatch --parsable` does.
    let bin = dir.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    let fake = bin.join("sbatch");
    std::fs::write(
        &fake,
        "#!/bin/sh\n[ \"$1\" = --parsable ] || exit 9\nscript=\"$2\"\n\
         last=$(sed -n 's/^#SBATCH --array=0-//p' \"$script\")\n\
         for i in $(seq 0 \"$last\"); do SLURM_ARRAY_TASK_ID=$i bash \"$script\" > \"$script.$i.log\" 2>&1 & done\n\
         wait\necho 4242\n",
    )
    .unwrap();
    Command::new("chmod")
        .args(["+x", fake.to_str().unwrap()])
        .status()
        .unwrap();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap());
    let stdout = TestCommand::new(&[
        "slurm",
        "submit",
        sweep.to_str().unwrap(),
        "--db",
        &url,
        "--workers",
        "2",
        "--cpus-per-task",
        "1",
        "--time",
        "00:20:00",
    ])
    .env("PATH", &path)
    .stdout();
    assert!(stdout.contains("submitted job array 4242"), "{stdout}");
    assert_eq!(&results_at(&url.parse().unwrap()), reference());
}

#[test]
fn a_job_abandoned_five_times_fails_as_abandoned() {
    let Some((url, _dir, _sweep)) = expanded_fast_sweep() else {
        return;
    };
    let location: Location = url.parse().unwrap();
    let rt = runtime();
    let stale = |round: usize| {
        rt.block_on(async {
            let store = Store::open(&location).await.unwrap();
            let sweep = store.find_sweep("fast").await.unwrap().unwrap();
            let id = format!("doomed-{round}");
            store.register_runner(&id, "another-node", 1).await.unwrap();
            let held = store.claim(sweep.id, &id, 1000).await.unwrap().len();
            let pool = sqlx::PgPool::connect(&url).await.unwrap();
            sqlx::query("UPDATE runners SET heartbeat_ms = heartbeat_ms - 600000")
                .execute(&pool)
                .await
                .unwrap();
            let reclaimed = store
                .reclaim_stale("this-node", Duration::from_secs(30))
                .await
                .unwrap();
            (held, reclaimed)
        })
    };
    for round in 1..=4 {
        assert_eq!(stale(round), (64, 64));
        assert_eq!(
            scalar(&url, "SELECT COUNT(*) FROM jobs WHERE state = 'pending'"),
            64
        );
    }
    assert_eq!(stale(5), (64, 64));
    assert_eq!(
        scalar(
            &url,
            "SELECT COUNT(*) FROM jobs WHERE state = 'failed' AND last_error LIKE 'abandoned: claimed 5 times%'"
        ),
        64
    );
    // `sweep retry` gives them another chance, and they converge as in one clean run.
    wingbeat_ok(&["sweep", "retry", "fast", "--db", &url]);
    assert_eq!(scalar(&url, "SELECT COUNT(*) FROM solutions"), 64);
}

#[test]
fn sigterm_stops_a_worker_gracefully_and_another_finishes_the_sweep() {
    let Some(url) = fresh_database() else { return };
    let dir = tempfile::tempdir().unwrap();
    // Long enough (256 jobs, several seconds on one thread) to be stopped in mid-run.
    let long = FAST_SWEEP.replace(
        "speed_mps = [6, 14]",
        "speed_mps = { from = 6, to = 20, step = 2 }",
    );
    let sweep = write_sweep(dir.path(), &long);
    wingbeat_ok(&["sweep", "expand", sweep.to_str().unwrap(), "--db", &url]);
    let worker = spawn_worker(&url, &[]);
    wait_for_solutions(&url, 1);
    // SAFETY: `kill` touches no memory of ours; the pid is our own live child's.
    unsafe { libc::kill(worker.child.id() as i32, libc::SIGTERM) };
    let (command, out) = worker.wait();
    assert_eq!(out.status.code(), Some(143), "{}", command.describe(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("SIGTERM"),
        "{}",
        command.describe(&out)
    );
    // Nothing left running, nothing lost: every done job has its solution.
    assert_eq!(
        scalar(&url, "SELECT COUNT(*) FROM jobs WHERE state = 'running'"),
        0
    );
    let done = scalar(&url, "SELECT COUNT(*) FROM jobs WHERE state = 'done'");
    assert_eq!(scalar(&url, "SELECT COUNT(*) FROM solutions"), done);
    assert!(
        done < 256,
        "the worker was stopped before the end ({done} done)"
    );
    wait_ok(spawn_worker(&url, &[]));
    assert_finished_once(&url);
}

#[test]
fn query_on_postgresql_cannot_write_or_read_a_file_on_the_server() {
    let Some((url, _dir, _sweep)) = expanded_fast_sweep() else {
        return;
    };
    // A folder the server could write to: what is refused is refused by PostgreSQL's
    // privileges, not by the folder's mode.
    let target = tempfile::tempdir().unwrap();
    std::fs::set_permissions(
        target.path(),
        std::os::unix::fs::PermissionsExt::from_mode(0o777),
    )
    .unwrap();
    let copied = target.path().join("copied.txt");
    let exported = target.path().join("exported.txt");
    // The connecting role here is a superuser: as itself it could write the file.
    let proof = target.path().join("proof.txt");
    runtime().block_on(async {
        let pool = sqlx::PgPool::connect(&url).await.unwrap();
        sqlx::query(sqlx::AssertSqlSafe(format!(
            "COPY (SELECT 1) TO '{}'",
            proof.display()
        )))
        .execute(&pool)
        .await
        .unwrap();
        pool.close().await;
    });
    assert!(
        proof.exists(),
        "the superuser itself can write server files"
    );
    let refused = [
        (
            format!("COPY (SELECT 1) TO '{}'", copied.display()),
            "`COPY` is not a query",
        ),
        (
            "SELECT pg_read_file('/etc/hostname')".to_string(),
            "permission denied for function pg_read_file",
        ),
        (
            format!(
                "SELECT lo_export(lo_from_bytea(0, 'x'), '{}')",
                exported.display()
            ),
            "permission denied for function",
        ),
        (
            "CREATE TABLE t (a int)".to_string(),
            "`CREATE` is not a query",
        ),
        (
            "SELECT * FROM (SELECT 1) AS q, LATERAL (SELECT pg_ls_dir('/')) AS d".to_string(),
            "permission denied",
        ),
        // A superuser login could otherwise change role back in mid-statement.
        (
            format!(
                "SELECT set_config('role', 'wingbeat', true), query_to_xml('COPY (SELECT 1) TO ''{}''', true, true, '')",
                copied.display()
            ),
            "cannot set parameter \"role\"",
        ),
    ];
    for (sql, named) in &refused {
        TestCommand::query(&url, sql).expect_failure(2, &[named]);
    }
    assert!(!copied.exists() && !exported.exists(), "a file appeared");
    // Reads work, as the reader role, with their columns in order.
    let rows = query_json(
        &url,
        "SELECT current_user AS who, COUNT(*) AS jobs, CAST(1.5 AS NUMERIC) AS half FROM jobs",
    );
    assert_eq!(rows[0]["who"], "wingbeat_reader");
    assert_eq!(rows[0]["jobs"], 64);
    assert_eq!(rows[0]["half"], 1.5);
}

#[test]
fn serve_on_postgresql_shows_the_sweep_and_refuses_writes() {
    let Some((url, _dir, sweep)) = expanded_fast_sweep() else {
        return;
    };
    wingbeat_ok(&["sweep", "run", sweep.to_str().unwrap(), "--db", &url]);
    let server = crate::serve::Server::start(std::path::Path::new(&url), &[]);
    let jobs = scalar(&url, "SELECT COUNT(*) FROM jobs");
    let reply = server.get("/", &[]);
    assert_eq!(reply.status, 200, "{reply:?}");
    assert!(reply.body.contains("data-name=\"fast\""), "{}", reply.body);
    let reply = server.get("/sweep/fast", &[]);
    assert!(
        reply.status == 200 && reply.body.contains("<svg"),
        "{reply:?}"
    );
    let reply = server.get("/query?sql=DELETE%20FROM%20jobs", &[]);
    assert!(
        reply.status == 200 && reply.body.contains("class=\"error\""),
        "{reply:?}"
    );
    assert_eq!(scalar(&url, "SELECT COUNT(*) FROM jobs"), jobs);
    // A query that runs past the page's limit ends alone; the pages go on.
    let endless = crate::serve::encoded(
        "WITH RECURSIVE r(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM r) SELECT COUNT(*) FROM r",
    );
    let reply = server.get(&format!("/query?sql={endless}"), &[]);
    assert!(reply.body.contains("its limit of 5 s"), "{}", reply.body);
    assert_eq!(server.get("/sweep/fast", &[]).status, 200);
    assert_eq!(server.get("/", &[]).status, 200);
}

#[test]
fn two_workers_run_a_continuation_sweep_to_the_sqlite_results() {
    use crate::sweep::continuation::{CONTINUATION_SWEEP, continuation_reference, job_ends};
    let Some(url) = fresh_database() else { return };
    let dir = tempfile::tempdir().unwrap();
    let sweep = write_sweep(dir.path(), CONTINUATION_SWEEP);
    wingbeat_ok(&["sweep", "expand", sweep.to_str().unwrap(), "--db", &url]);
    // Each finer level's jobs are made by whichever worker finds its parents settled first.
    let workers = [spawn_worker(&url, &[]), spawn_worker(&url, &[])];
    for worker in workers {
        wait_ok(worker);
    }
    assert_finished_once(&url);
    assert_eq!(
        scalar(
            &url,
            "SELECT COUNT(*) FROM conditions WHERE continuation_stage = 'awaiting'"
        ),
        0
    );
    assert_eq!(&job_ends(&url.parse().unwrap()), continuation_reference());
}
