//! `signbot train`: PPO for a legged robot's lower body on simulated worlds (SignBot's setup:
//! rewards, pushes, randomization, observation noise), with a progress bar, checkpoints, a
//! training curve (CSV + PNG) and the policy file at the end.

use std::path::PathBuf;

use signbot_ppo::sim_env::LowerBase;

// The training itself needs the trainer (candle): in builds with the feature `train` only, so
// that running a policy builds without it (issue 22). The arguments stay, for `--help`.
#[cfg(feature = "train")]
mod ray;
#[cfg(feature = "train")]
mod training;

/// Sentences signed by the built-in lexicon for training (none of them is an evaluation
/// sentence).
pub(crate) const TRAINING_SENTENCES: &[&str] = &[
    "good morning, how are you?",
    "I want to buy water and bread, please",
    "yes, I have a card",
    "no, thank you, I do not need a bag",
    "where is the milk? I need help",
    "how much is the apple? it is two dollars",
    "my name is anna, nice to meet you",
    "do you pay with cash or card?",
    "see you tomorrow, have a good day",
    "I am happy to help you today, what do you need?",
];

/// What `train` was asked to do.
#[derive(Debug, clap::Args)]
pub(crate) struct TrainArgs {
    /// Embodiment: a built-in name or a manifest file (legged robots only).
    #[arg(long)]
    pub(crate) embodiment: String,
    /// Physics backend (MuJoCo is ~50× faster than rapier for this).
    #[arg(long, default_value = "mujoco")]
    pub(crate) backend: String,
    /// Output directory (the shipped policy lives in policies/<embodiment>).
    #[arg(long, value_name = "DIR")]
    pub(crate) out: PathBuf,
    /// PPO iterations (each: 24 steps of every environment, then 5 epochs × 4 minibatches);
    /// 0 with --resume exports the checkpoint's policy without training.
    #[arg(long, default_value_t = 1000)]
    pub(crate) iterations: u64,
    /// Environments stepped in parallel.
    #[arg(long, default_value_t = 32)]
    pub(crate) envs: usize,
    /// A motion to train on (a robot reference or a human clip); repeatable.
    #[arg(long = "motion", value_name = "PATH")]
    pub(crate) motions: Vec<PathBuf>,
    /// Also train on this many random smooth upper-body motions (12 s each).
    #[arg(long, default_value_t = 16)]
    pub(crate) random_motions: usize,
    /// Also train on this many built-in sentences signed by the lexicon (0 to 10; none is an
    /// evaluation sentence).
    // A range, not a silent `min`: asking for 50 used to train on 10 without a word.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(0..=TRAINING_SENTENCES.len() as u64))]
    pub(crate) signed_sentences: u64,
    /// What the actions are added to: the default pose (SignBot) or the ankle balance (a
    /// residual policy).
    #[arg(long, value_enum, default_value = "default-pose")]
    pub(crate) base: BaseChoice,
    /// Continue from a checkpoint (a `model_<iteration>` path written by an earlier run).
    #[arg(long, value_name = "CHECKPOINT")]
    pub(crate) resume: Option<PathBuf>,
    /// Seed of the networks, motions and environments.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Initial action standard deviation (SignBot: 1.0).
    #[arg(long, default_value_t = 1.0)]
    pub(crate) init_std: f32,
    /// Scale of the actor output layer's initial weights (default: 1, PyTorch's
    /// initialization, for --base default-pose; 0.01 for a residual policy, which then starts
    /// as its base).
    #[arg(long)]
    pub(crate) output_init_scale: Option<f32>,
    /// Entropy bonus coefficient (the 0.01; SignBot's code uses 0.005).
    #[arg(long, default_value_t = 0.01)]
    pub(crate) entropy_coef: f64,
    /// Train without domain randomization.
    #[arg(long)]
    pub(crate) no_randomize: bool,
    /// Train without pushes.
    #[arg(long)]
    pub(crate) no_pushes: bool,
    /// Write a checkpoint every this many iterations.
    #[arg(long, default_value_t = 100)]
    pub(crate) checkpoint_interval: u64,
    /// Print the final summary as JSON on stdout (the progress bar is hidden).
    #[arg(long)]
    pub(crate) json: bool,
    /// Run the rollout workers as Ray actors on this cluster: `auto` joins the cluster running
    /// on this machine or else starts a local one for the run; `HEAD:6379` or
    /// `ray://HEAD:10001` joins a remote one (every node needs ray and the signbot wheel, and
    /// must reach this machine's learner port). The same seed and --envs give the same
    /// training as without --ray.
    #[arg(long, value_name = "ADDRESS")]
    pub(crate) ray: Option<String>,
    /// Rollout workers with --ray; --envs is split evenly between them (it must divide).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u64).range(1..=4096))]
    pub(crate) ray_workers: u64,
    /// CPUs (and stepping threads) of each rollout worker with --ray.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub(crate) ray_cpus_per_worker: u64,
    /// Where the learner listens for its workers with --ray (default: 127.0.0.1 on a free port
    /// for `auto`, else every interface on a free port, announced as this machine's address
    /// towards the Ray head).
    #[arg(long, value_name = "HOST:PORT")]
    pub(crate) ray_listen: Option<String>,
    /// Seconds the workers may take to connect, and each of their replies (--ray).
    #[arg(long, default_value_t = 300.0)]
    pub(crate) ray_timeout: f64,
    /// The Python interpreter that runs the Ray driver (with ray and the signbot wheel).
    #[arg(long, default_value = "python3", value_name = "PATH")]
    pub(crate) python: String,
}

/// What a trained policy's actions are added to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum BaseChoice {
    /// q* = 0.25·a + q0 (SignBot).
    DefaultPose,
    /// q* = ankle balance + 0.25·a (residual).
    AnkleBalance,
}

impl From<BaseChoice> for LowerBase {
    fn from(choice: BaseChoice) -> Self {
        match choice {
            BaseChoice::DefaultPose => Self::DefaultPose,
            BaseChoice::AnkleBalance => Self::AnkleBalance,
        }
    }
}

/// `signbot train`.
pub(crate) fn run(args: &TrainArgs, plugins: &[PathBuf]) -> Result<(), String> {
    #[cfg(feature = "train")]
    return training::run(args, plugins);
    #[cfg(not(feature = "train"))]
    {
        let _ = (args, plugins);
        Err(crate::features::not_built("`signbot train`", "train"))
    }
}
