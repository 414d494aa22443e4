//! `signbot embodiment list | check | new`.

use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

use signbot::embodiment::infer_chains::infer_groups;
use signbot::embodiment::infer_manifest::{guesses, infer_manifest, Guess};
use signbot::embodiment::{EmbodimentSpec, EmbodimentSummary, JointGroup};
use signbot::model::{BaseJoint, LoadOptions, RobotModel};
use signbot::sim::WorldSpec;

use crate::builtin;

const EMBODIMENT_CHECK_EXAMPLES: &str = "\
Examples:
  signbot embodiment check h1
  signbot embodiment check my_robot/my_robot.toml
  signbot embodiment check w1 --json

A manifest with problems lists all of them at once and exits non-zero.";

const EMBODIMENT_NEW_EXAMPLES: &str = "\
Examples:
  signbot embodiment new --urdf my_robot.urdf --out my_robot/
  signbot embodiment new --urdf hand.urdf --out my_hand/ --name my_hand --fixed-base
  signbot embodiment check my_robot/my_robot.toml      # next: validate it";

/// The `embodiment` subcommands.
#[derive(Debug, clap::Subcommand)]
pub(crate) enum EmbodimentCommand {
    /// List the built-in embodiments (and those of plugins).
    #[command(
        after_help = "Examples:\n  signbot embodiment list\n  signbot embodiment list --json"
    )]
    List(ListArgs),
    /// Validate a robot (a built-in name or a manifest) and summarize it.
    ///
    /// Lists every problem of a manifest at once; for a valid one prints the DoF per group, the
    /// total mass, the standing height and the centre of mass at the default pose.
    #[command(after_help = EMBODIMENT_CHECK_EXAMPLES)]
    Check(CheckArgs),
    /// Start a manifest for your robot from its URDF.
    ///
    /// Writes `<name>.toml` with everything inferred from the kinematic tree that can be: joint
    /// groups, keypoints, feet, a default pose, PD gains and hand retargeting, each marked
    /// `# guessed:`; what cannot be inferred is a TODO. Then `signbot embodiment check` lists the
    /// guesses, and `signbot run` signs with it (the arms by keypoint IK, no map needed).
    #[command(after_help = EMBODIMENT_NEW_EXAMPLES)]
    New(NewArgs),
}

/// What `embodiment list` was asked to do.
#[derive(Debug, clap::Args)]
pub(crate) struct ListArgs {
    /// Print JSON on stdout instead of a table.
    #[arg(long)]
    pub(crate) json: bool,
}

/// What `embodiment check` was asked to do.
#[derive(Debug, clap::Args)]
pub(crate) struct CheckArgs {
    /// A built-in name (see `signbot embodiment list`) or the path of a manifest (.toml).
    pub(crate) embodiment: String,
    /// Print JSON on stdout instead of a table.
    #[arg(long)]
    pub(crate) json: bool,
}

/// What `embodiment new` was asked to do.
#[derive(Debug, clap::Args)]
pub(crate) struct NewArgs {
    /// The robot's URDF.
    #[arg(long, value_name = "PATH")]
    pub(crate) urdf: PathBuf,
    /// Directory to write `<name>.toml` into (created if missing).
    #[arg(long, value_name = "DIR")]
    pub(crate) out: PathBuf,
    /// Embodiment name (default: the URDF's robot name).
    #[arg(long)]
    pub(crate) name: Option<String>,
    /// The robot is bolted to the world (a hand, an arm) instead of free-floating.
    #[arg(long)]
    pub(crate) fixed_base: bool,
    /// Overwrite an existing manifest.
    #[arg(long)]
    pub(crate) force: bool,
    /// Print what was written as JSON on stdout.
    #[arg(long)]
    pub(crate) json: bool,
}

pub(crate) fn run(command: &EmbodimentCommand, plugins: &[PathBuf]) -> Result<(), String> {
    match command {
        EmbodimentCommand::List(args) => list(plugins, args),
        EmbodimentCommand::Check(args) => check(plugins, args),
        EmbodimentCommand::New(args) => new(args),
    }
}

/// Embodiments from plugins (`--plugin`, SIGNBOT_PLUGIN_PATH), skipping names already built in;
/// libraries that cannot be loaded are warned about and skipped.
fn plugin_embodiments(explicit: &[PathBuf]) -> Vec<(String, EmbodimentSpec)> {
    let found = crate::plugins_cmd::discover_warning(explicit);
    let mut out = Vec::new();
    for plugin in &found.plugins {
        if plugin.info().kind != signbot::plugin::PluginKind::Embodiment {
            continue;
        }
        match plugin.embodiments() {
            Ok(specs) => out.extend(
                specs
                    .into_iter()
                    .filter(|s| builtin::find(s.name()).is_none())
                    .map(|s| (s.name().to_owned(), s)),
            ),
            Err(e) => eprintln!("warning: {e}"),
        }
    }
    out
}

fn list(plugins: &[PathBuf], args: &ListArgs) -> Result<(), String> {
    let mut rows = Vec::new();
    for b in builtin::ALL {
        let spec = (b.load)().map_err(|e| format!("built-in embodiment '{}': {e}", b.name))?;
        rows.push((b.name.to_owned(), spec));
    }
    rows.extend(plugin_embodiments(plugins));
    if args.json {
        let list: Vec<_> = rows
            .iter()
            .map(|(name, spec)| {
                serde_json::json!({
                    "name": name,
                    "description": spec.description(),
                    "dof": spec.model().dof(),
                    "lower_body": spec.lower_body().key(),
                    "floating_base": spec.model().is_floating(),
                })
            })
            .collect();
        stdoutln!("{}", pretty(&serde_json::Value::Array(list)));
        return Ok(());
    }
    stdoutln!(
        "{:<18} {:>4}  {:<11} description",
        "name",
        "dof",
        "lower body"
    );
    for (name, spec) in &rows {
        stdoutln!(
            "{name:<18} {:>4}  {:<11} {}",
            spec.model().dof(),
            spec.lower_body().key(),
            spec.description()
        );
    }
    Ok(())
}

/// A manifest path, a built-in name, or the name of an embodiment from a plugin.
pub(crate) fn load(plugins: &[PathBuf], target: &str) -> Result<EmbodimentSpec, String> {
    let path = Path::new(target);
    if path.exists() || target.ends_with(".toml") {
        return EmbodimentSpec::from_manifest_file(path).map_err(|e| e.to_string());
    }
    if let Some(b) = builtin::find(target) {
        return (b.load)().map_err(|e| e.to_string());
    }
    let mut from_plugins = plugin_embodiments(plugins);
    if let Some(i) = from_plugins.iter().position(|(name, _)| name == target) {
        return Ok(from_plugins.swap_remove(i).1);
    }
    let mut names: Vec<String> = builtin::ALL.iter().map(|b| b.name.to_owned()).collect();
    names.extend(from_plugins.into_iter().map(|(name, _)| name));
    Err(format!(
        "'{target}' is neither a known embodiment ({}) nor a manifest file",
        names.join(", ")
    ))
}

fn check(plugins: &[PathBuf], args: &CheckArgs) -> Result<(), String> {
    let spec = load(plugins, &args.embodiment)?;
    crate::model_info::warn_repairs(spec.repairs(), false);
    // What the backends will build: a body no engine can simulate fails the check here, with
    // every such link listed, rather than at the first `run`.
    let resolved = WorldSpec::for_embodiment(&spec)
        .resolve()
        .map_err(|e| match e {
            signbot::sim::SimError::NonPhysical { .. } => format!(
                "{}: {e}\n(set the options in the manifest, e.g. `[simulation] mass_policy = \
                 {{ bound_mass = 0.01, bound_inertia = 1e-6, balance_inertia = true }}`; every \
                 change is then a warning)",
                spec.name()
            ),
            e => format!("{}: {e}", spec.name()),
        })?;
    for change in &resolved.mass_changes {
        eprintln!("warning: mass policy: {change}");
    }
    let guessed = manifest_guesses(&args.embodiment);
    warn_guesses(&guessed);
    let s = spec.summary();
    if args.json {
        let mut json = summary_json(&spec, &s);
        json["guesses"] = guessed.iter().map(ToString::to_string).collect();
        json["repairs"] = spec.repairs().iter().map(ToString::to_string).collect();
        json["mass_changes"] = resolved
            .mass_changes
            .iter()
            .map(ToString::to_string)
            .collect();
        stdoutln!("{}", pretty(&json));
    } else {
        stdout!("{}", summary_table(&spec, &s));
    }
    Ok(())
}

/// The `# guessed:` items of a manifest file (none for a built-in name or an unreadable file:
/// the manifest itself was read and checked by [`load`]).
fn manifest_guesses(target: &str) -> Vec<Guess> {
    let path = Path::new(target);
    if !path.is_file() {
        return Vec::new();
    }
    signbot::limits::read_to_string_bounded(path, signbot::limits::MAX_TEXT_BYTES)
        .map(|text| guesses(&text))
        .unwrap_or_default()
}

/// One warning per guess, the PD gains (one per DoF) counted on one line.
fn warn_guesses(guessed: &[Guess]) {
    let gains = guessed.iter().filter(|g| g.table == "pd").count();
    for g in guessed.iter().filter(|g| g.table != "pd") {
        eprintln!("warning: guessed: {g}");
    }
    if gains > 0 {
        eprintln!(
            "warning: guessed: [pd] {gains} stiffnesses from each joint's reflected inertia \
             (sdk/core/src/embodiment/infer_gains.rs)"
        );
    }
    if !guessed.is_empty() {
        eprintln!(
            "warning: {} item(s) of the manifest were inferred by `signbot embodiment new`; \
             review them, and delete a `# guessed:` comment once checked",
            guessed.len()
        );
    }
}

fn pretty(value: &serde_json::Value) -> String {
    serde_json::to_string_pretty(value).expect("a JSON value always serializes")
}

fn summary_json(spec: &EmbodimentSpec, s: &EmbodimentSummary) -> serde_json::Value {
    let groups: serde_json::Map<String, serde_json::Value> = s
        .groups
        .iter()
        .map(|g| (g.group.key().to_owned(), serde_json::json!(g.dofs)))
        .collect();
    let rates = spec.rates();
    serde_json::json!({
        "valid": true,
        "name": s.name,
        "description": s.description,
        "manifest": spec.manifest_path().display().to_string(),
        "urdf": spec.urdf_path().display().to_string(),
        "dof": s.dof,
        "floating_base": s.floating_base,
        "lower_body": s.lower_body.key(),
        "groups": groups,
        "total_mass_kg": s.total_mass,
        "standing_height_m": s.standing_height,
        "root_height_m": s.root_height,
        "spawn_height_m": spec.spawn_height(),
        "com_m": [s.com.x, s.com.y, s.com.z],
        "keypoints": spec.keypoints().iter().map(|k| k.name.as_str()).collect::<Vec<_>>(),
        "contact_links": s.contact_links,
        "physics_hz": rates.physics_hz,
        "control_hz": rates.control_hz,
    })
}

fn summary_table(spec: &EmbodimentSpec, s: &EmbodimentSummary) -> String {
    let mut out = String::new();
    let rates = spec.rates();
    let groups: Vec<String> = s
        .groups
        .iter()
        .map(|g| format!("{} {}", g.group.key(), g.dofs))
        .collect();
    let _ = writeln!(out, "embodiment   {}  {}", s.name, s.description);
    let _ = writeln!(out, "manifest     {}", spec.manifest_path().display());
    let _ = writeln!(out, "urdf         {}", spec.urdf_path().display());
    let _ = writeln!(
        out,
        "dof          {} ({} base, lower body: {})",
        s.dof,
        if s.floating_base { "floating" } else { "fixed" },
        s.lower_body.key()
    );
    let _ = writeln!(out, "groups       {}", groups.join(", "));
    let _ = if s.floating_base {
        writeln!(out, "total mass   {:.3} kg", s.total_mass)
    } else {
        writeln!(
            out,
            "total mass   {:.3} kg (moving links; the fixed root belongs to the world)",
            s.total_mass
        )
    };
    if s.floating_base {
        let _ = writeln!(
            out,
            "height       {:.3} m standing; root link {:.3} m above the ground (spawn height {:.3} m)",
            s.standing_height,
            s.root_height,
            spec.spawn_height()
        );
        let _ = writeln!(
            out,
            "CoM          [{:.4}, {:.4}, {:.4}] m at the default pose (z above the ground)",
            s.com.x, s.com.y, s.com.z
        );
    } else {
        let _ = writeln!(
            out,
            "extent       {:.3} m along z at the default pose",
            s.standing_height
        );
        let _ = writeln!(
            out,
            "CoM          [{:.4}, {:.4}, {:.4}] m in the base frame at the default pose",
            s.com.x, s.com.y, s.com.z
        );
    }
    let names: Vec<&str> = spec.keypoints().iter().map(|k| k.name.as_str()).collect();
    let _ = if names.is_empty() {
        writeln!(out, "keypoints    none")
    } else {
        writeln!(out, "keypoints    {} ({})", names.len(), names.join(", "))
    };
    let _ = writeln!(
        out,
        "contacts     {}",
        if s.contact_links.is_empty() {
            "none".to_owned()
        } else {
            s.contact_links.join(", ")
        }
    );
    let _ = writeln!(
        out,
        "rates        physics {} Hz, control {} Hz (decimation {})",
        rates.physics_hz,
        rates.control_hz,
        rates.decimation()
    );
    let _ = writeln!(out, "ok           the manifest is valid");
    out
}

fn new(args: &NewArgs) -> Result<(), String> {
    let (urdf, out_dir) = (args.urdf.as_path(), args.out.as_path());
    let base = if args.fixed_base {
        BaseJoint::Fixed
    } else {
        BaseJoint::Floating
    };
    if let Some(name) = &args.name {
        check_name(name).map_err(|why| format!("--name '{}' {why}", name.escape_default()))?;
    }
    crate::files::check_output_dir("--out", out_dir, &[], &[urdf])?;
    let (mut model, repairs) = RobotModel::from_urdf_file_with(urdf, base, LoadOptions::lenient())
        .map_err(|e| e.to_string())?;
    crate::model_info::warn_repairs(&repairs, true);
    // A floating robot stands on legs or wheels; with neither (a hand, an arm) it would fall, so
    // its base is guessed fixed, and said.
    if model.is_floating() {
        let groups = infer_groups(&model).groups;
        let stands = groups
            .iter()
            .any(|g| matches!(g, Some(JointGroup::Legs | JointGroup::Wheels)));
        if !stands {
            eprintln!(
                "notice: nothing of '{}' reaches the ground through a joint (no legs or wheels): \
                 its base is taken as fixed (--fixed-base)",
                model.name()
            );
            model = RobotModel::from_urdf_file_with(urdf, BaseJoint::Fixed, LoadOptions::lenient())
                .map_err(|e| e.to_string())?
                .0;
        }
    }
    let name = match &args.name {
        Some(name) => name.clone(),
        None => name_from_urdf(model.name())?,
    };
    let file_name = format!("{name}.toml");
    crate::files::check_output_dir("--out", out_dir, &[&file_name], &[urdf])?;
    let target = out_dir.join(file_name);
    std::fs::create_dir_all(out_dir)
        .map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;
    if target.exists() && !args.force {
        return Err(format!(
            "{} exists; pass --force to overwrite it",
            target.display()
        ));
    }
    let rel = relative_path(out_dir, urdf)?;
    let text = infer_manifest(&model, &name, &rel.to_string_lossy());
    crate::files::write_atomically(&target, &text)?;
    let todos = text.matches("TODO").count();
    let next = if todos == 0 {
        format!(
            "review the guesses with `signbot embodiment check {}`",
            target.display()
        )
    } else {
        format!(
            "fill in its {todos} TODO(s) and run `signbot embodiment check {}`",
            target.display()
        )
    };
    if args.json {
        stdoutln!(
            "{}",
            pretty(&serde_json::json!({
                "manifest": target.display().to_string(),
                "name": name,
                "urdf": rel.to_string_lossy(),
                "dof": model.dof(),
                "floating_base": model.is_floating(),
                "todos": todos,
                "guesses": guesses(&text).len(),
                "next": next,
            }))
        );
    } else {
        stdoutln!("wrote {}", target.display());
        stdoutln!("next: {next}");
    }
    Ok(())
}

/// Longest embodiment name accepted (it is a file stem and a table key).
const MAX_NAME_LEN: usize = 64;

/// Why `name` is no embodiment name, if it is not: the manifest is written to `<name>.toml`
/// inside `--out`, so a separator or `..` would write elsewhere and a leading dot would hide it.
/// Accepted: 1 to 64 ASCII letters, digits, `_`, `-` and `.`, starting with a letter or digit,
/// without `..`.
fn check_name(name: &str) -> Result<(), String> {
    let expected = "expected 1 to 64 ASCII letters, digits, '_', '-' or '.', starting with a letter or digit (e.g. my_robot)";
    if name.is_empty() {
        return Err(format!("is empty; {expected}"));
    }
    if name.len() > MAX_NAME_LEN {
        return Err(format!("is {} characters long; {expected}", name.len()));
    }
    if let Some(c) = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.')))
    {
        let what = if c == '/' || c == '\\' {
            "a path separator".to_owned()
        } else {
            format!("'{}'", c.escape_default())
        };
        return Err(format!("holds {what}; {expected}"));
    }
    if !name.starts_with(|c: char| c.is_ascii_alphanumeric()) {
        return Err(format!("does not start with a letter or digit; {expected}"));
    }
    if name.contains("..") {
        return Err(format!("holds '..'; {expected}"));
    }
    Ok(())
}

/// The embodiment name made of a URDF's robot name: as is when it is a valid name
/// ([`check_name`]), else each run of other characters turned into one `_`, the ends trimmed,
/// with a notice on stderr saying so (the URDF is the user's, `--name` the way to choose).
fn name_from_urdf(robot: &str) -> Result<String, String> {
    if check_name(robot).is_ok() {
        return Ok(robot.to_owned());
    }
    let mut safe = String::new();
    for c in robot.chars() {
        if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
            safe.push(c);
        } else if !safe.ends_with('_') {
            safe.push('_');
        }
    }
    let safe: String = safe
        .trim_matches(|c| c == '_' || c == '-')
        .chars()
        .take(MAX_NAME_LEN)
        .collect();
    if check_name(&safe).is_err() {
        return Err(format!(
            "the URDF's robot name '{}' gives no usable file name; give one with --name",
            robot.escape_default()
        ));
    }
    eprintln!(
        "notice: the URDF's robot name '{}' is not a safe file name; the embodiment is named '{safe}' (give --name to choose another)",
        robot.escape_default()
    );
    Ok(safe)
}

/// `to` relative to the directory `from` (both made absolute first).
fn relative_path(from: &Path, to: &Path) -> Result<PathBuf, String> {
    let abs = |p: &Path| {
        std::fs::canonicalize(p).map_err(|e| format!("cannot resolve {}: {e}", p.display()))
    };
    let (from, to) = (abs(from)?, abs(to)?);
    let from_parts: Vec<Component<'_>> = from.components().collect();
    let to_parts: Vec<Component<'_>> = to.components().collect();
    let common = from_parts
        .iter()
        .zip(&to_parts)
        .take_while(|(a, b)| a == b)
        .count();
    let mut rel = PathBuf::new();
    for _ in common..from_parts.len() {
        rel.push("..");
    }
    for part in &to_parts[common..] {
        rel.push(part);
    }
    Ok(rel)
}
