//! Rating CSVs, as a rating sheet's "Download CSV" button saves them (format in the
//! [`crate::rating`] module doc): parsing with line-numbered errors (the records read
//! by [`crate::csv_text`], on the csv crate), and the checks against the export's key.

use super::rating_key::RatingKey;
use crate::csv_text::{self, Record};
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

/// Parses a ratings CSV's text; errors name `path` and the line.
pub fn parse_ratings(path: &Path, text: &str) -> Result<RatingsFile> {
    let bad = |line: usize, what: String| Error::format(path, format!("line {line}: {what}"));
    let mut records = csv_text::records(text).map(|r| r.map_err(|e| bad(e.line, e.what)));
    let Some(first) = records.next() else {
        return Err(Error::format(path, "empty: no header line"));
    };
    let Record {
        line: n,
        fields: header,
    } = first?;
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
    for record in records {
        let Record { line: n, fields: f } = record?;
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

    /// A rating row, line 0 (set by [`write_ratings`]).
    fn rating(
        rater: &str,
        sheet: &str,
        letter: &str,
        instance: usize,
        score: Option<u8>,
    ) -> Rating {
        Rating {
            export: "3f9c2a7d0b1e4c55".into(),
            sheet: sheet.into(),
            rater: rater.into(),
            letter: letter.into(),
            object: "book".into(),
            instance,
            correct: instance.is_multiple_of(2),
            score,
            line: 0,
        }
    }

    /// The CSV text of `rows` under the header, written by the csv crate with `\n` or,
    /// as a rating sheet's Download CSV button writes them, `\r\n` line ends; each
    /// row's `line` set to the line its record starts on.
    fn write_ratings(rows: &mut [Rating], crlf: bool) -> String {
        let record = |r: &Rating| {
            vec![
                RATINGS_FORMAT.to_string(),
                r.export.clone(),
                r.sheet.clone(),
                r.rater.clone(),
                r.letter.clone(),
                r.object.clone(),
                r.instance.to_string(),
                u8::from(r.correct).to_string(),
                r.score.map_or(String::new(), |s| s.to_string()),
            ]
        };
        let one = |fields: Vec<String>| {
            if crlf {
                let mut w = csv::WriterBuilder::new()
                    .terminator(csv::Terminator::CRLF)
                    .from_writer(Vec::new());
                w.write_record(&fields).unwrap();
                String::from_utf8(w.into_inner().unwrap()).unwrap()
            } else {
                csv_text::to_text([fields])
            }
        };
        let mut text = one(RATINGS_COLUMNS.map(String::from).to_vec());
        for r in rows.iter_mut() {
            r.line = 1 + text.matches('\n').count();
            text.push_str(&one(record(r)));
        }
        text
    }

    #[test]
    fn ratings_written_as_csv_read_back_quoted_line_breaks_included() {
        let p = Path::new("r.csv");
        let mut rows = vec![
            rating("Lee, K", "office1", "A", 0, Some(4)),
            rating("Ana \"K.\"\nLab 2", "office1", "A", 1, Some(4)),
            rating("O'Neil\r\n\"the\" rater,\n", "office, 2", "B", 0, None),
            rating("cr\ronly", "\"quoted\"", "B", 1, Some(0)),
            rating("plain", "office1", "C", 2, Some(5)),
        ];
        for crlf in [false, true] {
            let text = write_ratings(&mut rows, crlf);
            assert!(text.contains("\"Ana \"\"K.\"\"\nLab 2\""), "{text:?}");
            let back = parse_ratings(p, &text).unwrap();
            // Fields are read trimmed: the third rater's name loses its last line break.
            let mut want = rows.clone();
            want[2].rater = "O'Neil\r\n\"the\" rater,".into();
            assert_eq!(back.ratings, want, "{text:?}");
            assert_eq!(
                back.ratings.iter().map(|r| r.line).collect::<Vec<_>>(),
                [2, 3, 5, 8, 9]
            );
        }
    }

    proptest::proptest! {
        #[test]
        fn any_names_read_back(
            names in proptest::collection::vec("[a-c,\" \n\r\t']{0,5}x[a-c,\" \n\r\t']{0,5}", 3),
            crlf: bool,
        ) {
            let mut rows = vec![
                rating(&names[0], &names[1], "A", 0, Some(3)),
                rating(&names[0], &names[1], &names[2], 7, None),
            ];
            let text = write_ratings(&mut rows, crlf);
            let back = parse_ratings(Path::new("r.csv"), &text).unwrap();
            for r in &mut rows {
                r.sheet = r.sheet.trim().into();
                r.rater = r.rater.trim().into();
                r.letter = r.letter.trim().into();
            }
            proptest::prop_assert_eq!(back.ratings, rows);
        }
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
        // A rater's name with a line break, quoted, reads back; the next line is 4.
        let two = format!(
            "{HEAD}place-cloud/ratings@1,ab,office1,\"Lee\nK\",A,book,0,1,4\n\
             place-cloud/ratings@1,ab,office1,x,B,book,0,2,4\n"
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
            (
                "place-cloud/ratings@1,ab,office1,x\"y,A,book,0,1,3",
                "line 2: a quote inside an unquoted field",
            ),
            (
                "place-cloud/ratings@1,ab,office1,\"x,A,book,0,1,3",
                "line 2: an unterminated quoted field",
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
