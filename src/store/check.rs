//! `wingbeat db check`: SQLite's own integrity check, and the store's invariants per sweep
//! (docs/database.md, "The runner's guarantees"): each done job has exactly one solution and no
//! other job has one, each condition's tally matches its jobs, a running job's runner is alive
//! or reported stale, and each stored definition's hash matches its text.

use super::*;

/// What `db check` found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CheckReport {
    /// SQLite's `integrity_check` findings (empty when whole; always empty on PostgreSQL,
    /// which keeps its own checksums).
    pub integrity: Vec<String>,
    /// Whether SQLite's integrity check ran (SQLite only).
    pub integrity_checked: bool,
    /// Each sweep's findings, by name.
    pub sweeps: Vec<SweepFindings>,
    /// What could not be checked at all (a table SQLite cannot read).
    pub unreadable: Vec<String>,
}

/// One sweep's findings.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SweepFindings {
    /// The sweep's name.
    pub name: String,
    /// Its jobs and solutions, for the summary line.
    pub jobs: i64,
    /// Its solutions.
    pub solutions: i64,
    /// What is wrong (each makes the check fail).
    pub problems: Vec<String>,
    /// What is worth knowing but not wrong (a stale runner whose jobs the next run takes back,
    /// an expansion that the next run finishes).
    pub notes: Vec<String>,
}

impl CheckReport {
    /// Whether nothing is wrong.
    pub fn is_whole(&self) -> bool {
        self.integrity.is_empty()
            && self.unreadable.is_empty()
            && self.sweeps.iter().all(|s| s.problems.is_empty())
    }
}

/// Counts per sweep that should be zero, each with what it means when it is not.
const INVARIANTS: &[(&str, &str)] = &[
    (
        "SELECT COUNT(*) FROM jobs j WHERE j.sweep_id = $1 AND j.state = 'done' \
         AND NOT EXISTS (SELECT 1 FROM solutions s WHERE s.job_id = j.id)",
        "done jobs have no solution",
    ),
    (
        "SELECT COUNT(*) FROM solutions s JOIN jobs j ON j.id = s.job_id \
         WHERE j.sweep_id = $1 AND j.state <> 'done'",
        "jobs that are not done have a solution",
    ),
    (
        "SELECT COUNT(*) FROM (SELECT s.job_id FROM solutions s JOIN jobs j ON j.id = s.job_id \
         WHERE j.sweep_id = $1 GROUP BY s.job_id HAVING COUNT(*) > 1) AS twice",
        "jobs have more than one solution",
    ),
    (
        "SELECT COUNT(*) FROM solutions s JOIN conditions c ON c.id = s.condition_id \
         WHERE c.sweep_id = $1 AND NOT EXISTS (SELECT 1 FROM jobs j WHERE j.id = s.job_id AND j.condition_id = s.condition_id)",
        "solutions name no job of their condition",
    ),
    (
        "SELECT COUNT(*) FROM conditions c WHERE c.sweep_id = $1 AND ( \
           c.jobs_total <> (SELECT COUNT(*) FROM jobs j WHERE j.condition_id = c.id) \
           OR c.jobs_done <> (SELECT COUNT(*) FROM jobs j WHERE j.condition_id = c.id AND j.state = 'done') \
           OR c.jobs_failed <> (SELECT COUNT(*) FROM jobs j WHERE j.condition_id = c.id AND j.state = 'failed') \
           OR c.jobs_skipped <> (SELECT COUNT(*) FROM jobs j WHERE j.condition_id = c.id AND j.state = 'skipped'))",
        "conditions' tallies disagree with their jobs (a finished condition may still hold pending or running jobs)",
    ),
    (
        "SELECT COUNT(*) FROM conditions c WHERE c.sweep_id = $1 AND c.infeasible_reason IS NOT NULL \
         AND EXISTS (SELECT 1 FROM jobs j WHERE j.condition_id = c.id AND j.state IN ('done', 'pending'))",
        "conditions marked infeasible have done or pending jobs",
    ),
    (
        "SELECT COUNT(*) FROM jobs j WHERE j.sweep_id = $1 AND j.state = 'running' \
         AND (j.runner_id IS NULL OR NOT EXISTS (SELECT 1 FROM runners r WHERE r.id = j.runner_id))",
        "running jobs name no registered runner (the next run takes them back)",
    ),
];

impl Store {
    /// Checks the database: SQLite's full `integrity_check`, then every sweep's invariants.
    /// `stale_after` is the heartbeat age past which a runner is reported stale.
    pub async fn check(&self, host: &str, stale_after: Duration) -> StoreResult<CheckReport> {
        let mut report = CheckReport::default();
        if let Backend::Sqlite(pool) = &self.backend {
            let mut conn = pool.acquire().await?;
            // A file damaged badly enough stops the check itself: that is its finding.
            report.integrity = match sqlite::integrity_problems(&mut conn, true).await {
                Ok(findings) => findings,
                Err(e) if e.fault == StorageFault::Malformed => {
                    vec![format!("the integrity check itself stopped: {}", e.detail)]
                }
                Err(e) => return Err(e.into()),
            };
            report.integrity_checked = true;
        }
        let sweeps = match self.sweeps().await {
            Ok(sweeps) => sweeps,
            Err(e) => {
                report.unreadable.push(format!("the sweeps table: {e}"));
                return Ok(report);
            }
        };
        for sweep in sweeps {
            let findings = match self.check_sweep(&sweep, host, stale_after).await {
                Ok(findings) => findings,
                Err(e) => SweepFindings {
                    name: sweep.name.clone(),
                    problems: vec![match e.storage() {
                        Some(s) => format!("cannot be read (SQLite: {})", s.detail),
                        None => format!("cannot be read: {e}"),
                    }],
                    ..Default::default()
                },
            };
            report.sweeps.push(findings);
        }
        Ok(report)
    }

    /// The solutions of sweep `sweep_id` whose stored values differ from their checksum (by
    /// id), and how many have none yet.
    async fn checksum_findings(&self, sweep_id: i64) -> StoreResult<(Vec<i64>, usize)> {
        #[derive(sqlx::FromRow)]
        struct Row {
            id: i64,
            checksum: Option<String>,
            #[sqlx(flatten)]
            values: SolutionValues,
        }
        let sql = format!(
            "SELECT s.id, s.checksum, {} FROM solutions s JOIN conditions c ON c.id = s.condition_id \
             WHERE c.sweep_id = $1 ORDER BY s.id",
            SOLUTION_VALUE_COLUMNS
                .iter()
                .map(|c| format!("s.{c}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        let rows: Vec<Row> = on_pool!(self, pool => sqlx::query_as(sqlx::AssertSqlSafe(sql)).bind(sweep_id).fetch_all(pool).await?);
        let mut changed = Vec::new();
        let mut unchecked = 0;
        for row in rows {
            match row.checksum {
                None => unchecked += 1,
                Some(sum) if sum != row.values.checksum() => changed.push(row.id),
                Some(_) => {}
            }
        }
        Ok((changed, unchecked))
    }

    async fn check_sweep(
        &self,
        sweep: &StoredSweep,
        host: &str,
        stale_after: Duration,
    ) -> StoreResult<SweepFindings> {
        let count = async |sql: &'static str| -> StoreResult<i64> {
            Ok(
                on_pool!(self, pool => sqlx::query_scalar(sql).bind(sweep.id).fetch_one(pool).await?),
            )
        };
        let mut findings = SweepFindings {
            name: sweep.name.clone(),
            jobs: count("SELECT COUNT(*) FROM jobs WHERE sweep_id = $1").await?,
            solutions: count(
                "SELECT COUNT(*) FROM solutions s JOIN conditions c ON c.id = s.condition_id WHERE c.sweep_id = $1",
            )
            .await?,
            ..Default::default()
        };
        for (sql, meaning) in INVARIANTS {
            let n = count(sql).await?;
            if n > 0 {
                findings.problems.push(format!("{n} {meaning}"));
            }
        }
        let (changed, unchecked) = self.checksum_findings(sweep.id).await?;
        if !changed.is_empty() {
            const SHOWN: usize = 10;
            let ids: Vec<String> = changed
                .iter()
                .take(SHOWN)
                .map(|id| id.to_string())
                .collect();
            let more = if changed.len() > SHOWN {
                format!(" and {} more", changed.len() - SHOWN)
            } else {
                String::new()
            };
            findings.problems.push(format!(
                "{} solutions hold values that differ from their checksum, changed after they were stored: solution_id {}{more}",
                changed.len(),
                ids.join(", ")
            ));
        }
        if unchecked > 0 {
            findings.notes.push(format!(
                "{unchecked} solutions were stored before solutions had checksums; `wingbeat db upgrade` gives them one"
            ));
        }
        if sha256_hex(&sweep.definition_json) != sweep.definition_hash {
            findings.problems.push(format!(
                "its stored definition does not match its hash (stored {}, text {})",
                &sweep
                    .definition_hash
                    .get(..12)
                    .unwrap_or(&sweep.definition_hash),
                &sha256_hex(&sweep.definition_json)[..12]
            ));
        }
        if sweep.expanded_ms.is_none() {
            findings.notes.push(
                "its expansion is not finished; `sweep run` or `sweep expand` of its file finishes it"
                    .to_string(),
            );
        }
        // Running jobs under runners that are gone: reported, and taken back by the next run.
        let sql = format!(
            "SELECT r.id, r.host, r.pid, {} - r.heartbeat_ms AS age_ms FROM runners r \
             WHERE EXISTS (SELECT 1 FROM jobs j WHERE j.runner_id = r.id AND j.sweep_id = $1 AND j.state = 'running')",
            self.now_sql()
        );
        let holders: Vec<RunnerHealth> = on_pool!(self, pool => sqlx::query_as(sqlx::AssertSqlSafe(sql)).bind(sweep.id).fetch_all(pool).await?);
        for r in holders {
            let gone = r.host == host && !queue::process_alive(r.pid);
            if gone || r.age_ms > stale_after.as_millis() as i64 {
                findings.notes.push(format!(
                    "runner {} is {} and holds running jobs; the next run takes them back",
                    r.id,
                    if gone {
                        "gone (no such process on this host)".to_string()
                    } else {
                        format!("stale (no heartbeat for {} s)", r.age_ms / 1000)
                    }
                ));
            }
        }
        Ok(findings)
    }
}
