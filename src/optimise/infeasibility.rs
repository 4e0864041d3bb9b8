//! Whether a condition can be flown within the bounds at all.
//!
//! - **A start's certificate.** From where a failed start's last run ended, the force balance's
//!   residual is minimised in the least-squares sense over the box. If the least residual is
//!   still above the convergence tolerance, and the residual would fall by moving out through
//!   some bounds, those bounds are what the force balance needs crossed ([`certify`]). This is
//!   local to where the search ended: starts of conditions that other starts fly fail this way
//!   too.
//! - **A condition's probe.** Once [`infeasible_after`] of a condition's starts have failed with
//!   a certificate and none has converged, the same least-squares search runs from every start
//!   point of the condition ([`probe`]: about a sixth of a converged start's evaluations each,
//!   with no pull of the power toward a corner). If none reaches the force balance, the
//!   condition is infeasible and its remaining starts are skipped; if one does, every start
//!   runs as before.

use crate::optimise::balance::is_balanced;
use crate::optimise::problem::{ConstrainedProblem, Filled, PointValues};
use crate::optimise::slsqp::{Passes, Slsqp, SolverSettings, SolverStatus};
use crate::optimise::variables::{ProblemSpec, Variable};
use crate::optimise::wingbeat_problem::WingbeatProblem;
use serde::Serialize;
use std::cell::RefCell;
use std::fmt;

/// A bound the force balance needs crossed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BoundCrossing {
    /// The variable.
    pub variable: Variable,
    /// Whether it is the upper bound (else the lower).
    pub upper: bool,
    /// The bound, user units.
    pub bound: f64,
}

/// Why a start's force balance cannot be met within the bounds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Infeasibility {
    /// The bounds the residual's descent crosses, in variable order (never empty).
    pub crossings: Vec<BoundCrossing>,
    /// The least force residual `[x, z]` found within the bounds, N.
    pub least_residual_n: [f64; 2],
}

impl Infeasibility {
    /// What two starts that failed for the same reason share: the bounds, without the residual
    /// (`stroke_plane_deg below -90, frequency_hz above 9`).
    pub fn signature(&self) -> String {
        self.crossings
            .iter()
            .map(|c| c.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl fmt::Display for BoundCrossing {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let side = if self.upper { "above" } else { "below" };
        write!(f, "{} {side} {}", self.variable.key(), self.bound)
    }
}

impl fmt::Display for Infeasibility {
    /// `the force balance needs stroke_plane_deg below -90 (least residual 1.23 N)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [x, z] = self.least_residual_n;
        write!(
            f,
            "the force balance needs {} (least residual {:.3} N)",
            self.signature(),
            x.hypot(z)
        )
    }
}

/// A condition is probed ([`probe`]) once this many of its `starts` have failed with a
/// certificate and none has converged: a sixteenth of them, and at least three. With the starts
/// claimed in a spread order (`crate::sweep::plan::spread_order`), these first failures sample
/// the whole grid.
pub fn infeasible_after(starts: usize) -> usize {
    starts.div_ceil(16).max(3)
}

/// The detail of a start made from where its condition's probe meets the force balance, when
/// the probe meets it nowhere (the continuation design's probe start).
pub const PROBE_UNBALANCED: &str =
    "its condition's probe met the force balance from none of its start points";

/// What a condition's probe found.
#[derive(Debug, Clone, PartialEq)]
pub struct Probe {
    /// Whether a least-squares search from some start point met the force balance.
    pub feasible: bool,
    /// Where the probe came nearest, when it never met it (the least residual's certificate).
    pub nearest: Option<Infeasibility>,
    /// Start points probed (the search stops at the first that meets the force balance).
    pub probed: usize,
    /// Where the search met the force balance, user units in the order of
    /// [`Variable::EVERY`] (a feasible point to start from).
    pub balanced_at: Option<[f64; wingbeat_physics::VARIABLE_COUNT]>,
    /// Model evaluations spent.
    pub evaluations: usize,
}

impl Probe {
    /// The reason a condition found infeasible records (`conditions.infeasible_reason`).
    pub fn reason(&self, failed_starts: usize) -> String {
        let nearest = match &self.nearest {
            Some(n) => format!(
                "; the nearest needs {} (least residual {:.3} N)",
                n.signature(),
                {
                    let [x, z] = n.least_residual_n;
                    x.hypot(z)
                }
            ),
            None => String::new(),
        };
        format!(
            "the force balance cannot be met within the bounds: {failed_starts} starts failed, none converged, \
             and a least-squares search of the force residual from each of the {} start points falls short{nearest}",
            self.probed
        )
    }
}

/// Searches the force balance by least squares from every start point of `spec`, in order,
/// until one meets it ([`Probe`]).
pub fn probe(
    model: &wingbeat_physics::Model,
    condition: wingbeat_physics::FlightCondition,
    spec: &ProblemSpec,
    settings: &SolverSettings,
) -> Probe {
    let problem = WingbeatProblem::new(model, condition, spec);
    let mut result = Probe {
        feasible: false,
        nearest: None,
        probed: 0,
        balanced_at: None,
        evaluations: 0,
    };
    let mut least = f64::INFINITY;
    for index in 0..spec.start_count() {
        let start_user = spec.start_point(index);
        let start_internal = Variable::EVERY.map(|v| v.from_user(start_user[v.index()]));
        let x = problem.scaled(&start_internal);
        let (search, spent, _) = least_squares(&problem, spec, settings, &x);
        result.probed += 1;
        result.evaluations += spent;
        match search {
            Search::Balanced(at) => {
                result.feasible = true;
                result.nearest = None;
                let internal = problem.physical(&at);
                result.balanced_at = Some(Variable::EVERY.map(|v| v.to_user(internal[v.index()])));
                return result;
            }
            Search::Certified(c) => {
                let r = c.least_residual_n[0].hypot(c.least_residual_n[1]);
                if r < least {
                    least = r;
                    result.nearest = Some(c);
                }
            }
            Search::Short => {}
        }
    }
    result
}

/// The least-squares problem of another problem's equalities: minimise `½·|h(x)|²` over the box.
struct ResidualProblem<'p, 'm> {
    inner: &'p WingbeatProblem<'m>,
    scratch: RefCell<PointValues>,
}

impl<'p, 'm> ResidualProblem<'p, 'm> {
    fn new(inner: &'p WingbeatProblem<'m>) -> Self {
        let scratch = PointValues::zeros(
            inner.dimension(),
            inner.equality_count(),
            inner.inequality_count(),
        );
        Self {
            inner,
            scratch: RefCell::new(scratch),
        }
    }
}

impl ConstrainedProblem for ResidualProblem<'_, '_> {
    fn dimension(&self) -> usize {
        self.inner.dimension()
    }
    fn equality_count(&self) -> usize {
        0
    }
    fn inequality_count(&self) -> usize {
        0
    }
    fn evaluate(&self, x: &[f64], out: &mut PointValues) {
        let mut inner = self.scratch.borrow_mut();
        self.inner.evaluate(x, &mut inner);
        squared_residual(&inner, out, true);
    }
    fn evaluate_values(&self, x: &[f64], out: &mut PointValues) -> Filled {
        let mut inner = self.scratch.borrow_mut();
        let filled = self.inner.evaluate_values(x, &mut inner);
        squared_residual(&inner, out, filled == Filled::ValuesAndGradients);
        filled
    }
}

/// `½·|h|²` of `inner`'s equalities into `out`'s objective, and with `gradients` its gradient
/// `Jᵀ·h`.
fn squared_residual(inner: &PointValues, out: &mut PointValues, gradients: bool) {
    let n = out.objective_gradient.len();
    out.objective = 0.5 * inner.equalities.iter().map(|h| h * h).sum::<f64>();
    if gradients {
        for (k, g) in out.objective_gradient.iter_mut().enumerate() {
            *g = inner
                .equalities
                .iter()
                .enumerate()
                .map(|(i, h)| h * inner.equality_jacobian[i * n + k])
                .sum();
        }
    }
}

/// What a least-squares search of the force residual from one point found.
#[derive(Debug, Clone, PartialEq)]
enum Search {
    /// It met the force balance within the tolerance, at this point (scaled).
    Balanced(Vec<f64>),
    /// It ended short of it, on bounds the residual would fall by crossing.
    Certified(Infeasibility),
    /// It ended short of it inside the box, or on non-finite values.
    Short,
}

/// The certificate of a start whose last run ended at `x` (scaled), if the force balance
/// cannot be met near there within the bounds; and the model evaluations spent finding out.
pub fn certify(
    problem: &WingbeatProblem,
    spec: &ProblemSpec,
    settings: &SolverSettings,
    x: &[f64],
) -> (Option<Infeasibility>, usize, Passes) {
    let (search, evaluations, passes) = least_squares(problem, spec, settings, x);
    match search {
        Search::Certified(c) => (Some(c), evaluations, passes),
        _ => (None, evaluations, passes),
    }
}

/// The least-squares search of the force residual from `x` over the box ([`Search`]).
fn least_squares(
    problem: &WingbeatProblem,
    spec: &ProblemSpec,
    settings: &SolverSettings,
    x: &[f64],
) -> (Search, usize, Passes) {
    let residual = ResidualProblem::new(problem);
    let outcome = Slsqp::new(*settings).minimise(&residual, x);
    let mut values = PointValues::zeros(
        problem.dimension(),
        problem.equality_count(),
        problem.inequality_count(),
    );
    problem.evaluate(&outcome.x, &mut values);
    let mut passes = outcome.passes;
    passes.gradient += 1;
    let evaluations = outcome.evaluations + 1;
    let weight = problem.weight_n();
    let residual_n = [values.equalities[0] * weight, values.equalities[1] * weight];
    let feasible = is_balanced(values.equalities.iter().copied());
    if feasible {
        return (Search::Balanced(outcome.x), evaluations, passes);
    }
    if matches!(outcome.status, SolverStatus::NonFinite) {
        return (Search::Short, evaluations, passes);
    }
    // The gradient of ½|h|² along each free variable: positive at a lower bound, or negative
    // at an upper one, means the residual falls by leaving the box there.
    let n = problem.dimension();
    let free = spec.free_variables();
    const ON_BOUND: f64 = 1e-6;
    let mut crossings = Vec::new();
    for (k, variable) in free.iter().enumerate() {
        let g: f64 = (0..values.equalities.len())
            .map(|i| values.equalities[i] * values.equality_jacobian[i * n + k])
            .sum();
        let i = variable.index();
        if outcome.x[k] <= ON_BOUND && g > 0.0 {
            crossings.push(BoundCrossing {
                variable: *variable,
                upper: false,
                bound: spec.lower[i],
            });
        } else if outcome.x[k] >= 1.0 - ON_BOUND && g < 0.0 {
            crossings.push(BoundCrossing {
                variable: *variable,
                upper: true,
                bound: spec.upper[i],
            });
        }
    }
    let search = if crossings.is_empty() {
        Search::Short
    } else {
        Search::Certified(Infeasibility {
            crossings,
            least_residual_n: residual_n,
        })
    };
    (search, evaluations, passes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sixteenth_of_the_starts_and_at_least_three_decide() {
        assert_eq!(infeasible_after(243), 16);
        assert_eq!(infeasible_after(81), 6);
        assert_eq!(infeasible_after(32), 3);
        assert_eq!(infeasible_after(1), 3);
    }
}
