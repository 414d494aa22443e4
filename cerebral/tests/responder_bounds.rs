//! The chat-completions responder against hostile or careless servers: an oversized body, a reply
//! far longer than asked for, a reply full of reasoning blocks. A local server serves canned
//! replies (no internet).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use signbot::cerebral::{Speaker, Utterance};
use signbot::limits::MAX_REPLY_BYTES;
use signbot_cerebral::responder::{
    ChatCompletionsResponder, ChatConfig, ResponderError, Vocabulary, MAX_SIGNED_REPLY_WORDS,
};

/// Serves `bodies` (HTTP 200, JSON) to successive connections, one request each.
fn serve(bodies: Vec<String>) -> (String, JoinHandle<()>) {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind 127.0.0.1:0");
    let url = format!("http://{}", listener.local_addr().unwrap());
    let thread = thread::spawn(move || {
        for body in bodies {
            let Ok((stream, _)) = listener.accept() else {
                return;
            };
            stream
                .set_read_timeout(Some(Duration::from_secs(10)))
                .unwrap();
            if read_request(&stream).is_none() {
                continue;
            }
            answer(stream, &body);
        }
    });
    (url, thread)
}

fn read_request(stream: &TcpStream) -> Option<()> {
    let mut reader = BufReader::new(stream);
    let mut length = 0usize;
    loop {
        let mut line = String::new();
        reader.read_line(&mut line).ok()?;
        let line = line.trim_end();
        if line.is_empty() {
            break;
        }
        if let Some((name, value)) = line.split_once(':') {
            if name.trim().eq_ignore_ascii_case("content-length") {
                length = value.trim().parse().ok()?;
            }
        }
    }
    let mut body = vec![0; length];
    reader.read_exact(&mut body).ok()
}

fn answer(mut stream: TcpStream, body: &str) {
    let head = format!(
        "HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\
         Connection: close\r\n\r\n",
        body.len()
    );
    let _ = stream.write_all(head.as_bytes());
    let _ = stream.write_all(body.as_bytes());
    let _ = stream.flush();
    let _ = stream.shutdown(std::net::Shutdown::Write);
    let _ = stream.set_read_timeout(Some(Duration::from_secs(2)));
    let _ = stream.read_to_end(&mut Vec::new());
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
