//! Every option of the model and the solver, each defined once: its key (the name a sweep file,
//! the Python package, the database's parameter axes and the docs give it), its command-line
//! flag and value name, its doc, and how it sets the physics' own settings. From that one
//! definition come the command-line flags and their `--help` (clap's derive, flattened into
//! each command), the sweep file's `[model]` and `[solver]` tables and their refusals (serde,
//! `deny_unknown_fields`), the Python keywords and their docstrings ([`ModelOptions::KEYS`]),
//! the parameter axes ([`ModelOptions::AXES`]) and the option tables in docs/commands.md and
//! docs/sweep-file.md (checked by a test). The limits and defaults are the physics' and
//! solver's own ([`ModelSettings::validate`], [`SolverSettings::validate`]), keyed by the same
//! names.
//!
//! Adding a model option is one field of [`ModelSettings`] (its physics, default and limit) and
//! one entry here.

use crate::optimise::SolverSettings;
use std::path::PathBuf;
use wingbeat_physics::limits::Invalid;
use wingbeat_physics::{InducedMode, ModelSettings, PowerMode, WakeMode};

/// One option as the interfaces and the docs describe it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OptionKey {
    /// The key: the sweep file's, the Python keyword's and the parameter axis's last part.
    pub key: &'static str,
    /// The command-line flag, without its dashes.
    pub flag: &'static str,
    /// The flag's value name (its unit or form).
    pub value: &'static str,
    /// What it is.
    pub doc: &'static str,
    /// Its parameter-axis name in a sweep's `[grid]`, where it may be varied.
    pub axis: Option<&'static str>,
    /// The field's Rust type as written (`Option<f64>`, `Vec<Fixed>`): what the Python
    /// package's typed keywords are generated from.
    pub rust_type: &'static str,
}

/// Defines a struct of options, each field once: its doc, its type, its flag and value name
/// (any further settings of clap's `arg` and of serde's field), and its parameter axis where it
/// has one. From it come the struct (clap's `Args` with the `cli` feature, serde's
/// `Deserialize` with `deny_unknown_fields`) and its [`OptionKey`] table, so that the flag, the
/// sweep file's key, the Python keyword and the docs cannot drift apart.
macro_rules! option_struct {
    (
        $(#[doc = $struct_doc:literal])*
        $name:ident {
            $(
                $(#[doc = $doc:literal])*
                $field:ident: $ty:ty, flag $flag:literal, value $value:expr
                    $(, axis $axis:literal)?
                    $(, clap($($clap:tt)*))?
                    $(, serde($($serde:tt)*))?
                    ;
            )*
        }
    ) => {
        $(#[doc = $struct_doc])*
        #[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        #[cfg_attr(feature = "cli", derive(clap::Args))]
        pub struct $name {
            $(
                $(#[doc = $doc])*
                #[cfg_attr(feature = "cli", arg(long = $flag, value_name = $value, allow_negative_numbers = true $(, $($clap)*)?))]
                $(#[serde($($serde)*)])?
                pub $field: $ty,
            )*
        }

        impl $name {
            /// Every option of the set, in order.
            pub const KEYS: &'static [OptionKey] = &[
                $(
                    OptionKey {
                        key: stringify!($field),
                        flag: $flag,
                        value: $value,
                        doc: concat!($($doc, "\n"),*),
                        axis: option_struct!(@axis $($axis)?),
                        rust_type: stringify!($ty),
                    },
                )*
            ];
        }
    };
    (@axis $axis:literal) => { Some($axis) };
    (@axis) => { None };
}

/// Defines an option set of optional values ([`option_struct!`], each field an `Option`), its
/// axes, and the function that sets the target settings from the values given.
macro_rules! option_set {
    (
        $(#[doc = $struct_doc:literal])*
        $name:ident for $target:ty {
            $(
                $(#[doc = $doc:literal])*
                $field:ident: $ty:ty, flag $flag:literal, value $value:expr
                    $(, axis $axis:literal)?
                    => |$s:ident, $v:ident| $set:expr
                    $(, get |$g:ident| $get:expr)?;
            )*
        }
    ) => {
        option_struct! {
            $(#[doc = $struct_doc])*
            $name {
                $(
                    $(#[doc = $doc])*
                    $field: Option<$ty>, flag $flag, value $value $(, axis $axis)?;
                )*
            }
        }

        impl $name {
            /// The options that a sweep's grid may vary, by their axis names.
            pub const AXES: &'static [&'static str] = &[$($($axis,)?)*];

            /// Sets `target` from every value given, leaving the rest as they are; the values
            /// are checked by the target's own `validate()` (keys as here).
            pub fn apply(&self, target: &mut $target) {
                $(
                    if let Some($v) = self.$field.clone() {
                        let $s = &mut *target;
                        let () = $set;
                    }
                )*
            }

            /// The options that make `target` again: each at its value there, those without
            /// one of their own in the settings (a file to read) unset.
            pub fn of(target: &$target) -> Self {
                Self {
                    $($field: option_set!(@get target $(|$g| $get)?),)*
                }
            }

            /// Sets the option of parameter axis `axis` to `value`; says whether it is one.
            pub fn set_axis(&mut self, axis: &str, value: f64) -> bool {
                $(
                    $(
                        if axis == $axis {
                            self.$field = Some(value);
                            return true;
                        }
                    )?
                )*
                let _ = (axis, value);
                false
            }
        }
    };
    (@get $target:ident |$g:ident| $get:expr) => {{
        let $g = $target;
        $get
    }};
    (@get $target:ident) => {{
        let _ = $target;
        None
    }};
}

option_set! {
    /// The model's options (`[model]` in a sweep file; `eval`, `solve` and `draw`'s flags; the
    /// Python package's keywords). Each is optional: what is not given keeps its default.
    ModelOptions for ModelSettings {
        /// The bird file (TOML; docs/bird-file.md), relative to the sweep file; the built-in
        /// pigeon when not given.
        bird: PathBuf, flag "bird", value "FILE" => |_s, _v| ();
        /// The polar file (CSV `reynolds,alpha_deg,cl,cd`), relative to the sweep file; the
        /// built-in NACA 6409 table when not given.
        polar: PathBuf, flag "polar", value "FILE" => |_s, _v| ();
        /// Wing mass override, kg (0 is the paper's massless case); the bird's when not given.
        wing_mass_kg: f64, flag "wing-mass", value "KG", axis "model.wing_mass_kg"
            => |s, v| s.wing_mass_override_kg = Some(v),
            get |s| s.wing_mass_override_kg;
        /// How power is formed: `point` (the paper's) or `distributed` (each strip's work at
        /// its own velocity; docs/model.md sections 7 and 11).
        power: PowerMode, flag "power", value PowerMode::CHOICES => |s, v| s.power = v,
            get |s| Some(s.power);
        /// How the induced velocity is found: `required` (from the required force) or
        /// `iterated` (from the wings' own mean force, the paper's procedure).
        induced: InducedMode, flag "induced", value InducedMode::CHOICES => |s, v| s.induced = v,
            get |s| Some(s.induced);
        /// What the wake charges: `mean` (the paper's disc of the mean force),
        /// `time-resolved` (also the induced power of the force's change over the beat),
        /// `lifting-line` (in forward flight each instant's induced velocity through the wings'
        /// projected span, in the strips' angles) or `periodic` (in forward flight the steady
        /// wing's induced velocity times Klein Heerenbrink et al.'s fitted factor of the reduced
        /// frequency, in the strips' angles; docs/model.md section 5).
        wake: WakeMode, flag "wake", value WakeMode::CHOICES => |s, v| s.wake = v,
            get |s| Some(s.wake);
        /// Time points per wingbeat N (400).
        time_steps: usize, flag "time-steps", value "N" => |s, v| s.time_steps = v,
            get |s| Some(s.time_steps);
        /// Blade-element strips per wing J (32).
        strips: usize, flag "strips", value "J" => |s, v| s.strips = v,
            get |s| Some(s.strips);
        /// Cost of negative work relative to positive work, 0 to 1 (1).
        negative_work_factor: f64, flag "negative-work-factor", value "K",
            axis "model.negative_work_factor" => |s, v| s.negative_work_factor = v,
            get |s| Some(s.negative_work_factor);
        /// Share of the negative work stored elastically and returned as positive work, 0 to 1
        /// (0, the paper's; docs/model.md section 7).
        elastic_storage: f64, flag "elastic-storage", value "ETA",
            axis "model.elastic_storage" => |s, v| s.elastic_storage = v,
            get |s| Some(s.elastic_storage);
        /// Share of the net work stored elastically and returned, up to the negative work,
        /// 0 to 1 (0; Tobalske & Biewener 2008 measure 0.06 to 0.10; not with elastic_storage).
        elastic_storage_net: f64, flag "elastic-storage-net", value "S",
            axis "model.elastic_storage_net" => |s, v| s.elastic_storage_net = v,
            get |s| Some(s.elastic_storage_net);
        /// Hand-wing circumduction at full flexion, degrees (0).
        sigma_max_deg: f64, flag "sigma-max", value "DEG", axis "model.sigma_max_deg"
            => |s, v| s.sigma_max_rad = v.to_radians(),
            get |s| Some(s.sigma_max_rad.to_degrees());
        /// Multiplies the polar's tabulated lift coefficients (1; docs/model.md section 10).
        lift_scale: f64, flag "lift-scale", value "X", axis "polar.lift_scale"
            => |s, v| s.lift_scale = v,
            get |s| Some(s.lift_scale);
        /// Multiplies the polar's tabulated drag coefficients (1).
        drag_scale: f64, flag "drag-scale", value "X", axis "polar.drag_scale"
            => |s, v| s.drag_scale = v,
            get |s| Some(s.drag_scale);
        /// Multiplies every chord of the planform (1; the wing length is unchanged).
        chord_scale: f64, flag "chord-scale", value "X", axis "planform.chord_scale"
            => |s, v| s.chord_scale = v,
            get |s| Some(s.chord_scale);
        /// Multiplies the actuator disc's area (1).
        disc_area_scale: f64, flag "disc-area-scale", value "X", axis "model.disc_area_scale"
            => |s, v| s.disc_area_scale = v,
            get |s| Some(s.disc_area_scale);
        /// The high-angle model's lift peak, 0.5 to 3 (the polar file's, else the paper's 1.64;
        /// docs/model.md section 4).
        high_angle_lift_peak: f64, flag "high-angle-lift-peak", value "CL",
            axis "polar.high_angle_lift_peak" => |s, v| s.high_angle.lift_peak = Some(v),
            get |s| s.high_angle.lift_peak;
        /// The angle of the high-angle lift peak, 30 to 60 degrees (the paper's 45).
        high_angle_lift_peak_deg: f64, flag "high-angle-lift-peak-angle", value "DEG",
            axis "polar.high_angle_lift_peak_deg" => |s, v| s.high_angle.lift_peak_deg = Some(v),
            get |s| s.high_angle.lift_peak_deg;
        /// The high-angle drag at 0 and 180 degrees, 0 to 4 (the paper's 0.085).
        high_angle_drag_0: f64, flag "high-angle-drag-0", value "CD",
            axis "polar.high_angle_drag_0" => |s, v| s.high_angle.drag_0 = Some(v),
            get |s| s.high_angle.drag_0;
        /// The high-angle drag at 45 degrees, 0 to 4 (the paper's 1.135).
        high_angle_drag_45: f64, flag "high-angle-drag-45", value "CD",
            axis "polar.high_angle_drag_45" => |s, v| s.high_angle.drag_45 = Some(v),
            get |s| s.high_angle.drag_45;
        /// The high-angle drag at 90 degrees, 0 to 4 (the paper's 2.185).
        high_angle_drag_90: f64, flag "high-angle-drag-90", value "CD",
            axis "polar.high_angle_drag_90" => |s, v| s.high_angle.drag_90 = Some(v),
            get |s| s.high_angle.drag_90;
    }
}

option_set! {
    /// The solver's options (`[solver]` in a sweep file; `solve`'s flags; the Python package's
    /// keywords).
    SolverOptions for SolverSettings {
        /// SLSQP's accuracy, 1e-14 to 1e-2 (1e-10; docs/optimiser.md).
        accuracy: f64, flag "accuracy", value "X" => |s, v| s.accuracy = v,
            get |s| Some(s.accuracy);
        /// Most model evaluations per run, 1 to 100000 (400).
        max_evaluations: u32, flag "max-evaluations", value "N" => |s, v| s.max_evaluations = v,
            get |s| Some(s.max_evaluations);
        /// Further runs for a start that fails, 0 to 10 (5).
        restarts: u32, flag "restarts", value "N" => |s, v| s.restarts = v,
            get |s| Some(s.restarts);
    }
}

impl ModelOptions {
    /// The model settings: the defaults with every value given, checked by the settings' own
    /// rules (a refusal names the option's key).
    pub fn settings(&self) -> Result<ModelSettings, Invalid> {
        let mut settings = ModelSettings::default();
        self.apply(&mut settings);
        settings.validate()?;
        Ok(settings)
    }
}

impl SolverOptions {
    /// The solver settings: the defaults with every value given, checked.
    pub fn settings(&self) -> Result<SolverSettings, Invalid> {
        let mut settings = SolverSettings::default();
        self.apply(&mut settings);
        settings.validate()?;
        Ok(settings)
    }
}

/// The option of `key` in any option set.
pub fn find(key: &str) -> Option<&'static OptionKey> {
    ModelOptions::KEYS
        .iter()
        .chain(SolverOptions::KEYS)
        .find(|o| o.key == key)
}

/// The command-line flag (without its dashes) of `key`: an option's own flag, the flight
/// condition's and the variables' (`speed_mps` is `--speed`, `frequency_hz` is `--frequency`),
/// `--fix` and `--bound` for an entry of those tables, else the key with dashes.
pub fn flag_of(key: &str) -> String {
    if let Some(option) = find(key) {
        return option.flag.to_string();
    }
    if let Some(variable) = crate::optimise::Variable::parse(key) {
        return variable.name().replace('_', "-");
    }
    match key.split_once('.') {
        Some(("fix", _)) => "fix".to_string(),
        Some(("bounds", _)) => "bound".to_string(),
        _ => match key {
            "speed_mps" => "speed".to_string(),
            "climb_deg" => "climb".to_string(),
            other => other.replace('_', "-"),
        },
    }
}

option_struct! {
    /// The problem's options (`[problem]` in a sweep file; `solve`'s flags; the Python
    /// package's keywords): start levels, the frequency ceiling, the wing-intersection
    /// constraint, bounds and fixed variables, in user units. What is not given keeps the
    /// paper's (docs/model.md section 8).
    ProblemOptions {
        /// Start levels per free variable, 1 to 9 (3: the paper's 3⁵ = 243 starts).
        levels: Option<usize>, flag "levels", value "L";
        /// How the starts fill the box: `grid` (the `levels` grid, the paper's), `sobol` (a
        /// seeded space-filling design of `sobol_starts` points) or, in a sweep,
        /// `continuation` (the coarse lattice by the grid, or by the Sobol design where
        /// `sobol_starts` is given; every finer condition from its solved neighbours' optima;
        /// docs/optimiser.md, "Continuation").
        start_design: Option<StartDesign>, flag "start-design", value StartDesign::CHOICES;
        /// The Sobol design's number of starts, 1 to 65536 (243 when not given).
        sobol_starts: Option<usize>, flag "sobol-starts", value "N";
        /// The Sobol design's scramble seed, 0 to 4294967295 (0 when not given).
        sobol_seed: Option<u32>, flag "sobol-seed", value "SEED";
        /// The continuation's coarse lattice: every k-th point along each axis and the last,
        /// a power of two, 1 to 1024 (8 when not given).
        continuation_stride: Option<usize>, flag "continuation-stride", value "K";
        /// The continuation's seeds: at most this many distinct optima of a condition's solved
        /// neighbours, 1 to 64 (4 when not given).
        continuation_seeds: Option<usize>, flag "continuation-seeds", value "N";
        /// The continuation's space-filling starts beside the seeds, 0 to 1024 (4 when not
        /// given).
        continuation_space_filling: Option<usize>, flag "continuation-space-filling", value "N";
        /// The continuation's space-filling starts at a mode switch, where the neighbours
        /// disagree, 0 to 1024 (32 when not given).
        continuation_switch_space_filling: Option<usize>, flag "continuation-switch-space-filling", value "N";
        /// The frequency's upper bound, Hz, or `none` (40 Hz, far above any solution: the
        /// paper's unbounded hover).
        frequency_ceiling: Option<Ceiling>, flag "frequency-ceiling", value "HZ|none";
        /// Impose the wing-intersection constraint (no hand strip crosses the body's
        /// mid-plane).
        intersection: Option<bool>, flag "intersection", value "BOOL",
            clap(num_args = 0..=1, default_missing_value = "true");
        /// A variable's bounds, user units: `frequency_hz=3:9.4` (repeatable; a sweep file's
        /// `bounds = { frequency_hz = [3, 9.4] }`); bounds free an asymmetry variable
        /// (`elevation_offset_deg`, `pronation_offset_deg`, `downstroke_share`), fixed at the
        /// paper's 0, 0 and 0.5 otherwise.
        bounds: Vec<Bound>, flag "bound", value "NAME=LO:HI",
            serde(default, deserialize_with = "bounds_table", serialize_with = "bounds_to_table");
        /// A variable fixed at a value, user units: `extension_amplitude=0.25` (repeatable; a
        /// sweep file's `fix = { extension_amplitude = 0.25 }`); it leaves the problem.
        fix: Vec<Fixed>, flag "fix", value "NAME=VALUE",
            serde(default, deserialize_with = "fix_table", serialize_with = "fix_to_table");
    }
}

impl ProblemOptions {
    /// The options that make `spec` again, every one given: the five variables' box, an
    /// asymmetry variable's where it is free (its bounds free it), and every fixed value but
    /// an asymmetry variable's paper value.
    pub fn of(spec: &crate::optimise::ProblemSpec) -> Self {
        use crate::optimise::Variable;
        let sobol = spec.sobol.as_ref();
        let continuation = spec.continuation.as_ref();
        Self {
            levels: Some(spec.levels),
            start_design: Some(match (continuation, sobol) {
                (Some(_), _) => StartDesign::Continuation,
                (None, Some(_)) => StartDesign::Sobol,
                (None, None) => StartDesign::Grid,
            }),
            sobol_starts: sobol.map(|d| d.count),
            sobol_seed: sobol.map(|d| d.seed),
            continuation_stride: continuation.map(|c| c.stride),
            continuation_seeds: continuation.map(|c| c.seeds),
            continuation_space_filling: continuation.map(|c| c.space_filling),
            continuation_switch_space_filling: continuation.map(|c| c.switch_space_filling),
            frequency_ceiling: Some(Ceiling::Hz(spec.upper[Variable::ALL[0].index()])),
            intersection: Some(spec.intersection),
            bounds: Variable::EVERY
                .into_iter()
                .filter(|v| v.paper_value().is_none() || spec.fixed[v.index()].is_none())
                .map(|variable| Bound {
                    variable,
                    lower: spec.lower[variable.index()],
                    upper: spec.upper[variable.index()],
                })
                .collect(),
            fix: Variable::EVERY
                .into_iter()
                .filter_map(|variable| {
                    let value = spec.fixed[variable.index()]?;
                    (variable.paper_value() != Some(value)).then_some(Fixed { variable, value })
                })
                .collect(),
        }
    }

    /// [`ProblemOptions::spec`] for one condition's solve: the continuation design, which
    /// solves a sweep's grid from coarse to fine, is refused.
    pub fn condition_spec(&self) -> Result<crate::optimise::ProblemSpec, Invalid> {
        if self.start_design == Some(StartDesign::Continuation) {
            return Err(Invalid::new(
                "start_design",
                "\"continuation\" solves a sweep's grid from coarse to fine; one condition takes \"grid\" or \"sobol\"".to_string(),
            ));
        }
        self.spec()
    }

    /// The problem: the paper's with every value given, checked (a refusal names
    /// `bounds.<variable>`, `fix.<variable>` or `levels`).
    pub fn spec(&self) -> Result<crate::optimise::ProblemSpec, Invalid> {
        use crate::optimise::variables::UNBOUNDED_FREQUENCY_CEILING_HZ;
        let mut spec = crate::optimise::ProblemSpec::default();
        if let Some(levels) = self.levels {
            spec.levels = levels;
        }
        let design = self.start_design.unwrap_or_default();
        let sobol_given = self.sobol_starts.is_some() || self.sobol_seed.is_some();
        if design == StartDesign::Sobol || (design == StartDesign::Continuation && sobol_given) {
            spec.sobol = Some(crate::optimise::variables::SobolStarts {
                count: self
                    .sobol_starts
                    .unwrap_or(crate::optimise::variables::SobolStarts::DEFAULT_COUNT),
                seed: self.sobol_seed.unwrap_or(0),
            });
        }
        let refuse = |given: &[(&str, bool)], why: &str| match given.iter().find(|(_, g)| *g) {
            Some((key, _)) => Err(Invalid::new(key, why.to_string())),
            None => Ok(()),
        };
        if design == StartDesign::Grid {
            refuse(
                &[
                    ("sobol_starts", self.sobol_starts.is_some()),
                    ("sobol_seed", self.sobol_seed.is_some()),
                ],
                "only a Sobol design takes it; set start_design = \"sobol\" (the grid's count is levels to the power of the free variables)",
            )?;
        }
        let continuation_given = [
            ("continuation_stride", self.continuation_stride.is_some()),
            ("continuation_seeds", self.continuation_seeds.is_some()),
            (
                "continuation_space_filling",
                self.continuation_space_filling.is_some(),
            ),
            (
                "continuation_switch_space_filling",
                self.continuation_switch_space_filling.is_some(),
            ),
        ];
        if design == StartDesign::Continuation {
            let default = crate::optimise::variables::ContinuationDesign::default();
            spec.continuation = Some(crate::optimise::variables::ContinuationDesign {
                stride: self.continuation_stride.unwrap_or(default.stride),
                seeds: self.continuation_seeds.unwrap_or(default.seeds),
                space_filling: self
                    .continuation_space_filling
                    .unwrap_or(default.space_filling),
                switch_space_filling: self
                    .continuation_switch_space_filling
                    .unwrap_or(default.switch_space_filling),
            });
        } else {
            refuse(
                &continuation_given,
                "only the continuation design takes it; set start_design = \"continuation\" (in a sweep)",
            )?;
        }
        if let Some(intersection) = self.intersection {
            spec.intersection = intersection;
        }
        match self.frequency_ceiling {
            Some(Ceiling::None) => spec.upper[0] = UNBOUNDED_FREQUENCY_CEILING_HZ,
            Some(Ceiling::Hz(hz)) => spec.upper[0] = hz,
            None => {}
        }
        for b in &self.bounds {
            spec.lower[b.variable.index()] = b.lower;
            spec.upper[b.variable.index()] = b.upper;
            // An asymmetry variable, fixed at the paper's value by default, is freed by its
            // bounds (and fixed again by a `fix` of its own).
            if b.variable.paper_value().is_some() {
                spec.fixed[b.variable.index()] = None;
            }
        }
        for f in &self.fix {
            spec.fixed[f.variable.index()] = Some(f.value);
        }
        spec.validate()?;
        Ok(spec)
    }
}

/// How the starts fill the box of the free variables.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum StartDesign {
    /// The `levels` grid (the paper's 3⁵ = 243 starts).
    #[default]
    Grid,
    /// A seeded Owen-scrambled Sobol design of `sobol_starts` points.
    Sobol,
    /// A sweep's coarse lattice by the grid (or Sobol), every finer condition from its solved
    /// neighbours' optima.
    Continuation,
}

impl StartDesign {
    const NAMES: [(&'static str, StartDesign); 3] = [
        ("grid", Self::Grid),
        ("sobol", Self::Sobol),
        ("continuation", Self::Continuation),
    ];
    /// The names a flag or key takes, as its value's name (`grid|sobol|continuation`).
    pub const CHOICES: &'static str = "grid|sobol|continuation";
}

impl std::str::FromStr for StartDesign {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        Self::NAMES
            .iter()
            .find(|(name, _)| *name == text)
            .map(|(_, design)| *design)
            .ok_or_else(|| format!("`{text}`: allowed \"grid\", \"sobol\" or \"continuation\""))
    }
}

impl serde::Serialize for StartDesign {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let (name, _) = Self::NAMES
            .iter()
            .find(|(_, design)| design == self)
            .expect("every design is named");
        serializer.serialize_str(name)
    }
}

impl<'de> serde::Deserialize<'de> for StartDesign {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        String::deserialize(deserializer)?
            .parse()
            .map_err(serde::de::Error::custom)
    }
}

/// The frequency ceiling: a number of Hz, or none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Ceiling {
    /// This many Hz.
    Hz(f64),
    /// No ceiling (40 Hz, so that the variables can still be scaled).
    None,
}

impl std::str::FromStr for Ceiling {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        if text == "none" {
            return Ok(Self::None);
        }
        text.parse::<f64>()
            .map(Self::Hz)
            .map_err(|_| format!("`{text}`: expected a frequency in Hz or \"none\""))
    }
}

impl serde::Serialize for Ceiling {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Hz(hz) => serializer.serialize_f64(*hz),
            Self::None => serializer.serialize_str("none"),
        }
    }
}

impl<'de> serde::Deserialize<'de> for Ceiling {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        #[derive(serde::Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Hz(f64),
            Text(String),
        }
        match Raw::deserialize(deserializer)
            .map_err(|_| serde::de::Error::custom("expected a frequency in Hz or \"none\""))?
        {
            Raw::Hz(hz) => Ok(Self::Hz(hz)),
            Raw::Text(text) if text == "none" => Ok(Self::None),
            Raw::Text(_) => Err(serde::de::Error::custom(
                "expected a frequency in Hz or \"none\"",
            )),
        }
    }
}

/// A variable's bounds, user units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    /// The variable.
    pub variable: crate::optimise::Variable,
    /// Its lower bound.
    pub lower: f64,
    /// Its upper bound.
    pub upper: f64,
}

/// A variable fixed at a value, user units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fixed {
    /// The variable.
    pub variable: crate::optimise::Variable,
    /// Its value.
    pub value: f64,
}

/// A variable by its key or bare name, refused with the keys allowed.
fn variable_named(name: &str) -> Result<crate::optimise::Variable, String> {
    crate::optimise::Variable::parse(name).ok_or_else(|| {
        let keys: Vec<&str> = crate::optimise::Variable::EVERY
            .iter()
            .map(|v| v.key())
            .collect();
        format!("unknown variable `{name}`; allowed: {}", keys.join(", "))
    })
}

impl std::str::FromStr for Bound {
    type Err = String;
    /// `NAME=LO:HI`.
    fn from_str(text: &str) -> Result<Self, String> {
        let (name, range) = text
            .split_once('=')
            .ok_or_else(|| format!("`{text}`: expected NAME=LO:HI"))?;
        let (lo, hi) = range
            .split_once(':')
            .ok_or_else(|| format!("`{text}`: expected NAME=LO:HI"))?;
        let number = |s: &str| {
            s.trim()
                .parse::<f64>()
                .map_err(|_| format!("`{text}`: `{s}` is not a number"))
        };
        Ok(Self {
            variable: variable_named(name.trim())?,
            lower: number(lo)?,
            upper: number(hi)?,
        })
    }
}

impl std::str::FromStr for Fixed {
    type Err = String;
    /// `NAME=VALUE`.
    fn from_str(text: &str) -> Result<Self, String> {
        let (name, value) = text
            .split_once('=')
            .ok_or_else(|| format!("`{text}`: expected NAME=VALUE"))?;
        Ok(Self {
            variable: variable_named(name.trim())?,
            value: value
                .trim()
                .parse()
                .map_err(|_| format!("`{text}`: `{value}` is not a number"))?,
        })
    }
}

/// `bounds = { frequency_hz = [3, 9.4] }`: each value a pair of numbers (`[3, "x"]` is refused,
/// not read as `[3]`).
fn bounds_table<'de, D: serde::Deserializer<'de>>(deserializer: D) -> Result<Vec<Bound>, D::Error> {
    use serde::Deserialize;
    let table = std::collections::BTreeMap::<String, serde_json::Value>::deserialize(deserializer)?;
    table
        .into_iter()
        .map(|(name, pair)| {
            let variable = variable_named(&name).map_err(serde::de::Error::custom)?;
            let numbers: Option<Vec<f64>> = pair
                .as_array()
                .and_then(|items| items.iter().map(serde_json::Value::as_f64).collect());
            match numbers.as_deref() {
                Some(&[lower, upper]) => Ok(Bound {
                    variable,
                    lower,
                    upper,
                }),
                _ => Err(serde::de::Error::custom(format!(
                    "`{name}`: expected [lower, upper], two numbers"
                ))),
            }
        })
        .collect()
}

/// Bounds as the table [`bounds_table`] reads.
fn bounds_to_table<S: serde::Serializer>(
    bounds: &[Bound],
    serializer: S,
) -> Result<S::Ok, S::Error> {
    serializer.collect_map(
        bounds
            .iter()
            .map(|b| (b.variable.key(), [b.lower, b.upper])),
    )
}

/// Fixed values as the table [`fix_table`] reads.
fn fix_to_table<S: serde::Serializer>(fix: &[Fixed], serializer: S) -> Result<S::Ok, S::Error> {
    serializer.collect_map(fix.iter().map(|f| (f.variable.key(), f.value)))
}

/// `fix = { extension_amplitude = 0.25 }`.
fn fix_table<'de, D: serde::Deserializer<'de>>(deserializer: D) -> Result<Vec<Fixed>, D::Error> {
    use serde::Deserialize;
    let table = std::collections::BTreeMap::<String, f64>::deserialize(deserializer)?;
    table
        .into_iter()
        .map(|(name, value)| {
            Ok(Fixed {
                variable: variable_named(&name).map_err(serde::de::Error::custom)?,
                value,
            })
        })
        .collect()
}

/// The options of `keys` as a Markdown table: key (sweep file and Python), flag, axis, and
/// what each is (docs/commands.md and docs/sweep-file.md hold these, checked by a test).
pub fn markdown_table(keys: &[OptionKey]) -> String {
    let mut table =
        String::from("| key (sweep file, Python) | flag | grid axis | what |\n|---|---|---|---|\n");
    for k in keys {
        let doc = k.doc.split_whitespace().collect::<Vec<_>>().join(" ");
        table += &format!(
            "| `{}` | `--{} {}` | {} | {} |\n",
            k.key,
            k.flag,
            k.value.replace('|', "\\|"),
            k.axis.map_or("".to_string(), |a| format!("`{a}`")),
            doc.replace('|', "\\|")
        );
    }
    table
}

/// The known name most like `given`, where one is close enough to be what was meant (a typo,
/// a missing unit): for "did you mean" in every refusal of an unknown key. Jaro-Winkler
/// similarity above 0.8, the measure and threshold clap's suggestions use.
pub fn closest_name<'a>(given: &str, known: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    known
        .into_iter()
        .map(|name| (strsim::jaro_winkler(given, name), name))
        .filter(|(similarity, _)| *similarity > 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, name)| name)
}

/// `" (did you mean `x`?)"` where [`closest_name`] finds one, else nothing.
pub fn did_you_mean<'a>(given: &str, known: impl IntoIterator<Item = &'a str>) -> String {
    closest_name(given, known).map_or(String::new(), |name| format!(" (did you mean `{name}`?)"))
}

/// Names the Python package took before its arguments carried their units, each with the key
/// that replaces it (accepted, with a `DeprecationWarning`, for one release): the flight
/// condition's, the five variables' bare names, and two model options'.
pub fn deprecated_names() -> Vec<(&'static str, &'static str)> {
    let mut names = vec![
        ("speed", "speed_mps"),
        ("climb", "climb_deg"),
        ("wing_mass", "wing_mass_kg"),
        ("sigma_max", "sigma_max_deg"),
    ];
    names.extend(
        crate::optimise::Variable::ALL
            .iter()
            .filter(|v| v.name() != v.key())
            .map(|v| (v.name(), v.key())),
    );
    names
}
