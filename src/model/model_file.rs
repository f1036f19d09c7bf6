//! The model file `place-cloud/model@1` (SPEC 6): strict reading with errors that name
//! the file and the field (`categories.tv.dist.sigma: ...`), and deterministic
//! pretty writing.
//!
//! ```json
//! {
//!   "format": "place-cloud/model@1",
//!   "alpha": 1.0,
//!   "categories": {
//!     "book": {"joint": "right_hand", "dist": {"mu": -0.9, "sigma": 0.6},
//!              "rel": {"mu": 0.0, "kappa": 0.5}, "ori": {"mu": 0.0, "kappa": 0.0},
//!              "height": {"mu": 0.0, "sigma": 0.3},
//!              "activity": {"reading": 0.4, "working": 0.15, ...}},
//!     ...every one of the 19 categories...
//!   },
//!   "pose_activity": {"reaching": {"reading": 0.1, ...}, ...every pose type...},
//!   "type_prior": {"reaching": 0.16, ...},
//!   "training": {"rooms": 0, "examples": 0, "iterations": 0, "log_likelihood": 0.0,
//!                "seed": 0, "source": "..."}
//! }
//! ```
//!
//! Reading keeps duplicate keys (a plain JSON map would silently keep the last one) so
//! they can be rejected.

use super::{CategoryTheta, HumanModel, LogNormal, Normal, TrainingFacts, VonMises};
use crate::humans::{Activity, Joint, PoseType};
use crate::objects::Category;
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;
use std::fmt;
use std::path::Path;

/// How far a probability row may sum from 1.
pub const SUM_TOLERANCE: f64 = 1e-6;

/// A JSON value that keeps object keys in file order, duplicates included.
#[derive(Debug, Clone)]
enum Node {
    Null,
    Bool,
    UInt(u64),
    Int(i64),
    Float(f64),
    Str(String),
    Arr,
    Obj(Vec<(String, Node)>),
}

impl<'de> serde::Deserialize<'de> for Node {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Node, D::Error> {
        d.deserialize_any(NodeVisitor)
    }
}

struct NodeVisitor;

impl<'de> Visitor<'de> for NodeVisitor {
    type Value = Node;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_unit<E: de::Error>(self) -> Result<Node, E> {
        Ok(Node::Null)
    }
    fn visit_bool<E: de::Error>(self, _: bool) -> Result<Node, E> {
        Ok(Node::Bool)
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Node, E> {
        Ok(Node::UInt(v))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Node, E> {
        Ok(Node::Int(v))
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Node, E> {
        Ok(Node::Float(v))
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<Node, E> {
        Ok(Node::Str(v.to_owned()))
    }
    fn visit_string<E: de::Error>(self, v: String) -> Result<Node, E> {
        Ok(Node::Str(v))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Node, A::Error> {
        // No field of the file is an array: read it only to report its kind.
        while seq.next_element::<Node>()?.is_some() {}
        Ok(Node::Arr)
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Node, A::Error> {
        let mut out = Vec::new();
        while let Some((k, v)) = map.next_entry::<String, Node>()? {
            out.push((k, v));
        }
        Ok(Node::Obj(out))
    }
}

impl Node {
    fn kind(&self) -> &'static str {
        match self {
            Node::Null => "null",
            Node::Bool => "a boolean",
            Node::UInt(_) | Node::Int(_) | Node::Float(_) => "a number",
            Node::Str(_) => "a string",
            Node::Arr => "an array",
            Node::Obj(_) => "an object",
        }
    }
}

/// The reader's context: the file, for every error.
struct Reader<'a> {
    path: &'a Path,
}

impl Reader<'_> {
    fn err(&self, field: &str, problem: impl fmt::Display) -> crate::Error {
        let field = if field.is_empty() { "top level" } else { field };
        crate::Error::format(self.path, format!("{field}: {problem}"))
    }

    /// The entries of object `node`, checked to have exactly the keys `keys` (each
    /// once), returned in `keys` order.
    fn fields<'n>(
        &self,
        node: &'n Node,
        field: &str,
        keys: &[&str],
    ) -> crate::Result<Vec<&'n Node>> {
        let Node::Obj(entries) = node else {
            return Err(self.err(field, format!("expected an object, found {}", node.kind())));
        };
        let mut found: Vec<Option<&Node>> = vec![None; keys.len()];
        for (k, v) in entries {
            let at = join(field, k);
            match keys.iter().position(|x| x == k) {
                None => {
                    return Err(self.err(
                        &at,
                        format!("unknown field (expected one of: {})", keys.join(", ")),
                    ))
                }
                Some(i) if found[i].is_some() => {
                    return Err(self.err(&at, "appears more than once"))
                }
                Some(i) => found[i] = Some(v),
            }
        }
        keys.iter()
            .zip(found)
            .map(|(k, v)| v.ok_or_else(|| self.err(&join(field, k), "missing")))
            .collect()
    }

    fn number(&self, node: &Node, field: &str) -> crate::Result<f64> {
        let x = match *node {
            Node::UInt(v) => v as f64,
            Node::Int(v) => v as f64,
            Node::Float(v) => v,
            _ => return Err(self.err(field, format!("expected a number, found {}", node.kind()))),
        };
        if !x.is_finite() {
            return Err(self.err(field, format!("must be finite, got {x}")));
        }
        Ok(x)
    }

    fn count(&self, node: &Node, field: &str) -> crate::Result<u64> {
        match *node {
            Node::UInt(v) => Ok(v),
            _ => Err(self.err(
                field,
                format!("expected a whole number >= 0, found {}", describe(node)),
            )),
        }
    }

    fn string<'n>(&self, node: &'n Node, field: &str) -> crate::Result<&'n str> {
        match node {
            Node::Str(s) => Ok(s),
            _ => Err(self.err(field, format!("expected a string, found {}", node.kind()))),
        }
    }

    /// A probability row keyed by `names`, each in [0, 1], summing to 1.
    fn row<const N: usize>(
        &self,
        node: &Node,
        field: &str,
        names: [&str; N],
    ) -> crate::Result<[f64; N]> {
        let vals = self.fields(node, field, &names)?;
        let mut out = [0.0; N];
        for (i, v) in vals.into_iter().enumerate() {
            let at = join(field, names[i]);
            let p = self.number(v, &at)?;
            if !(0.0..=1.0).contains(&p) {
                return Err(self.err(&at, format!("a probability must be in [0, 1], got {p}")));
            }
            out[i] = p;
        }
        let sum: f64 = out.iter().sum();
        if (sum - 1.0).abs() > SUM_TOLERANCE {
            return Err(self.err(
                field,
                format!("probabilities must sum to 1 (within {SUM_TOLERANCE}), got {sum}"),
            ));
        }
        Ok(out)
    }

    /// `{"mu": .., <second>: ..}` as two finite numbers.
    fn pair(&self, node: &Node, field: &str, second: &str) -> crate::Result<(f64, f64)> {
        let v = self.fields(node, field, &["mu", second])?;
        Ok((
            self.number(v[0], &join(field, "mu"))?,
            self.number(v[1], &join(field, second))?,
        ))
    }

    fn positive(&self, x: f64, field: &str) -> crate::Result<f64> {
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(field, format!("must be > 0, got {x}")))
        }
    }

    fn theta(&self, node: &Node, field: &str) -> crate::Result<CategoryTheta> {
        let keys = ["joint", "dist", "rel", "ori", "height", "activity"];
        let v = self.fields(node, field, &keys)?;
        let joint_field = join(field, "joint");
        let joint_name = self.string(v[0], &joint_field)?;
        let joint = Joint::ALL
            .into_iter()
            .find(|j| joint_name_of(*j) == joint_name)
            .ok_or_else(|| {
                let all: Vec<_> = Joint::ALL.iter().map(|j| joint_name_of(*j)).collect();
                self.err(
                    &joint_field,
                    format!(
                        "unknown joint '{joint_name}' (expected one of: {})",
                        all.join(", ")
                    ),
                )
            })?;
        let (f_dist, f_rel, f_ori, f_h) = (
            join(field, "dist"),
            join(field, "rel"),
            join(field, "ori"),
            join(field, "height"),
        );
        let (mu, sigma) = self.pair(v[1], &f_dist, "sigma")?;
        self.positive(sigma, &join(&f_dist, "sigma"))?;
        let dist = LogNormal::new(mu, sigma).map_err(|e| self.err(&f_dist, e))?;
        let (mu, kappa) = self.pair(v[2], &f_rel, "kappa")?;
        let rel = VonMises::new(mu, kappa)
            .map_err(|_| self.err(&join(&f_rel, "kappa"), format!("must be >= 0, got {kappa}")))?;
        let (mu, kappa) = self.pair(v[3], &f_ori, "kappa")?;
        let ori = VonMises::new(mu, kappa)
            .map_err(|_| self.err(&join(&f_ori, "kappa"), format!("must be >= 0, got {kappa}")))?;
        let (mu, sigma) = self.pair(v[4], &f_h, "sigma")?;
        self.positive(sigma, &join(&f_h, "sigma"))?;
        let height = Normal::new(mu, sigma).map_err(|e| self.err(&f_h, e))?;
        let activity = self.row(v[5], &join(field, "activity"), ACTIVITY_NAMES)?;
        Ok(CategoryTheta {
            joint,
            dist,
            rel,
            ori,
            height,
            activity,
        })
    }

    fn training(&self, node: &Node, field: &str) -> crate::Result<TrainingFacts> {
        let keys = [
            "rooms",
            "examples",
            "iterations",
            "log_likelihood",
            "seed",
            "source",
        ];
        let v = self.fields(node, field, &keys)?;
        let usize_at = |i: usize| -> crate::Result<usize> {
            let at = join(field, keys[i]);
            usize::try_from(self.count(v[i], &at)?).map_err(|_| self.err(&at, "too large"))
        };
        Ok(TrainingFacts {
            rooms: usize_at(0)?,
            examples: usize_at(1)?,
            iterations: usize_at(2)?,
            log_likelihood: self.number(v[3], &join(field, "log_likelihood"))?,
            seed: self.count(v[4], &join(field, "seed"))?,
            source: self.string(v[5], &join(field, "source"))?.to_owned(),
        })
    }
}

const ACTIVITY_NAMES: [&str; 5] = ["reading", "working", "talking", "writing", "resting"];

fn type_names() -> [&'static str; 6] {
    PoseType::ALL.map(PoseType::name)
}

/// The snake_case file name of a joint (`right_hand`), as serde writes it.
pub fn joint_name_of(j: Joint) -> &'static str {
    const NAMES: [&str; 15] = [
        "head",
        "neck",
        "torso",
        "left_shoulder",
        "left_elbow",
        "left_hand",
        "right_shoulder",
        "right_elbow",
        "right_hand",
        "left_hip",
        "left_knee",
        "left_foot",
        "right_hip",
        "right_knee",
        "right_foot",
    ];
    NAMES[j.index()]
}

fn join(field: &str, key: &str) -> String {
    if field.is_empty() {
        key.to_owned()
    } else {
        format!("{field}.{key}")
    }
}

fn describe(node: &Node) -> String {
    match node {
        Node::Int(v) => format!("{v}"),
        Node::Float(v) => format!("{v}"),
        other => other.kind().to_owned(),
    }
}

/// Parses and validates a model file's text (see the module docs).
pub(super) fn parse(text: &str, path: &Path) -> crate::Result<HumanModel> {
    let node: Node = serde_json::from_str(text)
        .map_err(|e| crate::Error::format(path, format!("not valid JSON: {e}")))?;
    let r = Reader { path };
    let keys = [
        "format",
        "alpha",
        "categories",
        "pose_activity",
        "type_prior",
        "training",
    ];
    let v = r.fields(&node, "", &keys)?;
    let format = r.string(v[0], "format")?;
    if format != HumanModel::FORMAT {
        return Err(r.err(
            "format",
            format!("expected '{}', got '{format}'", HumanModel::FORMAT),
        ));
    }
    let alpha = r.positive(r.number(v[1], "alpha")?, "alpha")?;
    let cat_names: Vec<&str> = Category::ALL.iter().map(|c| c.name()).collect();
    let cats = r.fields(v[2], "categories", &cat_names)?;
    let categories = cats
        .into_iter()
        .zip(&cat_names)
        .map(|(n, name)| r.theta(n, &join("categories", name)))
        .collect::<crate::Result<Vec<_>>>()?;
    let types = type_names();
    let rows = r.fields(v[3], "pose_activity", &types)?;
    let mut pose_activity = [[0.0; 5]; 6];
    for (i, n) in rows.into_iter().enumerate() {
        pose_activity[i] = r.row(n, &join("pose_activity", types[i]), ACTIVITY_NAMES)?;
    }
    let type_prior = r.row(v[4], "type_prior", types)?;
    let training = r.training(v[5], "training")?;
    Ok(HumanModel {
        alpha,
        categories,
        pose_activity,
        type_prior,
        training,
    })
}

/// A map serialised in the given order.
struct Ordered<T>(Vec<(&'static str, T)>);

impl<T: Serialize> Serialize for Ordered<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

fn activity_row(row: &[f64; 5]) -> Ordered<f64> {
    Ordered(
        Activity::ALL
            .iter()
            .map(|a| (ACTIVITY_NAMES[a.index()], row[a.index()]))
            .collect(),
    )
}

#[derive(Serialize)]
struct ThetaOut<'a> {
    joint: &'static str,
    dist: &'a LogNormal,
    rel: &'a VonMises,
    ori: &'a VonMises,
    height: &'a Normal,
    activity: Ordered<f64>,
}

#[derive(Serialize)]
struct FileOut<'a> {
    format: &'static str,
    alpha: f64,
    categories: Ordered<ThetaOut<'a>>,
    pose_activity: Ordered<Ordered<f64>>,
    type_prior: Ordered<f64>,
    training: &'a TrainingFacts,
}

/// The model as pretty JSON, `format` first, everything in index order.
pub(super) fn write(m: &HumanModel) -> String {
    let out = FileOut {
        format: HumanModel::FORMAT,
        alpha: m.alpha,
        categories: Ordered(
            Category::ALL
                .iter()
                .zip(&m.categories)
                .map(|(c, t)| {
                    (
                        c.name(),
                        ThetaOut {
                            joint: joint_name_of(t.joint),
                            dist: &t.dist,
                            rel: &t.rel,
                            ori: &t.ori,
                            height: &t.height,
                            activity: activity_row(&t.activity),
                        },
                    )
                })
                .collect(),
        ),
        pose_activity: Ordered(
            PoseType::ALL
                .iter()
                .map(|t| (t.name(), activity_row(&m.pose_activity[t.index()])))
                .collect(),
        ),
        type_prior: Ordered(
            PoseType::ALL
                .iter()
                .map(|t| (t.name(), m.type_prior[t.index()]))
                .collect(),
        ),
        training: &m.training,
    };
    let mut s = serde_json::to_string_pretty(&out).expect("a model serialises");
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_names_match_serde() {
        for j in Joint::ALL {
            let s = serde_json::to_string(&j).unwrap();
            assert_eq!(s, format!("\"{}\"", joint_name_of(j)));
        }
        for a in Activity::ALL {
            assert_eq!(ACTIVITY_NAMES[a.index()], a.name());
        }
    }

    #[test]
    fn the_prior_round_trips_and_the_embedded_model_parses() {
        let m = HumanModel::prior();
        let text = m.to_json();
        assert!(text.starts_with("{\n  \"format\": \"place-cloud/model@1\""));
        let back = parse(&text, Path::new("x.json")).unwrap();
        assert_eq!(back, m);
        assert_eq!(back.to_json(), text);
        let e = HumanModel::embedded();
        assert_eq!(e.categories.len(), 19);
    }

    /// Writes the hand-set prior as a model file to `$PLACE_CLOUD_WRITE_PRIOR` (a path
    /// outside `src/`; nothing is written without it):
    /// `PLACE_CLOUD_WRITE_PRIOR=/tmp/prior.json cargo test --lib write_the_prior -- --ignored`.
    #[test]
    #[ignore]
    fn write_the_prior_as_a_model_file() {
        let Some(path) = std::env::var_os("PLACE_CLOUD_WRITE_PRIOR") else {
            eprintln!("skipped: set PLACE_CLOUD_WRITE_PRIOR to the path to write");
            return;
        };
        let path = std::path::PathBuf::from(path);
        let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let in_src = dir
            .canonicalize()
            .unwrap()
            .starts_with(src.canonicalize().unwrap());
        assert!(
            !in_src,
            "{}: refusing to write into src/ (the shipped model is trained, not the prior)",
            path.display()
        );
        std::fs::write(&path, HumanModel::prior().to_json()).unwrap();
    }
}
