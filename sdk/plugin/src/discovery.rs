//! Finding plugins: explicit paths (`--plugin`), the `SIGNBOT_PLUGIN_PATH` search path, and the
//! plugins built beside the running executable (a workspace's `target/<profile>/`).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use super::{Plugin, PluginError, PluginKind};

/// The environment variable listing plugin directories or files (`:`-separated, `;` on Windows).
pub const PLUGIN_PATH_ENV: &str = "SIGNBOT_PLUGIN_PATH";

/// The result of a search: the plugins found, and what could not be loaded.
#[derive(Debug, Default)]
pub struct Discovery {
    /// Loaded plugins, unique by name (the first found wins).
    pub plugins: Vec<Plugin>,
    /// Libraries that are not usable plugins (skipped), and name clashes (the later one
    /// skipped); each names its file.
    pub problems: Vec<PluginError>,
    /// The places searched, in order.
    pub searched: Vec<PathBuf>,
}

impl Discovery {
    /// The plugin of `kind` named `name`.
    pub fn find(&self, kind: PluginKind, name: &str) -> Result<&Plugin, PluginError> {
        self.plugins
            .iter()
            .find(|p| p.info().kind == kind && p.info().name == name)
            .ok_or_else(|| PluginError::NotFound {
                name: name.to_owned(),
                kind: kind.name(),
                searched: self
                    .searched
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }
}

fn is_library(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()) == Some(std::env::consts::DLL_EXTENSION)
}

/// Libraries in a directory (sorted) or the file itself.
fn libraries_in(place: &Path) -> Vec<PathBuf> {
    if place.is_file() {
        return vec![place.to_owned()];
    }
    let Ok(entries) = std::fs::read_dir(place) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && is_library(p))
        .collect();
    files.sort();
    files
}

/// Directories of the running executable where a workspace build puts its plugins.
pub fn workspace_plugin_dirs() -> Vec<PathBuf> {
    let Ok(exe) = std::env::current_exe() else {
        return Vec::new();
    };
    let Some(dir) = exe.parent() else {
        return Vec::new();
    };
    let mut dirs = vec![dir.to_owned()];
    // Test and bench binaries live in target/<profile>/deps.
    if dir.file_name().and_then(|n| n.to_str()) == Some("deps") {
        if let Some(parent) = dir.parent() {
            dirs.push(parent.to_owned());
        }
    }
    dirs
}

/// The places `SIGNBOT_PLUGIN_PATH` names.
pub fn env_plugin_paths() -> Vec<PathBuf> {
    std::env::var_os(PLUGIN_PATH_ENV)
        .map(|v| {
            std::env::split_paths(&v)
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        })
        .unwrap_or_default()
}

/// Loads every plugin from `explicit` (files that must be plugins), then the search path, then
/// the workspace's own build directory. Never fails as a whole: in the search places, libraries
/// that are not signbot plugins (no entry symbol) are skipped silently; every other library that
/// cannot be loaded (truncated, foreign, not a library, a bad descriptor, a second plugin of one
/// name) is skipped and reported in `problems`, each error naming its file, for the caller to
/// warn about.
pub fn discover(explicit: &[PathBuf]) -> Discovery {
    let mut found = Discovery::default();
    let mut by_name: HashMap<String, PathBuf> = HashMap::new();
    let mut seen_files: Vec<PathBuf> = Vec::new();
    let mut add = |found: &mut Discovery, path: &Path, must_be_plugin: bool| {
        let canonical = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned());
        if seen_files.contains(&canonical) {
            return;
        }
        seen_files.push(canonical);
        match Plugin::load(path) {
            Ok(plugin) => {
                let name = plugin.info().name.clone();
                if let Some(first) = by_name.get(&name) {
                    found.problems.push(PluginError::DuplicateName {
                        name,
                        first: first.clone(),
                        second: plugin.info().path.clone(),
                    });
                } else {
                    by_name.insert(name, plugin.info().path.clone());
                    found.plugins.push(plugin);
                }
            }
            Err(PluginError::MissingEntry { .. }) if !must_be_plugin => {}
            Err(e) => found.problems.push(e),
        }
    };
    for path in explicit {
        found.searched.push(path.clone());
        add(&mut found, path, true);
    }
    for place in env_plugin_paths()
        .into_iter()
        .chain(workspace_plugin_dirs())
    {
        for lib in libraries_in(&place) {
            add(&mut found, &lib, false);
        }
        found.searched.push(place);
    }
    found
}
