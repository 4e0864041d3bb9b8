//! `solve`: one condition's runs as the JSON object `solve --json` prints.

use super::*;

/// One run as `solve --json` prints it, with the variables `shown` ([`shown_variables`]).
pub fn run_json(
    run: &RunResult,
    class: Option<OptimumClass>,
    shown: &[bool; VARIABLE_COUNT],
) -> Value {
    let mut object = json!({
        "start_index": run.start_index,
        "converged": run.converged,
        "reason": run.reason.name(),
        "power_w": run.power_w,
        "class": class,
        "iterations": run.iterations,
        "evaluations": run.evaluations,
        "value_passes": run.passes.value,
        "gradient_passes": run.passes.gradient,
        "residual_x_n": run.residual_n[0],
        "residual_z_n": run.residual_n[1],
    });
    for v in Variable::EVERY {
        if shown[v.index()] {
            object[v.key()] = json!(run.variables[v.index()]);
        }
    }
    add_budget(&mut object, &run.energy);
    if !run.detail.is_empty() {
        object["detail"] = json!(run.detail);
    }
    object
}

/// The object `solve --json` prints: the condition, the global run and every run (each with
/// the asymmetry's keys where some run's is not the paper's).
pub fn solve_json(result: &ConditionResult, climb_deg: f64) -> Value {
    let shown = shown_variables(result.runs.iter().map(|r| &r.variables));
    let runs: Vec<Value> = result
        .runs
        .iter()
        .zip(&result.classes)
        .map(|(r, c)| run_json(r, *c, &shown))
        .collect();
    let global = result
        .global()
        .map(|g| run_json(g, Some(OptimumClass::Global), &shown));
    json!({
        "speed_mps": result.speed_mps,
        "climb_deg": climb_deg,
        "global": global,
        "runs": runs,
    })
}
