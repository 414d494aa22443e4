//! The 14 tracked keypoints (pelvis, torso, hips, knees, ankles, shoulders, elbows, hands) of a
//! robot no one has described yet, from its kinematic tree (issue 20, `embodiment new`).
//!
//! Given the joint groups (guessed from names, or the manifest's), each chain is read in tree
//! order at the zero pose: a limb's first joint is its root (hip, shoulder), its last its end
//! (ankle; the hand is the palm, where the finger joints attach, else the arm's or wrist's last
//! link), and the middle keypoint (knee, elbow) the joint of the chain farthest from both ends.
//! A shoulder or hip built from several co-located joints, a 1- to 3-DoF wrist and any finger
//! count all read the same way; only the names' sides and groups matter, not their spelling.

use super::JointGroup;
use crate::kinematics::{forward_kinematics, link_pose};
use crate::model::RobotModel;
use crate::side::Side;

/// One guessed keypoint.
#[derive(Debug, Clone, PartialEq)]
pub struct InferredKeypoint {
    /// The keypoint's name (as in the shipped manifests: `left_elbow`, …).
    pub name: String,
    /// The link it sits on.
    pub link: String,
    /// How it was found, for the manifest's comment.
    pub reason: &'static str,
}

/// The keypoints of `model` whose chains `groups` (one entry per DoF, canonical order; `None`
/// for a DoF in no group) and `sides` (the side each DoF's name says) make out. A keypoint
/// whose chain is missing (no legs on an arm, no torso joint) is left out.
pub fn infer_keypoints(
    model: &RobotModel,
    groups: &[Option<JointGroup>],
    sides: &[Option<Side>],
) -> Vec<InferredKeypoint> {
    let mut data = model.data();
    let q = model.neutral_configuration();
    if forward_kinematics(model, &mut data, q.as_slice()).is_err() {
        return Vec::new();
    }
    let dof_link = |dof: usize| model.joints()[model.dof_joints()[dof]].child_link;
    let position = |link: usize| link_pose(model, &data, link).translation;
    let name_of = |link: usize| model.links()[link].name.clone();
    // DoFs of a chain in canonical (tree, parent-first) order.
    let chain = |pick: &dyn Fn(usize) -> bool| -> Vec<usize> {
        (0..groups.len()).filter(|&d| pick(d)).collect()
    };
    // The chain's joint farthest from both of its ends.
    let middle = |links: &[usize], first: usize, last: usize| -> Option<usize> {
        let (a, b) = (position(first), position(last));
        links
            .iter()
            .copied()
            .filter(|&l| l != first && l != last)
            .max_by(|&x, &y| {
                let score = |l: usize| (position(l) - a).norm().min((position(l) - b).norm());
                score(x).total_cmp(&score(y))
            })
    };
    let mut out = vec![InferredKeypoint {
        name: "pelvis".into(),
        link: name_of(0),
        reason: "the root link",
    }];
    let prefix_of = |side: Side| match side {
        Side::Left => "left",
        Side::Right => "right",
    };
    for side in [Side::Left, Side::Right] {
        let prefix = prefix_of(side);
        let legs = chain(&|d| groups[d] == Some(JointGroup::Legs) && sides[d] == Some(side));
        if let (Some(&first), Some(&last)) = (legs.first(), legs.last()) {
            let links: Vec<usize> = legs.iter().map(|&d| dof_link(d)).collect();
            let (hip, ankle) = (dof_link(first), dof_link(last));
            out.push(InferredKeypoint {
                name: format!("{prefix}_hip"),
                link: name_of(hip),
                reason: "the leg's first joint",
            });
            if let Some(knee) = middle(&links, hip, ankle) {
                out.push(InferredKeypoint {
                    name: format!("{prefix}_knee"),
                    link: name_of(knee),
                    reason: "the leg joint farthest from hip and ankle",
                });
            }
            out.push(InferredKeypoint {
                name: format!("{prefix}_ankle"),
                link: name_of(ankle),
                reason: "the leg's last joint",
            });
        }
    }
    let torso = chain(&|d| groups[d] == Some(JointGroup::Torso));
    if let Some(&last) = torso.last() {
        out.push(InferredKeypoint {
            name: "torso".into(),
            link: name_of(dof_link(last)),
            reason: "the torso's last joint",
        });
    }
    for side in [Side::Left, Side::Right] {
        let prefix = prefix_of(side);
        let [arm_group, wrist_group, hand_group] = JointGroup::limb(side);
        let arm = chain(&|d| groups[d] == Some(arm_group) || groups[d] == Some(wrist_group));
        let Some(&first) = arm.first() else { continue };
        let shoulder = dof_link(first);
        // The palm: the link the fingers hang from; else the arm's (or wrist's) last link.
        let fingers = chain(&|d| groups[d] == Some(hand_group));
        let (hand, hand_reason) = if fingers.is_empty() {
            (
                dof_link(*arm.last().expect("not empty")),
                "the arm's last joint",
            )
        } else {
            let parents: Vec<usize> = fingers
                .iter()
                .map(|&f| model.joints()[model.dof_joints()[f]].parent_link)
                .collect();
            (
                common_ancestor(model, &parents),
                "the link all finger joints hang from",
            )
        };
        let links: Vec<usize> = arm.iter().map(|&d| dof_link(d)).collect();
        out.push(InferredKeypoint {
            name: format!("{prefix}_shoulder"),
            link: name_of(shoulder),
            reason: "the arm's first joint",
        });
        if let Some(elbow) = middle(&links, shoulder, hand) {
            out.push(InferredKeypoint {
                name: format!("{prefix}_elbow"),
                link: name_of(elbow),
                reason: "the arm joint farthest from shoulder and hand",
            });
        }
        out.push(InferredKeypoint {
            name: format!("{prefix}_hand"),
            link: name_of(hand),
            reason: hand_reason,
        });
    }
    out
}

/// The deepest link that is `links` or an ancestor of every one of them.
pub(super) fn common_ancestor(model: &RobotModel, links: &[usize]) -> usize {
    let path = |mut l: usize| {
        let mut up = vec![l];
        while let Some(j) = model.links()[l].parent_joint {
            l = model.joints()[j].parent_link;
            up.push(l);
        }
        up.reverse();
        up
    };
    let paths: Vec<Vec<usize>> = links.iter().map(|&l| path(l)).collect();
    let mut common = paths[0][0];
    for (depth, &l) in paths[0].iter().enumerate() {
        if paths.iter().all(|p| p.get(depth) == Some(&l)) {
            common = l;
        } else {
            break;
        }
    }
    common
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{BaseJoint, LoadOptions};

    /// A humanoid's arms of our own: a 3-joint shoulder built from massless links, a 2-DoF
    /// wrist and a 3-fingered hand, joints named unlike the shipped robots.
    fn odd_arms() -> RobotModel {
        let mut links = vec![r#"<link name="base"><inertial><mass value="10"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>"#.to_string()];
        let mut joints = Vec::new();
        let mut chain = |parent: &str, child: &str, joint: &str, xyz: &str, mass: f64| {
            let inertial = if mass > 0.0 {
                format!(
                    r#"<inertial><mass value="{mass}"/><inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial>"#
                )
            } else {
                String::new()
            };
            links.push(format!(r#"<link name="{child}">{inertial}</link>"#));
            joints.push(format!(r#"<joint name="{joint}" type="revolute"><parent link="{parent}"/><child link="{child}"/><origin xyz="{xyz}"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="50" velocity="5"/></joint>"#));
        };
        for (s, y) in [("l", "0.2"), ("r", "-0.2")] {
            let n = |x: &str| format!("{s}_{x}");
            chain("base", &n("sh1"), &n("arm_j1"), &format!("0 {y} 0.5"), 0.0);
            chain(&n("sh1"), &n("sh2"), &n("arm_j2"), "0 0 0", 0.0);
            chain(&n("sh2"), &n("upper"), &n("arm_j3"), "0 0 0", 1.0);
            chain(&n("upper"), &n("fore"), &n("arm_j4"), "0 0 -0.3", 0.8);
            chain(&n("fore"), &n("w1"), &n("wrist_a"), "0 0 -0.25", 0.0);
            chain(&n("w1"), &n("palm"), &n("wrist_b"), "0 0 0", 0.3);
            for f in ["index", "middle", "thumb"] {
                chain(
                    &n("palm"),
                    &n(&format!("{f}1")),
                    &n(&format!("{f}_1")),
                    "0 0 -0.08",
                    0.02,
                );
                chain(
                    &n(&format!("{f}1")),
                    &n(&format!("{f}2")),
                    &n(&format!("{f}_2")),
                    "0 0 -0.03",
                    0.01,
                );
            }
        }
        let urdf = format!(
            r#"<robot name="odd">{}{}</robot>"#,
            links.join(""),
            joints.join("")
        );
        RobotModel::from_urdf_str_with(&urdf, BaseJoint::Fixed, LoadOptions::lenient())
            .unwrap()
            .0
    }

    #[test]
    fn shoulder_elbow_and_palm_of_an_unfamiliar_arm() {
        use JointGroup as G;
        let model = odd_arms();
        let groups: Vec<Option<JointGroup>> = model
            .dof_names()
            .map(|n| {
                let left = n.starts_with("l_");
                let pick = |l: G, r: G| Some(if left { l } else { r });
                if n.contains("arm") {
                    pick(G::LeftArm, G::RightArm)
                } else if n.contains("wrist") {
                    pick(G::LeftWrist, G::RightWrist)
                } else {
                    pick(G::LeftHand, G::RightHand)
                }
            })
            .collect();
        let sides: Vec<Option<Side>> = model
            .dof_names()
            .map(|n| {
                Some(if n.starts_with("l_") {
                    Side::Left
                } else {
                    Side::Right
                })
            })
            .collect();
        let k = infer_keypoints(&model, &groups, &sides);
        let link = |name: &str| k.iter().find(|k| k.name == name).map(|k| k.link.clone());
        assert_eq!(link("pelvis").as_deref(), Some("base"));
        for (s, side) in [("l", "left"), ("r", "right")] {
            assert_eq!(link(&format!("{side}_shoulder")), Some(format!("{s}_sh1")));
            // The elbow: 0.3 m below the shoulder, 0.25 m above the wrist.
            assert_eq!(link(&format!("{side}_elbow")), Some(format!("{s}_fore")));
            // The palm all three fingers hang from, not a finger's own link.
            assert_eq!(link(&format!("{side}_hand")), Some(format!("{s}_palm")));
        }
        // No legs, no torso joint: those keypoints are left out, not invented.
        assert!(link("left_knee").is_none() && link("torso").is_none());
    }
}
