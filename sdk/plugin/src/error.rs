//! Errors of loading plugins.

use std::path::PathBuf;

use signbot_core::embodiment::ManifestError;

/// Why a plugin could not be loaded or used. Every variant names the library.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PluginError {
    /// The file does not exist or cannot be read.
    #[error("plugin {path}: {source}")]
    Io {
        /// The library path.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file is not a loadable shared library.
    #[error("plugin {path} is not a loadable shared library: {message}")]
    NotALibrary {
        /// The path.
        path: PathBuf,
        /// The loader's message.
        message: String,
    },
    /// The library file is shorter than its own headers say (a partial copy, download or
    /// build): loading it would map pages past the end of the file and kill the process with
    /// SIGBUS, so it is refused before the dynamic loader sees it.
    #[error("plugin {path} is not a loadable shared library: truncated: {what} ends at byte {end}, file is {size} bytes")]
    Truncated {
        /// The path.
        path: PathBuf,
        /// The part of the file that reaches past its end (a header table, a segment, a
        /// section).
        what: String,
        /// The byte where that part ends.
        end: u64,
        /// The file's length in bytes.
        size: u64,
    },
    /// The library has no `signbot_plugin_entry` symbol.
    #[error("{path} is not a signbot plugin: it exports no `signbot_plugin_entry` symbol")]
    MissingEntry {
        /// The path.
        path: PathBuf,
    },
    /// The descriptor does not start with the signbot magic number.
    #[error("plugin {path}: bad magic number {found:#018x} (expected {expected:#018x}); not a signbot plugin or a corrupt one")]
    BadMagic {
        /// The path.
        path: PathBuf,
        /// What was found.
        found: u64,
        /// What is expected.
        expected: u64,
    },
    /// Another ABI major version.
    #[error("plugin {path} was built for plugin ABI {plugin_major}.{plugin_minor}, this host speaks {host_major}.{host_minor}; rebuild the plugin against this signbot")]
    AbiMismatch {
        /// The path.
        path: PathBuf,
        /// The plugin's major.
        plugin_major: u32,
        /// The plugin's minor.
        plugin_minor: u32,
        /// The host's major.
        host_major: u32,
        /// The host's minor.
        host_minor: u32,
    },
    /// A descriptor or table that is malformed (too small, null pointers, bad UTF-8, unknown kind).
    #[error("plugin {path}: malformed descriptor: {detail}")]
    BadDescriptor {
        /// The path.
        path: PathBuf,
        /// What is wrong.
        detail: String,
    },
    /// The plugin is of another kind than asked for.
    #[error("plugin '{name}' ({path}) is of kind {found}, not {expected}")]
    WrongKind {
        /// The plugin name.
        name: String,
        /// The path.
        path: PathBuf,
        /// The kind asked for.
        expected: &'static str,
        /// Its kind.
        found: &'static str,
    },
    /// Two plugins with one name.
    #[error("two plugins are named '{name}': {first} and {second}")]
    DuplicateName {
        /// The name.
        name: String,
        /// The first library.
        first: PathBuf,
        /// The second library.
        second: PathBuf,
    },
    /// A plugin call failed (or panicked) outside a backend world.
    #[error("plugin '{plugin}': {message}")]
    Call {
        /// The plugin name.
        plugin: String,
        /// What it reported.
        message: String,
    },
    /// An embodiment plugin's manifest does not resolve.
    #[error("plugin '{plugin}': {source}")]
    Embodiment {
        /// The plugin name.
        plugin: String,
        /// The manifest error.
        source: Box<ManifestError>,
    },
    /// No plugin of that name was found.
    #[error("no {kind} plugin named '{name}' (searched: {searched})")]
    NotFound {
        /// The name.
        name: String,
        /// The kind.
        kind: &'static str,
        /// Where it looked.
        searched: String,
    },
}
