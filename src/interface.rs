//! The interface a caller used, so that one error's message names that caller's own arguments
//! (`--replace` on the command line, `replace=True` in Python).

use std::fmt;

/// The interface a caller used: its messages name its own arguments.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    /// The `wingbeat` command: flags (`--wing-mass`, `--replace`).
    CommandLine,
    /// The Python package: keywords (`speed_mps`, `replace=True`).
    Python,
}

impl Interface {
    /// How this interface names the argument of `key` (an option's key, a variable's, or a
    /// table's entry such as `fix.frequency_hz`).
    pub fn argument(self, key: &str) -> String {
        match self {
            Self::CommandLine => match key.split_once('.') {
                Some((table, name)) if table == "fix" || table == "bounds" => {
                    format!("--{} {name}", crate::options::flag_of(key))
                }
                _ => format!("--{}", crate::options::flag_of(key)),
            },
            Self::Python => match key.split_once('.') {
                Some((table, name)) if table == "fix" || table == "bounds" => {
                    format!("{table}['{name}']")
                }
                _ => key.to_string(),
            },
        }
    }

    /// How this interface asks to discard a stored sweep and expand it anew.
    pub fn replace(self) -> &'static str {
        match self {
            Self::CommandLine => "run again with --replace",
            Self::Python => "call again with replace=True",
        }
    }

    /// How this interface names the database it was given.
    pub fn database(self) -> &'static str {
        match self {
            Self::CommandLine => "--db",
            Self::Python => "db=",
        }
    }

    /// How this interface resumes what it was doing.
    pub fn run_again(self) -> &'static str {
        match self {
            Self::CommandLine => "run the same command again",
            Self::Python => "call the same function again",
        }
    }
}

impl fmt::Display for Interface {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::CommandLine => "the command line",
            Self::Python => "Python",
        })
    }
}
