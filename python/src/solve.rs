//! `solve` from Python: the power-optimal wingbeat of each of a list of flight conditions, from
//! every start, as `solve --json` gives it.

use crate::model::model_of;
use crate::{call_options, interruptible, raised, to_python};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use wingbeat::optimise::{
    ConditionResult, ProblemSpec, SolverSettings, StartCounts, solve_condition_until,
};
use wingbeat::physics::FlightCondition;

/// The option sets `solve` accepts.
const SOLVE_SETS: &[&str] = &["model", "problem", "solver"];

/// `solve` of `conditions` (a list of `(speed_mps, climb_deg)`): `{"results": [solve --json's
/// object per condition], "settings": every keyword that makes it again}`. Ctrl-C stops
/// the starts not yet begun and raises `KeyboardInterrupt`; nothing partial is returned.
///
/// `progress`, where given, is called with a progress record (the keys `run_sweep`'s records
/// have, counting starts) about ten times a second while starts finish, and once at the end.
/// A condition with no converged start carries `infeasible`: the least-squares probe's
/// certificate that the force balance cannot be met, or that it can and no start found it.
#[pyfunction]
#[pyo3(signature = (conditions, starts=None, threads=2.0, options=None, progress=None))]
pub(crate) fn solve<'py>(
    py: Python<'py>,
    conditions: Vec<(f64, f64)>,
    starts: Option<Vec<usize>>,
    threads: f64,
    options: Option<&Bound<'py, PyDict>>,
    progress: Option<Bound<'py, PyAny>>,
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
    let counts = Arc::new(StartCounts::default());
    let counting = Arc::clone(&counts);
    let total = (conditions.len() * starts.as_ref().map_or(spec.start_count(), Vec::len)) as u64;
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
                &counting,
            )?;
            let mut json = wingbeat::commands::solve_json(&result, climb_deg);
            if result.global().is_none() {
                json["infeasible"] =
                    serde_json::json!(no_optimum(&model, condition, &spec, &settings, &result));
            }
            results.push(json);
            if flag.load(Ordering::SeqCst) {
                return None;
            }
        }
        Some(results)
    };
    let begin = std::time::Instant::now();
    let mut reported = 0;
    let mut report = |py: Python<'_>, last: bool| -> PyResult<()> {
        let Some(callback) = &progress else {
            return Ok(());
        };
        let done = counts.converged.load(Ordering::Relaxed);
        let failed = counts.failed.load(Ordering::Relaxed);
        if done + failed == reported && !last {
            return Ok(());
        }
        reported = done + failed;
        let elapsed_s = begin.elapsed().as_secs_f64();
        let rate_per_s = reported as f64 / elapsed_s.max(1e-9);
        let record = wingbeat::runner::ProgressRecord {
            finished: reported,
            total,
            done,
            failed,
            skipped: 0,
            elapsed_s,
            rate_per_s,
            eta_s: (rate_per_s > 0.0).then(|| total.saturating_sub(reported) as f64 / rate_per_s),
            last,
        };
        let value = serde_json::to_value(record).map_err(|e| crate::failure(e.to_string()))?;
        callback.call1((to_python(py, &value)?,))?;
        Ok(())
    };
    let (results, interrupted) = interruptible(py, stop, work, &mut |py| report(py, false))?;
    if !interrupted {
        report(py, true)?;
    }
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

/// Why a condition has no optimum, in words: the least-squares probe's certificate that the
/// force balance cannot be met within the bounds, or that it can and no start converged.
fn no_optimum(
    model: &wingbeat::physics::Model,
    condition: FlightCondition,
    spec: &ProblemSpec,
    settings: &SolverSettings,
    result: &ConditionResult,
) -> String {
    let probe = wingbeat::optimise::probe(model, condition, spec, settings);
    if probe.feasible {
        format!(
            "no start converged, though the force balance can be met (a least-squares search \
             met it from start {} of {}): more starts or restarts may find the optimum",
            probe.probed,
            spec.start_count()
        )
    } else {
        probe.reason(result.runs.len())
    }
}
