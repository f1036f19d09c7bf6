//! Atomic output. A file is written to a temporary name beside its target, then
//! renamed ([`write_atomic`], [`stage`] + [`commit`]); an output folder is written
//! whole under a staging name beside it, then swapped in ([`StagedDir`]). An
//! interrupted run never leaves a half-written file or a mixed folder, a failed one
//! leaves the previous output as it was, and the leftovers of killed runs
//! (`.NAME.staged-PID-…`, `.NAME.tmp-PID-…`) are removed by the next run that
//! writes beside them ([`remove_leftovers`]).

use crate::{Error, Result};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Tags in temporary names: `.NAME.<tag>PID-HOST-SEQ`.
const TAGS: [&str; 2] = [".staged-", ".tmp-"];

/// A hash of this machine's name (FNV-1a, 32 bits), so that a run never removes a
/// leftover another machine is still writing on a shared file system.
fn host_tag() -> u32 {
    static TAG: std::sync::OnceLock<u32> = std::sync::OnceLock::new();
    *TAG.get_or_init(|| {
        let name = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .or_else(|_| std::fs::read_to_string("/etc/hostname"))
            .unwrap_or_default();
        let mut h: u32 = 0x811c_9dc5;
        for b in name.trim().bytes() {
            h = (h ^ b as u32).wrapping_mul(0x0100_0193);
        }
        h
    })
}

/// A fresh temporary name for `name`: `.NAME<tag>PID-HOST-SEQ`, unique within this
/// process (SEQ counts up) and across processes and machines (PID, HOST).
fn temp_name(name: &str, tag: &str) -> String {
    static SEQ: AtomicU64 = AtomicU64::new(0);
    let seq = SEQ.fetch_add(1, Ordering::Relaxed);
    format!(
        ".{name}{tag}{}-{:08x}-{seq}",
        std::process::id(),
        host_tag()
    )
}

/// Whether the hidden entry `name` is one of our temporary names, and if so its
/// writer's PID and host tag (`None` for names from before the host tag).
fn parse_temp_name(name: &str) -> Option<(u32, Option<u32>)> {
    if !name.starts_with('.') {
        return None;
    }
    let rest = TAGS
        .iter()
        .find_map(|t| name.rfind(t).map(|i| &name[i + t.len()..]))?;
    let mut parts = rest.split('-');
    let pid: u32 = parts.next()?.parse().ok()?;
    let host = match parts.next() {
        Some(h) => Some(u32::from_str_radix(h, 16).ok()?),
        None => None,
    };
    Some((pid, host))
}

/// Whether process `pid` runs on this machine; `true` when that cannot be known
/// (no `/proc`), so nothing is removed then.
fn process_alive(pid: u32) -> bool {
    let proc = Path::new("/proc");
    !proc.join("self").exists() || proc.join(pid.to_string()).exists()
}

/// Whether `name` (an entry of some folder) is a temporary file or folder of ours.
pub fn is_temp_name(name: &str) -> bool {
    parse_temp_name(name).is_some()
}

/// Removes from `dir` the temporary files and folders left by killed runs: ours
/// (`.NAME.staged-PID-…`, `.NAME.tmp-PID-…`) whose process, on this machine, is no
/// longer alive. Never touches this process's own, another machine's, or a live
/// process's. Returns how many were removed; errors are ignored (best effort).
pub fn remove_leftovers(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let me = std::process::id();
    let mut removed = 0;
    for e in entries.flatten() {
        let name = e.file_name();
        let Some((pid, host)) = parse_temp_name(&name.to_string_lossy()) else {
            continue;
        };
        if pid == me || host.is_some_and(|h| h != host_tag()) || process_alive(pid) {
            continue;
        }
        let p = e.path();
        let gone = match e.file_type() {
            Ok(t) if t.is_dir() => std::fs::remove_dir_all(&p),
            _ => std::fs::remove_file(&p),
        };
        if gone.is_ok() {
            removed += 1;
        }
    }
    removed
}

/// The folder a path's file goes in (`.` for a bare name).
fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Creates `path` with `fill`'s bytes (buffered, flushed and synced).
fn write_synced<F>(path: &Path, fill: F) -> std::io::Result<()>
where
    F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
{
    let file = std::fs::File::create(path)?;
    let mut w = BufWriter::with_capacity(1 << 20, file);
    fill(&mut w)?;
    let file = w.into_inner().map_err(|e| e.into_error())?;
    file.sync_all()
}

/// Writes `path` atomically: `fill` writes into a buffered temp file in the same
/// directory, which is flushed, synced and renamed over `path` only if `fill` succeeds.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
{
    let dir = parent_of(path);
    let name = path.file_name().ok_or_else(|| {
        Error::invalid("output path", format!("{} names no file", path.display()))
    })?;
    remove_leftovers(dir);
    let tmp = dir.join(temp_name(&name.to_string_lossy(), ".tmp-"));
    let result = write_synced(&tmp, fill).and_then(|()| std::fs::rename(&tmp, path));
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}

/// A file written to its temporary name and not yet renamed into place.
#[derive(Debug)]
pub struct Staged {
    tmp: PathBuf,
    target: PathBuf,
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
    let dir = parent_of(path);
    let name = path.file_name().ok_or_else(|| {
        Error::invalid("output path", format!("{} names no file", path.display()))
    })?;
    remove_leftovers(dir);
    let staged = Staged {
        tmp: dir.join(temp_name(&name.to_string_lossy(), ".staged-")),
        target: path.to_path_buf(),
    };
    write_synced(&staged.tmp, fill).map_err(|e| Error::io(path, e))?;
    Ok(staged)
}

/// Renames every staged file into place, in order (put the file that marks a
/// complete output last). If a rename fails, the files already renamed are removed
/// and the rest are discarded, so the set appears whole or not at all.
pub fn commit(staged: Vec<Staged>) -> Result<()> {
    let mut done: Vec<PathBuf> = Vec::new();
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

/// What an output folder may hold, so that [`StagedDir`] replaces only a folder of
/// its own kind and refuses one with anything else in it.
#[derive(Debug, Clone, Copy)]
pub struct FolderKind {
    /// What writes it, for messages (`the main job's output`).
    pub what: &'static str,
    /// The file that marks a complete folder of this kind (written last):
    /// a folder holding it is ours, whatever else it holds besides plain files.
    pub marker: &'static str,
    /// File names a folder of this kind holds (`*` matches any text), for a folder
    /// without its marker (an interrupted run of an earlier version).
    pub files: &'static [&'static str],
}

/// Whether `name` matches `pattern` with at most one `*`.
fn glob_match(pattern: &str, name: &str) -> bool {
    match pattern.split_once('*') {
        Some((pre, post)) => {
            name.len() >= pre.len() + post.len() && name.starts_with(pre) && name.ends_with(post)
        }
        None => pattern == name,
    }
}

/// Checks that `target` may be replaced by a new folder of `kind`: it does not
/// exist, or it is a folder of plain files that holds `kind.marker` or only
/// `kind.files` (an empty folder included); temporary files of ours don't count.
pub fn check_replaceable(target: &Path, kind: &FolderKind) -> Result<()> {
    let Ok(meta) = std::fs::symlink_metadata(target) else {
        // Absent, or not reachable: writing it will say why.
        return Ok(());
    };
    let refuse = |why: String| {
        Err(Error::content(
            target,
            format!(
                "{why}; it is replaced as a whole by {}, so give a new or empty folder \
                 or one an earlier run wrote",
                kind.what
            ),
        ))
    };
    if !meta.is_dir() {
        return refuse("exists and is not a folder".into());
    }
    let mut has_marker = false;
    let mut foreign: Option<String> = None;
    let entries = std::fs::read_dir(target).map_err(|e| Error::io(target, e))?;
    for e in entries {
        let e = e.map_err(|e| Error::io(target, e))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if is_temp_name(&name) {
            continue;
        }
        let is_file = e.file_type().map(|t| t.is_file()).unwrap_or(false);
        if !is_file {
            return refuse(format!("holds {name}, which is not a plain file"));
        }
        if name == kind.marker {
            has_marker = true;
        } else if foreign.is_none() && !kind.files.iter().any(|p| glob_match(p, &name)) {
            foreign = Some(name);
        }
    }
    match foreign {
        Some(name) if !has_marker => {
            refuse(format!("holds {name}, which is not part of {}", kind.what))
        }
        _ => Ok(()),
    }
}

/// An output folder being written: its files go into a staging folder beside the
/// target (`.DIR.staged-PID-HOST-SEQ`, on the same file system), which
/// [`StagedDir::commit`] swaps in for the target as a whole. Dropped uncommitted,
/// it removes the staging folder and any parent folders it created, so a failed
/// run leaves the previous output exactly as it was and nothing new behind.
#[derive(Debug)]
pub struct StagedDir {
    target: PathBuf,
    staging: PathBuf,
    kind: FolderKind,
    /// Parent folders created for the target, deepest first.
    created: Vec<PathBuf>,
    committed: bool,
}

impl StagedDir {
    /// Starts writing `target`, a folder of `kind`: checks that it may be replaced,
    /// creates its parent folders, removes the leftovers of killed runs beside it
    /// and creates the empty staging folder.
    pub fn create(target: &Path, kind: &FolderKind) -> Result<StagedDir> {
        check_replaceable(target, kind)?;
        let name = target
            .file_name()
            .ok_or_else(|| {
                Error::invalid(
                    "output folder",
                    format!("{} names no folder", target.display()),
                )
            })?
            .to_string_lossy()
            .into_owned();
        let parent = parent_of(target).to_path_buf();
        let mut created = Vec::new();
        let mut p = parent.as_path();
        while !p.as_os_str().is_empty() && !p.exists() {
            created.push(p.to_path_buf());
            match p.parent() {
                Some(q) => p = q,
                None => break,
            }
        }
        let dir = StagedDir {
            target: target.to_path_buf(),
            staging: parent.join(temp_name(&name, ".staged-")),
            kind: *kind,
            created,
            committed: false,
        };
        // Retried: a failed sibling (another batch scan) may remove a parent it
        // created between the two calls.
        let mut tries = 0;
        loop {
            std::fs::create_dir_all(&parent).map_err(|e| Error::io(&parent, e))?;
            match std::fs::create_dir(&dir.staging) {
                Ok(()) => break,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound && tries < 3 => tries += 1,
                Err(e) => return Err(Error::io(target, e)),
            }
        }
        remove_leftovers(&parent);
        Ok(dir)
    }

    /// The staging folder: write the output's files here.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Writes the file `name` in the staging folder (buffered, flushed, synced).
    pub fn write<F>(&self, name: &str, fill: F) -> Result<()>
    where
        F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
    {
        write_synced(&self.staging.join(name), fill)
            .map_err(|e| Error::io(self.target.join(name), e))
    }

    /// Swaps the staging folder in for the target: the old target (if any) is
    /// moved aside under a temporary name, the staging folder renamed into place,
    /// then the old one removed. If the target may no longer be replaced or a
    /// rename fails, the old target is put back and the staging folder removed.
    pub fn commit(mut self) -> Result<()> {
        check_replaceable(&self.target, &self.kind)?;
        if let Ok(d) = std::fs::File::open(&self.staging) {
            let _ = d.sync_all();
        }
        let exists = std::fs::symlink_metadata(&self.target).is_ok();
        if !exists {
            std::fs::rename(&self.staging, &self.target).map_err(|e| Error::io(&self.target, e))?;
        } else {
            let name = self
                .target
                .file_name()
                .unwrap_or_default()
                .to_string_lossy();
            let old = parent_of(&self.target).join(temp_name(&name, ".staged-"));
            std::fs::rename(&self.target, &old).map_err(|e| Error::io(&self.target, e))?;
            if let Err(e) = std::fs::rename(&self.staging, &self.target) {
                let _ = std::fs::rename(&old, &self.target);
                return Err(Error::io(&self.target, e));
            }
            // The new output is in place; the old one is a leftover if this fails.
            let _ = std::fs::remove_dir_all(&old);
        }
        if let Ok(d) = std::fs::File::open(parent_of(&self.target)) {
            let _ = d.sync_all();
        }
        self.committed = true;
        Ok(())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        let _ = std::fs::remove_dir_all(&self.staging);
        for p in &self.created {
            // Only folders this run made and left empty.
            let _ = std::fs::remove_dir(p);
        }
    }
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

    /// A PID that is not alive: a child that has exited and been reaped.
    fn dead_pid() -> u32 {
        let mut c = std::process::Command::new("true").spawn().unwrap();
        let pid = c.id();
        c.wait().unwrap();
        pid
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    const KIND: FolderKind = FolderKind {
        what: "the test",
        marker: "done.json",
        files: &["a.txt", "pic_*.png"],
    };

    #[test]
    fn a_staged_folder_replaces_the_old_one_whole() {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("out");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("pic_old.png"), b"stale").unwrap();
        std::fs::write(out.join("done.json"), b"old").unwrap();
        let s = StagedDir::create(&out, &KIND).unwrap();
        s.write("done.json", |w| w.write_all(b"new")).unwrap();
        // Not visible before the commit: the old folder is as it was.
        assert_eq!(names(&out), ["done.json", "pic_old.png"]);
        s.commit().unwrap();
        assert_eq!(names(&out), ["done.json"], "no stale file survives");
        assert_eq!(std::fs::read(out.join("done.json")).unwrap(), b"new");
        assert_eq!(names(root.path()), ["out"], "no staging or old folder left");
    }

    #[test]
    fn a_failed_folder_leaves_the_old_one_and_nothing_new() {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("out");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("done.json"), b"old").unwrap();
        {
            let s = StagedDir::create(&out, &KIND).unwrap();
            s.write("a.txt", |w| w.write_all(b"half")).unwrap();
            let r = s.write("done.json", |w| {
                w.write_all(b"ha")?;
                Err(std::io::Error::other("disk full"))
            });
            assert!(r.unwrap_err().to_string().contains("disk full"));
        } // dropped uncommitted
        assert_eq!(names(&out), ["done.json"]);
        assert_eq!(std::fs::read(out.join("done.json")).unwrap(), b"old");
        assert_eq!(names(root.path()), ["out"]);
        // Parent folders made for a failed run are removed too.
        let deep = root.path().join("x/y/out");
        drop(StagedDir::create(&deep, &KIND).unwrap());
        assert_eq!(names(root.path()), ["out"]);
    }

    #[test]
    fn only_folders_of_the_same_kind_are_replaced() {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("out");
        std::fs::create_dir(&out).unwrap();
        check_replaceable(&out, &KIND).unwrap(); // empty
        std::fs::write(out.join("pic_1.png"), b"p").unwrap();
        check_replaceable(&out, &KIND).unwrap(); // only its own files
        std::fs::write(out.join("notes.md"), b"mine").unwrap();
        let e = StagedDir::create(&out, &KIND).unwrap_err().to_string();
        assert!(e.contains("notes.md") && e.contains("out"), "{e}");
        std::fs::write(out.join("done.json"), b"{}").unwrap();
        check_replaceable(&out, &KIND).unwrap(); // the marker says it is ours
        std::fs::create_dir(out.join("a.txt")).unwrap();
        let e = check_replaceable(&out, &KIND).unwrap_err().to_string();
        assert!(e.contains("a.txt") && e.contains("not a plain file"), "{e}");
        // Refused at commit time as well (the folder changed during the run).
        std::fs::remove_dir(out.join("a.txt")).unwrap();
        let s = StagedDir::create(&out, &KIND).unwrap();
        std::fs::create_dir(out.join("a.txt")).unwrap();
        assert!(s.commit().is_err());
        assert_eq!(names(&out), ["a.txt", "done.json", "notes.md", "pic_1.png"]);
        assert_eq!(names(root.path()), ["out"]);
    }

    #[test]
    fn leftovers_of_dead_processes_are_removed_and_no_others() {
        let dir = tempfile::tempdir().unwrap();
        let dead = dead_pid();
        let me = std::process::id();
        let host = host_tag();
        let dead_dir = format!(".out.staged-{dead}-{host:08x}-3");
        std::fs::create_dir(dir.path().join(&dead_dir)).unwrap();
        std::fs::write(dir.path().join(&dead_dir).join("x.png"), b"x").unwrap();
        let keep = [
            format!(".out.staged-{me}-{host:08x}-0"), // this process's own
            format!(".out.staged-1-{host:08x}-0"),    // alive (init)
            format!(".out.staged-{dead}-{:08x}-0", !host), // another machine's
            ".bashrc.tmp-x".to_string(),              // not ours
            "out".to_string(),
        ];
        for k in &keep {
            std::fs::write(dir.path().join(k), b"k").unwrap();
        }
        // Names from before the host tag, as issue 14 found them.
        std::fs::write(
            dir.path().join(format!(".arrangement.ply.staged-{dead}")),
            b"x",
        )
        .unwrap();
        std::fs::write(dir.path().join(format!(".summary.json.tmp-{dead}")), b"x").unwrap();
        assert_eq!(remove_leftovers(dir.path()), 3);
        let mut want: Vec<String> = keep.to_vec();
        want.sort();
        assert_eq!(names(dir.path()), want);
    }

    #[test]
    fn temp_names_are_unique_and_parse_back() {
        let a = temp_name("out", ".staged-");
        let b = temp_name("out", ".staged-");
        assert_ne!(a, b);
        assert_eq!(
            parse_temp_name(&a),
            Some((std::process::id(), Some(host_tag())))
        );
        assert_eq!(parse_temp_name(".a.ply.staged-42"), Some((42, None)));
        assert_eq!(parse_temp_name("a.staged-42"), None);
        assert!(glob_match("heatmap_*.png", "heatmap_book_2.png"));
        assert!(!glob_match("heatmap_*.png", "heatmap.png"));
    }
}
