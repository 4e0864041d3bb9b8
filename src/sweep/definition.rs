//! Sweep definition files (`sweeps/*.toml`): a grid of flight conditions and the options of
//! every optimisation in it. Everything is validated before anything is run or written; every
//! error names the file, the key (and its line) and what is allowed.

use crate::input::{InputError, TomlFields, describe_range};
use crate::optimise::kinematics::UNBOUNDED_FREQUENCY_CEILING_HZ;
use crate::optimise::slsqp::{ACCURACY_RANGE, MAX_EVALUATIONS_RANGE, RESTARTS_RANGE};
use crate::optimise::{ProblemSpec, SolverSettings, Variable};
use crate::physics::{Bird, FlightCondition, InducedMode, ModelSettings, Polar, PowerMode};
use std::path::{Path, PathBuf};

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
    pub fn from_canonical_json(text: &str) -> Result<Self, String> {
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
        let s: Stored =
            serde_json::from_str(text).map_err(|e| format!("stored sweep definition: {e}"))?;
        let polar = Polar::from_csv_str(&s.polar_csv, "stored polar").map_err(|e| e.to_string())?;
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

    /// The model every job of the sweep uses.
    pub fn build_model(&self) -> crate::physics::Model {
        crate::physics::Model::new(self.bird.clone(), self.polar.clone(), self.model.clone())
    }

    /// Reads and validates the sweep file at `path` (bird and polar paths are relative to it).
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let source = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| InputError::new(&source, "", format!("cannot read the file: {e}")))?;
        Self::parse(&text, &source, path.parent().unwrap_or(Path::new(".")))
    }

    /// Validates the text of a sweep file named `source`, resolving files against `base`.
    pub fn parse(text: &str, source: &str, base: &Path) -> Result<Self, InputError> {
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            let line = e.span().map(|s| text[..s.start].lines().count().max(1));
            InputError::new(source, "", e.message().trim()).at_line(line)
        })?;
        let mut top = TomlFields::new(source, text, "", &table);
        let name = top
            .optional_string("name")?
            .ok_or_else(|| {
                top.error("name", "missing; give the sweep a name")
                    .at_line(None)
            })?
            .to_string();
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        {
            return Err(top.error("name", "must be non-empty letters, digits, '-', '_' or '.'"));
        }
        let description = top
            .optional_string("description")?
            .unwrap_or("")
            .to_string();
        let empty = toml::Table::new();
        let grid = top.optional_table("grid")?.ok_or_else(|| {
            top.error(
                "grid",
                "missing; expected a [grid] table with speed_mps and climb_deg",
            )
            .at_line(None)
        })?;
        let problem_table = top.optional_table("problem")?.unwrap_or(&empty);
        let model_table = top.optional_table("model")?.unwrap_or(&empty);
        let solver_table = top.optional_table("solver")?.unwrap_or(&empty);
        top.finish(&["name", "description", "grid", "problem", "model", "solver"])?;

        let mut g = TomlFields::new(source, text, "grid", grid);
        let speeds_mps = axis(&mut g, "speed_mps", 0.0, 100.0, "m/s")?;
        let climbs_deg = axis(&mut g, "climb_deg", -90.0, 90.0, "deg")?;
        g.finish(&["speed_mps", "climb_deg"])?;

        let problem = parse_problem(source, text, problem_table)?;
        let (model, bird, polar) = parse_model(source, text, model_table, base)?;
        let mut s = TomlFields::new(source, text, "solver", solver_table);
        let defaults = SolverSettings::default();
        let solver = SolverSettings {
            accuracy: s
                .optional_number("accuracy", ACCURACY_RANGE, "")?
                .unwrap_or(defaults.accuracy),
            max_evaluations: s
                .optional_number("max_evaluations", MAX_EVALUATIONS_RANGE, "")?
                .map(|v| v as u32)
                .unwrap_or(defaults.max_evaluations),
            restarts: s
                .optional_number("restarts", RESTARTS_RANGE, "")?
                .map(|v| v as u32)
                .unwrap_or(defaults.restarts),
            perturbation: defaults.perturbation,
        };
        s.finish(&["accuracy", "max_evaluations", "restarts"])?;
        Ok(Self {
            name,
            description,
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

/// A grid axis: a number, a list of numbers, or `{ from, to, step }` (inclusive of `to` when it
/// falls on a step).
fn axis<'a>(
    fields: &mut TomlFields<'a>,
    key: &'a str,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<Vec<f64>, InputError> {
    let allowed = describe_range(&(lo..=hi), unit);
    let value = fields.get(key).ok_or_else(|| {
        fields
            .error(
                key,
                format!("missing; give a number, a list, or {{ from, to, step }} ({allowed})"),
            )
            .at_line(None)
    })?;
    let number = |v: &toml::Value| match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    let check = |x: f64| -> Result<f64, InputError> {
        if x.is_finite() && (lo..=hi).contains(&x) {
            Ok(x)
        } else {
            Err(fields.error(key, format!("{x} is out of range; allowed {allowed}")))
        }
    };
    let values = match value {
        toml::Value::Array(items) => {
            if items.is_empty() {
                return Err(fields.error(key, "the list is empty"));
            }
            items
                .iter()
                .map(|v| {
                    number(v)
                        .ok_or_else(|| {
                            fields.error(
                                key,
                                format!("expected numbers in the list, found {}", v.type_str()),
                            )
                        })
                        .and_then(check)
                })
                .collect::<Result<Vec<_>, _>>()?
        }
        toml::Value::Table(range) => {
            for k in range.keys() {
                if !["from", "to", "step"].contains(&k.as_str()) {
                    return Err(fields.error(
                        key,
                        format!("unknown range key `{k}`; allowed from, to, step"),
                    ));
                }
            }
            let part = |k: &str| {
                range
                    .get(k)
                    .and_then(number)
                    .ok_or_else(|| fields.error(key, format!("the range needs a number `{k}`")))
            };
            let (from, to, step) = (check(part("from")?)?, check(part("to")?)?, part("step")?);
            if !(step.is_finite() && step > 0.0) {
                return Err(fields.error(key, format!("step {step} must be greater than 0")));
            }
            if to < from {
                return Err(fields.error(
                    key,
                    format!("the range is reversed: from {from} is above to {to}"),
                ));
            }
            let count = ((to - from) / step + 1e-9).floor() as usize + 1;
            if count > 100_000 {
                return Err(fields.error(key, format!("{count} values; at most 100000")));
            }
            // Rounded to 1e-9 so that 0.1-steps do not print as 0.30000000000000004.
            (0..count)
                .map(|i| ((from + step * i as f64) * 1e9).round() / 1e9)
                .collect()
        }
        other => match number(other) {
            Some(x) => vec![check(x)?],
            None => {
                return Err(fields.error(
                    key,
                    format!(
                        "expected a number, a list or {{ from, to, step }}, found {}",
                        other.type_str()
                    ),
                ));
            }
        },
    };
    Ok(values)
}

fn parse_problem(source: &str, text: &str, table: &toml::Table) -> Result<ProblemSpec, InputError> {
    let mut p = TomlFields::new(source, text, "problem", table);
    let mut spec = ProblemSpec::default();
    if let Some(levels) = p.optional_number("levels", 1.0..=9.0, "")? {
        if levels.fract() != 0.0 {
            return Err(p.error("levels", "must be a whole number from 1 to 9"));
        }
        spec.levels = levels as usize;
    }
    spec.intersection = p.optional_bool("intersection")?.unwrap_or(false);
    match p.get("frequency_ceiling") {
        None => {}
        Some(toml::Value::String(s)) if s == "none" => {
            spec.upper[0] = UNBOUNDED_FREQUENCY_CEILING_HZ
        }
        Some(v) => match v {
            toml::Value::Float(_) | toml::Value::Integer(_) => {
                let x = if let toml::Value::Float(x) = v {
                    *x
                } else {
                    v.as_integer().unwrap() as f64
                };
                spec.upper[0] = x;
            }
            _ => {
                return Err(p.error(
                    "frequency_ceiling",
                    "expected a frequency in Hz or \"none\"",
                ));
            }
        },
    }
    let names: Vec<&str> = Variable::ALL.iter().map(|v| v.key()).collect();
    if let Some(bounds) = p.optional_table("bounds")? {
        for (name, value) in bounds {
            let key = format!("bounds.{name}");
            let v = Variable::parse(name).ok_or_else(|| {
                p.error(
                    "bounds",
                    format!("unknown variable `{name}`; allowed: {}", names.join(", ")),
                )
            })?;
            // Every element must be a number: `[3, "x", 9]` is refused, not read as [3, 9].
            let pair: Option<Vec<f64>> = value.as_array().and_then(|a| {
                a.iter()
                    .map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)))
                    .collect()
            });
            match pair {
                Some(pair) if pair.len() == 2 => {
                    spec.lower[v.index()] = pair[0];
                    spec.upper[v.index()] = pair[1];
                }
                _ => {
                    return Err(InputError::new(
                        source,
                        &format!("problem.{key}"),
                        "expected [lower, upper], two numbers",
                    )
                    .at_line(crate::input::line_of_key(text, name)));
                }
            }
        }
    }
    if let Some(fixed) = p.optional_table("fix")? {
        for (name, value) in fixed {
            let v = Variable::parse(name).ok_or_else(|| {
                p.error(
                    "fix",
                    format!("unknown variable `{name}`; allowed: {}", names.join(", ")),
                )
            })?;
            let x = value
                .as_float()
                .or(value.as_integer().map(|i| i as f64))
                .ok_or_else(|| p.error("fix", format!("`{name}` needs a number")))?;
            spec.fixed[v.index()] = Some(x);
        }
    }
    p.finish(&[
        "levels",
        "intersection",
        "frequency_ceiling",
        "bounds",
        "fix",
    ])?;
    spec.validate().map_err(|(key, message)| {
        InputError::new(source, &format!("problem.{key}"), message).at_line(
            crate::input::line_of_key(text, &key).or_else(|| {
                crate::input::line_of_key(
                    text,
                    Variable::parse(&key).map(|v| v.name()).unwrap_or(""),
                )
            }),
        )
    })?;
    Ok(spec)
}

fn parse_model(
    source: &str,
    text: &str,
    table: &toml::Table,
    base: &Path,
) -> Result<(ModelSettings, Bird, Polar), InputError> {
    let mut m = TomlFields::new(source, text, "model", table);
    let defaults = ModelSettings::default();
    let whole = |fields: &TomlFields, key: &str, x: f64| -> Result<usize, InputError> {
        if x.fract() == 0.0 {
            Ok(x as usize)
        } else {
            Err(fields.error(key, "must be a whole number"))
        }
    };
    let time_steps = match m.optional_number("time_steps", 4.0..=100_000.0, "")? {
        Some(x) => whole(&m, "time_steps", x)?,
        None => defaults.time_steps,
    };
    let strips = match m.optional_number("strips", 1.0..=10_000.0, "")? {
        Some(x) => whole(&m, "strips", x)?,
        None => defaults.strips,
    };
    let power = match m.optional_string("power")? {
        None | Some("point") => PowerMode::Point,
        Some("distributed") => PowerMode::Distributed,
        Some(other) => {
            return Err(m.error(
                "power",
                format!("`{other}`; allowed \"point\" or \"distributed\""),
            ));
        }
    };
    let induced = match m.optional_string("induced")? {
        None | Some("required") => InducedMode::Required,
        Some("iterated") => InducedMode::Iterated,
        Some(other) => {
            return Err(m.error(
                "induced",
                format!("`{other}`; allowed \"required\" or \"iterated\""),
            ));
        }
    };
    let settings = ModelSettings {
        time_steps,
        strips,
        power,
        induced,
        negative_work_factor: m
            .optional_number("negative_work_factor", 0.0..=1.0, "")?
            .unwrap_or(1.0),
        wing_mass_kg: m.optional_number("wing_mass_kg", 0.0..=100.0, "kg")?,
        sigma_max_rad: m
            .optional_number("sigma_max_deg", -90.0..=90.0, "deg")?
            .unwrap_or(0.0)
            .to_radians(),
    };
    let read =
        |fields: &TomlFields, key: &str, file: &str| -> Result<(String, String), InputError> {
            let path: PathBuf = base.join(file);
            std::fs::read_to_string(&path)
                .map(|t| (t, path.display().to_string()))
                .map_err(|e| fields.error(key, format!("cannot read {}: {e}", path.display())))
        };
    let bird = match m.optional_string("bird")? {
        None => Bird::pigeon(),
        Some(file) => {
            let (t, p) = read(&m, "bird", file)?;
            Bird::from_toml_str(&t, &p)?
        }
    };
    let polar = match m.optional_string("polar")? {
        None => Polar::default_naca6409(),
        Some(file) => {
            let (t, p) = read(&m, "polar", file)?;
            Polar::from_csv_str(&t, &p)?
        }
    };
    m.finish(&[
        "time_steps",
        "strips",
        "power",
        "induced",
        "negative_work_factor",
        "wing_mass_kg",
        "sigma_max_deg",
        "bird",
        "polar",
    ])?;
    Ok((settings, bird, polar))
}
