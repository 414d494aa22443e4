//! The paper's decoupled controller: upper-body tracker + lower-body controller.

use super::{ControlError, ControlInput, JointTargets, LowerBodyController, UpperTracker};

/// Runs an [`UpperTracker`] and a [`LowerBodyController`] each tick and merges their targets:
/// DoFs neither writes stay at the default pose; where both write, the lower body wins.
#[derive(Debug)]
pub struct DecoupledController {
    upper: Box<dyn UpperTracker>,
    lower: Box<dyn LowerBodyController>,
    default_pose: Vec<f64>,
    targets: JointTargets,
}

impl DecoupledController {
    /// SignBot's pairing for an embodiment: the [`super::ReferenceTracker`] with its default
    /// limits on the upper body, `lower` beneath it, the embodiment's default pose elsewhere.
    pub fn with_reference_tracker(
        spec: &signbot_core::embodiment::EmbodimentSpec,
        lower: Box<dyn LowerBodyController>,
    ) -> Result<Self, ControlError> {
        let upper = super::ReferenceTracker::new(spec, &super::TrackerConfig::default())?;
        Self::new(Box::new(upper), lower, spec.default_pose())
    }

    /// Combines the two halves; `default_pose` (one per DoF) fills DoFs neither writes.
    pub fn new(
        upper: Box<dyn UpperTracker>,
        lower: Box<dyn LowerBodyController>,
        default_pose: &[f64],
    ) -> Result<Self, ControlError> {
        let dof = default_pose.len();
        for (who, dofs) in [
            ("upper tracker", upper.dofs()),
            ("lower body", lower.dofs()),
        ] {
            if let Some(&j) = dofs.iter().find(|&&j| j >= dof) {
                return Err(ControlError::InvalidConfig {
                    what: who.into(),
                    detail: format!("it drives DoF {j}, the robot has {dof}"),
                });
            }
        }
        Ok(Self {
            upper,
            lower,
            default_pose: default_pose.to_vec(),
            targets: JointTargets::new(default_pose),
        })
    }

    /// The upper-body tracker.
    pub fn upper(&self) -> &dyn UpperTracker {
        self.upper.as_ref()
    }

    /// The lower-body controller.
    pub fn lower(&self) -> &dyn LowerBodyController {
        self.lower.as_ref()
    }

    /// Starts an episode.
    pub fn reset(&mut self, input: &ControlInput<'_>) -> Result<(), ControlError> {
        self.targets = JointTargets::new(&self.default_pose);
        self.upper.reset(input)?;
        self.lower.reset(input)
    }

    /// One control tick: the merged targets. A non-finite target is an error, never a command.
    pub fn tick(&mut self, input: &ControlInput<'_>) -> Result<&JointTargets, ControlError> {
        self.upper.update(input, &mut self.targets)?;
        self.lower.update(input, &mut self.targets)?;
        if let Some(j) = (0..self.targets.dof())
            .find(|&j| !(self.targets.q[j].is_finite() && self.targets.feedforward[j].is_finite()))
        {
            return Err(ControlError::NonFinite {
                what: "joint targets".into(),
                detail: format!(
                    "DoF {j}: target {}, feed-forward {} (from {})",
                    self.targets.q[j],
                    self.targets.feedforward[j],
                    if self.lower.dofs().contains(&j) {
                        self.lower.name().to_owned()
                    } else {
                        "the upper tracker".to_owned()
                    }
                ),
            });
        }
        Ok(&self.targets)
    }

    /// The reason the lower body fell back to a safe command in the last tick, if it did.
    pub fn fallback(&self) -> Option<&str> {
        self.lower.fallback()
    }
}
