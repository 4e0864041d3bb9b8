//! `wingbeat-bench` (run by `scripts/bench`): single-core evaluations per second of the
//! default model in both power modes with `f64` and with five-direction dual numbers, solves per
//! second and the wall time of full 243-start conditions on 2 threads, and jobs written per
//! second by the SQLite store. `--markdown FILE` also writes the results as the rows of a
//! Markdown table (what `scripts/bench` puts into docs/speed.md and the README).

mod envelope;
mod serve_load;

use std::hint::black_box;
use std::time::Instant;
use wingbeat::optimise::{ProblemSpec, SolverSettings, solve_condition, with_paper_asymmetry};
use wingbeat::physics::{
    FlightCondition, Gradient5, Gradient8, Model, ModelSettings, PowerMode, ReferenceGradient5,
    Wingbeat,
};

/// Median of `rounds` timings of `reps` calls, seconds per call.
fn time_per_call(rounds: usize, reps: usize, mut f: impl FnMut()) -> f64 {
    let mut samples: Vec<f64> = (0..rounds)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..reps {
                f();
            }
            start.elapsed().as_secs_f64() / reps as f64
        })
        .collect();
    samples.sort_by(f64::total_cmp);
    samples[rounds / 2]
}

/// Expands the cruise sweep into a fresh database (a temporary SQLite file, or the PostgreSQL
/// database `postgres`) and commits a synthetic result for every job in batches of 64, as the
/// runner does: jobs written per second by the store alone.
fn store_throughput(postgres: Option<&str>) -> f64 {
    use wingbeat::optimise::{RunReason, RunResult};
    use wingbeat::store::{JobOutcome, Location, Store};
    let dir = std::env::temp_dir().join(format!("wingbeat-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let db = match postgres {
        Some(url) => url.parse::<Location>().expect("--postgres URL"),
        None => Location::Sqlite(dir.join("bench.db")),
    };
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/cruise.toml");
    let definition = wingbeat::sweep::SweepDefinition::load(&root).expect("cruise.toml");
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("runtime");
    let rate = runtime.block_on(async {
        let store = Store::open(&db).await.expect("open");
        let begin = Instant::now();
        let expansion = store.expand(&definition.plan(), false).await.expect("expand");
        let expand_s = begin.elapsed().as_secs_f64();
        store.register_runner("bench", "bench", 0).await.expect("runner");
        let begin = Instant::now();
        let mut written = 0;
        loop {
            let jobs = store.claim(expansion.sweep.id, "bench", 64).await.expect("claim");
            if jobs.is_empty() {
                break;
            }
            let outcomes: Vec<JobOutcome> = jobs
                .iter()
                .map(|j| JobOutcome {
                    job_id: j.job_id,
                    condition_id: j.condition_id,
                    run: RunResult {
                        start_index: j.start_index,
                        start: with_paper_asymmetry([0.0; 5]),
                        converged: j.start_index % 4 != 0,
                        reason: if j.start_index % 4 != 0 { RunReason::Converged } else { RunReason::Infeasible },
                        detail: String::new(),
                        variables: with_paper_asymmetry([5.0, 40.0, 10.0, -10.0, 0.5]),
                        power_w: 4.0 + j.start_index as f64 * 1e-3,
                        residual_n: [1e-9, -1e-9],
                        min_hand_clearance_m: 0.01,
                        energy: wingbeat::physics::EnergyBudget {
                            flight_power_w: 1.0,
                            induced_power_w: 2.0,
                            profile_power_w: 1.5,
                            aerodynamic_work_w: 3.0,
                        },
                        iterations: 50,
                        evaluations: 51,
                        passes: Default::default(),
                        restarts: 0,
                        infeasibility: None,
                    },
                    wall_time_s: 0.1,
                    skipped: false,
                })
                .collect();
            written += store.commit("bench", &outcomes).await.expect("commit").written;
        }
        let commit_s = begin.elapsed().as_secs_f64();
        let kind = if db.is_postgres() { "PostgreSQL" } else { "SQLite, WAL" };
        println!("store ({kind}), the cruise sweep's {} jobs:", definition.job_count());
        println!("  expansion {expand_s:.2} s; claiming and committing in batches of 64: {:.0} jobs written/s", written as f64 / commit_s);
        written as f64 / commit_s
    });
    let _ = std::fs::remove_dir_all(&dir);
    rate
}

/// Claims per second on a PostgreSQL queue: `clients` connections at once, each claiming one
/// job at a time until none is left (the claim alone: no solve, no commit). Returns the rate and
/// whether every claim was distinct.
fn claims_per_second(url: &str, clients: usize) -> (f64, bool) {
    use wingbeat::store::{ExpansionPlan, PlannedCondition, StartSet, Store};
    let location: wingbeat::store::Location = url.parse().expect("--postgres URL");
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(4)
        .enable_all()
        .build()
        .expect("runtime");
    runtime.block_on(async {
        let store = Store::open(&location).await.expect("open");
        let plan = ExpansionPlan::listed(
            format!("claims-{}", std::process::id()),
            "{}".to_string(),
            (0..32)
                .map(|i| PlannedCondition {
                    speed_mps: f64::from(i),
                    climb_deg: 0.0,
                    parameters: Default::default(),
                    start_set: 0,
                    alias_climbs_deg: Vec::new(),
                    continuation_level: None,
                })
                .collect(),
            vec![StartSet::new(vec![[5.0, 40.0, 20.0, -10.0, 0.5]; 400])],
        );
        let sweep = store.expand(&plan, false).await.expect("expand").sweep;
        let begin = Instant::now();
        let mut tasks = Vec::new();
        for client in 0..clients {
            let store = Store::open(&location).await.expect("open");
            tasks.push(tokio::spawn(async move {
                let mut claimed = Vec::new();
                loop {
                    let jobs = store.claim(sweep.id, &format!("c{client}"), 1).await.expect("claim");
                    if jobs.is_empty() {
                        return claimed;
                    }
                    claimed.extend(jobs.into_iter().map(|j| j.job_id));
                }
            }));
        }
        let mut all = Vec::new();
        for task in tasks {
            all.extend(task.await.expect("claimer"));
        }
        let seconds = begin.elapsed().as_secs_f64();
        let distinct: std::collections::HashSet<i64> = all.iter().copied().collect();
        println!(
            "PostgreSQL queue: {} single-job claims by {clients} clients in {seconds:.2} s: {:.0} claims/s ({} distinct)",
            all.len(),
            all.len() as f64 / seconds,
            distinct.len()
        );
        (all.len() as f64 / seconds, distinct.len() == all.len())
    })
}

/// Writes the table's rows (what, and its value) as Markdown, for `scripts/bench`.
fn write_markdown(path: Option<&str>, rows: &[(String, String)]) {
    if let Some(path) = path {
        let text: String = rows
            .iter()
            .map(|(what, value)| format!("| {what} | {value} |\n"))
            .collect();
        std::fs::write(path, text).expect("--markdown FILE");
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let value_of = |flag: &str| {
        args.iter().position(|a| a == flag).map(|i| {
            args.get(i + 1)
                .unwrap_or_else(|| panic!("{flag} needs a value"))
                .clone()
        })
    };
    let markdown = value_of("--markdown");
    // `--envelope PROGRAM [--postgres URL]`: the design card's whole envelope, and nothing else.
    if let Some(program) = value_of("--envelope") {
        let postgres = value_of("--postgres");
        let rows = envelope::rows(std::path::Path::new(&program), postgres.as_deref());
        for (what, value) in &rows {
            println!("{what}: {value}");
        }
        write_markdown(markdown.as_deref(), &rows);
        return;
    }
    // `--serve-load PROGRAM`: `wingbeat serve` under load during a sweep, and nothing else.
    if let Some(program) = value_of("--serve-load") {
        let rows = serve_load::rows(std::path::Path::new(&program));
        for (what, value) in &rows {
            println!("{what}: {value}");
        }
        write_markdown(markdown.as_deref(), &rows);
        return;
    }
    // `--postgres URL`: the store and queue measurements on that database, and nothing else.
    if let Some(url) = value_of("--postgres") {
        write_markdown(markdown.as_deref(), &postgres_rows(&url));
        return;
    }
    let model = Model::pigeon();
    let distributed = Model::new(
        model.bird().clone(),
        model.polar().clone(),
        ModelSettings {
            power: PowerMode::Distributed,
            ..ModelSettings::default()
        },
    );
    // `--profile [distributed-]f64|[distributed-]gradient [COUNT]`: only that evaluation, COUNT
    // times or else over and over for 5 s (for `perf record`; a count gives
    // `valgrind --tool=callgrind` a fixed workload).
    if let Some(i) = args.iter().position(|a| a == "--profile") {
        let what = args.get(i + 1).map(String::as_str).unwrap_or("");
        let count: Option<u64> = args.get(i + 2).and_then(|c| c.parse().ok());
        profile(what, count, &model, &distributed);
        return;
    }
    // `--model-only`: just the evaluation timings (for instruction counts).
    let model_only = args.iter().any(|a| a == "--model-only");
    // The table's rows: what, and its value.
    let mut rows: Vec<(String, String)> = Vec::new();
    if !model_only {
        let rate = store_throughput(None);
        rows.push((
            "SQLite store: the cruise sweep's jobs claimed and committed in batches of 64".into(),
            format!("{rate:.0} jobs/s"),
        ));
    }
    let rounds = if quick { 3 } else { 9 };
    rows.extend(evaluation_rows(rounds, &model, &distributed));
    rows.extend(ingredient_rows(rounds, &model));
    rows.extend(asymmetry_rows(rounds, &model));
    if !model_only {
        rows.extend(solve_rows(quick, &model, &distributed));
    }
    write_markdown(markdown.as_deref(), &rows);
}

/// The PostgreSQL queue's claims per second and the store's throughput on `url`.
fn postgres_rows(url: &str) -> Vec<(String, String)> {
    let clients = 16;
    let (claims, distinct) = claims_per_second(url, clients);
    let rate = store_throughput(Some(url));
    vec![
        (
            format!("PostgreSQL queue: single-job claims, {clients} clients at once"),
            format!(
                "{claims:.0} claims/s, {}",
                if distinct {
                    "every claim distinct"
                } else {
                    "SOME CLAIMED TWICE"
                }
            ),
        ),
        (
            "PostgreSQL store: the cruise sweep's jobs claimed and committed in batches of 64"
                .to_string(),
            format!("{rate:.0} jobs/s"),
        ),
    ]
}

/// Evaluates `what` (`f64` or `gradient`, `distributed-` for that formulation) `count` times
/// or for 5 s, for a profiler.
fn profile(what: &str, count: Option<u64>, model: &Model, distributed: &Model) {
    let condition = FlightCondition::new(13.6, 0.0);
    let wingbeat = Wingbeat::from_degrees(5.1, 36.0, 20.0, -10.0, 1.0);
    let dual = Wingbeat::<Gradient5>::seeded(wingbeat.to_array());
    let begin = Instant::now();
    let mut calls = 0u64;
    let more = |calls: u64| match count {
        Some(n) => calls < n,
        None => begin.elapsed().as_secs_f64() < 5.0,
    };
    let (model, kind) = match what.strip_prefix("distributed-") {
        Some(kind) => (distributed, kind),
        None => (model, what),
    };
    match kind {
        "f64" => {
            while more(calls) {
                black_box(model.evaluate(&condition, black_box(&wingbeat)).power_w);
                calls += 1;
            }
        }
        "gradient" => {
            while more(calls) {
                black_box(model.evaluate(&condition, black_box(&dual)).power_w.re);
                calls += 1;
            }
        }
        _ => panic!("--profile [distributed-]f64|[distributed-]gradient [COUNT]"),
    }
    let elapsed = begin.elapsed().as_secs_f64();
    println!("{calls} evaluations in {elapsed:.2} s");
}

/// One evaluation's cost, value and gradient, in both formulations, with the energy budget and
/// by the all-dual reference: median of `rounds` rounds on one core.
fn evaluation_rows(rounds: usize, model: &Model, distributed: &Model) -> Vec<(String, String)> {
    let condition = FlightCondition::new(13.6, 0.0);
    let wingbeat = Wingbeat::from_degrees(5.1, 36.0, 20.0, -10.0, 1.0);
    let x = wingbeat.to_array();
    let dual = Wingbeat::<Gradient5>::seeded(x);
    let mut rows: Vec<(String, String)> = Vec::new();
    println!("model evaluation, N=400, J=32, one core (median of {rounds} rounds):");
    for (mode, model) in [("point", model), ("distributed", distributed)] {
        let f64_time = time_per_call(rounds, 300, || {
            black_box(model.evaluate(&condition, black_box(&wingbeat)).power_w);
        });
        let dual_time = time_per_call(rounds, 60, || {
            black_box(model.evaluate(&condition, black_box(&dual)).power_w.re);
        });
        println!(
            "  {mode:<11} f64 value                    {:>8.1} us  ({:>6.0} evaluations/s)",
            f64_time * 1e6,
            1.0 / f64_time
        );
        println!(
            "  {mode:<11} value + 5-direction gradient {:>8.1} us  ({:>6.0} evaluations/s)",
            dual_time * 1e6,
            1.0 / dual_time
        );
        rows.push((
            format!("one evaluation, {mode} power, `f64`, one core"),
            format!("{:.1} µs ({:.0}/s)", f64_time * 1e6, 1.0 / f64_time),
        ));
        rows.push((
            format!("value + exact 5-direction gradient, {mode} power, one core"),
            format!("{:.1} µs ({:.0}/s)", dual_time * 1e6, 1.0 / dual_time),
        ));
    }
    let budget_time = time_per_call(rounds, 300, || {
        black_box(
            model
                .evaluate_with_budget(&condition, black_box(&wingbeat))
                .1,
        );
    });
    println!(
        "  point       f64 value with its energy budget {:>8.1} us",
        budget_time * 1e6
    );
    rows.push((
        "one evaluation with its energy budget, point power, `f64`".into(),
        format!("{:.1} µs", budget_time * 1e6),
    ));
    // The all-dual strip loop the fast kernel is tested against.
    let reference = model.clone().with_reference_strip_loop();
    let reference_dual = Wingbeat::<ReferenceGradient5>::seeded(x);
    let reference_time = time_per_call(rounds, 30, || {
        black_box(
            reference
                .evaluate(&condition, black_box(&reference_dual))
                .power_w
                .re,
        );
    });
    println!(
        "  point       the same, all-dual reference {:>8.1} us  ({:>6.0} evaluations/s)",
        reference_time * 1e6,
        1.0 / reference_time
    );
    rows.push((
        "the same gradient by the all-dual reference (the tests' reference)".into(),
        format!("{:.0} µs", reference_time * 1e6),
    ));

    rows
}

/// What each ingredient beyond the paper costs (docs/model.md sections 4 and 7): the value and
/// exact gradient with it switched on, relative to the paper's model, at the 6 m/s optimum,
/// where most strips are past the table's angles.
fn ingredient_rows(rounds: usize, model: &Model) -> Vec<(String, String)> {
    let condition = FlightCondition::new(6.0, 0.0);
    let x = Wingbeat::from_degrees(9.0, 75.0, 75.0, -77.0, 1.0).to_array();
    let dual = Wingbeat::<Gradient5>::seeded(x);
    // Each switched on as a user does, by its key as a sweep file's `[model]` gives it.
    let ingredients = [
        (
            "the pigeon-wing high-angle set",
            "polar = \"data/polar-naca6409-pigeon-wing.csv\"",
        ),
        ("elastic storage 0.08", "elastic_storage = 0.08"),
        (
            "the distributed wing mass",
            "bird = \"birds/pigeon-distributed-mass.toml\"",
        ),
        (
            "the measured wing folding at the elbow",
            "bird = \"birds/pigeon-measured-wing.toml\"",
        ),
        ("the time-resolved wake", "wake = \"time-resolved\""),
        ("the lifting-line wake", "wake = \"lifting-line\""),
        ("the periodic wake", "wake = \"periodic\""),
    ]
    .map(|(name, table)| {
        let options: wingbeat::options::ModelOptions =
            toml::from_str(table).expect("the ingredient's key");
        let model = wingbeat::commands::model(&options).expect("the ingredient's value");
        (name, model)
    });
    let gradient = |m: &Model| {
        time_per_call(rounds, 60, || {
            black_box(m.evaluate(&condition, black_box(&dual)).power_w.re);
        })
    };
    println!("ingredients beyond the paper, value + gradient at 6 m/s, relative to the paper's:");
    let mut rows = Vec::new();
    for (name, with) in &ingredients {
        // Interleaved, so that a change of clock speed falls on both.
        let (paper, own) = (gradient(model), gradient(with));
        let ratio = own / paper;
        println!(
            "  {name:<32} {ratio:.3}x ({:.1} us against {:.1} us)",
            own * 1e6,
            paper * 1e6
        );
        rows.push((
            format!("value + gradient with {name}, relative to the paper's model (6 m/s)"),
            format!("{ratio:.2}×"),
        ));
    }
    rows
}

/// What the beat's asymmetry costs (docs/model.md sections 2 and 8), relative to the paper's
/// beat at the 6 m/s optimum: the value alone (its offsets compute every step's trigonometry,
/// its uneven halves take two more steps), the five-direction gradient with the asymmetry fixed
/// off the paper's, and the eight-direction gradient with it free (both the hand-derived pass).
fn asymmetry_rows(rounds: usize, model: &Model) -> Vec<(String, String)> {
    let condition = FlightCondition::new(6.0, 0.0);
    let paper = Wingbeat::from_degrees(9.0, 75.0, 75.0, -77.0, 1.0);
    let uneven = paper.with_asymmetry([5f64.to_radians(), 5f64.to_radians(), 0.55]);
    // One call's time of an evaluation of `wingbeat` in its own number type.
    fn per_call<T: wingbeat::physics::ModelNumber>(
        rounds: usize,
        model: &Model,
        condition: &FlightCondition,
        wingbeat: &Wingbeat<T>,
    ) -> f64 {
        time_per_call(rounds, 60, || {
            black_box(model.evaluate(condition, black_box(wingbeat)).power_w.re());
        })
    }
    let paper_gradient = Wingbeat::<Gradient5>::seeded(paper.to_array());
    let fixed_gradient = Wingbeat::<Gradient5>::seeded_all(uneven.variables());
    let free_gradient = Wingbeat::<Gradient8>::seeded_all(uneven.variables());
    // Each case: its name, the paper's beat's time and the asymmetric beat's, per call.
    type Timing<'a> = Box<dyn Fn() -> f64 + 'a>;
    let c = &condition;
    let cases: [(&str, Timing, Timing); 3] = [
        (
            "one evaluation (`f64`) of an asymmetric beat (offsets 5° and 5°, downstroke 0.55)",
            Box::new(|| per_call(rounds, model, c, &paper)),
            Box::new(|| per_call(rounds, model, c, &uneven)),
        ),
        (
            "value + 5-direction gradient of that beat, its asymmetry fixed",
            Box::new(|| per_call(rounds, model, c, &paper_gradient)),
            Box::new(|| per_call(rounds, model, c, &fixed_gradient)),
        ),
        (
            "value + 8-direction gradient of that beat, its asymmetry free",
            Box::new(|| per_call(rounds, model, c, &paper_gradient)),
            Box::new(|| per_call(rounds, model, c, &free_gradient)),
        ),
    ];
    println!("the beat's asymmetry at 6 m/s, relative to the paper's symmetric beat:");
    let mut rows = Vec::new();
    for (name, base, own) in &cases {
        let (paper, own) = (base(), own());
        let ratio = own / paper;
        println!(
            "  {name:<80} {ratio:.3}x ({:.1} us against {:.1} us)",
            own * 1e6,
            paper * 1e6
        );
        rows.push((
            format!("{name}, relative to the paper's beat"),
            format!("{ratio:.2}×"),
        ));
    }
    rows
}

/// Whole conditions, 243 starts on two threads: wall time and solves per second.
fn solve_rows(quick: bool, model: &Model, distributed: &Model) -> Vec<(String, String)> {
    let mut rows: Vec<(String, String)> = Vec::new();
    let spec = ProblemSpec::default();
    let settings = SolverSettings::default();
    println!("full conditions, level flight, 243 starts, 2 threads:");
    let speeds: &[f64] = if quick { &[13.6] } else { &[6.0, 13.6, 20.0] };
    for (mode, model) in [("point", model), ("distributed", distributed)] {
        for &speed in speeds {
            let result = solve_condition(
                model,
                FlightCondition::new(speed, 0.0),
                &spec,
                &settings,
                None,
                2,
            );
            let (evaluations, passes) = result.work();
            let converged = result.runs.iter().filter(|r| r.converged).count();
            let runs = result.runs.len() as f64;
            println!(
                "  {mode:<11} {speed:>4} m/s: wall time {:.2} s, {:.1} solves/s, {:.1} evaluations per start ({:.1} value and {:.1} gradient passes), {:.1}% converged, global {:.7} W",
                result.wall_time_s,
                runs / result.wall_time_s,
                evaluations as f64 / runs,
                passes.value as f64 / runs,
                passes.gradient as f64 / runs,
                100.0 * converged as f64 / runs,
                result.global().map(|g| g.power_w).unwrap_or(f64::NAN)
            );
            rows.push((
                format!("243 starts at {speed} m/s, {mode} power, 2 threads"),
                format!(
                    "{:.2} s ({:.0} solves/s; {converged} of 243 converged)",
                    result.wall_time_s,
                    runs / result.wall_time_s
                ),
            ));
        }
    }
    rows
}
