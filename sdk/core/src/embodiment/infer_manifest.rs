//! A complete manifest inferred from a URDF alone (issue 20: `signbot embodiment new`, then
//! `check`, then `run`, nothing edited by hand).
//!
//! Every inferred item carries a `# guessed: <why>` comment on its line, which
//! [`guesses`] reads back (`signbot embodiment check` lists them as warnings); what could not be
//! inferred is a `# TODO` that `check` refuses, naming the element. What is inferred, and where:
//! - groups and sides ([`super::infer_chains::infer_groups`]), the lower body (fixed base, wheels,
//!   else legs) and the feet ([`super::infer_chains::infer_feet`]);
//! - the 14 keypoints ([`super::infer_keypoints`]);
//! - the default pose and the spawn height ([`super::infer_pose`]);
//! - PD gains at that pose ([`super::infer_gains`]);
//! - per hand a `[[retarget.hand]]` vector-method configuration ([`super::infer_chains::infer_hand`]).
//!
//! No `[retarget.body]` map is written: without one the retargeter places the inferred arm
//! keypoints by inverse kinematics (`signbot_retarget::position`), which needs no joint-by-joint
//! map.

use std::fmt::Write as _;

use super::infer_chains::{infer_feet, infer_groups, infer_hand};
use super::infer_gains::{infer_gains, BANDWIDTH_HZ};
use super::infer_keypoints::infer_keypoints;
use super::infer_pose::infer_default_pose;
use super::{JointGroup, LowerBodyKind};
use crate::model::RobotModel;
use crate::side::Side;

/// The marker of an inferred item in a written manifest.
pub const GUESS_MARKER: &str = "# guessed:";

/// The low-pass factor of an inferred hand retargeter (SignBot's dex-retargeting configs use
/// 0.8 for the Linker hands).
pub const HAND_LOW_PASS: f64 = 0.8;

/// One inferred item of a manifest, read back by [`guesses`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Guess {
    /// The manifest line (1-based).
    pub line: usize,
    /// The table the item is in (`groups`, `frames`, `retarget.hand`, …).
    pub table: String,
    /// The item as written, before its comment.
    pub item: String,
    /// Why it was guessed.
    pub reason: String,
}

impl std::fmt::Display for Guess {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "line {} [{}] {} — {}",
            self.line, self.table, self.item, self.reason
        )
    }
}

/// The items of a manifest's text marked `# guessed:` (see the module docs).
pub fn guesses(text: &str) -> Vec<Guess> {
    let mut table = String::new();
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        if trimmed.starts_with('[') {
            let end = trimmed.find(']').unwrap_or(trimmed.len());
            table = trimmed[..end].trim_start_matches('[').to_owned();
        }
        let Some(at) = line.find(GUESS_MARKER) else {
            continue;
        };
        if trimmed.starts_with('#') {
            continue;
        }
        out.push(Guess {
            line: i + 1,
            table: table.clone(),
            item: line[..at].trim().trim_end_matches(',').to_owned(),
            reason: line[at + GUESS_MARKER.len()..].trim().to_owned(),
        });
    }
    out
}

fn toml_str(s: &str) -> String {
    toml::Value::String(s.to_owned()).to_string()
}

fn toml_list<'a>(items: impl IntoIterator<Item = &'a str>) -> String {
    let v: Vec<String> = items.into_iter().map(toml_str).collect();
    format!("[{}]", v.join(", "))
}

/// `x` with four significant digits, as a TOML float.
fn significant(x: f64) -> String {
    format!("{x:.3e}")
}

/// Writes a manifest for `model` with everything inferred that can be (module docs). `urdf` is
/// the path to write into the manifest (relative to where the manifest will live).
///
/// # Example
/// ```
/// use signbot_core::embodiment::infer_manifest::{guesses, infer_manifest};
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
/// let text = infer_manifest(&model, "arm", "arm.urdf");
/// assert!(text.contains(r#"left_arm = ["left_shoulder"]"#));
/// assert!(guesses(&text).iter().any(|g| g.table == "groups"));
/// # Ok::<(), signbot_core::model::ModelError>(())
/// ```
pub fn infer_manifest(model: &RobotModel, name: &str, urdf: &str) -> String {
    let inferred = infer_groups(model);
    let (groups, sides) = (&inferred.groups, &inferred.sides);
    let has = |g: JointGroup| groups.contains(&Some(g));
    let lower_body = if !model.is_floating() {
        LowerBodyKind::FixedBase
    } else if has(JointGroup::Wheels) {
        LowerBodyKind::Wheeled
    } else {
        LowerBodyKind::Legged
    };
    let keypoints = infer_keypoints(model, groups, sides);
    let pose = infer_default_pose(model, groups, sides, &keypoints);
    let names: Vec<&str> = model.dof_names().collect();

    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Embodiment manifest for '{name}', inferred from its URDF by `signbot embodiment new`.\n\
         # Every inferred item is marked `{GUESS_MARKER} <why>` (`signbot embodiment check` lists \
         them);\n# review them on the robot. Without a [retarget.body] map the arms are \
         retargeted by\n# inverse kinematics on the keypoints below (signbot_retarget::position). \
         Format:\n# the SDK's sdk/core/src/embodiment/example_manifest.toml.\n"
    );
    let _ = writeln!(out, "[robot]");
    let _ = writeln!(out, "name = {}", toml_str(name));
    let _ = writeln!(
        out,
        "description = {}",
        toml_str(&format!("{name}, inferred from its URDF"))
    );
    let _ = writeln!(out, "urdf = {}", toml_str(urdf));
    if model.is_floating() {
        let _ = writeln!(out, "base = \"floating\"");
        let spawn = pose.as_ref().map_or(1.0, |p| p.spawn_height);
        let _ = writeln!(
            out,
            "spawn_height = {spawn:.4}  {GUESS_MARKER} the root's height above the lowest collision point at the default pose, plus 5 mm"
        );
    } else {
        let _ = writeln!(out, "base = \"fixed\"");
    }
    let _ = writeln!(out, "\n[control]");
    let why = match lower_body {
        LowerBodyKind::FixedBase => "the base is fixed",
        LowerBodyKind::Wheeled => "it has wheel joints",
        LowerBodyKind::Legged => "a floating base without wheels stands on its legs",
    };
    let _ = writeln!(
        out,
        "lower_body = \"{}\"  {GUESS_MARKER} {why}",
        lower_body.key()
    );
    let _ = writeln!(out, "physics_hz = 200");
    let _ = writeln!(out, "control_hz = 50");

    let _ = writeln!(out, "\n[groups]");
    let mut unknown = Vec::new();
    for g in JointGroup::ALL {
        let members: Vec<usize> = (0..names.len()).filter(|&d| groups[d] == Some(g)).collect();
        if members.is_empty() {
            continue;
        }
        let mut reasons: Vec<&str> = members.iter().map(|&d| inferred.reasons[d]).collect();
        reasons.sort_unstable();
        reasons.dedup();
        let _ = writeln!(
            out,
            "{} = {}  {GUESS_MARKER} {}",
            g.key(),
            toml_list(members.iter().map(|&d| names[d])),
            reasons.join("; ")
        );
    }
    for (d, g) in groups.iter().enumerate() {
        if g.is_none() {
            unknown.push(names[d]);
        }
    }
    if !unknown.is_empty() {
        let _ = writeln!(
            out,
            "# TODO: nothing told which group these joints are in; add each to one of the groups above:"
        );
        for j in &unknown {
            let _ = writeln!(out, "#   {j}");
        }
    }

    let _ = writeln!(
        out,
        "\n# The default (standing) pose (sdk/core/src/embodiment/infer_pose.rs); joints not listed are 0."
    );
    let _ = writeln!(out, "[default_pose]");
    let mut q = model.neutral_configuration().as_slice().to_vec();
    if let Some(p) = &pose {
        for v in &p.values {
            q[model.q_offset() + v.dof] = v.value;
            let _ = writeln!(
                out,
                "{} = {}  {GUESS_MARKER} {}",
                toml_str(names[v.dof]),
                v.value,
                v.reason
            );
        }
        for note in &p.notes {
            let _ = writeln!(out, "# note: {note}");
        }
    }

    write_gains(&mut out, model, &q);

    let _ = writeln!(out, "\n[frames]");
    let _ = writeln!(
        out,
        "# The tracked keypoints (sdk/core/src/embodiment/infer_keypoints.rs); the arm ones are\n\
         # what the keypoint retargeter places."
    );
    let _ = writeln!(out, "keypoints = [");
    for k in &keypoints {
        let _ = writeln!(
            out,
            "  {{ name = {}, link = {} }},  {GUESS_MARKER} {}",
            toml_str(&k.name),
            toml_str(&k.link),
            k.reason
        );
    }
    let _ = writeln!(out, "]");
    let feet = infer_feet(model, groups, sides);
    if !feet.is_empty() && lower_body == LowerBodyKind::Legged {
        let _ = writeln!(
            out,
            "contact_links = {}  {GUESS_MARKER} per leg, its last joint's link when it holds the lowest collision shape, else the lowest link below it",
            toml_list(feet.iter().map(|&l| model.links()[l].name.as_str()))
        );
    } else if lower_body == LowerBodyKind::Wheeled {
        let wheels: Vec<&str> = (0..names.len())
            .filter(|&d| groups[d] == Some(JointGroup::Wheels))
            .map(|d| {
                model.links()[model.joints()[model.dof_joints()[d]].child_link]
                    .name
                    .as_str()
            })
            .collect();
        let _ = writeln!(
            out,
            "contact_links = {}  {GUESS_MARKER} the wheels' links",
            toml_list(wheels)
        );
    }

    write_hands(&mut out, model, groups);
    write_mass_policy(&mut out, model);
    out
}

/// The mass policy MuJoCo applies by default to a model of massless moving links (a shoulder of
/// three joints through two empty links, common in exported URDFs): `boundmass` and
/// `boundinertia`, and `balanceinertia`.
const MASS_POLICY: &str = "{ bound_mass = 0.01, bound_inertia = 1e-6, balance_inertia = true }";

/// `[simulation] mass_policy` when the model has moving bodies no engine can simulate: the
/// bounds of [`MASS_POLICY`] if they make every body physical, else a TODO.
fn write_mass_policy(out: &mut String, model: &RobotModel) {
    let mut refused = model.clone();
    let Err(crate::sim::SimError::NonPhysical { bodies }) =
        crate::sim::MassPolicy::default().apply(&mut refused)
    else {
        return;
    };
    let links: Vec<&str> = bodies.iter().map(|b| b.link.as_str()).collect();
    let policy = crate::sim::MassPolicy {
        bound_mass: Some(0.01),
        bound_inertia: Some(1e-6),
        balance_inertia: true,
        ..crate::sim::MassPolicy::default()
    };
    let mut bounded = model.clone();
    let _ = writeln!(
        out,
        "
[simulation]"
    );
    if policy.apply(&mut bounded).is_ok() {
        let _ = writeln!(
            out,
            "mass_policy = {MASS_POLICY}  {GUESS_MARKER} {} moving link(s) without mass or inertia: {}",
            links.len(),
            links.join(", ")
        );
    } else {
        let _ = writeln!(
            out,
            "# TODO: these moving links cannot be simulated even with {MASS_POLICY}; give them \
             mass in the URDF or a mass_policy here:\n#   {}",
            links.join(", ")
        );
    }
}

/// One `[[retarget.hand]]` per hand with fingers (the vector method, dex-retargeting).
fn write_hands(out: &mut String, model: &RobotModel, groups: &[Option<JointGroup>]) {
    for (side, group, key) in [
        (Side::Left, JointGroup::LeftHand, "left"),
        (Side::Right, JointGroup::RightHand, "right"),
    ] {
        let dofs: Vec<usize> = (0..groups.len())
            .filter(|&d| groups[d] == Some(group))
            .collect();
        let Some(hand) = infer_hand(model, side, &dofs) else {
            continue;
        };
        let link = |l: usize| model.links()[l].name.as_str();
        let palm = link(hand.palm);
        let fingers: Vec<String> = hand
            .fingers
            .iter()
            .map(|f| {
                format!(
                    "{} {} by {}",
                    f.finger.key(),
                    link(f.tip_link),
                    if f.by_name { "name" } else { "order" }
                )
            })
            .collect();
        let _ = writeln!(
            out,
            "\n# The {key} hand by the vector method: palm → fingertip vectors, human wrist (0) → \
             MediaPipe fingertips."
        );
        let _ = writeln!(
            out,
            "[[retarget.hand]]  {GUESS_MARKER} palm {palm}; {}",
            fingers.join(", ")
        );
        let _ = writeln!(out, "side = \"{key}\"");
        let names: Vec<&str> = model.dof_names().collect();
        let _ = writeln!(
            out,
            "joints = {}",
            toml_list(hand.dofs.iter().map(|&d| names[d]))
        );
        let _ = writeln!(
            out,
            "origin_links = {}",
            toml_list(hand.fingers.iter().map(|_| palm))
        );
        let _ = writeln!(
            out,
            "task_links = {}",
            toml_list(hand.fingers.iter().map(|f| link(f.tip_link)))
        );
        let zeros: Vec<String> = hand.fingers.iter().map(|_| "0".to_owned()).collect();
        let tips: Vec<String> = hand
            .fingers
            .iter()
            .map(|f| f.finger.tip_landmark().to_string())
            .collect();
        let _ = writeln!(out, "human_origin = [{}]", zeros.join(", "));
        let _ = writeln!(out, "human_task = [{}]", tips.join(", "));
        let _ = writeln!(
            out,
            "scaling = {:.4}  {GUESS_MARKER} the robot's palm → fingertip lengths over the built-in human hand's",
            hand.scaling
        );
        let _ = writeln!(out, "low_pass_alpha = {HAND_LOW_PASS}");
    }
}

/// One `[[pd]]` entry per DoF with gains guessed at the default pose `q` ([`infer_gains`]).
fn write_gains(out: &mut String, model: &RobotModel, q: &[f64]) {
    let _ = writeln!(
        out,
        "\n# PD gains, τ = kp (q* − q) − kd q̇ clipped to torque_limit (default: URDF effort):\n\
         # each joint's reflected inertia I at the default pose, a {BANDWIDTH_HZ} Hz bandwidth, \
         critically damped;\n# stiffer where the weight beyond the joint needs it, softer where \
         the effort limit allows no more\n# (sdk/core/src/embodiment/infer_gains.rs)."
    );
    let Some(gains) = infer_gains(model, q) else {
        let _ = writeln!(
            out,
            "[[pd]]\njoints = [\"*\"]\nkp = 0.0  # TODO: a positive stiffness\nkd = 0.0"
        );
        return;
    };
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
            "[[pd]]\njoints = [{}]\nkp = {}  {GUESS_MARKER} I = {:.3e}, bound by {}\nkd = {}",
            toml_str(name),
            significant(g.kp),
            g.inertia,
            g.bound.key(),
            significant(g.kd)
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guesses_are_read_back_with_their_table_and_reason() {
        let text =
            "[groups]\nlegs = [\"a\"]  # guessed: the joint's name\n# a comment # guessed: no\n\
                    [[retarget.hand]]  # guessed: palm p\nside = \"left\"\n";
        let g = guesses(text);
        assert_eq!(g.len(), 2, "{g:?}");
        assert_eq!(g[0].table, "groups");
        assert_eq!(g[0].item, "legs = [\"a\"]");
        assert_eq!(g[0].reason, "the joint's name");
        assert_eq!(g[1].table, "retarget.hand");
        assert_eq!(g[1].line, 4);
    }
}

#[cfg(test)]
mod inferred_tests {
    use super::*;
    use crate::embodiment::{EmbodimentSpec, JointGroup};
    use crate::kinematics::{forward_kinematics, link_pose};
    use crate::model::{BaseJoint, LoadOptions};

    fn fixture() -> (String, RobotModel) {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/urdf/humanoid55_floating.urdf"
        );
        let urdf = std::fs::read_to_string(path).unwrap();
        let model =
            RobotModel::from_urdf_str_with(&urdf, BaseJoint::Floating, LoadOptions::lenient())
                .unwrap()
                .0;
        (urdf, model)
    }

    #[test]
    fn an_inferred_manifest_resolves_without_todos_and_every_guess_is_marked() {
        let (urdf, model) = fixture();
        let text = infer_manifest(&model, "inferred", "robot.urdf");
        assert!(!text.contains("TODO"), "{text}");
        let spec = EmbodimentSpec::from_sources(&text, "/nowhere/inferred.toml", &urdf).unwrap();
        assert_eq!(spec.hand_retarget().len(), 2);
        assert!(spec.body_retarget().is_none());
        assert_eq!(spec.keypoints().len(), 14);
        assert_eq!(spec.group(JointGroup::Legs).len(), 10);
        assert_eq!(spec.contact_links().len(), 2);
        let g = guesses(&text);
        for table in [
            "groups",
            "default_pose",
            "frames",
            "retarget.hand",
            "pd",
            "control",
        ] {
            assert!(g.iter().any(|g| g.table == table), "no guess in [{table}]");
        }
    }

    #[test]
    fn the_default_pose_bends_the_knees_with_the_feet_flat_and_level() {
        let (urdf, model) = fixture();
        let text = infer_manifest(&model, "inferred", "robot.urdf");
        let spec = EmbodimentSpec::from_sources(&text, "/nowhere/inferred.toml", &urdf).unwrap();
        let knee = spec.model().dof_id("left_knee").unwrap();
        assert!(spec.default_pose()[knee].abs() > 0.25, "the knee is bent");
        let q = spec.default_configuration();
        let mut data = model.data();
        forward_kinematics(&model, &mut data, &q).unwrap();
        let mut zero = model.data();
        forward_kinematics(&model, &mut zero, model.neutral_configuration().as_slice()).unwrap();
        for &foot in spec.contact_links() {
            // The sole as level as at the zero pose (within 0.5°) …
            let tilt =
                link_pose(&model, &data, foot).rotation - link_pose(&model, &zero, foot).rotation;
            assert!(tilt.norm() < 0.01, "foot {foot} tilts by {}", tilt.norm());
            // … and under the hip within 1 cm, so the robot stands over its feet.
            let x = link_pose(&model, &data, foot).translation.x;
            assert!(x.abs() < 0.01 + link_pose(&model, &zero, foot).translation.x.abs());
        }
    }
}
