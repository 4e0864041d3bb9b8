//! The parameters a sweep's grid may vary besides speed and climb: every numeric input of the
//! bird, the model's options, the sensitivity scale factors (docs/model.md section 10) and the
//! problem's bounds. One list, so that the sweep file, its messages and the database agree.

use crate::optimise::{ProblemSpec, Variable};
use crate::physics::bird::{
    AIR_DENSITY_KGPM3, BODY_DRAG_COEFFICIENT, BODY_FRONTAL_AREA_M2, BODY_MASS_KG, GRAVITY_MPS2,
    HAND_WING_RATIO, KINEMATIC_VISCOSITY_M2PS, WING_LENGTH_M, WING_MASS_KG, WING_MASS_SPAN_M,
};
use crate::physics::limits::{Invalid, Limit};
use crate::physics::model::{NEGATIVE_WORK_FACTOR, SCALE, SIGMA_MAX_DEG, WING_MASS_OVERRIDE_KG};
use crate::physics::{Bird, ModelSettings};

/// What one condition's model and problem are made of.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// The bird.
    pub bird: Bird,
    /// The model settings.
    pub model: ModelSettings,
    /// Bounds, fixed values and start levels.
    pub problem: ProblemSpec,
}

/// A parameter: its name in sweep files and the database, its limit, and where it goes.
pub struct Parameter {
    /// The name (`bird.body_drag_coefficient`).
    pub name: &'static str,
    /// Its allowed values (the same limit the bird file or `[model]` table checks).
    pub limit: Limit,
    set: fn(&mut Variant, f64),
}

impl Parameter {
    /// Sets the parameter in `variant`.
    pub fn apply(&self, variant: &mut Variant, value: f64) {
        (self.set)(variant, value)
    }
}

macro_rules! bird_parameter {
    ($field:ident, $limit:expr) => {
        Parameter {
            name: concat!("bird.", stringify!($field)),
            limit: $limit,
            set: |v, x| v.bird.$field = x,
        }
    };
}

macro_rules! model_parameter {
    ($name:literal, $field:ident) => {
        Parameter {
            name: $name,
            limit: SCALE,
            set: |v, x| v.model.$field = x,
        }
    };
}

macro_rules! bound_parameter {
    ($name:literal, $variable:expr, $side:ident) => {
        Parameter {
            name: $name,
            limit: $variable.physical_limit(),
            set: |v, x| v.problem.$side[$variable.index()] = x,
        }
    };
}

/// Every parameter a grid may vary.
pub static PARAMETERS: &[Parameter] = &[
    bird_parameter!(body_mass_kg, BODY_MASS_KG),
    bird_parameter!(wing_mass_kg, WING_MASS_KG),
    bird_parameter!(body_frontal_area_m2, BODY_FRONTAL_AREA_M2),
    bird_parameter!(body_drag_coefficient, BODY_DRAG_COEFFICIENT),
    bird_parameter!(wing_length_m, WING_LENGTH_M),
    bird_parameter!(wing_mass_span_m, WING_MASS_SPAN_M),
    bird_parameter!(hand_wing_ratio, HAND_WING_RATIO),
    bird_parameter!(air_density_kgpm3, AIR_DENSITY_KGPM3),
    bird_parameter!(kinematic_viscosity_m2ps, KINEMATIC_VISCOSITY_M2PS),
    bird_parameter!(gravity_mps2, GRAVITY_MPS2),
    model_parameter!("polar.lift_scale", lift_scale),
    model_parameter!("polar.drag_scale", drag_scale),
    model_parameter!("planform.chord_scale", chord_scale),
    model_parameter!("model.disc_area_scale", disc_area_scale),
    Parameter {
        name: "model.negative_work_factor",
        limit: NEGATIVE_WORK_FACTOR,
        set: |v, x| v.model.negative_work_factor = x,
    },
    Parameter {
        name: "model.wing_mass_kg",
        limit: WING_MASS_OVERRIDE_KG,
        set: |v, x| v.model.wing_mass_override_kg = Some(x),
    },
    Parameter {
        name: "model.sigma_max_deg",
        limit: SIGMA_MAX_DEG,
        set: |v, x| v.model.sigma_max_rad = x.to_radians(),
    },
    bound_parameter!("problem.frequency_hz.lower", Variable::Frequency, lower),
    bound_parameter!("problem.frequency_hz.upper", Variable::Frequency, upper),
    bound_parameter!(
        "problem.elevation_amplitude_deg.lower",
        Variable::ElevationAmplitude,
        lower
    ),
    bound_parameter!(
        "problem.elevation_amplitude_deg.upper",
        Variable::ElevationAmplitude,
        upper
    ),
    bound_parameter!(
        "problem.pronation_amplitude_deg.lower",
        Variable::PronationAmplitude,
        lower
    ),
    bound_parameter!(
        "problem.pronation_amplitude_deg.upper",
        Variable::PronationAmplitude,
        upper
    ),
    bound_parameter!(
        "problem.stroke_plane_deg.lower",
        Variable::StrokePlane,
        lower
    ),
    bound_parameter!(
        "problem.stroke_plane_deg.upper",
        Variable::StrokePlane,
        upper
    ),
    bound_parameter!(
        "problem.extension_amplitude.lower",
        Variable::ExtensionAmplitude,
        lower
    ),
    bound_parameter!(
        "problem.extension_amplitude.upper",
        Variable::ExtensionAmplitude,
        upper
    ),
];

/// The parameter named `name`.
pub fn parameter(name: &str) -> Option<&'static Parameter> {
    PARAMETERS.iter().find(|p| p.name == name)
}

/// The names of all parameters, for messages.
pub fn names() -> Vec<&'static str> {
    PARAMETERS.iter().map(|p| p.name).collect()
}

impl Variant {
    /// The variant with `values` (name, value) applied to it, then validated as a whole (so that,
    /// say, a wing mass above the body mass or a lower bound above its upper is refused). The
    /// refusal's key is the parameter's name where one parameter alone is out of its limit.
    pub fn with(&self, values: &[(String, f64)]) -> Result<Self, Invalid> {
        let mut variant = self.clone();
        for (name, value) in values {
            let p = parameter(name).ok_or_else(|| {
                Invalid::new(
                    name,
                    format!("unknown parameter; known: {}", names().join(", ")),
                )
            })?;
            p.limit.check(name, *value)?;
            p.apply(&mut variant, *value);
        }
        variant.bird.validate().map_err(|e| e.within("bird"))?;
        variant.model.validate().map_err(|e| e.within("model"))?;
        variant
            .problem
            .validate()
            .map_err(|e| e.within("problem"))?;
        Ok(variant)
    }
}
