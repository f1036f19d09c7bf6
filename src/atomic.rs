//! Atomic output: write to a temporary file beside the target, then rename, so an
//! interrupted run never leaves a half-written file and a failed one leaves none.

use crate::{Error, Result};
use std::io::{BufWriter, Write};
use std::path::Path;

/// Writes `path` atomically: `fill` writes into a buffered temp file in the same
/// directory, which is flushed, synced and renamed over `path` only if `fill` succeeds.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
{
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path.file_name().ok_or_else(|| {
        Error::invalid("output path", format!("{} names no file", path.display()))
    })?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| -> std::io::Result<()> {
        let file = std::fs::File::create(&tmp)?;
        let mut w = BufWriter::with_capacity(1 << 20, file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}

/// A file written to its temporary name and not yet renamed into place.
#[derive(Debug)]
pub struct Staged {
    tmp: std::path::PathBuf,
    target: std::path::PathBuf,
}

impl Drop for Staged {
    fn drop(&mut self) {
        // Not committed: leave nothing behind.
        let _ = std::fs::remove_file(&self.tmp);
    }
}

/// Writes `path`'s content to a temporary file beside it (flushed and synced); the
/// file appears under its name only when [`commit`] renames it.
pub fn stage<F>(path: &Path, fill: F) -> Result<Staged>
where
    F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
{
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path.file_name().ok_or_else(|| {
        Error::invalid("output path", format!("{} names no file", path.display()))
    })?;
    let staged = Staged {
        tmp: dir.join(format!(
            ".{}.staged-{}",
            name.to_string_lossy(),
            std::process::id()
        )),
        target: path.to_path_buf(),
    };
    let result = (|| -> std::io::Result<()> {
        let file = std::fs::File::create(&staged.tmp)?;
        let mut w = BufWriter::with_capacity(1 << 20, file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()
    })();
    result.map_err(|e| Error::io(path, e))?;
    Ok(staged)
}

/// Renames every staged file into place, in order (put the file that marks a
/// complete output last). If a rename fails, the files already renamed are removed
/// and the rest are discarded, so the set appears whole or not at all.
pub fn commit(staged: Vec<Staged>) -> Result<()> {
    let mut done: Vec<std::path::PathBuf> = Vec::new();
    for s in &staged {
        if let Err(e) = std::fs::rename(&s.tmp, &s.target) {
            for p in &done {
                let _ = std::fs::remove_file(p);
            }
            return Err(Error::io(&s.target, e));
        }
        done.push(s.target.clone());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_fill_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.json");
        let r = write_atomic(&p, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("interrupted"))
        });
        assert!(r.is_err());
        assert!(!p.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn staged_files_appear_together_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.ply"), dir.path().join("b.json"));
        let sa = stage(&a, |w| w.write_all(b"a")).unwrap();
        let sb = stage(&b, |w| w.write_all(b"b")).unwrap();
        assert!(!a.exists() && !b.exists());
        commit(vec![sa, sb]).unwrap();
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "b");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
        // A failed stage drops the earlier one: nothing new appears.
        let c = dir.path().join("c.ply");
        let sc = stage(&c, |w| w.write_all(b"c")).unwrap();
        let bad = stage(&dir.path().join("d.json"), |_| {
            Err(std::io::Error::other("boom"))
        });
        assert!(bad.is_err());
        drop(sc);
        assert!(!c.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    #[test]
    fn success_replaces_old_content() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.txt");
        std::fs::write(&p, "old").unwrap();
        write_atomic(&p, |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
    }
}
