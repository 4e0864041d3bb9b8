//! Every stored quantity reaches every face that the store's table of them claims: the schema
//! that the migrations build, the views, `solve --json`'s runs and docs/database.md's list.
//! A new quantity is one migration, one entry of `stored_quantities!` and its physics; this
//! test fails on a face that misses it.

use crate::util::{TestCommand, query_json, wingbeat_ok};
use std::path::Path;
use wingbeat::store::{RunJson, STORED_QUANTITIES, StoredQuantity};

/// docs/database.md's generated list of the stored quantities.
fn markdown(quantities: &[StoredQuantity]) -> String {
    let mut text = String::from(
        "| column | unit | SQL type | what | in `solve --json`'s runs |\n|---|---|---|---|---|\n",
    );
    for q in quantities {
        let json = match q.json {
            RunJson::Always => "always",
            RunJson::WhereAsymmetric => "where some run's value is not the paper's",
            RunJson::Never => "no",
        };
        let sql = if q.nullable {
            format!("{} (NULL in rows stored before it existed)", q.sql_type)
        } else {
            q.sql_type.to_string()
        };
        let unit = if q.unit.is_empty() { "-" } else { q.unit };
        text += &format!(
            "| `{}` | {unit} | {sql} | {} | {json} |\n",
            q.column,
            q.doc.trim()
        );
    }
    text
}

#[test]
fn docs_list_every_stored_quantity() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/database.md");
    let text = std::fs::read_to_string(&path).unwrap();
    let (begin, end) = ("<!-- quantities -->\n", "<!-- quantities:end -->");
    let start = text.find(begin).expect("the begin mark") + begin.len();
    let stop = start + text[start..].find(end).expect("the end mark");
    let expected = markdown(STORED_QUANTITIES);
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
        "docs/database.md's list of stored quantities is not the store's own; run the tests with WINGBEAT_WRITE_DOCS=1 to write it"
    );
}

/// sweeps/smoke.toml solved into a database in `dir`.
fn smoke_database(dir: &Path) -> String {
    let db = dir.join("smoke.db").to_str().unwrap().to_string();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    wingbeat_ok(&[
        "sweep",
        "run",
        root.join("sweeps/smoke.toml").to_str().unwrap(),
        "--db",
        &db,
    ]);
    db
}

#[test]
fn the_schema_the_views_and_solve_json_have_every_stored_quantity() {
    let dir = tempfile::tempdir().unwrap();
    let db = smoke_database(dir.path());
    let db = db.as_str();
    // The table as the migrations built it: each column there, of its type.
    let columns = query_json(
        db,
        "SELECT name, type, \"notnull\" FROM pragma_table_info('solutions')",
    );
    for q in STORED_QUANTITIES {
        let column = columns
            .iter()
            .find(|c| c["name"] == q.column)
            .unwrap_or_else(|| panic!("`solutions` has no column `{}`", q.column));
        assert_eq!(column["type"], q.sql_type, "{}", q.column);
        assert_eq!(
            column["notnull"] == 0,
            q.nullable,
            "{} may be NULL",
            q.column
        );
    }
    for view in [
        "solutions_view",
        "global_solutions",
        "near_global_solutions",
    ] {
        let columns = query_json(db, &format!("SELECT name FROM pragma_table_info('{view}')"));
        for q in STORED_QUANTITIES {
            assert!(
                columns.iter().any(|c| c["name"] == q.column),
                "`{view}` has no column `{}`",
                q.column
            );
        }
        // And a stored row reads back through it.
        let rows = query_json(db, &format!("SELECT * FROM {view} LIMIT 1"));
        for q in STORED_QUANTITIES {
            assert!(
                rows[0][q.column].is_number(),
                "{view}.{} of a new row",
                q.column
            );
        }
    }
    // `solve --json`: every run has the quantities it always carries, and an asymmetric
    // problem's runs those of the asymmetry.
    for (args, asymmetric) in [
        (vec!["--levels", "1"], false),
        (
            vec![
                "--levels",
                "1",
                "--bound",
                "elevation_offset_deg=-10:10",
                "--bound",
                "pronation_offset_deg=-10:10",
                "--bound",
                "downstroke_share=0.4:0.6",
            ],
            true,
        ),
    ] {
        let mut all = vec!["solve", "--speed", "10", "--json"];
        all.extend(args);
        let out: serde_json::Value = TestCommand::new(&all).stdout_json();
        let runs = out["runs"].as_array().unwrap();
        assert!(!runs.is_empty());
        for run in runs {
            for q in STORED_QUANTITIES {
                let carried = run.get(q.column).is_some();
                let claimed = match q.json {
                    RunJson::Always => true,
                    RunJson::WhereAsymmetric => asymmetric,
                    RunJson::Never => false,
                };
                assert_eq!(carried, claimed, "`{}` in a run of {all:?}", q.column);
            }
        }
    }
}

/// The stored quantities that count the solver's work, which an evaluation does not have.
const SOLVER_COUNTERS: [&str; 2] = ["iterations", "evaluations"];

#[test]
fn eval_at_a_stored_optimum_gives_every_stored_quantity_of_a_wingbeat() {
    let dir = tempfile::tempdir().unwrap();
    let db = smoke_database(dir.path());
    let db = db.as_str();
    let stored = query_json(
        db,
        "SELECT * FROM global_solutions WHERE sweep = 'smoke' AND speed_mps = 8",
    );
    let stored = &stored[0];
    let arg = |column: &str| stored[column].to_string();
    let out: serde_json::Value = TestCommand::new(&["eval", "--json", "--speed", "8"])
        .args(&[
            "--frequency",
            &arg("frequency_hz"),
            "--elevation-amplitude",
            &arg("elevation_amplitude_deg"),
            "--pronation-amplitude",
            &arg("pronation_amplitude_deg"),
            "--stroke-plane",
            &arg("stroke_plane_deg"),
            "--extension-amplitude",
            &arg("extension_amplitude"),
        ])
        .stdout_json();
    for q in STORED_QUANTITIES {
        if SOLVER_COUNTERS.contains(&q.column) {
            continue;
        }
        // A pair's components are stored as columns of their own.
        let value = out.get(q.column).cloned().or_else(|| {
            let (pair, index) = match q.column {
                "residual_x_n" => ("residual_n", 0),
                "residual_z_n" => ("residual_n", 1),
                _ => return None,
            };
            out[pair].get(index).cloned()
        });
        let want = stored[q.column].as_f64().unwrap();
        // Like `solve --json`, `eval` shows an asymmetry value only off the paper's.
        let paper = wingbeat::optimise::Variable::EVERY
            .iter()
            .find(|v| v.key() == q.column)
            .and_then(|v| v.paper_value());
        let value = match value.and_then(|v| v.as_f64()) {
            Some(value) => value,
            None if q.json == RunJson::WhereAsymmetric && paper == Some(want) => continue,
            None => panic!("`eval --json` has no `{}`", q.column),
        };
        assert!(
            (value - want).abs() <= 1e-9 * (1.0 + want.abs()),
            "{}: eval {value}, stored {want}",
            q.column
        );
    }
}
