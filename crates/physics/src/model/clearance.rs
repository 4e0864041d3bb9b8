//! The wing-intersection measure (docs/model.md section 8): the least distance of any hand
//! strip from the body's mid-plane over the beat, over the few points that can be least.

use super::Model;
use super::kinematics::Step;
use crate::model::ModelNumber;
use crate::strips::Strip;

impl Model {
    /// Lowers `min_clearance` to this step's least hand clearance from the mid-plane, where
    /// lower: `y = e·eta·R·cos phi + x·sin phi·sin theta'` over the hand strips' quarter- and
    /// trailing-edge points (the point is chosen on real parts; its value carries derivatives).
    /// Returns that point `(span, x)` when it lowers `min_clearance` (for the gradient pass).
    #[inline(always)]
    pub(super) fn hand_clearance<T: ModelNumber>(
        &self,
        step: &Step<T>,
        sin_theta_hand: T,
        min_clearance: &mut T,
    ) -> Option<(f64, f64)> {
        let lateral = step.sin_phi * sin_theta_hand;
        let (lat, cphi, ev) = (lateral.re(), step.cos_phi.re(), step.e.re());
        // Linear in the point, so least at one of the candidates.
        let mut best = (f64::INFINITY, 0.0, 0.0);
        for &(span, x) in &self.clearance_points {
            let clearance = ev * span * cphi + x * lat;
            if clearance < best.0 {
                best = (clearance, span, x);
            }
        }
        if best.0 < min_clearance.re() {
            *min_clearance = step.e * step.cos_phi * best.1 + lateral * best.2;
            return Some((best.1, best.2));
        }
        None
    }
}

/// Each strip's quarter-chord and trailing-edge points `(span, chordwise x)`: where the hand
/// clearance is measured.
pub(super) fn hand_points(strips: &[Strip]) -> Vec<(f64, f64)> {
    strips
        .iter()
        .flat_map(|s| [(s.span_m, 0.25 * s.chord_m), (s.span_m, -0.75 * s.chord_m)])
        .collect()
}

/// The points of `points` `(span, x)` at which `a·span + b·x` can be least for some `a ≥ 0`:
/// the vertices of their convex hull on its side facing the root (points inside the hull, on an
/// edge between two vertices, or on the tip side dropped), in their original order.
pub(super) fn clearance_candidates(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut sorted = points.to_vec();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    sorted.dedup();
    if sorted.len() < 3 {
        return points.to_vec();
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    // Andrew's monotone chain: the lower hull left to right, then the upper right to left.
    let mut hull: Vec<(f64, f64)> = Vec::new();
    let reversed: Vec<(f64, f64)> = sorted.iter().rev().copied().collect();
    for pass in [&sorted, &reversed] {
        let start = hull.len();
        for &p in pass {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    // `hull` runs counter-clockwise. The least of `a·span + b·x` with `a ≥ 0` (the clearance
    // has `a = e·cos phi ≥ 0`) falls on a vertex with an adjacent edge whose inward normal
    // points to larger span, that is an edge along which `x` falls: the chain facing the root.
    let m = hull.len();
    let facing_root: Vec<(f64, f64)> = (0..m)
        .filter(|&i| {
            let (prev, v, next) = (hull[(i + m - 1) % m], hull[i], hull[(i + 1) % m]);
            v.1 <= prev.1 || next.1 <= v.1
        })
        .map(|i| hull[i])
        .collect();
    points
        .iter()
        .copied()
        .filter(|p| facing_root.contains(p))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn the_clearance_points_keep_every_point_that_can_be_least() {
        let model = Model::pigeon();
        let all = hand_points(&model.strips[model.first_hand_strip..]);
        assert!(
            model.clearance_points.len() <= 8,
            "{:?}",
            model.clearance_points
        );
        // Every direction with a ≥ 0, the clearance's (a = e·cos phi).
        for i in 0..=3600 {
            let angle = PI * (i as f64 / 3600.0 - 0.5);
            let (a, b) = (angle.cos(), angle.sin());
            let least = |points: &[(f64, f64)]| {
                points
                    .iter()
                    .map(|&(s, x)| a * s + b * x)
                    .fold(f64::INFINITY, f64::min)
            };
            assert_eq!(
                least(&model.clearance_points),
                least(&all),
                "direction {angle}"
            );
        }
    }
}
