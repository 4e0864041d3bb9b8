//! `wingbeat draw`: the SVG parses, holds the phases and views asked for, and draws the model's
//! own geometry (the tip where `eval --trace` puts it, the span shrinking with `e`).

use crate::util::{TestCommand, query_first, sweep_run};
use std::path::Path;

/// The five variables as `eval` and `draw` take them.
fn kinematics(
    speed: &str,
    climb: &str,
    [frequency, elevation, pronation, stroke_plane, extension]: [&str; 5],
) -> Vec<String> {
    [
        ("--speed", speed),
        ("--climb", climb),
        ("--frequency", frequency),
        ("--elevation-amplitude", elevation),
        ("--pronation-amplitude", pronation),
        ("--stroke-plane", stroke_plane),
        ("--extension-amplitude", extension),
    ]
    .iter()
    .flat_map(|(flag, value)| [flag.to_string(), value.to_string()])
    .collect()
}

/// Runs `wingbeat draw KINEMATICS EXTRA --out DIR/beat.svg` and returns the SVG.
fn draw(dir: &Path, kinematics: &[String], extra: &[&str]) -> String {
    let out = dir.join("beat.svg");
    let mut command = TestCommand::new(&["draw"]);
    for arg in kinematics
        .iter()
        .map(String::as_str)
        .chain(extra.iter().copied())
    {
        command = command.arg(arg);
    }
    command.arg("--out").arg(&out).expect_success();
    std::fs::read_to_string(&out).unwrap()
}

fn parse(svg: &str) -> roxmltree::Document<'_> {
    let document = roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("not XML: {e}"));
    assert_eq!(document.root_element().tag_name().name(), "svg");
    document
}

/// The `g` elements of class `class`.
fn groups<'a>(
    document: &'a roxmltree::Document<'a>,
    class: &'a str,
) -> impl Iterator<Item = roxmltree::Node<'a, 'a>> + 'a {
    document
        .descendants()
        .filter(move |n| n.has_tag_name("g") && n.attribute("class") == Some(class))
}

fn numbers(text: &str) -> Vec<f64> {
    text.split(',').map(|c| c.trim().parse().unwrap()).collect()
}

/// `eval --trace`'s rows, by column name.
fn trace(
    dir: &Path,
    kinematics: &[String],
    steps: usize,
) -> Vec<std::collections::HashMap<String, f64>> {
    let path = dir.join("trace.csv");
    let mut command = TestCommand::new(&["eval"]);
    for arg in kinematics {
        command = command.arg(arg);
    }
    command
        .arg("--time-steps")
        .arg(steps.to_string())
        .arg("--trace")
        .arg(&path)
        .expect_success();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    lines
        .map(|line| header.iter().cloned().zip(numbers(line)).collect())
        .collect()
}

#[test]
fn the_tip_drawn_is_the_traces_tip_in_hover_cruise_and_climb() {
    let dir = tempfile::tempdir().unwrap();
    for (speed, climb, variables) in [
        ("0", "0", ["6.5", "60", "30", "-80", "1"]),
        ("12", "0", ["5", "40", "12", "-10", "0.4"]),
        ("6", "45", ["6", "50", "20", "-30", "0.7"]),
    ] {
        let k = kinematics(speed, climb, variables);
        let svg = draw(dir.path(), &k, &["--phases", "8", "--time-steps", "400"]);
        let document = parse(&svg);
        let rows = trace(dir.path(), &k, 400);
        let phases: Vec<_> = groups(&document, "phase").collect();
        assert_eq!(phases.len(), 8 * 3, "8 phases in each of 3 views");
        for view in ["front", "side", "top"] {
            let in_view: Vec<_> = phases
                .iter()
                .filter(|g| g.attribute("data-view") == Some(view))
                .collect();
            assert_eq!(in_view.len(), 8, "{view}");
            for (k, group) in in_view.iter().enumerate() {
                let phase: f64 = group.attribute("data-phase").unwrap().parse().unwrap();
                assert_eq!(phase, k as f64 / 8.0);
                let row = &rows[50 * k];
                assert!((row["phase"] - phase).abs() < 1e-12);
                let tip = numbers(group.attribute("data-tip-m").unwrap());
                for (axis, drawn) in ["tip_x_m", "tip_y_m", "tip_z_m"].iter().zip(&tip) {
                    assert!(
                        (drawn - row[*axis]).abs() < 1e-9,
                        "{speed} m/s, climb {climb}: phase {phase} {axis} drawn {drawn}, traced {}",
                        row[*axis]
                    );
                }
                let stroke = if phase < 0.5 {
                    "downstroke"
                } else {
                    "upstroke"
                };
                assert_eq!(group.attribute("data-stroke"), Some(stroke));
                let extension: f64 = group.attribute("data-extension").unwrap().parse().unwrap();
                assert!((extension - row["extension"]).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn a_fully_flexed_upstroke_is_drawn_with_no_span_and_views_are_as_asked() {
    let dir = tempfile::tempdir().unwrap();
    let k = kinematics("10", "0", ["4", "45", "10", "-10", "0"]);
    let svg = draw(dir.path(), &k, &["--phases", "4", "--views", "front,top"]);
    let document = parse(&svg);
    let phases: Vec<_> = groups(&document, "phase").collect();
    assert_eq!(phases.len(), 4 * 2);
    assert!(
        phases
            .iter()
            .all(|g| g.attribute("data-view") != Some("side"))
    );
    let span_of = |phase: &str| -> Vec<f64> {
        let group = phases
            .iter()
            .find(|g| g.attribute("data-phase") == Some(phase))
            .unwrap();
        assert!(
            group
                .descendants()
                .filter(|n| n.has_tag_name("line"))
                .count()
                >= 2 * 8,
            "every strip of both wings drawn"
        );
        // A strip's place on the pitch axis (its quarter chord) is `3/4` of the way from its
        // trailing to its leading edge; its distance from the shoulder is `e` times its span.
        let spans: Vec<f64> = group
            .descendants()
            .filter(|n| n.attribute("data-leading-edge-m").is_some())
            .map(|n| {
                let le = numbers(n.attribute("data-leading-edge-m").unwrap());
                let te = numbers(n.attribute("data-trailing-edge-m").unwrap());
                (0..3)
                    .map(|i| (0.75 * le[i] + 0.25 * te[i]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect();
        assert!(!spans.is_empty());
        let span: f64 = group.attribute("data-span-m").unwrap().parse().unwrap();
        [vec![span], spans].concat()
    };
    // Mid-upstroke: e = 0, so the span and every strip's spanwise place are zero.
    for reach in span_of("0.75") {
        assert!(reach.abs() < 1e-12, "{reach}");
    }
    // Mid-downstroke: extended, the outermost strip near the 0.32 m tip.
    let extended = span_of("0.25");
    assert!((extended[0] - 0.32).abs() < 1e-12);
    assert!(extended[1..].iter().any(|&y| y > 0.2), "{extended:?}");
}

#[test]
fn the_animation_is_smil_with_one_frame_per_moment() {
    let dir = tempfile::tempdir().unwrap();
    let k = kinematics("8", "0", ["5", "45", "15", "-20", "0.5"]);
    let svg = draw(dir.path(), &k, &["--animate", "--slow", "20"]);
    let document = parse(&svg);
    let frames: Vec<_> = groups(&document, "frame").collect();
    assert!(!frames.is_empty());
    assert_eq!(
        frames
            .iter()
            .filter(|g| g.attribute("data-view") == Some("front"))
            .count(),
        frames.len() / 2,
        "front and side by default"
    );
    let animations = document
        .descendants()
        .filter(|n| n.has_tag_name("animate") || n.has_tag_name("set"))
        .count();
    assert_eq!(animations, frames.len(), "every frame animated");
    // A beat of 5 Hz slowed 20 times lasts 4 s.
    assert!(
        document
            .descendants()
            .filter(|n| n.has_tag_name("animate"))
            .all(|n| n.attribute("dur") == Some("4.0000s")
                && n.attribute("repeatCount") == Some("indefinite"))
    );
}

#[test]
fn bad_draw_flags_are_refused_naming_the_flag() {
    let k = kinematics("8", "0", ["5", "45", "15", "-20", "0.5"]);
    let refused = |extra: &[&str], needles: &[&str]| {
        let mut command = TestCommand::new(&["draw", "--out", "/dev/null"]);
        for arg in k.iter().map(String::as_str).chain(extra.iter().copied()) {
            command = command.arg(arg);
        }
        command.expect_failure(2, needles);
    };
    refused(&["--phases", "0"], &["--phases", "1 to 64"]);
    refused(&["--phases", "65"], &["--phases", "1 to 64"]);
    refused(
        &["--views", "side,bogus"],
        &["--views", "bogus", "front, side, top"],
    );
    refused(&["--animate", "--slow", "0"], &["--slow", "1 to 10000"]);
    // The kinematics are checked as eval checks them.
    let mut bad = k.clone();
    bad[13] = "1.5".to_string();
    let mut command = TestCommand::new(&["draw", "--out", "/dev/null"]);
    for arg in &bad {
        command = command.arg(arg);
    }
    command.expect_failure(2, &["--extension-amplitude", "0 to 1"]);
    TestCommand::new(&["draw", "--speed", "8", "--frequency", "5"])
        .expect_failure(2, &["--elevation-amplitude is required"]);
    TestCommand::new(&["draw", "--sweep", "cruise"]).expect_failure(2, &["--speed"]);
}

#[test]
fn a_stored_global_solution_is_drawn_from_its_sweeps_model() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = dir.path().join("tiny.toml");
    std::fs::write(
        &sweep,
        "name = \"tiny\"\n[grid]\nspeed_mps = [9]\nclimb_deg = 0\n[problem]\nlevels = 2\n[model]\ntime_steps = 200\nstrips = 12\n",
    )
    .unwrap();
    let db = dir.path().join("tiny.db");
    sweep_run(&sweep, &db);
    let out = dir.path().join("global.svg");
    TestCommand::new(&["draw", "--sweep", "tiny", "--speed", "9", "--phases", "2"])
        .db(&db)
        .arg("--out")
        .arg(&out)
        .expect_success();
    let svg = std::fs::read_to_string(&out).unwrap();
    let document = parse(&svg);
    let phase = groups(&document, "phase").next().unwrap();
    // The sweep's 12 strips, both wings.
    assert_eq!(
        phase
            .descendants()
            .filter(|n| n.attribute("data-strip").is_some())
            .count(),
        2 * 12
    );
    assert!(svg.contains("global solution of `tiny`"));
    // The same picture by the solution's id.
    let id = query_first(
        &db,
        "SELECT solution_id FROM global_solutions WHERE sweep = 'tiny'",
    );
    let by_id = dir.path().join("by-id.svg");
    TestCommand::new(&["draw", "--solution", &id, "--phases", "2"])
        .db(&db)
        .arg("--out")
        .arg(&by_id)
        .expect_success();
    let by_id = std::fs::read_to_string(&by_id).unwrap();
    let tips = |svg: &str| -> Vec<String> {
        let document = parse(svg);
        groups(&document, "phase")
            .map(|g| g.attribute("data-tip-m").unwrap().to_string())
            .collect()
    };
    assert_eq!(tips(&svg), tips(&by_id));
    TestCommand::new(&["draw", "--sweep", "tiny", "--speed", "10"])
        .db(&db)
        .expect_failure(2, &["--speed", "9 m/s"]);
}
