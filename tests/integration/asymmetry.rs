//! The beat's asymmetry (docs/model.md section 2): the elevation and pronation offsets and the
//! downstroke's share of the period, in the kinematics, the gradients, the quadrature and the
//! drawing, and their reduction to the paper's symmetric beat.

use wingbeat::physics::{
    Bird, FlightCondition, Gradient5, Gradient8, Model, ModelSettings, Polar, PowerMode, Wingbeat,
    partials,
};

/// A beat with every asymmetry on: a raised, pronated wing whose downstroke takes 40% of the
/// period.
const ASYMMETRIC: [f64; 8] = [6.3, 0.9, 0.6, -0.5, 0.45, 0.2, -0.12, 0.4];

fn models() -> [Model; 3] {
    let with =
        |settings: ModelSettings| Model::new(Bird::pigeon(), Polar::default_naca6409(), settings);
    [
        Model::pigeon(),
        with(ModelSettings {
            power: PowerMode::Distributed,
            ..Default::default()
        }),
        with(ModelSettings {
            sigma_max_rad: 20f64.to_radians(),
            wake: wingbeat::physics::WakeMode::TimeResolved,
            ..Default::default()
        }),
    ]
}

#[test]
fn the_eight_directions_match_central_differences() {
    for model in models() {
        for (speed, climb) in [(0.0, 0.0), (9.0, 0.0), (15.0, 20.0)] {
            let condition = FlightCondition::new(speed, climb);
            let ev = model.evaluate(&condition, &Wingbeat::<Gradient8>::seeded_all(ASYMMETRIC));
            let exact = [
                partials(&ev.power_w),
                partials(&ev.mean_force_n[0]),
                partials(&ev.mean_force_n[1]),
            ];
            for i in 0..8 {
                let h = 1e-6 * ASYMMETRIC[i].abs().max(0.1);
                let at = |delta: f64| {
                    let mut y = ASYMMETRIC;
                    y[i] += delta;
                    let e = model.evaluate(&condition, &Wingbeat::from_variables(y));
                    [e.power_w, e.mean_force_n[0], e.mean_force_n[1]]
                };
                let (plus, minus) = (at(h), at(-h));
                for q in 0..3 {
                    let numeric = (plus[q] - minus[q]) / (2.0 * h);
                    let scale = exact[q][i].abs().max(1e-2 * [ev.power_w.re, 4.0, 4.0][q]);
                    assert!(
                        (numeric - exact[q][i]).abs() < 1e-4 * scale,
                        "{speed} m/s: quantity {q}, variable {i}: dual {} vs difference {numeric}",
                        exact[q][i]
                    );
                }
            }
        }
    }
}

#[test]
fn the_symmetric_beat_is_the_papers_bit_for_bit_and_the_asymmetry_tends_to_it() {
    let condition = FlightCondition::new(9.0, 0.0);
    let paper = [6.3, 0.9, 0.6, -0.5, 0.45];
    for model in models() {
        let fast = model.evaluate(&condition, &Wingbeat::<Gradient5>::seeded(paper));
        let value = model.evaluate(&condition, &Wingbeat::from_array(paper));
        // The eight-direction number at the paper's asymmetry takes the generic pass, whose
        // derivatives along the five agree with the fast pass's to rounding.
        let mut all = [0.0; 8];
        all[..5].copy_from_slice(&paper);
        all[7] = 0.5;
        let wide = model.evaluate(&condition, &Wingbeat::<Gradient8>::seeded_all(all));
        assert_eq!(value.power_w.to_bits(), fast.power_w.re.to_bits());
        assert!((wide.power_w.re - value.power_w).abs() <= 1e-12 * value.power_w);
        for (a, b) in partials(&fast.power_w)
            .iter()
            .zip(&partials(&wide.power_w)[..5])
        {
            assert!((a - b).abs() <= 1e-9 * a.abs().max(1.0), "{a} vs {b}");
        }
        // A hair off the paper's asymmetry (the offsets' own trigonometry, the uneven halves'
        // quadrature) the power moves by the hair times its slope.
        for (i, hair) in [(5, 1e-9), (6, 1e-9), (7, 1e-9)] {
            let mut y = all;
            y[i] += hair;
            let nudged = model
                .evaluate(&condition, &Wingbeat::from_variables(y))
                .power_w;
            let slope = partials(&wide.power_w)[i];
            let predicted = value.power_w + slope * hair;
            assert!(
                (nudged - predicted).abs() <= 1e-10 * value.power_w,
                "variable {i}: {nudged} against {predicted}"
            );
        }
    }
}

#[test]
fn an_uneven_beat_converges_at_second_order_in_time_steps() {
    // Each half is summed by the trapezoidal rule at its own rates, the turning points taken
    // once on each side: the mean force converges at second order as the steps double.
    let condition = FlightCondition::new(9.0, 0.0);
    let wingbeat = Wingbeat::from_variables(ASYMMETRIC);
    let force = |n: usize| {
        let model = Model::new(
            Bird::pigeon(),
            Polar::default_naca6409(),
            ModelSettings {
                time_steps: n,
                ..Default::default()
            },
        );
        model.evaluate(&condition, &wingbeat).mean_force_n[1]
    };
    let (coarse, middle, fine, finest) = (force(100), force(200), force(400), force(3200));
    let ratio = (coarse - finest).abs() / (middle - finest).abs();
    assert!((ratio - 4.0).abs() < 1.0, "error ratio {ratio}");
    assert!((fine - finest).abs() < 1e-3 * finest.abs());
}

#[test]
fn the_offsets_set_the_beats_mean_angles_and_the_share_its_timing() {
    // The trace's own kinematics: the elevation's mean over time is Phi0 and its range
    // Phi0 ± Phi; the pronation's mean over the phase is Theta0; the lowest elevation falls
    // at time tau, the end of the downstroke.
    let model = Model::pigeon();
    let wingbeat = Wingbeat::from_variables(ASYMMETRIC);
    let trace = model.trace(&FlightCondition::new(9.0, 0.0), &wingbeat);
    let rows = &trace.rows;
    let n = rows.len() as f64;
    let (phi0, theta0) = (ASYMMETRIC[5].to_degrees(), ASYMMETRIC[6].to_degrees());
    let big_phi = ASYMMETRIC[1].to_degrees();
    let mean_pronation = rows.iter().map(|r| r.pronation_deg).sum::<f64>() / n;
    assert!((mean_pronation - theta0).abs() < 1e-9);
    let highest = rows
        .iter()
        .map(|r| r.elevation_deg)
        .fold(f64::MIN, f64::max);
    let lowest = rows
        .iter()
        .min_by(|a, b| a.elevation_deg.total_cmp(&b.elevation_deg))
        .unwrap();
    assert!((highest - (phi0 + big_phi)).abs() < 1e-9);
    assert!((lowest.elevation_deg - (phi0 - big_phi)).abs() < 1e-9);
    assert!(
        (lowest.phase - ASYMMETRIC[7]).abs() < 1e-12,
        "{}",
        lowest.phase
    );
    // Time runs evenly in each half at that half's rate.
    let step = |k: usize| rows[k + 1].phase - rows[k].phase;
    assert!((step(10) - 2.0 * ASYMMETRIC[7] / n).abs() < 1e-12);
    assert!((step(300) - 2.0 * (1.0 - ASYMMETRIC[7]) / n).abs() < 1e-12);
    // The drawing's pose at a moment is the trace's at the same moment.
    let k = 50;
    let pose = model.pose(&wingbeat, rows[k].phase);
    for (a, b) in pose.tip_m.iter().zip(rows[k].tip_m) {
        assert!(
            (a - b).abs() < 1e-12,
            "{:?} vs {:?}",
            pose.tip_m,
            rows[k].tip_m
        );
    }
}
