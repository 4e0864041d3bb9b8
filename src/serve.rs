//! `wingbeat serve`: a local web page over the store, read only. Server-side HTML (maud, which
//! escapes everything it splices), the project's own SVG figures and drawings, and one small
//! plain script that refreshes the sweeps table while a sweep runs. Every read goes through the
//! store's read-only connection; the SQL box through [`Store::read_only_query_within`], with a
//! row limit and a time limit.

use crate::commands;
use crate::report::svg::{Chart, Series, Style};
use crate::store::{Location, Store};
use axum::Router;
use axum::extract::{Path, Query, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use maud::{DOCTYPE, Markup, PreEscaped, html};
use serde_json::Value;
use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;
use std::time::Duration;

/// Rows a page or a query shows at most.
pub const ROW_LIMIT: usize = 1000;
/// How long the SQL box's statement may run.
pub const QUERY_TIME_LIMIT: Duration = Duration::from_secs(5);
/// A runner whose heartbeat is older than this is stale (the runner's own default).
const STALE_AFTER: Duration = Duration::from_secs(120);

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

    #[test]
    fn path_segments_are_percent_encoded() {
        assert_eq!(encode("a b/<c>"), "a%20b%2F%3Cc%3E");
        assert_eq!(sweep_href("cruise-2"), "/sweep/cruise-2");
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

/// Refuses a non-loopback address without `allow_remote`: the page has no authentication, so
/// anyone who can reach the port can read the whole database.
pub fn check_bind(listen: &Listen) -> crate::Result<()> {
    if listen.bind.is_loopback() || listen.allow_remote {
        return Ok(());
    }
    Err(crate::input::InputError::argument(
        "bind",
        format!(
            "{} is not a loopback address; the page has no authentication, so anyone who can \
             reach it can read the whole database. Reach it from a laptop through \
             `ssh -L {port}:127.0.0.1:{port} HOST` instead, or pass --allow-remote to bind it anyway",
            listen.bind,
            port = listen.port
        ),
    )
    .into())
}

/// What every handler shares: the read-only store.
#[derive(Clone)]
struct Served {
    store: Arc<Store>,
}

/// The page's routes over a read-only store.
pub fn router(store: Store) -> Router {
    Router::new()
        .route("/", get(sweeps_page))
        .route("/fragment/sweeps", get(sweeps_fragment))
        .route("/sweep/{name}", get(sweep_page))
        .route("/sweep/{name}/condition/{index}", get(condition_page))
        .route("/solution/{id}", get(solution_page))
        .route("/query", get(query_page))
        .route("/query.csv", get(query_csv))
        .with_state(Served {
            store: Arc::new(store),
        })
}

/// Opens `location` read only (refusing a damaged file) and serves it until Ctrl-C; `ready`
/// hears the address it listens on.
pub async fn serve(
    location: &Location,
    listen: Listen,
    ready: impl FnOnce(SocketAddr),
) -> crate::Result<()> {
    check_bind(&listen)?;
    let store = Store::open_read_only(location).await?;
    store
        .refuse_if_damaged(crate::store::QUERY_CHECK_LIMIT_BYTES)
        .await?;
    let listener = tokio::net::TcpListener::bind((listen.bind, listen.port))
        .await
        .map_err(|e| {
            crate::input::InputError::argument(
                "port",
                format!("cannot listen on {}:{}: {e}", listen.bind, listen.port),
            )
        })?;
    let address = listener
        .local_addr()
        .map_err(|e| crate::Error::Solver(e.to_string()))?;
    ready(address);
    axum::serve(listener, router(store))
        .with_graceful_shutdown(async {
            let _ = tokio::signal::ctrl_c().await;
        })
        .await
        .map_err(|e| crate::Error::Solver(format!("the server stopped: {e}")))
}

/// A page's failure: a missing thing (404) or a store error (500), as HTML.
struct Failure(StatusCode, String);

impl From<crate::Error> for Failure {
    fn from(error: crate::Error) -> Self {
        let status = match error {
            crate::Error::NotFound(_) => StatusCode::NOT_FOUND,
            crate::Error::Input(_) | crate::Error::QueryRefused(_) => StatusCode::BAD_REQUEST,
            _ => StatusCode::INTERNAL_SERVER_ERROR,
        };
        Failure(status, error.message(crate::Interface::CommandLine))
    }
}

impl IntoResponse for Failure {
    fn into_response(self) -> Response {
        let body = page("error", html! { p class="error" { (self.1) } });
        (self.0, body).into_response()
    }
}

type Page = Result<Markup, Failure>;

/// The frame of every page: the title, the navigation and the style.
fn page(title: &str, body: Markup) -> Markup {
    html! {
        (DOCTYPE)
        html lang="en" {
            head {
                meta charset="utf-8";
                // No favicon to fetch: the page asks the server for nothing it does not serve.
                link rel="icon" href="data:,";
                title { "wingbeat · " (title) }
                style { (PreEscaped(STYLE)) }
            }
            body {
                nav { a href="/" { "sweeps" } " · " a href="/query" { "SQL" } }
                h1 { (title) }
                (body)
            }
        }
    }
}

const STYLE: &str = "body{font-family:Helvetica,Arial,sans-serif;margin:1.5em;max-width:70em}\
table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #ccc;padding:0.2em 0.5em;\
text-align:right}th{background:#f4f4f4}td.text,th.text{text-align:left}nav{margin-bottom:1em}\
pre{background:#f8f8f8;padding:0.5em;overflow:auto}.error{color:#a00}textarea{width:100%}";

/// A JSON cell as text.
fn cell_text(value: &Value) -> String {
    match value {
        Value::Null => String::new(),
        Value::String(s) => s.clone(),
        Value::Number(n) => match n.as_f64() {
            Some(x) if n.is_f64() => format!("{x:.6}")
                .trim_end_matches('0')
                .trim_end_matches('.')
                .to_string(),
            _ => n.to_string(),
        },
        other => other.to_string(),
    }
}

/// Rows of a read as maps by column.
fn records((columns, rows): (Vec<String>, Vec<Vec<Value>>)) -> Vec<serde_json::Map<String, Value>> {
    rows.into_iter()
        .map(|row| columns.iter().cloned().zip(row).collect())
        .collect()
}

fn number(row: &serde_json::Map<String, Value>, key: &str) -> f64 {
    row.get(key).and_then(Value::as_f64).unwrap_or(f64::NAN)
}

fn text(row: &serde_json::Map<String, Value>, key: &str) -> String {
    row.get(key).map(cell_text).unwrap_or_default()
}

/// The sweeps page: the table refreshes itself every two seconds while the page is open.
async fn sweeps_page(State(served): State<Served>) -> Page {
    let table = sweeps_table(&served.store).await?;
    Ok(page(
        "sweeps",
        html! {
            div id="sweeps" { (table) }
            script { (PreEscaped(REFRESH_SCRIPT)) }
        },
    ))
}

const REFRESH_SCRIPT: &str = "setInterval(function(){fetch('/fragment/sweeps').then(function(r){\
return r.ok?r.text():null}).then(function(t){if(t!==null){document.getElementById('sweeps')\
.innerHTML=t}}).catch(function(){})},2000);";

async fn sweeps_fragment(State(served): State<Served>) -> Page {
    sweeps_table(&served.store).await
}

/// Each sweep's jobs by state, its conditions, rate and ETA, and the runners holding its jobs.
async fn sweeps_table(store: &Store) -> Result<Markup, Failure> {
    let statuses = store.status(None).await?;
    let mut rows = Vec::new();
    for s in &statuses {
        let work = match store.find_sweep(&s.name).await? {
            Some(sweep) => Some(store.work_left(&[sweep.id], STALE_AFTER).await?),
            None => None,
        };
        let finished = s.done + s.failed + s.skipped;
        let rate = (s.wall_time_s > 0.0).then(|| finished as f64 / s.wall_time_s);
        let left = s.pending + s.running;
        let eta = rate
            .filter(|r| *r > 0.0 && left > 0)
            .map(|r| left as f64 / r);
        rows.push((s, work, rate, eta));
    }
    let heartbeats = records(store.query_rows("SELECT heartbeat_ms FROM runners").await?);
    let now_ms = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_millis() as f64);
    let alive = heartbeats
        .iter()
        .filter(|r| now_ms - number(r, "heartbeat_ms") <= STALE_AFTER.as_millis() as f64)
        .count();
    Ok(html! {
        p class="runners" {
            "Runners: " span class="alive" { (alive) } " alive, "
            span class="stale" { (heartbeats.len() - alive) } " stale (no heartbeat for "
            (STALE_AFTER.as_secs()) " s)."
        }
        @if statuses.is_empty() {
            p { "No sweeps in this database yet." }
        } @else {
            table {
                tr {
                    th class="text" { "sweep" } th { "pending" } th { "running" } th { "done" }
                    th { "failed" } th { "skipped" } th { "conditions finished" }
                    th { "jobs/s" } th { "ETA (s)" } th { "held by live runners" }
                    th { "held by stale runners" }
                }
                @for (s, work, rate, eta) in &rows {
                    tr class="sweep" data-name=(s.name) {
                        td class="text" { a href=(sweep_href(&s.name)) { (s.name) } }
                        td class="pending" { (s.pending) }
                        td class="running" { (s.running) }
                        td class="done" { (s.done) }
                        td class="failed" { (s.failed) }
                        td class="skipped" { (s.skipped) }
                        td { (s.conditions_finished) " / " (s.conditions) }
                        td { @if let Some(r) = rate { (format!("{r:.1}")) } }
                        td { @if let Some(e) = eta { (format!("{e:.0}")) } }
                        td { @if let Some(w) = work { (w.running_live) } }
                        td { @if let Some(w) = work { (w.running_stale) } }
                    }
                }
            }
        }
    })
}

/// A path segment, percent-encoded.
fn encode(segment: &str) -> String {
    let mut out = String::new();
    for b in segment.bytes() {
        if b.is_ascii_alphanumeric() || b"-_.~".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

fn sweep_href(name: &str) -> String {
    format!("/sweep/{}", encode(name))
}

fn condition_href(sweep: &str, index: i64) -> String {
    format!("/sweep/{}/condition/{index}", encode(sweep))
}

/// One sweep: its definition, its power curve so far (each point linking to its condition)
/// and its global solutions.
async fn sweep_page(State(served): State<Served>, Path(name): Path<String>) -> Page {
    let store = &served.store;
    let Some(sweep) = store.find_sweep(&name).await? else {
        return Err(crate::Error::from(crate::error::NotFound::Sweep {
            name: name.clone(),
            database: store.location().to_string(),
        })
        .into());
    };
    let globals_of = async |sweep: &str| -> crate::Result<Vec<serde_json::Map<String, Value>>> {
        Ok(records(
            store
                .query_rows_bound(
                    "SELECT solution_id, condition_index, speed_mps, climb_deg, power_w, frequency_hz, \
                     elevation_amplitude_deg, pronation_amplitude_deg, stroke_plane_deg, extension_amplitude, \
                     flight_power_w, induced_power_w, profile_power_w \
                     FROM global_solutions WHERE sweep = $1 ORDER BY climb_deg, speed_mps",
                    &[sweep],
                )
                .await?,
        ))
    };
    let globals = globals_of(&name).await?;
    let mut curves = vec![(name.clone(), globals.clone())];
    let other = sibling(&name);
    if store.find_sweep(&other).await?.is_some() {
        curves.push((other.clone(), globals_of(&other).await?));
    }
    let definition: Value = serde_json::from_str(&sweep.definition_json).unwrap_or(Value::Null);
    let pretty = serde_json::to_string_pretty(&definition).unwrap_or_default();
    let chart = power_curve(&curves);
    // The report's own figures of this grid (figure 5, 6 and 7, or 8), from what has finished.
    let points = crate::report::figures::load_solutions(store, &name).await?;
    let report_figures =
        match crate::sweep::SweepDefinition::from_canonical_json(&sweep.definition_json) {
            Ok(parsed) if points.iter().any(|p| p.class == "global") => {
                crate::report::compose::sweep_charts(store, &name, &parsed, &points).await?
            }
            _ => Vec::new(),
        };
    Ok(page(
        &format!("sweep {name}"),
        html! {
            @if let Some(description) = definition.get("description").and_then(Value::as_str) {
                p class="description" { (description) }
            }
            h2 { "Power so far" }
            div class="figure" { (PreEscaped(chart)) }
            @if curves.len() > 1 {
                p { "Crosses: " a href=(sweep_href(&other)) { (other) } ", the other power formulation." }
            }
            @if !report_figures.is_empty() {
                details class="report-figures" {
                    summary { "The report's figures of this sweep (" (report_figures.len()) ")" }
                    @for (_, figure) in &report_figures {
                        div class="figure-report" { (PreEscaped(figure.to_svg())) }
                    }
                }
            }
            h2 { "Global solutions" }
            table {
                tr {
                    th { "speed (m/s)" } th { "climb (°)" } th { "power (W)" } th { "f (Hz)" }
                    th { "Φ (°)" } th { "Θ (°)" } th { "γ (°)" } th { "E" } th { "floor (W)" }
                }
                @for g in &globals {
                    tr {
                        td { a href=(condition_href(&name, number(g, "condition_index") as i64)) { (text(g, "speed_mps")) } }
                        td { (text(g, "climb_deg")) }
                        td { a href=(format!("/solution/{}", text(g, "solution_id"))) { (format!("{:.3}", number(g, "power_w"))) } }
                        td { (format!("{:.2}", number(g, "frequency_hz"))) }
                        td { (format!("{:.1}", number(g, "elevation_amplitude_deg"))) }
                        td { (format!("{:.1}", number(g, "pronation_amplitude_deg"))) }
                        td { (format!("{:.1}", number(g, "stroke_plane_deg"))) }
                        td { (format!("{:.2}", number(g, "extension_amplitude"))) }
                        td { (format!("{:.2}", number(g, "flight_power_w") + number(g, "induced_power_w") + number(g, "profile_power_w"))) }
                    }
                }
            }
            details {
                summary { "Its definition (the stored canonical JSON)" }
                pre class="definition" { (pretty) }
            }
        },
    ))
}

/// The sweep of the other power formulation, by the report's naming (`X` and
/// `X-distributed`).
fn sibling(name: &str) -> String {
    match name.strip_suffix("-distributed") {
        Some(point) => point.to_string(),
        None => format!("{name}-distributed"),
    }
}

/// The global power of each sweep in `sweeps` (this one, and the other formulation's where
/// it ran) against speed, or against the climb angle for a sweep of one speed; one curve per
/// value of the other, each with its energy floor (flight + induced + profile) dashed, and
/// each point a link to its condition.
fn power_curve(sweeps: &[(String, Vec<serde_json::Map<String, Value>>)]) -> String {
    let mut speeds: Vec<f64> = sweeps
        .iter()
        .flat_map(|(_, g)| g.iter().map(|g| number(g, "speed_mps")))
        .collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    // Against speed, one curve per climb angle; a sweep of one speed is a climb sweep.
    type Label = fn(f64) -> String;
    let (x_key, x_label, curve_key, curve_label): (_, _, _, Label) = if speeds.len() > 1 {
        ("speed_mps", "speed (m/s)", "climb_deg", |v| {
            format!("climb {v}°")
        })
    } else {
        ("climb_deg", "climb angle (°)", "speed_mps", |v| {
            format!("at {v} m/s")
        })
    };
    let mut series = Vec::new();
    let mut links = Vec::new();
    let colours = ["#1f5fa8", "#c0392b", "#2e8b57", "#8e44ad", "#d35400"];
    let mut colour_index = 0;
    for (s, (sweep, globals)) in sweeps.iter().enumerate() {
        let mut values: Vec<f64> = globals.iter().map(|g| number(g, curve_key)).collect();
        values.sort_by(f64::total_cmp);
        values.dedup();
        for value in values {
            let at: Vec<&serde_json::Map<String, Value>> = globals
                .iter()
                .filter(|g| number(g, curve_key) == value)
                .collect();
            let colour = colours[colour_index % colours.len()];
            colour_index += 1;
            let floor = |g: &serde_json::Map<String, Value>| {
                number(g, "flight_power_w")
                    + number(g, "induced_power_w")
                    + number(g, "profile_power_w")
            };
            series.push(Series {
                name: String::new(),
                points: at.iter().map(|g| (number(g, x_key), floor(g))).collect(),
                style: Style::Line {
                    colour,
                    width: 1.0,
                    dashed: true,
                },
            });
            links.push(Vec::new());
            let name = format!("{sweep}, {}", curve_label(value));
            let points = at
                .iter()
                .map(|g| (number(g, x_key), number(g, "power_w")))
                .collect();
            series.push(Series {
                name,
                points,
                style: if s == 0 {
                    Style::Points {
                        colour,
                        radius: 4.0,
                    }
                } else {
                    Style::Crosses { colour, size: 4.0 }
                },
            });
            links.push(
                at.iter()
                    .map(|g| condition_href(sweep, number(g, "condition_index") as i64))
                    .collect(),
            );
        }
    }
    let title = match sweeps {
        [(one, _)] => format!("{one}: global power (dashed: its energy floor)"),
        _ => "global power in both formulations (dashed: each optimum's energy floor)".to_string(),
    };
    Chart {
        title,
        x_label: x_label.into(),
        y_label: "power (W)".into(),
        series,
        ..Default::default()
    }
    .to_svg_linked(&links)
}

/// One condition: every converged run by class, with its kinematics and energy budget.
async fn condition_page(
    State(served): State<Served>,
    Path((name, index)): Path<(String, i64)>,
) -> Page {
    let runs = records(
        served
            .store
            .query_rows_bound(
                "SELECT solution_id, class, start_index, speed_mps, climb_deg, power_w, frequency_hz, \
                 elevation_amplitude_deg, pronation_amplitude_deg, stroke_plane_deg, extension_amplitude, \
                 residual_x_n, residual_z_n, flight_power_w, induced_power_w, profile_power_w, energy_deficit_w \
                 FROM solutions_view WHERE sweep = $1 AND condition_index = $2 ORDER BY power_w, start_index",
                &[&name, &index.to_string()],
            )
            .await?,
    );
    let condition = records(
        served
            .store
            .query_rows_bound(
                "SELECT c.speed_mps, c.climb_deg FROM conditions c JOIN sweeps s ON s.id = c.sweep_id \
                 WHERE s.name = $1 AND c.condition_index = $2",
                &[&name, &index.to_string()],
            )
            .await?,
    );
    let Some(condition) = condition.first() else {
        return Err(Failure(
            StatusCode::NOT_FOUND,
            format!("sweep {name} has no condition {index}"),
        ));
    };
    let title = format!(
        "{name}: {} m/s, climb {}°",
        text(condition, "speed_mps"),
        text(condition, "climb_deg")
    );
    Ok(page(
        &title,
        html! {
            p { a href=(sweep_href(&name)) { "back to the sweep" } }
            @if runs.is_empty() {
                p { "No converged run here yet." }
            }
            @for class in ["global", "near_global", "local"] {
                @let of: Vec<_> = runs.iter().filter(|r| text(r, "class") == class).take(ROW_LIMIT).collect();
                @if !of.is_empty() {
                    h2 { (class) " (" (of.len()) ")" }
                    table class=(class) {
                        tr {
                            th { "start" } th { "power (W)" } th { "f (Hz)" } th { "Φ (°)" } th { "Θ (°)" }
                            th { "γ (°)" } th { "E" } th { "flight (W)" } th { "induced (W)" }
                            th { "profile (W)" } th { "deficit (W)" }
                        }
                        @for r in &of {
                            tr {
                                td { a href=(format!("/solution/{}", text(r, "solution_id"))) { (text(r, "start_index")) } }
                                td { (format!("{:.3}", number(r, "power_w"))) }
                                td { (format!("{:.2}", number(r, "frequency_hz"))) }
                                td { (format!("{:.1}", number(r, "elevation_amplitude_deg"))) }
                                td { (format!("{:.1}", number(r, "pronation_amplitude_deg"))) }
                                td { (format!("{:.1}", number(r, "stroke_plane_deg"))) }
                                td { (format!("{:.2}", number(r, "extension_amplitude"))) }
                                td { (format!("{:.2}", number(r, "flight_power_w"))) }
                                td { (format!("{:.2}", number(r, "induced_power_w"))) }
                                td { (format!("{:.2}", number(r, "profile_power_w"))) }
                                td { (format!("{:.2}", number(r, "energy_deficit_w"))) }
                            }
                        }
                    }
                }
            }
        },
    ))
}

/// One solution: its kinematics, forces and residual, its energy budget as bars, and the
/// animated wing.
async fn solution_page(State(served): State<Served>, Path(id): Path<i64>) -> Page {
    let store = &served.store;
    let wingbeat = commands::stored_solution(store, id).await?;
    let detail = records(
        store
            .query_rows_bound(
                "SELECT sweep, condition_index, class, power_w, residual_x_n, residual_z_n, \
                 flight_power_w, induced_power_w, profile_power_w, aerodynamic_work_w, energy_deficit_w \
                 FROM solutions_view WHERE solution_id = $1",
                &[&id.to_string()],
            )
            .await?,
    );
    let row = detail.first().cloned().unwrap_or_default();
    let (evaluation, _) = commands::evaluate(
        &wingbeat.model,
        &wingbeat.condition,
        &commands::wingbeat_from_user(wingbeat.variables)
            .map_err(|e| Failure::from(crate::Error::from(crate::input::InputError::from(e))))?,
    );
    let animation = commands::draw(
        &wingbeat,
        &commands::DrawRequest {
            animate: true,
            ..Default::default()
        },
    )?;
    let sweep = text(&row, "sweep");
    let names = crate::optimise::Variable::EVERY.map(|v| v.key());
    let budget = [
        ("flight", number(&row, "flight_power_w")),
        ("induced", number(&row, "induced_power_w")),
        ("profile", number(&row, "profile_power_w")),
        ("aerodynamic work", number(&row, "aerodynamic_work_w")),
        ("power", number(&row, "power_w")),
    ];
    Ok(page(
        &format!("solution {id}"),
        html! {
            p {
                a href=(condition_href(&sweep, number(&row, "condition_index") as i64)) { "its condition" }
                " in " a href=(sweep_href(&sweep)) { (sweep) } " (" (text(&row, "class")) ")"
            }
            div class="animation" { (PreEscaped(animation)) }
            h2 { "Kinematics" }
            table class="kinematics" {
                @for (name, value) in names.iter().zip(wingbeat.variables) {
                    tr { th class="text" { (name) } td { (format!("{value:.4}")) } }
                }
            }
            h2 { "Forces" }
            table {
                tr { th { "" } th { "x (N)" } th { "z (N)" } }
                tr { th class="text" { "required" } td { (format!("{:.4}", evaluation.required_force_n[0])) } td { (format!("{:.4}", evaluation.required_force_n[1])) } }
                tr { th class="text" { "mean wing force" } td { (format!("{:.4}", evaluation.mean_force_n[0])) } td { (format!("{:.4}", evaluation.mean_force_n[1])) } }
                tr { th class="text" { "stored residual" } td { (format!("{:.2e}", number(&row, "residual_x_n"))) } td { (format!("{:.2e}", number(&row, "residual_z_n"))) } }
            }
            h2 { "Energy budget" }
            (PreEscaped(budget_bars(&budget)))
            p { "The floor is flight + induced + profile; the deficit, " (format!("{:.3}", number(&row, "energy_deficit_w"))) " W, is the floor less the aerodynamic work." }
        },
    ))
}

/// A small horizontal bar chart of the budget's parts, W.
fn budget_bars(parts: &[(&str, f64)]) -> String {
    let largest = parts
        .iter()
        .map(|p| p.1.abs())
        .filter(|x| x.is_finite())
        .fold(1e-9, f64::max);
    let mut svg = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="520" height="{}" class="budget">"#,
        24 * parts.len() + 8
    );
    for (i, (name, value)) in parts.iter().enumerate() {
        let y = 4 + 24 * i;
        let width = if value.is_finite() {
            300.0 * value.abs() / largest
        } else {
            0.0
        };
        svg += &format!(
            r##"<text x="0" y="{}" font-size="13">{}</text><rect x="130" y="{y}" width="{width:.1}" height="18" fill="#1f5fa8"/><text x="{:.1}" y="{}" font-size="13">{value:.3} W</text>"##,
            y + 14,
            crate::report::svg::escape(name),
            136.0 + width,
            y + 14
        );
    }
    svg + "</svg>"
}

/// The SQL box's form.
#[derive(serde::Deserialize, Default)]
struct QueryForm {
    #[serde(default)]
    sql: String,
}

/// The example queries of docs/database.md, read from it when the program is built: each
/// `-- comment` and the statement after it.
fn examples() -> Vec<(String, String)> {
    const DOC: &str = include_str!("../docs/database.md");
    let Some(block) = DOC
        .split("```sql\n")
        .nth(1)
        .and_then(|rest| rest.split("```").next())
    else {
        return Vec::new();
    };
    block
        .split("\n\n")
        .filter_map(|example| {
            let (comment, sql) = example.trim().split_once('\n')?;
            let sql = sql.split_whitespace().collect::<Vec<_>>().join(" ");
            Some((
                comment.trim_start_matches("--").trim().to_string(),
                sql.trim_end_matches(';').to_string(),
            ))
        })
        .collect()
}

/// The SQL box: a read-only statement, its rows as a table and as CSV.
async fn query_page(State(served): State<Served>, Query(form): Query<QueryForm>) -> Markup {
    let result = if form.sql.trim().is_empty() {
        None
    } else {
        Some(
            served
                .store
                .read_only_query_within(&form.sql, &[], ROW_LIMIT, QUERY_TIME_LIMIT)
                .await,
        )
    };
    page(
        "SQL",
        html! {
            form method="get" action="/query" {
                textarea name="sql" rows="5" { (form.sql) }
                br;
                button type="submit" { "run (read only)" }
            }
            p { "Examples (docs/database.md):" }
            ul class="examples" {
                @for (what, sql) in examples() {
                    li { a href=(format!("/query?sql={}", encode(&sql))) { (what) } }
                }
            }
            @match result {
                None => {},
                Some(Err(error)) => p class="error" { (error.message(crate::Interface::CommandLine)) },
                Some(Ok(((columns, rows), more))) => {
                    p {
                        (rows.len()) " rows" @if more { " (the first " (ROW_LIMIT) ")" }
                        " · " a href=(format!("/query.csv?sql={}", encode(&form.sql))) { "CSV" }
                    }
                    table class="result" {
                        tr { @for c in &columns { th class="text" { (c) } } }
                        @for row in &rows {
                            tr { @for v in row { td class="text" { (cell_text(v)) } } }
                        }
                    }
                }
            }
        },
    )
}

/// The SQL box's result as CSV.
async fn query_csv(State(served): State<Served>, Query(form): Query<QueryForm>) -> Response {
    match served
        .store
        .read_only_query_within(&form.sql, &[], ROW_LIMIT, QUERY_TIME_LIMIT)
        .await
    {
        Ok(((columns, rows), _)) => {
            let mut csv = Vec::new();
            if let Err(e) = commands::write_csv(&columns, &rows, &mut csv) {
                return Failure(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()).into_response();
            }
            (
                [
                    (header::CONTENT_TYPE, "text/csv; charset=utf-8"),
                    (
                        header::CONTENT_DISPOSITION,
                        "attachment; filename=\"query.csv\"",
                    ),
                ],
                csv,
            )
                .into_response()
        }
        Err(error) => Failure::from(error).into_response(),
    }
}
