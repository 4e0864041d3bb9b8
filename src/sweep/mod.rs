//! Sweeps: definitions of families of flight conditions, expanded into optimisation jobs.
//! (The job store and the runner are still to come: see issue 4.)

pub mod definition;

pub use definition::SweepDefinition;
