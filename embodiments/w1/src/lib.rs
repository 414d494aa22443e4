//! The W1 embodiment of signbot: an authored URDF and its manifest, embedded in the crate so
//! the embodiment loads wherever the binary runs. See this crate's README for the sources of
//! every figure and the assumptions made.

#![warn(missing_docs)]

use signbot_core::embodiment::{EmbodimentSpec, ManifestEmbodiment, ManifestError};

/// The embodiment's name.
pub const NAME: &str = "w1";

/// The URDF.
pub const URDF: &str = include_str!("../w1.urdf");

/// The manifest.
pub const MANIFEST: &str = include_str!("../w1.toml");

/// The resolved description.
pub fn spec() -> Result<EmbodimentSpec, ManifestError> {
    EmbodimentSpec::from_sources(MANIFEST, "embodiments/w1/w1.toml", URDF)
}

/// The embodiment.
pub fn embodiment() -> Result<ManifestEmbodiment, ManifestError> {
    spec().map(ManifestEmbodiment::new)
}

#[cfg(test)]
mod tests {
    #[test]
    fn embedded_manifest_resolves() {
        let spec = super::spec().unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(spec.name(), super::NAME);
    }
}
