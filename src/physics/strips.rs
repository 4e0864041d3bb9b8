//! The strip loop of one time step: the innermost, hottest loop of every evaluation
//! (N·J = 12 800 strip updates per wingbeat).
//!
//! It always runs in plain `f64`. For gradients it also sums each strip force's partial
//! derivatives with respect to the six per-step quantities it depends on (the air velocity in the
//! wing frame, the angular velocity times the extension, and the extension), derived by hand
//! below; the caller chains those six sums with the per-step derivatives (the gradient pass's
//! hand-derived ones, or dual numbers). So the five gradient
//! directions ride through the 32 strips as six `f64` sums per force component instead of as dual
//! numbers through every operation, and the result is still exact (checked against the all-dual
//! reference pass to 1e-10 in `tests/integration/model_invariants.rs`).

use std::mem::MaybeUninit;
use std::ptr::addr_of_mut;

use crate::physics::atan2::{atan2_one_division, atan2_one_division_unreduced, needs_no_reduction};
#[cfg(target_arch = "x86_64")]
use crate::physics::polar::Avx2Cubics;
use crate::physics::polar::{
    Aligned, BlockCoefficients, BlockPartials, BlockVelocity, PlainCubics, Polar, RowCubics,
    inverse_speed_squared, speed_squared,
};

/// One blade-element strip, with everything that does not change between evaluations.
#[derive(Debug, Clone, Copy)]
pub struct Strip {
    /// Chord `c_j`, m.
    pub chord_m: f64,
    /// Chordwise position of the control point on the 3/4-chord line, `-c_j/2`, m.
    pub control_x_m: f64,
    /// Span position when fully extended, `eta_j·R`, m.
    pub span_m: f64,
    /// `½·rho·c_j·R/J`: the force factor of the strip when fully extended, kg/m.
    pub force_factor: f64,
    /// `c_j / nu`, so that `Re = q·chord_per_viscosity`.
    pub chord_per_viscosity: f64,
}

/// The per-step inputs of one segment's strips, in the segment's (wing) frame.
#[derive(Debug, Clone, Copy)]
pub struct StepInputs {
    /// Freestream plus induced velocity, x and z.
    pub air_x: f64,
    pub air_z: f64,
    /// Angular velocity.
    pub omega: [f64; 3],
    /// Extension `e`.
    pub extension: f64,
}

/// Indices of the six per-step quantities the strip forces depend on.
pub mod step_quantity {
    /// `air_x`.
    pub const AIR_X: usize = 0;
    /// `air_z`.
    pub const AIR_Z: usize = 1;
    /// `omega_z·e` (the spanwise part of `u_x` is `omega_z·e·span`).
    pub const OMEGA_Z_E: usize = 2;
    /// `omega_x·e` (`u_z` carries `-omega_x·e·span`).
    pub const OMEGA_X_E: usize = 3;
    /// `omega_y` (`u_z` carries `omega_y·x_c`).
    pub const OMEGA_Y: usize = 4;
    /// `e` where it scales the strip area.
    pub const EXTENSION: usize = 5;
}

/// The summed strip forces of one segment `[x, z]` (wing frame), with `PROFILE` their profile
/// dissipation `Σ F_j·U_j`, and with `PARTIALS` the partial derivatives of each with respect to
/// the [`step_quantity`] quantities (`partials[sum::PROFILE]` with `PROFILE` only).
#[derive(Debug, Clone, Copy, Default)]
pub struct StripSums {
    pub force: [f64; 2],
    pub profile: f64,
    pub partials: [[f64; 6]; 3],
}

/// The quantities the kernel sums, as indices of [`StripSums::partials`].
pub mod sum {
    /// The force along the wing frame's x.
    pub const FORCE_X: usize = 0;
    /// The force along its z.
    pub const FORCE_Z: usize = 1;
    /// The profile dissipation `Σ F_j·U_j = Σ ½·rho·s_j·cd_j·q_j³` (drag along the air
    /// velocity, lift across it).
    pub const PROFILE: usize = 2;
}

/// A compiled variant of the strip kernel. All give the same bits (tested), so the choice is
/// one of speed; the widest the CPU runs is the default.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KernelVariant {
    /// Plain code (with libm's correctly rounded `fma` where the CPU has no FMA).
    Plain,
    /// Compiled for AVX2 and FMA.
    Avx2,
    /// Compiled for AVX-512 (F, VL and DQ).
    Avx512,
}

impl KernelVariant {
    /// Every variant this CPU can run, narrowest first.
    pub fn available() -> Vec<Self> {
        let mut out = vec![Self::Plain];
        #[cfg(target_arch = "x86_64")]
        {
            if has_avx2_and_fma() {
                out.push(Self::Avx2);
            }
            if has_avx512() {
                out.push(Self::Avx512);
            }
        }
        out
    }

    /// The widest variant this CPU can run.
    pub fn widest() -> Self {
        *Self::available()
            .last()
            .expect("the plain variant runs anywhere")
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Plain => "plain",
            Self::Avx2 => "AVX2",
            Self::Avx512 => "AVX-512",
        }
    }
}

/// The strips as columns (structure of arrays), so that the per-strip arithmetic that has no
/// branches (velocities, `sqrt`, the angle of attack) vectorises; with the kernel variant that
/// sums them.
#[derive(Debug, Clone)]
pub struct StripColumns {
    span_m: Vec<f64>,
    control_x_m: Vec<f64>,
    force_factor: Vec<f64>,
    chord_per_viscosity: Vec<f64>,
    /// Always one of [`KernelVariant::available`] (set only by `new` and `with_variant`): the
    /// kernel's dispatch relies on it to run only code the CPU has the features of.
    variant: KernelVariant,
}

impl StripColumns {
    /// The columns of `strips`, each followed by one block of zeros so that the kernel can
    /// always take whole blocks, summed by the widest kernel variant.
    pub fn new(strips: &[Strip]) -> Self {
        let column = |f: fn(&Strip) -> f64| -> Vec<f64> {
            let mut c: Vec<f64> = strips.iter().map(f).collect();
            c.resize(strips.len() + BLOCK, 0.0);
            c
        };
        Self {
            span_m: column(|s| s.span_m),
            control_x_m: column(|s| s.control_x_m),
            force_factor: column(|s| s.force_factor),
            chord_per_viscosity: column(|s| s.chord_per_viscosity),
            variant: KernelVariant::widest(),
        }
    }

    /// The same columns summed by `variant`, if this CPU can run it.
    pub fn with_variant(mut self, variant: KernelVariant) -> Option<Self> {
        KernelVariant::available().contains(&variant).then(|| {
            self.variant = variant;
            self
        })
    }

    /// The kernel variant that sums them.
    pub fn variant(&self) -> KernelVariant {
        self.variant
    }
}

/// Strips per block of the kernel: its per-strip scratch arrays live on the stack.
const BLOCK: usize = 16;

/// Sums the forces of strips `range` at one time step (MODEL.md section 4):
/// `u = air - omega × q`, `F = ½·rho·q²·s·(cl·l̂ + cd·d̂)` with `d̂ = u/q`, `l̂ = (d_z, 0, -d_x)`.
///
/// Per block of strips, branch-free passes (they vectorise) form the relative velocity, its
/// magnitude and the angle of attack, then the polar's coefficients from its table (a strip's
/// four cubics as one four-wide Horner scheme on its row, with AVX2 intrinsics in the vector
/// variants; the blend with the high-angle model only for a block with an angle outside the
/// table), then each strip's force, added to per-lane sums. On x86-64 the same code is compiled
/// again for AVX2 with FMA and for AVX-512 and the widest the CPU has is chosen at run time;
/// the three give the same bits. Products that feed a sum are fused (`mul_add`: one rounding,
/// one instruction, half the latency); the plain variant, for CPUs without FMA, gets the same
/// bits from libm's correctly rounded `fma`, slowly.
#[inline]
pub fn strip_sums<const PARTIALS: bool, const PROFILE: bool>(
    polar: &Polar,
    strips: &StripColumns,
    range: std::ops::Range<usize>,
    step: &StepInputs,
) -> StripSums {
    match strips.variant {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `strips.variant` is one the CPU can run (`StripColumns`'s invariant).
        KernelVariant::Avx512 => unsafe {
            strip_sums_avx512::<PARTIALS, PROFILE>(polar, strips, range, step)
        },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        KernelVariant::Avx2 => unsafe {
            strip_sums_avx2::<PARTIALS, PROFILE>(polar, strips, range, step)
        },
        _ => strip_sums_body::<PARTIALS, PROFILE, _>(PlainCubics, polar, strips, range, step),
    }
}

/// Whether the CPU has AVX2 and FMA, the features of the kernel's AVX2 variant and of the
/// model's dual-number build (`Model::evaluate`): one check for both.
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn has_avx2_and_fma() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

/// Whether the CPU has the features of the kernel's AVX-512 variant.
#[cfg(target_arch = "x86_64")]
#[inline]
fn has_avx512() -> bool {
    std::arch::is_x86_feature_detected!("avx512f")
        && std::arch::is_x86_feature_detected!("avx512vl")
        && std::arch::is_x86_feature_detected!("avx512dq")
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512dq")]
fn strip_sums_avx512<const PARTIALS: bool, const PROFILE: bool>(
    polar: &Polar,
    strips: &StripColumns,
    range: std::ops::Range<usize>,
    step: &StepInputs,
) -> StripSums {
    // SAFETY: AVX-512F implies AVX2 and FMA.
    let cubics = unsafe { Avx2Cubics::new() };
    strip_sums_body::<PARTIALS, PROFILE, _>(cubics, polar, strips, range, step)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn strip_sums_avx2<const PARTIALS: bool, const PROFILE: bool>(
    polar: &Polar,
    strips: &StripColumns,
    range: std::ops::Range<usize>,
    step: &StepInputs,
) -> StripSums {
    // SAFETY: this variant runs only where the CPU has AVX2 and FMA.
    let cubics = unsafe { Avx2Cubics::new() };
    strip_sums_body::<PARTIALS, PROFILE, _>(cubics, polar, strips, range, step)
}

#[inline(always)]
fn strip_sums_body<const PARTIALS: bool, const PROFILE: bool, C: RowCubics>(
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
const fn partial_lane(profile: bool, quantity: usize, input: usize) -> usize {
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
    /// vertical vector additions (one lane's halving at a time was vectorised across lanes,
    /// by shuffles: 5% of a gradient evaluation's instructions).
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Strips of a made-up wing and a sweep of steps whose angles of attack cover the table,
    /// the blend bands and the trigonometric model, forward and reversed flow.
    fn strips_and_steps() -> (StripColumns, Vec<StepInputs>) {
        let strips: Vec<Strip> = (0..32)
            .map(|j| {
                let chord = 0.1 - 0.002 * j as f64;
                Strip {
                    chord_m: chord,
                    control_x_m: -0.5 * chord,
                    span_m: 0.01 * j as f64,
                    force_factor: 0.001 * chord,
                    chord_per_viscosity: chord / 1.46e-5,
                }
            })
            .collect();
        let steps = (0..200)
            .map(|k| {
                let angle = 0.1 * k as f64;
                StepInputs {
                    air_x: -12.0 * angle.cos(),
                    air_z: 9.0 * angle.sin(),
                    omega: [
                        40.0 * (1.3 * angle).sin(),
                        20.0 * angle.cos(),
                        35.0 * (0.7 * angle).cos(),
                    ],
                    extension: 0.5 + 0.5 * (0.3 * angle).sin(),
                }
            })
            .collect();
        (StripColumns::new(&strips), steps)
    }

    #[test]
    fn every_compiled_variant_gives_the_same_bits() {
        // The dispatched kernel and every variant the CPU can run against the plain one, with
        // and without partials and profile dissipation: every sum a call makes has the plain
        // variant's bits with partials and profile.
        let polar = Polar::default_naca6409();
        let (columns, steps) = strips_and_steps();
        for step in &steps {
            for range in [0..32, 0..9, 9..32] {
                let plain = strip_sums_body::<true, true, _>(
                    PlainCubics,
                    &polar,
                    &columns,
                    range.clone(),
                    step,
                );
                for (variant, [value, with_profile, with_partials, both]) in
                    compiled_variants(&polar, &columns, range, step)
                {
                    for (what, sums) in [
                        ("value", value),
                        ("profile", with_profile),
                        ("partials", with_partials),
                        ("partials and profile", both),
                    ] {
                        let at = format!("{variant}, {what}");
                        assert_eq!(
                            plain.force.map(f64::to_bits),
                            sums.force.map(f64::to_bits),
                            "{at}"
                        );
                        let (profile, partials) = match what {
                            "value" => (false, false),
                            "profile" => (true, false),
                            "partials" => (false, true),
                            _ => (true, true),
                        };
                        if profile {
                            assert_eq!(plain.profile.to_bits(), sums.profile.to_bits(), "{at}");
                        }
                        let quantities = if profile { 3 } else { 2 };
                        for q in 0..quantities * usize::from(partials) {
                            assert_eq!(
                                plain.partials[q].map(f64::to_bits),
                                sums.partials[q].map(f64::to_bits),
                                "{at}, quantity {q}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_profile_dissipation_is_the_force_times_the_air_velocity_and_its_partials_exact() {
        // `Σ F_j·U_j` formed from each strip's force and velocity (one strip per call), and
        // the partials against central differences of the value path in each input.
        let polar = Polar::default_naca6409();
        let (columns, steps) = strips_and_steps();
        for step in &steps {
            let mut direct = 0.0;
            for j in 0..32 {
                let one = strip_sums::<false, false>(&polar, &columns, j..j + 1, step);
                let span = step.extension * columns.span_m[j];
                let ux = step.omega[2].mul_add(span, step.air_x);
                let uz = step.omega[1].mul_add(
                    columns.control_x_m[j],
                    (-step.omega[0]).mul_add(span, step.air_z),
                );
                direct += one.force[0] * ux + one.force[1] * uz;
            }
            let sums = strip_sums::<true, true>(&polar, &columns, 0..32, step);
            assert!(sums.profile >= 0.0);
            assert!(
                (sums.profile - direct).abs() <= 1e-12 * sums.profile.abs().max(1e-9),
                "{} against {direct}",
                sums.profile
            );
            // The inputs as the kernel sees them: the products omega_z·e and omega_x·e are
            // inputs of their own, so they are moved with e held where it scales the area.
            let at = |input: usize, h: f64| {
                let mut s = *step;
                let e = s.extension;
                match input {
                    step_quantity::AIR_X => s.air_x += h,
                    step_quantity::AIR_Z => s.air_z += h,
                    step_quantity::OMEGA_Z_E => s.omega[2] += h / e,
                    step_quantity::OMEGA_X_E => s.omega[0] += h / e,
                    step_quantity::OMEGA_Y => s.omega[1] += h,
                    _ => {
                        // e alone, with omega·e held.
                        s.extension += h;
                        s.omega[0] *= e / s.extension;
                        s.omega[2] *= e / s.extension;
                    }
                }
                strip_sums::<false, true>(&polar, &columns, 0..32, &s).profile
            };
            for input in 0..6 {
                let h = 1e-6;
                let numeric = (at(input, h) - at(input, -h)) / (2.0 * h);
                let exact = sums.partials[sum::PROFILE][input];
                assert!(
                    (numeric - exact).abs() <= 1e-5 * exact.abs().max(1e-3 * sums.profile),
                    "input {input}: {exact} against {numeric}"
                );
            }
        }
    }

    /// The dispatched kernel and each variant this CPU can run (an AVX-512 machine tests its
    /// AVX2 variant too): `[value, value with profile, partials, partials with profile]`.
    fn compiled_variants(
        polar: &Polar,
        columns: &StripColumns,
        range: std::ops::Range<usize>,
        step: &StepInputs,
    ) -> Vec<(&'static str, [StripSums; 4])> {
        let r = || range.clone();
        let mut out = vec![(
            "dispatched",
            [
                strip_sums::<false, false>(polar, columns, r(), step),
                strip_sums::<false, true>(polar, columns, r(), step),
                strip_sums::<true, false>(polar, columns, r(), step),
                strip_sums::<true, true>(polar, columns, r(), step),
            ],
        )];
        #[cfg(target_arch = "x86_64")]
        {
            if has_avx2_and_fma() {
                // SAFETY: the CPU has AVX2 and FMA (checked just above).
                out.push(unsafe {
                    (
                        "AVX2",
                        [
                            strip_sums_avx2::<false, false>(polar, columns, r(), step),
                            strip_sums_avx2::<false, true>(polar, columns, r(), step),
                            strip_sums_avx2::<true, false>(polar, columns, r(), step),
                            strip_sums_avx2::<true, true>(polar, columns, r(), step),
                        ],
                    )
                });
            }
            if has_avx512() {
                // SAFETY: the CPU has every feature of the variant (checked just above).
                out.push(unsafe {
                    (
                        "AVX-512",
                        [
                            strip_sums_avx512::<false, false>(polar, columns, r(), step),
                            strip_sums_avx512::<false, true>(polar, columns, r(), step),
                            strip_sums_avx512::<true, false>(polar, columns, r(), step),
                            strip_sums_avx512::<true, true>(polar, columns, r(), step),
                        ],
                    )
                });
            }
        }
        out
    }
}
