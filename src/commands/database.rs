//! The database's read-only query, `db check`, and a query's cells as text and CSV.

use super::*;

/// `query`: one statement on the database opened read-only, as column names and rows, with
/// text values bound to its `$1`, `$2`, … placeholders. A statement that could write is refused
/// before it runs, naming what was refused ([`Store::read_only_query`]).
pub async fn read_only_query(
    location: &Location,
    sql: &str,
    params: &[&str],
) -> Result<(Vec<String>, Vec<Vec<Value>>)> {
    Store::reading(location, async |store| {
        store
            .refuse_if_damaged(crate::store::QUERY_CHECK_LIMIT_BYTES)
            .await?;
        Ok(store
            .read_only_query(sql, params, crate::store::ReadLimits::NONE)
            .await?
            .0)
    })
    .await
    .map_err(|e: crate::Error| e.at(location))
}

/// `db check`: SQLite's integrity check and every sweep's invariants
/// ([`Store::check`]), plus whether each stored definition still reads as a sweep. A file SQLite
/// cannot even open as a database is reported as damaged, not as an error.
pub async fn check_database(location: &Location) -> Result<crate::store::CheckReport> {
    use crate::store::{CheckReport, StorageFault};
    let store = match Store::open_for_check(location).await {
        Ok(store) => store,
        Err(crate::store::StoreError::Storage(e)) if e.fault == StorageFault::Malformed => {
            return Ok(CheckReport {
                integrity: vec![e.detail],
                integrity_checked: true,
                ..Default::default()
            });
        }
        Err(e) => return Err(e.into()),
    };
    let (_, host, _) = crate::runner::runner_identity();
    let result = store
        .check(&host, crate::runner::RunOptions::default().stale_after)
        .await;
    let definitions = match &result {
        Ok(report) if report.unreadable.is_empty() => store.sweeps().await.ok(),
        _ => None,
    };
    store.close().await?;
    let mut report = result?;
    for sweep in definitions.unwrap_or_default() {
        if let Err(e) = SweepDefinition::from_canonical_json(&sweep.definition_json)
            && let Some(findings) = report.sweeps.iter_mut().find(|f| f.name == sweep.name)
        {
            findings
                .problems
                .push(format!("its stored definition cannot be read: {e}"));
        }
    }
    Ok(report)
}

/// `db pull`: every sweep of `from` (or those named in `sweeps`) copied into the SQLite file
/// `into`, created where it does not exist; from a damaged file, every row that can still be
/// read ([`Store::pull_into`]).
pub async fn pull_database(
    from: &Location,
    into: &Location,
    sweeps: &[String],
) -> Result<crate::store::PullSummary> {
    Store::reading(from, async |source: &Store| {
        Store::writing(into, async |target: &Store| {
            Ok::<_, crate::Error>(source.pull_into(target, sweeps).await?)
        })
        .await
    })
    .await
}

/// What `db upgrade` did besides the migrations: solutions given an energy budget and a
/// checksum that were stored without one.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Upgrade {
    /// Solutions whose energy budget was computed.
    pub budgets_filled: usize,
    /// Solutions whose checksum was computed.
    pub checksums_filled: usize,
}

/// `db upgrade`: opening for writing applies the migrations; then the reader role (PostgreSQL),
/// and the energy budgets and checksums of solutions stored before they existed.
pub async fn upgrade_database(location: &Location) -> Result<Upgrade> {
    Store::writing(location, async |store: &Store| {
        store.ensure_reader_role().await?;
        let budgets_filled = crate::runner::fill_energy_budgets(store).await?;
        Ok::<_, crate::Error>(Upgrade {
            budgets_filled,
            checksums_filled: store.fill_checksums().await?,
        })
    })
    .await
}

/// A query's cell as text: nothing for NULL, a string as it is, anything else as JSON writes it
/// (numbers in full).
pub fn query_cell(value: &Value) -> String {
    match value {
        Value::Null => String::new(),
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// A query's rows as CSV (the `csv` crate quotes what needs quoting), a header of `columns`
/// first: `wingbeat query --csv`, `export` and `serve`'s CSV download.
pub fn write_csv(
    columns: &[String],
    rows: &[Vec<Value>],
    out: impl std::io::Write,
) -> std::result::Result<(), csv::Error> {
    let mut writer = csv::Writer::from_writer(out);
    writer.write_record(columns)?;
    for r in rows {
        writer.write_record(r.iter().map(query_cell))?;
    }
    writer.flush()?;
    Ok(())
}
