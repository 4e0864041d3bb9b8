//! Reading a polar from its CSV text (`reynolds,alpha_deg,cl,cd`, and the high-angle model's
//! parameters on `# high_angle:` lines), every refusal naming the column or key and the line.

use super::spline::Spline;
use super::table::Lookup;
use super::{HIGH_ANGLE_PARAMETERS, HighAngle, HighAngleParameters, Polar, Section};
use crate::limits::Invalid;

/// A data row with its line number: `reynolds, alpha_deg, cl, cd`.
type NumberedRow = (usize, [f64; 4]);

/// The columns, in order.
const COLUMNS: [&str; 4] = ["reynolds", "alpha_deg", "cl", "cd"];

/// A refusal at `line` naming `key`.
fn refusal(line: usize, key: &str, message: String) -> Invalid {
    Invalid::new(key, message).at_line(line)
}

impl Polar {
    /// Reads a polar from CSV text with the header `reynolds,alpha_deg,cl,cd` (lines starting
    /// with `#` are comments). The table must be rectangular (the same alpha grid at every
    /// Reynolds number), sorted, finite, with at least 4 alpha points per Reynolds number.
    /// A refusal names the column (`key`) and the line.
    ///
    /// A comment line `# high_angle: lift_peak = 1.64, drag_45 = 0.46` sets parameters of the
    /// high-angle model (docs/model.md section 4); what no such line gives is the paper's.
    pub fn from_csv_str(text: &str) -> Result<Self, Invalid> {
        let high_angle = read_high_angle(text)?;
        let mut reader = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let header_seen = read_header(&mut reader, text)?;
        let rows = read_rows(&mut reader)?;
        if !header_seen || rows.is_empty() {
            return Err(Invalid::new(
                "",
                "no data rows (expected a header `reynolds,alpha_deg,cl,cd` and rows)",
            ));
        }
        let groups = reynolds_blocks(rows)?;
        let alpha_deg = alpha_grid(&groups)?;
        Ok(Self {
            high_angle,
            ..Self::from_blocks(text, &alpha_deg, &groups)
        })
    }

    /// The polar of checked blocks on the grid `alpha_deg`: a spline of each coefficient per
    /// Reynolds number, and the fast lookup where the grid is uniform.
    fn from_blocks(text: &str, alpha_deg: &[f64], groups: &[Vec<NumberedRow>]) -> Self {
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
        Self {
            csv: text.to_string(),
            inverse_uniform_step: uniform.then_some(1.0 / step),
            alpha_rad,
            sections,
            lookup,
            high_angle: HighAngle::PAPER,
        }
    }
}

/// The comment that carries the high-angle model's parameters.
const HIGH_ANGLE_DIRECTIVE: &str = "high_angle:";

/// The high-angle model of the `# high_angle:` lines: `key = value` pairs, comma-separated,
/// each key at most once, over the paper's set.
fn read_high_angle(text: &str) -> Result<HighAngle, Invalid> {
    let mut parameters = HighAngleParameters::PAPER;
    let mut given: Vec<(&str, usize)> = Vec::new();
    let mut last_line = 0;
    for (index, line) in text.lines().enumerate() {
        let Some(pairs) = line
            .trim()
            .strip_prefix('#')
            .map(str::trim_start)
            .and_then(|rest| rest.strip_prefix(HIGH_ANGLE_DIRECTIVE))
        else {
            continue;
        };
        let line_no = index + 1;
        last_line = line_no;
        for pair in pairs.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let (key, value) = pair
                .split_once('=')
                .map_or((pair, ""), |(k, v)| (k.trim(), v.trim()));
            let named = format!("high_angle.{key}");
            let allowed = || {
                let keys: Vec<&str> = HIGH_ANGLE_PARAMETERS.iter().map(|(k, _)| *k).collect();
                format!("unknown high-angle parameter; allowed {}", keys.join(", "))
            };
            if !HIGH_ANGLE_PARAMETERS.iter().any(|(k, _)| *k == key) {
                return Err(refusal(line_no, &named, allowed()));
            }
            if let Some((_, first)) = given.iter().find(|(k, _)| *k == key) {
                return Err(refusal(
                    line_no,
                    &named,
                    format!("given twice (first on line {first})"),
                ));
            }
            let number: f64 = value
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| {
                    refusal(
                        line_no,
                        &named,
                        format!("`{value}` is not a finite number (write `{key} = 1.2`)"),
                    )
                })?;
            given.push((key, line_no));
            parameters.set(key, number);
        }
    }
    HighAngle::new(parameters).map_err(|e| {
        let line = given
            .iter()
            .find(|(k, _)| e.key.strip_prefix("high_angle.") == Some(*k))
            .map_or(last_line, |(_, line)| *line);
        e.at_line(line)
    })
}

/// Checks the header, the first line that is neither blank nor a comment; whether there is one.
fn read_header(reader: &mut csv::Reader<&[u8]>, text: &str) -> Result<bool, Invalid> {
    let header_line = text
        .lines()
        .position(|l| {
            let l = l.trim();
            !l.is_empty() && !l.starts_with('#')
        })
        .map_or(1, |i| i + 1);
    match reader.headers() {
        Ok(h) if h.is_empty() || (h.len() == 1 && h[0].is_empty()) => Ok(false),
        Ok(h) if h.iter().eq(COLUMNS) => Ok(true),
        Ok(h) => {
            let found: Vec<&str> = h.iter().collect();
            Err(refusal(
                header_line,
                "header",
                format!(
                    "expected the header `reynolds,alpha_deg,cl,cd`, found `{}`",
                    found.join(",")
                ),
            ))
        }
        Err(e) => Err(refusal(header_line, "header", e.to_string())),
    }
}

/// Every data row, each checked by itself, with its line number.
fn read_rows(reader: &mut csv::Reader<&[u8]>) -> Result<Vec<NumberedRow>, Invalid> {
    // The rows' shape by serde (the csv crate): named columns, numbers; then their values.
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Row {
        reynolds: f64,
        alpha_deg: f64,
        cl: f64,
        cd: f64,
    }
    let mut rows: Vec<NumberedRow> = Vec::new();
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
                return Err(refusal(line, "", message));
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
            refusal(line_no, key, format!("`{cell}` is not a finite number"))
        })?;
        let values = [row.reynolds, row.alpha_deg, row.cl, row.cd];
        check_row(line_no, &record, values)?;
        rows.push((line_no, values));
    }
    Ok(rows)
}

/// One row's values: finite, a positive Reynolds number, an angle within a turn, drag at least 0.
fn check_row(line_no: usize, record: &csv::StringRecord, values: [f64; 4]) -> Result<(), Invalid> {
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        return Err(refusal(
            line_no,
            COLUMNS[k],
            format!("`{}` is not a finite number", &record[k]),
        ));
    }
    if values[0] <= 0.0 {
        return Err(refusal(line_no, "reynolds", "must be positive".to_string()));
    }
    if !(-180.0..=180.0).contains(&values[1]) {
        return Err(refusal(
            line_no,
            "alpha_deg",
            "allowed -180 to 180 deg".to_string(),
        ));
    }
    if values[3] < 0.0 {
        return Err(refusal(
            line_no,
            "cd",
            "a drag coefficient must be at least 0".to_string(),
        ));
    }
    Ok(())
}

/// The rows grouped into consecutive blocks of one Reynolds number, the blocks ascending.
fn reynolds_blocks(rows: Vec<NumberedRow>) -> Result<Vec<Vec<NumberedRow>>, Invalid> {
    let mut groups: Vec<Vec<NumberedRow>> = Vec::new();
    for row in rows {
        match groups.last_mut() {
            Some(group) if group[0].1[0] == row.1[0] => group.push(row),
            _ => groups.push(vec![row]),
        }
    }
    for pair in groups.windows(2) {
        if pair[1][0].1[0] <= pair[0][0].1[0] {
            return Err(refusal(
                pair[1][0].0,
                "reynolds",
                "Reynolds numbers must be sorted strictly ascending, each in one block".to_string(),
            ));
        }
    }
    Ok(groups)
}

/// The alpha grid every block shares: at least 4 points, ascending, the same in each block.
fn alpha_grid(groups: &[Vec<NumberedRow>]) -> Result<Vec<f64>, Invalid> {
    let alpha_deg: Vec<f64> = groups[0].iter().map(|(_, v)| v[1]).collect();
    if alpha_deg.len() < 4 {
        return Err(refusal(
            groups[0][0].0,
            "alpha_deg",
            format!(
                "needs at least 4 alpha points per Reynolds number, found {}",
                alpha_deg.len()
            ),
        ));
    }
    for group in groups {
        for w in group.windows(2) {
            if w[1].1[1] <= w[0].1[1] {
                return Err(refusal(
                    w[1].0,
                    "alpha_deg",
                    "alpha must be sorted strictly ascending within each Reynolds number"
                        .to_string(),
                ));
            }
        }
        let grid: Vec<f64> = group.iter().map(|(_, v)| v[1]).collect();
        if grid != alpha_deg {
            return Err(refusal(
                group[0].0,
                "alpha_deg",
                format!(
                    "the table is not rectangular: Re = {} has a different alpha grid from Re = {}",
                    group[0].1[0], groups[0][0].1[0]
                ),
            ));
        }
    }
    Ok(alpha_deg)
}
