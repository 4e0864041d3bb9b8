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

    /// How this interface checks the database at `db` (`db check`; `db` as it may be printed,
    /// `None` where the failure was never placed).
    pub fn check(self, db: Option<&str>) -> String {
        match self {
            Self::CommandLine => format!("run `wingbeat db check --db {}`", shell_word(db)),
            Self::Python => format!("call `wingbeat.check({})`", python_string(db)),
        }
    }

    /// How this interface copies every readable row of the database at `db` into a new file.
    pub fn pull(self, db: Option<&str>) -> String {
        match self {
            Self::CommandLine => format!(
                "`wingbeat db pull --from {} --into RESCUED.db`",
                shell_word(db)
            ),
            Self::Python => format!(
                "`wingbeat.pull({}, into=\"RESCUED.db\")`",
                python_string(db)
            ),
        }
    }

    /// How this interface upgrades the schema of the database at `db`.
    pub fn upgrade(self, db: Option<&str>) -> String {
        match self {
            Self::CommandLine => format!("run `wingbeat db upgrade --db {}`", shell_word(db)),
            Self::Python => format!("call `wingbeat.upgrade({})`", python_string(db)),
        }
    }

    /// What to do where no database is at the place given (the reading calls never create one).
    pub fn no_database(self) -> &'static str {
        match self {
            Self::CommandLine => "run a sweep first, or pass --db",
            Self::Python => "run a sweep into it first with `wingbeat.run_sweep`, or pass db=",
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

/// The database as a command's `--db` argument: quoted for a shell where it needs it, or
/// `PATH` where it is not known (the caller's own message names it then).
fn shell_word(db: Option<&str>) -> String {
    match db {
        None => "PATH".to_string(),
        Some(l)
            if l.chars()
                .all(|c| c.is_ascii_alphanumeric() || "/._-:@+=,".contains(c)) =>
        {
            l.to_string()
        }
        Some(l) => format!("'{}'", l.replace('\'', "'\\''")),
    }
}

/// The database as a Python string literal, or `db` where it is not known.
fn python_string(db: Option<&str>) -> String {
    match db {
        None => "db".to_string(),
        Some(l) => format!("{l:?}"),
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
