//! The linker_hand embodiment as a plugin library, loaded by `signbot --plugin` or found in the
//! workspace's build directory.

#![warn(missing_docs)]

signbot_plugin::export_embodiments!(
    "linker_hand",
    env!("CARGO_PKG_VERSION"),
    [
        (
            "linker_hand",
            "embodiments/linker_hand/linker_hand.toml",
            signbot_embodiment_linker_hand::RIGHT_MANIFEST,
            signbot_embodiment_linker_hand::RIGHT_URDF
        ),
        (
            "linker_hand_left",
            "embodiments/linker_hand/linker_hand_left.toml",
            signbot_embodiment_linker_hand::LEFT_MANIFEST,
            signbot_embodiment_linker_hand::LEFT_URDF
        ),
        (
            "linker_hand_l20",
            "embodiments/linker_hand/linker_hand_l20.toml",
            signbot_embodiment_linker_hand::L20_MANIFEST,
            signbot_embodiment_linker_hand::L20_URDF
        ),
    ]
);
