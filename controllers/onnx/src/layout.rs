//! The layout file of an ONNX actor trained elsewhere (Isaac Lab, rsl_rl, ...): which
//! observation it reads and which joints its actions drive, in one TOML file beside the model.
//!
//! ```toml
//! [observation]          # an ObservationLayout: sections, proprio and demo terms (joint names)
//! name = "my_policy"
//! ...
//! [actions]              # an ActionConfig: the action joints, scale, clips
//! dofs = ["left_hip_yaw_joint", ...]
//! scale = 0.25
//! ...
//! ```
//!
//! [`PolicyLayout::for_embodiment`] gives an embodiment's own (SignBot's for H1) to start from;
//! [`PolicyLayout::to_toml`] writes it.

use std::path::Path;

use serde::{Deserialize, Serialize};
use signbot::control::observation::ObservationLayout;
use signbot::control::policy::{ActionConfig, PolicyLowerBody};
use signbot::control::ControlError;
use signbot::embodiment::EmbodimentSpec;

use crate::{OnnxPolicy, OnnxPolicyError};

/// An ONNX actor's observation layout and action config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyLayout {
    /// What the actor reads, in order.
    pub observation: ObservationLayout,
    /// The joints its actions drive, in order, and how actions become targets.
    pub actions: ActionConfig,
}

impl PolicyLayout {
    /// The embodiment's layout and actions (its manifest's `[policy]` tables, else the generic
    /// ones).
    ///
    /// # Errors
    /// The manifest's tables that are not a layout or an action config.
    pub fn for_embodiment(spec: &EmbodimentSpec) -> Result<Self, ControlError> {
        Ok(Self {
            observation: ObservationLayout::for_embodiment(spec)?,
            actions: ActionConfig::for_embodiment(spec)?,
        })
    }

    /// Reads a layout file (TOML).
    ///
    /// # Errors
    /// [`OnnxPolicyError::Layout`] naming the file: unreadable, not TOML, or not a layout
    /// (an unknown or missing key, with TOML's line and column).
    pub fn read(path: impl AsRef<Path>) -> Result<Self, OnnxPolicyError> {
        let path = path.as_ref();
        let err = |message: String| OnnxPolicyError::Layout {
            file: path.display().to_string(),
            message,
        };
        let meta = std::fs::metadata(path).map_err(|e| err(e.to_string()))?;
        if !meta.is_file() {
            return Err(err("not a regular file".into()));
        }
        if meta.len() > MAX_LAYOUT_BYTES {
            return Err(err(format!(
                "{} bytes; a layout file is at most {MAX_LAYOUT_BYTES}",
                meta.len()
            )));
        }
        let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
        toml::from_str(&text).map_err(|e| err(e.to_string()))
    }

    /// The layout as TOML.
    ///
    /// # Errors
    /// [`OnnxPolicyError::Layout`] if a value has no TOML form (a non-finite number).
    pub fn to_toml(&self) -> Result<String, OnnxPolicyError> {
        toml::to_string(self).map_err(|e| OnnxPolicyError::Layout {
            file: "<layout>".into(),
            message: e.to_string(),
        })
    }

    /// Loads the ONNX actor at `actor` for this layout on `spec` and puts it behind a
    /// [`PolicyLowerBody`] named `onnx` (actions straight to targets, no base controller).
    ///
    /// # Errors
    /// The model's load errors (sizes checked against the layout, naming it), and the layout's
    /// or action config's that do not fit the embodiment (unknown joint names).
    pub fn lower_body(
        &self,
        actor: impl AsRef<Path>,
        spec: &EmbodimentSpec,
    ) -> Result<PolicyLowerBody, ControlError> {
        let policy = OnnxPolicy::load_for(actor, spec, &self.observation, &self.actions)?;
        PolicyLowerBody::new(
            "onnx",
            Box::new(policy),
            spec,
            &self.observation,
            &self.actions,
        )
    }
}

/// Largest layout file read \[bytes\] (a layout is a few kilobytes).
pub const MAX_LAYOUT_BYTES: u64 = 1 << 20;
