//! The wingbeat model of one bird (docs/model.md sections 2 to 9 and 11): build a [`Model`]
//! once, then evaluate it at many wingbeats.
//!
//! The evaluation is the hot path of every optimisation, so it is organised for speed:
//! - the phase `p_k = 2·pi·k/N` of every time step does not depend on the frequency, so its sine
//!   and cosine are tabulated once per [`Model`] (`kinematics.rs`);
//! - everything is done in the wing's own (rotated) frame, where the strip axes are the unit
//!   vectors: per time step the freestream is rotated into the wing frame once and the wing's
//!   angular velocity is formed once; the strips are summed by the strip kernel
//!   (`physics/strips/`) in the wing frame and rotated back once per time step (`pass.rs`);
//! - time derivatives are analytic, and nothing is allocated per evaluation.
//!
//! The code is generic over [`ModelNumber`], so the same pass gives exact gradients with dual numbers.
//! [`Gradient5`] and [`Gradient8`] evaluations take a pass of their own with the per-step
//! derivatives written out (`gradient.rs`); the generic dual pass remains for hand
//! circumduction and as the reference it is tested against.
//!
//! [`Gradient5`]: crate::Gradient5
//! [`Gradient8`]: crate::Gradient8

mod clearance;
mod evaluation;
mod gradient;
mod kinematics;
mod lanes;
mod lifting_line;
mod number;
mod pass;
mod pose;
mod settings;

pub use evaluation::{
    EnergyBudget, Evaluation, PAPER_ASYMMETRY, TraceRow, VARIABLE_COUNT, Wingbeat,
};
pub use number::{ModelNumber, ReferenceGradient5, partials, seed};
pub(crate) use pass::Pass;
pub use pose::{StripPose, WingPose};
pub use settings::{
    InducedMode, ModelSettings, NEGATIVE_WORK_FACTOR, PowerMode, SCALE, SIGMA_MAX_DEG, STRIPS,
    TIME_STEPS, WING_MASS_OVERRIDE_KG, WakeMode,
};

use crate::bird::Bird;
use crate::condition::FlightCondition;
use crate::induced::{disc_area_m2, induced_velocity};
use crate::periodic_wake::PeriodicFlight;
use crate::polar::Polar;
use crate::strips::{KernelVariant, Strip, StripColumns};
use clearance::{clearance_candidates, hand_points};
use kinematics::{Phase, phase_table};

/// One wingbeat traced step by step (`wingbeat eval --trace`), by the all-dual strip loop.
#[derive(Debug, Clone)]
pub struct Trace {
    /// The evaluation.
    pub evaluation: Evaluation<f64>,
    /// Its energy budget.
    pub budget: EnergyBudget,
    /// One row per time step.
    pub rows: Vec<TraceRow>,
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
    /// The mass on the point at `r_m·e` that has the wing's inertial power
    /// ([`Bird::inertial_mass_kg`](crate::Bird::inertial_mass_kg)).
    inertial_mass_kg: f64,
    /// A folding wing's further inertia, `(Σ m·alpha², Σ m·alpha·beta / r_m)`
    /// ([`Bird::fixed_inertia`](crate::Bird::fixed_inertia)): `None` for the paper's wing.
    fixed_inertia: Option<(f64, f64)>,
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
        let wing_mass_kg = settings.wing_mass_override_kg.unwrap_or(bird.wing_mass_kg);
        let inertial_mass_kg = bird.inertial_mass_kg(wing_mass_kg);
        let fixed_inertia = bird.fixed_inertia(wing_mass_kg);
        let polar = if settings.lift_scale == 1.0 && settings.drag_scale == 1.0 {
            polar
        } else {
            polar.scaled(settings.lift_scale, settings.drag_scale)
        };
        let polar = if settings.high_angle.is_empty() {
            polar
        } else {
            polar
                .with_high_angle(&settings.high_angle)
                .expect("the high-angle settings are checked with the polar (check_polar)")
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
            inertial_mass_kg,
            fixed_inertia,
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

    /// The same model with its strips summed by kernel variant `variant`, if this CPU can run
    /// it ([`KernelVariant::available`]). Every variant gives the same bits; the default is the
    /// widest.
    pub fn with_kernel_variant(mut self, variant: KernelVariant) -> Option<Self> {
        self.columns = self.columns.with_variant(variant)?;
        Some(self)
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
    pub fn evaluate<T: ModelNumber>(
        &self,
        condition: &FlightCondition,
        wingbeat: &Wingbeat<T>,
    ) -> Evaluation<T> {
        #[cfg(target_arch = "x86_64")]
        if T::HAS_DERIVATIVES && crate::strips::has_avx2_and_fma() {
            // SAFETY: the CPU has AVX2 and FMA (checked just above).
            return unsafe { self.evaluate_fma(condition, wingbeat) };
        }
        self.evaluate_with::<T, false>(condition, wingbeat, false, &mut [])
            .0
    }

    /// [`Model::evaluate`] compiled for AVX2 and FMA: the dual numbers' product rule is a
    /// `mul_add`, one instruction here and a slow libm call without FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn evaluate_fma<T: ModelNumber>(
        &self,
        condition: &FlightCondition,
        wingbeat: &Wingbeat<T>,
    ) -> Evaluation<T> {
        self.evaluate_with::<T, false>(condition, wingbeat, false, &mut [])
            .0
    }

    /// Evaluates one wingbeat with its energy budget (docs/model.md section 11). The
    /// evaluation is [`Model::evaluate`]'s to the bit; the budget costs the profile
    /// dissipation's sum in the strip kernel (already summed for distributed power).
    pub fn evaluate_with_budget(
        &self,
        condition: &FlightCondition,
        wingbeat: &Wingbeat<f64>,
    ) -> (Evaluation<f64>, EnergyBudget) {
        self.evaluate_with::<f64, false>(condition, wingbeat, true, &mut [])
    }

    /// One row per time step of the wingbeat (for plots), with the evaluation and its budget.
    /// The strips are summed by the all-dual reference loop, strip by strip, so the values
    /// agree with [`Model::evaluate`]'s to rounding.
    pub fn trace(&self, condition: &FlightCondition, wingbeat: &Wingbeat<f64>) -> Trace {
        let mut rows = vec![TraceRow::default(); self.settings.time_steps];
        let (evaluation, budget) =
            self.evaluate_with::<f64, true>(condition, wingbeat, true, &mut rows);
        Trace {
            evaluation,
            budget,
            rows,
        }
    }

    /// The evaluation and its budget (whose profile dissipation is NaN unless `profile` or
    /// distributed power summed it); with `TRACE`, one row per time step into `rows`.
    #[inline(always)]
    fn evaluate_with<T: ModelNumber, const TRACE: bool>(
        &self,
        condition: &FlightCondition,
        wingbeat: &Wingbeat<T>,
        profile: bool,
        rows: &mut [TraceRow],
    ) -> (Evaluation<T>, EnergyBudget) {
        let required = condition.required_force_n(&self.bird);
        let area = self.disc_area(wingbeat.elevation_amplitude);
        let speed = condition.speed_mps;
        let required_t = [T::constant(required[0]), T::constant(required[1])];
        let periodic = self.periodic_line(condition, wingbeat);
        let mut induced = self.mean_induced(speed, required_t, area, periodic);
        let mut iterations = 0;
        if self.settings.induced == InducedMode::Iterated {
            (induced, iterations) =
                self.iterate_induced(condition, wingbeat, induced, (area, periodic));
        }
        let pass = self.blade_pass::<T, TRACE>(condition, wingbeat, induced, profile, rows);
        let force = pass.mean_force.map(|f| f.re());
        let velocity = induced.map(|v| v.re());
        let budget = EnergyBudget {
            flight_power_w: speed * force[0],
            induced_power_w: pass
                .induced_power
                .unwrap_or_else(|| -(force[0] * velocity[0] + force[1] * velocity[1]) + pass.wake),
            profile_power_w: pass.profile,
            aerodynamic_work_w: pass.aerodynamic_work,
        };
        let evaluation = Evaluation {
            required_force_n: required,
            mean_force_n: pass.mean_force,
            induced_velocity_mps: induced,
            disc_area_m2: area,
            power_w: pass.power,
            aerodynamic_power_w: pass.aerodynamic_power,
            min_hand_clearance_m: pass.min_clearance,
            induced_iterations: iterations,
        };
        (evaluation, budget)
    }

    /// The uniform induced velocity of the wake that carries `force` (both wings, wind axes
    /// `[x, z]`): the swept disc's of area `area` (docs/model.md section 5), blended in forward
    /// flight with the periodic wake's ([`Model::periodic_line`]) where the model has it.
    #[inline(always)]
    fn mean_induced<T: ModelNumber>(
        &self,
        speed: f64,
        force: [T; 2],
        area: T,
        periodic: Option<(T, T)>,
    ) -> [T; 2] {
        let rho = self.bird.air_density_kgpm3;
        let disc = induced_velocity(force, area, speed, rho);
        let Some((line_area, share)) = periodic else {
            return disc;
        };
        let line = induced_velocity(force, line_area, speed, rho);
        [0, 1].map(|i| disc[i] + (line[i] - disc[i]) * share)
    }

    /// The periodic wake of a beat (`wake = "periodic"`, in forward flight): the area of the
    /// lifting line's circle of the full span over the fitted factor, so that its momentum
    /// balance charges the steady wing's induced power times the factor, and its share of the
    /// induced velocity ([`Model::advance_share`]). Once per evaluation: neither depends on the
    /// force the wake carries.
    #[inline(always)]
    fn periodic_line<T: ModelNumber>(
        &self,
        condition: &FlightCondition,
        wingbeat: &Wingbeat<T>,
    ) -> Option<(T, T)> {
        if self.settings.wake != WakeMode::Periodic || condition.speed_mps == 0.0 {
            return None;
        }
        let flight = PeriodicFlight::new(&self.bird, condition);
        let factor = flight
            .factor(wingbeat.frequency_hz, -wingbeat.stroke_plane)
            .factor;
        let circle_m2 = std::f64::consts::PI / 4.0 * flight.span_m * flight.span_m;
        Some((
            factor.recip() * circle_m2,
            self.advance_share(condition.speed_mps, wingbeat),
        ))
    }

    /// The actuator disc's area for elevation amplitude `elevation_amplitude` (docs/model.md
    /// section 5), m².
    #[inline(always)]
    pub(super) fn disc_area<T: crate::number::Number>(&self, elevation_amplitude: T) -> T {
        disc_area_m2(elevation_amplitude, self.bird.wing_length_m) * self.settings.disc_area_scale
    }

    /// The paper's procedure: the disc (of area `area`, with the periodic wake `periodic` where
    /// the model has it) carries the wings' own mean force. Fixed-point iteration from the
    /// required-force value, damped when a step does not shrink the change.
    #[inline(always)]
    fn iterate_induced<T: ModelNumber>(
        &self,
        condition: &FlightCondition,
        wingbeat: &Wingbeat<T>,
        start: [T; 2],
        (area, periodic): (T, Option<(T, T)>),
    ) -> ([T; 2], usize) {
        let mut induced = start;
        let mut damping = 1.0;
        let mut last_change = f64::INFINITY;
        let mut converged_at = None;
        for iteration in 1..=500 {
            let pass = self.blade_pass::<T, false>(condition, wingbeat, induced, false, &mut []);
            let next = self.mean_induced(condition.speed_mps, pass.mean_force, area, periodic);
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Gradient5;

    /// Every path of the evaluation on a small model (8 time steps, 20 strips: one whole block
    /// of the kernel and one part-filled, and with circumduction a hand segment): the value,
    /// budget, gradient, trace and reference passes agree. Small enough for Miri
    /// (`scripts/miri`), which checks the kernel's unsafe code on every path it takes here.
    #[test]
    fn a_small_model_agrees_through_every_path() {
        use crate::ReferenceGradient5;
        for (power, sigma_deg) in [(PowerMode::Point, 0.0), (PowerMode::Distributed, 20.0)] {
            let settings = ModelSettings {
                time_steps: 8,
                strips: 20,
                power,
                sigma_max_rad: f64::to_radians(sigma_deg),
                ..Default::default()
            };
            let model = Model::new(Bird::pigeon(), Polar::default_naca6409(), settings);
            let reference = model.clone().with_reference_strip_loop();
            let condition = FlightCondition::new(9.0, 20.0);
            let x = [6.3, 1.1, 0.9, -0.6, 0.4];
            let value = model.evaluate(&condition, &Wingbeat::from_array(x));
            let (with_budget, budget) =
                model.evaluate_with_budget(&condition, &Wingbeat::from_array(x));
            let gradient = model.evaluate(&condition, &Wingbeat::<Gradient5>::seeded(x));
            let traced = model.trace(&condition, &Wingbeat::from_array(x));
            let exact = reference.evaluate(&condition, &Wingbeat::<ReferenceGradient5>::seeded(x));
            assert_eq!(value.power_w.to_bits(), with_budget.power_w.to_bits());
            assert_eq!(value.power_w.to_bits(), gradient.power_w.re.to_bits());
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(1.0);
            assert!(close(value.power_w, traced.evaluation.power_w), "{power:?}");
            assert!(close(value.power_w, exact.power_w.re), "{power:?}");
            assert!(close(
                budget.aerodynamic_work_w,
                traced.budget.aerodynamic_work_w
            ));
            assert!(close(budget.profile_power_w, traced.budget.profile_power_w));
            for (fast, slow) in gradient.power_w.eps.iter().zip(exact.power_w.partials()) {
                assert!(
                    (fast - slow).abs() <= 1e-9 * slow.abs().max(1.0),
                    "{power:?}"
                );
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
                    let (plain, _) =
                        model.evaluate_with::<_, false>(&condition, &wingbeat, false, &mut []);
                    assert_eq!(
                        bits(&dispatched),
                        bits(&plain),
                        "{speed} m/s, {climb} deg, {x:?}"
                    );
                }
            }
        }
    }
}
