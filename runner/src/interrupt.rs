//! SIGINT and SIGTERM during a batch. The first signal asks the batch to stop: no run starts
//! after it, running ones stop at their next sample and finish their recordings (with a
//! summary section and a metadata record saying where they stopped), and the batch writes its
//! files with those runs marked, then exits 130 (SIGINT) or 143 (SIGTERM). A second signal ends
//! the process at once (`_exit`); recordings then hold only whole chunks, as after `kill -9`
//! (each chunk reaches the file in one `write`, which a caught signal does not cut short).

use std::sync::atomic::{AtomicI32, AtomicUsize, Ordering};

/// The first signal received (0: none).
static SIGNAL: AtomicI32 = AtomicI32::new(0);
/// Runs stopped before their end, and runs not started, because of the signal.
static STOPPED: AtomicUsize = AtomicUsize::new(0);
static NOT_STARTED: AtomicUsize = AtomicUsize::new(0);

extern "C" fn on_signal(signal: libc::c_int) {
    if SIGNAL
        .compare_exchange(0, signal, Ordering::SeqCst, Ordering::SeqCst)
        .is_err()
    {
        // SAFETY: `_exit` is async-signal-safe; nothing else runs here.
        unsafe { libc::_exit(128 + signal) };
    }
}

/// Catches SIGINT and SIGTERM for the rest of the process.
pub fn install() {
    for signal in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: a zeroed sigaction with a handler that only touches an atomic (or calls
        // `_exit`); SA_RESTART keeps the other threads' system calls from failing with EINTR.
        unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            action.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(signal, &action, std::ptr::null_mut());
        }
    }
}

/// The signal that asked the batch to stop, if one did.
pub fn requested() -> Option<Signal> {
    match SIGNAL.load(Ordering::Relaxed) {
        0 => None,
        number => Some(Signal(number)),
    }
}

/// A caught signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Signal(libc::c_int);

impl Signal {
    pub fn name(self) -> &'static str {
        if self.0 == libc::SIGINT {
            "SIGINT"
        } else {
            "SIGTERM"
        }
    }

    /// The exit code after it: 128 + the signal number (130, 143), as a shell reports it.
    pub fn exit_code(self) -> u8 {
        u8::try_from(128 + self.0).unwrap_or(u8::MAX)
    }
}

/// Counts a run stopped before its end.
pub fn note_stopped() {
    STOPPED.fetch_add(1, Ordering::Relaxed);
}

/// Counts a run not started.
pub fn note_not_started() {
    NOT_STARTED.fetch_add(1, Ordering::Relaxed);
}

/// Runs stopped before their end, runs not started.
pub fn counts() -> (usize, usize) {
    (
        STOPPED.load(Ordering::Relaxed),
        NOT_STARTED.load(Ordering::Relaxed),
    )
}
