//! The support prior of the `human` method: how acceptable each kind of support surface
//! is for each category, from real human judgements (Housekeep: 10 annotators, 269
//! objects, 128 room|receptacle pairs; `scripts/support_prior.py` builds the table).
//! An addition to the paper (SPEC 4, "Beyond the paper"): the paper's methods do not
//! use it; `human` multiplies its placement distribution by acceptability^beta.

use crate::objects::Category;
use crate::scene::Furniture;
use std::collections::BTreeMap;

/// Acceptability per category and surface kind, 0-1 (each category's best kind 1).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SupportPrior {
    /// `place-cloud/support-prior@1`.
    pub format: String,
    /// Where the numbers come from.
    pub source: String,
    /// Category name -> kind name -> acceptability.
    pub acceptability: BTreeMap<String, BTreeMap<String, f64>>,
}

impl SupportPrior {
    /// The table built from Housekeep, embedded in the binary.
    pub fn embedded() -> &'static SupportPrior {
        static PRIOR: std::sync::OnceLock<SupportPrior> = std::sync::OnceLock::new();
        PRIOR.get_or_init(|| {
            serde_json::from_str(include_str!("support_prior.json"))
                .expect("the embedded support prior is valid (a test checks it)")
        })
    }

    /// Acceptability of `kind` for `category`, 0-1; 1 for a kind the table lacks.
    pub fn acceptability(&self, category: Category, kind: Furniture) -> f64 {
        self.acceptability
            .get(category.name())
            .and_then(|row| row.get(kind.name()))
            .copied()
            .unwrap_or(1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_prior_covers_every_category_and_prefers_tables_for_laptops() {
        let p = SupportPrior::embedded();
        assert_eq!(p.acceptability.len(), 19);
        let a = |c, k| p.acceptability(c, k);
        assert!(
            a(Category::Laptop, Furniture::Table) > 2.0 * a(Category::Laptop, Furniture::Floor)
        );
        assert!(a(Category::Cushion, Furniture::Seat) > a(Category::Cushion, Furniture::Floor));
        for row in p.acceptability.values() {
            assert!(row.values().all(|v| (0.0..=1.0).contains(v)));
        }
    }
}
