//! `signbot plugins list | inspect`.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use signbot::plugin::{discover, Discovery, Plugin, PluginError, PluginInfo, PluginKind};

/// Finds the plugins (`--plugin`, SIGNBOT_PLUGIN_PATH, beside this executable) and warns on
/// stderr about every library that was skipped (truncated, foreign, a bad descriptor, a second
/// plugin of one name), each once per process however often the plugins are searched. A bad
/// file on the search path is never fatal to the commands that only look for plugins.
pub(crate) fn discover_warning(explicit: &[PathBuf]) -> Discovery {
    static WARNED: Mutex<Option<HashSet<String>>> = Mutex::new(None);
    let found = discover(explicit);
    let mut warned = WARNED.lock().unwrap_or_else(|e| e.into_inner());
    let warned = warned.get_or_insert_with(HashSet::new);
    for problem in &found.problems {
        let line = match problem {
            PluginError::DuplicateName { .. } => format!("{problem}; the first one is used"),
            _ => format!("{problem}; skipped"),
        };
        if warned.insert(line.clone()) {
            eprintln!("warning: {line}");
        }
    }
    found
}

fn info_json(info: &PluginInfo) -> serde_json::Value {
    serde_json::json!({
        "name": info.name,
        "kind": info.kind.name(),
        "version": info.version,
        "abi": format!("{}.{}", info.abi_major, info.abi_minor),
        "sdk_version": info.sdk_version,
        "path": info.path.display().to_string(),
    })
}

/// The `plugins` subcommands.
#[derive(Debug, clap::Subcommand)]
pub(crate) enum PluginsCommand {
    /// List the plugins given with --plugin, on SIGNBOT_PLUGIN_PATH and beside this executable.
    #[command(
        after_help = "Examples:\n  signbot plugins list\n  SIGNBOT_PLUGIN_PATH=plugins/ signbot plugins list --json"
    )]
    List(ListArgs),
    /// Load one plugin library, check it, and describe it.
    #[command(
        after_help = "Examples:\n  signbot plugins inspect target/release/libsignbot_backend_rapier_plugin.so --json"
    )]
    Inspect(InspectArgs),
}

/// What `plugins list` was asked to do.
#[derive(Debug, clap::Args)]
pub(crate) struct ListArgs {
    /// Print JSON on stdout instead of a table.
    #[arg(long)]
    pub(crate) json: bool,
}

/// What `plugins inspect` was asked to do.
#[derive(Debug, clap::Args)]
pub(crate) struct InspectArgs {
    /// The shared library (.so, .dylib, .dll).
    pub(crate) path: PathBuf,
    /// Print JSON on stdout instead of text.
    #[arg(long)]
    pub(crate) json: bool,
}

pub(crate) fn run(command: &PluginsCommand, plugins: &[PathBuf]) -> Result<(), String> {
    match command {
        PluginsCommand::List(args) => list(plugins, args.json),
        PluginsCommand::Inspect(args) => inspect(&args.path, args.json),
    }
}

fn pretty(value: &serde_json::Value) -> String {
    serde_json::to_string_pretty(value).expect("a JSON value always serializes")
}

fn list(explicit: &[PathBuf], json: bool) -> Result<(), String> {
    let found = discover_warning(explicit);
    if json {
        let list: Vec<_> = found.plugins.iter().map(|p| info_json(p.info())).collect();
        stdoutln!(
            "{}",
            pretty(&serde_json::json!({
                "plugins": list,
                "problems": found.problems.iter().map(|p| p.to_string()).collect::<Vec<_>>(),
                "searched": found.searched.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            }))
        );
    } else if found.plugins.is_empty() {
        stdoutln!(
            "no plugins found (searched: {}); build them with `cargo build --workspace`, or pass --plugin <path> or set SIGNBOT_PLUGIN_PATH",
            found
                .searched
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    } else {
        stdoutln!(
            "{:<20} {:<11} {:<9} {:<5} path",
            "name",
            "kind",
            "version",
            "abi"
        );
        for p in &found.plugins {
            let i = p.info();
            stdoutln!(
                "{:<20} {:<11} {:<9} {:<5} {}",
                i.name,
                i.kind.name(),
                i.version,
                format!("{}.{}", i.abi_major, i.abi_minor),
                i.path.display()
            );
        }
    }
    if found
        .problems
        .iter()
        .any(|p| matches!(p, PluginError::DuplicateName { .. }))
    {
        return Err("two plugins have the same name; remove one from the search path".into());
    }
    Ok(())
}

fn inspect(path: &Path, json: bool) -> Result<(), String> {
    let plugin = Plugin::load(path).map_err(|e| e.to_string())?;
    let info = plugin.info().clone();
    let mut report = info_json(&info);
    let mut lines = vec![
        format!("name         {}", info.name),
        format!("kind         {}", info.kind.name()),
        format!("version      {}", info.version),
        format!("abi          {}.{}", info.abi_major, info.abi_minor),
        format!("sdk version  {}", info.sdk_version),
        format!("path         {}", info.path.display()),
    ];
    if info.kind == PluginKind::Embodiment {
        let specs = plugin.embodiments().map_err(|e| e.to_string())?;
        let list: Vec<_> = specs
            .iter()
            .map(|s| {
                lines.push(format!(
                    "embodiment   {} ({} DoF, {}): {}",
                    s.name(),
                    s.model().dof(),
                    s.lower_body().key(),
                    s.description()
                ));
                serde_json::json!({"name": s.name(), "dof": s.model().dof(), "lower_body": s.lower_body().key()})
            })
            .collect();
        report["embodiments"] = serde_json::Value::Array(list);
    }
    if json {
        stdoutln!("{}", pretty(&report));
    } else {
        stdoutln!("{}", lines.join("\n"));
    }
    Ok(())
}
