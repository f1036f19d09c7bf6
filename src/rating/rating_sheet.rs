//! The blind rating sheet: one self-contained HTML page per scan (pictures as
//! base64 data URIs, no network, no external files) showing each arrangement under
//! an anonymous letter with a placement table, a "semantically correct?" checkbox per
//! object, an overall 0-5 score per arrangement, a rater-name field and a
//! "Download CSV" button (a Blob download) beside the live CSV text.
//!
//! Blindness: nothing on the page names how an arrangement was made. The tests
//! check that no method name (and no word like "method" or "human") appears in the
//! page outside its image data.

use super::rating_key::KeyObject;
use super::ratings_csv::{RATINGS_COLUMNS, RATINGS_FORMAT};
use crate::placement::Method;
use crate::report::html_escape;
use serde::Serialize;

/// One picture of an arrangement.
#[derive(Debug, Clone)]
pub struct SheetPicture {
    /// What it shows (`seen from above`).
    pub caption: String,
    /// PNG bytes.
    pub png: Vec<u8>,
}

/// One object's row in an arrangement's table.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacementRow {
    /// Display label (`book 2`; instance i shows as i + 1 when a category repeats).
    pub label: String,
    /// `table #2`, or `None` when the object was not placed.
    pub surface: Option<String>,
    /// Bottom of the object above the floor, metres.
    pub elevation: Option<f64>,
}

/// One arrangement as the sheet shows it.
#[derive(Debug, Clone)]
pub struct SheetArrangement {
    /// Its letter (`A`).
    pub letter: String,
    /// Its pictures, in display order.
    pub pictures: Vec<SheetPicture>,
    /// One row per object of [`SheetPage::objects`], same order.
    pub rows: Vec<PlacementRow>,
}

/// A whole sheet.
#[derive(Debug, Clone)]
pub struct SheetPage {
    /// The sheet's name (the scan's file stem): the CSV's `sheet` column.
    pub sheet: String,
    /// The export id: the CSV's `export` column.
    pub export: String,
    /// The objects every arrangement lists, in order.
    pub objects: Vec<KeyObject>,
    /// The arrangements in letter order.
    pub arrangements: Vec<SheetArrangement>,
}

/// How to rate, as the sheet and README.txt say it.
pub const HOW_TO_RATE: &str = "\
How to rate
1. Type your name in the \"Your name\" field.
2. Each arrangement (A, B, C, ...) places the same objects in the same scan. For every
   object, tick \"semantically correct?\" when you would accept its place as a sensible
   one in this scene (the right kind of surface, reachable, facing a sensible way, near the
   objects it is used with). Leave it unticked when it is wrong. An object marked
   \"not placed\" was left out: tick it (\"right to leave out\") when you agree that
   nothing in this scan is a place you would accept for it; leave it unticked when the
   scan has such a place.
3. Give each arrangement an overall score from 0 (senseless) to 5 (as a person would
   arrange it).
4. Press \"Download CSV\" and send the downloaded file back. The CSV text is also shown
   below the button: you may copy it into a file instead.
The letters are shuffled per sheet; judge each arrangement on its own.";

/// The CSV format, as the sheet and README.txt say it.
pub fn csv_format_text() -> String {
    format!(
        "\
CSV format ({RATINGS_FORMAT})
Header line: {}
Then one line per arrangement and object, RFC 4180 quoting (a field with a comma or a
quote is quoted, quotes doubled):
  format    always {RATINGS_FORMAT}
  export    the id of this set of sheets (ratings of another set are refused)
  sheet     the sheet's name (the scan)
  rater     your name
  letter    the arrangement's letter
  object    the object's category (book, laptop, desk_light, ...)
  instance  0-based among objects of the same category (\"book 2\" is instance 1)
  correct   1 when ticked semantically correct, else 0
  score     the arrangement's overall score 0-5, the same on each of its lines; empty
            when not scored",
        RATINGS_COLUMNS.join(",")
    )
}

const CSS: &str = "
body { font-family: sans-serif; margin: 1.5em auto; max-width: 1400px; padding: 0 1em; color: #222; }
h1 { font-size: 1.5em; }
section[data-letter] { border: 1px solid #bbb; border-radius: 6px; padding: 0.5em 1em 1em; margin: 1.5em 0; }
figure { display: inline-block; margin: 0.5em 1em 0.5em 0; vertical-align: top; max-width: calc(50% - 1em); }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #555; }
table { border-collapse: collapse; margin: 0.5em 0; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: left; }
td:nth-child(3) { text-align: right; }
fieldset { border: none; padding: 0; margin: 0.5em 0; }
fieldset label { margin-right: 0.8em; }
pre { background: #f6f6f6; padding: 0.6em; overflow-x: auto; }
#status { color: #a40; margin-left: 1em; }
";

const SCRIPT: &str = r#"
(function () {
  const $ = (id) => document.getElementById(id);
  function field(v) {
    const s = String(v);
    return /[",\r\n]/.test(s) ? '"' + s.replace(/"/g, '""') + '"' : s;
  }
  function rater() { return $('rater').value.replace(/[\r\n]+/g, ' ').trim(); }
  function buildCsv() {
    const lines = [SHEET.columns.join(',')];
    for (const letter of SHEET.letters) {
      const picked = document.querySelector('input[name="score-' + letter + '"]:checked');
      const score = picked ? picked.value : '';
      SHEET.objects.forEach(function (o, k) {
        const box = $('ok-' + letter + '-' + k);
        const correct = box && box.checked && !box.disabled ? 1 : 0;
        lines.push([SHEET.format, SHEET.exportId, SHEET.sheet, rater(), letter,
                    o.category, o.instance, correct, score].map(field).join(','));
      });
    }
    return lines.join('\r\n') + '\r\n';
  }
  function refresh() {
    $('csv').textContent = buildCsv();
    const missing = SHEET.letters.filter(function (l) {
      return !document.querySelector('input[name="score-' + l + '"]:checked');
    });
    $('status').textContent = (rater() ? '' : 'Please type your name. ') +
      (missing.length ? 'Not scored yet: ' + missing.join(', ') + '.' : '');
  }
  document.addEventListener('change', refresh);
  document.addEventListener('input', refresh);
  $('download').addEventListener('click', function () {
    refresh();
    if (!rater()) { $('status').textContent = 'Please type your name before downloading.'; return; }
    const blob = new Blob([buildCsv()], { type: 'text/csv' });
    const a = document.createElement('a');
    const safe = (SHEET.sheet + '-' + rater()).replace(/[^A-Za-z0-9_.-]+/g, '_');
    a.href = URL.createObjectURL(blob);
    a.download = 'ratings-' + safe + '.csv';
    document.body.appendChild(a);
    a.click();
    a.remove();
    $('saved').textContent = 'Saved ' + a.download;
  });
  refresh();
})();
"#;

/// Standard base64 (RFC 4648, with padding).
pub fn base64(bytes: &[u8]) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ABC[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[derive(Serialize)]
struct SheetData<'a> {
    format: &'a str,
    columns: &'a [&'a str],
    #[serde(rename = "exportId")]
    export_id: &'a str,
    sheet: &'a str,
    letters: Vec<&'a str>,
    objects: &'a [KeyObject],
}

/// The sheet's HTML.
pub fn render_sheet(page: &SheetPage) -> String {
    let mut h = String::new();
    let title = format!("Rating sheet: {}", html_escape(&page.sheet));
    h.push_str(&format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>{title}</title>\n<style>{CSS}</style>\n</head>\n<body>\n<h1>{title}</h1>\n"
    ));
    h.push_str(&format!(
        "<p>{} arrangements of the same {} objects in one scan, under shuffled letters. \
         Rate each one: tick the objects placed sensibly and give an overall score.</p>\n",
        page.arrangements.len(),
        page.objects.len()
    ));
    h.push_str(&format!(
        "<section id=\"how\"><pre>{}</pre></section>\n",
        html_escape(HOW_TO_RATE)
    ));
    h.push_str(
        "<p><label>Your name <input id=\"rater\" type=\"text\" size=\"30\" \
         autocomplete=\"name\"></label></p>\n",
    );
    for a in &page.arrangements {
        let l = html_escape(&a.letter);
        h.push_str(&format!(
            "<section data-letter=\"{l}\" id=\"arrangement-{l}\">\n<h2>Arrangement {l}</h2>\n"
        ));
        for p in &a.pictures {
            let cap = html_escape(&p.caption);
            h.push_str(&format!(
                "<figure><img alt=\"Arrangement {l}, {cap}\" src=\"data:image/png;base64,{}\">\
                 <figcaption>{cap}</figcaption></figure>\n",
                base64(&p.png)
            ));
        }
        h.push_str(
            "<table>\n<thead><tr><th>object</th><th>surface</th><th>elevation (m)</th>\
             <th>semantically correct?</th></tr></thead>\n<tbody>\n",
        );
        for (k, row) in a.rows.iter().enumerate() {
            let id = format!("ok-{l}-{k}");
            // An unplaced object is ticked when leaving it out is right.
            let (surface, elev, tick) = match (&row.surface, row.elevation) {
                (Some(s), Some(e)) => (html_escape(s), format!("{e:.2}"), "correct"),
                _ => (
                    "not placed".to_string(),
                    "-".to_string(),
                    "right to leave out",
                ),
            };
            h.push_str(&format!(
                "<tr><td>{}</td><td>{surface}</td><td>{elev}</td>\
                 <td><input type=\"checkbox\" id=\"{id}\" data-letter=\"{l}\" data-row=\"{k}\">\
                 <label for=\"{id}\"> {tick}</label></td></tr>\n",
                html_escape(&row.label)
            ));
        }
        h.push_str("</tbody>\n</table>\n<fieldset><legend>Overall score of ");
        h.push_str(&format!(
            "arrangement {l} (0 = senseless, 5 = as a person would arrange it)</legend>\n"
        ));
        for v in 0..=5 {
            h.push_str(&format!(
                "<label><input type=\"radio\" name=\"score-{l}\" id=\"score-{l}-{v}\" value=\"{v}\"> {v}</label>\n"
            ));
        }
        h.push_str("</fieldset>\n</section>\n");
    }
    h.push_str(
        "<p><button id=\"download\" type=\"button\">Download CSV</button>\
         <span id=\"status\"></span> <span id=\"saved\"></span></p>\n\
         <h2>Your ratings as CSV</h2>\n<pre id=\"csv\"></pre>\n",
    );
    h.push_str(&format!(
        "<details id=\"format\"><summary>CSV format</summary><pre>{}</pre></details>\n",
        html_escape(&csv_format_text())
    ));
    let data = SheetData {
        format: RATINGS_FORMAT,
        columns: &RATINGS_COLUMNS,
        export_id: &page.export,
        sheet: &page.sheet,
        letters: page
            .arrangements
            .iter()
            .map(|a| a.letter.as_str())
            .collect(),
        objects: &page.objects,
    };
    let json = serde_json::to_string(&data)
        .expect("sheet data serialises")
        .replace("</", "<\\/");
    h.push_str(&format!(
        "<script>\nconst SHEET = {json};\n{SCRIPT}</script>\n</body>\n</html>\n"
    ));
    h
}

/// The words a sheet must not contain outside its image data: every method name
/// and the words that would tell how an arrangement was made.
pub fn revealing_words() -> Vec<&'static str> {
    // Method::Human's name is also the plain word "human".
    let mut w: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
    w.extend([
        "method",
        "methods",
        "baseline",
        "humans",
        "skeleton",
        "dirichlet",
        "jiang",
        "Gibbs",
    ]);
    w
}

/// The revealing words (see [`revealing_words`]) found in `html` as whole words,
/// case-insensitive, after removing the base64 image data.
pub fn revealing_words_in(html: &str) -> Vec<String> {
    let mut text = String::with_capacity(html.len());
    let mut rest = html;
    while let Some(i) = rest.find("base64,") {
        text.push_str(&rest[..i]);
        let after = &rest[i + 7..];
        let end = after
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '+' || c == '/' || c == '='))
            .unwrap_or(after.len());
        rest = &after[end..];
    }
    text.push_str(rest);
    let lower = text.to_ascii_lowercase();
    let word_char = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '+';
    let mut found = Vec::new();
    for w in revealing_words() {
        let w = w.to_ascii_lowercase();
        let mut from = 0;
        while let Some(i) = lower[from..].find(&w) {
            let (s, e) = (from + i, from + i + w.len());
            let before = lower[..s].chars().next_back().is_none_or(|c| !word_char(c));
            let after = lower[e..].chars().next().is_none_or(|c| !word_char(c));
            if before && after {
                found.push(w.clone());
                break;
            }
            from = e;
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc_4648_vectors() {
        for (input, out) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(input.as_bytes()), out);
        }
    }

    fn page() -> SheetPage {
        let objects = vec![
            KeyObject {
                category: "book".into(),
                instance: 0,
                name: None,
            },
            KeyObject {
                category: "book".into(),
                instance: 1,
                name: None,
            },
        ];
        let rows = vec![
            PlacementRow {
                label: "book 1".into(),
                surface: Some("table #2".into()),
                elevation: Some(0.731),
            },
            PlacementRow {
                label: "book 2".into(),
                surface: None,
                elevation: None,
            },
        ];
        SheetPage {
            sheet: "office</script>1".into(),
            export: "00ff".into(),
            objects,
            arrangements: ["A", "B"]
                .iter()
                .map(|l| SheetArrangement {
                    letter: l.to_string(),
                    pictures: vec![SheetPicture {
                        caption: "seen from above".into(),
                        png: vec![1, 2, 3, 250],
                    }],
                    rows: rows.clone(),
                })
                .collect(),
        }
    }

    #[test]
    fn the_sheet_has_its_controls_and_reveals_nothing() {
        let html = render_sheet(&page());
        assert!(html.contains("id=\"ok-A-0\"") && html.contains("id=\"ok-B-1\""));
        assert!(html.contains("id=\"score-B-5\""));
        assert!(html.contains("id=\"download\"") && html.contains("new Blob("));
        assert!(html.contains("data:image/png;base64,AQID+g=="));
        assert!(html.contains(">0.73<"));
        // The unplaced object is ticked when leaving it out is right.
        assert!(html.contains(
            "id=\"ok-A-1\" data-letter=\"A\" data-row=\"1\">\
             <label for=\"ok-A-1\"> right to leave out</label>"
        ));
        assert!(html.contains("<label for=\"ok-A-0\"> correct</label>"));
        // The sheet name cannot end the script early.
        assert!(!html.contains("office</script>1"));
        assert_eq!(revealing_words_in(&html), Vec::<String>::new());
        assert_eq!(html.matches("<section data-letter").count(), 2);
    }

    #[test]
    fn revealing_words_are_found_as_words_only() {
        let (dp_obj, fmm, height) = (
            Method::DpObj.name(),
            Method::Fmm.name(),
            Method::Height.name(),
        );
        assert_eq!(
            revealing_words_in(&format!("<p>by {dp_obj}</p>")),
            vec![dp_obj]
        );
        let shouted = format!("<p>{}</p>", fmm.to_uppercase());
        assert_eq!(revealing_words_in(&shouted), vec![fmm]);
        assert_eq!(revealing_words_in("Height: 2"), vec![height]);
        // Inside image data or inside longer words: not found.
        assert!(
            revealing_words_in("src=\"data:image/png;base64,fmm+dp/open=\" openly roomy")
                .is_empty()
        );
    }
}
