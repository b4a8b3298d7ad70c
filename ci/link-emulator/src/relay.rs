//! The link emulator: two pseudo-terminals, A and B, joined by a full-duplex UART line — one
//! [`Wire`] and one thread per direction. Each thread takes bytes from its input pty only while
//! the transmit buffer has room (so a writer that outruns the line fills the kernel's pty buffer
//! in front of it and then blocks, as on a real port), and writes each byte to the other pty at
//! the instant the wire model says it arrives.

use crate::pty::{self, Pty};
use crate::wire::{LineConfig, Wire};
use std::io;
use std::os::fd::RawFd;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Longest sleep of a relay thread, so that it sees a stop request promptly.
const MAX_WAIT: Duration = Duration::from_millis(50);

/// A running emulator; dropping it stops the relay and closes both ptys (the programs on them
/// see a hangup).
pub struct Emulator {
    a: Pty,
    b: Pty,
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<io::Result<()>>>,
    relayed: [Arc<AtomicU64>; 2],
}

impl Emulator {
    /// Opens the two ptys and starts relaying with `config` in both directions.
    pub fn start(config: LineConfig) -> io::Result<Emulator> {
        let (a, b) = (Pty::open()?, Pty::open()?);
        let stop = Arc::new(AtomicBool::new(false));
        let relayed = [Arc::new(AtomicU64::new(0)), Arc::new(AtomicU64::new(0))];
        let mut threads = Vec::new();
        for (from, to, count) in [
            (a.master(), b.master(), &relayed[0]),
            (b.master(), a.master(), &relayed[1]),
        ] {
            let (stop, count) = (Arc::clone(&stop), Arc::clone(count));
            threads.push(std::thread::spawn(move || {
                // A UART's bytes leave on time whatever the host does (stewart_exec::scheduling).
                let _real_time = stewart_exec::scheduling::RealTimeThread::enter();
                relay(from, to, Wire::new(config), &stop, &count)
            }));
        }
        Ok(Emulator {
            a,
            b,
            stop,
            threads,
            relayed,
        })
    }

    /// End A's serial device (e.g. the plant's).
    pub fn path_a(&self) -> &Path {
        self.a.slave_path()
    }

    /// End B's serial device (e.g. the controller's).
    pub fn path_b(&self) -> &Path {
        self.b.slave_path()
    }

    /// Bytes delivered so far A → B and B → A.
    pub fn relayed(&self) -> [u64; 2] {
        [
            self.relayed[0].load(Ordering::Relaxed),
            self.relayed[1].load(Ordering::Relaxed),
        ]
    }

    /// Stops both directions and reports the first relay error, if any.
    pub fn stop(mut self) -> io::Result<()> {
        self.join()
    }

    fn join(&mut self) -> io::Result<()> {
        self.stop.store(true, Ordering::Relaxed);
        let mut result = Ok(());
        for thread in self.threads.drain(..) {
            let outcome = thread
                .join()
                .unwrap_or_else(|_| Err(io::Error::other("a relay thread panicked")));
            if result.is_ok() {
                result = outcome;
            }
        }
        result
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        let _ = self.join();
    }
}

/// One direction until `stop`: `from` → wire → `to`.
fn relay(
    from: RawFd,
    to: RawFd,
    mut wire: Wire,
    stop: &AtomicBool,
    relayed: &AtomicU64,
) -> io::Result<()> {
    let mut input = vec![0u8; 4096];
    let mut output = Vec::new();
    while !stop.load(Ordering::Relaxed) {
        let now = Instant::now();
        output.clear();
        wire.take_arrived(now, &mut output);
        if !output.is_empty() {
            pty::write_all(to, &output)?;
            relayed.fetch_add(output.len() as u64, Ordering::Relaxed);
        }
        let room = wire.room(now).min(input.len());
        let wait = wire
            .next_event()
            .map_or(MAX_WAIT, |t| t.saturating_duration_since(now).min(MAX_WAIT));
        let events = if room > 0 { libc::POLLIN } else { 0 };
        let ready = pty::poll(from, events, wait)?;
        if ready & libc::POLLIN != 0 {
            match pty::read(from, &mut input[..room]) {
                Ok(n) => wire.accept(Instant::now(), &input[..n]),
                // No slave end open for a moment (the pty holds one, so this is transient).
                Err(e) if e.raw_os_error() == Some(libc::EIO) => {
                    std::thread::sleep(Duration::from_millis(1))
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
    }
    Ok(())
}
