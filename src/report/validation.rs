//! The validation against real pigeons (`wingbeat report --only validation`,
//! report/validation.md): the pigeon's power-optimal wingbeat against speed with each of the
//! model's ingredients beyond the paper switched on alone and then all together, in both power
//! formulations (`sweeps/validation/`), beside what pigeons are measured to do
//! (`data/pigeon-measurements.csv`, every value with its source), and which predictions fall
//! inside the measured ranges.

use crate::optimise::Variable;
use crate::report::curve::PowerCurve;
use crate::report::figures::{SolutionPoint, globals, load_solutions};
use crate::report::table_head;
use crate::store::Store;
use crate::sweep::SweepDefinition;
use std::fmt::Write;
use wingbeat_physics::PowerMode;

/// The measured values, as shipped in `data/pigeon-measurements.csv` (read at build time, so
/// the binary needs no file beside it).
pub const MEASUREMENTS_CSV: &str = include_str!("../../data/pigeon-measurements.csv");

/// A measured quantity the validation compares (the CSV's `quantity` column).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Wingbeat frequency, Hz, over a range of speeds.
    WingbeatFrequency,
    /// The wings' aerodynamic power per kilogram of body mass, W/kg, at one speed.
    AerodynamicPowerPerBodyMass,
    /// The speed of least power, m/s.
    MinimumPowerSpeed,
    /// The most power the bird can keep up, W, over the speeds it flies level continuously.
    MaximumContinuousPower,
    /// The share of work stored elastically (an input of the `elastic` column, not a prediction).
    ElasticStorageShare,
}

impl Quantity {
    /// Every quantity, in the CSV's order.
    pub const ALL: [Quantity; 5] = [
        Self::WingbeatFrequency,
        Self::AerodynamicPowerPerBodyMass,
        Self::MinimumPowerSpeed,
        Self::MaximumContinuousPower,
        Self::ElasticStorageShare,
    ];

    /// The CSV's name of it.
    pub fn name(self) -> &'static str {
        match self {
            Self::WingbeatFrequency => "wingbeat_frequency",
            Self::AerodynamicPowerPerBodyMass => "aerodynamic_power_per_body_mass",
            Self::MinimumPowerSpeed => "minimum_power_speed",
            Self::MaximumContinuousPower => "maximum_continuous_power",
            Self::ElasticStorageShare => "elastic_storage_share",
        }
    }

    fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|q| q.name() == name)
    }
}

/// One measured value (a row of the CSV).
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// What was measured.
    pub quantity: Quantity,
    /// The flight speeds it holds for, m/s (`None` where it is not tied to a speed).
    pub speeds_mps: Option<(f64, f64)>,
    /// Lower value (equal to `high` for a single value).
    pub low: f64,
    /// Upper value.
    pub high: f64,
    /// Unit of `low` and `high`.
    pub unit: String,
    /// Body mass of the birds measured, kg, where the comparison needs it.
    pub body_mass_kg: Option<f64>,
    /// Short citation; the CSV's comments give the full one.
    pub source: String,
}

impl Measurement {
    /// The value or range as text, with its unit.
    pub fn value_text(&self) -> String {
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        if self.low == self.high {
            format!("{}{unit}", self.low)
        } else {
            format!("{} to {}{unit}", self.low, self.high)
        }
    }

    fn speeds_text(&self) -> String {
        match self.speeds_mps {
            Some((a, b)) if a == b => format!("{a} m/s"),
            Some((a, b)) => format!("{a} to {b} m/s"),
            None => "-".into(),
        }
    }
}

/// The shipped measurements; an unknown quantity, a missing or non-numeric value, or a
/// repeated quantity is an error naming the line.
pub fn measurements() -> Result<Vec<Measurement>, String> {
    parse_measurements(MEASUREMENTS_CSV)
}

fn parse_measurements(text: &str) -> Result<Vec<Measurement>, String> {
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let mut out: Vec<Measurement> = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| format!("data/pigeon-measurements.csv: {e}"))?;
        let line = record.position().map_or(0, |p| p.line());
        let field = |i: usize| record.get(i).unwrap_or("").trim();
        let at = |what: &str| format!("data/pigeon-measurements.csv line {line}: {what}");
        let number = |i: usize, key: &str| -> Result<Option<f64>, String> {
            let text = field(i);
            if text.is_empty() {
                return Ok(None);
            }
            text.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .map(Some)
                .ok_or_else(|| at(&format!("`{key}` = `{text}` is not a number")))
        };
        let quantity = Quantity::parse(field(0)).ok_or_else(|| {
            let names: Vec<&str> = Quantity::ALL.iter().map(|q| q.name()).collect();
            at(&format!(
                "unknown quantity `{}`; allowed {}",
                field(0),
                names.join(", ")
            ))
        })?;
        if out.iter().any(|m| m.quantity == quantity) {
            return Err(at(&format!("`{}` is listed twice", quantity.name())));
        }
        let speeds_mps = match (number(1, "speed_low_mps")?, number(2, "speed_high_mps")?) {
            (Some(a), Some(b)) => Some((a, b)),
            (None, None) => None,
            _ => return Err(at("give both speeds or neither")),
        };
        let (Some(low), Some(high)) = (number(3, "low")?, number(4, "high")?) else {
            return Err(at("`low` and `high` are required"));
        };
        if low > high {
            return Err(at(&format!("`low` {low} is above `high` {high}")));
        }
        out.push(Measurement {
            quantity,
            speeds_mps,
            low,
            high,
            unit: field(5).to_string(),
            body_mass_kg: number(6, "body_mass_kg")?,
            source: field(7).to_string(),
        });
    }
    Ok(out)
}

/// One configuration of the model: the paper's, one ingredient beyond it, or all of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Configuration {
    /// The key in the sweep's name, `validation-<key>` (and `-distributed`).
    pub key: &'static str,
    /// What it switches on.
    pub label: &'static str,
}

/// The configurations, in the report's column order: the paper's first (the yardstick), each
/// ingredient alone, then all together.
pub const CONFIGURATIONS: [Configuration; 7] = [
    Configuration {
        key: "paper",
        label: "paper",
    },
    Configuration {
        key: "high-angle",
        label: "pigeon-wing polar",
    },
    Configuration {
        key: "wake",
        label: "time-resolved wake",
    },
    Configuration {
        key: "elastic",
        label: "elastic 0.08",
    },
    Configuration {
        key: "wing-mass",
        label: "measured wing mass",
    },
    Configuration {
        key: "all",
        label: "all together",
    },
    Configuration {
        key: "asymmetry",
        label: "free asymmetry",
    },
];

/// The power formulations, in the report's order.
pub const FORMULATIONS: [PowerMode; 2] = [PowerMode::Point, PowerMode::Distributed];

/// The sweep of `configuration` in `power` as sweeps/validation names its file:
/// `validation-<key>` in the paper's formulation, `validation-<key>-distributed` in the other.
/// The report labels each by the power it stores, not by its name.
pub fn sweep_name(configuration: &Configuration, power: PowerMode) -> String {
    match power {
        PowerMode::Point => format!("validation-{}", configuration.key),
        PowerMode::Distributed => format!("validation-{}-distributed", configuration.key),
    }
}

/// Whether `name` is one of the validation's sweeps as sweeps/validation names them.
pub fn is_validation_sweep(name: &str) -> bool {
    CONFIGURATIONS
        .iter()
        .any(|c| FORMULATIONS.iter().any(|&f| sweep_name(c, f) == name))
}

/// One validation sweep as loaded: its global run at each speed, in speed order.
#[derive(Debug, Clone)]
pub struct Curve {
    /// Which configuration.
    pub configuration: Configuration,
    /// The stored sweep's name.
    pub sweep: String,
    /// Its power formulation as it stores it (`point` or `distributed`).
    pub formulation: &'static str,
    /// The global run of each speed solved, speed order.
    pub globals: Vec<SolutionPoint>,
    /// The bird's body mass, kg.
    pub body_mass_kg: f64,
    /// The frequency's lower bound, Hz (to say where the optimum sits on it).
    pub frequency_floor_hz: f64,
}

impl Curve {
    /// The global run at `speed`, if solved.
    pub fn at(&self, speed_mps: f64) -> Option<&SolutionPoint> {
        self.globals
            .iter()
            .find(|p| (p.speed_mps - speed_mps).abs() < 1e-9)
    }

    fn within(&self, (a, b): (f64, f64)) -> Vec<&SolutionPoint> {
        self.globals
            .iter()
            .filter(|p| p.speed_mps >= a - 1e-9 && p.speed_mps <= b + 1e-9)
            .collect()
    }

    /// The speed of least power between the solved speeds, with that power
    /// ([`PowerCurve::vertex`]).
    pub fn minimum_power(&self) -> Option<(f64, f64)> {
        PowerCurve::new(&self.globals).vertex()
    }
}

/// The validation sweeps in the database, in configuration then formulation order.
pub async fn load_curves(store: &Store) -> crate::Result<Vec<Curve>> {
    let mut out = Vec::new();
    for configuration in CONFIGURATIONS {
        for power in FORMULATIONS {
            let Some(stored) = store.find_sweep(&sweep_name(&configuration, power)).await? else {
                continue;
            };
            let definition = SweepDefinition::from_canonical_json(&stored.definition_json)?;
            let mut points: Vec<SolutionPoint> =
                globals(&load_solutions(store, &stored.name).await?)
                    .into_iter()
                    .cloned()
                    .collect();
            points.sort_by(|a, b| a.speed_mps.total_cmp(&b.speed_mps));
            out.push(Curve {
                configuration,
                sweep: stored.name.clone(),
                formulation: definition.model.power.name(),
                globals: points,
                body_mass_kg: definition.bird.body_mass_kg,
                frequency_floor_hz: definition.problem.lower[Variable::Frequency.index()],
            });
        }
    }
    Ok(out)
}

/// One prediction held against one measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// What is compared.
    pub what: String,
    /// The predicted value as text.
    pub predicted: String,
    /// Whether it falls inside the measured range (`None` where the sweep lacks the speeds).
    pub inside: Option<bool>,
    /// How far outside, as a fraction of the nearest measured bound (0 inside).
    pub distance: f64,
}

/// How far `value` lies outside `[low, high]`, relative to the bound it passes.
fn outside(value: f64, low: f64, high: f64) -> f64 {
    if value < low {
        (low - value) / low.abs().max(1e-12)
    } else if value > high {
        (value - high) / high.abs().max(1e-12)
    } else {
        0.0
    }
}

fn find(measured: &[Measurement], quantity: Quantity) -> Option<&Measurement> {
    measured.iter().find(|m| m.quantity == quantity)
}

/// Frequencies of `points` against the measured range: inside when every one is.
fn frequency_check(what: String, points: &[&SolutionPoint], m: &Measurement, floor: f64) -> Check {
    let f: Vec<f64> = points
        .iter()
        .map(|p| p.value(Variable::Frequency))
        .collect();
    if f.is_empty() {
        return missing(what);
    }
    let (lo, hi) = f
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let on_floor = f.iter().all(|&x| (x - floor).abs() < 1e-3);
    let predicted = match (lo == hi, on_floor) {
        (_, true) => format!("{lo:.2} Hz (the floor)"),
        (true, false) => format!("{lo:.2} Hz"),
        (false, false) => format!("{lo:.2} to {hi:.2} Hz"),
    };
    let distance = f
        .iter()
        .map(|&x| outside(x, m.low, m.high))
        .fold(0.0, f64::max);
    judged(what, predicted, distance)
}

/// The speeds over which Tobalske & Dial (1996) saw the pigeon's wingbeat frequency not change
/// appreciably (their wind tunnel's 6 to 20 m/s; data/pigeon-measurements.csv's comments).
const CONSTANT_FREQUENCY_SPEEDS_MPS: (f64, f64) = (6.0, 20.0);

/// A check whose prediction lies `distance` outside the measured range (0 inside).
fn judged(what: String, predicted: String, distance: f64) -> Check {
    Check {
        what,
        predicted,
        inside: Some(distance == 0.0),
        distance,
    }
}

fn missing(what: String) -> Check {
    Check {
        what,
        predicted: "not solved".into(),
        inside: None,
        distance: 0.0,
    }
}

/// Every check of `curve` against the measurements.
pub fn checks(curve: &Curve, measured: &[Measurement]) -> Vec<Check> {
    let mut out = Vec::new();
    if let Some(m) = find(measured, Quantity::WingbeatFrequency) {
        let speeds = m.speeds_mps.unwrap_or((0.0, f64::INFINITY));
        out.push(frequency_check(
            format!(
                "frequency at {} ({}, {})",
                m.speeds_text(),
                m.value_text(),
                m.source
            ),
            &curve.within(speeds),
            m,
            curve.frequency_floor_hz,
        ));
        out.push(frequency_check(
            format!(
                "frequency at {} to {} m/s (the same range; Tobalske & Dial 1996: no appreciable change with speed)",
                CONSTANT_FREQUENCY_SPEEDS_MPS.0, CONSTANT_FREQUENCY_SPEEDS_MPS.1
            ),
            &curve.within(CONSTANT_FREQUENCY_SPEEDS_MPS),
            m,
            curve.frequency_floor_hz,
        ));
    }
    if let Some(m) = find(measured, Quantity::AerodynamicPowerPerBodyMass) {
        let what = format!(
            "power per kg of body mass at {} ({}, {})",
            m.speeds_text(),
            m.value_text(),
            m.source
        );
        let speed = m.speeds_mps.map_or(f64::NAN, |s| s.0);
        out.push(match curve.at(speed) {
            Some(p) => {
                let value = p.power_w / curve.body_mass_kg;
                judged(
                    what,
                    format!("{value:.1} W/kg"),
                    outside(value, m.low, m.high),
                )
            }
            None => missing(what),
        });
    }
    if let Some(m) = find(measured, Quantity::MinimumPowerSpeed) {
        let what = format!("minimum-power speed ({}, {})", m.value_text(), m.source);
        out.push(match curve.minimum_power() {
            Some((v, p)) => judged(
                what,
                format!("{v:.1} m/s ({p:.2} W)"),
                outside(v, m.low, m.high),
            ),
            None => missing(what),
        });
    }
    if let Some(m) = find(measured, Quantity::MaximumContinuousPower) {
        // Per kilogram, so that a bird of another mass is held to the same specific ceiling.
        let ceiling_w = m.high / m.body_mass_kg.unwrap_or(curve.body_mass_kg) * curve.body_mass_kg;
        let speeds = m.speeds_mps.unwrap_or((0.0, f64::INFINITY));
        let what = format!(
            "power at {} within the maximum continuous power ({}, {})",
            m.speeds_text(),
            m.value_text(),
            m.source
        );
        let points = curve.within(speeds);
        out.push(
            match points.iter().max_by(|a, b| a.power_w.total_cmp(&b.power_w)) {
                Some(worst) => {
                    let distance = outside(worst.power_w, 0.0, ceiling_w);
                    let over: Vec<String> = points
                        .iter()
                        .filter(|p| p.power_w > ceiling_w)
                        .map(|p| p.speed_mps.to_string())
                        .collect();
                    let predicted = if over.is_empty() {
                        format!("at most {:.2} W ({} m/s)", worst.power_w, worst.speed_mps)
                    } else {
                        format!(
                            "up to {:.2} W; above it at {} m/s",
                            worst.power_w,
                            over.join(", ")
                        )
                    };
                    judged(what, predicted, distance)
                }
                None => missing(what),
            },
        );
    }
    out
}

/// Checks inside, and the summed distance outside.
fn score(checks: &[Check]) -> (usize, f64) {
    (
        checks.iter().filter(|c| c.inside == Some(true)).count(),
        checks.iter().map(|c| c.distance).sum(),
    )
}

/// Of curves with their checks, the one closest to the measurements: the most checks inside,
/// then the least summed distance outside them (the first of equals).
fn closest_of<'a, 'b>(judged: &'b [(&'a Curve, Vec<Check>)]) -> Option<(&'a Curve, &'b [Check])> {
    judged
        .iter()
        .map(|(curve, checks)| (*curve, checks.as_slice(), score(checks)))
        .min_by(|a, b| (b.2).0.cmp(&(a.2).0).then((a.2).1.total_cmp(&(b.2).1)))
        .map(|(curve, checks, _)| (curve, checks))
}

/// The curve closest to the measurements ([`checks`] of each, then as the report ranks them).
/// `None` without a curve.
pub fn closest<'a>(curves: &'a [Curve], measured: &[Measurement]) -> Option<&'a Curve> {
    let judged: Vec<(&Curve, Vec<Check>)> =
        curves.iter().map(|c| (c, checks(c, measured))).collect();
    closest_of(&judged).map(|(curve, _)| curve)
}

/// The speeds solved in any curve, ascending.
fn speeds(curves: &[&Curve]) -> Vec<f64> {
    let mut v: Vec<f64> = curves
        .iter()
        .flat_map(|c| c.globals.iter().map(|p| p.speed_mps))
        .collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    v
}

/// A table of one quantity (`value` of a run, `digits` after the point) against speed, one
/// column per configuration of `formulation`.
fn quantity_table(
    md: &mut String,
    curves: &[&Curve],
    title: &str,
    digits: usize,
    value: fn(&SolutionPoint) -> f64,
) {
    let _ = writeln!(md, "\n{title}\n");
    let head: Vec<String> = std::iter::once("speed (m/s)")
        .chain(curves.iter().map(|c| c.configuration.label))
        .map(String::from)
        .collect();
    let _ = writeln!(md, "{}", table_head(&head));
    for v in speeds(curves) {
        let cells: Vec<String> = curves
            .iter()
            .map(|c| {
                c.at(v)
                    .map_or("-".into(), |p| format!("{:.*}", digits, value(p)))
            })
            .collect();
        let _ = writeln!(md, "| {v} | {} |", cells.join(" | "));
    }
}

/// The beat's asymmetry against speed, for each curve whose optima have any (the others keep
/// the paper's 0°, 0° and 0.5).
fn asymmetry_tables(md: &mut String, curves: &[&Curve]) {
    let paper = |p: &SolutionPoint| crate::optimise::has_paper_asymmetry(&p.variables);
    for curve in curves.iter().filter(|c| !c.globals.iter().all(paper)) {
        let _ = writeln!(
            md,
            "\nThe beat's asymmetry, {} (the other configurations keep the paper's 0°, 0° and 0.5):\n",
            curve.configuration.label
        );
        let head = [
            "speed (m/s)",
            "elevation offset (deg)",
            "pronation offset (deg)",
            "downstroke share",
        ]
        .map(String::from);
        let _ = writeln!(md, "{}", table_head(&head));
        for p in &curve.globals {
            let _ = writeln!(
                md,
                "| {} | {:.1} | {:.1} | {:.3} |",
                p.speed_mps,
                p.value(Variable::ElevationOffset),
                p.value(Variable::PronationOffset),
                p.value(Variable::DownstrokeShare)
            );
        }
    }
}

/// What an ingredient does to the paper's optimum at the slow and the cruise speed.
fn moves_table(md: &mut String, curves: &[&Curve], slow: f64, cruise: f64) {
    let Some(paper) = curves.iter().find(|c| c.configuration.key == "paper") else {
        return;
    };
    let _ = writeln!(
        md,
        "\n| switched on | power at {slow} m/s (W) | power at {cruise} m/s (W) | frequency at {slow} m/s (Hz) | frequency at {cruise} m/s (Hz) | extension at {cruise} m/s | minimum-power speed (m/s) |\n|---|---|---|---|---|---|---|"
    );
    let power = |c: &Curve, v: f64| c.at(v).map(|p| p.power_w);
    let variable = |c: &Curve, v: f64, var: Variable| c.at(v).map(|p| p.value(var));
    let relative = |new: Option<f64>, old: Option<f64>, digits: usize| match (new, old) {
        (Some(n), Some(o)) => format!("{n:.digits$} ({:+.0}%)", 100.0 * (n / o - 1.0)),
        (Some(n), None) => format!("{n:.digits$}"),
        _ => "-".into(),
    };
    let absolute = |new: Option<f64>, old: Option<f64>, digits: usize| match (new, old) {
        (Some(n), Some(o)) => format!("{n:.digits$} ({:+.digits$})", n - o),
        (Some(n), None) => format!("{n:.digits$}"),
        _ => "-".into(),
    };
    for c in curves {
        let vmp = c.minimum_power().map(|m| m.0);
        let base_vmp = paper.minimum_power().map(|m| m.0);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} |",
            c.configuration.label,
            relative(power(c, slow), power(paper, slow), 2),
            relative(power(c, cruise), power(paper, cruise), 2),
            absolute(
                variable(c, slow, Variable::Frequency),
                variable(paper, slow, Variable::Frequency),
                2
            ),
            absolute(
                variable(c, cruise, Variable::Frequency),
                variable(paper, cruise, Variable::Frequency),
                2
            ),
            absolute(
                variable(c, cruise, Variable::ExtensionAmplitude),
                variable(paper, cruise, Variable::ExtensionAmplitude),
                2
            ),
            absolute(vmp, base_vmp, 1),
        );
    }
}

/// An ingredient whose power stays within this fraction of the paper's at every speed is said
/// to move nothing.
const UNMOVED_FRACTION: f64 = 0.005;

/// The ingredients of `curves` whose power stays within [`UNMOVED_FRACTION`] of the paper
/// model's at every speed both solved.
fn unmoved(curves: &[&Curve]) -> Vec<&'static str> {
    let Some(paper) = curves.iter().find(|c| c.configuration.key == "paper") else {
        return Vec::new();
    };
    curves
        .iter()
        .filter(|c| c.configuration.key != "paper" && !c.globals.is_empty())
        .filter(|c| {
            c.globals.iter().all(|p| {
                paper
                    .at(p.speed_mps)
                    .is_none_or(|q| (p.power_w / q.power_w - 1.0).abs() <= UNMOVED_FRACTION)
            })
        })
        .map(|c| c.configuration.label)
        .collect()
}

/// The cruise speed of the comparison (the power-per-kilogram measurement's) and the cruise one.
const CRUISE_SPEED_MPS: f64 = 14.0;

/// The report, from the curves in the database and the measurements.
pub fn markdown(curves: &[Curve], measured: &[Measurement]) -> String {
    let mut md = String::new();
    measured_section(&mut md, measured);
    if curves.is_empty() {
        let _ = writeln!(
            md,
            "\nNo validation sweep is in the database: run `scripts/reproduce-paper` (or `wingbeat sweep run` on each file of `sweeps/validation/`)."
        );
        return md;
    }
    let slow = find(measured, Quantity::AerodynamicPowerPerBodyMass)
        .and_then(|m| m.speeds_mps)
        .map_or(4.46, |s| s.0);
    for formulation in FORMULATIONS.map(PowerMode::name) {
        let these: Vec<&Curve> = curves
            .iter()
            .filter(|c| c.formulation == formulation)
            .collect();
        if !these.is_empty() {
            predictions_section(&mut md, formulation, &these, slow);
        }
    }
    let judged: Vec<(&Curve, Vec<Check>)> =
        curves.iter().map(|c| (c, checks(c, measured))).collect();
    checks_section(&mut md, &judged);
    md
}

/// The report's head and its table of what pigeons do.
fn measured_section(md: &mut String, measured: &[Measurement]) {
    let _ = writeln!(md, "# The model against real pigeons\n");
    let _ = writeln!(
        md,
        "Generated by `wingbeat report --only validation` from the sweeps in `sweeps/validation/` (the pigeon in level flight, 243 starts per speed; each ingredient beyond the paper switched on alone, then all together, then the beat's asymmetry (its elevation and pronation offsets and its downstroke's share) freed on the paper's model with 243 Sobol starts, in the paper's point-mass power and in the energy-consistent distributed power; docs/model.md gives each ingredient's model and source) and the measured values of `data/pigeon-measurements.csv`. Every prediction is the global optimum of its speed; the frequency's bounds are the paper's 3 to 9 Hz.\n"
    );
    let _ = writeln!(md, "## What pigeons do\n");
    let _ = writeln!(
        md,
        "| quantity | speeds | measured | birds' mass (kg) | source |\n|---|---|---|---|---|"
    );
    for m in measured {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            m.quantity.name(),
            m.speeds_text(),
            m.value_text(),
            m.body_mass_kg.map_or("-".into(), |v| v.to_string()),
            m.source
        );
    }
    let _ = writeln!(
        md,
        "\nThe power per kilogram is the wings' aerodynamic power from pressure maps while the wings carried 74.5% of the weight; the model's is its whole mechanical power (aerodynamic and inertial) holding all of it. Pennycuick's minimum-power speed and continuous power are estimates from wind-tunnel measurements and helicopter theory. The two disagree at slow speed: Usherwood's pigeons, flying short hops between perches, spent about twice the continuous ceiling per kilogram that Pennycuick estimates, so a prediction at 4.46 m/s cannot be inside both. The elastic share is the `elastic` column's input, not a prediction. The CSV's comments cite each source in full."
    );
}

/// One formulation's predictions against speed and what each ingredient moves.
fn predictions_section(md: &mut String, formulation: &str, curves: &[&Curve], slow: f64) {
    let _ = writeln!(md, "\n## Predictions, {formulation} power");
    quantity_table(md, curves, "Mean mechanical power (W):", 2, |p| p.power_w);
    quantity_table(md, curves, "Wingbeat frequency (Hz):", 2, |p| {
        p.value(Variable::Frequency)
    });
    quantity_table(md, curves, "Elevation amplitude (deg):", 1, |p| {
        p.value(Variable::ElevationAmplitude)
    });
    quantity_table(md, curves, "Upstroke extension amplitude E:", 2, |p| {
        p.value(Variable::ExtensionAmplitude)
    });
    asymmetry_tables(md, curves);
    let _ = writeln!(
        md,
        "\n### What each ingredient moves, {formulation} power\n\nEach against the paper's model in the same formulation (the change in brackets)."
    );
    moves_table(md, curves, slow, CRUISE_SPEED_MPS);
    let unmoved = unmoved(curves);
    if !unmoved.is_empty() {
        let _ = writeln!(
            md,
            "\nWithin {:.1}% of the paper's power at every speed: {}.",
            100.0 * UNMOVED_FRACTION,
            unmoved.join(", ")
        );
    }
}

/// Every curve's checks, inside or outside, what falls inside each, and the closest curve.
fn checks_section(md: &mut String, judged: &[(&Curve, Vec<Check>)]) {
    let _ = writeln!(md, "\n## Inside the measured ranges or not\n");
    let Some((_, first)) = judged.first() else {
        return;
    };
    let whats: Vec<&str> = first.iter().map(|c| c.what.as_str()).collect();
    let head: Vec<String> = ["configuration", "power"]
        .into_iter()
        .chain(whats.iter().copied())
        .chain(["inside"])
        .map(String::from)
        .collect();
    let _ = writeln!(md, "{}", table_head(&head));
    for (c, found) in judged {
        let cells: Vec<String> = found
            .iter()
            .map(|k| match k.inside {
                Some(true) => format!("{} (inside)", k.predicted),
                Some(false) => format!("{} (outside)", k.predicted),
                None => k.predicted.clone(),
            })
            .collect();
        let (n, _) = score(found);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {n} of {} |",
            c.configuration.label,
            c.formulation,
            cells.join(" | "),
            found.len()
        );
    }
    let _ = writeln!(md);
    for (i, what) in whats.iter().enumerate() {
        let inside: Vec<String> = judged
            .iter()
            .filter(|(_, k)| k[i].inside == Some(true))
            .map(|(c, _)| format!("{} ({})", c.configuration.label, c.formulation))
            .collect();
        let nearest = judged
            .iter()
            .map(|(c, k)| (c, &k[i]))
            .filter(|(_, k)| k.inside.is_some())
            .min_by(|a, b| a.1.distance.total_cmp(&b.1.distance));
        let verdict = if inside.is_empty() {
            match nearest {
                Some((c, k)) => format!(
                    "no configuration; the nearest is {} ({}) with {}",
                    c.configuration.label, c.formulation, k.predicted
                ),
                None => "not solved".into(),
            }
        } else {
            inside.join(", ")
        };
        let _ = writeln!(md, "- {what}: inside for {verdict}.");
    }
    if let Some((best, found)) = closest_of(judged) {
        let (n, d) = score(found);
        let _ = writeln!(
            md,
            "\nClosest to the measurements: **{} ({} power)**, {n} of {} checks inside (summed distance outside them {:.0}% of the bounds passed). The paper comparison's conclusions table (report/paper-comparison.md) has a column for it.",
            best.configuration.label,
            best.formulation,
            found.len(),
            100.0 * d
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(speed_mps: f64, frequency_hz: f64, power_w: f64) -> SolutionPoint {
        SolutionPoint {
            speed_mps,
            climb_deg: 0.0,
            variables: crate::optimise::with_paper_asymmetry([
                frequency_hz,
                40.0,
                10.0,
                -20.0,
                0.5,
            ]),
            power_w,
            class: crate::optimise::OptimumClass::Global,
            energy: None,
        }
    }

    fn curve(key: &'static str, points: Vec<SolutionPoint>) -> Curve {
        Curve {
            configuration: *CONFIGURATIONS.iter().find(|c| c.key == key).unwrap(),
            sweep: format!("validation-{key}"),
            formulation: "point",
            globals: points,
            body_mass_kg: 0.4,
            frequency_floor_hz: 3.0,
        }
    }

    #[test]
    fn the_shipped_measurements_parse_with_their_sources() {
        let m = measurements().unwrap();
        assert_eq!(m.len(), Quantity::ALL.len());
        let f = find(&m, Quantity::WingbeatFrequency).unwrap();
        assert_eq!((f.low, f.high, f.speeds_mps), (6.1, 9.6, Some((2.9, 4.9))));
        let p = find(&m, Quantity::MaximumContinuousPower).unwrap();
        assert_eq!((p.high, p.body_mass_kg), (10.5, Some(0.4)));
        assert!(m.iter().all(|m| !m.source.is_empty()));
    }

    #[test]
    fn a_bad_row_is_refused_with_its_line() {
        let header = "quantity,speed_low_mps,speed_high_mps,low,high,unit,body_mass_kg,source\n";
        let err = parse_measurements(&format!("{header}wing_loading,,,1,2,N,,x\n")).unwrap_err();
        assert!(
            err.contains("line 2") && err.contains("wing_loading"),
            "{err}"
        );
        let err =
            parse_measurements(&format!("{header}wingbeat_frequency,1,2,9,x,Hz,,s\n")).unwrap_err();
        assert!(err.contains("`high` = `x`"), "{err}");
        let err =
            parse_measurements(&format!("{header}wingbeat_frequency,1,,6,9,Hz,,s\n")).unwrap_err();
        assert!(err.contains("both speeds"), "{err}");
    }

    #[test]
    fn the_validation_sweeps_are_known_by_name() {
        assert!(is_validation_sweep("validation-wake-distributed"));
        assert!(is_validation_sweep("validation-paper"));
        assert!(!is_validation_sweep("validation-offsets") && !is_validation_sweep("cruise"));
    }

    #[test]
    fn the_minimum_is_the_parabolas_vertex() {
        // Power 5 + (v - 8.4)², sampled at 7, 8, 9 and 10.
        let c = curve(
            "paper",
            [7.0, 8.0, 9.0, 10.0]
                .map(|v: f64| point(v, 5.0, 5.0 + (v - 8.4).powi(2)))
                .to_vec(),
        );
        let (v, p) = c.minimum_power().unwrap();
        assert!(
            (v - 8.4).abs() < 1e-12 && (p - 5.0).abs() < 1e-12,
            "{v} {p}"
        );
    }

    #[test]
    fn checks_say_inside_or_outside_and_the_closest_wins() {
        let m = measurements().unwrap();
        // On the 3 Hz floor, 120 W/kg at 4.46 m/s, least power at 10 m/s, 12 W at 16 m/s.
        let far = curve(
            "paper",
            vec![
                point(4.46, 3.0, 48.0),
                point(8.0, 3.0, 9.0),
                point(10.0, 3.0, 8.0),
                point(16.0, 3.0, 12.0),
            ],
        );
        // 7 Hz everywhere, 20 W at 4.46 m/s (50 W/kg), least power at 8.5 m/s, 10 W at 16 m/s.
        let near = curve(
            "all",
            vec![
                point(4.46, 7.0, 20.0),
                point(8.0, 7.0, 6.25 + 0.25),
                point(9.0, 7.0, 6.25 + 0.25),
                point(16.0, 7.0, 10.0),
            ],
        );
        let k = checks(&far, &m);
        let inside: Vec<Option<bool>> = k.iter().map(|c| c.inside).collect();
        assert_eq!(inside, [Some(false); 5], "{k:?}");
        assert_eq!(k[0].predicted, "3.00 Hz (the floor)");
        assert_eq!(k[2].predicted, "120.0 W/kg");
        assert!(k[4].predicted.contains("above it at 4.46, 16 m/s"), "{k:?}");
        let k = checks(&near, &m);
        // Usherwood's slow-flight power (50 W/kg here) is above Pennycuick's continuous
        // ceiling (26 W/kg), so a curve inside the one is outside the other.
        let inside: Vec<Option<bool>> = k.iter().map(|c| c.inside).collect();
        assert_eq!(
            inside,
            [Some(true), Some(true), Some(true), Some(true), Some(false)],
            "{k:?}"
        );
        let curves = [far, near];
        assert_eq!(closest(&curves, &m).unwrap().configuration.key, "all");
        let md = markdown(&curves, &m);
        assert!(
            md.contains("Closest to the measurements: **all together (point power)**, 4 of 5"),
            "{md}"
        );
        assert!(md.contains("| 4.46 | 48.00 | 20.00 |"), "{md}");
        assert!(!md.contains("Within 0.5% of the paper's power"), "{md}");
        let same = curve("elastic", curves[0].globals.clone());
        let md = markdown(&[curves[0].clone(), same], &m);
        assert!(
            md.contains("Within 0.5% of the paper's power at every speed: elastic 0.08."),
            "{md}"
        );
    }
}
