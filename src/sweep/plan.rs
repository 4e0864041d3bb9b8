//! What a sweep expands into, as plain data: the store takes this and nothing else of a sweep.
//! The conditions are made one at a time by index ([`ConditionSource`]), never all at once,
//! so that expanding a grid of millions of conditions takes the memory of one chunk of them;
//! the start points are given once per distinct problem (a start set), not once per job.

use std::sync::Arc;

/// Everything the store needs to expand a sweep: no sweep file, no model.
#[derive(Clone)]
pub struct ExpansionPlan {
    /// The sweep's unique name.
    pub name: String,
    /// Canonical JSON of the definition (stored, so that any node can rebuild it).
    pub definition_json: String,
    source: Arc<dyn ConditionSource>,
}

impl std::fmt::Debug for ExpansionPlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ExpansionPlan")
            .field("name", &self.name)
            .field("conditions", &self.source.condition_count())
            .finish()
    }
}

/// The conditions of a plan, made by index.
pub trait ConditionSource: Send + Sync {
    /// How many conditions.
    fn condition_count(&self) -> usize;
    /// Condition `index` (in grid order).
    fn condition(&self, index: usize) -> PlannedCondition;
    /// The start set with id `id` (a condition's [`PlannedCondition::start_set`]).
    fn start_set(&self, id: usize) -> StartSet;
    /// Jobs: conditions times their starts.
    fn job_count(&self) -> usize;
    /// Grid points merged into another condition (the climb angles at 0 m/s beyond the one),
    /// and the hover conditions they merge into.
    fn merged_points(&self) -> (usize, usize);
}

/// One condition of a plan, in user units as written in the sweep file.
#[derive(Debug, Clone)]
pub struct PlannedCondition {
    /// Flight speed, m/s.
    pub speed_mps: f64,
    /// Climb angle, degrees.
    pub climb_deg: f64,
    /// The condition's parameter values (empty for the sweep's own).
    pub parameters: crate::sweep::ParameterSet,
    /// Its starts: the id of a start set of the plan ([`ExpansionPlan::start_set`]);
    /// consecutive conditions of one id are expanded together.
    pub start_set: usize,
    /// Other climb angles of the grid that name this same condition (at 0 m/s, where the climb
    /// angle means nothing, every climb angle names the one hover).
    pub alias_climbs_deg: Vec<f64>,
    /// Its level in a continuation sweep (none in the others): level 0 takes its start set,
    /// a finer level's starts are made from its neighbours' results once they are solved.
    pub continuation_level: Option<usize>,
}

impl PlannedCondition {
    /// Whether the condition is expanded without jobs, its starts to come from its solved
    /// neighbours (a continuation level above 0).
    pub fn awaits_starts(&self) -> bool {
        self.continuation_level.is_some_and(|level| level > 0)
    }
}

/// The start points of a condition, user units `(f Hz, Phi deg, Theta deg, gamma deg, E)`, by
/// start index, with the order they are claimed in.
#[derive(Debug, Clone, PartialEq)]
pub struct StartSet {
    /// Start `i`'s point.
    pub points: Vec<[f64; 5]>,
    /// Start `i`'s place in the claim order of its condition.
    pub claim_ranks: Vec<i64>,
}

impl StartSet {
    /// The set of `points`, claimed in [`spread_order`].
    pub fn new(points: Vec<[f64; 5]>) -> Self {
        let claim_ranks = spread_order(points.len());
        Self {
            points,
            claim_ranks,
        }
    }
}

impl ExpansionPlan {
    /// The plan of the conditions `source` makes.
    pub fn new(name: String, definition_json: String, source: Arc<dyn ConditionSource>) -> Self {
        Self {
            name,
            definition_json,
            source,
        }
    }

    /// A plan of listed conditions and start sets (a condition's `start_set` indexes
    /// `start_sets`).
    pub fn listed(
        name: String,
        definition_json: String,
        conditions: Vec<PlannedCondition>,
        start_sets: Vec<StartSet>,
    ) -> Self {
        Self::new(
            name,
            definition_json,
            Arc::new(Listed {
                conditions,
                start_sets,
            }),
        )
    }

    /// Number of conditions.
    pub fn condition_count(&self) -> usize {
        self.source.condition_count()
    }

    /// Condition `index`.
    pub fn condition(&self, index: usize) -> PlannedCondition {
        self.source.condition(index)
    }

    /// The start set `id`.
    pub fn start_set(&self, id: usize) -> StartSet {
        self.source.start_set(id)
    }

    /// Number of jobs.
    pub fn job_count(&self) -> usize {
        self.source.job_count()
    }

    /// Grid points merged into another condition (the climb angles at 0 m/s beyond the one),
    /// and the hover conditions they merge into.
    pub fn merged_points(&self) -> (usize, usize) {
        self.source.merged_points()
    }
}

/// Conditions given as a list.
struct Listed {
    conditions: Vec<PlannedCondition>,
    start_sets: Vec<StartSet>,
}

impl ConditionSource for Listed {
    fn condition_count(&self) -> usize {
        self.conditions.len()
    }

    fn condition(&self, index: usize) -> PlannedCondition {
        self.conditions[index].clone()
    }

    fn start_set(&self, id: usize) -> StartSet {
        self.start_sets[id].clone()
    }

    fn job_count(&self) -> usize {
        self.conditions
            .iter()
            .filter(|c| !c.awaits_starts())
            .map(|c| self.start_sets[c.start_set].points.len())
            .sum()
    }

    fn merged_points(&self) -> (usize, usize) {
        let merged = self
            .conditions
            .iter()
            .map(|c| c.alias_climbs_deg.len())
            .sum();
        let hovers = self
            .conditions
            .iter()
            .filter(|c| !c.alias_climbs_deg.is_empty())
            .count();
        (merged, hovers)
    }
}

/// The claim rank of each of `count` starts: the centre start first, then a stride through
/// the grid coprime with its size, so that the first starts of a condition to run sample every
/// variable's levels rather than one corner (the infeasibility rule judges a condition by
/// them: docs/database.md).
pub fn spread_order(count: usize) -> Vec<i64> {
    if count == 0 {
        return Vec::new();
    }
    let stride = (count * 2 / 5..)
        .find(|&p| p >= 1 && gcd(p, count) == 1)
        .unwrap_or(1);
    let mut ranks = vec![0; count];
    for position in 0..count {
        let start = (count / 2 + position * stride) % count;
        ranks[start] = position as i64;
    }
    ranks
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 { a } else { gcd(b, a % b) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spread_order_is_a_permutation_that_starts_at_the_centre() {
        for count in [1, 2, 3, 8, 27, 32, 81, 243, 256, 1000] {
            let ranks = spread_order(count);
            let mut sorted = ranks.clone();
            sorted.sort();
            assert_eq!(sorted, (0..count as i64).collect::<Vec<_>>(), "{count}");
            assert_eq!(ranks[count / 2], 0, "{count}");
        }
        // The first sixteen of the paper's 243 starts reach every level of every variable.
        let ranks = spread_order(243);
        let first: Vec<usize> = (0..243).filter(|&s| ranks[s] < 16).collect();
        for digit in 0..5 {
            let levels: std::collections::BTreeSet<usize> =
                first.iter().map(|s| s / 3usize.pow(digit) % 3).collect();
            assert_eq!(levels.len(), 3, "variable {digit}: {levels:?}");
        }
    }
}
