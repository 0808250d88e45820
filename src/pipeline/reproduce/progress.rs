//! Progress bars of the reproduce stages (hidden when stderr is not a terminal, as in tests).

use indicatif::{ProgressBar, ProgressStyle};

/// A bar labelled `label` counting `unit`s (length `len`, settable later).
#[must_use]
pub fn bar(label: &str, len: u64, unit: &str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    let template =
        format!("[{{elapsed_precise}}] {label:<22} {{wide_bar}} {{pos}}/{{len}} {unit} {{msg}}");
    if let Ok(style) = ProgressStyle::with_template(&template) {
        pb.set_style(style);
    }
    pb
}
