//! Un-blinding and Table 2: the ratings mapped through the key to methods, Co (% of
//! objects rated semantically correct) and Sc (mean 0-5 score) per scene and method,
//! their averages over scenes, and the agreement between raters (paper section 6,
//! "Results on real scenes").

use super::rater_agreement::{fleiss_kappa, krippendorff_alpha_nominal, pearson, spearman};
use super::rating_key::RatingKey;
use super::ratings_csv::{check_against_key, RatingsFile};
use crate::{Error, Result};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};

/// One method on one scene (or averaged over scenes).
#[derive(Debug, Clone, Default, PartialEq, Serialize, schemars::JsonSchema)]
pub struct TableCell {
    /// % of the (rater, object) labels that say semantically correct; `None` unrated.
    pub co: Option<f64>,
    /// Mean overall score 0-5 over the raters who scored; `None` when nobody did.
    pub sc: Option<f64>,
    /// Labels behind `co` (raters x objects; for an average: scenes averaged).
    pub labels: usize,
    /// Scores behind `sc` (for an average: scenes averaged).
    pub scores: usize,
}

/// How much the raters agree.
#[derive(Debug, Clone, Default, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Agreement {
    /// Objects (sheet, letter, object) labelled by at least two raters.
    pub label_items: usize,
    /// Krippendorff's alpha (nominal) of the correct/incorrect labels.
    pub krippendorff_alpha: Option<f64>,
    /// Fleiss' kappa of the labels, when every labelled object has the same number
    /// (>= 2) of raters.
    pub fleiss_kappa: Option<f64>,
    /// Rater pairs whose scores could be correlated (two or more common, varying
    /// arrangements).
    pub score_pairs: usize,
    /// Mean over rater pairs of Spearman's rho of their scores of the same arrangements.
    pub mean_spearman: Option<f64>,
    /// Mean over rater pairs of Pearson's r of the same.
    pub mean_pearson: Option<f64>,
}

/// Table 2 of an export's ratings.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct RatingTable {
    /// Scenes (sheets) in export order: the columns.
    pub scenes: Vec<String>,
    /// Methods in export order: the rows.
    pub methods: Vec<String>,
    /// `cells[method][scene]`.
    pub cells: Vec<Vec<TableCell>>,
    /// Per method: the mean over the scenes that have a value (Table 2's "Average").
    pub average: Vec<TableCell>,
    /// The raters, sorted.
    pub raters: Vec<String>,
    /// Agreement between raters.
    pub agreement: Agreement,
}

/// Checks every file against `key`, un-blinds and tabulates. One rater's ratings of
/// one sheet must come from one file.
pub fn summarize(key: &RatingKey, files: &[RatingsFile]) -> Result<RatingTable> {
    let mut owner: BTreeMap<(&str, &str), &std::path::Path> = BTreeMap::new();
    for f in files {
        check_against_key(f, key)?;
        for r in &f.ratings {
            let k = (r.sheet.as_str(), r.rater.as_str());
            match owner.get(&k) {
                Some(p) if *p != f.path.as_path() => {
                    return Err(Error::content(
                        &f.path,
                        format!(
                            "line {}: rater {} on sheet {} is also in {}: give each rating once",
                            r.line,
                            r.rater,
                            r.sheet,
                            p.display()
                        ),
                    ))
                }
                _ => {
                    owner.insert(k, &f.path);
                }
            }
        }
    }
    let scenes: Vec<String> = key.sheets.iter().map(|s| s.sheet.clone()).collect();
    let methods = key.methods.clone();
    let method_of = |sheet: &str, letter: &str| -> usize {
        let s = key.sheet(sheet).expect("checked");
        let m = &s
            .letters
            .iter()
            .find(|l| l.letter == letter)
            .expect("checked")
            .method;
        methods
            .iter()
            .position(|x| x == m)
            .expect("checked by RatingKey::load")
    };
    let scene_of = |sheet: &str| scenes.iter().position(|s| s == sheet).expect("checked");

    // (method, scene) -> (correct, labels); scores per (method, scene).
    let mut labels = vec![vec![(0usize, 0usize); scenes.len()]; methods.len()];
    let mut scored: BTreeMap<(usize, usize), Vec<f64>> = BTreeMap::new();
    // (sheet, letter, object, instance) -> per rater label.
    let mut items: BTreeMap<(&str, &str, &str, usize), Vec<usize>> = BTreeMap::new();
    // (sheet, rater, letter) -> score
    let mut scores: BTreeMap<(&str, &str, &str), u8> = BTreeMap::new();
    let mut raters = BTreeSet::new();
    for r in files.iter().flat_map(|f| &f.ratings) {
        let (m, s) = (method_of(&r.sheet, &r.letter), scene_of(&r.sheet));
        labels[m][s].1 += 1;
        labels[m][s].0 += r.correct as usize;
        items
            .entry((&r.sheet, &r.letter, &r.object, r.instance))
            .or_default()
            .push(r.correct as usize);
        if let Some(v) = r.score {
            scores.insert((&r.sheet, &r.rater, &r.letter), v);
        }
        raters.insert(r.rater.clone());
    }
    for ((sheet, _, letter), v) in &scores {
        scored
            .entry((method_of(sheet, letter), scene_of(sheet)))
            .or_default()
            .push(*v as f64);
    }
    let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    let cells: Vec<Vec<TableCell>> = (0..methods.len())
        .map(|m| {
            (0..scenes.len())
                .map(|s| {
                    let (c, n) = labels[m][s];
                    let sc = scored.get(&(m, s)).map(Vec::as_slice).unwrap_or(&[]);
                    TableCell {
                        co: (n > 0).then(|| 100.0 * c as f64 / n as f64),
                        sc: mean(sc),
                        labels: n,
                        scores: sc.len(),
                    }
                })
                .collect()
        })
        .collect();
    let average = cells
        .iter()
        .map(|row| {
            let co: Vec<f64> = row.iter().filter_map(|c| c.co).collect();
            let sc: Vec<f64> = row.iter().filter_map(|c| c.sc).collect();
            TableCell {
                co: mean(&co),
                sc: mean(&sc),
                labels: co.len(),
                scores: sc.len(),
            }
        })
        .collect();
    let raters: Vec<String> = raters.into_iter().collect();
    let agreement = agreement(&items, &scores, &raters);
    Ok(RatingTable {
        scenes,
        methods,
        cells,
        average,
        raters,
        agreement,
    })
}

type ScoreMap<'a> = BTreeMap<(&'a str, &'a str, &'a str), u8>;

fn agreement(
    items: &BTreeMap<(&str, &str, &str, usize), Vec<usize>>,
    scores: &ScoreMap<'_>,
    raters: &[String],
) -> Agreement {
    let units: Vec<Vec<usize>> = items.values().filter(|v| v.len() >= 2).cloned().collect();
    let counts: Vec<Vec<usize>> = units
        .iter()
        .map(|u| {
            vec![
                u.iter().filter(|&&v| v == 0).count(),
                u.iter().filter(|&&v| v == 1).count(),
            ]
        })
        .collect();
    let (mut rho, mut r) = (Vec::new(), Vec::new());
    for (i, a) in raters.iter().enumerate() {
        for b in &raters[i + 1..] {
            let (mut x, mut y) = (Vec::new(), Vec::new());
            for ((sheet, rater, letter), v) in scores {
                if *rater == a.as_str() {
                    if let Some(w) = scores.get(&(*sheet, b.as_str(), *letter)) {
                        x.push(*v as f64);
                        y.push(*w as f64);
                    }
                }
            }
            if let (Some(s), Some(p)) = (spearman(&x, &y), pearson(&x, &y)) {
                rho.push(s);
                r.push(p);
            }
        }
    }
    let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    Agreement {
        label_items: units.len(),
        krippendorff_alpha: krippendorff_alpha_nominal(&units),
        fleiss_kappa: fleiss_kappa(&counts),
        score_pairs: rho.len(),
        mean_spearman: mean(&rho),
        mean_pearson: mean(&r),
    }
}

/// Ends the last line without trailing spaces.
fn trim_line(out: &mut String) {
    let keep = out.trim_end_matches(' ').len();
    out.truncate(keep);
    out.push('\n');
}

fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map(|x| format!("{x:.decimals$}"))
        .unwrap_or_else(|| "-".into())
}

/// Table 2 as text: one row per method, a Co and Sc column pair per scene and for
/// the average, then the agreement lines.
pub fn render_table(t: &RatingTable) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "Table 2: {} scene(s), {} method(s), {} rater(s) ({})\n\
         Co = % of objects rated semantically correct (all raters' labels pooled), \
         Sc = mean overall score (0-5)\n\n",
        t.scenes.len(),
        t.methods.len(),
        t.raters.len(),
        t.raters.join(", ")
    ));
    let mw = t.methods.iter().map(|m| m.len()).max().unwrap_or(6).max(6) + 2;
    let mut cols: Vec<String> = t.scenes.clone();
    cols.push("Average".into());
    let widths: Vec<usize> = cols.iter().map(|c| c.len().max(12) + 2).collect();
    out.push_str(&format!("{:mw$}", ""));
    for (c, w) in cols.iter().zip(&widths) {
        out.push_str(&format!("{c:w$}"));
    }
    trim_line(&mut out);
    out.push_str(&format!("{:mw$}", "method"));
    for w in &widths {
        out.push_str(&format!("{:<7}{:<w2$}", "Co", "Sc", w2 = w - 7));
    }
    trim_line(&mut out);
    for (m, name) in t.methods.iter().enumerate() {
        out.push_str(&format!("{name:mw$}"));
        for (cell, w) in t.cells[m].iter().chain([&t.average[m]]).zip(&widths) {
            out.push_str(&format!(
                "{:<7}{:<w2$}",
                opt(cell.co, 1),
                opt(cell.sc, 2),
                w2 = w - 7
            ));
        }
        trim_line(&mut out);
    }
    let a = &t.agreement;
    out.push_str(&format!(
        "\nAgreement: Krippendorff's alpha (nominal) of the correct labels {} over {} object(s) \
         rated by 2+ raters; Fleiss' kappa {}\n\
         Agreement: mean pairwise Spearman rho of the scores {} (Pearson r {}) over {} rater pair(s)\n",
        opt(a.krippendorff_alpha, 3),
        a.label_items,
        opt(a.fleiss_kappa, 3),
        opt(a.mean_spearman, 3),
        opt(a.mean_pearson, 3),
        a.score_pairs
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::placement::Method;
    use crate::rating::rating_key::{KeyLetter, KeyObject, KeySheet, KEY_FORMAT};
    use crate::rating::ratings_csv::parse_ratings;
    use std::path::Path;

    /// The two methods of the test key (any names would do).
    const DP: &str = Method::Dp.name();
    const OPEN: &str = Method::Open.name();

    fn key() -> RatingKey {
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
        let sheet = |name: &str, a: &str, b: &str| KeySheet {
            sheet: name.into(),
            file: format!("{name}.html"),
            scan: format!("{name}.ply"),
            letters: vec![
                KeyLetter {
                    letter: "A".into(),
                    method: a.into(),
                },
                KeyLetter {
                    letter: "B".into(),
                    method: b.into(),
                },
            ],
            objects: objects.clone(),
        };
        RatingKey {
            format: KEY_FORMAT.into(),
            export: "e1".into(),
            seed: 0,
            methods: vec![DP.into(), OPEN.into()],
            sheets: vec![sheet("s1", OPEN, DP), sheet("s2", DP, OPEN)],
        }
    }

    /// `rows`: (sheet, letter, [book 0, book 1] correct, score).
    fn csv(rater: &str, rows: &[(&str, &str, [u8; 2], u8)]) -> String {
        let mut t =
            String::from("format,export,sheet,rater,letter,object,instance,correct,score\n");
        for (sheet, letter, c, score) in rows {
            for (i, v) in c.iter().enumerate() {
                t.push_str(&format!(
                    "place-cloud/ratings@1,e1,{sheet},{rater},{letter},book,{i},{v},{score}\n"
                ));
            }
        }
        t
    }

    fn files() -> Vec<RatingsFile> {
        let ann = csv(
            "ann",
            &[
                ("s1", "A", [1, 0], 2),
                ("s1", "B", [1, 1], 5),
                ("s2", "A", [1, 0], 4),
                ("s2", "B", [0, 0], 1),
            ],
        );
        let bob = csv(
            "bob",
            &[
                ("s1", "A", [0, 0], 1),
                ("s1", "B", [1, 1], 4),
                ("s2", "A", [1, 1], 5),
                ("s2", "B", [1, 0], 3),
            ],
        );
        vec![
            parse_ratings(Path::new("ann.csv"), &ann).unwrap(),
            parse_ratings(Path::new("bob.csv"), &bob).unwrap(),
        ]
    }

    #[test]
    fn table_2_unblinds_to_the_hand_computed_values() {
        let t = summarize(&key(), &files()).unwrap();
        assert_eq!(t.methods, vec![DP, OPEN]);
        assert_eq!(t.raters, vec!["ann", "bob"]);
        let close = |a: Option<f64>, b: f64| (a.unwrap() - b).abs() < 1e-9;
        // dp: s1 letter B (4 of 4 correct; 5, 4), s2 letter A (3 of 4; 4, 5).
        assert!(close(t.cells[0][0].co, 100.0) && close(t.cells[0][0].sc, 4.5));
        assert!(close(t.cells[0][1].co, 75.0) && close(t.cells[0][1].sc, 4.5));
        assert!(close(t.average[0].co, 87.5) && close(t.average[0].sc, 4.5));
        // open: s1 letter A (1 of 4; 2, 1), s2 letter B (1 of 4; 1, 3).
        assert!(close(t.cells[1][0].co, 25.0) && close(t.cells[1][0].sc, 1.5));
        assert!(close(t.cells[1][1].co, 25.0) && close(t.cells[1][1].sc, 2.0));
        assert!(close(t.average[1].co, 25.0) && close(t.average[1].sc, 1.75));
        assert_eq!(t.cells[0][0].labels, 4);
        assert_eq!(t.cells[0][0].scores, 2);
        // 8 objects, 5 agreeing: alpha = 1 - 15 * 6 / (2 * 7 * 9) = 2/7,
        // kappa = (5/8 - 130/256) / (1 - 130/256) = 5/21.
        let a = &t.agreement;
        assert_eq!(a.label_items, 8);
        assert!(close(a.krippendorff_alpha, 2.0 / 7.0));
        assert!(close(a.fleiss_kappa, 5.0 / 21.0));
        // Scores ann [2,5,4,1], bob [1,4,5,3]: rho = 1 - 6*4/(4*15) = 0.6.
        assert_eq!(a.score_pairs, 1);
        assert!(close(a.mean_spearman, 0.6));
        assert!(close(a.mean_pearson, 6.0 / 87.5f64.sqrt()));
        let text = render_table(&t);
        assert!(text.contains("dp      100.0  4.50"), "{text}");
        assert!(text.contains("87.5   4.50"), "{text}");
        assert!(
            text.contains("alpha (nominal) of the correct labels 0.286"),
            "{text}"
        );
    }

    #[test]
    fn ratings_that_do_not_fit_the_key_are_refused() {
        let k = key();
        let p = Path::new("bad.csv");
        let row = |s: &str| {
            format!("format,export,sheet,rater,letter,object,instance,correct,score\n{s}\n")
        };
        for (text, needle) in [
            (
                row("place-cloud/ratings@1,e1,s1,ann,C,book,0,1,3"),
                "line 2: sheet s1: no arrangement \"C\"",
            ),
            (
                row("place-cloud/ratings@1,e1,s9,ann,A,book,0,1,3"),
                "line 2: sheet \"s9\" is not in the key",
            ),
            (
                row("place-cloud/ratings@1,e2,s1,ann,A,book,0,1,3"),
                "line 2: export e2",
            ),
            (
                row("place-cloud/ratings@1,e1,s1,ann,A,book,2,1,3"),
                "object book instance 2",
            ),
            (
                row("place-cloud/ratings@1,e1,s1,ann,A,book,0,1,3"),
                "no row for arrangement A object book 1",
            ),
        ] {
            let f = parse_ratings(p, &text).unwrap();
            let e = summarize(&k, &[f]).unwrap_err().to_string();
            assert!(e.contains("bad.csv") && e.contains(needle), "{e}");
        }
        // Differing scores within one arrangement, and a duplicate line.
        let mut t = csv("ann", &[("s1", "A", [1, 0], 2), ("s1", "B", [1, 1], 5)]);
        t = t.replacen("book,1,0,2", "book,1,0,3", 1);
        let e = summarize(&k, &[parse_ratings(p, &t).unwrap()])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 3") && e.contains("differs from line 2"),
            "{e}"
        );
        let mut t = csv("ann", &[("s1", "A", [1, 0], 2), ("s1", "B", [1, 1], 5)]);
        t.push_str("place-cloud/ratings@1,e1,s1,ann,B,book,1,1,5\n");
        let e = summarize(&k, &[parse_ratings(p, &t).unwrap()])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 6") && e.contains("twice (also line 5)"),
            "{e}"
        );
        // The same rater's sheet in two files.
        let f = files();
        let again = RatingsFile {
            path: "copy.csv".into(),
            ratings: f[0].ratings.clone(),
        };
        let e = summarize(&k, &[f[0].clone(), again])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("copy.csv") && e.contains("also in ann.csv"),
            "{e}"
        );
    }
}
