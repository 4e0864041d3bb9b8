//! Sweep files: the shipped sweeps expand to the expected grids, and bad files are refused with
//! a message naming the file, the key and the line.

use std::path::Path;
use wingbeat::sweep::SweepDefinition;

fn load(name: &str) -> SweepDefinition {
    SweepDefinition::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("sweeps")
            .join(name),
    )
    .unwrap()
}

#[test]
fn shipped_sweeps_expand_to_their_grids() {
    // (file, conditions, starts per condition)
    let expected = [
        ("cruise.toml", 61, 243),
        ("climb.toml", 25, 243),
        ("climb-cost.toml", 23 * 7, 243),
        ("cruise-control-e025.toml", 61, 81),
        ("cruise-extended.toml", 61, 81),
        ("cruise-massless.toml", 61, 243),
        ("hover-unbounded.toml", 1, 243),
        ("smoke.toml", 3, 32),
    ];
    for (file, conditions, starts) in expected {
        let sweep = load(file);
        assert_eq!(sweep.conditions().len(), conditions, "{file}");
        assert_eq!(sweep.problem.start_count(), starts, "{file}");
        assert_eq!(sweep.job_count(), (conditions * starts) as u64, "{file}");
    }
    // The continuation variant of the coarse envelope writes the coarse lattice's jobs alone:
    // the hover and 4 speeds by 3 climbs (stride 2 and each axis's last point).
    let continued = load("envelope-coarse-continuation.toml");
    assert_eq!(continued.conditions().len(), 36);
    assert_eq!(continued.job_count(), 13 * 243);
    assert_eq!(
        continued.condition_lattice().unwrap().coarse_count(),
        13,
        "envelope-coarse-continuation.toml"
    );
    let cruise = load("cruise.toml");
    assert_eq!(cruise.speeds_mps[1], 0.5);
    assert_eq!(*cruise.speeds_mps.last().unwrap(), 30.0);
    let climb = load("climb.toml");
    assert_eq!(climb.problem.upper[0], 9.4);
    assert_eq!(climb.climbs_deg[0], -60.0);
    assert_eq!(
        climb.problem.lower[3], -180.0,
        "descent needs the stroke plane past -90 deg"
    );
    assert_eq!(
        load("cruise-massless.toml").model.wing_mass_override_kg,
        Some(0.0)
    );
    assert_eq!(load("hover-unbounded.toml").problem.upper[0], 40.0);
    assert_eq!(
        load("cruise-control-e025.toml").problem.fixed[4],
        Some(0.25)
    );
}

fn refused(text: &str, needles: &[&str]) {
    let err = SweepDefinition::parse(text, "bad.toml", Path::new("."))
        .expect_err(text)
        .to_string();
    for needle in needles {
        assert!(err.contains(needle), "`{needle}` not in: {err}");
    }
}

const GOOD: &str =
    "name = \"t\"\n[grid]\nspeed_mps = { from = 0, to = 4, step = 2 }\nclimb_deg = 0\n";

#[test]
fn bad_sweep_files_are_refused_with_file_key_and_line() {
    assert_eq!(
        SweepDefinition::parse(GOOD, "t", Path::new("."))
            .unwrap()
            .speeds_mps,
        vec![0.0, 2.0, 4.0]
    );
    refused(
        &format!("colour = 3\n{GOOD}"),
        &[
            "bad.toml:1",
            "`colour`",
            "unknown key",
            "allowed keys here: name",
        ],
    );
    refused(
        &format!("{GOOD}colour = 3\n"),
        &["bad.toml:5", "`grid.colour`", "unknown key"],
    );
    // A near miss names the key it was probably meant to be.
    refused(
        &GOOD.replace("climb_deg = 0", "climb_dge = 0"),
        &[
            "bad.toml:4",
            "`grid.climb_deg`",
            "missing (is `climb_dge` meant to be `climb_deg`?)",
        ],
    );
    refused(
        &format!("{GOOD}[problem]\nlevles = 2\n"),
        &["bad.toml:6", "`problem.levles`", "(did you mean `levels`?)"],
    );
    refused(
        &GOOD.replace("climb_deg = 0", "climb_deg = \"flat\""),
        &["bad.toml:4", "grid.climb_deg", "found string"],
    );
    refused(
        &GOOD.replace("step = 2", "step = 0"),
        &["bad.toml:3", "grid.speed_mps", "step 0"],
    );
    refused(
        &GOOD.replace("from = 0, to = 4", "from = 4, to = 0"),
        &["grid.speed_mps", "reversed"],
    );
    refused(
        &GOOD.replace("climb_deg = 0", "climb_deg = []"),
        &["grid.climb_deg", "empty"],
    );
    refused(
        &GOOD.replace("to = 4", "to = 400"),
        &["grid.speed_mps", "400 is out of range", "0 to 100 m/s"],
    );
    refused(
        &format!("{GOOD}[problem]\nbounds = {{ frequency_hz = [3, 200] }}\n"),
        &[
            "problem.bounds.frequency_hz",
            "physical range 0.1 to 100 Hz",
        ],
    );
    // A non-number inside a bounds pair is refused, not dropped.
    refused(
        &format!("{GOOD}[problem]\nbounds = {{ frequency_hz = [3, \"x\", 9] }}\n"),
        &[
            "bad.toml:6",
            "problem.bounds",
            "`frequency_hz`: expected [lower, upper], two numbers",
        ],
    );
    refused(
        &format!("{GOOD}[solver]\nrestarts = 11\n"),
        &["solver.restarts", "11 is out of range", "0 to 10"],
    );
    refused(
        &format!("{GOOD}[solver]\nmax_evaluations = 0\n"),
        &["solver.max_evaluations", "0 is out of range", "1 to 100000"],
    );
    refused(
        &format!("{GOOD}[problem]\nfix = {{ wingspan = 3 }}\n"),
        &["problem.fix", "unknown variable `wingspan`"],
    );
    refused(
        &format!("{GOOD}[model]\nbird = \"no-such-bird.toml\"\n"),
        &[
            "bad.toml:6",
            "model.bird",
            "cannot read",
            "no-such-bird.toml",
        ],
    );
    refused(
        &format!("{GOOD}[model]\npower = \"muscle\"\n"),
        &["model.power", "`point` or `distributed`"],
    );
    refused(
        &format!("{GOOD}[problem]\nlevels = 2.5\n"),
        &["problem.levels", "whole number"],
    );
    refused("name = \"t\"\n[grid\n", &["bad.toml:2"]);
    refused(
        "[grid]\nspeed_mps = 1\nclimb_deg = 0\n",
        &["`name`", "missing"],
    );
}

#[test]
fn canonical_json_round_trips() {
    for file in ["cruise-massless.toml", "climb.toml", "smoke.toml"] {
        let sweep = load(file);
        let json = sweep.canonical_json();
        let back = SweepDefinition::from_canonical_json(&json).unwrap();
        assert_eq!(back.canonical_json(), json, "{file}");
        assert_eq!(back.job_count(), sweep.job_count());
    }
    assert_ne!(
        load("cruise.toml").canonical_json(),
        load("cruise-massless.toml").canonical_json()
    );
}

#[test]
fn every_distributed_twin_is_its_paper_sweep_but_for_the_power() {
    // The reproduction runs each paper sweep in both formulations (the files `X.toml` and
    // `X-distributed.toml`); the twin must differ in its name, description and power mode
    // only, which is the rule the reports find twins by.
    use wingbeat::report::paper::PAPER_SWEEPS;
    use wingbeat::stored::Formulation;
    for name in PAPER_SWEEPS {
        let definition = |file: &str| -> serde_json::Value {
            serde_json::from_str(&load(file).canonical_json()).unwrap()
        };
        let paper = definition(&format!("{name}.toml"));
        let mut twin = definition(&format!("{name}-distributed.toml"));
        assert_eq!(paper["model"]["power"], "point", "{name}");
        assert_eq!(twin["model"]["power"], "distributed", "{name}");
        let of = |v: &serde_json::Value| Formulation::of(&v.to_string()).unwrap();
        assert!(of(&paper).is_twin_of(&of(&twin)), "{name}");
        assert!(!of(&paper).is_twin_of(&of(&paper)), "{name}");
        twin["model"]["power"] = "point".into();
        for key in ["name", "description"] {
            twin[key] = paper[key].clone();
        }
        assert_eq!(twin, paper, "{name}");
    }
    // A sweep that differs in anything else is no twin.
    let cruise = load("cruise.toml").canonical_json();
    let massless = load("cruise-massless-distributed.toml").canonical_json();
    let (a, b) = (
        Formulation::of(&cruise).unwrap(),
        Formulation::of(&massless).unwrap(),
    );
    assert!(a.power != b.power && !a.is_twin_of(&b));
}

#[test]
fn validation_sweeps_switch_on_what_their_names_say() {
    use wingbeat::physics::WakeMode;
    use wingbeat::report::validation::{CONFIGURATIONS, FORMULATIONS, sweep_name};
    let paper_high_angle = load("validation/validation-paper.toml").polar.high_angle();
    for configuration in CONFIGURATIONS {
        for formulation in FORMULATIONS {
            let name = sweep_name(&configuration, formulation);
            let sweep = load(&format!("validation/{name}.toml"));
            assert_eq!(sweep.name, name);
            // The same twelve speeds, 243 starts each, the paper's bounds.
            assert_eq!(sweep.conditions().len(), 12, "{name}");
            assert_eq!(sweep.speeds_mps[1], 4.46, "{name}");
            assert_eq!(sweep.problem.start_count(), 243, "{name}");
            let key = configuration.key;
            // The best configuration takes every ingredient that holds; the lifting-line wake
            // stands in for the time-resolved one.
            let on = |ingredient: &str| {
                key == ingredient
                    || key == "all"
                    || (key == "best"
                        && ["high-angle", "elastic", "wing-mass"].contains(&ingredient))
            };
            let model = &sweep.model;
            assert_eq!(model.power, formulation, "{name}");
            assert_eq!(model.wake == WakeMode::TimeResolved, on("wake"), "{name}");
            assert_eq!(
                model.wake == WakeMode::LiftingLine,
                ["lifting-line", "best"].contains(&key),
                "{name}"
            );
            let asymmetric = ["asymmetry", "best"].contains(&key);
            // Storage of 8% of the net work (Tobalske & Biewener's measure), none of the
            // negative work's share.
            assert_eq!(model.elastic_storage_net == 0.08, on("elastic"), "{name}");
            assert_eq!(model.elastic_storage, 0.0, "{name}");
            // The measured wing, folding at its elbow.
            assert_eq!(
                sweep
                    .bird
                    .wing_mass_distribution
                    .as_ref()
                    .is_some_and(|d| d.fold_span_fraction > 0.0),
                on("wing-mass"),
                "{name}"
            );
            assert_eq!(
                sweep.bird.wing_mass_distribution.is_some(),
                on("wing-mass"),
                "{name}"
            );
            // The pigeon-wing set: its lift peak at 43 deg and its drag at 45 deg.
            let high_angle = sweep.polar.high_angle();
            assert_eq!(
                (high_angle.lift_peak_deg, high_angle.drag_45) == (43.0, 0.469),
                on("high-angle"),
                "{name}"
            );
            assert_eq!(high_angle == paper_high_angle, !on("high-angle"), "{name}");
            // The asymmetry, free only in its own configuration and the best (by Sobol starts).
            assert_eq!(sweep.problem.frees_asymmetry(), asymmetric, "{name}");
            // A free asymmetry keeps the wings from crossing.
            assert_eq!(sweep.problem.intersection, asymmetric, "{name}");
            assert_eq!(
                sweep.problem.free_variables().len(),
                if asymmetric { 8 } else { 5 },
                "{name}"
            );
        }
    }
}

#[test]
fn each_carried_sweep_is_its_validation_sweep_at_slow_speed_with_the_measured_share_carried() {
    use wingbeat::report::validation::{
        CARRIED_WEIGHT_SHARE, CONFIGURATIONS, FORMULATIONS, carried_sweep_name, sweep_name,
    };
    for configuration in CONFIGURATIONS {
        for formulation in FORMULATIONS {
            let parent = load(&format!(
                "validation/{}.toml",
                sweep_name(&configuration, formulation)
            ));
            let name = carried_sweep_name(&configuration, formulation);
            let carried = load(&format!("validation/{name}.toml"));
            assert_eq!(carried.name, name);
            // The same model, bird file and problem: only the speed and the weight differ.
            assert_eq!(carried.model, parent.model, "{name}");
            assert_eq!(carried.bird, parent.bird, "{name}");
            assert_eq!(carried.problem, parent.problem, "{name}");
            assert_eq!(carried.speeds_mps, vec![4.46], "{name}");
            let conditions = carried.conditions();
            assert_eq!(conditions.len(), 1, "{name}");
            let json = carried.canonical_json();
            let mass = CARRIED_WEIGHT_SHARE * parent.bird.body_mass_kg;
            assert!(
                (mass - 0.298).abs() < 1e-12 && json.contains("\"bird.body_mass_kg\""),
                "{name}: {json}"
            );
            assert!(json.contains("0.298"), "{name}: {json}");
        }
    }
}

#[test]
fn a_sobol_design_expands_to_its_count_and_is_refused_out_of_range() {
    let sobol =
        format!("{GOOD}[problem]\nstart_design = \"sobol\"\nsobol_starts = 16\nsobol_seed = 7\n");
    let sweep = SweepDefinition::parse(&sobol, "t", Path::new(".")).unwrap();
    assert_eq!(sweep.job_count(), 3 * 16);
    // Stored in the canonical definition, and read back the same.
    let json = sweep.canonical_json();
    assert!(json.contains(r#""sobol":{"count":16,"seed":7}"#), "{json}");
    let back = SweepDefinition::from_canonical_json(&json).unwrap();
    assert_eq!(back.problem.start_point(3), sweep.problem.start_point(3));
    // The grid's definitions have no such key, so their hashes are as before.
    assert!(!load("cruise.toml").canonical_json().contains("sobol"));
    refused(
        &format!("{GOOD}[problem]\nsobol_starts = 16\n"),
        &["bad.toml", "sobol_starts", "start_design = \"sobol\""],
    );
    refused(
        &format!("{GOOD}[problem]\nstart_design = \"sobol\"\nsobol_starts = 0\n"),
        &["bad.toml", "sobol_starts", "1 to 65536"],
    );
    refused(
        &format!("{GOOD}[problem]\nstart_design = \"latin\"\n"),
        &[
            "bad.toml",
            "start_design",
            "\"grid\", \"sobol\" or \"continuation\"",
        ],
    );
}
