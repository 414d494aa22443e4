//! The w1 embodiment as a plugin library, loaded by `signbot --plugin` or found in the
//! workspace's build directory.

#![warn(missing_docs)]

signbot_plugin::export_embodiments!(
    "w1",
    env!("CARGO_PKG_VERSION"),
    [(
        "w1",
        "embodiments/w1/w1.toml",
        signbot_embodiment_w1::MANIFEST,
        signbot_embodiment_w1::URDF
    )]
);
