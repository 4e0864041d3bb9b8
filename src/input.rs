//! Input files: bird files (TOML) and polar files (CSV) read from disk, and the TOML document
//! type that sweep files use too. Files are parsed by serde (`deny_unknown_fields`), then
//! checked by each settings type's own `validate()`; this module only says where a refused
//! value is written: the file, the line (from `toml`'s spans) and the key.

use serde::de::DeserializeOwned;
use std::fmt;
use std::path::Path;
use toml::Spanned;
use toml::de::{DeTable, DeValue};
use wingbeat_physics::allometry::{self, Measurements};
use wingbeat_physics::limits::Invalid;
use wingbeat_physics::{Bird, Polar};

/// An input file or argument that was refused, with where and why.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// The file that holds the bad value; empty for an argument (a flag or a keyword).
    pub source: String,
    /// The key (TOML key path, CSV column, or the argument's key such as `speed_mps`),
    /// empty where the whole input is wrong.
    pub key: String,
    /// The line in the file, where known.
    pub line: Option<usize>,
    /// What is wrong and what is allowed.
    pub message: String,
    /// Why the file could not be read at all (the system's words), where it was not read
    /// rather than read and refused.
    pub unreadable: Option<String>,
    /// An argument that lifts the refusal (a limit the caller may raise), named in the
    /// message as the caller's interface names it.
    pub remedy: Option<Remedy>,
}

/// An argument that lifts a refusal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Remedy {
    /// `max_jobs` (`--max-jobs`): the most jobs a sweep may have.
    MaxJobs,
}

impl Remedy {
    /// The argument's key.
    pub fn key(self) -> &'static str {
        match self {
            Self::MaxJobs => "max_jobs",
        }
    }
}

impl InputError {
    /// An error about `key` in `source`.
    pub fn new(source: &str, key: &str, message: impl Into<String>) -> Self {
        Self {
            source: source.to_string(),
            key: key.to_string(),
            line: None,
            message: message.into(),
            unreadable: None,
            remedy: None,
        }
    }

    /// The same error, lifted by the argument `key` (a limit the caller may raise).
    pub fn lifted_by(mut self, remedy: Remedy) -> Self {
        self.remedy = Some(remedy);
        self
    }

    /// The same error, located at a line.
    pub fn at_line(mut self, line: Option<usize>) -> Self {
        self.line = line;
        self
    }

    /// A refusal from a `validate()` of an input read from `source` (a file without lines, or
    /// `""` for an argument), keeping the refusal's own line if it has one (a polar row).
    pub fn from_invalid(source: &str, invalid: Invalid) -> Self {
        Self::new(source, &invalid.key, invalid.message).at_line(invalid.line)
    }

    /// A refused argument (a flag or a keyword) of key `key`.
    pub fn argument(key: &str, message: impl Into<String>) -> Self {
        Self::new("", key, message)
    }

    /// The message, naming an argument as `interface` names it (`--speed`, `speed_mps`); a
    /// file's refusal names the file, line and key.
    pub fn message(&self, interface: crate::interface::Interface) -> String {
        let mut text = if self.source.is_empty() {
            format!(
                "invalid value for {}: {}",
                interface.argument(&self.key),
                self.message
            )
        } else {
            let mut text = self.source.clone();
            if let Some(line) = self.line {
                text += &format!(":{line}");
            }
            if !self.key.is_empty() {
                text += &format!(": key `{}`", self.key);
            }
            format!("{text}: {}", self.message)
        };
        if let Some(remedy) = self.remedy {
            text += &format!("; `{}` raises the limit", interface.argument(remedy.key()));
        }
        text
    }
}

impl From<Invalid> for InputError {
    /// A refused argument.
    fn from(invalid: Invalid) -> Self {
        Self::argument(&invalid.key, invalid.message)
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message(crate::interface::Interface::CommandLine))
    }
}

impl std::error::Error for InputError {}

/// A parsed TOML file that remembers where every key is written, so that errors found after
/// deserialising (by `validate()`) still point at their line.
pub struct Document<'a> {
    source: &'a str,
    text: &'a str,
    root: Spanned<DeTable<'a>>,
}

impl<'a> Document<'a> {
    /// Parses `text`, read from `source` (named in every error).
    pub fn parse(text: &'a str, source: &'a str) -> Result<Self, InputError> {
        let root = DeTable::parse(text).map_err(|e| {
            InputError::new(source, "", e.message().trim())
                .at_line(e.span().map(|s| line_at(text, s.start)))
        })?;
        Ok(Self { source, text, root })
    }

    /// The file's name, as errors print it.
    pub fn source(&self) -> &str {
        self.source
    }

    /// Deserialises the whole document; an error names the key path and line serde stopped at.
    pub fn deserialize<T: DeserializeOwned>(&self) -> Result<T, InputError> {
        toml::from_str(self.text).map_err(|e| {
            let message = e.message().trim().to_string();
            let span = e.span();
            let mut key = span
                .as_ref()
                .map(|s| self.key_at(s.start))
                .unwrap_or_default();
            // "missing field `x`": serde points at the table; name the missing key itself.
            if let Some(missing) = message
                .strip_prefix("missing field `")
                .and_then(|rest| rest.strip_suffix('`'))
            {
                // The table's own key, where serde points at a sub-table; else the top level.
                let whole_file = span.as_ref() == Some(&self.root.span());
                let sub_table = match self.value(&key).map(|v| v.get_ref()) {
                    Some(DeValue::Table(inner)) if !whole_file => Some(inner),
                    _ => None,
                };
                key = join(if sub_table.is_some() { &key } else { "" }, missing);
                // A key written beside it that is close to the missing name is likely the typo.
                let near_miss = sub_table
                    .unwrap_or(self.root.get_ref())
                    .iter()
                    .map(|(k, _)| k)
                    .filter(|k| k.get_ref() != missing)
                    .find(|k| crate::options::closest_name(k.get_ref(), [missing]).is_some());
                return match near_miss {
                    Some(typo) => InputError::new(
                        self.source,
                        &key,
                        format!("missing (is `{}` meant to be `{missing}`?)", typo.get_ref()),
                    )
                    .at_line(Some(self.line_at(typo.span().start))),
                    None => InputError::new(self.source, &key, "missing"),
                };
            }
            // "unknown field `x`, expected one of `a`, `b`": said as before serde read the files.
            let message = match message.split_once(", expected ") {
                Some((head, allowed)) if head.starts_with("unknown field") => {
                    let allowed = allowed
                        .trim_start_matches("one of ")
                        .replace(" or ", ", ")
                        .replace('`', "");
                    let given = head
                        .trim_start_matches("unknown field")
                        .trim()
                        .trim_matches('`');
                    format!(
                        "unknown key{}; allowed keys here: {allowed}",
                        crate::options::did_you_mean(given, allowed.split(", "))
                    )
                }
                // Rust's type names, said as a person would.
                _ => message
                    .replace("expected usize", "expected a whole number")
                    .replace("expected u32", "expected a whole number")
                    .replace("expected f64", "expected a number"),
            };
            InputError::new(self.source, &key, message).at_line(span.map(|s| self.line_at(s.start)))
        })
    }

    fn line_at(&self, at: usize) -> usize {
        line_at(self.text, at)
    }

    /// The deepest key path whose key or value contains byte offset `at` (empty for none).
    fn key_at(&self, at: usize) -> String {
        // A `[table]`'s span may cover only its header, so every table is searched inside.
        fn walk(table: &DeTable<'_>, at: usize, prefix: &str) -> Option<String> {
            for (key, value) in table.iter() {
                let path = join(prefix, key.get_ref());
                if key.span().contains(&at) {
                    return Some(path);
                }
                if let DeValue::Table(inner) = value.get_ref()
                    && let Some(found) = walk(inner, at, &path)
                {
                    return Some(found);
                }
                if value.span().contains(&at) {
                    return Some(path);
                }
            }
            None
        }
        walk(self.root.get_ref(), at, "").unwrap_or_default()
    }

    /// The raw value at key path `path` (`grid.speed_mps`), with its span.
    pub fn value(&self, path: &str) -> Option<&Spanned<DeValue<'a>>> {
        let mut table = self.root.get_ref();
        let mut parts = path.split('.').peekable();
        while let Some(part) = parts.next() {
            let (_, value) = table.iter().find(|(k, _)| k.get_ref() == part)?;
            if parts.peek().is_none() {
                return Some(value);
            }
            match value.get_ref() {
                DeValue::Table(inner) => table = inner,
                _ => return None,
            }
        }
        None
    }

    /// The line on which key path `path` is written (its key, or for an array element its
    /// value), where the path exists.
    pub fn line_of(&self, path: &str) -> Option<usize> {
        let (parent, leaf) = path.rsplit_once('.').unwrap_or(("", path));
        let table = if parent.is_empty() {
            Some(self.root.get_ref())
        } else {
            match self.value(parent).map(|v| v.get_ref()) {
                Some(DeValue::Table(t)) => Some(t),
                _ => None,
            }
        };
        let (key, _) = table?.iter().find(|(k, _)| k.get_ref() == leaf)?;
        Some(self.line_at(key.span().start))
    }

    /// The line on which `key` (taken whole, dots and all: a quoted key) is written inside
    /// the table at `table`.
    pub fn line_of_in(&self, table: &str, key: &str) -> Option<usize> {
        let DeValue::Table(inner) = self.value(table)?.get_ref() else {
            return None;
        };
        let (found, _) = inner.iter().find(|(k, _)| k.get_ref() == key)?;
        Some(self.line_at(found.span().start))
    }

    /// An error about key path `key`, at its line.
    pub fn error(&self, key: &str, message: impl Into<String>) -> InputError {
        InputError::new(self.source, key, message).at_line(self.line_of(key))
    }

    /// A refusal from a `validate()` of the table at `prefix`, at the line of its key (or, when
    /// the key is not written in the file, of the table's nearest written ancestor).
    pub fn refuse(&self, prefix: &str, invalid: Invalid) -> InputError {
        let key = join(prefix, &invalid.key);
        let mut line = self.line_of(&key);
        let mut path = key.as_str();
        while line.is_none() {
            match path.rsplit_once('.') {
                Some((parent, _)) => {
                    path = parent;
                    line = self.line_of(path);
                }
                None => break,
            }
        }
        InputError::new(self.source, &key, invalid.message).at_line(line)
    }
}

/// The 1-based line of byte offset `at` in `text`.
fn line_at(text: &str, at: usize) -> usize {
    text[..at.min(text.len())].matches('\n').count() + 1
}

/// `prefix.key`, or `key` at the top level.
fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

/// Reads a file, with an error naming it.
pub fn read_text(path: &Path) -> Result<String, InputError> {
    std::fs::read_to_string(path).map_err(|e| InputError {
        unreadable: Some(e.to_string()),
        ..InputError::new(
            &path.display().to_string(),
            "",
            format!("cannot read the file: {e}"),
        )
    })
}

/// A bird given as a value with a bird file's shape (the Python package's dict), named `source`
/// in messages: written as TOML and read as a bird file, with its rules and messages.
pub fn bird_from_value(value: &serde_json::Value, source: &str) -> Result<Bird, InputError> {
    let text = toml::to_string(value)
        .map_err(|e| InputError::new(source, "", format!("not a bird's shape: {e}")))?;
    // The lines are of the TOML text made here, which the caller never saw: the key says where.
    parse_bird(&text, source).map_err(|e| e.at_line(None))
}

/// A bird from the text of a bird file named `source`: every key of the pigeon is required
/// except `name`; unknown keys and out-of-range values are refused (docs/bird-file.md).
pub fn parse_bird(text: &str, source: &str) -> Result<Bird, InputError> {
    let document = Document::parse(text, source)?;
    let bird: Bird = document.deserialize()?;
    bird.validate().map_err(|e| document.refuse("", e))?;
    Ok(bird)
}

/// Reads and validates the bird file at `path`.
pub fn load_bird(path: &Path) -> Result<Bird, InputError> {
    parse_bird(&read_text(path)?, &path.display().to_string())
}

/// Reads and validates the polar file at `path` (CSV `reynolds,alpha_deg,cl,cd`).
pub fn load_polar(path: &Path) -> Result<Polar, InputError> {
    let source = path.display().to_string();
    Polar::from_csv_str(&read_text(path)?).map_err(|e| InputError::from_invalid(&source, e))
}

/// The bird written as a bird file (what [`parse_bird`] reads back).
pub fn bird_to_toml(bird: &Bird) -> String {
    toml::to_string(bird).expect("a bird is plain numbers and strings")
}

/// A bird file written by `wingbeat bird`: the bird, with comments giving the measurements'
/// source and each allometric equation's, key by key (what [`parse_bird`] reads back).
pub fn allometric_bird_file(
    bird: &Bird,
    measured: &Measurements,
    measured_source: Option<&str>,
    body_drag_measured: bool,
) -> String {
    let source = measured_source.unwrap_or("source not given");
    let frequency = allometry::wingbeat_frequency_hz(bird.wing_length_m);
    let mut out = format!(
        "# {}: written by `wingbeat bird` from a measured body mass ({} kg), wingspan ({} m) and\n\
         # area of both wings including the root area ({} m^2); {source}.\n\
         # The rest comes from published equations (SI units: kg, m, m^2, Hz; m = body mass, R = wing length):\n",
        bird.name, measured.body_mass_kg, measured.span_m, measured.wing_area_m2
    );
    for equation in allometry::equations(measured.body_plan) {
        out.push_str(&format!(
            "#   {}: {}\n#     {}\n",
            equation.quantity, equation.formula, equation.source
        ));
    }
    out.push_str(&format!(
        "# Allometric wingbeat frequency {frequency:.2} Hz: a sweep's frequency bounds, 0.5 and 1.5 times it\n\
         # as the paper's are for the pigeon, go in its [problem] table as\n\
         # bounds = {{ frequency_hz = [{:.2}, {:.2}] }}\n\n",
        0.5 * frequency,
        1.5 * frequency
    ));
    let drag = if body_drag_measured {
        "measured"
    } else {
        "the paper's intermediate value for the pigeon"
    };
    let comment = |key: &str| -> Option<&str> {
        // The keys an equation gives carry that equation's note.
        let allometric = allometry::equations(measured.body_plan)
            .filter_map(|e| e.key_note)
            .find(|(k, _)| *k == key);
        if let Some((_, note)) = allometric {
            return Some(note);
        }
        Some(match key {
            "body_mass_kg" => "measured",
            "body_drag_coefficient" => drag,
            "wing_length_m" => {
                "half the measured span (the model's wings hinge at the centre line)"
            }
            "hand_wing_ratio" => "the pigeon's (paper Table 1)",
            "air_density_kgpm3" | "kinematic_viscosity_m2ps" | "gravity_mps2" => {
                "sea level (docs/model.md section 3)"
            }
            "[planform]" => {
                "the pigeon's shape (docs/model.md section 3), chords scaled to half the measured area"
            }
            _ => return None,
        })
    };
    for line in bird_to_toml(bird).lines() {
        let key = line.split(" =").next().unwrap_or("").trim();
        match comment(key) {
            Some(note) => out.push_str(&format!("{line:<34} # {note}\n")),
            None => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bird_file_round_trips_and_errors_name_the_key_and_line() {
        let pigeon = Bird::pigeon();
        let text = bird_to_toml(&pigeon);
        assert_eq!(parse_bird(&text, "p.toml").unwrap(), pigeon);
        let line = |key: &str| {
            text.lines()
                .position(|l| l.starts_with(&format!("{key} =")))
                .unwrap()
                + 1
        };

        let bad = text.replace("wing_length_m = 0.32", "wing_length_m = -1");
        let err = parse_bird(&bad, "p.toml").unwrap_err();
        assert_eq!(err.key, "wing_length_m");
        assert_eq!(err.line, Some(line("wing_length_m")), "{err}");
        assert!(
            err.message.contains("greater than 0 and at most 10 m"),
            "{err}"
        );

        let missing = text.replace("gravity_mps2 = 9.81\n", "");
        let err = parse_bird(&missing, "p.toml").unwrap_err();
        assert!(err.to_string().contains("`gravity_mps2`: missing"), "{err}");

        let no_chords: String = text
            .lines()
            .filter(|l| !l.starts_with("chord_m"))
            .map(|l| format!("{l}\n"))
            .collect();
        let err = parse_bird(&no_chords, "p.toml").unwrap_err();
        assert_eq!(err.key, "planform.chord_m", "{err}");

        let unknown = format!("colour = 1\n{text}");
        let err = parse_bird(&unknown, "p.toml").unwrap_err();
        assert_eq!((err.key.as_str(), err.line), ("colour", Some(1)), "{err}");
        assert!(
            err.message
                .starts_with("unknown key; allowed keys here: name, body_mass_kg"),
            "{err}"
        );

        let typed = text.replace("body_mass_kg = 0.4", "body_mass_kg = \"heavy\"");
        let err = parse_bird(&typed, "p.toml").unwrap_err();
        assert_eq!(err.key, "body_mass_kg", "{err}");
        assert_eq!(err.line, Some(line("body_mass_kg")), "{err}");

        // A planform key inside its table, by its exact line.
        let chord = text.replace("chord_m = [", "chord_m = [11, ");
        let err = parse_bird(&chord, "p.toml").unwrap_err();
        assert_eq!(err.key, "planform.chord_m", "{err}");
        assert_eq!(err.line, Some(line("chord_m")), "{err}");
    }

    #[test]
    fn keys_are_found_by_their_spans_not_by_their_text() {
        let text = "x = \"frequency_hz\"\nfrequency_hz_max = 1\n\n[b]\ne = 1\nfrequency_hz = [3, 9]\nc = { frequency_hz = 2 }\n";
        let document = Document::parse(text, "t.toml").unwrap();
        assert_eq!(document.line_of("b.frequency_hz"), Some(6));
        assert_eq!(document.line_of("b.c.frequency_hz"), Some(7));
        assert_eq!(document.line_of("frequency_hz"), None);
        assert_eq!(document.key_at(text.find("[3").unwrap()), "b.frequency_hz");
    }
}
