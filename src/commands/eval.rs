//! `eval`: one wingbeat's evaluation as the fields and JSON object every face prints, its
//! energy budget's fields and a trace's columns.

use super::*;

/// One wingbeat's evaluation and energy budget, by the fast path a solve uses (so `eval` at a
/// stored solution's kinematics gives its stored power).
pub fn evaluate(
    model: &Model,
    condition: &FlightCondition,
    wingbeat: &Wingbeat<f64>,
) -> (Evaluation<f64>, EnergyBudget) {
    model.evaluate_with_budget(condition, wingbeat)
}

/// One value of an output object: a number, an `[x, z]` pair, or a name.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Field {
    /// A number.
    Number(f64),
    /// A pair `[x, z]`.
    Pair([f64; 2]),
    /// A name (a mode).
    Text(&'static str),
}

/// Which of the eight variables an output of the wingbeats `rows` (user units) shows: the
/// paper's five always, each of the asymmetry's where some row's is not the paper's.
pub fn shown_variables<'a>(
    rows: impl IntoIterator<Item = &'a [f64; VARIABLE_COUNT]>,
) -> [bool; VARIABLE_COUNT] {
    let mut shown = Variable::EVERY.map(|v| v.paper_value().is_none());
    for row in rows {
        for v in Variable::ASYMMETRY {
            shown[v.index()] |= v.paper_value() != Some(row[v.index()]);
        }
    }
    shown
}

/// The fields of the object `eval --json` prints, by key: the inputs (the climb angle and the
/// `variables` in user units, as given, those `shown` of them: [`shown_variables`]), the
/// forces, the power and its parts, and the energy budget. [`eval_json`] makes the object; the
/// Python package makes its dicts and tables from the same list.
pub fn eval_fields(
    model: &Model,
    condition: &FlightCondition,
    (climb_deg, variables): (f64, [f64; VARIABLE_COUNT]),
    shown: &[bool; VARIABLE_COUNT],
    evaluation: &Evaluation<f64>,
    budget: &EnergyBudget,
) -> Vec<(&'static str, Field)> {
    let settings = model.settings();
    let mut fields = vec![
        ("speed_mps", Field::Number(condition.speed_mps)),
        ("climb_deg", Field::Number(climb_deg)),
    ];
    for v in Variable::EVERY {
        if shown[v.index()] {
            fields.push((v.key(), Field::Number(variables[v.index()])));
        }
    }
    fields.extend([
        ("power_mode", Field::Text(settings.power.name())),
        ("induced_mode", Field::Text(settings.induced.name())),
        ("required_force_n", Field::Pair(evaluation.required_force_n)),
        ("mean_force_n", Field::Pair(evaluation.mean_force_n)),
        ("residual_n", Field::Pair(evaluation.residual_n())),
        (
            "induced_velocity_mps",
            Field::Pair(evaluation.induced_velocity_mps),
        ),
        ("disc_area_m2", Field::Number(evaluation.disc_area_m2)),
        ("power_w", Field::Number(evaluation.power_w)),
        (
            "aerodynamic_power_w",
            Field::Number(evaluation.aerodynamic_power_w),
        ),
        (
            "inertial_power_w",
            Field::Number(evaluation.inertial_power_w()),
        ),
        (
            "min_hand_clearance_m",
            Field::Number(evaluation.min_hand_clearance_m),
        ),
    ]);
    fields.extend(budget_fields(budget).map(|(k, v)| (k, Field::Number(v))));
    fields
}

/// The object `eval --json` prints ([`eval_fields`]).
pub fn eval_json(
    model: &Model,
    condition: &FlightCondition,
    climb_deg: f64,
    variables: [f64; VARIABLE_COUNT],
    evaluation: &Evaluation<f64>,
    budget: &EnergyBudget,
) -> Value {
    let fields = eval_fields(
        model,
        condition,
        (climb_deg, variables),
        &shown_variables([&variables]),
        evaluation,
        budget,
    );
    let object: serde_json::Map<String, Value> = fields
        .into_iter()
        .map(|(key, field)| {
            let value = match field {
                Field::Number(x) => json!(x),
                Field::Pair(p) => json!(p),
                Field::Text(t) => json!(t),
            };
            (key.to_string(), value)
        })
        .collect();
    Value::Object(object)
}

/// The energy budget's five keys and values.
pub fn budget_fields(budget: &EnergyBudget) -> [(&'static str, f64); 5] {
    [
        ("flight_power_w", budget.flight_power_w),
        ("induced_power_w", budget.induced_power_w),
        ("profile_power_w", budget.profile_power_w),
        ("aerodynamic_work_w", budget.aerodynamic_work_w),
        ("energy_deficit_w", budget.energy_deficit_w()),
    ]
}

/// The budget's five keys on a JSON object.
pub(super) fn add_budget(object: &mut Value, budget: &EnergyBudget) {
    for (key, value) in budget_fields(budget) {
        object[key] = json!(value);
    }
}

/// The columns of a trace (`eval --trace`, and the Python package's `trace`), in order.
pub const TRACE_COLUMNS: [&str; 15] = [
    "phase",
    "elevation_deg",
    "pronation_deg",
    "stroke_plane_deg",
    "extension",
    "circumduction_deg",
    "power_w",
    "force_x_n",
    "force_y_n",
    "force_z_n",
    "tip_x_m",
    "tip_y_m",
    "tip_z_m",
    "alpha_three_quarter_span_deg",
    "profile_power_w",
];

/// One trace row's values, in the order of [`TRACE_COLUMNS`].
pub fn trace_values(row: &TraceRow) -> [f64; 15] {
    [
        row.phase,
        row.elevation_deg,
        row.pronation_deg,
        row.stroke_plane_deg,
        row.extension,
        row.circumduction_deg,
        row.power_w,
        row.force_n[0],
        row.force_n[1],
        row.force_n[2],
        row.tip_m[0],
        row.tip_m[1],
        row.tip_m[2],
        row.alpha_three_quarter_span_deg,
        row.profile_power_w,
    ]
}

/// The key of component `axis` (`x` or `z`) of the pair field `key`, for tables with one column
/// per number: `required_force_n` gives `required_force_x_n`, `induced_velocity_mps` gives
/// `induced_velocity_x_mps`.
pub fn pair_component_key(key: &str, axis: char) -> String {
    match key.rsplit_once('_') {
        Some((name, unit)) => format!("{name}_{axis}_{unit}"),
        None => format!("{key}_{axis}"),
    }
}
