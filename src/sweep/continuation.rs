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
use crate::optimise::{multistart::NEAR_GLOBAL_FRACTION, variables::SobolStarts};
use wingbeat_physics::VARIABLE_COUNT;
use wingbeat_physics::limits::{Invalid, Limit};

/// Two optima of neighbouring conditions are of one branch when every free variable is within
/// this fraction of its bounds' width (a neighbour's optimum moves with the condition, so the
/// test is far looser than `same_point`'s 1e-3 within one condition).
pub const BRANCH_TOLERANCE: f64 = 0.05;

/// The coarsest stride's allowed range (a power of two).
pub const STRIDE_LIMIT: Limit = Limit::whole(1.0, 1024.0);
/// The seeds' allowed range.
pub const SEEDS_LIMIT: Limit = Limit::whole(1.0, 64.0);
/// The space-filling starts' allowed range.
pub const SPACE_FILLING_LIMIT: Limit = Limit::whole(0.0, 1024.0);

/// The continuation design's settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContinuationDesign {
    /// The coarse lattice's stride `k` along every axis (a power of two).
    pub stride: usize,
    /// At most this many distinct optima of the parents as starts.
    pub seeds: usize,
    /// This many space-filling (Sobol) starts besides.
    pub space_filling: usize,
    /// At a mode switch, this many space-filling starts in place of `space_filling`.
    pub switch_space_filling: usize,
}

impl Default for ContinuationDesign {
    fn default() -> Self {
        Self {
            stride: 8,
            seeds: 4,
            space_filling: 4,
            switch_space_filling: 32,
        }
    }
}

impl ContinuationDesign {
    /// Checks each setting; the message names the key and the allowed range.
    pub fn validate(&self) -> Result<(), Invalid> {
        STRIDE_LIMIT.check("continuation_stride", self.stride as f64)?;
        if !self.stride.is_power_of_two() {
            return Err(Invalid::new(
                "continuation_stride",
                format!("{} is not a power of two (1, 2, 4, 8, ...)", self.stride),
            ));
        }
        SEEDS_LIMIT.check("continuation_seeds", self.seeds as f64)?;
        SPACE_FILLING_LIMIT.check("continuation_space_filling", self.space_filling as f64)?;
        SPACE_FILLING_LIMIT.check(
            "continuation_switch_space_filling",
            self.switch_space_filling as f64,
        )?;
        Ok(())
    }
}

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

/// A solved parent's converged optima, lowest power first (the first is its global); empty
/// where no start converged.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ParentOptima {
    /// Each distinct optimum: its variables (user units, in the order of [`crate::optimise::Variable::EVERY`])
    /// and its power, W.
    pub optima: Vec<([f64; VARIABLE_COUNT], f64)>,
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
    fn settings_out_of_range_are_refused_by_key() {
        let bad = ContinuationDesign {
            stride: 6,
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().key, "continuation_stride");
        let bad = ContinuationDesign {
            seeds: 0,
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().key, "continuation_seeds");
        assert!(ContinuationDesign::default().validate().is_ok());
    }
}
