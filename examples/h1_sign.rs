//! H1 signs a sentence in simulation.
//!
//! text → the built-in ASL lexicon signs it (SMPL-X motion) → retargeted to the Unitree H1 with
//! wrists and Linker hands (55 DoF) → performed on a physics backend by SignBot's decoupled
//! controller: the shipped PPO policy keeps the legs balanced while the Ruckig reference tracker
//! drives the arms and hands → the tracking metrics are printed and the performance is drawn.
//!
//! ```sh
//! cargo run --release --example h1_sign
//! cargo run --release --example h1_sign -- --text "thank you, see you tomorrow"
//! scripts/with-mujoco.sh cargo run --release --example h1_sign -- --backend mujoco
//! ```

use std::process::ExitCode;

use clap::Parser;
use signbot_cerebral::generate::LexiconGenerator;
use signbot_examples::{
    backend, describe, describe_files, exit_code, gloss_spans, perform, retarget, save_with,
    shipped_policy_dir, CommonArgs, Error, Stage,
};

/// H1 signs a sentence in simulation (PPO lower body, reference tracker upper body) and draws it.
#[derive(Debug, Parser)]
struct Args {
    /// What H1 signs (English; words without a sign are fingerspelled).
    #[arg(long, default_value = "hello, nice to meet you")]
    text: String,
    /// Folder of a trained lower-body policy (default: the shipped policies/h1).
    #[arg(long)]
    policy: Option<std::path::PathBuf>,
    #[command(flatten)]
    common: CommonArgs,
}

fn main() -> ExitCode {
    exit_code(run(Args::parse()))
}

fn run(args: Args) -> Result<(), Error> {
    let spec = signbot_embodiment_h1::spec()?;
    let backend = backend(&args.common.backend)?;

    // 1. Text → sign motion (SMPL-X), from the built-in lexicon.
    let t = Stage::start();
    let generator = LexiconGenerator::builtin()?;
    let (stitched, plan) = generator.generate_stitched(&args.text)?;
    let glosses = gloss_spans(&stitched, &plan);
    let clip = stitched.clip;
    args.common.say(format!(
        "[signs]     \"{}\": {:.2} s of ASL ({} frames) in {:.0} ms",
        args.text,
        clip.duration(),
        clip.frames(),
        t.ms()
    ));

    // 2. Human motion → H1 joint reference.
    let t = Stage::start();
    let reference = retarget(&spec, &clip)?;
    args.common.say(format!(
        "[retarget]  {} frames, {} DoF for H1 in {:.0} ms",
        reference.frames(),
        reference.dof(),
        t.ms()
    ));

    // 3. Perform it: PPO lower body (the shipped policy) + Ruckig tracker upper body.
    let t = Stage::start();
    let policy = args
        .policy
        .clone()
        .unwrap_or_else(|| shipped_policy_dir("h1"));
    let lower = signbot_ppo::load_lower_body(&policy, &spec)?;
    let episode = perform(&spec, backend.as_ref(), reference, lower, args.common.seed)?;
    args.common.say(format!(
        "[perform]   {}\n  simulated in {:.1} s",
        describe(&episode.report),
        t.ms() / 1e3
    ));

    // 4. Metrics, trajectory and pictures.
    let out = args.common.out_dir("h1_sign");
    let page = signbot_viz::PageOptions {
        text: Some(args.text.clone()),
        glosses,
        ..signbot_viz::PageOptions::default()
    };
    let saved = save_with(&out, &spec, &episode, &page)?;
    args.common
        .say(format!("[files]\n{}", describe_files(&saved)));
    if args.common.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "text": args.text,
                "report": episode.report,
                "files": {
                    "animation": saved.animation, "tracking_plot": saved.tracking_plot, "page": saved.page,
                    "metrics": saved.metrics, "trajectory": saved.trajectory,
                },
            }))?
        );
    }
    Ok(())
}
