//! Learned lower bodies: a [`Policy`] (observation vector in, action vector out — the export
//! format of the Isaac Lab / rsl_rl / OmniH2O world) driven through the observation builder, as
//! SignBot's PPO lower body runs: actions for the legs and torso ([`ActionConfig`], an
//! embodiment's from its manifest), target q* = 0.25·a + q0.

use std::fmt;

use super::observation::{ObservationBuilder, ObservationLayout};
use super::{ControlError, ControlInput, JointTargets, LowerBodyController};
use signbot_core::embodiment::{EmbodimentSpec, JointGroup, PolicyEntry};

/// A policy: one observation vector in, one action vector out.
pub trait Policy: Send + fmt::Debug {
    /// Observation size it takes.
    fn observation_size(&self) -> usize;

    /// Action size it gives.
    fn action_size(&self) -> usize;

    /// Computes the action (the mean, at inference) for an observation.
    fn act(&mut self, observation: &[f32], action: &mut [f32]) -> Result<(), ControlError>;

    /// Starts an episode (clears recurrent state, if any).
    fn reset(&mut self) {}
}

/// The trivial policy: always the same action (zeros: stand at the default pose).
#[derive(Debug, Clone, PartialEq)]
pub struct ConstantPolicy {
    /// Observation size it accepts.
    pub observation_size: usize,
    /// The action it gives.
    pub action: Vec<f32>,
}

impl Policy for ConstantPolicy {
    fn observation_size(&self) -> usize {
        self.observation_size
    }

    fn action_size(&self) -> usize {
        self.action.len()
    }

    fn act(&mut self, observation: &[f32], action: &mut [f32]) -> Result<(), ControlError> {
        check_sizes(self, observation, action)?;
        action.copy_from_slice(&self.action);
        Ok(())
    }
}

/// Checks an observation and an action buffer against a policy's sizes (both named on error).
pub fn check_sizes(
    policy: &dyn Policy,
    observation: &[f32],
    action: &[f32],
) -> Result<(), ControlError> {
    if observation.len() != policy.observation_size() || action.len() != policy.action_size() {
        return Err(ControlError::InvalidConfig {
            what: "policy input/output".into(),
            detail: format!(
                "observation {} values and action {} values given; the policy takes {} and gives {}",
                observation.len(),
                action.len(),
                policy.observation_size(),
                policy.action_size()
            ),
        });
    }
    Ok(())
}

/// How actions become joint targets.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActionConfig {
    /// The DoFs the actions drive, in action order (joint names).
    pub dofs: Vec<String>,
    /// q* = scale·a + q0 (SignBot 0.25).
    pub scale: f64,
    /// Actions are clipped to ±this before use (SignBot: clip_actions 10 / scale 0.25 = 40).
    pub clip: f64,
    /// Tighter clips of single actions (SignBot: the ankles to ±0.5), by DoF name.
    pub per_dof_clip: Vec<(String, f64)>,
}

impl ActionConfig {
    /// The embodiment's actions: its manifest's `[policy.actions]` table, else
    /// [`generic`](Self::generic). A table that is not an action config is an error naming the
    /// manifest and the table.
    pub fn for_embodiment(spec: &EmbodimentSpec) -> Result<Self, ControlError> {
        match spec
            .policy_entry(PolicyEntry::Actions)
            .map_err(|e| ControlError::from_manifest("policy actions", e))?
        {
            Some(actions) => Ok(actions),
            None => Ok(Self::generic(spec)),
        }
    }

    /// One action per leg and torso DoF in DoF order, SignBot's scale 0.25 and clip 40, no
    /// tighter clips.
    pub fn generic(spec: &EmbodimentSpec) -> Self {
        let mut dofs: Vec<usize> = spec.group(JointGroup::Legs);
        dofs.extend(spec.group(JointGroup::Torso));
        dofs.sort_unstable();
        let names: Vec<&str> = spec.model().dof_names().collect();
        Self {
            dofs: dofs.iter().map(|&d| names[d].to_owned()).collect(),
            scale: 0.25,
            clip: 40.0,
            per_dof_clip: Vec::new(),
        }
    }

    /// Resolves the names: (DoF index, clip) per action.
    pub fn resolve(&self, spec: &EmbodimentSpec) -> Result<Vec<(usize, f64)>, ControlError> {
        let model = spec.model();
        let invalid = |detail: String| ControlError::InvalidConfig {
            what: "policy actions".into(),
            detail,
        };
        if !(self.scale.is_finite() && self.scale > 0.0 && self.clip > 0.0) {
            return Err(invalid(format!(
                "scale {} / clip {}",
                self.scale, self.clip
            )));
        }
        let mut out: Vec<(usize, f64)> = self
            .dofs
            .iter()
            .map(|n| {
                model
                    .dof_id(n)
                    .map(|d| (d, self.clip))
                    .ok_or_else(|| invalid(format!("the robot has no DoF '{n}'")))
            })
            .collect::<Result<_, _>>()?;
        for (name, clip) in &self.per_dof_clip {
            let d = model
                .dof_id(name)
                .ok_or_else(|| invalid(format!("the robot has no DoF '{name}'")))?;
            let slot = out
                .iter_mut()
                .find(|(x, _)| *x == d)
                .ok_or_else(|| invalid(format!("'{name}' has a clip but is not an action")))?;
            slot.1 = slot.1.min(*clip);
        }
        Ok(out)
    }
}

/// A lower body driven by a policy: builds the observation, runs the policy, clips the action
/// and writes q* = scale·a + q0 for its DoFs. The raw action is what the next observation
/// reports as "last action" (SignBot's quirk 1).
#[derive(Debug)]
pub struct PolicyLowerBody {
    name: String,
    policy: Box<dyn Policy>,
    base: Option<Box<dyn LowerBodyController>>,
    builder: ObservationBuilder,
    actions: Vec<(usize, f64)>,
    dofs: Vec<usize>,
    scale: f64,
    pose: Vec<f64>,
    raw: Vec<f64>,
    buffer: Vec<f32>,
    rng: rand::rngs::SmallRng,
}

impl PolicyLowerBody {
    /// Wraps a policy; its sizes must match the layout's observation and the action config.
    pub fn new(
        name: &str,
        policy: Box<dyn Policy>,
        spec: &EmbodimentSpec,
        layout: &ObservationLayout,
        actions: &ActionConfig,
    ) -> Result<Self, ControlError> {
        let builder = ObservationBuilder::new(layout, spec)?;
        let resolved = actions.resolve(spec)?;
        let obs = builder.layout().size();
        if policy.observation_size() != obs || policy.action_size() != resolved.len() {
            return Err(ControlError::InvalidConfig {
                what: format!("policy '{name}'"),
                detail: format!(
                    "it takes {} observations and gives {} actions; the layout '{}' has {obs} observations and the action config {} actions",
                    policy.observation_size(),
                    policy.action_size(),
                    layout.name,
                    resolved.len()
                ),
            });
        }
        if builder.layout().actions() != resolved.len() {
            return Err(ControlError::InvalidConfig {
                what: format!("policy '{name}'"),
                detail: format!(
                    "the layout reports {} last actions, the action config has {}",
                    builder.layout().actions(),
                    resolved.len()
                ),
            });
        }
        let mut dofs: Vec<usize> = resolved.iter().map(|a| a.0).collect();
        dofs.sort_unstable();
        use rand::SeedableRng;
        Ok(Self {
            name: name.to_owned(),
            policy,
            base: None,
            builder,
            dofs,
            scale: actions.scale,
            pose: spec.default_pose().to_vec(),
            raw: vec![0.0; resolved.len()],
            buffer: vec![0.0; resolved.len()],
            actions: resolved,
            rng: rand::rngs::SmallRng::seed_from_u64(0),
        })
    }

    /// Makes the policy residual: `base` writes its targets first and the actions are added to
    /// them (q* = base + scale·a) instead of to the default pose. A model-based base (e.g.
    /// [`AnkleBalance`](super::AnkleBalance)) lets a policy trained on a small budget start from
    /// a robot that already stands.
    pub fn with_base(mut self, base: Box<dyn LowerBodyController>) -> Self {
        self.base = Some(base);
        self
    }

    /// The observation builder (e.g. to turn noise on).
    pub fn builder_mut(&mut self) -> &mut ObservationBuilder {
        &mut self.builder
    }

    /// The last raw action.
    pub fn last_action(&self) -> &[f64] {
        &self.raw
    }
}

impl LowerBodyController for PolicyLowerBody {
    fn name(&self) -> &str {
        &self.name
    }

    fn dofs(&self) -> &[usize] {
        &self.dofs
    }

    fn reset(&mut self, input: &ControlInput<'_>) -> Result<(), ControlError> {
        self.builder.reset();
        self.policy.reset();
        self.raw.fill(0.0);
        match &mut self.base {
            Some(b) => b.reset(input),
            None => Ok(()),
        }
    }

    fn update(
        &mut self,
        input: &ControlInput<'_>,
        out: &mut JointTargets,
    ) -> Result<(), ControlError> {
        let obs = self.builder.build(input, &self.raw, &mut self.rng)?;
        self.policy.act(obs, &mut self.buffer)?;
        if let Some(i) = self.buffer.iter().position(|a| !a.is_finite()) {
            return Err(ControlError::NonFinite {
                what: format!("action of policy '{}'", self.name),
                detail: format!("action {i} is {}", self.buffer[i]),
            });
        }
        for (k, a) in self.buffer.iter().enumerate() {
            self.raw[k] = *a as f64;
        }
        apply_actions(
            &mut self.base,
            input,
            &self.actions,
            self.scale,
            &self.pose,
            &self.raw,
            out,
        )
    }
}

/// q* = (base target or q0) + scale·clip(a) on the action DoFs; the feed-forward is the base's
/// (or 0).
fn apply_actions(
    base: &mut Option<Box<dyn LowerBodyController>>,
    input: &ControlInput<'_>,
    actions: &[(usize, f64)],
    scale: f64,
    pose: &[f64],
    raw: &[f64],
    out: &mut JointTargets,
) -> Result<(), ControlError> {
    match base {
        // The base's feed-forward torques stay (a balance's ankle torques).
        Some(b) => b.update(input, out)?,
        None => {
            for &(d, _) in actions {
                out.q[d] = pose[d];
                out.feedforward[d] = 0.0;
            }
        }
    }
    for (&(d, clip), a) in actions.iter().zip(raw) {
        out.q[d] += scale * a.clamp(-clip, clip);
    }
    Ok(())
}

/// Shared access to the action an [`ExternalActionLowerBody`] applies next.
#[derive(Debug, Clone, Default)]
pub struct ActionHandle(std::sync::Arc<std::sync::Mutex<Vec<f64>>>);

impl ActionHandle {
    /// Sets the raw action (one value per action DoF) for the next tick.
    pub fn set(&self, action: &[f64]) {
        let mut a = self.0.lock().unwrap_or_else(|p| p.into_inner());
        a.clear();
        a.extend_from_slice(action);
    }
}

/// A lower body whose raw action is set from outside before each tick (a trainer's sampled
/// action, a teleoperator), applied exactly as [`PolicyLowerBody`] applies a policy's.
#[derive(Debug)]
pub struct ExternalActionLowerBody {
    actions: Vec<(usize, f64)>,
    dofs: Vec<usize>,
    scale: f64,
    pose: Vec<f64>,
    handle: ActionHandle,
    base: Option<Box<dyn LowerBodyController>>,
    raw: Vec<f64>,
}

impl ExternalActionLowerBody {
    /// The lower body and the handle to set its actions with (zeros until set).
    pub fn new(
        spec: &EmbodimentSpec,
        actions: &ActionConfig,
        base: Option<Box<dyn LowerBodyController>>,
    ) -> Result<(Self, ActionHandle), ControlError> {
        let resolved = actions.resolve(spec)?;
        let handle = ActionHandle::default();
        handle.set(&vec![0.0; resolved.len()]);
        let mut dofs: Vec<usize> = resolved.iter().map(|a| a.0).collect();
        dofs.sort_unstable();
        Ok((
            Self {
                raw: vec![0.0; resolved.len()],
                actions: resolved,
                dofs,
                scale: actions.scale,
                pose: spec.default_pose().to_vec(),
                handle: handle.clone(),
                base,
            },
            handle,
        ))
    }
}

impl LowerBodyController for ExternalActionLowerBody {
    fn name(&self) -> &str {
        "external_action"
    }

    fn dofs(&self) -> &[usize] {
        &self.dofs
    }

    fn reset(&mut self, input: &ControlInput<'_>) -> Result<(), ControlError> {
        match &mut self.base {
            Some(b) => b.reset(input),
            None => Ok(()),
        }
    }

    fn update(
        &mut self,
        input: &ControlInput<'_>,
        out: &mut JointTargets,
    ) -> Result<(), ControlError> {
        {
            let a = self.handle.0.lock().unwrap_or_else(|p| p.into_inner());
            if a.len() != self.raw.len() || a.iter().any(|x| !x.is_finite()) {
                return Err(ControlError::InvalidConfig {
                    what: "external action".into(),
                    detail: format!(
                        "{} values ({:?}); expected {} finite values",
                        a.len(),
                        &a[..a.len().min(4)],
                        self.raw.len()
                    ),
                });
            }
            self.raw.copy_from_slice(&a);
        }
        apply_actions(
            &mut self.base,
            input,
            &self.actions,
            self.scale,
            &self.pose,
            &self.raw,
            out,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ReferenceSample;
    use signbot_core::sim::RobotState;

    fn h1() -> EmbodimentSpec {
        signbot_testing::repository_embodiment("h1", "h1.toml")
    }

    /// SignBot's H1 actions, from the H1 manifest.
    fn signbot_h1() -> ActionConfig {
        ActionConfig::for_embodiment(&h1()).unwrap()
    }

    fn signbot_h1_layout() -> ObservationLayout {
        ObservationLayout::for_embodiment(&h1()).unwrap()
    }

    #[test]
    fn the_h1_manifest_and_the_shipped_policy_hold_the_actions_the_sdk_coded() {
        // `ActionConfig::signbot_h1()` before the actions became data.
        let dofs = [
            "left_hip_yaw_joint",
            "left_hip_roll_joint",
            "left_hip_pitch_joint",
            "left_knee_joint",
            "left_ankle_joint",
            "right_hip_yaw_joint",
            "right_hip_roll_joint",
            "right_hip_pitch_joint",
            "right_knee_joint",
            "right_ankle_joint",
            "torso_joint",
        ];
        let as_coded = ActionConfig {
            dofs: dofs.iter().map(|s| s.to_string()).collect(),
            scale: 0.25,
            clip: 40.0,
            per_dof_clip: vec![
                ("left_ankle_joint".into(), 0.5),
                ("right_ankle_joint".into(), 0.5),
            ],
        };
        assert_eq!(signbot_h1(), as_coded);
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../policies/h1/lower_body.json"
        );
        let file: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let shipped: ActionConfig = serde_json::from_value(file["action"].clone()).unwrap();
        assert_eq!(shipped, as_coded);
        // The generic actions of H1 are the same DoFs, without the ankle clips.
        let generic = ActionConfig::generic(&h1());
        assert_eq!(generic.dofs, as_coded.dofs);
        assert!(generic.per_dof_clip.is_empty());
    }

    #[test]
    fn actions_become_scaled_clipped_targets_the_same_from_a_policy_and_from_outside() {
        let spec = h1();
        let model = spec.model();
        let layout = signbot_h1_layout();
        let policy = ConstantPolicy {
            observation_size: 2211,
            action: vec![1.0; 11],
        };
        let mut lower =
            PolicyLowerBody::new("const", Box::new(policy), &spec, &layout, &signbot_h1()).unwrap();
        let (mut external, handle) =
            ExternalActionLowerBody::new(&spec, &signbot_h1(), None).unwrap();
        handle.set(&[1.0; 11]);
        let mut state = RobotState::zeros(model.nq(), model.nv(), model.dof(), 2);
        state.q = spec.default_configuration();
        let sample = ReferenceSample::zeros(model.dof(), spec.keypoints().len());
        let input = ControlInput {
            time: 0.0,
            period: 0.02,
            state: &state,
            reference: &sample,
            preview: &sample,
        };
        let mut a = JointTargets::new(spec.default_pose());
        let mut b = a.clone();
        lower.reset(&input).unwrap();
        lower.update(&input, &mut a).unwrap();
        external.update(&input, &mut b).unwrap();
        assert_eq!(a, b);
        let q0 = spec.default_pose();
        assert!((a.q[0] - (q0[0] + 0.25)).abs() < 1e-12, "hip: 0.25 · 1");
        assert!(
            (a.q[4] - (q0[4] + 0.125)).abs() < 1e-12,
            "ankle: 0.25 · clip(1, 0.5)"
        );
        assert_eq!(a.q[11], q0[11], "arms are not the policy's");
        assert_eq!(lower.last_action(), &[1.0; 11]);
    }

    #[test]
    fn a_policy_of_the_wrong_size_is_refused_naming_both_sizes() {
        let spec = h1();
        let policy = ConstantPolicy {
            observation_size: 138,
            action: vec![0.0; 19],
        };
        let err = PolicyLowerBody::new(
            "omnih2o",
            Box::new(policy),
            &spec,
            &signbot_h1_layout(),
            &signbot_h1(),
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("138") && err.contains("2211") && err.contains("19") && err.contains("11"),
            "{err}"
        );
    }
}
