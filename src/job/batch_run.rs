//! Many scans through the main job (`place-cloud batch`): list the scans, take this
//! shard's share, skip scans whose output is complete, run the rest in parallel, and
//! summarise what happened to every scan. A scan that fails for any reason, a panic
//! included ([`isolated`]), is reported and the batch goes on.

use super::scan_manifest::{is_frame_set, list_frame_set, read_manifest, ScanDefaults};
use super::{folder_complete, prepare_scan, write_outputs, FittedMethod, OutputSettings};
use super::{ScanSettings, ARRANGEMENT_FILE};
use crate::cloud::ScanSource;
use crate::csv_text;
use crate::objects::ObjectRequest;
use crate::report::ArrangementReport;
use crate::{Error, Result};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// File extensions a batch folder is searched for (case-insensitive).
pub const SCAN_EXTENSIONS: [&str; 2] = ["ply", "pcd"];

/// One scan of a batch and where its outputs go.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchScan {
    /// The scan file (the depth PNG of an RGB-D frame).
    pub path: PathBuf,
    /// Its name in the batch: the path relative to the batch folder (or as listed),
    /// which also names its output folder.
    pub name: String,
    /// What to read: the file, or the RGB-D frame with its intrinsics and colour.
    pub source: ScanSource,
    /// Its own objects (a manifest line's `--objects`), else the batch's.
    pub request: Option<Vec<ObjectRequest>>,
    /// Its own reading and perception settings (a manifest line's flags over the
    /// command line's), else the batch's.
    pub settings: Option<Box<ScanSettings>>,
}

/// This machine's part of a batch split across machines: scans whose index in the
/// sorted list is `index` modulo `count` (0-based, as Slurm's `SLURM_ARRAY_TASK_ID`
/// and Kubernetes' `JOB_COMPLETION_INDEX`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 0-based.
    pub index: usize,
    /// Shards in all, at least 1.
    pub count: usize,
}

impl Default for Shard {
    fn default() -> Self {
        Shard { index: 0, count: 1 }
    }
}

impl Shard {
    /// Parses `i/n` (0 <= i < n).
    pub fn parse(text: &str) -> Result<Shard> {
        let bad = || {
            Error::invalid(
                "shard",
                format!("'{text}' is not i/n with 0 <= i < n (e.g. 0/4 ... 3/4)"),
            )
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// This shard's scans, in order.
    pub fn select(&self, scans: Vec<BatchScan>) -> Vec<BatchScan> {
        scans
            .into_iter()
            .enumerate()
            .filter(|(k, _)| k % self.count == self.index)
            .map(|(_, s)| s)
            .collect()
    }
}

/// The scans of `input` with the default scan flags; see [`list_batch`].
pub fn list_scans(input: &Path) -> Result<Vec<BatchScan>> {
    list_batch(
        input,
        &ScanDefaults {
            has_objects: true,
            ..ScanDefaults::default()
        },
    )
}

/// The scans of `input`: an RGB-D frame set (a folder with `depth/` and `color/`), a
/// folder searched recursively for `.ply` and `.pcd` files, or a manifest (one scan
/// per line with its own flags, or depth/colour associations; see
/// [`read_manifest`]). Sorted by name, names unique.
pub fn list_batch(input: &Path, defaults: &ScanDefaults) -> Result<Vec<BatchScan>> {
    let mut scans = Vec::new();
    if input.is_dir() && is_frame_set(input) {
        scans = list_frame_set(input, defaults)?;
    } else if input.is_dir() {
        walk(input, input, &mut scans)?;
    } else {
        scans = read_manifest(input, defaults)?;
    }
    scans.sort_by(|a, b| a.name.cmp(&b.name));
    for w in scans.windows(2) {
        if w[0].name == w[1].name {
            return Err(Error::content(
                input,
                format!("{} is listed twice", w[0].name),
            ));
        }
    }
    if scans.is_empty() {
        return Err(Error::content(
            input,
            "no scans: give a folder with .ply or .pcd files, an RGB-D frame set (depth/ and \
             color/), or a file listing one scan per line",
        ));
    }
    Ok(scans)
}

fn walk(root: &Path, dir: &Path, out: &mut Vec<BatchScan>) -> Result<()> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut paths: Vec<PathBuf> = Vec::new();
    for e in entries {
        paths.push(e.map_err(|e| Error::io(dir, e))?.path());
    }
    paths.sort();
    for p in paths {
        let name = p.file_name().map(|n| n.to_string_lossy().into_owned());
        if name.as_deref().is_some_and(|n| n.starts_with('.')) {
            continue; // hidden files and our own temporary files
        }
        if p.is_dir() {
            walk(root, &p, out)?;
        } else if p
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .is_some_and(|e| SCAN_EXTENSIONS.contains(&e.as_str()))
        {
            let rel = p.strip_prefix(root).unwrap_or(&p);
            out.push(BatchScan {
                name: rel.to_string_lossy().replace('\\', "/"),
                path: p.clone(),
                source: ScanSource::File(p.clone()),
                request: None,
                settings: None,
            });
        }
    }
    Ok(())
}

/// The output folder of scan `name` under `out`: its relative path with the
/// extension's dot made `_` (`rooms/a.ply` -> `out/rooms/a_ply`), so `a.ply` and
/// `a.pcd` do not collide; `..` and absolute parts are flattened.
pub fn output_dir(out: &Path, name: &str) -> PathBuf {
    let mut dir = out.to_path_buf();
    let parts: Vec<&str> = name
        .split('/')
        .filter(|p| !p.is_empty() && *p != "." && *p != "..")
        .collect();
    for (k, part) in parts.iter().enumerate() {
        if k + 1 == parts.len() {
            dir.push(part.replace('.', "_"));
        } else {
            dir.push(part);
        }
    }
    dir
}

/// Everything a batch needs besides its scans.
#[derive(Debug)]
pub struct BatchSettings<'a> {
    /// Objects to place in every scan.
    pub request: &'a [ObjectRequest],
    /// Reading and perception.
    pub scan: ScanSettings,
    /// The method, fitted once.
    pub method: &'a FittedMethod,
    /// Recorded as arrangement.json's `model`.
    pub model_name: &'a str,
    /// Seed of every scan (the same seed gives the same arrangement as the main job).
    pub seed: u64,
    /// What each scan writes.
    pub outputs: OutputSettings,
    /// Redo scans whose output is complete.
    pub force: bool,
}

/// What happened to one scan.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, serde::Serialize)]
pub struct ScanOutcome {
    /// The scan's name in the batch.
    pub scan: String,
    /// Its output folder.
    pub out: PathBuf,
    /// `done`, `skipped` (complete output from an earlier run) or `failed`.
    pub status: &'static str,
    /// Why it failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Objects placed.
    pub placed: usize,
    /// Objects not placed, with the reason: (category, reason).
    pub unplaced: Vec<(String, String)>,
    /// Milliseconds per stage (for a skipped scan, those of the run that wrote it).
    pub timings_ms: Vec<(String, f64)>,
    /// Wall time of this scan in this run, ms.
    pub wall_ms: f64,
}

/// Runs `scans` on `threads` threads (rayon; 0 = all cores), calling `done` after
/// each scan (for a progress bar). Outcomes are in scan order whatever the threads.
pub fn run_batch(
    scans: &[BatchScan],
    out: &Path,
    settings: &BatchSettings<'_>,
    threads: usize,
    done: &(dyn Fn(&ScanOutcome) + Sync),
) -> Result<Vec<ScanOutcome>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::invalid("jobs", e.to_string()))?;
    Ok(pool.install(|| {
        scans
            .par_iter()
            .map(|s| {
                let o = run_one(s, out, settings);
                done(&o);
                o
            })
            .collect()
    }))
}

fn run_one(scan: &BatchScan, out: &Path, settings: &BatchSettings<'_>) -> ScanOutcome {
    let clock = Instant::now();
    let dir = output_dir(out, &scan.name);
    let mut outcome = ScanOutcome {
        scan: scan.name.clone(),
        out: dir.clone(),
        status: "done",
        error: None,
        placed: 0,
        unplaced: Vec::new(),
        timings_ms: Vec::new(),
        wall_ms: 0.0,
    };
    if !settings.force {
        if let Some(r) = complete_report(&dir, scan, settings) {
            outcome.status = "skipped";
            fill(&mut outcome, &r);
            outcome.wall_ms = clock.elapsed().as_secs_f64() * 1e3;
            return outcome;
        }
    }
    let result = isolated(&scan.path, || -> Result<ArrangementReport> {
        let scan_settings = scan.settings.as_deref().unwrap_or(&settings.scan);
        let request = scan.request.as_deref().unwrap_or(settings.request);
        let prepared = prepare_scan(&scan.source, request, None, scan_settings, &crate::Silent)?;
        let result = prepared.arrange(settings.method, settings.seed, settings.model_name)?;
        write_outputs(&dir, &prepared, &result, &settings.outputs)?;
        Ok(result.report)
    });
    match result {
        Ok(r) => fill(&mut outcome, &r),
        Err(e) => {
            outcome.status = "failed";
            outcome.error = Some(e.to_string());
        }
    }
    outcome.wall_ms = clock.elapsed().as_secs_f64() * 1e3;
    outcome
}

/// Isolating sections running now; while any runs, the panic hook records
/// panics instead of printing them.
static ISOLATING: AtomicUsize = AtomicUsize::new(0);
/// Recent panics seen by the hook while isolating: (message, `file:line`).
static PANICS: Mutex<Vec<(String, String)>> = Mutex::new(Vec::new());

/// The text of a panic payload (`panic!`'s message, or a stand-in).
fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic with no message".to_string()
    }
}

/// Installs, once, a panic hook that records panics (message and place) while an
/// [`isolated`] section runs, and otherwise calls the previous hook.
fn install_panic_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if ISOLATING.load(Ordering::SeqCst) == 0 {
                return previous(info);
            }
            let place = info
                .location()
                .map(|l| format!("{}:{}", l.file(), l.line()))
                .unwrap_or_default();
            if let Ok(mut v) = PANICS.lock() {
                v.push((panic_text(info.payload()), place));
                let excess = v.len().saturating_sub(64);
                v.drain(..excess);
            }
        }));
    });
}

/// Runs one scan's `work` so that nothing it does ends the caller: an error is
/// returned as is, and a panic (in `work` or in the rayon tasks it spawns) becomes
/// an error naming `scan`, the panic's message and where it happened. The batch
/// and `rate export` run each scan through it (issue 14: a panicking scan must not
/// take the batch or its summary down).
pub fn isolated<T, E: From<Error>>(
    scan: &Path,
    work: impl FnOnce() -> std::result::Result<T, E>,
) -> std::result::Result<T, E> {
    install_panic_hook();
    ISOLATING.fetch_add(1, Ordering::SeqCst);
    let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
    ISOLATING.fetch_sub(1, Ordering::SeqCst);
    match caught {
        Ok(r) => r,
        Err(payload) => {
            let text = panic_text(&*payload);
            let place = PANICS
                .lock()
                .ok()
                .and_then(|v| {
                    v.iter()
                        .rev()
                        .find(|(m, _)| *m == text)
                        .map(|(_, p)| p.clone())
                })
                .filter(|p| !p.is_empty())
                .map(|p| format!(" at {p}"))
                .unwrap_or_default();
            Err(Error::content(
                scan,
                format!("internal error{place}: {text} (a bug in place-cloud; please report it)"),
            )
            .into())
        }
    }
}

/// The report in `dir` if it is complete (every file this batch's settings write
/// is there) and answers this batch's question (same method, seed and objects);
/// otherwise the scan is run again.
fn complete_report(
    dir: &Path,
    scan: &BatchScan,
    settings: &BatchSettings<'_>,
) -> Option<ArrangementReport> {
    if !folder_complete(dir, &settings.outputs) {
        return None;
    }
    let text = std::fs::read_to_string(dir.join(ARRANGEMENT_FILE)).ok()?;
    let r: ArrangementReport = serde_json::from_str(&text).ok()?;
    let wanted: Vec<&str> = scan
        .request
        .as_deref()
        .unwrap_or(settings.request)
        .iter()
        .flat_map(|q| std::iter::repeat_n(q.category.name(), q.count))
        .collect();
    let got: Vec<&str> = r.objects.iter().map(|o| o.category.as_str()).collect();
    let same = r.method == settings.method.method().name()
        && r.seed == settings.seed
        && r.model == settings.model_name
        && got == wanted;
    same.then_some(r)
}

fn fill(o: &mut ScanOutcome, r: &ArrangementReport) {
    o.placed = r.objects.iter().filter(|x| x.placed).count();
    o.unplaced = r
        .objects
        .iter()
        .filter(|x| !x.placed)
        .map(|x| (x.category.clone(), x.reason.clone().unwrap_or_default()))
        .collect();
    o.timings_ms = r.timings_ms.0.clone();
}

/// The batch summary as CSV: one row per scan, `scan,status,placed,unplaced,error,
/// wall_ms` then one column per stage (ms), stages in first-seen order; `unplaced`
/// is `category: reason` joined by ` | `. Quoted as [`csv_text`] writes (a field with a
/// comma, quote or line break).
pub fn summary_csv(outcomes: &[ScanOutcome]) -> String {
    let mut stages: Vec<String> = Vec::new();
    for o in outcomes {
        for (s, _) in &o.timings_ms {
            if !stages.contains(s) {
                stages.push(s.clone());
            }
        }
    }
    let mut header: Vec<String> = ["scan", "status", "placed", "unplaced", "error", "wall_ms"]
        .map(String::from)
        .to_vec();
    header.extend(stages.iter().map(|s| format!("{s}_ms")));
    let rows = outcomes.iter().map(|o| {
        let unplaced: Vec<String> = o
            .unplaced
            .iter()
            .map(|(c, r)| format!("{c}: {r}"))
            .collect();
        let mut row = vec![
            o.scan.clone(),
            o.status.to_string(),
            o.placed.to_string(),
            unplaced.join(" | "),
            o.error.clone().unwrap_or_default(),
            format!("{:.1}", o.wall_ms),
        ];
        row.extend(stages.iter().map(|s| {
            o.timings_ms
                .iter()
                .find(|(n, _)| n == s)
                .map_or(String::new(), |(_, ms)| format!("{ms:.1}"))
        }));
        row
    });
    csv_text::to_text(std::iter::once(header).chain(rows))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scans(n: usize) -> Vec<BatchScan> {
        (0..n)
            .map(|k| BatchScan {
                path: PathBuf::from(format!("s{k:02}.ply")),
                name: format!("s{k:02}.ply"),
                source: ScanSource::File(PathBuf::from(format!("s{k:02}.ply"))),
                request: None,
                settings: None,
            })
            .collect()
    }

    #[test]
    fn shards_partition_the_scans() {
        let all = scans(11);
        for n in 1..=5 {
            let mut seen: Vec<BatchScan> = (0..n)
                .flat_map(|i| Shard { index: i, count: n }.select(all.clone()))
                .collect();
            seen.sort_by(|a, b| a.name.cmp(&b.name));
            assert_eq!(seen, all, "{n} shards");
            let sizes: Vec<usize> = (0..n)
                .map(|i| Shard { index: i, count: n }.select(all.clone()).len())
                .collect();
            assert!(sizes.iter().max().unwrap() - sizes.iter().min().unwrap() <= 1);
        }
    }

    #[test]
    fn shard_parsing_refuses_nonsense() {
        assert_eq!(Shard::parse("2/4").unwrap(), Shard { index: 2, count: 4 });
        for bad in ["4/4", "1/0", "x/2", "1", "-1/3", "1/2/3"] {
            let e = Shard::parse(bad).unwrap_err().to_string();
            assert!(e.contains("i/n"), "{bad}: {e}");
        }
    }

    #[test]
    fn output_dirs_do_not_collide_or_escape() {
        let out = Path::new("/o");
        assert_eq!(output_dir(out, "a.ply"), PathBuf::from("/o/a_ply"));
        assert_ne!(output_dir(out, "a.ply"), output_dir(out, "a.pcd"));
        assert_eq!(output_dir(out, "r/k.1.pcd"), PathBuf::from("/o/r/k_1_pcd"));
        assert_eq!(
            output_dir(out, "../../etc/x.ply"),
            PathBuf::from("/o/etc/x_ply")
        );
        assert_eq!(output_dir(out, "/abs/x.ply"), PathBuf::from("/o/abs/x_ply"));
    }

    #[test]
    fn a_panicking_scan_becomes_an_error_naming_it() {
        let scan = Path::new("rooms/bad.ply");
        let e = isolated(scan, || -> Result<()> {
            let v: Vec<u32> = Vec::new();
            let k = v.len() + 3;
            std::hint::black_box(v[k]); // index out of bounds
            Ok(())
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("rooms/bad.ply: internal error at src/job/batch_run.rs:"),
            "{e}"
        );
        assert!(e.contains("index out of bounds"), "{e}");
        // A panic in a rayon task the work spawns is caught as well.
        let e = isolated(scan, || -> Result<u32> {
            Ok((0..64u32)
                .into_par_iter()
                .map(|i| {
                    if i == 40 {
                        panic!("chain {i} broke")
                    } else {
                        i
                    }
                })
                .sum())
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("chain 40 broke"), "{e}");
        // Errors and results pass through unchanged.
        assert_eq!(isolated(scan, || Ok::<_, Error>(7)).unwrap(), 7);
        let e = isolated(scan, || -> Result<()> {
            Err(Error::content(scan, "no floor"))
        });
        assert_eq!(e.unwrap_err().to_string(), "rooms/bad.ply: no floor");
    }

    #[test]
    fn csv_quotes_what_needs_quoting() {
        let o = ScanOutcome {
            scan: "a,b.ply".into(),
            out: PathBuf::from("o"),
            status: "failed",
            error: Some("bad \"header\"\nline 2".into()),
            placed: 0,
            unplaced: vec![("book".into(), "no place".into())],
            timings_ms: vec![("read".into(), 1.26)],
            wall_ms: 3.0,
        };
        let csv = summary_csv(&[o]);
        assert_eq!(
            csv,
            "scan,status,placed,unplaced,error,wall_ms,read_ms\n\
             \"a,b.ply\",failed,0,book: no place,\"bad \"\"header\"\"\nline 2\",3.0,1.3\n"
        );
    }

    /// `summary_csv` before the csv crate, kept as the reference its bytes must match.
    fn old_summary_csv(outcomes: &[ScanOutcome]) -> String {
        fn csv_field(s: &str) -> String {
            if s.contains([',', '"', '\n', '\r']) {
                format!("\"{}\"", s.replace('"', "\"\""))
            } else {
                s.to_string()
            }
        }
        let mut stages: Vec<String> = Vec::new();
        for o in outcomes {
            for (s, _) in &o.timings_ms {
                if !stages.contains(s) {
                    stages.push(s.clone());
                }
            }
        }
        let mut out = String::from("scan,status,placed,unplaced,error,wall_ms");
        for s in &stages {
            out.push_str(&format!(",{s}_ms"));
        }
        out.push('\n');
        for o in outcomes {
            let unplaced: Vec<String> = o
                .unplaced
                .iter()
                .map(|(c, r)| format!("{c}: {r}"))
                .collect();
            let fields = [
                csv_field(&o.scan),
                o.status.to_string(),
                o.placed.to_string(),
                csv_field(&unplaced.join(" | ")),
                csv_field(o.error.as_deref().unwrap_or("")),
                format!("{:.1}", o.wall_ms),
            ];
            out.push_str(&fields.join(","));
            for s in &stages {
                out.push(',');
                if let Some((_, ms)) = o.timings_ms.iter().find(|(n, _)| n == s) {
                    out.push_str(&format!("{ms:.1}"));
                }
            }
            out.push('\n');
        }
        out
    }

    proptest::proptest! {
        #[test]
        fn the_summary_has_the_old_bytes(
            rows in proptest::collection::vec(
                (
                    "[a-c,\" \n\r.|:]{0,6}",
                    proptest::option::of("[a-c,\" \n\r.|:]{0,6}"),
                    proptest::collection::vec(("[a-c,\"\n]{0,3}", "[a-c,\" \n\r]{0,4}"), 0..3),
                    proptest::collection::vec((0usize..4, 0.0f64..2000.0), 0..4),
                    0.0f64..1e5,
                    0usize..9,
                ),
                0..4,
            )
        ) {
            let names = ["read", "normals", "gibbs", "arrangement"];
            let outcomes: Vec<ScanOutcome> = rows
                .into_iter()
                .map(|(scan, error, unplaced, timings, wall_ms, placed)| ScanOutcome {
                    scan,
                    out: PathBuf::from("o"),
                    status: if error.is_some() { "failed" } else { "done" },
                    error,
                    placed,
                    unplaced,
                    timings_ms: timings.into_iter().map(|(k, ms)| (names[k].to_string(), ms)).collect(),
                    wall_ms,
                })
                .collect();
            proptest::prop_assert_eq!(summary_csv(&outcomes), old_summary_csv(&outcomes));
        }
    }

    #[test]
    fn the_summary_reads_back_quoted_line_breaks_included() {
        let outcome = |scan: &str, error: Option<&str>, unplaced: &[(&str, &str)]| ScanOutcome {
            scan: scan.into(),
            out: PathBuf::from("o"),
            status: if error.is_some() { "failed" } else { "done" },
            error: error.map(String::from),
            placed: 2,
            unplaced: unplaced
                .iter()
                .map(|(c, r)| (c.to_string(), r.to_string()))
                .collect(),
            timings_ms: vec![("read".into(), 1.26), ("gibbs".into(), 20.04)],
            wall_ms: 3.0,
        };
        let outcomes = [
            outcome(
                "rooms/a,b \"c\".ply",
                Some("bad \"header\"\r\nline 2,\nline 3"),
                &[],
            ),
            outcome(
                " spaced .ply",
                None,
                &[("book", "no place, \"really\""), ("mug", "two\nlines")],
            ),
            outcome("", Some(""), &[]),
        ];
        let text = summary_csv(&outcomes);
        let records: Vec<crate::csv_text::Record> = crate::csv_text::records(&text)
            .collect::<std::result::Result<_, _>>()
            .unwrap();
        assert_eq!(
            records[0].fields,
            "scan,status,placed,unplaced,error,wall_ms,read_ms,gibbs_ms"
                .split(',')
                .collect::<Vec<_>>()
        );
        assert_eq!(records.len(), 1 + outcomes.len(), "{text:?}");
        for (o, r) in outcomes.iter().zip(&records[1..]) {
            let unplaced: Vec<String> = o
                .unplaced
                .iter()
                .map(|(c, r)| format!("{c}: {r}"))
                .collect();
            assert_eq!(
                r.fields,
                [
                    o.scan.clone(),
                    o.status.to_string(),
                    "2".into(),
                    unplaced.join(" | "),
                    o.error.clone().unwrap_or_default(),
                    "3.0".into(),
                    "1.3".into(),
                    "20.0".into(),
                ],
                "{text:?}"
            );
        }
        // The first row spans three lines, the second two.
        assert_eq!(
            records.iter().map(|r| r.line).collect::<Vec<_>>(),
            [1, 2, 5, 7]
        );
    }
}
