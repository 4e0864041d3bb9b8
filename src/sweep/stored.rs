//! A sweep as the database stores it: its canonical JSON (bird and polar contents included),
//! whose SHA-256 tells a changed sweep from the same one, and back.

use crate::optimise::{ProblemSpec, SolverSettings};
use crate::sweep::definition::{SweepDefinition, Vary};
use wingbeat_physics::{Bird, ModelSettings, Polar};

/// Something the database holds that does not read back: written by another version of the
/// program, or edited by hand. Each says which stored thing, and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Unreadable {
    /// A sweep's stored definition (its canonical JSON).
    #[error("stored sweep definition: {detail}")]
    Definition {
        /// What the parser said.
        detail: String,
    },
    /// The polar inside a stored definition.
    #[error("stored polar: {detail}")]
    Polar {
        /// What the parser said.
        detail: String,
    },
    /// A stored condition's parameter values (their JSON).
    #[error("stored condition parameters `{text}`: {detail}")]
    ConditionParameters {
        /// The stored text.
        text: String,
        /// What the parser said.
        detail: String,
    },
    /// Parameter values that the sweep's definition refuses.
    #[error("parameters {parameters} of sweep `{sweep}`: {detail}")]
    Parameters {
        /// The sweep.
        sweep: String,
        /// The values, as printed.
        parameters: String,
        /// Why they are refused.
        detail: String,
    },
    /// A sweep that was there a moment ago (another process replaced it).
    #[error("sweep `{sweep}` vanished during its expansion")]
    Vanished {
        /// The sweep.
        sweep: String,
    },
}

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
    pub fn from_canonical_json(text: &str) -> Result<Self, Unreadable> {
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
        let s: Stored = serde_json::from_str(text).map_err(|e| Unreadable::Definition {
            detail: e.to_string(),
        })?;
        let polar = Polar::from_csv_str(&s.polar_csv).map_err(|e| Unreadable::Polar {
            detail: e.to_string(),
        })?;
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
