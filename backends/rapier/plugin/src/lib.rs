//! The rapier backend as a plugin library (`libsignbot_backend_rapier_plugin.so`), loaded by
//! `signbot --plugin` or found beside the `signbot` executable.

#![warn(missing_docs)]

signbot_plugin::export_backend!(
    "rapier",
    env!("CARGO_PKG_VERSION"),
    signbot_backend_rapier::RapierBackend::default
);
