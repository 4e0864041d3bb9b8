//! Parameter axes: sweeps over the bird and the model (issue "Sweeps over the bird and the
//! model"), checked against docs/model.md section 10's reference values.

use crate::util::{TestCommand, query_first, query_json, sweep_run, wingbeat_ok};
use std::path::Path;
use wingbeat::sweep::ParameterSet;
use wingbeat::sweep::{SweepDefinition, Vary};

const BASE: &str = r#"name = "axes"
[grid]
speed_mps = [6, 14]
climb_deg = 0
"bird.body_drag_coefficient" = [0.1, 0.4]
model.negative_work_factor = [0, 1]
[problem]
levels = 2
"#;

fn parse(text: &str) -> Result<SweepDefinition, wingbeat::input::InputError> {
    SweepDefinition::parse(text, "axes.toml", Path::new("."))
}

#[test]
fn parameter_axes_expand_into_the_product_or_one_at_a_time() {
    let product = parse(BASE).unwrap();
    assert_eq!(product.vary, Vary::Product);
    let points = product.grid_points();
    assert_eq!(points.len(), 8, "2 drag coefficients x 2 k_neg x 2 speeds");
    // Both spellings of a dotted name are one parameter; sets are outer, speed inner.
    assert_eq!(
        points[0].parameters,
        ParameterSet(vec![
            ("bird.body_drag_coefficient".to_string(), 0.1),
            ("model.negative_work_factor".to_string(), 0.0)
        ])
    );
    assert_eq!((points[0].speed_mps, points[1].speed_mps), (6.0, 14.0));
    assert_eq!(points[7].parameters.0[0].1, 0.4);
    assert_eq!(product.job_count(), 8 * 32);
    let variant = product.variant(&points[2].parameters).unwrap();
    assert_eq!(variant.bird.body_drag_coefficient, 0.1);
    assert_eq!(variant.model.negative_work_factor, 1.0);

    let one =
        parse(&BASE.replace("climb_deg = 0", "climb_deg = 0\nvary = \"one_at_a_time\"")).unwrap();
    let sets = one.parameter_sets();
    assert_eq!(
        sets.len(),
        1 + 2 + 2,
        "the defaults, then each value of each axis alone"
    );
    assert!(sets[0].is_empty());
    assert_eq!(
        sets[3],
        ParameterSet(vec![("model.negative_work_factor".to_string(), 0.0)])
    );
    assert_eq!(one.grid_points().len(), 10);
    // The plan records each condition's values for SQL.
    let plan = one.plan();
    assert_eq!(plan.condition(0).parameters.to_json(), "{}");
    assert_eq!(
        plan.condition(2).parameters.to_json(),
        r#"{"bird.body_drag_coefficient":0.1}"#
    );
    // A bound as an axis changes the starts of its conditions.
    let floor = parse(
        "name = \"f\"\n[grid]\nspeed_mps = 14\nclimb_deg = 0\n\"problem.frequency_hz.lower\" = [1.5, 4.5]\n[problem]\nlevels = 2\n",
    )
    .unwrap();
    let plan = floor.plan();
    let starts = |c: usize| plan.start_set(plan.condition(c).start_set).points;
    assert_eq!(starts(0)[0][0], 1.5);
    assert_eq!(starts(1)[0][0], 4.5);
}

#[test]
fn sweeps_without_axes_keep_their_definitions_and_hashes() {
    // The smoke sweep's hash as stored by the version before parameter axes existed.
    let smoke =
        SweepDefinition::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/smoke.toml"))
            .unwrap();
    let hash = wingbeat::store::sha256_hex(&smoke.canonical_json());
    assert!(hash.starts_with("a40955987342"), "{hash}");
    let plan = smoke.plan();
    assert!((0..plan.condition_count()).all(|c| plan.condition(c).parameters.is_empty()));
}

#[test]
fn bad_axes_are_refused_with_the_key_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("p.db");
    let good = dir.path().join("good.toml");
    std::fs::write(
        &good,
        "name = \"tiny\"\n[grid]\nspeed_mps = 10\nclimb_deg = 0\n[problem]\nlevels = 1\n[model]\ntime_steps = 100\nstrips = 8\n",
    )
    .unwrap();
    sweep_run(&good, &db);
    let fingerprint = || {
        TestCommand::query(
            &db,
            "SELECT (SELECT COUNT(*) FROM sweeps), (SELECT COUNT(*) FROM conditions), (SELECT COUNT(*) FROM jobs), (SELECT COUNT(*) FROM solutions)",
        )
        .arg("--csv")
        .stdout()
    };
    let before = fingerprint();
    let cases: [(&str, &[&str]); 4] = [
        (
            "\"bird.wingspan_m\" = [0.6]",
            &[
                "bad.toml:5",
                "grid.bird.wingspan_m",
                "unknown key",
                "bird.body_drag_coefficient",
            ],
        ),
        (
            "\"bird.body_drag_coefficient\" = [0.2, 20]",
            &[
                "bad.toml:5",
                "grid.bird.body_drag_coefficient",
                "20 is out of range",
                "0 to 10",
            ],
        ),
        (
            "\"polar.drag_scale\" = { from = 0, to = 2, step = 0.5 }",
            &["grid.polar.drag_scale", "0 is out of range", "0.1 to 10"],
        ),
        (
            "\"bird.wing_mass_kg\" = [0.02, 0.5]",
            &[
                "grid.bird.wing_mass_kg",
                "bird.wing_mass_kg = 0.5",
                "0 to 0.4 kg",
            ],
        ),
    ];
    for (axis, expected) in cases {
        let bad = dir.path().join("bad.toml");
        std::fs::write(
            &bad,
            format!("name = \"bad\"\n[grid]\nspeed_mps = 10\nclimb_deg = 0\n{axis}\n"),
        )
        .unwrap();
        let args = [
            "sweep",
            "run",
            bad.to_str().unwrap(),
            "--db",
            db.to_str().unwrap(),
        ];
        TestCommand::new(&args).expect_failure(2, expected);
        assert_eq!(fingerprint(), before, "{axis} changed the database");
    }
}

#[test]
fn a_changed_parameter_reaches_the_model_in_eval_and_in_a_sweep() {
    // At a fixed wingbeat, doubling the drag coefficients raises the power.
    let power = |extra: &[&str]| -> f64 {
        let mut args = vec![
            "eval",
            "--speed",
            "16",
            "--frequency",
            "3",
            "--elevation-amplitude",
            "47.89",
            "--pronation-amplitude",
            "8.98",
            "--stroke-plane",
            "-6.68",
            "--extension-amplitude",
            "0",
            "--json",
        ];
        args.extend_from_slice(extra);
        let out = wingbeat_ok(&args);
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        json["power_w"].as_f64().unwrap()
    };
    let plain = power(&[]);
    assert!(power(&["--drag-scale", "2"]) > plain + 0.01);
    assert_eq!(power(&["--drag-scale", "1"]), plain);

    // docs/model.md section 10's references: 32 starts at 16 m/s, least power 3.689 W unscaled,
    // 4.707 W with every drag coefficient doubled, 3.078 W with twice the disc area.
    let dir = tempfile::tempdir().unwrap();
    let sweep = dir.path().join("scales.toml");
    std::fs::write(
        &sweep,
        "name = \"scales\"\n[grid]\nspeed_mps = 16\nclimb_deg = 0\nvary = \"one_at_a_time\"\n\
         \"polar.drag_scale\" = [2]\n\"model.disc_area_scale\" = [2]\n[problem]\nlevels = 2\n",
    )
    .unwrap();
    let db = dir.path().join("scales.db");
    sweep_run(&sweep, &db);
    let rows = query_json(
        &db,
        "SELECT parameters, power_w FROM global_solutions ORDER BY condition_index",
    );
    // Axes come in the order of their names.
    let expected = [
        ("{}", 3.689),
        (r#"{"model.disc_area_scale":2.0}"#, 3.078),
        (r#"{"polar.drag_scale":2.0}"#, 4.707),
    ];
    for (row, (parameters, watts)) in rows.iter().zip(expected) {
        assert_eq!(row["parameters"], parameters);
        let power = row["power_w"].as_f64().unwrap();
        assert!(
            (power - watts).abs() < 6e-4,
            "{parameters}: {power} W, docs/model.md {watts} W"
        );
    }
    // Plain SQL can filter by a parameter (the bundled SQLite's json_extract).
    let n = query_first(
        db.to_str().unwrap(),
        "SELECT COUNT(*) AS n FROM global_solutions WHERE json_extract(parameters, '$.\"polar.drag_scale\"') = 2",
    );
    assert_eq!(n, "1");
}

#[test]
fn the_sensitivity_report_section_and_its_families_of_curves() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let db = db.to_str().unwrap();
    let grid = "[grid]\nspeed_mps = [12, 13.6]\nclimb_deg = 0\nvary = \"one_at_a_time\"\n\"polar.drag_scale\" = [0.5, 2]\n";
    let coarse = "[model]\ntime_steps = 100\nstrips = 12\n[problem]\nlevels = 2\n";
    let free = dir.path().join("free.toml");
    std::fs::write(&free, format!("name = \"sensitivity\"\n{grid}{coarse}")).unwrap();
    let control = dir.path().join("control.toml");
    std::fs::write(
        &control,
        format!(
            "name = \"sensitivity-control-e025\"\n{grid}{coarse}fix = {{ extension_amplitude = 0.25 }}\n"
        ),
    )
    .unwrap();
    wingbeat_ok(&["sweep", "run", free.to_str().unwrap(), "--db", db]);
    wingbeat_ok(&["sweep", "run", control.to_str().unwrap(), "--db", db]);
    let report = dir.path().join("report.md");
    wingbeat_ok(&["report", "--db", db, "--out", report.to_str().unwrap()]);
    let text = std::fs::read_to_string(&report).unwrap();
    assert!(text.contains("## Sensitivity to the lost inputs"), "{text}");
    // More drag, more power: the elasticity of the least power is positive.
    let row = text
        .lines()
        .find(|l| l.starts_with("| polar.drag_scale | 0.5, 2 |"))
        .unwrap_or_else(|| panic!("no elasticity row in:\n{text}"));
    let elasticity: f64 = row.split('|').nth(3).unwrap().trim().parse().unwrap();
    assert!(elasticity > 0.0, "{row}");
    assert!(text.contains("E = 0.25 control's excess"), "{text}");
    assert!(
        text.contains("The single input closest to it: polar.drag_scale = "),
        "{text}"
    );
    // The family of power curves: the defaults and each value.
    let figures = dir.path().join("figures");
    wingbeat_ok(&[
        "plot",
        "sensitivity",
        "--db",
        db,
        "--out",
        figures.to_str().unwrap(),
    ]);
    let svg = std::fs::read_to_string(figures.join("sensitivity-polar-drag_scale.svg")).unwrap();
    let document = roxmltree::Document::parse(&svg).unwrap();
    let names: Vec<&str> = document
        .descendants()
        .filter_map(|n| n.attribute("data-name"))
        .collect();
    assert_eq!(
        names,
        ["defaults", "polar.drag_scale = 0.5", "polar.drag_scale = 2"],
        "{svg}"
    );
}
