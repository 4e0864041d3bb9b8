//! The sweep file (`sweeps/*.toml`, docs/sweep-file.md): its shape, read by serde
//! (`deny_unknown_fields`), and the checks that place every refusal at its file, line and key.
//! The `[model]`, `[problem]` and `[solver]` tables are the option sets of `crate::options`,
//! so a key means the same here as its flag and its Python keyword.

use crate::input::{Document, InputError, load_bird, load_polar, read_text};
use crate::options::{ModelOptions, ProblemOptions, SolverOptions};
use crate::sweep::definition::{SweepDefinition, Vary};
use crate::sweep::parameters;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use wingbeat_physics::condition::{CLIMB_DEG, SPEED_MPS};
use wingbeat_physics::limits::Invalid;
use wingbeat_physics::{Bird, Polar};

/// The shape of a sweep file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    name: String,
    #[serde(default)]
    description: String,
    grid: GridTable,
    #[serde(default)]
    problem: ProblemOptions,
    #[serde(default)]
    model: ModelOptions,
    #[serde(default)]
    solver: SolverOptions,
}

/// `[grid]`: each axis a number, a list, or `{ from, to, step }` (read by [`axis`]); besides
/// speed and climb, any parameter of `sweep::parameters` (unknown names are refused there).
#[derive(Deserialize)]
struct GridTable {
    speed_mps: toml::Value,
    climb_deg: toml::Value,
    #[serde(default)]
    vary: Vary,
    #[serde(flatten)]
    parameters: BTreeMap<String, toml::Value>,
}

impl SweepDefinition {
    /// Reads and validates the sweep file at `path` (bird and polar paths are relative to it).
    pub fn load(path: &Path) -> Result<Self, InputError> {
        load_with(path, Given::default())
    }

    /// Validates the text of a sweep file named `source`, resolving files against `base`:
    /// serde reads the file's shape, then each settings type's `validate()` its values, then
    /// every combination of the grid's parameters as a whole, before anything is run or
    /// written.
    pub fn parse(text: &str, source: &str, base: &Path) -> Result<Self, InputError> {
        parse_with(text, source, base, Given::default())
    }
}

/// [`SweepDefinition::load`], with what the caller gives beside the file ([`Given`]).
pub fn load_with(path: &Path, given: Given) -> Result<SweepDefinition, InputError> {
    let text = read_text(path)?;
    parse_with(
        &text,
        &path.display().to_string(),
        path.parent().unwrap_or(Path::new(".")),
        given,
    )
}

/// What a caller gives beside the file: a bird and a polar as values (the Python package's
/// `Bird` and `Polar` objects) in place of `[model]`'s files, and a larger grid than
/// [`MAX_JOBS`] allows.
#[derive(Debug, Clone, Default)]
pub struct Given {
    /// The bird.
    pub bird: Option<Bird>,
    /// The polar.
    pub polar: Option<Polar>,
    /// The most jobs the grid may have (`None`: [`MAX_JOBS`]).
    pub max_jobs: Option<u64>,
}

/// The most jobs a sweep may have unless the caller raises the limit (`--max-jobs`,
/// `max_jobs=`): ten million jobs fill about 4 GB of database once solved
/// ([`DATABASE_BYTES_PER_JOB`]), and the design card's whole envelope has 8.8 million.
pub const MAX_JOBS: u64 = 10_000_000;

/// About how many bytes of database a job takes: when expanded, and once solved (its
/// solution's row and index), as measured on the shipped sweeps.
pub const DATABASE_BYTES_PER_JOB: (u64, u64) = (120, 400);

/// [`SweepDefinition::parse`], with the bird and polar of `given` where the file names none.
fn parse_with(
    text: &str,
    source: &str,
    base: &Path,
    given: Given,
) -> Result<SweepDefinition, InputError> {
    let document = Document::parse(text, source)?;
    let file: SweepFile = document.deserialize()?;
    if file.name.is_empty()
        || !file
            .name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
    {
        return Err(document.error("name", "must be non-empty letters, digits, '-', '_' or '.'"));
    }
    let mut notes = Vec::new();
    let speeds_mps = axis(
        &document,
        "speed_mps",
        &file.grid.speed_mps,
        &mut notes,
        &|x| SPEED_MPS.check("speed_mps", x),
    )?;
    let climbs_deg = axis(
        &document,
        "climb_deg",
        &file.grid.climb_deg,
        &mut notes,
        &|x| CLIMB_DEG.check("climb_deg", x),
    )?;
    let parameters = parameter_axes(&document, &file.grid.parameters, &mut notes)?;
    let problem = file
        .problem
        .spec()
        .map_err(|e| document.refuse("problem", e))?;
    let model = file
        .model
        .settings()
        .map_err(|e| document.refuse("model", e))?;
    let bird = match (&file.model.bird, given.bird) {
        (None, Some(bird)) => bird,
        (None, None) => Bird::pigeon(),
        (Some(name), _) => {
            load_bird(&base.join(name)).map_err(|e| file_error(&document, "model.bird", e))?
        }
    };
    let polar = match (&file.model.polar, given.polar) {
        (None, Some(polar)) => polar,
        (None, None) => Polar::default_naca6409(),
        (Some(name), _) => {
            load_polar(&base.join(name)).map_err(|e| file_error(&document, "model.polar", e))?
        }
    };
    let solver = file
        .solver
        .settings()
        .map_err(|e| document.refuse("solver", e))?;
    let definition = SweepDefinition {
        name: file.name,
        description: file.description,
        speeds_mps,
        climbs_deg,
        parameters,
        vary: file.grid.vary,
        problem,
        solver,
        model,
        bird,
        polar,
        notes,
    };
    check_size(&document, &definition, given.max_jobs.unwrap_or(MAX_JOBS))?;
    check_combinations(&document, &definition)?;
    Ok(definition)
}

/// Refuses a grid of more than `max_jobs` jobs, counted without building it, with what it
/// would take.
fn check_size(
    document: &Document,
    definition: &SweepDefinition,
    max_jobs: u64,
) -> Result<(), InputError> {
    let jobs = definition.job_count();
    if jobs <= max_jobs {
        return Ok(());
    }
    let (expanded, solved) = DATABASE_BYTES_PER_JOB;
    let size = |bytes_per_job: u64| human_bytes(jobs.saturating_mul(bytes_per_job));
    Err(InputError::new(
        document.source(),
        "grid",
        format!(
            "{} conditions × {} starts = {} jobs, more than the limit of {max_jobs}; its \
             database would take about {} expanded and {} solved; make a step coarser or an \
             axis shorter",
            definition.condition_count(),
            definition.problem.start_count(),
            jobs,
            size(expanded),
            size(solved),
        ),
    )
    .at_line(document.line_of("grid"))
    .lifted_by(crate::input::Remedy::MaxJobs))
}

/// Bytes in the largest unit that keeps a whole number in front (`4 GB`, `35 TB`).
fn human_bytes(bytes: u64) -> String {
    let units = ["bytes", "KB", "MB", "GB", "TB", "PB", "EB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1000.0 && unit + 1 < units.len() {
        value /= 1000.0;
        unit += 1;
    }
    format!("{value:.0} {}", units[unit])
}

/// The grid's parameter axes, by their dotted names, each value checked by itself.
fn parameter_axes(
    document: &Document,
    grid: &BTreeMap<String, toml::Value>,
    notes: &mut Vec<String>,
) -> Result<Vec<(String, Vec<f64>)>, InputError> {
    let mut raw = Vec::new();
    flatten_axes("", grid, &mut raw);
    let mut axes = Vec::new();
    for (name, value) in &raw {
        let p = parameters::parameter(name).ok_or_else(|| {
            InputError::new(
                document.source(),
                &format!("grid.{name}"),
                format!(
                    "unknown key{}; allowed keys here: speed_mps, climb_deg, vary and the parameters {}",
                    crate::options::did_you_mean(
                        name,
                        ["speed_mps", "climb_deg", "vary"]
                            .into_iter()
                            .chain(parameters::names().iter().map(|n| n.as_ref()))
                    ),
                    parameters::names().join(", ")
                ),
            )
            .at_line(
                document
                    .line_of_in("grid", name)
                    .or_else(|| document.line_of(&format!("grid.{name}"))),
            )
        })?;
        axes.push((
            name.clone(),
            axis(document, name, value, notes, &|x| p.check(name, x))?,
        ));
    }
    Ok(axes)
}

/// Each combination of the grid's parameters as a whole (a wing mass above the body mass, a
/// lower bound above its upper).
fn check_combinations(document: &Document, definition: &SweepDefinition) -> Result<(), InputError> {
    // One set at a time: the grid was counted first, so this loop is as long as allowed.
    for index in 0..definition.parameter_set_count() as usize {
        let set = definition.parameter_set(index);
        let variant = definition.variant(&set);
        // The high-angle values meet the polar's own set: checked once per variant.
        let checked = variant.and_then(|v| v.model.check_polar(&definition.polar));
        if set.is_empty() {
            checked.map_err(|e| {
                let key = format!("model.{}", e.key);
                InputError::new(document.source(), &key, e.message)
                    .at_line(document.line_of_in("model", &e.key))
            })?;
            continue;
        }
        checked.map_err(|e| {
            let first = set.first().map(|(n, _)| n.as_str()).unwrap_or("");
            InputError::new(
                document.source(),
                &format!("grid.{first}"),
                format!("with {set}: `{}`: {}", e.key, e.message),
            )
            .at_line(document.line_of_in("grid", first))
        })?;
    }
    Ok(())
}

/// A bird or polar file named by a sweep file that could not be read or was refused: the
/// error of that file, said to come from the sweep file's key.
fn file_error(document: &Document, key: &str, error: InputError) -> InputError {
    let line = document.line_of(key);
    let message = match &error.unreadable {
        Some(why) => format!("cannot read {}: {why}", error.source),
        None => error.to_string(),
    };
    InputError::new(document.source(), key, message).at_line(line)
}

/// Parameter axes by their dotted names: `"bird.body_mass_kg" = …` and the dotted-key form
/// `bird.body_mass_kg = …` (a nested table) alike.
fn flatten_axes(
    prefix: &str,
    table: &BTreeMap<String, toml::Value>,
    out: &mut Vec<(String, toml::Value)>,
) {
    for (key, value) in table {
        let name = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            toml::Value::Table(inner)
                if !inner
                    .keys()
                    .any(|k| ["from", "to", "step"].contains(&k.as_str())) =>
            {
                let inner: BTreeMap<String, toml::Value> =
                    inner.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
                flatten_axes(&name, &inner, out);
            }
            _ => out.push((name, value.clone())),
        }
    }
}

/// The most values one axis may have.
const MOST_VALUES: usize = 100_000;

/// A grid axis `grid.<key>`: a number, a list of numbers, or `{ from, to, step }` (inclusive of
/// `to` when it falls on a step), each value allowed by `check`, at most [`MOST_VALUES`] of
/// them. A value given twice is kept once, in its first place, and `notes` says so. Read by
/// hand because serde's untagged enums lose the message of the variant that nearly matched.
fn axis(
    document: &Document,
    key: &str,
    value: &toml::Value,
    notes: &mut Vec<String>,
    check: &dyn Fn(f64) -> Result<(), Invalid>,
) -> Result<Vec<f64>, InputError> {
    let values = axis_values(document, key, value, check)?;
    let mut kept: Vec<f64> = Vec::with_capacity(values.len());
    let mut seen = std::collections::HashSet::with_capacity(values.len());
    let mut repeated: Vec<f64> = Vec::new();
    for x in values {
        // Equal values, whatever their spelling (8, 8.0): -0 and 0 are one.
        if seen.insert((x + 0.0).to_bits()) {
            kept.push(x);
        } else if !repeated.contains(&x) {
            repeated.push(x);
        }
    }
    if !repeated.is_empty() {
        let shown: Vec<String> = repeated.iter().take(5).map(|x| x.to_string()).collect();
        let more = if repeated.len() > 5 {
            format!(" and {} more", repeated.len() - 5)
        } else {
            String::new()
        };
        notes.push(format!(
            "{}: grid.{key} gives {}{more} more than once; the grid has each value once",
            document.source(),
            shown.join(", ")
        ));
    }
    Ok(kept)
}

/// [`axis`]'s values as written.
fn axis_values(
    document: &Document,
    key: &str,
    value: &toml::Value,
    check: &dyn Fn(f64) -> Result<(), Invalid>,
) -> Result<Vec<f64>, InputError> {
    let path = format!("grid.{key}");
    let line = document
        .line_of_in("grid", key)
        .or_else(|| document.line_of(&path));
    let error = |message: String| InputError::new(document.source(), &path, message).at_line(line);
    let checked = |x: f64| check(x).map(|()| x).map_err(|e| error(e.message));
    match value {
        toml::Value::Array(items) => {
            if items.is_empty() {
                return Err(error("the list is empty".to_string()));
            }
            if items.len() > MOST_VALUES {
                return Err(error(format!(
                    "{} values; at most {MOST_VALUES}",
                    items.len()
                )));
            }
            items
                .iter()
                .map(|v| {
                    number(v)
                        .ok_or_else(|| {
                            error(format!(
                                "expected numbers in the list, found {}",
                                v.type_str()
                            ))
                        })
                        .and_then(checked)
                })
                .collect()
        }
        toml::Value::Table(range) => range_axis(range, &error, &checked),
        other => match number(other) {
            Some(x) => Ok(vec![checked(x)?]),
            None => Err(error(format!(
                "expected a number, a list or {{ from, to, step }}, found {}",
                other.type_str()
            ))),
        },
    }
}

/// A TOML number as `f64`.
fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// `{ from, to, step }`: every step from `from` up to `to`, rounded to 1e-9 (so that 0.1-steps
/// do not print as 0.30000000000000004).
fn range_axis(
    range: &toml::map::Map<String, toml::Value>,
    error: &dyn Fn(String) -> InputError,
    checked: &dyn Fn(f64) -> Result<f64, InputError>,
) -> Result<Vec<f64>, InputError> {
    for k in range.keys() {
        if !["from", "to", "step"].contains(&k.as_str()) {
            return Err(error(format!(
                "unknown range key `{k}`; allowed from, to, step"
            )));
        }
    }
    let part = |k: &str| {
        range
            .get(k)
            .and_then(number)
            .ok_or_else(|| error(format!("the range needs a number `{k}`")))
    };
    let (from, to, step) = (
        checked(part("from")?)?,
        checked(part("to")?)?,
        part("step")?,
    );
    if !(step.is_finite() && step > 0.0) {
        return Err(error(format!("step {step} must be greater than 0")));
    }
    if to < from {
        return Err(error(format!(
            "the range is reversed: from {from} is above to {to}"
        )));
    }
    let count = stepped_count(from, to, step);
    if count > MOST_VALUES {
        return Err(error(format!("{count} values; at most {MOST_VALUES}")));
    }
    Ok(stepped(from, to, step))
}

/// How many values [`stepped`] gives.
fn stepped_count(from: f64, to: f64, step: f64) -> usize {
    ((to - from) / step + 1e-9).floor() as usize + 1
}

/// Every `step` from `from` up to `to` (`step > 0`, `from <= to`), `to` included to 1e-9 of a
/// step, each value rounded to 1e-9 (so that 0.1-steps do not print as 0.30000000000000004):
/// the one rule for a range axis, of a sweep file's `{ from, to, step }` as of a study's.
pub fn stepped(from: f64, to: f64, step: f64) -> Vec<f64> {
    (0..stepped_count(from, to, step))
        .map(|i| ((from + step * i as f64) * 1e9).round() / 1e9)
        .collect()
}

/// A sweep given as a value with the file's shape (the Python package's dict), named `source`
/// in messages, with file paths relative to `base` and the bird and polar of `given` where it
/// names no files: written as TOML and read as a file, so that it is validated, refused and
/// stored exactly as the same file would be.
pub fn from_value(
    value: &serde_json::Value,
    source: &str,
    base: &Path,
    given: Given,
) -> Result<SweepDefinition, InputError> {
    let text = toml::to_string(value)
        .map_err(|e| InputError::new(source, "", format!("not a sweep's shape: {e}")))?;
    // The lines are of the TOML text made here, which the caller never saw: the key path says
    // where.
    parse_with(&text, source, base, given).map_err(|e| e.at_line(None))
}
