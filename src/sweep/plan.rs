//! What a sweep expands into, as plain data: the store takes this and nothing else of a sweep.

/// Everything the store needs to expand a sweep: no sweep file, no model.
#[derive(Debug, Clone)]
pub struct ExpansionPlan {
    /// The sweep's unique name.
    pub name: String,
    /// Canonical JSON of the definition (stored, so that any node can rebuild it).
    pub definition_json: String,
    /// The conditions, in grid order.
    pub conditions: Vec<PlannedCondition>,
}

/// One condition of a plan, in user units as written in the sweep file.
#[derive(Debug, Clone)]
pub struct PlannedCondition {
    /// Flight speed, m/s.
    pub speed_mps: f64,
    /// Climb angle, degrees.
    pub climb_deg: f64,
    /// The condition's parameter values as a JSON object (`{}` for the sweep's own).
    pub parameters_json: String,
    /// Its start points, user units `(f Hz, Phi deg, Theta deg, gamma deg, E)`.
    pub starts: Vec<[f64; 5]>,
}

impl ExpansionPlan {
    /// Number of jobs.
    pub fn job_count(&self) -> usize {
        self.conditions.iter().map(|c| c.starts.len()).sum()
    }
}
