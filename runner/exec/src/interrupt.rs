//! SIGINT and SIGTERM during a batch. The first signal asks the batch to stop: no run starts
//! after it, running ones stop at their next sample and finish their recordings (with a
//! summary section and a metadata record saying where they stopped), and the batch writes its
//! files with those runs marked, then exits 130 (SIGINT) or 143 (SIGTERM). A second signal ends
//! the process at once (`_exit`), but never in the middle of a recording's chunk write (the
//! kernel cuts a write short at a page when the process exits during it): a write in flight is
//! finished first ([`whole_write`]), so recordings hold whole chunks only.

use std::sync::atomic::{AtomicBool, AtomicI32, AtomicUsize, Ordering};

/// The first signal received (0: none).
static SIGNAL: AtomicI32 = AtomicI32::new(0);
/// Runs stopped before their end, and runs not started, because of the signal.
static STOPPED: AtomicUsize = AtomicUsize::new(0);
static NOT_STARTED: AtomicUsize = AtomicUsize::new(0);
/// Writes in flight ([`whole_write`]), the exit a second signal asked for (0: none), and
/// whether it did.
static WRITES_IN_FLIGHT: AtomicUsize = AtomicUsize::new(0);
static EXIT_CODE: AtomicI32 = AtomicI32::new(0);
static EXIT_REQUESTED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(signal: libc::c_int) {
    if SIGNAL
        .compare_exchange(0, signal, Ordering::SeqCst, Ordering::SeqCst)
        .is_err()
    {
        EXIT_CODE.store(128 + signal, Ordering::SeqCst);
        EXIT_REQUESTED.store(true, Ordering::SeqCst);
        if WRITES_IN_FLIGHT.load(Ordering::SeqCst) == 0 {
            // SAFETY: `_exit` is async-signal-safe; nothing else runs here.
            unsafe { libc::_exit(128 + signal) };
        }
        // Otherwise the last write in flight exits when it is done.
    }
}

/// Runs `write` (one whole record or chunk of a recording) so that a second signal does not
/// end the process inside it: the exit waits until every write in flight is done, and no write
/// starts after it was asked for.
pub fn whole_write<T>(write: impl FnOnce() -> T) -> T {
    WRITES_IN_FLIGHT.fetch_add(1, Ordering::SeqCst);
    if EXIT_REQUESTED.load(Ordering::SeqCst) {
        leave_write();
        // The exit is under way on the thread of the last write in flight.
        loop {
            std::thread::park();
        }
    }
    let result = write();
    leave_write();
    result
}

fn leave_write() {
    if WRITES_IN_FLIGHT.fetch_sub(1, Ordering::SeqCst) == 1 && EXIT_REQUESTED.load(Ordering::SeqCst)
    {
        // SAFETY: `_exit` ends the process without running anything else of it.
        unsafe { libc::_exit(EXIT_CODE.load(Ordering::SeqCst)) };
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
