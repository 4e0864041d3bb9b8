//! Command-line arguments shared by several commands. The model, problem and solver options are
//! the library's option sets (`wingbeat::options`), flattened into each command; a refusal names
//! the flag by the library's one table of names.

use clap::Args;
use wingbeat::Interface;
use wingbeat::physics::limits::Invalid;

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
    UsageError(
        wingbeat::input::InputError::argument(&invalid.key, invalid.message)
            .message(Interface::CommandLine),
    )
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

/// The beat's asymmetry flags of a given wingbeat (`eval`, `draw`): each the paper's value
/// where not given.
#[derive(Debug, Clone, Args)]
pub struct AsymmetryArgs {
    /// Elevation offset, degrees: the elevation the wing beats about (the paper's 0).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub elevation_offset: Option<f64>,
    /// Pronation offset, degrees (the paper's 0).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub pronation_offset: Option<f64>,
    /// The downstroke's share of the beat, 0.1 to 0.9 (the paper's 0.5).
    #[arg(long, value_name = "TAU")]
    pub downstroke_share: Option<f64>,
}

impl AsymmetryArgs {
    /// The eight variables (user units) of the paper's five `five` and these flags.
    pub fn variables(&self, five: [f64; 5]) -> [f64; wingbeat::physics::VARIABLE_COUNT] {
        let mut variables = wingbeat::optimise::with_paper_asymmetry(five);
        let given = [
            self.elevation_offset,
            self.pronation_offset,
            self.downstroke_share,
        ];
        for (variable, value) in wingbeat::optimise::Variable::ASYMMETRY.iter().zip(given) {
            if let Some(value) = value {
                variables[variable.index()] = value;
            }
        }
        variables
    }
}
