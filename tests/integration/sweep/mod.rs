//! The sweep runner end to end, on SQLite.

pub mod continuation;
mod envelope;
mod refusals;
mod resume;
mod retry;
mod run;
