//! Left or right: a hand, an arm, a foot, a keypoint (below everything so that the motion types,
//! the embodiments, the metrics and the cerebral stack share one).

use serde::Deserialize;

/// Left or right.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// Left.
    Left,
    /// Right.
    Right,
}

impl Side {
    /// The side's slot in a `[left, right]` pair.
    pub fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }
}
