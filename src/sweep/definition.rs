//! Sweep definition files (`sweeps/*.toml`): a grid of flight conditions and the options of
//! every optimisation in it. Everything is validated before anything is run or written; every
//! error names the file, the key (and its line) and what is allowed.

use crate::input::InputError;
use crate::optimise::variables::paper_five;
use crate::optimise::{ProblemSpec, SolverSettings};
use crate::physics::limits::Invalid;
use crate::physics::{Bird, FlightCondition, ModelSettings, Polar};
use crate::sweep::parameters::{ParameterSet, Variant};
use crate::sweep::plan::{ExpansionPlan, PlannedCondition, StartSet};
use std::path::Path;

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
}

impl SweepDefinition {
    /// The parameter sets of the grid, in order: one empty set without parameter axes.
    pub fn parameter_sets(&self) -> Vec<ParameterSet> {
        let sets = match self.vary {
            Vary::Product => {
                let mut sets: Vec<Vec<(String, f64)>> = vec![Vec::new()];
                for (name, values) in &self.parameters {
                    sets = sets
                        .into_iter()
                        .flat_map(|set| {
                            values.iter().map(move |&x| {
                                let mut next = set.clone();
                                next.push((name.clone(), x));
                                next
                            })
                        })
                        .collect();
                }
                sets
            }
            Vary::OneAtATime => std::iter::once(Vec::new())
                .chain(self.parameters.iter().flat_map(|(name, values)| {
                    values.iter().map(move |&x| vec![(name.clone(), x)])
                }))
                .collect(),
        };
        sets.into_iter().map(ParameterSet).collect()
    }

    /// Every condition, parameter sets outer, then speed, then climb. At 0 m/s the grid's
    /// climb angles are one hover condition at climb 0 ([`GridPoint::alias_climbs_deg`]).
    pub fn grid_points(&self) -> Vec<GridPoint> {
        let mut points = Vec::new();
        for parameters in self.parameter_sets() {
            for &speed_mps in &self.speeds_mps {
                if speed_mps == 0.0 {
                    points.push(GridPoint {
                        speed_mps,
                        climb_deg: 0.0,
                        parameters: parameters.clone(),
                        alias_climbs_deg: self
                            .climbs_deg
                            .iter()
                            .copied()
                            .filter(|&c| c != 0.0)
                            .collect(),
                    });
                    continue;
                }
                for &climb_deg in &self.climbs_deg {
                    points.push(GridPoint {
                        speed_mps,
                        climb_deg,
                        parameters: parameters.clone(),
                        alias_climbs_deg: Vec::new(),
                    });
                }
            }
        }
        points
    }

    /// The flight conditions, in the order of [`SweepDefinition::grid_points`].
    pub fn conditions(&self) -> Vec<FlightCondition> {
        self.grid_points()
            .into_iter()
            .map(|p| FlightCondition::new(p.speed_mps, p.climb_deg))
            .collect()
    }

    /// Number of jobs: conditions times starts.
    pub fn job_count(&self) -> usize {
        self.conditions().len() * self.problem.start_count()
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

    /// What the store needs to expand the sweep: its name, canonical JSON, conditions (as
    /// written in the file, so that SQL can match them) and, once per distinct problem, the
    /// start points.
    pub fn plan(&self) -> ExpansionPlan {
        let mut problems: Vec<ProblemSpec> = Vec::new();
        let mut start_sets: Vec<StartSet> = Vec::new();
        let mut conditions = Vec::new();
        let mut last: Option<(ParameterSet, usize)> = None;
        for point in self.grid_points() {
            let start_set = match &last {
                Some((parameters, set)) if *parameters == point.parameters => *set,
                _ => {
                    // Validated when the file was read; a stored definition is trusted.
                    let problem = self
                        .variant(&point.parameters)
                        .map(|v| v.problem)
                        .unwrap_or_else(|_| self.problem.clone());
                    let set = match problems.iter().position(|p| *p == problem) {
                        Some(set) => set,
                        None => {
                            start_sets.push(StartSet::new(
                                (0..problem.start_count())
                                    .map(|i| paper_five(problem.start_point(i)))
                                    .collect(),
                            ));
                            problems.push(problem);
                            problems.len() - 1
                        }
                    };
                    last = Some((point.parameters.clone(), set));
                    set
                }
            };
            conditions.push(PlannedCondition {
                speed_mps: point.speed_mps,
                climb_deg: point.climb_deg,
                parameters: point.parameters,
                start_set,
                alias_climbs_deg: point.alias_climbs_deg,
            });
        }
        ExpansionPlan {
            name: self.name.clone(),
            definition_json: self.canonical_json(),
            conditions,
            start_sets,
        }
    }

    /// The model of the sweep's own bird and settings (without parameter values).
    pub fn build_model(&self) -> crate::physics::Model {
        crate::physics::Model::new(self.bird.clone(), self.polar.clone(), self.model.clone())
    }

    /// The model of one variant of the sweep.
    pub fn build_variant_model(&self, variant: &Variant) -> crate::physics::Model {
        crate::physics::Model::new(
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
    ) -> crate::Result<crate::physics::Model> {
        let variant = self.variant(parameters).map_err(|e| {
            crate::Error::Stored(format!(
                "parameters {parameters} of sweep `{}`: {e}",
                self.name
            ))
        })?;
        Ok(self.build_variant_model(&variant))
    }

    /// Reads and validates the sweep file at `path` (bird and polar paths are relative to it).
    pub fn load(path: &Path) -> Result<Self, InputError> {
        crate::sweep::file::load(path)
    }

    /// Validates the text of a sweep file named `source`, resolving files against `base`.
    pub fn parse(text: &str, source: &str, base: &Path) -> Result<Self, InputError> {
        crate::sweep::file::parse(text, source, base)
    }
}
