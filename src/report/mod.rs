//! Writing results people look at: simple charts (SVG + PNG), written with the one atomic
//! writer of `mogt_mdp::io`.

mod font;
pub mod plot;

/// The one atomic, durable output writer (refuses symlinks and special files).
pub use mogt_mdp::io::write_atomic;

