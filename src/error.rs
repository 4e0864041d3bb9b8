//! The library's error type: what went wrong, by kind, so that callers can tell a refused input
//! from a database failure without reading messages. The binary adds context with `anyhow`.

use crate::input::InputError;

/// An error of the library above the physics (whose refusals are [`crate::physics::limits::Invalid`]).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An input file or flag was refused; nothing was run or written.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The database refused or failed a statement.
    #[cfg(feature = "runner")]
    #[error("database: {0}")]
    Database(#[from] sqlx::Error),
    /// A database could not be opened or migrated (`what` names it; a URL's password is never
    /// printed).
    #[cfg(feature = "runner")]
    #[error("{what}: {message}")]
    Open {
        /// The database, as it may be printed.
        what: String,
        /// Why it could not be opened.
        message: String,
    },
    /// The stored sweeps disagree with what was asked (a changed definition, a missing sweep).
    #[error("{0}")]
    Store(String),
    /// The solver could not be run as asked.
    #[error("{0}")]
    Solver(String),
}

/// A result with the library's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Whether this is SQLite's refusal to write through a read-only connection (primary result
    /// code `SQLITE_READONLY`, 8, in any of its extended forms) or PostgreSQL's
    /// (`25006 read_only_sql_transaction`), told by its code, not its message.
    pub fn is_read_only_refusal(&self) -> bool {
        #[cfg(feature = "runner")]
        if let Error::Database(e) = self
            && let Some(code) = e.as_database_error().and_then(|d| d.code())
        {
            const SQLITE_READONLY: i64 = 8;
            return code == "25006"
                || code
                    .parse::<i64>()
                    .is_ok_and(|code| code & 0xff == SQLITE_READONLY);
        }
        false
    }
}
