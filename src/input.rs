//! Validation of user input files (TOML and CSV): every error names the file, the key and what
//! is allowed, so that a bad input can be fixed without reading the code.

use std::fmt;
use std::ops::RangeInclusive;

/// An input file (or flag) that was refused, with where and why.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// The file (or `--flag`) that holds the bad value.
    pub source: String,
    /// The key (TOML key path, CSV column or flag name), empty where the whole input is wrong.
    pub key: String,
    /// The line in the file, where known.
    pub line: Option<usize>,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl InputError {
    /// An error about `key` in `source`.
    pub fn new(source: &str, key: &str, message: impl Into<String>) -> Self {
        Self {
            source: source.to_string(),
            key: key.to_string(),
            line: None,
            message: message.into(),
        }
    }

    /// The same error, located at a line.
    pub fn at_line(mut self, line: Option<usize>) -> Self {
        self.line = line;
        self
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.source)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        if !self.key.is_empty() {
            write!(f, ": key `{}`", self.key)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for InputError {}

/// The 1-based line on which `key = ...` is written in a TOML text (the last path element is
/// searched for), so that range errors, which the parser does not see, still point at a line.
pub fn line_of_key(text: &str, key: &str) -> Option<usize> {
    let leaf = key.rsplit('.').next().unwrap_or(key);
    // `leaf =` at the start of a line or inside an inline table (after `{` or `,`).
    let defines = |line: &str| {
        line.match_indices(leaf).any(|(at, _)| {
            let before = line[..at].trim_end();
            let after = line[at + leaf.len()..].trim_start();
            (before.is_empty() || before.ends_with('{') || before.ends_with(','))
                && after.starts_with('=')
        })
    };
    text.lines().position(defines).map(|index| index + 1)
}

/// Reads typed, range-checked values out of one TOML table, remembering which keys were used
/// so that unknown keys can be refused.
pub struct TomlFields<'a> {
    source: &'a str,
    text: &'a str,
    prefix: String,
    table: &'a toml::Table,
    used: Vec<&'a str>,
}

impl<'a> TomlFields<'a> {
    /// Wraps `table`, found at key path `prefix` (empty for the top level) of `text` read from
    /// `source`.
    pub fn new(source: &'a str, text: &'a str, prefix: &str, table: &'a toml::Table) -> Self {
        Self {
            source,
            text,
            prefix: prefix.to_string(),
            table,
            used: Vec::new(),
        }
    }

    /// The full key path of `key`.
    pub fn path(&self, key: &str) -> String {
        if self.prefix.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.prefix)
        }
    }

    /// An error about `key`, located at its line.
    pub fn error(&self, key: &str, message: impl Into<String>) -> InputError {
        let path = self.path(key);
        InputError::new(self.source, &path, message).at_line(line_of_key(self.text, key))
    }

    /// The raw value of `key`, if present.
    pub fn get(&mut self, key: &'a str) -> Option<&'a toml::Value> {
        let value = self.table.get(key);
        if value.is_some() {
            self.used.push(key);
        }
        value
    }

    /// A number (integer or float) for `key`, if present, checked against `range`.
    pub fn optional_number(
        &mut self,
        key: &'a str,
        range: RangeInclusive<f64>,
        unit: &str,
    ) -> Result<Option<f64>, InputError> {
        let Some(value) = self.get(key) else {
            return Ok(None);
        };
        let number = match value {
            toml::Value::Float(x) => *x,
            toml::Value::Integer(i) => *i as f64,
            other => {
                return Err(self.error(
                    key,
                    format!("expected a number, found {}", other.type_str()),
                ));
            }
        };
        check_range(number, &range, unit).map_err(|m| self.error(key, m))?;
        Ok(Some(number))
    }

    /// A required number for `key`, checked against `range`.
    pub fn number(
        &mut self,
        key: &'a str,
        range: RangeInclusive<f64>,
        unit: &str,
    ) -> Result<f64, InputError> {
        self.optional_number(key, range.clone(), unit)?
            .ok_or_else(|| {
                self.error(
                    key,
                    format!("missing; allowed {}", describe_range(&range, unit)),
                )
                .at_line(None)
            })
    }

    /// A list of numbers for `key` (required).
    pub fn number_list(&mut self, key: &'a str) -> Result<Vec<f64>, InputError> {
        let Some(value) = self.get(key) else {
            return Err(self
                .error(key, "missing; expected a list of numbers")
                .at_line(None));
        };
        let toml::Value::Array(items) = value else {
            return Err(self.error(
                key,
                format!("expected a list of numbers, found {}", value.type_str()),
            ));
        };
        items
            .iter()
            .map(|item| match item {
                toml::Value::Float(x) if x.is_finite() => Ok(*x),
                toml::Value::Integer(i) => Ok(*i as f64),
                other => Err(self.error(
                    key,
                    format!("expected finite numbers only, found {}", other.type_str()),
                )),
            })
            .collect()
    }

    /// A string for `key`, if present.
    pub fn optional_string(&mut self, key: &'a str) -> Result<Option<&'a str>, InputError> {
        match self.get(key) {
            None => Ok(None),
            Some(toml::Value::String(s)) => Ok(Some(s.as_str())),
            Some(other) => Err(self.error(
                key,
                format!("expected a string, found {}", other.type_str()),
            )),
        }
    }

    /// A boolean for `key`, if present.
    pub fn optional_bool(&mut self, key: &'a str) -> Result<Option<bool>, InputError> {
        match self.get(key) {
            None => Ok(None),
            Some(toml::Value::Boolean(b)) => Ok(Some(*b)),
            Some(other) => Err(self.error(
                key,
                format!("expected true or false, found {}", other.type_str()),
            )),
        }
    }

    /// A sub-table for `key`, if present.
    pub fn optional_table(&mut self, key: &'a str) -> Result<Option<&'a toml::Table>, InputError> {
        match self.get(key) {
            None => Ok(None),
            Some(toml::Value::Table(t)) => Ok(Some(t)),
            Some(other) => {
                Err(self.error(key, format!("expected a table, found {}", other.type_str())))
            }
        }
    }

    /// Refuses any key of the table that was not read, listing the allowed ones.
    pub fn finish(self, allowed: &[&str]) -> Result<(), InputError> {
        for key in self.table.keys() {
            if !self.used.contains(&key.as_str()) {
                return Err(self.error(
                    key,
                    format!("unknown key; allowed keys here: {}", allowed.join(", ")),
                ));
            }
        }
        Ok(())
    }
}

/// Checks that `value` is finite and inside `range`, with a message naming the range.
pub fn check_range(value: f64, range: &RangeInclusive<f64>, unit: &str) -> Result<(), String> {
    if value.is_finite() && range.contains(&value) {
        Ok(())
    } else {
        Err(format!(
            "{value} is out of range; allowed {}",
            describe_range(range, unit)
        ))
    }
}

/// "0 to 75 deg", "at least 0 kg", "any finite m/s".
pub fn describe_range(range: &RangeInclusive<f64>, unit: &str) -> String {
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    let (start, end) = (number(*range.start()), number(*range.end()));
    if *range.start() == POSITIVE {
        return if range.end().is_finite() {
            format!("greater than 0 and at most {end}{unit}")
        } else {
            format!("greater than 0{unit}")
        };
    }
    match (range.start().is_finite(), range.end().is_finite()) {
        (true, true) => format!("{start} to {end}{unit}"),
        (true, false) => format!("at least {start}{unit}"),
        (false, true) => format!("at most {end}{unit}"),
        (false, false) => format!("any finite value{unit}"),
    }
}

/// A range limit as a person writes it: `1e-14`, not `0.00000000000001`.
fn number(x: f64) -> String {
    if x != 0.0 && x.abs() < 1e-3 {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

/// The smallest positive double: ranges "greater than zero" are written `POSITIVE..=INF`.
pub const POSITIVE: f64 = f64::MIN_POSITIVE;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_key_lines_and_describes_ranges() {
        let text = "a = 1\n\n  speed_mps = 3\n";
        assert_eq!(line_of_key(text, "sweep.speed_mps"), Some(3));
        assert_eq!(line_of_key(text, "b"), None);
        // Inside an inline table, and not where the name is only a value or a longer key.
        let inline =
            "x = \"frequency_hz\"\nfrequency_hz_max = 1\nb = { e = 1, frequency_hz = [3, 9] }\n";
        assert_eq!(line_of_key(inline, "bounds.frequency_hz"), Some(3));
        assert_eq!(describe_range(&(0.0..=75.0), "deg"), "0 to 75 deg");
        assert_eq!(describe_range(&(1e-14..=1e-2), ""), "1e-14 to 0.01");
        assert_eq!(
            describe_range(&(0.0..=f64::INFINITY), "kg"),
            "at least 0 kg"
        );
        assert!(check_range(f64::NAN, &(0.0..=1.0), "").is_err());
    }
}
