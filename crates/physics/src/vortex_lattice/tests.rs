//! The lattice's tests: the steady elliptic wing, Theodorsen's heaving plate, the pigeon's
//! wings held still.

use super::*;

/// A flat wing along `y` from `-span/2` to `span/2` at angle of attack `alpha`, with the
/// chord `chord(y)` and the spanwise stations `stations` (in `[-1, 1]` of the half span).
fn planar_wing(
    span: f64,
    chord: &dyn Fn(f64) -> f64,
    stations: &[f64],
    alpha: f64,
    chordwise: usize,
) -> Surface {
    let (sin_a, cos_a) = alpha.sin_cos();
    let place = |x: f64, y: f64| [x * cos_a, y, x * sin_a];
    let leading: Vec<Vec3> = stations
        .iter()
        .map(|&e| place(0.25 * chord(e), e * span / 2.0))
        .collect();
    let trailing: Vec<Vec3> = stations
        .iter()
        .map(|&e| place(-0.75 * chord(e), e * span / 2.0))
        .collect();
    Surface::from_chords(&leading, &trailing, chordwise)
}

/// The steady state of an elliptic wing of aspect ratio 8 at 4 degrees with `spanwise`
/// panels (cosine-spaced) and 4 along the chord: its span efficiency
/// `C_L²/(π·AR·C_Di)`, its lift slope, and the ratio of the power given to the air to
/// `D_i·V`.
fn elliptic_wing(spanwise: usize) -> (f64, f64, f64) {
    let (span, root_chord, speed, rho) = (2.0 * PI, 1.0, 10.0, 1.2);
    let chord = |e: f64| root_chord * (1.0 - e * e).max(0.0).sqrt();
    let area = PI * span * root_chord / 4.0;
    let aspect = span * span / area;
    let stations: Vec<f64> = (0..=spanwise)
        .map(|k| -(PI * k as f64 / spanwise as f64).cos())
        .collect();
    let alpha = 4f64.to_radians();
    let surface = planar_wing(span, &chord, &stations, alpha, 4);
    let settings = LatticeSettings {
        density_kgpm3: rho,
        air_velocity_mps: [-speed, 0.0, 0.0],
        time_step_s: span / speed,
        steps: 30,
        core_m: 1e-6,
        zero_lift_angle_rad: 0.0,
    };
    let last = simulate(&|_| surface.clone(), &settings).pop().unwrap();
    let q = 0.5 * rho * speed * speed * area;
    let (lift, drag) = (last.force_n[2] / q, -last.force_n[0] / q);
    let efficiency = lift * lift / (PI * aspect * drag);
    (
        efficiency,
        lift / alpha,
        last.power_w / (-last.force_n[0] * speed),
    )
}

#[test]
fn a_steady_elliptic_wing_has_prandtls_induced_drag() {
    // Prandtl's lifting line is exact for an elliptic load: the induced drag is
    // C_L²/(π·AR), a span efficiency of 1. The lattice's converges to it as it is refined
    // (1.040 at 40 panels along the span, 1.024 at 80: Kutta-Joukowski's force on the
    // bound segments converges at about the first order in the spacing). Its lift slope
    // lies below Prandtl's 2π·AR/(AR + 2), which has no chordwise loading, and within 3%
    // of Helmbold's lifting-surface formula 2π·AR/(2 + sqrt(AR² + 4)).
    let aspect: f64 = 8.0;
    let prandtl = 2.0 * PI * aspect / (aspect + 2.0);
    let helmbold = 2.0 * PI * aspect / (2.0 + (aspect * aspect + 4.0).sqrt());
    let (coarse, _, _) = elliptic_wing(40);
    let (fine, slope, power) = elliptic_wing(80);
    assert!((fine - 1.0).abs() < 0.03, "span efficiency {fine}");
    assert!(
        (fine - 1.0).abs() < 0.7 * (coarse - 1.0).abs(),
        "span efficiency {coarse} at 40 panels, {fine} at 80"
    );
    assert!(slope < prandtl, "lift slope {slope} against {prandtl}");
    assert!(
        (slope / helmbold - 1.0).abs() < 0.03,
        "lift slope {slope} against {helmbold}"
    );
    // In steady flight the power it gives the air is the induced drag's, D_i·V.
    assert!((power - 1.0).abs() < 1e-9, "power over D_i·V {power}");
}

/// Bessel functions of the first and second kind of order `n`, by their integrals
/// (Abramowitz & Stegun 9.1.21 and 9.1.22), Simpson's rule.
fn bessel(n: i32, x: f64) -> (f64, f64) {
    let simpson = |f: &dyn Fn(f64) -> f64, a: f64, b: f64| {
        let k = 20_000;
        let h = (b - a) / k as f64;
        let sum: f64 = (0..=k)
            .map(|i| {
                let w = if i == 0 || i == k {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                w * f(a + i as f64 * h)
            })
            .sum();
        sum * h / 3.0
    };
    let nf = f64::from(n);
    let j = simpson(&|t| (nf * t - x * t.sin()).cos(), 0.0, PI) / PI;
    let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
    let y = simpson(&|t| (x * t.sin() - nf * t).sin(), 0.0, PI) / PI
        - simpson(
            &|t| ((nf * t).exp() + sign * (-nf * t).exp()) * (-x * t.sinh()).exp(),
            0.0,
            (60.0 / x).asinh() + 1.0,
        ) / PI;
    (j, y)
}

/// Theodorsen's function `C(k) = H1(k)/(H1(k) + i·H0(k))`, `H` the Hankel functions of the
/// second kind, as `(re, im)`.
fn theodorsen(k: f64) -> (f64, f64) {
    let (j0, y0) = bessel(0, k);
    let (j1, y1) = bessel(1, k);
    // H_n = J_n - i·Y_n; the denominator H1 + i·H0 = (J1 + Y0) + i·(J0 - Y1).
    let (nr, ni) = (j1, -y1);
    let (dr, di) = (j1 + y0, j0 - y1);
    let d2 = dr * dr + di * di;
    ((nr * dr + ni * di) / d2, (ni * dr - nr * di) / d2)
}

#[test]
fn theodorsens_function_is_the_tabulated_one() {
    // Bisplinghoff, Ashley & Halfman's table: C(0.5) = 0.5979 - 0.1507i,
    // C(1) = 0.5394 - 0.1003i.
    for (k, re, im) in [(0.5, 0.5979, -0.1507), (1.0, 0.5394, -0.1003)] {
        let (r, i) = theodorsen(k);
        assert!(
            (r - re).abs() < 2e-4 && (i - im).abs() < 2e-4,
            "C({k}) = {r} {i}i"
        );
    }
}

/// The lift per unit span at mid-span of a heaving plate of chord 1 at speed 1, as the
/// first harmonic's (sine, cosine) coefficients over the third period, relative to
/// `rho·U²·c·h0/c`... in units of `rho·U²·h0`.
fn heaving_plate(reduced_frequency: f64) -> (f64, f64) {
    let (chord, speed, rho, amplitude) = (1.0, 1.0, 1.0, 0.01);
    let omega = 2.0 * reduced_frequency * speed / chord;
    let period = 2.0 * PI / omega;
    let per_period = (period / (chord / (8.0 * speed))).round() as usize;
    let dt = period / per_period as f64;
    // A very long rectangular wing, panels doubling in width away from a middle one of one
    // chord, so that its middle is in two-dimensional flow.
    let half: f64 = 256.0;
    let mut edges = vec![0.5];
    while *edges.last().unwrap() < half {
        let last = *edges.last().unwrap();
        edges.push((2.0 * last + 0.5).min(half));
    }
    let mut stations: Vec<f64> = edges.iter().rev().map(|y| -y / half).collect();
    stations.extend(edges.iter().map(|y| y / half));
    let middle = edges.len() - 1;
    let base = planar_wing(2.0 * half, &|_| chord, &stations, 0.0, 6);
    let surface_at = |t: f64| {
        let mut s = base.clone();
        let h = amplitude * (omega * t).sin();
        for p in &mut s.nodes_m {
            p[2] += h;
        }
        s
    };
    let settings = LatticeSettings {
        density_kgpm3: rho,
        air_velocity_mps: [-speed, 0.0, 0.0],
        time_step_s: dt,
        steps: 3 * per_period + 1,
        core_m: 1e-6,
        zero_lift_angle_rad: 0.0,
    };
    let steps = simulate(&surface_at, &settings);
    let last = &steps[2 * per_period + 1..];
    let (mut sine, mut cosine) = (0.0, 0.0);
    for step in last {
        let lift = step.column_force_n[middle][2];
        let phase = omega * step.time_s;
        sine += 2.0 * lift * phase.sin() / last.len() as f64;
        cosine += 2.0 * lift * phase.cos() / last.len() as f64;
    }
    let unit = rho * speed * speed * amplitude;
    (sine / unit, cosine / unit)
}

#[test]
fn a_heaving_plate_has_theodorsens_lift() {
    // A plate of chord c = 2b heaving as h0·sin(omega·t) at U: Theodorsen's lift per unit
    // span is Im(L e^(i·omega·t)) with L = rho·h0·(pi·b²·omega² - 2·pi·U·b·C(k)·i·omega),
    // k = omega·b/U, the added mass's and the circulation's.
    for k in [0.25, 1.0] {
        let (sine, cosine) = heaving_plate(k);
        let (cr, ci) = theodorsen(k);
        let (b, omega) = (0.5, 2.0 * k);
        let (re, im) = (
            PI * b * b * omega * omega + 2.0 * PI * b * omega * ci,
            -2.0 * PI * b * omega * cr,
        );
        let amplitude = sine.hypot(cosine) / re.hypot(im);
        let phase = (cosine.atan2(sine) - im.atan2(re)).to_degrees();
        eprintln!(
            "k {k}: lattice {sine:.5} {cosine:.5} theodorsen {re:.5} {im:.5} amplitude {amplitude:.4} phase {phase:.3}"
        );
        assert!(
            (amplitude - 1.0).abs() < 0.03,
            "k = {k}: amplitude ratio {amplitude}"
        );
        assert!(phase.abs() < 1.0, "k = {k}: phase {phase} degrees");
    }
}

#[test]
fn the_pigeons_wings_held_still_have_a_lifting_lines_induced_power() {
    // Both wings at no elevation and no pronation, fully extended, gliding at 15 m/s: the
    // lattice of the model's own geometry (the two roots joined at the plane of symmetry)
    // lifts by its camber alone, and gives the air about the elliptic load's induced
    // power L²/(q·π·b²)·V with b = 2R: a span efficiency of 1.02 at the study's lattice
    // (34 panels along the span), as the elliptic wing's 1.04 at 40 panels (the lattice's
    // discretisation error, which makes its induced power a few per cent low).
    let model = Model::pigeon();
    let still = Wingbeat::from_degrees(5.0, 0.0, 0.0, 0.0, 1.0);
    let speed = 15.0;
    let result = beat(&model, speed, &still, 3, 2, 0.5);
    let bird = model.bird();
    let lift = result.mean_force_n[1];
    let q = 0.5 * bird.air_density_kgpm3 * speed * speed;
    let span = 2.0 * bird.wing_length_m;
    let ideal = lift * lift / (q * PI * span * span) * speed;
    let efficiency = ideal / result.induced_power_w;
    assert!(lift > 1.0, "lift {lift} N");
    assert!(
        efficiency > 0.95 && efficiency < 1.06,
        "span efficiency {efficiency}"
    );
    // Held still, the power is the induced drag's (steady flow).
    assert!((result.induced_power_w / (-result.mean_force_n[0] * speed) - 1.0).abs() < 1e-6);
}
