//! `signbot chat`: the closed loop of the paper — the user's signs (a motion file) or text →
//! translate → respond → generate signs → retarget → perform on an embodiment in a simulator —
//! printing each stage.

use std::path::{Path, PathBuf};

use signbot::cerebral::{Cerebral, CerebralError, Speaker, Utterance};
use signbot::control::episode::{EpisodeConfig, EpisodeRunner};
use signbot::control::{DecoupledController, ReferenceSampler};
use signbot::motion::io::{read_motion, write_clip, write_reference, NativeFormat};
use signbot::motion::HumanMotion;
use signbot::plugin::Plugin;
use signbot::sim::WorldSpec;
use signbot_cerebral::generate::pose_dictionary::PoseDictionary;
use signbot_cerebral::lexicon::Lexicon;
use signbot_cerebral::responder::{ChatCompletionsResponder, ChatConfig, Vocabulary};

use crate::{backends, embodiment_cmd, files, run_cmd};

/// What `chat` was asked to do.
#[derive(Debug, clap::Args)]
pub(crate) struct ChatArgs {
    /// Embodiment: a built-in name (h1, w1, ...) or a manifest file.
    #[arg(long, default_value = "h1")]
    pub(crate) embodiment: String,
    #[command(flatten)]
    pub(crate) backend: crate::BackendArg,
    /// The user's turn as text, e.g. "hello, what do you want to buy?".
    #[arg(long, conflicts_with = "motion")]
    pub(crate) text: Option<String>,
    /// The user's turn as a sign-motion file, translated first: an SMPL-X clip or a real
    /// signer's keypoints (pose-format `.pose`, MediaPipe holistic or OpenPose).
    #[arg(long, value_name = "PATH")]
    pub(crate) motion: Option<PathBuf>,
    /// The responder: cashier (offline, the paper's supermarket scenario), chat (an
    /// OpenAI-compatible LLM from SIGNBOT_LLM_BASE_URL / SIGNBOT_LLM_MODEL /
    /// SIGNBOT_LLM_API_KEY; DeepSeek-Chat by default), env (SIGNBOT_RESPONDER decides).
    #[arg(long, default_value = "cashier")]
    pub(crate) responder: String,
    /// A folder of real signers' recordings (pose-format `.pose` files with spoken-to-signed's
    /// `index.csv`): the reply is signed from its entries, fingerspelled from its letters for
    /// the other words, instead of by the lexicon's generator.
    #[arg(long, value_name = "DIR")]
    pub(crate) dictionary: Option<PathBuf>,
    /// The signed language of --dictionary entries (its index's `signed_language`; ISO 639-3).
    #[arg(long, default_value = "ase", requires = "dictionary")]
    pub(crate) signed_language: String,
    /// The spoken language of --dictionary entries (its index's `spoken_language`).
    #[arg(long, default_value = "en", requires = "dictionary")]
    pub(crate) spoken_language: String,
    /// A cerebral plugin library to use instead of the built-in stack.
    #[arg(long, value_name = "PATH")]
    pub(crate) cerebral: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) policy: crate::PolicyArg,
    /// Output directory for the reply's clip, reference, metrics and trajectory.
    #[arg(long, value_name = "DIR", default_value = "signbot-chat")]
    pub(crate) out: PathBuf,
    /// Seed of the episode (pushes, noise).
    #[arg(long, default_value_t = 123)]
    pub(crate) seed: u64,
    /// Print a JSON summary on stdout instead of the stages.
    #[arg(long)]
    pub(crate) json: bool,
}

/// The cerebral stack and its description; `--responder chat` on the built-in stack puts the
/// chat client in as its responder.
fn stack(args: &ChatArgs) -> Result<(Cerebral, String), String> {
    if args.cerebral.is_none() && args.responder == "chat" {
        // The built-in stack's chat client, built as the stack builds it (the lexicon's
        // vocabulary) and first, so that a bad configuration fails before the signs are
        // synthesized.
        let vocabulary = Vocabulary::from_words(Lexicon::builtin().vocabulary());
        let chat = ChatConfig::from_env()
            .and_then(|config| ChatCompletionsResponder::new(config, vocabulary))
            .map_err(|e| CerebralError::from(e).to_string())?;
        let config = serde_json::json!({ "responder": "fixed" });
        let mut cerebral =
            signbot_cerebral::stack::default_cerebral(&config).map_err(|e| e.to_string())?;
        cerebral.responder = Box::new(chat);
        return Ok((cerebral, "built-in (signbot-cerebral)".into()));
    }
    stack_of(args)
}

fn stack_of(args: &ChatArgs) -> Result<(Cerebral, String), String> {
    let config = serde_json::json!({ "responder": args.responder });
    match &args.cerebral {
        Some(path) => {
            let plugin = Plugin::load(path).map_err(|e| e.to_string())?;
            let c = plugin.cerebral(&config).map_err(|e| e.to_string())?;
            Ok((c, format!("plugin {}", path.display())))
        }
        None => signbot_cerebral::stack::default_cerebral(&config)
            .map(|c| (c, "built-in (signbot-cerebral)".into()))
            .map_err(|e| e.to_string()),
    }
}

/// The reply as sign motion: the generator's (SMPL-X), or real signers' recordings from the
/// dictionary folder (keypoints) with the glosses used.
fn reply_motion(
    args: &ChatArgs,
    cerebral: &mut Cerebral,
    reply: &str,
) -> Result<(HumanMotion, Option<Vec<String>>), String> {
    Ok(match &args.dictionary {
        Some(dir) => {
            let dictionary =
                PoseDictionary::open(dir, &args.signed_language, &args.spoken_language)
                    .map_err(|e| e.to_string())?;
            let signed = dictionary
                .sign(reply)
                .map_err(|e| format!("signing the reply from {}: {e}", dir.display()))?;
            (HumanMotion::Keypoints(signed.clip), Some(signed.glosses))
        }
        None => (
            HumanMotion::Smplx(
                cerebral
                    .generator
                    .generate(reply)
                    .map_err(|e| format!("signing the reply: {e}"))?,
            ),
            None,
        ),
    })
}

/// The files `chat` writes into `--out`.
const CHAT_FILES: [&str; 7] = [
    "reply_clip.json",
    "reply_reference.json",
    "metrics.json",
    "trajectory.json",
    files::PICTURES[0],
    files::PICTURES[1],
    signbot_viz::EPISODE_HTML,
];

/// Checks `--out` before the conversation: a bad one fails now, not after the episode.
fn check_outputs(args: &ChatArgs) -> Result<(), String> {
    let mut inputs = vec![Path::new(&args.embodiment)];
    inputs.extend(args.motion.as_deref());
    inputs.extend(args.cerebral.as_deref());
    files::check_output_dir("--out", &args.out, &CHAT_FILES, &inputs)
}

pub(crate) fn run(args: &ChatArgs, plugins: &[PathBuf]) -> Result<(), String> {
    check_outputs(args)?;
    let spec = embodiment_cmd::load(plugins, &args.embodiment)?;
    let backend = backends::resolve(&args.backend.name, plugins)?;
    let (mut cerebral, source) = stack(args)?;
    let say = |stage: &str, text: &str| {
        if !args.json {
            stdoutln!("[{stage}] {text}");
        }
    };
    say("cerebral", &source);
    // 1. What the user said.
    let user = match (args.text.as_deref(), args.motion.as_deref()) {
        (Some(t), None) => {
            say("user (text)", t);
            t.to_owned()
        }
        (None, Some(m)) => {
            // Any human motion: an SMPL-X clip or a real signer's keypoints (.pose); the
            // translator reads the motion, not a label the file may carry.
            let unlabeled = read_motion(m).map_err(|e| e.to_string())?.without_text();
            let t = cerebral
                .translator
                .translate_motion(&unlabeled)
                .map_err(|e| format!("translating {}: {e}", m.display()))?;
            say("user (signs, translated)", &t);
            t
        }
        _ => {
            return Err(
                "give the user's turn as --text or as a sign --motion file (one of them)".into(),
            )
        }
    };
    // 2. The reply.
    let conversation = [Utterance {
        speaker: Speaker::User,
        text: user.clone(),
    }];
    let reply = cerebral
        .responder
        .respond(&conversation)
        .map_err(|e| format!("responding: {e}"))?;
    if let Some(notice) = cerebral.responder.last_reply_notice() {
        eprintln!("notice: {notice}");
    }
    say("robot (reply)", &reply);
    // 3. Signs for the reply: the generator's (SMPL-X), or real signers' recordings from a
    // dictionary folder (keypoints).
    let started = std::time::Instant::now();
    let (motion, glosses) = reply_motion(args, &mut cerebral, &reply)?;
    say(
        "generate",
        &format!(
            "{} frames at {} fps ({:.2} s of signing{}) in {:.0} ms",
            motion.frames(),
            motion.fps(),
            (motion.frames() - 1) as f64 / motion.fps(),
            glosses.as_ref().map_or(String::new(), |g| format!(
                ", real signers: {}",
                g.join(" ")
            )),
            started.elapsed().as_secs_f64() * 1e3
        ),
    );
    // 4. Retarget.
    let reference = run_cmd::retarget_motion(&spec, &motion)
        .map_err(|e| format!("retargeting the reply: {e}"))?;
    say(
        "retarget",
        &format!(
            "{} frames at {} Hz, {} DoF for {}",
            reference.frames(),
            reference.fps,
            reference.dof(),
            spec.name()
        ),
    );
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    let clip_file = match &motion {
        HumanMotion::Smplx(clip) => {
            write_clip(args.out.join("reply_clip.json"), clip, NativeFormat::Json)
                .map_err(|e| e.to_string())?;
            "reply_clip.json, "
        }
        // Keypoints have no signbot file format of their own: the reference is what is kept.
        HumanMotion::Keypoints(_) => "",
    };
    write_reference(
        args.out.join("reply_reference.json"),
        &reference,
        NativeFormat::Json,
    )
    .map_err(|e| e.to_string())?;
    // 5. Perform.
    let sampler = ReferenceSampler::for_embodiment(reference, &spec).map_err(|e| e.to_string())?;
    let lower = run_cmd::lower_body(None, &spec, args.policy.given())?;
    let mut controller =
        DecoupledController::with_reference_tracker(&spec, lower).map_err(|e| e.to_string())?;
    let mut config = EpisodeConfig::for_embodiment(&spec).map_err(|e| e.to_string())?;
    config.seed = args.seed;
    let mut world = backend
        .create_world(&WorldSpec::for_embodiment(&spec).with_seed(args.seed))
        .map_err(|e| e.to_string())?;
    let episode = EpisodeRunner::new(&spec, backend.name())
        .run(world.as_mut(), &mut controller, &sampler, &config)
        .map_err(|e| e.to_string())?;
    let r = &episode.report;
    files::write_atomically(
        &args.out.join("metrics.json"),
        &serde_json::to_string_pretty(r).expect("serializes"),
    )?;
    let mut pictures = Vec::new();
    if let Some(t) = &episode.trajectory {
        files::write_atomically(
            &args.out.join("trajectory.json"),
            &serde_json::to_string_pretty(t).expect("serializes"),
        )?;
        pictures = run_cmd::pictures(&spec, t, &args.out)?;
        let text = Some(reply.clone());
        pictures.extend(run_cmd::episode_page(&spec, t, &args.out, text, None)?);
    }
    let m = &r.metrics;
    say(
        "perform",
        &format!(
            "{} on {} with {}: {} ({:.2} s), dof error {:.5} rad², roll&pitch {:.5} rad², reward {:.2}",
            spec.name(), backend.name(), r.lower_body,
            if m.survived { "completed".to_owned() } else { format!("ended early: {}", r.end) },
            m.survival_time, m.dof_position_mse, m.roll_pitch_mse, m.cumulative_reward
        ),
    );
    say(
        "files",
        &format!(
            "{} ({clip_file}reply_reference.json, metrics.json, trajectory.json{})",
            args.out.display(),
            if pictures.is_empty() {
                ""
            } else {
                ", episode.gif, tracking_error.png, episode.html"
            }
        ),
    );
    if args.json {
        stdoutln!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "cerebral": source, "user": user, "reply": reply,
                "clip_frames": motion.frames(), "clip_fps": motion.fps(),
                "dictionary_glosses": glosses, "report": r,
            }))
            .expect("serializes")
        );
    }
    Ok(())
}
