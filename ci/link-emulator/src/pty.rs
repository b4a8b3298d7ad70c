//! Pseudo-terminals and the few raw fd operations the relay and the tty controller need (poll
//! with a sub-millisecond timeout, read, write everything).

use std::ffi::CStr;
use std::fs::{File, OpenOptions};
use std::io;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd, RawFd};
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A pseudo-terminal: the master the relay reads and writes, and the slave path a program opens
/// as its serial port. The pty keeps the slave open itself, so that a program closing and
/// reopening its port (stewart-run does so per scenario) never hangs up the master.
pub struct Pty {
    master: OwnedFd,
    slave_path: PathBuf,
    _held_slave: File,
}

fn check(result: libc::c_int) -> io::Result<libc::c_int> {
    if result < 0 {
        Err(io::Error::last_os_error())
    } else {
        Ok(result)
    }
}

/// Puts a tty in raw mode (no echo, no line editing, no character translation), 8 data bits.
pub fn make_raw(fd: RawFd) -> io::Result<()> {
    // SAFETY: termios is plain data; tcgetattr fills it before use.
    let mut termios: libc::termios = unsafe { std::mem::zeroed() };
    check(unsafe { libc::tcgetattr(fd, &mut termios) })?;
    unsafe { libc::cfmakeraw(&mut termios) };
    check(unsafe { libc::tcsetattr(fd, libc::TCSANOW, &termios) })?;
    Ok(())
}

impl Pty {
    /// Opens a new pty pair in raw mode.
    pub fn open() -> io::Result<Pty> {
        // SAFETY: posix_openpt returns a new fd or -1; the OwnedFd takes it over.
        let master =
            check(unsafe { libc::posix_openpt(libc::O_RDWR | libc::O_NOCTTY | libc::O_CLOEXEC) })?;
        let master = unsafe { OwnedFd::from_raw_fd(master) };
        check(unsafe { libc::grantpt(master.as_raw_fd()) })?;
        check(unsafe { libc::unlockpt(master.as_raw_fd()) })?;
        let mut name = [0 as libc::c_char; 128];
        let result = unsafe { libc::ptsname_r(master.as_raw_fd(), name.as_mut_ptr(), name.len()) };
        if result != 0 {
            return Err(io::Error::from_raw_os_error(result));
        }
        let slave_path = PathBuf::from(
            unsafe { CStr::from_ptr(name.as_ptr()) }
                .to_string_lossy()
                .into_owned(),
        );
        let held_slave = OpenOptions::new()
            .read(true)
            .write(true)
            .custom_flags(libc::O_NOCTTY)
            .open(&slave_path)?;
        make_raw(held_slave.as_raw_fd())?;
        Ok(Pty {
            master,
            slave_path,
            _held_slave: held_slave,
        })
    }

    pub fn master(&self) -> RawFd {
        self.master.as_raw_fd()
    }

    /// The path a program opens (`/dev/pts/N`).
    pub fn slave_path(&self) -> &Path {
        &self.slave_path
    }
}

/// Waits at most `timeout` until `fd` has `events` (`libc::POLLIN`, `POLLOUT`; 0 just sleeps).
/// Returns the events that occurred (0 on timeout).
pub fn poll(fd: RawFd, events: libc::c_short, timeout: Duration) -> io::Result<libc::c_short> {
    let mut poll_fd = libc::pollfd {
        fd,
        events,
        revents: 0,
    };
    let spec = libc::timespec {
        tv_sec: libc::time_t::try_from(timeout.as_secs()).unwrap_or(libc::time_t::MAX),
        tv_nsec: timeout.subsec_nanos() as libc::c_long,
    };
    // SAFETY: one valid pollfd, a valid timespec, no signal mask change.
    let result = unsafe { libc::ppoll(&mut poll_fd, 1, &spec, std::ptr::null()) };
    match check(result) {
        Ok(0) => Ok(0),
        Ok(_) => Ok(poll_fd.revents),
        Err(e) if e.kind() == io::ErrorKind::Interrupted => Ok(0),
        Err(e) => Err(e),
    }
}

/// Reads what is there (at most `buffer.len()` bytes); `Ok(0)` means end of file.
pub fn read(fd: RawFd, buffer: &mut [u8]) -> io::Result<usize> {
    // SAFETY: the buffer is valid for its length.
    let n = unsafe { libc::read(fd, buffer.as_mut_ptr().cast(), buffer.len()) };
    usize::try_from(n).map_err(|_| io::Error::last_os_error())
}

/// Writes every byte, waiting for room as long as it takes (the fd may be non-blocking).
pub fn write_all(fd: RawFd, mut bytes: &[u8]) -> io::Result<()> {
    while !bytes.is_empty() {
        // SAFETY: the slice is valid for its length.
        let n = unsafe { libc::write(fd, bytes.as_ptr().cast(), bytes.len()) };
        match usize::try_from(n) {
            Ok(n) => bytes = &bytes[n..],
            Err(_) => {
                let error = io::Error::last_os_error();
                match error.kind() {
                    io::ErrorKind::Interrupted => {}
                    io::ErrorKind::WouldBlock => {
                        poll(fd, libc::POLLOUT, Duration::from_millis(100))?;
                    }
                    _ => return Err(error),
                }
            }
        }
    }
    Ok(())
}

/// Sets or clears `O_NONBLOCK` on `fd`.
pub fn set_nonblocking(fd: RawFd, nonblocking: bool) -> io::Result<()> {
    // SAFETY: fcntl on a valid fd with integer arguments.
    let flags = check(unsafe { libc::fcntl(fd, libc::F_GETFL) })?;
    let flags = if nonblocking {
        flags | libc::O_NONBLOCK
    } else {
        flags & !libc::O_NONBLOCK
    };
    check(unsafe { libc::fcntl(fd, libc::F_SETFL, flags) })?;
    Ok(())
}
