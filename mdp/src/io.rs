//! Files in and out, in one place for every crate (docs/reliability.md):
//!
//! - [`write_atomic`]: every output artifact goes through a temp file in the target's
//!   directory, is fsynced, renamed over the target, and the directory is fsynced, so a reader
//!   (or a power loss) sees the old file or the new one, never a mix. Symlinks and non-regular
//!   targets (devices, FIFOs, directories) are refused, not replaced: `--out /dev/null` fails
//!   instead of turning `/dev/null` into a regular file.
//! - [`check_output`]: the same refusals plus a writability probe, for validating an output
//!   path before any work runs.
//! - [`read_input`]: input files bounded in size before they are read, with a clear message for
//!   a UTF-8 byte-order mark (which is skipped) and for text that is not UTF-8.
//! - [`DirLock`]: one writer per output directory (sweep, run).

use std::fs::{File, OpenOptions};
use std::io::{Read as _, Seek as _, Write as _};
use std::path::{Path, PathBuf};

use crate::error::{MdpError, Result};

/// Largest input file [`read_input`] accepts by default, bytes (model, policy and config files).
pub const MAX_INPUT_BYTES: u64 = 256 * 1024 * 1024;

/// Name of the lock file [`DirLock`] keeps in a directory.
pub const LOCK_FILE: &str = ".mogt.lock";

fn io_err(path: &Path, e: &std::io::Error) -> MdpError {
    MdpError::Io {
        path: path.display().to_string(),
        message: plain(e),
    }
}

/// The OS message without a duplicated cause (`std::io::Error`'s `Display` is already complete).
fn plain(e: &std::io::Error) -> String {
    e.to_string()
}

fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Fails unless `path` is absent or a regular file (not a symlink, device, FIFO, directory).
fn refuse_special(path: &Path) -> Result<()> {
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(io_err(path, &e)),
        Ok(m) if m.file_type().is_symlink() => Err(MdpError::Io {
            path: path.display().to_string(),
            message: "is a symbolic link; refusing to replace it (give the link's target instead)"
                .into(),
        }),
        Ok(m) if m.is_dir() => Err(MdpError::Io {
            path: path.display().to_string(),
            message: "is a directory, not a file".into(),
        }),
        Ok(m) if !m.is_file() => Err(MdpError::Io {
            path: path.display().to_string(),
            message: "is not a regular file (a device, FIFO or socket); refusing to replace it"
                .into(),
        }),
        Ok(_) => Ok(()),
    }
}

/// Checks, before any work, that [`write_atomic`] could write `path`: the target is absent or a
/// regular file, and its directory exists (or can be created) and takes a new file.
///
/// # Errors
/// [`MdpError::Io`] naming the path and the reason.
pub fn check_output(path: &Path) -> Result<()> {
    if path.file_name().is_none() {
        return Err(MdpError::Io {
            path: path.display().to_string(),
            message: "has no file name".into(),
        });
    }
    refuse_special(path)?;
    let dir = parent_of(path);
    std::fs::create_dir_all(dir).map_err(|e| io_err(dir, &e))?;
    tempfile::Builder::new()
        .prefix(".mogt-probe.")
        .tempfile_in(dir)
        .map(drop)
        .map_err(|e| io_err(dir, &e))
}

/// Checks that `dir` is a directory (or can be created as one) that takes new files.
///
/// # Errors
/// [`MdpError::Io`] naming the directory.
pub fn check_output_dir(dir: &Path) -> Result<()> {
    if std::fs::symlink_metadata(dir).is_ok_and(|m| !m.is_dir() && !m.file_type().is_symlink()) {
        return Err(MdpError::Io {
            path: dir.display().to_string(),
            message: "exists and is not a directory".into(),
        });
    }
    check_output(&dir.join(".mogt-probe"))
}

/// Fsyncs directory `dir`, so a rename or a new file in it survives a power loss.
///
/// # Errors
/// [`MdpError::Io`].
pub fn sync_dir(dir: &Path) -> Result<()> {
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(|e| io_err(dir, &e))
}

/// Writes `bytes` to `path` atomically and durably (see the module docs). Parent directories
/// are created. An existing symlink or non-regular file at `path` is refused and left as it is.
///
/// # Errors
/// [`MdpError::Io`] naming the path.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path.file_name().ok_or_else(|| MdpError::Io {
        path: path.display().to_string(),
        message: "has no file name".into(),
    })?;
    refuse_special(path)?;
    let dir = parent_of(path);
    std::fs::create_dir_all(dir).map_err(|e| io_err(dir, &e))?;
    let prefix = format!(".{}.", name.to_string_lossy());
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix);
    builder.suffix(".tmp");
    // Outputs are ordinary files people read: 0666 less the umask, as `fs::write` gives, not
    // tempfile's private 0600.
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    let mut tmp = builder.tempfile_in(dir).map_err(|e| io_err(dir, &e))?;
    tmp.write_all(bytes)
        .and_then(|()| tmp.as_file().sync_all())
        .map_err(|e| io_err(tmp.path(), &e))?;
    tmp.persist(path).map_err(|e| io_err(path, &e.error))?;
    sync_dir(dir)
}

/// Reads an input file of at most `max_bytes` bytes as UTF-8 text; `what` names it in errors
/// (e.g. "model"). A leading UTF-8 byte-order mark is skipped.
///
/// # Errors
/// [`MdpError::Io`] for a missing, unreadable, too large or non-UTF-8 file.
pub fn read_input(path: &Path, what: &str, max_bytes: u64) -> Result<String> {
    let e = |message: String| MdpError::Io {
        path: path.display().to_string(),
        message,
    };
    let file = File::open(path).map_err(|x| e(format!("reading {what}: {}", plain(&x))))?;
    let mut bytes = Vec::new();
    file.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|x| e(format!("reading {what}: {}", plain(&x))))?;
    if bytes.len() as u64 > max_bytes {
        return Err(e(format!(
            "{what} file is larger than the limit of {max_bytes} bytes"
        )));
    }
    let body = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(&bytes);
    if body.starts_with(b"\xFE\xFF") || body.starts_with(b"\xFF\xFE") {
        return Err(e(format!(
            "{what} file is UTF-16 (byte-order mark); save it as UTF-8"
        )));
    }
    String::from_utf8(body.to_vec()).map_err(|x| {
        e(format!(
            "{what} file is not UTF-8 text (invalid byte at offset {})",
            x.utf8_error().valid_up_to()
        ))
    })
}

/// An exclusive advisory lock on an output directory, held until dropped; one writer per
/// directory. The lock is the OS's (`flock`), so it goes away with a process that dies, and a
/// stale lock file of a dead process is simply locked again. The file holds the holder's pid,
/// which the error names when the lock is taken.
#[derive(Debug)]
pub struct DirLock {
    _file: File,
    path: PathBuf,
}

impl DirLock {
    /// Locks `dir` (created if missing) without waiting.
    ///
    /// # Errors
    /// [`MdpError::Locked`] naming the holder's pid when another process holds it;
    /// [`MdpError::Io`] when the lock file cannot be opened.
    pub fn acquire(dir: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|e| io_err(dir, &e))?;
        let path = dir.join(LOCK_FILE);
        refuse_special(&path)?;
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|e| io_err(&path, &e))?;
        // std's `try_lock` (flock) is stable since 1.89, above the declared MSRV of 1.85 but
        // below the toolchain every machine builds with (1.95); it saves an unsafe-free crate.
        #[allow(clippy::incompatible_msrv)]
        let locked = file.try_lock();
        match locked {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                let holder = holder.trim();
                return Err(MdpError::Locked {
                    path: dir.display().to_string(),
                    holder: if holder.is_empty() {
                        "another process".into()
                    } else {
                        format!("process {holder}")
                    },
                });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io_err(&path, &e)),
        }
        file.set_len(0)
            .and_then(|()| file.rewind())
            .and_then(|()| writeln!(file, "{}", std::process::id()))
            .and_then(|()| file.sync_all())
            .map_err(|e| io_err(&path, &e))?;
        Ok(Self { _file: file, path })
    }

    /// The lock file.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("sub/x.json");
        write_atomic(&p, b"1").unwrap();
        write_atomic(&p, b"22").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"22");
        let names: Vec<_> = std::fs::read_dir(p.parent().unwrap()).unwrap().collect();
        assert_eq!(names.len(), 1);
    }

    #[cfg(unix)]
    #[test]
    fn symlinks_and_directories_are_refused_and_left_alone() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("target");
        std::fs::write(&target, b"keep").unwrap();
        let link = dir.path().join("link");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        let err = write_atomic(&link, b"x").unwrap_err().to_string();
        assert!(err.contains("symbolic link"), "{err}");
        assert!(check_output(&link).is_err());
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read(&target).unwrap(), b"keep");
        assert!(write_atomic(dir.path(), b"x").is_err());
        assert!(check_output(&dir.path().join("new.json")).is_ok());
    }

    #[test]
    fn outputs_are_readable_by_others_like_fs_write() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a"), dir.path().join("b"));
        std::fs::write(&a, b"x").unwrap();
        write_atomic(&b, b"x").unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions();
        assert_eq!(mode(&a), mode(&b));
    }

    #[test]
    fn read_input_bounds_skips_a_bom_and_names_bad_encodings() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.json");
        std::fs::write(&p, b"\xEF\xBB\xBF{}").unwrap();
        assert_eq!(read_input(&p, "model", 100).unwrap(), "{}");
        let err = read_input(&p, "model", 3).unwrap_err().to_string();
        assert!(err.contains("limit of 3 bytes"), "{err}");
        std::fs::write(&p, b"\xFF\xFE{\0}\0").unwrap();
        assert!(
            read_input(&p, "model", 100)
                .unwrap_err()
                .to_string()
                .contains("UTF-16")
        );
        std::fs::write(&p, b"{\xC3}").unwrap();
        let err = read_input(&p, "model", 100).unwrap_err().to_string();
        assert!(
            err.contains("not UTF-8") && err.contains("offset 1"),
            "{err}"
        );
    }

    #[test]
    fn a_second_lock_names_the_holder_and_a_released_one_is_taken_again() {
        let dir = tempfile::tempdir().unwrap();
        let first = DirLock::acquire(dir.path()).unwrap();
        let err = DirLock::acquire(dir.path()).unwrap_err().to_string();
        assert!(err.contains(&std::process::id().to_string()), "{err}");
        drop(first);
        // The file stays behind, as after a killed process: it is locked again.
        assert!(dir.path().join(LOCK_FILE).exists());
        let again = DirLock::acquire(dir.path()).unwrap();
        assert_eq!(again.path(), dir.path().join(LOCK_FILE));
    }
}
