//! Every case of `shared/data/eval-vectors.json` (copied to `tests/data/`), to 1e-6 relative.

use wingbeat::physics::{Bird, Polar};
use wingbeat::physics::{FlightCondition, InducedMode, Model, ModelSettings, PowerMode, Wingbeat};

const VECTORS: &str = include_str!("../data/eval-vectors.json");
const TOLERANCE: f64 = 1e-6;

struct Case {
    condition: FlightCondition,
    wingbeat: Wingbeat<f64>,
    json: serde_json::Value,
}

fn cases() -> Vec<Case> {
    let root: serde_json::Value = serde_json::from_str(VECTORS).unwrap();
    root["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let f = |k: &str| c[k].as_f64().unwrap();
            Case {
                condition: FlightCondition::new(f("speed_mps"), f("climb_deg")),
                wingbeat: Wingbeat::from_degrees(
                    f("f_hz"),
                    f("phi_amp_deg"),
                    f("theta_amp_deg"),
                    f("stroke_plane_deg"),
                    f("extension_amp"),
                ),
                json: c.clone(),
            }
        })
        .collect()
}

fn model(settings: ModelSettings) -> Model {
    Model::new(Bird::pigeon(), Polar::default_naca6409(), settings)
}

/// Relative agreement, with an absolute floor of 1e-6 of the weight for components near zero.
fn assert_close(what: &str, got: f64, expected: f64, scale: f64) {
    let tol = TOLERANCE * expected.abs().max(scale);
    assert!(
        (got - expected).abs() <= tol,
        "{what}: got {got}, expected {expected} (difference {:e}, tolerance {tol:e})",
        got - expected
    );
}

fn pair(v: &serde_json::Value) -> [f64; 2] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
}

#[test]
fn required_mode_matches_every_vector() {
    let point = model(ModelSettings::default());
    let weight = point.bird().weight_n();
    for case in cases() {
        let label = format!(
            "{} m/s, {} deg",
            case.condition.speed_mps,
            case.condition.climb_deg()
        );
        let ev = point.evaluate(&case.condition, &case.wingbeat);
        let j = &case.json;
        for (i, axis) in ["x", "z"].iter().enumerate() {
            assert_close(
                &format!("{label} required force {axis}"),
                ev.required_force_n[i],
                pair(&j["required_force_n"])[i],
                weight,
            );
            assert_close(
                &format!("{label} mean force {axis}"),
                ev.mean_force_n[i],
                pair(&j["mean_force_n"])[i],
                weight,
            );
            assert_close(
                &format!("{label} induced velocity {axis}"),
                ev.induced_velocity_mps[i],
                pair(&j["induced_velocity_mps"])[i],
                1.0,
            );
        }
        assert_close(
            &format!("{label} disc area"),
            ev.disc_area_m2,
            j["disc_area_m2"].as_f64().unwrap(),
            0.0,
        );
        assert_close(
            &format!("{label} power"),
            ev.power_w,
            j["power_w"].as_f64().unwrap(),
            0.0,
        );
    }
}

#[test]
fn distributed_and_massless_power_match_every_vector() {
    let distributed = model(ModelSettings {
        power: PowerMode::Distributed,
        ..Default::default()
    });
    let massless = model(ModelSettings {
        wing_mass_override_kg: Some(0.0),
        ..Default::default()
    });
    let point = model(ModelSettings::default());
    for case in cases() {
        let label = format!(
            "{} m/s, {} deg",
            case.condition.speed_mps,
            case.condition.climb_deg()
        );
        let d = distributed.evaluate(&case.condition, &case.wingbeat);
        assert_close(
            &format!("{label} distributed power"),
            d.power_w,
            case.json["power_w_distributed"].as_f64().unwrap(),
            0.0,
        );
        let m = massless.evaluate(&case.condition, &case.wingbeat);
        let expected = case.json["power_w_massless"].as_f64().unwrap();
        assert_close(&format!("{label} massless power"), m.power_w, expected, 0.0);
        // The aerodynamic part of the full evaluation is the massless power by construction.
        let p = point.evaluate(&case.condition, &case.wingbeat);
        assert_close(
            &format!("{label} aerodynamic part"),
            p.aerodynamic_power_w,
            expected,
            0.0,
        );
    }
}

#[test]
fn iterated_mode_matches_every_vector() {
    let iterated = model(ModelSettings {
        induced: InducedMode::Iterated,
        ..Default::default()
    });
    let weight = iterated.bird().weight_n();
    for case in cases() {
        let label = format!(
            "{} m/s, {} deg",
            case.condition.speed_mps,
            case.condition.climb_deg()
        );
        let ev = iterated.evaluate(&case.condition, &case.wingbeat);
        let j = &case.json;
        for (i, axis) in ["x", "z"].iter().enumerate() {
            assert_close(
                &format!("{label} iterated mean force {axis}"),
                ev.mean_force_n[i],
                pair(&j["iterated_mean_force_n"])[i],
                weight,
            );
            assert_close(
                &format!("{label} iterated induced velocity {axis}"),
                ev.induced_velocity_mps[i],
                pair(&j["iterated_induced_velocity_mps"])[i],
                1.0,
            );
        }
        assert_close(
            &format!("{label} iterated power"),
            ev.power_w,
            j["iterated_power_w"].as_f64().unwrap(),
            0.0,
        );
        assert!(
            ev.induced_iterations > 0 && ev.induced_iterations < 500,
            "{label}: {} iterations",
            ev.induced_iterations
        );
    }
}
