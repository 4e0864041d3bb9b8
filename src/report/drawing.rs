//! Pictures of the wingbeat (`wingbeat draw`, and the report's mode figures): both wings drawn
//! from the model's own geometry ([`Model::pose`]) at moments of the beat, in front, side and
//! top views, to scale; and the whole beat animated (SVG with SMIL, no script).
//!
//! Every moment's group carries its phase and the drawn tip's exact coordinates as `data-`
//! attributes, and every strip its edges', so that a test can hold the drawing against
//! `--trace`.

use super::svg::escape;
use std::f64::consts::PI;
use std::fmt::Write;
use wingbeat_physics::model::WingPose;
use wingbeat_physics::{Model, Wingbeat};

/// A direction to look at the bird from. Wind axes: `x` along the flight path, `y` to the
/// bird's left, `z` up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// From ahead, looking back along the path (the bird's left wing on the right).
    Front,
    /// From the bird's right, the path to the right.
    Side,
    /// From above, the path up the page.
    Top,
}

impl View {
    /// Every view, in drawing order.
    pub const ALL: [View; 3] = [View::Front, View::Side, View::Top];

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            View::Front => "front",
            View::Side => "side",
            View::Top => "top",
        }
    }

    /// The view named `name`.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|v| v.name() == name.trim())
    }

    /// Its label in a figure.
    /// Where the view is seen from, the second line of its row label.
    fn seen_from(self) -> &'static str {
        match self {
            View::Front => "from ahead",
            View::Side => "from the right",
            View::Top => "from above",
        }
    }

    /// A point in wind axes on this view's plane: (right, up), m.
    fn project(self, p: [f64; 3]) -> (f64, f64) {
        match self {
            View::Front => (p[1], p[2]),
            View::Side => (p[0], p[2]),
            View::Top => (-p[1], p[0]),
        }
    }
}

/// What one picture draws: a model at a wingbeat, with a caption.
#[derive(Debug, Clone)]
pub struct Subject<'a> {
    /// The model (bird, polar, settings).
    pub model: &'a Model,
    /// The wingbeat, internal units.
    pub wingbeat: Wingbeat<f64>,
    /// The caption (speed, kinematics, power).
    pub caption: String,
}

const DOWN: &str = "#1f5fa8";
const UP: &str = "#e67e22";
const CROSSING: &str = "#c0392b";
const BODY: &str = "#9a9a9a";
const PATH: &str = "#b8b8b8";

/// The right wing's point: the left's mirror image in the `x z` plane.
fn mirrored(p: [f64; 3]) -> [f64; 3] {
    [p[0], -p[1], p[2]]
}

/// Whether a moment is in the downstroke (the first half of the beat).
fn is_downstroke(phase: f64) -> bool {
    phase.rem_euclid(1.0) < 0.5
}

fn coordinates(p: [f64; 3]) -> String {
    format!("{},{},{}", p[0], p[1], p[2])
}

/// The body as an ellipse to scale: as long as the wing ([chosen]: the model has no body
/// length; a pigeon's is about its wing length), and as thick as a circle of the body's frontal
/// area.
fn body_axes(model: &Model) -> (f64, f64) {
    let bird = model.bird();
    (
        bird.wing_length_m / 2.0,
        (bird.body_frontal_area_m2 / PI).sqrt(),
    )
}

/// The body's outline in a view: an ellipse `(centre, semi-axes)` in view coordinates.
fn body_ellipse(model: &Model, view: View) -> ((f64, f64), (f64, f64)) {
    let (half_length, radius) = body_axes(model);
    match view {
        View::Front => ((0.0, 0.0), (radius, radius)),
        View::Side => ((0.0, 0.0), (half_length, radius)),
        View::Top => ((0.0, 0.0), (radius, half_length)),
    }
}

/// The tip's path over the whole beat, `points` moments.
fn tip_path(subject: &Subject<'_>, points: usize) -> Vec<[f64; 3]> {
    (0..=points)
        .map(|k| {
            subject
                .model
                .pose(&subject.wingbeat, k as f64 / points as f64)
                .tip_m
        })
        .collect()
}

/// The extent `(min, max)` of every point a subject's drawing holds, per view axis.
fn extent(subjects: &[Subject<'_>], view: View) -> ((f64, f64), (f64, f64)) {
    let (mut x, mut y) = (
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
    );
    let mut take = |p: (f64, f64)| {
        x = (x.0.min(p.0), x.1.max(p.0));
        y = (y.0.min(p.1), y.1.max(p.1));
    };
    for subject in subjects {
        for k in 0..=48 {
            let pose = subject.model.pose(&subject.wingbeat, k as f64 / 48.0);
            for p in pose.outline_m.iter().chain([&pose.tip_m]) {
                take(view.project(*p));
                take(view.project(mirrored(*p)));
            }
        }
        let ((cx, cy), (a, b)) = body_ellipse(subject.model, view);
        take((cx - a, cy - b));
        take((cx + a, cy + b));
    }
    (x, y)
}

/// Where a view's points go in the picture: a cell's origin and the one scale of the picture.
#[derive(Debug, Clone, Copy)]
struct Frame {
    /// The cell's left and top, px.
    left: f64,
    top: f64,
    /// px per m (the same in every cell and view: to scale).
    scale: f64,
    /// The view's extent's low corner, m.
    x0: f64,
    y1: f64,
    view: View,
}

impl Frame {
    fn at(&self, p: [f64; 3]) -> (f64, f64) {
        let (x, y) = self.view.project(p);
        (
            self.left + (x - self.x0) * self.scale,
            self.top + (self.y1 - y) * self.scale,
        )
    }

    fn polyline(&self, points: &[[f64; 3]]) -> String {
        points
            .iter()
            .map(|p| {
                let (x, y) = self.at(*p);
                format!("{x:.2},{y:.2}")
            })
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// How much of a moment is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Detail {
    /// Every strip, with `data-` attributes holding the model's points (the beat's picture).
    Exact,
    /// Every strip (the animation).
    Strips,
    /// The outline and only the hand strips across the mid-plane (moments drawn over one
    /// another, where every strip would hide the shape).
    Outline,
}

/// One moment of one wing pair in a cell: outlines, strips (a hand strip across the mid-plane
/// in red), the tip.
fn draw_pose(svg: &mut String, frame: &Frame, pose: &WingPose, opacity: f64, detail: Detail) {
    let colour = if is_downstroke(pose.phase) { DOWN } else { UP };
    for (wing, flip) in [("left", false), ("right", true)] {
        let point = |p: [f64; 3]| if flip { mirrored(p) } else { p };
        let outline: Vec<[f64; 3]> = pose.outline_m.iter().map(|&p| point(p)).collect();
        let _ = writeln!(
            svg,
            r#"<g class="wing" data-wing="{wing}" opacity="{opacity}"><polygon class="outline" points="{}" fill="{colour}" fill-opacity="0.18" stroke="{colour}" stroke-width="1"/>"#,
            frame.polyline(&outline)
        );
        for (j, strip) in pose.strips.iter().enumerate() {
            let (le, te) = (point(strip.leading_edge_m), point(strip.trailing_edge_m));
            // The left wing's hand crosses the mid-plane where its `y` goes below 0 (the
            // right's mirrors it); the intersection constraint forbids that.
            let crossing =
                strip.hand && strip.leading_edge_m[1].min(strip.trailing_edge_m[1]) < 0.0;
            if detail == Detail::Outline && !crossing {
                continue;
            }
            let (a, b) = (frame.at(le), frame.at(te));
            let data = if detail == Detail::Exact {
                format!(
                    r#" data-strip="{j}" data-hand="{}" data-leading-edge-m="{}" data-trailing-edge-m="{}""#,
                    strip.hand,
                    coordinates(le),
                    coordinates(te)
                )
            } else {
                String::new()
            };
            let _ = writeln!(
                svg,
                r#"<line class="strip{}"{data} x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="{}" stroke-width="{}"/>"#,
                if crossing { " crossing" } else { "" },
                a.0,
                a.1,
                b.0,
                b.1,
                if crossing { CROSSING } else { colour },
                if crossing { 2.0 } else { 0.7 }
            );
        }
        let tip = frame.at(point(pose.tip_m));
        let _ = writeln!(
            svg,
            r#"<circle class="tip" cx="{:.2}" cy="{:.2}" r="2" fill="{colour}"/></g>"#,
            tip.0, tip.1
        );
    }
}

/// The body and both tips' paths in a cell.
fn draw_scenery(svg: &mut String, frame: &Frame, subject: &Subject<'_>, path: &[[f64; 3]]) {
    let ((cx, cy), (a, b)) = body_ellipse(subject.model, frame.view);
    let centre = (
        frame.left + (cx - frame.x0) * frame.scale,
        frame.top + (frame.y1 - cy) * frame.scale,
    );
    let _ = writeln!(
        svg,
        r#"<ellipse class="body" cx="{:.2}" cy="{:.2}" rx="{:.2}" ry="{:.2}" fill="{BODY}" fill-opacity="0.5" stroke="{BODY}"/>"#,
        centre.0,
        centre.1,
        a * frame.scale,
        b * frame.scale
    );
    for flip in [false, true] {
        let points: Vec<[f64; 3]> = path
            .iter()
            .map(|&p| if flip { mirrored(p) } else { p })
            .collect();
        let _ = writeln!(
            svg,
            r#"<polyline class="tip-path" points="{}" fill="none" stroke="{PATH}" stroke-width="1" stroke-dasharray="3,2"/>"#,
            frame.polyline(&points)
        );
    }
}

fn header(svg: &mut String, width: f64, height: f64, title: &str) {
    // Wide enough for the title (15 px type, about 0.56 em a character).
    let width = width.max(24.0 + 8.4 * title.chars().count() as f64);
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="Helvetica, Arial, sans-serif">"#
    );
    let _ = writeln!(
        svg,
        r#"<rect width="{width:.0}" height="{height:.0}" fill="white"/><text x="12" y="22" font-size="15">{}</text>"#,
        escape(title)
    );
}

/// A scale bar of 10 cm and the colours' key, at `(x, y)`.
fn key(svg: &mut String, x: f64, y: f64, scale: f64) {
    let bar = 0.1 * scale;
    let _ = writeln!(
        svg,
        r#"<g class="key" font-size="11"><line x1="{x:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="black" stroke-width="2"/><text x="{x:.1}" y="{:.1}">10 cm</text><rect x="{:.1}" y="{:.1}" width="10" height="10" fill="{DOWN}"/><text x="{:.1}" y="{:.1}">downstroke</text><rect x="{:.1}" y="{:.1}" width="10" height="10" fill="{UP}"/><text x="{:.1}" y="{:.1}">upstroke</text><rect x="{:.1}" y="{:.1}" width="10" height="10" fill="{CROSSING}"/><text x="{:.1}" y="{:.1}">hand across the mid-plane</text></g>"#,
        x + bar,
        y + 14.0,
        x + bar + 20.0,
        y - 5.0,
        x + bar + 34.0,
        y + 4.0,
        x + bar + 120.0,
        y - 5.0,
        x + bar + 134.0,
        y + 4.0,
        x + bar + 210.0,
        y - 5.0,
        x + bar + 224.0,
        y + 4.0,
    );
}

/// Each view row's name and where it is seen from, left of the row.
fn row_labels(svg: &mut String, rows: &[(View, Frame, f64)]) {
    for (view, frame, height) in rows {
        let y = frame.top + height / 2.0;
        let _ = writeln!(
            svg,
            r##"<text x="10" y="{y:.1}" font-size="12" font-weight="bold">{}</text><text x="10" y="{:.1}" font-size="11" fill="#555555">{}</text>"##,
            view.name(),
            y + 14.0,
            view.seen_from()
        );
    }
}

/// The views' frames for a grid of cells `cell` px wide, one row per view, all at one scale.
fn frames(
    subjects: &[Subject<'_>],
    views: &[View],
    cell: f64,
    top: f64,
    left: f64,
) -> (Vec<(View, Frame, f64)>, f64) {
    let extents: Vec<_> = views.iter().map(|&v| (v, extent(subjects, v))).collect();
    let widest = extents
        .iter()
        .map(|(_, ((x0, x1), _))| x1 - x0)
        .fold(1e-9, f64::max);
    let scale = cell / widest;
    let mut rows = Vec::new();
    let mut y = top;
    for (view, ((x0, _), (y0, y1))) in extents {
        let height = (y1 - y0) * scale;
        rows.push((
            view,
            Frame {
                left,
                top: y,
                scale,
                x0,
                y1,
                view,
            },
            height,
        ));
        y += height + 34.0;
    }
    (rows, scale)
}

/// The beat at `phases` moments (columns) in each of `views` (rows): `wingbeat draw`.
pub fn beat(subject: &Subject<'_>, phases: usize, views: &[View]) -> String {
    let cell = 190.0;
    let (left, top) = (118.0, 72.0);
    let (rows, scale) = frames(std::slice::from_ref(subject), views, cell, top + 18.0, left);
    let height = rows.last().map_or(top, |(_, f, h)| f.top + h) + 50.0;
    let width = left + phases as f64 * (cell + 16.0) + 10.0;
    let path = tip_path(subject, 96);
    let mut svg = String::new();
    header(&mut svg, width, height, &subject.caption);
    let _ = writeln!(
        svg,
        r##"<text x="12" y="42" font-size="12" fill="#555555">both wings drawn from the model at {phases} moments of the beat (t/T from the start of the downstroke); strips' chords from leading to trailing edge; the dashed line the tips' path; to scale</text>"##
    );
    for k in 0..phases {
        let phase = k as f64 / phases as f64;
        let pose = subject.model.pose(&subject.wingbeat, phase);
        let x = left + k as f64 * (cell + 16.0);
        let stroke = if is_downstroke(phase) {
            "downstroke"
        } else {
            "upstroke"
        };
        let colour = if is_downstroke(phase) { DOWN } else { UP };
        let _ = writeln!(
            svg,
            r#"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle" fill="{colour}">t/T = {phase:.3} · {stroke}</text>"#,
            x + cell / 2.0,
            top + 4.0
        );
        for (view, frame, _) in &rows {
            let frame = Frame { left: x, ..*frame };
            let _ = writeln!(
                svg,
                r#"<g class="phase" data-phase="{phase}" data-view="{}" data-stroke="{stroke}" data-extension="{}" data-span-m="{}" data-tip-m="{}">"#,
                view.name(),
                pose.extension,
                pose.extension * subject.model.bird().wing_length_m,
                coordinates(pose.tip_m)
            );
            draw_scenery(&mut svg, &frame, subject, &path);
            draw_pose(&mut svg, &frame, &pose, 1.0, Detail::Exact);
            let _ = writeln!(svg, "</g>");
        }
    }
    row_labels(&mut svg, &rows);
    key(&mut svg, left, height - 22.0, scale);
    let _ = writeln!(svg, "</svg>");
    svg
}

/// The whole beat animated in `views` side by side (SMIL: each of `frames` moments shown in
/// turn, looping), at the real frequency slowed `slow` times.
pub fn animation(subject: &Subject<'_>, views: &[View], slow: f64, frames: usize) -> String {
    let cell = 260.0;
    let top = 70.0;
    let extents: Vec<_> = views
        .iter()
        .map(|&v| (v, extent(std::slice::from_ref(subject), v)))
        .collect();
    let widest = extents
        .iter()
        .map(|(_, ((x0, x1), (y0, y1)))| (x1 - x0).max(y1 - y0))
        .fold(1e-9, f64::max);
    let scale = cell / widest;
    // The drawing's height is the tallest view's, so a flat beat leaves no empty band.
    let drawn = extents
        .iter()
        .map(|(_, (_, (y0, y1)))| (y1 - y0) * scale)
        .fold(40.0, f64::max);
    let width = 20.0 + views.len() as f64 * (cell + 30.0);
    let height = top + drawn + 70.0;
    let period = slow / subject.wingbeat.frequency_hz;
    let path = tip_path(subject, 96);
    let mut svg = String::new();
    header(&mut svg, width, height, &subject.caption);
    let _ = writeln!(
        svg,
        r##"<text x="12" y="42" font-size="12" fill="#555555">the beat at 1/{slow} of its speed ({:.2} s a beat here); {frames} moments drawn from the model</text>"##,
        period
    );
    for (i, (view, ((x0, _), (_, y1)))) in extents.iter().enumerate() {
        let frame = Frame {
            left: 20.0 + i as f64 * (cell + 30.0),
            top,
            scale,
            x0: *x0,
            y1: *y1,
            view: *view,
        };
        let _ = writeln!(
            svg,
            r#"<text x="{:.1}" y="{:.1}" font-size="12" font-weight="bold">{}: {}</text>"#,
            frame.left,
            top - 8.0,
            view.name(),
            view.seen_from()
        );
        draw_scenery(&mut svg, &frame, subject, &path);
        for k in 0..frames {
            let phase = k as f64 / frames as f64;
            let pose = subject.model.pose(&subject.wingbeat, phase);
            let (begin, end) = (k as f64 / frames as f64, (k + 1) as f64 / frames as f64);
            // The first moment is also what a viewer without SMIL shows.
            let (values, times, still) = if k == 0 {
                ("visible;hidden".to_string(), format!("0;{end}"), "visible")
            } else {
                (
                    "hidden;visible;hidden".to_string(),
                    format!("0;{begin};{end}"),
                    "hidden",
                )
            };
            let _ = writeln!(
                svg,
                r#"<g class="frame" data-phase="{phase}" data-view="{}" data-tip-m="{}" visibility="{still}"><animate attributeName="visibility" values="{values}" keyTimes="{times}" calcMode="discrete" dur="{period:.4}s" repeatCount="indefinite"/>"#,
                view.name(),
                coordinates(pose.tip_m)
            );
            draw_pose(&mut svg, &frame, &pose, 1.0, Detail::Strips);
            let _ = writeln!(
                svg,
                r#"<text x="{:.1}" y="{:.1}" font-size="12">t/T = {phase:.3} · {}</text></g>"#,
                frame.left,
                top + drawn + 24.0,
                if is_downstroke(phase) {
                    "downstroke"
                } else {
                    "upstroke"
                }
            );
        }
    }
    key(&mut svg, 20.0, height - 14.0, scale);
    let _ = writeln!(svg, "</svg>");
    svg
}

/// Several wingbeats side by side (columns), each in `views` (rows) with `phases` moments drawn
/// over one another: the report's mode figures (the paper's figures 4 and 5g). A subject of
/// `None` is a column that says what was not found.
pub fn modes(
    title: &str,
    columns: &[(String, Option<Subject<'_>>)],
    views: &[View],
    phases: usize,
) -> String {
    let cell = 170.0;
    let label_lines = columns
        .iter()
        .map(|(label, _)| label.split('\n').count())
        .max()
        .unwrap_or(1);
    let left = 118.0;
    let top = 58.0 + 13.0 * label_lines as f64 + 12.0;
    let present: Vec<Subject<'_>> = columns.iter().filter_map(|(_, s)| s.clone()).collect();
    let (rows, scale) = if present.is_empty() {
        (Vec::new(), 1.0)
    } else {
        frames(&present, views, cell, top, left)
    };
    let height = rows.last().map_or(top + 40.0, |(_, f, h)| f.top + h) + 50.0;
    let width = left + columns.len() as f64 * (cell + 16.0) + 10.0;
    let mut svg = String::new();
    header(&mut svg, width, height, title);
    let _ = writeln!(
        svg,
        r##"<text x="12" y="42" font-size="12" fill="#555555">each column one wingbeat: both wings at t/T = {} drawn over one another, the tips' path dashed; to one scale</text>"##,
        (0..phases)
            .map(|k| format!("{}", k as f64 / phases as f64))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for (c, (label, subject)) in columns.iter().enumerate() {
        let x = left + c as f64 * (cell + 16.0);
        for (line, text) in label.split('\n').enumerate() {
            let _ = writeln!(
                svg,
                r#"<text x="{:.1}" y="{:.1}" font-size="11" text-anchor="middle">{}</text>"#,
                x + cell / 2.0,
                58.0 + 13.0 * line as f64,
                escape(text)
            );
        }
        let Some(subject) = subject else {
            continue;
        };
        let path = tip_path(subject, 96);
        for (view, frame, _) in &rows {
            let frame = Frame { left: x, ..*frame };
            let _ = writeln!(
                svg,
                r#"<g class="mode" data-column="{c}" data-view="{}">"#,
                view.name()
            );
            draw_scenery(&mut svg, &frame, subject, &path);
            for k in 0..phases {
                let pose = subject
                    .model
                    .pose(&subject.wingbeat, k as f64 / phases as f64);
                draw_pose(&mut svg, &frame, &pose, 0.8, Detail::Outline);
            }
            let _ = writeln!(svg, "</g>");
        }
    }
    row_labels(&mut svg, &rows);
    key(&mut svg, left, height - 22.0, scale);
    let _ = writeln!(svg, "</svg>");
    svg
}
