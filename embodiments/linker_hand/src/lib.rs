//! The Linker hand embodiments of signbot: the L20_8 (15 active DoF, as SignBot uses it) left and
//! right, and the full L20 with its mimic joints, each on a fixed base. Authored URDFs and their
//! manifests are embedded in the crate. See this crate's README for the sources and assumptions.

#![warn(missing_docs)]

use signbot_core::embodiment::{EmbodimentSpec, ManifestError};

/// Right L20_8 URDF.
pub const RIGHT_URDF: &str = include_str!("../linker_hand_right.urdf");
/// Left L20_8 URDF.
pub const LEFT_URDF: &str = include_str!("../linker_hand_left.urdf");
/// Right L20 (with mimic joints) URDF.
pub const L20_URDF: &str = include_str!("../linker_hand_l20_right.urdf");

/// Right L20_8 manifest.
pub const RIGHT_MANIFEST: &str = include_str!("../linker_hand.toml");
/// Left L20_8 manifest.
pub const LEFT_MANIFEST: &str = include_str!("../linker_hand_left.toml");
/// L20 manifest.
pub const L20_MANIFEST: &str = include_str!("../linker_hand_l20.toml");

/// The right L20_8 hand (`linker_hand`).
pub fn right() -> Result<EmbodimentSpec, ManifestError> {
    EmbodimentSpec::from_sources(
        RIGHT_MANIFEST,
        "embodiments/linker_hand/linker_hand.toml",
        RIGHT_URDF,
    )
}

/// The left L20_8 hand (`linker_hand_left`).
pub fn left() -> Result<EmbodimentSpec, ManifestError> {
    EmbodimentSpec::from_sources(
        LEFT_MANIFEST,
        "embodiments/linker_hand/linker_hand_left.toml",
        LEFT_URDF,
    )
}

/// The full right L20 with mimic joints (`linker_hand_l20`).
pub fn l20() -> Result<EmbodimentSpec, ManifestError> {
    EmbodimentSpec::from_sources(
        L20_MANIFEST,
        "embodiments/linker_hand/linker_hand_l20.toml",
        L20_URDF,
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn embedded_manifests_resolve() {
        for (load, dof) in [(super::right as fn() -> _, 15), (super::left, 15)] {
            let spec = load().unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(spec.model().dof(), dof);
        }
        super::l20().unwrap_or_else(|e| panic!("{e}"));
    }
}
