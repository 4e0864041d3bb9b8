//! The paper's point-mass power beside the energy-consistent distributed power (docs/model.md
//! sections 7 and 11): each of the paper's sweeps run in both formulations, the comparison row
//! for row, which of the paper's conclusions hold in each, the point power's energy deficit by
//! speed, and both power curves against the energy floor and the classic curve.

use crate::report::curve::PowerCurve;
use crate::report::figures::{BLUE, GREY, RED, SolutionPoint, climb_optima, globals};
use crate::report::modes::{self, Mode};
use crate::report::paper::{self, PAPER_SWEEPS};
use crate::report::pennycuick;
use crate::report::svg::{Chart, Series, Style};
use crate::store::Store;
use std::collections::HashMap;
use std::fmt::Write;
use wingbeat_physics::{Bird, PowerMode};

/// The distributed twins of the paper's sweeps that are in the database, under the paper
/// sweep's name (so that [`paper::rows`] reads them as it reads the paper's).
pub async fn load_distributed_sweeps(
    store: &Store,
) -> crate::Result<HashMap<String, Vec<SolutionPoint>>> {
    paper::load_paper_sweeps_in(store, PowerMode::Distributed).await
}

/// The global run of each speed of a sweep, by speed.
fn global_curve(points: &[SolutionPoint]) -> Vec<&SolutionPoint> {
    let mut curve = globals(points);
    curve.sort_by(|a, b| a.speed_mps.total_cmp(&b.speed_mps));
    curve
}

/// The cheapest global run of a sweep.
fn minimum(points: &[SolutionPoint]) -> Option<&SolutionPoint> {
    PowerCurve::of_globals(points).cheapest().copied()
}

/// Whether a mode is among the converged runs at the cruise sweep's minimum-power speed.
fn mode_at_minimum(
    sweeps: &HashMap<String, Vec<SolutionPoint>>,
    mode: Mode,
) -> Option<(bool, String)> {
    let (v, found) = modes::at_minimum(sweeps.get("cruise")?, mode)?;
    Some(match found {
        Some(p) => (
            true,
            format!("at {v} m/s: {} [{}]", paper::describe(p), p.class),
        ),
        None => (false, format!("none at {v} m/s")),
    })
}

/// One of the paper's conclusions, judged on one formulation's sweeps: `Some((holds, the
/// numbers it rests on))`, `None` where a sweep it needs is missing or has no converged run.
type Judge = fn(&HashMap<String, Vec<SolutionPoint>>) -> Option<(bool, String)>;

/// 1 - P_free / P_control at each speed where both converged.
fn savings(sweeps: &HashMap<String, Vec<SolutionPoint>>, control: &str) -> Option<Vec<(f64, f64)>> {
    let free = global_curve(sweeps.get("cruise")?);
    let out: Vec<(f64, f64)> = global_curve(sweeps.get(control)?)
        .into_iter()
        .filter_map(|c| {
            free.iter()
                .find(|f| f.speed_mps == c.speed_mps)
                .map(|f| (c.speed_mps, 1.0 - f.power_w / c.power_w))
        })
        .collect();
    (!out.is_empty()).then_some(out)
}

/// The largest saving at or below `speed`, as judged evidence.
fn saving_below(savings: &[(f64, f64)], speed: f64) -> Option<(bool, String)> {
    let (v, x) = savings
        .iter()
        .copied()
        .filter(|s| s.0 <= speed)
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    Some((
        x > 0.0,
        format!("up to {:.0}% less (at {v} m/s)", 100.0 * x),
    ))
}

/// The paper's conclusions, each with the test that decides it.
const CONCLUSIONS: [(&str, Judge); 11] = [
    (
        "The power curve is U-shaped: its minimum lies between hover and the top speed",
        |s| {
            let curve = global_curve(s.get("cruise")?);
            let min = minimum(s.get("cruise")?)?;
            let (first, last) = (curve.first()?.speed_mps, curve.last()?.speed_mps);
            Some((
                min.speed_mps > first && min.speed_mps < last,
                format!("{:.2} W at {} m/s", min.power_w, min.speed_mps),
            ))
        },
    ),
    (
        "Wing inertia dominates slow flight: at 6 m/s the power with wing mass is several times (more than 3×) the massless power",
        |s| {
            let with = paper::at_speed(s.get("cruise")?, 6.0)?.power_w;
            let without = paper::at_speed(s.get("cruise-massless")?, 6.0)?.power_w;
            Some((
                with > 3.0 * without,
                format!(
                    "{with:.2} W against {without:.2} W ({:.1}×)",
                    with / without
                ),
            ))
        },
    ),
    (
        "A stiff-wing mode (E ≥ 0.95) is among the converged optima at the minimum-power speed",
        |s| mode_at_minimum(s, Mode::StiffWing),
    ),
    (
        "A flex mode (0.3 ≤ E ≤ 0.7, above 8 Hz) is among the converged optima at the minimum-power speed",
        |s| mode_at_minimum(s, Mode::Flex),
    ),
    (
        "At low speed a flexed upstroke saves power: the free optimum beats the E = 1 control at or below 10 m/s",
        |s| saving_below(&savings(s, "cruise-extended")?, 10.0),
    ),
    (
        "Below 17 m/s the free optimum beats the E = 0.25 control",
        |s| saving_below(&savings(s, "cruise-control-e025")?, 17.0),
    ),
    (
        "Hover: the optimal upstroke is fully extended (E ≥ 0.95) with the elevation amplitude at its bound",
        |s| {
            let hover = paper::at_speed(s.get("cruise")?, 0.0)?;
            Some((
                modes::is_extended(hover) && modes::elevation_at_bound(hover),
                paper::describe(hover),
            ))
        },
    ),
    (
        "Hover without the frequency ceiling: a flexed upstroke above 12 Hz costs more than the global solution",
        |s| {
            let points = s.get("hover-unbounded")?;
            let global = globals(points).into_iter().next()?;
            let flexed = points
                .iter()
                .filter(|p| {
                    modes::is_flexed(p)
                        && p.value(crate::optimise::Variable::Frequency)
                            > modes::HOVER_FLEX_CLAIM_HZ
                })
                .min_by(|a, b| a.power_w.total_cmp(&b.power_w));
            Some(match flexed {
                Some(f) => (
                    f.power_w > global.power_w,
                    format!(
                        "{:+.0}% ({:.2} W against {:.2} W)",
                        100.0 * (f.power_w / global.power_w - 1.0),
                        f.power_w,
                        global.power_w
                    ),
                ),
                None => (
                    false,
                    "no converged flexed upstroke above 12 Hz".to_string(),
                ),
            })
        },
    ),
    (
        "Climb at 4 m/s: the wing stays fully extended (E ≥ 0.95) with the elevation at its bound at every climb angle",
        |s| {
            let g = globals(s.get("climb")?);
            let extended = g
                .iter()
                .filter(|p| modes::is_extended(p) && modes::elevation_at_bound(p))
                .count();
            Some((
                extended == g.len(),
                format!("{extended} of {} climb angles", g.len()),
            ))
        },
    ),
    (
        "The least cost of vertical transport falls as the climb steepens",
        |s| {
            let optima = climb_optima(s.get("climb-cost")?);
            let falls = optima
                .windows(2)
                .all(|w| w[1].cost_j_per_m <= w[0].cost_j_per_m);
            let text: Vec<String> = optima
                .iter()
                .map(|o| format!("{}° {:.2} J/m", o.climb_deg, o.cost_j_per_m))
                .collect();
            (!optima.is_empty()).then(|| (falls, text.join(", ")))
        },
    ),
    (
        "The least-cost 60° climb takes more than five times the minimum-power cruise",
        |s| {
            let steep = climb_optima(s.get("climb-cost")?)
                .into_iter()
                .find(|o| o.climb_deg == 60.0)?;
            let least = minimum(s.get("cruise")?)?.power_w;
            Some((
                steep.power_w > 5.0 * least,
                format!(
                    "{:.1}× ({:.1} W over {least:.2} W)",
                    steep.power_w / least,
                    steep.power_w
                ),
            ))
        },
    ),
];

/// A judged conclusion as a table cell.
fn verdict(judged: Option<(bool, String)>) -> String {
    match judged {
        Some((true, why)) => format!("holds: {why}"),
        Some((false, why)) => format!("**does not hold**: {why}"),
        None => "not run".to_string(),
    }
}

/// The section of `report/paper-comparison.md` on the two formulations.
pub fn markdown(
    point: &HashMap<String, Vec<SolutionPoint>>,
    distributed: &HashMap<String, Vec<SolutionPoint>>,
) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "\n## The paper's power beside an energy-consistent one\n"
    );
    let _ = writeln!(
        md,
        "The paper's power (`power = \"point\"`, docs/model.md section 7) applies the wing's whole aerodynamic load at its point mass, so it does not count the work of the load's moment about that point: its aerodynamic work can fall below what the air takes, flight (V·F̄x) + induced (-F̄·v_i) + profile (Σ F_j·U_j) (section 11). The `distributed` power counts each strip's work at its own velocity and pays exactly that. Every sweep of the paper was also run with `power = \"distributed\"` (the `*-distributed` sweeps); the rows below are the comparison above, in each formulation.\n"
    );
    let runs = |sweeps: &HashMap<String, Vec<SolutionPoint>>| {
        PAPER_SWEEPS
            .iter()
            .filter(|n| sweeps.contains_key(**n))
            .count()
    };
    let _ = writeln!(
        md,
        "Sweeps in the database: {} of {} in the paper's formulation, {} of {} in the distributed one.\n",
        runs(point),
        PAPER_SWEEPS.len(),
        runs(distributed),
        PAPER_SWEEPS.len()
    );
    let _ = writeln!(
        md,
        "| quantity | paper | point power (the paper's) | distributed power |\n|---|---|---|---|"
    );
    for (p, d) in paper::rows(point).iter().zip(paper::rows(distributed)) {
        let cell = |r: &paper::Row| {
            if r.filled {
                r.program.replace('|', "/")
            } else {
                "not run".to_string()
            }
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} |",
            p.quantity,
            p.paper,
            cell(p),
            cell(&d)
        );
    }

    conclusions_table(&mut md, point, distributed);
    deficit_table(&mut md, point, distributed);
    let _ = writeln!(
        md,
        "\n![Both power curves with the energy floor and the classic curve](figures/energy-power-curves.svg)\n"
    );
    let _ = writeln!(
        md,
        "The figure: the global power of each formulation against speed, each with its optimum's flight + induced power (dashed: the least any power that pays the air can be, before profile drag), and Pennycuick's classic curve for the same bird (k = {}, X1 = 8.4/AR).",
        pennycuick::INDUCED_FACTOR
    );
    md
}

/// Which of the paper's conclusions hold in each formulation.
fn conclusions_table(
    md: &mut String,
    point: &HashMap<String, Vec<SolutionPoint>>,
    distributed: &HashMap<String, Vec<SolutionPoint>>,
) {
    let _ = writeln!(md, "\n### Which of the paper's conclusions survive\n");
    let _ = writeln!(
        md,
        "Each conclusion is decided by the test in its wording, on the global (and, for the modes, every converged) run of each sweep.\n"
    );
    let _ = writeln!(
        md,
        "| conclusion | point power | distributed power |\n|---|---|---|"
    );
    for (conclusion, judge) in CONCLUSIONS {
        let _ = writeln!(
            md,
            "| {conclusion} | {} | {} |",
            verdict(judge(point)),
            verdict(judge(distributed))
        );
    }
}

/// The point power's energy budget at each even speed of the cruise sweep, beside the
/// distributed optimum's power.
fn deficit_table(
    md: &mut String,
    point: &HashMap<String, Vec<SolutionPoint>>,
    distributed: &HashMap<String, Vec<SolutionPoint>>,
) {
    let _ = writeln!(
        md,
        "\n### The point power's energy deficit at its optimum\n"
    );
    let _ = writeln!(
        md,
        "The global solution of the paper's `cruise` sweep at each speed, with its stored budget (W): the floor is flight + induced + profile; the deficit is the floor less the point power's aerodynamic work (what its formula leaves out), also as a share of its power. The last column is the distributed optimum's power at the same speed.\n"
    );
    let _ = writeln!(
        md,
        "| speed (m/s) | point power | flight | induced | profile | floor | point work | deficit | deficit / power | below the floor by | distributed power |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    let point_curve = point
        .get("cruise")
        .map(|p| global_curve(p))
        .unwrap_or_default();
    let distributed_curve = distributed
        .get("cruise")
        .map(|p| global_curve(p))
        .unwrap_or_default();
    for g in point_curve
        .iter()
        .filter(|g| g.speed_mps.fract() == 0.0 && (g.speed_mps as i64) % 2 == 0)
    {
        let twin = distributed_curve
            .iter()
            .find(|d| d.speed_mps == g.speed_mps)
            .map_or("not run".to_string(), |d| format!("{:.2}", d.power_w));
        match g.energy {
            Some(e) => {
                let below = e
                    .shortfall_w(g.power_w)
                    .map_or("—".to_string(), |s| format!("{s:.2}"));
                let _ = writeln!(
                    md,
                    "| {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.0}% | {below} | {twin} |",
                    g.speed_mps,
                    g.power_w,
                    e.flight_power_w,
                    e.induced_power_w,
                    e.profile_power_w,
                    e.floor_w(),
                    e.aerodynamic_work_w,
                    e.energy_deficit_w(),
                    100.0 * e.energy_deficit_w() / g.power_w,
                );
            }
            None => {
                let _ = writeln!(
                    md,
                    "| {} | {:.2} | budget not stored (run `wingbeat db upgrade`) | | | | | | | | {twin} |",
                    g.speed_mps, g.power_w
                );
            }
        }
    }
}

/// Both power curves with each optimum's flight + induced floor and the classic curve.
pub fn power_curves_figure(
    point: &HashMap<String, Vec<SolutionPoint>>,
    distributed: &HashMap<String, Vec<SolutionPoint>>,
    bird: &Bird,
) -> (String, Chart) {
    let mut series = Vec::new();
    for (name, sweeps, colour) in [
        ("point (the paper's)", point, BLUE),
        ("distributed", distributed, RED),
    ] {
        let curve = sweeps
            .get("cruise")
            .map(|p| global_curve(p))
            .unwrap_or_default();
        series.push(Series {
            name: format!("{name}: flight + induced"),
            points: curve
                .iter()
                .filter_map(|g| {
                    g.energy
                        .map(|e| (g.speed_mps, e.flight_power_w + e.induced_power_w))
                })
                .collect(),
            style: Style::Line {
                colour,
                width: 1.2,
                dashed: true,
            },
        });
        series.push(Series {
            name: format!("{name} power"),
            points: curve.iter().map(|g| (g.speed_mps, g.power_w)).collect(),
            style: Style::Line {
                colour,
                width: 2.0,
                dashed: false,
            },
        });
    }
    let top = point
        .get("cruise")
        .and_then(|p| global_curve(p).last().map(|g| g.speed_mps))
        .unwrap_or(30.0);
    series.push(Series {
        name: "classic (Pennycuick)".to_string(),
        points: (0..=(top * 2.0) as usize)
            .map(|i| {
                let v = i as f64 * 0.5;
                (v, pennycuick::power(bird, v).total_w)
            })
            .collect(),
        style: Style::Line {
            colour: GREY,
            width: 1.5,
            dashed: false,
        },
    });
    (
        "energy-power-curves.svg".to_string(),
        Chart {
            title: "Minimum power against speed: the paper's point power and the distributed power"
                .to_string(),
            x_label: "flight speed (m/s)".to_string(),
            y_label: "mean mechanical power (W)".to_string(),
            series,
            ..Default::default()
        },
    )
}
