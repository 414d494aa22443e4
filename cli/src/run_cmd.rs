//! `signbot run`: one episode of an embodiment on a backend under the decoupled controller;
//! writes the metrics and the trajectory.

use std::path::{Path, PathBuf};

use signbot::control::episode::{
    Episode, EpisodeConfig, EpisodeRunner, StartPose, MAX_EPISODE_TICKS,
};
use signbot::control::randomize::{Pushes, Randomization};
use signbot::control::{
    AnkleBalance, DecoupledController, LowerBodyController, PdStand, ReferenceSampler, WholeBodyPd,
};
use signbot::embodiment::{EmbodimentSpec, LowerBodyKind};
use signbot::limits;
use signbot::motion::io::{read_motion, read_reference, read_smplx_model, SmplxModel};
use signbot::motion::keypoints::KeypointClip;
use signbot::motion::skeleton::HumanSkeleton;
use signbot::motion::{HumanMotion, RobotReference, SmplxClip};
use signbot::retarget::body::BodyRetargetOptions;
use signbot::retarget::{position, retarget_clip_full};
use signbot::sim::WorldSpec;
use signbot_ppo::lower_body::{
    find_policy, has_lower_body, policy_search_path, LOWER_BODY_FILE, POLICY_PATH_ENV,
};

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
#[derive(Debug, clap::Args)]
pub(crate) struct RunArgs {
    /// Embodiment: a built-in name (h1, w1, ...) or a manifest file.
    #[arg(long)]
    pub(crate) embodiment: String,
    #[command(flatten)]
    pub(crate) backend: crate::BackendArg,
    /// A robot reference (from `signbot retarget`) or a human SMPL-X clip (retargeted first).
    #[arg(long, value_name = "PATH", required_unless_present = "text")]
    pub(crate) motion: Option<PathBuf>,
    /// Text to sign instead of --motion: the built-in lexicon's generator makes the clip (as
    /// `signbot chat` does for its reply), which is then retargeted.
    #[arg(long, conflicts_with = "motion")]
    pub(crate) text: Option<String>,
    #[command(flatten)]
    pub(crate) smplx_model: SmplxModelArg,
    /// Lower-body controller (default: by embodiment — ppo for legged robots with a shipped
    /// policy, mpc for wheeled ones, pd-stand otherwise).
    #[arg(long, value_enum)]
    pub(crate) lower: Option<LowerChoice>,
    #[command(flatten)]
    pub(crate) policy: crate::PolicyArg,
    /// With `--policy actor.onnx` (an ONNX actor trained elsewhere: Isaac Lab, rsl_rl, ...): its
    /// layout file (TOML: `[observation]`, the observation it reads, and `[actions]`, the joints
    /// its actions drive).
    #[arg(long, value_name = "TOML")]
    pub(crate) policy_layout: Option<PathBuf>,
    /// Output directory for metrics.json and trajectory.json.
    #[arg(long, value_name = "DIR", default_value = "signbot-run")]
    pub(crate) out: PathBuf,
    /// Seed of pushes, randomization and noise (the paper's: 123, 321, 1).
    #[arg(long, default_value_t = 123)]
    pub(crate) seed: u64,
    /// Episode length in seconds (default: the rest of the motion).
    #[arg(long, value_name = "SECONDS")]
    pub(crate) duration: Option<f64>,
    /// Start this many seconds into the motion.
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0)]
    pub(crate) start_time: f64,
    /// Control rate in Hz (default: the embodiment's, 50 for H1; it must divide the
    /// physics rate).
    #[arg(long, value_name = "HZ")]
    pub(crate) control_hz: Option<f64>,
    /// Physics rate in Hz (default: the embodiment's, 200 for H1).
    #[arg(long, value_name = "HZ")]
    pub(crate) physics_hz: Option<f64>,
    /// Start in the reference's first pose instead of the default pose (SignBot's
    /// initialisation).
    #[arg(long)]
    pub(crate) start_from_reference: bool,
    /// Push the robot as SignBot's training does (every 8 s, up to 0.3 m/s).
    #[arg(long)]
    pub(crate) pushes: bool,
    /// Randomize the dynamics as SignBot's training does (friction, masses, gains, gravity).
    #[arg(long)]
    pub(crate) randomize: bool,
    /// Do not write trajectory.json.
    #[arg(long)]
    pub(crate) no_trajectory: bool,
    /// Do not draw episode.gif (robot against reference keypoints) and tracking_error.png.
    #[arg(long)]
    pub(crate) no_pictures: bool,
    /// Print the metrics as JSON on stdout.
    #[arg(long)]
    pub(crate) json: bool,
}

/// A robot reference from a file: a reference as is, or a human clip retargeted on the way,
/// with that human motion (`None` for a reference), read once.
pub(crate) fn load_motion(
    spec: &EmbodimentSpec,
    motion: &Path,
    model: Option<&SmplxModel>,
) -> Result<(RobotReference, Option<HumanMotion>), String> {
    use signbot::motion::io::{detect, MotionError};
    // A robot reference by its format tag (JSON or binary); anything else is a clip to retarget.
    let kind = detect(motion).map_err(|e| match e {
        MotionError::Io { source, .. } => format!("cannot read {}: {source}", motion.display()),
        e => e.to_string(),
    })?;
    if kind.is_reference() {
        let reference = read_reference(motion).map_err(|e| e.to_string())?;
        check_reference_values(&reference).map_err(|e| format!("{}: {e}", motion.display()))?;
        return Ok((reference, None));
    }
    let human = read_motion(motion).map_err(|e| e.to_string())?;
    let reference = match (&human, model) {
        // With a model: its shape and mean hands, the hands whenever the clip has them.
        (HumanMotion::Smplx(clip), Some(model)) => {
            let skeleton = skeleton_for(Some(model), clip)?;
            retarget_clip_full(spec, &skeleton, clip, &BodyRetargetOptions::default(), true)
                .map(|(reference, _report)| reference)
                .map_err(|e| e.to_string())
        }
        _ => retarget_motion(spec, &human),
    }
    .map_err(|e| format!("retargeting {}: {e}", motion.display()))?;
    // A clip of absurd numbers can retarget to one: refuse it here rather than perform it.
    check_reference_values(&reference)
        .map_err(|e| format!("retargeting {}: {e}", motion.display()))?;
    Ok((reference, Some(human)))
}

/// `--text`: the built-in lexicon's generator signs the text (an SMPL-X clip), retargeted with
/// the defaults ([`retarget_motion`]).
fn sign_text(spec: &EmbodimentSpec, text: &str) -> Result<(RobotReference, HumanMotion), String> {
    let config = serde_json::json!({ "responder": "fixed" });
    let mut cerebral =
        signbot_cerebral::stack::default_cerebral(&config).map_err(|e| e.to_string())?;
    let clip = cerebral
        .generator
        .generate(text)
        .map_err(|e| format!("signing {text:?}: {e}"))?;
    let human = HumanMotion::Smplx(clip);
    let reference =
        retarget_motion(spec, &human).map_err(|e| format!("retargeting {text:?}: {e}"))?;
    check_reference_values(&reference).map_err(|e| format!("retargeting {text:?}: {e}"))?;
    Ok((reference, human))
}

/// Bound on a reference's joint positions \[rad or m\]: a revolute joint's range is a few
/// radians and a prismatic one's a metre or so; 1000 is far past any robot and far below what
/// turns the PD law's torques into infinities.
pub(crate) const MAX_JOINT_POSITION: f64 = 1e3;

/// Bound on a reference's joint velocities \[rad/s or m/s\] and its root's speed.
const MAX_JOINT_VELOCITY: f64 = 1e4;

/// Refuses a reference read from a file whose numbers are not finite or absurd (q = 1e300): the
/// episode would run on them and report a meaningless success.
pub(crate) fn check_reference_values(reference: &RobotReference) -> Result<(), String> {
    let dof = reference.dof().max(1);
    let joint = |i: usize| {
        let d = i % dof;
        let name = reference.dof_names.get(d).map_or("?", String::as_str);
        format!("frame {}, DoF {d} ({name})", i / dof)
    };
    if let Some(i) = reference
        .q
        .iter()
        .position(|x| !(x.is_finite() && x.abs() <= MAX_JOINT_POSITION))
    {
        return Err(format!(
            "joint position {:e} at {} is not a joint position (accepted: finite, at most {MAX_JOINT_POSITION} rad or m in magnitude)",
            reference.q[i],
            joint(i)
        ));
    }
    if let Some(i) = reference
        .qd
        .iter()
        .position(|x| !(x.is_finite() && x.abs() <= MAX_JOINT_VELOCITY))
    {
        return Err(format!(
            "joint velocity {:e} at {} is not a joint velocity (accepted: finite, at most {MAX_JOINT_VELOCITY} rad/s or m/s in magnitude)",
            reference.qd[i],
            joint(i)
        ));
    }
    let others: [(&str, &[f64]); 5] = [
        ("keypoints", &reference.keypoints),
        ("root_position", &reference.root_position),
        ("root_orientation_xyzw", &reference.root_orientation_xyzw),
        ("root_linear_velocity", &reference.root_linear_velocity),
        ("root_angular_velocity", &reference.root_angular_velocity),
    ];
    for (name, values) in others {
        if let Some(i) = values
            .iter()
            .position(|x| !(x.is_finite() && x.abs() <= MAX_JOINT_VELOCITY))
        {
            return Err(format!(
                "{name}[{i}] is {:e}: expected a finite value of at most {MAX_JOINT_VELOCITY} in magnitude",
                values[i]
            ));
        }
    }
    Ok(())
}

/// `--smplx-model` of the commands that read SMPL-X clips (`retarget`, `run`, `metrics motion`).
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct SmplxModelArg {
    /// An SMPL-X model file (`SMPLX_NEUTRAL.npz` etc., as downloaded from smpl-x.is.tue.mpg.de):
    /// its body shape (with the clip's betas) and mean hand poses, so that clips whose hand
    /// poses are offsets from the mean hand (SignAvatars, SOKE) get their hands.
    #[arg(long = "smplx-model", value_name = "NPZ")]
    pub(crate) path: Option<PathBuf>,
}

impl SmplxModelArg {
    /// The model, read once.
    pub(crate) fn load(&self) -> Result<Option<SmplxModel>, String> {
        self.path
            .as_deref()
            .map(|p| read_smplx_model(p).map_err(|e| format!("--smplx-model {e}")))
            .transpose()
    }
}

/// The skeleton a clip is evaluated on: the model's, shaped by the clip's betas (as many as
/// the model has components), with its mean hands; else the built-in adult skeleton.
pub(crate) fn skeleton_for(
    model: Option<&SmplxModel>,
    clip: &SmplxClip,
) -> Result<HumanSkeleton, String> {
    match model {
        None => Ok(HumanSkeleton::default()),
        Some(m) => {
            let n = clip.betas.len().min(m.shape_components());
            m.skeleton(&clip.betas[..n])
                .map_err(|e| format!("--smplx-model {}: {e}", m.file().display()))
        }
    }
}

/// The advice for a mean-relative clip without a mean hand.
pub(crate) fn mean_hand_advice(motion: &Path) -> String {
    format!(
        "the hand poses of {} are relative to the SMPL-X mean hand (flat_hand_mean = false), and \
         the built-in skeleton carries no mean hand; pass --smplx-model with your SMPL-X model \
         file (SMPLX_NEUTRAL.npz) for the hands, or --no-hands to retarget the body only",
        motion.display()
    )
}

/// Human motion retargeted with the defaults ([`signbot::retarget::retarget_motion`] on the
/// built-in skeleton).
pub(crate) fn retarget_motion(
    spec: &EmbodimentSpec,
    motion: &HumanMotion,
) -> Result<RobotReference, String> {
    signbot::retarget::retarget_motion(spec, &HumanSkeleton::default(), motion)
        .map_err(|e| e.to_string())
}

/// Checks the numeric flags before any work: the rates against [`limits::RATE_RANGE`], the
/// duration against [`limits::MAX_DURATION_SECONDS`] (and the ticks it makes at the given
/// control rate), the start time for a finite, non-negative value.
fn check_numbers(args: &RunArgs) -> Result<(), String> {
    for (flag, hz) in [
        ("--physics-hz", args.physics_hz),
        ("--control-hz", args.control_hz),
    ] {
        if let Some(hz) = hz {
            limits::check_rate(flag, hz)?;
        }
    }
    if let Some(seconds) = args.duration {
        let max = limits::MAX_DURATION_SECONDS;
        if !(seconds.is_finite() && seconds > 0.0 && seconds <= max) {
            return Err(format!(
                "--duration is {} s: accepted are more than 0 and at most {max} s (24 hours)",
                limits::readable(seconds)
            ));
        }
        if let Some(hz) = args.control_hz {
            let ticks = (seconds * hz).floor();
            if ticks > MAX_EPISODE_TICKS as f64 {
                return Err(format!(
                    "--duration {} s at --control-hz {} is {} control ticks, over the limit of {MAX_EPISODE_TICKS}",
                    limits::readable(seconds),
                    limits::readable(hz),
                    limits::readable(ticks)
                ));
            }
        }
    }
    let start = args.start_time;
    if !(start.is_finite() && start >= 0.0) {
        return Err(format!(
            "--start-time is {} s: expected a finite time of 0 s or more",
            limits::readable(start)
        ));
    }
    Ok(())
}

/// The human's keypoints of a motion, for the episode page: a keypoint clip as it is, an SMPL-X
/// clip by its skeleton's forward kinematics. `None`, with a notice, when they cannot be had
/// (the page then shows the robot alone).
fn human_keypoints(human: HumanMotion, model: Option<&SmplxModel>) -> Option<KeypointClip> {
    let clip = match human {
        HumanMotion::Keypoints(k) => Ok(k),
        HumanMotion::Smplx(clip) => skeleton_for(model, &clip)
            .and_then(|s| KeypointClip::from_smplx(&clip, &s).map_err(|e| e.to_string())),
    };
    clip.map_err(|e| eprintln!("notice: the episode page shows no human signer: {e}"))
        .ok()
}

pub(crate) fn run(args: &RunArgs, plugins: &[PathBuf]) -> Result<(), String> {
    check_numbers(args)?;
    check_outputs(args)?;
    let spec = embodiment_cmd::load(plugins, &args.embodiment)?;
    let backend = backends::resolve(&args.backend.name, plugins)?;
    let model = args.smplx_model.load()?;
    let (reference, human, motion_name) = match (&args.motion, &args.text) {
        (Some(motion), _) => {
            let (reference, human) = load_motion(&spec, motion, model.as_ref())?;
            (reference, human, motion.display().to_string())
        }
        (None, Some(text)) => {
            let (reference, human) = sign_text(&spec, text)?;
            (reference, Some(human), format!("--text {text:?}"))
        }
        (None, None) => return Err("give --motion PATH or --text TEXT".into()),
    };
    let retargeted = human.is_some();
    // The signer beside the robot on the episode page, from the episode's start on.
    let human = match human {
        Some(human) if !args.no_pictures => human_keypoints(human, model.as_ref()).map(|clip| {
            let start = (args.start_time * clip.fps).round().max(0.0) as usize;
            clip.slice(start.min(clip.frames().saturating_sub(1)), clip.frames())
        }),
        _ => None,
    };
    let sampler = ReferenceSampler::for_embodiment(reference, &spec)
        .map_err(|e| format!("{motion_name}: {e}"))?;
    let lower = trained_or_chosen_lower_body(
        args.lower,
        &spec,
        args.policy.given(),
        args.policy_layout.as_deref(),
    )?;
    let mut controller =
        DecoupledController::with_reference_tracker(&spec, lower).map_err(|e| e.to_string())?;
    let mut config = EpisodeConfig::for_embodiment(&spec).map_err(|e| e.to_string())?;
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
        config.randomization =
            Some(Randomization::for_embodiment(&spec).map_err(|e| e.to_string())?);
    }
    let mut world_spec = WorldSpec::for_embodiment(&spec).with_seed(args.seed);
    if let Some(hz) = args.physics_hz {
        // Checked by `check_numbers`.
        world_spec = world_spec.with_dt(1.0 / hz);
    }
    let mut world = backend
        .create_world(&world_spec)
        .map_err(|e| e.to_string())?;
    let mut runner = EpisodeRunner::new(&spec, backend.name());
    let episode = runner
        .run(world.as_mut(), &mut controller, &sampler, &config)
        .map_err(|e| e.to_string())?;
    let written = write_outputs(args, &spec, &episode, human)?;
    print_summary(args, &episode, retargeted, &written)
}

/// The files `run` writes into `--out`.
const RUN_FILES: [&str; 5] = [
    "metrics.json",
    "trajectory.json",
    files::PICTURES[0],
    files::PICTURES[1],
    signbot_viz::EPISODE_HTML,
];

/// Checks `--out` before the episode: a bad one fails now, not after the simulation.
fn check_outputs(args: &RunArgs) -> Result<(), String> {
    let mut inputs = vec![Path::new(&args.embodiment)];
    inputs.extend(args.motion.as_deref());
    inputs.extend(args.smplx_model.path.as_deref());
    inputs.extend(args.policy.given());
    inputs.extend(args.policy_layout.as_deref());
    files::check_output_dir("--out", &args.out, &RUN_FILES, &inputs)
}

/// Writes metrics.json, and (unless asked not to) trajectory.json and the pictures; returns the
/// files written.
fn write_outputs(
    args: &RunArgs,
    spec: &EmbodimentSpec,
    episode: &Episode,
    human: Option<KeypointClip>,
) -> Result<Vec<PathBuf>, String> {
    let out = args.out.as_path();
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
            written.extend(episode_page(spec, t, out, None, human)?);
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

/// The episode as a 3-D web page, `episode.html` in `out`, with `text` in its caption (none for
/// an episode that ended before its first tick).
pub(crate) fn episode_page(
    spec: &EmbodimentSpec,
    trajectory: &signbot::control::episode::Trajectory,
    out: &Path,
    text: Option<String>,
    human: Option<KeypointClip>,
) -> Result<Option<PathBuf>, String> {
    if trajectory.time.is_empty() {
        return Ok(None);
    }
    let path = out.join(signbot_viz::EPISODE_HTML);
    let options = signbot_viz::PageOptions {
        text,
        human,
        ..signbot_viz::PageOptions::default()
    };
    signbot_viz::write_episode_page(spec, trajectory, &options, &path)
        .map_err(|e| format!("drawing the episode page: {e}"))?;
    Ok(Some(path))
}

fn json<T: serde::Serialize>(value: &T) -> String {
    serde_json::to_string_pretty(value).expect("reports always serialize")
}

fn print_summary(
    args: &RunArgs,
    episode: &Episode,
    retargeted: bool,
    written: &[PathBuf],
) -> Result<(), String> {
    let r = &episode.report;
    if args.json {
        stdoutln!(
            "{}",
            serde_json::to_string_pretty(r).expect("reports always serialize")
        );
        return Ok(());
    }
    let m = &r.metrics;
    stdoutln!(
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
    stdoutln!(
        "  {} ticks at {} Hz ({:.2} of {:.2} s), physics {} Hz, seed {}",
        r.ticks,
        r.control_hz,
        m.survival_time,
        r.duration,
        r.physics_hz,
        r.seed
    );
    stdoutln!(
        "  end: {}",
        serde_json::to_string(&r.end).expect("serializes")
    );
    stdoutln!(
        "  errors (mean squared): dof {:.5} rad², yaw {:.5} rad², lin vel {:.5} (m/s)², roll&pitch {:.5} rad²",
        m.dof_position_mse, m.yaw_mse, m.linear_velocity_mse, m.roll_pitch_mse
    );
    stdoutln!(
        "  cumulative reward {:.3}, survived {}",
        m.cumulative_reward,
        m.survived
    );
    let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    stdoutln!("  wrote {}", names.join(", "));
    Ok(())
}

/// The trained lower body's directory: the one given with `--policy`, which must hold one, else
/// the embodiment's default found by [`find_policy`] (`None` when there is none).
pub(crate) fn policy_dir(
    given: Option<&Path>,
    spec: &EmbodimentSpec,
) -> Result<Option<PathBuf>, String> {
    match given {
        Some(dir) if has_lower_body(dir) => Ok(Some(dir.to_path_buf())),
        Some(dir) => Err(format!(
            "--policy {}: {}; give a directory written by `signbot train --out`",
            dir.display(),
            if dir.is_dir() {
                format!("no {LOWER_BODY_FILE} in it")
            } else {
                "no such directory".to_owned()
            }
        )),
        None => Ok(find_policy(spec.name())),
    }
}

/// [`policy_dir`] for a command that cannot do without the policy: none found is an error.
pub(crate) fn required_policy_dir(
    given: Option<&Path>,
    spec: &EmbodimentSpec,
) -> Result<PathBuf, String> {
    policy_dir(given, spec)?.ok_or_else(|| no_policy(spec))
}

/// The error of a policy needed and not found.
fn no_policy(spec: &EmbodimentSpec) -> String {
    format!(
        "no trained policy for '{}' ({}); train one with `signbot train`, or give --policy DIR",
        spec.name(),
        searched_for_policies()
    )
}

/// Where [`find_policy`] looked, for people.
fn searched_for_policies() -> String {
    let places: Vec<String> = policy_search_path()
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    format!(
        "searched {POLICY_PATH_ENV} and beside this executable: {}",
        places.join(", ")
    )
}

/// Whether an embodiment has no joint-by-joint body map but arms to retarget by keypoints, as
/// `embodiment new` writes them.
fn inferred(spec: &EmbodimentSpec) -> bool {
    spec.body_retarget().is_none() && position::can_retarget(spec)
}

/// The lower body an embodiment runs with by default: its trained policy (legged, when one was
/// found), MPC (wheeled), the model-based ankle balance (legged without a policy and without a
/// body map: an embodiment inferred by `embodiment new`, which no policy was trained for), PD
/// stand (fixed base, or a mapped legged robot without a policy, as before).
fn default_lower(spec: &EmbodimentSpec, policy: Option<&Path>) -> LowerChoice {
    match spec.lower_body() {
        LowerBodyKind::Legged if policy.is_some() => LowerChoice::Ppo,
        LowerBodyKind::Legged if inferred(spec) => LowerChoice::AnkleBalance,
        LowerBodyKind::Wheeled => LowerChoice::Mpc,
        _ => LowerChoice::PdStand,
    }
}

/// The lower-body controller of a choice, or of the embodiment's default ([`default_lower`])
/// when there is none; a legged robot left on the PD stand for want of a policy says so on
/// stderr (a binary moved away from its `policies/` would otherwise stand stiffly unnoticed).
pub(crate) fn lower_body(
    choice: Option<LowerChoice>,
    spec: &EmbodimentSpec,
    policy: Option<&Path>,
) -> Result<Box<dyn LowerBodyController>, String> {
    // A policy found by name is trained for a mapped robot of that name (its stance, gains and
    // layout), not for one inferred from the URDF alone: an inferred embodiment takes a policy
    // only when one is given.
    let policy = if policy.is_none() && inferred(spec) {
        None
    } else {
        policy_dir(policy, spec)?
    };
    let choice = choice.unwrap_or_else(|| {
        let choice = default_lower(spec, policy.as_deref());
        if choice == LowerChoice::AnkleBalance {
            eprintln!(
                "notice: no trained policy for '{}'; it stands on the model-based ankle balance \
                 (--lower ankle-balance). Give --policy DIR to balance it with a policy",
                spec.name()
            );
        }
        if choice == LowerChoice::PdStand && spec.lower_body() == LowerBodyKind::Legged {
            eprintln!(
                "notice: no trained policy for '{}' ({}); its legs are held by the PD stand \
                 instead. Give --policy DIR, or set {POLICY_PATH_ENV} to a folder holding {}/, \
                 to balance it with a policy",
                spec.name(),
                searched_for_policies(),
                spec.name()
            );
        }
        choice
    });
    Ok(match choice {
        LowerChoice::PdStand => Box::new(PdStand::new(spec)),
        LowerChoice::WholeBody => Box::new(WholeBodyPd::new(spec)),
        LowerChoice::AnkleBalance => Box::new(AnkleBalance::new(spec).map_err(|e| e.to_string())?),
        LowerChoice::Mpc => Box::new(
            signbot_mpc::WheeledMpc::new(spec, signbot_mpc::MpcConfig::default())
                .map_err(|e| e.to_string())?,
        ),
        LowerChoice::Ppo => load_lower_body(&policy.ok_or_else(|| no_policy(spec))?, spec)?,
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

/// A trained lower body: a directory written by `signbot train`, or an ONNX actor with its
/// layout file (`--policy actor.onnx --policy-layout layout.toml`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum TrainedPolicy {
    /// `lower_body.json` and its policy file.
    Dir(PathBuf),
    /// An ONNX actor and the layout naming its observation and action joints.
    Onnx {
        /// The `.onnx` file.
        actor: PathBuf,
        /// The layout TOML.
        layout: PathBuf,
    },
}

impl std::fmt::Display for TrainedPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Dir(dir) => write!(f, "{}", dir.display()),
            Self::Onnx { actor, layout } => {
                write!(f, "{} (layout {})", actor.display(), layout.display())
            }
        }
    }
}

/// Whether `--policy` names an ONNX actor (by its `.onnx` extension).
fn is_onnx(policy: &Path) -> bool {
    policy
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("onnx"))
}

/// The ONNX actor of `--policy` with `--policy-layout`, or `None` when `--policy` is not an
/// ONNX file; a layout without an ONNX policy, or an ONNX policy without a layout, is an error.
fn onnx_policy(
    policy: Option<&Path>,
    layout: Option<&Path>,
) -> Result<Option<TrainedPolicy>, String> {
    match (policy, layout) {
        (Some(actor), Some(layout)) if is_onnx(actor) => Ok(Some(TrainedPolicy::Onnx {
            actor: actor.to_path_buf(),
            layout: layout.to_path_buf(),
        })),
        (Some(actor), None) if is_onnx(actor) => Err(format!(
            "--policy {} is an ONNX actor: give --policy-layout TOML naming the observation it \
             reads ([observation]) and the joints its actions drive ([actions])",
            actor.display()
        )),
        (_, Some(layout)) => Err(format!(
            "--policy-layout {} is the layout of an ONNX actor: give it with --policy ACTOR.onnx",
            layout.display()
        )),
        _ => Ok(None),
    }
}

/// [`required_policy_dir`] that also takes an ONNX actor with its layout.
pub(crate) fn required_policy(
    policy: Option<&Path>,
    layout: Option<&Path>,
    spec: &EmbodimentSpec,
) -> Result<TrainedPolicy, String> {
    match onnx_policy(policy, layout)? {
        Some(onnx) => Ok(onnx),
        None => required_policy_dir(policy, spec).map(TrainedPolicy::Dir),
    }
}

/// The lower body of a trained policy (see [`load_lower_body`] for a directory).
pub(crate) fn load_trained(
    policy: &TrainedPolicy,
    spec: &EmbodimentSpec,
) -> Result<Box<dyn LowerBodyController>, String> {
    match policy {
        TrainedPolicy::Dir(dir) => load_lower_body(dir, spec),
        TrainedPolicy::Onnx { actor, layout } => {
            let layout = signbot_onnx::PolicyLayout::read(layout).map_err(|e| e.to_string())?;
            let lower = layout
                .lower_body(actor, spec)
                .map_err(|e| format!("--policy {}: {e}", actor.display()))?;
            Ok(Box::new(lower))
        }
    }
}

/// [`lower_body`], or the ONNX actor of `--policy actor.onnx --policy-layout layout.toml`
/// (which is the trained lower body: `--lower ppo` or no `--lower`).
pub(crate) fn trained_or_chosen_lower_body(
    choice: Option<LowerChoice>,
    spec: &EmbodimentSpec,
    policy: Option<&Path>,
    layout: Option<&Path>,
) -> Result<Box<dyn LowerBodyController>, String> {
    match onnx_policy(policy, layout)? {
        Some(onnx) => match choice {
            None | Some(LowerChoice::Ppo) => load_trained(&onnx, spec),
            Some(other) => Err(format!(
                "--policy {onnx} is a trained lower body, and --lower {} another: give one of them",
                clap::ValueEnum::to_possible_value(&other)
                    .map_or_else(|| format!("{other:?}"), |v| v.get_name().to_owned())
            )),
        },
        None => lower_body(choice, spec, policy),
    }
}
