//! Sweep definition files (`sweeps/*.toml`): a grid of flight conditions and the options of
//! every optimisation in it. Everything is validated before anything is run or written; every
//! error names the file, the key (and its line) and what is allowed.

use crate::input::{Document, InputError, load_bird, load_polar, read_text};
use crate::optimise::kinematics::UNBOUNDED_FREQUENCY_CEILING_HZ;
use crate::optimise::{ProblemSpec, SolverSettings, Variable};
use crate::physics::condition::{CLIMB_DEG, SPEED_MPS};
use crate::physics::limits::Limit;
use crate::physics::{Bird, FlightCondition, InducedMode, ModelSettings, Polar, PowerMode};
use crate::sweep::plan::{ExpansionPlan, PlannedCondition};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// One validated sweep.
#[derive(Debug, Clone)]
pub struct SweepDefinition {
    /// The sweep's name (unique in a database).
    pub name: String,
    /// What it is for.
    pub description: String,
    /// Flight speeds, m/s, in order.
    pub speeds_mps: Vec<f64>,
    /// Climb angles, degrees, in order.
    pub climbs_deg: Vec<f64>,
    /// Bounds, fixed variables, constraints and start levels.
    pub problem: ProblemSpec,
    /// Solver tolerances.
    pub solver: SolverSettings,
    /// Model settings.
    pub model: ModelSettings,
    /// The bird (the pigeon unless a file is named).
    pub bird: Bird,
    /// The polar (the default table unless a file is named).
    pub polar: Polar,
}

impl SweepDefinition {
    /// The grid in user units `(speed m/s, climb deg)`, speed outer and climb inner.
    pub fn grid(&self) -> Vec<(f64, f64)> {
        self.speeds_mps
            .iter()
            .flat_map(|&v| self.climbs_deg.iter().map(move |&c| (v, c)))
            .collect()
    }

    /// The flight conditions, in the order of [`SweepDefinition::grid`].
    pub fn conditions(&self) -> Vec<FlightCondition> {
        self.grid()
            .into_iter()
            .map(|(v, c)| FlightCondition::new(v, c))
            .collect()
    }

    /// Number of jobs: conditions times starts.
    pub fn job_count(&self) -> usize {
        self.conditions().len() * self.problem.start_count()
    }

    /// Canonical JSON of everything that determines the sweep's results (bird and polar
    /// contents included, so that a changed bird file counts as a changed sweep). Keys are
    /// sorted, so equal definitions give equal text and equal hashes.
    pub fn canonical_json(&self) -> String {
        let value = serde_json::json!({
            "name": self.name,
            "description": self.description,
            "speeds_mps": self.speeds_mps,
            "climbs_deg": self.climbs_deg,
            "problem": self.problem,
            "solver": self.solver,
            "model": self.model,
            "bird": self.bird,
            "polar_csv": self.polar.source_csv(),
        });
        value.to_string()
    }

    /// Rebuilds a definition from its canonical JSON (as stored with a sweep).
    pub fn from_canonical_json(text: &str) -> crate::Result<Self> {
        #[derive(serde::Deserialize)]
        struct Stored {
            name: String,
            description: String,
            speeds_mps: Vec<f64>,
            climbs_deg: Vec<f64>,
            problem: ProblemSpec,
            solver: SolverSettings,
            model: ModelSettings,
            bird: Bird,
            polar_csv: String,
        }
        let s: Stored = serde_json::from_str(text)
            .map_err(|e| crate::Error::Store(format!("stored sweep definition: {e}")))?;
        let polar = Polar::from_csv_str(&s.polar_csv)
            .map_err(|e| crate::Error::Store(format!("stored polar: {e}")))?;
        Ok(Self {
            name: s.name,
            description: s.description,
            speeds_mps: s.speeds_mps,
            climbs_deg: s.climbs_deg,
            problem: s.problem,
            solver: s.solver,
            model: s.model,
            bird: s.bird,
            polar,
        })
    }

    /// What the store needs to expand the sweep: its name, canonical JSON, conditions (as
    /// written in the file, so that SQL can match them) and start points.
    pub fn plan(&self) -> ExpansionPlan {
        ExpansionPlan {
            name: self.name.clone(),
            definition_json: self.canonical_json(),
            conditions: self
                .grid()
                .into_iter()
                .map(|(speed_mps, climb_deg)| PlannedCondition {
                    speed_mps,
                    climb_deg,
                })
                .collect(),
            starts: (0..self.problem.start_count())
                .map(|i| self.problem.start_point(i))
                .collect(),
        }
    }

    /// The model every job of the sweep uses.
    pub fn build_model(&self) -> crate::physics::Model {
        crate::physics::Model::new(self.bird.clone(), self.polar.clone(), self.model.clone())
    }

    /// Reads and validates the sweep file at `path` (bird and polar paths are relative to it).
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let text = read_text(path)?;
        Self::parse(
            &text,
            &path.display().to_string(),
            path.parent().unwrap_or(Path::new(".")),
        )
    }

    /// Validates the text of a sweep file named `source`, resolving files against `base`:
    /// serde reads the file's shape, then each settings type's `validate()` its values.
    pub fn parse(text: &str, source: &str, base: &Path) -> Result<Self, InputError> {
        let document = Document::parse(text, source)?;
        let file: SweepFile = document.deserialize()?;
        if file.name.is_empty()
            || !file
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        {
            return Err(
                document.error("name", "must be non-empty letters, digits, '-', '_' or '.'")
            );
        }
        let speeds_mps = axis(&document, "speed_mps", &file.grid.speed_mps, SPEED_MPS)?;
        let climbs_deg = axis(&document, "climb_deg", &file.grid.climb_deg, CLIMB_DEG)?;
        let problem = file.problem.spec(&document)?;
        let model = file.model.settings();
        model.validate().map_err(|e| document.refuse("model", e))?;
        let bird = match &file.model.bird {
            None => Bird::pigeon(),
            Some(name) => {
                load_bird(&base.join(name)).map_err(|e| file_error(&document, "model.bird", e))?
            }
        };
        let polar = match &file.model.polar {
            None => Polar::default_naca6409(),
            Some(name) => {
                load_polar(&base.join(name)).map_err(|e| file_error(&document, "model.polar", e))?
            }
        };
        let defaults = SolverSettings::default();
        let solver = SolverSettings {
            accuracy: file.solver.accuracy.unwrap_or(defaults.accuracy),
            max_evaluations: file
                .solver
                .max_evaluations
                .unwrap_or(defaults.max_evaluations),
            restarts: file.solver.restarts.unwrap_or(defaults.restarts),
            perturbation: defaults.perturbation,
        };
        solver
            .validate()
            .map_err(|e| document.refuse("solver", e))?;
        Ok(Self {
            name: file.name,
            description: file.description,
            speeds_mps,
            climbs_deg,
            problem,
            solver,
            model,
            bird,
            polar,
        })
    }
}

/// A bird or polar file named by a sweep file that could not be read or was refused: the
/// error of that file, said to come from the sweep file's key.
fn file_error(document: &Document, key: &str, error: InputError) -> InputError {
    let line = document.line_of(key);
    let mut message = error.to_string();
    if error.message.starts_with("cannot read") {
        message = format!(
            "cannot read {}: {}",
            error.source,
            error.message.trim_start_matches("cannot read the file: ")
        );
    }
    InputError::new(document.source(), key, message).at_line(line)
}

/// The shape of a sweep file (docs/sweep-file.md).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    name: String,
    #[serde(default)]
    description: String,
    grid: GridTable,
    #[serde(default)]
    problem: ProblemTable,
    #[serde(default)]
    model: ModelTable,
    #[serde(default)]
    solver: SolverTable,
}

/// `[grid]`: each axis a number, a list, or `{ from, to, step }` (read by [`axis`]).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GridTable {
    speed_mps: toml::Value,
    climb_deg: toml::Value,
}

/// `[problem]`.
#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProblemTable {
    levels: Option<usize>,
    intersection: Option<bool>,
    /// A frequency in Hz, or `"none"`.
    frequency_ceiling: Option<toml::Value>,
    /// Each a `[lower, upper]` pair (checked by hand, so that the message says what a pair is).
    #[serde(default)]
    bounds: BTreeMap<String, toml::Value>,
    #[serde(default)]
    fix: BTreeMap<String, f64>,
}

impl ProblemTable {
    fn spec(&self, document: &Document) -> Result<ProblemSpec, InputError> {
        let mut spec = ProblemSpec::default();
        if let Some(levels) = self.levels {
            spec.levels = levels;
        }
        spec.intersection = self.intersection.unwrap_or(false);
        match &self.frequency_ceiling {
            None => {}
            Some(toml::Value::String(s)) if s == "none" => {
                spec.upper[0] = UNBOUNDED_FREQUENCY_CEILING_HZ
            }
            Some(toml::Value::Float(x)) => spec.upper[0] = *x,
            Some(toml::Value::Integer(i)) => spec.upper[0] = *i as f64,
            Some(_) => {
                return Err(document.error(
                    "problem.frequency_ceiling",
                    "expected a frequency in Hz or \"none\"",
                ));
            }
        }
        let variable = |table: &str, name: &str| {
            Variable::parse(name).ok_or_else(|| {
                let names: Vec<&str> = Variable::ALL.iter().map(|v| v.key()).collect();
                document.error(
                    &format!("problem.{table}.{name}"),
                    format!("unknown variable `{name}`; allowed: {}", names.join(", ")),
                )
            })
        };
        for (name, pair) in &self.bounds {
            let v = variable("bounds", name)?;
            // Every element must be a number: `[3, "x", 9]` is refused, not read as [3, 9].
            let numbers: Option<Vec<f64>> = pair.as_array().and_then(|items| {
                items
                    .iter()
                    .map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)))
                    .collect()
            });
            match numbers.as_deref() {
                Some(&[lower, upper]) => {
                    spec.lower[v.index()] = lower;
                    spec.upper[v.index()] = upper;
                }
                _ => {
                    return Err(document.error(
                        &format!("problem.bounds.{name}"),
                        "expected [lower, upper], two numbers",
                    ));
                }
            }
        }
        for (name, value) in &self.fix {
            spec.fixed[variable("fix", name)?.index()] = Some(*value);
        }
        spec.validate().map_err(|e| document.refuse("problem", e))?;
        Ok(spec)
    }
}

/// `[model]`: the model settings, and the bird and polar files (relative to the sweep file).
#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelTable {
    time_steps: Option<usize>,
    strips: Option<usize>,
    power: Option<PowerMode>,
    induced: Option<InducedMode>,
    negative_work_factor: Option<f64>,
    wing_mass_kg: Option<f64>,
    sigma_max_deg: Option<f64>,
    bird: Option<String>,
    polar: Option<String>,
}

impl ModelTable {
    /// The settings, defaults where a key is not given (not yet validated).
    fn settings(&self) -> ModelSettings {
        let defaults = ModelSettings::default();
        ModelSettings {
            time_steps: self.time_steps.unwrap_or(defaults.time_steps),
            strips: self.strips.unwrap_or(defaults.strips),
            power: self.power.unwrap_or(defaults.power),
            induced: self.induced.unwrap_or(defaults.induced),
            negative_work_factor: self
                .negative_work_factor
                .unwrap_or(defaults.negative_work_factor),
            wing_mass_kg: self.wing_mass_kg.or(defaults.wing_mass_kg),
            sigma_max_rad: self
                .sigma_max_deg
                .map(f64::to_radians)
                .unwrap_or(defaults.sigma_max_rad),
        }
    }
}

/// `[solver]`.
#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SolverTable {
    accuracy: Option<f64>,
    max_evaluations: Option<u32>,
    restarts: Option<u32>,
}

/// A grid axis `grid.<key>`: a number, a list of numbers, or `{ from, to, step }` (inclusive of
/// `to` when it falls on a step), each value within `limit`. Read by hand because serde's
/// untagged enums lose the message of the variant that nearly matched.
fn axis(
    document: &Document,
    key: &str,
    value: &toml::Value,
    limit: Limit,
) -> Result<Vec<f64>, InputError> {
    let path = format!("grid.{key}");
    let error = |message: String| document.error(&path, message);
    let number = |v: &toml::Value| match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    let check = |x: f64| -> Result<f64, InputError> {
        limit
            .check(key, x)
            .map(|()| x)
            .map_err(|e| error(e.message))
    };
    let values = match value {
        toml::Value::Array(items) => {
            if items.is_empty() {
                return Err(error("the list is empty".to_string()));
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
                        .and_then(check)
                })
                .collect::<Result<Vec<_>, _>>()?
        }
        toml::Value::Table(range) => {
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
            let (from, to, step) = (check(part("from")?)?, check(part("to")?)?, part("step")?);
            if !(step.is_finite() && step > 0.0) {
                return Err(error(format!("step {step} must be greater than 0")));
            }
            if to < from {
                return Err(error(format!(
                    "the range is reversed: from {from} is above to {to}"
                )));
            }
            let count = ((to - from) / step + 1e-9).floor() as usize + 1;
            if count > 100_000 {
                return Err(error(format!("{count} values; at most 100000")));
            }
            // Rounded to 1e-9 so that 0.1-steps do not print as 0.30000000000000004.
            (0..count)
                .map(|i| ((from + step * i as f64) * 1e9).round() / 1e9)
                .collect()
        }
        other => match number(other) {
            Some(x) => vec![check(x)?],
            None => {
                return Err(error(format!(
                    "expected a number, a list or {{ from, to, step }}, found {}",
                    other.type_str()
                )));
            }
        },
    };
    Ok(values)
}
