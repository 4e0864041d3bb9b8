//! One way to run the `wingbeat` binary in tests (after ripgrep's `tests/util.rs`): a failure
//! shows the command, its exit status, its stdout and its stderr.

use std::process::{Command, Output};

/// Runs `wingbeat ARGS` to the end and returns what it did, whatever its exit status.
pub fn wingbeat(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wingbeat"))
        .args(args)
        .output()
        .expect("run wingbeat")
}

/// Runs `wingbeat ARGS` and asserts that it succeeded.
pub fn wingbeat_ok(args: &[&str]) -> Output {
    let out = wingbeat(args);
    assert!(out.status.success(), "{}", describe(args, &out));
    out
}

/// The command, its status and its output, for an assertion message.
pub fn describe(args: &[&str], out: &Output) -> String {
    format!(
        "command: wingbeat {}\nstatus: {}\n--- stdout\n{}\n--- stderr\n{}",
        args.join(" "),
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// The first value of the first row of `wingbeat query SQL --db DB --csv` (which must succeed).
pub fn query_first(db: &str, sql: &str) -> String {
    let out = wingbeat_ok(&["query", sql, "--db", db, "--csv"]);
    let text = String::from_utf8(out.stdout).expect("UTF-8 output");
    let row = text
        .lines()
        .nth(1)
        .unwrap_or_else(|| panic!("no row from {sql}"));
    row.split(',').next().unwrap().trim().to_string()
}

/// A repeatable pseudo-random sequence in [0, 1) (a fixed linear congruential generator).
pub fn uniform_sequence(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The rows of `wingbeat query SQL --db DB --json` (which must succeed), as JSON objects.
pub fn query_json(db: &str, sql: &str) -> Vec<serde_json::Map<String, serde_json::Value>> {
    let out = wingbeat_ok(&["query", sql, "--db", db, "--json"]);
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{sql}: {e}"))
}
