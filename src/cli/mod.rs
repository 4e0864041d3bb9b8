//! The command line: a thin layer over the library.

pub mod args;
pub mod eval;
pub mod solve;

use clap::{Parser, Subcommand};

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
    /// Find the power-optimal wingbeat of one flight condition from many starts.
    Solve(solve::SolveArgs),
}
