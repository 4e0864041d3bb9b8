//! The physics of one flapping wingbeat: pure functions, no I/O, no async, usable alone
//! (`default-features = false`).

pub mod allometry;
pub mod bird;
pub mod condition;
pub mod dual;
pub mod induced;
pub mod limits;
pub mod model;
pub mod number;
pub mod polar;
pub mod scalar;
pub(crate) mod strips;

pub use bird::{Bird, Planform};
pub use condition::FlightCondition;
pub use model::{
    EnergyBudget, Evaluation, InducedMode, Model, ModelSettings, PowerMode, Trace, TraceRow,
    Wingbeat,
};
pub use polar::Polar;
pub use scalar::{Gradient5, Real, ReferenceGradient5};
pub use strips::KernelVariant;
