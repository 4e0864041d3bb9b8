//! Sweeps: definitions of families of flight conditions, expanded into optimisation jobs.

pub mod continuation;
pub mod definition;
pub mod file;
pub mod parameters;
pub mod plan;
mod stored;

pub use definition::{GridPoint, SweepDefinition, Vary};
pub use parameters::{ParameterSet, Variant};
pub use plan::{ExpansionPlan, PlannedCondition, StartSet};
pub use stored::Unreadable;
