//! The trivial lower-body controllers: the paper's baselines.

use super::{ControlError, ControlInput, JointTargets, LowerBodyController};
use signbot_core::embodiment::{EmbodimentSpec, JointGroup};

/// PD stand: holds the legs (and wheels) at the default pose, no feedback beyond PD. The paper's
/// "SignBot without lower-body policy" baseline.
#[derive(Debug, Clone)]
pub struct PdStand {
    dofs: Vec<usize>,
    pose: Vec<f64>,
}

impl PdStand {
    /// Holds the embodiment's legs and wheels at its default pose.
    pub fn new(embodiment: &EmbodimentSpec) -> Self {
        let mut dofs = embodiment.group(JointGroup::Legs);
        dofs.extend(embodiment.group(JointGroup::Wheels));
        dofs.sort_unstable();
        Self {
            dofs,
            pose: embodiment.default_pose().to_vec(),
        }
    }
}

impl LowerBodyController for PdStand {
    fn name(&self) -> &str {
        "pd_stand"
    }

    fn dofs(&self) -> &[usize] {
        &self.dofs
    }

    fn reset(&mut self, _input: &ControlInput<'_>) -> Result<(), ControlError> {
        Ok(())
    }

    fn update(
        &mut self,
        _input: &ControlInput<'_>,
        out: &mut JointTargets,
    ) -> Result<(), ControlError> {
        for &j in &self.dofs {
            out.q[j] = self.pose[j];
            out.feedforward[j] = 0.0;
        }
        Ok(())
    }
}

/// Whole-body tracking: the legs follow the reference joint positions by PD like every other
/// joint, with no balance policy. The paper's "whole-body tracking" baseline.
#[derive(Debug, Clone)]
pub struct WholeBodyPd {
    dofs: Vec<usize>,
}

impl WholeBodyPd {
    /// Tracks the embodiment's leg joints from the reference.
    pub fn new(embodiment: &EmbodimentSpec) -> Self {
        Self {
            dofs: embodiment.group(JointGroup::Legs),
        }
    }
}

impl LowerBodyController for WholeBodyPd {
    fn name(&self) -> &str {
        "whole_body_pd"
    }

    fn dofs(&self) -> &[usize] {
        &self.dofs
    }

    fn reset(&mut self, _input: &ControlInput<'_>) -> Result<(), ControlError> {
        Ok(())
    }

    fn update(
        &mut self,
        input: &ControlInput<'_>,
        out: &mut JointTargets,
    ) -> Result<(), ControlError> {
        for &j in &self.dofs {
            out.q[j] = input.reference.q[j];
            out.feedforward[j] = 0.0;
        }
        Ok(())
    }
}
