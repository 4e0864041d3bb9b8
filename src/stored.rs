//! Stored wingbeats: a solution read back from the store with the model its sweep solved it
//! with, to draw, evaluate or compare (the reports and the commands both use these); and a
//! sweep's twin in the other power formulation, found by what the two store.

use crate::Result;
use crate::store::{Store, StoredSweep};
use crate::sweep::SweepDefinition;
use wingbeat_physics::{FlightCondition, Model, PowerMode, VARIABLE_COUNT};

/// A wingbeat to draw or evaluate: its model, condition, kinematics (user units), and where it
/// comes from (for a caption).
pub struct StoredWingbeat {
    /// The model it was solved with.
    pub model: Model,
    /// Its flight condition.
    pub condition: FlightCondition,
    /// Its eight variables, user units (the paper's five, then the asymmetry's three).
    pub variables: [f64; VARIABLE_COUNT],
    /// Where it comes from: ` (solution 12 of `cruise`, global)`.
    pub origin: String,
}

/// The stored solution `id`, with the model its sweep solved it with.
pub async fn stored_solution(store: &Store, id: i64) -> Result<StoredWingbeat> {
    let found = store
        .solution(id)
        .await?
        .ok_or_else(|| crate::store::NotFound::Solution {
            id,
            database: store.location().to_string(),
        })?;
    wingbeat_of(&found)
}

/// A stored solution's wingbeat with the model its sweep solved it with.
pub fn wingbeat_of(found: &crate::store::SolutionDetail) -> Result<StoredWingbeat> {
    let definition = SweepDefinition::from_canonical_json(&found.definition_json)?;
    let s = &found.solution;
    Ok(StoredWingbeat {
        model: definition.model_for_parameters(&found.parameters)?,
        condition: FlightCondition::new(s.speed_mps, s.climb_deg),
        variables: s.all_variables(),
        origin: format!(
            " (solution {} of `{}`, {})",
            s.solution_id, found.sweep, s.class
        ),
    })
}

/// The global solution of sweep `sweep` at `speed_mps` and `climb_deg`, with its model.
pub async fn global_solution(
    store: &Store,
    sweep: &str,
    speed_mps: f64,
    climb_deg: f64,
) -> Result<StoredWingbeat> {
    let stored = store.sweep(sweep).await?;
    let definition = SweepDefinition::from_canonical_json(&stored.definition_json)?;
    let globals = store.globals_with_parameters(sweep).await?;
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
    let (parameters, global) = globals
        .iter()
        .find(|(_, g)| close(g.speed_mps, speed_mps) && close(g.climb_deg, climb_deg))
        .ok_or_else(|| crate::store::NotFound::Condition {
            sweep: sweep.to_string(),
            speed_mps,
            climb_deg,
            speeds: globals
                .iter()
                .filter(|(_, g)| close(g.climb_deg, climb_deg))
                .map(|(_, g)| g.speed_mps)
                .collect(),
        })?;
    Ok(StoredWingbeat {
        model: definition.model_for_parameters(parameters)?,
        condition: FlightCondition::new(speed_mps, climb_deg),
        variables: global.all_variables(),
        origin: format!(" (global solution of `{sweep}`)"),
    })
}

/// A stored definition's power formulation and the rest of it: two sweeps whose rests are
/// equal and whose formulations differ are one sweep in the two formulations (twins), found by
/// what they store, whatever they are called.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Formulation {
    /// The stored `model.power`.
    pub power: PowerMode,
    /// SHA-256 of the canonical JSON without its name, description and `model.power`.
    pub family: String,
}

impl Formulation {
    /// The formulation of a stored definition (its canonical JSON), if it reads.
    pub fn of(definition_json: &str) -> Option<Self> {
        let mut value: serde_json::Value = serde_json::from_str(definition_json).ok()?;
        let object = value.as_object_mut()?;
        object.remove("name");
        object.remove("description");
        let power = object.get_mut("model")?.as_object_mut()?.remove("power")?;
        let power = serde_json::from_value(power).ok()?;
        Some(Self {
            power,
            family: crate::store::sha256_hex(&value.to_string()),
        })
    }

    /// Whether `other` is this sweep in the other formulation.
    pub fn is_twin_of(&self, other: &Self) -> bool {
        self.family == other.family && self.power != other.power
    }
}

/// The stored sweep that is `sweep` in the other power formulation (the first by name where
/// several are), if the database holds one.
pub fn formulation_twin<'a>(
    sweep: &StoredSweep,
    sweeps: &'a [StoredSweep],
) -> Option<&'a StoredSweep> {
    twin_by(sweep, sweeps, |s| Formulation::of(&s.definition_json))
}

/// [`formulation_twin`]'s rule, each sweep's formulation given by `of` (a cache of them, say).
pub fn twin_by<'a>(
    sweep: &StoredSweep,
    sweeps: &'a [StoredSweep],
    mut of: impl FnMut(&StoredSweep) -> Option<Formulation>,
) -> Option<&'a StoredSweep> {
    let this = of(sweep)?;
    sweeps
        .iter()
        .find(|other| other.name != sweep.name && of(other).is_some_and(|f| this.is_twin_of(&f)))
}

/// The stored sweep that is `sweep` with `power`: itself, where it has that power, or its twin.
pub fn in_formulation<'a>(
    sweep: &'a StoredSweep,
    power: PowerMode,
    sweeps: &'a [StoredSweep],
) -> Option<&'a StoredSweep> {
    match Formulation::of(&sweep.definition_json) {
        Some(f) if f.power == power => Some(sweep),
        Some(_) => formulation_twin(sweep, sweeps),
        None => None,
    }
}
