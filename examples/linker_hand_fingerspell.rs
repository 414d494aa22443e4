//! A word fingerspelled on the Linker hand.
//!
//! The word is spelled letter by letter with the built-in ASL manual alphabet (SMPL-X hand
//! motion), retargeted to the right Linker L20_8 hand by the vector method, and performed on a
//! physics backend: the hand is fixed to the world and the reference tracker drives its fingers.
//!
//! ```sh
//! cargo run --release --example linker_hand_fingerspell
//! cargo run --release --example linker_hand_fingerspell -- --word robot
//! scripts/with-mujoco.sh cargo run --release --example linker_hand_fingerspell -- --backend mujoco
//! ```

use std::process::ExitCode;

use clap::Parser;
use signbot::control::PdStand;
use signbot_cerebral::generate::LexiconGenerator;
use signbot_examples::{
    backend, describe, describe_files, exit_code, perform, retarget, save, CommonArgs, Error,
};

/// The Linker hand fingerspells a word (ASL manual alphabet).
#[derive(Debug, Parser)]
struct Args {
    /// The word to spell (letters and digits).
    #[arg(long, default_value = "signbot")]
    word: String,
    #[command(flatten)]
    common: CommonArgs,
}

fn main() -> ExitCode {
    exit_code(run(Args::parse()))
}

fn run(args: Args) -> Result<(), Error> {
    let spec = signbot_embodiment_linker_hand::right()?;
    let backend = backend(&args.common.backend)?;
    let generator = LexiconGenerator::builtin()?;
    let clip = generator.fingerspell(&args.word)?;
    args.common.say(format!(
        "[spell]     \"{}\": {:.2} s of fingerspelling ({} frames)",
        args.word,
        clip.duration(),
        clip.frames()
    ));
    let reference = retarget(&spec, &clip)?;
    args.common.say(format!(
        "[retarget]  {} frames, {} finger DoF",
        reference.frames(),
        reference.dof()
    ));
    // A fixed hand has no lower body: the PD stand holds nothing and the tracker drives all.
    let episode = perform(
        &spec,
        backend.as_ref(),
        reference,
        Box::new(PdStand::new(&spec)),
        args.common.seed,
    )?;
    args.common
        .say(format!("[perform]   {}", describe(&episode.report)));
    let saved = save(
        &args.common.out_dir("linker_hand_fingerspell"),
        &spec,
        &episode,
    )?;
    args.common
        .say(format!("[files]\n{}", describe_files(&saved)));
    if args.common.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "word": args.word, "report": episode.report,
                "animation": saved.animation, "tracking_plot": saved.tracking_plot, "page": saved.page,
            }))?
        );
    }
    Ok(())
}
