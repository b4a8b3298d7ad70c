//! The `qemu` target: the controller firmware (`firmware/qemu-an505`) in
//! `qemu-system-arm -M mps2-an505` (Cortex-M33), one QEMU per scenario. Its UART0 is a QEMU
//! chardev on a Unix socket in a private temporary directory (no port to allocate, no Nagle
//! delay), served with `server=on,wait=on` so that the CPU starts once the plant has connected.
//! The firmware's defmt log (semihosting stdout) goes to a file. QEMU is killed when the link
//! is dropped — at the end of the scenario, on an error or while a panic unwinds — and, through
//! `PR_SET_PDEATHSIG`, when stewart-run itself dies.

use super::link::{ByteStream, PlantSession};
use super::LinkError;
use std::fs::File;
use std::io::{self, Read, Write};
use std::os::unix::net::UnixStream;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

/// The QEMU binary (looked up on PATH).
pub const QEMU_PROGRAM: &str = "qemu-system-arm";
/// Where `ci/build-firmware.sh` leaves the QEMU firmware, relative to the repository root.
pub const DEFAULT_FIRMWARE: &str =
    "firmware/qemu-an505/target/thumbv8m.main-none-eabihf/release/stewart-fw-qemu-an505";
/// How long QEMU may take to open its socket.
const STARTUP_TIMEOUT: Duration = Duration::from_secs(10);

/// The plant session over a QEMU socket.
pub type QemuLink = PlantSession<QemuStream>;

/// Finds `program` in the directories of `PATH`.
fn find_on_path(program: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(program))
        .find(|candidate| candidate.is_file())
}

/// The firmware to boot: `firmware` if given, else [`DEFAULT_FIRMWARE`] under the current
/// directory or under the repository stewart-run was built from. Also checks that QEMU is
/// installed. Errors say what to run.
pub fn check_available(firmware: Option<&Path>) -> Result<PathBuf, LinkError> {
    if find_on_path(QEMU_PROGRAM).is_none() {
        return Err(LinkError::Unavailable(format!(
            "`{QEMU_PROGRAM}` is not on PATH: install QEMU's Arm system emulator \
             (Debian: `apt-get install qemu-system-arm`, or `bash ci/install-system-packages.sh`)"
        )));
    }
    let elf = match firmware {
        Some(elf) if elf.is_file() => Ok(elf.to_path_buf()),
        Some(elf) => Err(LinkError::Unavailable(format!(
            "{}: firmware ELF not found (given with --firmware); build it with \
             `bash ci/build-firmware.sh qemu-an505`",
            elf.display()
        ))),
        None => {
            let in_checkout = Path::new(env!("CARGO_MANIFEST_DIR"))
                .ancestors()
                .nth(2)
                .map(|root| root.join(DEFAULT_FIRMWARE));
            std::iter::once(PathBuf::from(DEFAULT_FIRMWARE))
                .chain(in_checkout)
                .find(|candidate| candidate.is_file())
                .ok_or_else(|| {
                    LinkError::Unavailable(format!(
                        "{DEFAULT_FIRMWARE}: the QEMU firmware is not built: run \
                         `bash ci/build-firmware.sh qemu-an505` in the repository root, or give \
                         the ELF with --firmware <elf>"
                    ))
                })
        }
    }?;
    let mut magic = [0u8; 4];
    let is_elf = File::open(&elf)
        .and_then(|mut file| file.read_exact(&mut magic))
        .is_ok()
        && magic == *b"\x7fELF";
    if !is_elf {
        return Err(LinkError::Unavailable(format!(
            "{}: not an ELF file: give the firmware ELF that `bash ci/build-firmware.sh \
             qemu-an505` prints (not a .bin or .hex)",
            elf.display()
        )));
    }
    Ok(elf)
}

/// A running QEMU and the socket to its UART.
pub struct QemuStream {
    socket: UnixStream,
    child: Child,
    work_dir: PathBuf,
    firmware: PathBuf,
    log: PathBuf,
}

/// A fresh private directory for the socket and QEMU's stderr.
fn private_dir() -> io::Result<PathBuf> {
    static NEXT: AtomicU32 = AtomicU32::new(0);
    let dir = std::env::temp_dir().join(format!(
        "stewart-run-qemu-{}-{}",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir(&dir)?;
    Ok(dir)
}

/// Starts QEMU with `firmware`, its defmt log in `log`, and connects to its UART.
pub fn connect(firmware: &Path, log: &Path) -> Result<QemuLink, LinkError> {
    let work_dir = private_dir().map_err(|e| {
        LinkError::os(
            format!(
                "cannot create a directory for QEMU's socket in {}",
                std::env::temp_dir().display()
            ),
            e,
        )
    })?;
    let socket_path = work_dir.join("uart.sock");
    // A new file, never written through a link planted in the output directory.
    let _ = std::fs::remove_file(log);
    let stdout = File::options()
        .write(true)
        .create_new(true)
        .open(log)
        .map_err(|e| {
            LinkError::os(
                format!("{}: cannot create the firmware log", log.display()),
                e,
            )
        })?;
    let stderr = File::create(work_dir.join("qemu-stderr.txt"))
        .map_err(|e| LinkError::os("cannot create QEMU's stderr file".to_string(), e))?;
    let mut command = Command::new(QEMU_PROGRAM);
    command
        .args(["-machine", "mps2-an505", "-cpu", "cortex-m33"])
        .args(["-display", "none", "-monitor", "none"])
        .args(["-semihosting-config", "enable=on,target=native"])
        .arg("-chardev")
        .arg(format!(
            "socket,id=plant,path={},server=on,wait=on",
            socket_path.display()
        ))
        .args(["-serial", "chardev:plant"])
        .arg("-kernel")
        .arg(firmware)
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(stderr);
    // SAFETY: between fork and exec only async-signal-safe calls are allowed; prctl is one.
    // QEMU gets SIGKILL when the thread that started it ends (stewart-run killed by a signal,
    // or a worker thread gone), so no QEMU outlives its run.
    unsafe {
        command.pre_exec(|| {
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) != 0 {
                return Err(io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let child = command
        .spawn()
        .map_err(|e| LinkError::os(format!("cannot start {QEMU_PROGRAM}"), e))?;
    let mut process = Process {
        child: Some(child),
        work_dir: work_dir.clone(),
    };
    let started = Instant::now();
    let socket = loop {
        match UnixStream::connect(&socket_path) {
            Ok(socket) => break socket,
            Err(_) if started.elapsed() < STARTUP_TIMEOUT => {
                if let Some(status) = process.exited()? {
                    return Err(LinkError::Unavailable(format!(
                        "{QEMU_PROGRAM} exited with {status} before opening its UART socket: {}",
                        read_stderr(&work_dir)
                    )));
                }
                std::thread::sleep(Duration::from_millis(5));
            }
            Err(e) => {
                return Err(LinkError::os(
                    format!(
                        "{QEMU_PROGRAM} did not open its UART socket {} within {} s",
                        socket_path.display(),
                        STARTUP_TIMEOUT.as_secs()
                    ),
                    e,
                ))
            }
        }
    };
    let child = process.child.take().expect("the child is still owned here");
    Ok(PlantSession::new(QemuStream {
        socket,
        child,
        work_dir,
        firmware: firmware.to_path_buf(),
        log: log.to_path_buf(),
    }))
}

/// QEMU before the socket is connected: killed if anything fails on the way.
struct Process {
    child: Option<Child>,
    work_dir: PathBuf,
}

impl Process {
    fn exited(&mut self) -> Result<Option<std::process::ExitStatus>, LinkError> {
        match self.child.as_mut().map(Child::try_wait) {
            Some(Ok(status)) => Ok(status),
            Some(Err(e)) => Err(LinkError::os(format!("cannot query {QEMU_PROGRAM}"), e)),
            None => Ok(None),
        }
    }
}

impl Drop for Process {
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = child.kill();
            let _ = child.wait();
            let _ = std::fs::remove_dir_all(&self.work_dir);
        }
    }
}

fn read_stderr(work_dir: &Path) -> String {
    let text = std::fs::read_to_string(work_dir.join("qemu-stderr.txt")).unwrap_or_default();
    let text = text.trim();
    if text.is_empty() {
        "(nothing on its stderr)".to_string()
    } else {
        text.to_string()
    }
}

impl ByteStream for QemuStream {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.socket.write_all(bytes)?;
        self.socket.flush()
    }

    fn receive(&mut self, buffer: &mut [u8], timeout: Duration) -> io::Result<usize> {
        self.socket
            .set_read_timeout(Some(timeout.max(Duration::from_micros(1))))?;
        match self.socket.read(buffer) {
            Ok(0) => Err(io::Error::new(
                io::ErrorKind::UnexpectedEof,
                "QEMU closed the UART socket",
            )),
            Ok(n) => Ok(n),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                Ok(0)
            }
            Err(e) => Err(e),
        }
    }

    fn discard_input(&mut self) -> io::Result<()> {
        self.socket.set_nonblocking(true)?;
        let mut buffer = [0u8; 512];
        let drained = loop {
            match self.socket.read(&mut buffer) {
                Ok(0) => break Ok(()),
                Ok(_) => continue,
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => break Ok(()),
                Err(e) => break Err(e),
            }
        };
        self.socket.set_nonblocking(false)?;
        drained
    }

    /// How QEMU ended (a firmware panic or fault exits with status 1) and where its log is.
    fn failure_context(&mut self) -> String {
        let deadline = Instant::now() + Duration::from_millis(300);
        let status = loop {
            match self.child.try_wait() {
                Ok(Some(status)) => break Some(status),
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(10))
                }
                _ => break None,
            }
        };
        let state = match status {
            Some(status) => format!(
                "QEMU exited with {status} (a firmware panic or fault exits with status 1); its \
                 stderr: {}",
                read_stderr(&self.work_dir)
            ),
            None => "QEMU is still running".to_string(),
        };
        format!(
            "\n  {state}; firmware log: {} (decode it with `defmt-print -e {} < {}`)",
            self.log.display(),
            self.firmware.display(),
            self.log.display()
        )
    }
}

impl Drop for QemuStream {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.work_dir);
    }
}
