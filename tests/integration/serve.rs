//! `wingbeat serve` under abuse, over plain HTTP: a query that hits a limit ends alone and
//! every page keeps answering; another site, a foreign Host or a request without the token
//! is refused; every response carries the security headers; and no page shows a path of the
//! machine.

use crate::util::{TestCommand, write_sweep};
use std::io::{BufRead, Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::Child;
use std::time::Duration;

/// A coarse sweep of three conditions (96 jobs), quick to solve.
const SERVED_SWEEP: &str = r#"name = "served"
[grid]
speed_mps = [0, 10, 16]
climb_deg = 0
[problem]
levels = 2
[model]
time_steps = 100
strips = 8
"#;

/// A running `wingbeat serve`, killed when dropped.
pub struct Server {
    child: Child,
    /// `127.0.0.1:PORT`.
    pub address: String,
    /// The server's token.
    pub token: String,
}

/// One HTTP response.
#[derive(Debug)]
pub struct Reply {
    pub status: u16,
    /// Header names in lower case.
    pub headers: Vec<(String, String)>,
    pub body: String,
}

impl Reply {
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }
}

impl Server {
    /// `wingbeat serve --port 0 --db DB ARGS`, once it prints its address.
    pub fn start(db: &Path, args: &[&str]) -> Self {
        let mut command = TestCommand::new(&["serve", "--port", "0"]).db(db);
        for arg in args {
            command = command.arg(arg);
        }
        let mut child = command.spawn();
        let mut line = String::new();
        std::io::BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let url = line
            .split_whitespace()
            .find(|w| w.starts_with("http://"))
            .unwrap_or_else(|| panic!("no address in `{line}`"));
        let rest = url.trim_start_matches("http://");
        let (address, query) = rest.split_once("/?token=").unwrap();
        Self {
            child,
            address: address.to_string(),
            token: query.trim().to_string(),
        }
    }

    /// `GET path` with the token in a header, and `headers` (a `Host` given there replaces
    /// the server's own).
    pub fn get(&self, path: &str, headers: &[(&str, &str)]) -> Reply {
        let authorization = format!("token {}", self.token);
        let mut all = vec![("Authorization", authorization.as_str())];
        all.extend_from_slice(headers);
        self.request(path, &all)
    }

    /// `GET path` with exactly `headers` (and the server's `Host` unless given).
    pub fn request(&self, path: &str, headers: &[(&str, &str)]) -> Reply {
        let mut stream = TcpStream::connect(&self.address).unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(60)))
            .unwrap();
        let mut text = format!("GET {path} HTTP/1.1\r\nConnection: close\r\n");
        if !headers.iter().any(|(n, _)| n.eq_ignore_ascii_case("host")) {
            text += &format!("Host: {}\r\n", self.address);
        }
        for (name, value) in headers {
            text += &format!("{name}: {value}\r\n");
        }
        text += "\r\n";
        stream.write_all(text.as_bytes()).unwrap();
        let mut raw = Vec::new();
        stream.read_to_end(&mut raw).unwrap();
        parse(&raw)
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn parse(raw: &[u8]) -> Reply {
    let split = raw
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("a header block");
    let head = String::from_utf8_lossy(&raw[..split]).into_owned();
    let mut lines = head.lines();
    let status = lines.next().unwrap().split_whitespace().nth(1).unwrap();
    let headers: Vec<(String, String)> = lines
        .filter_map(|l| l.split_once(':'))
        .map(|(n, v)| (n.trim().to_ascii_lowercase(), v.trim().to_string()))
        .collect();
    let mut body = raw[split + 4..].to_vec();
    if headers
        .iter()
        .any(|(n, v)| n == "transfer-encoding" && v.contains("chunked"))
    {
        body = dechunk(&body);
    }
    Reply {
        status: status.parse().unwrap(),
        headers,
        body: String::from_utf8_lossy(&body).into_owned(),
    }
}

fn dechunk(mut body: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    loop {
        let line_end = body.windows(2).position(|w| w == b"\r\n").unwrap();
        let size = usize::from_str_radix(
            String::from_utf8_lossy(&body[..line_end])
                .split(';')
                .next()
                .unwrap()
                .trim(),
            16,
        )
        .unwrap();
        body = &body[line_end + 2..];
        if size == 0 {
            return out;
        }
        out.extend_from_slice(&body[..size]);
        body = &body[size + 2..];
    }
}

/// `q`, percent-encoded for a query string.
pub fn encoded(q: &str) -> String {
    q.bytes()
        .map(|b| {
            if b.is_ascii_alphanumeric() || b"-_.~".contains(&b) {
                (b as char).to_string()
            } else {
                format!("%{b:02X}")
            }
        })
        .collect()
}

/// A database with the served sweep solved, in `dir`.
fn served_database(dir: &Path) -> std::path::PathBuf {
    let db = dir.join("served.db");
    let sweep = write_sweep(dir, SERVED_SWEEP);
    TestCommand::new(&["sweep", "run"])
        .arg(&sweep)
        .db(&db)
        .expect_success();
    db
}

/// Every page of the served sweep, which must each answer 200.
fn pages(server: &Server) -> Vec<String> {
    let solution = server.get("/sweep/served", &[]);
    let id = solution
        .body
        .split("href=\"/solution/")
        .nth(1)
        .and_then(|rest| rest.split('"').next())
        .expect("the sweep page links a solution")
        .to_string();
    [
        "/".to_string(),
        "/fragment/sweeps".to_string(),
        "/sweep/served".to_string(),
        "/fragment/sweep/served".to_string(),
        "/sweep/served/figures".to_string(),
        "/sweep/served/condition/0".to_string(),
        "/sweep/served/condition/1".to_string(),
        format!("/solution/{id}"),
        "/query?sql=SELECT%201".to_string(),
        "/query.csv?sql=SELECT%201".to_string(),
        "/static/wingbeat.js".to_string(),
        "/static/wingbeat.css".to_string(),
    ]
    .to_vec()
}

#[test]
fn a_query_that_hits_a_limit_ends_alone_and_every_page_keeps_answering() {
    let dir = tempfile::tempdir().unwrap();
    let db = served_database(dir.path());
    let server = Server::start(&db, &[]);
    let endless = encoded(
        "WITH RECURSIVE r(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM r) SELECT COUNT(*) FROM r",
    );
    let paths = pages(&server);
    for round in 0..2 {
        let reply = server.get(&format!("/query?sql={endless}"), &[]);
        assert_eq!(reply.status, 200, "{reply:?}");
        assert!(
            reply.body.contains("longer than its limit of 5 s"),
            "the message names the page's own limit: {}",
            reply.body
        );
        // Each page, several times, so that every connection of the pools is used.
        for _ in 0..3 {
            for path in &paths {
                let reply = server.get(path, &[]);
                assert_eq!(reply.status, 200, "round {round}, {path}: {}", reply.body);
            }
        }
    }
}

#[test]
fn one_function_cannot_defeat_the_limits() {
    let dir = tempfile::tempdir().unwrap();
    let db = served_database(dir.path());
    let server = Server::start(&db, &[]);
    for bomb in [
        "SELECT length(zeroblob(1e9))",
        "SELECT printf('%.*c', 400000000, 'x')",
        "SELECT randomblob(1e9)",
        "SELECT replace(printf('%.*c', 10000000, 'x'), 'x', 'xxxxxxxxxx')",
    ] {
        let reply = server.get(&format!("/query?sql={}", encoded(bomb)), &[]);
        assert_eq!(reply.status, 200, "{bomb}");
        assert!(
            reply
                .body
                .contains("larger than the limit of 16 MB on one value"),
            "{bomb}: {}",
            &reply.body[reply.body.len().saturating_sub(600)..]
        );
    }
    // Many values within the one-value limit stop at the response's limit.
    let many = encoded(
        "WITH RECURSIVE r(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM r LIMIT 50) \
         SELECT printf('%.*c', 1000000, 'x') FROM r",
    );
    let reply = server.get(&format!("/query?sql={many}"), &[]);
    assert_eq!(reply.status, 200);
    assert!(
        reply
            .body
            .contains("4 rows (the rows within the limit of 4 MB)"),
        "{}",
        &reply.body[..reply.body.len().min(2000)]
    );
    assert!(reply.body.len() < 6 * 1024 * 1024, "{}", reply.body.len());
    let csv = server.get(&format!("/query.csv?sql={many}"), &[]);
    assert!(csv.body.len() < 6 * 1024 * 1024, "{}", csv.body.len());
    assert_eq!(server.get("/sweep/served", &[]).status, 200);
}

#[test]
fn another_site_a_foreign_host_or_no_token_is_refused_and_every_reply_is_guarded() {
    let dir = tempfile::tempdir().unwrap();
    let db = served_database(dir.path());
    let server = Server::start(&db, &[]);
    let sql = format!("/query?sql={}", encoded("SELECT name FROM sweeps"));
    let ok = server.get(&sql, &[]);
    assert_eq!(ok.status, 200);
    assert!(
        ok.body.contains("<td class=\"text\">served</td>"),
        "{}",
        ok.body
    );
    let token_query = format!("{sql}&token={}", server.token);
    let refusals = [
        (
            server.request(&sql, &[]),
            "needs its token",
            "no token at all",
        ),
        (
            server.request(&sql, &[("Authorization", "token 0123456789abcdef")]),
            "needs its token",
            "a wrong token",
        ),
        (
            server.request(&token_query, &[("Host", "evil.example")]),
            "not this server's address",
            "a DNS-rebinding host",
        ),
        (
            server.request(&token_query, &[("Origin", "http://evil.example")]),
            "another site",
            "a foreign Origin",
        ),
        (
            server.request(&sql, &[("Sec-Fetch-Site", "cross-site")]),
            "another page",
            "an <img> of another site",
        ),
        (
            server.request(
                &sql,
                &[
                    ("Sec-Fetch-Site", "same-site"),
                    (
                        "Cookie",
                        &format!(
                            "wingbeat_token_{}={}",
                            server.address.rsplit(':').next().unwrap(),
                            server.token
                        ),
                    ),
                ],
            ),
            "another page",
            "a page of another port on this machine, which the cookie would reach",
        ),
    ];
    for (reply, says, case) in &refusals {
        assert_eq!(reply.status, 403, "{case}: {reply:?}");
        assert!(reply.body.contains(says), "{case}: {}", reply.body);
        assert!(!reply.body.contains("served"), "{case} reads nothing");
    }
    // The token in the address sets the page's cookie, with which the page answers.
    let first = server.request(&format!("/?token={}", server.token), &[]);
    assert_eq!(first.status, 200);
    let cookie = first.header("set-cookie").expect("a cookie").to_string();
    assert!(
        cookie.contains("HttpOnly") && cookie.contains("SameSite=Strict"),
        "{cookie}"
    );
    let pair = cookie.split(';').next().unwrap();
    let with_cookie = server.request(&sql, &[("Cookie", pair), ("Sec-Fetch-Site", "same-origin")]);
    assert_eq!(with_cookie.status, 200);
    // Every reply, refused or not, carries the security headers.
    for reply in refusals
        .iter()
        .map(|(r, _, _)| r)
        .chain([&ok, &first, &with_cookie])
    {
        let csp = reply.header("content-security-policy").unwrap_or("");
        assert!(
            csp.contains("default-src 'none'") && csp.contains("script-src 'self'"),
            "{csp}"
        );
        assert!(!csp.contains("unsafe-inline"), "{csp}");
        assert_eq!(reply.header("x-content-type-options"), Some("nosniff"));
        assert_eq!(reply.header("x-frame-options"), Some("DENY"));
        assert_eq!(reply.header("cache-control"), Some("no-store"));
    }
    // No page has an inline script for the policy to refuse.
    assert!(!ok.body.contains("<script>"), "{}", ok.body);
    // An error page names the database by its file name, never by its path.
    let absolute = std::fs::canonicalize(&db).unwrap();
    let folder = absolute.parent().unwrap().display().to_string();
    for path in [
        "/sweep/nothing",
        "/solution/999999",
        "/query?sql=SELECT%20*%20FROM%20nothing",
    ] {
        let reply = server.get(path, &[]);
        assert!(!reply.body.contains(&folder), "{path}: {}", reply.body);
        assert!(
            reply.body.contains("served.db") || reply.status == 200,
            "{path}: {}",
            reply.body
        );
    }
    assert_eq!(server.get("/sweep/nothing", &[]).status, 404);
}

#[test]
fn allow_remote_warns_on_every_start() {
    let dir = tempfile::tempdir().unwrap();
    let db = served_database(dir.path());
    let mut server = Server::start(&db, &["--bind", "127.0.0.1", "--allow-remote"]);
    let _ = server.child.kill();
    let mut stderr = String::new();
    server
        .child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    assert!(
        stderr.contains("--allow-remote") && stderr.contains("can read the whole database"),
        "{stderr}"
    );
}

#[test]
fn identical_runs_of_a_condition_are_one_row_with_their_count() {
    let dir = tempfile::tempdir().unwrap();
    let db = served_database(dir.path());
    let server = Server::start(&db, &[]);
    // The hover: every start that converges reaches the same optimum.
    let hover = server.get("/sweep/served/condition/0", &[]);
    assert_eq!(hover.status, 200);
    let converged: i64 = crate::util::query_first(
        &db,
        "SELECT COUNT(*) FROM solutions_view WHERE sweep = 'served' AND condition_index = 0",
    )
    .parse()
    .unwrap();
    let rows = hover.body.matches("<td class=\"count\">").count();
    assert!(
        rows < converged as usize,
        "{rows} rows for {converged} runs"
    );
    let counts: i64 = hover
        .body
        .split("<td class=\"count\">")
        .skip(1)
        .map(|rest| rest.split('<').next().unwrap().parse::<i64>().unwrap())
        .sum();
    assert_eq!(counts, converged, "every run is counted once");
}
