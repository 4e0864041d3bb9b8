//! A continuation sweep's next jobs (docs/optimiser.md, "Continuation"), made when the jobs
//! before them are finished: a level's seeded starts once every condition of the coarser
//! levels is settled, a probe start where no seeded start converged, and the full design where
//! the probe start failed too. Every stage's jobs are a function of stored results alone and are
//! written with the stage's move, once, so any runner (or several at a time) makes the same.

use crate::optimise::{PROBE_UNBALANCED, ProblemSpec};
use crate::store::{ContinuationCondition, ContinuationJob, JobStart, Stage, Store};
use crate::sweep::SweepDefinition;
use crate::sweep::continuation::{
    ConditionLattice, ContinuationDesign, ContinuationStarts, ParentOptima, seeded_settings, starts,
};
use crate::sweep::plan::spread_order;
use std::collections::HashMap;

/// What one pass over a continuation sweep changed: jobs written and conditions found
/// infeasible (nothing for any other sweep).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Advanced {
    /// Jobs written.
    pub jobs: usize,
    /// Conditions marked infeasible (their probe start met no force balance).
    pub infeasible: usize,
}

impl Advanced {
    /// Whether it changed anything.
    pub fn any(&self) -> bool {
        self.jobs + self.infeasible > 0
    }
}

/// Whether a condition has nothing more to do: its jobs are finished and it has an optimum,
/// was found infeasible, or ran the full design.
fn settled(c: &ContinuationCondition) -> bool {
    c.stage() != Stage::Awaiting
        && c.unfinished == 0
        && (c.converged > 0 || c.infeasible == 1 || c.stage() == Stage::Full)
}

/// Makes the next jobs of continuation sweep `sweep_id`: escalates every condition whose
/// seeded or probe starts all failed, then, once every condition below the lowest awaiting
/// level is settled, seeds that level's conditions from their parents' optima.
pub async fn advance_continuation(
    store: &Store,
    definition: &SweepDefinition,
    sweep_id: i64,
) -> crate::Result<Advanced> {
    let (Some(design), Some(lattice)) = (
        definition.problem.continuation,
        definition.condition_lattice(),
    ) else {
        return Ok(Advanced::default());
    };
    let rows = store.continuation_conditions(sweep_id).await?;
    let mut sweep = Sweep {
        definition,
        lattice,
        problems: HashMap::new(),
    };
    let mut advanced = escalate(store, &mut sweep, &rows).await?;
    let released = release(store, &mut sweep, &design, &rows).await?;
    advanced.jobs += released;
    Ok(advanced)
}

/// What the stages of a continuation sweep are made from.
struct Sweep<'a> {
    definition: &'a SweepDefinition,
    lattice: ConditionLattice,
    /// Each parameter set's problem, as it is needed.
    problems: HashMap<usize, ProblemSpec>,
}

impl Sweep<'_> {
    fn per_set(&self) -> usize {
        self.lattice.len().max(1)
    }

    /// The problem of condition `index` (its parameter set's).
    fn problem(&mut self, index: i64) -> ProblemSpec {
        let set = index as usize / self.per_set();
        let definition = self.definition;
        self.problems
            .entry(set)
            .or_insert_with(|| definition.set_problem(set))
            .clone()
    }
}

/// Moves on every condition whose seeded or probe starts all failed: a seeded one to its
/// probe start, a probing one to the full design, or, where its probe met the force balance
/// nowhere, to infeasible.
async fn escalate(
    store: &Store,
    sweep: &mut Sweep<'_>,
    rows: &[ContinuationCondition],
) -> crate::Result<Advanced> {
    let mut advanced = Advanced::default();
    for c in rows {
        if c.unfinished != 0 || c.converged != 0 || c.infeasible != 0 {
            continue;
        }
        match c.stage() {
            Stage::Seeded => {
                let job = ContinuationJob {
                    start_index: c.jobs_total as usize,
                    start: JobStart::Probe,
                    claim_rank: 0,
                    solver: Some(seeded_settings(&sweep.definition.solver)),
                };
                if store
                    .advance_condition(c.id, Stage::Seeded, Stage::Probing, &[job])
                    .await?
                {
                    advanced.jobs += 1;
                }
            }
            Stage::Probing => {
                let unbalanced = store
                    .probe_failure(c.id)
                    .await?
                    .is_some_and(|e| e.contains(PROBE_UNBALANCED));
                if unbalanced {
                    let reason = format!(
                        "no start from its neighbours' optima converged, and {PROBE_UNBALANCED}"
                    );
                    if store.mark_infeasible(c.id, &reason).await?.is_some() {
                        advanced.infeasible += 1;
                    }
                    continue;
                }
                let spec = sweep.problem(c.condition_index);
                let count = spec.start_count();
                let ranks = spread_order(count);
                let jobs: Vec<ContinuationJob> = (0..count)
                    .map(|i| ContinuationJob {
                        start_index: c.jobs_total as usize + i,
                        start: JobStart::At(spec.start_point(i)),
                        claim_rank: ranks[i],
                        solver: None,
                    })
                    .collect();
                if store
                    .advance_condition(c.id, Stage::Probing, Stage::Full, &jobs)
                    .await?
                {
                    advanced.jobs += jobs.len();
                }
            }
            Stage::Awaiting | Stage::Full => {}
        }
    }
    Ok(advanced)
}

/// Once every condition below the lowest awaiting level is settled, writes that level's
/// seeded jobs from its parents' stored optima; the jobs written.
async fn release(
    store: &Store,
    sweep: &mut Sweep<'_>,
    design: &ContinuationDesign,
    rows: &[ContinuationCondition],
) -> crate::Result<usize> {
    let Some(level) = rows
        .iter()
        .filter(|c| c.stage() == Stage::Awaiting)
        .map(|c| c.level)
        .min()
    else {
        return Ok(0);
    };
    if !rows.iter().filter(|c| c.level < level).all(settled) {
        return Ok(0);
    }
    let by_index: HashMap<i64, i64> = rows.iter().map(|c| (c.condition_index, c.id)).collect();
    let per_set = sweep.per_set();
    let releasing: Vec<&ContinuationCondition> = rows
        .iter()
        .filter(|c| c.stage() == Stage::Awaiting && c.level == level)
        .collect();
    // Each condition's place and its parents' ids (the hover may be a parent twice).
    let placed: Vec<(usize, Vec<i64>)> = releasing
        .iter()
        .map(|c| {
            let set = c.condition_index as usize / per_set;
            let entry = sweep.lattice.entry(c.condition_index as usize % per_set);
            let parents = entry
                .parents
                .iter()
                .filter_map(|&p| by_index.get(&((set * per_set + p) as i64)).copied())
                .collect();
            (entry.flat_index, parents)
        })
        .collect();
    let mut parent_ids: Vec<i64> = placed.iter().flat_map(|(_, p)| p.clone()).collect();
    parent_ids.sort_unstable();
    parent_ids.dedup();
    let optima = store.converged_optima(&parent_ids).await?;
    let mut written = 0;
    for (c, (flat_index, parent_ids)) in releasing.into_iter().zip(placed) {
        let spec = sweep.problem(c.condition_index);
        let parents: Vec<ParentOptima> = parent_ids
            .iter()
            .map(|id| {
                let converged: Vec<_> = optima
                    .get(id)
                    .map(|found| found.iter().map(|o| (o.variables, o.power_w)).collect())
                    .unwrap_or_default();
                ParentOptima::of_converged(&converged, &spec)
            })
            .collect();
        let points = match starts(design, &spec, flat_index, &parents) {
            ContinuationStarts::Seeded { points, .. } => points,
            ContinuationStarts::PresumedInfeasible(points) => points,
            // A finer level always has parents; none would take the full design.
            ContinuationStarts::Full => (0..spec.start_count())
                .map(|i| spec.start_point(i))
                .collect(),
        };
        let jobs: Vec<ContinuationJob> = points
            .into_iter()
            .enumerate()
            .map(|(i, point)| ContinuationJob {
                start_index: i,
                start: JobStart::At(point),
                claim_rank: i as i64,
                solver: Some(seeded_settings(&sweep.definition.solver)),
            })
            .collect();
        if store
            .advance_condition(c.id, Stage::Awaiting, Stage::Seeded, &jobs)
            .await?
        {
            written += jobs.len();
        }
    }
    Ok(written)
}
