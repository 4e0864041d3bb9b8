//! Reading a polar from its CSV text (`reynolds,alpha_deg,cl,cd`), every refusal naming the
//! column and the line.

use super::spline::Spline;
use super::table::Lookup;
use super::{Polar, Section};
use crate::physics::limits::Invalid;

impl Polar {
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
}
