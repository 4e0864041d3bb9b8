//! The store from Python: sweeps run from a file or a dict, retried, their status, read-only
//! queries with bound parameters, and the figures and report of the command line.

use crate::{failure, interruptible, raised, refused_argument, runtime, to_json, to_python};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use wingbeat::commands::{self, RetryRequest, SweepReport};
use wingbeat::runner::{Progress, ProgressRecord, RunOptions, THREADS};
use wingbeat::store::{Location, Store};
use wingbeat::sweep::SweepDefinition;
use wingbeat::sweep::file::Given;

/// The database a `db=` argument names.
pub(crate) fn location(db: &str) -> PyResult<Location> {
    db.parse().map_err(|e: String| refused_argument("db", e))
}

/// A sweep's definition: a sweep file's path, or a dict with the file's shape (with the bird and
/// polar given as objects where the dict names no files; its paths relative to `base`).
fn definition(
    sweep: &Bound<'_, PyAny>,
    bird: Option<&Bound<'_, PyAny>>,
    polar: Option<&Bound<'_, PyAny>>,
    base: PathBuf,
) -> PyResult<SweepDefinition> {
    if let Ok(path) = sweep.extract::<PathBuf>() {
        return SweepDefinition::load(&path).map_err(|e| raised(e.into()));
    }
    let value = to_json(sweep, "sweep")?;
    let given = Given {
        bird: bird
            .map(crate::inputs::bird_argument)
            .transpose()?
            .map(|b| (*b).clone()),
        polar: polar
            .map(crate::inputs::polar_argument)
            .transpose()?
            .map(|p| (*p).clone()),
        max_jobs: None,
    };
    wingbeat::sweep::file::from_value(&value, "sweep", &base, given).map_err(|e| raised(e.into()))
}

/// The run's options, with progress handed to `callback` on the caller's thread (through the
/// latest record kept here).
fn run_options(
    threads: f64,
    progress: bool,
) -> PyResult<(RunOptions, Arc<Mutex<Option<ProgressRecord>>>)> {
    THREADS.check("threads", threads).map_err(crate::refused)?;
    let latest: Arc<Mutex<Option<ProgressRecord>>> = Arc::new(Mutex::new(None));
    let slot = Arc::clone(&latest);
    let options = RunOptions {
        workers: threads as usize,
        progress: if progress {
            Progress::Report(Arc::new(move |record: &ProgressRecord| {
                *slot.lock().unwrap_or_else(|e| e.into_inner()) = Some(*record);
            }))
        } else {
            Progress::Quiet
        },
        ..Default::default()
    };
    Ok((options, latest))
}

/// Runs `work` (a run of a sweep's jobs) with Ctrl-C and progress handled: each new record goes
/// to `callback` on this thread. Returns the report as a dict.
fn run_reporting(
    py: Python<'_>,
    latest: Arc<Mutex<Option<ProgressRecord>>>,
    callback: Option<Bound<'_, PyAny>>,
    work: impl FnOnce(Arc<AtomicBool>) -> wingbeat::Result<SweepReport> + Send + 'static,
) -> PyResult<Py<PyAny>> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    let mut poll = |py: Python<'_>| -> PyResult<()> {
        let record = latest.lock().unwrap_or_else(|e| e.into_inner()).take();
        if let (Some(record), Some(callback)) = (record, &callback) {
            let value = serde_json::to_value(record).map_err(|e| failure(e.to_string()))?;
            callback.call1((to_python(py, &value)?,))?;
        }
        Ok(())
    };
    let (report, _) = interruptible(py, stop, move || work(flag), &mut poll)?;
    to_python(py, &report.map_err(raised)?.to_json())
}

/// `run_sweep`: what `sweep run` does, and its summary as a dict (`interrupted` says whether
/// Ctrl-C stopped it; the package raises `KeyboardInterrupt` with the counts).
#[pyfunction]
#[pyo3(signature = (sweep, db, threads=2.0, replace=false, progress=None, bird=None, polar=None, base=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_sweep<'py>(
    py: Python<'py>,
    sweep: &Bound<'py, PyAny>,
    db: String,
    threads: f64,
    replace: bool,
    progress: Option<Bound<'py, PyAny>>,
    bird: Option<Bound<'py, PyAny>>,
    polar: Option<Bound<'py, PyAny>>,
    base: Option<PathBuf>,
) -> PyResult<Py<PyAny>> {
    // Everything is validated before the database is touched.
    let (options, latest) = run_options(threads, progress.is_some())?;
    let location = location(&db)?;
    let definition = definition(
        sweep,
        bird.as_ref(),
        polar.as_ref(),
        base.unwrap_or_else(|| PathBuf::from(".")),
    )?;
    run_reporting(py, latest, progress, move |stop| {
        runtime_block(|| async {
            Store::writing(&location, async |store: &Store| {
                commands::run_sweep_definition(store, &definition, replace, &options, stop).await
            })
            .await
        })
    })
}

/// `retry`: what `sweep retry` does: the failed jobs of sweep `name` (of `conditions`, a list
/// of `(speed_mps, climb_deg)`, or all) back to pending and run again.
#[pyfunction]
#[pyo3(signature = (name, db, conditions=None, infeasible=false, threads=2.0, progress=None, solver=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn retry<'py>(
    py: Python<'py>,
    name: String,
    db: String,
    conditions: Option<Vec<(f64, f64)>>,
    infeasible: bool,
    threads: f64,
    progress: Option<Bound<'py, PyAny>>,
    solver: Option<&Bound<'py, PyDict>>,
) -> PyResult<Py<PyAny>> {
    let (options, latest) = run_options(threads, progress.is_some())?;
    let location = location(&db)?;
    let request = RetryRequest {
        conditions: conditions.unwrap_or_default(),
        solver: crate::call_options(solver, &["solver"])?.solver,
        infeasible,
    };
    run_reporting(py, latest, progress, move |stop| {
        runtime_block(|| async {
            Store::writing(&location, async |store: &Store| {
                let (definition, sweep_id, count) =
                    commands::retry_failed(store, &name, &request).await?;
                let mut report =
                    commands::run_expanded_sweep(store, &definition, sweep_id, &options, stop)
                        .await?;
                report.retried = Some(count);
                Ok(report)
            })
            .await
        })
    })
}

/// Runs a future made by `make` on a runtime of its own.
fn runtime_block<T, F: std::future::Future<Output = wingbeat::Result<T>>>(
    make: impl FnOnce() -> F,
) -> wingbeat::Result<T> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(wingbeat::Error::Runtime)?;
    runtime.block_on(make())
}

/// One of the library's database commands on the location `db` names, without the GIL.
fn at_location<T: Send>(
    py: Python<'_>,
    db: &str,
    work: impl AsyncFnOnce(&Location) -> wingbeat::Result<T> + Send,
) -> PyResult<T> {
    let location = location(db)?;
    let runtime = runtime()?;
    py.detach(|| runtime.block_on(work(&location)))
        .map_err(raised)
}

/// A read of the store without the GIL.
fn reading<T: Send>(
    py: Python<'_>,
    db: &str,
    work: impl AsyncFnOnce(&Store) -> wingbeat::Result<T> + Send,
) -> PyResult<T> {
    at_location(py, db, async |at: &Location| Store::reading(at, work).await)
}

/// `status`: `sweep status`'s rows as dicts (one sweep, or every sweep).
#[pyfunction]
#[pyo3(signature = (db, name=None))]
pub(crate) fn status(py: Python<'_>, db: String, name: Option<String>) -> PyResult<Py<PyAny>> {
    let statuses = reading(py, &db, async |store: &Store| {
        let statuses = store.status(name.as_deref()).await?;
        match (&name, statuses.is_empty()) {
            (Some(name), true) => Err(wingbeat::error::NotFound::Sweep {
                name: name.clone(),
                database: store.location().to_string(),
            }
            .into()),
            _ => Ok(statuses),
        }
    })?;
    let value = serde_json::to_value(&statuses).map_err(|e| failure(e.to_string()))?;
    to_python(py, &value)
}

/// `check`: what `db check` finds, as a dict: `whole`, SQLite's `integrity` findings (and
/// whether it ran), what was `unreadable`, and each sweep's `problems` and `notes`.
#[pyfunction]
pub(crate) fn check(py: Python<'_>, db: String) -> PyResult<Py<PyAny>> {
    let (report, database) = at_location(py, &db, async |at: &Location| {
        Ok((commands::check_database(at).await?, at.to_string()))
    })?;
    let sweeps: Vec<serde_json::Value> = report
        .sweeps
        .iter()
        .map(|s| {
            serde_json::json!({
                "name": s.name, "jobs": s.jobs, "solutions": s.solutions,
                "problems": s.problems, "notes": s.notes,
            })
        })
        .collect();
    let value = serde_json::json!({
        "database": database,
        "whole": report.is_whole(),
        "integrity_checked": report.integrity_checked,
        "integrity": report.integrity,
        "unreadable": report.unreadable,
        "sweeps": sweeps,
    });
    to_python(py, &value)
}

/// `pull`: `db pull`, every sweep of `source` (or those named) copied into the SQLite file
/// `into`; what was copied, and from a damaged source what could not be read.
#[pyfunction]
#[pyo3(signature = (source, into, sweeps=None))]
pub(crate) fn pull(
    py: Python<'_>,
    source: String,
    into: PathBuf,
    sweeps: Option<Vec<String>>,
) -> PyResult<Py<PyAny>> {
    let target = Location::Sqlite(into);
    let names = sweeps.unwrap_or_default();
    let summary = at_location(py, &source, async |from: &Location| {
        commands::pull_database(from, &target, &names).await
    })?;
    let value = serde_json::json!({
        "sweeps_copied": summary.sweeps,
        "jobs_changed": summary.jobs_changed,
        "solutions_added": summary.solutions_added,
        "unreadable": summary.unreadable,
    });
    to_python(py, &value)
}

/// `upgrade`: `db upgrade`, the schema brought up to date; how many solutions stored without
/// an energy budget or a checksum were given one.
#[pyfunction]
pub(crate) fn upgrade(py: Python<'_>, db: String) -> PyResult<Py<PyAny>> {
    let done = at_location(py, &db, async |at: &Location| {
        commands::upgrade_database(at).await
    })?;
    let value = serde_json::json!({
        "budgets_filled": done.budgets_filled,
        "checksums_filled": done.checksums_filled,
    });
    to_python(py, &value)
}

/// A query parameter as the text the store binds: strings as they are, numbers as Python
/// writes them, booleans as 1 and 0.
fn parameter_text(value: &Bound<'_, PyAny>, index: usize) -> PyResult<String> {
    let key = format!("params[{index}]");
    match to_json(value, &key)? {
        serde_json::Value::String(text) => Ok(text),
        serde_json::Value::Bool(b) => Ok(if b { "1" } else { "0" }.to_string()),
        serde_json::Value::Number(_) => Ok(value.str()?.to_string()),
        _ => Err(refused_argument(
            &key,
            "a query parameter is a string, a number or a boolean",
        )),
    }
}

/// `query`: `(columns, rows)` of a read-only query, with `params` bound to its `$1`, `$2`, …;
/// JSON columns (`parameters`, `*_json`) decoded unless `raw`.
#[pyfunction]
#[pyo3(signature = (sql, db, params=None, raw=false))]
pub(crate) fn query<'py>(
    py: Python<'py>,
    sql: String,
    db: String,
    params: Option<&Bound<'py, PyList>>,
    raw: bool,
) -> PyResult<(Py<PyAny>, Py<PyAny>)> {
    let texts: Vec<String> = params
        .into_iter()
        .flat_map(|list| list.iter())
        .enumerate()
        .map(|(i, value)| parameter_text(&value, i))
        .collect::<PyResult<_>>()?;
    let location = location(&db)?;
    let runtime = runtime()?;
    let (columns, mut rows) = py
        .detach(|| {
            let borrowed: Vec<&str> = texts.iter().map(String::as_str).collect();
            runtime.block_on(commands::read_only_query(&location, &sql, &borrowed))
        })
        .map_err(raised)?;
    if !raw {
        for (c, name) in columns.iter().enumerate() {
            if !wingbeat::store::is_json_column(name) {
                continue;
            }
            for row in &mut rows {
                if let Some(serde_json::Value::String(text)) = row.get(c)
                    && let Ok(decoded) = serde_json::from_str(text)
                {
                    row[c] = decoded;
                }
            }
        }
    }
    let columns = PyList::new(py, &columns)?.into_any().unbind();
    let rows = to_python(
        py,
        &serde_json::Value::Array(rows.into_iter().map(serde_json::Value::Array).collect()),
    )?;
    Ok((columns, rows))
}

/// The files written, as strings.
fn written(written: wingbeat::report::compose::Written) -> Vec<String> {
    written
        .files
        .iter()
        .map(|p| p.display().to_string())
        .collect()
}

/// `plot`: a sweep's figures (or one solution's wingbeat) as SVG files in `out`; the files.
#[pyfunction]
#[pyo3(signature = (db, out, sweep=None, solution=None))]
pub(crate) fn plot(
    py: Python<'_>,
    db: String,
    out: PathBuf,
    sweep: Option<String>,
    solution: Option<i64>,
) -> PyResult<Vec<String>> {
    use wingbeat::report::compose::{self, PlotTarget};
    let target = match (sweep, solution) {
        (Some(name), None) => PlotTarget::Sweep(name),
        (None, Some(id)) => PlotTarget::Solution(id),
        _ => {
            return Err(refused_argument(
                "sweep",
                "give a sweep's name (sweep=) or a stored solution's id (solution=), not both",
            ));
        }
    };
    let files = reading(py, &db, async |store: &Store| {
        compose::plot(store, &target, &out).await
    })?;
    Ok(written(files))
}

/// `report`: what `wingbeat report` writes (the Markdown file `out` and its figures beside
/// it), `only` one section (`paper`, `sensitivity`, `birds`, `validation`); the files.
#[pyfunction]
#[pyo3(signature = (db, out, only=None))]
pub(crate) fn report(
    py: Python<'_>,
    db: String,
    out: PathBuf,
    only: Option<String>,
) -> PyResult<Vec<String>> {
    use wingbeat::report::compose::{self, Section};
    let only = match only.as_deref() {
        None => None,
        Some(name) => Some(Section::parse(name).ok_or_else(|| {
            refused_argument("only", format!("`{name}`; allowed {}", Section::names()))
        })?),
    };
    let files = reading(py, &db, async |store: &Store| {
        compose::report(store, Path::new(&out), only).await
    })?;
    Ok(written(files))
}
