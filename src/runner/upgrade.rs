//! What `wingbeat db upgrade` computes beside the schema: the energy budget of every solution
//! stored before the budget existed.

use super::conditions::solvable_conditions;
use crate::optimise::Variable;
use crate::store::Store;
use crate::sweep::SweepDefinition;
use wingbeat_physics::{EnergyBudget, Wingbeat};

/// Computes and stores the energy budget of every solution stored without one (by a version
/// before the budget existed), from its sweep's own model and its stored kinematics. Returns
/// how many.
pub async fn fill_energy_budgets(store: &Store) -> crate::Result<usize> {
    let mut filled = 0;
    for sweep in store.sweeps().await? {
        let missing = store.solutions_without_budget(sweep.id).await?;
        if missing.is_empty() {
            continue;
        }
        let definition = SweepDefinition::from_canonical_json(&sweep.definition_json)?;
        let conditions = solvable_conditions(store, &definition, sweep.id).await?;
        let budgets: Vec<(i64, EnergyBudget)> = missing
            .iter()
            .map(|m| {
                let solvable = &conditions[&m.condition_id];
                let internal = Variable::ALL.map(|v| v.from_user(m.variables()[v.index()]));
                let wingbeat = Wingbeat::from_array(internal);
                let (_, budget) = solvable
                    .variant
                    .0
                    .evaluate_with_budget(&solvable.condition, &wingbeat);
                (m.solution_id, budget)
            })
            .collect();
        store.set_budgets(&budgets).await?;
        filled += budgets.len();
    }
    Ok(filled)
}
