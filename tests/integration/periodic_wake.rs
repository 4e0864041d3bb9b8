//! The periodic wake (docs/model.md section 5, `wake = "periodic"`): hover keeps the paper's
//! disc to the bit; a fast, narrow beat pays Klein Heerenbrink et al.'s fitted induced power
//! (written out here from the paper's fit, not from the code's); a beat that needs no thrust
//! pays the steady wing's; the factor's faster beats pay less. The wings do the wake's work, so
//! the budget closes in distributed power (`lifting_line.rs`, with the lifting-line wake's). Its gradients are checked with every other
//! model's in `model_invariants.rs`.

use std::f64::consts::PI;
use wingbeat::physics::{Bird, FlightCondition, Model, PowerMode, WakeMode, Wingbeat};

fn model(power: PowerMode, wake: WakeMode) -> Model {
    crate::util::pigeon_model(power, wake, 400)
}

/// The induced velocity (wind axes) the steady wing of span `2·R` gives the required force
/// at `condition`, times `factor`, at Glauert's resultant air speed (fixed point), blended
/// with the paper's swept disc of `beat` by the advance ratio: `(1 - s)·v_disc + s·v_line`,
/// `s = J²/(1 + J²)`, `J = V/(4·Phi·R·f)`.
fn expected_velocity(condition: &FlightCondition, beat: &Wingbeat<f64>, factor: f64) -> [f64; 2] {
    let bird = Bird::pigeon();
    let [fx, fz] = condition.required_force_n(&bird);
    let span = 2.0 * bird.wing_length_m;
    let area = PI * span * span / 4.0 / factor;
    let rho = bird.air_density_kgpm3;
    let magnitude = fx.hypot(fz);
    let mut w = 0.0;
    for _ in 0..200 {
        let k = magnitude / (2.0 * rho * area);
        let (ux, uz) = (
            -condition.speed_mps - w * fx / magnitude,
            -w * fz / magnitude,
        );
        w = k / ux.hypot(uz);
    }
    let line = [-w * fx / magnitude, -w * fz / magnitude];
    let disc = model(PowerMode::Point, WakeMode::Mean)
        .evaluate(condition, beat)
        .induced_velocity_mps;
    let j = condition.speed_mps
        / (4.0 * beat.elevation_amplitude * bird.wing_length_m * beat.frequency_hz);
    let share = j * j / (1.0 + j * j);
    [0, 1].map(|i| (1.0 - share) * disc[i] + share * line[i])
}

/// Whether two velocities agree to `relative` of the first's magnitude.
fn close(a: [f64; 2], b: [f64; 2], relative: f64) -> bool {
    (a[0] - b[0]).hypot(a[1] - b[1]) <= relative * a[0].hypot(a[1])
}

#[test]
fn in_hover_the_periodic_wake_is_the_papers_disc_to_the_bit() {
    let condition = FlightCondition::new(0.0, 0.0);
    for power in [PowerMode::Point, PowerMode::Distributed] {
        let beat = Wingbeat::from_degrees(8.0, 60.0, 40.0, -80.0, 1.0);
        let (a, budget_a) =
            model(power, WakeMode::Periodic).evaluate_with_budget(&condition, &beat);
        let (b, budget_b) = model(power, WakeMode::Mean).evaluate_with_budget(&condition, &beat);
        assert_eq!(a.power_w.to_bits(), b.power_w.to_bits());
        assert_eq!(a.induced_velocity_mps, b.induced_velocity_mps);
        assert_eq!(
            budget_a.induced_power_w.to_bits(),
            budget_b.induced_power_w.to_bits()
        );
    }
}

#[test]
fn a_fast_narrow_beat_pays_the_fitted_periodic_wake() {
    // A narrow beat at a high advance ratio (J = V/(4·Phi·R·f) 50 to 110, so the disc's
    // share 1/(1 + J²) is under 0.05%): the induced velocity is the steady wing's times afpt's
    // factor
    // 1 + f·T/L, f = (7.517 + 4.913·tan²phi)/k_f^1.135 + 2.573 - 1.259·tan phi, with T/L from
    // afpt's non-flapping drags (steady induced, friction 2.66/sqrt(Re), k_p = 0.03, the body)
    // and their flapping drag factors.
    let bird = Bird::pigeon();
    let periodic = model(PowerMode::Point, WakeMode::Periodic);
    for (speed, f_hz, tilt_deg) in [(15.0, 5.0, 20.0), (20.0, 8.0, 35.0), (12.0, 4.0, 5.0)] {
        let condition = FlightCondition::new(speed, 0.0);
        let beat = Wingbeat::from_degrees(f_hz, 1.0, 2.0, -tilt_deg, 1.0);
        let evaluation = periodic.evaluate(&condition, &beat);
        let [drag, lift] = condition.required_force_n(&bird);
        let (rho, span) = (bird.air_density_kgpm3, 2.0 * bird.wing_length_m);
        let q = 0.5 * rho * speed * speed;
        let area = 2.0 * bird.planform.area_m2(bird.wing_length_m);
        let reynolds = speed * bird.mean_chord_m() / bird.kinematic_viscosity_m2ps;
        let kf = 2.0 * PI * f_hz * span / speed;
        let t = tilt_deg.to_radians().tan();
        let induced = lift * lift / (q * PI * span * span);
        let friction = q * 2.66 / reynolds.sqrt() * area;
        let profile = 0.03 * lift * lift / (q * area);
        let thrust = (induced + friction + profile + drag)
            / (lift
                - ((9.250 + 2.931 * t * t) / kf - 1.969 * t) * induced
                - ((-0.590 - 1.145 * t * t) + (0.239 + 0.197 * t + 0.446 * t * t) * kf
                    - 0.715 / (kf * kf))
                    * friction
                - ((9.298 + 1.301 * t * t) / kf - 0.659 - 1.521 * t) * profile);
        assert!((1.0..=6.0).contains(&kf) && (0.0..=0.3).contains(&thrust));
        let factor = 1.0 + ((7.517 + 4.913 * t * t) / kf.powf(1.135) + 2.573 - 1.259 * t) * thrust;
        let velocity = evaluation.induced_velocity_mps;
        let expect = expected_velocity(&condition, &beat, factor);
        assert!(
            close(velocity, expect, 1e-9),
            "{speed} m/s, {f_hz} Hz: {velocity:?} against {expect:?} m/s (factor {factor})"
        );
        assert!(factor > 1.2, "{factor}");
    }
}

#[test]
fn a_beat_that_needs_no_thrust_pays_the_steady_wing() {
    // Descending at 15°, the weight's component along the path outweighs every drag: T/L < 0,
    // the factor is held at 1 and the induced velocity is the steady wing's.
    let condition = FlightCondition::new(15.0, -15.0);
    let beat = Wingbeat::from_degrees(4.0, 1.0, 2.0, -10.0, 1.0);
    let evaluation = model(PowerMode::Point, WakeMode::Periodic).evaluate(&condition, &beat);
    let velocity = evaluation.induced_velocity_mps;
    let expect = expected_velocity(&condition, &beat, 1.0);
    assert!(close(velocity, expect, 1e-9), "{velocity:?} {expect:?}");
}

#[test]
fn at_the_same_amplitude_a_faster_beat_pays_less_induced_power() {
    // Amplitude scaled so that the advance ratio, and with it the blend with the disc, stays
    // the same: what is left is the factor's fall with the reduced frequency.
    let condition = FlightCondition::new(15.0, 0.0);
    let periodic = model(PowerMode::Point, WakeMode::Periodic);
    let mut last = f64::INFINITY;
    for f_hz in [3.0, 4.0, 6.0, 8.0, 10.0] {
        let beat = Wingbeat::from_degrees(f_hz, 120.0 / f_hz, 5.0, -10.0, 1.0);
        let [vx, vz] = periodic.evaluate(&condition, &beat).induced_velocity_mps;
        let w = vx.hypot(vz);
        assert!(w < last, "{f_hz} Hz: {w} m/s");
        last = w;
    }
}
