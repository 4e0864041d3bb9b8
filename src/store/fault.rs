//! What went wrong with the database, as data: the kind of failure (told by the database's own
//! result codes, never by its messages, and refined by looking at the file system), the
//! database's own words once, and what the caller had committed. Each kind prints as one
//! sentence that says what happened to the user's results and what to do.

use crate::interface::Interface;
use crate::store::Location;
use std::fmt;
use std::path::{Path, PathBuf};

/// The kind of a storage failure.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StorageFault {
    /// The disk (or the file system's quota) is full.
    DiskFull,
    /// A write was refused because something is read-only (told apart by [`StorageError::at`]).
    ReadOnly(ReadOnlyPart),
    /// The database file is damaged (SQLite's `SQLITE_CORRUPT` or `SQLITE_NOTADB`, a failed
    /// integrity check, or PostgreSQL's `XX001`/`XX002`).
    Malformed,
    /// Another writer held the database for longer than this program waits.
    Locked {
        /// How long this program waited, s.
        waited_s: u64,
    },
    /// The connection to the database server was lost or never made.
    ConnectionLost,
    /// A statement ran longer than its time limit (a read-only query's).
    TimedOut {
        /// The limit, ms.
        limit_ms: u64,
    },
    /// A value of a read-only query was larger than [`super::VALUE_LIMIT_BYTES`].
    TooBig {
        /// The limit, bytes.
        limit_bytes: usize,
    },
    /// The database's schema is older than this program's.
    SchemaTooOld {
        /// Migrations applied to it.
        applied: i64,
        /// Migrations this program needs.
        needed: i64,
    },
    /// The database was written by a newer version of the program.
    SchemaTooNew {
        /// The newest migration this program knows.
        known: i64,
        /// The migration the database has that this program does not.
        found: i64,
    },
    /// There is no database at the location (the read-only commands never create one).
    Missing,
    /// The folder that was to hold a new database file does not exist (SQLite creates the
    /// file, not its folder).
    FolderMissing,
    /// The database holds no wingbeat schema (an empty or foreign file).
    NoSchema,
    /// The database refused the statement for lack of a privilege (PostgreSQL's `42501`).
    PermissionDenied,
    /// Anything else the database reported.
    Other,
}

/// What was read-only.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReadOnlyPart {
    /// Not yet told apart (the database said only "read-only").
    Unknown,
    /// The database file itself.
    File,
    /// The folder that holds it (SQLite creates its journal files there).
    Folder,
    /// The whole file system is mounted read-only.
    FileSystem,
    /// A read-only database server (a PostgreSQL standby) or transaction.
    Server,
}

/// A storage failure: its kind, the database's own words, where, and what had been committed.
#[derive(Debug, Clone, PartialEq)]
pub struct StorageError {
    /// The kind.
    pub fault: StorageFault,
    /// The database's own message (once, without the wrapper chain), empty where there is none.
    pub detail: String,
    /// The database, as it may be printed (a URL's password hidden), once known.
    pub location: Option<String>,
    /// The SQLite file, where the database is one (for telling a read-only file from its folder).
    path: Option<PathBuf>,
    /// Jobs this run committed before the failure, where a run failed.
    pub committed: Option<u64>,
}

impl StorageError {
    /// A failure of `fault` with the database's words `detail`.
    pub fn new(fault: StorageFault, detail: impl Into<String>) -> Self {
        Self {
            fault,
            detail: detail.into(),
            location: None,
            path: None,
            committed: None,
        }
    }

    /// The same failure, said of the database at `location`: a read-only failure is told
    /// apart (file, folder or file system), and a write error on a file system with no space
    /// left is a full disk.
    pub fn at(mut self, location: &Location) -> Self {
        self.locate(location);
        self
    }

    /// [`StorageError::at`] in place; a failure that already names its database keeps it.
    pub fn locate(&mut self, location: &Location) {
        if self.location.is_some() {
            return;
        }
        self.location = Some(location.to_string());
        if let Location::Sqlite(path) = location {
            self.path = Some(path.clone());
            self.fault = refine(self.fault.clone(), path);
        }
    }

    /// The same failure, after a run had committed `jobs` jobs.
    pub fn after_committing(mut self, jobs: u64) -> Self {
        self.committed = Some(jobs);
        self
    }

    fn what(&self) -> &str {
        self.location.as_deref().unwrap_or("the database")
    }

    fn detail_suffix(&self) -> String {
        if self.detail.is_empty() {
            String::new()
        } else {
            format!(" ({})", self.detail)
        }
    }

    /// Where a SQLite file's write-ahead log still holds committed work (it could not be
    /// folded into the file, as after a full disk): said plainly, so that nobody copies the
    /// file alone.
    fn log_kept(&self) -> String {
        let Some(path) = &self.path else {
            return String::new();
        };
        let mut log = path.clone().into_os_string();
        log.push("-wal");
        let log = PathBuf::from(log);
        match std::fs::metadata(&log) {
            Ok(m) if m.len() > 0 => format!(
                ", but some of it is only in {} beside the file: keep the two together (copy \
                 or move both), and once there is space any wingbeat command that writes to it \
                 folds the log into the file",
                log.display()
            ),
            _ => String::new(),
        }
    }

    /// What a run had committed, said as part of the sentence.
    fn kept(&self) -> String {
        match self.committed {
            Some(0) => {
                "this run had committed nothing yet, and nothing committed is lost".to_string()
            }
            Some(n) => format!(
                "the {n} jobs this run committed before it stopped are kept, and nothing committed is lost"
            ),
            None => "nothing committed is lost".to_string(),
        }
    }
}

impl fmt::Display for StorageError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message(Interface::CommandLine))
    }
}

impl StorageError {
    /// One sentence: what happened, what became of the results, and what to do, in the words
    /// of `interface` (a command to run, or a function to call).
    pub fn message(&self, interface: Interface) -> String {
        let db = self.what();
        let again = interface.run_again();
        let database = self.location.as_deref();
        match &self.fault {
            StorageFault::DiskFull => format!(
                "{db}: the disk is full; {}{}; free space, then {again} to resume",
                self.kept(),
                self.log_kept()
            ),
            StorageFault::ReadOnly(part) => {
                let place = match (part, &self.path) {
                    (ReadOnlyPart::File, _) => "the database file is read-only".to_string(),
                    (ReadOnlyPart::Folder, Some(path)) => format!(
                        "its folder {} is read-only, and SQLite must create its journal files beside the database",
                        folder_of(path).display()
                    ),
                    (ReadOnlyPart::FileSystem, _) => {
                        "it is on a file system mounted read-only".to_string()
                    }
                    (ReadOnlyPart::Server, _) => {
                        "the database server accepts no writes (a standby, or a read-only transaction)"
                            .to_string()
                    }
                    _ => "the database is read-only".to_string(),
                };
                format!(
                    "{db}: {place}, so nothing was written and {}; make it writable or copy it somewhere writable, then {again}",
                    self.kept()
                )
            }
            StorageFault::Malformed => format!(
                "{db}: the database is damaged{}, and nothing writes to a damaged file; {} to see what is wrong, and {} to copy every row that can still be read",
                self.detail_suffix(),
                interface.check(database),
                interface.pull(database)
            ),
            StorageFault::Locked { waited_s } => format!(
                "{db}: another program held the database's write lock for all of the {waited_s} s this program waited{}; {}; {again} once the other writer is done",
                self.detail_suffix(),
                self.kept()
            ),
            StorageFault::ConnectionLost => format!(
                "{db}: the connection to the database was lost or could not be made{}; {}; {again} once the server is reachable",
                self.detail_suffix(),
                self.kept()
            ),
            StorageFault::TimedOut { limit_ms } => format!(
                "{db}: the query ran longer than its limit of {} s and was cancelled; narrow it (a WHERE clause or a LIMIT)",
                seconds(*limit_ms)
            ),
            StorageFault::TooBig { limit_bytes } => format!(
                "{db}: the query made a value larger than the limit of {} MB on one value, and was cancelled; read a part of it (substr) or its length",
                limit_bytes / (1024 * 1024)
            ),
            StorageFault::SchemaTooOld { applied, needed } => format!(
                "{db}: its schema is at migration {applied} of {needed}, older than this program's; {} once to upgrade it",
                interface.upgrade(database)
            ),
            StorageFault::SchemaTooNew { known, found } => format!(
                "{db}: it was written by a newer wingbeat (it has migration {found}; this program knows {known}), so this program leaves it alone; use that version or a newer one"
            ),
            StorageFault::FolderMissing => format!(
                "{db}: its folder {} does not exist, so nothing was written; create the folder, or name a database in a folder that exists",
                self.path.as_deref().map_or(".".into(), folder_of).display()
            ),
            StorageFault::Missing => {
                format!("{db}: no such database ({})", interface.no_database())
            }
            StorageFault::NoSchema => format!(
                "{db}: it holds no wingbeat schema (no `_sqlx_migrations` table), so it is empty or not a wingbeat database"
            ),
            StorageFault::PermissionDenied => format!(
                "{db}: the database refused this for lack of a privilege{}",
                self.detail_suffix()
            ),
            StorageFault::Other => format!("{db}: {}", self.detail),
        }
    }
}

// No `source()`: the sentence carries the database's own words once, so a printer that walks
// the chain does not repeat them.
impl std::error::Error for StorageError {}

/// A read-only query refused before it ran: what was refused, in the user's words.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("query refused: {what}{}", if *.parameters { "" } else { "; `query` only reads (it never creates, changes or attaches a file)" })]
pub struct QueryRefusal {
    /// What was refused, and why.
    pub what: String,
    /// Refused for its parameters (the values given do not match its placeholders), not for
    /// what it would do.
    pub parameters: bool,
}

impl QueryRefusal {
    /// A statement refused for what it would do (write, or run more than one statement).
    pub fn writes(what: impl Into<String>) -> Self {
        Self {
            what: what.into(),
            parameters: false,
        }
    }

    /// A statement whose placeholders do not match the values given.
    pub fn parameters(what: impl Into<String>) -> Self {
        Self {
            what: what.into(),
            parameters: true,
        }
    }
}

/// SQLite's primary result codes that say what kind of failure a statement met
/// (<https://www.sqlite.org/rescode.html>).
mod sqlite_code {
    pub const BUSY: i64 = 5;
    pub const LOCKED: i64 = 6;
    pub const READONLY: i64 = 8;
    pub const INTERRUPT: i64 = 9;
    pub const IOERR: i64 = 10;
    pub const CORRUPT: i64 = 11;
    pub const FULL: i64 = 13;
    pub const TOOBIG: i64 = 18;
    pub const CANTOPEN: i64 = 14;
    pub const NOTADB: i64 = 26;
    /// `SQLITE_READONLY_DIRECTORY`: the folder cannot hold the journal.
    pub const READONLY_DIRECTORY: i64 = 1544;
}

/// How long a writer waits for another's lock (the connection's busy timeout), s.
pub const LOCK_WAIT_S: u64 = 30;

impl From<sqlx::Error> for StorageError {
    fn from(error: sqlx::Error) -> Self {
        let (fault, detail) = classify(&error);
        Self::new(fault, detail)
    }
}

impl From<sqlx::migrate::MigrateError> for StorageError {
    fn from(error: sqlx::migrate::MigrateError) -> Self {
        use sqlx::migrate::MigrateError;
        match error {
            MigrateError::Execute(e) | MigrateError::ExecuteMigration(e, _) => e.into(),
            MigrateError::VersionMissing(found) => Self::new(
                StorageFault::SchemaTooNew {
                    known: super::known_migrations(),
                    found,
                },
                "",
            ),
            other => Self::new(StorageFault::Other, format!("migrations: {other}")),
        }
    }
}

/// The kind of an sqlx error, from SQLite's result codes or PostgreSQL's SQLSTATE, and the
/// database's own message.
fn classify(error: &sqlx::Error) -> (StorageFault, String) {
    match error {
        sqlx::Error::Database(db) => {
            let message = db.message().to_string();
            let code = db.code().map(|c| c.to_string()).unwrap_or_default();
            #[cfg(feature = "postgres")]
            let postgres = db
                .try_downcast_ref::<sqlx::postgres::PgDatabaseError>()
                .is_some();
            #[cfg(not(feature = "postgres"))]
            let postgres = false;
            let fault = if postgres {
                postgres_fault(&code)
            } else {
                // SQLite: an extended result code, the primary code in its low byte.
                sqlite_fault(code.parse().unwrap_or(0))
            };
            (fault, message)
        }
        sqlx::Error::Io(e) => (StorageFault::ConnectionLost, e.to_string()),
        sqlx::Error::Tls(e) => (StorageFault::ConnectionLost, e.to_string()),
        sqlx::Error::PoolTimedOut | sqlx::Error::PoolClosed => (
            StorageFault::ConnectionLost,
            "no connection became free".to_string(),
        ),
        sqlx::Error::Protocol(e) => (StorageFault::ConnectionLost, e.to_string()),
        other => (StorageFault::Other, other.to_string()),
    }
}

fn sqlite_fault(extended: i64) -> StorageFault {
    if extended == sqlite_code::READONLY_DIRECTORY {
        return StorageFault::ReadOnly(ReadOnlyPart::Folder);
    }
    match extended & 0xff {
        sqlite_code::FULL => StorageFault::DiskFull,
        sqlite_code::READONLY => StorageFault::ReadOnly(ReadOnlyPart::Unknown),
        sqlite_code::CORRUPT | sqlite_code::NOTADB => StorageFault::Malformed,
        // Only a read-only query's time limit interrupts a statement (the query names its
        // own limit: `Store::read_only_query_within`).
        sqlite_code::INTERRUPT => StorageFault::TimedOut {
            limit_ms: super::QUERY_TIME_LIMIT.as_millis() as u64,
        },
        sqlite_code::TOOBIG => StorageFault::TooBig {
            limit_bytes: super::VALUE_LIMIT_BYTES,
        },
        sqlite_code::BUSY | sqlite_code::LOCKED => StorageFault::Locked {
            waited_s: LOCK_WAIT_S,
        },
        // Told apart by looking at the file system (`StorageError::at`).
        sqlite_code::IOERR | sqlite_code::CANTOPEN => StorageFault::Other,
        _ => StorageFault::Other,
    }
}

fn postgres_fault(sqlstate: &str) -> StorageFault {
    match sqlstate {
        "53100" => StorageFault::DiskFull,
        "25006" => StorageFault::ReadOnly(ReadOnlyPart::Server),
        "XX001" | "XX002" => StorageFault::Malformed,
        "55P03" | "40P01" => StorageFault::Locked {
            waited_s: LOCK_WAIT_S,
        },
        "57014" => StorageFault::TimedOut {
            limit_ms: super::QUERY_TIME_LIMIT.as_millis() as u64,
        },
        "54000" => StorageFault::TooBig {
            limit_bytes: super::VALUE_LIMIT_BYTES,
        },
        "42501" => StorageFault::PermissionDenied,
        code if code.starts_with("08") || code.starts_with("57P") => StorageFault::ConnectionLost,
        _ => StorageFault::Other,
    }
}

/// A SQLite failure told apart by the file system: a write that failed where there is no
/// space is a full disk; a read-only refusal or a file that cannot be opened is the file, its
/// folder or the whole file system being read-only.
fn refine(fault: StorageFault, path: &Path) -> StorageFault {
    let writable_place = matches!(
        fault,
        StorageFault::ReadOnly(ReadOnlyPart::Unknown) | StorageFault::Other
    );
    if matches!(fault, StorageFault::Other) && file_system::free_bytes(path) == Some(0) {
        return StorageFault::DiskFull;
    }
    if !writable_place {
        return fault;
    }
    let folder = folder_of(path);
    // A folder that is not there is not a read-only one.
    if !folder.exists() {
        return StorageFault::FolderMissing;
    }
    let part = if file_system::is_read_only_mount(&folder) {
        Some(ReadOnlyPart::FileSystem)
    } else if path.exists() && !file_system::writable(path) {
        Some(ReadOnlyPart::File)
    } else if !file_system::writable(&folder) {
        Some(ReadOnlyPart::Folder)
    } else {
        None
    };
    match (part, fault) {
        (Some(part), _) => StorageFault::ReadOnly(part),
        (None, fault) => fault,
    }
}

/// Milliseconds as seconds, without a trailing `.0` (`5`, `0.25`).
fn seconds(ms: u64) -> String {
    if ms.is_multiple_of(1000) {
        (ms / 1000).to_string()
    } else {
        format!("{}", ms as f64 / 1000.0)
    }
}

/// The folder that holds a database file (`.` for a bare file name).
fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// What the file system says of a path, by the system calls that answer without changing it.
mod file_system {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    use std::path::Path;

    fn c_path(path: &Path) -> Option<CString> {
        CString::new(path.as_os_str().as_bytes()).ok()
    }

    /// Whether this process may write `path` (`access(2)` with `W_OK`: a read-only mount, or
    /// the mode bits for a user who is not root).
    pub fn writable(path: &Path) -> bool {
        let Some(c) = c_path(path) else { return false };
        // SAFETY: `c` is a NUL-terminated string that lives across the call; `access` only
        // reads it and touches no other memory of ours.
        unsafe { libc::access(c.as_ptr(), libc::W_OK) == 0 }
    }

    fn statvfs(path: &Path) -> Option<libc::statvfs> {
        let c = c_path(path)?;
        let mut out = std::mem::MaybeUninit::<libc::statvfs>::uninit();
        // SAFETY: `c` is NUL-terminated and outlives the call; `out` is a valid place for one
        // `statvfs`, which the call fills entirely when it returns 0 (and only then is it read).
        let ok = unsafe { libc::statvfs(c.as_ptr(), out.as_mut_ptr()) } == 0;
        // SAFETY: filled by the successful call above.
        ok.then(|| unsafe { out.assume_init() })
    }

    /// Bytes free for this process on the file system of `path` (its folder, if it does not exist).
    pub fn free_bytes(path: &Path) -> Option<u64> {
        let probe = if path.exists() {
            path.to_path_buf()
        } else {
            super::folder_of(path)
        };
        statvfs(&probe).map(|s| s.f_bavail * s.f_frsize)
    }

    /// Whether the file system holding `folder` is mounted read-only.
    pub fn is_read_only_mount(folder: &Path) -> bool {
        statvfs(folder).is_some_and(|s| s.f_flag & libc::ST_RDONLY != 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sqlite_and_postgres_codes_give_their_kinds() {
        assert_eq!(sqlite_fault(13), StorageFault::DiskFull);
        assert_eq!(
            sqlite_fault(8 | (1 << 8)),
            StorageFault::ReadOnly(ReadOnlyPart::Unknown)
        );
        assert_eq!(
            sqlite_fault(1544),
            StorageFault::ReadOnly(ReadOnlyPart::Folder)
        );
        assert_eq!(sqlite_fault(11), StorageFault::Malformed);
        assert_eq!(sqlite_fault(26), StorageFault::Malformed);
        assert!(matches!(sqlite_fault(5), StorageFault::Locked { .. }));
        assert_eq!(postgres_fault("53100"), StorageFault::DiskFull);
        assert_eq!(
            postgres_fault("25006"),
            StorageFault::ReadOnly(ReadOnlyPart::Server)
        );
        assert_eq!(postgres_fault("08006"), StorageFault::ConnectionLost);
        assert_eq!(postgres_fault("42501"), StorageFault::PermissionDenied);
        assert!(matches!(
            postgres_fault("57014"),
            StorageFault::TimedOut { .. }
        ));
    }

    #[test]
    fn each_fault_is_one_sentence_with_its_remedy() {
        let full = StorageError::new(StorageFault::DiskFull, "database or disk is full")
            .after_committing(256);
        let text = full.to_string();
        assert!(text.contains("the disk is full"), "{text}");
        assert!(text.contains("256 jobs"), "{text}");
        assert!(text.contains("nothing committed is lost"), "{text}");
        assert!(
            text.contains("free space, then run the same command again"),
            "{text}"
        );
        assert!(
            !text.contains("database or disk is full"),
            "the code's words are not repeated: {text}"
        );
        let damaged =
            StorageError::new(StorageFault::Malformed, "database disk image is malformed");
        assert_eq!(damaged.to_string().matches("malformed").count(), 1);
        assert!(damaged.to_string().contains("wingbeat db check"));
    }
}
