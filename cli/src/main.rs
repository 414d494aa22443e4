//! `signbot`: the command-line front end of the SDK.
// The argument doc comments are clap's --help text, written for a terminal: `<embodiment>` there
// is a placeholder, not an HTML tag.
#![allow(rustdoc::invalid_html_tags)]

use std::io::IsTerminal as _;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

mod backends;
mod builtin;
mod chat_cmd;
mod conformance_cmd;
mod embodiment_cmd;
mod eval_cmd;
mod files;
mod metrics_cmd;
mod model_info;
mod plugins_cmd;
mod retarget_cmd;
mod run_cmd;
mod train_cmd;

/// A progress bar on stderr, hidden when `quiet` (`--json`) or when stderr is not a terminal.
pub(crate) fn progress_bar(len: u64, template: &str, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(template)
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar
}

const ABOUT: &str = "signbot: humanoid robots that hold a sign-language conversation \
(start with `signbot chat --embodiment h1 --text \"hello\"`)";

const LONG_ABOUT: &str = "\
signbot: humanoid robots that hold a sign-language conversation with deaf and hard-of-hearing
people (after the SignBot paper). It retargets human sign motion to a robot, performs it on a
physics simulator under a balancing lower-body controller, and translates, answers and signs back.

First steps:
  signbot chat --embodiment h1 --text \"hello\"   the whole loop on the built-in H1 robot
  cargo run --release --example h1_sign          the SDK's example (also w1_cashier,
                                                 linker_hand_fingerspell), from a checkout
  signbot embodiment list                        the robots built in
  signbot <COMMAND> --help                       what a command does, with examples

Every command that reports takes --json (one JSON document on stdout; progress bars and
warnings go to stderr).";

const RUN_EXAMPLES: &str = "\
Examples:
  signbot retarget --embodiment h1 --motion clip.npz --out h1_ref.sbm
  signbot run --embodiment h1 --motion h1_ref.sbm                 # PPO lower body, rapier
  signbot run --embodiment h1 --backend mujoco --motion clip.npz --pushes --json
  signbot run --embodiment w1 --motion clip.npz --out w1_run/     # MPC holds the wheeled base";

const CHAT_EXAMPLES: &str = "\
Examples:
  signbot chat --embodiment h1 --text \"hello\"
  signbot chat --embodiment h1 --text \"hello, what do you want to buy?\" --json
  signbot chat --embodiment w1 --backend mujoco --text \"thank you, goodbye\"
  signbot chat --motion signs.json            # the user's signs, translated first
  SIGNBOT_LLM_API_KEY=... signbot chat --responder chat --text \"how are you?\"";

const TRAIN_EXAMPLES: &str = "\
Examples:
  signbot train --embodiment h1 --out my_policy/                  # MuJoCo, 1000 iterations
  signbot train --embodiment h1 --backend rapier --out quick/ --iterations 10 --envs 4 --json
  signbot train --embodiment h1 --out my_policy/ --resume my_policy/model_500 --iterations 500
  signbot run --embodiment h1 --motion clip.npz --policy my_policy/   # use the result";

const EVAL_EXAMPLES: &str = "\
Examples:
  signbot eval --embodiment h1                                    # rapier and MuJoCo
  signbot eval --embodiment h1 --backend rapier --seed 1 --sentences 2 --json
  signbot eval --embodiment h1 --policy my_policy/ --out my_eval/ --randomize";

const RETARGET_EXAMPLES: &str = "\
Examples:
  signbot retarget --embodiment h1 --motion clip.npz --out h1_ref.sbm
  signbot retarget --embodiment h1 --motion clip.npz --out h1_ref.json --json
  signbot retarget --embodiment h1 --motion soke_clip/ --soke-fps 24 --out h1_ref.sbm
  signbot retarget --embodiment h1 --motion clips/ --out refs/ --no-hands   # a batch
  signbot retarget --embodiment w1 --motion a.npz --motion b.pkl --out refs/ --format json

A folder given to --motion is one clip when it is a SOKE folder of per-frame pickles, else a
batch of the clips in it (.npz, .pkl, .json, .sbm files and SOKE sub-folders). In a batch --out
is a directory, each clip becomes <stem>.sbm (or .json with --format json), a progress bar
shows on stderr, and a clip that fails is named while the others are still written (the
exit status is then non-zero).";

const CONFORMANCE_EXAMPLES: &str = "\
Examples:
  signbot conformance --backend reference
  signbot conformance --backend rapier --backend mujoco --embodiment h1 --markdown table.md
  signbot conformance --backend mujoco --embodiment h1 --json report.json
  signbot conformance --backend path/to/libmy_backend.so --json -      # JSON on stdout

The exit status is non-zero when any case of any backend fails.";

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

const METRICS_EXAMPLES: &str = "\
Examples:
  signbot metrics text --hyp hyp.txt --ref ref.txt --convention sacrebleu
  signbot metrics motion --pred generated.json --ref ground_truth.npz --json
  signbot metrics conventions";

/// The command line of the signbot SDK.
#[derive(Debug, Parser)]
#[command(version, about = ABOUT, long_about = LONG_ABOUT)]
struct Cli {
    /// Load a plugin library (backend, embodiment or cerebral stack) besides those found on
    /// SIGNBOT_PLUGIN_PATH and beside this executable; repeatable.
    #[arg(
        long = "plugin",
        value_name = "PATH",
        global = true,
        display_order = 900
    )]
    plugins: Vec<PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// What the SDK makes of a bare URDF: DoFs, limits, mass, centre of mass, gravity torques.
    ///
    /// Loads a robot from a URDF file, validates it and prints its degrees of freedom in the
    /// canonical order, its mass properties and the gravity torques at the neutral pose.
    #[command(
        after_help = "Examples:\n  signbot model robot.urdf\n  signbot model hand.urdf --fixed-base --json"
    )]
    Model {
        /// Path of the URDF file.
        urdf: PathBuf,
        /// Attach the root link to the world instead of giving the robot a floating base.
        #[arg(long)]
        fixed_base: bool,
        /// Print a JSON report on stdout instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Robots: list the built-ins, check a manifest, start a manifest for a new robot.
    #[command(subcommand)]
    Embodiment(EmbodimentCommand),
    /// Plugin libraries: list those found or inspect one.
    ///
    /// Backends, embodiments and cerebral stacks can be shared libraries; `list` shows each
    /// one's name, kind, version, ABI and path, `inspect` loads one and describes it.
    #[command(subcommand)]
    Plugins(PluginsCommand),
    /// Check physics backends against the conformance suite (pass/fail per case).
    ///
    /// Physical cases with analytic or SDK-computed reference values, run on each backend in
    /// its own process (a backend that aborts fails its cases, not the suite); with
    /// --embodiment, also per-robot cases. Prints a pass/fail table per backend.
    #[command(after_help = CONFORMANCE_EXAMPLES)]
    Conformance {
        /// A backend: a built-in name (reference, rapier, mujoco), a plugin's name, or a plugin
        /// library's path; repeatable.
        #[arg(long = "backend", value_name = "BACKEND", required = true)]
        backends: Vec<String>,
        /// Also run the per-robot cases for this embodiment (a name or a manifest); repeatable.
        #[arg(long = "embodiment", value_name = "EMBODIMENT")]
        embodiments: Vec<String>,
        /// Write every backend's report as one JSON document to FILE; `-` prints it on stdout
        /// instead of the text report.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Write a markdown table comparing the backends case by case to FILE.
        #[arg(long, value_name = "FILE")]
        markdown: Option<PathBuf>,
    },
    /// Turn human sign motion (SMPL-X clips) into robot references, one clip or a batch.
    ///
    /// Reads AMASS .npz, SignAvatars .pkl, SOKE folders of per-frame .pkl and signbot's
    /// .json/.sbm clips; the body is retargeted by the dual T-pose method with IK refinement,
    /// the hands by the vector method. One clip gives one --out file; several clips or a folder
    /// of clips give one reference each in the --out directory.
    #[command(after_help = RETARGET_EXAMPLES)]
    Retarget {
        /// Embodiment: a built-in name (h1, w1, linker_hand, ...) or a manifest file.
        #[arg(long)]
        embodiment: String,
        /// A clip file, a SOKE folder (one clip) or a folder of clips (a batch); repeatable
        /// (several clips are a batch).
        #[arg(long = "motion", value_name = "PATH", required = true)]
        motions: Vec<PathBuf>,
        /// The reference file to write (one clip: `.json` is JSON, anything else binary), or
        /// the directory to write `<stem>.sbm`/`.json` into (a batch).
        #[arg(long, value_name = "PATH")]
        out: PathBuf,
        /// Format of the written references (default: binary in a batch; for one clip, from
        /// the --out extension).
        #[arg(long, value_enum)]
        format: Option<retarget_cmd::FormatChoice>,
        /// Frame rate of SOKE folders, which carry none (How2Sign 24, Phoenix-2014T 25).
        #[arg(long, value_name = "FPS")]
        soke_fps: Option<f64>,
        /// Let the root follow the human pelvis (default: a fixed stance, as SignBot).
        #[arg(long)]
        follow_root: bool,
        /// Retarget the body only (needed for clips whose hands are relative to the mean hand).
        #[arg(long)]
        no_hands: bool,
        /// Skip the IK refinement (pure rotation transfer; faster, less accurate).
        #[arg(long)]
        no_ik: bool,
        /// Print a JSON summary on stdout (one document, a batch included) instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Perform a motion on a simulated robot and measure how well it tracks it (one episode).
    ///
    /// The embodiment on a physics backend follows the motion under the decoupled controller
    /// (reference tracker for the upper body, the chosen lower-body controller); writes
    /// metrics.json (the paper's tracking errors, reward, survival) and trajectory.json into
    /// --out.
    #[command(after_help = RUN_EXAMPLES)]
    Run {
        /// Embodiment: a built-in name (h1, w1, ...) or a manifest file.
        #[arg(long)]
        embodiment: String,
        /// Physics backend: rapier, mujoco, reference, a plugin's name or a plugin's path.
        #[arg(long, default_value = "rapier")]
        backend: String,
        /// A robot reference (from `signbot retarget`) or a human SMPL-X clip (retargeted first).
        #[arg(long, value_name = "PATH")]
        motion: PathBuf,
        /// Lower-body controller (default: by embodiment — ppo for legged robots with a shipped
        /// policy, mpc for wheeled ones, pd-stand otherwise).
        #[arg(long, value_enum)]
        lower: Option<run_cmd::LowerChoice>,
        /// Directory of a trained policy (lower_body.json + policy file) for `--lower ppo`
        /// (default: the shipped policies/<embodiment>).
        #[arg(long, value_name = "DIR")]
        policy: Option<PathBuf>,
        /// Output directory for metrics.json and trajectory.json.
        #[arg(long, value_name = "DIR", default_value = "signbot-run")]
        out: PathBuf,
        /// Seed of pushes, randomization and noise (the paper's: 123, 321, 1).
        #[arg(long, default_value_t = 123)]
        seed: u64,
        /// Episode length in seconds (default: the rest of the motion).
        #[arg(long, value_name = "SECONDS")]
        duration: Option<f64>,
        /// Start this many seconds into the motion.
        #[arg(long, value_name = "SECONDS", default_value_t = 0.0)]
        start_time: f64,
        /// Control rate in Hz (default: the embodiment's, 50 for H1; it must divide the
        /// physics rate).
        #[arg(long, value_name = "HZ")]
        control_hz: Option<f64>,
        /// Physics rate in Hz (default: the embodiment's, 200 for H1).
        #[arg(long, value_name = "HZ")]
        physics_hz: Option<f64>,
        /// Start in the reference's first pose instead of the default pose (SignBot's
        /// initialisation).
        #[arg(long)]
        start_from_reference: bool,
        /// Push the robot as SignBot's training does (every 8 s, up to 0.3 m/s).
        #[arg(long)]
        pushes: bool,
        /// Randomize the dynamics as SignBot's training does (friction, masses, gains, gravity).
        #[arg(long)]
        randomize: bool,
        /// Do not write trajectory.json.
        #[arg(long)]
        no_trajectory: bool,
        /// Do not draw episode.gif (robot against reference keypoints) and tracking_error.png.
        #[arg(long)]
        no_pictures: bool,
        /// Print the metrics as JSON on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Score translations (BLEU, ROUGE-L) and generated motion (DTW-JPE, DTW-PA-JPE).
    ///
    /// BLEU-1..4 and ROUGE-L of translations under a named convention; DTW-JPE and DTW-PA-JPE
    /// of generated motion against a reference.
    #[command(subcommand, after_help = METRICS_EXAMPLES)]
    Metrics(metrics_cmd::MetricsCommand),
    /// Train a legged robot's lower-body (balance) policy with PPO.
    ///
    /// SignBot's rewards, pushes, domain randomization and observation noise, with the upper
    /// body on the reference tracker; a progress bar on stderr shows the mean episode reward.
    /// Writes checkpoints, training.csv, reward.png, policy.safetensors and lower_body.json into
    /// --out.
    #[command(after_help = TRAIN_EXAMPLES)]
    Train {
        /// Embodiment: a built-in name or a manifest file (legged robots only).
        #[arg(long)]
        embodiment: String,
        /// Physics backend (MuJoCo is ~50× faster than rapier for this).
        #[arg(long, default_value = "mujoco")]
        backend: String,
        /// Output directory (the shipped policy lives in policies/<embodiment>).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// PPO iterations (each: 24 steps of every environment, then 5 epochs × 4 minibatches);
        /// 0 with --resume exports the checkpoint's policy without training.
        #[arg(long, default_value_t = 1000)]
        iterations: u64,
        /// Environments stepped in parallel.
        #[arg(long, default_value_t = 32)]
        envs: usize,
        /// A motion to train on (a robot reference or a human clip); repeatable.
        #[arg(long = "motion", value_name = "PATH")]
        motions: Vec<PathBuf>,
        /// Also train on this many random smooth upper-body motions (12 s each).
        #[arg(long, default_value_t = 16)]
        random_motions: usize,
        /// Also train on this many built-in sentences signed by the lexicon (at most 10; none
        /// is an evaluation sentence).
        #[arg(long, default_value_t = 10)]
        signed_sentences: usize,
        /// What the actions are added to: the default pose (SignBot) or the ankle balance (a
        /// residual policy).
        #[arg(long, value_enum, default_value = "default-pose")]
        base: BaseChoice,
        /// Continue from a checkpoint (a `model_<iteration>` path written by an earlier run).
        #[arg(long, value_name = "CHECKPOINT")]
        resume: Option<PathBuf>,
        /// Seed of the networks, motions and environments.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Initial action standard deviation (SignBot: 1.0).
        #[arg(long, default_value_t = 1.0)]
        init_std: f32,
        /// Scale of the actor output layer's initial weights (default: 1, PyTorch's
        /// initialization, for --base default-pose; 0.01 for a residual policy, which then starts
        /// as its base).
        #[arg(long)]
        output_init_scale: Option<f32>,
        /// Entropy bonus coefficient (the 0.01; SignBot's code uses 0.005).
        #[arg(long, default_value_t = 0.01)]
        entropy_coef: f64,
        /// Train without domain randomization.
        #[arg(long)]
        no_randomize: bool,
        /// Train without pushes.
        #[arg(long)]
        no_pushes: bool,
        /// Write a checkpoint every this many iterations.
        #[arg(long, default_value_t = 100)]
        checkpoint_interval: u64,
        /// Print the final summary as JSON on stdout (the progress bar is hidden).
        #[arg(long)]
        json: bool,
    },
    /// Reproduce the paper's Table I: SignBot's controller against the baselines.
    ///
    /// SignBot (PPO lower body + reference tracker) against the PD-stand and
    /// whole-body-tracking baselines (and the model-based ankle balance), on signed sentences of
    /// three difficulties, seeds 123, 321, 1, with SignBot's pushes, on each backend; a
    /// progress bar on stderr counts the episodes. Writes table.md and results.json into --out.
    #[command(after_help = EVAL_EXAMPLES)]
    Eval {
        /// Embodiment: a built-in name or a manifest file (legged, with a trained policy).
        #[arg(long, default_value = "h1")]
        embodiment: String,
        /// A backend to evaluate on; repeatable.
        #[arg(long = "backend", value_name = "BACKEND", default_values_t = ["rapier".to_string(), "mujoco".to_string()])]
        backends: Vec<String>,
        /// Directory of the trained policy (default: the shipped policies/<embodiment>).
        #[arg(long, value_name = "DIR")]
        policy: Option<PathBuf>,
        /// Output directory for table.md and results.json.
        #[arg(long, value_name = "DIR", default_value = "signbot-eval")]
        out: PathBuf,
        /// A seed (the paper's: 123, 321, 1); repeatable.
        #[arg(long = "seed", default_values_t = signbot::control::episode::EVALUATION_SEEDS)]
        seeds: Vec<u64>,
        /// How many of the built-in sentences (two per difficulty, easy first; at most 6).
        #[arg(long, default_value_t = 6)]
        sentences: usize,
        /// Evaluate without SignBot's pushes.
        #[arg(long)]
        no_pushes: bool,
        /// With SignBot's domain randomization (friction, masses, gains, gravity), drawn per seed.
        #[arg(long)]
        randomize: bool,
        /// Print the table's rows as a JSON array on stdout (results.json holds everything).
        #[arg(long)]
        json: bool,
    },
    /// Hold one conversation turn: the robot answers the user in sign language (start here).
    ///
    /// The closed loop: the user's turn (text, or a sign-motion file that is translated) → the
    /// responder's reply → signs generated for it → retargeted → performed on the embodiment in
    /// a simulator; prints each stage and writes the reply's clip, reference, metrics and
    /// trajectory into --out.
    #[command(after_help = CHAT_EXAMPLES)]
    Chat {
        /// Embodiment: a built-in name (h1, w1, ...) or a manifest file.
        #[arg(long, default_value = "h1")]
        embodiment: String,
        /// Physics backend: rapier, mujoco, reference, a plugin's name or a plugin's path.
        #[arg(long, default_value = "rapier")]
        backend: String,
        /// The user's turn as text, e.g. "hello, what do you want to buy?".
        #[arg(long, conflicts_with = "motion")]
        text: Option<String>,
        /// The user's turn as a sign-motion file (an SMPL-X clip), translated first.
        #[arg(long, value_name = "PATH")]
        motion: Option<PathBuf>,
        /// The responder: cashier (offline, the paper's supermarket scenario), chat (an
        /// OpenAI-compatible LLM from SIGNBOT_LLM_BASE_URL / SIGNBOT_LLM_MODEL /
        /// SIGNBOT_LLM_API_KEY; DeepSeek-Chat by default), env (SIGNBOT_RESPONDER decides).
        #[arg(long, default_value = "cashier")]
        responder: String,
        /// A cerebral plugin library to use instead of the built-in stack.
        #[arg(long, value_name = "PATH")]
        cerebral: Option<PathBuf>,
        /// Directory of a trained lower-body policy for legged robots (default: the shipped
        /// policies/<embodiment>).
        #[arg(long, value_name = "DIR")]
        policy: Option<PathBuf>,
        /// Output directory for the reply's clip, reference, metrics and trajectory.
        #[arg(long, value_name = "DIR", default_value = "signbot-chat")]
        out: PathBuf,
        /// Seed of the episode (pushes, noise).
        #[arg(long, default_value_t = 123)]
        seed: u64,
        /// Print a JSON summary on stdout instead of the stages.
        #[arg(long)]
        json: bool,
    },
    /// The child side of `conformance` (one backend); prints a JSON report.
    #[command(hide = true)]
    ConformanceWorker {
        /// The backend to run the suite on.
        #[arg(long)]
        backend: String,
        /// The embodiments whose per-robot cases to run.
        #[arg(long = "embodiment")]
        embodiments: Vec<String>,
    },
}

/// What a trained policy's actions are added to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum BaseChoice {
    /// q* = 0.25·a + q0 (SignBot).
    DefaultPose,
    /// q* = ankle balance + 0.25·a (residual).
    AnkleBalance,
}

#[derive(Debug, Subcommand)]
enum PluginsCommand {
    /// List the plugins given with --plugin, on SIGNBOT_PLUGIN_PATH and beside this executable.
    #[command(
        after_help = "Examples:\n  signbot plugins list\n  SIGNBOT_PLUGIN_PATH=plugins/ signbot plugins list --json"
    )]
    List {
        /// Print JSON on stdout instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Load one plugin library, check it, and describe it.
    #[command(
        after_help = "Examples:\n  signbot plugins inspect target/release/libsignbot_backend_rapier_plugin.so --json"
    )]
    Inspect {
        /// The shared library (.so, .dylib, .dll).
        path: PathBuf,
        /// Print JSON on stdout instead of text.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Debug, Subcommand)]
enum EmbodimentCommand {
    /// List the built-in embodiments (and those of plugins).
    #[command(
        after_help = "Examples:\n  signbot embodiment list\n  signbot embodiment list --json"
    )]
    List {
        /// Print JSON on stdout instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Validate a robot (a built-in name or a manifest) and summarize it.
    ///
    /// Lists every problem of a manifest at once; for a valid one prints the DoF per group, the
    /// total mass, the standing height and the centre of mass at the default pose.
    #[command(after_help = EMBODIMENT_CHECK_EXAMPLES)]
    Check {
        /// A built-in name (see `signbot embodiment list`) or the path of a manifest (.toml).
        embodiment: String,
        /// Print JSON on stdout instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Start a manifest for your robot from its URDF.
    ///
    /// Writes `<name>.toml` with joint groups guessed from the joint names and TODOs for what
    /// only you know (gains, default pose, keypoints); fill them in, then run
    /// `signbot embodiment check` on it.
    #[command(after_help = EMBODIMENT_NEW_EXAMPLES)]
    New {
        /// The robot's URDF.
        #[arg(long, value_name = "PATH")]
        urdf: PathBuf,
        /// Directory to write `<name>.toml` into (created if missing).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Embodiment name (default: the URDF's robot name).
        #[arg(long)]
        name: Option<String>,
        /// The robot is bolted to the world (a hand, an arm) instead of free-floating.
        #[arg(long)]
        fixed_base: bool,
        /// Overwrite an existing manifest.
        #[arg(long)]
        force: bool,
        /// Print what was written as JSON on stdout.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Model {
            urdf,
            fixed_base,
            json,
        } => model_info::run(&urdf, fixed_base, json),
        Command::Embodiment(EmbodimentCommand::List { json }) => {
            embodiment_cmd::list(&cli.plugins, json)
        }
        Command::Embodiment(EmbodimentCommand::Check { embodiment, json }) => {
            embodiment_cmd::check(&cli.plugins, &embodiment, json)
        }
        Command::Plugins(PluginsCommand::List { json }) => plugins_cmd::list(&cli.plugins, json),
        Command::Conformance {
            backends,
            embodiments,
            json,
            markdown,
        } => conformance_cmd::run(
            &backends,
            &embodiments,
            json.as_deref(),
            markdown.as_deref(),
            &cli.plugins,
        ),
        Command::Retarget {
            embodiment,
            motions,
            out,
            format,
            soke_fps,
            follow_root,
            no_hands,
            no_ik,
            json,
        } => retarget_cmd::run(
            &retarget_cmd::RetargetArgs {
                embodiment: &embodiment,
                motions: &motions,
                out: &out,
                format,
                soke_fps,
                follow_root,
                no_hands,
                no_ik,
                json,
            },
            &cli.plugins,
        ),
        Command::Run {
            embodiment,
            backend,
            motion,
            lower,
            policy,
            out,
            seed,
            duration,
            start_time,
            control_hz,
            physics_hz,
            start_from_reference,
            pushes,
            randomize,
            no_trajectory,
            no_pictures,
            json,
        } => run_cmd::run(
            &run_cmd::RunArgs {
                embodiment: &embodiment,
                backend: &backend,
                motion: &motion,
                lower,
                policy: policy.as_deref(),
                out: &out,
                seed,
                duration,
                start_time,
                control_hz,
                physics_hz,
                start_from_reference,
                pushes,
                randomize,
                no_trajectory,
                no_pictures,
                json,
            },
            &cli.plugins,
        ),
        Command::Metrics(command) => metrics_cmd::run(command),
        Command::Train {
            embodiment,
            backend,
            out,
            iterations,
            envs,
            motions,
            random_motions,
            signed_sentences,
            base,
            resume,
            seed,
            init_std,
            output_init_scale,
            entropy_coef,
            no_randomize,
            no_pushes,
            checkpoint_interval,
            json,
        } => train_cmd::run(
            &train_cmd::TrainArgs {
                embodiment: &embodiment,
                backend: &backend,
                out: &out,
                iterations,
                envs,
                motions: &motions,
                random_motions,
                signed_sentences,
                base: match base {
                    BaseChoice::DefaultPose => signbot_ppo::sim_env::LowerBase::DefaultPose,
                    BaseChoice::AnkleBalance => signbot_ppo::sim_env::LowerBase::AnkleBalance,
                },
                resume: resume.as_deref(),
                seed,
                init_std,
                output_init_scale,
                entropy_coef,
                no_randomize,
                no_pushes,
                checkpoint_interval,
                json,
            },
            &cli.plugins,
        ),
        Command::Eval {
            embodiment,
            backends,
            policy,
            out,
            seeds,
            sentences,
            no_pushes,
            randomize,
            json,
        } => eval_cmd::run(
            &eval_cmd::EvalArgs {
                embodiment: &embodiment,
                backends: &backends,
                policy: policy.as_deref(),
                out: &out,
                seeds: &seeds,
                sentences,
                no_pushes,
                randomize,
                json,
            },
            &cli.plugins,
        ),
        Command::Chat {
            embodiment,
            backend,
            text,
            motion,
            responder,
            cerebral,
            policy,
            out,
            seed,
            json,
        } => chat_cmd::run(
            &chat_cmd::ChatArgs {
                embodiment: &embodiment,
                backend: &backend,
                text: text.as_deref(),
                motion: motion.as_deref(),
                responder: &responder,
                cerebral: cerebral.as_deref(),
                policy: policy.as_deref(),
                out: &out,
                seed,
                json,
            },
            &cli.plugins,
        ),
        Command::ConformanceWorker {
            backend,
            embodiments,
        } => conformance_cmd::worker(&backend, &embodiments, &cli.plugins),
        Command::Plugins(PluginsCommand::Inspect { path, json }) => {
            plugins_cmd::inspect(&path, json)
        }
        Command::Embodiment(EmbodimentCommand::New {
            urdf,
            out,
            name,
            fixed_base,
            force,
            json,
        }) => embodiment_cmd::new(&urdf, &out, name.as_deref(), fixed_base, force, json),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
