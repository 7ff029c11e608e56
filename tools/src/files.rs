//! Text files on disk for the command line: read through [`pnvs_formats`] with the size limits
//! checked before reading, written with the path in every error.

use std::path::Path;

use anyhow::{Context, Result};
use pnvs_core::{DVec3, Equirect, LimitExceeded, Limits};
use pnvs_formats::dataset::{self, SplitEntry};
use pnvs_formats::layout::{self, LayoutFile};

/// The bytes of a text file, refused before reading when the file is larger than
/// `limits.text_bytes`.
///
/// # Errors
/// When the file cannot be read or is over the limit.
pub fn read_text(path: &Path, limits: &Limits) -> Result<Vec<u8>> {
    check_size(path, |bytes| limits.check_text(bytes))?;
    std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))
}

/// Checks a file's size (from its metadata, before reading) with one of the [`Limits`] checks.
///
/// # Errors
/// When the file cannot be opened or is over the limit; the message names the file.
pub fn check_size(path: &Path, check: impl Fn(u64) -> Result<(), LimitExceeded>) -> Result<()> {
    let bytes = std::fs::metadata(path)
        .with_context(|| format!("cannot open {}", path.display()))?
        .len();
    check(bytes).with_context(|| format!("{}", path.display()))
}

/// Reads a layout file (`layout.txt` or HorizonNet JSON) for a panorama on `grid`.
///
/// # Errors
/// When the file cannot be read or parsed; the message names the file.
pub fn read_layout(path: &Path, grid: Equirect) -> Result<LayoutFile> {
    let limits = Limits::DEFAULT;
    layout::parse(&read_text(path, &limits)?, grid, &limits)
        .with_context(|| format!("layout {}", path.display()))
}

/// Reads a PNVS camera file as metres.
///
/// # Errors
/// When the file cannot be read or is not `x y z`.
pub fn read_camera(path: &Path) -> Result<DVec3> {
    let limits = Limits::DEFAULT;
    dataset::read_camera(&read_text(path, &limits)?, &limits)
        .with_context(|| format!("{}", path.display()))
}

/// Reads the split file `DIR/{split}.txt`.
///
/// # Errors
/// When the file cannot be read or a line is not `scene room index`.
pub fn read_split(dir: &Path, split: &str) -> Result<Vec<SplitEntry>> {
    let path = dir.join(format!("{split}.txt"));
    let limits = Limits {
        // A split lists every pair of a set: 100 k pairs are ~2 MB.
        text_bytes: 64 << 20,
        ..Limits::DEFAULT
    };
    dataset::parse_split(&read_text(&path, &limits)?, &limits)
        .with_context(|| format!("{}", path.display()))
}

/// Writes `text` to `path`, creating its folder.
///
/// # Errors
/// When the file cannot be written.
pub fn save_text(path: &Path, text: &str) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

/// The path beside `out` named after its stem: `dir/view.png`, `"mask"` → `dir/view_mask.png`.
///
/// # Examples
/// ```
/// use std::path::Path;
/// let mask = pnvs_tools::files::sibling(Path::new("out/view.png"), "mask");
/// assert_eq!(mask, Path::new("out/view_mask.png"));
/// ```
#[must_use]
pub fn sibling(out: &Path, suffix: &str) -> std::path::PathBuf {
    let stem = out
        .file_stem()
        .map_or_else(|| "out".into(), |s| s.to_string_lossy().into_owned());
    out.with_file_name(format!("{stem}_{suffix}.png"))
}
