//! Writing files people and programs read back, through the one atomic, durable writer of
//! `mogt_mdp::io` (temp file + fsync + rename; symlinks and special files are refused).

use crate::error::Result;
use std::path::Path;

/// Writes `bytes` to `path` with [`mogt_mdp::io::write_atomic`].
///
/// # Errors
/// The writer's error, naming the path.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    Ok(mogt_mdp::io::write_atomic(path, bytes)?)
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
}
