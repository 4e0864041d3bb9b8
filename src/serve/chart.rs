//! The page's own figures: a sweep's power curve, each point a link to its condition, and a
//! solution's energy budget as bars.

use crate::report::svg::{Chart, Series, Style};
use crate::store::SolutionRow;

/// The global power of each sweep in `sweeps` (this one, and the other formulation's where
/// it ran) against speed, or against the climb angle for a sweep of one speed; one curve per
/// value of the other, each with its energy floor (flight + induced + profile) dashed, and
/// each point a link made by `link(sweep, condition_index)`.
pub fn power_curve(
    sweeps: &[(String, Vec<SolutionRow>)],
    link: impl Fn(&str, i64) -> String,
) -> String {
    let mut speeds: Vec<f64> = sweeps
        .iter()
        .flat_map(|(_, g)| g.iter().map(|g| g.speed_mps))
        .collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    // Against speed, one curve per climb angle; a sweep of one speed is a climb sweep.
    let by_speed = speeds.len() > 1;
    let x = |g: &SolutionRow| if by_speed { g.speed_mps } else { g.climb_deg };
    let curve_of = |g: &SolutionRow| if by_speed { g.climb_deg } else { g.speed_mps };
    let curve_label = |v: f64| {
        if by_speed {
            format!("climb {v}°")
        } else {
            format!("at {v} m/s")
        }
    };
    let mut series = Vec::new();
    let mut links = Vec::new();
    let colours = ["#1f5fa8", "#c0392b", "#2e8b57", "#8e44ad", "#d35400"];
    let mut colour_index = 0;
    for (s, (sweep, globals)) in sweeps.iter().enumerate() {
        let mut values: Vec<f64> = globals.iter().map(curve_of).collect();
        values.sort_by(f64::total_cmp);
        values.dedup();
        for value in values {
            let at: Vec<&SolutionRow> = globals.iter().filter(|g| curve_of(g) == value).collect();
            let colour = colours[colour_index % colours.len()];
            colour_index += 1;
            let floor = |g: &SolutionRow| g.values.budget().map_or(f64::NAN, |b| b.floor_w());
            series.push(Series {
                name: String::new(),
                points: at.iter().map(|g| (x(g), floor(g))).collect(),
                style: Style::Line {
                    colour,
                    width: 1.0,
                    dashed: true,
                },
            });
            links.push(Vec::new());
            series.push(Series {
                name: format!("{sweep}, {}", curve_label(value)),
                points: at.iter().map(|g| (x(g), g.values.power_w)).collect(),
                style: if s == 0 {
                    Style::Points {
                        colour,
                        radius: 4.0,
                    }
                } else {
                    Style::Crosses { colour, size: 4.0 }
                },
            });
            links.push(at.iter().map(|g| link(sweep, g.condition_index)).collect());
        }
    }
    let title = match sweeps {
        [(one, _)] => format!("{one}: global power (dashed: its energy floor)"),
        _ => "global power in both formulations (dashed: each optimum's energy floor)".to_string(),
    };
    Chart {
        title,
        x_label: if by_speed {
            "speed (m/s)"
        } else {
            "climb angle (°)"
        }
        .into(),
        y_label: "power (W)".into(),
        series,
        ..Default::default()
    }
    .to_svg_linked(&links)
}

/// A small horizontal bar chart of the budget's parts, W.
pub fn budget_bars(parts: &[(&str, f64)]) -> String {
    let largest = parts
        .iter()
        .map(|p| p.1.abs())
        .filter(|x| x.is_finite())
        .fold(1e-9, f64::max);
    let mut svg = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="520" height="{}" class="budget">"#,
        24 * parts.len() + 8
    );
    for (i, (name, value)) in parts.iter().enumerate() {
        let y = 4 + 24 * i;
        let width = if value.is_finite() {
            300.0 * value.abs() / largest
        } else {
            0.0
        };
        svg += &format!(
            r##"<text x="0" y="{}" font-size="13">{}</text><rect x="130" y="{y}" width="{width:.1}" height="18" fill="#1f5fa8"/><text x="{:.1}" y="{}" font-size="13">{value:.3} W</text>"##,
            y + 14,
            crate::report::svg::escape(name),
            136.0 + width,
            y + 14
        );
    }
    svg + "</svg>"
}
