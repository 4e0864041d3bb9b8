//! Figures and the comparison with the paper, from sweeps in the database.

pub mod compose;
pub mod continuation;
pub mod curve;
pub mod discretisation;
pub mod drawing;
pub mod energy;
pub mod figures;
pub mod modes;
pub mod paper;
pub mod pennycuick;
pub mod sensitivity;
pub mod species;
pub mod svg;
pub mod validation;
pub mod wake;

/// A Markdown table's head: the row of `cells` and the rule under it.
pub(crate) fn table_head(cells: &[String]) -> String {
    format!("| {} |\n|{}", cells.join(" | "), "---|".repeat(cells.len()))
}
