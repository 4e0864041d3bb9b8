//! The lifting-line wake (docs/model.md section 5, `wake = "lifting-line"`): in forward flight
//! the induced velocity of each instant comes from the wings' own projected span, not from the
//! disc they sweep, and it enters every strip's angle of attack.

use super::kinematics::{Beat, Step};
use super::lanes::{AIR_X, AIR_Z, EXT, F, PHI, PHI0, TAU, axpy};
use super::{Model, WakeMode, Wingbeat};
use crate::condition::FlightCondition;
use crate::dual::Dual;
use crate::number::Number;
use std::f64::consts::PI;

/// The least projected span, as a share of the two wings' full span `2·R`: the span is taken
/// as `sqrt(b² + b_min²)`, so that a wing raised to the vertical or folded to nothing has a
/// finite induced velocity (a smooth floor: an optimiser sees no kink).
pub(crate) const LEAST_SPAN_SHARE: f64 = 0.1;

/// The state of the lifting-line wake over one beat: the blend with the swept disc, the
/// induced velocity the wake has built up to the current step, and the induced power's sum.
pub(super) struct LiftingLine<T> {
    /// The lifting line's share `s = V²/(V² + (4·Phi·R·f)²)` of the induced velocity, the
    /// disc's `1 - s`.
    share: T,
    /// The freestream's x component `-V` in wind axes, m/s.
    freestream_x: f64,
    /// The disc's share of the induced velocity, `(1 - s)·v_disc` in wind axes `[x, z]`.
    disc_part: [T; 2],
    /// The lifting line's induced velocity at the current step, wind axes `[x, z]`.
    state: [T; 2],
    /// `2·R` and `(LEAST_SPAN_SHARE·2·R)²`.
    full_span_m: f64,
    least_span_squared: f64,
    rho: f64,
}

impl Model {
    /// The lifting-line wake of a beat, if the model has one and the bird moves forward
    /// (at `V = 0` its share is zero: the paper's disc, bit for bit). `disc` is the swept
    /// disc's induced velocity, `required` the force the flight condition requires (both
    /// wings, wind axes `[x, z]`), which starts the wake's state.
    #[inline(always)]
    pub(super) fn lifting_line<T: Number>(
        &self,
        condition: &FlightCondition,
        wingbeat: &Wingbeat<T>,
        disc: [T; 2],
    ) -> Option<LiftingLine<T>> {
        if self.settings.wake != WakeMode::LiftingLine || condition.speed_mps == 0.0 {
            return None;
        }
        let v = condition.speed_mps;
        let radius = self.bird.wing_length_m;
        let share = self.advance_share(v, wingbeat);
        let full_span_m = 2.0 * radius;
        let required = condition.required_force_n(&self.bird);
        let rho = self.bird.air_density_kgpm3;
        let mut wake = LiftingLine {
            share,
            freestream_x: -v,
            disc_part: disc.map(|d| d * (T::constant(1.0) - share)),
            state: [T::zero(), T::zero()],
            full_span_m,
            least_span_squared: (LEAST_SPAN_SHARE * full_span_m).powi(2),
            rho,
        };
        // The start: the required force through the span at mid-downstroke (the wing fully
        // extended at its mean elevation), at the air of the disc's induced velocity.
        let span = wingbeat.elevation_offset.sin_cos().1 * full_span_m;
        let air = [disc[0] - v, disc[1]];
        let speed = (air[0] * air[0] + air[1] * air[1]).sqrt();
        let per_force = wake.per_force(span, speed);
        wake.state = [per_force * (-required[0]), per_force * (-required[1])];
        Some(wake)
    }
}

impl Model {
    /// A forward-flight wake's share `s = J²/(1 + J²) = V²/(V² + (4·Phi·R·f)²)` of the induced
    /// velocity at `speed_mps`, the swept disc's `1 - s` (`J` the advance ratio: the flight
    /// speed over the wing tip's mean speed over the stroke plane, `4·Phi·R·f`).
    #[inline(always)]
    pub(super) fn advance_share<T: Number>(&self, speed_mps: f64, wingbeat: &Wingbeat<T>) -> T {
        let flapping =
            wingbeat.elevation_amplitude * wingbeat.frequency_hz * (4.0 * self.bird.wing_length_m);
        T::constant(speed_mps * speed_mps) / (flapping * flapping + speed_mps * speed_mps)
    }
}

impl<T: Number> LiftingLine<T> {
    /// The air at the wing, wind axes `[x, z]`: the freestream with `(1 - s)·v_disc + s·v_ll`.
    #[inline(always)]
    pub(super) fn air(&self) -> [T; 2] {
        [
            self.disc_part[0] + self.state[0] * self.share + self.freestream_x,
            self.disc_part[1] + self.state[1] * self.share,
        ]
    }

    /// `1/(2·rho·A·|U|)` for a lifting line of span `span_m`, `A = π·(b² + b_min²)/4`.
    #[inline(always)]
    fn per_force(&self, span_m: T, speed: T) -> T {
        let area = (span_m * span_m + self.least_span_squared) * (PI / 4.0);
        T::constant(1.0) / (area * speed * (2.0 * self.rho))
    }

    /// Moves the wake's state on after a step of extension `e` and elevation `phi` (as
    /// `(e, cos phi)`) whose one wing's force is `force` (wind axes `[x, z]`) at the air `air`
    /// ([`Self::air`]), the step `phase` radians of phase at the phase rate `rate`: the lifting
    /// line's momentum target `-F/(2·rho·A·|U|)` for both wings' `F` through the step's
    /// projected span `b = 2·R·e·cos phi`, approached as a first-order lag of Pitt and Peters'
    /// time constant `tau = 2·b/(3·π·|U|)` (implicit Euler: `v += dt/(tau + dt)·(target - v)`).
    #[inline(always)]
    pub(super) fn advance(
        &mut self,
        (e, cos_phi): (T, T),
        force: [T; 2],
        air: [T; 2],
        (rate, phase): (T, f64),
    ) {
        let dt = T::constant(phase) / rate;
        let span = e * cos_phi * self.full_span_m;
        let speed = (air[0] * air[0] + air[1] * air[1]).sqrt();
        let per_force = self.per_force(span, speed);
        let tau = (span * span + self.least_span_squared).sqrt() * (2.0 / (3.0 * PI)) / speed;
        let relax = dt / (tau + dt);
        for (state, f) in self.state.iter_mut().zip(force) {
            let target = -(f * 2.0 * per_force);
            *state += (target - *state) * relax;
        }
    }

    /// The induced velocity at the wing, wind axes `[x, z]` (the air less the freestream).
    #[inline(always)]
    pub(super) fn induced(&self, air: [T; 2]) -> [T; 2] {
        [air[0] - self.freestream_x, air[1]]
    }
}

/// `re` with slope `slope` in lane `index` alone.
#[inline(always)]
fn lane<const L: usize>(re: f64, index: usize, slope: f64) -> Dual<L> {
    let mut d = Dual::<L>::constant(re);
    d.eps[index] = slope;
    d
}

/// The lifting-line wake in a gradient pass (docs/model.md section 5): the generic
/// [`LiftingLine`] in numbers of the pass's own lanes, so that each step's air carries the
/// derivatives of the steps before it. A step's `AIR_X` and `AIR_Z` lanes, its partials in the
/// air at the wing, are chained with that air's lanes ([`LaneWake::rechain`]).
pub(super) struct LaneWake<const L: usize> {
    wake: LiftingLine<Dual<L>>,
    /// The current step's air at the wing, wind axes `[x, z]`.
    air: [Dual<L>; 2],
    /// The step's last node: its extension and `cos phi`, one wing's force, its phase rate.
    last: Option<((Dual<L>, Dual<L>), [Dual<L>; 2], Dual<L>)>,
    /// `-Σ f·v_i` over one wing's nodes, weighted.
    pub(super) induced_sum: f64,
}

impl<const L: usize> LaneWake<L> {
    /// The wake of a beat of values `values` and swept disc's induced velocity `induced`, if
    /// the model has one ([`Model::lifting_line`]).
    #[inline(always)]
    pub(super) fn new(
        model: &Model,
        condition: &FlightCondition,
        values: &Wingbeat<f64>,
        induced: [f64; 2],
    ) -> Option<Self> {
        let offset = if L > TAU {
            lane(values.elevation_offset, PHI0, 1.0)
        } else {
            Dual::constant(values.elevation_offset)
        };
        let wingbeat = Wingbeat {
            frequency_hz: lane(values.frequency_hz, F, 1.0),
            elevation_amplitude: lane(values.elevation_amplitude, PHI, 1.0),
            pronation_amplitude: Dual::constant(values.pronation_amplitude),
            stroke_plane: Dual::constant(values.stroke_plane),
            extension_amplitude: Dual::constant(values.extension_amplitude),
            elevation_offset: offset,
            pronation_offset: Dual::constant(values.pronation_offset),
            downstroke_share: Dual::constant(values.downstroke_share),
        };
        let disc = [lane(induced[0], AIR_X, 1.0), lane(induced[1], AIR_Z, 1.0)];
        let wake = model.lifting_line(condition, &wingbeat, disc)?;
        Some(Self {
            air: wake.air(),
            wake,
            last: None,
            induced_sum: 0.0,
        })
    }

    /// Starts a step: its air into the beat's values; the air `(x, z)` returned.
    #[inline(always)]
    pub(super) fn begin(&mut self, beat: &mut Beat<f64>) -> (f64, f64) {
        self.air = self.wake.air();
        (beat.air_wind_x, beat.air_wind_z) = (self.air[0].re, self.air[1].re);
        (beat.air_wind_x, beat.air_wind_z)
    }

    /// Chains a step quantity's partials in the air with the step's air's lanes.
    #[inline(always)]
    pub(super) fn rechain(&self, lanes: &mut [f64; L]) {
        let (x, z) = (lanes[AIR_X], lanes[AIR_Z]);
        lanes[AIR_X] = 0.0;
        lanes[AIR_Z] = 0.0;
        axpy(x, &self.air[0].eps, lanes);
        axpy(z, &self.air[1].eps, lanes);
    }

    /// Takes a node of weight `wt` in half `h`: its induced power (none in the run-in), and
    /// what moves the wake on; the step's slopes are those of `e` in E, of `cos phi` in Phi and
    /// its tau per f (`rho`).
    #[inline(always)]
    pub(super) fn take(
        &mut self,
        (beat, step, (d_e, d_cos_phi, rho)): (&Beat<f64>, &Step<f64>, (f64, f64, f64)),
        (force, d_force): ([f64; 3], &[[f64; L]; 3]),
        (wt, run_in): (f64, bool),
        h: usize,
    ) {
        if !run_in {
            let v = self.wake.induced(self.air);
            self.induced_sum -= (force[0] * v[0].re + force[2] * v[1].re) * wt;
        }
        let mut cos_phi = lane(step.cos_phi, PHI, d_cos_phi);
        let mut rate = lane(beat.omega[h], F, beat.omega_per_hz[h]);
        if L > TAU {
            cos_phi.eps[PHI0] = -step.sin_phi;
            rate.eps[TAU] = rho * beat.omega_per_hz[h];
        }
        let f = [0, 2].map(|i| Dual {
            re: force[i],
            eps: d_force[i],
        });
        self.last = Some(((lane(step.e, EXT, d_e), cos_phi), f, rate));
    }

    /// Ends a step of `phase` radians of phase ([`run_in_phase`]): the wake moves on by its
    /// time.
    #[inline(always)]
    pub(super) fn end(&mut self, phase: f64) {
        if let Some((geometry, f, rate)) = self.last.take() {
            self.wake.advance(geometry, f, self.air, (rate, phase));
        }
    }
}
