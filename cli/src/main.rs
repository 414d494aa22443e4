//! `signbot`: the command-line front end of the SDK.
// The argument doc comments are clap's --help text, written for a terminal: `<embodiment>` there
// is a placeholder, not an HTML tag.
#![allow(rustdoc::invalid_html_tags)]
// Output goes through `stdout!`/`stdoutln!` (see `write_stdout`), which a closed pipe does not
// turn into a panic.
#![deny(clippy::print_stdout)]

use std::io::IsTerminal as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::OnceLock;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

/// `print!` to stdout through [`write_stdout`]: a closed stdout is no panic.
macro_rules! stdout {
    ($($arg:tt)*) => {
        $crate::write_stdout(format_args!($($arg)*))
    };
}

/// `println!` to stdout through [`write_stdout`]: a closed stdout is no panic.
macro_rules! stdoutln {
    () => {
        $crate::write_stdout(format_args!("\n"))
    };
    ($($arg:tt)*) => {
        $crate::write_stdout(format_args!("{}\n", format_args!($($arg)*)))
    };
}

mod backends;
mod builtin;
mod chat_cmd;
mod conformance_cmd;
mod embodiment_cmd;
mod eval_cmd;
mod features;
mod files;
mod legibility;
mod metrics_cmd;
mod model_info;
mod plugins_cmd;
mod retarget_cmd;
mod run_cmd;
mod train_cmd;
mod translate_cmd;
mod view_cmd;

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
  signbot chat --motion letter.pose           # a real signer's keypoints (pose-format)
  SIGNBOT_LLM_API_KEY=... signbot chat --responder chat --text \"how are you?\"";

const TRANSLATE_EXAMPLES: &str = "\
Examples:
  signbot translate --motion letter.pose      # a real signer (MediaPipe holistic keypoints)
  signbot translate --motion word.pose --fingerspelling   # the manual alphabet only
  signbot translate --motion signs.json --json";

const TRAIN_EXAMPLES: &str = "\
Examples:
  signbot train --embodiment h1 --out my_policy/                  # MuJoCo, 1000 iterations
  signbot train --embodiment h1 --backend rapier --out quick/ --iterations 10 --envs 4 --json
  signbot train --embodiment h1 --out my_policy/ --resume my_policy/model_500 --iterations 500
  signbot train --embodiment h1 --out my_policy/ --envs 64 --ray auto --ray-workers 2   # rollouts on Ray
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
  signbot retarget --embodiment linker_hand --motion letter.pose --out hand_ref.sbm --json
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
    Model(model_info::ModelArgs),
    /// Robots: list the built-ins, check a manifest, start a manifest for a new robot.
    #[command(subcommand)]
    Embodiment(embodiment_cmd::EmbodimentCommand),
    /// Plugin libraries: list those found or inspect one.
    ///
    /// Backends, embodiments and cerebral stacks can be shared libraries; `list` shows each
    /// one's name, kind, version, ABI and path, `inspect` loads one and describes it.
    #[command(subcommand)]
    Plugins(plugins_cmd::PluginsCommand),
    /// Check physics backends against the conformance suite (pass/fail per case).
    ///
    /// Physical cases with analytic or SDK-computed reference values, run on each backend in
    /// its own process (a backend that aborts fails its cases, not the suite); with
    /// --embodiment, also per-robot cases. Prints a pass/fail table per backend.
    #[command(after_help = CONFORMANCE_EXAMPLES)]
    Conformance(conformance_cmd::ConformanceArgs),
    /// Turn human sign motion into robot references, one clip or a batch.
    ///
    /// Reads AMASS .npz, SignAvatars .pkl, SOKE folders of per-frame .pkl, signbot's
    /// .json/.sbm clips and real signers' pose-format .pose keypoints; the body is retargeted
    /// by the dual T-pose method with IK refinement (keypoints: IK on the arm keypoints), the
    /// hands by the vector method. One clip gives one --out file; several clips or a folder
    /// of clips give one reference each in the --out directory.
    #[command(after_help = RETARGET_EXAMPLES)]
    Retarget(retarget_cmd::RetargetArgs),
    /// Perform a motion on a simulated robot and measure how well it tracks it (one episode).
    ///
    /// The embodiment on a physics backend follows the motion under the decoupled controller
    /// (reference tracker for the upper body, the chosen lower-body controller); writes
    /// metrics.json (the paper's tracking errors, reward, survival) and trajectory.json into
    /// --out.
    #[command(after_help = RUN_EXAMPLES)]
    Run(run_cmd::RunArgs),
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
    Train(train_cmd::TrainArgs),
    /// Reproduce the paper's Table I: SignBot's controller against the baselines.
    ///
    /// SignBot (PPO lower body + reference tracker) against the PD-stand and
    /// whole-body-tracking baselines (and the model-based ankle balance), on signed sentences of
    /// three difficulties, seeds 123, 321, 1, with SignBot's pushes, on each backend; a
    /// progress bar on stderr counts the episodes. Writes table.md and results.json into --out.
    #[command(after_help = EVAL_EXAMPLES)]
    Eval(eval_cmd::EvalArgs),
    /// Hold one conversation turn: the robot answers the user in sign language (start here).
    ///
    /// The closed loop: the user's turn (text, or a sign-motion file that is translated) → the
    /// responder's reply → signs generated for it → retargeted → performed on the embodiment in
    /// a simulator; prints each stage and writes the reply's clip, reference, metrics and
    /// trajectory into --out.
    #[command(after_help = CHAT_EXAMPLES)]
    Chat(chat_cmd::ChatArgs),
    /// Read sign motion as text: the lexicon translator on a clip or a real signer's keypoints.
    ///
    /// Reads an SMPL-X clip or a pose-format .pose file (MediaPipe holistic or OpenPose
    /// keypoints of a real signer) and prints what it signs; --json adds the glosses and the
    /// translator's confidence.
    #[command(after_help = TRANSLATE_EXAMPLES)]
    Translate(translate_cmd::TranslateArgs),
    /// Open a recorded episode in 3-D: trajectory.json → one self-contained episode.html.
    ///
    /// The robot drawn from its URDF shapes at every recorded tick (fingers included), the
    /// reference keypoints and a ghost of the reference pose, a timeline, camera presets and the
    /// tracking-error plots; the page opens offline in a browser (three.js is inlined).
    #[command(
        after_help = "Examples:\n  signbot view out/trajectory.json --embodiment h1 --out episode.html\n  signbot view out/trajectory.json --reference hello.sbm --out hello.html"
    )]
    View(view_cmd::ViewArgs),
    /// The child side of `conformance` (one backend); prints a JSON report.
    #[command(hide = true)]
    ConformanceWorker(conformance_cmd::WorkerArgs),
}

/// `--backend` of the commands that perform one episode (`run`, `chat`).
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct BackendArg {
    /// Physics backend: rapier, mujoco, reference, a plugin's name or a plugin's path.
    #[arg(long = "backend", value_name = "BACKEND", default_value = "rapier")]
    pub(crate) name: String,
}

/// `--policy` of the commands that balance a legged robot with a trained lower body (`run`,
/// `eval`, `chat`); [`run_cmd::policy_dir`] says what happens without it.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct PolicyArg {
    /// Directory of a trained lower-body policy (lower_body.json + policy file) for legged
    /// robots (default: found on SIGNBOT_POLICY_PATH, else policies/<embodiment> beside this
    /// executable or up to 3 directories above it).
    #[arg(long = "policy", value_name = "DIR")]
    pub(crate) dir: Option<PathBuf>,
}

impl PolicyArg {
    /// The directory given, if any.
    pub(crate) fn given(&self) -> Option<&std::path::Path> {
        self.dir.as_deref()
    }
}

/// The first error writing to stdout (later output is dropped).
static STDOUT_ERROR: OnceLock<std::io::Error> = OnceLock::new();

/// Writes to stdout, for [`stdout!`] and [`stdoutln!`]. `println!` panics when stdout is closed
/// (`signbot embodiment check h1 --json | head`); here the first failed write is kept, later
/// output dropped, and the command carries on to the end (its files are still written). [`main`]
/// then exits quietly with status 0 when the reader closed the pipe (`head` had its lines), and
/// with an error for any other failure (a full disk behind `> file`).
pub(crate) fn write_stdout(text: std::fmt::Arguments<'_>) {
    use std::io::Write as _;
    if STDOUT_ERROR.get().is_none() {
        if let Err(e) = std::io::stdout().lock().write_fmt(text) {
            let _ = STDOUT_ERROR.set(e);
        }
    }
}

/// The exit status: the command's failure, else stdout's (a closed pipe is not one).
fn exit_code(result: Result<(), String>) -> ExitCode {
    use std::io::Write as _;
    // What a `stdout!` left without a newline is still buffered.
    if let Err(e) = std::io::stdout().lock().flush() {
        let _ = STDOUT_ERROR.set(e);
    }
    if let Err(message) = result {
        eprintln!("error: {message}");
        return ExitCode::FAILURE;
    }
    match STDOUT_ERROR.get() {
        Some(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            eprintln!("error: cannot write to stdout: {e}");
            ExitCode::FAILURE
        }
        _ => ExitCode::SUCCESS,
    }
}

/// candle's CPU kernels run on a pool of `CANDLE_NUM_THREADS` threads (default: one per core)
/// that spin while they wait; beside the environments' own threads on a loaded 2-core machine
/// they made whole PPO iterations 2.6–3.5× slower (issue 22: `env_vs_physics`, 8 envs, load 6:
/// 140–194 against 54–55 env steps/s). Training gets one candle thread unless the user sets it.
fn default_candle_threads(command: &Command) {
    if matches!(command, Command::Train(_)) && std::env::var_os("CANDLE_NUM_THREADS").is_none() {
        // Before any thread of this process exists: nothing reads the environment concurrently.
        std::env::set_var("CANDLE_NUM_THREADS", "1");
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    default_candle_threads(&cli.command);
    let plugins = &cli.plugins;
    exit_code(match &cli.command {
        Command::Model(args) => model_info::run(args),
        Command::Embodiment(command) => embodiment_cmd::run(command, plugins),
        Command::Plugins(command) => plugins_cmd::run(command, plugins),
        Command::Conformance(args) => conformance_cmd::run(args, plugins),
        Command::Retarget(args) => retarget_cmd::run(args, plugins),
        Command::Run(args) => run_cmd::run(args, plugins),
        Command::Metrics(command) => metrics_cmd::run(command),
        Command::Train(args) => train_cmd::run(args, plugins),
        Command::Eval(args) => eval_cmd::run(args, plugins),
        Command::Chat(args) => chat_cmd::run(args, plugins),
        Command::Translate(args) => translate_cmd::run(args),
        Command::View(args) => view_cmd::run(args, plugins),

        Command::ConformanceWorker(args) => conformance_cmd::worker(args, plugins),
    })
}
