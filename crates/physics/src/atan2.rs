//! `atan2` for the angle of attack, faster than libm's and close to it: [`fast_atan2`] for the
//! reference strip loop and the dual numbers, and for the strip kernel [`atan2_one_division`]
//! (the reduction and the rational approximation over one common denominator) with its
//! unreduced form for the angles that need no reduction. The lowest layer of the physics with
//! the number types: it uses nothing of the model's.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// `atan2(y, x)` for angles of attack: [`atan`]'s reduction applied to `|y|/|x|` without
/// forming the ratio first (one division fewer), then the quadrant restored. Agrees with
/// `libm`'s `atan2` to a few ulp for finite arguments (tested) and is about twice as fast.
#[inline(always)]
pub(crate) fn fast_atan2(y: f64, x: f64) -> f64 {
    // Branch-free (selects only), so that it vectorises in the strip kernel.
    let (numerator, denominator, base, tail) = reduce(y, x);
    // Both zero (no relative air speed): angle 0, as libm's atan2(+0, +0).
    let t = if denominator == 0.0 {
        0.0
    } else {
        numerator / denominator
    };
    restore_quadrant(base + atan_reduced(t, tail), y, x)
}

/// The reduction of `atan(|y|/|x|)` to `base + tail + atan(n/d)` with `|n/d| ≤ 0.66` (Cody and
/// Waite's), as `(n, d, base, tail)`: selects only.
#[inline(always)]
fn reduce(y: f64, x: f64) -> (f64, f64, f64, f64) {
    let (ay, ax) = (y.abs(), x.abs());
    let big = ay > TAN_3PI_8 * ax;
    let mid = ay > REDUCE_MID * ax;
    if big {
        (-ax, ay, FRAC_PI_2, MORE_BITS)
    } else if mid {
        (ay - ax, ay + ax, FRAC_PI_4, 0.5 * MORE_BITS)
    } else {
        (ay, ax, 0.0, 0.0)
    }
}

/// `atan2(y, x)` from `r = atan(|y/x|)`: `x < 0` mirrors about pi/2, `y < 0` about 0.
#[inline(always)]
fn restore_quadrant(r: f64, y: f64, x: f64) -> f64 {
    let r = if x < 0.0 { PI - r } else { r };
    if y.is_sign_negative() { -r } else { r }
}

/// `atan2(y, x)` for a point `(x, y)` whose length is between about 1e-20 and 1e20 (the
/// strip kernel passes the relative velocity itself, `(u_z, -u_x)` in m/s; the result depends
/// only on the direction, and the powers of up to 11 formed inside stay in range):
/// [`fast_atan2`]'s reductions and approximation with the ratio and the rational function
/// merged over one common denominator, so one division instead of two. Agrees with `libm` to a
/// few ulp (tested). Its polynomials' steps are fused multiply-adds: one instruction each in the
/// strip kernel's FMA variants, a libm call elsewhere.
#[inline(always)]
pub(crate) fn atan2_one_division(y: f64, x: f64) -> f64 {
    let (n, d, base, tail) = reduce(y, x);
    restore_quadrant(base + (atan_ratio(n, d) + tail), y, x)
}

/// Whether [`atan2_one_division_unreduced`] gives [`atan2_one_division`]`(y, x)`: `x > 0` and `|y| ≤ 0.66·x`
/// (angles within ±33.4°, where the reduction and the quadrant change nothing; the strip
/// kernel's angles of attack mostly are).
#[inline(always)]
// `!(a > b)`, not `a <= b`: the negation of `reduce`'s own test, NaN included.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub(crate) fn needs_no_reduction(y: f64, x: f64) -> bool {
    // `&`, not `&&`: no branch, so that the kernel's loop vectorises.
    (x > 0.0) & !(y.abs() > REDUCE_MID * x)
}

/// [`atan2_one_division`] where [`needs_no_reduction`] holds, to the bit (tested): the same
/// approximation without the reduction's and the quadrant's selects.
#[inline(always)]
pub(crate) fn atan2_one_division_unreduced(y: f64, x: f64) -> f64 {
    // `reduce` gives `(|y|, x, 0, 0)` here, `0 + (r + 0) = r` for `r ≥ +0`, and `x > 0`
    // leaves only the sign to restore.
    let r = atan_ratio(y.abs(), x);
    if y.is_sign_negative() { -r } else { r }
}

/// `atan(n/d)` for `n ≥ 0`, `d ≥ 0`, `n/d ≤ 0.66` without forming the ratio.
#[inline(always)]
fn atan_ratio(n: f64, d: f64) -> f64 {
    // atan(t) = t + t·z·p(z)/q(z) with t = n/d, z = t²: multiplying p by d⁸ and q by d¹⁰ makes
    // both polynomials in (n², d²) and the whole n·(q + n²·p)/(d·q).
    let (nn, dd) = (n * n, d * d);
    let (d2, d3) = (dd * dd, dd * dd * dd);
    let (d4, d5) = (d2 * d2, d2 * d3);
    let p = ATAN_P[0].mul_add(nn, ATAN_P[1] * dd);
    let p = p.mul_add(nn, ATAN_P[2] * d2);
    let p = p.mul_add(nn, ATAN_P[3] * d3);
    let p = p.mul_add(nn, ATAN_P[4] * d4);
    let q = ATAN_Q[0].mul_add(dd, nn);
    let q = q.mul_add(nn, ATAN_Q[1] * d2);
    let q = q.mul_add(nn, ATAN_Q[2] * d3);
    let q = q.mul_add(nn, ATAN_Q[3] * d4);
    let q = q.mul_add(nn, ATAN_Q[4] * d5);
    let denominator = d * q;
    // Both zero (no relative air speed): angle 0, as libm's atan2(+0, +0).
    if denominator == 0.0 {
        0.0
    } else {
        n * nn.mul_add(p, q) / denominator
    }
}

/// Cephes' (4, 5) rational approximation of `atan` on `|t| ≤ 0.66`: numerator coefficients.
const ATAN_P: [f64; 5] = [
    -8.750_608_600_031_904e-1,
    -1.615_753_718_733_365e1,
    -7.500_855_792_314_705e1,
    -1.228_866_684_490_136e2,
    -6.485_021_904_942_025e1,
];
/// The denominator's (its leading coefficient is 1).
const ATAN_Q: [f64; 5] = [
    2.485_846_490_142_306e1,
    1.650_270_098_316_988_5e2,
    4.328_810_604_912_903e2,
    4.853_903_996_359_137e2,
    1.945_506_571_482_614e2,
];

/// Above `|y| = 0.66·|x|` the reduction starts (by pi/4, then by pi/2 above `tan(3·pi/8)`).
const REDUCE_MID: f64 = 0.66;
/// `tan(3·pi/8)`: above it `atan` reduces by `pi/2 - atan(1/x)`.
const TAN_3PI_8: f64 = 2.414_213_562_373_095;
/// The low part of pi/2 (pi/2 = FRAC_PI_2 + MORE_BITS).
const MORE_BITS: f64 = 6.123_233_995_736_766e-17;

/// `atan(t) + tail` for a reduced `|t| ≤ 0.66`: a (4, 5) rational minimax approximation in `t²`.
#[inline(always)]
fn atan_reduced(t: f64, tail: f64) -> f64 {
    const P: [f64; 5] = ATAN_P;
    const Q: [f64; 5] = ATAN_Q;
    let z = t * t;
    let p = (((P[0] * z + P[1]) * z + P[2]) * z + P[3]) * z + P[4];
    let q = ((((z + Q[0]) * z + Q[1]) * z + Q[2]) * z + Q[3]) * z + Q[4];
    t * (z * p / q) + t + tail
}

/// `atan(x)` (for the tests of the reductions): [`fast_atan2`] with `x = 1`, whose reduction is Cody and Waite's (to `|t| ≤ 0.66`,
/// with `atan(x) = pi/4 + atan((x-1)/(x+1))` and `pi/2 - atan(1/x)` above) and whose
/// approximation there is Cephes' (4, 5) rational one in `t²`. Accurate to about 2 ulp (tested
/// against `libm`, which also tests `fast_atan2`'s reductions in relative terms).
#[cfg(test)]
fn atan(x: f64) -> f64 {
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
        // The one-division form on the unit circle, and off it by the factors the kernel meets
        // (relative air speeds in m/s, from a crawl to far beyond flight).
        let mut worst_unit: f64 = 0.0;
        for i in 0..200_001 {
            let angle = -3.2 + 6.4 * i as f64 / 200_000.0;
            for radius in [1.0, 0.5, 2.0, 1e-6, 3e-3, 0.7, 13.6, 250.0, 1e4] {
                let (y, x) = (angle.sin() * radius, angle.cos() * radius);
                worst_unit = worst_unit.max((atan2_one_division(y, x) - y.atan2(x)).abs());
            }
        }
        assert!(worst_unit < 2e-15, "worst difference {worst_unit:e}");
        // The direct form is the general one to the bit wherever it applies, up to its edge.
        let mut direct = 0;
        for i in 0..100_001 {
            let angle = -0.6 + 1.2 * i as f64 / 100_000.0;
            for radius in [1.0, 3e-3, 13.6, 1e4] {
                let (y, x) = (angle.sin() * radius, angle.cos() * radius);
                for (y, x) in [(y, x), (REDUCE_MID * x, x), (-REDUCE_MID * x, x)] {
                    if needs_no_reduction(y, x) {
                        direct += 1;
                        assert_eq!(
                            atan2_one_division_unreduced(y, x).to_bits(),
                            atan2_one_division(y, x).to_bits()
                        );
                    }
                }
            }
        }
        assert!(direct > 800_000, "{direct} direct points");
        for (y, x) in [(0.0, 1.0), (-0.0, 1.0), (0.0, 1e-300), (-1e-301, 1e-300)] {
            assert!(needs_no_reduction(y, x));
            assert_eq!(
                atan2_one_division_unreduced(y, x).to_bits(),
                atan2_one_division(y, x).to_bits()
            );
        }
        assert!(!needs_no_reduction(0.0, 0.0) && !needs_no_reduction(0.1, -1.0));
        assert!(!needs_no_reduction(0.67, 1.0) && needs_no_reduction(0.66, 1.0));
        assert_eq!(atan2_one_division(0.0, 0.0), 0.0);
        assert_eq!(atan2_one_division(0.0, -1.0), PI);
        assert!((atan(1e300) - FRAC_PI_2).abs() < 1e-16);
    }
}
