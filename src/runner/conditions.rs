//! The stored conditions of a sweep with the model and problem each is solved with.

use crate::optimise::ProblemSpec;
use crate::store::Store;
use crate::sweep::{ParameterSet, SweepDefinition};
use std::collections::HashMap;
use std::sync::Arc;
use wingbeat_physics::{FlightCondition, Model};

/// A condition with the model and problem it is solved with.
pub(super) struct Solvable {
    pub condition: FlightCondition,
    pub variant: Arc<(Model, ProblemSpec)>,
}

/// Every stored condition of sweep `sweep_id` by id, with its model and problem: one per
/// distinct parameter set, shared by its conditions.
pub(super) async fn solvable_conditions(
    store: &Store,
    definition: &SweepDefinition,
    sweep_id: i64,
) -> crate::Result<HashMap<i64, Solvable>> {
    let mut variants: HashMap<ParameterSet, Arc<(Model, ProblemSpec)>> = HashMap::new();
    let mut conditions: HashMap<i64, Solvable> = HashMap::new();
    for stored in store.conditions(sweep_id).await? {
        let variant = match variants.get(&stored.parameters) {
            Some(v) => Arc::clone(v),
            None => {
                let variant = definition.variant(&stored.parameters).map_err(|e| {
                    crate::sweep::Unreadable::Parameters {
                        sweep: definition.name.clone(),
                        parameters: format!("{} (condition {})", stored.parameters, stored.id),
                        detail: e.to_string(),
                    }
                })?;
                let built = Arc::new((definition.build_variant_model(&variant), variant.problem));
                variants.insert(stored.parameters.clone(), Arc::clone(&built));
                built
            }
        };
        conditions.insert(
            stored.id,
            Solvable {
                condition: stored.flight(),
                variant,
            },
        );
    }
    Ok(conditions)
}
