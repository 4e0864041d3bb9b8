//! The actuator disc (docs/model.md section 5): a uniform induced velocity from vector momentum
//! theory on a disc of the area swept by both wings.

use crate::number::{Number, max_re};

/// Disc area `A = 2·max(Phi, 1°)·R²`, m² (two sectors of angle `2·Phi`; the floor keeps a zero
/// amplitude finite).
#[inline]
pub fn disc_area_m2<T: Number>(elevation_amplitude: T, wing_length_m: f64) -> T {
    let floor = T::constant(1f64.to_radians());
    max_re(elevation_amplitude, floor) * (2.0 * wing_length_m * wing_length_m)
}

/// Induced velocity `v_i = -w·F/|F|` (wind axes `[x, z]`, m/s) for a disc of area `area` that
/// carries the mean force `force` (both wings, N) in a freestream of speed `speed`.
///
/// `w ≥ 0` solves `w²·(V² + w² + 2·V·w·F̂x) = (|F|/(2·rho·A))²`. The root is found on the real
/// parts by safeguarded Newton inside a bracket; one Newton step in `T` then carries the exact
/// derivative (the implicit-function derivative at the root).
pub fn induced_velocity<T: Number>(force: [T; 2], area: T, speed: f64, density: f64) -> [T; 2] {
    let magnitude = (force[0] * force[0] + force[1] * force[1]).sqrt();
    if magnitude.re() == 0.0 {
        return [T::zero(), T::zero()];
    }
    let direction_x = force[0] / magnitude;
    let direction_z = force[1] / magnitude;
    let scale = magnitude / (area * (2.0 * density));
    let target = scale * scale;
    let w = solve_speed(direction_x.re(), target.re(), speed);
    // residual(w) = w²·|U|² - target with |U|² = V² + w² + 2·V·w·F̂x.
    let wt = T::constant(w);
    let u2 = direction_x * (2.0 * speed * w) + (speed * speed + w * w);
    let residual = wt * wt * u2 - target;
    let slope = 2.0 * w * (speed * speed + 2.0 * w * w + 3.0 * speed * w * direction_x.re());
    let w = if slope > 0.0 {
        wt - residual / slope
    } else {
        wt
    };
    [-(w * direction_x), -(w * direction_z)]
}

/// The induced power of the disc, `-F·v_i = |F|·w`, W: the power its wake takes to carry
/// `force` (both wings, N; [`induced_velocity`] of the same arguments).
pub fn induced_power<T: Number>(force: [T; 2], area: T, speed: f64, density: f64) -> T {
    let velocity = induced_velocity(force, area, speed, density);
    -(force[0] * velocity[0] + force[1] * velocity[1])
}

/// The root `w ≥ 0` of `w²·(V² + w² + 2·V·w·a) = target` (real numbers).
fn solve_speed(a: f64, target: f64, speed: f64) -> f64 {
    if target <= 0.0 {
        return 0.0;
    }
    let g = |w: f64| w * w * (speed * speed + w * w + 2.0 * speed * w * a) - target;
    let dg = |w: f64| 2.0 * w * (speed * speed + 2.0 * w * w + 3.0 * speed * w * a);
    // For w ≥ 2V, |U| ≥ w/2, so g(hi) ≥ hi⁴/4 - target ≥ 0.
    let mut lo = 0.0;
    let mut hi = (2.0 * speed).max((4.0 * target).powf(0.25));
    // Start from the hover value (fast flight: w ≈ sqrt(target)/V).
    let hover = target.powf(0.25);
    let mut w = if speed > 0.0 {
        hover.min(target.sqrt() / speed).clamp(lo, hi)
    } else {
        hover
    };
    for _ in 0..200 {
        let value = g(w);
        if value == 0.0 {
            return w;
        }
        if value < 0.0 {
            lo = w;
        } else {
            hi = w;
        }
        let slope = dg(w);
        let mut next = if slope > 0.0 {
            w - value / slope
        } else {
            f64::NAN
        };
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - w).abs() <= 1e-15 * next.max(1e-300) {
            return next;
        }
        w = next;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_and_forward_flight_roots() {
        let area = 0.26808257310632905;
        let v = induced_velocity([0.0, 3.924], area, 0.0, 1.225);
        let expect = (3.924f64 / (2.0 * 1.225 * area)).sqrt();
        assert!((v[1] + expect).abs() < 1e-12 && v[0] == 0.0);
        // Momentum balance holds at speed: |F| = 2·rho·A·|U|·w.
        let f = [0.5, 3.9];
        let v = induced_velocity(f, 0.13, 13.6, 1.225);
        let w = (v[0] * v[0] + v[1] * v[1]).sqrt();
        let u = ((v[0] - 13.6).powi(2) + v[1] * v[1]).sqrt();
        let fm = (f[0] * f[0] + f[1] * f[1]).sqrt();
        assert!((2.0 * 1.225 * 0.13 * u * w - fm).abs() < 1e-12 * fm);
    }

    #[test]
    fn the_disc_power_is_rankine_froude_in_hover_and_glauert_in_fast_flight() {
        let (area, rho) = (0.26, 1.225);
        // Hover: P = T^(3/2)/sqrt(2·rho·A).
        let thrust = 3.924;
        let p = induced_power([0.0, thrust], area, 0.0, rho);
        assert!((p - thrust.powf(1.5) / (2.0 * rho * area).sqrt()).abs() < 1e-12);
        // Fast flight, lift normal to the flight path: P -> L²/(2·rho·A·V) as w/V -> 0.
        let speed = 200.0;
        let p = induced_power([0.0, thrust], area, speed, rho);
        let glauert = thrust * thrust / (2.0 * rho * area * speed);
        assert!((p / glauert - 1.0).abs() < 1e-5, "{}", p / glauert);
    }
}
