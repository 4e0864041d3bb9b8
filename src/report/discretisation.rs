//! The discretisation study (`wingbeat study discretisation`, docs/model.md section 9): the
//! optimum of each power formulation at the minimum-power speed and at 6 m/s, solved again at
//! every combination of time steps `N` and strips `J`, against the finest; and the default
//! optimum's own wingbeat evaluated at each, for its power, force residual and energy budget.

use crate::optimise::{ProblemSpec, RunResult, SolverSettings, Variable, solve_condition};
use std::fmt::Write;
use wingbeat_physics::{
    Bird, EnergyBudget, FlightCondition, Model, ModelSettings, Polar, PowerMode, Wingbeat,
};

/// The time steps per beat `N` the study tries.
pub const N_VALUES: [usize; 5] = [50, 100, 200, 400, 800];
/// The blade elements per wing `J` it tries.
pub const J_VALUES: [usize; 3] = [16, 32, 64];
/// The default discretisation (docs/model.md section 9).
pub const DEFAULT: (usize, usize) = (400, 32);
/// How close to the finest discretisation's optimum power counts as converged.
pub const TOLERANCE: f64 = 1e-3;

/// One discretisation of one case.
#[derive(Debug, Clone)]
pub struct Cell {
    /// The discretisation `(N, J)`: time steps per beat, blade elements per wing.
    pub nj: (usize, usize),
    /// The global run at this discretisation, if any converged.
    pub optimum: Option<RunResult>,
    /// Converged starts, and all starts.
    pub converged: usize,
    /// Starts solved.
    pub starts: usize,
    /// Wall time of the condition, s.
    pub solve_s: f64,
    /// The default discretisation's optimum wingbeat evaluated here: power (W), force
    /// residual `[x, z]` (N) and budget.
    pub fixed: (f64, [f64; 2], EnergyBudget),
}

/// One power formulation at one speed.
#[derive(Debug, Clone)]
pub struct Case {
    /// The power formulation.
    pub power: PowerMode,
    /// Level flight at this speed, m/s.
    pub speed_mps: f64,
    /// Why this speed (`minimum-power speed` or `6 m/s`).
    pub why: String,
    /// Every discretisation, in the order of [`N_VALUES`] then [`J_VALUES`].
    pub cells: Vec<Cell>,
}

impl Case {
    fn cell(&self, n: usize, j: usize) -> Option<&Cell> {
        self.cells.iter().find(|c| c.nj == (n, j))
    }

    /// The optimum power at the finest discretisation, W.
    fn finest_w(&self) -> Option<f64> {
        let (n, j) = (N_VALUES[N_VALUES.len() - 1], J_VALUES[J_VALUES.len() - 1]);
        Some(self.cell(n, j)?.optimum.as_ref()?.power_w)
    }

    /// The optimum power's relative change from the finest discretisation's.
    fn change(&self, cell: &Cell) -> Option<f64> {
        Some(cell.optimum.as_ref()?.power_w / self.finest_w()? - 1.0)
    }
}

/// The pigeon's model in `power` at `(N, J)`.
fn model(power: PowerMode, nj: (usize, usize)) -> Model {
    Model::new(
        Bird::pigeon(),
        Polar::default_naca6409(),
        ModelSettings {
            power,
            ..Default::default()
        }
        .with_discretisation(nj),
    )
}

/// The speed of least power in level flight at the default discretisation, found on a 0.5 m/s
/// grid from 10 to 20 m/s with 32 starts per speed.
pub fn minimum_power_speed(power: PowerMode, threads: usize) -> f64 {
    let model = model(power, DEFAULT);
    let spec = ProblemSpec {
        levels: 2,
        ..Default::default()
    };
    let settings = SolverSettings::default();
    let solved = (20..=40).map(|i| f64::from(i) * 0.5).filter_map(|speed| {
        let result = solve_condition(
            &model,
            FlightCondition::new(speed, 0.0),
            &spec,
            &settings,
            None,
            threads,
        );
        result.global().map(|g| (speed, g.power_w))
    });
    crate::report::curve::PowerCurve::new(solved)
        .minimum_power_speed()
        .unwrap_or(15.0)
}

/// Solves one case at every discretisation (`levels` start levels), reporting each cell to
/// `progress` as it is done.
pub fn run_case(
    power: PowerMode,
    speed_mps: f64,
    why: &str,
    levels: usize,
    threads: usize,
    progress: &mut dyn FnMut(&Cell),
) -> Case {
    let condition = FlightCondition::new(speed_mps, 0.0);
    let spec = ProblemSpec {
        levels,
        ..Default::default()
    };
    let settings = SolverSettings::default();
    let solve = |nj: (usize, usize)| {
        solve_condition(
            &model(power, nj),
            condition,
            &spec,
            &settings,
            None,
            threads,
        )
    };
    let reference = solve(DEFAULT);
    let reference_beat = reference
        .global()
        .map(|g| Wingbeat::from_array(Variable::ALL.map(|v| v.from_user(g.variables[v.index()]))));
    let mut cells = Vec::new();
    for n in N_VALUES {
        for j in J_VALUES {
            let nj = (n, j);
            let result = if nj == DEFAULT {
                reference.clone()
            } else {
                solve(nj)
            };
            let fixed = match &reference_beat {
                Some(beat) => {
                    let (e, budget) = model(power, nj).evaluate_with_budget(&condition, beat);
                    (e.power_w, e.residual_n(), budget)
                }
                None => (f64::NAN, [f64::NAN; 2], EnergyBudget::unknown()),
            };
            let cell = Cell {
                nj,
                optimum: result.global().cloned(),
                converged: result.runs.iter().filter(|r| r.converged).count(),
                starts: result.runs.len(),
                solve_s: result.wall_time_s,
                fixed,
            };
            progress(&cell);
            cells.push(cell);
        }
    }
    Case {
        power,
        speed_mps,
        why: why.to_string(),
        cells,
    }
}

/// `wingbeat study discretisation`: both power formulations, each at its minimum-power speed and
/// at 6 m/s, with `levels` start levels on `threads` threads; `progress` hears of each cell
/// (formulation, speed, cell) as it is done.
pub fn study(
    levels: usize,
    threads: usize,
    progress: &mut dyn FnMut(PowerMode, f64, &Cell),
) -> Vec<Case> {
    let mut cases = Vec::new();
    for power in [PowerMode::Point, PowerMode::Distributed] {
        let minimum = minimum_power_speed(power, threads);
        for (speed, why) in [(minimum, "its minimum-power speed"), (6.0, "slow flight")] {
            cases.push(run_case(power, speed, why, levels, threads, &mut |cell| {
                progress(power, speed, cell)
            }));
        }
    }
    cases
}

/// The discretisations that keep every case's optimum within [`TOLERANCE`] of its finest.
fn converged_everywhere(cases: &[Case]) -> Vec<(usize, usize)> {
    N_VALUES
        .iter()
        .flat_map(|&n| J_VALUES.iter().map(move |&j| (n, j)))
        .filter(|&(n, j)| {
            cases.iter().all(|case| {
                case.cell(n, j)
                    .and_then(|cell| case.change(cell))
                    .is_some_and(|c| c.abs() <= TOLERANCE)
            })
        })
        .collect()
}

/// The study as Markdown: what was run, the summary, and each case's tables.
pub fn markdown(cases: &[Case], weight_n: f64) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Discretisation study\n");
    let _ = writeln!(
        md,
        "Generated by `wingbeat study discretisation`. The pigeon in level flight, in both power formulations, at each formulation's minimum-power speed and at 6 m/s: the global optimum (every start of the {}-start grid) solved again at N ∈ {{{}}} time steps and J ∈ {{{}}} strips, against the finest (N = {}, J = {}). The paper reports that doubling N or J changes the power by less than 0.7% at the minimum-power speed. The default stays N = {}, J = {}.\n",
        cases
            .first()
            .and_then(|c| c.cells.first())
            .map_or(0, |c| c.starts),
        N_VALUES.map(|n| n.to_string()).join(", "),
        J_VALUES.map(|n| n.to_string()).join(", "),
        N_VALUES[N_VALUES.len() - 1],
        J_VALUES[J_VALUES.len() - 1],
        DEFAULT.0,
        DEFAULT.1
    );
    let _ = writeln!(md, "## Summary\n");
    for case in cases {
        let _ = writeln!(md, "{}", case_summary(case));
    }
    let _ = writeln!(md, "{}", cheapest_converged(cases));
    for case in cases {
        case_tables(&mut md, case, weight_n);
    }
    md
}

/// One case's summary line: what doubling N and J from the default does, and the
/// extrapolation to a continuous wing.
fn case_summary(case: &Case) -> String {
    let doubling = |a: (usize, usize), b: (usize, usize)| {
        let (pa, pb) = (
            case.cell(a.0, a.1)?.optimum.as_ref()?.power_w,
            case.cell(b.0, b.1)?.optimum.as_ref()?.power_w,
        );
        Some(format!("{:+.3}%", 100.0 * (pb / pa - 1.0)))
    };
    // The strips are midpoint-rule sums, second order in 1/J: Richardson's extrapolation of
    // J = 32 and 64 (at the finest N) estimates the optimum of the continuous wing.
    let extrapolated = || {
        let n = N_VALUES[N_VALUES.len() - 1];
        let (p32, p64) = (
            case.cell(n, 32)?.optimum.as_ref()?.power_w,
            case.cell(n, 64)?.optimum.as_ref()?.power_w,
        );
        let limit = p64 + (p64 - p32) / 3.0;
        let default = case.cell(DEFAULT.0, DEFAULT.1)?.optimum.as_ref()?.power_w;
        Some(format!(
            "{limit:.4} W, from which the default is {:+.3}% and the finest {:+.3}%",
            100.0 * (default / limit - 1.0),
            100.0 * (p64 / limit - 1.0)
        ))
    };
    let (n, j) = DEFAULT;
    let na = || "n/a".to_string();
    format!(
        "- {} power at {} m/s ({}): doubling N from {n} to {} changes the optimum power by {}, doubling J from {j} to {} by {}; extrapolated to J → ∞, {}.",
        case.power.name(),
        case.speed_mps,
        case.why,
        2 * n,
        doubling(DEFAULT, (2 * n, j)).unwrap_or_else(na),
        2 * j,
        doubling(DEFAULT, (n, 2 * j)).unwrap_or_else(na),
        extrapolated().unwrap_or_else(na),
    )
}

/// The discretisations within the tolerance in every case, the cheapest of them, and what it
/// saves in solve time.
fn cheapest_converged(cases: &[Case]) -> String {
    let good = converged_everywhere(cases);
    let time_at = |(n, j): (usize, usize)| -> f64 {
        cases
            .iter()
            .filter_map(|c| c.cell(n, j))
            .map(|c| c.solve_s)
            .sum()
    };
    let Some((n, j)) = good.iter().min_by_key(|(n, j)| (n * j, *n)).copied() else {
        return format!(
            "- No discretisation coarser than the finest keeps every optimum within {}%.",
            100.0 * TOLERANCE
        );
    };
    let smallest_n = good.iter().filter(|p| p.1 == DEFAULT.1).map(|p| p.0).min();
    let smallest_j = good.iter().filter(|p| p.0 == DEFAULT.0).map(|p| p.1).min();
    let (time, default_time) = (time_at((n, j)), time_at(DEFAULT));
    format!(
        "- Within {}% of the finest optimum in every case: {}. The cheapest is N = {n}, J = {j}; smallest N at J = {}: {}; smallest J at N = {}: {}.\n\
         - Solve time of the {} conditions above: {:.1} s at N = {n}, J = {j} against {:.1} s at the default ({:.1}× faster, as measured in this run; a sweep sets N and J in its `[model]` table).",
        100.0 * TOLERANCE,
        good.iter()
            .map(|(n, j)| format!("{n}×{j}"))
            .collect::<Vec<_>>()
            .join(", "),
        DEFAULT.1,
        smallest_n.map_or("none".to_string(), |n| n.to_string()),
        DEFAULT.0,
        smallest_j.map_or("none".to_string(), |j| j.to_string()),
        cases.len(),
        time,
        default_time,
        default_time / time
    )
}

/// A table of N (rows) by J (columns) whose cells are `cell`'s.
fn grid_table(md: &mut String, case: &Case, cell: impl Fn(&Cell) -> String) {
    let head: Vec<String> = std::iter::once("N".to_string())
        .chain(J_VALUES.iter().map(|j| format!("J = {j}")))
        .collect();
    let _ = writeln!(md, "{}", super::table_head(&head));
    for n in N_VALUES {
        let cells: Vec<String> = J_VALUES
            .iter()
            .map(|&j| case.cell(n, j).map(&cell).unwrap_or_default())
            .collect();
        let _ = writeln!(md, "| {n} | {} |", cells.join(" | "));
    }
}

/// One case's two tables: the optimum at each discretisation, and the default optimum's
/// wingbeat evaluated at each.
fn case_tables(md: &mut String, case: &Case, weight_n: f64) {
    let _ = writeln!(
        md,
        "\n## {} power at {} m/s ({})\n",
        case.power.name(),
        case.speed_mps,
        case.why
    );
    let _ = writeln!(
        md,
        "The optimum power (W) at each discretisation, its change from the finest, and the starts that converged; ✓ within {}%.\n",
        100.0 * TOLERANCE
    );
    grid_table(md, case, |cell| match (&cell.optimum, case.change(cell)) {
        (Some(o), Some(change)) => format!(
            "{:.4} ({:+.3}%{}) {}/{}",
            o.power_w,
            100.0 * change,
            if change.abs() <= TOLERANCE {
                " ✓"
            } else {
                ""
            },
            cell.converged,
            cell.starts
        ),
        _ => format!("no optimum {}/{}", cell.converged, cell.starts),
    });
    let _ = writeln!(
        md,
        "\nThe default optimum's wingbeat (solved at N = {}, J = {}) evaluated at each discretisation: its power (W), its largest force residual as a fraction of the weight, and its energy deficit (W).\n",
        DEFAULT.0, DEFAULT.1
    );
    grid_table(md, case, |cell| {
        let (power, residual, budget) = cell.fixed;
        let largest = residual[0].abs().max(residual[1].abs()) / weight_n;
        format!(
            "{power:.4}, {largest:.1e}, {:.3}",
            budget.energy_deficit_w()
        )
    });
}
