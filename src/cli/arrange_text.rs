//! The human form of `arrangement.json`: one row per object with its surface,
//! position, yaw, the imagined person who explains it, the
//! sampler's share of samples there and the place's absolute plausibility.

use place_cloud::report::ArrangementReport;
use std::fmt::Write;
use std::path::Path;

fn kind_name<T: serde::Serialize>(kind: &T) -> String {
    serde_json::to_value(kind)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// What a folder holds, in words: `arrangement.json, arrangement.ply, index.html
/// and 6 pictures` (PNGs counted, the other files named).
fn written(files: &[String]) -> String {
    let pngs = files.iter().filter(|f| f.ends_with(".png")).count();
    let mut parts: Vec<String> = files
        .iter()
        .filter(|f| !f.ends_with(".png"))
        .cloned()
        .collect();
    match pngs {
        0 => {}
        1 => parts.push("1 picture".into()),
        n => parts.push(format!("{n} pictures")),
    }
    match parts.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} and {last}", rest.join(", ")),
        Some((last, _)) => last.clone(),
        None => "nothing".into(),
    }
}

/// Renders the report for a terminal. `out` is the `--out` folder with the files
/// written in it, when given.
pub fn render(r: &ArrangementReport, out: Option<(&Path, &[String])>) -> String {
    let mut s = String::new();
    let placed = r.objects.iter().filter(|o| o.placed).count();
    let _ = writeln!(
        s,
        "{}: {placed} of {} objects placed by {} (seed {}, model {}); {} surfaces, {} candidate poses",
        r.scan.path,
        r.objects.len(),
        r.method,
        r.seed,
        r.model,
        r.scene.surfaces.len(),
        r.pose_candidates
    );
    let _ = writeln!(
        s,
        "  {:<14} {:<17} {:>21} {:>5}  {:<38} {:>5} {:>6}",
        "object", "surface", "position x, y, z (m)", "yaw°", "explained by", "share", "plaus."
    );
    for o in &r.objects {
        let name = format!(
            "{} {}",
            o.name.as_deref().unwrap_or(&o.category),
            o.instance
        );
        if !o.placed {
            let _ = writeln!(
                s,
                "  {:<14} unplaced: {}",
                name,
                o.reason.as_deref().unwrap_or("no reason given")
            );
            continue;
        }
        let surface = o
            .surface
            .and_then(|id| r.scene.surfaces.iter().find(|x| x.id == id))
            .map(|x| format!("{} {} {:.2} m", x.id, kind_name(&x.furniture), x.height))
            .unwrap_or_default();
        let p = o.position.unwrap_or_default();
        let yaw = o.yaw.unwrap_or(0.0).to_degrees().rem_euclid(360.0);
        let human = o
            .human
            .as_ref()
            .map(|h| {
                let d = ((p[0] - h.root[0]).powi(2) + (p[1] - h.root[1]).powi(2)).sqrt();
                format!(
                    "{} {}, {:.1} m away",
                    h.kind.replace('_', " "),
                    h.activity,
                    d
                )
            })
            .unwrap_or_else(|| "-".into());
        let _ = writeln!(
            s,
            "  {:<14} {:<17} {:>6.2} {:>6.2} {:>6.2} {:>5.0}  {:<38} {:>5.2} {:>6}",
            name,
            surface,
            p[0] + 0.0,
            p[1] + 0.0,
            p[2] + 0.0,
            yaw,
            human,
            o.sample_share.unwrap_or(0.0),
            o.plausibility
                .map(|p| format!("{:.0} %", p * 100.0))
                .unwrap_or_else(|| "-".into())
        );
    }
    let total: f64 = r.timings_ms.total();
    let _ = writeln!(s, "  took {:.2} s", total / 1e3);
    if let Some((dir, files)) = out {
        let _ = writeln!(
            s,
            "  wrote {}: {}; open {}",
            dir.display(),
            written(files),
            dir.join("index.html").display()
        );
    }
    for w in &r.warnings {
        let _ = writeln!(s, "  warning: {w}");
    }
    s
}
