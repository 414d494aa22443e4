//! Policy observations: a layout described by data (so an externally trained policy's can be
//! matched) and a builder that assembles it each control tick.
//!
//! An embodiment's layout is its manifest's `[policy.observation]` table
//! ([`ObservationLayout::for_embodiment`]); `embodiments/h1/h1.toml` holds SignBot's for H1, 2211
//! values = `[4 previous proprioception frames | proprioception | reference "demo" | zero slots]`.
//! A robot without one gets [`ObservationLayout::generic`], the same structure from its groups
//! and keypoints.

use nalgebra::Vector3;
use rand::Rng;
use serde::{Deserialize, Serialize};

use super::{ControlError, ControlInput};
use signbot_core::embodiment::{EmbodimentSpec, JointGroup, PolicyEntry};
use signbot_core::kinematics;
use signbot_core::model::{ModelData, RobotModel};
use signbot_core::rotation::{quat_from_xyzw, roll_pitch_yaw};

/// One block of the proprioception frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "term", rename_all = "snake_case")]
pub enum ProprioTerm {
    /// Base angular velocity in the base frame × scale (3).
    AngularVelocity {
        /// Multiplier.
        scale: f64,
        /// Uniform noise half-width (after scaling).
        noise: f64,
    },
    /// Base linear velocity in the base frame × scale (3); privileged on a real robot.
    LinearVelocity {
        /// Multiplier.
        scale: f64,
        /// Uniform noise half-width (after scaling).
        noise: f64,
    },
    /// Base roll and pitch \[rad\] (2).
    RollPitch {
        /// Uniform noise half-width.
        noise: f64,
    },
    /// sin and cos of the yaw error ψ − ψ̂ to the current reference root (2).
    YawErrorSinCos,
    /// q − q0 for every DoF × scale (dof).
    JointPositions {
        /// Multiplier.
        scale: f64,
        /// Uniform noise half-width (after scaling).
        noise: f64,
    },
    /// q̇ for every DoF × scale (dof).
    JointVelocities {
        /// Multiplier.
        scale: f64,
        /// Uniform noise half-width (after scaling).
        noise: f64,
    },
    /// The policy's last raw (unclipped) action (actions).
    LastAction,
    /// A constant block (SignBot's foot-contact placeholder: −0.5 × 2).
    Constant {
        /// The value.
        value: f64,
        /// How many.
        count: usize,
    },
    /// Gravity direction in the base frame (3).
    ProjectedGravity {
        /// Uniform noise half-width.
        noise: f64,
    },
}

/// One block of the reference ("demo") features, taken from the preview sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "term", rename_all = "snake_case")]
pub enum DemoTerm {
    /// Reference positions of the named DoFs, in the given order.
    JointPositions {
        /// DoF (joint) names.
        dofs: Vec<String>,
    },
    /// Reference root linear velocity in the reference root frame (3).
    RootLinearVelocity,
    /// Reference root angular velocity in the reference root frame (3).
    RootAngularVelocity,
    /// Reference root roll and pitch (2).
    RootRollPitch,
    /// Reference root height, world z (1).
    RootHeight,
    /// Positions of the named links relative to the root in the root frame, from the reference
    /// joint positions on the robot model (3 per link).
    KeyBodies {
        /// Link names.
        links: Vec<String>,
    },
}

/// Where a block of the observation vector comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "section", rename_all = "snake_case")]
pub enum Section {
    /// The `frames` previous proprioception frames, oldest first.
    History {
        /// Number of frames.
        frames: usize,
    },
    /// The current proprioception frame.
    Proprio,
    /// The reference features.
    Demo,
    /// `count` zeros (slots a policy was trained with but that are always zero).
    Zeros {
        /// How many.
        count: usize,
        /// What the slot is called in the source layout.
        label: String,
    },
}

/// An observation layout: sections, the proprioception and demo blocks, clipping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObservationLayout {
    /// Name (for reports).
    pub name: String,
    /// The observation vector, section by section.
    pub sections: Vec<Section>,
    /// The proprioception frame.
    pub proprio: Vec<ProprioTerm>,
    /// The reference features.
    pub demo: Vec<DemoTerm>,
    /// Number of policy actions (the size of [`ProprioTerm::LastAction`]).
    pub actions: usize,
    /// Every value is clipped to ±this.
    pub clip: f64,
}

impl ObservationLayout {
    /// The embodiment's layout: its manifest's `[policy.observation]` table, else
    /// [`generic`](Self::generic). A table that is not a layout is an error naming the manifest
    /// and the table.
    pub fn for_embodiment(spec: &EmbodimentSpec) -> Result<Self, ControlError> {
        match spec
            .policy_entry(PolicyEntry::Observation)
            .map_err(|e| ControlError::from_manifest("observation layout", e))?
        {
            Some(layout) => Ok(layout),
            None => Ok(Self::generic(spec)),
        }
    }

    /// The same structure for any embodiment: tracked DoFs = legs, torso and arms; key bodies =
    /// the embodiment's keypoint links; then hands and wrists; one action per leg and torso DoF.
    pub fn generic(spec: &EmbodimentSpec) -> Self {
        let model = spec.model();
        let dof_names: Vec<&str> = model.dof_names().collect();
        let of = |groups: &[JointGroup]| {
            let mut dofs: Vec<usize> = groups.iter().flat_map(|&g| spec.group(g)).collect();
            dofs.sort_unstable();
            dofs.iter()
                .map(|&d| dof_names[d].to_owned())
                .collect::<Vec<_>>()
        };
        let mut tracked = of(&[
            JointGroup::Legs,
            JointGroup::Torso,
            JointGroup::LeftArm,
            JointGroup::RightArm,
        ]);
        if tracked.is_empty() {
            // A hand (or wrist) on its own: its fingers are what it tracks, and what its DoF
            // error must measure (an empty set would report a perfect 0).
            tracked = of(&[
                JointGroup::LeftWrist,
                JointGroup::RightWrist,
                JointGroup::LeftHand,
                JointGroup::RightHand,
                JointGroup::Head,
            ]);
        }
        let mut links: Vec<String> = spec
            .keypoints()
            .iter()
            .map(|k| model.links()[k.link].name.clone())
            .collect();
        links.dedup();
        let demo = vec![
            DemoTerm::JointPositions { dofs: tracked },
            DemoTerm::RootLinearVelocity,
            DemoTerm::RootAngularVelocity,
            DemoTerm::RootRollPitch,
            DemoTerm::RootHeight,
            DemoTerm::KeyBodies { links },
            DemoTerm::JointPositions {
                dofs: of(&[JointGroup::LeftHand, JointGroup::RightHand]),
            },
            DemoTerm::JointPositions {
                dofs: of(&[JointGroup::LeftWrist, JointGroup::RightWrist]),
            },
        ];
        let mut layout = Self {
            name: format!("generic_{}", spec.name()),
            sections: Vec::new(),
            proprio: signbot_proprioception(),
            demo,
            actions: spec.group(JointGroup::Legs).len() + spec.group(JointGroup::Torso).len(),
            clip: 100.0,
        };
        let proprio = layout.proprio_size(model.dof());
        layout.sections = vec![
            Section::History { frames: 4 },
            Section::Proprio,
            Section::Demo,
            Section::Zeros {
                count: 3,
                label: "privileged explicit (0·v_b)".into(),
            },
            Section::Zeros {
                count: 10 * proprio,
                label: "10-frame history (zeroed)".into(),
            },
        ];
        layout
    }

    fn proprio_size(&self, dof: usize) -> usize {
        self.proprio
            .iter()
            .map(|t| match t {
                ProprioTerm::AngularVelocity { .. }
                | ProprioTerm::LinearVelocity { .. }
                | ProprioTerm::ProjectedGravity { .. } => 3,
                ProprioTerm::RollPitch { .. } | ProprioTerm::YawErrorSinCos => 2,
                ProprioTerm::JointPositions { .. } | ProprioTerm::JointVelocities { .. } => dof,
                ProprioTerm::LastAction => self.actions,
                ProprioTerm::Constant { count, .. } => *count,
            })
            .sum()
    }

    /// Resolves names against a model; the errors name what is missing.
    pub fn resolve(&self, model: &RobotModel) -> Result<ResolvedLayout, ControlError> {
        let invalid = |detail: String| ControlError::InvalidConfig {
            what: format!("observation layout '{}'", self.name),
            detail,
        };
        if self.clip.is_nan() || self.clip <= 0.0 {
            return Err(invalid(format!("clip is {}; expected > 0", self.clip)));
        }
        let mut demo = Vec::with_capacity(self.demo.len());
        for term in &self.demo {
            demo.push(match term {
                DemoTerm::JointPositions { dofs } => ResolvedDemo::Joints(
                    dofs.iter()
                        .map(|n| {
                            model
                                .dof_id(n)
                                .ok_or_else(|| invalid(format!("the robot has no DoF '{n}'")))
                        })
                        .collect::<Result<_, _>>()?,
                ),
                DemoTerm::KeyBodies { links } => ResolvedDemo::KeyBodies(
                    links
                        .iter()
                        .map(|n| {
                            model
                                .link_id(n)
                                .ok_or_else(|| invalid(format!("the robot has no link '{n}'")))
                        })
                        .collect::<Result<_, _>>()?,
                ),
                DemoTerm::RootLinearVelocity => ResolvedDemo::RootLinearVelocity,
                DemoTerm::RootAngularVelocity => ResolvedDemo::RootAngularVelocity,
                DemoTerm::RootRollPitch => ResolvedDemo::RootRollPitch,
                DemoTerm::RootHeight => ResolvedDemo::RootHeight,
            });
        }
        let proprio = self.proprio_size(model.dof());
        let demo_size = demo
            .iter()
            .map(|d| match d {
                ResolvedDemo::Joints(j) => j.len(),
                ResolvedDemo::KeyBodies(l) => 3 * l.len(),
                ResolvedDemo::RootLinearVelocity | ResolvedDemo::RootAngularVelocity => 3,
                ResolvedDemo::RootRollPitch => 2,
                ResolvedDemo::RootHeight => 1,
            })
            .sum();
        let mut history = 0;
        let mut size = 0;
        for s in &self.sections {
            size += match s {
                Section::History { frames } => {
                    history = history.max(*frames);
                    frames * proprio
                }
                Section::Proprio => proprio,
                Section::Demo => demo_size,
                Section::Zeros { count, .. } => *count,
            };
        }
        Ok(ResolvedLayout {
            layout: self.clone(),
            demo,
            proprio,
            demo_size,
            history,
            size,
        })
    }
}

/// SignBot's proprioception frame, which names no joint: ω_b·0.25, roll and pitch, sin and cos
/// of the yaw error, q − q0, q̇·0.05, the last action, the −0.5 × 2 foot-contact placeholder and
/// g_b, with SignBot's training noise.
fn signbot_proprioception() -> Vec<ProprioTerm> {
    vec![
        ProprioTerm::AngularVelocity {
            scale: 0.25,
            noise: 0.15,
        },
        ProprioTerm::RollPitch { noise: 0.1 },
        ProprioTerm::YawErrorSinCos,
        ProprioTerm::JointPositions {
            scale: 1.0,
            noise: 0.005,
        },
        ProprioTerm::JointVelocities {
            scale: 0.05,
            noise: 0.075,
        },
        ProprioTerm::LastAction,
        ProprioTerm::Constant {
            value: -0.5,
            count: 2,
        },
        ProprioTerm::ProjectedGravity { noise: 0.025 },
    ]
}

#[derive(Debug, Clone, PartialEq)]
enum ResolvedDemo {
    Joints(Vec<usize>),
    KeyBodies(Vec<usize>),
    RootLinearVelocity,
    RootAngularVelocity,
    RootRollPitch,
    RootHeight,
}

/// A layout checked against a robot model: indices instead of names, and its sizes.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedLayout {
    layout: ObservationLayout,
    demo: Vec<ResolvedDemo>,
    proprio: usize,
    demo_size: usize,
    history: usize,
    size: usize,
}

impl ResolvedLayout {
    /// The layout it came from.
    pub fn layout(&self) -> &ObservationLayout {
        &self.layout
    }

    /// Size of the whole observation vector.
    pub fn size(&self) -> usize {
        self.size
    }

    /// Size of one proprioception frame.
    pub fn proprio_size(&self) -> usize {
        self.proprio
    }

    /// Size of the demo block.
    pub fn demo_size(&self) -> usize {
        self.demo_size
    }

    /// Number of actions.
    pub fn actions(&self) -> usize {
        self.layout.actions
    }

    /// The DoFs of the first demo joint block (the tracked subset the rewards and metrics use).
    pub fn tracked_dofs(&self) -> &[usize] {
        self.demo
            .iter()
            .find_map(|d| match d {
                ResolvedDemo::Joints(j) => Some(j.as_slice()),
                _ => None,
            })
            .unwrap_or(&[])
    }

    /// The key-body links of the demo block.
    pub fn key_body_links(&self) -> &[usize] {
        self.demo
            .iter()
            .find_map(|d| match d {
                ResolvedDemo::KeyBodies(l) => Some(l.as_slice()),
                _ => None,
            })
            .unwrap_or(&[])
    }
}

/// Assembles observations tick by tick, keeping the proprioception history.
#[derive(Debug)]
pub struct ObservationBuilder {
    layout: ResolvedLayout,
    model: RobotModel,
    data: ModelData,
    default_pose: Vec<f64>,
    /// Previous proprioception frames, oldest first (`history` × proprio).
    history: Vec<f32>,
    frames_seen: usize,
    frame: Vec<f32>,
    demo: Vec<f32>,
    observation: Vec<f32>,
    fk_q: Vec<f64>,
    noise: bool,
}

impl ObservationBuilder {
    /// A builder for `layout` on `spec`'s robot. Observation noise starts off (evaluation).
    pub fn new(layout: &ObservationLayout, spec: &EmbodimentSpec) -> Result<Self, ControlError> {
        let model = spec.model().clone();
        let layout = layout.resolve(&model)?;
        let data = model.data();
        let fk_q = model.neutral_configuration().as_slice().to_vec();
        Ok(Self {
            history: vec![0.0; layout.history * layout.proprio],
            frame: vec![0.0; layout.proprio],
            demo: vec![0.0; layout.demo_size],
            observation: vec![0.0; layout.size],
            frames_seen: 0,
            default_pose: spec.default_pose().to_vec(),
            layout,
            model,
            data,
            fk_q,
            noise: false,
        })
    }

    /// The resolved layout.
    pub fn layout(&self) -> &ResolvedLayout {
        &self.layout
    }

    /// Turns the observation noise of the layout on (training) or off (evaluation).
    pub fn set_noise(&mut self, on: bool) {
        self.noise = on;
    }

    /// Forgets the history (episode start): the first observation repeats its own frame.
    pub fn reset(&mut self) {
        self.history.fill(0.0);
        self.frames_seen = 0;
    }

    /// The current proprioception frame (after the last [`build`](Self::build)).
    pub fn proprio(&self) -> &[f32] {
        &self.frame
    }

    /// Builds the observation for this tick from the state, the references and the last raw
    /// action, then pushes the frame into the history. Non-finite inputs are an error naming
    /// the block.
    pub fn build(
        &mut self,
        input: &ControlInput<'_>,
        last_action: &[f64],
        rng: &mut impl Rng,
    ) -> Result<&[f32], ControlError> {
        if last_action.len() != self.layout.layout.actions {
            return Err(ControlError::InvalidConfig {
                what: "last action".into(),
                detail: format!(
                    "{} values for a layout of {} actions",
                    last_action.len(),
                    self.layout.layout.actions
                ),
            });
        }
        self.proprio_frame(input, last_action, rng);
        self.demo_block(input)?;
        if let Some(i) = self.frame.iter().position(|x| !x.is_finite()) {
            return Err(ControlError::NonFinite {
                what: "proprioception".into(),
                detail: format!("value {i} of the frame is {}", self.frame[i]),
            });
        }
        if let Some(i) = self.demo.iter().position(|x| !x.is_finite()) {
            return Err(ControlError::NonFinite {
                what: "reference features".into(),
                detail: format!("value {i} of the demo block is {}", self.demo[i]),
            });
        }
        let p = self.layout.proprio;
        if self.frames_seen == 0 {
            // SignBot fills the history with copies of the first frame of an episode.
            for chunk in self.history.chunks_mut(p) {
                chunk.copy_from_slice(&self.frame);
            }
        }
        let clip = self.layout.layout.clip as f32;
        let mut at = 0;
        let h = self.layout.history;
        for s in &self.layout.layout.sections {
            match s {
                Section::History { frames } => {
                    let from = (h - frames) * p;
                    let n = frames * p;
                    self.observation[at..at + n].copy_from_slice(&self.history[from..from + n]);
                    at += n;
                }
                Section::Proprio => {
                    self.observation[at..at + p].copy_from_slice(&self.frame);
                    at += p;
                }
                Section::Demo => {
                    let n = self.demo.len();
                    self.observation[at..at + n].copy_from_slice(&self.demo);
                    at += n;
                }
                Section::Zeros { count, .. } => {
                    self.observation[at..at + count].fill(0.0);
                    at += count;
                }
            }
        }
        for x in &mut self.observation {
            *x = x.clamp(-clip, clip);
        }
        if h > 0 {
            self.history.copy_within(p.., 0);
            let n = self.history.len();
            self.history[n - p..].copy_from_slice(&self.frame);
        }
        self.frames_seen += 1;
        Ok(&self.observation)
    }

    fn proprio_frame(&mut self, input: &ControlInput<'_>, last_action: &[f64], rng: &mut impl Rng) {
        let state = input.state;
        let noise = self.noise;
        let mut out = std::mem::take(&mut self.frame);
        let mut at = 0;
        let mut put = |x: f64, half_width: f64, at: &mut usize| {
            let n = if noise && half_width > 0.0 {
                rng.random_range(-1.0..=1.0) * half_width
            } else {
                0.0
            };
            out[*at] = (x + n) as f32;
            *at += 1;
        };
        let rpy = roll_pitch_yaw(&state.base_orientation_xyzw);
        let yaw_ref = input.reference.root_roll_pitch_yaw()[2];
        for term in &self.layout.layout.proprio {
            match term {
                ProprioTerm::AngularVelocity { scale, noise } => {
                    for w in state.imu.angular_velocity {
                        put(w * scale, *noise, &mut at);
                    }
                }
                ProprioTerm::LinearVelocity { scale, noise } => {
                    for v in state.base_linear_velocity_local().iter() {
                        put(v * scale, *noise, &mut at);
                    }
                }
                ProprioTerm::RollPitch { noise } => {
                    put(rpy[0], *noise, &mut at);
                    put(rpy[1], *noise, &mut at);
                }
                ProprioTerm::YawErrorSinCos => {
                    put((rpy[2] - yaw_ref).sin(), 0.0, &mut at);
                    put((rpy[2] - yaw_ref).cos(), 0.0, &mut at);
                }
                ProprioTerm::JointPositions { scale, noise } => {
                    for (q, q0) in state.joint_positions().iter().zip(&self.default_pose) {
                        put((q - q0) * scale, *noise, &mut at);
                    }
                }
                ProprioTerm::JointVelocities { scale, noise } => {
                    for qd in state.joint_velocities() {
                        put(qd * scale, *noise, &mut at);
                    }
                }
                ProprioTerm::LastAction => {
                    for a in last_action {
                        put(*a, 0.0, &mut at);
                    }
                }
                ProprioTerm::Constant { value, count } => {
                    for _ in 0..*count {
                        put(*value, 0.0, &mut at);
                    }
                }
                ProprioTerm::ProjectedGravity { noise } => {
                    for g in state.imu.projected_gravity {
                        put(g, *noise, &mut at);
                    }
                }
            }
        }
        self.frame = out;
    }

    fn demo_block(&mut self, input: &ControlInput<'_>) -> Result<(), ControlError> {
        let r = input.preview;
        let rot = quat_from_xyzw(&r.root_orientation_xyzw);
        let mut at = 0;
        let mut fk_done = false;
        for term in &self.layout.demo {
            match term {
                ResolvedDemo::Joints(dofs) => {
                    for &j in dofs {
                        self.demo[at] = r.q[j] as f32;
                        at += 1;
                    }
                }
                ResolvedDemo::RootLinearVelocity | ResolvedDemo::RootAngularVelocity => {
                    let v = if matches!(term, ResolvedDemo::RootLinearVelocity) {
                        r.root_linear_velocity
                    } else {
                        r.root_angular_velocity
                    };
                    let local = rot.inverse_transform_vector(&Vector3::from(v));
                    for c in local.iter() {
                        self.demo[at] = *c as f32;
                        at += 1;
                    }
                }
                ResolvedDemo::RootRollPitch => {
                    let rpy = r.root_roll_pitch_yaw();
                    self.demo[at] = rpy[0] as f32;
                    self.demo[at + 1] = rpy[1] as f32;
                    at += 2;
                }
                ResolvedDemo::RootHeight => {
                    self.demo[at] = r.root_position[2] as f32;
                    at += 1;
                }
                ResolvedDemo::KeyBodies(links) => {
                    if !fk_done {
                        // The root at the identity: link poses come out in the root frame.
                        let off = self.model.q_offset();
                        self.fk_q[off..].copy_from_slice(&r.q);
                        kinematics::forward_kinematics(&self.model, &mut self.data, &self.fk_q)
                            .map_err(|e| ControlError::NonFinite {
                                what: "reference joint positions".into(),
                                detail: e.to_string(),
                            })?;
                        fk_done = true;
                    }
                    for &l in links {
                        let p = kinematics::link_pose(&self.model, &self.data, l).translation;
                        for c in p.iter() {
                            self.demo[at] = *c as f32;
                            at += 1;
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ReferenceSample;
    use rand::SeedableRng;
    use signbot_core::sim::RobotState;

    fn h1() -> EmbodimentSpec {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../embodiments/h1/h1.toml");
        EmbodimentSpec::from_manifest_file(path).unwrap()
    }

    /// SignBot's H1 layout, from the H1 manifest.
    fn signbot_h1() -> ObservationLayout {
        ObservationLayout::for_embodiment(&h1()).unwrap()
    }

    /// The H1 layout as the SDK built it in code before it became data
    /// (`ObservationLayout::signbot_h1()`).
    fn signbot_h1_as_coded() -> ObservationLayout {
        let s = |x: &[&str]| x.iter().map(|n| n.to_string()).collect::<Vec<_>>();
        let fingers = |p: &str| {
            [
                "index_joint1",
                "index_joint2",
                "index_joint3",
                "little_joint1",
                "little_joint2",
                "little_joint3",
                "middle_joint1",
                "middle_joint2",
                "middle_joint3",
                "ring_joint1",
                "ring_joint2",
                "ring_joint3",
                "thumb_joint1",
                "thumb_joint3",
                "thumb_joint4",
            ]
            .iter()
            .map(|n| format!("{p}{n}"))
            .collect::<Vec<_>>()
        };
        let mut hands = fingers("L_");
        hands.extend(fingers(""));
        ObservationLayout {
            name: "signbot_h1".into(),
            sections: vec![
                Section::History { frames: 4 },
                Section::Proprio,
                Section::Demo,
                Section::Zeros {
                    count: 3,
                    label: "privileged explicit (0·v_b)".into(),
                },
                Section::Zeros {
                    count: 115,
                    label: "privileged latent (zeroed)".into(),
                },
                Section::Zeros {
                    count: 1330,
                    label: "10-frame history (zeroed)".into(),
                },
            ],
            proprio: vec![
                ProprioTerm::AngularVelocity {
                    scale: 0.25,
                    noise: 0.15,
                },
                ProprioTerm::RollPitch { noise: 0.1 },
                ProprioTerm::YawErrorSinCos,
                ProprioTerm::JointPositions {
                    scale: 1.0,
                    noise: 0.005,
                },
                ProprioTerm::JointVelocities {
                    scale: 0.05,
                    noise: 0.075,
                },
                ProprioTerm::LastAction,
                ProprioTerm::Constant {
                    value: -0.5,
                    count: 2,
                },
                ProprioTerm::ProjectedGravity { noise: 0.025 },
            ],
            demo: vec![
                DemoTerm::JointPositions {
                    dofs: s(&[
                        "left_hip_yaw_joint",
                        "left_hip_roll_joint",
                        "left_hip_pitch_joint",
                        "left_knee_joint",
                        "right_hip_yaw_joint",
                        "right_hip_roll_joint",
                        "right_hip_pitch_joint",
                        "right_knee_joint",
                        "torso_joint",
                        "left_shoulder_pitch_joint",
                        "left_shoulder_roll_joint",
                        "left_shoulder_yaw_joint",
                        "left_elbow_joint",
                        "left_hand_joint",
                        "right_shoulder_pitch_joint",
                        "right_shoulder_roll_joint",
                        "right_shoulder_yaw_joint",
                        "right_elbow_joint",
                        "right_hand_joint",
                    ]),
                },
                DemoTerm::RootLinearVelocity,
                DemoTerm::RootAngularVelocity,
                DemoTerm::RootRollPitch,
                DemoTerm::RootHeight,
                DemoTerm::KeyBodies {
                    links: s(&[
                        "left_hip_yaw_link",
                        "left_knee_link",
                        "left_ankle_link",
                        "right_hip_yaw_link",
                        "right_knee_link",
                        "right_ankle_link",
                        "left_shoulder_pitch_link",
                        "left_elbow_link",
                        "left_hand_link",
                        "right_shoulder_pitch_link",
                        "right_elbow_link",
                        "right_hand_link",
                    ]),
                },
                DemoTerm::JointPositions { dofs: hands },
                DemoTerm::JointPositions {
                    dofs: s(&[
                        "left_wrist_joint0",
                        "left_wrist_joint1",
                        "right_wrist_joint0",
                        "right_wrist_joint1",
                    ]),
                },
            ],
            actions: 11,
            clip: 100.0,
        }
    }

    #[test]
    fn the_h1_manifest_and_the_shipped_policy_hold_the_layout_the_sdk_coded() {
        assert_eq!(signbot_h1(), signbot_h1_as_coded());
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../policies/h1/lower_body.json"
        );
        let file: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let shipped: ObservationLayout = serde_json::from_value(file["layout"].clone()).unwrap();
        assert_eq!(shipped, signbot_h1_as_coded());
    }

    #[test]
    fn a_layout_table_with_an_unknown_term_is_an_error_naming_the_manifest() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../embodiments/h1/h1.toml");
        let text = std::fs::read_to_string(path)
            .unwrap()
            .replace("term = \"root_height\"", "term = \"root_hieght\"");
        let urdf = h1().urdf().to_owned();
        let spec = EmbodimentSpec::from_sources(&text, path, &urdf).unwrap();
        let err = ObservationLayout::for_embodiment(&spec)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("h1.toml")
                && err.contains("[policy.observation]")
                && err.contains("root_hieght"),
            "{err}"
        );
    }

    #[test]
    fn signbot_layout_has_the_papers_sizes() {
        let spec = h1();
        let layout = signbot_h1().resolve(spec.model()).unwrap();
        assert_eq!(layout.proprio_size(), 133);
        assert_eq!(layout.demo_size(), 98);
        assert_eq!(layout.size(), 2211);
        assert_eq!(layout.tracked_dofs().len(), 19);
        assert_eq!(layout.key_body_links().len(), 12);
    }

    #[test]
    fn layout_round_trips_through_json_and_unknown_names_are_refused() {
        let layout = signbot_h1();
        let json = serde_json::to_string(&layout).unwrap();
        let back: ObservationLayout = serde_json::from_str(&json).unwrap();
        assert_eq!(back, layout);
        let mut bad = layout;
        bad.demo[0] = DemoTerm::JointPositions {
            dofs: vec!["no_such_joint".into()],
        };
        let err = bad.resolve(h1().model()).unwrap_err().to_string();
        assert!(err.contains("no_such_joint"), "{err}");
    }

    fn standing_input<'a>(state: &'a RobotState, sample: &'a ReferenceSample) -> ControlInput<'a> {
        ControlInput {
            time: 0.0,
            period: 0.02,
            state,
            reference: sample,
            preview: sample,
        }
    }

    #[test]
    fn standing_at_the_default_pose_gives_zero_offsets_and_upright_gravity() {
        let spec = h1();
        let mut b = ObservationBuilder::new(&signbot_h1(), &spec).unwrap();
        let model = spec.model();
        let mut state = RobotState::zeros(model.nq(), model.nv(), model.dof(), 2);
        state.q = spec.default_configuration();
        let mut sample = ReferenceSample::zeros(model.dof(), spec.keypoints().len());
        sample.q = spec.default_pose().to_vec();
        sample.root_position = [0.0, 0.0, 0.97];
        let mut rng = rand::rngs::SmallRng::seed_from_u64(1);
        let obs = b
            .build(&standing_input(&state, &sample), &[0.0; 11], &mut rng)
            .unwrap()
            .to_vec();
        let p = &obs[532..665];
        assert!(p[0..5].iter().all(|x| *x == 0.0));
        assert_eq!((p[5], p[6]), (0.0, 1.0), "sin/cos of a zero yaw error");
        assert!(p[7..62].iter().all(|x| *x == 0.0));
        assert_eq!(&p[128..133], &[-0.5, -0.5, 0.0, 0.0, -1.0]);
        // History = 4 copies of the first frame.
        for k in 0..4 {
            assert_eq!(&obs[k * 133..(k + 1) * 133], p);
        }
        let demo = &obs[665..763];
        assert!((demo[27] - 0.97).abs() < 1e-6, "root height");
        // The left ankle sits below and the left hand beside the root.
        assert!(
            demo[28 + 2 * 3 + 2] < -0.5,
            "ankle z in the root frame: {}",
            demo[36]
        );
        assert!(obs[763..].iter().all(|x| *x == 0.0));
    }

    #[test]
    fn history_shifts_oldest_first_and_noise_stays_within_its_width() {
        let spec = h1();
        let mut b = ObservationBuilder::new(&signbot_h1(), &spec).unwrap();
        let model = spec.model();
        let mut state = RobotState::zeros(model.nq(), model.nv(), model.dof(), 2);
        state.q = spec.default_configuration();
        let sample = ReferenceSample::zeros(model.dof(), spec.keypoints().len());
        let mut rng = rand::rngs::SmallRng::seed_from_u64(7);
        for k in 0..3 {
            let action = [k as f64; 11];
            let obs = b
                .build(&standing_input(&state, &sample), &action, &mut rng)
                .unwrap();
            // The last action sits at 117..128 of the frame; frame t−1 is the newest history one.
            assert_eq!(obs[532 + 117], k as f32);
            let prev = if k == 0 { 0.0 } else { (k - 1) as f32 };
            assert_eq!(obs[3 * 133 + 117], prev);
        }
        b.set_noise(true);
        b.reset();
        let obs = b
            .build(&standing_input(&state, &sample), &[0.0; 11], &mut rng)
            .unwrap();
        let p = &obs[532..665];
        assert!(p[0..3].iter().all(|x| x.abs() <= 0.15) && p[0..3].iter().any(|x| *x != 0.0));
        assert!(p[7..62].iter().all(|x| x.abs() <= 0.005));
    }

    #[test]
    fn nan_in_the_state_is_an_error_naming_the_block() {
        let spec = h1();
        let mut b = ObservationBuilder::new(&signbot_h1(), &spec).unwrap();
        let model = spec.model();
        let mut state = RobotState::zeros(model.nq(), model.nv(), model.dof(), 2);
        state.v[10] = f64::NAN;
        let sample = ReferenceSample::zeros(model.dof(), spec.keypoints().len());
        let mut rng = rand::rngs::SmallRng::seed_from_u64(7);
        let err = b
            .build(&standing_input(&state, &sample), &[0.0; 11], &mut rng)
            .unwrap_err();
        assert!(err.to_string().contains("proprioception"), "{err}");
    }

    #[test]
    fn generic_layout_resolves_for_w1() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../embodiments/w1/w1.toml");
        let spec = EmbodimentSpec::from_manifest_file(path).unwrap();
        let layout = ObservationLayout::generic(&spec)
            .resolve(spec.model())
            .unwrap();
        assert!(layout.size() > layout.proprio_size());
    }
}
