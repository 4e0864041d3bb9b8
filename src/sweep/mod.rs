//! Sweeps: definitions of families of flight conditions, expanded into optimisation jobs.

pub mod definition;
pub mod plan;

pub use definition::SweepDefinition;
pub use plan::{ExpansionPlan, PlannedCondition};
