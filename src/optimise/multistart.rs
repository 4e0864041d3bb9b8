//! Many starts per flight condition, the convergence test of docs/model.md section 8, and the
//! classification of converged runs into global, near-global and local optima.

use crate::optimise::balance::is_balanced;
use crate::optimise::infeasibility::{Infeasibility, certify};
use crate::optimise::problem::Feasibility;
use crate::optimise::slsqp::{Passes, Slsqp, SolverOutcome, SolverSettings, SolverStatus};
use crate::optimise::variables::{ProblemSpec, Variable};
use crate::optimise::wingbeat_problem::WingbeatProblem;
use rayon::prelude::*;
use serde::Serialize;
use wingbeat_physics::{EnergyBudget, FlightCondition, Model, VARIABLE_COUNT, Wingbeat};

/// Runs within this fraction of the global power are near-global.
pub const NEAR_GLOBAL_FRACTION: f64 = 0.05;

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RunReason {
    /// Solver success, force balance within tolerance, bounds hold.
    Converged,
    /// The solver stopped but the force balance (or the intersection constraint) does not hold.
    Infeasible,
    /// The evaluation limit was reached.
    IterationLimit,
    /// The model returned non-finite values.
    NonFinite,
    /// The solver gave up (for example `non_descent_direction`).
    SolverError,
    /// The final point is outside the bounds.
    OutOfBounds,
    /// The computation panicked (a bug); the detail holds the panic message.
    Panic,
}

impl RunReason {
    /// The name stored in the database and printed.
    pub fn name(self) -> &'static str {
        match self {
            Self::Converged => "converged",
            Self::Infeasible => "infeasible",
            Self::IterationLimit => "iteration_limit",
            Self::NonFinite => "non_finite",
            Self::SolverError => "solver_error",
            Self::OutOfBounds => "out_of_bounds",
            Self::Panic => "panic",
        }
    }
}

/// Global, near-global (within 5% of the global power) or local.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OptimumClass {
    /// The lowest power of the condition.
    Global,
    /// Within 5% of it.
    NearGlobal,
    /// The rest.
    #[default]
    Local,
}

/// A class name that is none of [`OptimumClass::EVERY`]'s (a row written by another version).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{0}` is not a class of optimum (global, near_global or local)")]
pub struct UnknownClass(pub String);

impl OptimumClass {
    /// Every class, best first.
    pub const EVERY: [Self; 3] = [Self::Global, Self::NearGlobal, Self::Local];

    /// Global or near-global (the paper's black dots).
    pub fn is_near_global(self) -> bool {
        self != Self::Local
    }

    /// The name stored and printed.
    pub fn name(self) -> &'static str {
        match self {
            Self::Global => "global",
            Self::NearGlobal => "near_global",
            Self::Local => "local",
        }
    }
}

impl std::fmt::Display for OptimumClass {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for OptimumClass {
    type Err = UnknownClass;
    fn from_str(name: &str) -> Result<Self, UnknownClass> {
        Self::EVERY
            .into_iter()
            .find(|c| c.name() == name)
            .ok_or_else(|| UnknownClass(name.to_string()))
    }
}

impl TryFrom<String> for OptimumClass {
    type Error = UnknownClass;
    fn try_from(name: String) -> Result<Self, UnknownClass> {
        name.parse()
    }
}

/// One start's run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunResult {
    /// Index in the start grid.
    pub start_index: usize,
    /// Start point, user units `(f Hz, Phi deg, Theta deg, gamma deg, E, Phi0 deg,
    /// Theta0 deg, tau)` (written as the paper's five alone while the asymmetry is the
    /// paper's).
    #[serde(with = "crate::optimise::variables::eight::values")]
    pub start: [f64; VARIABLE_COUNT],
    /// Whether the run converged (docs/model.md section 8).
    pub converged: bool,
    /// Why it ended.
    pub reason: RunReason,
    /// Detail from the solver (for example `non_descent_direction`), empty otherwise.
    pub detail: String,
    /// Final point, user units (written like `start`).
    #[serde(with = "crate::optimise::variables::eight::values")]
    pub variables: [f64; VARIABLE_COUNT],
    /// Mean power at the final point, W.
    pub power_w: f64,
    /// Mean force minus required force `[x, z]`, N.
    pub residual_n: [f64; 2],
    /// Smallest hand clearance from the mid-plane, m.
    pub min_hand_clearance_m: f64,
    /// The energy budget at the final point (docs/model.md section 11).
    pub energy: EnergyBudget,
    /// SQP iterations, over every run of this start (phase-one runs included).
    pub iterations: usize,
    /// Points the model was evaluated at, over every run of this start (with the final check
    /// of each run).
    pub evaluations: usize,
    /// The model's value passes among them, and its gradient passes (a point can take one of
    /// each; docs/optimiser.md).
    pub passes: Passes,
    /// Runs after the first (see [`solve_start`]).
    pub restarts: usize,
    /// For a start that did not converge: the bounds the force balance needs crossed, where
    /// the least-squares search from its final point finds it cannot be met within them.
    pub infeasibility: Option<Infeasibility>,
}

/// Runs one start: a first SLSQP run from the start point (moved by the settings'
/// perturbation, if any), the paper's method. While the run has not converged, up to
/// `settings.restarts` more: each takes the last run's final point, pulled halfway toward the
/// centre of the box (odd restarts) or mirrored through the centre and pulled likewise (even
/// ones), searches from there for a feasible point with no objective (phase one,
/// [`Feasibility`]), and minimises power from that point.
///
/// Failed runs stop in corners of the box where several bounds are active and the force balance
/// cannot be met (docs/optimiser.md); a run that starts feasible rarely falls back into one.
/// Deterministic: the result depends only on the inputs.
pub fn solve_start(
    model: &Model,
    condition: FlightCondition,
    spec: &ProblemSpec,
    settings: &SolverSettings,
    start_index: usize,
) -> RunResult {
    solve_start_at(
        model,
        condition,
        spec,
        settings,
        start_index,
        spec.start_point(start_index),
    )
}

/// [`solve_start`] from a given start point (user units, in the order of [`Variable::EVERY`];
/// fixed variables take their fixed values, free ones are clamped into their bounds), recorded
/// as start `start_index`: the continuation design's seeded starts.
pub fn solve_start_at(
    model: &Model,
    condition: FlightCondition,
    spec: &ProblemSpec,
    settings: &SolverSettings,
    start_index: usize,
    start: [f64; VARIABLE_COUNT],
) -> RunResult {
    let problem = WingbeatProblem::new(model, condition, spec);
    let start_user = Variable::EVERY.map(|v| {
        let i = v.index();
        spec.fixed[i].unwrap_or(start[i].clamp(spec.lower[i], spec.upper[i]))
    });
    let start_internal = Variable::EVERY.map(|v| v.from_user(start_user[v.index()]));
    let mut x = problem.scaled(&start_internal);
    if settings.perturbation > 0 {
        perturb(&mut x, start_index, settings.perturbation);
    }
    let solver = Slsqp::new(*settings);
    let (mut iterations, mut evaluations) = (0, 0);
    let mut passes = Passes::default();
    let mut restarts = 0;
    loop {
        let outcome = solver.minimise(&problem, &x);
        iterations += outcome.iterations;
        // The run's evaluations and the final check's value pass.
        evaluations += outcome.evaluations + 1;
        passes += outcome.passes;
        passes.value += 1;
        let run = judge(model, condition, spec, &problem, &outcome);
        if run.reason == RunReason::Converged || restarts >= settings.restarts as usize {
            // A start that failed for good: can the force balance be met near where it ended?
            let infeasibility = match run.reason {
                RunReason::Infeasible | RunReason::SolverError | RunReason::IterationLimit => {
                    let (certificate, spent, spent_passes) =
                        certify(&problem, spec, settings, &outcome.x);
                    evaluations += spent;
                    passes += spent_passes;
                    certificate
                }
                _ => None,
            };
            return RunResult {
                start_index,
                start: start_user,
                converged: run.reason == RunReason::Converged,
                reason: run.reason,
                detail: run.detail,
                variables: run.variables,
                power_w: run.power_w,
                residual_n: run.residual_n,
                min_hand_clearance_m: run.min_hand_clearance_m,
                energy: run.energy,
                iterations,
                evaluations,
                passes,
                restarts,
                infeasibility,
            };
        }
        restarts += 1;
        // Odd restarts pull the final point halfway to the centre of the box; even ones start
        // from its mirror image through the centre, pulled likewise (a corner that traps
        // twice is left for the opposite one).
        let mirror = restarts % 2 == 0;
        x = outcome
            .x
            .iter()
            .map(|&v| {
                let v = v.clamp(0.0, 1.0);
                0.5 * if mirror { 1.0 - v } else { v } + 0.25
            })
            .collect();
        // Phase one: find a feasible point near there with no objective pulling toward the
        // infeasible corner, then minimise power from it.
        let phase_one = solver.minimise(&Feasibility(&problem), &x);
        evaluations += phase_one.evaluations;
        passes += phase_one.passes;
        iterations += phase_one.iterations;
        x = phase_one.x;
    }
}

impl RunResult {
    /// The record of a start whose computation panicked: not converged, no optimum, the panic
    /// message as its detail (so that a sweep goes on and the job can be retried).
    pub fn panicked(spec: &ProblemSpec, start_index: usize, message: String) -> Self {
        Self {
            start_index,
            start: spec.start_point(start_index),
            converged: false,
            reason: RunReason::Panic,
            detail: message,
            variables: [f64::NAN; VARIABLE_COUNT],
            power_w: f64::NAN,
            residual_n: [f64::NAN; 2],
            min_hand_clearance_m: f64::NAN,
            energy: EnergyBudget::unknown(),
            iterations: 0,
            evaluations: 0,
            passes: Passes::default(),
            restarts: 0,
            infeasibility: None,
        }
    }
}

/// The verdict on one solver run, by docs/model.md section 8's definition.
struct Verdict {
    reason: RunReason,
    detail: String,
    /// The final point, user units.
    variables: [f64; VARIABLE_COUNT],
    power_w: f64,
    residual_n: [f64; 2],
    min_hand_clearance_m: f64,
    energy: EnergyBudget,
}

fn judge(
    model: &Model,
    condition: FlightCondition,
    spec: &ProblemSpec,
    problem: &WingbeatProblem,
    outcome: &SolverOutcome,
) -> Verdict {
    let internal = problem.physical(&outcome.x);
    // The same evaluation as the solver's value pass (the same bits), with its budget.
    let (ev, energy) = model.evaluate_with_budget(&condition, &Wingbeat::from_variables(internal));
    let residual = ev.residual_n();
    let weight = problem.weight_n();
    let balanced = is_balanced(residual.iter().map(|r| r / weight));
    let clear = !spec.intersection || ev.min_hand_clearance_m >= -1e-6 * model.bird().wing_length_m;
    let in_bounds = outcome.x.iter().all(|&s| (-1e-9..=1.0 + 1e-9).contains(&s));
    let finite = ev.power_w.is_finite() && residual.iter().all(|r| r.is_finite());
    let (reason, detail) = match outcome.status {
        SolverStatus::NonFinite => (RunReason::NonFinite, String::new()),
        _ if !finite => (RunReason::NonFinite, String::new()),
        SolverStatus::EvaluationLimit => (RunReason::IterationLimit, String::new()),
        SolverStatus::Failure(why) => (RunReason::SolverError, why.to_string()),
        SolverStatus::Success if !in_bounds => (RunReason::OutOfBounds, String::new()),
        SolverStatus::Success if !(balanced && clear) => (RunReason::Infeasible, String::new()),
        SolverStatus::Success => (RunReason::Converged, String::new()),
    };
    Verdict {
        reason,
        detail,
        variables: Variable::EVERY.map(|v| v.to_user(internal[v.index()])),
        power_w: ev.power_w,
        residual_n: residual,
        min_hand_clearance_m: ev.min_hand_clearance_m,
        energy,
    }
}

/// Moves a scaled start point by the `k`-th deterministic offset of start `start_index`: each
/// coordinate by up to ±0.2 of its range (splitmix64 of the pair, so no state and no crate),
/// reflected back into the box.
pub fn perturb(x: &mut [f64], start_index: usize, k: u32) {
    let mut state = (start_index as u64) << 32 ^ u64::from(k);
    for v in x.iter_mut() {
        let z = splitmix64(state);
        state = state.wrapping_add(SPLITMIX_GAMMA);
        let unit = (z >> 11) as f64 / (1u64 << 53) as f64;
        let moved = *v + 0.4 * (unit - 0.5);
        *v = if moved < 0.0 {
            -moved
        } else if moved > 1.0 {
            2.0 - moved
        } else {
            moved
        };
    }
}

/// splitmix64's increment (Steele, Lea & Flood 2014).
const SPLITMIX_GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// splitmix64's output for the generator state `state`: the next state's mix, a value whose
/// bits are unrelated to those of neighbouring states (no generator to carry, no crate).
pub fn splitmix64(state: u64) -> u64 {
    let mut z = state.wrapping_add(SPLITMIX_GAMMA);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A distinct optimum: converged runs that reached the same point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Optimum {
    /// Position (in the condition's run list) of the lowest-power run of the group.
    pub representative: usize,
    /// Number of runs that reached it.
    pub count: usize,
    /// Its class.
    pub class: OptimumClass,
    /// Its power, W.
    pub power_w: f64,
}

/// The class of each converged run (`None` for the others), from the powers of one condition.
pub fn classify(powers: &[Option<f64>]) -> Vec<Option<OptimumClass>> {
    let global = powers
        .iter()
        .flatten()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let mut global_taken = false;
    powers
        .iter()
        .map(|p| {
            p.map(|p| {
                if p == global && !global_taken {
                    global_taken = true;
                    OptimumClass::Global
                } else if p <= global * (1.0 + NEAR_GLOBAL_FRACTION) {
                    OptimumClass::NearGlobal
                } else {
                    OptimumClass::Local
                }
            })
        })
        .collect()
}

/// Whether two runs reached the same optimum: variables within 0.1% of the bounds' widths and
/// power within 1e-5 relative.
pub fn same_optimum(a: &RunResult, b: &RunResult, spec: &ProblemSpec) -> bool {
    same_point((&a.variables, a.power_w), (&b.variables, b.power_w), spec)
}

/// [`same_optimum`] of two optima given by their variables (user units, in the order of
/// `Variable::EVERY`) and power: the one rule, for stored solutions as for runs.
pub fn same_point(
    (a, a_power_w): (&[f64; VARIABLE_COUNT], f64),
    (b, b_power_w): (&[f64; VARIABLE_COUNT], f64),
    spec: &ProblemSpec,
) -> bool {
    let close_power = (a_power_w - b_power_w).abs() <= 1e-5 * a_power_w.abs().max(b_power_w.abs());
    close_power
        && Variable::EVERY.iter().all(|v| {
            let i = v.index();
            let width = (spec.upper[i] - spec.lower[i]).max(1e-12);
            (a[i] - b[i]).abs() <= 1e-3 * width
        })
}

/// Everything solved at one flight condition.
#[derive(Debug, Clone, Serialize)]
pub struct ConditionResult {
    /// Flight speed, m/s.
    pub speed_mps: f64,
    /// Climb angle, degrees.
    pub climb_deg: f64,
    /// Every run, in start order.
    pub runs: Vec<RunResult>,
    /// Class of each run (converged runs only).
    pub classes: Vec<Option<OptimumClass>>,
    /// Distinct optima, lowest power first.
    pub optima: Vec<Optimum>,
    /// Wall time of the whole condition, s.
    pub wall_time_s: f64,
}

impl ConditionResult {
    /// The points evaluated and the model passes taken over every start.
    pub fn work(&self) -> (usize, Passes) {
        let mut passes = Passes::default();
        for run in &self.runs {
            passes += run.passes;
        }
        (self.runs.iter().map(|r| r.evaluations).sum(), passes)
    }

    /// The global run, if any run converged.
    pub fn global(&self) -> Option<&RunResult> {
        self.classes
            .iter()
            .position(|c| *c == Some(OptimumClass::Global))
            .map(|i| &self.runs[i])
    }

    /// Counts of runs that did not converge, by reason.
    pub fn failures(&self) -> Vec<(RunReason, usize)> {
        let mut counts: Vec<(RunReason, usize)> = Vec::new();
        for run in self.runs.iter().filter(|r| !r.converged) {
            match counts.iter_mut().find(|(reason, _)| *reason == run.reason) {
                Some((_, n)) => *n += 1,
                None => counts.push((run.reason, 1)),
            }
        }
        counts
    }
}

/// Groups converged runs into distinct optima, lowest power first.
pub fn group_optima(
    runs: &[RunResult],
    classes: &[Option<OptimumClass>],
    spec: &ProblemSpec,
) -> Vec<Optimum> {
    let mut order: Vec<usize> = (0..runs.len()).filter(|&i| runs[i].converged).collect();
    order.sort_by(|&a, &b| runs[a].power_w.total_cmp(&runs[b].power_w).then(a.cmp(&b)));
    let mut optima: Vec<Optimum> = Vec::new();
    for i in order {
        match optima
            .iter_mut()
            .find(|o| same_optimum(&runs[o.representative], &runs[i], spec))
        {
            Some(o) => o.count += 1,
            None => optima.push(Optimum {
                representative: i,
                count: 1,
                class: classes[i].unwrap_or(OptimumClass::Local),
                power_w: runs[i].power_w,
            }),
        }
    }
    optima
}

/// Solves every start (or the listed ones) of one condition on a pool of `threads` threads.
/// The result does not depend on the number of threads.
pub fn solve_condition(
    model: &Model,
    condition: FlightCondition,
    spec: &ProblemSpec,
    settings: &SolverSettings,
    starts: Option<&[usize]>,
    threads: usize,
) -> ConditionResult {
    let never = std::sync::atomic::AtomicBool::new(false);
    let counts = StartCounts::default();
    solve_condition_until(
        model, condition, spec, settings, starts, threads, &never, &counts,
    )
    .expect("never stopped")
}

/// Starts finished so far, converged and not, counted as they finish (for progress).
#[derive(Debug, Default)]
pub struct StartCounts {
    /// Starts that converged.
    pub converged: std::sync::atomic::AtomicU64,
    /// Starts that did not.
    pub failed: std::sync::atomic::AtomicU64,
}

/// [`solve_condition`] that stops when `stop` is set: the starts not yet begun are skipped and
/// the result is `None` (a caller that is interrupted, such as a Python session on Ctrl-C).
/// Each start adds itself to `counts` as it finishes.
#[allow(clippy::too_many_arguments)]
pub fn solve_condition_until(
    model: &Model,
    condition: FlightCondition,
    spec: &ProblemSpec,
    settings: &SolverSettings,
    starts: Option<&[usize]>,
    threads: usize,
    stop: &std::sync::atomic::AtomicBool,
    counts: &StartCounts,
) -> Option<ConditionResult> {
    use std::sync::atomic::Ordering;
    let begin = std::time::Instant::now();
    let indices: Vec<usize> = match starts {
        Some(list) => list.to_vec(),
        None => (0..spec.start_count()).collect(),
    };
    let runs = solve_each(&indices, threads, stop, counts, |i| {
        solve_start(model, condition, spec, settings, i)
    });
    let runs = runs.filter(|_| !stop.load(Ordering::Relaxed))?;
    Some(condition_result(condition, runs, spec, begin))
}

/// Solves one condition from the given start points (user units), start `i` from
/// `starts[i]` (each by [`solve_start_at`]), on a pool of `threads` threads: the continuation
/// design's seeded starts. The result does not depend on the number of threads.
pub fn solve_condition_at(
    model: &Model,
    condition: FlightCondition,
    spec: &ProblemSpec,
    settings: &SolverSettings,
    starts: &[[f64; VARIABLE_COUNT]],
    threads: usize,
) -> ConditionResult {
    let begin = std::time::Instant::now();
    let never = std::sync::atomic::AtomicBool::new(false);
    let indices: Vec<usize> = (0..starts.len()).collect();
    let runs = solve_each(&indices, threads, &never, &StartCounts::default(), |i| {
        solve_start_at(model, condition, spec, settings, i, starts[i])
    })
    .expect("never stopped");
    condition_result(condition, runs, spec, begin)
}

/// Runs `solve` for every index on a pool of `threads` threads, in index order, counting each
/// as it finishes; `None` when `stop` was set before every run began.
fn solve_each(
    indices: &[usize],
    threads: usize,
    stop: &std::sync::atomic::AtomicBool,
    counts: &StartCounts,
    solve: impl Fn(usize) -> RunResult + Sync,
) -> Option<Vec<RunResult>> {
    use std::sync::atomic::Ordering;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .expect("thread pool");
    pool.install(|| {
        indices
            .par_iter()
            .map(|&i| {
                (!stop.load(Ordering::Relaxed)).then(|| {
                    let run = solve(i);
                    let count = if run.converged {
                        &counts.converged
                    } else {
                        &counts.failed
                    };
                    count.fetch_add(1, Ordering::Relaxed);
                    run
                })
            })
            .collect()
    })
}

/// A condition's runs classed and grouped into optima, timed from `begin`.
pub fn condition_result(
    condition: FlightCondition,
    runs: Vec<RunResult>,
    spec: &ProblemSpec,
    begin: std::time::Instant,
) -> ConditionResult {
    let classes = classify(
        &runs
            .iter()
            .map(|r| r.converged.then_some(r.power_w))
            .collect::<Vec<_>>(),
    );
    let optima = group_optima(&runs, &classes, spec);
    ConditionResult {
        speed_mps: condition.speed_mps,
        climb_deg: condition.climb_deg(),
        runs,
        classes,
        optima,
        wall_time_s: begin.elapsed().as_secs_f64(),
    }
}
