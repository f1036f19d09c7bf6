//! `index.html`: a self-contained page beside `arrangement.json` for people: the
//! placement table (object, surface, position, yaw, the explaining person,
//! confidence; unplaced objects with their reason), the warnings, and the pictures
//! (relative links to the PNGs beside it). No scripts, no external resources; every
//! string from the scan or the request is HTML-escaped.

use super::ArrangementReport;

/// The page's file name.
pub const INDEX_FILE: &str = "index.html";

/// `s` with `&`, `<`, `>`, `"` and `'` escaped for HTML text and attribute values.
pub fn html_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A caption for a picture file of the main job.
pub fn picture_caption(file: &str) -> String {
    let stem = file.strip_suffix(".png").unwrap_or(file);
    match stem {
        "topdown" => "Top-down view: the scan coloured by height, the surfaces dashed, the placed \
                      objects as boxes (tick = front) and the people who explain them."
            .into(),
        "perspective" => "Perspective view: the placed objects as boxes (hidden edges dashed) and \
                          the explaining people as stick figures."
            .into(),
        "poses_heatmap" => "Where the imagined people were: density of the sampled poses' pelvis \
                            positions, weighted by the object samples they explained; the most \
                            used poses drawn."
            .into(),
        "potential" => "The learned potential Psi (Eq. 1) around the most used pose, per \
                        category: where the model expects each object relative to the person."
            .into(),
        s => match s.strip_prefix("heatmap_") {
            Some(obj) => format!(
                "Placement distribution of the {} over the surfaces (the chosen box outlined).",
                obj.replace('_', " ")
            ),
            None => s.to_string(),
        },
    }
}

/// The page for `report`, showing `pictures` (file names beside it, in order).
pub fn index_html(report: &ArrangementReport, pictures: &[String]) -> String {
    let e = html_escape;
    let mut h = String::new();
    let placed = report.objects.iter().filter(|o| o.placed).count();
    let title = format!(
        "{}: {placed} of {} objects placed by {}",
        std::path::Path::new(&report.scan.path)
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| report.scan.path.clone()),
        report.objects.len(),
        report.method
    );
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str(&format!("<title>{}</title>\n", e(&title)));
    h.push_str(
        "<style>\nbody{font-family:sans-serif;margin:1.5em;color:#222;background:#faf9f6}\n\
         table{border-collapse:collapse;margin:1em 0}\n\
         th,td{border:1px solid #ccc;padding:0.3em 0.6em;text-align:left}\n\
         th{background:#eee}\ntd.num{text-align:right;font-variant-numeric:tabular-nums}\n\
         tr.unplaced td{color:#a00}\nfigure{margin:1.5em 0}\n\
         img{max-width:100%;border:1px solid #ddd}\nfigcaption{color:#555}\n\
         .warn{background:#fff4d6;border:1px solid #e0c070;padding:0.5em 1em}\n</style>\n",
    );
    h.push_str("</head>\n<body>\n");
    h.push_str(&format!("<h1>{}</h1>\n", e(&title)));
    h.push_str(&format!(
        "<p>Method <b>{}</b>, seed {}, model {}; {} candidate poses. Positions are the box's \
         bottom centre in the canonical frame (z up, floor at z = 0), metres; yaw about +z, \
         the box's front along its local +y. The full result is in \
         <a href=\"arrangement.json\">arrangement.json</a>.</p>\n",
        e(&report.method),
        report.seed,
        e(&report.model),
        report.pose_candidates
    ));
    h.push_str(
        "<h2>Placements</h2>\n<table id=\"placements\">\n<tr><th>object</th>\
        <th>surface</th><th>position x, y, z (m)</th><th>yaw (°)</th>\
        <th>explained by</th><th>sample share</th><th>plausibility</th></tr>\n",
    );
    let labels = super::arrangement_json::object_labels(&report.objects);
    for (o, name) in report.objects.iter().zip(labels) {
        if !o.placed {
            h.push_str(&format!(
                "<tr class=\"unplaced\"><td>{}</td><td colspan=\"5\">not placed: {}</td></tr>\n",
                e(&name),
                e(o.reason.as_deref().unwrap_or("no reason given"))
            ));
            continue;
        }
        let surface = o
            .surface
            .map(
                |id| match report.scene.surfaces.iter().find(|s| s.id == id) {
                    Some(s) => {
                        let kind = serde_json::to_value(s.kind)
                            .ok()
                            .and_then(|v| v.as_str().map(str::to_string))
                            .unwrap_or_default();
                        format!("{id} {} {:.2} m", kind.replace('_', " "), s.height)
                    }
                    None => id.to_string(),
                },
            )
            .unwrap_or_default();
        let pos = o
            .position
            .map(|p| format!("{:.2}, {:.2}, {:.2}", p[0], p[1], p[2]))
            .unwrap_or_default();
        let yaw = o
            .yaw
            .map(|y| format!("{:.0}", y.to_degrees().rem_euclid(360.0)))
            .unwrap_or_default();
        let human = o
            .human
            .as_ref()
            .map(|hu| {
                let share = hu
                    .share
                    .map(|s| format!(" ({:.0}% of its samples)", 100.0 * s))
                    .unwrap_or_default();
                format!("{}, {}{share}", hu.kind.replace('_', " "), hu.activity)
            })
            .unwrap_or_else(|| "—".into());
        let conf = o
            .sample_share
            .map(|c| format!("{c:.2}"))
            .unwrap_or_default();
        let plaus = o
            .plausibility
            .map(|p| format!("{:.0} %", p * 100.0))
            .unwrap_or_else(|| "—".into());
        h.push_str(&format!(
            "<tr><td>{}</td><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>\
             <td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td></tr>\n",
            e(&name),
            e(&surface),
            e(&pos),
            e(&yaw),
            e(&human),
            e(&conf),
            e(&plaus)
        ));
    }
    h.push_str("</table>\n");
    h.push_str("<h2>Warnings</h2>\n");
    if report.warnings.is_empty() {
        h.push_str("<p>None.</p>\n");
    } else {
        h.push_str("<ul class=\"warn\">\n");
        for w in &report.warnings {
            h.push_str(&format!("<li>{}</li>\n", e(w)));
        }
        h.push_str("</ul>\n");
    }
    if !pictures.is_empty() {
        h.push_str("<h2>Pictures</h2>\n");
    }
    for p in pictures {
        h.push_str(&format!(
            "<figure><a href=\"{0}\"><img src=\"{0}\" alt=\"{1}\"></a>\
             <figcaption>{1} <code>{0}</code></figcaption></figure>\n",
            e(p),
            e(&picture_caption(p))
        ));
    }
    h.push_str("</body>\n</html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup_and_quotes() {
        assert_eq!(
            html_escape("<a href=\"x\">'&'</a>"),
            "&lt;a href=&quot;x&quot;&gt;&#39;&amp;&#39;&lt;/a&gt;"
        );
        assert_eq!(html_escape("plain text"), "plain text");
    }
}
