//! `rate export`: every method on every scan ([`export_sheets`]), one blind sheet per
//! scan under shuffled letters, the key apart, and the folder written all at once
//! (sheets, README.txt, key.json last).

use super::{
    isolated, picture_objects, prepare_scan, BatchScan, FittedMethod, JobResult, PreparedScan,
    ScanSettings,
};
use crate::objects::ObjectRequest;
use crate::rating::rating_key::{export_id, KeyLetter, KeyObject, KeySheet, RatingKey, KEY_FILE};
use crate::rating::rating_sheet::{
    csv_format_text, render_sheet, PlacementRow, SheetArrangement, SheetPage, SheetPicture,
    HOW_TO_RATE,
};
use crate::rating::KEY_FORMAT;
use crate::render::{
    render_arrangement_perspective, render_arrangement_topdown, scan_camera, ArrangementPicture,
    Canvas, PerspectiveSettings, PinholeCamera, Viewpoint,
};
use crate::Progress;
use crate::{cloud::PointCloud, Error, Result};
use rand::seq::SliceRandom;
use std::path::Path;

/// The letter of the k-th arrangement: A..Z, then AA, AB, ...
pub fn letter(k: usize) -> String {
    let mut k = k;
    let mut s = Vec::new();
    loop {
        s.push(b'A' + (k % 26) as u8);
        if k < 26 {
            break;
        }
        k = k / 26 - 1;
    }
    s.reverse();
    String::from_utf8(s).expect("ASCII")
}

/// Which method each letter of sheet `scan_index` shows: `order[k]` is the index
/// (into the method list) behind letter k, a permutation drawn from the RNG stream
/// `("rate-shuffle", scan_index)` of `seed`.
pub fn shuffled_methods(n: usize, seed: u64, scan_index: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    let mut rng = crate::rng::stream(seed, "rate-shuffle", scan_index as u64);
    order.shuffle(&mut rng);
    order
}

/// The scan's requested objects, one per instance, in request order.
pub fn sheet_objects(scan: &PreparedScan) -> Vec<KeyObject> {
    request_objects(&scan.request)
}

/// One [`KeyObject`] per requested instance, in request order, numbered within its
/// category across requests (as arrangement.json numbers them).
pub fn request_objects(request: &[ObjectRequest]) -> Vec<KeyObject> {
    request
        .iter()
        .scan([0usize; 19], |next, r| {
            let first = next[r.category.index()];
            next[r.category.index()] += r.count;
            Some((0..r.count).map(move |i| KeyObject {
                category: r.category.name().to_string(),
                instance: first + i,
                name: r.name.clone(),
            }))
        })
        .flatten()
        .collect()
}

/// The display label of an object instance (`book 2` when the category repeats).
pub fn object_label(objects: &[KeyObject], o: &KeyObject) -> String {
    let shown = |x: &KeyObject| x.name.as_deref().unwrap_or(&x.category).replace('_', " ");
    let labels = crate::objects::numbered_labels(objects.iter().map(shown).collect());
    objects
        .iter()
        .position(|x| x == o)
        .map(|i| labels[i].clone())
        .unwrap_or_else(|| shown(o))
}

/// The table rows of one result: per object of [`sheet_objects`], its surface
/// (`table #2`) and its bottom's elevation above the floor, or not placed.
pub fn placement_rows(scan: &PreparedScan, result: &JobResult) -> Vec<PlacementRow> {
    let objects = sheet_objects(scan);
    objects
        .iter()
        .map(|o| {
            let placed = result
                .report
                .objects
                .iter()
                .find(|j| j.category == o.category && j.instance == o.instance && j.placed);
            let surface = placed.and_then(|j| j.surface).map(|id| {
                match scan.room.scene.surfaces.iter().find(|s| s.id == id) {
                    Some(s) => format!("{} #{id}", s.furniture.name().replace('_', " ")),
                    None => format!("surface #{id}"),
                }
            });
            PlacementRow {
                label: object_label(&objects, o),
                elevation: placed.and_then(|j| j.position).map(|p| p[2]),
                surface: surface.filter(|_| placed.is_some_and(|j| j.position.is_some())),
            }
        })
        .collect()
}

/// The scan's points in the canonical frame (for the pictures).
pub fn canonical_cloud(scan: &PreparedScan) -> PointCloud {
    let mut c = scan.raw.clone();
    c.transform(&scan.room.scene.frame.canonical_from_sensor);
    c
}

/// The one camera of a sheet's perspective views: the sensor's view for a single
/// view, else a corner view looking at every arrangement's objects, so all letters
/// are seen from the same place. `None` for an empty cloud.
pub fn sheet_camera(
    scan: &PreparedScan,
    canonical: &PointCloud,
    results: &[JobResult],
) -> Option<(PinholeCamera, Viewpoint)> {
    let focus: Vec<_> = results
        .iter()
        .flat_map(|r| picture_objects(scan, r).0)
        .map(|o| o.b.bottom_center)
        .collect();
    let scene = &scan.room.scene;
    scan_camera(
        scene.sensor,
        &scene.frame.canonical_from_sensor,
        canonical,
        &focus,
        PERSPECTIVE_WIDTH,
    )
}

/// Width of the perspective view, pixels.
const PERSPECTIVE_WIDTH: u32 = 900;

/// The blind pictures of one result: the perspective view from `camera` (when there
/// is one) and the top-down view, the objects as labelled boxes, titled only
/// `Arrangement <letter>`, and WITHOUT the explaining people (a baseline has none,
/// which would tell the methods apart).
pub fn blind_pictures(
    scan: &PreparedScan,
    result: &JobResult,
    canonical: &PointCloud,
    letter: &str,
    camera: Option<&(PinholeCamera, Viewpoint)>,
) -> Result<Vec<SheetPicture>> {
    let (mut objects, _people) = picture_objects(scan, result);
    for o in &mut objects {
        o.person = None;
    }
    let pic = ArrangementPicture {
        title: format!("Arrangement {letter}"),
        cloud: canonical,
        surfaces: &scan.room.scene.surfaces,
        objects,
        people: Vec::new(),
    };
    let mut out = Vec::new();
    if let Some((camera, viewpoint)) = camera {
        let settings = PerspectiveSettings {
            cut_ceiling: *viewpoint == Viewpoint::Corner,
            ..PerspectiveSettings::default()
        };
        let view = render_arrangement_perspective(&pic, camera, &settings);
        out.push(SheetPicture {
            caption: viewpoint.describe().into(),
            png: compact_png(&view)?,
        });
    }
    let top = render_arrangement_topdown(&pic, 140.0, 1000);
    out.push(SheetPicture {
        caption: "seen from above".into(),
        png: compact_png(&top)?,
    });
    Ok(out)
}

/// The canvas as an opaque RGB PNG at high compression: the sheets embed several
/// pictures each, so bytes matter more than encoding time.
pub fn compact_png(canvas: &Canvas) -> Result<Vec<u8>> {
    let rgba = canvas.rgba_bytes();
    let rgb: Vec<u8> = rgba
        .chunks_exact(4)
        .flat_map(|p| {
            // Composite onto white.
            let a = p[3] as u32;
            [0, 1, 2].map(|k| ((p[k] as u32 * a + 255 * (255 - a)) / 255) as u8)
        })
        .collect();
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, canvas.width(), canvas.height());
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::High);
    let bad = |e: png::EncodingError| Error::invalid("png", e.to_string());
    let mut w = enc.write_header().map_err(bad)?;
    w.write_image_data(&rgb).map_err(bad)?;
    w.finish().map_err(bad)?;
    Ok(out)
}

/// Sheet names for scans: each file stem, made unique with `-2`, `-3`, ...
pub fn sheet_names(scans: &[&Path]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for p in scans {
        let stem = p
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scan".into());
        let stem: String = stem
            .chars()
            .map(|c| {
                if c.is_alphanumeric() || "-_.".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        let mut name = stem.clone();
        let mut k = 2;
        while names.contains(&name) {
            name = format!("{stem}-{k}");
            k += 1;
        }
        names.push(name);
    }
    names
}

/// The README.txt of a sheet folder.
pub fn readme_text(key: &RatingKey) -> String {
    format!(
        "Blind rating sheets (place-cloud rate export)\n\n\
         Open each .html file in a web browser (it is self-contained: no network needed):\n{}\n\n\
         {HOW_TO_RATE}\n\n{}\n\n\
         key.json holds which arrangement is which: do not show it to the raters.\n\
         Summarise the returned CSVs with\n  place-cloud rate summarize <this folder> RATINGS.csv...\n",
        key.sheets
            .iter()
            .map(|s| format!("  {}", s.file))
            .collect::<Vec<_>>()
            .join("\n"),
        csv_format_text()
    )
}

/// Writes `dir`: every sheet (`(file name, html)`), README.txt and key.json (last),
/// all staged first and renamed together, so a failure leaves none of them.
pub fn write_export(dir: &Path, sheets: &[(String, String)], key: &RatingKey) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut staged = Vec::new();
    for (file, html) in sheets {
        staged.push(crate::atomic_write::stage(&dir.join(file), |w| {
            w.write_all(html.as_bytes())
        })?);
    }
    let readme = readme_text(key);
    staged.push(crate::atomic_write::stage(&dir.join("README.txt"), |w| {
        w.write_all(readme.as_bytes())
    })?);
    let json = key.to_json();
    staged.push(crate::atomic_write::stage(&dir.join(KEY_FILE), |w| {
        w.write_all(json.as_bytes())?;
        w.write_all(b"\n")
    })?);
    crate::atomic_write::commit(staged)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn letters_run_past_z() {
        assert_eq!(letter(0), "A");
        assert_eq!(letter(25), "Z");
        assert_eq!(letter(26), "AA");
        assert_eq!(letter(27), "AB");
        assert_eq!(letter(26 + 26 * 26), "AAA");
    }

    #[test]
    fn shuffles_are_seeded_permutations_that_differ_per_scan() {
        let a = shuffled_methods(5, 0, 0);
        let mut sorted = a.clone();
        sorted.sort();
        assert_eq!(sorted, vec![0, 1, 2, 3, 4]);
        assert_eq!(a, shuffled_methods(5, 0, 0));
        // Over 20 scans, some orders differ (5! = 120 orders).
        let distinct: std::collections::BTreeSet<Vec<usize>> =
            (0..20).map(|i| shuffled_methods(5, 0, i)).collect();
        assert!(distinct.len() > 10, "{}", distinct.len());
    }

    #[test]
    fn sheet_names_are_unique_stems() {
        let a = Path::new("/x/office1.pcd");
        let b = Path::new("/y/office1.ply");
        let c = Path::new("/y/my room,1.ply");
        assert_eq!(
            sheet_names(&[a, b, c]),
            vec!["office1", "office1-2", "my_room_1"]
        );
    }
}

/// What [`export_sheets`] made: each sheet's file name and HTML, the key, and the
/// scans that failed (their path and why), in scan order.
#[derive(Debug)]
pub struct Export {
    /// (file name, HTML) per sheet written.
    pub sheets: Vec<(String, String)>,
    /// Which letter is which method on every sheet.
    pub key: RatingKey,
    /// (scan path, why) per scan that could not be arranged.
    pub failed: Vec<(String, String)>,
    /// (sheet name, objects on it) per sheet written.
    pub made: Vec<(String, usize)>,
}

/// Runs every fitted method on every scan and draws one blind sheet per scan: the
/// arrangements under letters shuffled per scan (seeded by `seed`), the key apart.
/// `requests[i]` is scan i's objects; `settings` applies to a scan without its own.
/// A scan that fails, even by a panic, is listed in [`Export::failed`] and the
/// other sheets are still drawn.
pub fn export_sheets(
    scans: &[BatchScan],
    requests: &[Vec<ObjectRequest>],
    methods: &[FittedMethod],
    settings: &ScanSettings,
    seed: u64,
    progress: &dyn Progress,
) -> Export {
    let paths: Vec<&Path> = scans.iter().map(|s| s.path.as_path()).collect();
    let names = sheet_names(&paths);
    // Each sheet lists its request, one row per instance.
    let sheet_lists: Vec<Vec<KeyObject>> = requests.iter().map(|r| request_objects(r)).collect();
    let all_objects: Vec<KeyObject> = sheet_lists.iter().flatten().cloned().collect();
    let method_names: Vec<String> = methods.iter().map(|m| m.method().to_string()).collect();
    let export = export_id(seed, &method_names, &names, &all_objects);
    let mut out = Export {
        sheets: Vec::new(),
        key: RatingKey {
            format: KEY_FORMAT.into(),
            export: export.clone(),
            seed,
            methods: method_names.clone(),
            sheets: Vec::new(),
        },
        failed: Vec::new(),
        made: Vec::new(),
    };
    for (i, (listed, name)) in scans.iter().zip(&names).enumerate() {
        let (request, objects) = (&requests[i], &sheet_lists[i]);
        let path = &listed.path;
        let scan_settings = listed.settings.as_deref().unwrap_or(settings);
        let sheet = isolated(path, || -> Result<(String, String, KeySheet)> {
            // The library's error names the file; the failure line names the scan.
            let scan = prepare_scan(&listed.source, request, None, scan_settings, progress)?;
            debug_assert_eq!(&sheet_objects(&scan), objects);
            let canonical = canonical_cloud(&scan);
            let order = shuffled_methods(methods.len(), seed, i);
            let mut results = Vec::new();
            for (m, method) in methods.iter().enumerate() {
                progress.stage(&format!("{name}: arranging with method {}", m + 1));
                results.push(
                    scan.arrange(method, seed, "embedded")
                        .map_err(|e| context(e, &format!("method {}", method_names[m]), path))?,
                );
            }
            progress.stage(&format!("{name}: drawing"));
            let camera = sheet_camera(&scan, &canonical, &results);
            let mut arrangements = Vec::new();
            let mut letters = Vec::new();
            for (k, &m) in order.iter().enumerate() {
                let l = letter(k);
                let pictures = blind_pictures(&scan, &results[m], &canonical, &l, camera.as_ref())
                    .map_err(|e| context(e, &format!("drawing {name}'s arrangement {l}"), path))?;
                arrangements.push(SheetArrangement {
                    letter: l.clone(),
                    pictures,
                    rows: placement_rows(&scan, &results[m]),
                });
                letters.push(KeyLetter {
                    letter: l,
                    method: method_names[m].clone(),
                });
            }
            let page = SheetPage {
                sheet: name.clone(),
                export: export.clone(),
                objects: objects.clone(),
                arrangements,
            };
            let file = format!("{name}.html");
            let key_sheet = KeySheet {
                sheet: name.clone(),
                file: file.clone(),
                scan: path.display().to_string(),
                letters,
                objects: objects.clone(),
            };
            Ok((file, render_sheet(&page), key_sheet))
        });
        match sheet {
            Ok((file, html, key_sheet)) => {
                out.sheets.push((file, html));
                out.key.sheets.push(key_sheet);
                out.made.push((name.clone(), objects.len()));
            }
            Err(e) => out.failed.push((path.display().to_string(), e.to_string())),
        }
    }
    out
}

/// `e` with `what` before its message ("method dp: ..."); an error that names no
/// file is told of `scan`.
fn context(e: Error, what: &str, scan: &Path) -> Error {
    match e {
        Error::Content { path, problem } => Error::content(path, format!("{what}: {problem}")),
        Error::Format { path, problem } => Error::format(path, format!("{what}: {problem}")),
        other => Error::content(scan, format!("{what}: {other}")),
    }
}
