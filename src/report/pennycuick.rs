//! The classic power curve of Pennycuick (actuator-disc induced power, body parasite power and
//! a constant profile power), written from its published equations for comparison with the
//! flapping model: induced factor `k = 1.2`, profile power ratio `X1 = 8.4 / aspect ratio`.

use wingbeat_physics::Bird;

/// Parts of the classic power curve at one speed, W.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassicPower {
    /// Induced power `k·W·v_i`.
    pub induced_w: f64,
    /// Parasite power `½·rho·V³·S_b·C_Db`.
    pub parasite_w: f64,
    /// Profile power `X1·P_am`.
    pub profile_w: f64,
    /// The sum.
    pub total_w: f64,
}

/// Induced factor `k`.
pub const INDUCED_FACTOR: f64 = 1.2;
/// Numerator of the profile power ratio `X1 = 8.4 / AR`.
pub const PROFILE_CONSTANT: f64 = 8.4;

/// Wingspan `b = 2·R` (the body's width is neglected), m.
pub fn span_m(bird: &Bird) -> f64 {
    2.0 * bird.wing_length_m
}

/// Aspect ratio `b² / S` of both wings.
pub fn aspect_ratio(bird: &Bird) -> f64 {
    let area = 2.0 * bird.planform.area_m2(bird.wing_length_m);
    span_m(bird).powi(2) / area
}

/// Induced velocity of a disc of area `pi·b²/4` carrying the weight at speed `V` (momentum
/// theory, `v⁴ + V²·v² = (W/(2·rho·S_d))²`, which tends to the hover value as `V → 0` and to
/// Pennycuick's `W/(2·rho·V·S_d)` at speed).
fn induced_velocity(bird: &Bird, speed: f64) -> f64 {
    let disc = std::f64::consts::PI * span_m(bird).powi(2) / 4.0;
    let c = bird.weight_n() / (2.0 * bird.air_density_kgpm3 * disc);
    let v2 = 0.5 * (-speed * speed + (speed.powi(4) + 4.0 * c * c).sqrt());
    v2.sqrt()
}

fn induced_and_parasite(bird: &Bird, speed: f64) -> (f64, f64) {
    let induced = INDUCED_FACTOR * bird.weight_n() * induced_velocity(bird, speed);
    let parasite = 0.5
        * bird.air_density_kgpm3
        * speed.powi(3)
        * bird.body_frontal_area_m2
        * bird.body_drag_coefficient;
    (induced, parasite)
}

/// The absolute minimum power `P_am` (the least induced plus parasite power over speed), W.
pub fn absolute_minimum_power_w(bird: &Bird) -> f64 {
    (0..=6000)
        .map(|i| {
            let (a, b) = induced_and_parasite(bird, i as f64 * 0.01);
            a + b
        })
        .fold(f64::INFINITY, f64::min)
}

/// The classic power at `speed` m/s.
pub fn power(bird: &Bird, speed: f64) -> ClassicPower {
    let (induced_w, parasite_w) = induced_and_parasite(bird, speed);
    let profile_w = PROFILE_CONSTANT / aspect_ratio(bird) * absolute_minimum_power_w(bird);
    ClassicPower {
        induced_w,
        parasite_w,
        profile_w,
        total_w: induced_w + parasite_w + profile_w,
    }
}

/// The classic curve's minimum-power speed and its power `(V_mp m/s, W)`, searched on a 0.01 m/s
/// grid up to 60 m/s.
pub fn minimum_power(bird: &Bird) -> (f64, f64) {
    // The profile power is the same at every speed: found once, not once per speed.
    let profile_w = power(bird, 0.0).profile_w;
    (1..=6000)
        .map(|i| {
            let speed = i as f64 * 0.01;
            let (induced, parasite) = induced_and_parasite(bird, speed);
            (speed, induced + parasite + profile_w)
        })
        .fold(
            (0.0, f64::INFINITY),
            |best, p| if p.1 < best.1 { p } else { best },
        )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classic_curve_is_u_shaped_with_known_limits() {
        let pigeon = Bird::pigeon();
        assert!((aspect_ratio(&pigeon) - 6.65).abs() < 0.05);
        // Fast flight: induced power tends to k·W²/(2·rho·V·S_d).
        let v = 30.0;
        let disc = std::f64::consts::PI * 0.64f64.powi(2) / 4.0;
        let far = 1.2 * 3.924f64.powi(2) / (2.0 * 1.225 * v * disc);
        assert!((power(&pigeon, v).induced_w / far - 1.0).abs() < 1e-3);
        let p: Vec<f64> = [0.0, 5.0, 10.0, 15.0, 25.0]
            .iter()
            .map(|&v| power(&pigeon, v).total_w)
            .collect();
        assert!(p[0] > p[1] && p[1] > p[2] && p[4] > p[3]);
        // The minimum is the curve's own value there, and its neighbours on the grid are higher.
        let (vmp, pmin) = minimum_power(&pigeon);
        assert_eq!(pmin, power(&pigeon, vmp).total_w);
        assert!(power(&pigeon, vmp - 0.01).total_w >= pmin);
        assert!(power(&pigeon, vmp + 0.01).total_w >= pmin);
        assert!(
            (vmp - 10.9).abs() < 0.05 && (pmin - 6.48).abs() < 0.005,
            "{vmp} {pmin}"
        );
    }
}
