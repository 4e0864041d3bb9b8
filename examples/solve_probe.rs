use wingbeat::optimise::*;
use wingbeat::physics::*;
fn main() {
    let args: Vec<f64> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    let model = Model::pigeon();
    let spec = ProblemSpec::default();
    let r = solve_condition(&model, FlightCondition::new(args[0], args.get(1).copied().unwrap_or(0.0)), &spec, &SolverSettings::default(), None, 2);
    println!("wall {:.2}s", r.wall_time_s);
    for (reason, n) in r.failures() { println!("fail {} {}", reason.name(), n); }
    let conv = r.runs.iter().filter(|x| x.converged).count();
    let evals: usize = r.runs.iter().map(|x| x.evaluations).sum();
    println!("converged {conv}, mean evals {}", evals as f64 / r.runs.len() as f64);
    for o in r.optima.iter().take(8) {
        let run = &r.runs[o.representative];
        println!("{:8.3} W  {:?} x{} {:?}", o.power_w, run.variables.map(|v| (v*100.0).round()/100.0), o.count, o.class);
    }
}
