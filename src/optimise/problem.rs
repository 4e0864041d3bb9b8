//! The constrained problem as the solver sees it, kept apart from any solver (as argmin keeps
//! problems and solvers apart): a smooth objective, equality and inequality constraints, all
//! with gradients, over variables scaled to the unit box.

/// Values and gradients at one point. Gradients are row-major: constraint `i`, variable `j` at
/// `i·n + j`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointValues {
    /// Objective value.
    pub objective: f64,
    /// Objective gradient (length `n`).
    pub objective_gradient: Vec<f64>,
    /// Equality constraint values `h(x)` (feasible at 0).
    pub equalities: Vec<f64>,
    /// Equality constraint Jacobian (`m_eq × n`).
    pub equality_jacobian: Vec<f64>,
    /// Inequality constraint values `g(x)` (feasible at `≤ 0`).
    pub inequalities: Vec<f64>,
    /// Inequality constraint Jacobian (`m_in × n`).
    pub inequality_jacobian: Vec<f64>,
}

impl PointValues {
    /// Zeroed values for a problem's sizes.
    pub fn zeros(n: usize, equalities: usize, inequalities: usize) -> Self {
        Self {
            objective: 0.0,
            objective_gradient: vec![0.0; n],
            equalities: vec![0.0; equalities],
            equality_jacobian: vec![0.0; equalities * n],
            inequalities: vec![0.0; inequalities],
            inequality_jacobian: vec![0.0; inequalities * n],
        }
    }

    /// Whether every value is finite.
    pub fn is_finite(&self) -> bool {
        self.objective.is_finite()
            && self.objective_gradient.iter().all(|v| v.is_finite())
            && self.equalities.iter().all(|v| v.is_finite())
            && self.equality_jacobian.iter().all(|v| v.is_finite())
            && self.inequalities.iter().all(|v| v.is_finite())
            && self.inequality_jacobian.iter().all(|v| v.is_finite())
    }
}

/// A smooth problem: minimise `f(x)` subject to `h(x) = 0`, `g(x) ≤ 0`, `0 ≤ x ≤ 1`.
pub trait ConstrainedProblem {
    /// Number of variables `n`.
    fn dimension(&self) -> usize;
    /// Number of equality constraints.
    fn equality_count(&self) -> usize;
    /// Number of inequality constraints.
    fn inequality_count(&self) -> usize;
    /// Fills `out` (sized by [`PointValues::zeros`]) at `x`: values and gradients.
    fn evaluate(&self, x: &[f64], out: &mut PointValues);
    /// Fills the values of `out` (objective, equalities, inequalities) at `x`, and says whether
    /// it filled the gradients too. The values must be [`evaluate`](Self::evaluate)'s to the
    /// bit, since the solver may take a point's values from here and its gradients from there.
    /// The default is `evaluate` itself; a problem whose values cost less than its gradients
    /// overrides it.
    fn evaluate_values(&self, x: &[f64], out: &mut PointValues) -> Filled {
        self.evaluate(x, out);
        Filled::ValuesAndGradients
    }
}

/// What [`ConstrainedProblem::evaluate_values`] filled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Filled {
    /// The values; the gradients are left as they were.
    Values,
    /// The values and their gradients.
    ValuesAndGradients,
}

/// The feasibility problem of another problem: the same constraints with a zero objective, so
/// that SLSQP's steps are least-norm Newton steps onto the constraints (a phase-one search for
/// a feasible point, with no pull from the objective toward an infeasible corner).
pub struct Feasibility<'p, P>(pub &'p P);

impl<P: ConstrainedProblem> ConstrainedProblem for Feasibility<'_, P> {
    fn dimension(&self) -> usize {
        self.0.dimension()
    }
    fn equality_count(&self) -> usize {
        self.0.equality_count()
    }
    fn inequality_count(&self) -> usize {
        self.0.inequality_count()
    }
    fn evaluate(&self, x: &[f64], out: &mut PointValues) {
        self.0.evaluate(x, out);
        without_objective(out);
    }
    fn evaluate_values(&self, x: &[f64], out: &mut PointValues) -> Filled {
        let filled = self.0.evaluate_values(x, out);
        without_objective(out);
        filled
    }
}

/// Zeroes the objective and its gradient: [`Feasibility`]'s one change to its problem's values.
fn without_objective(out: &mut PointValues) {
    out.objective = 0.0;
    out.objective_gradient.iter_mut().for_each(|g| *g = 0.0);
}
