//! Physical and numerical invariants of the wingbeat model (docs/model.md sections 2, 4, 5, 9).

use crate::util::uniform_sequence;
use wingbeat::physics::partials;
use wingbeat::physics::{
    Bird, FlightCondition, Gradient5, Model, ModelSettings, Polar, ReferenceGradient5, Wingbeat,
};

fn pigeon_with(time_steps: usize, strips: usize) -> Model {
    Model::new(
        Bird::pigeon(),
        Polar::default_naca6409(),
        ModelSettings {
            time_steps,
            strips,
            ..Default::default()
        },
    )
}

/// A symmetric section (cl odd, cd even in alpha) for the symmetry test: the default polar is
/// cambered, so a wing flying trailing edge first on the upstroke is not the mirror image of the
/// downstroke and a small axial force remains (about -0.02 N at 8 Hz, 75 deg, 47 deg).
fn symmetric_polar() -> Polar {
    let mut csv = String::from("reynolds,alpha_deg,cl,cd\n");
    for re in [1e5, 2e5] {
        for a in -18..=18 {
            let r = f64::from(a).to_radians();
            csv += &format!(
                "{re},{a},{},{}\n",
                5.5 * r - 2.0 * r * r * r,
                0.02 + 1.1 * r * r
            );
        }
    }
    Polar::from_csv_str(&csv).unwrap()
}

#[test]
fn hover_with_horizontal_stroke_plane_has_no_mean_axial_force() {
    // With no pitching (Theta = 0) and a symmetric section, the upstroke is the mirror image of
    // the downstroke in the stroke plane, so the axial force cancels exactly.
    let model = Model::new(Bird::pigeon(), symmetric_polar(), ModelSettings::default());
    let hover = FlightCondition::new(0.0, 0.0);
    for (frequency, phi) in [(8.0, 60.0), (6.5, 75.0)] {
        let ev = model.evaluate(
            &hover,
            &Wingbeat::from_degrees(frequency, phi, 0.0, -90.0, 1.0),
        );
        assert!(
            ev.mean_force_n[1] > 0.2,
            "some weight support is made: {}",
            ev.mean_force_n[1]
        );
        assert!(
            ev.mean_force_n[0].abs() < 1e-12 * ev.mean_force_n[1],
            "x force {} should vanish by symmetry",
            ev.mean_force_n[0]
        );
    }
    // The default cambered polar breaks the symmetry: the test above can fail.
    let cambered =
        Model::pigeon().evaluate(&hover, &Wingbeat::from_degrees(8.0, 60.0, 0.0, -90.0, 1.0));
    assert!(cambered.mean_force_n[0].abs() > 1e-3);
}

#[test]
fn hover_induced_velocity_is_momentum_theory() {
    let model = Model::pigeon();
    let ev = model.evaluate(
        &FlightCondition::new(0.0, 0.0),
        &Wingbeat::from_degrees(8.0, 70.0, 30.0, -80.0, 0.6),
    );
    let force = model.bird().weight_n();
    let expected = (force / (2.0 * 1.225 * ev.disc_area_m2)).sqrt();
    assert!((ev.induced_velocity_mps[1] + expected).abs() < 1e-12 * expected);
    assert_eq!(ev.induced_velocity_mps[0], 0.0);
    assert!((ev.disc_area_m2 - 2.0 * 70f64.to_radians() * 0.32 * 0.32).abs() < 1e-15);
}

#[test]
fn doubling_time_steps_or_strips_changes_cruise_power_by_under_0_7_percent() {
    // The 13.6 m/s case of the evaluation vectors (the paper's stiff-wing mode).
    let condition = FlightCondition::new(13.6, 0.0);
    let wb = Wingbeat::from_degrees(5.1, 36.0, 20.0, -10.0, 1.0);
    let base = pigeon_with(400, 32).evaluate(&condition, &wb);
    for (n, j) in [(800, 32), (400, 64), (800, 64)] {
        let fine = pigeon_with(n, j).evaluate(&condition, &wb);
        let change = (fine.power_w / base.power_w - 1.0).abs();
        assert!(
            change < 0.007,
            "N={n}, J={j}: power changes by {:.3}%",
            100.0 * change
        );
        let force_change = (fine.mean_force_n[1] / base.mean_force_n[1] - 1.0).abs();
        assert!(
            force_change < 0.007,
            "N={n}, J={j}: force changes by {:.3}%",
            100.0 * force_change
        );
    }
    // And the change shrinks under refinement (convergence, not a fixed offset): measured
    // 7.6656 W (400, 32), 7.6594 W (800, 64), 7.6592 W (1600, 128).
    let doubled = pigeon_with(800, 64).evaluate(&condition, &wb);
    let quadrupled = pigeon_with(1600, 128).evaluate(&condition, &wb);
    let first_step = (doubled.power_w - base.power_w).abs();
    let second_step = (quadrupled.power_w - doubled.power_w).abs();
    assert!(
        second_step < 0.5 * first_step,
        "{first_step} then {second_step}"
    );
}

#[test]
fn polar_passes_through_table_points() {
    let polar = Polar::default_naca6409();
    let text = wingbeat::physics::polar::DEFAULT_POLAR_CSV;
    let mut checked = 0;
    for line in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("reynolds"))
    {
        let v: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        let (cl, cd) = polar.coefficients(v[1].to_radians(), v[0]);
        assert!(
            (cl - v[2]).abs() < 1e-12 && (cd - v[3]).abs() < 1e-12,
            "{line}: {cl} {cd}"
        );
        checked += 1;
    }
    assert_eq!(checked, 99);
    // Halfway in Reynolds number is the mean of the two tables.
    let a = 5f64.to_radians();
    let (l1, _) = polar.coefficients(a, 1e5);
    let (l2, _) = polar.coefficients(a, 1.5e5);
    let (lm, _) = polar.coefficients(a, 1.25e5);
    assert!((lm - 0.5 * (l1 + l2)).abs() < 1e-12);
    // Reynolds numbers outside the table are clamped.
    assert_eq!(polar.coefficients(a, 1e3), polar.coefficients(a, 1e5));
}

#[test]
fn polar_is_continuous_across_table_ends_and_blend_bands() {
    let polar = Polar::default_naca6409();
    let eps = 1e-9;
    for edge_deg in [14.0, 18.0, -18.0, -22.0] {
        let a = f64::to_radians(edge_deg);
        for re in [1e5, 1.7e5] {
            let below = polar.coefficients(a - eps, re);
            let above = polar.coefficients(a + eps, re);
            assert!(
                (below.0 - above.0).abs() < 1e-7,
                "cl jumps at {edge_deg} deg"
            );
            assert!(
                (below.1 - above.1).abs() < 1e-7,
                "cd jumps at {edge_deg} deg"
            );
        }
    }
    // Beyond the bands only the trigonometric model acts, and it has period 180 degrees.
    for deg in [25.0, 60.0, 100.0, -40.0, -150.0] {
        let a = f64::to_radians(deg);
        let (cl, cd) = polar.coefficients(a, 1.5e5);
        let (tl, td) = Polar::trig_model(a);
        assert!((cl - tl).abs() < 1e-14 && (cd - td).abs() < 1e-14);
        let shifted = Polar::trig_model(a + std::f64::consts::PI);
        assert!((shifted.0 - tl).abs() < 1e-12 && (shifted.1 - td).abs() < 1e-12);
        assert!((cl - 1.64 * (2.0 * a).sin()).abs() < 1e-14);
        assert!((cd - (1.135 - 1.05 * (2.0 * a).cos())).abs() < 1e-14);
    }
}

#[test]
fn dual_gradients_match_central_differences() {
    for model in [
        Model::pigeon(),
        Model::new(
            Bird::pigeon(),
            Polar::default_naca6409(),
            ModelSettings {
                high_angle: pigeon_wing_high_angle(),
                ..Default::default()
            },
        ),
        Model::new(
            Bird::pigeon(),
            Polar::default_naca6409(),
            ModelSettings {
                wake: wingbeat::physics::WakeMode::TimeResolved,
                ..Default::default()
            },
        ),
        Model::new(
            Bird::pigeon(),
            Polar::default_naca6409(),
            ModelSettings {
                wake: wingbeat::physics::WakeMode::LiftingLine,
                ..Default::default()
            },
        ),
        Model::new(
            Bird::pigeon(),
            Polar::default_naca6409(),
            ModelSettings {
                wake: wingbeat::physics::WakeMode::Periodic,
                induced: wingbeat::physics::InducedMode::Iterated,
                ..Default::default()
            },
        ),
    ] {
        dual_gradients_match_central_differences_of(&model);
    }
}

fn dual_gradients_match_central_differences_of(model: &Model) {
    // Pseudo-random interior points (a fixed linear congruential sequence, so the test is
    // repeatable) at pseudo-random conditions, plus hover.
    let mut uniform = uniform_sequence(0x9e37_79b9_7f4a_7c15);
    let mut points = Vec::new();
    for k in 0..8 {
        let speed = if k == 0 { 0.0 } else { 20.0 * uniform() };
        let climb = if k < 4 {
            0.0
        } else {
            -60.0 + 120.0 * uniform()
        };
        let x = [
            3.5 + 5.0 * uniform(),
            (10.0 + 60.0 * uniform()).to_radians(),
            (5.0 + 70.0 * uniform()).to_radians(),
            (-85.0 + 80.0 * uniform()).to_radians(),
            0.1 + 0.8 * uniform(),
        ];
        points.push((FlightCondition::new(speed, climb), x));
    }
    for (condition, x) in points {
        let dual = Wingbeat::<Gradient5>::seeded(x);
        let ev = model.evaluate(&condition, &dual);
        let exact = [
            partials(&ev.power_w),
            partials(&ev.mean_force_n[0]),
            partials(&ev.mean_force_n[1]),
        ];
        crate::util::assert_matches_central_differences(
            x,
            &exact,
            ev.power_w.re,
            |y| {
                let e = model.evaluate(&condition, &Wingbeat::from_array(y));
                [e.power_w, e.mean_force_n[0], e.mean_force_n[1]]
            },
            &format!("{x:?}"),
        );
    }
}

#[test]
fn fast_strip_kernel_matches_the_all_dual_reference_to_1e_10() {
    // The fast path sums hand-derived strip partials in f64; the reference carries the dual
    // numbers through every strip operation. Both are exact, so they agree to rounding, in
    // every mode that uses the fast path (circumduction splits the wing into two segments).
    let mut uniform = uniform_sequence(0x2545_f491_4f6c_dd1d);
    for settings in fast_path_modes() {
        let fast = Model::new(Bird::pigeon(), Polar::default_naca6409(), settings.clone());
        let reference = fast.clone().with_reference_strip_loop();
        for k in 0..12 {
            let condition = FlightCondition::new(30.0 * uniform(), if k < 6 { 0.0 } else { 40.0 });
            let x = random_wingbeat(&mut uniform);
            let a = fast.evaluate(&condition, &Wingbeat::<Gradient5>::seeded(x));
            let b = reference.evaluate(&condition, &Wingbeat::<ReferenceGradient5>::seeded(x));
            let pairs = [
                (a.power_w, b.power_w),
                (a.mean_force_n[0], b.mean_force_n[0]),
                (a.mean_force_n[1], b.mean_force_n[1]),
                (a.aerodynamic_power_w, b.aerodynamic_power_w),
                (a.min_hand_clearance_m, b.min_hand_clearance_m),
            ];
            for (q, (p, r)) in pairs.iter().enumerate() {
                let scale = r.re.abs().max(1.0);
                assert!(
                    (p.re - r.re).abs() <= 1e-12 * scale,
                    "value {q} at {x:?} {condition:?} ({settings:?}): {} against {} ({} {})",
                    p.re,
                    a.induced_iterations,
                    b.induced_iterations,
                    r.re
                );
                let (dp, dr) = (partials(p), partials(r));
                let gradient_scale = dr.iter().fold(scale, |m, d| m.max(d.abs()));
                for i in 0..5 {
                    assert!(
                        (dp[i] - dr[i]).abs() <= 1e-10 * gradient_scale,
                        "quantity {q}, variable {i} at {x:?}: fast {} vs reference {}",
                        dp[i],
                        dr[i]
                    );
                }
            }
            // The f64 path is the same model as the reference with a table lookup and a
            // one-division atan2 of its own: equal to rounding.
            let f = fast.evaluate(&condition, &Wingbeat::from_array(x));
            let g = reference.evaluate(&condition, &Wingbeat::from_array(x));
            let scale = g.power_w.abs().max(1.0);
            assert!(
                (f.power_w - g.power_w).abs() <= 1e-13 * scale,
                "f64 {} against {} at {x:?}",
                f.power_w,
                g.power_w
            );
        }
    }
}

/// The model modes the fast strip path runs in: the default, distributed power, circumduction
/// (the wing split into two segments, with distributed power too) and the iterated induced
/// velocity with negative work counted.
fn fast_path_modes() -> [ModelSettings; 14] {
    [
        ModelSettings::default(),
        ModelSettings {
            power: wingbeat::physics::PowerMode::Distributed,
            ..Default::default()
        },
        ModelSettings {
            power: wingbeat::physics::PowerMode::Distributed,
            sigma_max_rad: 20f64.to_radians(),
            ..Default::default()
        },
        ModelSettings {
            sigma_max_rad: 20f64.to_radians(),
            ..Default::default()
        },
        ModelSettings {
            induced: wingbeat::physics::InducedMode::Iterated,
            negative_work_factor: 0.3,
            ..Default::default()
        },
        ModelSettings {
            power: wingbeat::physics::PowerMode::Distributed,
            negative_work_factor: 0.5,
            elastic_storage: 0.08,
            ..Default::default()
        },
        ModelSettings {
            power: wingbeat::physics::PowerMode::Distributed,
            elastic_storage_net: 0.3,
            ..Default::default()
        },
        ModelSettings {
            negative_work_factor: 0.5,
            elastic_storage_net: 0.08,
            ..Default::default()
        },
        ModelSettings {
            high_angle: pigeon_wing_high_angle(),
            ..Default::default()
        },
        ModelSettings {
            power: wingbeat::physics::PowerMode::Distributed,
            high_angle: pigeon_wing_high_angle(),
            ..Default::default()
        },
        ModelSettings {
            wake: wingbeat::physics::WakeMode::TimeResolved,
            ..Default::default()
        },
        ModelSettings {
            power: wingbeat::physics::PowerMode::Distributed,
            wake: wingbeat::physics::WakeMode::TimeResolved,
            induced: wingbeat::physics::InducedMode::Iterated,
            ..Default::default()
        },
        ModelSettings {
            power: wingbeat::physics::PowerMode::Distributed,
            wake: wingbeat::physics::WakeMode::LiftingLine,
            ..Default::default()
        },
        ModelSettings {
            power: wingbeat::physics::PowerMode::Distributed,
            wake: wingbeat::physics::WakeMode::Periodic,
            ..Default::default()
        },
    ]
}

/// A high-angle set unlike the paper's in every term (the pigeon wing's of
/// data/polar-naca6409-pigeon-wing.csv).
fn pigeon_wing_high_angle() -> wingbeat::physics::HighAngleOverride {
    wingbeat::physics::HighAngleOverride {
        lift_peak: Some(1.64),
        lift_peak_deg: Some(43.0),
        drag_0: Some(0.17),
        drag_45: Some(0.469),
        drag_90: Some(1.365),
    }
}

#[test]
fn elastic_storage_returns_its_share_of_the_negative_work() {
    // With positive work W+ and negative work W- over the beat (both as magnitudes), storing a
    // share eta of W- and returning it costs W+ - eta·W- + (1 - eta)·k_neg·W- (docs/model.md
    // section 7). W+ is the cost at k_neg = 0, W+ + W- at k_neg = 1, both without storage.
    // A hovering beat with heavy wings, whose power goes well below zero.
    let condition = FlightCondition::new(0.0, 0.0);
    let beat = Wingbeat::from_array([8.7, 1.2, 1.1, -1.3, 0.3]);
    for power in [
        wingbeat::physics::PowerMode::Point,
        wingbeat::physics::PowerMode::Distributed,
    ] {
        let cost = |negative_work_factor: f64, elastic_storage: f64| {
            let settings = ModelSettings {
                power,
                negative_work_factor,
                elastic_storage,
                ..Default::default()
            };
            let model = Model::new(Bird::pigeon(), Polar::default_naca6409(), settings);
            model.evaluate(&condition, &beat).power_w
        };
        let positive = cost(0.0, 0.0);
        let negative = cost(1.0, 0.0) - positive;
        assert!(
            negative > 0.05 * positive,
            "{power:?}: W- {negative} W+ {positive}"
        );
        for (k_neg, eta) in [(1.0, 0.08), (0.5, 0.1), (0.0, 0.3), (1.0, 1.0)] {
            let expected = positive - eta * negative + (1.0 - eta) * k_neg * negative;
            let got = cost(k_neg, eta);
            assert!(
                (got - expected).abs() <= 1e-12 * positive,
                "{power:?} k_neg {k_neg} eta {eta}: {got} vs {expected}"
            );
        }
        // Storage lowers the cost, and full storage leaves the net work.
        assert!(cost(1.0, 0.08) < cost(1.0, 0.0));
    }
}

#[test]
fn net_elastic_storage_returns_its_share_of_the_net_work_up_to_the_negative_work() {
    // Storing a share s of the net work W+ - W- (Tobalske & Biewener's measure), up to the
    // negative work W- there is to store, costs W+ + k_neg·W- - (1 + k_neg)·min(s·(W+ - W-), W-)
    // (docs/model.md section 7). W+ and W- from the per-step powers of a trace, both wings.
    let beats = [
        // A hovering beat with heavy wings, whose power goes well below zero.
        (0.0, [8.7, 1.2, 1.1, -1.3, 0.3]),
        // A cruising beat, whose negative work is small beside its net work.
        (12.0, [5.0, 0.9, 0.3, -0.2, 0.6]),
    ];
    for power in [
        wingbeat::physics::PowerMode::Point,
        wingbeat::physics::PowerMode::Distributed,
    ] {
        for (speed, x) in beats {
            let condition = FlightCondition::new(speed, 0.0);
            let beat = Wingbeat::from_array(x);
            let model = |negative_work_factor: f64, elastic_storage_net: f64| {
                let settings = ModelSettings {
                    power,
                    negative_work_factor,
                    elastic_storage_net,
                    ..Default::default()
                };
                Model::new(Bird::pigeon(), Polar::default_naca6409(), settings)
            };
            let rows = model(1.0, 0.0).trace(&condition, &beat).rows;
            let n = rows.len() as f64;
            let positive: f64 = rows.iter().map(|r| 2.0 * r.power_w.max(0.0) / n).sum();
            let negative: f64 = rows.iter().map(|r| 2.0 * (-r.power_w).max(0.0) / n).sum();
            assert!(
                negative > 0.0,
                "{power:?} at {speed} m/s: some negative work"
            );
            for (k_neg, share) in [(1.0, 0.08), (0.5, 0.1), (0.0, 0.3), (1.0, 1.0)] {
                let stored = (share * (positive - negative)).clamp(0.0, negative);
                let expected = positive + k_neg * negative - (1.0 + k_neg) * stored;
                let got = model(k_neg, share).evaluate(&condition, &beat).power_w;
                assert!(
                    (got - expected).abs() <= 1e-12 * positive,
                    "{power:?} at {speed} m/s, k_neg {k_neg} s {share}: {got} vs {expected}"
                );
            }
        }
    }
    // Not with a share of the negative work as well, refused by key.
    let both = ModelSettings {
        elastic_storage: 0.1,
        elastic_storage_net: 0.1,
        ..Default::default()
    };
    let refused = both.validate().unwrap_err().to_string();
    assert!(
        refused.contains("elastic_storage_net") && refused.contains("not both"),
        "{refused}"
    );
}

/// A wingbeat `(f, Phi, Theta, gamma, E)` drawn uniformly from the paper's bounds.
fn random_wingbeat(uniform: &mut impl FnMut() -> f64) -> [f64; 5] {
    [
        3.0 + 6.0 * uniform(),
        (75.0 * uniform()).to_radians(),
        (90.0 * uniform()).to_radians(),
        (-90.0 * uniform()).to_radians(),
        uniform(),
    ]
}

#[test]
fn the_value_path_gives_the_gradient_paths_values_bit_for_bit() {
    // The solver takes line-search trials from the f64 path and the gradient at the accepted
    // point from the dual path, so the two must agree exactly: otherwise the same point would
    // have two values and the solver's iterates would depend on which path served it.
    let mut uniform = uniform_sequence(0x9e37_79b9_7f4a_7c15);
    for settings in fast_path_modes() {
        let model = Model::new(Bird::pigeon(), Polar::default_naca6409(), settings);
        for k in 0..40 {
            let condition =
                FlightCondition::new(30.0 * uniform(), if k % 2 == 0 { 0.0 } else { -30.0 });
            let x = random_wingbeat(&mut uniform);
            let value = model.evaluate(&condition, &Wingbeat::from_array(x));
            let dual = model.evaluate(&condition, &Wingbeat::<Gradient5>::seeded(x));
            let pairs = [
                ("power", value.power_w, dual.power_w.re),
                ("force x", value.mean_force_n[0], dual.mean_force_n[0].re),
                ("force z", value.mean_force_n[1], dual.mean_force_n[1].re),
                (
                    "clearance",
                    value.min_hand_clearance_m,
                    dual.min_hand_clearance_m.re,
                ),
            ];
            for (name, v, d) in pairs {
                assert_eq!(v.to_bits(), d.to_bits(), "{name} at {x:?}: {v} against {d}");
            }
        }
    }
}
