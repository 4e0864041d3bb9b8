//! The sensitivity study (`sweeps/sensitivity.toml`, one input at a time): how the minimum power
//! and its speed move with each input, which bounds are active at the optimum, whether the
//! stiff-wing mode appears at the minimum-power speed, how the E = 0.25 control's excess moves,
//! and which inputs bring the curve closest to the paper's 5 W at 13.6 m/s. Also the families of
//! power curves that `wingbeat plot` draws for such a sweep.

use crate::optimise::{ProblemSpec, Variable};
use crate::report::svg::{Chart, Series, Style};
use crate::store::{SolutionRow, Store};
use crate::sweep::SweepDefinition;
use std::fmt::Write;

/// The free study's sweep name, and its E = 0.25 control's.
pub const SWEEP: &str = "sensitivity";
/// The control sweep (E fixed at 0.25).
pub const CONTROL_SWEEP: &str = "sensitivity-control-e025";
/// The paper's minimum power and its speed (Parslew 2015, figure 5).
const PAPER_MIN_POWER_W: f64 = 5.0;
const PAPER_MIN_POWER_SPEED_MPS: f64 = 13.6;

/// One power curve: the global optimum at each speed, for one parameter value (or the defaults).
#[derive(Debug, Clone)]
pub struct Curve {
    /// The parameter and its value; `None` for the defaults.
    pub parameter: Option<(String, f64)>,
    /// The global runs, by speed.
    pub points: Vec<SolutionRow>,
}

impl Curve {
    /// The least power over the curve and its speed.
    pub fn minimum(&self) -> Option<&SolutionRow> {
        crate::report::curve::PowerCurve::new(&self.points)
            .cheapest()
            .copied()
    }

    /// The global run at `speed` (within 1e-9 m/s).
    pub fn at(&self, speed: f64) -> Option<&SolutionRow> {
        self.points
            .iter()
            .find(|p| (p.speed_mps - speed).abs() < 1e-9)
    }
}

/// The curves of a one-at-a-time sweep: the defaults first, then each value in order.
pub async fn load_curves(store: &Store, sweep: &str) -> crate::Result<Vec<Curve>> {
    let mut curves: Vec<Curve> = Vec::new();
    for (parameters, row) in store.globals_with_parameters(sweep).await? {
        let parameter = parameters.first().cloned();
        match curves.iter_mut().find(|c| c.parameter == parameter) {
            Some(curve) => curve.points.push(row),
            None => curves.push(Curve {
                parameter,
                points: vec![row],
            }),
        }
    }
    Ok(curves)
}

const COLOURS: [&str; 4] = ["#1f5fa8", "#c0392b", "#27ae60", "#8e44ad"];

/// The inputs the curves vary, in order of first appearance.
fn inputs(curves: &[Curve]) -> Vec<&str> {
    let mut inputs: Vec<&str> = Vec::new();
    for c in curves {
        if let Some((p, _)) = &c.parameter
            && !inputs.contains(&p.as_str())
        {
            inputs.push(p);
        }
    }
    inputs
}

/// One figure per input: the default power curve in black and one line per value.
pub fn family_figures(name: &str, curves: &[Curve]) -> Vec<(String, Chart)> {
    let default = curves.iter().find(|c| c.parameter.is_none());
    let line = |c: &Curve| -> Vec<(f64, f64)> {
        c.points
            .iter()
            .map(|p| (p.speed_mps, p.values.power_w))
            .collect()
    };
    inputs(curves)
        .into_iter()
        .map(|input| {
            let mut series = Vec::new();
            if let Some(d) = default {
                series.push(Series {
                    name: "defaults".to_string(),
                    points: line(d),
                    style: Style::Line {
                        colour: "black",
                        width: 2.0,
                        dashed: false,
                    },
                });
            }
            for (i, c) in curves
                .iter()
                .filter(|c| c.parameter.as_ref().is_some_and(|(p, _)| p == input))
                .enumerate()
            {
                let value = c.parameter.as_ref().map(|(_, v)| *v).unwrap_or(f64::NAN);
                series.push(Series {
                    name: format!("{input} = {value}"),
                    points: line(c),
                    style: Style::Line {
                        colour: COLOURS[i % COLOURS.len()],
                        width: 1.5,
                        dashed: i % 2 == 1,
                    },
                });
            }
            let chart = Chart {
                title: format!("{name}: least power against speed, {input} varied"),
                x_label: "flight speed (m/s)".to_string(),
                y_label: "mean mechanical power (W)".to_string(),
                series,
                ..Default::default()
            };
            (format!("{name}-{}.svg", input.replace('.', "-")), chart)
        })
        .collect()
}

/// The bounds a run's variables sit on (within 1e-6 of the range), as `f=3 (lower)`.
fn active_bounds(row: &SolutionRow, problem: &ProblemSpec) -> String {
    let values = row.variables();
    let mut active = Vec::new();
    for v in Variable::ALL {
        let (i, x) = (v.index(), values[v.index()]);
        if problem.fixed[i].is_some() {
            continue;
        }
        let span = (problem.upper[i] - problem.lower[i]).abs().max(1e-12);
        let symbol = ["f", "Φ", "Θ", "γ", "E"][i];
        if (x - problem.lower[i]).abs() <= 1e-6 * span {
            active.push(format!("{symbol} = {} (lower)", problem.lower[i]));
        } else if (x - problem.upper[i]).abs() <= 1e-6 * span {
            active.push(format!("{symbol} = {} (upper)", problem.upper[i]));
        }
    }
    if active.is_empty() {
        "none".to_string()
    } else {
        active.join(", ")
    }
}

/// `ln(b/a) / ln(y/x)`: the elasticity between two points.
fn elasticity(a: f64, b: f64, x: f64, y: f64) -> f64 {
    (b / a).ln() / (y / x).ln()
}

/// The report section, as Markdown (empty where the study has not been run).
pub fn markdown(definition: &SweepDefinition, free: &[Curve], control: &[Curve]) -> String {
    let mut md = String::new();
    let Some(base) = free.iter().find(|c| c.parameter.is_none()) else {
        return md;
    };
    let _ = writeln!(
        md,
        "## Sensitivity to the lost inputs and to the active bounds\n"
    );
    let _ = writeln!(
        md,
        "From `sweeps/sensitivity.toml` (one input at a time against the defaults, speeds {} m/s, {} starts each) \
         and its E = 0.25 control `sweeps/sensitivity-control-e025.toml`. The minimum is over the sweep's speeds, so \
         its speed moves in steps of the grid. Elasticities are `ln(P_hi/P_lo) / ln(x_hi/x_lo)` between the two values.\n",
        definition
            .speeds_mps
            .iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join(", "),
        definition.problem.start_count()
    );
    summary_table(&mut md, definition, free, control);
    elasticity_table(&mut md, free);
    active_bounds_table(&mut md, definition, base);
    closest_to_paper(&mut md, free, base);
    md
}

/// Each input's least power, its speed and kinematics, the bounds it sits on, and the
/// E = 0.25 control's excess.
fn summary_table(md: &mut String, definition: &SweepDefinition, free: &[Curve], control: &[Curve]) {
    let problem_of = |c: &Curve| -> ProblemSpec {
        let set = crate::sweep::ParameterSet(c.parameter.iter().cloned().collect());
        definition
            .variant(&set)
            .map(|v| v.problem)
            .unwrap_or_else(|_| definition.problem.clone())
    };
    let control_of = |c: &Curve| control.iter().find(|k| k.parameter == c.parameter);
    let excess = |c: &Curve, speed: f64| -> Option<f64> {
        let free = c.at(speed)?.values.power_w;
        let fixed = control_of(c)?.at(speed)?.values.power_w;
        Some(fixed / free - 1.0)
    };
    let _ = writeln!(
        md,
        "| input | value | least power (W) | at (m/s) | power at 13.6 m/s (W) | f, E at the minimum | bounds active at the minimum | E = 0.25 control's excess at 13.6 m/s |\n|---|---|---|---|---|---|---|---|"
    );
    for c in free {
        let Some(min) = c.minimum() else { continue };
        let (input, value) = match &c.parameter {
            Some((p, v)) => (p.as_str(), v.to_string()),
            None => ("defaults", String::new()),
        };
        let at_paper = c
            .at(PAPER_MIN_POWER_SPEED_MPS)
            .map(|p| format!("{:.3}", p.values.power_w))
            .unwrap_or_default();
        let control = excess(c, PAPER_MIN_POWER_SPEED_MPS)
            .map(|e| format!("{:.0}%", 100.0 * e))
            .unwrap_or_else(|| "not run".to_string());
        let _ = writeln!(
            md,
            "| {input} | {value} | {:.3} | {} | {at_paper} | {:.2} Hz, {:.2} | {} | {control} |",
            min.values.power_w,
            min.speed_mps,
            min.values.frequency_hz,
            min.values.extension_amplitude,
            active_bounds(min, &problem_of(c))
        );
    }
}

/// The elasticity of the least power and its speed to each input.
fn elasticity_table(md: &mut String, free: &[Curve]) {
    // Elasticities per input.
    let _ = writeln!(
        md,
        "\n| input | values | elasticity of the least power | elasticity of its speed | stiff-wing mode (E ≥ 0.95) at the minimum |\n|---|---|---|---|---|"
    );
    for input in &inputs(free) {
        let curves: Vec<&Curve> = free
            .iter()
            .filter(|c| c.parameter.as_ref().is_some_and(|(p, _)| p == input))
            .collect();
        let [lo, hi] = curves.as_slice() else {
            continue;
        };
        let (x, y) = (
            lo.parameter.as_ref().unwrap().1,
            hi.parameter.as_ref().unwrap().1,
        );
        let (Some(a), Some(b)) = (lo.minimum(), hi.minimum()) else {
            continue;
        };
        let stiff: Vec<String> = [lo, hi]
            .iter()
            .filter_map(|c| {
                let m = c.minimum()?;
                (m.values.extension_amplitude >= crate::report::modes::EXTENDED)
                    .then(|| format!("at {} = {}", input, c.parameter.as_ref().unwrap().1))
            })
            .collect();
        let _ = writeln!(
            md,
            "| {input} | {x}, {y} | {:.2} | {:.2} | {} |",
            elasticity(a.values.power_w, b.values.power_w, x, y),
            elasticity(a.speed_mps, b.speed_mps, x, y),
            if stiff.is_empty() {
                "no".to_string()
            } else {
                stiff.join("; ")
            }
        );
    }
}

/// The bounds the defaults' optimum sits on, speed by speed.
fn active_bounds_table(md: &mut String, definition: &SweepDefinition, base: &Curve) {
    let _ = writeln!(md, "\nBounds active at the defaults' global optimum:\n");
    let _ = writeln!(
        md,
        "| speed (m/s) | power (W) | f (Hz) | E | active bounds |\n|---|---|---|---|---|"
    );
    for p in &base.points {
        let _ = writeln!(
            md,
            "| {} | {:.3} | {:.2} | {:.3} | {} |",
            p.speed_mps,
            p.values.power_w,
            p.values.frequency_hz,
            p.values.extension_amplitude,
            active_bounds(p, &definition.problem)
        );
    }
}

/// Which single input, or pair, comes closest to the paper's 5 W at 13.6 m/s.
fn closest_to_paper(md: &mut String, free: &[Curve], base: &Curve) {
    let Some(base_at) = base.at(PAPER_MIN_POWER_SPEED_MPS).map(|p| p.values.power_w) else {
        return;
    };
    let singles: Vec<(String, f64)> = free
        .iter()
        .filter_map(|c| {
            let (p, v) = c.parameter.as_ref()?;
            Some((
                format!("{p} = {v}"),
                c.at(PAPER_MIN_POWER_SPEED_MPS)?.values.power_w,
            ))
        })
        .collect();
    let best_single = singles.iter().min_by(|a, b| {
        (a.1 - PAPER_MIN_POWER_W)
            .abs()
            .total_cmp(&(b.1 - PAPER_MIN_POWER_W).abs())
    });
    // Pairs of different inputs, estimated by multiplying their power ratios (not solved).
    let mut best_pair: Option<(String, f64)> = None;
    for (i, a) in singles.iter().enumerate() {
        for b in &singles[i + 1..] {
            let input = |s: &str| s.split(" = ").next().unwrap_or("").to_string();
            if input(&a.0) == input(&b.0) {
                continue;
            }
            let estimate = base_at * (a.1 / base_at) * (b.1 / base_at);
            if best_pair.as_ref().is_none_or(|(_, p)| {
                (estimate - PAPER_MIN_POWER_W).abs() < (p - PAPER_MIN_POWER_W).abs()
            }) {
                best_pair = Some((format!("{} with {}", a.0, b.0), estimate));
            }
        }
    }
    let _ = writeln!(
        md,
        "\nAt 13.6 m/s the defaults need {base_at:.3} W against the paper's {PAPER_MIN_POWER_W} W."
    );
    if let Some((name, power)) = best_single {
        let _ = writeln!(md, "The single input closest to it: {name}, {power:.3} W.");
    }
    if let Some((name, power)) = best_pair {
        let _ = writeln!(
            md,
            "The pair closest to it, estimated by multiplying the two inputs' power ratios (a pair is not solved together): {name}, about {power:.2} W."
        );
    }
}
