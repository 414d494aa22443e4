//! Retargeting human sign motion to a robot: the body by the dual T-pose method with an IK
//! refinement (paper §IV-A), the hands by the AnyTeleop vector method; an embodiment without a
//! body map by IK on its arm keypoints ([`position`]).

#![warn(missing_docs)]

pub mod body;
pub mod hand;
pub mod keypoints;
pub mod position;

pub use keypoints::retarget_keypoints;

use body::{BodyRetargetError, BodyRetargetOptions, BodyRetargetReport, HandInput};
use hand::{operator_frame_keypoints, HandRetargeter};
use signbot_core::embodiment::EmbodimentSpec;
use signbot_core::motion::skeleton::HumanSkeleton;
use signbot_core::motion::{HumanMotion, RobotReference, SmplxClip};

/// Why [`retarget_motion`] failed: the retargeter that did.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RetargetError {
    /// An SMPL-X clip (the body and hand retargeters, or the keypoint IK without a body map).
    #[error(transparent)]
    Body(#[from] BodyRetargetError),
    /// A keypoint clip on an embodiment with a body map.
    #[error(transparent)]
    Keypoints(#[from] keypoints::KeypointRetargetError),
    /// A keypoint clip on an embodiment without a body map.
    #[error(transparent)]
    Position(#[from] position::PositionRetargetError),
}

/// Either kind of human motion retargeted with the defaults, as every front end does: an SMPL-X
/// clip by [`retarget_clip_full`] on `skeleton` (the hands whenever the skeleton can read the
/// clip's hand poses), a real signer's keypoints by IK on the arm keypoints and the vector
/// method on the hands ([`retarget_keypoints`]), or, for an embodiment without a body map (one
/// `embodiment new` inferred), by the keypoint-position IK ([`position`]).
pub fn retarget_motion(
    spec: &EmbodimentSpec,
    skeleton: &HumanSkeleton,
    motion: &HumanMotion,
) -> Result<RobotReference, RetargetError> {
    match motion {
        HumanMotion::Smplx(clip) => {
            let hands = clip.flat_hand_mean || skeleton.hands_mean().is_some();
            let options = BodyRetargetOptions::default();
            Ok(retarget_clip_full(spec, skeleton, clip, &options, hands)?.0)
        }
        HumanMotion::Keypoints(keypoints)
            if spec.body_retarget().is_none() && position::can_retarget(spec) =>
        {
            let options = position::PositionRetargetOptions::default();
            Ok(position::retarget_keypoint_positions(spec, keypoints, &options)?.0)
        }
        HumanMotion::Keypoints(keypoints) => {
            let options = keypoints::KeypointRetargetOptions::default();
            Ok(retarget_keypoints(spec, keypoints, &options)?.0)
        }
    }
}

/// A human clip retargeted with the defaults: the built-in skeleton, default body options, and
/// the hands too when the clip's hand poses are absolute ([`SmplxClip::flat_hand_mean`]); see
/// [`retarget_clip_full`].
pub fn retarget_clip(
    spec: &EmbodimentSpec,
    clip: &SmplxClip,
) -> Result<RobotReference, BodyRetargetError> {
    retarget_clip_full(
        spec,
        &HumanSkeleton::default(),
        clip,
        &BodyRetargetOptions::default(),
        clip.flat_hand_mean,
    )
    .map(|(reference, _report)| reference)
}

/// The whole retargeting pipeline of an embodiment: the body, then — when `hands` is true and the
/// manifest has `[[retarget.hand]]` entries — each hand by its vector retargeter, frame by frame.
///
/// An embodiment with hand maps but no body map (a hand on its own, like the Linker hand) is
/// retargeted by its hand maps alone, the rest of its joints held at the default pose.
///
/// Mean-relative hand poses (`flat_hand_mean = false`, SignAvatars, SOKE) need a skeleton that
/// carries the SMPL-X mean hand ([`HumanSkeleton::with_hands_mean`], e.g. from the model file
/// read by `signbot_motion_io::read_smplx_model`): the hand stage adds it
/// ([`HumanSkeleton::hand_keypoints`]). Without one (the built-in skeleton has none) such a clip
/// is refused rather than retargeted wrongly.
pub fn retarget_clip_full(
    spec: &EmbodimentSpec,
    skeleton: &HumanSkeleton,
    clip: &SmplxClip,
    options: &BodyRetargetOptions,
    hands: bool,
) -> Result<(RobotReference, BodyRetargetReport), BodyRetargetError> {
    let want_hands = hands && !spec.hand_retarget().is_empty();
    // No joint-by-joint map (an embodiment inferred from its URDF): the arm keypoints by IK.
    if spec.body_retarget().is_none() && position::can_retarget(spec) {
        let options = position::PositionRetargetOptions {
            hands: want_hands,
            ..position::PositionRetargetOptions::default()
        };
        return position::retarget_clip_positions(spec, skeleton, clip, &options)
            .map(|(reference, report)| {
                let report = BodyRetargetReport {
                    frames: report.frames,
                    ..BodyRetargetReport::default()
                };
                (reference, report)
            })
            .map_err(|source| BodyRetargetError::Position {
                source: Box::new(source),
            });
    }
    if !want_hands {
        return body::retarget_clip_with_hands(spec, skeleton, clip, options, None);
    }
    if !clip.flat_hand_mean && skeleton.hands_mean().is_none() {
        return Err(BodyRetargetError::InvalidOption {
            option: "hands",
            reason: "the clip's hand poses are relative to the SMPL-X mean hand (flat_hand_mean = \
                     false) and the skeleton carries no mean hand; give it hands_meanl/hands_meanr \
                     from the SMPL-X model file (HumanSkeleton::with_hands_mean) or retarget the \
                     body only"
                .into(),
        });
    }
    if spec.body_retarget().is_none() {
        return retarget_hands_only(spec, skeleton, clip);
    }
    let fixed = spec.default_configuration();
    let mut retargeters: Vec<HandRetargeter> = spec
        .hand_retarget()
        .iter()
        .map(|c| HandRetargeter::new(spec.model(), c, &fixed))
        .collect::<Result<_, _>>()
        .map_err(|e| BodyRetargetError::Hands {
            frame: 0,
            source: Box::new(e),
        })?;
    let mut stage = |input: &HandInput<'_>,
                     q: &mut [f64]|
     -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        for hand in retargeters.iter_mut() {
            let side = hand.side();
            let keypoints = input.keypoints(side)?;
            hand.retarget(&operator_frame_keypoints(&keypoints, side))?;
            for (&d, &v) in hand.dofs().iter().zip(hand.output()) {
                q[d] = v;
            }
        }
        Ok(())
    };
    body::retarget_clip_with_hands(spec, skeleton, clip, options, Some(&mut stage))
}

/// The hands of an embodiment without a body map, frame by frame at the control rate: each hand
/// map's vector retargeter on the clip's hand keypoints (in the operator frame, so the human arm
/// does not matter); the robot keypoints by forward kinematics; the root where the model puts it.
fn retarget_hands_only(
    spec: &EmbodimentSpec,
    skeleton: &HumanSkeleton,
    clip: &SmplxClip,
) -> Result<(RobotReference, BodyRetargetReport), BodyRetargetError> {
    use signbot_core::motion::POSE_VALUES;

    clip.validate()
        .map_err(|source| BodyRetargetError::InvalidClip { source })?;
    let model = spec.model();
    let mut configuration = spec.default_configuration();
    let mut retargeters: Vec<HandRetargeter> = spec
        .hand_retarget()
        .iter()
        .map(|c| HandRetargeter::new(model, c, &configuration))
        .collect::<Result<_, _>>()
        .map_err(|e| BodyRetargetError::Hands {
            frame: 0,
            source: Box::new(e),
        })?;
    let (qo, dof) = (model.q_offset(), model.dof());
    let hz = spec.rates().control_hz;
    let last_time = (clip.frames() - 1) as f64 / clip.fps;
    let frames = (last_time * hz + 1e-9).floor() as usize + 1;
    let keypoint_count = spec.keypoints().len();
    let mut q = Vec::with_capacity(frames * dof);
    let mut keypoints = Vec::with_capacity(frames * keypoint_count * 3);
    let mut data = model.data();
    let mut pose = vec![0.0; POSE_VALUES];
    for k in 0..frames {
        let trans = body::sample_clip(clip, k as f64 / hz, &mut pose);
        for hand in retargeters.iter_mut() {
            let side = hand.side();
            let human = skeleton
                .hand_keypoints(&pose, trans, side, clip.flat_hand_mean)
                .map_err(|e| BodyRetargetError::Hands {
                    frame: k,
                    source: Box::new(e),
                })?;
            hand.retarget(&operator_frame_keypoints(&human, side))
                .map_err(|e| BodyRetargetError::Hands {
                    frame: k,
                    source: Box::new(e),
                })?;
            for (&d, &v) in hand.dofs().iter().zip(hand.output()) {
                configuration[qo + d] = v;
            }
        }
        q.extend_from_slice(&configuration[qo..]);
        signbot_core::kinematics::forward_kinematics(model, &mut data, &configuration).map_err(
            |e| BodyRetargetError::Hands {
                frame: k,
                source: Box::new(e),
            },
        )?;
        for keypoint in spec.keypoints() {
            keypoints.extend(keypoint.position(model, &data).iter());
        }
    }
    let (root_position, root_orientation_xyzw) = if model.is_floating() {
        let p = &configuration[0..3];
        let r = &configuration[3..7];
        (p.repeat(frames), r.repeat(frames))
    } else {
        ([0.0; 3].repeat(frames), [0.0, 0.0, 0.0, 1.0].repeat(frames))
    };
    let reference = assemble_reference(
        spec,
        hz,
        q,
        keypoints,
        root_position,
        root_orientation_xyzw,
        clip.text.clone(),
    );
    let report = BodyRetargetReport {
        frames,
        ..BodyRetargetReport::default()
    };
    Ok((reference, report))
}

/// The per-frame arrays of a reference being built from robot configurations, frame by frame:
/// what the keypoint retargeters ([`keypoints`], [`position`]) record of each solved frame.
#[derive(Debug)]
pub(crate) struct ReferenceFrames {
    q: Vec<f64>,
    keypoints: Vec<f64>,
    root_position: Vec<f64>,
    root_orientation_xyzw: Vec<f64>,
}

impl ReferenceFrames {
    /// Room for `frames` frames of `spec`.
    pub(crate) fn with_capacity(spec: &EmbodimentSpec, frames: usize) -> Self {
        Self {
            q: Vec::with_capacity(frames * spec.model().dof()),
            keypoints: Vec::with_capacity(frames * spec.keypoints().len() * 3),
            root_position: Vec::with_capacity(frames * 3),
            root_orientation_xyzw: Vec::with_capacity(frames * 4),
        }
    }

    /// Appends the frame of `configuration` (`nq` values), whose forward kinematics `data` holds:
    /// its joint positions, the manifest's keypoints and the root pose (the world origin for a
    /// fixed base).
    pub(crate) fn push(
        &mut self,
        spec: &EmbodimentSpec,
        data: &signbot_core::model::ModelData,
        configuration: &[f64],
    ) {
        let model = spec.model();
        self.q.extend_from_slice(&configuration[model.q_offset()..]);
        for keypoint in spec.keypoints() {
            self.keypoints.extend(keypoint.position(model, data).iter());
        }
        if model.is_floating() {
            // The configuration's base is position then quaternion xyzw.
            self.root_position.extend_from_slice(&configuration[0..3]);
            self.root_orientation_xyzw
                .extend_from_slice(&configuration[3..7]);
        } else {
            self.root_position.extend_from_slice(&[0.0; 3]);
            self.root_orientation_xyzw
                .extend_from_slice(&[0.0, 0.0, 0.0, 1.0]);
        }
    }

    /// The reference at `fps` ([`assemble_reference`]).
    pub(crate) fn finish(
        self,
        spec: &EmbodimentSpec,
        fps: f64,
        text: Option<String>,
    ) -> RobotReference {
        assemble_reference(
            spec,
            fps,
            self.q,
            self.keypoints,
            self.root_position,
            self.root_orientation_xyzw,
            text,
        )
    }
}

/// A retargeted reference from its per-frame arrays, with velocities by central differences
/// (one-sided at the ends).
pub(crate) fn assemble_reference(
    spec: &EmbodimentSpec,
    fps: f64,
    q: Vec<f64>,
    keypoints: Vec<f64>,
    root_position: Vec<f64>,
    root_orientation_xyzw: Vec<f64>,
    text: Option<String>,
) -> RobotReference {
    RobotReference {
        embodiment: spec.name().to_owned(),
        fps,
        dof_names: spec.model().dof_names().map(str::to_owned).collect(),
        q,
        qd: Vec::new(),
        keypoint_names: spec.keypoints().iter().map(|k| k.name.clone()).collect(),
        keypoints,
        root_position,
        root_orientation_xyzw,
        root_linear_velocity: Vec::new(),
        root_angular_velocity: Vec::new(),
        text,
    }
    .with_finite_difference_velocities(signbot_core::motion::FiniteDifference::Central)
}
