//! The `serial` target: a board running the controller firmware (e.g. the FRDM-MCXN947 on its
//! MCU-Link virtual COM port) on a tty, 8N1 at `--baud`, no flow control. The port is opened
//! exclusively (TIOCEXCL and an exclusive `flock`, so a second stewart-run or a serial monitor
//! cannot interleave bytes), both buffers are flushed, and each scenario opens it afresh and
//! starts with Reset + Handshake (PROTOCOL.md §5.4), so a run cut off midway leaves nothing
//! behind for the next one.
//!
//! Reads and writes have deadlines of their own: a receive waits at most the read wait it is
//! given, a send waits up to [`WRITE_TIMEOUT`] for room in the transmit buffer (the port is
//! non-blocking and each direction polls for itself). A link slower than the loop fills the
//! buffer and then paces the sends; only a link that takes no byte for the whole write timeout
//! is an error.

use super::link::{ByteStream, PlantSession};
use super::LinkError;
use serialport::{ClearBuffer, DataBits, FlowControl, Parity, SerialPort, StopBits, TTYPort};
use std::io::{self, Read};
use std::os::fd::AsRawFd;
use std::path::Path;
use std::time::{Duration, Instant};

/// How long a send waits for the transmit buffer to take all its bytes before the link counts
/// as dead. A full buffer drains at the line rate (a 47-byte sample needs 4.1 ms of room at
/// 115200 baud, the largest handshake 35 ms at 115200 and 0.42 s at 9600).
pub const WRITE_TIMEOUT: Duration = Duration::from_secs(1);

/// The plant session over a serial port.
pub type SerialLink = PlantSession<SerialStream>;

/// Checks that the port exists (before any scenario runs).
pub fn check_available(path: &Path) -> Result<(), LinkError> {
    if path.exists() {
        Ok(())
    } else {
        Err(missing(path))
    }
}

fn missing(path: &Path) -> LinkError {
    LinkError::Unavailable(format!(
        "{}: no such serial port: is the board plugged in and powered? (list the ports with \
         `ls /dev/ttyACM* /dev/ttyUSB*`; the FRDM-MCXN947's MCU-Link is usually /dev/ttyACM0)",
        path.display()
    ))
}

/// A tty opened for the protocol.
pub struct SerialStream {
    port: TTYPort,
    path: String,
}

/// Opens `path` at `baud` 8N1 and flushes both directions.
pub fn connect(path: &Path, baud: u32) -> Result<SerialLink, LinkError> {
    check_available(path)?;
    let name = path.to_string_lossy().into_owned();
    let port = serialport::new(&name, baud)
        .data_bits(DataBits::Eight)
        .parity(Parity::None)
        .stop_bits(StopBits::One)
        .flow_control(FlowControl::None)
        .timeout(Duration::from_millis(100))
        .open_native()
        .map_err(|e| open_error(path, baud, &e))?;
    port.clear(ClearBuffer::All).map_err(|e| {
        LinkError::os(
            format!("{}: cannot flush the serial port", path.display()),
            e,
        )
    })?;
    set_nonblocking(&port).map_err(|e| {
        LinkError::os(
            format!(
                "{}: cannot make the serial port non-blocking",
                path.display()
            ),
            e,
        )
    })?;
    let mut session = PlantSession::new(SerialStream { port, path: name });
    session.set_baud(baud);
    Ok(session)
}

fn open_error(path: &Path, baud: u32, error: &serialport::Error) -> LinkError {
    let text = error.to_string();
    let busy = error.kind() == serialport::ErrorKind::NoDevice
        || text.contains("busy")
        || text.contains("lock");
    if !path.exists() {
        missing(path)
    } else if busy {
        LinkError::Unavailable(format!(
            "{}: the serial port is busy ({text}): another program has it open (a serial \
             monitor, probe-rs, another stewart-run); close it and run again",
            path.display()
        ))
    } else if error.kind() == serialport::ErrorKind::InvalidInput {
        LinkError::Unavailable(format!(
            "{}: cannot open at {baud} baud ({text}): check --baud and that the path is a tty",
            path.display()
        ))
    } else {
        LinkError::Unavailable(format!(
            "{}: cannot open the serial port ({text}): check its permissions (the `dialout` \
             group) and that it is a tty",
            path.display()
        ))
    }
}

/// `O_NONBLOCK` on the port: a write takes what fits and a read what is there, and the waits are
/// the `poll`s of [`SerialStream::send`] and of `serialport`'s read.
fn set_nonblocking(port: &TTYPort) -> io::Result<()> {
    let fd = port.as_raw_fd();
    // SAFETY: fcntl on the port's open fd with integer arguments.
    let flags = unsafe { libc::fcntl(fd, libc::F_GETFL) };
    if flags < 0 || unsafe { libc::fcntl(fd, libc::F_SETFL, flags | libc::O_NONBLOCK) } < 0 {
        return Err(io::Error::last_os_error());
    }
    Ok(())
}

/// Waits until `fd` can take bytes or `deadline` passes; false on timeout.
fn wait_writable(fd: i32, deadline: Instant) -> io::Result<bool> {
    loop {
        let wait = deadline.saturating_duration_since(Instant::now());
        if wait.is_zero() {
            return Ok(false);
        }
        let mut poll_fd = libc::pollfd {
            fd,
            events: libc::POLLOUT,
            revents: 0,
        };
        let timeout_ms = libc::c_int::try_from(wait.as_millis().max(1)).unwrap_or(libc::c_int::MAX);
        // SAFETY: one valid pollfd.
        match unsafe { libc::poll(&mut poll_fd, 1, timeout_ms) } {
            n if n > 0 => {
                if poll_fd.revents & (libc::POLLHUP | libc::POLLERR | libc::POLLNVAL) != 0 {
                    return Err(io::Error::new(
                        io::ErrorKind::BrokenPipe,
                        "the serial port hung up",
                    ));
                }
                return Ok(true);
            }
            0 => {}
            _ => {
                let error = io::Error::last_os_error();
                if error.kind() != io::ErrorKind::Interrupted {
                    return Err(error);
                }
            }
        }
    }
}

impl ByteStream for SerialStream {
    /// Hands every byte to the kernel's transmit buffer, waiting for room up to
    /// [`WRITE_TIMEOUT`] (whatever read wait the last receive used). It does not wait for the
    /// bytes to leave the wire (no `tcdrain`): the round trip the session measures starts when
    /// the sample is queued, so it includes the sample's own transmission.
    fn send(&mut self, mut bytes: &[u8]) -> io::Result<()> {
        let fd = self.port.as_raw_fd();
        let deadline = Instant::now() + WRITE_TIMEOUT;
        while !bytes.is_empty() {
            // SAFETY: the slice is valid for its length.
            let n = unsafe { libc::write(fd, bytes.as_ptr().cast(), bytes.len()) };
            if let Ok(n) = usize::try_from(n) {
                bytes = &bytes[n..];
                continue;
            }
            let error = io::Error::last_os_error();
            match error.kind() {
                io::ErrorKind::Interrupted => {}
                io::ErrorKind::WouldBlock => {
                    if !wait_writable(fd, deadline)? {
                        return Err(io::Error::new(
                            io::ErrorKind::TimedOut,
                            format!(
                                "the transmit buffer did not take the last {} bytes within \
                                 {} ms: is the link still moving bytes?",
                                bytes.len(),
                                WRITE_TIMEOUT.as_millis()
                            ),
                        ));
                    }
                }
                _ => return Err(error),
            }
        }
        Ok(())
    }

    fn receive(&mut self, buffer: &mut [u8], timeout: Duration) -> io::Result<usize> {
        self.port
            .set_timeout(timeout.max(Duration::from_micros(1)))
            .map_err(io::Error::from)?;
        match self.port.read(buffer) {
            Ok(0) => Err(io::Error::new(
                io::ErrorKind::UnexpectedEof,
                "the serial port was closed",
            )),
            Ok(n) => Ok(n),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock
                ) =>
            {
                Ok(0)
            }
            Err(e) => Err(e),
        }
    }

    fn discard_input(&mut self) -> io::Result<()> {
        self.port.clear(ClearBuffer::Input).map_err(io::Error::from)
    }

    fn failure_context(&mut self) -> String {
        let still_there = Path::new(&self.path).exists();
        if still_there {
            format!("\n  serial port {}: still present", self.path)
        } else {
            format!(
                "\n  serial port {}: gone (the board was unplugged or reset its USB)",
                self.path
            )
        }
    }
}
