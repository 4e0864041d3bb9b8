//! The operations behind the commands, as plain data: the objects `eval --json` and
//! `solve --json` print, the columns of a trace, a whole sweep run with its summary, and the
//! read-only query. The command line and the Python package both call these, so what they give
//! agrees to the bit, and the names of the arguments a refusal names come from one table.

mod database;
mod draw;
mod eval;
mod solve;
mod sweep;

pub use database::*;
pub use draw::*;
pub use eval::*;
pub use solve::*;
pub use sweep::*;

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
    let spec = problem.condition_spec().map_err(InputError::from)?;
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
