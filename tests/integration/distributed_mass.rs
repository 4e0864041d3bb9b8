//! A wing with distributed mass (docs/model.md section 7): the strips' masses move on the span
//! axis, so the inertial power is the point mass's with the wing's moment of inertia; all the
//! mass at one strip at `r_m·e` is the paper's point mass; the shipped pigeon distribution has
//! van den Berg & Rayner's centre of mass and radius of gyration; a wing that folds at its
//! elbow keeps its arm's inertia at every extension, its inertial power that of its own masses
//! summed one by one; the measured pigeon wing has its parts' moments; bad tables are refused.

use std::path::Path;
use wingbeat::input::{load_bird, parse_bird};
use wingbeat::physics::bird::MassDistribution;
use wingbeat::physics::{
    Bird, FlightCondition, Gradient5, Model, ModelSettings, Polar, PowerMode, Wingbeat,
};

fn repo(path: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn model(bird: Bird, power: PowerMode, wing_mass_kg: Option<f64>) -> Model {
    let settings = ModelSettings {
        power,
        wing_mass_override_kg: wing_mass_kg,
        ..Default::default()
    };
    Model::new(bird, Polar::default_naca6409(), settings)
}

/// Power, its aerodynamic part and the gradient of power at a few conditions and wingbeats.
fn samples(model: &Model) -> Vec<(f64, f64, [f64; 5])> {
    [
        (0.0, [8.0, 60.0, 40.0, -80.0, 1.0]),
        (6.0, [9.0, 75.0, 35.0, -45.0, 0.56]),
        (15.0, [3.0, 47.0, 9.0, -8.0, 0.02]),
    ]
    .iter()
    .map(|(speed, x)| {
        let condition = FlightCondition::new(*speed, 0.0);
        let beat = Wingbeat::from_degrees(x[0], x[1], x[2], x[3], x[4]);
        let ev = model.evaluate(&condition, &beat);
        let dual = model.evaluate(&condition, &Wingbeat::<Gradient5>::seeded(beat.to_array()));
        (ev.power_w, ev.aerodynamic_power_w, dual.power_w.eps)
    })
    .collect()
}

fn close(a: f64, b: f64, relative: f64) -> bool {
    (a - b).abs() <= relative * a.abs().max(b.abs()).max(1e-3)
}

#[test]
fn all_the_mass_at_one_strip_at_r_m_is_the_point_mass_to_1e_9() {
    let pigeon = Bird::pigeon();
    let at = pigeon.wing_mass_span_m / pigeon.wing_length_m;
    // A spike 2e-5 of the span wide: its radius of gyration is r_m·(1 + 1e-10).
    let half_width = 1e-5;
    let spiked = Bird {
        wing_mass_distribution: Some(MassDistribution {
            span_fraction: vec![0.0, at - half_width, at, at + half_width, 1.0],
            density: vec![0.0, 0.0, 1.0, 0.0, 0.0],
            fold_span_fraction: 0.0,
        }),
        ..pigeon.clone()
    };
    spiked.validate().unwrap();
    for power in [PowerMode::Point, PowerMode::Distributed] {
        let point = samples(&model(pigeon.clone(), power, None));
        let spread = samples(&model(spiked.clone(), power, None));
        for ((p, a, g), (q, b, h)) in point.iter().zip(&spread) {
            assert!(close(*p, *q, 1e-9), "{power:?}: {p} against {q}");
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "the aerodynamic part is untouched"
            );
            for i in 0..5 {
                assert!(close(g[i], h[i], 1e-9), "{power:?} gradient {i}");
            }
        }
    }
}

#[test]
fn a_distribution_is_the_point_mass_that_has_its_moment_of_inertia() {
    // A uniform wing: radius of gyration R/sqrt(3), so the point at r_m carries
    // m_w·(R/sqrt(3)/r_m)² = 3.64 m_w (the same bits as that point mass, gradient too).
    let pigeon = Bird::pigeon();
    let uniform = Bird {
        wing_mass_distribution: Some(MassDistribution {
            span_fraction: vec![0.0, 1.0],
            density: vec![1.0, 1.0],
            fold_span_fraction: 0.0,
        }),
        ..pigeon.clone()
    };
    let (centre, gyration) = uniform
        .wing_mass_distribution
        .as_ref()
        .unwrap()
        .centre_and_gyration();
    assert!((centre - 0.5).abs() < 1e-15 && (gyration - (1.0f64 / 3.0).sqrt()).abs() < 1e-15);
    let factor = (pigeon.wing_length_m * gyration / pigeon.wing_mass_span_m).powi(2);
    assert!((factor - 3.6352).abs() < 1e-3, "{factor}");
    for power in [PowerMode::Point, PowerMode::Distributed] {
        let spread = samples(&model(uniform.clone(), power, None));
        let heavier = samples(&model(
            pigeon.clone(),
            power,
            Some(pigeon.wing_mass_kg * factor),
        ));
        for ((p, a, g), (q, b, h)) in spread.iter().zip(&heavier) {
            assert!(close(*p, *q, 1e-14) && a == b, "{power:?}: {p} against {q}");
            for i in 0..5 {
                assert!(close(g[i], h[i], 1e-14), "{power:?} gradient {i}");
            }
        }
        // And it costs more than the paper's point mass wherever the wing accelerates.
        let paper = samples(&model(pigeon.clone(), power, None));
        assert!(spread[1].0 > paper[1].0 + 1.0, "{power:?} at 6 m/s");
    }
}

#[test]
fn the_shipped_pigeon_distribution_has_van_den_berg_and_rayners_moments() {
    let bird = load_bird(&repo("birds/pigeon-distributed-mass.toml")).unwrap();
    let distribution = bird.wing_mass_distribution.as_ref().unwrap();
    let (centre, gyration) = distribution.centre_and_gyration();
    // Table 3 of van den Berg & Rayner (1995) at R = 0.32 m.
    let length = bird.wing_length_m;
    let (centre_m, gyration_m) = (0.287 * length.powf(1.140), 0.339 * length.powf(1.099));
    assert!(
        (centre * length - centre_m).abs() < 1e-4,
        "{}",
        centre * length
    );
    assert!(
        (gyration * length - gyration_m).abs() < 1e-4,
        "{}",
        gyration * length
    );
    // The paper's r_m is that radius of gyration: its point mass has the same inertia.
    assert!((bird.wing_mass_span_m - gyration_m).abs() < 1e-4);
    let shipped = samples(&model(bird.clone(), PowerMode::Point, None));
    let paper = samples(&model(Bird::pigeon(), PowerMode::Point, None));
    for ((p, ..), (q, ..)) in shipped.iter().zip(&paper) {
        assert!(close(*p, *q, 1e-4), "{p} against {q}");
    }
    // Read as the centre of mass instead, r_m would give the wing 1.53 times the inertia.
    let as_centre = (gyration_m / centre_m).powi(2);
    assert!((as_centre - 1.532).abs() < 1e-3, "{as_centre}");
    // Everything else is the built-in pigeon's.
    assert_eq!(
        Bird {
            wing_mass_distribution: None,
            name: Bird::pigeon().name,
            ..bird
        },
        Bird::pigeon()
    );
}

#[test]
fn bad_distributions_are_refused_with_the_file_and_the_key() {
    let pigeon = std::fs::read_to_string(repo("birds/pigeon.toml")).unwrap();
    let refused = |table: &str, needles: &[&str]| {
        let text = format!("{pigeon}\n[wing_mass_distribution]\n{table}\n");
        let message = parse_bird(&text, "bad.toml").expect_err(table).to_string();
        for needle in needles {
            assert!(message.contains(needle), "`{needle}` not in: {message}");
        }
    };
    refused(
        "span_fraction = [0, 1]\ndensity = [1, 0, 0]",
        &["bad.toml", "wing_mass_distribution.density", "must match"],
    );
    refused(
        "span_fraction = [0, 0.5, 1]\ndensity = [1, -1, 0]",
        &["wing_mass_distribution.density", "at least 0"],
    );
    refused(
        "span_fraction = [0, 0.5]\ndensity = [1, 1]",
        &["wing_mass_distribution.span_fraction", "from 0 to 1"],
    );
    refused(
        "span_fraction = [0, 1]\ndensity = [0, 0]",
        &["wing_mass_distribution.density", "some mass"],
    );
    let at_root = pigeon.replace("wing_mass_span_m = 0.0969", "wing_mass_span_m = 0");
    let message = parse_bird(
        &format!("{at_root}\n[wing_mass_distribution]\nspan_fraction = [0, 1]\ndensity = [1, 1]\n"),
        "root.toml",
    )
    .expect_err("r_m = 0 with a distribution")
    .to_string();
    assert!(
        message.contains("wing_mass_span_m") && message.contains("above 0"),
        "{message}"
    );
}

/// The inertial power at each step of a beat, W (one wing, as a trace has it): the distributed power's trace
/// with the wing's mass less the same beat's without it (the aerodynamic part does not depend
/// on the mass), with each step's phase as a time fraction.
fn inertial_trace(bird: &Bird, speed_mps: f64, x: [f64; 5]) -> Vec<(f64, f64)> {
    let condition = FlightCondition::new(speed_mps, 0.0);
    let beat = Wingbeat::from_degrees(x[0], x[1], x[2], x[3], x[4]);
    let with = model(bird.clone(), PowerMode::Distributed, None).trace(&condition, &beat);
    let without = model(bird.clone(), PowerMode::Distributed, Some(0.0)).trace(&condition, &beat);
    with.rows
        .iter()
        .zip(&without.rows)
        .map(|(a, b)| (a.phase, a.power_w - b.power_w))
        .collect()
}

/// The same inertial power from the wing's masses one by one, independently of the model: the
/// distribution cut into `pieces` point masses on the span axis, each at its own radius
/// (`eta·R` inboard of the fold, `(a + (eta - a)·e)·R` outboard), the kinetic energy
/// `½·Σ m·(y'² + y²·phi'²)` of the paper's kinematics and its rate by a central difference in
/// time. One wing, as the trace's powers.
fn inertial_by_masses(bird: &Bird, x: [f64; 5], phase: f64, pieces: usize) -> f64 {
    use std::f64::consts::PI;
    let distribution = bird.wing_mass_distribution.as_ref().unwrap();
    let density = |eta: f64| {
        let xs = &distribution.span_fraction;
        let k = xs.windows(2).position(|w| eta <= w[1]).unwrap();
        let (x0, x1) = (xs[k], xs[k + 1]);
        let (d0, d1) = (distribution.density[k], distribution.density[k + 1]);
        d0 + (d1 - d0) * (eta - x0) / (x1 - x0)
    };
    let etas: Vec<f64> = (0..pieces)
        .map(|i| (i as f64 + 0.5) / pieces as f64)
        .collect();
    let total: f64 = etas.iter().map(|&eta| density(eta)).sum();
    let masses: Vec<f64> = etas
        .iter()
        .map(|&eta| bird.wing_mass_kg * density(eta) / total)
        .collect();
    let (f, amplitude, extension) = (x[0], x[1].to_radians(), x[4]);
    let fold = distribution.fold_span_fraction;
    let length = bird.wing_length_m;
    let kinetic = |t: f64| {
        let p = 2.0 * PI * f * t;
        let phi_dot = -amplitude * 2.0 * PI * f * p.sin();
        let e = (1.0 + extension) / 2.0 + (1.0 - extension) / 2.0 * p.sin();
        let e_dot = (1.0 - extension) / 2.0 * 2.0 * PI * f * p.cos();
        etas.iter()
            .zip(&masses)
            .map(|(&eta, &m)| {
                let (y, y_dot) = if eta <= fold {
                    (eta * length, 0.0)
                } else {
                    (
                        (fold + (eta - fold) * e) * length,
                        (eta - fold) * e_dot * length,
                    )
                };
                0.5 * m * (y_dot * y_dot + y * y * phi_dot * phi_dot)
            })
            .sum::<f64>()
    };
    let (t, h) = (phase / f, 1e-6 / f);
    (kinetic(t + h) - kinetic(t - h)) / (2.0 * h)
}

#[test]
fn a_wing_that_folds_at_its_elbow_has_the_inertial_power_of_its_masses_one_by_one() {
    let measured = load_bird(&repo("birds/pigeon-measured-wing.toml")).unwrap();
    let folding_at = |fold: f64| Bird {
        wing_mass_distribution: measured
            .wing_mass_distribution
            .clone()
            .map(|d| MassDistribution {
                fold_span_fraction: fold,
                ..d
            }),
        ..measured.clone()
    };
    let (unfolding, shoulder) = (folding_at(1.0), folding_at(0.0));
    for bird in [&measured, &unfolding, &shoulder] {
        for (speed, x) in [
            (0.0, [8.0, 60.0, 40.0, -80.0, 0.0]),
            (6.0, [9.0, 75.0, 35.0, -45.0, 0.56]),
            (15.0, [3.0, 47.0, 9.0, -8.0, 1.0]),
        ] {
            let trace = inertial_trace(bird, speed, x);
            let peak = trace.iter().fold(0.0f64, |m, (_, p)| m.max(p.abs()));
            for &(phase, power) in trace.iter().step_by(7) {
                let reference = inertial_by_masses(bird, x, phase, 20_000);
                assert!(
                    (power - reference).abs() <= 1e-4 * peak,
                    "{} at {x:?}, phase {phase}: {power} W against {reference} W",
                    bird.name
                );
            }
        }
    }
}

#[test]
fn a_segment_that_does_not_fold_keeps_its_inertia_at_e_0() {
    // All the mass inboard of the fold: the wing's inertia is its moment about the shoulder
    // at every extension, so the inertial power is I·phi'·phi'' whether the upstroke extends
    // the wing (E = 1) or folds it away (E = 0), where folding about the shoulder leaves the
    // upstroke none.
    let pigeon = Bird::pigeon();
    let uniform_arm = |fold: f64| Bird {
        wing_mass_distribution: Some(MassDistribution {
            span_fraction: vec![0.0, 1.0],
            density: vec![1.0, 1.0],
            fold_span_fraction: fold,
        }),
        ..pigeon.clone()
    };
    let inertia = pigeon.wing_mass_kg * pigeon.wing_length_m.powi(2) / 3.0;
    let x_of = |extension: f64| [6.0, 60.0, 20.0, -30.0, extension];
    let stiff = uniform_arm(1.0);
    let extended = inertial_trace(&stiff, 10.0, x_of(1.0));
    let folded = inertial_trace(&stiff, 10.0, x_of(0.0));
    let mut upstroke_at_shoulder_fold = 0.0f64;
    let at_shoulder = inertial_trace(&uniform_arm(0.0), 10.0, x_of(0.0));
    for ((a, b), c) in extended.iter().zip(&folded).zip(&at_shoulder) {
        let p = 2.0 * std::f64::consts::PI * a.0;
        let (amplitude, w) = (60f64.to_radians(), 2.0 * std::f64::consts::PI * 6.0);
        let (phi_dot, phi_ddot) = (-amplitude * w * p.sin(), -amplitude * w * w * p.cos());
        let expected = inertia * phi_dot * phi_ddot;
        assert!(
            (a.1 - expected).abs() <= 1e-9 * expected.abs().max(1.0),
            "{a:?}"
        );
        assert!(
            (b.1 - expected).abs() <= 1e-9 * expected.abs().max(1.0),
            "{b:?}"
        );
        // Mid-upstroke (phase 3/4), e = E = 0: folded about the shoulder, no inertia is left.
        if (a.0 - 0.75).abs() < 1e-12 {
            upstroke_at_shoulder_fold = c.1;
        }
    }
    assert!(
        upstroke_at_shoulder_fold.abs() < 1e-12,
        "{upstroke_at_shoulder_fold}"
    );
}

#[test]
fn the_measured_pigeon_wing_has_its_parts_moments_and_its_fast_gradients_are_exact() {
    let bird = load_bird(&repo("birds/pigeon-measured-wing.toml")).unwrap();
    let distribution = bird.wing_mass_distribution.as_ref().unwrap();
    // The parts of AvInertia's specimen 20_0300 as the file's comment spreads them: 24.40 g,
    // the centre of mass at 0.270 R, the radius of gyration 0.336 R, 36% on the arm.
    let [mass, ..] = distribution.moments();
    let [arm, ..] = distribution.moments_between(0.0, distribution.fold_span_fraction);
    let (centre, gyration) = distribution.centre_and_gyration();
    assert!((mass - 24.40).abs() < 0.01, "{mass}");
    assert!((centre - 0.270).abs() < 5e-4, "{centre}");
    assert!((gyration - 0.336).abs() < 5e-4, "{gyration}");
    assert!((arm / mass - 0.364).abs() < 1e-3, "{}", arm / mass);
    // The fold's moments sum to the wing's moment of inertia at full extension.
    let inertia = distribution.folded_inertia(bird.wing_mass_kg, bird.wing_length_m);
    let whole = bird.wing_mass_kg * (gyration * bird.wing_length_m).powi(2);
    let at_one = inertia.fixed_kgm2 + 2.0 * inertia.cross_kgm2 + inertia.folding_kgm2;
    assert!(
        (at_one - whole).abs() < 1e-12 * whole,
        "{at_one} against {whole}"
    );
    // The fast gradient passes (five and eight directions) against the all-dual reference.
    for power in [PowerMode::Point, PowerMode::Distributed] {
        let fast = model(bird.clone(), power, None);
        let reference = fast.clone().with_reference_strip_loop();
        for (speed, x) in [
            (0.0, [8.0, 60.0, 40.0, -80.0, 0.1, 5.0, -3.0, 0.45]),
            (10.0, [6.0, 55.0, 20.0, -30.0, 0.4, 0.0, 0.0, 0.5]),
        ] {
            let condition = FlightCondition::new(speed, 0.0);
            let five: [f64; 5] = x[..5].try_into().unwrap();
            for (a, b) in [(
                fast.evaluate(&condition, &Wingbeat::<Gradient5>::seeded(five))
                    .power_w,
                reference
                    .evaluate(&condition, &Wingbeat::<Gradient5>::seeded(five))
                    .power_w,
            )] {
                assert!((a.re - b.re).abs() <= 1e-10 * b.re.abs(), "{power:?} {x:?}");
                for (p, q) in a.eps.iter().zip(&b.eps) {
                    assert!((p - q).abs() <= 1e-9 * q.abs().max(1.0), "{p} vs {q}");
                }
            }
            let a = fast
                .evaluate(
                    &condition,
                    &Wingbeat::<wingbeat::physics::Gradient8>::seeded_all(x),
                )
                .power_w;
            let b = reference
                .evaluate(
                    &condition,
                    &Wingbeat::<wingbeat::physics::Gradient8>::seeded_all(x),
                )
                .power_w;
            assert!((a.re - b.re).abs() <= 1e-10 * b.re.abs(), "{power:?} {x:?}");
            for (p, q) in a.eps.iter().zip(&b.eps) {
                assert!(
                    (p - q).abs() <= 1e-9 * q.abs().max(1.0),
                    "eight: {p} vs {q}"
                );
            }
        }
    }
}

/// The shipped measured wing (one AvInertia specimen, spread along the span by the file's
/// chosen rules) held against the wing inertias measured on two other pigeons
/// (data/pigeon-wing-inertia.csv): those agree with each other, and the shipped spread's
/// radius of gyration is a quarter above theirs (docs/model.md section 7 says why it stays).
#[test]
fn the_measured_wing_is_held_against_other_specimens_inertia() {
    let text = std::fs::read_to_string(repo("data/pigeon-wing-inertia.csv")).unwrap();
    let rows = text.lines().filter(|l| !l.starts_with('#')).skip(1);
    let specimens: Vec<(f64, Option<f64>)> = rows
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            let number = |i: usize| f[i].parse::<f64>().ok();
            let (mass, length, inertia) =
                (number(3).unwrap(), number(4).unwrap(), number(5).unwrap());
            (
                (inertia / mass).sqrt() / length,
                number(6).map(|c| c / length),
            )
        })
        .collect();
    assert_eq!(specimens.len(), 2);
    // van den Berg & Rayner's wing: gyration 0.2715 R, centre of mass 0.220 R; Pennycuick's:
    // 0.2672 R. The two agree to 2%.
    let gyrations: Vec<f64> = specimens.iter().map(|s| s.0).collect();
    assert!((gyrations[0] - 0.2715).abs() < 5e-4, "{gyrations:?}");
    assert!((gyrations[1] - 0.2672).abs() < 5e-4, "{gyrations:?}");
    assert!((specimens[0].1.unwrap() - 0.2198).abs() < 5e-4);
    let measured = gyrations.iter().sum::<f64>() / gyrations.len() as f64;
    let bird = load_bird(&repo("birds/pigeon-measured-wing.toml")).unwrap();
    let (centre, gyration) = bird
        .wing_mass_distribution
        .as_ref()
        .unwrap()
        .centre_and_gyration();
    // The shipped spread: 1.25 times their radius of gyration (1.55 times the moment of
    // inertia), its centre of mass 1.23 times van den Berg & Rayner's.
    assert!(
        (gyration / measured - 1.247).abs() < 0.005,
        "{}",
        gyration / measured
    );
    assert!((centre / specimens[0].1.unwrap() - 1.229).abs() < 0.005);
}
