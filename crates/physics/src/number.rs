//! The arithmetic the physics is written over: [`Number`], for `f64` and for dual numbers (the
//! project's own [`Dual`](crate::dual::Dual) and num-dual's). The lowest layer of the
//! physics: it uses nothing of the rest. What a whole evaluation needs on top of it is
//! [`ModelNumber`](crate::ModelNumber), in the model's layer.

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// A real number or a dual number over `f64`: the arithmetic the polar and the kinematics
/// need, and no more (so that a dual type of the project's own can stand beside num-dual's).
pub trait Number:
    Copy
    + Send
    + Sync
    + std::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + AddAssign<f64>
{
    /// The real part.
    fn re(&self) -> f64;
    /// A constant.
    fn constant(x: f64) -> Self;
    /// Zero.
    fn zero() -> Self {
        Self::constant(0.0)
    }
    /// `(sin x, cos x)`.
    fn sin_cos(self) -> (Self, Self);
    /// `sqrt x`.
    fn sqrt(self) -> Self;
    /// `1 / x`.
    fn recip(self) -> Self;
    /// `x^n` for a constant `n`.
    fn powf(self, n: f64) -> Self;
}

impl Number for f64 {
    #[inline(always)]
    fn re(&self) -> f64 {
        *self
    }
    #[inline(always)]
    fn constant(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn recip(self) -> Self {
        f64::recip(self)
    }
    #[inline(always)]
    fn powf(self, n: f64) -> Self {
        f64::powf(self, n)
    }
}

/// num-dual's dual numbers: the all-dual reference the model's own gradient type is tested
/// against, and the polar's tests.
impl<const N: usize> Number for num_dual::DualSVec64<N> {
    #[inline(always)]
    fn re(&self) -> f64 {
        self.re
    }
    #[inline(always)]
    fn constant(x: f64) -> Self {
        Self::from(x)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        num_dual::DualNum::sin_cos(&self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        num_dual::DualNum::sqrt(&self)
    }
    #[inline(always)]
    fn recip(self) -> Self {
        num_dual::DualNum::recip(&self)
    }
    #[inline(always)]
    fn powf(self, n: f64) -> Self {
        num_dual::DualNum::powf(&self, n)
    }
}

/// The larger of two numbers by real part (the derivative is that of the one chosen).
#[inline(always)]
pub(crate) fn max_re<T: Number>(a: T, b: T) -> T {
    if a.re() >= b.re() { a } else { b }
}
