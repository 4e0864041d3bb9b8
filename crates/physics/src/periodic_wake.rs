//! The periodic wake of Klein Heerenbrink, Johansson & Hedenström (2015, Proc. R. Soc. A
//! 471:20140952; docs/model.md section 5, `wake = "periodic"`): their lifting-line
//! computations of flapping wings shedding a periodic wake, fitted (in their R package afpt) as
//! a factor on the steady wing's induced power,
//!
//! ```text
//! P_ind = (1 + f(k_f, phi)·T/L)·L²/(q·π·b²)·V
//! f     = (7.517 + 4.913·tan²phi)/k_f^1.135 + 2.573 - 1.259·tan phi,   k_f = 2·π·f·b/V
//! ```
//!
//! with `phi` the stroke plane's tilt from the vertical and `T/L` the thrust the wings make
//! over their lift. Their beats have the amplitude of least induced power at the frequency, so
//! the factor is the induced cost of the best beat at a frequency and stroke plane.
//!
//! The fit holds for `1 ≤ k_f ≤ 6`, `T/L ≤ 0.3` and tilts of 0–50°. Outside that box this
//! module does not extrapolate the fitted powers: below `k_f = 1` the factor continues along
//! its tangent at 1 (it stays finite as the frequency goes to zero), above 6 it is held at its
//! value at 6, the tilt is held within ±50° (the formula is smooth through a vertical stroke
//! plane), and `T/L` is floored at 0 (a wing that need make no thrust has the steady wing's
//! induced power) and continues linearly above 0.3 (the fit is linear in it).

use crate::bird::Bird;
use crate::condition::FlightCondition;
use crate::number::{Number, max_re};
use std::f64::consts::PI;

/// The fit's range of reduced frequency `k_f`.
pub const FITTED_REDUCED_FREQUENCY: (f64, f64) = (1.0, 6.0);
/// The most thrust over lift the fit covers.
pub const FITTED_THRUST_OVER_LIFT: f64 = 0.3;
/// The most tilt of the stroke plane from the vertical the fit covers, degrees (from 0).
pub const FITTED_TILT_DEG: f64 = 50.0;
/// afpt's lift-dependent profile drag coefficient `k_p` of the non-flapping wing.
const PROFILE_LIFT_FACTOR: f64 = 0.03;
/// The least share of the lift left after the flapping drags in the thrust ratio's
/// denominator (a floor that keeps `T/L` finite in very slow flight).
const LEAST_LIFT_SHARE: f64 = 0.1;

/// The flight a periodic wake is fitted to: what does not depend on the beat.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicFlight {
    /// Flight speed `V`, m/s (above zero).
    pub speed_mps: f64,
    /// The lift the wings carry, N.
    pub lift_n: f64,
    /// The drag their thrust balances besides their own: the body's drag and the weight's
    /// component along the flight path, N.
    pub drag_n: f64,
    /// Both wings' span `b`, m.
    pub span_m: f64,
    /// Both wings' area, m².
    pub wing_area_m2: f64,
    /// The mean chord's Reynolds number at `V`.
    pub reynolds: f64,
    /// Air density, kg/m³.
    pub density_kgpm3: f64,
}

/// The periodic wake's factor for one beat.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicFactor<T> {
    /// `1 + f·T/L`: the induced power over the steady wing's of the same lift and span.
    pub factor: T,
    /// The reduced frequency `k_f = 2·π·f·b/V`.
    pub reduced_frequency: f64,
    /// The thrust ratio `T/L` (before the floor at 0).
    pub thrust_over_lift: f64,
    /// Whether `k_f`, `T/L` and the tilt are inside the fit's range.
    pub inside: bool,
}

impl PeriodicFlight {
    /// The flight of `bird` at `condition` (its speed above zero): the required lift and the
    /// drag along the path, both wings' span and area, the mean chord's Reynolds number.
    pub fn new(bird: &Bird, condition: &FlightCondition) -> Self {
        let required = condition.required_force_n(bird);
        Self {
            speed_mps: condition.speed_mps,
            lift_n: required[1],
            drag_n: required[0],
            span_m: 2.0 * bird.wing_length_m,
            wing_area_m2: 2.0 * bird.planform.area_m2(bird.wing_length_m),
            reynolds: condition.speed_mps * bird.mean_chord_m() / bird.kinematic_viscosity_m2ps,
            density_kgpm3: bird.air_density_kgpm3,
        }
    }

    /// `q = ½·rho·V²`, Pa.
    fn dynamic_pressure_pa(&self) -> f64 {
        0.5 * self.density_kgpm3 * self.speed_mps * self.speed_mps
    }

    /// The steady wing's induced drag `L²/(q·π·b²)`, N.
    pub fn steady_induced_drag_n(&self) -> f64 {
        self.lift_n * self.lift_n / (self.dynamic_pressure_pa() * PI * self.span_m * self.span_m)
    }

    /// The periodic wake's factor for a beat at `frequency_hz` whose stroke plane is tilted
    /// `tilt_rad` from the vertical (forward positive), with the range handling of the module's
    /// documentation. Generic so that it carries exact derivatives.
    pub fn factor<T: Number>(&self, frequency_hz: T, tilt_rad: T) -> PeriodicFactor<T> {
        let kf = frequency_hz * (2.0 * PI * self.span_m / self.speed_mps);
        let (low, high) = FITTED_REDUCED_FREQUENCY;
        let limit = FITTED_TILT_DEG.to_radians();
        let tilt = clamp_re(tilt_rad, -limit, limit);
        let (sin, cos) = tilt.sin_cos();
        let t = sin / cos;
        let q = self.dynamic_pressure_pa();
        // afpt's non-flapping drags: the steady induced drag, a laminar plate's friction
        // 2.66/sqrt(Re) and the lift-dependent profile drag k_p·L²/(q·S).
        let lift = self.lift_n;
        let induced = self.steady_induced_drag_n();
        let profile_zero = q * 2.66 / self.reynolds.sqrt() * self.wing_area_m2;
        let profile_lift = PROFILE_LIFT_FACTOR * lift * lift / (q * self.wing_area_m2);
        // Their fitted drag factors (at k_f held in the box), for the thrust the wings must
        // make: T/L = D/(L - Σ f_i·D_i).
        let k = clamp_re(kf, low, high);
        let f_induced = (t * t * 2.931 + 9.250) / k - t * 1.969;
        let f_profile_zero = (t * t * -1.145 - 0.590) + (t * t * 0.446 + t * 0.197 + 0.239) * k
            - (k * k).recip() * 0.715;
        let f_profile_lift = (t * t * 1.301 + 9.298) / k - 0.659 - t * 1.521;
        let rest = T::constant(lift)
            - f_induced * induced
            - f_profile_zero * profile_zero
            - f_profile_lift * profile_lift;
        let rest = max_re(rest, T::constant(LEAST_LIFT_SHARE * lift));
        let thrust_over_lift = rest.recip() * (induced + profile_zero + profile_lift + self.drag_n);
        let ratio = max_re(thrust_over_lift, T::zero());
        // The induced factor: its fitted power of k_f inside, its tangent at 1 below, its
        // value at 6 above.
        let a = t * t * 4.913 + 7.517;
        let power = if kf.re() < low {
            (kf * -1.135 + 2.135) * low.powf(-1.135)
        } else {
            k.powf(-1.135)
        };
        let f = a * power + 2.573 - t * 1.259;
        PeriodicFactor {
            factor: f * ratio + 1.0,
            reduced_frequency: kf.re(),
            thrust_over_lift: thrust_over_lift.re(),
            inside: (low..=high).contains(&kf.re())
                && thrust_over_lift.re() <= FITTED_THRUST_OVER_LIFT
                && (0.0..=limit).contains(&tilt_rad.re()),
        }
    }
}

/// `x` held within `[low, high]` by real part (the derivative is zero where held).
#[inline(always)]
fn clamp_re<T: Number>(x: T, low: f64, high: f64) -> T {
    if x.re() < low {
        T::constant(low)
    } else if x.re() > high {
        T::constant(high)
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dual::Dual;

    fn flight(speed_mps: f64) -> PeriodicFlight {
        PeriodicFlight {
            speed_mps,
            lift_n: 4.9,
            drag_n: 0.2,
            span_m: 0.65,
            wing_area_m2: 0.06,
            reynolds: 4.0e4 * speed_mps / 10.0,
            density_kgpm3: 1.225,
        }
    }

    /// Inside the box the factor is afpt's formula; it falls with the frequency, is continuous
    /// and has continuous slope at `k_f = 1`, and is held above 6.
    #[test]
    fn the_factor_is_the_fit_inside_and_continues_smoothly_outside() {
        let flight = flight(15.0);
        let per_hz = 2.0 * PI * flight.span_m / flight.speed_mps;
        let at = |kf: f64, tilt: f64| flight.factor(kf / per_hz, tilt);
        let inside = at(2.0, 0.3);
        let t = 0.3f64.tan();
        let f = (7.517 + 4.913 * t * t) / 2f64.powf(1.135) + 2.573 - 1.259 * t;
        assert!((inside.factor - (1.0 + f * inside.thrust_over_lift)).abs() < 1e-12);
        assert!(inside.inside && (inside.reduced_frequency - 2.0).abs() < 1e-12);
        let mut last = f64::INFINITY;
        for kf in [0.2, 0.6, 0.999, 1.001, 2.0, 4.0, 5.999] {
            let value = at(kf, 0.3).factor;
            assert!(value < last && value > 1.0, "{kf}: {value}");
            last = value;
        }
        assert_eq!(at(6.0, 0.3).factor, at(9.0, 0.3).factor);
        assert!(!at(0.9, 0.3).inside && !at(6.1, 0.3).inside && !at(2.0, -0.1).inside);
        // Slope in the frequency on both sides of k_f = 1 (the thrust ratio's own factors
        // are held at 1 below it, so compare the induced factor's slope alone).
        let slope = |kf: f64| {
            let x = Dual::<1> {
                re: kf / per_hz,
                eps: [1.0],
            };
            flight.factor(x, Dual::constant(0.3)).factor.eps[0]
        };
        let ratio = at(0.9, 0.3).thrust_over_lift;
        let a = 7.517 + 4.913 * t * t;
        let tangent = -1.135 * a * per_hz * ratio.max(0.0);
        assert!((slope(0.9) - tangent).abs() < 1e-9 * tangent.abs());
    }

    /// A beat that need make no thrust (a steep enough descent) has the steady wing's induced
    /// power: the factor is 1.
    #[test]
    fn no_thrust_needs_no_more_than_the_steady_wing() {
        let descent = PeriodicFlight {
            drag_n: -2.0,
            ..flight(15.0)
        };
        let value = descent.factor(5.0, 0.4);
        assert!(value.thrust_over_lift < 0.0);
        assert_eq!(value.factor, 1.0);
    }

    /// Exact derivatives in the frequency and the tilt, against central differences.
    #[test]
    fn its_derivatives_are_exact() {
        let flight = flight(12.0);
        for (f_hz, tilt) in [(6.0, 0.5), (3.0, 0.1), (1.5, -0.2), (20.0, 0.7)] {
            let x = Dual::<2> {
                re: f_hz,
                eps: [1.0, 0.0],
            };
            let y = Dual::<2> {
                re: tilt,
                eps: [0.0, 1.0],
            };
            let exact = flight.factor(x, y).factor;
            let h = 1e-6;
            let d_f = (flight.factor(f_hz + h, tilt).factor - flight.factor(f_hz - h, tilt).factor)
                / (2.0 * h);
            let d_t = (flight.factor(f_hz, tilt + h).factor - flight.factor(f_hz, tilt - h).factor)
                / (2.0 * h);
            assert!((exact.eps[0] - d_f).abs() < 1e-6, "{f_hz} {tilt}");
            assert!((exact.eps[1] - d_t).abs() < 1e-6, "{f_hz} {tilt}");
        }
    }
}
