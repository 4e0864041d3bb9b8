//! Section force coefficients (MODEL.md section 4): a tabulated low-angle polar (natural cubic
//! spline in alpha per Reynolds number, linear in Reynolds number), the trigonometric high-angle
//! model, and a smoothstep blend between them so that the optimiser sees continuous values.

use crate::physics::limits::Invalid;
use crate::physics::number::Number;
use std::f64::consts::PI;

/// The default polar (NACA 6409 stand-in), embedded at build time.
pub const DEFAULT_POLAR_CSV: &str = include_str!("../../data/polar-naca6409.csv");

/// Width of each blend band, radians (4 degrees).
const BLEND_BAND_RAD: f64 = 4.0 * PI / 180.0;

/// One coefficient as a natural cubic spline over the alpha knots.
#[derive(Debug, Clone)]
struct Spline {
    /// Per interval `i`: value, slope, curvature/2, and third-derivative/6 at knot `i`.
    coefficients: Vec<[f64; 4]>,
    /// Value and slope at the first and last knot (for the linear extension in the bands).
    start: (f64, f64),
    end: (f64, f64),
}

impl Spline {
    /// The spline of the values times `factor` (a spline is linear in its data).
    fn scaled(&self, factor: f64) -> Self {
        Self {
            coefficients: self
                .coefficients
                .iter()
                .map(|c| c.map(|x| x * factor))
                .collect(),
            start: (self.start.0 * factor, self.start.1 * factor),
            end: (self.end.0 * factor, self.end.1 * factor),
        }
    }

    /// Natural cubic spline (zero second derivative at both ends) through `(x, y)`.
    fn natural(x: &[f64], y: &[f64]) -> Self {
        let n = x.len();
        let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
        // Tridiagonal system for the second derivatives m[1..n-1] (Thomas algorithm).
        let mut m = vec![0.0; n];
        let mut diag = vec![0.0; n];
        let mut rhs = vec![0.0; n];
        for i in 1..n - 1 {
            diag[i] = 2.0 * (h[i - 1] + h[i]);
            rhs[i] = 6.0 * ((y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1]);
        }
        for i in 2..n - 1 {
            let factor = h[i - 1] / diag[i - 1];
            diag[i] -= factor * h[i - 1];
            rhs[i] -= factor * rhs[i - 1];
        }
        for i in (1..n - 1).rev() {
            m[i] = (rhs[i] - h[i] * m[i + 1]) / diag[i];
        }
        let coefficients: Vec<[f64; 4]> = (0..n - 1)
            .map(|i| {
                let slope = (y[i + 1] - y[i]) / h[i] - h[i] * (2.0 * m[i] + m[i + 1]) / 6.0;
                [y[i], slope, m[i] / 2.0, (m[i + 1] - m[i]) / (6.0 * h[i])]
            })
            .collect();
        let last = coefficients[n - 2];
        let hl = h[n - 2];
        let end_value = last[0] + hl * (last[1] + hl * (last[2] + hl * last[3]));
        let end_slope = last[1] + hl * (2.0 * last[2] + 3.0 * hl * last[3]);
        Self {
            start: (y[0], coefficients[0][1]),
            end: (end_value, end_slope),
            coefficients,
        }
    }

    #[inline(always)]
    fn eval<T: Number>(&self, interval: usize, dx: T) -> T {
        let [a, b, c, d] = self.coefficients[interval];
        ((dx * d + c) * dx + b) * dx + a
    }

    /// Value and slope on knot interval `interval` at offset `dx`.
    #[inline(always)]
    fn eval_with_slope(&self, interval: usize, dx: f64) -> (f64, f64) {
        let [a, b, c, d] = self.coefficients[interval];
        (
            ((dx * d + c) * dx + b) * dx + a,
            (3.0 * d * dx + 2.0 * c) * dx + b,
        )
    }
}

/// The low-angle table at one Reynolds number.
#[derive(Debug, Clone)]
struct Section {
    reynolds: f64,
    lift: Spline,
    drag: Spline,
}

/// Lift and drag coefficients for any angle of attack and Reynolds number.
#[derive(Debug, Clone)]
pub struct Polar {
    /// Alpha knots, radians, shared by every Reynolds number.
    alpha_rad: Vec<f64>,
    /// Knot spacing when the grid is uniform (fast interval lookup), else `None`.
    /// `1 / step` of a uniform alpha grid (a multiplication, not a division, per lookup), else
    /// `None`.
    inverse_uniform_step: Option<f64>,
    sections: Vec<Section>,
    /// The branch-free table of the strip kernel, where both grids are uniform.
    lookup: Option<Lookup>,
    /// The CSV text it was read from (stored with sweeps, so results can be traced to it).
    csv: String,
}

impl Polar {
    /// The same polar with the tabulated lift and drag coefficients multiplied by `lift` and
    /// `drag` (MODEL.md section 10): the low-angle region scales and fades through the blend
    /// bands; the trigonometric high-angle model is unchanged.
    pub fn scaled(&self, lift: f64, drag: f64) -> Self {
        Self {
            sections: self
                .sections
                .iter()
                .map(|section| Section {
                    reynolds: section.reynolds,
                    lift: section.lift.scaled(lift),
                    drag: section.drag.scaled(drag),
                })
                .collect(),
            lookup: self.lookup.as_ref().map(|l| l.scaled(lift, drag)),
            ..self.clone()
        }
    }

    /// The CSV text the polar was read from.
    pub fn source_csv(&self) -> &str {
        &self.csv
    }

    /// The default polar of `data/polar-naca6409.csv`.
    pub fn default_naca6409() -> Self {
        Self::from_csv_str(DEFAULT_POLAR_CSV).expect("the embedded polar is valid")
    }

    /// Reads a polar from CSV text with the header `reynolds,alpha_deg,cl,cd` (lines starting
    /// with `#` are comments). The table must be rectangular (the same alpha grid at every
    /// Reynolds number), sorted, finite, with at least 4 alpha points per Reynolds number.
    /// A refusal names the column (`key`) and the line.
    pub fn from_csv_str(text: &str) -> Result<Self, Invalid> {
        let err = |line: usize, key: &str, msg: String| Invalid::new(key, msg).at_line(line);
        // The rows' shape by serde (the csv crate): named columns, numbers; then their values.
        #[derive(serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Row {
            reynolds: f64,
            alpha_deg: f64,
            cl: f64,
            cd: f64,
        }
        const COLUMNS: [&str; 4] = ["reynolds", "alpha_deg", "cl", "cd"];
        let mut reader = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        // The header is the first line that is neither blank nor a comment.
        let header_line = text
            .lines()
            .position(|l| {
                let l = l.trim();
                !l.is_empty() && !l.starts_with('#')
            })
            .map_or(1, |i| i + 1);
        let header_seen = match reader.headers() {
            Ok(h) if h.is_empty() || (h.len() == 1 && h[0].is_empty()) => false,
            Ok(h) if h.iter().eq(COLUMNS) => true,
            Ok(h) => {
                let found: Vec<&str> = h.iter().collect();
                return Err(err(
                    header_line,
                    "header",
                    format!(
                        "expected the header `reynolds,alpha_deg,cl,cd`, found `{}`",
                        found.join(",")
                    ),
                ));
            }
            Err(e) => return Err(err(header_line, "header", e.to_string())),
        };
        let mut rows: Vec<(usize, [f64; 4])> = Vec::new();
        let mut record = csv::StringRecord::new();
        loop {
            let line_no = reader.position().line() as usize;
            match reader.read_record(&mut record) {
                Ok(false) => break,
                Ok(true) => {}
                Err(e) => {
                    // Unequal row lengths (and malformed quoting) are the reader's refusals.
                    let line = e.position().map(|p| p.line() as usize).unwrap_or(line_no);
                    let message = match e.kind() {
                        csv::ErrorKind::UnequalLengths { len, .. } => {
                            format!("expected 4 comma-separated values, found {len}")
                        }
                        _ => e.to_string(),
                    };
                    return Err(err(line, "", message));
                }
            }
            let line_no = record
                .position()
                .map(|p| p.line() as usize)
                .unwrap_or(line_no);
            if record.iter().all(str::is_empty) {
                continue;
            }
            let row: Row = record.deserialize(reader.headers().ok()).map_err(|e| {
                let field = match e.kind() {
                    csv::ErrorKind::Deserialize { err, .. } => err.field(),
                    _ => None,
                };
                let (key, cell) = match field {
                    Some(i) => (
                        COLUMNS.get(i as usize).copied().unwrap_or(""),
                        record.get(i as usize).unwrap_or(""),
                    ),
                    None => ("", ""),
                };
                err(line_no, key, format!("`{cell}` is not a finite number"))
            })?;
            let values = [row.reynolds, row.alpha_deg, row.cl, row.cd];
            if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                return Err(err(
                    line_no,
                    COLUMNS[k],
                    format!("`{}` is not a finite number", &record[k]),
                ));
            }
            if values[0] <= 0.0 {
                return Err(err(line_no, "reynolds", "must be positive".to_string()));
            }
            if !(-180.0..=180.0).contains(&values[1]) {
                return Err(err(
                    line_no,
                    "alpha_deg",
                    "allowed -180 to 180 deg".to_string(),
                ));
            }
            if values[3] < 0.0 {
                return Err(err(
                    line_no,
                    "cd",
                    "a drag coefficient must be at least 0".to_string(),
                ));
            }
            rows.push((line_no, values));
        }
        if !header_seen || rows.is_empty() {
            return Err(Invalid::new(
                "",
                "no data rows (expected a header `reynolds,alpha_deg,cl,cd` and rows)",
            ));
        }
        // Group consecutive rows by Reynolds number.
        let mut groups: Vec<Vec<(usize, [f64; 4])>> = Vec::new();
        for row in rows {
            match groups.last_mut() {
                Some(group) if group[0].1[0] == row.1[0] => group.push(row),
                _ => groups.push(vec![row]),
            }
        }
        for pair in groups.windows(2) {
            if pair[1][0].1[0] <= pair[0][0].1[0] {
                return Err(err(
                    pair[1][0].0,
                    "reynolds",
                    "Reynolds numbers must be sorted strictly ascending, each in one block"
                        .to_string(),
                ));
            }
        }
        let alpha_deg: Vec<f64> = groups[0].iter().map(|(_, v)| v[1]).collect();
        if alpha_deg.len() < 4 {
            return Err(err(
                groups[0][0].0,
                "alpha_deg",
                format!(
                    "needs at least 4 alpha points per Reynolds number, found {}",
                    alpha_deg.len()
                ),
            ));
        }
        for group in &groups {
            for w in group.windows(2) {
                if w[1].1[1] <= w[0].1[1] {
                    return Err(err(
                        w[1].0,
                        "alpha_deg",
                        "alpha must be sorted strictly ascending within each Reynolds number"
                            .to_string(),
                    ));
                }
            }
            let grid: Vec<f64> = group.iter().map(|(_, v)| v[1]).collect();
            if grid != alpha_deg {
                return Err(err(
                    group[0].0,
                    "alpha_deg",
                    format!(
                        "the table is not rectangular: Re = {} has a different alpha grid from Re = {}",
                        group[0].1[0], groups[0][0].1[0]
                    ),
                ));
            }
        }
        let alpha_rad: Vec<f64> = alpha_deg.iter().map(|a| a.to_radians()).collect();
        let sections: Vec<Section> = groups
            .iter()
            .map(|group| {
                let cl: Vec<f64> = group.iter().map(|(_, v)| v[2]).collect();
                let cd: Vec<f64> = group.iter().map(|(_, v)| v[3]).collect();
                Section {
                    reynolds: group[0].1[0],
                    lift: Spline::natural(&alpha_rad, &cl),
                    drag: Spline::natural(&alpha_rad, &cd),
                }
            })
            .collect();
        let step = alpha_rad[1] - alpha_rad[0];
        let uniform = alpha_rad
            .windows(2)
            .all(|w| ((w[1] - w[0]) - step).abs() < 1e-9 * step);
        let lookup = uniform
            .then(|| Lookup::new(&alpha_rad, &sections))
            .flatten();
        Ok(Self {
            csv: text.to_string(),
            inverse_uniform_step: uniform.then_some(1.0 / step),
            alpha_rad,
            sections,
            lookup,
        })
    }

    /// The range of angles covered by the table, radians.
    pub fn table_alpha_range_rad(&self) -> (f64, f64) {
        (self.alpha_rad[0], *self.alpha_rad.last().unwrap())
    }

    /// The Reynolds numbers of the table.
    pub fn reynolds_numbers(&self) -> Vec<f64> {
        self.sections.iter().map(|s| s.reynolds).collect()
    }

    /// The high-angle trigonometric model: `(cl, cd)`.
    pub fn trig_model<T: Number>(alpha: T) -> (T, T) {
        let (s, c) = (alpha * 2.0).sin_cos();
        (s * 1.64, T::constant(1.135) - c * 1.05)
    }

    /// Index of the knot interval holding `alpha` (inside the table range).
    #[inline(always)]
    fn interval(&self, alpha: f64) -> usize {
        let last = self.alpha_rad.len() - 2;
        match self.inverse_uniform_step {
            Some(inverse) => (((alpha - self.alpha_rad[0]) * inverse) as usize).min(last),
            None => self.alpha_rad[1..=last].partition_point(|&a| a <= alpha),
        }
    }

    /// The tabulated model of one section at `alpha`: the spline on knot interval `interval`,
    /// or, outside the table (`interval` is `None`), its linear extension with the end slope.
    #[inline(always)]
    fn low_angle_section<T: Number>(&self, section: &Section, alpha: T, place: Place) -> (T, T) {
        match place {
            Place::Above(hi) => {
                let dx = alpha - hi;
                (
                    dx * section.lift.end.1 + section.lift.end.0,
                    dx * section.drag.end.1 + section.drag.end.0,
                )
            }
            Place::Below(lo) => {
                let dx = alpha - lo;
                (
                    dx * section.lift.start.1 + section.lift.start.0,
                    dx * section.drag.start.1 + section.drag.start.0,
                )
            }
            Place::Inside(i) => {
                let dx = alpha - self.alpha_rad[i];
                (section.lift.eval(i, dx), section.drag.eval(i, dx))
            }
        }
    }

    /// The low-angle model at `alpha`, interpolated linearly in Reynolds number (clamped to the
    /// table's range).
    #[inline(always)]
    fn low_angle<T: Number>(&self, alpha: T, reynolds: T, place: Place) -> (T, T) {
        let re = reynolds.re();
        let sections = &self.sections;
        let last = sections.len() - 1;
        // A NaN Reynolds number takes the first branch (no index underflow below).
        if last == 0 || re.is_nan() || re <= sections[0].reynolds {
            return self.low_angle_section(&sections[0], alpha, place);
        }
        if re >= sections[last].reynolds {
            return self.low_angle_section(&sections[last], alpha, place);
        }
        let k = sections.partition_point(|s| s.reynolds <= re) - 1;
        let (s0, s1) = (&sections[k], &sections[k + 1]);
        let t = (reynolds - s0.reynolds) * (1.0 / (s1.reynolds - s0.reynolds));
        let (l0, d0) = self.low_angle_section(s0, alpha, place);
        let (l1, d1) = self.low_angle_section(s1, alpha, place);
        (l0 + (l1 - l0) * t, d0 + (d1 - d0) * t)
    }

    /// Lift and drag coefficients `(cl, cd)` at angle of attack `alpha` (radians, any value:
    /// it is wrapped to (-pi, pi]) and Reynolds number `reynolds`.
    pub fn coefficients<T: Number>(&self, alpha: T, reynolds: T) -> (T, T) {
        let mut alpha = alpha;
        let a = alpha.re();
        if !(a > -PI && a <= PI) {
            let wrapped = a - 2.0 * PI * ((a - PI) / (2.0 * PI)).ceil();
            alpha += wrapped - a;
        }
        self.coefficients_with(alpha, reynolds, || {
            let (s, c) = (alpha * 2.0).sin_cos();
            (s, c)
        })
    }

    /// As [`Polar::coefficients`] for `alpha` already in (-pi, pi], with `sin 2α` and `cos 2α`
    /// supplied by `double_angle` (called only where the trigonometric model is needed; the
    /// blade-element pass forms them from the velocity without trigonometry).
    #[inline(always)]
    pub fn coefficients_with<T: Number>(
        &self,
        alpha: T,
        reynolds: T,
        double_angle: impl FnOnce() -> (T, T),
    ) -> (T, T) {
        let a = alpha.re();
        let (lo, hi) = (self.alpha_rad[0], *self.alpha_rad.last().unwrap());
        let trig = |(s, c): (T, T)| (s * 1.64, T::constant(1.135) - c * 1.05);
        let (place, s) = if a > hi {
            (Place::Above(hi), (alpha - hi) * (1.0 / BLEND_BAND_RAD))
        } else if a < lo {
            (Place::Below(lo), (alpha - lo) * (-1.0 / BLEND_BAND_RAD))
        } else {
            return self.low_angle(alpha, reynolds, Place::Inside(self.interval(a)));
        };
        if s.re() >= 1.0 {
            return trig(double_angle());
        }
        // Smoothstep weight of the low-angle model: 1 at the table's end, 0 at the band's edge.
        let weight = T::constant(1.0) - s * s * (T::constant(3.0) - s * 2.0);
        let (cl_low, cd_low) = self.low_angle(alpha, reynolds, place);
        let (cl_trig, cd_trig) = trig(double_angle());
        (
            cl_trig + (cl_low - cl_trig) * weight,
            cd_trig + (cd_low - cd_trig) * weight,
        )
    }
}

/// Lift and drag coefficients with their partial derivatives, from
/// [`Polar::coefficients_and_partials`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoefficientPartials {
    /// `[cl, cd]`.
    pub value: [f64; 2],
    /// `[dcl/dα, dcd/dα]`, per radian.
    pub d_alpha: [f64; 2],
    /// `[dcl/dRe, dcd/dRe]`.
    pub d_reynolds: [f64; 2],
}

impl Polar {
    /// As [`Polar::coefficients_with`] in plain `f64`, with the exact partial derivatives of
    /// `(cl, cd)` in alpha and in Reynolds number (the strip kernel's gradients; the same
    /// branches, so the values are those of `coefficients_with`, and the partials those a dual
    /// number would carry through it). `sin_2a` and `cos_2a` are `sin 2α` and `cos 2α`.
    #[inline(always)]
    pub fn coefficients_and_partials(
        &self,
        alpha: f64,
        reynolds: f64,
        sin_2a: f64,
        cos_2a: f64,
    ) -> CoefficientPartials {
        let (lo, hi) = (self.alpha_rad[0], *self.alpha_rad.last().unwrap());
        let (place, s, ds) = if alpha > hi {
            (
                Place::Above(hi),
                (alpha - hi) * (1.0 / BLEND_BAND_RAD),
                1.0 / BLEND_BAND_RAD,
            )
        } else if alpha < lo {
            (
                Place::Below(lo),
                (alpha - lo) * (-1.0 / BLEND_BAND_RAD),
                -1.0 / BLEND_BAND_RAD,
            )
        } else {
            return self.low_angle_partials(alpha, reynolds, Place::Inside(self.interval(alpha)));
        };
        // cl = 1.64·sin 2α, cd = 1.135 - 1.05·cos 2α.
        let trig = CoefficientPartials {
            value: [1.64 * sin_2a, 1.135 - 1.05 * cos_2a],
            d_alpha: [3.28 * cos_2a, 2.1 * sin_2a],
            d_reynolds: [0.0, 0.0],
        };
        if s >= 1.0 {
            return trig;
        }
        let weight = 1.0 - s * s * (3.0 - s * 2.0);
        let d_weight = -(6.0 * s - 6.0 * s * s) * ds;
        let low = self.low_angle_partials(alpha, reynolds, place);
        let mut out = trig;
        for c in 0..2 {
            let gap = low.value[c] - trig.value[c];
            out.value[c] = trig.value[c] + gap * weight;
            out.d_alpha[c] =
                trig.d_alpha[c] + (low.d_alpha[c] - trig.d_alpha[c]) * weight + gap * d_weight;
            out.d_reynolds[c] = low.d_reynolds[c] * weight;
        }
        out
    }

    /// Value and alpha-slope of one section's low-angle model (see `low_angle_section`).
    #[inline(always)]
    fn section_partials(&self, section: &Section, alpha: f64, place: Place) -> [(f64, f64); 2] {
        [&section.lift, &section.drag].map(|spline| self.spline_with_slope(spline, alpha, place))
    }

    /// Value and alpha-slope of one coefficient's spline at `place`: on its knot interval, or
    /// its linear extension beyond the table's ends.
    #[inline(always)]
    fn spline_with_slope(&self, spline: &Spline, alpha: f64, place: Place) -> (f64, f64) {
        match place {
            Place::Above(hi) => ((alpha - hi) * spline.end.1 + spline.end.0, spline.end.1),
            Place::Below(lo) => (
                (alpha - lo) * spline.start.1 + spline.start.0,
                spline.start.1,
            ),
            Place::Inside(i) => spline.eval_with_slope(i, alpha - self.alpha_rad[i]),
        }
    }

    /// The low-angle model with its partials, interpolated linearly in Reynolds number (see
    /// `low_angle`; the clamped ends have no Reynolds-number slope).
    #[inline(always)]
    fn low_angle_partials(&self, alpha: f64, reynolds: f64, place: Place) -> CoefficientPartials {
        let sections = &self.sections;
        let last = sections.len() - 1;
        let single = |section: &Section| {
            let [(cl, cl_a), (cd, cd_a)] = self.section_partials(section, alpha, place);
            CoefficientPartials {
                value: [cl, cd],
                d_alpha: [cl_a, cd_a],
                d_reynolds: [0.0, 0.0],
            }
        };
        if last == 0 || reynolds.is_nan() || reynolds <= sections[0].reynolds {
            return single(&sections[0]);
        }
        if reynolds >= sections[last].reynolds {
            return single(&sections[last]);
        }
        let k = sections.partition_point(|s| s.reynolds <= reynolds) - 1;
        let (s0, s1) = (&sections[k], &sections[k + 1]);
        let inv_width = 1.0 / (s1.reynolds - s0.reynolds);
        let t = (reynolds - s0.reynolds) * inv_width;
        let a = self.section_partials(s0, alpha, place);
        let b = self.section_partials(s1, alpha, place);
        let mut out = CoefficientPartials {
            value: [0.0; 2],
            d_alpha: [0.0; 2],
            d_reynolds: [0.0; 2],
        };
        for c in 0..2 {
            out.value[c] = a[c].0 + (b[c].0 - a[c].0) * t;
            out.d_alpha[c] = a[c].1 + (b[c].1 - a[c].1) * t;
            out.d_reynolds[c] = (b[c].0 - a[c].0) * inv_width;
        }
        out
    }
}

/// The low-angle table laid out for the strip kernel (where the alpha and Reynolds grids are
/// both uniform): one row per Reynolds interval and alpha slot holding the cubic coefficients of
/// lift and drag at the interval's lower Reynolds number and their change to the upper one. The
/// slots are the knot intervals plus one linear extension below the table and one above, so a
/// lookup is two clamped floors and one row: no search and no branch.
///
/// A row is ordered by power of the angle offset, the four [`quantity`] side by side
/// (`row[power][quantity]`), so that a strip's four cubics are one four-wide Horner scheme on
/// the row as it lies in memory: no transpose of rows into columns.
#[derive(Debug, Clone)]
struct Lookup {
    lo: f64,
    hi: f64,
    inverse_step: f64,
    /// Knot intervals plus the two extensions.
    slots: usize,
    /// The alpha spacing.
    step: f64,
    /// Lowest and highest tabulated Reynolds number.
    reynolds_first: f64,
    reynolds_last: f64,
    /// `1 / ` the Reynolds spacing (0 for a single table).
    inverse_reynolds_step: f64,
    /// Reynolds intervals (1 for a single table).
    intervals: usize,
    /// The Reynolds spacing (0 for a single table).
    reynolds_step: f64,
    /// Per `interval·slots + slot`, the `[value, slope, curvature/2, third/6]` rows of the four
    /// [`quantity`]: `rows[r][power][quantity]`.
    rows: Vec<Aligned<[[f64; 4]; 4]>>,
}

/// The four quantities of a kernel table row, in the order a row holds them.
mod quantity {
    /// Lift at the interval's lower Reynolds number.
    pub const LIFT: usize = 0;
    /// Drag at the lower Reynolds number.
    pub const DRAG: usize = 1;
    /// Lift's change to the upper Reynolds number.
    pub const LIFT_CHANGE: usize = 2;
    /// Drag's change to the upper Reynolds number.
    pub const DRAG_CHANGE: usize = 3;
}

impl Lookup {
    /// The table of `sections` on the uniform grid `alpha_rad`, if their Reynolds numbers are
    /// uniformly spaced too (else the kernel keeps the general lookup).
    fn new(alpha_rad: &[f64], sections: &[Section]) -> Option<Self> {
        let reynolds: Vec<f64> = sections.iter().map(|s| s.reynolds).collect();
        let intervals = reynolds.len().saturating_sub(1).max(1);
        let reynolds_step = if reynolds.len() > 1 {
            reynolds[1] - reynolds[0]
        } else {
            0.0
        };
        // The kernel computes each interval's lower Reynolds number as `first + k·step`, so the
        // table must be uniform to rounding (else the general lookup serves).
        let uniform = reynolds
            .iter()
            .enumerate()
            .all(|(k, &r)| (r - (reynolds[0] + k as f64 * reynolds_step)).abs() <= 1e-12 * r.abs());
        if !uniform {
            return None;
        }
        let knots = alpha_rad.len();
        let (lo, hi) = (alpha_rad[0], alpha_rad[knots - 1]);
        let slots = knots + 1;
        let step = alpha_rad[1] - alpha_rad[0];
        // One coefficient's four numbers in `slot` of `spline`, about the knot the slot starts
        // at, then re-expanded about the origin the kernel computes ([`slot_origin`]; the grid
        // is uniform only to 1e-9, so the two can differ).
        let cubic = |spline: &Spline, slot: usize| -> [f64; 4] {
            let (knot, c) = if slot == 0 {
                (lo, [spline.start.0, spline.start.1, 0.0, 0.0])
            } else if slot == slots - 1 {
                (hi, [spline.end.0, spline.end.1, 0.0, 0.0])
            } else {
                (alpha_rad[slot - 1], spline.coefficients[slot - 1])
            };
            let h = slot_origin(lo, step, slot as f64, (slots - 1) as f64) - knot;
            [
                ((c[3] * h + c[2]) * h + c[1]) * h + c[0],
                (3.0 * c[3] * h + 2.0 * c[2]) * h + c[1],
                3.0 * c[3] * h + c[2],
                c[3],
            ]
        };
        let mut rows = Vec::with_capacity(intervals * slots);
        for k in 0..intervals {
            let lower = &sections[k];
            let upper = sections.get(k + 1).unwrap_or(lower);
            for slot in 0..slots {
                let (lift, drag) = (cubic(&lower.lift, slot), cubic(&lower.drag, slot));
                let (lift_up, drag_up) = (cubic(&upper.lift, slot), cubic(&upper.drag, slot));
                let row = std::array::from_fn(|power| {
                    let mut at = [0.0; 4];
                    at[quantity::LIFT] = lift[power];
                    at[quantity::DRAG] = drag[power];
                    at[quantity::LIFT_CHANGE] = lift_up[power] - lift[power];
                    at[quantity::DRAG_CHANGE] = drag_up[power] - drag[power];
                    at
                });
                rows.push(Aligned(row));
            }
        }
        Some(Self {
            lo,
            hi,
            inverse_step: 1.0 / step,
            step,
            slots,
            reynolds_first: reynolds[0],
            reynolds_last: reynolds[reynolds.len() - 1],
            inverse_reynolds_step: if reynolds_step > 0.0 {
                1.0 / reynolds_step
            } else {
                0.0
            },
            intervals,
            reynolds_step,
            rows,
        })
    }

    /// The same table with lift and drag multiplied (the coefficients are linear in the data).
    fn scaled(&self, lift: f64, drag: f64) -> Self {
        let mut out = self.clone();
        let mut factor = [0.0; 4];
        factor[quantity::LIFT] = lift;
        factor[quantity::LIFT_CHANGE] = lift;
        factor[quantity::DRAG] = drag;
        factor[quantity::DRAG_CHANGE] = drag;
        for row in &mut out.rows {
            for power in row.iter_mut() {
                for (x, f) in power.iter_mut().zip(factor) {
                    *x *= f;
                }
            }
        }
        out
    }

    /// `(cl, cd)` of a block of strips and, with `PARTIALS`, their partials in alpha and Re:
    /// the model of [`Polar::coefficients_with`], its branches taken by selects and its indices
    /// clamped into the table, so that the loops have no branch (the index pass and the blend
    /// pass vectorise across strips, the cubics within a strip's row).
    #[inline(always)]
    fn block<const PARTIALS: bool, const B: usize, C: RowCubics>(
        &self,
        cubics: C,
        alpha: &[f64; B],
        reynolds: &[f64; B],
        velocity: &BlockVelocity<'_, B>,
        out: &mut BlockCoefficients<B>,
        partials: &mut BlockPartials<B>,
    ) {
        // A block wholly inside the table (half of them in cruise, few in hover) skips the
        // blend with the trigonometric model, whose select would take the table's values anyway.
        let (lo, hi) = (self.lo, self.hi);
        let inside = alpha
            .iter()
            .fold(true, |all, &a| all & (a >= lo) & (a <= hi));
        if inside {
            self.block_in::<PARTIALS, true, B, C>(cubics, alpha, reynolds, velocity, out, partials)
        } else {
            self.block_in::<PARTIALS, false, B, C>(cubics, alpha, reynolds, velocity, out, partials)
        }
    }

    /// [`Lookup::block`] with `INSIDE`: every angle is known to lie in the table.
    #[inline(always)]
    fn block_in<const PARTIALS: bool, const INSIDE: bool, const B: usize, C: RowCubics>(
        &self,
        cubics: C,
        alpha: &[f64; B],
        reynolds: &[f64; B],
        velocity: &BlockVelocity<'_, B>,
        out: &mut BlockCoefficients<B>,
        partials: &mut BlockPartials<B>,
    ) {
        let last_slot = (self.slots - 1) as f64;
        let last_interval = (self.intervals - 1) as f64;
        let inv_band = 1.0 / BLEND_BAND_RAD;
        let mut index = Aligned([0u32; B]);
        let mut offset = Aligned([0.0; B]);
        let mut fraction = Aligned([0.0; B]);
        for i in 0..B {
            let (a, re) = (alpha[i], reynolds[i]);
            // `max` then `min` also send NaN to slot 0, so the index is always in the table.
            let slot = (((a - self.lo) * self.inverse_step).floor() + 1.0)
                .max(0.0)
                .min(last_slot);
            let k = ((re - self.reynolds_first) * self.inverse_reynolds_step)
                .floor()
                .max(0.0)
                .min(last_interval);
            // The slot's origin and the interval's lower Reynolds number from the uniform grids
            // (computed in this vectorised pass, not loaded strip by strip).
            let origin = slot_origin(self.lo, self.step, slot, last_slot);
            let reynolds_at = self.reynolds_first + k * self.reynolds_step;
            // SAFETY: a whole number clamped into [0, intervals·slots), which fits a u32 (more
            // would be 2^32 rows of 128 bytes).
            index[i] = unsafe { (k * self.slots as f64 + slot).to_int_unchecked::<u32>() };
            offset[i] = a - origin;
            fraction[i] = ((re - reynolds_at) * self.inverse_reynolds_step).clamp(0.0, 1.0);
        }
        // Strip by strip, the four cubics of its row as one four-wide Horner scheme (the row's
        // four loads are whole vectors), then the Reynolds interpolation: the low-angle values
        // and, with `PARTIALS`, their alpha slopes and the raw Reynolds changes, which the blend
        // pass below finishes.
        for i in 0..B {
            // SAFETY: every index is in the table (clamped above).
            let row = unsafe { &self.rows.get_unchecked(index[i] as usize).0 };
            let at = cubics.at::<PARTIALS>(row, offset[i], fraction[i]);
            out.cl[i] = at.low[0];
            out.cd[i] = at.low[1];
            if PARTIALS {
                partials.cl_alpha[i] = at.low_slope[0];
                partials.cd_alpha[i] = at.low_slope[1];
                partials.cl_reynolds[i] = at.change[0];
                partials.cd_reynolds[i] = at.change[1];
            }
        }
        if INSIDE && !PARTIALS {
            // The table's values are the coefficients.
            return;
        }
        for i in 0..B {
            let (a, re) = (alpha[i], reynolds[i]);
            let low = [out.cl[i], out.cd[i]];
            // Smoothstep weight of the low-angle model: 1 in the table, 0 past the blend bands.
            let above = (a - self.hi) * inv_band;
            let below = (self.lo - a) * inv_band;
            let s = above.max(below).clamp(0.0, 1.0);
            let inside = INSIDE || s == 0.0;
            let weight = (-(s * s)).mul_add(s.mul_add(-2.0, 3.0), 1.0);
            let (sin_2a, cos_2a) = velocity.double_angle(i);
            let trig = [1.64 * sin_2a, (-1.05_f64).mul_add(cos_2a, 1.135)];
            let value = [0, 1].map(|c| {
                let blended = (low[c] - trig[c]).mul_add(weight, trig[c]);
                if inside { low[c] } else { blended }
            });
            out.cl[i] = value[0];
            out.cd[i] = value[1];
            if PARTIALS {
                let low_slope = [partials.cl_alpha[i], partials.cd_alpha[i]];
                let change = [partials.cl_reynolds[i], partials.cd_reynolds[i]];
                let trig_slope = [3.28 * cos_2a, 2.1 * sin_2a];
                let ds = if above > 0.0 { inv_band } else { -inv_band };
                let d_weight = -(6.0 * s - 6.0 * s * s) * ds;
                // The clamped Reynolds ends have no slope.
                let interpolated = re > self.reynolds_first && re < self.reynolds_last;
                let per_reynolds = if interpolated {
                    self.inverse_reynolds_step * weight
                } else {
                    0.0
                };
                let d_alpha = [0, 1].map(|c| {
                    let gap = low[c] - trig[c];
                    let blended = gap.mul_add(
                        d_weight,
                        (low_slope[c] - trig_slope[c]).mul_add(weight, trig_slope[c]),
                    );
                    if inside { low_slope[c] } else { blended }
                });
                partials.cl_alpha[i] = d_alpha[0];
                partials.cd_alpha[i] = d_alpha[1];
                partials.cl_reynolds[i] = change[0] * per_reynolds;
                partials.cd_reynolds[i] = change[1] * per_reynolds;
            }
        }
    }
}

/// A strip's four cubics of a kernel table row at its angle offset, mixed across the Reynolds
/// interval (`[lift, drag]` each).
#[derive(Debug, Clone, Copy)]
pub struct RowAt {
    /// The low-angle coefficients.
    pub low: [f64; 2],
    /// Their slopes in alpha (with `SLOPE`, else zero).
    pub low_slope: [f64; 2],
    /// Their change across the Reynolds interval (with `SLOPE`, else zero).
    pub change: [f64; 2],
}

/// How the strip kernel evaluates a strip's row ([`RowAt`]): the four quantities of each power
/// lie side by side, so the four cubics are one four-wide Horner scheme. The arithmetic is the
/// same in every implementation (the same bits).
pub trait RowCubics: Copy {
    /// The row's cubics at angle offset `dx`, mixed at Reynolds fraction `t`; their slopes and
    /// changes with `SLOPE`.
    fn at<const SLOPE: bool>(self, row: &[[f64; 4]; 4], dx: f64, t: f64) -> RowAt;
}

/// In plain code (the kernel's plain variant).
#[derive(Debug, Clone, Copy)]
pub struct PlainCubics;

impl RowCubics for PlainCubics {
    #[inline(always)]
    fn at<const SLOPE: bool>(self, row: &[[f64; 4]; 4], dx: f64, t: f64) -> RowAt {
        use quantity::{DRAG, DRAG_CHANGE, LIFT, LIFT_CHANGE};
        let horner = |a: [f64; 4], b: [f64; 4]| -> [f64; 4] {
            std::array::from_fn(|q| a[q].mul_add(dx, b[q]))
        };
        let mix = |v: [f64; 4]| {
            [
                v[LIFT_CHANGE].mul_add(t, v[LIFT]),
                v[DRAG_CHANGE].mul_add(t, v[DRAG]),
            ]
        };
        let v = horner(horner(horner(row[3], row[2]), row[1]), row[0]);
        let mut out = RowAt {
            low: mix(v),
            low_slope: [0.0; 2],
            change: [0.0; 2],
        };
        if SLOPE {
            let slope = horner(row[3].map(|c| 3.0 * c), row[2].map(|c| 2.0 * c));
            out.low_slope = mix(horner(slope, row[1]));
            out.change = [v[LIFT_CHANGE], v[DRAG_CHANGE]];
        }
        out
    }
}

/// With AVX2 and FMA: one 256-bit vector per power, so a strip's row is four aligned loads and
/// its cubics three fused multiply-adds (the slopes two more). Written with intrinsics because
/// the plain code, compiled for AVX2, was vectorised across strips instead, with four scalar
/// loads and three inserts per vector of one power (slower than the transposes this replaced).
#[cfg(target_arch = "x86_64")]
#[derive(Debug, Clone, Copy)]
pub struct Avx2Cubics(());

#[cfg(target_arch = "x86_64")]
impl Avx2Cubics {
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    pub unsafe fn new() -> Self {
        Self(())
    }
}

#[cfg(target_arch = "x86_64")]
impl RowCubics for Avx2Cubics {
    #[inline(always)]
    fn at<const SLOPE: bool>(self, row: &[[f64; 4]; 4], dx: f64, t: f64) -> RowAt {
        use std::arch::x86_64::{
            __m256d, _mm_fmadd_pd, _mm_set1_pd, _mm_storeu_pd, _mm256_castpd256_pd128,
            _mm256_extractf128_pd, _mm256_fmadd_pd, _mm256_load_pd, _mm256_mul_pd, _mm256_set1_pd,
        };
        const { assert!(quantity::LIFT == 0 && quantity::DRAG == 1) };
        const { assert!(quantity::LIFT_CHANGE == 2 && quantity::DRAG_CHANGE == 3) };
        // SAFETY: a value of this type exists only where the CPU has AVX2 and FMA; each power
        // of a row is 32 bytes at a 32-byte offset of a 64-byte aligned row.
        unsafe {
            let power = |k: usize| _mm256_load_pd(row[k].as_ptr());
            let x = _mm256_set1_pd(dx);
            let tt = _mm_set1_pd(t);
            // `[lift, drag] + t·[lift change, drag change]`, and the changes.
            let mix = |v: __m256d| -> ([f64; 2], [f64; 2]) {
                let (low, change) = (_mm256_castpd256_pd128(v), _mm256_extractf128_pd::<1>(v));
                let (mut mixed, mut changes) = ([0.0; 2], [0.0; 2]);
                _mm_storeu_pd(mixed.as_mut_ptr(), _mm_fmadd_pd(change, tt, low));
                _mm_storeu_pd(changes.as_mut_ptr(), change);
                (mixed, changes)
            };
            let v = _mm256_fmadd_pd(power(3), x, power(2));
            let v = _mm256_fmadd_pd(_mm256_fmadd_pd(v, x, power(1)), x, power(0));
            let (low, change) = mix(v);
            let mut out = RowAt {
                low,
                low_slope: [0.0; 2],
                change: [0.0; 2],
            };
            if SLOPE {
                let slope = _mm256_fmadd_pd(
                    _mm256_mul_pd(power(3), _mm256_set1_pd(3.0)),
                    x,
                    _mm256_mul_pd(power(2), _mm256_set1_pd(2.0)),
                );
                out.low_slope = mix(_mm256_fmadd_pd(slope, x, power(1))).0;
                out.change = change;
            }
            out
        }
    }
}

/// Where the kernel table's alpha slot `slot` (a whole number in `[0, last_slot]`) is measured
/// from: `lo` for the extension below the table and the first knot interval, then one grid step
/// per slot, the last (the extension above) starting at the last knot. The table is built about
/// these origins and the kernel computes them, so both call this.
#[inline(always)]
fn slot_origin(lo: f64, step: f64, slot: f64, last_slot: f64) -> f64 {
    lo + (slot - 1.0).max(0.0).min(last_slot - 1.0) * step
}

/// A value on a 64-byte boundary: the strip kernel's scratch arrays are written and read as
/// whole AVX-512 vectors, and a vector that straddles two cache lines costs two accesses (the
/// stack gave them no better than 16-byte alignment, and `perf annotate` put a quarter of a
/// gradient evaluation's kernel samples on such split stores).
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(64))]
pub struct Aligned<T>(pub T);

impl<T> std::ops::Deref for Aligned<T> {
    type Target = T;
    #[inline(always)]
    fn deref(&self) -> &T {
        &self.0
    }
}

impl<T> std::ops::DerefMut for Aligned<T> {
    #[inline(always)]
    fn deref_mut(&mut self) -> &mut T {
        &mut self.0
    }
}

/// The relative velocity of a block of strips, `(u_x, u_z)`: the kernel forms `sin 2α` and
/// `cos 2α` from it only where an angle lies outside the table (in the blend bands and beyond),
/// since `cos α = -u_x/q` and `sin α = u_z/q` give the double angle without trigonometry.
#[derive(Debug, Clone, Copy)]
pub struct BlockVelocity<'a, const B: usize> {
    /// `u_x`, m/s.
    pub u_x: &'a [f64; B],
    /// `u_z`, m/s.
    pub u_z: &'a [f64; B],
}

impl<const B: usize> BlockVelocity<'_, B> {
    /// `(sin 2α, cos 2α)` of strip `i`; `(0, 0)` for no velocity.
    #[inline(always)]
    pub fn double_angle(&self, i: usize) -> (f64, f64) {
        let (ux, uz) = (self.u_x[i], self.u_z[i]);
        // `1/q²` here, not in the kernel's velocity pass, which then needs it only for partials.
        let inv = inverse_speed_squared(ux, uz);
        (-(ux * uz * 2.0) * inv, ux.mul_add(ux, -(uz * uz)) * inv)
    }
}

/// `q² = u_x² + u_z²` of a strip's relative velocity, the one expression every pass of the
/// strip kernel forms it by (so that its `q`, `1/q²` and double angle agree to the bit).
#[inline(always)]
pub fn speed_squared(ux: f64, uz: f64) -> f64 {
    ux.mul_add(ux, uz * uz)
}

/// `1/q²` ([`speed_squared`]), zero for no velocity (the kernel's lanes past a segment's end),
/// so that every lane stays finite.
#[inline(always)]
pub fn inverse_speed_squared(ux: f64, uz: f64) -> f64 {
    let q2 = speed_squared(ux, uz);
    if q2 > 0.0 { q2.recip() } else { 0.0 }
}

/// Lift and drag coefficients of a block of strips (structure of arrays, for the strip kernel;
/// on a 64-byte boundary, see [`Aligned`]).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
pub struct BlockCoefficients<const B: usize> {
    /// Lift coefficients.
    pub cl: [f64; B],
    /// Drag coefficients.
    pub cd: [f64; B],
}

impl<const B: usize> Default for BlockCoefficients<B> {
    fn default() -> Self {
        Self {
            cl: [0.0; B],
            cd: [0.0; B],
        }
    }
}

/// The partials of [`BlockCoefficients`] in alpha and Reynolds number, where asked for (apart
/// from the values, so that a value pass neither zeroes nor carries them).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
pub struct BlockPartials<const B: usize> {
    /// `dcl/dα`, per radian.
    pub cl_alpha: [f64; B],
    /// `dcd/dα`, per radian.
    pub cd_alpha: [f64; B],
    /// `dcl/dRe`.
    pub cl_reynolds: [f64; B],
    /// `dcd/dRe`.
    pub cd_reynolds: [f64; B],
}

impl<const B: usize> Default for BlockPartials<B> {
    fn default() -> Self {
        Self {
            cl_alpha: [0.0; B],
            cd_alpha: [0.0; B],
            cl_reynolds: [0.0; B],
            cd_reynolds: [0.0; B],
        }
    }
}

impl Polar {
    /// The coefficients of a block of strips for the kernel (with `PARTIALS`, their partials
    /// too): the model of [`Polar::coefficients_with`] and [`Polar::coefficients_and_partials`]
    /// for angles in (-pi, pi] of the relative velocity `velocity`, from the branch-free table
    /// where there is one.
    #[inline(always)]
    pub fn kernel_block<const PARTIALS: bool, const B: usize, C: RowCubics>(
        &self,
        cubics: C,
        alpha: &[f64; B],
        reynolds: &[f64; B],
        velocity: &BlockVelocity<'_, B>,
        out: &mut BlockCoefficients<B>,
        partials: &mut BlockPartials<B>,
    ) {
        match &self.lookup {
            Some(lookup) => {
                lookup.block::<PARTIALS, B, C>(cubics, alpha, reynolds, velocity, out, partials)
            }
            None => {
                for i in 0..B {
                    let (sin_2a, cos_2a) = velocity.double_angle(i);
                    let c = self.coefficients_and_partials(alpha[i], reynolds[i], sin_2a, cos_2a);
                    out.cl[i] = c.value[0];
                    out.cd[i] = c.value[1];
                    partials.cl_alpha[i] = c.d_alpha[0];
                    partials.cd_alpha[i] = c.d_alpha[1];
                    partials.cl_reynolds[i] = c.d_reynolds[0];
                    partials.cd_reynolds[i] = c.d_reynolds[1];
                }
            }
        }
    }
}

/// Where an angle falls relative to the table: on a knot interval, or above/below its ends.
#[derive(Clone, Copy)]
enum Place {
    Inside(usize),
    Above(f64),
    Below(f64),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_spline_reproduces_a_line_and_its_ends() {
        let x = [0.0, 1.0, 2.5, 3.0, 4.0];
        let y: Vec<f64> = x.iter().map(|v| 2.0 * v - 1.0).collect();
        let s = Spline::natural(&x, &y);
        assert!((s.eval(2, 0.25_f64) - (2.0 * 2.75 - 1.0)).abs() < 1e-12);
        assert!((s.end.0 - 7.0).abs() < 1e-12 && (s.end.1 - 2.0).abs() < 1e-12);
    }

    #[test]
    fn wraps_alpha() {
        let p = Polar::default_naca6409();
        let a = p.coefficients(0.3, 1.5e5);
        let b = p.coefficients(0.3 + 2.0 * PI, 1.5e5);
        let c = p.coefficients(0.3 - 4.0 * PI, 1.5e5);
        assert!((a.0 - b.0).abs() < 1e-12 && (a.1 - c.1).abs() < 1e-12);
    }

    /// One strip of angle `alpha` at 1 m/s through [`Polar::kernel_block`], with its relative
    /// velocity as the strip kernel forms it; also `(sin 2α, cos 2α)` as the kernel forms them.
    fn kernel_strip<const PARTIALS: bool>(
        polar: &Polar,
        alpha: f64,
        reynolds: f64,
    ) -> (BlockCoefficients<1>, BlockPartials<1>, (f64, f64)) {
        let (u_x, u_z) = ([-alpha.cos()], [alpha.sin()]);
        let velocity = BlockVelocity {
            u_x: &u_x,
            u_z: &u_z,
        };
        let mut out = BlockCoefficients::<1>::default();
        let mut partials = BlockPartials::<1>::default();
        polar.kernel_block::<PARTIALS, 1, _>(
            PlainCubics,
            &[alpha],
            &[reynolds],
            &velocity,
            &mut out,
            &mut partials,
        );
        (out, partials, velocity.double_angle(0))
    }

    /// One point of [`Polar::kernel_block`], and the double angle it was given.
    fn kernel_point(polar: &Polar, alpha: f64, reynolds: f64) -> (CoefficientPartials, (f64, f64)) {
        let (out, d, double_angle) = kernel_strip::<true>(polar, alpha, reynolds);
        let partials = CoefficientPartials {
            value: [out.cl[0], out.cd[0]],
            d_alpha: [d.cl_alpha[0], d.cd_alpha[0]],
            d_reynolds: [d.cl_reynolds[0], d.cd_reynolds[0]],
        };
        (partials, double_angle)
    }

    /// The values alone, from the kernel's value-only path.
    fn kernel_value(polar: &Polar, alpha: f64, reynolds: f64) -> [f64; 2] {
        let (out, _, _) = kernel_strip::<false>(polar, alpha, reynolds);
        [out.cl[0], out.cd[0]]
    }

    #[test]
    fn the_kernel_table_gives_the_general_lookup_on_every_branch() {
        for polar in [
            Polar::default_naca6409(),
            Polar::default_naca6409().scaled(1.2, 0.5),
        ] {
            assert!(polar.lookup.is_some());
            for i in 0..7201 {
                let alpha = -PI + 2.0 * PI * i as f64 / 7200.0;
                if alpha <= -PI {
                    continue;
                }
                for reynolds in [5e4, 1e5, 1.2e5, 1.5e5, 1.7e5, 2e5, 3e5] {
                    let (kernel, (s, c)) = kernel_point(&polar, alpha, reynolds);
                    let general = polar.coefficients_and_partials(alpha, reynolds, s, c);
                    let value = kernel_value(&polar, alpha, reynolds);
                    let at = format!("alpha {alpha}, Re {reynolds}");
                    assert_eq!(value, kernel.value, "{at}");
                    for c in 0..2 {
                        assert!((kernel.value[c] - general.value[c]).abs() < 1e-14, "{at}");
                        assert!(
                            (kernel.d_alpha[c] - general.d_alpha[c]).abs() < 1e-12,
                            "{at}"
                        );
                        assert!(
                            (kernel.d_reynolds[c] - general.d_reynolds[c]).abs() < 1e-19,
                            "{at}: {} against {}",
                            kernel.d_reynolds[c],
                            general.d_reynolds[c]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn analytic_partials_match_dual_numbers_on_every_branch() {
        use num_dual::DualSVec64;
        let polar = Polar::default_naca6409();
        // Every region: the table, both blend bands, the trigonometric model; every Reynolds
        // branch: clamped below, interpolated, clamped above.
        for i in 0..3601 {
            let alpha = -PI + 2.0 * PI * i as f64 / 3600.0;
            if alpha <= -PI {
                continue;
            }
            for reynolds in [5e4, 1.2e5, 1.7e5, 3e5] {
                let a = DualSVec64::<2>::from_re(alpha).derivative(0);
                let r = DualSVec64::<2>::from_re(reynolds).derivative(1);
                let (cl, cd) = polar.coefficients(a, r);
                let fast = polar.coefficients_and_partials(
                    alpha,
                    reynolds,
                    (2.0 * alpha).sin(),
                    (2.0 * alpha).cos(),
                );
                for (c, dual) in [cl, cd].iter().enumerate() {
                    let eps = dual.eps.0.map(|m| [m[0], m[1]]).unwrap_or([0.0; 2]);
                    let at = format!("alpha {alpha}, Re {reynolds}, coefficient {c}");
                    assert!((fast.value[c] - dual.re).abs() < 1e-14, "{at}");
                    assert!((fast.d_alpha[c] - eps[0]).abs() < 1e-12, "{at}");
                    assert!((fast.d_reynolds[c] - eps[1]).abs() < 1e-18, "{at}");
                }
            }
        }
    }
}
