//! Inputs and outputs of the commands, checked before any work runs (docs/reliability.md):
//! config files are read bounded and parsed with field paths, and every output path is checked
//! writable (and not a symlink or special file) before the first trial, so a bad `--out` or
//! `--render` fails at once instead of after the work.

use std::path::Path;

use crate::error::{Error, Result};
use mogt_mdp::io::{MAX_INPUT_BYTES, check_output, check_output_dir, read_input};
use serde::de::DeserializeOwned;

/// Reads a JSON config file of type `T`; errors name the file and the field path.
///
/// # Errors
/// An unreadable, too large or invalid file.
pub fn read_json_config<T: DeserializeOwned>(path: &Path, what: &str) -> Result<T> {
    let text = read_input(path, what, MAX_INPUT_BYTES)?;
    mogt_mdp::json::from_json(&text, what).map_err(|source| Error::Parse {
        path: path.display().to_string(),
        source,
    })
}

/// Checks a `--render` path: a `.png` name (the only format written) that can be written.
///
/// # Errors
/// Another extension, or an unwritable path.
pub fn check_png_output(path: &Path) -> Result<()> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    if !ext.eq_ignore_ascii_case("png") {
        return Err(Error::Invalid {
            field: "--render".into(),
            reason: format!(
                "{}: only PNG images are written; give a file name ending in .png",
                path.display()
            ),
        });
    }
    Ok(check_output(path)?)
}

/// The files `mogt select --out FILE` writes beside `FILE`.
pub const SELECT_SIBLINGS: [&str; 3] = ["selection.json", "model.json", "table1.md"];

/// Checks every output of `mogt select --out FILE`: FILE, its siblings and `plots/`.
///
/// # Errors
/// The first unwritable or special path.
pub fn check_select_outputs(out: &Path) -> Result<()> {
    check_output(out)?;
    let dir = out
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    for name in SELECT_SIBLINGS {
        check_output(&dir.join(name))?;
    }
    Ok(check_output_dir(&dir.join("plots"))?)
}

/// Checks every output of `mogt run --out DIR`.
///
/// # Errors
/// The first unwritable or special path.
pub fn check_run_outputs(dir: &Path) -> Result<()> {
    check_output_dir(dir)?;
    for name in crate::pipeline::RUN_ARTIFACTS {
        check_output(&dir.join(name))?;
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn render_paths_must_be_png() {
        let dir = tempfile::tempdir().unwrap();
        let err = check_png_output(&dir.path().join("x.jpg"))
            .unwrap_err()
            .to_string();
        assert!(err.contains(".png"), "{err}");
        assert!(check_png_output(&dir.path().join("x.PNG")).is_ok());
    }

    #[test]
    fn config_errors_name_the_field_path() {
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct C {
            a: u32,
        }
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.json");
        std::fs::write(&p, r#"{"a": "x"}"#).unwrap();
        let err = format!("{:#}", read_json_config::<C>(&p, "config").unwrap_err());
        assert!(err.contains("`a`") && err.contains("c.json"), "{err}");
    }
}
