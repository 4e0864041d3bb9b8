//! The library's error type: what went wrong, as data, so that callers tell a refused input
//! from a database failure from a conflict with a stored sweep without reading messages. A
//! message is made at the edge, naming the arguments of the interface the caller used
//! ([`Interface`]: `--replace` on the command line, `replace=True` in Python).

use crate::input::InputError;
use std::fmt;

/// An error of the library above the physics (whose refusals are [`crate::physics::limits::Invalid`]).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An input file or argument was refused; nothing was run or written.
    #[error("{}", .0.message(Interface::CommandLine))]
    Input(InputError),
    /// The database failed, or could not be opened: the kind of failure, with its cause kept.
    #[cfg(feature = "runner")]
    #[error(transparent)]
    Storage(#[from] crate::store::StorageError),
    /// A read-only query was refused before it ran: it would have written (or could have).
    #[cfg(feature = "runner")]
    #[error(transparent)]
    QueryRefused(#[from] crate::store::QueryRefusal),
    /// What was asked conflicts with what the database holds.
    #[error("{}", .0.message(Interface::CommandLine))]
    Conflict(Conflict),
    /// Something named is not in the database.
    #[error("{}", .0.message(Interface::CommandLine))]
    NotFound(NotFound),
    /// Something the database holds does not read back (a stored definition, a condition's
    /// parameters): written by another version, or edited by hand.
    #[error("{0}")]
    Stored(String),
    /// The solver could not be run as asked.
    #[error("{0}")]
    Solver(String),
    /// The page's server could not learn its address, or stopped (`wingbeat serve`).
    #[cfg(feature = "runner")]
    #[error("the page's server: {0}")]
    Server(std::io::Error),
}

/// A result with the library's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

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

/// What was asked that conflicts with what the database holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Conflict {
    /// A sweep of this name was expanded from another definition.
    Definition {
        /// The sweep's name.
        sweep: String,
        /// The first 12 hex digits of the stored definition's hash.
        stored: String,
        /// Those of the definition given.
        given: String,
    },
    /// `db pull`: the target holds a sweep of this name from another definition.
    Pull {
        /// The sweep's name.
        sweep: String,
        /// The target, as it may be printed.
        target: String,
    },
}

impl Conflict {
    /// The message, naming the caller's own arguments.
    pub fn message(&self, interface: Interface) -> String {
        match self {
            Self::Definition {
                sweep,
                stored,
                given,
            } => format!(
                "sweep `{sweep}` in this database was expanded from a different definition (stored hash {stored}, \
                 file hash {given}); give the changed sweep a new `name`, or {} to discard the stored sweep and its results",
                interface.replace()
            ),
            Self::Pull { sweep, target } => format!(
                "sweep `{sweep}` in {target} was expanded from a different definition than in the source; pull into another file"
            ),
        }
    }
}

/// Something named that the database does not hold.
#[derive(Debug, Clone, PartialEq)]
pub enum NotFound {
    /// A sweep, by name.
    Sweep {
        /// The name.
        name: String,
        /// The database, as it may be printed.
        database: String,
    },
    /// A stored solution, by id.
    Solution {
        /// Its id.
        id: i64,
        /// The database.
        database: String,
    },
    /// A condition of a sweep, by speed and climb.
    Condition {
        /// The sweep.
        sweep: String,
        /// Speed, m/s.
        speed_mps: f64,
        /// Climb, degrees.
        climb_deg: f64,
        /// The speeds the sweep has at that climb.
        speeds: Vec<f64>,
    },
}

impl NotFound {
    /// The message, naming the argument that gave what was not found where there is one.
    pub fn message(&self, interface: Interface) -> String {
        match self {
            Self::Sweep { name, database } => format!("no sweep `{name}` in {database}"),
            Self::Solution { id, database } => format!("no solution {id} in {database}"),
            Self::Condition {
                sweep,
                speed_mps,
                climb_deg,
                speeds,
            } => {
                let known: Vec<String> = speeds.iter().map(|s| s.to_string()).collect();
                format!(
                    "invalid value for {}: sweep `{sweep}` has no condition at {speed_mps} m/s, {climb_deg} deg (its speeds at that climb: {})",
                    interface.argument("speed_mps"),
                    if known.is_empty() {
                        "none".to_string()
                    } else {
                        format!("{} m/s", known.join(", "))
                    }
                )
            }
        }
    }
}

impl Error {
    /// The message, naming the arguments of `interface`.
    pub fn message(&self, interface: Interface) -> String {
        match self {
            Self::Input(e) => e.message(interface),
            Self::Conflict(c) => c.message(interface),
            Self::NotFound(n) => n.message(interface),
            other => other.to_string(),
        }
    }

    /// The storage failure, if this is one.
    #[cfg(feature = "runner")]
    pub fn storage(&self) -> Option<&crate::store::StorageError> {
        match self {
            Self::Storage(e) => Some(e),
            _ => None,
        }
    }

    /// The same error said of the database at `location` (a storage failure that does not name
    /// its database yet is told apart by looking at it: a read-only file or folder, a full disk).
    #[cfg(feature = "runner")]
    pub fn at(mut self, location: &crate::store::Location) -> Self {
        self.locate(location);
        self
    }
}

#[cfg(feature = "runner")]
impl From<sqlx::Error> for Error {
    fn from(error: sqlx::Error) -> Self {
        Self::Storage(error.into())
    }
}

impl From<InputError> for Error {
    fn from(error: InputError) -> Self {
        Self::Input(error)
    }
}

impl From<Conflict> for Error {
    fn from(conflict: Conflict) -> Self {
        Self::Conflict(conflict)
    }
}

impl From<NotFound> for Error {
    fn from(missing: NotFound) -> Self {
        Self::NotFound(missing)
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

/// An error that can be said of the database it happened in, once the caller knows which:
/// what [`crate::store::Store::writing`] and [`crate::store::Store::reading`] do to the errors
/// of the work they run.
#[cfg(feature = "runner")]
pub trait Locate {
    /// Names `location` in a storage failure that does not name its database yet.
    fn locate(&mut self, location: &crate::store::Location);
}

#[cfg(feature = "runner")]
impl Locate for Error {
    fn locate(&mut self, location: &crate::store::Location) {
        if let Self::Storage(e) = self {
            e.locate(location);
        }
    }
}

#[cfg(feature = "runner")]
impl Locate for anyhow::Error {
    fn locate(&mut self, location: &crate::store::Location) {
        if let Some(inner) = self.downcast_mut::<Error>() {
            inner.locate(location);
        }
    }
}
