//! Helpers shared by the integration tests.
//!
//! Tests that read `../shared` skip (with a message) when a file is missing, unless
//! `PLACE_CLOUD_REQUIRE_SHARED=1` (set by `.ci/run`), which makes every such skip a
//! panic naming the missing path. `PLACE_CLOUD_SHARED_DIR` points the tests at another
//! folder than `../shared` (to check the skip logic against an empty one).

#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// Whether `PLACE_CLOUD_REQUIRE_SHARED=1` forbids skipping on a missing ../shared file.
pub fn shared_required() -> bool {
    std::env::var("PLACE_CLOUD_REQUIRE_SHARED").as_deref() == Ok("1")
}

/// Skips (a message on stderr, `None`) or, with `PLACE_CLOUD_REQUIRE_SHARED=1`, panics
/// naming `what`.
fn skip_or_fail<T>(what: &str) -> Option<T> {
    if shared_required() {
        panic!("{what}; PLACE_CLOUD_REQUIRE_SHARED=1 forbids skipping");
    }
    eprintln!("skipped: {what}");
    None
}

/// The shared folder: `PLACE_CLOUD_SHARED_DIR` if set, else `../shared` beside the
/// repository root.
fn shared_root() -> PathBuf {
    match std::env::var_os("PLACE_CLOUD_SHARED_DIR") {
        Some(d) => PathBuf::from(d),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared"),
    }
}

/// The shared folder, if present (a skip or, when required, a panic if not).
pub fn shared_dir() -> Option<PathBuf> {
    let p = shared_root();
    if p.is_dir() {
        Some(p)
    } else {
        skip_or_fail(&format!(
            "{} is absent (real-cloud tests need it)",
            p.display()
        ))
    }
}

/// A file under the shared folder (`rel` from its root, e.g. `data/mocap/x.bvh`), or
/// `None` (a skip, or when required a panic naming the path) when absent.
pub fn shared_file(rel: &str) -> Option<PathBuf> {
    let p = shared_dir()?.join(rel);
    if p.exists() {
        Some(p)
    } else {
        skip_or_fail(&format!("{} is missing", p.display()))
    }
}

/// A file under `../shared/clouds`, or `None` (a skip, or when required a panic naming
/// the path) when absent.
pub fn shared_cloud(rel: &str) -> Option<PathBuf> {
    shared_file(&format!("clouds/{rel}"))
}

/// Returns early from a test when a shared cloud is absent (panics instead with
/// `PLACE_CLOUD_REQUIRE_SHARED=1`). In a loop over files, use
/// `let Some(p) = shared_cloud(..) else { continue }` so every file is still tried.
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
