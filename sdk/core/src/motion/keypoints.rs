//! A clip of human keypoints: what pose estimators (MediaPipe holistic, OpenPose) see of a
//! signer, per frame a few body landmarks and the 21 landmarks of each hand.
//!
//! **Frame.** The signer's body frame: **z up, x forward** (the way the signer faces), **y to the
//! signer's left**, right-handed; metres. The origin is the midpoint of the shoulders, averaged
//! over the clip (so the body may move within the clip). Readers put the points there: a
//! camera's frame (x right, y down, z away) is turned so that the signer faces +x.
//!
//! **Scale.** Metres when the source has a metric scale (MediaPipe's world landmarks, an SMPL-X
//! clip); otherwise the points are normalized so that the clip's median shoulder width is
//! [`NOMINAL_SHOULDER_WIDTH`] ([`KeypointScale`] says which).
//!
//! **Missing points.** A hand that the estimator did not see in a frame is absent
//! ([`KeypointClip::hand`] returns `None`); readers fill short gaps by interpolation and leave
//! longer ones absent. Body points are always present (readers fill or refuse).
//!
//! # Example
//! ```
//! use signbot_core::motion::keypoints::KeypointClip;
//! use signbot_core::motion::skeleton::HumanSkeleton;
//! use signbot_core::motion::SmplxClip;
//! use signbot_core::side::Side;
//!
//! let clip = SmplxClip {
//!     fps: 30.0,
//!     poses: vec![0.0; 2 * 165],
//!     trans: vec![0.0; 2 * 3],
//!     betas: vec![],
//!     flat_hand_mean: true,
//!     text: None,
//! };
//! let keypoints = KeypointClip::from_smplx(&clip, &HumanSkeleton::default()).unwrap();
//! assert_eq!(keypoints.frames(), 2);
//! // T-pose: the left wrist is far out to the signer's left (+y).
//! assert!(keypoints.body_point(0, keypoints::BodyPoint::LeftWrist).y > 0.5);
//! assert!(keypoints.hand(0, Side::Right).is_some());
//! # use signbot_core::motion::keypoints;
//! ```

use nalgebra::{Matrix3, Vector3};

use super::clip::{ClipError, SmplxClip};
use super::skeleton::{HumanSkeleton, SkeletonError, HAND_KEYPOINT_COUNT};
use crate::side::Side;
use crate::spatial::Se3;

/// The shoulder width \[m\] that scale-free clips are normalized to: the built-in adult skeleton's
/// distance between the shoulder joints (SMPL-X joints 16 and 17).
pub const NOMINAL_SHOULDER_WIDTH: f64 = 0.3723;

/// The body landmarks of a keypoint clip, in storage order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BodyPoint {
    /// The chin (MediaPipe face landmark 152; SMPL-X: the skeleton's chin landmark).
    Chin,
    /// The signer's left shoulder.
    LeftShoulder,
    /// The signer's right shoulder.
    RightShoulder,
    /// The signer's left elbow.
    LeftElbow,
    /// The signer's right elbow.
    RightElbow,
    /// The signer's left wrist.
    LeftWrist,
    /// The signer's right wrist.
    RightWrist,
    /// The signer's left hip.
    LeftHip,
    /// The signer's right hip.
    RightHip,
}

impl BodyPoint {
    /// Every body point, in storage order.
    pub const ALL: [BodyPoint; BODY_POINT_COUNT] = [
        BodyPoint::Chin,
        BodyPoint::LeftShoulder,
        BodyPoint::RightShoulder,
        BodyPoint::LeftElbow,
        BodyPoint::RightElbow,
        BodyPoint::LeftWrist,
        BodyPoint::RightWrist,
        BodyPoint::LeftHip,
        BodyPoint::RightHip,
    ];

    /// The point's index in a frame's body points.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The shoulder of a side.
    pub fn shoulder(side: Side) -> Self {
        match side {
            Side::Left => BodyPoint::LeftShoulder,
            Side::Right => BodyPoint::RightShoulder,
        }
    }

    /// The elbow of a side.
    pub fn elbow(side: Side) -> Self {
        match side {
            Side::Left => BodyPoint::LeftElbow,
            Side::Right => BodyPoint::RightElbow,
        }
    }

    /// The wrist of a side.
    pub fn wrist(side: Side) -> Self {
        match side {
            Side::Left => BodyPoint::LeftWrist,
            Side::Right => BodyPoint::RightWrist,
        }
    }

    /// The hip of a side.
    pub fn hip(side: Side) -> Self {
        match side {
            Side::Left => BodyPoint::LeftHip,
            Side::Right => BodyPoint::RightHip,
        }
    }

    /// A snake-case name (`left_wrist`).
    pub fn name(self) -> &'static str {
        match self {
            BodyPoint::Chin => "chin",
            BodyPoint::LeftShoulder => "left_shoulder",
            BodyPoint::RightShoulder => "right_shoulder",
            BodyPoint::LeftElbow => "left_elbow",
            BodyPoint::RightElbow => "right_elbow",
            BodyPoint::LeftWrist => "left_wrist",
            BodyPoint::RightWrist => "right_wrist",
            BodyPoint::LeftHip => "left_hip",
            BodyPoint::RightHip => "right_hip",
        }
    }
}

/// Number of body points per frame.
pub const BODY_POINT_COUNT: usize = 9;

/// Where a keypoint clip's scale comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KeypointScale {
    /// Metres as measured (MediaPipe world landmarks, an SMPL-X body).
    Metric,
    /// Normalized: the median shoulder width is [`NOMINAL_SHOULDER_WIDTH`] (image coordinates).
    ShoulderWidth,
}

/// Human keypoints over time. See the [module docs](self) for the frame, scale and gaps.
#[derive(Debug, Clone, PartialEq)]
pub struct KeypointClip {
    /// Frames per second, in [`crate::limits::FPS_RANGE`].
    pub fps: f64,
    /// `frames × BODY_POINT_COUNT × 3` body points \[m\], row-major by frame, [`BodyPoint`] order.
    pub body: Vec<f64>,
    /// Per hand (`[left, right]`), `frames × 21 × 3` landmarks \[m\] in MediaPipe order (0 wrist;
    /// 1–4 thumb; 5–8 index; 9–12 middle; 13–16 ring; 17–20 little); absent frames hold zeros.
    pub hands: [Vec<f64>; 2],
    /// Per hand (`[left, right]`), per frame: whether the hand is there.
    pub hand_present: [Vec<bool>; 2],
    /// Where the scale comes from.
    pub scale: KeypointScale,
    /// Whether the points have depth (false for a 2-D source: x, the depth, is 0 throughout).
    pub depth: bool,
    /// The text or gloss the clip signs, when known.
    pub text: Option<String>,
}

/// Why a keypoint clip is not usable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum KeypointClipError {
    /// The clip's arrays (or frame rate) are inconsistent.
    #[error(transparent)]
    Clip(#[from] ClipError),
    /// The clip has fewer than two frames (a motion needs at least two).
    #[error("the clip has {frames} frame(s); a motion needs at least 2")]
    TooShort {
        /// Frames.
        frames: usize,
    },
    /// No hand is present in any frame.
    #[error("no hand is present in any of the {frames} frames")]
    NoHands {
        /// Frames.
        frames: usize,
    },
    /// The SMPL-X skeleton could not be evaluated.
    #[error("SMPL-X forward kinematics: {0}")]
    Skeleton(#[from] SkeletonError),
}

/// Rotation from SMPL-X's canonical frame (y up, facing +z, x to the body's left) to the signer
/// frame (z up, x forward, y left): `p_signer = R p_smplx`.
pub fn smplx_to_signer() -> Matrix3<f64> {
    Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0)
}

impl KeypointClip {
    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.body.len() / (3 * BODY_POINT_COUNT)
    }

    /// Duration \[s\] (frames / fps).
    pub fn duration(&self) -> f64 {
        self.frames() as f64 / self.fps
    }

    /// A body point of a frame.
    pub fn body_point(&self, frame: usize, point: BodyPoint) -> Vector3<f64> {
        let i = (frame * BODY_POINT_COUNT + point.index()) * 3;
        Vector3::new(self.body[i], self.body[i + 1], self.body[i + 2])
    }

    /// The 21 landmarks of a hand in a frame, `None` when the hand is absent.
    pub fn hand(&self, frame: usize, side: Side) -> Option<[[f64; 3]; HAND_KEYPOINT_COUNT]> {
        let s = side.index();
        if !self.hand_present[s].get(frame).copied().unwrap_or(false) {
            return None;
        }
        let base = frame * HAND_KEYPOINT_COUNT * 3;
        let values = &self.hands[s][base..base + HAND_KEYPOINT_COUNT * 3];
        Some(std::array::from_fn(|k| {
            [values[3 * k], values[3 * k + 1], values[3 * k + 2]]
        }))
    }

    /// Frames in which a hand is present.
    pub fn hand_frames(&self, side: Side) -> usize {
        self.hand_present[side.index()]
            .iter()
            .filter(|&&p| p)
            .count()
    }

    /// The shoulder width of a frame \[m\].
    pub fn shoulder_width(&self, frame: usize) -> f64 {
        (self.body_point(frame, BodyPoint::LeftShoulder)
            - self.body_point(frame, BodyPoint::RightShoulder))
        .norm()
    }

    /// Checks the frame rate ([`crate::limits::FPS_RANGE`]), the array lengths, finite values, at
    /// least two frames and a hand in at least one frame.
    pub fn validate(&self) -> Result<(), KeypointClipError> {
        if crate::limits::check_fps("fps", self.fps).is_err() {
            return Err(ClipError::BadFps { fps: self.fps }.into());
        }
        let frames = self.frames();
        let shape = |what: &'static str, got: usize, expected: usize| {
            if got == expected {
                Ok(())
            } else {
                Err(ClipError::Shape {
                    what,
                    got,
                    expected,
                    frames,
                })
            }
        };
        shape("body", self.body.len(), frames * BODY_POINT_COUNT * 3)?;
        for (s, what) in [(0, "left hand"), (1, "right hand")] {
            shape(what, self.hands[s].len(), frames * HAND_KEYPOINT_COUNT * 3)?;
            shape("hand presence", self.hand_present[s].len(), frames)?;
        }
        let finite = |what: &'static str, values: &[f64], width: usize| match values
            .iter()
            .position(|x| !x.is_finite())
        {
            None => Ok(()),
            Some(i) => Err(ClipError::NonFinite {
                what,
                frame: i / width,
                index: i % width,
                value: values[i],
            }),
        };
        finite("body", &self.body, BODY_POINT_COUNT * 3)?;
        finite("left hand", &self.hands[0], HAND_KEYPOINT_COUNT * 3)?;
        finite("right hand", &self.hands[1], HAND_KEYPOINT_COUNT * 3)?;
        if frames < 2 {
            return Err(KeypointClipError::TooShort { frames });
        }
        if self.hand_frames(Side::Left) + self.hand_frames(Side::Right) == 0 {
            return Err(KeypointClipError::NoHands { frames });
        }
        Ok(())
    }

    /// The keypoints of an SMPL-X clip by the skeleton's forward kinematics, the root orientation
    /// and translation removed (the signer frame is the body's own), in metres; both hands
    /// present in every frame.
    ///
    /// Mean-relative hand poses (`flat_hand_mean = false`) need a skeleton that carries the mean
    /// hand ([`HumanSkeleton::with_hands_mean`]).
    pub fn from_smplx(
        clip: &SmplxClip,
        skeleton: &HumanSkeleton,
    ) -> Result<Self, KeypointClipError> {
        clip.validate()?;
        let mean = if clip.flat_hand_mean {
            None
        } else {
            Some(
                skeleton
                    .hands_mean()
                    .ok_or(SkeletonError::MissingHandMean { side: Side::Left })?,
            )
        };
        let frames = clip.frames();
        let rest = skeleton.rest_positions();
        let to_signer = smplx_to_signer();
        let mut joints = vec![Se3::identity(); super::smplx::JOINT_COUNT];
        let mut pose = vec![0.0; super::clip::POSE_VALUES];
        let mut body = Vec::with_capacity(frames * BODY_POINT_COUNT * 3);
        let mut hands = [
            Vec::with_capacity(frames * HAND_KEYPOINT_COUNT * 3),
            Vec::with_capacity(frames * HAND_KEYPOINT_COUNT * 3),
        ];
        for f in 0..frames {
            pose.copy_from_slice(clip.pose(f));
            if let Some(mean) = mean {
                for (k, m) in mean[0].iter().enumerate() {
                    pose[75 + k] += m;
                }
                for (k, m) in mean[1].iter().enumerate() {
                    pose[120 + k] += m;
                }
            }
            // Root orientation removed: the signer frame is the body's own.
            pose[..3].fill(0.0);
            skeleton.forward_with_root_into(&pose, &Matrix3::identity(), &rest[0], &mut joints)?;
            let chin = skeleton.chin(&joints);
            let points = [
                chin,
                joints[16].translation,
                joints[17].translation,
                joints[18].translation,
                joints[19].translation,
                joints[20].translation,
                joints[21].translation,
                joints[1].translation,
                joints[2].translation,
            ];
            for p in points {
                body.extend((to_signer * p).iter());
            }
            for side in [Side::Left, Side::Right] {
                for p in skeleton.hand_keypoints_from(&joints, side) {
                    hands[side.index()].extend((to_signer * Vector3::from(p)).iter());
                }
            }
        }
        let mut out = Self {
            fps: clip.fps,
            body,
            hands,
            hand_present: [vec![true; frames], vec![true; frames]],
            scale: KeypointScale::Metric,
            depth: true,
            text: clip.text.clone(),
        };
        out.centre_on_shoulders();
        Ok(out)
    }

    /// Moves the origin to the shoulders' midpoint averaged over the clip (the module's frame).
    pub fn centre_on_shoulders(&mut self) {
        let frames = self.frames();
        if frames == 0 {
            return;
        }
        let centre = (0..frames)
            .map(|f| {
                0.5 * (self.body_point(f, BodyPoint::LeftShoulder)
                    + self.body_point(f, BodyPoint::RightShoulder))
            })
            .sum::<Vector3<f64>>()
            / frames as f64;
        let shift = |values: &mut [f64]| {
            for p in values.chunks_exact_mut(3) {
                for (v, c) in p.iter_mut().zip(centre.iter()) {
                    *v -= c;
                }
            }
        };
        shift(&mut self.body);
        for s in 0..2 {
            for (f, present) in self.hand_present[s].iter().enumerate() {
                if *present {
                    let base = f * HAND_KEYPOINT_COUNT * 3;
                    shift(&mut self.hands[s][base..base + HAND_KEYPOINT_COUNT * 3]);
                }
            }
        }
    }

    /// Frames `[start, end)` as a clip of their own (end clamped to the clip).
    pub fn slice(&self, start: usize, end: usize) -> Self {
        let end = end.min(self.frames());
        let start = start.min(end);
        let b = BODY_POINT_COUNT * 3;
        let h = HAND_KEYPOINT_COUNT * 3;
        Self {
            fps: self.fps,
            body: self.body[start * b..end * b].to_vec(),
            hands: [
                self.hands[0][start * h..end * h].to_vec(),
                self.hands[1][start * h..end * h].to_vec(),
            ],
            hand_present: [
                self.hand_present[0][start..end].to_vec(),
                self.hand_present[1][start..end].to_vec(),
            ],
            scale: self.scale,
            depth: self.depth,
            text: self.text.clone(),
        }
    }
}

/// The skeleton's body points standing with the arms hanging (the shoulders turned 75° down from
/// the T-pose), in the signer frame about the shoulders' midpoint, [`BodyPoint`] order: where a
/// clip or a robot that lacks a point has it, by the human's proportions.
pub fn hanging_arms_body(
    skeleton: &HumanSkeleton,
) -> Result<[Vector3<f64>; BODY_POINT_COUNT], KeypointClipError> {
    let mut poses = vec![0.0; 2 * super::clip::POSE_VALUES];
    for frame in poses.chunks_exact_mut(super::clip::POSE_VALUES) {
        // SMPL-X joints 16/17 (shoulders) about their z axis: left arm down is −z, right +z.
        frame[16 * 3 + 2] = -75f64.to_radians();
        frame[17 * 3 + 2] = 75f64.to_radians();
    }
    let clip = SmplxClip {
        fps: 1.0,
        poses,
        trans: vec![0.0; 6],
        betas: Vec::new(),
        flat_hand_mean: true,
        text: None,
    };
    let k = KeypointClip::from_smplx(&clip, skeleton)?;
    Ok(std::array::from_fn(|i| k.body_point(0, BodyPoint::ALL[i])))
}

/// Human motion in either representation: an SMPL-X clip or keypoints.
#[derive(Debug, Clone, PartialEq)]
pub enum HumanMotion {
    /// SMPL-X poses (AMASS, SignAvatars, SOKE, the lexicon's synthesizer, signbot's clip files).
    Smplx(SmplxClip),
    /// Keypoints (pose-format `.pose` files).
    Keypoints(KeypointClip),
}

impl HumanMotion {
    /// Frames per second.
    pub fn fps(&self) -> f64 {
        match self {
            HumanMotion::Smplx(c) => c.fps,
            HumanMotion::Keypoints(c) => c.fps,
        }
    }

    /// Number of frames.
    pub fn frames(&self) -> usize {
        match self {
            HumanMotion::Smplx(c) => c.frames(),
            HumanMotion::Keypoints(c) => c.frames(),
        }
    }

    /// The text label, when known.
    pub fn text(&self) -> Option<&str> {
        match self {
            HumanMotion::Smplx(c) => c.text.as_deref(),
            HumanMotion::Keypoints(c) => c.text.as_deref(),
        }
    }

    /// Drops the text label (so a translator reads the motion, not the label).
    pub fn without_text(mut self) -> Self {
        match &mut self {
            HumanMotion::Smplx(c) => c.text = None,
            HumanMotion::Keypoints(c) => c.text = None,
        }
        self
    }

    /// The motion as keypoints (an SMPL-X clip by the skeleton's forward kinematics).
    pub fn to_keypoints(
        &self,
        skeleton: &HumanSkeleton,
    ) -> Result<KeypointClip, KeypointClipError> {
        match self {
            HumanMotion::Smplx(c) => KeypointClip::from_smplx(c, skeleton),
            HumanMotion::Keypoints(c) => Ok(c.clone()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tpose(frames: usize) -> SmplxClip {
        SmplxClip {
            fps: 30.0,
            poses: vec![0.0; frames * 165],
            trans: vec![0.0; frames * 3],
            betas: vec![],
            flat_hand_mean: true,
            text: Some("x".into()),
        }
    }

    #[test]
    fn smplx_tpose_lands_in_the_signer_frame() {
        let sk = HumanSkeleton::default();
        let k = KeypointClip::from_smplx(&tpose(3), &sk).unwrap();
        k.validate().unwrap();
        let l = k.body_point(0, BodyPoint::LeftShoulder);
        let r = k.body_point(0, BodyPoint::RightShoulder);
        // Origin at the shoulders' midpoint; left is +y; the chin is above and in front.
        assert!((l + r).norm() < 1e-9);
        assert!(l.y > 0.1 && r.y < -0.1);
        let chin = k.body_point(0, BodyPoint::Chin);
        assert!(chin.z > 0.05 && chin.x > 0.0, "{chin}");
        let hip = k.body_point(0, BodyPoint::LeftHip);
        assert!(hip.z < -0.3);
        // The left hand's middle tip is further out left than its wrist (T-pose).
        let hand = k.hand(0, Side::Left).unwrap();
        assert!(hand[12][1] > hand[0][1] + 0.1);
        assert_eq!(k.text.as_deref(), Some("x"));
    }

    #[test]
    fn nominal_shoulder_width_is_the_built_in_skeletons() {
        let sk = HumanSkeleton::default();
        let r = sk.rest_positions();
        let width = (r[16] - r[17]).norm();
        assert!(
            (width - NOMINAL_SHOULDER_WIDTH).abs() < 1e-4,
            "built-in shoulder width {width}"
        );
    }

    #[test]
    fn validate_refuses_one_frame_and_no_hands() {
        let sk = HumanSkeleton::default();
        let k = KeypointClip::from_smplx(&tpose(1), &sk).unwrap();
        assert_eq!(k.validate(), Err(KeypointClipError::TooShort { frames: 1 }));
        let mut k = KeypointClip::from_smplx(&tpose(4), &sk).unwrap();
        k.hand_present = [vec![false; 4], vec![false; 4]];
        assert_eq!(k.validate(), Err(KeypointClipError::NoHands { frames: 4 }));
        k.hand_present[1][2] = true;
        k.validate().unwrap();
        assert!(k.hand(1, Side::Right).is_none() && k.hand(2, Side::Right).is_some());
    }

    #[test]
    fn slice_keeps_frames_and_presence() {
        let sk = HumanSkeleton::default();
        let mut k = KeypointClip::from_smplx(&tpose(5), &sk).unwrap();
        k.hand_present[0][3] = false;
        let s = k.slice(2, 9);
        assert_eq!(s.frames(), 3);
        assert_eq!(s.hand_present[0], vec![true, false, true]);
        s.validate().unwrap();
    }
}
