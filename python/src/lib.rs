//! `wingbeat._wingbeat`: the native part of the `wingbeat` Python package (PyO3). It calls the
//! Rust library directly and builds every result with `wingbeat::commands`, as the command line
//! does, so the two agree to the bit. Options arrive as one dict of keywords and are read by
//! the library's own option sets (`wingbeat::options`), so a keyword is the sweep file's key and
//! is checked by the same rule. The Python-facing API, its docstrings and its NumPy and pandas
//! conversions are in `wingbeat/__init__.py`.
//!
//! Files: `inputs.rs` (`Bird`, `Polar`), `model.rs` (`evaluate`, `trace`, `draw`), `solve.rs`,
//! `store.rs` (sweeps, queries, reports).

use pyo3::exceptions::{PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyType};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;
use wingbeat::Interface;
use wingbeat::options::{ModelOptions, ProblemOptions, SolverOptions};

mod inputs;
mod model;
mod solve;
mod store;

/// The package's exception classes (`wingbeat.Error` and its subclasses, defined in Python so
/// that `InputError` can also be a `ValueError`), registered when the package is imported.
static EXCEPTIONS: pyo3::sync::PyOnceLock<[Py<PyType>; 4]> = pyo3::sync::PyOnceLock::new();

/// Registers the exception classes: `Error`, `InputError`, `DatabaseError`, `ConflictError`.
#[pyfunction]
fn register_exceptions(
    py: Python<'_>,
    error: Py<PyType>,
    input: Py<PyType>,
    database: Py<PyType>,
    conflict: Py<PyType>,
) -> PyResult<()> {
    let _ = EXCEPTIONS.set(py, [error, input, database, conflict]);
    Ok(())
}

/// What an exception carries beside its message, as attributes (`None` where the error has
/// none): the refused argument's or file's key, the file it is in and its line, the database,
/// and the sweep.
#[derive(Default)]
struct Fields {
    key: Option<String>,
    source: Option<String>,
    line: Option<usize>,
    path: Option<String>,
    sweep: Option<String>,
}

impl Fields {
    /// The fields of a library error.
    fn of(error: &wingbeat::Error) -> Self {
        use wingbeat::error::{Conflict, NotFound};
        let named = |s: &str| (!s.is_empty()).then(|| s.to_string());
        match error {
            wingbeat::Error::Input(e) => Self {
                key: named(&e.key),
                source: named(&e.source),
                line: e.line,
                ..Self::default()
            },
            wingbeat::Error::Storage(e) => Self {
                path: e.location.clone(),
                ..Self::default()
            },
            wingbeat::Error::QueryRefused(refusal) => Self {
                key: Some(if refusal.parameters { "params" } else { "sql" }.into()),
                ..Self::default()
            },
            wingbeat::Error::NotFound(NotFound::Sweep { name, database }) => Self {
                path: Some(database.clone()),
                sweep: Some(name.clone()),
                ..Self::default()
            },
            wingbeat::Error::NotFound(NotFound::Solution { database, .. }) => Self {
                key: Some("solution".into()),
                path: Some(database.clone()),
                ..Self::default()
            },
            wingbeat::Error::NotFound(NotFound::Condition { sweep, .. }) => Self {
                key: Some("speed_mps".into()),
                sweep: Some(sweep.clone()),
                ..Self::default()
            },
            wingbeat::Error::Conflict(Conflict::Definition { sweep, .. }) => Self {
                key: Some("replace".into()),
                sweep: Some(sweep.clone()),
                ..Self::default()
            },
            wingbeat::Error::Conflict(Conflict::Pull { sweep, target }) => Self {
                path: Some(target.clone()),
                sweep: Some(sweep.clone()),
                ..Self::default()
            },
            _ => Self::default(),
        }
    }
}

/// An exception of registered class `which` (0 `Error` .. 3 `ConflictError`) with `fields` as
/// its attributes.
fn exception(which: usize, message: String, fields: Fields) -> PyErr {
    Python::attach(|py| match EXCEPTIONS.get(py) {
        Some(classes) => {
            let err = PyErr::from_type(classes[which].bind(py).clone(), message);
            let value = err.value(py);
            let set = || -> PyResult<()> {
                value.setattr("key", fields.key)?;
                value.setattr("source", fields.source)?;
                value.setattr("line", fields.line)?;
                value.setattr("path", fields.path)?;
                value.setattr("sweep", fields.sweep)?;
                Ok(())
            };
            match set() {
                Ok(()) => err,
                Err(e) => e,
            }
        }
        None => PyValueError::new_err(message),
    })
}

/// The Python exception of a library error, its message naming Python's own arguments and its
/// attributes the error's own data ([`Fields`]).
pub(crate) fn raised(error: wingbeat::Error) -> PyErr {
    let message = error.message(Interface::Python);
    let which = match error {
        wingbeat::Error::Input(_)
        | wingbeat::Error::QueryRefused(_)
        | wingbeat::Error::NotFound(_) => 1,
        wingbeat::Error::Storage(_) | wingbeat::Error::Unreadable(_) => 2,
        wingbeat::Error::Conflict(_) => 3,
        wingbeat::Error::Runtime(_) | wingbeat::Error::Server(_) => 0,
    };
    exception(which, message, Fields::of(&error))
}

/// A failure of this package's own, not the library's.
pub(crate) fn failure(message: impl Into<String>) -> PyErr {
    exception(0, message.into(), Fields::default())
}

/// A refused value, named as Python names its argument.
pub(crate) fn refused(invalid: wingbeat::physics::limits::Invalid) -> PyErr {
    raised(wingbeat::input::InputError::from(invalid).into())
}

/// A refused argument `key`.
pub(crate) fn refused_argument(key: &str, message: impl Into<String>) -> PyErr {
    raised(wingbeat::input::InputError::argument(key, message).into())
}

/// A JSON value as the Python object `json.loads` would give.
pub(crate) fn to_python(py: Python<'_>, value: &serde_json::Value) -> PyResult<Py<PyAny>> {
    use serde_json::Value;
    Ok(match value {
        Value::Null => py.None(),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any().unbind(),
        Value::Number(n) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) if !n.is_f64() => i.into_pyobject(py)?.into_any().unbind(),
            (_, Some(f)) => f.into_pyobject(py)?.into_any().unbind(),
            _ => py.None(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(to_python(py, item)?)?;
            }
            list.into_any().unbind()
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, v) in map {
                dict.set_item(k, to_python(py, v)?)?;
            }
            dict.into_any().unbind()
        }
    })
}

/// A Python value as JSON, for the option sets' serde: `None`, booleans, whole numbers (a float
/// that is whole becomes one, so that counts may arrive as floats), numbers, strings, and
/// lists, tuples and dicts of them. `key` names the argument in a refusal.
pub(crate) fn to_json(value: &Bound<'_, PyAny>, key: &str) -> PyResult<serde_json::Value> {
    use serde_json::Value;
    if value.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = value.cast::<pyo3::types::PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if let Ok(text) = value.extract::<String>() {
        return Ok(Value::String(text));
    }
    if let Ok(dict) = value.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (k, v) in dict.iter() {
            let name: String = k.extract()?;
            map.insert(name.clone(), to_json(&v, &format!("{key}['{name}']"))?);
        }
        return Ok(Value::Object(map));
    }
    if let Ok(i) = value.extract::<i64>()
        && !value.is_instance_of::<pyo3::types::PyFloat>()
    {
        return Ok(Value::from(i));
    }
    if let Ok(x) = value.extract::<f64>() {
        if x.fract() == 0.0 && x.abs() < 9.0e15 {
            return Ok(Value::from(x as i64));
        }
        return serde_json::Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| refused_argument(key, format!("{x} is not a finite number")));
    }
    if let Ok(items) = value.try_iter() {
        let mut list = Vec::new();
        for item in items {
            list.push(to_json(&item?, key)?);
        }
        return Ok(Value::Array(list));
    }
    Err(refused_argument(
        key,
        format!(
            "{} is not a value an option takes",
            value.get_type().name()?
        ),
    ))
}

/// The options of one call, read by the library's option sets, with the bird and polar given as
/// objects (or paths).
pub(crate) struct CallOptions {
    pub model: ModelOptions,
    pub problem: ProblemOptions,
    pub solver: SolverOptions,
    pub bird: Option<Arc<wingbeat::physics::Bird>>,
    pub polar: Option<Arc<wingbeat::physics::Polar>>,
    /// The model's keywords given, as given: what a result's settings keep exactly, so that
    /// passing them back gives the same numbers.
    pub model_given: serde_json::Map<String, serde_json::Value>,
}

/// Which option set a keyword belongs to.
fn set_of(key: &str) -> Option<&'static str> {
    let has = |keys: &[wingbeat::options::OptionKey]| keys.iter().any(|k| k.key == key);
    if has(ModelOptions::KEYS) {
        Some("model")
    } else if has(ProblemOptions::KEYS) {
        Some("problem")
    } else if has(SolverOptions::KEYS) {
        Some("solver")
    } else {
        None
    }
}

/// Reads one option set from its keywords, each checked by itself first so that a refusal
/// names its keyword.
fn read_set<T: serde::de::DeserializeOwned>(
    entries: serde_json::Map<String, serde_json::Value>,
) -> PyResult<T> {
    for (key, value) in &entries {
        let one = serde_json::Value::Object([(key.clone(), value.clone())].into_iter().collect());
        serde_json::from_value::<T>(one).map_err(|e| refused_argument(key, e.to_string()))?;
    }
    serde_json::from_value(serde_json::Value::Object(entries))
        .map_err(|e| refused_argument("", e.to_string()))
}

/// The options in `options` (the model's, the problem's and the solver's keywords, `bird` and
/// `polar`); `allowed` says which sets the call takes. An unknown keyword is refused with the
/// ones allowed.
pub(crate) fn call_options(
    options: Option<&Bound<'_, PyDict>>,
    allowed: &[&str],
) -> PyResult<CallOptions> {
    let mut sets: [serde_json::Map<String, serde_json::Value>; 3] = Default::default();
    let (mut bird, mut polar) = (None, None);
    for (k, v) in options.into_iter().flat_map(|d| d.iter()) {
        let key: String = k.extract()?;
        if v.is_none() {
            continue;
        }
        match key.as_str() {
            "bird" => bird = Some(inputs::bird_argument(&v)?),
            "polar" => polar = Some(inputs::polar_argument(&v)?),
            _ => match set_of(&key).filter(|s| allowed.contains(s)) {
                Some(set) => {
                    let slot = ["model", "problem", "solver"]
                        .iter()
                        .position(|s| *s == set)
                        .expect("a set");
                    sets[slot].insert(key.clone(), to_json(&v, &key)?);
                }
                None => {
                    let mut known: Vec<&str> = vec!["bird", "polar"];
                    for (set, keys) in [
                        ("model", ModelOptions::KEYS),
                        ("problem", ProblemOptions::KEYS),
                        ("solver", SolverOptions::KEYS),
                    ] {
                        if allowed.contains(&set) {
                            known.extend(keys.iter().map(|k| k.key));
                        }
                    }
                    let mut seen = std::collections::HashSet::new();
                    known.retain(|k| seen.insert(*k));
                    return Err(refused_argument(
                        &key,
                        format!(
                            "unknown keyword{}; this call takes {}",
                            wingbeat::options::did_you_mean(&key, known.iter().copied()),
                            known.join(", ")
                        ),
                    ));
                }
            },
        }
    }
    let [model, problem, solver] = sets;
    Ok(CallOptions {
        model: read_set(model.clone())?,
        problem: read_set(problem)?,
        solver: read_set(solver)?,
        bird,
        polar,
        model_given: model,
    })
}

/// Runs `work` on a thread of its own without the GIL, calling `poll` with the GIL every
/// 100 ms (progress reaches Python on the caller's own thread) and checking for Ctrl-C: on an
/// interrupt it sets `stop`, waits for `work` to wind down (it must stop promptly once `stop` is
/// set), and returns its result with `interrupted` set, for the caller to say what was kept.
pub(crate) fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    stop: Arc<AtomicBool>,
    work: impl FnOnce() -> T + Send + 'static,
    poll: &mut dyn FnMut(Python<'_>) -> PyResult<()>,
) -> PyResult<(T, bool)> {
    let done: Arc<(Mutex<Option<T>>, Condvar)> = Arc::new((Mutex::new(None), Condvar::new()));
    let slot = Arc::clone(&done);
    std::thread::spawn(move || {
        let result = work();
        let (lock, ready) = &*slot;
        *lock.lock().unwrap_or_else(|e| e.into_inner()) = Some(result);
        ready.notify_all();
    });
    let wait = |timeout: Option<Duration>| -> Option<T> {
        let (lock, ready) = &*done;
        let mut guard = lock.lock().unwrap_or_else(|e| e.into_inner());
        loop {
            if let Some(result) = guard.take() {
                return Some(result);
            }
            match timeout {
                Some(t) => {
                    let (g, timed_out) = ready
                        .wait_timeout(guard, t)
                        .unwrap_or_else(|e| e.into_inner());
                    guard = g;
                    if timed_out.timed_out() {
                        return guard.take();
                    }
                }
                None => guard = ready.wait(guard).unwrap_or_else(|e| e.into_inner()),
            }
        }
    };
    loop {
        let result = py.detach(|| wait(Some(Duration::from_millis(100))));
        if let Err(raised) = poll(py) {
            // The caller's callback raised: the work stops as on Ctrl-C before the error goes
            // up, so nothing runs on behind the caller's back.
            stop.store(true, Ordering::SeqCst);
            if result.is_none() {
                py.detach(|| wait(None));
            }
            return Err(raised);
        }
        if let Some(result) = result {
            return Ok((result, false));
        }
        if let Err(interrupt) = py.check_signals() {
            if !interrupt.is_instance_of::<PyKeyboardInterrupt>(py) {
                stop.store(true, Ordering::SeqCst);
                py.detach(|| wait(None));
                return Err(interrupt);
            }
            stop.store(true, Ordering::SeqCst);
            let result = py.detach(|| wait(None));
            poll(py)?;
            return Ok((result.expect("the work ends"), true));
        }
    }
}

/// A runtime for one call that talks to the database.
pub(crate) fn runtime() -> PyResult<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| failure(e.to_string()))
}

/// `" (did you mean `x`?)"` where one of `known` is close to `given`, else `""`: the library's
/// one rule for suggestions, for the package's own keyword checks.
#[pyfunction]
fn did_you_mean(given: &str, known: Vec<String>) -> String {
    wingbeat::options::did_you_mean(given, known.iter().map(String::as_str))
}

/// Every option as a dict (key, set, flag, doc, axis), for the package's signatures and
/// docstrings.
fn option_table(py: Python<'_>) -> PyResult<Py<PyList>> {
    let list = PyList::empty(py);
    for (set, keys) in [
        ("model", ModelOptions::KEYS),
        ("problem", ProblemOptions::KEYS),
        ("solver", SolverOptions::KEYS),
    ] {
        for k in keys {
            let entry = PyDict::new(py);
            entry.set_item("key", k.key)?;
            entry.set_item("set", set)?;
            entry.set_item("flag", format!("--{}", k.flag))?;
            entry.set_item(
                "doc",
                k.doc.split_whitespace().collect::<Vec<_>>().join(" "),
            )?;
            entry.set_item("axis", k.axis)?;
            list.append(entry)?;
        }
    }
    Ok(list.unbind())
}

/// The native module.
#[pymodule]
fn _wingbeat(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_function(wrap_pyfunction!(register_exceptions, m)?)?;
    m.add_function(wrap_pyfunction!(did_you_mean, m)?)?;
    m.add_class::<inputs::Bird>()?;
    m.add_class::<inputs::Polar>()?;
    m.add_function(wrap_pyfunction!(model::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(model::evaluate_table, m)?)?;
    m.add_function(wrap_pyfunction!(model::trace_table, m)?)?;
    m.add_function(wrap_pyfunction!(model::draw, m)?)?;
    m.add_function(wrap_pyfunction!(model::draw_stored, m)?)?;
    m.add_function(wrap_pyfunction!(model::settings, m)?)?;
    m.add_function(wrap_pyfunction!(model::option_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(model::rust_loop_seconds, m)?)?;
    m.add_function(wrap_pyfunction!(solve::solve, m)?)?;
    m.add_function(wrap_pyfunction!(store::run_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(store::retry, m)?)?;
    m.add_function(wrap_pyfunction!(store::status, m)?)?;
    m.add_function(wrap_pyfunction!(store::query, m)?)?;
    m.add_function(wrap_pyfunction!(store::report, m)?)?;
    m.add_function(wrap_pyfunction!(store::plot, m)?)?;
    m.add_function(wrap_pyfunction!(store::check, m)?)?;
    m.add_function(wrap_pyfunction!(store::pull, m)?)?;
    m.add_function(wrap_pyfunction!(store::upgrade, m)?)?;
    m.add("TRACE_COLUMNS", wingbeat::commands::TRACE_COLUMNS.to_vec())?;
    m.add(
        "KINEMATICS",
        wingbeat::optimise::Variable::ALL
            .iter()
            .map(|v| v.key())
            .collect::<Vec<_>>(),
    )?;
    m.add(
        "ASYMMETRY",
        wingbeat::optimise::Variable::ASYMMETRY
            .iter()
            .map(|v| {
                (
                    v.key(),
                    v.paper_value().expect("the asymmetry's paper value"),
                )
            })
            .collect::<Vec<_>>(),
    )?;
    m.add("OPTIONS", option_table(py)?)?;
    m.add("DEPRECATED_NAMES", wingbeat::options::deprecated_names())?;
    m.add("__version__", wingbeat::store::PROGRAM_VERSION)?;
    Ok(())
}
