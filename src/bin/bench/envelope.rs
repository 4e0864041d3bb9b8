//! `wingbeat-bench --envelope PROGRAM [--postgres URL]`: the design card's whole envelope
//! (`sweeps/envelope.toml`, 8.8 million jobs) in a SQLite file and, given a URL, in PostgreSQL:
//! the expansion's time and peak memory, the file's size, `sweep status` on it, the time to the
//! first claimed job, and claim-and-commit rates of several runners at once; and what the
//! failures of `sweeps/envelope-coarse.toml` cost beside its converged jobs.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};
use wingbeat::optimise::{RunReason, RunResult, with_paper_asymmetry};
use wingbeat::store::{JobOutcome, Location, Store};

/// The rows this measurement adds to the table.
pub fn rows(program: &Path, postgres: Option<&str>) -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let envelope = root.join("sweeps/envelope.toml");
    let dir = std::env::temp_dir().join(format!("wingbeat-envelope-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let db = dir.join("envelope.db");
    let mut rows = Vec::new();

    let begin = Instant::now();
    run(
        program,
        &["sweep", "expand", path(&envelope), "--db", path(&db)],
    );
    let expand_s = begin.elapsed().as_secs_f64();
    let peak_mb = children_peak_memory_kb() as f64 / 1024.0;
    let jobs = 8_821_143.0;
    rows.push((
        "`sweeps/envelope.toml` expanded into SQLite: 36 301 conditions, 8 821 143 jobs".into(),
        format!(
            "{expand_s:.1} s ({:.0} jobs/s), {peak_mb:.0} MB peak memory",
            jobs / expand_s
        ),
    ));
    let bytes = std::fs::metadata(&db).expect("the database").len() as f64;
    let log_left = Path::new(&format!("{}-wal", db.display())).exists();
    rows.push((
        "its SQLite file, the log checkpointed into it".into(),
        format!(
            "{:.2} GB ({:.0} MB per million jobs){}",
            bytes / 1e9,
            bytes / 1e6 / (jobs / 1e6),
            if log_left {
                "; A LOG WAS LEFT"
            } else {
                "; no log left beside it"
            }
        ),
    ));
    let status_s = median_of(3, || {
        run(program, &["sweep", "status", "--db", path(&db)]);
    });
    rows.push((
        "`sweep status` on it".into(),
        format!("{:.0} ms", status_s * 1e3),
    ));
    let first_s = first_claim(program, &envelope, &db);
    rows.push((
        "`sweep run` on it: from the command's start to the first claimed job".into(),
        format!("{first_s:.1} s (nearly all of it SQLite's quick check of the whole file before writing)"),
    ));
    let sqlite_rate = claim_and_commit(&Location::Sqlite(db.clone()), 2);
    rows.push((
        "2 runners at once claiming and committing on it, batches of 64 (SQLite)".into(),
        format!("{sqlite_rate:.0} jobs/s"),
    ));
    let (page, slowest_s) = serve_pages(program, &db);
    rows.push((
        "`wingbeat serve` on it: the slowest of the sweeps, sweep, condition and solution pages"
            .into(),
        format!(
            "{:.0} ms ({page}; median of 3 each, no index added for the pages)",
            slowest_s * 1e3
        ),
    ));
    if let Some(url) = postgres {
        let location: Location = url.parse().expect("--postgres URL");
        let begin = Instant::now();
        run(program, &["sweep", "expand", path(&envelope), "--db", url]);
        let pg_expand_s = begin.elapsed().as_secs_f64();
        let pg_bytes = postgres_size(&location);
        rows.push((
            "the same envelope expanded into PostgreSQL".into(),
            format!(
                "{pg_expand_s:.1} s ({:.0} jobs/s); {:.2} GB ({:.0} MB per million jobs)",
                jobs / pg_expand_s,
                pg_bytes / 1e9,
                pg_bytes / 1e6 / (jobs / 1e6)
            ),
        ));
        let pg_status_s = median_of(3, || {
            run(program, &["sweep", "status", "--db", url]);
        });
        rows.push((
            "`sweep status` on it (PostgreSQL)".into(),
            format!("{:.0} ms", pg_status_s * 1e3),
        ));
        let pg_rate = claim_and_commit(&location, 4);
        rows.push((
            "4 runners at once claiming and committing on it, batches of 64 (PostgreSQL)".into(),
            format!("{pg_rate:.0} jobs/s"),
        ));
    }
    let _ = std::fs::remove_dir_all(&dir);
    rows.push(failure_cost(
        program,
        &root.join("sweeps/envelope-coarse.toml"),
    ));
    rows
}

/// Starts `wingbeat serve` on `db`, times a GET of each page (median of 3), and stops it:
/// the slowest page and its time, s.
fn serve_pages(program: &Path, db: &Path) -> (String, f64) {
    use std::io::{BufRead, Read, Write};
    let solution = Command::new(program)
        .args([
            "query",
            "SELECT MIN(solution_id) AS id FROM solutions_view",
            "--csv",
            "--db",
            path(db),
        ])
        .output()
        .expect("run wingbeat query");
    let solution = String::from_utf8_lossy(&solution.stdout)
        .lines()
        .nth(1)
        .unwrap_or("1")
        .to_string();
    let mut server = Command::new(program)
        .args(["serve", "--port", "0", "--db", path(db)])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("run wingbeat serve");
    let mut first_line = String::new();
    std::io::BufReader::new(server.stdout.take().expect("stdout"))
        .read_line(&mut first_line)
        .expect("the address");
    let address = first_line
        .split("http://")
        .nth(1)
        .and_then(|rest| rest.split('/').next())
        .expect("serving … at http://ADDRESS/")
        .to_string();
    let get = |page: &str| {
        let mut stream = std::net::TcpStream::connect(&address).expect("connect");
        write!(
            stream,
            "GET {page} HTTP/1.1\r\nHost: {address}\r\nConnection: close\r\n\r\n"
        )
        .expect("request");
        let mut response = String::new();
        stream.read_to_string(&mut response).expect("response");
        assert!(
            response.starts_with("HTTP/1.1 200"),
            "{page}: {}",
            response.lines().next().unwrap_or("")
        );
    };
    let pages = [
        "/".to_string(),
        "/sweep/envelope".to_string(),
        "/sweep/envelope/condition/0".to_string(),
        format!("/solution/{solution}"),
    ];
    let slowest = pages
        .iter()
        .map(|page| (page.clone(), median_of(3, || get(page))))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .expect("pages");
    let _ = server.kill();
    let _ = server.wait();
    slowest
}

fn path(p: &Path) -> &str {
    p.to_str().expect("UTF-8 path")
}

/// Runs the program to its end, which must succeed.
fn run(program: &Path, args: &[&str]) {
    let out = Command::new(program)
        .args(args)
        .output()
        .expect("run wingbeat");
    assert!(
        out.status.success(),
        "wingbeat {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The median wall time of `rounds` calls, s.
fn median_of(rounds: usize, mut f: impl FnMut()) -> f64 {
    let mut times: Vec<f64> = (0..rounds)
        .map(|_| {
            let begin = Instant::now();
            f();
            begin.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[rounds / 2]
}

/// The largest resident set of any child that has ended, KB (`getrusage(RUSAGE_CHILDREN)`).
fn children_peak_memory_kb() -> i64 {
    let mut usage = std::mem::MaybeUninit::<libc::rusage>::uninit();
    // SAFETY: `usage` is a valid place for one `rusage`, filled by a successful call (and only
    // read then).
    let ok = unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, usage.as_mut_ptr()) } == 0;
    // SAFETY: filled by the successful call above.
    if ok {
        unsafe { usage.assume_init() }.ru_maxrss
    } else {
        0
    }
}

/// Starts `sweep run` on the expanded envelope and times it to its first running job, then
/// stops it with Ctrl-C (it commits and exits).
fn first_claim(program: &Path, envelope: &Path, db: &Path) -> f64 {
    let begin = Instant::now();
    let mut child = Command::new(program)
        .args(["sweep", "run", path(envelope), "--db", path(db)])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("sweep run");
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("runtime");
    let location = Location::Sqlite(db.to_path_buf());
    let seconds = loop {
        let running = runtime.block_on(async {
            let store = Store::open_read_only(&location).await.ok()?;
            let rows = store
                .query_rows("SELECT COUNT(*) FROM jobs WHERE state = 'running'")
                .await
                .ok();
            store.close().await.ok();
            rows?.1[0][0].as_i64()
        });
        if running.unwrap_or(0) > 0 {
            break begin.elapsed().as_secs_f64();
        }
        assert!(
            begin.elapsed() < Duration::from_secs(600),
            "no claim in 10 minutes"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let _ = child.wait();
    seconds
}

/// `runners` runners at once, each claiming 64 jobs and committing a made-up converged result
/// for each, for 10 s: jobs written per second, all runners together.
fn claim_and_commit(location: &Location, runners: usize) -> f64 {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(runners)
        .enable_all()
        .build()
        .expect("runtime");
    runtime.block_on(async {
        let sweep = {
            let store = Store::open(location).await.expect("open");
            let sweep = store
                .find_sweep("envelope")
                .await
                .expect("find")
                .expect("the envelope");
            store.close().await.expect("close");
            sweep
        };
        // Opened first: opening a SQLite file for writing checks it whole (seconds here).
        let mut stores = Vec::new();
        for _ in 0..runners {
            stores.push(Store::open(location).await.expect("open"));
        }
        let begin = Instant::now();
        let mut tasks = Vec::new();
        for (runner, store) in stores.into_iter().enumerate() {
            tasks.push(tokio::spawn(async move {
                let id = format!("bench-{runner}");
                store
                    .register_runner(&id, "bench", 0)
                    .await
                    .expect("runner");
                let mut written = 0usize;
                while begin.elapsed() < Duration::from_secs(10) {
                    let jobs = store.claim(sweep.id, &id, 64).await.expect("claim");
                    let outcomes: Vec<JobOutcome> = jobs
                        .iter()
                        .map(|j| JobOutcome {
                            job_id: j.job_id,
                            condition_id: j.condition_id,
                            run: made_up_run(j.start_index),
                            wall_time_s: 0.01,
                            skipped: false,
                        })
                        .collect();
                    written += store.commit(&id, &outcomes).await.expect("commit").written;
                }
                store.unregister_runner(&id).await.expect("unregister");
                store.close().await.expect("close");
                written
            }));
        }
        let mut written = 0;
        for task in tasks {
            written += task.await.expect("runner");
        }
        written as f64 / begin.elapsed().as_secs_f64()
    })
}

/// The database's size on disk, bytes.
fn postgres_size(location: &Location) -> f64 {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("runtime");
    runtime.block_on(async {
        let store = Store::open_read_only(location).await.expect("open");
        let (_, rows) = store
            .query_rows("SELECT pg_database_size(current_database())")
            .await
            .expect("size");
        store.close().await.expect("close");
        rows[0][0].as_f64().unwrap_or(f64::NAN)
    })
}

/// A converged run with plausible numbers.
fn made_up_run(start_index: usize) -> RunResult {
    RunResult {
        start_index,
        start: with_paper_asymmetry([0.0; 5]),
        converged: true,
        reason: RunReason::Converged,
        detail: String::new(),
        variables: with_paper_asymmetry([5.0, 40.0, 10.0, -10.0, 0.5]),
        power_w: 4.0,
        residual_n: [1e-9, -1e-9],
        min_hand_clearance_m: 0.01,
        energy: wingbeat::physics::EnergyBudget {
            flight_power_w: 1.0,
            induced_power_w: 2.0,
            profile_power_w: 1.5,
            aerodynamic_work_w: 3.0,
        },
        iterations: 50,
        evaluations: 51,
        passes: Default::default(),
        restarts: 0,
        infeasibility: None,
    }
}

/// Runs the coarse envelope and compares what its jobs that did not converge cost (the failed
/// ones, the skipped ones and the probes) with its converged jobs, per job.
fn failure_cost(program: &Path, sweep: &Path) -> (String, String) {
    let dir = std::env::temp_dir().join(format!("wingbeat-coarse-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let db: PathBuf = dir.join("coarse.db");
    let begin = Instant::now();
    run(
        program,
        &[
            "sweep",
            "run",
            path(sweep),
            "--db",
            path(&db),
            "--workers",
            "2",
        ],
    );
    let wall_s = begin.elapsed().as_secs_f64();
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("runtime");
    let numbers = runtime.block_on(async {
        let store = Store::open_read_only(&Location::Sqlite(db.clone()))
            .await
            .expect("open");
        let (_, rows) = store
            .query_rows(
                "SELECT \
                 (SELECT COUNT(*) FROM jobs WHERE state = 'done'), \
                 (SELECT SUM(wall_time_s) FROM jobs WHERE state = 'done'), \
                 (SELECT COUNT(*) FROM jobs WHERE state = 'failed'), \
                 (SELECT SUM(wall_time_s) FROM jobs WHERE state = 'failed'), \
                 (SELECT COUNT(*) FROM jobs WHERE state = 'skipped'), \
                 (SELECT SUM(solve_time_s) FROM conditions), \
                 (SELECT COUNT(*) FROM conditions WHERE infeasible_reason IS NOT NULL), \
                 (SELECT COUNT(*) FROM conditions)",
            )
            .await
            .expect("query");
        store.close().await.expect("close");
        rows[0]
            .iter()
            .map(|v| v.as_f64().unwrap_or(0.0))
            .collect::<Vec<f64>>()
    });
    let _ = std::fs::remove_dir_all(&dir);
    let [
        done,
        done_s,
        failed,
        failed_s,
        skipped,
        all_s,
        infeasible,
        conditions,
    ] = numbers[..]
    else {
        panic!("eight numbers");
    };
    let converged = done_s / done;
    let not_converged = (all_s - done_s) / (failed + skipped);
    let ran = failed_s / failed;
    (
        format!(
            "`sweeps/envelope-coarse.toml`, {conditions:.0} conditions of which {infeasible:.0} infeasible, 2 workers"
        ),
        format!(
            "{wall_s:.0} s; per job: converged {:.1} ms, not converged (failed, skipped and the probes) {:.1} ms = {:.1}×; the failed jobs that ran {:.0} ms = {:.1}×",
            converged * 1e3,
            not_converged * 1e3,
            not_converged / converged,
            ran * 1e3,
            ran / converged
        ),
    )
}
