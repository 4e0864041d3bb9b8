//! The bird, its air and its wing planform (docs/model.md section 3): data, with the pigeon built in.

use crate::limits::{Invalid, Limit};

/// Chord against span fraction, linear between points (docs/model.md section 3).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Planform {
    /// Span fractions `eta = y/R`, strictly increasing from 0 to 1.
    pub span_fraction: Vec<f64>,
    /// Chord at each span fraction, metres.
    pub chord_m: Vec<f64>,
}

impl Planform {
    /// The chord at span fraction `eta` (linear interpolation; `eta` is clamped to [0, 1]).
    pub fn chord_at(&self, eta: f64) -> f64 {
        let eta = eta.clamp(0.0, 1.0);
        let upper = self
            .span_fraction
            .iter()
            .position(|&x| x >= eta)
            .unwrap_or(self.span_fraction.len() - 1)
            .max(1);
        let (x0, x1) = (self.span_fraction[upper - 1], self.span_fraction[upper]);
        let (c0, c1) = (self.chord_m[upper - 1], self.chord_m[upper]);
        c0 + (c1 - c0) * (eta - x0) / (x1 - x0)
    }

    /// One wing's area, m² (exact integral of the piecewise-linear chord).
    pub fn area_m2(&self, wing_length_m: f64) -> f64 {
        self.span_fraction
            .windows(2)
            .zip(self.chord_m.windows(2))
            .map(|(x, c)| 0.5 * (c[0] + c[1]) * (x[1] - x[0]))
            .sum::<f64>()
            * wing_length_m
    }
}

/// The wing's mass per unit span, relative (scaled to the wing's mass), linear between points
/// (docs/model.md section 7): the strips' masses in place of the paper's point mass.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassDistribution {
    /// Span fractions `eta = y/R`, strictly increasing from 0 to 1.
    pub span_fraction: Vec<f64>,
    /// Mass per unit span at each span fraction, in any unit (only the shape counts); at least
    /// 0, not all 0.
    pub density: Vec<f64>,
    /// Where the wing folds, as a span fraction `a` (the elbow): the mass inboard of it (the
    /// arm) stays at its own radius `eta·R` whatever the extension, and the mass outboard
    /// (forearm and hand) folds about it, at `(a + (eta - a)·e)·R`. 0, the default, folds the
    /// whole wing about the shoulder, every strip at `eta·R·e` (the model's strips).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub fold_span_fraction: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// A wing's mass moments about the shoulder that its inertial power needs, kg·m²: each mass
/// element sits at the radius `y = alpha + beta·e` on the span axis, and these are
/// `Σ m·alpha²`, `Σ m·alpha·beta` and `Σ m·beta²` (docs/model.md section 7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoldedInertia {
    /// `Σ m·alpha²`: the part that does not move with the extension.
    pub fixed_kgm2: f64,
    /// `Σ m·alpha·beta`.
    pub cross_kgm2: f64,
    /// `Σ m·beta²`: the part that moves with the extension.
    pub folding_kgm2: f64,
}

impl MassDistribution {
    /// `∫ density·eta^k d(eta)` over the wing for `k` = 0, 1, 2: exact, since each piece of the
    /// integrand is a cubic and Simpson's rule integrates cubics exactly.
    pub fn moments(&self) -> [f64; 3] {
        self.moments_between(0.0, 1.0)
    }

    /// `∫ density·eta^k d(eta)` over `[lo, hi]` for `k` = 0, 1, 2, exact as [`Self::moments`]
    /// (a piece that the interval cuts is cut where its density is interpolated; an uncut end
    /// keeps its table value).
    pub fn moments_between(&self, lo: f64, hi: f64) -> [f64; 3] {
        let mut moments = [0.0; 3];
        for (x, d) in self.span_fraction.windows(2).zip(self.density.windows(2)) {
            let (a, b) = (x[0].max(lo), x[1].min(hi));
            if b <= a {
                continue;
            }
            let at = |t: f64, end: usize| {
                if t == x[end] {
                    d[end]
                } else {
                    d[0] + (d[1] - d[0]) * (t - x[0]) / (x[1] - x[0])
                }
            };
            let (da, db) = (at(a, 0), at(b, 1));
            let (mid_x, mid_d) = (0.5 * (a + b), 0.5 * (da + db));
            let width = b - a;
            for (k, moment) in moments.iter_mut().enumerate() {
                let f = |x: f64, d: f64| d * x.powi(k as i32);
                *moment += width / 6.0 * (f(a, da) + 4.0 * f(mid_x, mid_d) + f(b, db));
            }
        }
        moments
    }

    /// The wing's [`FoldedInertia`] for a wing of mass `wing_mass_kg` and length
    /// `wing_length_m`: inboard of the fold `alpha = eta·R`, `beta = 0`; outboard
    /// `alpha = a·R`, `beta = (eta - a)·R`.
    pub fn folded_inertia(&self, wing_mass_kg: f64, wing_length_m: f64) -> FoldedInertia {
        let a = self.fold_span_fraction;
        let scale = wing_mass_kg * wing_length_m * wing_length_m / self.moments()[0];
        let [_, _, arm_second] = self.moments_between(0.0, a);
        let [m0, m1, m2] = self.moments_between(a, 1.0);
        FoldedInertia {
            fixed_kgm2: scale * (arm_second + a * a * m0),
            cross_kgm2: scale * a * (m1 - a * m0),
            folding_kgm2: scale * (m2 - 2.0 * a * m1 + a * a * m0),
        }
    }

    /// The centre of mass and the radius of gyration about the shoulder, as fractions of the
    /// wing length.
    pub fn centre_and_gyration(&self) -> (f64, f64) {
        let [mass, first, second] = self.moments();
        (first / mass, (second / mass).sqrt())
    }

    /// At least two points; span fractions strictly increasing from 0 to 1; densities at least
    /// 0 and not all 0.
    pub fn validate(&self) -> Result<(), Invalid> {
        check_span_fractions(&self.span_fraction, "density", self.density.len())?;
        if self.density.iter().any(|&d| !(d >= 0.0 && d.is_finite())) {
            return Err(Invalid::new(
                "density",
                "every density must be finite and at least 0",
            ));
        }
        if self.moments()[0] <= 0.0 {
            return Err(Invalid::new(
                "density",
                "the wing must have some mass: a density above 0",
            ));
        }
        FOLD_SPAN_FRACTION.check("fold_span_fraction", self.fold_span_fraction)?;
        Ok(())
    }
}

/// Every physical parameter of the bird and the air (paper Table 1, docs/model.md section 3).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bird {
    /// A label for reports.
    #[serde(default = "custom_bird_name")]
    pub name: String,
    /// Body mass `m`, kg.
    pub body_mass_kg: f64,
    /// Mass of one wing `m_w`, kg.
    pub wing_mass_kg: f64,
    /// Body frontal area `S_b`, m².
    pub body_frontal_area_m2: f64,
    /// Body drag coefficient `C_Db`.
    pub body_drag_coefficient: f64,
    /// Wing length `R`, m.
    pub wing_length_m: f64,
    /// Spanwise position of the extended wing's centre of mass `r_m`, m.
    pub wing_mass_span_m: f64,
    /// Hand : wing length ratio; strips with `eta > 1 - ratio` belong to the hand.
    pub hand_wing_ratio: f64,
    /// Air density `rho`, kg/m³.
    pub air_density_kgpm3: f64,
    /// Kinematic viscosity of air `nu`, m²/s.
    pub kinematic_viscosity_m2ps: f64,
    /// Gravitational acceleration `g`, m/s².
    pub gravity_mps2: f64,
    /// The wing planform.
    pub planform: Planform,
    /// The wing's mass per unit span, in place of the point mass at `r_m` for the inertia
    /// (docs/model.md section 7); the paper's point mass when not given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wing_mass_distribution: Option<MassDistribution>,
}

fn custom_bird_name() -> String {
    "custom bird".to_string()
}

impl Bird {
    /// The pigeon, *Columba livia*, of the paper's Table 1 with the stand-in planform of
    /// docs/model.md section 3, at sea level.
    pub fn pigeon() -> Self {
        Self {
            name: "pigeon (Columba livia)".to_string(),
            body_mass_kg: 0.4,
            wing_mass_kg: 0.0258,
            body_frontal_area_m2: 0.0036,
            body_drag_coefficient: 0.25,
            wing_length_m: 0.32,
            wing_mass_span_m: 0.0969,
            hand_wing_ratio: 0.74,
            air_density_kgpm3: 1.225,
            kinematic_viscosity_m2ps: 1.46e-5,
            gravity_mps2: 9.81,
            planform: Planform {
                span_fraction: vec![0.0, 0.26, 0.5, 0.7, 0.85, 0.95, 1.0],
                chord_m: vec![0.105, 0.115, 0.110, 0.095, 0.075, 0.050, 0.0],
            },
            wing_mass_distribution: None,
        }
    }

    /// One wing's mean chord, m: its area over its length.
    pub fn mean_chord_m(&self) -> f64 {
        self.planform.area_m2(self.wing_length_m) / self.wing_length_m
    }

    /// The bird's weight `m·g`, N.
    pub fn weight_n(&self) -> f64 {
        self.body_mass_kg * self.gravity_mps2
    }

    /// Checks every parameter against its limit (the limits below, and the planform's rules).
    /// Bird files, sweep files and the command line all refuse a bird through this.
    pub fn validate(&self) -> Result<(), Invalid> {
        BODY_MASS_KG.check("body_mass_kg", self.body_mass_kg)?;
        WING_MASS_KG
            .up_to(self.body_mass_kg)
            .check("wing_mass_kg", self.wing_mass_kg)?;
        BODY_FRONTAL_AREA_M2.check("body_frontal_area_m2", self.body_frontal_area_m2)?;
        BODY_DRAG_COEFFICIENT.check("body_drag_coefficient", self.body_drag_coefficient)?;
        WING_LENGTH_M.check("wing_length_m", self.wing_length_m)?;
        WING_MASS_SPAN_M
            .up_to(self.wing_length_m)
            .check("wing_mass_span_m", self.wing_mass_span_m)?;
        HAND_WING_RATIO.check("hand_wing_ratio", self.hand_wing_ratio)?;
        AIR_DENSITY_KGPM3.check("air_density_kgpm3", self.air_density_kgpm3)?;
        KINEMATIC_VISCOSITY_M2PS
            .check("kinematic_viscosity_m2ps", self.kinematic_viscosity_m2ps)?;
        GRAVITY_MPS2.check("gravity_mps2", self.gravity_mps2)?;
        self.planform.validate().map_err(|e| e.within("planform"))?;
        if let Some(distribution) = &self.wing_mass_distribution {
            distribution
                .validate()
                .map_err(|e| e.within("wing_mass_distribution"))?;
            // The point formulation takes the aerodynamic power at r_m, and the inertia is
            // carried on r_m's rates (docs/model.md section 7).
            if self.wing_mass_span_m <= 0.0 {
                return Err(Invalid::new(
                    "wing_mass_span_m",
                    "must be above 0 with a wing_mass_distribution",
                ));
            }
        }
        Ok(())
    }

    /// The mass that, on the point at `r_m·e`, has the wing's inertial power, kg: the wing's
    /// mass with the paper's point mass; with a distribution, `m_w·R²·(∫μ·eta²/∫μ)/r_m²`, the
    /// wing's moment of inertia about the shoulder over `r_m²` (every strip moves on the span
    /// axis at `eta·R·e`, so its rates are `eta·R/r_m` times the point's). With a fold, the
    /// moment that moves with the extension over `r_m²` (the rest is
    /// [`Bird::fixed_inertia`]'s).
    pub fn inertial_mass_kg(&self, wing_mass_kg: f64) -> f64 {
        match &self.wing_mass_distribution {
            None => wing_mass_kg,
            Some(_) if let Some(inertia) = self.folding(wing_mass_kg) => {
                inertia.folding_kgm2 / (self.wing_mass_span_m * self.wing_mass_span_m)
            }
            Some(distribution) => {
                let (_, gyration) = distribution.centre_and_gyration();
                let ratio = gyration * self.wing_length_m / self.wing_mass_span_m;
                wing_mass_kg * ratio * ratio
            }
        }
    }
}

impl Bird {
    /// The inertial power's terms that a fold adds, `(Σ m·alpha², Σ m·alpha·beta / r_m)`, in
    /// kg·m² and kg·m: `None` without a fold (the inertia is then [`Bird::inertial_mass_kg`]'s
    /// alone, the paper's arithmetic).
    pub fn fixed_inertia(&self, wing_mass_kg: f64) -> Option<(f64, f64)> {
        self.folding(wing_mass_kg).map(|inertia| {
            (
                inertia.fixed_kgm2,
                inertia.cross_kgm2 / self.wing_mass_span_m,
            )
        })
    }

    /// The distribution's [`FoldedInertia`] where it folds (`fold_span_fraction` above 0).
    fn folding(&self, wing_mass_kg: f64) -> Option<FoldedInertia> {
        let distribution = self.wing_mass_distribution.as_ref()?;
        (distribution.fold_span_fraction > 0.0)
            .then(|| distribution.folded_inertia(wing_mass_kg, self.wing_length_m))
    }
}

/// Span fractions of a table: at least two, strictly increasing from 0 to 1, as many as the
/// `values` column's `count`.
fn check_span_fractions(span: &[f64], values: &str, count: usize) -> Result<(), Invalid> {
    if span.len() < 2 {
        return Err(Invalid::new("span_fraction", "needs at least 2 points"));
    }
    if count != span.len() {
        return Err(Invalid::new(
            values,
            format!(
                "has {count} values but span_fraction has {}; they must match",
                span.len()
            ),
        ));
    }
    if span[0] != 0.0 || span[span.len() - 1] != 1.0 || span.windows(2).any(|w| w[1] <= w[0]) {
        return Err(Invalid::new(
            "span_fraction",
            "must increase strictly from 0 to 1",
        ));
    }
    Ok(())
}

impl Planform {
    /// At least two points; span fractions strictly increasing from 0 to 1; chords 0 to 10 m.
    pub fn validate(&self) -> Result<(), Invalid> {
        check_span_fractions(&self.span_fraction, "chord_m", self.chord_m.len())?;
        if self.chord_m.iter().any(|&c| !CHORD_M.allows(c)) {
            return Err(Invalid::new(
                "chord_m",
                format!("every chord must be {CHORD_M}"),
            ));
        }
        Ok(())
    }
}

/// Body mass, kg.
pub const BODY_MASS_KG: Limit = Limit::positive(1e3, "kg");
/// One wing's mass, kg (at most the body mass).
pub const WING_MASS_KG: Limit = Limit::new(0.0, 1e3, "kg");
/// Body frontal area, m².
pub const BODY_FRONTAL_AREA_M2: Limit = Limit::new(0.0, f64::INFINITY, "m^2");
/// Body drag coefficient.
pub const BODY_DRAG_COEFFICIENT: Limit = Limit::new(0.0, 10.0, "");
/// Wing length, m.
pub const WING_LENGTH_M: Limit = Limit::positive(10.0, "m");
/// Span position of the wing's centre of mass, m (at most the wing length).
pub const WING_MASS_SPAN_M: Limit = Limit::new(0.0, 10.0, "m");
/// Hand : wing length ratio.
pub const HAND_WING_RATIO: Limit = Limit::new(0.0, 1.0, "");
/// Where the wing's mass distribution folds, a span fraction (0: about the shoulder; 1: not
/// at all).
pub const FOLD_SPAN_FRACTION: Limit = Limit::new(0.0, 1.0, "");
/// Air density, kg/m³.
pub const AIR_DENSITY_KGPM3: Limit = Limit::positive(100.0, "kg/m^3");
/// Kinematic viscosity of air, m²/s.
pub const KINEMATIC_VISCOSITY_M2PS: Limit = Limit::positive(1.0, "m^2/s");
/// Gravitational acceleration, m/s².
pub const GRAVITY_MPS2: Limit = Limit::positive(100.0, "m/s^2");
/// Each planform chord, m.
pub const CHORD_M: Limit = Limit::new(0.0, 10.0, "m");

/// One number of a bird: its key (as in a bird file), its limit, and how to set it.
pub struct BirdNumber {
    /// The key (`body_mass_kg`).
    pub key: &'static str,
    /// Its allowed values.
    pub limit: Limit,
    /// Sets it.
    pub set: fn(&mut Bird, f64),
}

macro_rules! bird_number {
    ($field:ident, $limit:expr) => {
        BirdNumber {
            key: stringify!($field),
            limit: $limit,
            set: |b, x| b.$field = x,
        }
    };
}

/// Every number of a bird (not its name or planform): what a sweep's grid may vary as
/// `bird.<key>`.
pub static BIRD_NUMBERS: &[BirdNumber] = &[
    bird_number!(body_mass_kg, BODY_MASS_KG),
    bird_number!(wing_mass_kg, WING_MASS_KG),
    bird_number!(body_frontal_area_m2, BODY_FRONTAL_AREA_M2),
    bird_number!(body_drag_coefficient, BODY_DRAG_COEFFICIENT),
    bird_number!(wing_length_m, WING_LENGTH_M),
    bird_number!(wing_mass_span_m, WING_MASS_SPAN_M),
    bird_number!(hand_wing_ratio, HAND_WING_RATIO),
    bird_number!(air_density_kgpm3, AIR_DENSITY_KGPM3),
    bird_number!(kinematic_viscosity_m2ps, KINEMATIC_VISCOSITY_M2PS),
    bird_number!(gravity_mps2, GRAVITY_MPS2),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pigeon_wing_area_matches_model_md() {
        let pigeon = Bird::pigeon();
        // docs/model.md: one wing about 0.0308 m^2.
        let area = pigeon.planform.area_m2(pigeon.wing_length_m);
        assert!((area - 0.0308).abs() < 0.0005, "{area}");
        assert!((pigeon.planform.chord_at(0.13) - 0.110).abs() < 1e-12);
    }

    #[test]
    fn validation_names_the_key_and_the_limit() {
        assert_eq!(Bird::pigeon().validate(), Ok(()));
        let mut bird = Bird::pigeon();
        bird.wing_length_m = -1.0;
        let err = bird.validate().unwrap_err();
        assert_eq!(err.key, "wing_length_m");
        assert!(
            err.message.contains("greater than 0 and at most 10 m"),
            "{err}"
        );
        let mut bird = Bird::pigeon();
        bird.wing_mass_kg = 0.5;
        assert!(bird.validate().unwrap_err().message.contains("0 to 0.4 kg"));
        let mut bird = Bird::pigeon();
        bird.planform.chord_m.pop();
        assert_eq!(bird.validate().unwrap_err().key, "planform.chord_m");
    }
}
