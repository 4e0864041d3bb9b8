//! The model's settings: how power and the induced velocity are formed, the numerics, and the
//! sensitivity factors (docs/model.md sections 5, 7, 9 and 10), with their limits.

use crate::limits::{Invalid, Limit};
use crate::polar::{HighAngleOverride, Polar};

/// How the actuation power is formed from the forces (docs/model.md section 7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PowerMode {
    /// The paper's: actuation force on the wing's point mass times its velocity.
    Point,
    /// Aerodynamic work at each strip's own velocity plus the point mass's inertial power.
    Distributed,
}

impl PowerMode {
    /// Every mode.
    pub const ALL: [Self; 2] = [Self::Point, Self::Distributed];
    /// Their names, as a flag's or key's value name (tested against their serde names).
    pub const CHOICES: &'static str = "point|distributed";
}

/// Which force the actuator disc carries (docs/model.md section 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InducedMode {
    /// The force the flight condition requires (one scalar solve; the default).
    Required,
    /// The wings' own mean force, by fixed-point iteration (the paper's procedure).
    Iterated,
}

impl InducedMode {
    /// Every mode.
    pub const ALL: [Self; 2] = [Self::Required, Self::Iterated];
    /// Their names, as a flag's or key's value name (tested against their serde names).
    pub const CHOICES: &'static str = "required|iterated";
}

/// What the wake charges (docs/model.md section 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WakeMode {
    /// The paper's: one actuator disc carrying the mean force, its induced power only.
    Mean,
    /// Also the induced power of the force's change over the beat: a momentum disc at each
    /// instant, less the mean disc's.
    TimeResolved,
    /// In forward flight, each instant's induced velocity from a lifting line through the
    /// wings' projected span, in every strip's angle of attack; the swept disc in hover.
    LiftingLine,
    /// In forward flight, the mean induced velocity of Klein Heerenbrink et al.'s periodic wake
    /// (the steady wing's through the full span, times their fitted factor of the reduced
    /// frequency, the stroke plane's tilt and the thrust ratio), in every strip's angle of
    /// attack; the swept disc in hover.
    Periodic,
}

impl WakeMode {
    /// Every mode.
    pub const ALL: [Self; 4] = [
        Self::Mean,
        Self::TimeResolved,
        Self::LiftingLine,
        Self::Periodic,
    ];
    /// Their names, as a flag's or key's value name (tested against their serde names).
    pub const CHOICES: &'static str = "mean|time-resolved|lifting-line|periodic";

    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Mean => "mean",
            Self::TimeResolved => "time-resolved",
            Self::LiftingLine => "lifting-line",
            Self::Periodic => "periodic",
        }
    }
}

impl std::str::FromStr for WakeMode {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        mode_named(text, &Self::ALL, Self::name)
    }
}

fn is_mean_wake(wake: &WakeMode) -> bool {
    *wake == WakeMode::Mean
}

fn mean_wake() -> WakeMode {
    WakeMode::Mean
}

impl PowerMode {
    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Point => "point",
            Self::Distributed => "distributed",
        }
    }
}

impl InducedMode {
    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Required => "required",
            Self::Iterated => "iterated",
        }
    }
}

/// Reads a mode by its name, refusing any other with the names allowed.
fn mode_named<T: Copy>(text: &str, modes: &[T], name: fn(T) -> &'static str) -> Result<T, String> {
    modes
        .iter()
        .copied()
        .find(|&m| name(m) == text)
        .ok_or_else(|| {
            let names: Vec<String> = modes.iter().map(|&m| format!("\"{}\"", name(m))).collect();
            format!("`{text}`; allowed {}", names.join(" or "))
        })
}

impl std::str::FromStr for PowerMode {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        mode_named(text, &[Self::Point, Self::Distributed], Self::name)
    }
}

impl std::str::FromStr for InducedMode {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        mode_named(text, &[Self::Required, Self::Iterated], Self::name)
    }
}

/// Numerical and modelling options of a [`Model`](super::Model).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ModelSettings {
    /// Time points per wingbeat `N` (default 400).
    pub time_steps: usize,
    /// Blade-element strips per wing `J` (default 32).
    pub strips: usize,
    /// How power is computed (default: the paper's point-mass power).
    pub power: PowerMode,
    /// How the induced velocity is found (default: from the required force).
    pub induced: InducedMode,
    /// What the wake charges (default: the paper's mean disc).
    #[serde(default = "mean_wake", skip_serializing_if = "is_mean_wake")]
    pub wake: WakeMode,
    /// Cost of negative work relative to positive, `k_neg` in [0, 1] (default 1: no storage).
    pub negative_work_factor: f64,
    /// Share of the negative work stored elastically and returned as positive work, `eta` in
    /// [0, 1] (default 0, the paper's; docs/model.md section 7).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub elastic_storage: f64,
    /// Share of the net work `W+ - W-` stored elastically, `s` in [0, 1], as Tobalske &
    /// Biewener (2008) measure it, up to the negative work there is to store (default 0;
    /// docs/model.md section 7). At most one of it and `elastic_storage` is above 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub elastic_storage_net: f64,
    /// Wing mass override, kg (`Some(0.0)` is the paper's massless case).
    #[serde(rename = "wing_mass_kg")]
    pub wing_mass_override_kg: Option<f64>,
    /// Hand-wing circumduction at full flexion, `sigma_max`, radians (default 0).
    pub sigma_max_rad: f64,
    /// `polar.lift_scale`: multiplies the tabulated lift coefficients (docs/model.md section 10).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub lift_scale: f64,
    /// `polar.drag_scale`: multiplies the tabulated drag coefficients.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub drag_scale: f64,
    /// `planform.chord_scale`: multiplies every chord (the wing length is unchanged).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub chord_scale: f64,
    /// `model.disc_area_scale`: multiplies the actuator-disc area.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub disc_area_scale: f64,
    /// The high-angle model's parameters given over the polar's own (docs/model.md section 4).
    #[serde(default, skip_serializing_if = "HighAngleOverride::is_empty")]
    pub high_angle: HighAngleOverride,
}

// The scale factors are left out of stored JSON at 1 (and elastic storage at 0), so that a definition without them keeps
// its hash (and a database expanded before they existed still matches its sweep file).
fn one() -> f64 {
    1.0
}

fn is_one(x: &f64) -> bool {
    *x == 1.0
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// Time points per wingbeat `N`.
pub const TIME_STEPS: Limit = Limit::whole(4.0, 100_000.0);
/// Strips per wing `J`.
pub const STRIPS: Limit = Limit::whole(1.0, 10_000.0);
/// Cost of negative work relative to positive, `k_neg`.
pub const NEGATIVE_WORK_FACTOR: Limit = Limit::new(0.0, 1.0, "");
/// Share of the negative work stored elastically, `eta`.
pub const ELASTIC_STORAGE: Limit = Limit::new(0.0, 1.0, "");
/// The wing-mass override, kg.
pub const WING_MASS_OVERRIDE_KG: Limit = Limit::new(0.0, 100.0, "kg");
/// Hand-wing circumduction at full flexion `sigma_max`, degrees.
pub const SIGMA_MAX_DEG: Limit = Limit::new(-90.0, 90.0, "deg");
/// Each of the sensitivity scale factors (docs/model.md section 10).
pub const SCALE: Limit = Limit::new(0.1, 10.0, "");

impl ModelSettings {
    /// The discretisation `(N, J)`: time points per beat and strips per wing.
    pub fn discretisation(&self) -> (usize, usize) {
        (self.time_steps, self.strips)
    }

    /// The same settings at another discretisation `(N, J)`.
    pub fn with_discretisation(mut self, (time_steps, strips): (usize, usize)) -> Self {
        self.time_steps = time_steps;
        self.strips = strips;
        self
    }

    /// Checks every setting against its limit (keys as in a sweep file's `[model]` table).
    pub fn validate(&self) -> Result<(), Invalid> {
        TIME_STEPS.check("time_steps", self.time_steps as f64)?;
        STRIPS.check("strips", self.strips as f64)?;
        NEGATIVE_WORK_FACTOR.check("negative_work_factor", self.negative_work_factor)?;
        ELASTIC_STORAGE.check("elastic_storage", self.elastic_storage)?;
        ELASTIC_STORAGE.check("elastic_storage_net", self.elastic_storage_net)?;
        if self.elastic_storage > 0.0 && self.elastic_storage_net > 0.0 {
            return Err(Invalid::new(
                "elastic_storage_net",
                "give elastic_storage (a share of the negative work) or elastic_storage_net (of the net work), not both",
            ));
        }
        if let Some(mass) = self.wing_mass_override_kg {
            WING_MASS_OVERRIDE_KG.check("wing_mass_kg", mass)?;
        }
        // Degrees at the edge: the setting is read in degrees, so it is checked in degrees
        // (rounded to 1e-9 so that 90 deg is not refused after its trip through radians).
        let sigma_deg = (self.sigma_max_rad.to_degrees() * 1e9).round() / 1e9;
        SIGMA_MAX_DEG.check("sigma_max_deg", sigma_deg)?;
        SCALE.check("lift_scale", self.lift_scale)?;
        SCALE.check("drag_scale", self.drag_scale)?;
        SCALE.check("chord_scale", self.chord_scale)?;
        SCALE.check("disc_area_scale", self.disc_area_scale)?;
        self.high_angle.validate("high_angle_")
    }

    /// Checks the settings that meet the polar's own: the high-angle parameters given over the
    /// polar's must leave its drag nowhere negative (keys as in a sweep's `[model]`).
    pub fn check_polar(&self, polar: &Polar) -> Result<(), Invalid> {
        polar.with_high_angle(&self.high_angle).map(|_| ())
    }
}

impl Default for ModelSettings {
    fn default() -> Self {
        Self {
            time_steps: 400,
            strips: 32,
            power: PowerMode::Point,
            induced: InducedMode::Required,
            wake: WakeMode::Mean,
            negative_work_factor: 1.0,
            elastic_storage: 0.0,
            elastic_storage_net: 0.0,
            wing_mass_override_kg: None,
            sigma_max_rad: 0.0,
            lift_scale: 1.0,
            drag_scale: 1.0,
            chord_scale: 1.0,
            disc_area_scale: 1.0,
            high_angle: HighAngleOverride::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names<T: serde::Serialize>(all: &[T]) -> String {
        all.iter()
            .map(|m| {
                serde_json::to_value(m)
                    .unwrap()
                    .as_str()
                    .unwrap()
                    .to_string()
            })
            .collect::<Vec<_>>()
            .join("|")
    }

    #[test]
    fn each_modes_choices_are_its_names() {
        assert_eq!(names(&PowerMode::ALL), PowerMode::CHOICES);
        assert_eq!(names(&InducedMode::ALL), InducedMode::CHOICES);
        assert_eq!(names(&WakeMode::ALL), WakeMode::CHOICES);
    }
}
