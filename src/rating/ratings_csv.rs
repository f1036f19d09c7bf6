//! Rating CSVs, as a rating sheet's "Download CSV" button saves them (format in the
//! [`crate::rating`] module doc): parsing with line-numbered errors, and the checks
//! against the export's key.

use super::rating_key::RatingKey;
use crate::{Error, Result};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The value of every row's `format` column.
pub const RATINGS_FORMAT: &str = "place-cloud/ratings@1";
/// The header line's columns.
pub const RATINGS_COLUMNS: [&str; 9] = [
    "format", "export", "sheet", "rater", "letter", "object", "instance", "correct", "score",
];

/// One CSV row: one rater's label of one object of one arrangement.
#[derive(Debug, Clone, PartialEq)]
pub struct Rating {
    /// The export's id.
    pub export: String,
    /// The sheet (scan) name.
    pub sheet: String,
    /// Who rated.
    pub rater: String,
    /// The arrangement's letter.
    pub letter: String,
    /// The object's category name.
    pub object: String,
    /// Its 0-based instance.
    pub instance: usize,
    /// Rated semantically correct.
    pub correct: bool,
    /// The arrangement's overall score 0-5, `None` when not given.
    pub score: Option<u8>,
    /// 1-based line in its file.
    pub line: usize,
}

/// The ratings of one file.
#[derive(Debug, Clone)]
pub struct RatingsFile {
    /// The file.
    pub path: PathBuf,
    /// Its rows.
    pub ratings: Vec<Rating>,
}

/// The text's records with the line each starts on: split at line ends (LF or
/// CRLF) outside quoted fields, so a quoted field may hold a line break, as
/// [`csv_field`] writes one.
fn csv_records(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let (mut cur, mut start, mut line, mut quoted) = (String::new(), 1, 1, false);
    for ch in text.chars() {
        match ch {
            '"' => quoted = !quoted,
            '\n' if !quoted => {
                if cur.ends_with('\r') {
                    cur.pop();
                }
                out.push((start, std::mem::take(&mut cur)));
                line += 1;
                start = line;
                continue;
            }
            '\n' => line += 1,
            _ => {}
        }
        cur.push(ch);
    }
    if !cur.is_empty() {
        out.push((start, cur));
    }
    out
}

/// Splits one CSV record (RFC 4180 quoting: `"a ""b"", c"` is one field).
fn split_csv_line(line: &str) -> std::result::Result<Vec<String>, String> {
    let mut fields = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    let mut at_start = true;
    while let Some(c) = chars.next() {
        if quoted {
            if c == '"' {
                if chars.peek() == Some(&'"') {
                    chars.next();
                    cur.push('"');
                } else {
                    quoted = false;
                }
            } else {
                cur.push(c);
            }
        } else if c == '"' && at_start {
            quoted = true;
            at_start = false;
        } else if c == '"' {
            return Err("a quote inside an unquoted field".into());
        } else if c == ',' {
            fields.push(std::mem::take(&mut cur));
            at_start = true;
        } else {
            cur.push(c);
            at_start = false;
        }
    }
    if quoted {
        return Err("an unterminated quoted field".into());
    }
    fields.push(cur);
    Ok(fields)
}

/// Quotes a CSV field when it needs it.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Parses a ratings CSV's text; errors name `path` and the line.
pub fn parse_ratings(path: &Path, text: &str) -> Result<RatingsFile> {
    let bad = |line: usize, what: String| Error::format(path, format!("line {line}: {what}"));
    let records = csv_records(text.trim_start_matches('\u{feff}'));
    let mut lines = records
        .iter()
        .map(|(n, l)| (*n, l.as_str()))
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((n, header)) = lines.next() else {
        return Err(Error::format(path, "empty: no header line"));
    };
    let header = split_csv_line(header).map_err(|e| bad(n, e))?;
    if header
        .iter()
        .map(|h| h.trim())
        .ne(RATINGS_COLUMNS.iter().copied())
    {
        return Err(bad(
            n,
            format!(
                "header {:?}, expected {:?} (a CSV saved by a rating sheet's Download CSV button)",
                header.join(","),
                RATINGS_COLUMNS.join(",")
            ),
        ));
    }
    let mut ratings = Vec::new();
    for (n, line) in lines {
        let f = split_csv_line(line).map_err(|e| bad(n, e))?;
        if f.len() != RATINGS_COLUMNS.len() {
            return Err(bad(
                n,
                format!("{} fields, expected {}", f.len(), RATINGS_COLUMNS.len()),
            ));
        }
        let f: Vec<&str> = f.iter().map(|s| s.trim()).collect();
        if f[0] != RATINGS_FORMAT {
            return Err(bad(
                n,
                format!("format {:?}, expected {RATINGS_FORMAT:?}", f[0]),
            ));
        }
        for (k, name) in [
            (1, "export"),
            (2, "sheet"),
            (3, "rater"),
            (4, "letter"),
            (5, "object"),
        ] {
            if f[k].is_empty() {
                return Err(bad(n, format!("empty {name}")));
            }
        }
        let instance = f[6].parse::<usize>().map_err(|_| {
            bad(
                n,
                format!("instance {:?} is not a count 0, 1, 2, ...", f[6]),
            )
        })?;
        let correct = match f[7] {
            "0" => false,
            "1" => true,
            other => return Err(bad(n, format!("correct {other:?}, expected 0 or 1"))),
        };
        let score = match f[8] {
            "" => None,
            s => match s.parse::<u8>() {
                Ok(v) if v <= 5 => Some(v),
                _ => {
                    return Err(bad(
                        n,
                        format!("score {s:?}, expected 0 to 5 or empty (not scored)"),
                    ))
                }
            },
        };
        ratings.push(Rating {
            export: f[1].into(),
            sheet: f[2].into(),
            rater: f[3].into(),
            letter: f[4].into(),
            object: f[5].into(),
            instance,
            correct,
            score,
            line: n,
        });
    }
    if ratings.is_empty() {
        return Err(Error::content(path, "no ratings: only a header line"));
    }
    Ok(RatingsFile {
        path: path.to_path_buf(),
        ratings,
    })
}

/// Reads and parses a ratings CSV.
pub fn read_ratings(path: &Path) -> Result<RatingsFile> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_ratings(path, &text)
}

/// Checks a file against the key: the export id, every sheet, letter and object
/// known; per sheet and rater, every letter's every object rated exactly once and
/// one score per letter.
pub fn check_against_key(file: &RatingsFile, key: &RatingKey) -> Result<()> {
    let path = &file.path;
    let bad = |line: usize, what: String| Error::content(path, format!("line {line}: {what}"));
    // (sheet, rater, letter, object, instance) -> line
    let mut seen: BTreeMap<(&str, &str, &str, &str, usize), usize> = BTreeMap::new();
    let mut scores: BTreeMap<(&str, &str, &str), (Option<u8>, usize)> = BTreeMap::new();
    for r in &file.ratings {
        if r.export != key.export {
            return Err(bad(
                r.line,
                format!(
                    "export {} is not this key's ({}): these ratings belong to another \
                     `rate export` (other seed, scans, objects or methods)",
                    r.export, key.export
                ),
            ));
        }
        let sheet = key
            .sheet(&r.sheet)
            .ok_or_else(|| bad(r.line, format!("sheet {:?} is not in the key", r.sheet)))?;
        if !sheet.letters.iter().any(|l| l.letter == r.letter) {
            return Err(bad(
                r.line,
                format!(
                    "sheet {}: no arrangement {:?} in the key",
                    r.sheet, r.letter
                ),
            ));
        }
        if !sheet
            .objects
            .iter()
            .any(|o| o.category == r.object && o.instance == r.instance)
        {
            return Err(bad(
                r.line,
                format!(
                    "sheet {}: object {} instance {} is not on the sheet",
                    r.sheet, r.object, r.instance
                ),
            ));
        }
        let k = (
            r.sheet.as_str(),
            r.rater.as_str(),
            r.letter.as_str(),
            r.object.as_str(),
            r.instance,
        );
        if let Some(first) = seen.insert(k, r.line) {
            return Err(bad(
                r.line,
                format!(
                    "rater {} rated sheet {} arrangement {} object {} {} twice (also line {first})",
                    r.rater, r.sheet, r.letter, r.object, r.instance
                ),
            ));
        }
        let sk = (r.sheet.as_str(), r.rater.as_str(), r.letter.as_str());
        match scores.get(&sk) {
            Some((s, first)) if *s != r.score => {
                return Err(bad(
                    r.line,
                    format!(
                        "sheet {} arrangement {}: score {:?} differs from line {first}'s {:?}",
                        r.sheet, r.letter, r.score, s
                    ),
                ))
            }
            Some(_) => {}
            None => {
                scores.insert(sk, (r.score, r.line));
            }
        }
    }
    // Completeness per (sheet, rater).
    let pairs: BTreeSet<(&str, &str)> = seen.keys().map(|k| (k.0, k.1)).collect();
    for (sheet_name, rater) in pairs {
        let sheet = key.sheet(sheet_name).expect("checked above");
        for l in &sheet.letters {
            for o in &sheet.objects {
                let k = (
                    sheet_name,
                    rater,
                    l.letter.as_str(),
                    o.category.as_str(),
                    o.instance,
                );
                if !seen.contains_key(&k) {
                    return Err(Error::content(
                        path,
                        format!(
                            "rater {rater} on sheet {sheet_name}: no row for arrangement {} \
                             object {} {} (a sheet's CSV has one row per arrangement and object)",
                            l.letter, o.category, o.instance
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "format,export,sheet,rater,letter,object,instance,correct,score\n";

    #[test]
    fn quoted_fields_split_like_rfc_4180() {
        assert_eq!(
            split_csv_line(r#"a,"b, ""c""",,d"#).unwrap(),
            vec!["a", "b, \"c\"", "", "d"]
        );
        assert!(split_csv_line(r#""open"#).is_err());
        assert!(split_csv_line(r#"a"b"#).is_err());
        let s = "Smith, \"Jo\"";
        assert_eq!(split_csv_line(&csv_field(s)).unwrap(), vec![s]);
        // Whole records too: a quoted line break stays inside its field.
        let name = "Ana \"K.\"\nLab 2";
        let text = format!("{},b\r\nc,d\n", csv_field(name));
        let records = csv_records(&text);
        assert_eq!(records.len(), 2, "{text:?}");
        assert_eq!(split_csv_line(&records[0].1).unwrap(), vec![name, "b"]);
        // The second record starts on line 3: the first spans two.
        assert_eq!(records[1], (3, "c,d".to_string()));
    }

    #[test]
    fn rows_parse_and_bad_rows_name_their_line() {
        let p = Path::new("r.csv");
        let ok = format!(
            "{HEAD}place-cloud/ratings@1,ab,office1,\"Lee, K\",A,book,1,1,4\r\n\n\
             place-cloud/ratings@1,ab,office1,\"Lee, K\",B,book,1,0,\n"
        );
        let f = parse_ratings(p, &ok).unwrap();
        assert_eq!(f.ratings.len(), 2);
        assert_eq!(f.ratings[0].rater, "Lee, K");
        assert_eq!(f.ratings[0].score, Some(4));
        assert!(f.ratings[0].correct);
        assert_eq!(f.ratings[1].score, None);
        assert_eq!(f.ratings[1].line, 4);
        // A rater's name with a line break, quoted as csv_field writes it, reads back.
        let two = format!(
            "{HEAD}place-cloud/ratings@1,ab,office1,{},A,book,0,1,4\n\
             place-cloud/ratings@1,ab,office1,x,B,book,0,2,4\n",
            csv_field("Lee\nK")
        );
        let e = parse_ratings(p, &two).unwrap_err().to_string();
        assert!(e.contains("line 4: correct"), "{e}");
        let one = two.lines().take(3).collect::<Vec<_>>().join("\n");
        assert_eq!(parse_ratings(p, &one).unwrap().ratings[0].rater, "Lee\nK");
        for (row, needle) in [
            (
                "place-cloud/ratings@1,ab,office1,x,A,book,0,2,4",
                "line 2: correct",
            ),
            (
                "place-cloud/ratings@1,ab,office1,x,A,book,0,1,6",
                "line 2: score",
            ),
            (
                "place-cloud/ratings@1,ab,office1,x,A,book,-1,1,3",
                "line 2: instance",
            ),
            (
                "place-cloud/ratings@1,ab,office1,,A,book,0,1,3",
                "line 2: empty rater",
            ),
            (
                "place-cloud/ratings@2,ab,office1,x,A,book,0,1,3",
                "line 2: format",
            ),
            (
                "place-cloud/ratings@1,ab,office1,x,A,book,0,1",
                "line 2: 8 fields",
            ),
        ] {
            let e = parse_ratings(p, &format!("{HEAD}{row}\n"))
                .unwrap_err()
                .to_string();
            assert!(e.contains("r.csv") && e.contains(needle), "{e}");
        }
        let e = parse_ratings(p, "sheet,rater\n").unwrap_err().to_string();
        assert!(e.contains("line 1: header"), "{e}");
        assert!(parse_ratings(p, "").is_err());
        assert!(parse_ratings(p, HEAD).is_err());
    }
}
