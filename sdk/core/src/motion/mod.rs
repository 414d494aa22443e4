//! Motion data: SMPL-X human clips, the SMPL-X skeleton they are expressed on, and the robot
//! references that retargeting produces.

mod clip;
mod reference;
pub mod skeleton;
pub mod smplx;

pub use clip::{ClipError, SmplxClip, POSE_VALUES};
pub use reference::{FiniteDifference, RobotReference};
