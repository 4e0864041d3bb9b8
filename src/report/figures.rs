//! The paper's figures from a sweep in the database: figure 5 (cruise), 6 and 7 (climb), 8 (the
//! cost of climbing), and one wingbeat (`plot --solution`).

use crate::optimise::{OptimumClass, Variable};
use crate::report::svg::{Chart, Series, Style};
use crate::store::Store;
use crate::sweep::SweepDefinition;
use wingbeat_physics::{EnergyBudget, FlightCondition, Model, TraceRow, Wingbeat};

/// One converged run as the figures need it.
#[derive(Debug, Clone, PartialEq)]
pub struct SolutionPoint {
    /// Flight speed, m/s.
    pub speed_mps: f64,
    /// Climb angle, degrees.
    pub climb_deg: f64,
    /// The eight variables, user units (the paper's five, then the asymmetry's three).
    pub variables: [f64; wingbeat_physics::VARIABLE_COUNT],
    /// Mean power, W.
    pub power_w: f64,
    /// Global, near-global or local.
    pub class: OptimumClass,
    /// Its energy budget, where stored.
    pub energy: Option<EnergyBudget>,
}

impl SolutionPoint {
    /// The value of `variable`, user units.
    pub fn value(&self, variable: crate::optimise::Variable) -> f64 {
        self.variables[variable.index()]
    }

    /// Global or near-global (the paper's black dots).
    pub fn is_near_global(&self) -> bool {
        self.class.is_near_global()
    }
}

/// What a sweep's grid is, which decides its figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepKind {
    /// Many speeds at one climb angle (figure 5).
    Cruise,
    /// Many climb angles at one speed (figures 6 and 7).
    Climb,
    /// Many speeds and many climb angles (figure 8).
    ClimbCost,
    /// One condition.
    Single,
}

impl SweepKind {
    /// The kind of a definition's grid.
    pub fn of(definition: &SweepDefinition) -> Self {
        match (
            definition.speeds_mps.len() > 1,
            definition.climbs_deg.len() > 1,
        ) {
            (true, false) => Self::Cruise,
            (false, true) => Self::Climb,
            (true, true) => Self::ClimbCost,
            (false, false) => Self::Single,
        }
    }
}

/// Every converged run of a sweep, with its class.
pub async fn load_solutions(store: &Store, sweep: &str) -> crate::Result<Vec<SolutionPoint>> {
    Ok(store
        .solutions(sweep)
        .await?
        .into_iter()
        .map(|r| SolutionPoint {
            speed_mps: r.speed_mps,
            climb_deg: r.climb_deg,
            variables: r.all_variables(),
            power_w: r.values.power_w,
            energy: r.values.budget(),
            class: r.class,
        })
        .collect())
}

/// The global runs only.
pub fn globals(points: &[SolutionPoint]) -> Vec<&SolutionPoint> {
    points
        .iter()
        .filter(|p| p.class == OptimumClass::Global)
        .collect()
}

pub(crate) const BLACK: &str = "black";
pub(crate) const GREY: &str = "#a0a0a0";
pub(crate) const RED: &str = "#c0392b";
pub(crate) const BLUE: &str = "#1f5fa8";

fn labelled(variable: Option<Variable>) -> (&'static str, &'static str) {
    match variable {
        None => ("power_w", "mean mechanical power (W)"),
        Some(Variable::Frequency) => ("frequency_hz", "wingbeat frequency (Hz)"),
        Some(Variable::ElevationAmplitude) => {
            ("elevation_amplitude_deg", "elevation amplitude (deg)")
        }
        Some(Variable::PronationAmplitude) => {
            ("pronation_amplitude_deg", "pronation amplitude (deg)")
        }
        Some(Variable::StrokePlane) => ("stroke_plane_deg", "stroke-plane angle (deg)"),
        Some(Variable::ExtensionAmplitude) => {
            ("extension_amplitude", "upstroke extension amplitude")
        }
        Some(Variable::ElevationOffset) => ("elevation_offset_deg", "elevation offset (deg)"),
        Some(Variable::PronationOffset) => ("pronation_offset_deg", "pronation offset (deg)"),
        Some(Variable::DownstrokeShare) => ("downstroke_share", "downstroke share of the beat"),
    }
}

fn value(p: &SolutionPoint, variable: Option<Variable>) -> f64 {
    variable.map(|v| p.value(v)).unwrap_or(p.power_w)
}

/// Local runs in grey underneath, global and near-global in black (the paper's convention).
fn class_series(
    points: &[SolutionPoint],
    x: impl Fn(&SolutionPoint) -> f64,
    y: impl Fn(&SolutionPoint) -> f64,
) -> Vec<Series> {
    let pick = |near: bool| {
        points
            .iter()
            .filter(|p| p.is_near_global() == near)
            .map(|p| (x(p), y(p)))
            .collect::<Vec<_>>()
    };
    vec![
        Series {
            name: "local".to_string(),
            points: pick(false),
            style: Style::Points {
                colour: GREY,
                radius: 2.0,
            },
        },
        Series {
            name: "global and near-global".to_string(),
            points: pick(true),
            style: Style::Points {
                colour: BLACK,
                radius: 2.5,
            },
        },
    ]
}

/// Power and the five variables (in that order), each against `x`; `extra` may add series to
/// a figure (it is given the figure's variable, `None` for power).
fn quantity_figures(
    name: &str,
    points: &[SolutionPoint],
    (x_what, x_label): (&str, &str),
    x: &dyn Fn(&SolutionPoint) -> f64,
    extra: impl Fn(Option<Variable>, &mut Vec<Series>),
) -> Vec<(String, Chart)> {
    let quantities = std::iter::once(None).chain(Variable::ALL.into_iter().map(Some));
    quantities
        .map(|variable| {
            let (file, label) = labelled(variable);
            let mut series = class_series(points, x, |p| value(p, variable));
            extra(variable, &mut series);
            (
                format!("{name}-{file}.svg"),
                Chart {
                    title: format!("{name}: {label} against {x_what}"),
                    x_label: x_label.to_string(),
                    y_label: label.to_string(),
                    series,
                    ..Default::default()
                },
            )
        })
        .collect()
}

/// Figure 5: power and the five variables against speed; `controls` (name, global runs) are
/// overlaid on the power figure as crosses.
pub fn cruise_figures(
    name: &str,
    points: &[SolutionPoint],
    controls: &[(String, Vec<SolutionPoint>)],
) -> Vec<(String, Chart)> {
    let overlay_controls = |variable: Option<Variable>, series: &mut Vec<Series>| {
        if variable.is_some() {
            return;
        }
        for (i, (control, control_points)) in controls.iter().enumerate() {
            series.push(Series {
                name: format!("control: {control}"),
                points: globals(control_points)
                    .iter()
                    .map(|p| (p.speed_mps, p.power_w))
                    .collect(),
                style: Style::Crosses {
                    colour: [RED, BLUE][i % 2],
                    size: 3.0,
                },
            });
        }
    };
    quantity_figures(
        name,
        points,
        ("flight speed", "flight speed (m/s)"),
        &|p| p.speed_mps,
        overlay_controls,
    )
}

/// Stroke-plane angle from the horizontal (paper figure 7c): `90 + gamma - chi`, degrees.
pub fn stroke_plane_from_horizontal_deg(stroke_plane_deg: f64, climb_deg: f64) -> f64 {
    90.0 + stroke_plane_deg - climb_deg
}

/// Figures 6 and 7: power and the five variables against climb angle, and the stroke plane from
/// the horizontal.
pub fn climb_figures(name: &str, points: &[SolutionPoint]) -> Vec<(String, Chart)> {
    let mut out = quantity_figures(
        name,
        points,
        ("climb angle", "climb angle (deg)"),
        &|p| p.climb_deg,
        |_, _| {},
    );
    out.push((
        format!("{name}-stroke_plane_from_horizontal_deg.svg"),
        Chart {
            title: format!("{name}: stroke plane from the horizontal against climb angle"),
            x_label: "climb angle (deg)".to_string(),
            y_label: "stroke plane from the horizontal (deg; 0 horizontal)".to_string(),
            series: class_series(
                points,
                |p| p.climb_deg,
                |p| stroke_plane_from_horizontal_deg(p.value(Variable::StrokePlane), p.climb_deg),
            ),
            ..Default::default()
        },
    ));
    out
}

/// At one climb angle, the speed of least cost of vertical transport.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClimbOptimum {
    /// Climb angle, degrees.
    pub climb_deg: f64,
    /// The speed of least cost, m/s.
    pub speed_mps: f64,
    /// Least cost of vertical transport `P / (V·sin chi)`, J/m.
    pub cost_j_per_m: f64,
    /// Power there, W.
    pub power_w: f64,
}

/// The least cost of vertical transport per climb angle (climb angles above zero), from the
/// global runs of a climb-cost sweep.
pub fn climb_optima(points: &[SolutionPoint]) -> Vec<ClimbOptimum> {
    let mut best: Vec<ClimbOptimum> = Vec::new();
    for p in globals(points)
        .into_iter()
        .filter(|p| p.climb_deg > 0.0 && p.speed_mps > 0.0)
    {
        let cost = p.power_w / (p.speed_mps * p.climb_deg.to_radians().sin());
        match best.iter_mut().find(|b| b.climb_deg == p.climb_deg) {
            Some(b) if cost < b.cost_j_per_m => {
                *b = ClimbOptimum {
                    climb_deg: p.climb_deg,
                    speed_mps: p.speed_mps,
                    cost_j_per_m: cost,
                    power_w: p.power_w,
                }
            }
            Some(_) => {}
            None => best.push(ClimbOptimum {
                climb_deg: p.climb_deg,
                speed_mps: p.speed_mps,
                cost_j_per_m: cost,
                power_w: p.power_w,
            }),
        }
    }
    best.sort_by(|a, b| a.climb_deg.total_cmp(&b.climb_deg));
    best
}

/// Figure 8: least cost of vertical transport, its speed and its power against climb angle.
pub fn climb_cost_figures(name: &str, points: &[SolutionPoint]) -> Vec<(String, Chart)> {
    let optima = climb_optima(points);
    let line = |label: &str, f: &dyn Fn(&ClimbOptimum) -> f64| Series {
        name: label.to_string(),
        points: optima.iter().map(|o| (o.climb_deg, f(o))).collect(),
        style: Style::Line {
            colour: BLACK,
            width: 1.5,
            dashed: false,
        },
    };
    let dots = |f: &dyn Fn(&ClimbOptimum) -> f64| Series {
        name: String::new(),
        points: optima.iter().map(|o| (o.climb_deg, f(o))).collect(),
        style: Style::Points {
            colour: BLACK,
            radius: 3.0,
        },
    };
    let chart = |file: &str, label: &str, f: &dyn Fn(&ClimbOptimum) -> f64| {
        (
            format!("{name}-{file}.svg"),
            Chart {
                title: format!("{name}: {label} against climb angle"),
                x_label: "climb angle (deg)".to_string(),
                y_label: label.to_string(),
                series: vec![line("", f), dots(f)],
                ..Default::default()
            },
        )
    };
    vec![
        chart(
            "least_cost_of_vertical_transport",
            "least cost of vertical transport (J/m)",
            &|o| o.cost_j_per_m,
        ),
        chart("speed_of_least_cost", "speed of least cost (m/s)", &|o| {
            o.speed_mps
        }),
        chart("power_at_least_cost", "power at the least cost (W)", &|o| {
            o.power_w
        }),
    ]
}

/// One wingbeat: the wing-tip path seen from the side and from the front, and the angle of attack
/// at 3/4 span and the power over the beat.
pub fn solution_figures(
    label: &str,
    model: &Model,
    condition: &FlightCondition,
    variables_user: [f64; wingbeat_physics::VARIABLE_COUNT],
) -> Vec<(String, Chart)> {
    let internal = Variable::EVERY.map(|v| v.from_user(variables_user[v.index()]));
    let rows = model
        .trace(condition, &Wingbeat::from_variables(internal))
        .rows;
    let path = |f: &dyn Fn(&TraceRow) -> (f64, f64), name: &str, colour: &'static str| {
        let mut points: Vec<(f64, f64)> = rows.iter().map(f).collect();
        if let Some(first) = points.first().copied() {
            points.push(first);
        }
        Series {
            name: name.to_string(),
            points,
            style: Style::Line {
                colour,
                width: 1.5,
                dashed: false,
            },
        }
    };
    let downstroke = |f: &dyn Fn(&TraceRow) -> (f64, f64)| Series {
        name: "downstroke".to_string(),
        points: rows.iter().filter(|r| r.phase < 0.5).map(f).collect(),
        style: Style::Points {
            colour: BLACK,
            radius: 1.5,
        },
    };
    let side = |r: &TraceRow| (r.tip_m[0], r.tip_m[2]);
    let front = |r: &TraceRow| (r.tip_m[1], r.tip_m[2]);
    let tip_chart = |view: &str, x_label: &str, f: &dyn Fn(&TraceRow) -> (f64, f64)| {
        (
            format!("{label}-tip-path-{view}.svg"),
            Chart {
                title: format!("{label}: wing-tip path seen from the {view}"),
                x_label: x_label.to_string(),
                y_label: "z normal to the path (m)".to_string(),
                series: vec![path(f, "tip path", BLUE), downstroke(f)],
                equal_aspect: true,
                ..Default::default()
            },
        )
    };
    let beat_chart = |file: &str, what: &str, y_label: &str, f: &dyn Fn(&TraceRow) -> f64| {
        (
            format!("{label}-{file}.svg"),
            Chart {
                title: format!("{label}: {what} over the beat"),
                x_label: "phase of the wingbeat (0 = start of the downstroke)".to_string(),
                y_label: y_label.to_string(),
                series: vec![Series {
                    name: String::new(),
                    points: rows.iter().map(|r| (r.phase, f(r))).collect(),
                    style: Style::Line {
                        colour: BLACK,
                        width: 1.5,
                        dashed: false,
                    },
                }],
                x_range: Some((0.0, 1.0)),
                ..Default::default()
            },
        )
    };
    vec![
        tip_chart("side", "x along the flight path (m)", &side),
        tip_chart("front", "y to the left (m)", &front),
        beat_chart(
            "angle-of-attack",
            "angle of attack at 3/4 span",
            "angle of attack (deg)",
            &|r| r.alpha_three_quarter_span_deg,
        ),
        beat_chart("power", "actuation power of one wing", "power (W)", &|r| {
            r.power_w
        }),
    ]
}
