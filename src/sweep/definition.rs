//! Sweep definition files (`sweeps/*.toml`): a grid of flight conditions and the options of
//! every optimisation in it. Everything is validated before anything is run or written; every
//! error names the file, the key (and its line) and what is allowed.

use crate::optimise::variables::paper_five;
use crate::optimise::{ProblemSpec, SolverSettings};
use crate::sweep::continuation::ConditionLattice;
use crate::sweep::parameters::{ParameterSet, Variant};
use crate::sweep::plan::{ConditionSource, ExpansionPlan, PlannedCondition, StartSet};
use std::sync::Arc;
use wingbeat_physics::limits::Invalid;
use wingbeat_physics::{Bird, FlightCondition, ModelSettings, Polar};

/// How a grid's parameter axes combine (speed and climb always form a product with them).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Vary {
    /// Every combination of every axis.
    #[default]
    Product,
    /// The defaults, then each axis's values with every other parameter at its default.
    OneAtATime,
}

/// One condition of a sweep: speed, climb, and the parameter values that differ from the sweep's
/// own bird, model and problem.
#[derive(Debug, Clone, PartialEq)]
pub struct GridPoint {
    /// Flight speed, m/s.
    pub speed_mps: f64,
    /// Climb angle, degrees.
    pub climb_deg: f64,
    /// Parameter values (empty: the sweep's own).
    pub parameters: ParameterSet,
    /// The grid's other climb angles that name this same condition: at 0 m/s the climb angle
    /// means nothing (the wind axes are the hover's), so the grid's climbs there are one
    /// hover, stored at climb 0.
    pub alias_climbs_deg: Vec<f64>,
}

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
    /// Parameter axes besides speed and climb (`bird.body_drag_coefficient`, …), by name.
    pub parameters: Vec<(String, Vec<f64>)>,
    /// How the parameter axes combine.
    pub vary: Vary,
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
    /// What reading the file changed and the user should hear (a value given twice on an
    /// axis, kept once); not part of the definition.
    pub notes: Vec<String>,
}

impl SweepDefinition {
    /// How many parameter sets the grid has (one, the empty set, without parameter axes),
    /// counted without building them; saturating.
    pub fn parameter_set_count(&self) -> u64 {
        match self.vary {
            Vary::Product => self
                .parameters
                .iter()
                .fold(1u64, |n, (_, values)| n.saturating_mul(values.len() as u64)),
            Vary::OneAtATime => self
                .parameters
                .iter()
                .fold(1u64, |n, (_, values)| n.saturating_add(values.len() as u64)),
        }
    }

    /// Parameter set `index` of the grid, in order: the last axis fastest (`product`), or
    /// the defaults, then each axis's values in turn (`one_at_a_time`).
    pub fn parameter_set(&self, index: usize) -> ParameterSet {
        match self.vary {
            Vary::Product => {
                let mut rest = index;
                let mut set = vec![(String::new(), 0.0); self.parameters.len()];
                for (k, (name, values)) in self.parameters.iter().enumerate().rev() {
                    set[k] = (name.clone(), values[rest % values.len()]);
                    rest /= values.len();
                }
                ParameterSet(set)
            }
            Vary::OneAtATime => {
                let mut rest = index;
                if rest == 0 {
                    return ParameterSet::default();
                }
                rest -= 1;
                for (name, values) in &self.parameters {
                    if rest < values.len() {
                        return ParameterSet(vec![(name.clone(), values[rest])]);
                    }
                    rest -= values.len();
                }
                ParameterSet::default()
            }
        }
    }

    /// The parameter sets of the grid, in order: one empty set without parameter axes.
    pub fn parameter_sets(&self) -> Vec<ParameterSet> {
        (0..self.parameter_set_count() as usize)
            .map(|i| self.parameter_set(i))
            .collect()
    }

    /// Conditions of one parameter set: each speed's climb angles, and one hover at 0 m/s.
    fn conditions_per_set(&self) -> u64 {
        self.speeds_mps
            .iter()
            .map(|&v| {
                if v == 0.0 {
                    1
                } else {
                    self.climbs_deg.len() as u64
                }
            })
            .sum()
    }

    /// How many conditions the grid has, counted without building them; saturating.
    pub fn condition_count(&self) -> u64 {
        self.parameter_set_count()
            .saturating_mul(self.conditions_per_set())
    }

    /// Number of jobs the expansion writes: conditions times starts (in a continuation sweep,
    /// the coarse lattice's conditions: the finer levels' jobs are made as they are reached);
    /// saturating.
    pub fn job_count(&self) -> u64 {
        let conditions = match self.condition_lattice() {
            Some(lattice) => self
                .parameter_set_count()
                .saturating_mul(lattice.coarse_count() as u64),
            None => self.condition_count(),
        };
        conditions.saturating_mul(self.problem.start_count() as u64)
    }

    /// The continuation's lattice of one parameter set's conditions, in a continuation sweep.
    pub fn condition_lattice(&self) -> Option<ConditionLattice> {
        let design = self.problem.continuation?;
        Some(ConditionLattice::new(
            &self.speeds_mps,
            self.climbs_deg.len(),
            design.stride,
        ))
    }

    /// Every condition, parameter sets outer, then speed, then climb. At 0 m/s the grid's
    /// climb angles are one hover condition at climb 0 ([`GridPoint::alias_climbs_deg`]).
    /// Built whole: for a large grid, [`SweepDefinition::plan`] makes them one at a time.
    pub fn grid_points(&self) -> Vec<GridPoint> {
        let grid = Grid::of(self);
        (0..grid.count).map(|i| grid.point(self, i)).collect()
    }

    /// The flight conditions, in the order of [`SweepDefinition::grid_points`].
    pub fn conditions(&self) -> Vec<FlightCondition> {
        self.grid_points()
            .into_iter()
            .map(|p| FlightCondition::new(p.speed_mps, p.climb_deg))
            .collect()
    }

    /// The sweep's own bird, model and problem, with `parameters` applied and validated.
    pub fn variant(&self, parameters: &ParameterSet) -> Result<Variant, Invalid> {
        Variant {
            bird: self.bird.clone(),
            model: self.model.clone(),
            problem: self.problem.clone(),
        }
        .with(parameters)
    }

    /// What the store needs to expand the sweep: its name, canonical JSON and its conditions
    /// (as written in the file, so that SQL can match them), made one at a time, with the
    /// start points once per distinct problem.
    pub fn plan(&self) -> ExpansionPlan {
        let grid = Grid::of(self);
        ExpansionPlan::new(
            self.name.clone(),
            self.canonical_json(),
            Arc::new(PlanSource {
                definition: self.clone(),
                lattice: self.condition_lattice(),
                grid,
            }),
        )
    }

    /// The problem of parameter set `set` (the sweep's own, with the set's values applied).
    pub fn set_problem(&self, set: usize) -> ProblemSpec {
        // Validated when the file was read; a stored definition is trusted.
        self.variant(&self.parameter_set(set))
            .map(|v| v.problem)
            .unwrap_or_else(|_| self.problem.clone())
    }

    /// The model of the sweep's own bird and settings (without parameter values).
    pub fn build_model(&self) -> wingbeat_physics::Model {
        wingbeat_physics::Model::new(self.bird.clone(), self.polar.clone(), self.model.clone())
    }

    /// The model of one variant of the sweep.
    pub fn build_variant_model(&self, variant: &Variant) -> wingbeat_physics::Model {
        wingbeat_physics::Model::new(
            variant.bird.clone(),
            self.polar.clone(),
            variant.model.clone(),
        )
    }

    /// The model a stored condition of this sweep was solved with, from its parameter values
    /// (empty for the sweep's own).
    pub fn model_for_parameters(
        &self,
        parameters: &ParameterSet,
    ) -> Result<wingbeat_physics::Model, super::Unreadable> {
        let variant = self
            .variant(parameters)
            .map_err(|e| super::Unreadable::Parameters {
                sweep: self.name.clone(),
                parameters: parameters.to_string(),
                detail: e.to_string(),
            })?;
        Ok(self.build_variant_model(&variant))
    }
}

/// The grid of one parameter set, indexable: where each speed's conditions begin.
#[derive(Debug, Clone)]
struct Grid {
    /// `offsets[k]`: the first condition of speed `k` within a parameter set.
    offsets: Vec<usize>,
    per_set: usize,
    count: usize,
    /// Whether the problem (so the start points) varies with the parameters: a bound axis.
    problem_varies: bool,
}

impl Grid {
    fn of(definition: &SweepDefinition) -> Self {
        let mut offsets = Vec::with_capacity(definition.speeds_mps.len());
        let mut at = 0usize;
        for &v in &definition.speeds_mps {
            offsets.push(at);
            at += if v == 0.0 {
                1
            } else {
                definition.climbs_deg.len()
            };
        }
        Self {
            offsets,
            per_set: at,
            count: definition.condition_count() as usize,
            problem_varies: definition
                .parameters
                .iter()
                .any(|(name, _)| name.starts_with("problem.")),
        }
    }

    /// Condition `index`.
    fn point(&self, definition: &SweepDefinition, index: usize) -> GridPoint {
        let (set, within) = (index / self.per_set, index % self.per_set);
        let speed = self.offsets.partition_point(|&o| o <= within) - 1;
        let speed_mps = definition.speeds_mps[speed];
        let parameters = definition.parameter_set(set);
        if speed_mps == 0.0 {
            return GridPoint {
                speed_mps,
                climb_deg: 0.0,
                parameters,
                alias_climbs_deg: definition
                    .climbs_deg
                    .iter()
                    .copied()
                    .filter(|&c| c != 0.0)
                    .collect(),
            };
        }
        GridPoint {
            speed_mps,
            climb_deg: definition.climbs_deg[within - self.offsets[speed]],
            parameters,
            alias_climbs_deg: Vec::new(),
        }
    }

    /// The start set of condition `index`: one per parameter set where the problem varies
    /// with them, else one for all.
    fn start_set_of(&self, index: usize) -> usize {
        if self.problem_varies {
            index / self.per_set
        } else {
            0
        }
    }
}

/// A definition's conditions, made by index for the store.
struct PlanSource {
    definition: SweepDefinition,
    grid: Grid,
    /// A continuation sweep's lattice of one parameter set.
    lattice: Option<ConditionLattice>,
}

impl ConditionSource for PlanSource {
    fn condition_count(&self) -> usize {
        self.grid.count
    }

    fn condition(&self, index: usize) -> PlannedCondition {
        let point = self.grid.point(&self.definition, index);
        PlannedCondition {
            speed_mps: point.speed_mps,
            climb_deg: point.climb_deg,
            parameters: point.parameters,
            start_set: self.grid.start_set_of(index),
            alias_climbs_deg: point.alias_climbs_deg,
            continuation_level: self
                .lattice
                .as_ref()
                .map(|l| l.entry(index % self.grid.per_set).level),
        }
    }

    fn start_set(&self, id: usize) -> StartSet {
        let problem = if self.grid.problem_varies {
            self.definition.set_problem(id)
        } else {
            self.definition.problem.clone()
        };
        StartSet::new(
            (0..problem.start_count())
                .map(|i| paper_five(problem.start_point(i)))
                .collect(),
        )
    }

    fn job_count(&self) -> usize {
        self.definition.job_count() as usize
    }

    fn merged_points(&self) -> (usize, usize) {
        let hovers = self
            .definition
            .speeds_mps
            .iter()
            .filter(|&&v| v == 0.0)
            .count()
            * self.definition.parameter_set_count() as usize;
        let aliases = self
            .definition
            .climbs_deg
            .iter()
            .filter(|&&c| c != 0.0)
            .count();
        (hovers * aliases, hovers)
    }
}
