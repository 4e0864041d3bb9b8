//! The optimisation variables (the paper's five and the beat's asymmetry), their bounds, fixed
//! values and start grid (docs/model.md section 8). Internal units are Hz, radians and fractions; user units are Hz, degrees and
//! fractions, converted only here and at the edges.

use serde::{Deserialize, Serialize};
use wingbeat_physics::VARIABLE_COUNT;
use wingbeat_physics::limits::{Invalid, Limit};

/// One of the wingbeat variables: the paper's five in its order, then the asymmetry's three.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variable {
    /// Wingbeat frequency `f`.
    Frequency,
    /// Elevation amplitude `Phi`.
    ElevationAmplitude,
    /// Pronation amplitude `Theta`.
    PronationAmplitude,
    /// Stroke-plane angle `gamma`.
    StrokePlane,
    /// Upstroke extension amplitude `E`.
    ExtensionAmplitude,
    /// Elevation offset `Phi0` (fixed at the paper's 0 unless freed).
    ElevationOffset,
    /// Pronation offset `Theta0` (fixed at the paper's 0 unless freed).
    PronationOffset,
    /// The downstroke's share `tau` of the period (fixed at the paper's 1/2 unless freed).
    DownstrokeShare,
}

/// A variable is written as its key with its unit (`frequency_hz`), as in the database.
impl Serialize for Variable {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.key())
    }
}

impl Variable {
    /// The paper's five, in the order `(f, Phi, Theta, gamma, E)`.
    pub const ALL: [Variable; 5] = [
        Variable::Frequency,
        Variable::ElevationAmplitude,
        Variable::PronationAmplitude,
        Variable::StrokePlane,
        Variable::ExtensionAmplitude,
    ];

    /// The asymmetry's three, `(Phi0, Theta0, tau)`: each fixed at the paper's value unless a
    /// problem gives it bounds.
    pub const ASYMMETRY: [Variable; 3] = [
        Variable::ElevationOffset,
        Variable::PronationOffset,
        Variable::DownstrokeShare,
    ];

    /// All eight, the paper's five then the asymmetry's three.
    pub const EVERY: [Variable; VARIABLE_COUNT] = [
        Variable::Frequency,
        Variable::ElevationAmplitude,
        Variable::PronationAmplitude,
        Variable::StrokePlane,
        Variable::ExtensionAmplitude,
        Variable::ElevationOffset,
        Variable::PronationOffset,
        Variable::DownstrokeShare,
    ];

    /// Position in the variable array.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The name with its user unit, as in `solve --json` and the database.
    pub fn key(self) -> &'static str {
        [
            "frequency_hz",
            "elevation_amplitude_deg",
            "pronation_amplitude_deg",
            "stroke_plane_deg",
            "extension_amplitude",
            "elevation_offset_deg",
            "pronation_offset_deg",
            "downstroke_share",
        ][self.index()]
    }

    /// The bare name.
    pub fn name(self) -> &'static str {
        [
            "frequency",
            "elevation_amplitude",
            "pronation_amplitude",
            "stroke_plane",
            "extension_amplitude",
            "elevation_offset",
            "pronation_offset",
            "downstroke_share",
        ][self.index()]
    }

    /// Parses either the bare name or the name with its unit.
    pub fn parse(text: &str) -> Option<Self> {
        Self::EVERY
            .into_iter()
            .find(|v| v.name() == text || v.key() == text)
    }

    /// Whether the user unit is degrees.
    pub fn is_angle(self) -> bool {
        matches!(
            self,
            Self::ElevationAmplitude
                | Self::PronationAmplitude
                | Self::StrokePlane
                | Self::ElevationOffset
                | Self::PronationOffset
        )
    }

    /// User unit → internal unit.
    pub fn from_user(self, value: f64) -> f64 {
        if self.is_angle() {
            value.to_radians()
        } else {
            value
        }
    }

    /// Internal unit → user unit.
    pub fn to_user(self, value: f64) -> f64 {
        if self.is_angle() {
            value.to_degrees()
        } else {
            value
        }
    }

    /// The user unit's symbol.
    pub fn unit(self) -> &'static str {
        match self {
            Self::Frequency => "Hz",
            Self::ExtensionAmplitude | Self::DownstrokeShare => "",
            _ => "deg",
        }
    }

    /// The widest values that make physical sense, user units: a bound, a fixed value or an
    /// `eval` flag outside is refused.
    pub const fn physical_limit(self) -> Limit {
        match self {
            Self::Frequency => Limit::new(0.1, 100.0, "Hz"),
            Self::ElevationAmplitude => Limit::new(0.0, 90.0, "deg"),
            Self::PronationAmplitude => Limit::new(0.0, 180.0, "deg"),
            Self::StrokePlane => Limit::new(-180.0, 90.0, "deg"),
            Self::ExtensionAmplitude => Limit::new(0.0, 1.0, ""),
            Self::ElevationOffset | Self::PronationOffset => Limit::new(-90.0, 90.0, "deg"),
            // A half of a tenth of the beat runs its phase five times as fast as the paper's.
            Self::DownstrokeShare => Limit::new(0.1, 0.9, ""),
        }
    }

    /// The paper's bounds (Table 2; the stroke-plane upper bound is docs/model.md's choice), user units.
    /// The asymmetry's are this program's: offsets of ±30° and a downstroke of 30–70% of the
    /// beat, which hold the range pigeons are measured in (docs/model.md section 8).
    pub fn default_bounds(self) -> (f64, f64) {
        match self {
            Self::Frequency => (3.0, 9.0),
            Self::ElevationAmplitude => (0.0, 75.0),
            Self::PronationAmplitude => (0.0, 90.0),
            Self::StrokePlane => (-90.0, 0.0),
            Self::ExtensionAmplitude => (0.0, 1.0),
            Self::ElevationOffset | Self::PronationOffset => (-30.0, 30.0),
            Self::DownstrokeShare => (0.3, 0.7),
        }
    }

    /// The value the paper fixes an asymmetry variable at, user units (`None` for the paper's
    /// own five, free by default).
    pub fn paper_value(self) -> Option<f64> {
        match self {
            Self::ElevationOffset | Self::PronationOffset => Some(0.0),
            Self::DownstrokeShare => Some(0.5),
            _ => None,
        }
    }
}

/// The paper's five of the eight variables (what the store's job rows keep of a start: its
/// asymmetry follows from the definition and the start's index).
pub fn paper_five(x: [f64; VARIABLE_COUNT]) -> [f64; 5] {
    [x[0], x[1], x[2], x[3], x[4]]
}

/// The eight variables of the paper's five with the paper's asymmetry, user units.
pub fn with_paper_asymmetry(x: [f64; 5]) -> [f64; VARIABLE_COUNT] {
    Variable::EVERY.map(|v| v.paper_value().unwrap_or_else(|| x[v.index()]))
}

/// Whether the eight variables `values` (user units) have the paper's asymmetry: no offsets
/// and a downstroke of half the beat.
pub fn has_paper_asymmetry(values: &[f64; VARIABLE_COUNT]) -> bool {
    Variable::ASYMMETRY
        .iter()
        .all(|&v| v.paper_value() == Some(values[v.index()]))
}

/// The frequency ceiling used when a problem asks for none (`frequency_ceiling = "none"`): far
/// above any bird's wingbeat so that it never binds, but finite so that the variables can be
/// scaled to [0, 1].
pub const UNBOUNDED_FREQUENCY_CEILING_HZ: f64 = 40.0;

/// The most starts a Sobol design takes (the sequence's own limit, 2^16).
pub const SOBOL_START_LIMIT: Limit = Limit::new(1.0, 65536.0, "starts");

/// The starts of a space-filling design: `count` points of an Owen-scrambled Sobol sequence
/// (Burley 2020, the `sobol_burley` crate) over the free variables' box, scrambled by `seed`,
/// so that a problem's starts are the same on every run and every machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SobolStarts {
    /// How many starts.
    pub count: usize,
    /// The scramble's seed.
    pub seed: u32,
}

impl SobolStarts {
    /// The paper's budget of starts (3⁵), the count when none is given.
    pub const DEFAULT_COUNT: usize = 243;
}

/// The coarsest stride's allowed range (a power of two).
pub const STRIDE_LIMIT: Limit = Limit::whole(1.0, 1024.0);
/// The seeds' allowed range.
pub const SEEDS_LIMIT: Limit = Limit::whole(1.0, 64.0);
/// The space-filling starts' allowed range.
pub const SPACE_FILLING_LIMIT: Limit = Limit::whole(0.0, 1024.0);

/// The continuation design's settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContinuationDesign {
    /// The coarse lattice's stride `k` along every axis (a power of two).
    pub stride: usize,
    /// At most this many distinct optima of the parents as starts.
    pub seeds: usize,
    /// This many space-filling (Sobol) starts besides.
    pub space_filling: usize,
    /// At a mode switch, this many space-filling starts in place of `space_filling`.
    pub switch_space_filling: usize,
}

impl Default for ContinuationDesign {
    fn default() -> Self {
        Self {
            stride: 8,
            seeds: 4,
            space_filling: 4,
            switch_space_filling: 32,
        }
    }
}

impl ContinuationDesign {
    /// Checks each setting; the message names the key and the allowed range.
    pub fn validate(&self) -> Result<(), Invalid> {
        STRIDE_LIMIT.check("continuation_stride", self.stride as f64)?;
        if !self.stride.is_power_of_two() {
            return Err(Invalid::new(
                "continuation_stride",
                format!("{} is not a power of two (1, 2, 4, 8, ...)", self.stride),
            ));
        }
        SEEDS_LIMIT.check("continuation_seeds", self.seeds as f64)?;
        SPACE_FILLING_LIMIT.check("continuation_space_filling", self.space_filling as f64)?;
        SPACE_FILLING_LIMIT.check(
            "continuation_switch_space_filling",
            self.switch_space_filling as f64,
        )?;
        Ok(())
    }
}

/// Bounds, fixed values and constraints of one optimisation, in user units (Hz, degrees).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemSpec {
    /// Lower bounds, user units, in the order of [`Variable::EVERY`] (stored as the paper's
    /// five alone while the asymmetry's are the defaults, so that the paper's definitions keep
    /// their hashes).
    #[serde(with = "eight::lower")]
    pub lower: [f64; VARIABLE_COUNT],
    /// Upper bounds, user units.
    #[serde(with = "eight::upper")]
    pub upper: [f64; VARIABLE_COUNT],
    /// Fixed values, user units (`None` where the variable is free; the asymmetry's are fixed
    /// at the paper's values unless freed).
    #[serde(with = "eight::fixed")]
    pub fixed: [Option<f64>; VARIABLE_COUNT],
    /// Whether the wing-intersection constraint is imposed.
    pub intersection: bool,
    /// Start levels per free variable (3 gives the paper's 3⁵ = 243 starts).
    pub levels: usize,
    /// A space-filling design of starts in place of the `levels` grid, where given (absent
    /// from a stored definition that has none, so that the grid's definitions keep their
    /// hashes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sobol: Option<SobolStarts>,
    /// A sweep's continuation design, where given: the coarse lattice takes the starts above,
    /// every finer condition its solved neighbours' optima (absent where none, so that the
    /// other definitions keep their hashes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub continuation: Option<ContinuationDesign>,
}

impl Default for ProblemSpec {
    fn default() -> Self {
        let bounds = Variable::EVERY.map(Variable::default_bounds);
        Self {
            lower: bounds.map(|b| b.0),
            upper: bounds.map(|b| b.1),
            fixed: Variable::EVERY.map(Variable::paper_value),
            intersection: false,
            levels: 3,
            sobol: None,
            continuation: None,
        }
    }
}

impl ProblemSpec {
    /// Checks every bound, fixed value and the level count; the message names the variable and
    /// the allowed range.
    /// Keys are as in a sweep file's `[problem]` table: `bounds.<variable>`, `fix.<variable>`,
    /// `levels`, `fix`.
    pub fn validate(&self) -> Result<(), Invalid> {
        for v in Variable::EVERY {
            let i = v.index();
            let limit = v.physical_limit();
            for (what, value) in [
                ("lower bound", self.lower[i]),
                ("upper bound", self.upper[i]),
            ] {
                if !limit.allows(value) {
                    return Err(Invalid::new(
                        &format!("bounds.{}", v.key()),
                        format!("{what} {value} is outside the physical range {limit}"),
                    ));
                }
            }
            if self.lower[i] > self.upper[i] {
                return Err(Invalid::new(
                    &format!("bounds.{}", v.key()),
                    format!(
                        "lower bound {} is above upper bound {}",
                        self.lower[i], self.upper[i]
                    ),
                ));
            }
            if let Some(value) = self.fixed[i]
                && !(value.is_finite() && value >= self.lower[i] && value <= self.upper[i])
            {
                return Err(Invalid::new(
                    &format!("fix.{}", v.key()),
                    format!(
                        "fixed value {value} is outside the bounds {} to {} {unit}",
                        self.lower[i],
                        self.upper[i],
                        unit = v.unit()
                    ),
                ));
            }
        }
        if !(1..=9).contains(&self.levels) {
            return Err(Invalid::new(
                "levels",
                format!("{} start levels; allowed 1 to 9", self.levels),
            ));
        }
        if let Some(sobol) = self.sobol {
            SOBOL_START_LIMIT.check("sobol_starts", sobol.count as f64)?;
        }
        if let Some(continuation) = self.continuation {
            continuation.validate()?;
        }
        if self.free_variables().is_empty() {
            return Err(Invalid::new(
                "fix",
                "every variable is fixed; at least one must be free",
            ));
        }
        Ok(())
    }

    /// The free variables, in order.
    pub fn free_variables(&self) -> Vec<Variable> {
        Variable::EVERY
            .into_iter()
            .filter(|v| self.fixed[v.index()].is_none())
            .collect()
    }

    /// Number of starts: the Sobol design's count, or `levels` to the power of the free
    /// variable count.
    pub fn start_count(&self) -> usize {
        match self.sobol {
            Some(sobol) => sobol.count,
            None => self.levels.pow(self.free_variables().len() as u32),
        }
    }

    /// Start `index` in user units. On the grid the free variables take levels
    /// `lo + (hi - lo)·l/(L - 1)` (the middle for one level) in mixed radix with the extension
    /// amplitude fastest; in a Sobol design free variable `d` (in order) takes
    /// `lo + (hi - lo)·s(index, d, seed)`.
    pub fn start_point(&self, index: usize) -> [f64; VARIABLE_COUNT] {
        let free = self.free_variables();
        let mut point = [0.0; VARIABLE_COUNT];
        if let Some(sobol) = self.sobol {
            for (dimension, v) in free.iter().enumerate() {
                let i = v.index();
                // Within the 2^16 samples the sequence has (the count's limit).
                let fraction = f64::from(sobol_burley::sample(
                    index as u32,
                    dimension as u32,
                    sobol.seed,
                ));
                point[i] = self.lower[i] + (self.upper[i] - self.lower[i]) * fraction;
            }
        } else {
            self.grid_point(index, &free, &mut point);
        }
        for v in Variable::EVERY {
            if let Some(value) = self.fixed[v.index()] {
                point[v.index()] = value;
            }
        }
        point
    }

    /// Whether any asymmetry variable is free (then gradients take eight directions).
    pub fn frees_asymmetry(&self) -> bool {
        Variable::ASYMMETRY
            .iter()
            .any(|v| self.fixed[v.index()].is_none())
    }

    fn grid_point(&self, index: usize, free: &[Variable], point: &mut [f64; VARIABLE_COUNT]) {
        let levels = self.levels;
        let mut rest = index;
        for v in free.iter().rev() {
            let i = v.index();
            let level = rest % levels;
            rest /= levels;
            let fraction = if levels == 1 {
                0.5
            } else {
                level as f64 / (levels - 1) as f64
            };
            point[i] = self.lower[i] + (self.upper[i] - self.lower[i]) * fraction;
        }
    }
}

/// Serialises the eight variables' bounds or fixed values as the paper's five while the
/// asymmetry's three are their defaults (so that a definition without asymmetry is stored as
/// before), else all eight; reads either, the missing three their defaults.
pub(crate) mod eight {
    use super::{VARIABLE_COUNT, Variable};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    fn write<T: Copy + PartialEq + Serialize, S: Serializer>(
        values: &[T; VARIABLE_COUNT],
        defaults: [T; VARIABLE_COUNT],
        serializer: S,
    ) -> Result<S::Ok, S::Error> {
        if values[5..] == defaults[5..] {
            values[..5].serialize(serializer)
        } else {
            values.serialize(serializer)
        }
    }

    fn read<'de, T: Copy + Deserialize<'de>, D: Deserializer<'de>>(
        deserializer: D,
        mut defaults: [T; VARIABLE_COUNT],
    ) -> Result<[T; VARIABLE_COUNT], D::Error> {
        let values = Vec::<T>::deserialize(deserializer)?;
        if values.len() != 5 && values.len() != VARIABLE_COUNT {
            return Err(serde::de::Error::invalid_length(
                values.len(),
                &"the paper's five variables or all eight",
            ));
        }
        defaults[..values.len()].copy_from_slice(&values);
        Ok(defaults)
    }

    macro_rules! field {
        ($name:ident, $t:ty, $defaults:expr) => {
            pub mod $name {
                use super::*;
                pub fn serialize<S: Serializer>(
                    values: &[$t; VARIABLE_COUNT],
                    serializer: S,
                ) -> Result<S::Ok, S::Error> {
                    write(values, $defaults, serializer)
                }
                pub fn deserialize<'de, D: Deserializer<'de>>(
                    deserializer: D,
                ) -> Result<[$t; VARIABLE_COUNT], D::Error> {
                    read(deserializer, $defaults)
                }
            }
        };
    }

    field!(lower, f64, Variable::EVERY.map(|v| v.default_bounds().0));
    field!(upper, f64, Variable::EVERY.map(|v| v.default_bounds().1));
    field!(
        fixed,
        Option<f64>,
        Variable::EVERY.map(Variable::paper_value)
    );

    /// A wingbeat's values, user units, written only: the tail's defaults are the paper's
    /// asymmetry (the first five are never compared).
    pub mod values {
        use super::*;
        pub fn serialize<S: Serializer>(
            values: &[f64; VARIABLE_COUNT],
            serializer: S,
        ) -> Result<S::Ok, S::Error> {
            write(
                values,
                super::super::with_paper_asymmetry([f64::NAN; 5]),
                serializer,
            )
        }
    }
}
