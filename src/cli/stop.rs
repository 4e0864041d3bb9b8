//! How a run ends when it is asked to. Ctrl-C (SIGINT), SIGTERM (what SLURM and `kill` send),
//! SIGHUP (a closed terminal or ssh session) and a closed output (`sweep run … | head -1`)
//! all stop a run the same way: no more jobs are claimed (or, during an expansion, no more
//! chunks written), the running solves finish and are committed, the store is closed so that
//! the `.db` file alone holds every committed row, and the program exits with a status that
//! says the sweep is unfinished: 128 plus the signal's number (130, 143, 129; 141 for the
//! closed output, as SIGPIPE would). A second Ctrl-C exits at once.
//!
//! Output goes through [`say!`] and [`note!`], which never panic on a closed stream (as
//! `println!` does): a closed standard output is one more way to be asked to stop.

use std::fmt;
use std::io::Write;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::{Arc, OnceLock};

/// Why a run was asked to stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cause {
    /// Ctrl-C.
    Interrupt,
    /// SIGTERM.
    Terminate,
    /// SIGHUP.
    HangUp,
    /// The standard output was closed.
    ClosedOutput,
    /// A time limit of the program's own (`worker --max-time`).
    TimeLimit,
}

impl Cause {
    const ALL: [Cause; 5] = [
        Cause::Interrupt,
        Cause::Terminate,
        Cause::HangUp,
        Cause::ClosedOutput,
        Cause::TimeLimit,
    ];

    /// The exit status of a run stopped for this cause.
    pub fn exit_status(self) -> i32 {
        match self {
            Self::Interrupt => 128 + libc::SIGINT,
            Self::Terminate => 128 + libc::SIGTERM,
            Self::HangUp => 128 + libc::SIGHUP,
            Self::ClosedOutput => 128 + libc::SIGPIPE,
            // Stopped on purpose, at a limit the user set: the work left is for the next run.
            Self::TimeLimit => 0,
        }
    }

    fn code(self) -> u8 {
        Self::ALL.iter().position(|&c| c == self).unwrap_or(0) as u8 + 1
    }
}

impl fmt::Display for Cause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Interrupt => "Ctrl-C",
            Self::Terminate => "SIGTERM",
            Self::HangUp => "SIGHUP (the terminal closed)",
            Self::ClosedOutput => "a closed output",
            Self::TimeLimit => "--max-time",
        })
    }
}

/// The run's stop: its flag (what the runner and the expansion read) and its first cause.
struct Stop {
    flag: Arc<AtomicBool>,
    cause: AtomicU8,
}

static STOP: OnceLock<Stop> = OnceLock::new();

fn stop() -> &'static Stop {
    STOP.get_or_init(|| Stop {
        flag: Arc::new(AtomicBool::new(false)),
        cause: AtomicU8::new(0),
    })
}

/// Asks the run to stop, for `cause` (the first cause is the one reported).
pub fn request(cause: Cause) {
    let stop = stop();
    let _ = stop
        .cause
        .compare_exchange(0, cause.code(), Ordering::SeqCst, Ordering::SeqCst);
    stop.flag.store(true, Ordering::SeqCst);
}

/// Why the run was asked to stop, if it was.
pub fn cause() -> Option<Cause> {
    let code = stop().cause.load(Ordering::SeqCst);
    Cause::ALL.get(usize::from(code).checked_sub(1)?).copied()
}

/// The flag the runner stops on, with the handlers of SIGINT, SIGTERM and SIGHUP installed
/// (inside a tokio runtime). A closed pipe is told by the write that fails, so SIGPIPE is
/// ignored from here on.
pub fn install() -> Arc<AtomicBool> {
    // SAFETY: `SIG_IGN` installs no handler of ours, so no Rust code runs in signal context;
    // ignoring SIGPIPE turns a write to a closed pipe into an `EPIPE` error, which `say!` and
    // `note!` handle.
    unsafe { libc::signal(libc::SIGPIPE, libc::SIG_IGN) };
    use tokio::signal::unix::{SignalKind, signal};
    for (kind, cause) in [
        (SignalKind::terminate(), Cause::Terminate),
        (SignalKind::hangup(), Cause::HangUp),
    ] {
        if let Ok(mut signals) = signal(kind) {
            tokio::spawn(async move {
                if signals.recv().await.is_some() {
                    request(cause);
                    note_args(format_args!(
                        "{cause}: finishing the running jobs and committing"
                    ));
                }
            });
        }
    }
    // A pipe whose reader has gone is seen at the next write, which may be the run's last
    // line: watch for it, so that `sweep run … | head -1` stops the run when `head` exits.
    tokio::spawn(async {
        loop {
            tokio::time::sleep(std::time::Duration::from_millis(500)).await;
            if output_closed() {
                request(Cause::ClosedOutput);
                return;
            }
        }
    });
    tokio::spawn(async {
        if tokio::signal::ctrl_c().await.is_ok() {
            request(Cause::Interrupt);
            note_args(format_args!(
                "\nstopping: finishing the running jobs and committing (Ctrl-C again to exit at once)"
            ));
            if tokio::signal::ctrl_c().await.is_ok() {
                note_args(format_args!(
                    "exiting at once: what was committed is kept (the last commits may be in the \
                     file's -wal beside it: keep the two together, or run any wingbeat command on \
                     the database, which folds it in); jobs left running are taken back by the next run"
                ));
                std::process::exit(Cause::Interrupt.exit_status());
            }
        }
    });
    Arc::clone(&stop().flag)
}

/// Whether standard output is a pipe or socket whose reader has gone (`poll` reports an
/// error or a hang-up on it; a terminal or a file never does).
fn output_closed() -> bool {
    let mut watched = libc::pollfd {
        fd: libc::STDOUT_FILENO,
        events: 0,
        revents: 0,
    };
    // SAFETY: `watched` is one valid `pollfd` that lives across the call, which only writes
    // its `revents`; a zero timeout never blocks.
    let ready = unsafe { libc::poll(&mut watched, 1, 0) };
    ready > 0 && watched.revents & (libc::POLLERR | libc::POLLHUP) != 0
}

/// Prints a line to standard output; a closed output asks the run to stop, and nothing
/// more is printed.
pub fn say_args(args: fmt::Arguments<'_>) {
    static CLOSED: AtomicBool = AtomicBool::new(false);
    if CLOSED.load(Ordering::SeqCst) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if writeln!(out, "{args}").and_then(|()| out.flush()).is_err() {
        CLOSED.store(true, Ordering::SeqCst);
        request(Cause::ClosedOutput);
    }
}

/// Prints a line to standard error, ignoring a closed one (a hung-up terminal).
pub fn note_args(args: fmt::Arguments<'_>) {
    let _ = writeln!(std::io::stderr().lock(), "{args}");
}

/// `say!(...)`: [`say_args`] with `format!`'s arguments.
macro_rules! say {
    ($($arg:tt)*) => { $crate::cli::stop::say_args(format_args!($($arg)*)) };
}

/// `note!(...)`: [`note_args`] with `format!`'s arguments.
macro_rules! note {
    ($($arg:tt)*) => { $crate::cli::stop::note_args(format_args!($($arg)*)) };
}

pub(crate) use {note, say};
