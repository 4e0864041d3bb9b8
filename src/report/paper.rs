//! `report/paper-comparison.md`: every number the paper states beside the program's, from the
//! paper's sweeps in one database; rows whose sweep is missing are marked "not run".

use crate::report::curve::PowerCurve;
use crate::report::figures::{
    SolutionPoint, climb_optima, globals, load_solutions, stroke_plane_from_horizontal_deg,
};
use crate::report::modes::{self, Mode};
use crate::report::pennycuick;
use crate::store::{Store, SweepStatus};
use std::collections::HashMap;
use std::fmt::Write;
use wingbeat_physics::{Bird, PowerMode};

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

/// The paper's sweeps as loaded, by name; a sweep with no converged run counts as missing.
struct Sweeps<'a>(&'a HashMap<String, Vec<SolutionPoint>>);

impl Sweeps<'_> {
    /// Sweep `name`'s points, if it ran.
    fn get(&self, name: &str) -> Option<&[SolutionPoint]> {
        self.0
            .get(name)
            .filter(|p| !p.is_empty())
            .map(Vec::as_slice)
    }

    /// The cruise sweep's points (empty where it did not run).
    fn cruise(&self) -> &[SolutionPoint] {
        self.get("cruise").unwrap_or(&[])
    }
}

/// One row's definition: what is compared, what the paper says, the sweeps it needs, and the
/// program's value from them.
type RowDefinition = (
    &'static str,
    &'static str,
    &'static [&'static str],
    fn(&Sweeps) -> Option<String>,
);

/// Every row, in the paper's order.
const ROWS: [RowDefinition; 14] = [
    (
        "Minimum power in cruise, and its speed",
        "5 W at 13.6 m/s",
        &["cruise"],
        minimum_power,
    ),
    ("Power at 6 m/s", "more than 34 W", &["cruise"], |s| {
        at_speed(s.cruise(), 6.0).map(describe)
    }),
    (
        "Power at 6 m/s, massless wings",
        "8.7 W",
        &["cruise-massless"],
        |s| at_speed(s.get("cruise-massless")?, 6.0).map(describe),
    ),
    (
        "Stiff-wing mode at the minimum-power speed",
        "5.1 Hz, Φ 36°, fully extended (E = 1)",
        &["cruise"],
        |s| mode_at_minimum(s, Mode::StiffWing),
    ),
    (
        "Flex mode at the minimum-power speed",
        "wing flexed to about half length at mid-upstroke, more than 8 Hz",
        &["cruise"],
        |s| mode_at_minimum(s, Mode::Flex),
    ),
    (
        "Mode switches with speed (jumps of the global solution)",
        "five modes; examples at 2.7, 6.4, 9.1, 12.7 and 16.1 m/s",
        &["cruise"],
        mode_switches,
    ),
    (
        "Control case E = 0.25: saving of the free optimum",
        "below the 17–18 m/s where E = 0.25 is optimal, the free optimum uses up to 55% less power than the control",
        &["cruise", "cruise-control-e025"],
        |s| saving_text(s, &savings(s, "cruise-control-e025")?, 17.0),
    ),
    (
        "Control case E = 1: saving of the free (flexed) upstroke",
        "at low speed (modes 1 to 2) a flexed upstroke uses up to 25% less power than a fully extended one",
        &["cruise", "cruise-extended"],
        |s| saving_text(s, &savings(s, "cruise-extended")?, 10.0),
    ),
    (
        "Hover: the optimal upstroke",
        "fully extended (E = 1), elevation amplitude at its bound",
        &["cruise"],
        |s| at_speed(s.cruise(), 0.0).map(describe),
    ),
    (
        "Hover without the frequency ceiling: cost of a flexed upstroke",
        "flexed-upstroke solutions above 12 Hz cost about 20% more than the global solution",
        &["hover-unbounded"],
        hover_flexed_cost,
    ),
    (
        "Climb at 4 m/s: what changes with climb angle",
        "only stroke plane, frequency and pronation; fully extended wing, elevation amplitude at its bound",
        &["climb"],
        climb_ranges,
    ),
    (
        "Climb: stroke plane against climb angle",
        "stroke plane rises almost linearly with climb angle; from the horizontal it is shallower at steep climb and descent",
        &["climb"],
        climb_stroke_plane,
    ),
    (
        "Cost of vertical transport against climb angle",
        "the least cost falls as the climb steepens",
        &["climb-cost"],
        climb_cost,
    ),
    (
        "Power of the least-cost 60° climb over minimum-power cruise",
        "more than five times",
        &["climb-cost", "cruise"],
        steep_climb_over_cruise,
    ),
];

/// Builds every row from what is in the database.
pub fn rows(sweeps: &HashMap<String, Vec<SolutionPoint>>) -> Vec<Row> {
    let sweeps = Sweeps(sweeps);
    ROWS.iter()
        .map(|&(quantity, paper, needs, value)| {
            let missing: Vec<&str> = needs
                .iter()
                .copied()
                .filter(|n| sweeps.get(n).is_none())
                .collect();
            let (program, filled) = if !missing.is_empty() {
                let names: Vec<String> = missing.iter().map(|m| format!("`{m}`")).collect();
                (
                    format!("not run (sweep {} not in the database)", names.join(", ")),
                    false,
                )
            } else {
                match value(&sweeps) {
                    Some(v) => (v, true),
                    None => (
                        "not available (no converged run where needed)".to_string(),
                        false,
                    ),
                }
            };
            Row {
                quantity: quantity.to_string(),
                paper: paper.to_string(),
                program,
                filled,
            }
        })
        .collect()
}

/// The least power of the cruise curve and its speed.
fn minimum_power(s: &Sweeps) -> Option<String> {
    PowerCurve::new(power_curve(s.cruise()))
        .cheapest()
        .map(|(v, p)| format!("{p:.2} W at {v} m/s"))
}

/// The cheapest run of `mode` at the cruise curve's minimum-power speed.
fn mode_at_minimum(s: &Sweeps, mode: Mode) -> Option<String> {
    let (v, found) = modes::at_minimum(s.cruise(), mode)?;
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
}

/// Where the cruise curve's global solution jumps: in extension, stroke plane or frequency.
fn mode_switches(s: &Sweeps) -> Option<String> {
    use crate::optimise::Variable::{ExtensionAmplitude, Frequency, StrokePlane};
    let mut g: Vec<&SolutionPoint> = globals(s.cruise());
    g.sort_by(|a, b| a.speed_mps.total_cmp(&b.speed_mps));
    let jump = |w: &[&SolutionPoint], variable, by: f64| {
        (w[1].value(variable) - w[0].value(variable)).abs() > by
    };
    let switches: Vec<String> = g
        .windows(2)
        .filter(|w| {
            jump(w, ExtensionAmplitude, 0.2)
                || jump(w, StrokePlane, 15.0)
                || jump(w, Frequency, 1.5)
        })
        .map(|w| format!("{}–{} m/s", w[0].speed_mps, w[1].speed_mps))
        .collect();
    Some(if switches.is_empty() {
        "no jump".to_string()
    } else {
        format!("{} jumps: {}", switches.len(), switches.join(", "))
    })
}

/// Savings of the free optimum relative to sweep `control`, per speed: `1 - P_free/P_control`.
fn savings(s: &Sweeps, control: &str) -> Option<Vec<(f64, f64)>> {
    let free: HashMap<String, f64> = power_curve(s.cruise())
        .into_iter()
        .map(|(v, p)| (format!("{v}"), p))
        .collect();
    let saved: Vec<(f64, f64)> = power_curve(s.get(control)?)
        .into_iter()
        .filter_map(|(v, p)| free.get(&format!("{v}")).map(|f| (v, 1.0 - f / p)))
        .collect();
    (!saved.is_empty()).then_some(saved)
}

/// The largest saving at or below `below` m/s, and over the whole sweep.
fn saving_text(s: &Sweeps, saved: &[(f64, f64)], below: f64) -> Option<String> {
    let largest = |below: f64| {
        saved
            .iter()
            .copied()
            .filter(|x| x.0 <= below)
            .max_by(|a, b| a.1.total_cmp(&b.1))
    };
    let (v, x) = largest(below)?;
    let (va, xa) = largest(f64::INFINITY)?;
    Some(format!(
        "up to {:.0}% less at or below {below} m/s (at {v} m/s); over the whole sweep up to {:.0}% (at {va} m/s); the control converges at {} of {} speeds",
        100.0 * x,
        100.0 * xa,
        saved.len(),
        power_curve(s.cruise()).len()
    ))
}

/// Unbounded hover: the global solution beside the cheapest flexed upstroke above the paper's
/// 12 Hz (and the cheapest flexed one at any frequency where it is another).
fn hover_flexed_cost(s: &Sweeps) -> Option<String> {
    use crate::optimise::Variable::Frequency;
    let points = s.get("hover-unbounded")?;
    let global = globals(points).into_iter().next()?;
    const CLAIM_HZ: f64 = modes::HOVER_FLEX_CLAIM_HZ;
    let cheapest = |above_hz: f64| {
        points
            .iter()
            .filter(|p| modes::is_flexed(p) && p.value(Frequency) > above_hz)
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
        None => text += &format!("; no converged flexed-upstroke solution above {CLAIM_HZ} Hz"),
    }
    if let Some(f) = cheapest(f64::NEG_INFINITY).filter(|f| f.value(Frequency) <= CLAIM_HZ) {
        text += &format!(
            "; cheapest flexed at any frequency {}: {:+.0}%",
            describe(f),
            extra(f)
        );
    }
    Some(text)
}

/// Climb at 4 m/s: the range of each variable over the climb angles.
fn climb_ranges(s: &Sweeps) -> Option<String> {
    use crate::optimise::Variable::{self, *};
    let mut g = globals(s.get("climb")?);
    g.sort_by(|a, b| a.climb_deg.total_cmp(&b.climb_deg));
    let range = |v: Variable| {
        let (lo, hi) = g
            .iter()
            .map(|p| p.value(v))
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
        range(ExtensionAmplitude),
        range(ElevationAmplitude),
        range(Frequency),
        range(PronationAmplitude),
        range(StrokePlane)
    ))
}

/// The stroke plane at the steepest descent, level flight and the steepest climb.
fn climb_stroke_plane(s: &Sweeps) -> Option<String> {
    use crate::optimise::Variable::StrokePlane;
    let mut g = globals(s.get("climb")?);
    g.sort_by(|a, b| a.climb_deg.total_cmp(&b.climb_deg));
    let show = |p: &&SolutionPoint| {
        format!(
            "{}°: γ {:.1}°, from horizontal {:.1}°",
            p.climb_deg,
            p.value(StrokePlane),
            stroke_plane_from_horizontal_deg(p.value(StrokePlane), p.climb_deg)
        )
    };
    let picks: Vec<String> = [g.first(), g.iter().find(|p| p.climb_deg == 0.0), g.last()]
        .into_iter()
        .flatten()
        .map(show)
        .collect();
    Some(picks.join("; "))
}

/// The least cost of vertical transport at each climb angle, and whether it falls throughout.
fn climb_cost(s: &Sweeps) -> Option<String> {
    let optima = climb_optima(s.get("climb-cost")?);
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
}

/// The least-cost 60° climb's power over the cruise curve's least power.
fn steep_climb_over_cruise(s: &Sweeps) -> Option<String> {
    let steep = climb_optima(s.get("climb-cost")?)
        .into_iter()
        .find(|o| o.climb_deg == 60.0)?;
    let min = power_curve(s.cruise())
        .into_iter()
        .map(|p| p.1)
        .fold(f64::INFINITY, f64::min);
    Some(format!(
        "{:.1} times ({:.1} W over {:.2} W)",
        steep.power_w / min,
        steep.power_w,
        min
    ))
}

/// Loads the paper's sweeps that are in the database.
pub async fn load_paper_sweeps(
    store: &Store,
) -> crate::Result<HashMap<String, Vec<SolutionPoint>>> {
    load_paper_sweeps_in(store, PowerMode::Point).await
}

/// The paper's sweeps in the power formulation `power` that are in the database, under the
/// paper sweep's name: each one itself where it stores that power, or else its twin
/// ([`crate::stored::in_formulation`], by what the two store, never by their names).
pub async fn load_paper_sweeps_in(
    store: &Store,
    power: PowerMode,
) -> crate::Result<HashMap<String, Vec<SolutionPoint>>> {
    let mut out = HashMap::new();
    for (name, stored) in paper_sweeps_in(store, power).await? {
        out.insert(name.to_string(), load_solutions(store, &stored.name).await?);
    }
    Ok(out)
}

/// The stored sweep of each paper sweep in the power formulation `power`, where there is one.
pub async fn paper_sweeps_in(
    store: &Store,
    power: PowerMode,
) -> crate::Result<Vec<(&'static str, crate::store::StoredSweep)>> {
    let sweeps = store.sweeps().await?;
    Ok(PAPER_SWEEPS
        .iter()
        .filter_map(|&name| {
            let paper = sweeps.iter().find(|s| s.name == name)?;
            let found = crate::stored::in_formulation(paper, power, &sweeps)?;
            Some((name, found.clone()))
        })
        .collect())
}

/// The model configuration closest to real pigeons (report/validation.md), for a column of its
/// own in the conclusions table.
#[derive(Debug, Clone)]
pub struct Closest {
    /// What it is (configuration and formulation).
    pub label: String,
    /// Its sweep's runs under the paper sweep's name it stands in for (`cruise`).
    pub sweeps: HashMap<String, Vec<SolutionPoint>>,
}

/// The whole report as Markdown; `coverage` says how far each sweep in the database has run;
/// `closest`, where given, adds its column to the conclusions table.
pub fn markdown(
    sweeps: &HashMap<String, Vec<SolutionPoint>>,
    coverage: &[SweepStatus],
    bird: &Bird,
    closest: Option<&Closest>,
) -> String {
    let rows = rows(sweeps);
    let closest_rows = closest.map(|c| (c.label.as_str(), self::rows(&c.sweeps)));
    let mut md = String::new();
    let _ = writeln!(md, "# Parslew (2015) and wingbeat, side by side\n");
    let _ = writeln!(
        md,
        "Generated by `wingbeat report` from the sweeps in the database ({} of {} rows filled).\n",
        rows.iter().filter(|r| r.filled).count(),
        rows.len()
    );
    coverage_table(&mut md, coverage);
    comparison_table(&mut md, &rows, closest_rows.as_ref());
    differences(&mut md);
    peers(&mut md, sweeps, bird);
    md
}

/// How far each of the paper's sweeps has run.
fn coverage_table(md: &mut String, coverage: &[SweepStatus]) {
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
}

/// The paper's numbers beside the program's, one row each, and beside them the configuration
/// closest to real pigeons where given (its rows from its level-flight sweep; "-" where a row
/// needs a sweep it has no twin of, or a speed it did not solve).
fn comparison_table(md: &mut String, rows: &[Row], closest: Option<&(&str, Vec<Row>)>) {
    let _ = writeln!(md);
    match closest {
        Some((label, _)) => {
            let _ = writeln!(
                md,
                "| quantity | paper | wingbeat | closest to pigeons: {label} (report/validation.md) |\n|---|---|---|---|"
            );
        }
        None => {
            let _ = writeln!(md, "| quantity | paper | wingbeat |\n|---|---|---|");
        }
    }
    for (i, r) in rows.iter().enumerate() {
        let extra = closest.map_or(String::new(), |(_, c)| {
            let cell = c
                .get(i)
                .filter(|c| c.filled)
                .map_or("-".to_string(), |c| c.program.replace('|', "/"));
            format!(" {cell} |")
        });
        let _ = writeln!(
            md,
            "| {} | {} | {} |{extra}",
            r.quantity,
            r.paper,
            r.program.replace('|', "/")
        );
    }
}

/// Why the program's numbers are not the paper's.
fn differences(md: &mut String) {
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
}

/// Pennycuick's classic power curve for the same bird beside the program's.
fn peers(md: &mut String, sweeps: &HashMap<String, Vec<SolutionPoint>>, bird: &Bird) {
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
    if let Some(&(v, p)) = PowerCurve::new(curve.iter().copied()).cheapest() {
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
}
