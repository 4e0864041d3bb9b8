//! Sweeps: definitions of families of flight conditions, expanded into optimisation jobs.

pub mod definition;
#[cfg(feature = "runner")]
pub mod runner;

pub use definition::SweepDefinition;
