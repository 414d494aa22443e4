//! The chat-completions responder against a local server that speaks the protocol (no internet).
// The chat client is in builds with the feature `http` (the test command turns it on).
#![cfg(feature = "http")]

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::{Arc, Mutex};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use serde_json::Value;
use signbot::cerebral::{CerebralError, Responder, Speaker, Utterance};
use signbot_cerebral::responder::{
    ChatCompletionsResponder, ChatConfig, ResponderError, Vocabulary, ENV_API_KEY, ENV_BASE_URL,
};

/// A request as the server received it.
#[derive(Debug, Clone)]
struct Received {
    request_line: String,
    /// Header names lower-cased.
    headers: Vec<(String, String)>,
    body: Value,
}

impl Received {
    fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    /// (role, content) of each message.
    fn messages(&self) -> Vec<(String, String)> {
        self.body["messages"]
            .as_array()
            .expect("messages is an array")
            .iter()
            .map(|m| {
                (
                    m["role"].as_str().expect("role").to_string(),
                    m["content"].as_str().expect("content").to_string(),
                )
            })
            .collect()
    }
}

/// What the server does with one connection.
enum Answer {
    /// An HTTP response with this status and body.
    Status(u16, String),
    /// A 200 chat completion whose message content is this.
    Reply(&'static str),
    /// Reads the request and keeps the connection open without answering.
    Hang(Duration),
    /// Reads the request and closes the connection.
    Close,
}

/// A one-thread HTTP/1.1 server on 127.0.0.1 that answers connections in order, one request each.
struct Server {
    url: String,
    received: Arc<Mutex<Vec<Received>>>,
    thread: Option<JoinHandle<()>>,
}

impl Server {
    fn start(answers: Vec<Answer>) -> Self {
        let listener = TcpListener::bind("127.0.0.1:0").expect("bind 127.0.0.1:0");
        let url = format!("http://{}", listener.local_addr().unwrap());
        let received = Arc::new(Mutex::new(Vec::new()));
        let log = Arc::clone(&received);
        let thread = thread::spawn(move || {
            for answer in answers {
                let Ok((stream, _)) = listener.accept() else {
                    return;
                };
                stream
                    .set_read_timeout(Some(Duration::from_secs(10)))
                    .unwrap();
                let Some(request) = read_request(&stream) else {
                    continue;
                };
                log.lock().unwrap().push(request);
                answer_with(stream, answer);
            }
        });
        Self {
            url,
            received,
            thread: Some(thread),
        }
    }

    /// The requests received, after the server has answered all it was given.
    fn finish(mut self) -> Vec<Received> {
        if let Some(thread) = self.thread.take() {
            thread.join().expect("server thread");
        }
        self.received.lock().unwrap().clone()
    }
}

fn read_request(stream: &TcpStream) -> Option<Received> {
    let mut reader = BufReader::new(stream);
    let mut request_line = String::new();
    reader.read_line(&mut request_line).ok()?;
    let mut headers = Vec::new();
    loop {
        let mut line = String::new();
        reader.read_line(&mut line).ok()?;
        let line = line.trim_end();
        if line.is_empty() {
            break;
        }
        let (name, value) = line.split_once(':')?;
        headers.push((name.trim().to_ascii_lowercase(), value.trim().to_string()));
    }
    let length: usize = headers
        .iter()
        .find(|(n, _)| n == "content-length")
        .and_then(|(_, v)| v.parse().ok())
        .unwrap_or(0);
    let mut body = vec![0; length];
    reader.read_exact(&mut body).ok()?;
    Some(Received {
        request_line: request_line.trim_end().to_string(),
        headers,
        body: serde_json::from_slice(&body).unwrap_or(Value::Null),
    })
}

fn answer_with(mut stream: TcpStream, answer: Answer) {
    let (status, body) = match answer {
        Answer::Status(status, body) => (status, body),
        Answer::Reply(content) => (200, completion(content)),
        Answer::Hang(duration) => {
            thread::sleep(duration);
            return;
        }
        Answer::Close => return,
    };
    let reason = match status {
        200 => "OK",
        401 => "Unauthorized",
        500 => "Internal Server Error",
        _ => "Whatever",
    };
    let response = format!(
        "HTTP/1.1 {status} {reason}\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\
         Connection: close\r\n\r\n{body}",
        body.len()
    );
    let _ = stream.write_all(response.as_bytes());
    let _ = stream.flush();
    // Close gracefully: half-close, then wait for the client to close (no reset racing the
    // response).
    let _ = stream.shutdown(std::net::Shutdown::Write);
    let _ = stream.set_read_timeout(Some(Duration::from_secs(2)));
    let _ = stream.read_to_end(&mut Vec::new());
}

/// A chat-completions response body, as DeepSeek sends it.
fn completion(content: &str) -> String {
    serde_json::json!({
        "id": "930c60df-bf64-41c9-a88e-3ec75f81e00e",
        "object": "chat.completion",
        "created": 1_700_000_000,
        "model": "deepseek-chat",
        "choices": [{
            "index": 0,
            "message": {"role": "assistant", "content": content},
            "logprobs": null,
            "finish_reason": "stop"
        }],
        "usage": {"prompt_tokens": 50, "completion_tokens": 8, "total_tokens": 58}
    })
    .to_string()
}

fn vocabulary() -> Vocabulary {
    Vocabulary::from_words([
        "hello",
        "thank you",
        "what",
        "you",
        "want",
        "buy",
        "pay",
        "card",
        "cash",
        "bag",
        "milk",
        "bread",
        "yes",
        "no",
        "is",
        "please",
        "goodbye",
        "2",
        "dollars",
    ])
}

fn responder(url: &str, timeout: Duration) -> ChatCompletionsResponder {
    let mut config = ChatConfig::new(url, "deepseek-chat");
    config.api_key = Some("sk-test-123".into());
    config.timeout = timeout;
    ChatCompletionsResponder::new(config, vocabulary()).expect("valid config")
}

fn user(text: &str) -> Utterance {
    Utterance {
        speaker: Speaker::User,
        text: text.into(),
    }
}

fn robot(text: &str) -> Utterance {
    Utterance {
        speaker: Speaker::Robot,
        text: text.into(),
    }
}

#[test]
fn normal_reply_and_the_request_it_sends() {
    let server = Server::start(vec![Answer::Reply("  Milk is 2 dollars.\n")]);
    let mut r = responder(&server.url, Duration::from_secs(10));
    assert_eq!(r.endpoint(), format!("{}/v1/chat/completions", server.url));
    let conversation = [
        user("hello"),
        robot("Hello! What do you want to buy?"),
        user("milk price"),
    ];
    let reply = r.respond(&conversation).expect("a reply");
    assert_eq!(reply, "Milk is 2 dollars.");
    let check = r.last_check().expect("checked");
    assert!(check.unknown_words.is_empty());
    assert_eq!((check.requests, check.words), (1, 4));
    assert_eq!(check.first_reply, None);

    let received = server.finish();
    assert_eq!(received.len(), 1);
    let request = &received[0];
    assert_eq!(request.request_line, "POST /v1/chat/completions HTTP/1.1");
    assert_eq!(request.header("authorization"), Some("Bearer sk-test-123"));
    assert_eq!(request.header("content-type"), Some("application/json"));
    assert_eq!(request.body["model"], "deepseek-chat");
    assert_eq!(request.body["stream"], false);
    assert!((request.body["temperature"].as_f64().unwrap() - 0.3).abs() < 1e-6);
    assert!(request.body["max_tokens"].as_u64().unwrap() > 0);
    let messages = request.messages();
    let roles: Vec<&str> = messages.iter().map(|(role, _)| role.as_str()).collect();
    assert_eq!(roles, ["system", "user", "assistant", "user"]);
    assert_eq!(messages[1].1, "hello");
    assert_eq!(messages[2].1, "Hello! What do you want to buy?");
    assert_eq!(messages[3].1, "milk price");
    let system = &messages[0].1;
    assert!(system.contains("supermarket"), "{system}");
    assert!(system.contains("at most 12 words"), "{system}");
    assert!(system.contains("bread, buy, card, cash"), "{system}");
    assert_eq!(system, r.system_prompt());
}

#[test]
fn history_is_limited_to_the_most_recent_turns() {
    let server = Server::start(vec![Answer::Reply("Yes.")]);
    let mut config = ChatConfig::new(server.url.clone(), "m");
    config.max_history = 2;
    let mut r = ChatCompletionsResponder::new(config, Vocabulary::unrestricted()).unwrap();
    let conversation = [
        user("one"),
        robot("two"),
        user("three"),
        robot("four"),
        user("five"),
    ];
    assert_eq!(r.reply(&conversation).unwrap(), "Yes.");
    let received = server.finish();
    let messages = received[0].messages();
    let contents: Vec<&str> = messages.iter().skip(1).map(|(_, c)| c.as_str()).collect();
    assert_eq!(contents, ["four", "five"]);
    // A loopback server without a key gets no Authorization header.
    assert_eq!(received[0].header("authorization"), None);
}

#[test]
fn turns_in_a_row_of_one_speaker_are_one_message() {
    let server = Server::start(vec![Answer::Reply("Yes.")]);
    let mut r = responder(&server.url, Duration::from_secs(10));
    let conversation = [
        robot("Hello!"),
        robot("What do you want to buy?"),
        user("milk"),
        user(" "),
        user("bread"),
    ];
    r.reply(&conversation).unwrap();
    let messages = server.finish()[0].messages();
    let turns: Vec<(&str, &str)> = messages
        .iter()
        .skip(1)
        .map(|(role, content)| (role.as_str(), content.as_str()))
        .collect();
    assert_eq!(
        turns,
        [
            ("assistant", "Hello!\nWhat do you want to buy?"),
            ("user", "milk\nbread")
        ]
    );
}

#[test]
fn unknown_words_are_sent_back_once_to_be_rephrased() {
    let server = Server::start(vec![
        Answer::Reply("Certainly, the milk is in aisle seven."),
        Answer::Reply("Yes, milk, please."),
    ]);
    let mut r = responder(&server.url, Duration::from_secs(10));
    let reply = r.reply(&[user("where milk")]).unwrap();
    assert_eq!(reply, "Yes, milk, please.");
    let check = r.last_check().unwrap().clone();
    assert!(check.unknown_words.is_empty());
    assert_eq!(check.requests, 2);
    assert_eq!(
        check.first_reply.as_deref(),
        Some("Certainly, the milk is in aisle seven.")
    );
    assert_eq!(
        check.first_unknown_words,
        ["certainly", "the", "in", "aisle", "seven"]
    );

    let received = server.finish();
    assert_eq!(received.len(), 2, "exactly two requests");
    let first = received[0].messages();
    let second = received[1].messages();
    assert_eq!(second.len(), first.len() + 2);
    assert_eq!(second[..first.len()], first[..]);
    assert_eq!(
        second[first.len()],
        (
            "assistant".to_string(),
            "Certainly, the milk is in aisle seven.".to_string()
        )
    );
    let (role, instruction) = &second[first.len() + 1];
    assert_eq!(role, "user");
    assert!(
        instruction.contains("not in it: certainly, the, in, aisle, seven"),
        "{instruction}"
    );
}

#[test]
fn words_still_unknown_after_rephrasing_are_reported_for_fingerspelling() {
    let server = Server::start(vec![
        Answer::Reply("Hello Anna, what do you want to purchase today?"),
        Answer::Reply("Hello Anna, what you want?"),
    ]);
    let mut r = responder(&server.url, Duration::from_secs(10));
    let reply = r.respond(&[user("hello I am Anna")]).unwrap();
    assert_eq!(reply, "Hello Anna, what you want?");
    let check = r.last_check().unwrap();
    assert_eq!(check.unknown_words, ["anna"]);
    assert_eq!(check.requests, 2);
    assert_eq!(server.finish().len(), 2);
}

#[test]
fn a_worse_rephrasing_or_a_failed_one_keeps_the_first_reply() {
    let server = Server::start(vec![
        Answer::Reply("Hello Anna."),
        Answer::Reply("Greetings, dear Anna."),
        Answer::Reply("Hello Anna."),
        Answer::Status(500, r#"{"error":{"message":"overloaded"}}"#.into()),
    ]);
    let mut r = responder(&server.url, Duration::from_secs(10));
    assert_eq!(r.reply(&[user("hello")]).unwrap(), "Hello Anna.");
    assert_eq!(r.last_check().unwrap().unknown_words, ["anna"]);
    assert_eq!(r.reply(&[user("hello")]).unwrap(), "Hello Anna.");
    let check = r.last_check().unwrap();
    assert_eq!(check.unknown_words, ["anna"]);
    match &check.rephrase_error {
        Some(ResponderError::Status {
            status, message, ..
        }) => assert_eq!((*status, message.as_str()), (500, "overloaded")),
        other => panic!("{other:?}"),
    }
    assert_eq!(server.finish().len(), 4);
}

#[test]
fn http_errors_carry_the_status_and_the_servers_message() {
    let server = Server::start(vec![
        Answer::Status(
            401,
            r#"{"error":{"message":"Authentication Fails, Your api key: ****-123 is invalid","type":"authentication_error","param":null,"code":"invalid_request_error"}}"#.into(),
        ),
        Answer::Status(500, r#"{"error":{"message":"Internal server error","type":"server_error"}}"#.into()),
        Answer::Status(500, String::new()),
    ]);
    let mut r = responder(&server.url, Duration::from_secs(10));
    match r.reply(&[user("hello")]) {
        Err(ResponderError::Status {
            status, message, ..
        }) => {
            assert_eq!(status, 401);
            assert_eq!(
                message,
                "Authentication Fails, Your api key: ****-123 is invalid"
            );
        }
        other => panic!("{other:?}"),
    }
    match r.respond(&[user("hello")]) {
        Err(CerebralError::Failed { component, message }) => {
            assert_eq!(component, "responder");
            assert!(
                message.ends_with("answered HTTP 500: Internal server error"),
                "{message}"
            );
        }
        other => panic!("{other:?}"),
    }
    match r.reply(&[user("hello")]) {
        Err(ResponderError::Status {
            status, message, ..
        }) => assert_eq!((status, message.as_str()), (500, "Internal Server Error")),
        other => panic!("{other:?}"),
    }
    assert!(r.last_check().is_none());
    assert_eq!(server.finish().len(), 3);
}

#[test]
fn malformed_responses_are_clear_errors() {
    let server = Server::start(vec![
        Answer::Status(200, "{\"choices\": [ {\"message\": ".into()),
        Answer::Status(200, r#"{"object":"chat.completion","choices":[]}"#.into()),
        Answer::Status(200, r#"{"choices":[{"message":{"role":"assistant","content":null},"finish_reason":"length"}]}"#.into()),
        Answer::Status(200, "<html>hello</html>".into()),
    ]);
    let mut r = responder(&server.url, Duration::from_secs(10));
    let details: Vec<String> = (0..4)
        .map(|_| match r.reply(&[user("hello")]) {
            Err(ResponderError::MalformedResponse { url, detail }) => {
                assert_eq!(url, r.endpoint());
                detail
            }
            other => panic!("{other:?}"),
        })
        .collect();
    assert!(
        details[0].starts_with("not a chat completion"),
        "{}",
        details[0]
    );
    assert!(details[1].contains("`choices` is empty"), "{}", details[1]);
    assert!(
        details[2].contains("empty (finish_reason length)"),
        "{}",
        details[2]
    );
    assert!(details[3].contains("<html>hello</html>"), "{}", details[3]);
    assert_eq!(server.finish().len(), 4);
}

#[test]
fn a_server_that_never_answers_times_out_in_time() {
    let server = Server::start(vec![Answer::Hang(Duration::from_secs(1))]);
    let timeout = Duration::from_millis(300);
    let mut r = responder(&server.url, timeout);
    let start = Instant::now();
    let result = r.reply(&[user("hello")]);
    let elapsed = start.elapsed();
    match result {
        Err(ResponderError::Timeout {
            timeout: reported, ..
        }) => assert_eq!(reported, timeout),
        other => panic!("{other:?}"),
    }
    assert!(elapsed >= Duration::from_millis(250), "{elapsed:?}");
    assert!(elapsed < Duration::from_millis(1500), "{elapsed:?}");
    assert_eq!(server.finish().len(), 1);
}

#[test]
fn a_dropped_connection_and_a_refused_one_are_network_errors() {
    let server = Server::start(vec![Answer::Close]);
    let mut r = responder(&server.url, Duration::from_secs(10));
    assert!(matches!(
        r.reply(&[user("hello")]),
        Err(ResponderError::Network { .. })
    ));
    let url = server.url.clone();
    assert_eq!(server.finish().len(), 1);

    // Nothing listens on the port any more.
    let mut r = responder(&url, Duration::from_secs(10));
    let start = Instant::now();
    match r.reply(&[user("hello")]) {
        Err(e @ ResponderError::Network { .. }) => {
            let text = e.to_string();
            assert!(text.starts_with(&format!("cannot reach {url}/v1/chat/completions: ")));
            assert!(text.to_lowercase().contains("refused"), "{text}");
        }
        other => panic!("{other:?}"),
    }
    assert!(start.elapsed() < Duration::from_secs(5));
}

#[test]
fn a_missing_api_key_names_the_variable() {
    let config = ChatConfig::from_lookup(|_| None).unwrap();
    assert_eq!(config.api_key, None);
    match ChatCompletionsResponder::new(config, vocabulary()) {
        Err(e @ ResponderError::MissingApiKey { .. }) => {
            let text = e.to_string();
            assert!(text.contains(ENV_API_KEY), "{text}");
            assert!(text.contains("DEEPSEEK_API_KEY"), "{text}");
            match CerebralError::from(e) {
                CerebralError::Failed { message, .. } => {
                    assert!(message.contains("SIGNBOT_LLM_API_KEY"))
                }
                other => panic!("{other:?}"),
            }
        }
        other => panic!("{other:?}"),
    }
    // A remote server of another provider: only our variable is named.
    let config = ChatConfig::from_lookup(|name| {
        (name == ENV_BASE_URL).then(|| "https://llm.example.org/v1".to_string())
    })
    .unwrap();
    match ChatCompletionsResponder::new(config, vocabulary()) {
        Err(ResponderError::MissingApiKey {
            variable,
            also_read,
            base_url,
        }) => {
            assert_eq!(variable, "SIGNBOT_LLM_API_KEY");
            assert!(also_read.is_empty());
            assert_eq!(base_url, "https://llm.example.org/v1");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn conversations_that_cannot_be_answered_send_nothing() {
    // Port 9 (discard) on loopback: any request would fail with a network error instead.
    let mut r = responder("http://127.0.0.1:9", Duration::from_millis(300));
    for conversation in [vec![], vec![user("hi"), robot("Hello!")], vec![user("  ")]] {
        match r.respond(&conversation) {
            Err(CerebralError::InvalidInput { .. }) => {}
            other => panic!("{conversation:?}: {other:?}"),
        }
    }
}
