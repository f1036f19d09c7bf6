//! What a support surface is, as a person would name it: the furniture kinds that
//! [`super::furniture`] reads from geometry and every later stage reports.

/// What a support surface is, as a person would name it.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Furniture {
    /// The floor.
    Floor,
    /// A bed: large, 0.25-0.9 m high, a soft uneven top, often a headboard or pillows.
    Bed,
    /// A sofa: a seat-height top with a backrest, at least 0.9 m long.
    Sofa,
    /// A chair or stool seat.
    Seat,
    /// A coffee or side table below 0.6 m.
    LowTable,
    /// A table or desk (open underneath).
    Table,
    /// A kitchen counter: 0.8-1.0 m, solid underneath, long and 0.4-0.8 m deep.
    Counter,
    /// The top of a cabinet, chest, box or low bookcase: solid underneath, nothing above.
    CabinetTop,
    /// A shelf board, 1.1-1.6 m, or a lower board with another board or a top close
    /// above it.
    Shelf,
    /// A shelf board above 1.6 m.
    HighShelf,
}

impl Furniture {
    /// The name in reports and the support prior (`low_table`, `cabinet_top`...).
    pub fn name(self) -> &'static str {
        match self {
            Furniture::Floor => "floor",
            Furniture::Bed => "bed",
            Furniture::Sofa => "sofa",
            Furniture::Seat => "seat",
            Furniture::LowTable => "low_table",
            Furniture::Table => "table",
            Furniture::Counter => "counter",
            Furniture::CabinetTop => "cabinet_top",
            Furniture::Shelf => "shelf",
            Furniture::HighShelf => "high_shelf",
        }
    }
}
