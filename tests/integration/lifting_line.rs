//! The lifting-line wake (docs/model.md section 5): a steady wing pays the lifting line's
//! induced drag, hover keeps the paper's disc, the energy budget closes with the instants'
//! induced power (and with the periodic wake's), and the beat converges under refinement (its
//! gradients are checked with every other model's in `model_invariants.rs`).

use wingbeat::physics::{Bird, FlightCondition, PowerMode, WakeMode, Wingbeat};

use crate::util::pigeon_model as model;

/// The lifting line's least span as a share of the full span (`LEAST_SPAN_SHARE`).
const LEAST_SPAN_SHARE: f64 = 0.1;

#[test]
fn a_rigid_wing_that_does_not_flap_pays_the_lifting_lines_induced_drag() {
    // No elevation, no pronation, the wing fully extended: every instant is the same steady
    // wing of span b = 2·R, so its induced drag is L²/(q·π·b²·e) with the span efficiency the
    // least span gives, e = (b² + b_min²)/b² = 1.01. The force is all lift and profile drag;
    // vector momentum theory puts the induced velocity along the whole force, so |F|² stands
    // for L², and the air it acts in is the resultant |U| = |V + v_i| (Glauert), not V.
    let bird = Bird::pigeon();
    let span = 2.0 * bird.wing_length_m;
    let efficiency = 1.0 + LEAST_SPAN_SHARE * LEAST_SPAN_SHARE;
    for power in [PowerMode::Point, PowerMode::Distributed] {
        let line = model(power, WakeMode::LiftingLine, 400);
        for (speed, stroke_plane_deg) in [(10.0, -8.0), (15.0, -4.0), (20.0, -2.0)] {
            let condition = FlightCondition::new(speed, 0.0);
            let beat = Wingbeat::from_degrees(3.0, 0.0, 0.0, stroke_plane_deg, 1.0);
            let (evaluation, budget) = line.evaluate_with_budget(&condition, &beat);
            let [fx, fz] = evaluation.mean_force_n;
            assert!(fz > 1.0, "{speed} m/s: the wing lifts ({fz} N)");
            // Glauert's resultant air |U| = |(-V, 0) + v_i| with v_i = -F/(2·rho·A·|U|), by
            // fixed-point iteration, then D_i = |F|²/(q·π·b²·e) at q = rho·|U|²/2.
            let rho = bird.air_density_kgpm3;
            let area = std::f64::consts::PI * span * span * efficiency / 4.0;
            let mut air = speed;
            for _ in 0..100 {
                let k = 1.0 / (2.0 * rho * area * air);
                air = (-speed - fx * k).hypot(-fz * k);
            }
            let q = 0.5 * rho * air * air;
            let lifting_line =
                (fx * fx + fz * fz) / (q * std::f64::consts::PI * span * span) / efficiency * air;
            let induced = budget.induced_power_w;
            assert!(
                (induced / lifting_line - 1.0).abs() < 1e-9,
                "{power:?} at {speed} m/s: induced {induced} W against the lifting line's \
                 {lifting_line} W"
            );
            // The paper's disc through the swept sector (its 1° floor) of a wing that does not
            // sweep is another number altogether.
            let disc = model(power, WakeMode::Mean, 400);
            let (_, swept) = disc.evaluate_with_budget(&condition, &beat);
            assert!(
                (swept.induced_power_w - induced).abs() > induced,
                "{swept:?}"
            );
        }
    }
}

#[test]
fn in_hover_the_lifting_line_is_the_papers_disc_to_the_bit() {
    let condition = FlightCondition::new(0.0, 0.0);
    for power in [PowerMode::Point, PowerMode::Distributed] {
        let (line, disc) = (
            model(power, WakeMode::LiftingLine, 400),
            model(power, WakeMode::Mean, 400),
        );
        let beat = Wingbeat::from_degrees(8.0, 60.0, 40.0, -80.0, 1.0);
        let (a, budget_a) = line.evaluate_with_budget(&condition, &beat);
        let (b, budget_b) = disc.evaluate_with_budget(&condition, &beat);
        assert_eq!(a.power_w.to_bits(), b.power_w.to_bits());
        assert_eq!(a.mean_force_n, b.mean_force_n);
        assert_eq!(
            budget_a.induced_power_w.to_bits(),
            budget_b.induced_power_w.to_bits()
        );
    }
}

#[test]
fn the_wings_do_the_wakes_work_and_the_budget_closes() {
    // Distributed power: the strips see each instant's induced velocity (the lifting line's,
    // or the periodic wake's mean), so the wings' work is the flight power, the induced power
    // and the profile dissipation, to rounding.
    let disc = model(PowerMode::Distributed, WakeMode::Mean, 400);
    for wake in [WakeMode::LiftingLine, WakeMode::Periodic] {
        let forward = model(PowerMode::Distributed, wake, 400);
        for (speed, x) in [
            (4.0, [9.0, 75.0, 35.0, -45.0, 0.56]),
            (10.0, [8.0, 60.0, 30.0, -40.0, 0.4]),
            (15.0, [6.0, 28.0, 4.0, -2.0, 0.38]),
            (15.0, [3.0, 47.0, 9.0, -8.0, 0.02]),
            (20.0, [4.0, 46.0, 4.0, 0.0, 0.0]),
        ] {
            let condition = FlightCondition::new(speed, 0.0);
            let beat = Wingbeat::from_degrees(x[0], x[1], x[2], x[3], x[4]);
            let (evaluation, budget) = forward.evaluate_with_budget(&condition, &beat);
            let deficit = budget.energy_deficit_w();
            assert!(
                deficit.abs() < 1e-9 * budget.aerodynamic_work_w.abs().max(1.0),
                "{wake:?} at {speed} m/s: deficit {deficit} W"
            );
            // The wake's induced velocity reached the strips: the forces are not the disc's.
            let (plain, _) = disc.evaluate_with_budget(&condition, &beat);
            assert!(
                (evaluation.mean_force_n[1] - plain.mean_force_n[1]).abs() > 1e-3,
                "{wake:?} at {speed} m/s"
            );
            assert!(
                budget.induced_power_w > 0.0,
                "{wake:?} at {speed} m/s: {budget:?}"
            );
        }
    }
}

#[test]
fn the_lifting_line_converges_as_the_beat_is_refined() {
    // The wake's lag is a time constant of the air, not of the steps: halving the step
    // changes the power by less and less (second order, like the rest of the pass).
    let condition = FlightCondition::new(15.0, 0.0);
    let beat = Wingbeat::from_degrees(6.0, 28.0, 4.0, -2.0, 0.38);
    let power = |n| {
        model(PowerMode::Distributed, WakeMode::LiftingLine, n)
            .evaluate(&condition, &beat)
            .power_w
    };
    let [p1, p2, p3] = [power(200), power(400), power(800)];
    let (d1, d2) = ((p2 - p1).abs(), (p3 - p2).abs());
    assert!(d2 < 0.6 * d1, "{p1} {p2} {p3}");
    assert!(d2 < 1e-3 * p3, "{p1} {p2} {p3}");
}
