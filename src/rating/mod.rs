//! Blind rating of arrangements, as the paper's real-scene experiment (section 6,
//! Table 2): `rate export` writes one self-contained HTML sheet per scan with the
//! methods' arrangements under shuffled letters ([`rating_sheet`]) and the key apart
//! ([`rating_key`], `key.json`); raters download a CSV per sheet
//! ([`ratings_csv`]); `rate summarize` un-blinds them into Table 2 with the
//! agreement between raters ([`rating_table`], [`rater_agreement`]).
//!
//! # The ratings CSV (`place-cloud/ratings@1`)
//!
//! UTF-8, RFC 4180 quoting (a field holding a comma, quote or line break is quoted,
//! quotes doubled), CRLF or LF line ends, blank lines ignored. The header line is
//!
//! ```text
//! format,export,sheet,rater,letter,object,instance,correct,score
//! ```
//!
//! then one line per arrangement (letter) and object, for every arrangement and
//! object of the sheet:
//!
//! | column | value |
//! |---|---|
//! | `format` | `place-cloud/ratings@1` on every line (the version) |
//! | `export` | the export id from `key.json` (16 hex digits): ratings of another export are refused |
//! | `sheet` | the sheet's name: the scan's file stem (`office1`) |
//! | `rater` | the rater's name, non-empty |
//! | `letter` | the arrangement's letter (`A`, `B`, ...) |
//! | `object` | the object's category (`book`, `desk_light`) |
//! | `instance` | 0-based among the sheet's objects of that category, as in arrangement.json (the sheet shows instance 1 as `book 2`) |
//! | `correct` | `1` when rated semantically correct (for an unplaced object: when the rater agrees the scan has no acceptable place for it), else `0` |
//! | `score` | the arrangement's overall score `0`-`5`, the same on each of its lines, or empty when not scored |
//!
//! ```text
//! format,export,sheet,rater,letter,object,instance,correct,score
//! place-cloud/ratings@1,3f9c2a7d0b1e4c55,office1,Ana,A,monitor,0,1,4
//! place-cloud/ratings@1,3f9c2a7d0b1e4c55,office1,Ana,A,book,0,0,4
//! place-cloud/ratings@1,3f9c2a7d0b1e4c55,office1,Ana,B,monitor,0,1,2
//! place-cloud/ratings@1,3f9c2a7d0b1e4c55,office1,Ana,B,book,0,1,2
//! ```
//!
//! Checks: a line that breaks the format is an error naming the file and line; so
//! is a sheet, letter or object not in the key, a second line for the same rater,
//! sheet, letter and object, or a score that differs between one arrangement's lines;
//! a rater's sheet must have a line for every arrangement and object. One rater's
//! ratings of one sheet come from one file.
//!
//! # Table 2
//!
//! Co = 100 x (labels `correct = 1`) / (labels), pooling every rater's labels of a
//! method's objects on a scene; Sc = the mean of the raters' scores; "Average" = the
//! mean over the scenes. Agreement: Krippendorff's alpha (nominal) of the correct
//! labels over the objects labelled by two or more raters, Fleiss' kappa when every
//! object has the same number of raters, and the mean over rater pairs of Spearman's
//! rho (and Pearson's r) of their scores of the arrangements both scored.

pub mod rater_agreement;
pub mod rating_key;
pub mod rating_sheet;
pub mod rating_table;
pub mod ratings_csv;

pub use rating_key::{export_id, KeyLetter, KeyObject, KeySheet, RatingKey, KEY_FILE, KEY_FORMAT};
pub use rating_sheet::{
    render_sheet, revealing_words_in, PlacementRow, SheetArrangement, SheetPage, SheetPicture,
};
pub use rating_table::{render_table, summarize, Agreement, RatingTable, TableCell};
pub use ratings_csv::{
    parse_ratings, read_ratings, Rating, RatingsFile, RATINGS_COLUMNS, RATINGS_FORMAT,
};
