//! The pages: each reads the store through its typed reads (`store::reads`), never SQL of its
//! own; only the SQL box runs the user's. A page drawn from a sweep's results is kept until
//! the sweep's next commit ([`super::cache`]).

use super::chart::{budget_bars, power_curve};
use super::{QUERY_LIMITS, QUERY_TIME_LIMIT, STALE_AFTER, Served};
use crate::commands;
use crate::optimise::{OptimumClass, ProblemSpec, same_point};
use crate::store::{SolutionRow, Store, Truncated};
use crate::sweep::SweepDefinition;
use axum::body::Bytes;
use axum::extract::{Path, Query, State};
use axum::http::{StatusCode, header};
use axum::response::{Html, IntoResponse, Response};
use maud::{DOCTYPE, Markup, PreEscaped, html};

/// A page's failure: a missing thing (404), a refused or limited query (400), or a store
/// error (500), as one sentence with the database named by its file name alone.
pub struct Failure(StatusCode, String);

impl Failure {
    fn of(served: &Served, error: crate::Error) -> Self {
        let status = match error {
            crate::Error::NotFound(_) => StatusCode::NOT_FOUND,
            crate::Error::Input(_) | crate::Error::QueryRefused(_) => StatusCode::BAD_REQUEST,
            _ => StatusCode::INTERNAL_SERVER_ERROR,
        };
        Failure(
            status,
            served
                .shown
                .redact(&error.message(crate::Interface::CommandLine)),
        )
    }
}

impl IntoResponse for Failure {
    fn into_response(self) -> Response {
        let body = page("error", html! { p class="error" { (self.1) } });
        (self.0, body).into_response()
    }
}

type Page = Result<Html<Bytes>, Failure>;

/// Runs a read of the store, its failure a page's.
async fn read<T>(
    served: &Served,
    work: impl AsyncFnOnce(&Store) -> crate::Result<T>,
) -> Result<T, Failure> {
    work(&served.pages)
        .await
        .map_err(|e| Failure::of(served, e))
}

/// The frame of every page: the title, the navigation, the style sheet and the script (both
/// served by the program: the Content-Security-Policy allows nothing inline).
fn page(title: &str, body: Markup) -> Markup {
    html! {
        (DOCTYPE)
        html lang="en" {
            head {
                meta charset="utf-8";
                // No favicon to fetch: the page asks the server for nothing it does not serve.
                link rel="icon" href="data:,";
                title { "wingbeat · " (title) }
                link rel="stylesheet" href="/static/wingbeat.css";
                script src="/static/wingbeat.js" defer {}
            }
            body {
                nav { a href="/" { "sweeps" } " · " a href="/query" { "SQL" } }
                h1 { (title) }
                (body)
            }
        }
    }
}

/// The page's script: refreshes each element that names a `data-refresh` address.
pub async fn script() -> Response {
    (
        [(header::CONTENT_TYPE, "text/javascript; charset=utf-8")],
        include_str!("assets/wingbeat.js"),
    )
        .into_response()
}

/// The page's style sheet.
pub async fn style() -> Response {
    (
        [(header::CONTENT_TYPE, "text/css; charset=utf-8")],
        include_str!("assets/wingbeat.css"),
    )
        .into_response()
}

/// Anything else.
pub async fn not_found() -> Failure {
    Failure(StatusCode::NOT_FOUND, "no such page".to_string())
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

fn solution_href(id: i64) -> String {
    format!("/solution/{id}")
}

/// A number with at most six decimals, without trailing zeros.
fn short(x: f64) -> String {
    let text = format!("{x:.6}");
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The sweeps page: the table refreshes itself every two seconds while the page is open.
pub async fn sweeps_page(State(served): State<Served>) -> Page {
    let table = sweeps_kept(&served).await?;
    let table = PreEscaped(String::from_utf8_lossy(&table).into_owned());
    Ok(Html(Bytes::from(
        page(
            "sweeps",
            html! { div id="sweeps" data-refresh="/fragment/sweeps" { (table) } },
        )
        .into_string(),
    )))
}

/// The sweeps table, kept while the file is unchanged and for at most a few seconds (a
/// runner's heartbeat ages without a write).
async fn sweeps_kept(served: &Served) -> Result<Bytes, Failure> {
    let Some(version) = served.file_version() else {
        let table = read(served, async |store| sweeps_table(store).await).await?;
        return Ok(Bytes::from(table.into_string()));
    };
    let now_s = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs() as i64);
    served
        .cache
        .get_or_draw("sweeps".to_string(), version ^ (now_s / 5), async || {
            read(served, async |store| sweeps_table(store).await)
                .await
                .map(|t| t.into_string())
        })
        .await
}

/// The sweeps table alone, for the page's refresh.
pub async fn sweeps_fragment(State(served): State<Served>) -> Page {
    Ok(Html(sweeps_kept(&served).await?))
}

/// Each sweep's jobs by state, its conditions, rate and ETA, and the runners holding its jobs.
async fn sweeps_table(store: &Store) -> crate::Result<Markup> {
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
    let runners = store.runners().await?;
    let alive = runners
        .iter()
        .filter(|r| r.age_ms <= STALE_AFTER.as_millis() as i64)
        .count();
    Ok(html! {
        p class="runners" {
            "Runners: " span class="alive" { (alive) } " alive, "
            span class="stale" { (runners.len() - alive) } " stale (no heartbeat for "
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

/// One sweep: its definition, its power curve and global solutions so far (growing while it
/// runs, each point linking to its condition), and a link to the report's figures of it.
pub async fn sweep_page(State(served): State<Served>, Path(name): Path<String>) -> Page {
    let (version, other) = sweep_version(&served, &name).await?;
    let page = served
        .cache
        .get_or_draw(format!("sweep/{name}"), version, async || {
            let (sweep, finished) = read(&served, async |store| {
                let sweep = store.sweep(&name).await?;
                let status = store.status(Some(&name)).await?;
                let finished = status
                    .first()
                    .is_some_and(|s| s.expanded && s.pending + s.running == 0);
                Ok((sweep, finished))
            })
            .await?;
            let live = sweep_live(&served, &name, version, other.as_deref()).await?;
            let definition: serde_json::Value =
                serde_json::from_str(&sweep.definition_json).unwrap_or_default();
            let pretty = serde_json::to_string_pretty(&definition).unwrap_or_default();
            let fragment = format!("/fragment/sweep/{}", encode(&name));
            let live = PreEscaped(String::from_utf8_lossy(&live).into_owned());
            Ok(page(
                &format!("sweep {name}"),
                html! {
                    @if let Some(description) = definition.get("description").and_then(|d| d.as_str()) {
                        p class="description" { (description) }
                    }
                    @if finished {
                        div id="live" { (live) }
                    } @else {
                        div id="live" data-refresh=(fragment) { (live) }
                    }
                    p { a class="report-figures" href=(format!("{}/figures", sweep_href(&name))) { "The report's figures of this sweep" } }
                    details {
                        summary { "Its definition (the stored canonical JSON)" }
                        pre class="definition" { (pretty) }
                    }
                },
            )
            .into_string())
        })
        .await?;
    Ok(Html(page))
}

/// The part of a sweep's page that grows while it runs, for the page's refresh.
pub async fn sweep_fragment(State(served): State<Served>, Path(name): Path<String>) -> Page {
    let (version, other) = sweep_version(&served, &name).await?;
    Ok(Html(
        sweep_live(&served, &name, version, other.as_deref()).await?,
    ))
}

/// The version of what a sweep's page shows: the ended jobs of the sweep and of the other
/// power formulation's sweep, which every commit to them changes (and no other's); and that
/// sweep's name where it is stored.
async fn sweep_version(served: &Served, name: &str) -> Result<(i64, Option<String>), Failure> {
    read(served, async |store| {
        let sweeps = store.sweeps().await?;
        let sweep = sweeps
            .iter()
            .find(|s| s.name == name)
            .ok_or_else(|| crate::Error::from(store.no_sweep(name)))?;
        let twin = served.definitions.twin(sweep, &sweeps);
        let mut version = store.jobs_ended(sweep.id).await?;
        if let Some(twin) = twin {
            version = version * 1_000_003 + store.jobs_ended(twin.id).await?;
        }
        Ok((version, twin.map(|t| t.name.clone())))
    })
    .await
}

/// A sweep's power curve and table of global solutions so far, kept until its next commit.
async fn sweep_live(
    served: &Served,
    name: &str,
    version: i64,
    other: Option<&str>,
) -> Result<Bytes, Failure> {
    served
        .cache
        .get_or_draw(format!("live/{name}"), version, async || {
            read(served, async |store| {
                let globals = store.global_solutions(name).await?;
                let mut curves = vec![(name.to_string(), globals.clone())];
                if let Some(other) = other {
                    curves.push((other.to_string(), store.global_solutions(other).await?));
                }
                Ok(live_part(name, &curves, &globals).into_string())
            })
            .await
        })
        .await
}

fn live_part(name: &str, curves: &[(String, Vec<SolutionRow>)], globals: &[SolutionRow]) -> Markup {
    let chart = power_curve(curves, condition_href);
    html! {
        h2 { "Power so far" }
        div class="figure" { (PreEscaped(chart)) }
        @if curves.len() > 1 {
            p { "Crosses: " a href=(sweep_href(&curves[1].0)) { (curves[1].0) } ", the other power formulation." }
        }
        h2 { "Global solutions (" (globals.len()) ")" }
        table class="globals" {
            tr {
                th { "speed (m/s)" } th { "climb (°)" } th { "power (W)" } th { "f (Hz)" }
                th { "Φ (°)" } th { "Θ (°)" } th { "γ (°)" } th { "E" } th { "floor (W)" }
            }
            @for g in globals {
                tr {
                    td { a href=(condition_href(name, g.condition_index)) { (short(g.speed_mps)) } }
                    td { (short(g.climb_deg)) }
                    td { a href=(solution_href(g.solution_id)) { (format!("{:.3}", g.values.power_w)) } }
                    td { (format!("{:.2}", g.values.frequency_hz)) }
                    td { (format!("{:.1}", g.values.elevation_amplitude_deg)) }
                    td { (format!("{:.1}", g.values.pronation_amplitude_deg)) }
                    td { (format!("{:.1}", g.values.stroke_plane_deg)) }
                    td { (format!("{:.2}", g.values.extension_amplitude)) }
                    td { @if let Some(b) = g.values.budget() { (format!("{:.2}", b.floor_w())) } }
                }
            }
        }
    }
}

/// The report's own figures of a sweep (figures 5, 6 and 7, or 8), from what has finished.
pub async fn figures_page(State(served): State<Served>, Path(name): Path<String>) -> Page {
    let (version, _) = sweep_version(&served, &name).await?;
    let page = served
        .cache
        .get_or_draw(format!("figures/{name}"), version, async || {
            read(&served, async |store| {
                let sweep = store.sweep(&name).await?;
                let points = crate::report::figures::load_solutions(store, &name).await?;
                let figures = match SweepDefinition::from_canonical_json(&sweep.definition_json) {
                    Ok(parsed) if points.iter().any(|p| p.class == OptimumClass::Global) => {
                        crate::report::compose::sweep_charts(store, &name, &parsed, &points).await?
                    }
                    _ => Vec::new(),
                };
                Ok(page(
                    &format!("sweep {name}: the report's figures"),
                    html! {
                        p { a href=(sweep_href(&name)) { "back to the sweep" } }
                        @if figures.is_empty() {
                            p { "No global solution yet." }
                        }
                        @for (_, figure) in &figures {
                            div class="figure-report" { (PreEscaped(figure.to_svg())) }
                        }
                    },
                )
                .into_string())
            })
            .await
        })
        .await?;
    Ok(Html(page))
}

/// Runs of one condition that reach the same optimum ([`same_point`]), lowest power first:
/// the best run of each, and how many reached it.
fn distinct_optima<'a>(
    runs: &[&'a SolutionRow],
    problem: Option<&ProblemSpec>,
) -> Vec<(&'a SolutionRow, usize)> {
    let mut optima: Vec<(&SolutionRow, usize, [f64; wingbeat_physics::VARIABLE_COUNT])> =
        Vec::new();
    for &run in runs {
        let values = run.all_variables();
        let same = optima.iter_mut().find(|(best, _, best_values)| {
            problem.is_some_and(|p| {
                same_point(
                    (best_values, best.values.power_w),
                    (&values, run.values.power_w),
                    p,
                )
            })
        });
        match same {
            Some((_, count, _)) => *count += 1,
            None => optima.push((run, 1, values)),
        }
    }
    optima
        .into_iter()
        .map(|(run, count, _)| (run, count))
        .collect()
}

/// One condition: its distinct optima by class, each with its kinematics, its energy budget
/// and how many starts reached it.
pub async fn condition_page(
    State(served): State<Served>,
    Path((name, index)): Path<(String, i64)>,
) -> Page {
    let (version, _) = sweep_version(&served, &name).await?;
    let drawn = served
        .cache
        .get_or_draw(format!("condition/{name}/{index}"), version, async || {
            let (condition, runs, problem) = read(&served, async |store| {
                let sweep = store.sweep(&name).await?;
                let condition = store.condition_at(&name, index).await?;
                let runs = store.condition_solutions(&name, index).await?;
                let problem = match (&condition, served.definitions.of(&sweep)) {
                    (Some(c), Ok(definition)) => {
                        definition.variant(&c.parameters).ok().map(|v| v.problem)
                    }
                    _ => None,
                };
                Ok((condition, runs, problem))
            })
            .await?;
            let Some(condition) = condition else {
                return Err(Failure(
                    StatusCode::NOT_FOUND,
                    format!("sweep {name} has no condition {index}"),
                ));
            };
            let title = format!(
                "{name}: {} m/s, climb {}°",
                short(condition.speed_mps),
                short(condition.climb_deg)
            );
            Ok(page(&title, condition_body(&name, &runs, problem.as_ref())).into_string())
        })
        .await?;
    Ok(Html(drawn))
}

/// A condition's runs by class, each distinct optimum once with its count.
fn condition_body(name: &str, runs: &[SolutionRow], problem: Option<&ProblemSpec>) -> Markup {
    html! {
        p { a href=(sweep_href(name)) { "back to the sweep" } }
        @if runs.is_empty() {
            p { "No converged run here yet." }
        }
        @for class in OptimumClass::EVERY {
            @let of: Vec<&SolutionRow> = runs.iter().filter(|r| r.class == class).collect();
            @if !of.is_empty() {
                @let optima = distinct_optima(&of, problem);
                h2 { (class.name()) " (" (of.len()) " runs, " (optima.len()) " distinct)" }
                table class=(class.name()) {
                    tr {
                        th { "start" } th { "runs" } th { "power (W)" } th { "f (Hz)" } th { "Φ (°)" } th { "Θ (°)" }
                        th { "γ (°)" } th { "E" } th { "flight (W)" } th { "induced (W)" }
                        th { "profile (W)" } th { "deficit (W)" }
                    }
                    @for (r, count) in &optima {
                        @let budget = r.values.budget();
                        tr {
                            td { a href=(solution_href(r.solution_id)) { (r.start_index) } }
                            td class="count" { (count) }
                            td { (format!("{:.3}", r.values.power_w)) }
                            td { (format!("{:.2}", r.values.frequency_hz)) }
                            td { (format!("{:.1}", r.values.elevation_amplitude_deg)) }
                            td { (format!("{:.1}", r.values.pronation_amplitude_deg)) }
                            td { (format!("{:.1}", r.values.stroke_plane_deg)) }
                            td { (format!("{:.2}", r.values.extension_amplitude)) }
                            @match budget {
                                Some(b) => {
                                    td { (format!("{:.2}", b.flight_power_w)) }
                                    td { (format!("{:.2}", b.induced_power_w)) }
                                    td { (format!("{:.2}", b.profile_power_w)) }
                                    td { (format!("{:.2}", b.energy_deficit_w())) }
                                }
                                None => { td {} td {} td {} td {} }
                            }
                        }
                    }
                }
            }
        }
    }
}

/// One solution: its kinematics, forces and residual, its energy budget as bars, and the
/// animated wing. A stored solution never changes, so its page is drawn once.
pub async fn solution_page(State(served): State<Served>, Path(id): Path<i64>) -> Page {
    let page = served
        .cache
        .get_or_draw(format!("solution/{id}"), 0, async || {
            let detail = read(&served, async |store| {
                store.solution(id).await?.ok_or_else(|| {
                    crate::store::NotFound::Solution {
                        id,
                        database: store.location().to_string(),
                    }
                    .into()
                })
            })
            .await?;
            // Drawing the animation takes tens of milliseconds of one core: off the threads
            // that answer the other requests.
            let drawn = tokio::task::spawn_blocking(move || solution_body(&detail)).await;
            match drawn {
                Ok(body) => body
                    .map(|body| page(&format!("solution {id}"), PreEscaped(body)).into_string())
                    .map_err(|e| Failure::of(&served, e)),
                Err(e) => Err(Failure(StatusCode::INTERNAL_SERVER_ERROR, e.to_string())),
            }
        })
        .await?;
    Ok(Html(page))
}

fn solution_body(detail: &crate::store::SolutionDetail) -> crate::Result<String> {
    let row = &detail.solution;
    let wingbeat = commands::wingbeat_of(detail)?;
    let (evaluation, _) = commands::evaluate(
        &wingbeat.model,
        &wingbeat.condition,
        &commands::wingbeat_from_user(wingbeat.variables)
            .map_err(|e| crate::Error::from(crate::input::InputError::from(e)))?,
    );
    let animation = commands::draw(
        &wingbeat,
        &commands::DrawRequest {
            animate: true,
            ..Default::default()
        },
    )?;
    let names = crate::optimise::Variable::EVERY.map(|v| v.key());
    let budget = row.values.budget();
    let part = |f: fn(&wingbeat_physics::EnergyBudget) -> f64| budget.as_ref().map_or(f64::NAN, f);
    let bars = [
        ("flight", part(|b| b.flight_power_w)),
        ("induced", part(|b| b.induced_power_w)),
        ("profile", part(|b| b.profile_power_w)),
        ("aerodynamic work", part(|b| b.aerodynamic_work_w)),
        ("power", row.values.power_w),
    ];
    let sweep = &detail.sweep;
    Ok(html! {
        p {
            a href=(condition_href(sweep, row.condition_index)) { "its condition" }
            " in " a href=(sweep_href(sweep)) { (sweep) } " (" (row.class) ")"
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
            tr { th class="text" { "stored residual" } td { (format!("{:.2e}", row.values.residual_x_n)) } td { (format!("{:.2e}", row.values.residual_z_n)) } }
        }
        h2 { "Energy budget" }
        (PreEscaped(budget_bars(&bars)))
        @if let Some(b) = budget {
            p { "The floor is flight + induced + profile; the deficit, " (format!("{:.3}", b.energy_deficit_w())) " W, is the floor less the aerodynamic work." }
        }
        h2 { "Stored quantities" }
        table class="stored" {
            tr { th class="text" { "column" } th { "value" } th class="text" { "unit" } }
            @for (quantity, value) in row.values.each() {
                tr id=(quantity.column) {
                    th class="text" { (quantity.column) }
                    td { (value.map_or_else(|| "NULL".to_string(), |v| format!("{v:.6}"))) }
                    td class="text" { (quantity.unit) }
                }
            }
        }
    }
    .into_string())
}

/// The SQL box's form.
#[derive(serde::Deserialize, Default)]
pub struct QueryForm {
    #[serde(default)]
    sql: String,
}

/// The example queries of docs/database.md, read from it when the program is built: each
/// `-- comment` and the statement after it.
fn examples() -> Vec<(String, String)> {
    const DOC: &str = include_str!("../../docs/database.md");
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

/// A JSON cell as text.
fn cell_text(value: &serde_json::Value) -> String {
    match value {
        serde_json::Value::Null => String::new(),
        serde_json::Value::String(s) => s.clone(),
        serde_json::Value::Number(n) => match n.as_f64() {
            Some(x) if n.is_f64() => short(x),
            _ => n.to_string(),
        },
        other => other.to_string(),
    }
}

/// The user's query on the SQL box's own connections, within its limits.
async fn user_query(
    served: &Served,
    sql: &str,
) -> Result<(crate::store::Table, Option<Truncated>), Failure> {
    served
        .queries
        .read_only_query_within(sql, &[], QUERY_LIMITS, QUERY_TIME_LIMIT)
        .await
        .map_err(|e| Failure::of(served, e.at(served.queries.location()).into()))
}

/// The SQL box: a read-only statement, its rows as a table and as CSV.
pub async fn query_page(
    State(served): State<Served>,
    Query(form): Query<QueryForm>,
) -> Html<String> {
    let result = if form.sql.trim().is_empty() {
        None
    } else {
        Some(user_query(&served, &form.sql).await)
    };
    Html(
        page(
            "SQL",
            html! {
                form method="get" action="/query" {
                    textarea name="sql" rows="5" { (form.sql) }
                    br;
                    button type="submit" { "run (read only)" }
                }
                p {
                    "Read only; at most " (super::ROW_LIMIT) " rows and "
                    (super::RESPONSE_LIMIT_BYTES / (1024 * 1024)) " MB, within "
                    (QUERY_TIME_LIMIT.as_secs()) " s. Examples (docs/database.md):"
                }
                ul class="examples" {
                    @for (what, sql) in examples() {
                        li { a href=(format!("/query?sql={}", encode(&sql))) { (what) } }
                    }
                }
                @match result {
                    None => {},
                    Some(Err(Failure(_, message))) => p class="error" { (message) },
                    Some(Ok(((columns, rows), truncated))) => {
                        p class="count" {
                            (rows.len()) " rows"
                            @if let Some(cut) = truncated { " (" (cut) ")" }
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
        .into_string(),
    )
}

/// The SQL box's result as CSV.
pub async fn query_csv(State(served): State<Served>, Query(form): Query<QueryForm>) -> Response {
    match user_query(&served, &form.sql).await {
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
        Err(failure) => failure.into_response(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_segments_are_percent_encoded() {
        assert_eq!(encode("a b/<c>"), "a%20b%2F%3Cc%3E");
        assert_eq!(sweep_href("cruise-2"), "/sweep/cruise-2");
    }
}
