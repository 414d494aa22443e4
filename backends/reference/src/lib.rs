//! The reference physics backend as a plugin: [`signbot_core::sim::reference::ReferenceBackend`]
//! (the model's ABA integrated in free space, no contacts) exported through the plugin ABI.
//!
//! Built as a `cdylib` (`libsignbot_backend_reference.so`) it is loaded by `signbot --plugin`;
//! as an `rlib` the same backend links statically. The conformance suite and the plugin ABI's
//! benchmark use it as the reference.

#![warn(missing_docs)]

pub use signbot_core::sim::reference::ReferenceBackend;

signbot_plugin::export_backend!(
    "reference",
    env!("CARGO_PKG_VERSION"),
    ReferenceBackend::default
);
