//! The number type the model is written over: plain `f64` for speed, or a forward-mode dual
//! number (num-dual's `DualSVec64<5>`) for exact gradients with respect to the five variables.

use num_dual::{DualNum, DualSVec64};

/// A real number or a dual number over `f64`. Branches in the model are taken on the real part,
/// so the derivative is that of the branch taken (exact wherever the model is smooth).
pub trait Real: DualNum<Primitive = f64> + Copy + Send + Sync {
    /// The real part.
    fn value(&self) -> f64 {
        self.re()
    }
    /// A constant.
    fn constant(x: f64) -> Self {
        Self::from(x)
    }
}

impl<T: DualNum<Primitive = f64> + Copy + Send + Sync> Real for T {}

/// The gradient number type: a value and its derivatives along the five wingbeat variables.
pub type Gradient5 = DualSVec64<5>;

/// The larger of two numbers by real part (the derivative is that of the one chosen).
#[inline(always)]
pub fn max_re<T: Real>(a: T, b: T) -> T {
    if a.re() >= b.re() { a } else { b }
}

/// Seeds variable `index` of a five-direction gradient number with value `x`.
pub fn seed(x: f64, index: usize) -> Gradient5 {
    Gradient5::from_re(x).derivative(index)
}

/// The five partial derivatives of a gradient number (zeros for a constant).
pub fn partials(x: &Gradient5) -> [f64; 5] {
    let mut out = [0.0; 5];
    if let Some(eps) = x.eps.0.as_ref() {
        for (o, e) in out.iter_mut().zip(eps.iter()) {
            *o = *e;
        }
    }
    out
}
