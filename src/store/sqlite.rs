//! SQLite's part of the store: opening a file for writing only once SQLite finds it whole,
//! leaving it whole (every page in the one file) when the program lets go of it, and the
//! read-only connection on which SQLite itself refuses whatever is not a plain read.

use super::fault::{LOCK_WAIT_S, QueryRefusal, StorageError, StorageFault};
use libsqlite3_sys as ffi;
use sqlx::sqlite::{
    SqliteConnectOptions, SqliteConnection, SqliteJournalMode, SqlitePool, SqlitePoolOptions,
    SqliteSynchronous,
};
use sqlx::{ConnectOptions, Connection};
use std::cell::RefCell;
use std::ffi::{CStr, c_char, c_int, c_void};
use std::path::Path;
use std::time::{Duration, Instant};

/// The write-ahead log is cut back to this size after each checkpoint (SQLite checkpoints by
/// itself once the log holds 1000 pages, about 4 MB), so it never holds more than about this
/// plus one transaction: `journal_size_limit`, in bytes (docs/database.md).
pub const LOG_LIMIT_BYTES: u64 = 64 * 1024 * 1024;

/// Connections of a writing pool: the runner's coordinator and one more for reads beside it.
const WRITER_CONNECTIONS: u32 = 2;

/// The problems SQLite's `quick_check` (or, `full`, `integrity_check`) finds, empty when the
/// file is whole. `quick_check` reads every page and checks each b-tree's structure, but not
/// that the indexes agree with their tables.
pub async fn integrity_problems(
    conn: &mut SqliteConnection,
    full: bool,
) -> Result<Vec<String>, StorageError> {
    let sql = if full {
        "PRAGMA integrity_check"
    } else {
        "PRAGMA quick_check"
    };
    let rows: Vec<(String,)> = sqlx::query_as(sql).fetch_all(&mut *conn).await?;
    // A finding may hold several lines, under a heading that names the database.
    Ok(rows
        .iter()
        .flat_map(|r| r.0.lines())
        .map(str::trim)
        .filter(|line| *line != "ok" && !line.is_empty() && !line.starts_with("*** in database"))
        .map(str::to_string)
        .collect())
}

/// A damaged file's refusal, with SQLite's first finding and how many there are.
pub fn damaged(problems: &[String]) -> StorageError {
    let detail = match problems {
        [] => String::new(),
        [one] => format!("SQLite's quick check: {one}"),
        [first, rest @ ..] => format!(
            "SQLite's quick check: {first}, and {} more findings",
            rest.len()
        ),
    };
    StorageError::new(StorageFault::Malformed, detail)
}

/// Opens the file at `path` for writing (creating it if missing), but only after SQLite's
/// quick check finds an existing file whole: nothing is written into a damaged file, not even
/// the switch to the write-ahead log.
pub async fn open_writer(path: &Path) -> Result<SqlitePool, StorageError> {
    if path.exists() {
        // Read-write so that SQLite can replay a log a killed writer left (its own recovery),
        // but with no journal mode set, so that nothing of ours is written before the check.
        let mut conn = SqliteConnectOptions::new()
            .filename(path)
            .busy_timeout(Duration::from_secs(LOCK_WAIT_S))
            .connect()
            .await?;
        let problems = integrity_problems(&mut conn, false).await;
        let _ = conn.close().await;
        let problems = problems?;
        if !problems.is_empty() {
            return Err(damaged(&problems));
        }
    }
    let options = SqliteConnectOptions::new()
        .filename(path)
        .create_if_missing(true)
        .journal_mode(SqliteJournalMode::Wal)
        .synchronous(SqliteSynchronous::Normal)
        .busy_timeout(Duration::from_secs(LOCK_WAIT_S))
        .pragma("journal_size_limit", LOG_LIMIT_BYTES.to_string())
        .foreign_keys(true);
    Ok(SqlitePoolOptions::new()
        .max_connections(WRITER_CONNECTIONS)
        .connect_with(options)
        .await?)
}

/// An exclusive lock that one program at a time holds while it opens a SQLite file for writing
/// and migrates it: a BSD
/// lock (`flock`) on the folder that holds the file. Not on the file itself: closing any
/// descriptor of a file drops the POSIX locks SQLite's own connections hold on it, and a
/// lock file beside it would be left behind. The lock is held for the migrations alone, so
/// the files of one folder wait for one another only that long.
pub struct MigrationLock(std::fs::File);

impl MigrationLock {
    /// Takes the lock of `path`'s folder, waiting for it up to [`LOCK_WAIT_S`].
    pub async fn take(path: &Path) -> Result<Self, StorageError> {
        use std::os::fd::AsRawFd;
        let folder = match path.parent() {
            Some(parent) if !parent.as_os_str().is_empty() => parent,
            _ => Path::new("."),
        };
        let file = std::fs::File::open(folder).map_err(|e| {
            StorageError::new(
                StorageFault::Other,
                format!("cannot open its folder {}: {e}", folder.display()),
            )
        })?;
        let deadline = Instant::now() + Duration::from_secs(LOCK_WAIT_S);
        loop {
            // SAFETY: `file` is an open descriptor that outlives the call; `flock` touches no
            // memory of ours.
            let taken =
                unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } == 0;
            if taken {
                return Ok(Self(file));
            }
            if Instant::now() >= deadline {
                return Err(StorageError::new(
                    StorageFault::Locked {
                        waited_s: LOCK_WAIT_S,
                    },
                    "another program was migrating a database of its folder",
                ));
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }
}

impl Drop for MigrationLock {
    fn drop(&mut self) {
        use std::os::fd::AsRawFd;
        // SAFETY: as in `take`; the descriptor is closed right after, which releases the lock
        // anyway.
        unsafe { libc::flock(self.0.as_raw_fd(), libc::LOCK_UN) };
    }
}

/// Lets go of a writing pool so that the one file holds every committed row: the log is
/// checkpointed into the file and emptied, every connection closed (the last one removes the
/// log), and the file left in rollback-journal mode, in which a reader creates no file beside
/// it. Another connection still open (a second runner, a reader) keeps the file in WAL mode;
/// the last writer to leave switches it.
pub async fn close_writer(pool: SqlitePool, path: &Path) -> Result<(), StorageError> {
    let checkpoint = async {
        let mut conn = pool.acquire().await?;
        // A reader that holds an old snapshot is waited for briefly, not for the full timeout.
        sqlx::query("PRAGMA busy_timeout = 2000")
            .execute(&mut *conn)
            .await?;
        sqlx::query("PRAGMA wal_checkpoint(TRUNCATE)")
            .execute(&mut *conn)
            .await?;
        Ok::<(), sqlx::Error>(())
    }
    .await;
    pool.close().await;
    if let Ok(mut conn) = SqliteConnectOptions::new()
        .filename(path)
        .busy_timeout(Duration::ZERO)
        .connect()
        .await
    {
        // Fails harmlessly (busy) while any other connection has the file open.
        let _ = sqlx::query("PRAGMA journal_mode = DELETE")
            .execute(&mut conn)
            .await;
        let _ = conn.close().await;
    }
    Ok(checkpoint?)
}

/// A read-only pool of `connections` connections on an existing file. Every connection has
/// the refusing authorizer, so that even a statement that slipped past [`vet`] could not
/// write, and SQLite's own limits on what one statement may make: a value of at most
/// [`super::VALUE_LIMIT_BYTES`], a `LIKE` pattern of at most [`LIKE_PATTERN_LIMIT`] bytes.
/// The schema is untrusted (`trusted_schema = OFF`), so that a view or trigger in a file
/// from elsewhere cannot call a function with side effects.
pub async fn open_reader(path: &Path, connections: u32) -> Result<SqlitePool, StorageError> {
    // `cell_size_check` makes SQLite check every page's cells as it reads them, so that a
    // damaged page a query touches is reported rather than read (at little cost).
    let options = SqliteConnectOptions::new()
        .filename(path)
        .read_only(true)
        .busy_timeout(Duration::from_secs(LOCK_WAIT_S))
        .pragma("cell_size_check", "ON")
        .pragma("trusted_schema", "OFF");
    Ok(SqlitePoolOptions::new()
        .max_connections(connections.max(1))
        .after_connect(|conn, _| {
            Box::pin(async move {
                let mut handle = conn.lock_handle().await?;
                let db = handle.as_raw_handle().as_ptr();
                // SAFETY: `db` is the open connection `handle` locks, so no other thread makes
                // FFI calls on it meanwhile; the callback has the signature SQLite expects and
                // never reads its user data, which is null. `sqlite3_limit` only sets a number
                // of the connection's.
                unsafe {
                    ffi::sqlite3_set_authorizer(db, Some(refuse), std::ptr::null_mut());
                    ffi::sqlite3_limit(
                        db,
                        ffi::SQLITE_LIMIT_LENGTH,
                        super::VALUE_LIMIT_BYTES as c_int,
                    );
                    ffi::sqlite3_limit(
                        db,
                        ffi::SQLITE_LIMIT_LIKE_PATTERN_LENGTH,
                        LIKE_PATTERN_LIMIT,
                    );
                };
                Ok(())
            })
        })
        .connect_with(options)
        .await?)
}

/// The longest `LIKE` or `GLOB` pattern a read-only connection matches, bytes: a pattern's
/// cost grows with its length, and one comparison runs as one step of the statement.
pub const LIKE_PATTERN_LIMIT: c_int = 1000;

/// Refuses `sql` on `conn` unless it is one statement that only reads, by SQLite's own
/// judgement: prepared (not run) with an authorizer that allows only reading actions and
/// records what it refused, then asked whether the statement writes (`sqlite3_stmt_readonly`,
/// which `VACUUM` and the journal-mode pragma fail), and whether any statement follows it.
pub async fn vet(
    conn: &mut SqliteConnection,
    sql: &str,
    values: usize,
) -> Result<(), super::StoreError> {
    let mut handle = conn.lock_handle().await?;
    let db = handle.as_raw_handle().as_ptr();
    let refused = RefCell::new(Vec::<String>::new());
    // SAFETY: `db` is the connection `handle` locks for the whole block. The recording
    // authorizer's user data points at `refused`, which outlives every call that can invoke
    // it (the two prepares), and the refusing authorizer, which reads no user data, is back
    // in place before `refused` goes out of scope. Every prepared statement is finalized.
    let verdict = unsafe {
        ffi::sqlite3_set_authorizer(db, Some(record), &refused as *const _ as *mut c_void);
        let verdict = judge(db, sql, values, &refused);
        ffi::sqlite3_set_authorizer(db, Some(refuse), std::ptr::null_mut());
        verdict
    };
    match verdict {
        Verdict::Reads | Verdict::LeaveToSqlite => Ok(()),
        Verdict::Refused(what) => Err(QueryRefusal::writes(what).into()),
        Verdict::Parameters(what) => Err(QueryRefusal::parameters(what).into()),
    }
}

enum Verdict {
    /// One statement that only reads.
    Reads,
    /// A statement SQLite could not prepare for a reason of its own (a syntax error): running
    /// it gives SQLite's own message.
    LeaveToSqlite,
    /// Refused, with what was refused.
    Refused(String),
    /// Its placeholders do not match the values given.
    Parameters(String),
}

/// The checks of [`vet`].
///
/// # Safety
/// `db` must be an open connection on which no other thread makes calls meanwhile, with the
/// recording authorizer installed whose user data is `refused`.
unsafe fn judge(
    db: *mut ffi::sqlite3,
    sql: &str,
    values: usize,
    refused: &RefCell<Vec<String>>,
) -> Verdict {
    let first_refusal = || refused.borrow().first().cloned();
    let mut statement = std::ptr::null_mut();
    let mut tail: *const c_char = std::ptr::null();
    let Ok(length) = c_int::try_from(sql.len()) else {
        return Verdict::Refused("a statement of more than 2 GB".to_string());
    };
    // SAFETY (caller's contract): `db` is open and ours; `sql` is valid for `length` bytes.
    let rc = unsafe {
        ffi::sqlite3_prepare_v2(db, sql.as_ptr().cast(), length, &mut statement, &mut tail)
    };
    if rc != ffi::SQLITE_OK {
        // SAFETY: a failed prepare leaves `statement` null; finalizing null is a no-op.
        unsafe { ffi::sqlite3_finalize(statement) };
        return match first_refusal() {
            Some(what) => Verdict::Refused(what),
            None => Verdict::LeaveToSqlite,
        };
    }
    if statement.is_null() {
        // Only whitespace or comments.
        return Verdict::Reads;
    }
    // SAFETY: `statement` is a prepared statement of `db`.
    let writes = unsafe { ffi::sqlite3_stmt_readonly(statement) } == 0;
    // SQLite would bind NULL to a placeholder given no value, and the query would quietly
    // match nothing; so the values are counted against the placeholders, read as sqlx binds
    // them (`$N` and `?N` take value N, a bare `?` the next one).
    let placeholders = placeholder_numbers(statement);
    // SAFETY: finalized once, and not used after.
    unsafe { ffi::sqlite3_finalize(statement) };
    let placeholders = match placeholders {
        Ok(numbers) => numbers,
        Err(what) => return Verdict::Parameters(what),
    };
    if writes {
        return Verdict::Refused(format!(
            "`{}` writes (SQLite reports the statement as not read-only)",
            first_words(sql)
        ));
    }
    if let Some(mismatch) = super::placeholder_mismatch(&placeholders, values) {
        return Verdict::Parameters(mismatch);
    }
    // Whatever follows the first statement must be nothing but whitespace and comments.
    // SAFETY: `tail` points into `sql` at the end of the first statement.
    let consumed = unsafe { tail.offset_from(sql.as_ptr().cast()) } as usize;
    let rest = &sql[consumed.min(sql.len())..];
    let Ok(rest_length) = c_int::try_from(rest.len()) else {
        return Verdict::Refused("a statement of more than 2 GB".to_string());
    };
    let mut next = std::ptr::null_mut();
    // SAFETY: as above, for the rest of the text.
    let rc = unsafe {
        ffi::sqlite3_prepare_v2(
            db,
            rest.as_ptr().cast(),
            rest_length,
            &mut next,
            std::ptr::null_mut(),
        )
    };
    let another = rc != ffi::SQLITE_OK || !next.is_null();
    // SAFETY: `next` is null or a statement of `db`, finalized once.
    unsafe { ffi::sqlite3_finalize(next) };
    if another {
        return Verdict::Refused(
            "several statements in one string (give one statement)".to_string(),
        );
    }
    Verdict::Reads
}

/// The value number of each placeholder of a prepared `statement`, as sqlx binds them; named
/// placeholders (`:a`, `@a`, `$a`) and `$0` are refused, as sqlx cannot bind them.
fn placeholder_numbers(statement: *mut ffi::sqlite3_stmt) -> Result<Vec<usize>, String> {
    // SAFETY: `statement` is a live prepared statement; the names SQLite returns live as long.
    let count = unsafe { ffi::sqlite3_bind_parameter_count(statement) }.max(0);
    let mut next = 0;
    let mut numbers = Vec::with_capacity(count as usize);
    for index in 1..=count {
        let name = unsafe { ffi::sqlite3_bind_parameter_name(statement, index) };
        let number = if name.is_null() {
            next += 1;
            next
        } else {
            // SAFETY: a NUL-terminated string owned by the statement.
            let name = unsafe { std::ffi::CStr::from_ptr(name) }.to_string_lossy();
            match name[1..].parse::<usize>() {
                Ok(n) if n > 0 && (name.starts_with('$') || name.starts_with('?')) => n,
                _ => {
                    return Err(format!(
                        "`{name}` is not a placeholder the store binds: use $1, $2, …"
                    ));
                }
            }
        };
        numbers.push(number);
    }
    Ok(numbers)
}

/// The statement's first word or two, for a message.
fn first_words(sql: &str) -> String {
    sql.split_whitespace()
        .take(2)
        .collect::<Vec<_>>()
        .join(" ")
        .trim_end_matches(';')
        .to_string()
}

/// The authorizer of every read-only connection: allows what reads, refuses the rest.
unsafe extern "C" fn refuse(
    _: *mut c_void,
    action: c_int,
    first: *const c_char,
    second: *const c_char,
    _: *const c_char,
    _: *const c_char,
) -> c_int {
    // SAFETY: SQLite passes NUL-terminated strings or null, valid during the call.
    let (first, second) = unsafe { (text(first), text(second)) };
    match judge_action(action, first, second) {
        None => ffi::SQLITE_OK,
        Some(_) => ffi::SQLITE_DENY,
    }
}

/// [`refuse`], recording each refusal in the `RefCell<Vec<String>>` its user data points at.
unsafe extern "C" fn record(
    user: *mut c_void,
    action: c_int,
    first: *const c_char,
    second: *const c_char,
    _: *const c_char,
    _: *const c_char,
) -> c_int {
    // SAFETY: SQLite passes NUL-terminated strings or null, valid during the call.
    let (first, second) = unsafe { (text(first), text(second)) };
    match judge_action(action, first, second) {
        None => ffi::SQLITE_OK,
        Some(what) => {
            // SAFETY: `vet` installs this callback only with user data pointing at a live
            // `RefCell<Vec<String>>` that nothing else borrows during a prepare.
            let refused = unsafe { &*(user as *const RefCell<Vec<String>>) };
            if let Ok(mut list) = refused.try_borrow_mut() {
                list.push(what);
            }
            ffi::SQLITE_DENY
        }
    }
}

/// A C string SQLite passed to an authorizer, as text (lossy; `None` for null).
///
/// # Safety
/// `p` must be null or a NUL-terminated string valid for the returned lifetime.
unsafe fn text<'a>(p: *const c_char) -> Option<std::borrow::Cow<'a, str>> {
    // SAFETY: the caller's contract.
    (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) }.to_string_lossy())
}

/// Pragmas that only read, with or without an argument (the argument names a table or index,
/// or limits a check's findings).
const READING_PRAGMAS_WITH_ARGUMENT: &[&str] = &[
    "table_info",
    "table_xinfo",
    "table_list",
    "index_list",
    "index_info",
    "index_xinfo",
    "foreign_key_list",
    "foreign_key_check",
    "integrity_check",
    "quick_check",
];

/// Pragmas that read a setting when given no argument (and change it when given one).
const READING_PRAGMAS_BARE: &[&str] = &[
    "database_list",
    "collation_list",
    "function_list",
    "module_list",
    "pragma_list",
    "compile_options",
    "page_count",
    "page_size",
    "freelist_count",
    "schema_version",
    "user_version",
    "application_id",
    "data_version",
    "encoding",
    "foreign_keys",
];

/// Functions that reach outside the database: they load code or touch files.
const REFUSED_FUNCTIONS: &[&str] = &[
    "load_extension",
    "readfile",
    "writefile",
    "edit",
    "fts3_tokenizer",
];

/// What a read-only connection refuses: `None` allows the action, `Some` says what was
/// refused. The arguments are SQLite's for that action (<https://www.sqlite.org/c3ref/c_alter_table.html>).
fn judge_action(
    action: c_int,
    first: Option<std::borrow::Cow<'_, str>>,
    second: Option<std::borrow::Cow<'_, str>>,
) -> Option<String> {
    let first = first.as_deref().unwrap_or("");
    match action {
        ffi::SQLITE_SELECT | ffi::SQLITE_READ | ffi::SQLITE_RECURSIVE => None,
        ffi::SQLITE_FUNCTION => {
            let name = second.as_deref().unwrap_or("").to_ascii_lowercase();
            REFUSED_FUNCTIONS
                .contains(&name.as_str())
                .then(|| format!("the function {name}() reaches outside the database"))
        }
        ffi::SQLITE_PRAGMA => {
            let name = first.to_ascii_lowercase();
            let bare = second.is_none();
            let allowed = READING_PRAGMAS_WITH_ARGUMENT.contains(&name.as_str())
                || (bare && READING_PRAGMAS_BARE.contains(&name.as_str()));
            (!allowed).then(|| match second {
                Some(value) => format!("PRAGMA {name} = {value} changes a setting"),
                None => format!("PRAGMA {name} is not one of the pragmas that only read"),
            })
        }
        ffi::SQLITE_ATTACH => Some(format!("ATTACH of `{first}` opens another database file")),
        ffi::SQLITE_DETACH => Some("DETACH changes the attached databases".to_string()),
        ffi::SQLITE_TRANSACTION | ffi::SQLITE_SAVEPOINT => {
            Some(format!("{first} (transaction control)"))
        }
        // The schema's own table: a CREATE of a temporary table or view writes it.
        ffi::SQLITE_INSERT | ffi::SQLITE_UPDATE | ffi::SQLITE_DELETE
            if first.starts_with("sqlite_") =>
        {
            Some("a statement that changes the schema".to_string())
        }
        ffi::SQLITE_INSERT => Some(format!("INSERT into {first} writes")),
        ffi::SQLITE_UPDATE => Some(format!("UPDATE of {first} writes")),
        ffi::SQLITE_DELETE => Some(format!("DELETE from {first} writes")),
        ffi::SQLITE_CREATE_INDEX
        | ffi::SQLITE_CREATE_TABLE
        | ffi::SQLITE_CREATE_TEMP_INDEX
        | ffi::SQLITE_CREATE_TEMP_TABLE
        | ffi::SQLITE_CREATE_TEMP_TRIGGER
        | ffi::SQLITE_CREATE_TEMP_VIEW
        | ffi::SQLITE_CREATE_TRIGGER
        | ffi::SQLITE_CREATE_VIEW
        | ffi::SQLITE_CREATE_VTABLE => Some(format!("CREATE of {first} changes the schema")),
        ffi::SQLITE_DROP_INDEX
        | ffi::SQLITE_DROP_TABLE
        | ffi::SQLITE_DROP_TEMP_INDEX
        | ffi::SQLITE_DROP_TEMP_TABLE
        | ffi::SQLITE_DROP_TEMP_TRIGGER
        | ffi::SQLITE_DROP_TEMP_VIEW
        | ffi::SQLITE_DROP_TRIGGER
        | ffi::SQLITE_DROP_VIEW
        | ffi::SQLITE_DROP_VTABLE => Some(format!("DROP of {first} changes the schema")),
        ffi::SQLITE_ALTER_TABLE => Some(format!("ALTER TABLE {first} changes the schema")),
        ffi::SQLITE_REINDEX | ffi::SQLITE_ANALYZE => {
            Some(format!("{first}: REINDEX and ANALYZE write"))
        }
        other => Some(format!("SQLite action {other} is not a read")),
    }
}

/// Installs a time limit on `conn`: a statement still running `limit` from now is interrupted
/// (SQLite's progress handler, asked every few thousand virtual-machine steps). Remove it with
/// [`remove_time_limit`].
pub async fn set_time_limit(conn: &mut SqliteConnection, limit: Duration) -> sqlx::Result<()> {
    let deadline = Instant::now() + limit;
    conn.lock_handle()
        .await?
        .set_progress_handler(4096, move || Instant::now() < deadline);
    Ok(())
}

/// Removes [`set_time_limit`]'s limit.
pub async fn remove_time_limit(conn: &mut SqliteConnection) -> sqlx::Result<()> {
    conn.lock_handle().await?.remove_progress_handler();
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::borrow::Cow;

    fn judged(action: c_int, first: Option<&str>, second: Option<&str>) -> Option<String> {
        judge_action(action, first.map(Cow::Borrowed), second.map(Cow::Borrowed))
    }

    #[test]
    fn the_authorizer_allows_reads_and_names_what_it_refuses() {
        assert_eq!(judged(ffi::SQLITE_SELECT, None, None), None);
        assert_eq!(judged(ffi::SQLITE_READ, Some("jobs"), Some("state")), None);
        assert_eq!(judged(ffi::SQLITE_FUNCTION, None, Some("count")), None);
        assert_eq!(
            judged(ffi::SQLITE_PRAGMA, Some("table_info"), Some("jobs")),
            None
        );
        assert_eq!(judged(ffi::SQLITE_PRAGMA, Some("user_version"), None), None);
        assert!(
            judged(ffi::SQLITE_PRAGMA, Some("user_version"), Some("7"))
                .unwrap()
                .contains("changes a setting")
        );
        assert!(
            judged(ffi::SQLITE_PRAGMA, Some("journal_mode"), None)
                .unwrap()
                .contains("journal_mode")
        );
        assert!(
            judged(ffi::SQLITE_FUNCTION, None, Some("load_extension"))
                .unwrap()
                .contains("load_extension")
        );
        assert!(
            judged(ffi::SQLITE_ATTACH, Some("x.db"), None)
                .unwrap()
                .contains("x.db")
        );
        assert!(
            judged(ffi::SQLITE_INSERT, Some("jobs"), None)
                .unwrap()
                .contains("INSERT into jobs")
        );
    }
}
