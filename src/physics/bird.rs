//! The bird, its air and its wing planform (MODEL.md section 3): data, with the pigeon built in.

use crate::input::{InputError, POSITIVE, TomlFields};

/// Chord against span fraction, linear between points (MODEL.md section 3).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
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

/// Every physical parameter of the bird and the air (paper Table 1, MODEL.md section 3).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Bird {
    /// A label for reports.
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
}

/// The keys of a bird file, in the order they are documented.
const BIRD_KEYS: [&str; 12] = [
    "name",
    "body_mass_kg",
    "wing_mass_kg",
    "body_frontal_area_m2",
    "body_drag_coefficient",
    "wing_length_m",
    "wing_mass_span_m",
    "hand_wing_ratio",
    "air_density_kgpm3",
    "kinematic_viscosity_m2ps",
    "gravity_mps2",
    "planform",
];

impl Bird {
    /// The pigeon, *Columba livia*, of the paper's Table 1 with the stand-in planform of
    /// MODEL.md section 3, at sea level.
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
        }
    }

    /// The bird's weight `m·g`, N.
    pub fn weight_n(&self) -> f64 {
        self.body_mass_kg * self.gravity_mps2
    }

    /// The same bird written as a TOML bird file (the format `from_toml_str` reads).
    pub fn to_toml_string(&self) -> String {
        let list = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        format!(
            "name = \"{}\"\nbody_mass_kg = {}\nwing_mass_kg = {}\nbody_frontal_area_m2 = {}\n\
             body_drag_coefficient = {}\nwing_length_m = {}\nwing_mass_span_m = {}\n\
             hand_wing_ratio = {}\nair_density_kgpm3 = {}\nkinematic_viscosity_m2ps = {}\n\
             gravity_mps2 = {}\n\n[planform]\nspan_fraction = [{}]\nchord_m = [{}]\n",
            self.name,
            self.body_mass_kg,
            self.wing_mass_kg,
            self.body_frontal_area_m2,
            self.body_drag_coefficient,
            self.wing_length_m,
            self.wing_mass_span_m,
            self.hand_wing_ratio,
            self.air_density_kgpm3,
            self.kinematic_viscosity_m2ps,
            self.gravity_mps2,
            list(&self.planform.span_fraction),
            list(&self.planform.chord_m)
        )
    }

    /// Reads a bird from the text of a TOML file named `source` (for messages). Every key of
    /// the pigeon is required except `name`; unknown keys and out-of-range values are refused.
    pub fn from_toml_str(text: &str, source: &str) -> Result<Self, InputError> {
        let table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| InputError::new(source, "", e.to_string().trim()))?;
        let mut fields = TomlFields::new(source, text, "", &table);
        let inf = f64::INFINITY;
        let name = fields
            .optional_string("name")?
            .unwrap_or("custom bird")
            .to_string();
        let body_mass_kg = fields.number("body_mass_kg", POSITIVE..=1e3, "kg")?;
        let wing_mass_kg = fields.number("wing_mass_kg", 0.0..=body_mass_kg, "kg")?;
        let body_frontal_area_m2 = fields.number("body_frontal_area_m2", 0.0..=inf, "m^2")?;
        let body_drag_coefficient = fields.number("body_drag_coefficient", 0.0..=10.0, "")?;
        let wing_length_m = fields.number("wing_length_m", POSITIVE..=10.0, "m")?;
        let wing_mass_span_m = fields.number("wing_mass_span_m", 0.0..=wing_length_m, "m")?;
        let hand_wing_ratio = fields.number("hand_wing_ratio", 0.0..=1.0, "")?;
        let air_density_kgpm3 = fields.number("air_density_kgpm3", POSITIVE..=100.0, "kg/m^3")?;
        let kinematic_viscosity_m2ps =
            fields.number("kinematic_viscosity_m2ps", POSITIVE..=1.0, "m^2/s")?;
        let gravity_mps2 = fields.number("gravity_mps2", POSITIVE..=100.0, "m/s^2")?;
        let planform_table = fields.optional_table("planform")?.ok_or_else(|| {
            fields
                .error(
                    "planform",
                    "missing; expected a [planform] table with span_fraction and chord_m",
                )
                .at_line(None)
        })?;
        fields.finish(&BIRD_KEYS)?;

        let mut planform_fields = TomlFields::new(source, text, "planform", planform_table);
        let span_fraction = planform_fields.number_list("span_fraction")?;
        let chord_m = planform_fields.number_list("chord_m")?;
        let planform_error = |key: &str, message: &str| {
            TomlFields::new(source, text, "planform", planform_table).error(key, message)
        };
        if span_fraction.len() < 2 {
            return Err(planform_error("span_fraction", "needs at least 2 points"));
        }
        if chord_m.len() != span_fraction.len() {
            return Err(planform_error(
                "chord_m",
                &format!(
                    "has {} values but span_fraction has {}; they must match",
                    chord_m.len(),
                    span_fraction.len()
                ),
            ));
        }
        if span_fraction[0] != 0.0
            || *span_fraction.last().unwrap() != 1.0
            || span_fraction.windows(2).any(|w| w[1] <= w[0])
        {
            return Err(planform_error(
                "span_fraction",
                "must increase strictly from 0 to 1",
            ));
        }
        if chord_m.iter().any(|&c| !(0.0..=10.0).contains(&c)) {
            return Err(planform_error("chord_m", "every chord must be 0 to 10 m"));
        }
        planform_fields.finish(&["span_fraction", "chord_m"])?;
        Ok(Self {
            name,
            body_mass_kg,
            wing_mass_kg,
            body_frontal_area_m2,
            body_drag_coefficient,
            wing_length_m,
            wing_mass_span_m,
            hand_wing_ratio,
            air_density_kgpm3,
            kinematic_viscosity_m2ps,
            gravity_mps2,
            planform: Planform {
                span_fraction,
                chord_m,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pigeon_wing_area_matches_model_md() {
        let pigeon = Bird::pigeon();
        // MODEL.md: one wing about 0.0308 m^2.
        let area = pigeon.planform.area_m2(pigeon.wing_length_m);
        assert!((area - 0.0308).abs() < 0.0005, "{area}");
        assert!((pigeon.planform.chord_at(0.13) - 0.110).abs() < 1e-12);
    }

    #[test]
    fn bird_file_round_trips_and_errors_name_the_key() {
        let pigeon = Bird::pigeon();
        let text = pigeon.to_toml_string();
        assert_eq!(Bird::from_toml_str(&text, "p.toml").unwrap(), pigeon);

        let bad = text.replace("wing_length_m = 0.32", "wing_length_m = -1");
        let err = Bird::from_toml_str(&bad, "p.toml").unwrap_err();
        assert_eq!(err.key, "wing_length_m");
        assert!(err.to_string().contains("p.toml:6"), "{err}");

        let missing = text.replace("gravity_mps2 = 9.81\n", "");
        let err = Bird::from_toml_str(&missing, "p.toml").unwrap_err();
        assert!(err.to_string().contains("`gravity_mps2`: missing"), "{err}");

        let unknown = format!("colour = 1\n{text}");
        let err = Bird::from_toml_str(&unknown, "p.toml").unwrap_err();
        assert!(err.to_string().contains("unknown key"), "{err}");
    }
}
