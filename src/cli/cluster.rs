//! Cluster mode: `wingbeat worker` (drains a shared job queue), `wingbeat db pull` (copies a
//! queue's results into a local SQLite file) and `wingbeat slurm submit` (one job array of
//! long-lived workers).

use crate::cli::args::UsageError;
use crate::cli::runtime;
use crate::cli::stop::{self, Cause, note, say};
use crate::cli::sweep::{DbArgs, check_threads};
use anyhow::Context;
use clap::{Args, Subcommand};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};
use wingbeat::runner::{Progress, RunOptions, advance_continuation, run_sweep, runner_identity};
use wingbeat::store::{Location, Store};
use wingbeat::sweep::SweepDefinition;

/// `worker`.
#[derive(Debug, Args)]
pub struct WorkerArgs {
    #[command(flatten)]
    db: DbArgs,
    /// Only these sweeps (repeatable); default: every sweep in the database.
    #[arg(long = "sweep", value_name = "NAME")]
    sweeps: Vec<String>,
    /// Solver threads.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Stop taking jobs after this long (then finish, commit and exit), e.g. 3h55m.
    #[arg(long, value_name = "DURATION", value_parser = parse_duration)]
    max_time: Option<Duration>,
    /// Exit after this long without a job to claim while others still run, e.g. 5m.
    #[arg(long, value_name = "DURATION", value_parser = parse_duration, default_value = "5m")]
    idle_exit: Duration,
    /// A runner whose heartbeat is older than this loses its jobs to the others.
    #[arg(long, value_name = "DURATION", value_parser = parse_duration, default_value = "2m")]
    stale_after: Duration,
}

/// `db`.
#[derive(Debug, Subcommand)]
pub enum DbCommand {
    /// Copy sweeps, conditions, jobs and solutions into a local SQLite file (incremental,
    /// idempotent; running jobs arrive pending, so the copy can be resumed with `sweep run`).
    Pull {
        /// The database to copy from.
        #[arg(long, value_name = "URL|PATH")]
        from: Location,
        /// The SQLite file to copy into (created if missing).
        #[arg(long, value_name = "PATH")]
        into: PathBuf,
        /// Only these sweeps (repeatable).
        #[arg(long = "sweep", value_name = "NAME")]
        sweeps: Vec<String>,
    },
    /// Check the database: SQLite's integrity check and every sweep's invariants (each done job
    /// has one solution, the tallies match the jobs, running jobs have live runners, the
    /// definitions match their hashes). Exits with status 1 when anything is wrong.
    Check {
        #[command(flatten)]
        db: DbArgs,
    },
    /// Apply this version's schema migrations to a database written by an older one (the
    /// read-only commands refuse an old schema rather than change it), and compute the energy
    /// budget of every solution stored without one.
    Upgrade {
        /// The database.
        #[arg(long, value_name = "URL|PATH")]
        db: Location,
    },
}

/// `slurm`.
#[derive(Debug, Subcommand)]
pub enum SlurmCommand {
    /// Expand a sweep and submit one job array of workers that drain it.
    Submit(SubmitArgs),
}

/// `slurm submit`.
#[derive(Debug, Args)]
pub struct SubmitArgs {
    /// The sweep file (TOML).
    file: PathBuf,
    #[command(flatten)]
    db: DbArgs,
    /// Array tasks: one long-lived worker each.
    #[arg(long)]
    workers: usize,
    /// Cores per worker (its solver threads).
    #[arg(long, default_value_t = 2)]
    cpus_per_task: usize,
    /// Time limit per worker, HH:MM:SS (workers stop taking jobs 5 minutes before it).
    #[arg(long, default_value = "04:00:00", value_parser = parse_slurm_time)]
    time: String,
    /// SLURM partition.
    #[arg(long)]
    partition: Option<String>,
    /// SLURM account.
    #[arg(long)]
    account: Option<String>,
    /// Print the script instead of submitting it (nothing is expanded).
    #[arg(long)]
    dry_run: bool,
    #[command(flatten)]
    size: crate::cli::sweep::SizeArgs,
}

/// `3h55m`, `5m`, `90s`, `2h`, or plain seconds.
pub fn parse_duration(text: &str) -> Result<Duration, String> {
    let mut total = 0u64;
    let mut number = String::new();
    for c in text.trim().chars() {
        if c.is_ascii_digit() {
            number.push(c);
            continue;
        }
        let unit = match c {
            'h' => 3600,
            'm' => 60,
            's' => 1,
            _ => {
                return Err(format!(
                    "`{text}`: expected a duration like 3h55m, 5m or 90s"
                ));
            }
        };
        let n: u64 = number
            .parse()
            .map_err(|_| format!("`{text}`: a number must come before `{c}`"))?;
        total += n * unit;
        number.clear();
    }
    if !number.is_empty() {
        total += number.parse::<u64>().map_err(|e| e.to_string())?;
    }
    if total == 0 {
        return Err(format!("`{text}`: must be longer than 0 s"));
    }
    Ok(Duration::from_secs(total))
}

/// `HH:MM:SS` (SLURM's `--time`), returned as given.
fn parse_slurm_time(text: &str) -> Result<String, String> {
    let parts: Vec<&str> = text.split(':').collect();
    let ok = parts.len() == 3
        && parts
            .iter()
            .all(|p| !p.is_empty() && p.chars().all(|c| c.is_ascii_digit()))
        && parts[1].parse::<u32>().is_ok_and(|m| m < 60)
        && parts[2].parse::<u32>().is_ok_and(|s| s < 60);
    if ok {
        Ok(text.to_string())
    } else {
        Err(format!("`{text}`: expected HH:MM:SS"))
    }
}

fn seconds_of(hms: &str) -> u64 {
    hms.split(':')
        .fold(0, |acc, p| acc * 60 + p.parse::<u64>().unwrap_or(0))
}

/// `wingbeat worker`.
pub fn worker(args: WorkerArgs) -> anyhow::Result<()> {
    check_threads("--threads", args.threads)?;
    let interrupted = runtime()?.block_on(async { let stop = stop::install(); Store::writing(&args.db.db, async |store: &Store| -> anyhow::Result<bool> {
        if let Some(limit) = args.max_time {
            tokio::spawn(async move {
                tokio::time::sleep(limit).await;
                note!("--max-time reached: finishing the running jobs and committing");
                stop::request(Cause::TimeLimit);
            });
        }
        let options = RunOptions {
            workers: args.threads,
            progress: Progress::Quiet,
            stale_after: args.stale_after,
            claim_work: Duration::from_secs(1),
            wait_for_others: false,
            ..Default::default()
        };
        let (_, host, _) = runner_identity();
        let (mut done, mut failed) = (0usize, 0usize);
        let mut idle_since = Instant::now();
        loop {
            let sweeps = match args.sweeps.as_slice() {
                [] => store.sweeps().await?,
                names => {
                    let mut found = Vec::new();
                    for name in names {
                        found.push(store.find_sweep(name).await?.ok_or_else(|| {
                            UsageError(format!("no sweep `{name}` in {}", store.location()))
                        })?);
                    }
                    found
                }
            };
            // A sweep whose expansion is unfinished is not taken: its conditions are not all
            // there yet (`sweep run` or `sweep expand` of its file finishes it).
            let sweeps: Vec<_> = sweeps
                .into_iter()
                .filter(|s| s.expanded_ms.is_some())
                .collect();
            let mut claimed_any = false;
            for sweep in &sweeps {
                if stop.load(Ordering::SeqCst) {
                    break;
                }
                // A sweep with nothing pending is not opened (no runner registered, no models
                // built): the idle poll stays one query per sweep. Stale jobs are taken back
                // below and are pending by the next round.
                let work = store.work_left(&[sweep.id], args.stale_after).await?;
                if work.pending == 0 && work.awaiting == 0 {
                    continue;
                }
                // Each definition comes from the database: a node needs only the binary.
                let definition = SweepDefinition::from_canonical_json(&sweep.definition_json)?;
                // A continuation sweep's next jobs, once those before them are finished.
                if work.pending == 0
                    && !advance_continuation(store, &definition, sweep.id).await?.any()
                {
                    continue;
                }
                let summary =
                    run_sweep(store, &definition, sweep.id, &options, Arc::clone(&stop)).await?;
                if summary.done + summary.failed > 0 {
                    claimed_any = true;
                    done += summary.done;
                    failed += summary.failed;
                }
            }
            if stop.load(Ordering::SeqCst) {
                break;
            }
            if claimed_any {
                idle_since = Instant::now();
                continue;
            }
            store.reclaim_stale(&host, args.stale_after).await?;
            let ids: Vec<i64> = sweeps.iter().map(|s| s.id).collect();
            let work = store.work_left(&ids, args.stale_after).await?;
            if work.is_finished() {
                break;
            }
            if work.pending == 0 && idle_since.elapsed() >= args.idle_exit {
                note!(
                    "idle for {} s with {} jobs still running under other workers: exiting (--idle-exit)",
                    idle_since.elapsed().as_secs(),
                    work.running_live
                );
                break;
            }
            // Others still hold jobs: one may die and hand them back.
            tokio::time::sleep(Duration::from_millis(500)).await;
        }
        say!(
            "worker {host}:{}: committed {done} converged and {failed} failed jobs",
            std::process::id()
        );
        Ok(stop.load(Ordering::SeqCst))
    }).await })?;
    if interrupted && let Some(cause) = stop::cause() {
        note!(
            "stopped by {cause}: every job finished so far is committed in {}",
            args.db.db
        );
        std::process::exit(cause.exit_status());
    }
    Ok(())
}

/// `wingbeat db ...`.
pub fn db(command: DbCommand) -> anyhow::Result<()> {
    runtime()?.block_on(async {
        match command {
            DbCommand::Pull { from, into, sweeps } => {
                let summary = wingbeat::commands::pull_database(
                    &from,
                    &Location::Sqlite(into.clone()),
                    &sweeps,
                )
                .await?;
                println!(
                    "pulled {} sweeps from {from} into {}: {} job rows changed, {} solutions added",
                    summary.sweeps,
                    into.display(),
                    summary.jobs_changed,
                    summary.solutions_added
                );
                if !summary.unreadable.is_empty() {
                    println!(
                        "{from} is damaged: every row that could be read is in {}, which is whole \
                         and resumable (`wingbeat sweep run` of the same file solves what was lost):",
                        into.display()
                    );
                    for line in &summary.unreadable {
                        println!("  - {line}");
                    }
                    std::process::exit(1);
                }
            }
            DbCommand::Check { db } => {
                let report = wingbeat::commands::check_database(&db.db).await?;
                print_check(&db.db, &report);
                if !report.is_whole() {
                    std::process::exit(1);
                }
            }
            // Opening for writing applies the migrations.
            DbCommand::Upgrade { db } => {
                let done = wingbeat::commands::upgrade_database(&db).await?;
                println!("{db}: the schema is up to date");
                if done.budgets_filled > 0 {
                    println!(
                        "  energy budgets computed for {} solutions stored without one",
                        done.budgets_filled
                    );
                }
                if done.checksums_filled > 0 {
                    println!(
                        "  checksums computed for {} solutions stored without one",
                        done.checksums_filled
                    );
                }
            }
        }
        Ok(())
    })
}

/// The job-array script: one long-lived worker per array task. `exec` makes the worker the
/// batch shell's process, so SLURM's `--signal=B:TERM@120` reaches it and it stops taking
/// jobs, finishes and commits before the time limit. No password appears: the workers read
/// `~/.pgpass` or `PGPASSWORD` from the environment SLURM passes on.
pub fn sbatch_script(args: &SubmitArgs, sweep: &str, program: &str) -> String {
    let mut lines = vec![
        "#!/bin/bash".to_string(),
        format!("#SBATCH --job-name=wingbeat-{sweep}"),
        format!("#SBATCH --array=0-{}", args.workers.saturating_sub(1)),
        "#SBATCH --ntasks=1".to_string(),
        format!("#SBATCH --cpus-per-task={}", args.cpus_per_task),
        format!("#SBATCH --time={}", args.time),
        "#SBATCH --signal=B:TERM@120".to_string(),
        format!("#SBATCH --output=wingbeat-{sweep}-%A_%a.log"),
    ];
    if let Some(p) = &args.partition {
        lines.push(format!("#SBATCH --partition={p}"));
    }
    if let Some(a) = &args.account {
        lines.push(format!("#SBATCH --account={a}"));
    }
    // Stop claiming 5 minutes before the limit (the signal at 2 minutes is the backstop).
    let max_time = seconds_of(&args.time).saturating_sub(300).max(60);
    lines.push(String::new());
    lines.push("# Progress is in the database: wingbeat sweep status --db URL".to_string());
    lines.push(format!(
        "exec {program} worker --db {} --sweep {sweep} --threads {} --max-time {max_time}s",
        shell_quote(&args.db.db.to_string()),
        args.cpus_per_task
    ));
    lines.join("\n") + "\n"
}

/// Single quotes for the shell.
fn shell_quote(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

/// `wingbeat slurm submit`.
pub fn slurm(command: SlurmCommand) -> anyhow::Result<()> {
    let SlurmCommand::Submit(args) = command;
    if !(1..=10_000).contains(&args.workers) {
        return Err(UsageError(format!(
            "invalid value for --workers: {}; allowed 1 to 10000",
            args.workers
        ))
        .into());
    }
    check_threads("--cpus-per-task", args.cpus_per_task)?;
    if let Location::Postgres(url) = &args.db.db
        && wingbeat::store::redact(url) != *url
    {
        return Err(UsageError(
            "--db: the URL holds a password, which would be written into the job script; \
             put it in ~/.pgpass or PGPASSWORD instead"
                .to_string(),
        )
        .into());
    }
    let definition = args.size.load(&args.file)?;
    let program = std::env::current_exe()
        .context("the path of this program")?
        .display()
        .to_string();
    let script = sbatch_script(&args, &definition.name, &program);
    if args.dry_run {
        print!("{script}");
        return Ok(());
    }
    if !args.db.db.is_postgres() {
        eprintln!(
            "warning: {} is a SQLite file; workers on other nodes need a shared PostgreSQL database",
            args.db.db
        );
    }
    crate::cli::sweep::expand_only(&args.db.db, &definition, false, &args.file)?;
    let script_path = std::env::temp_dir().join(format!(
        "wingbeat-{}-{}.sbatch",
        definition.name,
        std::process::id()
    ));
    std::fs::write(&script_path, &script)
        .with_context(|| format!("writing {}", script_path.display()))?;
    let output = std::process::Command::new("sbatch")
        .arg("--parsable")
        .arg(&script_path)
        .output()
        .context("running sbatch (is SLURM installed and on PATH?)")?;
    if !output.status.success() {
        anyhow::bail!(
            "sbatch failed ({}): {}",
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        );
    }
    let job = String::from_utf8_lossy(&output.stdout).trim().to_string();
    println!(
        "submitted job array {job}: {} workers on sweep `{}`; progress: wingbeat sweep status {} --db {}",
        args.workers, definition.name, definition.name, args.db.db
    );
    Ok(())
}

/// `db check`'s findings, per sweep.
fn print_check(db: &Location, report: &wingbeat::store::CheckReport) {
    const SHOWN: usize = 10;
    if report.integrity_checked {
        match report.integrity.as_slice() {
            [] => println!("{db}: SQLite's integrity check: ok"),
            findings => {
                println!(
                    "{db}: SQLite's integrity check: {} finding{}; the file is damaged",
                    findings.len(),
                    if findings.len() == 1 { "" } else { "s" }
                );
                for line in findings.iter().take(SHOWN) {
                    println!("  - {line}");
                }
                if findings.len() > SHOWN {
                    println!("  - … and {} more", findings.len() - SHOWN);
                }
            }
        }
    }
    for what in &report.unreadable {
        println!("{db}: cannot read {what}");
    }
    for sweep in &report.sweeps {
        let verdict = match sweep.problems.len() {
            0 => "ok".to_string(),
            1 => "1 problem".to_string(),
            n => format!("{n} problems"),
        };
        println!(
            "sweep `{}`: {verdict} ({} jobs, {} solutions)",
            sweep.name, sweep.jobs, sweep.solutions
        );
        for problem in &sweep.problems {
            println!("  - {problem}");
        }
        for note in &sweep.notes {
            println!("  note: {note}");
        }
    }
    if report.is_whole() {
        println!("{db}: nothing is wrong");
    } else if !report.integrity.is_empty() {
        println!(
            "{db}: the file is damaged: restore it from a copy, or pull its sweeps into a new file where they can still be read"
        );
    }
}
