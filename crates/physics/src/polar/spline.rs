//! One tabulated coefficient as a natural cubic spline over the alpha knots.

use crate::number::Number;

/// One coefficient as a natural cubic spline over the alpha knots.
#[derive(Debug, Clone)]
pub(super) struct Spline {
    /// Per interval `i`: value, slope, curvature/2, and third-derivative/6 at knot `i`.
    pub(super) coefficients: Vec<[f64; 4]>,
    /// Value and slope at the first and last knot (for the linear extension in the bands).
    pub(super) start: (f64, f64),
    pub(super) end: (f64, f64),
}

impl Spline {
    /// The spline of the values times `factor` (a spline is linear in its data).
    pub(super) fn scaled(&self, factor: f64) -> Self {
        Self {
            coefficients: self
                .coefficients
                .iter()
                .map(|c| c.map(|x| x * factor))
                .collect(),
            start: (self.start.0 * factor, self.start.1 * factor),
            end: (self.end.0 * factor, self.end.1 * factor),
        }
    }

    /// Natural cubic spline (zero second derivative at both ends) through `(x, y)`.
    pub(super) fn natural(x: &[f64], y: &[f64]) -> Self {
        let n = x.len();
        let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
        // Tridiagonal system for the second derivatives m[1..n-1] (Thomas algorithm).
        let mut m = vec![0.0; n];
        let mut diag = vec![0.0; n];
        let mut rhs = vec![0.0; n];
        for i in 1..n - 1 {
            diag[i] = 2.0 * (h[i - 1] + h[i]);
            rhs[i] = 6.0 * ((y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1]);
        }
        for i in 2..n - 1 {
            let factor = h[i - 1] / diag[i - 1];
            diag[i] -= factor * h[i - 1];
            rhs[i] -= factor * rhs[i - 1];
        }
        for i in (1..n - 1).rev() {
            m[i] = (rhs[i] - h[i] * m[i + 1]) / diag[i];
        }
        let coefficients: Vec<[f64; 4]> = (0..n - 1)
            .map(|i| {
                let slope = (y[i + 1] - y[i]) / h[i] - h[i] * (2.0 * m[i] + m[i + 1]) / 6.0;
                [y[i], slope, m[i] / 2.0, (m[i + 1] - m[i]) / (6.0 * h[i])]
            })
            .collect();
        let last = coefficients[n - 2];
        let hl = h[n - 2];
        let end_value = last[0] + hl * (last[1] + hl * (last[2] + hl * last[3]));
        let end_slope = last[1] + hl * (2.0 * last[2] + 3.0 * hl * last[3]);
        Self {
            start: (y[0], coefficients[0][1]),
            end: (end_value, end_slope),
            coefficients,
        }
    }

    #[inline(always)]
    pub(super) fn eval<T: Number>(&self, interval: usize, dx: T) -> T {
        let [a, b, c, d] = self.coefficients[interval];
        ((dx * d + c) * dx + b) * dx + a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_spline_reproduces_a_line_and_its_ends() {
        let x = [0.0, 1.0, 2.5, 3.0, 4.0];
        let y: Vec<f64> = x.iter().map(|v| 2.0 * v - 1.0).collect();
        let s = Spline::natural(&x, &y);
        assert!((s.eval(2, 0.25_f64) - (2.0 * 2.75 - 1.0)).abs() < 1e-12);
        assert!((s.end.0 - 7.0).abs() < 1e-12 && (s.end.1 - 2.0).abs() < 1e-12);
    }
}
