//! One process at a time per output directory: an exclusive `flock` on `<out>/.lock`, held
//! until the process ends (the kernel releases it however the process ends, `kill -9`
//! included). A second `stewart-run` on the same `--out` does not wait: it fails at once, naming
//! the holder's PID (written into the lock file), so that two batches never mix their files.

use std::fs::File;
use std::io::{Read, Seek, SeekFrom, Write};
use std::os::fd::AsRawFd;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};

/// Name of the lock file in the output directory.
pub const LOCK_FILE: &str = ".lock";

/// The held lock; dropping it (or ending the process) releases it.
#[derive(Debug)]
pub struct OutLock {
    _file: File,
}

/// The output directory could not be locked: held by another process, or the lock file could
/// not be used.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    #[error("{}: error: the output directory is in use by {holder}\n  help: wait for it to end, or give this batch another --out", out.display())]
    InUse { out: PathBuf, holder: String },
    /// The lock file at `path` could not be replaced, opened, locked or written (`what`).
    #[error("{}: error: {what}: {source}", path.display())]
    File {
        path: PathBuf,
        what: &'static str,
        source: std::io::Error,
    },
}

/// Takes the lock on the output directory `out` (which exists), or says who holds it.
pub fn lock(out: &Path) -> Result<OutLock, LockError> {
    let file_error = |path: &Path, what| {
        let path = path.to_path_buf();
        move |source| LockError::File { path, what, source }
    };
    let path = out.join(LOCK_FILE);
    // A link planted at `.lock` is replaced (the open below refuses one planted after this).
    if std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_symlink()) {
        std::fs::remove_file(&path).map_err(file_error(&path, "cannot replace the link"))?;
    }
    let mut file = File::options()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        // Never through a link planted at `.lock`.
        .custom_flags(libc::O_NOFOLLOW)
        .open(&path)
        .map_err(file_error(&path, "cannot open the lock file"))?;
    // SAFETY: flock on a descriptor this function owns; no memory is passed.
    let locked = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    if locked != 0 {
        let error = std::io::Error::last_os_error();
        if error.raw_os_error() != Some(libc::EWOULDBLOCK) {
            return Err(file_error(&path, "cannot lock")(error));
        }
        let mut holder = String::new();
        // A PID is a few digits; nothing more is read from a planted file.
        let _ = (&mut file).take(32).read_to_string(&mut holder);
        let holder = match holder.trim() {
            "" => "another process".to_string(),
            pid => format!("another stewart-run (PID {pid})"),
        };
        return Err(LockError::InUse {
            out: out.to_path_buf(),
            holder,
        });
    }
    let written = file
        .set_len(0)
        .and_then(|()| file.seek(SeekFrom::Start(0)))
        .and_then(|_| writeln!(file, "{}", std::process::id()));
    written.map_err(file_error(&path, "cannot write"))?;
    Ok(OutLock { _file: file })
}
