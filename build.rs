//! Rebuilds when a migration changes: `sqlx::migrate!` embeds the migrations at compile time.
fn main() {
    println!("cargo:rerun-if-changed=migrations");
}
