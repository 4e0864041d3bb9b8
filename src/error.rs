//! The library's error type: what went wrong, as data, so that callers tell a refused input
//! from a database failure from a conflict with a stored sweep without reading messages. A
//! message is made at the edge, naming the arguments of the interface the caller used
//! ([`Interface`]: `--replace` on the command line, `replace=True` in Python).
//!
//! It stands above the layers whose errors it gathers: each layer below has its own
//! ([`InputError`], [`Unreadable`], the store's `StoreError`), which it takes over variant by
//! variant.

use crate::input::InputError;
use crate::interface::Interface;
#[cfg(feature = "runner")]
pub use crate::store::{Conflict, Locate, NotFound};
use crate::sweep::Unreadable;

/// An error of the library above the physics (whose refusals are [`wingbeat_physics::limits::Invalid`]).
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
    #[cfg(feature = "runner")]
    #[error("{}", .0.message(Interface::CommandLine))]
    Conflict(Conflict),
    /// Something named is not in the database.
    #[cfg(feature = "runner")]
    #[error("{}", .0.message(Interface::CommandLine))]
    NotFound(NotFound),
    /// Something the database holds does not read back (a stored definition, a condition's
    /// parameters): written by another version, or edited by hand.
    #[error(transparent)]
    Unreadable(#[from] Unreadable),
    /// The asynchronous runtime that the store needs could not be started (Python's calls).
    #[error("cannot start the runtime: {0}")]
    Runtime(std::io::Error),
    /// The page's server could not learn its address, or stopped (`wingbeat serve`).
    #[cfg(feature = "runner")]
    #[error("the page's server: {0}")]
    Server(std::io::Error),
}

/// A result with the library's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// The message, naming the arguments of `interface`.
    pub fn message(&self, interface: Interface) -> String {
        match self {
            Self::Input(e) => e.message(interface),
            #[cfg(feature = "runner")]
            Self::Conflict(c) => c.message(interface),
            #[cfg(feature = "runner")]
            Self::NotFound(n) => n.message(interface),
            #[cfg(feature = "runner")]
            Self::Storage(e) => e.message(interface),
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
impl From<crate::store::StoreError> for Error {
    fn from(error: crate::store::StoreError) -> Self {
        use crate::store::StoreError;
        match error {
            StoreError::Storage(e) => Self::Storage(e),
            StoreError::QueryRefused(e) => Self::QueryRefused(e),
            StoreError::Conflict(e) => Self::Conflict(e),
            StoreError::NotFound(e) => Self::NotFound(e),
            StoreError::Unreadable(e) => Self::Unreadable(e),
        }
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

#[cfg(feature = "runner")]
impl From<Conflict> for Error {
    fn from(conflict: Conflict) -> Self {
        Self::Conflict(conflict)
    }
}

#[cfg(feature = "runner")]
impl From<NotFound> for Error {
    fn from(missing: NotFound) -> Self {
        Self::NotFound(missing)
    }
}

#[cfg(feature = "runner")]
impl Locate for Error {
    fn locate(&mut self, location: &crate::store::Location) {
        if let Self::Storage(e) = self {
            e.locate(location);
        }
    }
}

#[cfg(feature = "cli")]
impl Locate for anyhow::Error {
    fn locate(&mut self, location: &crate::store::Location) {
        if let Some(inner) = self.downcast_mut::<Error>() {
            inner.locate(location);
        } else if let Some(inner) = self.downcast_mut::<crate::store::StoreError>() {
            inner.locate(location);
        }
    }
}
