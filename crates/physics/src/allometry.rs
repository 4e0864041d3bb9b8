//! A bird from its body mass, wingspan and wing area by published allometry: the inputs the paper
//! took from allometric equations for the pigeon (wing mass, the wing's centre of mass, the
//! wingbeat frequency that sets the frequency bounds), and the body frontal area, each from the
//! equation named beside it in [`EQUATIONS`].
//!
//! Conventions, chosen to match the model (docs/model.md section 3), where the wings hinge at the body's
//! centre line: the wing length is half the span, and one wing's area is half the measured area
//! of both wings (which, measured as Pennycuick 2008 describes, includes the root area between
//! them). With the pigeon's span 0.64 m and area 0.0616 m² this returns docs/model.md's pigeon.

use crate::bird::{BODY_DRAG_COEFFICIENT, BODY_MASS_KG, Bird, Planform};
use crate::limits::{Invalid, Limit};

/// Which body frontal area equation applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyPlan {
    /// Passerines (Hedenström & Rosén 2003).
    Passerine,
    /// All other birds (Pennycuick, Obrecht & Fuller 1988: waterfowl and raptors).
    NonPasserine,
}

/// What the allometry starts from: measured numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurements {
    /// A label for reports.
    pub name: String,
    /// Body mass, kg.
    pub body_mass_kg: f64,
    /// Wingspan, tip to tip, m.
    pub span_m: f64,
    /// Area of both wings including the root area between them, m².
    pub wing_area_m2: f64,
    /// Body drag coefficient (not allometric: measured, or the paper's intermediate 0.25).
    pub body_drag_coefficient: f64,
    /// Which frontal area equation applies.
    pub body_plan: BodyPlan,
}

/// Wingspan, m.
pub const SPAN_M: Limit = Limit::positive(20.0, "m");
/// Area of both wings, m².
pub const WING_AREA_M2: Limit = Limit::positive(100.0, "m^2");
/// The body drag coefficient the paper chose for the pigeon: between the traditional default 0.4
/// (Pennycuick 1989) and the recent range 0.09–0.38 (paper section 2, Table 1).
pub const DEFAULT_BODY_DRAG_COEFFICIENT: f64 = 0.25;

/// One published equation, for the comments of a generated bird file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equation {
    /// What it gives.
    pub quantity: &'static str,
    /// The equation, SI units (kg, m, m², Hz).
    pub formula: &'static str,
    /// Where it is published.
    pub source: &'static str,
    /// The body plan it is for (`None`: every bird).
    pub plan: Option<BodyPlan>,
    /// The bird file key it gives and the note written beside that key (`None`: it gives no
    /// key of its own).
    pub key_note: Option<(&'static str, &'static str)>,
}

const VAN_DEN_BERG_RAYNER: &str = "van den Berg & Rayner (1995) J. Exp. Biol. 198, 1655-1664, Table 3 (reduced major axis over 29 bird species)";

/// The equations used, in the order of the bird file's keys.
pub const EQUATIONS: [Equation; 5] = [
    Equation {
        quantity: "wing_mass_kg (one wing)",
        formula: "m_w = 0.0706 m^1.098",
        source: VAN_DEN_BERG_RAYNER,
        plan: None,
        key_note: Some((
            "wing_mass_kg",
            "one wing; allometric (van den Berg & Rayner 1995)",
        )),
    },
    Equation {
        quantity: "wing_mass_span_m",
        formula: "r = 0.339 R^1.099 (the radius of gyration: the point mass there has the wing's moment of inertia; the paper's pigeon value 0.0969 m is this at R = 0.32 m)",
        source: VAN_DEN_BERG_RAYNER,
        plan: None,
        key_note: Some((
            "wing_mass_span_m",
            "allometric radius of gyration (van den Berg & Rayner 1995)",
        )),
    },
    Equation {
        quantity: "body_frontal_area_m2 (non-passerines)",
        formula: "S_b = 0.00813 m^0.666",
        source: "Pennycuick, Obrecht & Fuller (1988) J. Exp. Biol. 135, 253-264",
        plan: Some(BodyPlan::NonPasserine),
        key_note: Some((
            "body_frontal_area_m2",
            "allometric (Pennycuick, Obrecht & Fuller 1988)",
        )),
    },
    Equation {
        quantity: "body_frontal_area_m2 (passerines)",
        formula: "S_b = 0.0129 m^0.614",
        source: "Hedenström & Rosén (2003) J. Avian Biol. 34, 159-162",
        plan: Some(BodyPlan::Passerine),
        key_note: Some((
            "body_frontal_area_m2",
            "allometric, passerines (Hedenström & Rosén 2003)",
        )),
    },
    Equation {
        quantity: "wingbeat frequency (sets the frequency bounds 0.5 f to 1.5 f)",
        formula: "f = 1.807 R^-1.055 (6.0 Hz for the pigeon, the paper's allometric 6 Hz)",
        source: VAN_DEN_BERG_RAYNER,
        plan: None,
        key_note: None,
    },
];

/// The equations that apply to a bird of this body plan (one of the two frontal area equations).
pub fn equations(plan: BodyPlan) -> impl Iterator<Item = &'static Equation> {
    EQUATIONS
        .iter()
        .filter(move |e| e.plan.is_none_or(|p| p == plan))
}

/// One wing's mass, kg, from the body mass (van den Berg & Rayner 1995).
pub fn wing_mass_kg(body_mass_kg: f64) -> f64 {
    0.0706 * body_mass_kg.powf(1.098)
}

/// The wing's radius of gyration about the shoulder, m, from the wing length (van den Berg &
/// Rayner 1995); the model's point wing mass sits here.
pub fn wing_mass_span_m(wing_length_m: f64) -> f64 {
    0.339 * wing_length_m.powf(1.099)
}

/// Body frontal area, m², from the body mass.
pub fn body_frontal_area_m2(body_mass_kg: f64, plan: BodyPlan) -> f64 {
    match plan {
        BodyPlan::NonPasserine => 0.00813 * body_mass_kg.powf(0.666),
        BodyPlan::Passerine => 0.0129 * body_mass_kg.powf(0.614),
    }
}

/// The allometric wingbeat frequency, Hz, from the wing length (van den Berg & Rayner 1995).
pub fn wingbeat_frequency_hz(wing_length_m: f64) -> f64 {
    1.807 * wing_length_m.powf(-1.055)
}

impl Measurements {
    /// Checks each measurement against its limit, naming the input that is out of range.
    pub fn validate(&self) -> Result<(), Invalid> {
        BODY_MASS_KG.check("mass", self.body_mass_kg)?;
        SPAN_M.check("span", self.span_m)?;
        WING_AREA_M2.check("area", self.wing_area_m2)?;
        BODY_DRAG_COEFFICIENT.check("body_drag", self.body_drag_coefficient)
    }

    /// The bird: wing length half the span, the pigeon's planform shape (docs/model.md section 3)
    /// with its chords scaled to the measured area, the allometric wing mass, its centre and the
    /// body frontal area, the pigeon's hand : wing ratio and sea-level air.
    pub fn bird(&self) -> Result<Bird, Invalid> {
        self.validate()?;
        let pigeon = Bird::pigeon();
        let wing_length_m = self.span_m / 2.0;
        // Area of the pigeon's shape at this wing length, before scaling its chords.
        let shape_area = pigeon.planform.area_m2(wing_length_m);
        let chord_scale = self.wing_area_m2 / 2.0 / shape_area;
        let planform = Planform {
            span_fraction: pigeon.planform.span_fraction.clone(),
            chord_m: pigeon
                .planform
                .chord_m
                .iter()
                .map(|c| round_sig(c * chord_scale))
                .collect(),
        };
        let bird = Bird {
            name: self.name.clone(),
            body_mass_kg: self.body_mass_kg,
            wing_mass_kg: round_sig(wing_mass_kg(self.body_mass_kg)),
            body_frontal_area_m2: round_sig(body_frontal_area_m2(
                self.body_mass_kg,
                self.body_plan,
            )),
            body_drag_coefficient: self.body_drag_coefficient,
            wing_length_m,
            wing_mass_span_m: round_sig(wing_mass_span_m(wing_length_m)),
            planform,
            ..pigeon
        };
        bird.validate()?;
        Ok(bird)
    }
}

/// Four significant figures: an equation's output carries no more, and the file stays readable.
fn round_sig(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(3 - x.abs().log10().floor() as i32);
    (x * scale).round() / scale
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pigeon_measured() -> Measurements {
        // docs/model.md's pigeon: span 2R = 0.64 m, both wings 2 x 0.0308 m^2.
        let pigeon = Bird::pigeon();
        Measurements {
            name: "pigeon".into(),
            body_mass_kg: 0.4,
            span_m: 2.0 * pigeon.wing_length_m,
            wing_area_m2: 2.0 * pigeon.planform.area_m2(pigeon.wing_length_m),
            body_drag_coefficient: DEFAULT_BODY_DRAG_COEFFICIENT,
            body_plan: BodyPlan::NonPasserine,
        }
    }

    #[test]
    fn the_paper_took_its_pigeon_wing_numbers_from_these_equations() {
        // Table 1 of the paper: m_w = 0.0258 kg, r_m = 0.0969 m; its frequency bounds are
        // 0.5 and 1.5 x 6 Hz.
        assert!(
            (wing_mass_kg(0.4) - 0.0258).abs() < 5e-5,
            "{}",
            wing_mass_kg(0.4)
        );
        assert!((wing_mass_span_m(0.32) - 0.0969).abs() < 5e-5);
        assert!((wingbeat_frequency_hz(0.32) - 6.0).abs() < 0.02);
    }

    #[test]
    fn the_pigeon_comes_back_from_its_span_area_and_mass() {
        let bird = pigeon_measured().bird().unwrap();
        let pigeon = Bird::pigeon();
        assert_eq!(bird.wing_length_m, pigeon.wing_length_m);
        // The equations' scatter: van den Berg & Rayner's 95% ranges of the exponents (1.025 to
        // 1.176 for the wing mass, 1.048 to 1.152 for the radius) span +-7% and +-6% here.
        let rel = |a: f64, b: f64| (a / b - 1.0).abs();
        assert!(rel(bird.wing_mass_kg, pigeon.wing_mass_kg) < 0.07);
        assert!(rel(bird.wing_mass_span_m, pigeon.wing_mass_span_m) < 0.06);
        // The frontal area equation gives 0.0044 m^2 against the paper's measured 0.0036: within
        // 25%, where the two published equations differ by 67% at this mass.
        assert!(rel(bird.body_frontal_area_m2, pigeon.body_frontal_area_m2) < 0.25);
        let passerine = body_frontal_area_m2(0.4, BodyPlan::Passerine);
        let other = body_frontal_area_m2(0.4, BodyPlan::NonPasserine);
        assert!((passerine / other - 1.67).abs() < 0.01);
        for (c, p) in bird.planform.chord_m.iter().zip(&pigeon.planform.chord_m) {
            assert!((c - p).abs() < 1e-4, "{c} against {p}");
        }
        assert_eq!(bird.hand_wing_ratio, pigeon.hand_wing_ratio);
    }

    #[test]
    fn the_measured_area_is_kept_and_bad_measurements_are_named() {
        let mut kestrel = pigeon_measured();
        kestrel.body_mass_kg = 0.2;
        kestrel.span_m = 0.7;
        kestrel.wing_area_m2 = 0.06;
        let bird = kestrel.bird().unwrap();
        let area = 2.0 * bird.planform.area_m2(bird.wing_length_m);
        assert!((area / 0.06 - 1.0).abs() < 1e-3, "{area}");
        kestrel.span_m = -0.7;
        let err = kestrel.bird().unwrap_err();
        assert_eq!(err.key, "span");
        assert!(
            err.message.contains("greater than 0 and at most 20 m"),
            "{err}"
        );
        kestrel.span_m = 0.7;
        kestrel.body_mass_kg = 2e3;
        assert_eq!(kestrel.bird().unwrap_err().key, "mass");
    }
}
