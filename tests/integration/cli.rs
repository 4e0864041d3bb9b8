//! The `wingbeat` command: output, errors that name the flag, file and key, determinism.

use crate::util::TestCommand;

const STIFF_WING: [&str; 14] = [
    "eval",
    "--speed",
    "13.6",
    "--climb",
    "0",
    "--frequency",
    "5.1",
    "--elevation-amplitude",
    "36",
    "--pronation-amplitude",
    "20",
    "--stroke-plane",
    "-10",
    "--extension-amplitude",
];

fn eval_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut args: Vec<&str> = STIFF_WING.to_vec();
    args.push("1");
    args.extend_from_slice(extra);
    args
}

#[test]
fn eval_json_has_the_eval_vector_keys_and_values() {
    let json: serde_json::Value = TestCommand::new(&eval_args(&["--json"])).stdout_json();
    let close = |key: &str, i: Option<usize>, expected: f64| {
        let v = match i {
            Some(i) => json[key][i].as_f64().unwrap(),
            None => json[key].as_f64().unwrap(),
        };
        assert!(
            (v - expected).abs() <= 1e-6 * expected.abs().max(1e-2),
            "{key}: {v} vs {expected}"
        );
    };
    close("required_force_n", Some(0), 0.1019592);
    close("mean_force_n", Some(1), 5.804538839746438);
    close("induced_velocity_mps", Some(1), -0.9115667560877945);
    close("disc_area_m2", None, 0.12867963509103794);
    close("power_w", None, 7.665556238947473);
    let json: serde_json::Value =
        TestCommand::new(&eval_args(&["--json", "--power", "distributed"])).stdout_json();
    assert!((json["power_w"].as_f64().unwrap() - 13.97947610987087).abs() < 1e-5);
}

#[test]
fn eval_human_output_and_trace() {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("beat.csv");
    let text = TestCommand::new(&eval_args(&[
        "--trace",
        trace.to_str().unwrap(),
        "--time-steps",
        "100",
    ]))
    .stdout();
    assert!(
        text.contains("mean power") && text.contains("7.66"),
        "{text}"
    );
    let csv = std::fs::read_to_string(&trace).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 101);
    assert!(lines[0].starts_with("phase,elevation_deg,pronation_deg,stroke_plane_deg,extension"));
    // Mid-downstroke (phase 0.25): elevation 0, pronation at its amplitude, wing extended.
    let row: Vec<f64> = lines[26].split(',').map(|c| c.parse().unwrap()).collect();
    assert!(
        (row[0] - 0.25).abs() < 1e-12
            && row[1].abs() < 1e-9
            && (row[2] - 20.0).abs() < 1e-9
            && (row[4] - 1.0).abs() < 1e-12
    );
}

fn assert_refused(args: &[&str], needles: &[&str]) {
    TestCommand::new(args).expect_failure(2, needles);
}

#[test]
fn bad_eval_values_name_the_flag_and_range() {
    let mut negative = eval_args(&[]);
    negative[2] = "-3";
    assert_refused(&negative, &["--speed", "0 to 100 m/s"]);
    let mut zero_frequency = eval_args(&[]);
    zero_frequency[6] = "0";
    assert_refused(&zero_frequency, &["--frequency", "0.1 to 100 Hz"]);
    let mut nan = eval_args(&[]);
    nan[8] = "NaN";
    assert_refused(&nan, &["--elevation-amplitude", "0 to 90 deg"]);
    let mut args: Vec<&str> = STIFF_WING.to_vec();
    args.push("1.5");
    assert_refused(&args, &["--extension-amplitude", "0 to 1"]);
    assert_refused(&eval_args(&["--colour", "red"]), &["--colour"]);
    assert_refused(
        &eval_args(&["--negative-work-factor", "2"]),
        &["--negative-work-factor", "0 to 1"],
    );
}

#[test]
fn bad_solver_settings_are_refused_with_the_same_ranges_as_sweep_files() {
    // One definition of each range (src/optimise/slsqp.rs) serves solve, sweep retry and sweep
    // files; `--max-evaluations 0` used to be accepted here and read as "no limit".
    let solve = |flag: &str, value: &str| {
        vec!["solve", "--speed", "5", "--levels", "2", flag, value]
            .into_iter()
            .map(str::to_string)
            .collect::<Vec<String>>()
    };
    for (flag, value, range) in [
        ("--max-evaluations", "0", "1 to 100000"),
        ("--restarts", "11", "0 to 10"),
        ("--accuracy", "0", "1e-14 to 0.01"),
    ] {
        let args = solve(flag, value);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        TestCommand::new(&args).expect_failure(2, &[flag, range]);
    }
}

#[test]
fn bad_bird_and_polar_files_name_the_file_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let bird = dir.path().join("heavy.toml");
    let text = wingbeat::input::bird_to_toml(&wingbeat::physics::Bird::pigeon())
        .replace("hand_wing_ratio = 0.74", "hand_wing_ratio = 1.7");
    std::fs::write(&bird, text).unwrap();
    assert_refused(
        &eval_args(&["--bird", bird.to_str().unwrap()]),
        &["heavy.toml", "hand_wing_ratio", "0 to 1"],
    );
    let polar = dir.path().join("short.csv");
    std::fs::write(
        &polar,
        "reynolds,alpha_deg,cl,cd\n1e5,0,0.1,0.01\n1e5,1,0.2,0.01\n1e5,2,0.3,0.01\n",
    )
    .unwrap();
    assert_refused(
        &eval_args(&["--polar", polar.to_str().unwrap()]),
        &["short.csv", "at least 4 alpha points"],
    );
    std::fs::write(&polar, "reynolds,alpha_deg,cl,cd\n1e5,0,0.1,0.01\n1e5,1,0.2,0.01\n1e5,2,0.3,0.01\n1e5,3,0.4,0.01\n2e5,0,0.1,0.01\n2e5,2,0.2,0.01\n2e5,3,0.3,0.01\n2e5,4,0.4,0.01\n").unwrap();
    assert_refused(
        &eval_args(&["--polar", polar.to_str().unwrap()]),
        &["short.csv", "not rectangular"],
    );
    std::fs::write(&polar, "reynolds,alpha_deg,cl,cd\n1e5,0,0.1,0.01\n1e5,2,0.2,0.01\n1e5,1,0.3,0.01\n1e5,3,0.4,0.01\n").unwrap();
    assert_refused(
        &eval_args(&["--polar", polar.to_str().unwrap()]),
        &["short.csv:4", "sorted"],
    );
    std::fs::write(
        &polar,
        "reynolds,alpha_deg,cl,cd\n1e5,0,0.1,0.01\n1e5,1,inf,0.01\n",
    )
    .unwrap();
    assert_refused(
        &eval_args(&["--polar", polar.to_str().unwrap()]),
        &["short.csv:3", "`cl`", "finite"],
    );
    assert_refused(
        &eval_args(&["--bird", "/nonexistent/bird.toml"]),
        &["--bird", "/nonexistent/bird.toml", "cannot read"],
    );
}

#[test]
fn solve_json_is_deterministic_and_complete() {
    let args = ["solve", "--speed", "13.6", "--starts", "0,17,242", "--json"];
    let first = TestCommand::new(&args).expect_success();
    let second = TestCommand::new(&args)
        .arg("--threads")
        .arg("1")
        .expect_success();
    assert_eq!(
        first.stdout, second.stdout,
        "same numbers whatever the thread count"
    );
    let json: serde_json::Value = serde_json::from_slice(&first.stdout).unwrap();
    assert_eq!(json["speed_mps"], 13.6);
    let runs = json["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 3);
    for key in [
        "start_index",
        "converged",
        "reason",
        "power_w",
        "frequency_hz",
        "elevation_amplitude_deg",
        "pronation_amplitude_deg",
        "stroke_plane_deg",
        "extension_amplitude",
        "class",
        "iterations",
        "evaluations",
        "residual_x_n",
        "residual_z_n",
    ] {
        assert!(runs[0].get(key).is_some(), "missing {key}");
    }
    assert_eq!(runs[2]["start_index"], 242);
    assert!(json["global"]["power_w"].as_f64().unwrap() > 3.0);
}

#[test]
fn solve_options_are_validated() {
    assert_refused(
        &["solve", "--speed", "5", "--fix", "wingspan=3"],
        &["--fix", "unknown variable", "extension_amplitude"],
    );
    assert_refused(
        &["solve", "--speed", "5", "--bound", "frequency_hz=3:200"],
        &["frequency_hz", "physical range"],
    );
    assert_refused(
        &["solve", "--speed", "5", "--starts", "0,400"],
        &["--starts", "0 to 242"],
    );
    assert_refused(
        &["solve", "--speed", "5", "--levels", "0"],
        &["levels", "1 to 9"],
    );
    let json: serde_json::Value = TestCommand::new(&[
        "solve",
        "--speed",
        "16",
        "--fix",
        "extension_amplitude=1",
        "--levels",
        "2",
        "--starts",
        "0,5",
    ])
    .json()
    .stdout_json();
    assert_eq!(json["runs"][0]["extension_amplitude"], 1.0);
}
