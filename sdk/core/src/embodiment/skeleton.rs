//! A manifest skeleton for a robot no one has described yet (`signbot embodiment new`).

use std::fmt::Write as _;

use super::infer_gains::{infer_gains, BANDWIDTH_HZ};
use super::infer_keypoints::infer_keypoints;
use super::summary::z_extent;
use super::{JointGroup, LowerBodyKind};
use crate::kinematics::{forward_kinematics, link_pose};
use crate::model::RobotModel;
use crate::side::Side;

/// Writes a manifest for `model` with joint groups guessed from the joint names, the spawn height
/// measured from the collision geometry, PD gains guessed from the model ([`infer_gains`]), and
/// `TODO`s where a person must decide (default pose, keypoints). `signbot embodiment check` then lists exactly what is still missing.
///
/// `urdf` is the path to write into the manifest (relative to where the manifest will live).
///
/// # Example
/// ```
/// use signbot_core::embodiment::manifest_skeleton;
/// use signbot_core::model::{BaseJoint, RobotModel};
///
/// let urdf = r#"<robot name="arm">
///   <link name="base"/>
///   <joint name="left_shoulder" type="revolute">
///     <parent link="base"/><child link="upper"/><axis xyz="0 1 0"/>
///     <limit lower="-1" upper="1" effort="10" velocity="1"/>
///   </joint>
///   <link name="upper"><inertial><mass value="1"/>
///     <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
/// </robot>"#;
/// let model = RobotModel::from_urdf_str(urdf, BaseJoint::Fixed)?;
/// let text = manifest_skeleton(&model, "arm", "arm.urdf");
/// assert!(text.contains(r#"left_arm = ["left_shoulder"]"#));
/// # Ok::<(), signbot_core::model::ModelError>(())
/// ```
pub fn manifest_skeleton(model: &RobotModel, name: &str, urdf: &str) -> String {
    let mut groups: Vec<(JointGroup, Vec<&str>)> =
        JointGroup::ALL.iter().map(|&g| (g, Vec::new())).collect();
    let mut unknown = Vec::new();
    for joint in model.dof_names() {
        match guess_group(joint) {
            Some(g) => groups
                .iter_mut()
                .find(|(k, _)| *k == g)
                .expect("every group is listed")
                .1
                .push(joint),
            None => unknown.push(joint),
        }
    }
    let has = |g: JointGroup| groups.iter().any(|(k, v)| *k == g && !v.is_empty());
    let lower_body = if !model.is_floating() {
        LowerBodyKind::FixedBase
    } else if has(JointGroup::Wheels) {
        LowerBodyKind::Wheeled
    } else {
        LowerBodyKind::Legged
    };

    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Embodiment manifest for '{name}', written by `signbot embodiment new`."
    );
    let _ = writeln!(
        out,
        "# Groups were guessed from joint names: review them. Fill in every TODO, then run"
    );
    let _ = writeln!(
        out,
        "# `signbot embodiment check <this file>` until it passes. The format is documented in"
    );
    let _ = writeln!(
        out,
        "# the SDK's sdk/core/src/embodiment/example_manifest.toml.\n"
    );
    let _ = writeln!(out, "[robot]");
    let _ = writeln!(out, "name = {}", toml_str(name));
    let _ = writeln!(out, "description = \"\"");
    let _ = writeln!(out, "urdf = {}", toml_str(urdf));
    if model.is_floating() {
        let _ = writeln!(out, "base = \"floating\"");
        let _ = writeln!(
            out,
            "# Measured: the root link's height above the lowest collision point at the zero pose [m].\n# Use the height at your default pose (`check` prints it as root_height)."
        );
        let _ = writeln!(out, "spawn_height = {:.4}", root_height_at_zero(model));
    } else {
        let _ = writeln!(out, "base = \"fixed\"");
    }
    let _ = writeln!(out, "\n[control]");
    let _ = writeln!(
        out,
        "lower_body = \"{}\"  # legged | wheeled | fixed_base",
        lower_body.key()
    );
    let _ = writeln!(out, "physics_hz = 200");
    let _ = writeln!(out, "control_hz = 50");
    let _ = writeln!(out, "\n[groups]");
    for (g, joints) in &groups {
        if !joints.is_empty() {
            let list: Vec<String> = joints.iter().map(|j| toml_str(j)).collect();
            let _ = writeln!(out, "{} = [{}]", g.key(), list.join(", "));
        }
    }
    if !unknown.is_empty() {
        let _ = writeln!(
            out,
            "# TODO: these joints matched no group; add each to one of the groups above:"
        );
        for j in &unknown {
            let _ = writeln!(out, "#   {j}");
        }
    }
    let _ = writeln!(
        out,
        "\n# TODO: the default (standing) pose; joints not listed are 0."
    );
    let _ = writeln!(out, "[default_pose]");
    write_gains(&mut out, model);
    let _ = writeln!(out, "\n[frames]");
    write_keypoints(&mut out, model);
    let contacts: Vec<String> = model
        .links()
        .iter()
        .map(|l| l.name.as_str())
        .filter(|n| {
            let n = n.to_ascii_lowercase();
            ["foot", "sole", "ankle", "wheel"]
                .iter()
                .any(|k| n.contains(k))
        })
        .map(toml_str)
        .collect();
    let _ = writeln!(
        out,
        "\n# Guessed from link names: the links that touch the ground."
    );
    let _ = writeln!(out, "contact_links = [{}]", contacts.join(", "));
    let _ = writeln!(
        out,
        "\n# Optional: [retarget.body] and [[retarget.hand]] (see the example manifest) to retarget\n# human sign motion onto this robot."
    );
    out
}

/// The keypoints guessed from the kinematic tree ([`infer_keypoints`]), each marked.
fn write_keypoints(out: &mut String, model: &RobotModel) {
    let groups: Vec<Option<JointGroup>> = model.dof_names().map(guess_group).collect();
    let sides: Vec<Option<Side>> = model
        .dof_names()
        .map(|n| side(n).map(|left| if left { Side::Left } else { Side::Right }))
        .collect();
    let keypoints = infer_keypoints(model, &groups, &sides);
    let _ = writeln!(
        out,
        "# Keypoints to track, guessed from the kinematic tree and the groups above \
         (sdk/core/src/embodiment/infer_keypoints.rs):\n# review them, and add any the robot \
         has that were missed."
    );
    let _ = writeln!(out, "keypoints = [");
    for k in &keypoints {
        let _ = writeln!(
            out,
            "  {{ name = {}, link = {} }},  # guessed: {}",
            toml_str(&k.name),
            toml_str(&k.link),
            k.reason
        );
    }
    let _ = writeln!(out, "]");
}

/// One `[[pd]]` entry per DoF with gains guessed from the model ([`infer_gains`]), each
/// marked as a guess with what it came from.
fn write_gains(out: &mut String, model: &RobotModel) {
    let _ = writeln!(
        out,
        "\n# PD gains, τ = kp (q* − q) − kd q̇ clipped to torque_limit (default: URDF effort)."
    );
    let q = model.neutral_configuration();
    let Some(gains) = infer_gains(model, q.as_slice()) else {
        let _ = writeln!(
            out,
            "[[pd]]\njoints = [\"*\"]\nkp = 0.0  # TODO: a positive stiffness\nkd = 0.0"
        );
        return;
    };
    let _ = writeln!(
        out,
        "# Guessed (sdk/core/src/embodiment/infer_gains.rs): each joint's reflected inertia I at \
         the zero pose,\n# a {BANDWIDTH_HZ} Hz bandwidth, critically damped; stiffer where the \
         weight beyond the joint needs it,\n# softer where the effort limit allows no more. \
         Review them on the robot."
    );
    for (name, g) in model.dof_names().zip(&gains) {
        if g.kp <= 0.0 {
            let _ = writeln!(
                out,
                "[[pd]]\njoints = [{}]\nkp = 0.0  # TODO: nothing of mass moves here; a positive stiffness\nkd = 0.0",
                toml_str(name)
            );
            continue;
        }
        let _ = writeln!(
            out,
            "[[pd]]\njoints = [{}]\nkp = {}  # guessed: I = {:.3e}, bound by {}\nkd = {}",
            toml_str(name),
            significant(g.kp),
            g.inertia,
            g.bound.key(),
            significant(g.kd)
        );
    }
}

/// `x` with four significant digits, as a TOML float (`1.234e2`).
fn significant(x: f64) -> String {
    format!("{x:.3e}")
}

fn toml_str(s: &str) -> String {
    toml::Value::String(s.to_owned()).to_string()
}

fn side(name: &str) -> Option<bool> {
    let n = name.to_ascii_lowercase();
    let starts = |p: &str| n.starts_with(p);
    let has = |p: &str| n.contains(p);
    let is_left = starts("left") || starts("l_") || has("_left") || has("_l_") || n.ends_with("_l");
    let is_right =
        starts("right") || starts("r_") || has("_right") || has("_r_") || n.ends_with("_r");
    match (is_left, is_right) {
        (true, false) => Some(true),
        (false, true) => Some(false),
        _ => None,
    }
}

/// A group from the words in a joint name, or `None` when the name says too little.
fn guess_group(name: &str) -> Option<JointGroup> {
    let n = name.to_ascii_lowercase();
    let any = |words: &[&str]| words.iter().any(|w| n.contains(w));
    let sided =
        |left: JointGroup, right: JointGroup| side(name).map(|l| if l { left } else { right });
    if any(&["wheel"]) {
        Some(JointGroup::Wheels)
    } else if any(&["neck", "head"]) {
        Some(JointGroup::Head)
    } else if any(&[
        "finger", "thumb", "index", "middle", "ring", "little", "pinky",
    ]) {
        sided(JointGroup::LeftHand, JointGroup::RightHand)
    } else if any(&["wrist"]) {
        sided(JointGroup::LeftWrist, JointGroup::RightWrist)
    } else if any(&["shoulder", "elbow", "arm"]) {
        sided(JointGroup::LeftArm, JointGroup::RightArm)
    } else if any(&[
        "hip", "knee", "ankle", "leg", "thigh", "shin", "foot", "toe",
    ]) {
        Some(JointGroup::Legs)
    } else if any(&["torso", "waist", "spine", "trunk", "chest", "pelvis"]) {
        Some(JointGroup::Torso)
    } else {
        None
    }
}

fn root_height_at_zero(model: &RobotModel) -> f64 {
    let q = model.neutral_configuration();
    let mut data = model.data();
    if forward_kinematics(model, &mut data, q.as_slice()).is_err() {
        return 1.0;
    }
    let mut low = f64::INFINITY;
    for (i, link) in model.links().iter().enumerate() {
        let pose = link_pose(model, &data, i);
        for shape in &link.collisions {
            low = low.min(z_extent(&pose.compose(&shape.origin), &shape.geometry).0);
        }
        low = low.min(pose.translation.z);
    }
    -low
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_are_guessed_from_common_joint_names() {
        use JointGroup as G;
        let cases = [
            ("left_hip_yaw_joint", Some(G::Legs)),
            ("right_knee", Some(G::Legs)),
            ("torso_joint", Some(G::Torso)),
            ("L_shoulder_pitch", Some(G::LeftArm)),
            ("right_elbow_joint", Some(G::RightArm)),
            ("LEFT_J1", None),
            ("left_wrist_roll", Some(G::LeftWrist)),
            ("R_index_joint1", Some(G::RightHand)),
            ("thumb_joint1", None),
            ("LEFT_WHEEL", Some(G::Wheels)),
            ("NECK1", Some(G::Head)),
        ];
        for (name, expected) in cases {
            assert_eq!(guess_group(name), expected, "{name}");
        }
    }
}
