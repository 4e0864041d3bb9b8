//! The paper's kinematic modes: which runs count as the stiff-wing, flex and fastest near-global
//! modes (one definition, for the comparison's rows, the judged conclusions and the pictures),
//! and the report's two mode figures, drawn from the model: the global solution at the paper's
//! mode speeds (its figure 5g) and the modes at the minimum-power speed (its figure 4).

use crate::optimise::Variable;
use crate::report::drawing::{self, Subject, View};
use crate::report::figures::{SolutionPoint, globals};
use std::fmt::Write;
use wingbeat_physics::{Model, Wingbeat};

/// The extension amplitude at or above which an upstroke counts as fully extended.
pub const EXTENDED: f64 = 0.95;

/// The extension amplitude below which an upstroke counts as flexed.
pub const FLEXED_BELOW: f64 = 0.9;

/// The frequency above which the paper prices a flexed upstroke in hover without the frequency
/// ceiling, Hz.
pub const HOVER_FLEX_CLAIM_HZ: f64 = 12.0;

/// Whether a run's upstroke is fully extended.
pub fn is_extended(p: &SolutionPoint) -> bool {
    p.value(Variable::ExtensionAmplitude) >= EXTENDED
}

/// Whether a run's upstroke is flexed.
pub fn is_flexed(p: &SolutionPoint) -> bool {
    p.value(Variable::ExtensionAmplitude) < FLEXED_BELOW
}

/// Whether a run's elevation amplitude is at its default upper bound (within 0.1°).
pub fn elevation_at_bound(p: &SolutionPoint) -> bool {
    p.value(Variable::ElevationAmplitude) >= Variable::ElevationAmplitude.default_bounds().1 - 0.1
}

/// The speeds of the paper's figure 5g, one for each of its modes 1 to 5, m/s.
pub const PAPER_MODE_SPEEDS_MPS: [f64; 5] = [2.7, 6.4, 9.1, 12.7, 16.1];

/// The figure of the global solution at the paper's mode speeds.
pub const BY_SPEED_FIGURE: &str = "modes-by-speed.svg";
/// The figure of the modes at the minimum-power speed.
pub const AT_MINIMUM_FIGURE: &str = "modes-at-minimum.svg";

/// A kinematic mode the paper names at the minimum-power speed (its figure 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// A fully extended upstroke (`E ≥ 0.95`): the cheapest such run.
    StiffWing,
    /// The wing flexed to about half its length at mid-upstroke at a high frequency
    /// (`0.3 ≤ E ≤ 0.7`, above 8 Hz): the cheapest such run.
    Flex,
    /// The global or near-global run of the highest frequency.
    FastestNearGlobal,
}

impl Mode {
    /// The modes of the paper's figure 4, in its order.
    pub const AT_MINIMUM: [Mode; 3] = [Mode::StiffWing, Mode::Flex, Mode::FastestNearGlobal];

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Mode::StiffWing => "stiff-wing",
            Mode::Flex => "flex",
            Mode::FastestNearGlobal => "fastest near-global",
        }
    }

    /// The rule that picks it, in words.
    pub fn rule(self) -> &'static str {
        match self {
            Mode::StiffWing => "E ≥ 0.95",
            Mode::Flex => "0.3 ≤ E ≤ 0.7, above 8 Hz",
            Mode::FastestNearGlobal => "the global or near-global run of the highest frequency",
        }
    }

    /// Whether a run is of this mode.
    pub fn admits(self, p: &SolutionPoint) -> bool {
        let [frequency, _, _, _, extension, ..] = p.variables;
        match self {
            Mode::StiffWing => is_extended(p),
            Mode::Flex => (0.3..=0.7).contains(&extension) && frequency > 8.0,
            Mode::FastestNearGlobal => p.is_near_global(),
        }
    }

    /// This mode's run among `runs`: the cheapest admitted, or for the fastest near-global the
    /// admitted run of the highest frequency.
    pub fn pick<'a>(
        self,
        runs: impl Iterator<Item = &'a SolutionPoint>,
    ) -> Option<&'a SolutionPoint> {
        let admitted = runs.filter(|p| self.admits(p));
        match self {
            Mode::FastestNearGlobal => admitted.max_by(|a, b| {
                a.value(Variable::Frequency)
                    .total_cmp(&b.value(Variable::Frequency))
            }),
            _ => admitted.min_by(|a, b| a.power_w.total_cmp(&b.power_w)),
        }
    }
}

/// The speed of a sweep's cheapest global run.
pub fn minimum_power_speed(points: &[SolutionPoint]) -> Option<f64> {
    crate::report::curve::PowerCurve::of_globals(points).minimum_power_speed()
}

/// At a sweep's minimum-power speed, that speed and the mode's run there (if one converged).
pub fn at_minimum(points: &[SolutionPoint], mode: Mode) -> Option<(f64, Option<&SolutionPoint>)> {
    let speed = minimum_power_speed(points)?;
    Some((
        speed,
        mode.pick(points.iter().filter(|p| p.speed_mps == speed)),
    ))
}

/// A sweep's minimum-power speed, and the mode's run at the speed nearest it where one converged
/// (at the minimum itself where one did there; the lower speed of two as near).
pub fn nearest_to_minimum(
    points: &[SolutionPoint],
    mode: Mode,
) -> Option<(f64, Option<&SolutionPoint>)> {
    let minimum = minimum_power_speed(points)?;
    let speed = points
        .iter()
        .filter(|p| mode.admits(p))
        .map(|p| p.speed_mps)
        .min_by(|a, b| {
            (a - minimum)
                .abs()
                .total_cmp(&(b - minimum).abs())
                .then(a.total_cmp(b))
        });
    Some((
        minimum,
        speed.and_then(|v| mode.pick(points.iter().filter(|p| p.speed_mps == v))),
    ))
}

/// The global run at the grid speed nearest `speed`.
pub fn nearest_global(points: &[SolutionPoint], speed: f64) -> Option<&SolutionPoint> {
    globals(points).into_iter().min_by(|a, b| {
        (a.speed_mps - speed)
            .abs()
            .total_cmp(&(b.speed_mps - speed).abs())
            .then(a.power_w.total_cmp(&b.power_w))
    })
}

/// One formulation's cruise sweep: what to call it, its runs, and the model they were solved
/// with.
#[derive(Debug, Clone, Copy)]
pub struct Formulation<'a> {
    /// Its name in the figures: `point` or `distributed`.
    pub name: &'a str,
    /// The sweep's converged runs.
    pub points: &'a [SolutionPoint],
    /// The sweep's model.
    pub model: &'a Model,
}

/// A run's kinematics in two short lines.
fn kinematics_lines(p: &SolutionPoint) -> String {
    let v = p.variables;
    format!(
        "f {:.1} Hz, Φ {:.0}°, Θ {:.0}°\nγ {:.0}°, E {:.2}: {:.2} W",
        v[0], v[1], v[2], v[3], v[4], p.power_w
    )
}

/// The picture of a run, with the model it was solved with.
fn subject<'a>(model: &'a Model, p: &SolutionPoint) -> Subject<'a> {
    let v = p.variables;
    Subject {
        model,
        wingbeat: Wingbeat::from_degrees(v[0], v[1], v[2], v[3], v[4]),
        caption: String::new(),
    }
}

/// Moments drawn over one another in a mode's cell: the start and middle of each half-stroke
/// (more hide one another).
const MOMENTS: usize = 4;

/// The global solution at the grid speed nearest each of the paper's mode speeds, each
/// formulation's beside the other's.
pub fn by_speed_figure(formulations: &[Formulation<'_>]) -> String {
    let mut columns = Vec::new();
    for speed in PAPER_MODE_SPEEDS_MPS {
        for f in formulations {
            let found = nearest_global(f.points, speed);
            let label = match found {
                Some(p) => format!(
                    "{} m/s · {}\n(the paper's {speed} m/s)\n{}",
                    p.speed_mps,
                    f.name,
                    kinematics_lines(p)
                ),
                None => format!("{} · paper's {speed} m/s\nno converged run", f.name),
            };
            columns.push((label, found.map(|p| subject(f.model, p))));
        }
    }
    drawing::modes(
        "The global solution at the paper's mode speeds (its figure 5g), at the nearest grid speed",
        &columns,
        &View::ALL,
        MOMENTS,
    )
}

/// The stiff-wing, flex and fastest near-global modes at each formulation's minimum-power speed,
/// or where one did not converge there, at the speed nearest it where it did.
pub fn at_minimum_figure(formulations: &[Formulation<'_>]) -> String {
    let mut columns = Vec::new();
    for mode in Mode::AT_MINIMUM {
        for f in formulations {
            let (label, found) = match nearest_to_minimum(f.points, mode) {
                Some((minimum, Some(p))) => {
                    let place = if p.speed_mps == minimum {
                        format!("{minimum} m/s, the least power's")
                    } else {
                        format!("{} m/s (none at {minimum} m/s)", p.speed_mps)
                    };
                    (
                        format!(
                            "{} · {}\n{place}\n{}\n{}",
                            mode.name(),
                            f.name,
                            p.class.name().replace('_', "-"),
                            kinematics_lines(p)
                        ),
                        Some(subject(f.model, p)),
                    )
                }
                Some((_, None)) => (
                    format!(
                        "{} · {}\nnone converged\n({})",
                        mode.name(),
                        f.name,
                        mode.rule()
                    ),
                    None,
                ),
                None => (
                    format!("{} · {}\nno converged run", mode.name(), f.name),
                    None,
                ),
            };
            columns.push((label, found));
        }
    }
    drawing::modes(
        "The modes at the minimum-power speed (the paper's figure 4)",
        &columns,
        &View::ALL,
        MOMENTS,
    )
}

/// The report's section on the two mode figures (written beside it in `figures/`).
pub fn markdown(formulations: &[Formulation<'_>]) -> String {
    let mut md = String::new();
    let names: Vec<&str> = formulations.iter().map(|f| f.name).collect();
    let _ = writeln!(md, "\n## The modes drawn\n");
    let _ = writeln!(
        md,
        "Both wings drawn from the model's own geometry at {MOMENTS} moments of the beat, drawn over one another (downstroke blue, upstroke orange, a hand strip across the body's mid-plane red), in front, side and top views, to one scale; each column one run of the `cruise` sweep ({}). `wingbeat draw --sweep cruise --speed V` draws one of them moment by moment.\n",
        names.join(" and ")
    );
    let _ = writeln!(
        md,
        "![The global solution at the paper's mode speeds](figures/{BY_SPEED_FIGURE})\n"
    );
    let _ = writeln!(
        md,
        "The global solution at the grid speed nearest each of the paper's mode speeds ({}), as its figure 5g.\n",
        PAPER_MODE_SPEEDS_MPS.map(|v| format!("{v}")).join(", ")
    );
    let _ = writeln!(
        md,
        "![The modes at the minimum-power speed](figures/{AT_MINIMUM_FIGURE})\n"
    );
    let rules: Vec<String> = Mode::AT_MINIMUM
        .iter()
        .map(|m| format!("{} ({})", m.name(), m.rule()))
        .collect();
    let _ = writeln!(
        md,
        "The modes at each formulation's minimum-power speed, as the paper's figure 4: {}; the stiff-wing and flex modes are the cheapest runs of their kind. A mode with no converged run at the minimum-power speed is drawn at the nearest speed where it has one, and its column says so.",
        rules.join(", ")
    );
    md
}
