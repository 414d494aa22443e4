//! What signbot's examples share: the command-line options every example takes, the physics
//! backend by name, one performance of a robot reference under the decoupled controller, and the
//! files written afterwards (metrics, trajectory, the animation and the tracking-error plot).
//!
//! The examples themselves (`h1_sign.rs`, `w1_cashier.rs`, `linker_hand_fingerspell.rs` beside
//! this crate's manifest) show the SDK's pipeline step by step: text → signs (the cerebral
//! stack) → retargeting → the controller → the simulator → pictures.

#![warn(missing_docs)]

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use signbot::control::episode::{Episode, EpisodeConfig, EpisodeReport, EpisodeRunner};
use signbot::control::{DecoupledController, LowerBodyController, ReferenceSampler};
use signbot::embodiment::EmbodimentSpec;
use signbot::motion::{RobotReference, SmplxClip};
use signbot::sim::{PhysicsBackend, WorldSpec};

/// The customer's side of the paper's supermarket checkout dialogue (the W1 cashier example
/// and the soak test both play it).
pub const CHECKOUT_CUSTOMER: &[&str] = &[
    "hello",
    "I want two milk and bread",
    "no, that is all",
    "no, thank you",
    "card",
    "goodbye",
];

/// Any error of an example, shown to the user as one line.
pub type Error = Box<dyn std::error::Error + Send + Sync>;

/// The options every example takes.
#[derive(Debug, Clone, clap::Args)]
pub struct CommonArgs {
    /// Physics backend: rapier (embedded, the default) or mujoco (needs MuJoCo 3.17.0: run the
    /// example through scripts/with-mujoco.sh, see the README).
    #[arg(long, default_value = "rapier")]
    pub backend: String,
    /// Folder for the results: metrics.json, trajectory.json, episode.gif, tracking_error.png.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Seed of the simulation (noise, pushes when enabled).
    #[arg(long, default_value_t = 123)]
    pub seed: u64,
    /// Print the results as one JSON document instead of text.
    #[arg(long)]
    pub json: bool,
}

impl CommonArgs {
    /// Prints a line for people (nothing with `--json`, whose one document is stdout's only
    /// content).
    pub fn say(&self, line: impl std::fmt::Display) {
        if !self.json {
            println!("{line}");
        }
    }

    /// The output folder: the one given, else `signbot-out/<example>`.
    pub fn out_dir(&self, example: &str) -> PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| Path::new("signbot-out").join(example))
    }
}

/// A physics backend by name: `rapier` or `mujoco`.
pub fn backend(name: &str) -> Result<Box<dyn PhysicsBackend>, Error> {
    match name {
        "rapier" => Ok(Box::new(signbot_backend_rapier::RapierBackend)),
        "mujoco" => {
            // A build without MuJoCo says how to get it, before any work is done.
            signbot_backend_mujoco::availability()?;
            Ok(Box::new(signbot_backend_mujoco::MujocoBackend))
        }
        other => Err(format!("unknown backend {other:?}: use rapier or mujoco").into()),
    }
}

/// The shipped policy of an embodiment: the one `signbot` would use
/// ([`signbot_ppo::lower_body::find_policy`]: SIGNBOT_POLICY_PATH, else the `policies/` a
/// checkout's `target/<profile>/examples/` reaches), else the repository's `policies/<name>`
/// (the examples run from a checkout; this keeps them working with a CARGO_TARGET_DIR outside it).
pub fn shipped_policy_dir(embodiment: &str) -> PathBuf {
    signbot_ppo::lower_body::find_policy(embodiment).unwrap_or_else(|| {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("..")
            .join(signbot_ppo::lower_body::POLICIES_DIR)
            .join(embodiment)
    })
}

/// Retargets a human sign clip to the embodiment: body by the dual T-pose method with IK, hands
/// by the vector method (when the clip's hand poses are absolute).
pub fn retarget(spec: &EmbodimentSpec, clip: &SmplxClip) -> Result<RobotReference, Error> {
    Ok(signbot::retarget::retarget_clip(spec, clip)?)
}

/// Performs a robot reference on a backend: the Ruckig reference tracker drives the upper body,
/// `lower` the rest; the episode runs to the end of the reference (or a fall) with its
/// trajectory recorded.
pub fn perform(
    spec: &EmbodimentSpec,
    backend: &dyn PhysicsBackend,
    reference: RobotReference,
    lower: Box<dyn LowerBodyController>,
    seed: u64,
) -> Result<Episode, Error> {
    let sampler = ReferenceSampler::for_embodiment(reference, spec)?;
    let mut controller = DecoupledController::with_reference_tracker(spec, lower)?;
    let mut config = EpisodeConfig::for_embodiment(spec)?;
    config.seed = seed;
    let mut world = backend.create_world(&WorldSpec::for_embodiment(spec).with_seed(seed))?;
    let episode = EpisodeRunner::new(spec, backend.name()).run(
        world.as_mut(),
        &mut controller,
        &sampler,
        &config,
    )?;
    Ok(episode)
}

/// The files one performance was saved to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Saved {
    /// The episode's report (the paper's tracking errors, reward, survival).
    pub metrics: PathBuf,
    /// Every tick: joint positions, targets, base pose, robot and reference keypoints.
    pub trajectory: PathBuf,
    /// The animation: the robot with its keypoints beside the reference's, front and side.
    pub animation: PathBuf,
    /// Tracking error over time.
    pub tracking_plot: PathBuf,
    /// The episode in 3-D in a browser: one self-contained page (`episode.html`).
    pub page: PathBuf,
}

/// Writes an episode's metrics, trajectory and pictures into `dir` (created if missing), each
/// file atomically.
pub fn save(dir: &Path, spec: &EmbodimentSpec, episode: &Episode) -> Result<Saved, Error> {
    save_with(dir, spec, episode, &signbot_viz::PageOptions::default())
}

/// When each gloss of a text signed by the lexicon is signed \[s\], for the episode page's
/// caption: a sign by its gloss, a fingerspelled word as `FS-` and its letters.
pub fn gloss_spans(
    stitched: &signbot_cerebral::synth::stitch::Stitched,
    plan: &[signbot_cerebral::generate::Planned],
) -> Vec<signbot_viz::GlossSpan> {
    use signbot_cerebral::generate::PlanKind;
    let fps = stitched.clip.fps;
    let glosses = plan.iter().filter_map(|p| match &p.kind {
        PlanKind::Sign(g) => Some(g.clone()),
        PlanKind::Spelled(units) => Some(format!("FS-{}", units.join("").to_uppercase())),
        PlanKind::Unmatched => None,
    });
    // One stitched part per signed or spelled token, in order.
    glosses
        .zip(&stitched.segments)
        .map(|(gloss, &(start, end))| signbot_viz::GlossSpan {
            start: start as f64 / fps,
            end: end as f64 / fps,
            gloss,
        })
        .collect()
}

/// [`save`] with the episode page's options (its caption's text and glosses).
pub fn save_with(
    dir: &Path,
    spec: &EmbodimentSpec,
    episode: &Episode,
    options: &signbot_viz::PageOptions,
) -> Result<Saved, Error> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let write = |name: &str, text: String| -> Result<PathBuf, Error> {
        let path = dir.join(name);
        signbot::fs::write_atomically(&path, text.as_bytes())
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        Ok(path)
    };
    let metrics = write(
        "metrics.json",
        serde_json::to_string_pretty(&episode.report)?,
    )?;
    let trajectory = episode
        .trajectory
        .as_ref()
        .ok_or("the episode kept no trajectory")?;
    let trajectory_path = write("trajectory.json", serde_json::to_string(trajectory)?)?;
    let pictures = signbot_viz::write_episode_pictures(spec, trajectory, dir)?;
    let page = dir.join(signbot_viz::EPISODE_HTML);
    signbot_viz::write_episode_page(spec, trajectory, options, &page)?;
    Ok(Saved {
        metrics,
        trajectory: trajectory_path,
        animation: pictures.animation,
        tracking_plot: pictures.tracking_error,
        page,
    })
}

/// A few lines on how the performance went, for people.
pub fn describe(report: &EpisodeReport) -> String {
    let m = &report.metrics;
    let end = if m.survived {
        "completed".to_owned()
    } else {
        format!(
            "ended early at {:.2} s: {}",
            m.survival_time,
            serde_json::to_string(&report.end).unwrap_or_default()
        )
    };
    format!(
        "{} on {} (upper body: reference tracker, lower body: {}): {end}, {:.2} s of motion\n  \
         tracking errors (mean squared): joints {:.5} rad², yaw {:.5} rad², linear velocity \
         {:.5} (m/s)², roll&pitch {:.5} rad²\n  cumulative reward {:.2}",
        report.embodiment,
        report.backend,
        report.lower_body,
        report.duration,
        m.dof_position_mse,
        m.yaw_mse,
        m.linear_velocity_mse,
        m.roll_pitch_mse,
        m.cumulative_reward
    )
}

/// The files, for people.
pub fn describe_files(saved: &Saved) -> String {
    format!(
        "  animation      {}\n  3-D page       {}\n  tracking plot  {}\n  metrics        {}\n  trajectory     {}",
        saved.animation.display(),
        saved.page.display(),
        saved.tracking_plot.display(),
        saved.metrics.display(),
        saved.trajectory.display()
    )
}

/// A timer for "what took how long" lines.
#[derive(Debug)]
pub struct Stage(Instant);

impl Stage {
    /// Starts timing.
    pub fn start() -> Self {
        Self(Instant::now())
    }

    /// Milliseconds since the start.
    pub fn ms(&self) -> f64 {
        self.0.elapsed().as_secs_f64() * 1e3
    }
}

/// Runs an example's body: an error is printed as one line on stderr and the exit code is 1.
pub fn exit_code(result: Result<(), Error>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
