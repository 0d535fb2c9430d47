//! Ctrl-C (SIGINT) and SIGTERM during `skyport render`: the first asks the render to stop,
//! the second exits at once.
//!
//! The first signal sets a flag that the renderer checks before each row: the rows in flight
//! finish, the image so far is written (its per-pixel sample counts in the EXR header), the
//! checkpoint too if there is one, and skyport exits with [`EXIT_INTERRUPTED`]. A second
//! signal exits immediately with [`EXIT_ABORTED`]; outputs and checkpoints are replaced
//! atomically, so whatever was on disk stays valid.

use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};

use anyhow::{Context, Result};

/// Exit status after an interrupted render whose image (and checkpoint) was written: 128 +
/// SIGINT, as shells report a process ended by Ctrl-C.
pub const EXIT_INTERRUPTED: u8 = 130;
/// Exit status after a second signal: skyport stopped at once, writing nothing more.
pub const EXIT_ABORTED: u8 = 131;

/// Set by the first signal.
static STOP: AtomicBool = AtomicBool::new(false);
/// Signals received.
static SIGNALS: AtomicU32 = AtomicU32::new(0);

/// The error a command returns when it stopped early because of a signal (after writing what
/// it had); `main` turns it into [`EXIT_INTERRUPTED`].
#[derive(Debug, thiserror::Error)]
#[error("interrupted: {0}")]
pub struct Interrupted(pub String);

/// Installs the handler (for SIGINT, SIGTERM and SIGHUP) and returns the flag the first signal
/// sets.
pub fn install() -> Result<&'static AtomicBool> {
    ctrlc::set_handler(|| {
        if SIGNALS.fetch_add(1, Ordering::SeqCst) == 0 {
            STOP.store(true, Ordering::SeqCst);
            eprintln!("\ninterrupted: finishing the rows in flight, then writing the image (interrupt again to quit at once)");
        } else {
            eprintln!("\ninterrupted again: exiting now");
            std::process::exit(EXIT_ABORTED.into());
        }
    })
    .context("cannot install the Ctrl-C handler")?;
    Ok(&STOP)
}
