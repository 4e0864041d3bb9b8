//! The integration tests, as one test binary: the crate is linked once instead of once per file.

mod asymmetry;
mod birds;
mod cli;
mod continuation;
mod distributed_mass;
mod drawing;
mod energy_budget;
mod eval_vectors;
mod high_angle;
mod house;
mod lifting_line;
mod model_invariants;
mod optimiser;
mod options;
mod parameters;
mod periodic_wake;
mod postgres;
mod quantities;
mod report;
mod serve;
mod store;
pub mod sweep;
mod sweep_definitions;
mod util;
mod wake;
