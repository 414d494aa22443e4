//! Retargeting keypoint clips — real signers as a pose estimator (MediaPipe holistic) sees them —
//! onto a robot (paper §IV-A, for keypoints instead of SMPL-X poses).
//!
//! [`retarget_keypoints`] resamples the clip to the embodiment's control rate (body points
//! linearly; a hand only where the estimator saw it, see below), then per frame:
//!
//! 1. **Arms** (embodiments with a body map holding shoulder, elbow and wrist entries, e.g. the
//!    humanoids): the shoulder, elbow and wrist keypoints and the palm's orientation become an
//!    SMPL-X arm pose on a skeleton with the robot's proportions, which the body retargeter
//!    ([`crate::body`]: dual T-pose rotation transfer, then the IK refinement of the hand points)
//!    turns into joint angles. The robot's elbow and wrist land on the human segment directions
//!    times the robot's own upper-arm and forearm lengths from the robot's shoulder. Details and
//!    reasons: `arms.rs` (below, [`KeypointRetargetOptions::arms`]). Legs, root and torso stay at
//!    the default stance (the lower-body controller balances).
//! 2. **Hands**, for every `[[retarget.hand]]` entry of the manifest: the 21 landmarks of that
//!    side in dex-retargeting's operator frame ([`crate::hand::operator_frame_keypoints`],
//!    which mirrors a left hand onto a right one, so each side needs no special case), scaled
//!    about the wrist so that wrist → middle MCP is as long as on the built-in skeleton
//!    ([`HumanSkeleton::default`]; [`KeypointRetargetOptions::normalize_hand_size`]), then the
//!    vector method ([`crate::hand::HandRetargeter`], AnyTeleop / dex-retargeting). Scaling to a
//!    length on the palm's rigid part makes the result independent of the estimator's scale and
//!    of the signer's hand size while keeping the hand's shape, and the manifest's `scaling`
//!    then means what it means for the SMPL-X path (a clip made from SMPL-X on the built-in
//!    skeleton is not changed at all).
//! 3. Frames where a hand is absent (or unusable: its palm degenerate — wrist, index MCP and
//!    middle MCP collinear — or a landmark farther from the wrist than 1.5 × the built-in
//!    hand's farthest, in wrist → middle MCP lengths, which real estimates produce) **hold** the last retargeted pose of that hand; before the first frame with the
//!    hand, the first one's (so a hand that enters late does not sweep in from the default
//!    pose); a hand never seen stays at the default pose. The wrist rotation of the arm is held
//!    likewise. The report counts these frames.
//!
//! The robot's keypoints come from forward kinematics, velocities from central differences, as
//! for SMPL-X clips ([`crate::retarget_clip_full`]).
//!
//! # Example
//! ```
//! use signbot_core::embodiment::EmbodimentSpec;
//! use signbot_core::motion::keypoints::KeypointClip;
//! use signbot_core::motion::{skeleton::HumanSkeleton, SmplxClip, POSE_VALUES};
//! use signbot_retarget::keypoints::{retarget_keypoints, KeypointRetargetOptions};
//!
//! let spec = EmbodimentSpec::from_manifest_file(concat!(
//!     env!("CARGO_MANIFEST_DIR"),
//!     "/../../embodiments/linker_hand/linker_hand.toml"
//! ))?;
//! let smplx = SmplxClip {
//!     fps: 25.0,
//!     poses: vec![0.0; 10 * POSE_VALUES],
//!     trans: vec![0.0; 10 * 3],
//!     betas: vec![],
//!     flat_hand_mean: true,
//!     text: None,
//! };
//! let clip = KeypointClip::from_smplx(&smplx, &HumanSkeleton::default())?;
//! let (reference, report) =
//!     retarget_keypoints(&spec, &clip, &KeypointRetargetOptions::default())?;
//! assert_eq!(reference.frames(), 19); // 0.36 s at 50 Hz
//! assert!(report.hand_error_mm.unwrap().mean < 30.0);
//! assert!(report.arm_error_mm.is_none()); // a hand alone has no arm
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod arms;
mod hands;
mod sample;

use signbot_core::embodiment::EmbodimentSpec;
use signbot_core::kinematics;
use signbot_core::model::StateError;
use signbot_core::motion::keypoints::{KeypointClip, KeypointClipError};
use signbot_core::motion::skeleton::HumanSkeleton;
use signbot_core::motion::RobotReference;
use signbot_core::side::Side;

use crate::body::{
    matched_skeleton, BodyRetargetError, BodyRetargetOptions, BodyRetargetReport, HandPoint,
    IkOptions, RootMode,
};
use crate::hand::HandRetargetError;
use arms::ArmStage;
use hands::HandTrack;
use sample::{output_frames, sample, KeypointSample};

/// Options of [`retarget_keypoints`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct KeypointRetargetOptions {
    /// Retarget the hands by the manifest's `[[retarget.hand]]` entries (default true; false
    /// leaves the hand DoFs at the default pose).
    pub hands: bool,
    /// Retarget the arms when the manifest has a body map with complete arms (default true;
    /// false leaves the body at the default pose).
    pub arms: bool,
    /// Scale each hand's landmarks so that wrist → middle MCP is as long as on the built-in
    /// skeleton before the vector method (default true; see the module docs). False feeds the
    /// landmarks as they are, which suits metric landmarks of a hand the size of the built-in
    /// skeleton's only.
    pub normalize_hand_size: bool,
    /// The body retargeter's IK refinement of the hand points for the arms
    /// ([`BodyRetargetOptions::ik`]); `None`: rotation transfer alone. Default: the body's
    /// defaults with a posture weight of 0.1 m/rad instead of 0.01 — keypoint arms are often
    /// straight, where the hand-point IK would otherwise swing the elbow far for millimetres
    /// (H1, an arm pointing forward: elbow and wrist errors mean / max 20 / 72 mm at 0.01,
    /// 8 / 15 mm at 0.1; a signing clip from SMPL-X: 2.7 / 7.6 mm and 3.1 / 5.4 mm).
    pub ik: Option<IkOptions>,
    /// The point of each hand the IK places ([`BodyRetargetOptions::hand_point`]).
    pub hand_point: HandPoint,
}

impl Default for KeypointRetargetOptions {
    fn default() -> Self {
        let body = BodyRetargetOptions::default();
        Self {
            hands: true,
            arms: true,
            normalize_hand_size: true,
            ik: body.ik.map(|ik| IkOptions {
                posture_weight: 0.1,
                ..ik
            }),
            hand_point: body.hand_point,
        }
    }
}

/// Mean and largest value of an error \[mm\] over its samples.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ErrorStats {
    /// Mean \[mm\].
    pub mean: f64,
    /// Largest \[mm\].
    pub max: f64,
    /// Number of samples.
    pub samples: usize,
}

impl ErrorStats {
    /// The statistics of several sets of samples together (`None` when there are none).
    pub fn combine<'a>(parts: impl IntoIterator<Item = &'a ErrorStats>) -> Option<ErrorStats> {
        let mut total = ErrorStats::default();
        let mut sum = 0.0;
        for p in parts {
            sum += p.mean * p.samples as f64;
            total.samples += p.samples;
            total.max = total.max.max(p.max);
        }
        (total.samples > 0).then(|| ErrorStats {
            mean: sum / total.samples as f64,
            ..total
        })
    }
}

/// What happened to one hand of the manifest (one `[[retarget.hand]]` entry).
#[derive(Debug, Clone, PartialEq)]
pub struct HandTrackReport {
    /// Which hand.
    pub side: Side,
    /// Output frames retargeted from the landmarks.
    pub retargeted_frames: usize,
    /// Output frames that held a pose because the hand was absent or degenerate.
    pub held_frames: usize,
    /// Of the held frames, those in which the hand was present but its palm degenerate or the
    /// hand implausible (a landmark thrown far off the hand; see the module docs).
    pub degenerate_frames: usize,
    /// The vector method's error over the retargeted frames: per frame the mean over the
    /// configured vectors of `‖r_i − s·h_i‖` (robot vector at the output values against the
    /// scaled, size-normalized human vector, palm frame) \[mm\]. `None` if no frame was
    /// retargeted.
    pub error_mm: Option<ErrorStats>,
}

/// What [`retarget_keypoints`] did and how well it matched.
#[derive(Debug, Clone, PartialEq)]
pub struct KeypointRetargetReport {
    /// Output frames (at the control rate).
    pub frames: usize,
    /// Frames of the clip.
    pub source_frames: usize,
    /// The vector method's error over all retargeted hand frames of every hand (see
    /// [`HandTrackReport::error_mm`]); `None` when no hand was retargeted.
    pub hand_error_mm: Option<ErrorStats>,
    /// The distances of the robot's elbow and wrist centres from the scaled human targets (the
    /// human segment directions times the robot's segment lengths from the robot's shoulder),
    /// one sample per point, arm and frame \[mm\]; `None` for an embodiment without arms.
    pub arm_error_mm: Option<ErrorStats>,
    /// Per `[[retarget.hand]]` entry, in manifest order.
    pub hands: Vec<HandTrackReport>,
    /// The body retargeter's report (joint clamps, decomposition residuals, IK hand-point
    /// errors) when the arms were retargeted.
    pub body: Option<BodyRetargetReport>,
}

impl KeypointRetargetReport {
    /// Output frames in which a hand of `side` held its pose (absent or degenerate), summed over
    /// that side's hand entries; 0 when the embodiment has no hand of that side.
    pub fn held_frames(&self, side: Side) -> usize {
        self.hands
            .iter()
            .filter(|h| h.side == side)
            .map(|h| h.held_frames)
            .sum()
    }
}

/// Why a keypoint clip could not be retargeted.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum KeypointRetargetError {
    /// The clip is malformed (shapes, frame rate, non-finite values, fewer than two frames, no
    /// hand anywhere).
    #[error("invalid keypoint clip: {source}")]
    InvalidClip {
        /// What is wrong with it.
        #[source]
        source: KeypointClipError,
    },
    /// The clip at the control rate would have more frames than
    /// [`signbot_core::limits::MAX_FRAMES`]: refused before anything is allocated for them.
    #[error("{detail}")]
    TooManyFrames {
        /// The duration, the rate and the frames they make.
        detail: String,
    },
    /// Nothing of the embodiment can be driven by keypoints (with the options given).
    #[error(
        "embodiment '{embodiment}' has nothing to retarget keypoints onto: no [[retarget.hand]] \
         entry and no body map with a complete arm (shoulder, elbow and wrist entries), or both \
         turned off in the options"
    )]
    NothingToRetarget {
        /// The embodiment's name.
        embodiment: String,
    },
    /// A hand retargeter could not be built from the manifest's configuration.
    #[error("{side:?} hand retargeting configuration: {source}")]
    HandSetup {
        /// Which hand.
        side: Side,
        /// Its error.
        #[source]
        source: HandRetargetError,
    },
    /// Retargeting a hand failed in a frame.
    #[error("{side:?} hand at output frame {frame}: {source}")]
    Hand {
        /// Which hand.
        side: Side,
        /// The output frame.
        frame: usize,
        /// Its error.
        #[source]
        source: HandRetargetError,
    },
    /// The body retargeter (arms) failed.
    #[error("arms: {source}")]
    Body {
        /// Its error.
        #[source]
        source: BodyRetargetError,
    },
    /// The robot's forward kinematics rejected a configuration.
    #[error("robot kinematics at output frame {frame}: {source}")]
    Kinematics {
        /// The output frame.
        frame: usize,
        /// Its error.
        #[source]
        source: StateError,
    },
}

impl From<BodyRetargetError> for KeypointRetargetError {
    fn from(source: BodyRetargetError) -> Self {
        Self::Body { source }
    }
}

/// The built-in skeleton's wrist → middle MCP length of a hand \[m\], the size hands are
/// normalized to.
fn reference_hand_size(side: Side) -> f64 {
    let skeleton = HumanSkeleton::default();
    let rest = skeleton.rest_positions();
    let s = side.index();
    (rest[28 + 15 * s] - rest[20 + s]).norm()
}

/// Retargets a keypoint clip onto an embodiment at its control rate (see the module docs): the
/// arms by the body retargeter on the keypoints' segment directions, the hands by the vector
/// method on their landmarks. Returns the reference and what happened.
pub fn retarget_keypoints(
    spec: &EmbodimentSpec,
    clip: &KeypointClip,
    options: &KeypointRetargetOptions,
) -> Result<(RobotReference, KeypointRetargetReport), KeypointRetargetError> {
    clip.validate()
        .map_err(|source| KeypointRetargetError::InvalidClip { source })?;
    let model = spec.model();
    let qo = model.q_offset();
    let hz = spec.rates().control_hz;
    let frames = output_frames(clip, hz)
        .map_err(|detail| KeypointRetargetError::TooManyFrames { detail })?;
    let samples: Vec<KeypointSample> = (0..frames).map(|k| sample(clip, k as f64 / hz)).collect();
    let default_q = spec.default_configuration();

    let mut tracks = Vec::new();
    if options.hands {
        for config in spec.hand_retarget() {
            let size = options
                .normalize_hand_size
                .then(|| reference_hand_size(config.side));
            let mut track = HandTrack::new(model, config, &default_q, size).map_err(|source| {
                KeypointRetargetError::HandSetup {
                    side: config.side,
                    source,
                }
            })?;
            let side = track.side();
            let first = samples
                .iter()
                .filter_map(|s| s.hand(side))
                .find(|l| track.operator_keypoints(l).is_some());
            track
                .prime(first)
                .map_err(|source| KeypointRetargetError::Hand {
                    side,
                    frame: 0,
                    source,
                })?;
            tracks.push(track);
        }
    }
    let want_arms = options.arms && spec.body_retarget().is_some();
    let skeleton = if want_arms {
        Some(matched_skeleton(spec)?)
    } else {
        None
    };
    let body_options = BodyRetargetOptions {
        root: RootMode::Fixed,
        ik: options.ik,
        hand_point: options.hand_point,
        ..BodyRetargetOptions::default()
    };
    let mut arms = match &skeleton {
        Some(s) => ArmStage::new(spec, s, &body_options)?,
        None => None,
    };
    if tracks.is_empty() && arms.is_none() {
        return Err(KeypointRetargetError::NothingToRetarget {
            embodiment: spec.name().to_owned(),
        });
    }
    if let Some(a) = arms.as_mut() {
        let first = [Side::Left, Side::Right].map(|side| {
            samples
                .iter()
                .find(|s| s.hand(side).and_then(arms::palm_frame).is_some())
        });
        a.prime(first);
    }

    let mut recorded = crate::ReferenceFrames::with_capacity(spec, frames);
    let mut configuration = default_q.clone();
    let mut data = model.data();
    let mut written: Vec<(usize, f64)> = Vec::new();
    for (k, s) in samples.iter().enumerate() {
        if let Some(a) = arms.as_mut() {
            configuration.copy_from_slice(a.step(s)?);
        }
        written.clear();
        for track in tracks.iter_mut() {
            let side = track.side();
            let values = track
                .step(s.hand(side))
                .map_err(|source| KeypointRetargetError::Hand {
                    side,
                    frame: k,
                    source,
                })?
                .to_vec();
            written.extend(track.dofs().iter().copied().zip(values));
        }
        for &(d, v) in &written {
            configuration[qo + d] = v;
        }
        kinematics::forward_kinematics(model, &mut data, &configuration)
            .map_err(|source| KeypointRetargetError::Kinematics { frame: k, source })?;
        if let Some(a) = arms.as_mut() {
            a.set_hands(&written);
            a.measure(&data);
        }
        recorded.push(spec, &data, &configuration);
    }
    let reference = recorded.finish(spec, hz, clip.text.clone());
    let hands: Vec<HandTrackReport> = tracks.iter().map(HandTrack::report).collect();
    let report = KeypointRetargetReport {
        frames,
        source_frames: clip.frames(),
        hand_error_mm: ErrorStats::combine(hands.iter().filter_map(|h| h.error_mm.as_ref())),
        arm_error_mm: arms.as_ref().map(ArmStage::error),
        hands,
        body: arms.as_ref().map(ArmStage::body_report),
    };
    Ok((reference, report))
}

#[cfg(test)]
mod tests;
