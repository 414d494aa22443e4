//! The MuJoCo backend as a plugin library (`libsignbot_backend_mujoco_plugin.so`), loaded by
//! `signbot --plugin` or found beside the `signbot` executable.

#![warn(missing_docs)]

signbot_plugin::export_backend!(
    "mujoco",
    env!("CARGO_PKG_VERSION"),
    signbot_backend_mujoco::MujocoBackend::default
);
