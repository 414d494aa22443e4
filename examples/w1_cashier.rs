//! The SignBot paper's supermarket-cashier scenario on the wheeled DexForce W1.
//!
//! A customer's turns (text here; `signbot chat --motion` reads signs) go to the offline
//! scripted cashier responder; each reply is signed by the built-in ASL lexicon, retargeted to
//! W1 and performed on a physics backend while model predictive control holds the wheeled base
//! against the reaction of the signing arms. Every turn's metrics are printed and drawn.
//!
//! ```sh
//! cargo run --release --example w1_cashier
//! cargo run --release --example w1_cashier -- --turn "hi" --turn "how much is the apple?"
//! scripts/with-mujoco.sh cargo run --release --example w1_cashier -- --backend mujoco
//! ```

use std::process::ExitCode;

use clap::Parser;
use signbot::cerebral::{Generator, Responder, Speaker, Utterance};
use signbot_cerebral::generate::LexiconGenerator;
use signbot_cerebral::responder::ScriptedResponder;
use signbot_examples::{
    backend, describe, describe_files, exit_code, perform, retarget, save, CommonArgs, Error,
    CHECKOUT_CUSTOMER,
};
use signbot_mpc::{MpcConfig, WheeledMpc};

/// W1 as the paper's supermarket cashier: the scripted responder answers, W1 signs each reply
/// with MPC holding its wheeled base.
#[derive(Debug, Parser)]
struct Args {
    /// A customer turn (repeatable; default: the paper-style checkout dialogue).
    #[arg(long = "turn")]
    turns: Vec<String>,
    #[command(flatten)]
    common: CommonArgs,
}

fn main() -> ExitCode {
    exit_code(run(Args::parse()))
}

fn run(args: Args) -> Result<(), Error> {
    let spec = signbot_embodiment_w1::spec()?;
    let backend = backend(&args.common.backend)?;
    let mut cashier = ScriptedResponder::cashier();
    let mut generator = LexiconGenerator::builtin()?;
    let turns: Vec<String> = if args.turns.is_empty() {
        CHECKOUT_CUSTOMER.iter().map(|s| s.to_string()).collect()
    } else {
        args.turns.clone()
    };
    let out = args.common.out_dir("w1_cashier");
    let mut conversation: Vec<Utterance> = Vec::new();
    let mut results = Vec::new();
    for (i, turn) in turns.iter().enumerate() {
        conversation.push(Utterance {
            speaker: Speaker::User,
            text: turn.clone(),
        });
        let reply = cashier.respond(&conversation)?;
        conversation.push(Utterance {
            speaker: Speaker::Robot,
            text: reply.clone(),
        });
        args.common
            .say(format!("\n[customer] {turn}\n[W1]       {reply}"));
        // The reply in signs, on W1, with MPC under the arms.
        let clip = generator.generate(&reply)?;
        let reference = retarget(&spec, &clip)?;
        let mpc = WheeledMpc::new(&spec, MpcConfig::default())?;
        let episode = perform(
            &spec,
            backend.as_ref(),
            reference,
            Box::new(mpc),
            args.common.seed,
        )?;
        let base_drift = base_drift(&episode);
        args.common.say(format!(
            "  {}\n  base held within {:.2} mm of where it started",
            describe(&episode.report).replace('\n', "\n  "),
            base_drift * 1e3
        ));
        let saved = save(&out.join(format!("turn_{}", i + 1)), &spec, &episode)?;
        args.common.say(describe_files(&saved));
        results.push(serde_json::json!({
            "customer": turn, "reply": reply, "report": episode.report,
            "base_drift_m": base_drift, "animation": saved.animation,
            "tracking_plot": saved.tracking_plot, "page": saved.page,
        }));
    }
    if args.common.json {
        println!("{}", serde_json::to_string_pretty(&results)?);
    }
    Ok(())
}

/// The largest horizontal distance of the base from its first position [m].
fn base_drift(episode: &signbot::control::episode::Episode) -> f64 {
    let Some(t) = &episode.trajectory else {
        return 0.0;
    };
    let p = &t.base_position;
    if p.len() < 3 {
        return 0.0;
    }
    p.chunks_exact(3)
        .map(|b| ((b[0] - p[0]).powi(2) + (b[1] - p[1]).powi(2)).sqrt())
        .fold(0.0, f64::max)
}
