//! A soak test: chat turns and episodes in one process, on the embedded default (rapier), for a
//! given time, with the process's memory measured every interval. A long-running robot (a
//! cashier signing all day) must not grow: the run fails when the resident memory at the end is
//! more than `--max-growth-mb` above what it was after the first interval (the warm-up: the
//! lexicon, the translator's templates and the first worlds are built by then).
//!
//! Each turn is the paper's closed loop: the customer's line is signed by the lexicon, read back
//! by the translator, answered by the scripted cashier, the reply signed, retargeted and
//! performed on W1 under MPC; every third turn H1 also performs the reply under the shipped PPO
//! policy. Nothing is written to disk.
//!
//! ```sh
//! cargo run --release --example soak -- --minutes 30 --json
//! ```

use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::Parser;
use signbot::cerebral::{Generator, Responder, Speaker, Translator, Utterance};
use signbot_cerebral::generate::{LexiconGenerator, SignBank};
use signbot_cerebral::responder::ScriptedResponder;
use signbot_cerebral::translate::LexiconTranslator;
use signbot_examples::{
    backend, exit_code, perform, retarget, shipped_policy_dir, Error, CHECKOUT_CUSTOMER,
};
use signbot_mpc::{MpcConfig, WheeledMpc};

/// Chat turns and episodes in one process, memory measured as it runs.
#[derive(Debug, Parser)]
struct Args {
    /// How long to run [min].
    #[arg(long, default_value_t = 30.0)]
    minutes: f64,
    /// Memory sample interval [s].
    #[arg(long, default_value_t = 60.0)]
    interval: f64,
    /// Allowed growth of the resident memory from the first sample to the last [MiB].
    #[arg(long, default_value_t = 64.0)]
    max_growth_mb: f64,
    /// Print the samples as one JSON document.
    #[arg(long)]
    json: bool,
}

fn main() -> ExitCode {
    exit_code(run(Args::parse()))
}

/// The process's resident and peak resident memory [MiB] (Linux `/proc/self/status`).
fn memory_mb() -> Result<(f64, f64), Error> {
    let status = std::fs::read_to_string("/proc/self/status")
        .map_err(|e| format!("cannot read /proc/self/status (the soak test needs Linux): {e}"))?;
    let field = |name: &str| -> Result<f64, Error> {
        let line = status
            .lines()
            .find(|l| l.starts_with(name))
            .ok_or_else(|| format!("/proc/self/status has no {name}"))?;
        let kb: f64 = line
            .trim_start_matches(name)
            .trim()
            .trim_end_matches("kB")
            .trim()
            .parse()
            .map_err(|e| format!("/proc/self/status {name}: {e}"))?;
        Ok(kb / 1024.0)
    };
    Ok((field("VmRSS:")?, field("VmHWM:")?))
}

/// One memory sample.
#[derive(Debug)]
struct Sample {
    seconds: f64,
    turns: usize,
    episodes: usize,
    rss_mb: f64,
    peak_rss_mb: f64,
}

fn run(args: Args) -> Result<(), Error> {
    if !(args.minutes > 0.0 && args.minutes.is_finite() && args.interval > 0.0) {
        return Err("--minutes and --interval must be positive".into());
    }
    let w1 = signbot_embodiment_w1::spec()?;
    let h1 = signbot_embodiment_h1::spec()?;
    let policy = shipped_policy_dir("h1");
    let rapier = backend("rapier")?;
    let bank = std::sync::Arc::new(SignBank::builtin()?);
    let mut generator = LexiconGenerator::new(bank.clone());
    let mut translator = LexiconTranslator::new(bank)?;
    let mut cashier = ScriptedResponder::cashier();
    let mut conversation: Vec<Utterance> = Vec::new();

    let start = Instant::now();
    let end = Duration::from_secs_f64(args.minutes * 60.0);
    let interval = Duration::from_secs_f64(args.interval);
    let mut next_sample = interval;
    let mut samples = Vec::new();
    let (mut turns, mut episodes) = (0usize, 0usize);
    while start.elapsed() < end {
        let line = CHECKOUT_CUSTOMER[turns % CHECKOUT_CUSTOMER.len()];
        // The customer signs; the robot reads the signs, answers and signs back.
        let mut signed = generator.generate(line)?;
        signed.text = None;
        let read = translator.translate(&signed)?;
        conversation.push(Utterance {
            speaker: Speaker::User,
            text: read,
        });
        let reply = cashier.respond(&conversation)?;
        conversation.push(Utterance {
            speaker: Speaker::Robot,
            text: reply.clone(),
        });
        // A conversation that never ends keeps its last turns only, as a chat front end does.
        if conversation.len() > 2 * CHECKOUT_CUSTOMER.len() {
            conversation.drain(..2);
        }
        let clip = generator.generate(&reply)?;
        let mpc = WheeledMpc::new(&w1, MpcConfig::default())?;
        perform(
            &w1,
            rapier.as_ref(),
            retarget(&w1, &clip)?,
            Box::new(mpc),
            7,
        )?;
        episodes += 1;
        if turns % 3 == 2 {
            let lower = signbot_ppo::load_lower_body(&policy, &h1)?;
            perform(&h1, rapier.as_ref(), retarget(&h1, &clip)?, lower, 7)?;
            episodes += 1;
        }
        turns += 1;
        if start.elapsed() >= next_sample {
            let (rss_mb, peak_rss_mb) = memory_mb()?;
            let sample = Sample {
                seconds: start.elapsed().as_secs_f64(),
                turns,
                episodes,
                rss_mb,
                peak_rss_mb,
            };
            if !args.json {
                println!(
                    "{:7.0} s  {:5} turns  {:5} episodes  RSS {:7.1} MiB  peak {:7.1} MiB",
                    sample.seconds, turns, episodes, rss_mb, peak_rss_mb
                );
            }
            samples.push(sample);
            next_sample += interval;
        }
    }
    let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
        return Err(format!(
            "the run ended before the first sample ({} s): make --minutes longer than --interval",
            args.interval
        )
        .into());
    };
    let growth = last.rss_mb - first.rss_mb;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "samples": samples.iter().map(|s| serde_json::json!({
                    "seconds": s.seconds, "turns": s.turns, "episodes": s.episodes,
                    "rss_mb": s.rss_mb, "peak_rss_mb": s.peak_rss_mb,
                })).collect::<Vec<_>>(),
                "growth_mb": growth, "max_growth_mb": args.max_growth_mb,
            }))?
        );
    } else {
        println!(
            "{turns} turns, {episodes} episodes in {:.0} s; resident memory {:.1} → {:.1} MiB \
             ({growth:+.1} MiB, allowed {:.0})",
            start.elapsed().as_secs_f64(),
            first.rss_mb,
            last.rss_mb,
            args.max_growth_mb
        );
    }
    if growth > args.max_growth_mb {
        return Err(format!(
            "resident memory grew by {growth:.1} MiB over the run, more than the {:.0} MiB allowed",
            args.max_growth_mb
        )
        .into());
    }
    Ok(())
}
