//! The physics of one flapping wingbeat: pure functions, no I/O, no async, usable alone
//! (`default-features = false`).
//!
//! Build a [`Model`] of a [`Bird`] with a [`Polar`] and [`ModelSettings`], then evaluate it at
//! a [`FlightCondition`] and a [`Wingbeat`]: [`Model::evaluate`] in `f64` or, for exact
//! gradients, in [`Gradient5`]; [`Model::evaluate_with_budget`] adds the energy budget and
//! [`Model::trace`] one row per time step. docs/model.md is the specification.

pub mod allometry;
mod atan2;
pub mod bird;
pub mod condition;
pub mod dual;
pub mod induced;
pub mod limits;
pub mod model;
pub mod number;
pub mod periodic_wake;
pub mod polar;
pub(crate) mod strips;
pub mod vortex_lattice;

pub use bird::{Bird, Planform};
pub use condition::FlightCondition;
pub use dual::{Gradient5, Gradient8};
pub use model::{
    EnergyBudget, Evaluation, InducedMode, Model, ModelNumber, ModelSettings, PAPER_ASYMMETRY,
    PowerMode, ReferenceGradient5, Trace, TraceRow, VARIABLE_COUNT, WakeMode, Wingbeat, partials,
    seed,
};
pub use number::Number;
pub use polar::{HighAngleOverride, HighAngleParameters, Polar};
pub use strips::KernelVariant;
