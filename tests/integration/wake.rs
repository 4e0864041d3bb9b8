//! The time-resolved wake (docs/model.md section 5): its charge is the instants' actuator discs
//! less the mean disc, never negative, in the energy budget's induced term, and the mean wake
//! keeps the paper's numbers.

use std::path::Path;
use wingbeat::physics::induced::induced_power;
use wingbeat::physics::{Bird, FlightCondition, Model, PowerMode, WakeMode, Wingbeat};
use wingbeat::sweep::SweepDefinition;

fn model(power: PowerMode, wake: WakeMode) -> Model {
    crate::util::pigeon_model(power, wake, 400)
}

const BEATS: [(f64, [f64; 5]); 4] = [
    (0.0, [8.0, 60.0, 40.0, -80.0, 1.0]),
    (6.0, [9.0, 75.0, 35.0, -45.0, 0.56]),
    (15.0, [3.0, 47.0, 9.0, -8.0, 0.02]),
    (15.0, [8.0, 30.0, 10.0, -10.0, 1.0]),
];

/// The charge from a trace's per-step forces (one wing's; the strips by the reference loop):
/// `(<|F|²> - |F̄|²)/(2·rho·A·|U|)` for both wings, and the nonlinear instants' discs less the
/// mean disc.
fn charges_from_trace(model: &Model, speed: f64, beat: &Wingbeat<f64>) -> (f64, f64) {
    let rho = Bird::pigeon().air_density_kgpm3;
    let trace = model.trace(&FlightCondition::new(speed, 0.0), beat);
    let ev = &trace.evaluation;
    let n = trace.rows.len() as f64;
    let both = |r: &wingbeat::physics::TraceRow| [2.0 * r.force_n[0], 2.0 * r.force_n[2]];
    let mean_square = trace
        .rows
        .iter()
        .map(|r| {
            let f = both(r);
            f[0] * f[0] + f[1] * f[1]
        })
        .sum::<f64>()
        / n;
    let [fx, fz] = ev.mean_force_n;
    let [vx, vz] = ev.induced_velocity_mps;
    let air = (vx - speed).hypot(vz);
    let linear = (mean_square - (fx * fx + fz * fz)) / (2.0 * rho * ev.disc_area_m2 * air);
    let instants = trace
        .rows
        .iter()
        .map(|r| induced_power(both(r), ev.disc_area_m2, speed, rho))
        .sum::<f64>()
        / n;
    let nonlinear = instants - induced_power(ev.mean_force_n, ev.disc_area_m2, speed, rho);
    (linear, nonlinear)
}

#[test]
fn the_charge_is_the_force_change_through_the_mean_discs_air() {
    for power in [PowerMode::Point, PowerMode::Distributed] {
        let (mean, resolved) = (
            model(power, WakeMode::Mean),
            model(power, WakeMode::TimeResolved),
        );
        for (speed, x) in BEATS {
            let condition = FlightCondition::new(speed, 0.0);
            let beat = Wingbeat::from_degrees(x[0], x[1], x[2], x[3], x[4]);
            let (expected, _) = charges_from_trace(&mean, speed, &beat);
            let (with, budget) = resolved.evaluate_with_budget(&condition, &beat);
            let (without, plain) = mean.evaluate_with_budget(&condition, &beat);
            let charge = with.power_w - without.power_w;
            assert!(
                expected > 0.0,
                "a flapping wing's force changes ({speed} m/s)"
            );
            assert!(
                (charge - expected).abs() < 1e-9 * expected.max(1e-3),
                "{power:?} at {speed} m/s: {charge} against {expected}"
            );
            assert!(
                (with.aerodynamic_power_w - without.aerodynamic_power_w - charge).abs() < 1e-12
            );
            assert!(
                (budget.induced_power_w - plain.induced_power_w - charge).abs() < 1e-12,
                "the budget's induced term carries the charge"
            );
            // The mean force, and so the constraints, are the mean wake's.
            assert_eq!(with.mean_force_n, without.mean_force_n);
        }
    }
}

#[test]
fn in_forward_flight_the_charge_is_near_the_instants_own_momentum_discs() {
    // Where the induced velocity is small beside the speed, Glauert's disc costs the square of
    // its force over the air through it, so each instant's own disc (the nonlinear
    // time-resolved disc) costs about what the fixed air through the mean disc charges; they
    // part at the order of the instants' w/V (here up to about 0.15).
    let model = model(PowerMode::Point, WakeMode::Mean);
    let beat = Wingbeat::from_degrees(4.0, 40.0, 10.0, -10.0, 0.5);
    for speed in [15.0, 25.0] {
        let (linear, nonlinear) = charges_from_trace(&model, speed, &beat);
        assert!(
            (linear / nonlinear - 1.0).abs() < 0.1,
            "{speed} m/s: {linear} against {nonlinear}"
        );
    }
}

#[test]
fn a_wake_name_outside_the_list_is_refused() {
    let sweep = "name = \"t\"\n[grid]\nspeed_mps = 6\nclimb_deg = 0\n[model]\nwake = \"pulsed\"\n";
    let message = SweepDefinition::parse(sweep, "bad.toml", Path::new("."))
        .expect_err("an unknown wake")
        .to_string();
    assert!(
        message.contains("bad.toml")
            && message.contains("wake")
            && message.contains("time-resolved"),
        "{message}"
    );
}

/// The watts of a table cell such as `5.015 W (0.72)`.
fn watts(cell: &str) -> Option<f64> {
    cell.trim().split(" W").next()?.parse().ok()
}

#[test]
fn the_wake_study_prints_the_table_docs_model_md_quotes() {
    // `wingbeat study wake`: six beats, the lattice beside each wake model. Its cruise rows
    // are the ones docs/model.md section 5 draws its conclusions from (to 2%, the lattice's
    // own convergence), the beat below an advance ratio of 1 is not run, and the lifting-line
    // wake is within 2% of the lattice at 15 m/s and 3 Hz.
    let output = crate::util::wingbeat_ok(&["study", "wake", "--threads", "2"]);
    let table = String::from_utf8(output.stdout).unwrap();
    let rows: Vec<Vec<&str>> = table
        .lines()
        .skip(2)
        .map(|l| l.trim_matches('|').split(" | ").collect())
        .collect();
    assert_eq!(rows.len(), 6, "{table}");
    assert!(table.starts_with("| speed | beat | J | vortex lattice | lifting-line wake"));
    let eight_at_ten = &rows[2];
    assert!(eight_at_ten[0].contains("10 m/s") && eight_at_ten[1].contains("8 Hz"));
    assert_eq!(eight_at_ten[3], "not run (J < 1)");
    for (row, quoted) in rows[3..].iter().zip([5.015, 5.286, 5.599]) {
        assert!(row[0].contains("15 m/s"), "{table}");
        let lattice = watts(row[3]).unwrap();
        assert!(
            (lattice / quoted - 1.0).abs() < 0.02,
            "lattice {lattice} W against {quoted} W"
        );
        for cell in &row[4..] {
            assert!(watts(cell).unwrap() > 0.0, "{table}");
        }
    }
    let three = &rows[3];
    let (lattice, lifting_line) = (watts(three[3]).unwrap(), watts(three[4]).unwrap());
    assert!((lifting_line / lattice - 1.0).abs() < 0.02, "{table}");
}
