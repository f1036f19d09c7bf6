//! The 19 categories of the paper (Table 1), default sizes (SPEC Appendix A), aliases.

use crate::math::Vector3;

/// One of the paper's 19 object categories.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Category {
    Book,
    CleanTool,
    Laptop,
    Monitor,
    Keyboard,
    Mouse,
    Pen,
    Deco,
    Dishware,
    Pan,
    Cushion,
    Tv,
    DeskLight,
    FloorLight,
    Utensil,
    Food,
    Shoe,
    Remote,
    Phone,
}

/// Facts about a category.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CategoryInfo {
    /// Canonical snake_case name.
    pub name: &'static str,
    /// Default box (w, d, h), metres.
    pub size: Vector3,
    /// Whether local +y is a meaningful front.
    pub has_front: bool,
    /// Whether instances may rest on one another.
    pub stacks: bool,
}

/// Category facts with user size overrides.
#[derive(Debug, Clone)]
pub struct Catalogue {
    _private: (),
}

/// One line of an object list: a category, how many, and an optional size.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectRequest {
    /// The category.
    pub category: Category,
    /// Instances wanted (>= 1).
    pub count: usize,
    /// Box size override (w, d, h), metres.
    pub size: Option<Vector3>,
}
