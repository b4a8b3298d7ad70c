//! The `serial` target: a board running the controller firmware (e.g. the FRDM-MCXN947 on its
//! MCU-Link virtual COM port) on a tty, 8N1 at `--baud`, no flow control. The port is opened
//! exclusively (TIOCEXCL and an exclusive `flock`, so a second stewart-run or a serial monitor
//! cannot interleave bytes), both buffers are flushed, and each scenario opens it afresh and
//! starts with Reset + Handshake (PROTOCOL.md §5.4), so a run cut off midway leaves nothing
//! behind for the next one.

use super::link::{ByteStream, PlantSession};
use super::LinkError;
use serialport::{ClearBuffer, DataBits, FlowControl, Parity, SerialPort, StopBits, TTYPort};
use std::io::{self, Read, Write};
use std::path::Path;
use std::time::Duration;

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
    LinkError(format!(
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
        LinkError(format!(
            "{}: cannot flush the serial port: {e}",
            path.display()
        ))
    })?;
    Ok(PlantSession::new(SerialStream { port, path: name }))
}

fn open_error(path: &Path, baud: u32, error: &serialport::Error) -> LinkError {
    let text = error.to_string();
    let busy = error.kind() == serialport::ErrorKind::NoDevice
        || text.contains("busy")
        || text.contains("lock");
    if !path.exists() {
        missing(path)
    } else if busy {
        LinkError(format!(
            "{}: the serial port is busy ({text}): another program has it open (a serial \
             monitor, probe-rs, another stewart-run); close it and run again",
            path.display()
        ))
    } else if error.kind() == serialport::ErrorKind::InvalidInput {
        LinkError(format!(
            "{}: cannot open at {baud} baud ({text}): check --baud and that the path is a tty",
            path.display()
        ))
    } else {
        LinkError(format!(
            "{}: cannot open the serial port ({text}): check its permissions (the `dialout` \
             group) and that it is a tty",
            path.display()
        ))
    }
}

impl ByteStream for SerialStream {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.port.write_all(bytes)?;
        self.port.flush()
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
