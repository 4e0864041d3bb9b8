//! The wing's pose at one moment of the beat, from the model's own kinematics and strips (for
//! drawing): every strip's chord from its leading to its trailing edge, the outline, the tip,
//! in wind axes. The pitch axis is the quarter-chord line (docs/model.md section 3), so a strip's
//! leading edge is `c/4` ahead of it and its trailing edge `3c/4` behind.

use super::kinematics::{Beat, phase_of_time};
use super::{Model, Wingbeat};
use crate::condition::FlightCondition;
use std::f64::consts::PI;

/// One strip at one moment, in wind axes, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StripPose {
    /// The leading edge of the strip's chord (`+c/4` from the pitch axis).
    pub leading_edge_m: [f64; 3],
    /// The trailing edge (`-3c/4`).
    pub trailing_edge_m: [f64; 3],
    /// Whether it is a hand strip (`eta > 1 - hand : wing ratio`).
    pub hand: bool,
}

/// The left wing at one moment of the beat, in wind axes (the right wing is its mirror image in
/// the `x z` plane).
#[derive(Debug, Clone, PartialEq)]
pub struct WingPose {
    /// The moment, as a fraction of the beat (0 at the start of the downstroke).
    pub phase: f64,
    /// The wing's extension `e` (the span is `e·R`).
    pub extension: f64,
    /// Every strip, root to tip.
    pub strips: Vec<StripPose>,
    /// The outline: the leading edge from the root to the tip, then the trailing edge back, at
    /// span fractions 0, every strip's and 1 (the chord is the planform's there).
    pub outline_m: Vec<[f64; 3]>,
    /// The extended tip on the pitch axis (what `--trace` reports as `tip_*_m`).
    pub tip_m: [f64; 3],
}

impl Model {
    /// The left wing's pose at `phase` (a fraction of the beat) of `wingbeat`: the model's own
    /// rotation of each segment (circumduction included) applied to its own strips.
    pub fn pose(&self, wingbeat: &Wingbeat<f64>, phase: f64) -> WingPose {
        let beat = Beat::new(wingbeat, [0.0, 0.0], &FlightCondition::new(0.0, 0.0));
        let phase_fraction = phase_of_time(phase, wingbeat.downstroke_share);
        let (sin_p, cos_p) = (2.0 * PI * phase_fraction).sin_cos();
        let step = beat.at_phase(cos_p, sin_p);
        let (arm, hand, _) = self.segments(&beat, &step);
        let e = step.e;
        let place = |rotation: &[[f64; 3]; 3], x: f64, span: f64| -> [f64; 3] {
            rotation.map(|row| row[0] * x + row[1] * span)
        };
        let length = self.bird.wing_length_m;
        let chord_scale = self.settings.chord_scale;
        let j_count = self.strips.len() as f64;
        let segment_of = |j: usize| match &hand {
            Some(h) if j >= self.first_hand_strip => &h.rotation,
            _ => &arm.rotation,
        };
        let strips: Vec<StripPose> = self
            .strips
            .iter()
            .enumerate()
            .map(|(j, strip)| {
                let rotation = segment_of(j);
                let span = e * strip.span_m;
                StripPose {
                    leading_edge_m: place(rotation, 0.25 * strip.chord_m, span),
                    trailing_edge_m: place(rotation, -0.75 * strip.chord_m, span),
                    hand: j >= self.first_hand_strip,
                }
            })
            .collect();
        // The outline at the root, at each strip and at the tip; the root and tip in the arm's
        // and the hand's frames respectively.
        let mut stations: Vec<(f64, usize)> = vec![(0.0, 0)];
        stations.extend((0..self.strips.len()).map(|j| ((j as f64 + 0.5) / j_count, j)));
        stations.push((1.0, self.strips.len().saturating_sub(1)));
        let chord = |eta: f64| self.bird.planform.chord_at(eta) * chord_scale;
        let mut outline: Vec<[f64; 3]> = stations
            .iter()
            .map(|&(eta, j)| place(segment_of(j), 0.25 * chord(eta), e * eta * length))
            .collect();
        outline.extend(
            stations
                .iter()
                .rev()
                .map(|&(eta, j)| place(segment_of(j), -0.75 * chord(eta), e * eta * length)),
        );
        WingPose {
            phase,
            extension: e,
            strips,
            outline_m: outline,
            tip_m: self.tip_position(&arm, e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Bird, ModelSettings, Polar};

    #[test]
    fn the_pose_is_the_models_own_geometry() {
        // At mid-downstroke of a vertical stroke plane with no pronation, the extended wing lies
        // along +y with its chords along x: leading edges c/4 ahead, trailing edges 3c/4 behind.
        let model = Model::pigeon();
        let wingbeat = Wingbeat::from_degrees(5.0, 40.0, 0.0, 0.0, 0.5);
        let pose = model.pose(&wingbeat, 0.25);
        assert!((pose.extension - 1.0).abs() < 1e-12);
        for (strip, s) in pose.strips.iter().zip(&model.strips) {
            assert!((strip.leading_edge_m[0] - 0.25 * s.chord_m).abs() < 1e-12);
            assert!((strip.trailing_edge_m[0] + 0.75 * s.chord_m).abs() < 1e-12);
            assert!((strip.leading_edge_m[1] - s.span_m).abs() < 1e-12);
            assert!(strip.leading_edge_m[2].abs() < 1e-12);
        }
        assert!((pose.tip_m[1] - 0.32).abs() < 1e-12);
        // At mid-upstroke with E = 0.5 the span is half.
        let up = model.pose(&wingbeat, 0.75);
        assert!((up.extension - 0.5).abs() < 1e-12);
        let tip = up.tip_m;
        let norm = |p: [f64; 3]| (p[0].powi(2) + p[1].powi(2) + p[2].powi(2)).sqrt();
        assert!((norm(tip) - 0.16).abs() < 1e-12);
        // The outline shrinks with e exactly as the strips do: it passes through every strip's
        // leading and trailing edges, and its tip station lies at e·R from the shoulder.
        for pose in [&pose, &up] {
            let n = pose.strips.len();
            let outline = &pose.outline_m;
            assert_eq!(outline.len(), 2 * (n + 2));
            for (j, strip) in pose.strips.iter().enumerate() {
                assert_eq!(outline[j + 1], strip.leading_edge_m);
                assert_eq!(outline[outline.len() - 2 - j], strip.trailing_edge_m);
            }
            let tip_chord = model.bird.planform.chord_at(1.0);
            let reach = (pose.extension * model.bird.wing_length_m).hypot(0.25 * tip_chord);
            assert!((norm(outline[n + 1]) - reach).abs() < 1e-12);
            assert!(norm(outline[0]) <= model.bird.planform.chord_at(0.0) + 1e-12);
        }
        // With circumduction the hand turns on its own.
        let circumducting = Model::new(
            Bird::pigeon(),
            Polar::default_naca6409(),
            ModelSettings {
                sigma_max_rad: 30f64.to_radians(),
                ..Default::default()
            },
        );
        let flexed = circumducting.pose(&wingbeat, 0.75);
        let last = flexed.strips.last().unwrap();
        let first = flexed.strips.first().unwrap();
        assert!(last.hand && !first.hand);
        assert!(
            last.leading_edge_m[2] > 0.0,
            "the hand supinates: leading edge up"
        );
    }
}
