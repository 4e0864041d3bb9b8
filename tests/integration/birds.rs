//! The birds in `birds/`, the `wingbeat bird` allometry command that wrote them, and their cruise
//! sweeps.

use crate::util::{TestCommand, wingbeat_ok};
use std::path::{Path, PathBuf};
use wingbeat::input::{load_bird, parse_bird};
use wingbeat::physics::Bird;
use wingbeat::physics::allometry::wingbeat_frequency_hz;
use wingbeat::sweep::SweepDefinition;

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// The commands that wrote the shipped bird files (docs/reproduction.md, "Other birds"), with their measurements.
const SHIPPED: [(&str, &[&str]); 2] = [
    (
        "birds/jackdaw.toml",
        &[
            "bird",
            "--mass",
            "0.215",
            "--span",
            "0.67",
            "--area",
            "0.0652",
            "--passerine",
            "--body-drag",
            "0.2",
            "--name",
            "jackdaw (Corvus monedula)",
            "--source",
            "measured on a jackdaw in the Lund wind tunnel by KleinHeerenbrink, Warfvinge & Hedenström (2016) J. Exp. Biol. 219, 1572-1581, whose body drag coefficient 0.2 (tail folded) is used",
        ],
    ),
    (
        "birds/zebra-finch.toml",
        &[
            "bird",
            "--mass",
            "0.0133",
            "--span",
            "0.161",
            "--area",
            "0.00628",
            "--passerine",
            "--name",
            "zebra finch (Taeniopygia guttata)",
            "--source",
            "means of 12 zebra finches, Tobalske et al. (2005) J. Exp. Biol. 208, 2895-2901, Table 1 (the area is its 'combined area of both wings and body', 62.8 cm^2)",
        ],
    ),
];

#[test]
fn the_shipped_bird_files_are_what_the_command_writes_and_load() {
    for (file, args) in SHIPPED {
        let out = wingbeat_ok(args);
        let written = String::from_utf8(out.stdout).unwrap();
        let shipped = std::fs::read_to_string(repo(file)).unwrap();
        assert_eq!(
            written,
            shipped,
            "{file} differs from `wingbeat {}`",
            args.join(" ")
        );
        let bird = load_bird(&repo(file)).unwrap();
        // The measured numbers arrive unchanged; the wing's area is the measured one.
        let value = |flag: &str| {
            let i = args.iter().position(|a| *a == flag).unwrap();
            args[i + 1].parse::<f64>().unwrap()
        };
        assert_eq!(bird.body_mass_kg, value("--mass"), "{file}");
        assert_eq!(2.0 * bird.wing_length_m, value("--span"), "{file}");
        let area = 2.0 * bird.planform.area_m2(bird.wing_length_m);
        assert!(
            (area / value("--area") - 1.0).abs() < 1e-3,
            "{file}: {area}"
        );
        // Every number has its source beside it.
        for key in [
            "body_mass_kg",
            "wing_mass_kg",
            "body_frontal_area_m2",
            "body_drag_coefficient",
            "wing_length_m",
            "wing_mass_span_m",
            "[planform]",
        ] {
            let line = shipped
                .lines()
                .find(|l| l.starts_with(key))
                .unwrap_or_else(|| panic!("{file}: no {key}"));
            assert!(line.contains(" # "), "{file}: {line}");
        }
        assert!(shipped.contains("van den Berg & Rayner (1995) J. Exp. Biol. 198"));
        assert!(shipped.contains("Hedenström & Rosén (2003)"));
    }
    let pigeon = load_bird(&repo("birds/pigeon.toml")).unwrap();
    assert_eq!(
        pigeon,
        Bird::pigeon(),
        "birds/pigeon.toml is the built-in pigeon"
    );
}

#[test]
fn the_command_reproduces_the_pigeon_within_the_equations_scatter() {
    let args = [
        "bird", "--mass", "0.4", "--span", "0.64", "--area", "0.0616", "--name", "pigeon",
    ];
    let out = wingbeat_ok(&args);
    let bird = parse_bird(&String::from_utf8(out.stdout).unwrap(), "stdout").unwrap();
    let pigeon = Bird::pigeon();
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert_eq!(bird.wing_length_m, pigeon.wing_length_m);
    assert_eq!(bird.body_drag_coefficient, pigeon.body_drag_coefficient);
    // van den Berg & Rayner's exponents' 95% ranges make +-7% (wing mass) and +-6% (radius);
    // the paper took these two numbers from those equations, so they agree to rounding.
    assert!(
        rel(bird.wing_mass_kg, pigeon.wing_mass_kg) < 0.005,
        "{}",
        bird.wing_mass_kg
    );
    assert!(rel(bird.wing_mass_span_m, pigeon.wing_mass_span_m) < 0.005);
    // Pennycuick et al.'s frontal area against the paper's measured 0.0036 m^2: within 25%
    // (the passerine equation gives 67% more at this mass).
    assert!(rel(bird.body_frontal_area_m2, pigeon.body_frontal_area_m2) < 0.25);
    let chord_error = bird
        .planform
        .chord_m
        .iter()
        .zip(&pigeon.planform.chord_m)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(chord_error < 2e-4, "{chord_error}");
}

#[test]
fn bad_measurements_are_refused_naming_the_flag_and_an_existing_file_is_kept() {
    let base = [
        "bird", "--mass", "0.2", "--span", "0.7", "--area", "0.06", "--name", "k",
    ];
    for (flag, value, allowed) in [
        ("--span", "-0.7", "greater than 0 and at most 20 m"),
        ("--mass", "0", "greater than 0 and at most 1000 kg"),
        ("--area", "1e9", "greater than 0 and at most 100 m^2"),
    ] {
        let mut args: Vec<&str> = base.to_vec();
        let i = args.iter().position(|a| *a == flag).unwrap();
        args[i + 1] = value;
        TestCommand::new(&args).expect_failure(2, &[&format!("invalid value for {flag}"), allowed]);
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("kestrel.toml");
    std::fs::write(&path, "keep me").unwrap();
    let mut args: Vec<&str> = base.to_vec();
    let out_path = path.to_str().unwrap();
    args.extend(["--out", out_path]);
    TestCommand::new(&args).expect_failure(2, &["--out"]);
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "keep me");
    std::fs::remove_file(&path).unwrap();
    wingbeat_ok(&args);
    assert!(load_bird(&path).is_ok());
}

#[test]
fn each_bird_has_a_cruise_sweep_with_its_allometric_frequency_bounds() {
    for (sweep, bird) in [
        ("sweeps/jackdaw-cruise.toml", "birds/jackdaw.toml"),
        ("sweeps/zebra-finch-cruise.toml", "birds/zebra-finch.toml"),
    ] {
        let definition = SweepDefinition::load(&repo(sweep)).unwrap();
        assert_eq!(definition.bird, load_bird(&repo(bird)).unwrap(), "{sweep}");
        assert!(definition.climbs_deg.iter().all(|&c| c == 0.0));
        let f = wingbeat_frequency_hz(definition.bird.wing_length_m);
        assert!(
            (definition.problem.lower[0] - 0.5 * f).abs() < 0.01,
            "{sweep}"
        );
        assert!(
            (definition.problem.upper[0] - 1.5 * f).abs() < 0.01,
            "{sweep}"
        );
        assert_eq!(definition.problem.start_count(), 243);
    }
}

#[test]
fn the_jackdaws_least_power_sits_where_the_pigeons_does_against_the_classic_curve() {
    use wingbeat::optimise::{SolverSettings, solve_condition};
    use wingbeat::physics::FlightCondition;
    use wingbeat::report::pennycuick;
    // The sweep (243 starts, 1 m/s steps) finds 1.50 W at 11 m/s, the classic curve 2.40 W at
    // 7.6 m/s: 1.45 and 0.62 times, against the pigeon's 1.38 and 0.56 (report/birds.md).
    // Here 32 starts at 7, 11 and 15 m/s: the curve is U-shaped about 11 m/s, and there the
    // ratios lie within 0.25 of the pigeon's.
    let mut definition = SweepDefinition::load(&repo("sweeps/jackdaw-cruise.toml")).unwrap();
    definition.problem.levels = 2;
    let model = definition.build_model();
    let power = |speed: f64| {
        let result = solve_condition(
            &model,
            FlightCondition::new(speed, 0.0),
            &definition.problem,
            &SolverSettings::default(),
            None,
            2,
        );
        result.global().expect("a converged run").power_w
    };
    let (slow, middle, fast) = (power(7.0), power(11.0), power(15.0));
    assert!(middle < slow && middle < fast, "{slow} {middle} {fast}");
    let (vmp, pmin) = pennycuick::minimum_power(&definition.bird);
    assert!((11.0 / vmp - 1.38).abs() < 0.25, "{vmp}");
    assert!(
        (middle / pmin - 0.56).abs() < 0.25,
        "{middle} against {pmin}"
    );
}
