//! Motion data: SMPL-X human clips, the SMPL-X skeleton they are expressed on, and the robot
//! references that retargeting produces.

mod clip;
pub mod keypoints;
mod reference;
pub mod skeleton;
pub mod smplx;

pub use clip::{ClipError, SmplxClip, POSE_VALUES};
pub use keypoints::{HumanMotion, KeypointClip};
pub use reference::{FiniteDifference, RobotReference};
