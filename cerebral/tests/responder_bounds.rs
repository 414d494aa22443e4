//! The chat-completions responder against hostile or careless servers: an oversized body, a reply
//! far longer than asked for, a reply full of reasoning blocks. A local server serves canned
//! replies (no internet).
// The chat client is in builds with the feature `http` (the test command turns it on).
#![cfg(feature = "http")]

use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use signbot::cerebral::{Speaker, Utterance};
use signbot::limits::MAX_REPLY_BYTES;
use signbot_cerebral::responder::{
    ChatCompletionsResponder, ChatConfig, ResponderError, Vocabulary, MAX_SIGNED_REPLY_WORDS,
};

/// Serves `bodies` (HTTP 200, JSON) to successive connections, one request each.
fn serve(bodies: Vec<String>) -> (String, JoinHandle<()>) {
    signbot_testing::canned_http::serve(bodies, Duration::from_secs(10))
}

fn completion(content: &str) -> String {
    serde_json::json!({
        "choices": [{
            "index": 0,
            "message": {"role": "assistant", "content": content},
            "finish_reason": "stop"
        }]
    })
    .to_string()
}

fn responder(url: &str, rephrase: bool) -> ChatCompletionsResponder {
    let mut config = ChatConfig::new(url, "deepseek-chat");
    config.timeout = Duration::from_secs(20);
    config.rephrase = rephrase;
    let vocabulary = Vocabulary::from_words(["hello", "thank you", "bag", "card", "cash"]);
    ChatCompletionsResponder::new(config, vocabulary).expect("valid config")
}

fn hello() -> [Utterance; 1] {
    [Utterance {
        speaker: Speaker::User,
        text: "hello".into(),
    }]
}

fn words(n: usize) -> String {
    let cycle = ["hello", "thank", "you", "bag", "card", "cash"];
    (0..n)
        .map(|i| cycle[i % cycle.len()])
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn a_reply_body_over_max_reply_bytes_is_refused_naming_the_limit() {
    // 1.2 MB of words: a valid completion, but no chat reply is that long.
    let body = completion(&words(250_000));
    assert!(body.len() as u64 > MAX_REPLY_BYTES);
    let (url, server) = serve(vec![body]);
    let err = responder(&url, false).reply(&hello()).unwrap_err();
    server.join().unwrap();
    assert!(
        matches!(&err, ResponderError::MalformedResponse { detail, .. }
            if detail.contains(&MAX_REPLY_BYTES.to_string())),
        "{err:?}"
    );
}

#[test]
fn a_reply_longer_than_max_signed_reply_words_is_cut_and_says_so() {
    // Asked for 12 words, the model answers 500; rephrased, it answers 500 again.
    let long = completion(&words(500));
    let (url, server) = serve(vec![long.clone(), long]);
    let mut r = responder(&url, true);
    let reply = r.reply(&hello()).unwrap();
    server.join().unwrap();
    assert_eq!(
        signbot_cerebral::responder::words(&reply).len(),
        MAX_SIGNED_REPLY_WORDS
    );
    assert!(words(500).starts_with(&reply), "{reply}");
    let check = r.last_check().unwrap();
    assert_eq!(check.truncated_from, Some(500));
    assert_eq!(check.words, MAX_SIGNED_REPLY_WORDS);
    assert_eq!(check.reply, reply);
    assert_eq!(check.requests, 2);
}

#[test]
fn reasoning_blocks_are_removed_in_one_pass() {
    // 55,000 `<think>` blocks under the byte limit: replacing them one at a time in place moved
    // the rest of the text each time (about 2.6·10^10 bytes; 1.3 s optimized, for this step
    // alone). The whole reply, request included, now takes a few tens of milliseconds.
    let content = format!("{}hello", "<think>hm</think>".repeat(55_000));
    let body = completion(&content);
    assert!((body.len() as u64) < MAX_REPLY_BYTES);
    let (url, server) = serve(vec![body]);
    let started = Instant::now();
    let reply = responder(&url, false).reply(&hello()).unwrap();
    server.join().unwrap();
    assert_eq!(reply, "hello");
    eprintln!("reply in {:?}", started.elapsed());
    assert!(
        started.elapsed() < Duration::from_millis(1000),
        "took {:?}",
        started.elapsed()
    );
}
