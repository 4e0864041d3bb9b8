//! Opening a store: creating and migrating a SQLite file or connecting to PostgreSQL, or
//! opening an existing database read-only after checking its schema.

use super::{Backend, Location, Store, StoreResult};
use crate::Error;
use sqlx::postgres::{PgConnectOptions, PgPool, PgPoolOptions};
use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteSynchronous};
use std::time::Duration;

/// The schema of each backend: what `open` applies and `open_read_only` requires.
static SQLITE_MIGRATIONS: sqlx::migrate::Migrator = sqlx::migrate!("./migrations/sqlite");
static POSTGRES_MIGRATIONS: sqlx::migrate::Migrator = sqlx::migrate!("./migrations/postgres");

impl Store {
    /// Opens (creating a SQLite file if needed) the database and applies the migrations.
    pub async fn open(location: &Location) -> StoreResult<Self> {
        let opened = |message: String| Error::Open {
            what: location.to_string(),
            message,
        };
        let backend = match location {
            Location::Sqlite(path) => {
                let options = SqliteConnectOptions::new()
                    .filename(path)
                    .create_if_missing(true)
                    .journal_mode(SqliteJournalMode::Wal)
                    .synchronous(SqliteSynchronous::Normal)
                    .busy_timeout(Duration::from_secs(30))
                    .foreign_keys(true);
                let pool = SqlitePoolOptions::new()
                    .max_connections(2)
                    .connect_with(options)
                    .await
                    .map_err(|e| opened(format!("cannot open the database: {e}")))?;
                SQLITE_MIGRATIONS
                    .run(&pool)
                    .await
                    .map_err(|e| opened(format!("migrations: {e}")))?;
                Backend::Sqlite(pool)
            }
            Location::Postgres(url) => {
                let pool = Self::postgres_pool(url, false)
                    .await
                    .map_err(|e| opened(format!("cannot connect: {e}")))?;
                POSTGRES_MIGRATIONS
                    .run(&pool)
                    .await
                    .map_err(|e| opened(format!("migrations: {e}")))?;
                Backend::Postgres(pool)
            }
        };
        Ok(Self {
            backend,
            location: location.clone(),
        })
    }

    /// Opens an existing database read-only (for `query`, `plot`, `report`): any statement
    /// that writes fails.
    pub async fn open_read_only(location: &Location) -> StoreResult<Self> {
        let opened = |message: String| Error::Open {
            what: location.to_string(),
            message,
        };
        let backend = match location {
            Location::Sqlite(path) => {
                if !path.exists() {
                    return Err(opened(
                        "no such database (run a sweep first, or pass --db)".to_string(),
                    ));
                }
                let options = SqliteConnectOptions::new()
                    .filename(path)
                    .read_only(true)
                    .busy_timeout(Duration::from_secs(30));
                let pool = SqlitePoolOptions::new()
                    .max_connections(1)
                    .connect_with(options)
                    .await
                    .map_err(|e| opened(format!("cannot open the database: {e}")))?;
                Backend::Sqlite(pool)
            }
            Location::Postgres(url) => Backend::Postgres(
                Self::postgres_pool(url, true)
                    .await
                    .map_err(|e| opened(format!("cannot connect: {e}")))?,
            ),
        };
        let store = Self {
            backend,
            location: location.clone(),
        };
        store.check_schema().await.map_err(|e| match e {
            Error::Database(e) => opened(format!("cannot read its schema version: {e}")),
            other => other,
        })?;
        Ok(store)
    }

    /// Refuses a database whose schema is older than this program's (its read-only commands
    /// would fail on a missing column), naming the command that upgrades it.
    async fn check_schema(&self) -> StoreResult<()> {
        let needed = match &self.backend {
            Backend::Sqlite(_) => SQLITE_MIGRATIONS.iter().count(),
            Backend::Postgres(_) => POSTGRES_MIGRATIONS.iter().count(),
        } as i64;
        let sql = "SELECT COUNT(*) FROM _sqlx_migrations WHERE success";
        let applied: (i64,) = on_pool!(self, pool => sqlx::query_as(sql).fetch_one(pool).await?);
        if applied.0 < needed {
            return Err(Error::Open {
                what: self.location.to_string(),
                message: format!(
                    "its schema is at migration {} of {needed}, older than this program's; \
                     run `wingbeat db upgrade --db {}` once to upgrade it",
                    applied.0, self.location
                ),
            });
        }
        Ok(())
    }

    /// A small pool (docs/cluster.md: the connection budget). The password, if any, comes
    /// from the URL, `PGPASSWORD` or `~/.pgpass` (sqlx reads both), never from a script.
    async fn postgres_pool(url: &str, read_only: bool) -> Result<PgPool, sqlx::Error> {
        let mut options: PgConnectOptions = url.parse()?;
        if read_only {
            options = options.options([("default_transaction_read_only", "on")]);
        }
        PgPoolOptions::new()
            .max_connections(2)
            .acquire_timeout(Duration::from_secs(60))
            .connect_with(options)
            .await
    }
}
