//! The strip loop of one time step: the innermost, hottest loop of every evaluation
//! (N·J = 12 800 strip updates per wingbeat).
//!
//! It always runs in plain `f64`. For gradients it also sums each strip force's partial
//! derivatives with respect to the six per-step quantities it depends on (the air velocity in the
//! wing frame, the angular velocity times the extension, and the extension), derived by hand
//! below; the caller chains those six sums with the per-step dual numbers. So the five gradient
//! directions ride through the 32 strips as six `f64` sums per force component instead of as dual
//! numbers through every operation, and the result is still exact (checked against the all-dual
//! reference pass to 1e-10 in `tests/model_invariants.rs`).

use crate::physics::polar::Polar;
use crate::physics::scalar::fast_atan2;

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
pub mod input {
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

/// The summed strip forces of one segment `[x, z]` (wing frame), and with `PARTIALS` their
/// partial derivatives with respect to the [`input`] quantities.
#[derive(Debug, Clone, Copy, Default)]
pub struct StripSums {
    pub force: [f64; 2],
    pub partials: [[f64; 6]; 2],
}

/// Sums the forces of `strips` at one time step (MODEL.md section 4):
/// `u = air - omega × q`, `F = ½·rho·q²·s·(cl·l̂ + cd·d̂)` with `d̂ = u/q`, `l̂ = (d_z, 0, -d_x)`.
#[inline(always)]
pub fn strip_sums<const PARTIALS: bool>(
    polar: &Polar,
    strips: &[Strip],
    step: &StepInputs,
) -> StripSums {
    let StepInputs {
        air_x,
        air_z,
        omega: [wx, wy, wz],
        extension: e,
    } = *step;
    let mut out = StripSums::default();
    for strip in strips {
        let span = e * strip.span_m;
        let u_x = air_x + wz * span;
        let u_z = air_z - wx * span + wy * strip.control_x_m;
        let q2 = u_x * u_x + u_z * u_z;
        let q = q2.sqrt();
        let alpha = fast_atan2(u_z, -u_x);
        let reynolds = q * strip.chord_per_viscosity;
        // cos α = -u_x/q and sin α = u_z/q give the double angle without trigonometry.
        let inv_q2 = q2.recip();
        let sin_2a = -(u_x * u_z * 2.0) * inv_q2;
        let cos_2a = (u_x * u_x - u_z * u_z) * inv_q2;
        let k = q * e * strip.force_factor;
        if !PARTIALS {
            let (cl, cd) = polar.coefficients_with(alpha, reynolds, || (sin_2a, cos_2a));
            out.force[0] += k * (cl * u_z + cd * u_x);
            out.force[1] += k * (cd * u_z - cl * u_x);
            continue;
        }
        // The coefficients with their exact partials in alpha and Re.
        let c = polar.coefficients_and_partials(alpha, reynolds, sin_2a, cos_2a);
        let [cl, cd] = c.value;
        let [cl_a, cd_a] = c.d_alpha;
        let [cl_r, cd_r] = c.d_reynolds;
        let g_x = cl * u_z + cd * u_x;
        let g_z = cd * u_z - cl * u_x;
        out.force[0] += k * g_x;
        out.force[1] += k * g_z;
        // dq/du = u/q, dα/du_x = u_z/q², dα/du_z = -u_x/q², dRe/du = (c/nu)·dq/du.
        let inv_q = q.recip();
        let (dq_x, dq_z) = (u_x * inv_q, u_z * inv_q);
        let (da_x, da_z) = (u_z * inv_q2, -u_x * inv_q2);
        let cpv = strip.chord_per_viscosity;
        let dcl_x = cl_a * da_x + cl_r * cpv * dq_x;
        let dcl_z = cl_a * da_z + cl_r * cpv * dq_z;
        let dcd_x = cd_a * da_x + cd_r * cpv * dq_x;
        let dcd_z = cd_a * da_z + cd_r * cpv * dq_z;
        let dk_x = strip.force_factor * e * dq_x;
        let dk_z = strip.force_factor * e * dq_z;
        let dfx_x = dk_x * g_x + k * (dcl_x * u_z + dcd_x * u_x + cd);
        let dfx_z = dk_z * g_x + k * (dcl_z * u_z + cl + dcd_z * u_x);
        let dfz_x = dk_x * g_z + k * (dcd_x * u_z - dcl_x * u_x - cl);
        let dfz_z = dk_z * g_z + k * (dcd_z * u_z + cd - dcl_z * u_x);
        // u_x = air_x + (wz·e)·span_m and u_z = air_z - (wx·e)·span_m + wy·x_c.
        let (s, xc) = (strip.span_m, strip.control_x_m);
        let [px, pz] = &mut out.partials;
        for (sums, d_x, d_z, g) in [(px, dfx_x, dfx_z, g_x), (pz, dfz_x, dfz_z, g_z)] {
            sums[input::AIR_X] += d_x;
            sums[input::AIR_Z] += d_z;
            sums[input::OMEGA_Z_E] += d_x * s;
            sums[input::OMEGA_X_E] -= d_z * s;
            sums[input::OMEGA_Y] += d_z * xc;
            sums[input::EXTENSION] += q * strip.force_factor * g;
        }
    }
    out
}
