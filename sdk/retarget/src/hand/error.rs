//! Errors of hand retargeting.

use signbot_core::model::StateError;

/// What went wrong building a [`super::HandRetargeter`] or retargeting one frame.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum HandRetargetError {
    /// The configuration has no vector to track.
    #[error("hand retargeting configuration has no vectors")]
    NoVectors,
    /// The configuration optimises no DoF.
    #[error("hand retargeting configuration optimises no DoF")]
    NoDofs,
    /// The per-vector lists of the configuration differ in length.
    #[error(
        "origin_links ({origin_links}), task_links ({task_links}), human_origin ({human_origin}) \
         and human_task ({human_task}) must have one entry per vector"
    )]
    VectorCountMismatch {
        /// Length of `origin_links`.
        origin_links: usize,
        /// Length of `task_links`.
        task_links: usize,
        /// Length of `human_origin`.
        human_origin: usize,
        /// Length of `human_task`.
        human_task: usize,
    },
    /// A DoF index is not a DoF of the model.
    #[error("DoF {dof} out of range (the model has {count} DoF)")]
    DofOutOfRange {
        /// The index.
        dof: usize,
        /// The model's DoF count.
        count: usize,
    },
    /// A DoF is listed twice.
    #[error("DoF {dof} ({name}) is optimised twice")]
    DuplicateDof {
        /// The index.
        dof: usize,
        /// Its joint name.
        name: String,
    },
    /// A link index is not a link of the model.
    #[error("link {link} out of range (the model has {count} links)")]
    LinkOutOfRange {
        /// The index.
        link: usize,
        /// The model's link count.
        count: usize,
    },
    /// A human keypoint index is not one of the 21 hand keypoints.
    #[error("human keypoint {index} out of range 0..=20")]
    KeypointOutOfRange {
        /// The index.
        index: usize,
    },
    /// A task link is not moved by any optimised DoF, so its vector cannot be tracked.
    #[error("task link {link} ({name}) is not moved by any optimised DoF")]
    TaskLinkNotMoved {
        /// The link index.
        link: usize,
        /// Its name.
        name: String,
    },
    /// A numeric parameter is out of its domain.
    #[error("{name} = {value} is invalid: {expected}")]
    InvalidParameter {
        /// The parameter (`scaling`, `low_pass_alpha`, `huber_delta`, `normal_delta`,
        /// `ftol_abs`).
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// The fixed configuration is unusable (wrong length, not finite, not a unit quaternion).
    #[error("fixed configuration: {source}")]
    FixedConfiguration {
        /// The model's complaint.
        #[source]
        source: StateError,
    },
    /// A keypoint coordinate is NaN or infinite.
    #[error("keypoint {index} coordinate {axis} is not finite ({value})")]
    NonFiniteKeypoint {
        /// Keypoint index (0..=20).
        index: usize,
        /// Coordinate (0 = x, 1 = y, 2 = z).
        axis: usize,
        /// The value.
        value: f64,
    },
    /// The solver produced a non-finite objective or solution (not expected for finite inputs).
    #[error("hand retargeting produced a non-finite result (objective {objective})")]
    NonFiniteResult {
        /// The objective at the returned point.
        objective: f64,
    },
    /// Evaluating the kinematics failed.
    #[error("kinematics: {source}")]
    Kinematics {
        /// The model's complaint.
        #[source]
        source: StateError,
    },
}
