//! The block passes of the strip kernel, shared by every compiled variant: the per-strip
//! values of a block of strips, its coefficients from the polar's table, and each strip's
//! force, dissipation and partials added to per-lane sums.

use super::{BLOCK, StepInputs, StripColumns, StripSums, step_quantity, sum};
use crate::atan2::{atan2_one_division, atan2_one_division_unreduced, needs_no_reduction};
use crate::polar::{
    Aligned, BlockCoefficients, BlockPartials, BlockVelocity, Polar, RowCubics,
    inverse_speed_squared, speed_squared,
};
use std::mem::MaybeUninit;
use std::ptr::addr_of_mut;

/// Sums the strips `range` at one time step with the row evaluation `cubics` (see
/// [`super::strip_sums`]).
#[inline(always)]
pub(super) fn strip_sums_body<const PARTIALS: bool, const PROFILE: bool, C: RowCubics>(
    cubics: C,
    polar: &Polar,
    strips: &StripColumns,
    range: std::ops::Range<usize>,
    step: &StepInputs,
) -> StripSums {
    if range.is_empty() {
        return StripSums::default();
    }
    let e = step.extension;
    let mut lanes = Lanes::new();
    // The per-strip values of a block, every lane written for each block (not zeroed first:
    // the compiler could not see that the zeroing was dead and made it a `memset` call).
    let mut values = MaybeUninit::uninit();
    // The polar fills every lane of the values (and with `PARTIALS` of the partials).
    let mut coefficients = BlockCoefficients::<BLOCK>::default();
    let mut partials = BlockPartials::<BLOCK>::default();
    let mut begin = range.start;
    while begin < range.end {
        let n = (range.end - begin).min(BLOCK);
        // Whole blocks of the (padded) columns; the lanes past `n` are not this segment's.
        let span_m = block_at(&strips.span_m, begin);
        let control_x = block_at(&strips.control_x_m, begin);
        let force_factor = block_at(&strips.force_factor, begin);
        let cpv = block_at(&strips.chord_per_viscosity, begin);
        let block = [span_m, control_x, force_factor, cpv];
        // A whole block (the usual case) needs no selects for lanes past the segment.
        let v = if n == BLOCK {
            BlockValues::fill::<true>(&mut values, step, block, n)
        } else {
            BlockValues::fill::<false>(&mut values, step, block, n)
        };
        let BlockValues {
            u_x,
            u_z,
            alpha,
            reynolds,
            ..
        } = v;
        // The coefficients (with their exact partials in alpha and Re) of the whole block.
        polar.kernel_block::<PARTIALS, BLOCK, C>(
            cubics,
            alpha,
            reynolds,
            &BlockVelocity { u_x, u_z },
            &mut coefficients,
            &mut partials,
        );
        // The first block starts each lane's sum (see `Lanes`).
        if begin == range.start {
            // SAFETY: a `FIRST` call has no precondition.
            unsafe {
                add_block::<PARTIALS, PROFILE, true>(
                    &mut lanes,
                    v,
                    &coefficients,
                    &partials,
                    block,
                    e,
                )
            };
        } else {
            // SAFETY: the first block of this loop made the `FIRST` call, with the same layout.
            unsafe {
                add_block::<PARTIALS, PROFILE, false>(
                    &mut lanes,
                    v,
                    &coefficients,
                    &partials,
                    block,
                    e,
                )
            };
        }
        begin += n;
    }
    let mut out = StripSums::default();
    let quantities = if PROFILE { 3 } else { 2 };
    let used = lanes_used(PARTIALS, PROFILE);
    let mut read = |sums: &[f64]| {
        out.force = [sums[0], sums[1]];
        if PROFILE {
            out.profile = sums[sum::PROFILE];
        }
        if PARTIALS {
            for (quantity, partials) in out.partials.iter_mut().take(quantities).enumerate() {
                for (input, sum) in partials.iter_mut().enumerate() {
                    *sum = sums[partial_lane(PROFILE, quantity, input)];
                }
            }
        }
    };
    // The lane count as a constant, so that the reduction is unrolled for it. SAFETY (each
    // `sums`): the range is not empty, so its first block wrote every strip of the `used`
    // lanes that the layout of `PARTIALS` and `PROFILE` fills, and `sums` reads only those.
    match used {
        2 => read(&unsafe { lanes.sums::<2>() }),
        3 => read(&unsafe { lanes.sums::<3>() }),
        14 => read(&unsafe { lanes.sums::<14>() }),
        _ => read(&unsafe { lanes.sums::<LANES>() }),
    }
    out
}

/// How many lanes of [`Lanes`] a kernel call fills: the two forces, the profile dissipation
/// with `profile`, and with `partials` the six partials of each.
const fn lanes_used(partials: bool, profile: bool) -> usize {
    let quantities = if profile { 3 } else { 2 };
    if partials { quantities * 7 } else { quantities }
}

/// The lane of quantity `quantity`'s ([`sum`]) partial in `input` ([`step_quantity`]): after the
/// quantities' own lanes.
#[inline(always)]
pub(super) const fn partial_lane(profile: bool, quantity: usize, input: usize) -> usize {
    let quantities = if profile { 3 } else { 2 };
    quantities + 6 * quantity + input
}

/// Adds a block's strip forces, with `PROFILE` their profile dissipation, and with `PARTIALS`
/// the partials of each, to the lanes' sums, which the `FIRST` block starts.
///
/// # Safety
/// Unless `FIRST`, a call with `FIRST` and the same `PARTIALS` and `PROFILE` (so the same
/// lanes) must have been made on `lanes` before.
#[inline(always)]
unsafe fn add_block<const PARTIALS: bool, const PROFILE: bool, const FIRST: bool>(
    lanes: &mut Lanes,
    v: &BlockValues,
    c: &BlockCoefficients<BLOCK>,
    dc: &BlockPartials<BLOCK>,
    columns: [&[f64; BLOCK]; 4],
    e: f64,
) {
    let BlockValues { u_x, u_z, q, k, .. } = v;
    let [span_m, control_x, force_factor, cpv] = columns;
    // Every update of this call: the same lanes as the `FIRST` call's (the same layout).
    macro_rules! lanes_update {
        ($($arg:expr),* $(,)?) => {
            // SAFETY: the caller's contract: unless `FIRST`, a `FIRST` call of the same
            // layout wrote each lane and strip this call updates.
            unsafe { lanes.update::<FIRST>($($arg),*) }
        };
    }
    if !PARTIALS {
        for i in 0..BLOCK {
            let (ux, uz, k) = (u_x[i], u_z[i], k[i]);
            let [g_x, g_z] = force_direction(c.cl[i], c.cd[i], ux, uz);
            lanes_update!(sum::FORCE_X, i, |sum| k.mul_add(g_x, sum));
            lanes_update!(sum::FORCE_Z, i, |sum| k.mul_add(g_z, sum));
            if PROFILE {
                let p = profile_dissipation(k, c.cd[i], ux, uz);
                lanes_update!(sum::PROFILE, i, |sum| sum + p);
            }
        }
        return;
    }
    // Each strip's force and its partials: arithmetic only, so this pass vectorises.
    for i in 0..BLOCK {
        let (ux, uz, k) = (u_x[i], u_z[i], k[i]);
        let (cl, cd, cl_a, cd_a) = (c.cl[i], c.cd[i], dc.cl_alpha[i], dc.cd_alpha[i]);
        let (cl_r, cd_r) = (dc.cl_reynolds[i], dc.cd_reynolds[i]);
        let [g_x, g_z] = force_direction(cl, cd, ux, uz);
        // 1/q² and 1/q (without a division of its own) here, not in the velocity pass, which
        // then has no division for the value path.
        let inv_q2 = inverse_speed_squared(ux, uz);
        let inv_q = q[i] * inv_q2;
        // dq/du = u/q, dα/du_x = u_z/q², dα/du_z = -u_x/q², dRe/du = (c/nu)·dq/du.
        let (dq_x, dq_z) = (ux * inv_q, uz * inv_q);
        let (da_x, da_z) = (uz * inv_q2, -ux * inv_q2);
        let c_nu = cpv[i];
        let (cl_q, cd_q) = (cl_r * c_nu, cd_r * c_nu);
        let dcl_x = cl_a.mul_add(da_x, cl_q * dq_x);
        let dcl_z = cl_a.mul_add(da_z, cl_q * dq_z);
        let dcd_x = cd_a.mul_add(da_x, cd_q * dq_x);
        let dcd_z = cd_a.mul_add(da_z, cd_q * dq_z);
        let dk_x = force_factor[i] * e * dq_x;
        let dk_z = force_factor[i] * e * dq_z;
        let area_speed = q[i] * force_factor[i];
        lanes_update!(sum::FORCE_X, i, |sum| k.mul_add(g_x, sum));
        lanes_update!(sum::FORCE_Z, i, |sum| k.mul_add(g_z, sum));
        // [d/du_x, d/du_z, d/de] of f_x, of f_z and (with `PROFILE`) of the dissipation
        // `k·cd·q²`, whose q² = u_x² + u_z².
        let mut d = [
            [
                dk_x.mul_add(g_x, k * dcl_x.mul_add(uz, dcd_x.mul_add(ux, cd))),
                dk_z.mul_add(g_x, k * dcl_z.mul_add(uz, dcd_z.mul_add(ux, cl))),
                area_speed * g_x,
            ],
            [
                dk_x.mul_add(g_z, k * dcd_x.mul_add(uz, (-dcl_x).mul_add(ux, -cl))),
                dk_z.mul_add(g_z, k * dcd_z.mul_add(uz, (-dcl_z).mul_add(ux, cd))),
                area_speed * g_z,
            ],
            [0.0; 3],
        ];
        if PROFILE {
            let p = profile_dissipation(k, cd, ux, uz);
            lanes_update!(sum::PROFILE, i, |sum| sum + p);
            let q2 = speed_squared(ux, uz);
            let cd_q2 = cd * q2;
            let two_k_cd = 2.0 * k * cd;
            d[sum::PROFILE] = [
                dk_x.mul_add(cd_q2, k * dcd_x * q2) + two_k_cd * ux,
                dk_z.mul_add(cd_q2, k * dcd_z * q2) + two_k_cd * uz,
                area_speed * cd_q2,
            ];
        }
        // u_x = air_x + (wz·e)·span_m and u_z = air_z - (wx·e)·span_m + wy·x_c.
        let (s, xc) = (span_m[i], control_x[i]);
        let quantities = if PROFILE { 3 } else { 2 };
        for (quantity, [d_x, d_z, d_e]) in d.into_iter().enumerate().take(quantities) {
            let l = |input| partial_lane(PROFILE, quantity, input);
            lanes_update!(l(step_quantity::AIR_X), i, |sum| sum + d_x);
            lanes_update!(l(step_quantity::AIR_Z), i, |sum| sum + d_z);
            lanes_update!(l(step_quantity::OMEGA_Z_E), i, |sum| d_x.mul_add(s, sum));
            lanes_update!(l(step_quantity::OMEGA_X_E), i, |sum| (-d_z).mul_add(s, sum));
            lanes_update!(l(step_quantity::OMEGA_Y), i, |sum| d_z.mul_add(xc, sum));
            lanes_update!(l(step_quantity::EXTENSION), i, |sum| sum + d_e);
        }
    }
}

/// A strip's profile dissipation `F·U = k·cd·q²` (`k = q·e·force_factor`, so `½·rho·s·cd·q³`):
/// the lift term of `F·U` vanishes, since lift lies across the air velocity. One expression
/// for the value and the partials passes (the same bits).
#[inline(always)]
fn profile_dissipation(k: f64, cd: f64, ux: f64, uz: f64) -> f64 {
    (k * cd) * speed_squared(ux, uz)
}

/// Per-lane running sums over a call's blocks, reduced once at the end in a fixed order, so
/// that they vectorise (taken strip by strip they would be serial chains) and every compiled
/// variant, and the value-only path, adds in the same order (same bits). The lanes are the
/// summed quantities ([`sum`]), then their partials ([`partial_lane`]). Not zeroed (a `memset`
/// per call): the first block writes each lane from a sum of `0.0`, which gives the same bits
/// as a zeroed lane.
struct Lanes(Aligned<[[MaybeUninit<f64>; BLOCK]; LANES]>);

/// The lanes of [`Lanes`]: the two forces and the profile dissipation, and their six partials
/// each.
const LANES: usize = lanes_used(true, true);

impl Lanes {
    #[inline(always)]
    fn new() -> Self {
        Self(Aligned([[MaybeUninit::uninit(); BLOCK]; LANES]))
    }

    /// Lane `lane`, strip `i` becomes `add(sum so far)`, the sum so far being `0.0` in the
    /// `FIRST` block (the indices are checked; constant after inlining, so the checks fold).
    ///
    /// # Safety
    /// Unless `FIRST`, an update with `FIRST` must have written lane `lane`, strip `i` before.
    #[inline(always)]
    unsafe fn update<const FIRST: bool>(
        &mut self,
        lane: usize,
        i: usize,
        add: impl FnOnce(f64) -> f64,
    ) {
        let slot = &mut self.0[lane][i];
        let sum = if FIRST {
            0.0
        } else {
            // SAFETY: the caller's contract: a `FIRST` update wrote this slot.
            unsafe { slot.assume_init_read() }
        };
        slot.write(add(sum));
    }

    /// The sums of the first `L` lanes over their strips, each halving pairwise in a fixed
    /// order (the same in every compiled variant): `lane[i] + lane[i + 8]`, then `+ [i + 4]`,
    /// `+ [i + 2]`, `+ [i + 1]`. The halvings go lane by lane over whole arrays, so that they are
    /// vertical vector additions (one lane's halving at a time would be vectorised across lanes,
    /// by shuffles).
    ///
    /// # Safety
    /// A first block must have written every strip of the first `L` lanes.
    #[inline(always)]
    unsafe fn sums<const L: usize>(&self) -> [f64; L] {
        const {
            assert!(
                L <= LANES && BLOCK == 16,
                "at most LANES lanes of 16 strips"
            )
        };
        // SAFETY: `MaybeUninit<f64>` has the layout of `f64`, the first `L` lanes are in bounds
        // (`L <= LANES`, checked above), and the caller's contract says they are initialised.
        let lanes = unsafe { &*self.0.as_ptr().cast::<[[f64; BLOCK]; L]>() };
        let mut eight = [[0.0; 8]; L];
        for (half, lane) in eight.iter_mut().zip(lanes) {
            for i in 0..8 {
                half[i] = lane[i] + lane[i + 8];
            }
        }
        let mut four = [[0.0; 4]; L];
        for (half, lane) in four.iter_mut().zip(&eight) {
            for i in 0..4 {
                half[i] = lane[i] + lane[i + 4];
            }
        }
        std::array::from_fn(|l| {
            let f = four[l];
            (f[0] + f[2]) + (f[1] + f[3])
        })
    }
}

/// The per-strip values of one block of the kernel (structure of arrays).
#[derive(Debug)]
struct BlockValues {
    /// The relative velocity in the wing frame, m/s.
    u_x: Aligned<[f64; BLOCK]>,
    u_z: Aligned<[f64; BLOCK]>,
    /// Its magnitude `q`.
    q: Aligned<[f64; BLOCK]>,
    /// The angle of attack, rad, and the Reynolds number.
    alpha: Aligned<[f64; BLOCK]>,
    reynolds: Aligned<[f64; BLOCK]>,
    /// `q·e·force_factor`: the strip force per unit force direction.
    k: Aligned<[f64; BLOCK]>,
}

impl BlockValues {
    /// The values of a block whose first `n` lanes are the segment's strips (`columns`: span,
    /// control point, force factor and `c/nu`). The lanes past `n` are set to zero (selects,
    /// unless `FULL`), and so is then everything they add to the sums (the polar's values
    /// there are finite). Branch-free over the whole block, so that the loops are a whole
    /// number of vectors: the relative velocity first, which tells whether every angle of the
    /// block is direct for `atan2_one_division` (no reduction and no quadrant, as for most blocks in
    /// cruise), then the rest with the angle in that form (the same bits either way).
    #[inline(always)]
    fn fill<'a, const FULL: bool>(
        slot: &'a mut MaybeUninit<Self>,
        step: &StepInputs,
        columns: [&[f64; BLOCK]; 4],
        n: usize,
    ) -> &'a Self {
        let direct = Self::velocity::<FULL>(slot, step, columns, n);
        // SAFETY: `velocity` just wrote the slot's relative velocity.
        unsafe {
            if direct {
                Self::rest::<FULL, true>(slot, step, columns, n)
            } else {
                Self::rest::<FULL, false>(slot, step, columns, n)
            }
        }
    }

    /// Writes the relative velocity; returns whether every live lane's angle is direct.
    #[inline(always)]
    fn velocity<const FULL: bool>(
        slot: &mut MaybeUninit<Self>,
        step: &StepInputs,
        columns: [&[f64; BLOCK]; 4],
        n: usize,
    ) -> bool {
        let StepInputs {
            air_x,
            air_z,
            omega: [wx, wy, wz],
            extension: e,
        } = *step;
        let [span_m, control_x, _, _] = columns;
        let [u_x, u_z, ..] = Self::fields(slot);
        // Counted as an integer `or` (a `bool` reduction kept the loop from vectorising).
        let mut not_direct = 0u64;
        for i in 0..BLOCK {
            let live = FULL || i < n;
            let span = e * span_m[i];
            let ux = wz.mul_add(span, air_x);
            let uz = wy.mul_add(control_x[i], (-wx).mul_add(span, air_z));
            not_direct |= u64::from(live & !needs_no_reduction(uz, -ux));
            let keep = |x: f64| if live { x } else { 0.0 };
            // SAFETY: lane `i < BLOCK` of each array.
            unsafe {
                u_x.add(i).write(keep(ux));
                u_z.add(i).write(keep(uz));
            }
        }
        not_direct == 0
    }

    /// Writes the rest from the velocity [`BlockValues::velocity`] wrote, the angle by
    /// [`atan2_one_division_unreduced`] if `DIRECT`, and returns the whole block.
    ///
    /// # Safety
    /// [`BlockValues::velocity`] must have written `slot`'s `u_x` and `u_z`.
    #[inline(always)]
    unsafe fn rest<'a, const FULL: bool, const DIRECT: bool>(
        slot: &'a mut MaybeUninit<Self>,
        step: &StepInputs,
        columns: [&[f64; BLOCK]; 4],
        n: usize,
    ) -> &'a Self {
        let e = step.extension;
        let [_, _, force_factor, cpv] = columns;
        let [u_x, u_z, q, alpha, reynolds, k] = Self::fields(slot);
        for i in 0..BLOCK {
            let live = FULL || i < n;
            // SAFETY: lane `i < BLOCK` of `u_x` and `u_z`, which `velocity` wrote (the
            // caller's contract).
            let (ux, uz) = unsafe { (u_x.add(i).read(), u_z.add(i).read()) };
            let qi = speed_squared(ux, uz).sqrt();
            // (cos α, sin α) = (-u_x, u_z)/q; the angle needs only the direction, so it need
            // not wait for the `sqrt`.
            let a = if DIRECT {
                atan2_one_division_unreduced(uz, -ux)
            } else {
                atan2_one_division(uz, -ux)
            };
            let ki = qi * e * force_factor[i];
            let keep = |x: f64| if live { x } else { 0.0 };
            // SAFETY: lane `i < BLOCK` of each array.
            unsafe {
                q.add(i).write(keep(qi));
                alpha.add(i).write(keep(a));
                reynolds.add(i).write(keep(qi * cpv[i]));
                k.add(i).write(keep(ki));
            }
        }
        // SAFETY: `velocity` wrote every lane of `u_x` and `u_z`, and the loop above every
        // lane of the other arrays.
        unsafe { slot.assume_init_ref() }
    }

    /// The first value of each array of the slot (raw pointers: it is not initialised yet).
    #[inline(always)]
    fn fields(slot: &mut MaybeUninit<Self>) -> [*mut f64; 6] {
        let v = slot.as_mut_ptr();
        // SAFETY: field places of the slot, no reference is made.
        unsafe {
            [
                addr_of_mut!((*v).u_x),
                addr_of_mut!((*v).u_z),
                addr_of_mut!((*v).q),
                addr_of_mut!((*v).alpha),
                addr_of_mut!((*v).reynolds),
                addr_of_mut!((*v).k),
            ]
        }
        .map(|array| array.cast::<f64>())
    }
}

/// The whole block of a (padded) strip column that starts at strip `begin`, in place.
#[inline(always)]
fn block_at(column: &[f64], begin: usize) -> &[f64; BLOCK] {
    column[begin..begin + BLOCK].try_into().expect("a block")
}

/// `(cl·u_z + cd·u_x, cd·u_z - cl·u_x)`: the strip force per `k = q·e·force_factor` (one
/// expression for the value and the partials passes, so that both give the same bits).
#[inline(always)]
fn force_direction(cl: f64, cd: f64, ux: f64, uz: f64) -> [f64; 2] {
    [cl.mul_add(uz, cd * ux), cd.mul_add(uz, -(cl * ux))]
}
