//! The operations behind the commands, as plain data: the objects `eval --json` and
//! `solve --json` print, the columns of a trace, a whole sweep run with its summary, and the
//! read-only query. The command line and the Python package both call these, so what they give
//! agrees to the bit, and the names of the arguments a refusal names come from one table.

use crate::Result;
use crate::input::InputError;
use crate::optimise::{
    ConditionResult, OptimumClass, ProblemSpec, RunResult, SolverSettings, Variable,
    has_paper_asymmetry,
};
use crate::options::{ModelOptions, ProblemOptions, SolverOptions};
use crate::runner::{RunOptions, RunSummary, run_sweep};
use crate::store::{Location, Store, SweepStatus};
pub use crate::stored::{StoredWingbeat, global_solution, stored_solution, wingbeat_of};
use crate::sweep::SweepDefinition;
use serde_json::{Value, json};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use wingbeat_physics::limits::Invalid;
use wingbeat_physics::{
    Bird, EnergyBudget, Evaluation, FlightCondition, Model, Polar, TraceRow, VARIABLE_COUNT,
    Wingbeat,
};

/// The eight variables from user units (Hz, degrees, fraction; the paper's five then the
/// asymmetry's three), each checked against its physical range under its key
/// (`frequency_hz`, `elevation_amplitude_deg`, ...).
pub fn wingbeat_from_user(
    values: [f64; VARIABLE_COUNT],
) -> std::result::Result<Wingbeat<f64>, Invalid> {
    for (variable, value) in Variable::EVERY.into_iter().zip(values) {
        variable.physical_limit().check(variable.key(), value)?;
    }
    Ok(Wingbeat::from_variables(
        Variable::EVERY.map(|v| v.from_user(values[v.index()])),
    ))
}

/// The model of `options`: its bird and polar files read (relative to the working directory;
/// the built-in pigeon and polar where none is named), its settings checked.
pub fn model(options: &ModelOptions) -> Result<Model> {
    model_with(options, None, None)
}

/// [`model`], with a bird and a polar given as values where the caller has them (the Python
/// package's `Bird` and `Polar`), in place of the options' files.
pub fn model_with(
    options: &ModelOptions,
    bird: Option<Bird>,
    polar: Option<Polar>,
) -> Result<Model> {
    let settings = options.settings().map_err(InputError::from)?;
    let bird = match (bird, &options.bird) {
        (Some(bird), _) => bird,
        (None, Some(path)) => crate::input::load_bird(path)
            .map_err(|e| InputError::argument("bird", e.to_string()))?,
        (None, None) => Bird::pigeon(),
    };
    let polar = match (polar, &options.polar) {
        (Some(polar), _) => polar,
        (None, Some(path)) => crate::input::load_polar(path)
            .map_err(|e| InputError::argument("polar", e.to_string()))?,
        (None, None) => Polar::default_naca6409(),
    };
    settings
        .check_polar(&polar)
        .map_err(|e| InputError::argument(&e.key, e.message))?;
    Ok(Model::new(bird, polar, settings))
}

/// The problem and solver of `problem` and `solver`, checked, and `starts` checked against the
/// problem's start count.
pub fn problem(
    problem: &ProblemOptions,
    solver: &SolverOptions,
    starts: Option<&[usize]>,
) -> Result<(ProblemSpec, SolverSettings)> {
    let spec = problem.spec().map_err(InputError::from)?;
    let settings = solver.settings().map_err(InputError::from)?;
    let count = spec.start_count();
    if let Some(&bad) = starts.unwrap_or_default().iter().find(|&&i| i >= count) {
        return Err(InputError::argument(
            "starts",
            format!("{bad}; allowed 0 to {} ({count} starts)", count - 1),
        )
        .into());
    }
    Ok((spec, settings))
}

/// One wingbeat's evaluation and energy budget, by the fast path a solve uses (so `eval` at a
/// stored solution's kinematics gives its stored power).
pub fn evaluate(
    model: &Model,
    condition: &FlightCondition,
    wingbeat: &Wingbeat<f64>,
) -> (Evaluation<f64>, EnergyBudget) {
    model.evaluate_with_budget(condition, wingbeat)
}

/// One value of an output object: a number, an `[x, z]` pair, or a name.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Field {
    /// A number.
    Number(f64),
    /// A pair `[x, z]`.
    Pair([f64; 2]),
    /// A name (a mode).
    Text(&'static str),
}

/// Which of the eight variables an output of the wingbeats `rows` (user units) shows: the
/// paper's five always, each of the asymmetry's where some row's is not the paper's.
pub fn shown_variables<'a>(
    rows: impl IntoIterator<Item = &'a [f64; VARIABLE_COUNT]>,
) -> [bool; VARIABLE_COUNT] {
    let mut shown = Variable::EVERY.map(|v| v.paper_value().is_none());
    for row in rows {
        for v in Variable::ASYMMETRY {
            shown[v.index()] |= v.paper_value() != Some(row[v.index()]);
        }
    }
    shown
}

/// The fields of the object `eval --json` prints, by key: the inputs (the climb angle and the
/// `variables` in user units, as given, those `shown` of them: [`shown_variables`]), the
/// forces, the power and its parts, and the energy budget. [`eval_json`] makes the object; the
/// Python package makes its dicts and tables from the same list.
pub fn eval_fields(
    model: &Model,
    condition: &FlightCondition,
    (climb_deg, variables): (f64, [f64; VARIABLE_COUNT]),
    shown: &[bool; VARIABLE_COUNT],
    evaluation: &Evaluation<f64>,
    budget: &EnergyBudget,
) -> Vec<(&'static str, Field)> {
    let settings = model.settings();
    let mut fields = vec![
        ("speed_mps", Field::Number(condition.speed_mps)),
        ("climb_deg", Field::Number(climb_deg)),
    ];
    for v in Variable::EVERY {
        if shown[v.index()] {
            fields.push((v.key(), Field::Number(variables[v.index()])));
        }
    }
    fields.extend([
        ("power_mode", Field::Text(settings.power.name())),
        ("induced_mode", Field::Text(settings.induced.name())),
        ("required_force_n", Field::Pair(evaluation.required_force_n)),
        ("mean_force_n", Field::Pair(evaluation.mean_force_n)),
        ("residual_n", Field::Pair(evaluation.residual_n())),
        (
            "induced_velocity_mps",
            Field::Pair(evaluation.induced_velocity_mps),
        ),
        ("disc_area_m2", Field::Number(evaluation.disc_area_m2)),
        ("power_w", Field::Number(evaluation.power_w)),
        (
            "aerodynamic_power_w",
            Field::Number(evaluation.aerodynamic_power_w),
        ),
        (
            "inertial_power_w",
            Field::Number(evaluation.inertial_power_w()),
        ),
        (
            "min_hand_clearance_m",
            Field::Number(evaluation.min_hand_clearance_m),
        ),
    ]);
    fields.extend(budget_fields(budget).map(|(k, v)| (k, Field::Number(v))));
    fields
}

/// The object `eval --json` prints ([`eval_fields`]).
pub fn eval_json(
    model: &Model,
    condition: &FlightCondition,
    climb_deg: f64,
    variables: [f64; VARIABLE_COUNT],
    evaluation: &Evaluation<f64>,
    budget: &EnergyBudget,
) -> Value {
    let fields = eval_fields(
        model,
        condition,
        (climb_deg, variables),
        &shown_variables([&variables]),
        evaluation,
        budget,
    );
    let object: serde_json::Map<String, Value> = fields
        .into_iter()
        .map(|(key, field)| {
            let value = match field {
                Field::Number(x) => json!(x),
                Field::Pair(p) => json!(p),
                Field::Text(t) => json!(t),
            };
            (key.to_string(), value)
        })
        .collect();
    Value::Object(object)
}

/// The energy budget's five keys and values.
pub fn budget_fields(budget: &EnergyBudget) -> [(&'static str, f64); 5] {
    [
        ("flight_power_w", budget.flight_power_w),
        ("induced_power_w", budget.induced_power_w),
        ("profile_power_w", budget.profile_power_w),
        ("aerodynamic_work_w", budget.aerodynamic_work_w),
        ("energy_deficit_w", budget.energy_deficit_w()),
    ]
}

/// The budget's five keys on a JSON object.
fn add_budget(object: &mut Value, budget: &EnergyBudget) {
    for (key, value) in budget_fields(budget) {
        object[key] = json!(value);
    }
}

/// The columns of a trace (`eval --trace`, and the Python package's `trace`), in order.
pub const TRACE_COLUMNS: [&str; 15] = [
    "phase",
    "elevation_deg",
    "pronation_deg",
    "stroke_plane_deg",
    "extension",
    "circumduction_deg",
    "power_w",
    "force_x_n",
    "force_y_n",
    "force_z_n",
    "tip_x_m",
    "tip_y_m",
    "tip_z_m",
    "alpha_three_quarter_span_deg",
    "profile_power_w",
];

/// One trace row's values, in the order of [`TRACE_COLUMNS`].
pub fn trace_values(row: &TraceRow) -> [f64; 15] {
    [
        row.phase,
        row.elevation_deg,
        row.pronation_deg,
        row.stroke_plane_deg,
        row.extension,
        row.circumduction_deg,
        row.power_w,
        row.force_n[0],
        row.force_n[1],
        row.force_n[2],
        row.tip_m[0],
        row.tip_m[1],
        row.tip_m[2],
        row.alpha_three_quarter_span_deg,
        row.profile_power_w,
    ]
}

/// One run as `solve --json` prints it, with the variables `shown` ([`shown_variables`]).
pub fn run_json(
    run: &RunResult,
    class: Option<OptimumClass>,
    shown: &[bool; VARIABLE_COUNT],
) -> Value {
    let mut object = json!({
        "start_index": run.start_index,
        "converged": run.converged,
        "reason": run.reason.name(),
        "power_w": run.power_w,
        "class": class,
        "iterations": run.iterations,
        "evaluations": run.evaluations,
        "value_passes": run.passes.value,
        "gradient_passes": run.passes.gradient,
        "residual_x_n": run.residual_n[0],
        "residual_z_n": run.residual_n[1],
    });
    for v in Variable::EVERY {
        if shown[v.index()] {
            object[v.key()] = json!(run.variables[v.index()]);
        }
    }
    add_budget(&mut object, &run.energy);
    if !run.detail.is_empty() {
        object["detail"] = json!(run.detail);
    }
    object
}

/// The object `solve --json` prints: the condition, the global run and every run (each with
/// the asymmetry's keys where some run's is not the paper's).
pub fn solve_json(result: &ConditionResult, climb_deg: f64) -> Value {
    let shown = shown_variables(result.runs.iter().map(|r| &r.variables));
    let runs: Vec<Value> = result
        .runs
        .iter()
        .zip(&result.classes)
        .map(|(r, c)| run_json(r, *c, &shown))
        .collect();
    let global = result
        .global()
        .map(|g| run_json(g, Some(OptimumClass::Global), &shown));
    json!({
        "speed_mps": result.speed_mps,
        "climb_deg": climb_deg,
        "global": global,
        "runs": runs,
    })
}

/// What a sweep run did, with the sweep's state after it.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// The sweep's name.
    pub sweep: String,
    /// Whether this run expanded it (it was not in the database).
    pub expanded: bool,
    /// What this run committed.
    pub summary: RunSummary,
    /// The sweep in the database after the run.
    pub status: SweepStatus,
    /// For a retry, how many failed jobs it put back to pending.
    pub retried: Option<u64>,
    /// Where the run ended with jobs still running under other runners that may be alive:
    /// who holds them.
    pub held: Vec<crate::store::Holder>,
}

impl SweepReport {
    /// Whether the sweep is finished: nothing pending, nothing running, its expansion done.
    pub fn is_finished(&self) -> bool {
        let s = &self.status;
        s.expanded && s.pending == 0 && s.running == 0
    }
}

impl SweepReport {
    /// The report as JSON (the Python package's `run_sweep` returns it).
    pub fn to_json(&self) -> Value {
        let s = &self.status;
        json!({
            "sweep": self.sweep,
            "expanded": self.expanded,
            "done_this_run": self.summary.done,
            "failed_this_run": self.summary.failed,
            "interrupted": self.summary.interrupted,
            "wall_time_s": self.summary.wall_time_s,
            "skipped_this_run": self.summary.skipped,
            "done": s.done,
            "failed": s.failed,
            "skipped": s.skipped,
            "pending": s.pending + s.running,
            "conditions": s.conditions,
            "conditions_finished": s.conditions_finished,
            "conditions_infeasible": s.conditions_infeasible,
            "retried": self.retried,
            "finished": self.is_finished(),
            "held_by": self.held.iter().map(|h| json!({
                "runner": h.runner_id,
                "host": h.host,
                "pid": h.pid,
                "heartbeat_age_s": h.age_ms.map(|ms| ms as f64 / 1000.0),
                "jobs": h.jobs,
            })).collect::<Vec<_>>(),
        })
    }
}

/// `sweep run`: expands `definition` into `store` (or finds it expanded; `replace` discards a
/// stored sweep of the same name from another definition), then [`run_expanded_sweep`].
pub async fn run_sweep_definition(
    store: &Store,
    definition: &SweepDefinition,
    replace: bool,
    options: &RunOptions,
    stop: Arc<AtomicBool>,
) -> Result<SweepReport> {
    let expansion = store
        .expand_until(&definition.plan(), replace, &stop)
        .await?;
    if !expansion.complete {
        let status = status_of(store, &definition.name).await?;
        return Ok(SweepReport {
            sweep: definition.name.clone(),
            expanded: true,
            summary: crate::runner::RunSummary {
                interrupted: true,
                ..Default::default()
            },
            status,
            retried: None,
            held: Vec::new(),
        });
    }
    let mut report =
        run_expanded_sweep(store, definition, expansion.sweep.id, options, stop).await?;
    report.expanded = expansion.created;
    Ok(report)
}

/// Solves every pending job of the expanded sweep `sweep_id` until none is left or `stop` is
/// set, and reports what the run did and where the sweep stands.
pub async fn run_expanded_sweep(
    store: &Store,
    definition: &SweepDefinition,
    sweep_id: i64,
    options: &RunOptions,
    stop: Arc<AtomicBool>,
) -> Result<SweepReport> {
    let summary = run_sweep(store, definition, sweep_id, options, stop).await?;
    let status = status_of(store, &definition.name).await?;
    let held = if status.running > 0 {
        store.holders(sweep_id).await?
    } else {
        Vec::new()
    };
    Ok(SweepReport {
        sweep: definition.name.clone(),
        expanded: false,
        summary,
        status,
        retried: None,
        held,
    })
}

/// The status of sweep `name` (empty if it is not stored).
async fn status_of(store: &Store, name: &str) -> Result<SweepStatus> {
    Ok(store
        .status(Some(name))
        .await?
        .into_iter()
        .next()
        .unwrap_or_default())
}

/// `query`: one statement on the database opened read-only, as column names and rows, with
/// text values bound to its `$1`, `$2`, … placeholders. A statement that could write is refused
/// before it runs, naming what was refused ([`Store::read_only_query`]).
pub async fn read_only_query(
    location: &Location,
    sql: &str,
    params: &[&str],
) -> Result<(Vec<String>, Vec<Vec<Value>>)> {
    Store::reading(location, async |store| {
        store
            .refuse_if_damaged(crate::store::QUERY_CHECK_LIMIT_BYTES)
            .await?;
        Ok(store
            .read_only_query(sql, params, crate::store::ReadLimits::NONE)
            .await?
            .0)
    })
    .await
    .map_err(|e: crate::Error| e.at(location))
}

/// `db check`: SQLite's integrity check and every sweep's invariants
/// ([`Store::check`]), plus whether each stored definition still reads as a sweep. A file SQLite
/// cannot even open as a database is reported as damaged, not as an error.
pub async fn check_database(location: &Location) -> Result<crate::store::CheckReport> {
    use crate::store::{CheckReport, StorageFault};
    let store = match Store::open_for_check(location).await {
        Ok(store) => store,
        Err(crate::store::StoreError::Storage(e)) if e.fault == StorageFault::Malformed => {
            return Ok(CheckReport {
                integrity: vec![e.detail],
                integrity_checked: true,
                ..Default::default()
            });
        }
        Err(e) => return Err(e.into()),
    };
    let (_, host, _) = crate::runner::runner_identity();
    let result = store
        .check(&host, crate::runner::RunOptions::default().stale_after)
        .await;
    let definitions = match &result {
        Ok(report) if report.unreadable.is_empty() => store.sweeps().await.ok(),
        _ => None,
    };
    store.close().await?;
    let mut report = result?;
    for sweep in definitions.unwrap_or_default() {
        if let Err(e) = SweepDefinition::from_canonical_json(&sweep.definition_json)
            && let Some(findings) = report.sweeps.iter_mut().find(|f| f.name == sweep.name)
        {
            findings
                .problems
                .push(format!("its stored definition cannot be read: {e}"));
        }
    }
    Ok(report)
}

/// What `sweep retry` is asked to do.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RetryRequest {
    /// Only the conditions at these (speed m/s, climb degrees); all when empty.
    pub conditions: Vec<(f64, f64)>,
    /// Solver settings to record on the retried jobs (each job's last ones otherwise).
    pub solver: SolverOptions,
    /// Also the conditions found infeasible (their failed and skipped jobs), clearing that.
    pub infeasible: bool,
}

/// `sweep retry`'s first step: the failed jobs of sweep `name` (those of the conditions asked
/// for) back to pending, each with the solver settings of its next attempt recorded. A retry
/// never repeats the failed computation: each job starts from its start point moved by its
/// attempt count's perturbation (docs/sweep-file.md, "Retrying"). Returns the sweep's
/// definition and id, and how many jobs.
pub async fn retry_failed(
    store: &Store,
    name: &str,
    request: &RetryRequest,
) -> Result<(SweepDefinition, i64, u64)> {
    let sweep = store.sweep(name).await?;
    let definition = SweepDefinition::from_canonical_json(&sweep.definition_json)?;
    let conditions = store.conditions(sweep.id).await?;
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
    let mut ids: Vec<i64> = Vec::new();
    for &(speed, climb) in &request.conditions {
        let matching: Vec<i64> = conditions
            .iter()
            .filter(|c| close(c.speed_mps, speed) && close(c.climb_deg, climb))
            .map(|c| c.id)
            .collect();
        if matching.is_empty() {
            return Err(crate::store::NotFound::Condition {
                sweep: name.to_string(),
                speed_mps: speed,
                climb_deg: climb,
                speeds: conditions
                    .iter()
                    .filter(|c| close(c.climb_deg, climb))
                    .map(|c| c.speed_mps)
                    .collect(),
            }
            .into());
        }
        ids.extend(matching);
    }
    let base = definition.solver;
    let next = |previous: Option<SolverSettings>, attempts: i64| {
        let mut settings = previous.unwrap_or(base);
        request.solver.apply(&mut settings);
        settings.perturbation = u32::try_from(attempts.max(1)).unwrap_or(u32::MAX);
        settings
    };
    next(None, 1).validate().map_err(InputError::from)?;
    let filter = (!ids.is_empty()).then_some(ids.as_slice());
    let count = store
        .retry(sweep.id, filter, request.infeasible, next)
        .await?;
    Ok((definition, sweep.id, count))
}

/// How to draw a wingbeat (`wingbeat draw`'s and `wingbeat.draw`'s options).
#[derive(Debug, Clone, PartialEq)]
pub struct DrawRequest {
    /// Moments of the beat to draw, 1 to 64.
    pub phases: usize,
    /// Views by name (`front`, `side`, `top`); `None` for all three (front and side when
    /// animated).
    pub views: Option<Vec<String>>,
    /// One looping animation of the whole beat instead.
    pub animate: bool,
    /// With `animate`: how many times slower than the real beat, 1 to 10000.
    pub slow: f64,
}

impl Default for DrawRequest {
    fn default() -> Self {
        Self {
            phases: 8,
            views: None,
            animate: false,
            slow: 10.0,
        }
    }
}

/// Moments a picture may draw.
const PHASES: wingbeat_physics::limits::Limit = wingbeat_physics::limits::Limit::whole(1.0, 64.0);
/// How much slower than the real beat an animation may play.
const SLOW: wingbeat_physics::limits::Limit =
    wingbeat_physics::limits::Limit::new(1.0, 10_000.0, "");

/// Both wings of `wingbeat` drawn through the beat (SVG), captioned with the bird, `origin`,
/// the condition, the kinematics and the power.
pub fn draw(wingbeat: &StoredWingbeat, request: &DrawRequest) -> Result<String> {
    use crate::report::drawing::{self, Subject, View};
    PHASES
        .check("phases", request.phases as f64)
        .map_err(InputError::from)?;
    SLOW.check("slow", request.slow).map_err(InputError::from)?;
    let views: Vec<View> = match &request.views {
        None if request.animate => vec![View::Front, View::Side],
        None => View::ALL.to_vec(),
        Some(names) => names
            .iter()
            .map(|n| {
                View::parse(n).ok_or_else(|| {
                    InputError::argument("views", format!("`{n}`; allowed front, side, top"))
                })
            })
            .collect::<std::result::Result<_, _>>()?,
    };
    let (model, condition, v) = (&wingbeat.model, &wingbeat.condition, wingbeat.variables);
    let beat = wingbeat_from_user(v).map_err(InputError::from)?;
    let (evaluation, _) = evaluate(model, condition, &beat);
    // The asymmetry only where it is not the paper's.
    let asymmetry = if has_paper_asymmetry(&v) {
        String::new()
    } else {
        format!(", Φ0 {:.1}°, Θ0 {:.1}°, τ {:.2}", v[5], v[6], v[7])
    };
    let caption = format!(
        "{}{}, {} m/s, climb {}°: f {:.2} Hz, Φ {:.1}°, Θ {:.1}°, γ {:.1}°, E {:.2}{asymmetry}; {:.2} W ({} power)",
        model.bird().name,
        wingbeat.origin,
        condition.speed_mps,
        condition.climb_deg(),
        v[0],
        v[1],
        v[2],
        v[3],
        v[4],
        evaluation.power_w,
        model.settings().power.name()
    );
    let subject = Subject {
        model,
        wingbeat: beat,
        caption,
    };
    Ok(if request.animate {
        drawing::animation(&subject, &views, request.slow, 48)
    } else {
        drawing::beat(&subject, request.phases, &views)
    })
}

/// The key of component `axis` (`x` or `z`) of the pair field `key`, for tables with one column
/// per number: `required_force_n` gives `required_force_x_n`, `induced_velocity_mps` gives
/// `induced_velocity_x_mps`.
pub fn pair_component_key(key: &str, axis: char) -> String {
    match key.rsplit_once('_') {
        Some((name, unit)) => format!("{name}_{axis}_{unit}"),
        None => format!("{key}_{axis}"),
    }
}

/// A query's cell as text: nothing for NULL, a string as it is, anything else as JSON writes it
/// (numbers in full).
pub fn query_cell(value: &Value) -> String {
    match value {
        Value::Null => String::new(),
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// A query's rows as CSV (the `csv` crate quotes what needs quoting), a header of `columns`
/// first: `wingbeat query --csv`, `export` and `serve`'s CSV download.
pub fn write_csv(
    columns: &[String],
    rows: &[Vec<Value>],
    out: impl std::io::Write,
) -> std::result::Result<(), csv::Error> {
    let mut writer = csv::Writer::from_writer(out);
    writer.write_record(columns)?;
    for r in rows {
        writer.write_record(r.iter().map(query_cell))?;
    }
    writer.flush()?;
    Ok(())
}
