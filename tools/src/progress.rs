//! Progress bars on stderr, drawn by indicatif: on a terminal a bar with the rate and the time
//! left, in a log (stderr not a terminal) nothing, so logs hold only the summary lines.

use indicatif::{ProgressBar, ProgressStyle};

/// A bar over `total` items named `unit` (`"scenes"`, `"targets"`), labelled `prefix`.
#[must_use]
pub fn bar(total: usize, unit: &str, prefix: impl Into<String>) -> ProgressBar {
    let bar = ProgressBar::new(total as u64).with_prefix(prefix.into());
    let template =
        format!("{{prefix}} [{{bar:30}}] {{pos}}/{{len}} {unit}, {{per_sec}}, ETA {{eta}} {{msg}}");
    if let Ok(style) = ProgressStyle::with_template(&template) {
        bar.set_style(style.progress_chars("#>-"));
    }
    bar
}
