//! The optimiser: SLSQP (the `basin` crate) on the power-optimal wingbeat problem from a grid of starts.

pub mod balance;
pub mod infeasibility;
pub mod multistart;
pub mod problem;
pub mod slsqp;
pub mod variables;
pub mod wingbeat_problem;

pub use infeasibility::{
    BoundCrossing, Infeasibility, PROBE_UNBALANCED, Probe, infeasible_after, probe,
};
pub use multistart::{
    ConditionResult, OptimumClass, RunReason, RunResult, StartCounts, UnknownClass, same_point,
    solve_condition, solve_condition_at, solve_condition_until, solve_start, solve_start_at,
};
pub use problem::{ConstrainedProblem, PointValues};
pub use slsqp::{Passes, Slsqp, SolverSettings};
pub use variables::{ProblemSpec, Variable, has_paper_asymmetry, paper_five, with_paper_asymmetry};
pub use wingbeat_problem::WingbeatProblem;
