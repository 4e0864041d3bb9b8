//! Command-line arguments shared by several commands, and their validation (every message names
//! the flag and the allowed range).

use clap::{Args, ValueEnum};
use std::path::PathBuf;
use wingbeat::input::{POSITIVE, check_range};
use wingbeat::physics::{Bird, InducedMode, Model, ModelSettings, Polar, PowerMode};

/// A command-line error: printed as `error: ...` with exit status 2.
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// Checks a flag's value against a range.
pub fn check_flag(
    flag: &str,
    value: f64,
    range: std::ops::RangeInclusive<f64>,
    unit: &str,
) -> Result<(), UsageError> {
    check_range(value, &range, unit)
        .map_err(|m| UsageError(format!("invalid value for {flag}: {m}")))
}

/// `--accuracy`, `--restarts` and `--max-evaluations`, against the solver's own ranges.
pub fn check_solver_flags(settings: &wingbeat::optimise::SolverSettings) -> Result<(), UsageError> {
    use wingbeat::optimise::slsqp::{ACCURACY_RANGE, MAX_EVALUATIONS_RANGE, RESTARTS_RANGE};
    check_flag("--accuracy", settings.accuracy, ACCURACY_RANGE, "")?;
    check_flag(
        "--restarts",
        f64::from(settings.restarts),
        RESTARTS_RANGE,
        "",
    )?;
    check_flag(
        "--max-evaluations",
        f64::from(settings.max_evaluations),
        MAX_EVALUATIONS_RANGE,
        "",
    )
}

/// `--power`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum PowerArg {
    /// The paper's point-mass power.
    Point,
    /// Aerodynamic work at each strip's velocity.
    Distributed,
}

/// `--induced`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum InducedArg {
    /// From the force the flight condition requires.
    Required,
    /// From the wings' own mean force (fixed-point iteration).
    Iterated,
}

/// Options of the model.
#[derive(Debug, Clone, Args)]
pub struct ModelArgs {
    /// Bird file (TOML; see docs/bird-file.md); default: the built-in pigeon.
    #[arg(long, value_name = "FILE")]
    pub bird: Option<PathBuf>,
    /// Polar file (CSV `reynolds,alpha_deg,cl,cd`); default: the built-in NACA 6409 table.
    #[arg(long, value_name = "FILE")]
    pub polar: Option<PathBuf>,
    /// Wing mass override, kg (0 is the paper's massless case).
    #[arg(long, value_name = "KG")]
    pub wing_mass: Option<f64>,
    /// How power is computed.
    #[arg(long, value_enum, default_value = "point")]
    pub power: PowerArg,
    /// How the induced velocity is found.
    #[arg(long, value_enum, default_value = "required")]
    pub induced: InducedArg,
    /// Time points per wingbeat (N).
    #[arg(long, default_value_t = 400, value_name = "N")]
    pub time_steps: usize,
    /// Blade-element strips per wing (J).
    #[arg(long, default_value_t = 32, value_name = "J")]
    pub strips: usize,
    /// Cost of negative work relative to positive work, 0 to 1.
    #[arg(long, default_value_t = 1.0, value_name = "K")]
    pub negative_work_factor: f64,
    /// Hand-wing circumduction at full flexion, degrees.
    #[arg(long, default_value_t = 0.0, value_name = "DEG")]
    pub sigma_max: f64,
}

/// Reads a file for a flag, with a message naming both.
pub fn read_file(flag: &str, path: &PathBuf) -> Result<String, UsageError> {
    std::fs::read_to_string(path).map_err(|e| {
        UsageError(format!(
            "{flag} {}: cannot read the file: {e}",
            path.display()
        ))
    })
}

impl ModelArgs {
    /// The model settings, validated.
    pub fn settings(&self) -> Result<ModelSettings, UsageError> {
        if !(4..=100_000).contains(&self.time_steps) {
            return Err(UsageError(format!(
                "invalid value for --time-steps: {}; allowed 4 to 100000",
                self.time_steps
            )));
        }
        if !(1..=10_000).contains(&self.strips) {
            return Err(UsageError(format!(
                "invalid value for --strips: {}; allowed 1 to 10000",
                self.strips
            )));
        }
        check_flag(
            "--negative-work-factor",
            self.negative_work_factor,
            0.0..=1.0,
            "",
        )?;
        check_flag("--sigma-max", self.sigma_max, -90.0..=90.0, "deg")?;
        if let Some(m) = self.wing_mass {
            check_flag("--wing-mass", m, 0.0..=100.0, "kg")?;
        }
        Ok(ModelSettings {
            time_steps: self.time_steps,
            strips: self.strips,
            power: match self.power {
                PowerArg::Point => PowerMode::Point,
                PowerArg::Distributed => PowerMode::Distributed,
            },
            induced: match self.induced {
                InducedArg::Required => InducedMode::Required,
                InducedArg::Iterated => InducedMode::Iterated,
            },
            negative_work_factor: self.negative_work_factor,
            wing_mass_kg: self.wing_mass,
            sigma_max_rad: self.sigma_max.to_radians(),
        })
    }

    /// The bird, the polar and the model.
    pub fn model(&self) -> Result<Model, Box<dyn std::error::Error>> {
        let settings = self.settings()?;
        let bird = match &self.bird {
            Some(path) => {
                Bird::from_toml_str(&read_file("--bird", path)?, &path.display().to_string())?
            }
            None => Bird::pigeon(),
        };
        let polar = match &self.polar {
            Some(path) => {
                Polar::from_csv_str(&read_file("--polar", path)?, &path.display().to_string())?
            }
            None => Polar::default_naca6409(),
        };
        Ok(Model::new(bird, polar, settings))
    }
}

/// Flight condition flags.
#[derive(Debug, Clone, Args)]
pub struct ConditionArgs {
    /// Flight speed, m/s (0 is hover).
    #[arg(long, value_name = "M/S", allow_negative_numbers = true)]
    pub speed: f64,
    /// Climb angle, degrees (negative descends).
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "DEG",
        allow_negative_numbers = true
    )]
    pub climb: f64,
}

impl ConditionArgs {
    /// The condition, validated.
    pub fn condition(&self) -> Result<wingbeat::physics::FlightCondition, UsageError> {
        check_flag("--speed", self.speed, 0.0..=100.0, "m/s")?;
        check_flag("--climb", self.climb, -90.0..=90.0, "deg")?;
        Ok(wingbeat::physics::FlightCondition::new(
            self.speed, self.climb,
        ))
    }
}

/// `POSITIVE` re-exported for flag ranges.
pub const GREATER_THAN_ZERO: f64 = POSITIVE;
