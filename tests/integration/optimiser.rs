//! The optimiser: a problem with a known answer, the paper's reference figures on the pigeon
//! (with the agreement seen, and the tolerance asserted), mode agreement and determinism.

use wingbeat::optimise::multistart::perturb;
use wingbeat::optimise::problem::{Feasibility, Filled};
use wingbeat::optimise::slsqp::{Passes, SolverOutcome};
use wingbeat::optimise::{
    ConstrainedProblem, OptimumClass, PointValues, ProblemSpec, Slsqp, SolverSettings, Variable,
    paper_five, solve_condition, solve_start, with_paper_asymmetry,
};
use wingbeat::physics::{
    Bird, FlightCondition, InducedMode, Model, ModelSettings, Polar, Wingbeat,
};

/// Minimise ½·Σ(x_i - a_i)² subject to Σx = 2.5 and x0 - x1 = 0.1 on the unit box. Lagrange:
/// x_i = a_i - λ1 - λ2·c_i with c = (1, -1, 0, 0, 0), λ1 = (Σa - 2.5)/5 = 0.02 and
/// λ2 = (a0 - a1 - 0.1)/2 = -0.15, so x = (0.33, 0.23, 0.48, 0.58, 0.88).
struct Quadratic;

const A: [f64; 5] = [0.2, 0.4, 0.5, 0.6, 0.9];

impl ConstrainedProblem for Quadratic {
    fn dimension(&self) -> usize {
        5
    }
    fn equality_count(&self) -> usize {
        2
    }
    fn inequality_count(&self) -> usize {
        0
    }
    fn evaluate(&self, x: &[f64], out: &mut PointValues) {
        out.objective = 0.5 * x.iter().zip(A).map(|(x, a)| (x - a).powi(2)).sum::<f64>();
        for i in 0..5 {
            out.objective_gradient[i] = x[i] - A[i];
            out.equality_jacobian[i] = 1.0;
            out.equality_jacobian[5 + i] = [1.0, -1.0, 0.0, 0.0, 0.0][i];
        }
        out.equalities[0] = x.iter().sum::<f64>() - 2.5;
        out.equalities[1] = x[0] - x[1] - 0.1;
    }
}

#[test]
fn slsqp_solves_a_problem_with_a_known_answer() {
    let expected = [0.33, 0.23, 0.48, 0.58, 0.88];
    for start in [[0.0; 5], [1.0; 5], [0.9, 0.1, 0.5, 0.2, 0.7]] {
        let outcome = Slsqp::new(SolverSettings::default()).minimise(&Quadratic, &start);
        assert_eq!(
            outcome.status,
            wingbeat::optimise::slsqp::SolverStatus::Success
        );
        for (x, e) in outcome.x.iter().zip(expected) {
            assert!((x - e).abs() < 1e-7, "from {start:?}: {:?}", outcome.x);
        }
    }
}

/// Hock–Schittkowski problem 71 on the unit box (x = 1 + 4u): minimise
/// x1·x4·(x1 + x2 + x3) + x3 subject to x1·x2·x3·x4 ≥ 25 and Σx² = 40, 1 ≤ x ≤ 5. Its optimum
/// is x* = (1, 4.7429996, 3.8211500, 1.3794083), f* = 17.0140173, with the inequality active:
/// it exercises the inequality path (the wing-intersection constraint's).
struct Hs71;

impl ConstrainedProblem for Hs71 {
    fn dimension(&self) -> usize {
        4
    }
    fn equality_count(&self) -> usize {
        1
    }
    fn inequality_count(&self) -> usize {
        1
    }
    fn evaluate(&self, u: &[f64], out: &mut PointValues) {
        let x: Vec<f64> = u.iter().map(|u| 1.0 + 4.0 * u).collect();
        let (a, b, c, d) = (x[0], x[1], x[2], x[3]);
        out.objective = a * d * (a + b + c) + c;
        let gradient = [d * (2.0 * a + b + c), a * d, a * d + 1.0, a * (a + b + c)];
        let product = a * b * c * d;
        out.equalities[0] = x.iter().map(|v| v * v).sum::<f64>() - 40.0;
        out.inequalities[0] = 25.0 - product;
        for i in 0..4 {
            // d/du = 4·d/dx.
            out.objective_gradient[i] = 4.0 * gradient[i];
            out.equality_jacobian[i] = 4.0 * 2.0 * x[i];
            out.inequality_jacobian[i] = -4.0 * product / x[i];
        }
    }
}

#[test]
fn slsqp_solves_hs71_with_an_active_inequality() {
    let expected = [
        1.0,
        4.742999642848332,
        3.8211499768953514,
        1.3794082941785437,
    ];
    let outcome = Slsqp::new(SolverSettings::default()).minimise(&Hs71, &[0.0, 1.0, 1.0, 0.0]);
    assert_eq!(
        outcome.status,
        wingbeat::optimise::slsqp::SolverStatus::Success
    );
    let x: Vec<f64> = outcome.x.iter().map(|u| 1.0 + 4.0 * u).collect();
    for (x, e) in x.iter().zip(expected) {
        assert!((x - e).abs() < 1e-6, "{x:?}");
    }
    let mut values = PointValues::zeros(4, 1, 1);
    Hs71.evaluate(&outcome.x, &mut values);
    assert!((values.objective - 17.014017289134703).abs() < 1e-8);
    assert!(values.inequalities[0].abs() < 1e-8 && values.equalities[0].abs() < 1e-8);
    // The cache serves the solver's separate requests at one point with one evaluation.
    assert!(
        outcome.evaluations <= outcome.iterations + 10,
        "{outcome:?}"
    );
}

#[test]
fn the_phase_one_problem_finds_a_feasible_point() {
    // From x = 2 (u = 0.25): product 16 < 25 and Σx² = 16 ≠ 40. (At the corner x = 1 the
    // linearised constraints are incompatible and SLSQP stops at once, as it should.)
    let outcome = Slsqp::new(SolverSettings::default()).minimise(&Feasibility(&Hs71), &[0.25; 4]);
    let mut values = PointValues::zeros(4, 1, 1);
    Hs71.evaluate(&outcome.x, &mut values);
    assert!(values.equalities[0].abs() < 1e-8, "{values:?} {outcome:?}");
    assert!(values.inequalities[0] < 1e-8, "{values:?}");
}

#[test]
fn perturbed_starts_are_deterministic_distinct_and_in_the_box() {
    let base = [0.0, 0.5, 1.0, 0.5, 0.0];
    let moved = |k| {
        let mut x = base;
        perturb(&mut x, 17, k);
        x
    };
    assert_eq!(moved(1), moved(1));
    assert_ne!(moved(1), moved(2));
    let mut other = base;
    perturb(&mut other, 18, 1);
    assert_ne!(moved(1), other);
    for k in 1..200 {
        for (v, b) in moved(k).iter().zip(base) {
            assert!(
                (0.0..=1.0).contains(v) && (v - b).abs() <= 0.2 + 1e-12,
                "{v} from {b}"
            );
        }
    }
}

#[test]
fn restarts_bring_every_start_of_the_coarse_grid_to_an_optimum() {
    // Measured (32 starts, levels 2): one SLSQP run converges from 18, 17 and 9 starts at 6,
    // 13.6 and 20 m/s (a start or two flips with last-bit changes of the arithmetic, as 13.6 m/s
    // went 17, 18, 17 through this version's atan changes, hence ±2); with the default restarts every start converges, to the same global
    // optimum.
    let model = Model::pigeon();
    let single = SolverSettings {
        restarts: 0,
        ..Default::default()
    };
    for (speed, single_converged) in [(6.0, 18), (13.6, 17), (20.0, 9)] {
        let condition = FlightCondition::new(speed, 0.0);
        let spec = spec_with_levels(2);
        let once = solve_condition(&model, condition, &spec, &single, None, 2);
        let full = solve_condition(
            &model,
            condition,
            &spec,
            &SolverSettings::default(),
            None,
            2,
        );
        let count =
            |r: &wingbeat::optimise::ConditionResult| r.runs.iter().filter(|r| r.converged).count();
        assert!(
            count(&once).abs_diff(single_converged) <= 2,
            "{speed} m/s, one run: {} converged",
            count(&once)
        );
        assert_eq!(count(&full), 32, "{speed} m/s: {:?}", full.failures());
        let (a, b) = (
            once.global().unwrap().power_w,
            full.global().unwrap().power_w,
        );
        assert!((a - b).abs() <= 1e-9 * a, "{speed} m/s: {a} vs {b}");
        // A converged first run is never restarted, so those runs are unchanged.
        for (o, f) in once.runs.iter().zip(&full.runs) {
            if o.converged {
                assert_eq!(o, f);
            }
        }
    }
}

fn spec_with_levels(levels: usize) -> ProblemSpec {
    ProblemSpec {
        levels,
        ..Default::default()
    }
}

#[test]
fn six_metres_per_second_costs_over_34_watts_with_a_flexed_upstroke() {
    // Paper: more than 34 W at 6 m/s, flexed-upstroke mode. Seen here: 35.38 W at f = 9 Hz
    // (the bound), Phi = 75 deg (the bound), Theta 34.7 deg, gamma -45.6 deg, E 0.57.
    let result = solve_condition(
        &Model::pigeon(),
        FlightCondition::new(6.0, 0.0),
        &spec_with_levels(2),
        &SolverSettings::default(),
        None,
        2,
    );
    let g = result.global().expect("a converged run");
    assert!(
        (g.power_w - 35.38).abs() < 0.05 * 35.38 && g.power_w > 34.0,
        "{}",
        g.power_w
    );
    assert!(
        g.variables[4] > 0.4 && g.variables[4] < 0.75,
        "flexed upstroke, E = {}",
        g.variables[4]
    );
    assert!((g.variables[0] - 9.0).abs() < 1e-6 && (g.variables[1] - 75.0).abs() < 1e-6);
    let w = Bird::pigeon().weight_n();
    assert!(g.residual_n.iter().all(|r| r.abs() <= 1e-4 * w));
}

#[test]
fn six_metres_per_second_without_wing_mass_costs_about_8_7_watts() {
    // Paper: 8.7 W. Seen here: 8.61 W (full 243-start grid; the 32-start grid finds the same).
    let model = Model::new(
        Bird::pigeon(),
        Polar::default_naca6409(),
        ModelSettings {
            wing_mass_override_kg: Some(0.0),
            ..Default::default()
        },
    );
    let result = solve_condition(
        &model,
        FlightCondition::new(6.0, 0.0),
        &spec_with_levels(2),
        &SolverSettings::default(),
        None,
        2,
    );
    let g = result.global().expect("a converged run");
    assert!((g.power_w - 8.7).abs() < 0.05 * 8.7, "{}", g.power_w);
}

#[test]
fn minimum_power_cruise_is_lower_and_faster_than_the_papers_5_watts() {
    // Paper: minimum 5 W at 13.6 m/s. docs/model.md's calibration: with the stand-in polar and
    // planform an independent implementation finds under 4 W at about 15–16 m/s. Seen here
    // (32 starts): 3.73 W at 14, 3.69 W at 16 (the minimum of the four), 4.11 W at 18 m/s.
    let model = Model::pigeon();
    let powers: Vec<(f64, f64)> = [10.0, 14.0, 16.0, 18.0]
        .iter()
        .map(|&v| {
            let r = solve_condition(
                &model,
                FlightCondition::new(v, 0.0),
                &spec_with_levels(2),
                &SolverSettings::default(),
                None,
                2,
            );
            (v, r.global().expect("converged").power_w)
        })
        .collect();
    let (best_speed, best_power) = powers
        .iter()
        .copied()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    assert!((best_power - 3.69).abs() < 0.02, "{powers:?}");
    assert_eq!(best_speed, 16.0, "{powers:?}");
    // A U-shaped curve: slower and faster both cost more.
    assert!(powers[0].1 > best_power && powers[3].1 > best_power);
}

#[test]
fn hover_keeps_the_wing_extended_at_full_elevation_with_a_flat_stroke_plane() {
    // Paper: extended-wing upstroke, elevation amplitude at its bound, near-horizontal stroke
    // plane. Seen here: 45.56 W, E = 1, Phi = 75 deg, gamma = -89.7 deg.
    let result = solve_condition(
        &Model::pigeon(),
        FlightCondition::new(0.0, 0.0),
        &spec_with_levels(2),
        &SolverSettings::default(),
        None,
        2,
    );
    let g = result.global().expect("a converged run");
    assert!(g.variables[4] > 0.99, "E = {}", g.variables[4]);
    assert!(
        (g.variables[1] - 75.0).abs() < 1e-6,
        "Phi = {}",
        g.variables[1]
    );
    assert!(g.variables[3] < -85.0, "gamma = {}", g.variables[3]);
    assert!((40.0..50.0).contains(&g.power_w), "{}", g.power_w);
}

#[test]
fn required_and_iterated_induced_velocity_agree_at_converged_solutions() {
    let required = Model::pigeon();
    let iterated = Model::new(
        Bird::pigeon(),
        Polar::default_naca6409(),
        ModelSettings {
            induced: InducedMode::Iterated,
            ..Default::default()
        },
    );
    let w = required.bird().weight_n();
    for (speed, climb) in [(13.6, 0.0), (4.0, 30.0)] {
        let condition = FlightCondition::new(speed, climb);
        let run = (0..32)
            .map(|i| {
                solve_start(
                    &required,
                    condition,
                    &spec_with_levels(2),
                    &SolverSettings::default(),
                    i,
                )
            })
            .find(|r| r.converged)
            .expect("a converged start");
        let x = Variable::ALL.map(|v| v.from_user(run.variables[v.index()]));
        let a = required.evaluate(&condition, &Wingbeat::from_array(x));
        let b = iterated.evaluate(&condition, &Wingbeat::from_array(x));
        // Residuals of up to 1e-4 of the weight are allowed at convergence, so the two
        // induced velocities agree to that order.
        assert!(
            (a.power_w - b.power_w).abs() < 1e-4 * a.power_w,
            "{} vs {}",
            a.power_w,
            b.power_w
        );
        for axis in 0..2 {
            assert!((a.mean_force_n[axis] - b.mean_force_n[axis]).abs() < 2e-4 * w);
            assert!((a.induced_velocity_mps[axis] - b.induced_velocity_mps[axis]).abs() < 1e-4);
        }
    }
}

#[test]
fn results_do_not_depend_on_the_number_of_threads() {
    let model = Model::pigeon();
    let starts = [0, 5, 17, 31];
    let spec = spec_with_levels(2);
    let one = solve_condition(
        &model,
        FlightCondition::new(13.6, 0.0),
        &spec,
        &SolverSettings::default(),
        Some(&starts),
        1,
    );
    let two = solve_condition(
        &model,
        FlightCondition::new(13.6, 0.0),
        &spec,
        &SolverSettings::default(),
        Some(&starts),
        2,
    );
    assert_eq!(one.runs, two.runs);
    assert_eq!(one.classes, two.classes);
}

#[test]
fn fixed_variables_and_start_numbering() {
    let mut spec = ProblemSpec::default();
    spec.fixed[4] = Some(0.25);
    assert_eq!(spec.start_count(), 81);
    let full = ProblemSpec::default();
    assert_eq!(full.start_count(), 243);
    // i = 81·l_f + 27·l_Phi + 9·l_Theta + 3·l_gamma + l_E.
    let start = |i| paper_five(full.start_point(i));
    assert_eq!(start(0), [3.0, 0.0, 0.0, -90.0, 0.0]);
    assert_eq!(start(242), [9.0, 75.0, 90.0, 0.0, 1.0]);
    assert_eq!(start(81 + 2 * 27 + 1), [6.0, 75.0, 0.0, -90.0, 0.5]);
    // The asymmetry rides along at the paper's values.
    assert_eq!(full.start_point(7)[5..], [0.0, 0.0, 0.5]);
    let run = solve_start(
        &Model::pigeon(),
        FlightCondition::new(13.6, 0.0),
        &spec,
        &SolverSettings::default(),
        40,
    );
    assert_eq!(run.variables[4], 0.25);
    let mut bad = ProblemSpec::default();
    bad.upper[4] = 1.5;
    let err = bad.validate().unwrap_err();
    assert_eq!(err.key, "bounds.extension_amplitude");
    assert!(err.message.contains("physical range 0 to 1"), "{err}");
}

#[test]
fn classify_is_a_pure_rule_with_ties_going_to_the_first_run() {
    use wingbeat::optimise::multistart::classify;
    let g = Some(OptimumClass::Global);
    let n = Some(OptimumClass::NearGlobal);
    let l = Some(OptimumClass::Local);
    // 10 W global; 10.5 W is exactly 5% above (near-global, inclusive); 10.51 W is local; a
    // second run at the global power is near-global (only the first is the global); runs that
    // did not converge have no class.
    assert_eq!(
        classify(&[Some(10.51), None, Some(10.0), Some(10.5), Some(10.0)]),
        vec![l, None, g, n, n]
    );
    assert_eq!(classify(&[None, None]), vec![None, None]);
    assert_eq!(classify(&[Some(3.0)]), vec![g]);
}

#[test]
fn classification_marks_global_near_global_and_local() {
    let result = solve_condition(
        &Model::pigeon(),
        FlightCondition::new(13.6, 0.0),
        &spec_with_levels(2),
        &SolverSettings::default(),
        None,
        2,
    );
    let g = result.global().unwrap().power_w;
    for (run, class) in result.runs.iter().zip(&result.classes) {
        match class {
            Some(OptimumClass::Global) => assert_eq!(run.power_w, g),
            Some(OptimumClass::NearGlobal) => assert!(run.power_w <= 1.05 * g),
            Some(OptimumClass::Local) => assert!(run.power_w > 1.05 * g),
            None => assert!(!run.converged),
        }
    }
    assert_eq!(
        result
            .classes
            .iter()
            .filter(|c| **c == Some(OptimumClass::Global))
            .count(),
        1
    );
    assert_eq!(
        result.optima.iter().map(|o| o.count).sum::<usize>(),
        result.runs.iter().filter(|r| r.converged).count()
    );
}

/// Counts a problem's passes; with `VALUE_PASS` false it has none of its own (every request
/// then gets the gradients too).
struct Counted<'p, P, const VALUE_PASS: bool> {
    inner: &'p P,
    passes: std::cell::Cell<Passes>,
}

impl<P: ConstrainedProblem, const VALUE_PASS: bool> ConstrainedProblem
    for Counted<'_, P, VALUE_PASS>
{
    fn dimension(&self) -> usize {
        self.inner.dimension()
    }
    fn equality_count(&self) -> usize {
        self.inner.equality_count()
    }
    fn inequality_count(&self) -> usize {
        self.inner.inequality_count()
    }
    fn evaluate(&self, x: &[f64], out: &mut PointValues) {
        let mut passes = self.passes.get();
        passes.gradient += 1;
        self.passes.set(passes);
        self.inner.evaluate(x, out);
    }
    fn evaluate_values(&self, x: &[f64], out: &mut PointValues) -> Filled {
        if !VALUE_PASS {
            self.evaluate(x, out);
            return Filled::ValuesAndGradients;
        }
        let mut passes = self.passes.get();
        passes.value += 1;
        self.passes.set(passes);
        self.inner.evaluate_values(x, out)
    }
}

#[test]
fn value_passes_leave_every_solver_iterate_unchanged() {
    // Line-search trials get the model's value pass and only accepted points its gradients;
    // the solver must see exactly what it sees when every point gets both. 3 m/s with a fixed
    // E = 0.25 cannot be flown, so its line searches run long and value passes are many.
    let model = Model::pigeon();
    for (speed, fix) in [(3.0, Some(0.25)), (13.6, None)] {
        let mut spec = spec_with_levels(3);
        spec.fixed[Variable::ExtensionAmplitude.index()] = fix;
        let problem = wingbeat::optimise::WingbeatProblem::new(
            &model,
            FlightCondition::new(speed, 0.0),
            &spec,
        );
        let start = problem.scaled(&with_paper_asymmetry([5.0, 0.6, 0.3, -0.4, 0.5]));
        let solver = Slsqp::new(SolverSettings::default());
        let lazy = Counted::<_, true> {
            inner: &problem,
            passes: Default::default(),
        };
        let eager = Counted::<_, false> {
            inner: &problem,
            passes: Default::default(),
        };
        let a = solver.minimise(&lazy, &start);
        let b = solver.minimise(&eager, &start);
        let path = |o: &SolverOutcome| (o.x.clone(), o.status, o.iterations, o.evaluations);
        assert_eq!(path(&a), path(&b), "at {speed} m/s");
        let (lazy_passes, eager_passes) = (lazy.passes.get(), eager.passes.get());
        let (full, value, eager_full) = (
            lazy_passes.gradient,
            lazy_passes.value,
            eager_passes.gradient,
        );
        assert_eq!(
            eager_full, b.evaluations,
            "one pass per point without value passes"
        );
        assert_eq!(b.passes, eager_passes);
        assert_eq!(eager_passes.value, 0);
        assert!(
            value > 0 && full < eager_full,
            "{full} + {value} against {eager_full}"
        );
        assert_eq!(a.passes, lazy_passes);
        // Every point is served by one pass, or a value pass and then a gradient pass.
        assert!(full + value >= a.evaluations && full <= a.evaluations);
    }
}

/// The global run of a solved condition: its power and variables.
fn global_of(result: &wingbeat::optimise::ConditionResult) -> (f64, [f64; 5]) {
    let global = result.global().expect("a global run");
    (global.power_w, paper_five(global.variables))
}

#[test]
fn sobol_starts_are_seeded_space_filling_and_keep_fixed_variables() {
    use wingbeat::optimise::variables::SobolStarts;
    let sobol = |count, seed| ProblemSpec {
        sobol: Some(SobolStarts { count, seed }),
        ..ProblemSpec::default()
    };
    let spec = sobol(64, 0);
    assert_eq!(spec.start_count(), 64);
    let points: Vec<[f64; 8]> = (0..64).map(|i| spec.start_point(i)).collect();
    // Reproducible, distinct from another seed's, inside the box, and space-filling: each
    // variable's range split in 64 holds one of the 64 points in each slice (the first 2^k
    // points of a scrambled Sobol sequence stratify every variable in 2^k slices).
    assert_eq!(
        points,
        (0..64).map(|i| spec.start_point(i)).collect::<Vec<_>>()
    );
    assert_ne!(points[5], sobol(64, 1).start_point(5));
    for v in Variable::ALL {
        let (lo, hi) = (spec.lower[v.index()], spec.upper[v.index()]);
        let mut bins = [0; 64];
        for p in &points {
            let x = p[v.index()];
            assert!((lo..hi).contains(&x), "{v:?} {x}");
            bins[((x - lo) / (hi - lo) * 64.0) as usize] += 1;
        }
        assert_eq!(bins, [1; 64], "{v:?}");
    }
    // A fixed variable keeps its value and leaves the design.
    let mut fixed = sobol(16, 0);
    fixed.fixed[Variable::ExtensionAmplitude.index()] = Some(0.25);
    assert!((0..16).all(|i| fixed.start_point(i)[4] == 0.25));
    // The count's range is the sequence's.
    let err = sobol(70_000, 0).validate().unwrap_err();
    assert_eq!(err.key, "sobol_starts");
    assert!(err.message.contains("1 to 65536"), "{}", err.message);
}

#[test]
fn sixty_four_sobol_starts_find_the_grids_global_optima_at_the_bench_conditions() {
    use wingbeat::optimise::variables::SobolStarts;
    use wingbeat::physics::PowerMode;
    let grid = ProblemSpec::default();
    let sobol = ProblemSpec {
        sobol: Some(SobolStarts { count: 64, seed: 0 }),
        ..ProblemSpec::default()
    };
    let settings = SolverSettings::default();
    for power in [PowerMode::Point, PowerMode::Distributed] {
        let model = Model::new(
            Bird::pigeon(),
            Polar::default_naca6409(),
            ModelSettings {
                power,
                ..ModelSettings::default()
            },
        );
        for speed in [6.0, 13.6, 20.0] {
            let condition = FlightCondition::new(speed, 0.0);
            let (p_grid, x_grid) = global_of(&solve_condition(
                &model, condition, &grid, &settings, None, 2,
            ));
            let (p_sobol, x_sobol) = global_of(&solve_condition(
                &model, condition, &sobol, &settings, None, 2,
            ));
            // The same optimum: power to 1e-6 and every variable to 1e-3 of its range.
            assert!(
                (p_sobol / p_grid - 1.0).abs() < 1e-6,
                "{power:?} {speed} m/s: grid {p_grid} W, Sobol {p_sobol} W"
            );
            for v in Variable::ALL {
                let (lo, hi) = v.default_bounds();
                let (a, b) = (x_grid[v.index()], x_sobol[v.index()]);
                assert!(
                    (a - b).abs() < 1e-3 * (hi - lo),
                    "{power:?} {speed} m/s {v:?}: grid {a}, Sobol {b}"
                );
            }
        }
    }
}
