//! The number type the model is written over: plain `f64` for speed, or a forward-mode dual
//! number (num-dual's `DualSVec64<5>`) for exact gradients with respect to the five variables.

use crate::physics::polar::Polar;
use crate::physics::strips::{StepInputs, StripColumns, input, strip_sums};
use num_dual::{DualNum, DualSVec64};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
use std::ops::Range;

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
    /// `atan2(y, x)` for the angle of attack (see [`fast_atan2`]).
    fn attack_angle(y: Self, x: Self) -> Self;
    /// The summed forces `[x, z]` (wing frame) of strips `range` at one time step, from the air
    /// velocity `(air_x, air_z)` and the angular velocity `omega` in the wing frame and the
    /// extension `e` (the model's hot loop; see `physics/strips.rs`).
    #[doc(hidden)]
    fn segment_forces(
        polar: &Polar,
        strips: &StripColumns,
        range: Range<usize>,
        air: [Self; 2],
        omega: [Self; 3],
        extension: Self,
    ) -> [Self; 2];
}

impl Real for f64 {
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

impl<const N: usize> Real for DualSVec64<N> {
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
            air_x: air[0].re,
            air_z: air[1].re,
            omega: [omega[0].re, omega[1].re, omega[2].re],
            extension: extension.re,
        };
        let sums = strip_sums::<true>(polar, strips, range, &step);
        // Chain rule: each force is its value plus Σ_i ∂F/∂input_i · d(input_i).
        let mut inputs = [Self::from_re(0.0); 6];
        inputs[input::AIR_X] = air[0];
        inputs[input::AIR_Z] = air[1];
        inputs[input::OMEGA_Z_E] = omega[2] * extension;
        inputs[input::OMEGA_X_E] = omega[0] * extension;
        inputs[input::OMEGA_Y] = omega[1];
        inputs[input::EXTENSION] = extension;
        let combine = |f: usize| {
            let mut total = Self::from_re(sums.force[f]);
            for (x, &c) in inputs.iter().zip(&sums.partials[f]) {
                total += (*x - x.re) * c;
            }
            total.re = sums.force[f];
            total
        };
        [combine(0), combine(1)]
    }
}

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

/// `atan2(y, x)` for angles of attack: [`atan`]'s reduction applied to `|y|/|x|` without
/// forming the ratio first (one division fewer), then the quadrant restored. Agrees with
/// `libm`'s `atan2` to a few ulp for finite arguments (tested) and is about twice as fast.
#[inline(always)]
pub fn fast_atan2(y: f64, x: f64) -> f64 {
    // Branch-free (selects only), so that it vectorises in the strip kernel.
    let (ay, ax) = (y.abs(), x.abs());
    let big = ay > TAN_3PI_8 * ax;
    let mid = ay > 0.66 * ax;
    let numerator = if big {
        -ax
    } else if mid {
        ay - ax
    } else {
        ay
    };
    let denominator = if big {
        ay
    } else if mid {
        ay + ax
    } else {
        ax
    };
    // Both zero (no relative air speed): angle 0, as libm's atan2(+0, +0).
    let t = if denominator == 0.0 {
        0.0
    } else {
        numerator / denominator
    };
    let base = if big {
        FRAC_PI_2
    } else if mid {
        FRAC_PI_4
    } else {
        0.0
    };
    let tail = if big {
        MORE_BITS
    } else if mid {
        0.5 * MORE_BITS
    } else {
        0.0
    };
    // atan(|y/x|), then the quadrant: x < 0 mirrors about pi/2, y < 0 about 0.
    let r = base + atan_reduced(t, tail);
    let r = if x < 0.0 { PI - r } else { r };
    if y.is_sign_negative() { -r } else { r }
}

/// `tan(3·pi/8)`: above it `atan` reduces by `pi/2 - atan(1/x)`.
const TAN_3PI_8: f64 = 2.414_213_562_373_095;
/// The low part of pi/2 (pi/2 = FRAC_PI_2 + MORE_BITS).
const MORE_BITS: f64 = 6.123_233_995_736_766e-17;

/// `atan(t) + tail` for a reduced `|t| ≤ 0.66`: a (4, 5) rational minimax approximation in `t²`.
#[inline(always)]
fn atan_reduced(t: f64, tail: f64) -> f64 {
    const P: [f64; 5] = [
        -8.750_608_600_031_904e-1,
        -1.615_753_718_733_365e1,
        -7.500_855_792_314_705e1,
        -1.228_866_684_490_136e2,
        -6.485_021_904_942_025e1,
    ];
    const Q: [f64; 5] = [
        2.485_846_490_142_306e1,
        1.650_270_098_316_988_5e2,
        4.328_810_604_912_903e2,
        4.853_903_996_359_137e2,
        1.945_506_571_482_614e2,
    ];
    let z = t * t;
    let p = (((P[0] * z + P[1]) * z + P[2]) * z + P[3]) * z + P[4];
    let q = ((((z + Q[0]) * z + Q[1]) * z + Q[2]) * z + Q[3]) * z + Q[4];
    t * (z * p / q) + t + tail
}

/// `atan(x)`: [`fast_atan2`] with `x = 1`, whose reduction is Cody and Waite's (to `|t| ≤ 0.66`,
/// with `atan(x) = pi/4 + atan((x-1)/(x+1))` and `pi/2 - atan(1/x)` above) and whose
/// approximation there is Cephes' (4, 5) rational one in `t²`. Accurate to about 2 ulp (tested
/// against `libm`, which also tests `fast_atan2`'s reductions in relative terms).
#[inline(always)]
pub fn atan(x: f64) -> f64 {
    fast_atan2(x, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_atan2_agrees_with_libm() {
        let mut worst: f64 = 0.0;
        for i in 0..20001 {
            let angle = -3.2 + 6.4 * i as f64 / 20000.0;
            let (y, x) = (angle.sin() * 7.3, angle.cos() * 7.3);
            worst = worst.max((fast_atan2(y, x) - y.atan2(x)).abs());
        }
        assert!(worst < 2e-15, "worst difference {worst:e}");
        // atan itself, relative to libm, over its three reduction ranges and both signs.
        let mut worst_relative: f64 = 0.0;
        for i in 0..200_001 {
            let x = -40.0 + 80.0 * i as f64 / 200_000.0;
            let exact = x.atan();
            if exact != 0.0 {
                worst_relative = worst_relative.max(((atan(x) - exact) / exact).abs());
            }
        }
        assert!(
            worst_relative < 5e-16,
            "worst relative difference {worst_relative:e}"
        );
        assert_eq!(atan(0.0), 0.0);
        assert!((atan(1e300) - FRAC_PI_2).abs() < 1e-16);
        let d = Gradient5::attack_angle(seed(0.3, 0), seed(2.0, 1));
        let p = partials(&d);
        assert!((d.re - 0.3f64.atan2(2.0)).abs() < 1e-16);
        assert!((p[0] - 2.0 / 4.09).abs() < 1e-15 && (p[1] + 0.3 / 4.09).abs() < 1e-15);
    }
}
