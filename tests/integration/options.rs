//! Each option is defined once (`src/options.rs`): the command line's flags, the sweep file's
//! keys, the Python keywords, the parameter axes and the docs' tables all come from there.

use std::path::{Path, PathBuf};
use wingbeat::options::{ModelOptions, OptionKey, ProblemOptions, SolverOptions, markdown_table};
use wingbeat::physics::ModelSettings;

/// Every source file of the program outside the physics and the solver's own settings (where
/// an option's physics lives), the tests and the docs.
fn program_files() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, out);
            } else if path
                .extension()
                .is_some_and(|e| e == "rs" || e == "py" || e == "pyi")
            {
                out.push(path);
            }
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in ["src", "python/src", "python/wingbeat"] {
        walk(&root.join(dir), &mut files);
    }
    files
        .into_iter()
        .filter(|p| {
            let p = p.strip_prefix(root).unwrap().to_string_lossy().to_string();
            !p.starts_with("src/optimise/")
        })
        .collect()
}

/// [`program_files`] but the benchmark's, which, like the tests, switches options on by their
/// keys (the faces of the program, which must not, are the command line, the page and Python).
fn face_files() -> Vec<PathBuf> {
    program_files()
        .into_iter()
        .filter(|p| !p.to_string_lossy().contains("src/bin/bench/"))
        .collect()
}

/// Whether `text` names `word` as a whole identifier.
fn names(text: &str, word: &str) -> bool {
    text.match_indices(word).any(|(at, _)| {
        let before = text[..at].chars().next_back();
        let after = text[at + word.len()..].chars().next();
        let ident = |c: Option<char>| c.is_some_and(|c| c.is_alphanumeric() || c == '_');
        !ident(before) && !ident(after)
    })
}

#[test]
fn every_option_is_named_in_at_most_its_definition_and_the_python_stub() {
    // Options whose keys are plain words (`power`, `strips`, `bird`) name other things too, so
    // the keys with an underscore are the measure, as the issue counted them.
    let files: Vec<(PathBuf, String)> = face_files()
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (p, text)
        })
        .collect();
    let keys = ModelOptions::KEYS
        .iter()
        .chain(SolverOptions::KEYS)
        .chain(ProblemOptions::KEYS)
        .filter(|k| k.key.contains('_'));
    let mut failures = Vec::new();
    for key in keys {
        let naming: Vec<String> = files
            .iter()
            .filter(|(_, text)| names(text, key.key))
            .map(|(p, _)| p.display().to_string())
            .collect();
        let outside: Vec<&String> = naming
            .iter()
            // The typed keywords are generated from the definition (and checked against it).
            .filter(|p| {
                !p.ends_with("src/options.rs")
                    && !p.ends_with(".pyi")
                    && !p.ends_with("python/wingbeat/_options.py")
            })
            .collect();
        if !outside.is_empty() {
            failures.push(format!("{}: {outside:?}", key.key));
        }
    }
    assert!(
        failures.is_empty(),
        "options named outside their definition:\n{}",
        failures.join("\n")
    );
}

/// The generated table between `<!-- options:NAME -->` and `<!-- options:end -->` in `doc`
/// must be `keys`'s; with `WINGBEAT_WRITE_DOCS=1` it is written instead.
fn check_table(doc: &str, name: &str, keys: &[OptionKey]) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(doc);
    let text = std::fs::read_to_string(&path).unwrap();
    let begin = format!("<!-- options:{name} -->\n");
    let end = "<!-- options:end -->";
    let start = text
        .find(&begin)
        .unwrap_or_else(|| panic!("{doc} lacks {begin}"))
        + begin.len();
    let stop = start + text[start..].find(end).expect("the end mark");
    let expected = markdown_table(keys);
    if std::env::var("WINGBEAT_WRITE_DOCS").is_ok() {
        std::fs::write(
            &path,
            format!("{}{expected}{}", &text[..start], &text[stop..]),
        )
        .unwrap();
        return;
    }
    assert_eq!(
        &text[start..stop],
        expected,
        "{doc}'s table of {name} options is not the options' own; run the tests with WINGBEAT_WRITE_DOCS=1 to write it"
    );
}

#[test]
fn the_docs_option_tables_are_the_options_own() {
    for doc in ["docs/commands.md", "docs/sweep-file.md"] {
        check_table(doc, "model", ModelOptions::KEYS);
        check_table(doc, "problem", ProblemOptions::KEYS);
        check_table(doc, "solver", SolverOptions::KEYS);
    }
}

#[test]
fn every_axis_of_a_model_option_is_a_parameter_of_the_grid() {
    let names = wingbeat::sweep::parameters::names();
    for axis in ModelOptions::AXES {
        assert!(names.iter().any(|n| n == axis), "{axis}");
        let mut options = ModelOptions::default();
        assert!(options.set_axis(axis, 0.5), "{axis}");
    }
}

/// The arguments clap builds from an option set, by their long flag.
fn clap_arguments<T: clap::Args>() -> Vec<clap::Arg> {
    T::augment_args(clap::Command::new("options"))
        .get_arguments()
        .cloned()
        .collect()
}

/// Each table of keys is what clap builds from the same struct: the same flags, in order, with
/// the same value names and the first line of the same doc.
fn assert_keys_are_claps(keys: &[OptionKey], arguments: &[clap::Arg], set: &str) {
    let flags: Vec<&str> = arguments.iter().filter_map(|a| a.get_long()).collect();
    let keyed: Vec<&str> = keys.iter().map(|k| k.flag).collect();
    assert_eq!(flags, keyed, "{set}: clap's flags against the table's");
    for (key, argument) in keys.iter().zip(arguments) {
        let names: Vec<String> = argument
            .get_value_names()
            .unwrap_or_default()
            .iter()
            .map(|n| n.to_string())
            .collect();
        assert_eq!(
            names,
            [key.value],
            "{set}: the value name of --{}",
            key.flag
        );
        let help = argument
            .get_help()
            .map(|h| h.to_string())
            .unwrap_or_default();
        let doc = key.doc.split_whitespace().collect::<Vec<_>>().join(" ");
        let help = help.split_whitespace().collect::<Vec<_>>().join(" ");
        assert!(
            doc.starts_with(&help),
            "{set}: --{}'s help is not its doc:\n  help {help}\n  doc  {doc}",
            key.flag
        );
    }
}

#[test]
fn every_option_tables_keys_are_claps_arguments() {
    assert_keys_are_claps(
        ModelOptions::KEYS,
        &clap_arguments::<ModelOptions>(),
        "model",
    );
    assert_keys_are_claps(
        SolverOptions::KEYS,
        &clap_arguments::<SolverOptions>(),
        "solver",
    );
    assert_keys_are_claps(
        ProblemOptions::KEYS,
        &clap_arguments::<ProblemOptions>(),
        "problem",
    );
}

#[test]
fn no_option_flag_is_spelled_outside_its_definition() {
    // A flag is clap's from the definition; a program that passes or names one writes it out
    // and drifts when it is renamed.
    let flags: Vec<String> = ModelOptions::KEYS
        .iter()
        .chain(SolverOptions::KEYS)
        .chain(ProblemOptions::KEYS)
        .map(|k| format!("\"--{}\"", k.flag))
        .collect();
    let mut failures = Vec::new();
    for path in program_files() {
        if path.ends_with("src/options.rs") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        for flag in &flags {
            if text.contains(flag.as_str()) {
                failures.push(format!("{}: {flag}", path.display()));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "flags spelled out:\n{}",
        failures.join("\n")
    );
}

#[test]
fn the_start_designs_choices_are_its_names() {
    use wingbeat::options::StartDesign;
    for name in StartDesign::CHOICES.split('|') {
        assert!(name.parse::<StartDesign>().is_ok(), "{name}");
    }
    assert_eq!(StartDesign::CHOICES.split('|').count(), 3);
}

/// The Python type of an option's keyword, from its Rust type (and, for a choice, its value
/// names).
fn python_type(key: &OptionKey) -> String {
    let rust = key.rust_type.replace(' ', "");
    let inner = rust
        .strip_prefix("Option<")
        .and_then(|t| t.strip_suffix('>'))
        .unwrap_or(&rust);
    let choices = |values: &str| {
        let quoted: Vec<String> = values.split('|').map(|v| format!("\"{v}\"")).collect();
        format!("Literal[{}]", quoted.join(", "))
    };
    match (key.key, inner) {
        ("bird", _) => "Union[str, os.PathLike[str], Bird]".into(),
        ("polar", _) => "Union[str, os.PathLike[str], Polar]".into(),
        (_, "f64") => "float".into(),
        (_, "usize" | "u32") => "int".into(),
        (_, "bool") => "bool".into(),
        (_, "Ceiling") => "Union[float, Literal[\"none\"]]".into(),
        (_, "Vec<Bound>") => "Mapping[str, Tuple[float, float]]".into(),
        (_, "Vec<Fixed>") => "Mapping[str, float]".into(),
        (_, "PowerMode" | "InducedMode" | "WakeMode" | "StartDesign") => choices(key.value),
        (key, other) => panic!("option `{key}`: no Python type for the Rust type `{other}`"),
    }
}

/// The typed keywords of the Python package (python/wingbeat/_options.py), from the options
/// tables.
fn python_options_module() -> String {
    let mut text = String::from(
        "\"\"\"Every option's keyword, typed: the model's, the problem's and the solver's options as\n\
         ``TypedDict`` classes, which the package's functions take as ``**options``.\n\n\
         Generated from src/options.rs by the tests; do not edit (``WINGBEAT_WRITE_DOCS=1 cargo test\n\
         --release --test integration options`` writes it).\n\"\"\"\n\n\
         from __future__ import annotations\n\n\
         import os\n\
         from typing import Literal, Mapping, Tuple, TypedDict, Union\n\n\
         from ._wingbeat import Bird, Polar\n",
    );
    for (class, set, keys) in [
        ("ModelOptions", "model", ModelOptions::KEYS),
        ("ProblemOptions", "problem", ProblemOptions::KEYS),
        ("SolverOptions", "solver", SolverOptions::KEYS),
    ] {
        text += &format!(
            "\n\nclass {class}(TypedDict, total=False):\n    \"\"\"The {set}'s options (``wingbeat.OPTIONS`` whose ``set`` is ``{set}``).\"\"\"\n"
        );
        for key in keys {
            text += "\n";
            for line in key.doc.lines().filter(|l| !l.trim().is_empty()) {
                text += &format!("    #: {}\n", line.trim());
            }
            text += &format!("    {}: {}\n", key.key, python_type(key));
        }
    }
    text += "\n\nclass Options(ModelOptions, ProblemOptions, SolverOptions, total=False):\n    \"\"\"Every option.\"\"\"\n";
    text
}

#[test]
fn the_python_packages_typed_keywords_are_the_options_own() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("python/wingbeat/_options.py");
    let expected = python_options_module();
    if std::env::var("WINGBEAT_WRITE_DOCS").is_ok() {
        std::fs::write(&path, &expected).unwrap();
        return;
    }
    let text = std::fs::read_to_string(&path).unwrap_or_default();
    assert_eq!(
        text, expected,
        "python/wingbeat/_options.py is not the options' own; run the tests with WINGBEAT_WRITE_DOCS=1 to write it"
    );
}

// The options of settings, and of a problem, make them again; refusals name their keys.

#[test]
fn the_options_of_settings_make_the_same_settings() {
    let given: ModelOptions = serde_json::from_str(
        r#"{"power": "distributed", "wake": "lifting-line", "time_steps": 60, "strips": 8,
            "sigma_max_deg": 20, "wing_mass_kg": 0.02, "lift_scale": 1.1,
            "high_angle_drag_45": 1.2}"#,
    )
    .unwrap();
    let settings = given.settings().unwrap();
    let again = ModelOptions::of(&settings);
    assert_eq!(again.settings().unwrap(), settings);
    // Every option with a value in the settings is given; the files are not.
    assert_eq!(again.time_steps, Some(60));
    assert_eq!(again.high_angle_lift_peak, None);
    assert_eq!((again.bird.as_ref(), again.polar.as_ref()), (None, None));
    let defaults = ModelOptions::of(&ModelSettings::default());
    assert_eq!(defaults.settings().unwrap(), ModelSettings::default());

    let solver = SolverOptions {
        accuracy: Some(1e-8),
        ..Default::default()
    }
    .settings()
    .unwrap();
    assert_eq!(SolverOptions::of(&solver).settings().unwrap(), solver);
}

#[test]
fn the_options_of_a_problem_make_the_same_problem() {
    for text in [
        "{}",
        r#"{"levels": 2, "intersection": true, "frequency_ceiling": "none"}"#,
        r#"{"start_design": "sobol", "sobol_starts": 9, "sobol_seed": 3,
            "fix": {"extension_amplitude": 0.25}, "bounds": {"downstroke_share": [0.4, 0.6]}}"#,
        r#"{"fix": {"downstroke_share": 0.45}, "bounds": {"frequency_hz": [4, 8]}}"#,
        r#"{"start_design": "continuation", "continuation_stride": 4, "continuation_seeds": 2}"#,
        r#"{"start_design": "continuation", "sobol_starts": 64, "continuation_space_filling": 0}"#,
    ] {
        let spec = serde_json::from_str::<ProblemOptions>(text)
            .unwrap()
            .spec()
            .unwrap();
        let again = ProblemOptions::of(&spec);
        assert_eq!(again.spec().unwrap(), spec, "{text}");
        // Through the keywords' JSON, as the Python package passes them back.
        let json = serde_json::to_value(&again).unwrap();
        let read: ProblemOptions = serde_json::from_value(json).unwrap();
        assert_eq!(read.spec().unwrap(), spec, "{text}");
    }
}

#[test]
fn the_continuation_settings_are_refused_by_key_outside_their_range_or_design() {
    let refusal = |text: &str| {
        serde_json::from_str::<ProblemOptions>(text)
            .unwrap()
            .spec()
            .unwrap_err()
    };
    let bad = refusal(r#"{"start_design": "continuation", "continuation_stride": 6}"#);
    assert_eq!(bad.key, "continuation_stride");
    assert!(
        bad.message.contains("not a power of two"),
        "{}",
        bad.message
    );
    let bad = refusal(r#"{"start_design": "continuation", "continuation_seeds": 0}"#);
    assert_eq!(bad.key, "continuation_seeds");
    let bad = refusal(r#"{"continuation_stride": 4}"#);
    assert_eq!(bad.key, "continuation_stride");
    assert!(
        bad.message.contains("only the continuation design"),
        "{}",
        bad.message
    );
    let one =
        serde_json::from_str::<ProblemOptions>(r#"{"start_design": "continuation"}"#).unwrap();
    assert_eq!(one.condition_spec().unwrap_err().key, "start_design");
}
