//! The flight condition and the force the wings must supply (docs/model.md section 6).

use crate::bird::Bird;
use crate::limits::{Invalid, Limit};

/// Flight speed, m/s.
pub const SPEED_MPS: Limit = Limit::new(0.0, 100.0, "m/s");
/// Climb angle, degrees.
pub const CLIMB_DEG: Limit = Limit::new(-90.0, 90.0, "deg");

/// Steady rectilinear flight: speed along the path and climb angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightCondition {
    /// Flight speed `V`, m/s (0 is hover).
    pub speed_mps: f64,
    /// Climb angle `chi`, radians (positive climbing; the paper's descent angle is `-chi`).
    pub climb_rad: f64,
}

impl FlightCondition {
    /// A condition from user units: speed in m/s, climb angle in degrees.
    pub fn new(speed_mps: f64, climb_deg: f64) -> Self {
        Self {
            speed_mps,
            climb_rad: climb_deg.to_radians(),
        }
    }

    /// Checks speed and climb against [`SPEED_MPS`] and [`CLIMB_DEG`].
    pub fn validate(&self) -> Result<(), Invalid> {
        SPEED_MPS.check("speed_mps", self.speed_mps)?;
        CLIMB_DEG.check("climb_deg", self.climb_deg())
    }

    /// The climb angle in degrees (rounded to 1e-9 degree, so that 30 comes back as 30 and not
    /// 29.999999999999996 after the trip through radians).
    pub fn climb_deg(&self) -> f64 {
        (self.climb_rad.to_degrees() * 1e9).round() / 1e9
    }

    /// Body drag `D0 = ½·rho·V²·S_b·C_Db`, N.
    pub fn body_drag_n(&self, bird: &Bird) -> f64 {
        0.5 * bird.air_density_kgpm3
            * self.speed_mps
            * self.speed_mps
            * bird.body_frontal_area_m2
            * bird.body_drag_coefficient
    }

    /// The mean force both wings must produce in wind axes, `[x, z]` in N: `x` balances body
    /// drag and the along-path weight component, `z` the normal weight component.
    pub fn required_force_n(&self, bird: &Bird) -> [f64; 2] {
        let weight = bird.weight_n();
        [
            self.body_drag_n(bird) + weight * self.climb_rad.sin(),
            weight * self.climb_rad.cos(),
        ]
    }
}
