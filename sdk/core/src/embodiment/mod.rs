//! Embodiments: a robot model plus what the controllers and the retargeter need to know about it.
//!
//! An embodiment is described by a **manifest** (TOML) beside its URDF, so a new robot needs no
//! Rust: joint groups, default pose, PD gains and torque limits, keypoint frames, contact links,
//! spawn height, the lower-body controller kind, control rates, the body and hand retargeting
//! configuration, and what a learned lower body reads and drives ([`PolicyEntry`]). The format is
//! documented by a commented example, [`EXAMPLE_MANIFEST`]
//! (`sdk/core/src/embodiment/example_manifest.toml`).
//!
//! [`EmbodimentSpec`] is a manifest resolved against its model: every name is an index, every
//! pattern expanded, every value checked. [`Embodiment`] is the trait the rest of the SDK takes;
//! [`ManifestEmbodiment`] implements it from a manifest.
//!
//! # Example
//! ```
//! use std::path::Path;
//! use signbot_core::embodiment::{Embodiment, EmbodimentSpec, JointGroup, ManifestEmbodiment};
//!
//! let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/embodiment");
//! let spec = EmbodimentSpec::from_manifest_file(dir.join("example_manifest.toml"))?;
//! let robot = ManifestEmbodiment::new(spec);
//! assert_eq!(robot.spec().model().dof(), 55);
//! assert_eq!(robot.spec().group(JointGroup::Legs).len(), 10);
//! # Ok::<(), signbot_core::embodiment::ManifestError>(())
//! ```

mod error;
pub mod infer_chains;
pub mod infer_gains;
pub mod infer_keypoints;
pub mod infer_manifest;
pub mod infer_pose;
mod manifest;
mod resolve;
pub mod signer;
mod summary;

use std::fmt;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use serde::Deserialize;

pub use error::{ManifestError, ManifestProblem};
pub use summary::{EmbodimentSummary, GroupCount};

use crate::model::RobotModel;
pub use crate::side::Side;

/// The commented example manifest that documents the format.
pub const EXAMPLE_MANIFEST: &str = include_str!("example_manifest.toml");

/// A robot as the SDK's controllers, backends and retargeter see it.
///
/// Object-safe: hold it as `Box<dyn Embodiment>`. [`ManifestEmbodiment`] is the implementation
/// for a manifest; an embodiment plugin implements it too.
pub trait Embodiment: Send + Sync + fmt::Debug {
    /// The resolved description.
    fn spec(&self) -> &EmbodimentSpec;

    /// The embodiment's name.
    fn name(&self) -> &str {
        self.spec().name()
    }
}

/// An [`Embodiment`] made from a manifest.
#[derive(Debug, Clone)]
pub struct ManifestEmbodiment {
    spec: EmbodimentSpec,
}

impl ManifestEmbodiment {
    /// Wraps a resolved manifest.
    pub fn new(spec: EmbodimentSpec) -> Self {
        Self { spec }
    }

    /// Loads and resolves a manifest file (its URDF path is relative to it).
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ManifestError> {
        EmbodimentSpec::from_manifest_file(path).map(Self::new)
    }
}

impl Embodiment for ManifestEmbodiment {
    fn spec(&self) -> &EmbodimentSpec {
        &self.spec
    }
}

/// The groups a DoF can belong to. Every DoF is in exactly one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum JointGroup {
    /// Hips, knees, ankles.
    Legs,
    /// Waist or torso column.
    Torso,
    /// Left shoulder, elbow (and forearm roll).
    LeftArm,
    /// Right shoulder, elbow (and forearm roll).
    RightArm,
    /// Left wrist.
    LeftWrist,
    /// Right wrist.
    RightWrist,
    /// Left fingers.
    LeftHand,
    /// Right fingers.
    RightHand,
    /// Driven wheels.
    Wheels,
    /// Neck and head.
    Head,
}

impl JointGroup {
    /// Every group, in manifest order.
    pub const ALL: [JointGroup; 10] = [
        Self::Legs,
        Self::Torso,
        Self::LeftArm,
        Self::RightArm,
        Self::LeftWrist,
        Self::RightWrist,
        Self::LeftHand,
        Self::RightHand,
        Self::Wheels,
        Self::Head,
    ];

    /// The arm, wrist and hand groups of one side, shoulder outward.
    pub fn limb(side: crate::side::Side) -> [Self; 3] {
        match side {
            crate::side::Side::Left => [Self::LeftArm, Self::LeftWrist, Self::LeftHand],
            crate::side::Side::Right => [Self::RightArm, Self::RightWrist, Self::RightHand],
        }
    }

    /// The group's key in the manifest's `[groups]` table.
    pub fn key(self) -> &'static str {
        match self {
            Self::Legs => "legs",
            Self::Torso => "torso",
            Self::LeftArm => "left_arm",
            Self::RightArm => "right_arm",
            Self::LeftWrist => "left_wrist",
            Self::RightWrist => "right_wrist",
            Self::LeftHand => "left_hand",
            Self::RightHand => "right_hand",
            Self::Wheels => "wheels",
            Self::Head => "head",
        }
    }

    /// Whether the group is driven by the upper-body tracker (everything above the hips).
    pub fn is_upper_body(self) -> bool {
        !matches!(self, Self::Legs | Self::Wheels)
    }
}

impl fmt::Display for JointGroup {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.key())
    }
}

/// Which lower-body controller keeps the base where the reference wants it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LowerBodyKind {
    /// A legged robot balanced by a learned (PPO) policy.
    Legged,
    /// A wheeled base held by model predictive control.
    Wheeled,
    /// No lower body: the root link is bolted to the world.
    FixedBase,
}

impl LowerBodyKind {
    /// The manifest spelling.
    pub fn key(self) -> &'static str {
        match self {
            Self::Legged => "legged",
            Self::Wheeled => "wheeled",
            Self::FixedBase => "fixed_base",
        }
    }
}

/// Physics and control rates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlRates {
    /// Physics rate \[Hz\].
    pub physics_hz: f64,
    /// Control (policy) rate \[Hz\]; `physics_hz / control_hz` is a whole number.
    pub control_hz: f64,
}

impl ControlRates {
    /// Physics steps per control step.
    pub fn decimation(&self) -> usize {
        (self.physics_hz / self.control_hz).round() as usize
    }

    /// The physics time step \[s\].
    pub fn physics_dt(&self) -> f64 {
        1.0 / self.physics_hz
    }
}

/// PD gains and torque limit of one DoF: τ = kp (q* − q) − kd q̇, clipped to ±torque_limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PdGains {
    /// Stiffness [N·m/rad or N/m].
    pub kp: f64,
    /// Damping [N·m·s/rad or N·s/m].
    pub kd: f64,
    /// Torque (force) limit [N·m or N].
    pub torque_limit: f64,
}

/// A tracked point: a link (or fixed frame) and an offset in it.
#[derive(Debug, Clone, PartialEq)]
pub struct Keypoint {
    /// Name (e.g. `left_elbow`).
    pub name: String,
    /// The link index in the model.
    pub link: usize,
    /// Offset of the point in the link frame \[m\].
    pub offset: Vector3<f64>,
}

impl Keypoint {
    /// The point's world position after a forward kinematics of `data`.
    pub fn position(
        &self,
        model: &crate::model::RobotModel,
        data: &crate::model::ModelData,
    ) -> Vector3<f64> {
        crate::kinematics::link_pose(model, data, self.link).transform_point(&self.offset)
    }
}

/// One SMPL-X joint's rotation carried onto robot joints.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyRetargetEntry {
    /// SMPL-X joint index ([`crate::motion::smplx::JOINT_NAMES`]).
    pub smplx_joint: usize,
    /// The robot DoFs it drives, from the root outward.
    pub dofs: Vec<usize>,
}

/// The body retargeting configuration (paper §IV-A).
#[derive(Debug, Clone, PartialEq)]
pub struct BodyRetargetMap {
    /// The robot's T-pose, per DoF.
    pub tpose: Vec<f64>,
    /// SMPL-X joint → robot joints.
    pub entries: Vec<BodyRetargetEntry>,
}

/// The hand retargeting configuration of one hand (dex-retargeting's vector method).
#[derive(Debug, Clone, PartialEq)]
pub struct HandRetargetConfig {
    /// Which hand.
    pub side: Side,
    /// The optimised DoFs, in canonical order.
    pub dofs: Vec<usize>,
    /// Origin link of each vector.
    pub origin_links: Vec<usize>,
    /// Task link of each vector.
    pub task_links: Vec<usize>,
    /// Human keypoint (21-point MediaPipe order) at the origin of each vector.
    pub human_origin: Vec<usize>,
    /// Human keypoint at the tip of each vector.
    pub human_task: Vec<usize>,
    /// Scale from human to robot vectors.
    pub scaling: f64,
    /// Low-pass factor α of y_k = y_{k−1} + α (x_k − y_{k−1}), in \[0, 1\].
    pub low_pass_alpha: f64,
    /// Huber (smooth-L1) parameter β \[m\].
    pub huber_delta: f64,
    /// Regularisation weight towards the previous solution.
    pub normal_delta: f64,
}

/// A table of the manifest's `[policy]`: data a learned lower body of the robot is built from.
/// The types are the control and RL crates' (named below); the manifest keeps the tables as
/// written and [`EmbodimentSpec::policy_entry`] reads one as such a type. A robot without a table
/// gets what those crates derive from its groups and keypoints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum PolicyEntry {
    /// `[policy.observation]`: the observation layout a policy reads, whose tracked DoFs and key
    /// bodies the episode's rewards and metrics use
    /// (`signbot_control::observation::ObservationLayout`).
    Observation,
    /// `[policy.actions]`: how a policy's actions become joint targets
    /// (`signbot_control::policy::ActionConfig`).
    Actions,
    /// `[policy.randomization]`: the domain randomization of training
    /// (`signbot_rl::randomize::Randomization`).
    Randomization,
}

impl PolicyEntry {
    /// The table's key under `[policy]`.
    pub fn key(self) -> &'static str {
        match self {
            Self::Observation => "observation",
            Self::Actions => "actions",
            Self::Randomization => "randomization",
        }
    }
}

impl fmt::Display for PolicyEntry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[policy.{}]", self.key())
    }
}

/// A manifest resolved against its robot model.
#[derive(Debug, Clone)]
pub struct EmbodimentSpec {
    name: String,
    description: String,
    manifest_path: PathBuf,
    urdf_path: PathBuf,
    urdf: String,
    model: RobotModel,
    spawn_height: f64,
    lower_body: LowerBodyKind,
    rates: ControlRates,
    group_of_dof: Vec<JointGroup>,
    default_pose: Vec<f64>,
    pd: Vec<PdGains>,
    keypoints: Vec<Keypoint>,
    contact_links: Vec<usize>,
    body_retarget: Option<BodyRetargetMap>,
    hand_retarget: Vec<HandRetargetConfig>,
    policy: manifest::PolicySection,
    repairs: Vec<crate::model::Repair>,
    mass_policy: crate::sim::MassPolicy,
    kinematic_joints: Vec<String>,
    package_paths: Vec<PathBuf>,
}

impl EmbodimentSpec {
    /// Loads a manifest file and the URDF it names (relative to the manifest), each a regular
    /// file of at most [`MAX_TEXT_BYTES`](crate::limits::MAX_TEXT_BYTES).
    pub fn from_manifest_file(path: impl AsRef<Path>) -> Result<Self, ManifestError> {
        let path = path.as_ref();
        let read = |path: &Path| {
            crate::limits::read_to_string_bounded(path, crate::limits::MAX_TEXT_BYTES).map_err(
                |e| match e {
                    crate::limits::InputError::Io { path, source } => {
                        ManifestError::Io { path, source }
                    }
                    source => ManifestError::Refused { source },
                },
            )
        };
        let text = read(path)?;
        resolve::resolve(&text, path, |urdf| {
            let urdf_path = path.parent().unwrap_or(Path::new(".")).join(urdf);
            read(&urdf_path).map(|xml| (urdf_path, xml))
        })
    }

    /// Resolves a manifest whose URDF text is already at hand (built-in embodiments embed both).
    /// `manifest_path` is only used in messages and as [`manifest_path`](Self::manifest_path).
    pub fn from_sources(
        manifest: &str,
        manifest_path: impl AsRef<Path>,
        urdf: &str,
    ) -> Result<Self, ManifestError> {
        let path = manifest_path.as_ref();
        resolve::resolve(manifest, path, |name| {
            let urdf_path = path.parent().unwrap_or(Path::new(".")).join(name);
            Ok((urdf_path, urdf.to_owned()))
        })
    }

    /// Name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// One-line description.
    pub fn description(&self) -> &str {
        &self.description
    }

    /// Where the manifest came from.
    pub fn manifest_path(&self) -> &Path {
        &self.manifest_path
    }

    /// The URDF path, as resolved from the manifest.
    pub fn urdf_path(&self) -> &Path {
        &self.urdf_path
    }

    /// The URDF text the model was built from (backends build their worlds from it).
    pub fn urdf(&self) -> &str {
        &self.urdf
    }

    /// What lenient loading repaired in the URDF (merged frames, assumed limits, …): the
    /// warnings of `signbot embodiment check`.
    pub fn repairs(&self) -> &[crate::model::Repair] {
        &self.repairs
    }

    /// The manifest's `[robot] package_path`, resolved against the manifest's folder: where
    /// `package://` meshes are searched before `ROS_PACKAGE_PATH`.
    pub fn package_paths(&self) -> &[PathBuf] {
        &self.package_paths
    }

    /// The manifest's `[simulation] mass_policy`: what the backends do with moving bodies they
    /// cannot simulate.
    pub fn mass_policy(&self) -> crate::sim::MassPolicy {
        self.mass_policy
    }

    /// The manifest's `[simulation] kinematic_joints`, resolved to DoF names in canonical order:
    /// the DoFs every backend drives kinematically ([`crate::sim::kinematic_joints`]).
    pub fn kinematic_joints(&self) -> &[String] {
        &self.kinematic_joints
    }

    /// The robot model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// Height of the root link above the ground at reset \[m\] (0 for a fixed base).
    pub fn spawn_height(&self) -> f64 {
        self.spawn_height
    }

    /// The lower-body controller kind.
    pub fn lower_body(&self) -> LowerBodyKind {
        self.lower_body
    }

    /// Physics and control rates.
    pub fn rates(&self) -> ControlRates {
        self.rates
    }

    /// The group of each DoF, in canonical order.
    pub fn group_of_dof(&self) -> &[JointGroup] {
        &self.group_of_dof
    }

    /// The DoFs of a group, in canonical order (empty if the robot has none).
    pub fn group(&self, group: JointGroup) -> Vec<usize> {
        (0..self.group_of_dof.len())
            .filter(|&i| self.group_of_dof[i] == group)
            .collect()
    }

    /// The default pose, one value per DoF.
    pub fn default_pose(&self) -> &[f64] {
        &self.default_pose
    }

    /// The full configuration `q` (nq) at the default pose; a floating base stands upright at
    /// the spawn height.
    pub fn default_configuration(&self) -> Vec<f64> {
        let mut q = self.model.neutral_configuration().as_slice().to_vec();
        let offset = self.model.q_offset();
        q[offset..].copy_from_slice(&self.default_pose);
        if self.model.is_floating() {
            q[2] = self.spawn_height;
        }
        q
    }

    /// PD gains and torque limits, one per DoF.
    pub fn pd_gains(&self) -> &[PdGains] {
        &self.pd
    }

    /// The keypoints, in manifest order.
    pub fn keypoints(&self) -> &[Keypoint] {
        &self.keypoints
    }

    /// Links expected to touch the ground.
    pub fn contact_links(&self) -> &[usize] {
        &self.contact_links
    }

    /// The body retargeting map, if the robot has a body to retarget.
    pub fn body_retarget(&self) -> Option<&BodyRetargetMap> {
        self.body_retarget.as_ref()
    }

    /// The hand retargeting configurations.
    pub fn hand_retarget(&self) -> &[HandRetargetConfig] {
        &self.hand_retarget
    }

    /// The manifest's `[policy.<entry>]` table read as a `T`, `None` when the manifest has no such
    /// table. A table that is not a `T` is a [`ManifestError::Toml`] naming the manifest, the
    /// table and what is wrong.
    pub fn policy_entry<T: serde::de::DeserializeOwned>(
        &self,
        entry: PolicyEntry,
    ) -> Result<Option<T>, ManifestError> {
        self.policy
            .get(entry)
            .map(|table| {
                table
                    .clone()
                    .try_into()
                    .map_err(|e: toml::de::Error| ManifestError::Toml {
                        path: self.manifest_path.clone(),
                        message: format!("{entry}: {}", e.message().trim_end()),
                    })
            })
            .transpose()
    }

    /// The summary `signbot embodiment check` prints.
    pub fn summary(&self) -> EmbodimentSummary {
        EmbodimentSummary::of(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example() -> EmbodimentSpec {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/embodiment");
        EmbodimentSpec::from_manifest_file(dir.join("example_manifest.toml")).unwrap()
    }

    #[test]
    fn example_manifest_resolves_against_its_urdf() {
        let spec = example();
        assert_eq!(spec.name(), "example_humanoid");
        assert_eq!(spec.model().dof(), 55);
        assert_eq!(spec.lower_body(), LowerBodyKind::Legged);
        assert_eq!(spec.rates().decimation(), 4);
        assert_eq!(spec.keypoints().len(), 14);
        assert_eq!(spec.group(JointGroup::Legs).len(), 10);
        assert_eq!(spec.group(JointGroup::LeftHand).len(), 15);
        assert_eq!(spec.hand_retarget().len(), 2);
        let knee = spec.model().dof_id("left_knee").unwrap();
        assert_eq!(spec.default_pose()[knee], 0.8);
        assert_eq!(spec.pd_gains()[knee].kp, 300.0);
        // Unset torque limits fall back to the URDF effort.
        let effort = spec.model().joints()[spec.model().dof_joints()[knee]]
            .limits
            .effort;
        assert_eq!(spec.pd_gains()[knee].torque_limit, effort);
        let hip = spec.model().dof_id("left_hip_roll").unwrap();
        assert_eq!(spec.pd_gains()[hip].torque_limit, 100.0);
        let elbow = spec.model().dof_id("left_elbow").unwrap();
        assert_eq!(spec.pd_gains()[elbow].kp, 30.0);
    }

    #[test]
    fn policy_tables_are_read_as_their_crates_types_and_errors_name_the_table() {
        #[derive(Debug, PartialEq, Deserialize)]
        struct Actions {
            dofs: Vec<String>,
            scale: f64,
        }
        let spec = example();
        let actions: Actions = spec.policy_entry(PolicyEntry::Actions).unwrap().unwrap();
        assert_eq!(actions.dofs.len(), 11);
        assert_eq!(actions.scale, 0.25);
        let none: Option<Actions> = spec.policy_entry(PolicyEntry::Randomization).unwrap();
        assert!(none.is_none());
        #[derive(Debug, Deserialize)]
        #[allow(dead_code)]
        struct Strict {
            scale: String,
        }
        let err = spec
            .policy_entry::<Strict>(PolicyEntry::Actions)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("example_manifest.toml") && err.contains("[policy.actions]"),
            "{err}"
        );
    }

    #[test]
    fn a_misspelt_policy_table_is_refused() {
        let text = EXAMPLE_MANIFEST.replace("[policy.actions]", "[policy.action]");
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/embodiment");
        let urdf =
            std::fs::read_to_string(dir.join("../../tests/fixtures/urdf/humanoid55_floating.urdf"))
                .unwrap();
        let err = EmbodimentSpec::from_sources(&text, dir.join("example_manifest.toml"), &urdf)
            .unwrap_err()
            .to_string();
        assert!(err.contains("action"), "{err}");
    }

    #[test]
    fn default_configuration_stands_at_the_spawn_height() {
        let spec = example();
        let q = spec.default_configuration();
        assert_eq!(q.len(), spec.model().nq());
        assert_eq!(q[2], 1.0);
        assert_eq!(q[6], 1.0, "identity quaternion, xyzw");
    }
}
