//! Who may ask the page anything, after Jupyter's server: a request is answered only if
//! - its `Host` is the address the server is bound to, or `localhost` (so that a site whose
//!   name a DNS-rebinding attack points at this machine is refused), unless `--allow-remote`;
//! - it comes from no other origin: an `Origin` header, where there is one, is this server's,
//!   and `Sec-Fetch-Site`, where the browser sends it, says the request came from this very
//!   page or from the user (a link typed or clicked elsewhere);
//! - it carries the server's token: in the address (`?token=…`, what `wingbeat serve` prints),
//!   in an `Authorization: token …` header, or in the cookie the page sets on the first visit
//!   (`HttpOnly`, `SameSite=Strict`, named by the port, so that two servers do not share one).
//!
//! Every response carries the security headers: a Content-Security-Policy that allows only
//! the page's own script and style, `nosniff`, no framing, no referrer, and `no-store`, since
//! every page shows results that a running sweep changes.

use axum::extract::{Request, State};
use axum::http::header::{self, HeaderMap, HeaderName, HeaderValue};
use axum::http::{StatusCode, Uri};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use std::net::SocketAddr;
use std::sync::Arc;

/// The page's Content-Security-Policy: its own script and style sheet, images of its own or
/// inline (`data:`, the empty favicon), requests to itself, and nothing else.
pub const CONTENT_SECURITY_POLICY: &str = "default-src 'none'; script-src 'self'; \
     style-src 'self'; img-src 'self' data:; connect-src 'self'; form-action 'self'; \
     frame-ancestors 'none'; base-uri 'none'";

/// The checks of one server.
#[derive(Debug, Clone)]
pub struct Guard {
    token: String,
    cookie: String,
    /// The `Host` values accepted; `None` accepts any (`--allow-remote`).
    hosts: Option<Vec<String>>,
}

/// A new token: 32 hex digits from the system's random source.
pub fn new_token() -> String {
    use std::io::Read;
    let mut bytes = [0u8; 16];
    let read = std::fs::File::open("/dev/urandom").and_then(|mut f| f.read_exact(&mut bytes));
    if read.is_err() {
        // No random source: the time and the process are still unknown to another site.
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let mixed = nanos ^ (u128::from(std::process::id()) << 64);
        bytes = mixed.to_le_bytes();
    }
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// How a request proved that it has the token.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Proof {
    /// The page's cookie.
    Cookie,
    /// The address or the `Authorization` header: the response sets the cookie.
    Given,
}

impl Guard {
    /// The checks of a server bound to `bound` with `token`; `allow_remote` accepts any
    /// `Host` (the token still guards the page).
    pub fn new(token: &str, bound: SocketAddr, allow_remote: bool) -> Self {
        let port = bound.port();
        let hosts = (!allow_remote).then(|| {
            let ip = match bound {
                SocketAddr::V4(a) => a.ip().to_string(),
                SocketAddr::V6(a) => format!("[{}]", a.ip()),
            };
            let mut hosts = Vec::new();
            for name in [ip.as_str(), "localhost", "127.0.0.1", "[::1]"] {
                hosts.push(format!("{name}:{port}"));
                if port == 80 {
                    hosts.push(name.to_string());
                }
            }
            hosts
        });
        Self {
            token: token.to_string(),
            cookie: format!("wingbeat_token_{port}"),
            hosts,
        }
    }

    /// Whether a request may be answered, and how it showed its token.
    fn admit(&self, headers: &HeaderMap, uri: &Uri) -> Result<Proof, Refusal> {
        let host = text(headers, &header::HOST).ok_or(Refusal::Host(String::new()))?;
        if let Some(hosts) = &self.hosts
            && !hosts.iter().any(|h| h.eq_ignore_ascii_case(host))
        {
            return Err(Refusal::Host(host.to_string()));
        }
        if let Some(origin) = text(headers, &header::ORIGIN)
            && !origin.eq_ignore_ascii_case(&format!("http://{host}"))
        {
            return Err(Refusal::Origin(origin.to_string()));
        }
        let site = HeaderName::from_static("sec-fetch-site");
        if let Some(site) = text(headers, &site)
            && !["same-origin", "none"].contains(&site)
        {
            return Err(Refusal::Site(site.to_string()));
        }
        let given = query_token(uri).or_else(|| {
            text(headers, &header::AUTHORIZATION)
                .and_then(|a| a.strip_prefix("token "))
                .map(str::trim)
        });
        if let Some(token) = given {
            return if same(token, &self.token) {
                Ok(Proof::Given)
            } else {
                Err(Refusal::Token)
            };
        }
        let cookie = headers
            .get_all(header::COOKIE)
            .iter()
            .filter_map(|v| v.to_str().ok())
            .flat_map(|v| v.split(';'))
            .filter_map(|pair| pair.trim().split_once('='))
            .find(|(name, _)| *name == self.cookie)
            .map(|(_, value)| value);
        match cookie {
            Some(value) if same(value, &self.token) => Ok(Proof::Cookie),
            _ => Err(Refusal::Token),
        }
    }
}

/// Why a request was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Refusal {
    Host(String),
    Origin(String),
    Site(String),
    Token,
}

impl Refusal {
    fn message(&self) -> String {
        match self {
            Self::Host(host) if host.is_empty() => {
                "the request names no Host; this page answers only requests to its own address"
                    .to_string()
            }
            Self::Host(host) => format!(
                "the request is for the host `{host}`, which is not this server's address; open the address `wingbeat serve` printed"
            ),
            Self::Origin(origin) => format!(
                "the request comes from another site ({origin}); this page answers only itself"
            ),
            Self::Site(site) => format!(
                "the request comes from another page ({site}); this page answers only itself and links you follow"
            ),
            Self::Token => "this page needs its token: open the address `wingbeat serve` printed (it ends in ?token=…)".to_string(),
        }
    }
}

/// The token in the address's query, if any.
fn query_token(uri: &Uri) -> Option<&str> {
    uri.query()?
        .split('&')
        .filter_map(|pair| pair.split_once('='))
        .find(|(name, _)| *name == "token")
        .map(|(_, value)| value)
}

fn text<'a>(headers: &'a HeaderMap, name: &HeaderName) -> Option<&'a str> {
    headers.get(name).and_then(|v| v.to_str().ok())
}

/// Compares two tokens in a time that does not depend on where they first differ.
fn same(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |d, (x, y)| d | (x ^ y)) == 0
}

/// The security headers of every response.
fn secure(headers: &mut HeaderMap) {
    let set = |headers: &mut HeaderMap, name: HeaderName, value: &'static str| {
        headers.insert(name, HeaderValue::from_static(value));
    };
    set(
        headers,
        header::CONTENT_SECURITY_POLICY,
        CONTENT_SECURITY_POLICY,
    );
    set(headers, header::X_CONTENT_TYPE_OPTIONS, "nosniff");
    set(headers, header::X_FRAME_OPTIONS, "DENY");
    set(headers, header::REFERRER_POLICY, "no-referrer");
    set(headers, header::CACHE_CONTROL, "no-store");
}

/// The middleware: refuses what [`Guard`] refuses (403, with one sentence and no detail of
/// the machine), answers the rest, and adds the security headers to every response.
pub async fn check(State(guard): State<Arc<Guard>>, request: Request, next: Next) -> Response {
    let admitted = guard.admit(request.headers(), request.uri());
    let mut response = match admitted {
        Err(refusal) => (
            StatusCode::FORBIDDEN,
            [(header::CONTENT_TYPE, "text/plain; charset=utf-8")],
            format!("refused: {}\n", refusal.message()),
        )
            .into_response(),
        Ok(proof) => {
            let mut response = next.run(request).await;
            if proof == Proof::Given {
                let cookie = format!(
                    "{}={}; Path=/; HttpOnly; SameSite=Strict",
                    guard.cookie, guard.token
                );
                if let Ok(value) = HeaderValue::from_str(&cookie) {
                    response.headers_mut().append(header::SET_COOKIE, value);
                }
            }
            response
        }
    };
    secure(response.headers_mut());
    response
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(pairs: &[(&str, &str)], uri: &str) -> (HeaderMap, Uri) {
        let mut headers = HeaderMap::new();
        for (name, value) in pairs {
            headers.append(
                HeaderName::from_bytes(name.as_bytes()).unwrap(),
                HeaderValue::from_str(value).unwrap(),
            );
        }
        (headers, uri.parse().unwrap())
    }

    #[test]
    fn only_this_servers_host_origin_and_token_are_answered() {
        let guard = Guard::new("abc123", "127.0.0.1:8000".parse().unwrap(), false);
        let admit = |pairs: &[(&str, &str)], uri: &str| {
            let (headers, uri) = request(pairs, uri);
            guard.admit(&headers, &uri)
        };
        let host = ("host", "127.0.0.1:8000");
        assert_eq!(admit(&[host], "/?token=abc123"), Ok(Proof::Given));
        assert_eq!(
            admit(&[("host", "localhost:8000")], "/?token=abc123"),
            Ok(Proof::Given)
        );
        assert_eq!(
            admit(&[host, ("cookie", "a=b; wingbeat_token_8000=abc123")], "/"),
            Ok(Proof::Cookie)
        );
        assert_eq!(
            admit(&[host, ("authorization", "token abc123")], "/query"),
            Ok(Proof::Given)
        );
        assert_eq!(admit(&[host], "/"), Err(Refusal::Token));
        assert_eq!(admit(&[host], "/?token=abc124"), Err(Refusal::Token));
        assert_eq!(
            admit(&[host, ("cookie", "wingbeat_token_8001=abc123")], "/"),
            Err(Refusal::Token),
            "another server's cookie"
        );
        assert_eq!(
            admit(&[("host", "evil.example")], "/?token=abc123"),
            Err(Refusal::Host("evil.example".into()))
        );
        assert_eq!(
            admit(&[host, ("origin", "http://evil.example")], "/?token=abc123"),
            Err(Refusal::Origin("http://evil.example".into()))
        );
        assert_eq!(
            admit(
                &[host, ("origin", "http://127.0.0.1:8000")],
                "/?token=abc123"
            ),
            Ok(Proof::Given)
        );
        assert_eq!(
            admit(&[host, ("sec-fetch-site", "cross-site")], "/?token=abc123"),
            Err(Refusal::Site("cross-site".into()))
        );
        assert_eq!(
            admit(
                &[
                    host,
                    ("sec-fetch-site", "same-site"),
                    ("cookie", "wingbeat_token_8000=abc123")
                ],
                "/"
            ),
            Err(Refusal::Site("same-site".into())),
            "a page of another port on this machine"
        );
        let remote = Guard::new("abc123", "0.0.0.0:8000".parse().unwrap(), true);
        let (headers, uri) = request(&[("host", "lab-node-7:8000")], "/?token=abc123");
        assert_eq!(remote.admit(&headers, &uri), Ok(Proof::Given));
    }

    #[test]
    fn tokens_are_new_each_time_and_hex() {
        let (a, b) = (new_token(), new_token());
        assert_ne!(a, b);
        assert_eq!(a.len(), 32);
        assert!(a.chars().all(|c| c.is_ascii_hexdigit()));
    }
}
