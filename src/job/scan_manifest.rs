//! What `batch` and `rate export` run on: a folder of scans, an RGB-D frame set (a
//! folder with `depth/` and `color/`), or a text file whose lines are scans with
//! their own flags (a manifest) or TUM-style associations of depth and colour.
//!
//! Manifest format, one scan per line:
//!
//! ```text
//! # comment; blank lines are skipped; paths are relative to the manifest's folder
//! office1.pcd --objects laptop,mouse,book:3 --up 0,-1,0
//! "my scans/apt.ply" --units mm --voxel 0.03
//! frames/depth_0.png --intrinsics cam.json --color frames/rgb_0.jpg --depth-scale 5000
//! view.pcd --single-view 0,0,0
//! depth/00000.png color/00000.jpg           # an association: depth, colour
//! 1305031102.16 rgb/1305031102.17.png 1305031102.16 depth/1305031102.16.png  # TUM
//! ```
//!
//! A line's flags override the command line's; a line without `--objects` uses the
//! command line's. A line with only a path is a plain scan list, as before.

use super::setting_flags::{as_flag, flag_message};
use super::{BatchScan, ScanSettings};
use crate::cloud::{DepthSettings, ScanSource};
use crate::objects::{parse_object_file, parse_object_list, Catalogue};
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// The command line's scan flags: what a manifest line or a frame set starts from.
#[derive(Debug, Clone, Default)]
pub struct ScanDefaults {
    /// Reading and perception (`--up`, `--units`, `--voxel`, `--single-view`, `--sizes`).
    pub settings: ScanSettings,
    /// `--intrinsics` for depth PNGs.
    pub intrinsics: Option<PathBuf>,
    /// `--color` for a depth PNG.
    pub color: Option<PathBuf>,
    /// `--depth-scale`, `--depth-trunc`.
    pub depth: DepthSettings,
    /// Whether the command line gave `--objects` (else every line must).
    pub has_objects: bool,
}

/// Colour image extensions of a frame set, in order of preference.
const COLOR_EXTENSIONS: [&str; 3] = ["jpg", "jpeg", "png"];

fn ext_of(p: &Path) -> String {
    p.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

fn is_image(p: &str) -> bool {
    let e = ext_of(Path::new(p));
    e == "png" || e == "jpg" || e == "jpeg"
}

/// True for a folder holding `depth/` and `color/` (or `rgb/`): an RGB-D frame set.
pub fn is_frame_set(dir: &Path) -> bool {
    dir.join("depth").is_dir() && (dir.join("color").is_dir() || dir.join("rgb").is_dir())
}

/// The one intrinsics file (`camera*` or `intrinsic*`, .json/.yaml/.yml/.xml) in the
/// first of `dirs` that has any; `None` when none has one; an error naming the folder
/// when it has several.
pub fn find_intrinsics(dirs: &[&Path]) -> Result<Option<PathBuf>> {
    for dir in dirs {
        let Ok(entries) = std::fs::read_dir(dir) else {
            continue;
        };
        let mut found: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                let name = p
                    .file_name()
                    .map(|n| n.to_string_lossy().to_ascii_lowercase())
                    .unwrap_or_default();
                p.is_file()
                    && (name.starts_with("camera") || name.starts_with("intrinsic"))
                    && matches!(ext_of(p).as_str(), "json" | "yaml" | "yml" | "xml")
            })
            .collect();
        found.sort();
        match found.len() {
            0 => continue,
            1 => return Ok(found.pop()),
            _ => {
                let names: Vec<String> = found.iter().map(|p| p.display().to_string()).collect();
                return Err(Error::content(
                    dir,
                    format!(
                        "several intrinsics files ({}): choose one with --intrinsics",
                        names.join(", ")
                    ),
                ));
            }
        }
    }
    Ok(None)
}

/// The frames of an RGB-D frame set: `depth/*.png`, each with the colour image of the
/// same file stem in `color/` (or `rgb/`), if any; intrinsics from `--intrinsics`,
/// else the one `camera*`/`intrinsic*` file in the folder or beside it.
pub fn list_frame_set(dir: &Path, defaults: &ScanDefaults) -> Result<Vec<BatchScan>> {
    let intrinsics = match &defaults.intrinsics {
        Some(p) => p.clone(),
        None => {
            let parent = dir.parent().unwrap_or(Path::new("."));
            find_intrinsics(&[dir, parent])?.ok_or_else(|| {
                Error::content(
                    dir,
                    "an RGB-D frame set needs its intrinsics: no camera*.json or intrinsics* file \
                     in it or beside it; give --intrinsics FILE",
                )
            })?
        }
    };
    let depth_dir = dir.join("depth");
    let color_dir = ["color", "rgb"]
        .iter()
        .map(|c| dir.join(c))
        .find(|p| p.is_dir());
    let mut depths: Vec<PathBuf> = std::fs::read_dir(&depth_dir)
        .map_err(|e| Error::io(&depth_dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && ext_of(p) == "png")
        .collect();
    depths.sort();
    let mut out = Vec::new();
    for depth in depths {
        let stem = depth.file_stem().unwrap_or_default().to_string_lossy();
        let color = color_dir.as_ref().and_then(|c| {
            COLOR_EXTENSIONS
                .iter()
                .map(|e| c.join(format!("{stem}.{e}")))
                .find(|p| p.is_file())
        });
        let rel = depth.strip_prefix(dir).unwrap_or(&depth);
        out.push(BatchScan {
            name: rel.to_string_lossy().replace('\\', "/"),
            source: ScanSource::Rgbd {
                depth: depth.clone(),
                intrinsics: intrinsics.clone(),
                color,
                depth_settings: defaults.depth,
            },
            path: depth,
            request: None,
            settings: None,
        });
    }
    Ok(out)
}

/// Splits a line into words: spaces separate, double quotes group (no escapes), `#`
/// outside quotes starts a comment.
fn words(line: &str) -> std::result::Result<Vec<String>, String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let (mut quoted, mut any) = (false, false);
    for ch in line.chars() {
        match ch {
            '"' => {
                quoted = !quoted;
                any = true;
            }
            '#' if !quoted => break,
            c if c.is_whitespace() && !quoted => {
                if any {
                    out.push(std::mem::take(&mut cur));
                    any = false;
                }
            }
            c => {
                cur.push(c);
                any = true;
            }
        }
    }
    if quoted {
        return Err("a double quote is never closed".into());
    }
    if any {
        out.push(cur);
    }
    Ok(out)
}

/// One line's flags, as written.
#[derive(Debug, Default)]
struct LineFlags {
    objects: Option<String>,
    intrinsics: Option<PathBuf>,
    color: Option<PathBuf>,
    depth_scale: Option<f64>,
    depth_trunc: Option<f64>,
    up: Option<[f32; 3]>,
    millimetres: Option<bool>,
    single_view: Option<[f32; 3]>,
    sizes: Option<PathBuf>,
    voxel: Option<f32>,
}

/// The flags a manifest line takes.
pub const MANIFEST_FLAGS: [&str; 10] = [
    "--objects",
    "--intrinsics",
    "--color",
    "--depth-scale",
    "--depth-trunc",
    "--up",
    "--units",
    "--single-view",
    "--sizes",
    "--voxel",
];

fn three(v: &str, flag: &str) -> std::result::Result<[f32; 3], String> {
    let parts: Vec<f32> = v
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| format!("{flag} {v}: expected x,y,z"))?;
    match parts.as_slice() {
        [x, y, z] if parts.iter().all(|c| c.is_finite()) => Ok([*x, *y, *z]),
        _ => Err(format!("{flag} {v}: expected three finite numbers x,y,z")),
    }
}

fn parse_flags(args: &[String], base: &Path) -> std::result::Result<LineFlags, String> {
    let mut f = LineFlags::default();
    let mut i = 0;
    let rel = |p: &str| {
        let p = Path::new(p);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            base.join(p)
        }
    };
    while i < args.len() {
        let (flag, inline) = match args[i].split_once('=') {
            Some((a, b)) if a.starts_with("--") => (a.to_string(), Some(b.to_string())),
            _ => (args[i].clone(), None),
        };
        if !MANIFEST_FLAGS.contains(&flag.as_str()) {
            return Err(format!(
                "'{flag}' is not a scan flag (a line takes {})",
                MANIFEST_FLAGS.join(", ")
            ));
        }
        i += 1;
        // --single-view takes an optional value; every other flag needs one.
        let value = match inline {
            Some(v) => Some(v),
            None if flag == "--single-view" => match args.get(i) {
                Some(v) if !v.starts_with("--") && three(v, &flag).is_ok() => {
                    i += 1;
                    Some(v.clone())
                }
                _ => None,
            },
            None => {
                let v = args
                    .get(i)
                    .filter(|v| !v.starts_with("--"))
                    .ok_or_else(|| format!("{flag} needs a value"))?;
                i += 1;
                Some(v.clone())
            }
        };
        let v = value.unwrap_or_else(|| "0,0,0".into());
        let number = |v: &str| -> std::result::Result<f64, String> {
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("{flag} {v}: not a number"))
        };
        match flag.as_str() {
            "--objects" => f.objects = Some(v),
            "--intrinsics" => f.intrinsics = Some(rel(&v)),
            "--color" => f.color = Some(rel(&v)),
            "--depth-scale" => f.depth_scale = Some(number(&v)?),
            "--depth-trunc" => f.depth_trunc = Some(number(&v)?),
            "--up" => f.up = Some(three(&v, &flag)?),
            "--units" => {
                f.millimetres = Some(match v.as_str() {
                    "m" => false,
                    "mm" => true,
                    _ => return Err(format!("--units {v}: m or mm")),
                })
            }
            "--single-view" => f.single_view = Some(three(&v, &flag)?),
            "--sizes" => f.sizes = Some(rel(&v)),
            _ => f.voxel = Some(number(&v)? as f32),
        }
    }
    Ok(f)
}

/// The scan of one manifest line, its flags applied over `defaults`.
fn manifest_scan(
    path_word: &str,
    flags: LineFlags,
    base: &Path,
    defaults: &ScanDefaults,
) -> std::result::Result<BatchScan, String> {
    let p = Path::new(path_word);
    let path = if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    };
    let request = match &flags.objects {
        Some(list) => Some(
            match list.strip_prefix('@') {
                Some(file) => {
                    let f = Path::new(file);
                    parse_object_file(&if f.is_absolute() {
                        f.to_path_buf()
                    } else {
                        base.join(f)
                    })
                }
                None => parse_object_list(list),
            }
            .map_err(|e| format!("--objects: {e}"))?,
        ),
        None if defaults.has_objects => None,
        None => {
            return Err(
                "no --objects on this line and none on the command line: give one of them".into(),
            )
        }
    };
    let mut settings = defaults.settings.clone();
    let mut changed = false;
    if let Some(v) = flags.voxel {
        settings.config.downsample = v;
        changed = true;
    }
    if let Some(u) = flags.up {
        let up = crate::scene::unit_up(u).map_err(|e| as_flag("--up", &e))?;
        settings.config.gravity.up_hint = Some(up);
        changed = true;
    }
    if let Some(o) = flags.single_view {
        settings.config.single_view = Some(o);
        changed = true;
    }
    if let Some(mm) = flags.millimetres {
        settings.units_scale = mm.then_some(0.001);
        changed = true;
    }
    if let Some(s) = &flags.sizes {
        settings.catalogue = Catalogue::from_file(s).map_err(|e| format!("--sizes: {e}"))?;
        changed = true;
    }
    let depth = DepthSettings {
        units_per_metre: flags.depth_scale.or(defaults.depth.units_per_metre),
        trunc: flags.depth_trunc.unwrap_or(defaults.depth.trunc),
    };
    depth.validate().map_err(|e| e.to_string())?;
    settings
        .validate()
        .map_err(|e| flag_message(&e).unwrap_or_else(|| e.to_string()))?;
    let intrinsics = flags.intrinsics.or_else(|| defaults.intrinsics.clone());
    let source = match intrinsics {
        Some(intrinsics) if ext_of(&path) == "png" => ScanSource::Rgbd {
            depth: path.clone(),
            intrinsics,
            color: flags.color.or_else(|| defaults.color.clone()),
            depth_settings: depth,
        },
        _ if ext_of(&path) == "png" => {
            return Err(format!(
                "{path_word} is a depth PNG: give --intrinsics FILE on the line or the command line"
            ))
        }
        _ if flags.depth_scale.is_some()
            || flags.depth_trunc.is_some()
            || flags.color.is_some() =>
        {
            return Err(
                "--depth-scale, --depth-trunc and --color apply to depth PNGs; for a cloud in \
                 millimetres use --units mm"
                    .into(),
            )
        }
        _ => ScanSource::File(path.clone()),
    };
    Ok(BatchScan {
        name: path_word.trim_start_matches("./").to_string(),
        path,
        source,
        request,
        settings: changed.then(|| Box::new(settings)),
    })
}

/// An association of a depth and a colour image: `depth color` (Open3D's rgbd.match)
/// or TUM's `ts path ts path`; the depth is the path with `depth` in it, else the
/// first. `None` when the words are not an association.
fn association(w: &[String]) -> Option<(String, String)> {
    let pair = match w {
        [a, b] if is_image(a) && is_image(b) => (a, b),
        [t1, a, t2, b]
            if t1.parse::<f64>().is_ok()
                && t2.parse::<f64>().is_ok()
                && is_image(a)
                && is_image(b) =>
        {
            (a, b)
        }
        _ => return None,
    };
    let depthy = |s: &str| s.to_ascii_lowercase().contains("depth");
    Some(if depthy(pair.1) && !depthy(pair.0) {
        (pair.1.clone(), pair.0.clone())
    } else {
        (pair.0.clone(), pair.1.clone())
    })
}

/// The scans of a manifest or association list (see the module docs). Errors name
/// the file and the line.
pub fn read_manifest(file: &Path, defaults: &ScanDefaults) -> Result<Vec<BatchScan>> {
    let text = crate::input_file::read_text_file(file, crate::input_file::MAX_TEXT_BYTES)?;
    let base = file.parent().unwrap_or(Path::new("."));
    let mut found_intrinsics: Option<Option<PathBuf>> = None;
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let at = |msg: String| Error::content(file, format!("line {}: {msg}", k + 1));
        if line.contains('\0') {
            return Err(Error::format(file, format!("line {}: not a path", k + 1)));
        }
        let w = words(line).map_err(at)?;
        if w.is_empty() {
            continue;
        }
        if let Some((depth, color)) = association(&w) {
            let intrinsics = match &defaults.intrinsics {
                Some(p) => p.clone(),
                None => {
                    if found_intrinsics.is_none() {
                        found_intrinsics = Some(find_intrinsics(&[base])?);
                    }
                    found_intrinsics.clone().flatten().ok_or_else(|| {
                        at(
                            "an association of depth and colour needs intrinsics: no camera*.json \
                             or intrinsics* file beside the list; give --intrinsics FILE"
                                .into(),
                        )
                    })?
                }
            };
            let path = base.join(&depth);
            out.push(BatchScan {
                name: depth.trim_start_matches("./").to_string(),
                source: ScanSource::Rgbd {
                    depth: path.clone(),
                    intrinsics,
                    color: Some(base.join(&color)),
                    depth_settings: defaults.depth,
                },
                path,
                request: None,
                settings: None,
            });
            continue;
        }
        if w[0].starts_with("--") {
            return Err(at(format!(
                "starts with the flag {}; a line is PATH [flags]",
                w[0]
            )));
        }
        let flags = parse_flags(&w[1..], base).map_err(at)?;
        out.push(manifest_scan(&w[0], flags, base, defaults).map_err(at)?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn defaults() -> ScanDefaults {
        ScanDefaults {
            has_objects: true,
            ..ScanDefaults::default()
        }
    }

    #[test]
    fn words_quote_and_comment() {
        assert_eq!(
            words(r#""a b.ply" --up 0,0,1 # note"#).unwrap(),
            ["a b.ply", "--up", "0,0,1"]
        );
        assert!(words(r#""open.ply"#).is_err());
        assert!(words("  # only a comment").unwrap().is_empty());
    }

    #[test]
    fn lines_override_the_command_line() {
        let dir = tempfile::tempdir().unwrap();
        let m = dir.path().join("scans.txt");
        std::fs::write(
            &m,
            "# scans\n\nplain.ply\n\"with space.pcd\" --objects book:2 --up 0,-2,0 --units mm\n\
             view.pcd --single-view --voxel 0.03\nd.png --intrinsics cam.json --depth-scale 5000\n\
             depth/0.png color/0.jpg\n",
        )
        .unwrap();
        std::fs::write(dir.path().join("camera.json"), "{}").unwrap();
        let s = read_manifest(&m, &defaults()).unwrap();
        assert_eq!(s.len(), 5);
        assert_eq!(s[0].source, ScanSource::File(dir.path().join("plain.ply")));
        assert!(s[0].request.is_none() && s[0].settings.is_none());
        assert_eq!(s[1].name, "with space.pcd");
        let r = s[1].request.as_ref().unwrap();
        assert_eq!((r[0].category.name(), r[0].count), ("book", 2));
        let st = s[1].settings.as_ref().unwrap();
        assert_eq!(st.config.gravity.up_hint, Some([0.0, -1.0, 0.0]));
        assert_eq!(st.units_scale, Some(0.001));
        let st = s[2].settings.as_ref().unwrap();
        assert_eq!(st.config.single_view, Some([0.0; 3]));
        assert_eq!(st.config.downsample, 0.03);
        match &s[3].source {
            ScanSource::Rgbd {
                intrinsics,
                depth_settings,
                color,
                ..
            } => {
                assert_eq!(intrinsics, &dir.path().join("cam.json"));
                assert_eq!(depth_settings.units_per_metre, Some(5000.0));
                assert!(color.is_none());
            }
            other => panic!("{other:?}"),
        }
        match &s[4].source {
            ScanSource::Rgbd {
                intrinsics, color, ..
            } => {
                assert_eq!(intrinsics, &dir.path().join("camera.json"));
                assert_eq!(
                    color.as_deref(),
                    Some(dir.path().join("color/0.jpg").as_path())
                );
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bad_lines_name_the_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let m = dir.path().join("m.txt");
        let cases = [
            ("a.ply --frobnicate 3\n", "line 1", "not a scan flag"),
            ("\na.ply --up 0,0\n", "line 2", "--up"),
            ("a.ply --voxel\n", "line 1", "needs a value"),
            (
                "a.ply --depth-scale 1000\n",
                "line 1",
                "apply to depth PNGs",
            ),
            ("d.png\n", "line 1", "--intrinsics"),
            ("--objects book\n", "line 1", "PATH [flags]"),
            ("a.ply --objects labtop\n", "line 1", "laptop"),
        ];
        for (text, line, what) in cases {
            std::fs::write(&m, text).unwrap();
            let e = read_manifest(&m, &defaults()).unwrap_err().to_string();
            assert!(
                e.contains("m.txt") && e.contains(line) && e.contains(what),
                "{text}: {e}"
            );
        }
        std::fs::write(&m, "a.ply\n").unwrap();
        let no_objects = ScanDefaults::default();
        let e = read_manifest(&m, &no_objects).unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("--objects"), "{e}");
    }

    #[test]
    fn tum_associations_find_the_depth() {
        let w: Vec<String> = "1.0 rgb/1.png 1.01 depth/1.png"
            .split(' ')
            .map(String::from)
            .collect();
        assert_eq!(
            association(&w),
            Some(("depth/1.png".into(), "rgb/1.png".into()))
        );
        let w: Vec<String> = vec!["a.ply".into(), "b.ply".into()];
        assert_eq!(association(&w), None);
    }
}
