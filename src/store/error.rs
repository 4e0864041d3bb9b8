//! The store's error: what went wrong with the database or with what it holds, as data. The
//! library's [`crate::Error`] takes each variant over as it is.

use super::{Location, QueryRefusal, StorageError};
use crate::interface::Interface;
use crate::sweep::Unreadable;

/// An error of the store.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The database failed, or could not be opened: the kind of failure, with its cause kept.
    #[error(transparent)]
    Storage(#[from] StorageError),
    /// A read-only query was refused before it ran: it would have written (or could have).
    #[error(transparent)]
    QueryRefused(#[from] QueryRefusal),
    /// What was asked conflicts with what the database holds.
    #[error("{}", .0.message(Interface::CommandLine))]
    Conflict(Conflict),
    /// Something named is not in the database.
    #[error("{}", .0.message(Interface::CommandLine))]
    NotFound(NotFound),
    /// Something the database holds does not read back.
    #[error(transparent)]
    Unreadable(#[from] Unreadable),
}

/// Results of the store.
pub type StoreResult<T> = Result<T, StoreError>;

impl From<Conflict> for StoreError {
    fn from(conflict: Conflict) -> Self {
        Self::Conflict(conflict)
    }
}

impl From<NotFound> for StoreError {
    fn from(missing: NotFound) -> Self {
        Self::NotFound(missing)
    }
}

impl From<sqlx::Error> for StoreError {
    fn from(error: sqlx::Error) -> Self {
        Self::Storage(error.into())
    }
}

impl From<sqlx::migrate::MigrateError> for StoreError {
    fn from(error: sqlx::migrate::MigrateError) -> Self {
        Self::Storage(error.into())
    }
}

impl StoreError {
    /// The storage failure, if this is one.
    pub fn storage(&self) -> Option<&StorageError> {
        match self {
            Self::Storage(e) => Some(e),
            _ => None,
        }
    }

    /// The same error said of the database at `location` ([`StorageError::at`]).
    pub fn at(mut self, location: &Location) -> Self {
        self.locate(location);
        self
    }
}

/// An error that can be said of the database it happened in, once the caller knows which:
/// what [`super::Store::writing`] and [`super::Store::reading`] do to the errors of the work
/// they run.
pub trait Locate {
    /// Names `location` in a storage failure that does not name its database yet.
    fn locate(&mut self, location: &Location);
}

impl Locate for StoreError {
    fn locate(&mut self, location: &Location) {
        if let Self::Storage(e) = self {
            e.locate(location);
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
