//! `report/paper-comparison.md`: every number the paper states beside the program's, from the
//! paper's sweeps in one database; rows whose sweep is missing are marked "not run".

use crate::physics::Bird;
use crate::report::figures::{
    SolutionPoint, climb_optima, globals, load_solutions, stroke_plane_from_horizontal_deg,
};
use crate::report::modes::{self, Mode};
use crate::report::pennycuick;
use crate::store::{Store, StoreResult, SweepStatus};
use std::collections::HashMap;
use std::fmt::Write;

/// One row of the comparison.
#[derive(Debug, Clone)]
pub struct Row {
    /// What is compared.
    pub quantity: String,
    /// What the paper says.
    pub paper: String,
    /// What the program gives, or why not.
    pub program: String,
    /// Whether the program's value is there.
    pub filled: bool,
}

/// The sweeps the report reads, by name.
pub const PAPER_SWEEPS: [&str; 7] = [
    "cruise",
    "cruise-massless",
    "cruise-control-e025",
    "cruise-extended",
    "hover-unbounded",
    "climb",
    "climb-cost",
];

/// The global run at `speed`.
pub(crate) fn at_speed(points: &[SolutionPoint], speed: f64) -> Option<&SolutionPoint> {
    globals(points)
        .into_iter()
        .filter(|p| (p.speed_mps - speed).abs() < 1e-9)
        .min_by(|a, b| a.power_w.total_cmp(&b.power_w))
}

/// A run's power and kinematics in one phrase.
pub(crate) fn describe(p: &SolutionPoint) -> String {
    let v = p.variables;
    format!(
        "{:.2} W (f {:.2} Hz, Φ {:.1}°, Θ {:.1}°, γ {:.1}°, E {:.2})",
        p.power_w, v[0], v[1], v[2], v[3], v[4]
    )
}

/// Global power of each speed, in order.
fn power_curve(points: &[SolutionPoint]) -> Vec<(f64, f64)> {
    let mut curve: Vec<(f64, f64)> = globals(points)
        .iter()
        .map(|p| (p.speed_mps, p.power_w))
        .collect();
    curve.sort_by(|a, b| a.0.total_cmp(&b.0));
    curve
}

/// Builds every row from what is in the database.
pub fn rows(sweeps: &HashMap<String, Vec<SolutionPoint>>) -> Vec<Row> {
    let get = |name: &str| sweeps.get(name).filter(|p| !p.is_empty());
    let mut rows = Vec::new();
    let mut row =
        |quantity: &str, paper: &str, needs: &[&str], value: &dyn Fn() -> Option<String>| {
            let missing: Vec<&str> = needs.iter().copied().filter(|n| get(n).is_none()).collect();
            let (program, filled) = if !missing.is_empty() {
                (
                    format!(
                        "not run (sweep {} not in the database)",
                        missing
                            .iter()
                            .map(|m| format!("`{m}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                    false,
                )
            } else {
                match value() {
                    Some(v) => (v, true),
                    None => (
                        "not available (no converged run where needed)".to_string(),
                        false,
                    ),
                }
            };
            rows.push(Row {
                quantity: quantity.to_string(),
                paper: paper.to_string(),
                program,
                filled,
            });
        };
    let cruise = || get("cruise").map(|v| v.as_slice()).unwrap_or(&[]);

    row(
        "Minimum power in cruise, and its speed",
        "5 W at 13.6 m/s",
        &["cruise"],
        &|| {
            power_curve(cruise())
                .into_iter()
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(v, p)| format!("{p:.2} W at {v} m/s"))
        },
    );
    row("Power at 6 m/s", "more than 34 W", &["cruise"], &|| {
        at_speed(cruise(), 6.0).map(describe)
    });
    row(
        "Power at 6 m/s, massless wings",
        "8.7 W",
        &["cruise-massless"],
        &|| at_speed(get("cruise-massless")?, 6.0).map(describe),
    );
    let mode_at_minimum = |mode: Mode| -> Option<String> {
        let (v, found) = modes::at_minimum(cruise(), mode)?;
        Some(match found {
            Some(best) => format!(
                "at {v} m/s (the program's minimum-power speed): {} [{}]",
                describe(best),
                best.class
            ),
            None => format!(
                "no converged run with {} at {v} m/s (the program's minimum-power speed)",
                mode.rule()
            ),
        })
    };
    row(
        "Stiff-wing mode at the minimum-power speed",
        "5.1 Hz, Φ 36°, fully extended (E = 1)",
        &["cruise"],
        &|| mode_at_minimum(Mode::StiffWing),
    );
    row(
        "Flex mode at the minimum-power speed",
        "wing flexed to about half length at mid-upstroke, more than 8 Hz",
        &["cruise"],
        &|| mode_at_minimum(Mode::Flex),
    );
    row(
        "Mode switches with speed (jumps of the global solution)",
        "five modes; examples at 2.7, 6.4, 9.1, 12.7 and 16.1 m/s",
        &["cruise"],
        &|| {
            let mut g: Vec<&SolutionPoint> = globals(cruise());
            g.sort_by(|a, b| a.speed_mps.total_cmp(&b.speed_mps));
            let switches: Vec<String> = g
                .windows(2)
                .filter(|w| {
                    (w[1].variables[4] - w[0].variables[4]).abs() > 0.2
                        || (w[1].variables[3] - w[0].variables[3]).abs() > 15.0
                        || (w[1].variables[0] - w[0].variables[0]).abs() > 1.5
                })
                .map(|w| format!("{}–{} m/s", w[0].speed_mps, w[1].speed_mps))
                .collect();
            Some(if switches.is_empty() {
                "no jump".to_string()
            } else {
                format!("{} jumps: {}", switches.len(), switches.join(", "))
            })
        },
    );
    // Savings of the free optimum relative to a control sweep, per speed: 1 - P_free / P_control.
    let savings = |control: &str| -> Option<Vec<(f64, f64)>> {
        let free: HashMap<String, f64> = power_curve(cruise())
            .into_iter()
            .map(|(v, p)| (format!("{v}"), p))
            .collect();
        let s: Vec<(f64, f64)> = power_curve(get(control)?)
            .into_iter()
            .filter_map(|(v, p)| free.get(&format!("{v}")).map(|f| (v, 1.0 - f / p)))
            .collect();
        (!s.is_empty()).then_some(s)
    };
    let largest = |s: &[(f64, f64)], below: f64| {
        s.iter()
            .copied()
            .filter(|x| x.0 <= below)
            .max_by(|a, b| a.1.total_cmp(&b.1))
    };
    let saving_text = |s: &[(f64, f64)], below: f64| -> Option<String> {
        let (v, x) = largest(s, below)?;
        let (va, xa) = largest(s, f64::INFINITY)?;
        Some(format!(
            "up to {:.0}% less at or below {below} m/s (at {v} m/s); over the whole sweep up to {:.0}% (at {va} m/s); the control converges at {} of {} speeds",
            100.0 * x,
            100.0 * xa,
            s.len(),
            power_curve(cruise()).len()
        ))
    };
    row(
        "Control case E = 0.25: saving of the free optimum",
        "below the 17–18 m/s where E = 0.25 is optimal, the free optimum uses up to 55% less power than the control",
        &["cruise", "cruise-control-e025"],
        &|| saving_text(&savings("cruise-control-e025")?, 17.0),
    );
    row(
        "Control case E = 1: saving of the free (flexed) upstroke",
        "at low speed (modes 1 to 2) a flexed upstroke uses up to 25% less power than a fully extended one",
        &["cruise", "cruise-extended"],
        &|| saving_text(&savings("cruise-extended")?, 10.0),
    );
    row(
        "Hover: the optimal upstroke",
        "fully extended (E = 1), elevation amplitude at its bound",
        &["cruise"],
        &|| at_speed(cruise(), 0.0).map(describe),
    );
    row(
        "Hover without the frequency ceiling: cost of a flexed upstroke",
        "flexed-upstroke solutions above 12 Hz cost about 20% more than the global solution",
        &["hover-unbounded"],
        &|| {
            let points = get("hover-unbounded")?;
            let global = globals(points).into_iter().next()?;
            // The paper's claim is about flexed upstrokes above 12 Hz; the cheapest flexed one
            // at any frequency is given beside it where it is another.
            const CLAIM_HZ: f64 = modes::HOVER_FLEX_CLAIM_HZ;
            let cheapest = |above_hz: f64| {
                points
                    .iter()
                    .filter(|p| modes::is_flexed(p) && p.variables[0] > above_hz)
                    .min_by(|a, b| a.power_w.total_cmp(&b.power_w))
            };
            let extra = |f: &SolutionPoint| 100.0 * (f.power_w / global.power_w - 1.0);
            let mut text = format!("global {}", describe(global));
            match cheapest(CLAIM_HZ) {
                Some(f) => {
                    text += &format!(
                        "; cheapest flexed above {CLAIM_HZ} Hz {}: {:+.0}%",
                        describe(f),
                        extra(f)
                    )
                }
                None => {
                    text += &format!("; no converged flexed-upstroke solution above {CLAIM_HZ} Hz")
                }
            }
            if let Some(f) = cheapest(f64::NEG_INFINITY).filter(|f| f.variables[0] <= CLAIM_HZ) {
                text += &format!(
                    "; cheapest flexed at any frequency {}: {:+.0}%",
                    describe(f),
                    extra(f)
                );
            }
            Some(text)
        },
    );
    row(
        "Climb at 4 m/s: what changes with climb angle",
        "only stroke plane, frequency and pronation; fully extended wing, elevation amplitude at its bound",
        &["climb"],
        &|| {
            let mut g = globals(get("climb")?);
            g.sort_by(|a, b| a.climb_deg.total_cmp(&b.climb_deg));
            let range = |i: usize| {
                let (lo, hi) = g
                    .iter()
                    .map(|p| p.variables[i])
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                        (a.min(x), b.max(x))
                    });
                format!("{lo:.2}–{hi:.2}")
            };
            Some(format!(
                "over the {} climb angles with a converged run ({}° to {}°): E {}, Φ {}°, f {} Hz, Θ {}°, γ {}°",
                g.len(),
                g.first()?.climb_deg,
                g.last()?.climb_deg,
                range(4),
                range(1),
                range(0),
                range(2),
                range(3)
            ))
        },
    );
    row(
        "Climb: stroke plane against climb angle",
        "stroke plane rises almost linearly with climb angle; from the horizontal it is shallower at steep climb and descent",
        &["climb"],
        &|| {
            let mut g = globals(get("climb")?);
            g.sort_by(|a, b| a.climb_deg.total_cmp(&b.climb_deg));
            let show = |p: &&SolutionPoint| {
                format!(
                    "{}°: γ {:.1}°, from horizontal {:.1}°",
                    p.climb_deg,
                    p.variables[3],
                    stroke_plane_from_horizontal_deg(p.variables[3], p.climb_deg)
                )
            };
            let picks: Vec<String> = [g.first(), g.iter().find(|p| p.climb_deg == 0.0), g.last()]
                .into_iter()
                .flatten()
                .map(show)
                .collect();
            Some(picks.join("; "))
        },
    );
    row(
        "Cost of vertical transport against climb angle",
        "the least cost falls as the climb steepens",
        &["climb-cost"],
        &|| {
            let optima = climb_optima(get("climb-cost")?);
            if optima.is_empty() {
                return None;
            }
            let text: Vec<String> = optima
                .iter()
                .map(|o| {
                    format!(
                        "{}°: {:.2} J/m at {} m/s",
                        o.climb_deg, o.cost_j_per_m, o.speed_mps
                    )
                })
                .collect();
            let falling = optima
                .windows(2)
                .all(|w| w[1].cost_j_per_m <= w[0].cost_j_per_m);
            Some(format!(
                "{} ({})",
                text.join("; "),
                if falling {
                    "falls throughout"
                } else {
                    "does not fall throughout"
                }
            ))
        },
    );
    row(
        "Power of the least-cost 60° climb over minimum-power cruise",
        "more than five times",
        &["climb-cost", "cruise"],
        &|| {
            let steep = climb_optima(get("climb-cost")?)
                .into_iter()
                .find(|o| o.climb_deg == 60.0)?;
            let min = power_curve(cruise())
                .into_iter()
                .map(|p| p.1)
                .fold(f64::INFINITY, f64::min);
            Some(format!(
                "{:.1} times ({:.1} W over {:.2} W)",
                steep.power_w / min,
                steep.power_w,
                min
            ))
        },
    );
    rows
}

/// Loads the paper's sweeps that are in the database.
pub async fn load_paper_sweeps(store: &Store) -> StoreResult<HashMap<String, Vec<SolutionPoint>>> {
    let mut out = HashMap::new();
    for name in PAPER_SWEEPS {
        if store.find_sweep(name).await?.is_some() {
            out.insert(name.to_string(), load_solutions(store, name).await?);
        }
    }
    Ok(out)
}

/// The whole report as Markdown; `coverage` says how far each sweep in the database has run.
pub fn markdown(
    sweeps: &HashMap<String, Vec<SolutionPoint>>,
    coverage: &[SweepStatus],
    bird: &Bird,
) -> String {
    let rows = rows(sweeps);
    let mut md = String::new();
    let _ = writeln!(md, "# Parslew (2015) and wingbeat, side by side\n");
    let _ = writeln!(
        md,
        "Generated by `wingbeat report` from the sweeps in the database ({} of {} rows filled).\n",
        rows.iter().filter(|r| r.filled).count(),
        rows.len()
    );
    let _ = writeln!(
        md,
        "| sweep | conditions finished | jobs converged | jobs failed | jobs not yet run | solve time (s) |\n|---|---|---|---|---|---|"
    );
    for name in PAPER_SWEEPS {
        match coverage.iter().find(|c| c.name == name) {
            Some(c) => {
                let _ = writeln!(
                    md,
                    "| {name} | {}/{} | {} | {} | {} | {:.0} |",
                    c.conditions_finished,
                    c.conditions,
                    c.done,
                    c.failed,
                    c.pending + c.running,
                    c.solve_time_s
                );
            }
            None => {
                let _ = writeln!(md, "| {name} | not run | | | | |");
            }
        }
    }
    if coverage.iter().any(|c| c.pending + c.running > 0) {
        let _ = writeln!(
            md,
            "\nA sweep that has not finished is read as it stands: its rows use only the conditions solved so far (run `scripts/reproduce-paper` again to finish it)."
        );
    }
    let _ = writeln!(md);
    let _ = writeln!(md, "| quantity | paper | wingbeat |\n|---|---|---|");
    for r in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} |",
            r.quantity,
            r.paper,
            r.program.replace('|', "/")
        );
    }
    let _ = writeln!(md, "\n## Where and why the program differs\n");
    let _ = writeln!(
        md,
        "- The aerofoil polar (NACA 6409, computed with a viscous section model) and the wing planform are stand-ins for the paper's lost tables (docs/model.md sections 3 and 4). They make the wing a little more efficient, so the minimum of the power curve comes out lower and at a higher speed than the paper's 5 W at 13.6 m/s; docs/model.md reports the same for an independent implementation."
    );
    let _ = writeln!(
        md,
        "- The induced velocity comes from the required force (docs/model.md section 5); at converged solutions this equals the paper's iterated value (tested)."
    );
    let _ = writeln!(
        md,
        "- The stroke-plane upper bound (0°) and the disc area are docs/model.md's choices; the paper's values are lost. Time derivatives are analytic where the paper differenced positions."
    );
    let _ = writeln!(
        md,
        "- The sweep grids are 0.5 m/s and 5° apart, so speeds such as 13.6 m/s are read at the nearest grid speed."
    );
    let _ = writeln!(md, "\n## Peers: the classic power curve\n");
    let _ = writeln!(
        md,
        "Pennycuick's power curve for the same bird: induced power of an actuator disc of the wingspan (k = {}), the same body drag, and a constant profile power `X1·P_am` with `X1 = 8.4/AR` = {:.2} (AR = {:.2}, span {:.2} m).\n",
        pennycuick::INDUCED_FACTOR,
        pennycuick::PROFILE_CONSTANT / pennycuick::aspect_ratio(bird),
        pennycuick::aspect_ratio(bird),
        pennycuick::span_m(bird)
    );
    let _ = writeln!(
        md,
        "| speed (m/s) | classic (W) | wingbeat minimum (W) |\n|---|---|---|"
    );
    let curve: Vec<(f64, f64)> = sweeps
        .get("cruise")
        .map(|p| power_curve(p))
        .unwrap_or_default();
    for speed in (0..=30).step_by(2).map(f64::from) {
        let ours = curve
            .iter()
            .find(|c| c.0 == speed)
            .map(|c| format!("{:.2}", c.1))
            .unwrap_or_else(|| "not run".to_string());
        let _ = writeln!(
            md,
            "| {speed} | {:.2} | {ours} |",
            pennycuick::power(bird, speed).total_w
        );
    }
    let ratio = |speed: f64| {
        curve
            .iter()
            .find(|c| c.0 == speed)
            .map(|c| c.1 / pennycuick::power(bird, speed).total_w)
    };
    let mut observed: Vec<String> = Vec::new();
    for speed in [2.0, 6.0] {
        if let Some(r) = ratio(speed) {
            observed.push(format!("{r:.1} times the classic power at {speed} m/s"));
        }
    }
    if let Some(&(v, p)) = curve.iter().min_by(|a, b| a.1.total_cmp(&b.1)) {
        let classic = pennycuick::power(bird, v).total_w;
        observed.push(format!(
            "{:.2} times at its own minimum-power speed ({v} m/s, {p:.2} W against {classic:.2} W)",
            p / classic
        ));
    }
    if let Some(r) = ratio(24.0) {
        observed.push(format!("{r:.2} times at 24 m/s"));
    }
    if !observed.is_empty() {
        let _ = writeln!(
            md,
            "\nHere the flapping model needs {}.",
            observed.join(", ")
        );
    }
    let _ = writeln!(
        md,
        "\nWhy they differ: the classic curve has no wing inertia and a fixed profile-power share. The flapping model pays for accelerating the wing's mass at every stroke reversal (with no elastic storage, negative work costs as much as positive), and at low speed its bounds force large amplitudes and high frequencies to make enough force, so its power there is far above the classic value. At speed the wing's power stays positive over the beat, the inertial work averages out, and what remains is the aerodynamic cost of the flapping kinematics (lateral force wasted at large elevation angles, a section working away from its best lift-to-drag ratio) against the classic curve's idealised induced and profile terms; at high speed both curves are dominated by the body's parasite power."
    );
    md
}
