//! A keypoint clip at the control rate: the instants the position retargeter solves for.

use nalgebra::Vector3;

use signbot_core::motion::keypoints::{BodyPoint, KeypointClip};
use signbot_core::motion::skeleton::HAND_KEYPOINT_COUNT;
use signbot_core::side::Side;

/// One hand's 21 landmarks (MediaPipe order) in the signer frame \[m\].
pub(super) type HandLandmarks = [[f64; 3]; HAND_KEYPOINT_COUNT];

/// Output frames of a clip at `hz`: every `1/hz` from 0 up to the last source frame's time, as
/// the other retargeters resample (bounded by [`signbot_core::limits::MAX_FRAMES`] before
/// anything is allocated).
pub(super) fn output_frames(clip: &KeypointClip, hz: f64) -> Result<usize, String> {
    let last_time = (clip.frames() - 1) as f64 / clip.fps;
    signbot_core::limits::frames_for(
        "the keypoint clip at the control rate",
        last_time + 1.0 / hz,
        hz,
    )?;
    Ok((last_time * hz + 1e-9).floor() as usize + 1)
}

/// A body point at `time` \[s\] (clamped to the clip), linearly interpolated between the two
/// neighbouring frames.
pub(super) fn body_point(clip: &KeypointClip, time: f64, point: BodyPoint) -> Vector3<f64> {
    let last = clip.frames() - 1;
    let x = (time * clip.fps).clamp(0.0, last as f64);
    let i0 = (x.floor() as usize).min(last);
    let i1 = (i0 + 1).min(last);
    let a = x - i0 as f64;
    let p0 = clip.body_point(i0, point);
    p0 + (clip.body_point(i1, point) - p0) * a
}

/// A hand's landmarks at the source frame nearest `time`, `None` where the estimator did not see
/// it (the caller holds the last palm it had: a palm's direction needs no interpolation at the
/// 25–30 fps of a clip).
pub(super) fn hand(clip: &KeypointClip, time: f64, side: Side) -> Option<HandLandmarks> {
    let last = clip.frames() - 1;
    let i = ((time * clip.fps).round().max(0.0) as usize).min(last);
    clip.hand(i, side)
}
