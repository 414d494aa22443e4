//! A keypoint clip sampled at an arbitrary time: the control-rate frames of the retargeting.

use nalgebra::Vector3;

use signbot_core::motion::keypoints::{BodyPoint, KeypointClip, BODY_POINT_COUNT};
use signbot_core::motion::skeleton::HAND_KEYPOINT_COUNT;
use signbot_core::side::Side;

/// One hand's 21 landmarks (MediaPipe order) in the signer frame \[m\].
pub(super) type HandLandmarks = [[f64; 3]; HAND_KEYPOINT_COUNT];

/// The keypoints at one instant.
#[derive(Debug, Clone)]
pub(super) struct KeypointSample {
    /// Body points in [`BodyPoint`] order.
    pub(super) body: [Vector3<f64>; BODY_POINT_COUNT],
    /// Per hand (`[left, right]`) the landmarks, `None` when the hand is absent.
    pub(super) hands: [Option<HandLandmarks>; 2],
}

impl KeypointSample {
    /// A body point.
    pub(super) fn point(&self, point: BodyPoint) -> Vector3<f64> {
        self.body[point.index()]
    }

    /// A hand's landmarks.
    pub(super) fn hand(&self, side: Side) -> Option<&HandLandmarks> {
        self.hands[side.index()].as_ref()
    }
}

/// The clip at `time` \[s\] (clamped to the clip): body points linearly interpolated between the
/// two neighbouring frames. A hand is interpolated when both neighbours have it; when only one
/// has it, that one is used if it is the nearer neighbour (so a gap grows by at most half a
/// source frame on each side), otherwise the hand is absent. Landmarks move little between two
/// frames of a 25–30 fps estimator, so linear interpolation of positions keeps the hand's shape.
pub(super) fn sample(clip: &KeypointClip, time: f64) -> KeypointSample {
    let last = clip.frames() - 1;
    let x = (time * clip.fps).clamp(0.0, last as f64);
    let i0 = (x.floor() as usize).min(last);
    let i1 = (i0 + 1).min(last);
    let a = x - i0 as f64;
    let body = std::array::from_fn(|p| {
        let point = BodyPoint::ALL[p];
        let p0 = clip.body_point(i0, point);
        if a == 0.0 {
            p0
        } else {
            p0 + (clip.body_point(i1, point) - p0) * a
        }
    });
    let hands =
        [Side::Left, Side::Right].map(|side| match (clip.hand(i0, side), clip.hand(i1, side)) {
            (Some(h0), _) if a == 0.0 => Some(h0),
            (Some(h0), Some(h1)) => Some(std::array::from_fn(|k| {
                std::array::from_fn(|c| h0[k][c] + (h1[k][c] - h0[k][c]) * a)
            })),
            (Some(h0), None) if a < 0.5 => Some(h0),
            (None, Some(h1)) if a >= 0.5 => Some(h1),
            _ => None,
        });
    KeypointSample { body, hands }
}

/// Output frames of a clip at `hz`: every `1/hz` from 0 up to the last source frame's time, as
/// the SMPL-X path resamples ([`crate::body::retarget_clip`]).
pub(super) fn output_frames(clip: &KeypointClip, hz: f64) -> Result<usize, String> {
    let last_time = (clip.frames() - 1) as f64 / clip.fps;
    // Bounded before anything is allocated for them (one control tick more than the span).
    signbot_core::limits::frames_for(
        "the keypoint clip at the control rate",
        last_time + 1.0 / hz,
        hz,
    )?;
    Ok((last_time * hz + 1e-9).floor() as usize + 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use signbot_core::motion::skeleton::HumanSkeleton;
    use signbot_core::motion::SmplxClip;

    fn clip(frames: usize) -> KeypointClip {
        let mut poses = vec![0.0; frames * 165];
        for f in 0..frames {
            // The left elbow bends over the clip.
            poses[f * 165 + 18 * 3 + 1] = 0.3 * f as f64;
        }
        let smplx = SmplxClip {
            fps: 10.0,
            poses,
            trans: vec![0.0; frames * 3],
            betas: vec![],
            flat_hand_mean: true,
            text: None,
        };
        KeypointClip::from_smplx(&smplx, &HumanSkeleton::default()).unwrap()
    }

    #[test]
    fn interpolates_between_frames_and_keeps_the_ends() {
        let c = clip(3);
        let s = sample(&c, 0.05);
        let w0 = c.body_point(0, BodyPoint::LeftWrist);
        let w1 = c.body_point(1, BodyPoint::LeftWrist);
        assert!((s.point(BodyPoint::LeftWrist) - 0.5 * (w0 + w1)).norm() < 1e-12);
        let end = sample(&c, 10.0);
        assert_eq!(
            end.point(BodyPoint::LeftWrist),
            c.body_point(2, BodyPoint::LeftWrist)
        );
        assert_eq!(output_frames(&c, 50.0), Ok(11));
    }

    #[test]
    fn output_frames_past_the_frame_limit_are_refused() {
        // 0.2 s at 20 MHz: 4 million frames, over MAX_FRAMES (2 million).
        let c = clip(3);
        let e = output_frames(&c, 2e7).unwrap_err();
        assert!(e.contains("over the limit of 2000000"), "{e}");
    }

    #[test]
    fn a_hand_missing_in_one_neighbour_comes_from_the_nearer_one_only() {
        let mut c = clip(3);
        c.hand_present[1][1] = false;
        // 0.02 s: 0.2 of the way from frame 0 (present) to frame 1 (absent).
        let near = sample(&c, 0.02);
        assert_eq!(near.hand(Side::Right), c.hand(0, Side::Right).as_ref());
        assert!(sample(&c, 0.08).hand(Side::Right).is_none());
        assert!(sample(&c, 0.1).hand(Side::Right).is_none());
        assert_eq!(
            sample(&c, 0.16).hand(Side::Right),
            c.hand(2, Side::Right).as_ref()
        );
        assert!(sample(&c, 0.08).hand(Side::Left).is_some());
    }
}
