//! The number type the model is written over: plain `f64` for speed, or a forward-mode dual
//! number for exact gradients with respect to the five variables: the project's own
//! [`Gradient5`] (fast), or num-dual's `DualSVec64<5>` ([`ReferenceGradient5`], the independent
//! reference the tests check it against).

use crate::physics::dual::Dual;
use crate::physics::number::{Number, fast_atan2};
use crate::physics::polar::Polar;
use crate::physics::strips::{StepInputs, StripColumns, input, strip_sums};
use num_dual::DualSVec64;
use std::ops::Range;

/// A real number or a dual number over `f64`. Branches in the model are taken on the real part,
/// so the derivative is that of the branch taken (exact wherever the model is smooth).
pub trait Real: Number + 'static {
    /// Whether the number carries derivatives. Evaluations in such numbers run in the model's
    /// variant compiled for AVX2 and FMA where the CPU has them (their product rule is a fused
    /// multiply-add; `f64` evaluations gain nothing there, measured).
    const HAS_DERIVATIVES: bool;
    /// Variable `index` of the five wingbeat variables with value `x` (for `f64`, just `x`).
    fn variable(x: f64, index: usize) -> Self;
    /// The derivatives along the five variables (zeros for `f64` and for constants).
    fn partials(&self) -> [f64; 5];
    /// `atan2(y, x)` for the angle of attack (see [`fast_atan2`]).
    fn attack_angle(y: Self, x: Self) -> Self;
    /// The summed forces `[x, z]` (wing frame) of strips `range` at one time step, from the air
    /// velocity `(air_x, air_z)` and the angular velocity `omega` in the wing frame and the
    /// extension `e` (the model's hot loop; see `physics/strips.rs`). For dual numbers the
    /// kernel's partials in its six per-step inputs are chained with the inputs' derivatives:
    /// `F = F(re) + Σ_i ∂F/∂input_i · (input_i - re(input_i))`.
    #[doc(hidden)]
    #[inline(always)]
    fn segment_forces(
        polar: &Polar,
        strips: &StripColumns,
        range: Range<usize>,
        air: [Self; 2],
        omega: [Self; 3],
        extension: Self,
    ) -> [Self; 2] {
        let step = StepInputs {
            air_x: air[0].re(),
            air_z: air[1].re(),
            omega: [omega[0].re(), omega[1].re(), omega[2].re()],
            extension: extension.re(),
        };
        let sums = strip_sums::<true>(polar, strips, range, &step);
        let mut inputs = [Self::zero(); 6];
        inputs[input::AIR_X] = air[0];
        inputs[input::AIR_Z] = air[1];
        inputs[input::OMEGA_Z_E] = omega[2] * extension;
        inputs[input::OMEGA_X_E] = omega[0] * extension;
        inputs[input::OMEGA_Y] = omega[1];
        inputs[input::EXTENSION] = extension;
        let force = |f: usize| {
            let mut out = Self::constant(sums.force[f]);
            for (x, &c) in inputs.iter().zip(&sums.partials[f]) {
                // The real part of `x - re(x)` is exactly zero, so the value stays the kernel's.
                out += (*x - x.re()) * c;
            }
            out
        };
        [force(0), force(1)]
    }
}

impl Real for f64 {
    const HAS_DERIVATIVES: bool = false;

    fn variable(x: f64, _index: usize) -> Self {
        x
    }

    fn partials(&self) -> [f64; 5] {
        [0.0; 5]
    }

    #[inline(always)]
    fn attack_angle(y: f64, x: f64) -> f64 {
        fast_atan2(y, x)
    }

    #[inline(always)]
    fn segment_forces(
        polar: &Polar,
        strips: &StripColumns,
        range: Range<usize>,
        air: [f64; 2],
        omega: [f64; 3],
        extension: f64,
    ) -> [f64; 2] {
        let step = StepInputs {
            air_x: air[0],
            air_z: air[1],
            omega,
            extension,
        };
        strip_sums::<false>(polar, strips, range, &step).force
    }
}

impl Real for Gradient5 {
    const HAS_DERIVATIVES: bool = true;

    fn variable(x: f64, index: usize) -> Self {
        Dual::variable(x, index)
    }

    fn partials(&self) -> [f64; 5] {
        self.eps
    }

    #[inline(always)]
    fn attack_angle(y: Self, x: Self) -> Self {
        // Value from the fast real path; derivative d(atan2) = (x·dy - y·dx)/(x² + y²).
        let (x0, y0) = (x.re, y.re);
        let inv = 1.0 / (x0 * x0 + y0 * y0);
        let (a, b) = (x0 * inv, y0 * inv);
        let mut eps = y.eps;
        for (e, dx) in eps.iter_mut().zip(x.eps) {
            *e = *e * a - dx * b;
        }
        Self {
            re: fast_atan2(y0, x0),
            eps,
        }
    }
}

impl Real for ReferenceGradient5 {
    const HAS_DERIVATIVES: bool = true;

    fn variable(x: f64, index: usize) -> Self {
        Self::from_re(x).derivative(index)
    }

    fn partials(&self) -> [f64; 5] {
        let mut out = [0.0; 5];
        if let Some(eps) = self.eps.0.as_ref() {
            for (o, e) in out.iter_mut().zip(eps.iter()) {
                *o = *e;
            }
        }
        out
    }

    #[inline(always)]
    fn attack_angle(y: Self, x: Self) -> Self {
        // Value from the fast real path; derivative d(atan2) = (x·dy - y·dx)/(x² + y²).
        let (x0, y0) = (x.re, y.re);
        let value = fast_atan2(y0, x0);
        let inv = 1.0 / (x0 * x0 + y0 * y0);
        let mut out = (y - y0) * (x0 * inv) - (x - x0) * (y0 * inv);
        out.re = value;
        out
    }
}

/// The gradient number type: a value and its derivatives along the five wingbeat variables.
pub type Gradient5 = Dual<5>;

/// num-dual's five-direction dual number: the reference [`Gradient5`] is tested against (with
/// [`crate::physics::Model::with_reference_strip_loop`], an independent gradient).
pub type ReferenceGradient5 = DualSVec64<5>;

/// The larger of two numbers by real part (the derivative is that of the one chosen).
#[inline(always)]
pub fn max_re<T: Real>(a: T, b: T) -> T {
    if a.re() >= b.re() { a } else { b }
}

/// Seeds variable `index` of a five-direction gradient number with value `x`.
pub fn seed(x: f64, index: usize) -> Gradient5 {
    Gradient5::variable(x, index)
}

/// The five partial derivatives of a gradient number (zeros for a constant).
pub fn partials<T: Real>(x: &T) -> [f64; 5] {
    x.partials()
}
