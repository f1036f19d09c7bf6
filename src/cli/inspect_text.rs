//! The human form of the `inspect` report: the same facts as `--json`, as aligned text.

use place_cloud::report::InspectReport;
use std::fmt::Write;
use std::path::Path;

fn headroom(v: Option<f64>) -> String {
    v.map(|h| format!("{h:.2}"))
        .unwrap_or_else(|| "open".into())
}

/// Rounds away a negative zero so `-0.000` prints as `0.000`.
fn tidy(x: f64, decimals: i32) -> f64 {
    let q = 10f64.powi(decimals);
    (x * q).round() / q + 0.0
}

fn kind_name<T: serde::Serialize>(kind: &T) -> String {
    serde_json::to_value(kind)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// Renders the report for a terminal. `out` is the `--out` folder, when given.
pub fn render(r: &InspectReport, out: Option<&Path>) -> String {
    let mut s = String::new();
    let scan = &r.scan;
    let layout = match scan.image {
        Some([w, h]) => format!("organised {w}x{h}"),
        None => "unorganised".into(),
    };
    let _ = writeln!(s, "scan      {} ({}, {layout})", scan.path, scan.format);
    let _ = writeln!(
        s,
        "          {} points read of {} declared ({} invalid dropped); {} after down-sampling and outlier removal{}",
        scan.points,
        scan.points_declared,
        scan.invalid_dropped,
        scan.points_preprocessed,
        if scan.units_scale != 1.0 {
            format!("; coordinates scaled by {}", scan.units_scale)
        } else {
            String::new()
        }
    );

    let f = &r.frame;
    let source = match f.up_source.as_str() {
        "floor" => "the floor plane",
        "table_fallback" => "the dominant horizontal plane (no floor seen)",
        "hint" => "--up",
        other => other,
    };
    let _ = writeln!(
        s,
        "frame     up from {source}, confidence {:.2}; seed {}",
        f.confidence, r.seed
    );
    let m = &r.scene.canonical_from_sensor;
    for row in 0..4 {
        let label = if row == 0 {
            "canonical_from_sensor"
        } else {
            ""
        };
        let _ = writeln!(
            s,
            "          {label:<22}{:>9.4} {:>9.4} {:>9.4} {:>9.4}",
            m[row * 4],
            m[row * 4 + 1],
            m[row * 4 + 2],
            m[row * 4 + 3]
        );
    }
    let fl = &r.scene.floor;
    let n = fl.normal_sensor;
    let _ = writeln!(
        s,
        "floor     sensor {:.3} m above the floor; floor normal in the sensor frame ({:+.3}, {:+.3}, {:+.3}); {} inlier points",
        fl.sensor_height, n[0], n[1], n[2], f.floor_inliers
    );

    let _ = writeln!(s, "surfaces  {}", r.scene.surfaces.len());
    if !r.scene.surfaces.is_empty() {
        let _ = writeln!(
            s,
            "  {:>3}  {:<10} {:>8} {:>9} {:>8} {:>8} {:>6} {:>7}  is (sure)",
            "id", "kind", "height", "area", "headroom", "(m)", "open", "points"
        );
        let _ = writeln!(
            s,
            "  {:>3}  {:<10} {:>8} {:>9} {:>8} {:>8} {:>6}",
            "", "", "m", "m²", "min", "median", "%"
        );
    }
    for sf in &r.scene.surfaces {
        let _ = writeln!(
            s,
            "  {:>3}  {:<10} {:>8.3} {:>9.3} {:>8} {:>8} {:>6.0} {:>7}  {} ({:.2})",
            sf.id,
            kind_name(&sf.kind),
            tidy(sf.height, 3),
            tidy(sf.area, 3),
            headroom(sf.headroom.min),
            headroom(sf.headroom.median),
            sf.headroom.open_share * 100.0,
            sf.support_points,
            kind_name(&sf.furniture),
            sf.furniture_confidence
        );
    }

    if !r.candidates.is_empty() {
        let _ = writeln!(
            s,
            "candidates  feasible placements (positions x yaws) per surface"
        );
        let mut head = format!("  {:<12} {:>3} {:>8}", "category", "n", "total");
        for sf in &r.scene.surfaces {
            let _ = write!(head, " {:>7}", format!("s{}", sf.id));
        }
        let _ = writeln!(s, "{head}");
        for c in &r.candidates {
            let mut line = format!("  {:<12} {:>3} {:>8}", c.category, c.count, c.total);
            for pc in &c.per_surface {
                let _ = write!(line, " {:>7}", pc.count);
            }
            let _ = writeln!(s, "{line}");
        }
        let none: Vec<&str> = r
            .candidates
            .iter()
            .filter(|c| c.total == 0)
            .map(|c| c.category.as_str())
            .collect();
        if !none.is_empty() {
            let _ = writeln!(s, "  no feasible placement for: {}", none.join(", "));
        }
    }

    if !r.warnings.is_empty() {
        let _ = writeln!(s, "warnings");
        for w in &r.warnings {
            let _ = writeln!(s, "  - {w}");
        }
    }
    let parts: Vec<String> = r
        .timings_ms
        .0
        .iter()
        .map(|(k, v)| format!("{k} {v:.0}"))
        .collect();
    let _ = writeln!(
        s,
        "timings   {} ms; total {:.0} ms",
        parts.join(", "),
        r.timings_ms.total()
    );
    if let Some(dir) = out {
        let _ = writeln!(
            s,
            "wrote     {} and {}",
            dir.join("surfaces.ply").display(),
            dir.join("inspect.json").display()
        );
    }
    s
}
