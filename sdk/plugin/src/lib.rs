//! Plugins: physics backends, embodiments and the cerebral stack as shared libraries.
//!
//! A plugin is a `cdylib` that exports one C symbol, `signbot_plugin_entry`, returning a
//! descriptor (magic number, ABI major/minor, sizes, kind, name, versions) and a table of
//! `extern "C"` functions ([`abi`]). Only plain data crosses: f64 arrays with lengths, fixed
//! arrays, UTF-8 strings with lengths, and JSON for the slow path (world specs, configurations).
//! The C header `sdk/plugin/include/signbot_plugin.h` is generated from [`abi`], so a plugin can be
//! written in C or C++ too.
//!
//! **Writing a plugin in Rust**: implement the ordinary trait and export it with one macro —
//! [`export_backend!`](crate::export_backend), [`export_embodiments!`](crate::export_embodiments)
//! or [`export_cerebral!`](crate::export_cerebral) — in a crate with
//! `crate-type = ["cdylib", "rlib"]` (the `rlib` keeps it linkable statically too).
//!
//! **Using one**: [`Plugin::load`] first checks the file itself without loading it (a regular
//! file and, on Linux, a complete ELF shared object for this machine: a truncated copy would
//! otherwise crash the process with SIGBUS inside the dynamic loader), then the descriptor before
//! calling anything else, and wraps the tables back into the traits ([`Plugin::backend`] is a
//! [`PhysicsBackend`](signbot_core::sim::PhysicsBackend), its worlds are
//! [`World`](signbot_core::sim::World)s). Every call into a Rust plugin is guarded by
//! `catch_unwind`, so a panicking plugin is an error in the host, not an abort. The library stays
//! loaded while anything made by it lives. [`discover`] searches `--plugin` paths,
//! `SIGNBOT_PLUGIN_PATH` and the workspace's own build directory; a library there that cannot be
//! loaded is skipped and reported in [`Discovery::problems`], never fatal to the search.

#![warn(missing_docs)]

pub mod abi;
mod discovery;
mod error;
#[doc(hidden)]
pub mod guest;
mod host;

pub use discovery::{
    discover, env_plugin_paths, workspace_plugin_dirs, Discovery, PLUGIN_PATH_ENV,
};
pub use error::PluginError;
pub use host::{DynBackend, DynWorld, Plugin, PluginInfo, PluginKind};
