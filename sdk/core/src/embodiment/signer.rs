//! The robot seen as a signer: its body points and hand landmarks as a [`KeypointClip`], so that
//! the translator that reads people can read what the robot signs (legibility, paper §IV-C: the
//! robot's signs are for a deaf reader).
//!
//! Everything comes from the manifest, nothing is robot-specific code:
//!
//! * **Hands**: each `[[retarget.hand]]` entry. Landmark 0 (the wrist) is the origin link of the
//!   entry's first vector (the palm, whose origin is at the wrist); each fingertip landmark
//!   (`human_task` 4, 8, 12, 16 or 20) is its task link; the three landmarks before a tip
//!   (MCP, PIP, DIP; for the thumb CMC, MCP, IP) are the origins of the three links before the
//!   task link on its chain from the palm (a finger with fewer links repeats its first one).
//! * **Body**: the keypoints named like the [`BodyPoint`]s (`left_shoulder`, `left_elbow`,
//!   `left_wrist`, `left_hip`, `chin`, …; `left_hand` stands for a missing `left_wrist`), in
//!   the root link's frame (the signer frame is the body's own). A hand's wrist landmark is
//!   its wrist when the manifest has the hand.
//! * What the robot does not have (H1 has no head, so no chin; a hand alone has no body) is
//!   placed as the built-in human skeleton has it, scaled to the robot's shoulders. A hand with
//!   no body is presented as a fingerspelling signer holds it: on the built-in skeleton's
//!   shoulder, the upper arm hanging and the forearm raised 45° forward, the palm frame's +z
//!   (wrist → middle finger) up and +x (out of the palm) forward, as the operator frame
//!   ([`crate::motion::keypoints`], dex-retargeting's) puts them.

use nalgebra::{UnitQuaternion, Vector3};

use super::EmbodimentSpec;
use crate::kinematics::{forward_kinematics, link_pose};
use crate::motion::keypoints::{
    hanging_arms_body, BodyPoint, KeypointClip, KeypointScale, BODY_POINT_COUNT,
};
use crate::motion::skeleton::{HumanSkeleton, HAND_KEYPOINT_COUNT};
use crate::side::Side;

/// Why a robot cannot be seen as a signer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SignerViewError {
    /// The robot has neither a hand map nor arm keypoints: nothing a reader could read.
    #[error("the embodiment has no [[retarget.hand]] entry and no arm keypoints to be read by")]
    NothingToRead,
    /// A hand map's vectors do not name the five fingertips (`human_task` 4, 8, 12, 16, 20).
    #[error("the {side} hand map has no vector to fingertip landmark {tip}")]
    MissingFingertip {
        /// The hand.
        side: &'static str,
        /// The MediaPipe landmark.
        tip: usize,
    },
    /// The trajectory does not have the robot's joint count.
    #[error("frame {frame} has {got} joint positions, the robot {expected}")]
    Shape {
        /// The frame.
        frame: usize,
        /// Values given.
        got: usize,
        /// DoFs of the robot.
        expected: usize,
    },
    /// Forward kinematics or the clip failed.
    #[error("{0}")]
    Failed(String),
}

fn side_name(side: Side) -> &'static str {
    match side {
        Side::Left => "left",
        Side::Right => "right",
    }
}

/// Where each point a reader sees is on the robot ([module docs](self)).
#[derive(Debug, Clone)]
pub struct SignerView {
    /// Per body point, the keypoint index in the manifest (`None`: placed by proportions).
    body: [Option<usize>; BODY_POINT_COUNT],
    /// Per hand (`[left, right]`), the 21 landmark links.
    hands: [Option<[usize; HAND_KEYPOINT_COUNT]>; 2],
    /// The built-in skeleton's body points (arms hanging), signer frame, per [`BodyPoint`].
    human: [Vector3<f64>; BODY_POINT_COUNT],
    /// The fingerspelling wrist of the built-in skeleton per side, signer frame.
    presented_wrist: [Vector3<f64>; 2],
}

impl SignerView {
    /// The view of an embodiment (see the [module docs](self)).
    pub fn new(spec: &EmbodimentSpec) -> Result<Self, SignerViewError> {
        let model = spec.model();
        let keypoint = |name: &str| spec.keypoints().iter().position(|k| k.name == name);
        let mut body = [None; BODY_POINT_COUNT];
        for p in BodyPoint::ALL {
            body[p.index()] = keypoint(p.name());
        }
        for side in [Side::Left, Side::Right] {
            let w = BodyPoint::wrist(side).index();
            if body[w].is_none() {
                body[w] = keypoint(&format!("{}_hand", side_name(side)));
            }
        }
        let mut hands = [None, None];
        for entry in spec.hand_retarget() {
            let palm = entry.origin_links[0];
            let mut links = [palm; HAND_KEYPOINT_COUNT];
            for (finger, tip) in [4usize, 8, 12, 16, 20].into_iter().enumerate() {
                let v = entry.human_task.iter().position(|&t| t == tip).ok_or(
                    SignerViewError::MissingFingertip {
                        side: side_name(entry.side),
                        tip,
                    },
                )?;
                let chain = chain_to(model, palm, entry.task_links[v]);
                // The three links before the tip (repeating the first when a finger is short).
                let n = chain.len();
                for k in 0..4 {
                    let i = (n + k).saturating_sub(4).min(n - 1);
                    links[1 + 4 * finger + k] = chain[i];
                }
            }
            hands[entry.side.index()] = Some(links);
        }
        let arms = [BodyPoint::LeftShoulder, BodyPoint::RightShoulder]
            .iter()
            .all(|p| body[p.index()].is_some());
        if hands.iter().all(Option::is_none) && !arms {
            return Err(SignerViewError::NothingToRead);
        }
        let (human, presented_wrist) = human_proportions()?;
        Ok(Self {
            body,
            hands,
            human,
            presented_wrist,
        })
    }

    /// The robot's signing over a trajectory: `q` holds the actuated joint positions per frame
    /// (canonical order, as recorded by an episode), at `fps` frames per second.
    pub fn keypoints(
        &self,
        spec: &EmbodimentSpec,
        q: &[f64],
        fps: f64,
    ) -> Result<KeypointClip, SignerViewError> {
        let model = spec.model();
        let dof = model.dof();
        let frames = q.len().checked_div(dof).unwrap_or(0);
        if dof == 0 || !q.len().is_multiple_of(dof) {
            return Err(SignerViewError::Shape {
                frame: frames,
                got: q.len() % dof.max(1),
                expected: dof,
            });
        }
        let mut data = model.data();
        let mut configuration = spec.default_configuration();
        let qo = model.q_offset();
        if model.is_floating() {
            // The root at the origin, unrotated: the signer frame is the body's own.
            configuration[..3].fill(0.0);
            configuration[3..7].copy_from_slice(&[0.0, 0.0, 0.0, 1.0]);
        }
        let mut body_values = Vec::with_capacity(frames * BODY_POINT_COUNT * 3);
        let mut hands = [Vec::new(), Vec::new()];
        for f in 0..frames {
            configuration[qo..].copy_from_slice(&q[f * dof..(f + 1) * dof]);
            forward_kinematics(model, &mut data, &configuration)
                .map_err(|e| SignerViewError::Failed(e.to_string()))?;
            let hand_points: [Option<Vec<Vector3<f64>>>; 2] = std::array::from_fn(|s| {
                self.hands[s].map(|links| {
                    links
                        .iter()
                        .map(|&l| link_pose(model, &data, l).translation)
                        .collect()
                })
            });
            // A hand's wrist landmark is the wrist; the other points are keypoints.
            let measured: [Option<Vector3<f64>>; BODY_POINT_COUNT] = std::array::from_fn(|k| {
                let hand = [BodyPoint::LeftWrist, BodyPoint::RightWrist]
                    .iter()
                    .position(|p| p.index() == k)
                    .and_then(|s| hand_points[s].as_ref());
                match hand {
                    Some(points) => Some(points[0]),
                    None => self.body[k].map(|i| spec.keypoints()[i].position(model, &data)),
                }
            });
            let shoulders = (
                measured[BodyPoint::LeftShoulder.index()],
                measured[BodyPoint::RightShoulder.index()],
            );
            let points = match shoulders {
                (Some(l), Some(r)) => self.with_body(&measured, &hand_points, l, r),
                _ => self.presented(&hand_points),
            };
            for p in &points.0 {
                body_values.extend(p.iter());
            }
            for (out, hand) in hands.iter_mut().zip(&points.1) {
                match hand {
                    Some(h) => h.iter().for_each(|p| out.extend(p.iter())),
                    None => out.extend(std::iter::repeat_n(0.0, HAND_KEYPOINT_COUNT * 3)),
                }
            }
        }
        let present = [
            vec![self.hands[0].is_some(); frames],
            vec![self.hands[1].is_some(); frames],
        ];
        let mut clip = KeypointClip {
            fps,
            body: body_values,
            hands,
            hand_present: present,
            scale: KeypointScale::Metric,
            depth: true,
            text: None,
        };
        clip.centre_on_shoulders();
        Ok(clip)
    }

    /// A robot with shoulders: its measured points, the rest by the human's proportions about
    /// its shoulders.
    #[allow(clippy::type_complexity)]
    fn with_body(
        &self,
        measured: &[Option<Vector3<f64>>; BODY_POINT_COUNT],
        hand_points: &[Option<Vec<Vector3<f64>>>; 2],
        left: Vector3<f64>,
        right: Vector3<f64>,
    ) -> (
        [Vector3<f64>; BODY_POINT_COUNT],
        [Option<Vec<Vector3<f64>>>; 2],
    ) {
        let centre = 0.5 * (left + right);
        let human_width = (self.human[BodyPoint::LeftShoulder.index()]
            - self.human[BodyPoint::RightShoulder.index()])
        .norm()
        .max(1e-9);
        let ratio = (left - right).norm() / human_width;
        let body = std::array::from_fn(|k| measured[k].unwrap_or(centre + self.human[k] * ratio));
        (body, hand_points.clone())
    }

    /// A hand (or two) without a body: on the built-in skeleton, presented for fingerspelling
    /// (the palm frame's axes are the signer frame's).
    #[allow(clippy::type_complexity)]
    fn presented(
        &self,
        hand_points: &[Option<Vec<Vector3<f64>>>; 2],
    ) -> (
        [Vector3<f64>; BODY_POINT_COUNT],
        [Option<Vec<Vector3<f64>>>; 2],
    ) {
        let mut body = self.human;
        let mut hands = [None, None];
        for (s, side) in [Side::Left, Side::Right].into_iter().enumerate() {
            let Some(points) = &hand_points[s] else {
                continue;
            };
            let (wrist, at) = (points[0], self.presented_wrist[s]);
            hands[s] = Some(points.iter().map(|p| at + (p - wrist)).collect());
            body[BodyPoint::wrist(side).index()] = at;
        }
        (body, hands)
    }
}

/// The links from `palm` (exclusive) to `tip` (inclusive), palm side first.
fn chain_to(model: &crate::model::RobotModel, palm: usize, tip: usize) -> Vec<usize> {
    let mut chain = vec![tip];
    let mut link = tip;
    while let Some(j) = model.links()[link].parent_joint {
        let parent = model.joints()[j].parent_link;
        if parent == palm {
            break;
        }
        chain.push(parent);
        link = parent;
    }
    chain.reverse();
    chain
}

/// The built-in skeleton's body points with the arms hanging, and its fingerspelling wrists
/// (upper arm down, forearm 45° forward and up), in the signer frame about the shoulders.
#[allow(clippy::type_complexity)]
fn human_proportions(
) -> Result<([Vector3<f64>; BODY_POINT_COUNT], [Vector3<f64>; 2]), SignerViewError> {
    let skeleton = HumanSkeleton::default();
    let body = hanging_arms_body(&skeleton).map_err(|e| SignerViewError::Failed(e.to_string()))?;
    let r = skeleton.rest_positions();
    let wrists = [(Side::Left, 16, 18, 20), (Side::Right, 17, 19, 21)].map(|(side, s, e, w)| {
        let upper = (r[e] - r[s]).norm();
        let fore = (r[w] - r[e]).norm();
        let shoulder = body[BodyPoint::shoulder(side).index()];
        let elbow = shoulder - Vector3::z() * upper;
        let up_forward =
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -45f64.to_radians()) * Vector3::x();
        elbow + up_forward * fore
    });
    Ok((body, wrists))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presented_wrist_is_in_front_of_the_shoulder_at_chest_height() {
        let (body, wrists) = human_proportions().unwrap();
        let shoulder = body[BodyPoint::RightShoulder.index()];
        let w = wrists[1];
        assert!(w.x > shoulder.x + 0.1, "{w} vs {shoulder}");
        assert!(
            w.z < shoulder.z && w.z > shoulder.z - 0.3,
            "{w} vs {shoulder}"
        );
        assert!((w.y - shoulder.y).abs() < 1e-9);
    }
}
