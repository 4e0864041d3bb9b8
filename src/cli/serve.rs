//! `wingbeat serve`: a local, read-only web page over the database (`wingbeat::serve`).

use crate::cli::sweep::{CliResult, DbArgs};
use clap::Args;
use std::net::IpAddr;

/// Watch sweeps and browse their results in a local web page (read only).
#[derive(Debug, Args)]
pub struct ServeArgs {
    #[command(flatten)]
    db: DbArgs,
    /// The port to listen on (0: any free one).
    #[arg(long, default_value_t = 8000)]
    port: u16,
    /// The address to bind; a non-loopback one needs --allow-remote.
    #[arg(long, default_value = "127.0.0.1")]
    bind: IpAddr,
    /// Allow a non-loopback --bind: anyone who can reach the port and has the printed
    /// address's token can read the whole database.
    #[arg(long)]
    allow_remote: bool,
}

/// The most memory SQLite may take in the server's process (`sqlite3_hard_heap_limit64`): a
/// query that needs more fails alone, with SQLite's "out of memory", and the pages go on.
const SQLITE_HEAP_LIMIT_BYTES: i64 = 512 * 1024 * 1024;

pub fn run(args: ServeArgs) -> CliResult {
    let listen = wingbeat::serve::Listen {
        bind: args.bind,
        port: args.port,
        allow_remote: args.allow_remote,
    };
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    if args.allow_remote {
        eprintln!(
            "warning: --allow-remote: anyone who can reach port {} of this machine and has the \
             address below, with its token, can read the whole database; the token is its only \
             protection, so share the address only with those who may read it",
            args.port
        );
    }
    // SAFETY: called before any SQLite connection of this process is opened; the call only
    // sets a number of SQLite's, which every later allocation reads under SQLite's own mutex.
    unsafe { libsqlite3_sys::sqlite3_hard_heap_limit64(SQLITE_HEAP_LIMIT_BYTES) };
    runtime.block_on(wingbeat::serve::serve(
        &args.db.db,
        listen,
        None,
        |serving| {
            println!(
                "serving {} read only at {} (Ctrl-C stops)",
                args.db.db,
                serving.url()
            );
        },
    ))?;
    Ok(())
}
