//! Sequential least-squares quadratic programming (SLSQP, Kraft 1988) from NLopt: a
//! gradient-based SQP method for smooth problems with bounds and nonlinear equality and
//! inequality constraints, like the paper's optimiser.

use crate::optimise::problem::{ConstrainedProblem, PointValues};
use nlopt::{Algorithm, FailState, Nlopt, SuccessState, Target};
use std::cell::RefCell;
use std::rc::Rc;

/// Stopping rules of the solver.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverSettings {
    /// Relative change of the objective that stops the solver.
    pub ftol_rel: f64,
    /// Relative change of the variables that stops the solver.
    pub xtol_rel: f64,
    /// Feasibility tolerance NLopt uses for its stopping test, in scaled units.
    pub constraint_tol: f64,
    /// Most function evaluations per run.
    pub max_evaluations: u32,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            ftol_rel: 1e-10,
            xtol_rel: 1e-8,
            constraint_tol: 1e-7,
            max_evaluations: 400,
        }
    }
}

/// How a solver run ended, as NLopt reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverStatus {
    /// A convergence test was met.
    Success,
    /// The evaluation limit was reached.
    EvaluationLimit,
    /// The problem returned non-finite values.
    NonFinite,
    /// NLopt gave up (roundoff limited, failure, invalid arguments...).
    Failure(&'static str),
}

/// The end of one solver run.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverOutcome {
    /// The last point (scaled variables).
    pub x: Vec<f64>,
    /// How it ended.
    pub status: SolverStatus,
    /// Objective calls made by the solver.
    pub iterations: usize,
    /// Problem evaluations (values and gradients); repeated points are served from a cache.
    pub evaluations: usize,
}

/// The SLSQP solver with its settings.
#[derive(Debug, Clone, Copy, Default)]
pub struct Slsqp {
    /// Stopping rules.
    pub settings: SolverSettings,
}

/// The last point evaluated, shared by the objective and constraint callbacks (NLopt asks for
/// them separately at the same point; the model computes all of them in one pass).
/// The cache as NLopt's callbacks receive it.
type SharedCache<'p, P> = Rc<RefCell<Cache<'p, P>>>;

struct Cache<'p, P> {
    problem: &'p P,
    x: Vec<f64>,
    values: PointValues,
    valid: bool,
    evaluations: usize,
    objective_calls: usize,
    non_finite: bool,
}

impl<P: ConstrainedProblem> Cache<'_, P> {
    fn at(&mut self, x: &[f64]) -> &PointValues {
        if !self.valid || self.x != x {
            self.x.clear();
            self.x.extend_from_slice(x);
            self.problem.evaluate(x, &mut self.values);
            self.valid = true;
            self.evaluations += 1;
            if !self.values.is_finite() {
                self.non_finite = true;
            }
        }
        &self.values
    }
}

/// An NLopt vector-constraint callback that serves one constraint group (values and Jacobian,
/// chosen by `select`) from the shared cache. (The long type is NLopt's callback signature.)
#[allow(clippy::type_complexity)]
fn constraint_callback<P: ConstrainedProblem>(
    select: fn(&PointValues) -> (&Vec<f64>, &Vec<f64>),
) -> impl Fn(&mut [f64], &[f64], Option<&mut [f64]>, &mut SharedCache<'_, P>) {
    move |result, x, gradient, cache| {
        let mut c = cache.borrow_mut();
        let (values, jacobian) = select(c.at(x));
        result.copy_from_slice(values);
        if let Some(g) = gradient {
            g.copy_from_slice(jacobian);
        }
    }
}

impl Slsqp {
    /// A solver with the given settings.
    pub fn new(settings: SolverSettings) -> Self {
        Self { settings }
    }

    /// Minimises `problem` from `start` (scaled variables in [0, 1]).
    pub fn minimise<P: ConstrainedProblem>(&self, problem: &P, start: &[f64]) -> SolverOutcome {
        let n = problem.dimension();
        let (m_eq, m_in) = (problem.equality_count(), problem.inequality_count());
        let cache = Rc::new(RefCell::new(Cache {
            problem,
            x: Vec::with_capacity(n),
            values: PointValues::zeros(n, m_eq, m_in),
            valid: false,
            evaluations: 0,
            objective_calls: 0,
            non_finite: false,
        }));
        let objective =
            |x: &[f64], gradient: Option<&mut [f64]>, cache: &mut Rc<RefCell<Cache<P>>>| {
                let mut c = cache.borrow_mut();
                c.objective_calls += 1;
                let values = c.at(x);
                if let Some(g) = gradient {
                    g.copy_from_slice(&values.objective_gradient);
                }
                let f = values.objective;
                // NLopt stops cleanly on NaN only if told to: force a stop instead of wandering.
                if f.is_finite() { f } else { f64::INFINITY }
            };
        let mut opt = Nlopt::new(
            Algorithm::Slsqp,
            n,
            objective,
            Target::Minimize,
            Rc::clone(&cache),
        );
        let s = &self.settings;
        let setup = [
            opt.set_lower_bounds(&vec![0.0; n]),
            opt.set_upper_bounds(&vec![1.0; n]),
            opt.set_ftol_rel(s.ftol_rel),
            opt.set_xtol_rel(s.xtol_rel),
            opt.set_maxeval(s.max_evaluations),
        ];
        if setup.iter().any(|r| r.is_err()) {
            return SolverOutcome {
                x: start.to_vec(),
                status: SolverStatus::Failure("invalid solver settings"),
                iterations: 0,
                evaluations: 0,
            };
        }
        if m_eq > 0 {
            let equalities =
                constraint_callback(|v: &PointValues| (&v.equalities, &v.equality_jacobian));
            let _ = opt.add_equality_mconstraint(
                m_eq,
                equalities,
                Rc::clone(&cache),
                &vec![s.constraint_tol; m_eq],
            );
        }
        if m_in > 0 {
            let inequalities =
                constraint_callback(|v: &PointValues| (&v.inequalities, &v.inequality_jacobian));
            let _ = opt.add_inequality_mconstraint(
                m_in,
                inequalities,
                Rc::clone(&cache),
                &vec![s.constraint_tol; m_in],
            );
        }
        let mut x: Vec<f64> = start.iter().map(|v| v.clamp(0.0, 1.0)).collect();
        let result = opt.optimize(&mut x);
        drop(opt);
        let c = cache.borrow();
        let status = if c.non_finite {
            SolverStatus::NonFinite
        } else {
            match result {
                Ok((SuccessState::MaxEvalReached | SuccessState::MaxTimeReached, _)) => {
                    SolverStatus::EvaluationLimit
                }
                Ok(_) => SolverStatus::Success,
                Err((FailState::RoundoffLimited, _)) => SolverStatus::Failure("roundoff limited"),
                Err((FailState::Failure, _)) => SolverStatus::Failure("nlopt failure"),
                Err((FailState::InvalidArgs, _)) => SolverStatus::Failure("invalid arguments"),
                Err((FailState::OutOfMemory, _)) => SolverStatus::Failure("out of memory"),
                Err((FailState::ForcedStop, _)) => SolverStatus::Failure("forced stop"),
            }
        };
        SolverOutcome {
            x,
            status,
            iterations: c.objective_calls,
            evaluations: c.evaluations,
        }
    }
}
