//! The command line: a thin layer over the library.

pub mod args;
pub mod bird;
pub mod cluster;
pub mod draw;
pub mod eval;
pub mod plot;
pub mod serve;
pub mod solve;
pub mod stop;
pub mod study;
pub mod sweep;

use clap::{Parser, Subcommand};

/// The async runtime of a command that talks to the database: one thread (the solver threads
/// are the runner's own).
pub fn runtime() -> std::io::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
}

/// Power-optimal wing kinematics of a flapping bird (after Parslew 2015).
#[derive(Debug, Parser)]
#[command(name = "wingbeat", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Evaluate one wingbeat: forces, induced velocity, power.
    Eval(eval::EvalArgs),
    /// Draw both wings through the beat (SVG), or animate it.
    Draw(draw::DrawArgs),
    /// Find the power-optimal wingbeat of one flight condition from many starts.
    Solve(solve::SolveArgs),
    /// Sweeps of many conditions, stored in SQLite: run, status, retry, list.
    #[command(subcommand)]
    Sweep(sweep::SweepCommand),
    /// Run a read-only SQL query on the database.
    Query(sweep::QueryArgs),
    /// Write a sweep's converged solutions to CSV.
    Export(sweep::ExportArgs),
    /// Draw a sweep's figures (or one solution's wingbeat) as SVG.
    Plot(plot::PlotArgs),
    /// Write report/paper-comparison.md: the paper's numbers beside the program's.
    Report(plot::ReportArgs),
    /// Drain the job queue of a shared database (cluster mode): claim, solve, commit, until
    /// nothing is pending and nothing runs under a live worker.
    Worker(cluster::WorkerArgs),
    /// Database maintenance: pull a shared database's results into a local SQLite file.
    #[command(subcommand)]
    Db(cluster::DbCommand),
    /// Write a bird file from body mass, wingspan and wing area by published allometry.
    Bird(bird::BirdArgs),
    /// SLURM: submit one job array of workers for a sweep.
    #[command(subcommand)]
    Slurm(cluster::SlurmCommand),
    /// Numerical studies of the model: the discretisation study.
    #[command(subcommand)]
    Study(study::StudyCommand),
    /// Watch sweeps and browse their results in a local web page (read only).
    Serve(serve::ServeArgs),
}
