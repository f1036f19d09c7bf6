//! CSV text as this program writes and reads it, on the [`csv`] crate.
//!
//! Writing ([`to_text`]): a field is quoted only when it holds a comma, a quote or a
//! line break (`\n` or `\r`), quotes doubled (RFC 4180); records end with `\n`. A
//! record of one empty field is written `""` (an empty line would read as no record);
//! every other field is written as is, spaces included.
//!
//! Reading ([`records`]): records end at a `\n` (or `\r\n`) outside quotes, so a
//! quoted field may hold a line break; lines holding only whitespace are skipped; each
//! record knows the 1-based line it starts on; byte-order marks at the start of the
//! text are skipped. Stricter than the csv crate's own
//! reading: a quote that does not open a field (`a"b`, or text after a closing quote
//! followed by another quote) and a quoted field left open at the end are errors, not
//! text, so that a hand-edited file with a broken quote is refused at its line instead
//! of read as other values.

use csv::{QuoteStyle, Terminator};

/// A CSV writer of this program's dialect (see the module doc) into `w`; records may
/// differ in length.
pub fn writer<W: std::io::Write>(w: W) -> csv::Writer<W> {
    csv::WriterBuilder::new()
        .quote_style(QuoteStyle::Necessary)
        .terminator(Terminator::Any(b'\n'))
        .flexible(true)
        .from_writer(w)
}

/// The CSV text of `records` (one iterator of fields per record), as [`writer`]
/// writes it.
pub fn to_text<R, F>(records: impl IntoIterator<Item = R>) -> String
where
    R: IntoIterator<Item = F>,
    F: AsRef<[u8]>,
{
    let mut w = writer(Vec::new());
    for record in records {
        // Writing into memory cannot fail: the writer is flexible and a Vec takes
        // every byte.
        w.write_record(record).expect("CSV into memory");
    }
    let bytes = w.into_inner().expect("CSV into memory");
    String::from_utf8(bytes).expect("CSV of UTF-8 fields is UTF-8")
}

/// One record read by [`records`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Record {
    /// The 1-based line the record starts on.
    pub line: usize,
    /// Its fields, unquoted, untrimmed.
    pub fields: Vec<String>,
}

/// A record [`records`] refused: the line it starts on and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordError {
    /// The 1-based line the record starts on.
    pub line: usize,
    /// What is wrong with it.
    pub what: String,
}

/// The records of `text` in order (see the module doc). A record that breaks the
/// quoting is an error in its place, so a caller that stops at the first error
/// reports whichever comes first, a broken quote or a bad value of an earlier record.
pub fn records(text: &str) -> impl Iterator<Item = Result<Record, RecordError>> + '_ {
    // The csv crate skips one byte-order mark at the start; skipping them all here
    // keeps its byte positions in step with `text`.
    let text = text.trim_start_matches('\u{feff}');
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .terminator(Terminator::Any(b'\n'))
        .from_reader(text.as_bytes());
    let mut record = csv::StringRecord::new();
    let mut done = false;
    std::iter::from_fn(move || loop {
        if done {
            return None;
        }
        let read = reader.read_record(&mut record);
        let start = record.position().map_or(0, |p| p.byte() as usize);
        let end = reader.position().byte() as usize;
        match read {
            Ok(true) => {}
            Ok(false) => return None,
            Err(e) => {
                // Not expected on text (valid UTF-8, flexible records), but said, not
                // panicked on.
                done = true;
                let line = record.position().map_or(1, |p| p.line() as usize);
                return Some(Err(RecordError {
                    line,
                    what: e.to_string(),
                }));
            }
        }
        // The span the reader consumed: the line ends it skipped before the record
        // (blank lines, which it drops), the record, and its own line end.
        let span = &text[start..end];
        let body = span.trim_start_matches('\n');
        let line = 1 + text[..end - body.len()].matches('\n').count();
        let crlf = body.ends_with("\r\n");
        let body = body.strip_suffix('\n').unwrap_or(body);
        let body = body.strip_suffix('\r').unwrap_or(body);
        if body.trim().is_empty() {
            continue;
        }
        if let Some(what) = quoting_error(body) {
            return Some(Err(RecordError {
                line,
                what: what.into(),
            }));
        }
        let mut fields: Vec<String> = record.iter().map(String::from).collect();
        if crlf {
            // The reader ends records at `\n` alone, so the `\r` of a `\r\n` ending
            // is the last character of the last field (after its closing quote, if
            // quoted): drop it.
            if let Some(last) = fields.last_mut() {
                last.pop();
            }
        }
        return Some(Ok(Record { line, fields }));
    })
}

/// What breaks RFC 4180 quoting in one record's text, if anything: a quote anywhere
/// but at a field's start (or doubled inside a quoted field), or a quoted field not
/// closed. The csv crate reads both as text.
fn quoting_error(record: &str) -> Option<&'static str> {
    let mut bytes = record.bytes().peekable();
    let (mut quoted, mut at_start) = (false, true);
    while let Some(b) = bytes.next() {
        if quoted {
            if b == b'"' {
                if bytes.peek() == Some(&b'"') {
                    bytes.next();
                } else {
                    quoted = false;
                }
            }
        } else if b == b'"' {
            if !at_start {
                return Some("a quote inside an unquoted field");
            }
            quoted = true;
            at_start = false;
        } else {
            at_start = b == b',';
        }
    }
    quoted.then_some("an unterminated quoted field")
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The quoting every CSV writer here used before the csv crate (`csv_field`,
    /// written once in `rating/ratings_csv.rs` and once in `job/batch_run.rs`): kept
    /// as the reference the csv crate's writer must match byte for byte.
    fn old_csv_field(s: &str) -> String {
        if s.contains([',', '"', '\n', '\r']) {
            format!("\"{}\"", s.replace('"', "\"\""))
        } else {
            s.to_string()
        }
    }

    fn old_text(records: &[Vec<String>]) -> String {
        let mut out = String::new();
        for r in records {
            let fields: Vec<String> = r.iter().map(|f| old_csv_field(f)).collect();
            out.push_str(&fields.join(","));
            out.push('\n');
        }
        out
    }

    /// The reading of ratings CSVs before the csv crate (`csv_records`,
    /// `split_csv_line` and the blank-line filter of `rating/ratings_csv.rs`), kept as
    /// the reference [`records`] must match: every record up to the first error, the
    /// error with its line.
    fn old_records(text: &str) -> Vec<Result<Record, RecordError>> {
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
        let mut out = Vec::new();
        for (line, l) in csv_records(text.trim_start_matches('\u{feff}')) {
            if l.trim().is_empty() {
                continue;
            }
            match split_csv_line(&l) {
                Ok(fields) => out.push(Ok(Record { line, fields })),
                Err(what) => {
                    out.push(Err(RecordError { line, what }));
                    break;
                }
            }
        }
        out
    }

    /// [`records`] up to and including its first error.
    fn new_records(text: &str) -> Vec<Result<Record, RecordError>> {
        let mut out = Vec::new();
        for r in records(text) {
            let stop = r.is_err();
            out.push(r);
            if stop {
                break;
            }
        }
        out
    }

    fn read_all(text: &str) -> Result<Vec<Record>, RecordError> {
        records(text).collect()
    }

    fn fields_of(text: &str) -> Vec<Vec<String>> {
        read_all(text)
            .unwrap()
            .into_iter()
            .map(|r| r.fields)
            .collect()
    }

    /// Characters that matter to CSV, and some that must not.
    fn field() -> impl Strategy<Value = String> {
        proptest::collection::vec(
            prop_oneof![
                Just(','),
                Just('"'),
                Just('\n'),
                Just('\r'),
                Just(' '),
                Just('\t'),
                Just('#'),
                Just('\\'),
                Just('\''),
                Just('\u{feff}'),
                Just('é'),
                any::<char>(),
                proptest::char::range('a', 'c'),
            ],
            0..8,
        )
        .prop_map(|cs| cs.into_iter().collect())
    }

    fn table() -> impl Strategy<Value = Vec<Vec<String>>> {
        proptest::collection::vec(proptest::collection::vec(field(), 2..6), 0..5)
    }

    #[test]
    fn quoting_matches_the_old_csv_field_case_by_case() {
        for (s, want) in [
            ("plain", "plain"),
            ("", ""),
            (" lead and trail ", " lead and trail "),
            ("\ttab", "\ttab"),
            ("a,b", "\"a,b\""),
            ("say \"hi\"", "\"say \"\"hi\"\"\""),
            ("\"", "\"\"\"\""),
            ("two\nlines", "\"two\nlines\""),
            ("cr\ronly", "\"cr\ronly\""),
            ("crlf\r\n", "\"crlf\r\n\""),
            ("#comment", "#comment"),
            ("back\\slash", "back\\slash"),
            ("it's", "it's"),
            ("\u{feff}bom", "\u{feff}bom"),
            ("1.50", "1.50"),
            ("book: no place | mug: x", "book: no place | mug: x"),
        ] {
            assert_eq!(old_csv_field(s), want, "{s:?}");
            // As one field among others, so an empty field is written empty.
            assert_eq!(to_text([[s, "x"]]), format!("{want},x\n"), "{s:?}");
            assert_eq!(to_text([["x", s]]), format!("x,{want}\n"), "{s:?}");
            assert_eq!(to_text([["x", s, "y"]]), format!("x,{want},y\n"), "{s:?}");
        }
        // The one difference: a record of one empty field is `""`, not an empty line.
        assert_eq!(to_text([[""]]), "\"\"\n");
        assert_eq!(to_text([["a"], ["b,c"]]), "a\n\"b,c\"\n");
        assert_eq!(to_text([["", ""]]), ",\n");
        assert_eq!(to_text(Vec::<Vec<&str>>::new()), "");
    }

    proptest! {
        #[test]
        fn writer_gives_the_old_bytes(records in table()) {
            prop_assert_eq!(to_text(&records), old_text(&records));
        }

        #[test]
        fn one_field_records_differ_only_when_empty(s in field()) {
            let want = if s.is_empty() { "\"\"\n".to_string() } else { format!("{}\n", old_csv_field(&s)) };
            prop_assert_eq!(to_text([[&s]]), want);
        }

        #[test]
        fn what_is_written_reads_back(written in table()) {
            let text = to_text(&written);
            // Byte-order marks at the start of the text are skipped.
            let mut records = written.clone();
            if let (Some(first), true) = (records.first_mut(), text.starts_with('\u{feff}')) {
                first[0] = first[0].trim_start_matches('\u{feff}').to_string();
            }
            prop_assert_eq!(fields_of(&text), records.clone());
            // With CRLF line ends too, as a rating sheet saves them.
            let crlf = {
                let mut w = csv::WriterBuilder::new().terminator(Terminator::CRLF).flexible(true).from_writer(Vec::new());
                for r in &written {
                    w.write_record(r).unwrap();
                }
                String::from_utf8(w.into_inner().unwrap()).unwrap()
            };
            prop_assert_eq!(fields_of(&crlf), records);
        }

        #[test]
        fn reading_matches_the_old_reader_on_any_text(
            text in proptest::collection::vec(
                prop_oneof![
                    4 => Just("a"),
                    3 => Just(","),
                    3 => Just("\""),
                    3 => Just("\n"),
                    2 => Just("\r"),
                    2 => Just("\r\n"),
                    2 => Just(" "),
                    1 => Just("\t"),
                    1 => Just("\u{feff}"),
                    1 => Just("é"),
                    1 => Just("\"\""),
                ],
                0..40,
            ).prop_map(|parts| parts.concat())
        ) {
            prop_assert_eq!(new_records(&text), old_records(&text), "{:?}", text);
        }

        #[test]
        fn records_start_on_their_lines(records in table(), blanks in proptest::collection::vec(0usize..3, 5)) {
            // Blank lines between records are skipped and counted.
            let mut text = String::new();
            let mut starts = Vec::new();
            for (k, r) in records.iter().enumerate() {
                text.push_str(&"\n".repeat(blanks[k]));
                starts.push(1 + text.matches('\n').count());
                text.push_str(&to_text([r]));
            }
            let got: Vec<usize> = read_all(&text).unwrap().iter().map(|r| r.line).collect();
            prop_assert_eq!(got, starts);
        }
    }

    #[test]
    fn quoted_line_breaks_stay_in_their_field() {
        let name = "Ana \"K.\"\nLab 2";
        let text = to_text([[name, "b"], ["c", "d"]]);
        let got = read_all(&text).unwrap();
        assert_eq!(got.len(), 2, "{text:?}");
        assert_eq!(got[0].fields, [name, "b"]);
        assert_eq!(got[0].line, 1);
        // The second record starts on line 3: the first spans two.
        assert_eq!(got[1].line, 3);
        assert_eq!(got[1].fields, ["c", "d"]);
    }

    #[test]
    fn line_ends_blank_lines_and_odd_quoting_read_as_before() {
        // RFC 4180 quoting: `"a ""b"", c"` is one field.
        assert_eq!(
            fields_of("a,\"b, \"\"c\"\"\",,d\n"),
            [["a", "b, \"c\"", "", "d"]]
        );
        // CRLF and LF, blank and whitespace-only lines, no line end at the end.
        let text = "\r\na,b\r\n\n  \t\r\n\"c\r\",d\r\ne , f\r";
        let got = read_all(text).unwrap();
        let lines: Vec<usize> = got.iter().map(|r| r.line).collect();
        assert_eq!(lines, [2, 5, 6]);
        assert_eq!(got[0].fields, ["a", "b"]);
        assert_eq!(got[1].fields, ["c\r", "d"]);
        // The last line's lone `\r` is no line end: it stays (a caller trims).
        assert_eq!(got[2].fields, ["e ", " f\r"]);
        // A lone `\r` inside a line is text, not a line end.
        assert_eq!(fields_of("a\rb,c\n"), [["a\rb", "c"]]);
        // Text after a closing quote joins the field.
        assert_eq!(fields_of("\"ab\"cd,e\n"), [["abcd", "e"]]);
        // A quoted empty field is a record; an empty line is none.
        assert_eq!(fields_of("\"\"\n\n,\n"), vec![vec![""], vec!["", ""]]);
        assert!(fields_of("").is_empty());
        assert!(fields_of("\n \n\r\n").is_empty());
        assert_eq!(
            fields_of("\u{feff}\u{feff}\"a\",b\u{feff}\n"),
            [["a", "b\u{feff}"]]
        );
    }

    #[test]
    fn broken_quotes_are_errors_at_their_line() {
        let err = |text: &str| read_all(text).unwrap_err();
        let stray = "a quote inside an unquoted field";
        let open = "an unterminated quoted field";
        for (text, line, what) in [
            ("a\"b\n", 1, stray),
            ("x\n\n y,a\"b\nc\n", 3, stray),
            ("x\n \"a\"\n", 2, stray),
            ("\"ab\"c\"d\ne\n", 1, stray),
            ("\"a\nb\",c\nd,\"e\n", 3, open),
            ("\"open", 1, open),
        ] {
            assert_eq!(
                err(text),
                RecordError {
                    line,
                    what: what.into()
                },
                "{text:?}"
            );
        }
        // The records before a broken one read as usual, in order.
        let mut it = records("a,b\nc\"d\n");
        assert_eq!(it.next().unwrap().unwrap().fields, ["a", "b"]);
        assert!(it.next().unwrap().is_err());
    }
}
