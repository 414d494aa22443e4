//! Keypoint-position retargeting: any embodiment whose arm keypoints are known, no
//! joint-by-joint map (issue 20; GMR, Ze et al. 2025, and dex-retargeting's position mode,
//! Qin et al. 2023).
//!
//! An embodiment without a `[retarget.body]` map — one written by `signbot embodiment new` —
//! has its arms retargeted here: per arm the keypoints `<side>_shoulder`, `<side>_elbow` and
//! `<side>_hand` of the manifest and the DoFs of the arm and wrist groups on the way to the hand.
//! Per output frame (the control rate):
//! 1. **targets** (`targets.rs`): the human's segment directions times the robot's own segment
//!    lengths, from the robot's shoulder: elbow, wrist (the wrist group's first joint, else the
//!    hand keypoint) and, when the robot has fingers, the knuckles of its first and last
//!    non-thumb finger (the palm's orientation, from the human MCP landmarks);
//! 2. **IK** (`ik.rs`): damped least squares on those points with the joint limits and a
//!    smoothness term towards the previous frame, warm-started there;
//! 3. **hands**: the fingers by the vector method on the manifest's `[[retarget.hand]]` entries
//!    (inferred by `embodiment new`: palm → fingertip vectors), as for keypoint clips
//!    ([`crate::keypoints::retarget_keypoints`]).
//!
//! Legs, torso and root stay at the default pose (the lower-body controller balances). SMPL-X
//! clips are turned into keypoints first ([`KeypointClip::from_smplx`]). The report's arm error
//! is the distance of the robot's elbow and wrist from their targets, the measure
//! [`crate::keypoints::KeypointRetargetReport::arm_error_mm`] uses for the mapped robots.
//!
//! # Example
//! ```
//! use signbot_core::embodiment::EmbodimentSpec;
//! use signbot_retarget::position::can_retarget;
//!
//! // The shipped H1 has a body map and goes the precise way; a manifest inferred from its URDF
//! // alone (`signbot embodiment new`) has none and comes here.
//! let h1 = EmbodimentSpec::from_manifest_file(concat!(
//!     env!("CARGO_MANIFEST_DIR"),
//!     "/../../embodiments/h1/h1.toml"
//! ))?;
//! assert!(h1.body_retarget().is_some() && can_retarget(&h1));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod hands;
mod ik;
mod sample;
mod targets;

pub use ik::PositionIkOptions;

use nalgebra::Vector3;

use signbot_core::embodiment::infer_chains::{infer_hand, Finger};
use signbot_core::embodiment::{EmbodimentSpec, JointGroup};
use signbot_core::kinematics;
use signbot_core::model::StateError;
use signbot_core::motion::keypoints::{BodyPoint, KeypointClip, KeypointClipError};
use signbot_core::motion::skeleton::HumanSkeleton;
use signbot_core::motion::{RobotReference, SmplxClip};
use signbot_core::side::Side;

use crate::hand::HandRetargetError;
use crate::keypoints::ErrorStats;
use ik::PointTarget;

/// Options of the position retargeter.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PositionRetargetOptions {
    /// Retarget the fingers by the manifest's `[[retarget.hand]]` entries (default true).
    pub hands: bool,
    /// The IK's options.
    pub ik: PositionIkOptions,
}

impl Default for PositionRetargetOptions {
    fn default() -> Self {
        Self {
            hands: true,
            ik: PositionIkOptions::default(),
        }
    }
}

/// What the position retargeter did and how well it matched.
#[derive(Debug, Clone, PartialEq)]
pub struct PositionRetargetReport {
    /// Output frames (at the control rate).
    pub frames: usize,
    /// The arms retargeted.
    pub arms: Vec<Side>,
    /// Distances of the robot's elbow and wrist from their targets, one sample per point, arm
    /// and frame \[mm\]; `None` when no arm was retargeted.
    pub arm_error_mm: Option<ErrorStats>,
    /// Distances of the robot's knuckles from their targets \[mm\] (frames where the hand was
    /// seen); `None` without fingers or hands.
    pub palm_error_mm: Option<ErrorStats>,
    /// The vector method's error of the fingers (see
    /// [`crate::keypoints::HandTrackReport::error_mm`]); `None` without hand entries.
    pub hand_error_mm: Option<ErrorStats>,
    /// IK steps taken, summed over arms and frames.
    pub iterations: usize,
}

/// Why position retargeting failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PositionRetargetError {
    /// The embodiment has no arm the keypoints can be placed on.
    #[error(
        "embodiment '{embodiment}' has no arm to retarget by keypoints: it needs the keypoints \
         <side>_shoulder, <side>_elbow and <side>_hand and arm DoFs between them"
    )]
    NoArms {
        /// The embodiment's name.
        embodiment: String,
    },
    /// The clip is malformed, or an SMPL-X clip could not become keypoints.
    #[error("invalid clip: {source}")]
    InvalidClip {
        /// What is wrong.
        #[source]
        source: KeypointClipError,
    },
    /// The clip at the control rate has too many frames.
    #[error("{detail}")]
    TooManyFrames {
        /// The duration, the rate and the frames they make.
        detail: String,
    },
    /// A hand's vector retargeting failed (its configuration, or a frame).
    #[error("{side:?} hand at output frame {frame}: {source}")]
    Hand {
        /// Which hand.
        side: Side,
        /// The output frame (0 for the configuration).
        frame: usize,
        /// Its error.
        #[source]
        source: HandRetargetError,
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

/// One arm as the retargeter sees it.
#[derive(Debug, Clone)]
struct Arm {
    side: Side,
    dofs: Vec<usize>,
    shoulder: (usize, Vector3<f64>),
    elbow: (usize, Vector3<f64>),
    wrist: (usize, Vector3<f64>),
    upper: f64,
    fore: f64,
    /// Knuckle links, their MediaPipe base landmarks and their distances from the wrist point.
    knuckles: Vec<(usize, usize, f64)>,
}

fn side_prefix(side: Side) -> &'static str {
    match side {
        Side::Left => "left",
        Side::Right => "right",
    }
}

/// The arms of an embodiment (module docs), measured at its default pose.
fn arms(spec: &EmbodimentSpec) -> Vec<Arm> {
    let model = spec.model();
    let q = spec.default_configuration();
    let mut data = model.data();
    if kinematics::forward_kinematics(model, &mut data, &q).is_err() {
        return Vec::new();
    }
    let keypoint = |name: &str| {
        spec.keypoints()
            .iter()
            .find(|k| k.name == name)
            .map(|k| (k.link, k.offset))
    };
    let at = |(link, offset): (usize, Vector3<f64>)| ik::point(model, &data, link, &offset);
    let ancestors = |mut link: usize| {
        let mut up = vec![link];
        while let Some(j) = model.links()[link].parent_joint {
            link = model.joints()[j].parent_link;
            up.push(link);
        }
        up
    };
    let mut out = Vec::new();
    for side in [Side::Left, Side::Right] {
        let prefix = side_prefix(side);
        let (Some(shoulder), Some(elbow), Some(hand)) = (
            keypoint(&format!("{prefix}_shoulder")),
            keypoint(&format!("{prefix}_elbow")),
            keypoint(&format!("{prefix}_hand")),
        ) else {
            continue;
        };
        let [arm_group, wrist_group, hand_group] = JointGroup::limb(side);
        let path = ancestors(hand.0);
        let on_path = |d: &usize| path.contains(&model.joints()[model.dof_joints()[*d]].child_link);
        let mut dofs: Vec<usize> = spec.group(arm_group);
        let wrist_dofs: Vec<usize> = spec
            .group(wrist_group)
            .into_iter()
            .filter(on_path)
            .collect();
        dofs.extend(&wrist_dofs);
        dofs.retain(on_path);
        dofs.sort_unstable();
        if dofs.is_empty() {
            continue;
        }
        // The wrist point: where the wrist group's first joint is, else the hand keypoint.
        let wrist = wrist_dofs
            .first()
            .map(|&d| {
                (
                    model.joints()[model.dof_joints()[d]].child_link,
                    Vector3::zeros(),
                )
            })
            .unwrap_or(hand);
        let (s, e, w) = (at(shoulder), at(elbow), at(wrist));
        let (upper, fore) = ((e - s).norm(), (w - e).norm());
        if upper < 1e-6 || fore < 1e-6 {
            continue;
        }
        // The palm: the first and last non-thumb fingers' knuckles (a thumb alone says nothing
        // of where the palm faces).
        let mut knuckles = Vec::new();
        if let Some(h) = infer_hand(model, side, &spec.group(hand_group)) {
            let fingers: Vec<_> = h
                .fingers
                .iter()
                .filter(|f| f.finger != Finger::Thumb)
                .collect();
            let mut chosen: Vec<_> = fingers.first().into_iter().copied().collect();
            if let Some(last) = fingers.last() {
                if fingers.len() > 1 {
                    chosen.push(last);
                }
            }
            for f in chosen {
                let p = ik::point(model, &data, f.base_link, &Vector3::zeros());
                let length = (p - w).norm();
                if length > 1e-4 {
                    knuckles.push((f.base_link, f.finger.base_landmark(), length));
                }
            }
        }
        out.push(Arm {
            side,
            dofs,
            shoulder,
            elbow,
            wrist,
            upper,
            fore,
            knuckles,
        });
    }
    out
}

/// Whether the embodiment has an arm the keypoints can be placed on (module docs).
pub fn can_retarget(spec: &EmbodimentSpec) -> bool {
    !arms(spec).is_empty()
}

/// Retargets a keypoint clip onto the embodiment's arms by IK on their keypoints and its hands
/// by the vector method (module docs).
pub fn retarget_keypoint_positions(
    spec: &EmbodimentSpec,
    clip: &KeypointClip,
    options: &PositionRetargetOptions,
) -> Result<(RobotReference, PositionRetargetReport), PositionRetargetError> {
    clip.validate()
        .map_err(|source| PositionRetargetError::InvalidClip { source })?;
    let arms = arms(spec);
    if arms.is_empty() {
        return Err(PositionRetargetError::NoArms {
            embodiment: spec.name().to_owned(),
        });
    }
    let model = spec.model();
    let qo = model.q_offset();
    let hz = spec.rates().control_hz;
    let frames = sample::output_frames(clip, hz)
        .map_err(|detail| PositionRetargetError::TooManyFrames { detail })?;
    let default_q = spec.default_configuration();
    let mut hands = Vec::new();
    if options.hands {
        for config in spec.hand_retarget() {
            hands.push(
                hands::PalmHand::new(spec, config, &default_q).map_err(|source| {
                    PositionRetargetError::Hand {
                        side: config.side,
                        frame: 0,
                        source,
                    }
                })?,
            );
        }
    }
    let mut configuration = spec.default_configuration();
    let mut data = model.data();
    let mut tracks: Vec<ArmTrack<'_>> = arms
        .iter()
        .map(|arm| ArmTrack {
            arm,
            previous: arm.dofs.iter().map(|&d| configuration[qo + d]).collect(),
            last_targets: None,
            // The palm a hand the estimator lost holds; before the hand is first seen, its first.
            last_palm: (0..clip.frames()).find_map(|f| clip.hand(f, arm.side)),
        })
        .collect();
    let (mut arm_errors, mut palm_errors) = (Vec::new(), Vec::new());
    let mut iterations = 0;
    let mut recorded = crate::ReferenceFrames::with_capacity(spec, frames);
    for k in 0..frames {
        let t = k as f64 / hz;
        for hand in hands.iter_mut() {
            let side = hand.side();
            let values = hand
                .step(sample::hand(clip, t, side).as_ref())
                .map_err(|source| PositionRetargetError::Hand {
                    side,
                    frame: k,
                    source,
                })?;
            if let Some(values) = values {
                for (&d, v) in hand.dofs().iter().zip(values) {
                    configuration[qo + d] = v;
                }
            }
        }
        kinematics::forward_kinematics(model, &mut data, &configuration)
            .map_err(|source| PositionRetargetError::Kinematics { frame: k, source })?;
        for track in tracks.iter_mut() {
            iterations += track
                .step(
                    model,
                    &mut data,
                    &mut configuration,
                    clip,
                    t,
                    k == 0,
                    &options.ik,
                    (&mut arm_errors, &mut palm_errors),
                )
                .map_err(|source| PositionRetargetError::Kinematics { frame: k, source })?;
        }
        kinematics::forward_kinematics(model, &mut data, &configuration)
            .map_err(|source| PositionRetargetError::Kinematics { frame: k, source })?;
        recorded.push(spec, &data, &configuration);
    }
    let reference = recorded.finish(spec, hz, clip.text.clone());
    let report = PositionRetargetReport {
        frames,
        arms: arms.iter().map(|a| a.side).collect(),
        arm_error_mm: stats(&arm_errors),
        palm_error_mm: stats(&palm_errors),
        hand_error_mm: stats(
            &hands
                .iter()
                .flat_map(|h| h.errors_mm.iter().copied())
                .collect::<Vec<_>>(),
        ),
        iterations,
    };
    Ok((reference, report))
}

/// Retargets an SMPL-X clip by its keypoints on `skeleton` ([`KeypointClip::from_smplx`]), then
/// [`retarget_keypoint_positions`]. With `options.hands` false a clip's hand convention does
/// not matter (its hands are not used).
pub fn retarget_clip_positions(
    spec: &EmbodimentSpec,
    skeleton: &HumanSkeleton,
    clip: &SmplxClip,
    options: &PositionRetargetOptions,
) -> Result<(RobotReference, PositionRetargetReport), PositionRetargetError> {
    let keypoints = if options.hands || clip.flat_hand_mean {
        KeypointClip::from_smplx(clip, skeleton)
    } else {
        let flat = SmplxClip {
            flat_hand_mean: true,
            ..clip.clone()
        };
        KeypointClip::from_smplx(&flat, skeleton)
    }
    .map_err(|source| PositionRetargetError::InvalidClip { source })?;
    retarget_keypoint_positions(spec, &keypoints, options)
}

fn stats(samples: &[f64]) -> Option<ErrorStats> {
    (!samples.is_empty()).then(|| ErrorStats {
        mean: samples.iter().sum::<f64>() / samples.len() as f64,
        max: samples.iter().copied().fold(0.0, f64::max),
        samples: samples.len(),
    })
}

/// One arm's state across frames.
#[derive(Debug)]
struct ArmTrack<'a> {
    arm: &'a Arm,
    /// The arm DoFs' values of the previous frame.
    previous: Vec<f64>,
    /// The previous frame's elbow and wrist targets.
    last_targets: Option<[Vector3<f64>; 2]>,
    /// The hand's landmarks last seen.
    last_palm: Option<[[f64; 3]; 21]>,
}

impl ArmTrack<'_> {
    /// Targets and IK of one frame (module docs, steps 1 and 2) on `configuration`, whose forward
    /// kinematics `data` holds; appends the elbow and wrist errors, then the knuckles', \[mm\].
    /// Returns the IK steps taken.
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        model: &signbot_core::model::RobotModel,
        data: &mut signbot_core::model::ModelData,
        configuration: &mut [f64],
        clip: &KeypointClip,
        t: f64,
        first: bool,
        options: &PositionIkOptions,
        (arm_errors, palm_errors): (&mut Vec<f64>, &mut Vec<f64>),
    ) -> Result<usize, StateError> {
        let arm = self.arm;
        let qo = model.q_offset();
        let human = [
            sample::body_point(clip, t, BodyPoint::shoulder(arm.side)),
            sample::body_point(clip, t, BodyPoint::elbow(arm.side)),
            sample::body_point(clip, t, BodyPoint::wrist(arm.side)),
        ];
        let shoulder = ik::point(model, data, arm.shoulder.0, &arm.shoulder.1);
        let Some([elbow_t, wrist_t]) =
            targets::arm_targets(shoulder, arm.upper, arm.fore, human, self.last_targets)
        else {
            return Ok(0);
        };
        self.last_targets = Some([elbow_t, wrist_t]);
        let mut points = vec![
            PointTarget {
                link: arm.elbow.0,
                offset: arm.elbow.1,
                target: elbow_t,
                weight: 1.0,
            },
            PointTarget {
                link: arm.wrist.0,
                offset: arm.wrist.1,
                target: wrist_t,
                weight: 1.0,
            },
        ];
        if let Some(seen) = sample::hand(clip, t, arm.side) {
            self.last_palm = Some(seen);
        }
        let bases: Vec<usize> = arm.knuckles.iter().map(|k| k.1).collect();
        let lengths: Vec<f64> = arm.knuckles.iter().map(|k| k.2).collect();
        let knuckles = self
            .last_palm
            .as_ref()
            .filter(|_| !arm.knuckles.is_empty())
            .and_then(|l| targets::knuckle_targets(wrist_t, l, &bases, &lengths));
        for (kn, &target) in arm.knuckles.iter().zip(knuckles.iter().flatten()) {
            points.push(PointTarget {
                link: kn.0,
                offset: Vector3::zeros(),
                target,
                weight: options.palm_weight,
            });
        }
        let budget = if first {
            options.first_iterations
        } else {
            options.iterations
        };
        let chain = ik::Chain {
            dofs: &arm.dofs,
            previous: &self.previous,
        };
        let steps = ik::solve(model, data, configuration, chain, &points, options, budget)?;
        self.previous = arm.dofs.iter().map(|&d| configuration[qo + d]).collect();
        kinematics::forward_kinematics(model, data, configuration)?;
        for (i, p) in points.iter().enumerate() {
            let error = 1e3 * (ik::point(model, data, p.link, &p.offset) - p.target).norm();
            if i < 2 {
                arm_errors.push(error);
            } else {
                palm_errors.push(error);
            }
        }
        Ok(steps)
    }
}

#[cfg(test)]
mod tests;
