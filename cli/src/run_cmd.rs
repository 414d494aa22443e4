//! `signbot run`: one episode of an embodiment on a backend under the decoupled controller;
//! writes the metrics and the trajectory.

use std::path::{Path, PathBuf};

use signbot::control::episode::{Episode, EpisodeConfig, EpisodeRunner, StartPose};
use signbot::control::randomize::{Pushes, Randomization};
use signbot::control::{
    AnkleBalance, DecoupledController, LowerBodyController, PdStand, ReferenceSampler, WholeBodyPd,
};
use signbot::embodiment::EmbodimentSpec;
use signbot::motion::io::{read_clip, read_reference};
use signbot::motion::RobotReference;
use signbot::retarget::retarget_clip;
use signbot::sim::WorldSpec;

use crate::{backends, embodiment_cmd, files};

/// The lower-body controllers `run` knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum LowerChoice {
    /// Legs (and wheels) held at the default pose by PD only: the paper's baseline.
    PdStand,
    /// Legs follow the reference joint positions by PD, no balance: whole-body tracking.
    WholeBody,
    /// Model-based standing balance: capture-point ankle torques, the hips holding the heading and pitch.
    AnkleBalance,
    /// The trained PPO policy in --policy (SignBot's lower body).
    Ppo,
    /// Model predictive control of a wheeled base (holds the reference root pose).
    Mpc,
}

/// What `run` was asked to do.
#[derive(Debug)]
pub(crate) struct RunArgs<'a> {
    pub(crate) embodiment: &'a str,
    pub(crate) backend: &'a str,
    pub(crate) motion: &'a Path,
    pub(crate) lower: Option<LowerChoice>,
    pub(crate) policy: Option<&'a Path>,
    pub(crate) out: &'a Path,
    pub(crate) seed: u64,
    pub(crate) duration: Option<f64>,
    pub(crate) start_time: f64,
    pub(crate) control_hz: Option<f64>,
    pub(crate) physics_hz: Option<f64>,
    pub(crate) start_from_reference: bool,
    pub(crate) pushes: bool,
    pub(crate) randomize: bool,
    pub(crate) no_trajectory: bool,
    pub(crate) no_pictures: bool,
    pub(crate) json: bool,
}

/// A robot reference from a file: a reference as is, or a human clip retargeted on the way.
pub(crate) fn load_reference(
    spec: &EmbodimentSpec,
    motion: &Path,
) -> Result<(RobotReference, bool), String> {
    use signbot::motion::io::{detect, MotionError};
    // A robot reference by its format tag (JSON or binary); anything else is a clip to retarget.
    let kind = detect(motion).map_err(|e| match e {
        MotionError::Io { source, .. } => format!("cannot read {}: {source}", motion.display()),
        e => e.to_string(),
    })?;
    if kind.is_reference() {
        return read_reference(motion)
            .map(|r| (r, false))
            .map_err(|e| e.to_string());
    }
    let clip = read_clip(motion).map_err(|e| e.to_string())?;
    let reference =
        retarget_clip(spec, &clip).map_err(|e| format!("retargeting {}: {e}", motion.display()))?;
    Ok((reference, true))
}

pub(crate) fn run(args: &RunArgs<'_>, plugins: &[PathBuf]) -> Result<(), String> {
    let spec = embodiment_cmd::load(plugins, args.embodiment)?;
    let backend = backends::resolve(args.backend, plugins)?;
    let (reference, retargeted) = load_reference(&spec, args.motion)?;
    let sampler = ReferenceSampler::for_embodiment(reference, &spec)
        .map_err(|e| format!("{}: {e}", args.motion.display()))?;
    let choice = args
        .lower
        .unwrap_or_else(|| default_lower(&spec, args.policy));
    let lower = lower_body(choice, &spec, args.policy)?;
    let mut controller =
        DecoupledController::with_reference_tracker(&spec, lower).map_err(|e| e.to_string())?;
    let mut config = EpisodeConfig::for_embodiment(&spec);
    config.seed = args.seed;
    config.duration = args.duration;
    config.start_time = args.start_time;
    config.control_hz = args.control_hz;
    config.physics_hz = args.physics_hz;
    config.record_trajectory = !(args.no_trajectory && args.no_pictures);
    if args.start_from_reference {
        config.start = StartPose::Reference;
    }
    if args.pushes {
        config.pushes = Some(Pushes::signbot());
    }
    if args.randomize {
        config.randomization = Some(if spec.name() == "h1" {
            Randomization::signbot_h1()
        } else {
            let mut r = Randomization::signbot_h1();
            r.added_mass = None;
            r.link_mass_scale = None;
            r
        });
    }
    let mut world_spec = WorldSpec::for_embodiment(&spec).with_seed(args.seed);
    if let Some(hz) = args.physics_hz {
        if !(hz.is_finite() && hz > 0.0) {
            return Err(format!("--physics-hz {hz}: expected a positive rate"));
        }
        world_spec = world_spec.with_dt(1.0 / hz);
    }
    let mut world = backend
        .create_world(&world_spec)
        .map_err(|e| e.to_string())?;
    let mut runner = EpisodeRunner::new(&spec, backend.name());
    let episode = runner
        .run(world.as_mut(), &mut controller, &sampler, &config)
        .map_err(|e| e.to_string())?;
    let written = write_outputs(args, &spec, &episode)?;
    print_summary(args, &episode, retargeted, &written)
}

/// Writes metrics.json, and (unless asked not to) trajectory.json and the pictures; returns the
/// files written.
fn write_outputs(
    args: &RunArgs<'_>,
    spec: &EmbodimentSpec,
    episode: &Episode,
) -> Result<Vec<PathBuf>, String> {
    let out = args.out;
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut written = vec![out.join("metrics.json")];
    files::write_atomically(&written[0], &json(&episode.report))?;
    if let Some(t) = &episode.trajectory {
        if !args.no_trajectory {
            written.push(out.join("trajectory.json"));
            files::write_atomically(&out.join("trajectory.json"), &json(t))?;
        }
        if !args.no_pictures {
            written.extend(pictures(spec, t, out)?);
        }
    }
    Ok(written)
}

/// The episode's animation and tracking-error plot in `out` (none for an episode that ended
/// before its first tick: there is nothing to draw).
pub(crate) fn pictures(
    spec: &EmbodimentSpec,
    trajectory: &signbot::control::episode::Trajectory,
    out: &Path,
) -> Result<Vec<PathBuf>, String> {
    if trajectory.time.is_empty() {
        return Ok(Vec::new());
    }
    let p = signbot_viz::write_episode_pictures(spec, trajectory, out)
        .map_err(|e| format!("drawing the episode: {e}"))?;
    Ok(vec![p.animation, p.tracking_error])
}

fn json<T: serde::Serialize>(value: &T) -> String {
    serde_json::to_string_pretty(value).expect("reports always serialize")
}

fn print_summary(
    args: &RunArgs<'_>,
    episode: &Episode,
    retargeted: bool,
    written: &[PathBuf],
) -> Result<(), String> {
    let r = &episode.report;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(r).expect("reports always serialize")
        );
        return Ok(());
    }
    let m = &r.metrics;
    println!(
        "{} on {} — upper: reference tracker, lower: {}{}",
        r.embodiment,
        r.backend,
        r.lower_body,
        if retargeted {
            " (motion retargeted on load)"
        } else {
            ""
        }
    );
    println!(
        "  {} ticks at {} Hz ({:.2} of {:.2} s), physics {} Hz, seed {}",
        r.ticks, r.control_hz, m.survival_time, r.duration, r.physics_hz, r.seed
    );
    println!(
        "  end: {}",
        serde_json::to_string(&r.end).expect("serializes")
    );
    println!(
        "  errors (mean squared): dof {:.5} rad², yaw {:.5} rad², lin vel {:.5} (m/s)², roll&pitch {:.5} rad²",
        m.dof_position_mse, m.yaw_mse, m.linear_velocity_mse, m.roll_pitch_mse
    );
    println!(
        "  cumulative reward {:.3}, survived {}",
        m.cumulative_reward, m.survived
    );
    let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    println!("  wrote {}", names.join(", "));
    Ok(())
}

/// The policy directory: the one given, else the shipped `policies/<embodiment>`.
pub(crate) fn policy_dir(given: Option<&Path>, spec: &EmbodimentSpec) -> PathBuf {
    match given {
        Some(p) => p.to_path_buf(),
        None => Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("..")
            .join("policies")
            .join(spec.name()),
    }
}

/// The lower body an embodiment runs with by default: its trained policy (legged, when one is
/// there), MPC (wheeled), PD stand (fixed base, or legged without a policy).
pub(crate) fn default_lower(spec: &EmbodimentSpec, policy: Option<&Path>) -> LowerChoice {
    use signbot::embodiment::LowerBodyKind;
    match spec.lower_body() {
        LowerBodyKind::Legged
            if signbot_ppo::lower_body::has_lower_body(&policy_dir(policy, spec)) =>
        {
            LowerChoice::Ppo
        }
        LowerBodyKind::Wheeled => LowerChoice::Mpc,
        _ => LowerChoice::PdStand,
    }
}

/// The lower-body controller of a choice.
pub(crate) fn lower_body(
    choice: LowerChoice,
    spec: &EmbodimentSpec,
    policy: Option<&Path>,
) -> Result<Box<dyn LowerBodyController>, String> {
    Ok(match choice {
        LowerChoice::PdStand => Box::new(PdStand::new(spec)),
        LowerChoice::WholeBody => Box::new(WholeBodyPd::new(spec)),
        LowerChoice::AnkleBalance => Box::new(AnkleBalance::new(spec).map_err(|e| e.to_string())?),
        LowerChoice::Mpc => Box::new(
            signbot_mpc::WheeledMpc::new(spec, signbot_mpc::MpcConfig::default())
                .map_err(|e| e.to_string())?,
        ),
        LowerChoice::Ppo => load_lower_body(&policy_dir(policy, spec), spec)?,
    })
}

/// The trained lower body in `dir`, with a hint when there is none.
pub(crate) fn load_lower_body(
    dir: &Path,
    spec: &EmbodimentSpec,
) -> Result<Box<dyn LowerBodyController>, String> {
    signbot_ppo::load_lower_body(dir, spec).map_err(|e| match e {
        signbot_ppo::PpoError::Io { .. } => {
            format!("{e} (train one with `signbot train`, or give --policy DIR)")
        }
        e => e.to_string(),
    })
}
