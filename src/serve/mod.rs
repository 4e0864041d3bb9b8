//! `wingbeat serve`: a local web page over the store, read only. Server-side HTML (maud, which
//! escapes everything it splices), the project's own SVG figures and drawings, and one small
//! script of its own that refreshes the parts of a page that follow a running sweep.
//!
//! Files: `guard.rs` (who may ask: the Host and Origin checks, the server's token, the
//! security headers), `pages.rs` (the pages, each from the store's typed reads), `chart.rs`
//! (the power curve and the budget's bars), `cache.rs` (pages kept until their sweep
//! changes), `assets/` (the script and the style sheet, served from the program itself).
//!
//! The pages read through a pool of [`PAGE_CONNECTIONS`] read-only connections and the SQL
//! box through [`QUERY_CONNECTIONS`] more, so that a slow query never holds a page up. A
//! query is cut at [`ROW_LIMIT`] rows, [`RESPONSE_LIMIT_BYTES`] of values and
//! [`QUERY_TIME_LIMIT`], and no value it makes may be larger than
//! [`crate::store::VALUE_LIMIT_BYTES`]; each limit ends that query alone.

mod cache;
mod chart;
mod guard;
mod pages;

pub use guard::{Guard, new_token};

use crate::store::{Location, ReadLimits, Store};
use axum::Router;
use axum::routing::get;
use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;
use std::time::Duration;

/// Rows the SQL box shows at most.
pub const ROW_LIMIT: usize = 1000;
/// Bytes of values the SQL box shows at most (text by its length, a number as 8).
pub const RESPONSE_LIMIT_BYTES: usize = 4 * 1024 * 1024;
/// How long the SQL box's statement may run.
pub const QUERY_TIME_LIMIT: Duration = Duration::from_secs(5);
/// Read-only connections of the pages: each page makes a few short reads, and several
/// pages are read side by side (docs/speed.md has the page's times under load).
pub const PAGE_CONNECTIONS: u32 = 4;
/// Read-only connections of the SQL box: at most this many user queries run at once, beside
/// the pages, never in their place.
pub const QUERY_CONNECTIONS: u32 = 2;
/// A runner whose heartbeat is older than this is stale (the runner's own default).
const STALE_AFTER: Duration = Duration::from_secs(120);

/// The SQL box's limits.
pub const QUERY_LIMITS: ReadLimits = ReadLimits {
    rows: ROW_LIMIT,
    bytes: RESPONSE_LIMIT_BYTES,
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_remote_bind_needs_allow_remote() {
        let listen = |bind: &str, allow_remote| Listen {
            bind: bind.parse().unwrap(),
            port: 8000,
            allow_remote,
        };
        assert!(check_bind(&listen("127.0.0.1", false)).is_ok());
        assert!(check_bind(&listen("::1", false)).is_ok());
        let refused = check_bind(&listen("0.0.0.0", false)).unwrap_err();
        let message = refused.message(crate::Interface::CommandLine);
        assert!(
            message.contains("--allow-remote") && message.contains("ssh -L 8000:127.0.0.1:8000"),
            "{message}"
        );
        assert!(check_bind(&listen("0.0.0.0", true)).is_ok());
    }
}

/// Where to listen.
#[derive(Debug, Clone, Copy)]
pub struct Listen {
    /// The address to bind.
    pub bind: IpAddr,
    /// The port (0 for any free one).
    pub port: u16,
    /// Whether a non-loopback address is allowed.
    pub allow_remote: bool,
}

/// Refuses a non-loopback address without `allow_remote`: anyone who can reach the port and
/// has the token can read the whole database.
pub fn check_bind(listen: &Listen) -> crate::Result<()> {
    if listen.bind.is_loopback() || listen.allow_remote {
        return Ok(());
    }
    Err(crate::input::InputError::argument(
        "bind",
        format!(
            "{} is not a loopback address; anyone who can reach it and has the page's token can \
             read the whole database. Reach it from a laptop through \
             `ssh -L {port}:127.0.0.1:{port} HOST` instead, or pass --allow-remote to bind it anyway",
            listen.bind,
            port = listen.port
        ),
    )
    .into())
}

/// Where a started server listens, and the address that opens it (with its token).
#[derive(Debug, Clone)]
pub struct Serving {
    /// The bound address.
    pub address: SocketAddr,
    /// The server's token.
    pub token: String,
}

impl Serving {
    /// The address to open in a browser: the first visit carries the token, which the page
    /// then keeps in a cookie of this server's own.
    pub fn url(&self) -> String {
        format!("http://{}/?token={}", self.address, self.token)
    }
}

/// What every handler shares: the read-only stores of the pages and of the SQL box, the
/// cache of drawn pages, and how the database is named on a page (its file name: a page
/// shows no path of the machine it runs on).
#[derive(Clone)]
pub(crate) struct Served {
    pages: Arc<Store>,
    queries: Arc<Store>,
    cache: Arc<cache::Cache>,
    definitions: Arc<cache::Definitions>,
    shown: Arc<Shown>,
}

impl Served {
    /// A number that changes whenever a SQLite file is written: the sizes and modification
    /// times of the file and of its write-ahead log, which every commit (and every runner's
    /// heartbeat) changes, read without a query. `None` on PostgreSQL.
    pub(crate) fn file_version(&self) -> Option<i64> {
        let crate::store::Location::Sqlite(path) = self.pages.location() else {
            return None;
        };
        let mut log = path.clone().into_os_string();
        log.push("-wal");
        let stamp = |p: &std::path::Path| {
            std::fs::metadata(p).ok().map_or((0, 0), |m| {
                let modified = m
                    .modified()
                    .ok()
                    .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
                    .map_or(0, |d| d.as_nanos() as u64);
                (m.len(), modified)
            })
        };
        let (file, log) = (stamp(path), stamp(std::path::Path::new(&log)));
        let mixed = [file.0, file.1, log.0, log.1]
            .iter()
            .fold(0xcbf2_9ce4_8422_2325u64, |h, x| {
                (h ^ x).wrapping_mul(0x0100_0000_01b3)
            });
        Some(mixed as i64)
    }
}

/// How the database's location is shown on a page: every form of its location that a
/// message may carry, replaced by its bare name.
pub(crate) struct Shown {
    forms: Vec<String>,
    name: String,
}

impl Shown {
    fn of(location: &Location) -> Self {
        let mut forms = vec![location.to_string()];
        let name = match location {
            Location::Sqlite(path) => {
                if let Ok(absolute) = std::fs::canonicalize(path) {
                    forms.push(absolute.display().to_string());
                }
                forms.push(path.display().to_string());
                path.file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "the database".to_string())
            }
            Location::Postgres(_) => "the database".to_string(),
        };
        // Longest first, so that a path is replaced whole before a part of it.
        forms.sort_by_key(|f| std::cmp::Reverse(f.len()));
        forms.retain(|f| !f.is_empty());
        Self { forms, name }
    }

    /// `message` with the database's location replaced by its name.
    pub(crate) fn redact(&self, message: &str) -> String {
        let mut out = message.to_string();
        for form in &self.forms {
            out = out.replace(form.as_str(), &self.name);
        }
        out
    }
}

/// The page's routes over the read-only stores `pages` and `queries` (the same database),
/// every request checked by `guard`.
pub fn router(pages: Store, queries: Store, guard: Guard) -> Router {
    let shown = Arc::new(Shown::of(pages.location()));
    let served = Served {
        pages: Arc::new(pages),
        queries: Arc::new(queries),
        cache: Arc::new(cache::Cache::default()),
        definitions: Arc::new(cache::Definitions::default()),
        shown,
    };
    Router::new()
        .route("/", get(pages::sweeps_page))
        .route("/fragment/sweeps", get(pages::sweeps_fragment))
        .route("/sweep/{name}", get(pages::sweep_page))
        .route("/fragment/sweep/{name}", get(pages::sweep_fragment))
        .route("/sweep/{name}/figures", get(pages::figures_page))
        .route(
            "/sweep/{name}/condition/{index}",
            get(pages::condition_page),
        )
        .route("/solution/{id}", get(pages::solution_page))
        .route("/query", get(pages::query_page))
        .route("/query.csv", get(pages::query_csv))
        .route("/static/wingbeat.js", get(pages::script))
        .route("/static/wingbeat.css", get(pages::style))
        .fallback(pages::not_found)
        .with_state(served)
        .layer(axum::middleware::from_fn_with_state(
            Arc::new(guard),
            guard::check,
        ))
}

/// Opens `location` read only (refusing a damaged file) and serves it until Ctrl-C, SIGTERM or
/// SIGHUP; `ready` hears where it listens and its token (`token`, or a new one when `None`).
pub async fn serve(
    location: &Location,
    listen: Listen,
    token: Option<String>,
    ready: impl FnOnce(&Serving),
) -> crate::Result<()> {
    check_bind(&listen)?;
    let pages = Store::open_read_only_with(location, PAGE_CONNECTIONS).await?;
    pages
        .refuse_if_damaged(crate::store::QUERY_CHECK_LIMIT_BYTES)
        .await?;
    let queries = Store::open_read_only_with(location, QUERY_CONNECTIONS).await?;
    let listener = tokio::net::TcpListener::bind((listen.bind, listen.port))
        .await
        .map_err(|e| {
            crate::input::InputError::argument(
                "port",
                format!("cannot listen on {}:{}: {e}", listen.bind, listen.port),
            )
        })?;
    let address = listener.local_addr().map_err(crate::Error::Server)?;
    let serving = Serving {
        address,
        token: token.unwrap_or_else(new_token),
    };
    let guard = Guard::new(&serving.token, address, listen.allow_remote);
    ready(&serving);
    let served = axum::serve(listener, router(pages, queries, guard))
        .with_graceful_shutdown(stopped())
        .await;
    served.map_err(crate::Error::Server)
}

/// Ctrl-C, SIGTERM or SIGHUP.
async fn stopped() {
    use tokio::signal::unix::{SignalKind, signal};
    let mut term = signal(SignalKind::terminate()).ok();
    let mut hangup = signal(SignalKind::hangup()).ok();
    let on = async |s: &mut Option<tokio::signal::unix::Signal>| match s {
        Some(s) => {
            s.recv().await;
        }
        None => std::future::pending::<()>().await,
    };
    tokio::select! {
        _ = tokio::signal::ctrl_c() => {}
        _ = on(&mut term) => {}
        _ = on(&mut hangup) => {}
    }
}
