//! What goes into an evaluation (the wingbeat's variables: the paper's five and the three of
//! its asymmetry) and what comes out of it: the forces and power, the energy budget, and one
//! row per time step for traces.

use crate::model::ModelNumber;

/// How many wingbeat variables there are: the paper's five, then the elevation and pronation
/// offsets and the downstroke's share of the beat.
pub const VARIABLE_COUNT: usize = 8;

/// The paper's values of the three asymmetry variables `(Phi0, Theta0, tau)`: no offsets, and
/// a downstroke that takes half the beat.
pub const PAPER_ASYMMETRY: [f64; 3] = [0.0, 0.0, 0.5];

/// The wingbeat's variables (docs/model.md section 2), angles in radians: the paper's five,
/// and the elevation and pronation offsets and the downstroke's share (the paper's 0, 0 and
/// 1/2 unless set).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wingbeat<T> {
    /// Wingbeat frequency `f`, Hz.
    pub frequency_hz: T,
    /// Elevation amplitude `Phi`, radians.
    pub elevation_amplitude: T,
    /// Pronation amplitude `Theta`, radians.
    pub pronation_amplitude: T,
    /// Stroke-plane angle `gamma`, radians (0 vertical, -pi/2 horizontal).
    pub stroke_plane: T,
    /// Upstroke extension amplitude `E` (wing length at mid-upstroke over full length).
    pub extension_amplitude: T,
    /// Elevation offset `Phi0`, radians: the elevation about which the wing beats.
    pub elevation_offset: T,
    /// Pronation offset `Theta0`, radians: the pronation about which the wing twists.
    pub pronation_offset: T,
    /// The downstroke's share `tau` of the beat's period (0 < tau < 1).
    pub downstroke_share: T,
}

impl Wingbeat<f64> {
    /// A wingbeat from user units (Hz, degrees, fraction).
    pub fn from_degrees(
        frequency_hz: f64,
        elevation_amplitude_deg: f64,
        pronation_amplitude_deg: f64,
        stroke_plane_deg: f64,
        extension_amplitude: f64,
    ) -> Self {
        Self {
            frequency_hz,
            elevation_amplitude: elevation_amplitude_deg.to_radians(),
            pronation_amplitude: pronation_amplitude_deg.to_radians(),
            stroke_plane: stroke_plane_deg.to_radians(),
            extension_amplitude,
            elevation_offset: 0.0,
            pronation_offset: 0.0,
            downstroke_share: 0.5,
        }
    }

    /// The same wingbeat with the asymmetry `(Phi0, Theta0, tau)`, radians and fraction.
    pub fn with_asymmetry(self, [phi0, theta0, tau]: [f64; 3]) -> Self {
        Self {
            elevation_offset: phi0,
            pronation_offset: theta0,
            downstroke_share: tau,
            ..self
        }
    }

    /// All eight variables, internal units, in the order of [`Wingbeat::from_variables`].
    pub fn variables(&self) -> [f64; VARIABLE_COUNT] {
        let [a, b, c, d, e] = self.to_array();
        [
            a,
            b,
            c,
            d,
            e,
            self.elevation_offset,
            self.pronation_offset,
            self.downstroke_share,
        ]
    }

    /// The wingbeat of all eight variables `(f, Phi, Theta, gamma, E, Phi0, Theta0, tau)`.
    pub fn from_variables(x: [f64; VARIABLE_COUNT]) -> Self {
        Self::from_array([x[0], x[1], x[2], x[3], x[4]]).with_asymmetry([x[5], x[6], x[7]])
    }

    /// The variables as an array in the paper's order `(f, Phi, Theta, gamma, E)`.
    pub fn to_array(&self) -> [f64; 5] {
        [
            self.frequency_hz,
            self.elevation_amplitude,
            self.pronation_amplitude,
            self.stroke_plane,
            self.extension_amplitude,
        ]
    }

    /// The inverse of [`Wingbeat::to_array`].
    pub fn from_array(x: [f64; 5]) -> Self {
        Self {
            frequency_hz: x[0],
            elevation_amplitude: x[1],
            pronation_amplitude: x[2],
            stroke_plane: x[3],
            extension_amplitude: x[4],
            elevation_offset: 0.0,
            pronation_offset: 0.0,
            downstroke_share: 0.5,
        }
    }
}

impl<T: ModelNumber> Wingbeat<T> {
    /// Internal-unit variables `(f, Phi, Theta, gamma, E)` seeded as the five gradient
    /// directions, in that order (for `f64`, the plain values), with the paper's asymmetry.
    pub fn seeded(x: [f64; 5]) -> Self {
        let [phi0, theta0, tau] = PAPER_ASYMMETRY;
        Self::seeded_all([x[0], x[1], x[2], x[3], x[4], phi0, theta0, tau])
    }

    /// All eight internal-unit variables seeded as gradient directions `0..8`; a number with
    /// fewer directions holds the later variables as constants.
    pub fn seeded_all(x: [f64; VARIABLE_COUNT]) -> Self {
        Self {
            frequency_hz: T::variable(x[0], 0),
            elevation_amplitude: T::variable(x[1], 1),
            pronation_amplitude: T::variable(x[2], 2),
            stroke_plane: T::variable(x[3], 3),
            extension_amplitude: T::variable(x[4], 4),
            elevation_offset: T::variable(x[5], 5),
            pronation_offset: T::variable(x[6], 6),
            downstroke_share: T::variable(x[7], 7),
        }
    }

    /// Whether the downstroke takes half the beat, with no derivative along its share.
    pub fn has_even_halves(&self) -> bool {
        self.downstroke_share.re() == 0.5
            && self.downstroke_share.partials().iter().all(|&d| d == 0.0)
    }

    /// Whether the wingbeat has elevation or pronation offsets (or derivatives along them).
    pub fn has_offsets(&self) -> bool {
        let moving = |x: &T| x.re() != 0.0 || x.partials().iter().any(|&d| d != 0.0);
        moving(&self.elevation_offset) || moving(&self.pronation_offset)
    }
}

/// The result of one wingbeat evaluation. Forces are both wings' means in wind axes `[x, z]`.
#[derive(Debug, Clone, Copy)]
pub struct Evaluation<T> {
    /// The force the flight condition requires, N.
    pub required_force_n: [f64; 2],
    /// The wings' mean aerodynamic force, N.
    pub mean_force_n: [T; 2],
    /// The induced velocity, m/s.
    pub induced_velocity_mps: [T; 2],
    /// The actuator disc's area, m².
    pub disc_area_m2: T,
    /// Mean actuation power of both wings in the chosen power mode, W.
    pub power_w: T,
    /// The same power with the wing mass set to zero (same kinematics and induced velocity), W.
    pub aerodynamic_power_w: T,
    /// The smallest lateral coordinate `y` of any hand strip's leading or trailing edge over the
    /// beat, m: negative where the wing crosses the body's mid-plane (docs/model.md section 8).
    pub min_hand_clearance_m: T,
    /// Fixed-point iterations of the iterated induced-velocity mode (0 in the required mode).
    pub induced_iterations: usize,
}

impl<T: ModelNumber> Evaluation<T> {
    /// Mean force minus required force, `[x, z]`, N.
    pub fn residual_n(&self) -> [T; 2] {
        [
            self.mean_force_n[0] - self.required_force_n[0],
            self.mean_force_n[1] - self.required_force_n[1],
        ]
    }

    /// The power spent on wing inertia: total minus the aerodynamic part, W.
    pub fn inertial_power_w(&self) -> T {
        self.power_w - self.aerodynamic_power_w
    }
}

/// One time step of a wingbeat, for plotting a single beat (`wingbeat eval --trace`).
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct TraceRow {
    /// Phase as a fraction of the beat, 0 at the start of the downstroke.
    pub phase: f64,
    /// Elevation angle `phi`, degrees.
    pub elevation_deg: f64,
    /// Pronation angle `theta`, degrees.
    pub pronation_deg: f64,
    /// Stroke-plane angle `gamma`, degrees.
    pub stroke_plane_deg: f64,
    /// Wing extension `e`.
    pub extension: f64,
    /// Hand circumduction `sigma`, degrees.
    pub circumduction_deg: f64,
    /// One wing's actuation power `P(t)` in the chosen mode, W.
    pub power_w: f64,
    /// One wing's aerodynamic force in wind axes, N.
    pub force_n: [f64; 3],
    /// Wing-tip position (extended tip, on the pitch axis) in wind axes, m.
    pub tip_m: [f64; 3],
    /// Angle of attack at the strip nearest 3/4 span, degrees.
    pub alpha_three_quarter_span_deg: f64,
    /// One wing's profile dissipation `Σ_j F_j·U_j` at this step, W (at least zero).
    pub profile_power_w: f64,
}

/// The energy budget of one wingbeat (docs/model.md section 11): what the air takes, term by
/// term, beside the aerodynamic work that the power formula counts. Both wings, means over the
/// beat, W.
///
/// For every strip, lift lies across its air velocity and drag along it, so at every instant
/// the aerodynamic work rate `-Σ_j F_j·u_j` is exactly `flight + induced + profile`. The
/// `distributed` power counts that work and closes the budget to rounding; the paper's `point`
/// power applies the whole load at the wing's mass point and misses the load's moment about
/// it, [`EnergyBudget::energy_deficit_w`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct EnergyBudget {
    /// `V·F̄x`: the wings' mean force along the flight path times the speed (at a solution,
    /// body-drag power plus climb power).
    pub flight_power_w: f64,
    /// `-F̄·v_i`: the induced power of the actuator disc.
    pub induced_power_w: f64,
    /// The mean of `Σ_j F_j·U_j`, `U_j` the air velocity at strip `j` as its force uses it:
    /// the profile (drag) dissipation, never negative.
    pub profile_power_w: f64,
    /// The signed mean of the aerodynamic part of `P(t)` in the model's power mode, before the
    /// absolute value and the negative-work factor.
    pub aerodynamic_work_w: f64,
}

impl EnergyBudget {
    /// `flight + induced + profile`: the aerodynamic work that an energy-consistent power pays.
    pub fn floor_w(&self) -> f64 {
        self.flight_power_w + self.induced_power_w + self.profile_power_w
    }

    /// [`EnergyBudget::floor_w`] minus the aerodynamic work: zero to rounding for the
    /// `distributed` power, and for the `point` power the work its formula leaves out.
    pub fn energy_deficit_w(&self) -> f64 {
        self.floor_w() - self.aerodynamic_work_w
    }

    /// How far a mean power `power_w` falls below [`EnergyBudget::floor_w`], where it does:
    /// then it pays the air less than the air takes (possible for the `point` power, whose
    /// deficit is not counted). The one rule every report of it uses. Within 1e-9 of the
    /// floor is rounding, not a shortfall: distributed power with all its negative work stored
    /// pays exactly the floor, which the budget's identity gives to rounding.
    pub fn shortfall_w(&self, power_w: f64) -> Option<f64> {
        let floor = self.floor_w();
        (power_w < floor - 1e-9 * floor.abs().max(1.0)).then_some(floor - power_w)
    }

    /// A budget of NaNs (for a run with no final point).
    pub fn unknown() -> Self {
        Self {
            flight_power_w: f64::NAN,
            induced_power_w: f64::NAN,
            profile_power_w: f64::NAN,
            aerodynamic_work_w: f64::NAN,
        }
    }
}
