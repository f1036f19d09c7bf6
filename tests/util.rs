//! Helpers shared by the integration tests.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// `../shared` beside the repository root, if present.
pub fn shared_dir() -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared");
    p.is_dir().then_some(p)
}

/// A file under `../shared/clouds`, or `None` (with a message on stderr) when absent.
pub fn shared_cloud(rel: &str) -> Option<PathBuf> {
    match shared_dir() {
        Some(d) => {
            let p = d.join("clouds").join(rel);
            if p.exists() {
                Some(p)
            } else {
                eprintln!("skipped: {} is missing", p.display());
                None
            }
        }
        None => {
            eprintln!("skipped: ../shared is absent (real-cloud tests need it)");
            None
        }
    }
}

/// Returns early from a test when a shared cloud is absent.
#[macro_export]
macro_rules! shared_or_skip {
    ($rel:expr) => {
        match $crate::util::shared_cloud($rel) {
            Some(p) => p,
            None => return,
        }
    };
}

/// A committed cloud in `clouds/`.
pub fn repo_cloud(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("clouds")
        .join(name)
}
