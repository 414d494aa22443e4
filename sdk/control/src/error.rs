//! Control errors.

/// What can go wrong in a controller or an episode.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// The reference does not fit the embodiment or the episode.
    #[error("reference: {detail}")]
    Reference {
        /// What is wrong.
        detail: String,
    },
    /// A configuration value is out of range.
    #[error("invalid {what}: {detail}")]
    InvalidConfig {
        /// Which setting.
        what: String,
        /// Why.
        detail: String,
    },
    /// An input (state, reference sample, observation) holds NaN or infinity.
    #[error("non-finite {what}: {detail}")]
    NonFinite {
        /// Which input.
        what: String,
        /// Where.
        detail: String,
    },
    /// A controller could not produce a command.
    #[error("controller '{controller}': {detail}")]
    Controller {
        /// The controller's name.
        controller: String,
        /// Why.
        detail: String,
    },
    /// The simulation failed.
    #[error(transparent)]
    Sim(#[from] signbot_core::sim::SimError),
}

impl ControlError {
    /// `what` could not be read from an embodiment manifest's `[policy]` table; the detail is
    /// the manifest error, which names the file and the table.
    pub fn from_manifest(what: &str, error: signbot_core::embodiment::ManifestError) -> Self {
        Self::InvalidConfig {
            what: what.into(),
            detail: error.to_string(),
        }
    }
}
