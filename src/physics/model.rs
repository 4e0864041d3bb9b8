//! One wingbeat of the blade-element model (MODEL.md sections 2, 3, 5, 6, 7 and 9).
//!
//! The evaluation is the hot path of every optimisation, so it is organised for speed:
//! - the phase `p_k = 2·pi·k/N` of every time step does not depend on the frequency, so its sine
//!   and cosine are tabulated once per [`Model`];
//! - everything is done in the wing's own (rotated) frame, where the strip axes are the unit
//!   vectors: per time step the freestream is rotated into the wing frame once and the wing's
//!   angular velocity is formed once; per strip only a cross product, one `sqrt`, one `atan2`
//!   and a spline lookup remain; the strip forces are summed in the wing frame and rotated back
//!   once per time step;
//! - time derivatives are analytic, and nothing is allocated per evaluation.
//!
//! The code is generic over [`Real`], so the same pass gives exact gradients with dual numbers.
//! For the paper's model `Gradient5` evaluations take a pass of their own with the per-step
//! derivatives written out (`model/gradient.rs`); the generic dual pass remains for the other
//! modes and as the reference it is tested against.

use crate::physics::bird::Bird;
use crate::physics::condition::FlightCondition;
use crate::physics::induced::{disc_area_m2, induced_velocity};
use crate::physics::limits::{Invalid, Limit};
use crate::physics::number::Number;
use crate::physics::polar::Polar;
use crate::physics::scalar::{Gradient5, Real};
use crate::physics::strips::{Strip, StripColumns};
use std::any::Any;
use std::f64::consts::PI;

mod gradient;

/// How the actuation power is formed from the forces (MODEL.md section 7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PowerMode {
    /// The paper's: actuation force on the wing's point mass times its velocity.
    Point,
    /// Aerodynamic work at each strip's own velocity plus the point mass's inertial power.
    Distributed,
}

/// Which force the actuator disc carries (MODEL.md section 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InducedMode {
    /// The force the flight condition requires (one scalar solve; the default).
    Required,
    /// The wings' own mean force, by fixed-point iteration (the paper's procedure).
    Iterated,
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

/// Numerical and modelling options of a [`Model`].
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
    /// Cost of negative work relative to positive, `k_neg` in [0, 1] (default 1: no storage).
    pub negative_work_factor: f64,
    /// Wing mass override, kg (`Some(0.0)` is the paper's massless case).
    pub wing_mass_kg: Option<f64>,
    /// Hand-wing circumduction at full flexion, `sigma_max`, radians (default 0).
    pub sigma_max_rad: f64,
    /// `polar.lift_scale`: multiplies the tabulated lift coefficients (MODEL.md section 10).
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
}

// The scale factors are left out of stored JSON at 1, so that a definition without them keeps
// its hash (and a database expanded before they existed still matches its sweep file).
fn one() -> f64 {
    1.0
}

fn is_one(x: &f64) -> bool {
    *x == 1.0
}

/// Time points per wingbeat `N`.
pub const TIME_STEPS: Limit = Limit::whole(4.0, 100_000.0);
/// Strips per wing `J`.
pub const STRIPS: Limit = Limit::whole(1.0, 10_000.0);
/// Cost of negative work relative to positive, `k_neg`.
pub const NEGATIVE_WORK_FACTOR: Limit = Limit::new(0.0, 1.0, "");
/// The wing-mass override, kg.
pub const WING_MASS_OVERRIDE_KG: Limit = Limit::new(0.0, 100.0, "kg");
/// Hand-wing circumduction at full flexion `sigma_max`, degrees.
pub const SIGMA_MAX_DEG: Limit = Limit::new(-90.0, 90.0, "deg");
/// Each of the sensitivity scale factors (MODEL.md section 10).
pub const SCALE: Limit = Limit::new(0.1, 10.0, "");

impl ModelSettings {
    /// Checks every setting against its limit (keys as in a sweep file's `[model]` table).
    pub fn validate(&self) -> Result<(), Invalid> {
        TIME_STEPS.check("time_steps", self.time_steps as f64)?;
        STRIPS.check("strips", self.strips as f64)?;
        NEGATIVE_WORK_FACTOR.check("negative_work_factor", self.negative_work_factor)?;
        if let Some(mass) = self.wing_mass_kg {
            WING_MASS_OVERRIDE_KG.check("wing_mass_kg", mass)?;
        }
        // Degrees at the edge: the setting is read in degrees, so it is checked in degrees
        // (rounded to 1e-9 so that 90 deg is not refused after its trip through radians).
        let sigma_deg = (self.sigma_max_rad.to_degrees() * 1e9).round() / 1e9;
        SIGMA_MAX_DEG.check("sigma_max_deg", sigma_deg)?;
        SCALE.check("lift_scale", self.lift_scale)?;
        SCALE.check("drag_scale", self.drag_scale)?;
        SCALE.check("chord_scale", self.chord_scale)?;
        SCALE.check("disc_area_scale", self.disc_area_scale)
    }
}

impl Default for ModelSettings {
    fn default() -> Self {
        Self {
            time_steps: 400,
            strips: 32,
            power: PowerMode::Point,
            induced: InducedMode::Required,
            negative_work_factor: 1.0,
            wing_mass_kg: None,
            sigma_max_rad: 0.0,
            lift_scale: 1.0,
            drag_scale: 1.0,
            chord_scale: 1.0,
            disc_area_scale: 1.0,
        }
    }
}

/// The five wingbeat variables (MODEL.md section 2), angles in radians.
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
        }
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
        }
    }
}

impl<T: Real> Wingbeat<T> {
    /// Internal-unit variables `(f, Phi, Theta, gamma, E)` seeded as the five gradient
    /// directions, in that order (for `f64`, the plain values).
    pub fn seeded(x: [f64; 5]) -> Self {
        Self {
            frequency_hz: T::variable(x[0], 0),
            elevation_amplitude: T::variable(x[1], 1),
            pronation_amplitude: T::variable(x[2], 2),
            stroke_plane: T::variable(x[3], 3),
            extension_amplitude: T::variable(x[4], 4),
        }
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
    /// beat, m: negative where the wing crosses the body's mid-plane (MODEL.md section 8).
    pub min_hand_clearance_m: T,
    /// Fixed-point iterations of the iterated induced-velocity mode (0 in the required mode).
    pub induced_iterations: usize,
}

impl<T: Real> Evaluation<T> {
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
}

/// Per time step values that are the same for every strip of one wing segment.
struct Segment<T> {
    /// Rows of the rotation from wing to wind axes.
    rotation: [[T; 3]; 3],
    /// Freestream plus induced velocity in the wing frame (x and z; y is not needed).
    air_x: T,
    air_z: T,
    /// The wing's angular velocity in the wing frame.
    omega: [T; 3],
    /// `sin` and `cos` of the segment's pitch angle (the first for the hand clearance, both
    /// for the hand-derived gradient pass).
    sin_pitch: T,
    cos_pitch: T,
}

/// What stays fixed over one beat: the wingbeat's amplitudes and rates, the stroke plane's
/// sine and cosine, the air's velocity in wind axes.
struct Beat<T> {
    big_phi: T,
    big_theta: T,
    half_sum_e: T,
    half_diff_e: T,
    /// The amplitudes times the beat's angular frequency `w` and `w²` (products taken once per
    /// beat, not per step).
    phi_w: T,
    phi_w2: T,
    theta_w: T,
    e_w: T,
    e_w2: T,
    sin_gamma: T,
    cos_gamma: T,
    air_wind_x: T,
    air_wind_z: T,
}

/// The kinematics at one time step (MODEL.md section 2) with their analytic time derivatives.
struct Step<T> {
    phi: T,
    phi_dot: T,
    phi_ddot: T,
    theta: T,
    theta_dot: T,
    e: T,
    e_dot: T,
    e_ddot: T,
    sin_phi: T,
    cos_phi: T,
    /// `sin` and `cos` of `theta` (the arm's pitch).
    sin_theta: T,
    cos_theta: T,
}

impl<T: Real> Beat<T> {
    #[inline(always)]
    fn new(wingbeat: &Wingbeat<T>, induced: [T; 2], condition: &FlightCondition) -> Self {
        let omega_beat = wingbeat.frequency_hz * (2.0 * PI);
        let omega_beat2 = omega_beat * omega_beat;
        let (sin_gamma, cos_gamma) = wingbeat.stroke_plane.sin_cos();
        let big_phi = wingbeat.elevation_amplitude;
        let half_diff_e = (T::constant(1.0) - wingbeat.extension_amplitude) * 0.5;
        Self {
            big_phi,
            big_theta: wingbeat.pronation_amplitude,
            half_sum_e: (wingbeat.extension_amplitude + 1.0) * 0.5,
            half_diff_e,
            phi_w: big_phi * omega_beat,
            phi_w2: big_phi * omega_beat2,
            theta_w: wingbeat.pronation_amplitude * omega_beat,
            e_w: half_diff_e * omega_beat,
            e_w2: half_diff_e * omega_beat2,
            sin_gamma,
            cos_gamma,
            air_wind_x: induced[0] - condition.speed_mps,
            air_wind_z: induced[1],
        }
    }

    /// `[sin, cos]` of `Phi·|cos p|` and of `Theta·|sin p|`: the step's trigonometry up to
    /// the signs that [`Beat::at`] restores (`phi = Phi·cos p` and `theta = Theta·sin p`, and
    /// sine is odd, cosine even). The same for the four steps `k`, `N/2 - k`, `N/2 + k`,
    /// `N - k` of the quarter-symmetric phase table, so it is computed once for the four
    /// ([`QuarterTrig`]).
    #[inline(always)]
    fn trig(&self, cos_p: f64, sin_p: f64) -> [T; 4] {
        let (sin_phi, cos_phi) = (self.big_phi * cos_p.abs()).sin_cos();
        let (sin_theta, cos_theta) = (self.big_theta * sin_p.abs()).sin_cos();
        [sin_phi, cos_phi, sin_theta, cos_theta]
    }

    /// The kinematics at phase `p` from the phase table's `(cos p, sin p)` and the step's
    /// [`Beat::trig`].
    #[inline(always)]
    fn at(&self, cos_p: f64, sin_p: f64, trig: [T; 4]) -> Step<T> {
        let [sin_phi, cos_phi, sin_theta, cos_theta] = trig;
        let signed = |x: T, negative: bool| if negative { -x } else { x };
        Step {
            phi: self.big_phi * cos_p,
            phi_dot: -(self.phi_w * sin_p),
            phi_ddot: -(self.phi_w2 * cos_p),
            theta: self.big_theta * sin_p,
            theta_dot: self.theta_w * cos_p,
            e: self.half_sum_e + self.half_diff_e * sin_p,
            e_dot: self.e_w * cos_p,
            e_ddot: -(self.e_w2 * sin_p),
            sin_phi: signed(sin_phi, cos_p.is_sign_negative()),
            cos_phi,
            sin_theta: signed(sin_theta, sin_p.is_sign_negative()),
            cos_theta,
        }
    }
}

/// How many first-quarter steps [`QuarterTrig`] holds: enough for `N ≤ 4·(QUARTER_STEPS - 1)`
/// time steps (the default 400 takes 101); finer beats compute every step's trigonometry.
const QUARTER_STEPS: usize = 128;

/// The trigonometry of one beat's first-quarter steps, [`Beat::trig`] of step `q ≤ N/4`,
/// computed at step `q` and read back at the later steps that mirror it (the phase table's
/// `quarter`): one `sin_cos` pair per four steps instead of one per step. On the stack, so
/// nothing is allocated per evaluation.
struct QuarterTrig<T> {
    values: [[T; 4]; QUARTER_STEPS],
    enabled: bool,
}

impl<T: Real> QuarterTrig<T> {
    #[inline(always)]
    fn new(phases: &[Phase]) -> Self {
        Self {
            values: [[T::zero(); 4]; QUARTER_STEPS],
            enabled: phases.len().is_multiple_of(4) && phases.len() / 4 < QUARTER_STEPS,
        }
    }

    /// Step `k`'s [`Beat::trig`]: computed at a first-quarter step, read back at the others.
    #[inline(always)]
    fn get(&mut self, beat: &Beat<T>, k: usize, phase: &Phase) -> [T; 4] {
        if !self.enabled {
            return beat.trig(phase.cos_p, phase.sin_p);
        }
        let q = phase.quarter;
        if q == k {
            self.values[q] = beat.trig(phase.cos_p, phase.sin_p);
        }
        self.values[q]
    }
}

/// One time step of the phase table.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Phase {
    /// `cos p_k` and `sin p_k` for `p_k = 2·pi·k/N`.
    cos_p: f64,
    sin_p: f64,
    /// The first-quarter step `q ≤ N/4` with `|cos p_q| = |cos p_k|` and `|sin p_q| = |sin p_k|`
    /// to the bit (for `N` a multiple of 4; else `k`).
    quarter: usize,
}

/// The phase table of `n` steps. For `n` a multiple of 4 the first quarter is computed and the
/// other three mirror it exactly (`cos` and `sin` of `pi - p`, `pi + p` and `2·pi - p` are the
/// first quarter's with their signs changed), so that steps four apart in symmetry share their
/// trigonometry ([`QuarterTrig`]).
fn phase_table(n: usize) -> Vec<Phase> {
    let at = |k: usize| {
        let p = 2.0 * PI * k as f64 / n as f64;
        (p.cos(), p.sin())
    };
    if !n.is_multiple_of(4) {
        return (0..n)
            .map(|k| {
                let (cos_p, sin_p) = at(k);
                Phase {
                    cos_p,
                    sin_p,
                    quarter: k,
                }
            })
            .collect();
    }
    let (quarter, half) = (n / 4, n / 2);
    (0..n)
        .map(|k| {
            // The mirrored first-quarter step and the signs of (cos, sin).
            let (q, cos_sign, sin_sign) = if k <= quarter {
                (k, 1.0, 1.0)
            } else if k <= half {
                (half - k, -1.0, 1.0)
            } else if k < half + quarter {
                (k - half, -1.0, -1.0)
            } else {
                (n - k, 1.0, -1.0)
            };
            let (c, s) = at(q);
            Phase {
                cos_p: cos_sign * c,
                sin_p: sin_sign * s,
                quarter: q,
            }
        })
        .collect()
}

/// Everything the blade-element pass yields.
struct Pass<T> {
    mean_force: [T; 2],
    power: T,
    aerodynamic_power: T,
    min_clearance: T,
}

/// The wing model of one bird with one polar and one set of settings. Build it once; evaluate
/// it many times (it is `Sync`: share one model between threads).
#[derive(Debug, Clone)]
pub struct Model {
    bird: Bird,
    polar: Polar,
    settings: ModelSettings,
    /// The `N` time steps (see [`phase_table`]).
    phase_table: Vec<Phase>,
    strips: Vec<Strip>,
    /// The same strips as columns, for the strip kernel.
    columns: StripColumns,
    /// Index of the first hand strip (`eta_j > 1 - hand_wing_ratio`).
    first_hand_strip: usize,
    /// The hand points `(span, chordwise x)` that can be the least clearance: of every hand
    /// strip's quarter- and trailing-edge points, the hull vertices facing the root, in strip
    /// order ([`clearance_candidates`]).
    clearance_points: Vec<(f64, f64)>,
    wing_mass_kg: f64,
    /// Run every strip through the generic loop (see [`Model::with_reference_strip_loop`]).
    reference: bool,
}

impl Model {
    /// Builds the model: strip geometry and phase tables are computed here, once.
    pub fn new(bird: Bird, polar: Polar, settings: ModelSettings) -> Self {
        assert!(settings.time_steps >= 4, "need at least 4 time steps");
        assert!(settings.strips >= 1, "need at least one strip");
        let n = settings.time_steps;
        let phase_table = phase_table(n);
        let j_count = settings.strips as f64;
        let r = bird.wing_length_m;
        let strips: Vec<Strip> = (0..settings.strips)
            .map(|j| {
                let eta = (j as f64 + 0.5) / j_count;
                let chord = bird.planform.chord_at(eta) * settings.chord_scale;
                Strip {
                    chord_m: chord,
                    control_x_m: -0.5 * chord,
                    span_m: eta * r,
                    force_factor: 0.5 * bird.air_density_kgpm3 * (chord * r / j_count),
                    chord_per_viscosity: chord / bird.kinematic_viscosity_m2ps,
                }
            })
            .collect();
        let first_hand_strip = (0..settings.strips)
            .find(|&j| (j as f64 + 0.5) / j_count > 1.0 - bird.hand_wing_ratio)
            .unwrap_or(settings.strips);
        let clearance_points = clearance_candidates(&hand_points(&strips[first_hand_strip..]));
        let wing_mass_kg = settings.wing_mass_kg.unwrap_or(bird.wing_mass_kg);
        let polar = if settings.lift_scale == 1.0 && settings.drag_scale == 1.0 {
            polar
        } else {
            polar.scaled(settings.lift_scale, settings.drag_scale)
        };
        Self {
            bird,
            polar,
            settings,
            phase_table,
            columns: StripColumns::new(&strips),
            strips,
            first_hand_strip,
            clearance_points,
            wing_mass_kg,
            reference: false,
        }
    }

    /// The same model evaluated with the strip loop written over the number type throughout,
    /// dual numbers included: slower, and the reference the fast strip kernel (hand-derived
    /// partials for gradients) is tested against. Results agree to rounding.
    pub fn with_reference_strip_loop(mut self) -> Self {
        self.reference = true;
        self
    }

    /// The pigeon with the default polar and settings.
    pub fn pigeon() -> Self {
        Self::new(
            Bird::pigeon(),
            Polar::default_naca6409(),
            ModelSettings::default(),
        )
    }

    /// The bird.
    pub fn bird(&self) -> &Bird {
        &self.bird
    }

    /// The polar.
    pub fn polar(&self) -> &Polar {
        &self.polar
    }

    /// The settings.
    pub fn settings(&self) -> &ModelSettings {
        &self.settings
    }

    /// The wing mass in use (after any override), kg.
    pub fn wing_mass_kg(&self) -> f64 {
        self.wing_mass_kg
    }

    /// Evaluates one wingbeat at one flight condition.
    pub fn evaluate<T: Real>(
        &self,
        condition: &FlightCondition,
        wingbeat: &Wingbeat<T>,
    ) -> Evaluation<T> {
        #[cfg(target_arch = "x86_64")]
        if T::HAS_DERIVATIVES && crate::physics::strips::has_avx2_and_fma() {
            // SAFETY: the CPU has AVX2 and FMA (checked just above).
            return unsafe { self.evaluate_fma(condition, wingbeat) };
        }
        self.evaluate_with(condition, wingbeat, |_, _| {})
    }

    /// [`Model::evaluate`] compiled for AVX2 and FMA: the dual numbers' product rule is a
    /// `mul_add`, one instruction here and a slow libm call without FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn evaluate_fma<T: Real>(
        &self,
        condition: &FlightCondition,
        wingbeat: &Wingbeat<T>,
    ) -> Evaluation<T> {
        self.evaluate_with(condition, wingbeat, |_, _| {})
    }

    /// One row per time step of the wingbeat (for plots), with the evaluation.
    pub fn trace(
        &self,
        condition: &FlightCondition,
        wingbeat: &Wingbeat<f64>,
    ) -> (Evaluation<f64>, Vec<TraceRow>) {
        let mut rows = vec![TraceRow::default(); self.settings.time_steps];
        let evaluation = self.evaluate_with(condition, wingbeat, |k, row| rows[k] = row);
        (evaluation, rows)
    }

    #[inline(always)]
    fn evaluate_with<T: Real>(
        &self,
        condition: &FlightCondition,
        wingbeat: &Wingbeat<T>,
        mut on_step: impl FnMut(usize, TraceRow),
    ) -> Evaluation<T> {
        let required = condition.required_force_n(&self.bird);
        let area = disc_area_m2(wingbeat.elevation_amplitude, self.bird.wing_length_m)
            * self.settings.disc_area_scale;
        let rho = self.bird.air_density_kgpm3;
        let speed = condition.speed_mps;
        let required_t = [T::constant(required[0]), T::constant(required[1])];
        let mut induced = induced_velocity(required_t, area, speed, rho);
        let mut iterations = 0;
        if self.settings.induced == InducedMode::Iterated {
            (induced, iterations) = self.iterate_induced(condition, wingbeat, induced, area);
        }
        let pass = self.blade_pass(condition, wingbeat, induced, &mut on_step);
        Evaluation {
            required_force_n: required,
            mean_force_n: pass.mean_force,
            induced_velocity_mps: induced,
            disc_area_m2: area,
            power_w: pass.power,
            aerodynamic_power_w: pass.aerodynamic_power,
            min_hand_clearance_m: pass.min_clearance,
            induced_iterations: iterations,
        }
    }

    /// The paper's procedure: the disc carries the wings' own mean force. Fixed-point iteration
    /// from the required-force value, damped when a step does not shrink the change.
    #[inline(always)]
    fn iterate_induced<T: Real>(
        &self,
        condition: &FlightCondition,
        wingbeat: &Wingbeat<T>,
        start: [T; 2],
        area: T,
    ) -> ([T; 2], usize) {
        let rho = self.bird.air_density_kgpm3;
        let mut induced = start;
        let mut damping = 1.0;
        let mut last_change = f64::INFINITY;
        let mut converged_at = None;
        for iteration in 1..=500 {
            let pass = self.blade_pass(condition, wingbeat, induced, &mut |_, _| {});
            let next = induced_velocity(pass.mean_force, area, condition.speed_mps, rho);
            let step = [next[0] - induced[0], next[1] - induced[1]];
            let change = step[0].re().hypot(step[1].re());
            if change > last_change && damping > 1.0 / 64.0 {
                damping *= 0.5;
            }
            last_change = change;
            induced = [
                induced[0] + step[0] * damping,
                induced[1] + step[1] * damping,
            ];
            if !change.is_finite() {
                return (induced, iteration);
            }
            // Converged in value; a few more steps let the derivative parts settle too.
            match converged_at {
                None if change < 1e-13 => converged_at = Some(iteration),
                Some(at) if iteration >= at + 3 => return (induced, iteration),
                _ => {}
            }
        }
        (induced, 500)
    }

    /// The blade-element pass over one beat for a given induced velocity: per time step, the
    /// kinematics, the segments' frames, the strip forces, the power and the hand clearance,
    /// each a named step below (all inlined: the split costs nothing, measured).
    #[inline(always)]
    fn blade_pass<T: Real>(
        &self,
        condition: &FlightCondition,
        wingbeat: &Wingbeat<T>,
        induced: [T; 2],
        on_step: &mut impl FnMut(usize, TraceRow),
    ) -> Pass<T> {
        let tracing = std::mem::size_of_val(on_step) > 0;
        if !tracing && self.has_gradient_pass() {
            // `T` is known at compile time: the casts are free, and for `Gradient5` the pass with
            // hand-derived per-step derivatives is taken (model/gradient.rs).
            let wingbeat_any: &dyn Any = wingbeat;
            let induced_any: &dyn Any = &induced;
            if let (Some(wingbeat), Some(&induced)) = (
                wingbeat_any.downcast_ref::<Wingbeat<Gradient5>>(),
                induced_any.downcast_ref::<[Gradient5; 2]>(),
            ) {
                let mut pass = Some(self.gradient_blade_pass(condition, wingbeat, induced));
                let pass_any: &mut dyn Any = &mut pass;
                if let Some(pass) = pass_any.downcast_mut::<Option<Pass<T>>>() {
                    return pass.take().expect("set just above");
                }
            }
        }
        let beat = Beat::new(wingbeat, induced, condition);
        let cost = |p: T| p * self.work_weight(p.re());

        let mut force_sum = [T::zero(), T::zero()];
        let mut power_sum = T::zero();
        let mut aero_power_sum = T::zero();
        let mut min_clearance = T::constant(f64::INFINITY);

        let mut quarter_trig = QuarterTrig::new(&self.phase_table);
        for (k, phase) in self.phase_table.iter().enumerate() {
            let trig = quarter_trig.get(&beat, k, phase);
            let step = beat.at(phase.cos_p, phase.sin_p, trig);
            let (arm, hand, sigma) = self.segments(&beat, &step);
            let (force, strip_work, alpha_probe) =
                self.wing_force(&arm, hand.as_ref(), step.e, tracing);
            force_sum[0] += force[0];
            force_sum[1] += force[2];
            let (power, aerodynamic_power) = self.step_power(&beat, &step, force, strip_work);
            power_sum += cost(power);
            aero_power_sum += cost(aerodynamic_power);
            if self.first_hand_strip < self.strips.len() {
                // The hand's pitch is theta - sigma (theta without circumduction).
                let sin_theta_hand = hand.as_ref().unwrap_or(&arm).sin_pitch;
                self.hand_clearance(&step, sin_theta_hand, &mut min_clearance);
            }
            if tracing {
                let row = TraceRow {
                    phase: k as f64 / self.phase_table.len() as f64,
                    elevation_deg: step.phi.re().to_degrees(),
                    pronation_deg: step.theta.re().to_degrees(),
                    stroke_plane_deg: wingbeat.stroke_plane.re().to_degrees(),
                    extension: step.e.re(),
                    circumduction_deg: sigma.re().to_degrees(),
                    power_w: power.re(),
                    force_n: [force[0].re(), force[1].re(), force[2].re()],
                    tip_m: self.tip_position(&arm, step.e),
                    alpha_three_quarter_span_deg: alpha_probe,
                };
                on_step(k, row);
            }
        }

        let scale = 2.0 / self.phase_table.len() as f64;
        Pass {
            mean_force: [force_sum[0] * scale, force_sum[1] * scale],
            power: power_sum * scale,
            aerodynamic_power: aero_power_sum * scale,
            min_clearance,
        }
    }

    /// The arm's frame, and the hand's where it circumducts (then also `sigma`).
    #[inline(always)]
    fn segments<T: Real>(
        &self,
        beat: &Beat<T>,
        step: &Step<T>,
    ) -> (Segment<T>, Option<Segment<T>>, T) {
        let sigma_max = self.settings.sigma_max_rad;
        let frame = |(sin_theta, cos_theta): (T, T), theta_dot: T| {
            self.segment(
                beat.sin_gamma,
                beat.cos_gamma,
                step.sin_phi,
                step.cos_phi,
                sin_theta,
                cos_theta,
                step.phi_dot,
                theta_dot,
                beat.air_wind_x,
                beat.air_wind_z,
            )
        };
        let arm = frame((step.sin_theta, step.cos_theta), step.theta_dot);
        if sigma_max != 0.0 {
            // sigma = sigma_max·(1 - e): the hand supinates as the wing flexes.
            let sigma = (T::constant(1.0) - step.e) * sigma_max;
            let sigma_dot = -(step.e_dot * sigma_max);
            let hand = frame((step.theta - sigma).sin_cos(), step.theta_dot - sigma_dot);
            (arm, Some(hand), sigma)
        } else {
            (arm, None, T::zero())
        }
    }

    /// The wing's aerodynamic force in wind axes (MODEL.md section 4), with the work of the
    /// strips (for distributed power) and the angle of attack at 3/4 span (for traces).
    #[inline(always)]
    fn wing_force<T: Real>(
        &self,
        arm: &Segment<T>,
        hand: Option<&Segment<T>>,
        e: T,
        tracing: bool,
    ) -> ([T; 3], T, f64) {
        let mut strip_work = T::zero();
        let mut alpha_probe = 0.0;
        let distributed = self.settings.power == PowerMode::Distributed;
        // Summed per segment in the wing frame.
        let (arm_force, hand_force) = if self.reference || distributed || tracing {
            self.strip_loop(arm, hand, e, &mut strip_work, &mut alpha_probe)
        } else {
            let split = if hand.is_some() {
                self.first_hand_strip
            } else {
                self.strips.len()
            };
            let segment_force = |segment: &Segment<T>, strips: std::ops::Range<usize>| {
                T::segment_forces(
                    &self.polar,
                    &self.columns,
                    strips,
                    [segment.air_x, segment.air_z],
                    segment.omega,
                    e,
                )
            };
            let arm_force = segment_force(arm, 0..split);
            let hand_force = match hand {
                Some(h) => segment_force(h, split..self.strips.len()),
                None => [T::zero(), T::zero()],
            };
            (arm_force, hand_force)
        };
        let mut force = to_wind_axes(arm, arm_force);
        if let Some(h) = hand {
            let f = to_wind_axes(h, hand_force);
            force = [force[0] + f[0], force[1] + f[1], force[2] + f[2]];
        }
        (force, strip_work, alpha_probe)
    }

    /// The step's power and its aerodynamic part (MODEL.md section 7): the wing's point mass at
    /// `r_m·e` on the span axis, `r = Ry(gamma)·(0, y·cos phi, y·sin phi)` with `y = r_m·e`.
    #[inline(always)]
    fn step_power<T: Real>(
        &self,
        beat: &Beat<T>,
        step: &Step<T>,
        force: [T; 3],
        strip_work: T,
    ) -> (T, T) {
        let mass_span = self.bird.wing_mass_span_m;
        let rates = mass_point_rates(
            [
                step.e * mass_span,
                step.e_dot * mass_span,
                step.e_ddot * mass_span,
            ],
            step.sin_phi,
            step.cos_phi,
            step.phi_dot,
            step.phi_ddot,
        );
        self.power_from_rates(beat, rates, force, strip_work)
    }

    /// [`Model::step_power`] from the point mass's rates `[s', s'', c', c'']`
    /// ([`mass_point_rates`]).
    #[inline(always)]
    fn power_from_rates<T: Real>(
        &self,
        beat: &Beat<T>,
        [s_dot, s_ddot, c_dot, c_ddot]: [T; 4],
        force: [T; 3],
        strip_work: T,
    ) -> (T, T) {
        let velocity = [beat.sin_gamma * s_dot, c_dot, beat.cos_gamma * s_dot];
        // |a·v| over the stroke plane: the in-plane parts are (s, c) rotated by gamma.
        let inertial_power = (s_ddot * s_dot + c_ddot * c_dot) * self.wing_mass_kg;
        let aerodynamic_power = if self.settings.power == PowerMode::Distributed {
            -strip_work
        } else {
            -(force[0] * velocity[0] + force[1] * velocity[1] + force[2] * velocity[2])
        };
        (inertial_power + aerodynamic_power, aerodynamic_power)
    }

    /// The factor a step's power counts with in the beat's mean: 1 for positive work,
    /// `-k_neg` for negative (MODEL.md section 7), so that `p·weight` is the cost `|p|` or
    /// `k_neg·|p|`.
    #[inline(always)]
    fn work_weight(&self, power_w: f64) -> f64 {
        if power_w >= 0.0 {
            1.0
        } else {
            -self.settings.negative_work_factor
        }
    }

    /// Lowers `min_clearance` to this step's least hand clearance from the mid-plane, where
    /// lower: `y = e·eta·R·cos phi + x·sin phi·sin theta'` over the hand strips' quarter- and
    /// trailing-edge points (the point is chosen on real parts; its value carries derivatives).
    /// Returns that point `(span, x)` when it lowers `min_clearance` (for the gradient pass).
    #[inline(always)]
    fn hand_clearance<T: Real>(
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

    /// The wing tip in wind axes, m (for traces).
    fn tip_position<T: Real>(&self, arm: &Segment<T>, e: T) -> [f64; 3] {
        let r = &arm.rotation;
        let tip = self.bird.wing_length_m * e.re();
        [r[0][1].re() * tip, r[1][1].re() * tip, r[2][1].re() * tip]
    }

    /// The strip loop in `T` throughout: the reference for [`crate::physics::strips`]'s fast
    /// path, and the path for distributed power and traces (which need per-strip values).
    fn strip_loop<T: Real>(
        &self,
        arm: &Segment<T>,
        hand: Option<&Segment<T>>,
        e: T,
        strip_work: &mut T,
        alpha_probe: &mut f64,
    ) -> ([T; 2], [T; 2]) {
        let distributed = self.settings.power == PowerMode::Distributed;
        let mut arm_force = [T::zero(), T::zero()];
        let mut hand_force = [T::zero(), T::zero()];
        let probe_strip = (3 * self.strips.len()) / 4;
        for (j, strip) in self.strips.iter().enumerate() {
            let in_hand = hand.is_some() && j >= self.first_hand_strip;
            let segment = match hand {
                Some(h) if in_hand => h,
                _ => arm,
            };
            let span = e * strip.span_m;
            let [wx, wy, wz] = segment.omega;
            // u = air velocity relative to the control point q = (x_c, e·eta·R, 0):
            // u = air - (omega × q + dq/dt); dq/dt is spanwise and drops out.
            let u_x = segment.air_x + wz * span;
            let u_z = segment.air_z - wx * span + wy * strip.control_x_m;
            let q2 = u_x * u_x + u_z * u_z;
            let q = q2.sqrt();
            let alpha = T::attack_angle(u_z, -u_x);
            // cos α = -u_x/q and sin α = u_z/q give the double angle without trigonometry.
            let (cl, cd) =
                self.polar
                    .coefficients_with(alpha, q * strip.chord_per_viscosity, || {
                        let inv = q2.recip();
                        (-(u_x * u_z * 2.0) * inv, (u_x * u_x - u_z * u_z) * inv)
                    });
            // F = ½·rho·q²·s·(cl·l̂ + cd·d̂), with d̂ = u/q and l̂ = ŷ × d̂ = (d_z, 0, -d_x).
            let k_force = q * e * strip.force_factor;
            let f_x = k_force * (cl * u_z + cd * u_x);
            let f_z = k_force * (cd * u_z - cl * u_x);
            let sum = if in_hand {
                &mut hand_force
            } else {
                &mut arm_force
            };
            sum[0] += f_x;
            sum[1] += f_z;
            if distributed {
                // Strip velocity in the wing frame is air - u (x and z; F has no y part).
                *strip_work += f_x * (segment.air_x - u_x) + f_z * (segment.air_z - u_z);
            }
            if j == probe_strip {
                *alpha_probe = alpha.re().to_degrees();
            }
        }
        (arm_force, hand_force)
    }

    /// Rotation `Ry(gamma)·Rx(phi)·Ry(theta)`, the air velocity in that frame and the angular
    /// velocity `(phi_dot·cos theta, theta_dot, phi_dot·sin theta)` in that frame.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn segment<T: Real>(
        &self,
        sin_gamma: T,
        cos_gamma: T,
        sin_phi: T,
        cos_phi: T,
        sin_theta: T,
        cos_theta: T,
        phi_dot: T,
        theta_dot: T,
        air_wind_x: T,
        air_wind_z: T,
    ) -> Segment<T> {
        // M = Rx(phi)·Ry(theta), then R = Ry(gamma)·M.
        let m0 = [cos_theta, T::zero(), sin_theta];
        let m1 = [sin_phi * sin_theta, cos_phi, -(sin_phi * cos_theta)];
        let m2 = [-(cos_phi * sin_theta), sin_phi, cos_phi * cos_theta];
        let row0 = [
            cos_gamma * m0[0] + sin_gamma * m2[0],
            sin_gamma * m2[1],
            cos_gamma * m0[2] + sin_gamma * m2[2],
        ];
        let row2 = [
            cos_gamma * m2[0] - sin_gamma * m0[0],
            cos_gamma * m2[1],
            cos_gamma * m2[2] - sin_gamma * m0[2],
        ];
        // Wing-frame air velocity = R^T·(air_x, 0, air_z).
        let air_x = row0[0] * air_wind_x + row2[0] * air_wind_z;
        let air_z = row0[2] * air_wind_x + row2[2] * air_wind_z;
        Segment {
            rotation: [row0, m1, row2],
            air_x,
            air_z,
            omega: [phi_dot * cos_theta, theta_dot, phi_dot * sin_theta],
            sin_pitch: sin_theta,
            cos_pitch: cos_theta,
        }
    }

    /// Position and velocity (wind axes) of strip `j`'s control point at time `t` seconds, from
    /// the closed-form kinematics. Used to check the analytic derivatives against differences.
    pub fn strip_motion(&self, wingbeat: &Wingbeat<f64>, j: usize, t: f64) -> ([f64; 3], [f64; 3]) {
        let w = 2.0 * PI * wingbeat.frequency_hz;
        let (sin_p, cos_p) = (w * t).sin_cos();
        let big_e = wingbeat.extension_amplitude;
        let phi = wingbeat.elevation_amplitude * cos_p;
        let phi_dot = -wingbeat.elevation_amplitude * w * sin_p;
        let theta = wingbeat.pronation_amplitude * sin_p;
        let theta_dot = wingbeat.pronation_amplitude * w * cos_p;
        let e = (1.0 + big_e) / 2.0 + (1.0 - big_e) / 2.0 * sin_p;
        let e_dot = (1.0 - big_e) / 2.0 * w * cos_p;
        let (sg, cg) = wingbeat.stroke_plane.sin_cos();
        let seg = self.segment(
            sg,
            cg,
            phi.sin(),
            phi.cos(),
            theta.sin(),
            theta.cos(),
            phi_dot,
            theta_dot,
            0.0,
            0.0,
        );
        let strip = &self.strips[j];
        let q = [strip.control_x_m, e * strip.span_m, 0.0];
        let [ox, oy, oz] = seg.omega;
        // Wing-frame velocity omega × q + dq/dt, then rotate both to wind axes.
        let v_body = [
            oy * q[2] - oz * q[1],
            oz * q[0] - ox * q[2] + e_dot * strip.span_m,
            ox * q[1] - oy * q[0],
        ];
        let r = &seg.rotation;
        let apply = |v: [f64; 3]| {
            [
                r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
                r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
                r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
            ]
        };
        (apply(q), apply(v_body))
    }
}

/// The in-plane rates `[s', s'', c', c'']` of the wing's point mass at `(s, c) = y·(sin phi,
/// cos phi)` in the stroke plane, from `[y, y', y'']` (its span position and rates) and the
/// elevation with its rates.
#[inline(always)]
fn mass_point_rates<T: Number>(
    [y, y_dot, y_ddot]: [T; 3],
    sin_phi: T,
    cos_phi: T,
    phi_dot: T,
    phi_ddot: T,
) -> [T; 4] {
    let s_dot = y_dot * sin_phi + y * cos_phi * phi_dot;
    let s_ddot = y_ddot * sin_phi
        + y_dot * cos_phi * phi_dot * 2.0
        + y * (cos_phi * phi_ddot - sin_phi * phi_dot * phi_dot);
    let c_dot = y_dot * cos_phi - y * sin_phi * phi_dot;
    let c_ddot = y_ddot * cos_phi
        - y_dot * sin_phi * phi_dot * 2.0
        - y * (sin_phi * phi_ddot + cos_phi * phi_dot * phi_dot);
    [s_dot, s_ddot, c_dot, c_ddot]
}

/// A segment's wing-frame force `(f_x, 0, f_z)` in wind axes: `F = R·f`.
#[inline(always)]
fn to_wind_axes<T: Real>(segment: &Segment<T>, f: [T; 2]) -> [T; 3] {
    let r = &segment.rotation;
    [
        r[0][0] * f[0] + r[0][2] * f[1],
        r[1][0] * f[0] + r[1][2] * f[1],
        r[2][0] * f[0] + r[2][2] * f[1],
    ]
}

/// Each strip's quarter-chord and trailing-edge points `(span, chordwise x)`: where the hand
/// clearance is measured.
fn hand_points(strips: &[Strip]) -> Vec<(f64, f64)> {
    strips
        .iter()
        .flat_map(|s| [(s.span_m, 0.25 * s.chord_m), (s.span_m, -0.75 * s.chord_m)])
        .collect()
}

/// The points of `points` `(span, x)` at which `a·span + b·x` can be least for some `a ≥ 0`:
/// the vertices of their convex hull on its side facing the root (points inside the hull, on an
/// edge between two vertices, or on the tip side dropped), in their original order.
fn clearance_candidates(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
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
    use crate::physics::Gradient5;

    #[test]
    fn the_phase_table_mirrors_its_first_quarter_exactly() {
        for n in [4, 8, 400, 404, 1000, 402, 7] {
            let table = phase_table(n);
            assert_eq!(table.len(), n);
            for (k, phase) in table.iter().enumerate() {
                // Within the rounding of `p` itself near 2·pi (the mirrored values are the
                // more accurate ones).
                let p = 2.0 * PI * k as f64 / n as f64;
                assert!((phase.cos_p - p.cos()).abs() < 2e-15, "n {n}, step {k}");
                assert!((phase.sin_p - p.sin()).abs() < 2e-15, "n {n}, step {k}");
                let q = &table[phase.quarter];
                assert!(phase.quarter <= k && (n % 4 != 0 || phase.quarter <= n / 4));
                assert_eq!(phase.cos_p.abs().to_bits(), q.cos_p.abs().to_bits());
                assert_eq!(phase.sin_p.abs().to_bits(), q.sin_p.abs().to_bits());
            }
        }
    }

    #[test]
    fn the_quarter_trigonometry_is_every_steps_own() {
        // Read back or computed afresh, each step's trigonometry is the same to the bit, also
        // in dual numbers; past the table's capacity every step computes its own.
        let condition = FlightCondition::new(9.0, 10.0);
        let variables = [6.1, 1.1, 0.4, -0.3, 0.5];
        let wingbeat = Wingbeat::<f64>::seeded(variables);
        let dual = Wingbeat::<Gradient5>::seeded(variables);
        for n in [400, 404, 4 * QUARTER_STEPS, 402] {
            let phases = phase_table(n);
            let beat = Beat::new(&wingbeat, [0.4, -1.2], &condition);
            let beat_dual = Beat::new(
                &dual,
                [Gradient5::constant(0.4), Gradient5::constant(-1.2)],
                &condition,
            );
            let (mut cached, mut cached_dual) =
                (QuarterTrig::new(&phases), QuarterTrig::new(&phases));
            assert_eq!(cached.enabled, n % 4 == 0 && n < 4 * QUARTER_STEPS);
            for (k, phase) in phases.iter().enumerate() {
                let own = beat.trig(phase.cos_p, phase.sin_p);
                let read = cached.get(&beat, k, phase);
                assert_eq!(
                    own.map(f64::to_bits),
                    read.map(f64::to_bits),
                    "n {n}, step {k}"
                );
                let own_dual = beat_dual.trig(phase.cos_p, phase.sin_p);
                let read_dual = cached_dual.get(&beat_dual, k, phase);
                assert_eq!(own_dual, read_dual, "n {n}, step {k}");
                // The signs restored: the step's own sine and cosine, to rounding.
                let step = beat.at(phase.cos_p, phase.sin_p, read);
                assert!((step.sin_phi - step.phi.sin()).abs() < 1e-15);
                assert!((step.cos_phi - step.phi.cos()).abs() < 1e-15);
                assert!((step.sin_theta - step.theta.sin()).abs() < 1e-15);
                assert!((step.cos_theta - step.theta.cos()).abs() < 1e-15);
            }
        }
    }

    /// `Model::evaluate` runs dual numbers in its AVX2 and FMA build where the CPU has one; the
    /// plain build (libm's `fma`) must give the same bits, so that results do not depend on the
    /// processor.
    #[test]
    fn the_fma_build_and_the_plain_build_give_the_same_bits() {
        let modes = [
            ModelSettings::default(),
            ModelSettings {
                sigma_max_rad: 20f64.to_radians(),
                ..Default::default()
            },
            ModelSettings {
                induced: InducedMode::Iterated,
                negative_work_factor: 0.3,
                ..Default::default()
            },
        ];
        let wingbeats = [
            [5.1, 0.63, 0.35, -0.17, 1.0],
            [8.7, 1.2, 1.1, -1.3, 0.3],
            [3.4, 0.2, 0.05, -0.7, 0.62],
        ];
        let bits = |e: &Evaluation<Gradient5>| {
            let mut out = Vec::new();
            for d in [
                e.mean_force_n[0],
                e.mean_force_n[1],
                e.induced_velocity_mps[0],
                e.induced_velocity_mps[1],
                e.power_w,
                e.aerodynamic_power_w,
                e.min_hand_clearance_m,
            ] {
                out.push(d.re.to_bits());
                out.extend(d.eps.map(f64::to_bits));
            }
            out
        };
        for settings in modes {
            let model = Model::new(Bird::pigeon(), Polar::default_naca6409(), settings);
            for (speed, climb) in [(0.0, 0.0), (13.6, 0.0), (4.0, 40.0)] {
                let condition = FlightCondition::new(speed, climb);
                for x in wingbeats {
                    let wingbeat = Wingbeat::<Gradient5>::seeded(x);
                    let dispatched = model.evaluate(&condition, &wingbeat);
                    let plain = model.evaluate_with(&condition, &wingbeat, |_, _| {});
                    assert_eq!(
                        bits(&dispatched),
                        bits(&plain),
                        "{speed} m/s, {climb} deg, {x:?}"
                    );
                }
            }
        }
    }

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
