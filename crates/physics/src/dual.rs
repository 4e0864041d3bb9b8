//! The model's gradient number: a forward-mode dual number with `N` derivative directions held
//! as a plain array.
//!
//! num-dual's `DualSVec64<N>` (kept as the tests' independent reference) stores its derivative
//! as an `Option` of a vector, so every operation first matches on two options and moves the
//! larger value. Here every number carries all `N` directions, so each operation is
//! straight-line arithmetic over arrays that the compiler vectorises (docs/speed.md compares
//! the two). Only the operations the model uses ([`Number`]) are written.

use crate::number::Number;
use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// The gradient number type: a value and its derivatives along the five wingbeat variables.
pub type Gradient5 = Dual<5>;

/// A value and its derivatives along all eight wingbeat variables (the paper's five and the
/// asymmetry's three), for problems that free the asymmetry.
pub type Gradient8 = Dual<8>;

/// A value and its derivatives along `N` directions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual<const N: usize> {
    /// The value.
    pub re: f64,
    /// The derivatives.
    pub eps: [f64; N],
}

impl<const N: usize> Dual<N> {
    /// Variable `index` with value `re` (derivative one along direction `index`).
    pub fn variable(re: f64, index: usize) -> Self {
        let mut eps = [0.0; N];
        eps[index] = 1.0;
        Self { re, eps }
    }

    /// `f(self)` given `f(re)` and `f'(re)`: the chain rule.
    #[inline(always)]
    fn chain(self, value: f64, slope: f64) -> Self {
        Self {
            re: value,
            eps: each(self.eps, |e| e * slope),
        }
    }
}

/// `f` of each derivative. A plain loop, which inlines: `array::map` and `array::from_fn` can be
/// left as calls in the per-step code.
#[inline(always)]
fn each<const N: usize>(mut a: [f64; N], f: impl Fn(f64) -> f64) -> [f64; N] {
    for x in &mut a {
        *x = f(*x);
    }
    a
}

/// `f` of each pair of derivatives (see [`each`]).
#[inline(always)]
fn pairwise<const N: usize>(mut a: [f64; N], b: [f64; N], f: impl Fn(f64, f64) -> f64) -> [f64; N] {
    for (x, y) in a.iter_mut().zip(b) {
        *x = f(*x, y);
    }
    a
}

impl<const N: usize> Number for Dual<N> {
    #[inline(always)]
    fn re(&self) -> f64 {
        self.re
    }
    #[inline(always)]
    fn constant(x: f64) -> Self {
        Self {
            re: x,
            eps: [0.0; N],
        }
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.re.sin_cos();
        (self.chain(s, c), self.chain(c, -s))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        let r = self.re.sqrt();
        self.chain(r, 0.5 / r)
    }
    #[inline(always)]
    fn recip(self) -> Self {
        let r = self.re.recip();
        self.chain(r, -r * r)
    }
    #[inline(always)]
    fn powf(self, n: f64) -> Self {
        // The value as f64's own, so that value and gradient passes agree to the bit.
        self.chain(self.re.powf(n), n * self.re.powf(n - 1.0))
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Self {
            re: self.re + b.re,
            eps: pairwise(self.eps, b.eps, |a, b| a + b),
        }
    }
}

impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        Self {
            re: self.re - b.re,
            eps: pairwise(self.eps, b.eps, |a, b| a - b),
        }
    }
}

impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    // The product rule: the derivative of a product is a sum, fused (the model evaluates dual
    // numbers in its FMA variant; the value is the plain product, `f64`'s to the bit).
    #[allow(clippy::suspicious_arithmetic_impl)]
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        Self {
            re: self.re * b.re,
            eps: pairwise(self.eps, b.eps, |da, db| da.mul_add(b.re, self.re * db)),
        }
    }
}

impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        let inv = 1.0 / b.re;
        // The quotient itself, not `self.re * inv`: the value must be `f64`'s to the bit.
        let re = self.re / b.re;
        Self {
            re,
            eps: pairwise(self.eps, b.eps, |da, db| (da - re * db) * inv),
        }
    }
}

impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self {
            re: -self.re,
            eps: each(self.eps, |e| -e),
        }
    }
}

impl<const N: usize> Add<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: f64) -> Self {
        Self {
            re: self.re + b,
            eps: self.eps,
        }
    }
}

impl<const N: usize> Sub<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, b: f64) -> Self {
        Self {
            re: self.re - b,
            eps: self.eps,
        }
    }
}

impl<const N: usize> Mul<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, b: f64) -> Self {
        Self {
            re: self.re * b,
            eps: each(self.eps, |e| e * b),
        }
    }
}

impl<const N: usize> Div<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, b: f64) -> Self {
        let inv = 1.0 / b;
        Self {
            re: self.re / b,
            eps: each(self.eps, |e| e * inv),
        }
    }
}

impl<const N: usize> AddAssign for Dual<N> {
    #[inline(always)]
    fn add_assign(&mut self, b: Self) {
        *self = *self + b;
    }
}

impl<const N: usize> SubAssign for Dual<N> {
    #[inline(always)]
    fn sub_assign(&mut self, b: Self) {
        *self = *self - b;
    }
}

impl<const N: usize> AddAssign<f64> for Dual<N> {
    #[inline(always)]
    fn add_assign(&mut self, b: f64) {
        self.re += b;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::{DualNum, DualSVec64};

    /// Each operation against num-dual's, on the same two seeded numbers.
    #[test]
    fn every_operation_matches_num_dual() {
        let (x0, y0) = (0.7, -1.9);
        let (x, y) = (Dual::<2>::variable(x0, 0), Dual::<2>::variable(y0, 1));
        let (a, b) = (
            DualSVec64::<2>::from_re(x0).derivative(0),
            DualSVec64::<2>::from_re(y0).derivative(1),
        );
        let ours = [
            x + y,
            x - y,
            x * y,
            x / y,
            -x,
            x + 2.5,
            x - 2.5,
            x * 2.5,
            x / 2.5,
            Number::sin_cos(x).0,
            Number::sin_cos(x).1,
            Number::sqrt(x),
            Number::recip(y),
        ];
        let reference = [
            a + b,
            a - b,
            a * b,
            a / b,
            -a,
            a + 2.5,
            a - 2.5,
            a * 2.5,
            a / 2.5,
            a.sin(),
            a.cos(),
            a.sqrt(),
            b.recip(),
        ];
        for (k, (o, r)) in ours.iter().zip(&reference).enumerate() {
            let eps = r.eps.0.map(|m| [m[0], m[1]]).unwrap_or([0.0; 2]);
            assert!((o.re - r.re).abs() <= 1e-15 * r.re.abs().max(1.0), "op {k}");
            for (i, (ours, theirs)) in o.eps.iter().zip(eps).enumerate() {
                assert!(
                    (ours - theirs).abs() <= 1e-15 * theirs.abs().max(1.0),
                    "op {k}, direction {i}: {ours} against {theirs}"
                );
            }
        }
        let mut z = x;
        z += y;
        z -= x;
        z += 1.0;
        assert_eq!(z, y + 1.0);
    }
}
