//! A sweep as the database stores it: its canonical JSON (bird and polar contents included),
//! whose SHA-256 tells a changed sweep from the same one, and back.

use crate::optimise::{ProblemSpec, SolverSettings};
use crate::physics::{Bird, ModelSettings, Polar};
use crate::sweep::definition::{SweepDefinition, Vary};

impl SweepDefinition {
    /// Canonical JSON of everything that determines the sweep's results (bird and polar
    /// contents included, so that a changed bird file counts as a changed sweep). Keys are
    /// sorted, so equal definitions give equal text and equal hashes.
    pub fn canonical_json(&self) -> String {
        let mut value = serde_json::json!({
            "name": self.name,
            "description": self.description,
            "speeds_mps": self.speeds_mps,
            "climbs_deg": self.climbs_deg,
            "problem": self.problem,
            "solver": self.solver,
            "model": self.model,
            "bird": self.bird,
            "polar_csv": self.polar.source_csv(),
        });
        // Only where used, so that a sweep without parameter axes keeps its hash.
        if !self.parameters.is_empty() {
            value["parameters"] = serde_json::json!(self.parameters);
            value["vary"] = serde_json::json!(self.vary);
        }
        value.to_string()
    }

    /// Rebuilds a definition from its canonical JSON (as stored with a sweep).
    pub fn from_canonical_json(text: &str) -> crate::Result<Self> {
        #[derive(serde::Deserialize)]
        struct Stored {
            name: String,
            description: String,
            speeds_mps: Vec<f64>,
            climbs_deg: Vec<f64>,
            problem: ProblemSpec,
            solver: SolverSettings,
            model: ModelSettings,
            bird: Bird,
            polar_csv: String,
            #[serde(default)]
            parameters: Vec<(String, Vec<f64>)>,
            #[serde(default)]
            vary: Vary,
        }
        let s: Stored = serde_json::from_str(text)
            .map_err(|e| crate::Error::Stored(format!("stored sweep definition: {e}")))?;
        let polar = Polar::from_csv_str(&s.polar_csv)
            .map_err(|e| crate::Error::Stored(format!("stored polar: {e}")))?;
        Ok(Self {
            name: s.name,
            description: s.description,
            speeds_mps: s.speeds_mps,
            climbs_deg: s.climbs_deg,
            problem: s.problem,
            solver: s.solver,
            model: s.model,
            bird: s.bird,
            polar,
            parameters: s.parameters,
            vary: s.vary,
            notes: Vec::new(),
        })
    }
}
