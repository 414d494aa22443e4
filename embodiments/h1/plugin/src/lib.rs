//! The h1 embodiment as a plugin library, loaded by `signbot --plugin` or found in the
//! workspace's build directory.

#![warn(missing_docs)]

signbot_plugin::export_embodiments!(
    "h1",
    env!("CARGO_PKG_VERSION"),
    [(
        "h1",
        "embodiments/h1/h1.toml",
        signbot_embodiment_h1::MANIFEST,
        signbot_embodiment_h1::URDF
    )]
);
