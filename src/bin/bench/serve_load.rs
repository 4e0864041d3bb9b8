//! `wingbeat-bench --serve-load PROGRAM`: `wingbeat serve` under load while a sweep runs. It
//! solves `sweeps/cruise.toml` into a fresh file, then times a sweep of 4131 jobs of like cost
//! on 2 workers, alone and twice more while 20 clients read the pages (the sweeps page and its
//! fragment, the finished and the running sweep's pages and fragments, a condition, a
//! solution): once each client asking every 100 ms, once back to back. At the start of the
//! first it has the 20 clients make 50 requests each, and reports each page's median and
//! 99th-percentile time and the CPU the server and the clients took.

use std::io::BufRead;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Concurrent clients and the requests each makes.
const CLIENTS: usize = 20;
const REQUESTS: usize = 50;

/// One GET, its time, seconds, and its status.
async fn get(address: &str, token: &str, path: &str) -> (f64, u16) {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let begin = Instant::now();
    let mut stream = tokio::net::TcpStream::connect(address)
        .await
        .expect("connect");
    let request = format!(
        "GET {path} HTTP/1.1\r\nHost: {address}\r\nAuthorization: token {token}\r\nConnection: close\r\n\r\n"
    );
    stream.write_all(request.as_bytes()).await.expect("request");
    let mut reply = Vec::new();
    stream.read_to_end(&mut reply).await.expect("reply");
    let status = String::from_utf8_lossy(&reply[..reply.len().min(16)])
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    (begin.elapsed().as_secs_f64(), status)
}

/// How long each client asks.
enum Load {
    /// This many requests each.
    Requests(usize),
    /// For this long.
    For(Duration),
}

/// The clients' requests, cycling over `pages` (client `c`'s request `r` is page
/// `(c + r) mod pages`), with `pause` between one client's requests: each client's (page,
/// seconds, status).
async fn load(
    address: &str,
    token: &str,
    pages: &[(&str, String)],
    how: Load,
    pause: Option<Duration>,
) -> Vec<Vec<(usize, f64, u16)>> {
    let begin = Instant::now();
    let mut clients = Vec::new();
    for client in 0..CLIENTS {
        let (address, token) = (address.to_string(), token.to_string());
        let paths: Vec<String> = pages.iter().map(|(_, p)| p.clone()).collect();
        let until = match how {
            Load::Requests(n) => (Some(n), None),
            Load::For(d) => (None, Some(d)),
        };
        clients.push(tokio::spawn(async move {
            let mut times = Vec::new();
            for request in 0.. {
                if until.0.is_some_and(|n| request >= n)
                    || until.1.is_some_and(|d| begin.elapsed() >= d)
                {
                    break;
                }
                let page = (client + request) % paths.len();
                let (seconds, status) = get(&address, &token, &paths[page]).await;
                times.push((page, seconds, status));
                if let Some(pause) = pause {
                    tokio::time::sleep(pause).await;
                }
            }
            times
        }));
    }
    let mut all = Vec::new();
    for client in clients {
        all.push(client.await.expect("client"));
    }
    all
}

/// CPU time a process has used, s (its user and system time from `/proc/PID/stat`).
fn cpu_seconds(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    // The fields after the command's name (which is in parentheses and may hold spaces).
    let fields: Vec<&str> = stat
        .rsplit_once(')')
        .map_or("", |(_, rest)| rest)
        .split_whitespace()
        .collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    // utime and stime are the 14th and 15th fields of the whole line: 12 and 13 after it.
    // SAFETY: `sysconf` reads a constant of the system.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
    (ticks(11) + ticks(12)) / hz
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() as f64 - 1.0) * p).round() as usize]
}

/// A sweep of 17 conditions of like cost (8 to 12 m/s, distributed power; 4131 jobs), run
/// while the pages are read: its wall time, alone and under load, is the load's cost.
const RUNNING_SWEEP: &str = "[grid]\nspeed_mps = { from = 8, to = 12, step = 0.25 }\nclimb_deg = 0\n\
     [model]\npower = \"distributed\"\n";

/// The rows of the measurement.
pub fn rows(program: &Path) -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("wingbeat-serve-load-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let db = dir.join("load.db");
    let run = |sweep: &Path| {
        let mut command = Command::new(program);
        command
            .args(["sweep", "run"])
            .arg(sweep)
            .arg("--db")
            .arg(&db)
            .args(["--workers", "2"])
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        command
    };
    let running = |name: &str| {
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(&file, format!("name = \"{name}\"\n{RUNNING_SWEEP}")).expect("sweep file");
        file
    };
    println!("serve under load: solving sweeps/cruise.toml first, then the running sweep alone");
    assert!(
        run(&root.join("sweeps/cruise.toml"))
            .status()
            .expect("run")
            .success()
    );
    let begin = Instant::now();
    assert!(run(&running("alone")).status().expect("run").success());
    let alone_s = begin.elapsed().as_secs_f64();
    let (mut server, address, token) = start_server(program, &db);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime");
    let pages_of = |sweep: &str| -> Vec<(&'static str, String)> {
        vec![
            ("sweeps", "/".to_string()),
            ("sweeps table (refresh)", "/fragment/sweeps".to_string()),
            ("finished sweep (14,823 jobs)", "/sweep/cruise".to_string()),
            ("running sweep", format!("/sweep/{sweep}")),
            (
                "running sweep's figure (refresh)",
                format!("/fragment/sweep/{sweep}"),
            ),
            (
                "condition (243 runs)",
                "/sweep/cruise/condition/30".to_string(),
            ),
            ("solution (animated)", "/solution/7000".to_string()),
        ]
    };
    let (server_pid, own_pid) = (server.id(), std::process::id());
    let mut burst = None;
    let mut under_load = Vec::new();
    for (name, pause) in [
        ("paced", Some(Duration::from_millis(100))),
        ("back-to-back", None),
    ] {
        let pages = pages_of(name);
        let begin = Instant::now();
        let mut sweep = run(&running(name)).spawn().expect("running sweep");
        std::thread::sleep(Duration::from_secs(2));
        // Each page once, as its first reader would: the load measures pages that are drawn.
        runtime.block_on(async {
            for (_, path) in &pages {
                get(&address, &token, path).await;
            }
        });
        if burst.is_none() {
            // The burst: 20 clients × 50 requests back to back, for each page's times.
            let cpu = (cpu_seconds(server_pid), cpu_seconds(own_pid));
            let start = Instant::now();
            let times = runtime.block_on(load(
                &address,
                &token,
                &pages,
                Load::Requests(REQUESTS),
                None,
            ));
            let seconds = start.elapsed().as_secs_f64();
            let cpu = (
                cpu_seconds(server_pid) - cpu.0,
                cpu_seconds(own_pid) - cpu.1,
            );
            burst = Some((pages.clone(), times, seconds, cpu));
        }
        // Then the same clients until the sweep ends.
        let mut requests = 0;
        while sweep.try_wait().expect("sweep").is_none() {
            let served = runtime.block_on(load(
                &address,
                &token,
                &pages,
                Load::For(Duration::from_secs(2)),
                pause,
            ));
            requests += served.iter().map(Vec::len).sum::<usize>();
        }
        let seconds = begin.elapsed().as_secs_f64();
        under_load.push((pause, seconds, requests as f64 / (seconds - 2.0)));
    }
    let _ = server.kill();
    let _ = server.wait();
    let _ = std::fs::remove_dir_all(&dir);
    measured_rows(burst.expect("a burst"), alone_s, under_load)
}

/// Pages, their times, the burst's seconds and the server's and the clients' CPU seconds.
type Burst = (
    Vec<(&'static str, String)>,
    Vec<Vec<(usize, f64, u16)>>,
    f64,
    (f64, f64),
);

/// `wingbeat serve` on `db`, once it prints its address: the child, `127.0.0.1:PORT` and the
/// token.
fn start_server(program: &Path, db: &Path) -> (std::process::Child, String, String) {
    let mut server = Command::new(program)
        .args(["serve", "--port", "0", "--db"])
        .arg(db)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("serve");
    let mut line = String::new();
    std::io::BufReader::new(server.stdout.take().expect("stdout"))
        .read_line(&mut line)
        .expect("address");
    let url = line
        .split_whitespace()
        .find(|w| w.starts_with("http://"))
        .expect("an address");
    let (address, token) = url
        .trim_start_matches("http://")
        .split_once("/?token=")
        .expect("a token");
    let (address, token) = (address.to_string(), token.to_string());
    (server, address, token)
}

/// The rows of the measurement from the burst, the sweep's time alone and its times under
/// load.
fn measured_rows(
    burst: Burst,
    alone_s: f64,
    under_load: Vec<(Option<Duration>, f64, f64)>,
) -> Vec<(String, String)> {
    let (pages, times, load_s, (server_cpu, own_cpu)) = burst;
    let mut rows = Vec::new();
    let all: Vec<(usize, f64, u16)> = times.into_iter().flatten().collect();
    let failed = all.iter().filter(|(_, _, status)| *status != 200).count();
    for (k, (name, _)) in pages.iter().enumerate() {
        let mut of: Vec<f64> = all
            .iter()
            .filter(|(p, _, _)| *p == k)
            .map(|(_, s, _)| *s)
            .collect();
        of.sort_by(f64::total_cmp);
        rows.push((
            format!("`serve` under {CLIENTS} clients × {REQUESTS} requests during a sweep: {name}"),
            format!(
                "p50 {:.0} ms, p99 {:.0} ms ({} requests)",
                1e3 * percentile(&of, 0.5),
                1e3 * percentile(&of, 0.99),
                of.len()
            ),
        ));
    }
    rows.push((
        format!("`serve` under load: the {} requests", all.len()),
        format!(
            "{load_s:.1} s ({:.0} requests/s), {failed} not answered 200; the server's CPU {:.2} ms a request, the clients' {:.2} ms",
            all.len() as f64 / load_s,
            1e3 * server_cpu / all.len() as f64,
            1e3 * own_cpu / all.len() as f64
        ),
    ));
    rows.push((
        "a sweep of 4131 jobs (2 workers on the 2 cores), alone".to_string(),
        format!("{alone_s:.1} s"),
    ));
    for (pause, seconds, requests_per_s) in under_load {
        let how = match pause {
            None => "back to back".to_string(),
            Some(p) => format!("each a request every {} ms", p.as_millis()),
        };
        rows.push((
            format!("the same sweep while {CLIENTS} clients read the pages, {how}"),
            format!(
                "{seconds:.1} s ({:+.0}%) at {requests_per_s:.0} requests/s",
                100.0 * (seconds / alone_s - 1.0)
            ),
        ));
    }
    rows
}
