//! Where a store is: a SQLite file (a path or `sqlite://PATH`) or a PostgreSQL URL.

use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

/// A database: what `--db` names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Location {
    /// A SQLite file.
    Sqlite(PathBuf),
    /// A PostgreSQL connection URL (`postgres://user@host/db?host=/socket/dir`).
    Postgres(String),
}

impl FromStr for Location {
    type Err = String;

    /// `postgres://…` or `postgresql://…`; `sqlite://PATH` (also `sqlite:PATH`); else a path.
    fn from_str(text: &str) -> Result<Self, String> {
        if text.starts_with("postgres://") || text.starts_with("postgresql://") {
            return Ok(Self::Postgres(text.to_string()));
        }
        let path = text
            .strip_prefix("sqlite://")
            .or_else(|| text.strip_prefix("sqlite:"))
            .unwrap_or(text);
        if path.is_empty() {
            return Err("empty database path".to_string());
        }
        if path.contains("://") {
            return Err(format!(
                "`{}`: unknown database kind; give a path, sqlite://PATH or postgres://…",
                redact(text)
            ));
        }
        Ok(Self::Sqlite(PathBuf::from(path)))
    }
}

impl From<&std::path::Path> for Location {
    fn from(path: &std::path::Path) -> Self {
        Self::Sqlite(path.to_path_buf())
    }
}

impl From<&PathBuf> for Location {
    fn from(path: &PathBuf) -> Self {
        Self::Sqlite(path.clone())
    }
}

impl Location {
    /// Whether this is a PostgreSQL database.
    pub fn is_postgres(&self) -> bool {
        matches!(self, Self::Postgres(_))
    }
}

impl fmt::Display for Location {
    /// The path, or the URL with any password replaced by `***`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Sqlite(path) => write!(f, "{}", path.display()),
            Self::Postgres(url) => f.write_str(&redact(url)),
        }
    }
}

/// A URL with the password of its user part (`user:password@`) replaced by `***`.
pub fn redact(url: &str) -> String {
    let Some((scheme, rest)) = url.split_once("://") else {
        return url.to_string();
    };
    let authority_end = rest.find(['/', '?']).unwrap_or(rest.len());
    let (authority, tail) = rest.split_at(authority_end);
    match authority.rsplit_once('@') {
        Some((user_info, host)) if user_info.contains(':') => {
            let user = user_info.split(':').next().unwrap_or("");
            format!("{scheme}://{user}:***@{host}{tail}")
        }
        _ => url.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locations_parse_and_never_print_a_password() {
        assert_eq!(
            "runs.db".parse::<Location>(),
            Ok(Location::Sqlite("runs.db".into()))
        );
        assert_eq!(
            "sqlite:///tmp/a.db".parse::<Location>(),
            Ok(Location::Sqlite("/tmp/a.db".into()))
        );
        let url = "postgres://wingbeat:s3cret@db.example:5432/sweeps?sslmode=require";
        let location: Location = url.parse().unwrap();
        assert!(location.is_postgres());
        assert_eq!(
            location.to_string(),
            "postgres://wingbeat:***@db.example:5432/sweeps?sslmode=require"
        );
        assert_eq!(
            redact("postgres://wingbeat@localhost/postgres?host=/tmp/x"),
            "postgres://wingbeat@localhost/postgres?host=/tmp/x"
        );
        assert!(
            "mysql://x:y@h/d"
                .parse::<Location>()
                .unwrap_err()
                .contains("x:***@h")
        );
    }
}
