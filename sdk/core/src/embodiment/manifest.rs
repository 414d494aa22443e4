//! The manifest file as written: TOML deserialized without interpretation.
//!
//! The documented example is `example_manifest.toml` beside this file; `EmbodimentSpec` resolves
//! these names against the robot model.

use std::collections::BTreeMap;

use serde::Deserialize;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Manifest {
    pub(crate) robot: RobotSection,
    pub(crate) control: ControlSection,
    #[serde(default)]
    pub(crate) groups: GroupsSection,
    #[serde(default)]
    pub(crate) default_pose: BTreeMap<String, f64>,
    #[serde(default)]
    pub(crate) pd: Vec<PdEntry>,
    #[serde(default)]
    pub(crate) frames: FramesSection,
    #[serde(default)]
    pub(crate) retarget: RetargetSection,
    #[serde(default)]
    pub(crate) policy: PolicySection,
    #[serde(default)]
    pub(crate) simulation: SimulationSection,
}

/// `[simulation]`: what the physics backends need beyond the URDF.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SimulationSection {
    /// Moving bodies a physics engine cannot simulate: refused (default) or fixed as named.
    #[serde(default)]
    pub(crate) mass_policy: crate::sim::MassPolicy,
    /// DoFs driven kinematically (set to their targets each step, their mass lumped into the
    /// parent body): joint groups (`left_hand`), joint names or glob patterns.
    #[serde(default)]
    pub(crate) kinematic_joints: Vec<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RobotSection {
    pub(crate) name: String,
    #[serde(default)]
    pub(crate) description: String,
    pub(crate) urdf: String,
    pub(crate) base: BaseKind,
    #[serde(default)]
    pub(crate) spawn_height: Option<f64>,
    /// Folders searched for `package://` meshes (relative to the manifest), before
    /// `ROS_PACKAGE_PATH`.
    #[serde(default)]
    pub(crate) package_path: Vec<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum BaseKind {
    Floating,
    Fixed,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ControlSection {
    pub(crate) lower_body: super::LowerBodyKind,
    pub(crate) physics_hz: f64,
    pub(crate) control_hz: f64,
}

/// The joint groups; a struct (not a map) so that a misspelt group is a parse error that lists
/// the valid names.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct GroupsSection {
    #[serde(default)]
    pub(crate) legs: Vec<String>,
    #[serde(default)]
    pub(crate) torso: Vec<String>,
    #[serde(default)]
    pub(crate) left_arm: Vec<String>,
    #[serde(default)]
    pub(crate) right_arm: Vec<String>,
    #[serde(default)]
    pub(crate) left_wrist: Vec<String>,
    #[serde(default)]
    pub(crate) right_wrist: Vec<String>,
    #[serde(default)]
    pub(crate) left_hand: Vec<String>,
    #[serde(default)]
    pub(crate) right_hand: Vec<String>,
    #[serde(default)]
    pub(crate) wheels: Vec<String>,
    #[serde(default)]
    pub(crate) head: Vec<String>,
}

impl GroupsSection {
    /// The patterns of each group, in [`JointGroup::ALL`](super::JointGroup::ALL) order.
    pub(crate) fn patterns(&self) -> [(super::JointGroup, &[String]); 10] {
        use super::JointGroup as G;
        [
            (G::Legs, &self.legs),
            (G::Torso, &self.torso),
            (G::LeftArm, &self.left_arm),
            (G::RightArm, &self.right_arm),
            (G::LeftWrist, &self.left_wrist),
            (G::RightWrist, &self.right_wrist),
            (G::LeftHand, &self.left_hand),
            (G::RightHand, &self.right_hand),
            (G::Wheels, &self.wheels),
            (G::Head, &self.head),
        ]
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PdEntry {
    pub(crate) joints: Vec<String>,
    pub(crate) kp: f64,
    pub(crate) kd: f64,
    #[serde(default)]
    pub(crate) torque_limit: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FramesSection {
    #[serde(default)]
    pub(crate) keypoints: Vec<KeypointEntry>,
    #[serde(default)]
    pub(crate) contact_links: Vec<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct KeypointEntry {
    pub(crate) name: String,
    pub(crate) link: String,
    #[serde(default)]
    pub(crate) offset: Option<[f64; 3]>,
}

/// `[policy]`: the tables a learned lower body of the robot is built from, kept as written. Their
/// types belong to the control and RL crates, which read them through
/// [`EmbodimentSpec::policy_entry`](super::EmbodimentSpec::policy_entry); a misspelt table is a
/// parse error here.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PolicySection {
    #[serde(default)]
    pub(crate) observation: Option<toml::Table>,
    #[serde(default)]
    pub(crate) actions: Option<toml::Table>,
    #[serde(default)]
    pub(crate) randomization: Option<toml::Table>,
}

impl PolicySection {
    pub(crate) fn get(&self, entry: super::PolicyEntry) -> Option<&toml::Table> {
        use super::PolicyEntry as E;
        match entry {
            E::Observation => self.observation.as_ref(),
            E::Actions => self.actions.as_ref(),
            E::Randomization => self.randomization.as_ref(),
        }
    }
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RetargetSection {
    #[serde(default)]
    pub(crate) body: Option<BodyRetargetSection>,
    #[serde(default)]
    pub(crate) hand: Vec<HandRetargetEntry>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct BodyRetargetSection {
    #[serde(default)]
    pub(crate) tpose: BTreeMap<String, f64>,
    pub(crate) map: Vec<BodyMapEntry>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct BodyMapEntry {
    pub(crate) smplx: String,
    pub(crate) joints: Vec<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct HandRetargetEntry {
    pub(crate) side: super::Side,
    pub(crate) joints: Vec<String>,
    pub(crate) origin_links: Vec<String>,
    pub(crate) task_links: Vec<String>,
    pub(crate) human_origin: Vec<usize>,
    pub(crate) human_task: Vec<usize>,
    pub(crate) scaling: f64,
    pub(crate) low_pass_alpha: f64,
    #[serde(default = "default_huber_delta")]
    pub(crate) huber_delta: f64,
    #[serde(default = "default_normal_delta")]
    pub(crate) normal_delta: f64,
}

fn default_huber_delta() -> f64 {
    0.02
}

fn default_normal_delta() -> f64 {
    4e-3
}
