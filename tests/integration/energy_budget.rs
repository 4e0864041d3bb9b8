//! The energy budget (docs/model.md section 11): the distributed power closes it at every
//! kernel variant and every polar branch; the paper's point power leaves out what MODEL's
//! reference figure says; every output that carries a solution carries its budget.

use crate::util::{query_json, uniform_sequence, wingbeat_ok};
use wingbeat::physics::{
    Bird, EnergyBudget, FlightCondition, KernelVariant, Model, ModelSettings, Polar, PowerMode,
    Wingbeat,
};

fn model(power: PowerMode, wing_mass_kg: Option<f64>) -> Model {
    Model::new(
        Bird::pigeon(),
        Polar::default_naca6409(),
        ModelSettings {
            power,
            wing_mass_override_kg: wing_mass_kg,
            ..Default::default()
        },
    )
}

/// `|a - b|` within `tolerance` of the larger of their magnitudes (and of 1 W).
fn assert_relative(what: &str, a: f64, b: f64, tolerance: f64) {
    let scale = a.abs().max(b.abs()).max(1.0);
    assert!(
        (a - b).abs() <= tolerance * scale,
        "{what}: {a} against {b} (difference {:e})",
        a - b
    );
}

/// The angle-of-attack regions of the polar (docs/model.md section 4), by the angle in degrees:
/// the table, the two blend bands, the trigonometric model, and flow from behind.
fn region(alpha_deg: f64) -> usize {
    match alpha_deg {
        a if a.abs() > 90.0 => 4,
        a if (-18.0..=14.0).contains(&a) => 0,
        a if (14.0..18.0).contains(&a) => 1,
        a if (-22.0..-18.0).contains(&a) => 2,
        _ => 3,
    }
}

/// Random kinematics over the whole box of the paper's bounds, E at its ends too, at hover,
/// level flight and steep climb and descent.
fn cases() -> Vec<(FlightCondition, Wingbeat<f64>)> {
    let mut uniform = uniform_sequence(0x51_7cc1_b727_220a);
    let mut out = Vec::new();
    for k in 0..36 {
        let speed = match k % 4 {
            0 => 0.0,
            _ => 30.0 * uniform(),
        };
        let climb = [0.0, 60.0, -60.0][k % 3];
        let extension = match k % 6 {
            0 => 0.0,
            1 => 1.0,
            _ => uniform(),
        };
        let wingbeat = Wingbeat::from_degrees(
            3.0 + 6.0 * uniform(),
            75.0 * uniform(),
            90.0 * uniform(),
            -90.0 * uniform(),
            extension,
        );
        out.push((FlightCondition::new(speed, climb), wingbeat));
    }
    out
}

#[test]
fn distributed_power_closes_the_budget_and_dissipates_at_every_step_on_every_kernel_variant() {
    let mut regions_seen = [0usize; 5];
    for wing_mass_kg in [None, Some(0.0)] {
        let reference = model(PowerMode::Distributed, wing_mass_kg);
        for variant in KernelVariant::available() {
            let fast = model(PowerMode::Distributed, wing_mass_kg)
                .with_kernel_variant(variant)
                .expect("an available variant");
            for (condition, wingbeat) in cases() {
                let at = format!(
                    "{} kernel, wing mass {wing_mass_kg:?}, {} m/s, {} deg, {wingbeat:?}",
                    variant.name(),
                    condition.speed_mps,
                    condition.climb_deg()
                );
                // The kernel's budget, and the reference loop's, each strip's work and
                // dissipation formed from its own velocities.
                let (evaluation, budget) = fast.evaluate_with_budget(&condition, &wingbeat);
                let trace = reference.trace(&condition, &wingbeat);
                for (what, b) in [("kernel", budget), ("reference", trace.budget)] {
                    assert_relative(
                        &format!("{at}: {what} budget"),
                        b.floor_w(),
                        b.aerodynamic_work_w,
                        1e-9,
                    );
                    assert!(b.profile_power_w >= 0.0, "{at}: {what} profile {b:?}");
                }
                assert_relative(
                    &format!("{at}: kernel against reference work"),
                    budget.aerodynamic_work_w,
                    trace.budget.aerodynamic_work_w,
                    1e-11,
                );
                assert_relative(
                    &format!("{at}: kernel against reference profile"),
                    budget.profile_power_w,
                    trace.budget.profile_power_w,
                    1e-11,
                );
                assert_relative(
                    &format!("{at}: power"),
                    evaluation.power_w,
                    trace.evaluation.power_w,
                    1e-11,
                );
                // Step by step (one wing): P_aero(t) - [V·Fx(t) - F(t)·v_i] is the profile
                // dissipation, at least zero. Massless, the step's power is its aerodynamic part.
                let v_i = evaluation.induced_velocity_mps;
                for row in &trace.rows {
                    assert!(row.profile_power_w >= 0.0, "{at}: step {row:?}");
                    regions_seen[region(row.alpha_three_quarter_span_deg)] += 1;
                    if wing_mass_kg == Some(0.0) {
                        let [f_x, _, f_z] = row.force_n;
                        let flight_and_induced =
                            condition.speed_mps * f_x - (f_x * v_i[0] + f_z * v_i[1]);
                        assert_relative(
                            &format!("{at}: step at phase {}", row.phase),
                            row.power_w - flight_and_induced,
                            row.profile_power_w,
                            1e-9,
                        );
                    }
                }
            }
        }
    }
    // Every region of the polar was crossed (at the 3/4-span strip).
    assert!(
        regions_seen.iter().all(|&n| n > 0),
        "steps by region (table, upper band, lower band, trigonometric, reversed): {regions_seen:?}"
    );
}

#[test]
fn the_point_power_leaves_out_2_94_w_at_the_16_mps_optimum() {
    // The massless global optimum at 16 m/s (docs/model.md section 11), f 3 Hz, Φ 47.89°,
    // Θ 8.98°, γ -6.68°, E 0: the reference figures to ±0.5% (deficit) and 0.1% (the terms).
    let condition = FlightCondition::new(16.0, 0.0);
    let wingbeat = Wingbeat::from_degrees(3.0, 47.89, 8.98, -6.68, 0.0);
    let (point, budget) =
        model(PowerMode::Point, Some(0.0)).evaluate_with_budget(&condition, &wingbeat);
    let close = |what: &str, got: f64, expected: f64, tolerance: f64| {
        assert!(
            (got - expected).abs() <= tolerance * expected,
            "{what}: {got} W, expected {expected} W ± {}%",
            100.0 * tolerance
        );
    };
    close("deficit", budget.energy_deficit_w(), 2.94, 0.005);
    close("profile", budget.profile_power_w, 1.742, 0.001);
    close("flight", budget.flight_power_w, 2.257, 0.001);
    close("induced", budget.induced_power_w, 2.292, 0.001);
    close("point work", budget.aerodynamic_work_w, 3.348, 0.001);
    // Its cost (|P| counted) is below what the air takes: 3.635 W against 6.29 W.
    let short = budget.shortfall_w(point.power_w).expect("below the floor");
    close("shortfall", short, 6.290 - 3.635, 0.002);
    // The distributed power of the same beat pays exactly the floor as its work.
    let (_, distributed) =
        model(PowerMode::Distributed, Some(0.0)).evaluate_with_budget(&condition, &wingbeat);
    close(
        "distributed work",
        distributed.aerodynamic_work_w,
        6.290,
        0.001,
    );
    assert_eq!(
        distributed.profile_power_w.to_bits(),
        budget.profile_power_w.to_bits(),
        "the budget's terms do not depend on the power mode"
    );
}

#[test]
fn the_budget_leaves_the_evaluation_unchanged_to_the_bit() {
    // `evaluate_with_budget` sums one more lane in the kernel; nothing else may move.
    let mut uniform = uniform_sequence(7);
    for power in [PowerMode::Point, PowerMode::Distributed] {
        let model = model(power, None);
        for _ in 0..20 {
            let condition = FlightCondition::new(25.0 * uniform(), 0.0);
            let wingbeat = Wingbeat::from_degrees(
                3.0 + 6.0 * uniform(),
                75.0 * uniform(),
                90.0 * uniform(),
                -90.0 * uniform(),
                uniform(),
            );
            let plain = model.evaluate(&condition, &wingbeat);
            let (with_budget, _) = model.evaluate_with_budget(&condition, &wingbeat);
            for (a, b) in [
                (plain.power_w, with_budget.power_w),
                (plain.mean_force_n[0], with_budget.mean_force_n[0]),
                (plain.mean_force_n[1], with_budget.mean_force_n[1]),
                (plain.min_hand_clearance_m, with_budget.min_hand_clearance_m),
            ] {
                assert_eq!(a.to_bits(), b.to_bits(), "{power:?} at {wingbeat:?}");
            }
        }
    }
}

#[test]
fn an_unknown_budget_has_no_shortfall() {
    assert_eq!(EnergyBudget::unknown().shortfall_w(1.0), None);
}

/// The budget's keys, as every output names them.
const BUDGET_KEYS: [&str; 5] = [
    "flight_power_w",
    "induced_power_w",
    "profile_power_w",
    "aerodynamic_work_w",
    "energy_deficit_w",
];

/// Each budget key of a JSON object as a number (which it must be).
fn budget_of(object: &serde_json::Map<String, serde_json::Value>, at: &str) -> [f64; 5] {
    BUDGET_KEYS.map(|k| {
        object
            .get(k)
            .and_then(|v| v.as_f64())
            .unwrap_or_else(|| panic!("{at}: no number `{k}` in {object:?}"))
    })
}

#[test]
fn eval_and_solve_print_the_budget_under_its_own_names() {
    let beat = [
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
        "--wing-mass",
        "0",
    ];
    let eval = |extra: &[&str]| {
        let mut args = vec!["eval", "--json"];
        args.extend(beat);
        args.extend(extra);
        let out = wingbeat_ok(&args);
        let json: serde_json::Map<String, serde_json::Value> =
            serde_json::from_slice(&out.stdout).unwrap();
        budget_of(&json, "eval --json")
    };
    let [flight, induced, profile, work, deficit] = eval(&[]);
    assert!((deficit - 2.94).abs() < 0.005 * 2.94, "deficit {deficit}");
    assert_eq!(deficit, flight + induced + profile - work);
    let [.., deficit] = eval(&["--power", "distributed"]);
    assert!(deficit.abs() < 1e-9, "distributed deficit {deficit}");
    // The text output names each term.
    let mut args = vec!["eval"];
    args.extend(beat);
    let text = String::from_utf8(wingbeat_ok(&args).stdout).unwrap();
    for term in [
        "flight",
        "induced",
        "profile",
        "aerodynamic work",
        "energy deficit",
    ] {
        assert!(text.contains(term), "no `{term}` in:\n{text}");
    }
    // Every run of `solve --json` carries its budget, the global one included; the text says
    // plainly that the optimum is below the floor.
    let out = wingbeat_ok(&["solve", "--speed", "16", "--levels", "2", "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let runs = json["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 32);
    for run in runs {
        budget_of(run.as_object().unwrap(), "a run of solve --json");
    }
    let global = json["global"].as_object().unwrap();
    let [.., deficit] = budget_of(global, "the global run");
    assert!(deficit > 2.0, "{deficit}");
    let text = String::from_utf8(wingbeat_ok(&["solve", "--speed", "16", "--levels", "2"]).stdout)
        .unwrap();
    assert!(text.contains("below the energy floor"), "{text}");
}

#[test]
fn every_stored_solution_has_its_budget_in_the_views_the_export_and_after_an_upgrade() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = crate::util::write_sweep(
        dir.path(),
        &crate::util::FAST_SWEEP.replace("[model]", "[model]\npower = \"distributed\""),
    );
    let db = dir.path().join("budget.db");
    let db = db.to_str().unwrap();
    wingbeat_ok(&["sweep", "run", sweep.to_str().unwrap(), "--db", db]);
    let stored = |view: &str| {
        query_json(
            db,
            &format!(
                "SELECT solution_id, {} FROM {view} ORDER BY solution_id",
                BUDGET_KEYS.join(", ")
            ),
        )
    };
    let all = stored("solutions_view");
    assert_eq!(all.len(), 64);
    for view in ["global_solutions", "near_global_solutions"] {
        assert!(!stored(view).is_empty(), "{view}");
    }
    for row in &all {
        let [flight, induced, profile, work, deficit] = budget_of(row, "solutions_view");
        assert!(profile > 0.0 && flight > 0.0 && induced > 0.0, "{row:?}");
        assert!(deficit.abs() <= 1e-9 * work, "distributed closes: {row:?}");
    }
    // The export carries the columns.
    let csv = dir.path().join("fast.csv");
    wingbeat_ok(&["export", "fast", "--db", db, "--csv", csv.to_str().unwrap()]);
    let header = std::fs::read_to_string(&csv).unwrap();
    let header = header.lines().next().unwrap();
    for key in BUDGET_KEYS {
        assert!(header.split(',').any(|c| c == key), "{key} in {header}");
    }
    // As a version before the budget left them: `db upgrade` computes the same values again.
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    runtime.block_on(async {
        let options = sqlx::sqlite::SqliteConnectOptions::new().filename(db);
        let pool = sqlx::SqlitePool::connect_with(options).await.unwrap();
        sqlx::query(
            "UPDATE solutions SET flight_power_w = NULL, induced_power_w = NULL, \
             profile_power_w = NULL, aerodynamic_work_w = NULL, energy_deficit_w = NULL",
        )
        .execute(&pool)
        .await
        .unwrap();
        pool.close().await;
    });
    assert!(
        query_json(db, "SELECT flight_power_w FROM solutions_view")[0]["flight_power_w"].is_null()
    );
    let out = wingbeat_ok(&["db", "upgrade", "--db", db]);
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("computed for 64 solutions"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let again = stored("solutions_view");
    for (before, after) in all.iter().zip(&again) {
        let (b, a) = (budget_of(before, "before"), budget_of(after, "after"));
        for (x, y) in b.iter().zip(a) {
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(1.0),
                "{before:?} against {after:?}"
            );
        }
    }
}
