//! The force balance's one test, in one unit: a residual as a fraction of the bird's weight,
//! which is what the problem's equality constraints are.

/// Largest force residual of a converged run, as a fraction of the weight.
pub const RESIDUAL_TOLERANCE: f64 = 1e-4;

/// Whether every force residual, each a fraction of the weight, is within
/// [`RESIDUAL_TOLERANCE`].
pub fn is_balanced(residual_fractions: impl IntoIterator<Item = f64>) -> bool {
    residual_fractions
        .into_iter()
        .all(|h| h.abs() <= RESIDUAL_TOLERANCE)
}
