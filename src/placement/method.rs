//! The registry of placement methods: every method's name, what it needs and its
//! default settings, in one place (SPEC 4). Nothing else in the crate spells a
//! method's name; it goes through [`Method`].

use super::{
    Classifier, HeightPreference, HumanContext, MethodSettings, ObjectContext, OpenArea,
    RoomRelative, Variant,
};
use std::fmt;
use std::str::FromStr;

/// A placement method, by the paper's Table 1 column label.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Method {
    /// `open`: the most open place (baseline).
    Open,
    /// `height`: the height people prefer for the category (baseline).
    Height,
    /// `room`: where the category stands relative to the room (baseline).
    Room,
    /// `obj`: object context only (baseline).
    Obj,
    /// `class`: a classifier of candidate features (baseline).
    Class,
    /// `fmm`: the finite mixture of K poses (Eq. 5).
    Fmm,
    /// `dp`: the DP mixture of imagined people (Eqs. 1-4).
    Dp,
    /// `dp+obj`: `dp` mixed with object context (paper section 5).
    DpObj,
    /// `human`: `dp` with the support prior of human judgements (SPEC 4, "Beyond the
    /// paper"); the main job's default.
    Human,
}

impl Method {
    /// Every method, in the paper's Table 1 order: the baselines, the human-context
    /// methods, then `human`.
    pub const ALL: [Method; 9] = [
        Method::Open,
        Method::Height,
        Method::Room,
        Method::Obj,
        Method::Class,
        Method::Fmm,
        Method::Dp,
        Method::DpObj,
        Method::Human,
    ];

    /// The baselines (SPEC 4), in Table 1 order.
    pub const BASELINES: [Method; 5] = [
        Method::Open,
        Method::Height,
        Method::Room,
        Method::Obj,
        Method::Class,
    ];

    /// The main job's method when none is named (the CLI's `--method`, `batch`, the
    /// Python binding's `arrange`).
    pub const DEFAULT: Method = Method::Human;

    /// The methods `rate export` puts on the sheets when none are named.
    pub const RATED: [Method; 6] = [
        Method::Human,
        Method::Dp,
        Method::DpObj,
        Method::Height,
        Method::Obj,
        Method::Open,
    ];

    /// The name in results, on the command line and in files.
    pub const fn name(self) -> &'static str {
        match self {
            Method::Open => "open",
            Method::Height => "height",
            Method::Room => "room",
            Method::Obj => "obj",
            Method::Class => "class",
            Method::Fmm => "fmm",
            Method::Dp => "dp",
            Method::DpObj => "dp+obj",
            Method::Human => "human",
        }
    }

    /// The human-context variant, for `fmm`, `dp`, `dp+obj` and `human`.
    pub fn human_variant(self) -> Option<Variant> {
        match self {
            Method::Fmm => Some(Variant::Fmm),
            Method::Dp => Some(Variant::Dp),
            Method::DpObj => Some(Variant::DpObj),
            Method::Human => Some(Variant::Human),
            _ => None,
        }
    }

    /// Whether it learns from labelled rooms: the baselines, and `dp+obj`'s object
    /// context. `fmm`, `dp` and `human` have models embedded in the binary.
    pub fn needs_training(self) -> bool {
        !matches!(self, Method::Fmm | Method::Dp | Method::Human)
    }

    /// Whether `place-cloud train` can learn its model (Eq. 4 for `dp`, EM for `fmm`).
    pub fn trainable(self) -> bool {
        matches!(self, Method::Dp | Method::Fmm)
    }

    /// The method with its default settings; a human-context method learns its model
    /// in `fit`.
    pub fn settings(self) -> Box<dyn MethodSettings> {
        match self {
            Method::Open => Box::new(OpenArea::default()),
            Method::Height => Box::new(HeightPreference),
            Method::Room => Box::new(RoomRelative),
            Method::Obj => Box::new(ObjectContext),
            Method::Class => Box::new(Classifier::default()),
            Method::Fmm | Method::Dp | Method::DpObj | Method::Human => Box::new(
                HumanContext::new(self.human_variant().expect("a human-context method")),
            ),
        }
    }

    /// Every name, comma-separated, in Table 1 order (for help and errors).
    pub fn names() -> String {
        join(&Method::ALL)
    }

    /// Parses a comma-separated list (`human,dp,open`), in the order given; `all` is
    /// every method. An empty list or name, an unknown name and a name listed twice
    /// are errors.
    pub fn parse_list(list: &str) -> crate::Result<Vec<Method>> {
        if list.trim() == "all" {
            return Ok(Method::ALL.to_vec());
        }
        let bad = |problem: String| crate::Error::invalid("methods", problem);
        if list.trim().is_empty() {
            return Err(bad(format!(
                "no method named; give `all` or some of {}",
                Method::names()
            )));
        }
        let mut out: Vec<Method> = Vec::new();
        for name in list.split(',').map(str::trim) {
            if name.is_empty() {
                return Err(bad(format!("'{list}': an empty name in the list")));
            }
            let m: Method = name.parse()?;
            if out.contains(&m) {
                return Err(bad(format!("'{name}' is listed twice")));
            }
            out.push(m);
        }
        Ok(out)
    }
}

/// An error unless every method of `methods` that [`Method::needs_training`] has
/// labelled rooms to learn from (`has_examples`): [`crate::job::FittedMethod::fit`]'s
/// check, callable before a scan is read.
pub fn check_training(methods: &[Method], has_examples: bool) -> crate::Result<()> {
    let need: Vec<Method> = methods
        .iter()
        .copied()
        .filter(|m| m.needs_training())
        .collect();
    if has_examples || need.is_empty() {
        return Ok(());
    }
    let (verb, them) = if need.len() == 1 {
        ("learns", "it")
    } else {
        ("learn", "them")
    };
    Err(crate::Error::invalid(
        "method",
        format!(
            "{} {verb} from labelled rooms: give {them} a benchmark written by \
             `place-cloud synth --out DIR` (--train DIR), or use {} or {}, whose models \
             are built in",
            join(&need),
            Method::Dp,
            Method::Fmm
        ),
    ))
}

/// `methods` as a comma-separated list of names.
pub fn join(methods: &[Method]) -> String {
    methods
        .iter()
        .map(|m| m.name())
        .collect::<Vec<_>>()
        .join(", ")
}

impl From<Variant> for Method {
    fn from(v: Variant) -> Method {
        match v {
            Variant::Fmm => Method::Fmm,
            Variant::Dp => Method::Dp,
            Variant::DpObj => Method::DpObj,
            Variant::Human => Method::Human,
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = crate::Error;

    /// A method by its name; an unknown name is an error listing the known ones.
    fn from_str(s: &str) -> crate::Result<Method> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                crate::Error::invalid(
                    "method",
                    format!("unknown method '{s}'; known methods: {}", Method::names()),
                )
            })
    }
}

impl serde::Serialize for Method {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for Method {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Method, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_are_distinct() {
        for m in Method::ALL {
            assert_eq!(m.name().parse::<Method>().unwrap(), m);
            assert_eq!(m.to_string(), m.name());
            assert_eq!(m.settings().name(), m.name());
        }
        let mut names: Vec<_> = Method::ALL.iter().map(|m| m.name()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), Method::ALL.len());
    }

    #[test]
    fn an_unknown_name_lists_the_known_ones() {
        let e = "dp-typo".parse::<Method>().unwrap_err().to_string();
        assert!(
            e.contains("'dp-typo'") && e.contains(&Method::names()),
            "{e}"
        );
    }

    #[test]
    fn lists_parse_in_order_and_all_is_every_method() {
        let l = Method::parse_list(&join(&Method::RATED).replace(' ', "")).unwrap();
        assert_eq!(l, Method::RATED);
        assert_eq!(Method::parse_list("all").unwrap(), Method::ALL);
        for bad in ["dp,nope", "", "dp,,fmm", "dp,dp"] {
            assert!(Method::parse_list(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn only_the_embedded_models_need_no_training() {
        let free: Vec<_> = Method::ALL
            .into_iter()
            .filter(|m| !m.needs_training())
            .collect();
        assert_eq!(free, [Method::Fmm, Method::Dp, Method::Human]);
        for m in Method::BASELINES {
            assert!(m.human_variant().is_none() && m.needs_training());
        }
    }
}
