//! Clean stops on Ctrl-C (SIGINT) and SIGTERM (what `scancel` and a Slurm time limit send).
//!
//! A handler thread ([`signal_hook`]'s iterator, so the work in the handler is ordinary
//! code, not async-signal-safe code) waits for the first signal, then waits for any file
//! write in progress ([`critical`]) to finish, removes the lock files this process holds,
//! and exits with 128 + the signal number (130 for Ctrl-C). Every results file is written to
//! a temporary name and renamed inside [`critical`], and a folder is marked done only after
//! all its files, so what finished is kept, nothing half-written remains, and running the
//! same command again resumes.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock, PoisonError};

use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

/// Held while a file is written and renamed; the handler takes it before exiting.
static WRITING: Mutex<()> = Mutex::new(());
/// Lock files held by this process, removed on a signal.
static LOCKS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
/// Whether the handler is installed (or the OS error that stopped it, shared by every later
/// call).
static INSTALLED: OnceLock<Result<(), Arc<std::io::Error>>> = OnceLock::new();

fn guard<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Installs the SIGINT/SIGTERM handler thread (once per process; later calls are no-ops).
///
/// # Errors
/// The OS error when the handler or its thread cannot be set up.
pub fn install() -> std::io::Result<()> {
    INSTALLED
        .get_or_init(|| {
            let mut signals = Signals::new([SIGINT, SIGTERM]).map_err(Arc::new)?;
            std::thread::Builder::new()
                .name("dad-signals".into())
                .spawn(move || {
                    if let Some(signal) = signals.forever().next() {
                        stop(signal);
                    }
                })
                .map(|_| ())
                .map_err(Arc::new)
        })
        .clone()
        .map_err(std::io::Error::other)
}

/// Waits for the write in progress, removes this process's lock files, and exits.
fn stop(signal: i32) -> ! {
    // Held until exit: no write starts after this point.
    let _writing = guard(&WRITING);
    for path in guard(&LOCKS).iter() {
        let _ = std::fs::remove_file(path);
    }
    eprintln!("\ninterrupted: finished results are kept; run the same command again to resume");
    std::process::exit(128 + signal)
}

/// Runs `f` (a file write and rename) so that a signal cannot end the process inside it.
pub fn critical<T>(f: impl FnOnce() -> T) -> T {
    let _writing = guard(&WRITING);
    f()
}

/// Records a lock file to remove on a signal.
pub(crate) fn register_lock(path: &Path) {
    guard(&LOCKS).push(path.to_path_buf());
}

/// Forgets a lock file released normally.
pub(crate) fn unregister_lock(path: &Path) {
    let mut locks = guard(&LOCKS);
    if let Some(i) = locks.iter().position(|p| p == path) {
        locks.swap_remove(i);
    }
}
