//! Output files replaced atomically: written to a temporary file in the same directory,
//! flushed to disk (`fsync`), then renamed over the old one. A reader sees the old file or the
//! new one, never a half-written one; a full disk or a kill leaves the old file as it was; a
//! symbolic link at the path is replaced, never written through.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Temporary files of this process get distinct names.
static NEXT_TEMPORARY: AtomicU64 = AtomicU64::new(0);

/// A temporary name in `path`'s directory, short and independent of `path`'s own name (so that
/// a file name near the 255-byte limit still has one).
fn temporary_path(path: &Path) -> PathBuf {
    let n = NEXT_TEMPORARY.fetch_add(1, Ordering::Relaxed);
    let name = format!(".stewart-run.{}.{n}.tmp", std::process::id());
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.join(name),
        _ => PathBuf::from(name),
    }
}

/// Replaces `path` with what `write` writes. On any error the temporary file is removed and
/// the file at `path` (if any) is left untouched.
pub fn write_with(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let temporary = temporary_path(path);
    // `create_new` never follows a link planted at the temporary name.
    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&temporary)?;
    let written = (|| {
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&temporary, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    written
}

/// Replaces `path` with a hard link to `source`, or a copy of it when the two are on different
/// file systems.
pub fn link_or_copy(source: &Path, path: &Path) -> std::io::Result<()> {
    let temporary = temporary_path(path);
    let placed = std::fs::hard_link(source, &temporary)
        .or_else(|_| {
            // `create_new` never follows a link planted at the temporary name.
            let mut to = OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&temporary)?;
            std::io::copy(&mut File::open(source)?, &mut to)?;
            to.sync_all()
        })
        .and_then(|()| std::fs::rename(&temporary, path));
    if placed.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    placed
}

/// Creates the directory `path` inside the output directory (and its parents); a link planted
/// at `path` is removed first, so that nothing is written through it.
pub fn create_dir(path: &Path) -> std::io::Result<()> {
    if std::fs::symlink_metadata(path).is_ok_and(|m| m.is_symlink()) {
        std::fs::remove_file(path)?;
    }
    std::fs::create_dir_all(path)
}

/// Replaces `path` with `bytes`.
pub fn write(path: &Path, bytes: impl AsRef<[u8]>) -> std::io::Result<()> {
    write_with(path, |out| out.write_all(bytes.as_ref()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("stewart-atomic-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_failed_write_keeps_the_old_file_and_leaves_no_temporary() {
        let dir = scratch("failed");
        let path = dir.join("summary.json");
        write(&path, "old").unwrap();
        let failed = write_with(&path, |out| {
            out.write_all(b"half of the new")?;
            Err(std::io::Error::other("disk full"))
        });
        assert!(failed.is_err());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_link_at_the_path_is_replaced_not_followed() {
        let dir = scratch("link");
        let outside = dir.join("outside.txt");
        std::fs::write(&outside, "precious").unwrap();
        let path = dir.join("junit.xml");
        std::os::unix::fs::symlink(&outside, &path).unwrap();
        write(&path, "new").unwrap();
        assert_eq!(std::fs::read_to_string(&outside).unwrap(), "precious");
        assert!(!std::fs::symlink_metadata(&path).unwrap().is_symlink());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
