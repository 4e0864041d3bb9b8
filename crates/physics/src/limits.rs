//! The allowed values of every numeric input, defined once. Each settings type checks itself
//! against these in its `validate()`; the command line, sweep files and bird files only say
//! where a refused value came from (a flag, or a file, line and key).

use std::fmt;

/// The allowed values of one numeric input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    /// Smallest allowed value (in the unit shown).
    pub min: f64,
    /// Largest allowed value (in the unit shown).
    pub max: f64,
    /// Whether `min` itself is excluded ("greater than 0").
    pub exclusive_min: bool,
    /// Whether only whole numbers are allowed.
    pub whole: bool,
    /// The unit shown in messages (empty for none).
    pub unit: &'static str,
}

impl Limit {
    /// Any value from `min` to `max` inclusive.
    pub const fn new(min: f64, max: f64, unit: &'static str) -> Self {
        Self {
            min,
            max,
            exclusive_min: false,
            whole: false,
            unit,
        }
    }

    /// Values greater than 0 and at most `max`.
    pub const fn positive(max: f64, unit: &'static str) -> Self {
        Self {
            min: 0.0,
            max,
            exclusive_min: true,
            whole: false,
            unit,
        }
    }

    /// Whole numbers from `min` to `max`.
    pub const fn whole(min: f64, max: f64) -> Self {
        Self {
            min,
            max,
            exclusive_min: false,
            whole: true,
            unit: "",
        }
    }

    /// The same limit with a different largest value (for limits that depend on another input).
    pub const fn up_to(self, max: f64) -> Self {
        Self { max, ..self }
    }

    /// Whether `value` is allowed.
    pub fn allows(&self, value: f64) -> bool {
        value.is_finite()
            && (value > self.min || (!self.exclusive_min && value == self.min))
            && value <= self.max
            && (!self.whole || value.fract() == 0.0)
    }

    /// Checks `value` of input `key`, with a message naming the allowed range.
    pub fn check(&self, key: &str, value: f64) -> Result<(), Invalid> {
        if self.allows(value) {
            Ok(())
        } else {
            Err(Invalid::new(
                key,
                format!("{value} is out of range; allowed {self}"),
            ))
        }
    }
}

impl fmt::Display for Limit {
    /// "0 to 75 deg", "greater than 0 and at most 10 m", "at least 0 kg", "whole numbers 1 to 9".
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        let (min, max) = (number(self.min), number(self.max));
        if self.whole {
            return write!(f, "whole numbers {min} to {max}{unit}");
        }
        match (
            self.exclusive_min,
            self.min.is_finite(),
            self.max.is_finite(),
        ) {
            (true, _, true) => write!(f, "greater than {min} and at most {max}{unit}"),
            (true, _, false) => write!(f, "greater than {min}{unit}"),
            (false, true, true) => write!(f, "{min} to {max}{unit}"),
            (false, true, false) => write!(f, "at least {min}{unit}"),
            (false, false, true) => write!(f, "at most {max}{unit}"),
            (false, false, false) => write!(f, "any finite value{unit}"),
        }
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

/// A refused input value: which input (its key, as written in files) and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Invalid {
    /// The input's key path as written in files (`wing_length_m`, `planform.chord_m`).
    pub key: String,
    /// The line of a text input (a polar CSV row), where known.
    pub line: Option<usize>,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl Invalid {
    /// A refusal of input `key`.
    pub fn new(key: &str, message: impl Into<String>) -> Self {
        Self {
            key: key.to_string(),
            line: None,
            message: message.into(),
        }
    }

    /// The same refusal, located at a line of the input text.
    pub fn at_line(mut self, line: usize) -> Self {
        self.line = Some(line);
        self
    }

    /// The same refusal, with its key inside table `prefix`.
    pub fn within(mut self, prefix: &str) -> Self {
        if !prefix.is_empty() {
            self.key = if self.key.is_empty() {
                prefix.to_string()
            } else {
                format!("{prefix}.{}", self.key)
            };
        }
        self
    }
}

impl fmt::Display for Invalid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "`{}`: {}", self.key, self.message)
        }
    }
}

impl std::error::Error for Invalid {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_check_and_describe_themselves() {
        assert_eq!(Limit::new(0.0, 75.0, "deg").to_string(), "0 to 75 deg");
        assert_eq!(Limit::new(1e-14, 1e-2, "").to_string(), "1e-14 to 0.01");
        assert_eq!(
            Limit::new(0.0, f64::INFINITY, "kg").to_string(),
            "at least 0 kg"
        );
        assert_eq!(
            Limit::positive(10.0, "m").to_string(),
            "greater than 0 and at most 10 m"
        );
        let positive = Limit::positive(1.0, "");
        assert!(!positive.allows(0.0) && positive.allows(1e-300) && positive.allows(1.0));
        assert!(!Limit::new(0.0, 1.0, "").allows(f64::NAN));
        let whole = Limit::whole(1.0, 9.0);
        assert!(whole.allows(3.0) && !whole.allows(3.5) && !whole.allows(10.0));
        let err = whole.check("levels", 3.5).unwrap_err();
        assert_eq!(err.key, "levels");
        assert_eq!(
            err.message,
            "3.5 is out of range; allowed whole numbers 1 to 9"
        );
    }
}
