//! The key of a blind rating export (`SHEET/key.json`): which method hides behind
//! which letter on which sheet. Stored apart from the sheets so raters never see it.

use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The key file's format tag.
pub const KEY_FORMAT: &str = "place-cloud/rating-key@1";
/// The key's file name inside the sheet folder.
pub const KEY_FILE: &str = "key.json";

/// One requested object instance, as the sheets list them.
#[derive(Debug, Clone, PartialEq, Eq, schemars::JsonSchema, Serialize, Deserialize)]
pub struct KeyObject {
    /// Category name (`book`).
    pub category: String,
    /// 0-based index among the objects of its category (as in arrangement.json).
    pub instance: usize,
    /// The alias it was asked by (`mug`), shown on the sheet, when not the category's
    /// name.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub name: Option<String>,
}

/// One letter of one sheet.
#[derive(Debug, Clone, PartialEq, Eq, schemars::JsonSchema, Serialize, Deserialize)]
pub struct KeyLetter {
    /// The anonymous letter (`A`).
    pub letter: String,
    /// The method behind it (`dp`).
    pub method: String,
}

/// One sheet: one scan.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, Serialize, Deserialize)]
pub struct KeySheet {
    /// The sheet's name (the scan's file stem), as in the CSV's `sheet` column.
    pub sheet: String,
    /// The sheet's file, relative to the folder (`office1.html`).
    pub file: String,
    /// The scan it shows, as given on the command line.
    pub scan: String,
    /// Letters in alphabetical order.
    pub letters: Vec<KeyLetter>,
    /// The objects every arrangement on the sheet lists, in order.
    pub objects: Vec<KeyObject>,
}

/// The whole key.
#[derive(Debug, Clone, PartialEq, schemars::JsonSchema, Serialize, Deserialize)]
pub struct RatingKey {
    /// [`KEY_FORMAT`].
    pub format: String,
    /// The export's id (hex), repeated in every CSV row: ratings of another export
    /// (other seed, scans or methods, hence other letters) are refused.
    pub export: String,
    /// The seed of the methods and of the letter shuffle.
    pub seed: u64,
    /// The methods, in the order given (Table 2's rows).
    pub methods: Vec<String>,
    /// The sheets, in scan order (Table 2's columns).
    pub sheets: Vec<KeySheet>,
}

impl RatingKey {
    /// The sheet named `name`.
    pub fn sheet(&self, name: &str) -> Option<&KeySheet> {
        self.sheets.iter().find(|s| s.sheet == name)
    }

    /// Reads and checks `dir/key.json`.
    pub fn load(dir: &Path) -> Result<RatingKey> {
        let path = dir.join(KEY_FILE);
        if !path.is_file() {
            return Err(Error::content(
                &path,
                "missing: give the folder `place-cloud rate export --out SHEET` wrote",
            ));
        }
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
        let key: RatingKey = serde_json::from_str(&text)
            .map_err(|e| Error::format(&path, format!("not a rating key: {e}")))?;
        if key.format != KEY_FORMAT {
            return Err(Error::format(
                &path,
                format!("format {:?}, expected {KEY_FORMAT:?}", key.format),
            ));
        }
        for s in &key.sheets {
            for l in &s.letters {
                if !key.methods.contains(&l.method) {
                    return Err(Error::content(
                        &path,
                        format!(
                            "sheet {}: letter {} names method {}, which is not among {:?}",
                            s.sheet, l.letter, l.method, key.methods
                        ),
                    ));
                }
            }
        }
        Ok(key)
    }

    /// The key as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a rating key serialises")
    }
}

/// The export id: FNV-1a over the seed, methods, sheet names and objects, so the same
/// export gives the same id and any change gives another.
pub fn export_id(
    seed: u64,
    methods: &[String],
    sheets: &[String],
    objects: &[KeyObject],
) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes.iter().chain([0xffu8].iter()) {
            h ^= *b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(&seed.to_le_bytes());
    for m in methods {
        eat(m.as_bytes());
    }
    for s in sheets {
        eat(s.as_bytes());
    }
    for o in objects {
        eat(o.category.as_bytes());
        eat(&(o.instance as u64).to_le_bytes());
    }
    format!("{h:016x}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::placement::Method;

    #[test]
    fn export_ids_follow_their_inputs() {
        let m = vec![Method::Dp.to_string(), Method::Open.to_string()];
        let s = vec!["office1".to_string()];
        let o = vec![KeyObject {
            category: "book".into(),
            instance: 0,
            name: None,
        }];
        let a = export_id(0, &m, &s, &o);
        assert_eq!(a, export_id(0, &m, &s, &o));
        assert_eq!(a.len(), 16);
        assert_ne!(a, export_id(1, &m, &s, &o));
        assert_ne!(a, export_id(0, &m[..1], &s, &o));
    }
}
