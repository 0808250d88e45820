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
