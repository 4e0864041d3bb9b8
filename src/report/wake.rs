//! The wake study (`wingbeat study wake`, docs/model.md section 5): the induced power of a set
//! of beats by the unsteady vortex lattice (`wingbeat_physics::vortex_lattice`), held beside
//! each wake model's for the same beat and the periodic wake's best beat at the frequency.
//!
//! The beats are the paper's optima (point power, the mean wake, level flight) with the
//! frequency fixed at 3, 5 and 8 Hz, at 10 and 15 m/s. Each wake model and the lattice give
//! the same kinematics a different mean force, and induced power goes as the square of the
//! lift, so every induced power is also given at the flight's required vertical force:
//! `P·(F_req,z/F̄z)²`. That scaling is the comparison the table draws.

use crate::optimise::{ProblemSpec, SolverSettings, Variable, solve_condition};
use std::fmt::Write;
use wingbeat_physics::periodic_wake::PeriodicFlight;
use wingbeat_physics::vortex_lattice;
use wingbeat_physics::{FlightCondition, Model, ModelSettings, WakeMode, Wingbeat};

/// The speeds of the study, m/s.
pub const SPEEDS_MPS: [f64; 2] = [10.0, 15.0];
/// The frequencies the beats are fixed at, Hz.
pub const FREQUENCIES_HZ: [f64; 3] = [3.0, 5.0, 8.0];
/// Strips per wing of the lattice's geometry (its spanwise panels are the strips' middles, the
/// root and the tip), and its panels along the chord.
pub const LATTICE_STRIPS: usize = 16;
/// Panels along the chord of the lattice.
pub const LATTICE_CHORDWISE: usize = 3;
/// Beats the lattice runs from its impulsive start (it averages the last).
pub const LATTICE_BEATS: usize = 2;
/// The most the bird moves in a lattice step, as a share of the mean chord.
///
/// These four are the coarser of two resolutions tried: at 24 strips, 4 panels along the
/// chord, 0.3 of a chord a step and 3 beats the induced power moves by -2% to +4% where the
/// advance ratio is at least 1 (docs/model.md section 5).
pub const LATTICE_CHORD_FRACTION: f64 = 0.5;

/// The least advance ratio at which the lattice runs: below it the wing passes through its
/// own wake, which a prescribed wake carried by the free stream does not follow (at 10 m/s and
/// 8 Hz, `J` 0.75, two resolutions gave 31 W and 10 W).
pub const LEAST_ADVANCE_RATIO: f64 = 1.0;

/// One wake model's induced power for a beat.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Induced {
    /// The induced power, W.
    pub power_w: f64,
    /// The mean vertical force it gives the beat, N.
    pub vertical_force_n: f64,
}

impl Induced {
    /// The induced power scaled to the vertical force `required_n`: `P·(F_req/F̄z)²`.
    pub fn at_force_w(&self, required_n: f64) -> f64 {
        self.power_w * (required_n / self.vertical_force_n).powi(2)
    }
}

/// The periodic wake's induced power by Klein Heerenbrink, Johansson & Hedenström (2015, Proc.
/// R. Soc. A 471:20140952; `wingbeat_physics::periodic_wake`, the fit `wake = "periodic"`
/// charges): the steady wing's induced power at the flight's required lift times their fitted
/// factor of the reduced frequency, the stroke plane's tilt and the thrust ratio. Their beats
/// have the amplitude of least induced power at that frequency and fold the upstroke to `cos`
/// of it, so this is the periodic wake's cost of the best beat at the frequency, not of the
/// beat in the row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicWake {
    /// The induced power at the flight's required force, W.
    pub power_w: f64,
    /// The reduced frequency `k_f`.
    pub reduced_frequency: f64,
    /// The thrust over the lift `T/L`.
    pub thrust_over_lift: f64,
    /// Whether `k_f`, `T/L` and the tilt are inside the fit's range (`1 ≤ k_f ≤ 6`,
    /// `T/L ≤ 0.3`, `0 ≤ phi ≤ 50°`); outside it the factor is continued as
    /// `wingbeat_physics::periodic_wake` says.
    pub inside: bool,
}

impl PeriodicWake {
    /// The periodic wake of a beat at `frequency_hz` whose stroke plane is tilted `tilt_rad`
    /// from the vertical, in `flight`.
    pub fn new(flight: &PeriodicFlight, frequency_hz: f64, tilt_rad: f64) -> Self {
        let fit = flight.factor(frequency_hz, tilt_rad);
        Self {
            power_w: fit.factor * flight.steady_induced_drag_n() * flight.speed_mps,
            reduced_frequency: fit.reduced_frequency,
            thrust_over_lift: fit.thrust_over_lift,
            inside: fit.inside,
        }
    }
}

/// One beat of the study.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Level flight at this speed, m/s.
    pub speed_mps: f64,
    /// The beat (the paper's optimum at this frequency).
    pub wingbeat: Wingbeat<f64>,
    /// Where the beat was solved, m/s: this speed, or the next one up where this speed has no
    /// feasible beat at the frequency (then the beat is flown here out of force balance).
    pub solved_at_mps: f64,
    /// The vertical force the flight requires, N.
    pub required_n: f64,
    /// The paper's disc of the mean force (`wake = "mean"`).
    pub disc: Induced,
    /// `wake = "time-resolved"`.
    pub time_resolved: Induced,
    /// `wake = "lifting-line"`.
    pub lifting_line: Induced,
    /// Klein Heerenbrink et al.'s periodic wake at this frequency.
    pub periodic: PeriodicWake,
    /// The unsteady vortex lattice, where its prescribed wake holds (an advance ratio of at
    /// least [`LEAST_ADVANCE_RATIO`]) and its answer stayed bounded (a mean force under ten
    /// times the weight).
    pub lattice: Option<Induced>,
    /// The lattice's mean force along the flight path, N (the model's beats give the body
    /// drag); NaN where it did not run.
    pub lattice_thrust_n: f64,
    /// The lattice's time steps per beat.
    pub lattice_steps: usize,
    /// The lattice's wall time for the beat, s.
    pub lattice_s: f64,
}

fn model(wake: WakeMode) -> Model {
    Model::new(
        wingbeat_physics::Bird::pigeon(),
        wingbeat_physics::Polar::default_naca6409(),
        ModelSettings {
            wake,
            ..Default::default()
        },
    )
}

/// The paper's optimum at `speed_mps` with the frequency fixed at `frequency_hz` (81 starts).
fn optimum_beat(speed_mps: f64, frequency_hz: f64, threads: usize) -> Option<Wingbeat<f64>> {
    let mut spec = ProblemSpec::default();
    spec.fixed[Variable::Frequency.index()] = Some(frequency_hz);
    let result = solve_condition(
        &model(WakeMode::Mean),
        FlightCondition::new(speed_mps, 0.0),
        &spec,
        &SolverSettings::default(),
        None,
        threads,
    );
    let global = result.global()?;
    Some(Wingbeat::from_array(
        Variable::ALL.map(|v| v.from_user(global.variables[v.index()])),
    ))
}

/// Whether a lattice run stayed bounded: a finite power and a mean force under ten times the
/// weight (a diverged run grows without bound).
fn bounded(lattice: &vortex_lattice::LatticeBeat, weight_n: f64) -> bool {
    let [x, z] = lattice.mean_force_n;
    lattice.induced_power_w.is_finite() && x.hypot(z) < 10.0 * weight_n
}

/// Runs the study, reporting each row to `progress` as it is done. Where a speed has no
/// feasible beat at a frequency (the paper's model at 10 m/s below 8 Hz), the next speed's
/// optimum at that frequency stands in.
pub fn study(threads: usize, progress: &mut dyn FnMut(&Row)) -> Vec<Row> {
    let mut rows = Vec::new();
    for (s, speed_mps) in SPEEDS_MPS.into_iter().enumerate() {
        let condition = FlightCondition::new(speed_mps, 0.0);
        for frequency_hz in FREQUENCIES_HZ {
            let Some((wingbeat, solved_at_mps)) = SPEEDS_MPS[s..]
                .iter()
                .find_map(|&at| Some((optimum_beat(at, frequency_hz, threads)?, at)))
            else {
                continue;
            };
            let of = |wake: WakeMode| {
                let (evaluation, budget) = model(wake).evaluate_with_budget(&condition, &wingbeat);
                Induced {
                    power_w: budget.induced_power_w,
                    vertical_force_n: evaluation.mean_force_n[1],
                }
            };
            let geometry = Model::new(
                wingbeat_physics::Bird::pigeon(),
                wingbeat_physics::Polar::default_naca6409(),
                ModelSettings::default().with_discretisation((400, LATTICE_STRIPS)),
            );
            let begin = std::time::Instant::now();
            let lattice = (advance_ratio(speed_mps, &wingbeat) >= LEAST_ADVANCE_RATIO).then(|| {
                vortex_lattice::beat(
                    &geometry,
                    speed_mps,
                    &wingbeat,
                    LATTICE_CHORDWISE,
                    LATTICE_BEATS,
                    LATTICE_CHORD_FRACTION,
                )
            });
            let bird = geometry.bird();
            let row_weight = bird.weight_n();
            let required = condition.required_force_n(bird);
            let flight = PeriodicFlight::new(bird, &condition);
            let periodic = PeriodicWake::new(&flight, frequency_hz, -wingbeat.stroke_plane);
            let row = Row {
                speed_mps,
                wingbeat,
                solved_at_mps,
                required_n: required[1],
                disc: of(WakeMode::Mean),
                time_resolved: of(WakeMode::TimeResolved),
                lifting_line: of(WakeMode::LiftingLine),
                periodic,
                lattice: lattice.filter(|l| bounded(l, row_weight)).map(|l| Induced {
                    power_w: l.induced_power_w,
                    vertical_force_n: l.mean_force_n[1],
                }),
                lattice_thrust_n: lattice.map_or(f64::NAN, |l| l.mean_force_n[0]),
                lattice_steps: lattice.map_or(0, |l| l.steps_per_beat),
                lattice_s: begin.elapsed().as_secs_f64(),
            };
            progress(&row);
            rows.push(row);
        }
    }
    rows
}

/// The advance ratio `J = V/(4·Phi·R·f)`: the flight speed over the wing tip's mean flapping
/// speed (docs/model.md section 5). Below about 1 the wing passes through its own wake, which a
/// prescribed wake carried by the free stream does not follow.
pub fn advance_ratio(speed_mps: f64, wingbeat: &Wingbeat<f64>) -> f64 {
    let length = wingbeat_physics::Bird::pigeon().wing_length_m;
    speed_mps / (4.0 * wingbeat.elevation_amplitude * length * wingbeat.frequency_hz)
}

/// The study as a Markdown table: each beat, and each model's induced power at the required
/// vertical force, with its own vertical force as a share of the required one.
pub fn markdown(rows: &[Row]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}",
        super::table_head(
            &[
                "speed",
                "beat",
                "J",
                "vortex lattice",
                "lifting-line wake",
                "periodic wake (afpt's best beat)",
                "time-resolved disc",
                "the paper's disc",
            ]
            .map(String::from)
        )
    );
    for row in rows {
        let cell = |induced: &Induced| {
            format!(
                "{:.3} W ({:.2})",
                induced.at_force_w(row.required_n),
                induced.vertical_force_n / row.required_n
            )
        };
        let b = &row.wingbeat;
        let solved = if row.solved_at_mps == row.speed_mps {
            String::new()
        } else {
            format!(" (the {} m/s optimum)", row.solved_at_mps)
        };
        let periodic = format!(
            "{:.3} W (k_f {:.2}{})",
            row.periodic.power_w,
            row.periodic.reduced_frequency,
            if row.periodic.inside {
                ""
            } else {
                ", outside its fit"
            }
        );
        let _ = writeln!(
            out,
            "| {} m/s | {:.0} Hz, Φ {:.0}°, E {:.2}{solved} | {:.2} | {} | {} | {periodic} | {} | {} |",
            row.speed_mps,
            b.frequency_hz,
            b.elevation_amplitude.to_degrees(),
            b.extension_amplitude,
            advance_ratio(row.speed_mps, b),
            row.lattice.as_ref().map_or(
                if advance_ratio(row.speed_mps, b) < LEAST_ADVANCE_RATIO {
                    "not run (J < 1)".to_string()
                } else {
                    "diverged".to_string()
                },
                cell
            ),
            cell(&row.lifting_line),
            cell(&row.time_resolved),
            cell(&row.disc),
        );
    }
    out
}
