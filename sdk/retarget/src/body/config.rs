//! The options, and the manifest's body map resolved against the model: its entries, the arms
//! of the IK refinement and the face point.

use nalgebra::{Matrix3, Vector3};

use signbot_core::embodiment::{EmbodimentSpec, JointGroup};
use signbot_core::kinematics;
use signbot_core::model::{BodyMotion, JointKind, ModelData, RobotModel};
use signbot_core::motion::skeleton::HumanSkeleton;
use signbot_core::motion::smplx::JOINT_NAMES;
use signbot_core::side::Side;
use signbot_core::spatial::{axis_angle_rotation, rotate_about_axis};

use super::{
    Arm, Axes, BodyRetargetError, Entry, MAX_ENTRY_DOFS, PALM_CENTRE_FRACTION, SMPLX_TO_ROBOT,
};

/// How the robot's root moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RootMode {
    /// The root stays at the spawn height, upright, facing +x; the human motion is taken relative
    /// to the pelvis; leg DoFs stay at the default pose (SignBot's fixed lower-body stance). The
    /// default, for sign language.
    #[default]
    Fixed,
    /// The root follows the human pelvis: its rotation, and its displacement since the first
    /// frame scaled by the leg-length ratio, from the spawn position. Legs are retargeted. A
    /// wheeled base keeps only the heading and the planar displacement.
    Follow,
}

/// The IK refinement of the hand positions (see the module docs, step 4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Gauss–Newton iterations per frame (≥ 1).
    pub iterations: usize,
    /// Levenberg–Marquardt damping λ of each step \[m\].
    pub damping: f64,
    /// Posture prior: away from contacts a joint change of 1 rad from the rotation-transfer
    /// solution costs as much as this hand-position error \[m/rad\]; it is weighted by the
    /// shoulder anchor's share, so it fades out as a contact anchor takes over. Keeps the IK from
    /// swinging the arm through large angles for millimetres near a stretched-arm singularity.
    pub posture_weight: f64,
    /// Radius of the contact zone of the face and hand–hand anchors \[m\]: their weight
    /// `(ρ²/(d² + (ρ/10)²))²` relative to the shoulder anchor's 1 is 1 at `d = ρ`, 10⁴ in contact
    /// and negligible far away (d = 6ρ: 8·10⁻⁴).
    pub contact_radius: f64,
    /// Stop when the largest joint step is below this \[rad\].
    pub step_tolerance: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            iterations: 8,
            damping: 0.01,
            posture_weight: 0.01,
            contact_radius: 0.10,
            step_tolerance: 1e-7,
        }
    }
}

/// Which human landmark a robot face point stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaceLandmark {
    /// The chin ([`HumanSkeleton::chin`]).
    Chin,
    /// The centre of the head ([`HumanSkeleton::head_centre`]).
    HeadCentre,
}

/// A point on the robot's head (or upper torso) that corresponds to a human face landmark.
#[derive(Debug, Clone, PartialEq)]
pub struct FacePoint {
    /// The robot link (frame) index.
    pub link: usize,
    /// The point in the link frame \[m\].
    pub offset: Vector3<f64>,
    /// The human landmark it corresponds to.
    pub landmark: FaceLandmark,
}

/// The face anchor of the IK refinement.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum FaceAnchor {
    /// The embodiment's keypoint named `chin` (as [`FaceLandmark::Chin`]), else its keypoint named
    /// `head` (as [`FaceLandmark::HeadCentre`]), else none. H1's manifest has neither (H1 has no
    /// head link); W1's `head` keypoint is used.
    #[default]
    Auto,
    /// No face anchor.
    None,
    /// An explicit point.
    Point(FacePoint),
}

/// The point of each hand whose position the IK refinement controls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HandPoint {
    /// The palm centre: human, half way from the wrist to the middle MCP; robot,
    /// [`PALM_CENTRE_FRACTION`] of the way from its wrist centre to the middle fingertip of the
    /// hand retargeting configuration of that side (task link of human keypoint 12; the wrist
    /// centre itself when the robot has no such configuration).
    #[default]
    PalmCentre,
    /// The wrist: the SMPL-X wrist joint and the robot's wrist centre.
    Wrist,
}

/// Options of the body retargeting.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct BodyRetargetOptions {
    /// How the root moves (default [`RootMode::Fixed`]).
    pub root: RootMode,
    /// The IK refinement; `None` turns it off (pure rotation transfer).
    pub ik: Option<IkOptions>,
    /// The face anchor of the IK refinement.
    pub face: FaceAnchor,
    /// The hand point of the IK refinement.
    pub hand_point: HandPoint,
    /// Rotation from the clip's world frame to SMPL-X's canonical frame (y up, facing +z),
    /// applied to the root in [`RootMode::Follow`] (e.g. `Rx(−90°)` for z-up AMASS worlds,
    /// `Rx(180°)` for camera-frame fits as SignBot does). Identity by default; unused in
    /// [`RootMode::Fixed`].
    pub clip_to_smplx: Matrix3<f64>,
}

impl Default for BodyRetargetOptions {
    fn default() -> Self {
        Self {
            root: RootMode::Fixed,
            ik: Some(IkOptions::default()),
            face: FaceAnchor::Auto,
            hand_point: HandPoint::PalmCentre,
            clip_to_smplx: Matrix3::identity(),
        }
    }
}

/// Resolves one map entry.
pub(super) fn resolve_entry(
    spec: &EmbodimentSpec,
    tpose: &ModelData,
    smplx: usize,
    dofs: &[usize],
) -> Result<Entry, BodyRetargetError> {
    let model = spec.model();
    let name = JOINT_NAMES[smplx];
    let unsupported = |reason: String| BodyRetargetError::UnsupportedEntry {
        joint: name,
        reason,
    };
    if dofs.len() > MAX_ENTRY_DOFS {
        return Err(unsupported(format!(
            "{} joints; at most {MAX_ENTRY_DOFS} are supported",
            dofs.len()
        )));
    }
    let mut bodies = Vec::with_capacity(dofs.len());
    let mut lower = Vec::new();
    let mut upper = Vec::new();
    for &d in dofs {
        let joint = &model.joints()[model.dof_joints()[d]];
        if !matches!(joint.kind, JointKind::Revolute | JointKind::Continuous) {
            return Err(unsupported(format!(
                "joint '{}' is {:?}; only revolute and continuous joints can carry a rotation",
                joint.name, joint.kind
            )));
        }
        let body = joint.body.expect("a 1-DoF joint moves a body");
        bodies.push(body);
        lower.push(joint.limits.lower);
        upper.push(joint.limits.upper);
    }
    let first_joint = &model.joints()[model.dof_joints()[dofs[0]]];
    let last_joint = &model.joints()[model.dof_joints()[dofs[dofs.len() - 1]]];
    let parent_link = first_joint.parent_link;
    let parent_body = model.links()[parent_link].body;
    let driven_link = last_joint.child_link;
    // The path from the parent body down to the last body must pass through every entry body, in
    // order.
    let mut path = Vec::new();
    let mut b = bodies[bodies.len() - 1];
    while b != parent_body {
        path.push(b);
        b = match model.bodies()[b].parent {
            Some(p) => p,
            None => {
                return Err(unsupported(format!(
                    "its joints do not form a chain below link '{}'",
                    model.links()[parent_link].name
                )))
            }
        };
    }
    path.reverse();
    let mut steps = Vec::with_capacity(path.len());
    let mut next = 0;
    for &b in &path {
        if next < bodies.len() && bodies[next] == b {
            steps.push((b, Some(next)));
            next += 1;
        } else {
            let body = &model.bodies()[b];
            if dofs.contains(&body.dof) {
                return Err(unsupported(format!(
                    "body of link '{}' mimics one of its joints",
                    model.links()[body.link].name
                )));
            }
            steps.push((b, None));
        }
    }
    if next != bodies.len() {
        return Err(unsupported(
            "its joints are not listed from the root outward along one chain".into(),
        ));
    }
    let legs = dofs
        .iter()
        .all(|&d| spec.group_of_dof()[d] == JointGroup::Legs);
    let tpose_rotation = kinematics::link_pose(model, tpose, driven_link).rotation;
    let constant = steps.iter().all(|(_, k)| k.is_some());
    let mut entry = Entry {
        smplx,
        name,
        dofs: dofs.to_vec(),
        bodies,
        path: steps,
        parent_link,
        driven_link,
        lower,
        upper,
        legs,
        tpose_rotation,
        constant_axes: None,
        centre_tpose: Vector3::zeros(),
        centre_in_parent: Vector3::zeros(),
        covers_so3: false,
    };
    // Axes at zero (the decomposition's PoE form); constant when only entry bodies lie on the
    // path.
    let zero = model.neutral_configuration();
    let (all_axes, m) = path_axes(model, zero.as_slice(), &entry);
    let axes = &all_axes[..dofs.len()];
    // Consecutive parallel axes can never be told apart (subproblem 2 needs w₁ ∦ w₂); others
    // only meet at a gimbal configuration (W1's J1 ∥ J3 at J2 = 0, its zero pose).
    for pair in axes.windows(2) {
        if pair[0].cross(&pair[1]).norm() < 1e-9 {
            return Err(unsupported(
                "two consecutive joint axes are parallel; the rotation cannot be decomposed".into(),
            ));
        }
    }
    if constant {
        entry.constant_axes = Some((all_axes, m));
    }
    // `R(w1,·) R(w2,·) w3` sweeps the directions whose angle to w1 lies in
    // [|α12 − α23|, α12 + α23] (α the angles between the axes): all of them, so that every
    // rotation has an exact decomposition, iff α12 = α23 = 90°.
    entry.covers_so3 = axes.len() == 3 && {
        let a12 = axes[0].dot(&axes[1]).clamp(-1.0, 1.0).acos();
        let a23 = axes[1].dot(&axes[2]).clamp(-1.0, 1.0).acos();
        let right = std::f64::consts::FRAC_PI_2;
        (a12 - right).abs() < 1e-6 && (a23 - right).abs() < 1e-6
    };
    // Joint centre at the T-pose.
    let mut a = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    let mut origin_sum = Vector3::zeros();
    for &b in &entry.bodies {
        let pose = tpose.body_pose(b);
        let BodyMotion::Revolute(axis) = model.bodies()[b].motion else {
            unreachable!("revolute joints were checked");
        };
        let w = pose.rotation * axis;
        let proj = Matrix3::identity() - w * w.transpose();
        a += proj;
        rhs += proj * pose.translation;
        origin_sum += pose.translation;
    }
    let centre = if dofs.len() >= 2 {
        a.try_inverse()
            .map(|inv| inv * rhs)
            .unwrap_or(origin_sum / dofs.len() as f64)
    } else {
        origin_sum
    };
    let parent_pose = kinematics::link_pose(model, tpose, parent_link);
    entry.centre_tpose = centre;
    entry.centre_in_parent = parent_pose.inverse().transform_point(&centre);
    Ok(entry)
}

/// The entry's joint axes in the parent link frame with its joints at zero (other moving bodies
/// on the path at their values in `q`), and the chain rotation `M` at zero.
pub(super) fn path_axes(model: &RobotModel, q: &[f64], entry: &Entry) -> (Axes, Matrix3<f64>) {
    let qo = model.q_offset();
    let mut acc = model.links()[entry.parent_link]
        .placement
        .rotation
        .transpose();
    let mut axes = [Vector3::zeros(); MAX_ENTRY_DOFS];
    for &(b, k) in &entry.path {
        let body = &model.bodies()[b];
        acc *= body.placement.rotation;
        match (body.motion, k) {
            (BodyMotion::Revolute(axis), Some(k)) => axes[k] = acc * axis,
            (BodyMotion::Revolute(axis), None) => {
                let angle = body.multiplier * q[qo + body.dof] + body.offset;
                acc = rotate_about_axis(&acc, &axis, angle);
            }
            (BodyMotion::Prismatic(_), _) | (BodyMotion::Root(_), _) => {}
        }
    }
    (axes, acc)
}

/// The face point of [`FaceAnchor::Auto`].
pub(super) fn auto_face(spec: &EmbodimentSpec) -> Option<FacePoint> {
    for (name, landmark) in [
        ("chin", FaceLandmark::Chin),
        ("head", FaceLandmark::HeadCentre),
    ] {
        if let Some(k) = spec.keypoints().iter().find(|k| k.name == name) {
            return Some(FacePoint {
                link: k.link,
                offset: k.offset,
                landmark,
            });
        }
    }
    None
}

/// The arm of one side for the IK, if its shoulder, elbow and wrist are mapped.
pub(super) fn resolve_arm(
    spec: &EmbodimentSpec,
    skeleton: &HumanSkeleton,
    tpose: &ModelData,
    entries: &[Entry],
    side: Side,
    options: &BodyRetargetOptions,
) -> Result<Option<Arm>, BodyRetargetError> {
    let model = spec.model();
    let (collar, shoulder, elbow, wrist) = match side {
        Side::Left => (13, 16, 18, 20),
        Side::Right => (14, 17, 19, 21),
    };
    let find = |j: usize| entries.iter().position(|e| e.smplx == j);
    let (Some(s), Some(el), Some(w)) = (find(shoulder), find(elbow), find(wrist)) else {
        return Ok(None);
    };
    let mut dofs = Vec::new();
    for e in [find(collar), Some(s), Some(el)].into_iter().flatten() {
        dofs.extend_from_slice(&entries[e].dofs);
    }
    let limits = |d: usize| model.joints()[model.dof_joints()[d]].limits;
    let lower = dofs.iter().map(|&d| limits(d).lower).collect();
    let upper = dofs.iter().map(|&d| limits(d).upper).collect();
    let rest = skeleton.rest_positions();
    // Reach at the T-pose (shoulder centre → wrist centre), which is where both arms are
    // straight; the robot's segments need not be collinear there, so their sum would overstate it.
    let robot_arm = (entries[s].centre_tpose - entries[w].centre_tpose).norm();
    let human_arm = (rest[shoulder] - rest[wrist]).norm();
    if !(human_arm > 0.0 && robot_arm > 0.0) {
        return Err(BodyRetargetError::InvalidOption {
            option: "ik",
            reason: format!("the {side:?} arm has zero length"),
        });
    }
    let k = robot_arm / human_arm;
    let wrist_entry = &entries[w];
    let shoulder_frame = kinematics::link_pose(model, tpose, entries[s].parent_link).rotation;
    let human_dir =
        shoulder_frame.transpose() * (SMPLX_TO_ROBOT * (rest[wrist] - rest[shoulder])).normalize();
    let robot_dir = shoulder_frame.transpose()
        * (entries[w].centre_tpose - entries[s].centre_tpose).normalize();
    let reach_correction = minimal_rotation(&human_dir, &robot_dir);
    let (hand_offset, human_hand_offset) = match options.hand_point {
        HandPoint::Wrist => (Vector3::zeros(), Vector3::zeros()),
        HandPoint::PalmCentre => {
            let tip = spec
                .hand_retarget()
                .iter()
                .find(|h| h.side == side)
                .and_then(|h| {
                    h.human_task
                        .iter()
                        .position(|&t| t == 12)
                        .map(|i| h.task_links[i])
                });
            let robot = match tip {
                Some(link) => {
                    let tip = kinematics::link_pose(model, tpose, link).translation;
                    let driven = kinematics::link_pose(model, tpose, wrist_entry.driven_link);
                    driven.rotation.transpose()
                        * ((tip - wrist_entry.centre_tpose) * PALM_CENTRE_FRACTION)
                }
                None => Vector3::zeros(),
            };
            (robot, skeleton.palm_centre_offset(side))
        }
    };
    // Entries below the arm joints (re-solved after the IK).
    let last_arm_body = entries[el].bodies[entries[el].bodies.len() - 1];
    let downstream = entries
        .iter()
        .enumerate()
        .filter(|(i, e)| *i != s && *i != el && is_ancestor(model, last_arm_body, e.bodies[0]))
        .map(|(i, _)| i)
        .collect();
    Ok(Some(Arm {
        side,
        dofs,
        lower,
        upper,
        shoulder_link: entries[s].parent_link,
        shoulder_offset: entries[s].centre_in_parent,
        forearm_link: wrist_entry.parent_link,
        wrist_offset: wrist_entry.centre_in_parent,
        wrist_entry: w,
        hand_offset,
        human_hand_offset,
        human_shoulder: shoulder,
        human_wrist: wrist,
        k,
        reach_correction,
        downstream,
    }))
}

/// The smallest rotation taking unit vector `a` onto unit vector `b`.
fn minimal_rotation(a: &Vector3<f64>, b: &Vector3<f64>) -> Matrix3<f64> {
    let axis = a.cross(b);
    let s = axis.norm();
    if s < 1e-12 {
        // Parallel (antiparallel does not occur for two T-pose arm directions).
        return Matrix3::identity();
    }
    axis_angle_rotation(&(axis / s), s.atan2(a.dot(b)))
}

/// Whether body `a` is a strict ancestor of body `b`.
fn is_ancestor(model: &RobotModel, a: usize, b: usize) -> bool {
    let mut x = b;
    while let Some(p) = model.bodies()[x].parent {
        if p == a {
            return true;
        }
        x = p;
    }
    false
}
