//! Command-line arguments shared by several commands, and their validation (every message names
//! the flag and the allowed range).

use anyhow::Context;
use clap::{Args, ValueEnum};
use std::path::PathBuf;
use wingbeat::input::{load_bird, load_polar};
use wingbeat::physics::limits::Invalid;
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

/// A refusal from a settings type's `validate()`, said of the flag that gave the value.
pub fn flag_error(invalid: Invalid) -> UsageError {
    let flag = format!(
        "--{}",
        wingbeat::commands::argument_name(&invalid.key).replace('_', "-")
    );
    UsageError(wingbeat::commands::refusal(&flag, &invalid))
}

/// `--accuracy`, `--restarts` and `--max-evaluations`, by the solver settings' own check.
pub fn check_solver_flags(settings: &wingbeat::optimise::SolverSettings) -> Result<(), UsageError> {
    settings.validate().map_err(flag_error)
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
    /// Multiply the polar's tabulated lift coefficients (docs/model.md section 10).
    #[arg(long, default_value_t = 1.0, value_name = "X")]
    pub lift_scale: f64,
    /// Multiply the polar's tabulated drag coefficients.
    #[arg(long, default_value_t = 1.0, value_name = "X")]
    pub drag_scale: f64,
    /// Multiply every chord of the planform.
    #[arg(long, default_value_t = 1.0, value_name = "X")]
    pub chord_scale: f64,
    /// Multiply the actuator-disc area.
    #[arg(long, default_value_t = 1.0, value_name = "X")]
    pub disc_area_scale: f64,
}

impl ModelArgs {
    /// The model settings, validated.
    pub fn settings(&self) -> Result<ModelSettings, UsageError> {
        let settings = ModelSettings {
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
            wing_mass_override_kg: self.wing_mass,
            sigma_max_rad: self.sigma_max.to_radians(),
            lift_scale: self.lift_scale,
            drag_scale: self.drag_scale,
            chord_scale: self.chord_scale,
            disc_area_scale: self.disc_area_scale,
        };
        settings.validate().map_err(flag_error)?;
        Ok(settings)
    }

    /// The bird, the polar and the model.
    pub fn model(&self) -> anyhow::Result<Model> {
        let settings = self.settings()?;
        let bird = match &self.bird {
            Some(path) => load_bird(path).context("--bird")?,
            None => Bird::pigeon(),
        };
        let polar = match &self.polar {
            Some(path) => load_polar(path).context("--polar")?,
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
        let condition = wingbeat::physics::FlightCondition::new(self.speed, self.climb);
        condition.validate().map_err(flag_error)?;
        Ok(condition)
    }
}
