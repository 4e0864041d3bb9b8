//! The sweep runner end to end, on SQLite.

mod refusals;
mod resume;
mod retry;
mod run;
