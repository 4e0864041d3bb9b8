//! PostgreSQL's part of the store: the role a user's read-only query runs as.

// Without the `postgres` feature nothing calls in here; the text helpers stay, tested.
#![cfg_attr(not(feature = "postgres"), allow(dead_code))]

#[cfg(feature = "postgres")]
use sqlx::{Postgres, Transaction};

/// The role a user's query runs as: it may only `SELECT` from the project's tables and views.
pub const READER_ROLE: &str = "wingbeat_reader";

/// Creates [`READER_ROLE`] where it is missing and the connecting role may create roles, lets
/// the connecting role enter it, and grants it `SELECT` on every table and view of the schema
/// (and on those the connecting role creates later). Idempotent; migration 0004 holds the same
/// block, and `wingbeat db upgrade` runs it again (for a database migrated by a role that could
/// not create roles, once an administrator has created it: docs/cluster.md).
pub const ENSURE_READER_ROLE: &str = include_str!("postgres_reader_role.sql");

/// Enters [`READER_ROLE`] for the rest of the transaction `tx`, which must be read-only.
#[cfg(feature = "postgres")]
pub async fn enter_reader_role(tx: &mut Transaction<'_, Postgres>) -> super::StoreResult<()> {
    sqlx::query("SET LOCAL ROLE wingbeat_reader")
        .execute(&mut **tx)
        .await
        .map_err(|e| {
            super::StoreError::Storage(super::StorageError::new(
                super::StorageFault::PermissionDenied,
                format!(
                    "a read-only query runs as the role {READER_ROLE}, which this connection cannot enter: {}; \
                     run `wingbeat db upgrade` as a role that may create roles, or ask the database's administrator \
                     (docs/cluster.md)",
                    e.as_database_error().map(|d| d.message().to_string()).unwrap_or_else(|| e.to_string())
                ),
            ))
        })?;
    Ok(())
}

impl super::Store {
    /// Runs `ENSURE_READER_ROLE` on PostgreSQL (nothing on SQLite, whose read-only
    /// connection needs no role): `wingbeat db upgrade`.
    pub async fn ensure_reader_role(&self) -> super::StoreResult<()> {
        #[cfg(feature = "postgres")]
        if let super::Backend::Postgres(pool) = &self.backend {
            sqlx::raw_sql(ENSURE_READER_ROLE).execute(pool).await?;
        }
        Ok(())
    }
}

/// The statement with each `$n` placeholder replaced by its value as a quoted SQL string
/// literal (an untyped literal, which PostgreSQL types by its context, as it would a bound
/// parameter of unknown type). Placeholders inside string literals, quoted identifiers,
/// dollar-quoted strings and comments are left alone; the statement runs with
/// `standard_conforming_strings` on, under which a doubled quote is the only escape.
pub fn inline_parameters(sql: &str, params: &[&str]) -> Result<String, String> {
    let bytes = sql.as_bytes();
    let mut out = String::with_capacity(sql.len());
    let mut i = 0;
    let mut named = Vec::new();
    while i < bytes.len() {
        let rest = &sql[i..];
        let skip = if rest.starts_with("--") {
            rest.find('\n').map_or(rest.len(), |n| n + 1)
        } else if rest.starts_with("/*") {
            block_comment_length(rest)
        } else if rest.starts_with('\'') || rest.starts_with("E'") || rest.starts_with("e'") {
            quoted_length(rest, if rest.starts_with('\'') { 0 } else { 1 }, b'\'')
        } else if rest.starts_with('"') {
            quoted_length(rest, 0, b'"')
        } else if let Some(tag) = dollar_tag(rest) {
            rest[tag.len()..]
                .find(tag)
                .map_or(rest.len(), |end| tag.len() + end + tag.len())
        } else if rest.starts_with('$') && rest[1..].starts_with(|c: char| c.is_ascii_digit()) {
            let digits = rest[1..]
                .find(|c: char| !c.is_ascii_digit())
                .unwrap_or(rest.len() - 1);
            let n: usize = rest[1..1 + digits].parse().map_err(|e| format!("{e}"))?;
            if n == 0 {
                return Err("$0 is not a placeholder: they are numbered from $1".to_string());
            }
            named.push(n);
            // Past the values given: scan on for the highest placeholder, to name it.
            if let Some(value) = params.get(n - 1) {
                out.push('\'');
                out.push_str(&value.replace('\'', "''"));
                out.push('\'');
            }
            i += 1 + digits;
            continue;
        } else {
            rest.chars().next().map_or(1, char::len_utf8)
        };
        out.push_str(&rest[..skip]);
        i += skip;
    }
    match super::placeholder_mismatch(&named, params.len()) {
        Some(mismatch) => Err(mismatch),
        None => Ok(out),
    }
}

/// Length of a quoted run starting at `open` (after a prefix of `open` bytes), a doubled quote
/// being an escape; an `E'…'` string also escapes with a backslash.
fn quoted_length(text: &str, open: usize, quote: u8) -> usize {
    let bytes = text.as_bytes();
    let backslash = open == 1;
    let mut i = open + 1;
    while i < bytes.len() {
        if backslash && bytes[i] == b'\\' {
            i += 2;
            continue;
        }
        if bytes[i] == quote {
            if bytes.get(i + 1) == Some(&quote) {
                i += 2;
                continue;
            }
            return i + 1;
        }
        i += 1;
    }
    bytes.len()
}

/// Length of a (nested) block comment at the start of `text`.
fn block_comment_length(text: &str) -> usize {
    let mut depth = 0;
    let mut i = 0;
    while i < text.len() {
        if text[i..].starts_with("/*") {
            depth += 1;
            i += 2;
        } else if text[i..].starts_with("*/") {
            depth -= 1;
            i += 2;
            if depth == 0 {
                return i;
            }
        } else {
            i += text[i..].chars().next().map_or(1, char::len_utf8);
        }
    }
    text.len()
}

/// The opening tag of a dollar-quoted string (`$$` or `$tag$`) at the start of `text`.
fn dollar_tag(text: &str) -> Option<&str> {
    let rest = text.strip_prefix('$')?;
    let end = rest.find('$')?;
    let tag = &rest[..end];
    let valid = tag
        .chars()
        .enumerate()
        .all(|(k, c)| c == '_' || c.is_ascii_alphabetic() || (k > 0 && c.is_ascii_digit()));
    valid.then(|| &text[..end + 2])
}

/// A value PostgreSQL wrote as text, read as its column's type: integers and floats as numbers
/// (a float by Rust's correctly rounded parse of PostgreSQL's exact text, so that it is the
/// stored value to the bit), `numeric` as the nearest float, booleans, JSON as JSON, the rest
/// as text.
fn typed(text: Option<String>, kind: &str) -> serde_json::Value {
    use serde_json::Value;
    let Some(text) = text else {
        return Value::Null;
    };
    let number = |v: Option<serde_json::Number>| v.map_or(Value::Null, Value::Number);
    match kind {
        "INT2" | "INT4" | "INT8" | "OID" => {
            text.parse::<i64>().map_or(Value::String(text), Value::from)
        }
        "FLOAT4" | "FLOAT8" | "NUMERIC" => match text.parse::<f64>() {
            Ok(v) => number(serde_json::Number::from_f64(v)),
            Err(_) => Value::String(text),
        },
        "BOOL" => match text.as_str() {
            "true" => Value::Bool(true),
            "false" => Value::Bool(false),
            _ => Value::String(text),
        },
        "JSON" | "JSONB" => serde_json::from_str(&text).unwrap_or(Value::String(text)),
        _ => Value::String(text),
    }
}

/// A user's statement, run inside `wingbeat_guard.read_only` (as the reader role, where no
/// change of role is possible) in the read-only transaction `tx`: its columns (described, not
/// run) and at most `limits` of its rows, with whether, and why, more were left. Only a
/// statement that returns rows can run there; any other is refused naming its kind.
#[cfg(feature = "postgres")]
pub async fn guarded_rows(
    tx: &mut Transaction<'_, Postgres>,
    statement: &str,
    limits: super::ReadLimits,
) -> super::StoreResult<(super::rows::Table, Option<super::Truncated>)> {
    use futures_util::TryStreamExt;
    use sqlx::{Column, Executor, SqlSafeStr, Statement, TypeInfo};
    let first = statement
        .trim_start_matches(|c: char| c.is_whitespace() || c == '(')
        .split(|c: char| !c.is_ascii_alphabetic())
        .next()
        .unwrap_or("")
        .to_ascii_uppercase();
    if !["SELECT", "WITH", "VALUES", "TABLE"].contains(&first.as_str()) {
        return Err(super::QueryRefusal::writes(format!(
            "`{first}` is not a query that returns rows (on PostgreSQL only SELECT, WITH, VALUES and TABLE run)"
        ))
        .into());
    }
    let described = (&mut **tx)
        .prepare(sqlx::AssertSqlSafe(statement.to_string()).into_sql_str())
        .await?;
    let columns: Vec<(String, String)> = described
        .columns()
        .iter()
        .map(|c| (c.name().to_string(), c.type_info().name().to_string()))
        .collect();
    // Each row's values as PostgreSQL's own text (its shortest exact form of a float), in
    // column order, read back by each column's type; read as a stream, so that the limits
    // stop the reading.
    let mut stream = sqlx::query_scalar::<_, Vec<Option<String>>>(
        "SELECT ARRAY(SELECT e.value FROM json_each_text(r) AS e) FROM wingbeat_guard.read_only($1, $2) AS r",
    )
    .bind(statement)
    .bind(limits.rows.saturating_add(1).min(i64::MAX as usize) as i64)
    .fetch(&mut **tx);
    let mut rows = Vec::new();
    let mut truncated = None;
    let mut bytes = 0usize;
    while let Some(texts) = stream.try_next().await? {
        if rows.len() == limits.rows {
            truncated = Some(super::Truncated::Rows(limits.rows));
            break;
        }
        let row: Vec<serde_json::Value> = texts
            .into_iter()
            .zip(&columns)
            .map(|(text, (_, kind))| typed(text, kind))
            .collect();
        bytes = bytes.saturating_add(row.iter().map(super::value_bytes).sum::<usize>());
        if bytes > limits.bytes {
            truncated = Some(super::Truncated::Bytes(limits.bytes));
            break;
        }
        rows.push(row);
    }
    drop(stream);
    let names = columns.into_iter().map(|(name, _)| name).collect();
    Ok(((names, rows), truncated))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_are_inlined_as_quoted_literals_outside_strings_and_comments() {
        assert_eq!(
            inline_parameters("SELECT * FROM t WHERE a = $1 AND b = $2", &["x", "it's"]).unwrap(),
            "SELECT * FROM t WHERE a = 'x' AND b = 'it''s'"
        );
        assert_eq!(
            inline_parameters(
                "SELECT '$1', \"$1\", $$ $1 $$, $q$ $1 $q$ -- $1\n, /* $1 /* $1 */ */ $1",
                &["v"]
            )
            .unwrap(),
            "SELECT '$1', \"$1\", $$ $1 $$, $q$ $1 $q$ -- $1\n, /* $1 /* $1 */ */ 'v'"
        );
        assert_eq!(
            inline_parameters("SELECT E'\\' $1', $1", &["v"]).unwrap(),
            "SELECT E'\\' $1', 'v'"
        );
        // Too many, too few, a gap and $0, each named.
        assert_eq!(
            inline_parameters("SELECT $2, $1, $3", &["a"]).unwrap_err(),
            "the statement takes 3 values ($1 to $3), but 1 was given"
        );
        assert_eq!(
            inline_parameters("SELECT 1", &["a"]).unwrap_err(),
            "the statement takes no values, but 1 was given"
        );
        assert_eq!(
            inline_parameters("SELECT $1, $3", &["a", "b", "c"]).unwrap_err(),
            "the statement takes 3 values ($1 to $3) but never names $2"
        );
        assert!(
            inline_parameters("SELECT $0", &[])
                .unwrap_err()
                .contains("$0")
        );
    }

    #[test]
    fn text_values_read_back_as_their_columns_types() {
        let float = typed(Some("-1.5530909891481317e-12".to_string()), "FLOAT8");
        assert_eq!(
            float.as_f64().unwrap().to_bits(),
            (-1.5530909891481317e-12f64).to_bits()
        );
        assert_eq!(
            typed(Some("6".to_string()), "FLOAT8"),
            serde_json::json!(6.0)
        );
        assert_eq!(typed(Some("6".to_string()), "INT8"), serde_json::json!(6));
        assert_eq!(
            typed(Some("true".to_string()), "BOOL"),
            serde_json::json!(true)
        );
        assert_eq!(typed(None, "TEXT"), serde_json::Value::Null);
        assert_eq!(typed(Some("x".to_string()), "TEXT"), serde_json::json!("x"));
    }
}
