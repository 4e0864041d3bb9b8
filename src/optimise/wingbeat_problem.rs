//! The power-optimal wingbeat as a [`ConstrainedProblem`]: minimise mean power subject to the
//! force balance (docs/model.md section 8), over the free variables scaled to [0, 1], with power and
//! forces scaled by the weight.

use crate::optimise::problem::{ConstrainedProblem, Filled, PointValues};
use crate::optimise::variables::{ProblemSpec, Variable};
use wingbeat_physics::partials;
use wingbeat_physics::{
    Evaluation, FlightCondition, Gradient5, Gradient8, Model, ModelNumber, VARIABLE_COUNT, Wingbeat,
};

/// One flight condition's optimisation problem.
pub struct WingbeatProblem<'m> {
    model: &'m Model,
    condition: FlightCondition,
    free: Vec<Variable>,
    /// Lower bounds and spans in internal units (Hz, radians).
    lower: [f64; VARIABLE_COUNT],
    span: [f64; VARIABLE_COUNT],
    fixed: [Option<f64>; VARIABLE_COUNT],
    /// Whether an asymmetry variable is free: then gradients take eight directions.
    frees_asymmetry: bool,
    intersection: bool,
    weight_n: f64,
}

impl<'m> WingbeatProblem<'m> {
    /// The problem of `spec` (assumed valid) at `condition`.
    pub fn new(model: &'m Model, condition: FlightCondition, spec: &ProblemSpec) -> Self {
        let mut lower = [0.0; VARIABLE_COUNT];
        let mut span = [0.0; VARIABLE_COUNT];
        let mut fixed = [None; VARIABLE_COUNT];
        for v in Variable::EVERY {
            let i = v.index();
            lower[i] = v.from_user(spec.lower[i]);
            span[i] = v.from_user(spec.upper[i]) - lower[i];
            fixed[i] = spec.fixed[i].map(|x| v.from_user(x));
        }
        Self {
            model,
            condition,
            free: spec.free_variables(),
            lower,
            span,
            fixed,
            frees_asymmetry: spec.frees_asymmetry(),
            intersection: spec.intersection,
            weight_n: model.bird().weight_n(),
        }
    }

    /// The weight `m·g` that scales forces and power, N.
    pub fn weight_n(&self) -> f64 {
        self.weight_n
    }

    /// Internal-unit variables (in the order of [`Variable::EVERY`]) of scaled point `x`.
    pub fn physical(&self, x: &[f64]) -> [f64; VARIABLE_COUNT] {
        let mut out = [0.0; VARIABLE_COUNT];
        for v in Variable::EVERY {
            let i = v.index();
            out[i] = self.fixed[i].unwrap_or(self.lower[i]);
        }
        for (k, v) in self.free.iter().enumerate() {
            let i = v.index();
            out[i] = self.lower[i] + self.span[i] * x[k];
        }
        out
    }

    /// Scaled point of internal-unit variables (free ones only).
    pub fn scaled(&self, physical: &[f64; VARIABLE_COUNT]) -> Vec<f64> {
        self.free
            .iter()
            .map(|v| {
                let i = v.index();
                if self.span[i] > 0.0 {
                    (physical[i] - self.lower[i]) / self.span[i]
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Writes the values of `ev` into `out`, scaled (power and forces by the weight, the
    /// clearance by the wing length), and with `GRADIENTS` their gradients along the free
    /// variables.
    fn fill<T: ModelNumber, const GRADIENTS: bool>(
        &self,
        ev: &Evaluation<T>,
        out: &mut PointValues,
    ) {
        let n = self.free.len();
        let inv_weight = 1.0 / self.weight_n;
        let put = |value: &T, scale: f64, slot: &mut f64, gradient: &mut [f64]| {
            *slot = value.re() * scale;
            if GRADIENTS {
                let d = partials(value);
                for (k, v) in self.free.iter().enumerate() {
                    let i = v.index();
                    gradient[k] = d[i] * self.span[i] * scale;
                }
            }
        };
        // Power over weight has units of m/s: order one for a bird.
        put(
            &ev.power_w,
            inv_weight,
            &mut out.objective,
            &mut out.objective_gradient,
        );
        let residual = ev.residual_n();
        for (axis, r) in residual.iter().enumerate() {
            put(
                r,
                inv_weight,
                &mut out.equalities[axis],
                &mut out.equality_jacobian[axis * n..(axis + 1) * n],
            );
        }
        if self.intersection {
            // No hand strip may cross the mid-plane: -clearance / R ≤ 0.
            let inv_length = 1.0 / self.model.bird().wing_length_m;
            put(
                &ev.min_hand_clearance_m,
                -inv_length,
                &mut out.inequalities[0],
                &mut out.inequality_jacobian[..n],
            );
        }
    }
}

impl ConstrainedProblem for WingbeatProblem<'_> {
    fn dimension(&self) -> usize {
        self.free.len()
    }

    fn equality_count(&self) -> usize {
        2
    }

    fn inequality_count(&self) -> usize {
        usize::from(self.intersection)
    }

    fn evaluate(&self, x: &[f64], out: &mut PointValues) {
        let physical = self.physical(x);
        if self.frees_asymmetry {
            let wingbeat = Wingbeat::<Gradient8>::seeded_all(physical);
            let ev = self.model.evaluate(&self.condition, &wingbeat);
            self.fill::<_, true>(&ev, out);
        } else {
            // The paper's five directions; a fixed asymmetry rides along as constants.
            let wingbeat = Wingbeat::<Gradient5>::seeded_all(physical);
            let ev = self.model.evaluate(&self.condition, &wingbeat);
            self.fill::<_, true>(&ev, out);
        }
    }

    /// The `f64` path: the dual path's values to the bit (tested), at about half the cost.
    fn evaluate_values(&self, x: &[f64], out: &mut PointValues) -> Filled {
        let wingbeat = Wingbeat::from_variables(self.physical(x));
        let ev = self.model.evaluate(&self.condition, &wingbeat);
        self.fill::<_, false>(&ev, out);
        Filled::Values
    }
}
