//! Sweeps: definitions of families of flight conditions, expanded into optimisation jobs.

pub mod definition;

pub use definition::SweepDefinition;
