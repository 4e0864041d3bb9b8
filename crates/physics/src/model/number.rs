//! The number types a model evaluates in ([`ModelNumber`]): plain `f64` for speed, or a
//! forward-mode dual number for exact gradients with respect to the five variables, the project's
//! own [`Gradient5`] (fast; [`Gradient8`] with the asymmetry's three too) or num-dual's
//! `DualSVec64<5>` ([`ReferenceGradient5`], the independent reference the tests check it
//! against). Each is a [`Number`] with the model's
//! per-type paths (a sealed trait): how the strip kernel's sums reach it, and which blade pass
//! serves it.

use crate::atan2::fast_atan2;
use crate::dual::{Dual, Gradient5, Gradient8};
use crate::model::evaluation::VARIABLE_COUNT;
use crate::number::Number;
use crate::polar::Polar;
use crate::strips::{StepInputs, StripColumns, step_quantity, strip_sums, sum};
use num_dual::DualSVec64;
use std::ops::Range;

/// A real number or a dual number over `f64`: what [`crate::Model::evaluate`] is
/// written over. Branches in the model are taken on the real part, so the derivative is that of
/// the branch taken (exact wherever the model is smooth). Implemented for `f64`, [`Gradient5`],
/// [`Gradient8`] and [`ReferenceGradient5`] (sealed: the strip kernel's per-type paths are internal).
pub trait ModelNumber: Number + kernel::Kernel + 'static {
    /// Whether the number carries derivatives. Evaluations in such numbers run in the model's
    /// variant compiled for AVX2 and FMA where the CPU has them (their product rule is a fused
    /// multiply-add; `f64` evaluations gain nothing there).
    const HAS_DERIVATIVES: bool;
    /// Variable `index` of the wingbeat variables with value `x` (for `f64`, and for an index
    /// past the number's directions, the constant `x`).
    fn variable(x: f64, index: usize) -> Self;
    /// The derivatives along the wingbeat variables (zeros for `f64`, for constants and past
    /// the number's directions).
    fn partials(&self) -> [f64; VARIABLE_COUNT];
}

/// The per-type paths of the model's hot loop, behind [`ModelNumber`] (a sealed trait: public in a
/// private module, so it cannot be named or implemented outside the crate).
mod kernel {
    use super::*;
    use crate::condition::FlightCondition;
    use crate::model::{Model, Pass, Wingbeat};

    pub trait Kernel: Number {
        /// `atan2(y, x)` for the angle of attack (see [`fast_atan2`]).
        fn attack_angle(y: Self, x: Self) -> Self;

        /// The summed forces `[x, z]` (wing frame) of strips `range` at one time step, and with
        /// `profile` their profile dissipation `Σ F_j·U_j` (else zero), from the air velocity
        /// `(air_x, air_z)` and the angular velocity `omega` in the wing frame and the extension `e`
        /// (the model's hot loop; see `physics/strips/`). For dual numbers the kernel's partials
        /// in its six per-step inputs are chained with the inputs' derivatives:
        /// `F = F(re) + Σ_i ∂F/∂input_i · (input_i - re(input_i))`.
        #[inline(always)]
        fn segment_sums(
            polar: &Polar,
            strips: &StripColumns,
            range: Range<usize>,
            air: [Self; 2],
            omega: [Self; 3],
            extension: Self,
            profile: bool,
        ) -> [Self; 3] {
            let step = StepInputs {
                air_x: air[0].re(),
                air_z: air[1].re(),
                omega: [omega[0].re(), omega[1].re(), omega[2].re()],
                extension: extension.re(),
            };
            let sums = if profile {
                strip_sums::<true, true>(polar, strips, range, &step)
            } else {
                strip_sums::<true, false>(polar, strips, range, &step)
            };
            let mut inputs = [Self::zero(); 6];
            inputs[step_quantity::AIR_X] = air[0];
            inputs[step_quantity::AIR_Z] = air[1];
            inputs[step_quantity::OMEGA_Z_E] = omega[2] * extension;
            inputs[step_quantity::OMEGA_X_E] = omega[0] * extension;
            inputs[step_quantity::OMEGA_Y] = omega[1];
            inputs[step_quantity::EXTENSION] = extension;
            let chained = |value: f64, partials: &[f64; 6]| {
                let mut out = Self::constant(value);
                for (x, &c) in inputs.iter().zip(partials) {
                    // The real part of `x - re(x)` is exactly zero, so the value stays the kernel's.
                    out += (*x - x.re()) * c;
                }
                out
            };
            [
                chained(sums.force[0], &sums.partials[sum::FORCE_X]),
                chained(sums.force[1], &sums.partials[sum::FORCE_Z]),
                if profile {
                    chained(sums.profile, &sums.partials[sum::PROFILE])
                } else {
                    Self::zero()
                },
            ]
        }

        /// The blade pass of a type that has one of its own (for [`Gradient5`] and
        /// [`Gradient8`], the pass with hand-derived per-step derivatives where the model's settings allow it); `None`
        /// takes the generic pass.
        #[inline(always)]
        fn gradient_pass(
            _model: &Model,
            _condition: &FlightCondition,
            _wingbeat: &Wingbeat<Self>,
            _induced: [Self; 2],
            _profile: bool,
        ) -> Option<Pass<Self>> {
            None
        }
    }

    impl Kernel for f64 {
        #[inline(always)]
        fn attack_angle(y: f64, x: f64) -> f64 {
            fast_atan2(y, x)
        }

        #[inline(always)]
        fn segment_sums(
            polar: &Polar,
            strips: &StripColumns,
            range: Range<usize>,
            air: [f64; 2],
            omega: [f64; 3],
            extension: f64,
            profile: bool,
        ) -> [f64; 3] {
            let step = StepInputs {
                air_x: air[0],
                air_z: air[1],
                omega,
                extension,
            };
            let sums = if profile {
                strip_sums::<false, true>(polar, strips, range, &step)
            } else {
                strip_sums::<false, false>(polar, strips, range, &step)
            };
            [sums.force[0], sums.force[1], sums.profile]
        }
    }

    /// `atan2` of two dual numbers: the value from the fast real path, the derivative
    /// `d(atan2) = (x·dy - y·dx)/(x² + y²)`.
    #[inline(always)]
    fn dual_attack_angle<const N: usize>(y: Dual<N>, x: Dual<N>) -> Dual<N> {
        let (x0, y0) = (x.re, y.re);
        let inv = 1.0 / (x0 * x0 + y0 * y0);
        let (a, b) = (x0 * inv, y0 * inv);
        let mut eps = y.eps;
        for (e, dx) in eps.iter_mut().zip(x.eps) {
            *e = *e * a - dx * b;
        }
        Dual {
            re: fast_atan2(y0, x0),
            eps,
        }
    }

    /// The project's dual numbers: the fast `atan2`, and the hand-derived pass in `$lanes`
    /// lanes with `$mass` point-mass directions (`Model::gradient_blade_pass`) where the
    /// model's settings allow it. Five directions carry no derivative along the asymmetry, so
    /// their pass covers any fixed one; eight take the asymmetry's three lanes too.
    macro_rules! dual_kernel {
        ($number:ty, $directions:literal, $lanes:literal, $mass:literal) => {
            impl Kernel for $number {
                #[inline(always)]
                fn attack_angle(y: Self, x: Self) -> Self {
                    dual_attack_angle(y, x)
                }

                #[inline(always)]
                fn gradient_pass(
                    model: &Model,
                    condition: &FlightCondition,
                    wingbeat: &Wingbeat<Self>,
                    induced: [Self; 2],
                    profile: bool,
                ) -> Option<Pass<Self>> {
                    // Not `bool::then` with a closure: the closure would not be inlined into
                    // the caller's AVX2 and FMA build.
                    if model.has_gradient_pass() {
                        Some(model.gradient_blade_pass::<$directions, $lanes, $mass>(
                            condition, wingbeat, induced, profile,
                        ))
                    } else {
                        None
                    }
                }
            }
        };
    }
    dual_kernel!(Gradient5, 5, 8, 3);
    dual_kernel!(Gradient8, 8, 10, 4);

    impl Kernel for ReferenceGradient5 {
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
}

impl ModelNumber for f64 {
    const HAS_DERIVATIVES: bool = false;

    fn variable(x: f64, _index: usize) -> Self {
        x
    }

    fn partials(&self) -> [f64; VARIABLE_COUNT] {
        [0.0; VARIABLE_COUNT]
    }
}

/// The first `N` of the variables' derivatives, the rest zero.
fn padded<const N: usize>(eps: &[f64; N]) -> [f64; VARIABLE_COUNT] {
    let mut out = [0.0; VARIABLE_COUNT];
    out[..N].copy_from_slice(eps);
    out
}

impl ModelNumber for Gradient5 {
    const HAS_DERIVATIVES: bool = true;

    fn variable(x: f64, index: usize) -> Self {
        if index < 5 {
            Dual::variable(x, index)
        } else {
            Dual::constant(x)
        }
    }

    fn partials(&self) -> [f64; VARIABLE_COUNT] {
        padded(&self.eps)
    }
}

impl ModelNumber for Gradient8 {
    const HAS_DERIVATIVES: bool = true;

    fn variable(x: f64, index: usize) -> Self {
        Dual::variable(x, index)
    }

    fn partials(&self) -> [f64; VARIABLE_COUNT] {
        self.eps
    }
}

impl ModelNumber for ReferenceGradient5 {
    const HAS_DERIVATIVES: bool = true;

    fn variable(x: f64, index: usize) -> Self {
        if index < 5 {
            Self::from_re(x).derivative(index)
        } else {
            Self::from_re(x)
        }
    }

    fn partials(&self) -> [f64; VARIABLE_COUNT] {
        let mut out = [0.0; VARIABLE_COUNT];
        if let Some(eps) = self.eps.0.as_ref() {
            for (o, e) in out.iter_mut().zip(eps.iter()) {
                *o = *e;
            }
        }
        out
    }
}

/// num-dual's five-direction dual number: the reference [`Gradient5`] is tested against (with
/// [`crate::Model::with_reference_strip_loop`], an independent gradient).
pub type ReferenceGradient5 = DualSVec64<5>;

/// The larger of two numbers by real part (the derivative is that of the one chosen).
/// Seeds variable `index` of a five-direction gradient number with value `x`.
pub fn seed(x: f64, index: usize) -> Gradient5 {
    Gradient5::variable(x, index)
}

/// The partial derivatives of a gradient number along the wingbeat variables (zeros for a
/// constant and past the number's directions).
pub fn partials<T: ModelNumber>(x: &T) -> [f64; VARIABLE_COUNT] {
    x.partials()
}

#[cfg(test)]
mod tests {
    use super::kernel::Kernel;
    use super::*;

    #[test]
    fn the_attack_angle_carries_the_derivative_of_atan2() {
        let d = Gradient5::attack_angle(seed(0.3, 0), seed(2.0, 1));
        let p = partials(&d);
        assert!((d.re - 0.3f64.atan2(2.0)).abs() < 1e-16);
        assert!((p[0] - 2.0 / 4.09).abs() < 1e-15 && (p[1] + 0.3 / 4.09).abs() < 1e-15);
    }
}
