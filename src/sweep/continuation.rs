//! The continuation start design: a grid of conditions solved from coarse to fine, each finer
//! condition started from the optima of the coarser conditions around it (docs/optimiser.md,
//! "Continuation").
//!
//! - **Levels.** Along each axis of `n` points, the lattice of stride `s` is every `s`-th point
//!   and the last one. Level 0 is the lattice of stride `k` on every axis; level `l` adds the
//!   points of stride `k/2^l`, down to stride 1 (`k` is a power of two, so each lattice holds
//!   the coarser ones). A point's level is the first whose lattice holds it on every axis.
//! - **Parents.** A point of level `l > 0` takes as parents the corners of the level-`l-1`
//!   cell around it: along an axis where the coarser lattice holds its index, that index; else
//!   the coarser points either side. Parents are of lower levels, so a condition's starts are
//!   a function of results stored before its level began, whatever the order of solving.
//! - **Starts.** Level 0 takes the full design. A finer condition takes the distinct optima of
//!   its parents (each parent's near-global optima, the global first; optima of one branch
//!   counted once), up to `seeds`, and `space_filling` points of a Sobol design scrambled by
//!   the condition's place in the grid. At a **mode switch**, where the parents' global optima
//!   are of different branches or some parents are feasible and others are not, it takes every
//!   parent's distinct near-global optima and `switch_space_filling` space-filling points. Where no parent
//!   converged, the condition is presumed infeasible and takes only the space-filling points.

use crate::optimise::ProblemSpec;
pub use crate::optimise::variables::ContinuationDesign;
use crate::optimise::{multistart::NEAR_GLOBAL_FRACTION, variables::SobolStarts};
use wingbeat_physics::VARIABLE_COUNT;

/// Two optima of neighbouring conditions are of one branch when every free variable is within
/// this fraction of its bounds' width (a neighbour's optimum moves with the condition, so the
/// test is far looser than `same_point`'s 1e-3 within one condition).
pub const BRANCH_TOLERANCE: f64 = 0.05;

/// A grid's points in levels, coarse to fine.
#[derive(Debug, Clone)]
pub struct Lattice {
    lengths: Vec<usize>,
    stride: usize,
}

impl Lattice {
    /// A grid with `lengths[a]` points along axis `a` (the last axis fastest in a point's flat
    /// index) and coarsest stride `stride` (a power of two).
    pub fn new(lengths: Vec<usize>, stride: usize) -> Self {
        assert!(stride.is_power_of_two(), "the stride is a power of two");
        Self { lengths, stride }
    }

    /// How many levels: `log2(k) + 1`.
    pub fn level_count(&self) -> usize {
        self.stride.trailing_zeros() as usize + 1
    }

    /// The number of grid points.
    pub fn len(&self) -> usize {
        self.lengths.iter().product()
    }

    /// Whether the grid has no points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The flat index of a point.
    pub fn index(&self, point: &[usize]) -> usize {
        point
            .iter()
            .zip(&self.lengths)
            .fold(0, |flat, (&i, &n)| flat * n + i)
    }

    /// The point of a flat index.
    pub fn point(&self, mut index: usize) -> Vec<usize> {
        let mut point = vec![0; self.lengths.len()];
        for (a, &n) in self.lengths.iter().enumerate().rev() {
            point[a] = index % n;
            index /= n;
        }
        point
    }

    /// The stride of level `level`.
    fn stride_of(&self, level: usize) -> usize {
        self.stride >> level
    }

    /// Whether the lattice of stride `stride` on an axis of `n` points holds index `i`.
    fn holds(stride: usize, n: usize, i: usize) -> bool {
        i.is_multiple_of(stride) || i + 1 == n
    }

    /// A point's level.
    pub fn level(&self, point: &[usize]) -> usize {
        (0..self.level_count())
            .find(|&l| {
                point
                    .iter()
                    .zip(&self.lengths)
                    .all(|(&i, &n)| Self::holds(self.stride_of(l), n, i))
            })
            .expect("stride 1 holds every point")
    }

    /// The flat indices of every level's points, coarse first, each level in grid order.
    pub fn levels(&self) -> Vec<Vec<usize>> {
        let mut levels = vec![Vec::new(); self.level_count()];
        for index in 0..self.len() {
            levels[self.level(&self.point(index))].push(index);
        }
        levels
    }

    /// The flat indices of a point's parents (none at level 0), in grid order.
    pub fn parents(&self, point: &[usize]) -> Vec<usize> {
        let level = self.level(point);
        if level == 0 {
            return Vec::new();
        }
        let coarser = self.stride_of(level - 1);
        let choices: Vec<Vec<usize>> = point
            .iter()
            .zip(&self.lengths)
            .map(|(&i, &n)| {
                if Self::holds(coarser, n, i) {
                    vec![i]
                } else {
                    let below = i / coarser * coarser;
                    vec![below, (below + coarser).min(n - 1)]
                }
            })
            .collect();
        let mut parents = vec![Vec::new()];
        for options in &choices {
            parents = parents
                .into_iter()
                .flat_map(|p: Vec<usize>| {
                    options.iter().map(move |&i| {
                        let mut q = p.clone();
                        q.push(i);
                        q
                    })
                })
                .collect();
        }
        parents.iter().map(|p| self.index(p)).collect()
    }
}

/// Where each condition of one parameter set of a sweep's grid (speeds outer, climbs inner,
/// one hover at 0 m/s) stands in the continuation: its level, its place in the speed by climb
/// lattice and its parents, as condition indices within the set.
#[derive(Debug, Clone)]
pub struct ConditionLattice {
    entries: Vec<LatticeEntry>,
}

/// One condition's place in a [`ConditionLattice`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LatticeEntry {
    /// Its level (0 the coarsest, solved with the full design).
    pub level: usize,
    /// Its point's flat index in the speed by climb lattice (which scrambles its
    /// space-filling starts).
    pub flat_index: usize,
    /// Its parents' condition indices within the parameter set (empty at level 0; the hover
    /// may appear more than once, as each of its grid points).
    pub parents: Vec<usize>,
}

impl ConditionLattice {
    /// The lattice of a grid of `speeds_mps` by `climb_count` climbs, coarsest stride
    /// `stride`. The hover, every climb of 0 m/s, is one condition: it takes the first of its
    /// grid points in level order (so its lowest level).
    pub fn new(speeds_mps: &[f64], climb_count: usize, stride: usize) -> Self {
        let lattice = Lattice::new(vec![speeds_mps.len(), climb_count], stride);
        let mut offsets = Vec::with_capacity(speeds_mps.len());
        let mut count = 0;
        for &v in speeds_mps {
            offsets.push(count);
            count += if v == 0.0 { 1 } else { climb_count };
        }
        let condition_of = |flat: usize| {
            let point = lattice.point(flat);
            offsets[point[0]]
                + if speeds_mps[point[0]] == 0.0 {
                    0
                } else {
                    point[1]
                }
        };
        let mut entries: Vec<Option<LatticeEntry>> = vec![None; count];
        for (level, indices) in lattice.levels().into_iter().enumerate() {
            for flat_index in indices {
                let condition = condition_of(flat_index);
                if entries[condition].is_some() {
                    continue; // another climb angle of the hover
                }
                let parents = lattice
                    .parents(&lattice.point(flat_index))
                    .into_iter()
                    .map(condition_of)
                    .collect();
                entries[condition] = Some(LatticeEntry {
                    level,
                    flat_index,
                    parents,
                });
            }
        }
        Self {
            entries: entries
                .into_iter()
                .map(|e| e.expect("every condition has a grid point"))
                .collect(),
        }
    }

    /// Condition `index`'s place (an index within the parameter set).
    pub fn entry(&self, index: usize) -> &LatticeEntry {
        &self.entries[index]
    }

    /// Conditions per parameter set.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether the grid has no conditions.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Conditions of level 0 per parameter set.
    pub fn coarse_count(&self) -> usize {
        self.entries.iter().filter(|e| e.level == 0).count()
    }
}

/// A solved parent's converged optima, lowest power first (the first is its global); empty
/// where no start converged.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ParentOptima {
    /// Each distinct optimum: its variables (user units, in the order of [`crate::optimise::Variable::EVERY`])
    /// and its power, W.
    pub optima: Vec<([f64; VARIABLE_COUNT], f64)>,
}

impl ParentOptima {
    /// A solved condition's distinct optima from its converged runs, each `(variables,
    /// power)` in start order: lowest power first (the earlier start first on a tie), one per
    /// optimum by the rule that groups a condition's runs ([`crate::optimise::same_point`]),
    /// each represented by its lowest-power run.
    pub fn of_converged(converged: &[([f64; VARIABLE_COUNT], f64)], spec: &ProblemSpec) -> Self {
        let mut order: Vec<usize> = (0..converged.len()).collect();
        order.sort_by(|&a, &b| converged[a].1.total_cmp(&converged[b].1).then(a.cmp(&b)));
        let mut optima: Vec<([f64; VARIABLE_COUNT], f64)> = Vec::new();
        for i in order {
            let (variables, power_w) = converged[i];
            if !optima
                .iter()
                .any(|(v, p)| crate::optimise::same_point((v, *p), (&variables, power_w), spec))
            {
                optima.push((variables, power_w));
            }
        }
        Self { optima }
    }
}

/// What a condition of a continuation sweep starts from.
#[derive(Debug, Clone, PartialEq)]
pub enum ContinuationStarts {
    /// The full design: the condition is on the coarsest lattice.
    Full,
    /// Seeded: these start points (user units), the parents' optima first.
    Seeded {
        /// Every start point.
        points: Vec<[f64; VARIABLE_COUNT]>,
        /// How many of them are the parents' optima (the rest are space-filling).
        seeds: usize,
        /// The mode switch the parents show, if any (then the seeds are every parent's
        /// distinct near-global optima, and the space-filling points `switch_space_filling`).
        switch: Option<Switch>,
    },
    /// No parent converged: only the space-filling points.
    PresumedInfeasible(Vec<[f64; VARIABLE_COUNT]>),
}

/// A mode switch among a condition's parents.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Switch {
    /// Their global optima are of different branches.
    BranchesDisagree,
    /// Some parents converged and others did not.
    FeasibilityDisagrees,
}

impl Switch {
    /// The name printed.
    pub fn name(self) -> &'static str {
        match self {
            Self::BranchesDisagree => "branches disagree",
            Self::FeasibilityDisagrees => "feasibility disagrees",
        }
    }
}

/// A seeded (or probe) start's solver settings: `settings`, restarted at most once (a seeded
/// start that fails costs little; the full design's starts keep their restarts).
pub fn seeded_settings(
    settings: &crate::optimise::SolverSettings,
) -> crate::optimise::SolverSettings {
    crate::optimise::SolverSettings {
        restarts: settings.restarts.min(1),
        ..*settings
    }
}

/// Whether two optima are of one branch ([`BRANCH_TOLERANCE`]).
pub fn same_branch(
    a: &[f64; VARIABLE_COUNT],
    b: &[f64; VARIABLE_COUNT],
    spec: &ProblemSpec,
) -> bool {
    spec.free_variables().iter().all(|v| {
        let i = v.index();
        let width = (spec.upper[i] - spec.lower[i]).max(1e-12);
        (a[i] - b[i]).abs() <= BRANCH_TOLERANCE * width
    })
}

/// The starts of the condition at flat index `index` of the grid, from its parents' optima
/// (empty for level 0). Deterministic: a function of its arguments alone.
pub fn starts(
    design: &ContinuationDesign,
    spec: &ProblemSpec,
    index: usize,
    parents: &[ParentOptima],
) -> ContinuationStarts {
    if parents.is_empty() {
        return ContinuationStarts::Full;
    }
    let feasible: Vec<&ParentOptima> = parents.iter().filter(|p| !p.optima.is_empty()).collect();
    if feasible.is_empty() {
        return ContinuationStarts::PresumedInfeasible(space_filling(
            design.space_filling,
            spec,
            index,
        ));
    }
    let first_global = &feasible[0].optima[0].0;
    let switch = if feasible.len() < parents.len() {
        Some(Switch::FeasibilityDisagrees)
    } else if feasible
        .iter()
        .any(|p| !same_branch(&p.optima[0].0, first_global, spec))
    {
        Some(Switch::BranchesDisagree)
    } else {
        None
    };
    let (most_seeds, space_filling_count) = match switch {
        None => (design.seeds, design.space_filling),
        Some(_) => (usize::MAX, design.switch_space_filling),
    };
    // Each parent's near-global optima, by rank within their condition (every parent's global,
    // then every second-best, ...), one per branch.
    let mut seeds: Vec<[f64; VARIABLE_COUNT]> = Vec::new();
    let deepest = feasible.iter().map(|p| p.optima.len()).max().unwrap_or(0);
    'ranks: for rank in 0..deepest {
        for parent in &feasible {
            let global_w = parent.optima[0].1;
            let Some(&(variables, power_w)) = parent.optima.get(rank) else {
                continue;
            };
            if power_w > global_w * (1.0 + NEAR_GLOBAL_FRACTION) {
                continue;
            }
            if !seeds.iter().any(|s| same_branch(s, &variables, spec)) {
                seeds.push(variables);
                if seeds.len() == most_seeds {
                    break 'ranks;
                }
            }
        }
    }
    let count = seeds.len();
    seeds.extend(space_filling(space_filling_count, spec, index));
    ContinuationStarts::Seeded {
        points: seeds,
        seeds: count,
        switch,
    }
}

/// The condition's space-filling starts: the first points of a Sobol design scrambled by its
/// flat index (so that neighbours do not share their points).
fn space_filling(count: usize, spec: &ProblemSpec, index: usize) -> Vec<[f64; VARIABLE_COUNT]> {
    let sobol = ProblemSpec {
        sobol: Some(SobolStarts {
            count,
            seed: scramble_seed(index),
        }),
        ..spec.clone()
    };
    (0..count).map(|i| sobol.start_point(i)).collect()
}

/// A condition's scramble seed from its flat index (so that neighbouring indices give
/// unrelated seeds).
fn scramble_seed(index: usize) -> u32 {
    crate::optimise::multistart::splitmix64(index as u64) as u32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimise::Variable;

    #[test]
    fn levels_nest_and_cover_the_grid_once() {
        let lattice = Lattice::new(vec![16, 7], 4);
        let levels = lattice.levels();
        assert_eq!(levels.len(), 3);
        let total: usize = levels.iter().map(Vec::len).sum();
        assert_eq!(total, 16 * 7);
        // Level 0: speeds 0, 4, 8, 12, 15 by climbs 0, 4, 6.
        assert_eq!(levels[0].len(), 5 * 3);
        for (l, points) in levels.iter().enumerate() {
            for &p in points {
                for parent in lattice.parents(&lattice.point(p)) {
                    assert!(lattice.level(&lattice.point(parent)) < l, "{p} {parent}");
                }
            }
        }
    }

    #[test]
    fn parents_are_the_corners_of_the_coarser_cell() {
        let lattice = Lattice::new(vec![16, 7], 4);
        // (2, 2): level 1, between speeds 0 and 4 and climbs 0 and 4.
        let parents: Vec<Vec<usize>> = lattice
            .parents(&[2, 2])
            .iter()
            .map(|&i| lattice.point(i))
            .collect();
        assert_eq!(
            parents,
            vec![vec![0, 0], vec![0, 4], vec![4, 0], vec![4, 4]]
        );
        // (1, 4): level 2, on the coarser climb lattice.
        let parents: Vec<Vec<usize>> = lattice
            .parents(&[1, 4])
            .iter()
            .map(|&i| lattice.point(i))
            .collect();
        assert_eq!(parents, vec![vec![0, 4], vec![2, 4]]);
        // (14, 5): the last index is on every lattice.
        let parents: Vec<Vec<usize>> = lattice
            .parents(&[14, 5])
            .iter()
            .map(|&i| lattice.point(i))
            .collect();
        assert_eq!(parents, vec![vec![14, 4], vec![14, 6]]);
        assert!(lattice.parents(&[15, 6]).is_empty());
    }

    fn optimum(frequency_hz: f64, power_w: f64) -> ([f64; VARIABLE_COUNT], f64) {
        let mut point = ProblemSpec::default().start_point(0);
        point[Variable::Frequency.index()] = frequency_hz;
        (point, power_w)
    }

    #[test]
    fn seeds_are_the_parents_distinct_near_global_optima_then_space_filling_points() {
        let spec = ProblemSpec::default();
        let design = ContinuationDesign::default();
        let a = ParentOptima {
            optima: vec![optimum(5.0, 10.0), optimum(8.0, 10.4), optimum(3.0, 20.0)],
        };
        let b = ParentOptima {
            optima: vec![optimum(5.1, 11.0)],
        };
        let ContinuationStarts::Seeded { points, seeds, .. } =
            starts(&design, &spec, 7, &[a.clone(), b])
        else {
            panic!("seeded")
        };
        // 5 Hz and 5.1 Hz are one branch; 3 Hz is not near-global.
        assert_eq!(seeds, 2);
        assert_eq!(points.len(), 2 + design.space_filling);
        assert_eq!(points[0][0], 5.0);
        assert_eq!(points[1][0], 8.0);
        // Deterministic, and another condition's space-filling points differ.
        assert_eq!(
            starts(&design, &spec, 7, std::slice::from_ref(&a)),
            starts(&design, &spec, 7, std::slice::from_ref(&a))
        );
        let ContinuationStarts::Seeded { points: other, .. } =
            starts(&design, &spec, 8, std::slice::from_ref(&a))
        else {
            panic!("seeded")
        };
        assert_ne!(other[2], points[2]);
    }

    #[test]
    fn mode_switches_and_infeasible_parents_are_recognised() {
        let spec = ProblemSpec::default();
        let design = ContinuationDesign::default();
        let low = ParentOptima {
            optima: vec![optimum(3.0, 10.0), optimum(6.0, 10.2)],
        };
        let high = ParentOptima {
            optima: vec![optimum(9.0, 10.0)],
        };
        let none = ParentOptima::default();
        let switch = |parents: &[ParentOptima]| match starts(&design, &spec, 1, parents) {
            ContinuationStarts::Seeded {
                points,
                seeds,
                switch,
            } => (switch, seeds, points.len() - seeds),
            other => panic!("{other:?}"),
        };
        // Every parent's distinct near-global optimum, and twice the space-filling points.
        assert_eq!(
            switch(&[low.clone(), high]),
            (
                Some(Switch::BranchesDisagree),
                3,
                design.switch_space_filling
            )
        );
        assert_eq!(
            switch(&[low.clone(), none.clone()]),
            (
                Some(Switch::FeasibilityDisagrees),
                2,
                design.switch_space_filling
            )
        );
        assert_eq!(switch(&[low]), (None, 2, design.space_filling));
        assert!(matches!(
            starts(&design, &spec, 1, &[none.clone(), none]),
            ContinuationStarts::PresumedInfeasible(points) if points.len() == design.space_filling
        ));
        assert_eq!(starts(&design, &spec, 1, &[]), ContinuationStarts::Full);
    }

    #[test]
    fn the_hover_is_one_condition_at_its_lowest_level_and_a_parent_of_its_neighbours() {
        // Speeds 0, 5, 10 by climbs -30, 0, 30: the hover is condition 0, then 3 per speed.
        let lattice = ConditionLattice::new(&[0.0, 5.0, 10.0], 3, 2);
        assert_eq!(lattice.len(), 7);
        assert_eq!(lattice.entry(0).level, 0);
        assert_eq!(lattice.coarse_count(), 3); // the hover and 10 m/s at -30 and 30
        // 5 m/s at 0 deg: the corners (0, -30), (0, 30), (10, -30), (10, 30); the hover twice.
        let middle = lattice.entry(2);
        assert_eq!((middle.level, middle.flat_index), (1, 4));
        assert_eq!(middle.parents, vec![0, 0, 4, 6]);
    }
}
