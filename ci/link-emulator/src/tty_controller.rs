//! The Rust controller on a tty: the firmwares' own loop ([`stewart_runtime::ControllerLoop`],
//! Algorithm 1 around the protocol session) with the host as its board — the tty as the UART,
//! [`Instant`] as the microsecond clock and the tick source. It is what the QEMU and FRDM
//! firmwares run, minus their hardware, so a serial-path test can put the Rust controller behind
//! a link at a true baud rate.

use crate::pty;
use std::collections::VecDeque;
use std::fs::{File, OpenOptions};
use std::io;
use std::os::fd::AsRawFd;
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;
use std::time::{Duration, Instant};
use stewart_runtime::{
    ByteUart, ControllerLoop, EventLog, LoopEvent, MicrosClock, PeriodOutOfRange, TickSource,
};

/// Longest sleep between two looks at the tty while idle.
const IDLE_WAIT: Duration = Duration::from_millis(20);
/// How long a read of an empty receive buffer waits in the kernel for a byte: the loop's spin
/// time ([`stewart_runtime::SPIN_BEFORE_SLEEP_US`]). Where a firmware spins between the bytes
/// of a frame, the host process sleeps until the next byte wakes it, as a blocking C
/// controller does; a busy spin would make the scheduler of a shared host serve it last.
const READ_WAIT: Duration = Duration::from_micros(stewart_runtime::SPIN_BEFORE_SLEEP_US as u64);

/// The tty as the loop's UART. A hangup (the far end closed) or a read error ends the loop.
struct TtyUart {
    tty: File,
    received: VecDeque<u8>,
    ended: Option<io::Result<()>>,
    /// When the tick source next ticks (real time), so that a sleep wakes for it.
    next_tick: Option<Instant>,
}

impl TtyUart {
    fn fill(&mut self) {
        if self.ended.is_some() {
            return;
        }
        if let Err(e) = pty::poll(self.tty.as_raw_fd(), libc::POLLIN, READ_WAIT) {
            self.ended = Some(Err(e));
            return;
        }
        let mut buffer = [0u8; 512];
        match pty::read(self.tty.as_raw_fd(), &mut buffer) {
            Ok(0) => self.ended = Some(Ok(())),
            Ok(n) => self.received.extend(&buffer[..n]),
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => {}
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            // A pty whose master closed reads EIO: the link hung up.
            Err(e) if e.raw_os_error() == Some(libc::EIO) => self.ended = Some(Ok(())),
            Err(e) => self.ended = Some(Err(e)),
        }
    }
}

impl ByteUart for TtyUart {
    fn read_byte(&mut self) -> Option<u8> {
        if self.received.is_empty() {
            self.fill();
        }
        self.received.pop_front()
    }

    fn write_all(&mut self, bytes: &[u8]) {
        if let Err(e) = pty::write_all(self.tty.as_raw_fd(), bytes) {
            if self.ended.is_none() {
                self.ended = Some(if e.raw_os_error() == Some(libc::EIO) {
                    Ok(())
                } else {
                    Err(e)
                });
            }
        }
    }

    fn sleep_until_activity(&mut self) {
        if !self.received.is_empty() || self.ended.is_some() {
            return;
        }
        let now = Instant::now();
        let wait = self.next_tick.map_or(IDLE_WAIT, |t| {
            t.saturating_duration_since(now).min(IDLE_WAIT)
        });
        match pty::poll(self.tty.as_raw_fd(), libc::POLLIN, wait) {
            Ok(events) if events & libc::POLLHUP != 0 => self.ended = Some(Ok(())),
            Ok(_) => {}
            Err(e) => self.ended = Some(Err(e)),
        }
    }
}

/// The host's monotonic clock as the loop's microsecond clock and periodic tick.
struct HostClock {
    origin: Instant,
    /// Real time: the period and when ticking (re)started.
    ticking: Option<(Duration, Instant)>,
}

impl MicrosClock for HostClock {
    fn now_us(&self) -> u32 {
        // Wrapping, as the trait says.
        self.origin.elapsed().as_micros() as u32
    }
}

impl TickSource for HostClock {
    fn start_ticking(&mut self, period_us: u32) -> Result<(), PeriodOutOfRange> {
        if period_us == 0 {
            return Err(PeriodOutOfRange {
                period_us,
                max_period_us: u32::MAX,
            });
        }
        self.ticking = Some((Duration::from_micros(u64::from(period_us)), Instant::now()));
        Ok(())
    }

    fn stop_ticking(&mut self) {
        self.ticking = None;
    }

    fn ticks(&self) -> u32 {
        self.ticking.map_or(0, |(period, start)| {
            (start.elapsed().as_nanos() / period.as_nanos()) as u32
        })
    }
}

impl HostClock {
    fn next_tick(&self) -> Option<Instant> {
        self.ticking
            .map(|(period, start)| start + period * (self.ticks().wrapping_add(1)))
    }
}

/// Writes the loop's events to stderr when verbose.
struct StderrLog {
    verbose: bool,
}

impl EventLog for StderrLog {
    fn record(&mut self, event: LoopEvent) {
        if self.verbose {
            eprintln!("tty-controller: {event:?}");
        }
    }
}

/// Opens `device` raw and runs the controller loop until the far end hangs up (`Ok`) or the tty
/// fails (`Err`).
pub fn serve(device: &Path, verbose: bool) -> io::Result<()> {
    // A board's controller is not descheduled (stewart_exec::scheduling).
    let _real_time = stewart_exec::scheduling::RealTimeThread::enter();
    let tty = OpenOptions::new()
        .read(true)
        .write(true)
        .custom_flags(libc::O_NOCTTY | libc::O_NONBLOCK)
        .open(device)?;
    pty::make_raw(tty.as_raw_fd())?;
    let mut uart = TtyUart {
        tty,
        received: VecDeque::new(),
        ended: None,
        next_tick: None,
    };
    let mut clock = HostClock {
        origin: Instant::now(),
        ticking: None,
    };
    let mut log = StderrLog { verbose };
    let mut controller_loop = ControllerLoop::new(&mut clock);
    if verbose {
        eprintln!(
            "tty-controller: {}: waiting for a handshake",
            device.display()
        );
    }
    loop {
        uart.next_tick = clock.next_tick();
        controller_loop.poll(&mut uart, &mut clock, &mut log);
        if let Some(ended) = uart.ended.take() {
            return ended;
        }
    }
}
