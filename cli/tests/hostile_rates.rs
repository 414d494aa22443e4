//! Absurd rates and lengths on the command line (issue 21): `run --physics-hz 1e12`,
//! `--control-hz 1e-300` (which divides any physics rate) or a `--duration` past 24 hours are
//! refused at once with the flag named, before any file is read or written — they used to
//! start an episode of 10^10 physics steps per tick, or of usize::MAX.
//! And `chat`'s cut of an over-long LLM reply is said on stderr.

mod common;
use common::signbot;

use std::path::PathBuf;
use std::process::Output;

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A scratch folder (not created: `run` must not create its `--out` either).
fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("signbot-rates-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// `signbot run` of a motion file that does not exist, with `flags`: the flags are checked first.
fn run_with(tag: &str, flags: &[&str]) -> (Output, PathBuf) {
    let dir = scratch(tag);
    let out = dir.join("out");
    let motion = dir.join("missing.json");
    let mut args = vec![
        "run",
        "--embodiment",
        "h1",
        "--motion",
        motion.to_str().unwrap(),
        "--lower",
        "pd-stand",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(flags);
    (signbot(&args), out)
}

fn assert_refused(tag: &str, flags: &[&str], message: &str) {
    let (out, dir) = run_with(tag, flags);
    assert!(!out.status.success(), "{flags:?} was accepted");
    let err = stderr(&out);
    assert!(err.contains(message), "{flags:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!dir.exists(), "{} was created", dir.display());
}

#[test]
fn run_refuses_a_physics_rate_of_1e12_naming_the_flag() {
    assert_refused(
        "physics",
        &["--physics-hz", "1e12"],
        "--physics-hz is 1e12 Hz: accepted are 1 to 100000 Hz",
    );
}

#[test]
fn run_refuses_a_control_rate_of_1e_minus_300_naming_the_flag() {
    assert_refused(
        "control",
        &["--physics-hz", "200", "--control-hz", "1e-300"],
        "--control-hz is 1e-300 Hz: accepted are 1 to 100000 Hz",
    );
    assert_refused(
        "control-nan",
        &["--control-hz", "NaN"],
        "--control-hz is NaN Hz",
    );
}

#[test]
fn run_refuses_a_duration_over_24_hours_or_the_tick_limit() {
    assert_refused(
        "duration",
        &["--duration", "1e9"],
        "--duration is 1e9 s: accepted are more than 0 and at most 86400 s",
    );
    assert_refused(
        "duration-inf",
        &["--duration", "inf"],
        "--duration is inf s",
    );
    // 24 hours at 100 kHz: 8.64e9 control ticks.
    assert_refused(
        "ticks",
        &[
            "--duration",
            "86400",
            "--physics-hz",
            "100000",
            "--control-hz",
            "100000",
        ],
        "control ticks, over the limit of 2000000",
    );
    assert_refused("start", &["--start-time=-1"], "--start-time is -1 s");
}

/// Serves one OpenAI-compatible completion whose reply is `content`, to one request.
#[cfg(feature = "http")]
fn serve_once(content: String) -> (String, std::thread::JoinHandle<()>) {
    let body = serde_json::json!({
        "choices": [{
            "index": 0,
            "message": {"role": "assistant", "content": content},
            "finish_reason": "stop"
        }]
    })
    .to_string();
    signbot_testing::canned_http::serve(vec![body], std::time::Duration::from_secs(30))
}

#[test]
#[cfg(feature = "http")]
fn chat_says_when_the_llm_reply_was_cut_to_be_signed() {
    // 60 words of the lexicon (so no rephrasing is asked for unknown words; a rephrasing
    // request for the length finds the server gone and keeps the first reply).
    let reply = ["hello", "thank", "you"].repeat(20).join(" ");
    let (url, server) = serve_once(reply);
    let dir = scratch("chat");
    std::fs::create_dir_all(&dir).unwrap();
    // A dictionary folder that does not exist: chat fails right after the reply, before
    // signing 48 words and simulating them.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_signbot"))
        .args([
            "chat",
            "--responder",
            "chat",
            "--text",
            "hello",
            "--dictionary",
            dir.join("no-dictionary").to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
        ])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .env("SIGNBOT_LLM_BASE_URL", &url)
        .env("SIGNBOT_LLM_TIMEOUT", "30")
        .env_remove("SIGNBOT_LLM_API_KEY")
        .env_remove("SIGNBOT_RESPONDER")
        .output()
        .expect("the signbot binary runs");
    server.join().unwrap();
    let err = stderr(&out);
    assert!(
        err.contains("notice: the reply had 60 words; signing the first 48"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
