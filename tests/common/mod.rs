//! What the integration tests share: where the course corpus is.

use std::path::{Path, PathBuf};

/// The course corpus (`../shared/scenes` beside the repository, or `GLINT_SCENES`), when it is
/// there; tests that need it skip, saying so, when it is not (a user's clone).
pub fn corpus_root() -> Option<PathBuf> {
    let root = std::env::var_os("GLINT_SCENES")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenes"));
    root.is_dir().then_some(root)
}
