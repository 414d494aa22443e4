//! Errors of loading an embodiment manifest.

use std::fmt;
use std::path::PathBuf;

use crate::model::ModelError;

/// Why a manifest could not become an [`EmbodimentSpec`](super::EmbodimentSpec).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ManifestError {
    /// The manifest or its URDF could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The manifest or its URDF was refused before it was read: not a regular file (a device
    /// such as `/dev/zero`, a FIFO, a folder) or over the size limit.
    #[error("cannot read {source}")]
    Refused {
        /// Why, naming the file and the limit.
        source: crate::limits::InputError,
    },
    /// The manifest is not valid TOML or does not have the manifest's shape.
    #[error("manifest {path}: {message}")]
    Toml {
        /// The manifest.
        path: PathBuf,
        /// The parser's message, with line and column.
        message: String,
    },
    /// The robot's URDF is invalid.
    #[error("manifest {manifest}: URDF {urdf}: {source}")]
    Urdf {
        /// The manifest.
        manifest: PathBuf,
        /// The URDF it names.
        urdf: PathBuf,
        /// What is wrong with the URDF.
        source: ModelError,
    },
    /// The manifest parses but does not fit its robot.
    #[error("manifest {path} has {} problem{}:\n{}", problems.len(), if problems.len() == 1 { "" } else { "s" }, ProblemList(problems))]
    Invalid {
        /// The manifest.
        path: PathBuf,
        /// Every problem found, in manifest order.
        problems: Vec<ManifestProblem>,
    },
}

struct ProblemList<'a>(&'a [ManifestProblem]);

impl fmt::Display for ProblemList<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, p) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "  - {p}")?;
        }
        Ok(())
    }
}

/// One way a manifest does not fit its robot. `section` names the manifest table or key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ManifestProblem {
    /// A joint name (not a pattern) that is not a DoF of the model.
    #[error("[{section}]: '{name}' is not a moving joint of the URDF{hint}")]
    UnknownJoint {
        /// Manifest section.
        section: String,
        /// The name.
        name: String,
        /// Extra advice (e.g. that the joint is a mimic joint).
        hint: String,
    },
    /// A glob pattern that matches no DoF (most often a typo).
    #[error("[{section}]: pattern '{pattern}' matches no moving joint")]
    PatternMatchesNothing {
        /// Manifest section.
        section: String,
        /// The pattern.
        pattern: String,
    },
    /// A glob pattern that does not parse.
    #[error("[{section}]: '{pattern}' is not a valid glob pattern: {message}")]
    InvalidPattern {
        /// Manifest section.
        section: String,
        /// The pattern.
        pattern: String,
        /// The parser's message.
        message: String,
    },
    /// A DoF claimed by two groups.
    #[error("[groups]: joint '{joint}' is in both '{first}' and '{second}'")]
    DofInTwoGroups {
        /// The joint.
        joint: String,
        /// The first group.
        first: String,
        /// The second group.
        second: String,
    },
    /// A DoF in no group.
    #[error("[groups]: joint '{joint}' is in no group; add it to one")]
    DofInNoGroup {
        /// The joint.
        joint: String,
    },
    /// Two default-pose patterns give one joint different values.
    #[error("[default_pose]: joint '{joint}' matches '{first}' and '{second}' with different values; name it exactly to settle it")]
    AmbiguousDefault {
        /// The joint.
        joint: String,
        /// The first pattern.
        first: String,
        /// The second pattern.
        second: String,
    },
    /// A default (or T-pose) angle outside the joint's limits.
    #[error("[{section}]: joint '{joint}' = {value} is outside its limits [{lower}, {upper}]")]
    OutsideLimits {
        /// Manifest section.
        section: String,
        /// The joint.
        joint: String,
        /// The value.
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// A DoF that no `[[pd]]` entry covers.
    #[error("[[pd]]: joint '{joint}' has no gains; add a [[pd]] entry that matches it")]
    MissingGains {
        /// The joint.
        joint: String,
    },
    /// A gain or limit that must be positive (kp, torque limit) or non-negative (kd).
    #[error("[[pd]] entry {entry} (joints {joints}): {field} = {value}; {expected}")]
    BadGain {
        /// 1-based entry number.
        entry: usize,
        /// The entry's joint names and patterns.
        joints: String,
        /// kp, kd or torque_limit.
        field: &'static str,
        /// The value.
        value: f64,
        /// What is expected.
        expected: &'static str,
    },
    /// A link or frame name that the URDF does not have.
    #[error("[{section}]: '{name}' is not a link of the URDF")]
    UnknownLink {
        /// Manifest section.
        section: String,
        /// The name.
        name: String,
    },
    /// An SMPL-X joint name that SMPL-X does not have.
    #[error("[retarget.body]: '{name}' is not an SMPL-X joint (names as in smplx: left_shoulder, spine3, ...)")]
    UnknownSmplxJoint {
        /// The name.
        name: String,
    },
    /// Any other value out of its range or inconsistent with another.
    #[error("{field}: {detail}")]
    InvalidValue {
        /// The key.
        field: String,
        /// What is wrong and what is expected.
        detail: String,
    },
}
