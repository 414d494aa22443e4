//! Joint groups, sides, feet and hands of a robot no one has described yet, from its kinematic
//! tree (issue 20, `embodiment new`).
//!
//! Names are read first, the tree second, the geometry last:
//! - **side**: the joint's (or its child link's) name (`left_…`, `l_…`, `…_r`, …); else the side
//!   of the nearest named ancestor (a right hand's `index_joint1` hangs below `right_wrist`);
//!   else where the joint sits at the zero pose (y > 1 cm is left, y < −1 cm right: x forward,
//!   z up, so +y is the robot's left);
//! - **group**: the words of the name (`shoulder`, `elbow`, `wrist`, `thumb`, `knee`, …); else the
//!   tree: a joint below a wrist or a finger is a finger; a joint whose subtree holds the
//!   robot's lowest point is a leg (floating bases); one whose subtree holds arm joints of both
//!   sides is the torso; a sided joint below an arm joint or above one of its side is an arm
//!   (a forearm roll named `hand_joint`). A joint no rule reaches stays in no group: `new`
//!   leaves it a TODO and `check` names it;
//! - **hands**: the palm is the deepest link every finger joint hangs from (as for the hand
//!   keypoint, [`super::infer_keypoints`]); each chain leaving it is a finger whose tip is its
//!   link farthest from the palm; fingers are told apart by name (thumb, index, middle, ring,
//!   little or pinky), else by order. The vector retargeter (dex-retargeting's vector method,
//!   AnyTeleop §III-C) then needs palm → fingertip vectors, the human MediaPipe fingertips
//!   4 / 8 / 12 / 16 / 20 from the wrist 0, and a scaling from the human to the robot hand: the
//!   mean over the fingers of the robot's palm → tip length over the built-in human skeleton's
//!   wrist → tip length.

use nalgebra::Vector3;

use super::infer_keypoints::common_ancestor;
use super::JointGroup;
use crate::kinematics::{forward_kinematics, link_pose};
use crate::model::{ModelData, RobotModel};
use crate::motion::skeleton::HumanSkeleton;
use crate::side::Side;

/// How far from the midline (y = 0) a joint must sit to have a side by geometry \[m\].
const SIDE_BY_POSITION: f64 = 0.01;

/// How close to the robot's lowest point a subtree must reach to be a leg \[m\].
const GROUND_TOLERANCE: f64 = 0.03;

/// The guessed group and side of every DoF, with why.
#[derive(Debug, Clone, PartialEq)]
pub struct InferredGroups {
    /// Per DoF (canonical order), its group; `None` when nothing said which.
    pub groups: Vec<Option<JointGroup>>,
    /// Per DoF, its side; `None` on the midline.
    pub sides: Vec<Option<Side>>,
    /// Per DoF, how the group was found, for the manifest's comment.
    pub reasons: Vec<&'static str>,
}

/// A finger of a human hand, in MediaPipe order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Finger {
    /// Thumb (MediaPipe tip 4).
    Thumb,
    /// Index (tip 8).
    Index,
    /// Middle (tip 12).
    Middle,
    /// Ring (tip 16).
    Ring,
    /// Little (tip 20).
    Little,
}

impl Finger {
    /// Every finger, in MediaPipe order.
    pub const ALL: [Finger; 5] = [
        Self::Thumb,
        Self::Index,
        Self::Middle,
        Self::Ring,
        Self::Little,
    ];

    /// The finger's slot in MediaPipe order (0 thumb … 4 little).
    pub fn index(self) -> usize {
        self as usize
    }

    /// The MediaPipe landmark of the fingertip.
    pub fn tip_landmark(self) -> usize {
        4 + 4 * self.index()
    }

    /// The MediaPipe landmark of the finger's base (thumb CMC 1, the other MCPs 5 / 9 / 13 / 17).
    pub fn base_landmark(self) -> usize {
        1 + 4 * self.index()
    }

    /// The finger's name.
    pub fn key(self) -> &'static str {
        match self {
            Self::Thumb => "thumb",
            Self::Index => "index",
            Self::Middle => "middle",
            Self::Ring => "ring",
            Self::Little => "little",
        }
    }
}

/// One finger of a robot hand.
#[derive(Debug, Clone, PartialEq)]
pub struct InferredFinger {
    /// Which human finger it stands for.
    pub finger: Finger,
    /// Whether that came from a name (else from the order of the chains).
    pub by_name: bool,
    /// The finger's DoFs, canonical order.
    pub dofs: Vec<usize>,
    /// The child link of its first DoF (the knuckle).
    pub base_link: usize,
    /// Its link farthest from the palm (the tip).
    pub tip_link: usize,
}

/// One robot hand.
#[derive(Debug, Clone, PartialEq)]
pub struct InferredHand {
    /// Which hand.
    pub side: Side,
    /// The link all its finger joints hang from.
    pub palm: usize,
    /// The hand's DoFs, canonical order.
    pub dofs: Vec<usize>,
    /// Its fingers, at most one per human finger, in MediaPipe order.
    pub fingers: Vec<InferredFinger>,
    /// Human → robot scale of the palm → fingertip vectors.
    pub scaling: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Class {
    Wheel,
    Head,
    Finger,
    Wrist,
    Arm,
    Leg,
    Torso,
}

/// The side a name says.
pub fn side_of_name(name: &str) -> Option<Side> {
    let n = name.to_ascii_lowercase();
    let starts = |p: &str| n.starts_with(p);
    let has = |p: &str| n.contains(p);
    let is_left = starts("left") || starts("l_") || has("_left") || has("_l_") || n.ends_with("_l");
    let is_right =
        starts("right") || starts("r_") || has("_right") || has("_r_") || n.ends_with("_r");
    match (is_left, is_right) {
        (true, false) => Some(Side::Left),
        (false, true) => Some(Side::Right),
        _ => None,
    }
}

fn class_of_name(name: &str) -> Option<Class> {
    let n = name.to_ascii_lowercase();
    let any = |words: &[&str]| words.iter().any(|w| n.contains(w));
    if any(&["wheel"]) {
        Some(Class::Wheel)
    } else if any(&["neck", "head"]) {
        Some(Class::Head)
    } else if any(&[
        "finger", "thumb", "index", "middle", "ring", "little", "pinky",
    ]) {
        Some(Class::Finger)
    } else if any(&["wrist"]) {
        Some(Class::Wrist)
    } else if any(&["shoulder", "elbow", "arm"]) {
        Some(Class::Arm)
    } else if any(&[
        "hip", "knee", "ankle", "leg", "thigh", "shin", "foot", "toe",
    ]) {
        Some(Class::Leg)
    } else if any(&["torso", "waist", "spine", "trunk", "chest", "pelvis"]) {
        Some(Class::Torso)
    } else {
        None
    }
}

/// The finger a name says.
fn finger_of_name(name: &str) -> Option<Finger> {
    let n = name.to_ascii_lowercase();
    [
        ("thumb", Finger::Thumb),
        ("index", Finger::Index),
        ("middle", Finger::Middle),
        ("ring", Finger::Ring),
        ("little", Finger::Little),
        ("pinky", Finger::Little),
    ]
    .into_iter()
    .find(|(w, _)| n.contains(w))
    .map(|(_, f)| f)
}

/// The model at its zero pose: forward kinematics done, `None` if it fails.
fn zero_pose(model: &RobotModel) -> Option<ModelData> {
    let mut data = model.data();
    forward_kinematics(model, &mut data, model.neutral_configuration().as_slice()).ok()?;
    Some(data)
}

/// The links of the subtree rooted at `link` (itself included), parent-first.
pub fn subtree_links(model: &RobotModel, link: usize) -> Vec<usize> {
    let mut out = vec![link];
    let mut i = 0;
    while i < out.len() {
        let l = out[i];
        out.extend(
            model
                .joints()
                .iter()
                .filter(|j| j.parent_link == l)
                .map(|j| j.child_link),
        );
        i += 1;
    }
    out
}

/// The DoF of the nearest moving joint above `link` (its own parent joint included).
fn ancestor_dof(model: &RobotModel, mut link: usize) -> Option<usize> {
    while let Some(j) = model.links()[link].parent_joint {
        if let Some(d) = model.joints()[j].dof {
            return Some(d);
        }
        link = model.joints()[j].parent_link;
    }
    None
}

/// The lowest point of a link at the zero pose: its collision shapes, else its origin.
fn lowest_point(model: &RobotModel, data: &ModelData, link: usize) -> f64 {
    let pose = link_pose(model, data, link);
    let mut low = pose.translation.z;
    for shape in &model.links()[link].collisions {
        low = low.min(super::summary::z_extent(&pose.compose(&shape.origin), &shape.geometry).0);
    }
    low
}

/// Guesses the group and side of every DoF of `model` (module docs).
pub fn infer_groups(model: &RobotModel) -> InferredGroups {
    let n = model.dof();
    let data = zero_pose(model);
    let dof_joint = |d: usize| &model.joints()[model.dof_joints()[d]];
    // Sides: the name, the nearest sided ancestor (names of joints and links on the way up), the
    // position.
    let mut sides: Vec<Option<Side>> = vec![None; n];
    // A robot whose joints no name or tree places on a side (a hand on its own, named
    // `index_joint1`…) is not split down its midline by position: it is one side as a whole, the
    // robot's name's (`…_right`) or, failing that, the right (a guess the manifest marks).
    let sided_by_name = (0..n).any(|d| {
        let joint = dof_joint(d);
        side_of_name(&joint.name).is_some()
            || side_of_name(&model.links()[joint.child_link].name).is_some()
    });
    let whole_robot_side = (!sided_by_name && is_hand_alone(model))
        .then(|| side_of_name(model.name()).unwrap_or(Side::Right));
    for (d, side) in sides.iter_mut().enumerate() {
        if whole_robot_side.is_some() {
            *side = whole_robot_side;
            continue;
        }
        let joint = dof_joint(d);
        let mut found = side_of_name(&joint.name)
            .or_else(|| side_of_name(&model.links()[joint.child_link].name));
        let mut link = joint.parent_link;
        while found.is_none() {
            found = side_of_name(&model.links()[link].name);
            match model.links()[link].parent_joint {
                Some(j) if found.is_none() => {
                    found = side_of_name(&model.joints()[j].name);
                    link = model.joints()[j].parent_link;
                }
                _ => break,
            }
        }
        if found.is_none() {
            if let Some(data) = &data {
                let y = link_pose(model, data, joint.child_link).translation.y;
                if y > SIDE_BY_POSITION {
                    found = Some(Side::Left);
                } else if y < -SIDE_BY_POSITION {
                    found = Some(Side::Right);
                }
            }
        }
        *side = found;
    }
    // Classes: the name, then the tree (parents come first in canonical order).
    let mut classes: Vec<Option<Class>> = vec![None; n];
    let mut reasons: Vec<&'static str> = vec!["the joint's name"; n];
    let lowest = data.as_ref().map(|data| {
        (0..model.links().len())
            .map(|l| lowest_point(model, data, l))
            .fold(f64::INFINITY, f64::min)
    });
    let named: Vec<Option<Class>> = (0..n)
        .map(|d| {
            let joint = dof_joint(d);
            class_of_name(&joint.name)
                .or_else(|| class_of_name(&model.links()[joint.child_link].name))
        })
        .collect();
    let is_limb = |c: Option<Class>| matches!(c, Some(Class::Arm | Class::Wrist | Class::Finger));
    for d in 0..n {
        let joint = dof_joint(d);
        if named[d].is_some() {
            classes[d] = named[d];
            continue;
        }
        let above = ancestor_dof(model, joint.parent_link).and_then(|a| classes[a]);
        if matches!(above, Some(Class::Finger | Class::Wrist)) {
            classes[d] = Some(Class::Finger);
            reasons[d] = "it hangs below a wrist or a finger";
            continue;
        }
        let subtree = subtree_links(model, joint.child_link);
        if let (Some(data), Some(lowest)) = (&data, lowest) {
            let reach = subtree
                .iter()
                .map(|&l| lowest_point(model, data, l))
                .fold(f64::INFINITY, f64::min);
            if reach < lowest + GROUND_TOLERANCE && model.is_floating() {
                classes[d] = Some(Class::Leg);
                reasons[d] = "its subtree reaches the ground";
                continue;
            }
        }
        // Only chains the names already tie to an arm are extended by the tree: a joint of
        // unknown purpose is left for the user, not guessed into a group.
        let limbs_below: Vec<Option<Side>> = (0..n)
            .filter(|&e| e != d && subtree.contains(&dof_joint(e).child_link))
            .filter(|&e| is_limb(named[e]))
            .map(|e| sides[e])
            .collect();
        if limbs_below.contains(&Some(Side::Left)) && limbs_below.contains(&Some(Side::Right)) {
            classes[d] = Some(Class::Torso);
            reasons[d] = "both arms hang from it";
        } else if sides[d].is_some()
            && (above == Some(Class::Arm) || limbs_below.contains(&sides[d]))
        {
            classes[d] = Some(Class::Arm);
            reasons[d] = "a sided joint between the torso and the wrist";
        }
    }
    let groups = (0..n)
        .map(|d| {
            let sided = |l: JointGroup, r: JointGroup| {
                sides[d].map(|s| match s {
                    Side::Left => l,
                    Side::Right => r,
                })
            };
            match classes[d]? {
                Class::Wheel => Some(JointGroup::Wheels),
                Class::Head => Some(JointGroup::Head),
                Class::Finger => sided(JointGroup::LeftHand, JointGroup::RightHand),
                Class::Wrist => sided(JointGroup::LeftWrist, JointGroup::RightWrist),
                Class::Arm => sided(JointGroup::LeftArm, JointGroup::RightArm),
                Class::Leg => Some(JointGroup::Legs),
                Class::Torso => Some(JointGroup::Torso),
            }
        })
        .collect();
    InferredGroups {
        groups,
        sides,
        reasons,
    }
}

/// Whether every moving joint of a fixed-base model is named a finger's: a hand on its own.
fn is_hand_alone(model: &RobotModel) -> bool {
    !model.is_floating()
        && model.dof() > 0
        && (0..model.dof()).all(|d| {
            let joint = &model.joints()[model.dof_joints()[d]];
            class_of_name(&joint.name) == Some(Class::Finger)
                || class_of_name(&model.links()[joint.child_link].name) == Some(Class::Finger)
        })
}

/// The hand of `side` made of `dofs` (the hand group's DoFs): palm, fingers, scaling; `None` when
/// there are no finger DoFs or the model's forward kinematics fails.
pub fn infer_hand(model: &RobotModel, side: Side, dofs: &[usize]) -> Option<InferredHand> {
    if dofs.is_empty() {
        return None;
    }
    let data = zero_pose(model)?;
    let joint = |d: usize| &model.joints()[model.dof_joints()[d]];
    let parents: Vec<usize> = dofs.iter().map(|&d| joint(d).parent_link).collect();
    let palm = common_ancestor(model, &parents);
    let position = |l: usize| link_pose(model, &data, l).translation;
    // A finger's first DoF: no other hand DoF above it.
    let roots: Vec<usize> = dofs
        .iter()
        .copied()
        .filter(|&d| ancestor_dof(model, joint(d).parent_link).is_none_or(|a| !dofs.contains(&a)))
        .collect();
    let mut fingers: Vec<(Option<Finger>, InferredFinger)> = Vec::new();
    for &root in &roots {
        let base = joint(root).child_link;
        let links = subtree_links(model, base);
        let finger_dofs: Vec<usize> = dofs
            .iter()
            .copied()
            .filter(|&d| links.contains(&joint(d).child_link))
            .collect();
        let tip = links
            .iter()
            .copied()
            .max_by(|&a, &b| {
                (position(a) - position(palm))
                    .norm()
                    .total_cmp(&(position(b) - position(palm)).norm())
            })
            .unwrap_or(base);
        let named = finger_dofs
            .iter()
            .map(|&d| joint(d).name.as_str())
            .chain(links.iter().map(|&l| model.links()[l].name.as_str()))
            .find_map(finger_of_name);
        fingers.push((
            named,
            InferredFinger {
                finger: named.unwrap_or(Finger::Thumb),
                by_name: named.is_some(),
                dofs: finger_dofs,
                base_link: base,
                tip_link: tip,
            },
        ));
    }
    // Unnamed fingers take the human fingers no name claimed, index first (a gripper's two or
    // three fingers are most like index, middle, …), the thumb last.
    let mut taken: Vec<Finger> = fingers.iter().filter_map(|(n, _)| *n).collect();
    let order = [
        Finger::Index,
        Finger::Middle,
        Finger::Ring,
        Finger::Little,
        Finger::Thumb,
    ];
    for (named, finger) in fingers.iter_mut() {
        if named.is_none() {
            if let Some(&f) = order.iter().find(|f| !taken.contains(f)) {
                finger.finger = f;
                taken.push(f);
            }
        }
    }
    let mut out: Vec<InferredFinger> = Vec::new();
    for (_, finger) in fingers {
        // Two chains claiming one finger (a split thumb): the longer stays.
        if let Some(other) = out.iter_mut().find(|o| o.finger == finger.finger) {
            let length = |f: &InferredFinger| (position(f.tip_link) - position(palm)).norm();
            if length(&finger) > length(other) {
                *other = finger;
            }
        } else {
            out.push(finger);
        }
    }
    out.sort_by_key(|f| f.finger);
    if out.is_empty() {
        return None;
    }
    let skeleton = HumanSkeleton::default();
    let wrist = skeleton.rest_positions()[20 + side.index()];
    let tips = skeleton.rest_fingertips(side);
    let ratios: Vec<f64> = out
        .iter()
        .map(|f| {
            let robot: Vector3<f64> = position(f.tip_link) - position(palm);
            robot.norm() / (tips[f.finger.index()] - wrist).norm()
        })
        .filter(|r| r.is_finite() && *r > 0.0)
        .collect();
    let scaling = if ratios.is_empty() {
        1.0
    } else {
        ratios.iter().sum::<f64>() / ratios.len() as f64
    };
    Some(InferredHand {
        side,
        palm,
        dofs: dofs.to_vec(),
        fingers: out,
        scaling,
    })
}

/// The foot of each leg (left, right): the link of the leg's subtree whose collision reaches
/// lowest at the zero pose, below the leg's last DoF. `sides` and `groups` as
/// [`InferredGroups`].
pub fn infer_feet(
    model: &RobotModel,
    groups: &[Option<JointGroup>],
    sides: &[Option<Side>],
) -> Vec<usize> {
    let Some(data) = zero_pose(model) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for side in [Side::Left, Side::Right] {
        let Some(last) = (0..groups.len())
            .rev()
            .find(|&d| groups[d] == Some(JointGroup::Legs) && sides[d] == Some(side))
        else {
            continue;
        };
        let child = model.joints()[model.dof_joints()[last]].child_link;
        // The last leg DoF's own link when it carries the sole (the balance controller pushes
        // on that link's contact), else the lowest link beyond it.
        let candidates = subtree_links(model, child);
        let low = |l: usize| {
            if model.links()[l].collisions.is_empty() {
                f64::INFINITY
            } else {
                lowest_point(model, &data, l)
            }
        };
        let best = candidates
            .iter()
            .copied()
            .min_by(|&a, &b| low(a).total_cmp(&low(b)))
            .unwrap_or(child);
        out.push(if low(child) <= low(best) + 1e-3 {
            child
        } else {
            best
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sides_and_classes_come_from_names() {
        assert_eq!(side_of_name("L_index_joint1"), Some(Side::Left));
        assert_eq!(side_of_name("right_elbow"), Some(Side::Right));
        assert_eq!(side_of_name("index_joint1"), None);
        assert_eq!(class_of_name("index_joint1"), Some(Class::Finger));
        assert_eq!(class_of_name("left_hand_joint"), None);
        assert_eq!(finger_of_name("L_pinky_2"), Some(Finger::Little));
        assert_eq!(Finger::Middle.tip_landmark(), 12);
        assert_eq!(Finger::Thumb.base_landmark(), 1);
    }

    /// H1's right hand: finger joints named without a side (`index_joint1`) below
    /// `right_wrist_joint`, and a forearm roll named `right_hand_joint` that no word places.
    #[test]
    fn sideless_fingers_take_the_side_of_their_wrist_and_a_forearm_roll_joins_the_arm() {
        use crate::model::{BaseJoint, LoadOptions};
        let joint = |name: &str, parent: &str, child: &str, xyz: &str| {
            format!(
                r#"<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/><origin xyz="{xyz}"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint><link name="{child}"><inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>"#
            )
        };
        let urdf = format!(
            r#"<robot name="r"><link name="torso"/>{}{}{}{}{}{}</robot>"#,
            joint("right_shoulder_joint", "torso", "r_upper", "0 -0.2 0"),
            joint("right_elbow_joint", "r_upper", "r_fore", "0 0 -0.3"),
            joint("right_hand_joint", "r_fore", "r_roll", "0 0 -0.1"),
            joint("right_wrist_joint", "r_roll", "palm", "0 0 -0.1"),
            joint("index_joint1", "palm", "index1", "0.02 0 -0.08"),
            joint("thumb_joint1", "palm", "thumb1", "0.03 0.02 -0.03"),
        );
        let model = RobotModel::from_urdf_str_with(&urdf, BaseJoint::Fixed, LoadOptions::lenient())
            .unwrap()
            .0;
        let g = infer_groups(&model);
        let group = |name: &str| g.groups[model.dof_id(name).unwrap()];
        assert_eq!(group("right_hand_joint"), Some(JointGroup::RightArm));
        assert_eq!(group("index_joint1"), Some(JointGroup::RightHand));
        assert_eq!(group("thumb_joint1"), Some(JointGroup::RightHand));
        let hand = infer_hand(&model, Side::Right, &[4, 5]).unwrap();
        assert_eq!(model.links()[hand.palm].name, "palm");
        let fingers: Vec<Finger> = hand.fingers.iter().map(|f| f.finger).collect();
        assert_eq!(fingers, [Finger::Thumb, Finger::Index]);
    }
}
