//! What an imagined person is doing (paper section 4.4, Psi_OA and Psi_PA of Eq. 1).

/// An activity of a human pose.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Activity {
    /// Reading.
    Reading,
    /// Working (typing, at a screen).
    Working,
    /// Talking.
    Talking,
    /// Writing, eating at a table.
    Writing,
    /// Resting, watching.
    Resting,
}

impl Activity {
    /// Every activity, in index order.
    pub const ALL: [Activity; 5] = [
        Activity::Reading,
        Activity::Working,
        Activity::Talking,
        Activity::Writing,
        Activity::Resting,
    ];

    /// Index 0-4 in [`Activity::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The file and command-line name (`reading`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Activity::Reading => "reading",
            Activity::Working => "working",
            Activity::Talking => "talking",
            Activity::Writing => "writing",
            Activity::Resting => "resting",
        }
    }
}
