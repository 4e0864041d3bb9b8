//! Sequential least-squares quadratic programming (SLSQP, Kraft 1988) from the pure-Rust
//! `basin` crate: a gradient-based SQP method for smooth problems with bounds and native
//! nonlinear equality and inequality constraints, like the paper's optimiser.
//!
//! This file is the only one that knows the solver crate: everything else sees
//! [`ConstrainedProblem`], [`SolverSettings`] and [`SolverOutcome`].

use crate::optimise::problem::{ConstrainedProblem, Filled, PointValues};
use basin::{
    BoxBounds, ConstraintDescription, ConstraintSet, ConstraintSolveError, CostFunction,
    DenseMatrix, Executor, Gradient, NoLinearConstraints, NonlinearBlock, NonlinearBlocks,
    SelectedFirstOrderState, SlsqpFailure, State, TerminationCode,
};
use std::cell::RefCell;
use std::convert::Infallible;
use wingbeat_physics::limits::{Invalid, Limit};

/// Stopping rules of the solver, and how a start that fails is tried again.
///
/// Stored with every sweep and on every retried job (as JSON), so that each result can be
/// recomputed exactly. Unknown keys are ignored when reading, so that records written by older
/// versions (NLopt's `ftol_rel`, `xtol_rel`) still load.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct SolverSettings {
    /// SLSQP's composite accuracy (Kraft's `acc`): the run succeeds when the predicted change of
    /// the merit function and the constraint violation, in scaled units, fall below it.
    pub accuracy: f64,
    /// Most model evaluations per run (checked between iterations, so the last line search may
    /// overshoot it by a few).
    pub max_evaluations: u32,
    /// Further runs for a start whose run did not converge, each from the last run's final
    /// point pulled halfway toward the centre of the box (docs/optimiser.md says why).
    pub restarts: u32,
    /// 0: begin at the start point itself. `k > 0`: begin at the start point moved by the
    /// `k`-th deterministic pseudo-random offset (what `sweep retry` uses, so that a retry does
    /// not repeat the failing computation).
    pub perturbation: u32,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            // 1e-6 (basin's default) leaves optima 1e-6 relative low; 1e-10 matches a tight
            // polish to about 1e-10 (docs/optimiser.md).
            accuracy: 1e-10,
            max_evaluations: 400,
            restarts: 5,
            perturbation: 0,
        }
    }
}

/// Allowed values of [`SolverSettings::accuracy`].
pub const ACCURACY: Limit = Limit::new(1e-14, 1e-2, "");
/// Allowed values of [`SolverSettings::max_evaluations`] (0 would mean no run at all).
pub const MAX_EVALUATIONS: Limit = Limit::whole(1.0, 100_000.0);
/// Allowed values of [`SolverSettings::restarts`].
pub const RESTARTS: Limit = Limit::whole(0.0, 10.0);

impl SolverSettings {
    /// Checks each setting against its limit (keys as in a sweep file's `[solver]` table);
    /// the command line, sweep files and `sweep retry` all refuse settings through this.
    pub fn validate(&self) -> Result<(), Invalid> {
        ACCURACY.check("accuracy", self.accuracy)?;
        MAX_EVALUATIONS.check("max_evaluations", f64::from(self.max_evaluations))?;
        RESTARTS.check("restarts", f64::from(self.restarts))
    }
}

/// How a solver run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverStatus {
    /// The convergence test was met.
    Success,
    /// The evaluation limit was reached.
    EvaluationLimit,
    /// The problem returned non-finite values.
    NonFinite,
    /// The solver gave up; the name says why (for example `non_descent_direction`).
    Failure(&'static str),
}

/// The end of one solver run.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverOutcome {
    /// The last accepted point (scaled variables).
    pub x: Vec<f64>,
    /// How it ended.
    pub status: SolverStatus,
    /// SQP iterations.
    pub iterations: usize,
    /// Points evaluated (each by a gradient pass, a value pass, or a value pass and then a
    /// gradient pass); repeated points are served from a cache.
    pub evaluations: usize,
    /// The value passes and gradient passes those points took.
    pub passes: Passes,
}

/// How many passes of each kind a problem's evaluations took: a point is served by a gradient
/// pass, by a value pass, or by a value pass and then a gradient pass.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Passes {
    /// Values alone ([`ConstrainedProblem::evaluate_values`]).
    pub value: usize,
    /// Values with their gradients ([`ConstrainedProblem::evaluate`]).
    pub gradient: usize,
}

impl std::ops::AddAssign for Passes {
    fn add_assign(&mut self, other: Self) {
        self.value += other.value;
        self.gradient += other.gradient;
    }
}

/// The SLSQP solver with its settings.
#[derive(Debug, Clone, Copy, Default)]
pub struct Slsqp {
    /// Stopping rules.
    pub settings: SolverSettings,
}

/// The last point evaluated. The solver asks for the objective, its gradient, the constraints
/// and their Jacobian separately at the same point; the model computes all of them in one pass,
/// or the values alone in a cheaper one where the gradients will probably not be read.
struct Cache {
    x: Vec<f64>,
    values: PointValues,
    /// What `values` holds for `x`.
    held: Held,
    /// Points evaluated since the solver last read a gradient: the current point's place in
    /// its line search (1 for the first trial).
    trial: usize,
    /// The trial at which the previous line search was accepted (1 before the first).
    last_accepted: usize,
    evaluations: usize,
    passes: Passes,
}

/// How much of a point's [`PointValues`] the cache holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Held {
    Nothing,
    Values,
    Gradients,
}

/// The last trial of basin's SLSQP line search (its 11th), which it accepts whatever the
/// merit function says, so its gradients are always read.
const LAST_TRIAL: usize = 11;

/// Whether a new point asked for by its values alone should get its gradients in the same
/// pass, as a bet that the solver accepts it; `trial` is its place in the line search and
/// `last_accepted` the trial the previous search accepted (1 before the first).
///
/// Basin's line search reads values at each trial and gradients only at the trial it accepts.
/// A value pass costs about half a gradient pass, which also gives the values, so a point
/// should get both at once when it is accepted more often than not. Searches repeat: one that
/// ended at trial 1 or 2 tends to end there again, or one later, and one that ended later tends
/// to run long; these are the cases where acceptance exceeds one half (docs/optimiser.md gives
/// the counts).
fn speculate_gradients(trial: usize, last_accepted: usize) -> bool {
    trial >= LAST_TRIAL
        || (last_accepted <= 3 && (trial == last_accepted || trial == last_accepted + 1))
}

/// The problem as basin sees it: the model behind a last-point cache, on the unit box.
struct Adapter<'p, P> {
    problem: &'p P,
    cache: &'p RefCell<Cache>,
    bounds: BoxBounds<Vec<f64>>,
}

impl<P: ConstrainedProblem> Adapter<'_, P> {
    /// Runs `read` on the values at `x` (with `gradients`, on the values and their gradients),
    /// evaluating the model only for a new point or for gradients not yet held.
    fn with_values<R>(
        &self,
        x: &[f64],
        gradients: bool,
        read: impl FnOnce(&PointValues) -> R,
    ) -> R {
        let mut cache = self.cache.borrow_mut();
        let c = &mut *cache;
        if c.held == Held::Nothing || c.x != x {
            c.x.clear();
            c.x.extend_from_slice(x);
            c.trial += 1;
            c.evaluations += 1;
            if gradients || speculate_gradients(c.trial, c.last_accepted) {
                self.problem.evaluate(x, &mut c.values);
                c.held = Held::Gradients;
                c.passes.gradient += 1;
            } else {
                c.held = match self.problem.evaluate_values(x, &mut c.values) {
                    Filled::Values => {
                        c.passes.value += 1;
                        Held::Values
                    }
                    Filled::ValuesAndGradients => {
                        c.passes.gradient += 1;
                        Held::Gradients
                    }
                };
            }
        }
        if gradients {
            if c.held == Held::Values {
                // The same values again (to the bit), now with their gradients.
                self.problem.evaluate(x, &mut c.values);
                c.held = Held::Gradients;
                c.passes.gradient += 1;
            }
            if c.trial > 0 {
                c.last_accepted = c.trial;
            }
            c.trial = 0;
        }
        read(&c.values)
    }
}

type AdapterSet = ConstraintSet<
    BoxBounds<Vec<f64>>,
    NoLinearConstraints,
    NonlinearBlocks<NonlinearBlock, NonlinearBlock>,
>;

impl<P: ConstrainedProblem> basin::Constraints for Adapter<'_, P> {
    type Set = AdapterSet;
    fn constraints(&self) -> <Self::Set as ConstraintDescription>::Borrowed<'_> {
        ConstraintSet::new()
            .with_bounds(BoxBounds::new(self.bounds.lower(), self.bounds.upper()))
            .with_nonlinear_equalities(self.problem.equality_count())
            .with_nonlinear_inequalities(self.problem.inequality_count())
    }
}

impl<P: ConstrainedProblem> CostFunction for Adapter<'_, P> {
    type Param = Vec<f64>;
    type Output = f64;
    type Error = Infallible;
    fn cost(&self, x: &Vec<f64>) -> Result<f64, Infallible> {
        Ok(self.with_values(x, false, |v| v.objective))
    }
}

impl<P: ConstrainedProblem> Gradient for Adapter<'_, P> {
    type Gradient = Vec<f64>;
    fn gradient(&self, x: &Vec<f64>) -> Result<Vec<f64>, Infallible> {
        Ok(self.with_values(x, true, |v| v.objective_gradient.clone()))
    }
}

impl<P: ConstrainedProblem> basin::NonlinearEqualityValues for Adapter<'_, P> {
    type Param = Vec<f64>;
    type Values = Vec<f64>;
    type Error = Infallible;
    fn nonlinear_equalities(
        &self,
        x: &Vec<f64>,
    ) -> Result<Vec<f64>, ConstraintSolveError<Infallible>> {
        Ok(self.with_values(x, false, |v| v.equalities.clone()))
    }
}

impl<P: ConstrainedProblem> basin::NonlinearInequalityValues for Adapter<'_, P> {
    type Param = Vec<f64>;
    type Values = Vec<f64>;
    type Error = Infallible;
    fn nonlinear_inequalities(
        &self,
        x: &Vec<f64>,
    ) -> Result<Vec<f64>, ConstraintSolveError<Infallible>> {
        Ok(self.with_values(x, false, |v| v.inequalities.clone()))
    }
}

impl<P: ConstrainedProblem> basin::ConstraintJacobian for Adapter<'_, P> {
    type Param = Vec<f64>;
    type Jacobian = DenseMatrix;
    type Error = Infallible;
    fn constraint_jacobian(
        &self,
        x: &Vec<f64>,
    ) -> Result<DenseMatrix, ConstraintSolveError<Infallible>> {
        let n = self.problem.dimension();
        let rows = self.problem.equality_count() + self.problem.inequality_count();
        // Equality rows first, then inequality rows (basin's stacking).
        Ok(self.with_values(x, true, |v| {
            let mut stacked = Vec::with_capacity(rows * n);
            stacked.extend_from_slice(&v.equality_jacobian);
            stacked.extend_from_slice(&v.inequality_jacobian);
            DenseMatrix::from_row_slice(rows, n, &stacked)
        }))
    }
}

/// The name recorded for a numerical failure of the solver.
fn failure_name(failure: Option<SlsqpFailure>) -> &'static str {
    match failure {
        Some(SlsqpFailure::TooManyEqualities) => "too_many_equalities",
        Some(SlsqpFailure::RankDeficientEqualities) => "rank_deficient_equalities",
        Some(SlsqpFailure::SingularSubproblem) => "singular_subproblem",
        Some(SlsqpFailure::IncompatibleConstraints) => "incompatible_constraints",
        Some(SlsqpFailure::SubproblemIterationLimit) => "subproblem_iteration_limit",
        Some(SlsqpFailure::NonDescentDirection) => "non_descent_direction",
        Some(SlsqpFailure::LineSearchFailed) => "line_search_failed",
        Some(SlsqpFailure::NonFiniteEvaluation) => "non_finite_evaluation",
        _ => "solver_failed",
    }
}

impl Slsqp {
    /// A solver with the given settings.
    pub fn new(settings: SolverSettings) -> Self {
        Self { settings }
    }

    /// Minimises `problem` from `start` (scaled variables, clamped into [0, 1]).
    pub fn minimise<P: ConstrainedProblem>(&self, problem: &P, start: &[f64]) -> SolverOutcome {
        let n = problem.dimension();
        let (m_eq, m_in) = (problem.equality_count(), problem.inequality_count());
        let x0: Vec<f64> = start.iter().map(|v| v.clamp(0.0, 1.0)).collect();
        let invalid = |x0: Vec<f64>, why| SolverOutcome {
            x: x0,
            status: SolverStatus::Failure(why),
            iterations: 0,
            evaluations: 0,
            passes: Passes::default(),
        };
        let accuracy = self.settings.accuracy;
        if !(accuracy.is_finite() && accuracy > 0.0) || self.settings.max_evaluations == 0 {
            return invalid(x0, "invalid_settings");
        }
        let cache = RefCell::new(Cache {
            x: Vec::with_capacity(n),
            values: PointValues::zeros(n, m_eq, m_in),
            held: Held::Nothing,
            trial: 0,
            last_accepted: 1,
            evaluations: 0,
            passes: Passes::default(),
        });
        let adapter = Adapter {
            problem,
            cache: &cache,
            bounds: BoxBounds::new(Some(vec![0.0; n]), Some(vec![1.0; n])),
        };
        let run = Executor::new(
            adapter,
            basin::Slsqp::new().with_absolute_accuracy_tolerance(accuracy),
            SelectedFirstOrderState::new(x0.clone()),
        )
        .max_cost_evals(u64::from(self.settings.max_evaluations))
        .run_with_solver();
        let (evaluations, passes) = {
            let c = cache.borrow();
            (c.evaluations, c.passes)
        };
        let result = match run {
            Ok(result) => result,
            Err(_) => {
                return SolverOutcome {
                    evaluations,
                    passes,
                    ..invalid(x0, "solver_error")
                };
            }
        };
        let status = match result.report.code() {
            TerminationCode::SolverConverged => SolverStatus::Success,
            TerminationCode::MaxCostEvals
            | TerminationCode::MaxGradientEvals
            | TerminationCode::MaxEvaluations
            | TerminationCode::MaxIter => SolverStatus::EvaluationLimit,
            TerminationCode::SolverFailed => match result.solver.failure() {
                Some(SlsqpFailure::NonFiniteEvaluation) => SolverStatus::NonFinite,
                other => SolverStatus::Failure(failure_name(other)),
            },
            _ => SolverStatus::Failure("solver_stopped"),
        };
        SolverOutcome {
            x: result.state.param().clone(),
            status,
            iterations: result.state.iter() as usize,
            evaluations,
            passes,
        }
    }
}
