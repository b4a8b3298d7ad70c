//! Printing to stdout that survives a closed pipe: `stewart-run … | head` closes stdout early,
//! and `println!` would panic on the `EPIPE`. [`out!`] and [`outln!`] write what they can;
//! once stdout is gone, the rest of the output is dropped and the command finishes its work
//! (files, exit code) as it would have.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

/// Set once a write to stdout failed.
static CLOSED: AtomicBool = AtomicBool::new(false);

/// Writes `text` to stdout unless stdout is closed.
pub fn print(text: std::fmt::Arguments) {
    if CLOSED.load(Ordering::Relaxed) {
        return;
    }
    if std::io::stdout().lock().write_fmt(text).is_err() {
        CLOSED.store(true, Ordering::Relaxed);
    }
}

/// `print!` that does not panic on a closed stdout.
#[macro_export]
macro_rules! out {
    ($($arg:tt)*) => { $crate::stdout::print(format_args!($($arg)*)) };
}

/// `println!` that does not panic on a closed stdout.
#[macro_export]
macro_rules! outln {
    () => { $crate::stdout::print(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::stdout::print(format_args!("{}\n", format_args!($($arg)*))) };
}
