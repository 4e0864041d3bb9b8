//! The parameters a sweep's grid may vary besides speed and climb: every numeric input of the
//! bird, the model options that have an axis ([`ModelOptions::AXES`], defined with each
//! option), and the problem's bounds; and a condition's parameter values ([`ParameterSet`]).
//! One list, so that the sweep file, its messages and the database agree.

use crate::optimise::{ProblemSpec, Variable};
use crate::options::ModelOptions;
use wingbeat_physics::bird::{BIRD_NUMBERS, BirdNumber};
use wingbeat_physics::limits::Invalid;
use wingbeat_physics::{Bird, ModelSettings};

/// What one condition's model and problem are made of.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// The bird.
    pub bird: Bird,
    /// The model settings.
    pub model: ModelSettings,
    /// Bounds, fixed values and start levels.
    pub problem: ProblemSpec,
}

/// A parameter a grid may vary.
#[derive(Clone, Copy)]
pub enum Parameter {
    /// A number of the bird.
    Bird(&'static BirdNumber),
    /// A model option with an axis (its axis name).
    Model(&'static str),
    /// A bound of a variable: lower (`false`) or upper (`true`).
    Bound(Variable, bool),
}

/// The parameter named `name`.
pub fn parameter(name: &str) -> Option<Parameter> {
    if let Some(p) = name
        .strip_prefix("bird.")
        .and_then(|key| BIRD_NUMBERS.iter().find(|p| p.key == key))
    {
        return Some(Parameter::Bird(p));
    }
    if let Some(axis) = ModelOptions::AXES.iter().find(|&&a| a == name) {
        return Some(Parameter::Model(axis));
    }
    let (variable, side) = name.strip_prefix("problem.")?.rsplit_once('.')?;
    let variable = Variable::ALL.into_iter().find(|v| v.key() == variable)?;
    match side {
        "lower" => Some(Parameter::Bound(variable, false)),
        "upper" => Some(Parameter::Bound(variable, true)),
        _ => None,
    }
}

/// The names of all parameters, for messages.
pub fn names() -> Vec<String> {
    let mut names: Vec<String> = BIRD_NUMBERS
        .iter()
        .map(|p| format!("bird.{}", p.key))
        .collect();
    names.extend(ModelOptions::AXES.iter().map(|a| a.to_string()));
    for v in Variable::ALL {
        for side in ["lower", "upper"] {
            names.push(format!("problem.{}.{side}", v.key()));
        }
    }
    names
}

impl Parameter {
    /// Checks a value of the parameter by itself (the bird file's, the model option's or the
    /// variable's own limit), naming it `name`.
    pub fn check(&self, name: &str, value: f64) -> Result<(), Invalid> {
        match self {
            Self::Bird(p) => p.limit.check(name, value),
            Self::Model(axis) => {
                let mut options = ModelOptions::default();
                options.set_axis(axis, value);
                options
                    .settings()
                    .map(|_| ())
                    .map_err(|e| Invalid::new(name, e.message))
            }
            Self::Bound(variable, _) => variable.physical_limit().check(name, value),
        }
    }

    /// Sets the parameter in `variant`.
    pub fn apply(&self, variant: &mut Variant, value: f64) {
        match self {
            Self::Bird(p) => (p.set)(&mut variant.bird, value),
            Self::Model(axis) => {
                let mut options = ModelOptions::default();
                options.set_axis(axis, value);
                options.apply(&mut variant.model);
            }
            Self::Bound(variable, upper) => {
                let side = if *upper {
                    &mut variant.problem.upper
                } else {
                    &mut variant.problem.lower
                };
                side[variable.index()] = value;
            }
        }
    }
}

impl Variant {
    /// The variant with `values` applied to it, then validated as a whole (so that, say, a
    /// wing mass above the body mass or a lower bound above its upper is refused). The
    /// refusal's key is the parameter's name where one parameter alone is out of its limit.
    pub fn with(&self, values: &ParameterSet) -> Result<Self, Invalid> {
        let mut variant = self.clone();
        for (name, value) in &values.0 {
            let p = parameter(name).ok_or_else(|| {
                Invalid::new(
                    name,
                    format!("unknown parameter; known: {}", names().join(", ")),
                )
            })?;
            p.check(name, *value)?;
            p.apply(&mut variant, *value);
        }
        variant.bird.validate().map_err(|e| e.within("bird"))?;
        variant.model.validate().map_err(|e| e.within("model"))?;
        variant
            .problem
            .validate()
            .map_err(|e| e.within("problem"))?;
        Ok(variant)
    }
}

/// A condition's parameter values by name, in the order of the names (empty: the sweep's own
/// bird, model and problem). Between the layers it is this typed value; the database stores
/// it as a JSON object (`conditions.parameters_json`, `{"bird.body_mass_kg":0.5}`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ParameterSet(pub Vec<(String, f64)>);

impl Eq for ParameterSet {}

impl std::hash::Hash for ParameterSet {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        for (name, value) in &self.0 {
            name.hash(state);
            value.to_bits().hash(state);
        }
    }
}

impl ParameterSet {
    /// Whether it holds no value (the sweep's own condition).
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The first value, by name, if any (a one-at-a-time sweep's one parameter).
    pub fn first(&self) -> Option<&(String, f64)> {
        self.0.first()
    }

    /// As stored: a JSON object, keys sorted.
    pub fn to_json(&self) -> String {
        let map: serde_json::Map<String, serde_json::Value> = self
            .0
            .iter()
            .map(|(name, value)| (name.clone(), serde_json::json!(value)))
            .collect();
        serde_json::Value::Object(map).to_string()
    }

    /// From the stored JSON object.
    pub fn from_json(text: &str) -> Result<Self, super::Unreadable> {
        let map: std::collections::BTreeMap<String, f64> =
            serde_json::from_str(text).map_err(|e| super::Unreadable::ConditionParameters {
                text: text.to_string(),
                detail: e.to_string(),
            })?;
        Ok(Self(map.into_iter().collect()))
    }
}

impl TryFrom<String> for ParameterSet {
    type Error = super::Unreadable;
    fn try_from(text: String) -> Result<Self, super::Unreadable> {
        Self::from_json(&text)
    }
}

impl std::fmt::Display for ParameterSet {
    /// `bird.body_mass_kg = 0.5, bird.gravity_mps2 = 9.8`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let text: Vec<String> = self
            .0
            .iter()
            .map(|(name, value)| format!("{name} = {value}"))
            .collect();
        f.write_str(&text.join(", "))
    }
}
