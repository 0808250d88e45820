//! Writing results people look at: simple charts (SVG + PNG), written with the one atomic
//! writer of `mogt_mdp::io`.

mod font;
pub mod plot;

/// Writes an output file with the one atomic, durable writer, [`mogt_mdp::io::write_atomic`]
/// (refuses symlinks and special files).
///
/// # Errors
/// The writer's error, naming the path.
pub fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> anyhow::Result<()> {
    Ok(mogt_mdp::io::write_atomic(path, bytes)?)
}
