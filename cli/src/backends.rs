//! Physics backends the `signbot` command can use: linked statically by name, or loaded from a
//! plugin library by path or by the name it registers.

use std::path::{Path, PathBuf};

use signbot::plugin::{Plugin, PluginKind};
use signbot::sim::reference::ReferenceBackend;
use signbot::sim::PhysicsBackend;

/// The names of the statically linked backends.
pub(crate) const STATIC: &[&str] = &["rapier", "mujoco", "reference"];

/// A backend by name (static first, then plugins) or by the path of a plugin library.
pub(crate) fn resolve(
    target: &str,
    plugins: &[PathBuf],
) -> Result<Box<dyn PhysicsBackend>, String> {
    let path = Path::new(target);
    if path.exists() || target.ends_with(std::env::consts::DLL_EXTENSION) {
        let plugin = Plugin::load(path).map_err(|e| e.to_string())?;
        return plugin
            .backend()
            .map(|b| Box::new(b) as Box<dyn PhysicsBackend>)
            .map_err(|e| e.to_string());
    }
    match target {
        "rapier" => return Ok(Box::new(signbot_backend_rapier::RapierBackend)),
        "reference" => return Ok(Box::new(ReferenceBackend)),
        // Without the `mujoco` feature this backend explains how to get MuJoCo when used.
        "mujoco" => return Ok(Box::new(signbot_backend_mujoco::MujocoBackend)),
        _ => {}
    }
    let found = crate::plugins_cmd::discover_warning(plugins);
    let plugin = found
        .find(PluginKind::Backend, target)
        .map_err(|e| format!("{e}; built-in backends: {}", STATIC.join(", ")))?;
    plugin
        .backend()
        .map(|b| Box::new(b) as Box<dyn PhysicsBackend>)
        .map_err(|e| e.to_string())
}
