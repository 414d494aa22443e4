//! The arms: the shoulder, elbow and wrist keypoints (and the palm's orientation) turned into an
//! SMPL-X arm pose on a skeleton with the robot's proportions, then retargeted by the body
//! retargeter's rotation transfer and IK refinement (paper §IV-A; [`crate::body`]).
//!
//! # Why through an SMPL-X pose
//! Keypoints give positions; the body retargeter works on rotations (the dual T-pose transfer)
//! and then refines the hand positions by IK. Writing the human arm as the rotations that carry
//! its T-pose segments onto the observed ones lets both stages run unchanged, with their exact
//! decomposition onto the robot's axes, joint limits, continuity, contact anchors and report.
//!
//! # The human arm's rotations, per frame (signer frame = robot axes: z up, x forward, y left)
//! With `S, E, W` the shoulder, elbow and wrist keypoints, `d_u = (E − S)/‖·‖`,
//! `d_f = (W − E)/‖·‖`, and at the T-pose the robot's own segment directions `u_T` (shoulder
//! centre → elbow centre), `u'_T` (elbow → wrist centre) and the elbow's bending direction
//! `b_T` = forward (+x: with the palms down and the thumbs forward, the T-pose of both the
//! manifest and SMPL-X, flexing the elbow swings the forearm forward):
//!
//! * **upper arm** `G_s = B(d_u, b) B(u_T, b_T)ᵀ`, `B(a, b)` the orthonormal frame with first
//!   axis `a` and `b` in its first two axes' plane, `b` the observed bending direction:
//!   `b_f = d_f − (d_f·d_u) d_u` (length sin θ, θ the flexion) plus `τ²/(τ + ‖b_f‖)` (τ = 0.1)
//!   times the unit thumb direction of the palm (`G_w b_T`; the previous frame's `b` without a
//!   hand) made perpendicular to `d_u`. The thumb term decides the upper arm's twist when the
//!   arm is nearly straight (below ~6° of flexion the bending plane is estimator noise) and fades
//!   as the arm bends (at 90°: < 0.5° of tilt); it carries the forearm's pronation into the
//!   shoulder, which keeps the robot's wrist, usually the shorter-ranged joint, near its middle.
//! * **forearm** `G_e = B(d_f, G_s n_T) B(u'_T, n_T)ᵀ`, `n_T = u_T × b_T` the elbow's hinge at
//!   the T-pose: the hinge turns with the upper arm, so `G_sᵀ G_e` is a rotation about it (a
//!   pure flexion, which a 1-DoF robot elbow reproduces).
//! * **hand** `G_w = F F_Tᵀ`, `F` the palm frame of the landmarks (wrist → midpoint of the index
//!   and little MCPs, then index MCP − little MCP), `F_T` the same frame of the built-in
//!   skeleton's T-pose hand. A frame without the hand keeps the last seen wrist rotation
//!   relative to the forearm (before the first seen frame: the first seen one; never seen:
//!   straight).
//!
//! The SMPL-X pose has these as the shoulder, elbow and wrist joints' local rotations (collars,
//! spine, neck, legs and root at rest), on [`matched_skeleton`](crate::body::matched_skeleton): a skeleton whose rest joints sit
//! at the robot's joint centres. The rotation transfer then sets the robot's upper-arm link to
//! `G_s R_T`, so its shoulder → elbow centre is `L_u d_u` (`L_u` the robot's upper-arm length)
//! and likewise the forearm: the human segment directions times the robot's segment lengths
//! from the robot's shoulder, as asked. The IK refinement's targets (the human hand point scaled
//! about the shoulder, contacts with the face and the other hand) are then in the robot's
//! proportions too (its arm-length ratio is 1): it corrects what the rotation transfer could not
//! reach (joint limits, an elbow that is not a pure hinge) without a second IK.
//!
//! Legs, root and torso stay where the body retargeter's fixed-root mode puts them (the root at
//! the spawn pose, legs at the default pose, the torso upright): the lower-body controller
//! balances.

use nalgebra::{Matrix3, Vector3};

use signbot_core::embodiment::EmbodimentSpec;
use signbot_core::kinematics;
use signbot_core::model::ModelData;
use signbot_core::motion::keypoints::{smplx_to_signer, BodyPoint};
use signbot_core::motion::skeleton::{rotation_to_vector, HumanSkeleton};
use signbot_core::motion::POSE_VALUES;
use signbot_core::side::Side;
use signbot_core::spatial::Se3;

use super::sample::{HandLandmarks, KeypointSample};
use super::ErrorStats;
use crate::body::{BodyRetargetError, BodyRetargetOptions, BodyRetargeter};

/// τ of the thumb direction's weight `τ²/(τ + sin θ)` in the bending direction (module docs):
/// the thumb decides below `asin(0.1)` ≈ 6° of elbow flexion, where a keypoint error of 1 cm on
/// a 25 cm forearm already turns the bending plane by tens of degrees.
const THUMB_TAU: f64 = 0.1;

/// SMPL-X joints of an arm: collar, shoulder, elbow, wrist.
fn smplx_arm(side: Side) -> [usize; 4] {
    match side {
        Side::Left => [13, 16, 18, 20],
        Side::Right => [14, 17, 19, 21],
    }
}

/// An orthonormal frame (columns) with first axis along `a` and `b` in the plane of the first
/// two; `None` when `a` is zero or `b` is parallel to it.
fn frame(a: &Vector3<f64>, b: &Vector3<f64>) -> Option<Matrix3<f64>> {
    let x = a.try_normalize(1e-12)?;
    let y = (b - x * x.dot(b)).try_normalize(1e-9)?;
    Some(Matrix3::from_columns(&[x, y, x.cross(&y)]))
}

/// The palm frame of 21 landmarks (module docs): wrist → MCP midpoint, then index → little
/// across, made orthogonal. `None` when degenerate.
pub(super) fn palm_frame(landmarks: &HandLandmarks) -> Option<Matrix3<f64>> {
    let p = |k: usize| Vector3::from(landmarks[k]);
    let along = 0.5 * (p(5) + p(17)) - p(0);
    frame(&along, &(p(5) - p(17)))
}

/// A robot joint centre fixed in a link: the link and the point in its frame.
#[derive(Debug, Clone, Copy)]
struct Centre {
    link: usize,
    offset: Vector3<f64>,
}

impl Centre {
    fn world(&self, spec: &EmbodimentSpec, data: &ModelData) -> Vector3<f64> {
        kinematics::link_pose(spec.model(), data, self.link).transform_point(&self.offset)
    }
}

/// One arm's fixed geometry and per-clip state.
#[derive(Debug, Clone)]
struct Arm {
    side: Side,
    /// Robot T-pose directions (module docs) and the hinge.
    upper_t: Vector3<f64>,
    fore_t: Vector3<f64>,
    bend_t: Vector3<f64>,
    hinge_t: Vector3<f64>,
    /// `B(u_T, b_T)` and `B(u'_T, n_T)`.
    upper_frame_t: Matrix3<f64>,
    fore_frame_t: Matrix3<f64>,
    /// Robot segment lengths \[m\].
    upper_length: f64,
    fore_length: f64,
    /// Shoulder, elbow and wrist centres in their entries' parent links.
    centres: [Centre; 3],
    /// The palm frame of the built-in skeleton's T-pose hand.
    palm_t: Matrix3<f64>,
    /// State: last directions, bending direction and wrist rotation (relative to the forearm).
    upper: Vector3<f64>,
    fore: Vector3<f64>,
    bend: Vector3<f64>,
    wrist: Matrix3<f64>,
}

/// The human arm's world rotations of one frame (robot axes).
struct ArmRotations {
    upper: Matrix3<f64>,
    fore: Matrix3<f64>,
    /// `G_eᵀ G_w` when the hand is there.
    wrist: Option<Matrix3<f64>>,
}

impl Arm {
    fn reset(&mut self) {
        self.upper = self.upper_t;
        self.fore = self.fore_t;
        self.bend = self.bend_t;
        self.wrist = Matrix3::identity();
    }

    /// The rotations of one frame (module docs), updating the direction state.
    fn rotations(&mut self, sample: &KeypointSample) -> ArmRotations {
        let s = sample.point(BodyPoint::shoulder(self.side));
        let e = sample.point(BodyPoint::elbow(self.side));
        let w = sample.point(BodyPoint::wrist(self.side));
        // A zero-length segment (coincident points) keeps the previous direction.
        self.upper = (e - s).try_normalize(1e-9).unwrap_or(self.upper);
        self.fore = (w - e).try_normalize(1e-9).unwrap_or(self.fore);
        let (du, df) = (self.upper, self.fore);
        let hand = sample
            .hand(self.side)
            .and_then(palm_frame)
            .map(|f| f * self.palm_t.transpose());
        let reference = hand.map_or(self.bend, |g| g * self.bend_t);
        let perpendicular = |v: Vector3<f64>| v - du * du.dot(&v);
        let reference = perpendicular(reference)
            .try_normalize(1e-9)
            .unwrap_or_else(|| perpendicular(self.bend));
        let flexion = perpendicular(df);
        let weight = THUMB_TAU * THUMB_TAU / (THUMB_TAU + flexion.norm());
        let bend = flexion + reference * weight;
        if let Some(b) = bend.try_normalize(1e-9) {
            self.bend = b;
        }
        let upper = frame(&du, &self.bend)
            .map_or(Matrix3::identity(), |f| f * self.upper_frame_t.transpose());
        let fore = frame(&df, &(upper * self.hinge_t))
            .map_or(upper, |f| f * self.fore_frame_t.transpose());
        ArmRotations {
            upper,
            fore,
            wrist: hand.map(|g| fore.transpose() * g),
        }
    }
}

/// The arm stage: the body retargeter of the embodiment on the matched skeleton.
pub(super) struct ArmStage<'a> {
    body: BodyRetargeter<'a>,
    arms: Vec<Arm>,
    pose: Vec<f64>,
    error_sum: f64,
    error: ErrorStats,
}

impl<'a> ArmStage<'a> {
    /// The stage of an embodiment with a body map; `None` when the map has no complete arm
    /// (shoulder, elbow and wrist entries). `skeleton` must be [`matched_skeleton`] of `spec`.
    ///
    /// [`matched_skeleton`]: crate::body::matched_skeleton
    pub(super) fn new(
        spec: &'a EmbodimentSpec,
        skeleton: &'a HumanSkeleton,
        options: &BodyRetargetOptions,
    ) -> Result<Option<Self>, BodyRetargetError> {
        let Some(map) = spec.body_retarget() else {
            return Ok(None);
        };
        let body = BodyRetargeter::new(spec, skeleton, options)?;
        let model = spec.model();
        let mut tpose_q = model.neutral_configuration().as_slice().to_vec();
        let qo = model.q_offset();
        tpose_q[qo..].copy_from_slice(&map.tpose);
        let mut data = model.data();
        kinematics::forward_kinematics(model, &mut data, &tpose_q)?;
        let centres_t = body.joint_centres_tpose();
        let to_signer = smplx_to_signer();
        let reference = HumanSkeleton::default();
        let rest_joints = reference.forward(&vec![0.0; POSE_VALUES], [0.0; 3])?;
        let mut arms = Vec::new();
        for side in [Side::Left, Side::Right] {
            let [_, shoulder, elbow, wrist] = smplx_arm(side);
            let mut centres = [Centre {
                link: 0,
                offset: Vector3::zeros(),
            }; 3];
            let mut world = [Vector3::zeros(); 3];
            let mut complete = true;
            for (k, j) in [shoulder, elbow, wrist].into_iter().enumerate() {
                let entry = map
                    .entries
                    .iter()
                    .find(|e| e.smplx_joint == j && !e.dofs.is_empty());
                let centre = centres_t.iter().find(|(s, _)| *s == j);
                let (Some(entry), Some(&(_, c))) = (entry, centre) else {
                    complete = false;
                    break;
                };
                // The centre is fixed in the link above the entry's first joint.
                let link = model.joints()[model.dof_joints()[entry.dofs[0]]].parent_link;
                let pose: Se3 = kinematics::link_pose(model, &data, link);
                centres[k] = Centre {
                    link,
                    offset: pose.inverse().transform_point(&c),
                };
                world[k] = c;
            }
            if !complete {
                continue;
            }
            let (upper, fore) = (world[1] - world[0], world[2] - world[1]);
            let bend_t = Vector3::x();
            let (Some(upper_frame_t), Some(palm_t)) = (
                frame(&upper, &bend_t),
                palm_frame(&std::array::from_fn(|k| {
                    let p = reference.hand_keypoints_from(&rest_joints, side)[k];
                    (to_signer * Vector3::from(p)).into()
                })),
            ) else {
                return Err(BodyRetargetError::InvalidOption {
                    option: "arms",
                    reason: format!(
                        "the {side:?} upper arm points forward at the T-pose, or the built-in \
                         hand is degenerate"
                    ),
                });
            };
            let hinge_t = upper_frame_t.column(2).into_owned();
            let Some(fore_frame_t) = frame(&fore, &hinge_t) else {
                return Err(BodyRetargetError::InvalidOption {
                    option: "arms",
                    reason: format!(
                        "the {side:?} forearm is along the elbow's hinge at the T-pose"
                    ),
                });
            };
            let mut arm = Arm {
                side,
                upper_t: upper.normalize(),
                fore_t: fore.normalize(),
                bend_t: upper_frame_t.column(1).into_owned(),
                hinge_t,
                upper_frame_t,
                fore_frame_t,
                upper_length: upper.norm(),
                fore_length: fore.norm(),
                centres,
                palm_t,
                upper: Vector3::zeros(),
                fore: Vector3::zeros(),
                bend: Vector3::zeros(),
                wrist: Matrix3::identity(),
            };
            arm.reset();
            arms.push(arm);
        }
        if arms.is_empty() {
            return Ok(None);
        }
        Ok(Some(Self {
            body,
            arms,
            pose: vec![0.0; POSE_VALUES],
            error_sum: 0.0,
            error: ErrorStats::default(),
        }))
    }

    /// Before the first frame: each arm's wrist rotation before its hand is first seen is the
    /// one of the first frame with a usable palm (`first[side]`).
    pub(super) fn prime(&mut self, first: [Option<&KeypointSample>; 2]) {
        self.body.reset();
        for arm in &mut self.arms {
            arm.reset();
            let wrist = first[arm.side.index()].and_then(|s| arm.rotations(s).wrist);
            arm.reset();
            if let Some(w) = wrist {
                arm.wrist = w;
            }
        }
    }

    /// Retargets one frame's arms: the SMPL-X arm pose, then the body retargeter (rotation
    /// transfer and IK). Returns the full configuration; hand DoFs keep what
    /// [`Self::set_hands`] wrote last.
    pub(super) fn step(&mut self, sample: &KeypointSample) -> Result<&[f64], BodyRetargetError> {
        let p = smplx_to_signer();
        let pt = p.transpose();
        self.pose.fill(0.0);
        for arm in &mut self.arms {
            let r = arm.rotations(sample);
            if let Some(w) = r.wrist {
                arm.wrist = w;
            }
            let [_, shoulder, elbow, wrist] = smplx_arm(arm.side);
            // Local rotations: the collar is at rest, so the shoulder's parent frame is the
            // world; SMPL-X axes are `Pᵀ (·) P` of the signer's.
            let locals = [
                (shoulder, r.upper),
                (elbow, r.upper.transpose() * r.fore),
                (wrist, arm.wrist),
            ];
            for (j, local) in locals {
                let v = rotation_to_vector(&(pt * local * p));
                self.pose[3 * j..3 * j + 3].copy_from_slice(v.as_slice());
            }
        }
        self.body.retarget_frame(&self.pose, [0.0; 3])?;
        Ok(self.body.configuration())
    }

    /// Writes hand DoF values (canonical DoF indices) into the configuration and makes it the
    /// next frame's continuity reference.
    pub(super) fn set_hands(&mut self, values: &[(usize, f64)]) {
        let qo = self.body.spec().model().q_offset();
        let q = self.body.configuration_mut();
        for &(d, v) in values {
            q[qo + d] = v;
        }
        self.body.commit();
    }

    /// The distances \[mm\] of the robot's elbow and wrist centres from the scaled human targets
    /// `E* = S_r + L_u d_u`, `W* = E* + L_f d_f` (`S_r` the robot's shoulder centre, `d_u`, `d_f`
    /// the last frame's human segment directions), added to the statistics. `data` holds the
    /// forward kinematics of the frame's final configuration.
    pub(super) fn measure(&mut self, data: &ModelData) {
        let spec = self.body.spec();
        for arm in &self.arms {
            let [s, e, w] = arm.centres.map(|c| c.world(spec, data));
            let elbow = s + arm.upper * arm.upper_length;
            let wrist = elbow + arm.fore * arm.fore_length;
            for d in [(e - elbow).norm(), (w - wrist).norm()] {
                let mm = 1e3 * d;
                self.error_sum += mm;
                self.error.samples += 1;
                self.error.max = self.error.max.max(mm);
            }
        }
        self.error.mean = self.error_sum / self.error.samples as f64;
    }

    /// The arm error statistics so far.
    pub(super) fn error(&self) -> ErrorStats {
        self.error
    }

    /// The body retargeter's report (clamps, decomposition residuals, IK errors).
    pub(super) fn body_report(&self) -> crate::body::BodyRetargetReport {
        self.body.report()
    }
}
