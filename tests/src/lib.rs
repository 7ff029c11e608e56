//! Workspace-level integration tests live in `tests/tests/`; this library holds what several of
//! them share.

use std::path::PathBuf;

/// A file of `tests/fixtures/` (the real bedroom, the page's example rooms).
#[must_use]
pub fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name)
}

/// Whether golden files are to be rewritten (`PNVS_BLESS=1`).
///
/// # Panics
/// When `PNVS_BLESS` and `CI` are both set: a CI run compares against the committed files and
/// never rewrites them, so a stray variable cannot turn every golden test into a pass.
#[must_use]
pub fn bless() -> bool {
    let bless = std::env::var_os("PNVS_BLESS").is_some();
    assert!(
        !(bless && std::env::var_os("CI").is_some()),
        "PNVS_BLESS is set in a CI run (CI is set): golden files are blessed only on purpose, locally"
    );
    bless
}
