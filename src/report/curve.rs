//! A power curve: one run per speed, in speed order, and the one rule for its minimum.
//!
//! The minimum-power speed of a stored sweep is the solved speed whose run has the least power
//! ([`PowerCurve::cheapest`]): every report that speaks of "the minimum-power speed" means that
//! speed and that run, so that what is said there (its mode, its kinematics) was solved there.
//! Where a report estimates the speed between the solved ones (the validation's comparison
//! with measured minimum-power speeds), it takes the vertex of the parabola through the
//! cheapest speed and its two neighbours ([`PowerCurve::vertex`]).

use crate::report::figures::{SolutionPoint, globals};
use crate::store::SolutionRow;

/// A point of a power curve: a speed and a power.
pub trait OnCurve {
    /// Flight speed, m/s.
    fn speed_mps(&self) -> f64;
    /// Mean power, W.
    fn power_w(&self) -> f64;
}

impl OnCurve for SolutionPoint {
    fn speed_mps(&self) -> f64 {
        self.speed_mps
    }
    fn power_w(&self) -> f64 {
        self.power_w
    }
}

impl OnCurve for SolutionRow {
    fn speed_mps(&self) -> f64 {
        self.speed_mps
    }
    fn power_w(&self) -> f64 {
        self.values.power_w
    }
}

/// `(speed m/s, power W)`.
impl OnCurve for (f64, f64) {
    fn speed_mps(&self) -> f64 {
        self.0
    }
    fn power_w(&self) -> f64 {
        self.1
    }
}

impl<T: OnCurve + ?Sized> OnCurve for &T {
    fn speed_mps(&self) -> f64 {
        (**self).speed_mps()
    }
    fn power_w(&self) -> f64 {
        (**self).power_w()
    }
}

/// Runs of one curve, in speed order.
#[derive(Debug, Clone)]
pub struct PowerCurve<T> {
    points: Vec<T>,
}

impl<'a> PowerCurve<&'a SolutionPoint> {
    /// The curve of a sweep's global runs.
    pub fn of_globals(points: &'a [SolutionPoint]) -> Self {
        Self::new(globals(points))
    }
}

impl<T: OnCurve> PowerCurve<T> {
    /// The curve through `points` (sorted by speed; the order of equal speeds is kept).
    pub fn new(points: impl IntoIterator<Item = T>) -> Self {
        let mut points: Vec<T> = points.into_iter().collect();
        points.sort_by(|a, b| a.speed_mps().total_cmp(&b.speed_mps()));
        Self { points }
    }

    /// Its points, in speed order.
    pub fn points(&self) -> &[T] {
        &self.points
    }

    /// The point at `speed_mps` (within 1e-9 m/s).
    pub fn at(&self, speed_mps: f64) -> Option<&T> {
        self.points
            .iter()
            .find(|p| (p.speed_mps() - speed_mps).abs() < 1e-9)
    }

    /// The minimum-power point: the solved speed of least power (the slowest of equal ones).
    pub fn cheapest(&self) -> Option<&T> {
        self.points
            .iter()
            .min_by(|a, b| a.power_w().total_cmp(&b.power_w()))
    }

    /// The minimum-power speed ([`Self::cheapest`]'s), m/s.
    pub fn minimum_power_speed(&self) -> Option<f64> {
        self.cheapest().map(|p| p.speed_mps())
    }

    /// The least power between the solved speeds, `(speed m/s, power W)`: the vertex of the
    /// parabola through the cheapest speed and its neighbours (the cheapest speed itself at an
    /// end of the curve, or where the three do not curve upward).
    pub fn vertex(&self) -> Option<(f64, f64)> {
        let i = (0..self.points.len()).min_by(|&a, &b| {
            self.points[a]
                .power_w()
                .total_cmp(&self.points[b].power_w())
        })?;
        let p = |k: usize| (self.points[k].speed_mps(), self.points[k].power_w());
        if i == 0 || i + 1 == self.points.len() {
            return Some(p(i));
        }
        let ((x0, y0), (x1, y1), (x2, y2)) = (p(i - 1), p(i), p(i + 1));
        // Divided differences; the middle point is the lowest, so the curvature is positive.
        let d01 = (y1 - y0) / (x1 - x0);
        let d12 = (y2 - y1) / (x2 - x1);
        let a = (d12 - d01) / (x2 - x0);
        if a <= 0.0 {
            return Some(p(i));
        }
        let b = d01 - a * (x0 + x1);
        let x = -b / (2.0 * a);
        let y = y0 + d01 * (x - x0) + a * (x - x0) * (x - x1);
        Some((x, y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_vertex_of_a_parabola_is_found_between_its_speeds() {
        // P = 2 (V - 13.3)^2 + 5, solved at whole speeds.
        let curve = PowerCurve::new(
            (10..=16).map(|v| (f64::from(v), 2.0 * (f64::from(v) - 13.3).powi(2) + 5.0)),
        );
        let (v, p) = curve.vertex().unwrap();
        assert!(
            (v - 13.3).abs() < 1e-12 && (p - 5.0).abs() < 1e-12,
            "{v} {p}"
        );
        assert_eq!(curve.minimum_power_speed(), Some(13.0));
    }

    #[test]
    fn the_cheapest_speed_at_an_end_is_its_own_vertex() {
        let curve = PowerCurve::new([(12.0, 3.0), (10.0, 5.0), (11.0, 4.0)]);
        assert_eq!(curve.points()[0].0, 10.0, "sorted by speed");
        assert_eq!(curve.vertex(), Some((12.0, 3.0)));
        assert_eq!(curve.at(11.0), Some(&(11.0, 4.0)));
    }
}
