//! The strip loop of one time step: the innermost, hottest loop of every evaluation
//! (N·J = 12 800 strip updates per wingbeat).
//!
//! It always runs in plain `f64`. For gradients it also sums each strip force's partial
//! derivatives with respect to the six per-step quantities it depends on (the air velocity in
//! the wing frame, the angular velocity times the extension, and the extension), derived by
//! hand in `block.rs`; the caller chains those six sums with the per-step derivatives (the
//! gradient pass's hand-derived ones, or dual numbers). So the five gradient directions ride
//! through the 32 strips as six `f64` sums per summed quantity instead of as dual numbers
//! through every operation, and the result is still exact (checked against the all-dual
//! reference pass to 1e-10 in `tests/integration/model_invariants.rs`).
//!
//! This file holds the kernel's interface and its compiled variants; `block.rs` the block
//! passes they share.

mod block;

#[cfg(target_arch = "x86_64")]
use crate::polar::Avx2Cubics;
use crate::polar::{PlainCubics, Polar};
use block::strip_sums_body;

/// One blade-element strip, with everything that does not change between evaluations.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Strip {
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
pub(crate) struct StepInputs {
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
    pub(crate) const AIR_X: usize = 0;
    /// `air_z`.
    pub(crate) const AIR_Z: usize = 1;
    /// `omega_z·e` (the spanwise part of `u_x` is `omega_z·e·span`).
    pub(crate) const OMEGA_Z_E: usize = 2;
    /// `omega_x·e` (`u_z` carries `-omega_x·e·span`).
    pub(crate) const OMEGA_X_E: usize = 3;
    /// `omega_y` (`u_z` carries `omega_y·x_c`).
    pub(crate) const OMEGA_Y: usize = 4;
    /// `e` where it scales the strip area.
    pub(crate) const EXTENSION: usize = 5;
}

/// The summed strip forces of one segment `[x, z]` (wing frame), with `PROFILE` their profile
/// dissipation `Σ F_j·U_j`, and with `PARTIALS` the partial derivatives of each with respect to
/// the [`step_quantity`] quantities (`partials[sum::PROFILE]` with `PROFILE` only).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct StripSums {
    pub force: [f64; 2],
    pub profile: f64,
    pub partials: [[f64; 6]; 3],
}

/// The quantities the kernel sums, as indices of [`StripSums::partials`].
pub mod sum {
    /// The force along the wing frame's x.
    pub(crate) const FORCE_X: usize = 0;
    /// The force along its z.
    pub(crate) const FORCE_Z: usize = 1;
    /// The profile dissipation `Σ F_j·U_j = Σ ½·rho·s_j·cd_j·q_j³` (drag along the air
    /// velocity, lift across it).
    pub(crate) const PROFILE: usize = 2;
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
    pub(super) span_m: Vec<f64>,
    pub(super) control_x_m: Vec<f64>,
    pub(super) force_factor: Vec<f64>,
    pub(super) chord_per_viscosity: Vec<f64>,
    /// Always one of [`KernelVariant::available`] (set only by `new` and `with_variant`): the
    /// kernel's dispatch relies on it to run only code the CPU has the features of.
    variant: KernelVariant,
}

impl StripColumns {
    /// The columns of `strips`, each followed by one block of zeros so that the kernel can
    /// always take whole blocks, summed by the widest kernel variant.
    pub(crate) fn new(strips: &[Strip]) -> Self {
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
    pub(crate) fn with_variant(mut self, variant: KernelVariant) -> Option<Self> {
        KernelVariant::available().contains(&variant).then(|| {
            self.variant = variant;
            self
        })
    }
}

/// Strips per block of the kernel: its per-strip scratch arrays live on the stack.
pub(crate) const BLOCK: usize = 16;

/// Sums the forces of strips `range` at one time step (docs/model.md section 4):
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
pub(crate) fn strip_sums<const PARTIALS: bool, const PROFILE: bool>(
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
        // Under Miri (slow), a few steps spread over the same angles.
        let every = if cfg!(miri) { 40 } else { 1 };
        let steps = (0..200)
            .step_by(every)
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
                let plain = block::strip_sums_body::<true, true, _>(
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
