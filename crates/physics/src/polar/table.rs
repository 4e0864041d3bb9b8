//! The strip kernel's view of the polar: the low-angle table laid out for a branch-free lookup
//! of a whole block of strips, the blend with the high-angle model by selects, and the
//! block arrays the kernel passes (docs/model.md section 4).

use super::spline::Spline;
use super::{BLEND_BAND_RAD, HighAngle, Section};

/// The low-angle table laid out for the strip kernel (where the alpha and Reynolds grids are
/// both uniform): one row per Reynolds interval and alpha slot holding the cubic coefficients of
/// lift and drag at the interval's lower Reynolds number and their change to the upper one. The
/// slots are the knot intervals plus one linear extension below the table and one above, so a
/// lookup is two clamped floors and one row: no search and no branch.
///
/// A row is ordered by power of the angle offset, the four [`quantity`] side by side
/// (`row[power][quantity]`), so that a strip's four cubics are one four-wide Horner scheme on
/// the row as it lies in memory: no transpose of rows into columns.
#[derive(Debug, Clone)]
pub(super) struct Lookup {
    lo: f64,
    hi: f64,
    inverse_step: f64,
    /// Knot intervals plus the two extensions.
    slots: usize,
    /// The alpha spacing.
    step: f64,
    /// Lowest and highest tabulated Reynolds number.
    reynolds_first: f64,
    reynolds_last: f64,
    /// `1 / ` the Reynolds spacing (0 for a single table).
    inverse_reynolds_step: f64,
    /// Reynolds intervals (1 for a single table).
    intervals: usize,
    /// The Reynolds spacing (0 for a single table).
    reynolds_step: f64,
    /// Per `interval·slots + slot`, the `[value, slope, curvature/2, third/6]` rows of the four
    /// [`quantity`]: `rows[r][power][quantity]`.
    rows: Vec<Row>,
}

/// One row of the kernel table, `row[power][quantity]`, on a 64-byte boundary (so each power
/// is a 32-byte aligned vector).
pub(crate) type Row = Aligned<[[f64; 4]; 4]>;

/// The four quantities of a kernel table row, in the order a row holds them.
mod quantity {
    /// Lift at the interval's lower Reynolds number.
    pub const LIFT: usize = 0;
    /// Drag at the lower Reynolds number.
    pub const DRAG: usize = 1;
    /// Lift's change to the upper Reynolds number.
    pub const LIFT_CHANGE: usize = 2;
    /// Drag's change to the upper Reynolds number.
    pub const DRAG_CHANGE: usize = 3;
}

impl Lookup {
    /// The table of `sections` on the uniform grid `alpha_rad`, if their Reynolds numbers are
    /// uniformly spaced too (else the kernel keeps the general lookup).
    pub(super) fn new(alpha_rad: &[f64], sections: &[Section]) -> Option<Self> {
        let reynolds: Vec<f64> = sections.iter().map(|s| s.reynolds).collect();
        let intervals = reynolds.len().saturating_sub(1).max(1);
        let reynolds_step = if reynolds.len() > 1 {
            reynolds[1] - reynolds[0]
        } else {
            0.0
        };
        // The kernel computes each interval's lower Reynolds number as `first + k·step`, so the
        // table must be uniform to rounding (else the general lookup serves).
        let uniform = reynolds
            .iter()
            .enumerate()
            .all(|(k, &r)| (r - (reynolds[0] + k as f64 * reynolds_step)).abs() <= 1e-12 * r.abs());
        if !uniform {
            return None;
        }
        let knots = alpha_rad.len();
        let (lo, hi) = (alpha_rad[0], alpha_rad[knots - 1]);
        let slots = knots + 1;
        let step = alpha_rad[1] - alpha_rad[0];
        // One coefficient's four numbers in `slot` of `spline`, about the knot the slot starts
        // at, then re-expanded about the origin the kernel computes ([`slot_origin`]; the grid
        // is uniform only to 1e-9, so the two can differ).
        let cubic = |spline: &Spline, slot: usize| -> [f64; 4] {
            let (knot, c) = if slot == 0 {
                (lo, [spline.start.0, spline.start.1, 0.0, 0.0])
            } else if slot == slots - 1 {
                (hi, [spline.end.0, spline.end.1, 0.0, 0.0])
            } else {
                (alpha_rad[slot - 1], spline.coefficients[slot - 1])
            };
            let h = slot_origin(lo, step, slot as f64, (slots - 1) as f64) - knot;
            [
                ((c[3] * h + c[2]) * h + c[1]) * h + c[0],
                (3.0 * c[3] * h + 2.0 * c[2]) * h + c[1],
                3.0 * c[3] * h + c[2],
                c[3],
            ]
        };
        let mut rows = Vec::with_capacity(intervals * slots);
        for k in 0..intervals {
            let lower = &sections[k];
            let upper = sections.get(k + 1).unwrap_or(lower);
            for slot in 0..slots {
                let (lift, drag) = (cubic(&lower.lift, slot), cubic(&lower.drag, slot));
                let (lift_up, drag_up) = (cubic(&upper.lift, slot), cubic(&upper.drag, slot));
                let row = std::array::from_fn(|power| {
                    let mut at = [0.0; 4];
                    at[quantity::LIFT] = lift[power];
                    at[quantity::DRAG] = drag[power];
                    at[quantity::LIFT_CHANGE] = lift_up[power] - lift[power];
                    at[quantity::DRAG_CHANGE] = drag_up[power] - drag[power];
                    at
                });
                rows.push(Aligned(row));
            }
        }
        Some(Self {
            lo,
            hi,
            inverse_step: 1.0 / step,
            step,
            slots,
            reynolds_first: reynolds[0],
            reynolds_last: reynolds[reynolds.len() - 1],
            inverse_reynolds_step: if reynolds_step > 0.0 {
                1.0 / reynolds_step
            } else {
                0.0
            },
            intervals,
            reynolds_step,
            rows,
        })
    }

    /// The same table with lift and drag multiplied (the coefficients are linear in the data).
    pub(super) fn scaled(&self, lift: f64, drag: f64) -> Self {
        let mut out = self.clone();
        let mut factor = [0.0; 4];
        factor[quantity::LIFT] = lift;
        factor[quantity::LIFT_CHANGE] = lift;
        factor[quantity::DRAG] = drag;
        factor[quantity::DRAG_CHANGE] = drag;
        for row in &mut out.rows {
            for power in row.iter_mut() {
                for (x, f) in power.iter_mut().zip(factor) {
                    *x *= f;
                }
            }
        }
        out
    }

    /// `(cl, cd)` of a block of strips and, with `PARTIALS`, their partials in alpha and Re:
    /// the model of [`Polar::coefficients_with`], its branches taken by selects and its indices
    /// clamped into the table, so that the loops have no branch (the index pass and the blend
    /// pass vectorise across strips, the cubics within a strip's row).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn block<const PARTIALS: bool, const B: usize, C: RowCubics>(
        &self,
        cubics: C,
        high_angle: &HighAngle,
        alpha: &[f64; B],
        reynolds: &[f64; B],
        velocity: &BlockVelocity<'_, B>,
        out: &mut BlockCoefficients<B>,
        partials: &mut BlockPartials<B>,
    ) {
        // A block wholly inside the table (half of them in cruise, few in hover) skips the
        // blend with the high-angle model, whose select would take the table's values anyway.
        let (lo, hi) = (self.lo, self.hi);
        let inside = alpha
            .iter()
            .fold(true, |all, &a| all & (a >= lo) & (a <= hi));
        if inside {
            self.block_in::<PARTIALS, true, B, C>(
                cubics, high_angle, alpha, reynolds, velocity, out, partials,
            )
        } else {
            self.block_in::<PARTIALS, false, B, C>(
                cubics, high_angle, alpha, reynolds, velocity, out, partials,
            )
        }
    }

    /// [`Lookup::block`] with `INSIDE`: every angle is known to lie in the table.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn block_in<const PARTIALS: bool, const INSIDE: bool, const B: usize, C: RowCubics>(
        &self,
        cubics: C,
        high_angle: &HighAngle,
        alpha: &[f64; B],
        reynolds: &[f64; B],
        velocity: &BlockVelocity<'_, B>,
        out: &mut BlockCoefficients<B>,
        partials: &mut BlockPartials<B>,
    ) {
        let last_slot = (self.slots - 1) as f64;
        let last_interval = (self.intervals - 1) as f64;
        let inv_band = 1.0 / BLEND_BAND_RAD;
        let mut index = Aligned([0u32; B]);
        let mut offset = Aligned([0.0; B]);
        let mut fraction = Aligned([0.0; B]);
        for i in 0..B {
            let (a, re) = (alpha[i], reynolds[i]);
            // `max` then `min` also send NaN to slot 0, so the index is always in the table.
            let slot = (((a - self.lo) * self.inverse_step).floor() + 1.0)
                .max(0.0)
                .min(last_slot);
            let k = ((re - self.reynolds_first) * self.inverse_reynolds_step)
                .floor()
                .max(0.0)
                .min(last_interval);
            // The slot's origin and the interval's lower Reynolds number from the uniform grids
            // (computed in this vectorised pass, not loaded strip by strip).
            let origin = slot_origin(self.lo, self.step, slot, last_slot);
            let reynolds_at = self.reynolds_first + k * self.reynolds_step;
            // SAFETY: a whole number clamped into [0, intervals·slots), which fits a u32 (more
            // would be 2^32 rows of 128 bytes).
            index[i] = unsafe { (k * self.slots as f64 + slot).to_int_unchecked::<u32>() };
            offset[i] = a - origin;
            fraction[i] = ((re - reynolds_at) * self.inverse_reynolds_step).clamp(0.0, 1.0);
        }
        // Strip by strip, the four cubics of its row as one four-wide Horner scheme (the row's
        // four loads are whole vectors), then the Reynolds interpolation: the low-angle values
        // and, with `PARTIALS`, their alpha slopes and the raw Reynolds changes, which the blend
        // pass below finishes.
        for i in 0..B {
            // SAFETY: every index is in the table (clamped above).
            let row = unsafe { self.rows.get_unchecked(index[i] as usize) };
            let at = cubics.at::<PARTIALS>(row, offset[i], fraction[i]);
            out.cl[i] = at.low[0];
            out.cd[i] = at.low[1];
            if PARTIALS {
                partials.cl_alpha[i] = at.low_slope[0];
                partials.cd_alpha[i] = at.low_slope[1];
                partials.cl_reynolds[i] = at.change[0];
                partials.cd_reynolds[i] = at.change[1];
            }
        }
        if INSIDE && !PARTIALS {
            // The table's values are the coefficients.
            return;
        }
        for i in 0..B {
            let (a, re) = (alpha[i], reynolds[i]);
            let low = [out.cl[i], out.cd[i]];
            // Smoothstep weight of the low-angle model: 1 in the table, 0 past the blend bands.
            let above = (a - self.hi) * inv_band;
            let below = (self.lo - a) * inv_band;
            let s = above.max(below).clamp(0.0, 1.0);
            let inside = INSIDE || s == 0.0;
            let weight = (-(s * s)).mul_add(s.mul_add(-2.0, 3.0), 1.0);
            let (sin_2a, cos_2a) = velocity.double_angle(i);
            let (trig, trig_slope) = high_angle.fused_with_slopes(sin_2a, cos_2a);
            let value = [0, 1].map(|c| {
                let blended = (low[c] - trig[c]).mul_add(weight, trig[c]);
                if inside { low[c] } else { blended }
            });
            out.cl[i] = value[0];
            out.cd[i] = value[1];
            if PARTIALS {
                let low_slope = [partials.cl_alpha[i], partials.cd_alpha[i]];
                let change = [partials.cl_reynolds[i], partials.cd_reynolds[i]];
                let ds = if above > 0.0 { inv_band } else { -inv_band };
                let d_weight = -(6.0 * s - 6.0 * s * s) * ds;
                // The clamped Reynolds ends have no slope.
                let interpolated = re > self.reynolds_first && re < self.reynolds_last;
                let per_reynolds = if interpolated {
                    self.inverse_reynolds_step * weight
                } else {
                    0.0
                };
                let d_alpha = [0, 1].map(|c| {
                    let gap = low[c] - trig[c];
                    let blended = gap.mul_add(
                        d_weight,
                        (low_slope[c] - trig_slope[c]).mul_add(weight, trig_slope[c]),
                    );
                    if inside { low_slope[c] } else { blended }
                });
                partials.cl_alpha[i] = d_alpha[0];
                partials.cd_alpha[i] = d_alpha[1];
                partials.cl_reynolds[i] = change[0] * per_reynolds;
                partials.cd_reynolds[i] = change[1] * per_reynolds;
            }
        }
    }
}
/// A strip's four cubics of a kernel table row at its angle offset, mixed across the Reynolds
/// interval (`[lift, drag]` each).
#[derive(Debug, Clone, Copy)]
pub(crate) struct RowAt {
    /// The low-angle coefficients.
    pub low: [f64; 2],
    /// Their slopes in alpha (with `SLOPE`, else zero).
    pub low_slope: [f64; 2],
    /// Their change across the Reynolds interval (with `SLOPE`, else zero).
    pub change: [f64; 2],
}

/// How the strip kernel evaluates a strip's row ([`RowAt`]): the four quantities of each power
/// lie side by side, so the four cubics are one four-wide Horner scheme. The arithmetic is the
/// same in every implementation (the same bits).
pub(crate) trait RowCubics: Copy {
    /// The row's cubics at angle offset `dx`, mixed at Reynolds fraction `t`; their slopes and
    /// changes with `SLOPE`.
    fn at<const SLOPE: bool>(self, row: &Row, dx: f64, t: f64) -> RowAt;
}

/// In plain code (the kernel's plain variant).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PlainCubics;

impl RowCubics for PlainCubics {
    #[inline(always)]
    fn at<const SLOPE: bool>(self, row: &Row, dx: f64, t: f64) -> RowAt {
        use quantity::{DRAG, DRAG_CHANGE, LIFT, LIFT_CHANGE};
        let horner = |a: [f64; 4], b: [f64; 4]| -> [f64; 4] {
            std::array::from_fn(|q| a[q].mul_add(dx, b[q]))
        };
        let mix = |v: [f64; 4]| {
            [
                v[LIFT_CHANGE].mul_add(t, v[LIFT]),
                v[DRAG_CHANGE].mul_add(t, v[DRAG]),
            ]
        };
        let v = horner(horner(horner(row[3], row[2]), row[1]), row[0]);
        let mut out = RowAt {
            low: mix(v),
            low_slope: [0.0; 2],
            change: [0.0; 2],
        };
        if SLOPE {
            let slope = horner(row[3].map(|c| 3.0 * c), row[2].map(|c| 2.0 * c));
            out.low_slope = mix(horner(slope, row[1]));
            out.change = [v[LIFT_CHANGE], v[DRAG_CHANGE]];
        }
        out
    }
}

/// With AVX2 and FMA: one 256-bit vector per power, so a strip's row is four aligned loads and
/// its cubics three fused multiply-adds (the slopes two more). Written with intrinsics because
/// the plain code, compiled for AVX2, is vectorised across strips instead, with four scalar
/// loads and three inserts per vector of one power.
#[cfg(target_arch = "x86_64")]
#[derive(Debug, Clone, Copy)]
pub(crate) struct Avx2Cubics(());

#[cfg(target_arch = "x86_64")]
impl Avx2Cubics {
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    pub(crate) unsafe fn new() -> Self {
        Self(())
    }
}

#[cfg(target_arch = "x86_64")]
impl RowCubics for Avx2Cubics {
    #[inline(always)]
    fn at<const SLOPE: bool>(self, row: &Row, dx: f64, t: f64) -> RowAt {
        use std::arch::x86_64::{
            __m256d, _mm_fmadd_pd, _mm_set1_pd, _mm_storeu_pd, _mm256_castpd256_pd128,
            _mm256_extractf128_pd, _mm256_fmadd_pd, _mm256_load_pd, _mm256_mul_pd, _mm256_set1_pd,
        };
        const { assert!(quantity::LIFT == 0 && quantity::DRAG == 1) };
        const { assert!(quantity::LIFT_CHANGE == 2 && quantity::DRAG_CHANGE == 3) };
        // SAFETY: a value of this type exists only where the CPU has AVX2 and FMA (its
        // constructor's contract); each power of a `Row` is 32 bytes at a 32-byte offset of a
        // 64-byte aligned value (its type's alignment), so the aligned loads are aligned.
        unsafe {
            let power = |k: usize| _mm256_load_pd(row.0[k].as_ptr());
            let x = _mm256_set1_pd(dx);
            let tt = _mm_set1_pd(t);
            // `[lift, drag] + t·[lift change, drag change]`, and the changes.
            let mix = |v: __m256d| -> ([f64; 2], [f64; 2]) {
                let (low, change) = (_mm256_castpd256_pd128(v), _mm256_extractf128_pd::<1>(v));
                let (mut mixed, mut changes) = ([0.0; 2], [0.0; 2]);
                _mm_storeu_pd(mixed.as_mut_ptr(), _mm_fmadd_pd(change, tt, low));
                _mm_storeu_pd(changes.as_mut_ptr(), change);
                (mixed, changes)
            };
            let v = _mm256_fmadd_pd(power(3), x, power(2));
            let v = _mm256_fmadd_pd(_mm256_fmadd_pd(v, x, power(1)), x, power(0));
            let (low, change) = mix(v);
            let mut out = RowAt {
                low,
                low_slope: [0.0; 2],
                change: [0.0; 2],
            };
            if SLOPE {
                let slope = _mm256_fmadd_pd(
                    _mm256_mul_pd(power(3), _mm256_set1_pd(3.0)),
                    x,
                    _mm256_mul_pd(power(2), _mm256_set1_pd(2.0)),
                );
                out.low_slope = mix(_mm256_fmadd_pd(slope, x, power(1))).0;
                out.change = change;
            }
            out
        }
    }
}

/// Where the kernel table's alpha slot `slot` (a whole number in `[0, last_slot]`) is measured
/// from: `lo` for the extension below the table and the first knot interval, then one grid step
/// per slot, the last (the extension above) starting at the last knot. The table is built about
/// these origins and the kernel computes them, so both call this.
#[inline(always)]
fn slot_origin(lo: f64, step: f64, slot: f64, last_slot: f64) -> f64 {
    lo + (slot - 1.0).max(0.0).min(last_slot - 1.0) * step
}

/// A value on a 64-byte boundary: the strip kernel's scratch arrays are written and read as
/// whole AVX-512 vectors, and a vector that straddles two cache lines costs two accesses (the
/// stack guarantees only 16-byte alignment).
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(64))]
pub(crate) struct Aligned<T>(pub T);

impl<T> std::ops::Deref for Aligned<T> {
    type Target = T;
    #[inline(always)]
    fn deref(&self) -> &T {
        &self.0
    }
}

impl<T> std::ops::DerefMut for Aligned<T> {
    #[inline(always)]
    fn deref_mut(&mut self) -> &mut T {
        &mut self.0
    }
}

/// The relative velocity of a block of strips, `(u_x, u_z)`: the kernel forms `sin 2α` and
/// `cos 2α` from it only where an angle lies outside the table (in the blend bands and beyond),
/// since `cos α = -u_x/q` and `sin α = u_z/q` give the double angle without trigonometry.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BlockVelocity<'a, const B: usize> {
    /// `u_x`, m/s.
    pub u_x: &'a [f64; B],
    /// `u_z`, m/s.
    pub u_z: &'a [f64; B],
}

impl<const B: usize> BlockVelocity<'_, B> {
    /// `(sin 2α, cos 2α)` of strip `i`; `(0, 0)` for no velocity.
    #[inline(always)]
    pub(crate) fn double_angle(&self, i: usize) -> (f64, f64) {
        let (ux, uz) = (self.u_x[i], self.u_z[i]);
        // `1/q²` here, not in the kernel's velocity pass, which then needs it only for partials.
        let inv = inverse_speed_squared(ux, uz);
        (-(ux * uz * 2.0) * inv, ux.mul_add(ux, -(uz * uz)) * inv)
    }
}

/// `q² = u_x² + u_z²` of a strip's relative velocity, the one expression every pass of the
/// strip kernel forms it by (so that its `q`, `1/q²` and double angle agree to the bit).
#[inline(always)]
pub(crate) fn speed_squared(ux: f64, uz: f64) -> f64 {
    ux.mul_add(ux, uz * uz)
}

/// `1/q²` ([`speed_squared`]), zero for no velocity (the kernel's lanes past a segment's end),
/// so that every lane stays finite.
#[inline(always)]
pub(crate) fn inverse_speed_squared(ux: f64, uz: f64) -> f64 {
    let q2 = speed_squared(ux, uz);
    if q2 > 0.0 { q2.recip() } else { 0.0 }
}

/// Lift and drag coefficients of a block of strips (structure of arrays, for the strip kernel;
/// on a 64-byte boundary, see [`Aligned`]).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
pub(crate) struct BlockCoefficients<const B: usize> {
    /// Lift coefficients.
    pub cl: [f64; B],
    /// Drag coefficients.
    pub cd: [f64; B],
}

impl<const B: usize> Default for BlockCoefficients<B> {
    fn default() -> Self {
        Self {
            cl: [0.0; B],
            cd: [0.0; B],
        }
    }
}

/// The partials of [`BlockCoefficients`] in alpha and Reynolds number, where asked for (apart
/// from the values, so that a value pass neither zeroes nor carries them).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
pub(crate) struct BlockPartials<const B: usize> {
    /// `dcl/dα`, per radian.
    pub cl_alpha: [f64; B],
    /// `dcd/dα`, per radian.
    pub cd_alpha: [f64; B],
    /// `dcl/dRe`.
    pub cl_reynolds: [f64; B],
    /// `dcd/dRe`.
    pub cd_reynolds: [f64; B],
}

impl<const B: usize> Default for BlockPartials<B> {
    fn default() -> Self {
        Self {
            cl_alpha: [0.0; B],
            cd_alpha: [0.0; B],
            cl_reynolds: [0.0; B],
            cd_reynolds: [0.0; B],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::Polar;
    use super::*;
    use std::f64::consts::PI;

    /// One strip of angle `alpha` at 1 m/s through [`Polar::kernel_block`], with its relative
    /// velocity as the strip kernel forms it; also `(sin 2α, cos 2α)` as the kernel forms them.
    fn kernel_strip<const PARTIALS: bool>(
        polar: &Polar,
        alpha: f64,
        reynolds: f64,
    ) -> (BlockCoefficients<1>, BlockPartials<1>, (f64, f64)) {
        let (u_x, u_z) = ([-alpha.cos()], [alpha.sin()]);
        let velocity = BlockVelocity {
            u_x: &u_x,
            u_z: &u_z,
        };
        let mut out = BlockCoefficients::<1>::default();
        let mut partials = BlockPartials::<1>::default();
        polar.kernel_block::<PARTIALS, 1, _>(
            PlainCubics,
            &[alpha],
            &[reynolds],
            &velocity,
            &mut out,
            &mut partials,
        );
        (out, partials, velocity.double_angle(0))
    }

    /// One point of [`Polar::kernel_block`], `[(cl, dcl/dα, dcl/dRe), (cd, …)]`, and the double
    /// angle it was given.
    fn kernel_point(
        polar: &Polar,
        alpha: f64,
        reynolds: f64,
    ) -> (super::super::WithPartials, (f64, f64)) {
        let (out, d, double_angle) = kernel_strip::<true>(polar, alpha, reynolds);
        let partials = [
            (out.cl[0], d.cl_alpha[0], d.cl_reynolds[0]),
            (out.cd[0], d.cd_alpha[0], d.cd_reynolds[0]),
        ];
        (partials, double_angle)
    }

    /// The values alone, from the kernel's value-only path.
    fn kernel_value(polar: &Polar, alpha: f64, reynolds: f64) -> [f64; 2] {
        let (out, _, _) = kernel_strip::<false>(polar, alpha, reynolds);
        [out.cl[0], out.cd[0]]
    }

    #[test]
    fn the_kernel_table_gives_the_general_lookup_on_every_branch() {
        for polar in [
            Polar::default_naca6409(),
            Polar::default_naca6409().scaled(1.2, 0.5),
        ] {
            assert!(polar.lookup.is_some());
            // Under Miri (slow), every 90th angle.
            let every = if cfg!(miri) { 90 } else { 1 };
            for i in (0..7201).step_by(every) {
                let alpha = -PI + 2.0 * PI * i as f64 / 7200.0;
                if alpha <= -PI {
                    continue;
                }
                for reynolds in [5e4, 1e5, 1.2e5, 1.5e5, 1.7e5, 2e5, 3e5] {
                    let (kernel, (s, c)) = kernel_point(&polar, alpha, reynolds);
                    // The model itself, in dual numbers (the partials by construction).
                    let general = polar.coefficients_and_partials(alpha, reynolds, s, c);
                    let value = kernel_value(&polar, alpha, reynolds);
                    let at = format!("alpha {alpha}, Re {reynolds}");
                    assert_eq!(value, [kernel[0].0, kernel[1].0], "{at}");
                    for c in 0..2 {
                        let (k, g) = (kernel[c], general[c]);
                        assert!((k.0 - g.0).abs() < 1e-14, "{at}");
                        assert!((k.1 - g.1).abs() < 1e-12, "{at}: {} against {}", k.1, g.1);
                        assert!((k.2 - g.2).abs() < 1e-19, "{at}: {} against {}", k.2, g.2);
                    }
                }
            }
        }
    }
}
