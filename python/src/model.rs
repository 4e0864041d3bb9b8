//! The model from Python: `evaluate` (one wingbeat, or a table of them computed in parallel),
//! `trace` and `draw`. Wingbeats arrive in user units under their keys (`speed_mps`,
//! `climb_deg`, `frequency_hz`, ...), the same keys the results carry.

use crate::{CallOptions, call_options, failure, raised, refused_argument};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList, PyString};
use std::sync::{Arc, Mutex};
use wingbeat::commands::{self, Field};
use wingbeat::input::InputError;
use wingbeat::physics::{FlightCondition, Model, ModelSettings, VARIABLE_COUNT, Wingbeat};

/// The option sets a model-taking call accepts.
pub(crate) const MODEL_SETS: &[&str] = &["model"];

/// Columns of a wingbeat table, in the order Python packs them: the condition, then the eight
/// variables (`wingbeat.KINEMATICS`, then `wingbeat.ASYMMETRY`).
const INPUT_COLUMNS: usize = 2 + VARIABLE_COUNT;

/// The model of `options`, built once per bird, polar and settings and kept (a few of them), so
/// that a loop of evaluations does not rebuild it.
pub(crate) fn model_of(options: &CallOptions) -> PyResult<Arc<Model>> {
    struct Kept {
        bird: Arc<wingbeat::physics::Bird>,
        polar: Arc<wingbeat::physics::Polar>,
        settings: ModelSettings,
        model: Arc<Model>,
    }
    const KEPT: usize = 8;
    static CACHE: Mutex<Vec<Kept>> = Mutex::new(Vec::new());
    let settings = options
        .model
        .settings()
        .map_err(|e| raised(InputError::from(e).into()))?;
    let bird = options
        .bird
        .clone()
        .unwrap_or_else(|| Arc::clone(crate::inputs::pigeon()));
    let polar = options
        .polar
        .clone()
        .unwrap_or_else(|| Arc::clone(crate::inputs::naca6409()));
    settings
        .check_polar(&polar)
        .map_err(|e| raised(InputError::from(e).into()))?;
    let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(hit) = cache.iter().position(|k| {
        Arc::ptr_eq(&k.bird, &bird) && Arc::ptr_eq(&k.polar, &polar) && k.settings == settings
    }) {
        let kept = cache.remove(hit);
        let model = Arc::clone(&kept.model);
        cache.push(kept);
        return Ok(model);
    }
    let model = Arc::new(Model::new(
        (*bird).clone(),
        (*polar).clone(),
        settings.clone(),
    ));
    if cache.len() >= KEPT {
        cache.remove(0);
    }
    cache.push(Kept {
        bird,
        polar,
        settings,
        model: Arc::clone(&model),
    });
    Ok(model)
}

/// What made a result, as the keywords that make it again (a result's `settings`): every
/// model keyword (what was given, as given; the rest at the value the model used), `bird` as a
/// `Bird` and `polar` as the `Polar` given (None for the built-in one), and for a solve every
/// problem and solver keyword the same way. `**settings` passed back gives the same numbers.
pub(crate) fn keyword_settings<'py>(
    py: Python<'py>,
    options: &CallOptions,
    model: &Model,
    solve: Option<(
        &wingbeat::optimise::ProblemSpec,
        &wingbeat::optimise::SolverSettings,
    )>,
) -> PyResult<Bound<'py, PyDict>> {
    use wingbeat::options::{ModelOptions, ProblemOptions, SolverOptions};
    let mut made = keywords(&ModelOptions::of(model.settings()))?;
    // A model keyword given stays as given: a value through radians and back may not
    // round-trip. (The problem's are kept whole: given bounds are only some of the box.)
    made.extend(options.model_given.clone());
    if let Some((spec, solver)) = solve {
        made.extend(keywords(&ProblemOptions::of(spec))?);
        made.extend(keywords(&SolverOptions::of(solver))?);
    }
    let dict = crate::to_python(py, &serde_json::Value::Object(made))?
        .into_bound(py)
        .cast_into::<PyDict>()?;
    let bird = options
        .bird
        .clone()
        .unwrap_or_else(|| Arc::clone(crate::inputs::pigeon()));
    dict.set_item("bird", crate::inputs::Bird::wrap(bird))?;
    dict.set_item(
        "polar",
        options.polar.clone().map(crate::inputs::Polar::wrap),
    )?;
    Ok(dict)
}

/// One wingbeat in user units, checked: its condition and kinematics. `row` names the row of a
/// table in a refusal.
fn wingbeat_at(
    values: [f64; INPUT_COLUMNS],
    row: Option<usize>,
) -> Result<
    (
        FlightCondition,
        [f64; wingbeat::physics::VARIABLE_COUNT],
        Wingbeat<f64>,
    ),
    wingbeat::Error,
> {
    let at_row = |e: wingbeat::physics::limits::Invalid| -> wingbeat::Error {
        let message = match row {
            Some(row) => format!("row {row}: {}", e.message),
            None => e.message,
        };
        InputError::argument(&e.key, message).into()
    };
    let condition = FlightCondition::new(values[0], values[1]);
    condition.validate().map_err(at_row)?;
    let variables = variables_of(&values);
    let beat = commands::wingbeat_from_user(variables).map_err(at_row)?;
    Ok((condition, variables, beat))
}

/// The eight variables of a table's row.
fn variables_of(values: &[f64; INPUT_COLUMNS]) -> [f64; VARIABLE_COUNT] {
    values[2..].try_into().expect("eight variables")
}

/// A table's row: the condition and the eight variables.
fn row_of(
    speed_mps: f64,
    climb_deg: f64,
    variables: [f64; VARIABLE_COUNT],
) -> [f64; INPUT_COLUMNS] {
    let mut values = [speed_mps; INPUT_COLUMNS];
    values[1] = climb_deg;
    values[2..].copy_from_slice(&variables);
    values
}

/// `evaluate` of one wingbeat: `eval --json`'s object as a dict.
#[pyfunction]
#[pyo3(signature = (speed_mps, climb_deg, variables, options=None))]
pub(crate) fn evaluate<'py>(
    py: Python<'py>,
    speed_mps: f64,
    climb_deg: f64,
    variables: [f64; VARIABLE_COUNT],
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Py<PyAny>> {
    let options = call_options(options, MODEL_SETS)?;
    let values = row_of(speed_mps, climb_deg, variables);
    let (condition, variables, beat) = wingbeat_at(values, None).map_err(raised)?;
    let model = model_of(&options)?;
    let (evaluation, budget) = commands::evaluate(&model, &condition, &beat);
    // Every variable, asymmetry too, and pairs as components: the keys of a table's columns.
    let fields = commands::eval_fields(
        &model,
        &condition,
        (climb_deg, variables),
        &[true; VARIABLE_COUNT],
        &evaluation,
        &budget,
    );
    let scalars = fields.into_iter().flat_map(|(key, field)| match field {
        Field::Pair(p) => [
            Some((Key::Component(key, 'x'), Field::Number(p[0]))),
            Some((Key::Component(key, 'z'), Field::Number(p[1]))),
        ],
        other => [Some((Key::Whole(key), other)), None],
    });
    let scalars = scalars.flatten();
    // The keys made once: a loop of evaluations pays little more than the evaluations.
    static KEYS: pyo3::sync::PyOnceLock<Vec<Py<PyString>>> = pyo3::sync::PyOnceLock::new();
    let dict = PyDict::new(py);
    let mut made = KEYS.get(py).is_none().then(Vec::new);
    for (i, (key, field)) in scalars.enumerate() {
        let name = match KEYS.get(py).and_then(|keys| keys.get(i)) {
            Some(object) => object.bind(py).clone(),
            None => PyString::new(py, &key.text()),
        };
        if let Some(made) = made.as_mut() {
            made.push(name.clone().unbind());
        }
        match field {
            Field::Number(x) => dict.set_item(name, x)?,
            Field::Pair(p) => dict.set_item(name, PyList::new(py, p)?)?,
            Field::Text(t) => dict.set_item(name, PyString::intern(py, t))?,
        }
    }
    if let Some(made) = made {
        let _ = KEYS.get_or_init(py, || made);
    }
    Ok(dict.into_any().unbind())
}

/// A result's key: a field's, or one component of a pair's.
enum Key {
    Whole(&'static str),
    Component(&'static str, char),
}

impl Key {
    fn text(&self) -> String {
        match self {
            Key::Whole(key) => (*key).to_string(),
            Key::Component(key, axis) => commands::pair_component_key(key, *axis),
        }
    }
}

/// The rows of a packed table: `INPUT_COLUMNS` columns of `rows` native-endian doubles each,
/// one after another (what `numpy.ndarray.tobytes` gives of a 10 × n array).
fn unpack(table: &[u8], rows: usize) -> PyResult<Vec<[f64; INPUT_COLUMNS]>> {
    if table.len() != rows * INPUT_COLUMNS * 8 {
        return Err(failure(format!(
            "a packed table of {rows} rows has {} bytes, not {}",
            table.len(),
            rows * INPUT_COLUMNS * 8
        )));
    }
    let column = |c: usize, r: usize| {
        let at = (c * rows + r) * 8;
        f64::from_ne_bytes(table[at..at + 8].try_into().expect("eight bytes"))
    };
    Ok((0..rows)
        .map(|r| std::array::from_fn(|c| column(c, r)))
        .collect())
}

/// Runs `each` over `rows` on up to `threads` threads (without the GIL), in order.
fn in_parallel<T: Send>(
    rows: &[[f64; INPUT_COLUMNS]],
    threads: usize,
    each: impl Fn(usize, [f64; INPUT_COLUMNS]) -> Result<T, wingbeat::Error> + Sync,
) -> Result<Vec<T>, wingbeat::Error> {
    let chunk = rows.len().div_ceil(threads.max(1)).max(1);
    std::thread::scope(|scope| {
        let handles: Vec<_> = rows
            .chunks(chunk)
            .enumerate()
            .map(|(c, part)| {
                let each = &each;
                scope.spawn(move || {
                    part.iter()
                        .enumerate()
                        .map(|(i, &row)| each(c * chunk + i, row))
                        .collect::<Result<Vec<T>, _>>()
                })
            })
            .collect();
        let mut out = Vec::with_capacity(rows.len());
        for handle in handles {
            out.extend(handle.join().expect("an evaluation thread panicked")?);
        }
        Ok(out)
    })
}

/// Threads for a table of `rows` wingbeats: the default two, fewer for a short table.
fn table_threads(rows: usize, threads: f64) -> PyResult<usize> {
    wingbeat::runner::THREADS
        .check("threads", threads)
        .map_err(crate::refused)?;
    Ok((threads as usize).min(rows.div_ceil(16)).max(1))
}

/// A table call's wingbeats, model and threads.
type TableWork = (Vec<[f64; INPUT_COLUMNS]>, Arc<Model>, usize);

/// What a table call starts from: its rows unpacked, its model and its threads, all checked.
fn table_work(
    table: &Bound<'_, PyBytes>,
    rows: usize,
    threads: f64,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<TableWork> {
    let options = call_options(options, MODEL_SETS)?;
    let inputs = unpack(table.as_bytes(), rows)?;
    Ok((inputs, model_of(&options)?, table_threads(rows, threads)?))
}

/// `evaluate` of a table of wingbeats: `(columns, text)`, where `columns` maps each numeric
/// key (pairs as `_x_`/`_z_` components) to the packed doubles of every row, and `text` holds
/// the keys that are the same for every row (the modes).
#[pyfunction]
#[pyo3(signature = (table, rows, threads=2.0, options=None))]
pub(crate) fn evaluate_table<'py>(
    py: Python<'py>,
    table: &Bound<'py, PyBytes>,
    rows: usize,
    threads: f64,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Py<PyAny>, Py<PyAny>)> {
    let (inputs, model, threads) = table_work(table, rows, threads, options)?;
    // Every variable, asymmetry too: the columns do not depend on the values.
    let shown = [true; VARIABLE_COUNT];
    let evaluated = py
        .detach(|| {
            in_parallel(&inputs, threads, |row, values| {
                let (condition, variables, beat) = wingbeat_at(values, Some(row))?;
                let (evaluation, budget) = commands::evaluate(&model, &condition, &beat);
                Ok(commands::eval_fields(
                    &model,
                    &condition,
                    (values[1], variables),
                    &shown,
                    &evaluation,
                    &budget,
                ))
            })
        })
        .map_err(raised)?;
    let columns = PyDict::new(py);
    let text = PyDict::new(py);
    let Some(first) = evaluated.first() else {
        return Ok((columns.into_any().unbind(), text.into_any().unbind()));
    };
    for (f, (key, field)) in first.iter().enumerate() {
        let number = |r: &Vec<(&'static str, Field)>, component: usize| match r[f].1 {
            Field::Number(x) => x,
            Field::Pair(p) => p[component],
            Field::Text(_) => f64::NAN,
        };
        let pack = |component: usize| -> Vec<u8> {
            evaluated
                .iter()
                .flat_map(|r| number(r, component).to_ne_bytes())
                .collect()
        };
        match field {
            Field::Number(_) => columns.set_item(*key, PyBytes::new(py, &pack(0)))?,
            Field::Pair(_) => {
                for (component, axis) in [(0, 'x'), (1, 'z')] {
                    columns.set_item(
                        commands::pair_component_key(key, axis),
                        PyBytes::new(py, &pack(component)),
                    )?;
                }
            }
            Field::Text(t) => text.set_item(*key, *t)?,
        }
    }
    Ok((columns.into_any().unbind(), text.into_any().unbind()))
}

/// `trace` of a table of wingbeats: each of `TRACE_COLUMNS` as packed doubles, every row's
/// values (one per time step) one after another.
#[pyfunction]
#[pyo3(signature = (table, rows, threads=2.0, options=None))]
pub(crate) fn trace_table<'py>(
    py: Python<'py>,
    table: &Bound<'py, PyBytes>,
    rows: usize,
    threads: f64,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Py<PyAny>> {
    let (inputs, model, threads) = table_work(table, rows, threads, options)?;
    let traced = py
        .detach(|| {
            in_parallel(&inputs, threads, |row, values| {
                let (condition, _, beat) = wingbeat_at(values, (rows > 1).then_some(row))?;
                Ok(model
                    .trace(&condition, &beat)
                    .rows
                    .iter()
                    .map(commands::trace_values)
                    .collect::<Vec<_>>())
            })
        })
        .map_err(raised)?;
    let columns = PyDict::new(py);
    for (c, name) in commands::TRACE_COLUMNS.iter().enumerate() {
        let packed: Vec<u8> = traced
            .iter()
            .flatten()
            .flat_map(|values| values[c].to_ne_bytes())
            .collect();
        columns.set_item(*name, PyBytes::new(py, &packed))?;
    }
    Ok(columns.into_any().unbind())
}

/// The drawing options of a call.
fn draw_request(
    phases: usize,
    views: Option<Vec<String>>,
    animate: bool,
    slow: f64,
) -> commands::DrawRequest {
    commands::DrawRequest {
        phases,
        views,
        animate,
        slow,
    }
}

/// `draw` of a wingbeat given by its numbers: the SVG.
#[pyfunction]
#[pyo3(signature = (speed_mps, climb_deg, variables, phases, views, animate, slow, options=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn draw<'py>(
    py: Python<'py>,
    speed_mps: f64,
    climb_deg: f64,
    variables: [f64; VARIABLE_COUNT],
    phases: usize,
    views: Option<Vec<String>>,
    animate: bool,
    slow: f64,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<String> {
    let options = call_options(options, MODEL_SETS)?;
    let values = row_of(speed_mps, climb_deg, variables);
    let (condition, variables, _) = wingbeat_at(values, None).map_err(raised)?;
    let model = model_of(&options)?;
    let wingbeat = commands::StoredWingbeat {
        model: (*model).clone(),
        condition,
        variables,
        origin: String::new(),
    };
    let request = draw_request(phases, views, animate, slow);
    py.detach(|| commands::draw(&wingbeat, &request))
        .map_err(raised)
}

/// `draw` of a stored solution: by `solution` id, or the global solution of `sweep` at
/// `speed_mps` and `climb_deg`.
#[pyfunction]
#[pyo3(signature = (db, solution, sweep, speed_mps, climb_deg, phases, views, animate, slow))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn draw_stored(
    py: Python<'_>,
    db: String,
    solution: Option<i64>,
    sweep: Option<String>,
    speed_mps: Option<f64>,
    climb_deg: f64,
    phases: usize,
    views: Option<Vec<String>>,
    animate: bool,
    slow: f64,
) -> PyResult<String> {
    let location = crate::store::location(&db)?;
    let request = draw_request(phases, views, animate, slow);
    let found = match (solution, sweep, speed_mps) {
        (Some(id), None, None) => py.detach(|| {
            crate::runtime()?
                .block_on(wingbeat::store::Store::reading(&location, async |store| {
                    commands::stored_solution(store, id).await
                }))
                .map_err(raised)
        })?,
        (None, Some(sweep), Some(speed)) => py.detach(|| {
            crate::runtime()?
                .block_on(wingbeat::store::Store::reading(&location, async |store| {
                    commands::global_solution(store, &sweep, speed, climb_deg).await
                }))
                .map_err(raised)
        })?,
        _ => {
            return Err(refused_argument(
                "solution",
                "give a stored solution's id as solution=, or sweep= and speed_mps= (and \
                 climb_deg=) for a sweep's global solution",
            ));
        }
    };
    py.detach(|| commands::draw(&found, &request))
        .map_err(raised)
}

/// The settings a call's options make (a result's `settings`): every model keyword, the bird
/// and the polar ([`keyword_settings`]).
#[pyfunction]
#[pyo3(signature = (options=None))]
pub(crate) fn settings<'py>(
    py: Python<'py>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Py<PyAny>> {
    let options = call_options(options, MODEL_SETS)?;
    let model = model_of(&options)?;
    Ok(keyword_settings(py, &options, &model, None)?
        .into_any()
        .unbind())
}

/// Every option's default, by its keyword: the model's, the problem's and the solver's at
/// the values a call that gives none uses (None where the default is a file's, or the bird's
/// own). What the package's generated signatures show.
#[pyfunction]
pub(crate) fn option_defaults(py: Python<'_>) -> PyResult<Py<PyAny>> {
    use wingbeat::options::{ModelOptions, ProblemOptions, SolverOptions};
    let mut all = keywords(&ModelOptions::of(&ModelSettings::default()))?;
    all.extend(keywords(&ProblemOptions::of(
        &wingbeat::optimise::ProblemSpec::default(),
    ))?);
    all.extend(keywords(&SolverOptions::of(
        &wingbeat::optimise::SolverSettings::default(),
    ))?);
    crate::to_python(py, &serde_json::Value::Object(all))
}

/// An option set as its keywords and values.
fn keywords(
    options: &impl serde::Serialize,
) -> PyResult<serde_json::Map<String, serde_json::Value>> {
    match serde_json::to_value(options).map_err(|e| failure(e.to_string()))? {
        serde_json::Value::Object(map) => Ok(map),
        _ => Err(failure("an option set is not a table")),
    }
}

/// Seconds a plain Rust loop takes over the wingbeats of `table` on one thread, building the
/// same fields as `evaluate_table` but no Python objects: the yardstick of
/// `examples/overhead.py`.
#[pyfunction]
#[pyo3(signature = (table, rows, options=None))]
pub(crate) fn rust_loop_seconds<'py>(
    py: Python<'py>,
    table: &Bound<'py, PyBytes>,
    rows: usize,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<f64> {
    let options = call_options(options, MODEL_SETS)?;
    let inputs = unpack(table.as_bytes(), rows)?;
    let model = model_of(&options)?;
    py.detach(|| {
        let begin = std::time::Instant::now();
        let mut checksum = 0.0;
        for (row, values) in inputs.iter().enumerate() {
            let (condition, variables, beat) = wingbeat_at(*values, Some(row))?;
            let (evaluation, budget) = commands::evaluate(&model, &condition, &beat);
            let fields = commands::eval_fields(
                &model,
                &condition,
                (values[1], variables),
                &commands::shown_variables([&variables]),
                &evaluation,
                &budget,
            );
            if let Some((_, Field::Number(power))) = fields.iter().find(|(k, _)| *k == "power_w") {
                checksum += power;
            }
        }
        std::hint::black_box(checksum);
        Ok(begin.elapsed().as_secs_f64())
    })
    .map_err(raised)
}
