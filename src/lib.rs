//! wingbeat: power-optimal wing kinematics of a flapping bird (after Parslew 2015), and the
//! sweep runner that solves whole families of flight conditions.
//!
//! Layers, each depending only on those above it in this list:
//! - [`physics`]: the wingbeat model (pure, generic over `f64` and dual numbers; no I/O);
//! - `optimise` (feature `solver`): SLSQP from many starts, classification of optima;
//! - `input` and `sweep` (feature `solver`): bird, polar and sweep files, validated;
//! - `store` (feature `runner`): all SQL, on SQLite or PostgreSQL; it takes expansion plans
//!   and knows nothing of sweep files;
//! - `runner`: claims jobs from the store and solves them on a pool of threads;
//! - `report`: figures and the paper comparison;
//! - `commands`: the operations behind the commands as plain data (the command line and the
//!   Python package both call them);
//! - the `wingbeat` binary: the command line.

#![warn(missing_docs)]

/// The physics: the crate `wingbeat-physics` (crates/physics), which depends on nothing of this
/// one, so that the compiler keeps it below every other layer.
pub use wingbeat_physics as physics;

#[cfg(feature = "solver")]
pub mod error;
#[cfg(feature = "solver")]
pub mod input;

#[cfg(feature = "solver")]
pub use error::{Error, Interface, Result};

#[cfg(feature = "solver")]
pub mod options;

#[cfg(feature = "solver")]
pub mod optimise;

#[cfg(feature = "solver")]
pub mod sweep;

#[cfg(feature = "runner")]
pub mod store;

#[cfg(feature = "runner")]
pub mod runner;

#[cfg(feature = "runner")]
pub mod report;

#[cfg(feature = "runner")]
pub mod commands;

#[cfg(feature = "runner")]
pub mod serve;
