//! `solve` from Python: the power-optimal wingbeat of each of a list of flight conditions, from
//! every start, as `solve --json` gives it.

use crate::model::model_of;
use crate::{call_options, interruptible, raised, to_python};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use wingbeat::optimise::solve_condition_until;
use wingbeat::physics::FlightCondition;

/// The option sets `solve` accepts.
const SOLVE_SETS: &[&str] = &["model", "problem", "solver"];

/// `solve` of `conditions` (a list of `(speed_mps, climb_deg)`): `{"results": [solve --json's
/// object per condition], "settings": every keyword that makes it again}`. Ctrl-C stops
/// the starts not yet begun and raises `KeyboardInterrupt`; nothing partial is returned.
#[pyfunction]
#[pyo3(signature = (conditions, starts=None, threads=2.0, options=None))]
pub(crate) fn solve<'py>(
    py: Python<'py>,
    conditions: Vec<(f64, f64)>,
    starts: Option<Vec<usize>>,
    threads: f64,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Py<PyAny>> {
    let options = call_options(options, SOLVE_SETS)?;
    wingbeat::runner::THREADS
        .check("threads", threads)
        .map_err(crate::refused)?;
    let checked: Vec<FlightCondition> = conditions
        .iter()
        .map(|&(speed, climb)| {
            let condition = FlightCondition::new(speed, climb);
            condition.validate().map_err(crate::refused)?;
            Ok(condition)
        })
        .collect::<PyResult<_>>()?;
    let (spec, settings) =
        wingbeat::commands::problem(&options.problem, &options.solver, starts.as_deref())
            .map_err(raised)?;
    let model = model_of(&options)?;
    let provenance =
        crate::model::keyword_settings(py, &options, &model, Some((&spec, &settings)))?;

    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    let threads = threads as usize;
    let work = move || -> Option<Vec<serde_json::Value>> {
        let mut results = Vec::with_capacity(checked.len());
        for (condition, &(_, climb_deg)) in checked.into_iter().zip(&conditions) {
            let result = solve_condition_until(
                &model,
                condition,
                &spec,
                &settings,
                starts.as_deref(),
                threads,
                &flag,
            )?;
            results.push(wingbeat::commands::solve_json(&result, climb_deg));
            if flag.load(Ordering::SeqCst) {
                return None;
            }
        }
        Some(results)
    };
    let (results, interrupted) = interruptible(py, stop, work, &mut |_| Ok(()))?;
    let results = match (results, interrupted) {
        (Some(results), false) => results,
        _ => {
            return Err(PyKeyboardInterrupt::new_err(
                "solve interrupted: the starts not yet begun were skipped and nothing partial is \
                 returned",
            ));
        }
    };
    let out = PyDict::new(py);
    out.set_item(
        "results",
        to_python(py, &serde_json::Value::Array(results))?,
    )?;
    out.set_item("settings", provenance)?;
    Ok(out.into_any().unbind())
}
