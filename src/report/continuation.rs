//! The continuation study (`wingbeat study continuation`, docs/optimiser.md "Continuation"):
//! every condition of a speed by climb grid solved with the full design and with the
//! continuation design, their global optima and their evaluations side by side.

use crate::optimise::multistart::{condition_result, solve_start_at};
use crate::optimise::{ConditionResult, ProblemSpec, SolverSettings, solve_condition};
use crate::optimise::{probe, solve_condition_at};
use crate::sweep::continuation::{
    ContinuationDesign, ContinuationStarts, Lattice, ParentOptima, Switch, seeded_settings, starts,
};
use std::collections::HashMap;
use std::fmt::Write;
use wingbeat_physics::{FlightCondition, Model};

/// Two designs reach the same global optimum when their powers agree to this, relative.
pub const SAME_POWER: f64 = 1e-6;

/// The study's grid: every speed with every climb angle (the climbs at 0 m/s are one hover).
#[derive(Debug, Clone, PartialEq)]
pub struct StudyGrid {
    /// Flight speeds, m/s, increasing.
    pub speeds_mps: Vec<f64>,
    /// Climb angles, degrees, increasing.
    pub climbs_deg: Vec<f64>,
}

impl StudyGrid {
    /// `(from, to, step)` on each axis, as a sweep file's `{ from, to, step }` reads
    /// ([`crate::sweep::file::stepped`]).
    pub fn stepped(speed: (f64, f64, f64), climb: (f64, f64, f64)) -> Self {
        let axis = |(from, to, step)| crate::sweep::file::stepped(from, to, step);
        Self {
            speeds_mps: axis(speed),
            climbs_deg: axis(climb),
        }
    }

    /// The condition a grid point names: at 0 m/s every climb is the hover, at climb 0.
    fn condition(&self, point: &[usize]) -> (u64, u64) {
        let speed = self.speeds_mps[point[0]];
        let climb = if speed == 0.0 {
            0.0
        } else {
            self.climbs_deg[point[1]]
        };
        (speed.to_bits(), climb.to_bits())
    }
}

/// How the continuation design started one condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// The full design (the coarsest lattice).
    Full,
    /// The parents' optima and space-filling points, at a mode switch or not.
    Seeded(Option<Switch>),
    /// Space-filling points alone (no parent converged).
    PresumedInfeasible,
}

impl Kind {
    /// The name printed.
    pub fn name(self) -> &'static str {
        match self {
            Self::Full => "coarse, full design",
            Self::Seeded(None) => "seeded",
            Self::Seeded(Some(switch)) => switch.name(),
            Self::PresumedInfeasible => "presumed infeasible",
        }
    }
}

/// One design's result at one condition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// The global optimum's power, W (none where no start converged).
    pub power_w: Option<f64>,
    /// Starts solved.
    pub starts: usize,
    /// Points evaluated over every start.
    pub evaluations: usize,
    /// Wall time, s.
    pub wall_time_s: f64,
}

impl Outcome {
    /// The global power as printed: `16.40922 W`, or `none`.
    pub fn watts(&self) -> String {
        self.power_w
            .map_or("none".to_string(), |p| format!("{p:.5} W"))
    }

    fn of(result: &ConditionResult) -> Self {
        Self {
            power_w: result.global().map(|g| g.power_w),
            starts: result.runs.len(),
            evaluations: result.work().0,
            wall_time_s: result.wall_time_s,
        }
    }
}

/// One condition of the study.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Flight speed, m/s.
    pub speed_mps: f64,
    /// Climb angle, degrees.
    pub climb_deg: f64,
    /// Its continuation level (0 the coarsest).
    pub level: usize,
    /// How the continuation started it.
    pub kind: Kind,
    /// Seeds among its starts.
    pub seeds: usize,
    /// The full design's result.
    pub full: Outcome,
    /// The continuation design's.
    pub continuation: Outcome,
}

impl Row {
    /// The continuation's global power relative to the full design's, less one (none where
    /// either has no optimum).
    pub fn gap(&self) -> Option<f64> {
        Some(self.continuation.power_w? / self.full.power_w? - 1.0)
    }

    /// Whether the continuation reached the full design's global optimum (or, like it, none).
    pub fn same(&self) -> bool {
        match (self.full.power_w, self.continuation.power_w) {
            (None, None) => true,
            (Some(_), Some(_)) => self.gap().is_some_and(|g| g.abs() <= SAME_POWER),
            _ => false,
        }
    }
}

/// What the study solves with: the pigeon's default model and problem, the default solver for
/// the full design, and at most one restart for a seeded start.
struct Solving {
    model: Model,
    spec: ProblemSpec,
    settings: SolverSettings,
    seeded_settings: SolverSettings,
    threads: usize,
}

/// A condition as the continuation solved it.
struct Continued {
    kind: Kind,
    seeds: usize,
    result: ConditionResult,
    outcome: Outcome,
}

impl Solving {
    fn new(model: Model, threads: usize) -> Self {
        let settings = SolverSettings::default();
        Self {
            model,
            spec: ProblemSpec::default(),
            settings,
            seeded_settings: seeded_settings(&settings),
            threads,
        }
    }

    fn full(&self, condition: FlightCondition) -> ConditionResult {
        solve_condition(
            &self.model,
            condition,
            &self.spec,
            &self.settings,
            None,
            self.threads,
        )
    }

    /// One condition by the continuation design from `starts`; `reference` is its full
    /// design's result, taken where the design takes the full design.
    fn continued(
        &self,
        condition: FlightCondition,
        starts: ContinuationStarts,
        reference: &ConditionResult,
    ) -> Continued {
        let begin = std::time::Instant::now();
        let solve = |points: &[_]| {
            let (model, spec, settings) = (&self.model, &self.spec, &self.seeded_settings);
            solve_condition_at(model, condition, spec, settings, points, self.threads)
        };
        let (kind, seeds, mut result) = match starts {
            ContinuationStarts::Full => {
                let outcome = Outcome::of(reference);
                return Continued {
                    kind: Kind::Full,
                    seeds: 0,
                    result: reference.clone(),
                    outcome,
                };
            }
            ContinuationStarts::Seeded {
                points,
                seeds,
                switch,
            } => (Kind::Seeded(switch), seeds, solve(&points)),
            ContinuationStarts::PresumedInfeasible(points) => {
                (Kind::PresumedInfeasible, 0, solve(&points))
            }
        };
        // Starts, evaluations and time spent beyond `result`'s runs.
        let (mut extra_starts, mut extra_evaluations, mut extra_s) = (0, 0, 0.0);
        if result.global().is_none() {
            // No seeded start converged: the condition's own probe decides. Where it meets the
            // force balance, one start from there; should that fail too, the full design.
            let found = probe(&self.model, condition, &self.spec, &self.settings);
            extra_evaluations += found.evaluations;
            if let Some(at) = found.balanced_at {
                let mut runs = result.runs.clone();
                runs.push(solve_start_at(
                    &self.model,
                    condition,
                    &self.spec,
                    &self.seeded_settings,
                    runs.len(),
                    at,
                ));
                result = condition_result(condition, runs, &self.spec, begin);
                if result.global().is_none() {
                    extra_starts += result.runs.len();
                    extra_evaluations += result.work().0;
                    extra_s = reference.wall_time_s;
                    result = reference.clone();
                }
            }
        }
        let solved = Outcome::of(&result);
        let outcome = Outcome {
            starts: solved.starts + extra_starts,
            evaluations: solved.evaluations + extra_evaluations,
            wall_time_s: begin.elapsed().as_secs_f64() + extra_s,
            ..solved
        };
        Continued {
            kind,
            seeds,
            result,
            outcome,
        }
    }
}

/// Solves every condition of `grid` with the full design (the paper's 243-start grid) and with
/// `design`, reporting each row to `progress` as it is done. The continuation reuses the full
/// design's result where it takes the full design (the same solve, deterministic).
pub fn study(
    grid: &StudyGrid,
    design: &ContinuationDesign,
    threads: usize,
    progress: &mut dyn FnMut(&Row),
) -> Vec<Row> {
    study_with(Model::pigeon(), grid, design, threads, progress)
}

/// [`study`] of `model` (the default problem and solver).
pub fn study_with(
    model: Model,
    grid: &StudyGrid,
    design: &ContinuationDesign,
    threads: usize,
    progress: &mut dyn FnMut(&Row),
) -> Vec<Row> {
    let solving = Solving::new(model, threads);
    let lattice = Lattice::new(
        vec![grid.speeds_mps.len(), grid.climbs_deg.len()],
        design.stride,
    );
    let mut continued: HashMap<(u64, u64), ConditionResult> = HashMap::new();
    let mut rows = Vec::new();
    for level in lattice.levels() {
        for index in level {
            let point = lattice.point(index);
            let key = grid.condition(&point);
            if continued.contains_key(&key) {
                continue; // another climb angle of the hover
            }
            let condition = FlightCondition::new(f64::from_bits(key.0), f64::from_bits(key.1));
            let reference = solving.full(condition);
            let parents: Vec<ParentOptima> = lattice
                .parents(&point)
                .iter()
                .map(|&p| {
                    parent_optima(
                        &continued[&grid.condition(&lattice.point(p))],
                        &solving.spec,
                    )
                })
                .collect();
            let starts = starts(design, &solving.spec, index, &parents);
            let done = solving.continued(condition, starts, &reference);
            let row = Row {
                speed_mps: condition.speed_mps,
                climb_deg: condition.climb_deg(),
                level: lattice.level(&point),
                kind: done.kind,
                seeds: done.seeds,
                full: Outcome::of(&reference),
                continuation: done.outcome,
            };
            progress(&row);
            rows.push(row);
            continued.insert(key, done.result);
        }
    }
    rows.sort_by(|a, b| {
        (a.speed_mps, a.climb_deg)
            .partial_cmp(&(b.speed_mps, b.climb_deg))
            .expect("finite")
    });
    rows
}

/// A solved condition's distinct optima, lowest power first, as a parent's.
fn parent_optima(result: &ConditionResult, spec: &ProblemSpec) -> ParentOptima {
    let converged: Vec<_> = result
        .runs
        .iter()
        .filter(|r| r.converged)
        .map(|r| (r.variables, r.power_w))
        .collect();
    ParentOptima::of_converged(&converged, spec)
}

/// The study as Markdown: the summary, every miss, and the starts by kind.
pub fn markdown(grid: &StudyGrid, design: &ContinuationDesign, rows: &[Row]) -> String {
    let mut out = String::new();
    let same = rows.iter().filter(|r| r.same()).count();
    let (full_eval, cont_eval) = sums(rows, |_| true, |o| o.evaluations);
    let (full_feasible, cont_feasible) =
        sums(rows, |r| r.full.power_w.is_some(), |o| o.evaluations);
    let (full_starts, cont_starts) = sums(rows, |_| true, |o| o.starts);
    let wall = |pick: fn(&Row) -> f64| rows.iter().map(pick).sum::<f64>();
    let _ = writeln!(
        out,
        "# The continuation design against the full design\n\n\
         Generated by `wingbeat study continuation`: the pigeon's default model at every speed of \
         {} to {} m/s ({} speeds) and every climb of {} to {} deg ({} angles; the climbs at 0 m/s \
         are one hover), {} conditions. The full design is the paper's 243-start grid at each; the \
         continuation design solves the coarse lattice of stride {} with it and every finer \
         condition from at most {} of its parents' optima and {} space-filling points (at a mode \
         switch every parent's distinct near-global optima and {} space-filling points; \
         docs/optimiser.md, \"Continuation\"). The same global optimum: powers within {:e} \
         relative, or no converged start in either.\n",
        grid.speeds_mps[0],
        grid.speeds_mps[grid.speeds_mps.len() - 1],
        grid.speeds_mps.len(),
        grid.climbs_deg[0],
        grid.climbs_deg[grid.climbs_deg.len() - 1],
        grid.climbs_deg.len(),
        rows.len(),
        design.stride,
        design.seeds,
        design.space_filling,
        design.switch_space_filling,
        SAME_POWER,
    );
    let _ = writeln!(
        out,
        "| | full design | continuation | ratio |\n|---|---|---|---|"
    );
    let _ = writeln!(
        out,
        "| the same global optimum | | {same} of {} ({:.1}%) | |",
        rows.len(),
        100.0 * same as f64 / rows.len().max(1) as f64
    );
    for (what, f, c) in [
        ("starts", full_starts, cont_starts),
        ("evaluations", full_eval, cont_eval),
        (
            "evaluations, conditions the full design flies",
            full_feasible,
            cont_feasible,
        ),
    ] {
        let _ = writeln!(
            out,
            "| {what} | {f} | {c} | {:.4} |",
            c as f64 / f.max(1) as f64
        );
    }
    let (wf, wc) = (
        wall(|r| r.full.wall_time_s),
        wall(|r| r.continuation.wall_time_s),
    );
    let _ = writeln!(
        out,
        "| wall time, s | {wf:.1} | {wc:.1} | {:.4} |\n",
        wc / wf.max(1e-9)
    );
    let _ = writeln!(out, "Conditions by how the continuation started them:\n");
    let _ = writeln!(
        out,
        "| start | conditions | starts | evaluations |\n|---|---|---|---|"
    );
    let mut kinds: Vec<Kind> = Vec::new();
    for r in rows {
        if !kinds.contains(&r.kind) {
            kinds.push(r.kind);
        }
    }
    for kind in kinds {
        let of: Vec<&Row> = rows.iter().filter(|r| r.kind == kind).collect();
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} |",
            kind.name(),
            of.len(),
            of.iter().map(|r| r.continuation.starts).sum::<usize>(),
            of.iter().map(|r| r.continuation.evaluations).sum::<usize>()
        );
    }
    out.push_str(&misses(rows));
    let lower = rows
        .iter()
        .filter(|r| r.gap().is_some_and(|g| g < -SAME_POWER))
        .count();
    let _ = writeln!(
        out,
        "\nConditions where the continuation found a lower optimum than the full design: {lower}."
    );
    out
}

/// Every miss: where the continuation's global optimum is not the full design's.
fn misses(rows: &[Row]) -> String {
    let mut out = String::new();
    let misses: Vec<&Row> = rows.iter().filter(|r| !r.same()).collect();
    let _ = writeln!(out, "\nMisses ({}):\n", misses.len());
    if !misses.is_empty() {
        let _ = writeln!(
            out,
            "| speed (m/s) | climb (deg) | level | start | full design | continuation | gap |\n|---|---|---|---|---|---|---|"
        );
        for r in misses {
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} | {} | {} |",
                r.speed_mps,
                r.climb_deg,
                r.level,
                r.kind.name(),
                r.full.watts(),
                r.continuation.watts(),
                r.gap()
                    .map_or("-".to_string(), |g| format!("{:+.3}%", 100.0 * g))
            );
        }
    }
    out
}

/// The full design's and the continuation's totals of `value` over the rows `keep` takes.
fn sums(rows: &[Row], keep: impl Fn(&Row) -> bool, value: fn(&Outcome) -> usize) -> (usize, usize) {
    rows.iter().filter(|r| keep(r)).fold((0, 0), |(f, c), r| {
        (f + value(&r.full), c + value(&r.continuation))
    })
}
