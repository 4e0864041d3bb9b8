//! Stored wingbeats: a solution read back from the store with the model its sweep solved it
//! with, to draw, evaluate or compare (the reports and the commands both use these).

use crate::Result;
use crate::store::Store;
use crate::sweep::SweepDefinition;
use wingbeat_physics::{FlightCondition, Model, VARIABLE_COUNT};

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
